"""The controller chain of Roberts & Tayebi, written once, in CasADi SX.

Each function is one equation of the paper (numbers in the names). `build_chain` strings them
together: errors (7)-(8) -> mu_d (35) -> u_t, Q_d (14)-(16) -> Q~ (20) -> mu~ (9)-(10),
f_v1 (37) -> tau2 (50) -> alpha (22)-(26) -> theta1' (51) -> h_beta1 (52) -> Omega_d (56)
-> Omega_d' = f_Omega_d + g_Omega_d theta_a (65) by automatic differentiation along the design
model -> torque (68), theta2' (69), theta3' (70).

Extension beyond the paper (labelled "heading extension" wherever it enters): the reference
carries a heading psi (with psi', psi''), and the desired attitude is the paper's extraction
composed with a rotation by psi about the desired body z axis, Q_d = Q_d(15)-(16) ⊙ Q_z(psi)
(Q_d_heading). The thrust direction, hence (7)-(55), is unchanged; Omega_d (56) gains the
rotated Phi and the feedforward psi' z_hat (beta of (17) for this Q_d, Lemma 2 composed with
the yaw). psi is the twist angle of Q_d about the vertical: psi = 2 atan2(q_d3, q_d0), the
heading of the desired body x axis once the desired attitude is brought level along the
shortest rotation (docs/attitude-extensions.md). With psi = psi' = psi'' = 0 every number is
the paper's, bit for bit (build_chain(n, heading=False) is the paper's chain as printed).

Extension beyond the paper (labelled "drag extension" wherever it enters; structural:
build_chain(n, drag=True), off by default, so the default chain is the one above, bit for bit):
a known linear drag in the design model, v' = mu + theta_a - D v (D constant, 1/s, world
frame, positive semi-definite, from the config). mu_d (35) gains + D v (drag_mu_d_35), so the
error dynamics v~' = f_v1 + theta1~ of (36)-(37) are the paper's exactly, and
mu_d' = f_mu_d + g_mu_d theta1~ with g_mu_d = D - K_v phi(v~) (paper: -K_v phi(v~)) and
f_mu_d gaining D (f_v1 + r''). Hence tau2 (50) gains -gamma_q D^T Phi^T q~ (drag_tau2_50: the
theta1~ term of V1' that the tuning function removes) and h_beta1 (52) gains D (f_v1 + r'') and
+gamma_theta1 gamma_q D^T Phi^T q~ (drag_h_beta1_52: the known part of mu_d', through
theta1_hat' = gamma_theta1 (tau2 + alpha1)); W1 (54), W2 (55) and (57) keep the paper's form.
Omega_d (56) is then formed as in the paper and Omega_d' (65) is AD along the design model with
the drag (design_model_rates). theta_a still enters only through v', so g_Omega_d = dOmega_d/dv
(the step form's reverse sweep) holds unchanged (docs/drag-extension.md).

Readings of the transcription applied here (each proved by a test that computes):
  (34) tau1 = -k_theta phi(v~) (mu + theta1_hat + k_theta z(v~) - r'')   [theta_1 read as theta1_hat]
  (36) v~' = f_v1 + theta1~   (the second line "= f_v1 + theta_2" is a transcription artefact)
  (42) f_mu_d has -theta1_hat' (the dot is lost in print)
  (52) h_beta1 = r''' - g_th1 Gamma_v v~ - g_th1 alpha(theta1_hat, delta_a + k_theta, tau2)
                 - K_p phi(p~) v~ + k_v phi(v~) K_p z(p~)   (alpha is a vector: no trailing v~)
"""
import casadi as ca

from .layout import Field, Layout
from .params import derived_layout
from .projection import alpha_23, eta1_correction_25
from .so3 import S, Z_HAT, quat_dot_5, quat_inv, quat_mul_2, rot_R

V3, M3 = (3,), (3, 3)

STATE = Layout("state", [
    Field("p", V3, "position, m, inertial (NED)"),
    Field("v", V3, "velocity, m/s, inertial (NED)"),
    Field("q", (4,), "attitude quaternion (q0, q1, q2, q3), scalar first, body FRD -> NED"),
    Field("omega", V3, "body angular velocity, rad/s, FRD"),
], "vehicle state")

