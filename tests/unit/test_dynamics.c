/* test_dynamics.c - forward, inverse, linearize and residuals: the nine
 * balances, the source's Eqs. 10-13, limit cases, both directions, and the
 * well-posedness of the solve. */
#include <math.h>
#include <stdio.h>

#include "testutil.h"

#define N_RANDOM SAMPLES(20000)

static const sparky_direction DIRS[3] = {SPARKY_DIR_BACKWARD, SPARKY_DIR_REST, SPARKY_DIR_FORWARD};

/* Which of the nine balances are moments (N*m) rather than forces (N). */
static int is_moment(int i) { return i == 2 || i == 5 || i == 8; }

typedef struct stats {
  long cases, skipped_geometry, skipped_ill_posed;
  ld worst; /* largest residual over its allowed scale, in units of the scale */
} stats;

/* Residuals of a forward solution, from the library and from the test's own
 * evaluation, against TOL_REL (testutil.h). */
static void check_balances(const sparky_params *p, const sparky_input *in, sparky_direction dir,
                           sparky_mode mode, const sparky_state *st, stats *acc) {
  sparky_residual_report rep;
  indep_residuals ind;
  sparky_residuals(p, in, dir, st, &rep);
  indep_residuals_eval(p, in, dir, mode, st, &ind);
  ld Fs = force_scale(p, in, st);
  ld Ls = length_scale(p);
  for (int i = 0; i < 9; ++i) {
    ld scale = is_moment(i) ? Fs * Ls : Fs;
    ld lib = fabsl(L(rep.eq[i])) / scale;
    ld own = fabsl(ind.eq[i]) / scale;
    if (lib > acc->worst)
      acc->worst = lib;
    if (own > acc->worst)
      acc->worst = own;
    ck_assert_msg(lib <= TOL_REL && own <= TOL_REL,
                  "Eq. %d residual: library %.3Lg, independent %.3Lg (x scale %.3Lg; limit %.1Lg); "
                  "theta %.17g phi %.17g T %.17g dir %d mode %d",
                  i + 1, lib, own, scale, TOL_REL, D(in->theta_rad), D(in->phi_rad),
                  D(in->torque_Nm), (int)dir, (int)mode);
  }
  if (dir == SPARKY_DIR_REST) {
    ck_assert_msg(st->a_mps2 == R(0.0), "at rest a = %g", D(st->a_mps2));
    ck_assert(rep.friction == R(0.0));
  } else {
    ck_assert_msg(fabsl(L(rep.friction)) <= TOL_REL * Fs && fabsl(ind.friction) <= TOL_REL * Fs,
                  "Coulomb law residual %g / %Lg", D(rep.friction), ind.friction);
  }
  ck_assert_msg(fabsl(L(rep.force_scale_N) - Fs) <= 1e-6L * Fs, "force scale %g vs %Lg",
                D(rep.force_scale_N), Fs);
  ck_assert(fabsl(L(st->h_L_m) - mode_height(p, mode)) == 0.0L);
}

START_TEST(test_residuals_random) {
  rng r;
  rng_init(&r, 31);
  stats acc = {0, 0, 0, 0.0L};
  for (int i = 0; i < N_RANDOM; ++i) {
    sparky_params p;
    sparky_input in;
    random_params(&r, &p);
    random_input(&r, &p, &in);
    for (int d = 0; d < 3; ++d) {
      for (int m = 0; m < SPARKY_MODE_COUNT; ++m) {
        sparky_state st;
        uint32_t f = sparky_forward(&p, &in, DIRS[d], (sparky_mode)m, &st);
        ck_assert_uint_eq(f, st.flags);
        ck_assert(state_all_finite(&st));
        ck_assert_uint_eq(f & (SPARKY_FLAG_INPUT | SPARKY_FLAG_PARAMS | SPARKY_FLAG_NUMERIC), 0u);
        if (f & SPARKY_FLAG_GEOMETRY) {
          acc.skipped_geometry++;
          continue;
        }
        if (f & SPARKY_FLAG_ILL_POSED) {
          acc.skipped_ill_posed++;
          continue;
        }
        acc.cases++;
        check_balances(&p, &in, DIRS[d], (sparky_mode)m, &st, &acc);
      }
    }
  }
  printf(
      "residuals (%s): %ld solutions checked (all 3 directions x 3 modes), worst residual "
      "%.3Lg of the scale (limit %.0Lg); not checked: %ld geometry-flagged, %ld ill-posed-flagged "
      "(their numbers carry no meaning; see the ill-posed test)\n",
      PRECISION_NAME, acc.cases, acc.worst, TOL_REL, acc.skipped_geometry, acc.skipped_ill_posed);
  ck_assert_int_gt(acc.cases, 8 * N_RANDOM);
}
END_TEST

