"""`vtolgen eval`: the JSON-lines interface of docs/design.md, both backends, and bad input."""
import json
import math
import re
import subprocess
import sys

import numpy as np
import pytest

from vtolgen.paths import DEFAULT_CONFIG, ROOT
from vtolgen.commands import eval as eval_cmd
from helpers.eval_cli import case_json, run_eval


def flat(res):
    return np.concatenate([np.ravel(res[k]) for k in eval_cmd.OUTPUT_KEYS])


def test_backends_agree_on_every_case(cases):
    lines = [case_json(*c) for c in cases[:300]]
    rc_c, out_c, _ = run_eval(lines, "c")
    rc_a, out_a, _ = run_eval(lines, "casadi")
    assert rc_c == rc_a == 0 and len(out_c) == len(out_a) == 300
    for a, b in zip(out_c, out_a):
        assert a["status"] == b["status"] == "ok"
        assert set(a) == {"status", *eval_cmd.OUTPUT_KEYS}
        fa, fb = flat(a), flat(b)
        assert np.max(np.abs(fa - fb)) <= 1e-12 * max(1.0, np.max(np.abs(fb)))


def test_output_shapes_follow_design_md(cases):
    rc, out, _ = run_eval([case_json(*cases[0])], "c", "float")
    r = out[0]
    assert rc == 0 and np.shape(r["g_omega_d"]) == (3, 3) and len(r["q_d"]) == 4
    assert len(r["torque"]) == 3 and isinstance(r["u_t"], float)
    assert math.isclose(r["thrust"], r["u_t"] * 1.0, rel_tol=1e-6)  # default mass is 1 kg


def test_command_line_entry_point(cases):
    res = subprocess.run([sys.executable, "-m", "vtolgen.cli", "eval", "--backend", "casadi"],
                         input=case_json(*cases[1]) + "\n", capture_output=True, text=True, cwd=ROOT)
    assert res.returncode == 0, res.stderr
    assert json.loads(res.stdout)["status"] == "ok"


@pytest.mark.parametrize("mutate, expect", [
    (lambda d: "{not json", "line 2: invalid JSON"),
    (lambda d: json.dumps({k: v for k, v in d.items() if k != "omega"}), "line 2: missing key 'omega'"),
    (lambda d: json.dumps({**d, "p": [1, 2]}), "line 2: key p: expected a list of 3"),
    (lambda d: json.dumps({**d, "v": [0, "x", 0]}), "line 2: key v[1]: not a number"),
    (lambda d: json.dumps({**d, "theta2": [0, float("nan"), 0]}), "line 2: ERR_ESTIMATES: an estimate is not finite"),
    (lambda d: json.dumps({**d, "theta3": [0, 0, float("inf")]}), "line 2: ERR_ESTIMATES: an estimate is not finite"),
    (lambda d: json.dumps({**d, "omega": [0, 0, float("inf")]}), "line 2: ERR_STATE: omega[2] = inf: not finite"),
    (lambda d: json.dumps({**d, "q": [1.0, 0.1, 0, 0]}), "line 2: ERR_QUAT_NORM: q: ||q|| = 1.00499"),
    (lambda d: json.dumps({**d, "ref": d["ref"][:4]}), "line 2: key 'ref': expected 5 vectors"),
    (lambda d: json.dumps({**d, "ref": d["ref"][:4] + [[0, 0]]}), "line 2: key ref[4]: expected a list of 3"),
    (lambda d: json.dumps({**d, "extra": 1}), "line 2: unknown key 'extra'"),
    (lambda d: "[1, 2]", "line 2: expected a JSON object"),
])
@pytest.mark.parametrize("backend", ["c", "casadi"])
def test_bad_lines_are_rejected_with_line_and_key(cases, mutate, expect, backend):
    good = case_json(*cases[2])
    rc, out, err = run_eval([good, mutate(json.loads(good))], backend)
    assert rc == 2
    assert expect in err, err
    assert len(out) == 1  # the good first line was answered, nothing after the bad one


def test_singular_extraction_is_reported_not_nan(cfg):
    """mu_d = (0, 0, mu_d3 >= g) is the singular set L (13): force it with a huge r''."""
    x = np.r_[np.zeros(6), 1.0, 0, 0, 0, np.zeros(3)]
    ref = np.r_[np.zeros(6), 0, 0, 30.0, np.zeros(6)]
    rc, out, _ = run_eval([case_json(x, np.zeros(9), ref)], "c")
    assert rc == 0 and out[0]["status"] == "singular" and out[0]["torque"] is None


def test_bad_config_is_named(tmp_path):
    bad = tmp_path / "bad.toml"
    bad.write_text(re.sub(r"^kv = .*$", "kv = \"fast\"", DEFAULT_CONFIG.read_text(), count=1, flags=re.M))
    rc, out, err = run_eval(["{}"], "c", config=str(bad))
    assert rc == 2 and "gains.kv" in err


def test_heading_key_psi_is_optional_and_checked(cfg):
    """The heading extension: a line without "psi" is psi = psi' = psi'' = 0 (old lines stay
    valid, same numbers), a line with one is the generated chain at that heading (q_d's twist
    2 atan2(q_d3, q_d0) is psi), a malformed psi is refused with its key."""
    from vtolgen.verify.bindings.random_cases import random_cases
    x, est, ref = random_cases(cfg, 1, seed=31, heading=True)[0]
    base = json.loads(case_json(x, est, ref))
    rc, (no_psi, zero_psi, with_psi), err = run_eval(
        [json.dumps(base), json.dumps({**base, "psi": [0, 0, 0]}),
         json.dumps({**base, "psi": ref[15:18].tolist()})])
    assert rc == 0, err
    np.testing.assert_array_equal(flat(no_psi), flat(zero_psi))
    qd = with_psi["q_d"]
    assert abs(np.angle(np.exp(1j * (2 * math.atan2(qd[3], qd[0]) - ref[15])))) < 1e-12
    assert no_psi["q_d"][3] == 0.0 and abs(qd[3]) > 1e-3
    for bad, what in (([1, 2], "psi"), (["a", 0, 0], "psi"), ([float("nan"), 0, 0], "psi")):
        rc, _, err = run_eval([json.dumps({**base, "psi": bad})])
        assert rc == 2 and what in err, err
