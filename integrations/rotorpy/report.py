"""`python -m vtolgen.integrations.rotorpy.report`: the rotorpy comparison of `make sim`.

Flies every scenario of flights.py on rotorpy's crazyflie and hummingbird (their own motor
time constants, aerodynamics on, 500 Hz) with vtolgen (configs/crazyflie.toml,
configs/hummingbird.toml) and with rotorpy's SE3Control (its shipped gains), and the circle
also with vtolgen plus the drag feedforward extension (on the hover references r' = 0, so that
controller is the plain one, bit for bit, and is not flown again), and every scenario with the
drag extension in the design model (docs/drag-extension.md), 30 s each, in
`--jobs` worker processes; writes results.json, comparison.md and rotorpy-comparison.png to
--out and, with --update-docs, the table and the plot into docs/simulation.md (between the
rotorpy markers) and docs/img/.

    python -m vtolgen.integrations.rotorpy.report --out out/rotorpy [--duration 30]
        [--jobs 2] [--update-docs] [--plot-only]
    python -m vtolgen.integrations.rotorpy.report --floor [--vehicle V] [--rotor-noise SIGMA]
        [--rotor-scale S] [--no-aero] [--out out/rotorpy]
    python -m vtolgen.integrations.rotorpy.report --length-unit C [--vehicle V]
        [--max-thrust N] [--min-gain-margin K] [--min-phase-margin DEG] [--min-damping Z]
    python -m vtolgen.integrations.rotorpy.report --margins [--vehicle V] [--out out/rotorpy]

--floor flies a vehicle's far start (the Hummingbird's by default) on until the errors stop
decaying, and writes when each stays below 1e-15 m, where it sits then, and where it sits in
the last 10 s of the flight (floor-VEHICLE.md): the floors the 30 s numbers of the far start
compare (docs/simulation.md); with --rotor-noise SIGMA the same flights with white noise
added to the commanded rotor speeds and, beside each tail, its linear prediction
(rotor_noise.py; floor-VEHICLE-noise.md); with --rotor-scale S the same vehicle with its rotor
speeds represented 1/sqrt(S) as large (flights.rescaled_rotors: the same flights in exact
arithmetic, so what moves the floors is rounding; floor-VEHICLE-scaleS.md); with --no-aero
without rotorpy's aerodynamics, so that no drag is left to model (floor-VEHICLE-noaero.md).
--length-unit measures the length-unit extension
(derive/units.py: the saturation widths C instead of 1 m, 1 m/s): the preset re-tuned in that
unit with the limits given, every scenario flown with it beside SE3Control (unit-VEHICLE.md).
--margins compares at equal robustness: every scenario of a vehicle (the Crazyflie's by
default) flown with vtolgen, the design-model drag, SE3Control as shipped and SE3Control made
to keep the margins and damping the presets keep (se3_margins.at_margins), with those
SE3Control gains and their margins (margins-VEHICLE.md).

results.json keeps the metrics and the error series (downsampled to at most 3000 samples per
flight); --plot-only redraws the table and the plot from it without flying again.
"""
import argparse
import json
import os
import sys
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

import numpy as np

from vtolgen.paths import CONFIGS, ROOT
from vtolgen.derive import config as config_mod

from . import flights as F

VEHICLES = ("crazyflie", "hummingbird")
CONTROLLERS = ("vtolgen", "se3")
# vtolgen's columns: the paper's law, the drag feedforward, the drag in the design model
VTOLGEN = ("vtolgen", "vtolgen-drag", "vtolgen-drag-model")
DOC = ROOT / "docs" / "simulation.md"
IMG = "rotorpy-comparison.png"
BEGIN = "<!-- rotorpy:begin (written by `make sim`) -->"
END = "<!-- rotorpy:end -->"
FLOOR = 1e-12       # m: the plot's lower edge (the errors reach 1e-16 and below)
LABEL = {"hover-force": "hover, constant force + lever torque",
         "circle-drag": "circle 1 m, 0.2 Hz, drag", "far-start": "start 2 m away"}


