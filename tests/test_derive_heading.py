"""The heading extension of derive/chain.py (not in the paper), checked by computation:
psi = 0 is the paper's chain (bit for bit but one rounding in theta2'), what psi means, Lemma 2
with the heading, the Lyapunov identities (57) and the exact V2' of (66)-(70) at states with
psi, psi', psi'' != 0, and Omega_d' against finite differences of a turning trajectory."""
import casadi as ca
import numpy as np
import pytest

from vtolgen.derive import chain, generate
from vtolgen.derive.so3 import Z_HAT, quat_inv, quat_mul_2, rot_R
from vtolgen.verify.bindings.random_cases import random_cases
from vtolgen.verify.paper import identities
from vtolgen.verify.paper.design_trajectory import circle_reference, omega_d_fd_vs_ad, random_attitude


@pytest.fixture(scope="module")
def heading_cases(cfg):
    return random_cases(cfg, 600, seed=21, heading=True)


@pytest.fixture(scope="module")
def sym(cfg):
    inputs, s, out = chain.build_chain(cfg.n)
    params_fn = generate.build_functions(cfg.n)[0].fn
    par = np.asarray(params_fn(cfg.vector())).reshape(-1)
    return inputs, s, par


def fn(sym, exprs, extra=()):
    inputs, s, par = sym
    return identities.numeric(inputs, par, exprs, extra)


def differences(pairs):
    """Over pairs (a, b) of unpacked outputs: the names that differ bit-wise anywhere, and the
    worst norm-wise relative difference max|a - b| / max|b| among them."""
    differing, worst = set(), 0.0
    for a, b in pairs:
        for name in a:
            if not np.array_equal(a[name], b[name]):
                differing.add(name)
                worst = max(worst, np.max(np.abs(np.asarray(a[name]) - b[name])) / np.max(np.abs(b[name])))
    return differing, worst


def test_heading_zero_is_the_papers_chain(cfg, cases):
    """psi = psi' = psi'' = 0: every output of both generated functions equals the paper's
    chain (heading=False) bit for bit, except theta2' (the reverse sweep g_Od^T I_b Omega~ sums
    its adjoints in another order: one rounding), which is within 1e-15 norm-wise."""
    fh, fp = generate.build_functions(cfg.n), generate.build_functions(cfg.n, heading=False)
    par = np.asarray(fh[0].fn(cfg.vector())).reshape(-1)
    pairs = []
    for x, est, ref in cases:
        assert np.all(ref[15:18] == 0)
        for k, lay in ((1, chain.STEP_OUTPUTS), (2, chain.SIGNALS)):
            pairs.append((lay.unpack(np.asarray(fh[k].fn(x, est, ref, par)).ravel()),
                          lay.unpack(np.asarray(fp[k].fn(x, est, ref, par)).ravel())))
    differing, worst = differences(pairs)
    print("psi = 0 against the paper's chain: differing outputs", differing, "worst", worst)
    assert differing <= {"theta2_dot"}, differing
    assert worst <= 1e-15, worst


def test_heading_zero_generated_c_equals_the_papers_generated_c(cfg, cases, c_double, tmp_path):
    """The committed generated/ at psi = 0 against the C of the paper's chain (heading=False,
    rendered and compiled here): the same numbers as the controller without the extension."""
    from vtolgen.verify.bindings import backends
    files = generate.render(cfg.n, heading=False)
    for name, text in files.items():
        (tmp_path / name).write_text(text)
    paper = backends.CBackend(cfg, "double", generated=tmp_path)
    differing, worst = differences([(chain.OUTPUTS.unpack(c_double.evaluate(x, est, ref)),
                                     chain.OUTPUTS.unpack(paper.evaluate(x, est, ref)))
                                    for x, est, ref in cases])
    print("generated C at psi = 0 against the paper's C: differing", differing, "worst", worst)
    assert differing <= {"theta2_dot"}, differing
    assert worst <= 1e-15, worst


