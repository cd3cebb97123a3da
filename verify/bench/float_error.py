"""Where the float build's error comes from: the bench's measured reading of its float target.

- Replay: the operations of a generated function exactly as the C is written from them
  (GeneratedFunction.nodes, in emission order, after the emitter's rewrites), evaluated one by
  one on numpy arrays (one column per state). In float32 it gives the float C build's outputs
  bit for bit, in float64 the double build's (the float-only correction read as 0, as
  VTOLGEN_FLOAT_ONLY does there): tests/test_bench_float_error.py checks both against the C,
  and preset_sources on every state it reads.
- the constants' part: the double replay given the derived constants the float build stores
  (vtolgen_derive in float; a constant stored as a float pair counts as its sum,
  as_double_build_sees): the error left when every operation is exact and only the constants
  are float; constants_attribution names the constants that cause it.
- contributions: at one state, the double replay with the result of one operation rounded to
  float, for every operation at once (one column each): the error each rounding causes alone
  (to first order the float error is their signed sum); describe names an operation by the
  chain signal it computes (or feeds).
- carry_until: the float replay with the operations that contribute most at its worst states
  computed in double, more at a time, until every state is within the target: how far
  extended precision on that many operations would go.
preset_sources puts these together for one config, presets_sources for every preset of
configs/; the bench reports them (docs/performance.md, "where the float error comes from").
"""
import functools
import re

import casadi as ca
import numpy as np

from vtolgen.derive import chain
from vtolgen.derive.codegen import field_accessor

from vtolgen.verify.bindings.backends import fieldwise_rel_err
from vtolgen.verify.bench.accuracy import _rounded, step_library
from vtolgen.verify.bench.impls import OUT

_LITERAL = re.compile(r"^(\(-)?VTOLGEN_R\(([^)]+)\)\)?$")

_BINARY = {
    ca.OP_ADD: np.add, ca.OP_SUB: np.subtract, ca.OP_MUL: np.multiply, ca.OP_DIV: np.divide,
    ca.OP_FMAX: np.maximum, ca.OP_FMIN: np.minimum,
    ca.OP_LT: lambda a, b: (a < b).astype(a.dtype), ca.OP_LE: lambda a, b: (a <= b).astype(a.dtype),
    ca.OP_EQ: lambda a, b: (a == b).astype(a.dtype), ca.OP_NE: lambda a, b: (a != b).astype(a.dtype),
    ca.OP_AND: lambda a, b: ((a != 0) & (b != 0)).astype(a.dtype),
    ca.OP_OR: lambda a, b: ((a != 0) | (b != 0)).astype(a.dtype),
    ca.OP_IF_ELSE_ZERO: lambda a, b: np.where(a != 0, b, np.zeros_like(b)),
}
_UNARY = {
    ca.OP_ASSIGN: lambda a: a, ca.OP_NEG: np.negative, ca.OP_SQ: lambda a: a * a,
    ca.OP_TWICE: lambda a: a + a, ca.OP_INV: lambda a: np.ones_like(a) / a,
    ca.OP_NOT: lambda a: (a == 0).astype(a.dtype), ca.OP_SQRT: np.sqrt, ca.OP_FABS: np.abs,
}
# library calls: evaluated in double and rounded (equal to the libm's float result wherever
# that is correctly rounded; exact at the bench's states, whose heading is 0)
_LIBM = {ca.OP_SIN: np.sin, ca.OP_COS: np.cos}


