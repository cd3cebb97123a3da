"""The ctypes binding of runtime/ (verify/bindings/runtime.py): the C step equals the generated
chain (CBackend), its estimate update equals the documented scheme (euler_clip), bad input
gives the defined fallback, and init rejections surface as RuntimeInitError."""
import numpy as np
import pytest

from vtolgen.verify.bindings.runtime import (STEP_OUTPUTS, Runtime, RuntimeInitError, clip_radii,
                                            estimate_rates, euler_clip, hemisphere_flip)
from vtolgen.verify.bindings.random_cases import random_cases

DT = 0.01


def normalized_like_c(x, dtype):
    """The state with q / ||q|| evaluated as the C step does (same order, same precision)."""
    x = np.asarray(x, dtype=dtype).copy()
    q = x[6:10]
    qn = np.sqrt(((q[0] * q[0] + q[1] * q[1]) + q[2] * q[2]) + q[3] * q[3])
    x[6:10] = q * (dtype(1.0) / qn)   # one division, four products, as the C
    return x


@pytest.mark.parametrize("precision", ["double", "float"])
def test_step_equals_generated_chain_and_documented_update(cfg, precision):
    from vtolgen.verify.bindings.backends import make_backend
    gen = make_backend(cfg, "c", precision)
    ctl = Runtime(cfg, precision, dt_max=0.05)
    rho = clip_radii(cfg, ctl.dtype)
    flips = 0
    for k, (x, est, ref) in enumerate(random_cases(cfg, 50, seed=11)
                                      + random_cases(cfg, 50, seed=12, heading=True)):
        if k % 3 == 0:
            x = np.concatenate([x[:6], -x[6:10], x[10:]])  # either sign of the quaternion
        ctl.estimates = est
        e0 = ctl.estimates
        h = ctl.hemisphere
        st, out = ctl.step(x, ref, DT)
        assert st == "OK"
        # the same generated code on the same (rounded) inputs, fed h Q with h the memory the
        # hemisphere choice (header section 9) keeps: identical outputs
        xn = normalized_like_c(x, ctl.dtype)
        xh = np.concatenate([xn[:6], h * xn[6:10], xn[10:]]).astype(ctl.dtype)
        expect = gen.step(xh, e0, ref)
        if hemisphere_flip(expect[STEP_OUTPUTS.offsets["q_tilde"]]):
            h, flips = -h, flips + 1
            expect = gen.step(np.concatenate([xn[:6], h * xn[6:10], xn[10:]]).astype(ctl.dtype),
                              e0, ref)
        assert ctl.hemisphere == h
        np.testing.assert_array_equal(out, expect)
        # float: the C rounds each operation to float, numpy in double: one rounding per
        # component and two per clip (documented scheme, not a widened tolerance)
        tol = 0 if precision == "double" else 4 * np.finfo(np.float32).eps * np.max(rho)
        np.testing.assert_allclose(ctl.estimates, euler_clip(e0, estimate_rates(out), DT, rho),
                                   rtol=0, atol=tol)
    assert flips >= 5, flips


def test_hemisphere_api(cfg):
    """set_hemisphere validates delta_h in (0, 1]; 1 is the paper's law (h = +1, and q, -q
    give other torques); the default gives q and -q the same outputs once settled."""
    x, est, ref = random_cases(cfg, 1, seed=5, heading=True)[0]
    xm = np.concatenate([x[:6], -x[6:10], x[10:]])
    a, b = Runtime(cfg, "double", dt_max=0.05), Runtime(cfg, "double", dt_max=0.05)
    for bad in (0.0, -0.1, 1.01, float("nan")):
        assert a.set_hemisphere(bad) == "ERR_DELTA_H"
    _, oa = a.step(x, ref, DT)
    _, ob = b.step(xm, ref, DT)
    q0 = oa[STEP_OUTPUTS.offsets["q_tilde"]]
    assert abs(q0) > 0.2 and a.hemisphere == -b.hemisphere
    np.testing.assert_array_equal(oa, ob)
    a, b = Runtime(cfg, "double", dt_max=0.05), Runtime(cfg, "double", dt_max=0.05)
    assert a.set_hemisphere(1.0) == "OK" and b.set_hemisphere(1.0) == "OK"
    _, oa = a.step(x, ref, DT)
    _, ob = b.step(xm, ref, DT)
    t = STEP_OUTPUTS.offsets["torque"]
    assert a.hemisphere == b.hemisphere == 1.0
    assert np.max(np.abs(oa[t:t + 3] - ob[t:t + 3])) > 1e-3


def test_error_status_gives_fallback_and_keeps_estimates(cfg):
    ctl = Runtime(cfg, "double", dt_max=0.05)
    x, est, ref = random_cases(cfg, 1, seed=2)[0]
    ctl.estimates = est
    before = ctl.estimates
    st, out = ctl.step(x, ref, 0.06)
    assert st == "ERR_DT"
    o = Runtime.unpack(out)
    assert o["thrust"] == cfg.values["mass"] * cfg.values["gravity"]
    assert np.all(o["torque"] == 0) and np.all(np.isfinite(out))
    np.testing.assert_array_equal(ctl.estimates, before)


