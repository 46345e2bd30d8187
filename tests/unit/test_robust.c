/* test_robust.c - bad input of every kind: singular theta, NaN and infinite
 * inputs and parameters, out-of-range enums, huge and tiny values.  Every
 * function must raise a flag and return finite numbers (never NaN/inf). */
#include <float.h>
#include <limits.h>
#include <math.h>
#include <stdio.h>

#include "testutil.h"

#if SPARKY_REAL_IS_FLOAT
#define REAL_MAX FLT_MAX
#define REAL_TINY 1e-40 /* subnormal in float */
#else
#define REAL_MAX DBL_MAX
#define REAL_TINY 1e-310 /* subnormal in double */
#endif

static int interval_finite(const sparky_torque_interval *r) {
  return is_finite_real(r->lo_Nm) && is_finite_real(r->hi_Nm);
}

static int envelope_finite(const sparky_envelope_result *e) {
  return is_finite_real(e->a_mps2) && is_finite_real(e->torque_Nm) && interval_finite(&e->range) &&
         state_all_finite(&e->state);
}

/* Run every hot function on one case; check every output is finite and that
 * `want` (a flag bit, or 0) is raised by each function it concerns.  Returns
 * the forward flags. */
static uint32_t run_all(const sparky_params *p, const sparky_input *in, sparky_direction dir,
                        sparky_mode mode, uint32_t want, const char *what) {
  /* a bad direction or mode (not reaching push_pull, or the inverse for a mode) */
  int mode_only = (int)mode < 0 || (int)mode >= SPARKY_MODE_COUNT || (int)dir < -1 || (int)dir > 1;
  sparky_linear lin;
  sparky_state st;
  sparky_torque_interval range;
  sparky_envelope_result env;
  sparky_strategy_comparison cmp;
  sparky_real T = R(NAN);
  uint32_t fl = sparky_linearize(p, in, dir, mode, &lin);
  uint32_t ff = sparky_forward(p, in, dir, mode, &st);
  uint32_t fi = sparky_inverse(p, in, dir, in->torque_Nm / R(100.0), &T);
  uint32_t fr = sparky_torque_range(p, in, dir, mode, &range);
  uint32_t fe = sparky_envelope(p, in, dir, mode, &env);
  uint32_t fp = sparky_push_pull(p, in, &cmp);
  ck_assert_msg(state_all_finite(&st), "%s: forward output not finite (flags 0x%x)", what, ff);
  ck_assert_msg(is_finite_real(T), "%s: inverse torque not finite", what);
  ck_assert_msg(interval_finite(&range), "%s: torque range not finite: [%g, %g] flags 0x%x", what,
                D(range.lo_Nm), D(range.hi_Nm), fr);
  ck_assert_msg(envelope_finite(&env), "%s: envelope not finite: a %g T %g range [%g, %g]", what,
                D(env.a_mps2), D(env.torque_Nm), D(env.range.lo_Nm), D(env.range.hi_Nm));
  for (int m = 0; m < SPARKY_MODE_COUNT; ++m) {
    ck_assert_msg(envelope_finite(&cmp.env[m]) && is_finite_real(cmp.gain_mps2[m]),
                  "%s: push-pull mode %d not finite", what, m);
  }
  ck_assert(cmp.winner >= -1 && cmp.winner < SPARKY_MODE_COUNT);
  ck_assert_msg(linear_all_finite(&lin),
                "%s: linearize output not finite (flags 0x%x; r1 %g, T %g: a = %g + %g T)", what, fl,
                D(p->r1_m), D(in->torque_Nm), D(lin.a.c0), D(lin.a.c1));
  if (want != 0u) {
    ck_assert_msg(fl & want, "%s: linearize flags 0x%x lack 0x%x", what, fl, want);
    ck_assert_msg(ff & want, "%s: forward flags 0x%x lack 0x%x", what, ff, want);
    ck_assert_msg(fr & want, "%s: torque_range flags 0x%x lack 0x%x", what, fr, want);
    ck_assert_msg(fe & want, "%s: envelope flags 0x%x lack 0x%x", what, fe, want);
    /* an invalid case is never reported feasible, and its torque is 0 */
    ck_assert_msg(fr & SPARKY_FLAG_INFEASIBLE, "%s: invalid case reported feasible", what);
    ck_assert(env.torque_Nm == R(0.0) && env.a_mps2 == R(0.0));
    ck_assert(range.lo_Nm == R(0.0) && range.hi_Nm == R(0.0));
    if (!mode_only) { /* the inverse takes no mode */
      ck_assert(T == R(0.0));
      ck_assert_msg(fi & SPARKY_FLAGS_INVALID, "%s: inverse flags 0x%x", what, fi);
    }
    /* push_pull chooses its own directions and modes, so only parameter,
     * angle and torque problems reach it */
    if (want == SPARKY_FLAG_PARAMS || want == SPARKY_FLAG_GEOMETRY || !mode_only) {
      ck_assert_msg(fp & want, "%s: push_pull flags 0x%x lack 0x%x", what, fp, want);
      ck_assert_int_eq(cmp.winner, -1);
      ck_assert_uint_eq(cmp.feasible_mask, 0u);
    }
  }
  return ff;
}

