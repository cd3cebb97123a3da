"""`vtolgen bench`: speed, size and accuracy of the generated controller against its peers,
measured side by side in one run on one machine (docs/performance.md shows the table,
the plot and how to reproduce them).

The implementations (each has the generated C API: vtolgen_derive, vtolgen_controller):
  generated     generated/ (vtolgen): the product
  handc         verify/bench/handc/vtolgen_handc.c: the same controller written by hand from the
                paper, (35)-(70) with the appendix (73)-(91), erratum (82) corrected
  casadi_plain  a plain CasADi build of this chain: f_Omega_d and g_Omega_d formed explicitly
                as derive/chain.py's Omega_d_dot_65 gives them, torque (68) and theta2' (69)
                from them, the default config's numbers substituted for the parameters (gains
                baked in as constants), Function(cse=True), CasADi's own code generator
                (casadi.CodeGenerator; for float: casadi_real=float plus float literals and
                float libm, patched into its output)
  casadi_step   the same CasADi codegen of vtolgen's own step form (one forward sweep at
                theta_a = theta2_hat, one reverse sweep for g_Omega_d^T I_b Omega~), gains
                baked: how much of the gap is formulation, how much emitter and parameters
  null          an empty controller: the harness's own cost, subtracted ("net" numbers)
and, from Python, the CasADi Function (vtolgen.verify.bindings.backends) and the numpy transcription
of the audit (verify/paper/transcription.py, composed into a whole step here).

What is measured (medians over repeated runs with their spread where there is noise):
  host, gcc -O2: ns per step of vtolgen_controller and of a whole runtime step
    (runtime/vtolgen_rt_step around it), double and float (verify/bench/handc/bench_host.c);
  x86 instructions per step under valgrind --tool=callgrind (libm included): N and 2N steps,
    differenced (deterministic);
  Cortex-M4F (arm-none-eabi-gcc -mcpu=cortex-m4 -mthumb -mfpu=fpv4-sp-d16 -mfloat-abi=hard
    -O2, float): .text/.data/.bss of the objects, worst stack (-fstack-usage along the call
    graph of the step), vdiv.f32 / vsqrt.f32 / library calls of the step path (static, from
    the disassembly, and dynamic, per step), instructions per step on QEMU mps2-an386
    (-singlestep -d exec,nochain logs every executed instruction; N and 2N steps differenced;
    deterministic), and whether the float build executes or references any double operation;
  accuracy: worst norm-wise relative error of each output, float vs double, over a fixed set
    of states (double evaluated at the float-rounded inputs, so the number is the arithmetic
    of the float build, not the rounding of its inputs); agreement of every implementation
    with the generated double.
"""
import json
import os
import platform
import shutil
import subprocess
import time
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path


from vtolgen.paths import ROOT

from vtolgen.verify.bindings import cbuild
from vtolgen.verify.bench.accuracy import accuracy, preset_accuracy, step_library, worst_fieldwise
from vtolgen.verify.bench.host import dump_outputs, host_callgrind, python_timers, timed_rounds
from vtolgen.verify.bench.impls import generated_dir, ARM_CC, ARM_CPU, ARM_OPT, ARM_RT, BENCH_DT_MAX, BENCH_HARNESS_DT, BenchError, Builder, HOST_OPT, IMPLS, PEERS, RUNTIME_GAIN_PEERS, TARGET_CYCLES_CONTROLLER, TARGET_CYCLES_RUNTIME, TARGET_FLOAT_ERR, TARGET_SYMFORCE_AGREE, TARGET_THUMB, TARGET_X86, HEADING_BASE_THUMB, HEADING_BASE_X86, HEADING_BUDGET, _log
from vtolgen.verify.bench.float_error import generation_build, presets_sources
from vtolgen.verify.bench.m4f import arm_measure
from vtolgen.verify.bench.variants import measure_variants

# --- the run -------------------------------------------------------------------------------

