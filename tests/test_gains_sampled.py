"""The sampled-data analysis (verify/gains/sampled.py): motor lag, zero-order hold at the control
rate and delay in the hover linearization; its agreement with the nonlinear loop as the C
runtime runs it; margins; the tuner's use of it; the motor-model limits."""
import math

import numpy as np
import pytest

from vtolgen.paths import CONFIGS
from vtolgen.derive import config as config_mod
from vtolgen.verify.gains import linearize as L
from vtolgen.verify.gains import sampled as S
from vtolgen.verify.gains import tuning as TU
from vtolgen.derive.actuators import actuator_limits


@pytest.fixture(scope="module")
def blocks(cfg):
    return S.open_loop_blocks(cfg)


def test_blocks_rebuild_the_continuous_jacobian(cfg, blocks):
    """Plant, command and estimate-rate blocks put back together without lag are exactly the
    closed-loop Jacobian of verify/gains/linearize.py (same AD, another assembly)."""
    A, _, _ = L.jacobian_at_hover(cfg)
    assert np.max(np.abs(S.continuous_matrix(blocks) - A)) <= 1e-12 * np.linalg.norm(A, 2)


def test_fast_sampling_tends_to_the_continuous_loop(cfg, blocks):
    """ZOH at 20 kHz, no lag, no delay: the discrete loop's continuous-equivalent slowest
    decay rate is the continuous one to O(dt) (|lambda| dt ~ 5e-4 for the fastest mode)."""
    cm = L.modes(S.continuous_matrix(blocks), L.state_scales(cfg))
    sigma_c = -cm["eigenvalues"][cm["slowest_visible"]].real
    d = S.Discrete(blocks, S.LoopModel(20000.0), cm["null_basis"], cm["n_weak"])
    dm = S.discrete_modes(d, cm)
    assert abs(dm["decay_rate"] - sigma_c) <= 1e-3 * sigma_c
    assert d.neutral_residual() < 1e-14


def _perturbed_start(cfg, a):
    xq, Q_eq, ref, dist, _ = L.hover_equilibrium(cfg)
    y_eq = L.chart_of(xq, Q_eq)[0]
    d = L.standard_perturbation(cfg)[:S.N_PLANT]
    y0 = y_eq.copy()
    y0[:S.N_PLANT] += a * d
    return L.quat_of(y0, Q_eq)[:13], xq[13:22], y_eq, Q_eq, d


def _nonlinear(cfg, model, a, steps, blocks):
    x0, est0, y_eq, Q_eq, d = _perturbed_start(cfg, a)
    a0 = blocks["c0"].copy()
    a0[0] *= cfg.values["mass"]            # the motors at the hover command (N, N m)
    _, X, _ = S.simulate_sampled(cfg, model, x0, est0, steps / model.rate, a0=a0)
    Y = L.chart_of(np.hstack([X, np.zeros((len(X), 9))]), Q_eq)[:, :S.N_PLANT]
    return Y - y_eq[:S.N_PLANT], d


def test_discrete_linearization_agrees_with_the_simulated_loop(cfg, blocks):
    """The C runtime at 250 Hz, 30 ms motors, 6 ms delay (1.5 periods: both the integer and
    the fractional part of the delay), plant (3)-(6), 2 s from hover + a perturbation of
    every plant state: the discrete linear prediction matches to O(amplitude) (the first
    neglected term is quadratic: halving the perturbation halves the discrepancy)."""
    model = S.LoopModel(250.0, 0.03, 0.006)
    steps = 500
    errs = []
    for a in (1e-2, 5e-3):
        Ynl, d = _nonlinear(cfg, model, a, steps, blocks)
        Ylin = S.discrete_response(cfg, model, a * d, steps)
        errs.append(np.max(np.linalg.norm(Ynl - Ylin, axis=1))
                    / np.max(np.linalg.norm(Ylin, axis=1)))
    assert errs[0] < 5e-3
    assert 0.45 < errs[1] / errs[0] < 0.55