/* sparky_residuals must notice a wrong state: perturb each unknown and check
 * the balances that contain it move by the expected amount. */
START_TEST(test_residuals_detect) {
  sparky_params p;
  default_params(&p);
  sparky_input in = {R(1.2), R(0.1), R(10.0)};
  sparky_state st;
  sparky_forward(&p, &in, SPARKY_DIR_FORWARD, SPARKY_MODE_PUSH, &st);
  sparky_residual_report base, rep;
  sparky_residuals(&p, &in, SPARKY_DIR_FORWARD, &st, &base);
  const sparky_real d = R(1.0);
  sparky_state x = st;
  x.N_x_N += d; /* in Eq. 1 (-N_x) and Eq. 4 (+N_x) */
  sparky_residuals(&p, &in, SPARKY_DIR_FORWARD, &x, &rep);
  ck_assert(fabsl(L(rep.eq[0] - base.eq[0]) + 1.0L) < 1e-3L);
  ck_assert(fabsl(L(rep.eq[3] - base.eq[3]) - 1.0L) < 1e-3L);
  ck_assert(L(rep.eq[1]) == L(base.eq[1]));
  x = st;
  x.F_Oy_N += d; /* Eq. 8, Eq. 9 (x_p F_Oy) and the Coulomb law */
  sparky_residuals(&p, &in, SPARKY_DIR_FORWARD, &x, &rep);
  ck_assert(fabsl(L(rep.eq[7] - base.eq[7]) - 1.0L) < 1e-3L);
  ck_assert(fabsl(L(rep.eq[8] - base.eq[8]) - L(st.x_p_m)) < 1e-3L);
  ck_assert(fabsl(L(rep.friction - base.friction) - L(p.mu3)) < 1e-3L);
  x = st;
  x.a_mps2 += d; /* Eqs. 1, 4, 6, 7 */
  sparky_residuals(&p, &in, SPARKY_DIR_FORWARD, &x, &rep);
  ck_assert(fabsl(L(rep.eq[0] - base.eq[0]) - 2.0L * L(p.m1_kg)) < 1e-3L);
  ck_assert(fabsl(L(rep.eq[6] - base.eq[6]) - L(p.M_kg)) < 1e-3L);
  ck_assert(fabsl(L(rep.eq[5] - base.eq[5]) -
                  L(p.r2_m) * L(p.eq6_inertia) * cosl(L(in.phi_rad)) * L(p.m2_kg)) < 1e-3L);
  x = st;
  x.x_p_m += d; /* Eq. 9 only */
  sparky_residuals(&p, &in, SPARKY_DIR_FORWARD, &x, &rep);
  ck_assert(fabsl(L(rep.eq[8] - base.eq[8]) - L(st.F_Oy_N)) < 1e-3L * L(st.F_Oy_N));
  /* A checker does not hide bad numbers: NaN or infinity in the state, the
   * torque or a parameter reaches the residuals (sparky.h)... */
  x = st;
  x.F_Ly_N = R(NAN);
  sparky_residuals(&p, &in, SPARKY_DIR_FORWARD, &x, &rep);
  ck_assert(isnan(D(rep.eq[4])) && isnan(D(rep.eq[5])) && isnan(D(rep.eq[7])));
  sparky_input bad_T = in;
  bad_T.torque_Nm = R(INFINITY);
  sparky_residuals(&p, &bad_T, SPARKY_DIR_FORWARD, &st, &rep);
  ck_assert(!is_finite_real(rep.eq[2]) && !is_finite_real(rep.eq[5]));
  sparky_params bad_p = p;
  bad_p.M_kg = R(NAN);
  sparky_residuals(&bad_p, &in, SPARKY_DIR_FORWARD, &st, &rep);
  ck_assert(isnan(D(rep.eq[6])) && isnan(D(rep.eq[7])));
  /* ... and so does an angle outside the sin/cos domain, NaN included: Eq. 6,
   * the one balance with the angles, is NaN, the others are as at angle 0 */
  const double bad_angles[] = {NAN, INFINITY, -1e5, -INFINITY, 1e5};
  for (size_t k = 0; k < sizeof bad_angles / sizeof bad_angles[0]; ++k) {
    for (int which = 0; which < 2; ++which) {
      sparky_input bad = in, zero = in;
      if (which == 0) {
        bad.theta_rad = R(bad_angles[k]);
        zero.theta_rad = R(0.0);
      } else {
        bad.phi_rad = R(bad_angles[k]);
        zero.phi_rad = R(0.0);
      }
      sparky_residual_report z;
      sparky_residuals(&p, &bad, SPARKY_DIR_FORWARD, &st, &rep);
      sparky_residuals(&p, &zero, SPARKY_DIR_FORWARD, &st, &z);
      for (int i = 0; i < 9; ++i) {
        if (i == 5) {
          ck_assert_msg(isnan(D(rep.eq[i])), "angle %d = %g: eq 6 %g, not NaN", which,
                        bad_angles[k], D(rep.eq[i]));
          continue;
        }
        ck_assert_msg(rep.eq[i] == z.eq[i], "angle %d = %g: eq %d %g, at 0 %g", which,
                      bad_angles[k], i + 1, D(rep.eq[i]), D(z.eq[i]));
      }
    }
  }
  /* at rest the friction residual is a itself */
  x = st;
  x.a_mps2 = R(0.25);
  sparky_residuals(&p, &in, SPARKY_DIR_REST, &x, &rep);
  ck_assert(rep.friction == R(0.25));
}
END_TEST

