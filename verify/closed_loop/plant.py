"""The plant of the closed-loop simulation: the full rigid-body model (3)-(6) of the paper.

    p' = v                                                                  (3)
    v' = g z_hat - (T/m) R^T z_hat - c (1/(m l)) R^T S(z_hat) u + F_d / m     (4)
    Q' = 1/2 [-q^T; q0 I + S(q)] Omega                                       (5)
    I_b Omega' = -S(Omega) I_b Omega + eps_M S(z_hat) R F_d + u               (6)

What the controller does not know comes from the config's [plant] section: the constant
disturbance force F_d (N, inertial), the lever arm eps_M (m) of the disturbance torque, and the
coupling term of (4) with lever arm l (m), switched on by c = 1 (`coupling = true`). The true
unknowns of the paper are theta_a = F_d / m and theta_b = eps_M F_d (Section II).

The state is one flat vector in the STATE layout of derive/chain.py: (p, v, Q, Omega), 13 reals.
Integration is fixed-step RK4 with the inputs (T, u) given per stage; `rk4_step` renormalizes the
quaternion after each step. The arithmetic is plain Python on floats (3-vectors are cheaper so
than as numpy arrays), conventions as in docs/design.md: NED, FRD, Q scalar first,
R = I + 2 S(q)^2 - 2 q0 S(q) maps inertial -> body.
"""
import math
from dataclasses import dataclass, replace

import numpy as np


class PlantError(ValueError):
    pass


@dataclass(frozen=True)
class PlantParams:
    mass: float                 # m, kg
    gravity: float              # g, m/s^2
    inertia: tuple              # I_b, 3x3 nested tuples, kg m^2
    disturbance_force: tuple    # F_d, N, inertial
    eps_M: float                # m, lever arm of the disturbance torque (6)
    lever_arm: float            # l, m, of the coupling term in (4)
    coupling: bool              # include -(1/(m l)) R^T S(z_hat) u in (4)
    drag: tuple = None          # drag extension: D (3x3 nested tuples, 1/s): v' gains -D v

    @property
    def theta_a(self):
        """theta_a = F_d / m (Section II)."""
        return np.array(self.disturbance_force) / self.mass

    @property
    def theta_b(self):
        """theta_b = eps_M F_d (Section II): the disturbance torque of (6) is S(z_hat) R theta_b."""
        return self.eps_M * np.array(self.disturbance_force)

    def with_(self, **changes):
        """A copy with some fields changed (scenarios switch eps_M, coupling, lever_arm, F_d)."""
        p = replace(self, **{k: (tuple(map(float, v)) if k == "disturbance_force" else v)
                             for k, v in changes.items()})
        p.validate()
        return p

    def validate(self):
        if not (self.mass > 0 and self.gravity > 0):
            raise PlantError(f"plant: mass and gravity must be positive (got {self.mass}, {self.gravity})")
        J = np.array(self.inertia)
        if J.shape != (3, 3) or not np.allclose(J, J.T) or np.min(np.linalg.eigvalsh(J)) <= 0:
            raise PlantError(f"plant: inertia must be a symmetric positive definite 3x3 matrix, got {J.tolist()}")
        if len(self.disturbance_force) != 3 or not all(map(math.isfinite, self.disturbance_force)):
            raise PlantError(f"plant.disturbance_force: expected 3 finite numbers, got {self.disturbance_force}")
        if not math.isfinite(self.eps_M):
            raise PlantError(f"plant.eps_M: non-finite value {self.eps_M}")
        if self.coupling and not self.lever_arm > 0:
            raise PlantError(f"plant.lever_arm must be > 0 when coupling is on, got {self.lever_arm}")


