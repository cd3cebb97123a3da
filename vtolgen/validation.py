"""One validation for every front-end (eval, sim, gains, bench, export): the rules of the C
runtime (runtime/vtolgen_runtime.h, section 5; runtime/vtolgen_runtime.c `validate` and the
step guards), in Python, with the same status names, the same order and the same messages.

    from vtolgen import validation
    validation.check_config(cfg, precision="double")     # raises ValidationError
    validation.check_step_inputs(x, est, ref, cfg)       # ERR_STATE, ERR_SETPOINT, ...
    validation.check_generated(cfg, generated_dir, "vtolgen sim")   # GenerationMismatch
    cfg = validation.load_config(path, precision)        # load + check: what a command calls
    except validation.ERRORS as e: print(f"vtolgen CMD: {e}", file=sys.stderr); return 2

A ValidationError carries `.status` (the C name, "ERR_MASS", ...) and `.where` (the file and
`section.key`, or the input key). The C runtime stays the reference: a test runs every bad
value through both and checks that they name the same status.

Rules that exist only here, because the C cannot see them:
  ERR_PROJECTION_N  projection.n >= 1. n is structural (fixed at generation). With n = 0, eta1
                    of (25) is (||theta||^2 - delta^2)^1, whose derivative jumps at the ball's
                    edge, so theta_hat' of (22) is only C^0; Omega_d of (56) contains mu_d',
                    hence theta1_hat', and the backstepping differentiates Omega_d once more
                    ((65): Omega_d' needs theta1_hat''): Section IV's C^n property with n >= 1
                    is what makes (65) exist.
  ERR_ESTIMATES     (also a C code: a non-finite estimate) for `vtolgen eval`, which takes the
                    estimates as input, also an estimate outside its projection ball
                    ||theta_i_hat|| <= delta_i + eps_alpha[i] (Section IV): the runtime never holds
                    one (its adaptation clips into the ball), the theorem says nothing there.
"""
import json
import math
from pathlib import Path

import numpy as np

