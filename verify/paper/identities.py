"""The Lyapunov identities of the paper on derive's chain as built (any extension switched on),
by AD along the chain's own design model: one construction for every extension's tests.

  V1' (48) = (57)      V1 of (48), W1 (54), W2 (55) with Phi_psi (the heading extension's
                       R(Q_z(psi)) Phi; Phi itself at psi = 0), along design_model_rates
                       (with the drag extension: v' = mu + theta_a - D v);
  V2' (66) exact       along the full design model with the torque (68) applied through (6)
                       and theta2_hat' (69), theta3_hat' (70): the terms of (71) before the
                       bounds plus the three projection terms;
  (65) step form       Omega_d' affine in theta_a, g_Od = dOmega_d/dv, and the step form of
                       the torque and theta2_hat' equal to the explicit split.
Each builder returns a function of (x, est, ref, *extra) on the chain's parameter values. The
audit's own construction on config gains (verify/paper/lyapunov.py) audits the paper as
printed; this one checks that the identities carry over to what is generated.
"""
import casadi as ca
import numpy as np

from vtolgen.derive import chain
from vtolgen.derive.so3 import S, Z_HAT


def numeric(inputs, par, exprs, extra=()):
    """exprs as a numpy function of (x, est, ref, *extra) at the derived constants par."""
    args = [inputs[k][0] for k in ("x", "est", "ref", "par")]
    f = ca.Function("f", args + list(extra), exprs)
    return lambda x, est, ref, *more: [np.asarray(v) for v in f(x, est, ref, par, *more)]


def design_rates(inputs, s, theta_a):
    x, est, ref = inputs["x"][1], inputs["est"][1], inputs["ref"][1]
    return chain.design_model_rates(x, est, ref, s, theta_a)


def flat_rates(xdot, estdot, refdot):
    return [chain.STATE.flatten_sx(xdot), chain.ESTIMATES.flatten_sx(estdot),
            chain.REFERENCE.flatten_sx(refdot)]


def flats(inputs):
    return [inputs[k][0] for k in ("x", "est", "ref")]


def W_54_55(s, P, Phi):
    """(54)-(55): W1 = k_v^2 phi(v~), W2 = -2 k_v u_t phi(v~) R^T S(q_bar)
    - g_th1 g_q phi(v~) K_v Phi^T (Phi: the paper's, or Phi_psi of the heading extension)."""
    ph_v = chain.phi_30(s["v_tilde"])
    W1 = P["k_v"] ** 2 * ph_v
    W2 = (-2 * P["k_v"] * s["u_t"] * (ph_v @ s["R"].T @ S(s["q_bar"]))
          - P["gamma_theta1"] * P["gamma_q"] * P["K_v"] * (ph_v @ Phi.T))
    return W1, W2


def V1_terms(inputs, s, theta_a):
    """V1 of (48), the right-hand side of (57), and its part without the Omega~ term, with
    W1 (54) and W2 (55) as printed and Phi_psi in place of Phi."""
    x, est, P = inputs["x"][1], inputs["est"][1], inputs["par"][1]
    v_tilde, p_tilde, q_tilde, Phi = s["v_tilde"], s["p_tilde"], s["q_tilde"], s["Phi_psi"]
    k1 = (P["K_p"] @ P["Gamma_v"])[0, 0]
    theta1_tilde = theta_a - est["theta1"] - P["k_theta"] * chain.z_29(v_tilde)              # (28)
    V1 = (k1 * ca.sqrt(1 + ca.dot(p_tilde, p_tilde)) + 0.5 * ca.dot(v_tilde, P["Gamma_v"] @ v_tilde)
          + 2 * P["gamma_q"] * (1 - s["Q_tilde"][0])
          + ca.dot(theta1_tilde, theta1_tilde) / (2 * P["gamma_theta1"]))
    ph_v = chain.phi_30(v_tilde)
    W1, W2 = W_54_55(s, P, Phi)
    common = (-P["k_theta_over_gamma_theta1"] * ca.dot(theta1_tilde, ph_v @ theta1_tilde)
              - P["k_v"] * ca.dot(v_tilde, P["Gamma_v"] @ chain.z_29(v_tilde))
              - P["gamma_q"] * ca.dot(q_tilde, Phi @ (W1 @ chain.z_29(v_tilde)))
              - P["gamma_q"] * ca.dot(q_tilde, (P["K_q"] + Phi @ W2) @ q_tilde)
              - ca.dot(theta1_tilde, s["alpha1"]))
    rhs57 = common + P["gamma_q"] * ca.dot(q_tilde, x["omega"] - s["Omega_d"])
    return V1, rhs57, common


