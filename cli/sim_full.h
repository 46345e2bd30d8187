/*
 * sim_full.h - `sparky-dyn simulate --model full`: the full planar dynamics
 * (lib's sparky/full.h) integrated with CVODE, one contact mode at a time.
 *
 * Between events the state of every body (12 numbers) follows the current
 * mode's accelerations.  The margins of the mode's conditions are CVODE root
 * functions; at a root the next mode is chosen by enumeration of every
 * mode (docs/model.md 10.5): the one whose forces and relative motions
 * satisfy the contact conditions at that state.  A contact that closes (the
 * hand reaching the face, a tipping box landing) is an impact first
 * (sparky_full_impulse, restitution from --restitution, 0 by default): the
 * complementarity problem of every contact at once, by enumeration of
 * their impulse modes, the outcome leaving the least energy (docs/model.md
 * 10.6).
 * None or several consistent modes is a jam: the run ends there, its rows
 * kept.  So does an end of the model (the bodies reach what it does not
 * model: a fall, the box falling over, the wheels lifting, the hand off the
 * box's rear face, the wheels at the box), each with its own event.  After every mode change the velocities are projected onto the new
 * mode's constraints (a plastic impulse of rounding size).
 *
 * INPUTS are the quasi-static simulate's (sim.h): constant, a torque
 * profile (CVODE restarted at its knots; its first knot gives the pose, its
 * theta - phi must be the same at every knot: the arm is rigid), or the
 * velocity controller on the full model's state (the axle's v, the pitch
 * phi; the direction of the box's floor mode), whose saturation margin is
 * a root function.  At a knot a mode no longer consistent is chosen again.
 * With --on-violation stop or fail the run ends at the first mode change
 * away from the source's mode (wheels rolling, hand sticking, box flat).
 */
#ifndef SPARKY_CLI_SIM_FULL_H
#define SPARKY_CLI_SIM_FULL_H

#include <stdio.h>

#include "cli.h"
#include "output.h"
#include "sim.h"
#include "sim_full_init.h"
#include "sparky/full.h"

/* Option codes of cmd_simulate.c's table handed to sim_full_option(): above
 * every character (a short option) and below the shared options' codes. */
enum {
  SIM_FULL_O_MODEL = 500,
  SIM_FULL_O_JW,
  SIM_FULL_O_I2,
  SIM_FULL_O_RESTITUTION,
  SIM_FULL_O_COMPARE,
  SIM_FULL_O_INIT /**< the initial-state options: SIM_FULL_O_INIT + SFI_* (sim_full_init.h) */
};

/** The options of the full model. */
typedef struct sim_full_opts {
  int full;       /**< --model full (else quasi-static, the default) */
  int body_given; /**< any of --wheel-inertia --torso-inertia --restitution */
  int jw_given, i2_given, e_given;
  double J_w_kgm2, I2_kgm2, restitution;
  int compare;           /**< --compare: the quasi-static model beside it */
  sim_full_init init;    /**< the initial state's options beyond --x0 --v0 --theta --phi */
  int fail_on_violation; /**< --on-violation fail (exit CLI_VIOLATION where the run stops) */
} sim_full_opts;

/** The --help lines of the options above. */
void sim_full_usage(FILE *f);

/** Parse one of the SIM_FULL_O_* options.  CLI_OK or CLI_USAGE (message
 *  printed). */
int sim_full_option(int code, const char *arg, sim_full_opts *o);

/** Run the full model with the common options c and the simulation
 *  settings cfg (already parsed: constant inputs, a torque profile or the
 *  velocity controller, see sparky-dyn(1)), write the rows (cli_emit) and
 *  return the exit status: CLI_OK, CLI_USAGE, CLI_RUNTIME, CLI_VIOLATION
 *  (--on-violation fail ended the run where the full model left the
 *  source's mode, rows kept), CLI_JAM (no unique contact solution: the
 *  event jam, rows kept) or CLI_MODEL_END (an end of the model: the event
 *  end_fall, end_box_falls, end_wheels_lift, end_hand_off_face,
 *  end_hand_in_box or end_wheels_in_box, rows kept; see sparky-dyn(1)).
 *  *stopped is set when cfg->stop_on_violation ended the run there. */
