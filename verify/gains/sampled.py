"""The closed loop as a flight stack runs it, linearized at hover: motor lag, sampling with
zero-order hold at the control rate, an optional delay; and its robustness margins.

The continuous design model of verify/gains/linearize.py (plant (3)-(6) without coupling + the
estimates) assumes the commanded thrust and torque act at once and the controller runs
continuously. A real vehicle has neither:

  motors     each rotor's thrust follows its command with a first-order lag of time constant
             tau (rotor speed lag; linearized at hover, the rotor thrust has the same time
             constant). With one tau for all rotors and a linear mixer, the wrench
             a = (u_t, torque) follows the command c the same way:  a' = (h - a) / tau
             (tau = 0: a = h, no lag).
  sampling   the controller (the C runtime) samples the state at t_k = k dt, dt = 1 / rate,
             computes c_k = c(y_k, theta_hat_k) and advances the estimates by explicit Euler,
             theta_hat_{k+1} = theta_hat_k + dt theta_hat'(y_k, theta_hat_k) (runtime header,
             section 4; the radial clip is inactive near hover under Assumption 2); c_k is
             held (zero-order hold) until the next sample.
  delay      the held command reaches the motors `delay` seconds late: on [t_k, t_{k+1}) the
             motors get c_{k-m-1} for the first r seconds and c_{k-m} afterwards
             (delay = m dt + r, 0 <= r < dt). A pure delay anywhere in the single loop (state
             measurement or command) gives the same closed-loop eigenvalues, so this is also
             a state (measurement) delay.

The exact discretization of the linear plant + motor model over one period gives the
discrete closed-loop map X_{k+1} = M X_k, X = (p, v, eps, Omega, a, theta_hat, buffered
commands): Phi = e^{A_c dt}, and the hold integrals from one block matrix exponential. Its
eigenvalues z are reported as continuous equivalents s = ln(z) / dt (decay rate -ln|z| / dt),
so that the numbers compare with the continuous analysis. The neutral directions of the
continuous analysis (estimate combinations producing no torque) stay exactly neutral (z = 1)
and are projected out the same way.

Margins, with the loop broken at the actuator (where the command enters the motors): a gain
k (real, gain margin) or a phase e^{-j phi} (phase margin) is put into one command channel
(thrust, roll, pitch or yaw torque; the other three stay closed: "loop at a time"), or into all
four at once ("simultaneous"), and the margin is the smallest change that makes the discrete
closed loop unstable, found by bisection on its spectral radius. This is exactly the classical
gain and phase margin of the broken loop (the critical point of the Nyquist plot), computed
without drawing it and valid for an open loop that is itself unstable. The delay margin is
the extra delay (all channels) that destabilizes it. The phase margin of a channel divided by
its crossover frequency would give the same kind of number per channel; the delay margin is
reported because a delay is what a flight stack adds.

Sensitivity to actuator noise (command_noise_covariance): white noise added to the wrench that
reaches the motors, held over each period, and the covariance of the position it leaves after
a horizon; integrations/rotorpy/rotor_noise.py maps rotor speed noise onto it and compares it
with flights.
"""
import functools
import math
from dataclasses import dataclass

import casadi as ca
import numpy as np

from vtolgen.derive import chain
from vtolgen.derive.params import CONFIG, DERIVED, derived_constants

from vtolgen.verify.gains import linearize as L

CHANNELS = ("thrust", "roll", "pitch", "yaw")
N_PLANT = 12          # p, v, eps, Omega in the chart coordinates of verify/gains/linearize.py
N_CMD = 4             # u_t (m/s^2, thrust / m), torque (N m, body FRD)
N_EST = 9
# A closed loop is stable when every non-neutral |z| < 1 - STABLE_TOL, except the weakly
# identifiable estimate modes (as many as the continuous analysis finds, decay rates 1e-7 to
# 1e-3 1/s: within WEAK_BAND of the unit circle), which must only not grow (|z| <= 1 +
# STABLE_TOL): their distance from 1 is of the order of the eigenvalues' rounding.
STABLE_TOL = 1e-12
WEAK_BAND = 1e-5
MARGIN_MAX_GAIN = 100.0     # gain margins are searched up to this factor (40 dB)
BISECT_STEPS = 40


