/* SPDX-License-Identifier: BSD-3-Clause */
/* controller_vtolgen.c — the pure C core of the Crazyflie controller (controller_vtolgen.h):
 * setpoint modes, take-over, subsampling, NWU/FLU/deg-s mapping around vtolgen_rt_step, and
 * the length-unit extension's scaling (vtolgen_units.h) around it when the unit is not 1. */
#include "controller_vtolgen.h"

#include <string.h>

#ifdef VTOLGEN_FLOAT
#define CF_ATAN2 atan2f
#else
#define CF_ATAN2 atan2
#endif

int vtolgen_cf_handles(const vtolgen_cf_setpoint *setpoint)
{
  return setpoint && setpoint->mode_x == VTOLGEN_CF_MODE_ABS
         && setpoint->mode_y == VTOLGEN_CF_MODE_ABS && setpoint->mode_z == VTOLGEN_CF_MODE_ABS;
}

vtolgen_cf_result vtolgen_cf_init(vtolgen_cf *self, const vtolgen_rt_params *prm,
                                  uint32_t main_rate_hz, uint32_t control_rate_hz)
{
  return vtolgen_cf_init_unit(self, prm, VTOLGEN_R(1.0), main_rate_hz, control_rate_hz);
}

/* prm (SI) in the object's unit: *out is prm itself (c = 1) or the work buffer prm_unit; the
 * status of the conversion */
static vtolgen_rt_status params_in_unit(vtolgen_cf *self, const vtolgen_rt_params *prm,
                                        const vtolgen_rt_params **out)
{
  *out = prm;
  if (!self->scaled) return VTOLGEN_RT_OK;
  *out = &self->prm_unit;
  return vtolgen_units_params(prm, self->length_unit, &self->prm_unit);
}

vtolgen_cf_result vtolgen_cf_init_unit(vtolgen_cf *self, const vtolgen_rt_params *prm,
                                       vtolgen_real c, uint32_t main_rate_hz,
                                       uint32_t control_rate_hz)
{
  const vtolgen_rt_params *p;
  if (!self || !prm) return VTOLGEN_CF_ERR_NULL;
  memset(self, 0, sizeof *self);
  if (main_rate_hz == 0U || control_rate_hz == 0U || control_rate_hz > main_rate_hz
      || main_rate_hz % control_rate_hz != 0U)
    return VTOLGEN_CF_ERR_RATE;
  self->last_status = vtolgen_units_check(c);
  if (self->last_status != VTOLGEN_RT_OK) return VTOLGEN_CF_ERR_PARAMS;
  self->length_unit = c;
  self->scaled = c < VTOLGEN_R(1.0) || c > VTOLGEN_R(1.0);
  self->last_status = params_in_unit(self, prm, &p);
  if (self->last_status != VTOLGEN_RT_OK) return VTOLGEN_CF_ERR_PARAMS;
  self->last_status = vtolgen_rt_init(&self->rt, p);
  if (self->last_status != VTOLGEN_RT_OK) return VTOLGEN_CF_ERR_PARAMS;
  self->divider = main_rate_hz / control_rate_hz;
  self->dt_tick = VTOLGEN_R(1.0) / (vtolgen_real)main_rate_hz;
  self->last_result = VTOLGEN_CF_OK;
  self->magic = VTOLGEN_CF_MAGIC;
  return VTOLGEN_CF_OK;
}

vtolgen_rt_status vtolgen_cf_set_params(vtolgen_cf *self, const vtolgen_rt_params *prm)
{
  const vtolgen_rt_params *p;
  vtolgen_rt_status st;
  if (!self || !prm) return VTOLGEN_RT_ERR_NULL;
  if (self->magic != VTOLGEN_CF_MAGIC) return VTOLGEN_RT_ERR_NOT_INITIALIZED;
  st = params_in_unit(self, prm, &p);   /* cannot fail: the unit was checked at init */
  return st != VTOLGEN_RT_OK ? st : vtolgen_rt_set_params(&self->rt, p);
}

/* Heading about NWU +z of a scalar-last body -> world quaternion (yaw of a z-y-x sequence). */
static vtolgen_real heading_nwu(const vtolgen_real q[4])
{
  const vtolgen_real x = q[0], y = q[1], z = q[2], w = q[3];
  return CF_ATAN2(VTOLGEN_R(2.0) * (w * z + x * y), VTOLGEN_R(1.0) - VTOLGEN_R(2.0) * (y * y + z * z));
}

/* yaw into (-2 pi, 2 pi] by steps of 4 pi: the step is 4 pi periodic in the heading, so this
 * changes nothing the controller sees and keeps an integrated yaw from losing precision */
static vtolgen_real wrap_4pi(vtolgen_real yaw)
{
  const vtolgen_real two_pi = VTOLGEN_R(6.283185307179586477);
  if (yaw > two_pi) return yaw - VTOLGEN_R(2.0) * two_pi;
  if (yaw <= -two_pi) return yaw + VTOLGEN_R(2.0) * two_pi;
  return yaw;
}

/* The setpoint as the NED reference of (7)-(70); r'''' = 0 (no snap in a Crazyflie setpoint);
 * the heading (extension) from the core's yaw and its rate, psi'' = 0. */
static void reference_from_setpoint(vtolgen_reference *ref, const vtolgen_cf_setpoint *sp,
                                    vtolgen_real yaw, vtolgen_real yaw_rate)
{
  int i;
  for (i = 0; i < 3; ++i) {
    ref->r[i] = sp->position[i];
    ref->r_d1[i] = sp->velocity[i];
    ref->r_d2[i] = sp->acceleration[i];
    ref->r_d3[i] = sp->jerk[i];
    ref->r_d4[i] = VTOLGEN_R(0.0);
  }
  ref->psi = yaw;
  ref->psi_d1 = yaw_rate;
  ref->psi_d2 = VTOLGEN_R(0.0);
  vtolgen_frames_reference_from_nwu(ref, ref);
}

