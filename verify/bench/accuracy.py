"""Accuracy: float vs double of each output, and the agreement of every implementation with
the generated double, through ctypes."""
import ctypes

import numpy as np

from vtolgen.derive import chain
from vtolgen.derive.params import DERIVED

from vtolgen.verify.bindings import cbuild
from vtolgen.verify.bindings.random_cases import random_cases
from vtolgen.verify.bindings.backends import fieldwise_rel_err
from vtolgen.verify.bench.impls import generated_dir, HANDC, IMPLS, OUT

# --- ctypes: agreement and accuracy ----------------------------------------------------------

class StepLib:
    """An implementation compiled as a shared library, called through ctypes (generated API,
    or the vtolgen_handc_ names)."""

    def __init__(self, path, precision, prefix="vtolgen_"):
        self.lib = ctypes.CDLL(str(path))
        self.prefix = prefix
        self.dtype = np.float32 if precision == "float" else np.float64
        self.derive = getattr(self.lib, prefix + "derive")
        self.ctrl = getattr(self.lib, prefix + "controller")
        self.derive.argtypes = [ctypes.c_void_p] * 2
        self.ctrl.argtypes = [ctypes.c_void_p] * 5
        self.derive.restype = self.ctrl.restype = None
        self.par = np.zeros(DERIVED.size, self.dtype)
        self.out = np.zeros(OUT.size, self.dtype)

    def params(self, cfg, config_in_float=False):
        """Derive the constants from cfg; config_in_float: from the config rounded to float
        first (the config the float build sees: for the float-vs-double comparison)."""
        c = np.asarray(cfg.vector(), np.float64)
        if config_in_float:
            c = c.astype(np.float32).astype(np.float64)
        c = np.ascontiguousarray(c, self.dtype)
        self.derive(c.ctypes.data, self.par.ctypes.data)
        return self

    def step(self, x, est, ref):
        """The flat STEP_OUTPUTS (float64 copy)."""
        a = [np.ascontiguousarray(v, self.dtype) for v in (x, est, ref)]
        self.ctrl(a[0].ctypes.data, a[1].ctypes.data, a[2].ctypes.data, self.par.ctypes.data,
                  self.out.ctypes.data)
        return self.out.astype(np.float64)

    def evaluate(self, x, est, ref):
        """Step outputs and the split (65) f_Omega_d, g_Omega_d: the flat chain.OUTPUTS, as
        vtolgen.verify.bindings.backends.CBackend.evaluate returns them."""
        sig_fn = getattr(self.lib, self.prefix + "controller_signals")
        sig_fn.argtypes, sig_fn.restype = [ctypes.c_void_p] * 5, None
        sig = np.zeros(chain.SIGNALS.size, self.dtype)
        a = [np.ascontiguousarray(v, self.dtype) for v in (x, est, ref)]
        sig_fn(a[0].ctypes.data, a[1].ctypes.data, a[2].ctypes.data, self.par.ctypes.data,
               sig.ctypes.data)
        return chain.OUTPUTS.pack({**OUT.unpack(self.step(x, est, ref)),
                                   **chain.SIGNALS.unpack(sig.astype(np.float64))})


def step_library(cfg, impl_key, precision):
    impl = IMPLS[impl_key]
    if impl_key == "generated":
        path = cbuild.shared_library(cbuild.generated_sources(generated_dir()), precision,
                                     include=[generated_dir()])
        return StepLib(path, precision).params(cfg)
    if impl_key == "handc":
        return handc_library(cfg, precision)
    srcs = impl.sources(cfg, precision)
    if impl_key.startswith("symforce_"):
        from .symforce import build as sf_build
        return StepLib(sf_build.shared_library(srcs, precision, f"bench-{impl_key}",
                                               [generated_dir()]), precision).params(cfg)
    path = cbuild.shared_library(srcs, precision, include=[generated_dir(), srcs[0].parent],
                                 extra_flags=["-w"], tag=f"bench-{impl_key}")
    return StepLib(path, precision).params(cfg)


