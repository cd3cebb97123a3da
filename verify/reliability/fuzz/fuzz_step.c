/* fuzz_step.c — libFuzzer harness of the controller object (runtime/vtolgen_runtime.h):
 * vtolgen_rt_init followed by a sequence of operations (step, set_params, set_estimates,
 * reset, NULL-pointer calls) whose input bytes become the parameters, the states, the
 * setpoints and dt, including NaN, +-Inf, denormals, huge values, zero and non-unit
 * quaternions, dt <= 0 and huge dt.
 *
 * Built twice (double, and float with -DVTOLGEN_FLOAT) by mk/reliability.mk:
 *   with libFuzzer:  clang -fsanitize=fuzzer,address,undefined  (make fuzz)
 *   without it:      replay.c provides main() and feeds files     (make test: corpus replay)
 *
 * Invariants checked after EVERY operation (a violation prints what and aborts, which
 * libFuzzer records as a crash and the replay reports as a failure):
 *   I1  no crash and no sanitizer report (ASan, UBSan with -fno-sanitize-recover=all);
 *   I2  the status is a known code (vtolgen_rt_status_name != "UNKNOWN"), and an error code
 *       of the family of the call (a parameter code from init/set_params, ...);
 *   I3  status OK: every output is finite and u_t, c_1 > 0;
 *       status error: the output is exactly the header's fallback (section 5), hence finite;
 *   I4  the estimates are finite and ||theta_i_hat|| <= delta_i + eps_alpha (computed in long
 *       double from the stored values and the parameters in force; delta_1 = delta_a +
 *       k_theta, delta_2 = delta_a, delta_3 = delta_b);
 *   I5  a call that returns an error leaves the estimates bitwise unchanged (and a failed
 *       set_params leaves the parameters in force bitwise unchanged);
 *   I6  an OK step updates the estimates by the header's section 4 (a step where an actuator
 *       limit acted holds them, section 8): otherwise for each i, with
 *       c_i = theta_i_hat + dt * theta_i_dot (vtolgen_real arithmetic, as the runtime),
 *       well inside the ball the new value is c_i bitwise, well outside it is c_i scaled onto
 *       the sphere of radius rho_i (to a few ulp);
 *   I7  two controller instances driven by the same calls give bitwise-identical statuses,
 *       outputs and estimates (no shared or hidden state).
 *
 * Input format (every field is optional: bytes past the end read as 0, and 0 means "keep"):
 *   byte 0          parameter mode: 0 nominal, 1 per-field decode, 2 group scaling, 3 per-field
 *   [parameters]    per-field: one real (see rd_real) per vtolgen_rt_params field, relative to
 *                   the nominal set; group scaling: 12 signed bytes, each a factor 2^(s/16) on
 *                   one group (vehicle mass, inertia, k1, kv, k_theta, Gamma_v, K_q, K_w, the
 *                   gamma gains, delta_a/b, eps/delta_alpha, dt_max).
 *   then up to MAX_OPS operations, each one op byte (value % 8):
 *     0-4 step: a mask byte (bit 0 p, 1 v, 2 q, 3 omega, 4 r, 5 r' r'', 6 r''' r'''', 7 dt);
 *         the groups whose bit is set are decoded (relative to the previous step's input),
 *         the others repeat it; the q group starts with a quaternion-mode byte. Op 4 then
 *         also reads the heading (extension): 3 reals psi, psi', psi'' (relative to the
 *         previous step's, nominal 0); ops 0-3 repeat the previous heading.
 *     5 set_params (decoded like the initial parameters, relative to those in force)
 *     6 set_estimates (9 reals relative to the current estimates)
 *     7 a sub-byte: reset, one of the NULL-pointer calls, or set_hemisphere (extension) with
 *         one real delta_h (relative to the default 0.2): accepted iff 0 < delta_h <= 1.
 * If init rejects the decoded parameters, I2-I5 are checked on the uninitialized object,
 * then it is initialized with the nominal set so that the operations still run.
 *
 * This is test code: it may use long double and globals (the statistics of replay.c); the
 * runtime's own rules (no globals, no double in the float build) apply to runtime/ only.
 */
#include <float.h>
#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "vtolgen_runtime.h"
#include "fuzz_stats.h"

#ifdef VTOLGEN_FLOAT
#define H_NEXTAFTER nextafterf
#define H_LDEXP ldexpf
#define H_MAX FLT_MAX
#define H_MIN FLT_MIN
#define H_DENORM_MIN VTOLGEN_R(1.40129846e-45)
#define H_EPS FLT_EPSILON
#define PRECISION_NAME "float"
#else
#define H_NEXTAFTER nextafter
#define H_LDEXP ldexp
#define H_MAX DBL_MAX
#define H_MIN DBL_MIN
#define H_DENORM_MIN 4.9406564584124654e-324
#define H_EPS DBL_EPSILON
#define PRECISION_NAME "double"
#endif

