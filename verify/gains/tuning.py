"""Gain search: gains that satisfy the chosen conditions, respect the
vehicle's thrust and torque limits, and maximize the slowest decay rate of the closed loop.

Objective: sigma = -Re(lambda) of the slowest mode of the hover Jacobian that is visible in the
tracking errors (verify/gains/linearize.py: neutral directions and invisible estimate modes left
out), i.e. 1 / (the tracking errors' slowest time constant).
Constraints, by mode:
  theorem    every condition row of verify/gains/conditions.py (Assumptions 1-2, signs, (59),
             delta_mud > 0, (62)-(63) with the tool's eps_q), each with a relative margin of
             at least `margin`;
  practical  the same without (62)-(63), the Lyapunov cross-term conditions that the
             theorem's proof needs but a converging loop does not; (59) stays, because without
             it mu_d can reach the extraction singularity (13).
Limits (both modes):
  thrust     m u_t_bar <= max_thrust: the worst case over every state ((58)), so the thrust
             command never exceeds it;
  torque     the peak |u_i| of `manoeuvre` (a nonlinear recovery simulation, below) <= the
             per-axis limits;
  rate       the fastest eigenvalue modulus <= max_rate: the design model has no actuator
             dynamics, and motors (time constants 20-50 ms) and a discrete controller at f Hz
             need |lambda| well below 1/(motor time constant) and f (default 25 1/s);
  damping    every non-neutral mode has damping ratio -Re(lambda)/|lambda| >= min_damping
             (maximizing the slowest decay rate alone happily buys it with lightly damped
             fast oscillations, e.g. of theta2_hat against Omega~).
With a loop model (Limits.loop: control rate, motor time constant, delay; verify/gains/sampled.py)
the objective and the constraints are those of the sampled loop as the runtime runs it:
sigma is the slowest decay rate of the discrete closed loop with the motor lag and the delay,
the loop must be stable, and robust: still stable with each command channel's gain multiplied
by min_gain_margin or divided by it, and with a phase lag of min_phase_margin_deg in each
channel (loop at a time, broken at the actuator). The rate limit is then off by default (the
dynamics it stood in for are in the model) and the damping is that of the discrete modes'
continuous equivalents. Torque and thrust limits come from the motor model
([vehicle.motors], verify/vehicle_limits.py: the torque available around hover) when the
config has one: the thrust maximum and the torque box of derive/actuators.py, the box the
runtime clamps to.
Search: log-uniform sampling around the start, then a deterministic compass search, both in
the logarithms of the free gains (k_p = k1 / g_v, the position gain K_p = k_p I, so that moving
g_v leaves it alone; k_v, k_theta, Gamma_v = g_v I, K_q and K_w diagonal with equal roll/pitch
entries, gamma_q, gamma_theta1..3), lexicographic on (condition violation, manoeuvre
violation, -sigma); the simulation runs only for a
candidate that would improve on the best so far. [vehicle], [plant], [bounds] and [projection]
(delta_a, delta_b: what the user knows of the disturbance; the margins eps_alpha, one per
estimate, delta_alpha, n) are the user's and are kept; the conditions read the margin of
theta1_hat, eps_alpha[0], the one (58)-(59) use (verify/gains/conditions.py).
After the search, binding_limits names the limits that hold the result: those that a 10 % move
of a single gain breaks.
"""
import dataclasses
import math
from dataclasses import dataclass, field

import numpy as np

from vtolgen.derive import chain, units
from vtolgen.derive.actuators import actuator_limits
from vtolgen.verify.gains import conditions as G
from vtolgen.verify.gains import linearize as L
from vtolgen.verify.gains import sampled as SD

FREE = ["kp", "kv", "k_theta", "gamma_v", "kq_xy", "kq_z", "kw_xy", "kw_z", "gamma_q",
        "gamma_theta1", "gamma_theta2", "gamma_theta3"]
# default search box for every free gain (torque gains of a 30 g vehicle are ~1e-5 N m s)
LOG_LO, LOG_HI = math.log(1e-8), math.log(1e4)
# a move is accepted only if it raises sigma by this fraction: walking along flat directions
# for negligible gains drives the gains that hardly matter to the edges of the box
MIN_GAIN = 1e-3


