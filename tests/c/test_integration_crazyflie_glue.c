/* test_integration_crazyflie_glue.c — host test of the firmware glue
 * (integrations/crazyflie/controller_vtolgen_firmware.c), compiled with -DCRAZYFLIE_FW against
 * the stand-in headers of tests/c/crazyflie_stand_ins/ (our declarations of the members the
 * glue uses, not the firmware's headers). It includes the glue's source to see its file-scope
 * objects. Checks: the field mapping (quaternion x, y, z, w order; gyro deg/s; setpoint modes
 * and jerk) gives the core's command, control_t in force/torque mode, the PID for unhandled
 * ticks, held ticks, the parameter apply path, and the log/parameter tables' addresses.
 * Closing line: "N passed, N failed". */
#include <string.h>

#include "../../integrations/crazyflie/controller_vtolgen_firmware.c"
#include "test_io.h"

/* --- the firmware functions the glue calls ------------------------------------------------- */
static int pid_calls, pid_inits;
void vTaskDelay(uint32_t ticks) { (void)ticks; }
void controllerPidInit(void) { ++pid_inits; }
bool controllerPidTest(void) { return true; }
void controllerPid(control_t *control, const setpoint_t *setpoint, const sensorData_t *sensors,
                   const state_t *state, const stabilizerStep_t stabilizerStep)
{
  (void)setpoint; (void)sensors; (void)state; (void)stabilizerStep;
  ++pid_calls;
  control->controlMode = controlModeLegacy;
  control->thrust = 1234.0f;
}

static void inputs(setpoint_t *sp, sensorData_t *se, state_t *st)
{
  memset(sp, 0, sizeof *sp);
  memset(se, 0, sizeof *se);
  memset(st, 0, sizeof *st);
  sp->position.x = 0.1f; sp->position.y = -0.2f; sp->position.z = 1.0f;
  sp->velocity.x = 0.3f; sp->acceleration.y = 0.2f; sp->jerk.z = 0.1f;
  sp->attitude.yaw = 20.0f;
  sp->mode.x = sp->mode.y = sp->mode.z = sp->mode.yaw = modeAbs;
  st->position.x = 0.15f; st->position.y = -0.1f; st->position.z = 0.95f;
  st->velocity.x = 0.05f; st->velocity.z = -0.02f;
  /* a tilted, yawed attitude: (x, y, z, w) with |q| = 1 */
  st->attitudeQuaternion.x = 0.1f; st->attitudeQuaternion.y = -0.05f;
  st->attitudeQuaternion.z = 0.2f; st->attitudeQuaternion.w = 0.97332420f;
  se->gyro.x = 10.0f; se->gyro.y = -5.0f; se->gyro.z = 2.0f;  /* deg/s */
}