def handc_library(cfg, precision, printed_82=False):
    """The hand-written C (verify/bench/handc/) through ctypes; printed_82 builds the appendix's
    (82) as printed (k_v^2) instead of the corrected k_v."""
    flags = ["-DVTOLGEN_HANDC_PRINTED_82"] if printed_82 else []
    path = cbuild.shared_library([HANDC / "vtolgen_handc.c"], precision,
                                 include=[generated_dir(), HANDC], extra_flags=flags,
                                 tag="bench-handc" + ("-printed82" if printed_82 else ""))
    return StepLib(path, precision, "vtolgen_handc_").params(cfg)


def worst_fieldwise(pairs, layout=OUT):
    worst = {f.name: 0.0 for f in layout.fields}
    for y, ref in pairs:
        for k, e in fieldwise_rel_err(y, ref, layout).items():
            worst[k] = max(worst[k], e)
    return worst


def _rounded(case):
    return tuple(np.asarray(v, np.float32).astype(np.float64) for v in case)


def accuracy(cfg, settings, impl_keys):
    """float vs double and agreement with the generated double. The double reference of the
    float build is evaluated at the float-rounded inputs: state, estimates, reference and the
    config (the float build derives its constants from the config rounded to float), so the
    number is the arithmetic of the float build, not the rounding of its inputs."""
    states = random_cases(cfg, settings.accuracy_states, seed=settings.seed + 1)
    ref_lib = step_library(cfg, "generated", "double")
    res = {}
    for key in impl_keys:
        d, f = step_library(cfg, key, "double"), step_library(cfg, key, "float")
        d_r = step_library(cfg, key, "double").params(cfg, config_in_float=True)
        per_state = [fieldwise_rel_err(f.step(*_rounded(c)), d_r.step(*_rounded(c))) for c in states]
        float_err = {name: max(e[name] for e in per_state) for name in per_state[0]}
        state_worst = sorted(((max(e.values()), i, max(e, key=e.get)) for i, e in enumerate(per_state)),
                             reverse=True)
        agree = worst_fieldwise((d.step(*c), ref_lib.step(*c)) for c in states)
        res[key] = {"float_vs_double": float_err, "float_worst": max(float_err.values()),
                    # the three worst states: (error, index in the set, output)
                    "float_worst_states": state_worst[:3],
                    "float_median_state": float(np.median([w[0] for w in state_worst])),
                    "double_vs_generated": agree, "double_vs_generated_worst": max(agree.values())}
    gen_f = step_library(cfg, "generated", "float")
    unrounded = worst_fieldwise((gen_f.step(*c), ref_lib.step(*c)) for c in states)
    res["generated"]["float_vs_double_unrounded_inputs_worst"] = max(unrounded.values())
    # the double at the rounded state but the unrounded config (the measure before the config
    # was counted among the inputs)
    cfg_unrounded = worst_fieldwise((gen_f.step(*_rounded(c)), ref_lib.step(*_rounded(c)))
                                    for c in states)
    res["generated"]["float_vs_double_unrounded_config"] = cfg_unrounded
    res["generated"]["float_vs_double_unrounded_config_worst"] = max(cfg_unrounded.values())
    res["_states"] = len(states)
    return res


def preset_accuracy(cfg, settings):
    """Per preset of configs/: the generated controller's worst float-vs-double error per
    output over the accuracy states of that preset (the same measure as accuracy()). A preset
    whose projection order differs from the measured generation's (a `vtolgen bench
    --generated DIR` for another n) is measured with that n, and labelled so: the gains and
    vehicle are runtime inputs, n is the generation's. A preset with a saturation width (the
    length-unit extension) is measured as it flies: in its unit (units.in_flight_unit)."""
    import dataclasses

    from vtolgen.derive import config as config_mod, units
    from vtolgen.paths import CONFIGS
    out = {}
    for path in sorted(CONFIGS.glob("*.toml")):
        key = path.stem
        try:
            pc = units.in_flight_unit(config_mod.load(path))
        except config_mod.ConfigError as e:
            out[key] = {"error": str(e)}
            continue
        if pc.n != cfg.n:
            pc, key = dataclasses.replace(pc, n=cfg.n), f"{path.stem} (n = {cfg.n})"
        a = accuracy(pc, settings, ["generated"])["generated"]
        out[key] = {"float_vs_double": a["float_vs_double"], "float_worst": a["float_worst"],
                          "float_worst_states": a["float_worst_states"][:1]}
    return out