@dataclass(frozen=True)
class LoopModel:
    """What the continuous design model leaves out. rate None: continuous control."""
    rate: float | None = None     # Hz, the control rate (zero-order hold)
    motor_tau: float = 0.0        # s, first-order rotor thrust time constant (0: none)
    delay: float = 0.0            # s, command (or state) delay

    def __post_init__(self):
        if self.rate is not None and not (math.isfinite(self.rate) and self.rate > 0):
            raise ValueError(f"control rate must be a positive number of Hz, got {self.rate}")
        if not (math.isfinite(self.motor_tau) and self.motor_tau >= 0):
            raise ValueError(f"motor time constant must be >= 0 s, got {self.motor_tau}")
        if not (math.isfinite(self.delay) and self.delay >= 0):
            raise ValueError(f"delay must be >= 0 s, got {self.delay}")
        if self.delay > 0 and self.rate is None:
            raise ValueError("a delay needs a control rate (the delay is applied to the held "
                             "commands)")

    @property
    def dt(self):
        return None if self.rate is None else 1.0 / self.rate

    def describe(self):
        parts = [f"control rate {self.rate:g} Hz (ZOH)" if self.rate else "continuous control"]
        parts.append(f"motor time constant {1e3 * self.motor_tau:g} ms" if self.motor_tau
                     else "no motor lag")
        if self.delay:
            parts.append(f"delay {1e3 * self.delay:g} ms")
        return ", ".join(parts)

    @staticmethod
    def from_config(cfg, rate=None, motor_tau=None, delay=None):
        """The config's [runtime] rate_hz and delay and [vehicle.motors] time_constant, each
        overridable; absent: continuous control, no lag, no delay."""
        rt = getattr(cfg, "runtime", None) or {}
        mot = getattr(cfg, "motors", None)
        tau = (mot.time_constant if mot is not None else None) or 0.0
        return LoopModel(rate if rate is not None else rt.get("rate_hz"),
                         motor_tau if motor_tau is not None else float(tau),
                         delay if delay is not None else float(rt.get("delay", 0.0)))


# --- the open-loop blocks ------------------------------------------------------------------

@functools.lru_cache(maxsize=4)
def blocks_function(n):
    """CasADi Function of the Jacobian blocks at a chart point y (21) and applied wrench a (4):
    (Ap, Bp) of the plant rates (12) in (y_plant, a); (Cy, Ce) of the command (u_t, torque) in
    (y_plant, theta_hat); (Ry, Re) of the estimate rates (9) in (y_plant, theta_hat)."""
    inputs, _, out = chain.build_chain(n)
    x_flat, est_flat, ref_flat, par_flat = (inputs[k][0] for k in ("x", "est", "ref", "par"))
    ctrl = ca.Function("ctrl", [x_flat, est_flat, ref_flat, par_flat],
                       [out["u_t"], out["torque"], out["theta1_dot"], out["theta2_dot"],
                        out["theta3_dot"]])
    cfg_flat, cfgv = CONFIG.sym("cfg")
    P = derived_constants(cfgv, n)
    par = DERIVED.flatten_sx(P)
    dist = ca.SX.sym("dist", 6)
    ref = ca.SX.sym("ref", chain.REFERENCE.size)
    Q_eq = ca.SX.sym("Q_eq", 4)
    y = ca.SX.sym("y", L.N_CHART)
    a = ca.SX.sym("a", N_CMD)
    yp, est = y[0:N_PLANT], y[N_PLANT:]
    p, v, eps, Omega = y[0:3], y[3:6], y[6:9], y[9:12]
    Q = L.chart_Q(Q_eq, eps)
    _, vd, _, Od = L.plant_rates_3_6(Q, v, Omega, a[0], a[1:4], P, dist[0:3], dist[3:6])
    plant = ca.vertcat(v, vd, L.chart_eps_dot(eps, Omega), Od)
    u_t, torque, d1, d2, d3 = ctrl(ca.vertcat(p, v, Q, Omega), est, ref, par)
    cmd = ca.vertcat(u_t, torque)
    rates = ca.vertcat(d1, d2, d3)
    return ca.Function("sampled_blocks", [y, a, cfg_flat, dist, ref, Q_eq],
                       [ca.jacobian(plant, yp), ca.jacobian(plant, a), ca.jacobian(cmd, yp),
                        ca.jacobian(cmd, est), ca.jacobian(rates, yp), ca.jacobian(rates, est),
                        cmd])


