/* SPDX-License-Identifier: BSD-3-Clause */
/* vtolgen_runtime.h — the controller object a flight stack owns and calls at a fixed rate.
 *
 * Hand-written C99 around generated/ (vtolgen_derive, vtolgen_controller): the adaptive
 * position-tracking controller of Roberts & Tayebi ("Adaptive position tracking of VTOL UAVs",
 * IEEE T-RO 27(1), 2011). This header is the whole integration guide.
 *
 * ------------------------------------------------------------------------------------------
 * 1. Usage
 *
 *     vtolgen_rt ctl;                          // one per vehicle; no malloc, no globals
 *     vtolgen_rt_params prm = {...};           // vehicle, gains, projection, bounds, dt_max
 *     if (vtolgen_rt_init(&ctl, &prm) != VTOLGEN_RT_OK) { ... vtolgen_rt_status_name(st) ... }
 *     every control period:
 *         st = vtolgen_rt_step(&ctl, &state, &setpoint, dt, &out);
 *         st == VTOLGEN_RT_OK: apply out.thrust (N) and out.torque (N m);
 *         otherwise: out holds the defined fallback (section 5); use your failsafe.
 *
 *   Any number of vtolgen_rt objects may live side by side (they share nothing); a single
 *   object is not thread-safe (one caller at a time). vtolgen_rt_step performs no I/O and no
 *   allocation; its run time is bounded (no loops over data): one evaluation of the generated
 *   controller, two on the rare step where the hemisphere memory flips (section 9).
 *
 * ------------------------------------------------------------------------------------------
 * 2. Units and frames (the paper's conventions, which are PX4's)
 *
 *   SI units: m, m/s, rad/s, kg, kg m^2, N, N m, s.
 *   World (inertial) frame: NED (x north, y east, z DOWN); gravity is +g along world z.
 *   Body frame: FRD (x forward, y right, z down).
 *   Attitude: unit quaternion Q = (q0, q1, q2, q3), SCALAR FIRST, rotating body FRD -> world
 *   NED: a body vector b has world coordinates Q (0,b) Q^-1 = R^T b, with
 *   R = I + 2 S(q)^2 - 2 q0 S(q) the world->body matrix of the paper. This is PX4's
 *   vehicle_attitude.q as is.
 *   Angular velocity omega: body FRD, rad/s (PX4 vehicle_angular_velocity.xyz).
 *   Outputs: thrust T = m u_t >= 0 in N along -body z (upwards for a level vehicle; PX4's
 *   normalized thrust is -T / T_max along body z); torque u in N m about the body FRD axes.
 *   ENU or NWU world / FLU body / scalar-last quaternions (ROS, rotorpy; Crazyflie): see
 *   vtolgen_frames.h, a tested adapter (state in, thrust/torque out).
 *
 * ------------------------------------------------------------------------------------------
 * 3. Inputs of a step
 *
 *   state    vtolgen_state (generated/vtolgen_generated.h): p (m), v (m/s) world NED,
 *            q body->world scalar first, omega (rad/s) body FRD.
 *   setpoint vtolgen_reference: r, r', r'', r''', r'''' world NED (a minimum-snap planner or
 *            any C^4 trajectory generator), and the heading psi, psi', psi'' (rad, rad/s,
 *            rad/s^2; an extension, section 9: set all three to 0 for the paper's law, which
 *            holds the heading psi = 0, north). Assumption 1 of the paper: ||r''|| <= delta_r and
 *            r''_z < delta_rz < g (a reference that accelerates downwards at >= g is not
 *            trackable with thrust >= 0). The step does not reject a reference outside these
 *            bounds (it still computes the control), but the paper's guarantee, and the
 *            a-priori distance to the singularity of section 6, are then lost.
 *   dt       the time in s since the previous step (the period of the loop), 0 < dt <= dt_max.
 *            It is the step of the discrete adaptation (section 4); the control itself is
 *            static in the state. Call rate: the loop rate of the attitude controller
 *            (250 Hz - 1 kHz on PX4-class hardware); dt_max (a parameter) bounds the step.
 *
 * ------------------------------------------------------------------------------------------
 * 4. The estimates and their discrete adaptation (reproduced exactly by verify/ in Python)
 *
 *   The controller is dynamic: its state is the three estimates theta1_hat, theta2_hat
 *   (estimates of theta_a = F_d / m, m/s^2, world NED) and theta3_hat (theta_b = eps_M F_d,
 *   N m). vtolgen_rt_init and vtolgen_rt_reset set them to 0. A successful step k:
 *     1. evaluates the generated chain (7)-(70) at (state_k, theta_hat_k, setpoint_k):
 *        outputs u_t, T, u and the rates theta_i_dot of (51), (69), (70) (these outputs
 *        use theta_hat_k, the estimates BEFORE the update);
 *     2. explicit Euler with zero-order hold: c_i = theta_i_hat_k + dt * theta_i_dot;
 *     3. radial clip: with rho_i = (delta_i + eps_alpha[i-1]) * (1 - VTOLGEN_RT_CLIP_SHRINK),
 *        delta_1 = delta_a + k_theta, delta_2 = delta_a, delta_3 = delta_b (eps_alpha: the
 *        three projection margins of (24), one per estimate; the paper's single margin when
 *        all three are equal):
 *        theta_i_hat_{k+1} = c_i if (c_i1^2 + c_i2^2) + c_i3^2 <= rho_i^2 (the common case);
 *        otherwise, with s = max_j |c_ij|, u = c_i / s, m = sqrt(u_1^2 + u_2^2 + u_3^2)
 *        (= ||c_i|| / s):
 *        theta_i_hat_{k+1} = (u / m) * rho_i   if m > rho_i / s   (i.e. ||c_i|| > rho_i),
 *                            c_i               otherwise (also for c_i = 0).
 *        (Scaled so that nothing overflows or becomes subnormal for any finite c_i;
 *        verify/bindings/runtime.py euler_clip does these same operations.)
 *   Why: explicit Euler is what a fixed-rate loop does and costs one multiply-add per
 *   component; the smooth projection (22)-(26) keeps ||theta_i_hat|| < delta_i + eps_alpha_i only in
 *   continuous time, and one Euler step with a large dt * theta_dot can leave that ball. The
 *   clip restores, in discrete time, the property the proof uses (||theta1_hat|| <
 *   delta_a + k_theta + eps_alpha[0], hence the bound (59) on mu_d3 and u_t >= g - mu_d3_bar > 0).
 *   The shrink factor (8 machine epsilons) makes the stored, rounded value satisfy
 *   ||theta_i_hat|| <= delta_i + eps_alpha[i-1] even after rounding; it changes nothing else.
 *   A step that returns an error leaves the estimates untouched.
 *
 * ------------------------------------------------------------------------------------------
 * 5. Status codes and what happens on bad input
 *
 *   Every function returns a vtolgen_rt_status; vtolgen_rt_status_name() gives its name.
 *   vtolgen_rt_init / vtolgen_rt_set_params validate every parameter, in the order of the
 *   codes below, and return the code of the FIRST violated requirement (each code names one
 *   parameter). On failure, init leaves the object unusable (step returns
 *   VTOLGEN_RT_ERR_NOT_INITIALIZED); set_params leaves the previous parameters in force.
 *   Not checked: the gain conditions Delta_v > 0, Delta_q > 0 of (62)-(63), sufficient
 *   conditions of the proof with a free epsilon_q (see `vtolgen gains`).
 *
 *   vtolgen_rt_step checks, in this order, and on the first failure returns its code:
 *     ERR_NULL             a NULL pointer (out is written if it is not NULL)
 *     ERR_NOT_INITIALIZED  init never succeeded on this object
 *     ERR_DT               dt not finite, dt <= 0 or dt > dt_max
 *     ERR_STATE            a state component non-finite or |x| > VTOLGEN_RT_INPUT_MAX
 *     ERR_SETPOINT         a setpoint component non-finite or |x| > VTOLGEN_RT_INPUT_MAX
 *     ERR_QUAT_NORM        | ||q|| - 1 | > VTOLGEN_RT_QUAT_TOL (within it q is normalized)
 *     ERR_SINGULAR         the extraction singularity (13): u_t <= VTOLGEN_RT_SINGULAR_TOL*g
 *                          or c_1 <= VTOLGEN_RT_SINGULAR_TOL*g (section 6); checked on mu_d
 *                          (35) BEFORE the generated code divides by u_t and c_1 (c_1
 *                          evaluated without cancellation), and again on the generated u_t
 *                          and c_1
 *     ERR_OUTPUT           a generated output, or an updated estimate, is not finite
 *   On every error the estimates are untouched and *out is the defined fallback:
 *     mu_d = 0, u_t = g, thrust = m g (hover thrust), c1 = 2 g, q_d = q_tilde = (1, 0, 0, 0),
 *     and every other output (torque, the three estimate rates, omega_d) = 0; if self is
 *     NULL or not initialized (no m, g known) u_t = thrust = c1 = 0 as well.
 *   That is the extraction (14)-(16) of mu_d = 0: zero torque and hover thrust. It is a
 *   well-defined number for a logger, not a recovery strategy: on an error status a flight
 *   stack should run its own failsafe. No output of a step is ever NaN or Inf.
 *
 *   What to do, per status (the demo's handle_status in examples/closed_loop_demo.c does
 *   this). TRANSIENT: a single bad sample that the next period normally does not repeat;
 *   PERSISTENT: the cause stays until someone acts.
 *     OK                   apply out->thrust and out->torque. If vtolgen_rt_saturation()
 *                          is non-zero an actuator limit acted (section 8): still apply them
 *                          (they are the clamped values) and log; saturation that lasts means
 *                          the reference or the disturbance is beyond the vehicle: slow the
 *                          reference (vtolgen_refgen.h limits) or land.
 *     ERR_DT               transient (one late or early sample, a clock glitch): hold the
 *                          last OK output for this period; the next period, with the true dt,
 *                          normally succeeds. Repeated for more than a few periods: the loop's
 *                          timing is broken, persistent: failsafe.
 *     ERR_STATE,           transient if the estimator produced one bad sample: hold the last
 *     ERR_QUAT_NORM        OK output for one period; repeated: the estimator failed,
 *                          persistent: failsafe (land on an independent attitude estimate).
 *     ERR_SETPOINT         persistent: the setpoint source is broken (planner, generator);
 *                          the controller is fine: hold position (restart the reference
 *                          generator at the vehicle's position) or land.
 *     ERR_SINGULAR         persistent while the reference or the estimates stay outside
 *                          Assumptions 1-2 (a demanded acceleration >= g downwards): failsafe
 *                          (a level attitude hold) and check the reference's bounds.
 *     ERR_OUTPUT           persistent (a numerical failure that should not happen with valid
 *                          parameters and inputs): failsafe, land, report it.
 *     ERR_NULL,            persistent programming errors: do not arm.
 *     ERR_NOT_INITIALIZED
 *     init / set_params    parameter codes (10-33) are persistent: refuse to arm (init), or
 *                          keep flying the previous parameters (set_params changes nothing).
 *   Holding the last output for one period is safe for the estimates: an error step leaves
 *   them untouched, and the next OK step integrates over its own dt.
 *
 * ------------------------------------------------------------------------------------------
 * 6. The extraction singularity
 *
 *   (14)-(16) extract u_t and Q_d from mu_d; they divide by u_t = ||g z - mu_d|| and by
 *   c_1 = u_t + g - mu_d3 (19), which vanish on the set L of (13): mu_d = (0, 0, mu_d3 >= g).
 *   With the parameters init accepts (mu_d3_bar < g, (59)) and a reference inside
 *   Assumption 1, u_t >= g - mu_d3_bar and c_1 >= 2 (g - mu_d3_bar) > 0, so the check never
 *   fires in the paper's setting; it catches references or estimates outside it.
 *
 * ------------------------------------------------------------------------------------------
 * 7. Precision
 *
 *   One real type, vtolgen_real (generated/vtolgen_real.h): double, or float when the whole
 *   build (this library, generated/, and the code that includes this header) defines
 *   VTOLGEN_FLOAT. The float build performs no double-precision operation (checked with
 *   nm -u on arm-none-eabi-gcc objects for Cortex-M4F). The float-vs-double error of each
 *   output is measured and bounded by the project's checks; docs/performance.md ("float
 *   err", "Float accuracy") has the figures and where they are largest.
 *
 * ------------------------------------------------------------------------------------------
 * 8. Actuator limits (EXTENSION beyond the paper)
 *
 *   Parameters: thrust_min, thrust_max (N) and torque_max[3] (N m, per body FRD axis) of
 *   vtolgen_rt_params; 0 (and +Inf) is "no limit", so with all of them 0 the step is the
 *   paper's law bit for bit (tested). init checks 0 <= thrust_min < m g < thrust_max (the
 *   vehicle can hover) and torque_max[i] >= 0 (ERR_THRUST_LIMITS, ERR_TORQUE_LIMITS).
 *   `vtolgen export` fills them from the config's [vehicle] (explicit keys or the motor model
 *   [vehicle.motors], derive/actuators.py: limits chosen so that every clamped command is
 *   realisable by the rotors together).
 *   What a step does: after the generated chain and its checks, out->thrust is clamped to
 *   [thrust_min, thrust_max] and each out->torque[i] to [-torque_max[i], torque_max[i]];
 *   every other output (u_t, q_d, omega_d, the estimate rates, ...) is the controller's.
 *   The unclamped demand is in self->thrust_demand and self->torque_demand, and
 *   vtolgen_rt_saturation(self) returns the VTOLGEN_RT_SAT_* flags of the limits that acted.
 *   A saturated step returns VTOLGEN_RT_OK: it is not an error and needs no failsafe.
 *   The estimates while saturated: HELD (a step with a non-zero flag leaves theta_hat
 *   unchanged; the free steps run section 4). The velocity error during saturation holds the
 *   actuator deficit, which the law (51), (69), (70) would read as disturbance and integrate
 *   toward the projection bound (windup, bounded by the projection but slow to unwind).
 *   Measured against integrating as usual and against scaling the rates (docs/saturation.md,
 *   make saturation-docs): from the 179 deg upside-down start of a thrust-to-weight 1.4
 *   quadrotor, holding ends 40 s at 9.5 cm (integrating: 3.0 m, still saturated 36 % of the
 *   time; scaling: 0.52 m); with thrust-to-weight 2 all three recover, holding to 1.9e-9 m
 *   (integrating 4.6e-5 m); the far start and the figure eight at the edge of Assumption 1
 *   barely saturate and the three agree within 10 %.
 *   What it does to the guarantees: Theorem 1 assumes the computed thrust and torque are
 *   applied. While a limit acts, the closed loop is not the paper's: no Lyapunov decrease and
 *   no convergence are claimed. What is kept: the estimates stay inside their balls
 *   (section 4), so the bound (59) on mu_d3 and u_t > 0 still hold, and the outputs stay
 *   defined. If no limit acts from some time t1 on, the loop from t1 is the paper's with the
 *   state at t1 as its initial condition, and Theorem 1's claims apply from there. Nothing
 *   guarantees that t1 exists: a limit can act forever (a wind or a reference beyond the
 *   vehicle's authority). Choose delta_r, delta_a (Assumption 1 and 2) within the authority:
 *   thrust_max >= m (g + delta_a + delta_r + the feedback's share) leaves room to track.
 *
 * ------------------------------------------------------------------------------------------
 * 9. Extensions beyond the paper: heading and quaternion sign (docs/attitude-extensions.md)
 *
 *   Heading. The paper tracks position only; its Q_d of (15)-(16) has q_d3 = 0 (desired yaw
 *   fixed at north). The generated controller takes a heading psi (rad, NED: 0 = north,
 *   positive clockwise seen from above) with psi', psi'' in the setpoint and uses
 *   Q_d = Q_d(15)-(16) ⊙ (cos(psi/2), 0, 0, sin(psi/2)): the same thrust direction, turned
 *   by psi about the desired body z axis. psi is the twist of Q_d about the vertical,
 *   psi = 2 atan2(q_d3, q_d0): the heading of the desired body x axis once the desired
 *   attitude is levelled along the shortest rotation (for a tilted vehicle its horizontal
 *   projection differs from psi by at most pi/2 - 2 atan(sqrt(cos tilt)): 0.1 deg at 10 deg of
 *   tilt, 4.1 deg at 30 deg). psi need not be wrapped (the step is 4 pi periodic in psi and
 *   continuous); a wrapped psi that jumps by 2 pi flips the sign of Q_d, which the hemisphere
 *   choice below absorbs (with the paper's law it would unwind). Command your current heading
 *   to hold it: psi = 2 atan2(q3, q0) of a level vehicle. psi = psi' = psi'' = 0 is the paper.
 *   Quaternion sign. Q and -Q are the same attitude, but the paper's feedback -gamma_q q~
 *   (68), K_q q~ (56) is odd in the sign: for Q~ near -1 it turns the vehicle a full turn
 *   ("unwinding"). The object keeps a memory h in {-1, +1} (Mayhew, Sanfelice & Teel,
 *   "Quaternion-based hybrid control for robust global attitude tracking", IEEE TAC 2011): a
 *   step evaluates the generated controller on h Q (after normalization); if that gives
 *   q~0 < -delta_h (i.e. h q~0(Q) < -delta_h), h flips and the controller is evaluated again
 *   on the flipped Q. Only the sign fed in changes: estimates, guards and the rest of the step
 *   are as in sections 3-6, and every output belongs to h Q (q_tilde has q~0 >= -delta_h).
 *   delta_h: a vehicle whose attitude error is near 180 deg keeps turning the way it turns
 *   until the error passes 180 deg + 2 asin(delta_h) (23 deg for the default 0.2), so no
 *   noise below that band can make it chatter; a larger delta_h tolerates more noise and
 *   allows a longer turn (up to 360 deg as delta_h -> 1). h starts at +1 (init); a step that
 *   returns OK stores its h (a step clamped by the actuator limits of section 8 as well), a
 *   step with an error status keeps the old one. The paper's law is delta_h = VTOLGEN_RT_DELTA_H_PAPER (h = +1).
 *
 * ------------------------------------------------------------------------------------------
 * 10. Drag extension (beyond the paper; structural; docs/drag-extension.md)
 *
 *   Only in a drag build (`vtolgen generate --config F --out DIR` for a config with
 *   [vehicle] drag; its vtolgen_generated.h defines VTOLGEN_EXTENSION_DRAG): the design model
 *   is v' = mu + theta_a - D v, D = vtolgen_config.drag (1/s, NED, row-major), and the law
 *   cancels the known drag (mu_d (35) + D v, with the tuning function and Omega_d' derived for
 *   it). init checks D finite with D + D^T positive semi-definite (ERR_DRAG). The committed
 *   generated/ has no drag: vtolgen_config is the paper's and this section does not apply.
 *
 * ------------------------------------------------------------------------------------------
 * 11. Diagonal matrices (a code-generation choice, not a change of the law)
 *
 *   `vtolgen generate --diagonal --out DIR` writes a step for diagonal I_b, Gamma_v, K_q, K_w
 *   (its vtolgen_generated.h defines VTOLGEN_DIAGONAL_MATRICES): the off-diagonal entries are
 *   structural zeros, so the step has ~11 % fewer operations (docs/performance.md); the
 *   diagonal entries stay runtime inputs, and the structs are the same. init and set_params
 *   of such a build refuse a config where one of those off-diagonal entries is not zero
 *   (ERR_INERTIA, ERR_GAMMA_V, ERR_K_Q, ERR_K_W): the step would ignore it. The committed
 *   generated/ is the general build.
 */
