/* SPDX-License-Identifier: BSD-3-Clause */
/* controller_vtolgen.h — the vtolgen controller as a Crazyflie controller, pure C core.
 *
 * The core takes the Crazyflie's quantities as plain numbers and returns the force/torque
 * command; it includes no firmware header, so it builds and is tested on a host (make test).
 * controller_vtolgen_firmware.c, built only inside the firmware, maps the firmware's
 * state_t / sensorData_t / setpoint_t to these structs and fills control_t.
 *
 * Conventions (the Crazyflie's, all checked by the host tests against the NED runtime):
 *   world   NWU: x forward, y left, z up (whatever x axis the positioning system defines)
 *   body    FLU; attitude quaternion (x, y, z, w) SCALAR LAST, body -> world
 *   gyro    deg/s, body FLU (sensorData_t.gyro)
 *   yaw     degrees about world +z (counter-clockwise from above), 0 = facing world +x
 *   output  thrust in N along +body z, torque in N m about the body FLU axes (the firmware's
 *           controlModeForceTorque: thrustSi, torqueX/Y/Z)
 *
 * Behaviour of vtolgen_cf_update, called on every stabilizer tick (1 kHz):
 *   - A setpoint is handled only if x, y and z are all absolute (mode modeAbs): position,
 *     velocity, acceleration and jerk become r, r', r'', r''' (r'''' = 0: the Crazyflie's
 *     setpoint has no snap). Otherwise VTOLGEN_CF_NOT_HANDLED: the caller flies that tick
 *     with another controller, and the core disengages.
 *   - Take-over: on the first handled tick after init or after a not-handled tick the
 *     estimates are reset to zero (a disturbance estimate learned in another flight phase,
 *     or under another controller's command, is not carried over) and a step is computed at
 *     once, whatever the tick.
 *   - Subsampling: afterwards a step is computed when `divider` ticks (main rate / control
 *     rate) have passed since the previous one, with dt = elapsed ticks / main rate; on the
 *     ticks in between the result and command of the last step are returned unchanged
 *     (VTOLGEN_CF_HELD, or VTOLGEN_CF_FAILED again if the last step failed).
 *   - Heading (extension, vtolgen_runtime.h section 9): the core keeps a yaw `yaw` (rad about
 *     world +z, counter-clockwise seen from above, 0 = facing world +x) and feeds it with its
 *     rate as the reference heading psi, psi' (psi'' = 0), mapped to NED (psi_NED = -yaw):
 *       mode_yaw modeAbs       yaw = yaw_deg, rate = yaw_rate_deg (feedforward, may be 0)
 *       mode_yaw modeVelocity  yaw += yaw_rate_deg * dt at every step, rate = yaw_rate_deg
 *       otherwise              yaw held, rate 0
 *     At a take-over yaw starts at the vehicle's present heading. yaw is kept in (-2 pi, 2 pi]
 *     by steps of 4 pi (the step is 4 pi periodic in psi: nothing jumps); a wrapped yaw_deg
 *     that jumps by 360 deg flips the sign of Q_d, which the runtime's hemisphere memory
 *     absorbs. `psi` is the NED heading input of the last step (for logging).
 *   - A step that the runtime rejects (vtolgen_rt_status in `last_status`) gives
 *     VTOLGEN_CF_FAILED with the runtime's defined fallback in the command (hover thrust,
 *     zero torque); the estimates are untouched. The firmware glue then flies that tick
 *     with the firmware's PID controller.
 *
 *   - Length unit (extension, runtime/vtolgen_units.h): initialized with vtolgen_cf_init_unit
 *     and c != 1 (the config's gains.saturation_width, exported as
 *     VTOLGEN_CF_DEFAULT_PARAMS_LENGTH_UNIT), the SI parameters are converted once and each
 *     step's state and reference are divided by c, its outputs brought back to SI: the paper's
 *     law with saturation widths c m and c m/s. The estimates in rt are in that unit (theta1_hat,
 *     theta2_hat in c m/s^2, theta3_hat in c^2 N m). c = 1 (vtolgen_cf_init): nothing is scaled.
 *
 * Memory: everything a step works on lives in the vtolgen_cf object (NED state, reference,
 * outputs, command); the update's own stack frame holds scalars only. No malloc, no globals.
 */
#ifndef CONTROLLER_VTOLGEN_H
#define CONTROLLER_VTOLGEN_H

#include <stdint.h>
#include "vtolgen_frames.h"
#include "vtolgen_units.h"

