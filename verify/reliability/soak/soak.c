/* soak.c — the soak driver (verify/reliability/soak_driver.py runs it; docs/reliability.md reports it):
 * a long closed-loop flight with the C runtime (runtime/vtolgen_runtime.h) in the loop, built
 * in float (-DVTOLGEN_FLOAT, what a Cortex-M4F flies) or in double, around the double-precision
 * plant (3)-(6) of soak_plant.c, along the timeline of a scenario file (soak_scenario.h):
 * a C^4 reference that moves and circles, a wind that changes, injected sensor faults.
 *
 *   soak --scenario FILE [--twin] [--trace FILE --trace-every N] [--progress]
 *   soak --open-loop N --dump FILE [--seed S]
 *
 * A scenario with a `length_unit c` line (the length-unit extension, runtime/vtolgen_units.h)
 * flies every instance through vtolgen_units_params / vtolgen_units_step in that unit.
 *
 * Closed loop: every 1/rate s the controller steps on the MEASURED state (the true state,
 * rounded to vtolgen_real, except while a fault corrupts it) and the plant integrates `substeps`
 * RK4 steps with the output held. The driver applies whatever the runtime returns: the
 * header's fallback (hover thrust, zero torque) on an error status; it has no failsafe of its
 * own, so the faults test the runtime alone. Faults:
 *   nan_p, nan_v, nan_q, nan_w  that part of the measured state is NaN for `duration` s
 *   freeze_q                    the measured quaternion stays at its value at t_start
 *   dt_spike                    the loop stalls for `arg` s (the plant runs on, the command
 *                               held), the next step gets the long dt; then for `duration` s
 *                               every step gets a corrupt dt from {10 s, 0, -h, NaN, +Inf, 1e-9}
 * Every step checks: the estimates are finite and ||theta_i|| <= delta_i + eps_alpha, the
 * outputs finite; it records the tracking error ||p - r||. Per fault: the pre-fault level
 * (max over window_pre s before), the peak, and when the error is back below the pre-fault
 * level for good (within window_post s after the fault). --twin steps a second instance with
 * the same inputs (compared bitwise every step) and a third with other inputs interleaved.
 * The result is one JSON object on stdout, with a 64-bit FNV-1a hash of every step's status,
 * outputs and estimates (the determinism checks compare it across runs and builds).
 *
 * Open loop (--open-loop N): N steps on pseudo-random states and setpoints (xorshift64*,
 * seeded), no plant; writes each step's status, outputs and estimates as raw vtolgen_real to the
 * dump file (for comparing builds, e.g. -O0 against -O2) and prints the hash.
 *
 * Test code: uses stdio, and double beside the float controller on purpose (the plant).
 */
#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "soak_plant.h"
#include "soak_scenario.h"
#include "vtolgen_runtime.h"
#include "vtolgen_units.h"

#ifdef VTOLGEN_FLOAT
#define PRECISION "float"
#else
#define PRECISION "double"
#endif

/* --- the hash ------------------------------------------------------------------------------ */

static uint64_t fnv1a(uint64_t h, const void *data, size_t n)
{
  const unsigned char *p = (const unsigned char *)data;
  size_t i;
  for (i = 0; i < n; ++i) {
    h ^= p[i];
    h *= 1099511628211ULL;
  }
  return h;
}
#define FNV_OFFSET 14695981039346656037ULL

static uint64_t hash_step(uint64_t h, int st, const vtolgen_outputs *o, const vtolgen_estimates *e)
{
  h = fnv1a(h, &st, sizeof st);
  h = fnv1a(h, o, sizeof *o);
  return fnv1a(h, e, sizeof *e);
}

/* --- small helpers ----------------------------------------------------------------------------- */

static double norm3(const double v[3]) { return sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2]); }

static double norm3r(const vtolgen_real v[3])
{
  double a = (double)v[0], b = (double)v[1], c = (double)v[2];
  return sqrt(a * a + b * b + c * c);
}

static int all_finite_r(const vtolgen_real *a, size_t n)
{
  size_t i;
  for (i = 0; i < n; ++i)
    if (!isfinite(a[i])) return 0;
  return 1;
}

static void params_from_flat(const double *flat, vtolgen_rt_params *p)
{
  vtolgen_real a[VTOLGEN_RT_PARAMS_SIZE];
  int i;
  for (i = 0; i < VTOLGEN_RT_PARAMS_SIZE; ++i) a[i] = (vtolgen_real)flat[i];
  memcpy(p, a, sizeof a); /* packed: checked by the runtime at compile time */
}

