"""Lyapunov checks of the paper, by automatic differentiation.

V1 (48) and V2 (66) are written here in CasADi on derive's chain signals (theta1~ (28),
theta2~ = theta_a - theta2_hat, theta3~ = theta_b - theta3_hat, with theta_a, theta_b free
symbols, constant in time), and differentiated in time by AD:
  V1'  along the design model (v' = mu + theta_a, (5), (51)), Omega free;
  V2'  along the full design model with the control laws applied: I_b Omega' =
       -S(Omega) I_b Omega + S(z_hat) R theta_b + u (6) with u the torque (68) of derive's chain,
       theta2_hat' (69), theta3_hat' (70), theta1_hat' (51).
The audit rows then check, against the paper's numpy formulas of verify/paper/transcription.py:
  (49)-(50)  V1' = (49), with tau2 of (50), both lines: an identity
  (57)       V1' = (57): an identity
  (66)-(70)  V2' = the terms of (71) before the bounds, plus the projection terms: an identity
  (64), (71) the inequalities, on configurations where the gain conditions (62)-(63) hold,
             with eps_q of the one rule (gain_conditions) and delta_mud, u_t_bar from (58)-(59).
"""
import casadi as ca
import numpy as np

from vtolgen.derive import chain
from vtolgen.derive.so3 import S, Z_HAT

from vtolgen.verify.gains.conditions import eps_q_choice
from vtolgen.verify.paper import transcription as paper
from vtolgen.verify.paper.rows import Row

THETA_B = ca.SX.sym("theta_b", 3)
# The gains of V1, V2 enter as inputs of their own (not through derive's DERIVED): V1 and V2 are
# the audit's construction from (48) and (66).
_K1, _GQ, _GTH1, _KTH = (ca.SX.sym(n) for n in ("k1", "gamma_q", "gamma_theta1", "k_theta"))
_GTH2, _GTH3 = ca.SX.sym("gamma_theta2"), ca.SX.sym("gamma_theta3")
_GV, _IB = ca.SX.sym("Gamma_v", 3, 3), ca.SX.sym("I_b", 3, 3)
EXTRA_SYMBOLS = [_K1, _GQ, _GTH1, _KTH, _GTH2, _GTH3, _GV, _IB]


def extra_values(cfg, N):
    v = cfg.values
    return [v["k1"], v["gamma_q"], v["gamma_theta1"], v["k_theta"], v["gamma_theta2"],
            v["gamma_theta3"], ca.DM(np.asarray(v["Gamma_v"])), ca.DM(np.asarray(v["inertia"]))]


def V1_48_sx(s, est, theta_a):
    """(48) on derive's signals."""
    theta1_tilde = theta_a - est["theta1"] - _KTH * chain.z_29(s["v_tilde"])                    # (28)
    p_tilde, v_tilde = s["p_tilde"], s["v_tilde"]
    return (_K1 * ca.sqrt(1 + ca.dot(p_tilde, p_tilde)) + 0.5 * ca.dot(v_tilde, _GV @ v_tilde)
            + 2 * _GQ * (1 - s["Q_tilde"][0]) + ca.dot(theta1_tilde, theta1_tilde) / (2 * _GTH1))


def V2_66_sx(s, x, est, theta_a):
    """(66) on derive's signals."""
    Om_tilde = x["omega"] - s["Omega_d"]
    th2, th3 = theta_a - est["theta2"], THETA_B - est["theta3"]
    return (V1_48_sx(s, est, theta_a) + 0.5 * ca.dot(Om_tilde, _IB @ Om_tilde)
            + ca.dot(th2, th2) / (2 * _GTH2) + ca.dot(th3, th3) / (2 * _GTH3))


def ad_signals(inputs, s, flats, rates, n):
    """V1', V2' and theta1~' (28) by AD (added to the audit's truth Function); theta_a, theta_b
    are constant."""
    x, est, ref = inputs["x"][1], inputs["est"][1], inputs["ref"][1]
    theta_a = s["theta_a"]
    V1_dot = chain.time_derivative(V1_48_sx(s, est, theta_a), flats, rates)
    # the full design model with the control laws applied
    xdot, estdot, refdot = chain.design_model_rates(x, est, ref, s, theta_a)
    Om = x["omega"]
    xdot = dict(xdot)
    xdot["omega"] = ca.solve(_IB, -ca.cross(Om, _IB @ Om) + S(Z_HAT) @ (s["R"] @ THETA_B)
                             + s["torque"])                                              # (6)
    estdot = dict(estdot, theta2=s["theta2_dot"], theta3=s["theta3_dot"])              # (69)-(70)
    rates2 = [chain.STATE.flatten_sx(xdot), chain.ESTIMATES.flatten_sx(estdot),
              chain.REFERENCE.flatten_sx(refdot)]
    V2_dot = chain.time_derivative(V2_66_sx(s, x, est, theta_a), flats, rates2)
    theta1_tilde = theta_a - est["theta1"] - _KTH * chain.z_29(s["v_tilde"])                    # (28)
    return {"V1_dot": V1_dot, "V2_dot": V2_dot,
            "theta1_tilde_dot": chain.time_derivative(theta1_tilde, flats, rates)}


