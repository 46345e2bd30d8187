/*
 * ctrl.h - the balance and push controller: reference manual.
 *
 * Sparky balances on two wheels: zero torque drops it.  This header is the
 * controller of docs/model.md section 11 that a real Sparky runs at its
 * sample rate: state feedback about balance on what the robot measures
 * (wheel position and velocity from the encoders, torso pitch and pitch rate
 * from the IMU), a feed-forward for the planned acceleration, and the
 * torque clamped to the motor's limit away from the box and to the
 * library's feasible range (sparky_torque_range(),
 * sparky_linear_torque_range()) in contact, with the bits of the limit that
 * clamps.  The gains come from `sparky-dyn gains` (the gains file's K_x,
 * K_v, K_phi, K_phi_dot and rate_Hz).
 *
 * PHASES (SPARKY_CTRL_*) are a small state machine the caller advances with
 * sparky_ctrl_set_phase(); sparky_ctrl_step() computes every phase's law
 * each sample and the phase selects one.  Contact is detected from the
 * measurements (docs/model.md 11.7): out->contact says so, and the caller
 * decides the phase change (approach -> push).
 *
 * CONVENTIONS are sparky.h's and full.h's (SI units, x forward, pitch
 * positive leaning forward, T > 0 drives the wheels forward and the torso
 * backward).
 *
 * SCALAR TYPE and FIXED COST as in sparky.h: the functions marked HOT (those
 * a firmware calls every sample) execute the same instructions for every input (bad inputs are flagged and
 * replaced, outputs always finite); no heap, no stdio, reentrant.  The float
 * build names them sparky_f32_ctrl_*.  docs/mcu-costs.md gives their
 * instructions and stack per call on the STM32F405.
 */
#ifndef SPARKY_CTRL_H
#define SPARKY_CTRL_H

#include "sparky/full.h"
#include "sparky/sparky.h"

