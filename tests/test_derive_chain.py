"""The derivation checked by computation: AD against finite differences of a simulated
trajectory, the reconstructed (garbled) equations, Lemmas 1-2, and the V1-dot identity (57)."""
import casadi as ca
import numpy as np
import pytest

from vtolgen.derive import chain
from vtolgen.derive.so3 import Z_HAT, quat_mul_2
from vtolgen.verify.bindings.backends import casadi_functions
from vtolgen.verify.paper import identities
from vtolgen.verify.paper.design_trajectory import circle_reference, omega_d_fd_vs_ad, random_attitude


@pytest.fixture(scope="module")
def sym(cfg):
    inputs, s, out = chain.build_chain(cfg.n)
    derived_fn, _ = casadi_functions(cfg.n)
    par = np.asarray(derived_fn(cfg.vector())).reshape(-1)
    args = [inputs[k][0] for k in ("x", "est", "ref", "par")]
    return inputs, s, args, par


def fn(sym, exprs, extra=()):
    inputs, s, args, par = sym
    f = ca.Function("f", list(args) + list(extra), exprs)
    return lambda x, est, ref, *more: [np.asarray(v) for v in f(x, est, ref, par, *more)]


def test_omega_d_dot_matches_finite_differences_of_a_trajectory(cfg, sym):
    """Integrate the design model (v' = mu + theta_a, Q' from (5), theta1' from (51), an
    exogenous smooth Omega(t), a circle reference, heading 0) with CVODES at tight tolerance,
    and compare a 6th-order central difference of Omega_d(t) with f_Od + g_Od theta_a
    (verify/paper/design_trajectory.py). Both sides of theta1_hat's sphere are compared: one run
    starts inside the ball, one in the shell where the projection acts (dense samples there)."""
    inputs, s, args, par = sym
    t = ca.SX.sym("t")
    d1 = cfg.values["delta_a"] + cfg.values["k_theta"]
    direction = np.array([0.6, -0.48, 0.64]) / np.linalg.norm([0.6, -0.48, 0.64])
    y0s = [np.concatenate([[0.5, -0.3, -0.2], [0.2, 0.1, -0.4], random_attitude(), theta1_0])
           for theta1_0 in (0.2 * direction, (d1 + 0.6 * cfg.values["eps_alpha"][0]) * direction)]
    worst, compared = omega_d_fd_vs_ad(inputs, s, par, t, circle_reference(t),
                                       np.array([0.4, -0.3, 0.25]), y0s, 3.0, 5e-4,
                                       every=14, dense=400)
    print("Omega_d' AD vs finite differences: worst relative error", worst, compared)
    assert compared[1.0] >= 20 and compared[-1.0] >= 20, compared
    assert worst <= 1e-6


def test_g_omega_d_is_the_velocity_jacobian(cfg, sym, cases):
    """theta_a enters the design model only through v' = mu + theta_a, so g_Od = dOmega_d/dv:
    an independent check of the affine split (65)."""
    inputs, s, args, par = sym
    x_flat = inputs["x"][0]
    jac = ca.jacobian(s["Omega_d"], x_flat)[:, 3:6]
    f = fn(sym, [s["g_Od"], jac])
    for x, est, ref in cases[:200]:
        g, j = f(x, est, ref)
        assert np.max(np.abs(g - j)) <= 1e-10 * np.max(np.abs(j))


def test_translational_error_dynamics_31_to_36(cfg, sym, cases):
    """(31)-(34), (36) as reconstructed: v~' = f_v1 + theta1~ and
    theta1~' = -k_theta phi(v~) theta1~ + tau1 - theta1_hat', tau1 = -k_theta phi(v~) f_v1."""
    inputs, s, args, par = sym
    x_flat, x = inputs["x"]
    est_flat, est = inputs["est"]
    ref_flat, ref = inputs["ref"]
    P = inputs["par"][1]
    theta_a = ca.SX.sym("ta", 3)
    xdot, estdot, refdot = chain.design_model_rates(x, est, ref, s, theta_a)
    rates = [chain.STATE.flatten_sx(xdot), chain.ESTIMATES.flatten_sx(estdot),
             chain.REFERENCE.flatten_sx(refdot)]
    flats = [x_flat, est_flat, ref_flat]
    v_tilde = s["v_tilde"]
    theta1_tilde = theta_a - est["theta1"] - P["k_theta"] * chain.z_29(v_tilde)          # (28)
    vt_dot = chain.time_derivative(v_tilde, flats, rates)
    th_dot = chain.time_derivative(theta1_tilde, flats, rates)
    ph = chain.phi_30(v_tilde)
    tau1 = -P["k_theta"] * (ph @ (s["mu"] + est["theta1"] + P["k_theta"] * chain.z_29(v_tilde) - ref["r_d2"]))  # (34)
    f = fn(sym, [vt_dot - (s["f_v1"] + theta1_tilde),
                 th_dot - (-P["k_theta"] * (ph @ theta1_tilde) + tau1 - s["theta1_dot"]),
                 tau1 + P["k_theta"] * (ph @ s["f_v1"])], [theta_a])
    rng = np.random.default_rng(5)
    for x, est_v, ref_v in cases[:300]:
        ta = rng.normal(size=3)
        for r in f(x, est_v, ref_v, ta):
            assert np.max(np.abs(r)) <= 1e-10


