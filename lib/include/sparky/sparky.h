/*
 * sparky.h - the Sparky dynamics library: reference manual.
 *
 * Sparky is a two-wheeled, dynamically balancing mobile manipulator that
 * pushes and pulls a box across a floor with Coulomb friction.  This library
 * solves the planar Newton-Euler balances of the wheels, the torso link and
 * the object (Dantam, Kolhe, Stilman, "Equations of Motion for Dynamically
 * Stable Mobile Manipulators", 2010, Eqs. 1-16; see docs/model.md for the
 * derivation in this library's names and the errata of the source).
 *
 * CONVENTIONS
 *   x points in the direction of forward travel, y points up, moments are
 *   counter-clockwise positive.  All quantities are SI: kg, m, s, N, N*m, rad.
 *   theta (link angle at the contact) and phi (torso lean) are measured from
 *   the vertical, positive leaning forward: the contact point L lies
 *   l2*sin(theta) ahead of and l2*cos(theta) above the axle N; the torso's
 *   centre of mass lies r2*sin(phi) ahead of and r2*cos(phi) above N.
 *   F_Lx, F_Ly: force of the robot on the object at L (the link feels the
 *   opposite).  F_Ox, F_Oy: floor on object.  F_Wx, F_Wy: floor on the wheels
 *   (both wheels together).  N_x, N_y: link on the wheels at the axle.
 *   T: motor torque; T > 0 drives forward.
 *
 * SCALAR TYPE
 *   sparky_real is double unless SPARKY_SINGLE is defined, then float.  The
 *   two builds are separate libraries (libsparky, libsparky_f32) whose
 *   symbols differ (sparky_* and sparky_f32_*), so a program compiled for one
 *   cannot link against the other by mistake.  Define SPARKY_SINGLE before
 *   including this header (or with -DSPARKY_SINGLE) to use the float build.
 *   The thresholds below are the same numbers in both builds, compared in
 *   the build's precision (1e-3 is rounded to float in the float build).
 *   Where the builds differ in behaviour, beyond rounding: the accuracy of
 *   sin/cos (sparky_precision()); the agreement of sparky_model_forward()
 *   with sparky_forward(); and SPARKY_FLAG_NUMERIC, which in double never
 *   arises from valid parameters and inputs, while in float it can inside
 *   the valid ranges (e.g. mu3 and r2 near 1e5 on a short lever arm).
 *
 * FIXED COST
 *   Every function marked HOT executes the same instruction sequence for every
 *   input, including NaN, infinite, singular and out-of-range ones: there are
 *   no data-dependent branches or loops, and no libm calls.  Bad inputs are
 *   reported through flag bits, and the numeric outputs are then finite
 *   (never NaN, never infinite) but carry no physical meaning.
 *
 * NO HEAP, NO STDIO, NO GLOBAL MUTABLE STATE.  All functions are reentrant.
 * Pointer arguments must be valid (non-NULL, properly aligned); this is a
 * precondition, not checked in HOT functions.
 *
 * COST ON THE MICROCONTROLLER
 *   docs/mcu-costs.md in the source tree gives the instructions and stack
 *   per call of each HOT function on the STM32F405, as measured.
 */
#ifndef SPARKY_SPARKY_H
#define SPARKY_SPARKY_H

#include <stddef.h>
#include <stdint.h>

