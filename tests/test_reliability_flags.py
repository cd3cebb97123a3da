"""Reliability, Python side: the forbidden floating-point flags, why they are forbidden
(a -ffast-math build stores a NaN in the estimates), and the checkers of verify/reliability/soak_driver.py (each can
fail: fed a failing report or a bad scenario, it says what is wrong).

The C-heavy checks (corpus replay, short soak, determinism across builds, lint) are make steps
of mk/reliability.mk; docs/reliability.md reports them.
"""
import re
import shutil
import subprocess

import numpy as np
import pytest

from vtolgen.paths import GENERATED, ROOT, RUNTIME
from vtolgen.derive import config
from vtolgen.verify.bindings import cbuild
from vtolgen.verify.reliability import soak_driver as soak

# Flags that let the compiler drop IEEE 754 semantics (docs/reliability.md, "Forbidden flags"):
# the fast-math family (assume no NaN/Inf: deletes the runtime's isfinite guards; reassociate;
# flush or ignore signed zeros; reciprocal approximations), unrestricted contraction into FMA,
# and x87 excess precision (results then depend on register allocation, so on -O level).
FORBIDDEN = ["-ffast-math", "-Ofast", "-funsafe-math-optimizations", "-fassociative-math",
             "-freciprocal-math", "-ffinite-math-only", "-fno-signed-zeros", "-fno-trapping-math",
             "-fcx-limited-range", "-ffp-contract=fast", "-mfpmath=387", "-fno-honor-nans",
             "-fno-honor-infinities"]
# Every file of the repository that sets C compiler flags.
BUILD_FILES = ["Makefile", "mk/*.mk", "**/CMakeLists.txt", "**/*.cmake", ".ci/run"]


def _code_lines(path):
    """Lines of a Makefile / CMake / shell file without their '#' comments."""
    for line in path.read_text(errors="replace").splitlines():
        yield line.split("#", 1)[0]


def test_no_forbidden_flag_in_build_files():
    files = sorted({p for pat in BUILD_FILES for p in ROOT.glob(pat)
                    if ".venv" not in p.parts and "build" not in p.parts})
    assert any(p.name == "Makefile" for p in files), "the top-level Makefile was not found"
    found = []
    for p in files:
        for n, line in enumerate(_code_lines(p), 1):
            for flag in FORBIDDEN:
                if re.search(rf"(?<![\w-]){re.escape(flag)}(?![\w=-])", line):
                    found.append(f"{p.relative_to(ROOT)}:{n}: {flag}")
    assert not found, "forbidden floating-point flags in the build: " + "; ".join(found)


def test_no_forbidden_flag_in_python_builds():
    """The flag lists the Python side compiles with (ctypes libraries, soak driver)."""
    for name, flags in (("verify/bindings/cbuild.py STRICT", cbuild.STRICT),
                        ("verify/reliability/soak_driver.py DRIVER_FLAGS", soak.DRIVER_FLAGS)):
        bad = [f for f in flags if f in FORBIDDEN]
        assert not bad, f"{name} contains {bad}"


def test_the_flag_pattern_catches_a_flag():
    """The search above can fail: it finds a forbidden flag in a made-up Makefile line and
    ignores one in a comment."""
    line = "CFLAGS += -O2 -ffast-math -Wall  # not -Ofast"
    code = line.split("#", 1)[0]
    hits = [f for f in FORBIDDEN if re.search(rf"(?<![\w-]){re.escape(f)}(?![\w=-])", code)]
    assert hits == ["-ffast-math"]


