"""The paper as printed: Roberts & Tayebi's formulas transcribed BY HAND in numpy.

This is the audit's second, independent implementation of the controller chain: it does not
use derive/ (no CasADi, no shared helper), only the printed formulas of a machine
transcription of the paper (IEEE T-RO 27(1), 2011), one function per equation, named
after its number. verify/paper/audit.py compares every function here with what automatic
differentiation of derive/chain.py gives.

Batch convention: every function takes a batch of N states at once. A vector is an (N, 3)
array, a matrix (N, 3, 3), a scalar (N,); gains and parameters are plain (3, 3) or floats and
broadcast. P is the dict of `paper_params` (the paper's symbols).

Readings. Where the transcription cannot be taken literally (a hat, dot or tilde lost, a
subscript that makes a formula refer to itself, an argument naming an undefined symbol), the
reading applied is recorded next to the formula AND in READINGS below, with its kind:
  forced  the literal cannot be evaluated (undefined symbol, ill-formed product): the reading
          is always applied, also "as printed";
  choice  the literal is a well-formed formula that says something else: the function takes
          `as_printed=True` to evaluate the literal, so the audit can show what it gives;
  note    a remark that changes no number.
Errata. Where a formula is wrong even after its readings, the corrected formula is a separate
function `<name>_corrected`, and CORRECTIONS records what is wrong, why, and the LaTeX.
"""
import numpy as np

I3 = np.eye(3)
Z_HAT = np.array([0.0, 0.0, 1.0])


# --- batch linear algebra (N, 3) / (N, 3, 3) -------------------------------------------------

def S(u):
    """Skew-symmetric matrix: S(u) v = u x v."""
    u = np.asarray(u, dtype=float)
    z = np.zeros(u.shape[:-1])
    return np.stack([np.stack([z, -u[..., 2], u[..., 1]], -1),
                     np.stack([u[..., 2], z, -u[..., 0]], -1),
                     np.stack([-u[..., 1], u[..., 0], z], -1)], -2)


def mv(A, x):
    """Matrix times vector."""
    return np.einsum("...ij,...j->...i", A, x)


def vm(x, A):
    """Row vector times matrix: x^T A."""
    return np.einsum("...i,...ij->...j", x, A)


def dot(a, b):
    return np.einsum("...i,...i->...", a, b)


def outer(a, b):
    """a b^T."""
    return a[..., :, None] * b[..., None, :]


def T(A):
    return np.swapaxes(A, -1, -2)


def sv(s):
    """A batch scalar (N,) shaped to scale vectors (N, 3)."""
    return np.asarray(s, dtype=float)[..., None]


def sm(s):
    """A batch scalar (N,) shaped to scale matrices (N, 3, 3)."""
    return np.asarray(s, dtype=float)[..., None, None]


def stack3(a, b, c):
    return np.stack(np.broadcast_arrays(a, b, c), -1)


# --- parameters ----------------------------------------------------------------------------

def paper_params(values, n):
    """The paper's symbols from a Config's values (derive's CONFIG fields) and the order n."""
    v = {k: (np.array(x, dtype=float) if np.ndim(x) else float(x)) for k, x in values.items()}
    return {
        "g": v["gravity"], "m": v["mass"], "Ib": v["inertia"],
        "k1": v["k1"], "kv": v["kv"], "kth": v["k_theta"],
        "Gv": v["Gamma_v"],
        "Kp": v["k1"] * np.linalg.inv(v["Gamma_v"]),          # after (35): K_p = k_1 Gamma_v^-1
        "Kv": (v["kv"] + v["k_theta"]) * I3,                  # after (35): K_v = (k_v + k_theta) I
        "Kq": v["K_q"], "Kw": v["K_w"],
        "gq": v["gamma_q"], "gth1": v["gamma_theta1"], "gth2": v["gamma_theta2"],
        "gth3": v["gamma_theta3"],
        "delta_a": v["delta_a"], "delta_b": v["delta_b"],
        # epsilon_alpha of (24): the paper has one for the three projections; this project one
        # per estimate (derive/params.py projection_margins), equal in the paper's case
        "eps_alpha1": float(v["eps_alpha"][0]), "eps_alpha2": float(v["eps_alpha"][1]),
        "eps_alpha3": float(v["eps_alpha"][2]),
        "delta_alpha": v["delta_alpha"], "n": int(n),
    }


# --- Section II: attitude ------------------------------------------------------------------

def quat_mul_2(Q, Pq):
    """(2): Q ⊙ P = (p0 q0 - q^T p, q0 p + p0 q + S(q) p)."""
    q0, q = Q[..., 0], Q[..., 1:]
    p0, p = Pq[..., 0], Pq[..., 1:]
    return np.concatenate([(p0 * q0 - dot(q, p))[..., None],
                           sv(q0) * p + sv(p0) * q + mv(S(q), p)], -1)


def quat_inv(Q):
    """Inverse of a unit quaternion: (q0, -q)."""
    return np.concatenate([Q[..., :1], -Q[..., 1:]], -1)


def R_of_Q(Q):
    """Section II: R = I + 2 S(q)^2 - 2 q0 S(q)."""
    Sq = S(Q[..., 1:])
    return I3 + 2 * Sq @ Sq - 2 * sm(Q[..., 0]) * Sq


def errors_7_8(p, v, r, r_d1):
    """(7)-(8): p~ = p - r, v~ = v - r'."""
    return p - r, v - r_d1


def mu_9(u_t, R, g):
    """(9): mu = g z_hat - u_t R^T z_hat."""
    return g * Z_HAT - sv(u_t) * mv(T(R), np.broadcast_to(Z_HAT, R.shape[:-1]))


def mu_tilde_10(mu, mu_d):
    """(10): mu~ = mu - mu_d."""
    return mu - mu_d


# --- Section III: extraction ---------------------------------------------------------------

def mu_d_12(u_t, Q_d, g):
    """(12): mu_d = g z_hat - u_t R_d^T z_hat, R_d the rotation of Q_d."""
    return mu_9(u_t, R_of_Q(Q_d), g)


def u_t_14(mu_d, g):
    """(14): u_t = ||g z_hat - mu_d||."""
    return np.linalg.norm(g * Z_HAT - mu_d, axis=-1)


def Q_d_15_16(mu_d, g):
    """(15): q_d0 = (1/2 (1 + (g - mu_d3)/||g z_hat - mu_d||))^(1/2);
    (16): q_d = (mu_d2, -mu_d1, 0)^T / (2 ||g z_hat - mu_d|| q_d0)."""
    nrm = np.linalg.norm(g * Z_HAT - mu_d, axis=-1)
    q_d0 = np.sqrt(0.5 * (1 + (g - mu_d[..., 2]) / nrm))
    q_d = stack3(mu_d[..., 1], -mu_d[..., 0], 0.0) / sv(2 * nrm * q_d0)
    return np.concatenate([q_d0[..., None], q_d], -1)


def c1_19(u_t, mu_d, g):
    """After (19): c_1 = u_t + g - mu_d3."""
    return u_t + g - mu_d[..., 2]


def Psi_19(mu_d, u_t, c1):
    """The matrix of (19) (called Psi(mu_d) in the appendix)."""
    m1, m2 = mu_d[..., 0], mu_d[..., 1]
    return np.stack([stack3(-m1 * m2, -m2**2 + u_t * c1, m2 * c1),
                     stack3(m1**2 - u_t * c1, m1 * m2, -m1 * c1),
                     stack3(m2 * u_t, -m1 * u_t, 0.0)], -2)


def gamma_Phi_19(u_t, c1):
    """Appendix: gamma_Phi = (u_t^2 c_1)^-1."""
    return 1.0 / (u_t**2 * c1)


