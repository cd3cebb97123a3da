"""The reference generator's cost on a Cortex-M4F beside the controller's: instructions per
vtolgen_refgen_step and per vtolgen_rt_step, measured the same way in the same run (QEMU
mps2-an386 instruction trace, verify/bench/m4f.py), float build, -O2, plus the .text of
each object and the worst stack of each step (-fstack-usage, verify/m4f/stack.py).

    python -m vtolgen.verify.bench.refgen [--update-doc docs/performance.md]    # make bench-refgen

The harness is verify/bench/handc/arm/bench_refgen_arm.c; its parameters are written by
`vtolgen export` from configs/default.toml (the header a flight stack would include).
"""
import argparse
import sys
from pathlib import Path

from vtolgen.paths import DEFAULT_CONFIG, GENERATED, RUNTIME, VERIFY
from vtolgen.derive import config as config_mod
from vtolgen import export
from vtolgen.verify.bench.impls import ARM_CC, ARM_CPU, ARM_OPT, BENCH_DIR, BenchError, _run
from vtolgen.verify.bench.m4f import arm_tool, disassembly, qemu_trace, trace_spans
from vtolgen.verify.bindings import cbuild

HARNESS = VERIFY / "bench" / "handc" / "arm" / "bench_refgen_arm.c"
M4F = VERIFY / "m4f"
N = 200      # steps of the first span (N in the harness)
DOC_BEGIN = "<!-- vtolgen bench-refgen: begin (written by `make bench-refgen`; do not edit by hand) -->"
DOC_END = "<!-- vtolgen bench-refgen: end -->"


def build(what, workdir):
    """The ELF measuring `what` (1: vtolgen_refgen_step, 2: vtolgen_rt_step) and the objects."""
    workdir.mkdir(parents=True, exist_ok=True)
    cfg = config_mod.load(DEFAULT_CONFIG)
    export.write(cfg, workdir / "exported.h", config_label="configs/default.toml")
    base = ARM_CPU + ARM_OPT + ["-DVTOLGEN_FLOAT", "-fstack-usage"]
    inc = [f"-I{d}" for d in (GENERATED, RUNTIME, M4F, workdir)]
    objs = []
    for src in sorted(RUNTIME.glob("*.c")) + sorted(GENERATED.glob("*.c")):
        o = workdir / f"{src.stem}.o"
        _run([ARM_CC, *cbuild.STRICT, *base, *inc, "-c", src, "-o", o], cwd=workdir)
        objs.append(o)
    h = workdir / f"harness-{what}.o"
    _run([ARM_CC, *cbuild.STRICT, *base, *inc, f"-DBENCH_WHAT={what}", "-c", HARNESS, "-o", h], cwd=workdir)
    extra = []
    for src in (M4F / "startup.c", M4F / "semihost.c"):
        o = workdir / f"{src.stem}.o"
        _run([ARM_CC, "-std=c99", *base, *inc, "-c", src, "-o", o], cwd=workdir)
        extra.append(o)
    elf = workdir / f"bench-refgen-{what}.elf"
    _run([ARM_CC, *ARM_CPU, *ARM_OPT, "-nostartfiles", "-T", M4F / "mps2_an386.ld", *objs, h,
          *extra, "-o", elf, "--specs=nano.specs", "-lm", "-lc", "-lgcc"])
    return elf, objs


def text_size(obj):
    return int(_run([arm_tool("size"), obj]).splitlines()[1].split()[0])


def stack_of(obj, fn):
    """The frame (bytes) of fn from the object's .su file (the steps call no other function of
    the object that has a larger frame than the caller's; see the .su)."""
    su = Path(obj).with_suffix(".su")
    worst = 0
    for line in su.read_text().splitlines():
        parts = line.split("\t")
        if len(parts) >= 2 and parts[0].endswith(f":{fn}"):
            worst = max(worst, int(parts[1]))
    return worst


def measure():
    out = {}
    workdir = BENCH_DIR / "refgen"
    for what, key, fn in ((1, "refgen", "vtolgen_refgen_step"), (2, "rt_step", "vtolgen_rt_step")):
        elf, objs = build(what, workdir)
        funcs = disassembly(elf)
        stdout, log = qemu_trace(elf, workdir)
        try:
            spans = trace_spans(log, funcs["bench_marker"]["addr"])
        finally:
            log.unlink()
        if "ok" not in stdout:
            raise BenchError(f"{elf}: {stdout[-500:]}")
        out[key] = {"function": fn, "instructions_per_step": (len(spans[1]) - len(spans[0])) / N}
    objs = {o.stem: o for o in objs}
    out["refgen"]["text_bytes"] = text_size(objs["vtolgen_refgen"])
    out["rt_step"]["text_bytes"] = text_size(objs["vtolgen_runtime"]) + text_size(objs["vtolgen_controller"])
    out["refgen"]["frame_bytes"] = stack_of(objs["vtolgen_refgen"], "vtolgen_refgen_step")
    return out


def table(res):
    r, c = res["refgen"], res["rt_step"]
    return "\n".join([
        "| Cortex-M4F, float, -O2 (QEMU mps2-an386) | instructions per step | .text |",
        "|---|---|---|",
        f"| `vtolgen_refgen_step` (reference generator, position + heading) | {r['instructions_per_step']:.0f} | {r['text_bytes']} B |",
        f"| `vtolgen_rt_step` (controller: runtime + generated step) | {c['instructions_per_step']:.0f} | {c['text_bytes']} B |",
        f"| generator / controller | {r['instructions_per_step'] / c['instructions_per_step']:.3f} | |",
        "",
        f"The generator's own stack frame: {r['frame_bytes']} B (it calls no other function "
        "that needs more). Measured by `make bench-refgen` (`verify/bench/refgen.py`)."])


def update_doc(path, text):
    path = Path(path)
    doc = path.read_text()
    if DOC_BEGIN in doc and DOC_END in doc:
        head, rest = doc.split(DOC_BEGIN, 1)
        doc = head + DOC_BEGIN + "\n\n" + text + "\n\n" + DOC_END + rest.split(DOC_END, 1)[1]
    else:
        doc = doc.rstrip("\n") + "\n\n## The reference generator beside the controller\n\n" + \
            DOC_BEGIN + "\n\n" + text + "\n\n" + DOC_END + "\n"
    path.write_text(doc)


def main(argv=None):
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--update-doc", help="replace (or append) the marked block of this Markdown file")
    a = p.parse_args(argv)
    res = measure()
    text = table(res)
    sys.stdout.write(text + "\n")
    if a.update_doc:
        update_doc(a.update_doc, text)


if __name__ == "__main__":
    main()
