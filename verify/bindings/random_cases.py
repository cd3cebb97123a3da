"""Random test states for the controller chain, shared by the tests, the audit and benches.

A case is (x, est, ref) in the derive layouts. The distribution covers any attitude, errors
of a few metres and m/s, references inside the bounds of Assumption 1, and estimates inside
the projection balls with a chosen share in the shell delta < ||theta|| < delta + eps_alpha,
where the projection alpha (23) is active. The heading (extension) is zero unless asked for:
the paper's cases draw exactly the numbers they drew before the heading existed.
"""
import numpy as np

from vtolgen.derive.params import projection_margins, projection_radii


def _in_ball(rng, radius_lo, radius_hi):
    d = rng.normal(size=3)
    d /= np.linalg.norm(d)
    return d * rng.uniform(radius_lo, radius_hi)


def random_estimate(rng, delta, eps, active):
    """Inside the ball of radius delta, or (active) in the shell (delta, delta + 0.999 eps)."""
    if active:
        return _in_ball(rng, delta * (1 + 1e-6), delta + 0.999 * eps)
    return _in_ball(rng, 0.0, delta)


def random_heading(rng):
    """psi, psi', psi'' (extension): any heading, rates of a turning vehicle."""
    return np.array([rng.uniform(-np.pi, np.pi), rng.normal(0, 1.0), rng.normal(0, 2.0)])


def random_reference(rng, cfg, heading=False):
    """The REFERENCE layout: r and its four derivatives inside Assumption 1, then psi, psi',
    psi'' (zero unless heading: then no number is drawn for them)."""
    dr, drz = cfg.bounds["delta_r"], cfg.bounds["delta_rz"]
    while True:
        r2 = _in_ball(rng, 0.0, dr)
        if r2[2] < drz:
            break
    ref = np.concatenate([rng.normal(0, 2, 3), rng.normal(0, 1, 3), r2,
                          rng.normal(0, 1, 3), rng.normal(0, 2, 3)])
    return np.concatenate([ref, random_heading(rng) if heading else np.zeros(3)])


def random_case(rng, cfg, active_share=0.4, heading=False):
    v = cfg.values
    ref = random_reference(rng, cfg, heading)
    q = rng.normal(size=4)
    q /= np.linalg.norm(q)
    x = np.concatenate([ref[0:3] + rng.normal(0, 1.5, 3), ref[3:6] + rng.normal(0, 1.5, 3),
                        q, rng.normal(0, 1.5, 3)])
    act = rng.uniform(size=3) < active_share
    est = np.concatenate([random_estimate(rng, d, e, a)
                          for d, e, a in zip(projection_radii(v), projection_margins(v), act)])
    return x, est, ref


def random_cases(cfg, count, seed=0, active_share=0.4, heading=False):
    rng = np.random.default_rng(seed)
    return [random_case(rng, cfg, active_share, heading) for _ in range(count)]
