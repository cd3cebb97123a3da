"""The hover linearization of the closed-loop design model (verify/gains/linearize.py) checked by
computation: the equilibrium, the Jacobian against finite differences, the chart against the
quaternion model, the neutral directions, two hand-derived facts about the modes, and the
linear prediction against a nonlinear small-perturbation simulation."""
import numpy as np
import pytest

from vtolgen.paths import CONFIGS
from vtolgen.derive import config as config_mod
from vtolgen.verify.gains import linearize as L

THEOREM = CONFIGS / "theorem.toml"


@pytest.fixture(scope="module")
def thm():
    return config_mod.load(THEOREM)


def test_hover_is_an_equilibrium(cfg, thm):
    for c in (cfg, thm):
        xq, Q_eq, ref, dist, resid = L.hover_equilibrium(c)
        assert abs(np.linalg.norm(Q_eq) - 1) < 1e-15
        # rounding of a few hundred operations on O(10) numbers; the rates are O(1) away from it
        assert resid < 1e-12
        f = L.closed_loop(c.n)["quat_rhs"]
        assert np.linalg.norm(np.asarray(f(xq, c.vector(), dist, ref))) < 1e-12


def test_jacobian_against_central_differences(thm):
    """CasADi's AD Jacobian against central differences of the chart right-hand side.
    Step 1e-6: truncation O(h^2 f''') ~ 1e-10 and rounding O(eps f / h) ~ 1e-9 relative to the
    entries (||A|| ~ 1e2-1e3), so 1e-6 relative to ||A|| is a safe bound for both."""
    A, _, (xq, Q_eq, ref, dist, _) = L.jacobian_at_hover(thm)
    f = L.closed_loop(thm.n)["chart_rhs"]
    y0 = L.chart_of(xq, Q_eq)[0]
    h = 1e-6
    FD = np.empty_like(A)
    for j in range(L.N_CHART):
        e = np.zeros(L.N_CHART)
        e[j] = h
        FD[:, j] = (np.asarray(f(y0 + e, thm.vector(), dist, ref, Q_eq)).ravel()
                    - np.asarray(f(y0 - e, thm.vector(), dist, ref, Q_eq)).ravel()) / (2 * h)
    assert np.max(np.abs(FD - A)) <= 1e-6 * np.linalg.norm(A, 2)


def test_chart_and_quaternion_models_agree(thm):
    """The chart rates map to the quaternion model's rates: y' from the chart equals the chart
    coordinates' derivative of the quaternion trajectory (central difference in time)."""
    xq, Q_eq, ref, dist, _ = L.hover_equilibrium(thm)
    rng = np.random.default_rng(2)
    fq = L.closed_loop(thm.n)["quat_rhs"]
    fc = L.closed_loop(thm.n)["chart_rhs"]
    for _ in range(5):
        y = L.chart_of(xq, Q_eq)[0] + rng.normal(0, 0.05, L.N_CHART)
        x = L.quat_of(y, Q_eq)
        np.testing.assert_allclose(L.chart_of(x, Q_eq)[0], y, atol=1e-14)
        dx = np.asarray(fq(x, thm.vector(), dist, ref)).ravel()
        h = 1e-6
        dy = (L.chart_of(x + h * dx, Q_eq)[0] - L.chart_of(x - h * dx, Q_eq)[0]) / (2 * h)
        yd = np.asarray(fc(y, thm.vector(), dist, ref, Q_eq)).ravel()
        # the quaternion step leaves the unit sphere by O(h^2): relative error ~ 1e-9
        np.testing.assert_allclose(dy, yd, rtol=1e-6, atol=1e-6 * np.max(np.abs(yd)))


