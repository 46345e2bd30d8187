/*
 * progress.h - the progress bar of long runs (sweep's grid, simulate's
 * integration and rows) and the run times of -v, on stderr.
 *
 * A bar is drawn only when the caller wants one (not --quiet, a run long
 * enough to matter), stderr is a terminal and the data being written, if
 * any, do not go to a terminal: rows on the terminal would be torn apart by
 * the bar, and are progress enough themselves.  It is drawn when it starts
 * and then at most every CLI_PROGRESS_PERIOD_S, on one line that
 * cli_progress_end erases, so that whatever is printed next (the violation
 * report) starts on a fresh line.
 */
#ifndef SPARKY_CLI_PROGRESS_H
#define SPARKY_CLI_PROGRESS_H

#include <stdio.h>
#include <time.h>

/** Shortest time between two drawings of a bar: a few a second. */
#define CLI_PROGRESS_PERIOD_S 0.2

/** Shortest run for which -v gives a rate (units per second): below it the
 *  time is mostly start-up and one preemption by the scheduler (a few ms)
 *  changes it severalfold. */
#define CLI_RATE_MIN_S 0.01

typedef struct cli_progress {
  int on;               /**< drawing */
  int drawn;            /**< a bar is on the line */
  const char *label;    /**< "sweep", "simulate", ... */
  double total;         /**< units of the whole run, > 0 */
  int last_pct;         /**< percentage last drawn */
  int width;            /**< columns of the widest line drawn */
  struct timespec last; /**< when it was drawn */
} cli_progress;

/** Start a bar for a run of total units (see above for when it is drawn:
 *  wanted, stderr a terminal, data NULL or not a terminal); draws 0 %. */
void cli_progress_begin(cli_progress *p, const char *label, double total, int wanted, FILE *data);

/** done units of total are done: redrawn when the percentage changed and
 *  CLI_PROGRESS_PERIOD_S has passed since the last drawing. */
void cli_progress_update(cli_progress *p, double done);

/** Erase the bar from its line (before a note on stderr); the next
 *  cli_progress_update draws it again. */
void cli_progress_clear(cli_progress *p);

/** The run is over: the bar is erased and drawn no more. */
void cli_progress_end(cli_progress *p);

/** The monotonic clock (nanoseconds resolved); should it fail (it cannot on
 *  Linux) the time reads as zero. */
void cli_clock(struct timespec *t);

/** Seconds from t0 to t1. */
double cli_seconds(const struct timespec *t0, const struct timespec *t1);

/** "N UNITS in TIME (R UNITS/s...)" for -v: the time in us, ms or s, and the
 *  rate only when the run took at least CLI_RATE_MIN_S (else "too short to
 *  give a rate"); rate_note is added inside the parentheses after the rate
 *  ("" for none).  Written into buf. */
const char *cli_rate_text(char *buf, size_t len, double count, const char *units, double seconds,
                          const char *rate_note);

#endif
