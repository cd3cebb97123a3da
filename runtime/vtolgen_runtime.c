/* SPDX-License-Identifier: BSD-3-Clause */
/* vtolgen_runtime.c — the controller object around generated/: parameter validation (the
 * paper's requirements), step guards, the discrete adaptation (Euler + radial clip).
 * The behaviour is specified in vtolgen_runtime.h; this file only implements it.
 * C99, no dynamic memory, no static or global mutable state. */
#include "vtolgen_runtime.h"

#include <stdint.h>
#include <string.h>

/* Compile-time checks (C99: a negative array size fails the build): the step reads the
 * generated structs as flat arrays of vtolgen_real through memcpy, so they must be packed, and
 * the parameter struct must be the generated config plus the three runtime fields. */
typedef char vtolgen_rt_check_state[
    (sizeof(vtolgen_state) == VTOLGEN_STATE_SIZE * sizeof(vtolgen_real)) ? 1 : -1];
typedef char vtolgen_rt_check_reference[
    (sizeof(vtolgen_reference) == VTOLGEN_REFERENCE_SIZE * sizeof(vtolgen_real)) ? 1 : -1];
typedef char vtolgen_rt_check_estimates[
    (sizeof(vtolgen_estimates) == VTOLGEN_ESTIMATES_SIZE * sizeof(vtolgen_real)
     && VTOLGEN_ESTIMATES_SIZE == 3 * 3) ? 1 : -1];
typedef char vtolgen_rt_check_outputs[
    (sizeof(vtolgen_outputs) == VTOLGEN_OUTPUTS_SIZE * sizeof(vtolgen_real)) ? 1 : -1];
typedef char vtolgen_rt_check_params[
    (sizeof(vtolgen_derived) == VTOLGEN_DERIVED_SIZE * sizeof(vtolgen_real)) ? 1 : -1];
typedef char vtolgen_rt_check_rt_params[
    (sizeof(vtolgen_rt_params) == VTOLGEN_RT_PARAMS_SIZE * sizeof(vtolgen_real)) ? 1 : -1];
typedef char vtolgen_rt_check_quaternion[
    (sizeof(((vtolgen_state *)0)->q) == 4 * sizeof(vtolgen_real)) ? 1 : -1];

#ifdef VTOLGEN_FLOAT
#define VTOLGEN_RT_REAL_MAX FLT_MAX
#define VTOLGEN_RT_REAL_MIN FLT_MIN
#else
#define VTOLGEN_RT_REAL_MAX DBL_MAX
#define VTOLGEN_RT_REAL_MIN DBL_MIN
#endif
#define ZERO VTOLGEN_R(0.0)
#define ONE VTOLGEN_R(1.0)

/* --- small helpers -------------------------------------------------------------------------- */

static int finite_positive(vtolgen_real x) { return isfinite(x) && x > ZERO; }

/* --- fast guards (performance: an integer test per component, no FPU compare) -----------
 * For IEEE 754 binary formats the bit patterns of non-negative values, read as unsigned
 * integers, are ordered as the values, and every NaN pattern exceeds that of +Inf. So
 * |x| <= bound (bound finite, >= 0) is  (bits(x) & ~sign) <= bits(bound), false for NaN and
 * +-Inf. Both sides are below the sign bit, so bits(bound) - (bits(x) & ~sign) has its top
 * bit set exactly when the test fails: the OR of the differences over the n components
 * decides for all of them, branch-free. */
#ifdef VTOLGEN_FLOAT
typedef uint32_t vtolgen_rt_bits;
#else
typedef uint64_t vtolgen_rt_bits;
#endif
typedef char vtolgen_rt_check_bits[(sizeof(vtolgen_rt_bits) == sizeof(vtolgen_real)) ? 1 : -1];
#define VTOLGEN_RT_TOP_BIT ((vtolgen_rt_bits)1 << (8 * sizeof(vtolgen_rt_bits) - 1))

/* All n components finite and |x| <= bound (bound finite and >= 0). */
static inline int all_within(const void *base, size_t n, vtolgen_real bound)
{
  const unsigned char *p = (const unsigned char *)base;
  vtolgen_rt_bits b, x0, x1, x2, x3, acc = 0;
  size_t i = 0;
  memcpy(&b, &bound, sizeof b);
  for (; i + 4 <= n; i += 4) {  /* four at a time: a quarter of the loop's compare-and-branch */
    memcpy(&x0, p + i * sizeof x0, sizeof x0);
    memcpy(&x1, p + (i + 1) * sizeof x1, sizeof x1);
    memcpy(&x2, p + (i + 2) * sizeof x2, sizeof x2);
    memcpy(&x3, p + (i + 3) * sizeof x3, sizeof x3);
    acc |= ((b - (x0 & ~VTOLGEN_RT_TOP_BIT)) | (b - (x1 & ~VTOLGEN_RT_TOP_BIT)))
           | ((b - (x2 & ~VTOLGEN_RT_TOP_BIT)) | (b - (x3 & ~VTOLGEN_RT_TOP_BIT)));
  }
  for (; i < n; ++i) {
    memcpy(&x0, p + i * sizeof x0, sizeof x0);
    acc |= b - (x0 & ~VTOLGEN_RT_TOP_BIT);
  }
  return (acc & VTOLGEN_RT_TOP_BIT) == 0;
}
/* --- end of the fast guards ------------------------------------------------------------- */

