"""The generated C against the CasADi Function it was generated from, in double and float."""
import numpy as np

from vtolgen.derive import chain

from vtolgen.verify.bindings.backends import fieldwise_rel_err


def _worst(backend, reference, cases):
    worst = {f.name: 0.0 for f in chain.OUTPUTS.fields}
    for x, est, ref in cases:
        err = fieldwise_rel_err(backend.evaluate(x, est, ref), reference.evaluate(x, est, ref),
                                chain.OUTPUTS)
        for k, e in err.items():
            worst[k] = max(worst[k], e)
    return worst


def test_cases_exercise_the_projection(cfg, cases):
    d = cfg.values["delta_a"] + cfg.values["k_theta"]
    active = sum(np.linalg.norm(est[0:3]) > d for _, est, _ in cases)
    assert len(cases) >= 1000 and active >= 300


def test_c_double_equals_casadi(c_double, casadi_backend, cases):
    worst = _worst(c_double, casadi_backend, cases)
    assert max(worst.values()) <= 1e-12, worst


def test_c_float_close_to_double(c_float, c_double, cases):
    worst = _worst(c_float, c_double, cases)
    print("float vs double, worst norm-wise relative error per output:", worst)
    assert max(worst.values()) <= 1e-5, worst


def test_c_with_heading_equals_casadi_and_float_holds(cfg, c_double, c_float, casadi_backend):
    """The same at states with a heading (extension: psi, psi', psi'' != 0)."""
    from vtolgen.verify.bindings.random_cases import random_cases
    hcases = random_cases(cfg, 600, seed=4, heading=True)
    assert all(abs(ref[15]) > 0 for _, _, ref in hcases)
    worst = _worst(c_double, casadi_backend, hcases)
    assert max(worst.values()) <= 1e-12, worst
    worst = _worst(c_float, c_double, hcases)
    print("with heading, float vs double:", worst)
    assert max(worst.values()) <= 1e-5, worst


def test_double_build_drops_the_float_only_correction(cfg, c_double, casadi_backend, cases):
    """The double build adds 0 for eta1's cancellation-free correction (VTOLGEN_FLOAT_ONLY,
    vtolgen_real.h): its step equals the chain with the plain difference (build_chain(n,
    eta1_correction=False)) to rounding, while the chain with the correction differs from it
    at projection-shell states (by far less than the 1e-12 the double build is held to)."""
    import casadi as ca
    inputs, _, out = chain.build_chain(cfg.n, eta1_correction=False)
    plain = ca.Function("plain", [inputs[k][0] for k in ("x", "est", "ref", "par")],
                        [chain.STEP_OUTPUTS.flatten_sx(out)])
    worst_plain, differs = 0.0, 0
    for x, est, ref in cases:
        want = np.asarray(plain(x, est, ref, casadi_backend.par)).ravel()
        got = c_double.step(x, est, ref)
        err = fieldwise_rel_err(got, want)
        worst_plain = max(worst_plain, max(err.values()))
        with_corr = chain.STEP_OUTPUTS.pack(chain.OUTPUTS.unpack(casadi_backend.evaluate(x, est, ref)))
        differs += bool(np.any(with_corr != want))
    print(f"double build vs the plain-eta1 chain: {worst_plain:.1e}; {differs} of {len(cases)} "
          "states where the correction changes the chain")
    assert worst_plain <= 1e-14, worst_plain
    assert differs >= 10, differs
