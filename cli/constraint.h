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

#endif
