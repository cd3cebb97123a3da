/* test_runtime.c — the C tests of runtime/ (vtolgen_runtime.h, vtolgen_frames.h,
 * vtolgen_units.h): parameter
 * validation (one test per requirement), step guards and their defined output, the
 * extraction singularity, the discrete projection (clip), independence of instances, the
 * estimates API, the ENU/FLU and NWU/FLU adapters and the length unit. Built in double and float, on the host (also under
 * ASan+UBSan and valgrind) and on a Cortex-M4F under QEMU. Closing line: "N passed, N failed". */
#include "vtolgen_units.h"
#include "vtolgen_test_params.h"
#include "test_io.h"

#include <string.h>
#if !defined(VTOLGEN_SEMIHOSTING)
#include <fenv.h>
#define HAVE_FENV 1
#endif

#ifdef VTOLGEN_FLOAT
/* float vs double of the same formula: the generated chain is within 3e-6 (measured, see
 * tests/test_generated_c.py); hand-written twins of a few operations within 1e-5 */
#define TOL VTOLGEN_R(1e-5)
#define TINY_DELTA VTOLGEN_R(1e-25)  /* delta_b^2 underflows to 0: k_alpha of (24) is Inf */
#define HUGE_GAIN (FLT_MAX / VTOLGEN_R(2.0))
#else
#define TOL VTOLGEN_R(1e-12)         /* hand-written twins of a few double operations */
#define TINY_DELTA VTOLGEN_R(1e-200)
#define HUGE_GAIN (DBL_MAX / VTOLGEN_R(2.0))
#endif
#define ZERO VTOLGEN_R(0.0)
#define ONE VTOLGEN_R(1.0)

/* --- helpers (no state outside the caller's structs) ------------------------------------- */

typedef struct { unsigned long s; } lcg;
static vtolgen_real lcg_uniform(lcg *r)  /* in [-1, 1) */
{
  r->s = (r->s * 1103515245UL + 12345UL) & 0x7fffffffUL;
  return (vtolgen_real)(long)(r->s >> 7) / VTOLGEN_R(8388608.0) - ONE;
}

static vtolgen_real norm3(const vtolgen_real v[3]) { return VTOLGEN_SQRT(v[0] * v[0] + v[1] * v[1] + v[2] * v[2]); }

static vtolgen_real max_abs_diff(const vtolgen_real *a, const vtolgen_real *b, size_t n)
{
  vtolgen_real d = ZERO;
  size_t i;
  for (i = 0; i < n; ++i) d = VTOLGEN_FMAX(d, VTOLGEN_FABS(a[i] - b[i]));
  return d;
}

static int close_rel(const vtolgen_real *a, const vtolgen_real *b, size_t n, vtolgen_real tol)
{
  vtolgen_real s = ZERO;
  size_t i;
  for (i = 0; i < n; ++i) s = VTOLGEN_FMAX(s, VTOLGEN_FABS(b[i]));
  return max_abs_diff(a, b, n) <= tol * (ONE + s);
}

static void sample_state(lcg *r, vtolgen_state *x, vtolgen_reference *ref, vtolgen_real spread)
{
  vtolgen_real qn;
  int i;
  for (i = 0; i < 3; ++i) {
    ref->r[i] = VTOLGEN_R(2.0) * lcg_uniform(r);
    ref->r_d1[i] = lcg_uniform(r);
    ref->r_d2[i] = VTOLGEN_R(0.8) * lcg_uniform(r);  /* ||r''|| < 1.4 < delta_r, r''_z < delta_rz */
    ref->r_d3[i] = lcg_uniform(r);
    ref->r_d4[i] = VTOLGEN_R(2.0) * lcg_uniform(r);
    x->p[i] = ref->r[i] + spread * lcg_uniform(r);
    x->v[i] = ref->r_d1[i] + spread * lcg_uniform(r);
    x->omega[i] = spread * lcg_uniform(r);
  }
  ref->psi = VTOLGEN_R(3.0) * lcg_uniform(r);  /* heading (extension) */
  ref->psi_d1 = lcg_uniform(r);
  ref->psi_d2 = lcg_uniform(r);
  for (i = 0; i < 4; ++i) x->q[i] = lcg_uniform(r);
  x->q[0] += VTOLGEN_R(1.5);  /* away from 0 */
  qn = VTOLGEN_SQRT(x->q[0] * x->q[0] + x->q[1] * x->q[1] + x->q[2] * x->q[2] + x->q[3] * x->q[3]);
  for (i = 0; i < 4; ++i) x->q[i] /= qn;
}

/* the defined output of a failed step (header, section 5) */
static int is_fallback(const vtolgen_outputs *o, vtolgen_real m, vtolgen_real g)
{
  vtolgen_outputs e;
  memset(&e, 0, sizeof e);
  e.u_t = g;
  e.thrust = m * g;
  e.c1 = VTOLGEN_R(2.0) * g;
  e.q_d[0] = ONE;
  e.q_tilde[0] = ONE;
  return memcmp(&e, o, sizeof e) == 0;
}

static int outputs_finite(const vtolgen_outputs *o)
{
  vtolgen_real a[VTOLGEN_OUTPUTS_SIZE];
  int i;
  memcpy(a, o, sizeof a);
  for (i = 0; i < VTOLGEN_OUTPUTS_SIZE; ++i)
    if (!isfinite(a[i])) return 0;
  return 1;
}

static vtolgen_rt_status init_default(vtolgen_rt *rt, vtolgen_rt_params *prm)
{
  vtolgen_test_params(prm);
  return vtolgen_rt_init(rt, prm);
}

/* --- init: the paper's requirements --------------------------------------------------------- */

static void test_init_default(tio_counts *c)
{
  vtolgen_rt rt;
  vtolgen_rt_params prm;
  vtolgen_estimates e, z;
  memset(&z, 0, sizeof z);
  tio_check(c, init_default(&rt, &prm) == VTOLGEN_RT_OK, "init_default", "default config accepted");
  tio_check(c, vtolgen_rt_get_estimates(&rt, &e) == VTOLGEN_RT_OK && memcmp(&e, &z, sizeof e) == 0,
            "init_default", "estimates start at 0");
  tio_check(c, rt.mu_d3_bar < prm.cfg.gravity, "init_default", "mu_d3_bar < g");
  tio_check(c, vtolgen_rt_init((vtolgen_rt *)0, &prm) == VTOLGEN_RT_ERR_NULL, "init_default", "NULL self");
  tio_check(c, vtolgen_rt_init(&rt, (const vtolgen_rt_params *)0) == VTOLGEN_RT_ERR_NULL,
            "init_default", "NULL params");
}

/* third row of Gamma_v^-1 by Gaussian elimination with partial pivoting on Gamma_v^T y = e3
 * (a different method from the runtime's, which reads K_p of the generated derive) */
static void gamma_row3_inverse(const vtolgen_real G[3][3], vtolgen_real y[3])
{
  vtolgen_real a[3][4];
  int i, j, k;
  for (i = 0; i < 3; ++i) {
    for (j = 0; j < 3; ++j) a[i][j] = G[j][i];
    a[i][3] = i == 2 ? ONE : ZERO;
  }
  for (k = 0; k < 3; ++k) {
    int p = k;
    for (i = k + 1; i < 3; ++i)
      if (VTOLGEN_FABS(a[i][k]) > VTOLGEN_FABS(a[p][k])) p = i;
    for (j = 0; j < 4; ++j) { vtolgen_real t = a[k][j]; a[k][j] = a[p][j]; a[p][j] = t; }
    for (i = k + 1; i < 3; ++i) {
      vtolgen_real f = a[i][k] / a[k][k];
      for (j = k; j < 4; ++j) a[i][j] -= f * a[k][j];
    }
  }
  for (i = 2; i >= 0; --i) {
    vtolgen_real s = a[i][3];
    for (j = i + 1; j < 3; ++j) s -= a[i][j] * y[j];
    y[i] = s / a[i][i];
  }
}

static void test_mu_d3_bar_59(tio_counts *c)
{
  vtolgen_rt rt;
  vtolgen_rt_params prm;
  vtolgen_real y[3], expect, rest;
  const vtolgen_real G[3][3] = {{VTOLGEN_R(1.2), VTOLGEN_R(0.1), VTOLGEN_R(-0.2)},
                            {VTOLGEN_R(0.1), VTOLGEN_R(0.9), VTOLGEN_R(0.3)},
                            {VTOLGEN_R(-0.2), VTOLGEN_R(0.3), VTOLGEN_R(1.5)}};
  vtolgen_test_params(&prm);
  memcpy(prm.cfg.Gamma_v, G, sizeof G);
  gamma_row3_inverse(G, y);
  /* one margin per estimate: (59) reads theta1_hat's, the others must not enter */
  prm.cfg.eps_alpha[1] = VTOLGEN_R(0.7);
  prm.cfg.eps_alpha[2] = VTOLGEN_R(0.05);
  rest = prm.cfg.kv + VTOLGEN_R(2.0) * prm.cfg.k_theta + prm.cfg.delta_a + prm.cfg.eps_alpha[0];
  expect = prm.cfg.k1 * norm3(y) + rest + prm.delta_rz;
  tio_check(c, VTOLGEN_FABS(vtolgen_rt_mu_d3_bar(&prm) - expect) <= TOL * expect, "mu_d3_bar_59",
            "k1 ||z^T Gamma_v^-1|| + kv + 2 k_theta + delta_a + delta_rz + eps_alpha[0]");
  /* the bound mu_d3_bar < g decides, on both sides of g (delta_rz itself stays < g) */
  prm.delta_rz = prm.cfg.gravity - (expect - prm.delta_rz) - VTOLGEN_R(1e-3);
  tio_check(c, vtolgen_rt_init(&rt, &prm) == VTOLGEN_RT_OK, "mu_d3_bar_59", "just below g: accepted");
  prm.delta_rz += VTOLGEN_R(2e-3);
  tio_check(c, prm.delta_rz < prm.cfg.gravity && vtolgen_rt_init(&rt, &prm) == VTOLGEN_RT_ERR_MU_D3_BAR,
            "mu_d3_bar_59", "just above g: ERR_MU_D3_BAR");
}

/* One bad parameter at a time: (mutation id, value) -> expected status. */
enum { M_MASS, M_GRAV, M_INERTIA_ASYM, M_INERTIA_INDEF, M_INERTIA_NAN, M_INERTIA_SINGULAR,
       M_K1, M_KV, M_KTH, M_GV_ASYM, M_GV_INDEF, M_KQ_INDEF, M_KQ_ASYM, M_KW_INDEF, M_KW_NAN,
       M_GQ, M_GTH1, M_GTH2, M_GTH3, M_DA, M_DB, M_EPS, M_EPS2, M_EPS3, M_DAL, M_DR, M_DRZ, M_MU, M_DTMAX,
       M_DERIVED, M_TMIN, M_TMAX, M_TQ };

