"""The paper audit: every transcribed formula of verify/paper/transcription.py against automatic
differentiation of derive/chain.py, equation by equation, with a verdict.

The reference ("truth") for each formula is computed by CasADi from derive's chain:
time derivatives along the design model (v' = mu + theta_a, (5), (51), the reference
derivatives; chain.design_model_rates / chain.time_derivative), split into f (theta_a = 0) and
g (Jacobian w.r.t. theta_a); Jacobians for f_phi (73), Z1, Z2 (74); V1', V2' by AD in
verify/paper/lyapunov.py. Every formula is evaluated six ways:
  isolated  its inputs are the AD-correct values      -> does an error ENTER here?
  chained   its inputs come from the paper's own chain -> what the printed chain delivers;
each for the variants printed (literal, forced readings only), read (all readings) and
corrected (readings + the corrected functions of paper.CORRECTIONS). Verdicts (TOL = 1e-10,
worst norm-wise relative error over all states and configurations):
  erratum    wrong with AD-correct inputs, readings applied;
  inherited  right with AD-correct inputs, wrong in the read chain (an input is wrong);
             the errata it inherits from are found by re-running the chain with all
             corrections but one;
  reading    right once its recorded reading is applied (a forced reading, or a choice
             reading whose literal form is wrong);
  ok         right as printed.
A row passes when, after corrections, its chained error is <= TOL (or its proof / inequality
holds). The audit fails if any row does not pass: an erratum without a correction, a
correction that does not agree, an identity or inequality that does not hold, a proof that
does not close.
"""
import functools

import casadi as ca
import numpy as np

from vtolgen.paths import DEFAULT_CONFIG
from vtolgen.derive import chain
from vtolgen.derive import config as config_mod
from vtolgen.derive.projection import eta1_25, eta2_26
from vtolgen.derive.so3 import quat_inv, quat_mul_2

from vtolgen.verify.paper import lyapunov
from vtolgen.verify.paper import transcription as paper
from vtolgen.verify.paper.rows import Row
from vtolgen.verify.bindings.backends import casadi_functions
from vtolgen.verify.bindings.random_cases import random_cases

TOL = 1e-10            # the audit's bar: corrected formulas agree with AD to <= 1e-10
DEFAULT_POINTS = 1000  # random states per configuration
VARIANTS = ("printed", "read", "corrected")


# --- configurations ------------------------------------------------------------------------

def _spd(name, M):
    M = np.asarray(M, dtype=float)
    if not np.allclose(M, M.T) or np.min(np.linalg.eigvalsh(M)) <= 0:
        raise ValueError(f"audit config: {name} must be symmetric positive definite")
    return M


def audit_configs(base=None):
    """Three configurations that differ from each other in every gain (k_v, k_theta, gamma's
    != 1; full, non-commuting Gamma_v, K_q, K_w), each with mu_d3_bar < g (59), built from
    the default with Config.replace; and a fourth, 'lyapunov', where the gain conditions
    (62)-(63) hold (see verify/paper/lyapunov.py)."""
    base = base or config_mod.load(DEFAULT_CONFIG)
    specs = {
        "A": dict(k1=1.3, kv=1.7, k_theta=0.6,
                  Gamma_v=[[1.4, 0.3, -0.2], [0.3, 1.1, 0.25], [-0.2, 0.25, 1.8]],
                  K_q=[[6.5, 0.8, -0.4], [0.8, 5.2, 0.6], [-0.4, 0.6, 3.9]],
                  K_w=[[0.30, 0.02, 0.0], [0.02, 0.22, -0.01], [0.0, -0.01, 0.35]],
                  gamma_q=1.6, gamma_theta1=0.7, gamma_theta2=0.45, gamma_theta3=0.012,
                  inertia=[[0.011, 0.0004, -0.0002], [0.0004, 0.009, 0.0003],
                           [-0.0002, 0.0003, 0.017]]),
        "B": dict(k1=1.8, kv=0.8, k_theta=0.35,
                  Gamma_v=[[0.9, -0.15, 0.1], [-0.15, 1.3, -0.2], [0.1, -0.2, 0.7]],
                  K_q=[[9.0, -1.2, 0.5], [-1.2, 7.5, -0.9], [0.5, -0.9, 5.0]],
                  K_w=[[0.18, -0.03, 0.01], [-0.03, 0.27, 0.02], [0.01, 0.02, 0.21]],
                  gamma_q=0.55, gamma_theta1=2.3, gamma_theta2=1.4, gamma_theta3=0.004,
                  eps_alpha=0.4, delta_alpha=0.05),
        "C": dict(k1=0.9, kv=2.6, k_theta=0.85,
                  Gamma_v=[[2.1, 0.5, 0.3], [0.5, 1.6, -0.4], [0.3, -0.4, 1.2]],
                  K_q=[[4.2, -0.3, 0.9], [-0.3, 11.0, 0.7], [0.9, 0.7, 6.3]],
                  K_w=[[0.41, 0.05, -0.02], [0.05, 0.33, 0.0], [-0.02, 0.0, 0.26]],
                  gamma_q=2.7, gamma_theta1=0.35, gamma_theta2=0.8, gamma_theta3=0.02,
                  # one projection margin per estimate (24), all different: a margin
                  # used at the wrong projection shows as a mismatch
                  delta_a=1.4, eps_alpha=[0.2, 0.35, 0.05], delta_alpha=0.3),
    }
    out = []
    for label, spec in specs.items():
        cfg = base.replace(**spec)
        check_config(label, cfg)
        out.append((label, cfg))
    out.append(("lyapunov", lyapunov.lyapunov_config(out[0][1])))
    return out


def check_config(label, cfg):
    v = cfg.values
    for k in ("Gamma_v", "K_q", "K_w", "inertia"):
        _spd(f"{label}.{k}", v[k])
    P = paper.paper_params(v, cfg.n)
    mu3 = paper.mu_d3_bar_59(P, cfg.bounds["delta_rz"])
    if not mu3 < P["g"]:
        raise ValueError(f"audit config {label}: mu_d3_bar = {mu3:.3f} >= g (59): the extraction "
                         "singularity (13) could be reached")
    if cfg.n != 1:
        raise ValueError(f"audit config {label}: projection.n = {cfg.n}; the appendix assumes n = 1")


