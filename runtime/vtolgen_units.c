/* SPDX-License-Identifier: BSD-3-Clause */
/* vtolgen_units.c — the length-unit extension (beyond the paper): conversions around the
 * runtime, specified in vtolgen_units.h; the same conversions as derive/units.py (a test
 * compares the two). C99, no dynamic memory, no static or global mutable state. */
#include "vtolgen_units.h"

#ifdef VTOLGEN_FLOAT
#define UNIT_SQUARE_MIN FLT_MIN
#else
#define UNIT_SQUARE_MIN DBL_MIN
#endif

vtolgen_rt_status vtolgen_units_check(vtolgen_real c)
{
  vtolgen_real c2;
  if (!(isfinite(c) && c > VTOLGEN_R(0.0))) return VTOLGEN_RT_ERR_LENGTH_UNIT;
  c2 = c * c; /* c and c^2 both scale: c^2 must be a normal number too */
  return (isfinite(c2) && c2 >= UNIT_SQUARE_MIN) ? VTOLGEN_RT_OK : VTOLGEN_RT_ERR_LENGTH_UNIT;
}

static void div3(vtolgen_real v[3], vtolgen_real d)
{
  v[0] /= d;
  v[1] /= d;
  v[2] /= d;
}

static void mul3(vtolgen_real v[3], vtolgen_real f)
{
  v[0] *= f;
  v[1] *= f;
  v[2] *= f;
}

static void div33(vtolgen_real m[3][3], vtolgen_real d)
{
  div3(m[0], d);
  div3(m[1], d);
  div3(m[2], d);
}

vtolgen_rt_status vtolgen_units_params(const vtolgen_rt_params *si, vtolgen_real c,
                                       vtolgen_rt_params *out)
{
  vtolgen_real c2;
  if (!si || !out) return VTOLGEN_RT_ERR_NULL;
  if (vtolgen_units_check(c) != VTOLGEN_RT_OK) return VTOLGEN_RT_ERR_LENGTH_UNIT;
  /* every check is above: from here on nothing fails, so out is written only on success */
  c2 = c * c;
  if (out != si) *out = *si;   /* then converted in place: no copy on the stack */
  /* the config (length exponents of derive/units.py CONFIG_EXPONENT); mass, k1, kv, k_theta,
   * Gamma_v, K_q, gamma_theta1, gamma_theta2, delta_alpha (and a drag build's D) stay */
  out->cfg.gravity /= c;
  div33(out->cfg.inertia, c2);
  div33(out->cfg.K_w, c2);
  out->cfg.gamma_q /= c2;
  out->cfg.gamma_theta3 /= c2;
  out->cfg.delta_a /= c;
  out->cfg.delta_b /= c2;
  out->cfg.eps_alpha[0] /= c;
  out->cfg.eps_alpha[1] /= c;
  out->cfg.eps_alpha[2] /= c2;
  /* Assumption 1 (m/s^2), the step bound (s) stays, the actuator limits (N, N m; 0 and +Inf,
   * the "off" encodings, stay what they are) */
  out->delta_r /= c;
  out->delta_rz /= c;
  out->thrust_min /= c;
  out->thrust_max /= c;
  div3(out->torque_max, c2);
  return VTOLGEN_RT_OK;
}

void vtolgen_units_state_in(vtolgen_real c, vtolgen_real p[3], vtolgen_real v[3])
{
  div3(p, c);
  div3(v, c);
}

void vtolgen_units_reference_in(vtolgen_real c, vtolgen_reference *ref)
{
  div3(ref->r, c);
  div3(ref->r_d1, c);
  div3(ref->r_d2, c);
  div3(ref->r_d3, c);
  div3(ref->r_d4, c);
}

void vtolgen_units_outputs_out(vtolgen_real c, vtolgen_outputs *out)
{
  const vtolgen_real c2 = c * c;
  out->u_t *= c;
  out->thrust *= c;
  mul3(out->torque, c2);
  mul3(out->theta1_dot, c);
  mul3(out->theta2_dot, c);
  mul3(out->theta3_dot, c2);
  mul3(out->mu_d, c);
  out->c1 *= c;
}

void vtolgen_units_command_out(vtolgen_real c, vtolgen_real *thrust, vtolgen_real torque[3])
{
  *thrust *= c;
  mul3(torque, c * c);
}

void vtolgen_units_estimates_out(vtolgen_real c, vtolgen_estimates *est)
{
  mul3(est->theta1, c);
  mul3(est->theta2, c);
  mul3(est->theta3, c * c);
}

void vtolgen_units_estimates_in(vtolgen_real c, vtolgen_estimates *est)
{
  div3(est->theta1, c);
  div3(est->theta2, c);
  div3(est->theta3, c * c);
}

