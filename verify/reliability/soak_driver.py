"""The soak test and the determinism checks of the C runtime (docs/reliability.md).

Soak: a simulated flight with the FLOAT runtime in the loop at 1 kHz, one hour long
(3.6e6 steps; `make soak`) or two minutes (`make test`), run by the pure-C driver
verify/reliability/soak/soak.c around a double-precision plant (3)-(6) (verify/reliability/soak/soak_plant.c):
per-step ctypes calls from Python would take hours for 3.6e6 steps. This module writes the
scenario (the timeline: reference moves and circles, wind changes, injected sensor faults),
builds and runs the driver, and checks its report:

  - no step outside a fault returns an error status, and no output is ever non-finite;
  - the estimates are never non-finite and ||theta_i|| <= delta_i + eps_alpha at every step;
  - the reference honours Assumption 1 (||r''|| <= delta_r, r''_z < delta_rz);
  - after each fault the vehicle recovers: the tracking error ||p - r|| returns below its
    pre-fault level (max over the `window_pre` s before the fault, a full period of the
    circle) plus RECOVER_BAND_M = 0.1 mm and stays below it for the last quarter of the
    `window_post` s after the fault at least (t_recover_band; the exact-level time t_recover
    is reported too);
  - the deviation from a shadow flight (the same flight without the faults, in lockstep) is
    decaying by the end of the window;
  - with --twin (short run): a second controller instance fed the same inputs, with a third one
    fed other inputs interleaved, gives bitwise-identical outputs and estimates at every step.

Determinism (`determinism` command, in `make test`):
  - two runs of the same binary on the same scenario give the same 64-bit hash of every step's
    status, outputs and estimates;
  - the double build (and the float build) compiled at -O0 and at -O2, with gcc and with clang,
    give bitwise-identical results, closed loop (hash) and open loop (each output compared):
    the stated bound is 0 ulp (see BOUND_ULP below for why).

    vtolgen soak short|long|determinism [--json FILE] [--config F]   (vtolgen/commands/soak.py)
"""
import json
import math
import shutil
import subprocess
import time
from pathlib import Path

import numpy as np

from vtolgen.paths import BUILD, DEFAULT_CONFIG, GENERATED, RUNTIME, VERIFY
from vtolgen.derive import config as config_mod
from vtolgen.verify.bindings.runtime import rt_params_vector

SOAK_DIR = VERIFY / "reliability" / "soak"
SOAK_SOURCES = [SOAK_DIR / "soak.c", SOAK_DIR / "soak_plant.c", SOAK_DIR / "soak_scenario.c",
                RUNTIME / "vtolgen_runtime.c", RUNTIME / "vtolgen_units.c",
                RUNTIME / "vtolgen_frames.c", GENERATED / "vtolgen_controller.c",
                GENERATED / "vtolgen_derive.c"]
OUT_DIR = BUILD / "reliability"
# The flags of the shipped build (verify/bindings/cbuild.py STRICT minus -Wconversion/-Wdouble-promotion,
# which the driver's deliberate float <-> double plant interface would trip), and nothing that
# relaxes IEEE 754 semantics (docs/reliability.md, "Forbidden flags").
DRIVER_FLAGS = ["-std=c99", "-Wall", "-Wextra", "-Wpedantic", "-Wshadow", "-Werror"]
RATE_HZ = 1000.0
DT_MAX = 0.05          # s, the runtime's largest accepted step: 50 control periods
# Tolerance of "back below the pre-fault level": 0.1 mm. With well-tuned gains the tracking
# error in steady flight is 1e-5 - 1e-4 m, and a fault displaces the adaptive estimates a
# little, so the error comes back to within tens of micrometres of its old level quickly but
# reaches the exact old level only with the slow adaptation mode. 0.1 mm is ~100x below the
# resolution of the position sensors a VTOL flies with (RTK GNSS ~1 cm, motion capture
# 0.1-1 mm): a difference below it cannot be seen on a vehicle. The exact-level recovery time
# (band 0) is reported beside it.
RECOVER_BAND_M = 1e-4
RECOVER_FRACTION = 0.75   # back below within 3/4 of window_post, the last quarter confirming
# Stated bound of the -O0 / -O2 (and gcc / clang) comparison: 0 ulp. Why it can be 0: every
# operation of the C is an IEEE 754 basic operation or sqrt (correctly rounded), evaluated in
# its own type (FLT_EVAL_METHOD 0 on x86-64 SSE2), in source order (no -ffast-math, so the
# compiler may not reassociate), without fused multiply-add (gcc -std=c99 implies
# -ffp-contract=off, and the x86-64 baseline has no FMA for clang to fuse). A platform where a
# compiler fuses a*b+c by default (e.g. clang on AArch64) would need -ffp-contract=off to keep
# this bound; the check then fails and says so.
BOUND_ULP = 0


