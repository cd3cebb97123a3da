"""The emitter's rewrites of the SX graph (derive/codegen.py): shared reciprocals (with the
halved reciprocal of b + b), shared factors of sums multiplied once, independent reciprocals
paired into one division (an option no generated function uses), nested
if_else_zero collapsed, inputs read again far from their last read; the emission order. Each is checked by
evaluating the emitted node list in Python (IEEE double, the C semantics of each template)
against CasADi's own evaluation of the Function, on both sides of every branch, and by the
counts of divisions and if_else_zero nodes the rewrites promise."""
import math

import casadi as ca
import numpy as np

from vtolgen.derive.codegen import GeneratedFunction, field_accessor
from vtolgen.derive.layout import Field, Layout
from vtolgen.derive.generate import build_functions

_EVAL = {
    ca.OP_ADD: lambda a, b: a + b, ca.OP_SUB: lambda a, b: a - b, ca.OP_MUL: lambda a, b: a * b,
    ca.OP_DIV: lambda a, b: a / b, ca.OP_LT: lambda a, b: float(a < b),
    ca.OP_LE: lambda a, b: float(a <= b), ca.OP_EQ: lambda a, b: float(a == b),
    ca.OP_NE: lambda a, b: float(a != b), ca.OP_FMAX: lambda a, b: a if a > b else b,
    ca.OP_FMIN: lambda a, b: a if a < b else b,
    ca.OP_IF_ELSE_ZERO: lambda a, b: b if a != 0.0 else 0.0,
    ca.OP_NEG: lambda a: -a, ca.OP_SQ: lambda a: a * a, ca.OP_TWICE: lambda a: a + a,
    ca.OP_INV: lambda a: 1.0 / a, ca.OP_NOT: lambda a: float(a == 0.0),
    ca.OP_SQRT: math.sqrt, ca.OP_FABS: abs, ca.OP_SIN: math.sin, ca.OP_COS: math.cos,
}


def run_nodes(fn, flat_inputs):
    """Evaluate fn's emitted nodes in the order the C code runs them (fn.schedule)."""
    accessors = {}
    for (arg, lay, _), values in zip(fn.inputs, flat_inputs):
        for k in range(lay.size):
            accessors[field_accessor(lay, arg, k)] = float(values[k])
    val = {}
    for n in fn.schedule(fn.nodes, fn.outputs):
        kind, payload, args = fn.nodes[n]
        if kind == "in":
            val[n] = accessors[payload]
        elif kind == "const":
            val[n] = float(payload.replace("VTOLGEN_R(", "").replace(")", "").replace("(", ""))
        else:
            val[n] = _EVAL[payload](*(val[a] for a in args))
    return np.array([val[n] for _, n in fn.outputs])


def small_function(expr_of, paired=False, factored=True, float_only_of=None):
    u = ca.SX.sym("u", 3)
    lay_in = Layout("small_in", [Field("u", (3,), "")], "")
    out = ca.densify(ca.SX(expr_of(u)))
    lay_out = Layout("small_out", [Field("y", (out.shape[0],), "")], "")
    return GeneratedFunction("small", "", [("in", lay_in, u)], ("out", lay_out), out, paired=paired,
                             factored=factored,
                             float_only=None if float_only_of is None else float_only_of(u))


def ops_of(fn, *ops):
    return sum(1 for kind, op, _ in fn.nodes if kind == "op" and op in ops)


def test_derivative_of_a_square_root_shares_its_reciprocal():
    # z(u) = u / sqrt(1 + u^T u) and its derivative along u: d sqrt(s) = ds / (2 sqrt(s))
    def expr(u):
        r = 1 / ca.sqrt(1 + ca.dot(u, u))
        z = u * r
        return ca.vertcat(z, ca.jtimes(z, u, ca.DM([0.3, -1.2, 2.0])))
    fn = small_function(expr)
    assert ops_of(fn, ca.OP_DIV, ca.OP_INV) == 1
    rng = np.random.default_rng(3)
    for _ in range(200):
        x = rng.normal(size=3) * 10.0 ** rng.uniform(-3, 3)
        want = np.asarray(fn.fn(x)).ravel()
        got = run_nodes(fn, [x])
        # a/b -> a * (1/b) is one rounding more: a few ulps, norm-wise
        assert np.max(np.abs(got - want)) <= 8e-16 * np.max(np.abs(want)), (got, want)


