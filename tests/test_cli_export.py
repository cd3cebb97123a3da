"""`vtolgen export`: TOML -> header -> compile -> init -> the same numbers as the Python config,
bit for bit, in double and float; the parameter table covers every number of
vtolgen_rt_params once, in order, at the right address; `--function NAME [--plant]` writes the
same literals as assignments; bad input is a clear error."""
import re
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from vtolgen.paths import DEFAULT_CONFIG, GENERATED, RUNTIME
from vtolgen.derive import config as config_mod
from vtolgen import export
from vtolgen.verify.bindings.runtime import RT_PARAMS_SIZE, rt_params_vector

STRICT = ["-std=c99", "-Wall", "-Wextra", "-Wpedantic", "-Wconversion", "-Wdouble-promotion",
          "-Wshadow", "-Werror"]
MOTORS = """
[vehicle.motors]
count = 4
layout = "x"
arm_length = 0.2
max_thrust = 4.905
yaw_moment_coefficient = 0.016
"""
PROGRAM = r"""
#include <stdio.h>
#include <string.h>
#include "exported.h"

static const vtolgen_param_info info[] = VTOLGEN_PARAM_INFO_INIT;

int main(void)
{
  vtolgen_rt rt;
  vtolgen_rt_params p = VTOLGEN_EXPORT_RT_PARAMS;
  const vtolgen_real *flat = (const vtolgen_real *)&p;
  vtolgen_rt_status st = vtolgen_rt_init(&rt, &p);
  unsigned k = 0, i, bad = 0;
  printf("status %s\n", vtolgen_rt_status_name(st));
  for (i = 0; i < VTOLGEN_RT_PARAMS_SIZE; ++i)
    printf("%a\n", (double)((const vtolgen_real *)&rt.prm)[i]);
#define CHECK(grp_, nm_, member_, unit_, lo_, hi_, doc_) \
  bad += (const vtolgen_real *)&p.member_ != flat + info[k].index \
         || strcmp(#nm_, info[k].name) != 0 || strcmp(#grp_, info[k].group) != 0 \
         || strcmp(unit_, info[k].unit) != 0; \
  ++k;
  VTOLGEN_PARAMS_TABLE(CHECK)
  printf("table %u %u %u\n", k, (unsigned)(sizeof info / sizeof info[0]), bad);
  for (i = 0; i < sizeof info / sizeof info[0]; ++i)
    printf("row %s %s %u %a %a\n", info[i].group, info[i].name, info[i].index,
           (double)info[i].lo, (double)info[i].hi);
  return memcmp(&rt.prm, &p, sizeof p) != 0;
}
"""


def run_export(*args):
    return subprocess.run([str(Path(sys.executable).with_name("vtolgen")), "export", *args],
                          capture_output=True, text=True)


def compile_and_run(tmp_path, program, precision, name="main"):
    """`program` (C, including tmp_path's exported.h) built with the runtime and the generated
    step under the strict flags, run; its output lines."""
    src = tmp_path / f"{name}.c"
    src.write_text(program)
    exe = tmp_path / f"{name}-{precision}"
    flags = STRICT + (["-DVTOLGEN_FLOAT"] if precision == "float" else [])
    sources = sorted(str(p) for p in RUNTIME.glob("*.c")) + sorted(str(p) for p in GENERATED.glob("*.c"))
    subprocess.run(["gcc", *flags, "-O1", f"-I{tmp_path}", f"-I{GENERATED}", f"-I{RUNTIME}",
                    str(src), *sources, "-lm", "-o", str(exe)], check=True)
    return subprocess.run([str(exe)], capture_output=True, text=True, check=True).stdout.splitlines()


def roundtrip(tmp_path, cfg_path, precision):
    hdr = tmp_path / "exported.h"
    res = run_export("--config", str(cfg_path), "--out", str(hdr))
    assert res.returncode == 0, res.stderr
    return hdr, compile_and_run(tmp_path, PROGRAM, precision)


