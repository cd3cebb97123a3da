"""The closed loop linearized at hover, and its check by simulation.

The closed-loop *design model* is the plant (3)-(6) with the coupling term of (4) neglected
(v' = g z_hat - u_t R^T z_hat + theta_a, the model the controller was designed on), driven by
the controller chain of derive/ (thrust (14), torque (68)), plus the controller's own states,
the estimates theta1_hat, theta2_hat, theta3_hat with the rates (51), (69), (70).
21 + 1 numbers: p, v (3 + 3), Q (4), Omega (3), theta1..3 (9).

Unit-norm constraint of Q: the Jacobian is taken in a *minimal attitude parametrization*, a
chart around the equilibrium attitude Q_eq: Q(eps) = Q_eq ⊙ (sqrt(1 - eps^T eps), eps), eps in
R^3 (the vector part of the body-side error quaternion Q_eq^-1 ⊙ Q; for small angles
eps = half the rotation vector in body axes). Its kinematics follow from (1):
eps' = 1/2 (sqrt(1 - eps^T eps) Omega + S(eps) Omega). The chart is exact (no projection) on
the hemisphere eps^T eps < 1. The check by simulation integrates the quaternion form (5)
instead, so the two parametrizations check each other.

Hover equilibrium with the estimates converged: reference r = 0 with all derivatives zero,
p = v = 0, theta1_hat = theta2_hat = theta_a, theta3_hat = theta_b (the plant's F_d / m and
eps_M F_d), mu_d = -theta_a, Q = Q_d(mu_d) of (15)-(16), Omega = 0. `hover_equilibrium`
checks that the rates vanish there (they do only if the projections are inactive, i.e. under
Assumption 2).

Neutral directions. theta2_hat and theta3_hat (6 numbers) act on the loop only through the
torque (68), a 3-vector (the over-parameterization the paper notes): the combinations that
produce no torque at hover form a continuum of equilibria, eigenvalue exactly 0. They are found
structurally, as the null space of the 3 x 6 block d(Omega')/d(theta2_hat, theta3_hat) of the
Jacobian (whose other rows are exactly zero at hover: the projections are inactive and Omega_d
does not depend on these estimates), not by a tolerance on eigenvalues; the other eigenvalues
are those of A on the complement of that null space.

Weakly identifiable estimate modes. Under a disturbance the hover attitude tilts, and the yaw
row of that torque block gets small entries (smallest singular value 3e-4 to 1e-3 of the
largest for the committed configs): one more estimate combination acts, but only through a yaw torque of that size, and
its mode decays at a rate of order (that ratio)^2 (time constants of 1e5-1e7 s), leaving
tracking errors below a percent of the estimate error meanwhile. One such mode per singular
value of the block below WEAK_RTOL of the largest (and above the rank threshold) is
reported as *weak*: the slowest non-neutral mode overall is always reported, and the time
constant of the tracking errors (what `vtolgen gains` and the tuner quote as the closed loop's
time constant) is the slowest mode outside the neutral and weak ones. Each mode also carries
its visibility nu_k = ||S_e^-1 v_k^e|| ||w_k S|| (v_k right, w_k left eigenvector, e: the rows
of p, v, eps, Omega; S: 1 m, 1 m/s, 0.1, 1 rad/s and the projection radii): the most a unit
scaled initial perturbation can put into the tracking errors through that mode.
"""
import functools
import math

import casadi as ca
import numpy as np

from vtolgen.derive import chain
from vtolgen.derive.params import CONFIG, derived_constants
from vtolgen.derive.so3 import Z_HAT, quat_dot_5, quat_mul_2, rot_R

# the linearized state (chart coordinates): group name, size, unit, what it is
GROUPS = [("p", 3, "m", "position"), ("v", 3, "m/s", "velocity"),
          ("eps", 3, "-", "attitude: vector part of Q_eq^-1 ⊙ Q (half-angle, body axes)"),
          ("omega", 3, "rad/s", "body angular velocity"),
          ("theta1", 3, "m/s^2", "theta1_hat (51)"), ("theta2", 3, "m/s^2", "theta2_hat (69)"),
          ("theta3", 3, "N m", "theta3_hat (70)")]