/* The length-unit extension (runtime/vtolgen_units.h): a scenario with `length_unit c` flies the
 * runtime in a length unit of c metres (saturation widths c m, c m/s), SI in and out as a flight
 * stack calls it; without that line the runtime is stepped directly (the paper's widths). The
 * objects hold their estimates in the unit; est_si gives them in SI (m/s^2, N m). */
static vtolgen_rt_status soak_step(vtolgen_rt *rt, const soak_scenario *sc, const vtolgen_state *x,
                                   const vtolgen_reference *sp, vtolgen_real dt, vtolgen_outputs *out)
{
  return sc->has_length_unit ? vtolgen_units_step(rt, (vtolgen_real)sc->length_unit, x, sp, dt, out)
                             : vtolgen_rt_step(rt, x, sp, dt, out);
}

static vtolgen_estimates est_si(const vtolgen_rt *rt, const soak_scenario *sc)
{
  vtolgen_estimates e = rt->est;
  if (sc->has_length_unit) (void)vtolgen_units_get_estimates(rt, (vtolgen_real)sc->length_unit, &e);
  return e;
}

static int init_all(const soak_scenario *sc, vtolgen_rt_params *prm, vtolgen_rt *const *objs, int n)
{
  vtolgen_rt_status st;
  int i;
  params_from_flat(sc->prm, prm);
  if (sc->has_length_unit) {
    st = vtolgen_units_params(prm, (vtolgen_real)sc->length_unit, prm); /* in place */
    if (st != VTOLGEN_RT_OK) {
      fprintf(stderr, "soak: vtolgen_units_params rejected the length unit %g: %s\n",
              sc->length_unit, vtolgen_rt_status_name(st));
      return 0;
    }
  }
  for (i = 0; i < n; ++i) {
    st = vtolgen_rt_init(objs[i], prm);
    if (st != VTOLGEN_RT_OK) {
      fprintf(stderr, "soak: vtolgen_rt_init rejected the parameters%s: %s\n",
              sc->has_length_unit ? " (in the length unit)" : "", vtolgen_rt_status_name(st));
      return 0;
    }
  }
  return 1;
}

static void measure(const soak_state *x, vtolgen_state *m)
{
  int i;
  for (i = 0; i < 3; ++i) {
    m->p[i] = (vtolgen_real)SOAK_P(x)[i];
    m->v[i] = (vtolgen_real)SOAK_V(x)[i];
    m->omega[i] = (vtolgen_real)SOAK_W(x)[i];
  }
  for (i = 0; i < 4; ++i) m->q[i] = (vtolgen_real)SOAK_Q(x)[i];
}

static void setpoint_of(double ref[5][3], vtolgen_reference *sp)
{
  int i;
  for (i = 0; i < 3; ++i) {
    sp->r[i] = (vtolgen_real)ref[0][i];
    sp->r_d1[i] = (vtolgen_real)ref[1][i];
    sp->r_d2[i] = (vtolgen_real)ref[2][i];
    sp->r_d3[i] = (vtolgen_real)ref[3][i];
    sp->r_d4[i] = (vtolgen_real)ref[4][i];
  }
  sp->psi = sp->psi_d1 = sp->psi_d2 = VTOLGEN_R(0.0);  /* heading (extension): the paper's north */
}

/* --- the per-fault record ------------------------------------------------------------------------ */

typedef struct {
  double t_end;          /* end of the corrupt input (stall + duration for dt_spike) */
  double e_pre;          /* max tracking error over [t0 - window_pre, t0) */
  double e_peak;         /* max over [t0, t_end + window_post) */
  double e_last;         /* max over the last second of [t_end, t_end + window_post) */
  double t_last_above;   /* last time in [t_end, t_end + window_post) with e >= e_pre */
  int above_seen;
  double t_last_above_band; /* the same with e >= e_pre + band */
  int above_band_seen;
  double dev_pre;        /* max ||p - p_shadow|| over [t0 - window_pre, t0) */
  double dev_peak;       /* max ||p - p_shadow|| over [t0, t_end + window_post) */
  double dev_last;       /* max ||p - p_shadow|| over the last second of the window */
  unsigned long errors;  /* error statuses during the fault */
  int started;           /* fault active already processed (for freeze) */
  vtolgen_real q_frozen[4];
} fault_rec;

/* --- closed loop ------------------------------------------------------------------------------- */

typedef struct {
  int twin, progress;
  const char *trace_path;
  long trace_every;
} options;