def open_loop_blocks(cfg, dist=None):
    """The blocks at the hover equilibrium (the applied wrench = the command there), the
    equilibrium tuple of linearize.hover_equilibrium and the continuous analysis' neutral
    basis (21 x k) and modes."""
    xq, Q_eq, ref, d, resid = L.hover_equilibrium(cfg, dist)
    y0 = L.chart_of(xq, Q_eq)[0]
    f = blocks_function(cfg.n)
    c0 = np.asarray(f(y0, np.zeros(N_CMD), cfg.vector(), d, ref, Q_eq)[6]).ravel()
    Ap, Bp, Cy, Ce, Ry, Re, _ = (np.asarray(m) for m in f(y0, c0, cfg.vector(), d, ref, Q_eq))
    return {"Ap": Ap, "Bp": Bp, "Cy": Cy, "Ce": Ce, "Ry": Ry, "Re": Re, "c0": c0,
            "equilibrium": (xq, Q_eq, ref, d, resid)}


def continuous_matrix(B, motor_tau=0.0):
    """The continuous closed loop on (y_plant, [a], theta_hat): with tau = 0 exactly the
    Jacobian of verify/gains/linearize.py (tested), with tau > 0 the lagged loop."""
    Ap, Bp, Cy, Ce, Ry, Re = (B[k] for k in ("Ap", "Bp", "Cy", "Ce", "Ry", "Re"))
    if motor_tau == 0:
        return np.block([[Ap + Bp @ Cy, Bp @ Ce], [Ry, Re]])
    z = np.zeros
    return np.block([[Ap, Bp, z((N_PLANT, N_EST))],
                     [Cy / motor_tau, -np.eye(N_CMD) / motor_tau, Ce / motor_tau],
                     [Ry, z((N_EST, N_CMD)), Re]])


def _plant_with_motors(B, tau):
    """(A_c, B_c) of the plant + motor model driven by the held command h."""
    Ap, Bp = B["Ap"], B["Bp"]
    if tau == 0:
        return Ap, Bp
    Ac = np.block([[Ap, Bp], [np.zeros((N_CMD, N_PLANT)), -np.eye(N_CMD) / tau]])
    Bc = np.vstack([np.zeros((N_PLANT, N_CMD)), np.eye(N_CMD) / tau])
    return Ac, Bc


def _hold(Ac, Bc, s):
    """(e^{Ac s}, int_0^s e^{Ac r} dr Bc) from one block matrix exponential."""
    n, m = Bc.shape
    Mx = np.zeros((n + m, n + m))
    Mx[:n, :n], Mx[:n, n:] = Ac * s, Bc * s
    E = L.expm(Mx)
    return E[:n, :n], E[:n, n:]


