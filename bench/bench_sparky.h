/*
 * bench_sparky.h - the library's closed form wrapped for the benchmarks;
 * _d: libsparky (double), _f: libsparky_f32 (float).  See eval_sparky.c.
 */
#ifndef SPARKY_BENCH_SPARKY_H
#define SPARKY_BENCH_SPARKY_H

#include "bench_common.h"

#ifdef __cplusplus
extern "C" {
#endif

/** 1 when the library accepts the parameters (sparky_params_validate). */
int bsp_params_ok_d(const bench_params *b);
int bsp_params_ok_f(const bench_params *b);

/** One sparky_forward() call, its nine unknowns in double. */
void bsp_solve_d(const bench_params *b, const bench_input *in, bench_solution *sol);
void bsp_solve_f(const bench_params *b, const bench_input *in, bench_solution *sol);

/** Times reps passes of sparky_forward() over the n inputs; returns ns per
 *  call (-1 on allocation failure).  The accelerations are summed into *sink
 *  so that the calls cannot be optimised away. */
double bsp_time_ns_d(const bench_params *b, const bench_input *in, size_t n, size_t reps,
                     double *sink);
double bsp_time_ns_f(const bench_params *b, const bench_input *in, size_t n, size_t reps,
                     double *sink);

/** The same through a sparky_model made once: sparky_model_forward(). */
void bsp_model_solve_d(const bench_params *b, const bench_input *in, bench_solution *sol);
void bsp_model_solve_f(const bench_params *b, const bench_input *in, bench_solution *sol);
double bsp_model_time_ns_d(const bench_params *b, const bench_input *in, size_t n, size_t reps,
                           double *sink);
double bsp_model_time_ns_f(const bench_params *b, const bench_input *in, size_t n, size_t reps,
                           double *sink);

/** A theta x T grid (moving forward, push mode, phi fixed) evaluated in a
 *  tight loop, inputs computed in the loop; returns ns per evaluation. */
double bsp_grid_ns_d(const bench_params *b, size_t n_theta, size_t n_torque, double *sink);
double bsp_grid_ns_f(const bench_params *b, size_t n_theta, size_t n_torque, double *sink);

#ifdef __cplusplus
}
#endif

#endif
