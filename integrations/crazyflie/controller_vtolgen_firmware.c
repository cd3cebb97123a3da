/* SPDX-License-Identifier: BSD-3-Clause */
/* controller_vtolgen_firmware.c — the vtolgen controller as the Crazyflie firmware's
 * out-of-tree controller: the OOT entry points, the mapping of the firmware's state_t /
 * sensorData_t / setpoint_t onto the pure C core (controller_vtolgen.h), control_t in
 * force/torque mode, a log group and a parameter group. Written against the firmware's
 * documented controller interface; built only inside a firmware build (the firmware defines
 * CRAZYFLIE_FW), a host build compiles this file to nothing. See README.md in this folder.
 *
 * The firmware calls its controller from the stabilizer task with global functions and no
 * user pointer, so this file (and only this file) keeps the controller object in a file-scope
 * variable, as the firmware's own controllers do.
 *
 * Ticks the core does not handle (not an absolute position setpoint, or a failed step) are
 * flown by the firmware's PID controller, initialized alongside.
 */
#ifdef CRAZYFLIE_FW

#include <stdbool.h>
#include <stdint.h>

#include "FreeRTOS.h"
#include "task.h"
#include "controller.h"
#include "controller_pid.h"
#include "log.h"
#include "param.h"
#include "stabilizer_types.h"

#include "controller_vtolgen.h"
#include "vtolgen_cf_params.h"  /* vtolgen_cf_default_params(): see README.md, step 2 */

#ifndef VTOLGEN_FLOAT
#error "build vtolgen with -DVTOLGEN_FLOAT inside the firmware (float only, see README.md)"
#endif

/* The step rate (Hz), a divisor of the stabilizer's RATE_MAIN_LOOP (1000 Hz). */
#ifndef VTOLGEN_CF_RATE_HZ
#define VTOLGEN_CF_RATE_HZ RATE_500_HZ
#endif

/* The length unit c (m) the parameters are flown in: the length-unit extension (saturation
 * widths c m and c m/s, vtolgen_units.h). `vtolgen export --function vtolgen_cf_default_params`
 * defines VTOLGEN_CF_DEFAULT_PARAMS_LENGTH_UNIT for a config with [gains] saturation_width;
 * absent, 1: the paper's law. */
#ifndef VTOLGEN_CF_LENGTH_UNIT
#ifdef VTOLGEN_CF_DEFAULT_PARAMS_LENGTH_UNIT
#define VTOLGEN_CF_LENGTH_UNIT VTOLGEN_CF_DEFAULT_PARAMS_LENGTH_UNIT
#else
#define VTOLGEN_CF_LENGTH_UNIT VTOLGEN_R(1.0)
#endif
#endif

/* An app needs appMain(); define VTOLGEN_CF_NO_APPMAIN if your app provides its own. */
#ifndef VTOLGEN_CF_NO_APPMAIN
void appMain(void)
{
  for (;;) vTaskDelay(M2T(2000));
}
#endif

static vtolgen_cf g_cf;                   /* the controller object */
static vtolgen_rt_params g_staged;        /* gains written by the parameter group */
static uint8_t g_apply;                   /* write 1: g_staged is validated and applied */
static uint8_t g_apply_status;            /* vtolgen_rt_status of the last apply */
static uint8_t g_result;                  /* vtolgen_cf_result of the last tick */
static uint8_t g_step_status;             /* vtolgen_rt_status of the last step */
static vtolgen_cf_setpoint g_sp;          /* the tick's inputs, mapped (off the stack) */
static vtolgen_cf_state g_st;
static float g_thrust, g_torque[3];       /* the command of the last handled tick */

void controllerOutOfTreeInit(void)
{
  vtolgen_cf_default_params(&g_staged);
  g_apply = 0;
  g_apply_status = (uint8_t)VTOLGEN_RT_OK;
  /* refused parameters: controllerOutOfTreeTest fails (the firmware's self test reports it),
   * and every tick would go to the PID (the core answers ERR_NOT_INITIALIZED) */
  if (vtolgen_cf_init_unit(&g_cf, &g_staged, VTOLGEN_CF_LENGTH_UNIT, RATE_MAIN_LOOP,
                           VTOLGEN_CF_RATE_HZ) != VTOLGEN_CF_OK)
    g_apply_status = (uint8_t)g_cf.last_status;
  controllerPidInit();
}

bool controllerOutOfTreeTest(void)
{
  return g_cf.magic == VTOLGEN_CF_MAGIC && controllerPidTest();
}