ESTIMATES = Layout("estimates", [
    Field("theta1", V3, "theta1_hat, estimate of theta_a = F_d / m, m/s^2 (51)"),
    Field("theta2", V3, "theta2_hat, second estimate of theta_a, m/s^2 (69)"),
    Field("theta3", V3, "theta3_hat, estimate of theta_b = eps_M F_d, N m (70)"),
], "adaptive estimates (the controller's dynamic state)")

REFERENCE = Layout("reference", [
    Field("r", V3, "r, m"), Field("r_d1", V3, "r', m/s"), Field("r_d2", V3, "r'', m/s^2"),
    Field("r_d3", V3, "r''', m/s^3"), Field("r_d4", V3, "r'''', m/s^4"),
    Field("psi", (), "heading extension: psi, rad, twist of Q_d about NED z (0 = north)"),
    Field("psi_d1", (), "heading extension: psi', rad/s"),
    Field("psi_d2", (), "heading extension: psi'', rad/s^2"),
], "reference trajectory, its first four derivatives (inertial, NED), and the heading "
   "(extension; all zero is the paper's law)")

STEP_OUTPUTS = Layout("outputs", [
    Field("u_t", (), "u_t = T / m, m/s^2 (14)"),
    Field("thrust", (), "T = m u_t, N, along -body z"),
    Field("torque", V3, "u, N m, body axes (68)"),
    Field("theta1_dot", V3, "(51)"), Field("theta2_dot", V3, "(69)"), Field("theta3_dot", V3, "(70)"),
    Field("q_d", (4,), "Q_d (15)-(16), composed with the heading psi (extension)"),
    Field("omega_d", V3, "Omega_d (56), rad/s"),
    Field("mu_d", V3, "mu_d (35), m/s^2"),
    Field("q_tilde", (4,), "Q~ (20)"),
    Field("c1", (), "c_1 = u_t + g - mu_d3 of (19); 0 on the extraction singularity (13)"),
], "what one controller step computes")

SIGNALS = Layout("signals", [
    Field("f_omega_d", V3, "f_Omega_d of (65)"),
    Field("g_omega_d", M3, "g_Omega_d of (65)"),
], "the split (65) of Omega_d', for logging and verification (not needed by a step)")

# Python-side union of both, in this order: what `vtolgen eval` and the backends return.
OUTPUTS = Layout("all_outputs", STEP_OUTPUTS.fields[:8] + SIGNALS.fields + STEP_OUTPUTS.fields[8:],
                 "step outputs and signals")


# --- saturations (29)-(30) -----------------------------------------------------------------

def inv_sqrt_29(u):
    """(1 + u^T u)^(-1/2): the one division of z (29) and phi (30) of the same u."""
    return 1 / ca.sqrt(1 + ca.dot(u, u))


def z_29(u):
    """(29): z(u) = (1 + u^T u)^(-1/2) u."""
    return u * inv_sqrt_29(u)


def phi_30(u):
    """(30): phi(u) = dz/du = (1 + u^T u)^(-3/2) (I - S(u)^2)."""
    s = 1 + ca.dot(u, u)
    Su = S(u)
    return (ca.DM.eye(3) - Su @ Su) / (s * ca.sqrt(s))


def phi_30_times(u, w):
    """phi(u) w without forming phi: ((1 + u^T u) w - u (u^T w)) (1 + u^T u)^(-3/2),
    since I - S(u)^2 = (1 + u^T u) I - u u^T; (1 + u^T u)^(-3/2) as the cube of the
    (1 + u^T u)^(-1/2) of z (29): no division of its own (the derivative (65) of a cube of
    a shared reciprocal divides by nothing new either)."""
    s = 1 + ca.dot(u, u)
    r = inv_sqrt_29(u)
    return (s * w - u * ca.dot(u, w)) * (r * r * r)


# --- translational design ------------------------------------------------------------------

def errors_7_8(x, ref):
    """(7)-(8): p~ = p - r, v~ = v - r'."""
    return x["p"] - ref["r"], x["v"] - ref["r_d1"]


def mu_d_35(ref, theta1, p_tilde, v_tilde, P):
    """(35): mu_d = r'' - theta1_hat - K_p z(p~) - K_v z(v~)."""
    return ref["r_d2"] - theta1 - P["K_p"] @ z_29(p_tilde) - P["K_v"] * z_29(v_tilde)