static int check_schedule(const soak_scenario *sc, const fault_rec *rec)
{
  int f, k;
  for (f = 0; f < sc->n_faults; ++f) {
    double lo = sc->faults[f].t0 - sc->window_pre, hi = rec[f].t_end + sc->window_post;
    /* a transition inside the analysis window would make "back below the pre-fault level"
     * compare two different flights */
    for (k = 0; k < sc->n_moves; ++k)
      if (sc->moves[k].t0 + sc->moves[k].T > lo && sc->moves[k].t0 < hi) goto bad;
    for (k = 0; k < sc->n_winds; ++k)
      if (sc->winds[k].t0 + sc->winds[k].T > lo && sc->winds[k].t0 < hi) goto bad;
    for (k = 0; k < sc->n_circles; ++k) {
      const soak_circle *c = &sc->circles[k];
      if ((c->t_on + c->T_ramp > lo && c->t_on < hi) || (c->t_off + c->T_ramp > lo && c->t_off < hi))
        goto bad;
    }
    for (k = 0; k < sc->n_faults; ++k)
      if (k != f && sc->faults[k].t0 < hi && rec[k].t_end + sc->window_post > lo) goto bad;
    if (lo < 0.0 || hi > sc->duration) goto bad;
    continue;
  bad:
    fprintf(stderr, "soak: fault %d (%s at %g s): its window [%g, %g] s overlaps a reference, "
                    "wind or fault transition, or the ends of the run\n",
            f, soak_fault_name(sc->faults[f].kind), sc->faults[f].t0, lo, hi);
    return 0;
  }
  return 1;
}

