"""`vtolgen sim`: run one closed-loop scenario (or all of them, for `make sim`).

  vtolgen sim --list
  vtolgen sim SCENARIO [--controller NAME[,NAME...]] [--config FILE] [--gains config|theorem]
                       [--mode zoh|continuous] [--rate HZ] [--duration S] [--generated DIR]
                       [--plot out.png] [--json out.json]
  vtolgen sim --all [--out DIR] [--config FILE] [--quick] [--update-docs]

A single run prints the comparison metrics and, for the adaptive controller, the Theorem 1
verdicts (verify/closed_loop/scenarios.py). --json writes them with the time series downsampled to 50 Hz.
Several controllers (`--controller adaptive,lee,pid`) run the same scenario one after the
other and are overlaid in one plot. A progress bar is drawn on stderr when it is a terminal.
Exit status: 0, or 2 on bad input (an unknown scenario or controller, a config the runtime
refuses, generated code that cannot run the config, a reference outside Assumption 1), or 1
if the run diverged.
"""
import json
import sys

from vtolgen.paths import DEFAULT_CONFIG, GENERATED, ROOT

from vtolgen.verify.closed_loop import scenarios as S
from vtolgen.verify.closed_loop import sim

DEFAULT_OUT = ROOT / "out" / "sim"
EPILOG = """\
controllers:
  adaptive         the C runtime (runtime/ + generated/) in the loop, as a flight stack runs it
  adaptive-c       the generated C with the runtime's adaptation (explicit Euler + clip) in Python
  adaptive-casadi  the CasADi Function (any projection.n; no generated code needed)
  lee              peer: the geometric SE(3) controller of Lee, Leok and McClamroch (2010)
  pid              peer: a cascaded PID as flight stacks ship
examples:
  vtolgen sim --list
  vtolgen sim circle-wind --controller adaptive,lee,pid --plot circle.png
  vtolgen sim hover-wind --config my.toml --generated build/gen-my   (after
      `vtolgen generate --config my.toml --out build/gen-my`)
  vtolgen sim --all --quick --out out/sim      (every scenario, a smoke run)
exit status: 0 done; 1 a run diverged; 2 bad input (named on stderr)."""


def add_arguments(p):
    p.epilog = EPILOG
    p.add_argument("scenario", nargs="?", help="scenario name (`vtolgen sim --list` lists them)")
    p.add_argument("--list", action="store_true", help="list the scenarios and exit")
    p.add_argument("--all", action="store_true",
                   help="every scenario x controller x gain set: tables, JSON and plots in "
                        "--out (what `make sim` runs; about 10 minutes)")
    p.add_argument("--controller", default="adaptive", metavar="NAME[,NAME...]",
                   help=f"one controller, or several separated by commas to overlay them in one "
                        f"plot ({', '.join(sim.CONTROLLERS)}; default: adaptive)")
    p.add_argument("--config", default=str(DEFAULT_CONFIG), metavar="FILE",
                   help="vehicle, gains, projection and [plant] disturbance, TOML (default: "
                        "configs/default.toml)")
    p.add_argument("--gains", default="config", choices=list(S.GAIN_SETS),
                   help="config: the config's own gains (default); theorem: the gains of "
                        "configs/theorem.toml, which satisfy every condition of Theorem 1")
    p.add_argument("--mode", default="zoh", choices=["zoh", "continuous"],
                   help="zoh: the controller runs at --rate with zero-order hold, as on a "
                        "flight computer (default); continuous: evaluated inside the integrator, "
                        "the setting of the proof (adaptive-c, adaptive-casadi, lee, pid)")
    p.add_argument("--rate", type=float, default=500.0, metavar="HZ",
                   help="controller rate (zoh) or integrator rate (continuous), Hz (default 500)")
    p.add_argument("--duration", type=float, default=None, metavar="S",
                   help="simulated time in seconds (default: the scenario's, see --list)")
    p.add_argument("--generated", metavar="DIR", default=None,
                   help="the generated C the adaptive and adaptive-c controllers run: a folder "
                        "written by `vtolgen generate --config FILE --out DIR` (default: the "
                        "committed generated/)")
    p.add_argument("--plot", metavar="PNG", help="write a figure of the run(s)")
    p.add_argument("--json", metavar="FILE",
                   help="write the metrics, the Theorem 1 verdicts and the time series (50 Hz)")
    p.add_argument("--out", default=None, metavar="DIR",
                   help="with --all only: the output folder (default: out/sim)")
    p.add_argument("--quick", action="store_true",
                   help="with --all only: every duration divided by 8 (a smoke run of the "
                        "pipeline, about a minute; the numbers are not the documented ones)")
    p.add_argument("--update-docs", action="store_true",
                   help="with --all only: REWRITE the results block of docs/simulation.md and "
                        "copy two plots to docs/img/ (what `make sim-docs` does; commit them)")
    p.add_argument("--no-progress", action="store_true", help="no progress bar on stderr")


C_CONTROLLERS = ("adaptive", "adaptive-c")   # the controllers that run the generated C


def controllers_of(args):
    return [c.strip() for c in (args.controller or "").split(",") if c.strip()]


def list_scenarios(out=None):
    out = out or sys.stdout
    w = max(map(len, S.SCENARIOS))
    for name, scn in S.SCENARIOS.items():
        out.write(f"{name:<{w}}  {scn.duration:4.0f} s  {scn.summary}\n")