def drag_mu_d_35(mu_d, drag_v):
    """Drag extension of (35): mu_d + D v (D v given), the known drag cancelled in the design
    model v' = mu + theta_a - D v, so that v~' = f_v1 + theta1~ as in (36)."""
    return mu_d + drag_v


def thrust_14(mu_d, g):
    """(14): u_t = ||g z_hat - mu_d||."""
    return ca.norm_2(g * Z_HAT - mu_d)


def c1_19(u_t, mu_d, g):
    """c_1 = u_t + g - mu_d3 (after (19)), evaluated without cancellation.

    Where g - mu_d3 < 0 (outside the design region mu_d3 < g, towards the singular set L of
    (13)) the sum cancels; there the same number is (mu_d1^2 + mu_d2^2) / (u_t - (g - mu_d3)),
    since u_t^2 = mu_d1^2 + mu_d2^2 + (g - mu_d3)^2. The design region takes the first branch.
    """
    a = g - mu_d[2]
    # the second branch divides by u_t - min(a, 0) (= u_t - a where it is taken): positive in
    # both branches off the singular point u_t = 0, so the branch that is computed and
    # discarded never divides by zero either (no FE_DIVBYZERO for a flight stack that traps).
    # min(a, 0) is written if_else(a < 0, a, 0) (the same number): its derivative is a
    # select, where CasADi's derivative of fmin divides by the count of tied arguments.
    return ca.if_else(a >= 0, u_t + a,
                      (mu_d[0] ** 2 + mu_d[1] ** 2) / (u_t - ca.if_else(a < 0, a, 0)))


def Q_d_15_16(mu_d, u_t, c1):
    """(15)-(16): q_d0 = (1/2 (1 + (g - mu_d3)/u_t))^(1/2) = (c_1 / (2 u_t))^(1/2),
    q_d = (mu_d2, -mu_d1, 0) / (2 u_t q_d0)."""
    qd0 = ca.sqrt(c1 / (2 * u_t))
    qd = ca.vertcat(mu_d[1], -mu_d[0], 0) / (2 * u_t * qd0)
    return ca.vertcat(qd0, qd)


# --- heading extension (not in the paper) -----------------------------------------------

def Q_z_heading(psi):
    """Heading extension: the half angles of Q_z(psi) = (cos(psi/2), 0, 0, sin(psi/2)), the
    rotation by psi about z."""
    return ca.cos(0.5 * psi), ca.sin(0.5 * psi)


def Q_d_heading(Q_p, ch, sh):
    """Heading extension: Q_d = Q_p ⊙ Q_z(psi), Q_p = (a, b, c, 0) of (15)-(16) (q_d3 = 0),
    Q_z = (ch, 0, 0, sh): (2) written out, (a ch, b ch + c sh, c ch - b sh, a sh). The body z
    axis of Q_d is that of Q_p, so (12) holds for the same u_t (14)."""
    a, b, c = Q_p[0], Q_p[1], Q_p[2]
    return ca.vertcat(a * ch, b * ch + c * sh, c * ch - b * sh, a * sh)


def Q_tilde_heading(Q_tilde_p, ch, sh):
    """Heading extension: Q~ of (20) for Q_d = Q_p ⊙ Q_z(psi), from Q~_p = Q_p^-1 ⊙ Q:
    Q_z(psi)^-1 ⊙ Q~_p = (ch p0 + sh p3, ch p1 + sh p2, ch p2 - sh p1, ch p3 - sh p0)."""
    p0, p1, p2, p3 = Q_tilde_p[0], Q_tilde_p[1], Q_tilde_p[2], Q_tilde_p[3]
    return ca.vertcat(ch * p0 + sh * p3, ch * p1 + sh * p2, ch * p2 - sh * p1, ch * p3 - sh * p0)


