/* solve.h - shared between the dynamics and the envelope (internal). */
#ifndef SPARKY_SOLVE_H
#define SPARKY_SOLVE_H

#include "fixed.h"

/* Internal symbols differ between the two builds, like the public ones, so
 * both libraries can be linked into one program. */
#if SPARKY_REAL_IS_FLOAT
#define sp_constraint_bit sp_f32_constraint_bit
#define sp_evaluate sp_f32_evaluate
#endif

#if SPARKY_REAL_IS_FLOAT
#define sp_linearize_raw sp_f32_linearize_raw
#endif

/** sparky_linearize() without the final overflow sweep: for callers that
 *  check their own outputs (evaluation, range, inverse). */
SP_INTERNAL uint32_t sp_linearize_raw(const sparky_params *p, const sparky_input *in, sparky_direction dir,
                          sparky_mode mode, sparky_linear *lin);

/** Flag bit of each entry of sparky_linear.constraint. */
SP_INTERNAL extern const uint32_t sp_constraint_bit[SPARKY_CONSTRAINT_COUNT];

/** Evaluate a linearisation at torque T (already sanitised) into out. */
SP_INTERNAL void sp_evaluate(const sparky_linear *lin, sparky_real T, uint32_t input_bad, sparky_state *out);

/** Margins within this of zero are never called violated (rounding of
 *  subnormal-sized terms). */
#define SP_TINY SP_R(1e-30)

/** 1 if constraint c is violated at T beyond rounding: the margin is below
 *  -(SP_TOL times its largest term + SP_TINY).  max, not a sum, so that the
 *  tolerance cannot overflow where the margin does not. */
static inline uint32_t sp_violated(sparky_affine c, sparky_real T) {
  sparky_real m = c.c0 + c.c1 * T;
  sparky_real scale = sp_max(sp_abs(c.c0), sp_abs(c.c1 * T));
  return sp_lt(m, -(SP_TOL * scale + SP_TINY));
}

static inline sparky_real sp_affine_at(sparky_affine c, sparky_real T) { return c.c0 + c.c1 * T; }

#endif
