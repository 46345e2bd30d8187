/*
 * sweep_core.h - the testable core of `sparky-dyn sweep`: one or two axes
 * (an input theta/phi/torque/accel, or any parameter key except
 * eq6_inertia) and the forward dynamics at every grid point (or, for a
 * target acceleration, the inverse dynamics and the evaluation at the
 * torque found), handed over by blocks to sweep's hot loop.  The grid's
 * columns and its CSV and NumPy .npy writers are sweep_writer.h's.
 */
#ifndef SPARKY_CLI_SWEEP_CORE_H
#define SPARKY_CLI_SWEEP_CORE_H

#include <stddef.h>

#include "constraint.h"
#include "parse.h"
#include "sparky/sparky.h"

typedef struct sweep_spec {
  sparky_params p;
  sparky_input in;
  sparky_direction dir;
  sparky_mode mode;
  cli_range axis[2];
  size_t naxes; /**< 1 or 2 */
  /** 1: inverse dynamics.  At every point the torque that gives the target
   *  acceleration (accel_mps2, or the axis named "accel") is solved
   *  (sparky_linear_inverse) and the state evaluated at it; in.torque_Nm is
   *  not used.  0: forward dynamics at in.torque_Nm (or the torque axis). */
  int accel_mode;
  double accel_mps2; /**< the target acceleration (m/s^2) when no axis is "accel" */
} sweep_spec;

/** Largest grid (points over both axes), as `envelope`. */
#define SWEEP_MAX_POINTS 1e8

/** Check the axis names, the grid size (at most SWEEP_MAX_POINTS), that the
 *  inputs stay in their ranges over the whole grid (theta in (0, pi) and
 *  phi in (-pi/2, pi/2) as cli_angle_check, |torque| and |accel| <=
 *  SPARKY_VALUE_MAX; the fixed inputs too) and that every corner of the grid is a valid parameter
 *  set (validity is convex in every key, so the corners suffice).  An axis
 *  "accel" needs accel_mode; in accel_mode no axis is "torque" (it is the
 *  result) and the direction is not rest (no torque moves a box at rest).
 *  Returns 0 or -1 with a one-line message. */
int sweep_check(const sweep_spec *s, char *err, size_t errlen);

/** Values kept per point: the two axes, then the torque used. */
#define SWEEP_VALS 3

/** Called for every grid point in order (axis 0 outer, axis 1 inner) with
 *  its SWEEP_VALS values (vals[0], vals[1]: the axis values, vals[1] 0 with
 *  one axis; vals[2]: in accel_mode the torque solved for the point, 0 where
 *  the state is invalid, else 0) and the solved state; return 0 to go on. */
typedef int (*sweep_fn)(const double *vals, const sparky_state *st, void *ctx);

/** Points per block of sweep_run_blocks (a block stays in the L1 cache). */
#define SWEEP_BLOCK 64

/** Consecutive grid points, solved: what sweep_run_blocks hands over. */
typedef struct sweep_block {
  size_t n;                             /**< points in the block, 1 .. SWEEP_BLOCK */
  double vals[SWEEP_BLOCK][SWEEP_VALS]; /**< as sweep_fn's vals */
  sparky_state st[SWEEP_BLOCK];
} sweep_block;

/** Called for every block in grid order; return 0 to go on. */
typedef int (*sweep_block_fn)(const sweep_block *b, void *ctx);

/** Evaluate the grid (s must have passed sweep_check) with the library's
 *  pre-validated model: with torque the inner (or only) axis, one
 *  linearisation per row evaluated at each torque, exactly sparky_forward()'s
 *  results; otherwise sparky_model_forward() at each point, sparky_forward()'s
 *  up to rounding (see sparky.h).  In accel_mode: sparky_model_linearize()
 *  (once per row when accel is the inner axis, else at each point),
 *  sparky_linear_inverse() for the torque and sparky_linear_evaluate() at
 *  it (sparky_linear_evaluate_n for a row's block of accelerations), exactly sparky_inverse() and then sparky_forward() (what `eval
 *  --accel` computes); the inverse's invalid flags (ill_posed: the torque
 *  hardly moves the box) are added to the state's.  Returns 0, or the first
 *  non-zero callback value. */
int sweep_run(const sweep_spec *s, sweep_fn fn, void *ctx);

/** sweep_run by blocks of up to SWEEP_BLOCK points in b (the grid's hot
 *  loop: one call per block, not per point).  Returns 0, or the first
 *  non-zero callback value. */
int sweep_run_blocks(const sweep_spec *s, sweep_block *b, sweep_block_fn fn, void *ctx);

/** Add every point of b to the violation tally t (cli_tally_add with the
 *  point's flags, margins and axis values vals[k][0], vals[k][1]): what
 *  sweep reports on stderr, gathered in its hot loop. */
void sweep_tally_block(cli_tally *t, const sweep_block *b);

/** Total number of grid points. */
double sweep_points(const sweep_spec *s);

#endif
