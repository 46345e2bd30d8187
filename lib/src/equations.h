/*
 * equations.h - the closed-form solution of the Newton-Euler balances, the
 * one source of the solve (internal).  See docs/model.md for each line.
 *
 * Once theta, phi, the direction and the mode are fixed, every unknown is
 * affine in the torque T.  The solve is written once over a number type and
 * compiled twice: dynamics.c with the affine pairs (c0, c1) of
 * sp_model_linearize_raw(), from which the evaluation, the torque range, the
 * envelope and the inverse all read off; model.c with plain reals at one
 * torque for sparky_model_forward() (one value per unknown where the
 * linearisation carries two).
 *
 * No include guard: the includer defines
 *   SP_EN(x)            x with the instantiation's suffix
 *   sp_num              a quantity: sparky_affine, or sparky_real at T
 *   sp_npair            a constraint pair that must both be >= 0: two
 *                       sparky_affine, or one real (the smaller)
 *   SP_NC(k)            the constant k
 *   SP_NT(k)            k T
 *   SP_NLIN(k0, k1)     k0 + k1 T
 *   SP_NADD(x, y), SP_NSUB(x, y)
 *   SP_NSCALE(k, x)     k x for a real k
 *   SP_NDIV(x, d)       x / d for a real d (the affine form multiplies by the
 *                       reciprocal, one division for both coefficients)
 *   SP_NSEL(c, x, y)    c ? x : y, c 0 or 1
 *   SP_NNEG_IF(c, x)    c ? -x : x
 *   SP_NPAIR_PM(b, x)   the pair b - x >= 0, b + x >= 0 (that is b - |x|)
 *   SP_NPAIR_T(k)       the pair k - T >= 0, k + T >= 0 (that is k - |T|)
 *   SP_NPAIR1(x)        the pair x >= 0 (twice)
 *   SP_NPAIR_SEL(c, p, q)
 * (the macros may use T, the solve's torque), and where the results go:
 *   sp_eout             the type of the solve's output
 *   SP_EPUT(u, f, x)    the quantity f (a, N_x, N_y, F_Wx, F_Wy, F_Lx, F_Ly,
 *                       F_Ox, F_Oy, tip_moment; the reals h_L_m,
 *                       geometry_margin, wellposed_margin) into *u
 *   SP_ECON(u, c, x)    the constraint c (floor, contact, tip_front,
 *                       tip_back) into *u
 *   SP_ECON2(u, c, p)   the constraint pair c (contact_dir, slip, torque,
 *                       stick) into *u
 * and includes this file once; they are undefined at its end.
 */

/* The balances of model m for the checked inputs x, at torque T where sp_num
 * is a real (the affine form does not read T), into *u; returns the flags
 * GEOMETRY and ILL_POSED where they apply. */