def Phi_19(mu_d, u_t, c1):
    """(19): Phi(mu_d) = (u_t^2 c_1)^-1 Psi(mu_d)."""
    return sm(gamma_Phi_19(u_t, c1)) * Psi_19(mu_d, u_t, c1)


def beta_18(Phi, mu_d_dot):
    """(18): beta = Phi(mu_d) mu_d'."""
    return mv(Phi, mu_d_dot)


def Q_tilde_20(Q_d, Q):
    """(20): Q~ = Q_d^-1 ⊙ Q."""
    return quat_mul_2(quat_inv(Q_d), Q)


# --- Section IV: projection ----------------------------------------------------------------

def k_alpha_24(delta_p, eps_alpha, n):
    """(24): k_alpha = (2 (eps_alpha^2 + 2 eps_alpha delta_p)^(n+1) delta_p^2)^-1."""
    return 1.0 / (2 * (eps_alpha**2 + 2 * eps_alpha * delta_p) ** (n + 1) * delta_p**2)


def eta1_25(theta, delta_p, n):
    """(25): (theta^T theta - delta_p^2)^(n+1) if theta^T theta > delta_p^2, else 0."""
    d = dot(theta, theta) - delta_p**2
    return np.where(d > 0, np.maximum(d, 0.0) ** (n + 1), 0.0)


def eta2_26(theta, tau, delta_alpha):
    """(26): eta2 = theta^T tau + ((theta^T tau)^2 + delta_alpha^2)^(1/2)."""
    s = dot(theta, tau)
    return s + np.sqrt(s**2 + delta_alpha**2)


def alpha_23(theta, delta_p, tau, eps_alpha, delta_alpha, n):
    """(23): alpha(theta, delta_p, tau) = -k_alpha eta1 eta2 theta."""
    return (-k_alpha_24(delta_p, eps_alpha, n)
            * sv(eta1_25(theta, delta_p, n) * eta2_26(theta, tau, delta_alpha)) * theta)


# --- Section V: translational design -------------------------------------------------------

def theta1_tilde_28(theta_a, theta1, v_tilde, P):
    """(28): theta1~ = theta_a - theta1_hat - k_theta z(v~)."""
    return theta_a - theta1 - P["kth"] * z_29(v_tilde)


def z_29(u):
    """(29): z(u) = (1 + u^T u)^(-1/2) u."""
    return u / sv(np.sqrt(1 + dot(u, u)))


def phi_30(u):
    """(30): phi(u) = dz/du = (1 + u^T u)^(-3/2) (I - S(u)^2).
    [reading, note: the transcription prints "(u) :=", the phi is lost]"""
    Su = S(u)
    return sm((1 + dot(u, u)) ** -1.5) * (I3 - Su @ Su)


def v_tilde_dot_32(mu_tilde, mu_d, theta1_tilde, theta1, v_tilde, r_d2, P):
    """(32): v~' = mu~ + mu_d + theta_a - r'' = mu~ + mu_d + theta1~ + theta1_hat + k_theta z(v~) - r''.
    [reading, forced: the transcription garbles (31)-(32) over four lines ("v~ = v~",
    "v~ + mu~ + rho~_a + mu_a - rho~ = 0", "theta_1 + theta_1"); read as above, theta_a
    replaced by (28)]"""
    return mu_tilde + mu_d + theta1_tilde + theta1 + P["kth"] * z_29(v_tilde) - r_d2


def theta1_tilde_dot_33(v_tilde, theta1_tilde, tau1, theta1_dot, P):
    """(33): theta1~' = -k_theta phi(v~) theta1~ + tau1 - theta1_hat'."""
    return -P["kth"] * mv(phi_30(v_tilde), theta1_tilde) + tau1 - theta1_dot


def tau1_34(v_tilde, mu, theta1, r_d2, P):
    """(34): tau1 = -k_theta phi(v~) (mu + theta1_hat + k_theta z(v~) - r'').
    [reading, forced: the transcription prints theta_1, undefined; read as theta1_hat]"""
    return -P["kth"] * mv(phi_30(v_tilde), mu + theta1 + P["kth"] * z_29(v_tilde) - r_d2)


def mu_d_35(r_d2, theta1, p_tilde, v_tilde, P):
    """(35): mu_d = r'' - theta1_hat - K_p z(p~) - K_v z(v~).
    [reading, note: the transcription prints u_d for mu_d]"""
    return r_d2 - theta1 - mv(P["Kp"], z_29(p_tilde)) - mv(P["Kv"], z_29(v_tilde))


def v_tilde_dot_36(f_v1, theta1_tilde):
    """(36): v~' = f_v1 + theta1~.
    [reading, note: the second line "= f_v1 + theta_2" is a transcription artefact]"""
    return f_v1 + theta1_tilde


def f_v1_37(p_tilde, v_tilde, mu_tilde, P):
    """(37): f_v1 = -K_p z(p~) - k_v z(v~) + mu~."""
    return -mv(P["Kp"], z_29(p_tilde)) - P["kv"] * z_29(v_tilde) + mu_tilde


def f_v2_38(p_tilde, v_tilde, mu_tilde, theta1, P):
    """(38): f_v2 = -K_p z(p~) - K_v z(v~) + mu~ - theta1_hat  (v~' = f_v2 + theta_a)."""
    return -mv(P["Kp"], z_29(p_tilde)) - mv(P["Kv"], z_29(v_tilde)) + mu_tilde - theta1


def mu_tilde_39(u_t, R, q_bar, q_tilde):
    """(39): mu~ = 2 u_t R^T S(q_bar) q~."""
    return 2 * sv(u_t) * mv(T(R) @ S(q_bar), q_tilde)


def q_bar_40(Q_tilde):
    """(40): q_bar = S(z_hat) q~ + q~0 z_hat."""
    return mv(S(Z_HAT), Q_tilde[..., 1:]) + sv(Q_tilde[..., 0]) * Z_HAT


def f_mu_d_42(r_d3, theta1, theta1_dot, p_tilde, v_tilde, f_v2, P, as_printed=False):
    """(42): f_mu_d = r''' - theta1_hat' - K_p phi(p~) v~ - K_v phi(v~) f_v2.
    [reading, choice: the transcription prints "- theta1_hat" (no dot); as printed the
    estimate itself is subtracted, read: its rate theta1_hat' (differentiating (35))]"""
    th = theta1 if as_printed else theta1_dot
    return (r_d3 - th - mv(P["Kp"] @ phi_30(p_tilde), v_tilde) - mv(P["Kv"] @ phi_30(v_tilde), f_v2))


def g_mu_d_43(v_tilde, P):
    """(43): g_mu_d = -K_v phi(v~)."""
    return -P["Kv"] @ phi_30(v_tilde)


def beta_44(Phi, h_beta, g_mu_d, theta1_tilde):
    """(44): beta = Phi(mu_d) h_beta + Phi(mu_d) g_mu_d theta1~.
    [reading, forced: the transcription prints theta_1, undefined; read as theta1~ (28)]"""
    return mv(Phi, h_beta) + mv(Phi @ g_mu_d, theta1_tilde)


def h_beta_45(f_mu_d, g_mu_d, theta1, v_tilde, P):
    """(45): h_beta = f_mu_d + g_mu_d (theta1_hat + k_theta z(v~))."""
    return f_mu_d + mv(g_mu_d, theta1 + P["kth"] * z_29(v_tilde))


def Q_tilde_dot_46_47(Q_tilde, Omega, beta):
    """(46): q~0' = 1/2 q~^T (beta - Omega);
    (47): q~' = 1/2 (q~0 (Omega - beta) + S(q~) (beta + Omega))."""
    q0, q = Q_tilde[..., 0], Q_tilde[..., 1:]
    return np.concatenate([(0.5 * dot(q, beta - Omega))[..., None],
                           0.5 * (sv(q0) * (Omega - beta) + mv(S(q), beta + Omega))], -1)


