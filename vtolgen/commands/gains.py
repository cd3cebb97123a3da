"""`vtolgen gains`: are the gains of a config inside Theorem 1's sufficient conditions, by how
much, and how fast does the closed loop converge.

  vtolgen gains [--config FILE] [--json FILE] [--max-thrust N] [--strict]
                [--check-linearization] [--simulate SECONDS]
                [--tune theorem|practical [--seeds K] [--max-torque X,Y,Z] [--max-rate R]
                 [--fixed NAMES] [--write FILE]]

Prints the table of conditions (verify/gains/conditions.py: value, relation, bound, margin, relative
margin, pass/fail, kind), the eps_q the tool chose, and the hover linearization
(verify/gains/linearize.py: eigenvalues, neutral directions, the slowest mode's time constant and
the states it lives in). --strict exits 1 when a condition, lemma or limit fails.
"""
import argparse
import dataclasses
import json
import math
import sys
from pathlib import Path

import numpy as np

from vtolgen.paths import DEFAULT_CONFIG
from vtolgen.derive import config as config_mod

from vtolgen.verify.gains import conditions as G
from vtolgen.verify.gains import linearize as L


class OptionError(ValueError):
    """A bad option value: `run` prints it named and exits 2, as for a bad config (exit 1 is
    --strict's failing condition, which a script must be able to tell apart)."""


def add_arguments(p):
    from vtolgen.verify.gains.tuning import add_limit_options
    p.epilog = ("the table: one row per hypothesis of Theorem 1 (kind condition), per bound "
                "the proof uses\n(lemma, computed by optimization over the admissible set), "
                "per vehicle limit given\n(limit), and rows for information (info); value, "
                "relation and bound as printed, the\nmargin, the margin relative to the "
                "scale in the note, and the result of the relation.\n"
                "exit status: 0 done; 1 with --strict when a condition, lemma or limit fails; "
                "2 a config\nthe runtime refuses (named with its status code) or a bad option "
                "value (named).")
    p.add_argument("--config", default=str(DEFAULT_CONFIG), metavar="FILE",
                   help="vehicle, gains, projection and [plant] disturbance, TOML (default: "
                        "configs/default.toml)")
    p.add_argument("--json", metavar="FILE", help="also write everything as JSON to FILE")
    p.add_argument("--max-torque", metavar="X,Y,Z",
                   help="per-axis torque limits in N m for --tune (default: the motor box of "
                        "[vehicle.motors] or the [vehicle] actuator keys; without them "
                        "lever_arm (T_max - m g)/2 for roll and pitch, a tenth of it for yaw)")
    p.add_argument("--strict", action="store_true",
                   help="exit 1 unless every condition, lemma and limit holds")
    p.add_argument("--check-linearization", action="store_true",
                   help="compare the linear prediction with a nonlinear small-perturbation "
                        "simulation (a few seconds)")
    p.add_argument("--simulate", type=float, metavar="SECONDS",
                   help="run the standard recovery manoeuvre (verify/gains/tuning.py) for SECONDS "
                        "and print the errors along it")
    p.add_argument("--tune", choices=("theorem", "practical"),
                   help="search gains (verify/gains/tuning.py) and print the result")
    p.add_argument("--seeds", type=int, default=2, help="independent searches for --tune (2)")
    p.add_argument("--fixed", metavar="NAMES",
                   help="with --tune: comma-separated gains to keep at the config's values "
                        "(of kp, kv, k_theta, gamma_v, kq_xy, kq_z, kw_xy, kw_z, gamma_q, "
                        "gamma_theta1, gamma_theta2, gamma_theta3)")
    p.add_argument("--max-rate", type=float, metavar="R",
                   help="with --tune: fastest closed-loop mode allowed, 1/s (default 25; "
                        "none with a loop model, whose margins stand in for it)")
    add_limit_options(p, "with --tune", thrust_use="the vehicle's thrust limit: adds the row "
                      "m u_t_bar <= N to the report, and with --tune limits the search")
    p.add_argument("--write", metavar="FILE", help="with --tune: write the tuned config to FILE")
    p.add_argument("--saturation-width", type=float, metavar="M",
                   help="length-unit extension (derive/units.py): analyse (and with --tune tune) "
                        "the config with saturations z (29), phi (30) of width M m, M m/s "
                        "instead of its [gains] saturation_width (default: the config's; 1 is "
                        "the paper's); --write then writes it")
    p.add_argument("--rate", type=float, metavar="HZ",
                   help="control rate of the sampled-loop analysis (default: [runtime] rate_hz "
                        "of the config; none: continuous only)")
    p.add_argument("--motor-tau", type=float, metavar="S",
                   help="rotor thrust time constant (default: [vehicle.motors] time_constant)")
    p.add_argument("--delay", type=float, metavar="S",
                   help="state-to-motor delay (default: [runtime] delay, else 0)")
    p.add_argument("--objective", choices=("decay", "drag-circle"), default="decay",
                   help="with --tune: maximize the slowest decay rate (default), or minimize the "
                        "predicted error on a 1 m, 0.2 Hz circle under the linear drag --drag "
                        "(keeping the decay rate >= 0.3 1/s)")
    p.add_argument("--drag", metavar="DX,DY,DZ",
                   help="with --objective drag-circle: the drag diagonal, 1/s (v' = ... - D v)")
    p.add_argument("--start", choices=("config", "similar"), default="config",
                   help="with --tune: start from the config's gains, or from configs/default.toml's "
                        "(practical) or configs/theorem.toml's (theorem) scaled to this vehicle's "
                        "inertia (same closed-loop dynamics; verify/gains/tuning.py similarity_start)")


