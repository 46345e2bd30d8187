/*
 * strategy_core.h - the testable cores of `push-pull` and `envelope`.
 *
 * push-pull: for one parameter set, the best feasible acceleration of each
 * strategy (push and lift-push moving forward, lift-pull moving backward;
 * sparky_push_pull), maximised over a theta x phi grid.  "Best" is the gain
 * in the strategy's direction of travel (a, or -a for lift-pull) at the
 * envelope's torque: no tipping, slipping, loss of contact, floor lift-off
 * or torque beyond T_max.  A strategy is feasible when some grid point has
 * a feasible torque; the winner is the feasible strategy with the largest
 * gain (ties: push, then lift-push), provided that gain is positive: where
 * every feasible strategy can only brake the box, none wins.
 *
 * envelope: sparky_envelope at every point of a theta x phi grid.
 */
#ifndef SPARKY_CLI_STRATEGY_CORE_H
#define SPARKY_CLI_STRATEGY_CORE_H

#include <stdio.h>

#include "constraint.h"
#include "parse.h"
#include "sparky/sparky.h"

typedef struct pp_best {
  double gain_mps2[SPARKY_MODE_COUNT]; /**< best gain, 0 when infeasible */
  double theta_rad[SPARKY_MODE_COUNT]; /**< where it is reached */
  double phi_rad[SPARKY_MODE_COUNT];
  double torque_Nm[SPARKY_MODE_COUNT];
  unsigned limit_bits[SPARKY_MODE_COUNT]; /**< constraints binding there */
  int feasible[SPARKY_MODE_COUNT];
  long feasible_points[SPARKY_MODE_COUNT]; /**< grid points with a feasible torque */
  long invalid_points; /**< grid points where some strategy's evaluation was invalid
                                              (e.g. ill_posed: friction jamming); they count as infeasible */
  int least_bad;       /**< the feasible strategy of largest gain, -1 when none is
                                              feasible */
  int winner;          /**< least_bad when its gain is > 0, else -1: a strategy that
                                              can only brake the box wins nothing */
} pp_best;

/** Maximise over the grid.  Returns the OR of the invalid flags met (0 when
 *  every point was a valid evaluation). */
unsigned pp_best_over_grid(const sparky_params *p, const cli_range *theta, const cli_range *phi,
                           pp_best *out);

/** The heaviest box a strategy can still accelerate (push-pull --heaviest):
 *  the largest object mass M at which its best gain over the theta x phi
 *  grid is positive, by bisection between a mass where it is and one where
 *  it is not (found by doubling from PP_HEAVY_M_MIN).  Bisection assumes
 *  the best gain falls with M (checked by the caller on a few masses). */
#define PP_HEAVY_M_MIN 1.0   /**< kg: the search starts here */
#define PP_HEAVY_M_MAX 1e6   /**< kg: the parameters' range (sparky_params_validate) */
#define PP_HEAVY_TOL_KG 1e-3 /**< kg: the bracket's width at the end */
typedef struct pp_heavy {
  double M_kg;      /**< heaviest mass found with a positive gain */
  double M_fail_kg; /**< a mass within PP_HEAVY_TOL_KG above it where the gain is <= 0 */
  int bounded; /**< 0: the gain stays positive up to PP_HEAVY_M_MAX (M_kg is then its last bracket) */
  pp_best at;       /**< the grid's best at M_kg (the posture, torque and binding constraints) */
  long evaluations; /**< grid optimisations run */
} pp_heavy;

/** The best gain of mode over the grid at object mass M (the other
 *  parameters p), or -HUGE_VAL when it is infeasible there; *at holds the
 *  grid's best in both cases (invalid points count as infeasible). */
double pp_gain_at_mass(const sparky_params *p, const cli_range *theta, const cli_range *phi,
                       int mode, double M, pp_best *at);

/** Search mode's heaviest mass for the other parameters p.  Returns 0, or
 *  -1 when the mode does not accelerate even a PP_HEAVY_M_MIN kg box. */