# --- the AD reference ----------------------------------------------------------------------

def _to_numpy(dm, shape, N):
    a = np.asarray(dm)
    r, c = shape
    a = a.reshape(r, N, c).transpose(1, 0, 2)
    if c == 1:
        a = a[:, :, 0]
        if r == 1:
            a = a[:, 0]
    return a


class _BatchFn:
    """A casadi Function evaluated on batches of numpy arrays: (N, k) in, (N, r[, c]) out."""

    def __init__(self, fn):
        self.fn = fn
        self.shapes = [fn.size_out(i) for i in range(fn.n_out())]
        self.cache = {}

    def __call__(self, *args):
        """Arguments that are 2-d numpy arrays are batches (N rows); anything else (a float, a
        1-d parameter vector, a DM) is the same for every case."""
        batched = [isinstance(a, np.ndarray) and a.ndim >= 2 for a in args]
        N = next(a.shape[0] for a, b in zip(args, batched) if b)
        F = self.cache.get(N)
        if F is None:
            F = self.cache[N] = self.fn.map(N)
        ins = [np.asarray(a, dtype=float).reshape(N, -1).T if b
               else (ca.DM(a) if isinstance(a, np.ndarray) else a) for a, b in zip(args, batched)]
        res = F(*ins)
        res = res if isinstance(res, (list, tuple)) else [res]
        outs = [_to_numpy(r, s, N) for r, s in zip(res, self.shapes)]
        return outs if len(outs) > 1 else outs[0]


@functools.lru_cache(maxsize=2)
def truth_functions(n):
    """The CasADi side, built once per projection order n."""
    inputs, s, _ = chain.build_chain(n, heading=False)  # the paper as printed (psi = 0)
    x_flat, x = inputs["x"]
    est_flat, est = inputs["est"]
    ref_flat, ref = inputs["ref"]
    par_flat, Pc = inputs["par"]
    theta_a = s["theta_a"]
    xdot, estdot, refdot = chain.design_model_rates(x, est, ref, s, theta_a)
    flats = [x_flat, est_flat, ref_flat]
    rates = [chain.STATE.flatten_sx(xdot), chain.ESTIMATES.flatten_sx(estdot),
             chain.REFERENCE.flatten_sx(refdot)]

    def split(expr, name):
        d = chain.time_derivative(expr, flats, rates)
        if not ca.is_linear(d, theta_a):
            raise AssertionError(f"{name}' is not affine in theta_a")
        return ca.substitute(d, theta_a, ca.SX.zeros(3)), ca.jacobian(d, theta_a)

    out = {k: s[k] for k in ("p_tilde", "v_tilde", "mu_d", "u_t", "c1", "Q_d", "Phi", "R", "Q_tilde", "q_tilde",
                             "q_bar", "mu", "mu_tilde", "f_v1", "tau2", "theta1_dot", "alpha1",
                             "h_beta1", "Omega_d", "f_Od", "g_Od")}
    out["eta1"] = eta1_25(est["theta1"], Pc["delta1_sq"], n)
    out["eta2"] = eta2_26(est["theta1"], s["tau2"], Pc["delta_alpha_sq"])
    for key, name in (("v_tilde", "v~"), ("mu_d", "mu_d"), ("q_tilde", "q~"), ("mu_tilde", "mu~"),
                      ("f_v1", "f_v1"), ("tau2", "tau2"), ("alpha1", "alpha"),
                      ("q_bar", "q_bar"), ("h_beta1", "h_beta1"), ("Q_tilde", "Q~")):
        out["f_" + key], out["g_" + key] = split(s[key], name)
    f_eta, g_eta = split(out["eta1"], "eta1")
    out["eta1_dot"], out["g_eta1"] = f_eta, g_eta
    # beta of (17): Q_d' = 1/2 Q_d ⊙ (0, beta)  <=>  beta = 2 vec(Q_d^-1 ⊙ Q_d')
    Qd_dot = chain.time_derivative(s["Q_d"], flats, rates)
    beta = 2 * quat_mul_2(quat_inv(s["Q_d"]), Qd_dot)
    out["f_beta"] = ca.substitute(beta, theta_a, ca.SX.zeros(3))
    out["g_beta"] = ca.jacobian(beta, theta_a)
    out["beta_0"] = out["f_beta"][0]  # the scalar part must vanish
    # Phi as the derivative map (Lemma 2), by AD of Q_d (15)-(16) w.r.t. mu_d
    mu = ca.SX.sym("mu", 3)
    g = Pc["gravity"]
    u_m = chain.thrust_14(mu, g)
    c1_m = chain.c1_19(u_m, mu, g)
    Qd_m = chain.Q_d_15_16(mu, u_m, c1_m)
    J = ca.jacobian(Qd_m, mu)
    Phi_ad = ca.horzcat(*[2 * quat_mul_2(quat_inv(Qd_m), J[:, j])[1:4] for j in range(3)])
    out["Phi_AD"] = ca.substitute(Phi_ad, mu, s["mu_d"])
    out.update(lyapunov.ad_signals(inputs, s, flats, rates, n))
    keys = list(out)
    truth = ca.Function("audit_truth", [x_flat, est_flat, ref_flat, par_flat, theta_a,
                                        lyapunov.THETA_B] + lyapunov.EXTRA_SYMBOLS,
                        [ca.densify(ca.SX(out[k])) for k in keys])

    # the Jacobian callables: f_phi (73), Z1, Z2, M_gamma, Lambda1, Lambda2 (74)
    u, v, gs = ca.SX.sym("u", 3), ca.SX.sym("v", 3), ca.SX.sym("g")
    u_t = chain.thrust_14(mu, gs)
    c1 = chain.c1_19(u_t, mu, gs)
    Phi = chain.Phi_19(mu, u_t, c1)
    Psi = chain.Psi_19(mu, u_t, c1)
    callables = {
        "f_phi": ca.Function("f_phi", [u, v], [ca.jacobian(chain.phi_30(u) @ v, u)]),
        "dz": ca.Function("dz", [u], [ca.jacobian(chain.z_29(u), u)]),
        "Z1": ca.Function("Z1", [mu, v, gs], [ca.jacobian(Phi @ v, mu)]),
        "Z2": ca.Function("Z2", [mu, v, gs], [ca.jacobian(Phi.T @ v, mu)]),
        "M_gamma": ca.Function("M_gamma", [mu, gs], [ca.jacobian(chain.gamma_Phi_19(u_t, c1), mu)]),
        "Lambda1": ca.Function("Lambda1", [mu, v, gs], [ca.jacobian(Psi @ v, mu)]),
        "Lambda2": ca.Function("Lambda2", [mu, v, gs], [ca.jacobian(Psi.T @ v, mu)]),
    }
    return keys, _BatchFn(truth), {k: _BatchFn(f) for k, f in callables.items()}


