"""The bench's report: markdown tables, the plot, the block of docs/performance.md, JSON."""
import json
from pathlib import Path

import numpy as np


from vtolgen.verify.bench.impls import BenchError, IMPLS, OUT, QUOTED_PLAIN_THUMB, QUOTED_PLAIN_X86, TARGET_THUMB, TARGET_X86

# --- report --------------------------------------------------------------------------------

def _f(x, fmt="{:.0f}"):
    return "—" if x is None else fmt.format(x)


def table_markdown(res):
    """The table of docs/performance.md."""
    cg, arm, ns, acc = res["callgrind"], res["arm"], res["host_ns"], res["accuracy"]
    lines = ["| implementation | step | host ns/step double | host ns/step float "
             "| x86 instr/step | Thumb instr/step | M4F .text B | M4F stack B "
             "| vdiv / vsqrt / lib calls per step | float err |",
             "|---|---|---:|---:|---:|---:|---:|---:|---|---:|"]
    for impl in IMPLS.values():
        if impl.key == "null":
            continue
        for target in impl.targets:
            k = f"{impl.key}/{target}"

            def t(p):
                s = ns[f"{k}/{p}"]
                return f"{s['median']:.0f} ({s['p25']:.0f}–{s['p75']:.0f})"
            a = arm[k]
            dyn = a["dynamic"]
            calls = sum(dyn["lib_calls"].values())
            err = acc.get(impl.key, {}).get("float_worst") if target == "controller" else None
            lines.append(
                f"| {impl.label} | {'controller' if target == 'controller' else 'runtime step'} "
                f"| {t('double')} | {t('float')} | {cg[k + '/double']['net']:.0f} "
                f"| {a['net']:.0f} | {a['text_total']} | {a['stack_bytes']} "
                f"| {dyn['vdiv']:.1f} / {dyn['vsqrt']:.1f} / {calls:.1f} | {_f(err, '{:.1e}')} |")
    return "\n".join(lines)


def arm_markdown(res):
    """The Cortex-M4F detail: per image, static counts of the step path and dynamic counts."""
    lines = ["| implementation | step | instr/step (raw) | cycles/step >= | objects: .text/.data/.bss B "
             "| stack B | static vdiv / vsqrt / lib call sites | dynamic lib calls per step "
             "| instr/step in library code | double symbols |",
             "|---|---|---:|---:|---|---:|---|---|---:|---|"]
    for impl in IMPLS.values():
        for target in impl.targets:
            a = res["arm"][f"{impl.key}/{target}"]
            objs = ", ".join(f"{k} {v['text']}/{v['data']}/{v['bss']}" for k, v in a["sizes"].items())
            st, dyn = a["static"], a["dynamic"]
            calls = ", ".join(f"{k} {v:g}" for k, v in dyn["lib_calls"].items()) or "none"
            lines.append(
                f"| {impl.label} | {'controller' if target == 'controller' else 'runtime step'} "
                f"| {a['instructions_per_step']:.0f} | {a['cycles_lower_bound']:.0f} | {objs} "
                f"| {a['stack_bytes']} | {st['vdiv']} / {st['vsqrt']} / {st['lib_call_sites']} "
                f"| {calls} | {dyn['lib_instructions']:.0f} "
                f"| {', '.join(a['double_symbols']) or 'none'} |")
    return "\n".join(lines)


def accuracy_markdown(res):
    acc = res["accuracy"]
    names = [f.name for f in OUT.fields]
    lines = ["| float vs double, worst over " + str(acc["_states"]) + " states | "
             + " | ".join(names) + " | worst state | 2nd worst | median state |",
             "|---|" + "---:|" * (len(names) + 3)]
    for key in [k for k in IMPLS if k != "null"]:
        a = acc[key]
        w = a["float_worst_states"]
        lines.append(f"| {IMPLS[key].label} | " + " | ".join(f"{a['float_vs_double'][n]:.1e}" for n in names)
                     + f" | {w[0][0]:.1e} ({w[0][2]}) | {w[1][0]:.1e} | {a['float_median_state']:.1e} |")
    return "\n".join(lines)


