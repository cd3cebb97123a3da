"""`vtolgen bench [--json FILE] [--quick] [--plot PNG] [--markdown FILE] [--update-doc MD]`: speed, size and
accuracy of the generated controller against its peers, in one run (verify/bench/run.py;
docs/performance.md). Prints the tables; exits 1 if a measurement cannot be made."""
import sys
from pathlib import Path

from vtolgen.paths import DEFAULT_CONFIG
from vtolgen.derive import config as config_mod

from vtolgen.verify.bench import impls, report
from vtolgen.verify.bench.run import run_bench


def add_arguments(p):
    p.epilog = ("exit status: 0 done; 1 a measurement cannot be made (a tool missing, a build "
                "failing);\n2 a config the runtime refuses, or generated code that cannot run "
                "it.")
    p.add_argument("--config", default=str(DEFAULT_CONFIG), metavar="FILE",
                   help="config of the gains and the states (default: configs/default.toml)")
    p.add_argument("--generated", metavar="DIR", default=None,
                   help="the generated C to measure: a folder written by `vtolgen generate "
                        "--config FILE --out DIR` (default: the committed generated/)")
    p.add_argument("--json", metavar="FILE", help="write every number measured, as JSON")
    p.add_argument("--quick", action="store_true",
                   help="few cases and repetitions (a smoke run for `make test`, ~30 s); "
                        "the instruction counts are exact for its cases, the timings noisy")
    p.add_argument("--plot", metavar="PNG", help="write the instructions-per-step plot")
    p.add_argument("--markdown", metavar="FILE", help="write the tables as Markdown")
    p.add_argument("--update-doc", metavar="MD",
                   help="replace the marked block of this Markdown file (docs/performance.md) "
                        "with the tables")


def run(args):
    from vtolgen import validation
    from vtolgen.paths import GENERATED
    try:
        cfg = config_mod.load(args.config)
        validation.check_config(cfg, "double")
        validation.check_config(cfg, "float")
        if cfg.drag is not None:
            raise validation.GenerationMismatch(
                f"{cfg.path}: vehicle.drag is set (the drag extension): the bench's peers (hand "
                f"C, SymForce, the transcription) implement the paper's law, so a drag build is "
                f"not benchmarked; remove vehicle.drag to measure the paper's controller")
        validation.check_generated(cfg, getattr(args, "generated", None) or GENERATED,
                                   "vtolgen bench")
    except (config_mod.ConfigError, validation.ValidationError,
            validation.GenerationMismatch) as e:
        print(f"vtolgen bench: {e}", file=sys.stderr)
        return 2
    if getattr(args, "generated", None):
        impls.use_generated(args.generated)
    settings = impls.QUICK if args.quick else impls.FULL
    try:
        res = run_bench(cfg, settings)
    except impls.BenchError as e:
        print(f"vtolgen bench: {e}", file=sys.stderr)
        return 1
    text = report.summary_text(res)
    print(text)
    if args.json:
        Path(args.json).parent.mkdir(parents=True, exist_ok=True)
        Path(args.json).write_text(report.to_json(res) + "\n")
    if args.markdown:
        Path(args.markdown).write_text(text + "\n")
    if args.plot:
        report.plot(res, args.plot)
    if args.update_doc:
        try:
            report.update_doc(args.update_doc, res)
        except impls.BenchError as e:
            print(f"vtolgen bench: {e}", file=sys.stderr)
            return 1
    print(f"bench: {res['seconds']:.0f} s", file=sys.stderr)
    return 0
