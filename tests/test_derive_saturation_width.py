"""The length-unit extension as a config key: [gains] saturation_width c (m; absent: 1, the
paper's law). Every front-end flies such a config as the paper's controller in the unit of c
metres (derive/units.py in_flight_unit): the config loader checks the key, the runtime binding,
both eval backends, `vtolgen eval`, the export header, the simulator's V2 (66) and Theorem 1
conditions all see the same controller, and a width of 1 changes nothing."""
import dataclasses
import json
import math
import re

import numpy as np
import pytest

from vtolgen.paths import CONFIGS, DEFAULT_CONFIG
from helpers.eval_cli import case_json, run_eval
from vtolgen.derive import chain, config as config_mod, units
from vtolgen.verify.bindings.backends import make_backend, UnitBackend
from vtolgen.verify.bindings.random_cases import random_cases
from vtolgen.verify.bindings.runtime import Runtime
from vtolgen.verify.closed_loop import scenarios as S
from vtolgen.verify.gains import conditions as G


def with_width(tmp_path, text, line):
    """A copy of the config text with `line` added at the top of its [gains] section."""
    p = tmp_path / "w.toml"
    p.write_text(text.replace("[gains]", "[gains]\n" + line, 1))
    return p


def si_cases(cfg, count, seed):
    """Random evaluation points (verify/bindings/random_cases.py) of the controller in the
    config's flight unit, given in SI: inside the balls the runtime of that unit keeps."""
    lu = units.LengthUnit(units.flight_unit(cfg))
    out = []
    for x, est, ref in random_cases(units.in_flight_unit(cfg), count, seed=seed):
        x, ref = x.copy(), ref.copy()
        x[0:6] *= lu.c
        ref[0:15] *= lu.c
        out.append((x, lu.estimates_out(est), ref))
    return out


def width_cfg(name="crazyflie", c=0.5):
    return dataclasses.replace(config_mod.load(CONFIGS / f"{name}.toml"), saturation_width=c)


def test_the_key_is_read_and_checked(tmp_path):
    text = DEFAULT_CONFIG.read_text()
    assert "saturation_width" not in text
    assert config_mod.load(DEFAULT_CONFIG).saturation_width == 1.0
    assert config_mod.load(with_width(tmp_path, text, "saturation_width = 0.3")).saturation_width == 0.3
    for bad in ("0", "-1.0", "\"0.3\"", "nan", "inf", "true", "[0.3]", "1e-200", "1e20"):
        with pytest.raises(config_mod.ConfigError, match="gains.saturation_width"):
            config_mod.load(with_width(tmp_path, text, f"saturation_width = {bad}"))


def test_in_flight_unit_and_back():
    cfg = width_cfg("crazyflie", 0.3)
    u = units.in_flight_unit(cfg)
    assert u.saturation_width == 1.0 and u.length_unit == 0.3
    assert np.array_equal(u.vector(), units.in_length_unit(cfg, 0.3).vector())
    back = units.with_saturation_width(cfg, u, 0.3)
    assert back.saturation_width == 0.3 and back.length_unit == cfg.length_unit
    assert np.allclose(back.vector(), cfg.vector(), rtol=1e-15, atol=0)
    # the gains tuned in the unit come back times c^e; every other field is cfg's, bit for bit
    tuned = u.replace(K_w=2 * u.values["K_w"], kv=3 * u.values["kv"])
    back = units.with_saturation_width(cfg, tuned, 0.3)
    assert np.allclose(back.values["K_w"], 2 * cfg.values["K_w"], rtol=1e-15, atol=0)
    assert back.values["kv"] == 3 * cfg.values["kv"]
    for k, v in cfg.values.items():
        if k not in units.GAIN_FIELDS:
            assert np.array_equal(back.values[k], v), k
    assert back.bounds == cfg.bounds and back.plant == cfg.plant and back.motors == cfg.motors
    one = config_mod.load(CONFIGS / "crazyflie.toml")
    assert units.in_flight_unit(one) is one     # no width: the config as it is


