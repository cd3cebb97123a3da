/* test_integration_crazyflie.c — host tests of the Crazyflie core
 * (integrations/crazyflie/controller_vtolgen.h): golden comparison against the NED runtime in
 * double (tests/c/gen_crazyflie_vectors.py), take-over and its reset of the estimates, the
 * fallback on setpoints that are not absolute position, subsampling and held commands, the
 * heading mapping, and every result code. Built in double and float (gcc, and clang under
 * ASan+UBSan). Closing line: "N passed, N failed". */
#include "controller_vtolgen.h"
#include "vtolgen_test_params.h"
#include "cf_golden_vectors.h"
#include "test_io.h"

#include <string.h>

#ifdef VTOLGEN_FLOAT
/* the float chain against its double build: within 1e-5 norm-wise relative per output
 * (tests/c/golden.c, tests/test_generated_c.py); the frame maps add sign changes only
 * and the deg -> rad product one rounding */
#define GOLDEN_TOL VTOLGEN_R(1e-5)
#else
/* the same runtime in double; the expected NED inputs come from rotation matrices, the core's
 * from the adapter's exact sign changes: they differ by a few roundings */
#define GOLDEN_TOL VTOLGEN_R(1e-12)
#endif
#define ONE VTOLGEN_R(1.0)
#define ZERO VTOLGEN_R(0.0)
#define MAIN 1000U

/* max|y - e| / max(max|e|, 1e-30) over n numbers */
static vtolgen_real normwise_rel(const vtolgen_real *y, const vtolgen_real *e, size_t n)
{
  vtolgen_real d = ZERO, s = ZERO;
  size_t i;
  for (i = 0; i < n; ++i) {
    if (!isfinite(y[i])) return (vtolgen_real)INFINITY;
    d = VTOLGEN_FMAX(d, VTOLGEN_FABS(y[i] - e[i]));
    s = VTOLGEN_FMAX(s, VTOLGEN_FABS(e[i]));
  }
  return d / VTOLGEN_FMAX(s, VTOLGEN_R(1e-30));
}

static void golden_inputs(int k, vtolgen_cf_state *st, vtolgen_cf_setpoint *sp)
{
  int i;
  memset(st, 0, sizeof *st);
  memset(sp, 0, sizeof *sp);
  for (i = 0; i < 3; ++i) {
    st->position[i] = cf_golden_state[k][i];
    st->velocity[i] = cf_golden_state[k][3 + i];
    st->gyro_deg[i] = cf_golden_state[k][10 + i];
    sp->position[i] = cf_golden_setpoint[k][i];
    sp->velocity[i] = cf_golden_setpoint[k][3 + i];
    sp->acceleration[i] = cf_golden_setpoint[k][6 + i];
    sp->jerk[i] = cf_golden_setpoint[k][9 + i];
  }
  for (i = 0; i < 4; ++i) st->quat[i] = cf_golden_state[k][6 + i];
  sp->yaw_deg = cf_golden_setpoint[k][12];
  sp->yaw_rate_deg = cf_golden_setpoint[k][13];
  sp->mode_x = sp->mode_y = sp->mode_z = sp->mode_yaw = VTOLGEN_CF_MODE_ABS;
}

/* a hover setpoint at the origin and a level vehicle 0.1 m off it */
static void hover_inputs(vtolgen_cf_state *st, vtolgen_cf_setpoint *sp)
{
  memset(st, 0, sizeof *st);
  memset(sp, 0, sizeof *sp);
  st->position[0] = VTOLGEN_R(0.1);
  st->quat[3] = ONE;
  sp->position[2] = ONE;
  st->position[2] = ONE;
  sp->mode_x = sp->mode_y = sp->mode_z = VTOLGEN_CF_MODE_ABS;
  sp->mode_yaw = VTOLGEN_CF_MODE_ABS;
}

static int init_core(vtolgen_cf *cf, uint32_t control_rate)
{
  vtolgen_rt_params prm;
  vtolgen_test_params(&prm);
  return vtolgen_cf_init(cf, &prm, MAIN, control_rate) == VTOLGEN_CF_OK;
}

/* --- golden: the core's command = the NED runtime's on the mapped inputs ------------------- */

