"""The simulation's plant (3)-(6) and reference trajectories, checked by computation: the scalar
plant against a matrix transcription and against derive's rotation, RK4's order and a
conservation law, the trajectories' derivatives against finite differences, and their
Assumption 1 bounds."""

import casadi as ca
import numpy as np
import pytest

from vtolgen.derive.so3 import rot_R as rot_R_sx
from vtolgen.verify.closed_loop import plant as P
from vtolgen.verify.closed_loop import trajectories as tr


def _unit(rng, n=4):
    q = rng.normal(size=n)
    return q / np.linalg.norm(q)


def S(u):
    return np.array([[0, -u[2], u[1]], [u[2], 0, -u[0]], [-u[1], u[0], 0]])


def test_rotation_matches_derive(rng=np.random.default_rng(0)):
    f = ca.Function("R", [q := ca.SX.sym("q", 4)], [rot_R_sx(q)])
    for _ in range(50):
        q = _unit(rng)
        assert np.allclose(np.array(P.rot_R(*q)), np.asarray(f(q)), atol=1e-15, rtol=0)


def rates_matrix_form(pp, x, T, u):
    """(3)-(6) written with matrices, independently of verify/closed_loop/plant.py's scalar code."""
    v, q, w = x[3:6], x[6:10], x[10:13]
    q0, qv = q[0], q[1:4]
    R = np.eye(3) + 2 * S(qv) @ S(qv) - 2 * q0 * S(qv)
    z = np.array([0.0, 0.0, 1.0])
    m, J, F = pp.mass, np.array(pp.inertia), np.array(pp.disturbance_force)
    c = 1.0 / (m * pp.lever_arm) if pp.coupling else 0.0
    vdot = pp.gravity * z - (T / m) * R.T @ z - c * R.T @ S(z) @ u + F / m
    qdot = 0.5 * np.concatenate([[-qv @ w], (q0 * np.eye(3) + S(qv)) @ w])
    wdot = np.linalg.solve(J, -S(w) @ J @ w + pp.eps_M * S(z) @ R @ F + u)
    return np.concatenate([v, vdot, qdot, wdot])


@pytest.mark.parametrize("coupling", [False, True])
def test_plant_rates_equal_matrix_form(cfg, coupling):
    rng = np.random.default_rng(1)
    J = np.array([[0.012, 0.001, -0.0005], [0.001, 0.011, 0.0002], [-0.0005, 0.0002, 0.02]])
    pp = P.plant_params(cfg, coupling=coupling, eps_M=0.07, lever_arm=0.3).with_(
        inertia=tuple(map(tuple, J)))
    plant = P.Plant(pp)
    for _ in range(50):
        x = np.concatenate([rng.normal(size=6), _unit(rng), rng.normal(size=3)])
        T, u = rng.uniform(0, 20), rng.normal(size=3)
        a = np.array(plant.rates(list(x), T, list(u)))
        b = rates_matrix_form(pp, x, T, u)
        assert np.allclose(a, b, rtol=1e-13, atol=1e-13)


def test_theta_definitions(cfg):
    pp = P.plant_params(cfg, eps_M=0.05)
    F = np.array(cfg.plant["disturbance_force"])
    assert np.allclose(pp.theta_a, F / cfg.values["mass"])
    assert np.allclose(pp.theta_b, 0.05 * F)
    # the torque of (6) at Omega = 0, u = 0 is S(z_hat) R theta_b (Section II)
    rng = np.random.default_rng(2)
    q = _unit(rng)
    x = [0.0] * 6 + list(q) + [0.0] * 3
    J = np.array(pp.inertia)
    R = np.array(P.rot_R(*q))
    torque = J @ np.array(P.Plant(pp).rates(x, 0.0, [0, 0, 0])[10:13])
    assert np.allclose(torque, S([0, 0, 1]) @ R @ pp.theta_b, atol=1e-15)


def test_bad_plant_input_is_named(cfg):
    with pytest.raises(P.PlantError, match="lever_arm"):
        P.plant_params(cfg, coupling=True, lever_arm=0.0)
    with pytest.raises(P.PlantError, match="unknown plant field"):
        P.plant_params(cfg, wind=1.0)
    with pytest.raises(P.PlantError, match="initial state q"):
        P.initial_state(q=(1.0, 0.0))