def V1_48(p_tilde, v_tilde, Q_tilde, theta1_tilde, P):
    """(48): V1 = k1 (1 + p~^T p~)^(1/2) + 1/2 v~^T Gamma_v v~ + 2 gamma_q (1 - q~0)
    + 1/(2 gamma_theta1) theta1~^T theta1~."""
    return (P["k1"] * np.sqrt(1 + dot(p_tilde, p_tilde)) + 0.5 * dot(v_tilde, mv(P["Gv"], v_tilde))
            + 2 * P["gq"] * (1 - Q_tilde[..., 0]) + dot(theta1_tilde, theta1_tilde) / (2 * P["gth1"]))


def V1_dot_49(theta1_tilde, v_tilde, q_tilde, q_bar, R, u_t, Omega, Phi, h_beta, tau2, theta1_dot, P):
    """(49): V1' = -(k_theta/gamma_theta1) theta1~^T phi(v~) theta1~ - k_v v~^T Gamma_v z(v~)
    + q~^T (-2 u_t S(q_bar) R Gamma_v v~ + gamma_q (Omega - Phi(mu_d) h_beta))
    + theta1~^T (tau2 - gamma_theta1^-1 theta1_hat')."""
    return (-P["kth"] / P["gth1"] * dot(theta1_tilde, mv(phi_30(v_tilde), theta1_tilde))
            - P["kv"] * dot(v_tilde, mv(P["Gv"], z_29(v_tilde)))
            + dot(q_tilde, -2 * sv(u_t) * mv(S(q_bar) @ R @ P["Gv"], v_tilde)
                  + P["gq"] * (Omega - mv(Phi, h_beta)))
            + dot(theta1_tilde, tau2 - theta1_dot / P["gth1"]))


def tau2_50_first_line(tau1, v_tilde, g_mu_d, Phi, q_tilde, P):
    """(50), first line: tau2 = gamma_theta1^-1 tau1 + Gamma_v v~ - gamma_q g_mu_d^T Phi(mu_d)^T q~.
    [reading, forced: the transcription garbles this line twice ("gamma_v a^T Phi(mu_v)^T a~",
    "gamma_theta1 tau1 + Gamma_v v - gamma_q g*_mu_d ..."); read as above, the form that makes
    (49) follow from (33) and (46)]"""
    return tau1 / P["gth1"] + mv(P["Gv"], v_tilde) - P["gq"] * mv(T(g_mu_d) @ T(Phi), q_tilde)


def tau2_50(v_tilde, f_v1, Phi, q_tilde, P):
    """(50), second line: tau2 = -(k_theta/gamma_theta1) phi(v~) f_v1 + Gamma_v v~
    + gamma_q phi(v~) K_v Phi(mu_d)^T q~."""
    ph = phi_30(v_tilde)
    return (-P["kth"] / P["gth1"] * mv(ph, f_v1) + mv(P["Gv"], v_tilde)
            + P["gq"] * mv(ph @ P["Kv"] @ T(Phi), q_tilde))


def theta1_dot_51(theta1, tau2, P):
    """(51): theta1_hat' = gamma_theta1 (tau2 + alpha(theta1_hat, delta_a + k_theta, tau2))."""
    a = alpha_23(theta1, P["delta_a"] + P["kth"], tau2, P["eps_alpha1"], P["delta_alpha"], P["n"])
    return P["gth1"] * (tau2 + a), a


def h_beta1_52(r_d3, v_tilde, p_tilde, alpha1, P):
    """(52): h_beta1 = r''' - gamma_theta1 Gamma_v v~ - gamma_theta1 alpha(theta1_hat,
    delta_a + k_theta, tau2) - K_p phi(p~) v~ + k_v phi(v~) K_p z(p~).
    [reading, forced: the transcription garbles (52) over three lines ("... tau2) v~",
    "K phi(x~) + k phi(x~) K gamma(x~)", "-K_p phi(p) + k_v phi(v) K_p z(p)"); read as
    above: alpha is a vector (no trailing v~), the tildes restored]"""
    return (r_d3 - P["gth1"] * mv(P["Gv"], v_tilde) - P["gth1"] * alpha1
            - mv(P["Kp"] @ phi_30(p_tilde), v_tilde) + P["kv"] * mv(phi_30(v_tilde) @ P["Kp"], z_29(p_tilde)))


def h_beta2_53(W1, W2, v_tilde, q_tilde):
    """(53): h_beta2 = W1 z(v~) + W2 q~.  [reading, note: numbered "(52)(52)" in print]"""
    return mv(W1, z_29(v_tilde)) + mv(W2, q_tilde)


def W1_54(v_tilde, P):
    """(54): W1 = k_v^2 phi(v~)."""
    return P["kv"] ** 2 * phi_30(v_tilde)


def W2_55(v_tilde, u_t, R, q_bar, Phi, P):
    """(55): W2 = -2 k_v u_t phi(v~) R^T S(q_bar) - gamma_theta1 gamma_q phi(v~) K_v Phi(mu_d)^T."""
    ph = phi_30(v_tilde)
    return (-2 * P["kv"] * sm(u_t) * (ph @ T(R) @ S(q_bar))
            - P["gth1"] * P["gq"] * (ph @ P["Kv"] @ T(Phi)))


def Omega_d_56(Phi, h_beta1, u_t, q_bar, R, v_tilde, q_tilde, P):
    """(56): Omega_d = Phi(mu_d) h_beta1 + (2 u_t / gamma_q) S(q_bar) R Gamma_v v~ - K_q q~."""
    return (mv(Phi, h_beta1) + sv(2 * u_t / P["gq"]) * mv(S(q_bar) @ R @ P["Gv"], v_tilde)
            - mv(P["Kq"], q_tilde))


def V1_dot_57(theta1_tilde, v_tilde, q_tilde, Omega_tilde, Phi, W1, W2, alpha1, P):
    """(57): V1' = -(k_theta/gamma_theta1) theta1~^T phi(v~) theta1~ - k_v v~^T Gamma_v z(v~)
    + gamma_q q~^T Omega~ - gamma_q q~^T Phi(mu_d) W1 z(v~) - gamma_q q~^T (K_q + Phi W2) q~
    - theta1~^T alpha(theta1_hat, delta_a + k_theta, tau2)."""
    return (-P["kth"] / P["gth1"] * dot(theta1_tilde, mv(phi_30(v_tilde), theta1_tilde))
            - P["kv"] * dot(v_tilde, mv(P["Gv"], z_29(v_tilde)))
            + P["gq"] * dot(q_tilde, Omega_tilde)
            - P["gq"] * dot(q_tilde, mv(Phi @ W1, z_29(v_tilde)))
            - P["gq"] * dot(q_tilde, mv(P["Kq"] + Phi @ W2, q_tilde))
            - dot(theta1_tilde, alpha1))


def mu_d_bar_58(P, delta_r):
    """(58): mu_d_bar = delta_r + delta_a + ||K_p|| + k_v + 2 k_theta + eps_alpha
    (the printed "<=" taken as the definition; ||.|| the spectral norm; eps_alpha: the margin
    of theta1_hat, whose ball ||theta1_hat|| < delta_a + k_theta + eps_alpha bounds mu_d)."""
    return (delta_r + P["delta_a"] + np.linalg.norm(P["Kp"], 2) + P["kv"] + 2 * P["kth"]
            + P["eps_alpha1"])


def mu_d3_bar_59(P, delta_rz):
    """(59): mu_d3_bar = k_1 ||z_hat^T Gamma_v^-1|| + k_v + 2 k_theta + delta_a + delta_rz + eps_alpha
    (eps_alpha: theta1_hat's margin, as in (58))."""
    return (P["k1"] * np.linalg.norm(Z_HAT @ np.linalg.inv(P["Gv"])) + P["kv"] + 2 * P["kth"]
            + P["delta_a"] + delta_rz + P["eps_alpha1"])