static void mutate(vtolgen_rt_params *p, int id, vtolgen_real v)
{
  vtolgen_config *cf = &p->cfg;
  switch (id) {
  case M_MASS: cf->mass = v; break;
  case M_GRAV: cf->gravity = v; break;
  case M_INERTIA_ASYM: cf->inertia[0][1] = v; break;
  case M_INERTIA_INDEF: cf->inertia[2][2] = v; break;
  case M_INERTIA_NAN: cf->inertia[1][2] = v; cf->inertia[2][1] = v; break;
  case M_INERTIA_SINGULAR:  /* rank 2: [[a, a, 0], [a, a, 0], [0, 0, a]] */
    cf->inertia[0][0] = cf->inertia[0][1] = cf->inertia[1][0] = cf->inertia[1][1] = v;
    cf->inertia[2][2] = v;
    break;
  case M_K1: cf->k1 = v; break;
  case M_KV: cf->kv = v; break;
  case M_KTH: cf->k_theta = v; break;
  case M_GV_ASYM: cf->Gamma_v[2][0] = v; break;
  case M_GV_INDEF: cf->Gamma_v[0][1] = cf->Gamma_v[1][0] = v; break;  /* [[1, v], [v, 1]] */
  case M_KQ_INDEF: cf->K_q[1][1] = v; break;
  case M_KQ_ASYM: cf->K_q[1][2] = v; break;
  case M_KW_INDEF: cf->K_w[0][0] = v; break;
  case M_KW_NAN: cf->K_w[2][2] = v; break;
  case M_GQ: cf->gamma_q = v; break;
  case M_GTH1: cf->gamma_theta1 = v; break;
  case M_GTH2: cf->gamma_theta2 = v; break;
  case M_GTH3: cf->gamma_theta3 = v; break;
  case M_DA: cf->delta_a = v; break;
  case M_DB: cf->delta_b = v; break;
  case M_EPS: cf->eps_alpha[0] = v; break;
  case M_EPS2: cf->eps_alpha[1] = v; break;
  case M_EPS3: cf->eps_alpha[2] = v; break;
  case M_DAL: cf->delta_alpha = v; break;
  case M_DR: p->delta_r = v; break;
  case M_DRZ: p->delta_rz = v; break;
  case M_MU: cf->k1 = v; break;  /* k1 large enough for (59) >= g, everything else valid */
  case M_DTMAX: p->dt_max = v; break;
  case M_DERIVED: cf->delta_b = v; break;
  case M_TMIN: p->thrust_min = v; break;
  case M_TMAX: p->thrust_max = v; break;
  case M_TQ: p->torque_max[1] = v; break;
  default: break;
  }
}

static void test_init_rejects_each_requirement(tio_counts *c)
{
  const vtolgen_real nan = (vtolgen_real)NAN, inf = (vtolgen_real)INFINITY, g = VTOLGEN_R(9.81);
  const struct { int id; vtolgen_real v; vtolgen_rt_status st; const char *what; } cases[] = {
    {M_MASS, ZERO, VTOLGEN_RT_ERR_MASS, "mass 0"},
    {M_MASS, -ONE, VTOLGEN_RT_ERR_MASS, "mass < 0"},
    {M_MASS, nan, VTOLGEN_RT_ERR_MASS, "mass NaN"},
    {M_MASS, inf, VTOLGEN_RT_ERR_MASS, "mass Inf"},
    {M_GRAV, ZERO, VTOLGEN_RT_ERR_GRAVITY, "gravity 0"},
    {M_GRAV, nan, VTOLGEN_RT_ERR_GRAVITY, "gravity NaN"},
    {M_INERTIA_ASYM, VTOLGEN_R(0.001), VTOLGEN_RT_ERR_INERTIA, "inertia not symmetric"},
    {M_INERTIA_INDEF, VTOLGEN_R(-0.01), VTOLGEN_RT_ERR_INERTIA, "inertia indefinite"},
    {M_INERTIA_NAN, nan, VTOLGEN_RT_ERR_INERTIA, "inertia NaN"},
    {M_INERTIA_SINGULAR, VTOLGEN_R(0.01), VTOLGEN_RT_ERR_INERTIA, "inertia singular (PSD)"},
    {M_K1, ZERO, VTOLGEN_RT_ERR_K1, "k1 0"},
    {M_K1, -ONE, VTOLGEN_RT_ERR_K1, "k1 < 0"},
    {M_K1, nan, VTOLGEN_RT_ERR_K1, "k1 NaN"},
    {M_KV, ZERO, VTOLGEN_RT_ERR_KV, "kv 0"},
    {M_KTH, -VTOLGEN_R(0.5), VTOLGEN_RT_ERR_K_THETA, "k_theta < 0"},
    {M_GV_ASYM, VTOLGEN_R(0.2), VTOLGEN_RT_ERR_GAMMA_V, "Gamma_v not symmetric"},
    {M_GV_INDEF, VTOLGEN_R(2.0), VTOLGEN_RT_ERR_GAMMA_V, "Gamma_v indefinite"},
    {M_KQ_INDEF, ZERO, VTOLGEN_RT_ERR_K_Q, "K_q singular"},
    {M_KQ_ASYM, ONE, VTOLGEN_RT_ERR_K_Q, "K_q not symmetric"},
    {M_KW_INDEF, -VTOLGEN_R(0.25), VTOLGEN_RT_ERR_K_W, "K_w indefinite"},
    {M_KW_NAN, inf, VTOLGEN_RT_ERR_K_W, "K_w Inf"},
    {M_GQ, ZERO, VTOLGEN_RT_ERR_GAMMA_Q, "gamma_q 0"},
    {M_GTH1, ZERO, VTOLGEN_RT_ERR_GAMMA_THETA1, "gamma_theta1 0"},
    {M_GTH2, -ONE, VTOLGEN_RT_ERR_GAMMA_THETA2, "gamma_theta2 < 0"},
    {M_GTH3, nan, VTOLGEN_RT_ERR_GAMMA_THETA3, "gamma_theta3 NaN"},
    {M_DA, ZERO, VTOLGEN_RT_ERR_DELTA_A, "delta_a 0"},
    {M_DA, g, VTOLGEN_RT_ERR_DELTA_A, "delta_a = g"},
    {M_DA, g + ONE, VTOLGEN_RT_ERR_DELTA_A, "delta_a > g"},
    {M_DB, ZERO, VTOLGEN_RT_ERR_DELTA_B, "delta_b 0"},
    {M_EPS, ZERO, VTOLGEN_RT_ERR_EPS_ALPHA, "eps_alpha[0] 0"},
    {M_EPS2, -VTOLGEN_R(0.1), VTOLGEN_RT_ERR_EPS_ALPHA, "eps_alpha[1] < 0"},
    {M_EPS3, ZERO, VTOLGEN_RT_ERR_EPS_ALPHA, "eps_alpha[2] 0"},
    {M_DAL, -VTOLGEN_R(0.1), VTOLGEN_RT_ERR_DELTA_ALPHA, "delta_alpha < 0"},
    {M_DR, -VTOLGEN_R(0.1), VTOLGEN_RT_ERR_DELTA_R, "delta_r < 0"},
    {M_DR, nan, VTOLGEN_RT_ERR_DELTA_R, "delta_r NaN"},
    {M_DR, ZERO, VTOLGEN_RT_ERR_DELTA_R, "delta_r 0 (a forgotten [bounds])"},
    {M_DRZ, ZERO, VTOLGEN_RT_ERR_DELTA_RZ, "delta_rz 0 (a forgotten [bounds])"},
    {M_DRZ, -ONE, VTOLGEN_RT_ERR_DELTA_RZ, "delta_rz < 0"},
    {M_DRZ, g, VTOLGEN_RT_ERR_DELTA_RZ, "delta_rz = g"},
    {M_DRZ, inf, VTOLGEN_RT_ERR_DELTA_RZ, "delta_rz Inf"},
    {M_DRZ, nan, VTOLGEN_RT_ERR_DELTA_RZ, "delta_rz NaN"},
    {M_MU, VTOLGEN_R(5.0), VTOLGEN_RT_ERR_MU_D3_BAR, "k1 = 5: mu_d3_bar of (59) >= g"},
    {M_DTMAX, ZERO, VTOLGEN_RT_ERR_DT_MAX, "dt_max 0"},
    {M_DTMAX, inf, VTOLGEN_RT_ERR_DT_MAX, "dt_max Inf"},
    {M_DERIVED, TINY_DELTA, VTOLGEN_RT_ERR_DERIVED, "delta_b tiny: k_alpha (24) overflows"},
    {M_TMIN, -ONE, VTOLGEN_RT_ERR_THRUST_LIMITS, "thrust_min < 0"},
    {M_TMIN, g, VTOLGEN_RT_ERR_THRUST_LIMITS, "thrust_min = m g: cannot descend"},
    {M_TMIN, nan, VTOLGEN_RT_ERR_THRUST_LIMITS, "thrust_min NaN"},
    {M_TMAX, g, VTOLGEN_RT_ERR_THRUST_LIMITS, "thrust_max = m g: cannot climb"},
    {M_TMAX, -ONE, VTOLGEN_RT_ERR_THRUST_LIMITS, "thrust_max < 0"},
    {M_TMAX, nan, VTOLGEN_RT_ERR_THRUST_LIMITS, "thrust_max NaN"},
    {M_TQ, -VTOLGEN_R(0.1), VTOLGEN_RT_ERR_TORQUE_LIMITS, "torque_max < 0"},
    {M_TQ, nan, VTOLGEN_RT_ERR_TORQUE_LIMITS, "torque_max NaN"},
  };
  size_t i;
  for (i = 0; i < sizeof cases / sizeof cases[0]; ++i) {
    vtolgen_rt rt;
    vtolgen_rt_params prm;
    vtolgen_outputs out;
    vtolgen_state x;
    vtolgen_reference ref;
    lcg r = {7UL};
    vtolgen_rt_status st;
    vtolgen_test_params(&prm);
    mutate(&prm, cases[i].id, cases[i].v);
    st = vtolgen_rt_init(&rt, &prm);
    if (!tio_check(c, st == cases[i].st, "init_rejects", cases[i].what)) {
      tio_puts("  got ");
      tio_puts(vtolgen_rt_status_name(st));
      tio_puts("\n");
    }
    sample_state(&r, &x, &ref, ONE);
    tio_check(c, vtolgen_rt_step(&rt, &x, &ref, VTOLGEN_R(0.01), &out) == VTOLGEN_RT_ERR_NOT_INITIALIZED
              && is_fallback(&out, ZERO, ZERO), "init_rejects", "then step: ERR_NOT_INITIALIZED, zero output");
  }
}

