/*
 * output.h - tabular data as an aligned table, CSV or JSON.
 *
 * CSV: one header row of column names, then one row per record; numbers as
 * the shortest decimal that reads back exactly (fmt_shortest.h), text quoted
 * only when it holds a comma, a quote or a line break.  No units in CSV (the column names are fixed); the
 * units are in the table header, in JSON ("units") and in sparky-dyn(1).
 * JSON: {"units": {name: unit, ...}, "rows": [{name: value, ...}, ...]}.
 * Table: names and units as two header lines, numbers with 6 significant
 * digits (for reading, not for reading back); a single record (eval) is
 * shown vertically as name / value / unit.
 * A non-finite number is never written as a result: it is an internal error
 * (out_row returns -1 and writes nothing).  A number cell may instead be
 * blank (no meaningful value, e.g. a singular grid point): empty in CSV,
 * null in JSON, blank in the table.
 * NumPy .npy (CLI_FMT_NPY) is not written by out_writer: only sweep writes it
 * (sweep_writer.h), with the header from out_npy_header below.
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
 *  unless text is not NULL: then the cell has no number, empty in CSV and
 *  null in JSON, and the table shows text (OUT_BLANK: blank; "-" says more
 *  plainly "none here" in a table meant only for reading). */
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
void out_begin(out_writer *w, FILE *f, cli_format fmt, const out_col *cols, size_t ncols,
               int vertical);

/** Write one record of ncols cells.  Returns 0, or -1 if a number is not
 *  finite (nothing written). */
int out_row(out_writer *w, const out_cell *cells);

/** Finish (JSON closing brackets).  Returns 0, or -1 if the stream has an
 *  error. */
int out_end(out_writer *w);

/** Write one number into buf (len >= FMT_SHORTEST_BUF: the shortest exact
 *  round trip; shorter buffers get a truncated text). */
void out_format_double(char *buf, size_t len, double v);

/* ------------------------------------------------------------------ npy */

/** Field types of a NumPy structured record (native byte order). */
typedef enum out_npy_type {
  OUT_NPY_F8, /**< double: '<f8' (or '>f8' on a big-endian host) */
  OUT_NPY_U4, /**< uint32_t: '<u4' */
  OUT_NPY_U1  /**< uint8_t: '|u1' */
} out_npy_type;

typedef struct out_npy_field {
  const char *name; /**< letters, digits and '_' only */
  out_npy_type type;
} out_npy_field;

/** Bytes of one field. */
size_t out_npy_size(out_npy_type t);

/** The header of a NumPy .npy file, format version 1.0, of a one-dimensional
 *  array of n packed records (itemsize = the sum of the field sizes, no
 *  padding; numpy.load gives a record array with these field names):
 *  "\x93NUMPY" 1 0, the header length (uint16 little-endian), then the
 *  dict {'descr': [('name', '<f8'), ...], 'fortran_order': False,
 *  'shape': (n,), } padded with spaces and ended by '\n' so that the data
 *  start at a multiple of 64 bytes.  The records follow it directly.
 *  Returns the header's length (a multiple of 64), or 0 if it does not fit
 *  in len or in version 1.0 (65535 bytes), or a name is empty or holds other
 *  than letters, digits and '_' (err says which). */
size_t out_npy_header(char *buf, size_t len, const out_npy_field *fields, size_t nfields,
                      unsigned long long n, char *err, size_t errlen);

#endif
