/*
 * evaluate_lanes.h - a linearisation evaluated at one group of torques, the
 * one source of sp_evaluate() (internal).
 *
 * Written once over a lane type and compiled once per lane width: dynamics.c
 * for one lane (sp_evaluate(), plain scalar code), batch.c through
 * batch_lanes.h for the SSE2 and AVX2 registers (sparky_linear_evaluate_n()).
 * Every lane performs the same IEEE operations on the same operands in the
 * same order, so each lane's result is the scalar one bit for bit (see
 * batch.c for why the vector operations are exact).
 *
 * No include guard: the includer defines, for its width,
 *   SP_LN(x)                 x with the width's suffix (every name defined here)
 *   sp_lreal                 the type of a real per lane
 *   sp_lmask                 a condition per lane: 0/1 (one lane), 0/all ones
 *   sp_lbits                 a flag word per lane (uint32_t, or integer lanes)
 *   SP_LSET1(x)              the real x in every lane
 *   SP_LBITS(x)              the flag word x in every lane
 *   SP_LNOT(m)               the negated condition
 *   SP_LLT(a, b)             the condition a < b
 *   SP_LIS_ZERO(x)           the condition x == 0
 *   SP_LBIT_IF(m, b)         b where m, else 0 (b of type sp_lbits)
 *   SP_LUSEL(m, a, b)        m ? a : b on flag words
 *   SP_LSEL(m, a, b)         m ? a : b on reals (sp_sel)
 *   SP_LABS(x), SP_LMIN(a, b), SP_LMAX(a, b)   sp_abs, sp_min, sp_max
 *   SP_LRATIO_OR_ZERO(n, d, lim)               sp_ratio_or_zero
 *   SP_LZERO4_IF(m, a, b, x, y)                sp_zero4_if (pointers)
 *   SP_LBOUNDED(x, lim)      the condition |x| <= lim (sp_bounded)
 *   SP_LMASK1(c)             the condition c (0 or 1) in every lane
 *   SP_LPUT(out, f, x)       the lanes of x into out[0..].f
 *   SP_LPUT_FLAGS(out, x)    the lanes of the flag words x into out[0..].flags
 * which are undefined at the end of this file, ready for the next width.
 */

/* c0 + c1 T. */
static inline sp_lreal SP_LN(sp_at)(sparky_affine c, sp_lreal T) {
  return SP_LSET1(c.c0) + SP_LSET1(c.c1) * T;
}

/* The margin c0 + c1 T of constraint i; its bit ORed into *flags where it is
 * violated beyond rounding: below -(SP_TOL max(|c0|, |c1 T|) + SP_TINY).
 * max, not a sum, so that the tolerance cannot overflow where the margin
 * does not; the limit is computed as (-SP_TOL) scale + (-SP_TINY), the same
 * number (rounding to nearest is symmetric, so negated operands give the
 * negated result exactly) without the negation. */
static inline sp_lreal SP_LN(sp_margin_at)(const sparky_linear *lin, int i, sp_lreal T,
                                           sp_lbits *flags) {
  sparky_affine c = lin->constraint[i];
  sp_lreal c0 = SP_LSET1(c.c0);
  sp_lreal c1T = SP_LSET1(c.c1) * T;
  sp_lreal m = c0 + c1T;
  sp_lreal scale = SP_LMAX(SP_LABS(c0), SP_LABS(c1T));
  sp_lreal lim = SP_LSET1(-SP_TOL) * scale + SP_LSET1(-SP_TINY);
  *flags |= SP_LBIT_IF(SP_LLT(m, lim), SP_LBITS(sp_constraint_bit[i]));
  return m;
}

/* x * 0 is NaN exactly when x is NaN or infinite: the sum of those products
 * is a two-instruction finiteness test per output. */
static inline sp_lreal SP_LN(sp_poison)(sp_lreal a, sp_lreal b, sp_lreal c, sp_lreal d) {
  sp_lreal zero = SP_LSET1(SP_R(0.0));
  return a * zero + b * zero + c * zero + d * zero;
}

/* lin at the (already checked) torques T into out[0..]; input_bad adds
 * SPARKY_FLAG_INPUT.  The outputs stay in registers until the overflow test:
 * an overflowed set is replaced by zeros (a flagged 0 is safer for a caller
 * that ignores flags than an infinity) with predicated moves before the one
 * store of each, not by rewriting the stored state; its constraint bits are
 * dropped. */