static int all_finite(const void *base, size_t n)
{
  return all_within(base, n, VTOLGEN_RT_REAL_MAX);
}

/* Euclidean norm, scaled by the largest |component| so that no square overflows. NaN in,
 * NaN out; an infinite component gives NaN (Inf/Inf), which the callers treat as non-finite. */
static vtolgen_real norm3_scaled(const vtolgen_real v[3])
{
  vtolgen_real s = VTOLGEN_FMAX(VTOLGEN_FMAX(VTOLGEN_FABS(v[0]), VTOLGEN_FABS(v[1])), VTOLGEN_FABS(v[2]));
  vtolgen_real a, b, c;
  if (isnan(v[0]) || isnan(v[1]) || isnan(v[2])) return v[0] + v[1] + v[2];
  if (s == ZERO) return ZERO;
  a = v[0] / s;
  b = v[1] / s;
  c = v[2] / s;
  return s * VTOLGEN_SQRT(a * a + b * b + c * c);
}

/* Symmetric (within VTOLGEN_RT_SYM_TOL) and positive definite: Cholesky of the symmetric
 * part; every pivot must exceed VTOLGEN_RT_SPD_TOL max|A| (a smaller pivot is rounding noise
 * of a singular matrix). Any non-finite entry fails. */
static int symmetric_positive_definite(const vtolgen_real A[3][3])
{
  vtolgen_real amax = ZERO, s[3][3], l10, l20, l21, d0, d1, d2, piv;
  int i, j;
  for (i = 0; i < 3; ++i)
    for (j = 0; j < 3; ++j) {
      if (!isfinite(A[i][j])) return 0;
      amax = VTOLGEN_FMAX(amax, VTOLGEN_FABS(A[i][j]));
    }
  for (i = 0; i < 3; ++i)
    for (j = 0; j < 3; ++j) {
      if (!(VTOLGEN_FABS(A[i][j] - A[j][i]) <= VTOLGEN_RT_SYM_TOL * amax)) return 0;
      s[i][j] = VTOLGEN_R(0.5) * (A[i][j] + A[j][i]);
    }
  piv = VTOLGEN_RT_SPD_TOL * amax;
  d0 = s[0][0];
  if (!(d0 > piv)) return 0;
  d0 = VTOLGEN_SQRT(d0);
  l10 = s[1][0] / d0;
  l20 = s[2][0] / d0;
  d1 = s[1][1] - l10 * l10;
  if (!(d1 > piv)) return 0;
  d1 = VTOLGEN_SQRT(d1);
  l21 = (s[2][1] - l20 * l10) / d1;
  d2 = s[2][2] - l20 * l20 - l21 * l21;
  return d2 > piv;
}

/* (29): z(u) = (1 + u^T u)^(-1/2) u. */
static void z_29(const vtolgen_real u[3], vtolgen_real z[3])
{
  /* one division (14 cycles on a Cortex-M4F FPU): as the generated code, which shares one
   * reciprocal per divisor (derive/codegen.py) */
  vtolgen_real r = ONE / VTOLGEN_SQRT(ONE + (u[0] * u[0] + u[1] * u[1] + u[2] * u[2]));
  z[0] = u[0] * r;
  z[1] = u[1] * r;
  z[2] = u[2] * r;
}

/* --- parameters ------------------------------------------------------------------------------ */

static vtolgen_real mu_d3_bar_of(const vtolgen_rt_params *prm, const vtolgen_derived *par)
{
  const vtolgen_config *c = &prm->cfg;
  /* k_1 z^T Gamma_v^-1 is the third row of K_p = k_1 Gamma_v^-1 (k_1 > 0 is checked first) */
  return norm3_scaled(par->K_p[2]) + c->kv + VTOLGEN_R(2.0) * c->k_theta + c->delta_a
         + prm->delta_rz + c->eps_alpha[0];   /* (58)-(59): the margin of theta1_hat (51) */
}

vtolgen_real vtolgen_rt_mu_d3_bar(const vtolgen_rt_params *prm)
{
  vtolgen_derived par;
  vtolgen_derive(&prm->cfg, &par);
  return mu_d3_bar_of(prm, &par);
}

/* --- actuator limits (extension beyond the paper; header section 8) ---------------------- */

