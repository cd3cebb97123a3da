"""The named closed-loop scenarios of the simulation, and the Theorem 1 verdicts on them.

Every scenario runs the plant (3)-(6) with the disturbance force F_d of the config's [plant]
section (the "wind", theta_a = F_d / m); whether the disturbance torque eps_M S(z_hat) R F_d of (6)
and the coupling term of (4) are on is part of the scenario. The vehicle starts level and at rest
unless said otherwise; the estimates start at zero.

  hover-wind            hover at r = (0, 0, -1) m (1 m up, NED) from rest at the reference, with
                        the constant wind force F_d at the centre of mass (eps_M = 0).
  circle-wind           horizontal circle, radius 1.5 m, 0.8 rad/s (||r''|| = 0.96 m/s^2), from
                        rest at r(0) (an initial velocity error of 1.2 m/s), wind, eps_M = 0.
  figure-eight-torque   lemniscate of Gerono, a = 1.5 m, 0.6 rad/s, with a 0.3 m vertical
                        oscillation; wind and the disturbance torque (eps_M of the config).
  upside-down           hover reference; the vehicle starts rotated by 179 deg about body x
                        (q0 = cos(89.5 deg) ~ 0.009): the global claim of Theorem 1; wind + torque.
  far-start             hover reference at (0, 0, -1); the vehicle starts at (8, -6, -4), 10.4 m
                        away (the saturations z(.) of (29) bound mu_d); wind + torque.
  point-to-point        rest-to-rest move (0, 0, -1) -> (4, 3, -2) in 6 s starting at t = 1 s,
                        degree-9 smooth step; wind + torque.
  point-to-point-generator  the same move as a setpoint JUMP at t = 1 s, made C^4 with bounded
                        speed (1.5 m/s) and acceleration (1.2 m/s^2) by the C reference
                        generator of runtime/vtolgen_refgen.h (the reference a flight stack
                        would feed the runtime); wind + torque.
  heading-ramp          (extension) the circle with the heading turning at 0.5 rad/s from 0 (a
                        full turn every 12.6 s, psi never wrapped); wind, eps_M = 0.
  heading-step          (extension) the figure-eight with a heading step 0 -> 90 deg at t = 5 s
                        (psi' = psi'' = 0: no derivative information at the jump); wind + torque.
  flipped-start         (extension) hover, at rest on the reference, level, but measured as
                        q = (-1, 0, 0, 0): the runtime's hemisphere choice must not turn the
                        vehicle (the paper's law, h = +1, turns it a full turn).
  sign-flip             (extension) the figure-eight with the measured quaternion's sign flipped
                        from t = 2 s on: the hemisphere choice makes it the same flight.
  coupling              the figure-eight with the coupling term -(1/(m l)) R^T S(z_hat) u of (4)
                        ON, l = plant.lever_arm of the config (m l = 0.2 kg m by default, far
                        from the m l >> 1 the design assumes); wind + torque. `coupling_sweep`
                        repeats it over m l to show where the neglected term starts to matter.

Gain sets (`GAIN_SETS`): "config" runs the config as given. "theorem" replaces its [gains] by
the vehicle's theorem gain set, which satisfies every sufficient condition of Theorem 1, (59)
and (62)-(63) (verify/gains/conditions.py; tuned by `vtolgen gains --tune theorem`, docs/gains.md): for a
config FILE.toml the file FILE-theorem.toml beside it when there is one (the presets have
theirs), else configs/theorem.toml when the config's vehicle is that file's (the 1 kg default);
for any other vehicle it is an error (theorem gains are per vehicle: another vehicle's diverge).
The default config violates (62)-(63) (it is tuned for practical response): the comparison
shows both.

Theorem 1 verdicts (`theorem1_verdicts`): p~ -> 0 (final ||p~|| below 1 cm and a time after
which it stays below 1 cm), ||theta_i_hat|| < delta_i + eps_alpha[i] at every sample,
theta1_hat -> theta_a (final ||theta1_hat - theta_a|| below THETA1_TOL of ||theta_a||), the heading
error (extension: twist of Q minus psi, sim.heading_error) -> 0 (final below HEADING_TOL_DEG), and in
the continuous setting with the coupling off, V2 of (66) nonincreasing within the integration
error (`v2_check`).
"""
import math
from dataclasses import dataclass, field