def test_init_rejection_names_the_parameter(cfg):
    with pytest.raises(RuntimeInitError) as e:
        Runtime(cfg.replace(delta_a=cfg.values["gravity"]), "double")
    assert e.value.status == "ERR_DELTA_A"


def test_mu_d_precheck_equals_generated_mu_d(cfg):
    ctl = Runtime(cfg, "double")
    o = STEP_OUTPUTS.offsets["mu_d"]
    for x, est, ref in random_cases(cfg, 30, seed=5):
        ctl.estimates = est
        mu = ctl.mu_d(x, ref)
        _, out = ctl.step(x, ref, DT)
        # same formula (35), written by hand vs emitted by CasADi: rounding-level agreement
        np.testing.assert_allclose(mu, out[o:o + 3], rtol=0, atol=1e-13 * (1 + np.abs(mu).max()))


@pytest.mark.parametrize("precision", ["double", "float"])
def test_singularity_check_fast_path_never_skips_a_singular_step(cfg, precision):
    """The step's check of section 6 skips forming mu_d when |z| < 1 in (35) bounds mu_d3
    below g with a margin (runtime/vtolgen_runtime.c singular_check_passes). Wherever that
    bound holds, the full check on the runtime's own mu_d passes too; and a step the full check
    rejects is ERR_SINGULAR. References and estimates across the singular set (r''_3 around g)."""
    from vtolgen.derive.params import DERIVED
    from vtolgen.validation import SINGULAR_TOL
    from vtolgen.verify.bindings.backends import CasadiBackend
    ctl = Runtime(cfg, precision, dt_max=0.05)
    dt = ctl.dtype
    g = dt(cfg.values["gravity"])
    tol_g = dt(SINGULAR_TOL[precision]) * g
    P = DERIVED.unpack(np.asarray(CasadiBackend(cfg).par).ravel())
    kz = np.linalg.norm(np.asarray(P["K_p"]).reshape(3, 3)[2]) + abs(float(P["K_v"]))
    rng = np.random.default_rng(17)
    fast, rejected = 0, 0
    for k, (x, est, ref) in enumerate(random_cases(cfg, 400, seed=23)):
        ref = ref.copy()
        ref[6:9] = rng.normal(size=3) * rng.choice([0.1, 1.0, 3.0])
        ref[8] = float(g) + rng.uniform(-3.0 * kz - 2.0, 3.0)   # r''_3 across g
        ctl.estimates = est
        e = ctl.estimates
        mu = ctl.mu_d(x, ref).astype(dt)
        if k % 2:   # mu_d (35) is r'' minus the rest: move the horizontal part of mu_d to ~0
            ref[6:8] -= mu[:2] * (1 - 10.0 ** rng.uniform(-9, 0))
            mu = ctl.mu_d(x, ref).astype(dt)
        a = g - mu[2]
        u_t = np.sqrt((mu[0] * mu[0] + mu[1] * mu[1]) + a * a)
        c1_ok = (u_t + a > tol_g) if a >= 0 else (mu[0] * mu[0] + mu[1] * mu[1] > tol_g * (u_t - a))
        full_ok = bool(u_t > tol_g and c1_ok)
        bound = (ref[8] - e[2]) + kz
        size = abs(ref[8]) + abs(e[2]) + kz + float(g)
        if bound < float(g) - (2 * float(tol_g) + size / 1024):
            fast += 1
            assert full_ok, (x, e, ref)
        st, _ = ctl.step(x, ref, DT)
        if not full_ok:
            rejected += 1
            assert st == "ERR_SINGULAR", st
    assert fast > 50 and rejected > 20, (fast, rejected)


def test_a_step_clamped_by_the_limits_stores_its_hemisphere(cfg):
    """A step that flips the hemisphere memory and is clamped by the actuator limits (header
    section 8: OK, estimates held) stores the flipped h like any OK step: the next step with
    the same input evaluates h Q directly, and q, -q keep giving the same outputs."""
    import dataclasses
    from vtolgen.verify.closed_loop import saturation as Z
    weak = dataclasses.replace(cfg, motors=Z.quad_x(1.4))
    x, est, ref = random_cases(weak, 1, seed=3)[0]
    x = np.array(x, dtype=float)
    ref = np.array(ref, dtype=float)
    ref[3:] = 0.0                                  # hover at r, heading 0: Q_d level
    x[:6] = np.concatenate([ref[:3], np.zeros(3)])   # at rest on the reference
    x[10:13] = 0.0
    half = np.radians(150.0) / 2.0                 # a 150 deg roll error, fed with the sign
    x[6:10] = [-np.cos(half), -np.sin(half), 0.0, 0.0]   # whose q~0 is below -delta_h
    ctl = Runtime(weak, "double", dt_max=0.05)
    assert ctl.hemisphere == 1.0
    st, out = ctl.step(x, ref, DT)
    assert st == "OK" and ctl.saturation != 0, (st, ctl.saturation)
    assert out[STEP_OUTPUTS.offsets["q_tilde"]] >= 0.0
    assert ctl.hemisphere == -1.0
    other = Runtime(weak, "double", dt_max=0.05)
    xm = np.concatenate([x[:6], -x[6:10], x[10:]])
    st2, out2 = other.step(xm, ref, DT)
    assert st2 == "OK" and other.hemisphere == 1.0
    np.testing.assert_array_equal(out, out2)
