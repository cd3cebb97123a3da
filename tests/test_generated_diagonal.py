"""The diagonal generation (`vtolgen generate --diagonal`): the step for diagonal I_b, Gamma_v,
K_q, K_w, their off-diagonal entries structural zeros. On a diagonal config it computes what the
general step computes, with fewer operations; every front-end refuses a config with an
off-diagonal entry for it: the C runtime (init and set_params), the Python check of the
generated code, and `vtolgen generate --diagonal` itself."""
import json

import numpy as np
import pytest

from vtolgen import validation
from vtolgen.cli import main
from vtolgen.derive import chain, generate
from vtolgen.paths import GENERATED
from vtolgen.verify.bindings import backends
from vtolgen.verify.bindings.random_cases import random_cases
from vtolgen.verify.bindings.runtime import Runtime

K_Q_FULL = [[30.0, 0.5, 0.0], [0.5, 30.0, 0.0], [0.0, 0.0, 2.6]]


@pytest.fixture(scope="module")
def diag_dir(tmp_path_factory, cfg):
    d = tmp_path_factory.mktemp("diag_gen")
    generate.write(d, cfg.n, diagonal=True)
    return d


def test_fewer_operations_and_the_macro(diag_dir):
    full = json.loads((GENERATED / "manifest.json").read_text())
    diag = json.loads((diag_dir / "manifest.json").read_text())
    ops_full = {f["name"]: f["ops"]["total"] for f in full["functions"]}
    ops_diag = {f["name"]: f["ops"]["total"] for f in diag["functions"]}
    assert ops_diag["vtolgen_controller"] < 0.95 * ops_full["vtolgen_controller"]
    assert ops_diag["vtolgen_derive"] == ops_full["vtolgen_derive"]   # the derivation is the same
    assert diag["diagonal_matrices"] == list(generate.DIAGONAL_CONFIG)
    assert full["diagonal_matrices"] == []
    assert "#define VTOLGEN_DIAGONAL_MATRICES 1" in (diag_dir / "vtolgen_generated.h").read_text()
    assert "VTOLGEN_DIAGONAL_MATRICES" not in (GENERATED / "vtolgen_generated.h").read_text()


def test_equals_the_general_step_on_a_diagonal_config(cfg, diag_dir):
    """Double: every output (the step and the split (65)) of the diagonal build against the
    general build's, 300 states, half with the projection active, on the default config (its
    four matrices are diagonal); float: within the float bar of the general build."""
    states = random_cases(cfg, 300, seed=5, active_share=0.5, heading=True)
    for precision, tol in (("double", 1e-13), ("float", 1e-5)):
        d = backends.make_backend(cfg, "c", precision, generated=diag_dir)
        g = backends.make_backend(cfg, "c", "double")
        worst = 0.0
        for x, est, ref in states:
            want = g.evaluate(x, est, ref)
            errs = backends.fieldwise_rel_err(d.evaluate(x, est, ref), want, chain.OUTPUTS)
            worst = max(worst, max(errs.values()))
        assert worst <= tol, (precision, worst)


def test_the_runtime_refuses_an_off_diagonal_entry(cfg, diag_dir):
    """init refuses K_q with an off-diagonal entry (ERR_K_Q) where the general build runs it;
    set_params refuses it in flight and keeps the parameters in force; the same for I_b,
    Gamma_v, K_w with their statuses."""
    import ctypes
    from vtolgen.verify.bindings.runtime import rt_params_size, rt_params_vector
    full = cfg.replace(K_q=K_Q_FULL)
    for precision in ("double", "float"):
        rt = Runtime(cfg, precision, generated=diag_dir)   # the Python check passes it
        # vtolgen_rt_init of the C itself, past the Python check (which refuses it first)
        obj = ctypes.create_string_buffer(rt.lib.vtolgen_rt_sizeof())
        prm = rt._c(rt_params_vector(full, 0.1), rt_params_size(full))
        assert rt.status_name(rt.lib.vtolgen_rt_init(obj, prm)) == "ERR_K_Q"
        prm = rt._c(rt_params_vector(cfg, 0.1), rt_params_size(cfg))
        assert rt.status_name(rt.lib.vtolgen_rt_init(obj, prm)) == "OK"
        Runtime(full, precision)   # the general build runs it
    a, b = Runtime(cfg, "double", generated=diag_dir), Runtime(cfg, "double", generated=diag_dir)
    (x, _, ref), (x2, _, ref2) = random_cases(cfg, 2, seed=3)
    assert a.step(x, ref, 0.002)[0] == b.step(x, ref, 0.002)[0] == "OK"
    assert a.set_params(full) == "ERR_K_Q"
    for name, status in (("inertia", "ERR_INERTIA"), ("Gamma_v", "ERR_GAMMA_V"), ("K_w", "ERR_K_W")):
        A = np.array(cfg.values[name], dtype=float)
        A[0, 1] = A[1, 0] = 1e-3 * A[0, 0]
        assert a.set_params(cfg.replace(**{name: A.tolist()})) == status
    sa, sb = a.step(x2, ref2, 0.002), b.step(x2, ref2, 0.002)
    assert sa[0] == sb[0] == "OK" and np.array_equal(sa[1], sb[1])


def test_the_python_front_ends_refuse_it(cfg, diag_dir, tmp_path, capsys):
    full = cfg.replace(K_q=K_Q_FULL)
    with pytest.raises(validation.GenerationMismatch, match=r"gains\.K_q\[0\]\[1\] = 0\.5.*--diagonal"):
        validation.check_generated(full, diag_dir)
    assert validation.check_generated(cfg, diag_dir)["diagonal_matrices"]
    with pytest.raises(validation.GenerationMismatch, match="diagonal"):
        backends.make_backend(full, "c", "double", generated=diag_dir)
    # `vtolgen generate --diagonal` of a config that is not diagonal: exit 2, the entry named,
    # nothing written
    text = open(cfg.path).read().replace("K_q = [[", "K_q = [[1.0, 0.25, 0.0], [0.25, 1.0, 0.0], [0.0, 0.0, 1.0]]\n#[[", 1)
    path = tmp_path / "full.toml"
    path.write_text(text)
    out = tmp_path / "gen"
    assert main(["generate", "--config", str(path), "--diagonal", "--out", str(out)]) == 2
    err = capsys.readouterr().err
    assert "ERR_K_Q" in err and "gains.K_q" in err and "K_q[0][1] = 0.25" in err, err
    assert not out.exists()
    # and never into the committed generated/
    assert main(["generate", "--diagonal"]) == 2
    assert "--out DIR" in capsys.readouterr().err