int pp_heaviest(const sparky_params *p, const cli_range *theta, const cli_range *phi, int mode,
                pp_heavy *out);

/** --NAME-grid ARG (name "theta" or "phi") of subcommand sub (push-pull,
 *  envelope) into r.  Returns CLI_OK, or CLI_USAGE with the message printed. */
int pp_grid_option(const char *sub, const char *name, const char *arg, cli_range *r);

/** CLI_OK when both ends of both grids are in their angle's range
 *  (cli_angle_check: theta in (0, pi), phi in (-pi/2, pi/2)); else
 *  CLI_USAGE with the message printed ("SUB: --theta-grid A:B: START A:
 *  must be in (0, pi) rad ...", worded as sweep's for --vary). */
int pp_check_angle_grids(const char *sub, const cli_range *theta, const cli_range *phi);

/** Default optimisation grids (documented in sparky-dyn(1)). */
void pp_default_grids(cli_range *theta, cli_range *phi);

/* ------------------------------------------------ the infeasible report */

/** The constraints that exclude every torque at a point whose feasible
 *  torque interval is empty, from its linearisation (sparky_linearize): the
 *  one with the tightest lower bound on the torque and the one with the
 *  tightest upper bound when the lower lies above the upper, and any that
 *  fails at every torque.  Bit i is constraint i of constraint.h.  0 when
 *  the bounds do not cross (a feasible point) or lin is invalid. */
unsigned pp_conflict(const sparky_linear *lin);

/** What envelope says about its infeasible grid points (stderr, unless
 *  --quiet): how many, where, and which constraints exclude the torques
 *  there. */
typedef struct env_tally {
  cli_tally t;                   /**< points, and those with no physical solution */
  unsigned long long infeasible; /**< points with no feasible torque (invalid ones too) */
  unsigned long long conflict[CLI_CONSTRAINT_COUNT]; /**< valid infeasible points where
                                                          constraint i is in pp_conflict */
  double theta_lo, theta_hi, phi_lo, phi_hi;         /**< the infeasible points' extent */
} env_tally;

/** Empty the tally. */
void env_tally_init(env_tally *e);

/** The constraints that exclude every torque at the grid point in (theta,
 *  phi) where sparky_envelope with p, dir and mode returned flags:
 *  pp_conflict of its linearisation (bit i: constraint i of constraint.h).
 *  0 at a feasible point and at one with no physical solution. */
unsigned env_conflict(const sparky_params *p, const sparky_input *in, sparky_direction dir,
                      sparky_mode mode, uint32_t flags);

/** Add the grid point in (theta, phi) whose sparky_envelope returned flags:
 *  for a valid infeasible point, env_conflict with p, dir and mode. */
void env_tally_add(env_tally *e, const sparky_params *p, const sparky_input *in,
                   sparky_direction dir, sparky_mode mode, uint32_t flags);

/** env_tally_add with the point's env_conflict given (found once for the
 *  data and the tally). */
void env_tally_add_conflict(env_tally *e, const sparky_input *in, uint32_t flags,
                            unsigned conflict);

/** Write e's lines to f: "sparky-dyn: envelope: no feasible torque at N of
 *  M grid points (theta A..B, phi C..D)", then per constraint (in order)
 *  "sparky-dyn: envelope: NAME excludes every torque the other constraints
 *  allow at C of them: MEANING", then cli_tally_report_invalid's line.
 *  Nothing when every point is feasible.  Returns 0, or -1 when writing to
 *  f failed. */
int env_tally_report(FILE *f, const env_tally *e, sparky_mode mode);

/** For push-pull: one line per strategy with no feasible torque anywhere on
 *  the theta x phi grid at some of the n values of vary (best[i] at value
 *  i): "sparky-dyn: push-pull: STRATEGY: no feasible torque on the theta x
 *  phi grid at C of N values (KEY A..B, D, ...)", the values as runs of
 *  consecutive ones (the first few; "..." when there are more).  Returns 0,
 *  or -1 when writing to f failed. */
int pp_report_infeasible(FILE *f, const pp_best *best, const cli_range *vary);

#endif