/* A limit is in force iff 0 < x < +Inf (0 and +Inf: off). */
static int limit_on(vtolgen_real x) { return x > ZERO && x <= VTOLGEN_RT_REAL_MAX; }

static vtolgen_rt_status validate_limits(const vtolgen_rt_params *prm)
{
  const vtolgen_real hover = prm->cfg.mass * prm->cfg.gravity;
  int i;
  if (!isfinite(prm->thrust_min) || !(prm->thrust_min >= ZERO) || !(prm->thrust_min < hover)
      || isnan(prm->thrust_max) || !(prm->thrust_max >= ZERO)
      || (limit_on(prm->thrust_max) && !(prm->thrust_max > hover)))
    return VTOLGEN_RT_ERR_THRUST_LIMITS;
  for (i = 0; i < 3; ++i)
    if (isnan(prm->torque_max[i]) || !(prm->torque_max[i] >= ZERO)) return VTOLGEN_RT_ERR_TORQUE_LIMITS;
  return VTOLGEN_RT_OK;
}

/* Clamp out->thrust to [thrust_min, thrust_max] and each out->torque[i] to +-torque_max[i];
 * returns the VTOLGEN_RT_SAT_* mask of the limits that acted. */
static unsigned apply_limits(const vtolgen_rt_params *prm, vtolgen_outputs *out)
{
  unsigned mask = 0u;
  int i;
  if (out->thrust < prm->thrust_min) {
    out->thrust = prm->thrust_min;
    mask |= VTOLGEN_RT_SAT_THRUST_LOW;
  } else if (limit_on(prm->thrust_max) && out->thrust > prm->thrust_max) {
    out->thrust = prm->thrust_max;
    mask |= VTOLGEN_RT_SAT_THRUST_HIGH;
  }
  for (i = 0; i < 3; ++i) {
    const vtolgen_real lim = prm->torque_max[i];
    if (!limit_on(lim)) continue;
    if (out->torque[i] > lim) {
      out->torque[i] = lim;
      mask |= VTOLGEN_RT_SAT_TORQUE_X << i;
    } else if (out->torque[i] < -lim) {
      out->torque[i] = -lim;
      mask |= VTOLGEN_RT_SAT_TORQUE_X << i;
    }
  }
  return mask;
}

#ifdef VTOLGEN_EXTENSION_DRAG
/* Drag extension (a drag build of generated/; derive/chain.py): D of the design model
 * v' = mu + theta_a - D v finite, and every principal minor of S = (D + D^T) / 2 >= 0 (S
 * positive semi-definite), no tolerance (vtolgen/validation.py drag_psd, the same order). */
static int drag_positive_semidefinite(const vtolgen_real D[3][3])
{
  vtolgen_real s[3][3], m01, m02, m12, det;
  int i, j;
  for (i = 0; i < 3; ++i)
    for (j = 0; j < 3; ++j) {
      if (!isfinite(D[i][j])) return 0;
    }
  for (i = 0; i < 3; ++i)
    for (j = 0; j < 3; ++j) s[i][j] = VTOLGEN_R(0.5) * (D[i][j] + D[j][i]);
  if (!(s[0][0] >= ZERO && s[1][1] >= ZERO && s[2][2] >= ZERO)) return 0;
  m01 = s[0][0] * s[1][1] - s[0][1] * s[0][1];
  m02 = s[0][0] * s[2][2] - s[0][2] * s[0][2];
  m12 = s[1][1] * s[2][2] - s[1][2] * s[1][2];
  if (!(m01 >= ZERO && m02 >= ZERO && m12 >= ZERO)) return 0;
  det = s[0][0] * m12 - s[0][1] * (s[0][1] * s[2][2] - s[1][2] * s[0][2])
        + s[0][2] * (s[0][1] * s[1][2] - s[1][1] * s[0][2]);
  return isfinite(det) && det >= ZERO;
}
#endif

/* A matrix of the config the step uses: symmetric positive definite, and, for code generated
 * for diagonal matrices (`vtolgen generate --diagonal`: VTOLGEN_DIAGONAL_MATRICES), diagonal:
 * that step reads no off-diagonal entry, so one that is not zero would be ignored. */
static int valid_matrix(const vtolgen_real A[3][3])
{
#ifdef VTOLGEN_DIAGONAL_MATRICES
  int i, j;
  for (i = 0; i < 3; ++i)
    for (j = 0; j < 3; ++j)
      if (i != j && A[i][j] != ZERO) return 0;
#endif
  return symmetric_positive_definite(A);
}