def sample(cfg, N, seed):
    """N random cases (verify/bindings/random_cases.py: a share with the projections active) and, per case,
    theta_a in the ball delta_a, theta_b in the ball delta_b (Assumption 2), and two random
    vectors for the pure-function rows."""
    cases = random_cases(cfg, N, seed=seed)
    rng = np.random.default_rng(seed + 7919)

    def ball(radius):
        d = rng.normal(size=(N, 3))
        d /= np.linalg.norm(d, axis=1, keepdims=True)
        return d * (radius * rng.uniform(0, 0.999, size=(N, 1)) ** (1 / 3))

    X = np.array([c[0] for c in cases])
    E = np.array([c[1] for c in cases])
    Rf = np.array([c[2] for c in cases])
    return dict(X=X, E=E, Rf=Rf, theta_a=ball(cfg.values["delta_a"]),
                theta_b=ball(cfg.values["delta_b"]), w1=rng.normal(0, 2, (N, 3)),
                w2=rng.normal(0, 2, (N, 3)))


def _inputs(cfg, smp, P):
    X, E, Rf = smp["X"], smp["E"], smp["Rf"]
    env = dict(p=X[:, 0:3], v=X[:, 3:6], Q=X[:, 6:10], Omega=X[:, 10:13],
               theta1=E[:, 0:3], theta2=E[:, 3:6], theta3=E[:, 6:9],
               r=Rf[:, 0:3], r_d1=Rf[:, 3:6], r_d2=Rf[:, 6:9], r_d3=Rf[:, 9:12], r_d4=Rf[:, 12:15],
               theta_a=smp["theta_a"], theta_b=smp["theta_b"], w1=smp["w1"], w2=smp["w2"],
               P=P, g=P["g"], N=X.shape[0], gain_conditions=lyapunov.gain_conditions(cfg))
    return env


def _definitions(env):
    """Quantities the paper defines from others (not audited on their own): the same code
    for the AD side and the paper side, fed with that side's signals."""
    P = env["P"]
    env["theta1_tilde"] = paper.theta1_tilde_28(env["theta_a"], env["theta1"], env["v_tilde"], P)
    env["theta2_tilde"] = env["theta_a"] - env["theta2"]
    env["theta3_tilde"] = env["theta_b"] - env["theta3"]
    env["Omega_tilde"] = env["Omega"] - env["Omega_d"]                                    # (11)
    env["W1"] = paper.W1_54(env["v_tilde"], P)
    env["W2"] = paper.W2_55(env["v_tilde"], env["u_t"], env["R"], env["q_bar"], env["Phi"], P)
    return env


def truth_env(cfg, smp):
    """The AD reference at the sampled states, in the paper's names."""
    keys, truth, callables = truth_functions(cfg.n)
    par = np.asarray(casadi_functions(cfg.n)[0](cfg.vector())).reshape(-1)
    P = paper.paper_params(cfg.values, cfg.n)
    env = _inputs(cfg, smp, P)
    vals = truth(smp["X"], smp["E"], smp["Rf"], par, smp["theta_a"], smp["theta_b"],
                 *lyapunov.extra_values(cfg, env["N"]))
    env.update(zip(keys, vals))
    ta = env["theta_a"]
    env["v_tilde_dot"] = env["f_v_tilde"] + paper.mv(env["g_v_tilde"], ta)
    env["f_v2"] = env["f_v_tilde"]
    # the names the rows use for their outputs (Row.out) -> the AD values
    for out, key in (("f_alpha", "f_alpha1"), ("g_alpha", "g_alpha1"), ("f_qbar", "f_q_bar"),
                     ("g_qbar", "g_q_bar"), ("f_hb1", "f_h_beta1"), ("g_hb1", "g_h_beta1")):
        env[out] = env[key]
    env["beta"] = env["f_beta"][:, 1:4] + paper.mv(env["g_beta"][:, 1:4, :], ta)
    env["Q_tilde_dot"] = env["f_Q_tilde"] + paper.mv(env["g_Q_tilde"], ta)
    env["Phi_frobenius"] = np.linalg.norm(env["Phi"], axis=(1, 2))
    g = P["g"]
    env["f_phi"] = callables["f_phi"]
    env["dz"] = callables["dz"]
    env["Z1"] = lambda mu, v: callables["Z1"](mu, v, g)
    env["Z2"] = lambda mu, v: callables["Z2"](mu, v, g)
    env["M_gamma"] = lambda mu: callables["M_gamma"](mu, g)
    env["Lambda1"] = lambda mu, v: callables["Lambda1"](mu, v, g)
    env["Lambda2"] = lambda mu, v: callables["Lambda2"](mu, v, g)
    env = _definitions(env)
    env["h_beta"] = paper.h_beta_45(env["f_mu_d"], env["g_mu_d"], env["theta1"], env["v_tilde"], P)
    return env