#ifndef VTOLGEN_RUNTIME_H
#define VTOLGEN_RUNTIME_H

#include <float.h>
#include <stddef.h>
#include "vtolgen_generated.h"

#ifdef __cplusplus
extern "C" {
#endif

/* Thresholds of the step guards (section 5). */
#define VTOLGEN_RT_QUAT_TOL VTOLGEN_R(1e-3)     /* | ||q|| - 1 | above this: ERR_QUAT_NORM */
#define VTOLGEN_RT_INPUT_MAX VTOLGEN_R(1e6)     /* |component| above this: ERR_STATE/SETPOINT;
                                             * keeps (1 + |x|^2)^(3/2) of (30) finite in float */
#ifdef VTOLGEN_FLOAT
/* c_1 / (2 u_t) = q_d0^2 of (15): c_1 -> 0 is a desired attitude that turns upside down, and
 * Phi of (19) grows like 1/(u_t^2 c_1). In float the step gives up at c_1 = 1e-4 g (a desired
 * tilt within ~1 deg of inverted, Phi ~1e4 times its hover size), where the float chain's
 * relative error, 3e-6 at ordinary states, would be amplified by that factor. */
#define VTOLGEN_RT_SINGULAR_TOL VTOLGEN_R(1e-4)
#define VTOLGEN_RT_CLIP_SHRINK (VTOLGEN_R(8.0) * FLT_EPSILON)
#else
#define VTOLGEN_RT_SINGULAR_TOL VTOLGEN_R(1e-9) /* the same as `vtolgen eval` (verify/bindings/backends.py):
                                             * a desired tilt within ~0.005 deg of inverted */
#define VTOLGEN_RT_CLIP_SHRINK (VTOLGEN_R(8.0) * DBL_EPSILON)
#endif
/* Relative asymmetry |A_ij - A_ji| <= VTOLGEN_RT_SYM_TOL * max|A| accepted in the matrices
 * that must be symmetric (inertia, Gamma_v, K_q, K_w): CAD or TOML round-off, no more. */
#define VTOLGEN_RT_SYM_TOL VTOLGEN_R(1e-6)
/* Positive definite: every Cholesky pivot (before its square root) > VTOLGEN_RT_SPD_TOL * max|A| (condition
 * number below ~1/VTOLGEN_RT_SPD_TOL); a smaller pivot is the rounding noise of a singular
 * matrix, not a margin. */
#ifdef VTOLGEN_FLOAT
#define VTOLGEN_RT_SPD_TOL (VTOLGEN_R(64.0) * FLT_EPSILON)
#else
#define VTOLGEN_RT_SPD_TOL (VTOLGEN_R(64.0) * DBL_EPSILON)
#endif

/* Saturation flags (extension, section 8): which actuator limit acted in the last step.
 * Not an error: the step returned OK and out holds the clamped thrust and torque. */
#define VTOLGEN_RT_SAT_THRUST_LOW 1u    /* thrust raised to thrust_min */
#define VTOLGEN_RT_SAT_THRUST_HIGH 2u   /* thrust lowered to thrust_max */
#define VTOLGEN_RT_SAT_TORQUE_X 4u      /* |torque x| clamped to torque_max[0] */
#define VTOLGEN_RT_SAT_TORQUE_Y 8u
#define VTOLGEN_RT_SAT_TORQUE_Z 16u
/* Hemisphere choice (extension, section 9): default hysteresis delta_h, and the value that
 * selects the paper's law h = +1 (no memory, unwinding). */
#define VTOLGEN_RT_DELTA_H_DEFAULT VTOLGEN_R(0.2)
#define VTOLGEN_RT_DELTA_H_PAPER VTOLGEN_R(1.0)

/* Status codes. Values are stable (logs, bindings). */
typedef enum {
  VTOLGEN_RT_OK = 0,
  VTOLGEN_RT_ERR_NULL = 1,              /* a NULL pointer argument */
  /* parameters (init / set_params): the one named violates the paper's requirement */
  VTOLGEN_RT_ERR_MASS = 10,             /* m > 0, finite */
  VTOLGEN_RT_ERR_GRAVITY = 11,          /* g > 0, finite */
  VTOLGEN_RT_ERR_INERTIA = 12,          /* I_b = I_b^T > 0 (Cholesky), finite; diagonal for a --diagonal build */
  VTOLGEN_RT_ERR_K1 = 13,               /* k_1 > 0 (35) */
  VTOLGEN_RT_ERR_KV = 14,               /* k_v > 0 (35) */
  VTOLGEN_RT_ERR_K_THETA = 15,          /* k_theta > 0 (28) */
  VTOLGEN_RT_ERR_GAMMA_V = 16,          /* Gamma_v = Gamma_v^T > 0 (35); diagonal for a --diagonal build */
  VTOLGEN_RT_ERR_K_Q = 17,              /* K_q = K_q^T > 0 (56); diagonal for a --diagonal build */
  VTOLGEN_RT_ERR_K_W = 18,              /* K_w = K_w^T > 0 (68); diagonal for a --diagonal build */
  VTOLGEN_RT_ERR_GAMMA_Q = 19,          /* gamma_q > 0 (48) */
  VTOLGEN_RT_ERR_GAMMA_THETA1 = 20,     /* gamma_theta1 > 0 (48) */
  VTOLGEN_RT_ERR_GAMMA_THETA2 = 21,     /* gamma_theta2 > 0 (66) */
  VTOLGEN_RT_ERR_GAMMA_THETA3 = 22,     /* gamma_theta3 > 0 (66) */
  VTOLGEN_RT_ERR_DELTA_A = 23,          /* 0 < delta_a < g (Assumption 2) */
  VTOLGEN_RT_ERR_DELTA_B = 24,          /* delta_b > 0 (Assumption 2) */
  VTOLGEN_RT_ERR_EPS_ALPHA = 25,        /* eps_alpha[i] > 0 (24), all three margins */
  VTOLGEN_RT_ERR_DELTA_ALPHA = 26,      /* delta_alpha > 0 (26), delta_alpha^2 not subnormal */
  VTOLGEN_RT_ERR_DELTA_R = 27,          /* delta_r > 0, finite (Assumption 1) */
  VTOLGEN_RT_ERR_DELTA_RZ = 28,         /* 0 < delta_rz < g, finite (Assumption 1) */
  VTOLGEN_RT_ERR_MU_D3_BAR = 29,        /* mu_d3_bar of (59) < g */
  VTOLGEN_RT_ERR_DT_MAX = 30,           /* dt_max > 0, finite */
  VTOLGEN_RT_ERR_DERIVED = 31,          /* a derived constant (K_p, k_alpha (24), ...) is not
                                         * finite in vtolgen_real (e.g. k_alpha overflows float) */
  VTOLGEN_RT_ERR_THRUST_LIMITS = 32,    /* extension: 0 <= thrust_min < m g < thrust_max (or
                                         * thrust_max 0 / +Inf: off), not NaN */
  VTOLGEN_RT_ERR_TORQUE_LIMITS = 33,    /* extension: torque_max[i] >= 0 (0 / +Inf: off), not NaN */
  VTOLGEN_RT_ERR_DRAG = 34,             /* extension: the drag D finite, D + D^T positive semi-definite (principal minors >= 0) */
  /* step */
  VTOLGEN_RT_ERR_NOT_INITIALIZED = 40,
  VTOLGEN_RT_ERR_DT = 41,
  VTOLGEN_RT_ERR_STATE = 42,
  VTOLGEN_RT_ERR_SETPOINT = 43,
  VTOLGEN_RT_ERR_QUAT_NORM = 44,
  VTOLGEN_RT_ERR_SINGULAR = 45,
  VTOLGEN_RT_ERR_OUTPUT = 46,
  /* vtolgen_rt_set_estimates */
  VTOLGEN_RT_ERR_ESTIMATES = 50,        /* a non-finite estimate */
  /* vtolgen_rt_set_hemisphere (extension, section 9) */
  VTOLGEN_RT_ERR_DELTA_H = 60,          /* extension: the hemisphere hysteresis delta_h in (0, 1] (1: the paper's law) */
  /* vtolgen_units.h (the length-unit extension) */
  VTOLGEN_RT_ERR_LENGTH_UNIT = 70       /* extension: a length unit c that is not finite and > 0, or whose square is not a normal number */
} vtolgen_rt_status;

/* Everything a user sets. cfg is the generated layout (vehicle, gains, projection
 * constants: see vtolgen_generated.h for units); the rest is what init needs besides.
 * `vtolgen export --config FILE --out FILE.h` writes an initializer of this struct from a
 * TOML config, and a table of every field (name, index, unit, range, doc). */
typedef struct {
  vtolgen_config cfg;
  vtolgen_real delta_r;   /* ||r''|| <= delta_r, m/s^2, > 0 (Assumption 1) */
  vtolgen_real delta_rz;  /* r''_z < delta_rz < g, m/s^2, > 0 (Assumption 1); enters (59) */
  vtolgen_real dt_max;    /* largest accepted step dt, s (e.g. 5 control periods) */
  /* --- actuator limits (EXTENSION beyond the paper; section 8). 0 = no limit (so `= {0}`
   * and the paper's case are the same): thrust_max 0 or +Inf and torque_max[i] 0 or +Inf
   * switch that limit off; thrust_min 0 is no floor. All off: the paper's law bit for bit. */
  vtolgen_real thrust_min;    /* N, >= 0, < m g */
  vtolgen_real thrust_max;    /* N, > m g (or 0: off) */
  vtolgen_real torque_max[3]; /* N m, per body FRD axis, |u_i| <= torque_max[i] (or 0: off) */
} vtolgen_rt_params;
#define VTOLGEN_RT_PARAMS_SIZE (VTOLGEN_CONFIG_SIZE + 8)

/* The controller object. Treat the members as read-only; change them through the functions. */
typedef struct {
  vtolgen_rt_params prm;     /* the parameters in force */
  vtolgen_derived par;        /* derived once by vtolgen_derive at init/set_params */
  vtolgen_estimates est;     /* theta1_hat, theta2_hat, theta3_hat */
  vtolgen_real rho[3];           /* clip radii of section 4 */
  vtolgen_real mu_d3_bar;        /* (59), m/s^2 */
  vtolgen_real kz_bound;         /* ||K_p z^T|| + K_v: mu_d3 <= r''_3 - theta1_hat_3 + kz_bound (35) */
  /* work buffers of a step, sized by the generated layouts */
  vtolgen_state x;           /* the state, quaternion normalized */
  vtolgen_estimates next;    /* the updated estimates before they are checked */
  /* actuator limits (extension, section 8): what the last OK step demanded before the clamp */
  vtolgen_real thrust_demand;    /* N */
  vtolgen_real torque_demand[3]; /* N m */
  unsigned saturation;       /* VTOLGEN_RT_SAT_* of the last step (0 after an error) */
  /* hemisphere choice (extension beyond the paper, section 9) */
  vtolgen_real delta_h;          /* hysteresis, 0 < delta_h < 1; VTOLGEN_RT_DELTA_H_PAPER: h = +1 */
  vtolgen_real hemisphere;       /* the memory h in {-1, +1}: the generated controller sees h Q */
  unsigned long magic;       /* VTOLGEN_RT_MAGIC once init succeeded */
} vtolgen_rt;
#define VTOLGEN_RT_MAGIC 0x76746f6cUL

/* (59): mu_d3_bar = k_1 ||z^T Gamma_v^-1|| + k_v + 2 k_theta + delta_a + delta_rz + eps_alpha[0]
 * (the margin of theta1_hat, whose ball bounds mu_d of (35) in (58)),
 * with K_p = k_1 Gamma_v^-1 (so k_1 ||z^T Gamma_v^-1|| is the norm of the third row of K_p).
 * Returns a non-finite value if Gamma_v is singular. */
vtolgen_real vtolgen_rt_mu_d3_bar(const vtolgen_rt_params *prm);

/* Validate prm (section 5), derive the constants, zero the estimates. */
vtolgen_rt_status vtolgen_rt_init(vtolgen_rt *self, const vtolgen_rt_params *prm);

/* Change parameters in flight: validate, re-derive; the estimates are kept, clipped into the
 * new balls (section 4). On failure nothing changes. Needs a successful init first. */
vtolgen_rt_status vtolgen_rt_set_params(vtolgen_rt *self, const vtolgen_rt_params *prm);

/* Estimates to zero (e.g. on arming). */
vtolgen_rt_status vtolgen_rt_reset(vtolgen_rt *self);

/* One control period: see sections 3-6. out must not be NULL to receive the outputs, and must
 * not overlap state, setpoint or the controller object (the generated code takes restrict
 * pointers). */
vtolgen_rt_status vtolgen_rt_step(vtolgen_rt *self, const vtolgen_state *state,
                                  const vtolgen_reference *setpoint, vtolgen_real dt,
                                  vtolgen_outputs *out);

/* Read the estimates (e.g. to log or persist them). */
vtolgen_rt_status vtolgen_rt_get_estimates(const vtolgen_rt *self, vtolgen_estimates *est);

/* Write the estimates (e.g. warm start): each is clipped into its ball (section 4);
 * a non-finite component gives VTOLGEN_RT_ERR_ESTIMATES and changes nothing. */
vtolgen_rt_status vtolgen_rt_set_estimates(vtolgen_rt *self, const vtolgen_estimates *est);

/* mu_d of (35) alone, for the state and setpoint as given (q unused), with the current
 * estimates: the step's singularity pre-check evaluates exactly this. */
vtolgen_rt_status vtolgen_rt_mu_d_35(const vtolgen_rt *self, const vtolgen_state *state,
                                     const vtolgen_reference *setpoint, vtolgen_real mu_d[3]);

/* The VTOLGEN_RT_SAT_* mask of the last step (section 8); 0 if no limit acted, after an error
 * status, or for a NULL / uninitialized object. */
unsigned vtolgen_rt_saturation(const vtolgen_rt *self);
/* Hemisphere choice (extension, section 9). delta_h in (0, 1): hysteretic (init sets
 * VTOLGEN_RT_DELTA_H_DEFAULT); delta_h = VTOLGEN_RT_DELTA_H_PAPER (1): the paper's law, h = +1
 * from now on. Anything else (NaN included): VTOLGEN_RT_ERR_DELTA_H, nothing changes. The
 * memory h is kept otherwise (also by set_params and reset). */
vtolgen_rt_status vtolgen_rt_set_hemisphere(vtolgen_rt *self, vtolgen_real delta_h);

/* The memory h (+1 or -1) the next step starts from, for logging. */
vtolgen_rt_status vtolgen_rt_get_hemisphere(const vtolgen_rt *self, vtolgen_real *h);

/* "OK", "ERR_MASS", ...; "UNKNOWN" for a value that is not a status. */
const char *vtolgen_rt_status_name(vtolgen_rt_status status);

/* sizeof(vtolgen_rt), for bindings that allocate the object themselves. */
size_t vtolgen_rt_sizeof(void);

#ifdef __cplusplus
}
#endif

#endif /* VTOLGEN_RUNTIME_H */
