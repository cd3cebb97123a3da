"""Cortex-M4F measurements of one image on QEMU mps2-an386: instructions per step from the
execution trace, the dynamic and static instruction mix of the step path, sizes, the worst
stack (vtolgen.verify.m4f.stack) and whether the float build touches double arithmetic."""
import os
import re
import subprocess
import threading
from pathlib import Path

import numpy as np


from vtolgen.verify.m4f import stack
from vtolgen.verify.bench.impls import BENCH_DIR, BenchError, DOUBLE_LIBM, OUT, _run

# --- Cortex-M4F: QEMU, disassembly, stack, sizes ----------------------------------------------

def arm_tool(name):
    return f"arm-none-eabi-{name}"


def disassembly(elf):
    """{key: {"name", "addr", "insns": [(addr, mnemonic, operands)]}} of the ELF's functions;
    the key is the name, or name@address for a second static function of the same name."""
    text = _run([arm_tool("objdump"), "-d", "--no-show-raw-insn", elf])
    funcs, cur = Disassembly(), None
    head = re.compile(r"^([0-9a-f]+) <([^>]+)>:$")
    ins = re.compile(r"^\s+([0-9a-f]+):\s+(\S+)\s*(.*)$")
    for line in text.splitlines():
        m = head.match(line)
        if m:
            name, addr = m.group(2), int(m.group(1), 16)
            key = name if name not in funcs else f"{name}@{addr:x}"
            cur = funcs[key] = {"name": name, "addr": addr, "insns": []}
            continue
        m = ins.match(line)
        if m and cur is not None:
            cur["insns"].append((int(m.group(1), 16), m.group(2), m.group(3)))
    funcs.by_addr = {f["addr"]: k for k, f in funcs.items()}
    return funcs


class Disassembly(dict):
    """key -> function of disassembly(); .by_addr: start address -> key."""
    by_addr = {}


CALL_RE = re.compile(r"([0-9a-f]+) <([^>+]+)>")


def branch_target(funcs, mnem, ops):
    """The function (key) a bl / b / b<cond> goes to when it goes to a function's start."""
    if not mnem.startswith("b") or mnem.startswith(("bic", "bfi", "bfc", "bkpt")):
        return None
    m = CALL_RE.search(ops)
    if not m:
        return None
    return funcs.by_addr.get(int(m.group(1), 16))


def callees(funcs, key):
    """Functions a function calls or tail-calls (bl, b.w, b<cond> to another function)."""
    out = set()
    for _, mnem, ops in funcs[key]["insns"]:
        t = branch_target(funcs, mnem, ops)
        if t is not None and t != key:
            out.add(t)
    return out


def reachable(funcs, entry):
    seen, todo = set(), [entry]
    while todo:
        f = todo.pop()
        if f in seen:
            continue
        seen.add(f)
        todo += sorted(callees(funcs, f))
    return seen


def defined_functions(objs):
    names = set()
    for o in objs:
        for line in _run([arm_tool("nm"), "--defined-only", o]).splitlines():
            parts = line.split()
            if len(parts) == 3 and parts[1] in "tTwW":   # W: C++ template instances (weak)
                names.add(parts[2])
    return names


def undefined_symbols(objs):
    return sorted({line.split()[-1] for o in objs
                   for line in _run([arm_tool("nm"), "-u", o]).splitlines() if line.strip()})


def is_double_symbol(name):
    return (name.startswith(("__aeabi_d", "__aeabi_f2d", "__aeabi_i2d", "__aeabi_l2d",
                             "__aeabi_ui2d", "__aeabi_ul2d"))
            or re.match(r"^__\w*df\d?$", name) is not None or name in DOUBLE_LIBM)


