"""Reading `configs/*.toml` into the CONFIG layout (plus projection order, bounds, plant, and
the optional actuator limits and loop settings).

Every key is checked: a missing, unknown, non-finite, overflowing, wrongly typed (a string or
a boolean is not a number) or wrongly shaped value raises ConfigError naming the file,
`section.key`, what was expected and what was found. OPTIONAL (absent: the paper's setting)
are the actuator limits in [vehicle] (thrust_min, thrust_max, torque_max, the sub-table
[vehicle.motors]; an extension beyond the paper, see derive/actuators.py) and the section
[runtime] (dt_max, s: the largest step the C runtime accepts; rate_hz and delay: the loop the
gain analysis and the simulators model, verify/gains/sampled.py), and [vehicle] drag (the drag
extension beyond the paper, derive/chain.py: D in 1/s, world frame, as 3 diagonal entries or a
3x3 matrix; structural: a config with it needs a drag build, `vtolgen generate --config F
--out DIR`), and [gains] saturation_width (the length-unit extension beyond the paper,
derive/units.py: the widths of the saturations z (29) and phi (30), m and m/s; absent: 1, the
paper's). The physical requirements (signs, SPD, (59), D positive semi-definite, ...) are
checked by vtolgen/validation.py, the rules of the C runtime.
"""
import math
import tomllib
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from .actuators import LimitsError, MotorModel
from .params import CONFIG, config_layout


class ConfigError(ValueError):
    pass


# section -> key -> (shape, kind); kind "real" | "int" | "bool" | "margins" (the projection
# margins eps_alpha of (24), one per estimate: 3 numbers, or one number that is the paper's
# single epsilon_alpha for all three, read as 3 equal numbers)
SCHEMA = {
    "vehicle": {"mass": ((), "real"), "gravity": ((), "real"), "inertia": ((3, 3), "real")},
    "gains": {"k1": ((), "real"), "kv": ((), "real"), "k_theta": ((), "real"),
              "Gamma_v": ((3, 3), "real"), "K_q": ((3, 3), "real"), "K_w": ((3, 3), "real"),
              "gamma_q": ((), "real"), "gamma_theta1": ((), "real"),
              "gamma_theta2": ((), "real"), "gamma_theta3": ((), "real")},
    "projection": {"delta_a": ((), "real"), "delta_b": ((), "real"),
                   "eps_alpha": ((3,), "margins"), "delta_alpha": ((), "real"),
                   "n": ((), "int")},
    "bounds": {"delta_r": ((), "real"), "delta_rz": ((), "real")},
    "plant": {"disturbance_force": ((3,), "real"), "eps_M": ((), "real"),
              "lever_arm": ((), "real"), "coupling": ((), "bool")},
}
# Optional keys (extension: actuator limits, derive/actuators.py) and optional sections.
OPTIONAL = {
    "vehicle": {"thrust_min": ((), "real"), "thrust_max": ((), "real"),
                "torque_max": ((3,), "real"),
                # drag extension: 3 diagonal entries or a 3x3 matrix (shape None: either)
                "drag": (None, "real")},
    "vehicle.motors": {"count": ((), "int"), "layout": ((), "str"), "arm_length": ((), "real"),
                       "max_thrust": ((), "real"), "yaw_moment_coefficient": ((), "real"),
                       "time_constant": ((), "real")},
    # [runtime]: dt_max (s, the largest step the C runtime accepts); the loop as the flight
    # stack runs it, for the analysis and the simulators: rate_hz (control rate, Hz) and delay
    # (s, from the sampled state to the command reaching the motors)
    "runtime": {"dt_max": ((), "real"), "rate_hz": ((), "real"), "delay": ((), "real")},
    # length-unit extension (derive/units.py): the widths of the saturations z (29), phi (30)
    # (m, m/s; 1 or absent: the paper's), flown as the paper's law in a unit of that many metres
    "gains": {"saturation_width": ((), "real")},
}
OPTIONAL_SECTIONS = ("runtime",)
MOTORS_REQUIRED = ("count", "layout", "arm_length", "max_thrust", "yaw_moment_coefficient")
# CONFIG layout field -> (section, key)
CONFIG_KEYS = {"mass": "vehicle", "gravity": "vehicle", "inertia": "vehicle",
               **{k: "gains" for k in SCHEMA["gains"]},
               **{k: "projection" for k in ("delta_a", "delta_b", "eps_alpha", "delta_alpha")}}


