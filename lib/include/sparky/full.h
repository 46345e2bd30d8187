/*
 * full.h - the full planar dynamics of robot and box: reference manual.
 *
 * sparky.h solves the source's snapshot (constant acceleration, no angular
 * motion, massless wheels, every contact holding).  This header evaluates
 * the full planar model of docs/model.md section 10, one contact mode at a
 * time: given the mode, the state of every body, the motor torque and the
 * arm's angle, the accelerations of every body, every contact force, the
 * relative motions at the contacts and the margins of the mode's
 * conditions.  The hybrid logic (events, choosing the next mode, impacts
 * through sparky_full_impulse()) belongs to the caller, e.g. `sparky-dyn
 * simulate --model full`.
 *
 * CONVENTIONS are sparky.h's (x forward, y up, SI units, angles from the
 * vertical, positive leaning forward), and:
 *   - the wheels (both together) keep the axle N at height r1 over the
 *     floor (a hop is not modelled: F_Wy >= 0 is a margin); psi is their
 *     angle, positive rolling forward (rolling: v = r1 psi');
 *   - the torso with the rigid arm is one body hinged at N: pitch phi, the
 *     hand L at l2 along theta = phi + arm_rad (sparky_full_input);
 *   - the box: centre G = (xb, yb), tilt beta (positive tipping forward),
 *     uniform, so its inertia about G is M (e_x^2 + e_y^2) / 12.  At
 *     beta = 0 its rear face is x = xb - e_x/2, its bottom y = yb - e_y/2.
 *   - the hand touches the box's rear face (the side push of
 *     SPARKY_MODE_PUSH; the corner holds of the lift modes are not part of
 *     this model).
 * Only eq6_inertia = +1 (Newton-Euler) is the full model's physics; the
 * parameter is not used here.
 *
 * SCALAR TYPE and FIXED COST as in sparky.h: the functions marked HOT here
 * execute the same instructions for every input (bad inputs are flagged and
 * replaced, outputs are always finite); no heap, no stdio, reentrant.  The
 * float build names them sparky_f32_full_*.
 *
 * COST ON THE MICROCONTROLLER as in sparky.h: docs/mcu-costs.md gives the
 * instructions and stack per call of each function marked HOT or Fixed cost
 * here, as measured on the STM32F405.
 */
#ifndef SPARKY_FULL_H
#define SPARKY_FULL_H

#include "sparky/sparky.h"