def test_what_psi_means(cfg, sym, heading_cases):
    """Q_d = Q_p ⊙ Q_z(psi) with Q_p of (15)-(16): psi = 2 atan2(q_d3, q_d0) (mod 2 pi), Q_p^-1 ⊙
    Q_d = Q_z(psi), (12) holds (same thrust axis), and the horizontal projection of the desired
    body x axis differs from psi by at most pi/2 - 2 atan(sqrt(cos tilt)), with equality
    approached at some headings (the twist is not the projected heading, by design)."""
    inputs, s, par = sym
    g = inputs["par"][1]["gravity"]
    Qd, Qp = s["Q_d"], s["Q_p"]
    f = fn(sym, [Qd, quat_mul_2(quat_inv(Qp), Qd), g * Z_HAT - s["u_t"] * (rot_R(Qd).T @ Z_HAT)
                 - s["mu_d"], rot_R(Qd).T @ ca.DM([1, 0, 0]), rot_R(Qd).T @ Z_HAT, s["mu_d"]])
    worst_gap_ratio = 0.0
    for x, est, r in heading_cases:
        psi = r[15]
        qd, qz, resid, bx, bz, mud = f(x, est, r)
        qd, qz = qd.ravel(), qz.ravel()
        assert abs(np.angle(np.exp(1j * (2 * np.arctan2(qd[3], qd[0]) - psi)))) <= 1e-12
        assert np.max(np.abs(qz - [np.cos(psi / 2), 0, 0, np.sin(psi / 2)])) <= 1e-14
        assert np.max(np.abs(resid)) <= 1e-12 * max(1.0, np.max(np.abs(mud)))
        bx, bz = bx.ravel(), bz.ravel()
        tilt = np.arccos(np.clip(bz[2], -1, 1))
        gap = abs(np.angle(np.exp(1j * (np.arctan2(bx[1], bx[0]) - psi))))
        bound = np.pi / 2 - 2 * np.arctan(np.sqrt(np.cos(tilt))) if tilt < np.pi / 2 else np.pi
        assert gap <= bound + 1e-9, (gap, bound, tilt)
        if tilt < np.pi / 2 and bound > 1e-3:
            worst_gap_ratio = max(worst_gap_ratio, gap / bound)
    assert worst_gap_ratio > 0.9, worst_gap_ratio  # the bound is reached: not an identity


def test_lemma2_with_heading(cfg):
    """Q_d' by AD (any mu_d', psi') equals 1/2 Q_d ⊙ (0, beta) with
    beta = R(Q_z(psi)) Phi(mu_d) mu_d' + psi' z_hat (beta_heading)."""
    mu, mudot = ca.SX.sym("mu", 3), ca.SX.sym("mudot", 3)
    psi, psid = ca.SX.sym("psi"), ca.SX.sym("psid")
    g = cfg.values["gravity"]
    u_t = chain.thrust_14(mu, g)
    c1 = chain.c1_19(u_t, mu, g)
    ch, sh = chain.Q_z_heading(psi)
    Qd = chain.Q_d_heading(chain.Q_d_15_16(mu, u_t, c1), ch, sh)
    lhs = ca.jtimes(Qd, ca.vertcat(mu, psi), ca.vertcat(mudot, psid))
    beta = chain.beta_heading(chain.Phi_19(mu, u_t, c1) @ mudot, chain.R_z_heading(ch, sh), psid)
    rhs = 0.5 * quat_mul_2(Qd, ca.vertcat(0, beta))
    f = ca.Function("f", [mu, mudot, psi, psid], [lhs - rhs, lhs])
    rng = np.random.default_rng(11)
    for _ in range(1000):
        m = rng.normal(0, 3, 3)
        m[2] = min(m[2], 9.0)
        d, l = f(m, rng.normal(size=3), rng.uniform(-7, 7), rng.normal())
        assert np.max(np.abs(np.asarray(d))) <= 1e-12 * max(1.0, np.max(np.abs(np.asarray(l))))


def test_V1_dot_57_with_heading(cfg, sym, heading_cases):
    """d/dt V1 (48) by AD along the design model (psi' and psi'' in the rates) = (57) with
    Phi_psi = R(Q_z(psi)) Phi: the identity carries over (Omega_d cancels psi' z_hat)
    (verify/paper/identities.py)."""
    inputs, s, par = sym
    worst = identities.worst_relative_residual(identities.V1_dot_57(inputs, s, par),
                                               heading_cases, 1, seed=7)
    print("(57) with heading: worst relative residual", worst)
    assert worst <= 1e-10, worst


