"""What a new user tried, case by case: each gives a clear named error or a correct output.
(The table of every bad config value x every command is tests/test_cli_validation.py.)"""
import json
import os
import pty
import re
import subprocess
import sys
import warnings

import numpy as np
import pytest

from vtolgen.paths import DEFAULT_CONFIG, ROOT
from vtolgen.cli import main
from vtolgen.derive import config as config_mod
from vtolgen.commands import eval as eval_cmd
from helpers.eval_cli import run_eval
from vtolgen.verify.gains import conditions as G
from vtolgen.commands import gains as gains_cmd


def toml_with(tmp_path, old, new, name="c.toml"):
    text = DEFAULT_CONFIG.read_text()
    pat = re.compile(r"^" + re.escape(old) + r" = .*$", re.M)
    assert pat.search(text), old
    p = tmp_path / name
    p.write_text(pat.sub(lambda m: new, text, count=1))
    return p


def hover_case(**over):
    case = {"p": [0.0, 0.0, -1.0], "v": [0.0, 0.0, 0.0], "q": [1.0, 0.0, 0.0, 0.0],
            "omega": [0.0, 0.0, 0.0], "theta1": [0.0, 0.0, 0.0], "theta2": [0.0, 0.0, 0.0],
            "theta3": [0.0, 0.0, 0.0],
            "ref": [[0.0, 0.0, -1.0], [0.0] * 3, [0.0] * 3, [0.0] * 3, [0.0] * 3]}
    case.update(over)
    return json.dumps(case)


# --- eval ---------------------------------------------------------------------------------

@pytest.mark.parametrize("backend", ["c", "casadi"])
def test_eval_negative_mass_is_err_mass(tmp_path, backend):
    rc, out, err = run_eval([hover_case()], backend,
                            config=toml_with(tmp_path, "mass", "mass = -1.0"))
    assert rc == 2 and out == [] and "vehicle.mass: ERR_MASS: mass = -1" in err


@pytest.mark.parametrize("backend", ["c", "casadi"])
def test_eval_huge_snap_is_err_setpoint(backend):
    ref = [[0.0, 0.0, -1.0], [0.0] * 3, [0.0] * 3, [0.0] * 3, [1e12, 0.0, 0.0]]
    rc, out, err = run_eval([hover_case(), hover_case(ref=ref)], backend)
    assert rc == 2 and len(out) == 1 and out[0]["status"] == "ok"
    assert "line 2: ERR_SETPOINT: ref[4][0] = 1e+12: |x| > 1e+06" in err


@pytest.mark.parametrize("backend", ["c", "casadi"])
def test_eval_estimate_outside_its_ball_is_err_estimates(cfg, backend):
    rc, out, err = run_eval([hover_case(theta1=[100.0, 0.0, 0.0])], backend)
    bound = cfg.values["delta_a"] + cfg.values["k_theta"] + cfg.values["eps_alpha"][0]
    assert rc == 2 and out == []
    assert f"line 1: ERR_ESTIMATES: ||theta1|| = 100 > delta + eps_alpha = {bound:.6g}" in err


@pytest.mark.parametrize("backend, precision, p", [("c", "double", 1e308), ("casadi", "double", 1e308),
                                                   ("c", "float", 1e39)])
def test_eval_huge_position_is_err_state_without_warnings(backend, precision, p):
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        rc, out, err = run_eval([hover_case(p=[p, 0.0, -1.0])], backend, precision)
    assert rc == 2 and out == [] and f"line 1: ERR_STATE: p[0] = {p:.6g}: |x| > 1e+06" in err
    if precision == "float":
        assert "beyond the float range" in err


def test_eval_overflowing_literal_is_named_overflow():
    line = hover_case().replace('"p": [0.0, 0.0, -1.0]', '"p": [1e400, 0.0, -1.0]')
    rc, _, err = run_eval([line])
    assert rc == 2 and "line 1: key p[0]: overflow: 1e400 is beyond the double range" in err


def test_eval_duplicate_key_is_refused():
    line = hover_case()[:-1] + ', "p": [5.0, 0.0, 0.0]}'
    rc, out, err = run_eval([line])
    assert rc == 2 and out == [] and "line 1: duplicate key 'p'" in err


def test_eval_on_a_terminal_says_what_it_waits_for():
    master, slave = pty.openpty()
    proc = subprocess.Popen([sys.executable, "-m", "vtolgen.cli", "eval", "--backend", "casadi"],
                            stdin=slave, stdout=subprocess.PIPE, stderr=subprocess.PIPE, cwd=ROOT)
    os.close(slave)
    os.write(master, b"\x04")  # Ctrl-D: end of input on a terminal
    out, err = proc.communicate(timeout=120)
    os.close(master)
    assert proc.returncode == 0 and out == b""
    assert b"reading JSON lines from the terminal" in err and b"--help" in err


