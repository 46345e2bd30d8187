/* eval_bare.h - Eq. 13 alone, a reference floor (see eval_bare.c). */
#ifndef SPARKY_BENCH_EVAL_BARE_H
#define SPARKY_BENCH_EVAL_BARE_H

#include "bench_common.h"

#ifdef __cplusplus
extern "C" {
#endif

/** The acceleration of Eq. 13 (m/s^2); no checks of any kind. */
double bbare_accel(const bench_params *p, const bench_input *in);

/** ns per bbare_accel() over reps passes of the n inputs. */
double bbare_time_ns(const bench_params *p, const bench_input *in, size_t n, size_t reps,
                     double *sink);

#ifdef __cplusplus
}
#endif

#endif