def test_independent_reciprocals_share_one_division():
    # 1/(1 + u0^2) and 1/(2 + u1^2) are independent: one division; 1/(3 + u2^2 r1) depends
    # on the first, so it may pair only with the second (each reciprocal used twice: 1/x)
    def expr(u):
        r1 = 1 / (1 + u[0] * u[0])
        r2 = 1 / (2 + u[1] * u[1])
        r3 = 1 / (3 + u[2] * u[2] * r1)
        return ca.vertcat(u[2] * r1, u[0] * r2, u[1] * r2, r3 * r1, u[0] * r3)
    assert ops_of(small_function(expr), ca.OP_DIV, ca.OP_INV) == 3
    fn = small_function(expr, paired=True)
    assert ops_of(fn, ca.OP_DIV, ca.OP_INV) == 2
    rng = np.random.default_rng(6)
    for _ in range(200):
        x = rng.normal(size=3) * 10.0 ** rng.uniform(-2, 2)
        want = np.asarray(fn.fn(x)).ravel()
        got = run_nodes(fn, [x])
        # two roundings more per paired reciprocal
        assert np.all(np.abs(got - want) <= 8e-16 * np.abs(want)), (got, want)


def test_nested_if_else_zero_of_one_condition_collapses():
    # the pattern of eta1 (25): max(d, 0)^(n+1), then a forward and a reverse sweep
    def expr(u):
        a = u[0] - u[1]
        m = ca.if_else(a > 0, a, 0)
        y = m * m * u[2]
        dy = ca.jtimes(y, u, ca.DM([1.0, 0.5, -2.0]))
        return ca.vertcat(y, dy, ca.jtimes(dy, u, ca.DM([0.3]), True))
    fn = small_function(expr)
    raw = sum(1 for k in range(fn.fn.n_instructions())
              if fn.fn.instruction_id(k) == ca.OP_IF_ELSE_ZERO)
    assert ops_of(fn, ca.OP_IF_ELSE_ZERO) < raw
    # no if_else_zero left nested in one of its own condition
    for kind, op, args in fn.nodes:
        if kind == "op" and op == ca.OP_IF_ELSE_ZERO:
            inner = fn.nodes[args[1]]
            assert not (inner[1] == ca.OP_IF_ELSE_ZERO and inner[2][0] == args[0])
    rng = np.random.default_rng(4)
    for k in range(400):
        x = rng.normal(size=3) * 3   # both signs of u_0 - u_1
        want = np.asarray(fn.fn(x)).ravel()
        got = run_nodes(fn, [x])
        np.testing.assert_array_equal(got, want)   # the rewrite is exact


def _factor_cases(u):
    p = u[1] * (u[0] + u[2])
    return ca.vertcat(u[0] * u[1] + u[0] * u[2] - u[0] * (u[1] * u[2]),  # u0 (u1 + u2 - u1 u2)
                      p + p * u[2],      # p is used again (y2): no product term to share
                      p,
                      -(u[2] * (u[0] + u[1])) - u[2] * (u[0] - u[1]))   # -(u2 (u0 + u1 + u0 - u1))


def test_shared_factors_of_a_sum_are_multiplied_once():
    """factor_sums: x a + x b - x c -> x (a + b - c), also when every term is subtracted; a
    product that is used elsewhere is left whole. Three multiplications fewer here, no more
    additions, and the same numbers as CasADi to rounding."""
    fac, plain = small_function(_factor_cases), small_function(_factor_cases, factored=False)
    adds = (ca.OP_ADD, ca.OP_SUB, ca.OP_NEG)
    assert ops_of(fac, ca.OP_MUL) == ops_of(plain, ca.OP_MUL) - 3
    assert ops_of(fac, *adds) <= ops_of(plain, *adds)
    rng = np.random.default_rng(11)
    for _ in range(200):
        x = rng.normal(size=3) * 10.0 ** rng.uniform(-3, 3)
        want = np.asarray(fac.fn(x)).ravel()
        np.testing.assert_allclose(run_nodes(fac, [x]), want, rtol=1e-13, atol=1e-300)
        assert np.array_equal(run_nodes(plain, [x]), want)   # unfactored: CasADi's own order


