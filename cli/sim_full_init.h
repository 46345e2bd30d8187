/*
 * sim_full_init.h - `simulate --model full`: the initial state of every
 * body (the options --gap0 ... --wheel-angle0 beside --x0 --v0 --theta
 * --phi), built into a sparky_full_state and checked before the run.
 *
 * The state is given in the quantities a user sets up a push with, and
 * the rest follows from the contacts that hold at the start:
 *   - the robot: the axle at --x0 with --v0, the pose --theta --phi, the
 *     pitch rate --phi-rate0, the wheels' slip --wheel-slip0 (the contact
 *     point's velocity v - r1 psi', 0 rolling) and angle --wheel-angle0;
 *   - the box: its tilt --box-tilt0 and rate --box-tilt-rate0 (it stands
 *     on the floor: flat, or on the bottom edge it tilts about, so its
 *     centre's height follows; --box-y0 may repeat it, checked), the gap
 *     --gap0 from the hand to its rear face (so its x follows), and its
 *     centre's x velocity --box-v0 (default: in contact keeping pace with
 *     the hand, the gap's rate 0; with a gap at rest; its y velocity
 *     follows from the tilt rate).
 * Defaults: the source's configuration at rest, in contact (every option
 * 0 but --box-v0, which in contact follows --v0).
 *
 * Refused (a message naming the option and what is wrong): a value not
 * finite or beyond 1e6 in magnitude (the tilt 4096 rad); a state beyond the
 * model's range (sparky_full_state: e.g. the wheels' rate); the hand inside
 * the box (a negative gap) or below the floor, the hand not at the height
 * of the box's rear face (the model's only hand contact), the wheels inside
 * the box, the box below or above the floor (--box-y0), a tilt beyond the
 * box's tipping range (its centre past the edge it stands on: it would
 * fall over onto a face, which is not modelled), slipping wheels with
 * J_w = 0 (they have no finite spin-up).  A contact with zero gap whose
 * velocity separates it is a valid start (the mode choice lets it open).
 */
#ifndef SPARKY_CLI_SIM_FULL_INIT_H
#define SPARKY_CLI_SIM_FULL_INIT_H

#include <stdio.h>

#include "sparky/full.h"

/** The initial-state options (each with its given flag). */
enum {
  SFI_GAP,        /**< --gap0, m */
  SFI_BOX_Y,      /**< --box-y0, m */
  SFI_TILT,       /**< --box-tilt0, rad */
  SFI_BOX_V,      /**< --box-v0, m/s */
  SFI_TILT_RATE,  /**< --box-tilt-rate0, rad/s */
  SFI_PHI_RATE,   /**< --phi-rate0, rad/s */
  SFI_WHEEL_SLIP, /**< --wheel-slip0, m/s */
  SFI_WHEEL_ANG,  /**< --wheel-angle0, rad */
  SFI_COUNT
};

typedef struct sim_full_init {
  int given[SFI_COUNT];
  double value[SFI_COUNT];
  int any; /**< any of them given (they need --model full) */
} sim_full_init;

/** The option names, without "--", in SFI_* order. */
extern const char *const sim_full_init_names[SFI_COUNT];

/** Parse the value of option k (SFI_*).  CLI_OK or CLI_USAGE (message
 *  printed). */
int sim_full_init_option(int k, const char *arg, sim_full_init *o);

/** The --help lines of the options. */
void sim_full_init_usage(FILE *f);

/** The start pose and rates the robot options give (the rest are o's). */
typedef struct sim_full_start {
  double x0_m, v0_mps;       /**< --x0 --v0 */
  double theta_rad, phi_rad; /**< the start pose */
  double tol_m;              /**< how far a position may miss a contact (the mode logic's) */
} sim_full_start;

/** The box's tipping range atan(e_x / e_y) (rad): tilted beyond it about
 *  an edge, its centre is past that edge and it falls over onto a face
 *  (not modelled: refused at the start, the end event end_box_falls in a
 *  run). */
double sim_full_tip_range_rad(const sparky_params *p);

/** How far the wheels (a disc of radius r1 about the axle) are from the box
 *  (m, the box's tilt and position in x): negative when they overlap it.
 *  Refused at the start below minus the start's tolerance; the end event
 *  end_wheels_in_box in a run. */
double sim_full_wheel_clearance_m(const sparky_params *p, const sparky_full_state *x);

/** Build the initial state *x of the model m from s and o, and check it
 *  (see above).  0, or -1 with the message in err. */
int sim_full_init_state(const sparky_full_model *m, const sim_full_start *s, const sim_full_init *o,
                        sparky_full_state *x, char *err, size_t errlen);

#endif