def gains_of(cfg):
    """The free gains of a config (diagonals assumed; off-diagonal entries are dropped when a
    candidate is written, which the caller sees in the result)."""
    v = cfg.values
    gv = float(np.mean(np.diag(v["Gamma_v"])))
    return {"kp": v["k1"] / gv, "kv": v["kv"], "k_theta": v["k_theta"], "gamma_v": gv,
            "kq_xy": float(np.mean(np.diag(v["K_q"])[:2])), "kq_z": float(v["K_q"][2][2]),
            "kw_xy": float(np.mean(np.diag(v["K_w"])[:2])), "kw_z": float(v["K_w"][2][2]),
            "gamma_q": v["gamma_q"], "gamma_theta1": v["gamma_theta1"],
            "gamma_theta2": v["gamma_theta2"], "gamma_theta3": v["gamma_theta3"]}


def scaled_gains(g, s_xy, s_z=None):
    """Gains for a vehicle whose inertia is s times another's, with the same closed-loop
    dynamics: the Lyapunov function (48), (66) scales by s when k1, Gamma_v, gamma_q (the
    torque gain of q~ in (68)) and 1 / gamma_theta1 do (K_p = k1 Gamma_v^-1 and
    gamma_theta1 Gamma_v unchanged), and the rotational loop I_b Omega~' = -K_w Omega~ - ...
    keeps its rates when K_w and gamma_theta3 scale by s and gamma_theta2 by 1 / s (theta2_hat
    acts through I_b g_Omega_d). Acceleration-level gains (k_v, k_theta, K_q) stay. s_z: the
    yaw ratio for kq_z/kw_z (default s_xy)."""
    s_z = s_xy if s_z is None else s_z
    out = dict(g)
    out["gamma_v"] = g["gamma_v"] * s_xy
    out["gamma_q"] = g["gamma_q"] * s_xy
    out["gamma_theta1"] = g["gamma_theta1"] / s_xy
    out["kw_xy"], out["kw_z"] = g["kw_xy"] * s_xy, g["kw_z"] * s_z
    out["gamma_theta3"] = g["gamma_theta3"] * s_xy
    out["gamma_theta2"] = g["gamma_theta2"] / s_xy
    return out


def similarity_start(cfg, reference):
    """The reference config's gains scaled to cfg's inertia (scaled_gains; the roll ratio for
    everything but the yaw rate gain)."""
    Ic, Ir = np.diag(cfg.values["inertia"]), np.diag(reference.values["inertia"])
    return scaled_gains(gains_of(reference), float(Ic[0] / Ir[0]), float(Ic[2] / Ir[2]))


def config_with(cfg, g):
    return cfg.replace(
        k1=g["kp"] * g["gamma_v"], kv=g["kv"], k_theta=g["k_theta"], Gamma_v=g["gamma_v"] * np.eye(3),
        K_q=np.diag([g["kq_xy"], g["kq_xy"], g["kq_z"]]),
        K_w=np.diag([g["kw_xy"], g["kw_xy"], g["kw_z"]]), gamma_q=g["gamma_q"],
        gamma_theta1=g["gamma_theta1"], gamma_theta2=g["gamma_theta2"],
        gamma_theta3=g["gamma_theta3"])


# --- the standard manoeuvre ------------------------------------------------------------------

MANOEUVRE = {
    "p0": [1.0, -1.0, 0.5],      # m, initial position error (reference: hover at the origin)
    "yaw0_deg": 10.0,            # initial yaw error, level otherwise, at rest
    "estimates": "zero",         # the disturbance is unknown at start: theta_hat = 0
    "duration": 6.0,             # s, enough for the torque and thrust peaks
}


