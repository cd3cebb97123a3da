"""The length unit: the paper's controller run in a unit of c metres, which is the
saturation-width extension (beyond the paper; labelled "length-unit extension"; c = 1 is the
paper's controller, bit for bit).

The paper's law is dimensionally homogeneous except where a length enters a saturation: z (29)
and phi (30) take p~ (m) and v~ (m/s) as pure numbers, so their width is 1 m and 1 m/s, and the
projection ball of theta1_hat, delta_a + k_theta (51), adds a gain's bound k_theta |z| <= 1 to an
acceleration. Everything else (14)-(70) is homogeneous. Measuring lengths in units of c metres
(mass and time unchanged) and keeping the small-signal value of every gain therefore changes
only those places, to

    K_p c z(p~/c), K_v c z(v~/c), phi(./c) where phi(.) was, and delta_a + c k_theta,

the width c instead of 1 (the slope at zero, hence the linearization and every rate the tuner
computes, unchanged), and the bounds the proof charges the gains with scale with c:
(58)-(59) and the worst-case thrust carry c (||K_p|| + k_v + 2 k_theta) instead of
||K_p|| + k_v + 2 k_theta. Theorem 1 in the new unit is Theorem 1; nothing is derived anew. One
constant is not converted: the smoothing delta_alpha of (26), shared by the three estimates
whose products theta^T tau have different dimensions, is used as given (any delta_alpha > 0
serves the proof).

A flight stack flies the extension with the runtime as it is: the parameters converted,
positions, velocities and the reference's derivatives divided by c on the way in, thrust
multiplied by c and torque by c^2 on the way out; in C runtime/vtolgen_units.h does it (the
same conversions as these, tests/test_derive_length_unit.py), here `in_length_unit` (the
config, for the analysis and the tuner) and `LengthUnit` (the boundary, for the tests and the
Python stand-ins of the C).
"""
import dataclasses
import math

import numpy as np

# length exponent of each CONFIG field (derive/params.py), its small-signal dimension: the
# value in the unit c is value / c^e. Accelerations 1, torques and inertias 2, rates 0.
CONFIG_EXPONENT = {
    "mass": 0, "gravity": 1, "inertia": 2,
    "k1": 0, "kv": 0, "k_theta": 0, "Gamma_v": 0,     # K_p = k1 Gamma_v^-1 in 1/s^2, k_v in 1/s
    "K_q": 0, "K_w": 2, "gamma_q": 2,                 # (56) 1/s; (68) torques
    "gamma_theta1": 0, "gamma_theta2": 0, "gamma_theta3": 2,
    "delta_a": 1, "delta_b": 2, "eps_alpha": (1, 1, 2), "delta_alpha": 0,
}
DRAG_EXPONENT = 0                                     # the drag extension's D, 1/s
BOUNDS_EXPONENT = {"delta_r": 1, "delta_rz": 1}
PLANT_EXPONENT = {"disturbance_force": 1, "eps_M": 1, "lever_arm": 1}
LIMITS_EXPONENT = {"thrust_min": 1, "thrust_max": 1, "torque_max": 2}   # N, N m
MOTOR_EXPONENT = {"arm_length": 1, "max_thrust": 1, "yaw_moment_coefficient": 1}
ESTIMATE_EXPONENT = (1, 1, 2)                         # theta1_hat, theta2_hat m/s^2; theta3_hat N m
# length exponent of each output of the controller (derive/chain.py OUTPUTS): the value in SI
# is the value in the unit c times c^e (runtime/vtolgen_units.h vtolgen_units_outputs_out has
# the runtime's part; g_omega_d maps an acceleration to an angular acceleration: -1)
OUTPUT_EXPONENT = {"u_t": 1, "thrust": 1, "torque": 2, "theta1_dot": 1, "theta2_dot": 1,
                   "theta3_dot": 2, "q_d": 0, "omega_d": 0, "f_omega_d": 0, "g_omega_d": -1,
                   "mu_d": 1, "q_tilde": 0, "c1": 1}


# c and c^2 both scale numbers (lengths, torques): c^2 must be a normal number of the float
# build (FLT_MIN .. FLT_MAX), so that either build takes the unit (runtime/vtolgen_units.c
# vtolgen_units_check applies the same rule in its own precision): about 1.1e-19 to 1.8e19 m
UNIT_SQUARE_RANGE = (float(np.finfo(np.float32).tiny), float(np.finfo(np.float32).max))


def check_unit(c, where="length_unit"):
    """c: a finite number > 0 (m) whose square is a normal float (UNIT_SQUARE_RANGE), or
    ValueError naming `where`."""
    lo, hi = UNIT_SQUARE_RANGE
    if (isinstance(c, bool) or not isinstance(c, (int, float))
            or not (math.isfinite(c) and c > 0 and lo <= float(c) * float(c) <= hi)):
        raise ValueError(f"{where}: expected a finite number of metres > 0 whose square is a "
                         f"normal float (about 1.1e-19 to 1.8e19 m), got {c!r}")
    return float(c)


def _power(c, e):
    """c^e for an integer exponent, formed as runtime/vtolgen_units.c forms it (c, c * c: one
    rounding per product), so both convert to the same bits; pow() and numpy's power may round
    c^2 differently from c * c, and numpy's differently from one machine to another."""
    p = 1.0
    for _ in range(abs(int(e))):
        p *= c
    return p if e >= 0 else 1.0 / p


def _scale(x, c, e):
    if np.ndim(e):
        return np.asarray(x, dtype=float) / np.array([_power(c, k) for k in e])
    return np.asarray(x, dtype=float) / _power(c, e) if np.ndim(x) else float(x) / _power(c, e)


