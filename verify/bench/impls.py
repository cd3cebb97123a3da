"""The implementations the benchmark compares (generated, hand-written C, plain CasADi
builds, the empty harness), their sources, settings and builds for the host and the
Cortex-M4F (verify/bench/__init__.py lists what each module measures)."""
import hashlib
import os
import re
import shutil
import subprocess
import sys
import threading
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from vtolgen.paths import BUILD, GENERATED, RUNTIME, VERIFY
from vtolgen.derive import chain
from vtolgen.derive.codegen import c_literal

from vtolgen.verify.bindings import cbuild, cflags
from vtolgen.verify.bindings.random_cases import random_cases

HANDC = VERIFY / "bench" / "handc"
_GENERATED = [GENERATED]   # the generated C measured: generated/, or `vtolgen bench --generated DIR`


def generated_dir():
    """The folder of the generated C every build of the bench reads."""
    return _GENERATED[0]


def use_generated(folder):
    """Measure the generated C in `folder` (a `vtolgen generate --out DIR`) instead of the
    committed generated/ (a relative path is taken from the current folder: the builds run
    elsewhere)."""
    _GENERATED[0] = Path(folder).resolve()
ARM_RT = VERIFY / "m4f"
BENCH_DIR = BUILD / "bench"
OUT = chain.STEP_OUTPUTS

HOST_OPT = ["-O2"]
ARM_CC = "arm-none-eabi-gcc"
ARM_CPU = cflags.M4F
ARM_OPT = ["-O2"]
BENCH_DT_MAX = 0.05       # dt_max of the runtime object of the harnesses
BENCH_HARNESS_DT = 0.002  # the dt of their runtime steps (BENCH_DT of bench_common.h)

# the performance targets of the project and the baselines they were set against
# (docs/performance.md: a plain CasADi build of this chain measured before vtolgen's emitter)
TARGET_X86 = 3800
TARGET_THUMB = 3500
TARGET_CYCLES_CONTROLLER = 3000   # Cortex-M4F cycle lower bound per step, net of the harness
TARGET_CYCLES_RUNTIME = 4000
TARGET_FLOAT_ERR = 2e-6           # every output, every preset of configs/
TARGET_SYMFORCE_AGREE = 1e-12     # SymForce's double against the generated double
# the heading extension's budget: within 5 % of the controller's instructions per step before
# it (x86 / Thumb, measured by this bench on the chain without the extension)
HEADING_BASE_X86 = 3528
HEADING_BASE_THUMB = 3056
HEADING_BUDGET = 1.05
QUOTED_PLAIN_X86 = 4700
QUOTED_PLAIN_THUMB = 3900

# library functions that are double-precision operations on a float target
DOUBLE_LIBM = {"sqrt", "fmax", "fmin", "fabs", "pow", "sin", "cos", "tan", "exp", "log",
               "copysign", "floor", "ceil", "atan2", "asin", "acos", "atan", "hypot"}


class BenchError(RuntimeError):
    pass


@dataclass(frozen=True)
class Settings:
    ncases: int          # the fixed cases the harnesses cycle through (host and Cortex-M4F)
    reps: int            # timed repetitions per host binary (split over `rounds`)
    rounds: int          # round-robin passes over the binaries (spreads the machine's noise)
    rep_ms: float        # target length of one timed repetition
    accuracy_states: int
    py_reps: int         # repetitions of the Python timings
    py_calls: int        # calls per repetition
    quick: bool = False
    seed: int = 2011


FULL = Settings(ncases=16, reps=30, rounds=3, rep_ms=5.0, accuracy_states=2000, py_reps=9,
                py_calls=200)
QUICK = Settings(ncases=4, reps=3, rounds=1, rep_ms=2.0, accuracy_states=100, py_reps=2,
                 py_calls=20, quick=True)


def _log(msg):
    print(msg, file=sys.stderr, flush=True)


def _run(cmd, timeout=600, **kw):
    res = subprocess.run([str(c) for c in cmd], capture_output=True, text=True, timeout=timeout, **kw)
    if res.returncode:
        raise BenchError(f"command failed ({res.returncode}): {' '.join(map(str, cmd))}\n"
                         f"{res.stderr[-4000:]}{res.stdout[-2000:]}")
    return res.stdout