class Discrete:
    """The discrete closed-loop map of one LoopModel (rate given): M(gains) for a complex
    gain per command channel, its eigenvalues on the complement of the neutral directions."""

    def __init__(self, B, model, null_basis, n_weak=0):
        if model.rate is None:
            raise ValueError("a discrete loop needs a control rate")
        self.B, self.model, self.n_weak = B, model, n_weak
        dt = model.dt
        Ac, Bc = _plant_with_motors(B, model.motor_tau)
        self.na = Ac.shape[0]
        m = int(math.floor(model.delay / dt + 1e-12))
        r = model.delay - m * dt
        if r < 1e-12 * dt:
            r = 0.0
        Phi, G_full = _hold(Ac, Bc, dt)
        self.G_full = G_full                  # a command held over one whole period
        if r == 0.0:
            self.G = {m: G_full}              # command c_{k-m} over the whole period
        else:
            E_late, G_late = _hold(Ac, Bc, dt - r)
            _, G_r = _hold(Ac, Bc, r)
            self.G = {m + 1: E_late @ G_r, m: G_late}
        self.n_buf = max(self.G)              # buffered past commands c_{k-1} .. c_{k-n_buf}
        self.Phi, self.dt = Phi, dt
        self.n = self.na + N_EST + N_CMD * self.n_buf
        # the command as a row block of X: c_k = Cy y_plant + Ce theta_hat
        C = np.zeros((N_CMD, self.n))
        C[:, :N_PLANT] = B["Cy"]
        C[:, self.na:self.na + N_EST] = B["Ce"]
        self.C = C
        # neutral directions: the continuous null basis' estimate part, embedded
        est = slice(N_PLANT, N_PLANT + N_EST)
        k = null_basis.shape[1]
        N = np.zeros((self.n, k))
        N[self.na:self.na + N_EST, :] = null_basis[est, :]
        self.N = N
        Qf, _ = np.linalg.qr(np.hstack([N, np.eye(self.n)]))
        self.T = np.hstack([N, Qf[:, k:self.n]])
        self.k = k

    def matrix(self, gains=None):
        """M for the complex (or real) gain vector in the 4 command channels (None: 1)."""
        g = np.ones(N_CMD) if gains is None else np.asarray(gains)
        dtype = complex if np.iscomplexobj(g) else float
        na, n, dt, B = self.na, self.n, self.dt, self.B
        M = np.zeros((n, n), dtype)
        M[:na, :na] = self.Phi
        for lag, G in self.G.items():
            Gg = G * g[None, :]
            if lag == 0:
                M[:na, :] += Gg @ self.C
            else:
                j = na + N_EST + N_CMD * (lag - 1)
                M[:na, j:j + N_CMD] += Gg
        e = slice(na, na + N_EST)
        M[e, :N_PLANT] = dt * B["Ry"]
        M[e, e] = np.eye(N_EST) + dt * B["Re"]
        if self.n_buf:
            j0 = na + N_EST
            M[j0:j0 + N_CMD, :] = self.C
            for i in range(1, self.n_buf):
                a = j0 + N_CMD * i
                M[a:a + N_CMD, a - N_CMD:a] = np.eye(N_CMD)
        return M

    def complement(self, M):
        """The block of T^-1 M T acting on the complement of the neutral directions (M N = N
        exactly: the neutral estimate combinations change neither command nor rates)."""
        Z = self.T.T @ M @ self.T
        return Z[self.k:, self.k:]

    def eigenvalues(self, gains=None):
        return np.linalg.eigvals(self.complement(self.matrix(gains)))

    def spectral_radius(self, gains=None):
        """max |z| over the modes other than the weak ones (see STABLE_TOL); a weak mode
        that grows (|z| > 1 + STABLE_TOL) counts with its |z|."""
        r = np.sort(np.abs(self.eigenvalues(gains)))[::-1]
        w = 0
        while w < min(self.n_weak, len(r)) and abs(r[w] - 1) < WEAK_BAND:
            if r[w] > 1 + STABLE_TOL:
                return float(r[w])
            w += 1
        return float(r[w]) if w < len(r) else 0.0

    def stable(self, gains=None):
        return self.spectral_radius(gains) < 1 - STABLE_TOL

    def neutral_residual(self):
        """||M N - N|| / ||M||: the claim that the neutral directions stay exactly neutral."""
        M = self.matrix()
        return float(np.linalg.norm(M @ self.N - self.N) / np.linalg.norm(M)) if self.k else 0.0


