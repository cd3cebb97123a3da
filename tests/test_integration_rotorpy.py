"""The rotorpy integration (integrations/rotorpy/, `vtolgen[rotorpy]`): the controller class in
rotorpy 3.0.0's own Environment, flying rotorpy's vehicles with their motor dynamics and
aerodynamics. Short flights here (a few seconds each; the README's example as printed, 10 s);
`make sim` flies the 30 s comparison against rotorpy's SE3Control (docs/simulation.md)."""
import math

import numpy as np
import pytest

pytest.importorskip("rotorpy", reason="the rotorpy extra is installed by `make venv`")

from vtolgen.paths import CONFIGS  # noqa: E402
from vtolgen.derive import config as config_mod  # noqa: E402
from vtolgen.integrations.rotorpy import VtolgenController  # noqa: E402
from vtolgen.integrations.rotorpy import flights as F  # noqa: E402
from vtolgen.integrations.rotorpy.vehicle import (DisturbedMultirotor, allocation,  # noqa: E402
                                                  ned_to_enu)


def test_allocation_inverts_rotorpy_geometry():
    """allocation(qp) maps (thrust, torque FLU) to rotor thrusts that rotorpy's own wrench
    model turns back into the same thrust and torque (aero off, no airspeed)."""
    qp = F.vehicle_params("crazyflie")
    veh = DisturbedMultirotor(qp, aero=False)
    wrench = np.array([0.35, 1e-3, -2e-3, 5e-4])
    f = allocation(qp) @ wrench
    w = np.sqrt(f / qp["k_eta"])
    FB, MB = veh.compute_body_wrench(np.zeros(3), w, np.zeros(3))
    np.testing.assert_allclose(FB, [0, 0, wrench[0]], atol=1e-15)
    np.testing.assert_allclose(MB, wrench[1:], rtol=1e-10, atol=1e-15)


def test_controller_goes_through_the_frame_adapter():
    """The ENU/FLU call equals the NED/FRD step of a second runtime on the mapped state
    (runtime/vtolgen_frames.h: positions (y, x, -z), FLU -> FRD body)."""
    cfg = config_mod.load(CONFIGS / "crazyflie.toml")
    qp = F.vehicle_params("crazyflie")
    ctl = VtolgenController(cfg, qp)
    from vtolgen.verify.bindings.runtime import Runtime
    ref_rt = Runtime(cfg, "double", dt_max=0.05)
    rng = np.random.default_rng(3)
    q = rng.normal(size=4)
    q /= np.linalg.norm(q)
    state = {"x": rng.normal(size=3), "v": rng.normal(size=3), "q": q, "w": rng.normal(size=3)}
    flat = {k: rng.normal(size=3) * 0.1 for k in ("x", "x_dot", "x_ddot", "x_dddot",
                                                  "x_ddddot")}
    out = ctl.update(0.0, state, flat)
    # the same in NED/FRD: Q_NED<-FRD = -(q_A (x) Q_ENU<-FLU (x) q_B), scalar first
    s = 1 / np.sqrt(2)
    qa, qb = np.array([0, s, s, 0]), np.array([0, 1.0, 0, 0])

    def mul(a, b):
        return np.concatenate([[a[0] * b[0] - a[1:] @ b[1:]],
                               a[0] * b[1:] + b[0] * a[1:] + np.cross(a[1:], b[1:])])
    Q = -mul(mul(qa, np.concatenate([[q[3]], q[:3]])), qb)
    x = np.concatenate([ned_to_enu(state["x"]), ned_to_enu(state["v"]), Q,
                        state["w"] * np.array([1, -1, -1])])
    ref = np.concatenate([ned_to_enu(flat[k]) for k in ("x", "x_dot", "x_ddot", "x_dddot",
                                                         "x_ddddot")]
                         + [[np.pi / 2, 0.0, 0.0]])  # no yaw key: psi_ENU = 0 is NED pi/2
    st, y = ref_rt.step(x, ref, ctl.dt0)
    assert st == "OK" and ctl.last_status == "OK"
    o = ref_rt.unpack(y)
    assert out["cmd_thrust"] == pytest.approx(float(o["thrust"]), rel=1e-12)
    np.testing.assert_allclose(out["cmd_moment"], np.asarray(o["torque"]) * [1, -1, -1],
                               rtol=1e-12, atol=1e-18)


@pytest.mark.parametrize("vehicle", ["crazyflie", "hummingbird"])
def test_short_hover_with_force_in_rotorpy(vehicle):
    """3 s of the hover-with-force case in rotorpy's Environment (motor lag, rotor drag on,
    500 Hz): every step OK, no motor command saturated after the first second, and theta1_hat
    on its way to theta_a = F_d / m (closer than half its norm)."""
    cfg = config_mod.load(CONFIGS / f"{vehicle}.toml")
    r = F.fly(vehicle, "hover-force", "vtolgen", cfg, duration=3.0)
    m = r["metrics"]
    assert m["completed"] and m["saturated_samples_after_1s"] == 0
    qp = F.vehicle_params(vehicle)
    _, _, force, _ = F.scenario("hover-force", qp, cfg)
    theta_a_ned = ned_to_enu(force) / qp["mass"]          # the map is its own inverse
    est = r["estimates"][0:3]
    assert np.linalg.norm(est - theta_a_ned) < 0.5 * np.linalg.norm(theta_a_ned)


def test_drag_feedforward_feeds_only_the_reference_derivatives():
    """drag=0 is the paper's controller bit for bit; drag=D is the same runtime fed
    r2 + D r1, r3 + D r2, r4 + D r3 (r_k the k-th derivative); a bad D is refused."""
    cfg = config_mod.load(CONFIGS / "hummingbird.toml")
    qp = F.vehicle_params("hummingbird")
    rng = np.random.default_rng(5)
    state = {"x": rng.normal(size=3) * 0.1, "v": rng.normal(size=3) * 0.3,
             "q": np.array([0.0, 0.0, 0.0, 1.0]), "w": rng.normal(size=3) * 0.1}
    keys = ("x", "x_dot", "x_ddot", "x_dddot", "x_ddddot")
    flat = {k: rng.normal(size=3) * 0.2 for k in keys}
    plain = VtolgenController(cfg, qp).update(0.0, state, flat)
    zero = VtolgenController(cfg, qp, drag=[0.0, 0.0, 0.0]).update(0.0, state, flat)
    assert plain["cmd_thrust"] == zero["cmd_thrust"]
    assert np.array_equal(plain["cmd_moment"], zero["cmd_moment"])
    D = np.array([0.4, 0.4, 0.8])
    with_d = VtolgenController(cfg, qp, drag=D).update(0.0, state, flat)
    shifted = dict(flat)
    for i in (2, 3, 4):
        shifted[keys[i]] = flat[keys[i]] + D * flat[keys[i - 1]]
    ref = VtolgenController(cfg, qp).update(0.0, state, shifted)
    assert with_d["cmd_thrust"] == ref["cmd_thrust"]
    assert np.array_equal(with_d["cmd_moment"], ref["cmd_moment"])
    assert with_d["cmd_thrust"] != plain["cmd_thrust"]
    for bad in ([-0.1, 0, 0], [0.1, 0.1], [float("nan")] * 3):
        with pytest.raises(ValueError, match="drag"):
            VtolgenController(cfg, qp, drag=bad)