class SoakError(RuntimeError):
    pass


# --- building the driver ------------------------------------------------------------------

def build_driver(precision="float", opt="-O2", cc="gcc", tag=None):
    """Compile verify/reliability/soak/ + runtime + generated/ into build/reliability/; returns the path.
    Rebuilt when a source or header is newer than the binary."""
    if precision not in ("float", "double"):
        raise ValueError(f"precision must be 'float' or 'double', not {precision!r}")
    exe = shutil.which(cc)
    if not exe:
        raise SoakError(f"C compiler {cc!r} not found (make deps installs gcc and clang)")
    OUT_DIR.mkdir(parents=True, exist_ok=True)
    name = tag or f"soak-{precision}-{cc}{opt}"
    out = OUT_DIR / name
    deps = SOAK_SOURCES + sorted(SOAK_DIR.glob("*.h")) + sorted(GENERATED.glob("*.h")) + \
        sorted(RUNTIME.glob("*.h"))
    if out.exists() and all(out.stat().st_mtime >= d.stat().st_mtime for d in deps):
        return out
    cmd = [exe, *DRIVER_FLAGS, opt] + (["-DVTOLGEN_FLOAT"] if precision == "float" else []) + \
        [f"-I{GENERATED}", f"-I{RUNTIME}", f"-I{SOAK_DIR}", *map(str, SOAK_SOURCES), "-lm",
         "-o", str(out)]
    res = subprocess.run(cmd, capture_output=True, text=True)
    if res.returncode:
        raise SoakError(f"soak driver build failed: {' '.join(cmd)}\n{res.stderr}")
    return out


# --- the scenario ---------------------------------------------------------------------------

def load_soak_config(cfg_path):
    """The config of a soak or determinism run. A config with a [gains] saturation_width (the
    length-unit extension) is flown as a flight stack flies it: the scenario gets its
    `length_unit` line, and the driver converts the SI parameters with vtolgen_units_params and
    steps vtolgen_units_step (SI state, setpoint and outputs; runtime/vtolgen_units.h)."""
    return config_mod.load(cfg_path)


def rt_params(cfg, dt_max=DT_MAX):
    """vtolgen_rt_params, flat: the config vector, delta_r, delta_rz, dt_max, actuator limits."""
    return list(rt_params_vector(cfg, dt_max))


# the largest |S''| of the rest-to-rest step S of soak_scenario.h (degree 9), on [0, 1]
_S = np.polynomial.Polynomial([0, 0, 0, 0, 0, 126, -420, 540, -315, 70])
S2_MAX = float(np.max(np.abs(_S.deriv(2)(np.linspace(0.0, 1.0, 100001)))))


def move_duration(dz, delta_rz, shortest, share=0.9):
    """The duration of a rest-to-rest move by dz (m, NED) whose vertical acceleration stays
    within `share` of Assumption 1's delta_rz (a config declaring gentle descents gets a slower
    move), and at least `shortest` s."""
    return max(float(shortest), math.sqrt(abs(dz) * S2_MAX / (share * float(delta_rz))))


def _unit(v):
    v = np.asarray(v, float)
    return v / np.linalg.norm(v)