def R_z_T_q_tilde_heading(Q_tilde_p, ch, sh):
    """Heading extension: R(Q_z(psi))^T q~ for the q~ of Q_tilde_heading, from Q~_p = (p0, p)
    directly: (ch p1 - sh p2, ch p2 + sh p1, ch p3 - sh p0). The x-y part of q~ is that of p
    turned by -psi/2 and R(Q_z(psi))^T turns it by +psi, a net +psi/2; R^T keeps the z part
    q~3. The same number as R_z_T_times(R_z_heading(ch, sh), q~) in exact arithmetic, with
    neither cos psi nor sin psi (6 operations fewer, and fewer values kept alive)."""
    p0, p1, p2, p3 = Q_tilde_p[0], Q_tilde_p[1], Q_tilde_p[2], Q_tilde_p[3]
    return ca.vertcat(ch * p1 - sh * p2, ch * p2 + sh * p1, ch * p3 - sh * p0)


def R_z_heading(ch, sh):
    """Heading extension: (cos psi, sin psi) from the half angles: the entries of R(Q_z(psi)) =
    [[cos, sin, 0], [-sin, cos, 0], [0, 0, 1]] (world -> body of the yaw, as R of the paper)."""
    return ch * ch - sh * sh, 2 * ch * sh


def R_z_times(cs, w):
    """R(Q_z(psi)) w for cs = (cos psi, sin psi)."""
    c, s = cs
    return ca.vertcat(c * w[0] + s * w[1], c * w[1] - s * w[0], w[2])


def R_z_T_times(cs, w):
    """R(Q_z(psi))^T w."""
    c, s = cs
    return ca.vertcat(c * w[0] - s * w[1], c * w[1] + s * w[0], w[2])


def beta_heading(Phi_mu_dot, cs, psi_d1):
    """Heading extension of Lemma 2: for Q_d = Q_p ⊙ Q_z(psi), (17) holds with
    beta = R(Q_z(psi)) Phi(mu_d) mu_d' + psi' z_hat: Phi is replaced by
    Phi_psi = R(Q_z(psi)) Phi (same Frobenius norm (60)) and psi' z_hat is added."""
    return R_z_times(cs, Phi_mu_dot) + psi_d1 * Z_HAT


def Psi_19(mu_d, u_t, c1):
    """The matrix part Psi of (19): Phi(mu_d) = gamma_Phi Psi(mu_d), gamma_Phi = (u_t^2 c_1)^-1."""
    m1, m2 = mu_d[0], mu_d[1]
    return ca.vertcat(
        ca.horzcat(-m1 * m2, -m2 * m2 + u_t * c1, m2 * c1),
        ca.horzcat(m1 * m1 - u_t * c1, m1 * m2, -m1 * c1),
        ca.horzcat(m2 * u_t, -m1 * u_t, 0),
    )


def gamma_Phi_19(u_t, c1):
    return 1 / (u_t * u_t * c1)


def Phi_19(mu_d, u_t, c1):
    """(19): beta = Phi(mu_d) mu_d' (Lemma 2)."""
    return Psi_19(mu_d, u_t, c1) * gamma_Phi_19(u_t, c1)


def Q_tilde_20(Q_d, Q):
    """(20): Q~ = Q_d^-1 ⊙ Q."""
    return quat_mul_2(quat_inv(Q_d), Q)


def mu_9(u_t, R, g):
    """(9): mu = g z_hat - u_t R^T z_hat."""
    return g * Z_HAT - u_t * (R.T @ Z_HAT)


def q_bar_40(Q_tilde):
    """(40): q_bar = S(z_hat) q~ + q~0 z_hat."""
    return S(Z_HAT) @ Q_tilde[1:4] + Q_tilde[0] * Z_HAT


def f_v1_37(p_tilde, v_tilde, mu_tilde, P):
    """(37): f_v1 = -K_p z(p~) - k_v z(v~) + mu~."""
    return -P["K_p"] @ z_29(p_tilde) - P["k_v"] * z_29(v_tilde) + mu_tilde


def tau2_50(v_tilde, f_v1, PhiT_q, P):
    """(50): tau2 = -(k_theta/g_th1) phi(v~) f_v1 + Gamma_v v~ + gamma_q phi(v~) K_v Phi^T q~
    (evaluated as phi(v~) (-(k_theta/g_th1) f_v1 + gamma_q K_v Phi^T q~) + Gamma_v v~)."""
    return (phi_30_times(v_tilde, -P["k_theta_over_gamma_theta1"] * f_v1 + P["gamma_q_K_v"] * PhiT_q)
            + P["Gamma_v"] @ v_tilde)