/* Every requirement of the paper, in the order of the status codes; derives par and (59). */
static vtolgen_rt_status validate(const vtolgen_rt_params *prm, vtolgen_derived *par,
                                  vtolgen_real *mu_d3_bar)
{
  const vtolgen_config *c = &prm->cfg;
  if (!finite_positive(c->mass)) return VTOLGEN_RT_ERR_MASS;
  if (!finite_positive(c->gravity)) return VTOLGEN_RT_ERR_GRAVITY;
  if (!valid_matrix(c->inertia)) return VTOLGEN_RT_ERR_INERTIA;
  if (!finite_positive(c->k1)) return VTOLGEN_RT_ERR_K1;
  if (!finite_positive(c->kv)) return VTOLGEN_RT_ERR_KV;
  if (!finite_positive(c->k_theta)) return VTOLGEN_RT_ERR_K_THETA;
  if (!valid_matrix(c->Gamma_v)) return VTOLGEN_RT_ERR_GAMMA_V;
  if (!valid_matrix(c->K_q)) return VTOLGEN_RT_ERR_K_Q;
  if (!valid_matrix(c->K_w)) return VTOLGEN_RT_ERR_K_W;
  if (!finite_positive(c->gamma_q)) return VTOLGEN_RT_ERR_GAMMA_Q;
  if (!finite_positive(c->gamma_theta1)) return VTOLGEN_RT_ERR_GAMMA_THETA1;
  if (!finite_positive(c->gamma_theta2)) return VTOLGEN_RT_ERR_GAMMA_THETA2;
  if (!finite_positive(c->gamma_theta3)) return VTOLGEN_RT_ERR_GAMMA_THETA3;
  if (!finite_positive(c->delta_a) || !(c->delta_a < c->gravity)) return VTOLGEN_RT_ERR_DELTA_A;
  if (!finite_positive(c->delta_b)) return VTOLGEN_RT_ERR_DELTA_B;
  if (!finite_positive(c->eps_alpha[0]) || !finite_positive(c->eps_alpha[1])
      || !finite_positive(c->eps_alpha[2])) return VTOLGEN_RT_ERR_EPS_ALPHA;
  if (!finite_positive(c->delta_alpha)) return VTOLGEN_RT_ERR_DELTA_ALPHA;
  if (!finite_positive(prm->delta_r)) return VTOLGEN_RT_ERR_DELTA_R;
  if (!finite_positive(prm->delta_rz) || !(prm->delta_rz < c->gravity)) return VTOLGEN_RT_ERR_DELTA_RZ;
#ifdef VTOLGEN_EXTENSION_DRAG
  /* before the derivation: a non-finite D would otherwise be reported as ERR_DERIVED */
  if (!drag_positive_semidefinite(c->drag)) return VTOLGEN_RT_ERR_DRAG;
#endif
  vtolgen_derive(c, par);
  *mu_d3_bar = mu_d3_bar_of(prm, par);
  if (!(*mu_d3_bar < c->gravity)) return VTOLGEN_RT_ERR_MU_D3_BAR;
  if (!finite_positive(prm->dt_max)) return VTOLGEN_RT_ERR_DT_MAX;
  if (!all_finite(par, VTOLGEN_DERIVED_SIZE)) return VTOLGEN_RT_ERR_DERIVED;
  /* delta_alpha^2 of (26) must not underflow: eta2 divides by sqrt(s^2 + delta_alpha^2) - min(s, 0) */
  if (!(par->delta_alpha_sq >= VTOLGEN_RT_REAL_MIN)) return VTOLGEN_RT_ERR_DELTA_ALPHA;
  return validate_limits(prm);
}

/* Section 4, step 3: if ||v|| > rho, v <- (v / ||v||) rho. Computed on u = v / max|v_j|
 * (|u_j| <= 1): no square, product or factor can overflow or be subnormal, so the result
 * has a relative error of a few epsilon for any finite v (the factor rho / ||v|| of a huge v
 * would be subnormal and lose most of its digits). NaN or Inf in v: left unchanged, for the
 * caller's finiteness check. */
static void clip_to_ball(vtolgen_real v[3], vtolgen_real rho)
{
  vtolgen_real s, u0, u1, u2, m;
  /* fast path, the common case: ||v||^2 <= rho^2 (false for NaN, Inf, or an overflowed
   * square, which take the scaled path below). The rounding of ||v||^2 is far inside the
   * shrink margin of rho, so the stored v still satisfies ||v|| <= delta_i + eps_alpha[i]. */
  if ((v[0] * v[0] + v[1] * v[1]) + v[2] * v[2] <= rho * rho) return;
  s = VTOLGEN_FMAX(VTOLGEN_FMAX(VTOLGEN_FABS(v[0]), VTOLGEN_FABS(v[1])), VTOLGEN_FABS(v[2]));
  if (!isfinite(v[0]) || !isfinite(v[1]) || !isfinite(v[2]) || s == ZERO) return;
  u0 = v[0] / s;
  u1 = v[1] / s;
  u2 = v[2] / s;
  m = VTOLGEN_SQRT(u0 * u0 + u1 * u1 + u2 * u2);  /* ||v|| = s m, 1 <= m <= sqrt(3) */
  if (m > rho / s) {                          /* ||v|| > rho; rho / s may round to 0 or Inf */
    v[0] = (u0 / m) * rho;
    v[1] = (u1 / m) * rho;
    v[2] = (u2 / m) * rho;
  }
}