import numpy as np

from vtolgen.derive.actuators import actuator_limits

from vtolgen.verify.closed_loop import plant as plant_mod
from vtolgen.verify.closed_loop import sim
from vtolgen.verify.closed_loop import trajectories as tr

THETA1_TOL = 0.02          # theta1_hat -> theta_a: final error below 2 % of ||theta_a||
P_TOL = 0.01               # p~ -> 0: "reached" means below 1 cm to the end of the run
HEADING_TOL_DEG = 0.5      # heading error -> 0 (extension): final error below 0.5 deg

def _theorem_gains():
    """The [gains] of configs/theorem.toml: every sufficient condition of Theorem 1 holds
    (`vtolgen gains --config configs/theorem.toml --strict`; docs/gains.md)."""
    from vtolgen.paths import CONFIGS
    from vtolgen.derive.config import SCHEMA, load
    values = load(CONFIGS / "theorem.toml").values
    return {k: values[k] for k in SCHEMA["gains"]}


THEOREM_GAINS = _theorem_gains()
GAIN_SETS = {"config": {}, "theorem": THEOREM_GAINS}


def theorem_gains_for(cfg):
    """The theorem gain set of cfg's vehicle (module docstring) and the saturation width it
    was tuned for (the length-unit extension; 1, the paper's, for the shipped sets); ValueError
    when there is none."""
    from pathlib import Path

    from vtolgen.paths import CONFIGS
    from vtolgen.derive.config import SCHEMA, load
    own = Path(cfg.path).with_name(Path(cfg.path).stem + "-theorem.toml")
    if Path(cfg.path).stem.endswith("-theorem"):
        return {k: cfg.values[k] for k in SCHEMA["gains"]}, cfg.saturation_width
    if own.exists():
        t = load(own)
        return {k: t.values[k] for k in SCHEMA["gains"]}, t.saturation_width
    thm = load(CONFIGS / "theorem.toml")
    same = all(np.array_equal(np.asarray(cfg.values[k]), np.asarray(thm.values[k]))
               for k in ("mass", "inertia"))
    if not same:
        raise ValueError(f"no theorem gain set for the vehicle of {cfg.path} (theorem gains are "
                         f"per vehicle): write one with `vtolgen gains --config {cfg.path} --tune "
                         f"theorem --start similar --write {own}`")
    return THEOREM_GAINS, thm.saturation_width


def config_for(cfg, gain_set="config"):
    """The config with a named gain set applied ("theorem": the vehicle's own, see the module
    docstring, flown with the saturation width it was tuned for, not cfg's)."""
    if gain_set not in GAIN_SETS:
        raise ValueError(f"unknown gain set {gain_set!r} (one of {', '.join(GAIN_SETS)})")
    if gain_set == "theorem":
        gains, width = theorem_gains_for(cfg)
        out = cfg.replace(**gains)
        out.saturation_width = width
        return out
    return cfg.replace(**GAIN_SETS[gain_set]) if GAIN_SETS[gain_set] else cfg


@dataclass(frozen=True)
class Scenario:
    name: str
    summary: str
    make_trajectory: object           # () -> Trajectory
    start: dict                       # p, v, q, omega of the initial state (missing: from r(0))
    duration: float                   # s, `make sim`
    short_duration: float             # s, the tests
    plant: dict = field(default_factory=dict)   # [plant] overrides; "eps_M": None keeps the config's
    coupling_scenario: bool = False
    sign_flip_at: float = None        # s: the controller is given -Q from then on (extension)

    def trajectory(self):
        return self.make_trajectory()

    def initial_state(self, traj):
        r = traj.derivatives(0.0)
        s = self.start
        return plant_mod.initial_state(s.get("p", r[0]), s.get("v", (0.0, 0.0, 0.0)),
                                       s.get("q", (1.0, 0.0, 0.0, 0.0)),
                                       s.get("omega", (0.0, 0.0, 0.0)))

    def plant_params(self, cfg):
        over = {k: v for k, v in self.plant.items() if v is not None}
        return plant_mod.plant_params(cfg, **over)