static int run_closed_loop(const soak_scenario *sc, const options *opt)
{
  const double h = 1.0 / sc->rate;
  const long n_steps = (long)floor(sc->duration * sc->rate + 0.5);
  static const double bad_dt[6] = {10.0, 0.0, -1.0, NAN, INFINITY, 1e-9};
  vtolgen_rt_params prm;
  static vtolgen_rt ctl, twin_b, twin_c, shadow; /* static: the objects hold work buffers */
  vtolgen_rt *const objs[4] = {&ctl, &shadow, &twin_b, &twin_c}; /* the twins with --twin */
  const int n_objs = opt->twin ? 4 : 2;
  soak_plant P;
  soak_state x, xs; /* the flight, and its shadow: the same flight without the faults */
  double T_shadow, u_shadow[3], dev, worst_dev = 0.0;
  unsigned long shadow_errors = 0;
  fault_rec rec[SOAK_MAX_EVENTS];
  double bound[3], ref[5][3], u_applied[3] = {0, 0, 0}, T_applied = 0.0;
  double worst_e = 0.0, worst_e_nominal = 0.0, worst_ratio[3] = {0, 0, 0}, worst_thrust = 0.0;
  double worst_torque = 0.0, min_ut = INFINITY, worst_att = 0.0, worst_rate = 0.0;
  double worst_acc = 0.0, worst_acc_z = -INFINITY, e = 0.0, t = 0.0;
  double wind_err[SOAK_MAX_EVENTS + 1][3];
  unsigned long status_count[64], nonfinite_est = 0, nonfinite_out = 0, over_bound = 0;
  unsigned long unexpected_errors = 0, twin_mismatch = 0, ok_steps = 0, calls = 0;
  long k, stall_left = 0, stall_steps = 0, next_wind = 0;
  uint64_t hash = FNV_OFFSET;
  FILE *trace = NULL;
  double trace_emax = 0.0;
  clock_t c0 = clock();
  int i, f, st;

  memset(status_count, 0, sizeof status_count);
  if (!init_all(sc, &prm, objs, n_objs)) return 2;
  if (sc->has_estimates0) { /* warm start (SI), e.g. estimates persisted from a previous flight */
    vtolgen_estimates e0;
    vtolgen_real a[VTOLGEN_ESTIMATES_SIZE];
    for (i = 0; i < VTOLGEN_ESTIMATES_SIZE; ++i) a[i] = (vtolgen_real)sc->estimates0[i];
    memcpy(&e0, a, sizeof a);
    for (i = 0; i < n_objs; ++i) {
      st = (int)(sc->has_length_unit
                     ? vtolgen_units_set_estimates(objs[i], (vtolgen_real)sc->length_unit, &e0)
                     : vtolgen_rt_set_estimates(objs[i], &e0));
      if (st != VTOLGEN_RT_OK) {
        fprintf(stderr, "soak: %s rejected estimates0: %s\n",
                sc->has_length_unit ? "vtolgen_units_set_estimates" : "vtolgen_rt_set_estimates",
                vtolgen_rt_status_name((vtolgen_rt_status)st));
        return 2;
      }
    }
  }
  /* delta_i + eps_alpha of the parameters in force (in the length unit when there is one, as the
   * estimates in the objects; rounded to vtolgen_real), summed in double */
  bound[0] = (double)prm.cfg.delta_a + (double)prm.cfg.k_theta + (double)prm.cfg.eps_alpha[0];
  bound[1] = (double)prm.cfg.delta_a + (double)prm.cfg.eps_alpha[1];
  bound[2] = (double)prm.cfg.delta_b + (double)prm.cfg.eps_alpha[2];

  memset(&P, 0, sizeof P);
  P.m = sc->prm[0];
  P.g = sc->prm[1];
  for (i = 0; i < 9; ++i) P.Ib[i / 3][i % 3] = sc->prm[2 + i];
  P.eps_M = sc->eps_M;
  P.coupling_gain = sc->coupling ? 1.0 / (P.m * sc->lever_arm) : 0.0;
  P.wind = soak_wind;
  P.wind_ctx = sc;
  if (!soak_plant_init(&P)) {
    fprintf(stderr, "soak: singular inertia\n");
    return 2;
  }
  memcpy(x.s, sc->start, sizeof x.s);
  xs = x;

  memset(rec, 0, sizeof rec);
  for (f = 0; f < sc->n_faults; ++f) {
    const soak_fault *ft = &sc->faults[f];
    rec[f].t_end = ft->t0 + ft->duration + (ft->kind == SOAK_FAULT_DT_SPIKE ? ft->arg : 0.0);
  }
  if (!check_schedule(sc, rec)) return 2;
  if (opt->trace_path) {
    trace = fopen(opt->trace_path, "w");
    if (!trace) {
      fprintf(stderr, "soak: cannot write %s\n", opt->trace_path);
      return 2;
    }
    fprintf(trace, "t,e_max,theta1,theta2,theta3,theta1_err,thrust,status\n");
  }

  for (k = 0; k < n_steps; ++k) {
    vtolgen_state meas;
    vtolgen_reference sp;
    vtolgen_outputs out;
    double dt = h, F[3];
    int in_fault = 0, call = 1;
    t = (double)k * h;
    soak_reference(sc, t, ref);
    setpoint_of(ref, &sp);
    measure(&x, &meas);
    e = sqrt((SOAK_P(&x)[0] - ref[0][0]) * (SOAK_P(&x)[0] - ref[0][0])
             + (SOAK_P(&x)[1] - ref[0][1]) * (SOAK_P(&x)[1] - ref[0][1])
             + (SOAK_P(&x)[2] - ref[0][2]) * (SOAK_P(&x)[2] - ref[0][2]));
    if (!isfinite(e)) {
      fprintf(stderr, "soak: the plant diverged at t = %.3f s\n", t);
      return 3;
    }
    /* the shadow flight: clean measurements, dt = h always */
    {
      vtolgen_state ms;
      vtolgen_outputs os;
      measure(&xs, &ms);
      if (soak_step(&shadow, sc, &ms, &sp, (vtolgen_real)h, &os) != VTOLGEN_RT_OK) shadow_errors++;
      T_shadow = (double)os.thrust;
      for (i = 0; i < 3; ++i) u_shadow[i] = (double)os.torque[i];
      dev = 0.0;
      for (i = 0; i < 3; ++i) dev += (SOAK_P(&x)[i] - SOAK_P(&xs)[i]) * (SOAK_P(&x)[i] - SOAK_P(&xs)[i]);
      dev = sqrt(dev);
      if (dev > worst_dev) worst_dev = dev;
    }
    {
      double a = norm3(ref[2]);
      if (a > worst_acc) worst_acc = a;
      if (ref[2][2] > worst_acc_z) worst_acc_z = ref[2][2];
    }
    /* the wind plateau that ends now: estimation errors against the true theta_a, theta_b */
    while (next_wind < sc->n_winds && t >= sc->winds[next_wind].t0) {
      double d1[3], d2[3], d3[3];
      const vtolgen_estimates es = est_si(&ctl, sc);
      soak_wind(sc, t, F); /* still the plateau's F_d: the transition starts now */
      for (i = 0; i < 3; ++i) {
        d1[i] = (double)es.theta1[i] - F[i] / P.m;   /* theta_a = F_d / m */
        d2[i] = (double)es.theta2[i] - F[i] / P.m;
        d3[i] = (double)es.theta3[i] - P.eps_M * F[i]; /* theta_b = eps_M F_d */
      }
      wind_err[next_wind][0] = norm3(d1);
      wind_err[next_wind][1] = norm3(d2);
      wind_err[next_wind][2] = norm3(d3);
      next_wind++;
    }

    /* faults: corrupt the measurement or the timing */
    for (f = 0; f < sc->n_faults; ++f) {
      const soak_fault *ft = &sc->faults[f];
      fault_rec *r = &rec[f];
      if (t >= ft->t0 - sc->window_pre && t < ft->t0) {
        if (e > r->e_pre) r->e_pre = e;
        if (dev > r->dev_pre) r->dev_pre = dev;
      }
      if (t >= ft->t0 && t < r->t_end + sc->window_post) {
        if (e > r->e_peak) r->e_peak = e;
        if (dev > r->dev_peak) r->dev_peak = dev;
        if (t >= r->t_end + sc->window_post - 1.0 && dev > r->dev_last) r->dev_last = dev;
      }
      if (t >= r->t_end && t < r->t_end + sc->window_post) {
        if (e >= r->e_pre) {
          r->t_last_above = t;
          r->above_seen = 1;
        }
        if (e >= r->e_pre + sc->band) {
          r->t_last_above_band = t;
          r->above_band_seen = 1;
        }
        if (t >= r->t_end + sc->window_post - 1.0 && e > r->e_last) r->e_last = e;
      }
      if (t < ft->t0 || t >= r->t_end) continue;
      in_fault = 1;
      switch (ft->kind) {
      case SOAK_FAULT_NAN_P:
        for (i = 0; i < 3; ++i) meas.p[i] = (vtolgen_real)NAN;
        break;
      case SOAK_FAULT_NAN_V:
        for (i = 0; i < 3; ++i) meas.v[i] = (vtolgen_real)NAN;
        break;
      case SOAK_FAULT_NAN_Q:
        for (i = 0; i < 4; ++i) meas.q[i] = (vtolgen_real)NAN;
        break;
      case SOAK_FAULT_NAN_W:
        for (i = 0; i < 3; ++i) meas.omega[i] = (vtolgen_real)NAN;
        break;
      case SOAK_FAULT_FREEZE_Q:
        if (!r->started) memcpy(r->q_frozen, meas.q, sizeof r->q_frozen);
        memcpy(meas.q, r->q_frozen, sizeof r->q_frozen);
        break;
      case SOAK_FAULT_DT_SPIKE:
        if (!r->started) {
          stall_left = (long)floor(ft->arg * sc->rate + 0.5);
          stall_steps = stall_left;
        }
        if (stall_left > 0) {
          call = 0;
          stall_left--;
        } else if (stall_steps > 0) {
          dt = (double)(stall_steps + 1) * h; /* the step after the stall: the long dt */
          stall_steps = 0;
        } else {
          long j = (long)floor((t - ft->t0 - ft->arg) * sc->rate + 0.5);
          dt = bad_dt[((j % 6) + 6) % 6];
          if (dt < 0.0) dt = -h;
        }
        break;
      default:
        break;
      }
      r->started = 1;
    }

    if (call) {
      vtolgen_estimates est;
      calls++;
      st = soak_step(&ctl, sc, &meas, &sp, (vtolgen_real)dt, &out);
      if (st >= 0 && st < 64) status_count[st]++;
      if (st == VTOLGEN_RT_OK) {
        ok_steps++;
      } else if (!in_fault) {
        unexpected_errors++;
        if (unexpected_errors <= 5)
          fprintf(stderr, "soak: %s at t = %.3f s outside any fault\n",
                  vtolgen_rt_status_name(st), t);
      } else {
        for (f = 0; f < sc->n_faults; ++f)
          if (t >= sc->faults[f].t0 && t < rec[f].t_end) rec[f].errors++;
      }
      if (opt->twin) {
        vtolgen_outputs ob, oc;
        vtolgen_state other = meas;
        int sb, sc_;
        other.p[0] += VTOLGEN_R(0.5); /* other traffic on a third object, in between */
        sc_ = soak_step(&twin_c, sc, &other, &sp, (vtolgen_real)h, &oc);
        (void)sc_;
        sb = soak_step(&twin_b, sc, &meas, &sp, (vtolgen_real)dt, &ob);
        if (sb != st || memcmp(&ob, &out, sizeof ob) != 0
            || memcmp(&twin_b.est, &ctl.est, sizeof ctl.est) != 0)
          twin_mismatch++;
      }
      vtolgen_rt_get_estimates(&ctl, &est);
      hash = hash_step(hash, st, &out, &est);
      if (!all_finite_r(&est.theta1[0], 3) || !all_finite_r(est.theta2, 3)
          || !all_finite_r(est.theta3, 3))
        nonfinite_est++;
      {
        double n[3];
        n[0] = norm3r(est.theta1);
        n[1] = norm3r(est.theta2);
        n[2] = norm3r(est.theta3);
        for (i = 0; i < 3; ++i) {
          if (n[i] / bound[i] > worst_ratio[i]) worst_ratio[i] = n[i] / bound[i];
          if (!(n[i] <= bound[i])) over_bound++;
        }
      }
      {
        vtolgen_real flat[VTOLGEN_OUTPUTS_SIZE];
        memcpy(flat, &out, sizeof flat); /* packed: checked by the runtime at compile time */
        if (!all_finite_r(flat, VTOLGEN_OUTPUTS_SIZE)) nonfinite_out++;
      }
      T_applied = (double)out.thrust;
      for (i = 0; i < 3; ++i) u_applied[i] = (double)out.torque[i];
      if (st == VTOLGEN_RT_OK) {
        double tq = sqrt(u_applied[0] * u_applied[0] + u_applied[1] * u_applied[1]
                         + u_applied[2] * u_applied[2]);
        double q0 = fabs((double)out.q_tilde[0]);
        double att = 2.0 * acos(q0 > 1.0 ? 1.0 : q0);
        if (T_applied > worst_thrust) worst_thrust = T_applied;
        if (tq > worst_torque) worst_torque = tq;
        if ((double)out.u_t < min_ut) min_ut = (double)out.u_t;
        if (att > worst_att) worst_att = att;
      }
    }
    if (e > worst_e) worst_e = e;
    {
      int near_fault = 0;
      for (f = 0; f < sc->n_faults; ++f)
        if (t >= sc->faults[f].t0 && t < rec[f].t_end + sc->window_post) near_fault = 1;
      /* the initial transient (the start is off the reference) is not "nominal" either */
      if (!near_fault && t >= sc->window_post && e > worst_e_nominal) worst_e_nominal = e;
    }
    {
      double wr = norm3(SOAK_W(&x));
      if (wr > worst_rate) worst_rate = wr;
    }
    if (trace) {
      if (e > trace_emax) trace_emax = e;
      if (k % opt->trace_every == opt->trace_every - 1) {
        double ta[3], d1[3];
        const vtolgen_estimates es = est_si(&ctl, sc);
        soak_wind(sc, t, F);
        for (i = 0; i < 3; ++i) {
          ta[i] = F[i] / P.m;
          d1[i] = (double)es.theta1[i] - ta[i];
        }
        fprintf(trace, "%.3f,%.6e,%.6e,%.6e,%.6e,%.6e,%.6e,%d\n", t, trace_emax,
                norm3r(es.theta1), norm3r(es.theta2), norm3r(es.theta3),
                norm3(d1), T_applied, call ? st : -1);
        trace_emax = 0.0;
      }
    }
    if (opt->progress && n_steps >= 10 && k % (n_steps / 10) == 0 && k > 0)
      fprintf(stderr, "soak: %ld%% (t = %.0f s)\n", 100 * k / n_steps, t);

    /* the plant over one period with the command held (ZOH) */
    for (i = 0; i < sc->substeps; ++i) {
      double hs = h / (double)sc->substeps;
      double qn = soak_plant_rk4(&P, t + (double)i * hs, hs, &x, T_applied, u_applied);
      double qs = soak_plant_rk4(&P, t + (double)i * hs, hs, &xs, T_shadow, u_shadow);
      if (!(qn > 0.0) || !isfinite(qn) || !(qs > 0.0) || !isfinite(qs)) {
        fprintf(stderr, "soak: the plant diverged at t = %.3f s\n", t);
        return 3;
      }
    }
  }
  if (trace) fclose(trace);

  /* --- the report ----------------------------------------------------------------------- */
  {
    double wall = (double)(clock() - c0) / (double)CLOCKS_PER_SEC;
    double F[3], ta[3], tb[3], d1[3], d2[3], d3[3];
    const vtolgen_estimates es = est_si(&ctl, sc);
    soak_wind(sc, t, F);
    for (i = 0; i < 3; ++i) {
      ta[i] = F[i] / P.m;
      tb[i] = P.eps_M * F[i];
      d1[i] = (double)es.theta1[i] - ta[i];
      d2[i] = (double)es.theta2[i] - ta[i];
      d3[i] = (double)es.theta3[i] - tb[i];
    }
    printf("{\n  \"precision\": \"%s\", \"steps\": %ld, \"controller_calls\": %lu, "
           "\"sim_time_s\": %.6g, \"rate_hz\": %.6g, \"cpu_time_s\": %.3f,\n",
           PRECISION, n_steps, calls, (double)n_steps * h, sc->rate, wall);
    printf("  \"hash\": \"%016llx\",\n", (unsigned long long)hash);
    printf("  \"status_counts\": {");
    for (i = 0, f = 0; i < 64; ++i)
      if (status_count[i]) printf("%s\"%s\": %lu", f++ ? ", " : "", vtolgen_rt_status_name(i), status_count[i]);
    printf("},\n");
    printf("  \"ok_steps\": %lu, \"unexpected_errors\": %lu, \"nonfinite_estimates\": %lu, "
           "\"nonfinite_outputs\": %lu, \"estimates_over_bound\": %lu, \"twin\": %s, "
           "\"twin_mismatches\": %lu, \"shadow_errors\": %lu,\n",
           ok_steps, unexpected_errors, nonfinite_est, nonfinite_out, over_bound,
           opt->twin ? "true" : "false", twin_mismatch, shadow_errors);
    printf("  \"worst\": {\"tracking_error_m\": %.6e, \"tracking_error_nominal_m\": %.6e, "
           "\"theta_ratio\": [%.9f, %.9f, %.9f], \"thrust_N\": %.6e, \"torque_Nm\": %.6e, "
           "\"min_u_t\": %.6e, \"attitude_error_rad\": %.6e, \"body_rate_rad_s\": %.6e, "
           "\"ref_accel\": %.6e, \"ref_accel_z\": %.6e, \"fault_deviation_m\": %.6e},\n",
           worst_e, worst_e_nominal, worst_ratio[0], worst_ratio[1], worst_ratio[2],
           worst_thrust, worst_torque, min_ut, worst_att, worst_rate, worst_acc, worst_acc_z,
           worst_dev);
    printf("  \"final\": {\"tracking_error_m\": %.6e, \"theta1_err\": %.6e, \"theta2_err\": "
           "%.6e, \"theta3_err\": %.6e},\n", e, norm3(d1), norm3(d2), norm3(d3));
    printf("  \"wind_changes\": [");
    for (k = 0; k < next_wind; ++k)
      printf("%s{\"t\": %.3f, \"theta1_err\": %.6e, \"theta2_err\": %.6e, \"theta3_err\": %.6e}",
             k ? ", " : "", sc->winds[k].t0, wind_err[k][0], wind_err[k][1], wind_err[k][2]);
    printf("],\n  \"faults\": [\n");
    for (f = 0; f < sc->n_faults; ++f) {
      const fault_rec *r = &rec[f];
      double t_rec = r->above_seen ? r->t_last_above + h - r->t_end : 0.0;
      double t_rec_band = r->above_band_seen ? r->t_last_above_band + h - r->t_end : 0.0;
      printf("    {\"kind\": \"%s\", \"t_start\": %.3f, \"t_end\": %.3f, \"errors\": %lu, "
             "\"e_pre\": %.6e, \"e_peak\": %.6e, \"e_last_second\": %.6e, "
             "\"t_recover_s\": %.4f, \"t_recover_band_s\": %.4f, \"band_m\": %.3e, "
             "\"window_post_s\": %.3f, \"dev_pre\": %.6e, "
             "\"dev_peak\": %.6e, \"dev_last_second\": %.6e}%s\n",
             soak_fault_name(sc->faults[f].kind), sc->faults[f].t0, r->t_end, r->errors,
             r->e_pre, r->e_peak, r->e_last, t_rec, t_rec_band, sc->band, sc->window_post,
             r->dev_pre, r->dev_peak,
             r->dev_last,
             f + 1 < sc->n_faults ? "," : "");
    }
    printf("  ]\n}\n");
  }
  return 0;
}

