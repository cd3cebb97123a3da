"""Two ways to evaluate the controller chain: the CasADi Function (symbolic, double) and the
generated C (double or float) through ctypes. Both take and return flat float64 vectors in
the layouts of derive/ (STATE, ESTIMATES, REFERENCE -> OUTPUTS), so they compare one-to-one.
"""
import ctypes
import functools
import json

import casadi as ca
import numpy as np

from vtolgen import GENERATED
from vtolgen.derive import chain
from vtolgen.derive.generate import build_functions
from vtolgen.derive.params import CONFIG, PARAMS

from .cbuild import generated_sources, shared_library


@functools.lru_cache(maxsize=4)
def casadi_functions(n):
    params_fn, ctrl_fn = build_functions(n)
    return params_fn.fn, ctrl_fn.fn


class CasadiBackend:
    name = "casadi"

    def __init__(self, cfg):
        self.params_fn, self.ctrl_fn = casadi_functions(cfg.n)
        self.par = np.asarray(self.params_fn(cfg.vector())).reshape(-1)

    def evaluate(self, x, est, ref):
        return np.asarray(self.ctrl_fn(x, est, ref, self.par)).reshape(-1)


def generated_manifest():
    return json.loads((GENERATED / "manifest.json").read_text())


class CBackend:
    """The generated C, compiled as a shared library, called through ctypes."""
    name = "c"

    def __init__(self, cfg, precision="double"):
        n_gen = generated_manifest()["projection_n"]
        if cfg.n != n_gen:
            raise ValueError(f"{cfg.path}: projection.n = {cfg.n} but generated/ was made for "
                             f"n = {n_gen}; change generated n with `make generate`")
        self.precision = precision
        self.dtype = np.float32 if precision == "float" else np.float64
        self.lib = ctypes.CDLL(str(shared_library(generated_sources(), precision)))
        ptr = np.ctypeslib.ndpointer(self.dtype, flags="C_CONTIGUOUS")
        self.lib.vtolgen_controller.argtypes = [ptr] * 5
        self.lib.vtolgen_controller.restype = None
        self.lib.vtolgen_params_derive.argtypes = [ptr] * 2
        self.lib.vtolgen_params_derive.restype = None
        self.par = np.zeros(PARAMS.size, self.dtype)
        self.lib.vtolgen_params_derive(np.ascontiguousarray(cfg.vector(), self.dtype), self.par)
        self.out = np.zeros(chain.OUTPUTS.size, self.dtype)

    def evaluate(self, x, est, ref):
        c = lambda a: np.ascontiguousarray(a, self.dtype)
        self.lib.vtolgen_controller(c(x), c(est), c(ref), self.par, self.out)
        return self.out.astype(np.float64)


def make_backend(cfg, backend="c", precision="double"):
    if backend == "casadi":
        if precision != "double":
            raise ValueError("the casadi backend evaluates in double only")
        return CasadiBackend(cfg)
    if backend == "c":
        return CBackend(cfg, precision)
    raise ValueError(f"unknown backend {backend!r} (c or casadi)")
