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

at_margins gives the comparison at equal robustness: SE3Control with its x/y position gains
and its attitude gains (kp_att, kd_att, shared by roll, pitch and yaw) re-chosen as `vtolgen
gains` chooses vtolgen's, the slowest decay rate of the sampled loop maximized subject to the
tuner's limits (the gain and phase margins and the smallest damping ratio of
verify/gains/tuning.Limits, the presets' x2 / 30 deg / 0.3), none above its shipped value, the
thrust channel as shipped.

    python -m vtolgen.integrations.rotorpy.se3_margins     # both vehicles, 500 Hz
"""
import dataclasses
import math

import numpy as np

from vtolgen.verify.gains.sampled import MARGIN_MAX_GAIN, STABLE_TOL, _hold, loop_margins, s_plane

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


def closed_loop(channel, qp, rate=500.0, ctl=None):
    """(M, Gamma): one channel's nominal sampled loop x+ = M x + Gamma u, M = Phi - Gamma K,
    u an input added to the held command."""
    A, B, K = channel_model(channel, qp, ctl)
    Phi, Gam = discrete(A, B, rate)
    return Phi - Gam @ K, Gam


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


def modes(qp, rate=500.0, ctl=None, channels=CHANNELS):
    """(sigma, zeta): the slowest decay rate (1/s) and the smallest damping ratio over the
    nominal sampled loop's modes in `channels` (default every one; continuous equivalents
    s = ln(z) / dt, as verify/gains/tuning.py measures vtolgen's; a real mode has damping 1)."""
    s = []
    for ch in channels:
        s.append(s_plane(np.linalg.eigvals(closed_loop(ch, qp, rate, ctl)[0]), 1.0 / rate))
    s = np.concatenate(s)
    s = s[np.isfinite(s)]
    return float(np.min(-s.real)), float(np.min(-s.real / np.abs(s)))


# the position axis (ENU index) each channel's first state is: roll tilts toward y, pitch
# toward x; yaw moves no position at hover
POSITION_OF = {"thrust": 2, "roll": 1, "pitch": 0, "yaw": None}


def noise_covariance(qp, inputs, horizon, rate=500.0, ctl=None):
    """The position's response to white noise on the wrench reaching the motors, as
    verify/gains/sampled.command_noise_covariance gives vtolgen's: a sample inputs e_k (e_k
    independent, unit covariance; inputs 4 x r, rows CHANNELS in rotorpy's units: thrust N,
    moments N m FLU) added to the held command over period k; the covariance (3 x 3, m^2,
    ENU) of the position at t = horizon from rest. The channels are independent at hover and
    each drives its own position axis (POSITION_OF), so the covariance is diagonal whatever
    the inputs' correlation between channels."""
    inputs = np.asarray(inputs, float)
    if inputs.ndim != 2 or inputs.shape[0] != len(CHANNELS):
        raise ValueError(f"inputs: expected a {len(CHANNELS)} x r matrix, got shape "
                         f"{inputs.shape}")
    if not (math.isfinite(horizon) and horizon > 0):
        raise ValueError(f"horizon: expected a duration > 0 s, got {horizon!r}")
    P = np.zeros((3, 3))
    for i, ch in enumerate(CHANNELS):
        axis = POSITION_OF[ch]
        if axis is None:
            continue
        M, Gam = closed_loop(ch, qp, rate, ctl)
        x = Gam[:, 0] * float(np.linalg.norm(inputs[i]))
        for _ in range(int(round(horizon * rate))):
            P[axis, axis] += float(x[0] ** 2)
            x = M @ x
    return P


def _limits(min_gain_margin, min_phase_margin_deg, min_damping):
    """The tuner's limits (verify/gains/tuning.Limits defaults) where a value is not given."""
    from vtolgen.verify.gains.tuning import Limits
    d = {f.name: f.default for f in dataclasses.fields(Limits)}
    return tuple(d[k] if v is None else float(v) for k, v in (
        ("min_gain_margin", min_gain_margin), ("min_phase_margin_deg", min_phase_margin_deg),
        ("min_damping", min_damping)))


def meets(qp, ctl, rate=500.0, min_gain_margin=None, min_phase_margin_deg=None,
          min_damping=None, channels=CHANNELS):
    """Whether SE3Control `ctl` keeps the tuner's limits in `channels` (default every one;
    limits not given: the tuner's defaults): the nominal loop stable, the gain margins (up and
    down) at least min_gain_margin, the phase margins at least min_phase_margin_deg, every
    mode's damping ratio at least min_damping."""
    k, ph, zeta = _limits(min_gain_margin, min_phase_margin_deg, min_damping)
    try:
        m = [margins(ch, qp, rate, ctl) for ch in channels]
    except ValueError:                       # the nominal loop unstable
        return False
    return all(x["gain_up"] >= k and x["gain_down"] <= 1.0 / k and
               x["phase_margin_deg"] >= ph for x in m) and \
        modes(qp, rate, ctl, channels)[1] >= zeta


