"""ctypes binding of the C runtime (runtime/vtolgen_runtime.h): the controller object as a
flight stack runs it, for the closed-loop simulation and the tests.

    from vtolgen.derive import config
    from vtolgen.verify.bindings.runtime import Runtime

    cfg = config.load("configs/default.toml")
    ctl = Runtime(cfg, precision="double", dt_max=0.05)   # raises RuntimeInitError if invalid
    status, out = ctl.step(state, setpoint, dt)           # flat arrays in the derive layouts
    o = ctl.unpack(out); o["thrust"], o["torque"]      # N along -body z, N m body FRD
    ctl.estimates                                         # 9 numbers: theta1, theta2, theta3
    ctl.estimates = est                                   # clipped into the balls, as in C
    ctl.reset()                                           # estimates to zero
    ctl.set_hemisphere(delta_h)                           # extension: hysteresis (1: paper)
    ctl.hemisphere                                        # the memory h, +1 or -1
    Runtime(cfg, length_unit=c)                           # extension: runtime/vtolgen_units.h

length_unit=c (the length-unit extension, runtime/vtolgen_units.h, derive/units.py): the C
converts the SI parameters to the unit c (vtolgen_units_params) and every call goes through
vtolgen_units_*: inputs, outputs and estimates stay SI here, the runtime runs in the unit c
(saturation widths c m and c m/s). None: the config's [gains] saturation_width when it has
one (the same path; giving both is refused), else the runtime's own functions, the paper's
widths.

Layouts (derive/chain.py): state = STATE (p, v, q scalar first body FRD -> NED, omega FRD),
13 numbers; setpoint = REFERENCE (r, r', r'', r''', r'''' NED, then the heading psi, psi',
psi'' of the extension), 18; outputs = STEP_OUTPUTS (the C vtolgen_outputs);
estimates = ESTIMATES, 9. A dict of fields is accepted wherever a flat vector is.

step(state, setpoint, dt) -> (status, outputs): status is the C status name ("OK",
"ERR_DT", "ERR_SINGULAR", ...; see the header), outputs a float64 copy of the C outputs,
which on an error status are the header's defined fallback (hover thrust m g, zero torque),
never NaN. The C step integrates the estimates itself: explicit Euler over dt, then the
radial clip to ||theta_i|| <= (delta_i + eps_alpha[i])(1 - 8 eps_machine) with delta_1 =
delta_a + k_theta, delta_2 = delta_a, delta_3 = delta_b (header, section 4). `euler_clip`
below is that scheme in numpy, for simulators that integrate outside the runtime.

The library (runtime + generated/, strict flags) is built once per precision and cached in
build/ (verify/bindings/cbuild.py).
"""
import ctypes
import math
from pathlib import Path

import numpy as np

from vtolgen.paths import GENERATED, RUNTIME
from vtolgen.derive import chain, units
from vtolgen.derive.actuators import LimitsError, actuator_limits
from vtolgen.derive.params import CONFIG

from vtolgen.verify.bindings.cbuild import generated_sources, shared_library

STATUS_OK = "OK"
DELTA_H_DEFAULT = 0.2  # VTOLGEN_RT_DELTA_H_DEFAULT: hysteresis of the hemisphere choice
DELTA_H_PAPER = 1.0    # VTOLGEN_RT_DELTA_H_PAPER: the paper's law, h = +1
CLIP_SHRINK_EPS = 8  # rho_i = (delta_i + eps_alpha)(1 - 8 eps), as VTOLGEN_RT_CLIP_SHRINK
# VTOLGEN_RT_PARAMS_SIZE: cfg, delta_r, delta_rz, dt_max, then the actuator limits (extension):
# thrust_min, thrust_max, torque_max[3] (of the default build; a drag build's cfg has D as well:
# rt_params_size)
RT_PARAMS_SIZE = CONFIG.size + 8


def rt_params_size(cfg):
    """VTOLGEN_RT_PARAMS_SIZE of the build cfg needs (the drag extension's cfg carries D)."""
    return cfg.generated_vector().size + 8