static void test_set_params(tio_counts *c)
{
  vtolgen_rt a, b, fresh;
  vtolgen_rt_params prm, bad, tuned;
  vtolgen_state x;
  vtolgen_reference ref;
  vtolgen_outputs oa, ob, of;
  vtolgen_estimates e;
  lcg r = {11UL};
  init_default(&a, &prm);
  init_default(&b, &prm);
  sample_state(&r, &x, &ref, ONE);
  vtolgen_rt_step(&a, &x, &ref, VTOLGEN_R(0.01), &oa);
  vtolgen_rt_step(&b, &x, &ref, VTOLGEN_R(0.01), &ob);
  bad = prm;
  bad.cfg.K_w[1][1] = -ONE;
  tio_check(c, vtolgen_rt_set_params(&a, &bad) == VTOLGEN_RT_ERR_K_W, "set_params", "bad K_w rejected");
  vtolgen_rt_step(&a, &x, &ref, VTOLGEN_R(0.01), &oa);
  vtolgen_rt_step(&b, &x, &ref, VTOLGEN_R(0.01), &ob);
  tio_check(c, memcmp(&oa, &ob, sizeof oa) == 0 && memcmp(&a.est, &b.est, sizeof a.est) == 0,
            "set_params", "after a rejected change: as if never called");
  tuned = prm;
  /* a valid change whatever the default: a softer position gain only lowers mu_d3_bar (59) */
  tuned.cfg.k1 = VTOLGEN_R(0.5) * prm.cfg.k1;
  tuned.cfg.K_q[2][2] = VTOLGEN_R(1.5) * prm.cfg.K_q[2][2];
  tio_check(c, vtolgen_rt_set_params(&a, &tuned) == VTOLGEN_RT_OK, "set_params", "valid change accepted");
  vtolgen_rt_init(&fresh, &tuned);
  vtolgen_rt_get_estimates(&a, &e);
  vtolgen_rt_set_estimates(&fresh, &e);
  vtolgen_rt_step(&a, &x, &ref, VTOLGEN_R(0.01), &oa);
  vtolgen_rt_step(&fresh, &x, &ref, VTOLGEN_R(0.01), &of);
  tio_check(c, memcmp(&oa, &of, sizeof oa) == 0, "set_params", "new gains in force, estimates kept");
  tio_check(c, memcmp(&oa, &ob, sizeof oa) != 0, "set_params", "and they change the output");
}

/* --- the step ------------------------------------------------------------------------------- */

static void test_step_matches_generated(tio_counts *c)
{
  vtolgen_rt rt;
  vtolgen_rt_params prm;
  vtolgen_state x;
  vtolgen_reference ref;
  vtolgen_outputs out, gen;
  vtolgen_estimates e0, e1;
  lcg r = {3UL};
  const vtolgen_real dt = VTOLGEN_R(0.01);
  int k, j, same = 1, euler = 1, mu_ok = 1;
  init_default(&rt, &prm);
  for (k = 0; k < 40; ++k) {
    vtolgen_real mu[3];
    sample_state(&r, &x, &ref, VTOLGEN_R(1.5));
    vtolgen_rt_get_estimates(&rt, &e0);
    vtolgen_rt_mu_d_35(&rt, &x, &ref, mu);
    if (vtolgen_rt_step(&rt, &x, &ref, dt, &out) != VTOLGEN_RT_OK) { same = 0; break; }
    vtolgen_controller(&rt.x, &e0, &ref, &rt.par, &gen);
    same &= memcmp(&out, &gen, sizeof out) == 0;
    mu_ok &= close_rel(mu, gen.mu_d, 3, TOL);
    vtolgen_rt_get_estimates(&rt, &e1);
    for (j = 0; j < 3; ++j) {  /* inside the balls here: the clip is inactive */
      euler &= e1.theta1[j] == e0.theta1[j] + dt * out.theta1_dot[j];
      euler &= e1.theta2[j] == e0.theta2[j] + dt * out.theta2_dot[j];
      euler &= e1.theta3[j] == e0.theta3[j] + dt * out.theta3_dot[j];
    }
  }
  tio_check(c, same, "step", "outputs = vtolgen_controller on the normalized state");
  tio_check(c, euler, "step", "estimates: explicit Euler theta + dt theta_dot");
  tio_check(c, mu_ok, "step", "vtolgen_rt_mu_d_35 = generated mu_d");
}

/* A step that must fail with `expect`, leave the estimates and give the fallback output. */
static void expect_rejected(tio_counts *c, vtolgen_rt *rt, const vtolgen_state *x,
                            const vtolgen_reference *ref, vtolgen_real dt, vtolgen_rt_status expect,
                            const char *what)
{
  vtolgen_estimates before, after;
  vtolgen_outputs out;
  vtolgen_rt_status st;
  vtolgen_rt_get_estimates(rt, &before);
  memset(&out, 0x7f, sizeof out);  /* garbage the step must overwrite */
  st = vtolgen_rt_step(rt, x, ref, dt, &out);
  vtolgen_rt_get_estimates(rt, &after);
  if (!tio_check(c, st == expect, "guards", what)) {
    tio_puts("  got ");
    tio_puts(vtolgen_rt_status_name(st));
    tio_puts("\n");
  }
  tio_check(c, memcmp(&before, &after, sizeof before) == 0, "guards", "estimates untouched");
  tio_check(c, is_fallback(&out, rt->prm.cfg.mass, rt->prm.cfg.gravity) && outputs_finite(&out),
            "guards", "output = hover thrust m g, zero torque");
}

static void test_step_guards(tio_counts *c)
{
  vtolgen_rt rt;
  vtolgen_rt_params prm;
  vtolgen_state x, bad;
  vtolgen_reference ref, badref;
  vtolgen_outputs out, out2;
  vtolgen_estimates e;
  lcg r = {5UL};
  const vtolgen_real nan = (vtolgen_real)NAN, inf = (vtolgen_real)INFINITY;
  size_t i;
  int k;
  init_default(&rt, &prm);
  sample_state(&r, &x, &ref, ONE);
  /* move the estimates off zero so "untouched" means something */
  for (k = 0; k < 5; ++k) vtolgen_rt_step(&rt, &x, &ref, VTOLGEN_R(0.02), &out);

  expect_rejected(c, &rt, &x, &ref, ZERO, VTOLGEN_RT_ERR_DT, "dt = 0");
  expect_rejected(c, &rt, &x, &ref, -VTOLGEN_R(0.01), VTOLGEN_RT_ERR_DT, "dt < 0");
  expect_rejected(c, &rt, &x, &ref, nan, VTOLGEN_RT_ERR_DT, "dt NaN");
  expect_rejected(c, &rt, &x, &ref, inf, VTOLGEN_RT_ERR_DT, "dt Inf");
  expect_rejected(c, &rt, &x, &ref, prm.dt_max * VTOLGEN_R(1.01), VTOLGEN_RT_ERR_DT, "dt > dt_max");
  tio_check(c, vtolgen_rt_step(&rt, &x, &ref, prm.dt_max, &out) == VTOLGEN_RT_OK, "guards", "dt = dt_max ok");

  for (i = 0; i < VTOLGEN_STATE_SIZE; ++i) {
    vtolgen_real *a = (vtolgen_real *)(void *)&bad;
    bad = x;
    a[i] = nan;
    expect_rejected(c, &rt, &bad, &ref, VTOLGEN_R(0.01), VTOLGEN_RT_ERR_STATE, "state component NaN");
    a[i] = i % 2 ? inf : -inf;
    expect_rejected(c, &rt, &bad, &ref, VTOLGEN_R(0.01), VTOLGEN_RT_ERR_STATE, "state component Inf");
    a[i] = VTOLGEN_R(2.0) * VTOLGEN_RT_INPUT_MAX;
    expect_rejected(c, &rt, &bad, &ref, VTOLGEN_R(0.01), VTOLGEN_RT_ERR_STATE, "state component > INPUT_MAX");
  }
  for (i = 0; i < VTOLGEN_REFERENCE_SIZE; ++i) {
    vtolgen_real *a = (vtolgen_real *)(void *)&badref;
    badref = ref;
    a[i] = nan;
    expect_rejected(c, &rt, &x, &badref, VTOLGEN_R(0.01), VTOLGEN_RT_ERR_SETPOINT, "setpoint component NaN");
    a[i] = -inf;
    expect_rejected(c, &rt, &x, &badref, VTOLGEN_R(0.01), VTOLGEN_RT_ERR_SETPOINT, "setpoint component Inf");
  }
  /* quaternion norm: rejected beyond the tolerance, normalized within it */
  bad = x;
  for (k = 0; k < 4; ++k) bad.q[k] *= ONE + VTOLGEN_R(2.0) * VTOLGEN_RT_QUAT_TOL;
  expect_rejected(c, &rt, &bad, &ref, VTOLGEN_R(0.01), VTOLGEN_RT_ERR_QUAT_NORM, "||q|| = 1.002");
  for (k = 0; k < 4; ++k) bad.q[k] = ZERO;
  expect_rejected(c, &rt, &bad, &ref, VTOLGEN_R(0.01), VTOLGEN_RT_ERR_QUAT_NORM, "q = 0");
  bad = x;
  for (k = 0; k < 4; ++k) bad.q[k] *= ONE + VTOLGEN_R(0.5) * VTOLGEN_RT_QUAT_TOL;
  vtolgen_rt_get_estimates(&rt, &e);
  tio_check(c, vtolgen_rt_step(&rt, &bad, &ref, VTOLGEN_R(0.01), &out) == VTOLGEN_RT_OK, "guards",
            "||q|| = 1.0005 accepted");
  vtolgen_rt_set_estimates(&rt, &e);
  vtolgen_rt_step(&rt, &x, &ref, VTOLGEN_R(0.01), &out2);
  {  /* compare all outputs as flat arrays (memcpy: no indexing past a struct member) */
    vtolgen_real fa[VTOLGEN_OUTPUTS_SIZE], fb[VTOLGEN_OUTPUTS_SIZE];
    memcpy(fa, &out, sizeof fa);
    memcpy(fb, &out2, sizeof fb);
    tio_check(c, close_rel(fa, fb, VTOLGEN_OUTPUTS_SIZE, TOL), "guards",
              "and normalized: same outputs as the unit quaternion");
  }
  /* NULL pointers */
  tio_check(c, vtolgen_rt_step(&rt, (const vtolgen_state *)0, &ref, VTOLGEN_R(0.01), &out) == VTOLGEN_RT_ERR_NULL
            && is_fallback(&out, prm.cfg.mass, prm.cfg.gravity), "guards", "NULL state");
  tio_check(c, vtolgen_rt_step(&rt, &x, (const vtolgen_reference *)0, VTOLGEN_R(0.01), &out) == VTOLGEN_RT_ERR_NULL,
            "guards", "NULL setpoint");
  tio_check(c, vtolgen_rt_step(&rt, &x, &ref, VTOLGEN_R(0.01), (vtolgen_outputs *)0) == VTOLGEN_RT_ERR_NULL,
            "guards", "NULL out");
  tio_check(c, vtolgen_rt_step((vtolgen_rt *)0, &x, &ref, VTOLGEN_R(0.01), &out) == VTOLGEN_RT_ERR_NULL
            && is_fallback(&out, ZERO, ZERO), "guards", "NULL self: zero output");
}