# --- the status codes of runtime/vtolgen_runtime.h: name -> (value, requirement) -----------
# The requirement texts are the comments of the enum (tests/test_cli_validation.py compares).
STATUS = {
    "OK": (0, "no error"),
    "ERR_NULL": (1, "a NULL pointer argument"),
    "ERR_MASS": (10, "m > 0, finite"),
    "ERR_GRAVITY": (11, "g > 0, finite"),
    "ERR_INERTIA": (12, "I_b = I_b^T > 0 (Cholesky), finite; diagonal for a --diagonal build"),
    "ERR_K1": (13, "k_1 > 0 (35)"),
    "ERR_KV": (14, "k_v > 0 (35)"),
    "ERR_K_THETA": (15, "k_theta > 0 (28)"),
    "ERR_GAMMA_V": (16, "Gamma_v = Gamma_v^T > 0 (35); diagonal for a --diagonal build"),
    "ERR_K_Q": (17, "K_q = K_q^T > 0 (56); diagonal for a --diagonal build"),
    "ERR_K_W": (18, "K_w = K_w^T > 0 (68); diagonal for a --diagonal build"),
    "ERR_GAMMA_Q": (19, "gamma_q > 0 (48)"),
    "ERR_GAMMA_THETA1": (20, "gamma_theta1 > 0 (48)"),
    "ERR_GAMMA_THETA2": (21, "gamma_theta2 > 0 (66)"),
    "ERR_GAMMA_THETA3": (22, "gamma_theta3 > 0 (66)"),
    "ERR_DELTA_A": (23, "0 < delta_a < g (Assumption 2)"),
    "ERR_DELTA_B": (24, "delta_b > 0 (Assumption 2)"),
    "ERR_EPS_ALPHA": (25, "eps_alpha[i] > 0 (24), all three margins"),
    "ERR_DELTA_ALPHA": (26, "delta_alpha > 0 (26), delta_alpha^2 not subnormal"),
    "ERR_DELTA_R": (27, "delta_r > 0, finite (Assumption 1)"),
    "ERR_DELTA_RZ": (28, "0 < delta_rz < g, finite (Assumption 1)"),
    "ERR_MU_D3_BAR": (29, "mu_d3_bar of (59) < g"),
    "ERR_DT_MAX": (30, "dt_max > 0, finite"),
    "ERR_DERIVED": (31, "a derived constant (K_p, k_alpha (24), ...) is not finite in "
                        "vtolgen_real (e.g. k_alpha overflows float)"),
    "ERR_THRUST_LIMITS": (32, "extension: 0 <= thrust_min < m g < thrust_max (or thrust_max 0 / "
                              "+Inf: off), not NaN"),
    "ERR_TORQUE_LIMITS": (33, "extension: torque_max[i] >= 0 (0 / +Inf: off), not NaN"),
    "ERR_DRAG": (34, "extension: the drag D finite, D + D^T positive semi-definite "
                     "(principal minors >= 0)"),
    "ERR_NOT_INITIALIZED": (40, "init never succeeded on this object"),
    "ERR_DT": (41, "dt not finite, dt <= 0 or dt > dt_max"),
    "ERR_STATE": (42, "a state component non-finite or |x| > VTOLGEN_RT_INPUT_MAX"),
    "ERR_SETPOINT": (43, "a setpoint component non-finite or |x| > VTOLGEN_RT_INPUT_MAX"),
    "ERR_QUAT_NORM": (44, "| ||q|| - 1 | > VTOLGEN_RT_QUAT_TOL (within it q is normalized)"),
    "ERR_SINGULAR": (45, "the extraction singularity (13): u_t or c_1 <= "
                         "VTOLGEN_RT_SINGULAR_TOL * g"),
    "ERR_OUTPUT": (46, "a generated output, or an updated estimate, is not finite"),
    "ERR_ESTIMATES": (50, "a non-finite estimate"),
    "ERR_DELTA_H": (60, "extension: the hemisphere hysteresis delta_h in (0, 1] "
                        "(1: the paper's law)"),
    "ERR_LENGTH_UNIT": (70, "extension: a length unit c that is not finite and > 0, or whose "
                            "square is not a normal number"),
}
# Python-only (the C never sees them; no numeric value)
PY_STATUS = {
    "ERR_PROJECTION_N": "projection.n >= 1: with n = 0 theta_hat' of (22) is only C^0 and "
                        "Omega_d' of (65) does not exist at the projection ball's edge",
}

# thresholds of the header (section 5), per precision
INPUT_MAX = 1e6          # VTOLGEN_RT_INPUT_MAX
QUAT_TOL = 1e-3          # VTOLGEN_RT_QUAT_TOL
SYM_TOL = 1e-6           # VTOLGEN_RT_SYM_TOL
SINGULAR_TOL = {"double": 1e-9, "float": 1e-4}    # VTOLGEN_RT_SINGULAR_TOL
DTYPES = {"double": np.float64, "float": np.float32}

# CONFIG field -> TOML section (derive/config.py's CONFIG_KEYS plus the runtime fields)
_SECTION = {"mass": "vehicle", "gravity": "vehicle", "inertia": "vehicle",
            "delta_a": "projection", "delta_b": "projection", "eps_alpha": "projection",
            "delta_alpha": "projection", "delta_r": "bounds", "delta_rz": "bounds"}
# the order of runtime/vtolgen_runtime.c `validate`: (field, status, kind)
_ORDER = [("mass", "ERR_MASS", "pos"), ("gravity", "ERR_GRAVITY", "pos"),
          ("inertia", "ERR_INERTIA", "spd"), ("k1", "ERR_K1", "pos"), ("kv", "ERR_KV", "pos"),
          ("k_theta", "ERR_K_THETA", "pos"), ("Gamma_v", "ERR_GAMMA_V", "spd"),
          ("K_q", "ERR_K_Q", "spd"), ("K_w", "ERR_K_W", "spd"),
          ("gamma_q", "ERR_GAMMA_Q", "pos"), ("gamma_theta1", "ERR_GAMMA_THETA1", "pos"),
          ("gamma_theta2", "ERR_GAMMA_THETA2", "pos"),
          ("gamma_theta3", "ERR_GAMMA_THETA3", "pos"), ("delta_a", "ERR_DELTA_A", "below_g"),
          ("delta_b", "ERR_DELTA_B", "pos"), ("eps_alpha", "ERR_EPS_ALPHA", "pos_all"),
          ("delta_alpha", "ERR_DELTA_ALPHA", "pos"), ("delta_r", "ERR_DELTA_R", "pos"),
          ("delta_rz", "ERR_DELTA_RZ", "rz")]


