"""The sufficient conditions of Theorem 1, evaluated with margins.

Section V of the paper scatters the conditions under which Theorem 1 holds:
  Assumption 1  ||r''|| <= delta_r, z_hat^T r'' < delta_rz < g           ([bounds])
  Assumption 2  ||theta_a|| = ||F_d|| / m < delta_a < g,
                ||theta_b|| = eps_M ||F_d|| < delta_b                      ([plant] vs [projection])
  (58)          mu_d_bar  = delta_r + delta_a + ||K_p|| + k_v + 2 k_theta + eps_alpha_1
  (59)          mu_d3_bar = k_1 ||z_hat^T Gamma_v^-1|| + k_v + 2 k_theta + delta_a + delta_rz
                            + eps_alpha_1 < g,   delta_mud = g - mu_d3_bar > 0
  thrust        delta_mud <= u_t <= u_t_bar = g + mu_d_bar
  (60)          ||Phi(mu_d)||_F <= sqrt(2) / delta_mud
  (62)          Delta_v = k_v Gamma_v - (gamma_q k_v^2 eps_q / delta_mud^2) I > 0
  (63)          Delta_q = K_q - (2 sqrt(2) k_v u_t_bar / delta_mud
                          + 2 gamma_theta1 gamma_q ||K_v|| / delta_mud^2 + k_v^2 / (2 eps_q)) I > 0
plus the sign and symmetry requirements on the gains stated with (28), (35), (48), (56), (66), (68).

Every row has a kind:
  condition  a hypothesis of Theorem 1 (the theorem needs it);
  lemma      a bound the proof derives from the conditions; computed here over the admissible
             set (every state, estimate inside its projection ball, reference inside the bounds)
             by numerical optimization, to check the paper's bound, not assumed;
  limit      a vehicle limit the user gave (thrust);
  info       reported, not required by the theorem (mu_d_bar < g: a project requirement; only
             (59) is needed for (13)).
eps_q is free in (61)-(63): Delta_v's margin falls and Delta_q's rises with eps_q, so the tool
picks the eps_q where the two relative margins lambda_min(Delta_v) / lambda_min(k_v Gamma_v)
and lambda_min(Delta_q) / lambda_min(K_q) are equal, which maximizes the smaller one, and
reports it with the interval of eps_q for which both hold (empty: (62)-(63) cannot hold).
Norms of matrices are spectral (induced 2-norms); ||.|| of a vector is Euclidean.
The paper has one projection margin epsilon_alpha; this project has one per estimate
(eps_alpha[0..2], derive/params.py projection_margins). Each place uses the margin the proof
uses there: (58), (59) and everything after them bound mu_d of (35), which holds theta1_hat,
so they use eps_alpha_1 = eps_alpha[0], the margin of theta1_hat's ball (51) (delta_a + k_theta
+ eps_alpha_1); the margins of theta2_hat (69) and theta3_hat (70) enter no condition of
Theorem 1 (only their signs, (24)). With one margin for all three it is the paper's (58)-(59).
"""
import functools
import math
from dataclasses import asdict, dataclass

import casadi as ca
import numpy as np

from vtolgen.derive import chain
from vtolgen.derive.so3 import Z_HAT

SYM_RTOL = 1e-12  # a matrix is symmetric when ||M - M^T|| <= SYM_RTOL ||M|| (TOML round-off)


@dataclass
class Condition:
    key: str           # stable identifier, e.g. "59"
    eq: str            # where in the paper
    label: str         # what is compared
    value: float
    relation: str      # "<", "<=", ">", ">="
    bound: float
    margin: float      # > 0 (or >= 0 for <=, >=) when it holds, in the units of value
    rel_margin: float  # margin / a scale named in `note` (dimensionless)
    passed: bool
    kind: str          # condition | lemma | limit | info
    note: str = ""

    def as_dict(self):
        return {k: (None if isinstance(v, float) and not math.isfinite(v) else v)
                for k, v in asdict(self).items()}


# A lemma row compares a function value at an exactly admissible point with an analytic bound
# that it can reach (the sups are attained on the boundary): they may differ by rounding only,
# ~1e-16 relative per operation over a few dozen operations; 1e-12 relative covers that.
LEMMA_RTOL = 1e-12