int sim_full_command(const cli_common *c, const sim_config *cfg, const sim_full_opts *o,
                     int *stopped);

/** A torque sampled at rate_Hz and held until the next sample (a
 *  zero-order hold): a controller in closed loop with the full model.  The
 *  run stops CVODE at every sample t_k = k / rate_Hz, calls sample() with
 *  the state and the mode there, holds the torque it returns, and checks
 *  the mode again under it (as at a profile's knot: kept while consistent,
 *  else chosen again), so the samples drive the same contacts, events and
 *  impacts as every other input. */
/** What a sampler sees at a sample. */
typedef struct sim_full_sample {
  double t_s;                  /**< the sample's time, k / rate_Hz */
  const sparky_full_state *x;  /**< the state there */
  const sparky_full_mode *md;  /**< its mode */
  const sparky_full_input *u;  /**< the torque held until t and the arm's theta - phi */
  const sparky_full_result *f; /**< the evaluation of x in md under u (margins, forces) */
} sim_full_sample;

typedef struct sim_full_sampler {
  double rate_Hz;   /**< samples per second, > 0 */
  double box_gap_m; /**< the box this far ahead of the hand at t = 0 (>= 0): the hand separated */
  /** The torque (N*m) to hold from s->t_s on into *torque_Nm; 0 go on,
   *  else the run ends there with its message in err (exit 1, the rows to
   *  there kept). */
  int (*sample)(void *ctx, const sim_full_sample *s, double *torque_Nm, char *err, size_t errlen);
  void *ctx;
} sim_full_sampler;

/** sim_full_command() with the torque from s (cfg's source must be
 *  SIM_CONST, its torque not used; not with --compare: CLI_USAGE).  The
 *  same rows and exit status. */
int sim_full_command_sampled(const cli_common *c, const sim_config *cfg, const sim_full_opts *o,
                             const sim_full_sampler *s, int *stopped);

/** What a sampler adds to the rows (e.g. a controller's record of each
 *  sample) and its plot of them. */
typedef struct sim_full_record {
  size_t ncols; /**< its columns, after the full model's (at most SIM_FULL_MAX_RECORD_COLS) */
  const out_col *cols; /**< their names, units, text or number */
  /** Fill cells[0 .. ncols - 1] of a row from the sample in force there,
   *  sample_k (the last taken at or before the row's time, counted from 0
   *  at t = 0; -1 before the first).  Every number finite (a row that is
   *  not fails the output). */
  void (*cells)(void *ctx, long sample_k, out_cell *cells);
  /** The plot of the rows (a cli_plot_fn) in place of the full model's,
   *  NULL for the full model's; sim_full_record_col() numbers the columns. */
  void (*plot)(FILE *f, const char *data_path, void *ctx);
  void *ctx;
} sim_full_record;

/** Most columns of a record. */
#define SIM_FULL_MAX_RECORD_COLS 16

/** sim_full_command_sampled() with rec's columns in every row and its
 *  plot (rec NULL: none). */
int sim_full_command_recorded(const cli_common *c, const sim_config *cfg, const sim_full_opts *o,
                              const sim_full_sampler *s, const sim_full_record *rec, int *stopped);

/** The number (gnuplot's, from 1) of the column name in the rows of
 *  sim_full_command_recorded() with rec (the full model's, then rec's); 0
 *  when there is none. */
int sim_full_record_col(const sim_full_record *rec, const char *name);

/** The full model's contact-mode panel (a plot of a multiplot): one bar
 *  per contact over time, coloured by its mode, from the CSV at data, its
 *  columns numbered (gnuplot's, from 1) in col: t, wheels, hand, box,
 *  box_floor. */
void sim_full_plot_modes(FILE *f, const char *data, const int col[5]);

#endif
