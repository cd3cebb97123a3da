"""`vtolgen eval`: evaluate the controller on JSON lines from stdin, JSON lines to stdout.

The input and output formats, the checks and the exit codes are in EPILOG below (what
`vtolgen eval --help` prints). The config and every line are validated with the runtime's
rules (vtolgen/validation.py): a line the runtime's step would refuse, or a malformed line,
stops the run with its line number, the status name and the key on stderr, exit status 2.
"""
import json
import math
import sys

import numpy as np

from vtolgen import validation
from vtolgen.paths import DEFAULT_CONFIG
from vtolgen.derive import chain
from vtolgen.derive import config as config_mod

from vtolgen.verify.bindings.backends import SINGULAR_TOL, make_backend

QUAT_NORM_TOL = validation.QUAT_TOL   # |‖q‖ - 1| above this is refused; below, q is normalized
VECTOR_KEYS = [("p", 3), ("v", 3), ("q", 4), ("omega", 3),
               ("theta1", 3), ("theta2", 3), ("theta3", 3)]
OUTPUT_KEYS = ["u_t", "thrust", "torque", "theta1_dot", "theta2_dot", "theta3_dot", "q_d",
               "omega_d", "f_omega_d", "g_omega_d", "mu_d", "q_tilde"]

EPILOG = """\
input (stdin): one JSON object per line,
  {"p":[x,y,z], "v":[3], "q":[w,x,y,z], "omega":[3], "theta1":[3], "theta2":[3],
   "theta3":[3], "ref":[r, r', r'', r''', r'''']}     (ref: five lists of 3 numbers)
  SI units; p, v and ref in the world frame NED (z down); q scalar first, rotating body
  FRD -> world; omega in body FRD, rad/s; the estimates theta1, theta2 in m/s^2, theta3 in N m.
output (stdout): one JSON object per input line,
  {"status": "ok" or "singular", "u_t", "thrust", "torque", "theta1_dot", "theta2_dot",
   "theta3_dot", "q_d", "omega_d", "f_omega_d", "g_omega_d", "mu_d", "q_tilde"}
  (matrices row-major). "singular": the extraction singularity (13) (ERR_SINGULAR of the
  runtime); the numbers are then null, never NaN.
checks: the config and every line with the rules of the C runtime, named by its status codes
  (runtime/vtolgen_runtime.h): ERR_MASS ... ERR_MU_D3_BAR for the config; ERR_STATE,
  ERR_SETPOINT (a non-finite component or one above 1e6), ERR_QUAT_NORM (| ||q|| - 1 | > 1e-3;
  closer quaternions are normalized) for a line; ERR_ESTIMATES for an estimate outside its
  projection ball ||theta_i|| <= delta_i + eps_alpha[i]. A duplicate, missing or unknown key is
  refused too.
exit status: 0 every line evaluated; 2 a bad config or line (line number, status and key on
  stderr; the lines before it were answered), or generated code that cannot run the config.
example:
  vtolgen eval --backend casadi < cases.jsonl > outputs.jsonl"""


class InputError(ValueError):
    pass


class _Overflow(str):
    """A JSON number beyond the double range (json would read it as inf)."""


def _parse_float(text):
    x = float(text)
    return _Overflow(text) if math.isinf(x) else x


def _no_duplicates(pairs):
    seen = {}
    for k, v in pairs:
        if k in seen:
            raise InputError(f"duplicate key {k!r}")
        seen[k] = v
    return seen


def _vector(case, key, n, lineno):
    if key not in case:
        raise InputError(f"line {lineno}: missing key {key!r}")
    val = case[key]
    if not isinstance(val, list) or len(val) != n:
        raise InputError(f"line {lineno}: key {key}: expected a list of {n} numbers, got {val!r}")
    out = []
    for i, x in enumerate(val):
        if isinstance(x, _Overflow):
            raise InputError(f"line {lineno}: key {key}[{i}]: overflow: {x} is beyond the "
                             f"double range (largest 1.8e308)")
        if isinstance(x, bool) or not isinstance(x, (int, float)):
            raise InputError(f"line {lineno}: key {key}[{i}]: not a number: {x!r}")
        out.append(float(x))
    return out


