"""Theorem 1's conditions (verify/gains/conditions.py) against independent numeric computations, and a
config violating each condition in turn reported failing."""
import math

import numpy as np
import pytest

from vtolgen.paths import CONFIGS
from vtolgen.derive import config as config_mod
from vtolgen.verify.gains import conditions as G
from vtolgen.verify.bindings.backends import make_backend
from vtolgen.verify.bindings.random_cases import random_cases
from vtolgen.derive import chain

THEOREM = CONFIGS / "theorem.toml"
G_Z = np.array([0.0, 0.0, 1.0])


@pytest.fixture(scope="module")
def thm():
    return config_mod.load(THEOREM)


def rows_by_key(cfg, **kw):
    rows, choice = G.evaluate(cfg, **kw)
    return {r.key: r for r in rows}, choice


def Phi_19_numpy(mu_d, g):
    """(19) transcribed independently in numpy."""
    m1, m2, m3 = mu_d
    u = np.linalg.norm(g * G_Z - mu_d)
    c1 = u + g - m3
    Psi = np.array([[-m1 * m2, -m2 * m2 + u * c1, m2 * c1],
                    [m1 * m1 - u * c1, m1 * m2, -m1 * c1],
                    [m2 * u, -m1 * u, 0.0]])
    return Psi / (u * u * c1), u


def with_bounds(cfg, **b):
    c = cfg.replace()
    c.bounds.update(b)
    return c


def with_plant(cfg, **p):
    c = cfg.replace()
    c.plant.update(p)
    return c


# --- the committed theorem config: every row holds ------------------------------------------

def test_theorem_config_satisfies_every_condition(thm):
    rows, choice = G.evaluate(thm)
    bad = [(r.key, r.value, r.bound) for r in rows if not r.passed]
    assert not bad, bad
    assert G.verdict(rows)
    assert choice["interval"] is not None and choice["interval"][0] < choice["eps_q"] < choice["interval"][1]


# --- each formula against an independent computation ----------------------------------------

def test_mu_d_bounds_58_59_dominate_the_controllers_own_mu_d(thm):
    """(58)-(59) and the thrust bounds against mu_d and u_t computed by the controller chain
    itself at random admissible states (estimates inside their projection balls, references
    inside Assumption 1's bounds)."""
    be = make_backend(thm, "casadi")
    o_mu, o_ut = chain.OUTPUTS.offsets["mu_d"], chain.OUTPUTS.offsets["u_t"]
    mus, uts = [], []
    for x, est, ref in random_cases(thm, 400, seed=11):
        y = be.evaluate(x, est, ref)
        mus.append(y[o_mu:o_mu + 3])
        uts.append(y[o_ut])
    mus, uts = np.array(mus), np.array(uts)
    g = thm.values["gravity"]
    assert np.max(np.linalg.norm(mus, axis=1)) <= G.mu_d_bar_58(thm)
    assert np.max(mus[:, 2]) <= G.mu_d3_bar_59(thm)
    assert np.min(uts) >= G.delta_mud(thm) and np.max(uts) <= G.u_t_bar(thm)
    # u_t (14) is ||g z - mu_d||: the chain's thrust agrees with the formula
    np.testing.assert_allclose(uts, np.linalg.norm(g * G_Z - mus, axis=1), rtol=1e-12)


def test_58_59_are_attained_by_an_explicit_admissible_point(thm):
    """The bounds are tight: an explicit admissible point (every block aligned with the worst
    direction) reaches them, and the numerical sups of the table agree with it."""
    v, b = thm.values, thm.bounds
    Kp = G.K_p_35(v)
    U, s, Vt = np.linalg.svd(Kp)
    u1 = U[:, 0]
    rho1 = v["delta_a"] + v["k_theta"] + v["eps_alpha"][0]   # theta1_hat's margin
    Kv = v["kv"] + v["k_theta"]
    # direction of u1 chosen with a non-positive z component so that z^T r'' <= delta_rz holds
    d = u1 if u1[2] <= 0 else -u1
    r2 = b["delta_r"] * d
    assert np.linalg.norm(r2) <= b["delta_r"] and r2[2] <= b["delta_rz"]
    mu = r2 + rho1 * d + s[0] * d + Kv * d     # -theta1 = rho1 d, -K_p e = s1 d, -K_v z = Kv d
    assert np.linalg.norm(mu) == pytest.approx(G.mu_d_bar_58(thm), rel=1e-12)
    ex = G.admissible_extremes(thm)
    assert ex["sup_mu_d"] == pytest.approx(G.mu_d_bar_58(thm), rel=1e-9)
    # (59): along +z, with the z-row of K_p
    kz = Kp.T @ G_Z
    r2z = np.array([0.0, 0.0, min(b["delta_rz"], b["delta_r"])])
    mu3 = r2z[2] + rho1 + np.linalg.norm(kz) + Kv
    assert mu3 == pytest.approx(G.mu_d3_bar_59(thm), rel=1e-12)
    assert ex["sup_mu_d3"] == pytest.approx(mu3, rel=1e-9)
    assert ex["inf_u_t"] >= G.delta_mud(thm) * (1 - 1e-12)
    assert ex["sup_u_t"] <= G.u_t_bar(thm) * (1 + 1e-12)


