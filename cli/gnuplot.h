/*
 * gnuplot.h - gnuplot scripts and rendering, and the shared output step of
 * every subcommand (data to stdout or --output, --gnuplot, --plot).
 *
 * Plots read the data as CSV (separator ','); when the data themselves do
 * not go to a CSV file (stdout, or --format table/json), a CSV copy is
 * written: beside the script as FILE.csv for --gnuplot FILE.gp (kept, the
 * script reads it), or as a temporary file for --plot alone (removed).
 * Rendering runs `gnuplot SCRIPT` (the program name can be changed with the
 * environment variable SPARKY_DYN_GNUPLOT); gnuplot's own output (warnings
 * such as "empty y range") is captured and shown only when it fails or with
 * --verbose.
 *
 * All or nothing: every output file (--output, the script, its CSV copy, the
 * image) is first written to a temporary file; they are renamed into place
 * together only when everything succeeded (gnuplot included), and the data
 * go to standard output only after the plot rendered.  On any failure every
 * temporary file is removed and no output file is created or changed.
 * (A FIFO or device given as --output is written directly; see atomic.h.)
 */
#ifndef SPARKY_CLI_GNUPLOT_H
#define SPARKY_CLI_GNUPLOT_H

#include <stdio.h>

#include "cli.h"

/** Returned by a cli_data_fn when the stream failed (no message printed:
 *  cli_emit names the file and the reason). */
#define CLI_DATA_WRITE_ERROR (-2)

/** Write the data in format fmt to f; returns 0, -1 (message printed) or
 *  CLI_DATA_WRITE_ERROR. */
typedef int (*cli_data_fn)(FILE *f, cli_format fmt, void *ctx);

/** Write the plot commands (after terminal, output and datafile settings)
 *  that read the CSV data file at data_path. */
typedef void (*cli_plot_fn)(FILE *f, const char *data_path, void *ctx);

/** Write a gnuplot string literal (single quotes, '' for a quote). */
void gp_quote(FILE *f, const char *s);

/** One panel with nothing to draw: the frame over [x_lo, x_hi] (widened
 *  when it is one point) and message in its middle.  For data in which no
 *  point is valid, where gnuplot's autoscaling would fail ("x range is
 *  invalid").  With y_is_axis the frame spans [y_lo, y_hi] with tics (a
 *  second grid axis); otherwise y has no tics.  Autoscaling and y tics are
 *  set back afterwards; the label is removed. */
void gp_empty_panel(FILE *f, const char *message, double x_lo, double x_hi, int y_is_axis,
                    double y_lo, double y_hi);

/** Run gnuplot on a script, its stdout and stderr captured: copied to our
 *  stderr when it fails or when verbose.  Returns 0, or -1 with a message in
 *  err ("gnuplot not found ..." when it is not installed). */
int gp_run(const char *script, int verbose, char *err, size_t errlen);

/** The whole output step.  plot may be NULL (no plotting).  Returns a CLI_*
 *  exit status (messages printed). */
int cli_emit(const cli_common *c, cli_data_fn data, void *data_ctx, cli_plot_fn plot, void *plot_ctx);

#endif