def test_eval_help_gives_formats_and_exit_codes(capsys):
    with pytest.raises(SystemExit):
        main(["eval", "--help"])
    text = capsys.readouterr().out
    for needle in ("input (stdin)", '"theta3":[3]', "output (stdout)", '"status": "ok" or "singular"',
                   "exit status: 0", "2 a bad config", "ERR_STATE", "--generated DIR"):
        assert needle in text, needle


# --- generated code for another n ---------------------------------------------------------

@pytest.fixture(scope="module")
def gen_n2(tmp_path_factory):
    d = tmp_path_factory.mktemp("n2")
    cfg_path = d / "n2.toml"
    cfg_path.write_text(re.sub(r"^n = 1 ", "n = 2 ", DEFAULT_CONFIG.read_text(), count=1, flags=re.M))
    assert main(["generate", "--config", str(cfg_path), "--out", str(d / "gen")]) == 0
    assert json.loads((d / "gen" / "manifest.json").read_text())["projection_n"] == 2
    return cfg_path, d / "gen"


def test_n2_refused_on_the_committed_generation_with_the_fix(gen_n2, capsys):
    cfg_path, _ = gen_n2
    for argv in (["eval", "--config", str(cfg_path)],
                 ["sim", "hover-wind", "--config", str(cfg_path), "--duration", "0.1", "--no-progress"],
                 ["sim", "hover-wind", "--config", str(cfg_path), "--controller", "adaptive-c",
                  "--duration", "0.1", "--no-progress"],
                 ["bench", "--config", str(cfg_path), "--quick"]):
        assert main(argv) == 2, argv
        err = capsys.readouterr().err
        assert "projection.n = 2, but" in err and "generated for n = 1" in err, err
        assert f"`vtolgen generate --config {cfg_path} --out DIR`" in err and "--generated DIR" in err
        assert "make generate" not in err


def test_n2_generated_into_a_folder_runs_eval_and_sim(gen_n2, cases, capsys):
    cfg_path, gen = gen_n2
    lines = [TestCase.json(*c) for c in cases[:40]]
    rc_c, out_c, err = run_eval(lines, "c", config=cfg_path, generated=str(gen))
    assert rc_c == 0, err
    rc_a, out_a, _ = run_eval(lines, "casadi", config=cfg_path)
    assert rc_a == 0 and len(out_c) == len(out_a) == 40
    flat = lambda r: np.concatenate([np.ravel(r[k]) for k in eval_cmd.OUTPUT_KEYS])
    for a, b in zip(out_c, out_a):
        assert np.max(np.abs(flat(a) - flat(b))) <= 1e-12 * max(1.0, np.max(np.abs(flat(b))))
    # n really is 2 there: the n = 1 CasADi chain differs on the states in the projection shell
    rc_1, out_1, _ = run_eval(lines, "casadi")
    assert max(np.max(np.abs(flat(a) - flat(b))) for a, b in zip(out_c, out_1)) > 1e-6
    out_json = cfg_path.parent / "sim.json"
    assert main(["sim", "hover-wind", "--config", str(cfg_path), "--generated", str(gen),
                 "--duration", "0.5", "--no-progress", "--json", str(out_json)]) == 0
    doc = json.loads(out_json.read_text())
    assert doc["controller"] == "adaptive-runtime" and doc["metrics"]["final_error_m"] < 1.0
    capsys.readouterr()


class TestCase:
    @staticmethod
    def json(x, est, ref):
        return json.dumps({"p": list(x[0:3]), "v": list(x[3:6]), "q": list(x[6:10]),
                           "omega": list(x[10:13]), "theta1": list(est[0:3]),
                           "theta2": list(est[3:6]), "theta3": list(est[6:9]),
                           "ref": [list(ref[3 * k:3 * k + 3]) for k in range(5)]})


# --- sim ----------------------------------------------------------------------------------

@pytest.mark.parametrize("controller", ["adaptive", "adaptive-casadi", "lee", "pid"])
def test_sim_refuses_what_the_runtime_refuses(tmp_path, capsys, controller):
    bad = toml_with(tmp_path, "k1", "k1 = 5.0")
    assert main(["sim", "hover-wind", "--config", str(bad), "--controller", controller,
                 "--duration", "0.1", "--no-progress"]) == 2
    assert f"{bad}: (59): ERR_MU_D3_BAR" in capsys.readouterr().err


