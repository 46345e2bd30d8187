/* test_constraints.c - the constraint margins against their definitions in
 * sparky.h, the flags against the margins' signs, the centre of pressure
 * against the tip flags, and every flag bit triggered at least once. */
#include <math.h>
#include <stdio.h>

#include "testutil.h"

static const sparky_direction DIRS[3] = {SPARKY_DIR_BACKWARD, SPARKY_DIR_REST, SPARKY_DIR_FORWARD};

/* A margin and its flag: flag => margin < 0; margin >= 0 => no flag; a margin
 * clearly negative (beyond rounding of its scale) => flag. */
static void check_flag(uint32_t flags, uint32_t bit, sparky_real margin, ld scale,
                       const char *name) {
  int set = (flags & bit) != 0u;
  if (set) {
    ck_assert_msg(margin < R(0.0), "%s flagged but margin %g >= 0", name, D(margin));
  }
  if (margin >= R(0.0)) {
    ck_assert_msg(!set, "%s margin %g >= 0 but flagged", name, D(margin));
  }
  if (L(margin) < -1e3L * TOL_REL * scale) {
    ck_assert_msg(set, "%s margin %g (scale %Lg) clearly violated but not flagged", name, D(margin),
                  scale);
  }
}

START_TEST(test_margins) {
  rng r;
  rng_init(&r, 51);
  long n = 0;
  for (int i = 0; i < SAMPLES(10000); ++i) {
    sparky_params p;
    sparky_input in;
    random_params(&r, &p);
    random_input(&r, &p, &in);
    in.torque_Nm = R(D(in.torque_Nm) * 2.0); /* also beyond the limit */
    for (int d = 0; d < 3; ++d) {
      for (int m = 0; m < SPARKY_MODE_COUNT; ++m) {
        sparky_direction dir = DIRS[d];
        sparky_mode mode = (sparky_mode)m;
        sparky_state st;
        uint32_t f = sparky_forward(&p, &in, dir, mode, &st);
        if (f & SPARKY_FLAGS_INVALID)
          continue;
        n++;
        const sparky_margins *g = &st.margins;
        ld Fs = force_scale(&p, &in, &st), Ls = length_scale(&p);
        ld FLx = L(st.F_Lx_N), FLy = L(st.F_Ly_N), FOx = L(st.F_Ox_N), FOy = L(st.F_Oy_N);
        ld h = mode_height(&p, mode), hx = L(p.e_x_m) / 2.0L, hy = L(p.e_y_m) / 2.0L;
        ld mL = h * FLx + hx * FLy - hy * FOx;
        ld tol = 8.0L * TOL_REL;
        /* each margin is what the header defines */
        ck_assert(fabsl(L(g->floor_N) - FOy) <= tol * Fs);
        ck_assert(fabsl(L(g->contact_N) - (mode == SPARKY_MODE_LIFT_PULL ? -FLx : FLx)) <=
                  tol * Fs);
        ld cdir = mode == SPARKY_MODE_PUSH ? L(p.mu_L) * FLx - fabsl(FLy) : FLy;
        ck_assert_msg(fabsl(L(g->contact_dir_N) - cdir) <= tol * Fs * (1.0L + L(p.mu_L)),
                      "contact_dir %g vs %Lg", D(g->contact_dir_N), cdir);
        ck_assert(fabsl(L(g->tip_front_Nm) - (hx * FOy - mL)) <= tol * Fs * Ls);
        ck_assert(fabsl(L(g->tip_back_Nm) - (hx * FOy + mL)) <= tol * Fs * Ls);
        ck_assert(fabsl(L(g->slip_N) - (L(p.mu_w) * L(st.F_Wy_N) - fabsl(L(st.F_Wx_N)))) <=
                  tol * Fs * (1.0L + L(p.mu_w)));
        ck_assert(fabsl(L(g->torque_Nm) - (L(p.T_max_Nm) - fabsl(L(in.torque_Nm)))) <=
                  tol * L(p.T_max_Nm) * 4.0L);
        if (dir == SPARKY_DIR_REST) {
          ck_assert(fabsl(L(g->stick_N) - (L(p.mu3) * FOy - fabsl(FOx))) <= tol * Fs * 2.0L);
        } else {
          ck_assert(g->stick_N == R(0.0));
        }
        /* centre of pressure: Eq. 9 solved for x_p */
        if (fabsl(FOy) > 1e-3L * Fs) {
          ck_assert_msg(fabsl(L(st.x_p_m) * FOy - mL) <= tol * Fs * Ls,
                        "x_p %g: x_p F_Oy %Lg vs m_L %Lg", D(st.x_p_m), L(st.x_p_m) * FOy, mL);
        }
        /* flags agree with the margins' signs */
        check_flag(f, SPARKY_FLAG_FLOOR, g->floor_N, Fs, "floor");
        check_flag(f, SPARKY_FLAG_CONTACT, g->contact_N, Fs, "contact");
        check_flag(f, SPARKY_FLAG_CONTACT_DIR, g->contact_dir_N, Fs * (1.0L + L(p.mu_L)),
                   "contact_dir");
        check_flag(f, SPARKY_FLAG_TIP_FRONT, g->tip_front_Nm, Fs * Ls, "tip_front");
        check_flag(f, SPARKY_FLAG_TIP_BACK, g->tip_back_Nm, Fs * Ls, "tip_back");
        check_flag(f, SPARKY_FLAG_SLIP, g->slip_N, Fs * (1.0L + L(p.mu_w)), "slip");
        check_flag(f, SPARKY_FLAG_TORQUE, g->torque_Nm, L(p.T_max_Nm), "torque");
        check_flag(f, SPARKY_FLAG_STICK, g->stick_N, Fs * (1.0L + L(p.mu3)), "stick");
        check_flag(f, SPARKY_FLAG_GEOMETRY, g->geometry, 1.0L, "geometry");
        check_flag(f, SPARKY_FLAG_ILL_POSED, g->wellposed, 1.0L, "ill_posed");
        /* tipping in terms of the centre of pressure, when the box is clearly on the floor */
        if (FOy > 1e-3L * Fs) {
          ld xp = L(st.x_p_m), band = 1e3L * TOL_REL * Fs * Ls / FOy;
          if (xp > hx + band)
            ck_assert(f & SPARKY_FLAG_TIP_FRONT);
          if (xp < hx - band)
            ck_assert(!(f & SPARKY_FLAG_TIP_FRONT));
          if (xp < -hx - band)
            ck_assert(f & SPARKY_FLAG_TIP_BACK);
          if (xp > -hx + band)
            ck_assert(!(f & SPARKY_FLAG_TIP_BACK));
        }
      }
    }
  }
  ck_assert_int_gt(n, SAMPLES(50000));
}
END_TEST

