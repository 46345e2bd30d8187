/*
 * sim_closed.h - `sparky-dyn simulate --model full --controller FILE`: the
 * balance controller (lib's sparky/ctrl.h, gains from `sparky-dyn gains`)
 * at its sample rate against the full model, in closed loop.
 *
 * Each sample the controller reads the robot's state (the IMU's pitch rate
 * with --imu-noise, Gaussian, seeded by --seed), its torque is applied
 * --ctrl-delay samples later and held over the sample (a zero-order hold);
 * CVODE integrates the full model between samples.  So far the robot
 * alone: hand separated (the box out of reach), wheels rolling; a sample
 * at which that mode's conditions fail (a wheel would slip or lift) ends
 * the run with an error, as does a pitch beyond SIM_CLOSED_FALL_RAD (the
 * robot fell).  The phases: balance, or drive at --ctrl-velocity until
 * --ctrl-stop-at, then balance.
 *
 * --ctrl-scenario push is the push scenario of docs/model.md 11.9 against
 * the full hybrid model with the box (sim_full_command_sampled: its
 * contacts, events and impacts; its rows): the box PUSH_GAP_M ahead of the
 * hand at rest, then the library's supervisor (sparky_ctrl_push_step, its
 * default plan): approach at the contact speed until the controller detects
 * the contact, lean onto the box, push along the plan, release, back away,
 * balance.  Its figures go to stderr.
 *
 * --ctrl-precision float runs the controller (sparky_ctrl_*, and in push its
 * supervisor sparky_ctrl_push_*) in the float library as the
 * microcontroller does (ctrl_prec.h) against the double plant; the drive
 * scenario's set point is computed in double, rounded at the boundary, the
 * push scenario's by the float supervisor.
 */
#ifndef SPARKY_CLI_SIM_CLOSED_H
#define SPARKY_CLI_SIM_CLOSED_H

#include <stdio.h>

#include "cli.h"
#include "ctrl_prec.h"
#include "sim.h"
#include "sim_full.h"

/* Option codes handed to sim_closed_option (above sim_full.h's). */
enum {
  SIM_CLOSED_O_CONTROLLER = 600,
  SIM_CLOSED_O_DELAY,
  SIM_CLOSED_O_NOISE,
  SIM_CLOSED_O_SEED,
  SIM_CLOSED_O_VELOCITY,
  SIM_CLOSED_O_STOP_AT,
  SIM_CLOSED_O_SCENARIO,
  SIM_CLOSED_O_CTRL_MASS,
  SIM_CLOSED_O_CTRL_MU3,
  SIM_CLOSED_O_PRECISION
};

/** Largest --ctrl-delay (samples). */
#define SIM_CLOSED_MAX_DELAY 64
/** A pitch beyond this (rad) is a fall: the run ends with an error. */
#define SIM_CLOSED_FALL_RAD 1.0

/** The closed loop's options. */
typedef struct sim_closed_opts {
  const char *controller; /**< --controller FILE (a gains file), or NULL */
  long delay;             /**< --ctrl-delay N samples (0) */
  double noise_radps;     /**< --imu-noise RMS on the pitch rate (rad/s, 0) */
  long seed;              /**< --seed (1) */
  int velocity_given;
  double velocity_mps; /**< --ctrl-velocity */
  int stop_given;
  double stop_at_s; /**< --ctrl-stop-at */
  int push;         /**< --ctrl-scenario push (sim_closed_push) */
  int mass_given;
  double ctrl_mass_kg; /**< --ctrl-box-mass: the controller's belief of M (default the plant's) */
  int mu3_given;
  double ctrl_mu3;          /**< --ctrl-mu3: its belief of mu3 (default the plant's) */
  int any;                  /**< any of the options but --controller */
  ctrl_precision precision; /**< --ctrl-precision: the controller's library (double) */
} sim_closed_opts;

/** The --help lines of the options above. */
void sim_closed_usage(FILE *f);

/** Parse one SIM_CLOSED_O_* option.  CLI_OK or CLI_USAGE (message printed). */
int sim_closed_option(int code, const char *arg, sim_closed_opts *o);

/** Run the closed loop (cfg: --x0 --v0 --duration --dt-out; c->in.phi_rad
 *  the initial pitch when --phi was given), write its rows (cli_emit) and
 *  return CLI_OK, CLI_USAGE or CLI_RUNTIME (the run failed: a fall, the
 *  mode left, the integrator; rows up to there kept). */
int sim_closed_command(const cli_common *c, const sim_config *cfg, const sim_full_opts *full,
                       const sim_closed_opts *o);

#endif
