"""Writes the hand-made seed inputs of the fuzz harness (verify/reliability/fuzz/fuzz_step.c) into
verify/reliability/fuzz/corpus/seed_*: one named input per kind of bad data (NaN, +-Inf,
denormals, huge values, zero and non-unit quaternions, dt <= 0 and huge dt, bad parameters,
the extraction singularity, NULL pointers) plus nominal flights, so that the corpus replay in
`make test` exercises each path even without a fuzzing campaign. The fuzzer's own findings
(merged, minimized) sit beside them as corpus/<sha1>.

The byte format is the one documented at the top of fuzz_step.c; this file is its encoder.
Deterministic: running it twice writes the same bytes.

    .venv/bin/python verify/reliability/fuzz/make_seeds.py [OUT_DIR]
"""
import struct
import sys
from pathlib import Path

# --- one real (rd_real of fuzz_step.c) -----------------------------------------------------
KEEP = b"\x00"
NOM = b"\x01"
NAN = b"\x05\x01"
INF = b"\x06"
NINF = b"\x07"
ZERO = b"\x08\x01"
NZERO = b"\x08\x00"


def s8(v):
    if not -128 <= v <= 127:
        raise ValueError(f"signed byte out of range: {v}")
    return struct.pack("<b", v)


def denorm(k=1):
    return b"\x09" + s8(k)


def edge(k):
    """edge_value(k) of fuzz_step.c: 0 +INPUT_MAX, 2 just above it, 4 the format's max,
    7 -denorm_min, 8 1+QUAT_TOL, 10 just above 1+QUAT_TOL, 12 1e30, ..."""
    return b"\x0a" + bytes([k])


def val(x):
    """A moderate value x (multiple of 1/256, |x| < 128): mode 12."""
    n = round(x * 256)
    if abs(n / 256 - x) > 1e-12:
        raise ValueError(f"{x} is not a multiple of 1/256")
    return b"\x0c" + struct.pack("<h", n)


def scale(k):
    """nom * 2^(k/4): mode 4."""
    return b"\x04" + s8(4 * k)


def raw_double(x):
    return b"\x0b" + struct.pack("<d", x)


def raw_float(x):
    return b"\x0b" + struct.pack("<f", x)


def reals(*vs):
    return b"".join(vs)


# --- operations ----------------------------------------------------------------------------
P, V, Q, W, R, RD12, RD34, DT = (1 << i for i in range(8))


def step(mask=0, p=None, v=None, q=None, w=None, r=None, rd12=None, rd34=None, dt=None):
    """One step op: the groups given are decoded (in the mask order), the others repeat."""
    out = b"\x00"
    groups = [(P, p, 3), (V, v, 3), (Q, q, None), (W, w, 3), (R, r, 3), (RD12, rd12, 6),
              (RD34, rd34, 6), (DT, dt, 1)]
    for bit, data, n in groups:
        if data is not None:
            mask |= bit
    out += bytes([mask])
    for bit, data, n in groups:
        if mask & bit:
            data = data if data is not None else (KEEP * n if n else b"\x05")
            if n is not None and not isinstance(data, bytes):
                data = reals(*data)
            out += data
    return out


def step_heading(psi=KEEP, psi_d1=KEEP, psi_d2=KEEP, **groups):
    """Op 4: a step (groups as in step()) that also sets the heading (extension) psi, psi',
    psi'' (reals relative to the previous step's, nominal 0)."""
    return b"\x04" + step(**groups)[1:] + psi + psi_d1 + psi_d2


def quat_components(*c):
    return b"\x00" + reals(*c)


def quat_zero():
    return b"\x01"


def quat_dir(a, b, c, d):
    return b"\x02" + s8(a) + s8(b) + s8(c) + s8(d)


def quat_scale_near(k):
    """previous q times 1 + k/4096 (the tolerance is 1e-3 ~ 4.1/4096)."""
    return b"\x03" + s8(k)


def quat_scale_far(k):
    """previous q times 2^(k/4) componentwise."""
    return b"\x04" + bytes([struct.pack("<b", 4 * k)[0]] * 4)


def repeat(n):
    return step() * n


def set_params(mode_and_data):
    return b"\x05" + mode_and_data


def set_estimates(*nine):
    if len(nine) != 9:
        raise ValueError("set_estimates takes 9 reals")
    return b"\x06" + reals(*nine)


def misc(k):
    """0 reset, 1 step(NULL state), 2 step(NULL setpoint), 3 step(NULL out),
    4 step(NULL self), 5 get_estimates(NULL)."""
    return b"\x07" + bytes([k])


def set_hemisphere(delta_h):
    """misc 6: set_hemisphere (extension) with one real delta_h, relative to the default 0.2."""
    return b"\x07\x06" + delta_h


PARAMS_NOMINAL = b"\x00"
N_PRM = 59  # VTOLGEN_RT_PARAMS_SIZE: 51 config fields + delta_r, delta_rz, dt_max + 5 limits