def V1_dot_57(inputs, s, par):
    """f(x, est, ref, theta_a) -> (V1' - (57), V1')."""
    theta_a = ca.SX.sym("ta", 3)
    V1, rhs, _ = V1_terms(inputs, s, theta_a)
    V1_dot = chain.time_derivative(V1, flats(inputs), flat_rates(*design_rates(inputs, s, theta_a)))
    return numeric(inputs, par, [V1_dot - rhs, V1_dot], [theta_a])


def V2_dot_exact(inputs, s, par):
    """f(x, est, ref, theta_a, theta_b) -> (V2' - the exact V2', V2'): V2 of (66) along the full
    design model, I_b Omega' = -S(Omega) I_b Omega + S(z_hat) R theta_b + u (6) with u of (68),
    theta2_hat' (69), theta3_hat' (70)."""
    x, est, P = inputs["x"][1], inputs["est"][1], inputs["par"][1]
    theta_a, theta_b = ca.SX.sym("ta", 3), ca.SX.sym("tb", 3)
    V1, _, common = V1_terms(inputs, s, theta_a)
    Om_tilde = s["Omega_tilde"]
    th2, th3 = theta_a - est["theta2"], theta_b - est["theta3"]
    V2 = (V1 + 0.5 * ca.dot(Om_tilde, P["inertia"] @ Om_tilde)
          + ca.dot(th2, th2) / (2 * P["gamma_theta2"]) + ca.dot(th3, th3) / (2 * P["gamma_theta3"]))
    xdot, estdot, refdot = design_rates(inputs, s, theta_a)
    Om = x["omega"]
    xdot = dict(xdot, omega=ca.solve(P["inertia"], -ca.cross(Om, P["inertia"] @ Om)
                                     + S(Z_HAT) @ (s["R"] @ theta_b) + s["torque"]))      # (6)
    estdot = dict(estdot, theta2=s["theta2_dot"], theta3=s["theta3_dot"])
    V2_dot = chain.time_derivative(V2, flats(inputs), flat_rates(xdot, estdot, refdot))
    tau2 = -s["gT_Ib_Omega_tilde"]                                                           # (69)
    tau3 = -(s["R"].T @ ca.cross(Z_HAT, Om_tilde))                                          # (70)
    alpha2 = s["theta2_dot"] / P["gamma_theta2"] - tau2
    alpha3 = s["theta3_dot"] / P["gamma_theta3"] - tau3
    rhs = common - ca.dot(Om_tilde, P["K_w"] @ Om_tilde) - ca.dot(th2, alpha2) - ca.dot(th3, alpha3)
    return numeric(inputs, par, [V2_dot - rhs, V2_dot], [theta_a, theta_b])


def worst_relative_residual(f, cases, n_extra, seed):
    """max over cases of |residual| / max(|value|, 1), the extra symbols drawn N(0, 1)."""
    rng = np.random.default_rng(seed)
    worst = 0.0
    for x, est, ref in cases:
        d, vd = f(x, est, ref, *(rng.normal(size=3) for _ in range(n_extra)))
        worst = max(worst, abs(d.item()) / max(abs(vd.item()), 1.0))
    return worst


def check_step_form(inputs, s, par, cases):
    """(65): Omega_d' affine in theta_a (build_chain raises otherwise: checked again),
    g_Od = dOmega_d/dv (theta_a enters the design model only through v'), and the step form
    (forward sweep with theta_a := theta2_hat, reverse sweep w.r.t. v) of the torque (68) and
    theta2_hat' (69) equal to the explicit split. Raises AssertionError on a failure."""
    assert ca.is_linear(s["Omega_d_dot"], s["theta_a"])
    jac = ca.jacobian(s["Omega_d"], inputs["x"][0])[:, 3:6]
    f = numeric(inputs, par, [s["g_Od"] - jac, jac, s["torque"] - s["torque_explicit"],
                              s["torque_explicit"], s["theta2_dot"] - s["theta2_dot_explicit"],
                              s["theta2_dot_explicit"]])
    for x, est, ref in cases:
        dg, j, dt, t, dth, th = f(x, est, ref)
        assert np.max(np.abs(dg)) <= 1e-10 * np.max(np.abs(j))
        assert np.max(np.abs(dt)) <= 1e-12 * max(1.0, np.max(np.abs(t)))
        assert np.max(np.abs(dth)) <= 1e-12 * max(1.0, np.max(np.abs(th)))