def test_rk4_is_fourth_order_and_conserves_angular_momentum(cfg):
    """Torque-free, force-free (T = 0, F_d = 0) tumbling: the inertial angular momentum
    R^T I_b Omega is conserved exactly by (5)-(6); RK4's error shrinks ~16x per halving."""
    J = np.diag([0.01, 0.014, 0.02])
    pp = P.plant_params(cfg, disturbance_force=[0, 0, 0], eps_M=0.0).with_(
        inertia=tuple(map(tuple, J)))
    plant = P.Plant(pp)
    x0 = P.initial_state(q=(0.9, 0.1, -0.3, 0.2), omega=(3.0, -2.0, 4.0))

    def run(dt, t_end=1.0):
        x = list(x0)
        for _ in range(int(round(t_end / dt))):
            x = plant.rk4_step(x, dt, 0.0, (0.0, 0.0, 0.0))
        return np.array(x)

    ref = run(1e-4)
    errs = [np.max(np.abs(run(h)[6:13] - ref[6:13])) for h in (4e-3, 2e-3)]
    assert 10 < errs[0] / errs[1] < 22, errs   # 2^4 = 16 for a 4th-order method

    def L(x):
        R = np.array(P.rot_R(*x[6:10]))
        return R.T @ J @ x[10:13]
    x = run(1e-3, 2.0)
    assert abs(np.linalg.norm(x[6:10]) - 1) < 1e-14
    assert np.max(np.abs(L(x) - L(np.array(x0)))) < 1e-9 * np.linalg.norm(L(np.array(x0)))


# --- trajectories -------------------------------------------------------------------------

TRAJECTORIES = [tr.Hover((1.0, 2.0, -3.0)), tr.Circle((0, 0, -1), 1.5, 0.8),
                tr.Lemniscate((0, 0, -1), 1.5, 0.6, 0.3),
                tr.PointToPoint((0, 0, -1), (4, 3, -2), 1.0, 6.0)]


@pytest.mark.parametrize("traj", TRAJECTORIES, ids=lambda t: t.name)
def test_derivatives_match_finite_differences(traj):
    """Each derivative k = 1..4 against a 4th-order central difference of derivative k-1."""
    h = 1e-3
    for t in np.linspace(0.3, 7.9, 23):
        D = traj.derivatives(t)
        for k in range(1, 5):
            f = lambda s: traj.derivatives(s)[k - 1]
            fd = (-f(t + 2 * h) + 8 * f(t + h) - 8 * f(t - h) + f(t - 2 * h)) / (12 * h)
            scale = max(1.0, np.max(np.abs(D[k])))
            # truncation error h^4 |f^(5)| / 30 with |f^(5)| <= a few hundred here: < 1e-9
            assert np.max(np.abs(fd - D[k])) < 1e-7 * scale, (traj.name, t, k)


def test_smooth_step_is_C4():
    c = tr.smooth_step_coefficients(4)
    Pn = np.polynomial.polynomial
    assert abs(Pn.polyval(0.0, c)) < 1e-12 and abs(Pn.polyval(1.0, c) - 1) < 1e-12
    d = c
    for k in range(1, 5):
        d = Pn.polyder(d)
        assert abs(Pn.polyval(0.0, d)) < 1e-9 and abs(Pn.polyval(1.0, d)) < 1e-9, k
    traj = tr.PointToPoint((0, 0, 0), (1, 2, 3), 1.0, 2.0)
    for t_edge in (1.0, 3.0):   # r'''' continuous at both ends: the jump vanishes like eps
        jump = [np.max(np.abs(traj.derivatives(t_edge - e) - traj.derivatives(t_edge + e)))
                for e in (1e-6, 1e-8)]
        assert jump[1] < 0.02 * jump[0], jump


@pytest.mark.parametrize("traj", TRAJECTORIES, ids=lambda t: t.name)
def test_accel_bounds_are_upper_bounds_and_tight(traj):
    a_max, az_max = traj.accel_bounds()
    ts = np.linspace(0, 12, 24001)
    acc = np.array([traj.derivatives(t)[2] for t in ts])
    sampled = np.max(np.linalg.norm(acc, axis=1))
    assert sampled <= a_max + 1e-12
    assert a_max - sampled <= 0.01 * max(a_max, 1e-9) + 1e-12     # tight to 1 %
    assert np.max(acc[:, 2]) <= az_max + 1e-12


def test_assumption1_violations_are_named(cfg):
    fast = tr.Circle((0, 0, -1), 3.0, 1.0)          # ||r''|| = 3 m/s^2 > delta_r
    with pytest.raises(tr.TrajectoryError, match="delta_r"):
        fast.check(cfg)
    dive = tr.PointToPoint((0, 0, -10), (0, 0, 0), 0.0, 1.2)  # accelerates downwards hard
    with pytest.raises(tr.TrajectoryError, match="delta_rz"):
        dive.check(cfg_with_bounds(cfg, delta_r=100.0))
    for t in TRAJECTORIES:
        t.check(cfg)


def cfg_with_bounds(cfg, **b):
    c = cfg.replace()
    c.bounds.update(b)
    return c