def test_V2_dot_exact_with_heading(cfg, sym, heading_cases):
    """d/dt V2 (66) along the full design model with (68)-(70) applied (I_b Omega' =
    -S(Omega) I_b Omega + S(z) R theta_b + u) equals the exact V2' (the terms of (71) before the
    bounds, plus the three projection terms), with the heading."""
    inputs, s, par = sym
    worst = identities.worst_relative_residual(identities.V2_dot_exact(inputs, s, par),
                                               heading_cases, 2, seed=8)
    print("exact V2' with heading: worst relative residual", worst)
    assert worst <= 1e-9, worst


def test_omega_d_dot_affine_in_theta_a_with_heading(cfg, sym, heading_cases):
    """(65) with the heading: Omega_d' is affine in theta_a, g_Od = dOmega_d/dv, and the step
    form equals the explicit split."""
    inputs, s, par = sym
    identities.check_step_form(inputs, s, par, heading_cases[:300])


def test_omega_d_dot_matches_finite_differences_with_heading(cfg, sym):
    """A turning trajectory: circle plus psi(t) = 0.4 + 0.9 t + 0.3 sin(1.7 t) (any heading,
    through +-pi), design model integrated by CVODES; a 6th-order central difference of
    Omega_d(t) against f_Od + g_Od theta_a (AD), relative error <= 1e-6
    (verify/paper/design_trajectory.py)."""
    inputs, s, par = sym
    t = ca.SX.sym("t")
    psi = 0.4 + 0.9 * t + 0.3 * ca.sin(1.7 * t)
    y0 = np.concatenate([[0.5, -0.3, -0.2], [0.2, 0.1, -0.4], random_attitude(), [0.1, -0.05, 0.08]])
    worst, compared = omega_d_fd_vs_ad(inputs, s, par, t, circle_reference(t, psi),
                                       np.array([0.4, -0.3, 0.25]), [y0], 2.0, 5e-4, every=7)
    n = sum(compared.values())
    print("Omega_d' with heading, AD vs finite differences: worst relative error", worst, n)
    assert n >= 500 and worst <= 1e-6, worst


def test_rotated_q_tilde_of_tau2_is_R_z_transpose_times_q_tilde():
    """(50) under the heading extension uses Phi_psi^T q~ = Phi^T R(Q_z(psi))^T q~, formed by
    chain.R_z_T_q_tilde_heading from Q~_p without cos psi, sin psi: the same polynomial in
    (ch, sh, p) as R_z_T_times(R_z_heading(ch, sh), Q_tilde_heading(Q~_p, ch, sh)) (sympy,
    exact), and the same numbers to rounding (CasADi)."""
    import sympy as sp
    ch, sh, p0, p1, p2, p3 = sp.symbols("ch sh p0 p1 p2 p3", real=True)
    c, s = ch * ch - sh * sh, 2 * ch * sh                       # R_z_heading
    q = (ch * p1 + sh * p2, ch * p2 - sh * p1, ch * p3 - sh * p0)  # Q_tilde_heading, vector part
    rotated = (c * q[0] - s * q[1], c * q[1] + s * q[0], q[2])     # R_z_T_times
    direct = (ch * p1 - sh * p2, ch * p2 + sh * p1, ch * p3 - sh * p0)
    # on the unit circle ch^2 + sh^2 = 1 (half angles of psi)
    for a, b in zip(rotated, direct):
        assert sp.simplify((a - b).subs(ch, sp.cos(sp.Symbol("t") / 2)).subs(sh, sp.sin(sp.Symbol("t") / 2))) == 0
    P, psi = ca.SX.sym("P", 4), ca.SX.sym("psi")
    chs = chain.Q_z_heading(psi)
    f = ca.Function("f", [P, psi], [chain.R_z_T_q_tilde_heading(P, *chs),
                                    chain.R_z_T_times(chain.R_z_heading(*chs),
                                                      chain.Q_tilde_heading(P, *chs)[1:4])])
    rng = np.random.default_rng(8)
    for _ in range(500):
        Pv = rng.normal(size=4)
        a, b = (np.asarray(v).ravel() for v in f(Pv, rng.uniform(-7, 7)))
        assert np.max(np.abs(a - b)) <= 8 * np.finfo(float).eps * np.max(np.abs(b)), (a, b)