def _fmt(x, w=11):
    if x is None or (isinstance(x, float) and math.isnan(x)):
        return "n/a".rjust(w)
    if isinstance(x, float) and math.isinf(x):
        return ("inf" if x > 0 else "-inf").rjust(w)
    return f"{x:{w}.5g}"


def _result(r):
    """The result column: the printed relation's truth (a row whose relation holds never says
    FAIL); info rows (not hypotheses of the theorem) say met / not met."""
    holds = r.passed or (math.isfinite(r.margin) and (r.margin > 0 if r.relation in ("<", ">")
                                                       else r.margin >= 0))
    if r.kind == "info":
        return "met" if holds else "not met"
    if holds and not r.passed:
        return "n/a"        # the relation holds but says nothing (see the note)
    return "pass" if r.passed else "FAIL"


def print_table(rows, choice, out):
    w = max(len(r.label) for r in rows)
    out.write(f"  {'kind':9s} {'eq':13s} {'quantity':{w}s} {'value':>11s} rel {'bound':>11s}"
              f" {'margin':>11s} {'rel.marg':>9s}  result\n")
    for r in rows:
        res = _result(r)
        out.write(f"  {r.kind:9s} {r.eq:13s} {r.label:{w}s} {_fmt(r.value)} {r.relation:3s}"
                  f"{_fmt(r.bound)} {_fmt(r.margin)} {_fmt(r.rel_margin, 9)}  {res}"
                  f"{'  (' + r.note + ')' if r.note else ''}\n")
    if choice["eps_q"] is not None:
        iv = choice["interval"]
        out.write(f"  eps_q = {choice['eps_q']:.6g}: the free constant of (62)-(63), chosen to "
                  f"maximize the smaller of their two relative margins; "
                  + (f"both hold for any eps_q in ({iv[0]:.6g}, {iv[1]:.6g})" if iv else
                     "no eps_q satisfies (62) and (63) together with these gains")
                  + f"; at this eps_q, (63) needs lambda_min(K_q) > {choice['K_q_needed']:.6g}\n")
    if choice["thrust_range_N"]:
        lo, hi = choice["thrust_range_N"]
        out.write(f"  guaranteed thrust range: {lo:.4g} N <= T = m u_t <= {hi:.4g} N "
                  f"(delta_mud = {choice['delta_mud']:.4g} m/s^2, u_t_bar = "
                  f"{choice['u_t_bar']:.4g} m/s^2)\n")


def _mode_line(name, s):
    shares = ", ".join(f"{g} {100 * v:.0f}%" for g, v in
                       sorted(s["participation"].items(), key=lambda kv: -kv[1]) if v >= 0.01)
    return (f"  {name}: lambda = {s['eigenvalue'][0]:.6g}{s['eigenvalue'][1]:+.6g}j, time "
            f"constant {s['time_constant']:.4g} s; states {', '.join(s['lives_in'])} "
            f"(participation: {shares}); largest gain into the tracking errors "
            f"{s['visibility']:.2g}\n")