def test_drag_model_option_is_the_drag_build():
    """drag_mode="model" (the drag extension in the design model) runs a drag build with D
    mapped ENU -> NED; D = 0 there is the paper's controller bit for bit (the D = 0 drag build
    computes the default build's numbers); a non-zero D changes the command; a bad mode or D
    is refused."""
    from vtolgen.verify.bindings.runtime import Runtime
    cfg = config_mod.load(CONFIGS / "hummingbird.toml")
    qp = F.vehicle_params("hummingbird")
    rng = np.random.default_rng(6)
    state = {"x": rng.normal(size=3) * 0.1, "v": rng.normal(size=3) * 0.5,
             "q": np.array([0.05, -0.02, 0.1, 0.99]) / np.linalg.norm([0.05, -0.02, 0.1, 0.99]),
             "w": rng.normal(size=3) * 0.1}
    flat = {k: rng.normal(size=3) * 0.2 for k in ("x", "x_dot", "x_ddot", "x_dddot", "x_ddddot")}
    plain = VtolgenController(cfg, qp).update(0.0, state, flat)
    zero_ctl = VtolgenController(cfg, qp, drag=[0.0, 0.0, 0.0], drag_mode="model")
    assert zero_ctl.rt.cfg.drag is not None and zero_ctl.drag is None
    zero = zero_ctl.update(0.0, state, flat)
    assert plain["cmd_thrust"] == zero["cmd_thrust"]
    assert np.array_equal(plain["cmd_moment"], zero["cmd_moment"])
    D = np.array([[0.4, 0.05, 0.0], [0.0, 0.5, 0.0], [0.0, 0.0, 0.8]])       # ENU
    ctl = VtolgenController(cfg, qp, drag=D, drag_mode="model")
    np.testing.assert_array_equal(ctl.rt.cfg.drag, [[0.5, 0.0, 0.0], [0.05, 0.4, 0.0],
                                                    [0.0, 0.0, 0.8]])           # NED
    out = ctl.update(0.0, state, flat)
    assert out["cmd_thrust"] != plain["cmd_thrust"]
    # the same numbers as the drag build's runtime called directly with the NED D
    direct = Runtime(cfg.replace(drag=ctl.rt.cfg.drag), "double", dt_max=0.05,
                     generated=F.drag_build_folder(cfg.n))
    x = np.concatenate([state["x"], state["v"], state["q"], state["w"]])
    ref = np.concatenate([flat[k] for k in ("x", "x_dot", "x_ddot", "x_dddot", "x_ddddot")]
                         + [[0.0, 0.0, 0.0]])
    st, cmd, _ = direct.step_enu_flu(x, ref, ctl.dt0)
    assert st == "OK" and float(cmd[0]) == out["cmd_thrust"]
    with pytest.raises(ValueError, match="drag_mode"):
        VtolgenController(cfg, qp, drag=D, drag_mode="both")
    with pytest.raises(ValueError, match="drag"):
        VtolgenController(cfg, qp, drag=[-0.1, 0.4, 0.8], drag_mode="model")


def test_short_circle_with_the_drag_model_in_rotorpy():
    """3 s of the drag circle on rotorpy's hummingbird (rotor drag on, motor lag, 500 Hz) with
    the drag extension in the design model (D from rotorpy's rotor drag): every step OK, no
    saturated motor command after the first second, and a smaller error at 3 s than the
    paper's law in the same flight."""
    cfg = config_mod.load(CONFIGS / "hummingbird.toml")
    model = F.fly("hummingbird", "circle-drag", "vtolgen-drag-model", cfg, duration=3.0)
    paper = F.fly("hummingbird", "circle-drag", "vtolgen", cfg, duration=3.0)
    m, p = model["metrics"], paper["metrics"]
    print("circle with drag, error at 3 s: drag model", m["err_final_m"], "paper's law",
          p["err_final_m"])
    assert m["completed"] and m["saturated_samples_after_1s"] == 0
    assert m["err_final_m"] < p["err_final_m"]


def test_disturbed_multirotor_adds_the_force_and_its_lever_torque():
    """DisturbedMultirotor's state derivative minus rotorpy's own: F / m in v' and
    I^-1 ((0, 0, -eps_M) x R^T F) in w', at a tilted attitude; rotation_matrix is scipy's."""
    from scipy.spatial.transform import Rotation

    from vtolgen.integrations.rotorpy.vehicle import rotation_matrix
    qp = F.vehicle_params("hummingbird")
    Fe, eps = np.array([0.3, -0.2, 0.1]), 0.04
    a = DisturbedMultirotor(qp, force_enu=Fe, eps_M=eps)
    b = DisturbedMultirotor(qp)
    q = np.array([0.1, -0.2, 0.05, 0.97])
    q /= np.linalg.norm(q)
    s = np.concatenate([np.zeros(3), [0.3, 0.1, 0], q, [0.2, -0.1, 0.3], np.zeros(3),
                        np.full(4, 470.0)])
    d = a._s_dot_fn(0.0, s, np.full(4, 480.0)) - b._s_dot_fn(0.0, s, np.full(4, 480.0))
    R = Rotation.from_quat(q).as_matrix()
    np.testing.assert_allclose(rotation_matrix(q), R, atol=1e-15)
    np.testing.assert_allclose(d[3:6], Fe / qp["mass"], rtol=1e-12)
    np.testing.assert_allclose(d[10:13], a.inv_inertia @ np.cross([0, 0, -eps], R.T @ Fe),
                               rtol=1e-10)
    assert np.all(d[np.r_[0:3, 6:10, 13:20]] == 0)


