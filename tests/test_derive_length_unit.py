"""The length-unit extension (derive/units.py): the paper's controller in a unit of c metres is
the controller with saturation widths c; c = 1 is the paper's, bit for bit; the linearization
does not see the unit; the proof's budgets carry c times the gains."""
import math

import numpy as np
import pytest

from vtolgen.paths import CONFIGS
from vtolgen.derive import config as config_mod, units
from vtolgen.derive.params import projection_radii
from vtolgen.verify.bindings.runtime import Runtime
from vtolgen.verify.gains import conditions as G
from vtolgen.verify.gains import linearize as L
from vtolgen.verify.gains import tuning as T

PRESETS = ("default", "crazyflie", "hummingbird")


def load(name):
    """The preset as a config of the paper's widths, to put a length unit c on: a preset that
    flies with a saturation width of its own (the Hummingbird's 0.3 m) is taken in that unit
    (units.in_flight_unit; test_derive_saturation_width.py tests the key itself)."""
    return units.in_flight_unit(config_mod.load(CONFIGS / f"{name}.toml"))


def random_point(rng, cfg):
    """A state near hover and a moving reference (NED), SI."""
    q = np.array([1.0, *rng.normal(0, 0.1, 3)])
    x = np.concatenate([rng.normal(0, 0.8, 3), rng.normal(0, 0.8, 3), q / np.linalg.norm(q),
                        rng.normal(0, 0.3, 3)])
    ref = np.concatenate([rng.normal(0, 0.5, 3), rng.normal(0, 0.5, 3), rng.normal(0, 0.4, 3),
                          rng.normal(0, 0.3, 3), rng.normal(0, 0.3, 3), [0.3, 0.1, 0.0]])
    est = np.concatenate([rng.normal(0, 0.2, 6), rng.normal(0, 0.1 * cfg.values["delta_b"], 3)])
    return x, ref, est


def z(u):
    return u / math.sqrt(1 + u @ u)


@pytest.mark.parametrize("name", PRESETS)
def test_unit_one_is_the_paper_bit_for_bit(name):
    cfg = load(name)
    one = units.in_length_unit(cfg, 1.0)
    assert np.array_equal(one.vector(), cfg.vector()) and one.length_unit == cfg.length_unit
    assert one.bounds == cfg.bounds and one.motors == cfg.motors and one.limits == cfg.limits
    rng = np.random.default_rng(1)
    a, b = Runtime(cfg), Runtime(one)
    lu = units.LengthUnit(1.0)
    for _ in range(5):
        x, ref, est = random_point(rng, cfg)
        a.estimates, b.estimates = est, lu.estimates_in(est)
        (sa, ya), (sb, yb) = a.step(x, ref, 0.002), b.step(lu.state_in(x), lu.reference_in(ref), 0.002)
        assert sa == sb == "OK" and np.array_equal(ya, yb)
        assert np.array_equal(a.estimates, lu.estimates_out(b.estimates))


@pytest.mark.parametrize("c", [0.3, 0.7])
def test_the_unit_c_is_the_saturation_of_width_c(c):
    """mu_d (35) of the runtime in the unit c, back in SI, is r'' - theta1_hat - K_p c z(p~/c)
    - K_v c z(v~/c): the widths c (m, m/s), the slopes K_p, K_v (the small-signal gains)."""
    cfg = load("crazyflie")
    rt = Runtime(units.in_length_unit(cfg, c))
    lu = units.LengthUnit(c)
    K_p, K_v = G.K_p_35(cfg.values), G.K_v_35(cfg.values)
    rng = np.random.default_rng(2)
    worst = 0.0
    for _ in range(20):
        x, ref, est = random_point(rng, cfg)
        rt.estimates = lu.estimates_in(est)
        mu = c * rt.mu_d(lu.state_in(x), lu.reference_in(ref))
        # the same through the C's own boundary (vtolgen_units_mu_d_35), SI in and out
        rt_si = Runtime(cfg, length_unit=c)
        rt_si.estimates = est
        assert np.array_equal(rt_si.mu_d(x, ref), mu)
        pt, vt = x[0:3] - ref[0:3], x[3:6] - ref[3:6]
        want = ref[6:9] - est[0:3] - K_p @ (c * z(pt / c)) - K_v * (c * z(vt / c))
        worst = max(worst, np.max(np.abs(mu - want)) / np.max(np.abs(want)))
    assert worst < 1e-14
    # and it is not the unit-width law (the test can tell the two apart)
    rt1 = Runtime(cfg)
    rt1.estimates = est
    assert np.max(np.abs(rt1.mu_d(x, ref) - mu)) > 1e-3