def parse_case(line, lineno):
    """One JSON line -> (x, est, ref) flat vectors in the derive layouts. Structure only: the
    values are checked by validation.check_step_inputs."""
    try:
        case = json.loads(line, parse_constant=lambda c: float(c), parse_float=_parse_float,
                          object_pairs_hook=_no_duplicates)
    except json.JSONDecodeError as e:
        raise InputError(f"line {lineno}: invalid JSON: {e.msg} (column {e.colno})") from None
    except InputError as e:
        raise InputError(f"line {lineno}: {e}") from None
    if not isinstance(case, dict):
        raise InputError(f"line {lineno}: expected a JSON object")
    unknown = sorted(set(case) - {k for k, _ in VECTOR_KEYS} - {"ref", "psi"})
    if unknown:
        raise InputError(f"line {lineno}: unknown key {unknown[0]!r}")
    vals = {k: _vector(case, k, n, lineno) for k, n in VECTOR_KEYS}
    if "ref" not in case:
        raise InputError(f"line {lineno}: missing key 'ref'")
    ref = case["ref"]
    if not isinstance(ref, list) or len(ref) != 5:
        raise InputError(f"line {lineno}: key 'ref': expected 5 vectors [r, r', r'', r''', r''''], got {ref!r}")
    ref_flat = []
    for k, row in enumerate(ref):
        ref_flat += _vector({f"ref[{k}]": row}, f"ref[{k}]", 3, lineno)
    # the heading extension: optional, missing = 0 (lines written before it stay valid)
    ref_flat += _vector(case, "psi", 3, lineno) if "psi" in case else [0.0, 0.0, 0.0]
    x = vals["p"] + vals["v"] + vals["q"] + vals["omega"]
    est = vals["theta1"] + vals["theta2"] + vals["theta3"]
    return np.array(x), np.array(est), np.array(ref_flat)


def format_result(y, g):
    o = chain.OUTPUTS.unpack(y)
    singular = (o["c1"] <= SINGULAR_TOL * g or o["u_t"] <= SINGULAR_TOL * g
                or not np.all(np.isfinite(y)))
    res = {"status": "singular" if singular else "ok"}
    for k in OUTPUT_KEYS:
        v = o[k]
        res[k] = None if singular else (np.asarray(v).tolist() if np.ndim(v) else float(v))
    return res


def add_arguments(p):
    p.epilog = EPILOG
    p.add_argument("--config", default=str(DEFAULT_CONFIG), metavar="FILE",
                   help="vehicle, gains and projection constants, TOML (default: "
                        "configs/default.toml)")
    p.add_argument("--backend", choices=["c", "casadi"], default="c",
                   help="c: the generated C through ctypes (default); casadi: the symbolic "
                        "CasADi Function (double only; any projection.n)")
    p.add_argument("--precision", choices=["double", "float"], default="double",
                   help="arithmetic of the c backend (default: double)")
    p.add_argument("--generated", metavar="DIR", default=None,
                   help="the generated C to evaluate: a folder written by `vtolgen generate "
                        "--config FILE --out DIR` (default: the committed generated/)")


def run(args, stdin=None, stdout=None):
    stdin, stdout = stdin or sys.stdin, stdout or sys.stdout
    generated = getattr(args, "generated", None)
    try:
        cfg = config_mod.load(args.config)
        validation.check_config(cfg, args.precision)
        backend = make_backend(cfg, args.backend, args.precision, generated=generated)
    except (config_mod.ConfigError, ValueError) as e:
        print(f"vtolgen eval: {e}", file=sys.stderr)
        return 2
    if stdin is sys.stdin and stdin.isatty():
        print("vtolgen eval: reading JSON lines from the terminal (one case per line, Ctrl-D "
              "ends; `vtolgen eval --help` shows the format)", file=sys.stderr)
    g = cfg.values["gravity"]
    for lineno, line in enumerate(stdin, 1):
        if not line.strip():
            continue
        try:
            x, est, ref = parse_case(line, lineno)
            x = validation.check_step_inputs(x, est, ref, cfg, args.precision,
                                             where=f"line {lineno}")
        except (InputError, validation.ValidationError) as e:
            print(f"vtolgen eval: {e}", file=sys.stderr)
            return 2
        stdout.write(json.dumps(format_result(backend.evaluate(x, est, ref), g)) + "\n")
    return 0