@dataclass
class Config:
    path: str
    values: dict                      # CONFIG layout field -> float or 3x3 array
    n: int
    bounds: dict
    plant: dict
    raw: dict = field(repr=False, default_factory=dict)
    limits: dict = field(default_factory=dict)     # explicit [vehicle] limits given (N, N m)
    motors: object = None                          # derive.actuators.MotorModel or None
    runtime: dict = field(default_factory=dict)    # [runtime] keys given (dt_max, s)
    drag: object = None                            # drag extension: D (3x3, 1/s) or None
    # length-unit extension (derive/units.py): the unit, m, the numbers above are in (1: SI)
    length_unit: float = 1.0
    # length-unit extension: [gains] saturation_width, in the unit above (1: the paper's law);
    # the controller is flown in a unit of that many (units.in_flight_unit)
    saturation_width: float = 1.0

    def vector(self):
        """The CONFIG layout as a flat float64 vector (row-major matrices)."""
        return CONFIG.pack(self.values)

    def generated_vector(self):
        """The config struct of the generated code this config needs (vtolgen_config): the
        CONFIG layout, followed by D under the drag extension (params.config_layout)."""
        if self.drag is None:
            return self.vector()
        return config_layout(True).pack({**self.values, "drag": self.drag})

    def replace(self, **changes):
        """A copy with some CONFIG fields changed (for tests and tuning); drag=D (3 diagonal
        entries or 3x3, 1/s) or drag=None sets the drag extension's D."""
        values = dict(self.values)
        drag = self.drag
        if "drag" in changes:
            d = changes.pop("drag")
            drag = None if d is None else drag_matrix(d)
        for k, v in changes.items():
            if k not in values:
                raise ConfigError(f"unknown config field {k!r}")
            shape = CONFIG.by_name[k].shape
            # a number for a vector field (eps_alpha) is that number in every component
            if len(shape) == 1 and not np.ndim(v):
                values[k] = np.full(shape, float(v))
            else:
                values[k] = np.asarray(v, dtype=float) if np.ndim(v) else float(v)
        return Config(self.path, values, self.n, dict(self.bounds), dict(self.plant), self.raw,
                      dict(self.limits), self.motors, dict(self.runtime), drag, self.length_unit,
                      self.saturation_width)


def drag_matrix(d):
    """The drag extension's D as a 3x3 float array from 3 diagonal entries or a 3x3 matrix
    (shape only: positive semi-definiteness is vtolgen/validation.py's)."""
    a = np.asarray(d, dtype=float)
    if a.shape == (3,):
        return np.diag(a)
    if a.shape == (3, 3):
        return a.copy()
    raise ConfigError(f"drag: expected 3 diagonal entries or a 3x3 matrix, got shape {a.shape}")


def _type_name(value):
    for t, name in ((_Overflow, "an overflowing number"), (bool, "a boolean"), (str, "a string"),
                    (int, "an integer"), (float, "a number"), (list, "an array"),
                    (dict, "a table")):
        if isinstance(value, t):
            return name
    return type(value).__name__


class _Overflow(str):
    """A TOML float literal beyond the double range (tomllib would read it as inf)."""


def _parse_float(text):
    x = float(text)
    if math.isinf(x) and text.lstrip("+-").lower() != "inf":
        return _Overflow(text)
    return x


def _leaves(value, shape, name, expected):
    """The numbers of a (nested) TOML array of the given shape; a bool or string is not a
    number."""
    if not shape:
        if isinstance(value, _Overflow):
            raise ConfigError(f"{name}: overflow: {value} is beyond the double range "
                              f"(largest 1.8e308)")
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            raise ConfigError(f"{name}: expected {expected}, got {_type_name(value)} {value!r}")
        return [float(value)]
    if not isinstance(value, list) or len(value) != shape[0]:
        raise ConfigError(f"{name}: expected {expected}, got {_type_name(value)} {value!r}")
    return [x for v in value for x in _leaves(v, shape[1:], name, expected)]


def _check(section, key, value, shape, kind, path="<config>"):
    name = f"{path}: {section}.{key}"
    table_value = value
    if kind == "bool":
        if not isinstance(value, bool):
            raise ConfigError(f"{name}: expected true or false, got {_type_name(value)} {value!r}")
        return value
    if kind == "str":
        if not isinstance(value, str):
            raise ConfigError(f"{name}: expected a string, got {_type_name(value)} {value!r}")
        return value
    if kind == "margins":
        # one number (the paper's single margin) or one per estimate
        expected = f"a number or {shape[0]} numbers (theta1_hat, theta2_hat, theta3_hat)"
        if not isinstance(value, list):
            value = [value] * shape[0]
        arr = np.array(_leaves(value, tuple(shape), name, expected), dtype=float)
        if not np.all(np.isfinite(arr)):
            raise ConfigError(f"{name}: expected finite numbers, got {table_value!r}")
        return arr
    if kind == "int":
        if isinstance(value, bool) or not isinstance(value, int) or value < 0:
            raise ConfigError(f"{name}: expected a non-negative integer, got "
                              f"{_type_name(value)} {value!r}")
        return value
    if shape is None:  # the drag extension's D: 3 numbers (the diagonal) or a 3x3 matrix
        is_matrix = isinstance(value, list) and len(value) == 3 and \
            all(isinstance(row, list) for row in value)
        try:
            return drag_matrix(_check(section, key, value, (3, 3) if is_matrix else (3,), kind,
                                      path))
        except ConfigError as e:
            got = str(e).split(", got ", 1)[-1]
            raise ConfigError(f"{path}: {section}.{key}: expected 3 numbers (the diagonal of D, "
                              f"1/s) or a 3x3 matrix of numbers, got {got}") from None
    expected = ("a number" if not shape else
                f"{shape[0]} numbers" if len(shape) == 1 else
                f"a {shape[0]}x{shape[1]} matrix of numbers (a list of {shape[0]} rows)")
    arr = np.array(_leaves(value, tuple(shape), name, expected), dtype=float).reshape(shape)
    if not np.all(np.isfinite(arr)):
        raise ConfigError(f"{name}: expected finite numbers, got {value!r}")
    return float(arr) if not shape else arr