static void test_golden(tio_counts *c)
{
  vtolgen_cf cf;
  vtolgen_cf_state st;
  vtolgen_cf_setpoint sp;
  vtolgen_estimates est;
  vtolgen_real thrust, torque[3], y[4], worst = ZERO, worst_next = ZERO;
  int k, i, status_ok = 1, held_ok = 1, n_ok = 0, n_fail = 0, fallback_ok = 1;
  for (k = 0; k < CF_GOLDEN_N; ++k) {
    const uint32_t t0 = 1000U + (uint32_t)k;
    vtolgen_cf_result r;
    if (!init_core(&cf, CF_GOLDEN_CONTROL_RATE)) {
      tio_check(c, 0, "golden", "init");
      return;
    }
    golden_inputs(k, &st, &sp);
    /* take-over step (estimates reset to 0), then the case's estimates, then the step compared */
    vtolgen_cf_update(&cf, &sp, &st, t0, &thrust, torque);
    memcpy(&est, cf_golden_est[k], sizeof est);
    vtolgen_rt_set_estimates(&cf.rt, &est);
    r = vtolgen_cf_update(&cf, &sp, &st, t0 + MAIN / CF_GOLDEN_CONTROL_RATE, &thrust, torque);
    status_ok &= cf_golden_ok[k] ? r == VTOLGEN_CF_OK : r == VTOLGEN_CF_FAILED;
    y[0] = thrust; y[1] = torque[0]; y[2] = torque[1]; y[3] = torque[2];
    if (cf_golden_ok[k]) {
      vtolgen_real e = normwise_rel(y, cf_golden_cmd[k], 4);
      vtolgen_estimates nx;
      vtolgen_rt_get_estimates(&cf.rt, &nx);
      worst = VTOLGEN_FMAX(worst, e);
      worst_next = VTOLGEN_FMAX(worst_next, normwise_rel(&nx.theta1[0], cf_golden_next[k], 9));
      ++n_ok;
    } else {
      /* the runtime's defined fallback, as the Python side computed it, and m g */
      fallback_ok &= y[0] == cf_golden_cmd[k][0] && y[1] == cf_golden_cmd[k][1]
                     && y[2] == cf_golden_cmd[k][2] && y[3] == cf_golden_cmd[k][3]
                     && y[1] == ZERO && y[2] == ZERO && y[3] == ZERO
                     && thrust == cf.rt.prm.cfg.mass * cf.rt.prm.cfg.gravity
                     && cf.last_status == VTOLGEN_RT_ERR_SINGULAR;
      ++n_fail;
    }
    /* the next tick is skipped: the same command, bit for bit, and the same result */
    {
      vtolgen_real t2, u2[3];
      vtolgen_cf_result r2 = vtolgen_cf_update(&cf, &sp, &st, t0 + MAIN / CF_GOLDEN_CONTROL_RATE + 1U, &t2, u2);
      held_ok &= (r == VTOLGEN_CF_OK ? r2 == VTOLGEN_CF_HELD : r2 == VTOLGEN_CF_FAILED)
                 && t2 == thrust;
      for (i = 0; i < 3; ++i) held_ok &= u2[i] == torque[i];
    }
  }
  tio_puts("crazyflie golden: ");
  tio_int(n_ok);
  tio_puts(" ok cases, worst command error ");
  tio_num(worst);
  tio_puts(", worst estimates after the step ");
  tio_num(worst_next);
  tio_puts("\n");
  tio_check(c, status_ok, "golden", "result OK / FAILED as the runtime's status");
  tio_check(c, n_ok == CF_GOLDEN_N - 2 && n_fail == 2, "golden", "all cases ran");
  tio_check(c, worst <= GOLDEN_TOL, "golden", "thrust, torque FLU = NED runtime within GOLDEN_TOL");
  tio_check(c, worst_next <= GOLDEN_TOL, "golden", "estimates after the step within GOLDEN_TOL");
  tio_check(c, fallback_ok, "golden", "singular: FAILED, fallback command m g, zero torque");
  tio_check(c, held_ok, "golden", "skipped tick: last command and result held");
}

/* --- init ------------------------------------------------------------------------------------ */

