/*
 * batch_lanes.h - the lane kernel of sparky_linear_evaluate_n() (internal).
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
 * end, ready for the next width.  See batch.c for why the arithmetic is
 * sp_evaluate()'s bit for bit.
 */

#define vreal SP_VN(vreal)
#define vint SP_VN(vint)
#define vand SP_VN(vand)
#define vsel SP_VN(vsel)
#define vabs SP_VN(vabs)
#define vat SP_VN(vat)
#define vmargin SP_VN(vmargin)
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

/* c0 + c1 T (sp_affine_at). */
static inline vreal vat(sparky_affine c, vreal T) {
  return (vreal)SP_VSET1(c.c0) + (vreal)SP_VSET1(c.c1) * T;
}

/* The margin of constraint i at T; its bit ORed into *flags where it is
 * violated beyond rounding (sp_violated): m < -(SP_TOL max(|c0|, |c1 T|) +
 * SP_TINY).  The limit is computed as (-SP_TOL) scale + (-SP_TINY), one
 * instruction less and the same number: rounding to nearest is symmetric,
 * so negating the operands negates the result exactly. */
static inline vreal vmargin(const sparky_linear *lin, int i, vreal T, vint *flags) {
  sparky_affine c = lin->constraint[i];
  vreal c0 = (vreal)SP_VSET1(c.c0);
  vreal c1T = (vreal)SP_VSET1(c.c1) * T;
  vreal m = c0 + c1T;
  vreal scale = (vreal)SP_VMAX(vabs(c0), vabs(c1T));
  vreal lim = (vreal)SP_VSET1(-SP_TOL) * scale + (vreal)SP_VSET1(-SP_TINY);
  *flags |= (vint)(m < lim) & (vint)SP_VSET1I(sp_constraint_bit[i]);
  return m;
}

/* sparky_linear_evaluate() at the SP_VLANES torques t[0..] into out[0..];
 * returns the OR of their flags. */
static inline uint32_t evaluate_lanes(const sparky_linear *restrict lin,
                                      const sparky_real *restrict t, sparky_state *restrict out) {
  vreal T = (vreal)SP_VLOAD(t);
  /* With any bad input the torque is 0 (sparky_linear_evaluate). */
  vint lin_ok = (vint)SP_VSET1I(
      -(int32_t)((lin->flags & SPARKY_FLAG_INPUT) == 0u)); /* all ones unless lin has INPUT */
  vint ok = (vint)(vabs(T) <= (vreal)SP_VSET1((sparky_real)SPARKY_VALUE_MAX)) & lin_ok;
  T = vand(T, ok);

  vreal a = vat(lin->a, T);
  vreal N_x = vat(lin->N_x, T);
  vreal N_y = vat(lin->N_y, T);
  vreal F_Wx = vat(lin->F_Wx, T);
  vreal F_Wy = vat(lin->F_Wy, T);
  vreal F_Lx = vat(lin->F_Lx, T);
  vreal F_Ly = vat(lin->F_Ly, T);
  vreal F_Ox = vat(lin->F_Ox, T);
  vreal F_Oy = vat(lin->F_Oy, T);

  vreal m_L = vat(lin->tip_moment, T);
  vint has_floor = (vint)(vabs(F_Oy) > (vreal)SP_VSET1(SP_R(1e-30)));
  vreal x_p = vand(m_L / vsel(has_floor, F_Oy, (vreal)SP_VSET1(SP_R(1.0))), has_floor);

  vint flags = (vint)SP_VSET1I(lin->flags) | (~ok & (vint)SP_VSET1I(SPARKY_FLAG_INPUT));
  vreal floor_N = vmargin(lin, 0, T, &flags);
  vreal contact_N = vmargin(lin, 1, T, &flags);
  vreal dir_a = vmargin(lin, 2, T, &flags);
  vreal contact_dir_N = (vreal)SP_VMIN(dir_a, vmargin(lin, 3, T, &flags));
  vreal tip_front_Nm = vmargin(lin, 4, T, &flags);
  vreal tip_back_Nm = vmargin(lin, 5, T, &flags);
  vreal slip_a = vmargin(lin, 6, T, &flags);
  vreal slip_N = (vreal)SP_VMIN(slip_a, vmargin(lin, 7, T, &flags));
  vreal torque_a = vmargin(lin, 8, T, &flags);
  vreal torque_Nm = (vreal)SP_VMIN(torque_a, vmargin(lin, 9, T, &flags));
  vreal stick_a = vmargin(lin, 10, T, &flags);
  vreal stick_N = (vreal)SP_VMIN(stick_a, vmargin(lin, 11, T, &flags));
  vreal geometry = (vreal)SP_VSET1(lin->geometry_margin);
  vreal wellposed = (vreal)SP_VSET1(lin->wellposed_margin);

  /* sp_evaluate()'s test: x * 0 is NaN exactly for a NaN or infinite x. */
  vreal z = (vreal)SP_VSET1(SP_R(0.0));
  z += a * z + N_x * z + N_y * z + F_Wx * z + F_Wy * z;
  z += F_Lx * z + F_Ly * z + F_Ox * z + F_Oy * z + x_p * z;
  z += floor_N * z + contact_N * z + contact_dir_N * z + tip_front_Nm * z;
  z += tip_back_Nm * z + slip_N * z + torque_Nm * z + stick_N * z;
  z += geometry * z + wellposed * z;
  vint keep = (vint)(z == (vreal)SP_VSET1(SP_R(0.0))); /* sp_evaluate()'s zeros where not */
  /* sp_evaluate()'s flags: where not, only the invalid bits and NUMERIC. */
  flags = (flags & (keep | (vint)SP_VSET1I(SPARKY_FLAGS_INVALID))) |
          (~keep & (vint)SP_VSET1I(SPARKY_FLAG_NUMERIC));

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

  /* The lanes into the array of structures, one field at a time, lanes
   * written out (a loop over them came out as a loop). */
  vreal h = (vreal)SP_VSET1(lin->h_L_m);
#define SP_PUT2(f, x, k) (out[(k)].f = (x)[(k)], out[(k) + 1].f = (x)[(k) + 1])
#define SP_PUT4(f, x, k) (SP_PUT2(f, x, k), SP_PUT2(f, x, (k) + 2))
#if SP_VLANES == 8
#define SP_PUT(f, x) (SP_PUT4(f, x, 0), SP_PUT4(f, x, 4))
#elif SP_VLANES == 4
#define SP_PUT(f, x) SP_PUT4(f, x, 0)
#else
#define SP_PUT(f, x) SP_PUT2(f, x, 0)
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
#undef SP_PUT4
#undef SP_PUT2
  uint32_t all = 0u;
  for (int k = 0; k < SP_VLANES; ++k) {
    out[k].flags = (uint32_t)flags[k];
    all |= out[k].flags;
  }
  return all;
}

#undef vreal
#undef vint
#undef vand
#undef vsel
#undef vabs
#undef vat
#undef vmargin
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
