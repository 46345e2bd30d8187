/*
 * fixed.h - branch-free building blocks of the library's hot path (internal).
 *
 * Why: every hot-path function must execute the same instructions for every
 * input, so choices are made with bit masks instead of if/?: (which a
 * compiler may turn into branches).  Comparisons yield 0/1 through setcc
 * (x86) or IT blocks (Thumb-2), neither of which is a branch.
 */
#ifndef SPARKY_FIXED_H
#define SPARKY_FIXED_H

#include <stddef.h>

#include "sparky/sparky.h"

#if SPARKY_REAL_IS_FLOAT
typedef uint32_t sp_bits;
#define SP_SIGN_MASK ((sp_bits)0x80000000u)
#define SP_EXP_MASK ((sp_bits)0x7f800000u)
#define SP_EPS 1.1920928955078125e-07f
#define SP_R(x) ((sparky_real)(x##f))
#else
typedef uint64_t sp_bits;
#define SP_SIGN_MASK ((sp_bits)0x8000000000000000u)
#define SP_EXP_MASK ((sp_bits)0x7ff0000000000000u)
#define SP_EPS 2.220446049250313e-16
#define SP_R(x) ((sparky_real)(x))
#endif

/** Relative rounding tolerance when deciding that a margin is violated. */
#define SP_TOL (SP_R(64.0) * SP_EPS)

static inline sp_bits sp_to_bits(sparky_real x) {
  union {
    sparky_real r;
    sp_bits b;
  } u;
  u.r = x;
  return u.b;
}

static inline sparky_real sp_from_bits(sp_bits b) {
  union {
    sparky_real r;
    sp_bits b;
  } u;
  u.b = b;
  return u.r;
}

/** All ones if c (0 or 1) is 1, else zero. */
static inline sp_bits sp_mask(uint32_t c) { return (sp_bits)0 - (sp_bits)(c & 1u); }

/* On Thumb-2 with an FPU (the Cortex-M4F) a choice is an IT block with a
 * conditional VMOV: one predicated instruction, where the mask form costs
 * two moves between register files and three logic operations.  Written in
 * assembly because a compiler may turn a C conditional into a branch (gcc
 * does).  Elsewhere the mask form is kept. */
#if defined(__thumb2__) && defined(__ARM_FP) && SPARKY_REAL_IS_FLOAT
#define SP_NATIVE_SELECT 1
#else
#define SP_NATIVE_SELECT 0
#endif

/** c ? a : b, without a branch (c is 0 or 1). */
static inline sparky_real sp_sel(uint32_t c, sparky_real a, sparky_real b) {
#if SP_NATIVE_SELECT
  __asm__("cmp %[c], #0\n\tit ne\n\tvmovne.f32 %[b], %[a]"
          : [b] "+t"(b)
          : [c] "r"(c), [a] "t"(a)
          : "cc");
  return b;
#else
  sp_bits m = sp_mask(c);
  return sp_from_bits((sp_to_bits(a) & m) | (sp_to_bits(b) & ~m));
#endif
}

/** c ? a : b for integers. */
static inline uint32_t sp_usel(uint32_t c, uint32_t a, uint32_t b) {
  uint32_t m = 0u - (c & 1u);
  return (a & m) | (b & ~m);
}

/** bit if c else 0. */
static inline uint32_t sp_bit_if(uint32_t c, uint32_t bit) { return (0u - (c & 1u)) & bit; }

/* |x|: GCC and Clang turn the builtin into one instruction that clears the
 * sign bit (VABS on the Cortex-M4F, ANDPD with a constant on x86-64), where
 * the bit form moves the value to the integer registers and back. */
static inline sparky_real sp_abs(sparky_real x) {
#if defined(__GNUC__) && SPARKY_REAL_IS_FLOAT
  return __builtin_fabsf(x);
#elif defined(__GNUC__)
  return __builtin_fabs(x);
#else
  return sp_from_bits(sp_to_bits(x) & ~SP_SIGN_MASK);
#endif
}

/** 1 if x is neither NaN nor infinite. */
static inline uint32_t sp_finite(sparky_real x) {
  return (uint32_t)((sp_to_bits(x) & SP_EXP_MASK) != SP_EXP_MASK);
}

