"""The drag extension of derive/chain.py (not in the paper; structural, build_chain(n, drag=True)):
the design model v' = mu + theta_a - D v, checked by computation as the heading extension is:
the flag off is today's chain (the committed generated/ byte for byte, no drag anywhere in it),
D = 0 in a drag build against the default build, the error dynamics (36)-(37) unchanged and
g_mu_d = D - K_v phi(v~), the Lyapunov identities (57) and the exact V2' of (66)-(70) along the
drag model, Omega_d' affine in theta_a with g_Od = dOmega_d/dv, AD against finite differences of
a trajectory of the drag model, and the generated drag C against CasADi (double, float)."""
import json

import casadi as ca
import numpy as np
import pytest

from vtolgen.derive import chain, generate
from vtolgen.derive.params import config_layout, derived_layout
from vtolgen.paths import GENERATED
from vtolgen.verify.bindings.random_cases import random_cases
from vtolgen.verify.paper import identities
from vtolgen.verify.paper.design_trajectory import circle_reference, omega_d_fd_vs_ad, random_attitude

# a drag that is not diagonal, not symmetric (the identities hold for any constant D; the
# validation asks for D + D^T positive semi-definite, which this one is)
D_TEST = np.array([[0.45, 0.08, 0.0], [-0.05, 0.40, 0.03], [0.02, 0.0, 0.87]])


@pytest.fixture(scope="module")
def dcfg(cfg):
    return cfg.replace(drag=D_TEST)


@pytest.fixture(scope="module")
def drag_cases(cfg):
    """Cases with a heading (the drag and the heading extension together) and without."""
    return random_cases(cfg, 400, seed=31, heading=True) + random_cases(cfg, 200, seed=32)


@pytest.fixture(scope="module")
def sym(dcfg):
    inputs, s, out = chain.build_chain(dcfg.n, drag=True)
    derived_fn = generate.build_functions(dcfg.n, drag=True)[0].fn
    par = np.asarray(derived_fn(dcfg.generated_vector())).reshape(-1)
    return inputs, s, par


def fn(sym, exprs, extra=()):
    inputs, s, par = sym
    return identities.numeric(inputs, par, exprs, extra)


# --- the flag off ----------------------------------------------------------------------------

def test_flag_off_is_todays_chain_and_the_committed_generated(cfg):
    """Without the flag every generated file but the manifest is the committed generated/
    byte for byte (the C and headers of before the extension: the default does not grow),
    the manifest records drag = false, the structs have no drag field, and nothing of the
    extension reaches the default build."""
    files = generate.render(cfg.n)
    for name, text in files.items():
        if name != "manifest.json":
            assert (GENERATED / name).read_text() == text, name
    man = json.loads(files["manifest.json"])
    assert man["extensions"]["drag"] is False
    assert "VTOLGEN_EXTENSION_DRAG" not in files["vtolgen_generated.h"]
    assert "drag" not in files["vtolgen_generated.h"]
    for lay in man["layouts"]:
        assert all("drag" not in f["name"] for f in lay["fields"])
    _, s, _ = chain.build_chain(cfg.n)
    assert "drag_v" not in s and "DT_PhiT_q" not in s
    fd = generate.render(cfg.n, drag=True)
    mand = json.loads(fd["manifest.json"])
    assert mand["extensions"]["drag"] is True
    assert "#define VTOLGEN_EXTENSION_DRAG 1" in fd["vtolgen_generated.h"]
    sizes = {lay["name"]: lay["size"] for lay in mand["layouts"]}
    assert sizes["config"] == config_layout().size + 9
    assert sizes["derived"] == derived_layout().size + 18
    print("SX instructions default / drag:",
          [(f["name"], g["sx_instructions"], f["sx_instructions"])
           for f, g in zip(mand["functions"], man["functions"])])


