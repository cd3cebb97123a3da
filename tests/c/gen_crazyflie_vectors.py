"""Test-time generator of the golden vectors of the Crazyflie core
(integrations/crazyflie/controller_vtolgen.h), written under build/, never committed.

  gen_crazyflie_vectors.py OUT.h [--config FILE] [--cases N] [--seed S]

Each case is drawn in the controller's frames (vtolgen.verify.bindings.random_cases.random_cases, snap set to
0 because a Crazyflie setpoint has none) and written twice:
  - as the Crazyflie sees it: world NWU (x forward, y left, z up), body FLU, quaternion
    scalar last, gyro in deg/s, setpoint position/velocity/acceleration/jerk in NWU;
    converted here with rotation matrices (R_NWU = D R_NED D, D = diag(1, -1, -1)), not with
    the C adapter's quaternion formula;
  - the expected command: the NED runtime in double (verify/bindings/runtime.py, the library
    of runtime/ + generated/) stepped on the NED state mapped back from those Crazyflie numbers,
    with the case's estimates; thrust in N and torque in N m body FLU (= D u_FRD), the status,
    and the estimates after the step.
Plus two cases on the extraction singularity (13) (the core must report FAILED with the
runtime's defined fallback). Numbers have 17 significant digits inside VTOLGEN_R().
"""
import argparse
import math
from pathlib import Path

import numpy as np

from vtolgen.paths import DEFAULT_CONFIG
from vtolgen.derive import config as config_mod
from vtolgen.export import write_text
from vtolgen.verify.closed_loop.crazyflie_loop import ned_reference
from vtolgen.verify.closed_loop.peers.common import R_wb, quat_from_R_wb
from vtolgen.verify.bindings.runtime import Runtime
from vtolgen.verify.bindings.random_cases import random_cases