/* Every flag bit can be raised: torque-dependent ones by random search over
 * wide torques, the others by construction. */
START_TEST(test_every_flag) {
  rng r;
  rng_init(&r, 52);
  uint32_t seen = 0u;
  long count[SPARKY_FLAG_COUNT] = {0};
  for (int i = 0; i < 20000; ++i) {
    sparky_params p;
    sparky_input in;
    random_params(&r, &p);
    random_input(&r, &p, &in);
    in.torque_Nm = R(D(in.torque_Nm) * 3.0);
    sparky_direction dir = random_dir(&r);
    sparky_mode mode = random_mode(&r);
    sparky_state st;
    uint32_t f = sparky_forward(&p, &in, dir, mode, &st);
    sparky_torque_interval range;
    f |= sparky_torque_range(&p, &in, dir, mode, &range);
    seen |= f;
    for (unsigned b = 0; b < SPARKY_FLAG_COUNT; ++b)
      count[b] += (f >> b) & 1u;
  }
  sparky_params p;
  default_params(&p);
  sparky_state st;
  sparky_input in = {R(1e-4), R(0.0), R(1.0)}; /* geometry */
  seen |= sparky_forward(&p, &in, SPARKY_DIR_FORWARD, SPARKY_MODE_PUSH, &st);
  in.theta_rad = R(NAN); /* input */
  seen |= sparky_forward(&p, &in, SPARKY_DIR_FORWARD, SPARKY_MODE_PUSH, &st);
  in.theta_rad = R(1.0);
  sparky_params bad = p;
  bad.M_kg = R(-1.0); /* params */
  seen |= sparky_forward(&bad, &in, SPARKY_DIR_FORWARD, SPARKY_MODE_PUSH, &st);
#if SPARKY_REAL_IS_FLOAT
  /* numeric: a float overflow inside the valid ranges (large friction and
   * link offset on a short lever), found by a deterministic search */
  for (int i = 0; i < 200000 && !(seen & SPARKY_FLAG_NUMERIC); ++i) {
    sparky_params x;
    sparky_input xin;
    extreme_case(&r, &x, &xin);
    seen |= sparky_forward(&x, &xin, random_dir(&r), random_mode(&r), &st);
  }
  const uint32_t reachable = (1u << SPARKY_FLAG_COUNT) - 1u;
#else
  /* NUMERIC cannot occur in double with parameters and inputs in their valid
   * ranges (test_robust checks it never does) */
  const uint32_t reachable = ((1u << SPARKY_FLAG_COUNT) - 1u) & ~(uint32_t)SPARKY_FLAG_NUMERIC;
#endif
  printf("flags (%s) raised in 20000 random cases:", PRECISION_NAME);
  for (unsigned b = 0; b < SPARKY_FLAG_COUNT; ++b)
    printf(" %s %ld", sparky_flag_name(1u << b), count[b]);
  printf("\n");
  for (unsigned b = 0; b < SPARKY_FLAG_COUNT; ++b) {
    if (!(reachable & (1u << b)))
      continue;
    ck_assert_msg(seen & (1u << b), "flag %s never raised", sparky_flag_name(1u << b));
  }
}
END_TEST

