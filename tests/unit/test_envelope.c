/* test_envelope.c - sparky_torque_range, sparky_envelope, sparky_push_pull
 * and sparky_corner_tip_lift: the feasible interval against forward
 * evaluations inside and just outside it, the envelope against a dense scan,
 * and the source's Eqs. 14 and 15 at the tipping threshold. */
#include <math.h>
#include <stdio.h>

#include "testutil.h"

static const sparky_direction DIRS[3] = {SPARKY_DIR_BACKWARD, SPARKY_DIR_REST, SPARKY_DIR_FORWARD};

#if SPARKY_REAL_IS_FLOAT
#define STEP_REL 1e-3 /* "just outside": beyond float rounding of the bound */
#else
#define STEP_REL 1e-8
#endif

static uint32_t forward_at(const sparky_params *p, const sparky_input *in, sparky_direction dir,
                           sparky_mode mode, sparky_real T, sparky_state *st) {
  sparky_input x = *in;
  x.torque_Nm = T;
  return sparky_forward(p, &x, dir, mode, st);
}

/* The test's own interval from the affine constraints of sparky_linearize:
 * lo = max over c1 > 0 of -c0/c1, hi = min over c1 < 0, and never-satisfied
 * constant constraints. */
static void own_interval(const sparky_linear *lin, ld *lo, ld *hi, int *never) {
  *lo = -INFINITY;
  *hi = INFINITY;
  *never = 0;
  for (int i = 0; i < SPARKY_CONSTRAINT_COUNT; ++i) {
    ld c0 = L(lin->constraint[i].c0), c1 = L(lin->constraint[i].c1);
    if (c1 > 0.0L) {
      if (-c0 / c1 > *lo)
        *lo = -c0 / c1;
    } else if (c1 < 0.0L) {
      if (-c0 / c1 < *hi)
        *hi = -c0 / c1;
    } else if (c0 < 0.0L) {
      *never = 1;
    }
  }
}