N_CHART = sum(g[1] for g in GROUPS)   # 21
N_QUAT = N_CHART + 1                  # 22: p, v, Q (4), Omega, theta1..3
GROUP_SLICES = {}
_o = 0
for _name, _size, _unit, _doc in GROUPS:
    GROUP_SLICES[_name] = slice(_o, _o + _size)
    _o += _size
ERROR_GROUPS = ("p", "v", "eps", "omega")  # the tracking errors at a hover reference

# Rank decision on the 3 x 6 torque block: its singular values are O(1) relative to the largest,
# or zero up to rounding (~1e-16); a structurally small but real entry (the yaw row under a
# disturbance, ~1e-4 relative) is far above 1e-10.
RANK_RTOL = 1e-10
# A singular value of the torque block below WEAK_RTOL of the largest (but above RANK_RTOL)
# marks a weakly identifiable estimate combination (see the module docstring).
WEAK_RTOL = 1e-2


def plant_rates_3_6(Q, v, Omega, u_t, torque, P, theta_a, theta_b):
    """(3)-(6) without the coupling term of (4): p' = v, v' = g z - u_t R^T z + theta_a,
    Q' = (5), I_b Omega' = -S(Omega) I_b Omega + S(z_hat) R theta_b + u  (theta_b = eps_M F_d)."""
    R = rot_R(Q)
    Ib = P["inertia"]
    v_dot = P["gravity"] * Z_HAT - u_t * (R.T @ Z_HAT) + theta_a
    omega_dot = ca.solve(Ib, -ca.cross(Omega, Ib @ Omega) + ca.cross(Z_HAT, R @ theta_b)
                         + torque)
    return v, v_dot, quat_dot_5(Q, Omega), omega_dot


def chart_Q(Q_eq, eps):
    """The minimal parametrization: Q(eps) = Q_eq ⊙ (sqrt(1 - eps^T eps), eps)."""
    return quat_mul_2(Q_eq, ca.vertcat(ca.sqrt(1 - ca.dot(eps, eps)), eps))


def chart_eps_dot(eps, Omega):
    """eps' = 1/2 (sqrt(1 - eps^T eps) Omega + S(eps) Omega): vector part of 1/2 dQ ⊙ (0, Omega)."""
    return 0.5 * (ca.sqrt(1 - ca.dot(eps, eps)) * Omega + ca.cross(eps, Omega))