def test_Phi_F_60_closed_form_and_bound(thm):
    """(60) against the Frobenius norm of (19) built in numpy, at random mu_d; and the bound
    sqrt(2)/delta_mud over random admissible mu_d (mu_d3 <= mu_d3_bar)."""
    rng = np.random.default_rng(5)
    g = thm.values["gravity"]
    for _ in range(300):
        mu = rng.normal(0, 4, 3)
        if mu[2] > g - 0.5:
            continue
        Phi, u = Phi_19_numpy(mu, g)
        assert G.Phi_F_60(u, mu[2], g) == pytest.approx(np.linalg.norm(Phi, "fro"), rel=1e-12)
    dm, bound = G.delta_mud(thm), math.sqrt(2) / G.delta_mud(thm)
    worst = 0.0
    for _ in range(3000):
        d = rng.normal(size=3)
        mu = d / np.linalg.norm(d) * rng.uniform(0, G.mu_d_bar_58(thm))
        if mu[2] > G.mu_d3_bar_59(thm):
            continue
        worst = max(worst, np.linalg.norm(Phi_19_numpy(mu, g)[0], "fro"))
    assert worst <= bound
    # at (0, 0, mu_d3_bar) the bound is reached: u_t = |mu_d3 - g| = delta_mud
    corner = np.array([0.0, 0.0, G.mu_d3_bar_59(thm) - 1e-9 * dm])
    assert np.linalg.norm(Phi_19_numpy(corner, g)[0], "fro") == pytest.approx(bound, rel=1e-6)
    rows, _ = rows_by_key(thm)
    assert rows["60"].value <= bound * (1 + 1e-12) and rows["60"].value >= worst


def Delta_matrices_numpy(cfg, eps_q):
    """(62)-(63) transcribed independently."""
    v = cfg.values
    g, kv, kth = v["gravity"], v["kv"], v["k_theta"]
    Kp = v["k1"] * np.linalg.inv(v["Gamma_v"])
    mub = cfg.bounds["delta_r"] + v["delta_a"] + np.linalg.svd(Kp, compute_uv=False)[0] + kv \
        + 2 * kth + v["eps_alpha"][0]
    mu3 = v["k1"] * np.linalg.norm(np.linalg.inv(v["Gamma_v"])[2]) + kv + 2 * kth + \
        v["delta_a"] + cfg.bounds["delta_rz"] + v["eps_alpha"][0]
    dm, ub = g - mu3, g + mub
    Dv = kv * v["Gamma_v"] - v["gamma_q"] * kv**2 * eps_q / dm**2 * np.eye(3)
    Dq = v["K_q"] - (2 * math.sqrt(2) * kv * ub / dm
                     + 2 * v["gamma_theta1"] * v["gamma_q"] * (kv + kth) / dm**2
                     + kv**2 / (2 * eps_q)) * np.eye(3)
    return Dv, Dq


def test_Delta_v_Delta_q_62_63_by_numpy_eigenvalues(thm):
    rows, choice = rows_by_key(thm)
    eps = choice["eps_q"]
    Dv, Dq = Delta_matrices_numpy(thm, eps)
    assert rows["62"].value == pytest.approx(np.min(np.linalg.eigvalsh(Dv)), rel=1e-10)
    assert rows["63"].value == pytest.approx(np.min(np.linalg.eigvalsh(Dq)), rel=1e-10)
    # eps_q maximizes the smaller relative margin: no eps on a fine grid does better
    a = np.min(np.linalg.eigvalsh(thm.values["kv"] * thm.values["Gamma_v"]))
    k = np.min(np.linalg.eigvalsh(thm.values["K_q"]))

    def smaller(e):
        Dv, Dq = Delta_matrices_numpy(thm, e)
        return min(np.min(np.linalg.eigvalsh(Dv)) / a, np.min(np.linalg.eigvalsh(Dq)) / k)
    best = smaller(eps)
    grid = eps * np.exp(np.linspace(-3, 3, 601))
    assert max(smaller(e) for e in grid) <= best + 1e-12
    assert rows["62"].rel_margin == pytest.approx(best, rel=1e-9)
    # the interval: both definite strictly inside, one of them singular at each end
    lo, hi = choice["interval"]
    for e in (lo, hi):
        Dv, Dq = Delta_matrices_numpy(thm, e)
        assert min(abs(np.min(np.linalg.eigvalsh(Dv))), abs(np.min(np.linalg.eigvalsh(Dq)))) \
            < 1e-9 * np.max(np.abs(thm.values["K_q"]))
    for e in (lo * 1.001, hi * 0.999):
        Dv, Dq = Delta_matrices_numpy(thm, e)
        assert np.min(np.linalg.eigvalsh(Dv)) > 0 and np.min(np.linalg.eigvalsh(Dq)) > 0