ENU_STATE_SIZE = 13  # vtolgen_state_enu_flu: p, v, q (x, y, z, w), omega
# The C struct vtolgen_outputs (what one step computes; the (65) split f/g_Omega_d is a separate
# generated function). Older derive/ had a single OUTPUTS layout.
STEP_OUTPUTS = getattr(chain, "STEP_OUTPUTS", chain.OUTPUTS)


class RuntimeInitError(ValueError):
    """vtolgen_rt_init rejected the parameters; .status names the requirement violated."""

    def __init__(self, status, cfg_path):
        super().__init__(f"{cfg_path}: vtolgen_rt_init rejected the parameters: {status}")
        self.status = status


def runtime_sources(generated=None):
    return sorted(RUNTIME.glob("*.c")) + generated_sources(generated)


def runtime_library(precision="double", generated=None):
    """Path of the cached shared library of runtime/ + generated/ (or the folder `generated`
    of a `vtolgen generate --out DIR`) for this precision."""
    gdir = Path(generated or GENERATED)
    return shared_library(runtime_sources(gdir), precision, include=[gdir, RUNTIME],
                          tag="vtolgen-runtime")


def rt_params_vector(cfg, dt_max):
    """The vtolgen_rt_params struct as a flat float64 vector: config, delta_r, delta_rz, dt_max,
    and the actuator limits of derive/actuators.py (C encoding: 0 = off)."""
    try:
        limits = actuator_limits(cfg).c_values()
    except LimitsError:
        # inconsistent with the vehicle (e.g. m <= 0): pass the explicit values (off where
        # absent) and let vtolgen_rt_init name the first violated requirement
        lim = getattr(cfg, "limits", None) or {}
        enc = lambda v: 0.0 if math.isinf(v) else float(v)
        limits = [float(lim.get("thrust_min", 0.0)), enc(lim.get("thrust_max", math.inf))] + \
            [enc(t) for t in lim.get("torque_max", (math.inf,) * 3)]
    return np.concatenate([cfg.generated_vector(), [cfg.bounds["delta_r"], cfg.bounds["delta_rz"],
                                          float(dt_max)], limits])


def clip_radii(cfg, dtype=np.float64):
    """rho_1..3 of the header's section 4, computed in `dtype` as the C does; with a [gains]
    saturation_width c (length-unit extension) those of the runtime in the unit c, given in
    the config's unit (times c, c, c^2)."""
    c = units.flight_unit(cfg)
    if c != 1.0:
        rho = clip_radii(units.in_flight_unit(cfg), dtype)
        return np.array([r * dtype(c) ** e for r, e in zip(rho, units.ESTIMATE_EXPONENT)],
                        dtype=dtype)
    v = {k: dtype(cfg.values[k]) for k in ("delta_a", "k_theta", "delta_b")}
    e = np.asarray(cfg.values["eps_alpha"], dtype=np.float64).astype(dtype)
    keep = dtype(1) - dtype(CLIP_SHRINK_EPS) * np.finfo(dtype).eps
    return np.array([(v["delta_a"] + v["k_theta"] + e[0]) * keep,
                     (v["delta_a"] + e[1]) * keep,
                     (v["delta_b"] + e[2]) * keep], dtype=dtype)


def euler_clip(est, est_dot, dt, rho):
    """One discrete adaptation step (header, section 4) in numpy float64: est + dt est_dot,
    then each of theta1..3 scaled radially back onto its sphere rho_i when outside, with the
    same operations in the same order as the C (so a double runtime matches it bitwise)."""
    nxt = np.asarray(est, dtype=np.float64) + np.float64(dt) * np.asarray(est_dot, dtype=np.float64)
    for i in range(3):
        c = nxt[3 * i:3 * i + 3]
        with np.errstate(over="ignore", invalid="ignore"):
            if (c[0] * c[0] + c[1] * c[1]) + c[2] * c[2] <= rho[i] * rho[i]:
                continue  # the C's fast path: inside the ball
        s = max(max(abs(c[0]), abs(c[1])), abs(c[2]))
        if not np.all(np.isfinite(c)) or s == 0:
            continue
        u = c / s
        m = np.sqrt((u[0] * u[0] + u[1] * u[1]) + u[2] * u[2])
        if m > rho[i] / s:
            nxt[3 * i:3 * i + 3] = (u / m) * rho[i]
    return nxt