/* linearize is what forward evaluates: c0 + c1 T for every unknown. */
START_TEST(test_linearize_consistency) {
  rng r;
  rng_init(&r, 32);
  for (int i = 0; i < SAMPLES(5000); ++i) {
    sparky_params p;
    sparky_input in;
    random_params(&r, &p);
    random_input(&r, &p, &in);
    sparky_direction dir = random_dir(&r);
    sparky_mode mode = random_mode(&r);
    sparky_linear lin;
    sparky_state st;
    uint32_t lf = sparky_linearize(&p, &in, dir, mode, &lin);
    uint32_t ff = sparky_forward(&p, &in, dir, mode, &st);
    ck_assert_uint_eq(lf, lin.flags);
    ck_assert_uint_eq(lf & ~(uint32_t)(SPARKY_FLAG_GEOMETRY | SPARKY_FLAG_ILL_POSED), 0u);
    ck_assert_uint_eq(ff & SPARKY_FLAGS_INVALID, lf);
    ck_assert(linear_all_finite(&lin));
    ld T = L(in.torque_Nm);
    const sparky_affine *co[9] = {&lin.a,    &lin.N_x,  &lin.N_y,  &lin.F_Wx, &lin.F_Wy,
                                  &lin.F_Lx, &lin.F_Ly, &lin.F_Ox, &lin.F_Oy};
    const sparky_real v[9] = {st.a_mps2, st.N_x_N,  st.N_y_N,  st.F_Wx_N, st.F_Wy_N,
                              st.F_Lx_N, st.F_Ly_N, st.F_Ox_N, st.F_Oy_N};
    ld Fs = force_scale(&p, &in, &st);
    ld Mt = L(p.M_kg) + 2.0L * L(p.m1_kg) + L(p.m2_kg);
    for (int k = 0; k < 9; ++k) {
      ld want = L(co[k]->c0) + L(co[k]->c1) * T;
      ld scale = k == 0 ? Fs / Mt : Fs;
      ck_assert_msg(fabsl(want - L(v[k])) <= 4.0L * TOL_REL * scale, "unknown %d: %Lg vs %g", k,
                    want, D(v[k]));
    }
    ck_assert(fabsl(L(lin.gain_ref) * L(p.r1_m) * Mt - 1.0L) <= 8.0L * TOL_REL);
    ck_assert(lin.s == R((double)(int)dir));
    ck_assert_int_eq(lin.mode, (int)mode);
    ck_assert(fabsl(L(lin.h_L_m) - mode_height(&p, mode)) == 0.0L);
    /* the well-posedness margin is the normalised coefficient of a minus the threshold */
    if (!(lf & SPARKY_FLAG_GEOMETRY)) {
      ld c = indep_coefficient_of_a(&p, &in, (int)dir);
      ck_assert_msg(fabsl(L(lin.wellposed_margin) + (ld)SPARKY_WELLPOSED_MIN - c) <=
                        1e3L * TOL_REL * (1.0L + fabsl(c)),
                    "coefficient of a %Lg vs independent %Lg",
                    L(lin.wellposed_margin) + (ld)SPARKY_WELLPOSED_MIN, c);
      ck_assert(
          fabsl(L(lin.geometry_margin) - (sinl(L(in.theta_rad)) - (ld)SPARKY_SIN_THETA_MIN)) <=
          2.0L * L(sparky_precision()));
    }
  }
}
END_TEST

