"""The comparison flights in rotorpy 3.0.0: vtolgen's controller against rotorpy's own
SE3Control, on rotorpy's vehicles with their motor dynamics and aerodynamics.

Scenarios (every one with rotorpy's aerodynamics on: rotor drag, parasitic drag, and the
vehicle's default motor time constant; controller at the simulation rate, 500 Hz):
  hover-force   hover at the origin under a constant force (0.75 m/s^2 of the vehicle's weight,
                the config's [plant] direction) acting eps_M below the centre of mass (a lever
                torque); the vehicle starts at rest at the reference
  circle-drag   rotorpy's ThreeDCircularTraj: radius 1 m, 0.2 Hz (1.26 m/s, drag on), started
                on the circle at rest
  far-start     hover reference at the origin, the vehicle at rest 2 m away: (1.2, -1.2, 1.0) m
                (norm 2.0 m)
Controllers: vtolgen (the paper's controller, C runtime), vtolgen-drag (the same with the drag
feedforward extension of controller.py, D from rotorpy's rotor drag coefficients:
rotor_drag), vtolgen-drag-model (the drag extension in the design model, same D, its own
generated build: docs/drag-extension.md), se3 (rotorpy's SE3Control with its shipped gains),
se3-matched (SE3Control with the config's position stiffness: matched_se3), se3-margins
(SE3Control made to keep the tuner's margins, x2 / 30 deg, and damping 0.3 as the presets do:
se3_margins.at_margins; on the Crazyflie the shipped gains keep only 14.4 deg).
rotor_noise (fly): white noise of that standard deviation (rad/s, seeded) added to every
commanded rotor speed, the same sequence for every controller: the loop's sensitivity to an
actuator perturbation of known size, which is what orders the floors of report --floor.
rotor_scale (fly): the same vehicle with its rotor speeds represented 1 / sqrt(s) as large
(rescaled_rotors): what changes with it is rounding only.
aero (fly, default on): off, the vehicle has no drag at all and the paper's model of it is
exact (report --floor --no-aero: what is left of the far start's tail without any model error).
Metrics: the position error at 10 s and at the end, the time after which it stays below 1 cm,
and the samples after the first second whose commanded rotor speeds leave the vehicle's range
(rotor_speed_min .. rotor_speed_max): a saturated command.
"""
import math
import time

import numpy as np
from rotorpy.controllers.quadrotor_control import SE3Control
from rotorpy.environments import Environment
from rotorpy.trajectories.circular_traj import ThreeDCircularTraj
from rotorpy.trajectories.hover_traj import HoverTraj

from .controller import VtolgenController
from .vehicle import DisturbedMultirotor, ned_to_enu

FAR_START = np.array([1.2, -1.2, 1.0])            # m, ENU, |.| = 2.0 m
FORCE_ACCEL = 0.75                                # m/s^2: |F_d| / m of the hover case
SCENARIOS = ("hover-force", "circle-drag", "far-start")


def vehicle_params(name):
    """rotorpy's parameter dict of a named vehicle ('crazyflie', 'hummingbird')."""
    if name == "crazyflie":
        from rotorpy.vehicles.crazyflie_params import quad_params
    elif name == "hummingbird":
        from rotorpy.vehicles.hummingbird_params import quad_params
    else:
        raise ValueError(f"unknown rotorpy vehicle {name!r} (crazyflie or hummingbird)")
    return dict(quad_params)


def hover_rotor_speed(qp):
    return math.sqrt(qp["mass"] * 9.81 / (qp["num_rotors"] * qp["k_eta"]))


def rescaled_rotors(qp, s):
    """rotorpy's vehicle qp with its rotor speeds represented 1 / sqrt(s) times as large:
    k_eta and k_m times s, k_d, k_z and k_flap times sqrt(s), the rotor speed limits and
    motor noise over sqrt(s). In exact arithmetic it is the same vehicle: at w / sqrt(s) the
    rotor thrust k_eta w^2, the yaw moment k_m w^2, the rotor drag and flapping k w v are
    unchanged, the rotor lag w' = (w_c - w) / tau is linear in w, and a controller that
    allocates through qp's k_eta commands w / sqrt(s). Only the floating-point representation
    of the rotor speed differs, so a flight that changes with s changes by rounding alone
    (report --floor --rotor-scale)."""
    if not (math.isfinite(s) and s > 0):
        raise ValueError(f"rotor_scale: expected a finite factor > 0, got {s!r}")
    out = dict(qp)
    r = math.sqrt(s)
    out["k_eta"], out["k_m"] = qp["k_eta"] * s, qp["k_m"] * s
    for k in ("k_d", "k_z", "k_flap"):
        out[k] = qp.get(k, 0.0) * r
    for k in ("rotor_speed_min", "rotor_speed_max", "motor_noise_std"):
        if k in qp:
            out[k] = qp[k] / r
    return out