#ifdef __cplusplus
extern "C" {
#endif

#define SPARKY_VERSION_MAJOR 1
#define SPARKY_VERSION_MINOR 0
#define SPARKY_VERSION_PATCH 0
#define SPARKY_VERSION_STRING "1.0.0"

/* ------------------------------------------------------------------------ */
/* Scalar type and symbol names                                             */
/* ------------------------------------------------------------------------ */
#if defined(SPARKY_SINGLE)
typedef float sparky_real;
#define SPARKY_REAL_IS_FLOAT 1
#define sparky_sin sparky_f32_sin
#define sparky_cos sparky_f32_cos
#define sparky_sincos sparky_f32_sincos
#define sparky_params_check sparky_f32_params_check
#define sparky_params_validate sparky_f32_params_validate
#define sparky_params_first_error sparky_f32_params_first_error
#define sparky_linearize sparky_f32_linearize
#define sparky_forward sparky_f32_forward
#define sparky_inverse sparky_f32_inverse
#define sparky_residuals sparky_f32_residuals
#define sparky_torque_range sparky_f32_torque_range
#define sparky_envelope sparky_f32_envelope
#define sparky_corner_tip_lift sparky_f32_corner_tip_lift
#define sparky_push_pull sparky_f32_push_pull
#define sparky_error_name sparky_f32_error_name
#define sparky_flag_name sparky_f32_flag_name
#define sparky_mode_name sparky_f32_mode_name
#define sparky_precision sparky_f32_precision
#define sparky_model_init sparky_f32_model_init
#define sparky_model_forward sparky_f32_model_forward
#define sparky_model_linearize sparky_f32_model_linearize
#define sparky_linear_evaluate sparky_f32_linear_evaluate
#define sparky_linear_evaluate_n sparky_f32_linear_evaluate_n
#define sparky_linear_torque_range sparky_f32_linear_torque_range
#define sparky_linear_inverse sparky_f32_linear_inverse
#define sparky_linear_envelope sparky_f32_linear_envelope
#else
typedef double sparky_real;
#define SPARKY_REAL_IS_FLOAT 0
#endif

/* ------------------------------------------------------------------------ */
/* Thresholds (documented constants; the same in both builds)               */
/* ------------------------------------------------------------------------ */

/** Domain of sparky_sin/sparky_cos: |x| <= SPARKY_TRIG_MAX_RAD.  Outside it
 *  (and for NaN) they compute sin(0) and cos(0); the dynamics functions
 *  instead raise SPARKY_FLAG_INPUT for such an angle and use the harmless
 *  values of INPUT CHECKING below. */
#define SPARKY_TRIG_MAX_RAD 4096.0

/** Geometry is singular when sin(theta) < SPARKY_SIN_THETA_MIN: Eq. 12
 *  divides by l2*sin(theta), and the contact point must lie ahead of the
 *  axle.  The valid range of theta is therefore about (0.001, pi - 0.001)
 *  (mod 2 pi). */
#define SPARKY_SIN_THETA_MIN 1e-3

/** Well-posedness threshold: the coefficient of a in the solved balance,
 *  normalised by the total mass, must be at least this (see
 *  sparky_margins.wellposed). */
#define SPARKY_WELLPOSED_MIN 1e-3

/** Largest magnitude accepted for any parameter or input (keeps the single
 *  precision build far from overflow). */
#define SPARKY_VALUE_MAX 1e6

/** Smallest value accepted for the parameters that must be positive (masses,
 *  lengths, g, T_max): keeps every reciprocal below 1e3 and both builds away
 *  from subnormal numbers.  Smaller values give SPARKY_ERR_RANGE. */
#define SPARKY_VALUE_MIN 1e-3

/* ------------------------------------------------------------------------ */
/* Parameters                                                               */
/* ------------------------------------------------------------------------ */

/** Physical parameters of robot, object and contacts.  Keys in parameter
 *  files (data/sparky.params) are the names before the unit suffix:
 *  m1, m2, M, r1, r2, l2, mu3, g, e_x, e_y, l_L, mu_w, mu_L, T_max,
 *  eq6_inertia.  Valid ranges, checked by sparky_params_check() and
 *  sparky_params_validate(): every field finite with |value| <=
 *  SPARKY_VALUE_MAX; the ten marked "> 0" also >= SPARKY_VALUE_MIN; the
 *  three friction coefficients >= 0 (-0 included, no minimum);
 *  |l_L| <= e_y/2; eq6_inertia exactly -1 or +1. */
typedef struct sparky_params {
  sparky_real m1_kg;    /**< mass of EACH of the two wheels, > 0 */
  sparky_real m2_kg;    /**< mass of the torso link, > 0 */
  sparky_real M_kg;     /**< mass of the object (box), > 0 */
  sparky_real r1_m;     /**< wheel radius, > 0 */
  sparky_real r2_m;     /**< axle N to the torso's centre of mass, > 0 */
  sparky_real l2_m;     /**< axle N to the contact point L, > 0 */
  sparky_real mu3;      /**< object-floor Coulomb coefficient (kinetic and static), >= 0 */
  sparky_real g_mps2;   /**< gravitational acceleration, > 0 */
  sparky_real e_x_m;    /**< object width along x, > 0 */
  sparky_real e_y_m;    /**< object height along y, > 0 */
  sparky_real l_L_m;    /**< height of L above the object's centre G for the
                             side-face push (SPARKY_MODE_PUSH); |l_L| <= e_y/2 */
  sparky_real mu_w;     /**< wheel-floor Coulomb coefficient, >= 0 */
  sparky_real mu_L;     /**< robot-object friction coefficient at L, >= 0 */
  sparky_real T_max_Nm; /**< motor torque limit (both wheels together), > 0 */
  /** Sign of the torso's inertial moment r2*cos(phi)*m2*a in Eq. 6:
   *  +1 is Newton-Euler about the accelerating axle (the default, in
   *  data/sparky.params and SPARKY_PARAMS_DEFAULT_INIT); -1 is the source's
   *  printed form, to reproduce its numbers (see docs/model.md, erratum E5).
   *  Any other value is invalid. */
  sparky_real eq6_inertia;
} sparky_params;

/** Parameter errors.  sparky_params_validate() returns the first that applies
 *  in this order; each kind has its own code. */
typedef enum sparky_error {
  SPARKY_OK = 0,
  SPARKY_ERR_NULL = 1,       /**< a required pointer was NULL */
  SPARKY_ERR_NOT_FINITE = 2, /**< some parameter is NaN or infinite */
  SPARKY_ERR_RANGE = 3,      /**< some |parameter| > SPARKY_VALUE_MAX (NaN included), or a
                                  positive parameter (mass, length, g, T_max) in
                                  (0, SPARKY_VALUE_MIN) */
  SPARKY_ERR_MASS = 4,       /**< m1, m2 or M is <= 0 */
  SPARKY_ERR_LENGTH = 5,     /**< r1, r2, l2, e_x or e_y is <= 0 */
  SPARKY_ERR_GRAVITY = 6,    /**< g <= 0 */
  SPARKY_ERR_FRICTION = 7,   /**< mu3, mu_w or mu_L is < 0 */
  SPARKY_ERR_LIMIT = 8,      /**< T_max <= 0 */
  SPARKY_ERR_GEOMETRY = 9,   /**< |l_L| > e_y/2: the contact point is off the object */
  SPARKY_ERR_OPTION = 10     /**< eq6_inertia is neither -1 nor +1 */
} sparky_error;

/** Bit set of every parameter problem (bit (1u << code) for each
 *  sparky_error code that applies; 0 when valid).  A field fails every rule
 *  it breaks: a NaN mass sets NOT_FINITE, RANGE and MASS.  Never sets the
 *  bits of SPARKY_OK or SPARKY_ERR_NULL.  HOT. */
uint32_t sparky_params_check(const sparky_params *p);

/** First parameter error, or SPARKY_OK.  NULL gives SPARKY_ERR_NULL.
 *  Not HOT (it may branch). */
sparky_error sparky_params_validate(const sparky_params *p);

/** The first error (in sparky_params_validate()'s order) of a bit set from
 *  sparky_params_check() or sparky_model_init(), or SPARKY_OK for 0: for a
 *  caller that has the bits already and must not check the set twice.  Bits
 *  that are no sparky_error code, and those of SPARKY_OK and SPARKY_ERR_NULL
 *  (which sparky_params_check() never sets), are ignored.  Not HOT (it may
 *  branch). */
sparky_error sparky_params_first_error(uint32_t bits);

/** Static English name of an error code, e.g. "mass must be positive";
 *  "unknown error" for a value that is not a sparky_error. */
const char *sparky_error_name(sparky_error e);

/* ------------------------------------------------------------------------ */
/* Inputs                                                                   */
/* ------------------------------------------------------------------------ */

/** Direction of the object's velocity, which selects the sign of Coulomb
 *  friction.  SPARKY_DIR_REST means the object is at rest: a = 0 and the
 *  floor friction F_Ox is whatever static friction must supply. */
typedef enum sparky_direction {
  SPARKY_DIR_BACKWARD = -1,
  SPARKY_DIR_REST = 0,
  SPARKY_DIR_FORWARD = 1
} sparky_direction;

/** Contact strategies of the source's Fig. 2. */
typedef enum sparky_mode {
  /** SP, Fig. 2c: the hand presses on the object's rear face at height l_L
   *  above G.  Compressive only (F_Lx >= 0); the contact force stays inside
   *  the friction cone |F_Ly| <= mu_L * F_Lx. */
  SPARKY_MODE_PUSH = 0,
  /** LP, Fig. 2d: the hand holds the rear top corner (L at height e_y/2
   *  above G) and pushes while lifting: F_Lx >= 0 and F_Ly >= 0. */
  SPARKY_MODE_LIFT_PUSH = 1,
  /** LL, Fig. 2d: the hand holds the rear top corner and pulls while
   *  lifting: F_Lx <= 0 and F_Ly >= 0. */
  SPARKY_MODE_LIFT_PULL = 2,
  SPARKY_MODE_COUNT = 3
} sparky_mode;

/** Static short name of a mode: "push", "lift-push", "lift-pull"; NULL if
 *  out of range. */
const char *sparky_mode_name(sparky_mode m);

/** Control inputs. */
typedef struct sparky_input {
  sparky_real theta_rad; /**< link angle at the contact, from vertical */
  sparky_real phi_rad;   /**< torso lean, from vertical */
  sparky_real torque_Nm; /**< motor torque T, both wheels together */
} sparky_input;

/* ------------------------------------------------------------------------ */
/* Constraint flags and margins                                             */
/* ------------------------------------------------------------------------ */

/** Flag bits.  A bit is set when its constraint is violated (its margin is
 *  negative beyond rounding).  The first bits are constraints that are
 *  affine in the torque; the rest concern the evaluation itself.  With any
 *  bit of SPARKY_FLAGS_INVALID set the torque-dependent bits mean nothing
 *  either; on SPARKY_FLAG_NUMERIC every evaluation (sparky_model_forward(),
 *  sparky_forward(), sparky_linear_evaluate() and _n, the envelope's
 *  states) clears them, keeping only the SPARKY_FLAGS_INVALID bits. */
enum {
  SPARKY_FLAG_FLOOR = 1u << 0,   /**< F_Oy < 0: the object leaves the floor */
  SPARKY_FLAG_CONTACT = 1u << 1, /**< contact lost: F_Lx has the wrong sign for the mode */
  SPARKY_FLAG_CONTACT_DIR =
      1u << 2, /**< contact force outside what the mode allows (friction cone / lift sign) */
  SPARKY_FLAG_TIP_FRONT = 1u << 3, /**< centre of pressure beyond the front edge: tips forward */
  SPARKY_FLAG_TIP_BACK = 1u << 4,  /**< centre of pressure beyond the rear edge: tips backward */
  SPARKY_FLAG_SLIP = 1u << 5,      /**< wheels slip: |F_Wx| > mu_w F_Wy */
  SPARKY_FLAG_TORQUE = 1u << 6,    /**< |T| > T_max */
  SPARKY_FLAG_STICK = 1u << 7, /**< at rest, static friction cannot hold: the object would slide */
  SPARKY_FLAG_GEOMETRY = 1u << 8,   /**< sin(theta) < SPARKY_SIN_THETA_MIN: Eq. 12 singular */
  SPARKY_FLAG_ILL_POSED = 1u << 9,  /**< friction jamming: no unique physical solution */
  SPARKY_FLAG_INPUT = 1u << 10,     /**< an input is NaN, infinite, beyond the trig domain or
                                          SPARKY_VALUE_MAX, or an enum is out of range */
  SPARKY_FLAG_PARAMS = 1u << 11,    /**< the parameter set is invalid (see sparky_params_check) */
  SPARKY_FLAG_NUMERIC = 1u << 12,   /**< an output overflowed; outputs were zeroed (but h_L_m) */
  SPARKY_FLAG_INFEASIBLE = 1u << 13 /**< (envelope, torque range) no torque satisfies every
                                          constraint, or the evaluation is invalid */
};
/** Number of flag bits defined above. */
#define SPARKY_FLAG_COUNT 14
/** Bits that mean the numbers carry no physical meaning at all. */
#define SPARKY_FLAGS_INVALID                                                                       \
  (SPARKY_FLAG_GEOMETRY | SPARKY_FLAG_ILL_POSED | SPARKY_FLAG_INPUT | SPARKY_FLAG_PARAMS |         \
   SPARKY_FLAG_NUMERIC)

/** Static name of one flag bit ("floor", "contact", ...); NULL for a value
 *  that is not exactly one defined bit. */
const char *sparky_flag_name(uint32_t bit);

/** Signed distances from each limit: >= 0 satisfied, < 0 violated. */
typedef struct sparky_margins {
  sparky_real floor_N;       /**< F_Oy */
  sparky_real contact_N;     /**< F_Lx (push modes) or -F_Lx (pull mode) */
  sparky_real contact_dir_N; /**< push: mu_L F_Lx - |F_Ly|; lift modes: F_Ly */
  sparky_real
      tip_front_Nm;        /**< (e_x/2) F_Oy - m_L, where m_L = h F_Lx + (e_x/2) F_Ly - (e_y/2) F_Ox
                                  and h is the contact height above G (moment form of Eq. 9) */
  sparky_real tip_back_Nm; /**< (e_x/2) F_Oy + m_L */
  sparky_real slip_N;      /**< mu_w F_Wy - |F_Wx| */
  sparky_real torque_Nm;   /**< T_max - |T| */
  sparky_real stick_N;     /**< at rest: mu3 F_Oy - |F_Ox|; 0 when moving */
  sparky_real geometry;    /**< sin(theta) - SPARKY_SIN_THETA_MIN (dimensionless) */
  sparky_real wellposed; /**< D / (l2 sin(theta) (M + 2 m1 + m2)) - SPARKY_WELLPOSED_MIN, where D is
                                  the coefficient of a (docs/model.md); 1 - MIN without friction */
} sparky_margins;

/* ------------------------------------------------------------------------ */
/* Forward dynamics                                                         */
/* ------------------------------------------------------------------------ */

/** Solution of the balances for one input. */
typedef struct sparky_state {
  sparky_real a_mps2;         /**< acceleration of robot and object */
  sparky_real N_x_N, N_y_N;   /**< link on wheels at the axle */
  sparky_real F_Wx_N, F_Wy_N; /**< floor on both wheels */
  sparky_real F_Lx_N, F_Ly_N; /**< robot on object at L */
  sparky_real F_Ox_N, F_Oy_N; /**< floor on object (resultant) */
  sparky_real x_p_m;          /**< centre of pressure of F_Oy, x from G (Eq. 9 in general
                           form); 0 when |F_Oy| <= 1e-30 N.  With F_Oy > 0: no
                           tipping iff |x_p| <= e_x/2 (the margins decide). */
  sparky_real h_L_m;          /**< height of L above G used (l_L, or e_y/2 for corner modes) */
  sparky_margins margins;
  uint32_t flags; /**< SPARKY_FLAG_* bits */
} sparky_state;

/* INPUT CHECKING: every function taking a sparky_input checks all of it,
 * including a torque it does not use: a NaN, infinite or out-of-range field
 * (|angle| > SPARKY_TRIG_MAX_RAD, |torque| > SPARKY_VALUE_MAX), or a direction
 * or mode outside its enum, sets SPARKY_FLAG_INPUT, and harmless values are
 * used instead: one bad angle replaces both (theta pi/2, phi 0); any bad
 * field, the torque included, makes the torque 0; a bad direction is REST, a
 * bad mode PUSH.  The other fields are kept. */

/** Every output of the solve as an affine function of the torque:
 *  value(T) = c0 + c1 * T for fixed theta, phi, direction and mode.  Used by
 *  the envelope and by controllers; sparky_forward() evaluates it. */
typedef struct sparky_affine {
  sparky_real c0, c1;
} sparky_affine;

/** Number of affine constraints in sparky_linear.constraint. */
#define SPARKY_CONSTRAINT_COUNT 12

typedef struct sparky_linear {
  sparky_affine a, N_x, N_y, F_Wx, F_Wy, F_Lx, F_Ly, F_Ox, F_Oy; /**< sparky_state's fields */
  sparky_affine tip_moment; /**< m_L of sparky_margins.tip_front_Nm */
  sparky_real h_L_m;        /**< contact height above G used */
  uint32_t flags;           /**< torque-independent flags: GEOMETRY, ILL_POSED, INPUT, PARAMS,
                                 NUMERIC (a coefficient overflowed: all coefficients zeroed) */
  sparky_real geometry_margin, wellposed_margin; /**< sparky_margins.geometry, .wellposed */
  /** Torque-dependent constraints, each satisfied iff c0 + c1 T >= 0, in
   *  this order: floor; contact; contact direction (two sides); tip front;
   *  tip back; slip (two sides); torque (two sides); stick (two sides, both
   *  identically 0 when moving).  Their flag bits are FLOOR, CONTACT,
   *  CONTACT_DIR x2, TIP_FRONT, TIP_BACK, SLIP x2, TORQUE x2, STICK x2, and
   *  each margin of sparky_margins is the smaller of its constraints. */
  sparky_affine constraint[SPARKY_CONSTRAINT_COUNT];
  sparky_real gain_ref; /**< 1 / (r1 (M + 2 m1 + m2)): da/dT without friction */
  sparky_real s;        /**< direction as -1, 0, +1 */
  int32_t mode;         /**< mode used (sanitised) */
} sparky_linear;

/** Solve Eqs. 1-8 with Coulomb friction for fixed theta, phi, direction and
 *  mode, as affine functions of T.  theta and phi come from in; in->torque_Nm
 *  is not used but is checked (see INPUT CHECKING).  Returns lin->flags.  HOT. */
uint32_t sparky_linearize(const sparky_params *p, const sparky_input *in, sparky_direction dir,
                          sparky_mode mode, sparky_linear *lin);

/** Forward dynamics: acceleration, all eight internal forces, the centre of
 *  pressure, every constraint's margin and flag.  Returns out->flags.  HOT. */
uint32_t sparky_forward(const sparky_params *p, const sparky_input *in, sparky_direction dir,
                        sparky_mode mode, sparky_state *out);

/** Inverse dynamics: the torque that gives acceleration a_mps2 at in->theta,
 *  in->phi (in->torque_Nm is not used but is checked), in closed form.  A NaN,
 *  infinite or out-of-range a_mps2 sets SPARKY_FLAG_INPUT.  *torque_Nm is 0 when the
 *  torque has no effect on a (direction REST, or a singular combination:
 *  |da/dT| <= 1e-6 of the frictionless 1 / (r1 (M + 2 m1 + m2)); then
 *  SPARKY_FLAG_ILL_POSED is set), when the torque would overflow
 *  (SPARKY_FLAG_NUMERIC) or when other invalid flags are set.
 *  Constraints are NOT applied: call sparky_forward() on the result, or use
 *  sparky_torque_range() to clamp.  Returns flags.  HOT. */
uint32_t sparky_inverse(const sparky_params *p, const sparky_input *in, sparky_direction dir,
                        sparky_real a_mps2, sparky_real *torque_Nm);

/** Residuals of the balances for a given state (any state: this checks a
 *  solution).  eq[0..8] are Eqs. 1-9 in the source's numbering (N or N*m),
 *  Eq. 5 with F_y2 = 0, Eq. 9 about G with the floor reaction at x_p;
 *  friction is the Coulomb law (moving: F_Ox + s mu3 F_Oy) or the rest
 *  condition (a). */
typedef struct sparky_residual_report {
  sparky_real eq[9];
  sparky_real friction;
  sparky_real force_scale_N; /**< largest force magnitude involved, for relative tests */
} sparky_residual_report;

/** Evaluate the residuals.  HOT (fixed cost), but unlike the solvers it does
 *  not sanitise: it is a checker, so NaN or infinite parameters, torque or
 *  state give NaN or infinite residuals rather than hiding them, and dir must
 *  be one of the three sparky_direction values (precondition).  An angle
 *  outside the sin/cos domain (|x| > SPARKY_TRIG_MAX_RAD, NaN included)
 *  makes eq[5], the one balance (Eq. 6) that uses the angles, NaN; the
 *  others do not use them.  force_scale_N is the largest of |T|/r1,
 *  M g, (2 m1 + m2) g and the eight forces of the state. */
void sparky_residuals(const sparky_params *p, const sparky_input *in, sparky_direction dir,
                      const sparky_state *state, sparky_residual_report *res);

/* ------------------------------------------------------------------------ */
/* Feasible torques and the envelope                                        */
/* ------------------------------------------------------------------------ */

/** The interval of torques that satisfy every torque-dependent constraint
 *  (floor, contact, contact direction, tipping both ways, slip, torque limit,
 *  stick at rest), ends included: sparky_forward() at lo_Nm or hi_Nm raises
 *  none of their flags.  lo_bits / hi_bits name the constraint(s) that bound
 *  the interval from below / above (the SPARKY_FLAG_* bits of every
 *  constraint whose bound lies within 1024 eps (|end| + 1 N*m) of the end,
 *  eps the build's machine epsilon).  When feasible, -T_max <= lo <= hi <=
 *  T_max and neither bit set is 0 (the torque limit bounds both sides).
 *  Empty (SPARKY_FLAG_INFEASIBLE) when the bounds cross, when a constraint
 *  that does not depend on T fails, or when any SPARKY_FLAGS_INVALID bit is
 *  set; then lo = hi = 0 and lo_bits = hi_bits = 0. */
typedef struct sparky_torque_interval {
  sparky_real lo_Nm, hi_Nm;
  uint32_t lo_bits, hi_bits;
  uint32_t flags; /**< torque-independent flags, plus SPARKY_FLAG_INFEASIBLE when empty and
                       SPARKY_FLAG_NUMERIC when a constraint coefficient is not finite */
} sparky_torque_interval;

/** Feasible torque interval, closed form (in->torque_Nm not used, but checked).  On
 *  INFEASIBLE, lo = hi = 0.  Returns range->flags.  HOT. */
uint32_t sparky_torque_range(const sparky_params *p, const sparky_input *in, sparky_direction dir,
                             sparky_mode mode, sparky_torque_interval *range);

/** Envelope: the largest feasible acceleration in the direction of motion
 *  (largest a for FORWARD, most negative a for BACKWARD; for REST, a = 0 and
 *  the torque is 0 clamped into the range) and the torque that achieves it:
 *  an end of the range when moving (a is affine in T; unless da/dT is
 *  exactly 0, then as at rest).  When infeasible, a, torque and limit_bits
 *  are 0 and state is the forward solution at torque 0. */
typedef struct sparky_envelope_result {
  sparky_real a_mps2;    /**< best acceleration (0 when infeasible) */
  sparky_real torque_Nm; /**< torque achieving it (0 when infeasible) */
  uint32_t limit_bits;   /**< constraint(s) that bind at the optimum: range.lo_bits
                                   and/or hi_bits of the end taken; 0 at rest with 0 inside */
  uint32_t flags;        /**< as sparky_torque_range.flags */
  sparky_torque_interval range;
  sparky_state state; /**< forward solution at torque_Nm */
} sparky_envelope_result;

/** Compute the envelope (in->torque_Nm not used, but checked).  Returns
 *  env->flags.  HOT. */
uint32_t sparky_envelope(const sparky_params *p, const sparky_input *in, sparky_direction dir,
                         sparky_mode mode, sparky_envelope_result *env);

/* ------------------------------------------------------------------------ */
/* Pre-validated model: the fast path                                       */
/* ------------------------------------------------------------------------ */

/* The functions above take a sparky_params and check it on every call (a
 * third of their cost).  A controller or a sweep whose parameters change
 * rarely checks them once into a sparky_model, then calls the sparky_model_*
 * and sparky_linear_* functions below, which skip the check and reuse the
 * products of parameters that do not depend on the input.  A controller that
 * needs the feasible torque range, the inverse and the forward dynamics at one
 * theta, phi in one tick linearises once and reads all three off the same
 * sparky_linear (the range and the evaluation then agree exactly at the
 * range's ends).  sparky_model_linearize() and the sparky_linear_* functions
 * give the sparky_params functions' results bit for bit (where nothing
 * overflowed: both flag SPARKY_FLAG_NUMERIC then); sparky_model_forward()
 * solves directly and agrees with sparky_forward() up to rounding: measured
 * within 5e-14 (double) and 2e-5 (float) of the force scale (the largest of
 * the weights, |T|/r1 and the forces), some hundred machine epsilons; a
 * constraint flag may differ only where its margin is within rounding of 0
 * (tests/unit/test_model.c holds it to 1e-9 and 2e-4; the Eigen reference
 * test holds both to 1e-10 of the force scale in double). */

/** A parameter set checked once, with the input-independent products the
 *  solve needs.  Fill it only with sparky_model_init(); the fields are
 *  documented for debugging, not for writing.  Invariant: the parameters in
 *  p are valid (sparky_params_check(&p) == 0) — when the caller's were not,
 *  p holds a harmless valid set and flags holds SPARKY_FLAG_PARAMS, which
 *  every result computed from the model then carries. */
typedef struct sparky_model {
  sparky_params p;                /**< the parameters used (the caller's, or the harmless set) */
  uint32_t flags;                 /**< 0, or SPARKY_FLAG_PARAMS when the caller's set was invalid */
  uint32_t check_bits;            /**< sparky_params_check() of the caller's set (0 when valid) */
  sparky_real K_kg;               /**< 2 m1 + m2: the mass translating with the robot */
  sparky_real Mt_kg;              /**< M + 2 m1 + m2: the total mass */
  sparky_real two_m1_kg;          /**< 2 m1: both wheels */
  sparky_real Fg1_N, Fg2_N, FG_N; /**< weights: both wheels, torso, object */
  sparky_real inv_r1_pm;          /**< 1 / r1 */
  sparky_real gain_ref;           /**< 1 / (r1 Mt): da/dT without friction */
  sparky_real r2_Fg2_Nm;          /**< r2 m2 g: the torso's gravity moment at phi = pi/2 */
  sparky_real r2_m2_eq6;          /**< eq6_inertia r2 m2: Eq. 6's inertial coefficient */
  sparky_real half_ex_m, half_ey_m; /**< e_x / 2, e_y / 2 */
} sparky_model;

/** Check p and fill m.  Returns sparky_params_check(p): 0 when valid; else
 *  m holds the harmless set and every result from m is flagged
 *  SPARKY_FLAG_PARAMS (so a model is always safe to use).  Fixed cost, but
 *  not meant for the hot path: call it when the parameters change. */
uint32_t sparky_model_init(sparky_model *m, const sparky_params *p);

/** sparky_forward() on a model, computed directly at in->torque_Nm (one
 *  value per unknown instead of an affine pair): about half the work.  The
 *  outputs are sparky_forward()'s up to rounding (tests hold the difference
 *  to 1e-9 (double) and 2e-4 (float) of the evaluation's largest force), and
 *  so are the flags, except for a margin within rounding of zero: each
 *  margin counts as violated below minus 64 machine epsilons times the
 *  sum of the magnitudes of the forces (moments) it adds up (T_max alone for
 *  the torque margin), where sparky_forward() takes the larger of the two
 *  terms of its affine form.  For results exactly consistent with the torque range and
 *  the envelope, evaluate their sparky_linear with sparky_linear_evaluate().
 *  SPARKY_FLAG_NUMERIC is raised when the sum of the outputs is not finite
 *  (an output overflowed, or they are within a factor of about 20 of the
 *  format's largest number); every output but h_L_m is then 0 and only the
 *  invalid flags are kept.  Returns out->flags.  HOT. */
uint32_t sparky_model_forward(const sparky_model *m, const sparky_input *in, sparky_direction dir,
                              sparky_mode mode, sparky_state *out);

/** sparky_linearize() on a model.  Returns lin->flags.  HOT. */
uint32_t sparky_model_linearize(const sparky_model *m, const sparky_input *in, sparky_direction dir,
                                sparky_mode mode, sparky_linear *lin);

/** The forward solution of a linearisation at torque_Nm: outputs, margins
 *  and flags as sparky_forward() (violation tests on each constraint's affine
 *  form, so exact at the ends of sparky_linear_torque_range()).  A NaN,
 *  infinite or out-of-range torque sets SPARKY_FLAG_INPUT and 0 is used
 *  (0 too when lin already carries SPARKY_FLAG_INPUT, as sparky_forward()).
 *  Returns out->flags.  HOT. */
uint32_t sparky_linear_evaluate(const sparky_linear *lin, sparky_real torque_Nm, sparky_state *out);

/** sparky_linear_evaluate() of one linearisation at n torques (N*m, any
 *  values): for every k in [0, n), out[k] is bit for bit, flags included,
 *  what sparky_linear_evaluate(lin, torque_Nm[k], &out[k]) gives (a NaN,
 *  infinite or out-of-range torque flags SPARKY_FLAG_INPUT in its own out[k]
 *  only).  For a sweep along the torque: on x86 the torques are evaluated
 *  several at once in vector lanes, four doubles or eight floats where the
 *  CPU has AVX2 (asked at each call), else two or four (SSE2), in about 0.25
 *  (AVX2) or 0.5 (SSE2) of the instructions of n separate calls in double,
 *  0.23 or 0.4 in float; elsewhere (the Cortex-M4F) it is the loop of those
 *  calls.  The work grows with n and does not depend on the values (no
 *  branch on them; torques left over from whole registers go through
 *  sparky_linear_evaluate()).  n may be 0: nothing is read from torque_Nm
 *  nor written to out, which may then be NULL, and 0 is returned.  Otherwise
 *  lin, torque_Nm (n values) and out (n states) must be valid, and out must
 *  not overlap the others.  Returns the OR of out[k].flags over all k (0
 *  when n is 0). */
uint32_t sparky_linear_evaluate_n(const sparky_linear *lin, const sparky_real *torque_Nm, size_t n,
                                  sparky_state *out);

/** sparky_torque_range() of a linearisation.  Returns range->flags.  HOT. */
uint32_t sparky_linear_torque_range(const sparky_linear *lin, sparky_torque_interval *range);

/** sparky_inverse() of a linearisation (its mode does not matter: a does not
 *  depend on it).  Returns the flags as sparky_inverse().  HOT. */
uint32_t sparky_linear_inverse(const sparky_linear *lin, sparky_real a_mps2,
                               sparky_real *torque_Nm);

/** sparky_envelope() of a linearisation.  Returns env->flags.  HOT. */
uint32_t sparky_linear_envelope(const sparky_linear *lin, sparky_envelope_result *env);

/* ------------------------------------------------------------------------ */
/* Push-pull comparison (source Section 4)                                  */
/* ------------------------------------------------------------------------ */

/** Lift force at the tipping threshold of a square box with L at the rear top
 *  corner and the floor reaction at the front corner: Eq. 14 (pushing, moving
 *  forward, dF = 0): F_Oy (1 - mu3) - F_Lx; Eq. 15 (pulling, moving backward):
 *  F_Oy (1 + mu3) - F_Lx.  dir must be FORWARD or BACKWARD (REST, and any
 *  other value, use the moment balance with F_Ox = 0).  Fixed cost, but a
 *  bare formula: no flags, and NaN or infinite arguments give a NaN or
 *  infinite result. */
sparky_real sparky_corner_tip_lift(sparky_real mu3, sparky_real F_Oy_N, sparky_real F_Lx_N,
                                   sparky_direction dir);

/** Best feasible acceleration of each strategy at one theta, phi:
 *  push and lift-push moving forward, lift-pull moving backward. */
typedef struct sparky_strategy_comparison {
  sparky_envelope_result env[SPARKY_MODE_COUNT]; /**< indexed by sparky_mode */
  /** Best acceleration in each strategy's direction of travel (a for the
   *  forward modes, -a for lift-pull); 0 when infeasible.  May be negative:
   *  even the best feasible torque then only slows the object down. */
  sparky_real gain_mps2[SPARKY_MODE_COUNT];
  uint32_t feasible_mask; /**< bit m set when strategy m has a feasible torque */
  int32_t winner; /**< feasible mode with the largest gain (ties: lower index); -1 if none */
} sparky_strategy_comparison;

/** Compare strategies (in->torque_Nm not used, but checked).  Returns the OR of the
 *  invalid flags of the three envelopes.  HOT. */
uint32_t sparky_push_pull(const sparky_params *p, const sparky_input *in,
                          sparky_strategy_comparison *cmp);

/* ------------------------------------------------------------------------ */
/* Fixed-cost trigonometry                                                  */
/* ------------------------------------------------------------------------ */

/** sin and cos by Cody-Waite range reduction to [-pi/4, pi/4] and
 *  polynomials there (double: Taylor, degree 17/16; float: near-minimax,
 *  degree 7/8), selected by quadrant with masks.  Domain |x| <= SPARKY_TRIG_MAX_RAD; outside it, and for NaN,
 *  the result is sin(0)/cos(0).  Measured maximum absolute error against
 *  glibc's libm over the domain: see sparky_precision and docs/model.md.  HOT. */
sparky_real sparky_sin(sparky_real x);
sparky_real sparky_cos(sparky_real x);
void sparky_sincos(sparky_real x, sparky_real *s, sparky_real *c);

/** Documented accuracy bound of sparky_sin/sparky_cos for this build
 *  (absolute, over the whole domain; tests check it). */
sparky_real sparky_precision(void);

#ifdef __cplusplus
}
#endif

#endif /* SPARKY_SPARKY_H */