#define MAX_OPS 256
#define N_PRM VTOLGEN_RT_PARAMS_SIZE
#define N_X VTOLGEN_STATE_SIZE
#define N_REF VTOLGEN_REFERENCE_SIZE
#define N_OUT VTOLGEN_OUTPUTS_SIZE
#define N_EST VTOLGEN_ESTIMATES_SIZE

fuzz_stats g_fuzz_stats;
const char *g_fuzz_input_name;

/* --- failure ---------------------------------------------------------------------------- */

static void fail(const char *what, int op, int status)
{
  fprintf(stderr, "fuzz_step (%s): INVARIANT VIOLATED at op %d (status %d %s): %s\n",
          PRECISION_NAME, op, status, vtolgen_rt_status_name(status), what);
  if (g_fuzz_input_name) fprintf(stderr, "fuzz_step: input file %s\n", g_fuzz_input_name);
  abort();
}

/* --- the byte reader ---------------------------------------------------------------------- */

typedef struct {
  const uint8_t *p;
  size_t n;
} reader;

static unsigned rd_byte(reader *r)
{
  if (r->n == 0) return 0;
  r->n--;
  return *r->p++;
}

static int rd_s8(reader *r)
{
  unsigned b = rd_byte(r);
  return b < 128 ? (int)b : (int)b - 256;
}

static int rd_s16(reader *r)
{
  unsigned lo = rd_byte(r), hi = rd_byte(r);
  unsigned u = lo | (hi << 8);
  return u < 32768u ? (int)u : (int)u - 65536;
}

static vtolgen_real rd_raw(reader *r)
{
  unsigned char b[sizeof(vtolgen_real)];
  vtolgen_real v;
  size_t i;
  for (i = 0; i < sizeof b; ++i) b[i] = (unsigned char)rd_byte(r);
  memcpy(&v, b, sizeof v);
  return v;
}

/* Values at the edges of what the runtime checks, and of the floating-point format. */
static vtolgen_real edge_value(unsigned k, vtolgen_real nom)
{
  const vtolgen_real one = VTOLGEN_R(1.0), inf = (vtolgen_real)INFINITY;
  switch (k % 24u) {
  case 0: return VTOLGEN_RT_INPUT_MAX;
  case 1: return -VTOLGEN_RT_INPUT_MAX;
  case 2: return H_NEXTAFTER(VTOLGEN_RT_INPUT_MAX, inf);
  case 3: return -H_NEXTAFTER(VTOLGEN_RT_INPUT_MAX, inf);
  case 4: return H_MAX;
  case 5: return -H_MAX;
  case 6: return H_MIN;
  case 7: return -H_DENORM_MIN;
  case 8: return one + VTOLGEN_RT_QUAT_TOL;
  case 9: return one - VTOLGEN_RT_QUAT_TOL;
  case 10: return H_NEXTAFTER(one + VTOLGEN_RT_QUAT_TOL, inf);
  case 11: return H_NEXTAFTER(one - VTOLGEN_RT_QUAT_TOL, -inf);
  case 12: return VTOLGEN_R(1e30);
  case 13: return VTOLGEN_R(1e-30);
  case 14: return H_NEXTAFTER(nom, inf);
  case 15: return H_NEXTAFTER(nom, -inf);
  case 16: return -nom;
  case 17: return nom * VTOLGEN_R(1e6);
  case 18: return nom * VTOLGEN_R(1e-6);
  case 19: return VTOLGEN_R(0.5);
  case 20: return VTOLGEN_R(2.0);
  case 21: return VTOLGEN_R(9.81);
  case 22: return VTOLGEN_R(-9.81);
  default: return VTOLGEN_R(1e-3);
  }
}

/* One real, relative to the previous value (prev) and a nominal one (nom). Mode 0 (also
 * what an exhausted input reads) keeps prev. */
