"""The linear prediction of what white noise on the commanded rotor speeds (flights.RotorNoise,
report --floor --rotor-noise) does to the position, for vtolgen's loop and SE3Control's: the
loops' sensitivity to an actuator perturbation of known size, the quantity that orders the
floors of report --floor (docs/simulation.md).

Near hover a rotor speed perturbation d_w_i gives the rotor thrust 2 k_eta w_hover d_w_i, and
the mixer of rotorpy's Multirotor (the inverse of vehicle.allocation) turns the four into the
collective thrust and the FLU moments; the rotor lag is in both loop models. White noise of
sigma rad/s on every rotor is then white noise on the wrench with the input matrix
wrench_noise_inputs(qp, sigma) (4 x rotors, one column per rotor), correlated between channels
only through the mixer. With it:
  vtolgen     verify/gains/sampled.command_noise_covariance on the preset's sampled loop (the
              paper's law linearized at the undisturbed hover, motor lag, 500 Hz hold;
              NED/FRD: u_t = T / m, torque (M_x, -M_y, -M_z)),
  SE3Control  se3_margins.noise_covariance on its channel models (the same vehicle, lag,
              hold),
both the covariance of the position at t = horizon from rest, summarised as report --floor
summarises a flight's tail (the median of |p|) and as its RMS. What the models leave out:
rotorpy's aerodynamics and the nonlinear terms. report --floor flies vtolgen-drag-model, whose
design-model drag cancels rotorpy's linear rotor drag: its loop on the dragged vehicle is the
paper's on the drag-free model, which is what is predicted for it.

    python -m vtolgen.integrations.rotorpy.rotor_noise [--sigma 1e-8]   # both vehicles
    python -m vtolgen.integrations.rotorpy.rotor_noise --probe crazyflie --max-thrust 0.575
    python -m vtolgen.integrations.rotorpy.rotor_noise --rounding
"""
import argparse
import math

import numpy as np

from vtolgen.derive import config as config_mod
from vtolgen.paths import CONFIGS
from vtolgen.verify.gains import sampled as SD

from . import se3_margins as S
from .flights import hover_rotor_speed, make_controller, vehicle_params
from .vehicle import allocation

KINDS = ("vtolgen", "se3", "se3-matched", "se3-margins")   # as flights.make_controller
RATE = 500.0          # Hz, the flights' control rate
SIGMA = 1e-8          # rad/s, report --floor --rotor-noise's documented run


def wrench_noise_inputs(qp, sigma):
    """4 x rotors: (thrust N, moments N m FLU) per unit white noise on each commanded rotor
    speed, for noise of sigma rad/s (linearized at the hover speed)."""
    if not (math.isfinite(sigma) and sigma > 0):
        raise ValueError(f"sigma: expected a finite standard deviation > 0 rad/s, got {sigma!r}")
    mixer = np.linalg.pinv(allocation(qp))            # rotor thrusts -> (T, M FLU)
    return mixer * (2.0 * qp["k_eta"] * hover_rotor_speed(qp) * sigma)


def vtolgen_inputs(inputs_flu, mass):
    """The same inputs as vtolgen's commands: u_t = T / m (m/s^2), torque FRD (M_x, -M_y,
    -M_z)."""
    return np.asarray(inputs_flu, float) * np.array([[1.0 / mass], [1.0], [-1.0], [-1.0]])


def vtolgen_disc(cfg, rate=RATE):
    """The preset's discrete loop (sampled.Discrete) at `rate` with its motor lag, linearized
    at the undisturbed hover the noise flights hold (not at the config's [plant] disturbance,
    whose tilt would couple the thrust into the horizontal axes)."""
    return SD.discrete_loop(cfg, SD.LoopModel.from_config(cfg, rate=rate), np.zeros(6))


def se3_controller(kind, qp, cfg):
    """The SE3Control of a KINDS name, as the flights make it (flights.make_controller)."""
    if kind not in KINDS[1:]:
        raise ValueError(f"unknown controller {kind!r} (one of {', '.join(KINDS)} or "
                         f"vtolgen-drag-model)")
    return make_controller(kind, qp, cfg)