def test_a_wider_unit_is_refused_by_the_runtime_when_59_breaks():
    """Widths above 1 charge the gains more: the Crazyflie preset breaks (59) at c = 2.5 (c
    times its gains plus delta_a + delta_rz exceed g) and the runtime refuses it as it
    refuses any config that does."""
    from vtolgen.verify.bindings.runtime import RuntimeInitError
    cfg = load("crazyflie")
    cu = units.in_length_unit(cfg, 2.5)
    assert G.delta_mud(cu) < 0 < G.delta_mud(cfg)
    with pytest.raises(RuntimeInitError, match="ERR_MU_D3_BAR"):
        Runtime(cu)


@pytest.mark.parametrize("name", ("crazyflie", "hummingbird"))
def test_the_linearization_does_not_see_the_unit(name):
    """The slopes are kept, so the hover linearization's eigenvalues (every rate the tuner
    computes) are those of the SI config."""
    cfg = load(name)
    lam = np.sort_complex(np.linalg.eigvals(L.jacobian_at_hover(cfg)[0]))
    for c in (0.3, 3.0):
        lc = np.sort_complex(np.linalg.eigvals(L.jacobian_at_hover(units.in_length_unit(cfg, c))[0]))
        big = np.abs(lam) > 1e-3       # the neutral / weak modes are zero to rounding
        assert np.allclose(lc[big], lam[big], rtol=1e-8, atol=0)


@pytest.mark.parametrize("c", [0.3, 0.5])
def test_the_budgets_charge_c_times_the_gains(c):
    """(59), the worst-case thrust and theta1_hat's projection ball of the unit c, in SI:
    c (gains) + the SI bounds."""
    cfg = load("hummingbird")
    v, b = cfg.values, cfg.bounds
    cu = units.in_length_unit(cfg, c)
    Kp = G.K_p_35(v)
    eps = G.eps_alpha_1(v)
    gains3 = Kp[2, 2] + v["kv"] + 2 * v["k_theta"]
    assert c * G.mu_d3_bar_59(cu) == pytest.approx(c * gains3 + v["delta_a"] + b["delta_rz"] + eps, rel=1e-13)
    assert c * cu.values["gravity"] == pytest.approx(v["gravity"], rel=1e-15)
    gains = np.linalg.norm(Kp, 2) + v["kv"] + 2 * v["k_theta"]
    assert v["mass"] * c * G.u_t_bar(cu) == pytest.approx(
        v["mass"] * (v["gravity"] + b["delta_r"] + v["delta_a"] + c * gains + eps), rel=1e-13)
    assert c * projection_radii(cu.values)[0] == pytest.approx(v["delta_a"] + c * v["k_theta"], rel=1e-14)
    # (59) holds in the unit c = 0.3 with gains that break it in SI (three times K_p)
    stiff = cfg.replace(k1=3 * v["k1"])
    assert G.delta_mud(stiff) < 0 < G.delta_mud(units.in_length_unit(stiff, 0.3))
    # and so does the Hummingbird preset's own: its gains, tuned for its width 0.3 m, break
    # (59) with the paper's widths
    hb = config_mod.load(CONFIGS / "hummingbird.toml")
    assert G.delta_mud(hb) < 0 < G.delta_mud(units.in_flight_unit(hb))


