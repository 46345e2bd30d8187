/* eval_bare.h - Eq. 13 alone, a reference floor (see eval_bare.c). */
#ifndef SPARKY_BENCH_EVAL_BARE_H
#define SPARKY_BENCH_EVAL_BARE_H

#include "bench_common.h"

#ifdef __cplusplus
extern "C" {
#endif

/** The acceleration of Eq. 13 (m/s^2); no checks of any kind. */
double bbare_accel(const bench_params *p, const bench_input *in);

/** The nine unknowns (a, N_x, N_y, F_Wx, F_Wy, F_Lx, F_Ly, F_Ox, F_Oy; m/s^2
 *  and N) by the closed form with libm sin/cos and no checks: what the Eigen
 *  contender computes, by Eq. 13 and back-substitution.  flags = 0. */
void bbare_solve(const bench_params *p, const bench_input *in, bench_solution *sol);

/** ns per bbare_solve() over reps passes of the n inputs. */
double bbare_solve_time_ns(const bench_params *p, const bench_input *in, size_t n, size_t reps,
                           double *sink);

/** ns per bbare_accel() over reps passes of the n inputs. */
double bbare_time_ns(const bench_params *p, const bench_input *in, size_t n, size_t reps,
                     double *sink);

#ifdef __cplusplus
}
#endif

#endif