START_TEST(test_bad_params) {
  const double vals[] = {NAN, INFINITY, -INFINITY, 0.0, -0.0, -1.0, 2e6, -2e6, 1e30, REAL_MAX, 0.5};
  sparky_input in = {R(1.0), R(0.2), R(5.0)};
  long n = 0;
  for (size_t f = 0; f < sizeof(sparky_params) / sizeof(sparky_real); ++f) {
    for (size_t k = 0; k < sizeof vals / sizeof vals[0]; ++k) {
      sparky_params p;
      default_params(&p);
      ((sparky_real *)(void *)&p)[f] = R(vals[k]);
      if (sparky_params_check(&p) == 0u) continue; /* e.g. mu3 = 0 or l_L = 0 is valid */
      for (int d = -1; d <= 1; ++d) {
        for (int m = 0; m < SPARKY_MODE_COUNT; ++m) {
          char what[96];
          snprintf(what, sizeof what, "param field %zu = %g dir %d mode %d", f, vals[k], d, m);
          run_all(&p, &in, (sparky_direction)d, (sparky_mode)m, SPARKY_FLAG_PARAMS, what);
          n++;
        }
      }
    }
  }
  ck_assert_int_gt(n, 1000);
}
END_TEST

START_TEST(test_bad_inputs) {
  const double vals[] = {NAN, -NAN, INFINITY, -INFINITY, 5000.0, -5000.0, 2e6, 1e30, -REAL_MAX};
  sparky_params p;
  default_params(&p);
  for (int which = 0; which < 3; ++which) {
    for (size_t k = 0; k < sizeof vals / sizeof vals[0]; ++k) {
      sparky_input in = {R(1.0), R(0.2), R(5.0)};
      if (which == 0) in.theta_rad = R(vals[k]);
      if (which == 1) in.phi_rad = R(vals[k]);
      if (which == 2) {
        if (fabs(vals[k]) == 5000.0) continue; /* a valid torque */
        in.torque_Nm = R(vals[k]);
      }
      for (int d = -1; d <= 1; ++d) {
        for (int m = 0; m < SPARKY_MODE_COUNT; ++m) {
          char what[96];
          snprintf(what, sizeof what, "input %d = %g dir %d mode %d", which, vals[k], d, m);
          run_all(&p, &in, (sparky_direction)d, (sparky_mode)m, SPARKY_FLAG_INPUT, what);
        }
      }
    }
  }
  /* a bad desired acceleration for the inverse */
  const double avals[] = {NAN, INFINITY, -INFINITY, 2e6};
  for (size_t k = 0; k < sizeof avals / sizeof avals[0]; ++k) {
    sparky_input in = {R(1.0), R(0.2), R(5.0)};
    sparky_real T = R(NAN);
    uint32_t f = sparky_inverse(&p, &in, SPARKY_DIR_FORWARD, R(avals[k]), &T);
    ck_assert_uint_ne(f & SPARKY_FLAG_INPUT, 0u);
    ck_assert(T == R(0.0));
  }
}
END_TEST