static void test_init(tio_counts *c)
{
  vtolgen_cf cf;
  vtolgen_rt_params prm;
  vtolgen_cf_state st;
  vtolgen_cf_setpoint sp;
  vtolgen_real thrust = VTOLGEN_R(-7.0), torque[3] = {VTOLGEN_R(-7.0), VTOLGEN_R(-7.0), VTOLGEN_R(-7.0)};
  vtolgen_test_params(&prm);
  hover_inputs(&st, &sp);
  tio_check(c, vtolgen_cf_init((vtolgen_cf *)0, &prm, MAIN, 500U) == VTOLGEN_CF_ERR_NULL, "init", "NULL self");
  tio_check(c, vtolgen_cf_init(&cf, (const vtolgen_rt_params *)0, MAIN, 500U) == VTOLGEN_CF_ERR_NULL,
            "init", "NULL params");
  tio_check(c, vtolgen_cf_init(&cf, &prm, MAIN, 0U) == VTOLGEN_CF_ERR_RATE, "init", "control rate 0");
  tio_check(c, vtolgen_cf_init(&cf, &prm, 0U, 500U) == VTOLGEN_CF_ERR_RATE, "init", "main rate 0");
  tio_check(c, vtolgen_cf_init(&cf, &prm, MAIN, 300U) == VTOLGEN_CF_ERR_RATE, "init", "1000 / 300 not whole");
  tio_check(c, vtolgen_cf_init(&cf, &prm, MAIN, 2000U) == VTOLGEN_CF_ERR_RATE, "init", "control > main");
  tio_check(c, vtolgen_cf_update(&cf, &sp, &st, 0U, &thrust, torque) == VTOLGEN_CF_ERR_NOT_INITIALIZED
               && thrust == VTOLGEN_R(-7.0), "init", "update after a failed init: not initialized, no output");
  prm.cfg.mass = ZERO;
  tio_check(c, vtolgen_cf_init(&cf, &prm, MAIN, 500U) == VTOLGEN_CF_ERR_PARAMS
               && cf.last_status == VTOLGEN_RT_ERR_MASS, "init", "mass 0: ERR_PARAMS, last_status ERR_MASS");
  tio_check(c, vtolgen_cf_update(&cf, &sp, &st, 0U, &thrust, torque) == VTOLGEN_CF_ERR_NOT_INITIALIZED,
            "init", "update after refused params: not initialized");
  vtolgen_test_params(&prm);
  tio_check(c, vtolgen_cf_init(&cf, &prm, MAIN, 500U) == VTOLGEN_CF_OK && cf.divider == 2U && !cf.engaged,
            "init", "1000 / 500: divider 2, disengaged");
  tio_check(c, vtolgen_cf_init(&cf, &prm, MAIN, MAIN) == VTOLGEN_CF_OK && cf.divider == 1U,
            "init", "1000 / 1000: divider 1");
  tio_check(c, vtolgen_cf_update((vtolgen_cf *)0, &sp, &st, 0U, &thrust, torque) == VTOLGEN_CF_ERR_NULL
               && vtolgen_cf_update(&cf, (const vtolgen_cf_setpoint *)0, &st, 0U, &thrust, torque) == VTOLGEN_CF_ERR_NULL
               && vtolgen_cf_update(&cf, &sp, (const vtolgen_cf_state *)0, 0U, &thrust, torque) == VTOLGEN_CF_ERR_NULL
               && vtolgen_cf_update(&cf, &sp, &st, 0U, (vtolgen_real *)0, torque) == VTOLGEN_CF_ERR_NULL
               && vtolgen_cf_update(&cf, &sp, &st, 0U, &thrust, (vtolgen_real *)0) == VTOLGEN_CF_ERR_NULL
               && thrust == VTOLGEN_R(-7.0), "init", "NULL arguments of update: ERR_NULL, nothing written");
}

/* --- fallback: only absolute position setpoints are handled -------------------------------- */

static void test_not_handled(tio_counts *c)
{
  vtolgen_cf cf;
  vtolgen_cf_state st;
  vtolgen_cf_setpoint sp;
  int axis, mode, ok = 1;
  init_core(&cf, 500U);
  hover_inputs(&st, &sp);
  for (axis = 0; axis < 3; ++axis)
    for (mode = VTOLGEN_CF_MODE_DISABLE; mode <= VTOLGEN_CF_MODE_VELOCITY; mode += 2) {
      vtolgen_cf_setpoint s2 = sp;
      vtolgen_real thrust = VTOLGEN_R(-7.0), torque[3] = {VTOLGEN_R(-7.0), VTOLGEN_R(-7.0), VTOLGEN_R(-7.0)};
      int *m = axis == 0 ? &s2.mode_x : axis == 1 ? &s2.mode_y : &s2.mode_z;
      *m = mode;
      ok &= vtolgen_cf_update(&cf, &s2, &st, 10U, &thrust, torque) == VTOLGEN_CF_NOT_HANDLED
            && thrust == VTOLGEN_R(-7.0) && torque[0] == VTOLGEN_R(-7.0) && !vtolgen_cf_handles(&s2);
    }
  tio_check(c, ok, "not_handled", "any axis disabled or velocity: NOT_HANDLED, command untouched");
  tio_check(c, cf.n_steps == 0U && !cf.engaged, "not_handled", "no step, not engaged");
  {
    vtolgen_cf_setpoint s2 = sp;
    vtolgen_real thrust, torque[3];
    s2.mode_yaw = VTOLGEN_CF_MODE_VELOCITY;  /* the yaw mode does not decide */
    tio_check(c, vtolgen_cf_update(&cf, &s2, &st, 11U, &thrust, torque) == VTOLGEN_CF_OK,
              "not_handled", "absolute x, y, z with yaw rate: handled");
  }
  tio_check(c, vtolgen_cf_handles((const vtolgen_cf_setpoint *)0) == 0, "not_handled", "NULL: not handled");
}