def machine_info():
    cpu = ""
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                cpu = line.split(":", 1)[1].strip()
                break
    except OSError:
        pass

    def version(cmd):
        try:
            return subprocess.run(cmd, capture_output=True, text=True).stdout.splitlines()[0]
        except (OSError, IndexError):
            return "not found"
    def git(*args):
        try:
            return subprocess.run(["git", *args], capture_output=True, text=True, cwd=ROOT).stdout.strip()
        except OSError:
            return ""
    try:
        derivation = json.loads((generated_dir() / "manifest.json").read_text())["derivation_sha256"][:12]
    except (OSError, KeyError, ValueError):
        derivation = "unknown"
    return {"cpu": cpu, "cores": os.cpu_count(), "python": platform.python_version(),
            "git_head": git("rev-parse", "--short", "HEAD"),
            "source_changes": bool(git("status", "--porcelain", "--", "generated", "runtime",
                                       "verify/bench/handc")),
            "derivation_sha256": derivation,
            "host_cc": version([cbuild.compiler(), "--version"]),
            "arm_cc": version([ARM_CC, "--version"]), "valgrind": version(["valgrind", "--version"]),
            "qemu": version(["qemu-system-arm", "--version"]),
            "load_average": list(os.getloadavg()) if hasattr(os, "getloadavg") else None}