/** 1 if x is finite and |x| <= lim (lim finite): one compare, as it is false
 *  for NaN and for infinities. */
static inline uint32_t sp_bounded(sparky_real x, sparky_real lim) {
  return (uint32_t)(sp_abs(x) <= lim);
}

#define SP_SIGN_SHIFT ((unsigned)(sizeof(sp_bits) * 8u - 1u))

/** 1 if x < 0 (not -0), decided on the bits: integer tests never feed a
 *  branch, where a compiler may join floating-point compares with one. */
static inline uint32_t sp_neg(sparky_real x) {
  /* sign set and magnitude nonzero: the patterns above that of -0 */
  return (uint32_t)(sp_to_bits(x) > SP_SIGN_MASK);
}

/** 1 if x > 0, decided on the bits. */
static inline uint32_t sp_pos(sparky_real x) {
  /* sign clear and nonzero: the patterns 1 .. SP_SIGN_MASK - 1 (one compare) */
  return (uint32_t)(sp_to_bits(x) - 1u < SP_SIGN_MASK - 1u);
}

static inline uint32_t sp_gt(sparky_real a, sparky_real b) { return (uint32_t)(a > b); }
static inline uint32_t sp_lt(sparky_real a, sparky_real b) { return (uint32_t)(a < b); }
#if SP_NATIVE_SELECT
/* a > b ? a : b and a < b ? a : b; GT and MI are false for unordered
 * operands, so a NaN gives b, as in the mask form.  "vfpcc" (the FPSCR flags
 * VCMP sets) must be declared clobbered: without it gcc scheduled this
 * between one of its own VCMPs and the VMRS that reads it, and
 * sparky_push_pull computed the wrong envelope on the MCU (caught by
 * make firmware-test). */
static inline sparky_real sp_max(sparky_real a, sparky_real b) {
  __asm__("vcmp.f32 %[a], %[b]\n\tvmrs APSR_nzcv, fpscr\n\tit gt\n\tvmovgt.f32 %[b], %[a]"
          : [b] "+t"(b)
          : [a] "t"(a)
          : "cc", "vfpcc");
  return b;
}
static inline sparky_real sp_min(sparky_real a, sparky_real b) {
  __asm__("vcmp.f32 %[a], %[b]\n\tvmrs APSR_nzcv, fpscr\n\tit mi\n\tvmovmi.f32 %[b], %[a]"
          : [b] "+t"(b)
          : [a] "t"(a)
          : "cc", "vfpcc");
  return b;
}
#elif defined(__SSE2__) && defined(__GNUC__)
/* x86-64: MAXSD/MINSD (MAXSS/MINSS) compute exactly a > b ? a : b and
 * a < b ? a : b, the second operand for unordered ones, and GCC emits them
 * for these expressions; make fixed-cost checks that no branch came out. */
static inline sparky_real sp_max(sparky_real a, sparky_real b) { return a > b ? a : b; }
static inline sparky_real sp_min(sparky_real a, sparky_real b) { return a < b ? a : b; }
#else
static inline sparky_real sp_max(sparky_real a, sparky_real b) { return sp_sel(sp_gt(a, b), a, b); }
static inline sparky_real sp_min(sparky_real a, sparky_real b) { return sp_sel(sp_lt(a, b), a, b); }
#endif

/** bit << k if m + tol < 0, read off the sign bit (tol > 0, so the sum is
 *  never -0): three integer instructions where a compare costs five. */
static inline uint32_t sp_below_bit(sparky_real m, sparky_real tol, unsigned k) {
  return (uint32_t)(sp_to_bits(m + tol) >> SP_SIGN_SHIFT) << k;
}

/** num / den if |den| > lim, else 0 (also for a NaN den); lim > 0.  On the
 *  Cortex-M4F one compare feeds both choices (the divisor 1 for the
 *  division that is not wanted, and the zero), where the C form computes the
 *  condition into a register and tests it twice. */