def test_runtime_of_a_width_config_is_the_runtime_in_that_unit():
    """Runtime(cfg with width c) is Runtime(cfg, length_unit=c), bit for bit; asking for both
    is refused (which unit would it be?)."""
    c = 0.5
    cfg = width_cfg("crazyflie", c)
    plain = dataclasses.replace(cfg, saturation_width=1.0)
    a, b = Runtime(cfg), Runtime(plain, length_unit=c)
    assert np.array_equal(a.params, b.params)
    for x, est, ref in si_cases(cfg, 6, seed=5):
        a.estimates, b.estimates = est, est
        (sa, ya), (sb, yb) = a.step(x, ref, 0.002), b.step(x, ref, 0.002)
        assert sa == sb and np.array_equal(ya, yb)
        assert np.array_equal(a.estimates, b.estimates)
    with pytest.raises(ValueError, match="saturation_width"):
        Runtime(cfg, length_unit=c)


@pytest.mark.parametrize("name", ["default", "hummingbird"])
def test_both_backends_fly_the_width_as_the_runtime_does(name):
    """make_backend wraps c and casadi in UnitBackend; both agree with each other, and the c
    one's step is the runtime's controller outputs (before the adaptation) of the same config."""
    c = 0.4
    cfg = width_cfg(name, c)
    bc, ba = make_backend(cfg, "c"), make_backend(cfg, "casadi")
    assert isinstance(bc, UnitBackend) and isinstance(ba, UnitBackend)
    plain_c = make_backend(dataclasses.replace(cfg, saturation_width=1.0), "c")
    moved = 0
    for x, est, ref in si_cases(cfg, 20, seed=7):
        yc, ya = bc.evaluate(x, est, ref), ba.evaluate(x, est, ref)
        assert np.max(np.abs(yc - ya)) <= 1e-12 * max(1.0, np.max(np.abs(ya)))
        y1 = plain_c.evaluate(x, est, ref)
        moved += not np.allclose(yc, y1, rtol=1e-6, atol=0)
        # lengths out scale as OUTPUT_EXPONENT says: u_t is c * u_t of the unit
        inner = bc.inner.evaluate(*bc._in(x, est, ref))
        o, oi = chain.OUTPUTS.unpack(yc), chain.OUTPUTS.unpack(inner)
        assert o["u_t"] == pytest.approx(c * oi["u_t"], rel=1e-15)
        assert np.allclose(o["torque"], c * c * oi["torque"], rtol=1e-15, atol=0)
    assert moved > 10     # the width changes the controller away from the small-error set


def test_eval_flies_a_width_config_and_refuses_bad_lines(tmp_path):
    c = 0.4
    path = with_width(tmp_path, DEFAULT_CONFIG.read_text(), f"saturation_width = {c}")
    cfg = config_mod.load(path)
    cases = si_cases(cfg, 5, seed=11)
    lines = [case_json(*k) for k in cases]
    rc_c, out_c, err = run_eval(lines, "c", config=path)
    rc_a, out_a, _ = run_eval(lines, "casadi", config=path)
    assert rc_c == rc_a == 0, err
    b = make_backend(cfg, "c")
    for (x, est, ref), rc_, ra in zip(cases, out_c, out_a):
        want = chain.OUTPUTS.unpack(b.evaluate(x, est, ref))
        assert rc_["status"] == ra["status"] == "ok"
        assert rc_["u_t"] == pytest.approx(float(want["u_t"]), rel=1e-15)
        assert ra["u_t"] == pytest.approx(rc_["u_t"], rel=1e-12)
    bad = json.loads(lines[0])
    bad["q"] = [1.0, 0.1, 0.0, 0.0]
    rc, out, err = run_eval([lines[0], json.dumps(bad)], config=path)
    assert rc == 2 and len(out) == 1 and "line 2: ERR_QUAT_NORM" in err, err
    # an estimate outside the ball of the unit is refused, with the unit named
    bad = json.loads(lines[0])
    bad["theta3"] = [0.0, 0.0, 1e3]
    rc, out, err = run_eval([json.dumps(bad)], config=path)
    assert rc == 2 and "saturation_width = 0.4" in err, err
    assert "requirement: each estimate inside its projection ball" in err