def scenario(name, qp, cfg):
    """(trajectory, initial state dict, force_enu N, eps_M m) of a scenario."""
    w0 = np.full(qp["num_rotors"], hover_rotor_speed(qp))
    x0 = np.zeros(3)
    force, eps_M = np.zeros(3), 0.0
    if name == "hover-force":
        traj = HoverTraj(x0=np.zeros(3))
        F = ned_to_enu(cfg.plant["disturbance_force"])
        force = F / np.linalg.norm(F) * FORCE_ACCEL * qp["mass"]
        eps_M = float(cfg.plant["eps_M"])
    elif name == "circle-drag":
        traj = ThreeDCircularTraj(center=np.zeros(3), radius=np.array([1.0, 1.0, 0.0]),
                                  freq=np.array([0.2, 0.2, 0.0]))
        x0 = traj.update(0.0)["x"]
    elif name == "far-start":
        traj = HoverTraj(x0=np.zeros(3))
        x0 = FAR_START.copy()
    else:
        raise ValueError(f"unknown scenario {name!r} (one of {', '.join(SCENARIOS)})")
    init = {"x": np.array(x0, float), "v": np.zeros(3), "q": np.array([0.0, 0, 0, 1]),
            "w": np.zeros(3), "wind": np.zeros(3), "rotor_speeds": w0}
    return traj, init, force, eps_M


def rotor_drag(qp):
    """The linear drag rotorpy's rotor model gives near hover, 1/s: its H force
    -w_i diag(k_d, k_d, k_z) v summed over the rotors at the hover speed, over the mass
    (rotorpy's parasitic drag is quadratic and left out)."""
    w = hover_rotor_speed(qp) * qp["num_rotors"] / qp["mass"]
    return np.array([qp["k_d"], qp["k_d"], qp["k_z"]]) * w


def drag_build_folder(n):
    """The generated drag build vtolgen-drag-model runs (verify/bindings/cbuild.py)."""
    from vtolgen.verify.bindings.cbuild import drag_build
    return drag_build(n)


def matched_se3(qp, cfg):
    """rotorpy's SE3Control with its position gains set to the config's translational gains
    (kp_pos = K_p = k1 Gamma_v^-1 per axis, kd_pos = K_v = k_v + k_theta): the position
    stiffness of vtolgen's loop in rotorpy's controller, to compare the floors the errors reach
    (report --floor); its attitude gains stay rotorpy's."""
    from vtolgen.verify.gains.conditions import K_p_35, K_v_35
    c = SE3Control(qp)
    c.kp_pos = np.diag(K_p_35(cfg.values)).copy()
    c.kd_pos = np.full(3, float(K_v_35(cfg.values)))
    return c


def floor_of(t, e, level=1e-15):
    """The floor an error series settles on: (the time after which it stays below `level`,
    then its min, median and max), or None when it does not end below `level`."""
    t, e = np.asarray(t, float), np.asarray(e, float)
    above = np.nonzero(~(e < level))[0]
    i = 0 if above.size == 0 else int(above[-1]) + 1
    if i >= len(e):
        return None
    rest = e[i:]
    return float(t[i]), float(rest.min()), float(np.median(rest)), float(rest.max())


def make_controller(kind, qp, cfg, length_unit=None):
    """The controller `kind` for rotorpy's vehicle qp; length_unit: the vtolgen controllers
    in that unit (the length-unit extension, derive/units.py; None: SI)."""
    if length_unit is not None and not kind.startswith("vtolgen"):
        raise ValueError(f"length_unit: only for the vtolgen controllers, not {kind!r}")
    if kind == "vtolgen":
        return VtolgenController(cfg, qp, length_unit=length_unit)
    if kind == "vtolgen-drag":
        return VtolgenController(cfg, qp, drag=rotor_drag(qp), length_unit=length_unit)
    if kind == "vtolgen-drag-model":
        return VtolgenController(cfg, qp, drag=rotor_drag(qp), drag_mode="model",
                                 length_unit=length_unit)
    if kind == "se3":
        return SE3Control(qp)
    if kind == "se3-matched":
        return matched_se3(qp, cfg)
    if kind == "se3-margins":
        from .se3_margins import at_margins
        return at_margins(qp)
    raise ValueError(f"unknown controller {kind!r} (vtolgen, vtolgen-drag, vtolgen-drag-model, "
                     f"se3, se3-matched or se3-margins)")