def test_motor_lag_destabilizes_a_loop_stable_without_it(cfg, blocks):
    """configs/default.toml at 500 Hz: stable without motor lag, unstable with a 150 ms rotor
    time constant: the analysis says so, and the nonlinear loop confirms it (a small
    perturbation decays in one case and grows in the other)."""
    fast, slow = S.LoopModel(500.0, 0.0), S.LoopModel(500.0, 0.15)
    assert S.analyze(cfg, fast, with_margins=False)["stable"]
    bad = S.analyze(cfg, slow, with_margins=False)
    assert not bad["stable"] and not bad["lagged_continuous"]["stable"]
    steps = 2000                                # 4 s
    grow = {}
    for name, model in (("fast", fast), ("slow", slow)):
        Y, _ = _nonlinear(cfg, model, 1e-3, steps, blocks)
        n = np.linalg.norm(Y[:, 0:6], axis=1)    # position and velocity errors
        grow[name] = n[-1] / n[0]
    assert grow["fast"] < 0.5
    # the linear growth per sample is the spectral radius: over 4 s that is
    r = bad["spectral_radius"] ** steps
    assert grow["slow"] > 2.0 and r > 2.0


def test_margins_are_where_stability_is_lost(cfg, blocks):
    """Each margin found by bisection is a stability boundary: just inside stable, just
    outside not; the phase margin falls and the gain margin does not rise as lag grows."""
    cm = L.modes(S.continuous_matrix(blocks), L.state_scales(cfg))
    prev = None
    for tau in (0.0, 0.03, 0.072):
        d = S.Discrete(blocks, S.LoopModel(500.0, tau), cm["null_basis"], cm["n_weak"])
        mg = S.margins(d, channels=("roll", "all"))
        for ch, m in mg.items():
            if m["gain_up"] < S.MARGIN_MAX_GAIN:
                assert d.stable(S.channel_gains(ch, m["gain_up"] * 0.999))
                assert not d.stable(S.channel_gains(ch, m["gain_up"] * 1.001))
            ph = math.radians(m["phase_margin_deg"])
            assert d.stable(S.channel_gains(ch, complex(np.exp(-1j * ph * 0.999))))
            assert not d.stable(S.channel_gains(ch, complex(np.exp(-1j * (ph * 1.001)))))
        if prev is not None:
            assert mg["roll"]["phase_margin_deg"] < prev["roll"]["phase_margin_deg"]
        prev = mg


def test_warning_when_the_design_is_faster_than_the_motors(cfg):
    """The fastest mode of the default design (~10 1/s) is beyond what 150 ms motors allow
    (1/tau = 6.7 1/s), not beyond what 5 ms motors allow."""
    assert S.analyze(cfg, S.LoopModel(500.0, 0.15), with_margins=False)["warning"]
    assert S.analyze(cfg, S.LoopModel(500.0, 0.005), with_margins=False)["warning"] is None


def test_loop_model_rejects_bad_values():
    for kw in ({"rate": 0.0}, {"rate": -5.0}, {"rate": 500.0, "motor_tau": -1e-3},
               {"rate": 500.0, "delay": float("nan")}, {"delay": 0.01}):
        with pytest.raises(ValueError):
            S.LoopModel(**kw)


def test_config_rejects_bad_runtime_section(tmp_path):
    text = (CONFIGS / "crazyflie.toml").read_text()
    for old, new, key in (("rate_hz = 500.0", "rate_hz = -1.0", "runtime.rate_hz"),
                          ("delay = 0.0", "delay = -0.01", "runtime.delay"),
                          ("delay = 0.0", "delay = 0.0\nspeed = 3", "runtime.speed")):
        p = tmp_path / "bad.toml"
        p.write_text(text.replace(old, new, 1))
        with pytest.raises(config_mod.ConfigError, match=key.replace(".", r"\.")):
            config_mod.load(p)