/* --- take-over ------------------------------------------------------------------------------- */

static void test_takeover(tio_counts *c)
{
  vtolgen_cf cf, fresh;
  vtolgen_cf_state st;
  vtolgen_cf_setpoint sp, off;
  vtolgen_estimates est, e1, e2;
  vtolgen_real thrust, torque[3], t2, u2[3];
  int i;
  init_core(&cf, 250U);
  init_core(&fresh, 250U);
  hover_inputs(&st, &sp);
  off = sp;
  off.mode_z = VTOLGEN_CF_MODE_VELOCITY;
  /* engaged, with estimates learned */
  vtolgen_cf_update(&cf, &sp, &st, 5U, &thrust, torque);
  for (i = 0; i < 3; ++i) {
    est.theta1[i] = VTOLGEN_R(0.3);
    est.theta2[i] = VTOLGEN_R(-0.2);
    est.theta3[i] = VTOLGEN_R(1e-4);
  }
  vtolgen_rt_set_estimates(&cf.rt, &est);
  /* another controller's phase, then absolute position again, on a tick that is not a
   * multiple of the divider and only 1 tick after the previous step */
  tio_check(c, vtolgen_cf_update(&cf, &off, &st, 6U, &thrust, torque) == VTOLGEN_CF_NOT_HANDLED && !cf.engaged,
            "takeover", "a not-handled tick disengages");
  tio_check(c, vtolgen_cf_update(&cf, &sp, &st, 7U, &thrust, torque) == VTOLGEN_CF_OK && cf.engaged
               && cf.n_takeovers == 2U, "takeover", "re-engaged: a step at once, whatever the tick");
  vtolgen_cf_update(&fresh, &sp, &st, 7U, &t2, u2);
  vtolgen_rt_get_estimates(&cf.rt, &e1);
  vtolgen_rt_get_estimates(&fresh.rt, &e2);
  tio_check(c, memcmp(&e1, &e2, sizeof e1) == 0 && thrust == t2 && torque[0] == u2[0]
               && torque[1] == u2[1] && torque[2] == u2[2],
            "takeover", "estimates reset: the same as a fresh controller's first step");
  tio_check(c, cf.dt == VTOLGEN_R(4.0) * cf.dt_tick, "takeover", "take-over step with the nominal dt");
}

/* --- subsampling ----------------------------------------------------------------------------- */