def s_plane(z, dt):
    """Continuous equivalents s = ln(z) / dt (z = 0, a pure delay state: -inf)."""
    z = np.asarray(z, complex)
    with np.errstate(divide="ignore"):
        return np.where(np.abs(z) > 0, np.log(np.where(np.abs(z) > 0, z, 1)) / dt, -np.inf)


# --- margins --------------------------------------------------------------------------------

def _bisect(stable_at, lo, hi, steps=BISECT_STEPS, geometric=False):
    """Largest x in [lo, hi] with stable_at on [lo, x] assuming stable_at(lo); hi if stable
    there too."""
    if stable_at(hi):
        return hi
    for _ in range(steps):
        mid = math.sqrt(lo * hi) if geometric else 0.5 * (lo + hi)
        if stable_at(mid):
            lo = mid
        else:
            hi = mid
    return lo


def channel_gains(which, value):
    g = np.ones(N_CMD, dtype=complex if isinstance(value, complex) else float)
    if which == "all":
        g[:] = value
    else:
        g[CHANNELS.index(which)] = value
    return g


def loop_margins(stable_at):
    """The margins of one broken loop, given stable_at(k): whether the closed loop is stable
    with the real or complex factor k in the broken channel (k = 1: the nominal loop, assumed
    stable). Gain margins (upper: the smallest k > 1, lower: the largest k < 1 that
    destabilize; MARGIN_MAX_GAIN and 1 / MARGIN_MAX_GAIN when none is found up to them), and the
    phase margin (the smallest phase lag phi in (0, 180] deg, k = e^{-j phi}, that
    destabilizes; 180: none)."""
    up = _bisect(stable_at, 1.0, MARGIN_MAX_GAIN, geometric=True)
    # downward: stable at k=1, search toward 0 (k = 1/x with x up to MARGIN_MAX_GAIN)
    down = 1.0 / _bisect(lambda x: stable_at(1.0 / x), 1.0, MARGIN_MAX_GAIN, geometric=True)
    ph = _bisect(lambda p: stable_at(complex(np.exp(-1j * p))), 0.0, math.pi)
    return {"gain_up": up, "gain_down": down,
            "gain_margin_db": 20 * math.log10(min(up, 1.0 / down)),
            "phase_margin_deg": math.degrees(ph)}


def margins(disc, channels=CHANNELS + ("all",)):
    """loop_margins per channel (the loop broken at that command, the other three closed) and
    for all channels at once. Only meaningful for a stable nominal loop."""
    return {ch: loop_margins(lambda k, ch=ch: disc.stable(channel_gains(ch, k)))
            for ch in channels}


def delay_margin(B, model, null_basis, n_weak=0, max_delay=None):
    """The extra delay (s, on every channel) that destabilizes the discrete loop, by
    bisection (max_delay, default max(50 periods, 0.1 s): reported as that when none is
    found)."""
    dt = model.dt
    max_delay = max(50 * dt, 0.1) if max_delay is None else max_delay

    def stable_with(extra):
        return Discrete(B, LoopModel(model.rate, model.motor_tau, model.delay + extra),
                        null_basis, n_weak).stable()
    if not stable_with(0.0):
        return 0.0
    return _bisect(stable_with, 0.0, max_delay, steps=24)


# --- sensitivity to actuator noise ---------------------------------------------------------