def print_linearization(lin, out):
    eq = lin["equilibrium"]
    out.write(f"  design model: plant (3)-(6) without coupling + theta1..3, 21 states; attitude "
              f"in the {lin['attitude_parametrization']}\n")
    out.write(f"  hover equilibrium: estimates at the disturbance (theta1_hat = theta2_hat = "
              f"theta_a, theta3_hat = theta_b), attitude Q_eq = {np.round(eq['Q_eq'], 6).tolist()}, "
              f"u_t = {eq['u_t']:.6g} m/s^2; residual |x'| there {eq['rate_residual']:.1e}\n")
    sv = ", ".join(f"{x:.3g}" for x in lin["torque_block_singular_values"])
    out.write(f"  {lin['neutral_count']} zero eigenvalues (neutral, excluded below): combinations "
              f"of theta2_hat, theta3_hat that produce no torque, a continuum of equilibria "
              f"(6 - rank of d(Omega')/d(theta2_hat, theta3_hat), singular values {sv}; "
              f"||A N|| / ||A|| = {lin['null_residual']:.1e})\n")
    if "slowest_visible" in lin:
        out.write(_mode_line("slowest tracking mode (the closed loop's time constant)",
                             lin["slowest_visible"]))
    if "slowest" in lin and lin.get("slowest") != lin.get("slowest_visible"):
        out.write(_mode_line(f"slowest mode overall, a weakly identifiable estimate "
                             f"combination ({lin['weak_count']} small singular value(s) of the "
                             f"torque block; it barely moves the tracking errors)", lin["slowest"]))
    if "fastest" in lin:
        out.write(_mode_line("fastest mode", lin["fastest"]))
        out.write(f"  {'UNSTABLE: a mode grows' if lin['unstable'] else 'every non-neutral mode decays (eigenvalues in the open left half-plane)'}; "
                  f"smallest damping ratio {lin['min_damping']:.3g}\n")
    ev = [complex(*e) for e in lin["eigenvalues"]]
    out.write("  eigenvalues (non-neutral): " + ", ".join(
        f"{e.real:.4g}{e.imag:+.4g}j" if abs(e.imag) > 0 else f"{e.real:.4g}"
        for e in ev if e.imag >= 0) + " (conjugates omitted)\n")


EQUILIBRIUM_TOL = 1e-9   # |x'| at the hover point above this: not an equilibrium


def no_equilibrium(cfg):
    """Why the closed loop has no hover equilibrium (None when it has one). At hover the
    estimates must equal the disturbance, theta1_hat = theta2_hat = theta_a = F_d / m and
    theta3_hat = theta_b = eps_M F_d, with the projection (22)-(26) inactive there (eta1 = 0,
    inside the ball of radius delta): outside it alpha pushes the estimate back, so the
    estimate cannot rest at the disturbance (Assumption 2 is what excludes this)."""
    v, plant = cfg.values, cfg.plant
    F = np.asarray(plant["disturbance_force"], dtype=float)
    th_a, th_b = np.linalg.norm(F) / v["mass"], plant["eps_M"] * np.linalg.norm(F)
    for name, val, radius, ball in (("theta2_hat", th_a, v["delta_a"], "delta_a"),
                                    ("theta1_hat", th_a, v["delta_a"] + v["k_theta"],
                                     "delta_a + k_theta"),
                                    ("theta3_hat", th_b, v["delta_b"], "delta_b")):
        if val > radius:
            what = "||theta_a|| = ||F_d|| / m" if name != "theta3_hat" else \
                "||theta_b|| = eps_M ||F_d||"
            return (f"{what} = {val:.4g} > {ball} = {radius:.4g} (Assumption 2 fails): "
                    f"{name} cannot rest at the disturbance, the projection (22)-(26) is active "
                    f"there; raise [projection] {ball.split()[0]} or lower [plant] "
                    f"disturbance_force" + (" or eps_M" if name == "theta3_hat" else ""))
    return None


def linearization_summary(cfg):
    return L.analyze(cfg)