def Phi_frobenius_60(u_t, mu_d3, g):
    """(60): ||Phi(mu_d)||_F = (2 / (u_t (u_t + |mu_d3 - g|)) + 1 / u_t^2)^(1/2).
    [reading, note: exact for mu_d3 <= g only (proved in verify/paper/proofs.py); the design keeps
    mu_d3 < g by (59)]"""
    return np.sqrt(2 / (u_t * (u_t + np.abs(mu_d3 - g))) + 1 / u_t**2)


def Delta_v_62(P, eps_q, delta_mud):
    """(62): Delta_v = k_v Gamma_v - (gamma_q k_v^2 eps_q / delta_mud^2) I."""
    return P["kv"] * P["Gv"] - P["gq"] * P["kv"] ** 2 * eps_q / delta_mud**2 * I3


def Delta_q_63(P, eps_q, delta_mud, u_t_bar):
    """(63): Delta_q = K_q - (2 sqrt(2) k_v u_t_bar / delta_mud
    + 2 gamma_theta1 gamma_q ||K_v|| / delta_mud^2 + k_v^2 / (2 eps_q)) I."""
    return P["Kq"] - (2 * np.sqrt(2) * P["kv"] * u_t_bar / delta_mud
                      + 2 * P["gth1"] * P["gq"] * np.linalg.norm(P["Kv"], 2) / delta_mud**2
                      + P["kv"] ** 2 / (2 * eps_q)) * I3


def V1_dot_bound_64(theta1_tilde, v_tilde, q_tilde, Omega_tilde, Delta_v, Delta_q, P):
    """(64): V1' <= -(k_theta/gamma_theta1) theta1~^T phi(v~) theta1~ - v~^T Delta_v z(v~)
    - gamma_q q~^T Delta_q q~ + gamma_q q~^T Omega~  (the right-hand side)."""
    return (-P["kth"] / P["gth1"] * dot(theta1_tilde, mv(phi_30(v_tilde), theta1_tilde))
            - dot(v_tilde, mv(Delta_v, z_29(v_tilde))) - P["gq"] * dot(q_tilde, mv(Delta_q, q_tilde))
            + P["gq"] * dot(q_tilde, Omega_tilde))


# --- Section V: rotational design ----------------------------------------------------------

def V2_66(V1, Omega_tilde, theta2_tilde, theta3_tilde, P):
    """(66): V2 = V1 + 1/2 Omega~^T I_b Omega~ + 1/(2 gamma_theta2) theta2~^T theta2~
    + 1/(2 gamma_theta3) theta3~^T theta3~."""
    return (V1 + 0.5 * dot(Omega_tilde, mv(P["Ib"], Omega_tilde))
            + dot(theta2_tilde, theta2_tilde) / (2 * P["gth2"])
            + dot(theta3_tilde, theta3_tilde) / (2 * P["gth3"]))


def tau_theta2_69(g_Od, Omega_tilde, P):
    """(69): the update direction -g_Omega_d^T I_b Omega~."""
    return -mv(T(g_Od) @ P["Ib"], Omega_tilde)


def tau_theta3_70(R, Omega_tilde):
    """(70): the update direction -R^T S(z_hat) Omega~."""
    return -mv(T(R) @ S(Z_HAT), Omega_tilde)


def V2_dot_after_68_70(theta1_tilde, theta2_tilde, theta3_tilde, v_tilde, q_tilde, Omega_tilde, Phi, W1, W2,
                       alpha1, alpha2, alpha3, P):
    """V2' once (68)-(70) are applied to (67), exactly (not printed as such): the terms of (71)
    with Delta_v, Delta_q undone (i.e. (57) without the Omega~ cross term), minus
    Omega~^T K_w Omega~, and the three projection terms -theta_i~^T alpha_i:
    V2' = -(k_theta/gamma_theta1) theta1~^T phi theta1~ - k_v v~^T Gamma_v z(v~)
          - gamma_q q~^T Phi W1 z(v~) - gamma_q q~^T (K_q + Phi W2) q~ - Omega~^T K_w Omega~
          - theta1~^T alpha1 - theta2~^T alpha2 - theta3~^T alpha3."""
    return (-P["kth"] / P["gth1"] * dot(theta1_tilde, mv(phi_30(v_tilde), theta1_tilde))
            - P["kv"] * dot(v_tilde, mv(P["Gv"], z_29(v_tilde)))
            - P["gq"] * dot(q_tilde, mv(Phi @ W1, z_29(v_tilde)))
            - P["gq"] * dot(q_tilde, mv(P["Kq"] + Phi @ W2, q_tilde))
            - dot(Omega_tilde, mv(P["Kw"], Omega_tilde))
            - dot(theta1_tilde, alpha1) - dot(theta2_tilde, alpha2) - dot(theta3_tilde, alpha3))


def V2_dot_bound_71(theta1_tilde, v_tilde, q_tilde, Omega_tilde, Delta_v, Delta_q, P):
    """(71): V2' <= -(k_theta/gamma_theta1) theta1~^T phi(v~) theta1~ - v~^T Delta_v z(v~)
    - gamma_q q~^T Delta_q q~ - Omega~^T K_w Omega~  (the right-hand side)."""
    return (-P["kth"] / P["gth1"] * dot(theta1_tilde, mv(phi_30(v_tilde), theta1_tilde))
            - dot(v_tilde, mv(Delta_v, z_29(v_tilde))) - P["gq"] * dot(q_tilde, mv(Delta_q, q_tilde))
            - dot(Omega_tilde, mv(P["Kw"], Omega_tilde)))


# --- Appendix (73)-(91), n = 1 -------------------------------------------------------------

def f_phi_73(u, v):
    """(73): f_phi(u, v) = d/du (phi(u) v)
    = (1 + u^T u)^(-5/2) [3 (S(u)^2 - I) v u^T + (1 + u^T u) (2 S(u) S(v) - S(v) S(u))]."""
    s = 1 + dot(u, u)
    Su, Sv = S(u), S(v)
    return sm(s**-2.5) * (3 * outer(mv(Su @ Su - I3, v), u) + sm(s) * (2 * Su @ Sv - Sv @ Su))


def alpha1_mu_74(mu_d, u_t, g):
    """Appendix: u_t' = alpha1^T mu_d', alpha1(mu_d) = u_t^-1 (mu_d - g z_hat)
    (not the projection alpha of (23))."""
    return (mu_d - g * Z_HAT) / sv(u_t)


def alpha2_mu_74(mu_d, u_t, g):
    """Appendix: c1' = alpha2^T mu_d', alpha2(mu_d) = alpha1(mu_d) - z_hat."""
    return alpha1_mu_74(mu_d, u_t, g) - Z_HAT


def M_gamma_74(mu_d, u_t, c1, g):
    """Before (74): M_gamma = gamma_Phi^2 (g z_hat - mu_d)^T (3 c1 I + S(z_hat) S(g z_hat - mu_d)),
    a row (1 x 3): d gamma_Phi / d mu_d."""
    d = g * Z_HAT - mu_d
    return sv(gamma_Phi_19(u_t, c1) ** 2) * vm(d, 3 * sm(c1) * I3 + S(Z_HAT) @ S(d))