def stats(values):
    """Median and spread of repeated measurements."""
    a = np.asarray(values, dtype=float)
    p25, med, p75 = np.percentile(a, [25, 50, 75])
    return {"median": float(med), "p25": float(p25), "p75": float(p75), "min": float(a.min()),
            "max": float(a.max()), "n": int(a.size),
            "iqr_rel": float((p75 - p25) / med) if med else 0.0}


# --- sources of the implementations ----------------------------------------------------------

def bench_cases(cfg, settings, headings=False):
    """The fixed cases of the harnesses: (x, est, ref) lists (random_cases, 40 % of the
    estimates in the shell where the projection (23) is active; psi = 0, where every peer
    computes the same controller, unless headings: verify/bench/variants.py)."""
    return random_cases(cfg, settings.ncases, seed=settings.seed, heading=headings)


def steady_runtime_cases(cfg, cases, steps):
    """The cases of the runtime harnesses: `cases`, with the quaternion of some states negated
    (the same attitude) so that the runtime object, stepping through them in turn, never flips
    its hemisphere memory h in `steps` steps (checked through the binding, double and float).
    Unrelated random states in turn flip h at some of them, and a flip evaluates the
    controller twice (runtime header, section 9): that is the rare step, not the steady one
    the runtime row measures. The outputs are those of the flipping sequence: the controller
    sees h Q either way."""
    from vtolgen.verify.bindings.runtime import Runtime
    cases = [(np.array(x, float), est, ref) for x, est, ref in cases]
    q = slice(chain.STATE.offsets["q"], chain.STATE.offsets["q"] + 4)
    for _ in range(4 * len(cases) + 1):
        flip = None
        for p in ("double", "float"):
            r = Runtime(cfg, p, dt_max=BENCH_DT_MAX, generated=generated_dir())
            h0 = r.hemisphere
            for k in range(steps):
                x, _, ref = cases[k % len(cases)]
                st, _ = r.step(x, ref, BENCH_HARNESS_DT)
                if st != "OK":
                    raise BenchError(f"runtime binding, {p}: a bench case gives {st}")
                if r.hemisphere != h0:
                    flip = k % len(cases)
                    break
            if flip is not None:
                break
        if flip is None:
            return cases
        x = cases[flip][0].copy()
        x[q] = -x[q]
        cases[flip] = (x, *cases[flip][1:])
    raise BenchError("the bench cases: no quaternion signs found that keep the runtime's "
                     "hemisphere memory from flipping")


def cases_header(cfg, cases, rt_cases):
    """bench_cases.h: the cases, the states of the runtime harnesses (steady_runtime_cases)
    and the runtime parameters as vtolgen_real literals."""
    from vtolgen.verify.bindings.runtime import rt_params_vector

    def arr(name, rows, width):
        body = ",\n".join("  {" + ", ".join(c_literal(v) for v in r) + "}" for r in rows)
        return f"static const vtolgen_real {name}[{len(rows)}][{width}] = {{\n{body}\n}};"

    prm = rt_params_vector(cfg, BENCH_DT_MAX)
    return "\n".join([
        "/* bench_cases.h — written by verify/bench/run.py (`vtolgen bench`); do not edit. */",
        "#ifndef BENCH_CASES_H", "#define BENCH_CASES_H",
        f"#define BENCH_NCASES {len(cases)}",
        arr("bench_x", [c[0] for c in cases], chain.STATE.size),
        arr("bench_est", [c[1] for c in cases], chain.ESTIMATES.size),
        arr("bench_ref", [c[2] for c in cases], chain.REFERENCE.size),
        arr("bench_rt_x", [c[0] for c in rt_cases], chain.STATE.size),
        "/* vtolgen_rt_params: the config, delta_r, delta_rz, dt_max */",
        f"static const vtolgen_real bench_rt_params[{prm.size}] = {{"
        + ", ".join(c_literal(v) for v in prm) + "};",
        "#endif", ""])


def _write_if_changed(path, text):
    path.parent.mkdir(parents=True, exist_ok=True)
    if not path.exists() or path.read_text() != text:
        path.write_text(text)
    return path