class Replay:
    """The emitted operations of one GeneratedFunction, evaluated column-wise in numpy."""

    def __init__(self, gen_fn):
        self.fn = gen_fn
        self.nodes = gen_fn.nodes
        where = {}
        for pos, (arg, lay, _) in enumerate(gen_fn.inputs):
            for i in range(lay.size):
                where[field_accessor(lay, arg, i)] = (pos, i)
        out_name, out_layout = gen_fn.output
        out_at = {field_accessor(out_layout, out_name, i): i for i in range(out_layout.size)}
        self.out_size = out_layout.size
        self.outputs = [(out_at[acc], n) for acc, n in gen_fn.outputs]
        self.float_only = gen_fn.float_only_node
        self.plan = []
        for kind, payload, args in self.nodes:
            if kind == "in":
                self.plan.append(("in", where[payload], args))
            elif kind == "const":
                m = _LITERAL.match(payload)
                if not m:
                    raise ValueError(f"unparsed literal {payload}")
                self.plan.append(("const", (-1.0 if m.group(1) else 1.0) * float(m.group(2)), args))
            elif payload in _BINARY:
                self.plan.append(("op", _BINARY[payload], args))
            elif payload in _UNARY:
                self.plan.append(("op", _UNARY[payload], args))
            elif payload in _LIBM:
                self.plan.append(("libm", _LIBM[payload], args))
            else:
                raise NotImplementedError(f"{gen_fn.name}: op {payload} has no replay")
        self.ops = np.array([n for n, (kind, _, _) in enumerate(self.plan) if kind not in ("in", "const")])
        self.consumers = [[] for _ in self.nodes]
        for n, (_, _, args) in enumerate(self.nodes):
            for a in set(args):
                self.consumers[a].append(n)

    def run(self, inputs, precision, double_nodes=(), round_nodes=None):
        """Outputs (out_size x columns, float64) for inputs = one (size x columns) array per
        input struct. precision "float": every value float32, except double_nodes (computed
        and kept in double, rounded to float where a float operation uses them);
        "double": float64 throughout, the float-only correction 0 (the double build), and
        round_nodes[k] (an array of node indices, one per column) rounded to float in that
        column only."""
        vals = self._evaluate(inputs, precision, set(double_nodes), round_nodes)
        out = np.zeros((self.out_size, inputs[0].shape[1]))
        for i, n in self.outputs:
            out[i] = np.asarray(vals[n], np.float64)
        return out

    def values(self, inputs):
        """Every node's value in the double replay at the columns of inputs."""
        return self._evaluate(inputs, "double", set(), None)

    def _evaluate(self, inputs, precision, keep, round_nodes):
        ncol = inputs[0].shape[1]
        vals = [None] * len(self.plan)
        with np.errstate(all="ignore"):
            for n, (kind, what, args) in enumerate(self.plan):
                if kind == "in":
                    v = np.asarray(inputs[what[0]][what[1]], np.float64)
                elif kind == "const":
                    v = np.full(ncol, what)
                else:
                    wide = n in keep or precision == "double" or kind == "libm"
                    v = what(*[np.asarray(vals[a], np.float64 if wide else np.float32) for a in args])
                if precision == "float" and n not in keep:
                    v = np.asarray(v, np.float32)
                elif precision == "double":
                    v = np.asarray(v, np.float64)
                    if n == self.float_only:
                        v = np.zeros(ncol)
                    if round_nodes is not None:
                        hit = round_nodes == n
                        if hit.any():
                            v = v.copy()
                            v[hit] = v[hit].astype(np.float32)
                vals[n] = v
        return vals


def stack_cases(cases, par):
    """The replay's inputs for (x, est, ref) cases (float-rounded) and one par vector."""
    cols = [np.stack([np.asarray(c[k], np.float64) for c in cases], axis=1) for k in range(3)]
    return cols + [np.repeat(np.asarray(par, np.float64)[:, None], len(cases), axis=1)]


def _par_layout(gen_fn):
    return gen_fn.inputs[3][1]


def as_double_build_sees(par_float, layout):
    """The float build's derived constants as numbers for the double build: a constant stored
    as a float pair (NAME, NAME_lo: delta1_sq, whose float-only correction reads the low part)
    counts as hi + lo, which the double build, with the correction off, reads from hi alone."""
    p = np.asarray(par_float, np.float64).copy()
    for f in layout.fields:
        if f.name.endswith("_lo") and f.name[:-3] in layout.offsets:
            p[layout.offsets[f.name[:-3]]] += p[layout.offsets[f.name]]
    return p


NAMES = [f.name for f in OUT.fields]


def errors(y, ref):
    """Outputs x columns: fieldwise_rel_err of each column of y against ref (as many columns,
    or one for all)."""
    ref = np.broadcast_to(ref.reshape(ref.shape[0], -1), y.shape)
    e = fieldwise_rel_err(y, ref)
    return np.array([e[name] for name in NAMES])


def contributions(rep, case, par_double, output):
    """Per operation (rep.ops), the error of `output` when only that operation's result is
    rounded to float in the double replay at one case (float-rounded), par_double the double
    replay's constants."""
    one = stack_cases([case], par_double)
    ref = rep.run(one, "double")
    many = [np.repeat(a, len(rep.ops), axis=1) for a in one]
    return errors(rep.run(many, "double", round_nodes=rep.ops), ref)[NAMES.index(output)]