@functools.lru_cache(maxsize=4)
def closed_loop(n):
    """CasADi Functions of the closed-loop design model for projection order n.

    quat_rhs(xq[22], cfg, dist[6], ref[15]) -> xq'      (Q as 4 numbers, (5))
    chart_rhs(y[21], cfg, dist, ref, Q_eq[4]) -> y'       (the chart above)
    chart_jac(y, cfg, dist, ref, Q_eq) -> (dy'/dy [21x21], d(u_t, torque)/dy [4x21])
    chart_out(y, cfg, dist, ref, Q_eq) -> (u_t, torque[3], q_d[4])
    dist = (theta_a, theta_b): the unknowns F_d / m and eps_M F_d.
    """
    inputs, _, out = chain.build_chain(n)
    x_flat, est_flat, ref_flat, par_flat = (inputs[k][0] for k in ("x", "est", "ref", "par"))
    ctrl = ca.Function("ctrl", [x_flat, est_flat, ref_flat, par_flat],
                       [out["u_t"], out["torque"], out["theta1_dot"], out["theta2_dot"],
                        out["theta3_dot"], out["q_d"]])
    cfg_flat, cfgv = CONFIG.sym("cfg")
    P = derived_constants(cfgv, n)
    from vtolgen.derive.params import DERIVED
    par = DERIVED.flatten_sx(P)
    dist = ca.SX.sym("dist", 6)
    theta_a, theta_b = dist[0:3], dist[3:6]
    ref = ca.SX.sym("ref", chain.REFERENCE.size)

    def loop(p, v, Q, Omega, est):
        x = ca.vertcat(p, v, Q, Omega)
        u_t, torque, d1, d2, d3, q_d = ctrl(x, est, ref, par)
        rates = plant_rates_3_6(Q, v, Omega, u_t, torque, P, theta_a, theta_b)
        return rates, ca.vertcat(d1, d2, d3), u_t, torque, q_d

    xq = ca.SX.sym("xq", N_QUAT)
    (pd, vd, Qd, Od), estd, *_ = loop(xq[0:3], xq[3:6], xq[6:10], xq[10:13], xq[13:22])
    quat_rhs = ca.Function("quat_rhs", [xq, cfg_flat, dist, ref],
                           [ca.vertcat(pd, vd, Qd, Od, estd)])

    y = ca.SX.sym("y", N_CHART)
    Q_eq = ca.SX.sym("Q_eq", 4)
    eps, Omega = y[6:9], y[9:12]
    (pd, vd, _, Od), estd, u_t, torque, q_d = loop(y[0:3], y[3:6], chart_Q(Q_eq, eps), Omega,
                                                   y[12:21])
    ydot = ca.vertcat(pd, vd, chart_eps_dot(eps, Omega), Od, estd)
    args = [y, cfg_flat, dist, ref, Q_eq]
    chart_rhs = ca.Function("chart_rhs", args, [ydot])
    chart_jac = ca.Function("chart_jac", args, [ca.jacobian(ydot, y),
                                                ca.jacobian(ca.vertcat(u_t, torque), y)])
    chart_out = ca.Function("chart_out", args, [u_t, torque, q_d])
    return {"quat_rhs": quat_rhs, "chart_rhs": chart_rhs, "chart_jac": chart_jac,
            "chart_out": chart_out}


def disturbance(cfg):
    """(theta_a, theta_b) = (F_d / m, eps_M F_d) from the config's [plant]."""
    F = np.asarray(cfg.plant["disturbance_force"], dtype=float)
    return np.concatenate([F / cfg.values["mass"], cfg.plant["eps_M"] * F])


def hover_equilibrium(cfg, dist=None):
    """(x_quat[22], Q_eq, ref, dist, residual): the hover equilibrium with estimates converged.

    residual = ||rates|| there (0 up to rounding unless a projection is active)."""
    dist = disturbance(cfg) if dist is None else np.asarray(dist, dtype=float)
    ref = np.zeros(chain.REFERENCE.size)
    f = closed_loop(cfg.n)
    est = np.concatenate([dist[0:3], dist[0:3], dist[3:6]])
    y0 = np.zeros(N_CHART)
    y0[12:21] = est
    # Q_d does not depend on Q: evaluate it with any attitude, then sit on it
    _, _, q_d = f["chart_out"](y0, cfg.vector(), dist, ref, [1.0, 0, 0, 0])
    Q_eq = np.asarray(q_d).reshape(-1)
    resid = np.linalg.norm(np.asarray(f["chart_rhs"](y0, cfg.vector(), dist, ref, Q_eq)))
    xq = np.concatenate([np.zeros(6), Q_eq, np.zeros(3), est])
    return xq, Q_eq, ref, dist, float(resid)


def chart_of(xq, Q_eq):
    """Quaternion-model state(s) [.., 22] -> chart coordinates [.., 21] (sign of Q fixed so
    that the error quaternion has a non-negative scalar part)."""
    xq = np.atleast_2d(xq)
    Q = xq[:, 6:10]
    qe0, qe = Q_eq[0], np.asarray(Q_eq[1:4])
    # dQ = Q_eq^-1 ⊙ Q with (2): scalar q0_eq q0 + qe^T q, vector qe0 q - q0 qe - S(qe) q
    d0 = qe0 * Q[:, 0] + Q[:, 1:4] @ qe
    dv = qe0 * Q[:, 1:4] - Q[:, [0]] * qe[None, :] - np.cross(qe[None, :], Q[:, 1:4])
    dv = dv * np.where(d0 < 0, -1.0, 1.0)[:, None]
    return np.concatenate([xq[:, 0:6], dv, xq[:, 10:22]], axis=1)