class RotorNoise:
    """A controller whose commanded rotor speeds get white noise of `sigma` rad/s added (a
    seeded sequence, one draw per rotor and step): the actuator perturbation of fly's
    rotor_noise."""

    def __init__(self, ctl, sigma, seed=1):
        if not (math.isfinite(sigma) and sigma > 0):
            raise ValueError(f"rotor_noise: expected a finite standard deviation > 0 rad/s, "
                             f"got {sigma!r}")
        self.ctl, self.sigma, self.rng = ctl, float(sigma), np.random.default_rng(seed)

    @property
    def estimates(self):
        return self.ctl.estimates

    def update(self, t, state, flat_output):
        out = dict(self.ctl.update(t, state, flat_output))
        w = np.asarray(out["cmd_motor_speeds"], float)
        out["cmd_motor_speeds"] = w + self.sigma * self.rng.standard_normal(w.shape)
        return out


def fly(vehicle, scen, kind, cfg, duration=30.0, rate=500.0, length_unit=None,
        rotor_noise=None, rotor_scale=None, aero=True):
    """One flight; returns the time series and the metrics (length_unit: make_controller;
    rotor_noise: None, or the standard deviation of RotorNoise, rad/s; rotor_scale: None, or
    the s of rescaled_rotors; aero=False: rotorpy's aerodynamics off, no drag of any kind,
    so that the paper's model of the vehicle is exact)."""
    qp = vehicle_params(vehicle)
    qp = qp if rotor_scale is None else rescaled_rotors(qp, rotor_scale)
    traj, init, force, eps_M = scenario(scen, qp, cfg)
    veh = DisturbedMultirotor(qp, force_enu=force, eps_M=eps_M, initial_state=init,
                              control_abstraction="cmd_motor_speeds", aero=bool(aero))
    ctl = make_controller(kind, qp, cfg, length_unit)
    ctl = ctl if rotor_noise is None else RotorNoise(ctl, rotor_noise)
    env = Environment(vehicle=veh, controller=ctl, trajectory=traj, sim_rate=rate,
                      world=None, safety_margin=0.25)
    t0 = time.perf_counter()
    res = env.run(t_final=duration, terminate=False, plot=False, animate_bool=False)
    wall = time.perf_counter() - t0
    t = np.asarray(res["time"])
    x = np.asarray(res["state"]["x"])
    r = np.asarray(res["flat"]["x"])
    w_cmd = np.asarray(res["control"]["cmd_motor_speeds"])
    e = np.linalg.norm(x - r, axis=1)
    return {"vehicle": vehicle, "scenario": scen, "controller": kind, "t": t, "err": e,
            "x": x, "ref": r, "w_cmd": w_cmd, "exit": str(res["exit"].value),
            "metrics": metrics(t, e, w_cmd, qp, duration), "wall_s": wall,
            "estimates": ctl.estimates if kind.startswith("vtolgen") else None}


def sample_at(t, ts):
    """The index of a series' first sample at or after time ts (len(t) when none is)."""
    return int(np.searchsorted(t, ts - 1e-9))


def metrics(t, e, w_cmd, qp, duration):
    def at(ts):
        return float(e[min(sample_at(t, ts), len(e) - 1)]) if len(e) else math.nan
    above = np.nonzero(e >= 0.01)[0]
    t1cm = (float(t[0]) if above.size == 0 else
            (None if above[-1] == len(t) - 1 else float(t[above[-1] + 1])))
    late = t > 1.0
    sat = (w_cmd[late] > qp["rotor_speed_max"]) | (w_cmd[late] < qp["rotor_speed_min"])
    complete = bool(len(t) and t[-1] >= duration - 1e-6)
    return {"err_10s_m": at(10.0), "err_20s_m": at(20.0), "err_final_m": float(e[-1]),
            "time_to_1cm_s": t1cm,
            "saturated_samples_after_1s": int(np.sum(np.any(sat, axis=1))),
            "max_err_last_5s_m": float(np.max(e[t >= t[-1] - 5.0])),
            "completed": complete, "t_end": float(t[-1])}