def paper_env(cfg, smp):
    """The paper's own chain (7)-(56), in numpy, at the sampled states."""
    P = paper.paper_params(cfg.values, cfg.n)
    e = _inputs(cfg, smp, P)
    g = P["g"]
    e["p_tilde"], e["v_tilde"] = paper.errors_7_8(e["p"], e["v"], e["r"], e["r_d1"])
    e["mu_d"] = paper.mu_d_35(e["r_d2"], e["theta1"], e["p_tilde"], e["v_tilde"], P)
    e["u_t"] = paper.u_t_14(e["mu_d"], g)
    e["Q_d"] = paper.Q_d_15_16(e["mu_d"], g)
    e["c1"] = paper.c1_19(e["u_t"], e["mu_d"], g)
    e["Phi"] = paper.Phi_19(e["mu_d"], e["u_t"], e["c1"])
    e["R"] = paper.R_of_Q(e["Q"])
    e["Q_tilde"] = paper.Q_tilde_20(e["Q_d"], e["Q"])
    e["q_tilde"] = e["Q_tilde"][:, 1:]
    e["q_bar"] = paper.q_bar_40(e["Q_tilde"])
    e["mu"] = paper.mu_9(e["u_t"], e["R"], g)
    e["mu_tilde"] = paper.mu_tilde_10(e["mu"], e["mu_d"])
    e["f_v1"] = paper.f_v1_37(e["p_tilde"], e["v_tilde"], e["mu_tilde"], P)
    e["f_v2"] = paper.f_v2_38(e["p_tilde"], e["v_tilde"], e["mu_tilde"], e["theta1"], P)
    e["tau2"] = paper.tau2_50(e["v_tilde"], e["f_v1"], e["Phi"], e["q_tilde"], P)
    e["theta1_dot"], e["alpha1"] = paper.theta1_dot_51(e["theta1"], e["tau2"], P)
    e["h_beta1"] = paper.h_beta1_52(e["r_d3"], e["v_tilde"], e["p_tilde"], e["alpha1"], P)
    e["Omega_d"] = paper.Omega_d_56(e["Phi"], e["h_beta1"], e["u_t"], e["q_bar"], e["R"],
                                    e["v_tilde"], e["q_tilde"], P)
    e["f_phi"] = lambda u, v: paper.f_phi_73(u, v)
    e["Z1"] = lambda mu, v: paper.Z1_74(mu, v, g)
    e["Z2"] = lambda mu, v: paper.Z2_74(mu, v, g)
    return _definitions(e)


# --- rows ----------------------------------------------------------------------------------

def corr(row_id, name, variant):
    """The function of paper.py a variant evaluates: the corrected one, if the row has a
    correction and the variant is 'corrected'. Looked up at call time (tests patch paper)."""
    c = paper.CORRECTIONS.get(row_id)
    if variant == "corrected" and c is not None:
        return getattr(paper, c["function"])
    return getattr(paper, name)


def _lit(variant):
    return variant == "printed"


def _concat(*parts):
    return np.concatenate([np.reshape(p, (p.shape[0], -1)) for p in parts], axis=1)


def _pairs_phi(T):
    """Argument pairs (u, v) of f_phi used in the appendix, plus a random pair."""
    P = T["P"]
    PhiTq = paper.mv(P["Kv"] @ paper.T(T["Phi"]), T["q_tilde"])
    pairs = [(T["v_tilde"], T["f_v1"]), (T["p_tilde"], T["v_tilde"]),
             (T["v_tilde"], paper.mv(P["Kp"], paper.z_29(T["p_tilde"]))), (T["v_tilde"], PhiTq),
             (T["w1"], T["w2"])]
    return (np.concatenate([a for a, _ in pairs]), np.concatenate([b for _, b in pairs]))


def _args_phi30(T):
    return np.concatenate([T["v_tilde"], T["p_tilde"], T["w1"]])


def _pairs_Z(T):
    """Argument pairs (mu_d, v) of Z1, Z2: (mu_d, h_beta1), (mu_d, q~), (mu_d, random)."""
    mu = np.concatenate([T["mu_d"]] * 3)
    return mu, np.concatenate([T["h_beta1"], T["q_tilde"], T["w1"]])


def _Zparts(mu, v, g):
    u = paper.u_t_14(mu, g)
    c1 = paper.c1_19(u, mu, g)
    return u, c1


def _eta2_scale(key):
    """The magnitude of f_alpha, g_alpha before the cancellation inside eta2 (26):
    eta2 = s + (s^2 + delta_alpha^2)^(1/2), s = theta1_hat^T tau2, is for s << 0 the difference
    of two numbers of size |s|, so every double evaluation of (83)-(84) (derive's AD as well
    as the paper's formula) carries a relative rounding error of about eps kappa,
    kappa = (|s| + (s^2 + delta_alpha^2)^(1/2)) / eta2, up to ~4e5 at the sampled states.
    The relative error of these two rows is therefore measured against ||ref||_inf kappa
    (kappa >= 1): the size of the terms before they cancel, as for the identities of
    verify/paper/lyapunov.py. An erratum still shows at the many states where kappa ~ 1."""
    def scale(T, e):
        P = T["P"]
        s = paper.dot(T["theta1"], T["tau2"])
        root = np.sqrt(s * s + P["delta_alpha"] ** 2)
        kappa = (np.abs(s) + root) / (s + root)
        return kappa * np.abs(np.reshape(T[key], (s.shape[0], -1))).max(axis=1)
    return scale


