/* test_constraints.c - the constraint margins against their definitions in
 * sparky.h, the flags against the margins' signs, the centre of pressure
 * against the tip flags, and every flag bit triggered at least once. */
#include <math.h>
#include <stdio.h>

#include "testutil.h"

static const sparky_direction DIRS[3] = {SPARKY_DIR_BACKWARD, SPARKY_DIR_REST, SPARKY_DIR_FORWARD};

/* A margin and its flag: flag => margin < 0; margin >= 0 => no flag; a margin
 * clearly negative (beyond rounding of its scale) => flag. */
static void check_flag(uint32_t flags, uint32_t bit, sparky_real margin, ld scale, const char *name) {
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
  for (int i = 0; i < 10000; ++i) {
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
        if (f & SPARKY_FLAGS_INVALID) continue;
        n++;
        const sparky_margins *g = &st.margins;
        ld Fs = force_scale(&p, &in, &st), Ls = length_scale(&p);
        ld FLx = L(st.F_Lx_N), FLy = L(st.F_Ly_N), FOx = L(st.F_Ox_N), FOy = L(st.F_Oy_N);
        ld h = mode_height(&p, mode), hx = L(p.e_x_m) / 2.0L, hy = L(p.e_y_m) / 2.0L;
        ld mL = h * FLx + hx * FLy - hy * FOx;
        ld tol = 8.0L * TOL_REL;
        /* each margin is what the header defines */
        ck_assert(fabsl(L(g->floor_N) - FOy) <= tol * Fs);
        ck_assert(fabsl(L(g->contact_N) - (mode == SPARKY_MODE_LIFT_PULL ? -FLx : FLx)) <= tol * Fs);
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
          ck_assert_msg(fabsl(L(st.x_p_m) * FOy - mL) <= tol * Fs * Ls, "x_p %g: x_p F_Oy %Lg vs m_L %Lg",
                        D(st.x_p_m), L(st.x_p_m) * FOy, mL);
        }
        /* flags agree with the margins' signs */
        check_flag(f, SPARKY_FLAG_FLOOR, g->floor_N, Fs, "floor");
        check_flag(f, SPARKY_FLAG_CONTACT, g->contact_N, Fs, "contact");
        check_flag(f, SPARKY_FLAG_CONTACT_DIR, g->contact_dir_N, Fs * (1.0L + L(p.mu_L)), "contact_dir");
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
          if (xp > hx + band) ck_assert(f & SPARKY_FLAG_TIP_FRONT);
          if (xp < hx - band) ck_assert(!(f & SPARKY_FLAG_TIP_FRONT));
          if (xp < -hx - band) ck_assert(f & SPARKY_FLAG_TIP_BACK);
          if (xp > -hx + band) ck_assert(!(f & SPARKY_FLAG_TIP_BACK));
        }
      }
    }
  }
  ck_assert_int_gt(n, 50000);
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
    for (unsigned b = 0; b < SPARKY_FLAG_COUNT; ++b) count[b] += (f >> b) & 1u;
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
  for (unsigned b = 0; b < SPARKY_FLAG_COUNT; ++b) printf(" %s %ld", sparky_flag_name(1u << b), count[b]);
  printf("\n");
  for (unsigned b = 0; b < SPARKY_FLAG_COUNT; ++b) {
    if (!(reachable & (1u << b))) continue;
    ck_assert_msg(seen & (1u << b), "flag %s never raised", sparky_flag_name(1u << b));
  }
}
END_TEST

Suite *suite_constraints(void) {
  Suite *s = suite_create("constraints");
  TCase *tc = tcase_create("flags and margins");
  tcase_set_timeout(tc, 600);
  tcase_add_test(tc, test_margins);
  tcase_add_test(tc, test_every_flag);
  suite_add_tcase(s, tc);
  return s;
}