# --- gain conditions (62)-(63) -------------------------------------------------------------

def _delta_bounds(cfg):
    """delta_mud = g - mu_d3_bar (59) and u_t_bar = g + mu_d_bar (58), as the paper prints them."""
    P = paper.paper_params(cfg.values, cfg.n)
    dmud = P["g"] - paper.mu_d3_bar_59(P, cfg.bounds["delta_rz"])
    u_bar = P["g"] + paper.mu_d_bar_58(P, cfg.bounds["delta_r"])
    return P, dmud, u_bar


def gain_conditions(cfg):
    """(62)-(63) at the one eps_q rule of the project, vtolgen.verify.gains.conditions.eps_q_choice
    (the eps_q that maximizes the smaller relative margin of Delta_v and Delta_q: (62)-(63) hold
    for some eps_q exactly when they hold there), with Delta_v, Delta_q evaluated by the
    transcription of the printed formulas. Returns a dict with 'holds' (both positive definite)."""
    P, dmud, u_bar = _delta_bounds(cfg)
    if dmud <= 0:
        return {"holds": False, "delta_mud": dmud}
    eps_q, _ = eps_q_choice(cfg)
    if eps_q is None:
        return {"holds": False, "delta_mud": dmud, "u_t_bar": u_bar}
    Dv = paper.Delta_v_62(P, eps_q, dmud)
    Dq = paper.Delta_q_63(P, eps_q, dmud, u_bar)
    lv, lq = np.min(np.linalg.eigvalsh(Dv)), np.min(np.linalg.eigvalsh(Dq))
    return {"holds": bool(lv > 0 and lq > 0), "delta_mud": dmud, "u_t_bar": u_bar,
            "eps_q": eps_q, "Delta_v": Dv, "Delta_q": Dq, "lambda_min_Delta_v": lv,
            "lambda_min_Delta_q": lq}


def lyapunov_config(base):
    """A configuration where (62)-(63) hold: `base` with K_q scaled up (its shape kept) until
    lambda_min(K_q) is 1.5 times the bound (63) requires it to exceed at eps_q_c, half-way to
    the largest eps_q for which Delta_v (62) is positive definite. eps_q_c only constructs the
    configuration; whether (62)-(63) hold is decided by gain_conditions (the one rule)."""
    P, dmud, u_bar = _delta_bounds(base)
    if dmud <= 0:
        raise ValueError("lyapunov config: delta_mud <= 0 for the base configuration")
    eps_c = 0.5 * np.min(np.linalg.eigvalsh(P["Gv"])) * dmud**2 / (P["gq"] * P["kv"])
    Dq_unit = paper.Delta_q_63({**P, "Kq": np.eye(3)}, eps_c, dmud, u_bar)
    need = np.max(np.linalg.eigvalsh(np.eye(3) - Dq_unit))  # Delta_q = K_q - need I
    Kq = np.asarray(base.values["K_q"])
    Kq = Kq * (1.5 * need / np.min(np.linalg.eigvalsh(Kq)))
    cfg = base.replace(K_q=Kq)
    if not gain_conditions(cfg)["holds"]:
        raise AssertionError("lyapunov config: (62)-(63) do not hold after scaling K_q")
    return cfg


# --- rows ----------------------------------------------------------------------------------

def _alpha23(e):
    P = e["P"]
    a2 = paper.alpha_23(e["theta2"], P["delta_a"], paper.tau_theta2_69(e["g_Od"], e["Omega_tilde"], P),
                        P["eps_alpha2"], P["delta_alpha"], P["n"])
    a3 = paper.alpha_23(e["theta3"], P["delta_b"], paper.tau_theta3_70(e["R"], e["Omega_tilde"]),
                        P["eps_alpha3"], P["delta_alpha"], P["n"])
    return a2, a3