def hemisphere_flip(q_tilde0, delta_h=DELTA_H_DEFAULT):
    """The hemisphere choice of the header's section 9 (extension), as the C decides it: given
    q~0 of the controller evaluated on h Q, whether h flips (h q~0 < -delta_h; never with the
    paper's law delta_h = 1)."""
    return delta_h < DELTA_H_PAPER and q_tilde0 < -delta_h


def estimate_rates(outputs):
    """The 9 estimate rates (theta1_dot, theta2_dot, theta3_dot) of a flat step-outputs vector."""
    o = STEP_OUTPUTS.offsets
    return np.concatenate([outputs[o[k]:o[k] + 3] for k in ("theta1_dot", "theta2_dot",
                                                          "theta3_dot")])


class Runtime:
    """One vtolgen_rt controller object (runtime/vtolgen_runtime.h) in a ctypes buffer."""

    def __init__(self, cfg, precision="double", dt_max=0.1, generated=None, length_unit=None):
        if precision not in ("double", "float"):
            raise ValueError(f"precision must be 'double' or 'float', not {precision!r}")
        c = units.requested_unit(cfg, length_unit)
        self.unit = None if length_unit is None and c == 1.0 else units.check_unit(c)
        from vtolgen import validation
        gdir = Path(generated or GENERATED)
        validation.check_generated(cfg, gdir, "the C runtime")
        self.cfg, self.precision = cfg, precision
        self.dtype = np.float32 if precision == "float" else np.float64
        self.lib = _load(precision, gdir)
        self._obj = ctypes.create_string_buffer(self.lib.vtolgen_rt_sizeof())
        self._out = np.zeros(STEP_OUTPUTS.size, self.dtype)
        self._est = np.zeros(chain.ESTIMATES.size, self.dtype)
        self.params = self._in_unit(self._c(rt_params_vector(cfg, dt_max), rt_params_size(cfg)))
        st = self.lib.vtolgen_rt_init(self._obj, self.params)
        if st != 0:
            raise RuntimeInitError(self.status_name(st), cfg.path)

    # --- helpers ---------------------------------------------------------------------------
    def _c(self, a, size, layout=None):
        if isinstance(a, dict):
            a = layout.pack(a)
        with np.errstate(over="ignore"):   # a float build holds an overflowing value as inf
            a = np.ascontiguousarray(a, dtype=self.dtype).reshape(-1)
        if a.size != size:
            raise ValueError(f"expected {size} numbers, got {a.size}")
        return a

    def _in_unit(self, prm):
        """The SI parameter vector in the runtime's length unit (vtolgen_units_params)."""
        if self.unit is None:
            return prm
        out = np.empty_like(prm)
        self._check(self.lib.vtolgen_units_params(prm, self.dtype(self.unit), out),
                    "vtolgen_units_params")
        return out

    def status_name(self, code):
        return self.lib.vtolgen_rt_status_name(code).decode()

    def _check(self, st, what):
        if st != 0:
            raise RuntimeError(f"{what}: {self.status_name(st)}")

    @staticmethod
    def unpack(outputs):
        """Flat step-outputs vector -> dict of fields (u_t, thrust, torque, ...)."""
        return STEP_OUTPUTS.unpack(outputs)

    # --- the API ---------------------------------------------------------------------------
    def reset(self):
        """Estimates to zero (vtolgen_rt_reset)."""
        self._check(self.lib.vtolgen_rt_reset(self._obj), "vtolgen_rt_reset")

    def set_params(self, cfg, dt_max=0.1):
        """Re-tune in flight (vtolgen_rt_set_params): returns the status name; on an error
        the previous parameters stay in force."""
        prm = self._in_unit(self._c(rt_params_vector(cfg, dt_max), rt_params_size(cfg)))
        st = self.status_name(self.lib.vtolgen_rt_set_params(self._obj, prm))
        if st == STATUS_OK:
            self.cfg, self.params = cfg, prm
        return st

    def step(self, state, setpoint, dt):
        """One control period: (status name, float64 copy of the outputs)."""
        x = self._c(state, chain.STATE.size, chain.STATE)
        ref = self._c(setpoint, chain.REFERENCE.size, chain.REFERENCE)
        if self.unit is None:
            st = self.lib.vtolgen_rt_step(self._obj, x, ref, self.dtype(dt), self._out)
        else:
            st = self.lib.vtolgen_units_step(self._obj, self.dtype(self.unit), x, ref,
                                             self.dtype(dt), self._out)
        return self.status_name(st), self._out.astype(np.float64)

    def step_enu_flu(self, state_enu_flu, setpoint_enu, dt):
        """One control period through the frame adapter (runtime/vtolgen_frames.h,
        vtolgen_rt_step_enu_flu): state (p, v ENU; q = (x, y, z, w) scalar last, body FLU ->
        ENU; omega FLU), 13 numbers; setpoint: the reference and its four derivatives in
        ENU, then the heading psi, psi', psi'' about ENU up (extension; psi_NED = pi/2 -
        psi_ENU), 18 numbers. Returns (status name, command: thrust N along +body z and torque
        N m FLU as 4 float64, the full NED/FRD outputs as float64)."""
        x = self._c(state_enu_flu, ENU_STATE_SIZE)
        ref = self._c(setpoint_enu, chain.REFERENCE.size)
        cmd = np.zeros(4, self.dtype)
        if self.unit is None:
            st = self.lib.vtolgen_rt_step_enu_flu(self._obj, x, ref, self.dtype(dt), cmd, self._out)
        else:
            st = self.lib.vtolgen_units_step_enu_flu(self._obj, self.dtype(self.unit), x, ref,
                                                     self.dtype(dt), cmd, self._out)
        return self.status_name(st), cmd.astype(np.float64), self._out.astype(np.float64)

    def mu_d(self, state, setpoint):
        """(35) as the step's singularity pre-check evaluates it, in SI (with a length unit
        through vtolgen_units_mu_d_35)."""
        x = self._c(state, chain.STATE.size, chain.STATE)
        ref = self._c(setpoint, chain.REFERENCE.size, chain.REFERENCE)
        mu = np.zeros(3, self.dtype)
        if self.unit is None:
            self._check(self.lib.vtolgen_rt_mu_d_35(self._obj, x, ref, mu), "vtolgen_rt_mu_d_35")
        else:    # the length unit: SI in and out (vtolgen_units.h)
            self._check(self.lib.vtolgen_units_mu_d_35(self._obj, self.dtype(self.unit), x, ref,
                                                       mu), "vtolgen_units_mu_d_35")
        return mu.astype(np.float64)

    @property
    def estimates(self):
        """theta1_hat, theta2_hat, theta3_hat (9 numbers, float64 copy)."""
        if self.unit is None:
            st = self.lib.vtolgen_rt_get_estimates(self._obj, self._est)
        else:
            st = self.lib.vtolgen_units_get_estimates(self._obj, self.dtype(self.unit), self._est)
        self._check(st, "get_estimates")
        return self._est.astype(np.float64)

    @estimates.setter
    def estimates(self, est):
        """Write the estimates; the C clips each into its ball. Non-finite: ValueError."""
        e = self._c(est, chain.ESTIMATES.size, chain.ESTIMATES)
        st = (self.lib.vtolgen_rt_set_estimates(self._obj, e) if self.unit is None else
              self.lib.vtolgen_units_set_estimates(self._obj, self.dtype(self.unit), e))
        if st != 0:
            raise ValueError(f"vtolgen_rt_set_estimates: {self.status_name(st)}")

    def set_hemisphere(self, delta_h):
        """vtolgen_rt_set_hemisphere (extension): delta_h in (0, 1) hysteretic, 1 the paper's
        law (h = +1); returns the status name (ERR_DELTA_H: nothing changed)."""
        return self.status_name(self.lib.vtolgen_rt_set_hemisphere(self._obj, self.dtype(delta_h)))

    @property
    def hemisphere(self):
        """The memory h (+1.0 or -1.0) the next step starts from."""
        h = (ctypes.c_float if self.precision == "float" else ctypes.c_double)()
        self._check(self.lib.vtolgen_rt_get_hemisphere(self._obj, ctypes.byref(h)), "get_hemisphere")
        return float(h.value)

    @property
    def saturation(self):
        """VTOLGEN_RT_SAT_* flags of the last step (actuator limits, extension; header section 8)."""
        return int(self.lib.vtolgen_rt_saturation(self._obj))

    @property
    def mu_d3_bar(self):
        """(59) for the parameters in force (m/s^2; in the length unit's parameters, times c)."""
        return float(self.lib.vtolgen_rt_mu_d3_bar(self.params)) * (self.unit or 1.0)


