"""Config TOML: every malformed input names its key; the default config loads."""
import re

import pytest

from vtolgen.paths import DEFAULT_CONFIG
from vtolgen.derive import config as config_mod


def variant(tmp_path, old, new):
    """The default config with its first line that starts with `old` (a key name followed by
    ' =', or a section header) replaced by `new` (the rest of that line is dropped)."""
    text = DEFAULT_CONFIG.read_text()
    pattern = re.compile(r"^" + re.escape(old) + r"(?=\s|=|$).*$", re.M)
    assert pattern.search(text), old
    p = tmp_path / "c.toml"
    p.write_text(pattern.sub(new.replace("\\", "\\\\"), text, count=1))
    return p


@pytest.mark.parametrize("old, new, named", [
    ("mass", "mass = \"one\"", "vehicle.mass"),
    ("mass", "", "missing key vehicle.mass"),
    ("k1", "k1 = 2.0\nk2 = 1.0", "unknown key gains.k2"),
    ("n", "n = 1.5", "projection.n"),
    ("n", "n = -1", "projection.n"),
    ("coupling", "coupling = 0", "plant.coupling"),
    ("disturbance_force", "disturbance_force = [0.6, -0.4]", "plant.disturbance_force"),
    ("delta_r", "delta_r = nan", "bounds.delta_r"),
    ("Gamma_v", "Gamma_v = [[1.0, 0.0], [0.0, 1.0]]", "gains.Gamma_v"),
    ("[bounds]", "[bound]", "unknown section [bound]"),
    ("mass", "mass = 1.0 =", "invalid TOML"),
])
def test_bad_keys_are_named(tmp_path, old, new, named):
    with pytest.raises(config_mod.ConfigError) as e:
        config_mod.load(variant(tmp_path, old, new))
    assert named in str(e.value)


def test_default_config_loads():
    cfg = config_mod.load(DEFAULT_CONFIG)
    assert cfg.vector().shape == (config_mod.CONFIG.size,) and cfg.n >= 0


def test_eps_alpha_one_number_is_the_papers_single_margin(tmp_path):
    """eps_alpha = x (the paper's one epsilon_alpha) reads as [x, x, x]: the same CONFIG
    vector as the per-estimate form, so the same derived constants and outputs, bit for bit."""
    one = config_mod.load(variant(tmp_path, "eps_alpha", "eps_alpha = 0.3"))
    three = config_mod.load(variant(tmp_path, "eps_alpha", "eps_alpha = [0.3, 0.3, 0.3]"))
    assert one.values["eps_alpha"].tolist() == [0.3, 0.3, 0.3]
    assert one.vector().tobytes() == three.vector().tobytes()
    for bad in ("eps_alpha = [0.3, nan, 0.1]", "eps_alpha = [0.3, 0.1]", "eps_alpha = inf"):
        with pytest.raises(config_mod.ConfigError) as e:
            config_mod.load(variant(tmp_path, "eps_alpha", bad))
        assert "projection.eps_alpha" in str(e.value)


def test_each_projection_uses_its_own_margin(tmp_path):
    """k_alpha_i of (24) at (delta_i, eps_alpha[i]): theta1_hat (51) at delta_a + k_theta,
    theta2_hat (69) at delta_a, theta3_hat (70) at delta_b; with one margin, the paper's (24)
    with that margin for all three (the independent transcription's formula)."""
    import numpy as np
    from vtolgen import validation
    from vtolgen.derive.params import DERIVED
    from vtolgen.verify.paper.transcription import k_alpha_24
    for text in ("eps_alpha = 0.3", "eps_alpha = [0.25, 0.7, 0.004]"):
        cfg = config_mod.load(variant(tmp_path, "eps_alpha", text))
        v, e = cfg.values, cfg.values["eps_alpha"]
        par = DERIVED.unpack(validation.derived_constants(v, cfg.n))
        radii = (v["delta_a"] + v["k_theta"], v["delta_a"], v["delta_b"])
        for i, d in enumerate(radii):
            assert par[f"k_alpha{i + 1}"] == pytest.approx(k_alpha_24(d, e[i], cfg.n), rel=1e-14)
        others = [k_alpha_24(d, e[(i + 1) % 3], cfg.n) for i, d in enumerate(radii)]
        if len(set(e.tolist())) == 3:   # a swapped margin would be caught
            assert all(abs(par[f"k_alpha{i + 1}"] / o - 1) > 1e-3 for i, o in enumerate(others))
    assert all(np.all(np.isfinite(x)) for x in par.values())