static vtolgen_real rd_real(reader *r, vtolgen_real prev, vtolgen_real nom)
{
  unsigned m = rd_byte(r) % 16u;
  switch (m) {
  case 1: return nom;
  case 2: return prev * (VTOLGEN_R(1.0) + (vtolgen_real)rd_s8(r) / VTOLGEN_R(256.0));
  case 3: return prev + (vtolgen_real)rd_s8(r) / VTOLGEN_R(16.0);
  case 4: return H_LDEXP(nom, rd_s8(r) / 4);
  case 5: return (rd_byte(r) & 1u) ? (vtolgen_real)NAN : -(vtolgen_real)NAN;
  case 6: return (vtolgen_real)INFINITY;
  case 7: return -(vtolgen_real)INFINITY;
  case 8: return (rd_byte(r) & 1u) ? VTOLGEN_R(0.0) : -VTOLGEN_R(0.0);
  case 9: {
    int s = rd_s8(r);
    return H_DENORM_MIN * (vtolgen_real)(s == 0 ? 1 : s);
  }
  case 10: return edge_value(rd_byte(r), nom);
  case 11: return rd_raw(r);
  case 12: return (vtolgen_real)rd_s16(r) / VTOLGEN_R(256.0);
  default: return prev;
  }
}

/* --- flat views of the packed structs (their packing is checked by the runtime) ----------- */

static void to_flat(const void *s, vtolgen_real *a, size_t n) { memcpy(a, s, n * sizeof *a); }
static void from_flat(void *s, const vtolgen_real *a, size_t n) { memcpy(s, a, n * sizeof *a); }

/* --- the nominal inputs -------------------------------------------------------------------- */

/* A valid starting point for the fuzzer: a ~1 kg quadrotor, the first values of
 * configs/default.toml (before the gains were tuned; the committed corpus is encoded
 * relative to these, so they stay fixed). Any parameter set that init accepts would do:
 * init() below aborts if init rejects this one. */
static void nominal_params(vtolgen_rt_params *p)
{
  int i, j;
  memset(p, 0, sizeof *p);
  p->cfg.mass = VTOLGEN_R(1.0);
  p->cfg.gravity = VTOLGEN_R(9.81);
  for (i = 0; i < 3; ++i)
    for (j = 0; j < 3; ++j) {
      p->cfg.inertia[i][j] = VTOLGEN_R(0.0);
      p->cfg.Gamma_v[i][j] = (i == j) ? VTOLGEN_R(1.0) : VTOLGEN_R(0.0);
      p->cfg.K_q[i][j] = VTOLGEN_R(0.0);
      p->cfg.K_w[i][j] = VTOLGEN_R(0.0);
    }
  p->cfg.inertia[0][0] = VTOLGEN_R(0.010);
  p->cfg.inertia[1][1] = VTOLGEN_R(0.010);
  p->cfg.inertia[2][2] = VTOLGEN_R(0.018);
  p->cfg.k1 = VTOLGEN_R(2.0);
  p->cfg.kv = VTOLGEN_R(2.0);
  p->cfg.k_theta = VTOLGEN_R(0.5);
  p->cfg.K_q[0][0] = VTOLGEN_R(8.0);
  p->cfg.K_q[1][1] = VTOLGEN_R(8.0);
  p->cfg.K_q[2][2] = VTOLGEN_R(4.0);
  p->cfg.K_w[0][0] = VTOLGEN_R(0.25);
  p->cfg.K_w[1][1] = VTOLGEN_R(0.25);
  p->cfg.K_w[2][2] = VTOLGEN_R(0.3);
  p->cfg.gamma_q = VTOLGEN_R(1.0);
  p->cfg.gamma_theta1 = VTOLGEN_R(1.0);
  p->cfg.gamma_theta2 = VTOLGEN_R(0.5);
  p->cfg.gamma_theta3 = VTOLGEN_R(0.005);
  p->cfg.delta_a = VTOLGEN_R(2.0);
  p->cfg.delta_b = VTOLGEN_R(0.2);
  p->cfg.eps_alpha[0] = VTOLGEN_R(0.3);
  p->cfg.eps_alpha[1] = VTOLGEN_R(0.3);
  p->cfg.eps_alpha[2] = VTOLGEN_R(0.3);
  p->cfg.delta_alpha = VTOLGEN_R(0.1);
  p->delta_r = VTOLGEN_R(1.5);
  p->delta_rz = VTOLGEN_R(1.5);
  p->dt_max = VTOLGEN_R(0.05);
}

static void nominal_state(vtolgen_state *x)
{
  memset(x, 0, sizeof *x);
  x->q[0] = VTOLGEN_R(1.0);
  x->p[2] = VTOLGEN_R(-1.0);
}

/* --- decoding the parameters ------------------------------------------------------------------- */

static void scale_all(vtolgen_real *a, size_t n, vtolgen_real f)
{
  size_t i;
  for (i = 0; i < n; ++i) a[i] *= f;
}