def in_length_unit(cfg, c):
    """The config in a length unit of c metres (a new Config; cfg.length_unit records c):
    every CONFIG field, [bounds], [plant], explicit limits and [vehicle.motors] divided by
    c^(length exponent). Applied to a converted config it composes (units multiply). The
    saturation width is not converted: it belongs to the controller flown, which in the new
    unit is the paper's law with that width (flight_unit)."""
    c = check_unit(c)
    out = cfg.replace(**{k: _scale(v, c, CONFIG_EXPONENT[k]) for k, v in cfg.values.items()})
    out.bounds = {k: _scale(v, c, BOUNDS_EXPONENT[k]) for k, v in cfg.bounds.items()}
    out.plant = {k: (_scale(v, c, PLANT_EXPONENT[k]) if k in PLANT_EXPONENT else v)
                 for k, v in cfg.plant.items()}
    out.limits = {k: _scale(v, c, LIMITS_EXPONENT[k]) for k, v in cfg.limits.items()}
    if cfg.motors is not None:
        out.motors = dataclasses.replace(cfg.motors, **{
            k: getattr(cfg.motors, k) / c for k in MOTOR_EXPONENT})
    if cfg.drag is not None:
        out.drag = _scale(cfg.drag, c, DRAG_EXPONENT)
    out.length_unit = cfg.length_unit * c
    return out


def flight_unit(cfg):
    """The unit the controller of `cfg` is flown in, in units of the config's own unit: its
    [gains] saturation_width (the widths of z (29) and phi (30) are that many of them); 1.0,
    the paper's law, when the key is absent."""
    return float(getattr(cfg, "saturation_width", 1.0))


def requested_unit(cfg, length_unit=None):
    """The unit a binding flies cfg in: its saturation width, or `length_unit` (not checked
    here) for a config without one; both given: ValueError (which unit would it be?)."""
    width = flight_unit(cfg)
    if length_unit is not None and width != 1.0:
        raise ValueError(f"{cfg.path}: gains.saturation_width = {width:g} sets the length "
                         f"unit already; do not pass length_unit as well")
    return width if length_unit is None else length_unit


def in_flight_unit(cfg):
    """The config converted to the unit it is flown in (in_length_unit by flight_unit), with
    no width left to apply (saturation_width 1): what the runtime is initialized with
    (vtolgen_units_params) and what the analysis and the tuner see. A config without a width
    is returned as it is."""
    c = flight_unit(cfg)
    if c == 1.0:
        return cfg
    out = in_length_unit(cfg, c)
    out.saturation_width = 1.0
    return out


# the CONFIG fields a gain search sets (verify/gains/tuning.py config_with)
GAIN_FIELDS = ("k1", "kv", "k_theta", "Gamma_v", "K_q", "K_w", "gamma_q",
               "gamma_theta1", "gamma_theta2", "gamma_theta3")


def with_saturation_width(cfg, cfg_unit, c):
    """What in_flight_unit undoes for a search: cfg (in its own unit) with the gains of
    cfg_unit, a config in the unit c tuned there, converted back (times c^e), and carrying
    saturation_width c. Every other field is cfg's, untouched: taking them to the unit and
    back would round them (0.1 -> 0.09999999999999999)."""
    c = check_unit(c, "saturation_width")
    out = cfg.replace(**{k: np.asarray(cfg_unit.values[k], dtype=float) * _power(c, CONFIG_EXPONENT[k])
                         for k in GAIN_FIELDS})
    out.saturation_width = c
    return out


def si_projection_bounds(cfg):
    """delta_i + eps_alpha_i of the balls the estimates stay in (derive/params.py
    projection_bounds), in the config's unit, with its saturation width: the ball of
    theta1_hat is delta_a + c k_theta + eps_alpha[0] (module docstring)."""
    from .params import projection_bounds
    c = flight_unit(cfg)
    b = projection_bounds(in_flight_unit(cfg).values)
    return tuple(x * _power(c, e) for x, e in zip(b, ESTIMATE_EXPONENT))


@dataclasses.dataclass(frozen=True)
class LengthUnit:
    """The conversions at the runtime's boundary for a unit of c metres (SI outside)."""
    c: float

    def state_in(self, x):
        """(p, v, q, omega), 13 numbers: p, v divided by c (q, omega have no length)."""
        x = np.array(x, dtype=float)
        x[0:6] /= self.c
        return x

    def reference_in(self, ref):
        """(r, r', r'', r''', r'''', psi, psi', psi''), 18 numbers: the 15 of r divided by c."""
        ref = np.array(ref, dtype=float)
        ref[0:15] /= self.c
        return ref

    def estimates_out(self, est):
        """theta1_hat, theta2_hat (m/s^2) times c, theta3_hat (N m) times c^2: 9 numbers."""
        est = np.array(est, dtype=float)
        est[0:6] *= self.c
        est[6:9] *= _power(self.c, 2)
        return est

    def estimates_in(self, est):
        est = np.array(est, dtype=float)
        est[0:6] /= self.c
        est[6:9] /= _power(self.c, 2)
        return est

    def outputs_out(self, y, layout):
        """A flat output vector of `layout` (derive/chain.py STEP_OUTPUTS or OUTPUTS) from the
        unit c to SI: each field times c^(OUTPUT_EXPONENT)."""
        y = np.array(y, dtype=float)
        for f in layout.fields:
            o = layout.offsets[f.name]
            y[o:o + f.size] *= _power(self.c, OUTPUT_EXPONENT[f.name])
        return y