def M1_74(mu_d, u_t, c1, v):
    """Before (74): M1 = (M1A  M1B  0_3x1), columns
    M1A = (-mu_d2 v1, 2 v1 mu_d1 + v2 mu_d2 - c1 v3, -u_t v2)^T,
    M1B = (-mu_d1 v1 - 2 v2 mu_d2 + c1 v3, mu_d1 v2, u_t v1)^T."""
    m1, m2 = mu_d[..., 0], mu_d[..., 1]
    v1, v2, v3 = v[..., 0], v[..., 1], v[..., 2]
    M1A = stack3(-m2 * v1, 2 * v1 * m1 + v2 * m2 - c1 * v3, -u_t * v2)
    M1B = stack3(-m1 * v1 - 2 * v2 * m2 + c1 * v3, m1 * v2, u_t * v1)
    return np.stack([M1A, M1B, np.zeros_like(M1A)], -1)


def Lambda1_74(mu_d, u_t, c1, v, g):
    """Before (74): Lambda1 = M1 + (c1 v2, -c1 v1, mu_d2 v1 - mu_d1 v2)^T alpha1(mu_d)^T
    + (u_t v2 + mu_d2 v3, -u_t v1 - mu_d1 v3, 0)^T alpha2(mu_d)^T."""
    m1, m2 = mu_d[..., 0], mu_d[..., 1]
    v1, v2, v3 = v[..., 0], v[..., 1], v[..., 2]
    return (M1_74(mu_d, u_t, c1, v)
            + outer(stack3(c1 * v2, -c1 * v1, m2 * v1 - m1 * v2), alpha1_mu_74(mu_d, u_t, g))
            + outer(stack3(u_t * v2 + m2 * v3, -u_t * v1 - m1 * v3, 0.0),
                    alpha2_mu_74(mu_d, u_t, g)))


def Z1_74(mu_d, v, g):
    """Before (74): d/dmu_d (Phi(mu_d) v) = Z1(mu_d, v) = Psi(mu_d) v M_gamma + gamma_Phi Lambda1."""
    u_t = u_t_14(mu_d, g)
    c1 = c1_19(u_t, mu_d, g)
    return (outer(mv(Psi_19(mu_d, u_t, c1), v), M_gamma_74(mu_d, u_t, c1, g))
            + sm(gamma_Phi_19(u_t, c1)) * Lambda1_74(mu_d, u_t, c1, v, g))


def M2_74(mu_d, u_t, c1, v):
    """(74): M2 = (M2A  M2B  0_3x1), columns
    M2A = (2 v2 mu_d1 - mu_d2 v1, mu_d2 v2 - u_t v3, -c1 v2)^T,
    M2B = (u_t v3 - mu_d1 v1, mu_d1 v2 - 2 mu_d2 v1, c1 v1)^T."""
    m1, m2 = mu_d[..., 0], mu_d[..., 1]
    v1, v2, v3 = v[..., 0], v[..., 1], v[..., 2]
    M2A = stack3(2 * v2 * m1 - m2 * v1, m2 * v2 - u_t * v3, -c1 * v2)
    M2B = stack3(u_t * v3 - m1 * v1, m1 * v2 - 2 * m2 * v1, c1 * v1)
    return np.stack([M2A, M2B, np.zeros_like(M2A)], -1)


def Lambda2_74(mu_d, u_t, c1, v, g):
    """(74): Lambda2 = M2 + (mu_d2 v3 - c1 v2, c1 v1 - mu_d1 v3, 0)^T alpha1(mu_d)^T
    + (-u_t v2, u_t v1, mu_d2 v1 - mu_d1 v2)^T alpha2(mu_d)^T."""
    m1, m2 = mu_d[..., 0], mu_d[..., 1]
    v1, v2, v3 = v[..., 0], v[..., 1], v[..., 2]
    return (M2_74(mu_d, u_t, c1, v)
            + outer(stack3(m2 * v3 - c1 * v2, c1 * v1 - m1 * v3, 0.0), alpha1_mu_74(mu_d, u_t, g))
            + outer(stack3(-u_t * v2, u_t * v1, m2 * v1 - m1 * v2), alpha2_mu_74(mu_d, u_t, g)))


def Z2_74(mu_d, v, g):
    """(74): d/dmu_d (Phi(mu_d)^T v) = Z2(mu_d, v) = Psi(mu_d)^T v M_gamma + gamma_Phi Lambda2."""
    u_t = u_t_14(mu_d, g)
    c1 = c1_19(u_t, mu_d, g)
    return (outer(mv(T(Psi_19(mu_d, u_t, c1)), v), M_gamma_74(mu_d, u_t, c1, g))
            + sm(gamma_Phi_19(u_t, c1)) * Lambda2_74(mu_d, u_t, c1, v, g))


def f_q_tilde_75(Q_tilde, Omega, Phi, f_mu_d):
    """(75): f_q~ = 1/2 (q~0 I + S(q~)) Omega + 1/2 (S(q~) - q~0 I) (Phi(mu_d) f_mu_d)."""
    q0, q = Q_tilde[..., 0], Q_tilde[..., 1:]
    return (0.5 * mv(sm(q0) * I3 + S(q), Omega)
            + 0.5 * mv(S(q) - sm(q0) * I3, mv(Phi, f_mu_d)))


def g_q_tilde_76(Q_tilde, Phi, g_mu_d):
    """(76): g_q~ = 1/2 (S(q~) - q~0 I) (Phi(mu_d) g_mu_d)."""
    q0, q = Q_tilde[..., 0], Q_tilde[..., 1:]
    return 0.5 * (S(q) - sm(q0) * I3) @ (Phi @ g_mu_d)


def _I_plus_77(u_t, R, mu_d, g):
    """The matrix of (77)-(78): I + u_t^-1 R^T z_hat (mu_d - g z_hat)^T."""
    RTz = mv(T(R), np.broadcast_to(Z_HAT, R.shape[:-1]))
    return I3 + sm(1 / u_t) * outer(RTz, mu_d - g * Z_HAT)


def f_mu_tilde_77(u_t, R, mu_d, f_mu_d, Omega, g):
    """(77): f_mu~ = -(I + u_t^-1 R^T z_hat (mu_d - g z_hat)^T) f_mu_d - u_t R^T S(Omega) z_hat.
    [reading, note: the sentence before prints "mu' = f_mu + g_mu theta_a"; the formula's
    labels f_mu~, g_mu~ and "Recall (10)" make it mu~']"""
    zb = np.broadcast_to(Z_HAT, Omega.shape)
    return (-mv(_I_plus_77(u_t, R, mu_d, g), f_mu_d)
            - sv(u_t) * mv(T(R) @ S(Omega), zb))


def g_mu_tilde_78(u_t, R, mu_d, g_mu_d, g):
    """(78): g_mu~ = -(I + u_t^-1 R^T z_hat (mu_d - g z_hat)^T) g_mu_d."""
    return -_I_plus_77(u_t, R, mu_d, g) @ g_mu_d


def f_f_v1_79(p_tilde, v_tilde, f_v2, f_mu_tilde, P):
    """(79): f_{f_v1} = -K_p phi(p~) v~ - k_v phi(v~) f_v2 + f_mu~."""
    return -mv(P["Kp"] @ phi_30(p_tilde), v_tilde) - P["kv"] * mv(phi_30(v_tilde), f_v2) + f_mu_tilde


def g_f_v1_80(v_tilde, g_mu_tilde, P):
    """(80): g_{f_v1} = -k_v phi(v~) + g_mu~."""
    return -P["kv"] * phi_30(v_tilde) + g_mu_tilde