def test_report_table_marks_each_controller_and_saturation():
    """The make-sim table (integrations/rotorpy/report.py) from synthetic results of the
    report's own flights (jobs_of): one row per vehicle and scenario, the drag feedforward only
    flown on the circle (the same law where r' = 0), the numbers in the units the docs read, a
    saturated flight counted, a flight left out marked."""
    from vtolgen.integrations.rotorpy import report as R
    res = []
    for v, s, c, _ in R.jobs_of(30.0):
        m = {"err_10s_m": 0.2, "err_final_m": 3e-3 if c != "se3" else 2e-8,
             "time_to_1cm_s": 7.04 if c != "se3" else None,
             "saturated_samples_after_1s": 5 if (v, s, c) == ("crazyflie", "far-start",
                                                                "se3") else 0,
             "completed": True, "t_end": 30.0}
        res.append({"vehicle": v, "scenario": s, "controller": c, "metrics": m, "exit": "done"})
    lines = R.table(res, 30.0).splitlines()
    assert len(lines) == 2 + len(R.VEHICLES) * len(F.SCENARIOS)
    hover = next(x for x in lines if "crazyflie" in x and "hover" in x)
    assert "= vtolgen (r' = 0)" in hover and hover.count("20 cm / 3 mm / 7.0 s") == 2
    assert "2e-08 m / —" in hover and "not flown" not in hover
    far = next(x for x in lines if "crazyflie" in x and "2 m away" in x)
    assert far.endswith("| 0 / = / 0 / 5 |")
    partial = R.table([r for r in res if r["controller"] != "vtolgen-drag-model"], 30.0)
    assert "not flown" in next(x for x in partial.splitlines() if "hover" in x)
    circle = next(x for x in lines if "crazyflie" in x and "circle" in x)
    assert circle.count("20 cm / 3 mm / 7.0 s") == 3 and circle.endswith("| 0 / 0 / 0 / 0 |")


def test_report_targets_are_decided_by_the_metrics():
    """report.targets: each target of the comparison judged per vtolgen column from the
    flights' own metrics (the feedforward off the circle by the plain law's flight), a target
    missed marked "no" with its number, and a vehicle with a flight missing or stopped early
    not judged at all."""
    from vtolgen.integrations.rotorpy import report as R

    def metrics(v, s, c):
        m = {"err_10s_m": 1e-3, "err_final_m": 1e-12, "time_to_1cm_s": 7.0,
             "saturated_samples_after_1s": 0, "completed": True, "t_end": 30.0}
        if c == "se3":
            m.update(err_final_m={"hover-force": 0.04, "circle-drag": 0.0125,
                                  "far-start": 1e-15}[s], time_to_1cm_s=None)
        if (s, c) == ("circle-drag", "vtolgen"):
            m.update(err_final_m=0.187)                     # the paper's law on the circle
        if (s, c) == ("hover-force", "vtolgen-drag-model"):
            m.update(time_to_1cm_s=10.5, err_final_m=2e-3)  # late, and above 1 mm
        if (v, s, c) == ("hummingbird", "far-start", "vtolgen"):
            m.update(saturated_samples_after_1s=3)
        return m

    res = [{"vehicle": v, "scenario": s, "controller": c, "metrics": metrics(v, s, c),
            "exit": "done"} for v, s, c, _ in R.jobs_of(30.0)]
    rows = {tuple(x.split(" | ")[:2]): x.split(" | ")[2:]
            for x in R.targets(res, 30.0).splitlines()[2:]}
    assert len(rows) == 5 * len(R.VEHICLES)
    cf = {k[1]: [c.split(":")[0].strip("* |") for c in v] for k, v in rows.items()
          if k[0] == "| crazyflie"}
    assert cf["hover, constant force + lever torque: below 1 cm within 10 s"] == ["yes", "yes", "no"]
    assert cf["hover: below 1 mm at 30 s"] == ["yes", "yes", "no"]
    assert cf["circle: error at 30 s below SE3Control's"] == ["no", "yes", "yes"]
    # 1e-12 m against SE3Control's 1e-15 m: missed by every column
    assert cf["start 2 m away: error at 30 s below SE3Control's"] == ["no", "no", "no"]
    assert cf["no saturated sample after 1 s, in any scenario"] == ["yes", "yes", "yes"]
    hb = {k[1]: v for k, v in rows.items() if k[0] == "| hummingbird"}
    sat = hb["no saturated sample after 1 s, in any scenario"]
    # the feedforward flies the plain law's far start, so it carries its saturated samples
    assert sat[:2] == ["**no**: 3 samples", "**no**: 3 samples"] and sat[2].startswith("yes")
    late = rows[("| crazyflie", "hover, constant force + lever torque: below 1 cm within 10 s")]
    assert late[2].startswith("**no**: after 10.5 s")
    assert any("18.7 cm against 12.5 mm" in c for c in
               rows[("| crazyflie", "circle: error at 30 s below SE3Control's")])
    # a flight missing, or stopped early: that vehicle is not judged
    short = [dict(r, metrics=dict(r["metrics"], completed=False, t_end=2.5))
             if (r["vehicle"], r["scenario"], r["controller"]) == ("hummingbird", "circle-drag",
                                                                   "se3") else r for r in res]
    gone = [r for r in res if (r["vehicle"], r["controller"]) != ("crazyflie", "vtolgen-drag")]
    for bad, name, what in ((short, "hummingbird", "circle-drag se3"),
                            (gone, "crazyflie", "circle-drag vtolgen-drag")):
        lines = R.targets(bad, 30.0).splitlines()[2:]
        assert sum(x.startswith(f"| {name} |") for x in lines) == 1
        assert f"not judged: {what} not flown to the end" in next(
            x for x in lines if x.startswith(f"| {name} |"))
    # the plain law's far start stands for two columns, and is named once when it is missing
    plain = [r for r in res if (r["vehicle"], r["scenario"], r["controller"])
             != ("crazyflie", "far-start", "vtolgen")]
    line = next(x for x in R.targets(plain, 30.0).splitlines() if x.startswith("| crazyflie |"))
    assert "not judged: far-start vtolgen not flown" in line and line.count("far-start") == 1


@pytest.mark.parametrize("vehicle", ["crazyflie", "hummingbird"])
def test_comparison_flights_satisfy_the_presets_assumptions(vehicle):
    """Every reference and disturbance the comparison flies (flights.py, 30 s) stays inside the
    bounds its preset declares: Assumption 1 (||r''|| <= delta_r, z^T r'' < delta_rz, z down in
    NED) and Assumption 2 (||F_d|| / m < delta_a, eps_M ||F_d|| < delta_b)."""
    cfg = config_mod.load(CONFIGS / f"{vehicle}.toml")
    qp = F.vehicle_params(vehicle)
    d_r, d_rz = cfg.bounds["delta_r"], cfg.bounds["delta_rz"]
    d_a, d_b = cfg.values["delta_a"], cfg.values["delta_b"]
    for name in F.SCENARIOS:
        traj, _, force, eps_M = F.scenario(name, qp, cfg)
        acc = np.array([traj.update(t)["x_ddot"] for t in np.linspace(0.0, 30.0, 1501)])
        down = -acc[:, 2]                         # NED z^T r'' from ENU
        assert np.max(np.linalg.norm(acc, axis=1)) <= d_r, (name, "delta_r")
        assert np.max(down) < d_rz, (name, "delta_rz")
        assert np.linalg.norm(force) / qp["mass"] < d_a, (name, "delta_a")
        assert eps_M * np.linalg.norm(force) < d_b, (name, "delta_b")