START_TEST(test_torque_range) {
  rng r;
  rng_init(&r, 61);
  long feasible = 0, infeasible = 0, scanned_empty = 0;
  for (int i = 0; i < SAMPLES(6000); ++i) {
    sparky_params p;
    sparky_input in;
    random_params(&r, &p);
    random_input(&r, &p, &in);
    sparky_direction dir = DIRS[i % 3];
    sparky_mode mode = (sparky_mode)((i / 3) % SPARKY_MODE_COUNT);
    sparky_torque_interval rg;
    uint32_t f = sparky_torque_range(&p, &in, dir, mode, &rg);
    ck_assert_uint_eq(f, rg.flags);
    ck_assert(is_finite_real(rg.lo_Nm) && is_finite_real(rg.hi_Nm));
    sparky_linear lin;
    sparky_linearize(&p, &in, dir, mode, &lin);
    ck_assert_uint_eq(f & ~(uint32_t)SPARKY_FLAG_INFEASIBLE, lin.flags);
    ld olo, ohi;
    int never;
    own_interval(&lin, &olo, &ohi, &never);
    sparky_real Tm = p.T_max_Nm;
    if (f & SPARKY_FLAG_INFEASIBLE) {
      infeasible++;
      ck_assert(rg.lo_Nm == R(0.0) && rg.hi_Nm == R(0.0));
      ck_assert_uint_eq(rg.lo_bits | rg.hi_bits, 0u);
      if (f & SPARKY_FLAGS_INVALID)
        continue;
      /* the test's own interval is empty too (beyond rounding) */
      ld tolT = 10.0L * STEP_REL * (fabsl(olo) + fabsl(ohi) + L(Tm));
      ck_assert_msg(never || olo > ohi - tolT, "reported infeasible but [%Lg, %Lg]", olo, ohi);
      if (!never && olo < ohi + tolT)
        continue; /* too close to call */
      /* and a dense scan over the torque limits finds no feasible torque */
      for (int k = 0; k <= 400; ++k) {
        sparky_state st;
        sparky_real T = R(-D(Tm) + 2.0 * D(Tm) * k / 400.0);
        uint32_t ff = forward_at(&p, &in, dir, mode, T, &st);
        ck_assert_msg(ff & TORQUE_FLAGS, "infeasible but T = %g satisfies every constraint", D(T));
      }
      scanned_empty++;
      continue;
    }
    feasible++;
    ld lo = L(rg.lo_Nm), hi = L(rg.hi_Nm);
    ck_assert_msg(lo <= hi, "lo %Lg > hi %Lg", lo, hi);
    ck_assert(lo >= -L(Tm) && hi <= L(Tm));
    ck_assert_msg(fabsl(lo - olo) <= 1e-6L * (fabsl(lo) + 1e-3L * L(Tm)) + 8.0L * TOL_REL * L(Tm) &&
                      fabsl(hi - ohi) <=
                          1e-6L * (fabsl(hi) + 1e-3L * L(Tm)) + 8.0L * TOL_REL * L(Tm),
                  "range [%Lg, %Lg] vs own [%Lg, %Lg]", lo, hi, olo, ohi);
    ck_assert_uint_ne(rg.lo_bits, 0u);
    ck_assert_uint_ne(rg.hi_bits, 0u);
    ck_assert_uint_eq(rg.lo_bits & ~(uint32_t)TORQUE_FLAGS, 0u);
    ck_assert_uint_eq(rg.hi_bits & ~(uint32_t)TORQUE_FLAGS, 0u);
    /* every torque strictly inside is feasible */
    for (int k = 1; k < 64; ++k) {
      sparky_state st;
      sparky_real T = R((double)(lo + (hi - lo) * (ld)k / 64.0L));
      if (L(T) <= lo || L(T) >= hi)
        continue;
      uint32_t ff = forward_at(&p, &in, dir, mode, T, &st);
      ck_assert_msg((ff & TORQUE_FLAGS) == 0u, "T = %g inside [%Lg, %Lg] flagged 0x%x", D(T), lo,
                    hi, ff);
    }
    /* the ends themselves are feasible (sparky.h: ends included) */
    {
      sparky_state end;
      uint32_t fl = forward_at(&p, &in, dir, mode, rg.lo_Nm, &end);
      ck_assert_msg((fl & TORQUE_FLAGS) == 0u, "T = lo = %Lg flagged 0x%x", lo, fl);
      fl = forward_at(&p, &in, dir, mode, rg.hi_Nm, &end);
      ck_assert_msg((fl & TORQUE_FLAGS) == 0u, "T = hi = %Lg flagged 0x%x", hi, fl);
    }
    /* just outside is not, and the named bounding constraint is the one violated */
    sparky_state st;
    ld dlo = STEP_REL * (fabsl(lo) + 1e-3L * L(Tm)), dhi = STEP_REL * (fabsl(hi) + 1e-3L * L(Tm));
    uint32_t flo = forward_at(&p, &in, dir, mode, R((double)(lo - dlo)), &st);
    uint32_t fhi = forward_at(&p, &in, dir, mode, R((double)(hi + dhi)), &st);
    ck_assert_msg(flo & rg.lo_bits, "T just below lo = %Lg: flags 0x%x, lo_bits 0x%x", lo, flo,
                  rg.lo_bits);
    ck_assert_msg(fhi & rg.hi_bits, "T just above hi = %Lg: flags 0x%x, hi_bits 0x%x", hi, fhi,
                  rg.hi_bits);
  }
  printf(
      "torque range (%s): %ld feasible intervals checked inside and just outside, %ld infeasible "
      "(%ld valid ones confirmed by a 401-point scan)\n",
      PRECISION_NAME, feasible, infeasible, scanned_empty);
  ck_assert_int_gt(feasible, SAMPLES(500));
  ck_assert_int_gt(scanned_empty, SAMPLES(100));
}
END_TEST

/* A constraint c0 + c1 T >= 0 with c1 = 0 holds for every torque or for
 * none: with c0 < 0 the feasible set is empty (INFEASIBLE, lo = hi = 0, no
 * bounding bits), with c0 >= 0 the range is what the other constraints
 * give.  The linearisation is the default Sparky's plain forward push with
 * one constraint replaced (any sparky_linear is accepted). */