/* s: the NWU/FLU state in rad/s (a work buffer of the object), x: its NED/FRD map */
static void state_from_cf(vtolgen_state_nwu_flu *s, vtolgen_state *x, const vtolgen_cf_state *st)
{
  int i;
  for (i = 0; i < 3; ++i) {
    s->p[i] = st->position[i];
    s->v[i] = st->velocity[i];
  }
  for (i = 0; i < 4; ++i) s->q[i] = st->quat[i];
  vtolgen_frames_gyro_deg_to_rad(st->gyro_deg, s->omega);
  vtolgen_frames_state_from_nwu_flu(s, x);
}

static void copy_command(const vtolgen_cf *self, vtolgen_real *thrust, vtolgen_real torque[3])
{
  *thrust = self->cmd_thrust;
  torque[0] = self->cmd_torque[0];
  torque[1] = self->cmd_torque[1];
  torque[2] = self->cmd_torque[2];
}

vtolgen_cf_result vtolgen_cf_update(vtolgen_cf *self, const vtolgen_cf_setpoint *setpoint,
                                    const vtolgen_cf_state *state, uint32_t tick,
                                    vtolgen_real *thrust, vtolgen_real torque[3])
{
  uint32_t elapsed;
  vtolgen_real yaw_rate;
  if (!self || !setpoint || !state || !thrust || !torque) return VTOLGEN_CF_ERR_NULL;
  if (self->magic != VTOLGEN_CF_MAGIC) return VTOLGEN_CF_ERR_NOT_INITIALIZED;
  if (!vtolgen_cf_handles(setpoint)) {
    self->engaged = 0;
    return VTOLGEN_CF_NOT_HANDLED;
  }
  elapsed = tick - self->last_tick;  /* unsigned: correct across the wrap of tick */
  if (!self->engaged) {
    /* take-over: fresh estimates, the present heading, a step now */
    vtolgen_rt_reset(&self->rt);
    self->yaw = heading_nwu(state->quat);
    self->engaged = 1;
    ++self->n_takeovers;
    elapsed = self->divider;
  } else if (elapsed < self->divider) {
    copy_command(self, thrust, torque);
    return self->last_result == VTOLGEN_CF_OK ? VTOLGEN_CF_HELD : VTOLGEN_CF_FAILED;
  }
  self->last_tick = tick;
  self->dt = (vtolgen_real)elapsed * self->dt_tick;
  yaw_rate = VTOLGEN_R(0.0);
  if (setpoint->mode_yaw == VTOLGEN_CF_MODE_ABS) {
    self->yaw = setpoint->yaw_deg * VTOLGEN_FRAMES_RAD_PER_DEG;
    yaw_rate = setpoint->yaw_rate_deg * VTOLGEN_FRAMES_RAD_PER_DEG;
  } else if (setpoint->mode_yaw == VTOLGEN_CF_MODE_VELOCITY) {
    yaw_rate = setpoint->yaw_rate_deg * VTOLGEN_FRAMES_RAD_PER_DEG;
    self->yaw = wrap_4pi(self->yaw + yaw_rate * self->dt);
  }
  state_from_cf(&self->x_nwu, &self->x, state);
  reference_from_setpoint(&self->ref, setpoint, self->yaw, yaw_rate);
  self->psi = self->ref.psi;
  if (self->scaled) {  /* the length-unit extension: into the unit c (vtolgen_units.h) */
    vtolgen_units_state_in(self->length_unit, self->x.p, self->x.v);
    vtolgen_units_reference_in(self->length_unit, &self->ref);
  }
  self->last_status = vtolgen_rt_step(&self->rt, &self->x, &self->ref, self->dt, &self->out);
  if (self->scaled) vtolgen_units_outputs_out(self->length_unit, &self->out);
  self->cmd_thrust = self->out.thrust;  /* the defined fallback on an error status */
  vtolgen_frames_torque_to_flu(self->out.torque, self->cmd_torque);
  ++self->n_steps;
  if (self->last_status == VTOLGEN_RT_OK) {
    self->last_result = VTOLGEN_CF_OK;
  } else {
    self->last_result = VTOLGEN_CF_FAILED;
    ++self->n_failed;
  }
  copy_command(self, thrust, torque);
  return self->last_result;
}

vtolgen_rt_status vtolgen_cf_last_status(const vtolgen_cf *self)
{
  return self ? self->last_status : VTOLGEN_RT_ERR_NULL;
}

const char *vtolgen_cf_result_name(vtolgen_cf_result result)
{
  switch (result) {
    case VTOLGEN_CF_OK: return "OK";
    case VTOLGEN_CF_HELD: return "HELD";
    case VTOLGEN_CF_NOT_HANDLED: return "NOT_HANDLED";
    case VTOLGEN_CF_FAILED: return "FAILED";
    case VTOLGEN_CF_ERR_NULL: return "ERR_NULL";
    case VTOLGEN_CF_ERR_RATE: return "ERR_RATE";
    case VTOLGEN_CF_ERR_PARAMS: return "ERR_PARAMS";
    case VTOLGEN_CF_ERR_NOT_INITIALIZED: return "ERR_NOT_INITIALIZED";
  }
  return "UNKNOWN";
}

size_t vtolgen_cf_sizeof(void)
{
  return sizeof(vtolgen_cf);
}