# at_margins' free gains, shared by the roll, pitch and yaw channels (the thrust channel is
# independent of them at hover and keeps its shipped gains): (name, indices or None for a
# scalar, grid range as factors of the shipped value, at most the shipped value)
FREE = (("kp_pos", (0, 1), (0.01, 1.0)), ("kd_pos", (0, 1), (0.01, 1.0)),
        ("kp_att", None, (1e-3, 1.0)), ("kd_att", None, (1e-3, 1.0)))
ATTITUDE = ("roll", "pitch", "yaw")


def at_margins(qp, rate=500.0, min_gain_margin=None, min_phase_margin_deg=None,
               min_damping=None, n=13, starts=8):
    """rotorpy's SE3Control(qp) made to keep the tuner's limits (meets; defaults those of
    `vtolgen gains`, the presets' x2 / 30 deg / 0.3) the way the tuner chooses vtolgen's
    gains: its horizontal position gains (kp_pos, kd_pos in x and y) and attitude gains
    (kp_att, kd_att), none above its shipped value, with the largest slowest decay rate of
    the roll, pitch and yaw channels' modes among those that keep the limits. Search: a
    logarithmic grid of n points per gain (FREE's ranges), then compass steps in the
    logarithms down to 0.1 % from each of the `starts` fastest grid points that keep the
    limits; the best end. The thrust channel keeps its shipped gains. Raises ValueError when
    the thrust channel or every grid point breaks the limits."""
    import itertools
    from rotorpy.controllers.quadrotor_control import SE3Control
    lim = _limits(min_gain_margin, min_phase_margin_deg, min_damping)
    ctl = SE3Control(qp)
    ctl.kp_pos, ctl.kd_pos = np.array(ctl.kp_pos, float), np.array(ctl.kd_pos, float)
    if not meets(qp, ctl, rate, *lim, channels=("thrust",)):
        raise ValueError(f"the shipped thrust channel breaks margins x{lim[0]:g} / "
                         f"{lim[1]:g} deg or damping {lim[2]:g}")
    base = [np.array(getattr(ctl, name), float) for name, _, _ in FREE]

    def with_gains(logs):
        for (name, idx, _), b, l in zip(FREE, base, logs):
            if idx is None:
                setattr(ctl, name, float(b) * math.exp(l))
            else:
                v = np.array(getattr(ctl, name), float)
                v[list(idx)] = b[list(idx)] * math.exp(l)
                setattr(ctl, name, v)
        return ctl

    his = [math.log(hi) for _, _, (_, hi) in FREE]

    def score(logs):                 # (keeps the limits, sigma): compared lexicographically
        if any(l > h + 1e-12 for l, h in zip(logs, his)):
            return (False, -math.inf)        # above the shipped value
        c = with_gains(logs)
        sigma = modes(qp, rate, c, ATTITUDE)[0]
        return (sigma > 0 and meets(qp, c, rate, *lim, channels=ATTITUDE), sigma)

    axes = [np.linspace(math.log(lo), math.log(hi), n) for _, _, (lo, hi) in FREE]
    grid = list(itertools.product(*axes))
    sig = np.array([modes(qp, rate, with_gains(g), ATTITUDE)[0] for g in grid])
    firsts = []
    for i in np.argsort(-sig, kind="stable"):    # the fastest first
        if sig[i] <= 0 or len(firsts) == starts:
            break
        if meets(qp, with_gains(grid[i]), rate, *lim, channels=ATTITUDE):
            firsts.append((list(grid[i]), (True, float(sig[i]))))
    if not firsts:
        raise ValueError(f"no grid point keeps margins x{lim[0]:g} / {lim[1]:g} deg and "
                         f"damping {lim[2]:g}")
    ends = []
    for logs, sc in firsts:
        step = min(float(a[1] - a[0]) for a in axes) / 2
        while step > 1e-3:
            moved = False
            for j in range(len(FREE)):
                for d in (step, -step):
                    cand_logs = list(logs)
                    cand_logs[j] += d
                    cand = score(cand_logs)
                    if cand > sc:
                        logs, sc, moved = cand_logs, cand, True
            if not moved:
                step /= 2
        ends.append((sc, logs))
    return with_gains(max(ends, key=lambda e: e[0])[1])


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