def plant_params(cfg, **overrides):
    """PlantParams from a Config: vehicle mass, gravity and inertia (the plant and the controller
    share them), the drag extension's [vehicle] drag (the vehicle's linear drag: the plant has
    it when the config says so) and the [plant] section; `overrides` change [plant] fields
    (scenarios)."""
    v, pl = cfg.values, dict(cfg.plant)
    unknown = set(overrides) - set(pl)
    if unknown:
        raise PlantError(f"unknown plant field(s) {sorted(unknown)} (expected {sorted(pl)})")
    pl.update(overrides)
    p = PlantParams(float(v["mass"]), float(v["gravity"]),
                    tuple(tuple(map(float, row)) for row in np.asarray(v["inertia"])),
                    tuple(map(float, pl["disturbance_force"])), float(pl["eps_M"]),
                    float(pl["lever_arm"]), bool(pl["coupling"]),
                    None if getattr(cfg, "drag", None) is None else
                    tuple(tuple(map(float, row)) for row in np.asarray(cfg.drag)))
    p.validate()
    return p


# --- attitude algebra on floats --------------------------------------------------------------

def rot_R(q0, q1, q2, q3):
    """R = I + 2 S(q)^2 - 2 q0 S(q) = (1 - 2|q|^2) I + 2 q q^T - 2 q0 S(q), row-major nested tuples."""
    d = 1.0 - 2.0 * (q1 * q1 + q2 * q2 + q3 * q3)
    return ((d + 2 * q1 * q1, 2 * q1 * q2 + 2 * q0 * q3, 2 * q1 * q3 - 2 * q0 * q2),
            (2 * q2 * q1 - 2 * q0 * q3, d + 2 * q2 * q2, 2 * q2 * q3 + 2 * q0 * q1),
            (2 * q3 * q1 + 2 * q0 * q2, 2 * q3 * q2 - 2 * q0 * q1, d + 2 * q3 * q3))


def quat_normalize(x):
    """Renormalize the quaternion (entries 6:10) of a flat state in place; returns its norm."""
    n = math.sqrt(x[6] * x[6] + x[7] * x[7] + x[8] * x[8] + x[9] * x[9])
    if not n > 0 or not math.isfinite(n):
        raise PlantError(f"quaternion norm {n}: the simulation diverged")
    for i in range(6, 10):
        x[i] /= n
    return n


