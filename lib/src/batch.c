/*
 * batch.c - sparky_linear_evaluate_n(): one linearisation at many torques.
 *
 * Why a function of its own: a sweep with torque as the inner axis evaluates
 * one sparky_linear at every torque of a row, and sp_evaluate() is about 340
 * scalar instructions of straight-line arithmetic per torque.  The same
 * operations on SIMD lanes (two doubles or four floats per SSE2 register)
 * evaluate several torques for about the price of one.
 *
 * The lane code repeats sparky_linear_evaluate() -> sp_evaluate()
 * (dynamics.c) operation for operation, in the same order and with the same
 * operands: IEEE addition, multiplication and division are exact per lane
 * (the library is built with -ffp-contract=off, so nothing is fused), the
 * compares become lane masks, and sp_sel, sp_abs, sp_min and sp_max become
 * the mask operations (or MINPD/MAXPD, which compute exactly the scalar
 * a < b ? a : b and a > b ? a : b, the second operand for a NaN) with the
 * same results.  Each out[k] is therefore sparky_linear_evaluate()'s bit for
 * bit; tests/unit/test_model.c checks it.  A change to sp_evaluate() must be
 * made here too.
 *
 * Without SSE2 (the Cortex-M4F, whose FPU has no vector unit) the function
 * is the plain loop over sparky_linear_evaluate().
 */
#include "solve.h"

#if defined(__GNUC__) && defined(__SSE2__)
#define SP_BATCH_SIMD 1
#else
#define SP_BATCH_SIMD 0
#endif

#if SP_BATCH_SIMD
#include <emmintrin.h>

/* One SSE2 register of reals and the mask of the same lanes. */
#if SPARKY_REAL_IS_FLOAT
#define SP_LANES 4
typedef float sp_vreal __attribute__((vector_size(16)));
typedef int32_t sp_vint __attribute__((vector_size(16)));
typedef int32_t sp_lane_int;
static inline sp_vreal vsplat(sparky_real x) { return (sp_vreal){x, x, x, x}; }
static inline sp_vint vsplati(sp_lane_int x) { return (sp_vint){x, x, x, x}; }
static inline sp_vreal vload(const sparky_real *p) { return (sp_vreal)_mm_loadu_ps(p); }
/* MINPS/MAXPS: a < b ? a : b and a > b ? a : b, as sp_min/sp_max on x86. */
static inline sp_vreal vmin(sp_vreal a, sp_vreal b) {
  return (sp_vreal)_mm_min_ps((__m128)a, (__m128)b);
}
static inline sp_vreal vmax(sp_vreal a, sp_vreal b) {
  return (sp_vreal)_mm_max_ps((__m128)a, (__m128)b);
}
#else
#define SP_LANES 2
typedef double sp_vreal __attribute__((vector_size(16)));
typedef int64_t sp_vint __attribute__((vector_size(16)));
typedef int64_t sp_lane_int;
static inline sp_vreal vsplat(sparky_real x) { return (sp_vreal){x, x}; }
static inline sp_vint vsplati(sp_lane_int x) { return (sp_vint){x, x}; }
static inline sp_vreal vload(const sparky_real *p) { return (sp_vreal)_mm_loadu_pd(p); }
/* MINPD/MAXPD: a < b ? a : b and a > b ? a : b, as sp_min/sp_max on x86. */
static inline sp_vreal vmin(sp_vreal a, sp_vreal b) {
  return (sp_vreal)_mm_min_pd((__m128d)a, (__m128d)b);
}
static inline sp_vreal vmax(sp_vreal a, sp_vreal b) {
  return (sp_vreal)_mm_max_pd((__m128d)a, (__m128d)b);
}
#endif

/* The bits of x where m is all ones, +0 (all zero bits) elsewhere. */
static inline sp_vreal vand(sp_vreal x, sp_vint m) { return (sp_vreal)((sp_vint)x & m); }

/* m ? a : b per lane (sp_sel). */
static inline sp_vreal vsel(sp_vint m, sp_vreal a, sp_vreal b) {
  return (sp_vreal)(((sp_vint)a & m) | ((sp_vint)b & ~m));
}

/* |x|: the sign bit cleared (sp_abs). */
static inline sp_vreal vabs(sp_vreal x) { return vand(x, vsplati(~(sp_lane_int)SP_SIGN_MASK)); }

