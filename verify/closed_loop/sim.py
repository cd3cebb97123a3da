"""The closed-loop simulator: a controller, the plant (3)-(6) of verify/closed_loop/plant.py, a reference.

Two settings (SimOptions.mode):
  "zoh"         the controller is sampled at `rate` Hz with zero-order hold, as a flight stack
                runs it. Its dynamic state (the estimates theta_i_hat for the adaptive
                controller, the integrators of the PID) is advanced once per period by the
                controller itself: for the adaptive controller this is the discrete adaptation
                scheme of runtime/vtolgen_runtime.h, section 4 (evaluate, explicit Euler, radial
                clip), done inside the C runtime, or by its Python twin `discrete_adaptation`.
                The plant is integrated with `substeps` RK4 steps per period.
  "continuous"  the controller is evaluated inside the integrator at every RK4 stage and its
                state is integrated with the plant (the setting of the proof). One RK4 step per
                1/rate s. The projection (22)-(26) alone keeps the estimates in their balls.

Controllers (`make_controller`):
  adaptive          the C runtime (runtime/) through verify/bindings/runtime.py: what is tested
                    is what flies. If the binding is missing, the generated C through
                    verify/bindings/backends.py with the Python twin of the discrete adaptation.
  adaptive-c        the generated C + the Python twin (also the continuous-setting evaluator)
  adaptive-casadi   the CasADi Function + the Python twin
  lee, pid          the peers of verify/closed_loop/peers/

The result holds every sample (t_k, x_k, estimates_k, reference_k, T_k, u_k, outputs_k), and
`metrics` / `theorem1_checks` turn it into the numbers of the comparison table and of Theorem 1.
"""
import math
import sys
import time
from dataclasses import dataclass, field

import numpy as np

from vtolgen.derive import chain
from vtolgen.derive.actuators import actuator_limits

from vtolgen.verify.closed_loop import plant as plant_mod
from vtolgen.derive.units import flight_unit, in_flight_unit, si_projection_bounds

from vtolgen.verify.bindings.backends import SINGULAR_TOL
from vtolgen.verify.bindings.runtime import clip_radii, euler_clip

LOG = chain.STEP_OUTPUTS                      # what one controller step computes (the C struct)
O_THRUST = LOG.offsets["thrust"]
O_TORQUE = LOG.offsets["torque"]
O_RATES = LOG.offsets["theta1_dot"]          # theta1_dot, theta2_dot, theta3_dot are contiguous
O_C1, O_UT = LOG.offsets["c1"], LOG.offsets["u_t"]
O_QT, O_OD = LOG.offsets["q_tilde"], LOG.offsets["omega_d"]
# positions of the STEP_OUTPUTS fields inside the flat OUTPUTS vector of the CasADi backend
_STEP_IN_ALL = np.concatenate([np.arange(chain.OUTPUTS.offsets[f.name],
                                         chain.OUTPUTS.offsets[f.name] + f.size) for f in LOG.fields])


class SimulationError(RuntimeError):
    pass


# --- the adaptive controller ---------------------------------------------------------------

def projection_bounds(cfg):
    """delta_i + eps_alpha[i]: the bounds ||theta_i_hat|| < delta_i + eps_alpha[i] of Section IV
    (one margin per estimate; derive/params.py projection_bounds), with the config's saturation
    width when it has one (the length-unit extension: derive/units.py si_projection_bounds)."""
    return si_projection_bounds(cfg)


def discrete_adaptation(est, rates, dt, rho):
    """The discrete adaptation scheme (runtime section 4): explicit Euler, then the radial clip,
    computed by the runtime's numpy twin (the same operations as the C). Returns 9 floats."""
    return euler_clip(est, rates, dt, rho).tolist()


# What the estimates do while an actuator limit acts (extension; compared in
# verify/closed_loop/saturation.py, docs/saturation.md): "keep" integrates the law's rates as computed,
# "freeze" holds the estimates, "scale" multiplies the rates by the smallest ratio
# |applied| / |demanded| of the clamped channels. The C runtime implements "freeze" (header
# section 8; the measurements that chose it: docs/saturation.md).
SATURATION_POLICIES = ("keep", "freeze", "scale")
RUNTIME_SATURATION_POLICY = "freeze"