def test_matched_se3_has_the_presets_position_stiffness():
    """se3-matched: rotorpy's SE3Control with kp_pos = K_p = k1 Gamma_v^-1 and kd_pos = K_v =
    k_v + k_theta of the config, its attitude gains untouched."""
    cfg = config_mod.load(CONFIGS / "hummingbird.toml")
    qp = F.vehicle_params("hummingbird")
    c = F.make_controller("se3-matched", qp, cfg)
    own = F.make_controller("se3", qp, cfg)
    v = cfg.values
    gv = np.asarray(v["Gamma_v"], float).reshape(3, 3)
    np.testing.assert_allclose(c.kp_pos, v["k1"] / np.diag(gv), rtol=1e-15)
    np.testing.assert_allclose(c.kd_pos, v["kv"] + v["k_theta"], rtol=1e-15)
    assert c.kp_att == own.kp_att and c.kd_att == own.kd_att
    assert not np.allclose(c.kp_pos, own.kp_pos)


def test_floor_of_finds_where_an_error_stays_low():
    t = np.arange(10.0)
    e = np.array([1.0, 1e-3, 1e-16, 2e-15, 3e-16, 1e-16, 5e-16, 2e-16, 4e-16, 1e-16])
    assert F.floor_of(t, e) == (4.0, 1e-16, 2.5e-16, 5e-16)
    assert F.floor_of(t, np.r_[e[:-1], 2e-15]) is None
    assert F.floor_of(t, np.full(10, 1e-17))[0] == 0.0
    from vtolgen.integrations.rotorpy import report as R
    res = [{"vehicle": "hummingbird", "scenario": "far-start", "controller": "se3",
            "t": t.tolist(), "err": e.tolist(), "metrics": {"t_end": 9.0}}]
    line = R.floor_table(res).splitlines()[-1]
    assert line == ("| hummingbird, far-start | se3 | 9 s | — | 4.0 s | 1e-16 / 2.5e-16 / 5e-16 m "
                    "| 1e-16 / 3.5e-16 / 1 m |")     # the last 10 s of 9 s: every sample
    slow = [dict(res[0], t=(2 * t).tolist(), err=np.r_[e[:-1], 2e-15].tolist(),
                 metrics={"t_end": 18.0})]          # the last 10 s: t >= 8 s, e[4:]
    line = R.floor_table(slow).splitlines()[-1]
    assert line == ("| hummingbird, far-start | se3 | 18 s | — | not within the flight | — "
                    "| 1e-16 / 3.5e-16 / 2e-15 m |")
    at30 = [dict(res[0], t=(4 * t).tolist(), metrics={"t_end": 36.0})]   # first at >= 30 s: 32 s
    assert R.floor_table(at30).splitlines()[-1].split(" | ")[3] == "4e-16 m"


def test_report_refuses_an_option_it_would_ignore(capsys):
    """report: --vehicle without --floor, --length-unit or --margins, or two of those, a bad
    or misplaced --rotor-noise, --rotor-scale or --no-aero: exit 2 before anything flies."""
    from vtolgen.integrations.rotorpy import report as R
    one = "--floor, --length-unit and --margins: one at a time"
    for argv, msg in ((["--vehicle", "crazyflie"],
                       "--vehicle: only with --length-unit, --floor or --margins"),
                      (["--floor", "--length-unit", "0.3"], one), (["--floor", "--margins"], one),
                      (["--margins", "--length-unit", "0.3"], one),
                      (["--rotor-noise", "1e-8"], "--rotor-noise: only with --floor"),
                      (["--floor", "--rotor-noise", "-1"],
                       "--rotor-noise: expected a finite standard deviation > 0 rad/s, got -1"),
                      (["--floor", "--rotor-noise", "nan"],
                       "--rotor-noise: expected a finite standard deviation > 0 rad/s, got nan"),
                      (["--rotor-scale", "3"], "--rotor-scale: only with --floor"),
                      (["--floor", "--rotor-scale", "0"],
                       "--rotor-scale: expected a finite factor > 0, got 0.0"),
                      (["--floor", "--rotor-scale", "3", "--rotor-noise", "1e-8"],
                       "--rotor-scale: not with --rotor-noise"),
                      (["--no-aero"], "--no-aero: only with --floor"),
                      (["--floor", "--no-aero", "--rotor-noise", "1e-8"],
                       "--no-aero: not with --rotor-noise")):
        with pytest.raises(SystemExit) as ex:
            R.main(argv)
        assert ex.value.code == 2 and msg in capsys.readouterr().err


def test_fly_without_aerodynamics():
    """fly(aero=False): rotorpy's vehicle without its aerodynamics, so the same start flies
    differently (no drag); --floor --no-aero flies the paper's law where the design-model
    drag would be flown (with no drag to model, D = 0 is the paper's law)."""
    cfg = config_mod.load(CONFIGS / "crazyflie.toml")
    on = F.fly("crazyflie", "far-start", "se3", cfg, duration=1.0)
    off = F.fly("crazyflie", "far-start", "se3", cfg, duration=1.0, aero=False)
    again = F.fly("crazyflie", "far-start", "se3", cfg, duration=1.0, aero=False)
    assert on["metrics"]["completed"] and off["metrics"]["completed"]
    assert np.array_equal(off["x"], again["x"])
    assert np.max(np.abs(off["x"] - on["x"])) > 1e-4
    from vtolgen.integrations.rotorpy import report as R
    for v in R.FLOOR_FLIGHTS:
        assert R.floor_flights(v) == R.FLOOR_FLIGHTS[v]
        kinds = [k for k, _ in R.floor_flights(v, aero=False)]
        assert "vtolgen-drag-model" not in kinds and kinds[0] == "vtolgen"
        assert [t for _, t in R.floor_flights(v, aero=False)] == \
            [t for _, t in R.FLOOR_FLIGHTS[v]]