_LIBS = {}


def _load(precision, generated=None):
    key = (precision, str(Path(generated or GENERATED).resolve()))
    if key not in _LIBS:
        lib = ctypes.CDLL(str(runtime_library(precision, generated)))
        real = ctypes.c_float if precision == "float" else ctypes.c_double
        dtype = np.float32 if precision == "float" else np.float64
        arr = np.ctypeslib.ndpointer(dtype, flags="C_CONTIGUOUS")
        obj = ctypes.c_void_p
        lib.vtolgen_rt_sizeof.argtypes, lib.vtolgen_rt_sizeof.restype = [], ctypes.c_size_t
        lib.vtolgen_rt_init.argtypes, lib.vtolgen_rt_init.restype = [obj, arr], ctypes.c_int
        lib.vtolgen_rt_set_params.argtypes = [obj, arr]
        lib.vtolgen_rt_set_params.restype = ctypes.c_int
        lib.vtolgen_rt_reset.argtypes, lib.vtolgen_rt_reset.restype = [obj], ctypes.c_int
        lib.vtolgen_rt_step.argtypes = [obj, arr, arr, real, arr]
        lib.vtolgen_rt_step.restype = ctypes.c_int
        lib.vtolgen_rt_step_enu_flu.argtypes = [obj, arr, arr, real, arr, arr]
        lib.vtolgen_rt_step_enu_flu.restype = ctypes.c_int
        lib.vtolgen_rt_get_estimates.argtypes = [obj, arr]
        lib.vtolgen_rt_get_estimates.restype = ctypes.c_int
        lib.vtolgen_rt_set_estimates.argtypes = [obj, arr]
        lib.vtolgen_rt_set_estimates.restype = ctypes.c_int
        lib.vtolgen_rt_mu_d_35.argtypes = [obj, arr, arr, arr]
        lib.vtolgen_rt_mu_d_35.restype = ctypes.c_int
        lib.vtolgen_units_mu_d_35.argtypes = [obj, real, arr, arr, arr]
        lib.vtolgen_units_mu_d_35.restype = ctypes.c_int
        lib.vtolgen_rt_mu_d3_bar.argtypes, lib.vtolgen_rt_mu_d3_bar.restype = [arr], real
        lib.vtolgen_rt_saturation.argtypes = [obj]
        lib.vtolgen_rt_saturation.restype = ctypes.c_uint
        lib.vtolgen_rt_set_hemisphere.argtypes = [obj, real]
        lib.vtolgen_rt_set_hemisphere.restype = ctypes.c_int
        lib.vtolgen_rt_get_hemisphere.argtypes = [obj, ctypes.POINTER(real)]
        lib.vtolgen_rt_get_hemisphere.restype = ctypes.c_int
        # the length-unit extension (runtime/vtolgen_units.h)
        lib.vtolgen_units_params.argtypes, lib.vtolgen_units_params.restype = [arr, real, arr], ctypes.c_int
        lib.vtolgen_units_step.argtypes = [obj, real, arr, arr, real, arr]
        lib.vtolgen_units_step.restype = ctypes.c_int
        lib.vtolgen_units_step_enu_flu.argtypes = [obj, real, arr, arr, real, arr, arr]
        lib.vtolgen_units_step_enu_flu.restype = ctypes.c_int
        lib.vtolgen_units_get_estimates.argtypes = [obj, real, arr]
        lib.vtolgen_units_get_estimates.restype = ctypes.c_int
        lib.vtolgen_units_set_estimates.argtypes = [obj, real, arr]
        lib.vtolgen_units_set_estimates.restype = ctypes.c_int
        lib.vtolgen_rt_status_name.argtypes = [ctypes.c_int]
        lib.vtolgen_rt_status_name.restype = ctypes.c_char_p
        _LIBS[key] = lib
    return _LIBS[key]