/* sparky.h, sparky_linear.constraint: the flag bit of each index (the table
 * below is the header's), the margin of sparky_margins it feeds (the smaller
 * of a pair), and the bit it gives to lo_bits / hi_bits of the torque range.
 * Each constraint in turn becomes the only bound, T >= 1 or T <= -1, of a
 * linearisation whose others always hold (any sparky_linear is accepted). */
static const uint32_t HEADER_CONSTRAINT_BIT[SPARKY_CONSTRAINT_COUNT] = {
    SPARKY_FLAG_FLOOR,     SPARKY_FLAG_CONTACT,  SPARKY_FLAG_CONTACT_DIR, SPARKY_FLAG_CONTACT_DIR,
    SPARKY_FLAG_TIP_FRONT, SPARKY_FLAG_TIP_BACK, SPARKY_FLAG_SLIP,        SPARKY_FLAG_SLIP,
    SPARKY_FLAG_TORQUE,    SPARKY_FLAG_TORQUE,   SPARKY_FLAG_STICK,       SPARKY_FLAG_STICK};

static sparky_real margin_of_flag(const sparky_margins *g, uint32_t bit) {
  switch (bit) {
  case SPARKY_FLAG_FLOOR: return g->floor_N;
  case SPARKY_FLAG_CONTACT: return g->contact_N;
  case SPARKY_FLAG_CONTACT_DIR: return g->contact_dir_N;
  case SPARKY_FLAG_TIP_FRONT: return g->tip_front_Nm;
  case SPARKY_FLAG_TIP_BACK: return g->tip_back_Nm;
  case SPARKY_FLAG_SLIP: return g->slip_N;
  case SPARKY_FLAG_TORQUE: return g->torque_Nm;
  default: return g->stick_N;
  }
}