def scenario(cfg, kind="short"):
    """The timeline as a dict (written by scenario_text). kind 'long': 3600 s in 12 blocks of
    300 s, each: a waypoint move, a wind change, a circle, three faults in steady flight (two
    during the circle, one in hover); 'short': 120 s, a move, a circle, three faults, a wind
    change. Every fault's analysis window is clear of every transition (the driver refuses a
    scenario where they overlap)."""
    v = cfg.values
    m, delta_a = float(v["mass"]), float(v["delta_a"])
    F0 = [float(f) for f in cfg.plant["disturbance_force"]]
    kinds = ["nan_v", "freeze_q", "dt_spike", "nan_p", "nan_q", "nan_w"]
    fault_args = {"nan_p": (0.1, 0.0), "nan_v": (0.1, 0.0), "nan_q": (0.1, 0.0),
                  "nan_w": (0.1, 0.0), "freeze_q": (0.5, 0.0),
                  # dt_spike: a 30 ms stall of the loop, then 10 ms of corrupt dt values
                  "dt_spike": (0.01, 0.03)}
    from vtolgen.derive.units import flight_unit
    unit = float(flight_unit(cfg))
    sc = {"kind": kind, "params": rt_params(cfg),
          "plant": [float(cfg.plant["eps_M"]), float(cfg.plant["lever_arm"]),
                    1.0 if cfg.plant["coupling"] else 0.0],
          "waypoint0": [0.0, 0.0, -2.0], "wind0": F0, "moves": [], "winds": [], "circles": [],
          "faults": []}
    if unit != 1.0:       # the length-unit extension (load_soak_config)
        sc["length_unit"] = unit
    if kind == "short":
        # Faults in a settled flight, so that "back below the pre-fault level" means
        # something: the estimates start at their true values (a warm start, as from estimates
        # persisted by a previous flight), the reference moves and starts circling first, the
        # faults come once the circle is tracked, the wind changes after them and the flight
        # goes on for 20 s (estimates re-adapting). window_pre covers a full period of the
        # circle (2 pi / 1 rad/s = 6.3 s): the tracking error oscillates with it.
        sc.update(duration=120.0, window_pre=7.0, window_post=20.0)
        sc["start"] = [0.3, -0.2, -1.8, 0, 0, 0, 1, 0, 0, 0, 0, 0, 0]
        ta = [f / m for f in F0]
        tb = [float(cfg.plant["eps_M"]) * f for f in F0]
        sc["estimates0"] = ta + ta + tb
        sc["moves"].append([1.0, move_duration(-3.0 - sc["waypoint0"][2], cfg.bounds["delta_rz"], 5.0),
                            1.0, 1.0, -3.0])
        sc["circles"].append([6.0, 120.0, 5.0, 0.5, 1.0])
        sc["winds"].append([96.0, 3.0, *(0.7 * m * delta_a * _unit([-1.0, 0.5, 0.3]))])
        t0s = [18.0, 46.0, 74.0]
        for k, t0 in zip(["nan_v", "freeze_q", "dt_spike"], t0s):
            d, a = fault_args[k]
            sc["faults"].append([k, t0, d, a])
    elif kind == "long":
        # window_pre covers a full period of the slowest circle (2 pi / 0.6 rad/s = 10.5 s)
        sc.update(duration=3600.0, window_pre=12.0, window_post=60.0)
        sc["start"] = [0.5, -0.5, -1.5, 0, 0, 0, 1, 0, 0, 0, 0, 0, 0]
        fracs = [0.8, 0.5, 0.2, 0.7, 0.0, 0.6]
        n_fault = 0
        for b in range(12):
            B = 300.0 * b
            ang = math.radians(60.0 * b)
            wp = [6.0 * math.cos(ang), 6.0 * math.sin(ang), -2.0 - 2.0 * (b % 3)]
            sc["moves"].append([B + 5.0, 12.0, *wp])
            az = math.radians(137.5 * b)
            F = fracs[b % len(fracs)] * m * delta_a * _unit([math.cos(az), math.sin(az),
                                                              0.3 if b % 2 else -0.3])
            sc["winds"].append([B + 25.0, 5.0, *F])
            omega = [0.8, 1.0, 0.6][b % 3]
            radius = [1.0, 0.8, 1.5][b % 3]
            sc["circles"].append([B + 40.0, B + 215.0, 5.0, radius, omega])
            # two faults in the circle, one in hover; each window [t0 - 12, t_end + 60] s
            # is clear of every transition (the driver checks it)
            for t0 in (B + 70.0, B + 145.0, B + 232.0):
                k = kinds[n_fault % len(kinds)]
                d, a = fault_args[k]
                sc["faults"].append([k, t0, d, a])
                n_fault += 1
    else:
        raise ValueError(f"scenario kind must be 'short' or 'long', not {kind!r}")
    return sc