FLOAT_LIBM_RE = re.compile(r"\b(sqrt|fmax|fmin|fabs|pow|sin|cos|tan|exp|log|floor|ceil|copysign)\(")
DOUBLE_LITERAL_RE = re.compile(r"(?<![\w.])(\d+\.\d*(?:[eE][+-]?\d+)?|\d+[eE][+-]?\d+)(?![\w.])")


def casadi_float_source(text):
    """CasADi's C with casadi_real=float made single precision throughout: float literals
    (1.5e+00 -> 1.5e+00f) and the float libm (sqrt -> sqrtf); CasADi itself leaves both double
    (docs/design.md, "Known pitfalls")."""
    text = FLOAT_LIBM_RE.sub(lambda m: m.group(1) + "f(", text)
    return DOUBLE_LITERAL_RE.sub(lambda m: m.group(1) + "f", text)


CASADI_WRAPPER = """\
/* {name}_wrap.c — written by verify/bench/run.py: the generated C API around CasADi's own
 * generated function {name} (gains baked in: vtolgen_derive does nothing). */
#include "vtolgen_generated.h"

int {name}(const vtolgen_real **arg, vtolgen_real **res, int *iw, vtolgen_real *w, int mem);

void vtolgen_derive(const vtolgen_config *cfg, vtolgen_derived *par)
{{
  (void)cfg;
  (void)par;
}}

void vtolgen_controller(const vtolgen_state *x, const vtolgen_estimates *est,
                        const vtolgen_reference *ref, const vtolgen_derived *par,
                        vtolgen_outputs *out)
{{
  const vtolgen_real *arg[3];
  vtolgen_real *res[1];
  vtolgen_real w[{sz_w}];
  (void)par;
  arg[0] = (const vtolgen_real *)(const void *)x;
  arg[1] = (const vtolgen_real *)(const void *)est;
  arg[2] = (const vtolgen_real *)(const void *)ref;
  res[0] = (vtolgen_real *)(void *)out;
  {name}(arg, res, 0, w, 0);
}}
"""


def casadi_codegen_sources(cfg, form, precision):
    """[C of CasADi's code generator, wrapper] for form 'plain' (explicit f/g) or 'step'."""
    import casadi as ca

    from vtolgen.derive.generate import derivation_hash

    from vtolgen.verify.bindings.backends import casadi_functions
    name = f"casadi_{form}"
    par = np.asarray(casadi_functions(cfg.n)[0](cfg.vector())).reshape(-1)
    key = hashlib.sha256((derivation_hash() + ca.__version__ + form + precision
                          + repr(par.tolist()) + str(cfg.n)).encode()).hexdigest()[:16]
    d = BENCH_DIR / "src" / f"{name}-{precision}-{key}"
    src, wrap = d / f"{name}.c", d / f"{name}_wrap.c"
    if src.exists() and wrap.exists():
        return [src, wrap]
    inputs, s, out = chain.build_chain(cfg.n)
    out = dict(out)
    if form == "plain":
        out["torque"], out["theta2_dot"] = s["torque_explicit"], s["theta2_dot_explicit"]
    expr = ca.substitute(OUT.flatten_sx(out), inputs["par"][0], ca.DM(par))
    fn = ca.Function(name, [inputs["x"][0], inputs["est"][0], inputs["ref"][0]], [expr],
                     {"cse": True})
    d.mkdir(parents=True, exist_ok=True)
    tmp = d / "tmp"
    tmp.mkdir(exist_ok=True)
    real = "float" if precision == "float" else "double"
    cg = ca.CodeGenerator(f"{name}.c", {"with_header": False, "casadi_real": real,
                                        "casadi_int": "int"})
    cg.add(fn)
    cwd = os.getcwd()
    try:
        os.chdir(tmp)
        cg.generate()
    finally:
        os.chdir(cwd)
    text = (tmp / f"{name}.c").read_text()
    if precision == "float":
        text = casadi_float_source(text)
    _write_if_changed(wrap, CASADI_WRAPPER.format(name=name, sz_w=max(fn.sz_w(), 1)))
    src.write_text(text)
    shutil.rmtree(tmp)
    return [src, wrap]