HOVER = (0.0, 0.0, -1.0)
SCENARIOS = {s.name: s for s in [
    Scenario("hover-wind", "hover with a constant wind force (no disturbance torque)",
             lambda: tr.Hover(HOVER), {}, 40.0, 4.0, {"eps_M": 0.0, "coupling": False}),
    Scenario("circle-wind", "circle r = 1.5 m at 0.8 rad/s with wind, from rest",
             lambda: tr.Circle(HOVER, 1.5, 0.8), {}, 40.0, 4.0, {"eps_M": 0.0, "coupling": False}),
    Scenario("figure-eight-torque", "figure-eight with wind and the disturbance torque",
             lambda: tr.Lemniscate(HOVER, 1.5, 0.6, 0.3), {}, 40.0, 4.0, {"coupling": False}),
    Scenario("upside-down", "start rotated 179 deg (q0 ~ 0.009): the global claim",
             lambda: tr.Hover(HOVER),
             {"q": plant_mod.axis_angle_quaternion((1.0, 0.0, 0.0), math.radians(179.0))},
             40.0, 4.0, {"coupling": False}),
    Scenario("far-start", "start 10.4 m from the reference",
             lambda: tr.Hover(HOVER), {"p": (8.0, -6.0, -4.0)}, 60.0, 4.0, {"coupling": False}),
    Scenario("point-to-point", "smooth rest-to-rest move of 5.1 m in 6 s",
             lambda: tr.PointToPoint(HOVER, (4.0, 3.0, -2.0), 1.0, 6.0), {}, 40.0, 4.0,
             {"coupling": False}),
    Scenario("point-to-point-generator",
             "setpoint jump of 5.1 m at t = 1 s through the C reference generator (v 1.5 m/s, a 1.2 m/s^2)",
             lambda: tr.Generated([(0.0, HOVER, 0.0), (1.0, (4.0, 3.0, -2.0), 0.0)], 1.5, 1.2),
             {}, 40.0, 4.0, {"coupling": False}),
    Scenario("heading-ramp", "circle with the heading turning at 0.5 rad/s (extension)",
             lambda: tr.Headed(tr.Circle(HOVER, 1.5, 0.8), tr.HeadingRamp(0.5)), {}, 40.0, 4.0,
             {"eps_M": 0.0, "coupling": False}),
    Scenario("heading-step", "figure-eight with a heading step to 90 deg at 5 s (extension)",
             lambda: tr.Headed(tr.Lemniscate(HOVER, 1.5, 0.6, 0.3),
                               tr.HeadingStep(math.pi / 2, 5.0)), {}, 40.0, 8.0,
             {"coupling": False}),
    Scenario("flipped-start", "level at rest on the reference, measured as q = (-1, 0, 0, 0)",
             lambda: tr.Hover(HOVER), {"q": (-1.0, 0.0, 0.0, 0.0)}, 40.0, 4.0,
             {"coupling": False}),
    Scenario("sign-flip", "figure-eight, the measured quaternion's sign flipped from 2 s on",
             lambda: tr.Lemniscate(HOVER, 1.5, 0.6, 0.3), {}, 40.0, 4.0, {"coupling": False},
             sign_flip_at=2.0),
    Scenario("coupling", "figure-eight with the coupling term of (4) on (m l from the config)",
             lambda: tr.Lemniscate(HOVER, 1.5, 0.6, 0.3), {}, 40.0, 4.0, {"coupling": True},
             coupling_scenario=True),
]}


def get(name):
    if name not in SCENARIOS:
        raise KeyError(f"unknown scenario {name!r}; `vtolgen sim --list` lists them "
                       f"({', '.join(SCENARIOS)})")
    return SCENARIOS[name]