START_TEST(test_constraint_index_to_flag) {
  sparky_params p;
  default_params(&p);
  sparky_input in = {R(1.2), R(0.05), R(0.0)};
  sparky_linear base;
  ck_assert_uint_eq(sparky_linearize(&p, &in, SPARKY_DIR_FORWARD, SPARKY_MODE_PUSH, &base), 0u);
  for (int k = 0; k < SPARKY_CONSTRAINT_COUNT; ++k) {
    uint32_t bit = HEADER_CONSTRAINT_BIT[k];
    for (int side = 0; side < 2; ++side) {
      sparky_linear lin = base;
      for (int j = 0; j < SPARKY_CONSTRAINT_COUNT; ++j) {
        lin.constraint[j].c0 = R(100.0);
        lin.constraint[j].c1 = R(0.0);
      }
      /* side 0: -1 + T >= 0 (T >= 1); side 1: -1 - T >= 0 (T <= -1) */
      lin.constraint[k].c0 = R(-1.0);
      lin.constraint[k].c1 = side == 0 ? R(1.0) : R(-1.0);
      sparky_torque_interval rg;
      uint32_t f = sparky_linear_torque_range(&lin, &rg);
      ck_assert_msg(!(f & SPARKY_FLAG_INFEASIBLE), "constraint %d side %d: infeasible", k, side);
      if (side == 0) {
        ck_assert_msg(rg.lo_Nm == R(1.0) && rg.lo_bits == bit,
                      "constraint %d: lo %g lo_bits 0x%x, want 1 and 0x%x", k, D(rg.lo_Nm),
                      rg.lo_bits, bit);
        ck_assert_uint_eq(rg.hi_bits, 0u); /* nothing bounds it from above */
      } else {
        ck_assert_msg(rg.hi_Nm == R(-1.0) && rg.hi_bits == bit,
                      "constraint %d: hi %g hi_bits 0x%x, want -1 and 0x%x", k, D(rg.hi_Nm),
                      rg.hi_bits, bit);
        ck_assert_uint_eq(rg.lo_bits, 0u);
      }
      /* violated by 1 at T = 0: its flag only, its margin -1, the others 100 */
      sparky_state st;
      uint32_t fs = sparky_linear_evaluate(&lin, R(0.0), &st);
      ck_assert_msg((fs & TORQUE_FLAGS) == bit, "constraint %d side %d: flags 0x%x, want 0x%x", k,
                    side, fs, bit);
      for (unsigned b = 0; b < 8; ++b) {
        sparky_real want = (1u << b) == bit ? R(-1.0) : R(100.0);
        ck_assert_msg(margin_of_flag(&st.margins, 1u << b) == want,
                      "constraint %d: margin %s %g, want %g", k, sparky_flag_name(1u << b),
                      D(margin_of_flag(&st.margins, 1u << b)), D(want));
      }
      /* and satisfied at the end of the range: no flag */
      fs = sparky_linear_evaluate(&lin, side == 0 ? rg.lo_Nm : rg.hi_Nm, &st);
      ck_assert_uint_eq(fs & TORQUE_FLAGS, 0u);
    }
  }
}
END_TEST

/* sparky_state.x_p_m: m_L / F_Oy, and 0 when |F_Oy| <= 1e-30 N (sparky.h).
 * F_Oy and m_L set by hand on a valid linearisation, evaluated at T = 0. */
START_TEST(test_centre_of_pressure_zero_floor) {
  sparky_params p;
  default_params(&p);
  sparky_input in = {R(1.2), R(0.05), R(0.0)};
  sparky_linear base;
  ck_assert_uint_eq(sparky_linearize(&p, &in, SPARKY_DIR_FORWARD, SPARKY_MODE_PUSH, &base), 0u);
  const struct {
    double F_Oy, m_L, x_p;
  } cases[] = {{0.0, 3.0, 0.0},     {-0.0, 3.0, 0.0},      {1e-30, 3.0, 0.0}, {-1e-30, 3.0, 0.0},
               {4e-30, 2e-30, 0.5}, {-4e-30, 2e-30, -0.5}, {8.0, 2.0, 0.25},  {-8.0, 2.0, -0.25}};
  for (size_t i = 0; i < sizeof cases / sizeof cases[0]; ++i) {
    sparky_linear lin = base;
    lin.F_Oy.c0 = R(cases[i].F_Oy);
    lin.F_Oy.c1 = R(0.0);
    lin.tip_moment.c0 = R(cases[i].m_L);
    lin.tip_moment.c1 = R(0.0);
    sparky_state st;
    sparky_linear_evaluate(&lin, R(0.0), &st);
    ck_assert_msg(fabsl(L(st.x_p_m) - (ld)cases[i].x_p) <= 4.0L * TOL_REL * fabsl((ld)cases[i].x_p),
                  "F_Oy %g, m_L %g: x_p %g, want %g", cases[i].F_Oy, cases[i].m_L, D(st.x_p_m),
                  cases[i].x_p);
  }
}
END_TEST

Suite *suite_constraints(void) {
  Suite *s = suite_create("constraints");
  TCase *tc = tcase_create("flags and margins");
  tcase_set_timeout(tc, 600);
  tcase_add_test(tc, test_margins);
  tcase_add_test(tc, test_every_flag);
  tcase_add_test(tc, test_constraint_index_to_flag);
  tcase_add_test(tc, test_centre_of_pressure_zero_floor);
  suite_add_tcase(s, tc);
  return s;
}
