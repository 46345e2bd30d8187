/*
 * gains_core.h - the plant of `sparky-dyn gains` (docs/model.md 11.1) and
 * the gains file it writes.
 *
 * The plant is the full model (sparky/full.h) of the robot alone (hand
 * separated, wheels rolling) linearised about balance: states z = (x m,
 * v m/s, phi rad, phi' rad/s), input the motor torque T (N m), z' = Ac z +
 * Bc T.
 *
 * THE GAINS FILE is a parameter file (key = value, '#' comments, as
 * data/sparky.params) with exactly the keys of GAINS_FILE_KEYS, each once:
 *   rate_Hz    sample rate of the controller (Hz, > 0)
 *   K_x        N m / m          K_v        N m / (m/s)
 *   K_phi      N m / rad        K_phi_dot  N m / (rad/s)
 * so that u = -(K_x (x - x_ref) + K_v (v - v_ref) + K_phi (phi - phi_ref)
 * + K_phi_dot phi') + u_ff.  The design's inputs and results (parameters,
 * weights, the linearisation, the Riccati iteration, eigenvalues and
 * margins) are comments above the keys.
 */
#ifndef SPARKY_CLI_GAINS_CORE_H
#define SPARKY_CLI_GAINS_CORE_H

#include <stddef.h>
#include <stdio.h>

#include "gains_lqr.h"
#include "sparky/full.h"

/** Number of keys of a gains file. */
#define GAINS_FILE_KEYS 5

/** The keys, in the file's order. */
extern const char *const gains_file_keys[GAINS_FILE_KEYS];

/** A gains file's contents. */
typedef struct gains_file {
  double rate_Hz;
  double K[GAINS_N]; /**< K_x, K_v, K_phi, K_phi_dot */
} gains_file;

/** Central differences of sparky_full_evaluate (hand separated, wheels
 *  rolling, the box at rest far ahead) about phi = phi' = v = 0, T = 0, into
 *  Ac and Bc.  Returns 0, or -1 with the reason in err when an evaluation
 *  is flagged (invalid parameters or input, ill-posed, numeric). */
int gains_linearise_numeric(const sparky_full_model *m, double Ac[GAINS_N][GAINS_N],
                            double Bc[GAINS_N], char *err, size_t errlen);

/** The closed form of docs/model.md 11.1 for the same plant
 *  (sparky_ctrl_plant_linear). */
void gains_linearise_analytic(const sparky_full_model *m, double Ac[GAINS_N][GAINS_N],
                              double Bc[GAINS_N]);

/** What the file's comments record beyond the design and its result. */
typedef struct gains_provenance {
  const char *params;         /**< the parameter file read */
  double numeric_vs_analytic; /**< largest |numeric - analytic| over the largest |entry| */
} gains_provenance;

/** Write the gains file of a successful design.  Returns 0, or -1 when a
 *  write failed. */
int gains_write_file(FILE *f, const gains_provenance *pv, const gains_design *d,
                     const gains_result *r);

/** Read a gains file (the format above, as strictly as a parameter file:
 *  every key once, nothing else, finite numbers, rate_Hz > 0).  Returns 0,
 *  or -1 with "FILE:LINE: reason" in err. */
int gains_read_file(const char *path, gains_file *g, char *err, size_t errlen);

#endif