START_TEST(test_torque_range_constant_constraint) {
  sparky_params p;
  default_params(&p);
  sparky_input in = {R(1.2), R(0.05), R(0.0)};
  sparky_linear lin;
  ck_assert_uint_eq(sparky_linearize(&p, &in, SPARKY_DIR_FORWARD, SPARKY_MODE_PUSH, &lin), 0u);
  sparky_torque_interval base;
  ck_assert_uint_eq(sparky_linear_torque_range(&lin, &base), 0u);
  ck_assert(base.lo_Nm < base.hi_Nm);
  for (int k = 0; k < SPARKY_CONSTRAINT_COUNT; ++k) {
    sparky_linear x = lin;
    x.constraint[k].c0 = R(-1.0);
    x.constraint[k].c1 = R(0.0);
    sparky_torque_interval rg;
    uint32_t f = sparky_linear_torque_range(&x, &rg);
    ck_assert_msg(f & SPARKY_FLAG_INFEASIBLE,
                  "constraint %d never satisfied but range [%g, %g] flags 0x%x", k, D(rg.lo_Nm),
                  D(rg.hi_Nm), f);
    ck_assert(rg.lo_Nm == R(0.0) && rg.hi_Nm == R(0.0));
    ck_assert_uint_eq(rg.lo_bits | rg.hi_bits, 0u);
    sparky_envelope_result env;
    ck_assert(sparky_linear_envelope(&x, &env) & SPARKY_FLAG_INFEASIBLE);
    ck_assert(env.a_mps2 == R(0.0) && env.torque_Nm == R(0.0) && env.limit_bits == 0u);
    /* always satisfied: the interval of the others, which the replaced one
     * may have bounded (so it can only widen) */
    x.constraint[k].c0 = R(1.0);
    f = sparky_linear_torque_range(&x, &rg);
    ck_assert_uint_eq(f & SPARKY_FLAG_INFEASIBLE, 0u);
    ck_assert(rg.lo_Nm <= base.lo_Nm && rg.hi_Nm >= base.hi_Nm);
  }
}
END_TEST