def formula_rows():
    """The rows of the main text and the appendix, in chain order."""
    M = paper
    R = []
    add = R.append
    add(Row("12", "12", "mu_d = g z_hat - u_t R_d^T z_hat with u_t, Q_d of (14)-(16) (Lemma 1)",
            lambda e, v: M.mu_d_12(e["u_t"], e["Q_d"], e["g"]), lambda T, e: T["mu_d"],
            kind="identity"))
    add(Row("14-16", "14-16", "extraction u_t (14), q_d0 (15), q_d (16)",
            lambda e, v: _concat(M.u_t_14(e["mu_d"], e["g"]), M.Q_d_15_16(e["mu_d"], e["g"])),
            lambda T, e: _concat(T["u_t"], T["Q_d"]), kind="definition"))
    add(Row("17-19", "17-19", "Phi(mu_d) (19) is the derivative map: beta = Phi mu_d' (Lemma 2)",
            lambda e, v: M.Phi_19(e["mu_d"], e["u_t"], e["c1"]), lambda T, e: T["Phi_AD"]))
    add(Row("30", "30", "phi(u) = dz(u)/du, z of (29)",
            lambda e, v: M.phi_30(_args_phi30(e)), lambda T, e: T["dz"](_args_phi30(T)), pure=True))
    add(Row("32", "32", "v~' = mu~ + mu_d + theta1~ + theta1_hat + k_theta z(v~) - r''",
            lambda e, v: M.v_tilde_dot_32(e["mu_tilde"], e["mu_d"], e["theta1_tilde"], e["theta1"], e["v_tilde"],
                                      e["r_d2"], e["P"]),
            lambda T, e: T["v_tilde_dot"]))
    add(Row("33-34", "33-34", "theta1~' = -k_theta phi(v~) theta1~ + tau1 - theta1_hat', tau1 (34)",
            lambda e, v: M.theta1_tilde_dot_33(
                e["v_tilde"], e["theta1_tilde"],
                M.tau1_34(e["v_tilde"], e["mu"], e["theta1"], e["r_d2"], e["P"]), e["theta1_dot"], e["P"]),
            lambda T, e: T["theta1_tilde_dot"]))
    add(Row("35", "35", "virtual control mu_d",
            lambda e, v: M.mu_d_35(e["r_d2"], e["theta1"], e["p_tilde"], e["v_tilde"], e["P"]),
            lambda T, e: T["mu_d"], kind="definition"))
    add(Row("36", "36", "v~' = f_v1 + theta1~",
            lambda e, v: M.v_tilde_dot_36(e["f_v1"], e["theta1_tilde"]), lambda T, e: T["v_tilde_dot"]))
    add(Row("37", "37", "f_v1", lambda e, v: M.f_v1_37(e["p_tilde"], e["v_tilde"], e["mu_tilde"], e["P"]),
            lambda T, e: T["f_v1"], kind="definition"))
    add(Row("38", "38", "f_v2: v~' = f_v2 + theta_a",
            lambda e, v: M.f_v2_38(e["p_tilde"], e["v_tilde"], e["mu_tilde"], e["theta1"], e["P"]),
            lambda T, e: T["f_v2"]))
    add(Row("39-40", "39-40", "mu~ = 2 u_t R^T S(q_bar) q~, q_bar (40)",
            lambda e, v: M.mu_tilde_39(e["u_t"], e["R"], M.q_bar_40(e["Q_tilde"]), e["Q_tilde"][:, 1:]),
            lambda T, e: T["mu_tilde"], kind="identity"))
    add(Row("42", "42", "f_mu_d (mu_d' = f_mu_d + g_mu_d theta_a)",
            lambda e, v: M.f_mu_d_42(e["r_d3"], e["theta1"], e["theta1_dot"], e["p_tilde"], e["v_tilde"],
                                     e["f_v2"], e["P"], as_printed=_lit(v)),
            lambda T, e: T["f_mu_d"], out="f_mu_d"))
    add(Row("43", "43", "g_mu_d", lambda e, v: M.g_mu_d_43(e["v_tilde"], e["P"]),
            lambda T, e: T["g_mu_d"], out="g_mu_d"))
    add(Row("44-45", "44-45", "beta = Phi h_beta + Phi g_mu_d theta1~, h_beta (45)",
            lambda e, v: M.beta_44(e["Phi"], M.h_beta_45(e["f_mu_d"], e["g_mu_d"], e["theta1"],
                                                         e["v_tilde"], e["P"]),
                                   e["g_mu_d"], e["theta1_tilde"]),
            lambda T, e: T["beta"], out="beta"))
    add(Row("46-47", "46-47", "attitude error dynamics Q~'",
            lambda e, v: M.Q_tilde_dot_46_47(e["Q_tilde"], e["Omega"], e["beta"]),
            lambda T, e: T["Q_tilde_dot"]))
    add(Row("51", "51", "adaptation law theta1_hat'",
            lambda e, v: M.theta1_dot_51(e["theta1"], e["tau2"], e["P"])[0],
            lambda T, e: T["theta1_dot"], kind="definition"))
    add(Row("52-55", "52-55", "h_beta = h_beta1 (52) + h_beta2 (53), W1 (54), W2 (55)",
            lambda e, v: (M.h_beta1_52(e["r_d3"], e["v_tilde"], e["p_tilde"], e["alpha1"], e["P"])
                          + M.h_beta2_53(e["W1"], e["W2"], e["v_tilde"], e["q_tilde"])),
            lambda T, e: T["h_beta"], kind="identity"))
    add(Row("56", "56", "virtual control Omega_d",
            lambda e, v: M.Omega_d_56(e["Phi"], e["h_beta1"], e["u_t"], e["q_bar"], e["R"],
                                      e["v_tilde"], e["q_tilde"], e["P"]),
            lambda T, e: T["Omega_d"], kind="definition"))
    add(Row("60", "60", "||Phi(mu_d)||_F in closed form",
            lambda e, v: M.Phi_frobenius_60(e["u_t"], e["mu_d"][:, 2], e["g"]),
            lambda T, e: T["Phi_frobenius"], kind="identity"))
    # appendix
    add(Row("73", "73", "f_phi(u, v) = d(phi(u) v)/du",
            lambda e, v: M.f_phi_73(*_pairs_phi(e)),
            lambda T, e: T["f_phi"](*_pairs_phi(T)), pure=True))

    def zrow(idx, what, printed, ad):
        def compute(e, v):
            mu, w = _pairs_Z(e)
            u, c1 = _Zparts(mu, w, e["g"])
            return printed(mu, w, u, c1, e["g"])

        def ref(T, e):
            mu, w = _pairs_Z(T)
            return ad(T, mu, w)
        add(Row(idx, "74", what, compute, ref, pure=True))

    zrow("74.M_gamma", "M_gamma = d gamma_Phi / d mu_d (before (74))",
         lambda mu, w, u, c1, g: M.M_gamma_74(mu, u, c1, g),
         lambda T, mu, w: T["M_gamma"](mu).reshape(mu.shape[0], 3))
    zrow("74.Lambda1", "Lambda1 = d(Psi v)/d mu_d, M1 (before (74))",
         lambda mu, w, u, c1, g: M.Lambda1_74(mu, u, c1, w, g),
         lambda T, mu, w: T["Lambda1"](mu, w))
    zrow("74.Z1", "Z1(mu_d, v) = d(Phi v)/d mu_d (before (74))",
         lambda mu, w, u, c1, g: M.Z1_74(mu, w, g), lambda T, mu, w: T["Z1"](mu, w))
    zrow("74.Lambda2", "Lambda2 = d(Psi^T v)/d mu_d, M2",
         lambda mu, w, u, c1, g: M.Lambda2_74(mu, u, c1, w, g),
         lambda T, mu, w: T["Lambda2"](mu, w))
    zrow("74.Z2", "Z2(mu_d, v) = d(Phi^T v)/d mu_d",
         lambda mu, w, u, c1, g: M.Z2_74(mu, w, g), lambda T, mu, w: T["Z2"](mu, w))
    add(Row("75", "75", "f_q~ (q~' = f_q~ + g_q~ theta_a)",
            lambda e, v: M.f_q_tilde_75(e["Q_tilde"], e["Omega"], e["Phi"], e["f_mu_d"]),
            lambda T, e: T["f_q_tilde"], out="f_q_tilde"))
    add(Row("76", "76", "g_q~",
            lambda e, v: M.g_q_tilde_76(e["Q_tilde"], e["Phi"], e["g_mu_d"]),
            lambda T, e: T["g_q_tilde"], out="g_q_tilde"))
    add(Row("77", "77", "f_mu~ (mu~' = f_mu~ + g_mu~ theta_a)",
            lambda e, v: M.f_mu_tilde_77(e["u_t"], e["R"], e["mu_d"], e["f_mu_d"], e["Omega"],
                                         e["g"]),
            lambda T, e: T["f_mu_tilde"], out="f_mu_tilde"))
    add(Row("78", "78", "g_mu~",
            lambda e, v: M.g_mu_tilde_78(e["u_t"], e["R"], e["mu_d"], e["g_mu_d"], e["g"]),
            lambda T, e: T["g_mu_tilde"], out="g_mu_tilde"))
    add(Row("79", "79", "f_{f_v1} (f_v1' = f_{f_v1} + g_{f_v1} theta_a)",
            lambda e, v: M.f_f_v1_79(e["p_tilde"], e["v_tilde"], e["f_v2"], e["f_mu_tilde"], e["P"]),
            lambda T, e: T["f_f_v1"], out="f_f_v1"))
    add(Row("80", "80", "g_{f_v1}", lambda e, v: M.g_f_v1_80(e["v_tilde"], e["g_mu_tilde"], e["P"]),
            lambda T, e: T["g_f_v1"], out="g_f_v1"))
    add(Row("81", "81", "f_tau2 (tau2' = f_tau2 + g_tau2 theta_a)",
            lambda e, v: corr("81", "f_tau2_81", v)(
                e["v_tilde"], e["p_tilde"], e["f_v1"], e["f_v2"], e["f_mu_tilde"], e["mu_d"], e["q_tilde"],
                e["Phi"], e["f_mu_d"], e["f_q_tilde"], e["P"], e["f_phi"], e["Z2"]),
            lambda T, e: T["f_tau2"], out="f_tau2"))
    add(Row("82", "82", "g_tau2",
            lambda e, v: corr("82", "g_tau2_82", v)(
                e["v_tilde"], e["f_v1"], e["g_mu_tilde"], e["mu_d"], e["q_tilde"], e["Phi"], e["g_mu_d"],
                e["g_q_tilde"], e["P"], e["f_phi"], e["Z2"]),
            lambda T, e: T["g_tau2"], out="g_tau2"))
    add(Row("85", "85", "eta1' of the projection of theta1_hat",
            lambda e, v: M.eta1_dot_85(e["theta1"], e["theta1_dot"], e["P"], as_printed=_lit(v)),
            lambda T, e: T["eta1_dot"], out="eta1_dot"))
    add(Row("83", "83", "f_alpha (alpha' = f_alpha + g_alpha theta_a)",
            lambda e, v: corr("83", "f_alpha_83", v)(e["theta1"], e["tau2"], e["theta1_dot"],
                                                    e["f_tau2"], e["eta1_dot"], e["P"]),
            lambda T, e: T["f_alpha1"], out="f_alpha", scale=_eta2_scale("f_alpha1")))
    add(Row("84", "84", "g_alpha",
            lambda e, v: corr("84", "g_alpha_84", v)(e["theta1"], e["tau2"], e["g_tau2"], e["P"]),
            lambda T, e: T["g_alpha1"], out="g_alpha", scale=_eta2_scale("g_alpha1")))
    add(Row("86", "86", "f_q_bar (q_bar' = f_q_bar + g_q_bar theta_a)",
            lambda e, v: M.f_q_bar_86(e["Q_tilde"], e["f_q_tilde"], e["Phi"], e["f_mu_d"], e["Omega"]),
            lambda T, e: T["f_q_bar"], out="f_qbar"))
    add(Row("87", "87", "g_q_bar",
            lambda e, v: M.g_q_bar_87(e["Q_tilde"], e["g_q_tilde"], e["Phi"], e["g_mu_d"],
                                      as_printed=_lit(v)),
            lambda T, e: T["g_q_bar"], out="g_qbar"))
    add(Row("88", "88", "f_hbeta1 (h_beta1' = f_hbeta1 + g_hbeta1 theta_a)",
            lambda e, v: corr("88", "f_h_beta1_88", v)(e["r_d4"], e["v_tilde"], e["p_tilde"], e["f_v2"],
                                                      e["f_alpha"], e["P"], e["f_phi"]),
            lambda T, e: T["f_h_beta1"], out="f_hb1"))
    add(Row("89", "89", "g_hbeta1",
            lambda e, v: corr("89", "g_h_beta1_89", v)(e["v_tilde"], e["p_tilde"], e["g_alpha"], e["P"],
                                                      e["f_phi"]),
            lambda T, e: T["g_h_beta1"], out="g_hb1"))
    add(Row("90", "90", "f_Omega_d of (65)",
            lambda e, v: corr("90", "f_Omega_d_90", v)(
                e["mu_d"], e["h_beta1"], e["f_mu_d"], e["Phi"], e["f_hb1"], e["f_q_tilde"], e["u_t"],
                e["q_bar"], e["R"], e["v_tilde"], e["Omega"], e["f_qbar"], e["f_v2"], e["P"], e["Z1"]),
            lambda T, e: T["f_Od"], out="f_Od"))
    add(Row("91", "91", "g_Omega_d of (65)",
            lambda e, v: corr("91", "g_Omega_d_91", v)(
                e["mu_d"], e["h_beta1"], e["g_mu_d"], e["Phi"], e["g_hb1"], e["g_q_tilde"], e["u_t"],
                e["q_bar"], e["R"], e["v_tilde"], e["g_qbar"], e["P"], e["Z1"]),
            lambda T, e: T["g_Od"], out="g_Od"))
    return R