def manoeuvre(cfg, duration=None, dt_max=5e-3, A=None):
    """Nonlinear RK4 of the closed-loop design model (linearize.simulate) from MANOEUVRE's
    initial state, with the [plant] disturbance. Returns times, states [steps x 22], thrust,
    torque and the peaks. dt = min(dt_max, 0.2 / |lambda_fastest|)."""
    if A is None:
        A, _, _ = L.jacobian_at_hover(cfg)
    lam = np.linalg.eigvals(A)
    dt = min(dt_max, 0.2 / max(np.max(np.abs(lam)), 1e-9))
    T = MANOEUVRE["duration"] if duration is None else duration
    steps = int(math.ceil(T / dt))
    dt = T / steps
    half = math.radians(MANOEUVRE["yaw0_deg"]) / 2
    # p0 is in metres: in a config's own length unit (derive/units.py) p0 / unit
    p0 = np.asarray(MANOEUVRE["p0"], dtype=float) / cfg.length_unit
    xq0 = np.concatenate([p0, np.zeros(3), [math.cos(half), 0, 0, math.sin(half)],
                          np.zeros(3), np.zeros(9)])
    dist = L.disturbance(cfg)
    ref = np.zeros(chain.REFERENCE.size)  # hover at the origin, heading 0
    X = L.simulate(cfg, xq0, dist, ref, dt, steps)
    X = np.vstack([xq0, X])
    out = thrust_torque(cfg, X, dist, ref)
    ok = bool(np.all(np.isfinite(X)))
    return {"t": np.arange(steps + 1) * dt, "X": X, "u_t": out[0], "torque": out[1],
            "dt": dt, "finite": ok,
            "peak_thrust": float(cfg.values["mass"] * np.max(out[0])) if ok else math.inf,
            "peak_torque": np.max(np.abs(out[1]), axis=0) if ok else np.full(3, math.inf)}


def thrust_torque(cfg, X, dist, ref):
    """u_t and torque along a quaternion-model trajectory [k x 22] (the controller's outputs)."""
    f = L.closed_loop(cfg.n)["chart_out"]
    Fm = f.map(X.shape[0])
    Y = np.zeros((X.shape[0], L.N_CHART))  # chart around Q_eq = identity = the state itself
    Y[:, 0:6] = X[:, 0:6]
    Y[:, 9:21] = X[:, 10:22]
    # with Q_eq = the state's own Q and eps = 0, chart_Q returns Q exactly
    Qs = X[:, 6:10]
    ut, tq, _ = Fm(Y.T, np.tile(cfg.vector()[:, None], X.shape[0]),
                   np.tile(dist[:, None], X.shape[0]), np.tile(ref[:, None], X.shape[0]), Qs.T)
    return np.asarray(ut).reshape(-1), np.asarray(tq).T


# --- evaluation of a candidate ---------------------------------------------------------------

def check_max_thrust(x):
    """A thrust limit the user gives: a finite number of N > 0, or ValueError (--max-thrust)."""
    if not (math.isfinite(x) and x > 0):
        raise ValueError(f"--max-thrust: expected a positive number of N, got {x:g}")
    return float(x)


# the dest names of add_limit_options, in the order of Limits.with_options' arguments
LIMIT_OPTIONS = ("max_thrust", "min_gain_margin", "min_phase_margin", "min_damping")


def limit_options(args):
    """The values add_limit_options' options parsed into `args`, for Limits.with_options."""
    return tuple(getattr(args, n) for n in LIMIT_OPTIONS)


def add_limit_options(parser, scope, thrust_use=None):
    """The options Limits.with_options reads (--max-thrust, --min-gain-margin,
    --min-phase-margin, --min-damping): one definition for every front-end that tunes. scope:
    when they apply, the first words of each help ("with --tune"); thrust_use: what
    --max-thrust does there when it is more than the search's limit. Their dest names are
    LIMIT_OPTIONS."""
    use = thrust_use or f"{scope}: the search's thrust limit"
    parser.add_argument("--max-thrust", type=float, metavar="N",
                        help=f"{use}, N (the search's default: the motor box of "
                             f"[vehicle.motors] or the [vehicle] actuator keys, "
                             f"derive/actuators.py; without them 2 m g)")
    parser.add_argument("--min-gain-margin", type=float, metavar="K",
                        help=f"{scope} and a loop model: every channel stays stable with its "
                             f"gain x K and / K (default 2, 6 dB; > 1)")
    parser.add_argument("--min-phase-margin", type=float, metavar="DEG",
                        help=f"{scope} and a loop model: every channel stays stable with DEG of "
                             f"extra phase lag (default 30; 0 <= DEG < 90)")
    parser.add_argument("--min-damping", type=float, metavar="Z",
                        help=f"{scope}: the smallest damping ratio of every mode (default 0.3; "
                             f"0 <= Z < 1)")


