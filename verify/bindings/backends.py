"""Two ways to evaluate the controller chain: the CasADi Function (symbolic, double) and the
generated C (double or float) through ctypes. Both take and return flat float64 vectors in
the layouts of derive/ (STATE, ESTIMATES, REFERENCE -> OUTPUTS), so they compare one-to-one.
"""
import ctypes
import functools
import json
from pathlib import Path

import casadi as ca
import numpy as np

from vtolgen import validation
from vtolgen.paths import GENERATED
from vtolgen.derive import chain, units
from vtolgen.derive.generate import build_functions
from vtolgen.derive.params import derived_layout

from vtolgen.verify.bindings.cbuild import generated_sources, shared_library


# c_1 / g or u_t / g at or below this is the extraction singularity (13) in double: `vtolgen eval`
# reports it as singular and the simulator stops there (one definition: vtolgen.validation,
# the runtime's VTOLGEN_RT_SINGULAR_TOL)
SINGULAR_TOL = validation.SINGULAR_TOL["double"]


@functools.lru_cache(maxsize=4)
def casadi_functions(n, drag=False):
    """(params: config -> params, controller: x, est, ref, params -> flat OUTPUTS); drag: the
    drag extension's build (its config input is Config.generated_vector())."""
    derived_fn, ctrl_fn, sig_fn = build_functions(n, drag=drag)
    x, est, ref, par = (ca.SX.sym(k, ctrl_fn.fn.size1_in(i))
                        for i, k in enumerate(("x", "est", "ref", "par")))
    step = chain.STEP_OUTPUTS.unflatten_sx(ctrl_fn.fn(x, est, ref, par))
    sig = chain.SIGNALS.unflatten_sx(sig_fn.fn(x, est, ref, par))
    both = chain.OUTPUTS.flatten_sx({**step, **sig})
    return derived_fn.fn, ca.Function("vtolgen_all_outputs", [x, est, ref, par], [both])


class CasadiBackend:
    name = "casadi"

    def __init__(self, cfg):
        self.derived_fn, self.ctrl_fn = casadi_functions(cfg.n, cfg.drag is not None)
        self.par = np.asarray(self.derived_fn(cfg.generated_vector())).reshape(-1)

    def evaluate(self, x, est, ref):
        return np.asarray(self.ctrl_fn(x, est, ref, self.par)).reshape(-1)


def generated_manifest(generated=None):
    return json.loads((Path(generated or GENERATED) / "manifest.json").read_text())


class CBackend:
    """The generated C, compiled as a shared library, called through ctypes. generated: the
    folder of a `vtolgen generate --out DIR` (default: the committed generated/); a config it
    cannot run (another n, another derive/) is refused (vtolgen/validation.py)."""
    name = "c"

    def __init__(self, cfg, precision="double", generated=None):
        gdir = Path(generated or GENERATED)
        man = validation.check_generated(cfg, gdir, "the c backend")
        drag = bool(man.get("extensions", {}).get("drag"))
        self.precision = precision
        self.dtype = np.float32 if precision == "float" else np.float64
        self.lib = ctypes.CDLL(str(shared_library(generated_sources(gdir), precision,
                                                  include=[gdir])))
        ptr = np.ctypeslib.ndpointer(self.dtype, flags="C_CONTIGUOUS")
        for name in ("vtolgen_controller", "vtolgen_controller_signals"):
            getattr(self.lib, name).argtypes = [ptr] * 5
            getattr(self.lib, name).restype = None
        self.lib.vtolgen_derive.argtypes = [ptr] * 2
        self.lib.vtolgen_derive.restype = None
        self.par = np.zeros(derived_layout(drag).size, self.dtype)
        self.lib.vtolgen_derive(np.ascontiguousarray(cfg.generated_vector(), self.dtype), self.par)
        self.out = np.zeros(chain.STEP_OUTPUTS.size, self.dtype)
        self.sig = np.zeros(chain.SIGNALS.size, self.dtype)

    def step(self, x, est, ref):
        """vtolgen_controller only: the flat STEP_OUTPUTS vector (float64)."""
        c = lambda a: np.ascontiguousarray(a, self.dtype)
        self.lib.vtolgen_controller(c(x), c(est), c(ref), self.par, self.out)
        return self.out.astype(np.float64)

    def evaluate(self, x, est, ref):
        """Both generated functions: the flat OUTPUTS vector (float64)."""
        c = lambda a: np.ascontiguousarray(a, self.dtype)
        xs, es, rs = c(x), c(est), c(ref)
        self.lib.vtolgen_controller(xs, es, rs, self.par, self.out)
        self.lib.vtolgen_controller_signals(xs, es, rs, self.par, self.sig)
        vals = {**chain.STEP_OUTPUTS.unpack(self.out), **chain.SIGNALS.unpack(self.sig)}
        return chain.OUTPUTS.pack(vals)


class UnitBackend:
    """A backend of the length-unit extension (derive/units.py): the controller of a config
    with a [gains] saturation_width c evaluated in the unit c (the config converted,
    units.in_flight_unit; the state, estimates and reference divided by c^e on the way in,
    the outputs multiplied on the way out), as runtime/vtolgen_units.h runs it. Inputs and
    outputs in the config's unit (SI), like any backend."""

    def __init__(self, inner, c):
        self.inner, self.unit = inner, units.LengthUnit(c)
        self.name = inner.name
        self.precision = getattr(inner, "precision", "double")

    def _in(self, x, est, ref):
        u = self.unit
        return u.state_in(x), u.estimates_in(est), u.reference_in(ref)

    def step(self, x, est, ref):
        return self.unit.outputs_out(self.inner.step(*self._in(x, est, ref)), chain.STEP_OUTPUTS)

    def evaluate(self, x, est, ref):
        return self.unit.outputs_out(self.inner.evaluate(*self._in(x, est, ref)), chain.OUTPUTS)


def make_backend(cfg, backend="c", precision="double", generated=None):
    """A backend by name for cfg; a config with a [gains] saturation_width (the length-unit
    extension) gets the backend of its flight unit behind UnitBackend."""
    c = units.flight_unit(cfg)
    if c != 1.0:
        return UnitBackend(make_backend(units.in_flight_unit(cfg), backend, precision,
                                        generated), c)
    if backend == "casadi":
        if precision != "double":
            raise ValueError("the casadi backend evaluates in double only")
        return CasadiBackend(cfg)
    if backend == "c":
        return CBackend(cfg, precision, generated)
    raise ValueError(f"unknown backend {backend!r} (c or casadi)")


def fieldwise_rel_err(y, ref, layout=chain.STEP_OUTPUTS):
    """Per field of `layout`: ||y - ref||_inf / ||ref||_inf (norm-wise relative error) of two flat
    vectors (a float each), or of two (size x columns) arrays column by column (an array each:
    one column per state); the one comparison the tests and the bench use."""
    y, ref = np.asarray(y, np.float64), np.asarray(ref, np.float64)
    out = {}
    for f in layout.fields:
        o = layout.offsets[f.name]
        d = np.max(np.abs(y[o:o + f.size] - ref[o:o + f.size]), axis=0)
        s = np.max(np.abs(ref[o:o + f.size]), axis=0)
        with np.errstate(divide="ignore", invalid="ignore"):
            e = np.where(s > 0, d / s, np.where(d == 0, 0.0, np.inf))
        out[f.name] = float(e) if e.ndim == 0 else e
    return out
