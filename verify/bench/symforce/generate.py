"""SymForce's code generation of the chain of chain_sf.py, for `vtolgen bench`.

sources(cfg, form, precision) writes (cached under build/bench/src/) and returns:
  symforce_<form>.h          SymForce's own C++ (Codegen + CppConfig: header-only, templated on
                             the scalar, Eigen fixed-size matrices, its CSE), untouched;
  symforce_<form>_wrap.cpp   the generated C API around it (extern "C" vtolgen_controller; the
                             packed input structs viewed as Eigen fixed-size vectors, no copy).
form 'runtime': the derived constants are an input (the 73 numbers of vtolgen_derived, as the
generated controller reads them: the fair comparison; vtolgen_derive is the generated
one, linked beside it); form 'baked': the config's derived constants substituted before
code generation.
The header is the same for float and double (a template); the wrapper picks vtolgen_real.
"""
import hashlib
import json
import time
from pathlib import Path

import numpy as np

from vtolgen.paths import BUILD
from vtolgen.derive import chain
from vtolgen.derive.params import DERIVED

SRC_DIR = BUILD / "bench" / "src"
HERE = Path(__file__).resolve().parent

WRAPPER = """\
// symforce_{form}_wrap.cpp — written by verify/bench/symforce/generate.py: the generated C API
// around SymForce's generated function {ns}::{fn} ({what}).
#include <Eigen/Core>

extern "C" {{
#include "vtolgen_generated.h"
}}
#include "symforce_{form}.h"

namespace {{
template <int N>
using Vec = Eigen::Matrix<vtolgen_real, N, 1>;
// the packed structs of the generated API are N vtolgen_real in a row, as the (unaligned,
// non-vectorised: no size here is a multiple of 16 bytes) Eigen fixed-size vectors are
static_assert(sizeof(Vec<VTOLGEN_STATE_SIZE>) == sizeof(vtolgen_state), "layout");
static_assert(sizeof(Vec<VTOLGEN_ESTIMATES_SIZE>) == sizeof(vtolgen_estimates), "layout");
static_assert(sizeof(Vec<VTOLGEN_REFERENCE_SIZE>) == sizeof(vtolgen_reference), "layout");
static_assert(sizeof(Vec<VTOLGEN_DERIVED_SIZE>) == sizeof(vtolgen_derived), "layout");
static_assert(sizeof(Vec<VTOLGEN_OUTPUTS_SIZE>) == sizeof(vtolgen_outputs), "layout");
}}  // namespace

extern "C" void vtolgen_controller(const vtolgen_state *x, const vtolgen_estimates *est,
                                   const vtolgen_reference *ref, const vtolgen_derived *par,
                                   vtolgen_outputs *out)
{{
  {call}
}}
"""


def _key(form, n, par_values):
    """The cache key of generated SymForce sources: this folder's sources, SymForce's version,
    the form, n, the baked values, and the derived-constants layout the wrapper indexes (a
    field added to vtolgen_derived moves the offsets the wrapper was written with)."""
    import symforce
    h = hashlib.sha256()
    for p in sorted(HERE.glob("*.py")):
        h.update(p.read_bytes())
    h.update(repr(sorted(param_offsets().items())).encode())
    h.update(f"{symforce.__version__} {form} {n} {list(par_values) if par_values is not None else ''}"
             .encode())
    return h.hexdigest()[:16]


def param_offsets():
    return {f.name: (DERIVED.offsets[f.name], f.size) for f in DERIVED.fields}


def derived_values(cfg):
    """The derived constants of cfg (derive's derived constants, in double)."""
    from vtolgen.verify.bindings.backends import casadi_functions
    return np.asarray(casadi_functions(cfg.n)[0](cfg.vector())).reshape(-1)


def sources(cfg, form, precision=None):
    """[header, wrapper] of form 'runtime' or 'baked' (see the module doc). precision is not
    used (the header is a template): it is accepted for the bench's source interface."""
    if form not in ("runtime", "baked"):
        raise ValueError(form)
    vals = derived_values(cfg) if form == "baked" else None
    d = SRC_DIR / f"symforce-{form}-{_key(form, cfg.n, vals)}"
    hdr, wrap = d / f"symforce_{form}.h", d / f"symforce_{form}_wrap.cpp"
    if hdr.exists() and wrap.exists():
        return [hdr, wrap]
    info = generate(d, form, cfg.n, vals)
    (d / "generation.json").write_text(json.dumps(info, indent=1) + "\n")
    return [hdr, wrap]