def simulate_summary(cfg, seconds, out):
    from vtolgen.verify.gains.tuning import MANOEUVRE, manoeuvre
    man = manoeuvre(cfg, duration=seconds)
    X, t = man["X"], man["t"]
    out.write(f"  standard manoeuvre (design model, RK4, dt = {man['dt']:.3g} s): start "
              f"p~ = {MANOEUVRE['p0']} m, yaw error {MANOEUVRE['yaw0_deg']} deg, at rest, "
              f"estimates zero; [plant] disturbance\n")
    marks = sorted({m for m in (0.0, 1.0, 2.0, 5.0, 10.0, 20.0, 40.0) if m <= seconds}
                   | {seconds})
    rows = []
    theta = np.concatenate([L.disturbance(cfg)[0:3], L.disturbance(cfg)[0:3],
                            L.disturbance(cfg)[3:6]])
    for tm in marks:
        i = min(int(np.searchsorted(t, tm - 1e-12)), len(t) - 1)
        q = X[i, 6:10]
        yaw_err = math.degrees(2 * math.asin(min(1.0, abs(q[3]))))
        r = {"t": float(t[i]), "p_err": float(np.linalg.norm(X[i, 0:3])),
             "v_err": float(np.linalg.norm(X[i, 3:6])), "omega": float(np.linalg.norm(X[i, 10:13])),
             "theta1_err": float(np.linalg.norm(X[i, 13:16] - theta[0:3])),
             "yaw_deg": yaw_err}
        rows.append(r)
        out.write(f"    t = {r['t']:7.2f} s  |p~| = {r['p_err']:.3e} m  |v~| = {r['v_err']:.3e}"
                  f" m/s  |Omega| = {r['omega']:.3e} rad/s  |theta_a - theta1_hat| = "
                  f"{r['theta1_err']:.3e}\n")
    out.write(f"    peaks: thrust {man['peak_thrust']:.4g} N, torque "
              f"{np.round(man['peak_torque'], 4).tolist()} N m\n")
    return {"dt": man["dt"], "marks": rows, "peak_thrust": man["peak_thrust"],
            "peak_torque": [float(x) for x in man["peak_torque"]], "finite": man["finite"]}


def toml_of(cfg):
    """A complete config TOML for cfg (values only; comments are not kept)."""
    def val(x):
        if isinstance(x, bool):
            return "true" if x else "false"
        a = np.asarray(x, dtype=float)
        if a.ndim == 0:
            return repr(float(a)) if not float(a).is_integer() else f"{float(a):.1f}"
        if a.ndim == 1:
            return "[" + ", ".join(f"{float(v):.6g}" for v in a) + "]"
        return "[" + ", ".join(val(r) for r in a) + "]"
    v, lines = cfg.values, []
    secs = {"vehicle": ["mass", "gravity", "inertia"],
            "gains": ["k1", "kv", "k_theta", "Gamma_v", "K_q", "K_w", "gamma_q", "gamma_theta1",
                      "gamma_theta2", "gamma_theta3"],
            "projection": ["delta_a", "delta_b", "eps_alpha", "delta_alpha"]}
    def value_of(k):
        x = v[k]
        if k == "eps_alpha":   # the projection margins: one number in the paper's case
            e = [float(y) for y in np.asarray(x, dtype=float).reshape(-1)]
            return val(e[0]) if len(set(e)) == 1 else "[" + ", ".join(val(y) for y in e) + "]"
        return val(x)
    for sec, keys in secs.items():
        lines.append(f"[{sec}]")
        lines += [f"{k} = {value_of(k)}" for k in keys]
        if sec == "gains" and getattr(cfg, "saturation_width", 1.0) != 1.0:
            lines.append(f"saturation_width = {val(cfg.saturation_width)}   # length-unit "
                         f"extension (derive/units.py)")
        if sec == "vehicle":
            lines += [f"{k} = {val(x)}" for k, x in (cfg.limits or {}).items()]
            if cfg.motors is not None:
                lines += ["", "[vehicle.motors]"]
                for k, x in vars(cfg.motors).items():
                    if x is None:
                        continue
                    lines.append(f'{k} = "{x}"' if isinstance(x, str) else
                                 f"{k} = {x}" if isinstance(x, int) else f"{k} = {val(x)}")
        if sec == "projection":
            lines.append(f"n = {cfg.n}")
        lines.append("")
    if cfg.runtime:
        lines.append("[runtime]")
        lines += [f"{k} = {val(x)}" for k, x in cfg.runtime.items()]
        lines.append("")
    lines.append("[bounds]")
    lines += [f"{k} = {val(x)}" for k, x in cfg.bounds.items()]
    lines += ["", "[plant]"]
    lines += [f"{k} = {val(x)}" for k, x in cfg.plant.items()]
    return "\n".join(lines) + "\n"