def qemu_trace(elf, workdir):
    """Run the image under QEMU, logging every executed instruction; (stdout, log path)."""
    tag = f"{Path(elf).stem}.{os.getpid()}-{threading.get_ident()}"  # concurrent runs
    log = Path(workdir) / f"{tag}.exec.log"
    console = Path(workdir) / f"{tag}.console.txt"
    cmd = ["qemu-system-arm", "-M", "mps2-an386", "-nographic", "-monitor", "none",
           "-chardev", f"file,id=semihost,path={console}",
           "-semihosting-config", "enable=on,target=native,chardev=semihost", "-kernel", elf,
           "-singlestep", "-d", "exec,nochain", "-D", log]
    res = subprocess.run([str(c) for c in cmd], capture_output=True, text=True, timeout=300)
    out = console.read_text() if console.exists() else ""
    console.unlink(missing_ok=True)
    if res.returncode:
        log.unlink(missing_ok=True)
        raise BenchError(f"QEMU run of {elf} failed ({res.returncode}): {res.stderr[-2000:]}"
                         f"{out[-2000:]}")
    return out, log


PC_RE = re.compile(rb"\[[0-9a-f]+/([0-9a-f]+)/")


def trace_spans(log, marker_addr):
    """The PCs executed between the three calls of bench_marker: [span0, span1]."""
    spans, cur, hits = [], None, 0
    with open(log, "rb") as fh:
        for line in fh:
            m = PC_RE.search(line)
            if not m:
                continue
            pc = int(m.group(1), 16)
            if pc == marker_addr:
                hits += 1
                if cur is not None:
                    spans.append(cur)
                cur = [] if hits < 3 else None
                continue
            if cur is not None:
                cur.append(pc)
    if hits != 3 or len(spans) != 2:
        raise BenchError(f"{log}: expected 3 calls of bench_marker in the trace, found {hits}")
    return spans