def test_length_unit_option_in_rotorpy():
    """length_unit (the length-unit extension): 1 is the SI controller bit for bit; 0.5 flies
    the far start with widths 0.5 m, 0.5 m/s (the preset's gains: the linear loop unchanged,
    so the start is slower but converging); a bad unit is refused before anything flies."""
    cfg = config_mod.load(CONFIGS / "crazyflie.toml")
    si = F.fly("crazyflie", "far-start", "vtolgen", cfg, duration=1.0)
    one = F.fly("crazyflie", "far-start", "vtolgen", cfg, duration=1.0, length_unit=1.0)
    assert np.array_equal(si["x"], one["x"]) and np.array_equal(si["estimates"], one["estimates"])
    half = F.fly("crazyflie", "far-start", "vtolgen", cfg, duration=3.0, length_unit=0.5)
    e = half["err"]
    assert half["metrics"]["completed"] and np.all(np.isfinite(e)) and e[-1] < 0.8 * e[0]
    assert not np.array_equal(half["x"][:len(si["x"])], si["x"])
    with pytest.raises(ValueError, match="length_unit: expected a finite number of metres > 0"):
        VtolgenController(cfg, length_unit=0.0)
    with pytest.raises(ValueError, match="only for the vtolgen controllers"):
        F.make_controller("se3", F.vehicle_params("crazyflie"), cfg, length_unit=0.5)


def test_length_unit_report_table_and_refusals(capsys):
    """report --length-unit: the tuning line says the unit, the limits and what binds; one row
    per scenario, the feedforward column the plain law off the circle; a bad unit or limit is
    refused by the command line (exit 2) before anything is tuned or flown, and so are the
    limits without --length-unit (they would be ignored)."""
    from vtolgen.integrations.rotorpy import report as R
    summary = {"vehicle": "hummingbird", "length_unit": 0.3, "time_constant": 0.414,
               "feasible": True, "binding": {"59": ["kp up", "kv up"]},
               "gains_small_signal": {"kp": 8.955}, "peak_thrust": 5.49, "max_thrust": 47.68,
               "min_gain_margin": 2.0, "min_phase_margin_deg": 30.0, "min_damping": 0.3}
    res = [{"scenario": s, "controller": k,
            "metrics": {"err_10s_m": 4.4e-9, "err_final_m": 8.8e-17, "time_to_1cm_s": 4.5,
                        "saturated_samples_after_1s": 0}}
           for s in F.SCENARIOS for k in ("vtolgen", "vtolgen-drag-model", "se3")]
    lines = R.unit_table(summary, res, 30.0).splitlines()
    assert "length unit c = 0.3 m" in lines[0] and "binding: 59 (kp up, kv up)" in lines[0]
    assert "thrust <= 47.68 N, margins x2 / 30 deg, damping >= 0.3" in lines[0] and "kp 8.955" in lines[0]
    assert len(lines) == 4 + len(F.SCENARIOS)
    far = next(x for x in lines if "2 m away" in x)
    assert "= vtolgen (r' = 0)" in far and far.count("4.4e-09 m / 8.8e-17 m / 4.5 s") == 3
    assert far.endswith("| 0 / = / 0 / 0 |")
    assert "not flown" in next(x for x in lines if "circle" in x)
    for bad in (["--length-unit", "0"], ["--length-unit", "nan"],
                ["--length-unit", "0.3", "--max-thrust", "-1"],
                ["--length-unit", "0.3", "--min-gain-margin", "1"],
                ["--length-unit", "0.3", "--min-damping", "1"],
                ["--min-damping", "0.2"], ["--floor", "--max-thrust", "1"]):
        with pytest.raises(SystemExit) as e:
            R.main(bad)
        assert e.value.code == 2
    assert "only with --length-unit" in capsys.readouterr().err


def readme_rotorpy_example():
    """The README's rotorpy example, the python block after its '**rotorpy**' paragraph."""
    from vtolgen.paths import ROOT
    text = (ROOT / "README.md").read_text()
    start = text.index("**rotorpy**")
    begin = text.index("```python\n", start) + len("```python\n")
    return text[begin:text.index("```", begin)]


def test_readme_rotorpy_example_runs_as_printed(monkeypatch):
    """The README's few lines, executed as printed from the repository root (its config path is
    relative): the 10 s flight ends at rotorpy's end time, every error finite, and the vehicle,
    started at rotorpy's default state (the origin) 1 m off the circle's start, closes more than
    half of that distance without ever straying further than it started."""
    from rotorpy.simulate import ExitStatus
    from vtolgen.paths import ROOT
    code = readme_rotorpy_example()
    assert "env.run(" in code and "VtolgenController(" in code
    monkeypatch.chdir(ROOT)
    ns = {}
    exec(compile(code, "README.md (rotorpy example)", "exec"), ns)
    res = ns["result"]
    assert res["exit"] == ExitStatus.TIMEOUT, res["exit"]
    t = np.asarray(res["time"])
    e = np.linalg.norm(np.asarray(res["state"]["x"]) - np.asarray(res["flat"]["x"]), axis=1)
    assert t[-1] >= 10.0 - 1e-9
    assert np.all(np.isfinite(e))
    assert e[-1] < 0.5 * e[0], (e[0], e[-1])
    assert e.max() < 1.1 * e[0], (e[0], e.max())


def _hover_state(qp, **over):
    s = {"x": np.zeros(3), "v": np.zeros(3), "q": np.array([0.0, 0, 0, 1]), "w": np.zeros(3),
         "wind": np.zeros(3), "rotor_speeds": np.full(4, F.hover_rotor_speed(qp))}
    s.update(over)
    return s


def _axis_quat(axis, angle):
    q = np.zeros(4)
    q[axis], q[3] = np.sin(angle / 2), np.cos(angle / 2)      # rotorpy: scalar last
    return q


@pytest.mark.parametrize("vehicle", ["crazyflie", "hummingbird"])
def test_se3_margin_model_is_rotorpys_own_loop_at_hover(vehicle):
    """se3_margins' channel models against rotorpy's code, by finite differences at hover: the
    gains K against SE3Control.update (thrust and moment per perturbed state), and the plant's
    tilt-to-acceleration and moment-to-rate entries against Multirotor.statedot."""
    from rotorpy.controllers.quadrotor_control import SE3Control
    from rotorpy.vehicles.multirotor import Multirotor
    from vtolgen.integrations.rotorpy import se3_margins as S
    qp = F.vehicle_params(vehicle)
    ctl, h = SE3Control(qp), 1e-6
    flat = {k: np.zeros(3) for k in ("x", "x_dot", "x_ddot", "x_dddot", "x_ddddot")}
    flat.update(yaw=0.0, yaw_dot=0.0, yaw_ddot=0.0)

    def cmd(**over):
        out = ctl.update(0.0, _hover_state(qp, **over), flat)
        return np.r_[out["cmd_thrust"], out["cmd_moment"]]

    c0 = cmd()
    # per channel: (output index, perturbations of the channel's states in model order)
    cases = {"pitch": (2, [dict(x=np.array([h, 0, 0])), dict(v=np.array([h, 0, 0])),
                           dict(q=_axis_quat(1, h)), dict(w=np.array([0, h, 0]))]),
             "roll": (1, [dict(x=np.array([0, h, 0])), dict(v=np.array([0, h, 0])),
                          dict(q=_axis_quat(0, h)), dict(w=np.array([h, 0, 0]))]),
             "thrust": (0, [dict(x=np.array([0, 0, h])), dict(v=np.array([0, 0, h]))]),
             "yaw": (3, [dict(q=_axis_quat(2, h)), dict(w=np.array([0, 0, h]))])}
    for ch, (i, perts) in cases.items():
        _, _, K = S.channel_model(ch, qp)
        fd = np.array([(cmd(**p)[i] - c0[i]) / h for p in perts])
        np.testing.assert_allclose(-fd, K[0, :len(perts)], rtol=1e-4, atol=1e-9 * abs(K).max(),
                                   err_msg=ch)
        assert np.all(K[0, len(perts):] == 0.0)        # the lagged actuator is not fed back
    veh = Multirotor(qp, aero=False, control_abstraction="cmd_motor_speeds")
    w0 = {"cmd_motor_speeds": np.full(4, F.hover_rotor_speed(qp))}
    for ch, axis, row in (("pitch", 1, 0), ("roll", 0, 1)):
        A, _, _ = S.channel_model(ch, qp)
        acc = veh.statedot(_hover_state(qp, q=_axis_quat(axis, h)), w0, 0.002)["vdot"][row] / h
        np.testing.assert_allclose(acc, A[1, 2], rtol=1e-4, err_msg=ch)