/* States on the set L of (13): p = r, v = r', theta1_hat = 0 give mu_d = r''. */
static void test_singularity(tio_counts *c)
{
  vtolgen_rt rt;
  vtolgen_rt_params prm;
  vtolgen_state x;
  vtolgen_reference ref;
  vtolgen_outputs out, gen;
  vtolgen_real g;
  int k;
  init_default(&rt, &prm);
  g = prm.cfg.gravity;
  memset(&x, 0, sizeof x);
  memset(&ref, 0, sizeof ref);
  x.q[0] = ONE;
  for (k = 0; k < 3; ++k) {
    const char *what[3] = {"r'' = (0,0,g): u_t = 0", "r'' = (0,0,2g): c_1 = 0",
                           "r'' = (1e-5 g,0,2g): c_1 ~ 5e-11 g"};
    int gen_bad, flags_clean = 1;
    ref.r_d2[0] = k == 2 ? VTOLGEN_R(1e-5) * g : ZERO;
    ref.r_d2[2] = k == 0 ? g : VTOLGEN_R(2.0) * g;
#ifdef HAVE_FENV
    feclearexcept(FE_ALL_EXCEPT);
#endif
    expect_rejected(c, &rt, &x, &ref, VTOLGEN_R(0.01), VTOLGEN_RT_ERR_SINGULAR, what[k]);
#ifdef HAVE_FENV
    flags_clean = !fetestexcept(FE_DIVBYZERO | FE_INVALID);
#endif
    tio_check(c, flags_clean, "singularity", "reported before any division by zero (fenv)");
    /* what the guard prevents: the generated code alone on this input */
    vtolgen_controller(&x, &rt.est, &ref, &rt.par, &gen);
    gen_bad = !outputs_finite(&gen) || gen.c1 <= VTOLGEN_RT_SINGULAR_TOL * g
              || gen.u_t <= VTOLGEN_RT_SINGULAR_TOL * g;
    tio_check(c, gen_bad, "singularity", "the generated code alone is singular there");
  }
  ref.r_d2[0] = VTOLGEN_R(0.5);  /* c_1 ~ 0.013 g: fine */
  tio_check(c, vtolgen_rt_step(&rt, &x, &ref, VTOLGEN_R(0.01), &out) == VTOLGEN_RT_OK && outputs_finite(&out),
            "singularity", "away from L: OK");
}

/* Gains valid for the paper (positive) but absurd: the generated outputs overflow. */
static void test_output_overflow(tio_counts *c)
{
  vtolgen_rt rt;
  vtolgen_rt_params prm;
  vtolgen_state x;
  vtolgen_reference ref;
  vtolgen_outputs gen;
  lcg r = {9UL};
  vtolgen_test_params(&prm);
  prm.cfg.gamma_theta1 = HUGE_GAIN;
  tio_check(c, vtolgen_rt_init(&rt, &prm) == VTOLGEN_RT_OK, "output_overflow", "huge gamma_theta1 accepted");
  sample_state(&r, &x, &ref, ONE);
  vtolgen_controller(&x, &rt.est, &ref, &rt.par, &gen);
  tio_check(c, !outputs_finite(&gen), "output_overflow", "the generated outputs are not finite");
  expect_rejected(c, &rt, &x, &ref, VTOLGEN_R(0.01), VTOLGEN_RT_ERR_OUTPUT, "ERR_OUTPUT");
}

/* Section 4: ||theta_i|| <= delta_i + eps_alpha[i] after every step, even when dt theta_dot
 * would throw the Euler step far outside (three different margins: each ball its own). */
static void test_clip_keeps_ball(tio_counts *c)
{
  vtolgen_rt rt;
  vtolgen_rt_params prm;
  vtolgen_state x;
  vtolgen_reference ref;
  vtolgen_outputs out;
  vtolgen_estimates e0, e1;
  lcg r = {13UL};
  vtolgen_real radius[3];
  int k, i, j, inside = 1, left = 0, on_sphere = 1, steps = 0;
  vtolgen_test_params(&prm);
  prm.cfg.gamma_theta1 = prm.cfg.gamma_theta2 = VTOLGEN_R(1e4);
  prm.cfg.gamma_theta3 = VTOLGEN_R(1e3);
  prm.dt_max = VTOLGEN_R(0.1);
  prm.cfg.eps_alpha[0] = VTOLGEN_R(0.25);
  prm.cfg.eps_alpha[1] = VTOLGEN_R(0.5);
  prm.cfg.eps_alpha[2] = VTOLGEN_R(0.02);
  vtolgen_rt_init(&rt, &prm);
  radius[0] = prm.cfg.delta_a + prm.cfg.k_theta + prm.cfg.eps_alpha[0];
  radius[1] = prm.cfg.delta_a + prm.cfg.eps_alpha[1];
  radius[2] = prm.cfg.delta_b + prm.cfg.eps_alpha[2];
  for (k = 0; k < 200; ++k) {
    sample_state(&r, &x, &ref, VTOLGEN_R(3.0));
    vtolgen_rt_get_estimates(&rt, &e0);
    if (vtolgen_rt_step(&rt, &x, &ref, VTOLGEN_R(0.1), &out) != VTOLGEN_RT_OK) continue;
    ++steps;
    vtolgen_rt_get_estimates(&rt, &e1);
    for (i = 0; i < 3; ++i) {
      const vtolgen_real *a0 = i == 0 ? e0.theta1 : i == 1 ? e0.theta2 : e0.theta3;
      const vtolgen_real *a1 = i == 0 ? e1.theta1 : i == 1 ? e1.theta2 : e1.theta3;
      const vtolgen_real *d = i == 0 ? out.theta1_dot : i == 1 ? out.theta2_dot : out.theta3_dot;
      vtolgen_real euler[3];
      for (j = 0; j < 3; ++j) euler[j] = a0[j] + VTOLGEN_R(0.1) * d[j];
      inside &= norm3(a1) <= radius[i];
      if (norm3(euler) > radius[i]) {
        ++left;
        on_sphere &= norm3(a1) >= radius[i] * (ONE - VTOLGEN_R(16.0) * VTOLGEN_RT_CLIP_SHRINK);
      }
    }
  }
  tio_check(c, steps >= 190, "clip", "steps ran");
  tio_check(c, left >= 100, "clip", "plain Euler would have left the ball (the test bites)");
  tio_check(c, inside, "clip", "||theta_i|| <= delta_i + eps_alpha after every step");
  tio_check(c, on_sphere, "clip", "a clipped estimate lies on the sphere (radial projection)");
}

static void test_two_instances(tio_counts *c)
{
  vtolgen_rt a, b, a2, b2;
  vtolgen_rt_params pa, pb;
  vtolgen_state xa[30], xb[30];
  vtolgen_reference ra[30], rb[30];
  vtolgen_outputs oa[30], ob[30], o;
  lcg r = {17UL};
  int k, same = 1, differ = 0;
  init_default(&a, &pa);
  pb = pa;
  pb.cfg.k1 = VTOLGEN_R(1.5);
  pb.cfg.mass = VTOLGEN_R(1.3);
  vtolgen_rt_init(&b, &pb);
  vtolgen_rt_init(&a2, &pa);
  vtolgen_rt_init(&b2, &pb);
  for (k = 0; k < 30; ++k) {
    sample_state(&r, &xa[k], &ra[k], ONE);
    sample_state(&r, &xb[k], &rb[k], ONE);
  }
  for (k = 0; k < 30; ++k) {  /* interleaved */
    vtolgen_rt_step(&a, &xa[k], &ra[k], VTOLGEN_R(0.02), &oa[k]);
    vtolgen_rt_step(&b, &xb[k], &rb[k], VTOLGEN_R(0.02), &ob[k]);
  }
  for (k = 0; k < 30; ++k) {  /* each alone */
    vtolgen_rt_step(&a2, &xa[k], &ra[k], VTOLGEN_R(0.02), &o);
    same &= memcmp(&o, &oa[k], sizeof o) == 0;
  }
  for (k = 0; k < 30; ++k) {
    vtolgen_rt_step(&b2, &xb[k], &rb[k], VTOLGEN_R(0.02), &o);
    same &= memcmp(&o, &ob[k], sizeof o) == 0;
    differ |= memcmp(&oa[k], &ob[k], sizeof o) != 0;
  }
  tio_check(c, same && memcmp(&a.est, &a2.est, sizeof a.est) == 0 && memcmp(&b.est, &b2.est, sizeof b.est) == 0,
            "two_instances", "interleaved = each alone (no shared state)");
  tio_check(c, differ, "two_instances", "and the two differ");
}