START_TEST(test_bad_enums) {
  sparky_params p;
  default_params(&p);
  sparky_input in = {R(1.0), R(0.2), R(5.0)};
  const int dirs[] = {-2, 2, 3, 100, INT_MIN, INT_MAX};
  const int modes[] = {-1, 3, 4, 1000, INT_MIN, INT_MAX};
  for (size_t i = 0; i < sizeof dirs / sizeof dirs[0]; ++i) {
    run_all(&p, &in, (sparky_direction)dirs[i], SPARKY_MODE_PUSH, SPARKY_FLAG_INPUT, "bad dir");
    sparky_real T = R(NAN);
    uint32_t f = sparky_inverse(&p, &in, (sparky_direction)dirs[i], R(0.5), &T);
    ck_assert_uint_ne(f & SPARKY_FLAG_INPUT, 0u);
    ck_assert(T == R(0.0));
  }
  for (size_t i = 0; i < sizeof modes / sizeof modes[0]; ++i) {
    run_all(&p, &in, SPARKY_DIR_FORWARD, (sparky_mode)modes[i], SPARKY_FLAG_INPUT, "bad mode");
  }
  /* corner_tip_lift with an out-of-range direction is finite */
  for (size_t i = 0; i < sizeof dirs / sizeof dirs[0]; ++i) {
    ck_assert(is_finite_real(sparky_corner_tip_lift(R(0.4), R(100.0), R(30.0), (sparky_direction)dirs[i])));
  }
}
END_TEST

START_TEST(test_singular_theta) {
  sparky_params p;
  default_params(&p);
  const double th[] = {0.0, -0.0, 3.141592653589793, 1e-4, 3.141592653589793 - 1e-4, 9.99e-4, -0.5,
                       4.0, 6.283185307179586, -3.0, 1e-30};
  for (size_t k = 0; k < sizeof th / sizeof th[0]; ++k) {
    for (int d = -1; d <= 1; ++d) {
      for (int m = 0; m < SPARKY_MODE_COUNT; ++m) {
        sparky_input in = {R(th[k]), R(0.1), R(10.0)};
        char what[64];
        snprintf(what, sizeof what, "theta %g dir %d mode %d", th[k], d, m);
        uint32_t f = run_all(&p, &in, (sparky_direction)d, (sparky_mode)m, SPARKY_FLAG_GEOMETRY, what);
        sparky_state st;
        sparky_forward(&p, &in, (sparky_direction)d, (sparky_mode)m, &st);
        ck_assert(st.margins.geometry < R(0.0));
        ck_assert_uint_ne(f & SPARKY_FLAG_GEOMETRY, 0u);
        /* the residuals of a flagged state are still finite numbers */
        sparky_residual_report rep;
        sparky_residuals(&p, &in, (sparky_direction)d, &st, &rep);
        for (int i = 0; i < 9; ++i) ck_assert(is_finite_real(rep.eq[i]));
        ck_assert(is_finite_real(rep.friction) && is_finite_real(rep.force_scale_N));
      }
    }
  }
  /* just inside the valid range: no geometry flag */
  sparky_input ok = {R(0.0011), R(0.1), R(10.0)};
  sparky_state st;
  ck_assert_uint_eq(sparky_forward(&p, &ok, SPARKY_DIR_FORWARD, SPARKY_MODE_PUSH, &st) &
                        SPARKY_FLAG_GEOMETRY,
                    0u);
}
END_TEST

/* Whatever the flags, every output is finite; an overflow is flagged
 * NUMERIC.  Float can overflow inside the valid ranges (e.g. mu3 ~ 1e5 and
 * r2 ~ 1e5 with a short lever); double cannot: with every value in
 * [1e-3, 1e6] no intermediate exceeds ~1e45, so NUMERIC never appears. */
