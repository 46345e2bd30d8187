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

/** A taller image than the 1000 x 750 pixels of every plot (its width and
 *  font kept, the terminal the script's, SVG or PNG): for a multiplot of
 *  more panels.  Before the first plot. */
void gp_canvas_height(FILE *f, int height_px);

/** Fixed margins for panel `panel` (0-based) of a multiplot of `n` panels,
 *  side by side (across != 0) or one above another: multiplot's layout
 *  sizes each panel by its own tick labels, colour bar and key, so that
 *  panels with different decorations do not line up; with these every
 *  frame has one size and the frames align.  Side by side, the last panel
 *  keeps room at its right for a key and the others for a colour bar; one
 *  above another, each keeps room for a key. */
void gp_panel_margins(FILE *f, int panel, int n, int across);

/** The x and y ranges of a heat map of an nx x ny grid over [x_lo, x_hi] x
 *  [y_lo, y_hi], to its pixels' edges.  Set for every panel of the grid:
 *  autoscaling would fit each to the points it draws, and a panel that
 *  leaves out the points with no physical solution would then span less
 *  than its neighbour. */
void gp_map_ranges(FILE *f, double x_lo, double x_hi, long nx, double y_lo, double y_hi, long ny);

/** Half a step of an n-point grid axis from lo to hi (0 for one point):
 *  how far gp_map_ranges reaches beyond its end points. */
double gp_map_pad(double lo, double hi, long n);

/** One class of a discrete map: its key entry and its colour (0xRRGGBB). */
typedef struct gp_class {
  const char *label;
  unsigned rgb;
} gp_class;

/** The colours of the feasibility maps (a discrete palette, no colour
 *  scale: a yes/no answer has no values in between). */
#define GP_RGB_FEASIBLE 0x2ca02cu
#define GP_RGB_INVALID 0xa0a0a0u

/** Colour k of the palette for the reasons a point is infeasible (distinct
 *  from each other and from feasible and invalid; k wraps around after
 *  GP_REASON_COLOURS). */
#define GP_REASON_COLOURS 10
unsigned gp_reason_rgb(int k);

/** Plot a discrete map of the CSV data (x column 1, y column 2): each point
 *  drawn in the colour of its class, class_expr (a gnuplot expression of the
 *  point's columns, 1..n) indexing cls, and one key entry per class, in
 *  order, labelled as given (not as enhanced text: names have '_'). */
void gp_class_map(FILE *f, const char *data, const char *class_expr, const gp_class *cls, size_t n);

/** Run gnuplot on a script, its stdout and stderr captured: copied to our
 *  stderr when it fails or when verbose.  Returns 0, or -1 with a message in
 *  err ("gnuplot not found ..." when it is not installed). */
int gp_run(const char *script, int verbose, char *err, size_t errlen);

/** The whole output step.  plot may be NULL (no plotting).  Returns a CLI_*
 *  exit status (messages printed). */
int cli_emit(const cli_common *c, cli_data_fn data, void *data_ctx, cli_plot_fn plot,
             void *plot_ctx);

#endif
