/*
 * constraint.h - the physical constraints a solution can violate, as a user
 * reads them: the flag's name, what breaking it means for the robot and the
 * box, and the unit of its margin (sparky_margins).  The one table behind
 * every message that names a violated constraint (eval, sweep, envelope,
 * push-pull, simulate) and behind --help's explanation of the flags.
 *
 * Index i in [0, CLI_CONSTRAINT_COUNT) runs over the margins of
 * sparky_margins that a physical solution must keep non-negative, in the
 * order of their flag bits: floor, contact, contact_dir, tip_front, tip_back,
 * slip, torque, stick.  The invalid flags (geometry, ill_posed, input,
 * params, numeric) mean there is no solution at all and are not here.
 */
#ifndef SPARKY_CLI_CONSTRAINT_H
#define SPARKY_CLI_CONSTRAINT_H

#include <stddef.h>
#include <stdint.h>
#include <stdio.h>

#include "sparky/sparky.h"

#define CLI_CONSTRAINT_COUNT 8

/** Name of constraint i, as its flag (sparky_flag_name): "floor" ...
 *  "stick"; NULL when i is out of range. */
const char *cli_constraint_name(int i);

/** SPARKY_FLAG_* bit of constraint i (0 when i is out of range). */
uint32_t cli_constraint_flag(int i);

/** Unit of constraint i's margin: "N" or "N*m" ("" when out of range). */
const char *cli_constraint_unit(int i);

/** What violating constraint i means physically in mode (a short clause
 *  without a final period, e.g. "the box tips forward over its front
 *  edge"): contact_dir is the hand's friction cone in the side push and
 *  "the hand must never press down" in the corner modes.  "" when i is out
 *  of range. */
const char *cli_constraint_meaning(int i, sparky_mode mode);

/** Margin of constraint i in m (in the unit above); 0 when out of range. */
double cli_constraint_margin(const sparky_margins *m, int i);

/** Write "NAME (MEANING)" for constraint i into buf (at most n bytes,
 *  always terminated); returns buf. */
char *cli_constraint_describe(int i, sparky_mode mode, char *buf, size_t n);

/** Constraint index (as above) of the library's affine constraint k of
 *  sparky_linear.constraint (k in [0, SPARKY_CONSTRAINT_COUNT): floor,
 *  contact, contact direction x2, tip front, tip back, slip x2, torque x2,
 *  stick x2); -1 when k is out of range. */
int cli_constraint_of_affine(int k);

/* ------------------------------------------------------------ reports
 *
 * The violation report: what eval, sweep, envelope and push-pull say on
 * stderr (unless --quiet) about constraints a result breaks, so that no
 * violated constraint or jammed solution passes in silence.  Every line is
 * "sparky-dyn: SUB: ..." and names the constraint first, then where, then
 * its worst margin with the unit, then the physical meaning:
 *
 *   sparky-dyn: eval: tip_front violated, margin -10.167 N*m: the box tips ...
 *   sparky-dyn: sweep: slip violated at 340 of 4800 points; worst margin
 *     -12.3 N at theta=0.9, torque=40: the wheels slip on the floor: ...
 *   sparky-dyn: sweep: no physical solution at 15 of 4800 points
 *     (geometry 3, ill_posed 12)
 *
 * Numbers are printed with %.6g (a report, not data: the data carry every
 * digit). */

/** Number of invalid flags (geometry, ill_posed, input, params, numeric:
 *  SPARKY_FLAGS_INVALID, in bit order). */
#define CLI_INVALID_COUNT 5

/** The worst over many points (a grid).  Counts are exact up to 2^64. */
typedef struct cli_tally {
  unsigned long long points;  /**< points added */
  unsigned long long invalid; /**< of them with no physical solution (an invalid flag) */
  unsigned long long invalid_by[CLI_INVALID_COUNT]; /**< per invalid flag, in bit order */
  /** Per constraint: the valid points where it is violated, its most
   *  negative margin over them (0 while none) and that point's two
   *  coordinates (the first in order among equal margins). */
  unsigned long long violated[CLI_CONSTRAINT_COUNT];
  double worst[CLI_CONSTRAINT_COUNT];
  double at[CLI_CONSTRAINT_COUNT][2];
} cli_tally;

/** Empty the tally. */
void cli_tally_init(cli_tally *t);

/** The work of cli_tally_add for a point with some flag set. */
void cli_tally_flagged(cli_tally *t, uint32_t flags, const sparky_margins *m, const double *at);

/** Add one point: its flags (sparky_state.flags), margins and coordinates
 *  at[0], at[1] (at[1] unused with one axis).  A point with an invalid flag
 *  counts as invalid only: its constraint flags mean nothing (and m may be
 *  NULL when flags has no constraint bit without an invalid one).  Inline: one
 *  increment and one test for a point with no flag, so that a grid's hot
 *  loop (sweep) can afford it at every point. */
static inline void cli_tally_add(cli_tally *t, uint32_t flags, const sparky_margins *m,
                                 const double *at) {
  t->points++;
  if (flags != 0u) {
    cli_tally_flagged(t, flags, m, at);
  }
}

/** Write t's report lines to f: for each violated constraint in order
 *  "sparky-dyn: SUB: NAME violated at C of N points; worst margin W UNIT at
 *  AXIS0=V0, AXIS1=V1: MEANING" (naxes 1 or 2 coordinates named by axis[]),
 *  then, when some point is invalid, "sparky-dyn: SUB: no physical solution
 *  at C of N points (FLAG C, ...)" (each invalid flag met, in bit order; a
 *  point may carry several).  Nothing when every point is feasible.
 *  Returns 0, or -1 when writing to f failed. */
int cli_tally_report(FILE *f, const cli_tally *t, const char *sub, sparky_mode mode,
                     const char *const *axis, size_t naxes);

/** The invalid part of cli_tally_report alone (envelope words its
 *  infeasible points itself): the "no physical solution" line, or nothing.
 *  noun names the points ("points", "grid points").  Returns 0, or -1 when
 *  writing to f failed. */
int cli_tally_report_invalid(FILE *f, const cli_tally *t, const char *sub, const char *noun);

/** One line per constraint violated in st->flags, for one result (eval):
 *  "sparky-dyn: SUB: NAME violated[ BY], margin W UNIT: MEANING", where BY
 *  (may be NULL) says which input broke it (eval --accel: "by the torque
 *  found, T N*m for a = A m/s^2").  Nothing when st has no constraint flag
 *  or has an invalid one.  Returns 0, or -1 when writing to f failed. */
int cli_report_state(FILE *f, const char *sub, const char *by, sparky_mode mode,
                     const sparky_state *st);

/** What an invalid flag means (geometry, ill_posed, input, params, numeric,
 *  infeasible: the results beside it are not to be used), "" for any other
 *  bit. */
const char *cli_invalid_meaning(uint32_t flag);

/** The --help section that says what each flag means physically: the
 *  constraints (every grasp's wording where it differs) and the invalid
 *  flags, each named as in the flags column, wrapped to 80 columns. */
void cli_constraint_print_help(FILE *f);

#endif