def test_drag_zero_against_the_default_build(cfg, cases):
    """A drag build with D = 0 against the default build at 1200 random states: every output
    of both generated functions (CasADi) bit for bit (x + 0 = x: the drag terms add exact
    zeros, and the paper's terms keep their order)."""
    fd, f0 = generate.build_functions(cfg.n, drag=True), generate.build_functions(cfg.n)
    z = cfg.replace(drag=np.zeros((3, 3)))
    pd = np.asarray(fd[0].fn(z.generated_vector())).reshape(-1)
    p0 = np.asarray(f0[0].fn(cfg.vector())).reshape(-1)
    assert np.array_equal(pd[:p0.size], p0) and np.all(pd[p0.size:] == 0)
    worst, differing, equal = 0.0, set(), 0
    for x, est, ref in cases:
        same = True
        for k, lay in ((1, chain.STEP_OUTPUTS), (2, chain.SIGNALS)):
            a = lay.unpack(np.asarray(fd[k].fn(x, est, ref, pd)).ravel())
            b = lay.unpack(np.asarray(f0[k].fn(x, est, ref, p0)).ravel())
            for name in a:
                if not np.array_equal(a[name], b[name]):
                    same = False
                    differing.add(name)
                    worst = max(worst, np.max(np.abs(np.asarray(a[name]) - b[name]))
                                / np.max(np.abs(b[name])))
        equal += same
    print(f"D = 0 against the default build: {equal}/{len(cases)} states bit for bit, "
          f"differing outputs {sorted(differing)}, worst norm-wise relative {worst:.3g}")
    assert equal == len(cases) and not differing, (equal, differing, worst)


# --- the construction ------------------------------------------------------------------------

def test_error_dynamics_unchanged_and_g_mu_d(dcfg, sym, drag_cases):
    """Along the drag model: v~' = f_v1 + theta1~ exactly as in (36)-(37) (the drag is
    cancelled by mu_d + D v), and mu_d' is affine in theta_a with d mu_d'/d theta_a =
    D - K_v phi(v~) (the paper's g_mu_d is -K_v phi(v~))."""
    inputs, s, par = sym
    est, P = inputs["est"][1], inputs["par"][1]
    theta_a = ca.SX.sym("ta", 3)
    rates = identities.flat_rates(*identities.design_rates(inputs, s, theta_a))
    v_tilde_dot = chain.time_derivative(s["v_tilde"], identities.flats(inputs), rates)
    theta1_tilde = theta_a - est["theta1"] - P["k_theta"] * chain.z_29(s["v_tilde"])      # (28)
    mu_d_dot = chain.time_derivative(s["mu_d"], identities.flats(inputs), rates)
    assert ca.is_linear(mu_d_dot, theta_a)
    g_mu_d = ca.jacobian(mu_d_dot, theta_a)
    f = fn(sym, [v_tilde_dot - (s["f_v1"] + theta1_tilde), v_tilde_dot,
                 g_mu_d - (P["drag"] - P["K_v"] * chain.phi_30(s["v_tilde"])), g_mu_d], [theta_a])
    rng = np.random.default_rng(5)
    for x, e, r in drag_cases:
        d1, a1, d2, a2 = f(x, e, r, rng.normal(size=3))
        assert np.max(np.abs(d1)) <= 1e-13 * max(1.0, np.max(np.abs(a1)))
        assert np.max(np.abs(d2)) <= 1e-14 * max(1.0, np.max(np.abs(a2)))


def test_V1_dot_57_along_the_drag_model(sym, drag_cases):
    """d/dt V1 (48) by AD along v' = mu + theta_a - D v equals (57) as printed (W1, W2 of the
    paper): the drag terms of mu_d' are all cancelled by Omega_d (through h_beta1) or by the
    tuning function tau2 (the theta1~ term) (verify/paper/identities.py)."""
    inputs, s, par = sym
    worst = identities.worst_relative_residual(identities.V1_dot_57(inputs, s, par),
                                               drag_cases, 1, seed=7)
    print("(57) along the drag model: worst relative residual", worst)
    assert worst <= 1e-10, worst


