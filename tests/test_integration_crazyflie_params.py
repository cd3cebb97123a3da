"""The Crazyflie glue's default parameters: `vtolgen export --config ... --out ... --function
vtolgen_cf_default_params --dt-max 0.01` (integrations/crazyflie/README.md, step 2). The C side
compiles and uses the header in `make crazyflie-glue`."""
import re
import subprocess
import sys
from pathlib import Path

from vtolgen.paths import CONFIGS
from vtolgen.derive import config
from vtolgen.derive.actuators import actuator_limits
from vtolgen.derive.params import CONFIG

VTOLGEN = Path(sys.executable).with_name("vtolgen")


def write(tmp_path, *extra):
    out = tmp_path / "vtolgen_cf_params.h"
    res = subprocess.run([str(VTOLGEN), "export", "--config", str(CONFIGS / "crazyflie.toml"),
                          "--out", str(out), "--function", "vtolgen_cf_default_params",
                          "--dt-max", "0.01", *extra], capture_output=True, text=True)
    return res, out


def test_header_has_every_field_and_no_plant(tmp_path):
    res, out = write(tmp_path)
    assert res.returncode == 0, res.stderr
    text = out.read_text()
    cfg = config.load(CONFIGS / "crazyflie.toml")
    vals = dict(re.findall(r"p->(\S+) = VTOLGEN_R\(([^)]*)\);", text))
    n_cfg = sum(f.size for f in CONFIG.fields)
    assert len(vals) == n_cfg + 3 + 5        # cfg, delta_r/rz, dt_max, the 5 limits
    assert float(vals["cfg.mass"]) == cfg.values["mass"]
    # one projection margin per estimate (24)
    assert [float(vals[f"cfg.eps_alpha[{i}]"]) for i in range(3)] == cfg.values["eps_alpha"].tolist()
    assert float(vals["dt_max"]) == 0.01
    assert float(vals["thrust_max"]) == actuator_limits(cfg).c_values()[1] > 0
    assert "static void vtolgen_cf_default_params(vtolgen_rt_params *p)" in text
    assert "_plant" not in text               # an unused static function breaks -Werror builds
    res, out = write(tmp_path, "--plant")
    assert res.returncode == 0, res.stderr
    assert "vtolgen_cf_default_params_plant" in out.read_text()   # with --plant (the C demo's form)
