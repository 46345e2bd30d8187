/*
 * bench_common.h - pieces shared by the benchmark programs (bench/ only).
 *
 * The benchmarks compare the library with other ways of computing the same
 * thing, so they keep the model's parameters and inputs in plain doubles
 * (bench_params, bench_input) and convert them once, outside the timed
 * loops, to whatever each contender takes.
 */
#ifndef SPARKY_BENCH_COMMON_H
#define SPARKY_BENCH_COMMON_H

#include <stddef.h>
#include <stdint.h>

#ifdef __cplusplus
extern "C" {
#endif

/** The physical parameters in SI units, keys as in data/sparky.params. */
typedef struct bench_params {
  double m1, m2, M, r1, r2, l2, mu3, g, e_x, e_y, l_L, mu_w, mu_L, T_max, eq6_inertia;
} bench_params;

/** Reads a parameter file (key = value, '#' comments) with libinih.  Every
 *  one of the 15 keys must appear exactly once and parse as a finite number.
 *  Returns 0 on success; otherwise prints the reason to stderr and returns -1. */
int bench_load_params(const char *path, bench_params *p);

/** One evaluation's inputs: angles in rad, torque in N*m, direction -1/0/+1,
 *  mode as sparky_mode. */
typedef struct bench_input {
  double theta_rad, phi_rad, torque_Nm;
  int dir, mode;
} bench_input;

/** Indices of the unknowns in bench_solution.x: the nine unknowns of Eqs. 1-8
 *  with Coulomb friction. */
enum { BX_A, BX_NX, BX_NY, BX_FWX, BX_FWY, BX_FLX, BX_FLY, BX_FOX, BX_FOY, BX_COUNT };

typedef struct bench_solution {
  double x[BX_COUNT];
  uint32_t flags; /**< the library's flags (0 for the other contenders) */
} bench_solution;

/** n deterministic, physically ordinary inputs (theta in [1.1, 1.4] rad, phi in
 *  [-0.1, 0.2] rad, T in [-20, 20] N*m, push mode, mostly moving forward, some
 *  backward and some at rest), from a fixed-seed generator. */
void bench_make_inputs(bench_input *in, size_t n, uint64_t seed);

/** This thread's CPU time in nanoseconds (CLOCK_THREAD_CPUTIME_ID): time
 *  spent waiting for a core on a busy machine is left out.  Exits on error. */
double bench_now_ns(void);

/** Median of n values (sorts v in place); n >= 1. */
double bench_median(double *v, size_t n);

#ifdef __cplusplus
}
#endif

#endif