def machine_markdown(res):
    m, st = res["machine"], res["settings"]
    return "\n".join([
        f"- host: {m['cpu']} ({m['cores']} cores), load average at the start "
        f"{', '.join(f'{x:.1f}' for x in m['load_average'] or [])}; {m['host_cc']}, "
        f"flags {' '.join(res['host_flags'])} + the strict warnings of verify/bindings/cbuild.py",
        f"- Cortex-M4F: {m['arm_cc']}, {' '.join(res['arm_flags'])}; {m['qemu']}, "
        f"machine mps2-an386",
        f"- {m['valgrind']}; Python {m['python']}",
        f"- code: git {m['git_head']}"
        + (" plus uncommitted changes in generated/, runtime/ or verify/bench/handc/" if m["source_changes"] else "")
        + f"; generated/ from derive/ {m['derivation_sha256']} (manifest.json)",
        f"- {st['ncases']} fixed states (seed {st['seed']}), {st['reps']} timed repetitions of "
        f"~{st['rep_ms']:g} ms per binary in {st['rounds']} round-robin passes; accuracy over "
        f"{res['accuracy']['_states']} states; {'--quick' if st['quick'] else 'full'} run, "
        f"{res['seconds']:.0f} s"])


def python_markdown(res):
    py, ns = res["python_ns"], res["host_ns"]
    rt = ns["generated/runtime/double"]["median"]
    rows = [("CasADi Function of the step, called from Python on numpy arrays", "casadi_function"),
            ("the same, arguments already casadi.DM", "casadi_function_dm_args"),
            ("the same, Function.map over 500 states, per state (CasADi's VM)",
             "casadi_map_per_state"),
            ("CasADi backend, all outputs (vtolgen.verify.bindings.backends)", "casadi_backend_all_outputs"),
            ("numpy transcription (verify/paper/transcription.py), one state per call", "paper_numpy_one_state"),
            ("numpy transcription, batch of 1000 states, per state", "paper_numpy_batch_per_state")]
    lines = ["| Python implementation | ns per step (median, IQR) | x runtime step (double) |",
             "|---|---:|---:|"]
    for label, k in rows:
        if k in py:
            s = py[k]
            lines.append(f"| {label} | {s['median']:.0f} ({s['p25']:.0f}–{s['p75']:.0f}) "
                         f"| {s['median'] / rt:.0f} |")
    if "paper_numpy_error" in py:
        lines.append(f"| numpy transcription | not measured: {py['paper_numpy_error']} | |")
    return "\n".join(lines)


def targets_markdown(res):
    lines = ["| target | measured | met | not met: the measured reason, what would be needed |",
             "|---|---:|---|---|"]
    for t in res["targets"]:
        v = t["value"]
        v = int(v) if float(v).is_integer() and abs(v) < 1e9 else v
        val = f"{v:.2e}" if isinstance(v, float) and v and abs(v) < 1e-2 else (
            f"{v:.2f}" if isinstance(v, float) and abs(v) < 100 else f"{v:.0f}")
        met = "yes" if t["met"] else "**no**"
        if "aim_met" in t:
            met += " (2x aim: " + ("yes" if t["aim_met"] else "no") + ")"
        lines.append(f"| {t['target']} | {val} {t['unit']} | {met} | {t.get('reason') or ''} |")
    cg, arm = res["callgrind"], res["arm"]
    px, pt = cg["casadi_plain/controller/double"]["net"], arm["casadi_plain/controller"]["net"]
    gx, gt = cg["generated/controller/double"]["net"], arm["generated/controller"]["net"]
    lines += ["", f"Baseline: the plain CasADi build measures {px:.0f} x86 / {pt:.0f} Thumb "
                  f"instructions per step (the targets were set against ~{QUOTED_PLAIN_X86:,} / "
                  f"~{QUOTED_PLAIN_THUMB:,} for an earlier form of the chain); the generated "
                  f"controller executes {gx / px:.2f} / {gt / pt:.2f} of it."]
    return "\n".join(lines)