def run(scn, cfg, controller="adaptive", mode="zoh", rate=500.0, duration=None, progress=False,
        plant_overrides=None, generated=None):
    """One run of a scenario: checks the reference against Assumption 1 first. generated: the
    folder of the generated C (default: the committed generated/)."""
    traj = scn.trajectory()
    traj.check(cfg)
    pp = scn.plant_params(cfg)
    if plant_overrides:
        pp = pp.with_(**plant_overrides)
    ctl = sim.make_controller(controller, cfg, generated=generated)
    opts = sim.SimOptions(duration=duration or scn.duration, rate=rate, mode=mode,
                          limits=actuator_limits(cfg), progress=progress,
                          sign_flip_at=scn.sign_flip_at)
    res = sim.simulate(ctl, traj, scn.initial_state(traj), pp, opts,
                       label=f"{scn.name} / {ctl.name}")
    res.meta.update(scenario=scn.name, summary=scn.summary)
    return res


# --- Theorem 1 ------------------------------------------------------------------------------

# V2 is a sum of about 60 rounded terms of magnitude <= V2(0): its evaluation error is below
# ~1e-14 V2(0). A rise below V2_ROUNDOFF * V2(0) is rounding, not an increase.
V2_ROUNDOFF = 1e-12


def v2_check(scn, cfg, rate=500.0, duration=None, backend="adaptive-c", generated=None):
    """V2 of (66) along the continuous-setting trajectory (controller inside the integrator,
    coupling off), at `rate` and at twice `rate`. The integration error of the coarse run is
    estimated by Richardson: |V2_h - V2_h/2| at the common samples (RK4: the coarse error is
    16/15 of it). Verdict: the largest rise of V2_h over the run is below twice that estimate
    plus the rounding floor. generated: the folder of the generated C (e.g. a drag build)."""
    if scn.plant.get("coupling"):
        raise ValueError(f"{scn.name}: the V2 check needs the coupling off (it is in the design model)")
    coarse = run(scn, cfg, backend, "continuous", rate, duration, generated=generated)
    fine = run(scn, cfg, backend, "continuous", 2 * rate, duration, generated=generated)
    V = sim.lyapunov_V2_66(coarse, cfg)
    Vf = sim.lyapunov_V2_66(fine, cfg)[::2]
    if Vf.shape != V.shape:
        raise AssertionError("coarse and fine V2 samples do not align")
    integ = float(np.max(np.abs(V - Vf)) * 16.0 / 15.0)
    floor = V2_ROUNDOFF * abs(V[0])
    rise = sim.max_rise(V)
    dV = np.diff(V)
    return {"V2_initial": float(V[0]), "V2_final": float(V[-1]), "max_rise": rise,
            "max_rise_fine": sim.max_rise(sim.lyapunov_V2_66(fine, cfg)),
            "integration_error": integ, "tolerance": 2 * integ + floor,
            "largest_step_increase": float(max(0.0, np.max(dV))),
            "nonincreasing": bool(rise <= 2 * integ + floor), "result": coarse}


def theorem1_verdicts(res, cfg, v2=None):
    """Theorem 1's claims on one adaptive run: numbers and pass/fail (res: a SimResult of the
    adaptive controller; v2: a v2_check dict or None)."""
    c = sim.theorem1_checks(res, cfg)
    th1_rel = c["theta1_final_error"] / c["theta_a_norm"] if c["theta_a_norm"] > 0 else None
    out = {
        "final_error_m": c["final_error_m"], "time_to_1cm_s": c["time_to_1cm_s"],
        "p_converged": bool(c["final_error_m"] < P_TOL and c["time_to_1cm_s"] is not None),
        "max_est_norm": c["max_est_norm"], "est_bound": c["est_bound"],
        "est_inside_bound": c["est_inside_bound"],
        "theta1_final_error": c["theta1_final_error"], "theta1_rel_error": th1_rel,
        "theta1_converged": bool(th1_rel is not None and th1_rel < THETA1_TOL),
        "theta_a": c["theta_a"], "theta_b": c["theta_b"],
        "theta1_final": c["theta1_final"], "theta2_final": c["theta2_final"],
        "theta3_final": c["theta3_final"],
        "final_heading_error_deg": c["final_heading_error_deg"],
        "time_to_1deg_heading_s": c["time_to_1deg_heading_s"],
        "heading_converged": bool(c["final_heading_error_deg"] < HEADING_TOL_DEG),
    }
    if v2 is not None:
        out["V2"] = {k: v for k, v in v2.items() if k != "result"}
    return out


