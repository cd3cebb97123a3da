"""The robustness margins of rotorpy's SE3Control as it flies in rotorpy, in the sense in which
`vtolgen gains` reports vtolgen's (verify/gains/sampled.py): the loop linearized at hover, the
rotor lag, the controller sampled with zero-order hold at the control rate, the loop broken at
the actuator, and the smallest gain or phase change in that channel that makes the discrete
closed loop unstable (bisection on its spectral radius).

At hover the linearization of SE3Control in rotorpy's Multirotor splits into independent
channels (a symmetric vehicle, small angles, ENU/FLU, yaw 0; controllers/quadrotor_control.py
of rotorpy 3.0.0):
  roll, pitch   position p, velocity v, tilt theta, body rate w, lagged moment M:
                p' = v, v' = g theta (roll: -g theta), theta' = w, w' = M / I,
                M' = (M_c - M) / tau;  the command
                M_c = I (-kp_att (theta - theta_d) - kd_att w),  theta_d = (-kp_pos p - kd_pos v) / g
                (roll: -(...) / g; the same loop, sign for sign)
  thrust        z, v_z, lagged thrust T:  z' = v_z, v_z' = (T - m g) / m,  T' = (T_c - T) / tau,
                T_c = m (-kp_z z - kd_z v_z + g)
  yaw           psi, w_z, lagged moment:  M_c = I_zz (-kp_att psi - kd_att w_z)
The rotor lag is rotorpy's first-order rotor speed lag (tau_m); linearized at the hover speed the
rotor thrust and so every wrench channel follow their commands with the same time constant.
Aerodynamic drag is left out, as in vtolgen's analysis.

    python -m vtolgen.integrations.rotorpy.se3_margins     # both vehicles, 500 Hz
"""
import math

import numpy as np

from vtolgen.verify.gains.sampled import MARGIN_MAX_GAIN, STABLE_TOL, _hold, loop_margins

G = 9.81              # m/s^2, rotorpy's Multirotor
CHANNELS = ("thrust", "roll", "pitch", "yaw")


def channel_model(channel, qp, ctl=None):
    """(A, B, K) of one channel: x' = A x + B u, the controller u = -K x (state feedback on the
    sampled state), the last state the lagged actuator. The gains are those of `ctl`, an
    SE3Control (default: rotorpy's SE3Control(qp) as it ships; e.g. flights.matched_se3)."""
    if ctl is None:
        from rotorpy.controllers.quadrotor_control import SE3Control
        ctl = SE3Control(qp)
    kp, kd = np.asarray(ctl.kp_pos, float), np.asarray(ctl.kd_pos, float)
    ka, kw, gc = float(ctl.kp_att), float(ctl.kd_att), float(ctl.g)   # gc: the controller's g
    tau, m = float(qp["tau_m"]), float(qp["mass"])
    if channel in ("roll", "pitch"):
        axis = 1 if channel == "roll" else 0                # roll tilts toward y, pitch toward x
        I = float(qp["Ixx"] if channel == "roll" else qp["Iyy"])
        s = -1.0 if channel == "roll" else 1.0              # a_y = -g roll, a_x = g pitch
        A = np.zeros((5, 5))
        A[0, 1], A[1, 2], A[2, 3], A[3, 4], A[4, 4] = 1.0, s * G, 1.0, 1.0 / I, -1.0 / tau
        B = np.array([[0.0], [0.0], [0.0], [0.0], [1.0 / tau]])
        # M_c = I (-ka (theta - s (-kp p - kd v) / g) - kw w)
        K = I * np.array([[ka * s * kp[axis] / gc, ka * s * kd[axis] / gc, ka, kw, 0.0]])
        return A, B, K
    if channel == "thrust":
        A = np.array([[0.0, 1.0, 0.0], [0.0, 0.0, 1.0 / m], [0.0, 0.0, -1.0 / tau]])
        B = np.array([[0.0], [0.0], [1.0 / tau]])
        K = m * np.array([[kp[2], kd[2], 0.0]])           # deviations from hover (T = m g)
        return A, B, K
    if channel == "yaw":
        I = float(qp["Izz"])
        A = np.array([[0.0, 1.0, 0.0], [0.0, 0.0, 1.0 / I], [0.0, 0.0, -1.0 / tau]])
        B = np.array([[0.0], [0.0], [1.0 / tau]])
        K = I * np.array([[ka, kw, 0.0]])
        return A, B, K
    raise ValueError(f"unknown channel {channel!r} (one of {', '.join(CHANNELS)})")


def discrete(A, B, rate):
    """(Phi, Gamma): the plant over one control period with zero-order hold."""
    if not (math.isfinite(rate) and rate > 0):
        raise ValueError(f"rate: expected a finite rate > 0 Hz, got {rate!r}")
    return _hold(A, B, 1.0 / rate)


def stable(Phi, Gam, K, k=1.0):
    """The sampled loop x+ = (Phi - Gam k K) x with the complex or real factor k put into the
    broken actuator channel: spectral radius below 1."""
    return float(np.max(np.abs(np.linalg.eigvals(Phi - k * (Gam @ K))))) < 1.0 - STABLE_TOL


def margins(channel, qp, rate=500.0, ctl=None):
    """The margins of one channel (verify/gains/sampled.py loop_margins: gain up and down,
    gain margin in dB, phase margin in degrees)."""
    A, B, K = channel_model(channel, qp, ctl)
    Phi, Gam = discrete(A, B, rate)
    if not stable(Phi, Gam, K):
        raise ValueError(f"{channel}: the nominal sampled loop is unstable (no margins)")
    return loop_margins(lambda k: stable(Phi, Gam, K, k))


def loop_frequency_response(channel, qp, rate=500.0, n=200001, ctl=None):
    """The broken loop L(e^{j w dt}) = K (zI - Phi)^-1 Gam on w in (0, pi / dt): the Nyquist
    view of the same margins (an independent check of the bisection)."""
    A, B, K = channel_model(channel, qp, ctl)
    Phi, Gam = discrete(A, B, rate)
    w = np.geomspace(1e-3, math.pi * rate, n)[:-1]          # below the Nyquist frequency
    z = np.exp(1j * w / rate)
    M = z[:, None, None] * np.eye(Phi.shape[0]) - Phi        # one (zI - Phi) per frequency
    X = np.linalg.solve(M, np.broadcast_to(Gam.astype(complex), (len(z),) + Gam.shape))
    return w, (K @ X)[:, 0, 0]


def table(rate=500.0):
    """Markdown: SE3Control's margins per channel on rotorpy's crazyflie and hummingbird."""
    from .flights import vehicle_params
    rows = ["| vehicle (motor lag) | channel | gain x down .. x up (dB) | phase margin |",
            "|---|---|---|---|"]
    for v in ("crazyflie", "hummingbird"):
        qp = vehicle_params(v)
        for ch in CHANNELS:
            m = margins(ch, qp, rate)
            up = "100+" if m["gain_up"] >= MARGIN_MAX_GAIN else f"{m['gain_up']:.3g}"
            rows.append(f"| {v} ({1e3 * qp['tau_m']:.0f} ms) | {ch} | x{m['gain_down']:.3g} .. "
                        f"x{up} ({m['gain_margin_db']:.1f} dB) | {m['phase_margin_deg']:.1f} deg |")
    return f"rotorpy SE3Control, shipped gains, {rate:g} Hz ZOH, loop broken at the actuator\n\n" + \
        "\n".join(rows)


if __name__ == "__main__":
    print(table())