static void test_estimates_api(tio_counts *c)
{
  vtolgen_rt rt;
  vtolgen_rt_params prm;
  vtolgen_estimates e, got, z;
  int j;
  init_default(&rt, &prm);
  memset(&z, 0, sizeof z);
  for (j = 0; j < 3; ++j) {
    e.theta1[j] = VTOLGEN_R(100.0);
    e.theta2[j] = -VTOLGEN_R(0.5) * (vtolgen_real)j;
    e.theta3[j] = VTOLGEN_R(0.01);
  }
  tio_check(c, vtolgen_rt_set_estimates(&rt, &e) == VTOLGEN_RT_OK, "estimates", "set");
  vtolgen_rt_get_estimates(&rt, &got);
  tio_check(c, norm3(got.theta1) <= prm.cfg.delta_a + prm.cfg.k_theta + prm.cfg.eps_alpha[0]
            && norm3(got.theta1) > prm.cfg.delta_a + prm.cfg.k_theta, "estimates", "outside: clipped onto the sphere");
  tio_check(c, memcmp(got.theta2, e.theta2, sizeof e.theta2) == 0
            && memcmp(got.theta3, e.theta3, sizeof e.theta3) == 0, "estimates", "inside: kept");
  {  /* huge vectors (the fuzz reproducer verify/reliability/fuzz/crashes/clip_denormal_scale): small
      * balls, components near the largest finite value, one and three of them */
    vtolgen_rt small;
    vtolgen_rt_params sp = prm;
    vtolgen_estimates h, hg;
    vtolgen_real r2;
    int ok = 1, t;
    sp.cfg.delta_a = VTOLGEN_R(0.03125);
    sp.cfg.eps_alpha[0] = sp.cfg.eps_alpha[1] = sp.cfg.eps_alpha[2] = VTOLGEN_R(0.009375);
    sp.cfg.k_theta = VTOLGEN_R(0.0625);
    r2 = sp.cfg.delta_a + sp.cfg.eps_alpha[1];
    ok &= vtolgen_rt_init(&small, &sp) == VTOLGEN_RT_OK;
    for (t = 0; t < 2; ++t) {
      memset(&h, 0, sizeof h);
      h.theta2[0] = HUGE_GAIN * VTOLGEN_R(2.0) * (ONE - VTOLGEN_R(1e-6));
      if (t) { h.theta2[1] = h.theta2[0]; h.theta2[2] = -h.theta2[0]; }
      ok &= vtolgen_rt_set_estimates(&small, &h) == VTOLGEN_RT_OK;
      vtolgen_rt_get_estimates(&small, &hg);
      ok &= norm3(hg.theta2) <= r2 && norm3(hg.theta2) >= r2 * (ONE - VTOLGEN_R(16.0) * VTOLGEN_RT_CLIP_SHRINK);
      ok &= t == 0 || (hg.theta2[0] == hg.theta2[1] && hg.theta2[0] == -hg.theta2[2]);
    }
    tio_check(c, ok, "estimates", "huge vectors: clipped onto the sphere, direction kept");
  }
  e.theta3[1] = (vtolgen_real)NAN;
  tio_check(c, vtolgen_rt_set_estimates(&rt, &e) == VTOLGEN_RT_ERR_ESTIMATES, "estimates", "NaN rejected");
  vtolgen_rt_get_estimates(&rt, &e);
  tio_check(c, memcmp(&e, &got, sizeof e) == 0, "estimates", "and nothing changed");
  tio_check(c, vtolgen_rt_reset(&rt) == VTOLGEN_RT_OK, "estimates", "reset");
  vtolgen_rt_get_estimates(&rt, &e);
  tio_check(c, memcmp(&e, &z, sizeof e) == 0, "estimates", "reset: zero");
}

/* --- the length unit (extension beyond the paper; vtolgen_units.h) ------------------------- */

static void test_units(tio_counts *c)
{
  vtolgen_rt si, one, half;
  vtolgen_rt_params prm, p1, ph;
  vtolgen_state x;
  vtolgen_reference ref;
  vtolgen_outputs a, b;
  vtolgen_estimates e, got, before;
  vtolgen_real mu[3], pt[3], vt[3], zp[3], zv[3], hc = VTOLGEN_R(0.5);
  lcg g = {7UL};
  int i, ok_one = 1, ok_mu = 1;
  init_default(&si, &prm);
  tio_check(c, vtolgen_units_params(&prm, ONE, &p1) == VTOLGEN_RT_OK
            && memcmp(&p1, &prm, sizeof prm) == 0, "units", "c = 1: the parameters unchanged");
  tio_check(c, vtolgen_units_params(&prm, hc, &ph) == VTOLGEN_RT_OK
            && ph.cfg.gravity == prm.cfg.gravity / hc && ph.cfg.K_w[0][0] == prm.cfg.K_w[0][0] / (hc * hc)
            && ph.cfg.k1 == prm.cfg.k1 && ph.delta_rz == prm.delta_rz / hc, "units", "c = 1/2: converted");
  tio_check(c, vtolgen_rt_init(&one, &p1) == VTOLGEN_RT_OK && vtolgen_rt_init(&half, &ph) == VTOLGEN_RT_OK,
            "units", "init in the unit");
  for (i = 0; i < 20; ++i) {
    vtolgen_real w, r;
    int j;
    sample_state(&g, &x, &ref, VTOLGEN_R(0.5));
    ok_one &= vtolgen_rt_step(&si, &x, &ref, VTOLGEN_R(0.002), &a) == VTOLGEN_RT_OK
              && vtolgen_units_step(&one, ONE, &x, &ref, VTOLGEN_R(0.002), &b) == VTOLGEN_RT_OK
              && memcmp(&a, &b, sizeof a) == 0;
    /* (35) in the unit c, back in SI: r'' - theta1_hat - K_p c z(p~/c) - K_v c z(v~/c) */
    vtolgen_rt_get_estimates(&si, &e);
    vtolgen_units_set_estimates(&half, hc, &e);
    vtolgen_units_get_estimates(&half, hc, &got);
    {
      /* vtolgen_units_mu_d_35 is the runtime's own (35) between the unit's conversions */
      vtolgen_state xs = x;
      vtolgen_reference rs = ref;
      vtolgen_real mu_c[3];
      vtolgen_units_state_in(hc, xs.p, xs.v);
      vtolgen_units_reference_in(hc, &rs);
      vtolgen_rt_mu_d_35(&half, &xs, &rs, mu_c);
      ok_mu &= vtolgen_units_mu_d_35(&half, hc, &x, &ref, mu) == VTOLGEN_RT_OK;
      for (j = 0; j < 3; ++j) ok_mu &= mu[j] == hc * mu_c[j];
    }
    for (j = 0; j < 3; ++j) {
      pt[j] = (x.p[j] - ref.r[j]) / hc;
      vt[j] = (x.v[j] - ref.r_d1[j]) / hc;
    }
    r = ONE / VTOLGEN_SQRT(ONE + pt[0] * pt[0] + pt[1] * pt[1] + pt[2] * pt[2]);
    w = ONE / VTOLGEN_SQRT(ONE + vt[0] * vt[0] + vt[1] * vt[1] + vt[2] * vt[2]);
    for (j = 0; j < 3; ++j) {
      zp[j] = hc * pt[j] * r;
      zv[j] = hc * vt[j] * w;
    }
    for (j = 0; j < 3; ++j) {
      vtolgen_real want = ref.r_d2[j] - got.theta1[j]
                          - (si.par.K_p[j][0] * zp[0] + si.par.K_p[j][1] * zp[1] + si.par.K_p[j][2] * zp[2])
                          - si.par.K_v * zv[j];
      ok_mu &= VTOLGEN_FABS(mu[j] - want) <= TOL * (ONE + VTOLGEN_FABS(want));
    }
  }
  tio_check(c, ok_one, "units", "c = 1: vtolgen_units_step is vtolgen_rt_step, bit for bit");
  tio_check(c, ok_mu, "units", "c = 1/2: mu_d (vtolgen_units_mu_d_35, SI) is the saturation of width c");
  {
    vtolgen_real keep[3] = {ONE, ONE, ONE};
    tio_check(c, vtolgen_units_mu_d_35(&half, (vtolgen_real)NAN, &x, &ref, keep) == VTOLGEN_RT_ERR_LENGTH_UNIT
              && vtolgen_units_mu_d_35(&half, hc, NULL, &ref, keep) == VTOLGEN_RT_ERR_NULL
              && vtolgen_units_mu_d_35(NULL, hc, &x, &ref, keep) == VTOLGEN_RT_ERR_NULL
              && keep[0] == ONE && keep[1] == ONE && keep[2] == ONE,
              "units", "vtolgen_units_mu_d_35 refuses a bad unit or a NULL, mu_d untouched");
  }
  vtolgen_units_get_estimates(&half, hc, &before);
  tio_check(c, vtolgen_units_step(&half, (vtolgen_real)NAN, &x, &ref, VTOLGEN_R(0.002), &a)
            == VTOLGEN_RT_ERR_LENGTH_UNIT, "units", "a bad unit refused");
  vtolgen_units_get_estimates(&half, hc, &got);
  tio_check(c, memcmp(&got, &before, sizeof got) == 0
            && vtolgen_units_set_estimates(&half, ZERO, &e) == VTOLGEN_RT_ERR_LENGTH_UNIT
            && vtolgen_units_params(&prm, -ONE, &p1) == VTOLGEN_RT_ERR_LENGTH_UNIT
            && vtolgen_units_params(NULL, ONE, &p1) == VTOLGEN_RT_ERR_NULL,
            "units", "and nothing changed");
  {
    /* in place (si == out) as into another struct; a refused unit leaves out as it was */
    vtolgen_rt_params inplace = prm, kept = ph;
    tio_check(c, vtolgen_units_params(&inplace, hc, &inplace) == VTOLGEN_RT_OK
              && memcmp(&inplace, &ph, sizeof ph) == 0
              && vtolgen_units_params(&prm, (vtolgen_real)NAN, &ph) == VTOLGEN_RT_ERR_LENGTH_UNIT
              && memcmp(&kept, &ph, sizeof ph) == 0,
              "units", "converted in place alike; out untouched when refused");
  }
  {
    /* c and c^2 both scale: a c whose square underflows or overflows the precision */
#ifdef VTOLGEN_FLOAT
    const vtolgen_real tiny = VTOLGEN_R(1e-20), huge = VTOLGEN_R(1e20);
#else
    const vtolgen_real tiny = 1e-170, huge = 1e170;
#endif
    tio_check(c, vtolgen_units_check(tiny) == VTOLGEN_RT_ERR_LENGTH_UNIT
              && vtolgen_units_check(huge) == VTOLGEN_RT_ERR_LENGTH_UNIT
              && vtolgen_units_params(&prm, tiny, &p1) == VTOLGEN_RT_ERR_LENGTH_UNIT
              && vtolgen_units_check(VTOLGEN_R(1e-3)) == VTOLGEN_RT_OK,
              "units", "a unit whose square is not a normal number refused");
  }
}

/* --- actuator limits (extension beyond the paper; header section 8) ------------------------- */