def test_V1_dot_57_breaks_without_the_drag_terms(dcfg, sym, drag_cases):
    """The identity above is not vacuous: with mu_d's D v kept but tau2's and h_beta1's drag
    terms left out (the paper's (50), (52) as printed), V1' along the drag model differs from
    (57) by O(1)."""
    inputs, s, par = sym
    x, est, ref, P = (inputs[k][1] for k in ("x", "est", "ref", "par"))
    # rebuild the tail of the chain without the two drag terms, same mu_d (with D v)
    s2 = dict(s)
    s2["tau2"] = chain.tau2_50(s["v_tilde"], s["f_v1"], s["PhiT_q"], P)
    s2["theta1_dot"], s2["alpha1"] = chain.theta1_dot_51(est["theta1"], s2["tau2"], P, dcfg.n)
    h = chain.h_beta1_52(ref, s["p_tilde"], s["v_tilde"], s2["alpha1"], P)
    Phi_h = chain.beta_heading(s["gamma_Phi"] * (s["Psi"] @ h),
                               chain.R_z_heading(*chain.Q_z_heading(ref["psi"])), ref["psi_d1"])
    s2["Omega_d"] = chain.Omega_d_56(Phi_h, s["u_t"], s["q_bar"], s["R"], s["v_tilde"],
                                     s["q_tilde"], P)
    theta_a = ca.SX.sym("ta", 3)
    V1, rhs, _ = identities.V1_terms(inputs, s2, theta_a)
    V1_dot = chain.time_derivative(V1, identities.flats(inputs), identities.flat_rates(*identities.design_rates(inputs, s2, theta_a)))
    f = fn(sym, [V1_dot - rhs, V1_dot], [theta_a])
    rng = np.random.default_rng(7)
    worst = max(abs(f(x_, e_, r_, rng.normal(size=3))[0].item()) / max(
        abs(f(x_, e_, r_, np.zeros(3))[1].item()), 1.0) for x_, e_, r_ in drag_cases[:100])
    print("(57) without the drag terms of (50), (52): worst relative residual", worst)
    assert worst > 1e-2, worst


def test_V2_dot_exact_along_the_drag_model(sym, drag_cases):
    """d/dt V2 (66) along the full drag design model with (68)-(70) applied (I_b Omega' =
    -S(Omega) I_b Omega + S(z) R theta_b + u) equals the exact V2' (the terms of (71) before the
    bounds, plus the three projection terms)."""
    inputs, s, par = sym
    worst = identities.worst_relative_residual(identities.V2_dot_exact(inputs, s, par),
                                               drag_cases, 2, seed=8)
    print("exact V2' along the drag model: worst relative residual", worst)
    assert worst <= 1e-9, worst


def test_omega_d_dot_affine_and_step_form_with_drag(sym, drag_cases):
    """(65) along the drag model: Omega_d' affine in theta_a, g_Od = dOmega_d/dv (theta_a still
    enters only through v'), and the step form (forward sweep with theta_a := theta2_hat,
    reverse sweep w.r.t. v) equals the explicit split."""
    inputs, s, par = sym
    identities.check_step_form(inputs, s, par, drag_cases[:300])


def test_omega_d_dot_matches_finite_differences_along_the_drag_model(dcfg, sym):
    """A circle with a turning heading, the drag design model v' = mu + theta_a - D v
    integrated by CVODES (verify/paper/design_trajectory.py, D given as numbers); a 6th-order
    central difference of Omega_d(t) against f_Od + g_Od theta_a (AD), relative error <= 1e-6."""
    inputs, s, par = sym
    t = ca.SX.sym("t")
    psi = 0.4 + 0.9 * t + 0.3 * ca.sin(1.7 * t)
    y0 = np.concatenate([[0.5, -0.3, -0.2], [0.2, 0.1, -0.4], random_attitude(),
                         [0.1, -0.05, 0.08]])
    worst, compared = omega_d_fd_vs_ad(inputs, s, par, t, circle_reference(t, psi),
                                       np.array([0.4, -0.3, 0.25]), [y0], 2.0, 5e-4, every=7,
                                       drag=D_TEST)
    n = sum(compared.values())
    print("Omega_d' along the drag model, AD vs finite differences: worst relative error",
          worst, n)
    assert n >= 500 and worst <= 1e-6, worst
    # the check sees the drag: along the model without it, AD of the drag chain disagrees
    worst0, _ = omega_d_fd_vs_ad(inputs, s, par, t, circle_reference(t, psi),
                                 np.array([0.4, -0.3, 0.25]), [y0], 0.5, 5e-4, every=7)
    assert worst0 > 1e-3, worst0