@functools.lru_cache(maxsize=4)
def _signals_function(n, heading, drag):
    """(names, Function: x, est, ref, par -> every numeric signal of the chain, flat)."""
    inputs, s, _ = chain.build_chain(n, heading, drag)
    syms = [inputs[k][0] for k in ("x", "est", "ref", "par")]
    names, exprs = [], []
    for name, v in s.items():
        try:
            e = ca.vec(ca.SX(v))
            ca.Function("sig", syms, [e])
        except (RuntimeError, NotImplementedError, TypeError):
            continue   # a signal of free symbols (theta_a of the design model) or not numeric
        names += [f"{name}[{i}]" if e.numel() > 1 else name for i in range(e.numel())]
        exprs.append(e)
    return names, ca.Function("signals", syms, [ca.vertcat(*exprs)])


def describe(rep, node, case, par_double, build):
    """The chain signal (derive/chain.py) operation `node` computes at case (its value to
    1e-10), else "an OP feeding SIGNAL" with the nearest later operation that computes one (the
    first found going forward through the consumers), else "an OP"; build = (n, heading,
    drag) of the generation."""
    names, fn = _signals_function(*build)
    # the chain's signals with the pairs' low parts 0: par_double holds hi + lo already (the
    # replay in double reads no low part), and the chain's eta1 correction would add lo again
    layout = _par_layout(rep.fn)
    par_sig = np.asarray(par_double, np.float64).copy()
    for f in layout.fields:
        if f.name.endswith("_lo") and f.name[:-3] in layout.offsets:
            par_sig[layout.offsets[f.name]] = 0.0
    sig = np.asarray(fn(*[np.asarray(c, np.float64) for c in case], par_sig)).reshape(-1)
    values = rep.values(stack_cases([case], par_double))

    def name_of(n):
        v = float(values[n][0])
        if rep.nodes[n][0] != "op" or v == 0.0:
            return None
        hit = np.flatnonzero(np.abs(sig - v) <= 1e-10 * max(1.0, abs(v)))
        return names[hit[0]] if hit.size else None

    op = _op_name(rep.nodes[node][1])
    own = name_of(node)
    if own:
        return f"{own} ({op})"
    seen, frontier = {node}, [node]
    while frontier:
        nxt = []
        for n in frontier:
            for c in rep.consumers[n]:
                if c not in seen:
                    seen.add(c)
                    nxt.append(c)
        for c in sorted(nxt):
            found = name_of(c)
            if found:
                return f"an {op} feeding {found}" if op[0] in "aeiou" else f"a {op} feeding {found}"
        frontier = nxt
    return f"an {op}" if op[0] in "aeiou" else f"a {op}"


def constants_attribution(rep, case, par_double, par_float, output, top=3):
    """At one case: per derived constant, the error of `output` when only that constant is
    the float build's value (the double replay, every other constant exact); largest first."""
    layout = _par_layout(rep.fn)
    pf = as_double_build_sees(par_float, layout)
    ref = rep.run(stack_cases([case], par_double), "double")
    cols = stack_cases([case] * layout.size, par_double)
    idx = np.arange(layout.size)
    cols[3][idx, idx] = pf[idx]            # column j: constant j as the float build stores it
    err = errors(rep.run(cols, "double"), ref)[NAMES.index(output)]
    names = [f"{f.name}[{i}]" if f.size > 1 else f.name for f in layout.fields for i in range(f.size)]
    return [(names[j], float(err[j])) for j in np.argsort(-err)[:top] if err[j] > 0]


_OP_NAMES = {getattr(ca, n): n[3:].lower() for n in dir(ca) if n.startswith("OP_")}


def _op_name(op):
    return _OP_NAMES.get(op, str(op))


def carry_until(rep, rs, pf, pfd, exact, target, per_state=10, worst_states=5, cap=800):
    """Greedy: carry in double the `per_state` largest contributors (not yet carried) at each
    of the `worst_states` worst states of the current float replay, until its worst error over
    the states rs is <= target, or `cap` operations are carried, or nothing is left to add.
    Returns [(operations carried, worst error)] from none carried on."""
    keep, path = set(), []
    while True:
        err = errors(rep.run(stack_cases(rs, pf), "float", double_nodes=keep), exact)
        per = err.max(axis=0)
        path.append((len(keep), float(per.max())))
        if per.max() <= target or len(keep) >= cap:
            return path
        added = 0
        for i in np.argsort(-per)[:worst_states]:
            o = NAMES[int(np.argmax(err[:, i]))]
            ranked = [int(rep.ops[j]) for j in np.argsort(-contributions(rep, rs[int(i)], pfd, o))]
            new = [n for n in ranked if n not in keep][:per_state]
            keep.update(new)
            added += len(new)
        if not added:
            return path