static void clip_estimates(vtolgen_estimates *e, const vtolgen_real rho[3])
{
  clip_to_ball(e->theta1, rho[0]);
  clip_to_ball(e->theta2, rho[1]);
  clip_to_ball(e->theta3, rho[2]);
}

static void commit_params(vtolgen_rt *self, const vtolgen_rt_params *prm,
                          const vtolgen_derived *par, vtolgen_real mu_d3_bar)
{
  const vtolgen_config *c = &prm->cfg;
  const vtolgen_real keep = ONE - VTOLGEN_RT_CLIP_SHRINK;
  self->prm = *prm;
  self->par = *par;
  self->mu_d3_bar = mu_d3_bar;
  self->kz_bound = norm3_scaled(par->K_p[2]) + VTOLGEN_FABS(par->K_v);
  self->rho[0] = (c->delta_a + c->k_theta + c->eps_alpha[0]) * keep;
  self->rho[1] = (c->delta_a + c->eps_alpha[1]) * keep;
  self->rho[2] = (c->delta_b + c->eps_alpha[2]) * keep;
}

vtolgen_rt_status vtolgen_rt_init(vtolgen_rt *self, const vtolgen_rt_params *prm)
{
  vtolgen_derived par;
  vtolgen_real mu_bar = ZERO;
  vtolgen_rt_status st;
  if (!self) return VTOLGEN_RT_ERR_NULL;
  memset(self, 0, sizeof *self);  /* all-bits-zero is +0.0 in IEEE 754 */
  if (!prm) return VTOLGEN_RT_ERR_NULL;
  st = validate(prm, &par, &mu_bar);
  if (st != VTOLGEN_RT_OK) return st;
  commit_params(self, prm, &par, mu_bar);
  self->magic = VTOLGEN_RT_MAGIC;
  self->delta_h = VTOLGEN_RT_DELTA_H_DEFAULT;  /* hemisphere (extension, header section 9) */
  self->hemisphere = ONE;
  return vtolgen_rt_reset(self);
}

vtolgen_rt_status vtolgen_rt_set_params(vtolgen_rt *self, const vtolgen_rt_params *prm)
{
  vtolgen_derived par;
  vtolgen_real mu_bar = ZERO;
  vtolgen_rt_status st;
  if (!self || !prm) return VTOLGEN_RT_ERR_NULL;
  if (self->magic != VTOLGEN_RT_MAGIC) return VTOLGEN_RT_ERR_NOT_INITIALIZED;
  st = validate(prm, &par, &mu_bar);
  if (st != VTOLGEN_RT_OK) return st;
  commit_params(self, prm, &par, mu_bar);
  clip_estimates(&self->est, self->rho);
  return VTOLGEN_RT_OK;
}

vtolgen_rt_status vtolgen_rt_reset(vtolgen_rt *self)
{
  int j;
  if (!self) return VTOLGEN_RT_ERR_NULL;
  if (self->magic != VTOLGEN_RT_MAGIC) return VTOLGEN_RT_ERR_NOT_INITIALIZED;
  for (j = 0; j < 3; ++j) {
    self->est.theta1[j] = ZERO;
    self->est.theta2[j] = ZERO;
    self->est.theta3[j] = ZERO;
  }
  return VTOLGEN_RT_OK;
}

vtolgen_rt_status vtolgen_rt_get_estimates(const vtolgen_rt *self, vtolgen_estimates *est)
{
  if (!self || !est) return VTOLGEN_RT_ERR_NULL;
  if (self->magic != VTOLGEN_RT_MAGIC) return VTOLGEN_RT_ERR_NOT_INITIALIZED;
  *est = self->est;
  return VTOLGEN_RT_OK;
}

vtolgen_rt_status vtolgen_rt_set_estimates(vtolgen_rt *self, const vtolgen_estimates *est)
{
  vtolgen_estimates e;
  if (!self || !est) return VTOLGEN_RT_ERR_NULL;
  if (self->magic != VTOLGEN_RT_MAGIC) return VTOLGEN_RT_ERR_NOT_INITIALIZED;
  if (!all_finite(est, VTOLGEN_ESTIMATES_SIZE)) return VTOLGEN_RT_ERR_ESTIMATES;
  e = *est;
  clip_estimates(&e, self->rho);
  self->est = e;
  return VTOLGEN_RT_OK;
}

/* --- hemisphere choice (extension beyond the paper, header section 9) ------------------------ */

