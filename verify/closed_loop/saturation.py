"""What the adaptation should do while an actuator limit acts (extension beyond the paper):
the three policies of verify/closed_loop/sim.py (keep integrating, freeze, scale) compared in closed loop,
on the default config's gains with a motor model, in three scenarios that saturate.

    python -m vtolgen.verify.closed_loop.saturation [--config FILE] [--json FILE] [--markdown FILE]
    make saturation-docs      # writes docs/saturation.md

The vehicle: the config's, plus the rotor model `quad_x` when the config has no limits of its
own (four rotors in x, 0.2 m arms, the tuner's generic quadrotor) at thrust-to-weight 2 and 1.4,
whose limits derive/actuators.py derives. The plant applies the same limits to
every run (verify/closed_loop/sim.py); the controller is the generated C with the Python twin of the
runtime's discrete adaptation, the policy acting on the estimate rates of a saturated step.
A row without limits (the paper's law, same plant otherwise unlimited) is the reference.

Scenarios (verify/closed_loop/scenarios.py, wind and disturbance torque on):
  upside-down      179 deg initial rotation about body x, hover reference
  far-start        10.4 m from the hover reference
  figure-eight-lim the figure eight of `figure-eight-torque` sped up until sup ||r''|| is
                   LIMIT_FRACTION of delta_r (Assumption 1 at its edge)
Numbers per run: final ||p~||, time after which ||p~|| < 1 cm, RMS ||p~||, the share of
saturated samples, the largest and the final ||theta1_hat - theta_a||, the largest
||theta_i_hat|| relative to its bound delta_i + eps_alpha[i].
"""
import argparse
import dataclasses
import json
import math
import sys

import numpy as np

from vtolgen.paths import DEFAULT_CONFIG
from vtolgen.derive import config as config_mod
from vtolgen.derive.actuators import MotorModel, actuator_limits

from . import scenarios as S
from . import sim
from . import trajectories as tr

def quad_x(thrust_to_weight, mass=1.0, gravity=9.81):
    """Four rotors in x, 0.2 m arms, drag/thrust 0.016 m: the tuner's generic quadrotor."""
    return MotorModel(count=4, layout="x", arm_length=0.2,
                      max_thrust=thrust_to_weight * mass * gravity / 4,
                      yaw_moment_coefficient=0.016, time_constant=0.03)


COMPARISON_THRUST_TO_WEIGHT = (2.0, 1.4)
LIMIT_FRACTION = 0.97
RATE = 500.0


def limited_configs(cfg):
    """[(label, config)]: cfg itself if it has actuator limits, else cfg with the quad_x rotor
    model at each COMPARISON_THRUST_TO_WEIGHT."""
    if actuator_limits(cfg).active:
        return [("config", cfg)]
    m, g = cfg.values["mass"], cfg.values["gravity"]
    return [(f"thrust-to-weight {tw:g}", dataclasses.replace(cfg, motors=quad_x(tw, m, g)))
            for tw in COMPARISON_THRUST_TO_WEIGHT]


def figure_eight_at_limit(cfg):
    """The Lemniscate of figure-eight-torque with the rate raised until sup ||r''|| reaches
    LIMIT_FRACTION delta_r (bisection on omega; the bound is checked by Trajectory.check)."""
    target = LIMIT_FRACTION * cfg.bounds["delta_r"]
    lo, hi = 0.1, 3.0
    for _ in range(40):
        w = 0.5 * (lo + hi)
        a, az = tr.Lemniscate(S.HOVER, 1.5, w, 0.3).accel_bounds()
        if a <= target and az < cfg.bounds["delta_rz"]:
            lo = w
        else:
            hi = w
    traj = tr.Lemniscate(S.HOVER, 1.5, lo, 0.3)
    traj.check(cfg)
    return traj


def cases(cfg):
    """(name, trajectory, scenario providing the start and the plant, duration)."""
    fig = S.get("figure-eight-torque")
    return [("upside-down", None, S.get("upside-down"), None),
            ("far-start", None, S.get("far-start"), None),
            ("figure-eight-lim", figure_eight_at_limit(cfg), fig, None)]


def run_one(cfg, name, traj, scn, policy, duration=None, limits=True):
    traj = traj or scn.trajectory()
    traj.check(cfg)
    ctl = sim.AdaptiveTwin(cfg, "c", saturation_policy=policy if limits else None)
    if not limits:
        ctl.limits = dataclasses.replace(actuator_limits(cfg), thrust_min=0.0,
                                         thrust_max=math.inf, torque_max=(math.inf,) * 3)
    opts = sim.SimOptions(duration=duration or scn.duration, rate=RATE,
                          limits=actuator_limits(cfg) if limits else None)
    res = sim.simulate(ctl, traj, scn.initial_state(traj), scn.plant_params(cfg), opts,
                       label=f"{name} / {policy}")
    e = np.linalg.norm(res.p_err, axis=1)
    th1 = np.linalg.norm(res.z[:, 0:3] - res.theta_a, axis=1)
    bounds = sim.projection_bounds(cfg)
    est_rel = max(float(np.max(np.linalg.norm(res.z[:, 3 * i:3 * i + 3], axis=1)) / bounds[i])
                  for i in range(3))
    return {"scenario": name, "policy": policy if limits else "no limits",
            "duration_s": float(res.t[-1]),
            "final_error_m": float(e[-1]), "time_to_1cm_s": sim.time_to_reach(res.t, e, 0.01),
            "rms_error_m": float(np.sqrt(np.mean(e ** 2))),
            "saturated_share": res.saturated / max(1, len(res.t) - 1),
            "theta1_err_max": float(np.max(th1)), "theta1_err_final": float(th1[-1]),
            "est_norm_over_bound_max": est_rel,
            "peak_thrust_N": float(np.max(res.thrust)),
            "peak_torque_Nm": float(np.max(np.abs(res.torque)))}


