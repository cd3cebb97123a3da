"""ctypes binding of the Crazyflie core (integrations/crazyflie/controller_vtolgen.h): the
controller as the firmware's stabilizer calls it, every tick, with the Crazyflie's numbers.

    from vtolgen.verify.bindings.crazyflie import CrazyflieCore
    core = CrazyflieCore(cfg, precision="float", main_rate=1000, control_rate=500)
    result, thrust, torque = core.update(setpoint, state, tick)
        setpoint: dict position, velocity, acceleration, jerk (3 each, world NWU), yaw_deg,
                  yaw_rate_deg,
                  modes (x, y, z, yaw; 1 = absolute, default all absolute)
        state:    dict position, velocity (world NWU), quat (x, y, z, w), gyro_deg (deg/s FLU)
        result:   "OK", "HELD", "NOT_HANDLED", "FAILED", ... (controller_vtolgen.h)
        thrust N along +body z, torque N m body FLU (None when not handled)
    core.last_status   the runtime status name of the last step ("OK", "ERR_SINGULAR", ...)

The library (core + runtime/ + generated/, strict flags) is built once per precision and
cached in build/ (verify/bindings/cbuild.py). The runtime parameters are the same flat vector as
verify/bindings/runtime.py passes (rt_params_vector).
"""
import ctypes

import numpy as np

from vtolgen.paths import GENERATED, ROOT, RUNTIME
from vtolgen.derive import units

from vtolgen.verify.bindings.cbuild import shared_library
from vtolgen.verify.bindings.runtime import RT_PARAMS_SIZE, rt_params_vector, runtime_sources

CF_DIR = ROOT / "integrations" / "crazyflie"
RESULTS = {0: "OK", 1: "HELD", 2: "NOT_HANDLED", 3: "FAILED", 10: "ERR_NULL", 11: "ERR_RATE",
           12: "ERR_PARAMS", 13: "ERR_NOT_INITIALIZED"}
MODE_ABS = 1


def _structs(real):
    class Setpoint(ctypes.Structure):
        _fields_ = [("position", real * 3), ("velocity", real * 3), ("acceleration", real * 3),
                    ("jerk", real * 3), ("yaw_deg", real), ("yaw_rate_deg", real),
                    ("mode_x", ctypes.c_int), ("mode_y", ctypes.c_int), ("mode_z", ctypes.c_int),
                    ("mode_yaw", ctypes.c_int)]

    class State(ctypes.Structure):
        _fields_ = [("position", real * 3), ("velocity", real * 3), ("quat", real * 4),
                    ("gyro_deg", real * 3)]
    return Setpoint, State


_LIBS = {}


def core_library(precision="double"):
    if precision not in _LIBS:
        path = shared_library(runtime_sources() + [CF_DIR / "controller_vtolgen.c"], precision,
                              include=[GENERATED, RUNTIME, CF_DIR], tag="vtolgen-crazyflie")
        lib = ctypes.CDLL(str(path))
        real = ctypes.c_float if precision == "float" else ctypes.c_double
        dtype = np.float32 if precision == "float" else np.float64
        arr = np.ctypeslib.ndpointer(dtype, flags="C_CONTIGUOUS")
        Setpoint, State = _structs(real)
        obj = ctypes.c_void_p
        lib.vtolgen_cf_sizeof.argtypes, lib.vtolgen_cf_sizeof.restype = [], ctypes.c_size_t
        lib.vtolgen_cf_init.argtypes = [obj, arr, ctypes.c_uint32, ctypes.c_uint32]
        lib.vtolgen_cf_init.restype = ctypes.c_int
        lib.vtolgen_cf_init_unit.argtypes = [obj, arr, real, ctypes.c_uint32, ctypes.c_uint32]
        lib.vtolgen_cf_init_unit.restype = ctypes.c_int
        lib.vtolgen_cf_update.argtypes = [obj, ctypes.POINTER(Setpoint), ctypes.POINTER(State),
                                          ctypes.c_uint32, ctypes.POINTER(real), arr]
        lib.vtolgen_cf_update.restype = ctypes.c_int
        lib.vtolgen_cf_last_status.argtypes, lib.vtolgen_cf_last_status.restype = [obj], ctypes.c_int
        lib.vtolgen_rt_status_name.argtypes = [ctypes.c_int]
        lib.vtolgen_rt_status_name.restype = ctypes.c_char_p
        lib.vtolgen_rt_get_estimates.argtypes = [obj, arr]
        lib.vtolgen_rt_get_estimates.restype = ctypes.c_int
        _LIBS[precision] = (lib, real, dtype, Setpoint, State)
    return _LIBS[precision]