def saturated_rates(policy, limits, thrust, torque, rates):
    """The estimate rates under `policy` for the demand (thrust, torque) and the ActuatorLimits."""
    T, u, mask = limits.clamp(thrust, torque)
    if not mask or policy == "keep":
        return rates
    if policy == "freeze":
        return [0.0] * len(rates)
    ratios = [abs(a) / abs(d) for a, d in zip([T, *u], [thrust, *torque]) if a != d]
    s = min(ratios)
    return [s * r for r in rates]


class AdaptiveTwin:
    """The adaptive controller evaluated by a backend of verify/bindings/backends.py ('c' or 'casadi'),
    with the Python twin of the runtime's discrete adaptation. Usable in both settings."""
    continuous_capable = True
    n_state = 9
    has_outputs = True

    def __init__(self, cfg, backend="c", generated=None, saturation_policy=None):
        from vtolgen.verify.bindings.backends import make_backend
        self.name = "adaptive-" + backend
        self.cfg = cfg
        be = make_backend(cfg, backend, generated=generated)
        if backend == "c":
            self._eval = be.step                  # vtolgen_controller alone: STEP_OUTPUTS
        else:
            self._eval = lambda x, est, ref: be.evaluate(x, est, ref)[_STEP_IN_ALL]
        self.rho = clip_radii(cfg)
        self.g = cfg.values["gravity"]
        # actuator limits (extension): what the estimates do while a limit acts (verify/closed_loop/saturation.py)
        self.limits = actuator_limits(cfg)
        if saturation_policy not in (None, *SATURATION_POLICIES):
            raise ValueError(f"saturation policy {saturation_policy!r}: one of {SATURATION_POLICIES}")
        self.policy = saturation_policy or RUNTIME_SATURATION_POLICY
        if saturation_policy:
            self.name += f" [{saturation_policy}]"
        self.reset()

    def reset(self, est0=None):
        self.est = [0.0] * 9 if est0 is None else [float(e) for e in est0]

    def state(self):
        return list(self.est)

    def evaluate(self, x, z, ref):
        """(thrust, torque, z', outputs) at (x, z, ref), nothing changed."""
        y = self._eval(np.asarray(x, float), np.asarray(z, float), ref)
        if not (y[O_UT] > SINGULAR_TOL * self.g and y[O_C1] > SINGULAR_TOL * self.g) \
                or not np.all(np.isfinite(y)):
            raise SimulationError(f"{self.name}: extraction singularity (13) or non-finite output "
                                  f"(u_t = {y[O_UT]:.3g}, c1 = {y[O_C1]:.3g})")
        return float(y[O_THRUST]), y[O_TORQUE:O_TORQUE + 3].tolist(), y[O_RATES:O_RATES + 9].tolist(), y

    def step(self, x, ref, dt):
        """One control period: evaluate at the current estimates, then advance them (with the
        saturation policy when an actuator limit acts; the plant applies the clamp)."""
        thrust, torque, rates, y = self.evaluate(x, self.est, ref)
        if self.limits.active:
            rates = saturated_rates(self.policy, self.limits, thrust, torque, rates)
        self.est = discrete_adaptation(self.est, rates, dt, self.rho)
        return thrust, torque, y

    def peek(self, x, ref):
        """The outputs at the current estimates, without advancing them (last sample)."""
        thrust, torque, _, y = self.evaluate(x, self.est, ref)
        return thrust, torque, y


class AdaptiveRuntime:
    """The C runtime (runtime/vtolgen_runtime.c) through verify/bindings/runtime.py: the object a
    flight stack calls; it integrates its estimates itself (zero-order hold setting only)."""
    continuous_capable = False
    n_state = 9
    has_outputs = True
    name = "adaptive-runtime"

    def __init__(self, cfg, dt_max=0.1, generated=None, delta_h=None):
        """delta_h: the hemisphere hysteresis (extension, runtime header section 9); None keeps
        the runtime's default, 1.0 is the paper's law (h = +1)."""
        from vtolgen.verify.bindings.runtime import Runtime
        self.cfg = cfg
        self.ctl = Runtime(cfg, "double", dt_max=dt_max, generated=generated)
        if delta_h is not None and self.ctl.set_hemisphere(delta_h) != "OK":
            raise ValueError(f"delta_h = {delta_h!r}: the runtime refuses it (0 < delta_h <= 1)")
        self.last_dt = None
        self.reset()

    def reset(self, est0=None):
        self.saturation = 0
        self.ctl.reset()
        if est0 is not None:
            self.ctl.estimates = np.asarray(est0, float)

    def state(self):
        return self.ctl.estimates.tolist()

    def step(self, x, ref, dt):
        status, y = self.ctl.step(x, ref, dt)
        if status != "OK":
            raise SimulationError(f"{self.name}: vtolgen_rt_step returned {status}")
        self.last_dt = dt
        self.saturation = self.ctl.saturation     # the runtime clamped its outputs itself
        return float(y[O_THRUST]), y[O_TORQUE:O_TORQUE + 3].tolist(), y

    def peek(self, x, ref):
        """The outputs at the current estimates (last sample): one step, estimates restored.
        The stored estimates are inside the clip balls, so writing them back (which clips)
        restores them exactly."""
        saved = self.ctl.estimates
        out = self.step(x, ref, self.last_dt or 1e-3)
        self.ctl.estimates = saved
        return out