def f_tau2_81(v_tilde, p_tilde, f_v1, f_v2, f_mu_tilde, mu_d, q_tilde, Phi, f_mu_d, f_q_tilde, P, f_phi, Z2):
    """(81): f_tau2 = Gamma_v f_v2 - (k_theta/gamma_theta1) (f_phi(v~, f_v1) f_v2
    - phi(v~) K_p phi(p~) v~ - k_v phi(v~)^2 f_v2 + phi(v~) f_mu~)
    + gamma_q (f_phi(v~, K_v Phi(mu_d)^T q~) f_v2 + phi(v~) K_v Z2(mu_d, q~) f_mu_d
    + phi(v~) K_v Phi(mu_d)^T f_q~).  (f_phi, Z2: the callables of (73), (74))"""
    ph = phi_30(v_tilde)
    Kv = P["Kv"]
    b1 = (mv(f_phi(v_tilde, f_v1), f_v2) - mv(ph @ P["Kp"] @ phi_30(p_tilde), v_tilde)
          - P["kv"] * mv(ph @ ph, f_v2) + mv(ph, f_mu_tilde))
    b2 = (mv(f_phi(v_tilde, mv(Kv @ T(Phi), q_tilde)), f_v2) + mv(ph @ Kv @ Z2(mu_d, q_tilde), f_mu_d)
          + mv(ph @ Kv @ T(Phi), f_q_tilde))
    return mv(P["Gv"], f_v2) - P["kth"] / P["gth1"] * b1 + P["gq"] * b2


def g_tau2_82(v_tilde, f_v1, g_mu_tilde, mu_d, q_tilde, Phi, g_mu_d, g_q_tilde, P, f_phi, Z2):
    """(82), as printed: g_tau2 = Gamma_v - (k_theta/gamma_theta1) (f_phi(v~, f_v1)
    - k_v^2 phi(v~)^2 + phi(v~) g_mu~) + gamma_q (f_phi(v~, K_v Phi(mu_d)^T q~)
    + phi(v~) K_v Z2(mu_d, q~) g_mu_d + phi(v~) K_v Phi(mu_d)^T g_q~).
    [reading, forced: the transcription prints kappa_theta for k_theta]"""
    return _g_tau2(v_tilde, f_v1, g_mu_tilde, mu_d, q_tilde, Phi, g_mu_d, g_q_tilde, P, f_phi, Z2, P["kv"] ** 2)


def g_tau2_82_corrected(v_tilde, f_v1, g_mu_tilde, mu_d, q_tilde, Phi, g_mu_d, g_q_tilde, P, f_phi, Z2):
    """(82) corrected: -k_v phi(v~)^2 in place of -k_v^2 phi(v~)^2, i.e. phi(v~) g_{f_v1} with
    g_{f_v1} = -k_v phi(v~) + g_mu~ of (80), the theta_a-coefficient twin of (81)'s
    -k_v phi(v~)^2 f_v2."""
    return _g_tau2(v_tilde, f_v1, g_mu_tilde, mu_d, q_tilde, Phi, g_mu_d, g_q_tilde, P, f_phi, Z2, P["kv"])


def _g_tau2(v_tilde, f_v1, g_mu_tilde, mu_d, q_tilde, Phi, g_mu_d, g_q_tilde, P, f_phi, Z2, kv_coefficient):
    ph = phi_30(v_tilde)
    Kv = P["Kv"]
    b1 = f_phi(v_tilde, f_v1) - kv_coefficient * (ph @ ph) + ph @ g_mu_tilde
    b2 = (f_phi(v_tilde, mv(Kv @ T(Phi), q_tilde)) + ph @ Kv @ Z2(mu_d, q_tilde) @ g_mu_d
          + ph @ Kv @ T(Phi) @ g_q_tilde)
    return P["Gv"] - P["kth"] / P["gth1"] * b1 + P["gq"] * b2


def theta_0_83(P):
    """Before (83): theta_0 = delta_a + k_theta (the ball of (51))."""
    return P["delta_a"] + P["kth"]


def f_alpha_83(theta1, tau2, theta1_dot, f_tau2, eta1_dot, P):
    """(83): f_alpha = -k_alpha eta1' eta2 theta1_hat - k_alpha eta1 eta2 theta1_hat'
    - k_alpha eta1 eta2 / (eta2 - theta1_hat^T tau2) (tau2^T theta1_hat' + theta1_hat^T f_tau2)
    theta1_hat,  for alpha(theta1_hat, theta_0, tau2).
    [reading, forced: the transcription prints theta1' without its hat (twice), undefined,
    read theta1_hat'; and "eta2 - theta1_hat tau2" without the transpose, ill-formed, read
    theta1_hat^T tau2 as in (84)]"""
    th0, n = theta_0_83(P), P["n"]
    ka = k_alpha_24(th0, P["eps_alpha1"], n)
    e1 = eta1_25(theta1, th0, n)
    e2 = eta2_26(theta1, tau2, P["delta_alpha"])
    s = dot(theta1, tau2)
    return (-ka * sv(eta1_dot * e2) * theta1 - ka * sv(e1 * e2) * theta1_dot
            - ka * sv(e1 * e2 / (e2 - s) * (dot(tau2, theta1_dot) + dot(theta1, f_tau2))) * theta1)


def g_alpha_84(theta1, tau2, g_tau2, P):
    """(84): g_alpha = -k_alpha eta1 eta2 / (eta2 - theta1_hat^T tau2) theta1_hat theta1_hat^T g_tau2."""
    th0, n = theta_0_83(P), P["n"]
    ka = k_alpha_24(th0, P["eps_alpha1"], n)
    e1 = eta1_25(theta1, th0, n)
    e2 = eta2_26(theta1, tau2, P["delta_alpha"])
    return -ka * sm(e1 * e2 / (e2 - dot(theta1, tau2))) * (outer(theta1, theta1) @ g_tau2)


def eta1_dot_85(theta1, theta1_dot, P, as_printed=False):
    """(85): eta1' = 4 (theta1_hat^T theta1_hat - theta_0^2) theta1_hat^T theta1_hat'
    if ||theta1_hat||^2 > theta_0^2, else 0.
    [reading, choice: theta_0 is defined twice, "theta_0 = delta_a + k_theta" before (83)
    and "where theta_0 = delta_p + k_theta" right after (85); delta_p is the radius of the
    projection (22)-(26), which for theta1_hat is delta_a + k_theta (51), so the literal second
    definition is delta_a + 2 k_theta. Read: delta_p there means delta_a, theta_0 = delta_a +
    k_theta, consistent with (51) and (83)-(84). as_printed evaluates the second definition.]
    [reading, note: the factor 4 = 2 (n + 1) and the first power are the n = 1 case; the read
    form is written for general n: 2 (n + 1) (.)^n; it is the printed one at n = 1]"""
    n = P["n"]
    if as_printed:
        delta_p = P["delta_a"] + P["kth"]
        th0 = delta_p + P["kth"]
        d = dot(theta1, theta1) - th0**2
        return np.where(d > 0, 4 * d * dot(theta1, theta1_dot), 0.0)
    th0 = theta_0_83(P)
    d = dot(theta1, theta1) - th0**2
    return np.where(d > 0, 2 * (n + 1) * np.maximum(d, 0.0) ** n * dot(theta1, theta1_dot), 0.0)


def f_q_bar_86(Q_tilde, f_q_tilde, Phi, f_mu_d, Omega):
    """(86): f_q_bar = S(z_hat) f_q~ + 1/2 z_hat q~^T Phi(mu_d) f_mu_d - 1/2 z_hat q~^T Omega.
    [reading, forced: the transcription prints q_hat^T (twice), undefined; read q~^T, from
    q~0' of (46)]"""
    q = Q_tilde[..., 1:]
    return (mv(S(Z_HAT), f_q_tilde) + sv(0.5 * dot(q, mv(Phi, f_mu_d))) * Z_HAT
            - sv(0.5 * dot(q, Omega)) * Z_HAT)


