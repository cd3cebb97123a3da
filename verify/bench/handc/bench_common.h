/* bench_common.h — what the host and the Cortex-M4F harnesses of `vtolgen bench` share
 * (bench_host.c, arm/bench_arm.c): the fixed cases, the init, one step.
 *
 * Include after defining (or not) BENCH_RUNTIME, with -I the directory of bench_cases.h
 * (written by verify/bench/run.py: BENCH_NCASES states, estimates, references, and the
 * vtolgen_rt_params of the config as flat vtolgen_real arrays).
 * A step is vtolgen_controller (BENCH_RUNTIME undefined: state, estimates, reference of the
 * case as given) or vtolgen_rt_step (BENCH_RUNTIME: state and reference of the case, the
 * state from bench_rt_x: the case's with the quaternion negated where that keeps the
 * runtime's hemisphere memory from flipping, the steady step; the estimates are the object's
 * own, adapted step after step with dt = BENCH_DT).
 */
#ifndef VTOLGEN_BENCH_COMMON_H
#define VTOLGEN_BENCH_COMMON_H

#include <string.h>

#ifdef BENCH_RUNTIME
#include "vtolgen_runtime.h"
#else
#include "vtolgen_generated.h"
#endif
#include "bench_cases.h"

#define BENCH_DT VTOLGEN_R(0.002)

typedef struct {
  vtolgen_state x[BENCH_NCASES];
  vtolgen_estimates est[BENCH_NCASES];
  vtolgen_reference ref[BENCH_NCASES];
#ifdef BENCH_RUNTIME
  vtolgen_rt ctl;
#else
  vtolgen_derived par;
#endif
  vtolgen_outputs out;
  long bad_steps;  /* runtime steps that did not return VTOLGEN_RT_OK */
} bench;

/* 0 on success, -1 if the runtime rejects the config */
static int bench_init(bench *b)
{
  int i;
#ifdef BENCH_RUNTIME
  vtolgen_rt_params prm;
  memcpy(&prm, bench_rt_params, sizeof prm);
  if (vtolgen_rt_init(&b->ctl, &prm) != VTOLGEN_RT_OK) return -1;
#else
  vtolgen_config cfg;
  memcpy(&cfg, bench_rt_params, sizeof cfg);  /* vtolgen_rt_params starts with the config */
  vtolgen_derive(&cfg, &b->par);
#endif
  for (i = 0; i < BENCH_NCASES; ++i) {
#ifdef BENCH_RUNTIME
    memcpy(&b->x[i], bench_rt_x[i], sizeof b->x[i]);   /* signs that never flip h */
#else
    memcpy(&b->x[i], bench_x[i], sizeof b->x[i]);
#endif
    memcpy(&b->est[i], bench_est[i], sizeof b->est[i]);
    memcpy(&b->ref[i], bench_ref[i], sizeof b->ref[i]);
  }
  b->bad_steps = 0;
  return 0;
}

/* one step on case k; the outputs in b->out */
static void bench_step(bench *b, int k)
{
#ifdef BENCH_RUNTIME
  if (vtolgen_rt_step(&b->ctl, &b->x[k], &b->ref[k], BENCH_DT, &b->out) != VTOLGEN_RT_OK)
    ++b->bad_steps;
#else
  vtolgen_controller(&b->x[k], &b->est[k], &b->ref[k], &b->par, &b->out);
#endif
}

#endif /* VTOLGEN_BENCH_COMMON_H */
