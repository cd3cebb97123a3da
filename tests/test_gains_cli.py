"""`vtolgen gains` end to end, and the gain search on a small budget."""
import json
import math

import numpy as np
import pytest

from vtolgen.paths import CONFIGS, DEFAULT_CONFIG
from vtolgen.cli import main
from vtolgen.derive import config as config_mod
from vtolgen.verify.gains import conditions as G
from vtolgen.verify.gains import linearize as L
from vtolgen.verify.gains import tuning as T
from vtolgen.commands.gains import toml_of

THEOREM = CONFIGS / "theorem.toml"


def test_theorem_config_strict_passes_and_json_matches(tmp_path, capsys):
    out = tmp_path / "g.json"
    assert main(["gains", "--config", str(THEOREM), "--strict", "--json", str(out)]) == 0
    text = capsys.readouterr().out
    assert "verdict: every hypothesis of Theorem 1 holds" in text and "FAIL" not in text
    rep = json.loads(out.read_text())
    assert rep["verdict"] is True and rep["failing"] == []
    cfg = config_mod.load(THEOREM)
    rows, choice = G.evaluate(cfg)
    assert [r["key"] for r in rep["conditions"]] == [r.key for r in rows]
    for a, b in zip(rep["conditions"], rows):
        assert a["passed"] == b.passed
        if b.value is not None and math.isfinite(b.value):
            assert a["value"] == pytest.approx(b.value, rel=1e-12, abs=1e-300)
    assert rep["eps_q"]["eps_q"] == pytest.approx(choice["eps_q"], rel=1e-12)
    lin = L.analyze(cfg)
    assert rep["linearization"]["slowest_visible"]["time_constant"] == pytest.approx(
        lin["slowest_visible"]["time_constant"], rel=1e-12)
    assert f"time constant {lin['slowest_visible']['time_constant']:.4g} s" in text


def test_default_config_table_and_strict_exit_code(tmp_path, capsys):
    out = tmp_path / "d.json"
    code = main(["gains", "--config", str(DEFAULT_CONFIG), "--strict", "--json", str(out),
                 "--max-thrust", "19.62"])
    text = capsys.readouterr().out
    rep = json.loads(out.read_text())
    rows, _ = G.evaluate(config_mod.load(DEFAULT_CONFIG), max_thrust=19.62)
    assert rep["failing"] == G.failing(rows)
    assert code == (0 if G.verdict(rows) else 1)
    for key in rep["failing"]:
        assert any(r.key == key and not r.passed for r in rows)
    for eq in ("(58)", "(59)", "(60)", "(62)", "(63)", "Assumption 1", "Assumption 2"):
        assert eq in text
    assert "Linearization at hover" in text and "slowest mode" in text


def test_simulate_option_reports_the_manoeuvre(capsys):
    assert main(["gains", "--config", str(THEOREM), "--simulate", "3"]) == 0
    text = capsys.readouterr().out
    assert "standard manoeuvre" in text and "t =    3.00 s" in text


def test_bad_config_is_a_clear_error(tmp_path, capsys):
    bad = tmp_path / "bad.toml"
    bad.write_text(DEFAULT_CONFIG.read_text().replace("k1 =", "k_one ="))
    assert main(["gains", "--config", str(bad)]) == 2
    assert "gains.k_one" in capsys.readouterr().err


def test_toml_writer_round_trips(tmp_path):
    cfg = config_mod.load(THEOREM)
    p = tmp_path / "t.toml"
    p.write_text(toml_of(cfg))
    back = config_mod.load(p)
    np.testing.assert_array_equal(back.vector(), cfg.vector())
    assert back.n == cfg.n and back.bounds == cfg.bounds
    assert back.plant["coupling"] == cfg.plant["coupling"]
    np.testing.assert_array_equal(back.plant["disturbance_force"], cfg.plant["disturbance_force"])