/* prev: the set in force (or the nominal one at init); the result in *out. */
static void rd_params(reader *r, const vtolgen_rt_params *prev, vtolgen_rt_params *out)
{
  vtolgen_rt_params nom;
  unsigned mode = rd_byte(r) % 4u;
  nominal_params(&nom);
  *out = *prev;
  if (mode == 0) return;
  if (mode == 1 || mode == 3) {
    vtolgen_real a[N_PRM], pa[N_PRM], na[N_PRM];
    size_t i;
    to_flat(prev, pa, N_PRM);
    to_flat(&nom, na, N_PRM);
    for (i = 0; i < N_PRM; ++i) a[i] = rd_real(r, pa[i], na[i]);
    from_flat(out, a, N_PRM);
    return;
  }
  {
    /* group scaling: keeps symmetry, explores the scale of each group */
    vtolgen_config *c = &out->cfg;
    vtolgen_real f[12];
    int k;
    for (k = 0; k < 12; ++k) f[k] = H_LDEXP(VTOLGEN_R(1.0), rd_s8(r) / 16);
    c->mass *= f[0];
    scale_all(&c->inertia[0][0], 9, f[1]);
    c->k1 *= f[2];
    c->kv *= f[3];
    c->k_theta *= f[4];
    scale_all(&c->Gamma_v[0][0], 9, f[5]);
    scale_all(&c->K_q[0][0], 9, f[6]);
    scale_all(&c->K_w[0][0], 9, f[7]);
    c->gamma_q *= f[8];
    c->gamma_theta1 *= f[8];
    c->gamma_theta2 *= f[8];
    c->gamma_theta3 *= f[8];
    c->delta_a *= f[9];
    c->delta_b *= f[9];
    scale_all(c->eps_alpha, 3, f[10]);
    c->delta_alpha *= f[10];
    out->dt_max *= f[11];
  }
}

/* --- decoding a step's inputs ------------------------------------------------------------------ */

static void rd_block(reader *r, vtolgen_real *a, const vtolgen_real *nom, size_t n)
{
  size_t i;
  for (i = 0; i < n; ++i) a[i] = rd_real(r, a[i], nom[i]);
}

static void rd_quaternion(reader *r, vtolgen_real q[4])
{
  static const vtolgen_real unit[4] = {VTOLGEN_R(1.0), VTOLGEN_R(0.0), VTOLGEN_R(0.0), VTOLGEN_R(0.0)};
  unsigned m = rd_byte(r) % 6u;
  int i;
  switch (m) {
  case 0: /* per component */
    rd_block(r, q, unit, 4);
    break;
  case 1: /* zero quaternion */
    for (i = 0; i < 4; ++i) q[i] = VTOLGEN_R(0.0);
    break;
  case 2: { /* a direction of 4 signed bytes, normalized in vtolgen_real: an accepted attitude */
    vtolgen_real s = VTOLGEN_R(0.0), n;
    for (i = 0; i < 4; ++i) {
      q[i] = (vtolgen_real)rd_s8(r);
      s += q[i] * q[i];
    }
    if (s == VTOLGEN_R(0.0)) {
      q[0] = VTOLGEN_R(1.0);
      s = VTOLGEN_R(1.0);
    }
    n = VTOLGEN_SQRT(s);
    for (i = 0; i < 4; ++i) q[i] /= n;
    break;
  }
  case 3: { /* the previous quaternion scaled by 1 + s * 2^-12: around the 1e-3 tolerance */
    vtolgen_real f = VTOLGEN_R(1.0) + (vtolgen_real)rd_s8(r) / VTOLGEN_R(4096.0);
    for (i = 0; i < 4; ++i) q[i] *= f;
    break;
  }
  case 4: /* the previous quaternion scaled by 2^(s/4): far from unit */
    for (i = 0; i < 4; ++i) q[i] = H_LDEXP(q[i], rd_s8(r) / 4);
    break;
  default: /* unchanged */
    break;
  }
}

typedef struct {
  vtolgen_state x;
  vtolgen_reference ref;
  vtolgen_real dt;
} step_input;

static void rd_step(reader *r, step_input *in)
{
  static const vtolgen_real zero[15] = {0};
  static const vtolgen_real nom_p[3] = {VTOLGEN_R(0.0), VTOLGEN_R(0.0), VTOLGEN_R(-1.0)};
  unsigned mask = rd_byte(r);
  if (mask & 1u) rd_block(r, in->x.p, nom_p, 3);
  if (mask & 2u) rd_block(r, in->x.v, zero, 3);
  if (mask & 4u) rd_quaternion(r, in->x.q);
  if (mask & 8u) rd_block(r, in->x.omega, zero, 3);
  if (mask & 16u) rd_block(r, in->ref.r, nom_p, 3);
  if (mask & 32u) {
    rd_block(r, in->ref.r_d1, zero, 3);
    rd_block(r, in->ref.r_d2, zero, 3);
  }
  if (mask & 64u) {
    rd_block(r, in->ref.r_d3, zero, 3);
    rd_block(r, in->ref.r_d4, zero, 3);
  }
  if (mask & 128u) in->dt = rd_real(r, in->dt, VTOLGEN_R(1e-3));
}