def loop_model(cfg, args):
    from vtolgen.verify.gains.sampled import LoopModel
    try:
        return LoopModel.from_config(cfg, rate=args.rate, motor_tau=args.motor_tau,
                                     delay=args.delay)
    except ValueError as e:
        raise OptionError(str(e)) from None


def print_sampled(an, out):
    """The sampled-loop analysis (verify/gains/sampled.py)."""
    out.write(f"  loop: {an['model']['description']}; {an.get('states', '-')} states\n")
    fa = an["fastest_allowed"]
    out.write(f"  fastest mode of the design model {an['design_fastest']:.4g} 1/s; the rate and "
              f"motors allow about {fa:.4g} 1/s\n" if fa else "")
    if an.get("warning"):
        out.write(f"  WARNING: {an['warning']}\n")
    if "lagged_continuous" in an:
        lc = an["lagged_continuous"]
        out.write(f"  continuous loop with the motor lag: "
                  f"{'stable' if lc['stable'] else 'UNSTABLE'} (largest real part "
                  f"{lc['max_real']:.4g} 1/s)\n")
    if "spectral_radius" not in an:
        return
    out.write(f"  sampled loop: {'stable' if an['stable'] else 'UNSTABLE'} (spectral radius "
              f"{an['spectral_radius']:.12g}); slowest tracking time constant "
              f"{an['slowest_time_constant']:.4g} s\n")
    if "margins" in an:
        out.write("  margins, loop broken at the actuator (one channel at a time, then all):\n")
        for ch, m in an["margins"].items():
            up = m["gain_up"]
            out.write(f"    {ch:7s} gain x{m['gain_down']:.3g} .. x{up:.3g}"
                      f"{'+' if up >= 100 else ''} ({m['gain_margin_db']:.1f} dB), phase "
                      f"{m['phase_margin_deg']:.1f} deg\n")
        ge = ">= " if an["delay_margin"] >= an["delay_margin_searched_to"] else ""
        out.write(f"    delay margin {ge}{1e3 * an['delay_margin']:.3g} ms (extra delay on every "
                  f"channel that destabilizes it)\n")


def start_report(cfg, gains, mode, lim):
    """One line on the search's start: its slowest time constant and whether it satisfies the
    limits the search keeps (a start tuned under other limits is infeasible, and the search
    leaves it: say so, with the limits it fails, before the seeds run)."""
    from vtolgen.verify.gains.tuning import evaluate
    c = evaluate(cfg, gains, mode, lim, simulate=False)
    tc = f"slowest time constant {1 / c.sigma:.4g} s" if c.sigma > 0 else "not decaying"
    if c.cond_violation == 0:
        return f"  start: {tc}, within the limits\n"
    return (f"  start: {tc}, NOT within the limits: {', '.join(c.failing)} (the search moves away "
            f"from it; a limit the start was tuned under can be given, e.g. --max-thrust N)\n")


def binding_report(bind):
    """The lines on what binds at the tuned point (tuning.binding_limits)."""
    f = f"x{1 + bind['step']:g} and /{1 + bind['step']:g}"
    if not bind["binding"]:
        s = f"  what binds (each free gain {f} from the best): no limit\n"
    else:
        s = (f"  what binds (each free gain {f} from the best; the limits a move breaks): "
             + "; ".join(f"{key} ({', '.join(moves)})" for key, moves in bind["binding"].items())
             + "\n")
    if bind["best_move"] is None:
        return s + "  no feasible move\n"
    move, gain = bind["best_move"]
    return s + f"  best feasible move: {move}, {100 * gain:+.2f} % in the objective\n"


def tune_limits(cfg, args):
    """The limits --tune keeps: the config's (tuning.Limits.default_for) with the options
    given; a bad option value is refused with the option named (OptionError)."""
    from vtolgen.verify.gains.tuning import Limits, limit_options
    lim = Limits.default_for(cfg)
    model = loop_model(cfg, args)
    lim.loop = model if model.rate is not None else None
    if lim.loop is not None and args.max_rate is None:
        lim.max_rate = None
    try:
        lim = lim.with_options(*limit_options(args))
    except ValueError as e:
        raise OptionError(str(e)) from None
    if args.max_rate is not None:
        if not args.max_rate > 0:
            raise OptionError(f"--max-rate: expected a positive number, got {args.max_rate}")
        lim.max_rate = args.max_rate
    if args.max_torque:
        try:
            lim.max_torque = tuple(float(x) for x in args.max_torque.split(","))
            assert len(lim.max_torque) == 3 and all(x > 0 for x in lim.max_torque)
            c = getattr(args, "saturation_width", None) or 1.0   # the length-unit extension
            lim.max_torque = tuple(x / c ** 2 for x in lim.max_torque)
        except (ValueError, AssertionError):
            raise OptionError(f"--max-torque: expected three positive numbers X,Y,Z, got "
                             f"{args.max_torque!r}") from None
    if args.objective == "drag-circle":
        try:
            lim.drag = tuple(float(x) for x in (args.drag or "").split(","))
            assert len(lim.drag) == 3 and all(x >= 0 and math.isfinite(x) for x in lim.drag)
        except (ValueError, AssertionError):
            raise OptionError(f"--drag: expected three numbers >= 0 DX,DY,DZ (1/s), got "
                             f"{args.drag!r}") from None
    return lim