# --- the generated drag C --------------------------------------------------------------------

@pytest.fixture(scope="module")
def drag_dir(tmp_path_factory, cfg):
    d = tmp_path_factory.mktemp("drag_gen")
    generate.write(d, cfg.n, drag=True)
    return d


def test_generated_drag_c_equals_casadi(dcfg, drag_dir, drag_cases):
    """The generated drag C (double) against the CasADi Function of the drag chain, and float
    against double, every output (step and signals)."""
    from vtolgen.verify.bindings import backends
    ref = backends.make_backend(dcfg, "casadi")
    worst = {"double": 0.0, "float": 0.0}
    for prec in ("double", "float"):
        c = backends.make_backend(dcfg, "c", prec, generated=drag_dir)
        for x, est, r in drag_cases:
            err = backends.fieldwise_rel_err(c.evaluate(x, est, r), ref.evaluate(x, est, r),
                                             chain.OUTPUTS)
            worst[prec] = max(worst[prec], max(err.values()))
    print("generated drag C against CasADi: worst norm-wise relative error", worst)
    assert worst["double"] <= 1e-12 and worst["float"] <= 1e-5, worst


# --- validation and the front-ends -----------------------------------------------------------

def _toml(cfg_path, line):
    text = open(cfg_path).read()
    return text.replace("[vehicle]", "[vehicle]\n" + line, 1)


def test_config_drag_key_shapes_and_errors(tmp_path):
    """[vehicle] drag: 3 diagonal entries or a 3x3 matrix (1/s); a wrong shape or type names
    the key; not positive semi-definite is ERR_DRAG, in double and float."""
    from vtolgen import validation
    from vtolgen.derive import config as config_mod
    from vtolgen.paths import DEFAULT_CONFIG
    ok = {"[0.4, 0.4, 0.8]": np.diag([0.4, 0.4, 0.8]),
          "[[0.4, 0.1, 0], [-0.1, 0.4, 0], [0, 0, 0.8]]":
              np.array([[0.4, 0.1, 0], [-0.1, 0.4, 0], [0, 0, 0.8]])}
    for i, (text, D) in enumerate(ok.items()):
        f = tmp_path / f"ok{i}.toml"
        f.write_text(_toml(DEFAULT_CONFIG, f"drag = {text}"))
        c = validation.load_config(f)
        assert np.array_equal(c.drag, D) and c.generated_vector().size == c.vector().size + 9
        assert c.limits == config_mod.load(DEFAULT_CONFIG).limits
    for text in ("[0.4, 0.4]", "[0.4, true, 0.8]", '"0.4"', "[[1, 0], [0, 1]]"):
        f = tmp_path / "shape.toml"
        f.write_text(_toml(DEFAULT_CONFIG, f"drag = {text}"))
        with pytest.raises(config_mod.ConfigError, match=r"vehicle\.drag: expected 3 numbers "
                           r"\(the diagonal of D, 1/s\) or a 3x3 matrix"):
            config_mod.load(f)
    for text in ("[-0.1, 0.4, 0.8]", "[[0.1, 1, 0], [1, 0.1, 0], [0, 0, 0.8]]", "[0.4, inf, 0.8]"):
        f = tmp_path / "bad.toml"
        f.write_text(_toml(DEFAULT_CONFIG, f"drag = {text}"))
        for prec in ("double", "float"):
            try:
                validation.load_config(f, prec)
            except config_mod.ConfigError as e:       # inf: not finite, the loader's error
                assert "inf" in text and "vehicle.drag" in str(e)
                continue
            except validation.ValidationError as e:
                assert e.status == "ERR_DRAG" and "vehicle.drag" in str(e), str(e)
                continue
            raise AssertionError(f"drag = {text} accepted")