def test_neutral_directions_are_torque_free_estimate_combinations(cfg):
    """The null space of A lies in (theta2_hat, theta3_hat) and produces no torque: the
    over-parameterization of (65)-(70) (theta_a estimated twice, theta_b once, 6 numbers acting
    through a 3-vector torque). Its dimension is 6 - rank of the torque block; with no
    disturbance the hover is level, the yaw row of the block vanishes and one more direction
    becomes neutral (the weak one under a disturbance)."""
    for dist, expect_weak in ((None, 1), (np.zeros(6), 0)):
        A, C, _ = L.jacobian_at_hover(cfg, dist)
        m = L.modes(A, L.state_scales(cfg))
        N = m["null_basis"]
        assert m["neutral_count"] == 6 - np.linalg.matrix_rank(
            C[1:4, 15:21], tol=L.RANK_RTOL * np.linalg.norm(C[1:4, 15:21], 2))
        assert m["n_weak"] == expect_weak
        assert m["neutral_count"] + m["n_weak"] == 4
        assert m["off_block"] == 0.0   # theta2, theta3 act through Omega' alone, exactly
        for j in range(N.shape[1]):
            v = N[:, j]
            assert np.linalg.norm(A @ v) <= 1e-14 * m["normA"]
            assert np.linalg.norm(C[1:4] @ v) <= 1e-14 * np.linalg.norm(C[1:4], 2)
        # the eigenvalues on the complement are A's non-zero eigenvalues
        lam_all = np.linalg.eigvals(A)
        for lam in m["eigenvalues"]:
            assert np.min(np.abs(lam_all - lam)) <= 1e-6 * max(abs(lam), 1e-3)
        # right and left eigenvectors of A, biorthonormal
        V, W = m["V"], m["W"]
        np.testing.assert_allclose(A @ V, V * m["eigenvalues"][None, :], atol=1e-9 * m["normA"])
        np.testing.assert_allclose(W @ A, m["eigenvalues"][:, None] * W, atol=1e-9 * m["normA"])
        np.testing.assert_allclose(W @ V, np.eye(len(m["eigenvalues"])), atol=1e-9)


def test_weak_mode_is_slow_and_lives_in_the_estimates(cfg):
    m = L.modes(L.jacobian_at_hover(cfg)[0], L.state_scales(cfg))
    (k,) = np.where(m["weak"])[0]
    shares = L.participation(m["V"], m["W"], k)
    assert shares["theta2"] + shares["theta3"] > 0.99
    assert m["slowest"] == k and m["slowest_visible"] != k
    assert -m["eigenvalues"][k].real < 1e-3 * -m["eigenvalues"][m["slowest_visible"]].real


def test_vertical_axis_is_the_hand_derived_cubic(cfg, thm):
    """Without disturbance the vertical axis decouples: its poles are the roots of
    s^3 + (k_v + k_theta) s^2 + (k_p + k_theta k_v + gamma_theta1 Gamma_zz) s + k_theta k_p,
    k_p = k1 / Gamma_zz (from (31)-(35), (37), (50)-(51) with phi = I, mu~_3 = 0)."""
    for c in (cfg, thm, cfg.replace(Gamma_v=np.diag([0.5, 0.5, 2.0]), k_theta=1.3, kv=0.7)):
        v = c.values
        A, _, _ = L.jacobian_at_hover(c, np.zeros(6))
        lam = np.linalg.eigvals(A)
        Gz = v["Gamma_v"][2][2]
        kp = v["k1"] / Gz
        roots = np.roots([1.0, v["kv"] + v["k_theta"],
                          kp + v["k_theta"] * v["kv"] + v["gamma_theta1"] * Gz, v["k_theta"] * kp])
        for r in roots:
            assert np.min(np.abs(lam - r)) < 1e-9 * max(1.0, abs(r))


def test_theta1_tilde_mode_decays_at_k_theta(cfg):
    """theta1~ = theta_a - theta1_hat - k_theta z(v~) of (28) obeys
    theta1~' = -k_theta phi(v~) theta1~ - gamma_theta1 (Gamma_v v~ + gamma_q phi K_v Phi^T q~ + alpha)
    ((33), (34), (50), (51)): the functional w = -theta1_hat - k_theta v~ is a left eigenvector
    of A with eigenvalue -k_theta up to terms proportional to gamma_theta1."""
    for gth1 in (1e-6, 1e-3):
        c = cfg.replace(gamma_theta1=gth1, k_theta=0.7)
        A, _, _ = L.jacobian_at_hover(c)
        for i in range(3):
            w = np.zeros(L.N_CHART)
            w[12 + i], w[3 + i] = -1.0, -0.7
            resid = np.linalg.norm(w @ A + 0.7 * w)
            assert resid < 30 * gth1 * np.linalg.norm(w)   # O(gamma_theta1), coefficient O(10)
            assert resid > 0.01 * gth1 * np.linalg.norm(w)  # and not zero: the coupling is real