def run_bench(cfg, settings, log=None):
    """Every measurement; returns the results dict (see docs/performance.md)."""
    t_start = time.time()
    for tool, what in ((cbuild.compiler(), "a host C compiler"), (ARM_CC, "arm-none-eabi-gcc"),
                       ("valgrind", "valgrind"), ("qemu-system-arm", "qemu-system-arm")):
        if not shutil.which(tool):
            raise BenchError(f"{what} not found ({tool}): `make deps` installs the Debian packages")
    n_gen = json.loads((generated_dir() / "manifest.json").read_text())["projection_n"]
    if cfg.n != n_gen:
        raise BenchError(f"{cfg.path}: projection.n = {cfg.n} but {generated_dir()} was made for "
                         f"n = {n_gen} (the order is structural): `vtolgen generate --config "
                         f"{cfg.path} --out DIR`, then `vtolgen bench --generated DIR`")
    if not (ARM_RT / "startup.c").exists():
        raise BenchError(f"{ARM_RT}/startup.c not found: the bare-metal start of verify/m4f/")
    if log is None:
        def log(msg):
            _log(f"[{time.time() - t_start:5.1f} s] {msg}")
    b = Builder(cfg, settings)
    res = {"settings": settings.__dict__, "machine": machine_info(), "config": str(cfg.path),
           "host_flags": HOST_OPT, "arm_flags": ARM_CPU + ARM_OPT}
    variants = [(i.key, t, p) for i in IMPLS.values() for t in i.targets
                for p in ("double", "float")]
    log(f"bench: building {len(variants)} host binaries and the Cortex-M4F images")
    for k, _, p in variants:   # CasADi's code generation (Python, cached) before the threads
        IMPLS[k].sources(cfg, p)
    arm_variants = [(i, t) for i in IMPLS.values() for t in i.targets]
    with ThreadPoolExecutor(max_workers=os.cpu_count() or 2) as pool:
        host_jobs = {f"{k}/{t}/{p}": pool.submit(b.host_binary, IMPLS[k], t, p)
                     for k, t, p in variants}
        arm_jobs = [pool.submit(b.arm_image, i, t) for i, t in arm_variants]
        bins = {k: j.result() for k, j in host_jobs.items()}
        for j in arm_jobs:
            j.result()

    log("bench: checking what each host binary computes")
    gen_lib = {p: step_library(cfg, "generated", p) for p in ("double", "float")}
    dump_check = {}
    for key, exe in bins.items():
        impl, target, prec = key.split("/")
        if impl == "null" or target != "controller":
            continue
        got = dump_outputs(exe)
        want = [gen_lib[prec].step(*c) for c in b.cases]
        dump_check[key] = max(worst_fieldwise(zip(got, want)).values())
    from vtolgen.verify.bindings.runtime import Runtime
    for prec in ("double", "float"):   # runtime steps: against the runtime's ctypes binding
        rt = Runtime(cfg, prec, dt_max=BENCH_DT_MAX, generated=generated_dir())
        want = []
        for x, _, r in b.rt_cases:
            st, out = rt.step(x, r, BENCH_HARNESS_DT)
            if st != "OK":
                raise BenchError(f"runtime binding, {prec}: a bench case gives {st}")
            want.append(out)
        for impl in ("generated", "handc"):
            got = dump_outputs(bins[f"{impl}/runtime/{prec}"])
            dump_check[f"{impl}/runtime/{prec}"] = max(worst_fieldwise(zip(got, want)).values())
    res["host_dump_vs_generated_worst"] = dump_check

    log("bench: x86 instructions per step (callgrind)")
    cg = host_callgrind(bins, settings)
    res["callgrind"] = {k: {"per_step": v, "net": v - cg[f"null/controller/{k.split('/')[2]}"]}
                        for k, v in cg.items()}
    res["callgrind_steps"] = [settings.ncases, 2 * settings.ncases]

    log("bench: CPU ns per step, host C and Python (CasADi Function, numpy transcription)")
    timers, info = python_timers(cfg, settings, b.cases)
    res["host_ns"], res["python_ns"] = timed_rounds(bins, timers, settings)
    res["python_ns"].update(info)
    for k, v in res["host_ns"].items():
        if v["bad_steps"]:
            raise BenchError(f"{k}: {v['bad_steps']} runtime steps did not return OK")

    log("bench: Cortex-M4F (QEMU mps2-an386)")
    arm = {}
    for impl in IMPLS.values():
        for target in impl.targets:
            m = arm_measure(b, impl, target)
            outs = m.pop("outputs")
            if impl.key != "null":
                if target == "controller":
                    host = dump_outputs(bins[f"{impl.key}/controller/float"])
                    m["vs_host_float_worst"] = max(worst_fieldwise(zip(outs, host)).values())
                else:
                    host = dump_outputs(bins[f"{impl.key}/runtime/float"])
                    m["vs_host_float_worst"] = max(worst_fieldwise(zip(outs, host)).values())
            if not settings.quick and (impl.key, target) == ("generated", "controller"):
                again = arm_measure(b, impl, target)["instructions_per_step"]
                if again != m["instructions_per_step"]:   # deterministic, or say so
                    raise BenchError(f"QEMU: two runs of {impl.key}/{target} give "
                                     f"{m['instructions_per_step']} and {again} instructions/step")
            arm[f"{impl.key}/{target}"] = m
    null = arm["null/controller"]["instructions_per_step"]
    for v in arm.values():
        v["net"] = v["instructions_per_step"] - null
    res["arm"] = arm

    log("bench: accuracy (float vs double) and agreement")
    res["accuracy"] = accuracy(cfg, settings, [k for k in IMPLS if k != "null"])
    log("bench: float accuracy of the generated controller on every preset of configs/")
    res["accuracy_presets"] = preset_accuracy(cfg, settings)
    log("bench: where the float error comes from (the replay of the generated controller)")
    res["float_sources"] = presets_sources(settings, TARGET_FLOAT_ERR)
    _, heading_b, drag_b, diagonal_b = generation_build()
    if heading_b and not drag_b and not diagonal_b:   # the committed generation's form
        res["variants"] = measure_variants(cfg, settings,
                                           dump_outputs(bins["generated/controller/double"]), log)
    else:
        res["variants"] = {}
    if "symforce_runtime" in IMPLS:
        from vtolgen.verify.bench.symforce import generate as sf_gen
        res["symforce_generation"] = {f: sf_gen.generation_info(cfg, f)
                                      for f in ("runtime", "baked")}
    res["targets"] = targets(res)
    res["seconds"] = time.time() - t_start
    return res