def quat_of(y, Q_eq):
    """Chart coordinates [21] -> quaternion-model state [22]."""
    y = np.asarray(y, dtype=float)
    eps = y[6:9]
    dq = np.concatenate([[math.sqrt(1 - eps @ eps)], eps])
    Q = np.asarray(quat_mul_2(ca.DM(Q_eq), ca.DM(dq))).reshape(-1)
    return np.concatenate([y[0:6], Q, y[9:21]])


def participation(V, W, k):
    """Participation of the state groups in mode k: |v_ik w_ki| (right x left eigenvector
    entries; the shares of a mode sum to 1 in the complex sense, and are scale-invariant),
    summed per group and normalized to sum 1."""
    p = np.abs(V[:, k] * W[k, :])
    shares = {g: float(np.sum(p[GROUP_SLICES[g]])) for g, *_ in GROUPS}
    tot = sum(shares.values())
    return {g: s / tot for g, s in shares.items()}


def group_weights(vec):
    """Norm share of each state group in a vector (for null-space directions)."""
    a = np.abs(np.asarray(vec))
    shares = {g: float(np.linalg.norm(a[GROUP_SLICES[g]])) for g, *_ in GROUPS}
    tot = sum(shares.values())
    return {g: s / tot for g, s in shares.items()}


def dominant(shares, cutoff=0.1):
    """Groups holding at least `cutoff` of a mode, largest first."""
    return [g for g, s in sorted(shares.items(), key=lambda kv: -kv[1]) if s >= cutoff]


def jacobian_at_hover(cfg, dist=None):
    """(A [21x21], C [4x21] of (u_t, torque), equilibrium tuple) at the hover equilibrium."""
    eq = hover_equilibrium(cfg, dist)
    xq, Q_eq, ref, d, _ = eq
    f = closed_loop(cfg.n)
    A, C = f["chart_jac"](chart_of(xq, Q_eq)[0], cfg.vector(), d, ref, Q_eq)
    return np.asarray(A), np.asarray(C), eq


def state_scales(cfg):
    """S: 1 m, 1 m/s, 0.1 (half-angle), 1 rad/s, the projection radii delta_a + k_theta,
    delta_a, delta_b for the estimates."""
    v = cfg.values
    return np.concatenate([np.ones(6), 0.1 * np.ones(3), np.ones(3),
                           (v["delta_a"] + v["k_theta"]) * np.ones(3), v["delta_a"] * np.ones(3),
                           v["delta_b"] * np.ones(3)])