def default_config(tmp_path, limits):
    """configs/default.toml written to tmp_path (with the motor model's limits when `limits`):
    its path and the loaded config."""
    text = DEFAULT_CONFIG.read_text()
    if limits:
        text = text.replace("\n[gains]", MOTORS + "\n[gains]", 1)
    cfg_path = tmp_path / "c.toml"
    cfg_path.write_text(text)
    return cfg_path, config_mod.load(cfg_path)


@pytest.mark.parametrize("precision", ["double", "float"])
@pytest.mark.parametrize("limits", [False, True])
def test_roundtrip_bit_for_bit(tmp_path, precision, limits):
    cfg_path, cfg = default_config(tmp_path, limits)
    hdr, out = roundtrip(tmp_path, cfg_path, precision)
    assert out[0] == "status OK"
    got = np.array([float.fromhex(v) for v in out[1:1 + RT_PARAMS_SIZE]])
    want = rt_params_vector(cfg, cfg.runtime["dt_max"])
    if precision == "float":
        want = want.astype(np.float32).astype(np.float64)
    assert np.array_equal(got, want)                     # bit for bit (no tolerance)
    if limits:
        assert np.all(got[-5:] > 0)                       # the limits are in, not off
    n = len(export.rows(cfg))
    assert n == RT_PARAMS_SIZE
    assert out[1 + RT_PARAMS_SIZE] == f"table {n} {n} 0"
    rows = [line.split() for line in out[2 + RT_PARAMS_SIZE:]]
    assert [int(r[3]) for r in rows] == list(range(n))  # every number once, in struct order
    # the ranges: the config's own values lie inside them
    for r, v in zip(rows, want):
        assert float.fromhex(r[4]) <= v <= float.fromhex(r[5]), r
    banner = hdr.read_text()
    assert export.config_sha256(cfg_path) in banner and str(cfg_path) in banner


def test_every_config_field_has_metadata():
    """Every field of the config struct (of a drag build too: its D) and of the runtime's."""
    from vtolgen.derive.params import config_layout
    assert {f.name for f in config_layout(True).fields} | {f.name for f in export.RT_FIELDS} \
        == set(export.META)


@pytest.mark.parametrize("extra, named", [
    ("", "no dt_max"),
    ("--dt-max=-1", "dt_max must be"),
])
def test_bad_dt_max(tmp_path, extra, named):
    text = DEFAULT_CONFIG.read_text()
    cfg_path = tmp_path / "c.toml"
    cfg_path.write_text(text[:text.index("[runtime]")])
    out = tmp_path / "x.h"
    res = run_export("--config", str(cfg_path), "--out", str(out), *([extra] if extra else []))
    assert res.returncode == 2 and named in res.stderr and not out.exists()


def test_bad_config_is_named(tmp_path):
    cfg_path = tmp_path / "c.toml"
    cfg_path.write_text(DEFAULT_CONFIG.read_text().replace("delta_r = 1.5", "delta_r = nan", 1))
    res = run_export("--config", str(cfg_path), "--out", str(tmp_path / "x.h"))
    assert res.returncode == 2 and "bounds.delta_r" in res.stderr