def similar_start(cfg, mode, c=1.0):
    """--start similar: the gains of configs/default.toml (practical) or configs/theorem.toml
    (theorem) scaled to cfg's inertia (tuning.similarity_start). cfg is in the unit c it is
    tuned in (in_flight_unit), so the reference is taken to that unit too."""
    from vtolgen.verify.gains.tuning import similarity_start
    ref = config_mod.load(DEFAULT_CONFIG if mode == "practical" else
                          DEFAULT_CONFIG.parent / "theorem.toml")
    if c != 1.0:
        from vtolgen.derive.units import in_length_unit
        ref = in_length_unit(ref, c)
    return similarity_start(cfg, ref)


def run_tune(cfg, args, out):
    from vtolgen.verify.gains.tuning import (binding_limits, config_with, free_gains, gains_of,
                                             tune)
    if not args.seeds >= 1:
        raise OptionError(f"--seeds: expected a whole number >= 1, got {args.seeds}")
    lim = tune_limits(cfg, args)
    fixed = tuple(x.strip() for x in args.fixed.split(",") if x.strip()) if args.fixed else ()
    rate = f"{lim.max_rate:g} 1/s" if lim.max_rate else "none"
    out.write(f"tuning ({args.tune}) with limits: thrust {lim.max_thrust:.4g} N, torque "
              f"{[float(f'{t:.4g}') for t in lim.max_torque]} N m ({lim.source}), fastest "
              f"mode {rate}, damping >= {lim.min_damping:g}, condition margins >= "
              f"{lim.margin:g}\n")
    if lim.loop is not None:
        out.write(f"  in the model: {lim.loop.describe()}; every channel keeps gain margin "
                  f"x{lim.min_gain_margin:g} and phase margin {lim.min_phase_margin_deg:g} deg\n")
    if lim.drag is not None:
        out.write(f"  objective: the predicted circle error under the drag {list(lim.drag)} 1/s "
                  f"(decay rate kept >= {lim.min_decay:g} 1/s)\n")
    start = args.start_gains
    out.write(start_report(cfg, start or gains_of(cfg), args.tune, lim))
    best = None
    for seed in range(args.seeds):
        try:
            b, _, n = tune(cfg, args.tune, lim, seed=seed, fixed=fixed, start=start)
        except ValueError as e:
            raise OptionError(f"--tune: {e}") from None
        what = (f"predicted circle error {1 / b.sigma:.4g} m" if lim.drag is not None else
                f"slowest time constant {1 / b.sigma:.4g} s")
        out.write(f"  seed {seed}: {n} evaluations, {what}, "
                  f"{'feasible' if b.feasible else 'NOT feasible: ' + str(b.failing)}\n")
        if best is None or (b.feasible and (not best.feasible or b.sigma > best.sigma)):
            best = b
    tuned = config_with(cfg, best.gains)
    out.write("  best gains: " + ", ".join(f"{k} = {v:.4g}" for k, v in best.gains.items()) + "\n")
    out.write(f"  manoeuvre peaks: thrust {best.peak_thrust:.4g} N, torque "
              f"{np.round(best.peak_torque, 4).tolist()} N m\n")
    bind = binding_limits(cfg, best, args.tune, lim, free=free_gains(fixed))
    out.write(binding_report(bind))
    if args.write:
        c = getattr(args, "saturation_width", None) or 1.0
        if c != 1.0:   # the length-unit extension: the gains back to SI, carrying the width
            from vtolgen.derive.units import with_saturation_width
            Path(args.write).write_text(toml_of(with_saturation_width(args.config_si, tuned, c)))
        else:
            Path(args.write).write_text(toml_of(tuned))
        out.write(f"  wrote {args.write}\n")
    return tuned, {"mode": args.tune, "gains": best.gains, "feasible": best.feasible,
                   "time_constant": 1 / best.sigma, "limits": lim.__dict__,
                   "peak_thrust": best.peak_thrust, "peak_torque": best.peak_torque,
                   "binding": bind["binding"], "best_move": bind["best_move"]}