static void test_actuator_limits(tio_counts *c)
{
  vtolgen_rt off, inf_off, lim;
  vtolgen_rt_params prm, pinf, plim;
  vtolgen_state x;
  vtolgen_reference ref;
  vtolgen_outputs o_off, o_inf, o_lim;
  vtolgen_estimates e_off, e_lim;
  lcg r = {29UL};
  const vtolgen_real inf = (vtolgen_real)INFINITY;
  int k, i, same = 1, clamped = 1, demand = 1, flags = 1, est_same = 1, est_moved = 0;
  int saw_sat = 0, saw_free = 0;
  init_default(&off, &prm);
  pinf = prm;
  pinf.thrust_max = inf;
  pinf.torque_max[0] = pinf.torque_max[1] = pinf.torque_max[2] = inf;
  tio_check(c, vtolgen_rt_init(&inf_off, &pinf) == VTOLGEN_RT_OK, "limits", "+Inf limits accepted (off)");
  plim = prm;
  plim.thrust_min = VTOLGEN_R(0.5) * prm.cfg.mass * prm.cfg.gravity;
  plim.thrust_max = VTOLGEN_R(1.2) * prm.cfg.mass * prm.cfg.gravity;
  plim.torque_max[0] = VTOLGEN_R(0.6);
  plim.torque_max[1] = VTOLGEN_R(0.8);
  plim.torque_max[2] = VTOLGEN_R(0.3);
  tio_check(c, vtolgen_rt_init(&lim, &plim) == VTOLGEN_RT_OK, "limits", "limits accepted");
  for (k = 0; k < 200; ++k) {
    unsigned m, expect = 0u;
    sample_state(&r, &x, &ref, k % 2 ? VTOLGEN_R(3.0) : VTOLGEN_R(0.05));
    /* the same estimates in both objects before the step: the outputs then differ only by
     * the clamp */
    vtolgen_rt_get_estimates(&lim, &e_lim);
    vtolgen_rt_set_estimates(&off, &e_lim);
    vtolgen_rt_set_estimates(&inf_off, &e_lim);
    if (vtolgen_rt_step(&off, &x, &ref, VTOLGEN_R(0.01), &o_off) != VTOLGEN_RT_OK) continue;
    vtolgen_rt_step(&inf_off, &x, &ref, VTOLGEN_R(0.01), &o_inf);
    same &= memcmp(&o_off, &o_inf, sizeof o_off) == 0 && vtolgen_rt_saturation(&off) == 0u
            && vtolgen_rt_saturation(&inf_off) == 0u;
    if (!tio_check(c, vtolgen_rt_step(&lim, &x, &ref, VTOLGEN_R(0.01), &o_lim) == VTOLGEN_RT_OK,
                   "limits", "a saturated step is OK (not an error)")) break;
    m = vtolgen_rt_saturation(&lim);
    /* the demand is the unlimited output, bit for bit */
    demand &= lim.thrust_demand == o_off.thrust;
    for (i = 0; i < 3; ++i) demand &= lim.torque_demand[i] == o_off.torque[i];
    /* applied = clamp(demand), each flag set exactly when its clamp acted */
    if (o_off.thrust < plim.thrust_min) expect |= VTOLGEN_RT_SAT_THRUST_LOW;
    if (o_off.thrust > plim.thrust_max) expect |= VTOLGEN_RT_SAT_THRUST_HIGH;
    clamped &= o_lim.thrust == VTOLGEN_FMIN(VTOLGEN_FMAX(o_off.thrust, plim.thrust_min), plim.thrust_max);
    for (i = 0; i < 3; ++i) {
      if (VTOLGEN_FABS(o_off.torque[i]) > plim.torque_max[i]) expect |= VTOLGEN_RT_SAT_TORQUE_X << i;
      clamped &= o_lim.torque[i] == VTOLGEN_FMIN(VTOLGEN_FMAX(o_off.torque[i], -plim.torque_max[i]),
                                             plim.torque_max[i]);
    }
    flags &= m == expect;
    saw_sat |= m != 0u;
    saw_free |= m == 0u;
    /* every other output is the controller's */
    o_lim.thrust = o_off.thrust;
    for (i = 0; i < 3; ++i) o_lim.torque[i] = o_off.torque[i];
    same &= memcmp(&o_lim, &o_off, sizeof o_off) == 0;
    /* section 8: a saturated step holds the estimates, a free one is the paper's update */
    {
      vtolgen_estimates before = e_lim;
      vtolgen_rt_get_estimates(&off, &e_off);
      vtolgen_rt_get_estimates(&lim, &e_lim);
      est_same &= memcmp(m ? &before : &e_off, &e_lim, sizeof e_off) == 0;
      est_moved |= m == 0u && memcmp(&before, &e_lim, sizeof e_lim) != 0;
    }
  }
  tio_check(c, same, "limits", "off (0 or +Inf): the paper's law bit for bit; on: only thrust/torque change");
  tio_check(c, demand, "limits", "thrust_demand / torque_demand = the unlimited output");
  tio_check(c, clamped, "limits", "applied = demand clamped to the range and the box");
  tio_check(c, flags, "limits", "VTOLGEN_RT_SAT_* set exactly when a clamp acted");
  tio_check(c, saw_sat && saw_free, "limits", "the samples include saturated and free steps");
  tio_check(c, est_same && est_moved, "limits", "estimates: held while saturated, updated otherwise (section 8)");
  /* an error step clears the flags */
  x.q[0] = VTOLGEN_R(2.0);
  tio_check(c, vtolgen_rt_step(&lim, &x, &ref, VTOLGEN_R(0.01), &o_lim) == VTOLGEN_RT_ERR_QUAT_NORM
            && vtolgen_rt_saturation(&lim) == 0u, "limits", "error status: saturation 0");
  tio_check(c, vtolgen_rt_saturation((const vtolgen_rt *)0) == 0u, "limits", "NULL: 0");
}

static void test_status_names(tio_counts *c)
{
  int codes[128], n = 0, i, j, ok = 1;
  for (i = 0; i < 128; ++i)
    if (strcmp(vtolgen_rt_status_name((vtolgen_rt_status)i), "UNKNOWN") != 0) codes[n++] = i;
  for (i = 0; i < n; ++i)
    for (j = i + 1; j < n; ++j)
      ok &= strcmp(vtolgen_rt_status_name((vtolgen_rt_status)codes[i]), vtolgen_rt_status_name((vtolgen_rt_status)codes[j])) != 0;
  tio_check(c, n == 37, "status_names", "every code has a name");
  tio_check(c, ok, "status_names", "all distinct");
  tio_check(c, strcmp(vtolgen_rt_status_name((vtolgen_rt_status)999), "UNKNOWN") == 0, "status_names", "unknown");
}

/* --- frames ------------------------------------------------------------------------------- */

/* body -> world rotation matrix of a scalar-first unit quaternion: R^T of the paper */
static void body_to_world(const vtolgen_real q[4], vtolgen_real M[3][3])
{
  vtolgen_real w = q[0], x = q[1], y = q[2], z = q[3];
  M[0][0] = ONE - VTOLGEN_R(2.0) * (y * y + z * z);
  M[0][1] = VTOLGEN_R(2.0) * (x * y - w * z);
  M[0][2] = VTOLGEN_R(2.0) * (x * z + w * y);
  M[1][0] = VTOLGEN_R(2.0) * (x * y + w * z);
  M[1][1] = ONE - VTOLGEN_R(2.0) * (x * x + z * z);
  M[1][2] = VTOLGEN_R(2.0) * (y * z - w * x);
  M[2][0] = VTOLGEN_R(2.0) * (x * z - w * y);
  M[2][1] = VTOLGEN_R(2.0) * (y * z + w * x);
  M[2][2] = ONE - VTOLGEN_R(2.0) * (x * x + y * y);
}

/* o = M v, M row-major 3x3 given by its first element */
static void matvec(const vtolgen_real *M, const vtolgen_real v[3], vtolgen_real o[3])
{
  int i;
  for (i = 0; i < 3; ++i) o[i] = M[3 * i] * v[0] + M[3 * i + 1] * v[1] + M[3 * i + 2] * v[2];
}