static inline sparky_real sp_ratio_or_zero(sparky_real num, sparky_real den, sparky_real lim) {
#if SP_NATIVE_SELECT
  sparky_real q;
  sparky_real one = 1.0f, zero = 0.0f;
  /* LE is "not GT", true for unordered operands as well */
  __asm__("vcmp.f32 %[a], %[lim]\n\tvmrs APSR_nzcv, fpscr\n\tit le\n\tvmovle.f32 %[d], %[one]\n\t"
          "vdiv.f32 %[q], %[n], %[d]\n\tit le\n\tvmovle.f32 %[q], %[zero]"
          : [q] "=&t"(q), [d] "+&t"(den)
          : [a] "t"(sp_abs(den)), [lim] "t"(lim), [n] "t"(num), [one] "t"(one), [zero] "t"(zero)
          : "cc", "vfpcc");
  return q;
#else
  uint32_t ok = sp_gt(sp_abs(den), lim);
  return sp_sel(ok, num / sp_sel(ok, den, SP_R(1.0)), SP_R(0.0));
#endif
}

/** Replace a, b, x, y by 0 if c is 1.  On the Cortex-M4F one IT block of
 *  four predicated moves. */
static inline void sp_zero4_if(uint32_t c, sparky_real *a, sparky_real *b, sparky_real *x,
                               sparky_real *y) {
#if SP_NATIVE_SELECT
  sparky_real z = 0.0f;
  __asm__("cmp %[c], #0\n\titttt ne\n\tvmovne.f32 %[a], %[z]\n\tvmovne.f32 %[b], %[z]\n\t"
          "vmovne.f32 %[x], %[z]\n\tvmovne.f32 %[y], %[z]"
          : [a] "+t"(*a), [b] "+t"(*b), [x] "+t"(*x), [y] "+t"(*y)
          : [c] "r"(c), [z] "t"(z)
          : "cc");
#else
  /* +0 is all zero bits: clearing is one AND with the inverted mask. */
  sp_bits keep = ~sp_mask(c);
  *a = sp_from_bits(sp_to_bits(*a) & keep);
  *b = sp_from_bits(sp_to_bits(*b) & keep);
  *x = sp_from_bits(sp_to_bits(*x) & keep);
  *y = sp_from_bits(sp_to_bits(*y) & keep);
#endif
}

/** Store +0 into *a, *b, *x and *y if c is 1, leave them otherwise.  On the
 *  Cortex-M4F one IT block of four predicated stores (no loads): clearing a
 *  structure already in memory costs one instruction a word. */
static inline void sp_clear4_if(uint32_t c, sparky_real *a, sparky_real *b, sparky_real *x,
                                sparky_real *y) {
#if SP_NATIVE_SELECT
  /* "+m": the words are kept when c is 0, so earlier stores to them live. */
  __asm__("cmp %[c], #0\n\titttt ne\n\tstrne %[z], %[a]\n\tstrne %[z], %[b]\n\t"
          "strne %[z], %[x]\n\tstrne %[z], %[y]"
          : [a] "+m"(*a), [b] "+m"(*b), [x] "+m"(*x), [y] "+m"(*y)
          : [c] "r"(c), [z] "r"(0u)
          : "cc");
#else
  sp_bits keep = ~sp_mask(c);
  *a = sp_from_bits(sp_to_bits(*a) & keep);
  *b = sp_from_bits(sp_to_bits(*b) & keep);
  *x = sp_from_bits(sp_to_bits(*x) & keep);
  *y = sp_from_bits(sp_to_bits(*y) & keep);
#endif
}

#if SPARKY_REAL_IS_FLOAT
#define sp_params_ok sp_f32_params_ok
#endif

/** Internal functions shared between the library's files: not exported from
 *  the shared library. */
#if defined(__GNUC__)
#define SP_INTERNAL __attribute__((visibility("hidden")))
#else
#define SP_INTERNAL
#endif

/** For the one-source solve (equations.h), compiled into its caller: gcc
 *  would otherwise call it from the float build, spilling what is live. */
#if defined(__GNUC__)
#define SP_ALWAYS_INLINE inline __attribute__((always_inline))
#else
#define SP_ALWAYS_INLINE inline
#endif

/** 1 if sparky_params_check(p) would return 0; cheaper (params.c). */
SP_INTERNAL uint32_t sp_params_ok(const sparky_params *p);

#endif /* SPARKY_FIXED_H */