/* --- open loop ---------------------------------------------------------------------------------- */

static uint64_t xs_state;
static double rnd(void) /* xorshift64*, uniform in [-1, 1) */
{
  xs_state ^= xs_state >> 12;
  xs_state ^= xs_state << 25;
  xs_state ^= xs_state >> 27;
  return (double)((xs_state * 2685821657736338717ULL) >> 11) * (2.0 / 9007199254740992.0) - 1.0;
}

static int run_open_loop(const soak_scenario *sc, long n, const char *dump_path, uint64_t seed)
{
  vtolgen_rt_params prm;
  static vtolgen_rt ctl;
  FILE *dump;
  uint64_t hash = FNV_OFFSET;
  long k;
  int i;
  unsigned long counts[64];
  memset(counts, 0, sizeof counts);
  {
    vtolgen_rt *const objs[1] = {&ctl};
    if (!init_all(sc, &prm, objs, 1)) return 2;
  }
  dump = fopen(dump_path, "wb");
  if (!dump) {
    fprintf(stderr, "soak: cannot write %s\n", dump_path);
    return 2;
  }
  xs_state = seed ? seed : 88172645463325252ULL;
  for (k = 0; k < n; ++k) {
    vtolgen_state x;
    vtolgen_reference sp;
    vtolgen_outputs out;
    vtolgen_estimates est;
    double q[4], qn = 0.0;
    vtolgen_real st_r;
    int st;
    for (i = 0; i < 3; ++i) {
      x.p[i] = (vtolgen_real)(3.0 * rnd());
      x.v[i] = (vtolgen_real)(2.0 * rnd());
      x.omega[i] = (vtolgen_real)(3.0 * rnd());
      sp.r[i] = (vtolgen_real)(3.0 * rnd());
      sp.r_d1[i] = (vtolgen_real)(1.0 * rnd());
      sp.r_d2[i] = (vtolgen_real)(0.8 * rnd());
      sp.r_d3[i] = (vtolgen_real)(0.5 * rnd());
      sp.r_d4[i] = (vtolgen_real)(0.5 * rnd());
    }
    sp.psi = (vtolgen_real)(3.0 * rnd());  /* heading (extension) */
    sp.psi_d1 = (vtolgen_real)(1.0 * rnd());
    sp.psi_d2 = (vtolgen_real)(1.0 * rnd());
    for (i = 0; i < 4; ++i) {
      q[i] = rnd();
      qn += q[i] * q[i];
    }
    qn = sqrt(qn);
    for (i = 0; i < 4; ++i) x.q[i] = (vtolgen_real)(q[i] / qn);
    st = (int)soak_step(&ctl, sc, &x, &sp, VTOLGEN_R(1e-3), &out);
    if (st >= 0 && st < 64) counts[st]++;
    vtolgen_rt_get_estimates(&ctl, &est);
    hash = hash_step(hash, st, &out, &est);
    st_r = (vtolgen_real)st;
    if (fwrite(&st_r, sizeof st_r, 1, dump) != 1 || fwrite(&out, sizeof out, 1, dump) != 1
        || fwrite(&est, sizeof est, 1, dump) != 1) {
      fprintf(stderr, "soak: write error on %s\n", dump_path);
      fclose(dump);
      return 2;
    }
  }
  fclose(dump);
  printf("{\"precision\": \"%s\", \"open_loop_steps\": %ld, \"hash\": \"%016llx\", "
         "\"record_reals\": %d, \"status_counts\": {",
         PRECISION, n, (unsigned long long)hash,
         1 + VTOLGEN_OUTPUTS_SIZE + VTOLGEN_ESTIMATES_SIZE);
  for (i = 0, k = 0; i < 64; ++i)
    if (counts[i]) printf("%s\"%s\": %lu", k++ ? ", " : "", vtolgen_rt_status_name(i), counts[i]);
  printf("}}\n");
  return 0;
}