PRESETS = {"crazyflie": S.LoopModel(500.0, 0.072, 0.0),
           "hummingbird": S.LoopModel(500.0, 0.005, 0.0),
           "frame450": S.LoopModel(400.0, 0.03, 0.004)}


@pytest.mark.parametrize("name", sorted(PRESETS) + [f"{k}-theorem" for k in sorted(PRESETS)])
def test_preset_is_robust_in_the_sampled_model(name):
    """configs/<vehicle>.toml: the tuner's constraints hold for the committed (rounded)
    gains: stable at the preset's rate with its motors, every channel keeps >= 6 dB of gain
    and >= 30 deg (2 % tolerance for the rounding to 4 digits) of phase margin; a preset with
    a saturation width analysed in its unit, as `vtolgen gains` does."""
    from vtolgen.derive.units import in_flight_unit
    cfg = in_flight_unit(config_mod.load(CONFIGS / f"{name}.toml"))
    model = S.LoopModel.from_config(cfg)
    assert model == PRESETS[name.replace("-theorem", "")]
    r = S.analyze(cfg, model)
    assert r["stable"]
    for ch in S.CHANNELS:
        assert r["margins"][ch]["gain_margin_db"] >= 6.0
        assert r["margins"][ch]["phase_margin_deg"] >= 0.98 * 30.0
    if name.endswith("-theorem"):     # and every sufficient condition of Theorem 1
        from vtolgen.verify.gains import conditions as G
        rows, _ = G.evaluate(cfg, extremes=False)
        assert G.verdict(rows), G.failing(rows)


def test_tuner_rejects_gains_the_motors_cannot_follow():
    """The default gains scaled to the Crazyflie's inertia (the same continuous dynamics) are
    feasible for the continuous design model but violate the sampled loop's phase margin
    with 72 ms motors: the tuner's evaluation says so."""
    cf = config_mod.load(CONFIGS / "crazyflie.toml")
    d = config_mod.load(CONFIGS / "default.toml")
    g = TU.similarity_start(cf, d)
    lim = TU.Limits.default_for(cf)
    assert lim.loop == S.LoopModel(500.0, 0.072, 0.0)
    al = actuator_limits(cf)                        # the box the runtime clamps to
    assert lim.max_torque == al.torque_max and lim.max_thrust == al.thrust_max
    cand = TU.evaluate(cf, g, "practical", lim, simulate=False)
    assert "sampled loop" in cand.failing
    # the same gains on the continuous model (no loop model) have the default's time constant
    A, _, _ = L.jacobian_at_hover(TU.config_with(cf, g))
    Ad, _, _ = L.jacobian_at_hover(d)
    assert L.slowest_decay_rate(A) == pytest.approx(L.slowest_decay_rate(Ad), rel=1e-6)


def test_theorem_gain_set_is_per_vehicle(tmp_path):
    """`--gains theorem` uses the vehicle's own theorem set (FILE-theorem.toml beside a
    preset: every condition holds there, and the sampled loop with its motors is stable);
    a vehicle without one is an error, not the 1 kg gains."""
    from vtolgen.verify.gains import conditions as G
    from vtolgen.verify.closed_loop import scenarios as SC
    cf = config_mod.load(CONFIGS / "crazyflie.toml")
    thm = SC.config_for(cf, "theorem")
    own = config_mod.load(CONFIGS / "crazyflie-theorem.toml")
    assert all(np.array_equal(np.asarray(thm.values[k]), np.asarray(own.values[k]))
               for k in config_mod.SCHEMA["gains"])
    rows, _ = G.evaluate(thm, extremes=False)
    assert G.verdict(rows)
    assert S.analyze(thm, S.LoopModel.from_config(thm), with_margins=False)["stable"]
    # the 1 kg default keeps configs/theorem.toml
    d = config_mod.load(CONFIGS / "default.toml")
    assert SC.config_for(d, "theorem").values["k1"] == config_mod.load(
        CONFIGS / "theorem.toml").values["k1"]
    # another vehicle without a theorem file: a clear error
    p = tmp_path / "light.toml"
    p.write_text((CONFIGS / "default.toml").read_text().replace("mass = 1.0 ", "mass = 0.5 "))
    with pytest.raises(ValueError, match="no theorem gain set"):
        SC.config_for(config_mod.load(p), "theorem")