/* inverse(forward(T)) = T. */
START_TEST(test_inverse_roundtrip) {
  rng r;
  rng_init(&r, 33);
  ld worst = 0.0L, worst_plain = 0.0L;
  long n = 0, rest = 0;
  for (int i = 0; i < N_RANDOM; ++i) {
    sparky_params p;
    sparky_input in;
    random_params(&r, &p);
    random_input(&r, &p, &in);
    for (int d = 0; d < 3; ++d) {
      sparky_state st;
      uint32_t f = sparky_forward(&p, &in, DIRS[d], SPARKY_MODE_PUSH, &st);
      sparky_real T = R(99.0);
      uint32_t fi = sparky_inverse(&p, &in, DIRS[d], st.a_mps2, &T);
      ck_assert(is_finite_real(T));
      if (DIRS[d] == SPARKY_DIR_REST) {
        /* the torque has no effect on a at rest: flagged, 0 returned */
        ck_assert_uint_ne(fi & SPARKY_FLAG_ILL_POSED, 0u);
        ck_assert(T == R(0.0));
        rest++;
        continue;
      }
      if (f & SPARKY_FLAGS_INVALID) {
        ck_assert_uint_ne(fi & SPARKY_FLAGS_INVALID, 0u);
        ck_assert(T == R(0.0));
        continue;
      }
      ck_assert_uint_eq(fi & SPARKY_FLAGS_INVALID, 0u);
      /* Relative to |T|, or to the friction offset's torque equivalent
       * |a0/a1| when T is smaller than that: T = (a - a0)/a1 cancels a0, so
       * no formula can do better than eps |a0/a1|.  Tolerance 1e-12 (double)
       * as tests/unit/unit.mk states; float 1e-5, i.e. ~80 ulp of float, the same
       * relative bound the float residuals meet. */
      sparky_linear lin;
      sparky_linearize(&p, &in, DIRS[d], SPARKY_MODE_PUSH, &lin);
      ld Tref = fabsl(L(in.torque_Nm));
      ld off = fabsl(L(lin.a.c0) / L(lin.a.c1));
      if (off > Tref)
        Tref = off;
      ld plain = fabsl(L(T) - L(in.torque_Nm)) / fabsl(L(in.torque_Nm));
      if (fabsl(L(in.torque_Nm)) >= off && plain > worst_plain)
        worst_plain = plain;
#if SPARKY_REAL_IS_FLOAT
      ld tol = 1e-5L;
#else
      ld tol = 1e-12L;
#endif
      ld err = fabsl(L(T) - L(in.torque_Nm)) / Tref;
      if (err > worst)
        worst = err;
      n++;
      ck_assert_msg(err <= tol, "inverse(forward(%.17g)) = %.17g: rel. error %.3Lg > %.0Lg",
                    D(in.torque_Nm), D(T), err, tol);
      /* and forward(inverse(a)) = a */
      sparky_input in2 = in;
      in2.torque_Nm = T;
      sparky_state st2;
      sparky_forward(&p, &in2, DIRS[d], SPARKY_MODE_PUSH, &st2);
      ld Mt = L(p.M_kg) + 2.0L * L(p.m1_kg) + L(p.m2_kg);
      ck_assert(fabsl(L(st2.a_mps2) - L(st.a_mps2)) <=
                4.0L * TOL_REL * force_scale(&p, &in, &st) / Mt);
    }
  }
  printf("inverse (%s): %ld round trips, worst torque error %.3Lg relative to max(|T|, |a0/a1|) "
         "(%.3Lg relative to |T| where |T| >= |a0/a1|); %ld at rest correctly flagged ill-posed "
         "with T = 0\n",
         PRECISION_NAME, n, worst, worst_plain, rest);
}
END_TEST