def g_q_bar_87(Q_tilde, g_q_tilde, Phi, g_mu_d, as_printed=False):
    """(87): g_q_bar = S(z_hat) g_q~ + 1/2 z_hat q~^T Phi(mu_d) g_mu_d.
    [reading, choice: the transcription prints S(z_hat) g_q_bar, which defines g_q_bar in terms
    of itself. Taken literally it is the linear equation (I - S(z_hat)) g_q_bar =
    1/2 z_hat q~^T Phi g_mu_d (I - S(z_hat) is invertible), solved when as_printed; read:
    g_q~ (76), the twin of S(z_hat) f_q~ in (86)]"""
    q = Q_tilde[..., 1:]
    rest = 0.5 * outer(np.broadcast_to(Z_HAT, q.shape), vm(q, Phi @ g_mu_d))
    if as_printed:
        A = np.broadcast_to(I3 - S(Z_HAT), rest.shape)
        return np.linalg.solve(A, rest)
    return S(Z_HAT) @ g_q_tilde + rest


def f_h_beta1_88(r_d4, v_tilde, p_tilde, f_v2, f_alpha, P, f_phi):
    """(88): f_hbeta1 = r'''' - gamma_theta1 Gamma_v f_v2 - gamma_theta1 f_alpha
    - K_p f_phi(p~, v~) v~ - K_p phi(p~) f_v2 + k_v f_phi(v~, K_p z(p~)) f_v2
    + k_v phi(v~) K_p phi(p~) v~."""
    Kp = P["Kp"]
    return (r_d4 - P["gth1"] * mv(P["Gv"], f_v2) - P["gth1"] * f_alpha
            - mv(Kp @ f_phi(p_tilde, v_tilde), v_tilde) - mv(Kp @ phi_30(p_tilde), f_v2)
            + P["kv"] * mv(f_phi(v_tilde, mv(Kp, z_29(p_tilde))), f_v2)
            + P["kv"] * mv(phi_30(v_tilde) @ Kp @ phi_30(p_tilde), v_tilde))


def g_h_beta1_89(v_tilde, p_tilde, g_alpha, P, f_phi):
    """(89): g_hbeta1 = -gamma_theta1 Gamma_v - gamma_theta1 g_alpha - K_p phi(p~)
    + k_v f_phi(v~, K_p z(p~))."""
    Kp = P["Kp"]
    return (-P["gth1"] * P["Gv"] - P["gth1"] * g_alpha - Kp @ phi_30(p_tilde)
            + P["kv"] * f_phi(v_tilde, mv(Kp, z_29(p_tilde))))


def f_Omega_d_90(mu_d, h_beta1, f_mu_d, Phi, f_hb1, f_q_tilde, u_t, q_bar, R, v_tilde, Omega, f_qbar,
                 f_v2, P, Z1):
    """(90): f_Omega_d = Z1(mu_d, h_beta1) f_mu_d + Phi(mu_d) f_hbeta1 - K_q f_q~
    + 2/gamma_q [u_t^-1 S(q_bar) R Gamma_v v~ (mu_d - g z_hat)^T f_mu_d
    - u_t S(R Gamma_v v~) f_q_bar - u_t S(q_bar) S(Omega) R Gamma_v v~ + u_t S(q_bar) R Gamma_v f_v2].
    [reading, forced: the transcription prints Z1(mu_d, f_beta1); f_beta1 is defined nowhere.
    Read h_beta1: (56) has Phi(mu_d) h_beta1, whose mu_d-derivative is Z1(mu_d, h_beta1)]"""
    RGv = mv(R @ P["Gv"], v_tilde)
    bracket = (sv(dot(mu_d - P["g"] * Z_HAT, f_mu_d) / u_t) * mv(S(q_bar), RGv)
               - sv(u_t) * mv(S(RGv), f_qbar) - sv(u_t) * mv(S(q_bar) @ S(Omega), RGv)
               + sv(u_t) * mv(S(q_bar) @ R @ P["Gv"], f_v2))
    return (mv(Z1(mu_d, h_beta1), f_mu_d) + mv(Phi, f_hb1) - mv(P["Kq"], f_q_tilde)
            + 2 / P["gq"] * bracket)


def g_Omega_d_91(mu_d, h_beta1, g_mu_d, Phi, g_hb1, g_q_tilde, u_t, q_bar, R, v_tilde, g_qbar, P, Z1):
    """(91): g_Omega_d = Z1(mu_d, h_beta1) g_mu_d + Phi(mu_d) g_hbeta1 - K_q g_q~
    + 2/gamma_q [u_t^-1 S(q_bar) R Gamma_v v~ (mu_d - g z_hat)^T g_mu_d
    - u_t S(R Gamma_v v~) g_q_bar + u_t S(q_bar) R Gamma_v].
    [reading, forced: Z1(mu_d, f_beta1) read Z1(mu_d, h_beta1), as in (90)]"""
    RGv = mv(R @ P["Gv"], v_tilde)
    bracket = (sm(1 / u_t) * outer(mv(S(q_bar), RGv), mu_d - P["g"] * Z_HAT) @ g_mu_d
               - sm(u_t) * (S(RGv) @ g_qbar) + sm(u_t) * (S(q_bar) @ R @ P["Gv"]))
    return Z1(mu_d, h_beta1) @ g_mu_d + Phi @ g_hb1 - P["Kq"] @ g_q_tilde + 2 / P["gq"] * bracket


# --- the register of readings and corrections ----------------------------------------------
# id (the audit row) -> list of (kind, text); kinds: forced | choice | note (module docstring).
READINGS = {
    "30": [("note", "the transcription prints \"(u) :=\", the symbol phi is lost")],
    "32": [("forced", "(31)-(32) are garbled over four lines; read v~' = mu~ + mu_d + theta1~ + "
                      "theta1_hat + k_theta z(v~) - r'' (theta_a = theta1~ + theta1_hat + "
                      "k_theta z(v~) by (28))")],
    "33-34": [("forced", "(34): theta_1 (undefined) read as theta1_hat: tau1 = -k_theta phi(v~) "
                         "(mu + theta1_hat + k_theta z(v~) - r'')")],
    "35": [("note", "the transcription prints u_d for mu_d")],
    "36": [("note", "the second line \"= f_v1 + theta_2\" is a transcription artefact")],
    "42": [("choice", "\"- theta1_hat\" read as \"- theta1_hat'\": differentiating (35) gives the "
                      "rate of the estimate; the dot is lost in the transcription")],
    "44-45": [("forced", "theta_1 (undefined) read as theta1~ of (28)")],
    "49-50": [("forced", "(50): the first line is garbled twice; read tau2 = gamma_theta1^-1 tau1 + "
                      "Gamma_v v~ - gamma_q g_mu_d^T Phi^T q~, with tau1 of (34) read with "
                      "theta1_hat for the undefined theta_1")],
    "52-55": [("forced", "(52) is garbled over three lines; read h_beta1 = r''' - gamma_theta1 "
                         "Gamma_v v~ - gamma_theta1 alpha(theta1_hat, delta_a + k_theta, tau2) - "
                         "K_p phi(p~) v~ + k_v phi(v~) K_p z(p~) (alpha is a vector: no trailing "
                         "v~; tildes restored)"),
              ("note", "(53) is numbered \"(52)(52)\" in the transcription")],
    "60": [("note", "exact on mu_d3 <= g only (for mu_d3 > g the right-hand side is wrong); "
                    "the design keeps mu_d3 < g by (59)")],
    "77": [("note", "the sentence before (77) prints \"mu' = f_mu + g_mu theta_a\"; the labels "
                    "f_mu~, g_mu~ and \"Recall (10)\" make it mu~'")],
    "82": [("forced", "kappa_theta read as k_theta")],
    "83": [("forced", "theta1' (no hat, undefined) read as theta1_hat'"),
           ("forced", "\"eta2 - theta1_hat tau2\" (no transpose, ill-formed) read as "
                      "eta2 - theta1_hat^T tau2, as in (84)")],
    "85": [("choice", "theta_0 is defined twice: delta_a + k_theta before (83), delta_p + "
                      "k_theta after (85) (= delta_a + 2 k_theta, delta_p being the radius "
                      "delta_a + k_theta of (51)); read theta_0 = delta_a + k_theta"),
           ("note", "the factor 4 and the first power are the n = 1 case of 2(n+1)(.)^n; the "
                    "appendix assumes n = 1")],
    "86": [("forced", "q_hat^T (undefined) read as q~^T, from q~0' of (46)")],
    "87": [("choice", "S(z_hat) g_q_bar (g_q_bar defined in terms of itself) read as "
                      "S(z_hat) g_q~; literally, the linear equation (I - S(z_hat)) g_q_bar = "
                      "1/2 z_hat q~^T Phi g_mu_d")],
    "90": [("forced", "Z1(mu_d, f_beta1): f_beta1 is defined nowhere; read Z1(mu_d, h_beta1)")],
    "91": [("forced", "Z1(mu_d, f_beta1) read Z1(mu_d, h_beta1), as in (90)")],
}