def scenario_text(sc):
    fmt = lambda xs: " ".join(repr(float(x)) for x in xs)  # noqa: E731 (round-trip exact)
    lines = [f"# soak scenario '{sc['kind']}' written by verify/reliability/soak_driver.py",
             f"params {fmt(sc['params'])}", f"plant {fmt(sc['plant'])}",
             f"run {sc['duration']!r} {RATE_HZ!r} 1 {sc['window_pre']!r} {sc['window_post']!r} "
             f"{RECOVER_BAND_M!r}",
             f"start {fmt(sc['start'])}", f"waypoint0 {fmt(sc['waypoint0'])}",
             *([f"estimates0 {fmt(sc['estimates0'])}"] if "estimates0" in sc else []),
             *([f"length_unit {sc['length_unit']!r}"] if "length_unit" in sc else []),
             f"wind0 {fmt(sc['wind0'])}"]
    lines += [f"move {fmt(m)}" for m in sc["moves"]]
    lines += [f"wind {fmt(w)}" for w in sc["winds"]]
    lines += [f"circle {fmt(c)}" for c in sc["circles"]]
    lines += [f"fault {f[0]} {fmt(f[1:])}" for f in sc["faults"]]
    return "\n".join(lines) + "\n"


def write_scenario(sc, path):
    Path(path).parent.mkdir(parents=True, exist_ok=True)
    Path(path).write_text(scenario_text(sc))
    return Path(path)


# --- running and checking ---------------------------------------------------------------------

def run_driver(exe, scen_path, *extra, timeout=3600):
    res = subprocess.run([str(exe), "--scenario", str(scen_path), *map(str, extra)],
                         capture_output=True, text=True, timeout=timeout)
    if res.returncode:
        raise SoakError(f"{exe.name} exited {res.returncode}:\n{res.stderr}")
    try:
        return json.loads(res.stdout), res.stderr
    except json.JSONDecodeError as e:
        raise SoakError(f"{exe.name}: unreadable report ({e}):\n{res.stdout[:2000]}")


