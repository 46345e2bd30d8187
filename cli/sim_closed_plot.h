/*
 * sim_closed_plot.h - the plot of `simulate --model full --controller`
 * (the robot alone): what a controls engineer looks at.
 *
 * Four panels over time, one above another, their time axes aligned:
 *   1. the torso pitch, with the fall band |phi| < fall_rad (its limits
 *      drawn where they lie in the range shown; the title says how much of
 *      the band the largest |phi| uses);
 *   2. the wheel velocity, the controller's ramped reference v_ref and its
 *      set point v_set;
 *   3. the torque applied (held, after the delay), the law's command before
 *      the clamp, and the clamp's interval (the feasible band) shaded; the
 *      samples where the torque was clamped marked;
 *   4. the controller's phase as a coloured bar, with the contact mode
 *      (wheels rolling, hand separated: the run ends where it fails).
 * Every panel is shaded by the phase, and the events (each phase change,
 * the run's end when it ended early) are dashed vertical lines across the
 * panels, labelled in the first.
 *
 * The push scenario (col_xb > 0: the full model with the box) has five
 * panels: the pitch; the positions of the axle and the box with the box's
 * target; the velocities, the box's beside the wheels'; the torque; the
 * contact modes of the full model (sim_full_plot_modes), the phases being
 * the shading and the labelled events (with the hand's closing).
 */
#ifndef SPARKY_CLI_SIM_CLOSED_PLOT_H
#define SPARKY_CLI_SIM_CLOSED_PLOT_H

#include <stdio.h>

/** Most event lines drawn and phase spans shaded (beyond them the phase
 *  bar still shows every phase; the title says how many were left out). */
#define CLOSED_PLOT_MAX_EVENTS 24
#define CLOSED_PLOT_MAX_SPANS 64
/** The push scenario's image height (px; its five panels). */
#define CLOSED_PLOT_PUSH_HEIGHT_PX 1250

/** One span of rows in one phase: [t0_s, t1_s]. */
typedef struct closed_plot_span {
  double t0_s, t1_s;
  int phase;
} closed_plot_span;

/** One event: when, and its label (static or owned by the caller). */
typedef struct closed_plot_event {
  double t_s;
  const char *label;
} closed_plot_event;

/** What the plot reads: the CSV's columns (gnuplot's numbering, from 1),
 *  the phases' names (the phase column's values, in SPARKY_CTRL_* order),
 *  the figures for ranges and titles, and the events. */
typedef struct closed_plot {
  int col_t, col_v, col_v_ref, col_v_set, col_phi, col_torque, col_command, col_lo, col_hi,
      col_phase, col_limit_bits;
  const char *const *phase_names; /**< nphases names */
  int nphases;
  double t_lo_s, t_hi_s; /**< the rows' time span */
  double phi_lo, phi_hi; /**< the pitch's range in the rows (rad) */
  double fall_rad;       /**< the fall band's half-width (rad) */
  closed_plot_span spans[CLOSED_PLOT_MAX_SPANS];
  int nspans;       /**< spans kept */
  long spans_total; /**< spans in the rows (more than kept: not all shaded) */
  closed_plot_event events[CLOSED_PLOT_MAX_EVENTS];
  int nevents;         /**< events kept */
  long events_total;   /**< events in the run */
  char end_label[128]; /**< the run's end's label, when it ended early (an event's) */
  /* the push scenario's (0 otherwise) */
  int col_x, col_xb, col_vb; /**< the axle's and the box's positions, the box's velocity */
  int col_modes[5];          /**< t, wheels, hand, box, box_floor (sim_full_plot_modes) */
  double box_target_m;       /**< where the box should end (m) */
} closed_plot;

/** The plot commands (a cli_plot_fn's body) for the CSV at data. */
void closed_plot_write(FILE *f, const char *data, const closed_plot *p);

#endif