def modes(A, scales=None):
    """Eigen-analysis of A: the structural null space (neutral directions), the eigenvalues on
    its complement with right/left eigenvectors of A, each mode's visibility in the tracking
    errors, the slowest mode and the slowest visible mode (indices into `eigenvalues`)."""
    scales = np.ones(N_CHART) if scales is None else np.asarray(scales, dtype=float)
    normA = np.linalg.norm(A, 2)
    est = np.r_[GROUP_SLICES["theta2"], GROUP_SLICES["theta3"]]
    rows = np.r_[GROUP_SLICES["omega"]]
    M = A[np.ix_(rows, est)]
    others = np.delete(np.arange(N_CHART), rows)
    # the structural claim: theta2, theta3 enter the rates through Omega' only
    off_block = float(np.max(np.abs(A[np.ix_(others, est)]))) if len(others) else 0.0
    svM = np.linalg.svd(M, compute_uv=False)
    _, _, VtM = np.linalg.svd(M)
    rank = int(np.sum(svM > RANK_RTOL * svM[0])) if svM[0] > 0 else 0
    k = len(est) - rank
    N = np.zeros((N_CHART, k))
    N[est, :] = VtM[rank:, :].T
    null_residual = float(np.linalg.norm(A @ N) / normA) if k else 0.0
    # orthonormal complement of N
    Q, _ = np.linalg.qr(np.hstack([N, np.eye(N_CHART)]))
    T = np.hstack([N, Q[:, k:N_CHART]])
    Z = T.T @ A @ T
    X, Y = Z[:k, k:], Z[k:, k:]
    lam, VY = np.linalg.eig(Y)
    WY = np.linalg.inv(VY)
    V = T @ np.vstack([X @ VY / lam[None, :], VY]) if k else T @ VY
    W = np.hstack([np.zeros((len(lam), k)), WY]) @ T.T
    E = np.r_[GROUP_SLICES["p"], GROUP_SLICES["v"], GROUP_SLICES["eps"], GROUP_SLICES["omega"]]
    vis = (np.linalg.norm(V[E, :] / scales[E, None], axis=0)
           * np.linalg.norm(W * scales[None, :], axis=1))
    # weak modes: as many as weak singular values, the slowest of the modes living mostly
    # (> 50 %) in theta2_hat, theta3_hat
    n_weak = int(np.sum((svM > RANK_RTOL * svM[0]) & (svM < WEAK_RTOL * svM[0]))) if rank else 0
    in_est = np.array([np.sum(np.abs(V[est, i] * W[i, est])) / np.sum(np.abs(V[:, i] * W[i, :]))
                       for i in range(len(lam))])
    cand = [i for i in np.argsort(-lam.real) if in_est[i] > 0.5]
    weak = np.zeros(len(lam), bool)
    weak[cand[:n_weak]] = True
    slowest = int(np.argmax(lam.real)) if len(lam) else None
    rest = np.where(~weak)[0]
    slowest_visible = int(rest[np.argmax(lam.real[rest])]) if len(rest) else None
    order = np.argsort(-lam.real)
    return {"eigenvalues": lam, "order": order, "V": V, "W": W, "visibility": vis,
            "weak": weak, "n_weak": n_weak,
            "neutral_count": k, "null_basis": N, "null_residual": null_residual,
            "off_block": off_block, "torque_block_sv": svM, "slowest": slowest,
            "slowest_visible": slowest_visible, "normA": normA}


def slowest_decay_rate(A, scales=None):
    """sigma = -Re(lambda) of the slowest mode outside the neutral and weak ones (> 0: decays)."""
    m = modes(A, scales)
    if m["slowest_visible"] is None:
        return math.inf
    return float(-m["eigenvalues"][m["slowest_visible"]].real)


def _mode_entry(m, k):
    lam = m["eigenvalues"][k]
    shares = participation(m["V"], m["W"], k)
    sig = -lam.real
    return {"eigenvalue": [float(lam.real), float(lam.imag)], "decay_rate": float(sig),
            "time_constant": float(1.0 / sig) if sig > 0 else math.inf,
            "damping": float(sig / abs(lam)) if abs(lam) > 0 else math.nan,
            "visibility": float(m["visibility"][k]), "weak": bool(m["weak"][k]),
            "participation": shares, "lives_in": dominant(shares)}


