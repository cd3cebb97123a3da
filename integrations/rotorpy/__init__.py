"""The vtolgen controller in rotorpy 3.0.0 (`pip install vtolgen[rotorpy]`): a controller class
that rotorpy's Environment takes as it is, and what the comparison flights need.

    from rotorpy.environments import Environment
    from rotorpy.vehicles.multirotor import Multirotor
    from rotorpy.vehicles.crazyflie_params import quad_params
    from rotorpy.trajectories.circular_traj import ThreeDCircularTraj
    from vtolgen.integrations.rotorpy import VtolgenController

    env = Environment(vehicle=Multirotor(quad_params),
                      controller=VtolgenController("configs/crazyflie.toml", quad_params),
                      trajectory=ThreeDCircularTraj(radius=[1, 1, 0]), sim_rate=500)
    out = env.run(t_final=10)

controller.py  VtolgenController: the C runtime (runtime/) through verify/bindings/runtime.py
               and the ENU/FLU frame adapter (runtime/vtolgen_frames.h)
vehicle.py     DisturbedMultirotor (rotorpy's Multirotor plus a constant force acting below the
               centre of mass), the allocation from rotorpy's rotor geometry
flights.py     the comparison flights (hover with force and lever torque, circle with drag,
               far start) for vtolgen and rotorpy's SE3Control, and their metrics
report.py      `make sim`'s comparison table and plot (docs/simulation.md), the floors (--floor),
               the comparison at equal robustness (--margins)
se3_margins.py SE3Control's gain and phase margins as it flies (linear, at hover, rotor lag,
               ZOH), in the sense in which `vtolgen gains` reports vtolgen's, and SE3Control
               made to keep the tuner's margins (at_margins)
"""
from .controller import VtolgenController  # noqa: F401