def test_h_beta_split_45_52_55(cfg, sym, cases):
    """h_beta (45) from (42)-(43) equals h_beta1 (52, reconstructed) + W1 z(v~) + W2 q~ (53)-(55)."""
    inputs, s, args, par = sym
    est, ref, P = inputs["est"][1], inputs["ref"][1], inputs["par"][1]
    v_tilde, p_tilde, Phi = s["v_tilde"], s["p_tilde"], s["Phi"]
    ph_v = chain.phi_30(v_tilde)
    f_v2 = -P["K_p"] @ chain.z_29(p_tilde) - P["K_v"] * chain.z_29(v_tilde) + s["mu_tilde"] - est["theta1"]  # (38)
    f_mud = (ref["r_d3"] - s["theta1_dot"] - P["K_p"] @ (chain.phi_30(p_tilde) @ v_tilde)
             - P["K_v"] * (ph_v @ f_v2))                                                  # (42)
    g_mud = -P["K_v"] * ph_v                                                              # (43)
    h_beta = f_mud + g_mud @ (est["theta1"] + P["k_theta"] * chain.z_29(v_tilde))                # (45)
    W1, W2 = identities.W_54_55(s, P, Phi)
    h_beta2 = W1 @ chain.z_29(v_tilde) + W2 @ s["q_tilde"]                                       # (53)
    f = fn(sym, [h_beta - s["h_beta1"] - h_beta2, h_beta])
    worst = 0.0
    for x, est_v, ref_v in cases:
        d, hb = f(x, est_v, ref_v)
        worst = max(worst, np.max(np.abs(d)) / max(np.max(np.abs(hb)), 1.0))
    assert worst <= 1e-10, worst


def test_V1_dot_identity_57(cfg, sym, cases):
    """d/dt V1 of (48), by AD along the design model, equals the right-hand side of (57)
    (verify/paper/identities.py, at the heading-free cases of the paper: Phi_psi = Phi)."""
    inputs, s, args, par = sym
    assert all(np.all(ref[15:18] == 0) for _, _, ref in cases)
    worst = identities.worst_relative_residual(identities.V1_dot_57(inputs, s, par), cases, 1,
                                               seed=7)
    print("(57) identity: worst relative residual", worst)
    assert worst <= 1e-10, worst


def test_lemma1_thrust_and_attitude_extraction_12(cfg, sym, cases):
    """(12): g z_hat - u_t R_d^T z_hat = mu_d for the extracted u_t (14) and Q_d (15)-(16)."""
    from vtolgen.derive.so3 import rot_R
    inputs, s, args, par = sym
    g = inputs["par"][1]["gravity"]
    resid = g * Z_HAT - s["u_t"] * (rot_R(s["Q_d"]).T @ Z_HAT) - s["mu_d"]
    f = fn(sym, [resid, ca.norm_2(s["Q_d"]) - 1, s["mu_d"]])
    for x, est, ref in cases:
        r, nq, mud = f(x, est, ref)
        assert np.max(np.abs(r)) <= 1e-12 * max(1.0, np.max(np.abs(mud)))
        assert abs(nq.item()) <= 1e-14
    # and at random mu_d off the singular set L, including close to it (where the printed
    # c_1 = u_t + g - mu_d3 cancels: derive evaluates it in a stable form)
    mu = ca.SX.sym("mu", 3)
    gv = cfg.values["gravity"]
    u_t = chain.thrust_14(mu, gv)
    Qd = chain.Q_d_15_16(mu, u_t, chain.c1_19(u_t, mu, gv))
    lemma = ca.Function("lemma", [mu], [gv * Z_HAT - u_t * (rot_R(Qd).T @ Z_HAT) - mu])
    rng = np.random.default_rng(13)
    for k in range(2000):
        m = rng.normal(0, 5, 3)
        if k % 4 == 0:                      # near L: mu_d1, mu_d2 small, mu_d3 >= g
            m[:2] *= 1e-3
            m[2] = gv + abs(m[2])
        assert np.max(np.abs(np.asarray(lemma(m)))) <= 1e-12 * max(1.0, np.max(np.abs(m)))


def test_lemma2_Phi_is_the_derivative_map_17_19(cfg, sym, cases):
    """Q_d' by AD (any mu_d' direction) equals 1/2 Q_d ⊙ (0, Phi(mu_d) mu_d') of (17)-(18)."""
    inputs, s, args, par = sym
    mu = ca.SX.sym("mu", 3)
    mudot = ca.SX.sym("mudot", 3)
    g = cfg.values["gravity"]
    u_t = chain.thrust_14(mu, g)
    c1 = chain.c1_19(u_t, mu, g)
    Qd = chain.Q_d_15_16(mu, u_t, c1)
    lhs = ca.jtimes(Qd, mu, mudot)
    rhs = 0.5 * quat_mul_2(Qd, ca.vertcat(0, chain.Phi_19(mu, u_t, c1) @ mudot))
    f = ca.Function("f", [mu, mudot], [lhs - rhs, lhs])
    rng = np.random.default_rng(11)
    for _ in range(1000):
        m = rng.normal(0, 3, 3)
        m[2] = min(m[2], 9.0)          # stay off the singular set L of (13)
        d, l = f(m, rng.normal(size=3))
        assert np.max(np.abs(np.asarray(d))) <= 1e-12 * max(1.0, np.max(np.abs(np.asarray(l))))


def test_step_form_equals_explicit_split(cfg, sym, cases):
    """The step uses one forward sweep with theta_a := theta2_hat and one reverse sweep for
    g_Od^T I_b Omega~; the explicit form builds f_Od and g_Od first. Same numbers."""
    inputs, s, args, par = sym
    f = fn(sym, [s["torque"] - s["torque_explicit"], s["theta2_dot"] - s["theta2_dot_explicit"],
                 s["torque_explicit"], s["theta2_dot_explicit"]])
    for x, est, ref in cases:
        dt, dth, t, th = f(x, est, ref)
        assert np.max(np.abs(dt)) <= 1e-12 * max(1.0, np.max(np.abs(t)))
        assert np.max(np.abs(dth)) <= 1e-12 * max(1.0, np.max(np.abs(th)))