START_TEST(test_envelope_best) {
  rng r;
  rng_init(&r, 62);
  long feasible = 0, scanned = 0, bound = 0;
  for (int i = 0; i < SAMPLES(4000); ++i) {
    sparky_params p;
    sparky_input in;
    random_params(&r, &p);
    random_input(&r, &p, &in);
    sparky_direction dir = DIRS[i % 3];
    sparky_mode mode = (sparky_mode)((i / 3) % SPARKY_MODE_COUNT);
    sparky_envelope_result env;
    sparky_torque_interval rg;
    uint32_t f = sparky_envelope(&p, &in, dir, mode, &env);
    sparky_torque_range(&p, &in, dir, mode, &rg);
    ck_assert_uint_eq(f, env.flags);
    ck_assert_uint_eq(f, rg.flags);
    ck_assert(env.range.lo_Nm == rg.lo_Nm && env.range.hi_Nm == rg.hi_Nm);
    ck_assert(env.range.lo_bits == rg.lo_bits && env.range.hi_bits == rg.hi_bits);
    if (f & SPARKY_FLAG_INFEASIBLE) {
      ck_assert(env.a_mps2 == R(0.0) && env.torque_Nm == R(0.0));
      ck_assert_uint_eq(env.limit_bits, 0u);
      continue;
    }
    feasible++;
    ck_assert(env.torque_Nm >= rg.lo_Nm && env.torque_Nm <= rg.hi_Nm);
    /* the state is the forward solution at the returned torque */
    sparky_state st;
    uint32_t ff = forward_at(&p, &in, dir, mode, env.torque_Nm, &st);
    ck_assert(st.a_mps2 == env.a_mps2 && env.state.a_mps2 == env.a_mps2);
    ck_assert_uint_eq(ff, env.state.flags);
    ck_assert_msg((ff & TORQUE_FLAGS) == 0u, "envelope torque %g violates 0x%x", D(env.torque_Nm),
                  ff);
    if (dir == SPARKY_DIR_REST) {
      ck_assert(env.a_mps2 == R(0.0));
      sparky_real hold = rg.lo_Nm > R(0.0) ? rg.lo_Nm : (rg.hi_Nm < R(0.0) ? rg.hi_Nm : R(0.0));
      ck_assert(env.torque_Nm == hold);
      continue;
    }
    ck_assert_uint_ne(env.limit_bits, 0u);
    /* each constraint named in limit_bits binds: its margin at the optimum is
     * zero within rounding (a bit that does not bind would be a wrong name) */
    {
      const sparky_margins *g = &env.state.margins;
      ld Fs = force_scale(&p, &in, &env.state), Ls = length_scale(&p);
      const sparky_real mg[8] = {g->floor_N,     g->contact_N, g->contact_dir_N, g->tip_front_Nm,
                                 g->tip_back_Nm, g->slip_N,    g->torque_Nm,     g->stick_N};
      const ld sc[8] = {Fs,
                        Fs,
                        Fs * (1.0L + L(p.mu_L)),
                        Fs * Ls,
                        Fs * Ls,
                        Fs * (1.0L + L(p.mu_w)),
                        L(p.T_max_Nm),
                        Fs * (1.0L + L(p.mu3))};
      for (unsigned k = 0; k < 8; ++k) {
        if (!(env.limit_bits & (1u << k)))
          continue;
        ck_assert_msg(fabsl(L(mg[k])) <= 1e3L * TOL_REL * sc[k],
                      "limit bit %s named but its margin at T = %g is %g (range [%g, %g], lo_bits "
                      "0x%x, hi_bits 0x%x)",
                      sparky_flag_name(1u << k), D(env.torque_Nm), D(mg[k]), D(rg.lo_Nm),
                      D(rg.hi_Nm), rg.lo_bits, rg.hi_bits);
        bound++;
      }
    }
    /* no feasible torque of a dense scan over the limits does better */
    ld s = (ld)(int)dir;
    ld best = s * L(env.a_mps2);
    ld Mt = L(p.M_kg) + 2.0L * L(p.m1_kg) + L(p.m2_kg);
    ld atol = 8.0L * TOL_REL * force_scale(&p, &in, &st) / Mt;
    sparky_real Tm = p.T_max_Nm;
    for (int k = 0; k <= 400; ++k) {
      sparky_real T = R(-D(Tm) + 2.0 * D(Tm) * k / 400.0);
      uint32_t fk = forward_at(&p, &in, dir, mode, T, &st);
      if (fk & (TORQUE_FLAGS | SPARKY_FLAGS_INVALID))
        continue;
      scanned++;
      ck_assert_msg(s * L(st.a_mps2) <= best + atol,
                    "T = %g gives a = %g, better than the envelope's "
                    "%g at T = %g",
                    D(T), D(st.a_mps2), D(env.a_mps2), D(env.torque_Nm));
    }
  }
  printf("envelope (%s): %ld feasible cases, %ld feasible scan points none better than the "
         "envelope; %ld named limits binding at the optimum\n",
         PRECISION_NAME, feasible, scanned, bound);
  ck_assert_int_gt(feasible, SAMPLES(300));
  ck_assert_int_gt(bound, SAMPLES(200));
}
END_TEST