int main(void)
{
  tio_counts c = {0, 0};
  vtolgen_cf ref;
  vtolgen_rt_params prm;
  vtolgen_cf_setpoint rsp;
  vtolgen_cf_state rst;
  setpoint_t sp;
  sensorData_t se;
  state_t st;
  control_t ctl;
  float thrust, torque[3];
  int i, ok;

  controllerOutOfTreeInit();
  tio_check(&c, controllerOutOfTreeTest() && pid_inits == 1, "glue", "init: core and PID initialized");

  /* the reference: the core called directly with the numbers written by hand */
  vtolgen_cf_default_params(&prm);
  vtolgen_cf_init(&ref, &prm, RATE_MAIN_LOOP, VTOLGEN_CF_RATE_HZ);
  memset(&rsp, 0, sizeof rsp);
  rsp.position[0] = 0.1f; rsp.position[1] = -0.2f; rsp.position[2] = 1.0f;
  rsp.velocity[0] = 0.3f; rsp.acceleration[1] = 0.2f; rsp.jerk[2] = 0.1f;
  rsp.yaw_deg = 20.0f;
  rsp.mode_x = rsp.mode_y = rsp.mode_z = rsp.mode_yaw = VTOLGEN_CF_MODE_ABS;
  rst.position[0] = 0.15f; rst.position[1] = -0.1f; rst.position[2] = 0.95f;
  rst.velocity[0] = 0.05f; rst.velocity[1] = 0.0f; rst.velocity[2] = -0.02f;
  rst.quat[0] = 0.1f; rst.quat[1] = -0.05f; rst.quat[2] = 0.2f; rst.quat[3] = 0.97332420f;
  rst.gyro_deg[0] = 10.0f; rst.gyro_deg[1] = -5.0f; rst.gyro_deg[2] = 2.0f;
  vtolgen_cf_update(&ref, &rsp, &rst, 100U, &thrust, torque);

  inputs(&sp, &se, &st);
  memset(&ctl, 0, sizeof ctl);
  controllerOutOfTree(&ctl, &sp, &se, &st, 100U);
  tio_check(&c, ctl.controlMode == controlModeForceTorque && pid_calls == 0, "glue",
            "absolute position: force/torque mode, no PID");
  tio_check(&c, ctl.thrustSi == thrust && ctl.torqueX == torque[0] && ctl.torqueY == torque[1]
                && ctl.torqueZ == torque[2] && thrust > 0.0f, "glue",
            "control_t = the core's command on the hand-mapped numbers (bit for bit)");
  tio_check(&c, g_result == (uint8_t)VTOLGEN_CF_OK && g_step_status == (uint8_t)VTOLGEN_RT_OK,
            "glue", "log: result OK, status OK");

  /* the next tick is held: the same command */
  memset(&ctl, 0, sizeof ctl);
  controllerOutOfTree(&ctl, &sp, &se, &st, 101U);
  tio_check(&c, g_result == (uint8_t)VTOLGEN_CF_HELD && ctl.controlMode == controlModeForceTorque
                && ctl.thrustSi == thrust, "glue", "held tick: the last command");

  /* z in velocity mode: the PID flies the tick */
  sp.mode.z = modeVelocity;
  controllerOutOfTree(&ctl, &sp, &se, &st, 102U);
  tio_check(&c, pid_calls == 1 && ctl.controlMode == controlModeLegacy && ctl.thrust == 1234.0f
                && g_result == (uint8_t)VTOLGEN_CF_NOT_HANDLED, "glue", "velocity mode: PID, legacy mode");

  /* a failed step (quaternion of norm 2): the PID flies the tick */
  sp.mode.z = modeAbs;
  st.attitudeQuaternion.w = 2.0f;
  controllerOutOfTree(&ctl, &sp, &se, &st, 104U);
  tio_check(&c, pid_calls == 2 && g_result == (uint8_t)VTOLGEN_CF_FAILED
                && g_step_status == (uint8_t)VTOLGEN_RT_ERR_QUAT_NORM, "glue", "failed step: PID");
  st.attitudeQuaternion.w = 0.97332420f;

  /* in-flight re-tuning through the parameter group: refused, then accepted */
  g_staged.cfg.gamma_q = -1.0f;
  g_apply = 1;
  controllerOutOfTree(&ctl, &sp, &se, &st, 106U);
  tio_check(&c, g_apply == 0 && g_apply_status == (uint8_t)VTOLGEN_RT_ERR_GAMMA_Q
                && g_cf.rt.prm.cfg.gamma_q == prm.cfg.gamma_q, "glue",
            "apply refused (gamma_q < 0): status ERR_GAMMA_Q, gains in force unchanged");
  g_staged.cfg.gamma_q = prm.cfg.gamma_q * 1.5f;
  g_apply = 1;
  controllerOutOfTree(&ctl, &sp, &se, &st, 108U);
  tio_check(&c, g_apply_status == (uint8_t)VTOLGEN_RT_OK && g_cf.rt.prm.cfg.gamma_q == prm.cfg.gamma_q * 1.5f,
            "glue", "apply accepted: the new gamma_q in force");

  /* the tables point at the objects they name */
  ok = 0;
  for (i = 0; stand_in_log_vtolgen[i].name; ++i) {
    if (strcmp(stand_in_log_vtolgen[i].name, "thrust") == 0)
      ok += stand_in_log_vtolgen[i].address == (const void *)&g_thrust && stand_in_log_vtolgen[i].type == LOG_FLOAT;
    if (strcmp(stand_in_log_vtolgen[i].name, "th2N") == 0)
      ok += stand_in_log_vtolgen[i].address == (const void *)&g_cf.rt.est.theta2[0];
  }
  tio_check(&c, ok == 2, "glue", "log group: thrust and th2N at their objects");
  ok = 0;
  for (i = 0; stand_in_param_vtolgen[i].name; ++i) {
    if (strcmp(stand_in_param_vtolgen[i].name, "Kwz") == 0)
      ok += stand_in_param_vtolgen[i].address == (void *)&g_staged.cfg.K_w[2][2];
    if (strcmp(stand_in_param_vtolgen[i].name, "apply") == 0)
      ok += stand_in_param_vtolgen[i].address == (void *)&g_apply && stand_in_param_vtolgen[i].type == PARAM_UINT8;
    if (strcmp(stand_in_param_vtolgen[i].name, "lengthUnit") == 0)
      ok += stand_in_param_vtolgen[i].address == (void *)&g_cf.length_unit
            && stand_in_param_vtolgen[i].type == (PARAM_FLOAT | PARAM_RONLY);
  }
  tio_check(&c, ok == 3, "glue", "parameter group: Kwz, apply and lengthUnit at their objects");
  tio_check(&c, g_cf.length_unit == VTOLGEN_CF_LENGTH_UNIT
                && g_cf.scaled == (VTOLGEN_CF_LENGTH_UNIT < VTOLGEN_R(1.0) || VTOLGEN_CF_LENGTH_UNIT > VTOLGEN_R(1.0)),
            "glue", "the length unit of the exported parameters (the config's saturation_width; 1 without)");
  (void)&appMain;  /* the app entry point is defined (else this does not link) */
  tio_puts("crazyflie firmware glue host test\n");
  return tio_summary(&c);
}
