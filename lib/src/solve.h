/* solve.h - shared between the dynamics and the envelope (internal). */
#ifndef SPARKY_SOLVE_H
#define SPARKY_SOLVE_H

#include "fixed.h"

/* Internal symbols differ between the two builds, like the public ones, so
 * both libraries can be linked into one program. */
#if SPARKY_REAL_IS_FLOAT
#define sp_constraint_bit sp_f32_constraint_bit
#define sp_evaluate sp_f32_evaluate
#define sp_evaluate_n_path sp_f32_evaluate_n_path
#endif

#if SPARKY_REAL_IS_FLOAT
#define sp_linearize_raw sp_f32_linearize_raw
#define sp_model_linearize_raw sp_f32_model_linearize_raw
#define sp_model_fill sp_f32_model_fill
#define sp_linearize_finish sp_f32_linearize_finish
#endif

/** Fill m from p: p itself when valid is 1, else the harmless parameter set
 *  (flagged SPARKY_FLAG_PARAMS).  check_bits is stored as given. */
SP_INTERNAL void sp_model_fill(sparky_model *m, const sparky_params *p, uint32_t valid,
                               uint32_t check_bits);

/** The inputs after checking: harmless values where they were bad. */
typedef struct sp_inputs {
  sparky_real theta, phi, T;
  sparky_real s;   /**< direction as -1, 0, +1 */
  uint32_t moving; /**< 1 if s is not 0 (an integer: no float compare) */
  int32_t mode;
  uint32_t bad; /**< 1 if anything was replaced (SPARKY_FLAG_INPUT) */
} sp_inputs;

/** 1 if both angles of in are inside the sin/cos domain (not NaN). */
static inline uint32_t sp_angles_ok(const sparky_input *in) {
  return sp_bounded(in->theta_rad, (sparky_real)SPARKY_TRIG_MAX_RAD) &
         sp_bounded(in->phi_rad, (sparky_real)SPARKY_TRIG_MAX_RAD);
}

/** Check an input and its enums (see INPUT CHECKING in sparky.h).  Inline:
 *  every solver starts with it. */
static inline void sp_sanitize_inputs(const sparky_input *in, sparky_direction dir,
                                      sparky_mode mode, sp_inputs *x) {
  int32_t d = (int32_t)dir;
  int32_t md = (int32_t)mode;
  uint32_t dir_ok = (uint32_t)(d >= -1) & (uint32_t)(d <= 1);
  uint32_t mode_ok = (uint32_t)(md >= 0) & (uint32_t)(md < (int32_t)SPARKY_MODE_COUNT);
  uint32_t angles_ok = sp_angles_ok(in);
  uint32_t torque_ok = sp_bounded(in->torque_Nm, (sparky_real)SPARKY_VALUE_MAX);
  uint32_t bad = (dir_ok & mode_ok & angles_ok & torque_ok) ^ 1u;
  uint32_t dir_used = sp_usel(dir_ok, (uint32_t)d, 0u);
  x->s = (sparky_real)(int32_t)dir_used;
  x->moving = (uint32_t)(dir_used != 0u);
  x->mode = (int32_t)sp_usel(mode_ok, (uint32_t)md, 0u);
  x->theta = sp_sel(angles_ok, in->theta_rad, SP_R(1.5707963267948966));
  x->phi = sp_sel(angles_ok, in->phi_rad, SP_R(0.0));
  /* Any bad input zeroes the torque too, as sparky_forward() documents. */
  x->T = sp_sel(bad ^ 1u, in->torque_Nm, SP_R(0.0));
  x->bad = bad;
}

/** sparky_model_linearize() without the final overflow sweep: for callers
 *  that check their own outputs (evaluation, range, inverse). */
SP_INTERNAL uint32_t sp_model_linearize_raw(const sparky_model *m, const sp_inputs *x,
                                            sparky_linear *lin);

/** The same from a parameter set checked on the spot. */
SP_INTERNAL uint32_t sp_linearize_raw(const sparky_params *p, const sparky_input *in,
                                      sparky_direction dir, sparky_mode mode, sparky_linear *lin);

/** The overflow sweep of sparky_linearize(): zero every coefficient and set
 *  SPARKY_FLAG_NUMERIC if any is not finite.  Returns lin->flags. */
SP_INTERNAL uint32_t sp_linearize_finish(sparky_linear *lin);

/** Flag bit of each entry of sparky_linear.constraint. */
SP_INTERNAL extern const uint32_t sp_constraint_bit[SPARKY_CONSTRAINT_COUNT];

/** Evaluate a linearisation at torque T (already sanitised) into out. */
SP_INTERNAL void sp_evaluate(const sparky_linear *lin, sparky_real T, uint32_t input_bad,
                             sparky_state *out);

/** sparky_linear_evaluate_n() by one path (batch.c): 0 the loop of single
 *  calls, 1 SSE2 lanes, 2 AVX2 lanes (as much of the array as fills them,
 *  then SSE2 lanes, then single calls).  A path the build or the CPU lacks
 *  falls back to the next lower one; *used says which ran (the highest used).
 *  For the unit tests, which check every path bit for bit against the single
 *  call. */
SP_INTERNAL uint32_t sp_evaluate_n_path(const sparky_linear *lin, const sparky_real *torque_Nm,
                                        size_t n, sparky_state *out, int path, int *used);

/** Margins within this of zero are never called violated (rounding of
 *  subnormal-sized terms). */
#define SP_TINY SP_R(1e-30)

#endif