@dataclass
class Impl:
    key: str
    label: str
    strict: bool          # our own C: strict warnings; CasADi's output: -w
    targets: tuple        # "controller", "runtime"

    def sources(self, cfg, precision):
        if self.key == "generated":
            return [generated_dir() / "vtolgen_controller.c", generated_dir() / "vtolgen_derive.c"]
        if self.key == "handc":
            return [HANDC / "vtolgen_handc.c"]
        if self.key == "null":
            return [HANDC / "bench_null.c"]
        if self.key.startswith("symforce_"):   # SymForce's C++ + its wrapper; the derived
            from .symforce import generate as sf_gen   # constants from the generated vtolgen_derive
            return (sf_gen.sources(cfg, self.key.split("_", 1)[1])[1:]
                    + [generated_dir() / "vtolgen_derive.c"])
        return casadi_codegen_sources(cfg, self.key.split("_", 1)[1], precision)

    def defines(self):
        return ["-DVTOLGEN_HANDC_AS_GENERATED"] if self.key == "handc" else []


IMPLS = {i.key: i for i in [
    Impl("generated", "generated (vtolgen)", True, ("controller", "runtime")),
    Impl("handc", "hand-written C", True, ("controller", "runtime")),
    Impl("casadi_plain", "plain CasADi codegen, gains baked", False, ("controller",)),
    Impl("casadi_step", "CasADi codegen of vtolgen's step form, gains baked", False, ("controller",)),
    Impl("null", "empty controller (harness)", True, ("controller",)),
]}


def symforce_available():
    """The SymForce peer needs the optional `bench` extra (pyproject.toml; `make venv`)."""
    try:
        import symforce  # noqa: F401
    except ImportError:
        return False
    return True


if symforce_available():   # before the empty controller, which stays last
    _null = IMPLS.pop("null")
    IMPLS["symforce_runtime"] = Impl("symforce_runtime",
                                     "SymForce codegen, derived constants as inputs", False,
                                     ("controller",))
    IMPLS["symforce_baked"] = Impl("symforce_baked", "SymForce codegen, gains baked", False,
                                   ("controller",))
    IMPLS["null"] = _null
PEERS = [k for k in IMPLS if k not in ("generated", "null")]
RUNTIME_GAIN_PEERS = [k for k in PEERS if k in ("handc", "symforce_runtime")]


# --- compiling ------------------------------------------------------------------------------

def _headers(include):
    return sorted({p for i in include for p in Path(i).glob("*.h")})


def compile_object(cc, flags, src, include, outdir):
    """Compile src to an object under outdir, cached on compiler, flags, source and headers."""
    flags = list(flags) + [f"-I{i}" for i in include]
    h = hashlib.sha256(" ".join([cc] + flags).encode())
    for p in [Path(src)] + _headers(include):
        h.update(str(p).encode() + p.read_bytes())
    obj = Path(outdir) / f"{Path(src).stem}-{h.hexdigest()[:16]}.o"
    if not obj.exists():
        obj.parent.mkdir(parents=True, exist_ok=True)
        tmp = obj.with_suffix(f".tmp{os.getpid()}-{threading.get_ident()}.o")
        _run([cc, *flags, "-c", src, "-o", tmp], cwd=tmp.parent)
        su = tmp.with_suffix(".su")
        if su.exists():
            su.replace(obj.with_suffix(".su"))
        tmp.replace(obj)
    return obj


