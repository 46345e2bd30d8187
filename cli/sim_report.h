/*
 * sim_report.h - what a simulate run must tell its user about itself: each
 * constraint it violated (when, for how long, how badly) and how well its
 * velocity controller followed the reference (saturation, no feasible
 * torque, tracking error).  Fed every sample and event of sim_run() in time
 * order; prints one line per finding, nothing for a clean run.
 *
 * Times come from the samples: a violation starts or ends at the event
 * sim_run() located by root finding, so its interval is exact to the
 * integrator's tolerance; the worst margin is the worst over the samples
 * and events (the --dt-out grid), not a located minimum.
 */
#ifndef SPARKY_CLI_SIM_REPORT_H
#define SPARKY_CLI_SIM_REPORT_H

#include <stdio.h>

#include "constraint.h"
#include "sim.h"

/** Intervals of one condition over the run: the first few in full, the last
 *  one, their count and total length. */
#define SIM_REPORT_SHOWN 3
typedef struct sim_spans {
  long count;
  double first_s[SIM_REPORT_SHOWN][2]; /**< start, end of the first intervals */
  double last_s[2];                    /**< start, end of the last one */
  double total_s;
  int on;         /**< the condition holds at the latest sample */
  double since_s; /**< start of the open interval */
  double worst;   /**< most negative margin seen (constraints only) */
  double worst_t_s;
} sim_spans;

/** Findings of SIM_V_COUNT violations (index SIM_V_SATURATION is the
 *  controller's saturation) plus "no feasible torque". */
typedef struct sim_report {
  sparky_mode mode;
  int tracking; /**< the run has a velocity controller */
  sim_spans v[SIM_V_COUNT];
  sim_spans no_torque; /**< the controller found no feasible torque */
  long samples;
  double t0_s, t_last_s;
  double err_last_mps; /**< v_ref - v at the last sample */
  double err_max_mps;  /**< largest |v_ref - v| (signed) */
  double err_max_t_s;
} sim_report;

/** Start a report for a run of c. */
void sim_report_init(sim_report *r, const sim_config *c);

/** Account for one sample or event (in time order). */
void sim_report_add(sim_report *r, const sim_sample *s);

/** Bits SIM_V_* of the constraints violated at some time (saturation
 *  included). */
unsigned sim_report_violated(const sim_report *r);

/** Print the findings, one line each, "sparky-dyn: simulate: ..." on f:
 *  one per violated constraint, one for saturation, one for no feasible
 *  torque, and with a controller that saturated or had no feasible torque
 *  the tracking error.  Nothing for a run without findings.  Returns the
 *  number of lines. */
int sim_report_print(const sim_report *r, FILE *f);

#endif