def run(args):
    out = sys.stdout
    from vtolgen import validation
    try:
        cfg = config_mod.load(args.config)
    except config_mod.ConfigError as e:
        print(f"vtolgen gains: {e}", file=sys.stderr)
        return 2
    try:
        cfg, args = in_flight_unit(cfg, args, out)
    except (validation.ValidationError, OptionError) as e:
        print(f"vtolgen gains: {e}", file=sys.stderr)
        return 2
    try:
        return analyse(cfg, args, out)
    except OptionError as e:
        print(f"vtolgen gains: {e}", file=sys.stderr)
        return 2


def in_flight_unit(cfg, args, out):
    """The config checked with the runtime's rules (ValidationError) and, with a [gains]
    saturation_width c (the length-unit extension, derive/units.py; --saturation-width
    replaces the config's), analysed and tuned where the runtime flies it, in the unit of c
    metres: the config converted (units.in_flight_unit), the options with a length too
    (--max-thrust / c, --max-torque / c^2, in tune_limits), said in a line first; --write
    converts the gains back to SI (args.config_si: the config in SI with its width). With
    `--tune --start similar` the config's own gains are not used, so the check sees the
    start's gains instead (a config whose gains were tuned for another width can be
    re-tuned; args.start_gains). Without a width: (cfg, args) unchanged but for those two."""
    from vtolgen.derive import units
    if args.max_thrust is not None:   # checked as the user gave it, before any conversion
        from vtolgen.verify.gains.tuning import check_max_thrust
        try:
            check_max_thrust(args.max_thrust)
        except ValueError as e:
            raise OptionError(str(e)) from None
    if args.saturation_width is not None:
        try:
            w = units.check_unit(args.saturation_width, "--saturation-width")
        except ValueError as e:
            raise OptionError(str(e)) from None
        cfg = dataclasses.replace(cfg, saturation_width=w)
    c = units.flight_unit(cfg)
    start = None
    if args.tune and args.start == "similar":
        from vtolgen.verify.gains.tuning import config_with
        cu = units.in_flight_unit(cfg)
        start = similar_start(cu, args.tune, c)
        cu = config_with(cu, start)
        cfg = units.with_saturation_width(cfg, cu, c) if c != 1.0 else cu
    from vtolgen import validation
    validation.check_config(cfg, "double")   # the runtime's rules, in the unit c
    args = argparse.Namespace(**vars(args))
    args.saturation_width = c
    args.config_si = cfg
    args.start_gains = start   # --start similar: the search's start (run_tune), else None
    if c == 1.0:
        return cfg, args
    out.write(f"length-unit extension: gains.saturation_width = {c:g} m, so everything below "
              f"is in the unit of {c:g} m the runtime flies the paper's law in (lengths, "
              f"velocities, accelerations and thrust / {c:g}, torques and inertia / {c:g}^2; "
              f"gains, rates, time constants and margins unchanged)\n\n")
    if args.max_thrust is not None:
        args.max_thrust = args.max_thrust / c
    return units.in_flight_unit(cfg), args