def _V1_terms(e):
    """The magnitudes of the terms of (57): the scale of its roundoff."""
    P = e["P"]
    m, d, z = paper.mv, paper.dot, paper.z_29
    th, v, q = e["theta1_tilde"], e["v_tilde"], e["q_tilde"]
    return (np.abs(P["kth"] / P["gth1"] * d(th, m(paper.phi_30(v), th)))
            + np.abs(P["kv"] * d(v, m(P["Gv"], z(v)))) + np.abs(P["gq"] * d(q, e["Omega_tilde"]))
            + np.abs(P["gq"] * d(q, m(e["Phi"] @ e["W1"], z(v))))
            + np.abs(P["gq"] * d(q, m(P["Kq"] + e["Phi"] @ e["W2"], q)))
            + np.abs(d(th, e["alpha1"])) + np.abs(P["gq"] * d(q, e["Omega"])))


def _V2_terms(e):
    a2, a3 = _alpha23(e)
    d = paper.dot
    return (_V1_terms(e) + np.abs(d(e["Omega_tilde"], paper.mv(e["P"]["Kw"], e["Omega_tilde"])))
            + np.abs(d(e["theta2_tilde"], a2)) + np.abs(d(e["theta3_tilde"], a3)))


def _v1_49_50(e, v):
    P = e["P"]
    h_beta = paper.h_beta_45(e["f_mu_d"], e["g_mu_d"], e["theta1"], e["v_tilde"], P)
    tau2_line2 = paper.tau2_50(e["v_tilde"], e["f_v1"], e["Phi"], e["q_tilde"], P)
    tau1 = paper.tau1_34(e["v_tilde"], e["mu"], e["theta1"], e["r_d2"], P)
    tau2_line1 = paper.tau2_50_first_line(tau1, e["v_tilde"], e["g_mu_d"], e["Phi"], e["q_tilde"], P)
    out = []
    for tau2 in (tau2_line2, tau2_line1):
        out.append(paper.V1_dot_49(e["theta1_tilde"], e["v_tilde"], e["q_tilde"], e["q_bar"], e["R"],
                                   e["u_t"], e["Omega"], e["Phi"], h_beta, tau2, e["theta1_dot"], P))
    return np.stack(out, axis=1)


def _deltas(e):
    """Delta_v (62), Delta_q (63) of the configuration (gain_conditions, in the env)."""
    c = e["gain_conditions"]
    return c["Delta_v"], c["Delta_q"]


def rows():
    def ineq64(T, e, v):
        Dv, Dq = _deltas(e)
        rhs = paper.V1_dot_bound_64(e["theta1_tilde"], e["v_tilde"], e["q_tilde"], e["Omega_tilde"], Dv, Dq,
                                    e["P"])
        lhs = T["V1_dot"]
        return lhs, rhs, np.abs(lhs) + np.abs(rhs)

    def ineq71(T, e, v):
        Dv, Dq = _deltas(e)
        rhs = paper.V2_dot_bound_71(e["theta1_tilde"], e["v_tilde"], e["q_tilde"], e["Omega_tilde"], Dv, Dq,
                                    e["P"])
        lhs = T["V2_dot"]
        return lhs, rhs, np.abs(lhs) + np.abs(rhs)

    holds = lambda cfg: gain_conditions(cfg)["holds"]
    return [
        Row("49-50", "49-50", "V1' of (48) = (49), with tau2 of (50) (second line, then first)",
            _v1_49_50, lambda T, e: np.stack([T["V1_dot"]] * 2, axis=1), kind="identity",
            scale=lambda T, e: _V1_terms(T)),
        Row("57", "57", "V1' of (48) with Omega_d (56) applied",
            lambda e, v: paper.V1_dot_57(e["theta1_tilde"], e["v_tilde"], e["q_tilde"], e["Omega_tilde"],
                                         e["Phi"], e["W1"], e["W2"], e["alpha1"], e["P"]),
            lambda T, e: T["V1_dot"], kind="identity", scale=lambda T, e: _V1_terms(T)),
        Row("66-70", "66-70", "V2' of (66) with (68)-(70) applied, exact (before the bounds of (71))",
            lambda e, v: paper.V2_dot_after_68_70(
                e["theta1_tilde"], e["theta2_tilde"], e["theta3_tilde"], e["v_tilde"], e["q_tilde"],
                e["Omega_tilde"], e["Phi"], e["W1"], e["W2"], e["alpha1"], *_alpha23(e), e["P"]),
            lambda T, e: T["V2_dot"], kind="identity", scale=lambda T, e: _V2_terms(T)),
        Row("64", "64", "V1' <= (64) where (62)-(63) hold", ineq64, kind="inequality", where=holds),
        Row("71", "71", "V2' <= (71) where (62)-(63) hold", ineq71, kind="inequality", where=holds),
    ]