@dataclass
class Limits:
    max_thrust: float                 # N
    max_torque: tuple                 # N m, per body axis
    max_rate: float = 25.0            # 1/s, fastest eigenvalue modulus (None: no limit)
    min_damping: float = 0.3          # damping ratio of every non-neutral mode
    margin: float = 0.02              # minimum relative margin of each condition
    loop: object = None               # sampled.LoopModel with a rate: the sampled loop
    min_gain_margin: float = 2.0      # factor (6 dB) each channel's gain may change by
    min_phase_margin_deg: float = 30.0
    source: str = "generic"           # where the thrust/torque limits came from
    drag: tuple = None                # objective "drag-circle": the drag diagonal, 1/s
    min_decay: float = 0.3            # with drag: the slowest decay rate kept, 1/s

    def with_options(self, max_thrust=None, min_gain_margin=None, min_phase_margin_deg=None,
                     min_damping=None):
        """A copy with the user's thrust limit, sampled-loop margins and smallest damping ratio
        (None keeps the value); a bad value is refused with ValueError naming the front-ends'
        option."""
        out = dataclasses.replace(self)
        if max_thrust is not None:
            out.max_thrust = check_max_thrust(max_thrust)
        for name, field, val, ok, what, of_loop in (
                ("--min-gain-margin", "min_gain_margin", min_gain_margin, lambda x: x > 1,
                 "a factor > 1", True),
                ("--min-phase-margin", "min_phase_margin_deg", min_phase_margin_deg,
                 lambda x: 0 <= x < 90, "degrees, 0 <= DEG < 90", True),
                ("--min-damping", "min_damping", min_damping, lambda x: 0 <= x < 1,
                 "a damping ratio, 0 <= Z < 1", False)):
            if val is None:
                continue
            if not (math.isfinite(val) and ok(val)):
                raise ValueError(f"{name}: expected {what}, got {val:g}")
            if of_loop and self.loop is None:
                raise ValueError(f"{name}: the margins are those of the sampled loop; give a "
                                 f"control rate ([runtime] rate_hz or --rate)")
            setattr(out, field, float(val))
        return out

    def in_length_unit(self, c):
        """These limits for a config in a length unit of c metres (derive/units.py): thrust
        divided by c, torques by c^2; rates, damping and margins have no length."""
        return dataclasses.replace(self, max_thrust=self.max_thrust / c,
                                   max_torque=tuple(t / c ** 2 for t in self.max_torque))

    @staticmethod
    def default_for(cfg):
        """With actuator limits (explicit [vehicle] keys or [vehicle.motors]): the thrust
        maximum and torque box of derive/actuators.py (what the runtime clamps to); the loop
        model of [runtime] and the motors' time constant (no rate limit then). Without:
        thrust-to-weight 2;
        roll/pitch torque = lever_arm x (T_max - m g) / 2 (the headroom of one side of a
        quadrotor), yaw torque a tenth of that: assumptions for a generic quadrotor."""
        m, g = cfg.values["mass"], cfg.values["gravity"]
        loop = SD.LoopModel.from_config(cfg)
        loop = loop if loop.rate is not None else None
        al = actuator_limits(cfg)
        if math.isfinite(al.thrust_max) and all(math.isfinite(t) for t in al.torque_max):
            return Limits(al.thrust_max, tuple(al.torque_max),
                          max_rate=None if loop is not None else 25.0, loop=loop,
                          source="actuator limits (" + "/".join(sorted(set(al.source))) + ")")
        T = 2 * m * g
        t_xy = cfg.plant["lever_arm"] * (T - m * g) / 2
        return Limits(T, (t_xy, t_xy, 0.1 * t_xy), loop=loop,
                      max_rate=None if loop is not None else 25.0)


