/*
 * sim.h - the core of `sparky-dyn simulate`: the forward motion of robot and
 * object together, integrated with CVODE (ode.h), with events.
 *
 * STATE (x, v): position and velocity of robot and object (they move
 * together), with a discrete direction d in {FORWARD, BACKWARD, REST} that
 * selects the sign of Coulomb friction.  Moving: x' = v, v' = a from
 * sparky_forward(inputs(t), d).  REST: x' = v' = 0 (static friction holds).
 *
 * STATIC FRICTION.  Whenever the object is at rest (v0 = 0 at the start, or
 * v reaches 0), the direction is decided by trying both ways: if
 * sparky_forward(..., FORWARD).a > 0 it starts forward; else if
 * sparky_forward(..., BACKWARD).a < 0 it starts backward; else it sticks
 * (REST).  At rest, the stick margin of the REST solution (mu3 F_Oy - |F_Ox|)
 * is a root function: when it falls through zero (inputs changed enough to
 * overcome static friction) the direction is decided again.
 *
 * JAMMING.  A direction whose solution is ill-posed (SPARKY_FLAG_ILL_POSED:
 * friction jamming, no unique sliding solution) is one the box cannot slide
 * in.  From rest it is not tried: the box sticks where the rest solution's
 * stick margin holds (>= -tol), and where static friction cannot hold and
 * the way it would slide (against the rest solution's F_Ox) is jammed, the
 * motion jams.  Moving, the well-posedness margin (sparky_margins.wellposed)
 * is a root function: where it falls through zero the motion jams.  A jam
 * ends the run there with the event "jam" (its row has the direction the
 * box had to move in, whose flags say ill_posed), sim_result.jammed set
 * and the rows before it kept.  Only the direction the run starts in (v0's
 * sign, or decided from rest) must be well-posed at t = 0: sim_run refuses
 * that up front (2), and the inputs (every profile knot) only where every
 * direction is invalid (geometry, input, params).
 *
 * EVENTS (root functions, located by CVODE): "stop" (v reached 0 and the
 * object sticks), "reverse" (v reached 0 and it moves back), "start"
 * (leaves rest), "jam" (see JAMMING), and for each constraint its violation
 * starting / ending:
 * floor, contact, contact_dir, tip_front, tip_back, slip, torque (margins
 * of sparky_margins crossing zero) and, with the velocity controller,
 * saturation (the commanded torque left the feasible interval and is
 * clamped).  A violation ending is reported as NAME_cleared.  Constraints
 * already violated at t = 0 are reported at t = 0.
 *
 * INPUTS: constant; from a profile (profile.h; CVODE is stopped and
 * restarted at every knot, where the inputs have kinks); or a velocity
 * controller (tracker.h, which the full model's shares): a_cmd = a_ref +
 * gain (v_ref - v), torque = sparky_inverse(a_cmd) clamped into
 * sparky_torque_range (into [-T_max, T_max] when that interval is empty); at rest the controller's torque is
 * computed for the direction of v_ref (of a_ref where v_ref is 0), and from
 * rest the box goes where that torque drives it (both directions are tried
 * with it, as with constant inputs).  The
 * reference is a constant v_ref (a_ref 0), or a velocity profile (v_ref
 * interpolated between its knots, a_ref the slope of the segment being
 * integrated, up to and including its end knot: the feed forward, so that a
 * feasible profile is followed exactly from v0 = v_ref(0); theta and phi
 * from the profile; CVODE restarted at every knot, however it reports
 * reaching it).  At a knot the torque jumps with a_ref: a box at rest there
 * may start (decided as at a stop), and where the plan is at rest at a knot
 * (v_ref = 0) a moving box with |v| <= rtol * (the plan's top speed) + atol
 * has stopped with it (v set to 0, then decided as at a stop): it reaches
 * the plan's rest only to within rounding, and from above it would creep on.
 * a_cmd is limited to |a_cmd| <= SPARKY_VALUE_MAX (the inverse's domain), so
 * a huge command saturates the torque instead of being refused.
 */
#ifndef SPARKY_CLI_SIM_H
#define SPARKY_CLI_SIM_H

#include <stddef.h>

#include "profile.h"
#include "sparky/sparky.h"