def drag_tau2_50(tau2, DT_PhiT_q):
    """Drag extension of (50): tau2 - gamma_q D^T Phi^T q~ (gamma_q D^T Phi^T q~ given): with
    g_mu_d = D - K_v phi(v~), the theta1~ term -gamma_q q~^T Phi g_mu_d theta1~ of V1' is
    removed by tau2 = ... - gamma_q g_mu_d^T Phi^T q~ = ... + gamma_q (K_v phi(v~) - D^T) Phi^T q~."""
    return tau2 - DT_PhiT_q


def theta1_dot_51(theta1, tau2, P, n, eta1_corr=None):
    """(51): theta1_hat' = g_th1 (tau2 + alpha(theta1_hat, delta_a + k_theta, tau2)).
    eta1_corr: None, or the symbol that stands for the cancellation-free correction of
    ||theta1_hat||^2 - delta_1^2 in eta1 (25) while Omega_d is differentiated (build_chain)."""
    ball = (P["delta1_sq"], P["delta1_sq_lo"]) if eta1_corr is None else (P["delta1_sq"], eta1_corr)
    a = alpha_23(theta1, ball, tau2, P["k_alpha1"], P["delta_alpha_sq"], n)
    return P["gamma_theta1"] * (tau2 + a), a


def h_beta1_52(ref, p_tilde, v_tilde, alpha1, P):
    """(52), reconstructed: h_beta1 = r''' - g_th1 Gamma_v v~ - g_th1 alpha1
    - K_p phi(p~) v~ + k_v phi(v~) K_p z(p~)."""
    return (ref["r_d3"] - P["gamma_theta1_Gamma_v"] @ v_tilde - P["gamma_theta1"] * alpha1
            - P["K_p"] @ phi_30_times(p_tilde, v_tilde) + P["k_v"] * phi_30_times(v_tilde, P["K_p"] @ z_29(p_tilde)))


def drag_h_beta1_52(h_beta1, ref, f_v1, DT_PhiT_q, P):
    """Drag extension of (52): h_beta1 + D (f_v1 + r'') + gamma_theta1 gamma_q D^T Phi^T q~: the
    known part of mu_d' that the drag adds, D v' = D (v~' + r'') = D (f_v1 + r'') + D theta1~
    (the theta1~ part is in g_mu_d), and -theta1_hat' through drag_tau2_50's term."""
    return h_beta1 + P["drag"] @ (f_v1 + ref["r_d2"]) + P["gamma_theta1"] * DT_PhiT_q


def Omega_d_56(Phi_h_beta1, u_t, q_bar, R, v_tilde, q_tilde, P):
    """(56): Omega_d = Phi h_beta1 + (2 u_t / gamma_q) S(q_bar) R Gamma_v v~ - K_q q~."""
    return (Phi_h_beta1 + (P["two_over_gamma_q"] * u_t) * ca.cross(q_bar, R @ (P["Gamma_v"] @ v_tilde))
            - P["K_q"] @ q_tilde)


# --- rotational design ---------------------------------------------------------------------

def torque_68(q_tilde, Omega, R, theta3, Omega_d_dot_hat, Omega_tilde, P):
    """(68): u = -g_q q~ + S(Omega) I_b Omega - S(z_hat) R theta3 + I_b (f_Od + g_Od theta2)
    - K_w Omega~, with Omega_d_dot_hat = f_Od + g_Od theta2_hat given."""
    Ib = P["inertia"]
    return (-P["gamma_q"] * q_tilde + ca.cross(Omega, Ib @ Omega) - ca.cross(Z_HAT, R @ theta3)
            + Ib @ Omega_d_dot_hat - P["K_w"] @ Omega_tilde)


def theta2_dot_69(theta2, gT_Ib_Omega_tilde, P, n):
    """(69): theta2_hat' = g_th2 (tau + alpha(theta2_hat, delta_a, tau)), tau = -g_Od^T I_b Omega~
    (the product g_Od^T I_b Omega~ given)."""
    tau = -gT_Ib_Omega_tilde
    return P["gamma_theta2"] * (tau + alpha_23(theta2, P["delta2_sq"], tau, P["k_alpha2"], P["delta_alpha_sq"], n))