def targets(res):
    """The targets (docs/performance.md), each met or not, with the measured value."""
    cg, arm = res["callgrind"], res["arm"]
    gen_x86 = cg["generated/controller/double"]["net"]
    hand_x86 = cg["handc/controller/double"]["net"]
    gen_arm = arm["generated/controller"]["net"]
    hand_arm = arm["handc/controller"]["net"]
    double_ops = (arm["generated/controller"]["double_symbols"] + arm["generated/runtime"]["double_symbols"])
    dyn_double = (arm["generated/controller"]["dynamic"]["double_calls"]
                  + arm["generated/runtime"]["dynamic"]["double_calls"]
                  + arm["generated/controller"]["dynamic"]["f64_insns"])
    out = [
        {"target": "fewer x86 instructions per step than the hand-written C (aim 2x)",
         "value": hand_x86 / gen_x86, "unit": "x (hand / generated, callgrind, controller)",
         "met": gen_x86 < hand_x86, "aim_met": hand_x86 / gen_x86 >= 2.0},
        {"target": "fewer Thumb instructions per step than the hand-written C (aim 2x)",
         "value": hand_arm / gen_arm, "unit": "x (hand / generated, Cortex-M4F, controller)",
         "met": gen_arm < hand_arm, "aim_met": hand_arm / gen_arm >= 2.0},
        {"target": f"<= {TARGET_X86} x86 instructions per step (callgrind, libm included)",
         "value": gen_x86, "unit": "instructions (vtolgen_controller)", "met": gen_x86 <= TARGET_X86},
        {"target": f"<= {TARGET_THUMB} Thumb instructions per step on the Cortex-M4F",
         "value": gen_arm, "unit": "instructions (vtolgen_controller, float)",
         "met": gen_arm <= TARGET_THUMB},
    ]
    for isa, gen, base in (("x86", gen_x86, HEADING_BASE_X86), ("Thumb", gen_arm, HEADING_BASE_THUMB)):
        limit = round(base * HEADING_BUDGET)
        out.append({"target": f"heading extension: <= {limit} {isa} instructions per step "
                              f"({base} before it, + {HEADING_BUDGET - 1:.0%})",
                    "value": gen, "unit": "instructions (vtolgen_controller)", "met": gen <= limit})
    for runtime_only in (True, False):
        peers = [k for k in PEERS if not runtime_only or k in RUNTIME_GAIN_PEERS]
        for isa, table, gen in (("x86", lambda k: cg[f"{k}/controller/double"]["net"], gen_x86),
                                ("Thumb", lambda k: arm[f"{k}/controller"]["net"], gen_arm)):
            best = min(peers, key=table)
            out.append({"target": f"fewer {isa} instructions per step than every peer"
                                  + (" with runtime gains" if runtime_only else ", gains baked included"),
                        "value": table(best) / gen,
                        "unit": f"x (fewest of the peers, {IMPLS[best].label}: {table(best):.0f}, / generated)",
                        "met": gen < table(best), "peer_value": table(best),
                        "shortfall": isa.lower()})
    for target, limit in (("controller", TARGET_CYCLES_CONTROLLER), ("runtime", TARGET_CYCLES_RUNTIME)):
        v = arm[f"generated/{target}"]["cycles_lower_bound"] - arm["null/controller"]["cycles_lower_bound"]
        out.append({"target": f"Cortex-M4F cycle lower bound <= {limit} per "
                              + ("controller step" if target == "controller" else "runtime step"),
                    "value": v, "unit": "cycles (net of the harness)", "met": v <= limit,
                    # the controller's shortfall is read on the variants (controllers only)
                    **({"shortfall": "cycles"} if target == "controller" else {})})
    out.append({"target": "zero double operations in the float build",
                "value": len(double_ops) + dyn_double, "unit": "double symbols referenced + executed",
                "met": not double_ops and dyn_double == 0})
    measured = {k: v for k, v in res["accuracy_presets"].items() if "float_worst" in v}
    worst_preset = max(measured.items(), key=lambda kv: kv[1]["float_worst"])
    ferr = worst_preset[1]["float_worst"]
    out.append({"target": f"float error <= {TARGET_FLOAT_ERR:g} for every output, every preset of configs/",
                "value": ferr, "unit": f"worst norm-wise relative error (preset {worst_preset[0]})",
                "met": ferr <= TARGET_FLOAT_ERR, "shortfall": "float"})
    for t in out:
        if not t["met"]:
            t["reason"] = shortfall_reason(t, res)
    if "symforce_runtime" in res["accuracy"]:
        agree = max(res["accuracy"][k]["double_vs_generated_worst"]
                    for k in ("symforce_runtime", "symforce_baked"))
        out.append({"target": f"SymForce agrees with the generated controller (double) <= {TARGET_SYMFORCE_AGREE:g}",
                    "value": agree, "unit": "worst norm-wise relative difference of an output",
                    "met": agree <= TARGET_SYMFORCE_AGREE})
    return out


