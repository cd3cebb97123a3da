"""The generated derivation (vtolgen_derive) over the whole range of valid configs: it runs
once at init on config values of any magnitude, so no product of two independent divisors may
stand in for their reciprocals there (the step pairs them; its divisors are bounded). A config
with a tiny Gamma_v (det 1e-36) and a tiny eps_alpha (k_alpha's divisor ~1e-12) is valid and
representable in float; its derived constants in the float build agree with double."""
import re

import numpy as np

from vtolgen.derive import config as config_mod
from vtolgen.derive.generate import build_functions
from vtolgen.paths import CONFIGS
from vtolgen.verify.bindings.runtime import Runtime


def small_values_config(tmp_path):
    text = (CONFIGS / "default.toml").read_text()
    text = re.sub(r"(?m)^k1 = \S+", "k1 = 1.75e-12", text)    # K_p = k1 Gamma_v^-1 = 1.75 I
    text = re.sub(r"(?ms)^Gamma_v = \[\[.*?\]\]",
                  "Gamma_v = [[1e-12, 0.0, 0.0], [0.0, 1e-12, 0.0], [0.0, 0.0, 1e-12]]", text)
    text = re.sub(r"(?m)^eps_alpha = \S+", "eps_alpha = 1e-7", text)
    p = tmp_path / "small.toml"
    p.write_text(text)
    return config_mod.load(p)


def test_derivation_pairs_no_reciprocals():
    derive_fn = build_functions(1)[0]
    assert derive_fn.name == "vtolgen_derive" and not derive_fn.paired


def test_small_but_valid_config_derives_alike_in_float_and_double(tmp_path):
    cfg = small_values_config(tmp_path)
    bars = {p: Runtime(cfg, p).mu_d3_bar for p in ("double", "float")}
    print("(59) mu_d3_bar, double / float:", bars)
    assert np.isfinite(bars["float"])
    assert abs(bars["float"] - bars["double"]) <= 1e-6 * abs(bars["double"])
