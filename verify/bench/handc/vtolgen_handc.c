/* vtolgen_handc.c — the controller of Roberts & Tayebi written by hand from the paper
 * (see vtolgen_handc.h for what it is for). Every block is one equation of the paper; the
 * names follow its symbols. 3x3 matrices are vtolgen_real[3][3], row-major.
 *
 * Errata and readings applied (each one found by comparing this transcription, term by
 * term, with the time derivatives that automatic differentiation of the chain gives; the
 * comparison is tests/test_bench_handc.py and docs/performance.md, "hand-written C"):
 *   (82) ERRATUM: g_tau2 has -k_v^2 phi(v~)^2 as printed; differentiating (50) gives
 *        phi(v~) g_f_v1 = phi(v~) (-k_v phi(v~) + g_mu~), i.e. -k_v phi(v~)^2 (as in (81),
 *        which has -k_v phi(v~)^2 f_v2). With k_v != 1 the printed formula is wrong; the
 *        error is inherited by g_alpha (84), g_h_beta1 (89), g_Omega_d (91), hence the
 *        torque (68) and theta2_hat' (69). Define VTOLGEN_HANDC_PRINTED_82 to build the
 *        printed formula instead (tests/test_bench_handc.py shows what it changes).
 *   (42) f_mu_d = r''' - theta1_hat' - ... (the dot of theta1_hat is lost in the print).
 *   (52) h_beta1 reconstructed: r''' - g_th1 Gamma_v v~ - g_th1 alpha1 - K_p phi(p~) v~
 *        + k_v phi(v~) K_p z(p~) (alpha is a vector: no trailing v~).
 *   (83) "theta1_hat tau2" in the denominator is theta1_hat^T tau2, "theta_1'" is theta1_hat'.
 *   (85) eta1' = 2 (n+1) (theta^T theta - theta0^2)^n theta^T theta' for projection order n
 *        (the paper prints n = 1: 4 (...)).
 *   (86) "q^" is q~ (f_q_bar = S(z) f_q~ + 1/2 z q~^T Phi f_mu_d - 1/2 z q~^T Omega).
 *   (87) g_q_bar = S(z) g_q~ + 1/2 z q~^T Phi g_mu_d (the print has g_q_bar on both sides).
 *   (90)-(91) "Z1(mu_d, f_beta1)" is Z1(mu_d, h_beta1) (d/dt of Phi(mu_d) h_beta1 in (56)).
 *   (34), (36): as in derive/chain.py (tau1 with theta1_hat; v~' = f_v1 + theta1~).
 * (73), (74) Z1/Z2, (75)-(81), (84), (88) are used as printed and agree with AD.
 */
#include "vtolgen_handc.h"

#define ZERO VTOLGEN_R(0.0)
#define ONE VTOLGEN_R(1.0)
#define HALF VTOLGEN_R(0.5)
#define TWO VTOLGEN_R(2.0)
/* a matrix as the const argument of a helper (C99 has no implicit T[3][3] -> const T[3][3]) */
#define CM(X) ((const vtolgen_real (*)[3])(X))

/* --- 3-vectors and 3x3 matrices ------------------------------------------------------------ */

static vtolgen_real v3_dot(const vtolgen_real a[3], const vtolgen_real b[3])
{
  return a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
}

static void v3_cross(const vtolgen_real a[3], const vtolgen_real b[3], vtolgen_real c[3])
{
  c[0] = a[1] * b[2] - a[2] * b[1];
  c[1] = a[2] * b[0] - a[0] * b[2];
  c[2] = a[0] * b[1] - a[1] * b[0];
}

/* c = s a */
static void v3_scale(vtolgen_real s, const vtolgen_real a[3], vtolgen_real c[3])
{
  int i;
  for (i = 0; i < 3; ++i) c[i] = s * a[i];
}

/* c += s a */
static void v3_axpy(vtolgen_real s, const vtolgen_real a[3], vtolgen_real c[3])
{
  int i;
  for (i = 0; i < 3; ++i) c[i] += s * a[i];
}

/* y = A x */
static void m3_mulv(const vtolgen_real A[3][3], const vtolgen_real x[3], vtolgen_real y[3])
{
  int i;
  for (i = 0; i < 3; ++i) y[i] = A[i][0] * x[0] + A[i][1] * x[1] + A[i][2] * x[2];
}

/* y = A^T x */
static void m3_tmulv(const vtolgen_real A[3][3], const vtolgen_real x[3], vtolgen_real y[3])
{
  int i;
  for (i = 0; i < 3; ++i) y[i] = A[0][i] * x[0] + A[1][i] * x[1] + A[2][i] * x[2];
}

/* C = A B */
static void m3_mul(const vtolgen_real A[3][3], const vtolgen_real B[3][3], vtolgen_real C[3][3])
{
  int i, j;
  for (i = 0; i < 3; ++i)
    for (j = 0; j < 3; ++j) C[i][j] = A[i][0] * B[0][j] + A[i][1] * B[1][j] + A[i][2] * B[2][j];
}

/* C += s A */
static void m3_axpy(vtolgen_real s, const vtolgen_real A[3][3], vtolgen_real C[3][3])
{
  int i, j;
  for (i = 0; i < 3; ++i)
    for (j = 0; j < 3; ++j) C[i][j] += s * A[i][j];
}