def test_assumption_2_rows_by_numpy(thm):
    rows, _ = rows_by_key(thm)
    F = np.asarray(thm.plant["disturbance_force"])
    assert rows["A2.theta_a"].value == pytest.approx(np.sqrt(F @ F) / thm.values["mass"], rel=1e-14)
    assert rows["A2.theta_b"].value == pytest.approx(thm.plant["eps_M"] * np.sqrt(F @ F), rel=1e-14)


# --- a config violating each condition in turn ----------------------------------------------

NOT_SPD = np.diag([1.0, 1.0, -0.5])
ASYM = np.array([[1.0, 0.5, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]])
VIOLATIONS = [
    ("sign.mass", lambda c: c.replace(mass=-1.0)),
    ("sign.gravity", lambda c: c.replace(gravity=0.0)),
    ("sign.k1", lambda c: c.replace(k1=0.0)),
    ("sign.kv", lambda c: c.replace(kv=-0.1)),
    ("sign.k_theta", lambda c: c.replace(k_theta=0.0)),
    ("sign.gamma_q", lambda c: c.replace(gamma_q=0.0)),
    ("sign.gamma_theta1", lambda c: c.replace(gamma_theta1=-1.0)),
    ("sign.gamma_theta2", lambda c: c.replace(gamma_theta2=0.0)),
    ("sign.gamma_theta3", lambda c: c.replace(gamma_theta3=0.0)),
    ("sign.eps_alpha[0]", lambda c: c.replace(eps_alpha=0.0)),
    ("sign.eps_alpha[1]", lambda c: c.replace(eps_alpha=[0.1, -0.1, 0.1])),
    ("sign.eps_alpha[2]", lambda c: c.replace(eps_alpha=[0.1, 0.1, 0.0])),
    ("sign.delta_alpha", lambda c: c.replace(delta_alpha=0.0)),
    ("spd.inertia", lambda c: c.replace(inertia=NOT_SPD * 0.01)),
    ("spd.inertia", lambda c: c.replace(inertia=ASYM * 0.01)),
    ("spd.Gamma_v", lambda c: c.replace(Gamma_v=NOT_SPD)),
    ("spd.Gamma_v", lambda c: c.replace(Gamma_v=ASYM * c.values["Gamma_v"][0][0])),
    ("spd.K_q", lambda c: c.replace(K_q=NOT_SPD * 5)),
    ("spd.K_q", lambda c: c.replace(K_q=ASYM * c.values["K_q"][0][0])),
    ("spd.K_w", lambda c: c.replace(K_w=NOT_SPD * 0.1)),
    ("spd.K_w", lambda c: c.replace(K_w=ASYM * 0.1)),
    ("A1.delta_rz", lambda c: with_bounds(c, delta_rz=c.values["gravity"] + 0.1)),
    ("A1.delta_r", lambda c: with_bounds(c, delta_r=-0.5)),
    ("A2.theta_a", lambda c: with_plant(c, disturbance_force=[0.0, 0.0, 1.01 * c.values["delta_a"]
                                                              * c.values["mass"]])),
    ("A2.delta_a", lambda c: c.replace(delta_a=c.values["gravity"])),
    ("A2.theta_b", lambda c: with_plant(c, eps_M=1.01 * c.values["delta_b"] / np.linalg.norm(
        c.plant["disturbance_force"]))),
    ("59", lambda c: c.replace(k1=c.values["k1"] + c.values["Gamma_v"][2][2] * G.delta_mud(c) * 1.01)),
    ("delta_mud", lambda c: c.replace(kv=c.values["kv"] + G.delta_mud(c))),
    ("62", lambda c: c.replace(K_q=c.values["K_q"] * 0.01)),
    ("63", lambda c: c.replace(K_q=c.values["K_q"] * 0.01)),
    ("62", lambda c: c.replace(Gamma_v=c.values["Gamma_v"] * 1e-4, k1=c.values["k1"] * 1e-4)),
]


