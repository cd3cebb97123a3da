"""The numpy transcription of the paper composed into one whole controller step (a peer of
the benchmark: what evaluating the printed equations costs)."""

import numpy as np

from vtolgen.derive import chain
from vtolgen.verify.paper import transcription as pp

OUT = chain.STEP_OUTPUTS


def paper_step(P, X, E, Rf):
    """One controller step composed from the audit's numpy transcription verify/paper/transcription.py
    (batch: X (N, 13), E (N, 9), Rf (N, 15)), corrected where CORRECTIONS says; flat
    STEP_OUTPUTS rows (N, 29). (68)-(70) are written here with paper.py's helpers."""
    g = P["g"]
    p, v, Q, Om = X[:, 0:3], X[:, 3:6], X[:, 6:10], X[:, 10:13]
    th1, th2, th3 = E[:, 0:3], E[:, 3:6], E[:, 6:9]
    r, r_d1, r_d2, r_d3, r_d4 = (Rf[:, 3 * i:3 * i + 3] for i in range(5))
    Z1 = lambda mu, w: pp.Z1_74(mu, w, g)    # noqa: E731
    Z2 = lambda mu, w: pp.Z2_74(mu, w, g)    # noqa: E731
    p_tilde, v_tilde = pp.errors_7_8(p, v, r, r_d1)
    mu_d = pp.mu_d_35(r_d2, th1, p_tilde, v_tilde, P)
    u_t = pp.u_t_14(mu_d, g)
    Q_d = pp.Q_d_15_16(mu_d, g)
    c1 = pp.c1_19(u_t, mu_d, g)
    Phi = pp.Phi_19(mu_d, u_t, c1)
    R = pp.R_of_Q(Q)
    Q_tilde = pp.Q_tilde_20(Q_d, Q)
    q_tilde = Q_tilde[:, 1:]
    q_bar = pp.q_bar_40(Q_tilde)
    mu_tilde = pp.mu_tilde_10(pp.mu_9(u_t, R, g), mu_d)
    f_v1 = pp.f_v1_37(p_tilde, v_tilde, mu_tilde, P)
    f_v2 = pp.f_v2_38(p_tilde, v_tilde, mu_tilde, th1, P)
    tau2 = pp.tau2_50(v_tilde, f_v1, Phi, q_tilde, P)
    th1_dot, alpha1 = pp.theta1_dot_51(th1, tau2, P)
    h_b1 = pp.h_beta1_52(r_d3, v_tilde, p_tilde, alpha1, P)
    Om_d = pp.Omega_d_56(Phi, h_b1, u_t, q_bar, R, v_tilde, q_tilde, P)
    f_mud = pp.f_mu_d_42(r_d3, th1, th1_dot, p_tilde, v_tilde, f_v2, P)
    g_mud = pp.g_mu_d_43(v_tilde, P)
    f_qt, g_qt = pp.f_q_tilde_75(Q_tilde, Om, Phi, f_mud), pp.g_q_tilde_76(Q_tilde, Phi, g_mud)
    f_mut = pp.f_mu_tilde_77(u_t, R, mu_d, f_mud, Om, g)
    g_mut = pp.g_mu_tilde_78(u_t, R, mu_d, g_mud, g)
    f_tau2 = pp.f_tau2_81(v_tilde, p_tilde, f_v1, f_v2, f_mut, mu_d, q_tilde, Phi, f_mud, f_qt, P,
                          pp.f_phi_73, Z2)
    g_tau2 = getattr(pp, pp.CORRECTIONS["82"]["function"])(
        v_tilde, f_v1, g_mut, mu_d, q_tilde, Phi, g_mud, g_qt, P, pp.f_phi_73, Z2)
    f_al = pp.f_alpha_83(th1, tau2, th1_dot, f_tau2, pp.eta1_dot_85(th1, th1_dot, P), P)
    g_al = pp.g_alpha_84(th1, tau2, g_tau2, P)
    f_qb = pp.f_q_bar_86(Q_tilde, f_qt, Phi, f_mud, Om)
    g_qb = pp.g_q_bar_87(Q_tilde, g_qt, Phi, g_mud)
    f_hb = pp.f_h_beta1_88(r_d4, v_tilde, p_tilde, f_v2, f_al, P, pp.f_phi_73)
    g_hb = pp.g_h_beta1_89(v_tilde, p_tilde, g_al, P, pp.f_phi_73)
    f_Od = pp.f_Omega_d_90(mu_d, h_b1, f_mud, Phi, f_hb, f_qt, u_t, q_bar, R, v_tilde, Om, f_qb,
                           f_v2, P, Z1)
    g_Od = pp.g_Omega_d_91(mu_d, h_b1, g_mud, Phi, g_hb, g_qt, u_t, q_bar, R, v_tilde, g_qb, P, Z1)
    Om_tilde = Om - Om_d                                                                  # (11)
    Ib = P["Ib"]
    zb = np.broadcast_to(pp.Z_HAT, Om.shape)
    torque = (-P["gq"] * q_tilde + pp.mv(pp.S(Om), pp.mv(Ib, Om)) - pp.mv(pp.S(zb) @ R, th3)
              + pp.mv(Ib, f_Od + pp.mv(g_Od, th2)) - pp.mv(P["Kw"], Om_tilde))            # (68)
    tau_2 = pp.tau_theta2_69(g_Od, Om_tilde, P)
    th2_dot = P["gth2"] * (tau_2 + pp.alpha_23(th2, P["delta_a"], tau_2, P["eps_alpha2"],
                                               P["delta_alpha"], P["n"]))             # (69)
    tau_3 = pp.tau_theta3_70(R, Om_tilde)
    th3_dot = P["gth3"] * (tau_3 + pp.alpha_23(th3, P["delta_b"], tau_3, P["eps_alpha3"],
                                               P["delta_alpha"], P["n"]))             # (70)
    fields = {"u_t": u_t[:, None], "thrust": P["m"] * u_t[:, None], "torque": torque,
              "theta1_dot": th1_dot, "theta2_dot": th2_dot, "theta3_dot": th3_dot, "q_d": Q_d,
              "omega_d": Om_d, "mu_d": mu_d, "q_tilde": Q_tilde, "c1": c1[:, None]}
    return np.concatenate([fields[f.name] for f in OUT.fields], axis=1)