def test_sim_names_vehicle_keys_not_plant(tmp_path, capsys):
    bad = toml_with(tmp_path, "mass", "mass = -1.0")
    assert main(["sim", "hover-wind", "--config", str(bad), "--no-progress"]) == 2
    err = capsys.readouterr().err
    assert "vehicle.mass: ERR_MASS" in err and "plant:" not in err


def test_sim_single_run_options_are_refused_with_all_only(capsys):
    for flag in (["--quick"], ["--out", "x"], ["--update-docs"]):
        assert main(["sim", "hover-wind", "--no-progress", *flag]) == 2
        assert f"{flag[0]} applies to --all only" in capsys.readouterr().err


def test_sim_unknown_controller_in_a_list(capsys):
    assert main(["sim", "hover-wind", "--controller", "adaptive,nope", "--no-progress"]) == 2
    assert "--controller: expected distinct names" in capsys.readouterr().err


# --- gains --------------------------------------------------------------------------------

def test_gains_zero_mass_is_a_named_error_not_a_traceback(tmp_path, capsys):
    bad = toml_with(tmp_path, "mass", "mass = 0.0")
    assert main(["gains", "--config", str(bad)]) == 2
    captured = capsys.readouterr()
    assert "vehicle.mass: ERR_MASS" in captured.err and "Traceback" not in captured.err
    assert "Linearization" not in captured.out


def test_gains_no_linearization_without_an_equilibrium(tmp_path, capsys):
    bad = toml_with(tmp_path, "disturbance_force", "disturbance_force = [30.0, 0.0, 0.0]")
    out_json = tmp_path / "g.json"
    assert main(["gains", "--config", str(bad), "--json", str(out_json)]) == 0
    text = capsys.readouterr().out
    assert "not computed: there is no hover equilibrium" in text
    assert "||theta_a|| = ||F_d|| / m = 30 > delta_a = 2 (Assumption 2 fails)" in text
    assert "time constant" not in text and "inf s" not in text
    rep = json.loads(out_json.read_text())
    assert rep["linearization"] is None and "Assumption 2 fails" in rep["linearization_skipped"]


def test_gains_result_column_follows_the_printed_relation(cfg):
    from vtolgen.paths import CONFIGS
    for c in (cfg, config_mod.load(CONFIGS / "theorem.toml")):
        rows, _ = G.evaluate(c, max_thrust=19.62)
        for r in rows:
            res = gains_cmd._result(r)
            holds = r.margin > 0 if r.relation in ("<", ">") else r.margin >= -G.LEMMA_RTOL * abs(r.bound)
            if r.kind == "info":
                assert res == ("met" if holds else "not met")
            else:
                assert res == ("pass" if holds else "FAIL"), (r.key, r.value, r.bound)
    # a row the tool marks failed although its relation holds is never printed FAIL
    forced = G._row("u_t.lo", "after (59)", "inf u_t", 1.9e-13, ">=", -1.4559, "lemma")
    forced.passed = False
    assert gains_cmd._result(forced) == "n/a"
    info = G._row("58.g", "(58)", "mu_d_bar", 12.0, "<", 9.81, "info")
    assert gains_cmd._result(info) == "not met"


def test_gains_eps_q_wording(capsys):
    assert main(["gains"]) == 0
    text = capsys.readouterr().out
    assert "no interval" not in text and "no eps_q satisfies (62) and (63) together" in text


# --- TOML ---------------------------------------------------------------------------------

@pytest.mark.parametrize("new, message", [
    ('mass = "1.0"', "vehicle.mass: expected a number, got a string '1.0'"),
    ("mass = true", "vehicle.mass: expected a number, got a boolean True"),
])
def test_toml_string_or_bool_is_not_a_number(tmp_path, new, message):
    p = toml_with(tmp_path, "mass", new)
    with pytest.raises(config_mod.ConfigError) as e:
        config_mod.load(p)
    assert str(e.value) == f"{p}: {message}"


def test_gains_no_sampled_analysis_without_an_equilibrium(tmp_path, capsys):
    from vtolgen.paths import CONFIGS
    text = (CONFIGS / "crazyflie.toml").read_text()
    bad = tmp_path / "cf.toml"
    bad.write_text(re.sub(r"^disturbance_force = .*$", "disturbance_force = [30.0, 0.0, 0.0]",
                          text, count=1, flags=re.M))
    assert main(["gains", "--config", str(bad)]) == 0
    out = capsys.readouterr().out
    assert "The loop as it flies (motor lag, sampling, delay): not computed: no hover equilibrium" in out
    assert "spectral radius" not in out and "loop broken at the actuator" not in out