def test_export_names_the_unit(tmp_path):
    from vtolgen.cli import main
    for c, lit in ((1.0, None), (0.5, "0.5")):
        cfg_path = with_width(tmp_path, DEFAULT_CONFIG.read_text(),
                              "" if c == 1.0 else f"saturation_width = {c}")
        out = tmp_path / f"h{c}.h"
        assert main(["export", "--config", str(cfg_path), "--out", str(out)]) == 0
        m = re.search(r"#define VTOLGEN_EXPORT_LENGTH_UNIT VTOLGEN_R\(([^)]*)\)", out.read_text())
        assert m and float(m.group(1)) == c
        fn = tmp_path / f"f{c}.h"
        assert main(["export", "--config", str(cfg_path), "--out", str(fn),
                     "--function", "my_params"]) == 0
        assert ("MY_PARAMS_LENGTH_UNIT" in fn.read_text()) == (c != 1.0)


def test_theorem_gains_keep_V2_nonincreasing_in_a_narrower_unit(cfg):
    """The theorem gains with width 0.5: the conditions, checked in the unit, still hold
    (the width halves what (59) charges for the saturations); V2 (66) of the unit, along the
    continuous closed loop, is nonincreasing; at width 2 the conditions fail, and say so."""
    th = S.config_for(cfg, "theorem")
    narrow = dataclasses.replace(th, saturation_width=0.5)
    cond = S.gain_conditions(narrow)
    assert cond["hypotheses_hold"], cond["failing_hypotheses"]
    wide = S.gain_conditions(dataclasses.replace(th, saturation_width=2.0))
    assert not wide["hypotheses_hold"] and wide["failing_hypotheses"]
    for name in ("hover-wind", "far-start"):
        v2 = S.v2_check(S.get(name), narrow, rate=250.0, duration=3.0)
        assert v2["V2_final"] < v2["V2_initial"]
        assert v2["nonincreasing"], {k: v2[k] for k in ("max_rise", "tolerance", "integration_error")}
        assert v2["tolerance"] < 1e-3 * v2["V2_initial"]
    # and the unit's V2 is not the SI one: the width changed what was simulated
    a = S.v2_check(S.get("far-start"), th, rate=250.0, duration=0.5)
    b = S.v2_check(S.get("far-start"), narrow, rate=250.0, duration=0.5)
    assert a["V2_initial"] != b["V2_initial"]


def test_gains_cli_analyses_and_writes_in_the_unit(tmp_path, capsys):
    from vtolgen.cli import main
    out = tmp_path / "g.json"
    cf = CONFIGS / "crazyflie.toml"
    rc = main(["gains", "--config", str(cf), "--saturation-width", "0.3", "--json", str(out)])
    text = capsys.readouterr().out
    assert rc in (0, 1) and "length-unit extension: gains.saturation_width = 0.3 m" in text
    rep = json.loads(out.read_text())
    rows, _ = G.evaluate(units.in_flight_unit(width_cfg("crazyflie", 0.3)))
    assert rep["failing"] == G.failing(rows)
    for a, b in zip(rep["conditions"], rows):
        if b.value is not None and math.isfinite(b.value):
            assert a["value"] == pytest.approx(b.value, rel=1e-12, abs=1e-300)
    for bad in ("0", "-0.3", "nan", "x"):
        try:     # "x" is argparse's (SystemExit), the numbers the command's own check
            rc = main(["gains", "--config", str(cf), "--saturation-width", bad])
        except SystemExit as e:
            rc = e.code
        assert rc == 2
        assert "--saturation-width" in capsys.readouterr().err
    # a width where (59) leaves no room for the thrust is a config error, not a table
    assert main(["gains", "--config", str(cf), "--saturation-width", "2.5"]) == 2
    assert "ERR_MU_D3_BAR" in capsys.readouterr().err


