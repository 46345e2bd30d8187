/*
 * outpaths.h - the output files of a command line, checked before anything
 * is computed.
 *
 * A run writes up to three files it is given (-o/--output, --gnuplot,
 * --plot) and may derive two more from --gnuplot FILE.gp: FILE.csv, its
 * data, when the data do not go to --output as CSV, and FILE.png, the image
 * the script draws, when there is no --plot.  With --plot and no --gnuplot,
 * the data go beside the image as FILE.png.data.csv unless --output holds
 * them as CSV.  All of them must be writable, different files, none an
 * input; the derived ones must not replace a file that exists (the user did
 * not name it).  Each refusal is one message naming the option, and
 * CLI_USAGE.
 */
#ifndef SPARKY_CLI_OUTPATHS_H
#define SPARKY_CLI_OUTPATHS_H

#include "cli.h"

/** Check c's output names and files, in this order: -o/--output and
 *  --gnuplot not empty, --plot ending in .png or .svg; then each output,
 *  derived ones included: atomic_classify() accepts it and, when it would
 *  be replaced, a file can be created beside it (atomic_probe_create());
 *  with --plot or --gnuplot, no control character in its name (the name
 *  goes into a gnuplot script); only --output may be a device or FIFO; no
 *  two are the same file; a derived one does not exist yet.  "-o -" is
 *  standard output: c->output is set to NULL.  Returns CLI_OK or CLI_USAGE
 *  (message printed). */
int cli_outputs_check(cli_common *c);

/** Usage error (message printed, CLI_USAGE returned) when the input file
 *  given by option opt is also one of c's output files (derived ones
 *  included); else CLI_OK. */
int cli_check_input(const cli_common *c, const char *opt, const char *path);

#endif