static void test_frames(tio_counts *c)
{
  /* A = NED <- ENU, B = FLU <- FRD, as matrices (independent of the adapter's quaternions) */
  const vtolgen_real A[3][3] = {{ZERO, ONE, ZERO}, {ONE, ZERO, ZERO}, {ZERO, ZERO, -ONE}};
  const vtolgen_real B[3][3] = {{ONE, ZERO, ZERO}, {ZERO, -ONE, ZERO}, {ZERO, ZERO, -ONE}};
  vtolgen_rt rt, rt2;
  vtolgen_rt_params prm;
  lcg r = {19UL};
  int k, i, j, rot_ok = 1, vec_ok = 1, trip_ok = 1, cmd_ok = 1, n_ok = 0;
  init_default(&rt, &prm);
  init_default(&rt2, &prm);
  for (k = 0; k < 50; ++k) {
    vtolgen_state ned, x_ned, back_ned;
    vtolgen_reference ref_enu, ref_ned;
    vtolgen_state_enu_flu enu, back;
    vtolgen_command_flu cmd;
    vtolgen_outputs o_enu, o_ned;
    vtolgen_real Rel[3][3], Rnf[3][3], expect[3][3], sq[4], t[3], w1[3], w2[3], wf[3];
    sample_state(&r, &x_ned, &ref_ned, ONE);
    /* an ENU/FLU state: random, scalar-last quaternion */
    for (i = 0; i < 3; ++i) {
      enu.p[i] = x_ned.p[i];
      enu.v[i] = x_ned.v[i];
      enu.omega[i] = x_ned.omega[i];
    }
    enu.q[0] = x_ned.q[1]; enu.q[1] = x_ned.q[2]; enu.q[2] = x_ned.q[3]; enu.q[3] = x_ned.q[0];
    vtolgen_frames_state_from_enu_flu(&enu, &ned);
    sq[0] = enu.q[3]; sq[1] = enu.q[0]; sq[2] = enu.q[1]; sq[3] = enu.q[2];
    body_to_world(sq, Rel);
    body_to_world(ned.q, Rnf);
    for (i = 0; i < 3; ++i)  /* expect = A Rel B */
      for (j = 0; j < 3; ++j)
        expect[i][j] = A[i][0] * (Rel[0][0] * B[0][j] + Rel[0][1] * B[1][j] + Rel[0][2] * B[2][j])
                     + A[i][1] * (Rel[1][0] * B[0][j] + Rel[1][1] * B[1][j] + Rel[1][2] * B[2][j])
                     + A[i][2] * (Rel[2][0] * B[0][j] + Rel[2][1] * B[1][j] + Rel[2][2] * B[2][j]);
    rot_ok &= close_rel(&Rnf[0][0], &expect[0][0], 9, TOL);
    matvec(&A[0][0], enu.p, t);
    vec_ok &= close_rel(ned.p, t, 3, TOL);
    matvec(&A[0][0], enu.v, t);
    vec_ok &= close_rel(ned.v, t, 3, TOL);
    matvec(&B[0][0], enu.omega, t);  /* B is its own inverse: FRD <- FLU */
    vec_ok &= close_rel(ned.omega, t, 3, TOL);
    vtolgen_frames_state_to_enu_flu(&ned, &back);
    trip_ok &= close_rel(back.q, enu.q, 4, TOL) && close_rel(back.p, enu.p, 3, TOL)
               && close_rel(back.omega, enu.omega, 3, TOL);
    vtolgen_frames_state_from_enu_flu(&back, &back_ned);
    trip_ok &= close_rel(back_ned.q, ned.q, 4, TOL);
    /* the step through the adapter = the NED step on the mapped inputs; the torque is the same
     * physical vector: world ENU (Rel u_FLU) mapped by A equals world NED (Rnf u_FRD) */
    for (i = 0; i < 3; ++i) {
      ref_enu.r[i] = ref_ned.r[i];
      ref_enu.r_d1[i] = ref_ned.r_d1[i];
      ref_enu.r_d2[i] = ref_ned.r_d2[i];
      ref_enu.r_d3[i] = ref_ned.r_d3[i];
      ref_enu.r_d4[i] = ref_ned.r_d4[i];
    }
    ref_enu.psi = ref_ned.psi;
    ref_enu.psi_d1 = ref_ned.psi_d1;
    ref_enu.psi_d2 = ref_ned.psi_d2;
    if (vtolgen_rt_step_enu_flu(&rt, &enu, &ref_enu, VTOLGEN_R(0.01), &cmd, &o_enu) != VTOLGEN_RT_OK) continue;
    vtolgen_frames_reference_from_enu(&ref_enu, &ref_ned);
    vtolgen_rt_step(&rt2, &ned, &ref_ned, VTOLGEN_R(0.01), &o_ned);
    ++n_ok;
    matvec(&Rel[0][0], cmd.torque, w1);
    matvec(&A[0][0], w1, w2);
    matvec(&Rnf[0][0], o_ned.torque, wf);
    cmd_ok &= cmd.thrust == o_ned.thrust && memcmp(&o_enu, &o_ned, sizeof o_ned) == 0
              && close_rel(w2, wf, 3, TOL);
  }
  tio_check(c, rot_ok, "frames", "attitude: R_NED<-FRD = A R_ENU<-FLU B");
  tio_check(c, vec_ok, "frames", "p, v (ENU -> NED), omega (FLU -> FRD)");
  tio_check(c, trip_ok, "frames", "round trip ENU -> NED -> ENU");
  tio_check(c, n_ok == 50 && cmd_ok, "frames", "step_enu_flu: same thrust, same physical torque");
  {
    vtolgen_state_enu_flu level;
    vtolgen_state ned;
    const vtolgen_real s = VTOLGEN_R(0.70710678118654752440);
    vtolgen_real e[4];
    memset(&level, 0, sizeof level);
    level.q[3] = ONE;  /* identity, scalar last: level, body x = east */
    vtolgen_frames_state_from_enu_flu(&level, &ned);
    e[0] = s; e[1] = ZERO; e[2] = ZERO; e[3] = s;  /* yaw +90 deg about NED down */
    tio_check(c, close_rel(ned.q, e, 4, TOL), "frames", "level facing east = yaw +90 deg in NED");
  }
  {  /* heading (extension): an ENU user at identity attitude, at rest on a hover setpoint,
      * asking for its current heading (psi_ENU = 0, facing east) gets zero yaw torque; the
      * paper's fixed heading (psi_NED = 0, north) would command a yaw of -90 deg */
    vtolgen_state_enu_flu level;
    vtolgen_reference sp, sp_ned, back;
    vtolgen_command_flu cmd;
    vtolgen_outputs o;
    vtolgen_real yaw_own, yaw_north;
    memset(&level, 0, sizeof level);
    memset(&sp, 0, sizeof sp);
    level.q[3] = ONE;
    level.p[2] = sp.r[2] = VTOLGEN_R(1.5);
    init_default(&rt, &prm);
    vtolgen_rt_step_enu_flu(&rt, &level, &sp, VTOLGEN_R(0.002), &cmd, &o);
    yaw_own = cmd.torque[2];
    tio_check(c, VTOLGEN_FABS(o.q_tilde[3]) <= VTOLGEN_R(1e-6) && VTOLGEN_FABS(yaw_own) <= VTOLGEN_R(1e-5),
              "frames", "ENU identity, psi_ENU = 0: zero heading error, ~zero yaw torque");
    sp.psi = VTOLGEN_FRAMES_PSI0_ENU;  /* ENU heading pi/2 = NED heading 0 (north) */
    init_default(&rt, &prm);
    vtolgen_rt_step_enu_flu(&rt, &level, &sp, VTOLGEN_R(0.002), &cmd, &o);
    yaw_north = cmd.torque[2];
    tio_check(c, VTOLGEN_FABS(yaw_north) > VTOLGEN_R(0.1) && yaw_north > ZERO,
              "frames", "ENU heading north (pi/2): turns left (+FLU z) with a sizeable torque");
    sp.psi = VTOLGEN_R(0.7); sp.psi_d1 = VTOLGEN_R(0.3); sp.psi_d2 = VTOLGEN_R(-0.2);
    vtolgen_frames_reference_from_enu(&sp, &sp_ned);
    vtolgen_frames_heading_z_up(VTOLGEN_FRAMES_PSI0_ENU, &sp_ned, &back);
    tio_check(c, VTOLGEN_FABS(sp_ned.psi - (VTOLGEN_FRAMES_PSI0_ENU - VTOLGEN_R(0.7))) <= TOL
              && sp_ned.psi_d1 == -sp.psi_d1 && sp_ned.psi_d2 == -sp.psi_d2
              && VTOLGEN_FABS(back.psi - sp.psi) <= TOL && back.psi_d1 == sp.psi_d1,
              "frames", "heading ENU -> NED: pi/2 - psi, rates negated, its own inverse");
  }
}

/* --- hemisphere choice (extension, header section 9) ----------------------------------------- */

static void negate_q(vtolgen_state *x)
{
  int i;
  for (i = 0; i < 4; ++i) x->q[i] = -x->q[i];
}

static void test_hemisphere(tio_counts *c)
{
  vtolgen_rt a, b, p;
  vtolgen_rt_params prm;
  vtolgen_state x, xm;
  vtolgen_reference ref;
  vtolgen_outputs oa, ob, op;
  vtolgen_real h, q0;
  lcg r = {23UL};
  int k, same = 1, n_out = 0, n_in = 0, opposite = 1, qt_ok = 1, bad = 1;
  init_default(&p, &prm);
  vtolgen_rt_set_hemisphere(&p, VTOLGEN_RT_DELTA_H_PAPER);
  tio_check(c, p.delta_h == VTOLGEN_RT_DELTA_H_PAPER, "hemisphere", "paper's law selectable");
  for (k = 0; k < 200; ++k) {
    /* any attitude, either sign; fresh objects (h = +1), the same estimates (zero) */
    sample_state(&r, &x, &ref, ONE);
    x.q[0] = VTOLGEN_R(3.0) * lcg_uniform(&r) * x.q[0];
    {
      vtolgen_real n = VTOLGEN_SQRT(x.q[0] * x.q[0] + x.q[1] * x.q[1] + x.q[2] * x.q[2] + x.q[3] * x.q[3]);
      int i;
      for (i = 0; i < 4; ++i) x.q[i] /= n;
    }
    xm = x;
    negate_q(&xm);
    init_default(&a, &prm);
    init_default(&b, &prm);
    vtolgen_rt_reset(&p);
    if (vtolgen_rt_step(&a, &x, &ref, VTOLGEN_R(0.01), &oa) != VTOLGEN_RT_OK
        || vtolgen_rt_step(&b, &xm, &ref, VTOLGEN_R(0.01), &ob) != VTOLGEN_RT_OK
        || vtolgen_rt_step(&p, &x, &ref, VTOLGEN_R(0.01), &op) != VTOLGEN_RT_OK) continue;
    qt_ok &= oa.q_tilde[0] >= -a.delta_h && ob.q_tilde[0] >= -b.delta_h;
    q0 = op.q_tilde[0];  /* q~0 of Q itself (paper's law: h = +1) */
    if (VTOLGEN_FABS(q0) > VTOLGEN_RT_DELTA_H_DEFAULT) {  /* outside the hysteresis band */
      ++n_out;
      same &= memcmp(&oa, &ob, sizeof oa) == 0 && memcmp(&a.est, &b.est, sizeof a.est) == 0;
    } else {
      ++n_in;  /* inside: both keep h = +1, two valid answers (hysteresis) */
      same &= a.hemisphere == ONE && b.hemisphere == ONE;
    }
  }
  tio_check(c, n_out > 100 && n_in > 10, "hemisphere", "states on both sides of the band");
  tio_check(c, same, "hemisphere", "q and -q: identical outputs and estimates once settled");
  tio_check(c, qt_ok, "hemisphere", "every output has q~0 >= -delta_h");
  /* the paper's law is odd in the sign: q and -q give different torques */
  init_default(&a, &prm);
  vtolgen_rt_set_hemisphere(&a, VTOLGEN_RT_DELTA_H_PAPER);
  init_default(&b, &prm);
  vtolgen_rt_set_hemisphere(&b, VTOLGEN_RT_DELTA_H_PAPER);
  sample_state(&r, &x, &ref, ONE);
  xm = x;
  negate_q(&xm);
  vtolgen_rt_step(&a, &x, &ref, VTOLGEN_R(0.01), &oa);
  vtolgen_rt_step(&b, &xm, &ref, VTOLGEN_R(0.01), &ob);
  opposite = memcmp(&oa.torque, &ob.torque, sizeof oa.torque) != 0 && oa.q_tilde[0] == -ob.q_tilde[0];
  tio_check(c, opposite, "hemisphere", "paper's law: q and -q give other torques (the contrast)");
  /* a mid-run sign flip of the measured quaternion changes nothing: a smooth attitude
   * sequence, fed as is to a and with its sign flipped from step 30 on to b */
  init_default(&a, &prm);
  init_default(&b, &prm);
  sample_state(&r, &x, &ref, VTOLGEN_R(0.5));
  for (k = 0; k < 80; ++k) {
    vtolgen_real ang = VTOLGEN_R(0.01) * (vtolgen_real)k, n;
    int i;
    x.q[1] += ang * VTOLGEN_R(0.01);
    x.q[3] -= ang * VTOLGEN_R(0.005);
    n = VTOLGEN_SQRT(x.q[0] * x.q[0] + x.q[1] * x.q[1] + x.q[2] * x.q[2] + x.q[3] * x.q[3]);
    for (i = 0; i < 4; ++i) x.q[i] /= n;
    xm = x;
    if (k >= 30) negate_q(&xm);
    vtolgen_rt_step(&a, &x, &ref, VTOLGEN_R(0.002), &oa);
    vtolgen_rt_step(&b, &xm, &ref, VTOLGEN_R(0.002), &ob);
    same &= memcmp(&oa, &ob, sizeof oa) == 0 && memcmp(&a.est, &b.est, sizeof a.est) == 0;
  }
  vtolgen_rt_get_hemisphere(&b, &h);
  tio_check(c, same && h == -ONE && oa.q_tilde[0] > VTOLGEN_RT_DELTA_H_DEFAULT, "hemisphere",
            "sign flip mid-run: outputs and estimates unchanged, h = -1 after");
  /* delta_h validation */
  init_default(&a, &prm);
  bad &= vtolgen_rt_set_hemisphere(&a, ZERO) == VTOLGEN_RT_ERR_DELTA_H;
  bad &= vtolgen_rt_set_hemisphere(&a, -VTOLGEN_R(0.1)) == VTOLGEN_RT_ERR_DELTA_H;
  bad &= vtolgen_rt_set_hemisphere(&a, VTOLGEN_R(1.5)) == VTOLGEN_RT_ERR_DELTA_H;
  bad &= vtolgen_rt_set_hemisphere(&a, (vtolgen_real)NAN) == VTOLGEN_RT_ERR_DELTA_H;
  bad &= a.delta_h == VTOLGEN_RT_DELTA_H_DEFAULT;
  bad &= vtolgen_rt_set_hemisphere(&a, VTOLGEN_R(0.5)) == VTOLGEN_RT_OK && a.delta_h == VTOLGEN_R(0.5);
  bad &= vtolgen_rt_set_hemisphere((vtolgen_rt *)0, VTOLGEN_R(0.5)) == VTOLGEN_RT_ERR_NULL;
  bad &= vtolgen_rt_get_hemisphere(&a, (vtolgen_real *)0) == VTOLGEN_RT_ERR_NULL;
  tio_check(c, bad, "hemisphere", "delta_h in (0, 1] validated, nothing changes on error");
}