def runtime_available():
    """True when verify/bindings/runtime.py exists and builds (the C runtime in the loop)."""
    try:
        from vtolgen.verify.bindings import runtime  # noqa: F401
    except ImportError:
        return False
    return True


CONTROLLERS = ("adaptive", "adaptive-c", "adaptive-casadi", "lee", "pid")


def make_controller(name, cfg, generated=None, **kw):
    """A controller by name (see the module docstring). generated: the folder of the generated
    C for the adaptive controllers that run it (default: the committed generated/)."""
    if name == "adaptive":
        return (AdaptiveRuntime(cfg, generated=generated, **kw) if runtime_available()
                else AdaptiveTwin(cfg, "c", generated))
    if name == "adaptive-c":
        return AdaptiveTwin(cfg, "c", generated)
    if name == "adaptive-casadi":
        return AdaptiveTwin(cfg, "casadi")
    if name == "lee":
        from vtolgen.verify.closed_loop.peers.lee import LeeController
        return LeeController.from_config(cfg, **kw)
    if name == "pid":
        from vtolgen.verify.closed_loop.peers.pid import CascadedPID
        return CascadedPID.from_config(cfg, **kw)
    raise ValueError(f"unknown controller {name!r} (one of {', '.join(CONTROLLERS)})")


# --- the simulator -------------------------------------------------------------------------

@dataclass
class SimOptions:
    duration: float = 20.0
    rate: float = 500.0          # Hz: controller rate (zoh) or RK4 step rate (continuous)
    mode: str = "zoh"            # "zoh" | "continuous"
    substeps: int = 1            # RK4 plant steps per controller period (zoh)
    thrust_min: float = 0.0      # actuator floor on T (N), the same for every controller; None: off
    limits: object = None        # derive.actuators.ActuatorLimits (extension): the vehicle's
                                 # thrust range and torque box, applied by the plant to every
                                 # controller; None: only the floor above
    progress: bool = False       # progress bar on stderr
    sign_flip_at: float = None   # s: from then on the controller is given -Q (the same attitude;
                                 # an estimator may hand either sign); None: never

    def validate(self):
        if not (math.isfinite(self.duration) and self.duration > 0):
            raise ValueError(f"duration must be positive, got {self.duration}")
        if not (math.isfinite(self.rate) and self.rate > 0):
            raise ValueError(f"rate must be positive, got {self.rate}")
        if self.mode not in ("zoh", "continuous"):
            raise ValueError(f"mode must be 'zoh' or 'continuous', got {self.mode!r}")
        if int(self.substeps) != self.substeps or self.substeps < 1:
            raise ValueError(f"substeps must be a positive integer, got {self.substeps}")


@dataclass
class SimResult:
    t: np.ndarray                # (N+1,)
    x: np.ndarray                # (N+1, 13) STATE layout
    z: np.ndarray                # (N+1, n) controller state (estimates theta1, theta2, theta3)
    ref: np.ndarray              # (N+1, 18) REFERENCE layout (heading in the last 3)
    thrust: np.ndarray           # (N+1,) N, as applied (after the actuator floor)
    torque: np.ndarray           # (N+1, 3) N m
    outputs: np.ndarray = None   # (N+1, STEP_OUTPUTS.size) for the adaptive controller
    controller: str = ""
    mode: str = "zoh"
    rate: float = 0.0
    theta_a: np.ndarray = None
    theta_b: np.ndarray = None
    plant: object = None
    wall_time: float = 0.0
    thrust_clipped: int = 0      # samples where the actuator floor was active
    saturated: int = 0           # samples where an actuator limit (SimOptions.limits) acted
    att_err: np.ndarray = None   # (N+1,) attitude error angle, rad: of Q~ (20) for the adaptive
                                 # controller, of the peer's own attitude command for the peers
    meta: dict = field(default_factory=dict)

    @property
    def p_err(self):
        return self.x[:, 0:3] - self.ref[:, 0:3]

    @property
    def v_err(self):
        return self.x[:, 3:6] - self.ref[:, 3:6]


