"""Omega_d' (65) by AD against finite differences along a simulated design-model trajectory.

One construction for every such check (the paper's chain, and each extension's chain): the
design model (v' = mu + theta_a, Q' of (5) with an exogenous smooth Omega(t), theta1_hat' of
(51)) is integrated by CVODES at tight tolerance along a reference r(t) (a circle, optionally
with a heading psi(t)); under the drag extension (drag=D) the model is v' = mu + theta_a - D v
with D given here as numbers; Omega_d(t) is differentiated by a 6th-order central difference and
compared with f_Omega_d + g_Omega_d theta_a of the chain's AD. With n = 1 the projection's eta1
(25) is only C^1 where theta1_hat crosses its sphere, so stencils that straddle it are left out
and each compared sample is labelled by its side (inside the ball: -1, in the shell: +1).
"""
import casadi as ca
import numpy as np

from vtolgen.derive.so3 import quat_dot_5

# 6th-order central difference: (f(+3) - 9 f(+2) + 45 f(+1) - 45 f(-1) + 9 f(-2) - f(-3)) / 60h
CENTRAL_6 = ((3, 1), (2, -9), (1, 45), (-1, -45), (-2, 9), (-3, -1))


def circle_reference(t, psi=None, radius=1.5, w=0.7, altitude=-1.0):
    """r(t) on a horizontal circle and its first four derivatives, then psi, psi', psi''
    (psi=None: heading 0, the paper): the REFERENCE layout as one SX column in t."""
    def r_k(k):
        return ca.vertcat(radius * w**k * ca.cos(w * t + k * np.pi / 2),
                          radius * w**k * ca.sin(w * t + k * np.pi / 2), altitude if k == 0 else 0.0)
    heading = (ca.SX.zeros(3) if psi is None else
               ca.vertcat(psi, ca.jacobian(psi, t), ca.jacobian(ca.jacobian(psi, t), t)))
    return ca.vertcat(*[r_k(k) for k in range(5)], heading)


def omega_d_fd_vs_ad(inputs, s, par, t, ref_t, theta_a, y0s, duration, h, every=1, dense=None,
                     drag=None):
    """Integrate the design model (drag: the drag extension's D, 3x3, for a drag chain) from each y0 of y0s (p, v, q, theta1_hat: 13 numbers) over
    [0, duration] with output step h and compare, at every `every`-th sample (all samples below
    `dense`), the central difference of Omega_d with f_Od + g_Od theta_a.
    Returns (worst relative error, {side: count}); side -1 inside theta1_hat's ball, +1 in
    the shell, with d1 = sqrt(delta1_sq) of the derived constants."""
    x_flat, est_flat, ref_flat, par_flat = (inputs[k][0] for k in ("x", "est", "ref", "par"))
    omega_t = ca.vertcat(0.8 * ca.sin(1.3 * t), -0.5 * ca.cos(0.9 * t), 0.3)
    y = ca.SX.sym("y", 13)  # p, v, q, theta1_hat (theta2_hat, theta3_hat do not enter Omega_d)
    xs = ca.vertcat(y[0:10], omega_t)
    ests = ca.vertcat(y[10:13], ca.SX.zeros(6))

    def along(e):
        e = ca.substitute(ca.substitute(ca.substitute(e, x_flat, xs), est_flat, ests), ref_flat, ref_t)
        return ca.substitute(e, par_flat, par)

    v_dot = along(s["mu"]) + theta_a
    if drag is not None:  # the drag extension's design model
        v_dot = v_dot - ca.DM(np.asarray(drag, dtype=float)) @ xs[3:6]
    rhs = ca.vertcat(xs[3:6], v_dot, quat_dot_5(xs[6:10], omega_t), along(s["theta1_dot"]))
    om_d = ca.Function("om_d", [y, t], [along(s["Omega_d"])])
    split = ca.Function("split", [y, t], [along(s["f_Od"] + s["g_Od"] @ theta_a)])
    delta1_sq = float(ca.Function("d1", [par_flat], [inputs["par"][1]["delta1_sq"]])(par))
    ts = np.arange(0.0, duration + 1e-12, h)
    integ = ca.integrator("I", "cvodes", {"x": y, "t": t, "ode": rhs}, 0.0, ts,
                          {"abstol": 1e-13, "reltol": 1e-13, "max_num_steps": 200000})
    worst, compared = 0.0, {1.0: 0, -1.0: 0}
    for y0 in y0s:
        Y = np.asarray(integ(x0=y0)["xf"])
        Y = np.concatenate([y0[:, None], Y], axis=1) if Y.shape[1] == len(ts) - 1 else Y
        side = np.sign(np.sum(Y[10:13] ** 2, axis=0) - delta1_sq)
        dense_end = dense if dense is not None else 3
        for k in [*range(3, dense_end), *range(dense_end, len(ts) - 3, every)]:
            if len(set(side[k - 3:k + 4])) > 1:
                continue
            compared[side[k]] += 1
            fd = sum(c * np.asarray(om_d(Y[:, k + j], ts[k + j])) for j, c in CENTRAL_6) / (60 * h)
            ad = np.asarray(split(Y[:, k], ts[k]))
            worst = max(worst, np.max(np.abs(fd - ad)) / np.max(np.abs(ad)))
    return worst, compared


def random_attitude(seed=3):
    """A unit quaternion drawn from a fixed seed (the trajectories' initial attitude)."""
    q0 = np.random.default_rng(seed).normal(size=4)
    return q0 / np.linalg.norm(q0)
