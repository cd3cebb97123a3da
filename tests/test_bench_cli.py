"""`vtolgen bench --quick` runs end to end and every correctness check inside it holds (the
benchmarked binaries compute what the generated code computes, on the host and on the
Cortex-M4F). No timing or instruction count is asserted: they are measurements, reported."""
import json
import math
import subprocess
import sys

import pytest

from vtolgen.paths import ROOT
from vtolgen.verify.bench.impls import IMPLS

PEERS_AND_GENERATED = {k for k in IMPLS if k != "null"}   # SymForce's when the extra is there


@pytest.fixture(scope="module")
def quick(tmp_path_factory):
    out = tmp_path_factory.mktemp("bench") / "bench.json"
    res = subprocess.run([sys.executable, "-m", "vtolgen.cli", "bench", "--quick", "--json", str(out)],
                         capture_output=True, text=True, cwd=ROOT, timeout=300)
    assert res.returncode == 0, res.stderr[-3000:]
    return json.loads(out.read_text()), res.stdout


def test_prints_the_tables(quick):
    _, stdout = quick
    for head in ("| implementation |", "| Python implementation |", "| target |"):
        assert head in stdout


def test_every_binary_computes_the_controller(quick):
    res, _ = quick
    dump = res["host_dump_vs_generated_worst"]
    assert {k.split("/")[0] for k in dump} == PEERS_AND_GENERATED
    for key, err in dump.items():
        # double: independent formulations agree to ~1e-14; float against the generated float
        # (a different float evaluation order rounds differently): the float bar 1e-5
        assert err <= (1e-10 if key.endswith("double") else 1e-5), (key, err)


def test_cortex_m4f_build_matches_the_host_float_build(quick):
    res, _ = quick
    for key, m in res["arm"].items():
        if key.startswith("null"):
            continue
        # the same C, IEEE single precision, no contraction (-std=c99 implies
        # -ffp-contract=off): a difference of more than a few ulps would be a build problem
        assert m["vs_host_float_worst"] <= 1e-6, (key, m["vs_host_float_worst"])
        assert m["instructions_per_step"] > 0 and m["stack_bytes"] > 0 and m["text_total"] > 0


def test_accuracy_and_agreement(quick):
    res, _ = quick
    acc = res["accuracy"]
    for impl in PEERS_AND_GENERATED:
        assert acc[impl]["double_vs_generated_worst"] <= 1e-10, (impl, acc[impl])
        assert math.isfinite(acc[impl]["float_worst"])


def test_targets_are_all_reported(quick):
    res, _ = quick
    names = [t["target"] for t in res["targets"]]
    for part in ("cycle lower bound <= 3000 per controller step",
                 "cycle lower bound <= 4000 per runtime step",
                 "than every peer with runtime gains", "every preset of configs/",
                 "heading extension: <= 3704 x86", "heading extension: <= 3209 Thumb"):
        assert any(part in n for n in names), (part, names)
    assert any("SymForce agrees" in n for n in names) == ("symforce_runtime" in IMPLS)
    assert not any("from Python" in n for n in names)   # the retired 500x target
    for t in res["targets"]:
        assert isinstance(t["met"], bool) and math.isfinite(t["value"]), t


def test_a_target_not_met_says_why_from_this_run(quick):
    res, _ = quick
    for t in res["targets"]:
        if t["met"]:
            assert "reason" not in t, t
        else:   # the reason quotes numbers this run measured (variants, float sources)
            assert t["reason"] and "measured" in t["reason"] and "would be needed" in t["reason"], t


def test_variants_are_the_same_controller(quick):
    res, _ = quick
    var = res["variants"]
    assert set(var) == {"paper_chain", "diagonal", "headings"}   # the default config is diagonal
    for name, v in var.items():
        assert v["vs_generated"] <= 1e-12 and v["thumb"] > 0 and v["x86"] > 0, (name, v)
    # the paper's chain has no sin/cos; at psi != 0 libm does more than at psi = 0
    assert var["paper_chain"]["lib_calls"] == {}
    assert var["headings"]["lib_instructions"] > res["arm"]["generated/controller"]["dynamic"]["lib_instructions"]


def test_float_sources_replay_the_float_build(quick):
    res, _ = quick
    src = res["float_sources"]
    assert set(src) == set(res["accuracy_presets"])
    for name, v in src.items():
        assert v["replay_bitwise"], name
        # the preset's worst float error is the one preset_accuracy measured on the same states
        assert v["float_worst"] == res["accuracy_presets"][name]["float_worst"], name
        assert v["carried"][0][0] == 0 and v["carried"][0][1] == v["float_worst"], name


def test_accuracy_per_preset(quick):
    res, _ = quick
    presets = res["accuracy_presets"]
    assert "default" in presets
    for name, a in presets.items():
        assert "float_worst" in a or "error" in a, (name, a)


def test_numpy_transcription_was_measured(quick):
    res, _ = quick
    py = res["python_ns"]
    assert "paper_numpy_error" not in py, py.get("paper_numpy_error")
    assert py["paper_numpy_vs_generated_worst"] <= 1e-10
    assert py["casadi_function"]["median"] > 0


def test_runtime_cases_are_the_steady_step():
    """The runtime harnesses' states (steady_runtime_cases) are the bench cases with some
    quaternions negated (the same attitudes), and the runtime object stepping through them in
    turn never flips its hemisphere memory, where the cases as drawn do flip it (a flip step
    evaluates the controller twice: not the steady step the runtime row measures)."""
    import numpy as np
    from vtolgen.derive import chain, config as config_mod
    from vtolgen.paths import DEFAULT_CONFIG
    from vtolgen.verify.bench import impls
    from vtolgen.verify.bindings.runtime import Runtime

    cfg = config_mod.load(str(DEFAULT_CONFIG))
    cases = impls.bench_cases(cfg, impls.FULL)
    steps = 3 * len(cases)
    steady = impls.steady_runtime_cases(cfg, cases, steps)
    q = np.arange(chain.STATE.offsets["q"], chain.STATE.offsets["q"] + 4)
    others = np.setdiff1d(np.arange(chain.STATE.size), q)
    negated = 0
    for (x, est, ref), (y, est2, ref2) in zip(cases, steady):
        assert est2 is est and ref2 is ref
        assert np.array_equal(y[others], x[others])
        assert np.array_equal(y[q], x[q]) or np.array_equal(y[q], -np.asarray(x)[q])
        negated += not np.array_equal(y[q], x[q])
    assert negated > 0

    def flips(seq, precision):
        rt = Runtime(cfg, precision, dt_max=impls.BENCH_DT_MAX)
        h, n = rt.hemisphere, 0
        for k in range(steps):
            x, _, ref = seq[k % len(seq)]
            assert rt.step(x, ref, impls.BENCH_HARNESS_DT)[0] == "OK"
            n += rt.hemisphere != h
            h = rt.hemisphere
        return n

    for precision in ("double", "float"):
        assert flips(steady, precision) == 0
    assert flips(cases, "double") > 0


def test_a_relative_generated_folder_is_taken_from_the_current_folder(monkeypatch, tmp_path):
    """`vtolgen bench --generated DIR` with a relative DIR: the builds run in other folders, so
    the bench holds it as an absolute path (it failed to find the sources before)."""
    from vtolgen.verify.bench import impls
    before = impls.generated_dir()
    monkeypatch.chdir(tmp_path)
    try:
        impls.use_generated("gen")
        assert impls.generated_dir() == (tmp_path / "gen").resolve()
    finally:
        impls.use_generated(before)
