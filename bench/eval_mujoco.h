/* eval_mujoco.h - the general-engine contender: MuJoCo (its C library from
 * the PyPI package) on bench/sparky_mujoco.xml, a planar model built to give
 * the closed form's answer (see the XML's comment): massless rolling wheels
 * on the axle, the torso free on its hinge and held by the loop through the
 * box, the hand holding the box by a connect equality, Coulomb friction on
 * the box as a frictionloss of mu3 F_Oy found by a fixed-point iteration of
 * BMJ_ITERATIONS mj_forward() calls.  Newton-Euler: compare with the closed
 * form at eq6_inertia = +1. */
#ifndef SPARKY_BENCH_EVAL_MUJOCO_H
#define SPARKY_BENCH_EVAL_MUJOCO_H

#include "bench_common.h"

#ifdef __cplusplus
extern "C" {
#endif

/** mj_forward() calls per evaluation: the friction's normal force is taken
 *  from the previous call.  After 4, F_Oy is within about 5e-3 N and a within
 *  5e-4 m/s^2 of 12 iterations (measured on three inputs). */
#define BMJ_ITERATIONS 4

/** Loads the model; checks its masses against b (2 m1 on the base, m2, M)
 *  and keeps b's lengths and friction.  Returns 0 or -1 (message on stderr). */
int bmj_open(const char *xml_path, const bench_params *b);

/** One evaluation at the input (BMJ_ITERATIONS mj_forward calls): the state
 *  moving at 1 m/s in the input's direction (at rest for dir 0), the torque
 *  applied.  *a_mps2 = the axle's acceleration, *box_mps2 = the box's,
 *  *F_Oy_N = the floor's normal force on the box.  Returns 0, or -1 if an
 *  acceleration is not finite. */
int bmj_eval(const bench_input *in, double *a_mps2, double *box_mps2, double *F_Oy_N);

/** ns per evaluation (all BMJ_ITERATIONS mj_forward calls) over reps passes
 *  of the n inputs (setting the state inside the timed loop). */
double bmj_time_ns(const bench_input *in, size_t n, size_t reps, double *sink);

/** MuJoCo's version string. */
const char *bmj_version(void);

void bmj_close(void);

#ifdef __cplusplus
}
#endif

#endif
