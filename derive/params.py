"""Parameters: the user's config (vehicle, gains, projection) and the derived constants.

`CONFIG` is what a user sets (TOML, or a flight stack's parameters); `DERIVED` is what the
controller step reads. `derived_constants` maps one to the other; it depends on parameters only,
so the runtime evaluates it once at init (or after a parameter change), not every step.
The projection order n is structural (it sets the polynomial degree of eta1), so it is fixed
at generation time and recorded in the manifest. So is the drag extension (beyond the paper,
derive/chain.py): a drag build's config and derived structs carry D after the paper's fields
(config_layout(True), derived_layout(True)); without it they are the paper's, unchanged.
"""
import casadi as ca

from .layout import Field, Layout
from .projection import k_alpha_24, two_product_err, two_sum

M3 = (3, 3)

CONFIG = Layout("config", [
    Field("mass", (), "m, kg"),
    Field("gravity", (), "g, m/s^2"),
    Field("inertia", M3, "I_b, kg m^2, body axes, symmetric positive definite"),
    Field("k1", (), "k_1 > 0, position gain (K_p = k_1 Gamma_v^-1)"),
    Field("kv", (), "k_v > 0, velocity gain"),
    Field("k_theta", (), "k_theta > 0, (28)"),
    Field("Gamma_v", M3, "Gamma_v = Gamma_v^T > 0, (35), (48)"),
    Field("K_q", M3, "K_q = K_q^T > 0, (56)"),
    Field("K_w", M3, "K_w = K_w^T > 0, (68)"),
    Field("gamma_q", (), "gamma_q > 0, (48)"),
    Field("gamma_theta1", (), "adaptation gain of (51)"),
    Field("gamma_theta2", (), "adaptation gain of (69)"),
    Field("gamma_theta3", (), "adaptation gain of (70)"),
    Field("delta_a", (), "bound on ||theta_a|| (Assumption 2), m/s^2, < g"),
    Field("delta_b", (), "bound on ||theta_b|| (Assumption 2), N m"),
    Field("eps_alpha", (3,), "projection margins epsilon_alpha > 0 of (24), one per estimate: "
          "theta1_hat (51) and theta2_hat (69) in m/s^2, theta3_hat (70) in N m"),
    Field("delta_alpha", (), "projection smoothing delta_alpha > 0, (26)"),
], "what the user sets: vehicle, gains, projection constants")

DERIVED = Layout("derived", [
    Field("gravity", (), "g (m/s^2), gravity of (4)"),
    Field("mass", (), "m (kg): thrust T = m u_t"),
    Field("inertia", M3, "I_b (kg m^2, body axes) of (6), (68)"),
    Field("K_p", M3, "K_p = k_1 Gamma_v^-1, position gain of (35)"),
    Field("Gamma_v", M3, "Gamma_v of (35), (48), (50), (56)"),
    Field("k_v", (), "k_v of (35), (37)"),
    Field("k_theta", (), "k_theta of (28)"),
    Field("K_v", (), "K_v = k_v + k_theta, velocity gain of (35) (times I)"),
    Field("gamma_q_K_v", (), "gamma_q K_v, in tau2 (50)"),
    Field("gamma_theta1_Gamma_v", M3, "gamma_theta1 Gamma_v, in h_beta1 (52)"),
    Field("K_q", M3, "K_q of (56)"),
    Field("K_w", M3, "K_w of (68)"),
    Field("gamma_q", (), "gamma_q of (48), (68)"),
    Field("two_over_gamma_q", (), "2 / gamma_q, in Omega_d (56)"),
    Field("gamma_theta1", (), "gamma_theta1, adaptation gain of (51)"),
    Field("gamma_theta2", (), "gamma_theta2, adaptation gain of (69)"),
    Field("gamma_theta3", (), "gamma_theta3, adaptation gain of (70)"),
    Field("k_theta_over_gamma_theta1", (), "k_theta / gamma_theta1, in tau2 (50)"),
    Field("delta1_sq", (), "delta_1^2 = (delta_a + k_theta)^2, the ball of the projection in (51), rounded"),
    Field("delta1_sq_lo", (), "delta_1^2 - delta1_sq, its rounding error: the pair for eta1 (25) without cancellation"),
    Field("k_alpha1", (), "k_alpha of (24) at delta_1, eps_alpha[0]: (2 (eps^2 + 2 eps delta_1)^(n+1) delta_1^2)^-1"),
    Field("delta2_sq", (), "delta_2^2 = delta_a^2, the ball of the projection in (69)"),
    Field("k_alpha2", (), "k_alpha of (24) at delta_2 = delta_a, eps_alpha[1]"),
    Field("delta3_sq", (), "delta_3^2 = delta_b^2, the ball of the projection in (70)"),
    Field("k_alpha3", (), "k_alpha of (24) at delta_3 = delta_b, eps_alpha[2]"),
    Field("delta_alpha_sq", (), "delta_alpha^2, smoothing of eta2 (26)"),
], "derived constants read by the controller step: symbol, formula, equation of the paper")