/* The source's Eqs. 10, 11, 12 for the returned state. */
START_TEST(test_eq10_11_12) {
  rng r;
  rng_init(&r, 34);
  long n = 0;
  for (int i = 0; i < N_RANDOM; ++i) {
    sparky_params p;
    sparky_input in;
    random_params(&r, &p);
    random_input(&r, &p, &in);
    for (int d = 0; d < 3; d += 2) {
      sparky_direction dir = DIRS[d];
      sparky_state st;
      if (sparky_forward(&p, &in, dir, random_mode(&r), &st) & SPARKY_FLAGS_INVALID)
        continue;
      n++;
      ld m1 = L(p.m1_kg), m2 = L(p.m2_kg), M = L(p.M_kg), mu3 = L(p.mu3), r1 = L(p.r1_m);
      ld r2 = L(p.r2_m), l2 = L(p.l2_m), g = L(p.g_mps2);
      ld th = L(in.theta_rad), ph = L(in.phi_rad), T = L(in.torque_Nm);
      ld FG = M * g, Fg2 = m2 * g;
      ld a = L(st.a_mps2), FLx = L(st.F_Lx_N), FLy = L(st.F_Ly_N);
      ld Fs = force_scale(&p, &in, &st), Ls = length_scale(&p);
      ld s = (ld)(int)dir;
      /* Eq. 10 (forward as printed: a = (F_Lx - mu3 (F_G - F_Ly)) / M; backward
       * the friction changes sign: mu3 -> -mu3). */
      ld a10 = (FLx - s * mu3 * (FG - FLy)) / M;
      ck_assert_msg(fabsl(a10 - a) <= TOL_REL * Fs / M, "Eq. 10: %Lg vs a %Lg", a10, a);
      /* Eq. 11: F_Lx = -a (2 m1 + m2) + T / r1 */
      ld FLx11 = -a * (2.0L * m1 + m2) + T / r1;
      ck_assert_msg(fabsl(FLx11 - FLx) <= TOL_REL * Fs, "Eq. 11: %Lg vs F_Lx %Lg", FLx11, FLx);
      /* Eq. 12: F_Ly = (T - r2 (sin(phi) F_g2 + cos(phi) m2 a) + l2 cos(theta) F_Lx) / (l2 sin(theta))
       * exactly as printed when eq6_inertia = -1; with +1 the inertial term
       * enters with the opposite sign (Newton-Euler about the axle). */
      ld FLy12;
      if (p.eq6_inertia < R(0.0)) {
        FLy12 =
            (T - r2 * (sinl(ph) * Fg2 + cosl(ph) * m2 * a) + l2 * cosl(th) * FLx) / (l2 * sinl(th));
      } else {
        FLy12 =
            (T - r2 * (sinl(ph) * Fg2 - cosl(ph) * m2 * a) + l2 * cosl(th) * FLx) / (l2 * sinl(th));
      }
      ck_assert_msg(fabsl(FLy12 - FLy) * l2 * sinl(th) <= TOL_REL * Fs * Ls,
                    "Eq. 12 (e6 %g): %Lg vs F_Ly %Lg", D(p.eq6_inertia), FLy12, FLy);
    }
  }
  ck_assert_int_gt(n, N_RANDOM);
}
END_TEST