# Where each reading comes from, entry by entry of READINGS (same order): "transcription" (an
# artefact of the machine transcription the audit was made from: a lost or confused accent, a
# misread letter, garbled lines) or "paper" (as printed in the article: consistent, well-formed
# text that says something wrong or ambiguous), with the reason. Judged from the transcription
# alone: the evidence is how the same symbols come out elsewhere in it. Its habits: it drops
# the hat under a dot (\dot{\hat\theta} -> \dot\theta or \hat\theta), and confuses accents
# (it prints \hat{\Omega} = \Omega - \Omega_d for the tilde of (11) before (51)); letters and
# equation structure it keeps.
ORIGINS = {
    "30": [("transcription", "the symbol before \"(u) :=\" is missing; phi is named in the "
                             "text right after, so the typeset line had it")],
    "32": [("transcription", "the lines between (31) and (32) are OCR debris (a rho~_a that "
                             "appears nowhere, \"... = 0\"), and \"theta_1 + theta_1\" is "
                             "theta1~ + theta1_hat with both accents lost")],
    "33-34": [("transcription", "theta_1 without an accent is undefined; (32) two lines above "
                                "shows the transcription losing exactly these accents")],
    "35": [("transcription", "mu read as u: a misread Greek letter in one symbol; (36)-(42) "
                             "print mu_d")],
    "36": [("transcription", "the second line is the other grouping, v~' = f_v2 + theta_a "
                             "with f_v2 of (38), with its subscripts misread (v_1 for v_2, "
                             "theta_2 for theta_a)")],
    "42": [("transcription", "the dot over theta1_hat lost: the stacked accent the "
                             "transcription drops (also in the sentence before (51), \"the "
                             "adaptation law theta1_hat\" for theta1_hat')")],
    "44-45": [("transcription", "theta_1 with the tilde lost (the accent pattern of (32)); "
                                "(44) is the typeset analogue of (36) with theta1~")],
    "49-50": [("transcription", "(50) is printed three times, twice with OCR errors (gamma_v, "
                                "Phi(mu_v), g*_mu_d): garbled lines, not a derivation")],
    "52-55": [("transcription", "(52) spread over three lines with a stray \"(5)\" and "
                                "mangled arguments; the pieces fit one well-formed formula"),
              ("transcription", "a duplicated equation label")],
    "60": [("paper", "a property of the printed closed form (|mu_d3 - g| where g - mu_d3 is "
                     "meant); the paper uses it only under (59), where it is exact")],
    "77": [("transcription", "the displayed (77)-(78) carry the tildes the sentence lost")],
    "82": [("transcription", "kappa for k: a misread letter; k_theta everywhere else, also "
                             "in (81) on the line above")],
    "83": [("transcription", "theta1' for theta1_hat': the hat under the dot lost, as in (42); "
                             "(85) right below prints theta1_hat'"),
           ("paper", "the same quotient is printed with ^T in (84) and the line keeps its "
                     "other superscripts: a transpose left out in typesetting")],
    "85": [("paper", "two definitions in well-formed prose: theta_0 = delta_a + k_theta before "
                     "(83), theta_0 = delta_p + k_theta after (85)"),
           ("paper", "the appendix is written for n = 1 (4 = 2(n + 1) and the first power): "
                     "a choice of the paper, not a slip")],
    "86": [("transcription", "q_hat for q~: the accent confusion of this transcription "
                             "(Omega_hat for Omega~ before (51)); (87) prints q~^T in the same "
                             "term")],
    "87": [("transcription", "g_q_bar for g_q~ on the right: an accent on a subscript misread; "
                             "(86), the f-part of the same derivative, prints S(z_hat) f_q~")],
    "90": [("paper", "f_beta1 is a well-formed symbol printed identically in (90) and (91), "
                     "defined nowhere: a slip for h_beta1 of (52), not an OCR accident twice")],
    "91": [("paper", "as in (90): f_beta1 for h_beta1")],
}

# id -> what the audit needs to render an erratum for a reader with the paper open.
CORRECTIONS = {
    "82": {
        "function": "g_tau2_82_corrected",
        "vanishes_when": [{"kv": 1.0}],   # checked by the audit: the printed (82) then agrees
        "wrong": "the term -k_v^2 phi(v~)^2 inside the k_theta/gamma_theta1 bracket; the "
                 "exponent of k_v must be 1",
        "root_cause": (
            "g_tau2 is the theta_a-coefficient of tau2' and must be (81) with every factor f_v2 "
            "(v~' = f_v2 + theta_a) replaced by I and every f_* by its g_*. The bracket of "
            "(81) is f_phi(v~, f_v1) f_v2 + phi(v~) f_{f_v1}, expanded with (79); in (82) the "
            "same place holds phi(v~) g_{f_v1} with g_{f_v1} = -k_v phi(v~) + g_mu~ (80), which "
            "is -k_v phi(v~)^2 + phi(v~) g_mu~. (81) has the right -k_v phi(v~)^2 f_v2; (82) "
            "squares the gain. The slip is invisible with k_v = 1, and g_tau2 reaches the "
            "controller only through g_alpha (84), which carries the factor eta1: it matters "
            "only when the projection of theta1_hat is active (||theta1_hat|| > delta_a + "
            "k_theta)."),
        "printed_latex": (
            r"g_{\tau_2} = \Gamma_v - \frac{k_\theta}{\gamma_{\theta_1}}\Big(f_\phi(\tilde v, f_{\tilde v_1})"
            r" - k_v^2\,\phi(\tilde v)^2 + \phi(\tilde v)\, g_{\tilde\mu}\Big)"
            r" + \gamma_q\Big(f_\phi\big(\tilde v, K_v\Phi(\mu_d)^T\tilde q\big)"
            r" + \phi(\tilde v) K_v Z_2(\mu_d,\tilde q)\, g_{\mu_d} + \phi(\tilde v) K_v \Phi(\mu_d)^T g_{\tilde q}\Big)"),
        "corrected_latex": (
            r"g_{\tau_2} = \Gamma_v - \frac{k_\theta}{\gamma_{\theta_1}}\Big(f_\phi(\tilde v, f_{\tilde v_1})"
            r" - k_v\,\phi(\tilde v)^2 + \phi(\tilde v)\, g_{\tilde\mu}\Big)"
            r" + \gamma_q\Big(f_\phi\big(\tilde v, K_v\Phi(\mu_d)^T\tilde q\big)"
            r" + \phi(\tilde v) K_v Z_2(\mu_d,\tilde q)\, g_{\mu_d} + \phi(\tilde v) K_v \Phi(\mu_d)^T g_{\tilde q}\Big)"),
    },
}