def test_a_kept_subexpression_is_not_factored():
    """The sums a float-only term depends on keep their order of operations (a compensated
    form's rounding errors are exact only in that order); the sums around it are factored."""
    term = lambda u: u[0] * u[1] + u[0] * u[2]
    expr = lambda u: ca.vertcat(term(u) + u[2] * u[1], u[2] * u[0] + u[2] * u[1])
    kept = small_function(expr, float_only_of=term)
    free = small_function(expr)
    assert ops_of(free, ca.OP_MUL) == ops_of(kept, ca.OP_MUL) - 1
    k = kept.float_only_node
    assert kept.nodes[k][1] == ca.OP_ADD
    assert all(kept.nodes[a][1] == ca.OP_MUL for a in kept.nodes[k][2])


def test_the_controller_nodes_evaluate_to_casadi():
    """The whole emitted controller (all rewrites), evaluated in Python, against CasADi's
    evaluation of the chain, at random states half of them with the projection active."""
    from vtolgen.verify.bindings.backends import CasadiBackend
    from vtolgen.verify.bindings.random_cases import random_cases
    from vtolgen.derive.config import load
    from vtolgen.paths import ROOT
    cfg = load(ROOT / "configs" / "default.toml")
    fn = build_functions(cfg.n)[1]
    par = np.asarray(CasadiBackend(cfg).par).ravel()
    worst = 0.0
    for x, e, r in random_cases(cfg, 40, seed=5):
        want = np.asarray(fn.fn(x, e, r, par)).ravel()
        got = run_nodes(fn, [x, e, r, par])
        worst = max(worst, float(np.max(np.abs(got - want)) / np.max(np.abs(want))))
    assert worst <= 1e-13, worst
    # the divisions left: one per distinct divisor, none by b + b of a divisor b, fewer than
    # CasADi's algorithm has
    divisors = [args[-1] for kind, op, args in fn.nodes if kind == "op" and op in (ca.OP_DIV, ca.OP_INV)]
    assert len(divisors) == len(set(divisors))
    for d in divisors:
        kind, op, args = fn.nodes[d]
        assert not (op == ca.OP_TWICE and args[0] in divisors)
    raw = sum(1 for k in range(fn.fn.n_instructions()) if fn.fn.instruction_id(k) in (ca.OP_DIV, ca.OP_INV))
    assert len(divisors) < raw, (len(divisors), raw)


def test_inputs_are_read_again_only_far_from_their_last_read():
    """generated/vtolgen_controller.c: every input is read once plainly, right before its first
    use; a second read (VTOLGEN_RELOAD) only more than RELOAD_DISTANCE operations after the
    last read of the same input."""
    import re
    from vtolgen.paths import GENERATED
    text = (GENERATED / "vtolgen_controller.c").read_text()
    read = re.compile(r"^  const vtolgen_real t\d+ = (VTOLGEN_RELOAD\()?((?:x|est|ref|par)->[\w\[\]]+)\)?;$")
    last, ops, reloads = {}, 0, 0
    for line in text.splitlines():
        m = read.match(line)
        if m:
            acc = m.group(2)
            if m.group(1):
                assert acc in last, f"{acc} read again before its first read"
                assert ops - last[acc] > GeneratedFunction.RELOAD_DISTANCE, line
                reloads += 1
            else:
                assert acc not in last, f"{acc} read plainly twice"
            last[acc] = ops
        elif line.startswith(("  const vtolgen_real t", "  const int t")):
            ops += 1
    assert reloads > 0 and len(last) > 100