def analyze(cfg, dist=None):
    """The linearization summary `vtolgen gains` prints (a JSON-ready dict)."""
    A, C, (xq, Q_eq, ref, d, resid) = jacobian_at_hover(cfg, dist)
    m = modes(A, state_scales(cfg))
    lam = m["eigenvalues"]
    u_t = np.asarray(closed_loop(cfg.n)["chart_out"](chart_of(xq, Q_eq)[0], cfg.vector(), d,
                                                     ref, Q_eq)[0]).item()
    out = {
        "state": [f"{g}[{i}]" for g, size, *_ in GROUPS for i in range(size)],
        "attitude_parametrization": "chart Q = Q_eq ⊙ (sqrt(1-eps^T eps), eps), eps in R^3",
        "equilibrium": {"Q_eq": Q_eq.tolist(), "theta_a": d[0:3].tolist(),
                        "theta_b": d[3:6].tolist(), "rate_residual": resid, "u_t": float(u_t)},
        "neutral_count": m["neutral_count"], "weak_count": m["n_weak"],
        "neutral_directions": [dominant(group_weights(m["null_basis"][:, j]))
                               for j in range(m["neutral_count"])],
        "null_residual": m["null_residual"], "off_block": m["off_block"],
        "torque_block_singular_values": m["torque_block_sv"].tolist(),
        "modes": [_mode_entry(m, i) for i in m["order"]],
        "eigenvalues": [[float(lam[i].real), float(lam[i].imag)] for i in m["order"]],
        "norm_A": m["normA"],
    }
    if m["slowest"] is not None:
        out["slowest"] = _mode_entry(m, m["slowest"])
    if m["slowest_visible"] is not None:
        out["slowest_visible"] = _mode_entry(m, m["slowest_visible"])
    out["unstable"] = bool(np.max(lam.real) >= 0) if len(lam) else False
    if len(lam):
        fastest = int(np.argmax(np.abs(lam)))
        out["fastest"] = _mode_entry(m, fastest)
        out["min_damping"] = float(np.min(-lam.real / np.abs(lam)))
    return out


# --- the check: linear prediction against a small-perturbation nonlinear simulation -------

@functools.lru_cache(maxsize=16)
def _rk4_steps(n, steps):
    """`steps` classical RK4 steps of the quaternion design model as one CasADi Function
    (mapaccum: the whole run executes inside CasADi's VM). Q is not renormalized: RK4 keeps
    ||Q|| = 1 to O(dt^5) per step and the drift is reported."""
    f = closed_loop(n)["quat_rhs"]
    xq = ca.SX.sym("xq", N_QUAT)
    cfg = ca.SX.sym("cfg", CONFIG.size)
    dist = ca.SX.sym("dist", 6)
    ref = ca.SX.sym("ref", chain.REFERENCE.size)
    h = ca.SX.sym("h")
    k1 = f(xq, cfg, dist, ref)
    k2 = f(xq + h / 2 * k1, cfg, dist, ref)
    k3 = f(xq + h / 2 * k2, cfg, dist, ref)
    k4 = f(xq + h * k3, cfg, dist, ref)
    step = ca.Function("rk4", [xq, ca.vertcat(cfg, dist, ref, h)],
                       [xq + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4)])
    return step.mapaccum("rk4_run", steps)


def simulate(cfg, xq0, dist, ref, dt, steps):
    """Nonlinear RK4 of the closed-loop design model: states at t = dt, 2 dt, ..., [steps x 22]."""
    run = _rk4_steps(cfg.n, steps)
    par = np.concatenate([cfg.vector(), dist, ref, [dt]])
    X = np.asarray(run(xq0, par)).T
    return X


def expm(M):
    """Matrix exponential by scaling and squaring of a Taylor series (||M / 2^s|| <= 1/2:
    18 terms reach double rounding)."""
    nrm = np.linalg.norm(M, 1)
    s = max(0, int(math.ceil(math.log2(nrm / 0.5)))) if nrm > 0.5 else 0
    X = M / 2.0**s
    E, term = np.eye(len(M)), np.eye(len(M))
    for j in range(1, 19):
        term = term @ X / j
        E = E + term
    for _ in range(s):
        E = E @ E
    return E


def linear_response(A, y0, dt, steps):
    """y(t) = expm(A t) y0 at t = dt .. steps dt, [steps x 21]."""
    Phi = expm(A * dt)
    Y = np.empty((steps, len(y0)))
    y = np.asarray(y0, dtype=float)
    for i in range(steps):
        y = Phi @ y
        Y[i] = y
    return Y


def standard_perturbation(cfg):
    """A fixed perturbation shape touching every state group: 1 m, 1 m/s, 0.1 (half-angle),
    1 rad/s, and 10 % of each projection radius for the estimates, with fixed signs."""
    v = cfg.values
    base = np.array([1.0, -0.7, 0.5])
    return np.concatenate([base, -0.8 * base[::-1], 0.1 * base, 1.0 * base[[1, 2, 0]],
                           0.1 * (v["delta_a"] + v["k_theta"]) * base / np.linalg.norm(base),
                           0.1 * v["delta_a"] * base[::-1] / np.linalg.norm(base),
                           0.1 * v["delta_b"] * base[[2, 0, 1]] / np.linalg.norm(base)])