vtolgen_rt_status vtolgen_rt_set_hemisphere(vtolgen_rt *self, vtolgen_real delta_h)
{
  if (!self) return VTOLGEN_RT_ERR_NULL;
  if (self->magic != VTOLGEN_RT_MAGIC) return VTOLGEN_RT_ERR_NOT_INITIALIZED;
  if (!(delta_h > ZERO) || !(delta_h <= VTOLGEN_RT_DELTA_H_PAPER)) return VTOLGEN_RT_ERR_DELTA_H;
  self->delta_h = delta_h;
  if (delta_h == VTOLGEN_RT_DELTA_H_PAPER) self->hemisphere = ONE;
  return VTOLGEN_RT_OK;
}

vtolgen_rt_status vtolgen_rt_get_hemisphere(const vtolgen_rt *self, vtolgen_real *h)
{
  if (!self || !h) return VTOLGEN_RT_ERR_NULL;
  if (self->magic != VTOLGEN_RT_MAGIC) return VTOLGEN_RT_ERR_NOT_INITIALIZED;
  *h = self->hemisphere;
  return VTOLGEN_RT_OK;
}

/* --- the step -------------------------------------------------------------------------------- */

/* (35): mu_d = r'' - theta1_hat - K_p z(p~) - K_v z(v~), with p~, v~ of (7)-(8). */
static void mu_d_35(const vtolgen_rt *self, const vtolgen_state *x, const vtolgen_reference *ref,
                    vtolgen_real mu_d[3])
{
  vtolgen_real pt[3], vt[3], zp[3], zv[3];
  int i;
  for (i = 0; i < 3; ++i) {
    pt[i] = x->p[i] - ref->r[i];
    vt[i] = x->v[i] - ref->r_d1[i];
  }
  z_29(pt, zp);
  z_29(vt, zv);
  for (i = 0; i < 3; ++i)
    mu_d[i] = ref->r_d2[i] - self->est.theta1[i]
              - (self->par.K_p[i][0] * zp[0] + self->par.K_p[i][1] * zp[1] + self->par.K_p[i][2] * zp[2])
              - self->par.K_v * zv[i];
}

vtolgen_rt_status vtolgen_rt_mu_d_35(const vtolgen_rt *self, const vtolgen_state *state,
                                     const vtolgen_reference *setpoint, vtolgen_real mu_d[3])
{
  if (!self || !state || !setpoint || !mu_d) return VTOLGEN_RT_ERR_NULL;
  if (self->magic != VTOLGEN_RT_MAGIC) return VTOLGEN_RT_ERR_NOT_INITIALIZED;
  mu_d_35(self, state, setpoint, mu_d);
  return VTOLGEN_RT_OK;
}

/* The check of section 6 before the generated code runs: u_t > tol_g and c_1 > tol_g for the
 * mu_d (35) of this step. Fast path (no square root, no division): |z(.)| < 1 in (35) bounds
 * mu_d3 <= ub = r''_3 - theta1_hat_3 + kz_bound, and ub < g - m with the margin
 * m = 2 tol_g + 2^-10 (|r''_3| + |theta1_hat_3| + kz_bound + g) gives a = g - mu_d3 > m, hence
 * u_t >= a > tol_g and c_1 = u_t + a > tol_g for the rounded mu_d as well (the margin's
 * second term is ~8000 times the rounding error of (35) in float). Otherwise mu_d is formed
 * and u_t, c_1 tested as they are computed: the same answer either way. */
static int singular_check_passes(const vtolgen_rt *self, const vtolgen_state *x,
                                 const vtolgen_reference *ref, vtolgen_real tol_g)
{
  const vtolgen_real g = self->prm.cfg.gravity;
  const vtolgen_real r3 = ref->r_d2[2], t3 = self->est.theta1[2];
  vtolgen_real mu_d[3], a, u_t;
  const vtolgen_real ub = (r3 - t3) + self->kz_bound;
  const vtolgen_real size = (VTOLGEN_FABS(r3) + VTOLGEN_FABS(t3)) + (self->kz_bound + g);
  if (ub < g - (VTOLGEN_R(2.0) * tol_g + size * VTOLGEN_R(0.0009765625))) return 1;
  mu_d_35(self, x, ref, mu_d);
  /* (14); the inputs are bounded by VTOLGEN_RT_INPUT_MAX and the parameters finite, so the
   * squares cannot overflow in float (an overflow would give Inf and fail at the outputs) */
  a = g - mu_d[2];
  u_t = VTOLGEN_SQRT((mu_d[0] * mu_d[0] + mu_d[1] * mu_d[1]) + a * a);
  /* c_1 of (19) without cancellation, as derive/chain.py c1_19: u_t^2 = mu1^2 + mu2^2 + a^2;
   * c_1 > tol_g tested without dividing: (mu1^2 + mu2^2) / (u_t - a) > tol_g with
   * u_t - a > 0 is (mu1^2 + mu2^2) > tol_g (u_t - a) */
  if (!(u_t > tol_g)) return 0;
  return a >= ZERO ? (u_t + a > tol_g) : (mu_d[0] * mu_d[0] + mu_d[1] * mu_d[1] > tol_g * (u_t - a));
}

