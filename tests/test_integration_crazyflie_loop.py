"""The Crazyflie closed loop in CI, without the firmware (verify/closed_loop/crazyflie_loop.py): rotorpy's
Crazyflie model with its default motor lag (72 ms) and rotor drag, flown through the C core
that the firmware glue calls (float, as on the vehicle) and the model of the firmware's mixer
and cap; configs/crazyflie.toml. Short runs; `make crazyflie-sim` flies the full set
with the peers and writes docs/crazyflie.md. Also: the binding, the mixer, the frame maps."""
import math

import numpy as np
import pytest

from vtolgen.paths import CONFIGS
from vtolgen.derive import config
from vtolgen.verify.closed_loop import crazyflie_loop as L
from vtolgen.verify.bindings.crazyflie import CrazyflieCore, CrazyflieCoreError

CFG = CONFIGS / "crazyflie.toml"


@pytest.fixture(scope="module")
def cfg():
    return config.load(CFG)


def test_mixer_reproduces_the_wrench_and_caps(cfg):
    m = L.FirmwareMixer()
    pos = m.positions()
    thrust, torque = 0.3, np.array([1e-3, -2e-3, 1e-4])
    f, capped = m.mix(thrust, torque)
    assert not capped and np.all(f > 0)
    # the forces give back the wrench: sum f, (y f, -x f) about x and y, yaw reaction k f
    assert math.isclose(f.sum(), thrust, rel_tol=1e-12)
    assert np.allclose([pos[:, 1] @ f, -pos[:, 0] @ f, m.k * m.SIGNS[:, 2] @ f], torque, rtol=1e-12)
    # a motor above f_max: every motor reduced by the same excess, none below 0
    f, capped = m.mix(0.42, np.array([0.004, 0.0, 0.0]))
    free = np.maximum(np.array([0.105 - 0.004 / (4 * m.a)] * 2 + [0.105 + 0.004 / (4 * m.a)] * 2), 0)
    assert capped and math.isclose(f.max(), m.f_max, rel_tol=1e-12)
    assert np.allclose(f, free - (free.max() - m.f_max))
    f, _ = m.mix(0.01, np.array([0.01, 0.0, 0.0]))
    assert np.all(f >= 0) and f.min() == 0.0
    with pytest.raises(ValueError, match="arm_length"):
        L.FirmwareMixer(arm_length=0.0)


def test_plant_motor_mapping_matches_the_firmware_layout():
    """The wrench rotorpy computes from the mapped rotor speeds (aero off) is the mixer's, up
    to the two constants in which rotorpy's Crazyflie and the firmware's platform defaults
    differ: arm length 0.043 m vs 0.046 m, yaw torque per thrust k_m / k_eta = 0.0339 m vs
    THRUST2TORQUE 0.00596 m. The loop flies the firmware's constants (the model error is real)."""
    m = L.FirmwareMixer()
    plant = L.RotorpyCrazyflie(m)
    p = plant.params
    arm = np.linalg.norm(p["rotor_pos"]["r1"][0:2])
    f, _ = m.mix(0.3, np.array([1e-3, -2e-3, 1e-4]))
    w = plant.rotor_speed_command(f)
    plant.model.aero = False
    F, M = plant.model.compute_body_wrench(np.zeros(3), w, np.zeros(3))
    assert math.isclose(F[2], 0.3, rel_tol=1e-9)
    assert np.allclose(M[0:2], np.array([1e-3, -2e-3]) * arm / L.CF_ARM_LENGTH, rtol=1e-6)
    assert math.isclose(M[2], 1e-4 * (p["k_m"] / p["k_eta"]) / L.CF_THRUST2TORQUE, rel_tol=1e-6)


def test_ned_state_map_is_the_runtime_adapter(cfg):
    s = L.RotorpyCrazyflie(L.FirmwareMixer()).initial((0.3, -0.2, 1.0))
    q = np.array([0.1, -0.2, 0.3, 0.9])
    s[6:10] = q / np.linalg.norm(q)
    s[10:13] = [0.5, -0.4, 0.3]
    x = L.ned_state(s)
    assert np.array_equal(x[0:3], [0.3, 0.2, -1.0])
    assert np.allclose(x[6:10], np.array([0.9, 0.1, 0.2, -0.3]) / np.linalg.norm(q))
    assert np.array_equal(x[10:13], [0.5, 0.4, -0.3])


def test_binding_rejects_bad_rates_and_parameters(cfg):
    with pytest.raises(CrazyflieCoreError, match="ERR_RATE"):
        CrazyflieCore(cfg, "float", 1000, 300)
    with pytest.raises(CrazyflieCoreError, match="ERR_GAMMA_Q"):
        CrazyflieCore(cfg.replace(gamma_q=-1.0), "float")