def check_against_simulation(cfg, amplitudes=(1e-2, 5e-3), horizon=None, max_steps=60000,
                             mode="visible"):
    """Simulate the nonlinear design model from y_eq + a * d (d = standard_perturbation) and
    compare with the linear prediction expm(A t) a d, for each amplitude a; and measure the
    decay rate of the slowest mode's modal coordinate w_k^H y(t) in the nonlinear run started
    on that mode (mode="visible": the slowest visible in the tracking errors; "all": the
    slowest of all).

    For a correct Jacobian the relative discrepancy is O(a) (the first neglected term is
    quadratic), so halving a halves it: `ratio` near 0.5 is the computed evidence."""
    A, C, (xq_eq, Q_eq, ref, dist, resid) = jacobian_at_hover(cfg)
    m = modes(A, state_scales(cfg))
    lam = m["eigenvalues"]
    k = m["slowest_visible"] if mode == "visible" else m["slowest"]
    sigma = -lam[k].real
    fast = float(np.max(np.abs(lam)))
    # RK4 with |lambda| dt <= 0.2: local error (0.2)^5/120 ~ 3e-6 of the fastest mode per step
    dt = 0.2 / fast
    if horizon is None:
        horizon = min(3.0 / sigma, max_steps * dt) if sigma > 0 else max_steps * dt
    steps = int(min(max_steps, math.ceil(horizon / dt)))
    dt = horizon / steps
    y_eq = chart_of(xq_eq, Q_eq)[0]
    d = standard_perturbation(cfg)
    runs = []
    for a in amplitudes:
        y0 = y_eq + a * d
        X = simulate(cfg, quat_of(y0, Q_eq), dist, ref, dt, steps)
        Ynl = chart_of(X, Q_eq) - y_eq
        Ylin = linear_response(A, a * d, dt, steps)
        err = np.max(np.linalg.norm(Ynl - Ylin, axis=1)) / np.max(np.linalg.norm(Ylin, axis=1))
        qnorm = float(np.max(np.abs(np.linalg.norm(X[:, 6:10], axis=1) - 1)))
        runs.append({"amplitude": a, "rel_error": float(err), "quat_norm_drift": qnorm})
    ratios = [runs[i + 1]["rel_error"] / runs[i]["rel_error"] for i in range(len(runs) - 1)]
    # the slowest mode: start on Re(v_k), track |w_k^H y| (exactly |c0| e^{Re(lam) t} if linear)
    vk = m["V"][:, k]
    vk = np.real(vk * np.exp(-1j * np.angle(vk[np.argmax(np.abs(vk))])))
    a = amplitudes[-1] / np.linalg.norm(vk)
    t_mode = min(1.0 / sigma, max_steps * dt) if sigma > 0 else max_steps * dt
    steps_m = int(min(max_steps, math.ceil(t_mode / dt)))
    X = simulate(cfg, quat_of(y_eq + a * vk, Q_eq), dist, ref, t_mode / steps_m, steps_m)
    Y = chart_of(X, Q_eq) - y_eq
    c = np.abs(Y @ m["W"][k, :])
    t = np.arange(1, steps_m + 1) * (t_mode / steps_m)
    # fit log|c| on the second half (the other modes excited by the real part have died out)
    half = slice(steps_m // 2, None)
    slope = np.polyfit(t[half], np.log(c[half]), 1)[0]
    return {"dt": dt, "horizon": horizon, "steps": steps, "runs": runs,
            "error_ratio": ratios, "equilibrium_residual": resid,
            "slowest_eigenvalue": [float(lam[k].real), float(lam[k].imag)],
            "measured_decay_rate": float(-slope), "predicted_decay_rate": float(sigma),
            "mode_horizon": t_mode}
