"""`vtolgen eval` driven in-process for the tests: one case as the JSON line eval reads, and
one run of the command on some lines, with its exit status, its output lines parsed and what
it wrote to stderr."""
import io
import json
import sys
import types

from vtolgen.commands import eval as eval_cmd
from vtolgen.paths import DEFAULT_CONFIG


def case_json(x, est, ref):
    """The eval input line of a state x (p, v, Q, Omega), estimates est and reference ref."""
    return json.dumps({"p": list(x[0:3]), "v": list(x[3:6]), "q": list(x[6:10]),
                       "omega": list(x[10:13]), "theta1": list(est[0:3]), "theta2": list(est[3:6]),
                       "theta3": list(est[6:9]), "ref": [list(ref[3 * k:3 * k + 3]) for k in range(5)]})


def run_eval(lines, backend="c", precision="double", config=DEFAULT_CONFIG, generated=None):
    """(exit status, the output lines as dicts, stderr) of eval on `lines` (strings)."""
    args = types.SimpleNamespace(config=str(config), backend=backend, precision=precision,
                                 generated=generated)
    out, err = io.StringIO(), io.StringIO()
    old, sys.stderr = sys.stderr, err
    try:
        rc = eval_cmd.run(args, io.StringIO("\n".join(lines) + "\n"), out)
    finally:
        sys.stderr = old
    return rc, [json.loads(l) for l in out.getvalue().splitlines()], err.getvalue()