def test_hover_under_constant_disturbance_is_sub_centimetre(cfg):
    """Started 0.24 m off the setpoint, with a 0.028 N force and a 1 m/s wind: the error over the
    last 2 s of 10 s is below 1 cm (Lee's law, without integral action, keeps an offset there:
    docs/crazyflie.md). configs/crazyflie.toml, rotorpy's default motor lag (72 ms)."""
    res = L.run(cfg, "adaptive", "hover", duration=10.0)
    m = L.metrics(res, window=2.0)
    assert not m["diverged"]
    assert m["max"] < 0.01, m
    assert res.results.get("FAILED", 0) == 0 and res.results.get("NOT_HANDLED", 0) == 0
    assert res.results["OK"] == res.results["HELD"] == 5000   # 500 Hz of 1 kHz ticks


def test_circle_does_not_diverge(cfg):
    """A 0.5 m circle (period 5 s) under the same disturbance: bounded error, no failed step."""
    res = L.run(cfg, "adaptive", "circle", duration=10.0)
    m = L.metrics(res, window=L.SCENARIOS["circle"].window)
    assert not m["diverged"]
    # bounded, not tracked: rotorpy's rotor drag (velocity-dependent, outside the paper's
    # constant disturbance) leaves 9.5 cm over the last period at 15 s (docs/crazyflie.md)
    assert m["max"] < 0.15, m
    assert res.results.get("FAILED", 0) == 0


def test_heading_is_flown(cfg):
    """Asked yaw 90 deg (world +y) from facing world +x (the heading extension through the
    core's yaw mapping): within 1 deg after 6 s, every tick OK or held."""
    res = L.run(cfg, "adaptive", "hover-yaw90", duration=6.0)
    assert not res.diverged
    assert abs(res.yaw_deg - 90.0) < 1.0, res.yaw_deg
    assert set(res.results) == {"OK", "HELD"}


def test_length_unit_core_is_the_core_in_that_unit(cfg):
    """The length-unit extension in the Crazyflie core (vtolgen_cf_init_unit, a config with
    [gains] saturation_width c): its command is that of the plain core run on the config
    converted to the unit c (Python's conversion, derive/units.py) and fed lengths divided by
    c, brought back to SI (thrust times c, torque times c^2), to rounding (the C converts the
    parameters itself); the same core at c = 1 differs from it; a bad unit is refused."""
    import dataclasses
    from vtolgen.derive import units
    c = 0.5
    wide = dataclasses.replace(cfg, saturation_width=c)
    a = CrazyflieCore(wide, "double")
    b = CrazyflieCore(units.in_flight_unit(wide), "double")
    plain = CrazyflieCore(cfg, "double")
    assert a.length_unit == c and b.length_unit == plain.length_unit == 1.0
    st = {"position": (0.4, -0.3, 0.8), "velocity": (0.2, 0.1, -0.1),
          "quat": tuple(np.array([0.05, -0.03, 0.2, 0.98]) / np.linalg.norm([0.05, -0.03, 0.2, 0.98])),
          "gyro_deg": (3.0, -2.0, 1.0)}
    sp = {"position": (0.0, 0.0, 1.0), "velocity": (0.1, 0.0, 0.0), "yaw_deg": 20.0}
    scaled = lambda d: {k: (tuple(x / c for x in v) if k in ("position", "velocity") else v)
                        for k, v in d.items()}
    for tick in range(0, 40, 2):
        ra, ta, ua = a.update(sp, st, tick)
        rb, tb, ub = b.update(scaled(sp), scaled(st), tick)
        rp, tp, up = plain.update(sp, st, tick)
        assert ra == rb == rp == "OK"
        assert ta == pytest.approx(c * tb, rel=1e-12)
        assert np.allclose(ua, c ** 2 * ub, rtol=1e-11, atol=1e-18)
    assert not np.allclose(ua, up, rtol=1e-3)          # the width changes the command
    # the estimates in SI: those of the core in the unit times c (theta1, theta2), c^2 (theta3)
    lu = units.LengthUnit(c)
    assert np.allclose(a.estimates, lu.estimates_out(b.estimates), rtol=1e-11, atol=1e-18)
    assert not np.allclose(a.estimates[0:6], b.estimates[0:6], rtol=1e-3, atol=0)
    with pytest.raises(ValueError, match="saturation_width = 0.5 sets the length unit already"):
        CrazyflieCore(wide, "double", length_unit=0.5)
    for bad in (0.0, -1.0, math.inf, math.nan):
        with pytest.raises(CrazyflieCoreError, match="ERR_PARAMS.*ERR_LENGTH_UNIT"):
            CrazyflieCore(cfg, "double", length_unit=bad)