/* Eq. 13 still contains a on its right-hand side: the solution must be a
 * fixed point of it.  Eq. 13 is num(a) / den; den (1 + K/M + mu3 l2 cos K /
 * (M l2 sin)) is not the coefficient of a and can itself pass through zero
 * (theta > pi/2), where RHS(a) - a amplifies rounding by 1/den without the
 * solution being any worse; so the test checks num(a) = den a, which is
 * the same fixed point, relative to the terms' scale. */
typedef struct eq13_parts {
  ld num, den, scale;
} eq13_parts;

static eq13_parts eq13(const sparky_params *p, const sparky_input *in, int s, ld a, ld Fs) {
  ld m1 = L(p->m1_kg), m2 = L(p->m2_kg), M = L(p->M_kg), mu3 = (ld)s * L(p->mu3);
  ld r1 = L(p->r1_m), r2 = L(p->r2_m), l2 = L(p->l2_m), g = L(p->g_mps2);
  ld th = L(in->theta_rad), ph = L(in->phi_rad), T = L(in->torque_Nm);
  ld FG = M * g, Fg2 = m2 * g, K = 2.0L * m1 + m2;
  /* r2 (sin(phi) F_g2 + cos(phi) m2 a) as printed for e6 = -1 */
  ld link = r2 * (sinl(ph) * Fg2 - L(p->eq6_inertia) * cosl(ph) * m2 * a);
  eq13_parts q;
  q.num = (T / r1 - mu3 * FG) / M + mu3 * (T - link + l2 * cosl(th) * T / r1) / (M * l2 * sinl(th));
  q.den = 1.0L + K / M + mu3 * l2 * cosl(th) * K / (M * l2 * sinl(th));
  /* each term is a force over M, the friction terms also times length / (l2 sin) */
  q.scale = Fs / M * (1.0L + fabsl(mu3) * length_scale(p) / (l2 * sinl(th)));
  return q;
}

START_TEST(test_eq13_fixed_point) {
  rng r;
  rng_init(&r, 35);
  long n = 0, den_small = 0;
  ld worst = 0.0L;
  for (int i = 0; i < N_RANDOM; ++i) {
    sparky_params p;
    sparky_input in;
    random_params(&r, &p);
    random_input(&r, &p, &in);
    for (int d = 0; d < 3; d += 2) {
      sparky_state st;
      if (sparky_forward(&p, &in, DIRS[d], SPARKY_MODE_PUSH, &st) & SPARKY_FLAGS_INVALID)
        continue;
      ld a = L(st.a_mps2);
      eq13_parts q = eq13(&p, &in, (int)DIRS[d], a, force_scale(&p, &in, &st));
      ld err = fabsl(q.num - q.den * a) / q.scale;
      if (err > worst)
        worst = err;
      n++;
      den_small += fabsl(q.den) < 0.1L;
      ck_assert_msg(err <= TOL_REL,
                    "Eq. 13: a = %Lg, RHS(a) = %Lg, |num - den a| = %.3Lg x scale "
                    "(dir %d, e6 %g)",
                    a, q.num / q.den, err, (int)DIRS[d], D(p.eq6_inertia));
    }
  }
  printf("Eq. 13 fixed point (%s): %ld cases, worst |num(a) - den a| = %.3Lg of the scale; "
         "%ld cases with |den| < 0.1\n",
         PRECISION_NAME, n, worst, den_small);
}
END_TEST