static void map_inputs(const setpoint_t *setpoint, const sensorData_t *sensors, const state_t *state)
{
  g_sp.position[0] = setpoint->position.x;
  g_sp.position[1] = setpoint->position.y;
  g_sp.position[2] = setpoint->position.z;
  g_sp.velocity[0] = setpoint->velocity.x;
  g_sp.velocity[1] = setpoint->velocity.y;
  g_sp.velocity[2] = setpoint->velocity.z;
  g_sp.acceleration[0] = setpoint->acceleration.x;
  g_sp.acceleration[1] = setpoint->acceleration.y;
  g_sp.acceleration[2] = setpoint->acceleration.z;
  g_sp.jerk[0] = setpoint->jerk.x;
  g_sp.jerk[1] = setpoint->jerk.y;
  g_sp.jerk[2] = setpoint->jerk.z;
  g_sp.yaw_deg = setpoint->attitude.yaw;
  g_sp.yaw_rate_deg = setpoint->attitudeRate.yaw;
  g_sp.mode_x = (int)setpoint->mode.x;
  g_sp.mode_y = (int)setpoint->mode.y;
  g_sp.mode_z = (int)setpoint->mode.z;
  g_sp.mode_yaw = (int)setpoint->mode.yaw;

  g_st.position[0] = state->position.x;
  g_st.position[1] = state->position.y;
  g_st.position[2] = state->position.z;
  g_st.velocity[0] = state->velocity.x;
  g_st.velocity[1] = state->velocity.y;
  g_st.velocity[2] = state->velocity.z;
  g_st.quat[0] = state->attitudeQuaternion.x;   /* the union's q0 is x: scalar LAST */
  g_st.quat[1] = state->attitudeQuaternion.y;
  g_st.quat[2] = state->attitudeQuaternion.z;
  g_st.quat[3] = state->attitudeQuaternion.w;
  g_st.gyro_deg[0] = sensors->gyro.x;           /* deg/s, body FLU */
  g_st.gyro_deg[1] = sensors->gyro.y;
  g_st.gyro_deg[2] = sensors->gyro.z;
}

void controllerOutOfTree(control_t *control, const setpoint_t *setpoint, const sensorData_t *sensors,
                         const state_t *state, const stabilizerStep_t stabilizerStep)
{
  vtolgen_cf_result r;
  if (g_apply) {  /* in-flight re-tuning: validated; on refusal the gains in force stay */
    g_apply_status = (uint8_t)vtolgen_cf_set_params(&g_cf, &g_staged);   /* SI, in the unit */
    g_apply = 0;
  }
  map_inputs(setpoint, sensors, state);
  r = vtolgen_cf_update(&g_cf, &g_sp, &g_st, (uint32_t)stabilizerStep, &g_thrust, g_torque);
  g_result = (uint8_t)r;
  g_step_status = (uint8_t)g_cf.last_status;
  if (r == VTOLGEN_CF_OK || r == VTOLGEN_CF_HELD) {
    control->controlMode = controlModeForceTorque;
    control->thrustSi = g_thrust;      /* N, along +body z */
    control->torqueX = g_torque[0];    /* N m, body FLU */
    control->torqueY = g_torque[1];
    control->torqueZ = g_torque[2];
  } else {
    controllerPid(control, setpoint, sensors, state, stabilizerStep);
  }
}

/**
 * The vtolgen adaptive controller (Roberts & Tayebi 2011): command, status, estimates.
 */
LOG_GROUP_START(vtolgen)
/** @brief vtolgen_cf_result of the last tick: 0 OK, 1 HELD, 2 NOT_HANDLED (PID), 3 FAILED (PID) */
LOG_ADD(LOG_UINT8, result, &g_result)
/** @brief vtolgen_rt_status of the last step (0 OK; see vtolgen_runtime.h) */
LOG_ADD(LOG_UINT8, status, &g_step_status)
/** @brief Commanded thrust (N) */
LOG_ADD(LOG_FLOAT, thrust, &g_thrust)
/** @brief Commanded torque about body x (N m) */
LOG_ADD(LOG_FLOAT, torqueX, &g_torque[0])
/** @brief Commanded torque about body y (N m) */
LOG_ADD(LOG_FLOAT, torqueY, &g_torque[1])
/** @brief Commanded torque about body z (N m) */
LOG_ADD(LOG_FLOAT, torqueZ, &g_torque[2])
/** @brief Estimate theta2_hat of F_d / m, x (m/s^2 / lengthUnit, controller frame NED: north = world +x) */
LOG_ADD(LOG_FLOAT, th2N, &g_cf.rt.est.theta2[0])
/** @brief Estimate theta2_hat of F_d / m, y (m/s^2 / lengthUnit, NED: east = world -y) */
LOG_ADD(LOG_FLOAT, th2E, &g_cf.rt.est.theta2[1])
/** @brief Estimate theta2_hat of F_d / m, z (m/s^2 / lengthUnit, NED: down = world -z) */
LOG_ADD(LOG_FLOAT, th2D, &g_cf.rt.est.theta2[2])
/** @brief Heading input of the last step (rad about NED down: -yaw) */
LOG_ADD(LOG_FLOAT, psi, &g_cf.psi)
/** @brief Steps that failed since boot (the PID flew those ticks) */
LOG_ADD(LOG_UINT32, nFailed, &g_cf.n_failed)
LOG_GROUP_STOP(vtolgen)