def _row(key, eq, label, value, relation, bound, kind, scale=None, note=""):
    value, bound = float(value), float(bound)
    if relation in ("<", "<="):
        margin = bound - value
    else:
        margin = value - bound
    allowance = LEMMA_RTOL * abs(bound) if kind == "lemma" else 0.0
    if not (math.isfinite(value) and math.isfinite(bound)):
        passed = False
    elif relation in ("<", ">"):
        passed = margin > 0
    else:
        passed = margin >= -allowance
    scale = abs(bound) if scale is None else abs(scale)
    rel = margin / scale if scale > 0 and math.isfinite(margin) else (
        math.copysign(math.inf, margin) if margin else 0.0)
    return Condition(key, eq, label, value, relation, bound, margin, rel, bool(passed), kind,
                     note)


# --- the paper's bounds, as functions of the config ----------------------------------------

def sym_part(M):
    M = np.asarray(M, dtype=float)
    return 0.5 * (M + M.T)


def is_symmetric(M):
    M = np.asarray(M, dtype=float)
    return np.linalg.norm(M - M.T) <= SYM_RTOL * max(np.linalg.norm(M), 1e-300)


def lam_min(M):
    return float(np.min(np.linalg.eigvalsh(sym_part(M))))


def K_p_35(v):
    """(35): K_p = k_1 Gamma_v^-1."""
    return v["k1"] * np.linalg.inv(np.asarray(v["Gamma_v"], dtype=float))


def K_v_35(v):
    """(35): K_v = (k_v + k_theta) I, as its scalar."""
    return v["kv"] + v["k_theta"]


def rho_theta1(v):
    """Radius the projection of (51) keeps theta1_hat in: delta_a + k_theta + eps_alpha_1."""
    return v["delta_a"] + v["k_theta"] + eps_alpha_1(v)


def eps_alpha_1(v):
    """The margin of theta1_hat's projection (51), eps_alpha[0]: the epsilon_alpha of (58)-(59)."""
    return float(np.asarray(v["eps_alpha"], dtype=float).reshape(-1)[0])


def mu_d_bar_58(cfg):
    """(58): mu_d_bar = delta_r + delta_a + ||K_p|| + k_v + 2 k_theta + eps_alpha_1."""
    v = cfg.values
    return (cfg.bounds["delta_r"] + v["delta_a"] + np.linalg.norm(K_p_35(v), 2) + v["kv"]
            + 2 * v["k_theta"] + eps_alpha_1(v))


def mu_d3_bar_59(cfg):
    """(59): mu_d3_bar = k_1 ||z^T Gamma_v^-1|| + k_v + 2 k_theta + delta_a + delta_rz
    + eps_alpha_1."""
    v = cfg.values
    zG = np.linalg.norm(np.linalg.inv(np.asarray(v["Gamma_v"], dtype=float))[2, :])
    return (v["k1"] * zG + v["kv"] + 2 * v["k_theta"] + v["delta_a"] + cfg.bounds["delta_rz"]
            + eps_alpha_1(v))


def delta_mud(cfg):
    """delta_mud = g - mu_d3_bar (after (59))."""
    return cfg.values["gravity"] - mu_d3_bar_59(cfg)


def u_t_bar(cfg):
    """u_t_bar = g + mu_d_bar (after (59))."""
    return cfg.values["gravity"] + mu_d_bar_58(cfg)


def Phi_F_60(u_t, mu_d3, g):
    """(60): ||Phi(mu_d)||_F = (2 / (u_t (u_t + |mu_d3 - g|)) + 1 / u_t^2)^(1/2)."""
    return math.sqrt(2.0 / (u_t * (u_t + abs(mu_d3 - g))) + 1.0 / u_t**2)


def _Delta_coeffs(cfg):
    """Delta_v = k_v Gamma_v - b eps_q I, Delta_q = K_q - (c0 + d / eps_q) I: (b, c0, d)."""
    v = cfg.values
    dm = delta_mud(cfg)
    b = v["gamma_q"] * v["kv"] ** 2 / dm**2
    c0 = (2 * math.sqrt(2) * v["kv"] * u_t_bar(cfg) / dm
          + 2 * v["gamma_theta1"] * v["gamma_q"] * K_v_35(v) / dm**2)
    d = v["kv"] ** 2 / 2
    return b, c0, d