def compare(cfg, duration=None, policies=sim.SATURATION_POLICIES):
    """[(label, config, rows)] for each vehicle of limited_configs."""
    out = []
    for label, c in limited_configs(cfg):
        rows = []
        for name, traj, scn, _ in cases(c):
            rows.append(run_one(c, name, traj, scn, "keep", duration, limits=False))
            for pol in policies:
                rows.append(run_one(c, name, traj, scn, pol, duration))
        out.append((label, c, rows))
    return out


DOC_HEAD = """# Actuator limits: what the adaptation does while saturated

*An extension beyond the paper.* Generated by `make saturation-docs`
(`python -m vtolgen.verify.closed_loop.saturation`); the prose is in `verify/closed_loop/saturation.py`.

The C runtime clamps the thrust to `[thrust_min, thrust_max]` and the body torque to a per-axis
box after the controller (`runtime/vtolgen_runtime.h`, section 8), and reports it with
`vtolgen_rt_saturation()`. While a limit acts, the velocity error carries the actuator deficit,
and the adaptation laws (51), (69), (70) read it as disturbance. Three policies for the
estimates on a saturated step were compared, in the same plant (the limits applied to the
plant, wind and disturbance torque on), with the default config's gains:

- **keep**: integrate the law's rates as computed (the paper's law, blind to the clamp);
- **freeze**: hold the estimates (no update on a saturated step);
- **scale**: multiply the rates by the smallest |applied| / |demanded| of the clamped channels.

Vehicles: the tuner's generic quadrotor (four rotors in x, 0.2 m arms, drag/thrust 0.016 m)
at thrust-to-weight 2 and 1.4; the limits come from `derive/actuators.py` (every clamped
command realisable by the rotors). Scenarios: the 179 deg upside-down start, the start
10.4 m away, and the figure eight of `figure-eight-torque` sped up until sup ‖r̈‖ is 97 % of
δ_r. "no limits" is the paper's law in the unlimited plant, for reference. Columns: final
position error, time after which it stays below 1 cm (— never within the run), RMS position
error, share of saturated samples, largest and final ‖θ̂₁ − θ_a‖ (m/s²), largest ‖θ̂ᵢ‖ over its
projection bound δᵢ + ε_α.

**Decision: freeze** (what the runtime does). In the one scenario where saturation lasts (the
upside-down start), holding the estimates gives the smallest final error on both vehicles and
the smallest excursion of the estimates: with thrust-to-weight 1.4 it is the only policy that
ends within 10 cm after 40 s, and it saturates a third less of the time than keep. Keep winds
the estimates towards their projection bound (max ‖θ̂ᵢ‖/bound 0.77 against 0.37-0.47 for
freeze): the projection bounds the windup, but unwinding it costs time. Scaling lies between.
Where saturation is brief (far start, figure eight at the edge of Assumption 1) the three agree
to within 10 % in every column. The cost of freezing: under a limit that acts for a long time
(a wind beyond the thrust margin) nothing is learned until it stops acting.

What it does to Theorem 1: while a limit acts, no claim (the applied input is not the
law's). The estimates stay in their balls under every policy (column "max ‖θ̂ᵢ‖/bound" < 1),
so when the limits stop acting the loop is the paper's from that state on. Note that with
limits the upside-down recovery takes 15 s instead of 8.6 s on the stronger vehicle and does
not finish in 40 s on the weaker one: a fast flip needs more torque than the box allows and
the vehicle falls while it turns.

"""


def markdown(results):
    return "\n".join(table(label, c, rows) for label, c, rows in results)


def table(label, cfg, rows):
    lim = actuator_limits(cfg)
    f = lambda v, fmt: "—" if v is None else fmt % v
    out = [f"**{label}**: {lim.describe()}.", "",
           "| scenario | policy | final ‖p̃‖ | to 1 cm | RMS ‖p̃‖ | saturated | max ‖θ̂₁−θ_a‖ | final ‖θ̂₁−θ_a‖ | max ‖θ̂ᵢ‖/bound |",
           "|---|---|---|---|---|---|---|---|---|"]
    for r in rows:
        out.append(f"| {r['scenario']} | {r['policy']} | {r['final_error_m']:.2e} m | "
                   f"{f(r['time_to_1cm_s'], '%.1f s')} | {r['rms_error_m']:.3f} m | "
                   f"{100 * r['saturated_share']:.1f} % | {r['theta1_err_max']:.3f} | "
                   f"{r['theta1_err_final']:.2e} | {r['est_norm_over_bound_max']:.3f} |")
    return "\n".join(out) + "\n"


def main(argv=None):
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--config", default=str(DEFAULT_CONFIG))
    p.add_argument("--duration", type=float, default=None, help="s (default: each scenario's)")
    p.add_argument("--json")
    p.add_argument("--markdown")
    a = p.parse_args(argv)
    results = compare(config_mod.load(a.config), a.duration)
    text = markdown(results)
    sys.stdout.write(text)
    if a.json:
        with open(a.json, "w") as fh:
            json.dump({label: rows for label, _, rows in results}, fh, indent=1)
    if a.markdown:
        with open(a.markdown, "w") as fh:
            fh.write(DOC_HEAD + text)


if __name__ == "__main__":
    main()