def check_report(rep, cfg, sc):
    """The soak's pass criteria; returns a list of failures (empty: passed)."""
    bad = []
    if rep["steps"] != round(sc["duration"] * RATE_HZ):
        bad.append(f"ran {rep['steps']} steps, expected {round(sc['duration'] * RATE_HZ)}")
    for key in ("unexpected_errors", "nonfinite_estimates", "nonfinite_outputs",
                "estimates_over_bound", "shadow_errors"):
        if rep[key]:
            bad.append(f"{key} = {rep[key]} (must be 0)")
    if rep["twin"] and rep["twin_mismatches"]:
        bad.append(f"two instances differed at {rep['twin_mismatches']} steps")
    w = rep["worst"]
    if not max(w["theta_ratio"]) <= 1.0:
        bad.append(f"an estimate left its ball: ||theta_i|| / (delta_i + eps_alpha) = {w['theta_ratio']}")
    if not w["ref_accel"] <= cfg.bounds["delta_r"]:
        bad.append(f"the reference breaks Assumption 1: ||r''|| = {w['ref_accel']} > delta_r")
    if not w["ref_accel_z"] < cfg.bounds["delta_rz"]:
        bad.append(f"the reference breaks Assumption 1: r''_z = {w['ref_accel_z']} >= delta_rz")
    for f in rep["faults"]:
        name = f"{f['kind']} at {f['t_start']:.1f} s"
        if f["kind"].startswith("nan") or f["kind"] == "dt_spike":
            if f["errors"] == 0:
                bad.append(f"{name}: the runtime flagged none of the corrupt steps")
        # recovered: below the pre-fault level for good, at the latest half-way through the
        # window (the second half of the window is then entirely below it)
        # the deviation the fault caused (against the shadow flight without faults) must be
        # decaying by the end of the window: below its peak. No faster decay is demanded: the
        # slowest closed-loop mode with the default gains (the adaptation, ~30 s) is longer
        # than the short soak's window; the report gives the ratio.
        if not f["dev_last_second"] < f["dev_peak"]:
            bad.append(f"{name}: the deviation from the flight without the fault did not decay "
                       f"({f['dev_peak']:.3g} m at peak, {f['dev_last_second']:.3g} m at the end)")
        # recovered within the analysis window, its last quarter confirming "for good"
        # (windows of 20 s / 60 s: 3 and 9 times the slowest closed-loop time constant of
        # the slowest gains tuned so far, 6.6 s; docs/gains.md)
        if not f["t_recover_band_s"] <= RECOVER_FRACTION * f["window_post_s"]:
            bad.append(f"{name}: the tracking error was still >= its pre-fault level "
                       f"{f['e_pre']:.3g} m (+ {f['band_m']:.0e} m) {f['t_recover_band_s']:.2f} s "
                       f"after the fault (allowed {RECOVER_FRACTION * f['window_post_s']:.1f} s)")
    return bad


def soak(kind="short", cfg_path=DEFAULT_CONFIG, twin=None, trace=False, progress=False):
    """Build, run, check; returns (report dict, failures)."""
    cfg = load_soak_config(cfg_path)
    sc = scenario(cfg, kind)
    scen = write_scenario(sc, OUT_DIR / f"soak-{kind}.scenario")
    exe = build_driver("float")
    extra = []
    if twin if twin is not None else kind == "short":
        extra.append("--twin")
    if trace:
        extra += ["--trace", OUT_DIR / f"soak-{kind}-trace.csv", "--trace-every", "100"]
    if progress:
        extra.append("--progress")
    t0 = time.time()
    rep, err = run_driver(exe, scen, *extra)
    rep["wall_time_s"] = round(time.time() - t0, 2)
    if err.strip():
        rep["driver_stderr"] = err.strip().splitlines()[-20:]
    rep["scenario"] = {k: sc[k] for k in ("kind", "duration", "window_pre", "window_post")}
    rep["scenario"]["length_unit"] = sc.get("length_unit", 1.0)
    rep["scenario"]["n_faults"] = len(sc["faults"])
    return rep, check_report(rep, cfg, sc)