/* Op 4: the heading of the reference (extension), psi, psi', psi'' after the step's groups. */
static void rd_heading(reader *r, step_input *in)
{
  in->ref.psi = rd_real(r, in->ref.psi, VTOLGEN_R(0.0));
  in->ref.psi_d1 = rd_real(r, in->ref.psi_d1, VTOLGEN_R(0.0));
  in->ref.psi_d2 = rd_real(r, in->ref.psi_d2, VTOLGEN_R(0.0));
}

/* --- the invariants ---------------------------------------------------------------------------- */

static int known_status(int st) { return strcmp(vtolgen_rt_status_name(st), "UNKNOWN") != 0; }

static int is_param_status(int st)
{
  return st >= VTOLGEN_RT_ERR_MASS && st <= VTOLGEN_RT_ERR_DRAG;
}

/* I3: the fallback output of section 5, built from its definition. */
static void expected_fallback(const vtolgen_rt_params *prm, int initialized, vtolgen_outputs *o)
{
  vtolgen_real g = initialized ? prm->cfg.gravity : VTOLGEN_R(0.0);
  vtolgen_real m = initialized ? prm->cfg.mass : VTOLGEN_R(0.0);
  memset(o, 0, sizeof *o);
  o->u_t = g;
  o->thrust = m * g;
  o->c1 = VTOLGEN_R(2.0) * g;
  o->q_d[0] = VTOLGEN_R(1.0);
  o->q_tilde[0] = VTOLGEN_R(1.0);
}

static void check_outputs(int st, const vtolgen_outputs *out, const vtolgen_rt_params *prm,
                          int initialized, int op)
{
  vtolgen_real a[N_OUT];
  to_flat(out, a, N_OUT);
  if (st == VTOLGEN_RT_OK) {
    size_t i;
    for (i = 0; i < N_OUT; ++i)
      if (!isfinite(a[i])) fail("I3: an OK step returned a non-finite output", op, st);
    if (!(out->u_t > VTOLGEN_R(0.0)) || !(out->c1 > VTOLGEN_R(0.0)))
      fail("I3: an OK step returned u_t <= 0 or c_1 <= 0", op, st);
  } else {
    vtolgen_outputs fb;
    expected_fallback(prm, initialized, &fb);
    if (memcmp(&fb, out, sizeof fb) != 0)
      fail("I3: an error step's output is not the fallback of section 5", op, st);
  }
}

static long double norm3_ld(const vtolgen_real v[3])
{
  long double a = v[0], b = v[1], c = v[2];
  return sqrtl(a * a + b * b + c * c);
}

/* I4 on the estimates of an initialized object, against the parameters in force. */
static void check_estimates(const vtolgen_rt *ctl, int op, int st)
{
  const vtolgen_config *c = &ctl->prm.cfg;
  const vtolgen_real *th[3];
  long double bound[3];
  int i, j;
  th[0] = ctl->est.theta1;
  th[1] = ctl->est.theta2;
  th[2] = ctl->est.theta3;
  bound[0] = (long double)c->delta_a + (long double)c->k_theta + (long double)c->eps_alpha[0];
  bound[1] = (long double)c->delta_a + (long double)c->eps_alpha[1];
  bound[2] = (long double)c->delta_b + (long double)c->eps_alpha[2];
  for (i = 0; i < 3; ++i) {
    long double n;
    for (j = 0; j < 3; ++j)
      if (!isfinite(th[i][j])) fail("I4: a stored estimate is not finite", op, st);
    n = norm3_ld(th[i]);
    if (n > g_fuzz_stats.worst_ratio * bound[i]) g_fuzz_stats.worst_ratio = n / bound[i];
    if (!(n <= bound[i])) {
      fprintf(stderr,
              "theta%d_hat = (%.17Lg, %.17Lg, %.17Lg), norm %.21Lg > delta + eps_alpha_i = "
              "%.21Lg (clip radius rho = %.17Lg; delta_a %.17Lg, k_theta %.17Lg, delta_b "
              "%.17Lg, eps_alpha_i %.17Lg)\n",
              i + 1, (long double)th[i][0], (long double)th[i][1], (long double)th[i][2], n,
              bound[i], (long double)ctl->rho[i], (long double)c->delta_a,
              (long double)c->k_theta, (long double)c->delta_b, (long double)c->eps_alpha[i]);
      fail("I4: ||theta_i_hat|| > delta_i + eps_alpha_i", op, st);
    }
  }
}