/* c0 + c1 T (sp_affine_at). */
static inline sp_vreal vat(sparky_affine c, sp_vreal T) { return vsplat(c.c0) + vsplat(c.c1) * T; }

/* The margin of constraint i at T; its bit ORed into *flags where it is
 * violated beyond rounding (sp_violated): m < -(SP_TOL max(|c0|, |c1 T|) +
 * SP_TINY).  The limit is computed as (-SP_TOL) scale + (-SP_TINY), one
 * instruction less and the same number: rounding to nearest is symmetric,
 * so negating the operands negates the result exactly. */
static inline sp_vreal vmargin(const sparky_linear *lin, int i, sp_vreal T, sp_vint *flags) {
  sparky_affine c = lin->constraint[i];
  sp_vreal c1T = vsplat(c.c1) * T;
  sp_vreal m = vsplat(c.c0) + c1T;
  sp_vreal scale = vmax(vabs(vsplat(c.c0)), vabs(c1T));
  sp_vreal lim = vsplat(-SP_TOL) * scale + vsplat(-SP_TINY);
  *flags |= (sp_vint)(m < lim) & vsplati((sp_lane_int)sp_constraint_bit[i]);
  return m;
}

/* sparky_linear_evaluate() at the SP_LANES torques t[0..] into out[0..];
 * returns the OR of their flags. */
