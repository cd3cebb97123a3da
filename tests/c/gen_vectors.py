"""Test-time generator of the C headers the runtime tests include (written under build/, never
committed: everything in them is computed from configs/ and `vtolgen eval`).

  gen_vectors.py params OUT.h [--config FILE]
      vtolgen_test_params(): the config as a vtolgen_rt_params initializer (+ dt_max), by the
      writer of `vtolgen export --function` (vtolgen/commands/export.py function_source)
  gen_vectors.py golden OUT.h [--config FILE] [--cases N] [--seed S]
      golden vectors: N random cases (vtolgen.verify.bindings.random_cases.random_cases, half of them with a
      heading) plus two cases on the extraction singularity (13), their outputs from
      `vtolgen eval --backend c` (double) on h Q, h the memory of the runtime's hemisphere
      choice as one object steps through the cases from h = +1 (verify/bindings/runtime.py
      hemisphere_flip), and the estimates after
      one step computed by the documented scheme (euler_clip, in double).

Numbers are written by vtolgen/export.py lit (the shortest decimal that reads back as the double,
inside VTOLGEN_R()), so a double build reads the exact doubles and a float build rounds each
once, at compile time.
"""
import argparse
import json
import os
import subprocess
import sys
from pathlib import Path

import numpy as np

from vtolgen.paths import DEFAULT_CONFIG, ROOT
from vtolgen.derive import chain
from vtolgen.derive import config as config_mod
from vtolgen.export import lit, write_text
from vtolgen.commands.export import function_source
from vtolgen.verify.bindings.runtime import STEP_OUTPUTS, clip_radii, euler_clip, hemisphere_flip
from vtolgen.verify.bindings.random_cases import random_cases

DT = 0.01          # the step of the golden cases, s
DT_MAX = 0.05      # dt_max of the test parameters, s
BANNER = "/* generated at test time by tests/c/gen_vectors.py — do not edit, do not commit */\n"



def array_init(rows):
    return "{\n" + ",\n".join("  {" + ", ".join(lit(v) for v in row) + "}" for row in rows) + "\n}"


def params_header(cfg):
    return function_source(cfg, DT_MAX, "vtolgen_test_params", BANNER)


def singular_cases(cfg):
    """Two states on the set L of (13): p = r, v = r', theta1_hat = 0, so mu_d = r''.
    r'' = (0, 0, g): u_t = 0;  r'' = (0, 0, 2g): u_t = g and c_1 = 0. Both exact in float."""
    g = cfg.values["gravity"]
    out = []
    for r2z in (g, 2 * g):
        x = np.array([0, 0, -1, 0, 0, 0, 1, 0, 0, 0, 0, 0, 0], dtype=float)
        ref = np.zeros(chain.REFERENCE.size)
        ref[0:3] = x[0:3]
        ref[8] = r2z
        out.append((x, np.zeros(9), ref))
    return out


def eval_cases(cfg_path, cases):
    lines = []
    for x, est, ref in cases:
        lines.append(json.dumps({
            "p": x[0:3].tolist(), "v": x[3:6].tolist(), "q": x[6:10].tolist(),
            "omega": x[10:13].tolist(), "theta1": est[0:3].tolist(),
            "theta2": est[3:6].tolist(), "theta3": est[6:9].tolist(),
            "ref": ref[0:15].reshape(5, 3).tolist(), "psi": ref[15:18].tolist()}))
    vtolgen = Path(sys.executable).with_name("vtolgen")
    res = subprocess.run([str(vtolgen), "eval", "--config", str(cfg_path), "--backend", "c"],
                         input="\n".join(lines) + "\n", capture_output=True, text=True,
                         cwd=ROOT, env=os.environ)
    if res.returncode:
        raise SystemExit(f"vtolgen eval failed ({res.returncode}):\n{res.stderr}")
    return [json.loads(line) for line in res.stdout.splitlines()]