@dataclass
class Candidate:
    gains: dict
    cond_violation: float             # conditions of the mode, eigenvalue-rate limit
    sim_violation: float              # manoeuvre peaks over the limits (nan: not simulated)
    sigma: float
    failing: list
    peak_thrust: float = math.nan
    peak_torque: list = field(default_factory=list)
    fastest: float = math.nan
    damping: float = math.nan

    @property
    def feasible(self):
        return self.cond_violation == 0 and self.sim_violation == 0


def condition_violation(rows, mode, margin):
    """Sum of the shortfalls of the relative margins below `margin` (0 when all hold)."""
    total, bad = 0.0, []
    for r in rows:
        if r.kind in ("info", "lemma"):
            continue
        if mode == "practical" and r.key in ("62", "63"):
            continue
        need = margin if r.kind == "condition" and r.key != "A1.delta_r" else 0.0
        rel = r.rel_margin
        if not r.passed or not rel >= need:
            total += min(need - rel, 10.0) if math.isfinite(rel) else 10.0
            bad.append(r.key)
    return total, bad


def evaluate(cfg, g, mode, limits, best=None, simulate=True):
    """Candidate for the gains g. The manoeuvre is simulated only when the conditions hold and
    the candidate could beat `best` (so every accepted candidate has been simulated)."""
    c = config_with(cfg, g)
    rows, _ = G.evaluate(c, max_thrust=limits.max_thrust, extremes=False)
    viol, bad = condition_violation(rows, mode, limits.margin)
    if limits.loop is not None:
        B = SD.open_loop_blocks(c)
        A = SD.continuous_matrix(B)
    else:
        A, _, _ = L.jacobian_at_hover(c)
    m = L.modes(A, L.state_scales(c))
    lam = m["eigenvalues"]
    sigma = float(-lam[m["slowest_visible"]].real)
    fastest = float(np.max(np.abs(lam)))
    if limits.max_rate is not None and fastest > limits.max_rate:
        viol += fastest / limits.max_rate - 1
        bad.append("rate")
    if limits.loop is not None:
        v, sigma, lam = sampled_violation(B, m, limits)
        if v > 0:
            viol += v
            bad.append("sampled loop")
    zeta = float(np.min(-lam.real / np.abs(lam)))
    decay = sigma
    if limits.drag is not None:
        # objective "drag-circle": the inverse of the predicted circle error under drag
        # (sampled.circle_drag_error), with the decay rate kept above min_decay
        if limits.loop is None:
            B = SD.open_loop_blocks(c)
        tau = limits.loop.motor_tau if limits.loop is not None else 0.0
        sigma = 1.0 / SD.circle_drag_error(B, limits.drag, tau)
        if decay < limits.min_decay:
            viol += limits.min_decay / max(decay, 1e-9) - 1
            bad.append("decay")
    if zeta < limits.min_damping:
        viol += limits.min_damping - zeta
        bad.append("damping")
    cand = Candidate(g, viol, math.nan, sigma, bad, fastest=fastest, damping=zeta)
    if simulate and viol == 0 and (best is None or not best.feasible or sigma > best.sigma):
        simulate_limits(cfg, cand, limits, A)
    return cand


def sampled_violation(B, cont_modes, limits):
    """(violation, sigma, s-plane eigenvalues) of the sampled loop: the spectral radius excess
    of the nominal loop and of the loop with each channel's gain x / / min_gain_margin and
    with a phase lag of min_phase_margin_deg (0 when all are stable)."""
    disc = SD.Discrete(B, limits.loop, cont_modes["null_basis"], cont_modes["n_weak"])
    dm = SD.discrete_modes(disc, cont_modes)
    rho = dm["spectral_radius"]
    viol = max(0.0, rho - (1 - SD.STABLE_TOL)) * 100
    if viol == 0:
        k, ph = limits.min_gain_margin, complex(np.exp(-1j * math.radians(
            limits.min_phase_margin_deg)))
        for ch in SD.CHANNELS:
            for gval in (k, 1 / k, ph):
                r = disc.spectral_radius(SD.channel_gains(ch, gval))
                viol += max(0.0, r - (1 - SD.STABLE_TOL)) * 100
    s = dm["s"][np.isfinite(dm["s"])]
    # modes above half the Nyquist frequency are sampling artifacts of fast decaying states
    # (the delay line, the motors): their s-plane damping says nothing; the margins cover them
    s = s[(np.abs(s) > 0) & (np.abs(s) < 0.5 * math.pi * limits.loop.rate)]
    return viol, dm["decay_rate"], s