@pytest.mark.parametrize("precision", ["double", "float"])
def test_c_runtime_init_checks_drag_as_python(dcfg, drag_dir, precision):
    """vtolgen_rt_init of a drag build names ERR_DRAG for the D the Python validation refuses,
    accepts the ones it accepts (same rule: principal minors of (D + D^T) / 2, no tolerance)."""
    from vtolgen import validation
    from vtolgen.verify.bindings.runtime import Runtime, RuntimeInitError
    dtype = np.float32 if precision == "float" else np.float64
    Ds = [D_TEST, np.zeros((3, 3)), np.diag([0.0, 0.3, 0.0]), np.diag([-1e-9, 0.4, 0.8]),
          np.array([[0.1, 1.0, 0], [1.0, 0.1, 0], [0, 0, 0.8]]),      # indefinite symmetric part
          np.array([[0.0, 1.0, 0], [-1.0, 0.0, 0], [0, 0, 0]]),       # skew: S = 0, semi-definite
          np.array([[1.0, 1.0, 0], [1.0, 1.0, 0], [0, 0, 0.5]]),      # singular, semi-definite
          np.diag([0.4, np.nan, 0.8])]
    seen = set()
    for D in Ds:
        c = dcfg.replace(drag=D)
        py_ok = validation.drag_psd(D.astype(dtype), dtype)
        try:
            Runtime(c, precision, generated=drag_dir)
            c_status = "OK"
        except RuntimeInitError as e:
            c_status = e.status
        assert c_status == ("OK" if py_ok else "ERR_DRAG"), (D, c_status)
        seen.add(c_status)
    assert seen == {"OK", "ERR_DRAG"}


def test_generated_mismatch_and_generate_refuses_the_committed_folder(dcfg, cfg, drag_dir,
                                                                      tmp_path):
    """A config with drag on the default generated/ and a config without drag on a drag build
    are refused with the command to run; `vtolgen generate` writes a drag build only to --out
    DIR (never the committed generated/), `--check` compares it."""
    from vtolgen import validation
    from vtolgen.cli import main
    from vtolgen.paths import DEFAULT_CONFIG
    with pytest.raises(validation.GenerationMismatch, match="without the drag extension.*"
                       "vtolgen generate --config"):
        validation.check_generated(dcfg, GENERATED)
    with pytest.raises(validation.GenerationMismatch, match="with the drag extension"):
        validation.check_generated(cfg, drag_dir)
    assert validation.check_generated(dcfg, drag_dir)["extensions"]["drag"] is True
    f = tmp_path / "drag.toml"
    f.write_text(_toml(DEFAULT_CONFIG, "drag = [0.45, 0.45, 0.87]"))
    assert main(["generate", "--config", str(f)]) == 2
    out = tmp_path / "gen"
    assert main(["generate", "--config", str(f), "--out", str(out)]) == 0
    assert main(["generate", "--config", str(f), "--out", str(out), "--check"]) == 0
    assert main(["generate", "--config", str(DEFAULT_CONFIG), "--out", str(out), "--check"]) == 1
    assert json.loads((out / "manifest.json").read_text())["extensions"]["drag"] is True


def test_eval_runs_a_drag_build(drag_dir, tmp_path, capsys, monkeypatch):
    """`vtolgen eval --generated DIR` with a drag config: the C answers as CasADi does; on the
    committed generated/ the same config is refused (exit 2, the generate command named)."""
    import io
    from vtolgen.cli import main
    from vtolgen.paths import DEFAULT_CONFIG
    f = tmp_path / "drag.toml"
    f.write_text(_toml(DEFAULT_CONFIG, "drag = [0.45, 0.45, 0.87]"))
    line = json.dumps({"p": [0.1, 0.2, -0.3], "v": [1.0, -0.5, 0.2], "q": [1, 0, 0, 0],
                       "omega": [0, 0, 0], "theta1": [0, 0, 0], "theta2": [0, 0, 0],
                       "theta3": [0, 0, 0], "ref": [[0, 0, 0]] * 5}) + "\n"
    outs = {}
    for backend, extra in (("c", ["--generated", str(drag_dir)]), ("casadi", [])):
        monkeypatch.setattr("sys.stdin", io.StringIO(line))
        assert main(["eval", "--config", str(f), "--backend", backend] + extra) == 0
        outs[backend] = json.loads(capsys.readouterr().out.strip().splitlines()[-1])
    assert outs["c"]["status"] == "ok"
    np.testing.assert_allclose(outs["c"]["torque"], outs["casadi"]["torque"], rtol=1e-12)
    monkeypatch.setattr("sys.stdin", io.StringIO(line))
    assert main(["eval", "--config", str(f)]) == 2
    assert "drag" in capsys.readouterr().err