class Progress:
    """A light progress bar on stderr, drawn only when stderr is a terminal, at most 10 times
    a second."""

    def __init__(self, total, label, enabled):
        self.total, self.label = total, label
        self.enabled = enabled and sys.stderr.isatty()
        self.last = 0.0

    def update(self, k, force=False):
        if not self.enabled:
            return
        now = time.monotonic()
        if not force and now - self.last < 0.1:
            return
        self.last = now
        frac = k / self.total if self.total else 1.0
        bar = "#" * int(30 * frac)
        sys.stderr.write(f"\r{self.label} [{bar:<30}] {100 * frac:5.1f}%")
        sys.stderr.flush()

    def close(self):
        if self.enabled:
            self.update(self.total, force=True)
            sys.stderr.write("\n")


def simulate(controller, trajectory, x0, plant_params, options, est0=None, label="sim"):
    """Run one closed loop. x0: 13 floats (STATE layout); plant_params: PlantParams."""
    options.validate()
    P = plant_mod.Plant(plant_params)
    dt = 1.0 / options.rate
    N = int(round(options.duration * options.rate))
    if options.mode == "continuous" and not controller.continuous_capable:
        raise ValueError(f"controller {controller.name} has no continuous setting "
                         "(it integrates its own state); use adaptive-c or adaptive-casadi")
    controller.reset(est0)
    nz = controller.n_state
    T = np.empty(N + 1)
    X = np.empty((N + 1, 13))
    Z = np.empty((N + 1, nz))
    REF = np.empty((N + 1, chain.REFERENCE.size))
    TH = np.empty(N + 1)
    TQ = np.empty((N + 1, 3))
    Y = np.empty((N + 1, LOG.size)) if controller.has_outputs else None
    ATT = np.full(N + 1, np.nan)          # attitude error angle, rad (peers log it themselves)
    x = plant_mod.initial_state(x0[0:3], x0[3:6], x0[6:10], x0[10:13])
    floor = options.thrust_min
    limits = options.limits if options.limits is not None and options.limits.active else None
    clipped = saturated = 0
    bar = Progress(N, label, options.progress)
    t0 = time.perf_counter()

    def actuate(thrust, torque, count=True):
        """The plant's actuators: the limits of the vehicle (if any), then T >= floor."""
        nonlocal clipped, saturated
        if limits is not None:
            thrust, torque, mask = limits.clamp(thrust, torque)
            # a controller that applies the limits itself (the C runtime) reports them
            mask |= getattr(controller, "saturation", 0)
            saturated += count and mask != 0
        if floor is not None and thrust < floor:
            clipped += count
            return floor, torque
        return thrust, torque

    def log_outputs(k, thrust, torque, y):
        """Sample k of the applied thrust and torque and of the controller's outputs."""
        TH[k], TQ[k] = thrust, torque
        if Y is not None:
            Y[k] = y
        elif y is not None:
            ATT[k] = y.get("att_err", np.nan)

    try:
        if options.mode == "zoh":
            h = dt / options.substeps
            for k in range(N + 1):
                t = k * dt
                ref = trajectory.flat(t)
                T[k] = t
                X[k] = x
                Z[k] = controller.state()
                REF[k] = ref
                xm = x
                if options.sign_flip_at is not None and t >= options.sign_flip_at:
                    xm = list(x[0:6]) + [-c for c in x[6:10]] + list(x[10:13])
                if k == N:
                    thrust, torque, y = controller.peek(xm, ref)
                else:
                    thrust, torque, y = controller.step(xm, ref, dt)
                thrust, torque = actuate(thrust, torque)
                log_outputs(k, thrust, torque, y)
                if k == N:
                    break
                for _ in range(options.substeps):
                    x = P.rk4_step(x, h, thrust, torque)
                bar.update(k)
        else:
            z = controller.state()
            f = P.rates

            def rhs(xs, zs, t, first=False):
                thrust, torque, zdot, y = controller.evaluate(xs, zs, trajectory.flat(t))
                thrust, torque = actuate(thrust, torque, first)
                return f(xs, thrust, torque), zdot, thrust, torque, y

            for k in range(N + 1):
                t = k * dt
                ref = trajectory.flat(t)
                T[k], X[k], Z[k], REF[k] = t, x, z, ref
                k1x, k1z, thrust, torque, y = rhs(x, z, t, True)
                log_outputs(k, thrust, torque, y)
                if k == N:
                    break
                half = 0.5 * dt
                x2 = [a + half * b for a, b in zip(x, k1x)]
                z2 = [a + half * b for a, b in zip(z, k1z)]
                k2x, k2z = rhs(x2, z2, t + half)[:2]
                x3 = [a + half * b for a, b in zip(x, k2x)]
                z3 = [a + half * b for a, b in zip(z, k2z)]
                k3x, k3z = rhs(x3, z3, t + half)[:2]
                x4 = [a + dt * b for a, b in zip(x, k3x)]
                z4 = [a + dt * b for a, b in zip(z, k3z)]
                k4x, k4z = rhs(x4, z4, t + dt)[:2]
                s = dt / 6.0
                x = [a + s * (b + 2 * c + 2 * d + e) for a, b, c, d, e in zip(x, k1x, k2x, k3x, k4x)]
                z = [a + s * (b + 2 * c + 2 * d + e) for a, b, c, d, e in zip(z, k1z, k2z, k3z, k4z)]
                plant_mod.quat_normalize(x)
                bar.update(k)
    except (SimulationError, plant_mod.PlantError) as e:
        raise SimulationError(f"{label}: at t = {k * dt:.4f} s: {e}") from None
    finally:
        bar.close()
    if not np.all(np.isfinite(X)):
        raise SimulationError(f"{label}: the state became non-finite")
    if Y is not None:   # the angle of Q~ (20)
        ATT = 2.0 * np.arccos(np.minimum(1.0, np.abs(Y[:, O_QT])))
    return SimResult(T, X, Z, REF, TH, TQ, Y, controller.name, options.mode, options.rate,
                     plant_params.theta_a, plant_params.theta_b, plant_params,
                     time.perf_counter() - t0, clipped, saturated, att_err=ATT)