def simulate_limits(cfg, cand, limits, A=None):
    """Run the manoeuvre for a candidate; set its peaks and sim_violation (the sum of the
    relative excesses of the peaks over the limits)."""
    man = manoeuvre(config_with(cfg, cand.gains), A=A if limits.loop is None else None)
    cand.peak_thrust, cand.peak_torque = man["peak_thrust"], [float(x) for x in man["peak_torque"]]
    over = [pk / lim - 1 for pk, lim in zip(man["peak_torque"], limits.max_torque)]
    over.append(man["peak_thrust"] / limits.max_thrust - 1)
    extra = sum(max(o, 0.0) for o in over)
    cand.sim_violation = float(extra) if math.isfinite(extra) else 10.0
    if extra > 0:
        cand.failing.append("manoeuvre peaks")
    return cand


def better(a, b):
    """Is candidate a better than b? Lexicographic on (condition violation, manoeuvre
    violation, -sigma); a candidate that was not simulated never wins on the last two."""
    if b is None:
        return True
    tol = 1e-12
    if a.cond_violation < b.cond_violation - tol:
        return True
    if a.cond_violation > b.cond_violation + tol or a.cond_violation > 0:
        return False
    if math.isnan(a.sim_violation):
        return False
    bs = b.sim_violation if not math.isnan(b.sim_violation) else math.inf
    if a.sim_violation < bs - tol:
        return True
    if a.sim_violation > bs + tol or a.sim_violation > 0:
        return False
    return a.sigma > b.sigma * (1 + MIN_GAIN)


def _box(box, k):
    lo, hi = box.get(k, (None, None))
    return (math.log(lo) if lo else LOG_LO), (math.log(hi) if hi else LOG_HI)


def compass(cfg, best, mode, limits, budget, step, min_step, log=None, free=FREE, box=None):
    """Local phase: compass search, best improvement over the 2 x len(FREE) moves of size h
    in log space, h halved when none improves."""
    history, evals, h = [best], 0, step
    while h >= min_step and evals < budget:
        step_best, move = None, ""
        for k in free:
            for sgn in (+1, -1):
                if evals >= budget:
                    break
                x = math.log(best.gains[k]) + sgn * h
                lo, hi = _box(box or {}, k)
                if not lo <= x <= hi:
                    continue
                trial = dict(best.gains, **{k: math.exp(x)})
                ref = step_best if step_best is not None else best
                cand = evaluate(cfg, trial, mode, limits, best=ref)
                evals += 1
                if better(cand, ref):
                    step_best, move = cand, f"{k}{'+' if sgn > 0 else '-'}"
        if step_best is not None and better(step_best, best):
            best = step_best
            history.append(best)
            if log:
                log(f"[{evals:4d}] h={h:.3f} {move:14s} violations {best.cond_violation:.3g}"
                    f"/{best.sim_violation:.3g} sigma {best.sigma:.4g} "
                    f"(tau {1 / best.sigma if best.sigma > 0 else math.inf:.3g} s) {best.failing}")
        else:
            h /= 2
    return best, history, evals


def evolve(cfg, best, mode, limits, budget, sigma0, rng, log=None, free=FREE, box=None):
    """Local phase 1: a (1+1) evolution strategy in log space (Gaussian steps of all gains at
    once, which follows the couplings that single-gain moves miss), step size adapted by the
    1/5 success rule."""
    s, evals, history = sigma0, 0, []
    while evals < budget and s > 1e-3:
        x = np.array([math.log(best.gains[k]) for k in free])
        lo, hi = np.array([_box(box or {}, k) for k in free]).T
        y = np.clip(x + s * rng.normal(size=len(free)), lo, hi)
        cand = evaluate(cfg, dict(best.gains, **{k: float(math.exp(v)) for k, v in zip(free, y)}),
                        mode, limits, best=best)
        evals += 1
        if better(cand, best):
            best = cand
            history.append(cand)
            s *= 1.5
        else:
            s *= 1.5 ** -0.25
    if log:
        log(f"evolution: sigma {best.sigma:.4g} (tau {1 / best.sigma:.3g} s) after {evals} "
            f"evaluations, violations {best.cond_violation:.3g}/{best.sim_violation:.3g}")
    return best, history, evals