class Plant:
    """The model (3)-(6) with one set of PlantParams."""

    def __init__(self, params: PlantParams):
        params.validate()
        self.params = params
        J = np.array(params.inertia)
        self._J = params.inertia
        self._Jinv = tuple(tuple(map(float, row)) for row in np.linalg.inv(J))
        self._Fd = params.disturbance_force
        self._c = (1.0 / (params.mass * params.lever_arm)) if params.coupling else 0.0

    def rates(self, x, thrust, torque):
        """x' of (3)-(6) at state x (sequence of 13 floats) under thrust T (N) and torque u (N m);
        returns a list of 13 floats."""
        P = self.params
        m, g = P.mass, P.gravity
        vx, vy, vz = x[3], x[4], x[5]
        q0, q1, q2, q3 = x[6], x[7], x[8], x[9]
        w1, w2, w3 = x[10], x[11], x[12]
        u1, u2, u3 = torque[0], torque[1], torque[2]
        R = rot_R(q0, q1, q2, q3)
        Fx, Fy, Fz = self._Fd
        # (4): R^T z_hat is the third row of R; R^T S(z_hat) u with S(z_hat) u = (-u2, u1, 0)
        a = thrust / m
        c = self._c
        s1, s2 = -u2, u1
        dv1 = -a * R[2][0] - c * (R[0][0] * s1 + R[1][0] * s2) + Fx / m
        dv2 = -a * R[2][1] - c * (R[0][1] * s1 + R[1][1] * s2) + Fy / m
        dv3 = g - a * R[2][2] - c * (R[0][2] * s1 + R[1][2] * s2) + Fz / m
        if P.drag is not None:  # drag extension: the vehicle's linear drag -D v
            Dm = P.drag
            dv1 -= Dm[0][0] * vx + Dm[0][1] * vy + Dm[0][2] * vz
            dv2 -= Dm[1][0] * vx + Dm[1][1] * vy + Dm[1][2] * vz
            dv3 -= Dm[2][0] * vx + Dm[2][1] * vy + Dm[2][2] * vz
        # (5)
        dq0 = 0.5 * (-q1 * w1 - q2 * w2 - q3 * w3)
        dq1 = 0.5 * (q0 * w1 + q2 * w3 - q3 * w2)
        dq2 = 0.5 * (q0 * w2 + q3 * w1 - q1 * w3)
        dq3 = 0.5 * (q0 * w3 + q1 * w2 - q2 * w1)
        # (6): disturbance torque eps_M S(z_hat) R F_d, S(z_hat) b = (-b2, b1, 0)
        e = P.eps_M
        b1 = R[0][0] * Fx + R[0][1] * Fy + R[0][2] * Fz
        b2 = R[1][0] * Fx + R[1][1] * Fy + R[1][2] * Fz
        J = self._J
        h1 = J[0][0] * w1 + J[0][1] * w2 + J[0][2] * w3
        h2 = J[1][0] * w1 + J[1][1] * w2 + J[1][2] * w3
        h3 = J[2][0] * w1 + J[2][1] * w2 + J[2][2] * w3
        r1 = -(w2 * h3 - w3 * h2) - e * b2 + u1
        r2 = -(w3 * h1 - w1 * h3) + e * b1 + u2
        r3 = -(w1 * h2 - w2 * h1) + u3
        Ji = self._Jinv
        return [vx, vy, vz, dv1, dv2, dv3, dq0, dq1, dq2, dq3,
                Ji[0][0] * r1 + Ji[0][1] * r2 + Ji[0][2] * r3,
                Ji[1][0] * r1 + Ji[1][1] * r2 + Ji[1][2] * r3,
                Ji[2][0] * r1 + Ji[2][1] * r2 + Ji[2][2] * r3]

    def rk4_step(self, x, dt, thrust, torque):
        """One classical RK4 step of length dt with (T, u) held constant (zero-order hold), then
        the quaternion renormalized. x: sequence of 13 floats; returns a new list."""
        f = self.rates
        k1 = f(x, thrust, torque)
        k2 = f([xi + 0.5 * dt * ki for xi, ki in zip(x, k1)], thrust, torque)
        k3 = f([xi + 0.5 * dt * ki for xi, ki in zip(x, k2)], thrust, torque)
        k4 = f([xi + dt * ki for xi, ki in zip(x, k3)], thrust, torque)
        h = dt / 6.0
        out = [xi + h * (a + 2.0 * b + 2.0 * c + d) for xi, a, b, c, d in zip(x, k1, k2, k3, k4)]
        quat_normalize(out)
        return out


def initial_state(p=(0.0, 0.0, 0.0), v=(0.0, 0.0, 0.0), q=(1.0, 0.0, 0.0, 0.0),
                  omega=(0.0, 0.0, 0.0)):
    """A flat STATE vector (list of 13 floats); q is normalized (a clear error if it is zero)."""
    for name, val, n in (("p", p, 3), ("v", v, 3), ("q", q, 4), ("omega", omega, 3)):
        if len(val) != n or not all(math.isfinite(float(c)) for c in val):
            raise PlantError(f"initial state {name}: expected {n} finite numbers, got {val!r}")
    x = [float(c) for c in (*p, *v, *q, *omega)]
    quat_normalize(x)
    return x


def axis_angle_quaternion(axis, angle):
    """Q = (cos(angle/2), sin(angle/2) axis/|axis|): a rotation by `angle` (rad) about `axis`."""
    a = np.asarray(axis, dtype=float)
    n = np.linalg.norm(a)
    if not n > 0:
        raise PlantError(f"rotation axis must be non-zero, got {axis!r}")
    s = math.sin(angle / 2) / n
    return (math.cos(angle / 2), a[0] * s, a[1] * s, a[2] * s)