def params_fields(changes):
    """Per-field decode: {index: real bytes}; the other fields keep the nominal value."""
    return b"\x01" + b"".join(changes.get(i, KEEP) for i in range(N_PRM))


def params_groups(*factors_16ths):
    """Group scaling: 12 signed bytes, factor 2^(s/16) each (mass, inertia, k1, kv, k_theta,
    Gamma_v, K_q, K_w, gammas, delta_a/b, eps/delta_alpha, dt_max)."""
    f = list(factors_16ths) + [0] * (12 - len(factors_16ths))
    return b"\x02" + b"".join(s8(x) for x in f)


# field indices of vtolgen_rt_params (flat): mass 0, gravity 1, inertia 2..10, k1 11, kv 12,
# k_theta 13, Gamma_v 14..22, K_q 23..31, K_w 32..40, gamma_q 41, gamma_theta1..3 42..44,
# delta_a 45, delta_b 46, eps_alpha 47..49 (one margin per estimate), delta_alpha 50,
# delta_r 51, delta_rz 52, dt_max 53, thrust_min 54, thrust_max 55, torque_max 56..58
# (actuator limits, extension; 0 = off)
MASS, GRAVITY, INERTIA01, DELTA_A, DT_MAX = 0, 1, 3, 45, 53


def seeds():
    s = {}
    s["nominal_hover"] = PARAMS_NOMINAL + repeat(40)
    s["offset_hover"] = PARAMS_NOMINAL + step(p=(val(1.5), val(-2.0), val(0.5))) + repeat(60)
    s["moving_setpoint"] = PARAMS_NOMINAL + step(
        r=(val(1.0), val(1.0), val(-2.0)), rd12=(val(0.5), KEEP, KEEP, val(0.25), val(-0.5), KEEP),
        rd34=(val(0.125),) * 6) + repeat(30)
    s["nan_state"] = PARAMS_NOMINAL + repeat(3) + step(v=(NAN, KEEP, KEEP)) + repeat(3) + \
        step(v=(NOM, NOM, NOM)) + repeat(3)
    s["inf_omega_and_setpoint"] = PARAMS_NOMINAL + step(w=(INF, KEEP, NINF)) + \
        step(w=(NOM, KEEP, NOM), rd34=(KEEP,) * 5 + (NINF,)) + step(rd34=(NOM,) * 6) + repeat(2)
    s["denormals"] = PARAMS_NOMINAL + step(p=(denorm(1), denorm(-3), edge(7)),
                                          v=(denorm(5),) * 3, w=(denorm(-1),) * 3,
                                          rd12=(denorm(2),) * 6) + repeat(4)
    s["huge_values"] = PARAMS_NOMINAL + step(p=(edge(0), KEEP, KEEP)) + \
        step(p=(edge(2), KEEP, KEEP)) + step(v=(edge(4), edge(5), KEEP)) + \
        step(p=(NOM,) * 3, v=(NOM,) * 3, rd12=(edge(12),) * 6) + step(rd12=(NOM,) * 6) + repeat(2)
    s["zero_quaternion"] = PARAMS_NOMINAL + step(q=quat_zero()) + step(q=quat_dir(1, 0, 0, 0)) + \
        repeat(2)
    s["nonunit_quaternion"] = PARAMS_NOMINAL + step(q=quat_scale_far(1)) + \
        step(q=quat_dir(1, 0, 0, 0)) + step(q=quat_scale_near(4)) + \
        step(q=quat_dir(1, 0, 0, 0)) + step(q=quat_scale_near(5)) + \
        step(q=quat_components(edge(8), KEEP, KEEP, KEEP)) + \
        step(q=quat_components(edge(10), KEEP, KEEP, KEEP)) + \
        step(q=quat_components(edge(9), KEEP, KEEP, KEEP)) + \
        step(q=quat_components(edge(11), KEEP, KEEP, KEEP)) + repeat(2)
    s["upside_down"] = PARAMS_NOMINAL + step(q=quat_dir(0, 127, 0, 0)) + repeat(20) + \
        step(q=quat_dir(0, 90, 90, 0), w=(val(3.0), val(-2.0), val(1.0))) + repeat(20)
    s["bad_dt"] = PARAMS_NOMINAL + step(dt=ZERO) + step(dt=NZERO) + step(dt=val(-0.5)) + \
        step(dt=NAN) + step(dt=INF) + step(dt=NINF) + step(dt=edge(4)) + step(dt=denorm(1)) + \
        step(dt=NOM) + step(dt=scale(5)) + step(dt=scale(6)) + step(dt=NOM) + repeat(2)
    s["dt_max_double"] = PARAMS_NOMINAL + step(p=(val(3.0),) * 3, dt=raw_double(0.05)) + \
        step(dt=raw_double(0.05000000000000001)) + repeat(10)
    s["dt_max_float"] = PARAMS_NOMINAL + step(p=(val(3.0),) * 3, dt=raw_float(0.05)) + \
        step(dt=struct.pack("<B", 11) + struct.pack("<I", struct.unpack("<I", struct.pack("<f", 0.05))[0] + 1)) + \
        repeat(10)
    s["singular_setpoint"] = PARAMS_NOMINAL + step(rd12=(KEEP, KEEP, KEEP, KEEP, KEEP, val(30.0))) + \
        step(rd12=(KEEP, KEEP, KEEP, KEEP, KEEP, val(9.8125))) + \
        step(rd12=(KEEP, KEEP, KEEP, KEEP, KEEP, ZERO)) + repeat(2)
    s["bad_params_init"] = params_fields({MASS: NAN}) + repeat(3)
    s["bad_params_inertia"] = params_fields({INERTIA01: val(0.5)}) + repeat(3)
    s["bad_params_delta_a"] = params_fields({DELTA_A: val(9.8125)}) + repeat(2)
    s["bad_params_set"] = PARAMS_NOMINAL + repeat(2) + set_params(params_fields({GRAVITY: NINF})) + \
        repeat(2) + set_params(params_fields({DT_MAX: ZERO})) + repeat(2)
    s["scaled_params"] = params_groups(8, -8, 0, 0, 0, 16, 16, 16, 80, 0, 0, 32) + \
        step(p=(val(5.0), val(-5.0), val(2.0)), v=(val(3.0),) * 3, dt=scale(5)) + repeat(40)
    s["retune_shrinks_balls"] = PARAMS_NOMINAL + \
        set_estimates(val(1.5), val(1.5), KEEP, val(2.0), KEEP, KEEP, val(0.375), KEEP, KEEP) + \
        repeat(2) + set_params(params_groups(0, 0, 0, 0, 0, 0, 0, 0, 0, -48)) + repeat(2)
    s["set_estimates"] = PARAMS_NOMINAL + set_estimates(*(edge(12),) * 9) + repeat(2) + \
        set_estimates(NAN, *(KEEP,) * 8) + set_estimates(*(edge(4),) * 9) + \
        set_estimates(*(denorm(1),) * 9) + repeat(2) + misc(0) + repeat(1)
    s["null_pointers"] = PARAMS_NOMINAL + misc(1) + misc(2) + misc(3) + misc(4) + misc(5) + repeat(1)
    s["adaptation_clip"] = params_groups(0, 0, 0, 0, 0, 0, 0, 0, 112) + \
        step(p=(val(20.0), val(-20.0), val(10.0)), v=(val(5.0), val(-5.0), val(2.0)),
             dt=scale(5)) + repeat(30)
    # heading and hemisphere (extensions): a heading ramp and a jump on a moving setpoint, bad
    # headings (NaN, Inf, the input bound), the measured quaternion's sign flipped in flight,
    # the hemisphere hysteresis set to valid and invalid values
    s["heading_ramp"] = PARAMS_NOMINAL + step_heading(val(0.5), val(0.25), val(0.125)) + \
        repeat(20) + step_heading(val(3.0), val(-1.0), KEEP,
                                  rd12=(val(0.5), KEEP, KEEP, KEEP, KEEP, KEEP)) + repeat(20)
    s["heading_bad"] = PARAMS_NOMINAL + step_heading(NAN) + repeat(2) + \
        step_heading(NOM, INF) + step_heading(KEEP, NOM, NINF) + step_heading(edge(0), NOM, NOM) + \
        repeat(2) + step_heading(edge(2)) + step_heading(NOM) + repeat(2)
    s["quaternion_sign_flip"] = PARAMS_NOMINAL + step(q=quat_dir(127, 10, -5, 3)) + repeat(10) + \
        step(q=quat_dir(-127, -10, 5, -3)) + repeat(10) + step(q=quat_dir(0, 127, 0, 0)) + \
        repeat(10) + step(q=quat_dir(0, -127, 0, 0)) + repeat(10)
    s["hemisphere_settings"] = PARAMS_NOMINAL + set_hemisphere(val(1.0)) + \
        step(q=quat_dir(-127, 0, 0, 0)) + repeat(5) + set_hemisphere(NAN) + \
        set_hemisphere(ZERO) + set_hemisphere(val(1.5)) + set_hemisphere(val(-0.25)) + \
        set_hemisphere(NOM) + step(q=quat_dir(-127, 0, 0, 0)) + repeat(5) + \
        set_hemisphere(val(0.0078125)) + step(q=quat_dir(0, 127, 0, 127)) + repeat(5)
    return s


def main(argv):
    out = Path(argv[1]) if len(argv) > 1 else Path(__file__).resolve().parent / "corpus"
    out.mkdir(parents=True, exist_ok=True)
    for name, data in seeds().items():
        (out / f"seed_{name}").write_bytes(data)
    print(f"wrote {len(seeds())} seeds to {out}")


if __name__ == "__main__":
    main(sys.argv)