#ifdef __cplusplus
extern "C" {
#endif

/* Setpoint axis modes, the same values as the firmware's stab_mode_t. */
#define VTOLGEN_CF_MODE_DISABLE 0
#define VTOLGEN_CF_MODE_ABS 1
#define VTOLGEN_CF_MODE_VELOCITY 2

/* What the core reads of a setpoint_t (world NWU, SI units except yaw). */
typedef struct {
  vtolgen_real position[3];      /* m */
  vtolgen_real velocity[3];      /* m/s */
  vtolgen_real acceleration[3];  /* m/s^2, kinematic (gravity not included) */
  vtolgen_real jerk[3];          /* m/s^3 */
  vtolgen_real yaw_deg;          /* degrees about +z, 0 = world +x */
  vtolgen_real yaw_rate_deg;     /* deg/s about +z (the firmware's attitudeRate.yaw) */
  int mode_x, mode_y, mode_z, mode_yaw;  /* VTOLGEN_CF_MODE_* */
} vtolgen_cf_setpoint;

/* What the core reads of state_t and sensorData_t. */
typedef struct {
  vtolgen_real position[3];   /* m, world NWU */
  vtolgen_real velocity[3];   /* m/s, world NWU */
  vtolgen_real quat[4];       /* (x, y, z, w) scalar last, body FLU -> world NWU */
  vtolgen_real gyro_deg[3];   /* deg/s, body FLU */
} vtolgen_cf_state;

/* Result codes of vtolgen_cf_init and vtolgen_cf_update. Values are stable (logs). */
typedef enum {
  VTOLGEN_CF_OK = 0,              /* a step was computed this tick; the command is new */
  VTOLGEN_CF_HELD = 1,            /* a skipped tick: the last step's command, unchanged */
  VTOLGEN_CF_NOT_HANDLED = 2,     /* not an absolute position setpoint: fly another controller */
  VTOLGEN_CF_FAILED = 3,          /* the last step failed: last_status names why; the command
                                   * is the runtime's defined fallback (hover, zero torque) */
  VTOLGEN_CF_ERR_NULL = 10,       /* a NULL pointer */
  VTOLGEN_CF_ERR_RATE = 11,       /* init: main rate not a positive multiple of control rate */
  VTOLGEN_CF_ERR_PARAMS = 12,     /* init: vtolgen_rt_init refused them (last_status: which) */
  VTOLGEN_CF_ERR_NOT_INITIALIZED = 13
} vtolgen_cf_result;

/* The controller object (one per vehicle). Treat the members as read-only (logging). */
typedef struct {
  vtolgen_rt rt;                 /* the runtime: parameters, derived constants, estimates */
  /* work buffers of a step (off the stack) */
  vtolgen_state_nwu_flu x_nwu;   /* the state in NWU/FLU, gyro in rad/s */
  vtolgen_state x;               /* the state in NED/FRD */
  vtolgen_reference ref;         /* the reference in NED */
  vtolgen_outputs out;           /* the last step's full outputs (NED/FRD) */
  vtolgen_real cmd_thrust;           /* the last command: N along +body z */
  vtolgen_real cmd_torque[3];        /* N m, body FLU */
  vtolgen_real yaw;                  /* the yaw commanded or held, rad about NWU +z (Heading) */
  vtolgen_real psi;                  /* the heading input of the last step, rad about NED +z */
  vtolgen_real length_unit;          /* c, m: the length-unit extension (1: the paper's widths) */
  int scaled;                        /* c != 1: the step scales in and out */
  vtolgen_rt_params prm_unit;        /* work buffer: SI parameters converted to the unit c */
  vtolgen_real dt_tick;              /* 1 / main rate, s */
  vtolgen_real dt;                   /* dt of the last step, s */
  uint32_t divider;              /* main ticks per step */
  uint32_t last_tick;            /* tick of the last step */
  vtolgen_rt_status last_status; /* status of the last step (or of init) */
  vtolgen_cf_result last_result; /* VTOLGEN_CF_OK or VTOLGEN_CF_FAILED: what a held tick repeats */
  int engaged;                   /* 1 between a take-over and the next not-handled tick */
  uint32_t n_steps, n_takeovers, n_failed;  /* counters (wrap around) */
  unsigned long magic;           /* VTOLGEN_CF_MAGIC once init succeeded */
} vtolgen_cf;
#define VTOLGEN_CF_MAGIC 0x76746366UL

/* Validate the rates (main_rate_hz = k * control_rate_hz, k >= 1) and the parameters
 * (vtolgen_rt_init; its status in last_status), zero the estimates, disengage. */
vtolgen_cf_result vtolgen_cf_init(vtolgen_cf *self, const vtolgen_rt_params *prm,
                                  uint32_t main_rate_hz, uint32_t control_rate_hz);

/* vtolgen_cf_init for the length-unit extension: prm in SI, flown in a unit of c metres (see
 * the header comment). A c that is not finite and > 0: VTOLGEN_CF_ERR_PARAMS with
 * last_status VTOLGEN_RT_ERR_LENGTH_UNIT. c = 1 is vtolgen_cf_init. */
vtolgen_cf_result vtolgen_cf_init_unit(vtolgen_cf *self, const vtolgen_rt_params *prm,
                                       vtolgen_real c, uint32_t main_rate_hz,
                                       uint32_t control_rate_hz);

/* New SI parameters in flight (vtolgen_rt_set_params in the object's unit): the status; when
 * refused the parameters in force stay. ERR_NULL for a NULL pointer, ERR_NOT_INITIALIZED. */
vtolgen_rt_status vtolgen_cf_set_params(vtolgen_cf *self, const vtolgen_rt_params *prm);

/* One stabilizer tick (see the header comment). thrust and torque[3] receive the command
 * for every result but NOT_HANDLED and the ERR_ codes, where they are left unchanged. */
vtolgen_cf_result vtolgen_cf_update(vtolgen_cf *self, const vtolgen_cf_setpoint *setpoint,
                                    const vtolgen_cf_state *state, uint32_t tick,
                                    vtolgen_real *thrust, vtolgen_real torque[3]);

/* Is this an absolute position setpoint (x, y and z in modeAbs)? */
int vtolgen_cf_handles(const vtolgen_cf_setpoint *setpoint);

/* The runtime status of the last step (or of init); ERR_NULL for a NULL self. */
vtolgen_rt_status vtolgen_cf_last_status(const vtolgen_cf *self);

/* "OK", "HELD", ...; "UNKNOWN" otherwise. */
const char *vtolgen_cf_result_name(vtolgen_cf_result result);

/* sizeof(vtolgen_cf), for bindings that allocate the object themselves. */
size_t vtolgen_cf_sizeof(void);

#ifdef __cplusplus
}
#endif

#endif /* CONTROLLER_VTOLGEN_H */
