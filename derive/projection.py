"""The smooth projection of Section IV, equations (22)-(26), for general integer n.

alpha(theta, delta, tau) = -k_alpha eta1 eta2 theta keeps ||theta_hat|| < delta + eps_alpha.
k_alpha (24) depends only on parameters, so it is precomputed at init (see params.py) and
enters here as an input.
"""
import casadi as ca


def ipow(x, k):
    """x**k for a non-negative integer k as plain products (no pow() in the C)."""
    if k < 0:
        raise ValueError("ipow needs k >= 0")
    result, base = None, x
    while k:
        if k & 1:
            result = base if result is None else result * base
        k >>= 1
        if k:
            base = base * base
    return 1 if result is None else result


def k_alpha_24(delta, eps_alpha, n):
    """(24): k_alpha = (2 (eps^2 + 2 eps delta)^(n+1) delta^2)^-1."""
    return 1.0 / (2.0 * ipow(eps_alpha**2 + 2.0 * eps_alpha * delta, n + 1) * delta**2)


# --- ||theta||^2 - delta^2 without cancellation (float) -----------------------------------
# In the shell delta < ||theta|| < delta + eps_alpha the difference d = ||theta||^2 - delta^2 of
# eta1 (25) is at most eps_alpha (2 delta + eps_alpha), while the rounding of ||theta||^2 and of
# delta^2 is ~ulp(delta^2): plain float arithmetic loses a factor ~delta / (2 eps_alpha) of
# relative accuracy there, raised to n + 1 by eta1. The forms below give d to a few ulp of d
# itself: each square as an exact pair (Dekker's product with Veltkamp's split), the two sums
# with Knuth's TwoSum, delta^2 as a pair (hi, lo) of derived constants, and the one subtraction
# that cancels, s - hi, exact by Sterbenz's lemma (s/2 <= hi <= 2 s in the shell). Every added
# term is zero in exact arithmetic (tests/test_derive_numerics.py checks the identities with
# exact rationals). Plain products and sums only: no fma, nothing a C99 compiler may
# reassociate (vtolgen is never built with -ffast-math).

SPLIT = 4097.0   # 2^12 + 1: Veltkamp's split of a float into two halves of 12 bits


def veltkamp_split(a):
    """a = hi + lo with hi of 12 significant bits in float, so hi*hi, hi*lo, lo*lo are exact."""
    t = SPLIT * a
    hi = t - (t - a)
    return hi, a - hi


def two_product_err(a, p):
    """The rounding error of p = fl(a * a): a^2 - p (exact in float; Dekker)."""
    hi, lo = veltkamp_split(a)
    return ((hi * hi - p) + (hi + hi) * lo) + lo * lo


def two_sum(a, b, one):
    """(s, r) with s = fl(a + b), r = a + b - s (exact in binary floating point; Knuth).
    `one` is 1 as an SX node CasADi cannot see through: (a + b) - a is folded to b at
    construction, which is the identity of exact arithmetic, not of float."""
    s = a + b
    bb = s * one - a
    return s, (a - (s - bb)) + (b - bb)


def sum_sq_minus_25(theta, delta_sq, one):
    """||theta||^2 - (hi + lo) for delta_sq = (hi, lo), accurate to a few ulp of the result in
    the shell (see above); delta_sq a single value: the plain difference. delta_sq = (hi, c)
    with c a bare symbol: the plain difference plus c, the correction eta1_correction_25 gives
    (derive/chain.py: AD sees c as a constant, so the time derivative is the plain one's)."""
    if not isinstance(delta_sq, tuple):
        return ca.dot(theta, theta) - delta_sq
    hi, lo = delta_sq
    if isinstance(lo, ca.SX) and lo.is_symbolic() and lo.name() == "eta1_corr":
        return (ca.dot(theta, theta) - hi) + lo
    p = [theta[i] * theta[i] for i in range(3)]
    e = [two_product_err(theta[i], p[i]) for i in range(3)]
    s1, r1 = two_sum(p[0], p[1], one)
    s2, r2 = two_sum(s1, p[2], one)
    return (s2 - hi) + (((r1 + r2) + ((e[0] + e[1]) + e[2])) - lo)


def eta1_correction_25(theta, delta_sq, one):
    """The cancellation-free difference minus the plain one, (||theta||^2 - delta^2) -
    (theta^T theta - hi): zero in exact arithmetic, the rounding the plain form loses in float."""
    return sum_sq_minus_25(theta, delta_sq, one) - (ca.dot(theta, theta) - delta_sq[0])


def eta1_25(theta, delta_sq, n, one=1):
    """(25): (theta^T theta - delta^2)^(n+1) outside the ball of radius delta, 0 inside.
    delta_sq: delta^2, or the pair (hi, lo) of derived constants with hi + lo = delta^2 for the
    cancellation-free difference (sum_sq_minus_25; `one`: an opaque 1, see two_sum).
    max(d, 0) is written if_else(d > 0, d, 0) (the same number): its time derivative (65) is
    a select, where CasADi's derivative of fmax divides by the count of tied arguments."""
    d = sum_sq_minus_25(theta, delta_sq, one)
    return ipow(ca.if_else(d > 0, d, 0), n + 1)


def eta2_26(theta, tau, delta_alpha_sq):
    """(26): theta^T tau + ((theta^T tau)^2 + delta_alpha^2)^(1/2), evaluated without
    cancellation: for theta^T tau < 0 the same number is delta_alpha^2 / (root - theta^T tau)
    (the sum of two nearly opposite numbers loses every digit when -theta^T tau >> delta_alpha)."""
    s = ca.dot(theta, tau)
    root = ca.sqrt(s * s + delta_alpha_sq)
    # root - min(s, 0) > 0 in both branches: the discarded one never divides by zero (in float
    # root == s once s^2 >> delta_alpha^2)
    # min(s, 0) as if_else(s < 0, s, 0): see eta1_25
    return ca.if_else(s >= 0, s + root, delta_alpha_sq / (root - ca.if_else(s < 0, s, 0)))


def alpha_23(theta, delta_sq, tau, k_alpha, delta_alpha_sq, n):
    """(23): alpha(theta, delta, tau) = -k_alpha eta1 eta2 theta. delta_sq: delta^2 or the pair
    (hi, lo) (eta1_25); the opaque 1 of the compensated sums is 0 < k_alpha (k_alpha > 0)."""
    one = k_alpha > 0
    return -k_alpha * eta1_25(theta, delta_sq, n, one) * eta2_26(theta, tau, delta_alpha_sq) * theta
