"""VtolgenController: the vtolgen C runtime as a rotorpy controller (rotorpy 3.0.0's interface:
`update(t, state, flat_output) -> control dict`).

rotorpy works in ENU world / FLU body / scalar-last quaternions; the runtime in NED/FRD: every
call goes through vtolgen_rt_step_enu_flu (runtime/vtolgen_frames.h), the C adapter a flight
stack in those frames would use. The reference is rotorpy's flat output (x, x_dot, x_ddot,
x_dddot, x_ddddot, ENU) and its yaw, yaw_dot, yaw_ddot (counterclockwise about ENU up from
east: the heading extension's psi_ENU, absent keys 0). The step's dt is the time since the previous call (the first call uses
1 / rate_hz of the config's [runtime], default 500 Hz).

The control dict carries cmd_thrust (N) and cmd_moment (N m, FLU) for the 'cmd_ctbm'
abstraction and, when rotorpy's vehicle parameters are given, cmd_motor_thrusts and
cmd_motor_speeds from the vehicle's own rotor geometry (vehicle.allocation), so the default
'cmd_motor_speeds' abstraction works as well. A step that fails (status other than OK) raises
ControllerError: the runtime's fallback output would be flown otherwise, hiding the failure.

Drag feedforward (an EXTENSION beyond the paper, off by default): with a known linear drag
v' = ... - D v (D in 1/s, world frame; the rotor drag of a multirotor near hover), `drag=D`
feeds the reference's derivatives 2 to 4 as r2 + D r1, r3 + D r2, r4 + D r3 (r_k: the k-th
derivative; position and velocity unchanged). In the paper's error dynamics
v~' = mu + theta_a - r2 the plant's -D v = -D r1 - D v~ then leaves only -D v~, a dissipative
term (D positive semi-definite): the drag along the reference is cancelled instead of being
left to theta1_hat, which cannot follow a disturbance that turns with the reference.
Assumption 1 then bounds r2 + D r1. With drag=None the reference is passed as given (the
paper's controller).

Drag in the design model (an EXTENSION beyond the paper, docs/drag-extension.md):
`drag=D, drag_mode="model"` flies the drag extension of derive/chain.py instead, the design
model v' = mu + theta_a - D v derived by AD (mu_d gains + D v: the drag of the actual velocity,
not only of the reference's, is cancelled; the tuning function and Omega_d' carry it). D is
given in rotorpy's ENU world frame and mapped to NED (D_NED = T D T^T, T the ENU <-> NED swap);
the code is a drag build generated into build/ on first use (verify/bindings/cbuild.py
drag_build), the reference is passed as given.

Length unit (an EXTENSION beyond the paper, runtime/vtolgen_units.h and derive/units.py: the
saturation widths c instead of 1 m and 1 m/s): `length_unit=c` runs the runtime in a unit of c
metres through the C of runtime/vtolgen_units.h (the parameters converted once, the state and
reference divided by c, thrust multiplied by c and torque by c^2; the config's gains are the
small-signal values, tuned in that unit: tuning.tune_in_length_unit). None: the paper's widths.
"""
from pathlib import Path

import numpy as np

from vtolgen.derive import config as config_mod
from vtolgen.derive import units
from vtolgen.verify.bindings.cbuild import drag_build
from vtolgen.verify.bindings.runtime import Runtime

from .vehicle import allocation


class ControllerError(RuntimeError):
    pass