def theta3_dot_70(theta3, R, Omega_tilde, P, n):
    """(70): theta3_hat' = g_th3 (tau + alpha(theta3_hat, delta_b, tau)), tau = -R^T S(z_hat) Omega~."""
    tau = -(R.T @ ca.cross(Z_HAT, Omega_tilde))
    return P["gamma_theta3"] * (tau + alpha_23(theta3, P["delta3_sq"], tau, P["k_alpha3"], P["delta_alpha_sq"], n))


# --- the chain -----------------------------------------------------------------------------

def virtual_controls(x, est, ref, P, n, heading=True, drag=False):
    """Everything up to Omega_d (56): the part of the chain that is differentiated in time.
    heading=False: the paper as printed (the heading fields of the reference are unused).
    drag=True: the drag extension (P has D, gamma_q D^T; s["drag_v"] = D v)."""
    s = {}
    # eta1 (25) of theta1_hat: ||theta1_hat||^2 - delta_1^2 as plain - delta1_sq + corr, corr a
    # symbol that AD sees as a constant; build_chain substitutes corr = the cancellation-free
    # value minus the plain one after the time derivative (65): the value is the
    # cancellation-free one, its derivative 2 theta1_hat^T theta1_hat' (the same function's)
    s["eta1_corr"] = ca.SX.sym("eta1_corr")
    s["p_tilde"], s["v_tilde"] = errors_7_8(x, ref)
    s["mu_d"] = mu_d_35(ref, est["theta1"], s["p_tilde"], s["v_tilde"], P)
    if drag:  # extension: mu_d + D v
        s["drag_v"] = P["drag"] @ x["v"]
        s["mu_d"] = drag_mu_d_35(s["mu_d"], s["drag_v"])
    s["u_t"] = thrust_14(s["mu_d"], P["gravity"])
    s["c1"] = c1_19(s["u_t"], s["mu_d"], P["gravity"])
    s["Q_p"] = Q_d_15_16(s["mu_d"], s["u_t"], s["c1"])
    s["Psi"] = Psi_19(s["mu_d"], s["u_t"], s["c1"])
    s["gamma_Phi"] = gamma_Phi_19(s["u_t"], s["c1"])
    s["Phi"] = s["Psi"] * s["gamma_Phi"]
    if heading:  # extension: Q_d = Q_p ⊙ Q_z(psi), Phi_psi = R(Q_z(psi)) Phi
        ch, sh = Q_z_heading(ref["psi"])
        cs = R_z_heading(ch, sh)
        s["Q_d"] = Q_d_heading(s["Q_p"], ch, sh)
        rot = (lambda w: R_z_times(cs, w))
    else:
        s["Q_d"] = s["Q_p"]
        rot = (lambda w: w)
    s["Phi_psi"] = ca.horzcat(*[rot(s["Phi"][:, j]) for j in range(3)])
    s["R"] = rot_R(x["q"])
    if heading:  # extension: Q~ = Q_z(psi)^-1 ⊙ (Q_p^-1 ⊙ Q), the same number as (20) with
        # Q_d = Q_p ⊙ Q_z(psi), fewer operations (Q_p has q_d3 = 0)
        Q_tilde_p = Q_tilde_20(s["Q_p"], x["q"])
        s["Q_tilde"] = Q_tilde_heading(Q_tilde_p, ch, sh)
        Rz_T_q_tilde = R_z_T_q_tilde_heading(Q_tilde_p, ch, sh)
    else:
        s["Q_tilde"] = Q_tilde_20(s["Q_d"], x["q"])
        Rz_T_q_tilde = s["Q_tilde"][1:4]
    s["q_tilde"] = s["Q_tilde"][1:4]
    s["q_bar"] = q_bar_40(s["Q_tilde"])
    s["mu"] = mu_9(s["u_t"], s["R"], P["gravity"])
    s["mu_tilde"] = s["mu"] - s["mu_d"]  # (10)
    s["f_v1"] = f_v1_37(s["p_tilde"], s["v_tilde"], s["mu_tilde"], P)
    # (50): Phi^T q~; under the heading extension Phi_psi^T q~ = Phi^T R_z^T q~
    s["PhiT_q"] = s["gamma_Phi"] * (s["Psi"].T @ Rz_T_q_tilde)
    s["tau2"] = tau2_50(s["v_tilde"], s["f_v1"], s["PhiT_q"], P)
    if drag:  # extension: tau2 - gamma_q D^T Phi^T q~
        s["DT_PhiT_q"] = P["gamma_q_drag_T"] @ s["PhiT_q"]
        s["tau2"] = drag_tau2_50(s["tau2"], s["DT_PhiT_q"])
    s["theta1_dot"], s["alpha1"] = theta1_dot_51(est["theta1"], s["tau2"], P, n, s["eta1_corr"])
    s["h_beta1"] = h_beta1_52(ref, s["p_tilde"], s["v_tilde"], s["alpha1"], P)
    if drag:  # extension: + D (f_v1 + r'') + gamma_theta1 gamma_q D^T Phi^T q~
        s["h_beta1"] = drag_h_beta1_52(s["h_beta1"], ref, s["f_v1"], s["DT_PhiT_q"], P)
    Phi_h = s["gamma_Phi"] * (s["Psi"] @ s["h_beta1"])
    if heading:  # extension: Phi_psi h_beta1 + psi' z_hat (beta_heading)
        Phi_h = beta_heading(Phi_h, cs, ref["psi_d1"])
    s["Omega_d"] = Omega_d_56(Phi_h, s["u_t"], s["q_bar"], s["R"], s["v_tilde"], s["q_tilde"], P)
    return s