static inline void SP_LN(sp_evaluate_lanes)(const sparky_linear *restrict lin, sp_lreal T,
                                            sp_lmask input_bad, sparky_state *restrict out) {
  sp_lreal a = SP_LN(sp_at)(lin->a, T);
  sp_lreal N_x = SP_LN(sp_at)(lin->N_x, T);
  sp_lreal N_y = SP_LN(sp_at)(lin->N_y, T);
  sp_lreal F_Wx = SP_LN(sp_at)(lin->F_Wx, T);
  sp_lreal F_Wy = SP_LN(sp_at)(lin->F_Wy, T);
  sp_lreal F_Lx = SP_LN(sp_at)(lin->F_Lx, T);
  sp_lreal F_Ly = SP_LN(sp_at)(lin->F_Ly, T);
  sp_lreal F_Ox = SP_LN(sp_at)(lin->F_Ox, T);
  sp_lreal F_Oy = SP_LN(sp_at)(lin->F_Oy, T);

  sp_lreal m_L = SP_LN(sp_at)(lin->tip_moment, T);
  /* 0 without a floor reaction */
  sp_lreal x_p = SP_LRATIO_OR_ZERO(m_L, F_Oy, SP_LSET1(SP_R(1e-30)));

  sp_lbits flags =
      SP_LBITS(lin->flags) | SP_LBIT_IF(input_bad, SP_LBITS((uint32_t)SPARKY_FLAG_INPUT));
  sp_lreal g_floor = SP_LN(sp_margin_at)(lin, 0, T, &flags);
  sp_lreal g_contact = SP_LN(sp_margin_at)(lin, 1, T, &flags);
  sp_lreal g_dir_a = SP_LN(sp_margin_at)(lin, 2, T, &flags);
  sp_lreal g_dir = SP_LMIN(g_dir_a, SP_LN(sp_margin_at)(lin, 3, T, &flags));
  sp_lreal g_front = SP_LN(sp_margin_at)(lin, 4, T, &flags);
  sp_lreal g_back = SP_LN(sp_margin_at)(lin, 5, T, &flags);
  sp_lreal g_slip_a = SP_LN(sp_margin_at)(lin, 6, T, &flags);
  sp_lreal g_slip = SP_LMIN(g_slip_a, SP_LN(sp_margin_at)(lin, 7, T, &flags));
  sp_lreal g_torque_a = SP_LN(sp_margin_at)(lin, 8, T, &flags);
  sp_lreal g_torque = SP_LMIN(g_torque_a, SP_LN(sp_margin_at)(lin, 9, T, &flags));
  sp_lreal g_stick_a = SP_LN(sp_margin_at)(lin, 10, T, &flags);
  sp_lreal g_stick = SP_LMIN(g_stick_a, SP_LN(sp_margin_at)(lin, 11, T, &flags));
  sp_lreal g_geometry = SP_LSET1(lin->geometry_margin);
  sp_lreal g_wellposed = SP_LSET1(lin->wellposed_margin);

  sp_lreal z = SP_LN(sp_poison)(a, N_x, N_y, F_Wx) + SP_LN(sp_poison)(F_Wy, F_Lx, F_Ly, F_Ox) +
               SP_LN(sp_poison)(F_Oy, x_p, g_floor, g_contact) +
               SP_LN(sp_poison)(g_dir, g_front, g_back, g_slip) +
               SP_LN(sp_poison)(g_torque, g_stick, g_geometry, g_wellposed);
  sp_lmask overflow = SP_LNOT(SP_LIS_ZERO(z));
  SP_LZERO4_IF(overflow, &a, &N_x, &N_y, &F_Wx);
  SP_LZERO4_IF(overflow, &F_Wy, &F_Lx, &F_Ly, &F_Ox);
  SP_LZERO4_IF(overflow, &F_Oy, &x_p, &g_floor, &g_contact);
  SP_LZERO4_IF(overflow, &g_dir, &g_front, &g_back, &g_slip);
  SP_LZERO4_IF(overflow, &g_torque, &g_stick, &g_geometry, &g_wellposed);

  SP_LPUT(out, a_mps2, a);
  SP_LPUT(out, N_x_N, N_x);
  SP_LPUT(out, N_y_N, N_y);
  SP_LPUT(out, F_Wx_N, F_Wx);
  SP_LPUT(out, F_Wy_N, F_Wy);
  SP_LPUT(out, F_Lx_N, F_Lx);
  SP_LPUT(out, F_Ly_N, F_Ly);
  SP_LPUT(out, F_Ox_N, F_Ox);
  SP_LPUT(out, F_Oy_N, F_Oy);
  SP_LPUT(out, x_p_m, x_p);
  SP_LPUT(out, h_L_m, SP_LSET1(lin->h_L_m));
  SP_LPUT(out, margins.floor_N, g_floor);
  SP_LPUT(out, margins.contact_N, g_contact);
  SP_LPUT(out, margins.contact_dir_N, g_dir);
  SP_LPUT(out, margins.tip_front_Nm, g_front);
  SP_LPUT(out, margins.tip_back_Nm, g_back);
  SP_LPUT(out, margins.slip_N, g_slip);
  SP_LPUT(out, margins.torque_Nm, g_torque);
  SP_LPUT(out, margins.stick_N, g_stick);
  SP_LPUT(out, margins.geometry, g_geometry);
  SP_LPUT(out, margins.wellposed, g_wellposed);
  /* As sparky_model_forward(): bits tested on overflowed numbers mean
   * nothing, so an overflow keeps only the invalid flags. */
  flags = SP_LUSEL(overflow,
                   (flags & SP_LBITS((uint32_t)SPARKY_FLAGS_INVALID)) |
                       SP_LBITS((uint32_t)SPARKY_FLAG_NUMERIC),
                   flags);
  SP_LPUT_FLAGS(out, flags);
}

/* Where sparky_linear_evaluate() takes the torque T as given: in range (not
 * NaN) and lin not flagged SPARKY_FLAG_INPUT; elsewhere it evaluates at 0. */
static inline sp_lmask SP_LN(sp_torque_ok)(const sparky_linear *lin, sp_lreal T) {
  return SP_LBOUNDED(T, SP_LSET1((sparky_real)SPARKY_VALUE_MAX)) &
         SP_LMASK1((uint32_t)((lin->flags & SPARKY_FLAG_INPUT) == 0u));
}

#undef SP_LN
#undef sp_lreal
#undef sp_lmask
#undef sp_lbits
#undef SP_LSET1
#undef SP_LBITS
#undef SP_LMASK1
#undef SP_LNOT
#undef SP_LLT
#undef SP_LIS_ZERO
#undef SP_LBIT_IF
#undef SP_LUSEL
#undef SP_LSEL
#undef SP_LABS
#undef SP_LMIN
#undef SP_LMAX
#undef SP_LRATIO_OR_ZERO
#undef SP_LZERO4_IF
#undef SP_LBOUNDED
#undef SP_LPUT
#undef SP_LPUT_FLAGS