def position_covariance(vehicle, kind, sigma=SIGMA, horizon=60.0, rate=RATE, cfg=None):
    """The predicted covariance (3 x 3, m^2) of the position at t = horizon under rotor noise
    sigma (rad/s) on rotorpy's `vehicle`, flown by `kind` (KINDS; vtolgen-drag-model as
    vtolgen: with rotorpy's drag cancelled by its design model, its loop on the dragged
    vehicle is the paper's on the drag-free model, to what D leaves out); vtolgen with cfg
    (default: the vehicle's preset)."""
    qp = vehicle_params(vehicle)
    cfg = config_mod.load(CONFIGS / f"{vehicle}.toml") if cfg is None else cfg
    inputs = wrench_noise_inputs(qp, sigma)
    if kind in ("vtolgen", "vtolgen-drag-model"):
        return SD.command_noise_covariance(vtolgen_disc(cfg, rate),
                                           vtolgen_inputs(inputs, qp["mass"]), horizon)
    return S.noise_covariance(qp, inputs, horizon, rate, se3_controller(kind, qp, cfg))


def linear_response(vehicle, kind, rotor_noise, rate=RATE):
    """The linear prediction of one flight at rest at the reference: the ENU position
    (steps + 1 x 3, m) of the loop of position_covariance driven by the rotor speed noise
    sequence rotor_noise (steps x rotors, rad/s; row k added to the commands of period k, as
    flights.RotorNoise adds its k-th draw to the k-th update)."""
    qp = vehicle_params(vehicle)
    cfg = config_mod.load(CONFIGS / f"{vehicle}.toml")
    n = np.asarray(rotor_noise, float)
    if n.ndim != 2 or n.shape[1] != qp["num_rotors"]:
        raise ValueError(f"rotor_noise: expected a steps x {qp['num_rotors']} array, got "
                         f"shape {n.shape}")
    u = n @ wrench_noise_inputs(qp, 1.0).T                 # (T, M FLU) per period
    out = np.zeros((len(n) + 1, 3))
    if kind in ("vtolgen", "vtolgen-drag-model"):
        d = vtolgen_disc(cfg, rate)
        M, G = d.matrix(), d.G_full
        uv = u @ vtolgen_inputs(np.eye(4), qp["mass"]).T
        X = np.zeros(d.n)
        for k, w in enumerate(uv):
            X = M @ X
            X[:d.na] += G @ w
            # the linearization's heading puts the body's forward axis along its first axis,
            # as rotorpy's yaw 0 puts it along ENU x: model (1, 2, 3) = ENU (x, -y, -z)
            out[k + 1] = (X[0], -X[1], -X[2])
        return out
    ctl = se3_controller(kind, qp, cfg)
    for i, ch in enumerate(S.CHANNELS):
        axis = S.POSITION_OF[ch]
        if axis is None:
            continue
        M, Gam = S.closed_loop(ch, qp, rate, ctl)
        x = np.zeros(M.shape[0])
        for k, w in enumerate(u[:, i]):
            x = M @ x + Gam[:, 0] * w
            out[k + 1, axis] = x[0]
    return out


def rms(P):
    """sqrt(E |p|^2) of a zero-mean position with covariance P."""
    return math.sqrt(float(np.trace(P)))


def median_norm(P, samples=200_000, seed=0):
    """The median of |p| for p ~ N(0, P) (what report --floor summarises), from a seeded
    sample of P's eigen-decomposition (relative accuracy about 0.3 %)."""
    w, V = np.linalg.eigh(0.5 * (P + P.T))
    z = np.random.default_rng(seed).standard_normal((samples, len(w))) * np.sqrt(np.clip(w, 0, None))
    return float(np.median(np.linalg.norm(z, axis=1)))