def test_circle_drag_error_is_the_linear_steady_state(cfg, blocks):
    """circle_drag_error (frequency response) against a time simulation of the same linear
    loop driven by the drag along the circle's velocity: the late error amplitude agrees."""
    D = np.array([0.45, 0.45, 0.9])
    pred = S.circle_drag_error(blocks, D, 0.0)
    A = S.continuous_matrix(blocks)
    w = 2 * math.pi * S.CIRCLE["freq"]
    R = S.CIRCLE["radius"]
    h, T = 2e-3, 40.0
    x = np.zeros(A.shape[0])

    def f(t, x):
        d = -D * (R * w * np.array([-math.sin(w * t), math.cos(w * t), 0.0]))
        dx = A @ x
        dx[3:6] += d
        return dx
    peak = 0.0
    for k in range(int(T / h)):
        t = k * h
        k1 = f(t, x)
        k2 = f(t + h / 2, x + h / 2 * k1)
        k3 = f(t + h / 2, x + h / 2 * k2)
        k4 = f(t + h, x + h * k3)
        x = x + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
        if t > T - 5.0:                      # one period is 5 s
            peak = max(peak, float(np.linalg.norm(x[0:3])))
    assert pred == pytest.approx(peak, rel=2e-2)


def test_command_noise_covariance_is_the_lyapunov_sum_and_refuses_bad_input(cfg, blocks):
    """sampled.command_noise_covariance against the covariance recursion computed another
    way: the doubling P_2N = P_N + M^N P_N M^N^T from the one-period input covariance (an
    independent algorithm; an off-by-one in the horizon would double-count the first period).
    Symmetric positive semi-definite, linear in the input covariance; bad input refused."""
    cm = L.modes(S.continuous_matrix(blocks), L.state_scales(cfg))
    d = S.Discrete(blocks, S.LoopModel(250.0, 0.03), cm["null_basis"], cm["n_weak"])
    inputs = np.diag([0.5, 1e-3, 2e-3, 5e-4])[:, :3]        # three independent noise sources
    steps = 256
    P = S.command_noise_covariance(d, inputs, steps * d.dt)
    M = d.matrix()
    G = np.zeros((d.n, 3))
    G[:d.na] = d.G_full @ inputs
    Pn, Mn = G @ G.T, M.copy()                               # one period: P_1, M^1
    for _ in range(8):                                       # 2^8 = 256 periods
        Pn, Mn = Pn + Mn @ Pn @ Mn.T, Mn @ Mn
    np.testing.assert_allclose(P, Pn[:3, :3], rtol=1e-9, atol=1e-12 * np.abs(Pn[:3, :3]).max())
    assert np.allclose(P, P.T) and np.min(np.linalg.eigvalsh(P)) >= -1e-12 * np.trace(P)
    np.testing.assert_allclose(S.command_noise_covariance(d, 3 * inputs, steps * d.dt), 9 * P,
                               rtol=1e-12)
    for bad, msg in ((np.ones((3, 2)), "inputs: expected a 4 x r matrix"),
                     (np.ones(4), "inputs: expected a 4 x r matrix")):
        with pytest.raises(ValueError, match=msg):
            S.command_noise_covariance(d, bad, 1.0)
    for h in (0.0, -1.0, float("nan")):
        with pytest.raises(ValueError, match="horizon: expected a duration > 0 s"):
            S.command_noise_covariance(d, inputs, h)