def summary(rep):
    w = rep["worst"]
    lines = [f"soak ({rep['scenario']['kind']}, {rep['precision']} runtime): {rep['steps']} steps "
             f"= {rep['sim_time_s']:.0f} s at {rep['rate_hz']:.0f} Hz, cpu {rep['cpu_time_s']:.1f} s",
             f"  statuses: {rep['status_counts']}",
             f"  non-finite estimates {rep['nonfinite_estimates']}, non-finite outputs "
             f"{rep['nonfinite_outputs']}, estimates over bound {rep['estimates_over_bound']}, "
             f"errors outside faults {rep['unexpected_errors']}"
             + (f", twin mismatches {rep['twin_mismatches']}" if rep["twin"] else ""),
             f"  worst: tracking error {w['tracking_error_m']:.4g} m (outside fault windows and "
             f"the start: {w['tracking_error_nominal_m']:.4g} m), ||theta_i||/(delta_i+eps_alpha) "
             f"{', '.join(f'{r:.4f}' for r in w['theta_ratio'])}, thrust {w['thrust_N']:.3f} N, "
             f"torque {w['torque_Nm']:.4f} N m, min u_t {w['min_u_t']:.3f} m/s^2, attitude error "
             f"{math.degrees(w['attitude_error_rad']):.2f} deg, body rate {w['body_rate_rad_s']:.3f} rad/s",
             f"  reference: max ||r''|| {w['ref_accel']:.3f}, max r''_z {w['ref_accel_z']:.3f} m/s^2",
             f"  faults (pre-fault level -> peak; time back below the pre-fault level + "
             f"{RECOVER_BAND_M:.0e} m for good, and below the exact level):"]
    for f in rep["faults"]:
        lines.append(f"    {f['kind']:9s} t={f['t_start']:7.1f} s  errors {f['errors']:3d}  "
                     f"e_pre {f['e_pre']:.3e} m  peak {f['e_peak']:.3e} m  "
                     f"recovered after {f['t_recover_band_s']:.2f} s ({f['t_recover_s']:.2f} s)  "
                     f"(last 1 s: {f['e_last_second']:.2e} m)")
    if rep["wind_changes"]:
        worst_est = max(c["theta1_err"] for c in rep["wind_changes"])
        lines.append(f"  ||theta1 - theta_a|| at the end of each wind plateau: max {worst_est:.3e} m/s^2")
    lines.append("  deviation from the same flight without faults (shadow): before -> peak -> "
                 "last second of the window")
    for f in rep["faults"]:
        lines.append(f"    {f['kind']:9s} t={f['t_start']:7.1f} s  {f['dev_pre']:.2e} -> "
                     f"{f['dev_peak']:.2e} -> {f['dev_last_second']:.2e} m")
    lines.append(f"  shadow flight errors {rep['shadow_errors']}; hash {rep['hash']}")
    return "\n".join(lines)