class ValidationError(ValueError):
    """A value the runtime refuses. str(): '<where>: <STATUS>: <what> (<requirement>)'."""

    def __init__(self, status, what, where=None, requirement=None):
        """requirement: the rule broken, when it is not the one the status's table names
        (ERR_ESTIMATES is the C code of a non-finite estimate; eval also refuses one outside
        its ball under it)."""
        self.status, self.what, self.where = status, what, where
        self.requirement = requirement
        req = requirement or (STATUS[status][1] if status in STATUS else PY_STATUS.get(status))
        text = f"{status}: {what}" + (f" (requirement: {req})" if req else "")
        super().__init__(f"{where}: {text}" if where else text)


class GenerationMismatch(ValueError):
    """The generated code given cannot run this config (another n, another derive/)."""


def section_key(field):
    """'vehicle.mass', 'gains.k1', ... for a CONFIG field or delta_r / delta_rz."""
    return f"{_SECTION.get(field, 'gains')}.{field}"


def _show(x):
    a = np.asarray(x, dtype=np.float64)
    return f"{float(a):.6g}" if a.ndim == 0 else np.array2string(a, precision=6, separator=", ")


def _symmetric_positive_definite(A, dtype):
    """runtime/vtolgen_runtime.c symmetric_positive_definite, in `dtype`: None when it passes,
    else the reason."""
    A = np.asarray(A, dtype=dtype)
    if not np.all(np.isfinite(A)):
        return "not finite"
    amax = np.max(np.abs(A))
    if not np.all(np.abs(A - A.T) <= dtype(SYM_TOL) * amax):
        return "not symmetric"
    s = dtype(0.5) * (A + A.T)
    piv = dtype(64.0) * np.finfo(dtype).eps * amax
    d0 = s[0, 0]
    if not d0 > piv:
        return "not positive definite"
    d0 = np.sqrt(d0)
    l10, l20 = s[1, 0] / d0, s[2, 0] / d0
    d1 = s[1, 1] - l10 * l10
    if not d1 > piv:
        return "not positive definite"
    d1 = np.sqrt(d1)
    l21 = (s[2, 1] - l20 * l10) / d1
    d2 = s[2, 2] - l20 * l20 - l21 * l21
    return None if d2 > piv else "not positive definite"


def _in_precision(value, dtype):
    """The value as the runtime holds it (a float build converts every parameter to float):
    a finite double beyond the float range is an overflow."""
    with np.errstate(over="ignore"):
        v = np.asarray(value, dtype=np.float64).astype(dtype)
    big = np.isfinite(np.asarray(value, dtype=np.float64)) & ~np.isfinite(v)
    return v, bool(np.any(big))


def projection_n_ok(n):
    return isinstance(n, int) and not isinstance(n, bool) and n >= 1


def check_projection_n(n, where=None):
    if not projection_n_ok(n):
        raise ValidationError("ERR_PROJECTION_N", f"n = {n!r}", where)


def mu_d3_bar_59(values, delta_rz, dtype=np.float64):
    """(59): mu_d3_bar = k_1 ||z^T Gamma_v^-1|| + k_v + 2 k_theta + delta_a + delta_rz + eps_alpha,
    k_1 ||z^T Gamma_v^-1|| being the third row of K_p = k_1 Gamma_v^-1 (as the runtime), and
    eps_alpha the margin of theta1_hat (eps_alpha[0]): (58)-(59) bound ||theta1_hat|| in mu_d."""
    v = {k: np.asarray(values[k], dtype=dtype) for k in ("k1", "Gamma_v", "kv", "k_theta",
                                                         "delta_a", "eps_alpha")}
    with np.errstate(all="ignore"):
        try:
            row = (v["k1"] * np.linalg.inv(v["Gamma_v"].astype(np.float64))[2, :]).astype(dtype)
        except np.linalg.LinAlgError:
            return dtype(np.nan)
        return dtype(np.linalg.norm(row)) + v["kv"] + dtype(2) * v["k_theta"] + v["delta_a"] \
            + dtype(delta_rz) + v["eps_alpha"].reshape(-1)[0]


