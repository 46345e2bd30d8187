/*
 * batch.c - sparky_linear_evaluate_n(): one linearisation at many torques.
 *
 * Why a function of its own: a sweep with torque as the inner axis evaluates
 * one sparky_linear at every torque of a row, and sp_evaluate() is about 340
 * scalar instructions of straight-line arithmetic per torque.  The same
 * operations on SIMD lanes evaluate several torques for about the price of
 * one: two doubles or four floats per SSE2 register (every x86-64), four
 * doubles or eight floats per AVX2 register where the CPU has AVX2 (asked
 * with __builtin_cpu_supports on each call: no state kept here).
 *
 * The lane code is sp_evaluate()'s own: evaluate_lanes.h, written once over
 * a lane type, compiled for one lane in dynamics.c and here, through
 * batch_lanes.h, once per register width.  Each lane performs the scalar
 * operations in the same order on the same operands: IEEE addition,
 * multiplication and division are exact per lane (the library is built with
 * -ffp-contract=off, and the AVX2 code is not allowed FMA, so nothing is
 * fused), the compares become lane masks, and sp_sel, sp_abs, sp_min and
 * sp_max become the mask operations (or MINPD/MAXPD, which compute exactly
 * the scalar a < b ? a : b and a > b ? a : b, the second operand for a NaN)
 * with the same results.  Each out[k] is therefore sparky_linear_evaluate()'s
 * bit for bit, on every path; tests/unit/test_model.c checks each path
 * (sp_evaluate_n_path).
 *
 * Without SSE2 (the Cortex-M4F, whose FPU has no vector unit) the function
 * is the plain loop over sparky_linear_evaluate().
 */
#include "solve.h"

#if defined(__GNUC__) && defined(__SSE2__)
#define SP_BATCH_SSE2 1
#else
#define SP_BATCH_SSE2 0
#endif
/* AVX2 through the target attribute, for 64-bit x86 with gcc or clang. */
#if SP_BATCH_SSE2 && defined(__x86_64__)
#define SP_BATCH_AVX2 1
#else
#define SP_BATCH_AVX2 0
#endif

#if SP_BATCH_SSE2
#include <immintrin.h>

/* --- SSE2: 16-byte registers ---------------------------------------------- */
#define SP_VBYTES 16
#define SP_VN(x) x##_sse2
#if SPARKY_REAL_IS_FLOAT
#define SP_VLANES 4
#define SP_VLOAD(p) _mm_loadu_ps(p)
#define SP_VSET1(x) _mm_set1_ps(x)
#define SP_VSET1I(x) _mm_set1_epi32((int32_t)(x))
#define SP_VMIN(a, b) _mm_min_ps((__m128)(a), (__m128)(b))
#define SP_VMAX(a, b) _mm_max_ps((__m128)(a), (__m128)(b))
#else
#define SP_VLANES 2
#define SP_VLOAD(p) _mm_loadu_pd(p)
#define SP_VSET1(x) _mm_set1_pd(x)
#define SP_VSET1I(x) _mm_set1_epi64x((int64_t)(x))
#define SP_VMIN(a, b) _mm_min_pd((__m128d)(a), (__m128d)(b))
#define SP_VMAX(a, b) _mm_max_pd((__m128d)(a), (__m128d)(b))
#endif
#include "batch_lanes.h"
#endif /* SP_BATCH_SSE2 */

#if SP_BATCH_AVX2
/* --- AVX2: 32-byte registers, compiled for AVX2 whatever the build's -m
 * flags (and called only where the CPU has it) -------------------------- */
#if defined(__clang__)
#pragma clang attribute push(__attribute__((target("avx2"))), apply_to = function)
#else
#pragma GCC push_options
#pragma GCC target("avx2")
#endif
#define SP_VBYTES 32
#define SP_VN(x) x##_avx2
#if SPARKY_REAL_IS_FLOAT
#define SP_VLANES 8
#define SP_VLOAD(p) _mm256_loadu_ps(p)
#define SP_VSET1(x) _mm256_set1_ps(x)
#define SP_VSET1I(x) _mm256_set1_epi32((int32_t)(x))
#define SP_VMIN(a, b) _mm256_min_ps((__m256)(a), (__m256)(b))
#define SP_VMAX(a, b) _mm256_max_ps((__m256)(a), (__m256)(b))
#else
#define SP_VLANES 4
#define SP_VLOAD(p) _mm256_loadu_pd(p)
#define SP_VSET1(x) _mm256_set1_pd(x)
#define SP_VSET1I(x) _mm256_set1_epi64x((int64_t)(x))
#define SP_VMIN(a, b) _mm256_min_pd((__m256d)(a), (__m256d)(b))
#define SP_VMAX(a, b) _mm256_max_pd((__m256d)(a), (__m256d)(b))
#endif
#include "batch_lanes.h"

/* As many torques as fill whole AVX2 registers; *done says how many. */
static uint32_t evaluate_n_avx2(const sparky_linear *lin, const sparky_real *torque_Nm, size_t n,
                                sparky_state *out, size_t *done) {
  uint32_t all = 0u;
  size_t k = 0;
  for (; n - k >= sp_lanes_avx2; k += sp_lanes_avx2)
    all |= evaluate_lanes_avx2(lin, &torque_Nm[k], &out[k]);
  *done = k;
  return all;
}
#if defined(__clang__)
#pragma clang attribute pop
#else
#pragma GCC pop_options
#endif
#endif /* SP_BATCH_AVX2 */

uint32_t sp_evaluate_n_path(const sparky_linear *lin, const sparky_real *torque_Nm, size_t n,
                            sparky_state *out, int path, int *used) {
  uint32_t all = 0u;
  size_t k = 0;
  int took = 0;
#if SP_BATCH_AVX2
  /* __builtin_cpu_init: needed only before the constructors have run (a
   * call from another constructor); cheap after.  The support check covers
   * the OS's saving of the registers too. */
  __builtin_cpu_init();
  if (path >= 2 && __builtin_cpu_supports("avx2")) {
    all |= evaluate_n_avx2(lin, torque_Nm, n, out, &k);
    took = 2;
  }
#endif
#if SP_BATCH_SSE2
  if (path >= 1) {
    for (; n - k >= sp_lanes_sse2; k += sp_lanes_sse2)
      all |= evaluate_lanes_sse2(lin, &torque_Nm[k], &out[k]);
    took = took > 0 ? took : 1;
  }
#else
  (void)path;
#endif
  for (; k < n; ++k)
    all |= sparky_linear_evaluate(lin, torque_Nm[k], &out[k]);
  *used = took;
  return all;
}

uint32_t sparky_linear_evaluate_n(const sparky_linear *lin, const sparky_real *torque_Nm, size_t n,
                                  sparky_state *out) {
  int used;
  return sp_evaluate_n_path(lin, torque_Nm, n, out, 2, &used);
}