START_TEST(test_push_pull) {
  rng r;
  rng_init(&r, 63);
  long winners[4] = {0, 0, 0, 0}, ties = 0;
  for (int i = 0; i < 4000; ++i) {
    sparky_params p;
    sparky_input in;
    random_params(&r, &p);
    random_input(&r, &p, &in);
    if (i % 2 == 0)
      default_params(&p);
    sparky_strategy_comparison cmp;
    uint32_t f = sparky_push_pull(&p, &in, &cmp);
    const sparky_direction dir[3] = {SPARKY_DIR_FORWARD, SPARKY_DIR_FORWARD, SPARKY_DIR_BACKWARD};
    uint32_t invalid = 0u, mask = 0u;
    int win = -1, tie = 0;
    ld best = 0.0L;
    for (int m = 0; m < SPARKY_MODE_COUNT; ++m) {
      sparky_envelope_result env;
      uint32_t fe = sparky_envelope(&p, &in, dir[m], (sparky_mode)m, &env);
      ck_assert_uint_eq(fe, cmp.env[m].flags);
      ck_assert(env.a_mps2 == cmp.env[m].a_mps2 && env.torque_Nm == cmp.env[m].torque_Nm);
      invalid |= fe & SPARKY_FLAGS_INVALID;
      int ok = (fe & SPARKY_FLAG_INFEASIBLE) == 0u;
      ld gain = ok ? (m == SPARKY_MODE_LIFT_PULL ? -L(env.a_mps2) : L(env.a_mps2)) : 0.0L;
      ck_assert(L(cmp.gain_mps2[m]) == gain);
      if (ok) {
        mask |= 1u << m;
        if (win < 0 || gain > best) {
          win = m;
          best = gain;
        } else if (gain == best) {
          tie = 1; /* ties go to the lower index (sparky.h) */
        }
      }
    }
    ck_assert_uint_eq(f, invalid);
    ck_assert_uint_eq(cmp.feasible_mask, mask);
    ck_assert_int_eq(cmp.winner, win);
    winners[win + 1]++;
    ties += tie;
  }
  printf(
      "push-pull (%s): winners none %ld, push %ld, lift-push %ld, lift-pull %ld; %ld ties for the "
      "best gain\n",
      PRECISION_NAME, winners[0], winners[1], winners[2], winners[3], ties);
  /* push and lift-push share a(T), so equal gains are common: the tie rule is exercised */
  ck_assert_int_gt(ties, 10);
}
END_TEST

START_TEST(test_corner_tip_lift_formula) {
  rng r;
  rng_init(&r, 64);
  for (int i = 0; i < 10000; ++i) {
    sparky_real mu = R(rng_uniform(&r, 0.0, 1.5));
    sparky_real FOy = R(rng_uniform(&r, -100.0, 1000.0));
    sparky_real FLx = R(rng_uniform(&r, -500.0, 500.0));
    ld tol = 4.0L * TOL_REL * (fabsl(L(FOy)) * (1.0L + L(mu)) + fabsl(L(FLx)));
    /* Eq. 14 (dF = 0): pushing forward */
    ck_assert(fabsl(L(sparky_corner_tip_lift(mu, FOy, FLx, SPARKY_DIR_FORWARD)) -
                    (L(FOy) * (1.0L - L(mu)) - L(FLx))) <= tol);
    /* Eq. 15: pulling backward */
    ck_assert(fabsl(L(sparky_corner_tip_lift(mu, FOy, FLx, SPARKY_DIR_BACKWARD)) -
                    (L(FOy) * (1.0L + L(mu)) - L(FLx))) <= tol);
    /* at rest no friction moment */
    ck_assert(fabsl(L(sparky_corner_tip_lift(mu, FOy, FLx, SPARKY_DIR_REST)) - (L(FOy) - L(FLx))) <=
              tol);
    /* any other direction value: the moment balance with F_Ox = 0, as at rest */
    static const int other[] = {-2, 2, 3, 100, -100, 2147483647, -2147483647 - 1};
    for (size_t k = 0; k < sizeof other / sizeof other[0]; ++k) {
      sparky_real got = sparky_corner_tip_lift(mu, FOy, FLx, (sparky_direction)other[k]);
      ck_assert_msg(fabsl(L(got) - (L(FOy) - L(FLx))) <= tol, "dir %d: %g, want F_Oy - F_Lx = %Lg",
                    other[k], D(got), L(FOy) - L(FLx));
    }
  }
}
END_TEST

/* A bare formula (sparky.h): a NaN or infinite argument is not hidden. */
START_TEST(test_corner_tip_lift_not_finite) {
  const sparky_direction d[3] = {SPARKY_DIR_FORWARD, SPARKY_DIR_BACKWARD, SPARKY_DIR_REST};
  for (int k = 0; k < 3; ++k) {
    ck_assert(isnan(D(sparky_corner_tip_lift(R(0.4), R(100.0), R(NAN), d[k]))));
    ck_assert(isnan(D(sparky_corner_tip_lift(R(0.4), R(NAN), R(30.0), d[k]))));
    ck_assert(!is_finite_real(sparky_corner_tip_lift(R(0.4), R(INFINITY), R(30.0), d[k])));
    ck_assert(!is_finite_real(sparky_corner_tip_lift(R(0.4), R(100.0), R(-INFINITY), d[k])));
  }
  ck_assert(isnan(D(sparky_corner_tip_lift(R(NAN), R(100.0), R(30.0), SPARKY_DIR_FORWARD))));
}
END_TEST