class CrazyflieCoreError(ValueError):
    """vtolgen_cf_init refused the rates or the parameters."""


class CrazyflieCore:
    """One vtolgen_cf object in a ctypes buffer."""

    def __init__(self, cfg, precision="double", main_rate=1000, control_rate=500, dt_max=0.01,
                 length_unit=None):
        """length_unit: the unit c of the length-unit extension (vtolgen_cf_init_unit) for a
        config without a width; None: the config's [gains] saturation_width (1, vtolgen_cf_init,
        when it has none). Both: ValueError (as verify/bindings/runtime.py Runtime)."""
        self.lib, self.real, self.dtype, self._Setpoint, self._State = core_library(precision)
        self.cfg, self.precision = cfg, precision
        self._obj = ctypes.create_string_buffer(self.lib.vtolgen_cf_sizeof())
        prm = np.ascontiguousarray(rt_params_vector(cfg, dt_max), dtype=self.dtype)
        assert prm.size == RT_PARAMS_SIZE
        c = float(units.requested_unit(cfg, length_unit))   # a bad unit: refused by the C
        self.length_unit = c
        r = (self.lib.vtolgen_cf_init(self._obj, prm, main_rate, control_rate) if c == 1.0 else
             self.lib.vtolgen_cf_init_unit(self._obj, prm, self.real(c), main_rate, control_rate))
        if r != 0:
            raise CrazyflieCoreError(f"{cfg.path}: vtolgen_cf_init: {RESULTS.get(r, r)} "
                                     f"(runtime status {self.last_status})")
        self._sp, self._st = self._Setpoint(), self._State()
        self._thrust = self.real(0)
        self._torque = np.zeros(3, self.dtype)
        self._est = np.zeros(9, self.dtype)

    @property
    def last_status(self):
        """The runtime status name of the last step (or of init)."""
        return self.lib.vtolgen_rt_status_name(self.lib.vtolgen_cf_last_status(self._obj)).decode()

    @property
    def estimates(self):
        """theta1_hat, theta2_hat, theta3_hat (NED; m/s^2, m/s^2, N m: SI, also in a length
        unit, whose runtime holds them divided by c, c, c^2), float64 copy. The vtolgen_cf
        object starts with its vtolgen_rt (controller_vtolgen.h), which the runtime's
        functions take."""
        self.lib.vtolgen_rt_get_estimates(self._obj, self._est)
        est = self._est.astype(np.float64)
        return est if self.length_unit == 1.0 else units.LengthUnit(self.length_unit).estimates_out(est)

    def update(self, setpoint, state, tick):
        sp, st = self._sp, self._st
        for key in ("position", "velocity", "acceleration", "jerk"):
            v = setpoint.get(key, (0.0, 0.0, 0.0))
            for i in range(3):
                getattr(sp, key)[i] = float(v[i])
        sp.yaw_deg = float(setpoint.get("yaw_deg", 0.0))
        sp.yaw_rate_deg = float(setpoint.get("yaw_rate_deg", 0.0))
        modes = setpoint.get("modes", (MODE_ABS,) * 4)
        sp.mode_x, sp.mode_y, sp.mode_z, sp.mode_yaw = (int(m) for m in modes)
        for key, n in (("position", 3), ("velocity", 3), ("quat", 4), ("gyro_deg", 3)):
            v = state[key]
            for i in range(n):
                getattr(st, key)[i] = float(v[i])
        r = self.lib.vtolgen_cf_update(self._obj, ctypes.byref(sp), ctypes.byref(st),
                                       int(tick) & 0xFFFFFFFF, ctypes.byref(self._thrust),
                                       self._torque)
        name = RESULTS.get(r, f"UNKNOWN({r})")
        if name in ("OK", "HELD", "FAILED"):
            return name, float(self._thrust.value), self._torque.astype(np.float64)
        return name, None, None