# the gains the lead first committed in configs/default.toml ("sane, not tuned"): a fixed start
LEAD_START = {"kp": 2.0, "kv": 2.0, "k_theta": 0.5, "gamma_v": 1.0, "kq_xy": 8.0, "kq_z": 4.0,
              "kw_xy": 0.25, "kw_z": 0.3, "gamma_q": 1.0, "gamma_theta1": 1.0,
              "gamma_theta2": 0.5, "gamma_theta3": 0.005}


def test_tuner_small_budget_finds_a_feasible_improvement():
    """From the lead's first gains (which violate the tuner's damping limit: a lightly damped
    attitude mode), a small search in practical mode ends feasible and faster, and its result
    re-evaluated from scratch satisfies what the tuner claims."""
    cfg = config_mod.load(DEFAULT_CONFIG)
    lim = T.Limits.default_for(cfg)
    start = T.evaluate(cfg, LEAD_START, "practical", lim)
    assert not start.feasible and "damping" in start.failing
    best, hist, n = T.tune(cfg, "practical", lim, start=LEAD_START, samples=40, budget=160,
                           starts=1, es_budget=60, seed=3)
    assert n <= 160 + 6 * len(T.FREE)   # the relax pass adds at most 6 per gain
    assert best.feasible
    assert best.sigma > start.sigma
    c = T.config_with(cfg, best.gains)
    rows, _ = G.evaluate(c, max_thrust=lim.max_thrust, extremes=False)
    assert all(r.passed for r in rows if r.kind != "info" and r.key not in ("62", "63"))
    a = L.analyze(c)
    assert a["slowest_visible"]["decay_rate"] == pytest.approx(best.sigma, rel=1e-12)
    assert a["fastest"]["eigenvalue"][0] ** 2 + a["fastest"]["eigenvalue"][1] ** 2 <= \
        lim.max_rate ** 2 * (1 + 1e-12)
    assert a["min_damping"] >= lim.min_damping
    man = T.manoeuvre(c)
    assert np.all(man["peak_torque"] <= np.asarray(lim.max_torque))
    assert man["peak_thrust"] <= lim.max_thrust


def test_tuner_rejects_bad_input():
    cfg = config_mod.load(DEFAULT_CONFIG)
    with pytest.raises(ValueError, match="mode"):
        T.tune(cfg, "fastest")
    g = dict(T.gains_of(cfg), kv=0.0)
    with pytest.raises(ValueError, match="kv"):
        T.tune(cfg, "practical", start=g, samples=0, budget=1)


def test_sampled_loop_section_and_its_options(tmp_path, capsys):
    """--rate/--motor-tau add "the loop as it flies": the default gains at 500 Hz with 150 ms
    motors are reported UNSTABLE with the warning; the JSON carries the same verdict; bad
    values are refused with the option named."""
    out = tmp_path / "s.json"
    assert main(["gains", "--config", str(DEFAULT_CONFIG), "--rate", "500", "--motor-tau",
                 "0.15", "--json", str(out)]) == 0
    text = capsys.readouterr().out
    assert "The loop as it flies" in text and "sampled loop: UNSTABLE" in text
    assert "WARNING: the fastest mode" in text
    rep = json.loads(out.read_text())
    assert rep["sampled"]["stable"] is False and rep["sampled"]["model"]["rate_hz"] == 500
    assert main(["gains", "--config", str(CONFIGS / "crazyflie.toml")]) == 0
    text = capsys.readouterr().out
    assert "sampled loop: stable" in text and "delay margin" in text
    for bad in (["--rate", "-5"], ["--motor-tau", "-0.01", "--rate", "100"],
                ["--delay", "0.01"]):
        assert main(["gains", "--config", str(DEFAULT_CONFIG), *bad]) == 2
        err = capsys.readouterr().err
        assert err.startswith("vtolgen gains: ") and any(w in err for w in ("rate", "time constant", "delay"))


def test_toml_of_keeps_motors_and_runtime(tmp_path):
    """A tuned config written by --write keeps [vehicle.motors] and [runtime]."""
    cfg = config_mod.load(CONFIGS / "frame450.toml")
    p = tmp_path / "w.toml"
    p.write_text(toml_of(cfg))
    back = config_mod.load(p)
    assert back.motors == cfg.motors and back.runtime == cfg.runtime
    assert np.array_equal(back.vector(), cfg.vector())