/* A bad unit: the runtime does not know c, so out is its own fallback in the unit it was
 * initialized in (a step with dt = 0, which changes nothing: ERR_DT), and the status says why. */
static vtolgen_rt_status bad_unit(vtolgen_rt *self, const vtolgen_state *state,
                                  const vtolgen_reference *setpoint, vtolgen_outputs *out)
{
  (void)vtolgen_rt_step(self, state, setpoint, VTOLGEN_R(0.0), out);
  return VTOLGEN_RT_ERR_LENGTH_UNIT;
}

vtolgen_rt_status vtolgen_units_step(vtolgen_rt *self, vtolgen_real c, const vtolgen_state *state,
                                     const vtolgen_reference *setpoint, vtolgen_real dt,
                                     vtolgen_outputs *out)
{
  vtolgen_state x;
  vtolgen_reference ref;
  vtolgen_rt_status st;
  if (!state || !setpoint) return vtolgen_rt_step(self, state, setpoint, dt, out);
  if (vtolgen_units_check(c) != VTOLGEN_RT_OK) return bad_unit(self, state, setpoint, out);
  x = *state;
  ref = *setpoint;
  vtolgen_units_state_in(c, x.p, x.v);
  vtolgen_units_reference_in(c, &ref);
  st = vtolgen_rt_step(self, &x, &ref, dt, out);
  if (out) vtolgen_units_outputs_out(c, out);
  return st;
}

vtolgen_rt_status vtolgen_units_step_enu_flu(vtolgen_rt *self, vtolgen_real c,
                                             const vtolgen_state_enu_flu *state,
                                             const vtolgen_reference *setpoint_enu,
                                             vtolgen_real dt, vtolgen_command_flu *cmd,
                                             vtolgen_outputs *out)
{
  vtolgen_state_enu_flu x;
  vtolgen_reference ref;
  vtolgen_rt_status st;
  if (!state || !setpoint_enu) return vtolgen_rt_step_enu_flu(self, state, setpoint_enu, dt, cmd, out);
  if (vtolgen_units_check(c) != VTOLGEN_RT_OK) {  /* as bad_unit: the adapter's own fallback */
    (void)vtolgen_rt_step_enu_flu(self, state, setpoint_enu, VTOLGEN_R(0.0), cmd, out);
    return VTOLGEN_RT_ERR_LENGTH_UNIT;
  }
  x = *state;
  ref = *setpoint_enu;
  vtolgen_units_state_in(c, x.p, x.v);
  vtolgen_units_reference_in(c, &ref);
  st = vtolgen_rt_step_enu_flu(self, &x, &ref, dt, cmd, out);
  if (cmd) vtolgen_units_command_out(c, &cmd->thrust, cmd->torque);
  if (out) vtolgen_units_outputs_out(c, out);
  return st;
}

vtolgen_rt_status vtolgen_units_get_estimates(const vtolgen_rt *self, vtolgen_real c,
                                              vtolgen_estimates *est)
{
  vtolgen_rt_status st;
  if (vtolgen_units_check(c) != VTOLGEN_RT_OK) return VTOLGEN_RT_ERR_LENGTH_UNIT;
  st = vtolgen_rt_get_estimates(self, est);
  if (st == VTOLGEN_RT_OK) vtolgen_units_estimates_out(c, est);
  return st;
}

vtolgen_rt_status vtolgen_units_set_estimates(vtolgen_rt *self, vtolgen_real c,
                                              const vtolgen_estimates *est)
{
  vtolgen_estimates e;
  if (!est) return VTOLGEN_RT_ERR_NULL;
  if (vtolgen_units_check(c) != VTOLGEN_RT_OK) return VTOLGEN_RT_ERR_LENGTH_UNIT;
  e = *est;
  vtolgen_units_estimates_in(c, &e);
  return vtolgen_rt_set_estimates(self, &e);
}

vtolgen_rt_status vtolgen_units_mu_d_35(const vtolgen_rt *self, vtolgen_real c,
                                        const vtolgen_state *state,
                                        const vtolgen_reference *setpoint, vtolgen_real mu_d[3])
{
  vtolgen_state x;
  vtolgen_reference ref;
  vtolgen_rt_status st;
  if (!self || !state || !setpoint || !mu_d) return VTOLGEN_RT_ERR_NULL;
  if (vtolgen_units_check(c) != VTOLGEN_RT_OK) return VTOLGEN_RT_ERR_LENGTH_UNIT;
  x = *state;
  ref = *setpoint;
  vtolgen_units_state_in(c, x.p, x.v);
  vtolgen_units_reference_in(c, &ref);
  st = vtolgen_rt_mu_d_35(self, &x, &ref, mu_d);   /* writes mu_d only when it succeeds */
  if (st == VTOLGEN_RT_OK) mul3(mu_d, c);
  return st;
}