def Delta_v_62(cfg, eps_q):
    """(62): Delta_v = k_v Gamma_v - (gamma_q k_v^2 eps_q / delta_mud^2) I."""
    b, _, _ = _Delta_coeffs(cfg)
    return cfg.values["kv"] * np.asarray(cfg.values["Gamma_v"], dtype=float) - b * eps_q * np.eye(3)


def Delta_q_63(cfg, eps_q):
    """(63): Delta_q = K_q - (2 sqrt2 k_v u_t_bar / delta_mud + 2 g_th1 g_q ||K_v|| / delta_mud^2
    + k_v^2 / (2 eps_q)) I."""
    _, c0, d = _Delta_coeffs(cfg)
    return np.asarray(cfg.values["K_q"], dtype=float) - (c0 + d / eps_q) * np.eye(3)


def eps_q_choice(cfg):
    """eps_q maximizing min(lam_min(Delta_v) / lam_min(k_v Gamma_v), lam_min(Delta_q) / lam_min(K_q)),
    and the open interval of eps_q where both Delta_v > 0 and Delta_q > 0 (None if empty).

    With a = k_v lam_min(Gamma_v), k = lam_min(K_q) and the coefficients of _Delta_coeffs, the
    two relative margins are 1 - (b/a) eps (falling) and 1 - c0/k - (d/k)/eps (rising), so the
    maximin is where they cross: the positive root of (b/a) eps^2 - (c0/k) eps - d/k = 0."""
    v = cfg.values
    b, c0, d = _Delta_coeffs(cfg)
    a = v["kv"] * lam_min(v["Gamma_v"])
    k = lam_min(v["K_q"])
    if not (a > 0 and k > 0 and b > 0 and d > 0):
        return None, None
    B, Cc, D = b / a, c0 / k, d / k
    eps = (Cc + math.sqrt(Cc * Cc + 4 * B * D)) / (2 * B)
    lo = d / (k - c0) if k > c0 else math.inf   # Delta_q > 0  <=>  eps > d / (k - c0)
    hi = a / b                                   # Delta_v > 0  <=>  eps < a / b
    return eps, ((lo, hi) if lo < hi else None)


# --- extremes over the admissible set, by numerical optimization ----------------------------

def _admissible_nlp():
    """The admissible set of mu_d (35): mu_d = r'' - theta1_hat - K_p z(p~) - K_v z(v~) with
    ||r''|| <= delta_r, z^T r'' <= delta_rz (Assumption 1), ||theta1_hat|| <= delta_a + k_theta +
    eps_alpha_1 (projection of (51)), ||z(p~)||, ||z(v~)|| <= 1 (29), all independent: 12 variables.
    Returns (variables, parameters, mu_d, u_t, ||Phi||_F^2, constraints)."""
    w = ca.SX.sym("w", 12)
    r2, th, e, zv = w[0:3], w[3:6], w[6:9], w[9:12]
    p = ca.SX.sym("p", 14)  # K_p (9, column-major), K_v, rho1, delta_r, delta_rz, g
    Kp = ca.reshape(p[0:9], 3, 3)
    Kv, rho1, dr, drz, g = p[9], p[10], p[11], p[12], p[13]
    mu_d = r2 - th - Kp @ e - Kv * zv
    u_t = chain.thrust_14(mu_d, g)
    c1 = chain.c1_19(u_t, mu_d, g)
    Phi = chain.Phi_19(mu_d, u_t, c1)
    phi_sq = ca.sumsqr(Phi)
    cons = ca.vertcat(ca.sumsqr(r2) - dr**2, r2[2] - drz, ca.sumsqr(th) - rho1**2,
                      ca.sumsqr(e) - 1, ca.sumsqr(zv) - 1)
    return w, p, mu_d, u_t, phi_sq, cons