/* --- main ----------------------------------------------------------------------------------------- */

static void usage(const char *argv0)
{
  fprintf(stderr,
          "usage: %s --scenario FILE [--twin] [--trace FILE [--trace-every N]] [--progress]\n"
          "       %s --scenario FILE --open-loop N --dump FILE [--seed S]\n",
          argv0, argv0);
}

int main(int argc, char **argv)
{
  static soak_scenario sc;
  options opt;
  const char *scenario = NULL, *dump = NULL;
  long open_loop = 0;
  uint64_t seed = 0;
  FILE *f;
  int i;
  memset(&opt, 0, sizeof opt);
  opt.trace_every = 100;
  for (i = 1; i < argc; ++i) {
    if (strcmp(argv[i], "--scenario") == 0 && i + 1 < argc) scenario = argv[++i];
    else if (strcmp(argv[i], "--twin") == 0) opt.twin = 1;
    else if (strcmp(argv[i], "--progress") == 0) opt.progress = 1;
    else if (strcmp(argv[i], "--trace") == 0 && i + 1 < argc) opt.trace_path = argv[++i];
    else if (strcmp(argv[i], "--trace-every") == 0 && i + 1 < argc) opt.trace_every = atol(argv[++i]);
    else if (strcmp(argv[i], "--open-loop") == 0 && i + 1 < argc) open_loop = atol(argv[++i]);
    else if (strcmp(argv[i], "--dump") == 0 && i + 1 < argc) dump = argv[++i];
    else if (strcmp(argv[i], "--seed") == 0 && i + 1 < argc) seed = strtoull(argv[++i], NULL, 10);
    else {
      fprintf(stderr, "soak: unknown or incomplete argument '%s'\n", argv[i]);
      usage(argv[0]);
      return 2;
    }
  }
  if (!scenario || opt.trace_every < 1 || (open_loop > 0) != (dump != NULL)) {
    usage(argv[0]);
    return 2;
  }
  f = fopen(scenario, "r");
  if (!f) {
    fprintf(stderr, "soak: cannot open scenario %s\n", scenario);
    return 2;
  }
  if (!soak_scenario_read(f, &sc)) {
    fclose(f);
    return 2;
  }
  fclose(f);
  if (open_loop > 0) return run_open_loop(&sc, open_loop, dump, seed);
  return run_closed_loop(&sc, &opt);
}