def all_rows():
    return formula_rows() + lyapunov.rows()


# --- evaluation ----------------------------------------------------------------------------

def rel_err(y, ref, scale=None):
    """Per state: ||y - ref||_inf / ||ref||_inf (or / scale, the magnitude of the terms of an
    identity); 0/0 = 0, x/0 = inf, NaN = inf."""
    y = np.asarray(y, dtype=float)
    ref = np.asarray(ref, dtype=float)
    N = ref.shape[0]
    d = np.abs(np.reshape(y - ref, (N, -1))).max(axis=1)
    s = np.abs(np.reshape(ref, (N, -1))).max(axis=1) if scale is None else np.asarray(scale)
    with np.errstate(divide="ignore", invalid="ignore"):
        e = np.where(s > 0, d / np.where(s > 0, s, 1.0), np.where(d == 0, 0.0, np.inf))
    return np.where(np.isnan(e), np.inf, e)


def violation(lhs, rhs, scale):
    """Inequality lhs <= rhs: the relative amount by which it fails (0 where it holds)."""
    with np.errstate(divide="ignore", invalid="ignore"):
        v = np.maximum(lhs - rhs, 0.0) / np.where(scale > 0, scale, 1.0)
    return np.where(np.isnan(v), np.inf, v)


def _margin(row, T):
    """An inequality's smallest relative slack min (rhs - lhs) / (|lhs| + |rhs|) (< 0: fails)."""
    lhs, rhs, scale = row.compute(T, T, "read")
    return float(np.min((rhs - lhs) / np.where(scale > 0, scale, 1.0)))