# --- what a run shows ----------------------------------------------------------------------

def time_to_reach(t, err, tol):
    """First time after which err stays below tol until the end (None if it never settles)."""
    above = np.nonzero(err >= tol)[0]
    if above.size == 0:
        return float(t[0])
    if above[-1] == len(t) - 1:
        return None
    return float(t[above[-1] + 1])


def metrics(res, mass, gravity):
    """The comparison-table numbers of one run."""
    e = np.linalg.norm(res.p_err, axis=1)
    hover = mass * gravity
    tq = np.linalg.norm(res.torque, axis=1)
    return {
        "rms_error_m": float(np.sqrt(np.mean(e ** 2))),
        "final_error_m": float(e[-1]),
        "max_error_after_half_m": float(np.max(e[len(e) // 2:])),
        "time_to_1cm_s": time_to_reach(res.t, e, 0.01),
        "peak_thrust_N": float(np.max(res.thrust)),
        "peak_torque_Nm": float(np.max(tq)),
        "rms_thrust_dev_N": float(np.sqrt(np.mean((res.thrust - hover) ** 2))),
        "rms_torque_Nm": float(np.sqrt(np.mean(tq ** 2))),
        "thrust_clipped_samples": int(res.thrust_clipped),
        "saturated_samples": int(res.saturated),
    }


def z_29(u):
    """(29) row-wise: z(u) = (1 + u^T u)^(-1/2) u."""
    return u / np.sqrt(1.0 + np.sum(u * u, axis=-1, keepdims=True))


def lyapunov_V2_66(res, cfg):
    """V2 of (66) at every sample, from the true theta_a, theta_b the plant knows:
    V1 (48) = k1 (1 + p~^T p~)^(1/2) + 1/2 v~^T Gamma_v v~ + 2 gamma_q (1 - q~0)
              + 1/(2 gamma_theta1) theta1~^T theta1~,  theta1~ = theta_a - theta1_hat - k_theta z(v~) (28)
    V2 = V1 + 1/2 Omega~^T I_b Omega~ + 1/(2 gamma_theta2) theta2~^T theta2~
            + 1/(2 gamma_theta3) theta3~^T theta3~,  Omega~ = Omega - Omega_d (11).
    Needs the logged outputs (q_tilde, omega_d) of the adaptive controller. With a [gains]
    saturation_width c (the length-unit extension) V2 is that of the unit c, where the runtime
    runs the paper's law: lengths and accelerations / c, torques and inertia / c^2."""
    if res.outputs is None:
        raise ValueError("V2 needs the adaptive controller's logged outputs")
    c = flight_unit(cfg)
    v = in_flight_unit(cfg).values
    pt, vt = res.p_err / c, res.v_err / c
    Gv, Ib = np.asarray(v["Gamma_v"]), np.asarray(v["inertia"])
    qt0 = res.outputs[:, O_QT]
    Od = res.outputs[:, O_OD:O_OD + 3]
    Wt = res.x[:, 10:13] - Od
    th1 = (res.theta_a - res.z[:, 0:3]) / c - v["k_theta"] * z_29(vt)
    th2 = (res.theta_a - res.z[:, 3:6]) / c
    th3 = (res.theta_b - res.z[:, 6:9]) / c ** 2
    V1 = (v["k1"] * np.sqrt(1 + np.sum(pt * pt, 1)) + 0.5 * np.einsum("ki,ij,kj->k", vt, Gv, vt)
          + 2 * v["gamma_q"] * (1 - qt0) + np.sum(th1 * th1, 1) / (2 * v["gamma_theta1"]))
    return (V1 + 0.5 * np.einsum("ki,ij,kj->k", Wt, Ib, Wt) + np.sum(th2 * th2, 1) / (2 * v["gamma_theta2"])
            + np.sum(th3 * th3, 1) / (2 * v["gamma_theta3"]))


def heading_error(res):
    """The heading extension's error at every sample, rad in (-pi, pi]: the twist of the
    vehicle's attitude about NED z, 2 atan2(q3, q0), minus the reference's psi (psi is that
    twist of Q_d, derive/chain.py): -> 0 when Q -> +-Q_d."""
    q = res.x[:, 6:10]
    d = 2.0 * np.arctan2(q[:, 3], q[:, 0]) - res.ref[:, 15]
    return np.angle(np.exp(1j * d))


def max_rise(V):
    """The largest increase V(t_j) - V(t_i) over i < j (0 if V never increases)."""
    running_min = np.minimum.accumulate(V)
    return float(max(0.0, np.max(V - running_min)))


def theorem1_checks(res, cfg):
    """The claims of Theorem 1 measured on one adaptive run (no verdict: see scenarios.py)."""
    e = np.linalg.norm(res.p_err, axis=1)
    bounds = projection_bounds(cfg)
    est_norms = [np.linalg.norm(res.z[:, 3 * i:3 * i + 3], axis=1) for i in range(3)]
    th1_err = np.linalg.norm(res.z[:, 0:3] - res.theta_a, axis=1)
    out = {
        "final_error_m": float(e[-1]),
        "time_to_1cm_s": time_to_reach(res.t, e, 0.01),
        "max_est_norm": [float(np.max(n)) for n in est_norms],
        "est_bound": list(bounds),
        "est_inside_bound": bool(all(np.max(n) < b for n, b in zip(est_norms, bounds))),
        "theta1_final_error": float(th1_err[-1]),
        "theta_a_norm": float(np.linalg.norm(res.theta_a)),
        "theta1_final": res.z[-1, 0:3].tolist(), "theta2_final": res.z[-1, 3:6].tolist(),
        "theta3_final": res.z[-1, 6:9].tolist(),
        "theta_a": res.theta_a.tolist(), "theta_b": res.theta_b.tolist(),
        "final_q_tilde_vec": float(np.linalg.norm(res.outputs[-1, O_QT + 1:O_QT + 4]))
        if res.outputs is not None else None,
    }
    he = np.degrees(np.abs(heading_error(res)))
    out["final_heading_error_deg"] = float(he[-1])
    out["time_to_1deg_heading_s"] = time_to_reach(res.t, he, 1.0)
    if res.outputs is not None:
        V2 = lyapunov_V2_66(res, cfg)
        out["V2_initial"], out["V2_final"] = float(V2[0]), float(V2[-1])
        out["V2_max_rise"] = max_rise(V2)
    return out