def shortfall_reason(target, res):
    """For a target not met: its measured reason and what would be needed, from this run's
    own measurements (the variants, the instruction mix, the float error's sources)."""
    var = {k: v for k, v in res.get("variants", {}).items() if "skipped" not in v}
    key = target.get("shortfall")   # what the reading is: float, cycles, x86, thumb, or none
    if key == "float":
        return float_reason(res)
    if key in ("cycles", "x86", "thumb"):
        a = res["arm"]["generated/controller"]
        dyn = a["dynamic"]
        parts = []
        if key == "cycles":
            divs = dyn["vdiv"] + dyn["vsqrt"]
            parts.append(f"{a['net']:.0f} Thumb instructions ({dyn['vldr'] + dyn['vstr']:.0f} of them "
                         f"FPU loads and stores) + 13 more for each of the {divs:.0f} divisions and "
                         f"square roots (14 cycles each)")
        for v in var.values():
            parts.append(f"{v['label']}: {v[key]:.0f}")
        structural = {k: v for k, v in var.items() if k != "headings"}
        meets = [v["label"] for v in structural.values() if v[key] <= _limit(target, key)]
        need = (" or ".join(meets) + " meets it" if meets else
                "more than the structural variants measured" if structural else
                "not measured in this run (the variants are measured on the committed generation)")
        return "measured: " + "; ".join(parts) + "; what would be needed: " + need
    return None


def _limit(target, key):
    """The number a variant must reach to meet `target` (same unit as its value)."""
    return TARGET_CYCLES_CONTROLLER if key == "cycles" else target["peer_value"] - 1


def float_reason(res):
    src = {k: v for k, v in res.get("float_sources", {}).items() if v.get("replay_bitwise")}
    if not src:
        return "the replay of the generated controller did not reproduce the float build: not analysed"
    worst_key = max(src, key=lambda k: src[k]["float_worst"])
    w = src[worst_key]
    top = w["roundings"][0]
    reached = [v["carried"][-1] for v in src.values()]
    ops = max(r[0] for r in reached)
    ok = all(r[1] <= TARGET_FLOAT_ERR for r in reached)
    floor = max(src.items(), key=lambda kv: kv[1]["constants_floor"]["error"])
    return (f"measured (replay of the float build, bit for bit): at the worst state of {worst_key} "
            f"{w['arithmetic']:.1e} from the float arithmetic and {w['constants']:.1e} from the "
            f"constants stored in float; its largest single rounding is {top['what']} "
            f"({top['error']:.1e} alone); exact arithmetic with float constants is at most "
            f"{floor[1]['constants_floor']['error']:.1e} on every preset ({floor[0]}); what would be "
            f"needed: " + (f"at most {ops} of the {w['operations']} operations in extended precision "
                           f"(double-float) bring every preset to <= {TARGET_FLOAT_ERR:g}"
                           if ok else f"more than {ops} operations in extended precision")
            + " (table: where the float error comes from)")