def test_tune_in_length_unit_converts_both_ways():
    cfg = load("crazyflie")
    lim = T.Limits.default_for(cfg)
    lim.max_thrust = 0.575
    small = dict(samples=8, budget=12, starts=1, es_budget=6, seed=0)
    # c = 1: the tuner's own result, bit for bit
    b1, _, _ = T.tune(cfg, "practical", lim, **small)
    tuned, best, tau, peak_thrust, peak_torque = T.tune_in_length_unit(cfg, 1.0, lim, mode="practical", **small)
    assert best.gains == b1.gains and tau == 1 / b1.sigma and peak_thrust == b1.peak_thrust
    # c = 0.3: the SI config holds the unit's small-signal gains, torque gains times c^2
    c = 0.3
    tuned, best, tau, peak_thrust, _ = T.tune_in_length_unit(cfg, c, lim, mode="practical", **small)
    back = T.gains_of(units.in_length_unit(tuned, c))
    for k, g in best.gains.items():
        assert back[k] == pytest.approx(g, rel=1e-12), k
    si = T.gains_of(tuned)
    assert si["kp"] == pytest.approx(best.gains["kp"], rel=1e-12)
    assert si["kw_xy"] == pytest.approx(best.gains["kw_xy"] * c * c, rel=1e-12)
    assert tuned.length_unit == 1.0 and peak_thrust <= lim.max_thrust * (1 + 1e-12)


def test_bad_units_are_refused_named():
    for bad in (0, -1.0, math.nan, math.inf, True, "0.3", None, 1e-200, 1e20):
        with pytest.raises(ValueError, match="length_unit: expected a finite number of metres > 0"):
            units.check_unit(bad)
    with pytest.raises(ValueError, match="length_unit"):
        units.in_length_unit(load("default"), 0.0)


def test_limits_convert_the_same_way_from_the_config_and_directly(tmp_path):
    """The actuator limits of a config in the unit c (from its converted motors or explicit
    [vehicle] limits) are the SI limits converted (thrust / c, torque / c^2)."""
    src = (CONFIGS / "default.toml").read_text().replace(
        "[vehicle]\n", "[vehicle]\nthrust_max = 30.0\ntorque_max = [1.0, 1.0, 0.5]\n", 1)
    (tmp_path / "limits.toml").write_text(src)
    for cfg in (config_mod.load(tmp_path / "limits.toml"), load("crazyflie"), load("hummingbird")):
        si = T.Limits.default_for(cfg)
        for c in (0.3, 2.0):
            direct = si.in_length_unit(c)
            via = T.Limits.default_for(units.in_length_unit(cfg, c))
            assert via.max_thrust == pytest.approx(direct.max_thrust, rel=1e-14)
            assert np.allclose(via.max_torque, direct.max_torque, rtol=1e-14, atol=0)
            assert via.max_thrust != si.max_thrust