class VtolgenController:
    """The adaptive controller for rotorpy's Environment.

    config: a vtolgen config (path or loaded Config) whose [vehicle] matches the simulated
    vehicle; quad_params: rotorpy's vehicle parameter dict (optional: motor commands);
    precision "double" or "float"; dt_max: the runtime's largest accepted step (s); drag: a
    known linear drag D (1/s, ENU; 3 diagonal entries or 3x3) used as drag_mode says:
    "feedforward" (the reference reshaped, the paper's law) or "model" (the drag extension in
    the design model, its own generated build); length_unit: None, or the unit c (m) of the
    length-unit extension (module docstring)."""

    DRAG_MODES = ("feedforward", "model")

    def __init__(self, config, quad_params=None, precision="double", dt_max=0.05, drag=None,
                 drag_mode="feedforward", length_unit=None):
        self.cfg = config if not isinstance(config, (str, Path)) else config_mod.load(config)
        # the length-unit extension (module docstring): checked before anything is built
        self.length_unit = None if length_unit is None else units.check_unit(length_unit)
        if drag_mode not in self.DRAG_MODES:
            raise ValueError(f"drag_mode: expected one of {', '.join(self.DRAG_MODES)}, got "
                             f"{drag_mode!r}")
        self.drag = None
        self.drag_mode = drag_mode
        D = None if drag is None else self._drag_matrix(drag)
        generated = None
        if D is not None and drag_mode == "model":   # the drag extension (module docstring)
            from vtolgen import validation
            T = np.array([[0.0, 1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, -1.0]])   # ENU <-> NED
            self.cfg = self.cfg.replace(drag=T @ D @ T.T)
            validation.check_drag(self.cfg.drag, where="drag")
            generated = drag_build(self.cfg.n)
        elif D is not None:
            self.drag = D
        self.rt = Runtime(self.cfg, precision, dt_max=dt_max, generated=generated,
                          length_unit=self.length_unit)
        self.dt0 = 1.0 / float((self.cfg.runtime or {}).get("rate_hz") or 500.0)
        self.alloc = allocation(quad_params) if quad_params is not None else None
        self.k_eta = quad_params["k_eta"] if quad_params is not None else None
        self.t_last = None
        self.last_status = None

    @staticmethod
    def _drag_matrix(drag):
        D = np.asarray(drag, dtype=float)
        D = np.diag(D) if D.shape == (3,) else D
        if D.shape != (3, 3) or not np.all(np.isfinite(D)) or \
                np.min(np.linalg.eigvalsh(0.5 * (D + D.T))) < 0:
            raise ValueError(f"drag: expected a positive semi-definite 3x3 matrix or 3 "
                             f"diagonal entries >= 0 (1/s), got {drag!r}")
        return D

    def reset(self):
        """Estimates to zero and the clock forgotten (a new flight)."""
        self.rt.reset()
        self.t_last = None

    @property
    def estimates(self):
        """theta1_hat, theta2_hat (NED, m/s^2), theta3_hat (FRD-side, N m): 9 numbers."""
        return self.rt.estimates

    def update(self, t, state, flat_output):
        dt = self.dt0 if self.t_last is None or t <= self.t_last else t - self.t_last
        self.t_last = t
        x = np.concatenate([state["x"], state["v"], state["q"], state["w"]])
        r = [np.asarray(flat_output[k], dtype=float) for k in ("x", "x_dot", "x_ddot",
                                                               "x_dddot", "x_ddddot")]
        if self.drag is not None:     # the drag feedforward extension (module docstring)
            r = r[0:2] + [r[i] + self.drag @ r[i - 1] for i in (2, 3, 4)]
        heading = [float(flat_output.get(k, 0.0)) for k in ("yaw", "yaw_dot", "yaw_ddot")]
        ref = np.concatenate(r + [heading])
        status, cmd, _ = self.rt.step_enu_flu(x, ref, dt)
        self.last_status = status
        if status != "OK":
            raise ControllerError(f"vtolgen_rt_step_enu_flu at t = {t:.4f} s: {status}")
        thrust, moment = float(cmd[0]), cmd[1:4].copy()
        out = {"cmd_thrust": thrust, "cmd_moment": moment,
               "cmd_q": np.array(state["q"], dtype=float), "cmd_w": np.zeros(3),
               "cmd_v": np.zeros(3), "cmd_acc": np.zeros(3)}
        if self.alloc is not None:
            f = self.alloc @ np.concatenate([[thrust], moment])
            out["cmd_motor_thrusts"] = f
            out["cmd_motor_speeds"] = np.sign(f) * np.sqrt(np.abs(f) / self.k_eta)
        return out