/* Eqs. 14 and 15 from the solver's own states: a square box held at the
 * corner, at the torque where the tip-front margin is exactly zero. */
START_TEST(test_eq14_15_at_threshold) {
  rng r;
  rng_init(&r, 65);
  long n[2] = {0, 0};
  for (int i = 0; i < 20000 && (n[0] < 2000 || n[1] < 2000); ++i) {
    sparky_params p;
    sparky_input in;
    random_params(&r, &p);
    p.e_y_m = p.e_x_m; /* square box */
    p.l_L_m = R(0.0);
    random_input(&r, &p, &in);
    int pull = i % 2;
    sparky_direction dir = pull ? SPARKY_DIR_BACKWARD : SPARKY_DIR_FORWARD;
    sparky_mode mode = pull ? SPARKY_MODE_LIFT_PULL : SPARKY_MODE_LIFT_PUSH;
    sparky_linear lin;
    if (sparky_linearize(&p, &in, dir, mode, &lin) & SPARKY_FLAGS_INVALID)
      continue;
    sparky_affine tip = lin.constraint[4]; /* tip front: (e_x/2) F_Oy - m_L */
    if (fabsl(L(tip.c1)) < 1e-9L)
      continue;
    ld Tstar = -L(tip.c0) / L(tip.c1);
    if (fabsl(Tstar) > 1e5L)
      continue;
    sparky_state st;
    in.torque_Nm = R((double)Tstar);
    if (sparky_forward(&p, &in, dir, mode, &st) & SPARKY_FLAGS_INVALID)
      continue;
    ld Fs = force_scale(&p, &in, &st), Ls = length_scale(&p);
    ck_assert_msg(fabsl(L(st.margins.tip_front_Nm)) <= 8.0L * TOL_REL * Fs * Ls,
                  "tip margin %g at the threshold", D(st.margins.tip_front_Nm));
    ld FOy = L(st.F_Oy_N), FLx = L(st.F_Lx_N), FLy = L(st.F_Ly_N), mu = L(p.mu3);
    ld want = pull ? FOy * (1.0L + mu) - FLx : FOy * (1.0L - mu) - FLx; /* Eq. 15 : Eq. 14 */
    ck_assert_msg(fabsl(FLy - want) <= 8.0L * TOL_REL * Fs * (1.0L + mu) * Ls / L(p.e_x_m),
                  "Eq. %d: F_Ly %Lg, F_Oy (1 %c mu3) - F_Lx = %Lg", pull ? 15 : 14, FLy,
                  pull ? '+' : '-', want);
    ld lib = L(sparky_corner_tip_lift(p.mu3, st.F_Oy_N, st.F_Lx_N, dir));
    ck_assert(fabsl(FLy - lib) <= 8.0L * TOL_REL * Fs * (1.0L + mu) * Ls / L(p.e_x_m));
    /* the floor reaction sits at the front corner */
    ck_assert(fabsl((L(st.x_p_m) - L(p.e_x_m) / 2.0L) * FOy) <= 8.0L * TOL_REL * Fs * Ls);
    n[pull]++;
  }
  printf("Eqs. 14/15 (%s): %ld pushing-forward and %ld pulling-backward states at the tipping "
         "threshold\n",
         PRECISION_NAME, n[0], n[1]);
  ck_assert_int_ge(n[0], 1000);
  ck_assert_int_ge(n[1], 1000);
}
END_TEST

Suite *suite_envelope(void) {
  Suite *s = suite_create("envelope");
  TCase *tc = tcase_create("range, envelope, push-pull");
  tcase_set_timeout(tc, 600);
  tcase_add_test(tc, test_torque_range);
  tcase_add_test(tc, test_torque_range_constant_constraint);
  tcase_add_test(tc, test_envelope_best);
  tcase_add_test(tc, test_push_pull);
  tcase_add_test(tc, test_corner_tip_lift_formula);
  tcase_add_test(tc, test_corner_tip_lift_not_finite);
  tcase_add_test(tc, test_eq14_15_at_threshold);
  suite_add_tcase(s, tc);
  return s;
}