/* C += s a b^T */
static void m3_add_outer(vtolgen_real s, const vtolgen_real a[3], const vtolgen_real b[3], vtolgen_real C[3][3])
{
  int i, j;
  for (i = 0; i < 3; ++i)
    for (j = 0; j < 3; ++j) C[i][j] += s * a[i] * b[j];
}

static void m3_zero(vtolgen_real C[3][3])
{
  int i, j;
  for (i = 0; i < 3; ++i)
    for (j = 0; j < 3; ++j) C[i][j] = ZERO;
}

/* S(u): S(u) v = u x v */
static void m3_skew(const vtolgen_real u[3], vtolgen_real S[3][3])
{
  S[0][0] = ZERO;  S[0][1] = -u[2]; S[0][2] = u[1];
  S[1][0] = u[2];  S[1][1] = ZERO;  S[1][2] = -u[0];
  S[2][0] = -u[1]; S[2][1] = u[0];  S[2][2] = ZERO;
}

/* x^k, k >= 0 (the projection order is a small compile-time constant) */
static vtolgen_real ipow(vtolgen_real x, int k)
{
  vtolgen_real r = ONE;
  int i;
  for (i = 0; i < k; ++i) r *= x;
  return r;
}

/* --- saturations (29), (30), (73) ------------------------------------------------------------ */

/* (29): z(u) = (1 + u^T u)^(-1/2) u */
static void z_29(const vtolgen_real u[3], vtolgen_real z[3])
{
  v3_scale(ONE / VTOLGEN_SQRT(ONE + v3_dot(u, u)), u, z);
}

/* (30): phi(u) = (1 + u^T u)^(-3/2) (I - S(u)^2) = (1 + u^T u)^(-3/2) ((1 + u^T u) I - u u^T) */
static void phi_30(const vtolgen_real u[3], vtolgen_real phi[3][3])
{
  vtolgen_real s = ONE + v3_dot(u, u);
  vtolgen_real k = ONE / (s * VTOLGEN_SQRT(s));
  int i, j;
  for (i = 0; i < 3; ++i)
    for (j = 0; j < 3; ++j) phi[i][j] = k * ((i == j ? s : ZERO) - u[i] * u[j]);
}

/* (73): f_phi(u, v) = d/du (phi(u) v)
 *   = (1 + u^T u)^(-5/2) [3 (S(u)^2 - I) v u^T + (1 + u^T u)(2 S(u) S(v) - S(v) S(u))] */
static void f_phi_73(const vtolgen_real u[3], const vtolgen_real v[3], vtolgen_real F[3][3])
{
  vtolgen_real s = ONE + v3_dot(u, u);
  vtolgen_real k = ONE / (s * s * VTOLGEN_SQRT(s));
  vtolgen_real Su[3][3], Sv[3][3], A[3][3], B[3][3], w[3];
  int i, j;
  m3_skew(u, Su);
  m3_skew(v, Sv);
  m3_mul(CM(Su), CM(Su), A);               /* S(u)^2 */
  m3_mulv(CM(A), v, w);                /* S(u)^2 v */
  v3_axpy(-ONE, v, w);             /* (S(u)^2 - I) v */
  m3_mul(CM(Su), CM(Sv), A);               /* S(u) S(v) */
  m3_mul(CM(Sv), CM(Su), B);               /* S(v) S(u) */
  for (i = 0; i < 3; ++i)
    for (j = 0; j < 3; ++j)
      F[i][j] = k * (VTOLGEN_R(3.0) * w[i] * u[j] + s * (TWO * A[i][j] - B[i][j]));
}

/* --- attitude extraction (14)-(19) and the appendix's Z1, Z2 --------------------------------- */

typedef struct {
  vtolgen_real mu_d[3];   /* (35) */
  vtolgen_real u_t;       /* (14) */
  vtolgen_real c1;        /* c_1 = u_t + g - mu_d3 */
  vtolgen_real Psi[3][3]; /* the matrix part of (19) */
  vtolgen_real gPhi;      /* gamma_Phi = (u_t^2 c_1)^-1 */
  vtolgen_real Phi[3][3]; /* (19) */
  vtolgen_real a1[3];     /* alpha_1 = u_t^-1 (mu_d - g z_hat): u_t' = alpha_1^T mu_d' */
  vtolgen_real a2[3];     /* alpha_2 = alpha_1 - z_hat: c_1' = alpha_2^T mu_d' */
  vtolgen_real Mg[3];     /* M_gamma = gamma_Phi^2 (g z - mu_d)^T (3 c_1 I + S(z) S(g z - mu_d)) */
} extraction;