PROBE = r"""
/* probe: the runtime's NaN guards under a given set of flags */
#include <math.h>
#include <stdio.h>
#include <string.h>
#include "vtolgen_runtime.h"
int main(void)
{
  vtolgen_rt_params p;
  vtolgen_rt c;
  vtolgen_state x;
  vtolgen_reference r;
  vtolgen_outputs o;
  volatile double nan = NAN;
  int i, s_state, s_dt, nan_stored = 0;
  memset(&p, 0, sizeof p);
  p.cfg.mass = 1; p.cfg.gravity = 9.81;
  p.cfg.inertia[0][0] = 0.01; p.cfg.inertia[1][1] = 0.01; p.cfg.inertia[2][2] = 0.018;
  p.cfg.k1 = 2; p.cfg.kv = 2; p.cfg.k_theta = 0.5;
  for (i = 0; i < 3; i++) { p.cfg.Gamma_v[i][i] = 1; p.cfg.K_q[i][i] = 8; p.cfg.K_w[i][i] = 0.25; }
  p.cfg.gamma_q = 1; p.cfg.gamma_theta1 = 1; p.cfg.gamma_theta2 = 0.5; p.cfg.gamma_theta3 = 0.005;
  p.cfg.delta_a = 2; p.cfg.delta_b = 0.2; p.cfg.eps_alpha[0] = p.cfg.eps_alpha[1] = p.cfg.eps_alpha[2] = 0.3; p.cfg.delta_alpha = 0.1;
  p.delta_r = 1.5; p.delta_rz = 1.5; p.dt_max = 0.05;
  if (vtolgen_rt_init(&c, &p) != VTOLGEN_RT_OK) return 2;
  memset(&x, 0, sizeof x); x.q[0] = 1;
  memset(&r, 0, sizeof r);
  x.v[0] = nan;
  s_state = vtolgen_rt_step(&c, &x, &r, 1e-3, &o);
  x.v[0] = 0;
  s_dt = vtolgen_rt_step(&c, &x, &r, nan, &o);
  for (i = 0; i < 3; i++)
    nan_stored |= isnan(c.est.theta1[i]) || isnan(c.est.theta2[i]) || isnan(c.est.theta3[i]);
  printf("%s %s %d\n", vtolgen_rt_status_name(s_state), vtolgen_rt_status_name(s_dt), nan_stored);
  return 0;
}
"""


def _probe(tmp_path, flags):
    gcc = shutil.which("gcc")
    if not gcc:
        pytest.fail("gcc not found (make deps installs it)")
    src = tmp_path / "probe.c"
    src.write_text(PROBE)
    exe = tmp_path / ("probe" + str(abs(hash(tuple(flags)))))
    srcs = [src, RUNTIME / "vtolgen_runtime.c", GENERATED / "vtolgen_controller.c",
            GENERATED / "vtolgen_derive.c"]
    res = subprocess.run([gcc, "-std=c99", *flags, f"-I{GENERATED}", f"-I{RUNTIME}",
                          *map(str, srcs), "-lm", "-o", str(exe)], capture_output=True, text=True)
    assert res.returncode == 0, res.stderr
    out = subprocess.run([str(exe)], capture_output=True, text=True, check=True).stdout.split()
    return out[0], out[1], out[2] == "1"


def test_fast_math_defeats_the_nan_guards(tmp_path):
    """Why -ffast-math is forbidden, shown rather than told: the double runtime built with the
    project's flags rejects a NaN velocity and a NaN dt and stores no NaN; built with
    -ffast-math (which implies -ffinite-math-only: the compiler may assume no value is NaN or
    Inf, and folds isfinite() and NaN-false comparisons), gcc defeats at least one guard: the
    NaN is then not named by its own check (another status, or OK) or reaches the estimates.
    The state guards compare bit patterns as integers, which -ffast-math cannot fold; the dt
    guard is a floating-point comparison (docs/reliability.md, section 3). If a future gcc kept
    every guard under -ffast-math this test fails: then re-examine the reasoning there (the
    flag stays forbidden for reassociation alone)."""
    strict = _probe(tmp_path, ["-O2"])
    assert strict == ("ERR_STATE", "ERR_DT", False), strict
    # the headers refuse such a build outright (generated/vtolgen_real.h)
    res = subprocess.run([shutil.which("gcc"), "-std=c99", "-O2", "-ffast-math", f"-I{GENERATED}",
                          f"-I{RUNTIME}", "-fsyntax-only", str(RUNTIME / "vtolgen_runtime.c")],
                         capture_output=True, text=True)
    assert res.returncode != 0 and "do not build with -ffast-math" in res.stderr, res.stderr
    # forced past that refusal, it shows why
    fast = _probe(tmp_path, ["-O2", "-ffast-math", "-DVTOLGEN_DEMONSTRATE_FAST_MATH_HARM"])
    assert fast != strict, f"-ffast-math kept every guard: {fast}"
    defeated = [what for what, got, want in zip(("NaN velocity", "NaN dt"), fast, strict) if got != want]
    assert defeated or fast[2], fast


# --- the soak checkers -------------------------------------------------------------------------