def derived_constants(values, n):
    """The derived constants (DERIVED of derive/params.py) in double, by the one definition
    (derive/params.py derived_constants), evaluated with CasADi."""
    import casadi as ca
    from vtolgen.derive.params import CONFIG, DERIVED, derived_constants
    flat, sym = CONFIG.sym("cfg")
    fn = ca.Function("derived", [flat], [DERIVED.flatten_sx(derived_constants(sym, n))])
    return np.asarray(fn(CONFIG.pack(values))).reshape(-1)


def _unit_note(c):
    return (f" [in the length unit of gains.saturation_width = {c:g} m, where the runtime "
            f"checks it: lengths, velocities and accelerations / {c:g}, torques and inertia "
            f"/ {c:g}^2]")


def check_config(cfg, precision="double", dt_max=None, where=None):
    """Every parameter requirement of the runtime (vtolgen_rt_init), in its order; raises the
    first ValidationError. cfg: a derive.config.Config. dt_max: checked when given (only the
    runtime in the loop has one). precision: 'double' or 'float' (the float build holds every
    parameter in float: a value beyond its range is reported as an overflow)."""
    dtype = DTYPES[precision]
    path = where or getattr(cfg, "path", None)
    c = getattr(cfg, "saturation_width", 1.0)
    if c != 1.0:
        # the length-unit extension (derive/units.py): the runtime is initialized in the unit
        # c (vtolgen_units_params), so its rules apply there; the message says so
        from vtolgen.derive.units import in_flight_unit
        try:
            check_config(in_flight_unit(cfg), precision, dt_max, where)
        except ValidationError as e:
            raise ValidationError(e.status, e.what + _unit_note(c), e.where,
                                  e.requirement) from None
        return cfg
    check_projection_n(cfg.n, f"{path}: projection.n" if path else "projection.n")
    vals = dict(cfg.values)
    vals["delta_r"], vals["delta_rz"] = cfg.bounds["delta_r"], cfg.bounds["delta_rz"]
    held = {}
    for field, status, kind in _ORDER:
        w = f"{path}: {section_key(field)}" if path else section_key(field)
        v, overflow = _in_precision(vals[field], dtype)
        if overflow:
            raise ValidationError(status, f"overflow: {_show(vals[field])} does not fit in "
                                          f"{precision} (largest {np.finfo(dtype).max:.3g})", w)
        held[field] = v
        g = held.get("gravity")
        bad = None
        if kind == "pos" and not (np.isfinite(v) and v > 0):
            bad = f"{field} = {_show(v)}"
        elif kind == "spd":
            why = _symmetric_positive_definite(v, dtype)
            if why:
                bad = f"{field} = {_show(v)} is {why}"
        elif kind == "below_g" and not (np.isfinite(v) and v > 0 and v < g):
            bad = f"{field} = {_show(v)}, g = {_show(g)}"
        elif kind == "pos_all" and not np.all(np.isfinite(v) & (v > 0)):
            bad = f"{field} = {_show(v)}"
        elif kind == "nonneg" and not (np.isfinite(v) and v >= 0):
            bad = f"{field} = {_show(v)}"
        elif kind == "rz" and not (np.isfinite(v) and v > 0 and v < g):
            bad = f"{field} = {_show(v)}, g = {_show(g)}"
        if bad:
            raise ValidationError(status, bad, w)
    if getattr(cfg, "drag", None) is not None:   # extension; C: before the derivation
        check_drag(cfg.drag, dtype, f"{path}: vehicle.drag" if path else "vehicle.drag")
    g = held["gravity"]
    mu3 = mu_d3_bar_59(held, held["delta_rz"], dtype)
    if not mu3 < g:
        raise ValidationError(
            "ERR_MU_D3_BAR", f"mu_d3_bar = k_1 ||z^T Gamma_v^-1|| + k_v + 2 k_theta + delta_a + "
            f"delta_rz + eps_alpha[0] = {float(mu3):.6g} >= g = {float(g):.6g} (lower k1, kv, "
            f"k_theta, delta_a, delta_rz or eps_alpha[0], the margin of theta1_hat)", f"{path}: (59)" if path else "(59)")
    if dt_max is None:
        dt_max = (getattr(cfg, "runtime", None) or {}).get("dt_max")
    if dt_max is not None and not (math.isfinite(dt_max) and dt_max > 0):
        raise ValidationError("ERR_DT_MAX", f"dt_max = {dt_max!r}",
                              f"{path}: runtime.dt_max" if path else "runtime.dt_max")
    from vtolgen.derive.params import DERIVED
    with np.errstate(all="ignore"):
        par = derived_constants(cfg.values, cfg.n).astype(dtype)
    if not np.all(np.isfinite(par)):
        bad = [f.name for f in DERIVED.fields
               if not np.all(np.isfinite(DERIVED.unpack(par)[f.name]))]
        raise ValidationError("ERR_DERIVED", f"{', '.join(bad)} overflow {precision} (k_alpha_i: "
                              f"k_alpha of (24), 1 / (2 (eps_i^2 + 2 eps_i delta_i)^(n+1)"
                              f" delta_i^2), eps_i = eps_alpha[i])", path)
    if not DERIVED.unpack(par)["delta_alpha_sq"] >= np.finfo(dtype).tiny:
        raise ValidationError("ERR_DELTA_ALPHA", f"delta_alpha^2 = "
                              f"{float(DERIVED.unpack(par)['delta_alpha_sq']):.3g} underflows {precision}",
                              f"{path}: projection.delta_alpha" if path else None)
    _check_limits(cfg, path)
    return cfg