/* I6: section 4 of the header, estimate block by block. */
static void check_update(const vtolgen_rt *ctl, const vtolgen_estimates *before,
                         const vtolgen_outputs *out, vtolgen_real dt, int op)
{
  const vtolgen_real *old[3], *rate[3], *now[3];
  int i, j;
  old[0] = before->theta1;
  old[1] = before->theta2;
  old[2] = before->theta3;
  rate[0] = out->theta1_dot;
  rate[1] = out->theta2_dot;
  rate[2] = out->theta3_dot;
  now[0] = ctl->est.theta1;
  now[1] = ctl->est.theta2;
  now[2] = ctl->est.theta3;
  if (vtolgen_rt_saturation(ctl) != 0u) {  /* section 8: a saturated step holds the estimates */
    if (memcmp(before, &ctl->est, sizeof *before) != 0)
      fail("I6: a saturated step changed the estimates", op, 0);
    return;
  }
  for (i = 0; i < 3; ++i) {
    vtolgen_real c[3];
    long double nc, rho = ctl->rho[i], tol = 16.0L * (long double)H_EPS;
    for (j = 0; j < 3; ++j) c[j] = old[i][j] + dt * rate[i][j];
    nc = norm3_ld(c);
    if (nc <= rho * (1.0L - tol)) {
      if (memcmp(c, now[i], sizeof c) != 0)
        fail("I6: inside the ball the update is not the Euler step bitwise", op, 0);
    } else if (nc >= rho * (1.0L + tol)) {
      /* the radial projection: now = c * rho / ||c||, each component to 16 eps of rho
       * (norm3_scaled and the scaling each round a few times) */
      for (j = 0; j < 3; ++j) {
        long double want = (long double)c[j] * (rho / nc);
        if (!(fabsl((long double)now[i][j] - want) <= tol * rho))
          fail("I6: outside the ball the update is not the radial clip of the Euler step", op,
               0);
      }
      g_fuzz_stats.clips++;
    }
  }
}

/* --- the operations, on two instances in lockstep (I7) ------------------------------------- */

typedef struct {
  vtolgen_rt a, b;
  int initialized;
} twin;

static void same(const twin *t, int sa, int sb, const vtolgen_outputs *oa,
                 const vtolgen_outputs *ob, int op)
{
  if (sa != sb) fail("I7: two instances returned different statuses", op, sa);
  if (oa && ob && memcmp(oa, ob, sizeof *oa) != 0)
    fail("I7: two instances returned different outputs", op, sa);
  if (t->initialized && memcmp(&t->a.est, &t->b.est, sizeof t->a.est) != 0)
    fail("I7: two instances hold different estimates", op, sa);
}

static void count_status(unsigned long *tab, int st)
{
  if (st >= 0 && st < FUZZ_STATS_CODES) tab[st]++;
}

static void op_step(twin *t, step_input *in, int op)
{
  vtolgen_outputs oa, ob;
  vtolgen_estimates before = t->a.est;
  int sa, sb;
  memset(&oa, 0x5a, sizeof oa); /* a poison: the step must overwrite all of it */
  memset(&ob, 0x5a, sizeof ob);
  sa = vtolgen_rt_step(&t->a, &in->x, &in->ref, in->dt, &oa);
  sb = vtolgen_rt_step(&t->b, &in->x, &in->ref, in->dt, &ob);
  count_status(g_fuzz_stats.step_status, sa);
  if (!known_status(sa)) fail("I2: unknown status", op, sa);
  if (sa != VTOLGEN_RT_OK && (is_param_status(sa) || sa == VTOLGEN_RT_ERR_ESTIMATES))
    fail("I2: step returned a status that is not a step status", op, sa);
  if (!t->initialized && sa != VTOLGEN_RT_ERR_NOT_INITIALIZED)
    fail("I2: step on an uninitialized object did not return ERR_NOT_INITIALIZED", op, sa);
  check_outputs(sa, &oa, &t->a.prm, t->initialized, op);
  same(t, sa, sb, &oa, &ob, op);
  if (!t->initialized) return;
  if (sa != VTOLGEN_RT_OK) {
    if (memcmp(&before, &t->a.est, sizeof before) != 0)
      fail("I5: an error step changed the estimates", op, sa);
  } else {
    check_update(&t->a, &before, &oa, in->dt, op);
  }
  check_estimates(&t->a, op, sa);
}