def generation_info(cfg, form):
    srcs = sources(cfg, form)
    return json.loads((srcs[0].parent / "generation.json").read_text())


def generate(outdir, form, n, par_values=None):
    """Run SymForce's Codegen on the two functions of the chain (chain_sf: the stage values,
    then the outputs from the inputs and the stage values); one header with both. Returns
    {"seconds", "symbolic_seconds", "stage_values"}."""
    from . import chain_sf  # first: it sets SymForce's symbolic API and epsilon
    import symforce.symbolic as sf
    from symforce import codegen
    from symforce.values import Values
    t0 = time.time()
    xs = [sf.Symbol(f"x{i}") for i in range(chain.STATE.size)]
    es = [sf.Symbol(f"e{i}") for i in range(chain.ESTIMATES.size)]
    rs = [sf.Symbol(f"r{i}") for i in range(chain.REFERENCE.size)]
    ps = [sf.Symbol(f"p{i}") for i in range(DERIVED.size)]
    par = ps if par_values is None else [sf.Float(float(v)) for v in par_values]
    ys_val = chain_sf.stage_values(xs, es, rs, par, param_offsets(), n)
    out, ys = chain_sf.outputs(xs, es, rs, par, param_offsets(), n)
    if len(out) != chain.STEP_OUTPUTS.size or len(ys) != len(ys_val):
        raise AssertionError(f"{len(out)} outputs, {len(ys)} stage values")
    t_sym = time.time() - t0
    outdir = Path(outdir)
    outdir.mkdir(parents=True, exist_ok=True)
    texts, names = [], []
    for part, outputs, extra in (("stages", ys_val, []), ("outputs", out, ys)):
        inputs = Values(x=sf.Matrix(xs), est=sf.Matrix(es), ref=sf.Matrix(rs))
        if par_values is None:
            inputs["par"] = sf.Matrix(ps)
        if extra:
            inputs["y"] = sf.Matrix(extra)
        name = f"symforce_{form}_{part}"
        cg = codegen.Codegen(inputs=inputs, outputs=Values(res=sf.Matrix(outputs)),
                             config=codegen.CppConfig(), name=name, return_key=None)
        res = cg.generate_function(output_dir=outdir / "sf", skip_directory_nesting=True,
                                   namespace="vtolgen_sf")
        gen = [Path(p) for p in res.generated_files if str(p).endswith(".h")]
        if len(gen) != 1:
            raise AssertionError(f"SymForce wrote {res.generated_files}")
        texts.append(gen[0].read_text())
        names.append("".join(w.capitalize() for w in name.split("_")))
    ny = len(ys)
    a = ("*reinterpret_cast<const Vec<VTOLGEN_STATE_SIZE> *>(x), "
         "*reinterpret_cast<const Vec<VTOLGEN_ESTIMATES_SIZE> *>(est), "
         "*reinterpret_cast<const Vec<VTOLGEN_REFERENCE_SIZE> *>(ref), ")
    if par_values is None:
        a += "*reinterpret_cast<const Vec<VTOLGEN_DERIVED_SIZE> *>(par), "
        call = ""
    else:
        call = "(void)par;\n  "
    call += (f"Vec<{ny}> y;\n  vtolgen_sf::{names[0]}<vtolgen_real>({a}&y);\n  "
             f"vtolgen_sf::{names[1]}<vtolgen_real>({a}y, "
             f"reinterpret_cast<Vec<VTOLGEN_OUTPUTS_SIZE> *>(out));")
    what = "derived constants as an input" if par_values is None else "derived constants baked in"
    (outdir / f"symforce_{form}.h").write_text("\n".join(texts))
    (outdir / f"symforce_{form}_wrap.cpp").write_text(
        WRAPPER.format(form=form, ns="vtolgen_sf", fn=" and ".join(names), what=what, call=call))
    return {"seconds": time.time() - t0, "symbolic_seconds": t_sym, "stage_values": ny}