@pytest.mark.parametrize("name", PRESETS)
def test_the_c_conversion_is_derive_units(name):
    """runtime/vtolgen_units.c converts the parameters as derive/units.py does (the config part
    bit for bit; the actuator limits, which derive/actuators.py forms from the converted motor
    model in another order, to rounding), and a runtime in the unit c driven through
    vtolgen_units_step gives the outputs and estimates of the converted runtime driven with
    Python's scaling, bit for bit (to rounding where a limit clamps)."""
    from vtolgen.verify.bindings.runtime import rt_params_vector
    cfg = load(name)
    n = cfg.generated_vector().size
    for c in (0.3, 0.8):
        rt = Runtime(cfg, length_unit=c)
        want = rt_params_vector(units.in_length_unit(cfg, c), 0.1)
        assert np.array_equal(rt.params[:n + 3], want[:n + 3])
        # the torque box of derive/actuators.py subtracts the hover thrust from the rotors'
        # maximum: formed from the converted motors or converted after, it rounds apart by up
        # to ~10 ulp (2.2e-15 measured)
        assert np.allclose(rt.params[n + 3:], want[n + 3:], rtol=1e-14, atol=0)
        ref_rt = Runtime(units.in_length_unit(cfg, c))
        lu = units.LengthUnit(c)
        rng = np.random.default_rng(3)
        for _ in range(4):
            x, ref, est = random_point(rng, cfg)
            rt.estimates, ref_rt.estimates = est, lu.estimates_in(est)
            assert np.array_equal(rt.estimates, lu.estimates_out(ref_rt.estimates))
            (sa, ya), (sb, yb) = rt.step(x, ref, 0.002), ref_rt.step(lu.state_in(x), lu.reference_in(ref), 0.002)
            o = ref_rt.unpack(yb)
            assert sa == sb == "OK"
            want = np.concatenate([[o["u_t"] * c, o["thrust"] * c], o["torque"] * (c * c),
                                   o["theta1_dot"] * c, o["theta2_dot"] * c,
                                   o["theta3_dot"] * (c * c), o["q_d"], o["omega_d"],
                                   o["mu_d"] * c, o["q_tilde"], [o["c1"] * c]])
            assert rt.saturation == ref_rt.saturation
            if rt.saturation == 0:
                assert np.array_equal(ya, want)
            else:    # a clamp at a limit, which the two conversions round differently
                assert np.allclose(ya, want, rtol=1e-14, atol=0)   # as the limits above
            assert np.array_equal(rt.estimates, lu.estimates_out(ref_rt.estimates))
            assert np.allclose(rt.mu_d(x, ref), c * ref_rt.mu_d(lu.state_in(x), lu.reference_in(ref)),
                               rtol=1e-15, atol=0)
        assert rt.mu_d3_bar == pytest.approx(c * G.mu_d3_bar_59(units.in_length_unit(cfg, c)), rel=1e-14)


def test_the_c_refuses_a_bad_unit_and_changes_nothing():
    cfg = load("crazyflie")
    rt = Runtime(cfg, length_unit=0.3)
    lib = rt.lib
    out = np.zeros_like(rt.params)
    for bad in (0.0, -1.0, math.nan, math.inf, 1e-170, 1e170):   # c^2 not normal in double
        assert rt.status_name(lib.vtolgen_units_params(rt.params, bad, out)) == "ERR_LENGTH_UNIT"
        assert not out.any()
    rng = np.random.default_rng(4)
    x, ref, est = random_point(rng, cfg)
    rt.estimates = est
    before = rt.estimates
    y = np.zeros(rt._out.size)
    st = lib.vtolgen_units_step(rt._obj, math.nan, np.ascontiguousarray(x), np.ascontiguousarray(ref), 0.002, y)
    assert rt.status_name(st) == "ERR_LENGTH_UNIT" and np.array_equal(rt.estimates, before)
    x_enu = np.r_[x[0:6], 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0]
    st = lib.vtolgen_units_step_enu_flu(rt._obj, math.inf, x_enu, np.ascontiguousarray(ref), 0.002,
                                        np.zeros(4), y)
    assert rt.status_name(st) == "ERR_LENGTH_UNIT" and np.array_equal(rt.estimates, before)
    assert rt.status_name(lib.vtolgen_units_set_estimates(rt._obj, 0.0, np.zeros(9))) == "ERR_LENGTH_UNIT"
    assert np.array_equal(rt.estimates, before)
    for bad in (0.0, math.nan, "0.3"):
        with pytest.raises(ValueError, match="length_unit"):
            Runtime(cfg, length_unit=bad)


def test_a_float_runtime_in_a_length_unit_tracks_the_double_one():
    cfg = load("hummingbird")
    d, f = Runtime(cfg, "double", length_unit=0.3), Runtime(cfg, "float", length_unit=0.3)
    rng = np.random.default_rng(5)
    for _ in range(4):
        x, ref, est = random_point(rng, cfg)
        d.estimates, f.estimates = est, est
        (sd, yd), (sf, yf) = d.step(x, ref, 0.002), f.step(x, ref, 0.002)
        assert sd == sf == "OK"
        scale = np.maximum(np.abs(yd), 1e-3 * np.max(np.abs(yd)))
        assert np.max(np.abs(yf - yd) / scale) < 1e-3