def _live_values(nodes, order):
    """Computed values alive after each emitted node (defined, a consumer still to come)."""
    last = {}
    for i, n in enumerate(order):
        for a in nodes[n][2]:
            last[a] = i
    alive, profile = 0, []
    for i, n in enumerate(order):
        if nodes[n][0] == "op" and n in last:
            alive += 1
        alive -= sum(1 for a in dict.fromkeys(nodes[n][2]) if nodes[a][0] == "op" and last[a] == i)
        profile.append(alive)
    return profile


def test_the_free_first_pass_keeps_fewer_values_alive_than_depth_first():
    """The schedule (depth-first, then free_first) is an order of every node in which each
    node follows its operands, and for every generated function it keeps at most as many
    values alive at once as the depth-first order, and fewer summed over the function (the
    pressure that turns into spills)."""
    for fn in build_functions(1):
        base = GeneratedFunction.depth_first_order(fn.nodes, fn.outputs)
        order = fn.schedule(fn.nodes, fn.outputs)
        assert sorted(order) == sorted(base) and len(set(order)) == len(order)
        at = {n: i for i, n in enumerate(order)}
        assert all(at[a] < at[n] for n in order for a in fn.nodes[n][2]), fn.name
        before, after = _live_values(fn.nodes, base), _live_values(fn.nodes, order)
        assert max(after) <= max(before), (fn.name, max(after), max(before))
        assert sum(after) < sum(before), (fn.name, sum(after), sum(before))


def test_conditions_used_only_as_conditions_are_emitted_as_int(tmp_path):
    """A comparison (and not, and, or of comparisons) used only as the condition of a select is
    an `int` in the C; one used in arithmetic, or stored as an output, stays a real. The C,
    built with the strict flags in both precisions, gives CasADi's numbers on both sides of
    every condition."""
    import ctypes
    from vtolgen.derive.codegen import struct_decl
    from vtolgen.paths import GENERATED
    from vtolgen.verify.bindings import cbuild

    def expr(u):
        lt = u[0] < u[1]
        both = ca.logic_and(lt, u[2] > 0)
        return ca.vertcat(ca.if_else(lt, u[0] * u[2], u[1]),              # lt: int
                          ca.if_else(ca.logic_not(both), u[2] - u[0], 2 * u[1]),   # both, not: int
                          (u[1] <= u[2]) * u[0],                           # arithmetic: real
                          u[0] != u[2])                                    # an output: real
    fn = small_function(expr)
    is_int = GeneratedFunction.conditions_as_int(fn.nodes, fn.outputs)
    kinds = {fn.nodes[n][1] for n in is_int}
    assert ca.OP_LT in kinds and ca.OP_NOT in kinds, kinds
    outs = {n for _, n in fn.outputs}
    for n, (kind, op, args) in enumerate(fn.nodes):
        used_in_arithmetic = any(n in a[2] and a[1] != ca.OP_IF_ELSE_ZERO and a[1] not in
                                 (ca.OP_AND, ca.OP_OR, ca.OP_NOT) for a in fn.nodes)
        if n in outs or used_in_arithmetic:
            assert n not in is_int, (n, fn.nodes[n])
    text = fn.body()
    assert text.count("  const int t") == len(is_int) > 0
    src = tmp_path / "small.c"
    src.write_text("\n".join(['#include "vtolgen_real.h"', struct_decl(fn.inputs[0][1]),
                              struct_decl(fn.output[1]), text]))
    rng = np.random.default_rng(8)
    xs = [rng.normal(size=3) for _ in range(200)]
    for precision, dtype, tol in (("double", np.float64, 0.0), ("float", np.float32, 1e-6)):
        lib = ctypes.CDLL(str(cbuild.shared_library([src], precision, include=[GENERATED],
                                                   tag="test-conditions")))
        for x in xs:
            xi = np.asarray(x, dtype=dtype)
            y = np.zeros(4, dtype=dtype)
            lib.small(xi.ctypes.data_as(ctypes.c_void_p), y.ctypes.data_as(ctypes.c_void_p))
            want = np.asarray(fn.fn(xi.astype(np.float64))).ravel()
            np.testing.assert_allclose(y, want, rtol=tol, atol=tol * 10)