def design_model_rates(x, est, ref, s, theta_a):
    """Time derivatives of (x, theta1_hat, reference) along the design model: (3), (4) with the
    coupling neglected (v' = mu + theta_a), (5), (51) and the reference derivatives. Drag
    extension (s has "drag_v"): v' = mu + theta_a - D v."""
    vdot = s["mu"] + theta_a
    if "drag_v" in s:  # extension
        vdot = vdot - s["drag_v"]
    xdot = {"p": x["v"], "v": vdot, "q": quat_dot_5(x["q"], x["omega"]),
            "omega": ca.SX.zeros(3)}  # Omega_d does not depend on Omega; its rate is unused
    estdot = {"theta1": s["theta1_dot"], "theta2": ca.SX.zeros(3), "theta3": ca.SX.zeros(3)}
    refdot = {"r": ref["r_d1"], "r_d1": ref["r_d2"], "r_d2": ref["r_d3"], "r_d3": ref["r_d4"],
              "r_d4": ca.SX.zeros(3),
              "psi": ref["psi_d1"], "psi_d1": ref["psi_d2"], "psi_d2": ca.SX.zeros(1)}
    return xdot, estdot, refdot


def time_derivative(expr, flats, rates):
    """d/dt expr = (d expr / d (flat_1, flat_2, ...)) (rate_1, rate_2, ...): one forward
    sweep (jtimes) over all groups at once."""
    return ca.jtimes(expr, ca.vertcat(*flats), ca.vertcat(*rates))


def Omega_d_dot_65(x_flat, est_flat, ref_flat, x, est, ref, s):
    """(65): Omega_d' = f_Od + g_Od theta_a by AD; the affine split in theta_a is checked."""
    theta_a = ca.SX.sym("theta_a", 3)
    xdot, estdot, refdot = design_model_rates(x, est, ref, s, theta_a)
    dOd = time_derivative(
        s["Omega_d"], [x_flat, est_flat, ref_flat],
        [STATE.flatten_sx(xdot), ESTIMATES.flatten_sx(estdot), REFERENCE.flatten_sx(refdot)])
    if not ca.is_linear(dOd, theta_a):
        raise AssertionError("Omega_d' is not affine in theta_a: the split (65) does not hold")
    g_Od = ca.jacobian(dOd, theta_a)
    if ca.depends_on(g_Od, theta_a):
        raise AssertionError("g_Omega_d depends on theta_a")
    f_Od = ca.substitute(dOd, theta_a, ca.SX.zeros(3))
    return f_Od, g_Od, dOd, theta_a