def preset_sources(rep, build, cfg, states, target, top=3):
    """Where the float error of the generated controller comes from, on one config:
      float_worst: the float C build's worst error over the states (its state and output);
      replay_bitwise: the replay equals the float C build at every state (else no reading);
      arithmetic / constants: at that state, the error with the constants as the float build
        stores them but exact arithmetic (constants), and of the float arithmetic alone
        against that (arithmetic);
      roundings: the largest single roundings there, named;
      constants_floor: the worst over all states of exact arithmetic with float constants,
        with the constants that cause it;
      carried: carry_until's path, the float replay's worst error over all states against
        the double build as more of the operations that contribute most are computed in
        double: what extended precision on that many operations would give."""
    layout = _par_layout(rep.fn)
    f = step_library(cfg, "generated", "float").params(cfg)
    d = step_library(cfg, "generated", "double").params(cfg, config_in_float=True)
    rs = [_rounded(c) for c in states]
    exact = np.stack([d.step(*c) for c in rs], axis=1)
    c_float = np.stack([f.step(*c) for c in rs], axis=1)
    pf = np.asarray(f.par, np.float64)
    pfd = as_double_build_sees(pf, layout)
    y_float = rep.run(stack_cases(rs, pf), "float")
    y_const = rep.run(stack_cases(rs, pfd), "double")      # exact arithmetic, float constants
    err = errors(c_float, exact)                # outputs x states
    err_const = errors(y_const, exact)
    per_state = err.max(axis=0)
    w = int(np.argmax(per_state))
    out_w = NAMES[int(np.argmax(err[:, w]))]
    res = {"states": len(rs), "float_worst": float(per_state[w]), "state": w, "output": out_w,
           "replay_bitwise": bool(np.array_equal(y_float, c_float))}
    if not res["replay_bitwise"]:
        return res
    res["constants"] = float(err_const[NAMES.index(out_w), w])
    res["arithmetic"] = float(errors(y_float[:, [w]], y_const[:, w])[NAMES.index(out_w), 0])
    contrib = contributions(rep, rs[w], pfd, out_w)
    rows = [{"error": float(contrib[j]), "what": describe(rep, int(rep.ops[j]), rs[w], pfd, build)}
            for j in np.argsort(-contrib)[:top]]
    res["roundings"] = rows
    fw = int(np.argmax(err_const.max(axis=0)))
    out_f = NAMES[int(np.argmax(err_const[:, fw]))]
    res["constants_floor"] = {"error": float(err_const[:, fw].max()), "state": fw, "output": out_f,
                              "by_constant": constants_attribution(rep, rs[fw], d.par, pf, out_f)}
    res["carried"] = carry_until(rep, rs, pf, pfd, exact, target)
    res["operations"] = int(len(rep.ops))
    return res


def generation_build():
    """(n, heading, drag, diagonal) of the measured generation (its manifest)."""
    import json
    from vtolgen.verify.bench.impls import generated_dir
    man = json.loads((generated_dir() / "manifest.json").read_text())
    ext = man.get("extensions", {})
    return (man["projection_n"], bool(ext.get("heading", True)), bool(ext.get("drag", False)),
            bool(man.get("diagonal_matrices")))


def presets_sources(settings, target):
    """preset_sources for every preset of configs/ (as preset_accuracy measures them: the
    generation's n, a saturation width's unit), with the replay of the measured generation's
    controller."""
    import dataclasses

    from vtolgen.derive import config as config_mod, units
    from vtolgen.derive.generate import build_functions
    from vtolgen.paths import CONFIGS
    from vtolgen.verify.bindings.random_cases import random_cases
    n, heading, drag, diagonal = generation_build()
    rep = Replay(build_functions(n, heading, drag, diagonal)[1])
    out = {}
    for path in sorted(CONFIGS.glob("*.toml")):
        try:
            pc = units.in_flight_unit(config_mod.load(path))
        except config_mod.ConfigError:
            continue
        key = path.stem
        if pc.n != n:
            pc, key = dataclasses.replace(pc, n=n), f"{path.stem} (n = {n})"
        if (pc.drag is not None) != drag:
            continue   # a drag config needs a drag generation (its struct has D)
        states = random_cases(pc, settings.accuracy_states, seed=settings.seed + 1)
        out[key] = preset_sources(rep, (n, heading, drag), pc, states, target)
    return out