/* (14), (19), and the pieces of the appendix that depend on mu_d only */
static void extraction_14_19(const vtolgen_real mu_d[3], vtolgen_real g, extraction *e)
{
  const vtolgen_real m1 = mu_d[0], m2 = mu_d[1];
  vtolgen_real d[3], Sz[3][3], Sd[3][3], A[3][3];
  int i, j;
  for (i = 0; i < 3; ++i) e->mu_d[i] = mu_d[i];
  d[0] = -mu_d[0];
  d[1] = -mu_d[1];
  d[2] = g - mu_d[2];                                 /* g z_hat - mu_d */
  e->u_t = VTOLGEN_SQRT(v3_dot(d, d));                    /* (14) */
  e->c1 = e->u_t + g - mu_d[2];
  e->Psi[0][0] = -m1 * m2;
  e->Psi[0][1] = -m2 * m2 + e->u_t * e->c1;
  e->Psi[0][2] = m2 * e->c1;
  e->Psi[1][0] = m1 * m1 - e->u_t * e->c1;
  e->Psi[1][1] = m1 * m2;
  e->Psi[1][2] = -m1 * e->c1;
  e->Psi[2][0] = m2 * e->u_t;
  e->Psi[2][1] = -m1 * e->u_t;
  e->Psi[2][2] = ZERO;
  e->gPhi = ONE / (e->u_t * e->u_t * e->c1);
  for (i = 0; i < 3; ++i)
    for (j = 0; j < 3; ++j) e->Phi[i][j] = e->gPhi * e->Psi[i][j];
  for (i = 0; i < 3; ++i) {
    e->a1[i] = -d[i] / e->u_t;
    e->a2[i] = e->a1[i];
  }
  e->a2[2] -= ONE;
  /* M_gamma: the row vector gamma_Phi^2 d^T (3 c_1 I + S(z) S(d)) */
  {
    const vtolgen_real zh[3] = {ZERO, ZERO, ONE};
    m3_skew(zh, Sz);
    m3_skew(d, Sd);
    m3_mul(CM(Sz), CM(Sd), A);
    for (i = 0; i < 3; ++i) A[i][i] += VTOLGEN_R(3.0) * e->c1;
    m3_tmulv(CM(A), d, e->Mg);
    v3_scale(e->gPhi * e->gPhi, e->Mg, e->Mg);
  }
}

/* Z1(mu_d, v) = d/dmu_d (Phi(mu_d) v) = Psi v M_gamma + gamma_Phi Lambda_1 (appendix) */
static void Z1_appendix(const extraction *e, const vtolgen_real v[3], vtolgen_real Z[3][3])
{
  const vtolgen_real m1 = e->mu_d[0], m2 = e->mu_d[1], ut = e->u_t, c1 = e->c1;
  vtolgen_real L[3][3], b1[3], b2[3], Pv[3];
  int i, j;
  /* M_1 = (M_1A M_1B 0) */
  L[0][0] = -m2 * v[0];
  L[1][0] = TWO * v[0] * m1 + v[1] * m2 - c1 * v[2];
  L[2][0] = -ut * v[1];
  L[0][1] = -m1 * v[0] - TWO * v[1] * m2 + c1 * v[2];
  L[1][1] = m1 * v[1];
  L[2][1] = ut * v[0];
  L[0][2] = ZERO;
  L[1][2] = ZERO;
  L[2][2] = ZERO;
  b1[0] = c1 * v[1];
  b1[1] = -c1 * v[0];
  b1[2] = m2 * v[0] - m1 * v[1];
  b2[0] = ut * v[1] + m2 * v[2];
  b2[1] = -ut * v[0] - m1 * v[2];
  b2[2] = ZERO;
  m3_add_outer(ONE, b1, e->a1, L);
  m3_add_outer(ONE, b2, e->a2, L);
  m3_mulv(CM(e->Psi), v, Pv);
  for (i = 0; i < 3; ++i)
    for (j = 0; j < 3; ++j) Z[i][j] = Pv[i] * e->Mg[j] + e->gPhi * L[i][j];
}

/* Z2(mu_d, v) = d/dmu_d (Phi(mu_d)^T v) = Psi^T v M_gamma + gamma_Phi Lambda_2 (74) */
static void Z2_74(const extraction *e, const vtolgen_real v[3], vtolgen_real Z[3][3])
{
  const vtolgen_real m1 = e->mu_d[0], m2 = e->mu_d[1], ut = e->u_t, c1 = e->c1;
  vtolgen_real L[3][3], b1[3], b2[3], Pv[3];
  int i, j;
  /* M_2 = (M_2A M_2B 0) */
  L[0][0] = TWO * v[1] * m1 - m2 * v[0];
  L[1][0] = m2 * v[1] - ut * v[2];
  L[2][0] = -c1 * v[1];
  L[0][1] = ut * v[2] - m1 * v[0];
  L[1][1] = m1 * v[1] - TWO * m2 * v[0];
  L[2][1] = c1 * v[0];
  L[0][2] = ZERO;
  L[1][2] = ZERO;
  L[2][2] = ZERO;
  b1[0] = m2 * v[2] - c1 * v[1];
  b1[1] = c1 * v[0] - m1 * v[2];
  b1[2] = ZERO;
  b2[0] = -ut * v[1];
  b2[1] = ut * v[0];
  b2[2] = m2 * v[0] - m1 * v[1];
  m3_add_outer(ONE, b1, e->a1, L);
  m3_add_outer(ONE, b2, e->a2, L);
  m3_tmulv(CM(e->Psi), v, Pv);
  for (i = 0; i < 3; ++i)
    for (j = 0; j < 3; ++j) Z[i][j] = Pv[i] * e->Mg[j] + e->gPhi * L[i][j];
}

/* --- the smooth projection (22)-(26) ------------------------------------------------------- */

typedef struct {
  vtolgen_real eta1, eta2, d; /* (25), (26); d = theta^T theta - delta^2 */
  vtolgen_real alpha[3];      /* (23) */
} projection;

/* (23)-(26): alpha(theta, delta, tau) = -k_alpha eta1 eta2 theta (k_alpha (24) from params) */
static void alpha_23(const vtolgen_real theta[3], vtolgen_real delta_sq, const vtolgen_real tau[3],
                     vtolgen_real k_alpha, vtolgen_real delta_alpha_sq, projection *pr)
{
  vtolgen_real s = v3_dot(theta, tau);
  pr->d = v3_dot(theta, theta) - delta_sq;
  pr->eta1 = pr->d > ZERO ? ipow(pr->d, VTOLGEN_PROJECTION_N + 1) : ZERO;   /* (25) */
  pr->eta2 = s + VTOLGEN_SQRT(s * s + delta_alpha_sq);                           /* (26) */
  v3_scale(-k_alpha * pr->eta1 * pr->eta2, theta, pr->alpha);               /* (23) */
}

