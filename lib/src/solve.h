/* solve.h - shared between the dynamics and the envelope (internal). */
#ifndef SPARKY_SOLVE_H
#define SPARKY_SOLVE_H

#include "fixed.h"

/** Flag bit of each entry of sparky_linear.constraint. */
extern const uint32_t sp_constraint_bit[SPARKY_CONSTRAINT_COUNT];

/** Evaluate a linearisation at torque T (already sanitised) into out. */
void sp_evaluate(const sparky_linear *lin, sparky_real T, uint32_t input_bad, sparky_state *out);

/** 1 if constraint c is violated at T beyond rounding. */
static inline uint32_t sp_violated(sparky_affine c, sparky_real T) {
  sparky_real m = c.c0 + c.c1 * T;
  sparky_real scale = sp_abs(c.c0) + sp_abs(c.c1 * T);
  return sp_lt(m, -SP_TOL * scale);
}

static inline sparky_real sp_affine_at(sparky_affine c, sparky_real T) { return c.c0 + c.c1 * T; }

#endif