def golden_header(cfg, n, seed):
    cases = (random_cases(cfg, n - n // 2, seed=seed)
             + random_cases(cfg, n // 2, seed=seed + 1, heading=True) + singular_cases(cfg))
    # one runtime object steps through the cases in order: its hemisphere memory h (header,
    # section 9) starts at +1 and carries over; each case's outputs are those of h Q
    plus = eval_cases(cfg.path, cases)
    minus = eval_cases(cfg.path, [(np.concatenate([x[:6], -x[6:10], x[10:]]), e, rf)
                                  for x, e, rf in cases])
    results, h, flips = [], 1, 0
    for rp, rm in zip(plus, minus):
        r = rp if h > 0 else rm
        if r["status"] == "ok" and hemisphere_flip(r["q_tilde"][0]):
            h, flips = -h, flips + 1
            r = rp if h > 0 else rm
        results.append(r)
    if not 0 < flips < n:
        raise SystemExit(f"the golden cases should exercise both hemispheres: {flips} flips")
    # the compared fields: those of the C vtolgen_outputs that `vtolgen eval` prints
    fields = [f for f in STEP_OUTPUTS.fields if f.name in results[0]]
    ncmp = sum(f.size for f in fields)
    rho = clip_radii(cfg)
    exp_out, exp_next, ok = [], [], []
    for (x, est, ref), res in zip(cases, results):
        ok.append(1 if res["status"] == "ok" else 0)
        if ok[-1]:
            row = np.concatenate([np.ravel(res[f.name]) for f in fields])
            rates = np.concatenate([res[k] for k in ("theta1_dot", "theta2_dot", "theta3_dot")])
            exp_next.append(euler_clip(est, rates, DT, rho))
        else:
            row, exp_next = np.zeros(ncmp), exp_next + [est]
        exp_out.append(row)
    if sum(ok) < n or len(ok) - sum(ok) != 2:
        raise SystemExit(f"unexpected eval statuses: {sum(ok)} ok of {len(ok)}")
    field_rows = ",\n".join(
        f'  {{"{f.name}", offsetof(vtolgen_outputs, {f.name}) / sizeof(vtolgen_real), {f.size}}}'
        for f in fields)
    return "\n".join([
        BANNER, "#include <stddef.h>", "#include \"vtolgen_runtime.h\"\n",
        f"/* {len(cases)} cases from {Path(cfg.path).name}: random_cases(seed={seed}) + 2 on (13) */",
        f"#define GOLDEN_N {len(cases)}", f"#define GOLDEN_NCMP {ncmp}",
        f"#define GOLDEN_DT {lit(DT)}", f"#define GOLDEN_NFIELDS {len(fields)}",
        "typedef struct { const char *name; size_t offset; size_t size; } golden_field;",
        f"static const golden_field golden_fields[GOLDEN_NFIELDS] = {{\n{field_rows}\n}};",
        f"static const int golden_ok[GOLDEN_N] = {{{', '.join(map(str, ok))}}};",
        f"static const vtolgen_real golden_x[GOLDEN_N][{chain.STATE.size}] = {array_init([c[0] for c in cases])};",
        f"static const vtolgen_real golden_est[GOLDEN_N][{chain.ESTIMATES.size}] = {array_init([c[1] for c in cases])};",
        f"static const vtolgen_real golden_ref[GOLDEN_N][{chain.REFERENCE.size}] = {array_init([c[2] for c in cases])};",
        f"static const vtolgen_real golden_out[GOLDEN_N][GOLDEN_NCMP] = {array_init(exp_out)};",
        f"static const vtolgen_real golden_next[GOLDEN_N][{chain.ESTIMATES.size}] = {array_init(exp_next)};",
        ""])


def main(argv=None):
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("what", choices=["params", "golden"])
    p.add_argument("out")
    p.add_argument("--config", default=str(DEFAULT_CONFIG))
    p.add_argument("--cases", type=int, default=64)
    p.add_argument("--seed", type=int, default=4)
    a = p.parse_args(argv)
    cfg = config_mod.load(a.config)
    text = params_header(cfg) if a.what == "params" else golden_header(cfg, a.cases, a.seed)
    write_text(a.out, text)


if __name__ == "__main__":
    main()
