/*
 * eval_mujoco.h - the general rigid-body engine as a benchmark contender:
 * MuJoCo's mj_forward() (kinematics, collision detection, constraint
 * solve, forward acceleration) on bench/sparky_mujoco.xml, called through
 * MuJoCo's C API.
 */
#ifndef SPARKY_BENCH_EVAL_MUJOCO_H
#define SPARKY_BENCH_EVAL_MUJOCO_H

#include "bench_common.h"

#ifdef __cplusplus
extern "C" {
#endif

/** Loads the model; checks its masses against b.  Returns 0 or -1 (message
 *  on stderr). */
int bmj_open(const char *xml_path, const bench_params *b);

/** One mj_forward() at the input: joint angles, contact positions, motor
 *  torque.  *ncon gets the number of contacts found, *qacc_x the base's
 *  acceleration in x.  Returns 0 when every qacc is finite, else -1. */
int bmj_eval(const bench_input *in, int *ncon, double *qacc_x);

/** ns per mj_forward() over reps passes of the n inputs (setting the state
 *  is inside the timed loop, as it is part of a call). */
double bmj_time_ns(const bench_input *in, size_t n, size_t reps, double *sink);

/** MuJoCo's version string. */
const char *bmj_version(void);

void bmj_close(void);

#ifdef __cplusplus
}
#endif

#endif
