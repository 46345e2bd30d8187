/*
 * gnuplot.h - gnuplot scripts and rendering, and the shared output step of
 * every subcommand (data to stdout or --output, --gnuplot, --plot).
 *
 * Plots read the data as CSV (separator ','); when the data themselves do
 * not go to a CSV file (stdout, or --format table/json), a CSV copy is
 * written: beside the script as FILE.csv for --gnuplot FILE.gp (kept, the
 * script reads it), or as a temporary file for --plot alone (removed).
 * Rendering runs `gnuplot SCRIPT` (the program name can be changed with the
 * environment variable SPARKY_DYN_GNUPLOT); the image is written to a
 * temporary name and renamed into place only when gnuplot succeeded and the
 * image is not empty.
 */
#ifndef SPARKY_CLI_GNUPLOT_H
#define SPARKY_CLI_GNUPLOT_H

#include <stdio.h>

#include "cli.h"

/** Write the data in format fmt to f; returns 0 or -1 (message printed). */
typedef int (*cli_data_fn)(FILE *f, cli_format fmt, void *ctx);

/** Write the plot commands (after terminal, output and datafile settings)
 *  that read the CSV data file at data_path. */
typedef void (*cli_plot_fn)(FILE *f, const char *data_path, void *ctx);

/** Write a gnuplot string literal (single quotes, '' for a quote). */
void gp_quote(FILE *f, const char *s);

/** Run gnuplot on a script.  Returns 0, or -1 with a message in err
 *  ("gnuplot not found ..." when it is not installed). */
int gp_run(const char *script, char *err, size_t errlen);

/** The whole output step.  plot may be NULL (no plotting).  Returns a CLI_*
 *  exit status (messages printed). */
int cli_emit(const cli_common *c, cli_data_fn data, void *data_ctx, cli_plot_fn plot, void *plot_ctx);

#endif