# flights.fly's options of a flight, as the comparison flies them
FLY_OPTIONS = {"rotor_noise": None, "rotor_scale": None, "aero": True}


def _one(job, downsample=True, fly_options=None):
    """One flight: job = (vehicle, scenario, controller, duration) with the vehicle's preset,
    or (..., config, length unit) for the length-unit extension (run_unit); fly_options:
    flights.fly's rotor_noise, rotor_scale and aero (FLY_OPTIONS), kept in the result."""
    o = {**FLY_OPTIONS, **(fly_options or {})}
    vehicle, scen, kind, duration, *unit = job
    try:
        os.nice(5)
    except OSError:
        pass
    cfg, c = unit if unit else (config_mod.load(CONFIGS / f"{vehicle}.toml"), None)
    # the tuned config of run_unit carries its width (gains.saturation_width = c)
    r = F.fly(vehicle, scen, kind, cfg, duration=duration, **o)
    step = max(1, len(r["t"]) // 3000) if downsample else 1
    return {"vehicle": vehicle, "scenario": scen, "controller": kind, "exit": r["exit"],
            "length_unit": c,
            "metrics": r["metrics"], "wall_s": r["wall_s"], **o,
            "t": r["t"][::step].tolist(), "err": r["err"][::step].tolist()}


def _to_fly(scen, kinds):
    """The controllers of `kinds` that need a flight of their own in `scen` (_flown_as)."""
    return [k for k in kinds if _flown_as(scen, k) == k]


def jobs_of(duration):
    """The flights: every scenario with vtolgen, the drag in the design model and SE3Control,
    then the drag feedforward where it differs from the plain law (_flown_as: the circle).
    The order is the plot's draw order."""
    return [(v, s, c, duration)
            for kinds in (CONTROLLERS + ("vtolgen-drag-model",), ("vtolgen-drag",))
            for v in VEHICLES for s in F.SCENARIOS for c in _to_fly(s, kinds)]


# --floor: the far start flown on until the errors stop decaying (docs/simulation.md); per
# vehicle (controller, seconds): vtolgen with the design-model drag, SE3Control, and
# SE3Control with the preset's position stiffness (slower, so flown longer); on the
# Crazyflie also SE3Control made to keep the preset's margins (se3_margins.at_margins)
FLOOR_FLIGHTS = {"hummingbird": (("vtolgen-drag-model", 45.0), ("se3", 45.0),
                                 ("se3-matched", 80.0)),
                 "crazyflie": (("vtolgen-drag-model", 60.0), ("se3", 60.0),
                               ("se3-matched", 80.0), ("se3-margins", 80.0))}
FLOOR_LEVEL = 1e-15   # m: "at the floor" = below this for the rest of the flight
FLOOR_LAST = 10.0     # s: the end of the flight summarised whatever the level
FLOOR_AT = 30.0       # s: the comparison's time, where the floor flights are also read


def floor_table(res, rotor_noise=None):
    """Markdown: per flight, when the error stays below FLOOR_LEVEL and what it does after;
    with rotor_noise (rad/s) also the linear prediction of the tail's median under that noise
    (rotor_noise.position_covariance at the flight's end)."""
    pred = rotor_noise is not None
    if pred:
        from .rotor_noise import median_norm, position_covariance
    rows = [f"| vehicle, scenario | controller | flight | error at {FLOOR_AT:.0f} s "
            "| stays below 1e-15 m after | then: min / median / max "
            f"| last {FLOOR_LAST:.0f} s: min / median / max |" +
            (" predicted median (linear) |" if pred else ""),
            "|---|---|---|---|---|---|---|" + ("---|" if pred else "")]
    for r in res:
        t, e = np.asarray(r["t"], float), np.asarray(r["err"], float)
        f = F.floor_of(t, e, FLOOR_LEVEL)
        after = ("not within the flight | —" if f is None else
                 f"{f[0]:.1f} s | {f[1]:.2g} / {f[2]:.2g} / {f[3]:.2g} m")
        last = e[t >= t[-1] - FLOOR_LAST]
        i = F.sample_at(t, FLOOR_AT)
        at = "—" if i >= len(t) else f"{e[i]:.2g} m"
        row = (f"| {r['vehicle']}, {r['scenario']} | {r['controller']} | "
               f"{r['metrics']['t_end']:.0f} s | {at} | {after} | {last.min():.2g} / "
               f"{np.median(last):.2g} / {last.max():.2g} m |")
        if pred:
            P = position_covariance(r["vehicle"], r["controller"], rotor_noise,
                                    horizon=float(t[-1]))
            row += f" {median_norm(P):.2g} m |"
        rows.append(row)
    return "\n".join(rows)


def fly_all(work, jobs, downsample=True, fly_options=None):
    """The flights of `work` (see _one), in `jobs` worker processes."""
    if jobs > 1:
        with ProcessPoolExecutor(jobs) as ex:
            return list(ex.map(_one, work, [downsample] * len(work),
                               [fly_options] * len(work)))
    return [_one(w, downsample, fly_options) for w in work]


def floor_flights(vehicle, aero=True):
    """The far-start flights of --floor, (controller, seconds): FLOOR_FLIGHTS; without the
    aerodynamics (aero=False) there is no drag to model, and the design-model drag's flight
    is the paper's law (D = 0)."""
    return tuple(("vtolgen" if not aero and k == "vtolgen-drag-model" else k, t)
                 for k, t in FLOOR_FLIGHTS[vehicle])


def run_floor(vehicle, jobs, rotor_noise=None, rotor_scale=None, aero=True):
    work = [(vehicle, "far-start", kind, t) for kind, t in floor_flights(vehicle, aero)]
    return fly_all(work, jobs, downsample=False,
                   fly_options={"rotor_noise": rotor_noise, "rotor_scale": rotor_scale,
                                "aero": aero})


# --margins: the controllers flown in every scenario (then the feedforward where it differs
# from the plain law, _flown_as)
MARGINS_FLIGHTS = ("vtolgen", "vtolgen-drag-model", "se3", "se3-margins")


def margins_jobs(vehicle, duration):
    return [(vehicle, s, k, duration) for kinds in (MARGINS_FLIGHTS, ("vtolgen-drag",))
            for s in F.SCENARIOS for k in _to_fly(s, kinds)]


def run_margins(vehicle, duration, jobs):
    return fly_all(margins_jobs(vehicle, duration), jobs)


def margins_table(vehicle, results, duration, tuned=None):
    """Markdown: SE3Control's gains and margins as shipped and at the presets' limits (`tuned`,
    default se3_margins.at_margins: the gains the se3-margins flights flew), then one row per
    scenario with every controller of MARGINS_FLIGHTS."""
    from . import se3_margins as M
    from rotorpy.controllers.quadrotor_control import SE3Control
    qp = F.vehicle_params(vehicle)
    head = [f"{vehicle} ({1e3 * qp['tau_m']:.0f} ms motors), SE3Control's roll/pitch/yaw "
            f"gains and the worst margins and damping of its sampled loop (se3_margins):", "",
            "| SE3Control | kp_pos, kd_pos (x, y) | kp_att, kd_att | gain x down .. x up | "
            "phase margin | smallest damping ratio | slowest decay rate |",
            "|---|---|---|---|---|---|---|"]
    tuned = M.at_margins(qp) if tuned is None else tuned
    for name, ctl in (("shipped", SE3Control(qp)), ("at the presets' limits (se3-margins)",
                                                    tuned)):
        m = [M.margins(ch, qp, ctl=ctl) for ch in M.CHANNELS]
        sigma, zeta = M.modes(qp, ctl=ctl)
        head.append(f"| {name} | {float(ctl.kp_pos[0]):.4g}, {float(ctl.kd_pos[0]):.4g} | "
                    f"{float(ctl.kp_att):.4g}, {float(ctl.kd_att):.4g} | "
                    f"x{max(x['gain_down'] for x in m):.3g} .. x{min(x['gain_up'] for x in m):.3g}"
                    f" | {min(x['phase_margin_deg'] for x in m):.1f} deg | {zeta:.3f} | "
                    f"{sigma:.3g} 1/s |")
    by = {(r["scenario"], r["controller"]): r for r in results}
    lines = head + ["", "| scenario | vtolgen (paper's law): error at 10 s / at %g s / below 1 cm "
                    "after | + drag feedforward | + drag in the design model | SE3Control as "
                    "shipped | SE3Control at the presets' limits | saturated samples after 1 s "
                    "|" % duration, "|---|---|---|---|---|---|---|"]
    for sc in F.SCENARIOS:
        cells, sat = _cells(sc, VTOLGEN + ("se3", "se3-margins"), lambda k: by.get((sc, k)))
        lines.append(f"| {LABEL[sc]} | {' | '.join(cells)} | {' / '.join(sat)} |")
    return "\n".join(lines)


def run_all(duration, jobs):
    return fly_all(jobs_of(duration), jobs)


def run_unit(vehicle, c, lim, duration, jobs, seed=0):
    """The length-unit extension measured (derive/units.py): the vehicle's preset re-tuned in
    a unit of c metres with the limits `lim` (SI; tuning.tune_in_length_unit), then every
    scenario flown with it (the paper's law and the design-model drag, in that unit; the
    circle also with the drag feedforward) beside SE3Control. Returns (tuning summary,
    results)."""
    from vtolgen.derive.units import in_length_unit
    from vtolgen.verify.gains.tuning import binding_limits, tune_in_length_unit
    cfg = config_mod.load(CONFIGS / f"{vehicle}.toml")
    tuned, best, tau, peak_thrust, peak_torque = tune_in_length_unit(
        cfg, c, lim, mode="practical", seed=seed)
    bind = binding_limits(in_length_unit(cfg, c), best, "practical", lim.in_length_unit(c))
    summary = {"vehicle": vehicle, "length_unit": c, "time_constant": tau,
               "binding": bind["binding"],
               "feasible": best.feasible, "gains_small_signal": best.gains,
               "peak_thrust": peak_thrust, "peak_torque": peak_torque.tolist(),
               "max_thrust": lim.max_thrust, "min_gain_margin": lim.min_gain_margin,
               "min_phase_margin_deg": lim.min_phase_margin_deg, "min_damping": lim.min_damping}
    work = []
    for s in F.SCENARIOS:
        kinds = _to_fly(s, ("vtolgen", "vtolgen-drag-model", "vtolgen-drag"))
        work += [(vehicle, s, k, duration, tuned, c) for k in kinds]
        work.append((vehicle, s, "se3", duration))
    return summary, fly_all(work, jobs)


def unit_table(summary, results, duration):
    """The length-unit measurement as markdown: the tuning line, then one row per scenario."""
    s = summary
    g = ", ".join(f"{k} {v:.4g}" for k, v in s["gains_small_signal"].items())
    binds = "; ".join(f"{k} ({', '.join(v)})" for k, v in s["binding"].items()) or "none"
    head = (f"{s['vehicle']}, length unit c = {s['length_unit']:g} m (extension: saturation "
            f"widths c m and c m/s), re-tuned with thrust <= {s['max_thrust']:.4g} N, margins "
            f"x{s['min_gain_margin']:g} / {s['min_phase_margin_deg']:g} deg, damping >= "
            f"{s['min_damping']:g}: slowest time "
            f"constant {s['time_constant']:.4g} s ({'feasible' if s['feasible'] else 'NOT feasible'}"
            f"; binding: {binds}"
            f"), manoeuvre peak thrust {s['peak_thrust']:.4g} N; gains in the unit c "
            f"(small-signal): {g}")
    by = {(r["scenario"], r["controller"]): r for r in results}
    lines = [head, "", "| scenario | vtolgen in the unit c: error at 10 s / at %g s / below 1 cm "
             "after | + drag feedforward | + drag in the design model | rotorpy SE3Control | "
             "saturated samples after 1 s |" % duration, "|---|---|---|---|---|---|"]
    for sc in F.SCENARIOS:
        cells, sat = _cells(sc, VTOLGEN + ("se3",), lambda k: by.get((sc, k)))
        lines.append(f"| {LABEL[sc]} | {' | '.join(cells)} | {' / '.join(sat)} |")
    return "\n".join(lines)


def _mm(x):
    if x is None:
        return "—"
    if x < 1e-4:
        return f"{x:.2g} m"
    if x >= 1.0:
        return f"{x:.3g} m"
    return f"{1e3 * x:.3g} mm" if x < 0.1 else f"{100 * x:.3g} cm"


def _flown_as(scen, kind):
    """The flight that stands for `kind` in `scen`: off the circle the drag feedforward is the
    plain law (r' = 0), flown once as "vtolgen"."""
    return "vtolgen" if kind == "vtolgen-drag" and scen != "circle-drag" else kind


def _cells(scen, kinds, get):
    """The cells of one scenario's row, one per controller of `kinds`, and its saturation counts:
    `get(kind)` gives a flight's result (None: not flown); the drag feedforward off the circle
    is the plain law (r' = 0), marked instead of flown again."""
    cells, sat = [], []
    for k in kinds:
        r = get(k)
        if r is None:
            ff = _flown_as(scen, k) != k
            cells.append("= vtolgen (r' = 0)" if ff else "not flown")
            sat.append("=" if ff else "—")
            continue
        m = r["metrics"]
        t1 = "—" if m["time_to_1cm_s"] is None else f"{m['time_to_1cm_s']:.1f} s"
        done = ("" if m.get("completed", True) else
                f" (stopped at {m['t_end']:.1f} s: {r['exit']})")
        cells.append(f"{_mm(m['err_10s_m'])} / {_mm(m['err_final_m'])} / {t1}{done}")
        sat.append(str(m["saturated_samples_after_1s"]))
    return cells, sat


def table(results, duration):
    by = {(r["vehicle"], r["scenario"], r["controller"]): r for r in results}
    lines = ["| vehicle | scenario | vtolgen (paper's law): error at 10 s / at %g s / below 1 cm "
             "after | vtolgen + drag feedforward (extension) | vtolgen + drag in the design "
             "model (extension) | rotorpy SE3Control | saturated samples after 1 s (vtolgen / "
             "+ff / +model / SE3) |" % duration,
             "|---|---|---|---|---|---|---|"]
    for v in VEHICLES:
        for s in F.SCENARIOS:
            cells, sat = _cells(s, VTOLGEN + ("se3",), lambda k: by.get((v, s, k)))
            lines.append(f"| {v} | {LABEL[s]} | {' | '.join(cells)} | {' / '.join(sat)} |")
    return "\n".join(lines)


# The targets of the comparison, each decided from the flights' metrics by `targets`: the
# hover with a constant force and lever torque below 1 cm within 10 s and below 1 mm at the end,
# the circle and the far start each at a lower error than SE3Control at the end, and no
# saturated sample after the first second in any scenario.
HOVER_1CM_BY = 10.0   # s
HOVER_END = 1e-3      # m


def _target_rows(get, duration):
    """(target, {vtolgen kind: (met, what decides it)}) for one vehicle; `get(scenario, kind)`
    is a flight's metrics (the drag feedforward off the circle: the plain law's)."""
    se3 = {s: get(s, "se3") for s in F.SCENARIOS}
    rows = []

    def row(name, test):
        rows.append((name, {k: test(k) for k in VTOLGEN}))

    def hover_by(k):
        t = get("hover-force", k)["time_to_1cm_s"]
        return (t is not None and t <= HOVER_1CM_BY,
                "not within the flight" if t is None else f"after {t:.1f} s")

    def hover_end(k):
        e = get("hover-force", k)["err_final_m"]
        return e < HOVER_END, _mm(e)

    def below_se3(scen):
        def test(k):
            e, ref = get(scen, k)["err_final_m"], se3[scen]["err_final_m"]
            return e < ref, f"{_mm(e)} against {_mm(ref)}"
        return test

    def unsaturated(k):
        n = sum(get(s, k)["saturated_samples_after_1s"] for s in F.SCENARIOS)
        return n == 0, f"{n} samples"

    row(f"hover, constant force + lever torque: below 1 cm within {HOVER_1CM_BY:g} s", hover_by)
    row(f"hover: below {_mm(HOVER_END)} at {duration:g} s", hover_end)
    row(f"circle: error at {duration:g} s below SE3Control's", below_se3("circle-drag"))
    row(f"start 2 m away: error at {duration:g} s below SE3Control's", below_se3("far-start"))
    row("no saturated sample after 1 s, in any scenario", unsaturated)
    return rows


def targets(results, duration):
    """Markdown: for each vehicle, each target of the comparison met ("yes") or not ("no") by
    each vtolgen column, with the number that decides it; a flight that is missing or stopped
    early is named instead of judged."""
    by = {(r["vehicle"], r["scenario"], r["controller"]): r for r in results}
    lines = ["| vehicle | target | vtolgen (paper's law) | + drag feedforward (extension) | "
             "+ drag in the design model (extension) |", "|---|---|---|---|---|"]
    # each flight once (off the circle the feedforward column is the plain law's flight)
    needed = [(s, k) for s in F.SCENARIOS for k in _to_fly(s, VTOLGEN + ("se3",))]
    for v in VEHICLES:
        missing = [f"{s} {k}" for s, k in needed
                   if (v, s, k) not in by or not by[(v, s, k)]["metrics"].get("completed", True)]
        if missing:
            lines.append(f"| {v} | not judged: {', '.join(missing)} not flown to the end | | | |")
            continue

        def get(s, k):
            return by[(v, s, _flown_as(s, k))]["metrics"]
        for name, cells in _target_rows(get, duration):
            lines.append(f"| {v} | {name} | " + " | ".join(
                f"{'yes' if ok else '**no**'}: {what}" for ok, what in cells.values()) + " |")
    return "\n".join(lines)


def plot(results, path):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    fig, axes = plt.subplots(len(VEHICLES), len(F.SCENARIOS), figsize=(13, 6.5), sharex=True)
    style = {"vtolgen": ("C0", "vtolgen (adaptive, C runtime)"),
             "vtolgen-drag": ("C2", "vtolgen + drag feedforward (extension)"),
             "vtolgen-drag-model": ("C1", "vtolgen + drag in the design model (extension)"),
             "se3": ("C3", "rotorpy SE3Control")}
    for r in results:
        ax = axes[VEHICLES.index(r["vehicle"]), F.SCENARIOS.index(r["scenario"])]
        col, lab = style[r["controller"]]
        ax.semilogy(r["t"], np.maximum(r["err"], FLOOR), color=col, label=lab, lw=1.2)
        ax.set_title(f"{r['vehicle']}: {LABEL[r['scenario']]}", fontsize=9)
        ax.axhline(0.01, color="0.6", lw=0.6, ls="--")
        ax.grid(True, which="major", lw=0.3)
    for ax in axes[-1]:
        ax.set_xlabel("time, s")
    for row in axes:
        row[F.SCENARIOS.index("circle-drag")].legend(fontsize=7, loc="lower right")
    for ax in axes[:, 0]:
        ax.set_ylabel("position error, m")
    fig.suptitle("rotorpy 3.0.0, motor dynamics and rotor drag on, 500 Hz (dashed: 1 cm; "
                 f"errors below {FLOOR:g} m drawn at {FLOOR:g})", fontsize=10)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def update_docs(md, img_src):
    text = DOC.read_text()
    block = (f"{md}\n\n![vtolgen against rotorpy's SE3Control in rotorpy](img/{IMG})")
    if BEGIN in text and END in text:
        head, rest = text.split(BEGIN, 1)
        tail = rest.split(END, 1)[1]
        text = head + BEGIN + "\n" + block + "\n" + END + tail
    else:
        raise RuntimeError(f"{DOC}: markers {BEGIN!r} / {END!r} not found")
    DOC.write_text(text)
    (ROOT / "docs" / "img" / IMG).write_bytes(Path(img_src).read_bytes())


def main(argv=None):
    from vtolgen.verify.gains.tuning import LIMIT_OPTIONS, add_limit_options, limit_options
    p = argparse.ArgumentParser(prog="python -m vtolgen.integrations.rotorpy.report",
                                description=__doc__.split("\n\n")[0])
    p.add_argument("--out", default="out/rotorpy")
    p.add_argument("--duration", type=float, default=30.0)
    p.add_argument("--jobs", type=int, default=2)
    p.add_argument("--update-docs", action="store_true")
    p.add_argument("--plot-only", action="store_true",
                   help="redraw from --out/results.json instead of flying")
    p.add_argument("--floor", action="store_true",
                   help="instead: fly --vehicle's far start on to the floating-point floor "
                        "(vtolgen with the design-model drag and SE3Control 45 s on the "
                        "Hummingbird, 60 s on the Crazyflie, SE3Control with the preset's "
                        "position stiffness 80 s and on the Crazyflie at its margins 80 s; "
                        "about 4 and 8 minutes) and write "
                        "floor-VEHICLE.md")
    p.add_argument("--length-unit", type=float, metavar="C",
                   help="instead: the length-unit extension (saturation widths C m, C m/s; "
                        "derive/units.py): --vehicle's preset re-tuned in that unit, every "
                        "scenario flown with it beside SE3Control; writes unit-VEHICLE.md")
    p.add_argument("--rotor-noise", type=float, metavar="SIGMA",
                   help="with --floor: white noise of SIGMA rad/s (seeded, the same for every "
                        "controller) added to the commanded rotor speeds, the loops' "
                        "sensitivity to a known actuator perturbation (floor-VEHICLE-noise.md)")
    p.add_argument("--rotor-scale", type=float, metavar="S",
                   help="with --floor: the same vehicle with its rotor speeds represented "
                        "1/sqrt(S) as large (flights.rescaled_rotors: equal in exact "
                        "arithmetic, so what changes is rounding; floor-VEHICLE-scaleS.md)")
    p.add_argument("--no-aero", action="store_true",
                   help="with --floor: rotorpy's aerodynamics off (no drag: the paper's model "
                        "of the vehicle exact; the design-model drag's flight becomes the "
                        "paper's law), what is left of the tail without model error "
                        "(floor-VEHICLE-noaero.md)")
    p.add_argument("--margins", action="store_true",
                   help="instead: every scenario of --vehicle with SE3Control also made to "
                        "keep the presets' margins and damping (x2 / 30 deg / 0.3), beside "
                        "vtolgen and SE3Control as shipped; writes margins-VEHICLE.md (about "
                        "6 minutes)")
    p.add_argument("--vehicle", choices=VEHICLES,
                   help="with --length-unit or --margins (default crazyflie) or --floor "
                        "(default hummingbird)")
    add_limit_options(p, "with --length-unit")
    a = p.parse_args(argv)
    if not (a.duration > 1 and a.jobs >= 1):
        p.error("--duration must be > 1 s and --jobs >= 1")
    if a.floor + (a.length_unit is not None) + a.margins > 1:
        p.error("--floor, --length-unit and --margins: one at a time")
    if a.vehicle is not None and a.length_unit is None and not (a.floor or a.margins):
        p.error("--vehicle: only with --length-unit, --floor or --margins")
    given = [f"--{n.replace('_', '-')}" for n, v in zip(LIMIT_OPTIONS, limit_options(a))
             if v is not None]
    if given and a.length_unit is None:
        p.error(f"{', '.join(given)}: only with --length-unit (the limits of its re-tuning)")
    if a.rotor_noise is not None and not a.floor:
        p.error("--rotor-noise: only with --floor")
    if a.rotor_noise is not None and not (np.isfinite(a.rotor_noise) and a.rotor_noise > 0):
        p.error(f"--rotor-noise: expected a finite standard deviation > 0 rad/s, got "
                f"{a.rotor_noise:g}")
    if a.no_aero and not a.floor:
        p.error("--no-aero: only with --floor")
    if a.no_aero and a.rotor_noise is not None:
        p.error("--no-aero: not with --rotor-noise (its linear prediction models the vehicle "
                "with its aerodynamics)")
    if a.rotor_scale is not None:
        if not a.floor:
            p.error("--rotor-scale: only with --floor")
        if a.rotor_noise is not None:
            p.error("--rotor-scale: not with --rotor-noise (its noise is in rad/s of the rotor "
                    "speed, which the scale changes)")
    vehicle = a.vehicle or ("hummingbird" if a.floor else "crazyflie")
    if a.rotor_scale is not None:
        try:
            scaled = F.rescaled_rotors(F.vehicle_params(vehicle), a.rotor_scale)
        except ValueError as e:
            p.error("--" + str(e).replace("_", "-", 1))
    out = Path(a.out)
    if a.length_unit is not None:
        from vtolgen.derive.units import check_unit
        from vtolgen.verify.gains.tuning import Limits
        try:
            c = check_unit(a.length_unit, "--length-unit")
            lim = Limits.default_for(config_mod.load(CONFIGS / f"{vehicle}.toml")).with_options(
                *limit_options(a))
        except ValueError as e:
            p.error(str(e))
        summary, res = run_unit(vehicle, c, lim, a.duration, a.jobs)
        md = unit_table(summary, res, a.duration)
        out.mkdir(parents=True, exist_ok=True)
        (out / f"unit-{vehicle}.md").write_text(md + "\n")
        (out / f"unit-{vehicle}.json").write_text(
            json.dumps({"summary": summary, "results": res}, default=float) + "\n")
        print(md)
        return 0
    out.mkdir(parents=True, exist_ok=True)
    if a.margins:
        md = margins_table(vehicle, run_margins(vehicle, a.duration, a.jobs), a.duration)
        (out / f"margins-{vehicle}.md").write_text(md + "\n")
        print(md)
        return 0
    if a.floor:
        md = floor_table(run_floor(vehicle, a.jobs, a.rotor_noise, a.rotor_scale,
                                   aero=not a.no_aero), a.rotor_noise)
        name = f"floor-{vehicle}" + ("" if a.rotor_noise is None else "-noise")
        if a.no_aero:
            name += "-noaero"
            md = ("rotorpy's aerodynamics off: no drag (the paper's model of the vehicle "
                  "exact)\n\n" + md)
        if a.rotor_noise is not None:
            md = (f"rotor speed command noise: {a.rotor_noise:g} rad/s (white, seeded)\n\n"
                  + md)
        if a.rotor_scale is not None:
            name += f"-scale{a.rotor_scale:g}"
            w = F.hover_rotor_speed(scaled)
            md = (f"rotor speeds represented 1/sqrt({a.rotor_scale:g}) as large "
                  f"(flights.rescaled_rotors): hover {w:.2f} rad/s, its floating-point quantum "
                  f"{np.spacing(w):.3g} rad/s\n\n" + md)
        (out / f"{name}.md").write_text(md + "\n")
        print(md)
        return 0
    if a.plot_only:
        try:
            res = json.loads((out / "results.json").read_text())
        except (OSError, ValueError) as e:
            p.error(f"--plot-only: cannot read {out / 'results.json'} ({e}); run without it first")
    else:
        res = run_all(a.duration, a.jobs)
    md = (table(res, a.duration) + "\n\nThe comparison's targets, decided from the same "
          "flights (`report.targets`):\n\n" + targets(res, a.duration))
    (out / "results.json").write_text(json.dumps(res) + "\n")
    (out / "comparison.md").write_text(md + "\n")
    plot(res, out / IMG)
    print(md)
    if a.update_docs:
        update_docs(md, out / IMG)
        print(f"updated {DOC}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