def free_gains(fixed=()):
    """The gains the search moves: FREE without those named in `fixed` (ValueError for a name
    not in FREE)."""
    unknown = sorted(set(fixed) - set(FREE))
    if unknown:
        raise ValueError(f"cannot fix unknown gains {unknown} (free gains: {', '.join(FREE)})")
    return [k for k in FREE if k not in fixed]


def tune(cfg, mode="theorem", limits=None, start=None, samples=300, spread=2.0, budget=2000,
         starts=3, es_budget=250, step=0.25, min_step=0.01, seed=0, log=None, fixed=(),
         box=None):
    """Search from `start` (default: the config's gains): log-uniform sampling around it; from
    each of the `starts` best samples (and the start itself) an evolution strategy; a compass
    search polishes the best; a relax pass (at most 6 evaluations per gain) moves gains back
    toward the start where that costs under 0.5 % of sigma. Gains named in `fixed` keep their
    start values; `box` maps gain names to (lo, hi) bounds (None: the default box 1e-8..1e4).
    Deterministic for a seed. Returns (best Candidate, history of accepted
    candidates, evaluations)."""
    if mode not in ("theorem", "practical"):
        raise ValueError(f"unknown tuning mode {mode!r} (theorem or practical)")
    limits = limits or Limits.default_for(cfg)
    g = dict(start or gains_of(cfg))
    for k in FREE:
        if not g[k] > 0:
            raise ValueError(f"start gain {k} = {g[k]} must be > 0 for a log-space search")
    free = free_gains(fixed)
    box = dict(box or {})
    unknown = sorted(set(box) - set(FREE))
    if unknown:
        raise ValueError(f"cannot bound unknown gains {unknown} (free gains: {', '.join(FREE)})")
    for k in free:
        lo, hi = _box(box, k)
        if not lo <= math.log(g[k]) <= hi:
            raise ValueError(f"start gain {k} = {g[k]} is outside its box {box.get(k)}")
    rng = np.random.default_rng(seed)
    first = evaluate(cfg, g, mode, limits)
    evals = 1
    pool = [first]
    if samples:
        cands = []
        for _ in range(samples):
            gs = dict(g, **{k: float(np.exp(np.clip(math.log(g[k]) + rng.uniform(-spread, spread),
                                                    *_box(box, k)))) for k in free})
            cands.append(evaluate(cfg, gs, mode, limits, simulate=False))
        evals += samples
        ok = sorted((c for c in cands if c.cond_violation == 0), key=lambda c: -c.sigma)
        for c in ok[:4 * starts]:
            simulate_limits(cfg, c, limits)
        evals += min(len(ok), 4 * starts)
        ranked = ok[:4 * starts] + sorted((c for c in cands if c.cond_violation > 0),
                                          key=lambda c: c.cond_violation)
        ordered = []
        for c in ranked:  # insertion by `better`
            i = 0
            while i < len(ordered) and not better(c, ordered[i]):
                i += 1
            ordered.insert(i, c)
        pool += ordered[:starts]
        if log:
            log(f"sampling: {len(ok)} of {samples} satisfy the conditions")
    best, history = None, []
    for c in pool:
        b, h, n = evolve(cfg, c, mode, limits, min(es_budget, budget - evals), 0.3, rng, log,
                         free, box)
        evals += n
        history += h
        if better(b, best):
            best = b
    best, h, n = compass(cfg, best, mode, limits, budget - evals, step, min_step, log, free,
                         box)
    evals += n
    best, n = relax(cfg, best, g, mode, limits, log=log, free=free)
    return best, history + h, evals + n


