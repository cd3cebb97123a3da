/* SPDX-License-Identifier: BSD-3-Clause */
/* vtolgen_units.h — the length-unit extension (beyond the paper; derive/units.py and
 * docs/gains.md section 6): the controller of vtolgen_runtime.h run in a length unit of c
 * metres. The paper's law is dimensionally homogeneous except where a length enters a
 * saturation: z (29) and phi (30) take p~ (m) and v~ (m/s) as pure numbers, and theta1_hat's
 * ball delta_a + k_theta adds a gain's bound to an acceleration. In a unit of c metres, with
 * the gains kept at their small-signal values, exactly those change: the saturations become
 * K_p c z(p~/c) and K_v c z(v~/c) (widths c m and c m/s, slopes unchanged), the ball
 * delta_a + c k_theta, and (59) and the worst-case thrust charge c (K_p + k_v + 2 k_theta).
 * Theorem 1 in the new unit is Theorem 1; the smoothing delta_alpha of (26) is used as given.
 *
 * The core is never changed: the parameters are converted once and the inputs scaled in, the
 * outputs out, around the unchanged runtime (and around the frame adapters of
 * vtolgen_frames.h, which commute with a change of length unit). Use:
 *
 *   vtolgen_units_params(&prm_si, c, &prm);   (then vtolgen_rt_init / vtolgen_rt_set_params)
 *   vtolgen_units_step(&rt, c, &x_si, &ref_si, dt, &out_si)        each control period, or
 *   vtolgen_units_step_enu_flu(&rt, c, &x_enu, &ref_enu, dt, &cmd_flu, &out_si)
 *
 * with the same c everywhere, the estimates through vtolgen_units_get/set_estimates and
 * mu_d (35) through vtolgen_units_mu_d_35.
 * Every conversion is a division or product by c or c^2 of the quantities with a length:
 *   length exponent 1: positions, velocities, r..r'''', accelerations (g, delta_a, delta_r,
 *                      delta_rz, eps_alpha[0..1], theta1_hat, theta2_hat, mu_d, u_t, c_1),
 *                      thrust (N) and its limits;
 *   length exponent 2: inertia, torques and their limits, K_w, gamma_q, gamma_theta3,
 *                      delta_b, eps_alpha[2], theta3_hat;
 *   none:              mass, time, angles and rates, k_1, k_v, k_theta, Gamma_v, K_q,
 *                      gamma_theta1, gamma_theta2, delta_alpha, the drag extension's D.
 * c = 1 changes nothing: the paper's controller, bit for bit. C99, no dynamic memory, no
 * global state; in a float build (VTOLGEN_FLOAT) all arithmetic is float. */
#ifndef VTOLGEN_UNITS_H
#define VTOLGEN_UNITS_H

#include "vtolgen_frames.h"
#include "vtolgen_runtime.h"

#ifdef __cplusplus
extern "C" {
#endif

/* c usable as a length unit: finite and > 0, and c * c a normal finite number of the build's
 * precision (else VTOLGEN_RT_ERR_LENGTH_UNIT). derive/units.py asks the same of a config in
 * float precision, so that both builds take it: about 1.1e-19 to 1.8e19 m. */
vtolgen_rt_status vtolgen_units_check(vtolgen_real c);

/* The parameters in the unit c: out = si with every field divided by c^(length exponent).
 * ERR_LENGTH_UNIT (out untouched) for a bad c, ERR_NULL for a NULL pointer; si == out ok. */
vtolgen_rt_status vtolgen_units_params(const vtolgen_rt_params *si, vtolgen_real c,
                                       vtolgen_rt_params *out);

/* In place: p, v (any of the state structs: NED, ENU/FLU, NWU/FLU) divided by c. */
void vtolgen_units_state_in(vtolgen_real c, vtolgen_real p[3], vtolgen_real v[3]);
/* In place: r, r', r'', r''', r'''' divided by c (the heading has no length). */
void vtolgen_units_reference_in(vtolgen_real c, vtolgen_reference *ref);
/* In place, outputs of the unit c to SI: u_t, thrust, mu_d, c_1, theta1_dot, theta2_dot
 * times c; torque, theta3_dot times c^2; attitudes and rates unchanged. */
void vtolgen_units_outputs_out(vtolgen_real c, vtolgen_outputs *out);
/* In place, a thrust (N) and torque (N m) of the unit c to SI (FLU or FRD alike). */
void vtolgen_units_command_out(vtolgen_real c, vtolgen_real *thrust, vtolgen_real torque[3]);
/* In place: theta1_hat, theta2_hat times c, theta3_hat times c^2 (_out: the unit c to SI) or
 * divided (_in: SI to the unit c). */
void vtolgen_units_estimates_out(vtolgen_real c, vtolgen_estimates *est);
void vtolgen_units_estimates_in(vtolgen_real c, vtolgen_estimates *est);

/* vtolgen_rt_step with SI inputs and outputs for a runtime initialized with parameters of the
 * unit c: the same status and guards (the input guards see the scaled values); out, on an
 * error the fallback, in SI. A bad c: ERR_LENGTH_UNIT, the estimates untouched, and out the
 * runtime's fallback in the unit it was initialized in (it does not know c). */
vtolgen_rt_status vtolgen_units_step(vtolgen_rt *self, vtolgen_real c, const vtolgen_state *state,
                                     const vtolgen_reference *setpoint, vtolgen_real dt,
                                     vtolgen_outputs *out);
/* vtolgen_rt_step_enu_flu likewise: cmd (FLU) and out (NED/FRD, may be NULL) in SI. */
vtolgen_rt_status vtolgen_units_step_enu_flu(vtolgen_rt *self, vtolgen_real c,
                                             const vtolgen_state_enu_flu *state,
                                             const vtolgen_reference *setpoint_enu,
                                             vtolgen_real dt, vtolgen_command_flu *cmd,
                                             vtolgen_outputs *out);

/* The estimates in SI of a runtime in the unit c (vtolgen_rt_get/set_estimates around the
 * conversion; the set clips in the unit c, as the step does). */
vtolgen_rt_status vtolgen_units_get_estimates(const vtolgen_rt *self, vtolgen_real c,
                                              vtolgen_estimates *est);
vtolgen_rt_status vtolgen_units_set_estimates(vtolgen_rt *self, vtolgen_real c,
                                              const vtolgen_estimates *est);

/* vtolgen_rt_mu_d_35 with SI state, setpoint and mu_d (m/s^2) for a runtime in the unit c:
 * the mu_d the step's singularity pre-check evaluates, in SI. ERR_NULL for a NULL pointer,
 * ERR_LENGTH_UNIT for a bad c (mu_d untouched either way). */
vtolgen_rt_status vtolgen_units_mu_d_35(const vtolgen_rt *self, vtolgen_real c,
                                        const vtolgen_state *state,
                                        const vtolgen_reference *setpoint, vtolgen_real mu_d[3]);

#ifdef __cplusplus
}
#endif

#endif /* VTOLGEN_UNITS_H */
