/*
 * batch_lanes.h - the lane operations of one SIMD width, and
 * evaluate_lanes.h compiled for it (internal).
 *
 * No include guard: batch.c includes this once per vector width, after
 * defining
 *   SP_VBYTES          16 (SSE2) or 32 (AVX2): bytes per register
 *   SP_VN(x)           x with the width's suffix (every name defined here)
 *   SP_VLOAD(p)        unaligned load of one register of reals
 *   SP_VSET1(x)        x in every lane
 *   SP_VSET1I(x)       the integer x in every lane (64-bit lanes in double,
 *                      32-bit in float)
 *   SP_VMIN(a, b), SP_VMAX(a, b)   MINPD/MAXPD (MINPS/MAXPS) of the width:
 *                      exactly a < b ? a : b and a > b ? a : b, the second
 *                      operand when either is NaN, as sp_min/sp_max on x86
 * and SP_VLANES, the lanes per register.  It defines the enum constant
 * SP_VN(sp_lanes) = SP_VLANES and undefines all of these parameters at its
 * end, ready for the next width.  See batch.c for why each operation is the
 * scalar one of fixed.h bit for bit.
 */

#define vreal SP_VN(vreal)
#define vint SP_VN(vint)
#define vand SP_VN(vand)
#define vsel SP_VN(vsel)
#define vabs SP_VN(vabs)
#define vratio_or_zero SP_VN(vratio_or_zero)
#define vzero4_if SP_VN(vzero4_if)
#define evaluate_lanes SP_VN(evaluate_lanes)

#if SPARKY_REAL_IS_FLOAT
typedef int32_t vint __attribute__((vector_size(SP_VBYTES)));
#else
typedef int64_t vint __attribute__((vector_size(SP_VBYTES)));
#endif
typedef sparky_real vreal __attribute__((vector_size(SP_VBYTES)));

/* The bits of x where m is all ones, +0 (all zero bits) elsewhere. */
static inline vreal vand(vreal x, vint m) { return (vreal)((vint)x & m); }

/* m ? a : b per lane (sp_sel). */
static inline vreal vsel(vint m, vreal a, vreal b) {
  return (vreal)(((vint)a & m) | ((vint)b & ~m));
}

/* |x|: the sign bit cleared (sp_abs). */
static inline vreal vabs(vreal x) { return vand(x, (vint)SP_VSET1I(~SP_SIGN_MASK)); }

/* num / den where |den| > lim, else 0 (sp_ratio_or_zero). */
static inline vreal vratio_or_zero(vreal num, vreal den, vreal lim) {
  vint ok = (vint)(vabs(den) > lim);
  return vand(num / vsel(ok, den, (vreal)SP_VSET1(SP_R(1.0))), ok);
}

/* +0 into *a, *b, *x and *y where m (sp_zero4_if). */
static inline void vzero4_if(vint m, vreal *a, vreal *b, vreal *x, vreal *y) {
  *a = vand(*a, ~m);
  *b = vand(*b, ~m);
  *x = vand(*x, ~m);
  *y = vand(*y, ~m);
}

#define SP_LN(x) SP_VN(x)
#define sp_lreal vreal
#define sp_lmask vint
#define sp_lbits vint
#define SP_LSET1(x) ((vreal)SP_VSET1(x))
#define SP_LBITS(x) ((vint)SP_VSET1I(x))
#define SP_LMASK1(c) ((vint)SP_VSET1I(-(int32_t)(c)))
#define SP_LNOT(m) (~(m))
#define SP_LLT(a, b) ((vint)((a) < (b)))
#define SP_LIS_ZERO(x) ((vint)((x) == (vreal)SP_VSET1(SP_R(0.0))))
#define SP_LBIT_IF(m, b) ((m) & (b))
#define SP_LUSEL(m, a, b) (((a) & (m)) | ((b) & ~(m)))
#define SP_LSEL(m, a, b) vsel(m, a, b)
#define SP_LABS(x) vabs(x)
#define SP_LMIN(a, b) ((vreal)SP_VMIN(a, b))
#define SP_LMAX(a, b) ((vreal)SP_VMAX(a, b))
#define SP_LRATIO_OR_ZERO(n, d, lim) vratio_or_zero(n, d, lim)
#define SP_LZERO4_IF(m, a, b, x, y) vzero4_if(m, a, b, x, y)
#define SP_LBOUNDED(x, lim) ((vint)(vabs(x) <= (lim)))
/* The lanes into the array of structures, one field at a time, lanes
 * written out (a loop over them came out as a loop). */
#define SP_PUT2(o, f, x, k) ((o)[(k)].f = (x)[(k)], (o)[(k) + 1].f = (x)[(k) + 1])
#define SP_PUT4(o, f, x, k) (SP_PUT2(o, f, x, k), SP_PUT2(o, f, x, (k) + 2))
#if SP_VLANES == 8
#define SP_LPUT(o, f, x) (SP_PUT4(o, f, x, 0), SP_PUT4(o, f, x, 4))
#elif SP_VLANES == 4
#define SP_LPUT(o, f, x) SP_PUT4(o, f, x, 0)
#else
#define SP_LPUT(o, f, x) SP_PUT2(o, f, x, 0)
#endif
#define SP_LPUT_FLAGS(o, x)                                                                        \
  do {                                                                                             \
    for (int k_ = 0; k_ < SP_VLANES; ++k_)                                                         \
      (o)[k_].flags = (uint32_t)(x)[k_];                                                           \
  } while (0)
#include "evaluate_lanes.h"
#undef SP_PUT4
#undef SP_PUT2

/* sparky_linear_evaluate() at the SP_VLANES torques t[0..] into out[0..];
 * returns the OR of their flags. */
static inline uint32_t evaluate_lanes(const sparky_linear *restrict lin,
                                      const sparky_real *restrict t, sparky_state *restrict out) {
  vreal T = (vreal)SP_VLOAD(t);
  vint ok = SP_VN(sp_torque_ok)(lin, T);
  SP_VN(sp_evaluate_lanes)(lin, vsel(ok, T, (vreal)SP_VSET1(SP_R(0.0))), ~ok, out);
  uint32_t all = 0u;
  for (int k = 0; k < SP_VLANES; ++k)
    all |= out[k].flags;
  return all;
}

#undef vreal
#undef vint
#undef vand
#undef vsel
#undef vabs
#undef vratio_or_zero
#undef vzero4_if
#undef evaluate_lanes

enum { SP_VN(sp_lanes) = SP_VLANES };
#undef SP_VBYTES
#undef SP_VN
#undef SP_VLANES
#undef SP_VLOAD
#undef SP_VSET1
#undef SP_VSET1I
#undef SP_VMIN
#undef SP_VMAX
