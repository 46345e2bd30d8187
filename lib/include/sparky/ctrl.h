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

#ifdef __cplusplus
}
#endif

#endif /* SPARKY_CTRL_H */
