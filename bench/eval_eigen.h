/*
 * eval_eigen.h - the generic alternative: assemble the 9x9 Newton-Euler
 * system (Eqs. 1-8 plus Coulomb friction, or a = 0 at rest) and solve it with
 * Eigen's PartialPivLU, as a user without the closed form would.  The
 * assembly (including std::sin/std::cos) is part of the timed cost.
 */
#ifndef SPARKY_BENCH_EVAL_EIGEN_H
#define SPARKY_BENCH_EVAL_EIGEN_H

#include "bench_common.h"

/** One dense solve in double (_d) or float (_f), result in double. */
void beigen_solve_d(const bench_params *b, const bench_input *in, bench_solution *sol);
void beigen_solve_f(const bench_params *b, const bench_input *in, bench_solution *sol);

/** ns per solve over reps passes of the n inputs (first unknown summed into *sink). */
double beigen_time_ns_d(const bench_params *b, const bench_input *in, size_t n, size_t reps,
                        double *sink);
double beigen_time_ns_f(const bench_params *b, const bench_input *in, size_t n, size_t reps,
                        double *sink);

#endif