static void test_subsampling(tio_counts *c)
{
  vtolgen_cf cf;
  vtolgen_cf_state st;
  vtolgen_cf_setpoint sp;
  vtolgen_real thrust, torque[3], t_prev = ZERO;
  uint32_t rates[3] = {1000U, 500U, 250U}, tick;
  int j, pattern_ok = 1, held_ok = 1, dt_ok = 1;
  for (j = 0; j < 3; ++j) {
    uint32_t div = MAIN / rates[j], n_ok = 0U;
    init_core(&cf, rates[j]);
    hover_inputs(&st, &sp);
    for (tick = 100U; tick < 100U + 8U * div; ++tick) {
      vtolgen_cf_result r;
      st.position[0] = VTOLGEN_R(0.1) + VTOLGEN_R(0.001) * (vtolgen_real)tick;  /* a moving state */
      r = vtolgen_cf_update(&cf, &sp, &st, tick, &thrust, torque);
      if ((tick - 100U) % div == 0U) {
        pattern_ok &= r == VTOLGEN_CF_OK;
        ++n_ok;
        dt_ok &= cf.dt == (vtolgen_real)div * cf.dt_tick;
        t_prev = thrust;
      } else {
        pattern_ok &= r == VTOLGEN_CF_HELD;
        held_ok &= thrust == t_prev;
      }
    }
    pattern_ok &= n_ok == 8U && cf.n_steps == 8U;
  }
  tio_check(c, pattern_ok, "subsampling", "1000/500/250 Hz: a step every 1/2/4 ticks, HELD between");
  tio_check(c, held_ok, "subsampling", "held ticks return the last command");
  tio_check(c, dt_ok, "subsampling", "dt = divider / main rate");
  /* a late call (a missed tick): dt is the elapsed time */
  init_core(&cf, 500U);
  hover_inputs(&st, &sp);
  vtolgen_cf_update(&cf, &sp, &st, 10U, &thrust, torque);
  tio_check(c, vtolgen_cf_update(&cf, &sp, &st, 13U, &thrust, torque) == VTOLGEN_CF_OK
               && cf.dt == VTOLGEN_R(3.0) * cf.dt_tick, "subsampling", "3 ticks later: dt = 3 ms");
  /* the tick counter wraps around */
  init_core(&cf, 500U);
  vtolgen_cf_update(&cf, &sp, &st, 0xFFFFFFFFU, &thrust, torque);
  tio_check(c, vtolgen_cf_update(&cf, &sp, &st, 0U, &thrust, torque) == VTOLGEN_CF_HELD
               && vtolgen_cf_update(&cf, &sp, &st, 1U, &thrust, torque) == VTOLGEN_CF_OK
               && cf.dt == VTOLGEN_R(2.0) * cf.dt_tick, "subsampling", "across the wrap of tick");
  /* a long gap: dt > dt_max is the runtime's ERR_DT, FAILED, estimates untouched */
  {
    vtolgen_estimates e1, e2;
    vtolgen_rt_get_estimates(&cf.rt, &e1);
    tio_check(c, vtolgen_cf_update(&cf, &sp, &st, 1001U, &thrust, torque) == VTOLGEN_CF_FAILED
                 && cf.last_status == VTOLGEN_RT_ERR_DT, "subsampling", "1 s gap: FAILED, ERR_DT");
    vtolgen_rt_get_estimates(&cf.rt, &e2);
    tio_check(c, memcmp(&e1, &e2, sizeof e1) == 0 && cf.engaged, "subsampling",
              "after FAILED: estimates untouched, still engaged");
  }
}

/* --- a failed step, and recovery ------------------------------------------------------------ */

static void test_failed(tio_counts *c)
{
  vtolgen_cf cf;
  vtolgen_cf_state st, bad;
  vtolgen_cf_setpoint sp;
  vtolgen_real thrust, torque[3];
  init_core(&cf, 500U);
  hover_inputs(&st, &sp);
  vtolgen_cf_update(&cf, &sp, &st, 0U, &thrust, torque);
  bad = st;
  bad.quat[3] = VTOLGEN_R(2.0);  /* |q| = 2 */
  tio_check(c, vtolgen_cf_update(&cf, &sp, &bad, 2U, &thrust, torque) == VTOLGEN_CF_FAILED
               && cf.last_status == VTOLGEN_RT_ERR_QUAT_NORM && cf.n_failed == 1U,
            "failed", "quaternion norm 2: FAILED, ERR_QUAT_NORM");
  tio_check(c, thrust == cf.rt.prm.cfg.mass * cf.rt.prm.cfg.gravity && torque[0] == ZERO
               && torque[1] == ZERO && torque[2] == ZERO, "failed", "command: hover thrust, zero torque");
  tio_check(c, vtolgen_cf_update(&cf, &sp, &st, 3U, &thrust, torque) == VTOLGEN_CF_FAILED,
            "failed", "the held tick after a failed step repeats FAILED");
  tio_check(c, vtolgen_cf_update(&cf, &sp, &st, 4U, &thrust, torque) == VTOLGEN_CF_OK
               && cf.n_takeovers == 1U, "failed", "next step OK, no new take-over");
  bad = st;
  bad.gyro_deg[1] = (vtolgen_real)NAN;
  tio_check(c, vtolgen_cf_update(&cf, &sp, &bad, 6U, &thrust, torque) == VTOLGEN_CF_FAILED
               && cf.last_status == VTOLGEN_RT_ERR_STATE && isfinite(thrust),
            "failed", "NaN gyro: FAILED, ERR_STATE, finite command");
  {
    vtolgen_cf_setpoint s2 = sp;
    s2.jerk[0] = (vtolgen_real)INFINITY;
    tio_check(c, vtolgen_cf_update(&cf, &s2, &st, 8U, &thrust, torque) == VTOLGEN_CF_FAILED
                 && vtolgen_cf_last_status(&cf) == VTOLGEN_RT_ERR_SETPOINT, "failed",
              "Inf jerk: FAILED, ERR_SETPOINT");
  }
}

/* --- heading ---------------------------------------------------------------------------------- */