@functools.lru_cache(maxsize=1)
def _solvers():
    w, p, mu_d, u_t, phi_sq, cons = _admissible_nlp()
    objectives = {
        "sup_mu_d": -ca.sumsqr(mu_d),
        "sup_mu_d3": -mu_d[2],
        "inf_u_t": ca.sumsqr(p[13] * Z_HAT - mu_d),
        "sup_u_t": -ca.sumsqr(p[13] * Z_HAT - mu_d),
        "sup_Phi_F": -phi_sq,
    }
    # iterates may leave the set where c_1 > 0 (NaN there): ipopt backtracks, quietly
    opts = {"ipopt.print_level": 0, "print_time": False, "ipopt.sb": "yes",
            "show_eval_warnings": False,
            "ipopt.tol": 1e-12, "ipopt.max_iter": 500}
    solvers = {k: ca.nlpsol(k, "ipopt", {"x": w, "p": p, "f": f, "g": cons}, opts)
               for k, f in objectives.items()}
    evals = ca.Function("evals", [w, p], [mu_d, u_t, ca.sqrt(phi_sq)])
    return solvers, evals


def _starts(rng, n):
    """Deterministic start points: every block aligned with +-z, +-x, and random ones."""
    out = []
    for d in ([0, 0, 1], [0, 0, -1], [1, 0, 0], [0.6, 0.8, 0.3]):
        d = np.asarray(d, dtype=float) / np.linalg.norm(d)
        out.append(np.concatenate([0.5 * d, -0.5 * d, -0.5 * d, -0.5 * d]))
    while len(out) < n:
        out.append(rng.uniform(-0.5, 0.5, 12))
    return out


def _project_admissible(w, par, far=1e-6):
    """Pull an optimizer's end point exactly into the admissible set (ipopt satisfies the
    constraints only to its tolerance, and the extremes sit on the boundary): each block scaled
    radially into its ball, z^T r'' clipped to delta_rz. None if it was more than `far`
    (relative) outside, i.e. the solve failed."""
    rho1, dr, drz = par[10], par[11], par[12]
    w = w.copy()
    worst = 0.0
    for sl, radius in ((slice(0, 3), dr), (slice(3, 6), rho1), (slice(6, 9), 1.0),
                       (slice(9, 12), 1.0)):
        nrm = np.linalg.norm(w[sl])
        if nrm > radius:
            worst = max(worst, (nrm - radius) / max(radius, 1e-300))
            w[sl] *= radius / nrm
    if w[2] > drz:
        worst = max(worst, (w[2] - drz) / max(dr, 1e-300))
        w[2] = drz
        nrm = np.linalg.norm(w[0:3])
        if nrm > dr:  # only when delta_rz < 0: move horizontally back into the ball
            h = math.sqrt(max(dr * dr - drz * drz, 0.0))
            nh = np.linalg.norm(w[0:2])
            w[0:2] *= (h / nh) if nh > 0 else 0.0
    return w if worst <= far else None


def admissible_extremes(cfg, starts=8):
    """Numerical sup ||mu_d||, sup mu_d3, inf u_t, sup u_t, sup ||Phi||_F over the admissible set
    (ipopt, multi-start: a local optimizer, so each sup is a lower estimate of the true one and
    each inf an upper estimate; the analytic bounds must still dominate them).
    sup ||Phi||_F is inf when the set reaches the singularity (13) (mu_d3 >= g possible)."""
    v = cfg.values
    Kp = K_p_35(v)
    par = np.concatenate([Kp.T.reshape(-1), [K_v_35(v), rho_theta1(v), cfg.bounds["delta_r"],
                                             cfg.bounds["delta_rz"], v["gravity"]]])
    solvers, evals = _solvers()
    rng = np.random.default_rng(0)
    x0s = _starts(rng, starts)
    out = {}
    for key, solver in solvers.items():
        if key == "sup_Phi_F" and not mu_d3_bar_59(cfg) < v["gravity"]:
            out[key] = math.inf
            continue
        best = None
        for x0 in x0s:
            sol = solver(x0=x0, p=par, lbg=-np.inf, ubg=0.0)
            wopt = _project_admissible(np.asarray(sol["x"]).reshape(-1), par)
            if wopt is None:  # the optimizer ended far outside the set: not a point of it
                continue
            mu, ut, phf = (np.asarray(a).reshape(-1) for a in evals(wopt, par))
            val = {"sup_mu_d": np.linalg.norm(mu), "sup_mu_d3": mu[2], "inf_u_t": ut[0],
                   "sup_u_t": ut[0], "sup_Phi_F": phf[0]}[key]
            if best is None or (val < best if key.startswith("inf") else val > best):
                best = float(val)
        out[key] = best if best is not None else math.nan
    return out