def plot(res, path):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    labels, x86, thumb = [], [], []
    for impl in IMPLS.values():
        if impl.key == "null":
            continue
        for target in impl.targets:
            k = f"{impl.key}/{target}"
            labels.append(impl.label.replace(", gains baked", "\n(gains baked)")
                          + ("\n+ runtime step" if target == "runtime" else ""))
            x86.append(res["callgrind"][k + "/double"]["net"])
            thumb.append(res["arm"][k]["net"])
    y = np.arange(len(labels))
    fig, ax = plt.subplots(figsize=(7.5, 3.6), dpi=90)
    ax.barh(y - 0.2, x86, 0.4, label="x86-64, double (callgrind)", color="#4c72b0")
    ax.barh(y + 0.2, thumb, 0.4, label="Cortex-M4F, float (QEMU)", color="#dd8452")
    for yi, a, t in zip(y, x86, thumb):
        ax.text(a + 100, yi - 0.2, f"{a:.0f}", va="center", fontsize=6)
        ax.text(t + 100, yi + 0.2, f"{t:.0f}", va="center", fontsize=6)
    ax.axvline(TARGET_X86, color="#4c72b0", ls="--", lw=1)
    ax.axvline(TARGET_THUMB, color="#dd8452", ls="--", lw=1)
    ax.set_yticks(y, labels, fontsize=7)
    ax.invert_yaxis()
    ax.set_xlabel("instructions per controller step (net of the harness); dashed: targets")
    ax.legend(fontsize=7, loc="lower right")
    ax.grid(axis="x", alpha=0.3)
    fig.tight_layout()
    fig.savefig(path)
    plt.close(fig)


def presets_markdown(res):
    """The generated controller's float error per output on every preset of configs/."""
    names = [f.name for f in OUT.fields]
    lines = ["| preset (configs/), float vs double, worst over "
             + str(res["accuracy"]["_states"]) + " states | " + " | ".join(names) + " | worst |",
             "|---|" + "---:|" * (len(names) + 1)]
    for name, a in res["accuracy_presets"].items():
        if "error" in a:
            lines.append(f"| {name} | not measured: {a['error']} |" + " |" * len(names))
            continue
        e = a["float_vs_double"]
        lines.append(f"| {name} | " + " | ".join(f"{e[n]:.1e}" for n in names)
                     + f" | {a['float_worst']:.1e} ({a['float_worst_states'][0][2]}) |")
    return "\n".join(lines)


def parts_markdown(res):
    """The Cortex-M4F cycle lower bound of a runtime step, per function (measured per part)."""
    a = res["arm"]["generated/runtime"]["cycles_lower_bound_per_function"]
    what = {"vtolgen_controller": "the generated controller (7)-(70)",
            "vtolgen_rt_step": "runtime step: guards, copies, q normalisation, Euler, limits",
            "mu_d_35": "runtime: the singularity pre-check (35), (14), (19)",
            "clip_to_ball": "runtime: the radial clip of the estimates",
            "bench_steps": "the harness loop (subtracted in the net numbers)"}
    lines = ["| part of a runtime step (Cortex-M4F) | function | cycles/step >= |", "|---|---|---:|"]
    for name, v in sorted(a.items(), key=lambda kv: -kv[1]):
        lines.append(f"| {what.get(name, 'other')} | {name} | {v:.0f} |")
    return "\n".join(lines)


def float_sources_markdown(res):
    """Where the float error comes from, per preset (verify/bench/float_error.py)."""
    src = res.get("float_sources", {})
    lines = ["| preset: where the float error comes from | float worst (state, output) "
             "| there: float arithmetic / float constants | largest single roundings there "
             "| exact arithmetic, float constants: worst (largest constants) "
             "| operations in double (of the step's) -> worst over the states |",
             "|---|---:|---|---|---|---|"]
    for name, v in src.items():
        head = f"| {name} | {v['float_worst']:.1e} ({v['state']}, {v['output']}) "
        if not v.get("replay_bitwise"):
            lines.append(head + "| the replay differs from the float build: not analysed | | | |")
            continue
        rounds = ", ".join(f"{r['what']} {r['error']:.1e}" for r in v["roundings"])
        cf = v["constants_floor"]
        consts = ", ".join(f"{c} {e:.1e}" for c, e in cf["by_constant"])
        path = " -> ".join(f"{k}: {e:.1e}" for k, e in v["carried"])
        lines.append(head + f"| {v['arithmetic']:.1e} / {v['constants']:.1e} | {rounds} "
                     f"| {cf['error']:.1e} ({consts}) | {path} (of {v['operations']}) |")
    return "\n".join(lines)