static void test_heading(tio_counts *c)
{
  vtolgen_cf cf;
  vtolgen_cf_state st;
  vtolgen_cf_setpoint sp;
  vtolgen_real thrust, torque[3];
  const vtolgen_real rad30 = VTOLGEN_R(0.52359877559829887308);
  const vtolgen_real half_pi = VTOLGEN_R(1.5707963267948966192);
  const vtolgen_real rad_per_deg = VTOLGEN_R(0.017453292519943295769);
  int k;
  init_core(&cf, 500U);
  hover_inputs(&st, &sp);
  /* vehicle yawed +30 deg about NWU up: (x, y, z, w) = (0, 0, sin 15, cos 15) */
  st.quat[2] = VTOLGEN_R(0.25881904510252076235);
  st.quat[3] = VTOLGEN_R(0.96592582628906828675);
  sp.mode_yaw = VTOLGEN_CF_MODE_DISABLE;
  vtolgen_cf_update(&cf, &sp, &st, 0U, &thrust, torque);
  tio_check(c, VTOLGEN_FABS(cf.psi + rad30) <= VTOLGEN_R(1e-6) && cf.ref.psi_d1 == ZERO, "heading",
            "take-over without a yaw: the vehicle's heading (-30 deg about NED down), rate 0");
  sp.mode_yaw = VTOLGEN_CF_MODE_ABS;
  sp.yaw_deg = VTOLGEN_R(90.0);
  sp.yaw_rate_deg = VTOLGEN_R(20.0);
  vtolgen_cf_update(&cf, &sp, &st, 2U, &thrust, torque);
  tio_check(c, VTOLGEN_FABS(cf.psi + half_pi) <= VTOLGEN_R(1e-6)
               && VTOLGEN_FABS(cf.ref.psi_d1 + VTOLGEN_R(20.0) * rad_per_deg) <= VTOLGEN_R(1e-6)
               && cf.ref.psi_d2 == ZERO, "heading",
            "yaw 90 deg, 20 deg/s (NWU) -> psi = -pi/2, psi' = -20 deg/s (NED), psi'' = 0");
  sp.mode_yaw = VTOLGEN_CF_MODE_DISABLE;
  sp.yaw_deg = VTOLGEN_R(10.0);
  vtolgen_cf_update(&cf, &sp, &st, 4U, &thrust, torque);
  tio_check(c, VTOLGEN_FABS(cf.psi + half_pi) <= VTOLGEN_R(1e-6) && cf.ref.psi_d1 == ZERO, "heading",
            "yaw disabled: the last heading is held, rate 0");
  /* yaw rate mode: 10 steps of 2 ms at 90 deg/s turn the held heading by 1.8 deg */
  sp.mode_yaw = VTOLGEN_CF_MODE_VELOCITY;
  sp.yaw_rate_deg = VTOLGEN_R(90.0);
  for (k = 0; k < 10; ++k) vtolgen_cf_update(&cf, &sp, &st, 6U + 2U * (uint32_t)k, &thrust, torque);
  tio_check(c, VTOLGEN_FABS(cf.psi + VTOLGEN_R(91.8) * rad_per_deg) <= VTOLGEN_R(1e-5)
               && VTOLGEN_FABS(cf.ref.psi_d1 + half_pi) <= VTOLGEN_R(1e-6), "heading",
            "yaw rate mode: the heading integrates the rate, psi' = -rate");
  /* a long turn stays within (-2 pi, 2 pi] (4 pi steps: the step does not see them) */
  sp.yaw_rate_deg = VTOLGEN_R(3000.0);
  for (k = 0; k < 200; ++k) vtolgen_cf_update(&cf, &sp, &st, 26U + 2U * (uint32_t)k, &thrust, torque);
  tio_check(c, cf.yaw > VTOLGEN_R(-6.2831854) && cf.yaw <= VTOLGEN_R(6.2831854)
               && cf.last_status == VTOLGEN_RT_OK, "heading", "integrated yaw wrapped by 4 pi");
}

/* The frames' heading test through the core: a vehicle at rest at its setpoint, level, facing
 * a heading and asked for that heading gets ~zero torque; asked for another, it gets a yaw
 * torque of the sign that turns it there (FLU z up: counter-clockwise seen from above). */