def command_noise_covariance(disc, inputs, horizon):
    """The position's response to white noise on the wrench reaching the motors: a sample
    w_k = inputs e_k (e_k independent, zero mean, unit covariance; inputs N_CMD x r, in the
    command's units: u_t m/s^2, torque N m) added to the held command over period k. Returns
    the covariance (3 x 3, m^2, NED) of the position at t = horizon from a loop at rest:
    sum_j (C M^j G inputs)(C M^j G inputs)^T over the horizon's periods, the finite-horizon
    value of the recursion P+ = M P M^T + G inputs inputs^T G^T. Finite because the weakly
    identifiable estimate modes (|z| within WEAK_BAND of 1) would make a stationary value one
    of hours."""
    inputs = np.asarray(inputs, float)
    if inputs.ndim != 2 or inputs.shape[0] != N_CMD:
        raise ValueError(f"inputs: expected a {N_CMD} x r matrix, got shape {inputs.shape}")
    if not (math.isfinite(horizon) and horizon > 0):
        raise ValueError(f"horizon: expected a duration > 0 s, got {horizon!r}")
    M = disc.matrix()
    X = np.zeros((disc.n, inputs.shape[1]))
    X[:disc.na] = disc.G_full @ inputs
    P = np.zeros((3, 3))
    for _ in range(int(round(horizon / disc.dt))):
        P += X[:3] @ X[:3].T
        X = M @ X
    return P


# --- the report -----------------------------------------------------------------------------

def fastest_allowed(model):
    """The fastest closed-loop mode (|lambda| of the continuous design model, 1/s) that the
    loop rate and the motors allow, by two rules of thumb: at most 1 / tau (the motors follow
    a mode slower than their own time constant) and at most 2 pi rate / 10 (ten samples per
    period of the fastest mode). None when neither applies (continuous, no lag)."""
    lims = []
    if model.motor_tau > 0:
        lims.append(1.0 / model.motor_tau)
    if model.rate:
        lims.append(2 * math.pi * model.rate / 10)
    return min(lims) if lims else None


def discrete_modes(disc, cont_modes):
    """Eigenvalues of the discrete loop as s-plane equivalents, with the slowest decay rate
    outside the weakly identifiable estimate modes (as many as the continuous analysis found:
    the slowest modes living mostly in theta2_hat, theta3_hat)."""
    M = disc.matrix()
    Y = disc.complement(M)
    z, V = np.linalg.eig(Y)
    W = np.linalg.inv(V)
    s = s_plane(z, disc.dt)
    Vf = disc.T[:, disc.k:] @ V        # right eigenvectors in X coordinates
    Wf = W @ disc.T[:, disc.k:].T
    e = slice(disc.na + 3, disc.na + N_EST)            # theta2_hat, theta3_hat
    part = np.abs(Vf * Wf.T)
    tot = np.sum(part, axis=0)
    in_est = np.sum(part[e, :], axis=0) / np.where(tot > 0, tot, 1)
    order = np.argsort(-s.real)
    n_weak = cont_modes["n_weak"]
    weak = np.zeros(len(z), bool)
    cand = [i for i in order if in_est[i] > 0.5]
    weak[cand[:n_weak]] = True
    rest = [i for i in order if not weak[i]]
    slow = rest[0] if rest else None
    return {"z": z, "s": s, "weak": weak, "slowest_visible": slow,
            "spectral_radius": disc.spectral_radius(),
            "decay_rate": float(-s[slow].real) if slow is not None else math.inf}