def analyse(cfg, args, out):
    """Everything `vtolgen gains` prints for a config loaded and validated by in_flight_unit
    (which checked --max-thrust as given; OptionError for another bad option value)."""
    report = {"config": str(args.config)}
    if args.tune:
        cfg, report["tuning"] = run_tune(cfg, args, out)
        out.write("\nthe tuned config:\n")
    rows, choice = G.evaluate(cfg, max_thrust=args.max_thrust)
    ok = G.verdict(rows)
    label = f"{args.config}, gains tuned ({args.tune})" if args.tune else args.config
    out.write(f"vtolgen gains: {label}\n\nTheorem 1's sufficient conditions (Section V):\n")
    print_table(rows, choice, out)
    bad = G.failing(rows)
    out.write("  verdict: " + ("every hypothesis of Theorem 1 holds: its guarantee applies" if ok else
              f"not met: {', '.join(f'{r.eq} {r.label} {r.relation} {_fmt(r.bound, 0).strip()}' for r in rows if r.key in bad)}; Theorem 1's guarantee does not apply to these gains "
              f"(its conditions are sufficient, not necessary: the loop may still converge, "
              f"see the linearization)") + "\n")
    why = no_equilibrium(cfg)
    lin = None if why else linearization_summary(cfg)
    if lin is not None and not lin["equilibrium"]["rate_residual"] <= EQUILIBRIUM_TOL:
        why = (f"the state derivative at the computed hover point is "
               f"{lin['equilibrium']['rate_residual']:.3g}, not 0")
        lin = None
    out.write("\nLinearization at hover:\n")
    if lin is None:
        out.write(f"  not computed: there is no hover equilibrium to linearize at: {why}\n")
        report["linearization_skipped"] = why
    else:
        print_linearization(lin, out)
    report.update(conditions=[dict(r.as_dict(), result=_result(r)) for r in rows],
                  eps_q=choice, verdict=ok, failing=bad, linearization=lin)
    if args.check_linearization and lin is not None:
        chk = L.check_against_simulation(cfg)
        out.write("\nLinear prediction against the nonlinear design model (RK4, dt = "
                  f"{chk['dt']:.3g} s, {chk['horizon']:.4g} s):\n")
        for r in chk["runs"]:
            out.write(f"  perturbation x{r['amplitude']:g}: max |y_nl - y_lin| / max |y_lin| = "
                      f"{r['rel_error']:.3e} (|Q| drift {r['quat_norm_drift']:.1e})\n")
        out.write(f"  error ratio when the perturbation halves: {chk['error_ratio']} "
                  f"(0.5 expected: the first neglected term is quadratic)\n")
        out.write(f"  slowest mode's decay rate: measured {chk['measured_decay_rate']:.6g} 1/s, "
                  f"predicted {chk['predicted_decay_rate']:.6g} 1/s\n")
        report["linearization_check"] = chk
    if args.simulate:
        out.write("\nSimulation:\n")
        report["simulation"] = simulate_summary(cfg, args.simulate, out)
    model = loop_model(cfg, args)
    if (model.rate is not None or model.motor_tau > 0) and lin is None:
        out.write("\nThe loop as it flies (motor lag, sampling, delay): not computed: no hover "
                  "equilibrium (above)\n")
    elif model.rate is not None or model.motor_tau > 0:
        from vtolgen.verify.gains.sampled import analyze as sampled_analyze
        out.write("\nThe loop as it flies (motor lag, sampling, delay; verify/gains/sampled.py):\n")
        an = sampled_analyze(cfg, model)
        print_sampled(an, out)
        if args.drag:
            from vtolgen.verify.gains.sampled import circle_drag_error, open_loop_blocks
            try:
                D = [float(x) for x in args.drag.split(",")]
                assert len(D) == 3 and all(x >= 0 for x in D)
            except (ValueError, AssertionError):
                raise OptionError(f"--drag: expected three numbers >= 0, got {args.drag!r}") from None
            e = circle_drag_error(open_loop_blocks(cfg), D, model.motor_tau)
            out.write(f"  1 m circle at 0.2 Hz under the drag {D} 1/s (not known to the "
                      f"controller): predicted error amplitude {e:.4g} m\n")
            an["circle_drag_error"] = e
        report["sampled"] = an
    if args.json:
        Path(args.json).write_text(json.dumps(_finite(report), indent=1, allow_nan=False,
                                              default=_json_default) + "\n")
    return 1 if args.strict and not ok else 0


def _finite(o):
    """JSON has no NaN or infinity: they become null."""
    if isinstance(o, dict):
        return {k: _finite(v) for k, v in o.items()}
    if isinstance(o, (list, tuple)):
        return [_finite(v) for v in o]
    if isinstance(o, (float, np.floating)) and not math.isfinite(o):
        return None
    if isinstance(o, np.ndarray):
        return _finite(o.tolist())
    return o


def _json_default(o):
    if isinstance(o, (np.floating, np.integer)):
        return o.item()
    if isinstance(o, np.ndarray):
        return o.tolist()
    if isinstance(o, tuple):
        return list(o)
    if dataclasses.is_dataclass(o) and not isinstance(o, type):
        return dataclasses.asdict(o)   # the tuner's loop model in its limits
    raise TypeError(type(o))
