"""Stable evaluation of formulas that cancel as printed: c_1 of (19) towards the singular
set L, and eta_2 of (26) for theta^T tau << 0, each checked against the printed formula in
50-digit arithmetic (mpmath), to a few ulps in double; and ||theta||^2 - delta^2 of eta_1 (25)
in the projection shell, proved equal to the printed difference in exact arithmetic (sympy)
and checked in float against exact rationals."""
import casadi as ca
import mpmath
import numpy as np

from vtolgen.derive import chain
from vtolgen.derive.projection import eta2_26

mpmath.mp.dps = 50
EPS = np.finfo(float).eps


def test_eta2_is_accurate_where_the_printed_sum_cancels():
    th, tau = ca.SX.sym("th", 3), ca.SX.sym("tau", 3)
    da2 = ca.SX.sym("da2")
    f = ca.Function("eta2", [th, tau, da2], [eta2_26(th, tau, da2)])
    rng = np.random.default_rng(0)
    worst = 0.0
    for k in range(2000):
        # theta = (s, 0, 0), tau = (1, 0, 0): theta^T tau = s exactly, so the comparison sees
        # the evaluation of (26) only, not the rounding of the dot product
        s_val = rng.choice([-1, 1]) * 10.0 ** rng.uniform(-4, 4)
        d2 = 10.0 ** rng.uniform(-4, 0)
        s = mpmath.mpf(s_val)
        exact = s + mpmath.sqrt(s * s + mpmath.mpf(d2))       # (26) as printed, 50 digits
        got = float(f([s_val, 0, 0], [1, 0, 0], d2))
        worst = max(worst, abs(got - float(exact)) / float(exact))
    assert worst <= 8 * EPS, worst


def test_c1_is_accurate_towards_the_singular_set():
    mu = ca.SX.sym("mu", 3)
    g = 9.81
    u_t = chain.thrust_14(mu, g)
    f = ca.Function("c1", [mu], [chain.c1_19(u_t, mu, g)])
    rng = np.random.default_rng(1)
    worst = 0.0
    for k in range(2000):
        m = rng.normal(0, 5, 3)
        m[:2] *= 10.0 ** rng.uniform(-8, 0)
        m3 = [mpmath.mpf(x) for x in m]
        ut = mpmath.sqrt(m3[0] ** 2 + m3[1] ** 2 + (g - m3[2]) ** 2)
        exact = ut + g - m3[2]                                  # printed c_1, 50 digits
        worst = max(worst, abs(float(f(m)) - float(exact)) / float(exact))
    assert worst <= 8 * EPS, worst


# --- ||theta||^2 - delta^2 of eta1 (25) in the projection shell (derive/projection.py) ------

def test_cancellation_free_difference_is_the_difference_in_exact_arithmetic():
    """sum_sq_minus_25 with the pair (hi, lo) equals theta^T theta - (hi + lo) as a polynomial
    identity (sympy: the split, the product errors and the TwoSum errors cancel exactly), and
    so does the derived pair: (s + r)^2 with s + r = delta_a + k_theta."""
    import sympy as sp
    from vtolgen.derive.projection import sum_sq_minus_25, two_product_err, two_sum
    th = sp.symbols("th0:3", real=True)
    hi, lo, a, k = sp.symbols("hi lo a k", real=True)
    got = sum_sq_minus_25(list(th), (hi, lo), sp.Integer(1))
    assert sp.expand(got - (th[0] ** 2 + th[1] ** 2 + th[2] ** 2 - hi - lo)) == 0
    s, r = two_sum(a, k, sp.Integer(1))
    assert sp.expand(s + r - (a + k)) == 0
    s_sq = s * s
    assert sp.expand(s_sq + two_product_err(s, s_sq) + (s + s) * r + r * r - (a + k) ** 2) == 0


def _exact(x):
    from fractions import Fraction
    return Fraction(float(x))


def test_cancellation_free_difference_is_accurate_in_float():
    """In float32 (numpy scalars: every operation rounded to float, as the float build), in
    the shell delta < ||theta|| < delta + eps with eps << delta: the plain difference loses a
    factor ~delta / (2 eps); the compensated one, with delta^2 as the derived pair of
    derive/params.py, is within a few ulp of the exact difference of the float inputs."""
    from vtolgen.derive.projection import sum_sq_minus_25, two_product_err, two_sum
    f32 = np.float32
    one = f32(1)
    rng = np.random.default_rng(7)
    worst_comp, worst_plain = 0.0, 0.0
    for trial in range(3000):
        da, kt = f32(rng.uniform(0.5, 5)), f32(rng.uniform(0.05, 2))
        eps = float(da + kt) * 10.0 ** rng.uniform(-4, -1)
        s, r = two_sum(da, kt, one)                       # derive/params.py, in float
        s_sq = s * s
        pair = (s_sq, two_product_err(s, s_sq) + (s + s) * r)
        u = rng.normal(size=3)
        rad = (float(da) + float(kt)) + eps * rng.uniform(0.05, 1.0)
        th = [f32(x) for x in u / np.linalg.norm(u) * rad]
        exact = sum(_exact(t) ** 2 for t in th) - (_exact(da) + _exact(kt)) ** 2
        if exact <= 0:
            continue
        comp = sum_sq_minus_25(th, pair, one)
        assert type(comp) is np.float32
        plain = (th[0] * th[0] + th[1] * th[1] + th[2] * th[2]) - (da + kt) * (da + kt)
        worst_comp = max(worst_comp, float(abs(_exact(comp) - exact) / exact))
        worst_plain = max(worst_plain, float(abs(_exact(plain) - exact) / exact))
    feps = float(np.finfo(np.float32).eps)
    assert worst_comp <= 4 * feps, worst_comp
    assert worst_plain > 100 * feps, worst_plain      # what the plain form loses there


def test_chain_leaves_no_correction_symbol():
    """eta1 (25) of theta1_hat is differentiated with its correction as a symbol AD sees as a
    constant (derive/chain.py virtual_controls); build_chain substitutes it afterwards, so
    none is left in the outputs or signals (tests/test_derive_chain.py checks that Omega_d'
    still matches finite differences through the shell)."""
    inputs, s, out = chain.build_chain(1)
    names = {str(v) for e in list(out.values()) + [v for v in s.values() if isinstance(v, ca.SX)]
             for v in ca.symvar(e)}
    assert "eta1_corr" not in names and "eta1_corr" not in s
    assert {"theta1_dot", "omega_d", "f_omega_d", "g_omega_d"} <= set(out)
