"""Peer 2: a cascaded PID position/attitude controller of the kind flight stacks ship (the
structure of PX4's multicopter position and attitude controllers), written by us.

  position P      v_sp = r' + K_pp (r - p), with ||v_sp - r'|| <= v_max
  velocity PI     a_sp = r'' + K_pv (v_sp - v) + i_v,   i_v' = K_iv (v_sp - v)
  thrust vector   w = g z_hat - a_sp (the world vector u_t R^T z_hat must equal), limited:
                  w_z >= u_min, tilt atan(||w_xy|| / w_z) <= tilt_max, ||w|| <= u_max;
                  T = m ||w||, desired body z axis b3 = w / ||w||, heading b1 = (1, 0, 0)
  attitude P      Q_e = Q^-1 ⊙ Q_d,  Omega_sp = 2 K_att sign(q_e0) q_e   (PX4's quaternion law)
  rate PI         u = K_pr (Omega_sp - Omega) + i_w,   i_w' = K_ir (Omega_sp - Omega)
No derivative terms (D = 0), no body-rate feedforward, no gyroscopic compensation: a flight
stack's defaults. Anti-windup: conditional integration (a component of i_v stops integrating
while the thrust-vector limit is active and its error would drive further into it) plus clamps
||i_v|| <= delta_a + eps_alpha[1] (the same prior bound on F_d / m that the adaptive controller's
projection of theta2_hat uses) and |i_w,k| <= delta_b (the bound on the disturbance torque).

Fair tuning (verify/closed_loop/peers/common.py): per axis, the velocity PI and position P are chosen so that
the linearized translational loop s^3 + K_pv s^2 + (K_pv K_pp + K_iv) s + K_iv K_pp has exactly
the characteristic polynomial s^3 + c2 s^2 + c1 s + c0 of the adaptive controller's
translational loop including its estimate theta1_hat (both reject a constant force by an
integral-like state): K_pv = c2, K_pp the larger root of c2 K^2 - c1 K + c0 = 0, K_iv = c0 / K_pp
(when c1 < 2 sqrt(c2 c0) no cascade has that polynomial: K_pp = sqrt(c0 / c2), the nearest,
flagged in gains() as translation_matched_exactly = false).
The attitude P and rate P match the adaptive attitude core s^2 + a1 s + a0 (the loop
J phi'' = K_pr (-K_att phi - phi')): K_pr = J a1, K_att = a0 / a1. The rate integrator is not a
matched quantity (theta3_hat of (70) estimates a torque, it does not integrate the rate error):
K_ir = K_pr * 1 /s, close to PX4's default ratio of rate I to rate P (0.2 / 0.15 per s).
Limits: v_max = 5 m/s, tilt_max = 45 deg, thrust u_t in [0.24 g, 2 g] (PX4's MPC_TILTMAX_AIR and
a hover thrust of half the maximum with MPC_THR_MIN = 0.12).
"""
import math

import numpy as np

from .common import (PeerBase, R_wb, cross, Z_HAT, adaptive_attitude_poly, adaptive_translation_poly,
                     heading_vector, inertia_diag, quat_from_R_wb, quat_mul, split_reference)

RATE_I_OVER_P = 1.0          # 1/s, K_ir = RATE_I_OVER_P * K_pr
V_MAX = 5.0                  # m/s
TILT_MAX = math.radians(45.0)
U_MIN_G, U_MAX_G = 0.24, 2.0  # thrust limits in units of g (u_t = T / m)