def arm_measure(builder, impl, target):
    """Everything about one Cortex-M4F image."""
    elf, roles = builder.arm_image(impl, target)
    ncases = builder.settings.ncases
    funcs = disassembly(elf)
    names = defined_functions([o for v in roles.values() for o in v])
    ours = {k for k, f in funcs.items() if f["name"] in names}   # keys of our functions
    marker = funcs["bench_marker"]["addr"]
    stdout, log = qemu_trace(elf, BENCH_DIR)
    try:
        spans = trace_spans(log, marker)
    finally:
        log.unlink()
    per_step = (len(spans[1]) - len(spans[0])) / ncases
    # dynamic mix: instruction classes of the second span minus the first, per step
    kind = {}
    entry_of = {f["addr"]: key for key, f in funcs.items()}
    for f in funcs.values():
        for addr, mnem, _ in f["insns"]:
            kind[addr] = mnem

    in_ours = set()
    for key in ours:
        in_ours.update(a for a, _, _ in funcs[key]["insns"])
    # per part: instructions and divide/square-root cycles per step by function (the second
    # span minus the first); library code under its own name
    owner = {a: funcs[k]["name"] for k in funcs for a, _, _ in funcs[k]["insns"]}

    def by_function(span):
        c = {}
        for pc in span:
            n = owner.get(pc, "?")
            c[n] = c.get(n, 0) + (14 if kind.get(pc) in ("vdiv.f32", "vsqrt.f32") else 1)
        return c
    f0, f1 = by_function(spans[0]), by_function(spans[1])
    per_function = {n: (f1.get(n, 0) - f0.get(n, 0)) / ncases for n in sorted(set(f0) | set(f1))}
    per_function = {n: v for n, v in per_function.items() if v}

    def mix(span):
        """vdiv/vsqrt/f64 instructions, calls from our code into the library (by callee),
        every entry of a double helper (also nested), instructions executed in library code."""
        c = {"vdiv.f32": 0, "vsqrt.f32": 0, "f64": 0, "lib_calls": {}, "double_entries": 0,
             "lib_insns": 0, "vldr": 0, "vstr": 0}
        prev = None
        for pc in span:
            mn = kind.get(pc, "")
            if mn in ("vdiv.f32", "vsqrt.f32"):
                c[mn] += 1
            elif ".f64" in mn:
                c["f64"] += 1
            if pc not in in_ours:
                c["lib_insns"] += 1
            elif mn.startswith(("vldr", "vstr")):   # FPU loads and stores in our code
                c[mn[:4]] += 1
            f = entry_of.get(pc)
            if f is not None and f not in ours:
                name = funcs[f]["name"]
                if is_double_symbol(name):
                    c["double_entries"] += 1
                if prev in in_ours:
                    c["lib_calls"][name] = c["lib_calls"].get(name, 0) + 1
            prev = pc
        return c

    m0, m1 = mix(spans[0]), mix(spans[1])
    lib = {f: (m1["lib_calls"].get(f, 0) - m0["lib_calls"].get(f, 0)) / ncases
           for f in set(m0["lib_calls"]) | set(m1["lib_calls"])}
    d = {k: (m1[k] - m0[k]) / ncases for k in ("vdiv.f32", "vsqrt.f32", "f64", "double_entries",
                                               "lib_insns", "vldr", "vstr")}
    dyn = {"vdiv": d["vdiv.f32"], "vsqrt": d["vsqrt.f32"], "f64_insns": d["f64"],
           "lib_calls": {k: v for k, v in sorted(lib.items()) if v},
           "lib_instructions": d["lib_insns"], "double_calls": d["double_entries"],
           "vldr": d["vldr"], "vstr": d["vstr"]}
    # static: the step path
    entry = "vtolgen_rt_step" if target == "runtime" else "vtolgen_controller"
    path = reachable(funcs, entry)
    stat = {"vdiv": 0, "vsqrt": 0, "lib_call_sites": 0,
            "lib_functions": sorted({funcs[k]["name"] for k in path - ours})}
    for f in sorted(path & ours):
        for _, mnem, ops in funcs[f]["insns"]:
            stat["vdiv"] += mnem == "vdiv.f32"
            stat["vsqrt"] += mnem == "vsqrt.f32"
            t = branch_target(funcs, mnem, ops)
            if t is not None and t not in ours:
                stat["lib_call_sites"] += 1
    su = stack.stack_usage([o for v in roles.values() for o in v])
    ctrl_objs = roles["controller"] + roles.get("runtime", [])
    undef = undefined_symbols(ctrl_objs)
    sizes = {}
    for o in ctrl_objs:
        text, data, bss = (int(x) for x in _run([arm_tool("size"), o]).splitlines()[1].split()[:3])
        sizes[re.sub(r"-[0-9a-f]{16}$", "", Path(o).stem)] = {"text": text, "data": data, "bss": bss}
    outputs = []
    for line in stdout.splitlines():
        words = line.split()
        if len(words) == OUT.size and all(re.fullmatch(r"[0-9a-f]{8}", w) for w in words):
            outputs.append(np.array([int(w, 16) for w in words], dtype=np.uint32).view(np.float32))
    if len(outputs) != ncases:
        raise BenchError(f"{elf}: expected {ncases} lines of outputs, got {len(outputs)}:\n{stdout[-1000:]}")
    return {
        "instructions_per_step": per_step,
        # a lower bound of the cycles per step on a Cortex-M4F: every instruction takes at
        # least one cycle, VDIV.F32 and VSQRT.F32 take 14 (Cortex-M4 TRM, FPU instruction
        # timing); loads, branches and stalls add more
        "cycles_lower_bound": per_step + 13 * (dyn["vdiv"] + dyn["vsqrt"]),
        "cycles_lower_bound_per_function": per_function,
        "dynamic": dyn,
        "static": stat,
        "stack_bytes": stack.worst_stack_elf(funcs, entry, su, callees),
        "sizes": sizes,
        "text_total": sum(s["text"] for s in sizes.values()),
        "undefined": undef,
        "double_symbols": [u for u in undef if is_double_symbol(u)],
        "outputs": np.array(outputs, dtype=np.float64),
    }