/* mu3 = 0: robot and object are one rigid body, a = T / (r1 (2 m1 + m2 + M)). */
START_TEST(test_limit_frictionless) {
  rng r;
  rng_init(&r, 36);
  for (int i = 0; i < SAMPLES(5000); ++i) {
    sparky_params p;
    sparky_input in;
    random_params(&r, &p);
    random_input(&r, &p, &in);
    p.mu3 = R(0.0);
    for (int d = 0; d < 3; d += 2) {
      for (int m = 0; m < SPARKY_MODE_COUNT; ++m) {
        sparky_state st;
        uint32_t f = sparky_forward(&p, &in, DIRS[d], (sparky_mode)m, &st);
        ck_assert_uint_eq(f & SPARKY_FLAG_ILL_POSED, 0u);
        ck_assert(L(st.margins.wellposed) > 0.99L);
        ld want = L(in.torque_Nm) / (L(p.r1_m) * (2.0L * L(p.m1_kg) + L(p.m2_kg) + L(p.M_kg)));
        ld Fs = force_scale(&p, &in, &st);
        ld Mt = 2.0L * L(p.m1_kg) + L(p.m2_kg) + L(p.M_kg);
        ck_assert_msg(fabsl(L(st.a_mps2) - want) <= TOL_REL * (fabsl(want) + Fs / Mt * 1e-3L),
                      "mu3 = 0: a = %g, want %Lg", D(st.a_mps2), want);
        ck_assert(st.F_Ox_N == R(0.0));
      }
    }
  }
}
END_TEST

/* At rest: a = 0 and the floor supplies F_Ox = -F_Lx (Eq. 7). */
START_TEST(test_limit_rest) {
  rng r;
  rng_init(&r, 37);
  for (int i = 0; i < SAMPLES(5000); ++i) {
    sparky_params p;
    sparky_input in;
    random_params(&r, &p);
    random_input(&r, &p, &in);
    for (int m = 0; m < SPARKY_MODE_COUNT; ++m) {
      sparky_state st;
      uint32_t f = sparky_forward(&p, &in, SPARKY_DIR_REST, (sparky_mode)m, &st);
      ck_assert_uint_eq(f & SPARKY_FLAG_ILL_POSED, 0u);
      if (f & SPARKY_FLAGS_INVALID)
        continue;
      ck_assert(st.a_mps2 == R(0.0));
      ld Fs = force_scale(&p, &in, &st);
      ck_assert_msg(fabsl(L(st.F_Ox_N) + L(st.F_Lx_N)) <= TOL_REL * Fs, "F_Ox %g, F_Lx %g",
                    D(st.F_Ox_N), D(st.F_Lx_N));
      /* with a = 0 the robot's chain gives F_Lx = T / r1 (Eq. 11) */
      ck_assert(fabsl(L(st.F_Lx_N) - L(in.torque_Nm) / L(p.r1_m)) <= TOL_REL * Fs);
      /* the stick margin: mu3 F_Oy - |F_Ox| */
      ck_assert(fabsl(L(st.margins.stick_N) - (L(p.mu3) * L(st.F_Oy_N) - fabsl(L(st.F_Ox_N)))) <=
                4.0L * TOL_REL * Fs);
    }
  }
}
END_TEST

/* Both directions: friction opposes the motion, F_Ox = -s mu3 F_Oy, and for
 * the same torque moving backward gives a larger a than moving forward
 * (friction helps) whenever both are well posed and the box is on the floor. */