def plot_trace(csv_path, png_path, rep, cfg):
    """The soak in one picture: the tracking error (max per 100 ms) and the estimates against
    their balls, with the faults marked (matplotlib, from the [plot] extra)."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    d = np.genfromtxt(csv_path, delimiter=",", names=True)
    from vtolgen.verify.closed_loop.sim import projection_bounds
    bounds = projection_bounds(cfg)
    fig, (a1, a2) = plt.subplots(2, 1, figsize=(11, 6), sharex=True)
    a1.semilogy(d["t"], d["e_max"], lw=0.6, label="||p - r|| (max per 100 ms)")
    for f in rep["faults"]:
        a1.axvline(f["t_start"], color="tab:red", lw=0.4, alpha=0.6)
    a1.set_ylabel("tracking error, m")
    a1.legend(loc="upper right", fontsize=8)
    a1.set_title(f"soak: {rep['steps']} steps at {rep['rate_hz']:.0f} Hz, {rep['precision']} runtime; "
                 f"red: the {len(rep['faults'])} injected faults")
    for i, b in enumerate(bounds):
        a2.plot(d["t"], d[f"theta{i + 1}"] / b, lw=0.6,
                label=f"||theta{i + 1}|| / (delta_{i + 1} + eps_alpha)")
    a2.axhline(1.0, color="k", lw=0.8)
    a2.set_ylim(0, 1.05)
    a2.set_xlabel("t, s")
    a2.legend(loc="upper right", fontsize=8)
    fig.tight_layout()
    Path(png_path).parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(png_path, dpi=110)
    plt.close(fig)
    return Path(png_path)


# --- determinism --------------------------------------------------------------------------------

def _ulp_diff(a, b):
    """Per-element distance in units in the last place (same dtype, finite)."""
    a, b = np.asarray(a), np.asarray(b)
    itype = np.int32 if a.dtype == np.float32 else np.int64
    ia, ib = a.view(itype).astype(np.int64), b.view(itype).astype(np.int64)
    # map the sign-magnitude bit patterns to a monotone integer line
    top = np.int64(1) << (8 * a.itemsize - 1)
    ia = np.where(ia < 0, -(ia + top) if a.itemsize == 8 else -(ia & 0x7FFFFFFF), ia)
    ib = np.where(ib < 0, -(ib + top) if a.itemsize == 8 else -(ib & 0x7FFFFFFF), ib)
    return np.abs(ia - ib)


def determinism(cfg_path=DEFAULT_CONFIG, n_open=20000):
    """Returns (report dict, failures)."""
    cfg = load_soak_config(cfg_path)
    sc = scenario(cfg, "short")
    scen = write_scenario(sc, OUT_DIR / "soak-short.scenario")
    rep, bad = {"bound_ulp": BOUND_ULP, "runs": {}, "builds": {}}, []

    # 1. the same binary twice, and two instances in lockstep (twin)
    exe = build_driver("float")
    r1, _ = run_driver(exe, scen, "--twin")
    r2, _ = run_driver(exe, scen)
    rep["runs"] = {"hash_run1": r1["hash"], "hash_run2": r2["hash"],
                   "twin_mismatches": r1["twin_mismatches"], "steps": r1["steps"]}
    if r1["hash"] != r2["hash"]:
        bad.append(f"two runs of the same float soak differ: {r1['hash']} vs {r2['hash']}")
    if r1["twin_mismatches"]:
        bad.append(f"two controller instances differed at {r1['twin_mismatches']} steps")

    # 2. builds: -O0 / -O2, gcc / clang, per precision
    compilers = [c for c in ("gcc", "clang") if shutil.which(c)]
    if "gcc" not in compilers:
        raise SoakError("gcc not found (make deps)")
    for prec in ("double", "float"):
        ref_key, ref_dump, ref_hash = None, None, None
        rows = {}
        for cc in compilers:
            for opt in ("-O0", "-O2"):
                key = f"{cc} {opt}"
                exe = build_driver(prec, opt, cc)
                closed, _ = run_driver(exe, scen)
                dump = OUT_DIR / f"open-{prec}-{cc}{opt}.bin"
                open_rep, _ = run_driver(exe, scen, "--open-loop", n_open, "--dump", dump)
                dtype = np.float32 if prec == "float" else np.float64
                data = np.fromfile(dump, dtype=dtype).reshape(n_open, open_rep["record_reals"])
                row = {"closed_hash": closed["hash"], "open_hash": open_rep["hash"],
                       "open_status_counts": open_rep["status_counts"]}
                if ref_key is None:
                    ref_key, ref_dump, ref_hash = key, data, closed["hash"]
                    row["max_ulp_vs_ref"] = 0
                else:
                    if not (np.isfinite(data).all() and np.isfinite(ref_dump).all()):
                        bad.append(f"{prec} {key}: non-finite value in the open-loop dump")
                        continue
                    ulp = int(_ulp_diff(data, ref_dump).max())
                    row["max_ulp_vs_ref"] = ulp
                    row["max_abs_vs_ref"] = float(np.max(np.abs(data.astype(float) - ref_dump.astype(float))))
                    if ulp > BOUND_ULP:
                        bad.append(f"{prec} build {key} differs from {ref_key} by {ulp} ulp in the "
                                   f"open loop (bound {BOUND_ULP})")
                    if closed["hash"] != ref_hash and BOUND_ULP == 0:
                        bad.append(f"{prec} build {key}: the closed-loop soak differs from {ref_key} "
                                   f"(hash {closed['hash']} vs {ref_hash})")
                rows[key] = row
        rep["builds"][prec] = {"reference": ref_key, "open_loop_steps": n_open, "rows": rows}
    return rep, bad


def determinism_summary(rep):
    r = rep["runs"]
    lines = [f"determinism: two runs of the float short soak ({r['steps']} steps): hashes "
             f"{r['hash_run1']} / {r['hash_run2']}; two instances in lockstep: "
             f"{r['twin_mismatches']} mismatching steps",
             f"  builds (bound {rep['bound_ulp']} ulp; open loop = each of the step's "
             f"status, outputs, estimates compared):"]
    for prec, b in rep["builds"].items():
        for key, row in b["rows"].items():
            lines.append(f"    {prec:6s} {key:9s} closed-loop hash {row['closed_hash']}  open-loop "
                         f"hash {row['open_hash']}  max ulp vs {b['reference']}: {row['max_ulp_vs_ref']}")
    return "\n".join(lines)