#ifdef __cplusplus
extern "C" {
#endif

#if defined(SPARKY_SINGLE)
#define sparky_body_params_default sparky_f32_body_params_default
#define sparky_body_params_check sparky_f32_body_params_check
#define sparky_full_model_init sparky_f32_full_model_init
#define sparky_full_evaluate sparky_f32_full_evaluate
#define sparky_full_impulse sparky_f32_full_impulse
#define sparky_full_energy sparky_f32_full_energy
#endif

/* ------------------------------------------------------------------------ */
/* Body parameters (beyond sparky_params)                                   */
/* ------------------------------------------------------------------------ */

/** The inertias and the impact law the snapshot does not need.  Keys in
 *  parameter files: J_w, I2, restitution.  Valid (sparky_body_params_check):
 *  each finite with |value| <= SPARKY_VALUE_MAX; J_w >= 0, I2 >= 0 (zero
 *  allowed: a wheel of no inertia rolls, but cannot slip, see
 *  sparky_full_evaluate); 0 <= restitution <= 1. */
typedef struct sparky_body_params {
  sparky_real J_w_kgm2;    /**< inertia of EACH wheel about its axle (default: solid disc,
                                m1 r1^2 / 2) */
  sparky_real I2_kgm2;     /**< inertia of the torso with the arm about its centre of mass
                                (default: a uniform rod from the axle, m2 r2^2 / 3) */
  sparky_real restitution; /**< coefficient of restitution of the normal rows at an impact
                                (default 0: plastic, the contact stays closed) */
} sparky_body_params;

/** The documented defaults for the robot of p (solid-disc wheels, a rod
 *  torso, plastic impacts).  p is not checked: invalid masses or lengths
 *  give invalid inertias, which sparky_body_params_check() reports. */
void sparky_body_params_default(const sparky_params *p, sparky_body_params *b);

/** Bit set of the problems of b, as sparky_params_check() with the codes of
 *  sparky_error: (1u << SPARKY_ERR_NOT_FINITE) for a NaN or infinite field,
 *  SPARKY_ERR_RANGE for |field| > SPARKY_VALUE_MAX (NaN included),
 *  SPARKY_ERR_MASS for a negative inertia, SPARKY_ERR_OPTION for a
 *  restitution outside [0, 1]; 0 when valid.  HOT. */
uint32_t sparky_body_params_check(const sparky_body_params *b);

/* ------------------------------------------------------------------------ */
/* Model, state, mode                                                       */
/* ------------------------------------------------------------------------ */

/** Parameters checked once, with the products the evaluation needs.  Fill it
 *  only with sparky_full_model_init().  Invariant: base.p and b are valid;
 *  when the caller's were not, harmless valid sets are used and flags holds
 *  SPARKY_FLAG_PARAMS, which every result then carries. */
typedef struct sparky_full_model {
  sparky_model base;         /**< the snapshot's model of the same parameters (its p is used) */
  sparky_body_params b;      /**< the body parameters used */
  uint32_t flags;            /**< 0, or SPARKY_FLAG_PARAMS */
  uint32_t body_check_bits;  /**< sparky_body_params_check() of the caller's b */
  sparky_real Ib_kgm2;       /**< M (e_x^2 + e_y^2) / 12 */
  sparky_real m2r2_kgm;      /**< m2 r2 */
  sparky_real Iphi_kgm2;     /**< I2 + m2 r2^2: the torso's inertia about the axle */
  sparky_real wheel_mass_kg; /**< 2 J_w / r1^2: the wheels' inertia as translating mass */
  sparky_real Kg_N;          /**< (2 m1 + m2) g: the robot's weight */
  sparky_real scale_N;       /**< (M + 2 m1 + m2) g: the force scale of the rounding tolerances */
} sparky_full_model;

/** Check p and b and fill m.  Returns sparky_params_check(p) |
 *  sparky_body_params_check(b): 0 when both are valid.  Fixed cost; call it
 *  when the parameters change. */
uint32_t sparky_full_model_init(sparky_full_model *m, const sparky_params *p,
                                const sparky_body_params *b);

/** Positions and velocities of every body.  Valid: each field finite, the
 *  angles (phi, beta, psi) within SPARKY_TRIG_MAX_RAD, the others within
 *  SPARKY_VALUE_MAX in magnitude.  The evaluation does not require the
 *  positions to satisfy the mode's contacts (it reports the gaps); an
 *  integrator keeps them consistent. */
typedef struct sparky_full_state {
  sparky_real x_m;      /**< axle position */
  sparky_real phi_rad;  /**< torso pitch */
  sparky_real xb_m;     /**< box centre, x */
  sparky_real yb_m;     /**< box centre, y (e_y/2 when flat on the floor) */
  sparky_real beta_rad; /**< box tilt, positive tipping forward */
  sparky_real psi_rad;  /**< wheel angle, positive rolling forward */
  sparky_real v_mps;    /**< x' */
  sparky_real phi_dot_radps;
  sparky_real vbx_mps, vby_mps; /**< box centre velocity */
  sparky_real beta_dot_radps;
  sparky_real psi_dot_radps;
} sparky_full_state;

/** Inputs: the motor torque (both wheels, T > 0 drives forward: +T on the
 *  wheels, -T on the torso) and the arm's angle theta - phi, held by its
 *  joints.  Valid: finite, |torque| <= SPARKY_VALUE_MAX, |arm| <=
 *  SPARKY_TRIG_MAX_RAD. */
typedef struct sparky_full_input {
  sparky_real torque_Nm;
  sparky_real arm_rad; /**< theta - phi */
} sparky_full_input;

/** Hand-box contact modes. */
enum {
  SPARKY_HAND_SLIDE_DOWN = -1, /**< in contact, the hand slides down the face */
  SPARKY_HAND_STICK = 0,       /**< in contact, sticking */
  SPARKY_HAND_SLIDE_UP = 1,    /**< in contact, the hand slides up the face */
  SPARKY_HAND_SEPARATED = 2    /**< no contact (a gap) */
};
/** Box-floor support. */
enum {
  SPARKY_SUPPORT_TIP_BACK = -1, /**< on its rear bottom edge, tipping backward */
  SPARKY_SUPPORT_FLAT = 0,      /**< flat on the floor */
  SPARKY_SUPPORT_TIP_FRONT = 1  /**< on its front bottom edge, tipping forward */
};

/** The mode of every contact.  wheel: 0 rolling, +1 / -1 slipping with the
 *  contact point moving forward / backward (its velocity v - r1 psi');
 *  hand: SPARKY_HAND_*; support: SPARKY_SUPPORT_*; floor: 0 the box's
 *  support point sticks, +1 / -1 it slides forward / backward.  Any other
 *  value is invalid (SPARKY_FLAG_INPUT; the source's mode is used). */
typedef struct sparky_full_mode {
  int32_t wheel, hand, support, floor;
} sparky_full_mode;

/** Flags of the full model beyond sparky.h's (bits above those). */
enum {
  SPARKY_FULL_FLAG_WHEEL_LIFT = 1u << 14, /**< F_Wy < 0: the floor would have to pull the wheels */
  SPARKY_FULL_FLAG_SLIDE_DIR =
      1u << 15,                    /**< a sliding contact moves against its mode's direction */
  SPARKY_FULL_FLAG_GAP = 1u << 16, /**< separated hand: the gap is negative (penetration) */
  SPARKY_FULL_FLAG_TILT = 1u << 17 /**< tipping box: its tilt has the other sign (it landed) */
};

/** Margins of the mode's conditions (docs/model.md 10.5), >= 0 satisfied.
 *  Those that do not apply to the mode are 0 and their bit in
 *  sparky_full_result.applies is clear; each applying margin's flag is set
 *  when it is below minus a rounding tolerance (64 eps of scale_N for
 *  forces, of scale_N * (e_x + e_y) for moments, of 1 m/s or 1 m for the
 *  motion margins). */
typedef struct sparky_full_margins {
  sparky_real wheel_load_N;  /**< F_Wy (all modes; WHEEL_LIFT) */
  sparky_real wheel_slip_N;  /**< rolling: mu_w F_Wy - |F_Wx| (SLIP) */
  sparky_real wheel_dir_mps; /**< slipping: s_w (v - r1 psi') (SLIDE_DIR) */
  sparky_real contact_N;     /**< hand in contact: lambda_n (CONTACT) */
  sparky_real cone_N;        /**< hand sticking: mu_L lambda_n - |lambda_t| (CONTACT_DIR) */
  sparky_real hand_dir_mps;  /**< hand sliding: s_L h' (SLIDE_DIR) */
  sparky_real gap_m;         /**< hand separated: the gap (GAP) */
  sparky_real floor_N;       /**< F_Oy (all modes; FLOOR) */
  sparky_real tip_front_Nm;  /**< flat: (e_x/2 - x_p) F_Oy (TIP_FRONT) */
  sparky_real tip_back_Nm;   /**< flat: (e_x/2 + x_p) F_Oy (TIP_BACK) */
  sparky_real tilt_rad;      /**< tipping: s_tip beta (TILT) */
  sparky_real stick_N;       /**< box support sticking: mu3 F_Oy - |F_Ox| (STICK) */
  sparky_real floor_dir_mps; /**< box support sliding: s_3 v_P (SLIDE_DIR) */
  sparky_real wellposed;     /**< det(J W B) / det(J W J^T) - SPARKY_WELLPOSED_MIN: the factor by
                              which sliding friction scales the contacts' effective inverse
                              mass (docs/model.md 10.4; in the source's mode the snapshot's
                              D / (l2 sin(theta) Mt)); ILL_POSED below 0; 1 - MIN without
                              sliding friction */
} sparky_full_margins;

/** Bits of sparky_full_result.applies, one per margin, in the struct's order. */
enum {
  SPARKY_FULL_M_WHEEL_LOAD = 1u << 0,
  SPARKY_FULL_M_WHEEL_SLIP = 1u << 1,
  SPARKY_FULL_M_WHEEL_DIR = 1u << 2,
  SPARKY_FULL_M_CONTACT = 1u << 3,
  SPARKY_FULL_M_CONE = 1u << 4,
  SPARKY_FULL_M_HAND_DIR = 1u << 5,
  SPARKY_FULL_M_GAP = 1u << 6,
  SPARKY_FULL_M_FLOOR = 1u << 7,
  SPARKY_FULL_M_TIP_FRONT = 1u << 8,
  SPARKY_FULL_M_TIP_BACK = 1u << 9,
  SPARKY_FULL_M_TILT = 1u << 10,
  SPARKY_FULL_M_STICK = 1u << 11,
  SPARKY_FULL_M_FLOOR_DIR = 1u << 12
};

/** Number of contact rows: hand normal, hand tangential, floor normal,
 *  floor tangential, floor rotation (flat). */
#define SPARKY_FULL_ROWS 5
/** Number of generalised coordinates q = (x, phi, xb, yb, beta). */
#define SPARKY_FULL_DOF 5

/** One evaluation.  Forces in sparky.h's names and signs (F_L robot on box,
 *  F_O floor on box, F_W floor on both wheels, N_x and N_y as Eqs. 1 and
 *  2), so that in the source's mode they compare with sparky_state. */
typedef struct sparky_full_result {
  /* accelerations (impulse: velocity changes, in the same fields' units times s) */
  sparky_real x_dd_mps2, phi_dd_radps2, xb_dd_mps2, yb_dd_mps2, beta_dd_radps2, psi_dd_radps2;
  sparky_real N_x_N, N_y_N;
  sparky_real F_Wx_N, F_Wy_N;
  sparky_real F_Lx_N, F_Ly_N;
  sparky_real F_Ox_N, F_Oy_N;
  sparky_real lambda_n_N, lambda_t_N; /**< hand force on the box along the face's normal f
                                           (pressing) and along the face (up) */
  sparky_real tau_O_Nm; /**< flat: moment of the floor's pressure about the bottom's centre
                             (clockwise positive); 0 when tipping */
  sparky_real x_p_m;    /**< centre of pressure from G along the bottom (-tau_O / F_Oy when
                             flat, 0 if |F_Oy| <= 1e-30 N; +-e_x/2 when tipping) */
  /* relative motion at the contacts */
  sparky_real gap_m, gap_dot_mps, gap_dd_mps2;    /**< hand to face (>= 0 apart) */
  sparky_real h_m, h_dot_mps, h_dd_mps2;          /**< hand along the face, from G's level */
  sparky_real wheel_slip_mps, wheel_slip_dd_mps2; /**< v - r1 psi' and its derivative */
  sparky_real floor_slip_mps, floor_slip_dd_mps2; /**< the box's support point, x */
  sparky_real support_height_m;                   /**< height of the support point over the floor */
  sparky_full_margins margins;
  uint32_t applies; /**< SPARKY_FULL_M_* of the margins that apply to the mode */
  uint32_t flags;   /**< SPARKY_FLAG_* and SPARKY_FULL_FLAG_* */
  /** The solve's rows: row k of J (over q) and its velocity term c_k, so that
   *  the row's relative acceleration is J_k q'' + c_k; and the system
   *  (J W B | right-hand side) of docs/model.md 10.4 (identity rows for
   *  inactive contacts) after its elimination: upper triangular, the
   *  pivots on the diagonal.  Kept for callers (an estimator's
   *  sensitivities); they also keep the evaluation's stack small. */
  sparky_real J[SPARKY_FULL_ROWS][SPARKY_FULL_DOF];
  sparky_real c[SPARKY_FULL_ROWS];
  sparky_real A[SPARKY_FULL_ROWS][SPARKY_FULL_ROWS + 1];
  /** The same for the frictionless reference J W J^T (right-hand side 0),
   *  eliminated: the denominator of margins.wellposed. */
  sparky_real A0[SPARKY_FULL_ROWS][SPARKY_FULL_ROWS + 1];
} sparky_full_result;

/** Evaluate one mode: accelerations, forces, relative motion, margins and
 *  flags.  Invalid state or input fields (see their types) or mode values
 *  set SPARKY_FLAG_INPUT, and the evaluation runs on the source's pose at
 *  rest in the source's mode instead; a slipping wheel mode with J_w
 *  below SPARKY_VALUE_MIN has no finite wheel acceleration:
 *  SPARKY_FLAG_ILL_POSED, and psi'' is computed as if J_w were
 *  SPARKY_VALUE_MIN.  ILL_POSED also when margins.wellposed is negative
 *  (the Painleve case: sliding friction cancels the contacts' inertia),
 *  when the solve in its fixed order meets a pivot below 1e-9 (double)
 *  or 1e-3 (float) of its row's scale J_k diag(M)^-1 J_k^T (nearly
 *  dependent rows, a singular geometry, or a step whose rounding would
 *  exceed the build's accuracy: so the float build flags some cases near
 *  the Painleve boundary that the double build solves), or when the robot's mass matrix is singular
 *  (a slipping wheel's friction coupling); the numbers then stay finite and
 *  carry no meaning.
 *  An output that overflows zeroes every output and sets
 *  SPARKY_FLAG_NUMERIC.  Returns out->flags.  HOT. */
uint32_t sparky_full_evaluate(const sparky_full_model *m, const sparky_full_state *s,
                              const sparky_full_mode *mode, const sparky_full_input *in,
                              sparky_full_result *out);

/** Impact: the velocities after a plastic (restitution 0) or partly elastic
 *  impact into the mode `mode` (the mode after the impact, whose rows must
 *  hold), docs/model.md 10.6: the impulse form of the same system, with
 *  the normal rows' target velocity -restitution times their velocity
 *  before (the floor's rotation row counts as normal), the tangential rows
 *  sticking or sliding as in the mode.  *after is s with the new velocities
 *  (psi' rolling with v when the wheels roll); out holds the impulses in
 *  the force fields (N*s; lambda_n and F_Oy >= 0 for a real impact) and the
 *  velocity changes in the acceleration fields; its margins and applies are
 *  those of the impulses (contact_N, cone_N, floor_N, stick_N, tip_*),
 *  the motion margins are 0.  Flags as sparky_full_evaluate().  Returns
 *  out->flags.  HOT. */
uint32_t sparky_full_impulse(const sparky_full_model *m, const sparky_full_state *s,
                             const sparky_full_mode *mode, const sparky_full_input *in,
                             sparky_full_state *after, sparky_full_result *out);

/** Total mechanical energy of the state (J): kinetic energy of wheels
 *  (translation and rotation), torso and box, and potential energy with the
 *  floor at y = 0.  For energy checks.  Fixed cost, but a bare formula: no
 *  flags, NaN in gives NaN out. */
sparky_real sparky_full_energy(const sparky_full_model *m, const sparky_full_state *s);

#ifdef __cplusplus
}
#endif

#endif /* SPARKY_FULL_H */