def test_toml_of_writes_the_projection_margins_as_given(tmp_path):
    """--write keeps the margins: one number for the paper's single margin, three (exactly,
    not rounded to 6 digits) for per-estimate margins."""
    for name, one in (("default.toml", True), ("crazyflie.toml", False)):
        cfg = config_mod.load(CONFIGS / name)
        if not one:
            cfg = cfg.replace(eps_alpha=[0.3, 0.1234567891, 2.5e-4])
        text = toml_of(cfg)
        line = next(s for s in text.splitlines() if s.startswith("eps_alpha = "))
        assert line.count(",") == (0 if one else 2), line
        p = tmp_path / name
        p.write_text(text)
        assert np.array_equal(config_mod.load(p).values["eps_alpha"], cfg.values["eps_alpha"])


def test_tune_reports_a_start_outside_the_limits():
    """--tune says, before the seeds run, whether the start satisfies the limits it keeps: the
    Crazyflie preset's gains have a worst-case thrust of 0.574 N, above the motor box's 0.435 N
    the tuner takes by default (thrust.max), within the rotors' full 0.575 N (--max-thrust)."""
    from vtolgen.commands.gains import start_report
    from vtolgen.verify.gains.tuning import Limits, gains_of
    cfg = config_mod.load(CONFIGS / "crazyflie.toml")
    lim = Limits.default_for(cfg)
    line = start_report(cfg, gains_of(cfg), "practical", lim)
    assert "NOT within the limits: thrust.max" in line and "--max-thrust" in line
    lim.max_thrust = 0.575
    line = start_report(cfg, gains_of(cfg), "practical", lim)
    assert "within the limits" in line and "NOT" not in line


def test_tune_refuses_no_seeds(capsys):
    for bad in ("0", "-1"):
        assert main(["gains", "--config", str(CONFIGS / "crazyflie.toml"), "--tune", "practical",
                     "--seeds", bad]) == 2
        assert "vtolgen gains: --seeds: expected a whole number >= 1" in capsys.readouterr().err


def test_binding_limits_name_the_active_limits():
    """tuning.binding_limits: each free gain moved by 10 % up and down; the limits the moves
    break are the active ones. Made active by construction on the Hummingbird preset, in the
    unit it is flown in (its saturation width, as the tuner sees it): (59) with a slack of
    0.5 % of g above the tuner's margin (2 %), then the thrust limit 0.5 % above the worst-case
    thrust m u_t_bar of (58). The moves that break each are those whose increase of the bound,
    from its formula, exceeds the slack."""
    import dataclasses
    from vtolgen.commands.gains import binding_report
    from vtolgen.derive.units import in_flight_unit
    hb = in_flight_unit(config_mod.load(CONFIGS / "hummingbird.toml"))
    v = hb.values
    g = v["gravity"]
    lim = T.Limits.default_for(hb)
    slack59 = (lim.margin + 0.005) * g
    b = dict(hb.bounds, delta_rz=hb.bounds["delta_rz"] + (g - G.mu_d3_bar_59(hb)) - slack59)
    cfg = dataclasses.replace(hb, bounds=b)
    assert (g - G.mu_d3_bar_59(cfg)) / g == pytest.approx(lim.margin + 0.005, rel=1e-12)
    gains = T.gains_of(cfg)
    charge = {"kp": 1.0, "kv": 1.0, "k_theta": 2.0}   # coefficients in (58) and (59)
    for max_thrust, key, slack in ((1e3, "59", slack59 - lim.margin * g),
                                   (1.005 * v["mass"] * G.u_t_bar(cfg), "thrust.max",
                                    0.005 * G.u_t_bar(cfg))):
        lim = dataclasses.replace(lim, max_thrust=max_thrust)
        best = T.evaluate(cfg, gains, "practical", lim)
        assert best.feasible
        r = T.binding_limits(cfg, best, "practical", lim)
        expect = {f"{k} up" for k, c in charge.items() if 0.1 * c * gains[k] > slack}
        assert expect and set(r["binding"][key]) == expect
        if key == "59":
            assert "thrust.max" not in r["binding"]
        text = binding_report(r)
        assert f"{key} (" in text and ("best feasible move" in text or "no feasible move" in text)
    assert "no limit" in binding_report({"step": 0.1, "binding": {}, "best_move": None})
    assert "no feasible move" in binding_report({"step": 0.1, "binding": {}, "best_move": None})