static void op_set_params(twin *t, reader *r, int op)
{
  vtolgen_rt_params p, prev = t->a.prm;
  vtolgen_estimates before = t->a.est;
  int sa, sb;
  rd_params(r, &t->a.prm, &p);
  sa = vtolgen_rt_set_params(&t->a, &p);
  sb = vtolgen_rt_set_params(&t->b, &p);
  count_status(g_fuzz_stats.set_params_status, sa);
  if (!known_status(sa)) fail("I2: unknown status", op, sa);
  if (sa != VTOLGEN_RT_OK && !is_param_status(sa))
    fail("I2: set_params returned a status that is not a parameter status", op, sa);
  same(t, sa, sb, NULL, NULL, op);
  if (sa != VTOLGEN_RT_OK) {
    if (memcmp(&before, &t->a.est, sizeof before) != 0)
      fail("I5: a failed set_params changed the estimates", op, sa);
    if (memcmp(&prev, &t->a.prm, sizeof prev) != 0)
      fail("I5: a failed set_params changed the parameters in force", op, sa);
  }
  check_estimates(&t->a, op, sa);
}

static void op_set_estimates(twin *t, reader *r, int op)
{
  static const vtolgen_real zero[N_EST] = {0};
  vtolgen_real e[N_EST];
  vtolgen_estimates est, before = t->a.est;
  int sa, sb, i, finite = 1;
  to_flat(&t->a.est, e, N_EST);
  rd_block(r, e, zero, N_EST);
  from_flat(&est, e, N_EST);
  for (i = 0; i < N_EST; ++i) finite = finite && isfinite(e[i]);
  sa = vtolgen_rt_set_estimates(&t->a, &est);
  sb = vtolgen_rt_set_estimates(&t->b, &est);
  count_status(g_fuzz_stats.other_status, sa);
  if (finite != (sa == VTOLGEN_RT_OK))
    fail("I2: set_estimates accepted a non-finite or rejected a finite estimate", op, sa);
  if (sa != VTOLGEN_RT_OK && sa != VTOLGEN_RT_ERR_ESTIMATES)
    fail("I2: set_estimates returned an unexpected status", op, sa);
  same(t, sa, sb, NULL, NULL, op);
  if (sa != VTOLGEN_RT_OK && memcmp(&before, &t->a.est, sizeof before) != 0)
    fail("I5: a failed set_estimates changed the estimates", op, sa);
  check_estimates(&t->a, op, sa);
}

static void op_misc(twin *t, reader *r, step_input *in, int op)
{
  vtolgen_outputs oa, ob;
  vtolgen_estimates before = t->a.est, e;
  unsigned k = rd_byte(r) % 7u;
  int sa = 0, sb = 0;
  memset(&oa, 0x5a, sizeof oa);
  memset(&ob, 0x5a, sizeof ob);
  switch (k) {
  case 0:
    sa = vtolgen_rt_reset(&t->a);
    sb = vtolgen_rt_reset(&t->b);
    if (sa != VTOLGEN_RT_OK) fail("reset of an initialized object failed", op, sa);
    memset(&e, 0, sizeof e);
    if (memcmp(&e, &t->a.est, sizeof e) != 0) fail("reset did not zero the estimates", op, sa);
    same(t, sa, sb, NULL, NULL, op);
    check_estimates(&t->a, op, sa);
    return;
  case 1:
    sa = vtolgen_rt_step(&t->a, NULL, &in->ref, in->dt, &oa);
    sb = vtolgen_rt_step(&t->b, NULL, &in->ref, in->dt, &ob);
    break;
  case 2:
    sa = vtolgen_rt_step(&t->a, &in->x, NULL, in->dt, &oa);
    sb = vtolgen_rt_step(&t->b, &in->x, NULL, in->dt, &ob);
    break;
  case 3:
    sa = vtolgen_rt_step(&t->a, &in->x, &in->ref, in->dt, NULL);
    sb = vtolgen_rt_step(&t->b, &in->x, &in->ref, in->dt, NULL);
    break;
  case 4:
    sa = vtolgen_rt_step(NULL, &in->x, &in->ref, in->dt, &oa);
    sb = vtolgen_rt_step(NULL, &in->x, &in->ref, in->dt, &ob);
    /* self NULL: no parameters to read, the fallback of an uninitialized object */
    count_status(g_fuzz_stats.other_status, sa);
    if (sa != VTOLGEN_RT_ERR_NULL) fail("step(NULL self) did not return ERR_NULL", op, sa);
    check_outputs(sa, &oa, &t->a.prm, 0, op);
    same(t, sa, sb, &oa, &ob, op);
    return;
  case 6: { /* set_hemisphere (extension, header section 9) */
    vtolgen_real dh = rd_real(r, VTOLGEN_RT_DELTA_H_DEFAULT, VTOLGEN_RT_DELTA_H_DEFAULT);
    int valid = dh > VTOLGEN_R(0.0) && dh <= VTOLGEN_RT_DELTA_H_PAPER;
    sa = vtolgen_rt_set_hemisphere(&t->a, dh);
    sb = vtolgen_rt_set_hemisphere(&t->b, dh);
    count_status(g_fuzz_stats.other_status, sa);
    if (sa != (valid ? VTOLGEN_RT_OK : VTOLGEN_RT_ERR_DELTA_H))
      fail("I2: set_hemisphere accepted a delta_h outside (0, 1] or rejected one inside", op, sa);
    same(t, sa, sb, NULL, NULL, op);
    if (memcmp(&before, &t->a.est, sizeof before) != 0)
      fail("I5: set_hemisphere changed the estimates", op, sa);
    check_estimates(&t->a, op, sa);
    return;
  }
  default:
    sa = vtolgen_rt_get_estimates(&t->a, NULL);
    sb = vtolgen_rt_get_estimates(&t->b, NULL);
    break;
  }
  count_status(g_fuzz_stats.other_status, sa);
  if (sa != VTOLGEN_RT_ERR_NULL) fail("a NULL argument did not give ERR_NULL", op, sa);
  if (k == 1 || k == 2) check_outputs(sa, &oa, &t->a.prm, t->initialized, op);
  same(t, sa, sb, (k == 1 || k == 2) ? &oa : NULL, (k == 1 || k == 2) ? &ob : NULL, op);
  if (memcmp(&before, &t->a.est, sizeof before) != 0)
    fail("I5: a NULL-argument call changed the estimates", op, sa);
  check_estimates(&t->a, op, sa);
}