def test_export_writes_D_for_a_drag_build(drag_dir, tmp_path):
    """`vtolgen export` of a drag config: the initializer carries D, and a C program built
    against the drag build (strict flags) initializes with it: status OK, D bit for bit."""
    import subprocess
    from vtolgen.cli import main
    from vtolgen.paths import DEFAULT_CONFIG, RUNTIME
    from vtolgen.verify.bindings.cbuild import STRICT, compiler
    f = tmp_path / "drag.toml"
    f.write_text(_toml(DEFAULT_CONFIG, "drag = [[0.45, 0.01, 0], [0, 0.45, 0], [0, 0, 0.87]]"))
    assert main(["export", "--config", str(f), "--out", str(tmp_path / "p.h"),
                 "--dt-max", "0.01"]) == 0
    (tmp_path / "m.c").write_text(
        '#include "p.h"\n#include <stdio.h>\nint main(void)\n{\n  vtolgen_rt c;\n'
        '  vtolgen_rt_params prm = VTOLGEN_EXPORT_RT_PARAMS;\n'
        '  vtolgen_rt_status st = vtolgen_rt_init(&c, &prm);\n'
        '  printf("%s %a %a %a\\n", vtolgen_rt_status_name(st), prm.cfg.drag[0][0], '
        'prm.cfg.drag[0][1], prm.cfg.drag[2][2]);\n  return (int)st;\n}\n')
    exe = tmp_path / "m"
    srcs = [str(tmp_path / "m.c"), str(RUNTIME / "vtolgen_runtime.c")] + \
        [str(p) for p in sorted(drag_dir.glob("*.c"))]
    subprocess.run([compiler(), *STRICT, "-O2", f"-I{tmp_path}", f"-I{drag_dir}", f"-I{RUNTIME}",
                    *srcs, "-o", str(exe), "-lm"], check=True, capture_output=True)
    out = subprocess.run([str(exe)], capture_output=True, text=True).stdout.split()
    assert out[0] == "OK" and [float.fromhex(x) for x in out[1:]] == [0.45, 0.01, 0.87]


# --- the closed loop (the paper's simulator, the plant with -D v) ----------------------------

DRAG_DIAG = (0.45, 0.45, 0.87)   # 1/s: about rotorpy's hummingbird rotor drag at hover


def test_closed_loop_with_drag_v2_nonincreasing_and_tracking(cfg, drag_dir):
    """The drag build in the loop on the plant (3)-(6) with -D v (the config's D): V2 of (66)
    nonincreasing along the continuous-setting trajectory of the circle in wind (where the
    local assumptions hold: D v stays small against the margin of (59)), and at 500 Hz the
    Theorem 1 checks hold, with a smaller late error than the paper's law flying the same
    drag plant."""
    from vtolgen.verify.closed_loop import scenarios as S
    dcfg = cfg.replace(drag=np.diag(DRAG_DIAG))
    scn = S.get("circle-wind")
    v2 = S.v2_check(scn, dcfg, rate=500.0, duration=3.0, generated=drag_dir)
    print("V2 with drag:", {k: v for k, v in v2.items() if k != "result"})
    assert v2["nonincreasing"] and v2["V2_final"] < 0.7 * v2["V2_initial"]
    res = S.run(scn, dcfg, "adaptive", duration=20.0, generated=drag_dir)
    ver = S.theorem1_verdicts(res, dcfg)
    paper = S.run(scn, cfg, "adaptive", duration=20.0,
                  plant_overrides={"drag": tuple(map(tuple, np.diag(DRAG_DIAG)))})
    late = lambda r: float(np.max(np.linalg.norm(r.p_err[r.t >= 15.0], axis=1)))
    print("circle-wind with drag, late error (15-20 s): drag build", late(res),
          "paper's law", late(paper), ver["final_error_m"], ver["time_to_1cm_s"])
    assert ver["p_converged"] and ver["est_inside_bound"] and ver["theta1_converged"]
    assert late(res) < 0.5 * late(paper)