static void test_heading_torque(tio_counts *c)
{
  const vtolgen_real s45 = VTOLGEN_R(0.70710678118654752440);
  vtolgen_real tz_same[2] = {ZERO, ZERO}, tz_to0 = ZERO, tz_to120 = ZERO, tx_max = ZERO;
  int j;
  for (j = 0; j < 4; ++j) {
    vtolgen_cf cf;
    vtolgen_cf_state st;
    vtolgen_cf_setpoint sp;
    vtolgen_real thrust, torque[3];
    init_core(&cf, 500U);
    hover_inputs(&st, &sp);
    st.position[0] = ZERO;  /* at the setpoint, at rest */
    if (j > 0) {            /* facing world +y: yaw +90 deg */
      st.quat[2] = s45;
      st.quat[3] = s45;
    }
    sp.yaw_deg = j == 0 ? ZERO : j == 1 ? VTOLGEN_R(90.0) : j == 2 ? ZERO : VTOLGEN_R(120.0);
    vtolgen_cf_update(&cf, &sp, &st, 0U, &thrust, torque);
    if (j < 2) {
      tz_same[j] = torque[2];
      tx_max = VTOLGEN_FMAX(tx_max, VTOLGEN_FMAX(VTOLGEN_FABS(torque[0]), VTOLGEN_FABS(torque[1])));
    } else if (j == 2) {
      tz_to0 = torque[2];
    } else {
      tz_to120 = torque[2];
    }
  }
  tio_puts("crazyflie heading: yaw torque facing the asked heading ");
  tio_num(tz_same[0]);
  tio_puts(", ");
  tio_num(tz_same[1]);
  tio_puts("; 90 -> 0 deg ");
  tio_num(tz_to0);
  tio_puts(", 90 -> 120 deg ");
  tio_num(tz_to120);
  tio_puts(" N m\n");
  tio_check(c, tz_to0 < ZERO && tz_to120 > ZERO, "heading_torque",
            "asked another heading: the yaw torque turns the vehicle towards it");
  tio_check(c, VTOLGEN_FABS(tz_same[0]) <= VTOLGEN_R(1e-6) * VTOLGEN_FABS(tz_to0)
               && VTOLGEN_FABS(tz_same[1]) <= VTOLGEN_R(1e-6) * VTOLGEN_FABS(tz_to0)
               && tx_max <= VTOLGEN_R(1e-6) * VTOLGEN_FABS(tz_to0), "heading_torque",
            "facing world +x / +y and asked for it: ~zero torque (1e-6 of a 90 deg error's)");
}

static void test_names(tio_counts *c)
{
  tio_check(c, strcmp(vtolgen_cf_result_name(VTOLGEN_CF_OK), "OK") == 0
               && strcmp(vtolgen_cf_result_name(VTOLGEN_CF_HELD), "HELD") == 0
               && strcmp(vtolgen_cf_result_name(VTOLGEN_CF_NOT_HANDLED), "NOT_HANDLED") == 0
               && strcmp(vtolgen_cf_result_name(VTOLGEN_CF_FAILED), "FAILED") == 0
               && strcmp(vtolgen_cf_result_name(VTOLGEN_CF_ERR_NULL), "ERR_NULL") == 0
               && strcmp(vtolgen_cf_result_name(VTOLGEN_CF_ERR_RATE), "ERR_RATE") == 0
               && strcmp(vtolgen_cf_result_name(VTOLGEN_CF_ERR_PARAMS), "ERR_PARAMS") == 0
               && strcmp(vtolgen_cf_result_name(VTOLGEN_CF_ERR_NOT_INITIALIZED), "ERR_NOT_INITIALIZED") == 0
               && strcmp(vtolgen_cf_result_name((vtolgen_cf_result)99), "UNKNOWN") == 0,
            "names", "every result has its name");
  tio_check(c, vtolgen_cf_sizeof() == sizeof(vtolgen_cf), "names", "sizeof");
  tio_check(c, vtolgen_cf_last_status((const vtolgen_cf *)0) == VTOLGEN_RT_ERR_NULL, "names",
            "last_status of NULL: ERR_NULL");
}

/* --- the length-unit extension: vtolgen_cf_init_unit, vtolgen_cf_set_params --------------- */