D = np.diag([1.0, -1.0, -1.0])   # NED <- NWU and FRD <- FLU
MAIN_RATE, CONTROL_RATE = 1000, 500
DT = (MAIN_RATE // CONTROL_RATE) * (1.0 / MAIN_RATE)   # the core's dt, the same doubles
DT_MAX = 0.05                                          # as tests/c/gen_vectors.py
RAD_PER_DEG = 0.017453292519943295769                  # VTOLGEN_FRAMES_RAD_PER_DEG
BANNER = ("/* generated at test time by tests/c/gen_crazyflie_vectors.py"
          " — do not edit, do not commit */\n")


def lit(x):
    x = float(x)
    if not np.isfinite(x):
        raise ValueError(f"non-finite number {x!r} in a test vector")
    s = f"{x:.17g}"
    return f"VTOLGEN_R({s})" if ("." in s or "e" in s) else f"VTOLGEN_R({s}.0)"


def rows(name, data):
    body = ",\n".join("  {" + ", ".join(lit(v) for v in row) + "}" for row in data)
    return f"static const vtolgen_real {name}[CF_GOLDEN_N][{len(data[0])}] = {{\n{body}\n}};"


def with_sign_of(q, w):
    """q or -q, whichever has the scalar part's sign of w (the map keeps the hemisphere)."""
    return q if (q[0] >= 0) == (w >= 0) else -q


def to_crazyflie(x, ref):
    """NED/FRD case -> (state: p, v, q xyzw, gyro deg/s; setpoint: pos, vel, acc, jerk)."""
    q_ned = np.asarray(x[6:10], dtype=float)
    q_ned = q_ned / np.linalg.norm(q_ned)
    q_nwu = with_sign_of(quat_from_R_wb(D @ R_wb(q_ned) @ D), q_ned[0])
    state = np.concatenate([D @ x[0:3], D @ x[3:6], [q_nwu[1], q_nwu[2], q_nwu[3], q_nwu[0]],
                            D @ x[10:13] / math.radians(1.0)])
    sp = np.concatenate([D @ ref[3 * i:3 * i + 3] for i in range(4)])
    return state, sp


def back_to_ned(state, sp):
    """The Crazyflie numbers -> the NED state and reference the core should step on; sp ends
    with the yaw (deg) and its rate (deg/s) about NWU up (absolute yaw mode)."""
    q_nwu = np.array([state[9], state[6], state[7], state[8]])
    q_ned = with_sign_of(quat_from_R_wb(D @ R_wb(q_nwu) @ D), q_nwu[0])
    x = np.concatenate([D @ state[0:3], D @ state[3:6], q_ned,
                        D @ (state[10:13] * RAD_PER_DEG)])
    return x, ned_reference(*(sp[3 * i:3 * i + 3] for i in range(4)),
                            yaw_nwu=sp[12] * RAD_PER_DEG, yaw_rate_nwu=sp[13] * RAD_PER_DEG)


def singular_cases(cfg):
    """Two states on the set L of (13), as in tests/c/gen_vectors.py: p = r, v = r',
    level, theta1_hat = 0, r'' = (0, 0, g) and (0, 0, 2 g) in NED."""
    g = cfg.values["gravity"]
    out = []
    for r2z in (g, 2 * g):
        x = np.array([0, 0, -1, 0, 0, 0, 1, 0, 0, 0, 0, 0, 0], dtype=float)
        ref = np.zeros(18)
        ref[0:3] = x[0:3]
        ref[8] = r2z
        out.append((x, np.zeros(9), ref))
    return out


def golden_header(cfg, n, seed):
    cases = []
    for x, est, ref in random_cases(cfg, n, seed=seed) + singular_cases(cfg):
        ref = np.array(ref[0:15], dtype=float)   # r .. r''''; the heading, if any, from yaw 0
        ref[12:15] = 0.0
        cases.append((x, est, ref))
    st_rows, sp_rows, est_rows, out_rows, next_rows, ok = [], [], [], [], [], []
    rng = np.random.default_rng(seed + 1)
    for k, (x, est, ref) in enumerate(cases):
        state, sp = to_crazyflie(x, ref)
        # a heading (extension) for the random cases: yaw in (-180, 180) deg, rate in (-90, 90)
        yaw = [rng.uniform(-180.0, 180.0), rng.uniform(-90.0, 90.0)] if k < n else [0.0, 0.0]
        sp = np.concatenate([sp, yaw])
        x_ned, ref_ned = back_to_ned(state, sp)
        # as the C test: a fresh core per case, a take-over step on zero estimates (it sets the
        # hemisphere memory of the runtime, header section 9), then the case's estimates
        rt = Runtime(cfg, precision="double", dt_max=DT_MAX)
        rt.step(x_ned, ref_ned, DT)
        rt.estimates = est
        status, out = rt.step(x_ned, ref_ned, DT)
        o = rt.unpack(out)
        ok.append(1 if status == "OK" else 0)
        st_rows.append(state)
        sp_rows.append(sp)
        est_rows.append(est)
        out_rows.append(np.concatenate([[o["thrust"]], D @ np.asarray(o["torque"])]))
        next_rows.append(rt.estimates)
    if sum(ok) < n or len(ok) - sum(ok) != 2:
        raise SystemExit(f"unexpected runtime statuses: {sum(ok)} ok of {len(ok)}")
    return "\n".join([
        BANNER, "#include \"vtolgen_real.h\"\n",
        f"/* {len(cases)} cases from {Path(cfg.path).name}: random_cases(seed={seed}) with r'''' = 0,"
        " + 2 on (13) */",
        f"#define CF_GOLDEN_N {len(cases)}",
        f"#define CF_GOLDEN_MAIN_RATE {MAIN_RATE}U",
        f"#define CF_GOLDEN_CONTROL_RATE {CONTROL_RATE}U",
        f"static const int cf_golden_ok[CF_GOLDEN_N] = {{{', '.join(map(str, ok))}}};",
        "/* p[3], v[3] NWU; q (x, y, z, w) FLU -> NWU; gyro deg/s FLU */",
        rows("cf_golden_state", st_rows),
        "/* position, velocity, acceleration, jerk NWU; yaw deg, yaw rate deg/s about NWU up */",
        rows("cf_golden_setpoint", sp_rows),
        rows("cf_golden_est", est_rows),
        "/* thrust N, torque N m FLU (the fallback on the two singular cases) */",
        rows("cf_golden_cmd", out_rows),
        rows("cf_golden_next", next_rows),
        ""])


def main(argv=None):
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("out")
    p.add_argument("--config", default=str(DEFAULT_CONFIG))
    p.add_argument("--cases", type=int, default=64)
    p.add_argument("--seed", type=int, default=14)
    a = p.parse_args(argv)
    text = golden_header(config_mod.load(a.config), a.cases, a.seed)
    write_text(a.out, text)


if __name__ == "__main__":
    main()