def gain_conditions(cfg):
    """The hypotheses of Theorem 1 for the config (verify/gains/conditions.py): whether (62)-(63)
    can hold (an eps_q interval exists), mu_d3_bar of (59), and the verdict over every row of
    kind "condition" (signs, symmetry, Assumptions 1-2 against the plant, (59), (62), (63)).
    With a [gains] saturation_width c (the length-unit extension) they are those of the unit
    c, where the runtime runs the paper's law (mu_d3_bar then in units of c m/s^2)."""
    from vtolgen.derive.units import in_flight_unit
    from vtolgen.verify.gains import conditions as gains
    cfg = in_flight_unit(cfg)
    eps_q, interval = gains.eps_q_choice(cfg)
    mu3 = float(gains.mu_d3_bar_59(cfg))
    rows, _ = gains.evaluate(cfg, extremes=False)
    failing = [r.key for r in rows if r.kind == "condition" and not r.passed]
    return {"eps_q_interval": [float(a) for a in interval] if interval else None,
            "conditions_62_63": interval is not None,
            "mu_d3_bar_59": mu3, "mu_d3_bar_below_g": mu3 < cfg.values["gravity"],
            "hypotheses_hold": not failing, "failing_hypotheses": failing}


def coupling_sweep(cfg, ml_values=(math.inf, 10.0, 2.0, 1.0, 0.5, 0.2, 0.1, 0.05),
                   controllers=("adaptive",), rate=500.0, duration=None, scenario="coupling"):
    """The coupling scenario over m l (kg m; inf = coupling off): per value the RMS error, the
    final error and the late error (the largest error over the last third of the run: what is
    left once the start transient, which dominates the RMS, is over), or the reason of a
    divergence."""
    scn = get(scenario)
    m = cfg.values["mass"]
    rows = []
    for ml in ml_values:
        over = {"coupling": False} if math.isinf(ml) else {"coupling": True, "lever_arm": ml / m}
        row = {"m_l": ml}
        for c in controllers:
            try:
                res = run(scn, cfg, c, "zoh", rate, duration, plant_overrides=over)
                met = sim.metrics(res, m, cfg.values["gravity"])
                e = np.linalg.norm(res.p_err, axis=1)
                row[c] = {"rms_error_m": met["rms_error_m"], "final_error_m": met["final_error_m"],
                          "late_error_m": float(np.max(e[2 * len(e) // 3:])),
                          "peak_torque_Nm": met["peak_torque_Nm"], "diverged": None}
            except sim.SimulationError as e:
                row[c] = {"rms_error_m": None, "final_error_m": None, "late_error_m": None,
                          "peak_torque_Nm": None, "diverged": str(e)}
        rows.append(row)
    return rows


MATTERS_FLOOR = 1e-3   # m: a change of the late error below 1 mm does not matter to a tracker


def coupling_matters_below(rows, controller="adaptive", rel=0.10, key="late_error_m",
                           floor=MATTERS_FLOOR):
    """The largest m l of the sweep at which `key` (default: the late error) exceeds the
    coupling-off value by more than rel * value + floor (or the run diverged); None if never."""
    base = next(r for r in rows if math.isinf(r["m_l"]))[controller][key]
    worse = [r["m_l"] for r in rows if not math.isinf(r["m_l"]) and
             (r[controller][key] is None or r[controller][key] > (1 + rel) * base + floor)]
    return max(worse) if worse else None
