"""Structural variants of the generation, measured beside it in the same bench run: what the
instruction and cycle targets the generated controller misses would need.

  paper_chain  the paper's chain as printed, without the heading extension
               (derive/generate.py render(n, heading=False)): what the extension costs
  diagonal     `vtolgen generate --diagonal` (diagonal I_b, Gamma_v, K_q, K_w as structural
               zeros): what the general matrices cost; measured only for a config whose
               matrices are diagonal (the outputs must be the same controller's)
  headings     the generated controller itself at the bench's cases with a heading drawn
               (psi anywhere, psi' and psi'' of a turning vehicle): the bench's own cases have
               psi = 0, where sin and cos of psi/2 take libm's shortest path

Each is rendered into build/bench/variants/NAME, built with the bench's flags against the
bench's cases, and its controller measured as the generated one is (x86 under callgrind,
Thumb and the cycle lower bound on QEMU, net of the empty harness). Its double outputs at the
cases are checked against the generated controller's (the bench's states have psi = 0, where
the paper's chain and the heading extension give the same numbers).
"""
import numpy as np

from vtolgen.derive.generate import render
from vtolgen.validation import off_diagonal
from vtolgen.verify.bench.host import dump_outputs, host_callgrind
from vtolgen.verify.bench.impls import (BENCH_DIR, IMPLS, BenchError, Builder, generated_dir,
                                        use_generated, _write_if_changed)
from vtolgen.verify.bench.m4f import arm_measure

VARIANTS = {   # name: (label, render() arguments or None for the measured generation, headings)
    "paper_chain": ("the paper's chain without the heading extension", {"heading": False}, False),
    "diagonal": ("the diagonal generation (`vtolgen generate --diagonal`)", {"diagonal": True}, False),
    "headings": ("the generated controller at cases with a heading (psi != 0)", None, True),
}


def measure_variants(cfg, settings, reference_outputs, log=lambda msg: None):
    """{name: {label, x86, thumb, cycles}} (controller, net of the harness) of each variant
    that applies to cfg; reference_outputs: the generated double controller's outputs at the
    bench cases (the variants with the bench's cases must reproduce them; the heading cases
    are checked against the generated double library)."""
    from vtolgen.verify.bench.accuracy import step_library
    out, saved = {}, generated_dir()
    for name, (label, kw, headings) in VARIANTS.items():
        if name == "diagonal" and off_diagonal(cfg) is not None:
            out[name] = {"label": label, "skipped": "the config's matrices are not diagonal"}
            continue
        log(f"bench: variant {name}: measuring")
        if kw is not None:
            folder = BENCH_DIR / "variants" / name
            for fname, text in render(cfg.n, **kw).items():
                _write_if_changed(folder / fname, text)
            use_generated(folder)
        try:
            b = Builder(cfg, settings, runtime=False, headings=headings)
            gen, null = IMPLS["generated"], IMPLS["null"]
            bins = {"generated/controller/double": b.host_binary(gen, "controller", "double"),
                    "null/controller/double": b.host_binary(null, "controller", "double")}
            got = dump_outputs(bins["generated/controller/double"])
            want = reference_outputs
            if headings:
                lib = step_library(cfg, "generated", "double").params(cfg)
                want = np.array([lib.step(*c) for c in b.cases])
            diff = float(np.max(np.abs(got - want) / np.maximum(1.0, np.abs(want))))
            if diff > 1e-12:
                raise BenchError(f"variant {name}: its controller differs from the generated one "
                                 f"by {diff:.2e} at its cases")
            cg = host_callgrind(bins, settings)
            b.arm_image(gen, "controller")
            b.arm_image(null, "controller")
            m, z = arm_measure(b, gen, "controller"), arm_measure(b, null, "controller")
        finally:
            use_generated(saved)
        out[name] = {"label": label,
                     "x86": cg["generated/controller/double"] - cg["null/controller/double"],
                     "thumb": m["instructions_per_step"] - z["instructions_per_step"],
                     "cycles": m["cycles_lower_bound"] - z["cycles_lower_bound"],
                     "lib_calls": m["dynamic"]["lib_calls"],
                     "lib_instructions": m["dynamic"]["lib_instructions"],
                     "vs_generated": diff}
    return out
