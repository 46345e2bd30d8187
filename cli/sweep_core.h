/*
 * sweep_core.h - the testable core of `sparky-dyn sweep`: one or two axes
 * (an input theta/phi/torque, or any parameter key except eq6_inertia),
 * sparky_forward at every grid point.
 */
#ifndef SPARKY_CLI_SWEEP_CORE_H
#define SPARKY_CLI_SWEEP_CORE_H

#include <stddef.h>

#include "parse.h"
#include "sparky/sparky.h"

typedef struct sweep_spec {
  sparky_params p;
  sparky_input in;
  sparky_direction dir;
  sparky_mode mode;
  cli_range axis[2];
  size_t naxes; /**< 1 or 2 */
} sweep_spec;

/** Largest grid (points over both axes), as `envelope`. */
#define SWEEP_MAX_POINTS 1e8

/** Check the axis names, the grid size (at most SWEEP_MAX_POINTS), that the
 *  inputs stay in the library's domain over the whole grid (|theta|, |phi|
 *  <= SPARKY_TRIG_MAX_RAD, |torque| <= SPARKY_VALUE_MAX; the fixed inputs
 *  too) and that every corner of the grid is a valid parameter set (validity
 *  is convex in every key, so the corners suffice).  Returns 0 or -1 with a
 *  one-line message. */
int sweep_check(const sweep_spec *s, char *err, size_t errlen);

/** Called for every grid point in order (axis 0 outer, axis 1 inner) with
 *  the axis values and the solved state; return 0 to go on. */
typedef int (*sweep_fn)(const double *vals, const sparky_state *st, void *ctx);

/** Evaluate the grid.  Returns 0, or the first non-zero callback value. */
int sweep_run(const sweep_spec *s, sweep_fn fn, void *ctx);

/** Total number of grid points. */
double sweep_points(const sweep_spec *s);

#endif