/* Section 5: the output of every failed step (self NULL or not initialized: no m, g). */
static vtolgen_rt_status fallback(vtolgen_rt *self, vtolgen_outputs *out,
                                  vtolgen_rt_status st)
{
  vtolgen_real g = ZERO, m = ZERO;
  if (self && self->magic == VTOLGEN_RT_MAGIC) {
    self->saturation = 0u;  /* the fallback (hover thrust, zero torque) is inside every limit */
    g = self->prm.cfg.gravity;
    m = self->prm.cfg.mass;
  }
  if (!out) return st;
  memset(out, 0, sizeof *out);  /* all-bits-zero is +0.0 in IEEE 754 */
  out->u_t = g;
  out->thrust = m * g;
  out->c1 = VTOLGEN_R(2.0) * g;
  out->q_d[0] = ONE;
  out->q_tilde[0] = ONE;
  return st;
}

vtolgen_rt_status vtolgen_rt_step(vtolgen_rt *self, const vtolgen_state *state,
                                  const vtolgen_reference *setpoint, vtolgen_real dt,
                                  vtolgen_outputs *out)
{
  vtolgen_real qn, tol_g, h;
  unsigned sat;
  int j;
  if (!self || !state || !setpoint || !out) return fallback(self, out, VTOLGEN_RT_ERR_NULL);
  if (self->magic != VTOLGEN_RT_MAGIC)
    return fallback(self, out, VTOLGEN_RT_ERR_NOT_INITIALIZED);
  if (!(dt > ZERO) || !(dt <= self->prm.dt_max)) return fallback(self, out, VTOLGEN_RT_ERR_DT);
  if (!all_within(state, VTOLGEN_STATE_SIZE, VTOLGEN_RT_INPUT_MAX))
    return fallback(self, out, VTOLGEN_RT_ERR_STATE);
  if (!all_within(setpoint, VTOLGEN_REFERENCE_SIZE, VTOLGEN_RT_INPUT_MAX))
    return fallback(self, out, VTOLGEN_RT_ERR_SETPOINT);

  /* the quaternion: |q_i| <= 1e6 here, so the sum of squares cannot overflow */
  self->x = *state;
  qn = VTOLGEN_SQRT(self->x.q[0] * self->x.q[0] + self->x.q[1] * self->x.q[1]
                + self->x.q[2] * self->x.q[2] + self->x.q[3] * self->x.q[3]);
  if (!(VTOLGEN_FABS(qn - ONE) <= VTOLGEN_RT_QUAT_TOL))
    return fallback(self, out, VTOLGEN_RT_ERR_QUAT_NORM);
  qn = ONE / qn;  /* ||q|| >= 1 - 1e-3: one division, four products (14 cycles each) */
  for (j = 0; j < 4; ++j) self->x.q[j] *= qn;
  h = self->hemisphere;  /* section 9: the controller is fed h Q (a negation: exact) */
  if (h < ZERO)
    for (j = 0; j < 4; ++j) self->x.q[j] = -self->x.q[j];

  /* the extraction singularity (13), before the generated code divides by u_t and c_1 */
  tol_g = VTOLGEN_RT_SINGULAR_TOL * self->prm.cfg.gravity;
  if (!singular_check_passes(self, &self->x, setpoint, tol_g))
    return fallback(self, out, VTOLGEN_RT_ERR_SINGULAR);

  vtolgen_controller(&self->x, &self->est, setpoint, &self->par, out);
  /* section 9: q_tilde is that of h Q; h flips only when h q~0 < -delta_h (false for NaN) */
  if (self->delta_h < VTOLGEN_RT_DELTA_H_PAPER && out->q_tilde[0] < -self->delta_h) {
    h = -h;
    for (j = 0; j < 4; ++j) self->x.q[j] = -self->x.q[j];
    vtolgen_controller(&self->x, &self->est, setpoint, &self->par, out);
  }
  if (!all_finite(out, VTOLGEN_OUTPUTS_SIZE)) return fallback(self, out, VTOLGEN_RT_ERR_OUTPUT);
  if (!(out->u_t > tol_g) || !(out->c1 > tol_g))
    return fallback(self, out, VTOLGEN_RT_ERR_SINGULAR);

  /* section 8 (extension): the demand, then the applied (clamped) thrust and torque */
  self->thrust_demand = out->thrust;
  for (j = 0; j < 3; ++j) self->torque_demand[j] = out->torque[j];
  sat = apply_limits(&self->prm, out);

  /* section 8 (extension): while an actuator limit acts the estimates are held; the step is
   * OK, so its hemisphere (section 9) is kept as on any OK step */
  if (sat != 0u) {
    self->saturation = sat;
    self->hemisphere = h;
    return VTOLGEN_RT_OK;
  }
  /* section 4: explicit Euler, then the radial clip */
  for (j = 0; j < 3; ++j) {
    self->next.theta1[j] = self->est.theta1[j] + dt * out->theta1_dot[j];
    self->next.theta2[j] = self->est.theta2[j] + dt * out->theta2_dot[j];
    self->next.theta3[j] = self->est.theta3[j] + dt * out->theta3_dot[j];
  }
  clip_estimates(&self->next, self->rho);
  if (!all_finite(&self->next, VTOLGEN_ESTIMATES_SIZE)) return fallback(self, out, VTOLGEN_RT_ERR_OUTPUT);

  self->est = self->next;
  self->saturation = sat;
  self->hemisphere = h;
  return VTOLGEN_RT_OK;
}