@pytest.mark.parametrize("value", ["[-0.1, 0.4, 0.8]", "[[0.1, 1.0, 0], [1.0, 0.1, 0], [0, 0, 0.8]]"])
def test_bad_drag_same_named_error_in_every_command(tmp_path, capsys, drag_dir, value):
    """A D that is not positive semi-definite: ERR_DRAG, exit status 2, file and key named, in
    every front-end that takes a config (eval both backends, with and without --generated, sim,
    gains, bench, soak, export, generate), and the C init of a drag build names the same."""
    from vtolgen import validation
    from vtolgen.cli import main
    from vtolgen.derive import config as config_mod
    from vtolgen.paths import DEFAULT_CONFIG
    from vtolgen.verify.bindings.runtime import Runtime, RuntimeInitError
    path = tmp_path / "bad.toml"
    path.write_text(_toml(DEFAULT_CONFIG, f"drag = {value}"))
    cfg = config_mod.load(path)
    with pytest.raises(RuntimeInitError) as e:
        Runtime(cfg, "double", generated=drag_dir)
    assert e.value.status == "ERR_DRAG"
    cmds = [["eval", "--config", str(path), "--backend", "c", "--generated", str(drag_dir)],
            ["eval", "--config", str(path), "--backend", "c"],
            ["eval", "--config", str(path), "--backend", "casadi"],
            ["sim", "hover-wind", "--config", str(path), "--duration", "0.02", "--no-progress",
             "--generated", str(drag_dir)],
            ["gains", "--config", str(path)],
            ["bench", "--config", str(path), "--quick"],
            ["soak", "short", "--config", str(path)],
            ["export", "--config", str(path), "--out", str(tmp_path / "export.h")],
            ["generate", "--config", str(path), "--out", str(tmp_path / "gen")]]
    for argv in cmds:
        rc = main(argv)
        err = capsys.readouterr().err
        assert rc == 2 and ": ERR_DRAG: " in err and f"{path}: vehicle.drag" in err, (argv, err)
        assert "Traceback" not in err
    assert not (tmp_path / "export.h").exists() and not (tmp_path / "gen").exists()
    with pytest.raises(validation.ValidationError, match="ERR_DRAG"):
        validation.check_config(cfg, "float")


def test_drag_build_meets_the_c_bar(drag_dir, tmp_path):
    """The drag build and the runtime compiled against it (VTOLGEN_EXTENSION_DRAG on):
    strict warnings as errors with gcc and clang in double and float, and the Cortex-M4F float
    objects reference no double-precision helper or libm function."""
    import shutil
    import subprocess
    from vtolgen.paths import RUNTIME
    from vtolgen.verify.bindings.cflags import M4F, STRICT
    double_libm = {"sqrt", "fabs", "pow", "sin", "cos", "copysign"}
    srcs = sorted(drag_dir.glob("*.c")) + [RUNTIME / "vtolgen_runtime.c"]

    def objects(cc, flags):
        out = []
        for src in srcs:
            obj = tmp_path / f"{cc}-{len(flags)}-{src.stem}.o"
            res = subprocess.run([cc, *STRICT, "-O2", *flags, f"-I{drag_dir}", f"-I{RUNTIME}",
                                  "-c", str(src), "-o", str(obj)], capture_output=True, text=True)
            assert res.returncode == 0, f"{cc} {flags} {src.name}:\n{res.stderr}"
            out.append(obj)
        return out
    for cc in ("gcc", "clang"):
        assert shutil.which(cc), cc
        objects(cc, [])
        objects(cc, ["-DVTOLGEN_FLOAT"])
    objs = objects("arm-none-eabi-gcc", M4F + ["-DVTOLGEN_FLOAT"])
    nm = subprocess.run(["arm-none-eabi-nm", "-u", *map(str, objs)], capture_output=True,
                        text=True, check=True).stdout.split()
    bad = sorted(s for s in nm if s.startswith("__aeabi_d") or s in double_libm)
    assert not bad, bad
    # the check can fail: the double build of the same sources does pull them in
    dnm = subprocess.run(["arm-none-eabi-nm", "-u", *map(str, objects("arm-none-eabi-gcc", M4F))],
                         capture_output=True, text=True, check=True).stdout.split()
    assert any(s.startswith("__aeabi_d") or s in double_libm for s in dnm)