def test_gains_takes_the_width_option_before_checking(tmp_path, capsys):
    """The Hummingbird preset without its width line: its gains break (59) with the paper's
    widths (refused, exit 2, ERR_MU_D3_BAR) and pass with `--saturation-width 0.3`, which is
    applied before the config is checked; --max-thrust is refused with the number as given."""
    from vtolgen.cli import main
    text = (CONFIGS / "hummingbird.toml").read_text()
    assert "\nsaturation_width = 0.3" in text
    p = tmp_path / "hb.toml"
    p.write_text(re.sub(r"\nsaturation_width = 0\.3[^\n]*", "", text))
    assert config_mod.load(p).saturation_width == 1.0
    assert main(["gains", "--config", str(p)]) == 2
    assert "ERR_MU_D3_BAR" in capsys.readouterr().err
    assert main(["gains", "--config", str(p), "--saturation-width", "0.3"]) == 0
    assert "saturation_width = 0.3 m" in capsys.readouterr().out
    assert main(["gains", "--config", str(p), "--saturation-width", "0.3", "--max-thrust", "-2"]) == 2
    assert "--max-thrust: expected a positive number of N, got -2" in capsys.readouterr().err
    # re-tuning for the paper's widths from a similar start: the config's own gains (tuned for
    # 0.3) are not checked, the start's are; the search itself is stopped by a bad --seeds,
    # which is checked after the config (a full search takes minutes)
    assert main(["gains", "--config", str(p), "--tune", "practical", "--seeds", "0"]) == 2
    assert "ERR_MU_D3_BAR" in capsys.readouterr().err
    assert main(["gains", "--config", str(p), "--tune", "practical", "--start", "similar",
                 "--seeds", "0"]) == 2
    err = capsys.readouterr().err
    assert "--seeds" in err and "ERR_" not in err


def test_similar_start_in_the_unit_is_the_si_start_converted():
    """--start similar for a config tuned in the unit c: the default's gains scaled to the
    vehicle in that unit are the SI start with the torque gains (K_w, gamma_q, gamma_theta3:
    length exponent 2) divided by c^2 and the others unchanged."""
    from vtolgen.commands.gains import similar_start
    hb = config_mod.load(CONFIGS / "hummingbird.toml")
    plain = dataclasses.replace(hb, saturation_width=1.0)
    c = units.flight_unit(hb)
    si, unit = similar_start(plain, "practical"), similar_start(units.in_flight_unit(hb), "practical", c)
    assert si.keys() == unit.keys()
    for k, v in si.items():
        e = 2 if k in ("kw_xy", "kw_z", "gamma_q", "gamma_theta3") else 0
        assert unit[k] == pytest.approx(v / c ** e, rel=1e-12), k


def test_write_keeps_the_untuned_fields_bit_for_bit():
    """tune_in_length_unit's config (what --write writes): every field a search does not set
    is the SI config's own, bit for bit (no round trip through the unit)."""
    from vtolgen.verify.gains import tuning as T
    cfg = config_mod.load(CONFIGS / "hummingbird.toml")
    cu = units.in_flight_unit(cfg)
    back = units.with_saturation_width(cfg, T.config_with(cu, T.gains_of(cu)), 0.3)
    for k, v in cfg.values.items():
        if k in units.GAIN_FIELDS:
            assert np.allclose(back.values[k], v, rtol=1e-12, atol=0), k
        else:
            assert np.array_equal(back.values[k], v), k
    from vtolgen.commands.gains import toml_of
    assert re.search(r"^delta_b = 0\.1\b", toml_of(back), re.M)   # not 0.09999999999999999


def test_theorem_gains_fly_at_their_own_width():
    """sim --gains theorem on a config with a width: the vehicle's theorem set is flown with
    the width it was tuned for (configs/hummingbird-theorem.toml: the paper's), not the
    config's."""
    hb = config_mod.load(CONFIGS / "hummingbird.toml")
    th = config_mod.load(CONFIGS / "hummingbird-theorem.toml")
    assert hb.saturation_width == 0.3 and th.saturation_width == 1.0
    got = S.config_for(hb, "theorem")
    assert got.saturation_width == th.saturation_width
    for k in ("k1", "K_w", "gamma_theta3"):
        assert np.array_equal(got.values[k], th.values[k])
