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
                "%s: linearize output not finite (flags 0x%x; r1 %g, T %g: a = %g + %g T)", what,
                fl, D(p->r1_m), D(in->torque_Nm), D(lin.a.c0), D(lin.a.c1));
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
  /* 5e-4 and REAL_TINY: positive but below SPARKY_VALUE_MIN (a range error
   * for the ten positive parameters, valid for friction and l_L) */
  const double vals[] = {NAN,  INFINITY, -INFINITY, 0.0, -0.0, -1.0,     2e6,
                         -2e6, 1e30,     REAL_MAX,  0.5, 5e-4, REAL_TINY};
  sparky_input in = {R(1.0), R(0.2), R(5.0)};
  long n = 0;
  for (size_t f = 0; f < sizeof(sparky_params) / sizeof(sparky_real); ++f) {
    for (size_t k = 0; k < sizeof vals / sizeof vals[0]; ++k) {
      sparky_params p;
      default_params(&p);
      ((sparky_real *)(void *)&p)[f] = R(vals[k]);
      if (sparky_params_check(&p) == 0u)
        continue; /* e.g. mu3 = 0 or l_L = 0 is valid */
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
      if (which == 0)
        in.theta_rad = R(vals[k]);
      if (which == 1)
        in.phi_rad = R(vals[k]);
      if (which == 2) {
        if (fabs(vals[k]) == 5000.0)
          continue; /* a valid torque */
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
    ck_assert(is_finite_real(
        sparky_corner_tip_lift(R(0.4), R(100.0), R(30.0), (sparky_direction)dirs[i])));
  }
}
END_TEST

/* Every numeric output and the flags of two states, bit for bit but for
 * the flags in `ignore`. */
static int same_state_except(const sparky_state *a, const sparky_state *b, uint32_t ignore) {
  sparky_state x = *a, y = *b;
  x.flags &= ~ignore;
  y.flags &= ~ignore;
  const sparky_margins *g = &x.margins, *h = &y.margins;
  const sparky_real u[] = {
      x.a_mps2,     x.N_x_N,          x.N_y_N,         x.F_Wx_N,       x.F_Wy_N,  x.F_Lx_N,
      x.F_Ly_N,     x.F_Ox_N,         x.F_Oy_N,        x.x_p_m,        x.h_L_m,   g->floor_N,
      g->contact_N, g->contact_dir_N, g->tip_front_Nm, g->tip_back_Nm, g->slip_N, g->torque_Nm,
      g->stick_N,   g->geometry,      g->wellposed};
  const sparky_real v[] = {
      y.a_mps2,     y.N_x_N,          y.N_y_N,         y.F_Wx_N,       y.F_Wy_N,  y.F_Lx_N,
      y.F_Ly_N,     y.F_Ox_N,         y.F_Oy_N,        y.x_p_m,        y.h_L_m,   h->floor_N,
      h->contact_N, h->contact_dir_N, h->tip_front_Nm, h->tip_back_Nm, h->slip_N, h->torque_Nm,
      h->stick_N,   h->geometry,      h->wellposed};
  for (size_t i = 0; i < sizeof u / sizeof u[0]; ++i) {
    if (!(u[i] == v[i]))
      return 0;
  }
  return x.flags == y.flags;
}

/* sparky_forward and sparky_model_forward of a bad input against the same
 * functions at the harmless values: equal but for the INPUT flag. */
static int same_as_harmless(const sparky_params *p, const sparky_input *bad,
                            sparky_direction bad_dir, sparky_mode bad_mode,
                            const sparky_input *harmless, sparky_direction dir, sparky_mode mode) {
  sparky_model m;
  sparky_model_init(&m, p);
  sparky_state a, b;
  if (!(sparky_forward(p, bad, bad_dir, bad_mode, &a) & SPARKY_FLAG_INPUT))
    return 0;
  if (sparky_forward(p, harmless, dir, mode, &b) & SPARKY_FLAG_INPUT)
    return 0;
  if (!same_state_except(&a, &b, SPARKY_FLAG_INPUT))
    return 0;
  if (!(sparky_model_forward(&m, bad, bad_dir, bad_mode, &a) & SPARKY_FLAG_INPUT))
    return 0;
  sparky_model_forward(&m, harmless, dir, mode, &b);
  return same_state_except(&a, &b, SPARKY_FLAG_INPUT);
}

/* INPUT CHECKING in sparky.h: a bad field is replaced by its harmless value
 * (theta pi/2, phi 0, torque 0, direction REST, mode PUSH), and with any bad
 * input the torque is 0 (sparky_forward, sparky_linear_evaluate).  So the
 * state of a bad input is, flag INPUT apart, the state of those values. */
START_TEST(test_bad_input_harmless_values) {
  sparky_params p;
  default_params(&p);
  const sparky_real half_pi = R(1.5707963267948966);
  const sparky_real theta = R(1.1), phi = R(0.15), T = R(7.0);
  sparky_state bad;
  long n = 0;
  for (int d = -1; d <= 1; ++d) {
    for (int m = 0; m < SPARKY_MODE_COUNT; ++m) {
      sparky_direction dir = (sparky_direction)d;
      sparky_mode mode = (sparky_mode)m;
      /* both angles bad (the torque valid): pi/2, 0 and torque 0 */
      sparky_input in = {R(NAN), R(INFINITY), T};
      sparky_input ok = {half_pi, R(0.0), R(0.0)};
      ck_assert_msg(same_as_harmless(&p, &in, dir, mode, &ok, dir, mode),
                    "bad angles, dir %d mode %d: not the state at theta pi/2, phi 0, T 0", d, m);
      /* one bad angle replaces both (and zeroes the torque): pi/2, 0 */
      sparky_input bth = {R(NAN), phi, T};
      sparky_input bph = {theta, R(-5000.0), T};
      ck_assert_msg(same_as_harmless(&p, &bth, dir, mode, &ok, dir, mode),
                    "bad theta only, dir %d mode %d: not the state at theta pi/2, phi 0, T 0", d,
                    m);
      ck_assert_msg(same_as_harmless(&p, &bph, dir, mode, &ok, dir, mode),
                    "bad phi only, dir %d mode %d: not the state at theta pi/2, phi 0, T 0", d, m);
      /* a bad torque only: torque 0, the angles kept */
      sparky_input bt = {theta, phi, R(NAN)};
      sparky_input zt = {theta, phi, R(0.0)};
      ck_assert_msg(same_as_harmless(&p, &bt, dir, mode, &zt, dir, mode),
                    "bad torque, dir %d mode %d", d, m);
      /* a bad direction: REST, torque 0, the rest kept */
      sparky_input good = {theta, phi, T};
      ck_assert_msg(
          same_as_harmless(&p, &good, (sparky_direction)7, mode, &zt, SPARKY_DIR_REST, mode),
          "bad direction, mode %d", m);
      /* a bad mode: PUSH, torque 0, the rest kept */
      ck_assert_msg(same_as_harmless(&p, &good, dir, (sparky_mode)-3, &zt, dir, SPARKY_MODE_PUSH),
                    "bad mode, dir %d", d);
      /* everything bad at once */
      sparky_input all = {R(-INFINITY), R(NAN), R(1e30)};
      ck_assert(same_as_harmless(&p, &all, (sparky_direction)-5, (sparky_mode)99, &ok,
                                 SPARKY_DIR_REST, SPARKY_MODE_PUSH));
      /* a linearisation that carries INPUT is evaluated at torque 0 whatever
       * torque it is given */
      sparky_linear lin;
      ck_assert(sparky_linearize(&p, &in, dir, mode, &lin) & SPARKY_FLAG_INPUT);
      sparky_state at7, at0;
      sparky_linear_evaluate(&lin, T, &at7);
      sparky_linear_evaluate(&lin, R(0.0), &at0);
      ck_assert_msg(same_state_except(&at7, &at0, 0u),
                    "INPUT linearisation evaluated at T = 7, dir %d mode %d", d, m);
      sparky_forward(&p, &in, dir, mode, &bad);
      ck_assert(same_state_except(&at7, &bad, 0u));
      n++;
    }
  }
  ck_assert_int_eq(n, 3 * SPARKY_MODE_COUNT);
}
END_TEST

START_TEST(test_singular_theta) {
  sparky_params p;
  default_params(&p);
  const double th[] = {0.0,
                       -0.0,
                       3.141592653589793,
                       1e-4,
                       3.141592653589793 - 1e-4,
                       9.99e-4,
                       -0.5,
                       4.0,
                       6.283185307179586,
                       -3.0,
                       1e-30};
  for (size_t k = 0; k < sizeof th / sizeof th[0]; ++k) {
    for (int d = -1; d <= 1; ++d) {
      for (int m = 0; m < SPARKY_MODE_COUNT; ++m) {
        sparky_input in = {R(th[k]), R(0.1), R(10.0)};
        char what[64];
        snprintf(what, sizeof what, "theta %g dir %d mode %d", th[k], d, m);
        uint32_t f =
            run_all(&p, &in, (sparky_direction)d, (sparky_mode)m, SPARKY_FLAG_GEOMETRY, what);
        sparky_state st;
        sparky_forward(&p, &in, (sparky_direction)d, (sparky_mode)m, &st);
        ck_assert(st.margins.geometry < R(0.0));
        ck_assert_uint_ne(f & SPARKY_FLAG_GEOMETRY, 0u);
        /* the residuals of a flagged state are still finite numbers */
        sparky_residual_report rep;
        sparky_residuals(&p, &in, (sparky_direction)d, &st, &rep);
        for (int i = 0; i < 9; ++i)
          ck_assert(is_finite_real(rep.eq[i]));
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
  printf(
      "extreme values (%s): %ld valid cases over the whole parameter ranges, %ld flagged invalid, "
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
  long found = 0, range_numeric = 0;
  for (int i = 0; i < 200000 && found < 20; ++i) {
    sparky_params p;
    sparky_input in;
    extreme_case(&r, &p, &in);
    sparky_direction dir = random_dir(&r);
    sparky_mode mode = random_mode(&r);
    sparky_state st;
    uint32_t f = sparky_forward(&p, &in, dir, mode, &st);
    if (!(f & SPARKY_FLAG_NUMERIC))
      continue;
    found++;
    ck_assert_msg((f & ~(uint32_t)SPARKY_FLAGS_INVALID) == 0u, "NUMERIC with flags 0x%x", f);
    ck_assert(state_all_finite(&st));
    ck_assert(st.a_mps2 == R(0.0) && st.F_Lx_N == R(0.0) && st.F_Ly_N == R(0.0));
    /* "outputs were zeroed (but h_L_m)": the contact height is a parameter */
    ck_assert(L(st.h_L_m) == mode_height(&p, mode));
    sparky_model mdl;
    sparky_model_init(&mdl, &p);
    sparky_state ms;
    if (sparky_model_forward(&mdl, &in, dir, mode, &ms) & SPARKY_FLAG_NUMERIC)
      ck_assert(L(ms.h_L_m) == mode_height(&p, mode) && ms.x_p_m == R(0.0));
    sparky_linear lin;
    uint32_t fl = sparky_linearize(&p, &in, dir, mode, &lin);
    ck_assert(linear_all_finite(&lin));
    sparky_torque_interval rg;
    uint32_t fr = sparky_torque_range(&p, &in, dir, mode, &rg);
    if (fl & SPARKY_FLAG_NUMERIC) {
      ck_assert_uint_ne(fr & SPARKY_FLAG_INFEASIBLE, 0u);
      /* the range's torque-independent flags are the linearisation's */
      ck_assert_msg(fr & SPARKY_FLAG_NUMERIC,
                    "torque range of an overflowed linearisation: flags 0x%x", fr);
      range_numeric++;
    }
  }
  ck_assert_int_gt(found, 0);
  ck_assert_int_gt(range_numeric, 0);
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
  tcase_add_test(tc, test_bad_input_harmless_values);
  tcase_add_test(tc, test_singular_theta);
  tcase_add_test(tc, test_extreme_values);
  tcase_add_test(tc, test_numeric_flag);
  suite_add_tcase(s, tc);
  return s;
}