def drag_psd(D, dtype=np.float64):
    """runtime/vtolgen_runtime.c drag_positive_semidefinite, in `dtype`: every entry finite and
    every principal minor of S = (D + D^T) / 2 >= 0 (S positive semi-definite), no tolerance."""
    D = np.asarray(D, dtype=dtype)
    if not np.all(np.isfinite(D)):
        return False
    h = dtype(0.5)
    s = [[h * (D[i, j] + D[j, i]) for j in range(3)] for i in range(3)]
    if not (s[0][0] >= 0 and s[1][1] >= 0 and s[2][2] >= 0):
        return False
    m01 = s[0][0] * s[1][1] - s[0][1] * s[0][1]
    m02 = s[0][0] * s[2][2] - s[0][2] * s[0][2]
    m12 = s[1][1] * s[2][2] - s[1][2] * s[1][2]
    if not (m01 >= 0 and m02 >= 0 and m12 >= 0):
        return False
    det = (s[0][0] * m12 - s[0][1] * (s[0][1] * s[2][2] - s[1][2] * s[0][2])
           + s[0][2] * (s[0][1] * s[1][2] - s[1][1] * s[0][2]))
    return bool(np.isfinite(det) and det >= 0)


def check_drag(D, dtype=np.float64, where="vehicle.drag"):
    """The drag extension's D (derive/chain.py): ERR_DRAG unless drag_psd (C: vtolgen_rt_init
    of a drag build)."""
    v, overflow = _in_precision(D, dtype)
    if overflow or not drag_psd(v, dtype):
        raise ValidationError("ERR_DRAG", f"drag = {_show(D)}" + (" overflows" if overflow else ""),
                              where)


def off_diagonal(cfg):
    """The first off-diagonal entry that is not zero among the matrices a diagonal generation
    holds diagonal (derive/generate.py DIAGONAL_CONFIG), as (field, i, j, value), or None."""
    from vtolgen.derive.generate import DIAGONAL_CONFIG
    for name in DIAGONAL_CONFIG:
        A = np.asarray(cfg.values[name], dtype=np.float64).reshape(3, 3)
        for i in range(3):
            for j in range(3):
                if i != j and A[i, j] != 0.0:
                    return name, i, j, float(A[i, j])
    return None