@pytest.mark.parametrize("vehicle", ["crazyflie", "hummingbird"])
def test_se3_margins_agree_with_the_nyquist_view(vehicle):
    """The bisection on the spectral radius (se3_margins.margins) and the broken loop's
    frequency response give the same margins (closed loop 1 + k L = 0): the phase margin is
    the smallest 180 deg + arg L over the crossings |L| = 1 (a lag within 180 deg), the gain
    margins 1 / |L| where L crosses the negative real axis, the smallest above 1 (up) and the
    largest below 1 (down: the position loop makes the roll and pitch loops conditionally
    stable)."""
    from vtolgen.integrations.rotorpy import se3_margins as S
    qp = F.vehicle_params(vehicle)
    for ch in ("roll", "pitch", "yaw", "thrust"):
        m = S.margins(ch, qp)
        w, L = S.loop_frequency_response(ch, qp)
        mag = np.abs(L)
        cross = np.nonzero(np.diff(np.sign(mag - 1.0)))[0]
        lags = [180.0 + np.degrees(np.angle(L[j])) for j in cross]
        pm = min([x for x in lags if x <= 180.0], default=180.0)
        assert abs(pm - m["phase_margin_deg"]) < 0.05, (ch, pm, m)
        neg = np.nonzero((np.diff(np.sign(L.imag)) != 0) & (L.real[1:] < 0))[0] + 1
        k = 1.0 / mag[neg]
        up = min(k[k > 1.0], default=S.MARGIN_MAX_GAIN)
        down = max(k[k < 1.0], default=1.0 / S.MARGIN_MAX_GAIN)
        np.testing.assert_allclose(min(up, S.MARGIN_MAX_GAIN), m["gain_up"], rtol=2e-3,
                                   err_msg=ch)
        np.testing.assert_allclose(max(down, 1.0 / S.MARGIN_MAX_GAIN), m["gain_down"],
                                   rtol=2e-3, err_msg=ch)


def test_se3_margins_shrink_with_the_motor_lag():
    """SE3Control's fixed gains lose phase margin as the rotor lag grows (the Crazyflie's own
    72 ms against 5 ms on the same vehicle), and a lag that destroys the loop is refused
    with a named error, not given margins."""
    from vtolgen.integrations.rotorpy import se3_margins as S
    qp = F.vehicle_params("crazyflie")
    own = S.margins("roll", qp)["phase_margin_deg"]
    fast = S.margins("roll", dict(qp, tau_m=0.005))["phase_margin_deg"]
    assert own < fast
    with pytest.raises(ValueError, match="roll: the nominal sampled loop is unstable"):
        S.margins("roll", dict(qp, tau_m=0.5))
    with pytest.raises(ValueError, match="rate: expected a finite rate > 0"):
        S.margins("roll", qp, rate=0.0)


def test_se3_at_margins_keeps_the_presets_limits_as_a_local_best():
    """se3_margins.at_margins (a coarse grid here, the search as flown otherwise): on the
    Crazyflie, whose shipped SE3Control breaks the tuner's 30 deg (14.4), the re-chosen gains
    keep x2 / 30 deg / damping 0.3 in every channel, none is above its shipped value, the thrust
    channel is the shipped one, and no 2 % move of one gain within those bounds keeps the
    limits with a faster slowest mode. The Hummingbird's shipped SE3Control keeps them; limits
    no gain can keep are refused by name."""
    from rotorpy.controllers.quadrotor_control import SE3Control
    from vtolgen.integrations.rotorpy import se3_margins as S
    qp = F.vehicle_params("crazyflie")
    ship = SE3Control(qp)
    assert not S.meets(qp, ship) and S.meets(F.vehicle_params("hummingbird"), None)
    c = S.at_margins(qp, n=5, starts=2)
    assert S.meets(qp, c)
    m = S.margins("roll", qp, ctl=c)
    assert m["phase_margin_deg"] >= 30.0 and m["gain_up"] >= 2.0 and m["gain_down"] <= 0.5
    assert c.kp_pos[2] == ship.kp_pos[2] and c.kd_pos[2] == ship.kd_pos[2]
    free = [("kp_pos", 0), ("kd_pos", 0), ("kp_att", None), ("kd_att", None)]
    assert [n for n, _ in free] == [n for n, _, _ in S.FREE]
    value = lambda ctl, n, i: float(getattr(ctl, n) if i is None else getattr(ctl, n)[i])
    assert all(value(c, n, i) <= value(ship, n, i) * (1 + 1e-12) for n, i in free)
    sigma = S.modes(qp, ctl=c, channels=S.ATTITUDE)[0]
    for n, i in free:
        for f in (1.02, 1 / 1.02):
            d = SE3Control(qp)
            for k, j in free:
                v = value(c, k, j) * (f if (k, j) == (n, i) else 1.0)
                if j is None:
                    setattr(d, k, v)
                else:
                    a = np.array(getattr(d, k), float)
                    a[:2] = v
                    setattr(d, k, a)
            if value(d, n, i) > value(ship, n, i) * (1 + 1e-12):
                continue                        # outside the search's bounds
            faster = S.modes(qp, ctl=d, channels=S.ATTITUDE)[0] > sigma * (1 + 1e-9)
            assert not (faster and S.meets(qp, d)), (n, f)
    with pytest.raises(ValueError, match="the shipped thrust channel breaks margins x2 / 89 deg"):
        S.at_margins(qp, min_phase_margin_deg=89.0, n=3, starts=1)
    # report --margins' table: both SE3Control rows with their own margins, every scenario
    from vtolgen.integrations.rotorpy import report as R
    res = [{"vehicle": v, "scenario": s, "controller": k, "exit": "done",
            "metrics": {"err_10s_m": 0.2, "err_final_m": 11.7 if k == "se3-margins" else 2e-13,
                        "time_to_1cm_s": None, "saturated_samples_after_1s": 0,
                        "completed": True, "t_end": 30.0}}
           for v, s, k, _ in R.margins_jobs("crazyflie", 30.0)]
    lines = R.margins_table("crazyflie", res, 30.0, tuned=c).splitlines()
    ship_row = next(x for x in lines if x.startswith("| shipped |"))
    assert "| 6.5, 4 | 310, 57 |" in ship_row and "| 14.4 deg |" in ship_row
    tuned_row = next(x for x in lines if x.startswith("| at the presets' limits"))
    pm = min(S.margins(ch, qp, ctl=c)["phase_margin_deg"] for ch in S.CHANNELS)
    assert f"| {pm:.1f} deg |" in tuned_row and pm >= 30.0
    rows = [x for x in lines if x.startswith("| ") and R.LABEL["far-start"] in x]
    assert len(rows) == 1 and rows[0].count("20 cm / 2e-13 m / —") == 3
    assert "20 cm / 11.7 m / —" in rows[0] and rows[0].endswith("| 0 / = / 0 / 0 / 0 |")


