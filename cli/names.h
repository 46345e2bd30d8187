/*
 * names.h - the words the CLI reads and prints for the library's
 * enumerations (contact mode, direction of motion, result flags) and for
 * its own output formats.
 *
 * The mode names are the library's (sparky_mode_name: push, lift-push,
 * lift-pull); the directions are forward, backward and rest; the flag names
 * are the library's (sparky_flag_name); the formats are table, csv, json
 * and npy.  Every parser compares the whole word, case included.
 */
#ifndef SPARKY_CLI_NAMES_H
#define SPARKY_CLI_NAMES_H

#include <stddef.h>
#include <stdio.h>

#include "sparky/sparky.h"

/** Output format of tabular data.  CLI_FMT_NPY (NumPy .npy, binary) only
 *  for subcommands that accept CLI_OPT_NPY (sweep). */
typedef enum cli_format {
  CLI_FMT_AUTO = 0,
  CLI_FMT_TABLE,
  CLI_FMT_CSV,
  CLI_FMT_JSON,
  CLI_FMT_NPY
} cli_format;

/** Parse a --format name into *f: table, csv, json, and npy when npy_ok is
 *  nonzero.  Return 0, or -1 (*f untouched) for any other word. */
int cli_parse_format(const char *s, int npy_ok, cli_format *f);

/** Resolve CLI_FMT_AUTO: table when the data go to a terminal, else CSV. */
cli_format cli_resolve_format(cli_format f, FILE *dest);

/** Names of the set flag bits joined by '|' ("none" when 0) into buf. */
const char *cli_flag_names(unsigned flags, char *buf, size_t len);

/** Parse a mode / direction name; return 0 on success, -1 if unknown. */
int cli_parse_mode(const char *s, sparky_mode *m);
int cli_parse_direction(const char *s, sparky_direction *d);
/** "forward", "backward" or "rest" ("?" for a value outside the enum). */
const char *cli_direction_name(sparky_direction d);

#endif