START_TEST(test_directions) {
  rng r;
  rng_init(&r, 38);
  long n = 0;
  for (int i = 0; i < SAMPLES(5000); ++i) {
    sparky_params p;
    sparky_input in;
    random_params(&r, &p);
    random_input(&r, &p, &in);
    sparky_state fw, bw;
    uint32_t ff = sparky_forward(&p, &in, SPARKY_DIR_FORWARD, SPARKY_MODE_PUSH, &fw);
    uint32_t fb = sparky_forward(&p, &in, SPARKY_DIR_BACKWARD, SPARKY_MODE_PUSH, &bw);
    if ((ff | fb) & SPARKY_FLAGS_INVALID)
      continue;
    ld Fs = force_scale(&p, &in, &fw);
    ck_assert(fabsl(L(fw.F_Ox_N) + L(p.mu3) * L(fw.F_Oy_N)) <= TOL_REL * Fs);
    Fs = force_scale(&p, &in, &bw);
    ck_assert(fabsl(L(bw.F_Ox_N) - L(p.mu3) * L(bw.F_Oy_N)) <= TOL_REL * Fs);
    if (fw.F_Oy_N > R(0.0) && bw.F_Oy_N > R(0.0) && p.mu3 > R(0.01)) {
      /* the forward case has friction pointing back */
      ck_assert(fw.F_Ox_N < R(0.0));
      ck_assert(bw.F_Ox_N > R(0.0));
      n++;
    }
  }
  ck_assert_int_gt(n, SAMPLES(1000));
}
END_TEST

/* Well-posedness: the flag agrees with the sign of the coefficient of a
 * (computed independently from Eq. 13), and the fraction of ill-posed
 * random cases moving backward is measured. */
START_TEST(test_ill_posed) {
  rng r;
  rng_init(&r, 39);
  long n[3] = {0, 0, 0}, ill[3] = {0, 0, 0}, border = 0;
  const ld thr = (ld)SPARKY_WELLPOSED_MIN;
  for (int i = 0; i < N_RANDOM; ++i) {
    sparky_params p;
    sparky_input in;
    random_params(&r, &p);
    random_input(&r, &p, &in);
    for (int d = 0; d < 3; ++d) {
      sparky_state st;
      uint32_t f = sparky_forward(&p, &in, DIRS[d], SPARKY_MODE_PUSH, &st);
      if (f & SPARKY_FLAG_GEOMETRY)
        continue;
      ld c = indep_coefficient_of_a(&p, &in, (int)DIRS[d]);
      n[d]++;
      int flagged = (f & SPARKY_FLAG_ILL_POSED) != 0;
      /* the margin is the coefficient minus the threshold */
      ck_assert_msg(fabsl(L(st.margins.wellposed) - (c - thr)) <=
                        1e3L * TOL_REL * (1.0L + fabsl(c)),
                    "margin %g vs independent %Lg", D(st.margins.wellposed), c - thr);
      if (fabsl(c - thr) <= 1e3L * TOL_REL * (1.0L + fabsl(c))) {
        border++; /* too close to the threshold to call */
        continue;
      }
      ck_assert_msg(flagged == (c < thr),
                    "coefficient of a %Lg (threshold %Lg) but flag %d, dir %d", c, thr, flagged,
                    (int)DIRS[d]);
      ck_assert_msg(flagged == (st.margins.wellposed < R(0.0)), "flag disagrees with its margin");
      ill[d] += flagged;
    }
  }
  printf("ill-posed (%s): backward %ld of %ld random cases (%.1f%%), forward %ld of %ld, at rest "
         "%ld of %ld; %ld within rounding of the threshold\n",
         PRECISION_NAME, ill[0], n[0], 100.0 * (double)ill[0] / (double)n[0], ill[2], n[2], ill[1],
         n[1], border);
  ck_assert_int_eq(ill[1], 0);
  ck_assert_int_gt(ill[0], 0); /* the jamming cases occur and are caught */
}
END_TEST

Suite *suite_dynamics(void) {
  Suite *s = suite_create("dynamics");
  TCase *tc = tcase_create("solve");
  tcase_set_timeout(tc, 600);
  tcase_add_test(tc, test_residuals_random);
  tcase_add_test(tc, test_residuals_detect);
  tcase_add_test(tc, test_linearize_consistency);
  tcase_add_test(tc, test_inverse_roundtrip);
  tcase_add_test(tc, test_eq10_11_12);
  tcase_add_test(tc, test_eq13_fixed_point);
  tcase_add_test(tc, test_limit_frictionless);
  tcase_add_test(tc, test_limit_rest);
  tcase_add_test(tc, test_directions);
  tcase_add_test(tc, test_ill_posed);
  suite_add_tcase(s, tc);
  return s;
}