def analyze(cfg, model, dist=None, with_margins=True):
    """The sampled-data analysis `vtolgen gains` prints (JSON-ready): the continuous design
    model's fastest mode against what the rate and motors allow, the lagged continuous loop,
    the discrete loop's stability, slowest decay rate and margins."""
    B = open_loop_blocks(cfg, dist)
    A = continuous_matrix(B)
    cm = L.modes(A, L.state_scales(cfg))
    lam = cm["eigenvalues"]
    fastest = float(np.max(np.abs(lam)))
    allowed = fastest_allowed(model)
    out = {"model": {"rate_hz": model.rate, "motor_time_constant": model.motor_tau,
                     "delay": model.delay, "description": model.describe()},
           "design_fastest": fastest, "fastest_allowed": allowed,
           "warning": None}
    if allowed is not None and fastest > allowed:
        out["warning"] = (f"the fastest mode of the design model, {fastest:.3g} 1/s, is beyond "
                          f"what the loop rate and the motors allow ({allowed:.3g} 1/s: "
                          f"{model.describe()}); check the margins below")
    if model.motor_tau > 0:
        Al = continuous_matrix(B, model.motor_tau)
        ev = np.linalg.eigvals(Al)
        # the neutral directions are still exact zeros; count them out by the continuous k
        ev = ev[np.argsort(-ev.real)][cm["neutral_count"]:]
        out["lagged_continuous"] = {"max_real": float(np.max(ev.real)),
                                    "stable": bool(np.max(ev.real) < 0)}
    if model.rate is None:
        out["stable"] = bool(out.get("lagged_continuous", {"stable": max(lam.real) < 0})["stable"])
        return out
    disc = Discrete(B, model, cm["null_basis"], cm["n_weak"])
    dm = discrete_modes(disc, cm)
    out.update(stable=bool(dm["spectral_radius"] < 1 - STABLE_TOL),
               spectral_radius=dm["spectral_radius"],
               slowest_decay_rate=dm["decay_rate"],
               slowest_time_constant=(1 / dm["decay_rate"] if dm["decay_rate"] > 0
                                      else math.inf),
               neutral_residual=disc.neutral_residual(), states=disc.n)
    if with_margins and out["stable"]:
        out["margins"] = margins(disc)
        out["delay_margin"] = delay_margin(B, model, cm["null_basis"], cm["n_weak"])
        out["delay_margin_searched_to"] = max(50 * model.dt, 0.1)
    return out


def discrete_loop(cfg, model, dist=None):
    """The Discrete loop of cfg under `model`, linearized at the hover of open_loop_blocks
    (dist: its disturbance, default the config's), with the continuous analysis' neutral
    basis and weak-mode count."""
    B = open_loop_blocks(cfg, dist)
    cm = L.modes(continuous_matrix(B), L.state_scales(cfg))
    return Discrete(B, model, cm["null_basis"], cm["n_weak"])


def discrete_response(cfg, model, x0_plant, steps, dist=None):
    """The linear prediction of the sampled loop from a perturbation of the plant state
    (12 chart numbers; actuators at their hover value, estimates converged, empty delay
    line), [steps + 1 x 12] at the samples."""
    disc = discrete_loop(cfg, model, dist)
    M = disc.matrix()
    X = np.zeros(disc.n)
    X[:N_PLANT] = x0_plant
    out = np.empty((steps + 1, N_PLANT))
    out[0] = X[:N_PLANT]
    for k in range(steps):
        X = M @ X
        out[k + 1] = X[:N_PLANT]
    return out


# --- the nonlinear sampled loop, for the check ---------------------------------------------