/* --- quaternions (2) ----------------------------------------------------------------------- */

/* (2): Q ⊙ P = (p0 q0 - q^T p, q0 p + p0 q + S(q) p) */
static void quat_mul_2(const vtolgen_real Q[4], const vtolgen_real P[4], vtolgen_real QP[4])
{
  vtolgen_real c[3];
  int i;
  v3_cross(Q + 1, P + 1, c);
  QP[0] = P[0] * Q[0] - v3_dot(Q + 1, P + 1);
  for (i = 0; i < 3; ++i) QP[1 + i] = Q[0] * P[1 + i] + P[0] * Q[1 + i] + c[i];
}

/* --- the chain ----------------------------------------------------------------------------- */

static void handc_chain(const vtolgen_state *x, const vtolgen_estimates *est,
                        const vtolgen_reference *ref, const vtolgen_derived *par,
                        vtolgen_outputs *out, vtolgen_signals *sig)
{
  const vtolgen_real zh[3] = {ZERO, ZERO, ONE};
  const vtolgen_real g = par->gravity, kv = par->k_v, Kv = par->K_v, gth1 = par->gamma_theta1, gq = par->gamma_q;
  const vtolgen_real *th1 = est->theta1, *th2 = est->theta2, *th3 = est->theta3;
  vtolgen_real pt[3], vt[3], zp[3], zv[3], Kpzp[3], mu_d[3], Qd[4], Qdinv[4], Qt[4], R[3][3];
  vtolgen_real Sq[3][3], Sz[3][3], qbar[3], mu[3], mut[3], fv1[3], fv2[3], phip[3][3], phiv[3][3];
  vtolgen_real w[3], PhiTq[3], tau2[3], th1_dot[3], hb1[3], RGv_vt[3], Gv_vt[3], Omega_d[3];
  vtolgen_real fmud[3], gmud[3][3], Phi_fmud[3], Phi_gmud[3][3], fqt[3], gqt[3][3], Mmu[3][3];
  vtolgen_real fmut[3], gmut[3][3], ftau2[3], gtau2[3][3], falpha[3], galpha[3][3];
  vtolgen_real fqbar[3], gqbar[3][3], fhb1[3], ghb1[3][3], f_Od[3], g_Od[3][3];
  vtolgen_real A[3][3], B[3][3], C[3][3], a[3], b[3], c[3];
  vtolgen_real Omega_tilde[3], Ib_Om[3], Ib_Omt[3], tau[3], Od_dot[3];
  extraction e;
  projection pr1, pr2, pr3;
  const vtolgen_real *q = x->q + 1, *Om = x->omega;
  vtolgen_real q_t0, s;
  int i, j;

  /* (7)-(8): errors */
  for (i = 0; i < 3; ++i) {
    pt[i] = x->p[i] - ref->r[i];
    vt[i] = x->v[i] - ref->r_d1[i];
  }
  /* (35): mu_d = r'' - theta1_hat - K_p z(p~) - K_v z(v~) */
  z_29(pt, zp);
  z_29(vt, zv);
  m3_mulv(par->K_p, zp, Kpzp);
  for (i = 0; i < 3; ++i) mu_d[i] = ref->r_d2[i] - th1[i] - Kpzp[i] - Kv * zv[i];

  /* (14)-(16), (19) */
  extraction_14_19(mu_d, g, &e);
  Qd[0] = VTOLGEN_SQRT(HALF * (ONE + (g - mu_d[2]) / e.u_t));          /* (15) */
  Qd[1] = mu_d[1] / (TWO * e.u_t * Qd[0]);                           /* (16) */
  Qd[2] = -mu_d[0] / (TWO * e.u_t * Qd[0]);
  Qd[3] = ZERO;

  /* R = I + 2 S(q)^2 - 2 q0 S(q) */
  m3_skew(q, Sq);
  m3_mul(CM(Sq), CM(Sq), A);
  for (i = 0; i < 3; ++i)
    for (j = 0; j < 3; ++j) R[i][j] = (i == j ? ONE : ZERO) + TWO * A[i][j] - TWO * x->q[0] * Sq[i][j];

  /* (20): Q~ = Q_d^-1 ⊙ Q; (40): q_bar = S(z) q~ + q~0 z */
  Qdinv[0] = Qd[0];
  for (i = 1; i < 4; ++i) Qdinv[i] = -Qd[i];
  quat_mul_2(Qdinv, x->q, Qt);
  q_t0 = Qt[0];
  m3_skew(zh, Sz);
  m3_mulv(CM(Sz), Qt + 1, qbar);
  qbar[2] += q_t0;

  /* (9)-(10): mu = g z - u_t R^T z, mu~ = mu - mu_d */
  m3_tmulv(CM(R), zh, a);                                                /* R^T z */
  for (i = 0; i < 3; ++i) {
    mu[i] = g * zh[i] - e.u_t * a[i];
    mut[i] = mu[i] - mu_d[i];
  }
  /* (37), (38) */
  for (i = 0; i < 3; ++i) {
    fv1[i] = -Kpzp[i] - kv * zv[i] + mut[i];
    fv2[i] = -Kpzp[i] - Kv * zv[i] + mut[i] - th1[i];
  }
  phi_30(pt, phip);
  phi_30(vt, phiv);

  /* (50): tau2 = -(k_theta/g_th1) phi(v~) f_v1 + Gamma_v v~ + gamma_q phi(v~) K_v Phi^T q~ */
  m3_tmulv(CM(e.Phi), Qt + 1, PhiTq);
  m3_mulv(CM(phiv), fv1, a);
  m3_mulv(CM(phiv), PhiTq, b);
  m3_mulv(par->Gamma_v, vt, Gv_vt);
  for (i = 0; i < 3; ++i)
    tau2[i] = -par->k_theta_over_gamma_theta1 * a[i] + Gv_vt[i] + gq * Kv * b[i];

  /* (51): theta1_hat' = g_th1 (tau2 + alpha(theta1_hat, delta_a + k_theta, tau2)) */
  alpha_23(th1, par->delta1_sq, tau2, par->k_alpha1, par->delta_alpha_sq, &pr1);
  for (i = 0; i < 3; ++i) th1_dot[i] = gth1 * (tau2[i] + pr1.alpha[i]);

  /* (52): h_beta1 = r''' - g_th1 Gamma_v v~ - g_th1 alpha1 - K_p phi(p~) v~ + k_v phi(v~) K_p z(p~) */
  m3_mulv(CM(phip), vt, a);
  m3_mulv(par->K_p, a, b);
  m3_mulv(CM(phiv), Kpzp, c);
  for (i = 0; i < 3; ++i)
    hb1[i] = ref->r_d3[i] - gth1 * Gv_vt[i] - gth1 * pr1.alpha[i] - b[i] + kv * c[i];

  /* (56): Omega_d = Phi h_beta1 + (2 u_t / gamma_q) S(q_bar) R Gamma_v v~ - K_q q~ */
  m3_mulv(CM(R), Gv_vt, RGv_vt);
  m3_mulv(CM(e.Phi), hb1, a);
  v3_cross(qbar, RGv_vt, b);
  m3_mulv(par->K_q, Qt + 1, c);
  for (i = 0; i < 3; ++i) Omega_d[i] = a[i] + par->two_over_gamma_q * e.u_t * b[i] - c[i];

  /* ---- the appendix: Omega_d' = f_Omega_d + g_Omega_d theta_a (65) ---- */

  /* (42)-(43): mu_d' = f_mu_d + g_mu_d theta_a */
  m3_mulv(CM(phip), vt, a);
  m3_mulv(par->K_p, a, b);
  m3_mulv(CM(phiv), fv2, c);
  for (i = 0; i < 3; ++i) fmud[i] = ref->r_d3[i] - th1_dot[i] - b[i] - Kv * c[i];
  for (i = 0; i < 3; ++i)
    for (j = 0; j < 3; ++j) gmud[i][j] = -Kv * phiv[i][j];
  m3_mulv(CM(e.Phi), fmud, Phi_fmud);
  m3_mul(CM(e.Phi), CM(gmud), Phi_gmud);

  /* (75)-(76): q~' = f_q~ + g_q~ theta_a */
  m3_skew(Qt + 1, A);                                               /* S(q~) */
  m3_mulv(CM(A), Om, a);
  m3_mulv(CM(A), Phi_fmud, b);
  for (i = 0; i < 3; ++i)
    fqt[i] = HALF * (q_t0 * Om[i] + a[i]) + HALF * (b[i] - q_t0 * Phi_fmud[i]);
  m3_mul(CM(A), CM(Phi_gmud), B);
  for (i = 0; i < 3; ++i)
    for (j = 0; j < 3; ++j) gqt[i][j] = HALF * (B[i][j] - q_t0 * Phi_gmud[i][j]);

  /* (77)-(78): mu~' = f_mu~ + g_mu~ theta_a, M = I + u_t^-1 R^T z (mu_d - g z)^T */
  m3_tmulv(CM(R), zh, a);                                               /* R^T z */
  m3_zero(Mmu);
  for (i = 0; i < 3; ++i) Mmu[i][i] = ONE;
  m3_add_outer(ONE, a, e.a1, Mmu);                                  /* a1 = (mu_d - g z)/u_t */
  m3_mulv(CM(Mmu), fmud, b);
  v3_cross(Om, zh, c);                                              /* S(Omega) z */
  m3_tmulv(CM(R), c, a);                                                /* R^T S(Omega) z */
  for (i = 0; i < 3; ++i) fmut[i] = -b[i] - e.u_t * a[i];
  m3_mul(CM(Mmu), CM(gmud), gmut);
  for (i = 0; i < 3; ++i)
    for (j = 0; j < 3; ++j) gmut[i][j] = -gmut[i][j];

  /* (81)-(82): tau2' = f_tau2 + g_tau2 theta_a */
  for (i = 0; i < 3; ++i) w[i] = Kv * PhiTq[i];                     /* K_v Phi^T q~ */
  m3_mulv(par->Gamma_v, fv2, ftau2);
  f_phi_73(vt, fv1, A);                                             /* f_phi(v~, f_v1) */
  m3_mulv(CM(A), fv2, a);
  m3_mulv(CM(phip), vt, b);
  m3_mulv(par->K_p, b, c);
  m3_mulv(CM(phiv), c, b);                                              /* phi(v~) K_p phi(p~) v~ */
  v3_axpy(-par->k_theta_over_gamma_theta1, a, ftau2);
  v3_axpy(par->k_theta_over_gamma_theta1, b, ftau2);
  m3_mulv(CM(phiv), fv2, a);
  m3_mulv(CM(phiv), a, b);                                              /* phi(v~)^2 f_v2 */
  v3_axpy(par->k_theta_over_gamma_theta1 * kv, b, ftau2);
  m3_mulv(CM(phiv), fmut, a);
  v3_axpy(-par->k_theta_over_gamma_theta1, a, ftau2);
  f_phi_73(vt, w, B);                                               /* f_phi(v~, K_v Phi^T q~) */
  m3_mulv(CM(B), fv2, a);
  v3_axpy(gq, a, ftau2);
  Z2_74(&e, Qt + 1, C);                                             /* Z2(mu_d, q~) */
  m3_mulv(CM(C), fmud, a);
  m3_mulv(CM(phiv), a, b);
  v3_axpy(gq * Kv, b, ftau2);
  m3_tmulv(CM(e.Phi), fqt, a);
  m3_mulv(CM(phiv), a, b);
  v3_axpy(gq * Kv, b, ftau2);
  /* g_tau2 = Gamma_v - (k_theta/g_th1)(f_phi(v~, f_v1) - k_v phi(v~)^2 + phi(v~) g_mu~)
   *          + gamma_q (f_phi(v~, K_v Phi^T q~) + phi(v~) K_v Z2 g_mu_d + phi(v~) K_v Phi^T g_q~)
   * (82) corrected: k_v, not k_v^2 */
  for (i = 0; i < 3; ++i)
    for (j = 0; j < 3; ++j) gtau2[i][j] = par->Gamma_v[i][j] - par->k_theta_over_gamma_theta1 * A[i][j] + gq * B[i][j];
  {
    vtolgen_real D[3][3], E[3][3];
    m3_mul(CM(phiv), CM(phiv), D);
#ifdef VTOLGEN_HANDC_PRINTED_82
    m3_axpy(par->k_theta_over_gamma_theta1 * kv * kv, CM(D), gtau2);  /* (82) as printed: k_v^2 (wrong) */
#else
    m3_axpy(par->k_theta_over_gamma_theta1 * kv, CM(D), gtau2);
#endif
    m3_mul(CM(phiv), CM(gmut), D);
    m3_axpy(-par->k_theta_over_gamma_theta1, CM(D), gtau2);
    m3_mul(CM(C), CM(gmud), D);                                             /* Z2 g_mu_d */
    m3_mul(CM(phiv), CM(D), E);
    m3_axpy(gq * Kv, CM(E), gtau2);
    for (i = 0; i < 3; ++i)                                         /* Phi^T g_q~ */
      for (j = 0; j < 3; ++j)
        D[i][j] = e.Phi[0][i] * gqt[0][j] + e.Phi[1][i] * gqt[1][j] + e.Phi[2][i] * gqt[2][j];
    m3_mul(CM(phiv), CM(D), E);
    m3_axpy(gq * Kv, CM(E), gtau2);
  }

  /* (83)-(85): alpha' = f_alpha + g_alpha theta_a, theta0 = delta_a + k_theta */
  {
    vtolgen_real eta1_dot = ZERO, ratio, sdot;
    if (pr1.d > ZERO)                                               /* (85) */
      eta1_dot = TWO * (vtolgen_real)(VTOLGEN_PROJECTION_N + 1)
                 * ipow(pr1.d, VTOLGEN_PROJECTION_N) * v3_dot(th1, th1_dot);
    ratio = pr1.eta2 / (pr1.eta2 - v3_dot(th1, tau2));
    sdot = v3_dot(tau2, th1_dot) + v3_dot(th1, ftau2);
    for (i = 0; i < 3; ++i)
      falpha[i] = -par->k_alpha1 * eta1_dot * pr1.eta2 * th1[i]
                  - par->k_alpha1 * pr1.eta1 * pr1.eta2 * th1_dot[i]
                  - par->k_alpha1 * pr1.eta1 * ratio * sdot * th1[i];
    m3_tmulv(CM(gtau2), th1, a);                                        /* theta1^T g_tau2 */
    m3_zero(galpha);
    m3_add_outer(-par->k_alpha1 * pr1.eta1 * ratio, th1, a, galpha);     /* (84) */
  }

  /* (86)-(87): q_bar' = f_q_bar + g_q_bar theta_a */
  m3_mulv(CM(Sz), fqt, fqbar);
  s = HALF * v3_dot(Qt + 1, Phi_fmud) - HALF * v3_dot(Qt + 1, Om);
  fqbar[2] += s;
  m3_mul(CM(Sz), CM(gqt), gqbar);
  m3_tmulv(CM(Phi_gmud), Qt + 1, a);                                    /* q~^T Phi g_mu_d */
  m3_add_outer(HALF, zh, a, gqbar);

  /* (88)-(89): h_beta1' = f_h_beta1 + g_h_beta1 theta_a */
  m3_mulv(par->Gamma_v, fv2, a);
  for (i = 0; i < 3; ++i) fhb1[i] = ref->r_d4[i] - gth1 * a[i] - gth1 * falpha[i];
  f_phi_73(pt, vt, A);                                              /* f_phi(p~, v~) */
  m3_mulv(CM(A), vt, a);
  m3_mulv(par->K_p, a, b);
  v3_axpy(-ONE, b, fhb1);
  m3_mulv(CM(phip), fv2, a);
  m3_mulv(par->K_p, a, b);
  v3_axpy(-ONE, b, fhb1);
  f_phi_73(vt, Kpzp, B);                                            /* f_phi(v~, K_p z(p~)) */
  m3_mulv(CM(B), fv2, a);
  v3_axpy(kv, a, fhb1);
  m3_mulv(CM(phip), vt, a);
  m3_mulv(par->K_p, a, b);
  m3_mulv(CM(phiv), b, a);
  v3_axpy(kv, a, fhb1);
  m3_mul(par->K_p, CM(phip), C);
  for (i = 0; i < 3; ++i)
    for (j = 0; j < 3; ++j)
      ghb1[i][j] = -gth1 * par->Gamma_v[i][j] - gth1 * galpha[i][j] - C[i][j] + kv * B[i][j];

  /* (90)-(91): f_Omega_d, g_Omega_d */
  Z1_appendix(&e, hb1, A);                                          /* Z1(mu_d, h_beta1) */
  m3_mulv(CM(A), fmud, f_Od);
  m3_mulv(CM(e.Phi), fhb1, a);
  v3_axpy(ONE, a, f_Od);
  m3_mulv(par->K_q, fqt, a);
  v3_axpy(-ONE, a, f_Od);
  m3_mul(CM(A), CM(gmud), g_Od);
  m3_mul(CM(e.Phi), CM(ghb1), B);
  m3_axpy(ONE, CM(B), g_Od);
  m3_mul(par->K_q, CM(gqt), B);
  m3_axpy(-ONE, CM(B), g_Od);
  {
    /* (2/gamma_q) [u_t^-1 S(q_bar) R Gv v~ (mu_d - g z)^T f_mu_d - u_t S(R Gv v~) f_q_bar
     *              - u_t S(q_bar) S(Omega) R Gv v~ + u_t S(q_bar) R Gv f_v2] */
    vtolgen_real Sqb[3][3], SRv[3][3], k2 = par->two_over_gamma_q, SqbRGv[3][3], RGv[3][3], d[3];
    m3_skew(qbar, Sqb);
    m3_skew(RGv_vt, SRv);
    m3_mulv(CM(Sqb), RGv_vt, a);                                        /* S(q_bar) R Gv v~ */
    for (i = 0; i < 3; ++i) d[i] = e.a1[i];                         /* (mu_d - g z)/u_t */
    v3_axpy(k2 * v3_dot(d, fmud), a, f_Od);
    m3_mulv(CM(SRv), fqbar, b);
    v3_axpy(-k2 * e.u_t, b, f_Od);
    v3_cross(Om, RGv_vt, b);
    m3_mulv(CM(Sqb), b, c);
    v3_axpy(-k2 * e.u_t, c, f_Od);
    m3_mul(CM(R), par->Gamma_v, RGv);
    m3_mul(CM(Sqb), CM(RGv), SqbRGv);
    m3_mulv(CM(SqbRGv), fv2, b);
    v3_axpy(k2 * e.u_t, b, f_Od);
    m3_tmulv(CM(gmud), d, b);                                           /* (mu_d - g z)^T g_mu_d / u_t */
    m3_add_outer(k2, a, b, g_Od);
    m3_mul(CM(SRv), CM(gqbar), B);
    m3_axpy(-k2 * e.u_t, CM(B), g_Od);
    m3_axpy(k2 * e.u_t, CM(SqbRGv), g_Od);
  }

  /* ---- the rotational design ---- */
  /* (11): Omega~ = Omega - Omega_d; (65) at theta_a = theta2_hat */
  for (i = 0; i < 3; ++i) Omega_tilde[i] = Om[i] - Omega_d[i];
  m3_mulv(CM(g_Od), th2, a);
  for (i = 0; i < 3; ++i) Od_dot[i] = f_Od[i] + a[i];
  /* (68): u = -g_q q~ + S(Omega) I_b Omega - S(z) R theta3 + I_b (f_Od + g_Od theta2) - K_w Omega~ */
  m3_mulv(par->inertia, Om, Ib_Om);
  v3_cross(Om, Ib_Om, a);
  m3_mulv(CM(R), th3, b);
  v3_cross(zh, b, c);
  m3_mulv(par->inertia, Od_dot, b);
  for (i = 0; i < 3; ++i) out->torque[i] = -gq * Qt[1 + i] + a[i] - c[i] + b[i];
  m3_mulv(par->K_w, Omega_tilde, a);
  v3_axpy(-ONE, a, out->torque);
  /* (69): theta2_hat' = g_th2 (tau + alpha(theta2_hat, delta_a, tau)), tau = -g_Od^T I_b Omega~ */
  m3_mulv(par->inertia, Omega_tilde, Ib_Omt);
  m3_tmulv(CM(g_Od), Ib_Omt, tau);
  v3_scale(-ONE, tau, tau);
  alpha_23(th2, par->delta2_sq, tau, par->k_alpha2, par->delta_alpha_sq, &pr2);
  for (i = 0; i < 3; ++i) out->theta2_dot[i] = par->gamma_theta2 * (tau[i] + pr2.alpha[i]);
  /* (70): theta3_hat' = g_th3 (tau + alpha(theta3_hat, delta_b, tau)), tau = -R^T S(z) Omega~ */
  v3_cross(zh, Omega_tilde, a);
  m3_tmulv(CM(R), a, tau);
  v3_scale(-ONE, tau, tau);
  alpha_23(th3, par->delta3_sq, tau, par->k_alpha3, par->delta_alpha_sq, &pr3);
  for (i = 0; i < 3; ++i) out->theta3_dot[i] = par->gamma_theta3 * (tau[i] + pr3.alpha[i]);

  /* the other outputs */
  out->u_t = e.u_t;
  out->thrust = par->mass * e.u_t;
  out->c1 = e.c1;
  for (i = 0; i < 3; ++i) {
    out->theta1_dot[i] = th1_dot[i];
    out->omega_d[i] = Omega_d[i];
    out->mu_d[i] = mu_d[i];
  }
  for (i = 0; i < 4; ++i) {
    out->q_d[i] = Qd[i];
    out->q_tilde[i] = Qt[i];
  }
  for (i = 0; i < 3; ++i) {
    sig->f_omega_d[i] = f_Od[i];
    for (j = 0; j < 3; ++j) sig->g_omega_d[i][j] = g_Od[i][j];
  }
}