/**
 * Gains and projection margins of the vtolgen controller (the paper's symbols); write
 * apply = 1 to validate and use them (applyStatus: 0 accepted, else the vtolgen_rt_status of the first refused parameter).
 */
PARAM_GROUP_START(vtolgen)
/** @brief Vehicle mass (kg) */
PARAM_ADD(PARAM_FLOAT, mass, &g_staged.cfg.mass)
/** @brief k_1 of (35): K_p = k_1 Gamma_v^-1 */
PARAM_ADD(PARAM_FLOAT, k1, &g_staged.cfg.k1)
/** @brief k_v of (35) */
PARAM_ADD(PARAM_FLOAT, kv, &g_staged.cfg.kv)
/** @brief k_theta of (28) */
PARAM_ADD(PARAM_FLOAT, kTheta, &g_staged.cfg.k_theta)
/** @brief K_q of (56), diagonal x */
PARAM_ADD(PARAM_FLOAT, Kqx, &g_staged.cfg.K_q[0][0])
/** @brief K_q of (56), diagonal y */
PARAM_ADD(PARAM_FLOAT, Kqy, &g_staged.cfg.K_q[1][1])
/** @brief K_q of (56), diagonal z */
PARAM_ADD(PARAM_FLOAT, Kqz, &g_staged.cfg.K_q[2][2])
/** @brief K_w of (68), diagonal x */
PARAM_ADD(PARAM_FLOAT, Kwx, &g_staged.cfg.K_w[0][0])
/** @brief K_w of (68), diagonal y */
PARAM_ADD(PARAM_FLOAT, Kwy, &g_staged.cfg.K_w[1][1])
/** @brief K_w of (68), diagonal z */
PARAM_ADD(PARAM_FLOAT, Kwz, &g_staged.cfg.K_w[2][2])
/** @brief gamma_q of (48) */
PARAM_ADD(PARAM_FLOAT, gammaQ, &g_staged.cfg.gamma_q)
/** @brief gamma_theta1 of (51) */
PARAM_ADD(PARAM_FLOAT, gTh1, &g_staged.cfg.gamma_theta1)
/** @brief gamma_theta2 of (69) */
PARAM_ADD(PARAM_FLOAT, gTh2, &g_staged.cfg.gamma_theta2)
/** @brief gamma_theta3 of (70) */
PARAM_ADD(PARAM_FLOAT, gTh3, &g_staged.cfg.gamma_theta3)
/** @brief Projection margin (24) of theta1_hat (m/s^2); enters (59) */
PARAM_ADD(PARAM_FLOAT, epsTh1, &g_staged.cfg.eps_alpha[0])
/** @brief Projection margin (24) of theta2_hat (m/s^2) */
PARAM_ADD(PARAM_FLOAT, epsTh2, &g_staged.cfg.eps_alpha[1])
/** @brief Projection margin (24) of theta3_hat (N m) */
PARAM_ADD(PARAM_FLOAT, epsTh3, &g_staged.cfg.eps_alpha[2])
/** @brief Write 1 to validate and apply the gains and margins above */
PARAM_ADD(PARAM_UINT8, apply, &g_apply)
/** @brief Result of the last apply (0: accepted) */
PARAM_ADD(PARAM_UINT8 | PARAM_RONLY, applyStatus, &g_apply_status)
/** @brief Length unit c (m) of the length-unit extension: saturation widths c m, c m/s (1: the paper's); set at build time (VTOLGEN_CF_LENGTH_UNIT) */
PARAM_ADD(PARAM_FLOAT | PARAM_RONLY, lengthUnit, &g_cf.length_unit)
PARAM_GROUP_STOP(vtolgen)

#else
/* A host build: nothing here (ISO C needs at least one declaration in a translation unit). */
typedef int controller_vtolgen_firmware_host_build;
#endif /* CRAZYFLIE_FW */