def simulate_sampled(cfg, model, x0, est0, duration, substeps=4, a0=None, runtime=None):
    """The nonlinear loop as the runtime runs it: the C runtime (verify/bindings/runtime.py)
    sampled at model.rate, its command held, delayed by model.delay and passed through the
    first-order motor model, driving the plant (3)-(6) of verify/closed_loop/plant.py with the config's
    [plant] disturbance. Plant + motor states are integrated together by RK4 (`substeps` per
    period, and the period split where a delayed command switches). x0: 13 plant numbers;
    est0: 9 estimates; a0: the initial motor output and delay-line content (thrust N,
    torque N m; default: the runtime's command at x0). Returns (t_k, X_k [N+1 x 13],
    commands [N+1 x 4]) at the samples."""
    from vtolgen.verify.closed_loop.plant import Plant, plant_params, quat_normalize
    from vtolgen.verify.bindings.runtime import Runtime
    if model.rate is None:
        raise ValueError("simulate_sampled needs a control rate")
    P = Plant(plant_params(cfg))
    rt = runtime or Runtime(cfg, "double", dt_max=1.0)
    rt.estimates = np.asarray(est0, float)
    dt, tau = model.dt, model.motor_tau
    steps = int(round(duration / dt))
    ref = np.zeros(chain.REFERENCE.size)
    o = chain.STEP_OUTPUTS.offsets

    def command(x):
        st, y = rt.step(np.asarray(x), ref, dt)
        if st != "OK":
            raise RuntimeError(f"vtolgen_rt_step: {st}")
        return np.concatenate([[y[o["thrust"]]], y[o["torque"]:o["torque"] + 3]])

    def rates(s, h):
        a = s[13:17] if tau > 0 else h
        d = P.rates(s[0:13], a[0], a[1:4])
        return np.concatenate([d, (h - s[13:17]) / tau]) if tau > 0 else np.concatenate(
            [d, np.zeros(4)])

    def rk4(s, h, span, n):
        dh = span / n
        for _ in range(n):
            k1 = rates(s, h)
            k2 = rates(s + 0.5 * dh * k1, h)
            k3 = rates(s + 0.5 * dh * k2, h)
            k4 = rates(s + dh * k3, h)
            s = s + dh / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
            q = list(s[0:13])
            quat_normalize(q)
            s[6:10] = q[6:10]
        return s

    m = int(math.floor(model.delay / dt + 1e-12))
    r = model.delay - m * dt
    r = 0.0 if r < 1e-12 * dt else r
    c_first = command(x0)
    init = c_first if a0 is None else np.asarray(a0, float)
    line = [init.copy() for _ in range(m + 1)]       # c_{k-1-m} .. c_{k-1}, oldest first
    s = np.concatenate([np.asarray(x0, float), init])
    X = np.empty((steps + 1, 13))
    Cm = np.empty((steps + 1, 4))
    c = c_first
    for k in range(steps + 1):
        X[k], Cm[k] = s[0:13], c
        if k == steps:
            break
        line.append(c)                               # c_k
        older, newer = line[0], line[1]              # c_{k-m-1}, c_{k-m}
        if r > 0:
            s = rk4(s, older, r, max(1, int(math.ceil(substeps * r / dt))))
            s = rk4(s, newer, dt - r, substeps)
        else:
            s = rk4(s, newer, dt, substeps)
        line.pop(0)
        c = command(s[0:13])
    return np.arange(steps + 1) * dt, X, Cm


# --- a moving reference under drag ---------------------------------------------------------

CIRCLE = {"radius": 1.0, "freq": 0.2}     # m, Hz: the standard moving reference (1.26 m/s)


def circle_drag_error(B, drag, motor_tau=0.0, radius=CIRCLE["radius"], freq=CIRCLE["freq"]):
    """The steady-state position error amplitude (m) on a horizontal circle (radius, freq)
    under a linear drag v' = ... - D v that the controller does not know, predicted by the
    hover linearization with the motor lag: the drag along the reference velocity,
    -D r'(t), enters v' as a disturbance rotating at w = 2 pi freq, and the error is the
    frequency response from v' to p at w (the reference acceleration is fed forward by the
    controller, so only the drag remains). drag: 3 diagonal entries or 3x3, 1/s (world)."""
    D = np.asarray(drag, dtype=float)
    D = np.diag(D) if D.shape == (3,) else D
    A = continuous_matrix(B, motor_tau)
    n = A.shape[0]
    w = 2 * math.pi * freq
    E = np.zeros((n, 3))
    E[3:6, :] = np.eye(3)                       # the v' rows
    G = np.linalg.solve(1j * w * np.eye(n) - A, E)[0:3, :]   # p rows
    d_hat = -D @ (radius * w * np.array([1j, 1.0, 0.0]))      # phasor of -D r'(t), r' NED-horizontal
    e_hat = G @ d_hat
    phases = np.exp(1j * np.linspace(0, 2 * math.pi, 73))
    return float(np.max(np.linalg.norm(np.real(np.outer(phases, e_hat)), axis=1)))