void vtolgen_handc_controller(const vtolgen_state *x, const vtolgen_estimates *est,
                              const vtolgen_reference *ref, const vtolgen_derived *par,
                              vtolgen_outputs *out)
{
  vtolgen_signals unused;
  handc_chain(x, est, ref, par, out, &unused);
}

void vtolgen_handc_controller_signals(const vtolgen_state *x, const vtolgen_estimates *est,
                                      const vtolgen_reference *ref, const vtolgen_derived *par,
                                      vtolgen_signals *sig)
{
  vtolgen_outputs unused;
  handc_chain(x, est, ref, par, &unused, sig);
}

/* --- parameters (done once) ---------------------------------------------------------------- */

/* (24): k_alpha = (2 (eps^2 + 2 eps delta)^(n+1) delta^2)^-1 */
static vtolgen_real k_alpha_24(vtolgen_real delta, vtolgen_real eps)
{
  return ONE / (TWO * ipow(eps * eps + TWO * eps * delta, VTOLGEN_PROJECTION_N + 1) * delta * delta);
}

void vtolgen_handc_derive(const vtolgen_config *cfg, vtolgen_derived *par)
{
  const vtolgen_real (*G)[3] = cfg->Gamma_v;
  vtolgen_real det, d1 = cfg->delta_a + cfg->k_theta;
  int i, j;
  par->gravity = cfg->gravity;
  par->mass = cfg->mass;
  /* K_p = k_1 Gamma_v^-1 (adjugate / determinant) */
  det = G[0][0] * (G[1][1] * G[2][2] - G[1][2] * G[2][1])
        - G[0][1] * (G[1][0] * G[2][2] - G[1][2] * G[2][0])
        + G[0][2] * (G[1][0] * G[2][1] - G[1][1] * G[2][0]);
  par->K_p[0][0] = G[1][1] * G[2][2] - G[1][2] * G[2][1];
  par->K_p[0][1] = G[0][2] * G[2][1] - G[0][1] * G[2][2];
  par->K_p[0][2] = G[0][1] * G[1][2] - G[0][2] * G[1][1];
  par->K_p[1][0] = G[1][2] * G[2][0] - G[1][0] * G[2][2];
  par->K_p[1][1] = G[0][0] * G[2][2] - G[0][2] * G[2][0];
  par->K_p[1][2] = G[0][2] * G[1][0] - G[0][0] * G[1][2];
  par->K_p[2][0] = G[1][0] * G[2][1] - G[1][1] * G[2][0];
  par->K_p[2][1] = G[0][1] * G[2][0] - G[0][0] * G[2][1];
  par->K_p[2][2] = G[0][0] * G[1][1] - G[0][1] * G[1][0];
  for (i = 0; i < 3; ++i)
    for (j = 0; j < 3; ++j) {
      par->K_p[i][j] *= cfg->k1 / det;
      par->inertia[i][j] = cfg->inertia[i][j];
      par->Gamma_v[i][j] = G[i][j];
      par->gamma_theta1_Gamma_v[i][j] = cfg->gamma_theta1 * G[i][j];
      par->K_q[i][j] = cfg->K_q[i][j];
      par->K_w[i][j] = cfg->K_w[i][j];
    }
  par->k_v = cfg->kv;
  par->k_theta = cfg->k_theta;
  par->K_v = cfg->kv + cfg->k_theta;
  par->gamma_q_K_v = cfg->gamma_q * par->K_v;
  par->gamma_q = cfg->gamma_q;
  par->two_over_gamma_q = TWO / cfg->gamma_q;
  par->gamma_theta1 = cfg->gamma_theta1;
  par->gamma_theta2 = cfg->gamma_theta2;
  par->gamma_theta3 = cfg->gamma_theta3;
  par->k_theta_over_gamma_theta1 = cfg->k_theta / cfg->gamma_theta1;
  par->delta1_sq = d1 * d1;
  par->k_alpha1 = k_alpha_24(d1, cfg->eps_alpha[0]);
  par->delta2_sq = cfg->delta_a * cfg->delta_a;
  par->k_alpha2 = k_alpha_24(cfg->delta_a, cfg->eps_alpha[1]);
  par->delta3_sq = cfg->delta_b * cfg->delta_b;
  par->k_alpha3 = k_alpha_24(cfg->delta_b, cfg->eps_alpha[2]);
  par->delta_alpha_sq = cfg->delta_alpha * cfg->delta_alpha;
}