def table(sigma=SIGMA, horizon=60.0, vehicles=("crazyflie", "hummingbird")):
    rows = [f"Predicted position at {horizon:g} s under white noise of {sigma:g} rad/s on every "
            f"commanded rotor speed ({RATE:g} Hz hold, rotor lag; linear, from rest): "
            "median |p| (RMS)", "",
            "| vehicle | " + " | ".join(KINDS) + " | vtolgen / se3 |",
            "|---|" + "---|" * (len(KINDS) + 1)]
    for v in vehicles:
        P = {k: position_covariance(v, k, sigma, horizon) for k in KINDS}
        rows.append(f"| {v} | " + " | ".join(f"{median_norm(P[k]):.3g} ({rms(P[k]):.3g}) m"
                                            for k in KINDS) +
                    f" | {median_norm(P['vtolgen']) / median_norm(P['se3']):.3g} |")
    return "\n".join(rows)


def command_rounding(vehicle, kind, samples=400, scale=1e-13, seed=0):
    """A controller's own rounding on its commanded rotor speeds near hover (rad/s per rotor,
    the standard deviation over `samples` states): at hover at the reference plus a seeded
    perturbation of every state component (position, velocity, quaternion vector part, rate)
    of size `scale`, the command minus its linear part (the Jacobian by central differences
    at 1e-7, where the slope is exact to far below this) minus the command at hover. What is
    left at perturbations this small is the rounding of the controller's arithmetic. A fresh
    controller per state (vtolgen's estimates at zero, as at the start of a flight)."""
    qp = vehicle_params(vehicle)
    cfg = config_mod.load(CONFIGS / f"{vehicle}.toml")
    if kind not in KINDS[:2] + ("vtolgen-drag-model",):
        raise ValueError(f"command_rounding: vtolgen, vtolgen-drag-model or se3, not {kind!r}")
    flat = {k: np.zeros(3) for k in ("x", "x_dot", "x_ddot", "x_dddot", "x_ddddot")}
    flat.update(yaw=0.0, yaw_dot=0.0, yaw_ddot=0.0)
    w_h = hover_rotor_speed(qp)
    shared = None if kind.startswith("vtolgen") else make_controller(kind, qp, cfg)

    def cmd(d):
        q = np.array([d[6], d[7], d[8], 1.0])
        state = {"x": d[0:3], "v": d[3:6], "q": q / np.linalg.norm(q), "w": d[9:12],
                 "wind": np.zeros(3), "rotor_speeds": np.full(qp["num_rotors"], w_h)}
        ctl = shared or make_controller(kind, qp, cfg)
        return np.asarray(ctl.update(0.0, state, flat)["cmd_motor_speeds"], float)
    h = 1e-7
    J = np.column_stack([(cmd(h * e) - cmd(-h * e)) / (2 * h) for e in np.eye(12)])
    c0 = cmd(np.zeros(12))
    rng = np.random.default_rng(seed)
    res = np.array([cmd(d) - c0 - J @ d for d in scale * rng.standard_normal((samples, 12))])
    return float(np.std(res))


PROBE_STEP = 1.2      # the factor each gain is moved by in probe


def probe(vehicle, max_thrust=None, step=PROBE_STEP, sigma=SIGMA, horizon=60.0):
    """Whether the preset's sensitivity to rotor noise can be lowered within the tuner's
    limits: every free gain of the tuner (verify/gains/tuning.FREE) moved by x step and / step
    alone; per move (gain, factor, keeps the limits, the limits it breaks, the slowest decay
    rate, the predicted median |p| under rotor noise relative to the preset's); in the
    preset's length unit when it has one, as tune_in_length_unit tunes.
    max_thrust: the tuner's --max-thrust (the Crazyflie preset needs 0.575 N)."""
    from vtolgen.verify.gains import tuning as T
    if not (math.isfinite(step) and step > 1):
        raise ValueError(f"step: expected a factor > 1, got {step!r}")
    cfg = config_mod.load(CONFIGS / f"{vehicle}.toml")
    c = float(getattr(cfg, "saturation_width", 1.0) or 1.0)
    # the tuner works in the preset's length unit (tune_in_length_unit): limits and gains
    # there; flown(g): the SI config that flies gains g of the unit c
    lim = T.Limits.default_for(cfg).with_options(max_thrust=max_thrust)
    if c != 1.0:
        cu, flown = T.length_unit_problem(cfg, c)
        lim = lim.in_length_unit(c)
    else:
        cu, flown = cfg, (lambda g: T.config_with(cfg, g))
    g0 = T.gains_of(cu)
    base = T.evaluate(cu, g0, "practical", lim)
    if not base.feasible:
        raise ValueError(f"the {vehicle} preset breaks the tuner's limits ({', '.join(base.failing)}); "
                         f"give the thrust limit it was tuned with (--max-thrust)")
    m0 = median_norm(position_covariance(vehicle, "vtolgen", sigma, horizon, cfg=flown(g0)))
    rows = [("preset", 1.0, True, [], base.sigma, 1.0)]
    for k in T.FREE:
        for f in (step, 1 / step):
            g = dict(g0)
            g[k] = g0[k] * f
            cand = T.evaluate(cu, g, "practical", lim)
            m = median_norm(position_covariance(vehicle, "vtolgen", sigma, horizon, cfg=flown(g)))
            rows.append((k, f, cand.feasible, list(cand.failing), cand.sigma, m / m0))
    return rows