def build_chain(n, heading=True, drag=False, eta1_correction=True):
    """The whole chain on fresh symbols. Returns (inputs, signals, outputs dict).
    heading=False: the paper's chain as printed (the heading extension off; the reference's
    psi fields are inputs nothing reads). drag=True: the drag extension (structural: the
    derived struct gains D and gamma_q D^T, params.derived_layout(True)).
    eta1_correction=False: eta1 (25) of theta1_hat with the plain difference ||theta1_hat||^2 -
    delta_1^2 (the correction is 0): what the double build of the generated C computes
    (VTOLGEN_FLOAT_ONLY); signals["eta1_corr_value"] is the correction's value.

    Two equivalent evaluations of what (65) feeds into (68)-(69) are built:
      - explicit: f_Od and g_Od formed, then f_Od + g_Od theta2_hat and g_Od^T I_b Omega~
        (signals["torque_explicit"], signals["theta2_dot_explicit"]; used for the logged split);
      - step: Omega_d' along the design model with theta_a := theta2_hat (one forward sweep,
        exactly f_Od + g_Od theta2_hat since Omega_d' is affine in theta_a, which
        Omega_d_dot_65 checks), and g_Od^T w as one reverse sweep of Omega_d w.r.t. v
        (g_Od = dOmega_d/dv: theta_a enters the design model only through v' = mu + theta_a,
        - D v under the drag extension).
    The outputs use the step form; a test checks both forms agree.
    """
    x_flat, x = STATE.sym("x")
    est_flat, est = ESTIMATES.sym("est")
    ref_flat, ref = REFERENCE.sym("ref")
    par_flat, P = derived_layout(drag).sym("par")
    s = virtual_controls(x, est, ref, P, n, heading, drag)
    f_Od, g_Od, dOd, theta_a = Omega_d_dot_65(x_flat, est_flat, ref_flat, x, est, ref, s)
    s.update(f_Od=f_Od, g_Od=g_Od, Omega_d_dot=dOd, theta_a=theta_a)
    s["Omega_tilde"] = x["omega"] - s["Omega_d"]  # (11)
    Ib_Omega_tilde = P["inertia"] @ s["Omega_tilde"]
    # step form
    s["Omega_d_dot_hat"] = ca.substitute(dOd, theta_a, est["theta2"])
    s["gT_Ib_Omega_tilde"] = ca.jtimes(s["Omega_d"], x_flat, Ib_Omega_tilde, True)[3:6]
    s["torque"] = torque_68(s["q_tilde"], x["omega"], s["R"], est["theta3"], s["Omega_d_dot_hat"],
                            s["Omega_tilde"], P)
    s["theta2_dot"] = theta2_dot_69(est["theta2"], s["gT_Ib_Omega_tilde"], P, n)
    # explicit form
    s["torque_explicit"] = torque_68(s["q_tilde"], x["omega"], s["R"], est["theta3"],
                                     f_Od + g_Od @ est["theta2"], s["Omega_tilde"], P)
    s["theta2_dot_explicit"] = theta2_dot_69(est["theta2"], g_Od.T @ Ib_Omega_tilde, P, n)
    s["theta3_dot"] = theta3_dot_70(est["theta3"], s["R"], s["Omega_tilde"], P, n)
    out = {
        "u_t": s["u_t"], "thrust": P["mass"] * s["u_t"], "torque": s["torque"],
        "theta1_dot": s["theta1_dot"], "theta2_dot": s["theta2_dot"],
        "theta3_dot": s["theta3_dot"], "q_d": s["Q_d"], "omega_d": s["Omega_d"],
        "f_omega_d": f_Od, "g_omega_d": g_Od, "mu_d": s["mu_d"], "q_tilde": s["Q_tilde"],
        "c1": s["c1"],
    }
    # the value of eta1's correction symbol (virtual_controls), now that (65) is taken
    corr = eta1_correction_25(est["theta1"], (P["delta1_sq"], P["delta1_sq_lo"]), P["k_alpha1"] > 0)
    if not eta1_correction:   # the plain difference (what the double build computes)
        corr = ca.SX(0)
    sub = lambda e: ca.substitute(e, s["eta1_corr"], corr) if isinstance(e, ca.SX) else e
    out = {k: sub(v) for k, v in out.items()}
    s = {k: sub(v) for k, v in s.items() if k != "eta1_corr"}
    s["eta1_corr_value"] = corr   # its value (the float build of the C computes it, the double adds 0)
    inputs = {"x": (x_flat, x), "est": (est_flat, est), "ref": (ref_flat, ref),
              "par": (par_flat, P)}
    return inputs, s, out