def projection_radii(c):
    """delta_1..3 of the three projections: (51) uses delta_a + k_theta, (69) delta_a,
    (70) delta_b; the estimates stay within delta_i + eps_alpha[i] (Section IV). Works on SX
    fields and on numbers alike."""
    return c["delta_a"] + c["k_theta"], c["delta_a"], c["delta_b"]


def projection_margins(c):
    """eps_alpha_1..3 of the three projections (24), in the units of their estimates:
    theta1_hat (51) and theta2_hat (69) m/s^2, theta3_hat (70) N m. The paper has one
    epsilon_alpha for all three: a config that gives one number sets all three to it
    (derive/config.py), and then every derived constant is the paper's, bit for bit.
    Works on SX fields and on numbers alike."""
    e = c["eps_alpha"]
    return e[0], e[1], e[2]


def projection_bounds(c):
    """delta_i + eps_alpha_i: the balls ||theta_i_hat|| < delta_i + eps_alpha_i the smooth
    projection keeps the estimates in (Section IV), as numbers (floats)."""
    return tuple(float(d) + float(e) for d, e in zip(projection_radii(c), projection_margins(c)))


def derived_constants(c, n):
    """CONFIG fields (dict of SX) -> DERIVED fields (dict of SX)."""
    d1 = projection_radii(c)[0]
    e1, e2, e3 = projection_margins(c)
    # delta_1^2 as a pair hi + lo for eta1 (25) of theta1_hat without cancellation
    # (derive/projection.py): delta_1 = delta_a + k_theta exactly as s + r (TwoSum; the opaque
    # 1 is 0 < g, g > 0 being validated first), then (s + r)^2 = fl(s^2) + (err(s^2) + 2 s r),
    # r^2 (~ulp(s)^2) dropped. Only theta1_hat's projection needs it: its margin eps_alpha[0]
    # is held small by (59), while theta2_hat's and theta3_hat's can be chosen large enough
    # (about delta_i / 4, docs/new-vehicle.md) for the plain difference
    s, r = two_sum(c["delta_a"], c["k_theta"], c["gravity"] > 0)
    s_sq = s * s
    d1_sq = (s_sq, two_product_err(s, s_sq) + (s + s) * r)
    return {
        "gravity": c["gravity"], "mass": c["mass"], "inertia": c["inertia"],
        "K_p": c["k1"] * ca.inv(c["Gamma_v"]), "Gamma_v": c["Gamma_v"],
        "k_v": c["kv"], "k_theta": c["k_theta"], "K_v": c["kv"] + c["k_theta"],
        "gamma_q_K_v": c["gamma_q"] * (c["kv"] + c["k_theta"]),
        "gamma_theta1_Gamma_v": c["gamma_theta1"] * c["Gamma_v"],
        "K_q": c["K_q"], "K_w": c["K_w"],
        "gamma_q": c["gamma_q"], "two_over_gamma_q": 2.0 / c["gamma_q"],
        "gamma_theta1": c["gamma_theta1"], "gamma_theta2": c["gamma_theta2"],
        "gamma_theta3": c["gamma_theta3"],
        "k_theta_over_gamma_theta1": c["k_theta"] / c["gamma_theta1"],
        "delta1_sq": d1_sq[0], "delta1_sq_lo": d1_sq[1], "k_alpha1": k_alpha_24(d1, e1, n),
        "delta2_sq": c["delta_a"] ** 2, "k_alpha2": k_alpha_24(c["delta_a"], e2, n),
        "delta3_sq": c["delta_b"] ** 2, "k_alpha3": k_alpha_24(c["delta_b"], e3, n),
        "delta_alpha_sq": c["delta_alpha"] ** 2,
    }


# --- drag extension (beyond the paper; derive/chain.py) ------------------------------------
# A known linear drag in the design model, v' = mu + theta_a - D v. Structural: only a drag
# build has these fields (after the paper's), so the default structs are the paper's.
DRAG_CONFIG_FIELD = Field("drag", M3, "extension: D, 1/s, world frame (NED), positive "
                                      "semi-definite: the known linear drag v' = ... - D v")
CONFIG_DRAG = Layout("config", CONFIG.fields + [DRAG_CONFIG_FIELD], CONFIG.doc + "; the drag "
                     "extension's D")
DERIVED_DRAG = Layout("derived", DERIVED.fields + [
    Field("drag", M3, "extension: D, 1/s, of the design model v' = mu + theta_a - D v"),
    Field("gamma_q_drag_T", M3, "extension: gamma_q D^T, in tau2 (50) and h_beta1 (52)"),
], DERIVED.doc + "; the drag extension's D")


def config_layout(drag=False):
    """The config struct of a build: CONFIG, or CONFIG_DRAG with the drag extension."""
    return CONFIG_DRAG if drag else CONFIG


def derived_layout(drag=False):
    """The derived struct of a build: DERIVED, or DERIVED_DRAG with the drag extension."""
    return DERIVED_DRAG if drag else DERIVED


def derived_constants_build(c, n, drag=False):
    """derived_constants plus, with the drag extension, D and gamma_q D^T."""
    d = derived_constants(c, n)
    if drag:
        d["drag"] = c["drag"]
        d["gamma_q_drag_T"] = c["gamma_q"] * c["drag"].T
    return d
