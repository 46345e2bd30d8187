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
 * gain (ties: push, then lift-push).
 *
 * envelope: sparky_envelope at every point of a theta x phi grid.
 */
#ifndef SPARKY_CLI_STRATEGY_CORE_H
#define SPARKY_CLI_STRATEGY_CORE_H

#include "parse.h"
#include "sparky/sparky.h"

typedef struct pp_best {
  double gain_mps2[SPARKY_MODE_COUNT];  /**< best gain, 0 when infeasible */
  double theta_rad[SPARKY_MODE_COUNT];  /**< where it is reached */
  double phi_rad[SPARKY_MODE_COUNT];
  double torque_Nm[SPARKY_MODE_COUNT];
  unsigned limit_bits[SPARKY_MODE_COUNT]; /**< constraints binding there */
  int feasible[SPARKY_MODE_COUNT];
  long feasible_points[SPARKY_MODE_COUNT]; /**< grid points with a feasible torque */
  long invalid_points;                   /**< grid points where some strategy's evaluation was invalid
                                              (e.g. ill_posed: friction jamming); they count as infeasible */
  int winner;                            /**< sparky_mode, or -1 when none is feasible */
} pp_best;

/** Maximise over the grid.  Returns the OR of the invalid flags met (0 when
 *  every point was a valid evaluation). */
unsigned pp_best_over_grid(const sparky_params *p, const cli_range *theta, const cli_range *phi, pp_best *out);

/** --NAME-grid ARG (name "theta" or "phi") of subcommand sub (push-pull,
 *  envelope) into r.  Returns CLI_OK, or CLI_USAGE with the message printed. */
int pp_grid_option(const char *sub, const char *name, const char *arg, cli_range *r);

/** CLI_OK when both ends of both grids are within SPARKY_TRIG_MAX_RAD; else
 *  CLI_USAGE with the message printed ("SUB: --theta-grid A:B: |theta| must
 *  be at most ...", worded as sweep's for --vary). */
int pp_check_angle_grids(const char *sub, const cli_range *theta, const cli_range *phi);

/** Default optimisation grids (documented in sparky-dyn(1)). */
void pp_default_grids(cli_range *theta, cli_range *phi);

#endif