static inline uint32_t evaluate_lanes(const sparky_linear *restrict lin,
                                      const sparky_real *restrict t, sparky_state *restrict out) {
  sp_vreal T = vload(t);
  /* With any bad input the torque is 0 (sparky_linear_evaluate). */
  sp_vint lin_ok = vsplati(-(sp_lane_int)((lin->flags & SPARKY_FLAG_INPUT) == 0u));
  sp_vint ok = (sp_vint)(vabs(T) <= vsplat((sparky_real)SPARKY_VALUE_MAX)) & lin_ok;
  T = vand(T, ok);

  sp_vreal a = vat(lin->a, T);
  sp_vreal N_x = vat(lin->N_x, T);
  sp_vreal N_y = vat(lin->N_y, T);
  sp_vreal F_Wx = vat(lin->F_Wx, T);
  sp_vreal F_Wy = vat(lin->F_Wy, T);
  sp_vreal F_Lx = vat(lin->F_Lx, T);
  sp_vreal F_Ly = vat(lin->F_Ly, T);
  sp_vreal F_Ox = vat(lin->F_Ox, T);
  sp_vreal F_Oy = vat(lin->F_Oy, T);

  sp_vreal m_L = vat(lin->tip_moment, T);
  sp_vint has_floor = (sp_vint)(vabs(F_Oy) > vsplat(SP_R(1e-30)));
  sp_vreal x_p = vand(m_L / vsel(has_floor, F_Oy, vsplat(SP_R(1.0))), has_floor);

  sp_vint flags =
      vsplati((sp_lane_int)lin->flags) | (~ok & vsplati((sp_lane_int)SPARKY_FLAG_INPUT));
  sp_vreal floor_N = vmargin(lin, 0, T, &flags);
  sp_vreal contact_N = vmargin(lin, 1, T, &flags);
  sp_vreal dir_a = vmargin(lin, 2, T, &flags);
  sp_vreal contact_dir_N = vmin(dir_a, vmargin(lin, 3, T, &flags));
  sp_vreal tip_front_Nm = vmargin(lin, 4, T, &flags);
  sp_vreal tip_back_Nm = vmargin(lin, 5, T, &flags);
  sp_vreal slip_a = vmargin(lin, 6, T, &flags);
  sp_vreal slip_N = vmin(slip_a, vmargin(lin, 7, T, &flags));
  sp_vreal torque_a = vmargin(lin, 8, T, &flags);
  sp_vreal torque_Nm = vmin(torque_a, vmargin(lin, 9, T, &flags));
  sp_vreal stick_a = vmargin(lin, 10, T, &flags);
  sp_vreal stick_N = vmin(stick_a, vmargin(lin, 11, T, &flags));
  sp_vreal geometry = vsplat(lin->geometry_margin);
  sp_vreal wellposed = vsplat(lin->wellposed_margin);

  /* sp_outputs_finite(): x * 0 is NaN exactly for a NaN or infinite x. */
  sp_vreal z = vsplat(SP_R(0.0));
  z += a * z + N_x * z + N_y * z + F_Wx * z + F_Wy * z;
  z += F_Lx * z + F_Ly * z + F_Ox * z + F_Oy * z + x_p * z;
  z += floor_N * z + contact_N * z + contact_dir_N * z + tip_front_Nm * z;
  z += tip_back_Nm * z + slip_N * z + torque_Nm * z + stick_N * z;
  z += geometry * z + wellposed * z;
  sp_vint keep = (sp_vint)(z == vsplat(SP_R(0.0))); /* sp_zero_outputs() where not */
  flags |= ~keep & vsplati((sp_lane_int)SPARKY_FLAG_NUMERIC);

  a = vand(a, keep);
  N_x = vand(N_x, keep);
  N_y = vand(N_y, keep);
  F_Wx = vand(F_Wx, keep);
  F_Wy = vand(F_Wy, keep);
  F_Lx = vand(F_Lx, keep);
  F_Ly = vand(F_Ly, keep);
  F_Ox = vand(F_Ox, keep);
  F_Oy = vand(F_Oy, keep);
  x_p = vand(x_p, keep);
  floor_N = vand(floor_N, keep);
  contact_N = vand(contact_N, keep);
  contact_dir_N = vand(contact_dir_N, keep);
  tip_front_Nm = vand(tip_front_Nm, keep);
  tip_back_Nm = vand(tip_back_Nm, keep);
  slip_N = vand(slip_N, keep);
  torque_Nm = vand(torque_Nm, keep);
  stick_N = vand(stick_N, keep);
  geometry = vand(geometry, keep);
  wellposed = vand(wellposed, keep);

  /* The lanes into the array of structures, one field at a time (the
   * double build stores the two lanes with MOVLPD/MOVHPD from the register). */
  sp_vreal h = vsplat(lin->h_L_m);
#if SP_LANES == 4
#define SP_PUT(field, x)                                                                           \
  (out[0].field = (x)[0], out[1].field = (x)[1], out[2].field = (x)[2], out[3].field = (x)[3])
#else
#define SP_PUT(field, x) (out[0].field = (x)[0], out[1].field = (x)[1])
#endif
  SP_PUT(a_mps2, a);
  SP_PUT(N_x_N, N_x);
  SP_PUT(N_y_N, N_y);
  SP_PUT(F_Wx_N, F_Wx);
  SP_PUT(F_Wy_N, F_Wy);
  SP_PUT(F_Lx_N, F_Lx);
  SP_PUT(F_Ly_N, F_Ly);
  SP_PUT(F_Ox_N, F_Ox);
  SP_PUT(F_Oy_N, F_Oy);
  SP_PUT(x_p_m, x_p);
  SP_PUT(h_L_m, h);
  SP_PUT(margins.floor_N, floor_N);
  SP_PUT(margins.contact_N, contact_N);
  SP_PUT(margins.contact_dir_N, contact_dir_N);
  SP_PUT(margins.tip_front_Nm, tip_front_Nm);
  SP_PUT(margins.tip_back_Nm, tip_back_Nm);
  SP_PUT(margins.slip_N, slip_N);
  SP_PUT(margins.torque_Nm, torque_Nm);
  SP_PUT(margins.stick_N, stick_N);
  SP_PUT(margins.geometry, geometry);
  SP_PUT(margins.wellposed, wellposed);
#undef SP_PUT
  uint32_t all = 0u;
  for (int k = 0; k < SP_LANES; ++k) {
    out[k].flags = (uint32_t)flags[k];
    all |= out[k].flags;
  }
  return all;
}
#endif /* SP_BATCH_SIMD */

uint32_t sparky_linear_evaluate_n(const sparky_linear *lin, const sparky_real *torque_Nm, size_t n,
                                  sparky_state *out) {
  uint32_t all = 0u;
  size_t k = 0;
#if SP_BATCH_SIMD
  for (; n - k >= SP_LANES; k += SP_LANES)
    all |= evaluate_lanes(lin, &torque_Nm[k], &out[k]);
#endif
  for (; k < n; ++k)
    all |= sparky_linear_evaluate(lin, torque_Nm[k], &out[k]);
  return all;
}
