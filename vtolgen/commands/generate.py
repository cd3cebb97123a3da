"""`vtolgen generate [--config FILE] [--out DIR] [--diagonal] [--check]`: write (or check)
generated/."""
import difflib
import sys
from pathlib import Path

from vtolgen.paths import DEFAULT_CONFIG, GENERATED

from vtolgen.derive import config as config_mod
from vtolgen.derive import generate


def add_arguments(p):
    p.epilog = ("the generated code depends on the config only through projection.n and "
                "whether it sets\nvehicle.drag (the drag extension; gains, vehicle and projection "
                "constants, D included,\nare runtime inputs). Use --out DIR for another n or a "
                "drag build (never the committed\ngenerated/), then pass --generated DIR to "
                "`vtolgen eval`, `vtolgen sim` or `vtolgen bench`.\n"
                "--diagonal (with --out DIR) specialises the step for diagonal vehicle.inertia, "
                "gains.Gamma_v,\ngains.K_q and gains.K_w (their diagonal entries stay runtime "
                "inputs): fewer operations;\nthe runtime built from it refuses a config with an "
                "off-diagonal entry that is not zero.\n"
                "exit status: 0 written (or up to date with --check); 1 --check found a "
                "difference;\n2 a bad config.")
    p.add_argument("--config", default=str(DEFAULT_CONFIG), metavar="FILE",
                   help="config whose projection.n is generated (default: configs/default.toml)")
    p.add_argument("--out", default=str(GENERATED), metavar="DIR",
                   help="output folder (default: the committed generated/)")
    p.add_argument("--diagonal", action="store_true",
                   help="the step for diagonal inertia, Gamma_v, K_q, K_w (structural zeros; "
                        "needs --out DIR and a config whose four matrices are diagonal)")
    p.add_argument("--check", action="store_true",
                   help="write nothing; exit 1 with a diff if the folder differs from a fresh generation")


def diff_against(outdir, files):
    """Unified diffs between the files in outdir and a fresh generation ('' when equal)."""
    outdir = Path(outdir)
    chunks = []
    present = {p.name for p in outdir.glob("*") if p.is_file()} if outdir.is_dir() else set()
    for name in sorted(set(files) | present):
        old = (outdir / name).read_text() if name in present else ""
        new = files.get(name, "")
        if old != new:
            chunks.append("".join(difflib.unified_diff(
                old.splitlines(True), new.splitlines(True),
                f"committed/{name}", f"fresh/{name}", n=2)) or f"{name} differs\n")
    return "".join(chunks)


def run(args):
    from vtolgen import validation
    try:
        cfg = config_mod.load(args.config)
        validation.check_projection_n(cfg.n, f"{cfg.path}: projection.n")
        drag = cfg.drag is not None   # the drag extension (structural)
        if drag:
            validation.check_drag(cfg.drag, where=f"{cfg.path}: vehicle.drag")
        diagonal = bool(getattr(args, "diagonal", False))
        if diagonal:
            validation.check_diagonal(cfg)
    except (config_mod.ConfigError, validation.ValidationError) as e:
        print(f"vtolgen generate: {e}", file=sys.stderr)
        return 2
    if drag and Path(args.out).resolve() == Path(GENERATED).resolve():
        print(f"vtolgen generate: {cfg.path} sets vehicle.drag (the drag extension, structural); "
              f"the committed generated/ is the build without it: pass --out DIR, then "
              f"--generated DIR to the commands that run the C", file=sys.stderr)
        return 2
    if diagonal and Path(args.out).resolve() == Path(GENERATED).resolve():
        print("vtolgen generate: --diagonal specialises the step for diagonal matrices; the "
              "committed generated/ is the general build: pass --out DIR, then --generated DIR "
              "to the commands that run the C", file=sys.stderr)
        return 2
    if args.check:
        d = diff_against(args.out, generate.render(cfg.n, drag=drag, diagonal=diagonal))
        if d:
            sys.stdout.write(d[:20000])
            print(f"\n{args.out} differs from a fresh generation: run `vtolgen generate --config "
                  f"{args.config} --out {args.out}` (for the committed generated/: `make generate`)",
                  file=sys.stderr)
            return 1
        print(f"{args.out} is up to date")
        return 0
    files = generate.write(args.out, cfg.n, drag=drag, diagonal=diagonal)
    print(f"wrote {len(files)} files to {args.out} (projection n = {cfg.n}"
          + (", drag extension" if drag else "") + (", diagonal matrices" if diagonal else "")
          + ")")
    return 0