def _libm(d):
    calls = ", ".join(f"{k} {v:g}" for k, v in d["lib_calls"].items()) or "none"
    return f"{d['lib_instructions']:.0f} ({calls})"


def variants_markdown(res):
    """The structural variants measured beside the generation (verify/bench/variants.py)."""
    var = res.get("variants", {})
    if not var:
        return "Variants: not measured (the measured generation is not the committed form)."
    a, cg = res["arm"]["generated/controller"], res["callgrind"]["generated/controller/double"]
    lines = ["| controller (net of the harness) | x86 instr/step | Thumb instr/step | cycles/step >= "
             "| Thumb instr/step in libm (calls) |",
             "|---|---:|---:|---:|---|",
             f"| generated (vtolgen), measured above | {cg['net']:.0f} | {a['net']:.0f} "
             f"| {a['cycles_lower_bound'] - res['arm']['null/controller']['cycles_lower_bound']:.0f} "
             f"| {_libm(a['dynamic'])} |"]
    for v in var.values():
        if "skipped" in v:
            lines.append(f"| {v['label']}: not measured, {v['skipped']} | | | | |")
        else:
            lines.append(f"| {v['label']} | {v['x86']:.0f} | {v['thumb']:.0f} | {v['cycles']:.0f} "
                         f"| {_libm(v)} |")
    return "\n".join(lines)


def symforce_markdown(res):
    if "symforce_generation" not in res:
        return ("SymForce peer: not measured (the optional `bench` extra is not installed: "
                "`make venv` installs it)")
    lines = ["| SymForce peer | generation s (symbolic chain + SymForce codegen) "
             "| of which the symbolic chain and Omega_d' | double vs generated |",
             "|---|---:|---:|---:|"]
    for form, g in res["symforce_generation"].items():
        k = f"symforce_{form}"
        lines.append(f"| {IMPLS[k].label} | {g['seconds']:.1f} | {g['symbolic_seconds']:.1f} "
                     f"| {res['accuracy'][k]['double_vs_generated_worst']:.1e} |")
    return "\n".join(lines)


def summary_text(res):
    return "\n\n".join([table_markdown(res), python_markdown(res), arm_markdown(res),
                        parts_markdown(res), variants_markdown(res), accuracy_markdown(res),
                        presets_markdown(res), float_sources_markdown(res), symforce_markdown(res),
                        targets_markdown(res), machine_markdown(res)])


DOC_BEGIN = "<!-- vtolgen bench: begin (written by `make bench-docs`; do not edit by hand) -->"
DOC_END = "<!-- vtolgen bench: end -->"


def update_doc(path, res):
    """Replace the marked block of docs/performance.md with the tables of this run."""
    path = Path(path)
    text = path.read_text()
    if DOC_BEGIN not in text or DOC_END not in text:
        raise BenchError(f"{path}: the markers {DOC_BEGIN!r} ... {DOC_END!r} are missing")
    head, rest = text.split(DOC_BEGIN, 1)
    _, tail = rest.split(DOC_END, 1)
    path.write_text(head + DOC_BEGIN + "\n\n" + summary_text(res) + "\n\n" + DOC_END + tail)


def to_json(res):
    def conv(o):
        if isinstance(o, (np.floating, np.integer)):
            return o.item()
        if isinstance(o, np.ndarray):
            return o.tolist()
        if isinstance(o, Path):
            return str(o)
        raise TypeError(type(o))
    return json.dumps(res, indent=1, default=conv, sort_keys=True)