@pytest.mark.parametrize("key,make", VIOLATIONS, ids=[f"{k}-{i}" for i, (k, _) in enumerate(VIOLATIONS)])
def test_each_violation_is_reported_failing(thm, key, make):
    bad = make(thm)
    rows, _ = rows_by_key(bad, extremes=False)
    assert not rows[key].passed, (key, rows[key])
    assert key in G.failing(list(rows.values()))
    assert not G.verdict(list(rows.values()))


def test_62_and_63_fail_together_at_the_maximin_eps_q(thm):
    """At the chosen eps_q the two relative margins are equal, so (62) and (63) pass or fail
    together: violating one alone is impossible by construction (the tool reports whether an
    eps_q exists)."""
    for c in (thm, thm.replace(K_q=thm.values["K_q"] * 0.01)):
        rows, choice = rows_by_key(c, extremes=False)
        assert rows["62"].rel_margin == pytest.approx(rows["63"].rel_margin, rel=1e-9)
        assert rows["62"].passed == rows["63"].passed == (choice["interval"] is not None)


def test_thrust_limit_row(thm):
    limit = thm.values["mass"] * G.u_t_bar(thm)
    rows, _ = rows_by_key(thm, max_thrust=limit * 1.001, extremes=False)
    assert rows["thrust.max"].passed
    rows, _ = rows_by_key(thm, max_thrust=limit * 0.999, extremes=False)
    assert not rows["thrust.max"].passed and not G.verdict(list(rows.values()))


def test_info_row_does_not_decide_the_verdict(thm):
    """mu_d_bar < g is reported (a project requirement) but is not one of Theorem 1's
    hypotheses: a config with mu_d_bar >= g and every condition holding keeps its verdict."""
    # delta_r above g - (the rest of (58)) while delta_rz stays: only (58) grows
    v = thm.values
    rest = G.mu_d_bar_58(thm) - thm.bounds["delta_r"]
    c = with_bounds(thm, delta_r=v["gravity"] - rest + 0.5)
    rows, _ = rows_by_key(c, extremes=False)
    assert not rows["58.g"].passed and rows["58.g"].kind == "info"
    assert "58.g" not in G.failing(list(rows.values()))
    others = [r for r in rows.values() if r.key != "58.g"]
    assert G.verdict(list(rows.values())) == G.verdict(others)


def test_lemma_rows_fail_without_a_positive_delta_mud(thm):
    c = thm.replace(kv=thm.values["kv"] + G.delta_mud(thm) + 1.0)
    rows, _ = rows_by_key(c)
    assert not rows["u_t.lo"].passed and not rows["60"].passed
    assert math.isinf(rows["60"].value)
    assert not rows["62"].passed and not rows["63"].passed


def test_admissible_extremes_with_anisotropic_gains(thm):
    """With a non-diagonal Gamma_v the sups are below the bounds where these are not tight, and
    every numerical extreme lies on the right side of its bound."""
    Gv = np.array([[1.0, 0.3, 0.1], [0.3, 0.7, 0.0], [0.1, 0.0, 0.5]]) * thm.values["Gamma_v"][0][0]
    c = thm.replace(Gamma_v=Gv, k1=thm.values["k1"] * 0.5)
    ex = G.admissible_extremes(c)
    assert ex["sup_mu_d"] <= G.mu_d_bar_58(c) * (1 + 1e-12)
    assert ex["sup_mu_d3"] <= G.mu_d3_bar_59(c) * (1 + 1e-12)
    assert ex["inf_u_t"] >= G.delta_mud(c) * (1 - 1e-12)
    assert ex["sup_u_t"] <= G.u_t_bar(c) * (1 + 1e-12)
    assert ex["sup_Phi_F"] <= math.sqrt(2) / G.delta_mud(c) * (1 + 1e-12)


def test_58_59_use_the_margin_of_theta1_hat_only(thm):
    """(58), (59) bound mu_d of (35), which holds theta1_hat: only its margin eps_alpha[0]
    enters them (and the conditions built on delta_mud); the margins of theta2_hat and
    theta3_hat change no condition but their own sign rows."""
    e = thm.values["eps_alpha"]
    others = thm.replace(eps_alpha=[e[0], 3 * e[1], 0.5 * e[2]])
    assert G.mu_d_bar_58(others) == G.mu_d_bar_58(thm)
    assert G.mu_d3_bar_59(others) == G.mu_d3_bar_59(thm)
    assert G.delta_mud(others) == G.delta_mud(thm)
    first = thm.replace(eps_alpha=[e[0] + 0.1, e[1], e[2]])
    assert G.mu_d3_bar_59(first) == pytest.approx(G.mu_d3_bar_59(thm) + 0.1, rel=1e-14)
    assert G.mu_d_bar_58(first) == pytest.approx(G.mu_d_bar_58(thm) + 0.1, rel=1e-14)