/** Tightest tolerances accepted (a bad configuration below): a relative
 *  tolerance under ~100 units of roundoff makes CVODE fail with "too much
 *  accuracy requested"; the absolute one only matters near x = v = 0. */
#define SIM_RTOL_MIN 1e-14
#define SIM_ATOL_MIN 1e-30

typedef enum sim_source {
  SIM_CONST = 0,    /**< constant inputs u */
  SIM_PROFILE,      /**< a torque profile (CLI_PROFILE_TORQUE) */
  SIM_TRACK,        /**< the controller on the constant v_ref_mps, theta and phi from u */
  SIM_TRACK_PROFILE /**< the controller on a velocity profile (CLI_PROFILE_VELOCITY) */
} sim_source;

typedef struct sim_config {
  sparky_params p;
  sparky_mode mode;
  sim_source source;
  sparky_input u;             /**< SIM_CONST inputs; SIM_TRACK: theta, phi */
  const cli_profile *profile; /**< SIM_PROFILE, SIM_TRACK_PROFILE (of the matching kind) */
  double v_ref_mps;           /**< SIM_TRACK target velocity */
  double gain_per_s;          /**< SIM_TRACK*: gain K > 0, a_cmd = a_ref + K (v_ref - v) */
  double x0_m, v0_mps;
  double duration_s;     /**< > 0 */
  double dt_out_s;       /**< > 0: sample spacing */
  double rtol, atol;     /**< CVODE tolerances: rtol in [SIM_RTOL_MIN, 1), atol >= SIM_ATOL_MIN */
  int stop_on_violation; /**< stop at the first constraint violation */
  long max_events;       /**< guard against chattering */
} sim_config;

/** Root / violation indices (bits of sim_sample.violated). */
enum {
  SIM_V_FLOOR = 0,
  SIM_V_CONTACT,
  SIM_V_CONTACT_DIR,
  SIM_V_TIP_FRONT,
  SIM_V_TIP_BACK,
  SIM_V_SLIP,
  SIM_V_TORQUE,
  SIM_V_SATURATION,
  SIM_V_COUNT
};

/* Violations 0 .. SIM_V_TORQUE are constraints 0 .. 6 of constraint.h, in order. */
_Static_assert(SIM_V_FLOOR == 0 && SIM_V_CONTACT_DIR == 2 && SIM_V_SLIP == 5 && SIM_V_TORQUE == 6,
               "SIM_V_* index the constraints of constraint.h");

/** Name of violation i ("floor" ... "saturation"). */
const char *sim_violation_name(int i);

typedef struct sim_sample {
  double t_s, x_m, v_mps;
  sparky_direction dir;
  sparky_input in;        /**< inputs applied */
  double v_ref_mps;       /**< the controller's reference velocity (0 without one) */
  sparky_state st;        /**< solution at (t, x, v, dir) */
  unsigned violated;      /**< bits SIM_V_* currently violated */
  int no_feasible_torque; /**< the controller found every torque infeasible here (it then
                                clamps into [-T_max, T_max]); 0 without a controller */
  const char *event;      /**< NULL for a regular sample, else the event kind */
} sim_sample;

/** Receives every sample and event in time order; return 0 to go on. */
typedef int (*sim_sink)(const sim_sample *s, void *ctx);

typedef struct sim_result {
  long samples, events, steps;
  int stopped;              /**< ended early by stop_on_violation */
  int jammed;               /**< ended at a jam (see JAMMING): the motion has no physical solution
                                to go on with; the state at the end is the jam's */
  double jam_t_s;           /**< the jam's time (when jammed) */
  sparky_direction jam_dir; /**< the direction the box had to move in there (when jammed) */
  double t_end_s;
  double x_end_m, v_end_mps;
} sim_result;

/** Defaults: tolerances, event guard. */
void sim_config_defaults(sim_config *c);

/** Run.  Returns 0 (also when the run ended at a jam: res->jammed); 1 on a
 *  runtime failure (CVODE, sink, the model invalid mid-run other than by a
 *  located jam); 2 on a bad configuration, inputs that make every direction
 *  invalid, or a start in a direction with no physical solution (message in
 *  err). */
int sim_run(const sim_config *c, sim_sink sink, void *ctx, sim_result *res, char *err,
            size_t errlen);

#endif