def probe_table(vehicle, rows):
    out = [f"{vehicle}: each tuner gain moved alone; the predicted median |p| under rotor noise "
           "relative to the preset's", "",
           "| gain | factor | keeps the limits | breaks | slowest decay rate | noise response |",
           "|---|---|---|---|---|---|"]
    for k, f, ok, bad, sig, rel in rows:
        out.append(f"| {k} | x{f:.3g} | {'yes' if ok else 'no'} | {', '.join(bad) or '—'} | "
                   f"{sig:.3g} 1/s | {rel:.4f} |")
    lower = [r for r in rows[1:] if r[2] and r[5] < 1]
    best = min(lower, key=lambda r: r[5]) if lower else None
    out += ["", "lowest within the limits: " +
            (f"{best[5]:.4f} ({best[0]} x{best[1]:.3g})" if best else "none below the preset's")]
    return "\n".join(out)


def main(argv=None):
    p = argparse.ArgumentParser(prog="python -m vtolgen.integrations.rotorpy.rotor_noise",
                                description=__doc__.split("\n\n")[0])
    p.add_argument("--sigma", type=float, default=SIGMA, help="rad/s (default %(default)g)")
    p.add_argument("--horizon", type=float, default=60.0, help="s (default %(default)g)")
    p.add_argument("--probe", choices=("crazyflie", "hummingbird"),
                   help="instead: move each tuner gain of that preset alone (probe)")
    p.add_argument("--rounding", action="store_true",
                   help="instead: each controller's own rounding on its rotor commands near "
                        "hover (command_rounding), both vehicles")
    p.add_argument("--max-thrust", type=float, metavar="N",
                   help="with --probe: the tuner's thrust limit (the Crazyflie preset: 0.575)")
    a = p.parse_args(argv)
    if a.max_thrust is not None and a.probe is None:
        p.error("--max-thrust: only with --probe")
    for name, v in (("--sigma", a.sigma), ("--horizon", a.horizon)):
        if not (math.isfinite(v) and v > 0):
            p.error(f"{name}: expected a finite number > 0, got {v:g}")
    if a.rounding and a.probe:
        p.error("--rounding and --probe: one at a time")
    try:
        if a.rounding:
            kinds = ("vtolgen", "vtolgen-drag-model", "se3")
            print("| vehicle | hover speed, its quantum | " + " | ".join(kinds) + " |\n|---|---|" +
                  "---|" * len(kinds))
            for v in ("crazyflie", "hummingbird"):
                w = hover_rotor_speed(vehicle_params(v))
                print(f"| {v} | {w:.1f}, {np.spacing(w):.3g} rad/s | " +
                      " | ".join(f"{command_rounding(v, k):.2g} rad/s" for k in kinds) + " |")
        elif a.probe:
            print(probe_table(a.probe, probe(a.probe, a.max_thrust, sigma=a.sigma,
                                             horizon=a.horizon)))
        else:
            print(table(a.sigma, a.horizon))
    except ValueError as e:
        p.error(str(e))


if __name__ == "__main__":
    main()