def test_rotor_noise_adds_the_seeded_sequence_to_the_rotor_commands():
    """flights.RotorNoise (fly's rotor_noise): the wrapped controller's commanded rotor speeds
    plus sigma times the seeded normal sequence, its other outputs and estimates untouched,
    the same sequence for every controller; a bad sigma refused by name."""
    class Fixed:
        estimates = np.arange(9.0)

        def update(self, t, state, flat):
            return {"cmd_motor_speeds": np.full(4, 1800.0), "cmd_thrust": 0.3}

    a, b = F.RotorNoise(Fixed(), 1e-8), F.RotorNoise(Fixed(), 1e-8)
    ref = np.random.default_rng(1).standard_normal((3, 4))
    for k in range(3):
        out = a.update(0.002 * k, {}, {})
        assert np.array_equal(out["cmd_motor_speeds"], 1800.0 + 1e-8 * ref[k])
        assert out["cmd_thrust"] == 0.3
        assert np.array_equal(b.update(0.002 * k, {}, {})["cmd_motor_speeds"],
                              out["cmd_motor_speeds"])
    assert np.array_equal(a.estimates, np.arange(9.0))
    for bad in (0.0, -1.0, float("inf")):
        with pytest.raises(ValueError, match="rotor_noise: expected a finite standard deviation"):
            F.RotorNoise(Fixed(), bad)


def _noise_flight(vehicle, kind, sigma, duration, seed=3):
    """A flight at rest at the hover reference, no disturbance, rotorpy's aerodynamics on,
    white rotor noise (flights.RotorNoise); the flown ENU positions and the noise sequence."""
    from rotorpy.environments import Environment
    from rotorpy.trajectories.hover_traj import HoverTraj
    qp = F.vehicle_params(vehicle)
    cfg = config_mod.load(CONFIGS / f"{vehicle}.toml")
    init = {"x": np.zeros(3), "v": np.zeros(3), "q": np.array([0.0, 0, 0, 1]),
            "w": np.zeros(3), "wind": np.zeros(3),
            "rotor_speeds": np.full(qp["num_rotors"], F.hover_rotor_speed(qp))}
    veh = DisturbedMultirotor(qp, force_enu=np.zeros(3), eps_M=0.0, initial_state=init,
                              control_abstraction="cmd_motor_speeds", aero=True)
    ctl = F.RotorNoise(F.make_controller(kind, qp, cfg), sigma, seed=seed)
    env = Environment(vehicle=veh, controller=ctl, trajectory=HoverTraj(x0=np.zeros(3)),
                      sim_rate=500.0, world=None, safety_margin=0.25)
    x = np.asarray(env.run(t_final=duration, terminate=False, plot=False,
                           animate_bool=False)["state"]["x"])
    noise = sigma * np.random.default_rng(seed).standard_normal((len(x) - 1, qp["num_rotors"]))
    return x, noise


@pytest.mark.parametrize("kind", ["vtolgen-drag-model", "se3"])
def test_rotor_noise_prediction_follows_the_flown_positions(kind):
    """rotor_noise.linear_response, driven by the very noise sequence flights.RotorNoise adds,
    against the flight in rotorpy (Crazyflie, 72 ms motors, aerodynamics on, 3 s, 1e-3 rad/s:
    micrometres, far above the floors and well inside the linear range): per axis the
    series correlate above 0.99 and the whole differs by less than 10 % RMS (measured 4 % for
    vtolgen with the design-model drag, 6 % for SE3Control; what the models leave out is
    rotorpy's rotor drag on SE3Control and the nonlinear terms). A frame or mixer error gives
    O(1) differences, the config's disturbed hover as linearization point (its tilt couples
    thrust into x, y) a z correlation of 0.88."""
    from vtolgen.integrations.rotorpy import rotor_noise as RN
    x, noise = _noise_flight("crazyflie", kind, 1e-3, 3.0)
    p = RN.linear_response("crazyflie", kind, noise)
    assert p.shape == x.shape
    for ax in range(3):
        assert np.corrcoef(x[:, ax], p[:, ax])[0, 1] > 0.99, ax
    assert np.sqrt(np.mean((x - p) ** 2)) < 0.10 * np.sqrt(np.mean(p ** 2))


def test_se3_noise_covariance_is_the_discrete_lyapunov_solution():
    """se3_margins.noise_covariance over a long horizon against scipy's discrete Lyapunov
    solver per channel (SE3Control's loops have no near-neutral modes, so the finite sum
    converges to the stationary covariance); yaw moves no position; bad input refused."""
    from scipy.linalg import solve_discrete_lyapunov
    from vtolgen.integrations.rotorpy import se3_margins as S
    qp = F.vehicle_params("hummingbird")
    inputs = np.diag([0.02, 1e-3, 2e-3, 5e-4])
    P = S.noise_covariance(qp, inputs, 60.0)
    for i, ch in enumerate(S.CHANNELS):
        axis = S.POSITION_OF[ch]
        if axis is None:
            continue
        A, B, K = S.channel_model(ch, qp)
        Phi, Gam = S.discrete(A, B, 500.0)
        X = solve_discrete_lyapunov(Phi - Gam @ K, (Gam * inputs[i, i]) @ (Gam * inputs[i, i]).T)
        np.testing.assert_allclose(P[axis, axis], X[0, 0], rtol=1e-6, err_msg=ch)
    assert np.count_nonzero(P - np.diag(np.diag(P))) == 0
    with pytest.raises(ValueError, match="inputs: expected a 4 x r matrix"):
        S.noise_covariance(qp, np.ones((3, 3)), 1.0)
    with pytest.raises(ValueError, match="horizon: expected a duration > 0 s"):
        S.noise_covariance(qp, inputs, 0.0)


