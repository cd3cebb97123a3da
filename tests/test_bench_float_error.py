"""The replay of the generated controller (verify/bench/float_error.py), which the bench's
reading of its float target rests on: it is the C, bit for bit, in float and in double, and
its mixed-precision and single-rounding runs do what they say."""
import numpy as np
import pytest

from vtolgen.derive import config as config_mod
from vtolgen.derive.generate import build_functions
from vtolgen.paths import CONFIGS, DEFAULT_CONFIG
from vtolgen.verify.bench import float_error as fe
from vtolgen.verify.bench.accuracy import _rounded, step_library
from vtolgen.verify.bindings.random_cases import random_cases


@pytest.fixture(scope="module")
def replay():
    return fe.Replay(build_functions(1)[1])


def _libs(cfg):
    f = step_library(cfg, "generated", "float").params(cfg)
    d = step_library(cfg, "generated", "double").params(cfg, config_in_float=True)
    return f, d


@pytest.mark.parametrize("preset", [DEFAULT_CONFIG, CONFIGS / "crazyflie.toml"], ids=lambda p: p.stem)
def test_replay_is_the_c_bit_for_bit(replay, preset):
    cfg = config_mod.load(preset)
    f, d = _libs(cfg)
    cases = [_rounded(c) for c in random_cases(cfg, 300, seed=17)]
    for lib, precision in ((f, "float"), (d, "double")):
        y = replay.run(fe.stack_cases(cases, lib.par), precision)
        c = np.stack([lib.step(*x) for x in cases], axis=1)
        assert np.array_equal(y, c), (precision, int(np.sum(y != c)))


def test_every_operation_carried_in_double_is_the_double_replay(replay):
    """The float replay with all of its operations kept in double reads the float constants
    and computes in double: the double replay at those constants (the pair delta1_sq as hi + lo)."""
    cfg = config_mod.load(DEFAULT_CONFIG)
    f, _ = _libs(cfg)
    cases = [_rounded(c) for c in random_cases(cfg, 100, seed=3)]
    layout = replay.fn.inputs[3][1]
    y = replay.run(fe.stack_cases(cases, f.par), "float", double_nodes=set(replay.ops.tolist()))
    ref = replay.run(fe.stack_cases(cases, fe.as_double_build_sees(f.par, layout)), "double")
    assert np.max(np.abs(y - ref) / np.maximum(1.0, np.abs(ref))) <= 1e-12
    # and the float replay proper is not: the comparison can fail
    yf = replay.run(fe.stack_cases(cases, f.par), "float")
    assert np.max(np.abs(yf - ref) / np.maximum(1.0, np.abs(ref))) > 1e-9


def test_one_rounding_per_column(replay):
    """contributions: column j rounds operation j only; an operation whose value is a float
    already (x - x = 0, a product of small integers...) contributes 0, and the largest
    contribution is below the whole float error's size bound (1e-5) but not 0."""
    cfg = config_mod.load(DEFAULT_CONFIG)
    f, _ = _libs(cfg)
    case = _rounded(random_cases(cfg, 1, seed=8)[0])
    pfd = fe.as_double_build_sees(f.par, replay.fn.inputs[3][1])
    con = fe.contributions(replay, case, pfd, "torque")
    assert con.shape == replay.ops.shape and np.all(con >= 0)
    assert 0 < con.max() < 1e-5
    # rounding the operation that contributes most, alone, gives that contribution
    j = int(np.argmax(con))
    one = fe.stack_cases([case], pfd)
    ref = replay.run(one, "double")
    y = replay.run(one, "double", round_nodes=np.array([replay.ops[j]]))
    assert fe.errors(y, ref)[fe.NAMES.index("torque"), 0] == con[j]


def test_preset_sources_reach_their_target_or_say_so(replay):
    cfg = config_mod.load(DEFAULT_CONFIG)
    states = random_cases(cfg, 60, seed=2012)
    r = fe.preset_sources(replay, (1, True, False), cfg, states, 2e-6)
    assert r["replay_bitwise"]
    path = r["carried"]
    assert path[0][0] == 0 and all(a[0] < b[0] for a, b in zip(path, path[1:]))
    assert path[-1][1] <= 2e-6 or path[-1][0] >= 800
    assert r["roundings"] and all(x["what"] for x in r["roundings"])
    assert 0 <= r["constants"] < 1e-5 and 0 < r["arithmetic"] < 1e-5