START_TEST(test_extreme_values) {
  rng r;
  rng_init(&r, 41);
  long numeric = 0, invalid = 0, n = 0;
  for (int i = 0; i < 20000; ++i) {
    sparky_params p;
    sparky_input in;
    extreme_case(&r, &p, &in);
    ck_assert_uint_eq(sparky_params_check(&p), 0u);
    uint32_t f = run_all(&p, &in, random_dir(&r), random_mode(&r), 0u, "extreme");
    numeric += (f & SPARKY_FLAG_NUMERIC) != 0u;
    invalid += (f & SPARKY_FLAGS_INVALID) != 0u;
    n++;
  }
  printf("extreme values (%s): %ld valid cases over the whole parameter ranges, %ld flagged invalid, "
         "%ld of them NUMERIC; all outputs of all functions finite\n",
         PRECISION_NAME, n, invalid, numeric);
#if SPARKY_REAL_IS_FLOAT
  ck_assert_int_gt(numeric, 0);
#else
  ck_assert_int_eq(numeric, 0);
#endif
}
END_TEST

/* An overflow is flagged NUMERIC and its outputs are zeroed (float: found
 * by a deterministic search over the extreme ranges). */
START_TEST(test_numeric_flag) {
#if SPARKY_REAL_IS_FLOAT
  rng r;
  rng_init(&r, 42);
  long found = 0;
  for (int i = 0; i < 200000 && found < 20; ++i) {
    sparky_params p;
    sparky_input in;
    extreme_case(&r, &p, &in);
    sparky_direction dir = random_dir(&r);
    sparky_mode mode = random_mode(&r);
    sparky_state st;
    uint32_t f = sparky_forward(&p, &in, dir, mode, &st);
    if (!(f & SPARKY_FLAG_NUMERIC)) continue;
    found++;
    ck_assert(state_all_finite(&st));
    ck_assert(st.a_mps2 == R(0.0) && st.F_Lx_N == R(0.0) && st.F_Ly_N == R(0.0));
    sparky_linear lin;
    uint32_t fl = sparky_linearize(&p, &in, dir, mode, &lin);
    ck_assert(linear_all_finite(&lin));
    sparky_torque_interval rg;
    uint32_t fr = sparky_torque_range(&p, &in, dir, mode, &rg);
    if (fl & SPARKY_FLAG_NUMERIC) {
      ck_assert_uint_ne(fr & SPARKY_FLAG_INFEASIBLE, 0u);
    }
  }
  ck_assert_int_gt(found, 0);
#endif
  /* below SPARKY_VALUE_MIN the parameter set is rejected instead (the way
   * an overflowing 1/r1 used to reach the solver) */
  sparky_params q;
  default_params(&q);
  q.r1_m = R(1e-30);
  ck_assert_int_eq(sparky_params_validate(&q), SPARKY_ERR_RANGE);
  sparky_input in = {R(1.0), R(0.2), R(1e5)};
  sparky_state st;
  uint32_t f = sparky_forward(&q, &in, SPARKY_DIR_FORWARD, SPARKY_MODE_PUSH, &st);
  ck_assert_uint_ne(f & SPARKY_FLAG_PARAMS, 0u);
  ck_assert(state_all_finite(&st));
}
END_TEST

Suite *suite_robust(void) {
  Suite *s = suite_create("robust");
  TCase *tc = tcase_create("bad input");
  tcase_set_timeout(tc, 600);
  tcase_add_test(tc, test_bad_params);
  tcase_add_test(tc, test_bad_inputs);
  tcase_add_test(tc, test_bad_enums);
  tcase_add_test(tc, test_singular_theta);
  tcase_add_test(tc, test_extreme_values);
  tcase_add_test(tc, test_numeric_flag);
  suite_add_tcase(s, tc);
  return s;
}