unsigned vtolgen_rt_saturation(const vtolgen_rt *self)
{
  return (self && self->magic == VTOLGEN_RT_MAGIC) ? self->saturation : 0u;
}

const char *vtolgen_rt_status_name(vtolgen_rt_status status)
{
  switch (status) {
  case VTOLGEN_RT_OK: return "OK";
  case VTOLGEN_RT_ERR_NULL: return "ERR_NULL";
  case VTOLGEN_RT_ERR_MASS: return "ERR_MASS";
  case VTOLGEN_RT_ERR_GRAVITY: return "ERR_GRAVITY";
  case VTOLGEN_RT_ERR_INERTIA: return "ERR_INERTIA";
  case VTOLGEN_RT_ERR_K1: return "ERR_K1";
  case VTOLGEN_RT_ERR_KV: return "ERR_KV";
  case VTOLGEN_RT_ERR_K_THETA: return "ERR_K_THETA";
  case VTOLGEN_RT_ERR_GAMMA_V: return "ERR_GAMMA_V";
  case VTOLGEN_RT_ERR_K_Q: return "ERR_K_Q";
  case VTOLGEN_RT_ERR_K_W: return "ERR_K_W";
  case VTOLGEN_RT_ERR_GAMMA_Q: return "ERR_GAMMA_Q";
  case VTOLGEN_RT_ERR_GAMMA_THETA1: return "ERR_GAMMA_THETA1";
  case VTOLGEN_RT_ERR_GAMMA_THETA2: return "ERR_GAMMA_THETA2";
  case VTOLGEN_RT_ERR_GAMMA_THETA3: return "ERR_GAMMA_THETA3";
  case VTOLGEN_RT_ERR_DELTA_A: return "ERR_DELTA_A";
  case VTOLGEN_RT_ERR_DELTA_B: return "ERR_DELTA_B";
  case VTOLGEN_RT_ERR_EPS_ALPHA: return "ERR_EPS_ALPHA";
  case VTOLGEN_RT_ERR_DELTA_ALPHA: return "ERR_DELTA_ALPHA";
  case VTOLGEN_RT_ERR_DELTA_R: return "ERR_DELTA_R";
  case VTOLGEN_RT_ERR_DELTA_RZ: return "ERR_DELTA_RZ";
  case VTOLGEN_RT_ERR_MU_D3_BAR: return "ERR_MU_D3_BAR";
  case VTOLGEN_RT_ERR_DT_MAX: return "ERR_DT_MAX";
  case VTOLGEN_RT_ERR_DERIVED: return "ERR_DERIVED";
  case VTOLGEN_RT_ERR_THRUST_LIMITS: return "ERR_THRUST_LIMITS";
  case VTOLGEN_RT_ERR_TORQUE_LIMITS: return "ERR_TORQUE_LIMITS";
  case VTOLGEN_RT_ERR_DRAG: return "ERR_DRAG";
  case VTOLGEN_RT_ERR_NOT_INITIALIZED: return "ERR_NOT_INITIALIZED";
  case VTOLGEN_RT_ERR_DT: return "ERR_DT";
  case VTOLGEN_RT_ERR_STATE: return "ERR_STATE";
  case VTOLGEN_RT_ERR_SETPOINT: return "ERR_SETPOINT";
  case VTOLGEN_RT_ERR_QUAT_NORM: return "ERR_QUAT_NORM";
  case VTOLGEN_RT_ERR_SINGULAR: return "ERR_SINGULAR";
  case VTOLGEN_RT_ERR_OUTPUT: return "ERR_OUTPUT";
  case VTOLGEN_RT_ERR_ESTIMATES: return "ERR_ESTIMATES";
  case VTOLGEN_RT_ERR_DELTA_H: return "ERR_DELTA_H";
  case VTOLGEN_RT_ERR_LENGTH_UNIT: return "ERR_LENGTH_UNIT";
  default: return "UNKNOWN";
  }
}

size_t vtolgen_rt_sizeof(void) { return sizeof(vtolgen_rt); }
