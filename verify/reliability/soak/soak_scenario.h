/* soak_scenario.h — the timeline of a soak flight (verify/reliability/soak/soak.c): the reference r(t)
 * with its exact derivatives up to the fourth, the wind F_d(t), the injected sensor faults.
 * verify/reliability/soak_driver.py writes the scenario as a text file; soak_scenario_read parses it.
 *
 * Reference (C^4 by construction, so Assumption 1's r'''' exists everywhere):
 *   r(t) = w_0 + sum_k (w_k - w_{k-1}) S((t - t_k) / T_k)                 waypoint moves
 *        + A(t) (cos(omega t), sin(omega t), 0)   for each circle overlay
 *   A(t) = radius (S((t - t_on) / T_ramp) - S((t - t_off) / T_ramp))
 * with S the rest-to-rest step of degree 9, S(s) = s^5 (126 - 420 s + 540 s^2 - 315 s^3 +
 * 70 s^4) on [0, 1] (0 before, 1 after), whose derivatives 1..4 vanish at both ends.
 * Wind: F_d(t) = F_0 + sum_k (F_k - F_{k-1}) S((t - t_k) / T_k) (smooth gust fronts).
 *
 * File format (whitespace separated; '#' starts a comment line):
 *   params <VTOLGEN_RT_PARAMS_SIZE numbers>          the vtolgen_rt_params, flat
 *   plant <eps_M> <lever_arm> <coupling 0|1>
 *   run <duration s> <rate Hz> <substeps> <window_pre s> <window_post s> <band m>
 *       (band: the tolerance above the pre-fault level of the second recovery time)
 *   start <p 3> <v 3> <q 4> <omega 3>                 the initial true state
 *   estimates0 <theta1 3> <theta2 3> <theta3 3>       optional warm start (set_estimates), SI
 *   length_unit <c>                                   optional: fly in a length unit of c m
 *                                                     (extension, runtime/vtolgen_units.h)
 *   waypoint0 <x y z>
 *   move <t_k> <T_k> <x y z>                          (any number, in time order)
 *   wind0 <Fx Fy Fz>
 *   wind <t_k> <T_k> <Fx Fy Fz>                       (any number, in time order)
 *   circle <t_on> <t_off> <T_ramp> <radius> <omega>   (any number)
 *   fault <kind> <t_start> <duration> <arg>           kind: nan_p nan_v nan_q nan_w
 *                                                     freeze_q dt_spike (arg: the stall, s)
 */
#ifndef SOAK_SCENARIO_H
#define SOAK_SCENARIO_H

#include <stdio.h>

#include "vtolgen_runtime.h"

#define SOAK_MAX_EVENTS 256

typedef enum {
  SOAK_FAULT_NAN_P = 0,
  SOAK_FAULT_NAN_V,
  SOAK_FAULT_NAN_Q,
  SOAK_FAULT_NAN_W,
  SOAK_FAULT_FREEZE_Q,
  SOAK_FAULT_DT_SPIKE,
  SOAK_FAULT_KINDS
} soak_fault_kind;

typedef struct {
  double t0, T, x[3];
} soak_step_event;

typedef struct {
  double t_on, t_off, T_ramp, radius, omega;
} soak_circle;

typedef struct {
  soak_fault_kind kind;
  double t0, duration, arg;
} soak_fault;

typedef struct {
  double prm[VTOLGEN_RT_PARAMS_SIZE];
  double eps_M, lever_arm;
  int coupling;
  double duration, rate;
  int substeps;
  double window_pre, window_post, band;
  double start[13];
  int has_estimates0;
  double estimates0[9];
  int has_length_unit; /* the length-unit extension: saturation widths length_unit m, m/s */
  double length_unit;
  double waypoint0[3], wind0[3];
  int n_moves, n_winds, n_circles, n_faults;
  soak_step_event moves[SOAK_MAX_EVENTS], winds[SOAK_MAX_EVENTS];
  soak_circle circles[SOAK_MAX_EVENTS];
  soak_fault faults[SOAK_MAX_EVENTS];
} soak_scenario;

/* Parses a scenario file; on error prints what is wrong (with the line) and returns 0. */
int soak_scenario_read(FILE *f, soak_scenario *sc);

/* r, r', r'', r''', r'''' at t (5 x 3, row-major: the REFERENCE layout). */
void soak_reference(const soak_scenario *sc, double t, double ref[5][3]);

/* F_d(t), N, world (soak_wind_fn of soak_plant.h; ctx is the scenario). */
void soak_wind(const void *ctx, double t, double F[3]);

const char *soak_fault_name(soak_fault_kind k);

#endif