/* The NWU/FLU adapter, checked like the ENU one against matrices written independently of the
 * adapter's quaternion map: D = NED <- NWU = FRD <- FLU = diag(1, -1, -1). */
static void test_frames_nwu(tio_counts *c)
{
  const vtolgen_real D[3][3] = {{ONE, ZERO, ZERO}, {ZERO, -ONE, ZERO}, {ZERO, ZERO, -ONE}};
  vtolgen_rt rt, rt2;
  vtolgen_rt_params prm;
  lcg r = {23UL};
  int k, i, j, rot_ok = 1, vec_ok = 1, trip_ok = 1, cmd_ok = 1, ref_ok = 1, n_ok = 0;
  init_default(&rt, &prm);
  init_default(&rt2, &prm);
  for (k = 0; k < 50; ++k) {
    vtolgen_state ned, x_ned, back_ned;
    vtolgen_reference ref_nwu, ref_ned, ref_back;
    vtolgen_state_nwu_flu nwu, back;
    vtolgen_command_flu cmd;
    vtolgen_outputs o_nwu, o_ned;
    vtolgen_real Rw[3][3], Rn[3][3], expect[3][3], sq[4], t[3], w1[3], w2[3], wf[3];
    sample_state(&r, &x_ned, &ref_ned, ONE);
    for (i = 0; i < 3; ++i) {
      nwu.p[i] = x_ned.p[i];
      nwu.v[i] = x_ned.v[i];
      nwu.omega[i] = x_ned.omega[i];
    }
    nwu.q[0] = x_ned.q[1]; nwu.q[1] = x_ned.q[2]; nwu.q[2] = x_ned.q[3]; nwu.q[3] = x_ned.q[0];
    vtolgen_frames_state_from_nwu_flu(&nwu, &ned);
    sq[0] = nwu.q[3]; sq[1] = nwu.q[0]; sq[2] = nwu.q[1]; sq[3] = nwu.q[2];
    body_to_world(sq, Rw);
    body_to_world(ned.q, Rn);
    for (i = 0; i < 3; ++i)  /* expect = D Rw D */
      for (j = 0; j < 3; ++j)
        expect[i][j] = D[i][i] * Rw[i][j] * D[j][j];
    rot_ok &= max_abs_diff(&Rn[0][0], &expect[0][0], 9) <= TOL;
    matvec(&D[0][0], nwu.p, t);
    vec_ok &= memcmp(ned.p, t, sizeof t) == 0;  /* sign changes: exact */
    matvec(&D[0][0], nwu.v, t);
    vec_ok &= memcmp(ned.v, t, sizeof t) == 0;
    matvec(&D[0][0], nwu.omega, t);
    vec_ok &= memcmp(ned.omega, t, sizeof t) == 0;
    vtolgen_frames_state_to_nwu_flu(&ned, &back);
    trip_ok &= memcmp(&back, &nwu, sizeof back) == 0;  /* exact round trip */
    vtolgen_frames_state_from_nwu_flu(&back, &back_ned);
    trip_ok &= memcmp(&back_ned, &ned, sizeof ned) == 0;
    for (i = 0; i < 3; ++i) {
      ref_nwu.r[i] = ref_ned.r[i];
      ref_nwu.r_d1[i] = ref_ned.r_d1[i];
      ref_nwu.r_d2[i] = ref_ned.r_d2[i];
      ref_nwu.r_d3[i] = ref_ned.r_d3[i];
      ref_nwu.r_d4[i] = ref_ned.r_d4[i];
    }
    ref_nwu.psi = ref_ned.psi;  /* heading (extension): psi_NED = -psi_NWU, rates negated */
    ref_nwu.psi_d1 = ref_ned.psi_d1;
    ref_nwu.psi_d2 = ref_ned.psi_d2;
    vtolgen_frames_reference_from_nwu(&ref_nwu, &ref_ned);
    ref_ok &= ref_ned.psi == -ref_nwu.psi && ref_ned.psi_d1 == -ref_nwu.psi_d1
              && ref_ned.psi_d2 == -ref_nwu.psi_d2;
    matvec(&D[0][0], ref_nwu.r_d4, t);
    ref_ok &= memcmp(ref_ned.r_d4, t, sizeof t) == 0;
    matvec(&D[0][0], ref_nwu.r_d2, t);
    ref_ok &= memcmp(ref_ned.r_d2, t, sizeof t) == 0;
    vtolgen_frames_reference_from_nwu(&ref_ned, &ref_back);
    ref_ok &= memcmp(&ref_back, &ref_nwu, sizeof ref_back) == 0;
    if (vtolgen_rt_step_nwu_flu(&rt, &nwu, &ref_nwu, VTOLGEN_R(0.01), &cmd, &o_nwu) != VTOLGEN_RT_OK) continue;
    vtolgen_rt_step(&rt2, &ned, &ref_ned, VTOLGEN_R(0.01), &o_ned);
    ++n_ok;
    /* the same physical torque: world NWU (Rw u_FLU) mapped by D equals world NED (Rn u_FRD) */
    matvec(&Rw[0][0], cmd.torque, w1);
    matvec(&D[0][0], w1, w2);
    matvec(&Rn[0][0], o_ned.torque, wf);
    cmd_ok &= cmd.thrust == o_ned.thrust && memcmp(&o_nwu, &o_ned, sizeof o_ned) == 0
              && close_rel(w2, wf, 3, TOL);
  }
  tio_check(c, rot_ok, "frames_nwu", "attitude: R_NED<-FRD = D R_NWU<-FLU D");
  tio_check(c, vec_ok, "frames_nwu", "p, v (NWU -> NED), omega (FLU -> FRD), exact");
  tio_check(c, ref_ok, "frames_nwu", "reference NWU -> NED, exact, own inverse");
  tio_check(c, trip_ok, "frames_nwu", "round trip NWU -> NED -> NWU, exact");
  tio_check(c, n_ok == 50 && cmd_ok, "frames_nwu", "step_nwu_flu: same thrust, same physical torque");
  {
    vtolgen_state_nwu_flu level;
    vtolgen_state ned;
    const vtolgen_real s = VTOLGEN_R(0.70710678118654752440);
    memset(&level, 0, sizeof level);
    level.q[3] = ONE;  /* identity, scalar last: level, body x = world +x */
    vtolgen_frames_state_from_nwu_flu(&level, &ned);
    tio_check(c, ned.q[0] == ONE && ned.q[1] == ZERO && ned.q[2] == ZERO && ned.q[3] == ZERO,
              "frames_nwu", "level facing +x = identity in NED");
    /* yaw +90 deg about NWU up (body x = world +y = left) is yaw -90 deg about NED down */
    level.q[2] = s; level.q[3] = s;
    vtolgen_frames_state_from_nwu_flu(&level, &ned);
    tio_check(c, ned.q[0] == s && ned.q[1] == ZERO && ned.q[2] == ZERO && ned.q[3] == -s,
              "frames_nwu", "yaw +90 deg NWU = yaw -90 deg NED");
    tio_check(c, vtolgen_frames_heading_from_nwu(VTOLGEN_R(0.5)) == VTOLGEN_R(-0.5), "frames_nwu",
              "heading: psi about up = -psi about down");
  }
  {
    const vtolgen_real deg[3] = {VTOLGEN_R(180.0), VTOLGEN_R(-90.0), VTOLGEN_R(57.295779513082320877)};
    vtolgen_real rad[3];
    const vtolgen_real pi = VTOLGEN_R(3.14159265358979323846);
    vtolgen_frames_gyro_deg_to_rad(deg, rad);
    tio_check(c, VTOLGEN_FABS(rad[0] - pi) <= TOL && VTOLGEN_FABS(rad[1] + pi / VTOLGEN_R(2.0)) <= TOL
                 && VTOLGEN_FABS(rad[2] - ONE) <= TOL, "frames_nwu", "gyro deg/s -> rad/s");
  }
}

int main(void)
{
  tio_counts c = {0, 0};
  test_init_default(&c);
  test_mu_d3_bar_59(&c);
  test_init_rejects_each_requirement(&c);
  test_set_params(&c);
  test_step_matches_generated(&c);
  test_step_guards(&c);
  test_singularity(&c);
  test_output_overflow(&c);
  test_clip_keeps_ball(&c);
  test_two_instances(&c);
  test_estimates_api(&c);
  test_actuator_limits(&c);
  test_status_names(&c);
  test_frames(&c);
  test_frames_nwu(&c);
  test_hemisphere(&c);
  test_units(&c);
  tio_puts("runtime C tests (");
  tio_puts(sizeof(vtolgen_real) == sizeof(float) ? "float" : "double");
  tio_puts(")\n");
  return tio_summary(&c);
}