@pytest.mark.parametrize("limits", [False, True])
def test_function_form_writes_the_macro_numbers(tmp_path, limits):
    """`--function NAME [--plant]`: the same literals, in the same struct order, as
    VTOLGEN_EXPORT_RT_PARAMS (one writer), and NAME_plant only with --plant."""
    cfg_path, cfg = default_config(tmp_path, limits)
    macro, fn = tmp_path / "macro.h", tmp_path / "fn.h"
    assert run_export("--config", str(cfg_path), "--out", str(macro)).returncode == 0
    res = run_export("--config", str(cfg_path), "--out", str(fn), "--function", "my_params")
    assert res.returncode == 0, res.stderr
    m = macro.read_text()
    m = m[m.index("#define VTOLGEN_EXPORT_RT_PARAMS"):m.index("#define VTOLGEN_PARAMS_TABLE")]
    want = re.findall(r"VTOLGEN_R\([^)]*\)", m)
    f = fn.read_text()
    got = re.findall(r"p->(\S+) = (VTOLGEN_R\([^)]*\));", f)
    assert len(want) == RT_PARAMS_SIZE and [v for _, v in got] == want
    assert [k for k, _ in got] == [r[2] for r in export.rows(cfg)]
    assert "static void my_params(vtolgen_rt_params *p)" in f and "_plant" not in f
    assert export.config_sha256(cfg_path) in f and str(cfg_path) in f
    res = run_export("--config", str(cfg_path), "--out", str(fn), "--function", "my_params", "--plant")
    assert res.returncode == 0, res.stderr
    plant = re.findall(r"F_d\[\d\] = VTOLGEN_R\(([^)]*)\);", fn.read_text())
    assert [float(v) for v in plant] == [float(x) for x in cfg.plant["disturbance_force"]]
    assert "static void my_params_plant(vtolgen_real F_d[3], vtolgen_real *eps_M)" in fn.read_text()
    res = run_export("--config", str(cfg_path), "--out", str(tmp_path / "y.h"), "--plant")
    assert res.returncode == 2 and "--plant needs --function" in res.stderr
    assert not (tmp_path / "y.h").exists()


UNIT_PROGRAM = r"""
#include <stdio.h>
#include "exported.h"
#include "vtolgen_units.h"

int main(void)
{
  vtolgen_rt rt;
  const vtolgen_rt_params p = VTOLGEN_EXPORT_RT_PARAMS;
  vtolgen_rt_params pc;
  unsigned i;
  printf("%s\n", vtolgen_rt_status_name(vtolgen_rt_init(&rt, &p)));
  printf("%s\n", vtolgen_rt_status_name(vtolgen_units_params(&p, VTOLGEN_EXPORT_LENGTH_UNIT, &pc)));
  printf("%s\n", vtolgen_rt_status_name(vtolgen_rt_init(&rt, &pc)));
  for (i = 0; i < VTOLGEN_RT_PARAMS_SIZE; ++i)
    printf("%a\n", (double)((const vtolgen_real *)&rt.prm)[i]);
  return 0;
}
"""


@pytest.mark.parametrize("precision", ["double", "float"])
def test_a_width_config_inits_in_its_unit(tmp_path, precision):
    """configs/hummingbird.toml has [gains] saturation_width = 0.3: its header holds the SI
    parameters and VTOLGEN_EXPORT_LENGTH_UNIT; init on those numbers as they are refuses them
    as the validation of the same config with the paper's widths does (its gains need the
    width), and init after vtolgen_units_params takes them: the parameters of the config in
    its unit (derive/units.py), to rounding (a float build rounds the SI literals first)."""
    import dataclasses
    from vtolgen import validation
    from vtolgen.derive.units import in_flight_unit
    from vtolgen.paths import CONFIGS
    path = CONFIGS / "hummingbird.toml"
    cfg = config_mod.load(path)
    assert cfg.saturation_width == 0.3
    with pytest.raises(validation.ValidationError) as paper:
        validation.check_config(dataclasses.replace(cfg, saturation_width=1.0), precision)
    hdr = tmp_path / "exported.h"
    res = run_export("--config", str(path), "--out", str(hdr), "--dt-max", "0.01")
    assert res.returncode == 0, res.stderr
    out = compile_and_run(tmp_path, UNIT_PROGRAM, precision, "unit")
    assert out[0] == paper.value.status and out[0] != "OK"
    assert out[1] == out[2] == "OK"
    got = np.array([float.fromhex(x) for x in out[3:]])
    want = rt_params_vector(in_flight_unit(cfg), 0.01)
    assert np.allclose(got, want, rtol=1e-6 if precision == "float" else 1e-14, atol=0)