class Builder:
    """Builds the harness binaries (host) and ELF images (Cortex-M4F) of every implementation."""

    def __init__(self, cfg, settings, runtime=True, headings=False):
        """runtime=False: for controller images only (the runtime harness's states are then
        the cases as drawn, unchecked); headings: cases with a heading (bench_cases); both for
        verify/bench/variants.py."""
        self.cfg, self.settings = cfg, settings
        self.cases = bench_cases(cfg, settings, headings)
        # the QEMU harness runs 3 N steps, callgrind at most 2 N
        self.rt_cases = (steady_runtime_cases(cfg, self.cases, 3 * settings.ncases) if runtime
                         else self.cases)
        text = cases_header(cfg, self.cases, self.rt_cases)
        key = hashlib.sha256(text.encode()).hexdigest()[:12]
        self.case_dir = BENCH_DIR / f"cases-{key}"
        _write_if_changed(self.case_dir / "bench_cases.h", text)
        self.host_cc = cbuild.compiler()

    def _impl_objects(self, cc, base, impl, precision, outdir):
        from .symforce import build as sf_build
        objs = []
        for src in impl.sources(self.cfg, precision):
            if sf_build.is_cpp(src):   # the SymForce peer: C++ (same optimisation and CPU flags)
                cxx = sf_build.ARM_CXX if cc == ARM_CC else sf_build.host_cxx()
                objs.append(compile_object(cxx, base + sf_build.cxx_flags(), src,
                                           [generated_dir(), Path(src).parent], outdir))
                continue
            flags = base + (cbuild.STRICT if impl.strict else ["-std=c99", "-w"]) + impl.defines()
            objs.append(compile_object(cc, flags, src, [generated_dir(), HANDC, Path(src).parent], outdir))
        return objs

    @staticmethod
    def _linker(cc, objs):
        """The C++ driver when an object is C++ (its run-time support), else the C compiler."""
        from .symforce import build as sf_build
        if not any(o.stem.startswith("symforce_") for o in objs):
            return cc
        return sf_build.ARM_CXX if cc == ARM_CC else sf_build.host_cxx()

    def host_binary(self, impl, target, precision):
        outdir = BENCH_DIR / "host"
        base = HOST_OPT + cbuild.precision_flags(precision)
        objs = self._impl_objects(self.host_cc, base, impl, precision, outdir)
        inc = [generated_dir(), RUNTIME, HANDC, self.case_dir]
        hflags = cbuild.STRICT + base + (["-DBENCH_RUNTIME"] if target == "runtime" else [])
        objs.append(compile_object(self.host_cc, hflags, HANDC / "bench_host.c", inc, outdir))
        if target == "runtime":
            objs.append(compile_object(self.host_cc, cbuild.STRICT + base,
                                       RUNTIME / "vtolgen_runtime.c", [generated_dir(), RUNTIME], outdir))
        exe = outdir / f"bench-{impl.key}-{target}-{precision}-{self._key(objs)}"
        if not exe.exists():
            _run([self._linker(self.host_cc, objs), *map(str, objs), "-o", exe, "-lm"])
        return exe

    @staticmethod
    def _key(objs):
        return hashlib.sha256("".join(str(o) for o in objs).encode()).hexdigest()[:12]

    def arm_image(self, impl, target):
        """(ELF path, {role: [objects]}) for the float build on the Cortex-M4F."""
        outdir = BENCH_DIR / "arm"
        base = ARM_CPU + ARM_OPT + ["-fstack-usage", "-DVTOLGEN_FLOAT"]
        roles = {"controller": self._impl_objects(ARM_CC, base, impl, "float", outdir)}
        inc = [generated_dir(), RUNTIME, HANDC, ARM_RT, self.case_dir]
        hflags = cbuild.STRICT + base + (["-DBENCH_RUNTIME"] if target == "runtime" else [])
        roles["harness"] = [
            compile_object(ARM_CC, hflags, HANDC / "arm" / "bench_arm.c", inc, outdir),
            compile_object(ARM_CC, ["-std=c99"] + base, ARM_RT / "startup.c", [ARM_RT], outdir),
            compile_object(ARM_CC, ["-std=c99"] + base, ARM_RT / "semihost.c", [ARM_RT], outdir)]
        if target == "runtime":
            roles["runtime"] = [compile_object(ARM_CC, cbuild.STRICT + base,
                                               RUNTIME / "vtolgen_runtime.c", [generated_dir(), RUNTIME],
                                               outdir)]
        objs = [o for v in roles.values() for o in v]
        elf = outdir / f"bench-{impl.key}-{target}-{self._key(objs)}.elf"
        if not elf.exists():
            _run([self._linker(ARM_CC, objs), *ARM_CPU, *ARM_OPT, "-nostartfiles", "-T", ARM_RT / "mps2_an386.ld",
                  *map(str, objs), "-o", elf, "--specs=nano.specs", "-lm", "-lc", "-lgcc"])
        return elf, roles