def check_diagonal(cfg):
    """A config for a diagonal generation (`vtolgen generate --diagonal`): the status the
    runtime built from one gives (vtolgen_rt_init: the matrix's own status) for an off-diagonal
    entry that is not zero."""
    bad = off_diagonal(cfg)
    if bad is not None:
        name, i, j, v = bad
        status = {k: st for k, st, _ in _ORDER}[name]
        raise ValidationError(status, f"{name}[{i}][{j}] = {v!r} is not zero, and a diagonal "
                              f"build reads no off-diagonal entry", f"{cfg.path}: {section_key(name)}")


def _check_limits(cfg, path):
    """The actuator limits (extension beyond the paper; header section 8) against the vehicle,
    by derive/actuators.py actuator_limits, the one definition every consumer uses."""
    from vtolgen.derive.actuators import LimitsError, actuator_limits
    try:
        actuator_limits(cfg)
    except LimitsError as e:
        text = str(e)
        status = "ERR_TORQUE_LIMITS" if "torque" in text.split(":")[0] else "ERR_THRUST_LIMITS"
        key, _, what = text.partition(": ")
        raise ValidationError(status, what, f"{path}: {key}" if path else key) from None


# --- the inputs of one step (eval) ----------------------------------------------------------

STATE_KEYS = (("p", 3), ("v", 3), ("q", 4), ("omega", 3))
SETPOINT_KEYS = tuple((f"ref[{k}]", 3) for k in range(5)) + (("psi", 3),)  # psi: the heading
ESTIMATE_KEYS = (("theta1", 3), ("theta2", 3), ("theta3", 3))


def _bounded(vec, keys, status, where, precision):
    i = 0
    for key, n in keys:
        for j in range(n):
            x = float(vec[i])
            if not (abs(x) <= INPUT_MAX):
                over = (" (beyond the float range: an overflow in a float build)"
                        if precision == "float" and math.isfinite(x)
                        and abs(x) > float(np.finfo(np.float32).max) else "")
                raise ValidationError(status, f"{key}[{j}] = {x:.6g}: "
                                      + ("not finite" if not math.isfinite(x)
                                         else f"|x| > {INPUT_MAX:g}") + over, where)
            i += 1


def check_step_inputs(x, est, ref, cfg, precision="double", where=None):
    """The step guards of vtolgen_rt_step on one evaluation point, in their order (ERR_STATE,
    ERR_SETPOINT, ERR_QUAT_NORM), then the estimates (ERR_ESTIMATES: finite and inside their
    balls). Returns x with q normalized, as the runtime does."""
    from vtolgen.derive import units
    x, est, ref = (np.asarray(a, dtype=np.float64) for a in (x, est, ref))
    c = units.flight_unit(cfg)
    if c != 1.0:
        # the length-unit extension: vtolgen_units_step's guards see the scaled inputs
        u = units.LengthUnit(c)
        try:
            xu = check_step_inputs(u.state_in(x), u.estimates_in(est), u.reference_in(ref),
                                   units.in_flight_unit(cfg), precision, where)
        except ValidationError as e:
            raise ValidationError(e.status, e.what + _unit_note(c), e.where,
                                  e.requirement) from None
        x = x.copy()
        x[6:10] = xu[6:10]
        return x
    _bounded(x, STATE_KEYS, "ERR_STATE", where, precision)
    _bounded(ref, SETPOINT_KEYS, "ERR_SETPOINT", where, precision)
    qn = math.sqrt(float(np.sum(x[6:10] ** 2)))
    if not abs(qn - 1.0) <= QUAT_TOL:
        raise ValidationError("ERR_QUAT_NORM", f"q: ||q|| = {qn:.6g}", where)
    x = x.copy()
    x[6:10] *= 1.0 / qn   # one division, four products: the operations of the runtime
    if not np.all(np.isfinite(est)):
        raise ValidationError("ERR_ESTIMATES", "an estimate is not finite", where)
    for (key, _), bound, k in zip(ESTIMATE_KEYS, units.si_projection_bounds(cfg), range(3)):
        nrm = float(np.linalg.norm(est[3 * k:3 * k + 3]))
        if not nrm <= bound:
            raise ValidationError("ERR_ESTIMATES", f"||{key}|| = {nrm:.6g} > delta + eps_alpha "
                                  f"= {bound:.6g}: outside its projection ball (Section IV; the "
                                  f"runtime's adaptation never leaves it)", where,
                                  requirement="each estimate inside its projection ball")
    return x