# --- the table -------------------------------------------------------------------------------

def evaluate(cfg, max_thrust=None, extremes=True):
    """All rows for one config (list of Condition) and the chosen eps_q (dict).

    max_thrust: the vehicle's thrust limit in N (adds the row m u_t_bar <= max_thrust).
    extremes: compute the lemma rows by optimization (about a second); False skips them."""
    v, bnd, plant = cfg.values, cfg.bounds, cfg.plant
    g, m = v["gravity"], v["mass"]
    rows = []
    # gains and vehicle: signs and symmetry
    for key, eq, label in [("mass", "(4)", "m > 0"), ("gravity", "(4)", "g > 0"),
                           ("k1", "(35)", "k_1 > 0"), ("kv", "(35)", "k_v > 0"),
                           ("k_theta", "(28)", "k_theta > 0"), ("gamma_q", "(48)", "gamma_q > 0"),
                           ("gamma_theta1", "(48)", "gamma_theta1 > 0"),
                           ("gamma_theta2", "(66)", "gamma_theta2 > 0"),
                           ("gamma_theta3", "(66)", "gamma_theta3 > 0"),
                           ("delta_alpha", "(26)", "delta_alpha > 0")]:
        rows.append(_row(f"sign.{key}", eq, label, v[key], ">", 0.0, "condition",
                         scale=v[key] if v[key] else 1.0))
    # the projection margins (24), one per estimate (theta1_hat, theta2_hat: m/s^2;
    # theta3_hat: N m): a row for each, named as the runtime reports them
    for i, e in enumerate(np.asarray(v["eps_alpha"], dtype=float).reshape(-1)):
        rows.append(_row(f"sign.eps_alpha[{i}]", "(24)", f"eps_alpha[{i}] > 0 (theta{i + 1}_hat)",
                         float(e), ">", 0.0, "condition", scale=float(e) if e else 1.0))
    for key, eq, label in [("inertia", "(6)", "I_b = I_b^T > 0"),
                           ("Gamma_v", "(35)", "Gamma_v = Gamma_v^T > 0"),
                           ("K_q", "(56)", "K_q = K_q^T > 0"),
                           ("K_w", "(68)", "K_w = K_w^T > 0")]:
        M = np.asarray(v[key], dtype=float)
        lm = lam_min(M)
        r = _row(f"spd.{key}", eq, f"lambda_min({label.split(' =')[0]})", lm, ">", 0.0,
                 "condition", scale=np.linalg.norm(M, 2) or 1.0,
                 note=label + ("" if is_symmetric(M) else "; NOT SYMMETRIC"))
        if not is_symmetric(M):
            r.passed = False
        rows.append(r)
    # Assumption 1
    rows.append(_row("A1.delta_rz", "Assumption 1", "delta_rz", bnd["delta_rz"], "<", g,
                     "condition", note="z^T r'' < delta_rz < g"))
    rows.append(_row("A1.delta_r", "Assumption 1", "delta_r", bnd["delta_r"], ">=", 0.0,
                     "condition", scale=max(bnd["delta_r"], 1.0), note="||r''|| <= delta_r"))
    # Assumption 2
    F = np.asarray(plant["disturbance_force"], dtype=float)
    th_a, th_b = np.linalg.norm(F) / m, plant["eps_M"] * np.linalg.norm(F)
    rows.append(_row("A2.theta_a", "Assumption 2", "||theta_a|| = ||F_d||/m", th_a, "<",
                     v["delta_a"], "condition", note="[plant] F_d against [projection] delta_a"))
    rows.append(_row("A2.delta_a", "Assumption 2", "delta_a", v["delta_a"], "<", g, "condition"))
    rows.append(_row("A2.theta_b", "Assumption 2", "||theta_b|| = eps_M ||F_d||", th_b, "<",
                     v["delta_b"], "condition", note="[plant] eps_M F_d against delta_b"))
    # (58)-(59) and the thrust bounds
    mub, mu3b, dm, utb = mu_d_bar_58(cfg), mu_d3_bar_59(cfg), delta_mud(cfg), u_t_bar(cfg)
    rows.append(_row("58.g", "(58)", "mu_d_bar", mub, "<", g, "info",
                     note="not needed by Theorem 1 (only (59) is)"))
    rows.append(_row("59", "(59)", "mu_d3_bar", mu3b, "<", g, "condition",
                     note="keeps mu_d off the singular set (13)"))
    rows.append(_row("delta_mud", "after (59)", "delta_mud = g - mu_d3_bar", dm, ">", 0.0,
                     "condition", scale=g, note="relative margin against g"))
    ex = admissible_extremes(cfg) if extremes else None
    if ex is not None:
        rows.append(_row("58.sup", "(58)", "sup ||mu_d|| (numerical)", ex["sup_mu_d"], "<=",
                         mub, "lemma", note="the bound (58) dominates the attained sup"))
        rows.append(_row("59.sup", "(59)", "sup mu_d3 (numerical)", ex["sup_mu_d3"], "<=",
                         mu3b, "lemma"))
        lo = _row("u_t.lo", "after (59)", "inf u_t (numerical)", ex["inf_u_t"], ">=", dm,
                  "lemma", note="delta_mud <= u_t")
        if not dm > 0:
            lo.passed, lo.note = False, "delta_mud <= 0: no positive lower thrust bound"
        rows.append(lo)
        rows.append(_row("u_t.hi", "after (59)", "sup u_t (numerical)", ex["sup_u_t"], "<=",
                         utb, "lemma", note="u_t <= u_t_bar = g + mu_d_bar"))
        phib = math.sqrt(2) / dm if dm > 0 else math.inf
        rows.append(_row("60", "(60)", "sup ||Phi(mu_d)||_F (numerical)", ex["sup_Phi_F"],
                         "<=", phib, "lemma", note="bound sqrt(2)/delta_mud"))
    if max_thrust is not None:
        rows.append(_row("thrust.max", "vehicle", "m u_t_bar (worst-case thrust, N)", m * utb,
                         "<=", max_thrust, "limit"))
    # (62)-(63)
    eps_q, interval = (None, None) if not dm > 0 else eps_q_choice(cfg)
    if eps_q is None:
        for key, eq, label in [("62", "(62)", "lambda_min(Delta_v)"),
                               ("63", "(63)", "lambda_min(Delta_q)")]:
            rows.append(_row(key, eq, label, math.nan, ">", 0.0, "condition",
                             note="undefined: needs delta_mud > 0 and positive gains"))
    else:
        Dv, Dq = Delta_v_62(cfg, eps_q), Delta_q_63(cfg, eps_q)
        rows.append(_row("62", "(62)", "lambda_min(Delta_v)", lam_min(Dv), ">", 0.0,
                         "condition", scale=v["kv"] * lam_min(v["Gamma_v"]),
                         note=f"eps_q = {eps_q:.6g}; relative to lambda_min(k_v Gamma_v)"))
        rows.append(_row("63", "(63)", "lambda_min(Delta_q)", lam_min(Dq), ">", 0.0,
                         "condition", scale=lam_min(v["K_q"]),
                         note=f"eps_q = {eps_q:.6g}; relative to lambda_min(K_q)"))
    b, c0, d = _Delta_coeffs(cfg) if dm > 0 else (math.nan,) * 3
    f = lambda x: None if x is None else float(x)
    choice = {"eps_q": f(eps_q), "interval": [float(x) for x in interval] if interval else None,
              "K_q_needed": f(c0 + d / eps_q) if eps_q else None,
              "K_q_needed_note": "lambda_min(K_q) above which (63) holds at this eps_q",
              "mu_d_bar": f(mub), "mu_d3_bar": f(mu3b), "delta_mud": f(dm), "u_t_bar": f(utb),
              "thrust_range_N": [f(m * dm), f(m * utb)] if dm > 0 else None}
    return rows, choice


def verdict(rows):
    """True when every non-info row passes (the theorem's hypotheses, the computed lemmas, the
    limits the user gave)."""
    return all(r.passed for r in rows if r.kind != "info")


def failing(rows):
    return [r.key for r in rows if not r.passed and r.kind != "info"]