def _print_summary(summary, out=None):
    out = out or sys.stdout
    m = summary["metrics"]
    t1 = m["time_to_1cm_s"]
    out.write(f"{summary['controller']} ({summary['mode']}, {summary['rate_Hz']:.0f} Hz, "
              f"{summary['duration_s']:.1f} s simulated in {summary['wall_time_s']:.2f} s)\n")
    out.write(f"  position error: RMS {m['rms_error_m']:.4g} m, final {m['final_error_m']:.3g} m, "
              f"time to 1 cm {'%.2f s' % t1 if t1 is not None else 'not reached'}\n")
    out.write(f"  thrust: peak {m['peak_thrust_N']:.4g} N, RMS (T - mg) {m['rms_thrust_dev_N']:.3g} N; "
              f"torque: peak {m['peak_torque_Nm']:.3g} N m, RMS {m['rms_torque_Nm']:.3g} N m\n")
    if m["thrust_clipped_samples"]:
        out.write(f"  thrust floor T >= 0 active at {m['thrust_clipped_samples']} samples\n")
    if m.get("saturated_samples"):
        out.write(f"  actuator limits (extension) active at {m['saturated_samples']} samples\n")
    t = summary.get("theorem1")
    if t:
        yn = lambda b: "yes" if b else "NO"
        out.write("  Theorem 1:\n")
        out.write(f"    p~ -> 0 (below 1 cm to the end): {yn(t['p_converged'])}\n")
        out.write("    ||theta_i_hat|| < delta_i + eps_alpha_i: " + yn(t["est_inside_bound"]) + " (max "
                  + ", ".join(f"{a:.3g} < {b:.3g}" for a, b in zip(t["max_est_norm"], t["est_bound"])) + ")\n")
        rel = t["theta1_rel_error"]
        out.write(f"    theta1_hat -> theta_a: {yn(t['theta1_converged'])} (final error "
                  f"{t['theta1_final_error']:.3g} m/s^2" + (f", {100 * rel:.2g} % of ||theta_a||)\n" if rel is not None else ")\n"))


def run(args):
    from vtolgen.derive import config as config_mod
    from vtolgen.verify.closed_loop.trajectories import TrajectoryError
    if args.list:
        list_scenarios()
        return 0
    from vtolgen import validation
    generated = getattr(args, "generated", None)
    try:
        cfg = config_mod.load(args.config)
        validation.check_config(cfg, "double")
        if args.all or any(c in C_CONTROLLERS for c in controllers_of(args)):
            validation.check_generated(cfg, generated or GENERATED, "vtolgen sim")
    except (config_mod.ConfigError, validation.ValidationError,
            validation.GenerationMismatch) as e:
        print(f"vtolgen sim: {e}", file=sys.stderr)
        return 2
    if args.all:
        if generated:
            print("vtolgen sim: --generated applies to a single SCENARIO run (--all runs the "
                  "committed generated/)", file=sys.stderr)
            return 2
        from vtolgen.verify.closed_loop import report as sim_report
        sim_report.run_all(cfg, args.out or DEFAULT_OUT, rate=args.rate, quick=args.quick,
                           progress=not args.no_progress)
        if args.update_docs:
            for p in sim_report.update_docs(args.out or DEFAULT_OUT):
                print(f"updated {p}")
        return 0
    for flag, given in (("--out", args.out is not None), ("--quick", args.quick),
                        ("--update-docs", args.update_docs)):
        if given:
            print(f"vtolgen sim: {flag} applies to --all only (a single run writes --plot and "
                  f"--json)", file=sys.stderr)
            return 2
    if not args.scenario:
        print("vtolgen sim: give a SCENARIO (or --list, --all)", file=sys.stderr)
        return 2
    names = controllers_of(args)
    unknown = [n for n in names if n not in sim.CONTROLLERS]
    if not names or unknown or len(set(names)) != len(names):
        print(f"vtolgen sim: --controller: expected distinct names among "
              f"{', '.join(sim.CONTROLLERS)} separated by commas, got {args.controller!r}",
              file=sys.stderr)
        return 2
    runs = {}
    try:
        scn = S.get(args.scenario)
        c = S.config_for(cfg, args.gains)
        validation.check_config(c, "double", where=f"{cfg.path} with --gains {args.gains}")
        for name in names:
            runs[name] = S.run(scn, c, name, args.mode, args.rate, args.duration,
                               progress=not args.no_progress, generated=generated)
    except KeyError as e:
        print(f"vtolgen sim: {e.args[0]}", file=sys.stderr)
        return 2
    except (TrajectoryError, ValueError) as e:
        print(f"vtolgen sim: {e}", file=sys.stderr)
        return 2
    except sim.SimulationError as e:
        print(f"vtolgen sim: the run diverged: {e}", file=sys.stderr)
        return 1
    from vtolgen.verify.closed_loop import report as sim_report
    print(f"{scn.name}: {scn.summary} (gains: {args.gains}, config {cfg.path})")
    docs = {}
    for name, res in runs.items():
        summary = sim_report.run_summary(res, c)
        _print_summary(summary)
        docs[name] = {**summary, "series": sim_report.series(res)}
    if args.plot:
        sim_report.plot_runs(runs, sim_report.figure_title(scn, names, args.gains), args.plot)
        print(f"wrote {args.plot}")
    if args.json:
        head = {"scenario": scn.name, "summary": scn.summary, "gains": args.gains,
                "config": str(cfg.path)}
        doc = {**head, **docs[names[0]]} if len(names) == 1 else {**head, "runs": docs}
        with open(args.json, "w") as f:
            json.dump(sim_report._round(doc, 8), f, default=sim_report._json_default)
            f.write("\n")
        print(f"wrote {args.json}")
    return 0