def test_linear_prediction_against_nonlinear_simulation(thm):
    """The nonlinear design model from hover + a d (RK4, quaternion form) against
    expm(A t) a d: the relative discrepancy is small and halves when a halves (quadratic first
    neglected term), and the slowest mode's modal coordinate decays at -Re(lambda)."""
    chk = L.check_against_simulation(thm, amplitudes=(1e-2, 5e-3), max_steps=20000)
    e1, e2 = chk["runs"][0]["rel_error"], chk["runs"][1]["rel_error"]
    assert e1 < 0.05
    assert 0.4 < e2 / e1 < 0.6
    assert chk["measured_decay_rate"] == pytest.approx(chk["predicted_decay_rate"], rel=0.01)
    assert chk["runs"][0]["quat_norm_drift"] < 1e-8


def test_analyze_reports_the_slowest_mode(thm):
    a = L.analyze(thm)
    s = a["slowest_visible"]
    rest = [m for m in a["modes"] if not m["weak"]]
    assert s["decay_rate"] == pytest.approx(min(m["decay_rate"] for m in rest), rel=1e-12)
    assert a["slowest"]["decay_rate"] == pytest.approx(min(m["decay_rate"] for m in a["modes"]))
    assert s["time_constant"] == pytest.approx(1 / s["decay_rate"], rel=1e-12)
    assert sum(s["participation"].values()) == pytest.approx(1.0, rel=1e-12)
    assert s["lives_in"] and not a["unstable"]


def test_hover_plateau_is_the_weak_mode():
    """The few-nanometre position error a hover under a tilting disturbance levels off at (the
    Hummingbird preset in rotorpy and in the design model alike) is the weak mode's: its modal
    amplitude at 30 s, times its right eigenvector, gives the position error of the nonlinear
    design model (RK4 from rest, estimates zero; in the unit the preset flies in, its saturation
    width) to a fraction of a percent; the mode lives in theta2_hat, theta3_hat with a yaw error
    and decays by less than 1 % over the 30 s (~1e-4 1/s), so the error stays. Under a vertical
    force the hover is level, there is no weak mode, and the error reaches rounding."""
    from vtolgen.derive.units import in_flight_unit
    hb = in_flight_unit(config_mod.load(CONFIGS / "hummingbird.toml"))
    dt, T = 0.002, 30.0
    xq0 = np.zeros(L.N_QUAT)
    xq0[6] = 1.0
    P = L.GROUP_SLICES
    theta_a = L.disturbance(hb)[0:3]
    for dist in (L.disturbance(hb), np.r_[0.0, 0.0, np.linalg.norm(theta_a), np.zeros(3)]):
        A, _, (xq_eq, Q_eq, ref, d, _) = L.jacobian_at_hover(hb, dist)
        m = L.modes(A, L.state_scales(hb))
        X = L.simulate(hb, xq0, d, ref, dt, int(round(T / dt)))
        dy = L.chart_of(X[-1], Q_eq)[0] - L.chart_of(xq_eq, Q_eq)[0]
        p_err = dy[P["p"]]
        if dist[0] == 0.0:
            assert m["n_weak"] == 0
            assert np.linalg.norm(p_err) < 1e-12
            continue
        (k,) = np.where(m["weak"])[0]
        a = m["W"][k] @ dy
        pred = np.real(m["V"][:, k] * a)
        assert np.linalg.norm(p_err) > 1e-10          # a plateau, far above rounding
        np.testing.assert_allclose(p_err, pred[P["p"]], rtol=1e-2, atol=1e-2 * np.linalg.norm(p_err))
        # its attitude part is a yaw error (body z of the chart), the rest of eps is rounding
        assert abs(dy[P["eps"]][2]) > 1e3 * np.linalg.norm(dy[P["eps"]][0:2])
        np.testing.assert_allclose(dy[P["eps"]][2], pred[P["eps"]][2], rtol=1e-2)
        assert 0 < -m["eigenvalues"][k].real * T < 1e-2
