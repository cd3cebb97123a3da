"""Config TOML: every malformed input names its key; the default config loads."""
import pytest

from vtolgen import DEFAULT_CONFIG
from vtolgen.derive import config as config_mod


def variant(tmp_path, old, new):
    text = DEFAULT_CONFIG.read_text()
    assert old in text
    p = tmp_path / "c.toml"
    p.write_text(text.replace(old, new, 1))
    return p


@pytest.mark.parametrize("old, new, named", [
    ("mass = 1.0", "mass = \"one\"", "vehicle.mass"),
    ("mass = 1.0", "", "missing key vehicle.mass"),
    ("k1 = 2.0", "k1 = 2.0\nk2 = 1.0", "unknown key gains.k2"),
    ("n = 1 ", "n = 1.5 ", "projection.n"),
    ("n = 1 ", "n = -1 ", "projection.n"),
    ("coupling = false", "coupling = 0", "plant.coupling"),
    ("disturbance_force = [0.6, -0.4, 0.2]", "disturbance_force = [0.6, -0.4]", "plant.disturbance_force"),
    ("delta_r = 1.5", "delta_r = nan", "bounds.delta_r"),
    ("Gamma_v = [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]]",
     "Gamma_v = [[1.0, 0.0], [0.0, 1.0]]", "gains.Gamma_v"),
    ("[bounds]", "[bound]", "unknown section [bound]"),
    ("mass = 1.0", "mass = 1.0 =", "invalid TOML"),
])
def test_bad_keys_are_named(tmp_path, old, new, named):
    with pytest.raises(config_mod.ConfigError) as e:
        config_mod.load(variant(tmp_path, old, new))
    assert named in str(e.value)


def test_default_config_loads():
    cfg = config_mod.load(DEFAULT_CONFIG)
    assert cfg.vector().shape == (config_mod.CONFIG.size,) and cfg.n >= 0