def _row_error(row, T, env, variant):
    if row.kind == "inequality":
        lhs, rhs, scale = row.compute(T, env, variant)
        return violation(lhs, rhs, scale)
    y = row.compute(env, variant)
    ref = row.ref(T, env)
    scale = row.scale(T, env) if row.scale else None
    return rel_err(y, ref, scale)


def _chain(rows, T, P_env, variant_of):
    """Run the rows in order on the paper's chain; outputs feed the rows downstream. A row
    whose variant is 'exact' feeds the AD value instead of its own (used to attribute an
    inherited error to one erratum when another erratum has no correction)."""
    env = dict(P_env)
    errs = {}
    for row in rows:
        v = variant_of(row)
        if row.pure:
            errs[row.id] = _row_error(row, T, T, "read" if v == "exact" else v)
            continue
        if row.kind == "inequality":
            errs[row.id] = _row_error(row, T, env, "read" if v == "exact" else v)
            continue
        ref = row.ref(T, env)
        y = ref if v == "exact" else row.compute(env, v)
        scale = row.scale(T, env) if row.scale else None
        errs[row.id] = rel_err(y, ref, scale)
        if row.out:
            env[row.out] = y
    return errs


def run(points=DEFAULT_POINTS, seed=2011, configs=None, proofs=True):
    """The whole audit. Returns a dict: rows (the table: one result dict per row), configs,
    summary (verdict counts), failed (ids of the rows that do not pass)."""
    if not isinstance(points, int) or isinstance(points, bool) or points < 1:
        raise ValueError(f"points must be a positive integer, got {points!r}")
    rows = all_rows()
    configs = configs or audit_configs()
    per, envs, meta = {}, {}, []
    # pass 1: every row with AD-correct inputs -> which rows are errata
    for k, (label, cfg) in enumerate(configs):
        smp = sample(cfg, points, seed + 101 * k)
        T, Pe = truth_env(cfg, smp), paper_env(cfg, smp)
        active = [r for r in rows if r.where is None or r.where(cfg)]
        envs[label] = (T, Pe, active)
        d1 = cfg.values["delta_a"] + cfg.values["k_theta"]
        per[label] = {"inactive": np.linalg.norm(smp["E"][:, 0:3], axis=1) <= d1}
        per[label].update({"iso_" + v: {r.id: _row_error(r, T, T, v) for r in active}
                           for v in VARIANTS})
        per[label]["margin"] = {r.id: _margin(r, T) for r in active if r.kind == "inequality"}
        meta.append({"label": label, "points": points,
                     "active_theta1": int(np.sum(np.linalg.norm(smp["E"][:, 0:3], axis=1) > d1)),
                     **{key: cfg.values[key] for key in ("k1", "kv", "k_theta", "gamma_q",
                                                         "gamma_theta1")}})
    errata = [r.id for r in rows if _worst(per, "iso_read", r.id)[0] > TOL]
    corrected = {r.id for r in rows if r.correction is not None}
    # pass 2: the paper's chain, printed / read / corrected, and once per erratum E with every
    # other erratum corrected (or, if it has no correction, fed its exact value)
    for label, (T, Pe, active) in envs.items():
        for v in VARIANTS:
            per[label]["chain_" + v] = _chain(active, T, Pe, lambda r, v=v: v)
        for E in errata:
            def variant_of(r, E=E):
                if r.id == E:
                    return "read"
                if r.id in errata and r.id not in corrected:
                    return "exact"
                return "corrected"
            per[label]["only_" + E] = _chain(active, T, Pe, variant_of)
    results = [_classify(row, per, errata) for row in rows]
    _check_root_causes(results, rows, configs[0][1], min(points, 300), seed)
    if proofs:
        from vtolgen.verify.paper import proofs as proofs_mod
        results += proofs_mod.results()
    summary = {}
    for r in results:
        summary[r["verdict"]] = summary.get(r["verdict"], 0) + 1
    failed = [r["id"] for r in results if r["status"] != "pass"]
    return {"rows": results, "configs": meta, "summary": summary, "failed": failed,
            "tol": TOL, "points_per_config": points, "seed": seed}