def test_rotor_noise_inputs_and_refusals():
    """wrench_noise_inputs: one column per rotor, the collective thrust row 2 k_eta w_hover
    sigma for every rotor (the linearized k_eta w^2), the mixer's moments; the FRD/u_t view of
    them; bad sigma, a bad noise array and an unknown controller refused by name."""
    from vtolgen.integrations.rotorpy import rotor_noise as RN
    qp = F.vehicle_params("crazyflie")
    W = RN.wrench_noise_inputs(qp, 2.0)
    kt = 2 * qp["k_eta"] * F.hover_rotor_speed(qp) * 2.0
    np.testing.assert_allclose(W[0], np.full(4, kt), rtol=1e-12)
    np.testing.assert_allclose(allocation(qp) @ (W / kt), np.eye(4), atol=1e-9)
    V = RN.vtolgen_inputs(W, qp["mass"])
    np.testing.assert_allclose(V[0], W[0] / qp["mass"])
    np.testing.assert_array_equal(V[1:], W[1:] * np.array([[1.0], [-1.0], [-1.0]]))
    for bad in (0.0, -1.0, float("nan")):
        with pytest.raises(ValueError, match="sigma: expected a finite standard deviation"):
            RN.wrench_noise_inputs(qp, bad)
    with pytest.raises(ValueError, match="rotor_noise: expected a steps x 4 array"):
        RN.linear_response("crazyflie", "se3", np.zeros((5, 3)))
    with pytest.raises(ValueError, match="unknown controller 'pid'"):
        RN.position_covariance("crazyflie", "pid")


@pytest.mark.parametrize("argv, msg", [
    (["--sigma=-1e-8"], "--sigma: expected a finite number > 0"),
    (["--horizon", "0"], "--horizon: expected a finite number > 0"),
    (["--max-thrust", "0.5"], "--max-thrust: only with --probe"),
    (["--probe", "crazyflie", "--max-thrust", "0.3"], "the crazyflie preset breaks the tuner's limits"),
])
def test_rotor_noise_command_refuses_bad_options(argv, msg, capsys):
    """python -m vtolgen.integrations.rotorpy.rotor_noise: a bad option is an argparse error
    naming it (exit 2), before any long computation; a thrust limit below the one the
    Crazyflie preset was tuned with is refused naming what the preset breaks."""
    from vtolgen.integrations.rotorpy import rotor_noise as RN
    with pytest.raises(SystemExit) as e:
        RN.main(argv)
    assert e.value.code == 2
    assert msg in capsys.readouterr().err


def test_rescaled_rotors_is_the_same_vehicle_in_exact_arithmetic():
    """flights.rescaled_rotors(qp, s): rotorpy's own state derivative (Multirotor._s_dot_fn,
    aerodynamics on) at the rotor speeds w / sqrt(s) is the same but for a rotor speed rate
    1 / sqrt(s) as large, for a moving, tilted state off the commanded speeds; a 1 s far start flown by SE3Control on
    both ends at the same place to rounding; a bad factor refused by name."""
    from rotorpy.vehicles.multirotor import Multirotor
    qp, s = F.vehicle_params("crazyflie"), 3.1
    qs = F.rescaled_rotors(qp, s)
    state = {"x": np.array([0.1, -0.2, 0.3]), "v": np.array([0.5, -0.3, 0.2]),
             "q": np.array([0.05, -0.03, 0.02, 1.0]) / np.linalg.norm([0.05, -0.03, 0.02, 1.0]),
             "w": np.array([0.3, -0.1, 0.2]), "wind": np.zeros(3),
             "rotor_speeds": np.array([1700.0, 1800.0, 1750.0, 1850.0])}
    cmd = np.array([1720.0, 1790.0, 1760.0, 1830.0])
    a = Multirotor(qp, aero=True)._s_dot_fn(0.0, Multirotor._pack_state(state), cmd)
    st = dict(state, rotor_speeds=state["rotor_speeds"] / math.sqrt(s))
    b = Multirotor(qs, aero=True)._s_dot_fn(0.0, Multirotor._pack_state(st), cmd / math.sqrt(s))
    n = len(a) - qp["num_rotors"]                      # the rotor speeds are the last states
    np.testing.assert_allclose(b[:n], a[:n], rtol=1e-12, atol=1e-12 * np.abs(a[:n]).max())
    np.testing.assert_allclose(b[n:] * math.sqrt(s), a[n:], rtol=1e-12)
    assert np.abs(a[3:6]).max() > 0.1                   # accelerating: not a trivial check
    cfg = config_mod.load(CONFIGS / "crazyflie.toml")
    x1 = F.fly("crazyflie", "far-start", "se3", cfg, duration=1.0)["x"]
    x2 = F.fly("crazyflie", "far-start", "se3", cfg, duration=1.0, rotor_scale=s)["x"]
    assert np.max(np.abs(x2 - x1)) < 1e-9 * np.max(np.abs(x1))
    for bad in (0.0, -2.0, float("inf")):
        with pytest.raises(ValueError, match="rotor_scale: expected a finite factor > 0"):
            F.rescaled_rotors(qp, bad)


def test_command_rounding_is_rounding_not_slope():
    """rotor_noise.command_rounding: near hover what is left of SE3Control's and vtolgen's
    rotor commands after their linear part does not grow with the perturbation (1e-13 and
    1e-11: the same to 2 times; a wrong Jacobian would leave a residual 100 times larger at
    the larger one) and is below the rotor speed's quantum at hover; others refused."""
    from vtolgen.integrations.rotorpy import rotor_noise as RN
    ulp = np.spacing(F.hover_rotor_speed(F.vehicle_params("crazyflie")))
    for kind in ("se3", "vtolgen"):
        small = RN.command_rounding("crazyflie", kind, samples=100, scale=1e-13)
        large = RN.command_rounding("crazyflie", kind, samples=100, scale=1e-11)
        assert 0 < small < ulp and 0 < large < ulp, kind
        assert 0.5 < large / small < 2.0, kind
    with pytest.raises(ValueError, match="command_rounding: vtolgen, vtolgen-drag-model or se3"):
        RN.command_rounding("crazyflie", "se3-margins")