def match_cubic(c2, c1, c0):
    """(K_pv, K_pp, K_iv) with s^3 + K_pv s^2 + (K_pv K_pp + K_iv) s + K_iv K_pp equal to
    s^3 + c2 s^2 + c1 s + c0: K_pv = c2, K_iv = c0 / K_pp and K_pp a root of
    c2 K^2 - c1 K + c0 = 0 (the larger). A cascade has c1 >= 2 sqrt(c2 c0); when the target has
    c1 < 2 sqrt(c2 c0) no cascade matches it exactly and K_pp = sqrt(c0 / c2) gives the nearest
    (c2, c0 exact, c1 = 2 sqrt(c2 c0)). Returns (K_pv, K_pp, K_iv, exact)."""
    if not (c2 > 0 and c1 > 0 and c0 > 0):
        raise ValueError(f"pid: the target polynomial s^3 + {c2:.4g} s^2 + {c1:.4g} s + {c0:.4g} "
                         "is not Hurwitz-positive")
    disc = c1 * c1 - 4.0 * c2 * c0
    if disc < 0:
        kpp = math.sqrt(c0 / c2)
        return c2, kpp, c0 / kpp, False
    kpp = (c1 + math.sqrt(disc)) / (2.0 * c2)
    return c2, kpp, c0 / kpp, True