def _worst(per, mode, row_id):
    w, where = 0.0, None
    n = 0
    for label, res in per.items():
        e = res[mode].get(row_id)
        if e is None:
            continue
        n += e.size
        k = int(np.argmax(e))
        if e[k] > w or where is None:
            w, where = float(e[k]), (label, k)
    return w, where, n


def _check_root_causes(results, rows, cfg0, points, seed):
    """An erratum's root cause may name parameter values at which the slip is invisible
    (paper.CORRECTIONS[id]['vanishes_when']): re-run that row, with exact inputs, on the first
    configuration changed accordingly, and record whether the printed formula then agrees."""
    by_id = {r.id: r for r in rows}
    for res in results:
        c = by_id[res["id"]].correction
        if res["verdict"] != "erratum" or not c or not c.get("vanishes_when"):
            continue
        res["vanishes_when"] = []
        for change in c["vanishes_when"]:
            cfg = cfg0.replace(**change)
            smp = sample(cfg, points, seed + 9973)
            T = truth_env(cfg, smp)
            e = float(np.max(_row_error(by_id[res["id"]], T, T, "read")))
            res["vanishes_when"].append({"change": change, "max_rel_err": e,
                                         "agrees": bool(e <= TOL)})
            if e > TOL:
                res["status"] = "fail"   # the stated root cause is not borne out


def _worst_inactive(per, row_id):
    """Worst chained (read) error over the states where the projection of theta1_hat is
    inactive (eta1 = 0); None for rows not evaluated once per state."""
    w = None
    for res in per.values():
        e = res["chain_read"].get(row_id)
        m = res["inactive"]
        if e is None or e.shape != m.shape:
            return None
        w = max(w or 0.0, float(np.max(e[m], initial=0.0)))
    return w


def _classify(row, per, errata):
    err = {m: _worst(per, m, row.id) for m in
           ["iso_printed", "iso_read", "iso_corrected", "chain_printed", "chain_read",
            "chain_corrected"] + ["only_" + E for E in errata]}
    g = lambda m: err[m][0]
    n_checked = err["iso_read"][2]
    kinds = {k for k, _ in row.readings}
    inherits = [E for E in errata if E != row.id and g("only_" + E) > TOL]
    if n_checked == 0:
        verdict = "unchecked"
    elif g("iso_read") > TOL:
        verdict = "erratum"
    elif g("chain_read") > TOL:
        verdict = "inherited"
    elif "forced" in kinds or ("choice" in kinds and g("iso_printed") > TOL):
        verdict = "reading"
    else:
        verdict = "ok"
    corrected = g("chain_corrected")
    decisive = {"erratum": "iso_read", "inherited": "chain_read"}.get(verdict, "chain_corrected")
    if verdict == "erratum" and row.correction is None:
        status = "fail"          # wrong, and no correction known
    elif verdict == "unchecked":
        status = "fail"
    elif row.correction is not None and verdict != "erratum":
        status = "fail"          # a correction for a formula the audit finds right
    else:
        status = "pass" if corrected <= TOL and g("iso_corrected") <= TOL else "fail"
    origins = paper.ORIGINS.get(row.id, [])
    readings = [{"kind": k, "reading": t, "origin": o[0], "why": o[1]}
                for (k, t), o in zip(row.readings, origins)]
    reading = "; ".join(f"[{r['kind']}, {r['origin']}] {r['reading']}" for r in readings) or None
    # the origin of the row's verdict: of the readings that change a number (forced, choice)
    deciding = sorted({r["origin"] for r in readings if r["kind"] != "note"})
    c = row.correction
    return {
        "id": row.id, "eq": row.eq, "name": row.name, "kind": row.kind, "verdict": verdict,
        "status": status,
        "max_rel_err": g("chain_printed"),
        "max_rel_err_corrected": corrected,
        "max_rel_err_read": g("chain_read"),
        "max_rel_err_read_inactive": _worst_inactive(per, row.id),
        "isolated": {"printed": g("iso_printed"), "read": g("iso_read"),
                     "corrected": g("iso_corrected")},
        "worst_at": {"config": err[decisive][1][0], "state": err[decisive][1][1]}
        if err[decisive][1] else None,
        "states": n_checked,
        "reading": reading,
        "readings": readings,
        "origin": ", ".join(deciding) or None,
        "correction": (f"{c['function']}: {c['wrong']}" if c else None),
        "inherits_from": inherits if verdict == "inherited" else [],
        "margin": min((res["margin"][row.id] for res in per.values() if row.id in res.get("margin", {})),
                      default=None),
    }