def relax(cfg, best, start, mode, limits, keep=0.995, tries=6, log=None, free=FREE):
    """Final pass: move each gain back toward its start value (bisection in log space) as far
    as the result stays feasible with sigma >= keep x the current sigma. Gains the slowest mode
    hardly depends on then stay where the user had them instead of drifting to the edge of the
    box. Returns (candidate, evaluations)."""
    evals = 0
    for k in free:
        lo, hi = 0.0, 1.0   # fraction of the way back to start[k]
        x0, xs = math.log(best.gains[k]), math.log(start[k])
        if abs(x0 - xs) < 1e-9:
            continue
        keep_sigma = keep * best.sigma
        found = None
        for _ in range(tries):
            frac = hi if found is None and lo == 0.0 and _ == 0 else 0.5 * (lo + hi)
            g = dict(best.gains, **{k: math.exp(x0 + frac * (xs - x0))})
            c = evaluate(cfg, g, mode, limits)
            evals += 1
            if c.feasible and c.sigma >= keep_sigma:
                found, lo = c, frac
                if frac == 1.0:
                    break
            else:
                hi = frac
        if found is not None:
            best = found
    if log:
        log(f"relaxed toward the start: sigma {best.sigma:.4g} (tau {1 / best.sigma:.3g} s)")
    return best, evals


def binding_limits(cfg, best, mode, limits, step=0.1, free=FREE):
    """What stops the search at `best`: each free gain moved alone by the factor (1 + step) up
    and down, each move evaluated in full (conditions, loop, manoeuvre). Returns
    {"step": step, "binding": {limit: [moves that break it]}, "best_move": (move, relative gain
    in sigma) of the best feasible move or None}; a move is "kp up" / "kp down". The limits a small move
    breaks are the active ones at `best`: what a faster loop would have to relax (the relax
    pass leaves `best` up to 0.5 % below a local optimum, so a feasible move may gain that)."""
    binding, best_move, best_sigma = {}, None, -math.inf
    for k in free:
        for word, f in (("up", 1 + step), ("down", 1 / (1 + step))):
            # best=None: the manoeuvre runs whenever the conditions hold
            c = evaluate(cfg, dict(best.gains, **{k: best.gains[k] * f}), mode, limits)
            move = f"{k} {word}"
            if not c.feasible:
                for key in c.failing:
                    binding.setdefault(key, []).append(move)
            elif c.sigma > best_sigma:
                best_move, best_sigma = move, c.sigma
    return {"step": step, "binding": binding,
            "best_move": None if best_move is None else (best_move, best_sigma / best.sigma - 1)}


# --- the length-unit extension ---------------------------------------------------------------

def length_unit_problem(cfg, c):
    """(cu, in_si): the search's problem in a length unit of c metres (derive/units.py):
    cfg (SI) converted, with saturation widths 1 in that unit (c m and c m/s), and the map
    from gains there to the SI config that flies them ([gains] saturation_width = c)."""
    cu = units.in_length_unit(cfg, c)
    cu.saturation_width = 1.0
    return cu, lambda g: units.with_saturation_width(cfg, config_with(cu, g), c)


def tune_in_length_unit(cfg, c, limits, **kw):
    """The search run in a length unit of c metres (derive/units.py: the saturation widths c,
    the extension): cfg (SI) and limits (SI) converted, `tune` there (its manoeuvre still
    starts 1.5 m away, in metres), the result converted back. Returns (the tuned config in SI
    with the gains for the unit c, the best Candidate (gains in the unit), the slowest time
    constant, s, the manoeuvre's peak thrust (N) and torques (N m)). The tuned config carries
    [gains] saturation_width = c (whatever width cfg had), so every front-end flies it in
    that unit."""
    c = units.check_unit(c)
    cu, in_si = length_unit_problem(cfg, c)
    best, _, _ = tune(cu, limits=limits.in_length_unit(c), **kw)
    tuned = in_si(best.gains)
    return (tuned, best, 1.0 / best.sigma, best.peak_thrust * c,
            np.asarray(best.peak_torque) * c ** 2)