/* --- the entry point ------------------------------------------------------------------------ */

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size);

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
  static twin t; /* static: two objects of a few hundred bytes each, off the fuzzer's stack */
  vtolgen_rt_params nom, prm;
  step_input in;
  reader r;
  int st, sb, op;
  r.p = data;
  r.n = size;
  g_fuzz_stats.inputs++;

  nominal_params(&nom);
  rd_params(&r, &nom, &prm);
  memset(&t, 0x5a, sizeof t); /* init must not depend on what the memory held */
  t.initialized = 0;
  st = vtolgen_rt_init(&t.a, &prm);
  sb = vtolgen_rt_init(&t.b, &prm);
  count_status(g_fuzz_stats.init_status, st);
  if (!known_status(st)) fail("I2: unknown status from init", -1, st);
  if (st != VTOLGEN_RT_OK && !is_param_status(st))
    fail("I2: init returned a status that is not a parameter status", -1, st);
  if (st != sb) fail("I7: two instances disagree on init", -1, st);
  if (st != VTOLGEN_RT_OK) {
    /* the rejected object: step must refuse with the uninitialized fallback */
    nominal_state(&in.x);
    memset(&in.ref, 0, sizeof in.ref);
    in.dt = VTOLGEN_R(1e-3);
    op_step(&t, &in, -1);
    if (vtolgen_rt_reset(&t.a) != VTOLGEN_RT_ERR_NOT_INITIALIZED)
      fail("reset of a rejected object did not return ERR_NOT_INITIALIZED", -1, st);
    st = vtolgen_rt_init(&t.a, &nom);
    sb = vtolgen_rt_init(&t.b, &nom);
    if (st != VTOLGEN_RT_OK || sb != VTOLGEN_RT_OK)
      fail("init rejected the nominal parameters", -1, st);
  }
  t.initialized = 1;
  check_estimates(&t.a, -1, st);

  nominal_state(&in.x);
  memset(&in.ref, 0, sizeof in.ref);
  in.ref.r[2] = VTOLGEN_R(-1.0);
  in.dt = VTOLGEN_R(1e-3);
  for (op = 0; op < MAX_OPS && r.n > 0; ++op) {
    unsigned code = rd_byte(&r) % 8u;
    g_fuzz_stats.ops++;
    if (g_fuzz_stats.trace)
      fprintf(stderr, "op %d: %s\n", op,
              code <= 4 ? "step" : code == 5 ? "set_params" : code == 6 ? "set_estimates" : "misc");
    if (code <= 4) {
      rd_step(&r, &in);
      if (code == 4) rd_heading(&r, &in);
      op_step(&t, &in, op);
    } else if (code == 5) {
      op_set_params(&t, &r, op);
    } else if (code == 6) {
      op_set_estimates(&t, &r, op);
    } else {
      op_misc(&t, &r, &in, op);
    }
  }
  return 0;
}