@pytest.fixture(scope="module")
def cfg():
    return config.load(ROOT / "configs" / "default.toml")


def _passing_report(sc):
    fault = {"kind": "nan_v", "t_start": 20.0, "t_end": 20.1, "errors": 100, "e_pre": 0.1,
             "e_peak": 0.12, "e_last_second": 0.05, "t_recover_s": 0.5, "t_recover_band_s": 0.4,
             "band_m": 1e-4, "window_post_s": 10.0,
             "dev_pre": 0.0, "dev_peak": 0.01, "dev_last_second": 0.001}
    return {"steps": round(sc["duration"] * soak.RATE_HZ), "unexpected_errors": 0,
            "nonfinite_estimates": 0, "nonfinite_outputs": 0, "estimates_over_bound": 0,
            "shadow_errors": 0, "twin": True, "twin_mismatches": 0,
            "worst": {"theta_ratio": [0.5, 0.4, 0.1], "ref_accel": 1.0, "ref_accel_z": 0.3},
            "faults": [fault]}


def test_check_report_passes_a_good_report(cfg):
    sc = soak.scenario(cfg, "short")
    assert soak.check_report(_passing_report(sc), cfg, sc) == []


@pytest.mark.parametrize("change, words", [
    (lambda r: r.update(nonfinite_estimates=1), "nonfinite_estimates"),
    (lambda r: r.update(unexpected_errors=3), "unexpected_errors"),
    (lambda r: r.update(twin_mismatches=2), "two instances"),
    (lambda r: r["worst"].update(theta_ratio=[1.0000001, 0, 0]), "left its ball"),
    (lambda r: r["worst"].update(ref_accel=2.0), "Assumption 1"),
    (lambda r: r["faults"][0].update(t_recover_band_s=7.6), "pre-fault level"),
    (lambda r: r["faults"][0].update(dev_last_second=0.02), "did not decay"),
    (lambda r: r["faults"][0].update(errors=0), "flagged none"),
])
def test_check_report_names_each_failure(cfg, change, words):
    sc = soak.scenario(cfg, "short")
    rep = _passing_report(sc)
    change(rep)
    bad = soak.check_report(rep, cfg, sc)
    assert len(bad) == 1 and words in bad[0], bad


def test_scenarios_keep_assumptions_and_the_hour(cfg):
    long = soak.scenario(cfg, "long")
    assert long["duration"] * soak.RATE_HZ == 3.6e6
    kinds = {f[0] for f in long["faults"]}
    assert {"freeze_q", "dt_spike"} <= kinds and any(k.startswith("nan") for k in kinds)
    # the wind never exceeds Assumption 2's ||F_d|| / m <= delta_a
    m, da = cfg.values["mass"], cfg.values["delta_a"]
    for w in long["winds"] + [[0, 0, *long["wind0"]]]:
        assert np.linalg.norm(w[2:]) / m <= da


def test_driver_refuses_an_overlapping_fault_window(cfg, tmp_path):
    sc = soak.scenario(cfg, "short")
    sc["faults"][1][1] = sc["faults"][0][1] + 1.0   # inside the first fault's window
    path = soak.write_scenario(sc, tmp_path / "bad.scenario")
    with pytest.raises(soak.SoakError, match="overlaps"):
        soak.run_driver(soak.build_driver("float"), path)


def test_driver_names_a_bad_scenario_line(tmp_path):
    path = tmp_path / "bad.scenario"
    path.write_text("params 1 2 3\n")
    with pytest.raises(soak.SoakError, match="'params' needs"):
        soak.run_driver(soak.build_driver("float"), path)
    path.write_text("fault sparks 1 2 3\n")
    with pytest.raises(soak.SoakError, match="unknown fault kind 'sparks'"):
        soak.run_driver(soak.build_driver("float"), path)