def parse(data, path="<config>"):
    if not isinstance(data, dict):
        raise ConfigError(f"{path}: top level must be a table")
    for section in data:
        if section not in SCHEMA and section not in OPTIONAL_SECTIONS:
            raise ConfigError(f"{path}: unknown section [{section}] (expected one of "
                              f"{', '.join((*SCHEMA, *OPTIONAL_SECTIONS))})")
    out = {}
    for section, keys in SCHEMA.items():
        table = data.get(section)
        if not isinstance(table, dict):
            raise ConfigError(f"{path}: missing section [{section}]")
        for key in table:
            if key not in keys and key not in OPTIONAL.get(section, {}) \
                    and f"{section}.{key}" not in OPTIONAL:
                raise ConfigError(f"{path}: unknown key {section}.{key}")
        for key, (shape, kind) in keys.items():
            if key not in table:
                raise ConfigError(f"{path}: missing key {section}.{key}")
            out[(section, key)] = _check(section, key, table[key], shape, kind, path)
    values = {k: out[(sec, k)] for k, sec in CONFIG_KEYS.items()}
    limits, motors, runtime = _optional(data, path)
    drag = limits.pop("drag", None)   # the drag extension's D, not an actuator limit
    width = _saturation_width(data, path)
    cfg = Config(str(path), values, out[("projection", "n")],
                 {k: out[("bounds", k)] for k in SCHEMA["bounds"]},
                 {k: out[("plant", k)] for k in SCHEMA["plant"]}, data, limits, motors, runtime,
                 drag, saturation_width=width)
    # the limits against the vehicle (hover inside the range) are a physical requirement,
    # checked with the runtime's rules and status codes by vtolgen/validation.py
    return cfg


def _optional_table(data, section, path):
    """The checked optional keys of one table (dotted section: a sub-table)."""
    table = data
    for part in section.split("."):
        table = table.get(part) if isinstance(table, dict) else None
    if table is None:
        return None
    if not isinstance(table, dict):
        raise ConfigError(f"{path}: {section} must be a table")
    keys = OPTIONAL[section]
    got = {}
    for key, value in table.items():
        if key in keys:
            got[key] = _check(section, key, value, *keys[key], path)
        elif section in OPTIONAL_SECTIONS or "." in section:
            raise ConfigError(f"{path}: unknown key {section}.{key}")
    return got


def _saturation_width(data, path):
    """[gains] saturation_width (the length-unit extension, derive/units.py): a finite number
    of metres > 0; absent: 1, the paper's widths."""
    from .units import check_unit
    got = _optional_table(data, "gains", path) or {}
    w = got.get("saturation_width", 1.0)
    try:
        return check_unit(w, f"{path}: gains.saturation_width")
    except ValueError as e:
        raise ConfigError(f"{e} (the width of z (29) and phi (30); 1: the paper's)") from None


def _optional(data, path):
    """(explicit limits, MotorModel or None, [runtime] keys) of the optional part."""
    limits = _optional_table(data, "vehicle", path) or {}
    motors = _optional_table(data, "vehicle.motors", path)
    if motors is not None:
        for key in MOTORS_REQUIRED:
            if key not in motors:
                raise ConfigError(f"{path}: missing key vehicle.motors.{key}")
        try:
            motors = MotorModel(**motors)
            motors.validate()
        except LimitsError as e:
            raise ConfigError(f"{path}: {e}") from None
    runtime = _optional_table(data, "runtime", path) or {}
    for key in ("dt_max", "rate_hz"):
        if key in runtime and not runtime[key] > 0:
            raise ConfigError(f"{path}: runtime.{key}: expected a number > 0, got "
                              f"{runtime[key]!r}")
    if "delay" in runtime and not runtime["delay"] >= 0:
        raise ConfigError(f"{path}: runtime.delay: expected a number >= 0, got "
                          f"{runtime['delay']!r}")
    return limits, motors, runtime


def load(path):
    path = Path(path)
    try:
        text = path.read_text()
    except OSError as e:
        raise ConfigError(f"{path}: cannot read ({e.strerror})") from None
    try:
        data = tomllib.loads(text, parse_float=_parse_float)
    except tomllib.TOMLDecodeError as e:
        raise ConfigError(f"{path}: invalid TOML: {e}") from None
    return parse(data, path)