def test_tune_report_with_a_loop_model_is_json():
    """--tune --json on a config with a loop model ([runtime] rate_hz, motors) wrote nothing
    and crashed on the loop model inside the limits; the report's limits serialize now."""
    from vtolgen.commands.gains import _finite, _json_default
    lim = T.Limits.default_for(config_mod.load(CONFIGS / "crazyflie.toml"))
    assert lim.loop is not None
    back = json.loads(json.dumps(_finite({"limits": lim.__dict__}), allow_nan=False,
                                 default=_json_default))
    assert back["limits"]["loop"] == {"rate": lim.loop.rate, "motor_tau": lim.loop.motor_tau,
                                      "delay": lim.loop.delay}


def test_tune_limits_take_the_margin_options_and_refuse_bad_ones(tmp_path, capsys):
    """--min-gain-margin / --min-phase-margin set the sampled-loop robustness the tuner keeps
    (defaults x2 and 30 deg), --min-damping the smallest damping ratio (default 0.3); bad
    values, margins without a loop model, and a thrust limit
    that is not a positive number are refused with the option named."""
    import argparse
    from vtolgen.commands import gains as cmd

    def args_of(*argv):
        p = argparse.ArgumentParser()
        cmd.add_arguments(p)
        return p.parse_args(["--tune", "practical", *argv])

    cf = config_mod.load(CONFIGS / "crazyflie.toml")
    lim = cmd.tune_limits(cf, args_of())
    assert (lim.min_gain_margin, lim.min_phase_margin_deg, lim.min_damping) == (2.0, 30.0, 0.3)
    lim = cmd.tune_limits(cf, args_of("--min-gain-margin", "1.5", "--min-phase-margin", "20",
                                      "--min-damping", "0.134"))
    assert (lim.min_gain_margin, lim.min_phase_margin_deg, lim.min_damping) == (1.5, 20.0, 0.134)
    for bad, msg in ((["--min-gain-margin", "1"], "--min-gain-margin: expected a factor > 1"),
                     (["--min-gain-margin", "nan"], "--min-gain-margin: expected"),
                     (["--min-phase-margin", "90"], "--min-phase-margin: expected degrees"),
                     (["--min-phase-margin", "-1"], "--min-phase-margin: expected degrees"),
                     (["--min-damping", "1"], "--min-damping: expected a damping ratio"),
                     (["--min-damping", "-0.1"], "--min-damping: expected a damping ratio"),
                     (["--min-damping", "nan"], "--min-damping: expected a damping ratio")):
        with pytest.raises(cmd.OptionError, match=msg):
            cmd.tune_limits(cf, args_of(*bad))
    with pytest.raises(cmd.OptionError, match="margins are those of the sampled loop"):
        cmd.tune_limits(config_mod.load(DEFAULT_CONFIG), args_of("--min-phase-margin", "20"))
    # a bad option exits 2, named, and writes nothing; with --strict too, where 1 means a
    # failing condition (the Crazyflie's (62)-(63) fail: --strict alone exits 1)
    js = tmp_path / "g.json"
    for bad in ("-1", "0", "inf", "nan"):
        assert main(["gains", "--config", str(CONFIGS / "crazyflie.toml"), "--strict",
                     "--json", str(js), "--max-thrust", bad]) == 2
        assert "vtolgen gains: --max-thrust: expected a positive number" in capsys.readouterr().err
        assert not js.exists()
    assert main(["gains", "--config", str(CONFIGS / "crazyflie.toml"), "--strict"]) == 1