#ifdef __cplusplus
extern "C" {
#endif

#if defined(SPARKY_SINGLE)
#define sparky_ctrl_plant_linear sparky_f32_ctrl_plant_linear
#define sparky_ctrl_config_init sparky_f32_ctrl_config_init
#define sparky_ctrl_reset sparky_f32_ctrl_reset
#define sparky_ctrl_set_phase sparky_f32_ctrl_set_phase
#define sparky_ctrl_step sparky_f32_ctrl_step
#define sparky_ctrl_push_plan_init sparky_f32_ctrl_push_plan_init
#define sparky_ctrl_push_plan_lean sparky_f32_ctrl_push_plan_lean
#define sparky_ctrl_push_reset sparky_f32_ctrl_push_reset
#define sparky_ctrl_push_step sparky_f32_ctrl_push_step
#endif

/** Phases (docs/model.md 11.6).  Any other value is invalid
 *  (SPARKY_FLAG_INPUT; balance is used). */
enum {
  SPARKY_CTRL_BALANCE = 0,  /**< hold the position where the phase began */
  SPARKY_CTRL_DRIVE = 1,    /**< ramp to the set point's velocity */
  SPARKY_CTRL_APPROACH = 2, /**< as drive, at most the contact speed */
  SPARKY_CTRL_PUSH = 3,     /**< in contact: the plan's feed-forward and lean, clamped to its
                                 range */
  SPARKY_CTRL_RELEASE = 4,  /**< balance leaving the contact: the lean back to the free
                                 robot's, the position following the robot, clamped to the
                                 set point's range */
  SPARKY_CTRL_BACK_AWAY = 5 /**< as drive, backward (the set point's velocity, negated if > 0) */
};
/** Number of phases. */
#define SPARKY_CTRL_PHASES 6

/** The plant about balance (docs/model.md 11.1): the robot alone (hand
 *  separated, wheels rolling), z = (x, v, phi, phi'), u = T, z' = A z + B u
 *  linearised about phi = phi' = v = 0, T = 0. */
typedef struct sparky_ctrl_plant {
  sparky_real A[4][4];
  sparky_real B[4];
} sparky_ctrl_plant;

/** The closed form of the plant for the robot of m (the one source of the
 *  formula: `sparky-dyn gains` checks its numerical linearisation of
 *  sparky_full_evaluate against it, and sparky_ctrl_config_init() takes its
 *  prediction from it).  Returns m->flags (SPARKY_FLAG_PARAMS: m's harmless
 *  set was used).  Constant work, for when the parameters change (not
 *  measured on the microcontroller). */
uint32_t sparky_ctrl_plant_linear(const sparky_full_model *m, sparky_ctrl_plant *pl);

/** Flags of the controller, beyond sparky.h's SPARKY_FLAG_* (which
 *  out->limit_bits uses for the constraint that clamps). */
enum {
  SPARKY_CTRL_FLAG_CLAMPED = 1u << 20, /**< the torque was clamped (limit_bits say by what) */
  SPARKY_CTRL_FLAG_RANGE = 1u << 21    /**< push: the set point's range is empty (INFEASIBLE,
                                            or lo > hi): the torque is 0, the robot leans on
                                            the box */
};

/** The controller's constants.  Fill it with sparky_ctrl_config_init(),
 *  then change the tuning fields if wanted.  Valid: every field finite,
 *  rate_Hz > 0, T_max_Nm > 0, accel_max_mps2 > 0, contact_speed_mps > 0,
 *  contact_force_N > 0, contact_samples >= 1, mass_eff_kg > 0,
 *  |push_lean_rad| <= 1, load_filter in (0, 1], load_gain in [0, 1];
 *  sparky_ctrl_step() flags SPARKY_FLAG_PARAMS otherwise and outputs 0 N m. */
typedef struct sparky_ctrl_config {
  sparky_real rate_Hz;  /**< sample rate (Hz) */
  sparky_real K[4];     /**< K_x (N m/m), K_v (N m s/m), K_phi (N m/rad), K_phi_dot (N m s/rad) */
  sparky_real T_max_Nm; /**< the motor's limit, both wheels together */
  sparky_real accel_max_mps2;        /**< the reference velocity's ramp (default 0.5 m/s^2) */
  sparky_real contact_speed_mps;     /**< approach's largest speed (default 0.1 m/s) */
  sparky_real ff_Nm_per_mps2;        /**< u_ff per planned acceleration: K_w r1 */
  sparky_real lean_rad_per_mps2;     /**< phi_ref per planned acceleration: (m2 r2 + K_w r1) /
                                         (m2 g r2) */
  sparky_real ff_filter;             /**< first-order filter coefficient, in (0, 1], of the
                                          reference's acceleration that feeds the lean and the
                                          feed-forward (default: a 0.2 s time constant at
                                          rate_Hz): a step of it would kick the torso at once */
  sparky_real push_gain_Nm_per_mps;  /**< push: velocity feedback (default K_v's magnitude) */
  sparky_real push_x_gain_Nm_per_m;  /**< push: position feedback on the plan's distance (default
                                          K_x's magnitude) */
  sparky_real push_lean_rad;         /**< push: the plan's lean in contact (rad, default 0; the
                                          caller's plan sets it, docs/model.md 11.5) */
  sparky_real pred_phi_mps2_per_rad; /**< free robot: x'' per pitch, the plant's A[1][2] */
  sparky_real pred_T_mps2_per_Nm;    /**< free robot: x'' per torque, the plant's B[1] */
  sparky_real mass_eff_kg;           /**< force estimate per acceleration error: K_w */
  sparky_real accel_filter;          /**< first-order filter coefficient of the residual
                                          (predicted minus measured acceleration), in (0, 1]
                                          (default 0.05) */
  sparky_real contact_force_N;       /**< contact threshold of the force estimate (default 5 N)*/
  uint32_t contact_samples;          /**< samples above it for contact (default 10) */
  sparky_real load_filter;           /**< first-order filter coefficient, in (0, 1], of the load
                                          estimate (default: a 0.05 s time constant at rate_Hz;
                                          docs/model.md 11.9) */
  sparky_real load_gain;             /**< push: the weight, in [0, 1], of the load estimate's
                                          correction of the feed-forward (default 0: T_ff as
                                          the set point gives it; a caller that sets T_box_Nm
                                          sets it, 1 for the whole correction) */
} sparky_ctrl_config;

/** Fill c for the robot of m (the linearisation of docs/model.md 11.1)
 *  with the gains K (u = -K (z - z_ref)) at rate_Hz and the documented
 *  defaults.  Returns m->flags | SPARKY_FLAG_PARAMS when K or rate_Hz is
 *  invalid (not finite, rate <= 0); 0 when valid.  Constant work, for when
 *  the parameters or the gains change (not measured on the
 *  microcontroller). */
uint32_t sparky_ctrl_config_init(sparky_ctrl_config *c, const sparky_full_model *m,
                                 const sparky_real K[4], sparky_real rate_Hz);

/** The controller's memory between samples.  Fill it with sparky_ctrl_reset(). */
typedef struct sparky_ctrl_state {
  uint32_t phase;             /**< SPARKY_CTRL_* */
  sparky_real x_ref_m;        /**< the reference position (the caller may move it: where the
                                   position feedback aims, e.g. a plan's start) */
  sparky_real v_ref_mps;      /**< the reference velocity */
  sparky_real a_ref_mps2;     /**< its last change per second */
  sparky_real v_prev_mps;     /**< the previous sample's measured velocity */
  sparky_real accel_err_mps2; /**< the filtered residual: the free robot's predicted
                                   acceleration minus the measured one */
  sparky_real torque_prev_Nm; /**< the torque applied at the previous sample */
  sparky_real force_est_N;    /**< the estimated horizontal force of the box on the robot's
                                   hand, positive pushing the robot back */
  sparky_real lean_rad;       /**< the pitch reference (rad): the free robot's lean of a_ref
                                   outside push, in push filtered (ff_filter) towards
                                   push_lean_rad */
  uint32_t above, below;      /**< samples the estimate has been above the threshold / below
                                   half of it */
  uint32_t contact;           /**< 1 while contact is detected */
  sparky_real load_Nm;        /**< the load estimate (docs/model.md 11.9): r1 times the
                                   horizontal force of the box on the hand, i.e. the part of
                                   the torque the box takes; bounded by 2 T_max in magnitude */
} sparky_ctrl_state;

/** What the robot measures at a sample. */
typedef struct sparky_ctrl_meas {
  sparky_real x_m;           /**< wheel position (encoders, r1 psi) */
  sparky_real v_mps;         /**< wheel velocity (encoders, r1 psi') */
  sparky_real phi_rad;       /**< torso pitch (IMU) */
  sparky_real phi_dot_radps; /**< torso pitch rate (IMU) */
} sparky_ctrl_meas;

/** The caller's set point of a sample. */
typedef struct sparky_ctrl_setpoint {
  sparky_real v_mps;            /**< drive, approach, back away: the target velocity */
  sparky_real v_plan_mps;       /**< push: the plan's velocity */
  sparky_real T_ff_Nm;          /**< push: the feed-forward torque (sparky_inverse of the plan's
                                  acceleration at its theta and phi) */
  sparky_real T_box_Nm;         /**< push: the part of T_ff that the box takes as the plan
                                     believes it (r1 F_Lx of that inverse); the load estimate
                                     replaces it by what the robot measures (load_gain) */
  sparky_torque_interval range; /**< push and release: the range that clamps (the feasible range
                                     at the pose, widened where the caller means the hand to
                                     slide; docs/model.md 11.5, 11.9) */
} sparky_ctrl_setpoint;

/** One sample's result. */
typedef struct sparky_ctrl_output {
  sparky_real torque_Nm;    /**< the torque to apply (clamped) */
  sparky_real command_Nm;   /**< the law's torque before the clamp */
  sparky_real lo_Nm, hi_Nm; /**< the clamp's interval */
  uint32_t limit_bits;      /**< the end that clamped: SPARKY_FLAG_TORQUE away from the box,
                                  the range's lo_bits or hi_bits in push and release; 0
                                  unclamped */
  uint32_t contact;         /**< contact detected (docs/model.md 11.7) */
  sparky_real force_est_N;  /**< the force estimate */
  sparky_real load_Nm;      /**< the load estimate (sparky_ctrl_state.load_Nm) */
  uint32_t flags;           /**< SPARKY_FLAG_INPUT (a measurement or the set point not finite:
                                  the torque is 0, the state is kept), SPARKY_FLAG_PARAMS,
                                  SPARKY_CTRL_FLAG_* */
} sparky_ctrl_output;

/** Start at rest in balance at the measured position (x_ref = z->x_m),
 *  no contact.  A non-finite x_m starts at 0.  HOT. */
void sparky_ctrl_reset(sparky_ctrl_state *s, const sparky_ctrl_meas *z);

/** Change the phase.  Entering balance holds the reference where it is (the
 *  robot decelerates on the ramp to stand there); the others ramp from the
 *  current reference.  An invalid phase is ignored and returns
 *  SPARKY_FLAG_INPUT; 0 otherwise.  HOT. */
uint32_t sparky_ctrl_set_phase(sparky_ctrl_state *s, uint32_t phase);

/** One sample: advance the reference (ramped at accel_max), compute
 *  u = -K (z - z_ref) + u_ff (balance, drive, approach, release, back
 *  away) or, in push, T_ff + load_gain (load - T_box) + push_x_gain
 *  (x_ref - x) + push_gain (v_ref - v) - K_phi (phi - lean) - K_phi_dot
 *  phi' with the lean filtered (ff_filter) towards push_lean_rad
 *  (docs/model.md 11.5, 11.9), clamp it, update the contact and the load
 *  estimates with the torque applied.  The load estimate (docs/model.md
 *  11.9): in push, where the hand holds the pitch, the x row alone,
 *  load = r1 F_hand = T_prev - ff_Nm_per_mps2 x''_meas, filtered
 *  (load_filter); outside push it is the contact estimate times r1; it
 *  converges to a constant load with the filter's time constant (plus the
 *  sample the torque takes to act), is bounded by 2 T_max and keeps its
 *  value on a bad sample.  Entering push restarts the reference velocity
 *  from the last measured one.  Returns out->flags.  HOT. */
uint32_t sparky_ctrl_step(const sparky_ctrl_config *c, sparky_ctrl_state *s,
                          const sparky_ctrl_meas *z, const sparky_ctrl_setpoint *sp,
                          sparky_ctrl_output *out);

/* ---- the push supervisor (docs/model.md 11.9) ------------------------------
 * The push scenario's phases around sparky_ctrl_step(): approach at the
 * plan's speed until the contact estimate detects the box; lean onto it
 * at rest (the torque pressed from below at lean_in_fraction of the
 * cone's lower edge at rest) until the pitch reaches the plan's band or
 * lean_in_max_s passes; push along the plan (a trapezoid in velocity) with
 * its clock governed so that the plan's acceleration stays within what the
 * limiter's range allows, the limiter's box corrected by the load
 * estimate; release once the plan's clock has run out or the pitch leaves
 * the plan's lean by abort_rad (the box tipping, the hand sliding); back
 * away back_m once the contact is no longer detected (or after
 * release_max_s); then balance.  Everything it uses is what the robot
 * measures (sparky_ctrl_meas) and what it believes of the box (a
 * sparky_params, the plan's model: sparky_inverse, sparky_forward,
 * sparky_torque_range, sparky_envelope in SPARKY_MODE_PUSH).  Times are
 * counted in samples of c->rate_Hz from the reset, t = samples / rate_Hz
 * in sparky_real: in float its resolution is coarser than a 1 kHz sample
 * from 8192 s after the reset on (the stages' durations are then judged
 * within that resolution); reset the supervisor for each scenario. */

/** The plan.  Fill it with sparky_ctrl_push_plan_init(); after changing a
 *  field call sparky_ctrl_push_plan_lean() (the lean band depends on the
 *  box, accel_mps2, arm_rad and the lean grid).  Valid: every field finite;
 *  distance_m > release_m >= 0; peak_mps, accel_mps2, approach_mps,
 *  back_m, back_mps, back_accel_mps2, lean_in_max_s, release_max_s,
 *  gov_rate_per_s > 0; lean_bias, lean_in_fraction, lean_reached in [0, 1]; mass_spread in
 *  [0, 1); est_min_mps >= 0; abort_rad > 0; release_fraction >= 1;
 *  gov_fraction and gov_min in (0, 1]; 0 <= lean_lo_rad <= lean_hi_rad <=
 *  1.  sparky_ctrl_push_step() flags SPARKY_FLAG_PARAMS otherwise and
 *  outputs 0 N m. */
/*  The plan's velocity: up at accel_mps2 for tr = peak_mps / accel_mps2,
 *  at peak_mps for tc = (distance_m - release_m) / peak_mps - tr, down at
 *  accel_mps2 for tr; its clock ends at tr + (distance_m - release_m) /
 *  peak_mps.  A plan too short for its peak (tc < 0, as the defaults':
 *  0.98 m at 0.5 m/s and 0.25 m/s^2) turns down at tr + tc, so that the
 *  velocity steps down by accel_mps2 |tc| at tr (the governor's rate
 *  smooths nothing of it: the reference's ramp does). */
typedef struct sparky_ctrl_push_plan {
  sparky_real distance_m;       /**< the box's distance (default 1.0 m) */
  sparky_real release_m;        /**< the plan stops this short: the release pushes the box a
                                     little further taking the weight back (default 0.02 m) */
  sparky_real peak_mps;         /**< the plan's peak velocity (default 0.5 m/s) */
  sparky_real accel_mps2;       /**< its ramps (default 0.25 m/s^2) */
  sparky_real approach_mps;     /**< the approach's speed (default 0.1 m/s; the controller's
                                     contact_speed_mps bounds it) */
  sparky_real back_m;           /**< backing away after the release (default 0.2 m) */
  sparky_real back_mps;         /**< at this speed (default 0.1 m/s) */
  sparky_real back_accel_mps2;  /**< and this ramp (default 0.05 m/s^2) */
  sparky_real arm_rad;          /**< the arm's theta - phi, held by its joints (rad) */
  sparky_real lean_bias;        /**< the plan's lean this far across the cone's band (0.1) */
  sparky_real lean_in_max_s;    /**< the lean-in's longest (default 3 s) */
  sparky_real lean_in_fraction; /**< the lean-in's torque at least this fraction of the
                                     cone's lower edge at rest (default 0.9) */
  sparky_real lean_reached;     /**< the lean-in ends this far from the band's lower end to
                                     the lean (default 0.25) */
  sparky_real mass_spread;      /**< the load estimate scales the believed box's mass by at
                                     most this fraction either way (default 0.5) */
  sparky_real est_min_mps;      /**< below this speed the estimate only raises the mass: the
                                     box held by static friction (default 0.05 m/s) */
  sparky_real abort_rad;        /**< the pitch this far from the plan's lean aborts the push
                                     (default 0.05 rad) */
  sparky_real release_max_s;    /**< the release's longest (default 2 s) */
  sparky_real release_fraction; /**< in the release the torque may pass the cone's upper
                                     edge by this factor: the hand slides up (default 1.5) */
  sparky_real gov_fraction;     /**< the governor keeps the plan's acceleration within this
                                     fraction of the envelope's (default 0.9) */
  sparky_real gov_rate_per_s;   /**< its clock's rate falls at most this per second (2) */
  sparky_real gov_min;          /**< and never below this (default 0.05) */
  sparky_real lean_lo_rad;      /**< the first band of pitches (grid of 0.002 rad in 0 .. 0.8)
                                     at which the hand stays in its cone through the plan's
                                     accelerations; with none, the largest margin's pitch */
  sparky_real lean_hi_rad;      /**< its upper end */
  uint32_t lean_ok;             /**< 1 when a pitch holds the cone through the plan */
} sparky_ctrl_push_plan;

/** Fill pl with the defaults above for the arm's arm_rad, and its lean
 *  band for the box p believes (sparky_ctrl_push_plan_lean()).  Returns
 *  as sparky_ctrl_push_plan_lean().  Constant work, for when the plan or
 *  the belief changes (a search over 401 pitches: not measured on the
 *  microcontroller, not for a tick). */
uint32_t sparky_ctrl_push_plan_init(sparky_ctrl_push_plan *pl, const sparky_params *p,
                                    sparky_real arm_rad);

/** The lean band of pl (lean_lo_rad, lean_hi_rad, lean_ok) for the box p
 *  believes, from pl's accel_mps2 and arm_rad.  Returns SPARKY_FLAG_PARAMS
 *  when p or the plan is invalid (the band is then 0 .. 0, lean_ok 0), else
 *  0.  Constant work, as sparky_ctrl_push_plan_init(). */
uint32_t sparky_ctrl_push_plan_lean(sparky_ctrl_push_plan *pl, const sparky_params *p);

/** The supervisor's memory.  Times are from the reset (s; 0 = not yet:
 *  the reset is at t = 0 and every stage comes later).  Fill it with
 *  sparky_ctrl_push_reset(). */
typedef struct sparky_ctrl_push_state {
  uint32_t samples;            /**< samples since the reset (saturates at 2^32 - 1) */
  sparky_real accel_max_mps2;  /**< the controller's ramp away from the box (saved) */
  sparky_real t_push_s;        /**< contact detected: the push (lean-in) began */
  sparky_real phi_contact_rad; /**< the pitch there */
  sparky_real t_plan_s;        /**< the plan began (the lean-in over) */
  sparky_real t_release_s;     /**< the release began */
  sparky_real t_back_s;        /**< backing away began */
  sparky_real t_balance_s;     /**< balance began */
  sparky_real phi_plan_rad;    /**< the plan's lean (the controller's push_lean_rad) */
  sparky_real x_plan0_m;       /**< where the plan began */
  sparky_real x_back_m;        /**< where backing away began */
  sparky_real plan_end_err_m;  /**< the plan's distance minus the robot's at the release */
  sparky_real tau_s;           /**< the plan's clock */
  sparky_real rate;            /**< its rate, in [gov_min, 1] */
  sparky_real rate_min;        /**< its least so far (1 before the plan) */
  sparky_real v_plan_mps;      /**< the governed plan's velocity */
  sparky_real a_plan_mps2;     /**< and acceleration */
  sparky_real v_prev_mps;      /**< the previous sample's measured velocity */
  sparky_real a_filt_mps2;     /**< the measured acceleration, filtered as the load estimate */
  sparky_real rho;             /**< the box's resistance over the believed one, in
                                    [1 - mass_spread, 1 + mass_spread] (1 until estimated) */
  uint32_t est_on;             /**< the load estimate feeds the limiter's box */
  uint32_t back_given;         /**< backing away began (x_back_m set) */
  uint32_t aborted;            /**< the push was released before the plan's end (abort_rad) */
  uint32_t release_timeout;    /**< the release ended by release_max_s, still in contact */
} sparky_ctrl_push_state;

/** Start the scenario: sparky_ctrl_reset() of cs at the measured z, the
 *  phase approach, ps cleared with the controller's ramp c->accel_max_mps2
 *  saved (restored when balance begins).  HOT. */
void sparky_ctrl_push_reset(const sparky_ctrl_config *c, sparky_ctrl_state *cs,
                            sparky_ctrl_push_state *ps, const sparky_ctrl_meas *z);

/** One sample of the scenario: the phase changes (sparky_ctrl_set_phase)
 *  from z, the contact cs detected and the plan's clock; the reference
 *  governor; the set point into *sp (approach_mps, back_mps; in push the
 *  governed plan's velocity, its feed-forward sparky_inverse at the plan's
 *  lean and the hand's part of it, the feasible range at the measured pose
 *  of the believed box p or, once estimated, of that box with its mass
 *  scaled by rho, pressed from below in the lean-in; in release that range
 *  widened above by release_fraction and down to -T_max); then
 *  sparky_ctrl_step() into *out and the load estimate's update.  It sets
 *  c's push_lean_rad (the plan's lean), load_gain (0 in the lean-in, 1 in
 *  the plan) and accel_max_mps2 (back_accel_mps2 backing away) and
 *  cs->x_ref_m at the plan's start.  A measurement not finite: as
 *  sparky_ctrl_step() (SPARKY_FLAG_INPUT, 0 N m, every memory kept); pl or
 *  p invalid: SPARKY_FLAG_PARAMS, 0 N m, every memory kept.  *sp is
 *  always finite.  Returns out->flags.  HOT. */
uint32_t sparky_ctrl_push_step(const sparky_ctrl_push_plan *pl, const sparky_params *p,
                               sparky_ctrl_config *c, sparky_ctrl_state *cs,
                               sparky_ctrl_push_state *ps, const sparky_ctrl_meas *z,
                               sparky_ctrl_setpoint *sp, sparky_ctrl_output *out);

#ifdef __cplusplus
}
#endif

#endif /* SPARKY_CTRL_H */