def test_soak_flies_a_width_config_in_its_unit():
    """A config with [gains] saturation_width (the length-unit extension, the Hummingbird
    preset's 0.3 m) is soaked as a flight stack flies it: the scenario carries the unit, the
    driver steps vtolgen_units_step, and the short soak's checks pass (faults recovered, the
    estimates inside their balls in the unit, the reference within the preset's bounds)."""
    from vtolgen.paths import CONFIGS
    rep, bad = soak.soak("short", CONFIGS / "hummingbird.toml")
    assert bad == [] and rep["scenario"]["length_unit"] == 0.3
    # the climb slowed to the preset's delta_rz = 0.3 (move_duration): the driver's own r''_z
    np.testing.assert_allclose(rep["worst"]["ref_accel_z"], 0.9 * 0.3, rtol=1e-4)
    assert rep["status_counts"].get("OK", 0) > 0.99 * rep["steps"]
    text = (soak.OUT_DIR / "soak-short.scenario").read_text()
    assert "\nlength_unit 0.3\n" in text


def test_soak_in_the_unit_one_is_the_paper_law_bit_for_bit(cfg, tmp_path):
    """`length_unit 1.0` in a scenario (vtolgen_units_step with c = 1) gives the same hash of
    every step's status, outputs and estimates as the scenario without it
    (vtolgen_rt_step); 0.5 gives another flight."""
    exe = soak.build_driver("float")
    text = soak.scenario_text(soak.scenario(cfg, "short"))
    hashes = {}
    for tag, extra in (("si", ""), ("one", "length_unit 1.0\n"), ("half", "length_unit 0.5\n")):
        path = tmp_path / f"{tag}.scenario"
        path.write_text(text + extra)
        hashes[tag] = soak.run_driver(exe, path)[0]["hash"]
    assert hashes["one"] == hashes["si"] and hashes["half"] != hashes["si"]


@pytest.mark.parametrize("value, words", [("0", "'length_unit' needs a number of metres > 0"),
                                          ("-0.3", "'length_unit' needs a number of metres > 0"),
                                          ("nan", "'length_unit': 'nan' is not a finite number"),
                                          ("inf", "'length_unit': 'inf' is not a finite number"),
                                          ("1e-30", "vtolgen_units_params rejected the length "
                                                    "unit 1e-30: ERR_")])
def test_driver_refuses_a_bad_length_unit(cfg, tmp_path, value, words):
    path = tmp_path / "bad.scenario"
    path.write_text(soak.scenario_text(soak.scenario(cfg, "short")) + f"length_unit {value}\n")
    with pytest.raises(soak.SoakError, match=words):
        soak.run_driver(soak.build_driver("float"), path)


def test_the_short_move_keeps_a_gentle_config_within_delta_rz():
    """move_duration: the short scenario's climb is 5 s where delta_rz allows it and slower
    where a config declares gentle vertical motion, its peak |r''_z| then 0.9 delta_rz."""
    assert soak.move_duration(-1.0, 1.5, 5.0) == 5.0
    T = soak.move_duration(-1.0, 0.3, 5.0)
    assert T > 5.0
    s = np.linspace(0.0, 1.0, 200001)
    peak = np.max(np.abs(soak._S.deriv(2)(s))) * 1.0 / T ** 2
    np.testing.assert_allclose(peak, 0.9 * 0.3, rtol=1e-6)


def test_reliability_doc_states_the_current_short_soak_hash(cfg):
    """docs/reliability.md section 3 states the float short soak's hash; it is the one the
    driver gives now (it changes with any bit of any output, estimate or status)."""
    import re
    rep, _ = soak.soak("short")
    text = (ROOT / "docs" / "reliability.md").read_text()
    row = next(x for x in text.splitlines() if x.startswith("| float: gcc -O0"))
    stated = re.findall(r"`([0-9a-f]{16})`", row)[0]
    assert stated == rep["hash"], (
        f"docs/reliability.md states the float short soak hash {stated}, the driver gives "
        f"{rep['hash']}: run `make reliability-determinism` and update the table and the hashes "
        f"of section 3 (and `vtolgen soak long` for the hour's)")


def test_ulp_distance():
    one = np.array([1.0, -0.0, 1e-300, -2.0])
    nxt = np.array([np.nextafter(1.0, 2.0), 0.0, np.nextafter(1e-300, 0.0), np.nextafter(-2.0, 0)])
    assert soak._ulp_diff(one, nxt).tolist() == [1, 0, 1, 1]
    f = np.array([1.0, -1.0], np.float32)
    g = np.array([np.nextafter(np.float32(1.0), np.float32(0)), np.float32(1.0)], np.float32)
    # -1 and +1 are 2 * (bits of 1.0) apart on the monotone line
    assert soak._ulp_diff(f, g).tolist() == [1, 2 * 0x3F800000]