static SP_ALWAYS_INLINE uint32_t SP_EN(sp_solve)(const sparky_model *m, const sp_inputs *x,
                                                 sparky_real T, sp_eout *u) {
  const sparky_params *q = &m->p;
  sparky_real s = x->s;
  sparky_real moving = s * s;
  (void)T;

  sparky_real st, ct, sphi, cphi;
  sp_sincos_in_domain(x->theta, &st, &ct); /* checked by sp_sanitize_inputs */
  sp_sincos_in_domain(x->phi, &sphi, &cphi);

  sparky_real K = m->K_kg;
  sparky_real Mt = m->Mt_kg;
  sparky_real inv_r1 = m->inv_r1_pm;

  /* Eq. 12 divides by S = l2 sin(theta); keep S away from 0. */
  sparky_real geometry_margin = st - ((sparky_real)SPARKY_SIN_THETA_MIN);
  uint32_t geometry_ok = (uint32_t)(geometry_margin >= SP_R(0.0));
  sparky_real S = q->l2_m * sp_sel(geometry_ok, st, ((sparky_real)SPARKY_SIN_THETA_MIN));
  sparky_real C = q->l2_m * ct;

  /* Eq. 6 solved for F_Ly with F_Lx = T/r1 - K a (Eq. 11):
   *   S F_Ly = n0 + n1 T - Q a. */
  sparky_real n0 = -m->r2_Fg2_Nm * sphi;
  sparky_real n1 = SP_R(1.0) + C * inv_r1;
  sparky_real Q = C * K - m->r2_m2_eq6 * cphi;

  /* Eq. 7 with Coulomb friction F_Ox = -s mu3 F_Oy and Eq. 8, times S:
   *   D a = (S/r1 + s mu3 n1) T + s mu3 (n0 - S FG). */
  sparky_real smu = s * q->mu3;
  sparky_real D = S * Mt + smu * Q;
  sparky_real wellposed_margin = D / (S * Mt) - ((sparky_real)SPARKY_WELLPOSED_MIN);
  uint32_t wellposed_ok = (uint32_t)(wellposed_margin >= SP_R(0.0));
  sparky_real D_safe = sp_sel(wellposed_ok, D, ((sparky_real)SPARKY_WELLPOSED_MIN) * S * Mt);

  uint32_t is_push = (uint32_t)(x->mode == (int32_t)SPARKY_MODE_PUSH);
  uint32_t is_pull = (uint32_t)(x->mode == (int32_t)SPARKY_MODE_LIFT_PULL);
  sparky_real h = sp_sel(is_push, q->l_L_m, m->half_ey_m); /* L above G */

  sp_num a = SP_NDIV(SP_NLIN(smu * (n0 - S * m->FG_N), moving * (S * inv_r1 + smu * n1)), D_safe);
  sparky_real inv_S = SP_R(1.0) / S;
  sp_num F_Wx = SP_NT(inv_r1);                                               /* Eq. 3 */
  sp_num F_Lx = SP_NSUB(F_Wx, SP_NSCALE(K, a));                              /* Eq. 11 */
  sp_num N_x = SP_NSUB(SP_NSCALE(m->two_m1_kg, a), F_Wx);                    /* Eq. 1 */
  sp_num F_Ly = SP_NSCALE(inv_S, SP_NSUB(SP_NLIN(n0, n1), SP_NSCALE(Q, a))); /* Eq. 12 */
  sp_num N_y = SP_NADD(SP_NC(m->Fg2_N), F_Ly);                               /* Eq. 5 */
  sp_num F_Oy = SP_NSUB(SP_NC(m->FG_N), F_Ly);                               /* Eq. 8 */
  /* Moving: Coulomb.  At rest: whatever Eq. 7 needs (a = 0). */
  sp_num F_Ox = SP_NSEL(x->moving, SP_NSCALE(-smu, F_Oy), SP_NSUB(SP_NSCALE(q->M_kg, a), F_Lx));
  sp_num F_Wy = SP_NADD(SP_NC(m->Fg1_N), N_y); /* Eq. 2 */
  /* Moment of the robot's and the friction's forces about G (Eq. 9). */
  sp_num tip_moment = SP_NSUB(SP_NADD(SP_NSCALE(h, F_Lx), SP_NSCALE(m->half_ex_m, F_Ly)),
                              SP_NSCALE(m->half_ey_m, F_Ox));

  SP_EPUT(u, a, a);
  SP_EPUT(u, N_x, N_x);
  SP_EPUT(u, N_y, N_y);
  SP_EPUT(u, F_Wx, F_Wx);
  SP_EPUT(u, F_Wy, F_Wy);
  SP_EPUT(u, F_Lx, F_Lx);
  SP_EPUT(u, F_Ly, F_Ly);
  SP_EPUT(u, F_Ox, F_Ox);
  SP_EPUT(u, F_Oy, F_Oy);
  SP_EPUT(u, tip_moment, tip_moment);
  SP_EPUT(u, h_L_m, h);
  SP_EPUT(u, geometry_margin, geometry_margin);
  SP_EPUT(u, wellposed_margin, wellposed_margin);

  /* The constraints.  Contact direction: pushing, the friction cone
   * mu_L F_Lx >= |F_Ly|; lifting, F_Ly >= 0. */
  sp_num tip_base = SP_NSCALE(m->half_ex_m, F_Oy);
  sparky_real at_rest = SP_R(1.0) - moving;
  SP_ECON(u, floor, F_Oy);
  SP_ECON(u, contact, SP_NNEG_IF(is_pull, F_Lx));
  SP_ECON2(u, contact_dir,
           SP_NPAIR_SEL(is_push, SP_NPAIR_PM(SP_NSCALE(q->mu_L, F_Lx), F_Ly), SP_NPAIR1(F_Ly)));
  SP_ECON(u, tip_front, SP_NSUB(tip_base, tip_moment));
  SP_ECON(u, tip_back, SP_NADD(tip_base, tip_moment));
  SP_ECON2(u, slip, SP_NPAIR_PM(SP_NSCALE(q->mu_w, F_Wy), F_Wx));
  SP_ECON2(u, torque, SP_NPAIR_T(q->T_max_Nm));
  SP_ECON2(u, stick, SP_NPAIR_PM(SP_NSCALE(at_rest * q->mu3, F_Oy), SP_NSCALE(at_rest, F_Ox)));
  return sp_bit_if(geometry_ok ^ 1u, SPARKY_FLAG_GEOMETRY) |
         sp_bit_if(wellposed_ok ^ 1u, SPARKY_FLAG_ILL_POSED);
}

#undef SP_EN
#undef sp_num
#undef sp_npair
#undef SP_NC
#undef SP_NT
#undef SP_NLIN
#undef SP_NADD
#undef SP_NSUB
#undef SP_NSCALE
#undef SP_NDIV
#undef SP_NSEL
#undef SP_NNEG_IF
#undef SP_NPAIR_PM
#undef SP_NPAIR_T
#undef SP_NPAIR1
#undef SP_NPAIR_SEL
#undef sp_eout
#undef SP_EPUT
#undef SP_ECON
#undef SP_ECON2
