/*
 * output.h - tabular data as an aligned table, CSV or JSON.
 *
 * CSV: one header row of column names, then one row per record; numbers as
 * %.17g (they read back exactly), text quoted only when it holds a comma, a
 * quote or a line break.  No units in CSV (the column names are fixed); the
 * units are in the table header, in JSON ("units") and in sparky-dyn(1).
 * JSON: {"units": {name: unit, ...}, "rows": [{name: value, ...}, ...]}.
 * Table: names and units as two header lines, numbers with 6 significant
 * digits (for reading, not for reading back); a single record (eval) is
 * shown vertically as name / value / unit.
 * A non-finite number is never written as a result: it is an internal error
 * (out_row returns -1 and writes nothing).  A number cell may instead be
 * blank (no meaningful value, e.g. a singular grid point): empty in CSV,
 * null in JSON, blank in the table.
 */
#ifndef SPARKY_CLI_OUTPUT_H
#define SPARKY_CLI_OUTPUT_H

#include <stddef.h>
#include <stdio.h>

#include "cli.h"

typedef struct out_col {
  const char *name;
  const char *unit; /**< "" when dimensionless or text */
  int is_text;      /**< 1: the cell's text is used; 0: its number */
} out_col;

/** One cell.  Text columns use text (NULL = empty).  Number columns use num,
 *  unless text is not NULL: then the cell is blank (OUT_BLANK). */
typedef struct out_cell {
  double num;
  const char *text;
} out_cell;

/** Text of a blank number cell. */
#define OUT_BLANK ""

typedef struct out_writer {
  FILE *f;
  cli_format fmt;
  const out_col *cols;
  size_t ncols;
  size_t nrows;
  int vertical; /**< table format, single record */
} out_writer;

/** Start a table: writes the header (CSV, table) or the opening (JSON). */
void out_begin(out_writer *w, FILE *f, cli_format fmt, const out_col *cols, size_t ncols, int vertical);

/** Write one record of ncols cells.  Returns 0, or -1 if a number is not
 *  finite (nothing written). */
int out_row(out_writer *w, const out_cell *cells);

/** Finish (JSON closing brackets).  Returns 0, or -1 if the stream has an
 *  error. */
int out_end(out_writer *w);

/** Write one number as %.17g into buf (exact round trip). */
void out_format_double(char *buf, size_t len, double v);

#endif