static void test_length_unit(tio_counts *c)
{
  vtolgen_cf a, b;
  vtolgen_rt_params prm, prm_u;
  vtolgen_cf_state st;
  vtolgen_cf_setpoint sp;
  vtolgen_real ta, tb, ua[3], ub[3];
  const vtolgen_real unit = VTOLGEN_R(0.5);
  int k, same = 1, scaled = 1, differs = 0;
  vtolgen_test_params(&prm);
  hover_inputs(&st, &sp);
  tio_check(c, vtolgen_cf_init_unit(&a, &prm, ZERO, MAIN, 500U) == VTOLGEN_CF_ERR_PARAMS
               && a.last_status == VTOLGEN_RT_ERR_LENGTH_UNIT && a.magic != VTOLGEN_CF_MAGIC,
            "unit", "c = 0: ERR_PARAMS, last_status ERR_LENGTH_UNIT, not initialized");
  tio_check(c, vtolgen_cf_init_unit(&a, &prm, -unit, MAIN, 500U) == VTOLGEN_CF_ERR_PARAMS,
            "unit", "c < 0 refused");
  tio_check(c, vtolgen_cf_set_params(&a, &prm) == VTOLGEN_RT_ERR_NOT_INITIALIZED
               && vtolgen_cf_set_params((vtolgen_cf *)0, &prm) == VTOLGEN_RT_ERR_NULL,
            "unit", "set_params: not initialized, NULL");
  /* c = 1 is vtolgen_cf_init, bit for bit */
  (void)vtolgen_cf_init(&a, &prm, MAIN, 500U);
  (void)vtolgen_cf_init_unit(&b, &prm, ONE, MAIN, 500U);
  for (k = 0; k < 20; ++k) {
    st.position[0] = VTOLGEN_R(0.1) + VTOLGEN_R(0.01) * (vtolgen_real)k;
    (void)vtolgen_cf_update(&a, &sp, &st, (uint32_t)k, &ta, ua);
    (void)vtolgen_cf_update(&b, &sp, &st, (uint32_t)k, &tb, ub);
    same &= ta == tb && ua[0] == ub[0] && ua[1] == ub[1] && ua[2] == ub[2];
  }
  tio_check(c, same && !b.scaled, "unit", "c = 1: the commands of vtolgen_cf_init, bit for bit");
  /* c = 0.5 against the core at c = 1 on the parameters converted by the C (vtolgen_units_params)
   * and fed the lengths divided by c: the same runtime on the same numbers, bit for bit
   * (c a power of two: every scaling exact) */
  (void)vtolgen_units_params(&prm, unit, &prm_u);
  tio_check(c, vtolgen_cf_init_unit(&a, &prm, unit, MAIN, 500U) == VTOLGEN_CF_OK && a.scaled
               && a.length_unit == unit, "unit", "c = 0.5: initialized, scaled");
  (void)vtolgen_cf_init(&b, &prm_u, MAIN, 500U);
  for (k = 0; k < 20; ++k) {
    vtolgen_cf_state su = st;
    vtolgen_cf_setpoint pu = sp;
    int i;
    st.position[0] = VTOLGEN_R(0.1) + VTOLGEN_R(0.01) * (vtolgen_real)k;
    for (i = 0; i < 3; ++i) {
      su.position[i] = st.position[i] / unit;
      su.velocity[i] = st.velocity[i] / unit;
      pu.position[i] = sp.position[i] / unit;
    }
    (void)vtolgen_cf_update(&a, &sp, &st, (uint32_t)k, &ta, ua);
    (void)vtolgen_cf_update(&b, &pu, &su, (uint32_t)k, &tb, ub);
    scaled &= ta == tb * unit && ua[0] == ub[0] * unit * unit && ua[1] == ub[1] * unit * unit
              && ua[2] == ub[2] * unit * unit;
    differs |= ua[1] != ZERO;
  }
  tio_check(c, scaled && differs, "unit", "c = 0.5: the core in the unit, scaled back, bit for bit");
  /* in-flight parameters in SI, converted: a refused set keeps the gains in force */
  prm.cfg.gamma_q = -ONE;
  tio_check(c, vtolgen_cf_set_params(&a, &prm) == VTOLGEN_RT_ERR_GAMMA_Q
               && a.rt.prm.cfg.gamma_q == prm_u.cfg.gamma_q, "unit", "set_params refused: kept");
  vtolgen_test_params(&prm);
  prm.cfg.gamma_q *= VTOLGEN_R(2.0);
  tio_check(c, vtolgen_cf_set_params(&a, &prm) == VTOLGEN_RT_OK
               && a.rt.prm.cfg.gamma_q == prm.cfg.gamma_q / (unit * unit), "unit",
            "set_params accepted: gamma_q in the unit (/ c^2)");
}

int main(void)
{
  tio_counts c = {0, 0};
  test_length_unit(&c);
  test_golden(&c);
  test_init(&c);
  test_not_handled(&c);
  test_takeover(&c);
  test_subsampling(&c);
  test_failed(&c);
  test_heading(&c);
  test_heading_torque(&c);
  test_names(&c);
  tio_puts("crazyflie core C tests (");
  tio_puts(sizeof(vtolgen_real) == sizeof(float) ? "float" : "double");
  tio_puts(")\n");
  return tio_summary(&c);
}