class CascadedPID(PeerBase):
    name = "pid"
    n_state = 6   # i_v (3, m/s^2), i_w (3, N m)

    def __init__(self, mass, gravity, K_pp, K_pv, K_iv, K_att, K_pr, K_ir, i_v_max, i_w_max,
                 v_max=V_MAX, tilt_max=TILT_MAX, u_min_g=U_MIN_G, u_max_g=U_MAX_G,
                 matched_exactly=None):
        self.m, self.g = float(mass), float(gravity)
        self.matched_exactly = matched_exactly
        self.K_pp, self.K_pv, self.K_iv = (np.asarray(k, dtype=float) for k in (K_pp, K_pv, K_iv))
        self.K_att, self.K_pr, self.K_ir = (np.asarray(k, dtype=float) for k in (K_att, K_pr, K_ir))
        for name in ("K_pp", "K_pv", "K_iv", "K_att", "K_pr", "K_ir"):
            k = getattr(self, name)
            if k.shape != (3,) or not np.all(k >= 0) or not np.all(np.isfinite(k)):
                raise ValueError(f"pid: {name} must be 3 non-negative numbers, got {k}")
        self.i_v_max, self.i_w_max = float(i_v_max), float(i_w_max)
        self.v_max, self.tilt_max = float(v_max), float(tilt_max)
        self.u_min, self.u_max = u_min_g * self.g, u_max_g * self.g
        self.reset()

    @classmethod
    def from_config(cls, cfg):
        """Gains by the fair-tuning rule of the module docstring."""
        v = cfg.values
        trans = adaptive_translation_poly(cfg)
        K = [match_cubic(*trans[i, 1:]) for i in range(3)]
        att = adaptive_attitude_poly(cfg)
        J = inertia_diag(cfg)
        K_pr = [J[i] * att[i, 1] for i in range(3)]
        K_att = [att[i, 2] / att[i, 1] for i in range(3)]
        return cls(v["mass"], v["gravity"], K_pp=[k[1] for k in K], K_pv=[k[0] for k in K],
                   K_iv=[k[2] for k in K], K_att=K_att, K_pr=K_pr,
                   K_ir=[RATE_I_OVER_P * k for k in K_pr],
                   i_v_max=v["delta_a"] + float(v["eps_alpha"][1]), i_w_max=v["delta_b"],
                   matched_exactly=all(k[3] for k in K))

    def gains(self):
        return {k: getattr(self, k).tolist() for k in ("K_pp", "K_pv", "K_iv", "K_att", "K_pr", "K_ir")} | {
            "i_v_max": self.i_v_max, "i_w_max": self.i_w_max, "v_max": self.v_max,
            "tilt_max_deg": math.degrees(self.tilt_max), "u_min": self.u_min, "u_max": self.u_max,
            "translation_matched_exactly": self.matched_exactly}

    def thrust_vector_limit(self, w):
        """The flight-stack limits on w = g z_hat - a_sp: vertical floor, tilt, magnitude."""
        w = w.copy()
        w[2] = max(w[2], self.u_min)
        h = math.hypot(w[0], w[1])
        hmax = w[2] * math.tan(self.tilt_max)
        if h > hmax:
            w[0:2] *= hmax / h
        n = np.linalg.norm(w)
        if n > self.u_max:
            # keep the vertical component (altitude first, as PX4 does), shorten the horizontal
            w[2] = min(w[2], self.u_max)
            hmax = math.sqrt(max(self.u_max ** 2 - w[2] ** 2, 0.0))
            h = math.hypot(w[0], w[1])
            if h > hmax:
                w[0:2] *= hmax / h
        return w

    def evaluate(self, x, z, ref):
        x = np.asarray(x, dtype=float)
        r, heading = split_reference(ref)
        p, v, q, Om = x[0:3], x[3:6], x[6:10], x[10:13]
        i_v, i_w = np.asarray(z[0:3], dtype=float), np.asarray(z[3:6], dtype=float)
        # position P -> velocity setpoint (limited)
        dv = self.K_pp * (r[0] - p)
        n = np.linalg.norm(dv)
        if n > self.v_max:
            dv *= self.v_max / n
        ev = r[1] + dv - v
        # velocity PI -> acceleration -> limited thrust vector
        a_sp = r[2] + self.K_pv * ev + i_v
        w_raw = self.g * Z_HAT - a_sp
        w = self.thrust_vector_limit(w_raw)
        # conditional integration: the limit reduced -a_sp by (w_raw - w); freeze a component
        # whose error pushes a_sp further in the direction the limit removed
        cut = w_raw - w                         # = a_sat - a_sp
        i_v_dot = self.K_iv * ev
        freeze = (np.abs(cut) > 1e-12) & (i_v_dot * cut < 0)
        i_v_dot = np.where(freeze, 0.0, i_v_dot)
        i_v_dot = self._clamp_rate(i_v, i_v_dot, self.i_v_max, norm=True)
        u_t = float(np.linalg.norm(w))
        b3 = w / u_t
        b1h = heading_vector((1.0, 0.0, 0.0), heading)[0]  # the reference's heading
        b2 = cross(b3, b1h)
        b2 /= np.linalg.norm(b2)
        b1 = cross(b2, b3)
        Qd = quat_from_R_wb(np.column_stack([b1, b2, b3]))
        # attitude P (PX4): Q_e = Q^-1 ⊙ Q_d, Omega_sp = 2 K_att sign(q_e0) q_e
        Qe = quat_mul(np.concatenate([[q[0]], -q[1:4]]), Qd)
        sgn = 1.0 if Qe[0] >= 0 else -1.0
        # plus the yaw-rate feedforward psi' about world z, in body axes (as PX4 does)
        Om_sp = 2.0 * self.K_att * sgn * Qe[1:4] + heading[1] * (R_wb(q).T @ Z_HAT)
        ew = Om_sp - Om
        torque = self.K_pr * ew + i_w
        i_w_dot = self._clamp_rate(i_w, self.K_ir * ew, self.i_w_max, norm=False)
        return self.m * u_t, torque.tolist(), np.concatenate([i_v_dot, i_w_dot]).tolist(), \
            {"saturated": bool(np.any(np.abs(cut) > 1e-12)),
             "att_err": float(2.0 * math.acos(min(1.0, abs(Qe[0]))))}

    @staticmethod
    def _clamp_rate(i, di, bound, norm):
        """No integration outward at the clamp (so the continuous setting respects it too)."""
        if norm:
            n = np.linalg.norm(i)
            if n >= bound and i @ di > 0:
                return di - i * (i @ di) / (n * n)
            return di
        return np.where((np.abs(i) >= bound) & (i * di > 0), 0.0, di)

    def clamp_state(self, z):
        i_v, i_w = np.asarray(z[0:3]), np.asarray(z[3:6])
        n = np.linalg.norm(i_v)
        if n > self.i_v_max:
            i_v = i_v * (self.i_v_max / n)
        i_w = np.clip(i_w, -self.i_w_max, self.i_w_max)
        return np.concatenate([i_v, i_w]).tolist()