# --- the generated code against the config --------------------------------------------------

def generate_hint(cfg_path):
    return (f"generate code for it with `vtolgen generate --config {cfg_path} --out DIR` and "
            f"pass `--generated DIR`")


def check_generated(cfg, generated_dir, user="vtolgen"):
    """Refuse a config the generated code in `generated_dir` cannot run: another projection
    order n, the drag extension on one side only (structural: a config with [vehicle] drag
    needs a drag build, a drag build a config with D), a config with an off-diagonal entry
    for a diagonal build (`vtolgen generate --diagonal`), or code generated from another version
    of derive/. Returns the manifest. `user` (who needs the code) is for the caller's message;
    the text says what to run."""
    from vtolgen.derive.generate import derivation_hash
    gdir = Path(generated_dir)
    mpath = gdir / "manifest.json"
    try:
        man = json.loads(mpath.read_text())
    except (OSError, ValueError) as e:
        raise GenerationMismatch(f"{gdir} holds no readable manifest.json "
                                 f"({getattr(e, 'strerror', None) or e}); "
                                 f"{generate_hint(cfg.path)}") from None
    if man.get("projection_n") != cfg.n:
        raise GenerationMismatch(
            f"{cfg.path}: projection.n = {cfg.n}, but {gdir} was generated for "
            f"n = {man.get('projection_n')} (n is structural: it sets the degree of eta1 (25)); "
            f"{generate_hint(cfg.path)}")
    want, have = getattr(cfg, "drag", None) is not None, bool(man.get("extensions", {}).get("drag"))
    if want != have:
        raise GenerationMismatch(
            f"{cfg.path}: " + ("vehicle.drag is set (the drag extension)" if want else
                               "no vehicle.drag") + f", but {gdir} was generated "
            + ("without" if want else "with") + " the drag extension (structural: it changes the "
            f"design model and the config struct); {generate_hint(cfg.path)}")
    bad = off_diagonal(cfg) if man.get("diagonal_matrices") else None
    if bad is not None:
        name, i, j, v = bad
        raise GenerationMismatch(
            f"{cfg.path}: {section_key(name)}[{i}][{j}] = {v!r}, but {gdir} was generated for "
            f"diagonal {', '.join(man['diagonal_matrices'])} (`vtolgen generate --diagonal`: "
            f"it reads no off-diagonal entry); generate code for this config with `vtolgen "
            f"generate --config {cfg.path} --out DIR` (without --diagonal) and pass "
            f"`--generated DIR`")
    if man.get("derivation_sha256") != derivation_hash():
        raise GenerationMismatch(
            f"{gdir} was generated from another version of derive/ (derivation hash "
            f"{str(man.get('derivation_sha256'))[:12]}, this derive/ "
            f"{derivation_hash()[:12]}); regenerate it with `vtolgen generate --config "
            f"{cfg.path} --out {gdir}`")
    return man


# --- what a command calls -------------------------------------------------------------------

def _errors():
    from vtolgen.derive.config import ConfigError
    return (ConfigError, ValidationError, GenerationMismatch)


def load_config(path, precision="double", dt_max=None):
    """Read a config TOML (types and structure: derive/config.py) and check it with the
    runtime's rules (check_config). Raises one of ERRORS, whose text is the whole message."""
    from vtolgen.derive import config as config_mod
    return check_config(config_mod.load(path), precision, dt_max)


def __getattr__(name):
    if name == "ERRORS":     # (ConfigError, ValidationError, GenerationMismatch), lazily
        return _errors()
    raise AttributeError(name)
