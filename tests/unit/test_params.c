/* test_params.c - sparky_params_validate, sparky_params_check and the name
 * functions: one test per error code, the bit set, NULL. */
#include <float.h>
#include <math.h>
#include <string.h>

#include "testutil.h"

#define BIT(e) (1u << (uint32_t)(e))

static sparky_params valid(void) {
  sparky_params p;
  default_params(&p);
  return p;
}

static void expect(const sparky_params *p, sparky_error want, uint32_t want_bits) {
  sparky_error got = sparky_params_validate(p);
  uint32_t bits = sparky_params_check(p);
  ck_assert_msg(got == want, "validate returned %d (%s), want %d (%s)", (int)got,
                sparky_error_name(got), (int)want, sparky_error_name(want));
  ck_assert_msg(bits == want_bits, "check returned 0x%x, want 0x%x", bits, want_bits);
}

START_TEST(test_valid_defaults) {
  sparky_params p = valid();
  expect(&p, SPARKY_OK, 0u);
  p.eq6_inertia = R(1.0);
  expect(&p, SPARKY_OK, 0u);
  /* boundary values that are still valid */
  p.mu3 = R(0.0);
  p.mu_w = R(0.0);
  p.mu_L = R(0.0);
  p.l_L_m = R(0.5) * p.e_y_m;
  expect(&p, SPARKY_OK, 0u);
  p.l_L_m = -p.l_L_m;
  expect(&p, SPARKY_OK, 0u);
  p.M_kg = R(SPARKY_VALUE_MAX);
  expect(&p, SPARKY_OK, 0u);
}
END_TEST

START_TEST(test_random_valid) {
  rng r;
  rng_init(&r, 11);
  for (int i = 0; i < 10000; ++i) {
    sparky_params p;
    random_params(&r, &p);
    ck_assert_msg(sparky_params_validate(&p) == SPARKY_OK, "random set %d rejected: %s", i,
                  sparky_error_name(sparky_params_validate(&p)));
    ck_assert_uint_eq(sparky_params_check(&p), 0u);
  }
}
END_TEST

START_TEST(test_null) { ck_assert_int_eq(sparky_params_validate(NULL), SPARKY_ERR_NULL); }
END_TEST

/* Every field, NaN and both infinities: NOT_FINITE first. */
START_TEST(test_not_finite) {
  const sparky_real bad[3] = {R(NAN), R(INFINITY), R(-INFINITY)};
  for (size_t f = 0; f < sizeof(sparky_params) / sizeof(sparky_real); ++f) {
    for (int k = 0; k < 3; ++k) {
      sparky_params p = valid();
      sparky_real *field = (sparky_real *)(void *)&p + f;
      *field = bad[k];
      ck_assert_msg(sparky_params_validate(&p) == SPARKY_ERR_NOT_FINITE, "field %zu value %d: %s",
                    f, k, sparky_error_name(sparky_params_validate(&p)));
      uint32_t bits = sparky_params_check(&p);
      ck_assert_msg(bits & BIT(SPARKY_ERR_NOT_FINITE), "field %zu: bits 0x%x", f, bits);
    }
  }
}
END_TEST

START_TEST(test_range) {
  for (size_t f = 0; f < sizeof(sparky_params) / sizeof(sparky_real); ++f) {
    sparky_params p = valid();
    sparky_real *field = (sparky_real *)(void *)&p + f;
    *field = R(2.0 * SPARKY_VALUE_MAX);
    sparky_error e = sparky_params_validate(&p);
    ck_assert_msg(e == SPARKY_ERR_RANGE, "field %zu: %s", f, sparky_error_name(e));
    ck_assert(sparky_params_check(&p) & BIT(SPARKY_ERR_RANGE));
  }
  /* exactly one mass too large: only the range bit */
  sparky_params p = valid();
  p.M_kg = R(1.5e6);
  expect(&p, SPARKY_ERR_RANGE, BIT(SPARKY_ERR_RANGE));
}
END_TEST

/* positive parameters below SPARKY_VALUE_MIN are a range error; exactly the
 * minimum is valid; friction coefficients and l_L have no minimum */
START_TEST(test_range_small) {
  for (int f = 0; f < 15; ++f) {
    sparky_params p = valid();
    sparky_real *field = (sparky_real *)(void *)&p;
    int positive =
        f <= 5 || f == 7 || f == 8 || f == 9 || f == 13; /* m1 m2 M r1 r2 l2 g e_x e_y T_max */
    if (!positive)
      continue;
    field[f] = R(SPARKY_VALUE_MIN * 0.5);
    if (f == 9)
      p.l_L_m = R(0.0);
    ck_assert_msg(sparky_params_validate(&p) == SPARKY_ERR_RANGE, "field %d = MIN/2: %s", f,
                  sparky_error_name(sparky_params_validate(&p)));
    ck_assert_uint_eq(sparky_params_check(&p), BIT(SPARKY_ERR_RANGE));
    field[f] = R(SPARKY_VALUE_MIN);
    ck_assert_msg(sparky_params_validate(&p) == SPARKY_OK, "field %d = MIN rejected", f);
#if SPARKY_REAL_IS_FLOAT
    field[f] = R(1e-40); /* subnormal */
#else
    field[f] = R(1e-310);
#endif
    ck_assert_int_eq(sparky_params_validate(&p), SPARKY_ERR_RANGE);
  }
  sparky_params p = valid();
  p.mu3 = R(1e-9);
  p.mu_w = R(1e-30);
  p.mu_L = R(0.0);
  p.l_L_m = R(1e-20);
  expect(&p, SPARKY_OK, 0u);
}
END_TEST

START_TEST(test_mass) {
  for (int which = 0; which < 3; ++which) {
    for (int z = 0; z < 2; ++z) {
      sparky_params p = valid();
      sparky_real v = z ? R(0.0) : R(-1.0);
      if (which == 0)
        p.m1_kg = v;
      if (which == 1)
        p.m2_kg = v;
      if (which == 2)
        p.M_kg = v;
      expect(&p, SPARKY_ERR_MASS, BIT(SPARKY_ERR_MASS));
    }
  }
}
END_TEST

START_TEST(test_length) {
  for (int which = 0; which < 5; ++which) {
    for (int z = 0; z < 2; ++z) {
      sparky_params p = valid();
      p.l_L_m = R(0.0); /* keep |l_L| <= e_y/2 valid while e_y is tested */
      sparky_real v = z ? R(0.0) : R(-0.5);
      if (which == 0)
        p.r1_m = v;
      if (which == 1)
        p.r2_m = v;
      if (which == 2)
        p.l2_m = v;
      if (which == 3)
        p.e_x_m = v;
      if (which == 4) {
        /* e_y <= 0 also puts l_L = 0 off the face (|0| > e_y/2 when e_y < 0). */
        p.e_y_m = v;
        expect(&p, SPARKY_ERR_LENGTH, BIT(SPARKY_ERR_LENGTH) | (z ? 0u : BIT(SPARKY_ERR_GEOMETRY)));
        continue;
      }
      expect(&p, SPARKY_ERR_LENGTH, BIT(SPARKY_ERR_LENGTH));
    }
  }
}
END_TEST

START_TEST(test_gravity) {
  sparky_params p = valid();
  p.g_mps2 = R(0.0);
  expect(&p, SPARKY_ERR_GRAVITY, BIT(SPARKY_ERR_GRAVITY));
  p.g_mps2 = R(-9.81);
  expect(&p, SPARKY_ERR_GRAVITY, BIT(SPARKY_ERR_GRAVITY));
}
END_TEST

START_TEST(test_friction) {
  for (int which = 0; which < 3; ++which) {
    sparky_params p = valid();
    if (which == 0)
      p.mu3 = R(-0.01);
    if (which == 1)
      p.mu_w = R(-0.01);
    if (which == 2)
      p.mu_L = R(-1e-9);
    expect(&p, SPARKY_ERR_FRICTION, BIT(SPARKY_ERR_FRICTION));
  }
}
END_TEST

START_TEST(test_limit) {
  sparky_params p = valid();
  p.T_max_Nm = R(0.0);
  expect(&p, SPARKY_ERR_LIMIT, BIT(SPARKY_ERR_LIMIT));
  p.T_max_Nm = R(-5.0);
  expect(&p, SPARKY_ERR_LIMIT, BIT(SPARKY_ERR_LIMIT));
}
END_TEST

START_TEST(test_geometry) {
  sparky_params p = valid();
  p.l_L_m = R(0.5) * p.e_y_m * R(1.001);
  expect(&p, SPARKY_ERR_GEOMETRY, BIT(SPARKY_ERR_GEOMETRY));
  p.l_L_m = -p.l_L_m;
  expect(&p, SPARKY_ERR_GEOMETRY, BIT(SPARKY_ERR_GEOMETRY));
}
END_TEST

START_TEST(test_option) {
  const double bad[] = {0.0, 0.5, -0.999, 2.0, -3.0, 1.0000001};
  for (size_t i = 0; i < sizeof bad / sizeof bad[0]; ++i) {
    sparky_params p = valid();
    p.eq6_inertia = R(bad[i]);
    expect(&p, SPARKY_ERR_OPTION, BIT(SPARKY_ERR_OPTION));
  }
}
END_TEST

/* Several problems at once: the bit set names each, validate the first in
 * the documented order. */
START_TEST(test_bitset_and_order) {
  sparky_params p = valid();
  p.m1_kg = R(-1.0);
  p.mu3 = R(-1.0);
  p.T_max_Nm = R(0.0);
  p.eq6_inertia = R(0.0);
  expect(&p, SPARKY_ERR_MASS,
         BIT(SPARKY_ERR_MASS) | BIT(SPARKY_ERR_FRICTION) | BIT(SPARKY_ERR_LIMIT) |
             BIT(SPARKY_ERR_OPTION));
  p = valid();
  p.r1_m = R(0.0);
  p.g_mps2 = R(-1.0);
  p.l_L_m = R(10.0);
  expect(&p, SPARKY_ERR_LENGTH,
         BIT(SPARKY_ERR_LENGTH) | BIT(SPARKY_ERR_GRAVITY) | BIT(SPARKY_ERR_GEOMETRY));
  p = valid();
  p.M_kg = R(-2e6);
  p.mu_w = R(NAN);
  sparky_error e = sparky_params_validate(&p);
  ck_assert_int_eq(e, SPARKY_ERR_NOT_FINITE);
  uint32_t bits = sparky_params_check(&p);
  ck_assert(bits & BIT(SPARKY_ERR_NOT_FINITE));
  ck_assert(bits & BIT(SPARKY_ERR_RANGE));
  ck_assert(bits & BIT(SPARKY_ERR_MASS));
  ck_assert_uint_eq(bits & BIT(SPARKY_OK), 0u);
  ck_assert_uint_eq(bits & BIT(SPARKY_ERR_NULL), 0u);
}
END_TEST

/* The first error of every combination of the nine codes' bits: the lowest
 * code wins (the enum lists them in validate's order), bits that are no
 * code (0, NULL, 11..31) are ignored, and validate agrees with it. */
START_TEST(test_first_error) {
  ck_assert_int_eq(sparky_params_first_error(0u), SPARKY_OK);
  ck_assert_int_eq(sparky_params_first_error(BIT(SPARKY_OK) | BIT(SPARKY_ERR_NULL) | 0xFFFFF800u),
                   SPARKY_OK);
  for (uint32_t set = 1u; set < 512u; ++set) {
    uint32_t bits = set << (uint32_t)SPARKY_ERR_NOT_FINITE;
    sparky_error want = SPARKY_OK;
    for (int e = (int)SPARKY_ERR_OPTION; e >= (int)SPARKY_ERR_NOT_FINITE; --e) {
      if (bits & BIT(e)) {
        want = (sparky_error)e;
      }
    }
    ck_assert_msg(sparky_params_first_error(bits | BIT(SPARKY_ERR_NULL)) == want, "bits 0x%x",
                  bits);
  }
  rng r;
  rng_init(&r, 12);
  for (int i = 0; i < 2000; ++i) {
    sparky_params p;
    random_params(&r, &p);
    sparky_real *f = (sparky_real *)(void *)&p;
    f[rng_next(&r) % (sizeof p / sizeof *f)] = R(-1.0); /* make some invalid */
    ck_assert_int_eq(sparky_params_validate(&p),
                     sparky_params_first_error(sparky_params_check(&p)));
  }
}
END_TEST

START_TEST(test_names) {
  /* every error code has its own non-empty name */
  const char *seen[SPARKY_ERR_OPTION + 1];
  for (int e = SPARKY_OK; e <= SPARKY_ERR_OPTION; ++e) {
    const char *n = sparky_error_name((sparky_error)e);
    ck_assert_ptr_nonnull(n);
    ck_assert_uint_gt(strlen(n), 0u);
    ck_assert_str_ne(n, "unknown error");
    for (int k = 0; k < e; ++k) {
      ck_assert_str_ne(n, seen[k]);
    }
    seen[e] = n;
  }
  ck_assert_str_eq(sparky_error_name((sparky_error)99), "unknown error");
  /* flags: one name per defined bit, NULL for anything else */
  for (unsigned b = 0; b < SPARKY_FLAG_COUNT; ++b) {
    const char *n = sparky_flag_name(1u << b);
    ck_assert_ptr_nonnull(n);
    ck_assert_uint_gt(strlen(n), 0u);
    for (unsigned k = 0; k < b; ++k) {
      ck_assert_str_ne(n, sparky_flag_name(1u << k));
    }
  }
  ck_assert_ptr_null(sparky_flag_name(0u));
  ck_assert_ptr_null(sparky_flag_name(3u));
  ck_assert_ptr_null(sparky_flag_name(1u << SPARKY_FLAG_COUNT));
  ck_assert_ptr_null(sparky_flag_name(0x80000000u));
  ck_assert_str_eq(sparky_flag_name(SPARKY_FLAG_ILL_POSED), "ill_posed");
  ck_assert_str_eq(sparky_mode_name(SPARKY_MODE_PUSH), "push");
  ck_assert_str_eq(sparky_mode_name(SPARKY_MODE_LIFT_PUSH), "lift-push");
  ck_assert_str_eq(sparky_mode_name(SPARKY_MODE_LIFT_PULL), "lift-pull");
  ck_assert_ptr_null(sparky_mode_name(SPARKY_MODE_COUNT));
  ck_assert_ptr_null(sparky_mode_name((sparky_mode)-1));
}
END_TEST

/* The rules of sparky_params_check written plainly with floating-point
 * compares (the library tests bit patterns instead, for speed): the two must
 * agree on every value, including NaN, infinities, -0, subnormals and both
 * sides of every limit. */
static uint32_t reference_check(const sparky_params *p) {
  const sparky_real *f = (const sparky_real *)(const void *)p;
  const int positive[15] = {1, 1, 1, 1, 1, 1, 0, 1, 1, 1, 0, 0, 0, 1, 0};
  uint32_t bits = 0u;
  for (int i = 0; i < 15; ++i) {
    if (!isfinite(f[i]))
      bits |= BIT(SPARKY_ERR_NOT_FINITE);
    if (!(fabs((double)f[i]) <= SPARKY_VALUE_MAX))
      bits |= BIT(SPARKY_ERR_RANGE);
    if (positive[i] && f[i] > R(0.0) && f[i] < R(SPARKY_VALUE_MIN))
      bits |= BIT(SPARKY_ERR_RANGE);
  }
  if (!(p->m1_kg > 0 && p->m2_kg > 0 && p->M_kg > 0))
    bits |= BIT(SPARKY_ERR_MASS);
  if (!(p->r1_m > 0 && p->r2_m > 0 && p->l2_m > 0 && p->e_x_m > 0 && p->e_y_m > 0))
    bits |= BIT(SPARKY_ERR_LENGTH);
  if (!(p->g_mps2 > 0))
    bits |= BIT(SPARKY_ERR_GRAVITY);
  if (!(p->mu3 >= 0 && p->mu_w >= 0 && p->mu_L >= 0))
    bits |= BIT(SPARKY_ERR_FRICTION);
  if (!(p->T_max_Nm > 0))
    bits |= BIT(SPARKY_ERR_LIMIT);
  /* in the build's precision, as documented: e_y/2 rounds for a subnormal e_y */
  sparky_real half_ey = R(0.5) * p->e_y_m;
  if (!(p->l_L_m <= half_ey && -p->l_L_m <= half_ey))
    bits |= BIT(SPARKY_ERR_GEOMETRY);
  if (!(p->eq6_inertia == R(1.0) || p->eq6_inertia == R(-1.0)))
    bits |= BIT(SPARKY_ERR_OPTION);
  return bits;
}

/* Values on and around every limit the check knows, of both signs. */
static size_t edge_values(sparky_real *v) {
  const sparky_real base[] = {
    R(0.0),
    R(1.0),
    R(0.5),
    R(9.81),
    R(SPARKY_VALUE_MIN),
    R(SPARKY_VALUE_MAX),
    R(SPARKY_VALUE_MIN) * R(0.5),
    R(2.0) * R(SPARKY_VALUE_MAX),
#if SPARKY_REAL_IS_FLOAT
    FLT_MIN,
    FLT_MIN / R(4.0),
    FLT_MAX,
    FLT_TRUE_MIN,
#else
    DBL_MIN,
    DBL_MIN / R(4.0),
    DBL_MAX,
    DBL_TRUE_MIN,
#endif
    R(INFINITY),
    R(NAN)
  };
  size_t n = 0;
  for (size_t i = 0; i < sizeof base / sizeof base[0]; ++i) {
    const sparky_real around[3] = {base[i], next_toward(base[i], R(-INFINITY)),
                                   next_toward(base[i], R(INFINITY))};
    for (int k = 0; k < 3; ++k) {
      v[n++] = around[k];
      v[n++] = -around[k];
    }
  }
  return n;
}

START_TEST(test_check_matches_reference) {
  sparky_real v[128];
  size_t nv = edge_values(v);
  /* one field at a time, every edge value */
  for (size_t f = 0; f < 15; ++f) {
    for (size_t k = 0; k < nv; ++k) {
      sparky_params p = valid();
      ((sparky_real *)(void *)&p)[f] = v[k];
      ck_assert_msg(sparky_params_check(&p) == reference_check(&p),
                    "field %zu = %a: 0x%x, reference 0x%x", f, (double)v[k],
                    sparky_params_check(&p), reference_check(&p));
    }
  }
  /* several fields at once, drawn at random from the edge values */
  rng r;
  rng_init(&r, 29);
  for (int i = 0; i < SAMPLES(200000); ++i) {
    sparky_params p = valid();
    unsigned n = 1u + rng_below(&r, 4u);
    for (unsigned j = 0; j < n; ++j) {
      ((sparky_real *)(void *)&p)[rng_below(&r, 15u)] = v[rng_below(&r, (unsigned)nv)];
    }
    ck_assert_msg(sparky_params_check(&p) == reference_check(&p), "set %d: 0x%x, reference 0x%x", i,
                  sparky_params_check(&p), reference_check(&p));
  }
}
END_TEST

/* The parameter functions (sparky_forward and the others taking a
 * sparky_params) flag SPARKY_FLAG_PARAMS exactly when sparky_params_check()
 * finds a problem: the same edge values, one field at a time and several at
 * once.  (They use their own faster validity test, lib/src/params.c
 * sp_params_ok, which must agree.) */
START_TEST(test_params_flag_matches_check) {
  sparky_real v[128];
  size_t nv = edge_values(v);
  sparky_input in = {R(1.0), R(0.2), R(5.0)};
  long invalid = 0, valid_sets = 0;
  rng r;
  rng_init(&r, 13);
  for (int i = 0; i < 15 * 128 + 20000; ++i) {
    sparky_params p = valid();
    if (i < 15 * 128) {
      if ((size_t)(i % 128) >= nv)
        continue;
      ((sparky_real *)(void *)&p)[i / 128] = v[i % 128];
    } else {
      unsigned n = 1u + rng_below(&r, 3u);
      for (unsigned j = 0; j < n; ++j) {
        ((sparky_real *)(void *)&p)[rng_below(&r, 15u)] = v[rng_below(&r, (unsigned)nv)];
      }
    }
    uint32_t bits = sparky_params_check(&p);
    ck_assert_uint_eq(bits, reference_check(&p));
    sparky_state st;
    uint32_t f = sparky_forward(&p, &in, SPARKY_DIR_FORWARD, SPARKY_MODE_PUSH, &st);
    ck_assert_msg(((f & SPARKY_FLAG_PARAMS) != 0u) == (bits != 0u),
                  "set %d: sparky_params_check 0x%x but sparky_forward flags 0x%x", i, bits, f);
    if (bits != 0u) {
      invalid++;
    } else {
      valid_sets++;
    }
  }
  ck_assert_int_gt(invalid, 1000);
  ck_assert_int_gt(valid_sets, 100);
}
END_TEST

Suite *suite_params(void) {
  Suite *s = suite_create("params");
  TCase *tc = tcase_create("validate");
  tcase_set_timeout(tc, 600);
  tcase_add_test(tc, test_valid_defaults);
  tcase_add_test(tc, test_random_valid);
  tcase_add_test(tc, test_null);
  tcase_add_test(tc, test_not_finite);
  tcase_add_test(tc, test_range);
  tcase_add_test(tc, test_range_small);
  tcase_add_test(tc, test_mass);
  tcase_add_test(tc, test_length);
  tcase_add_test(tc, test_gravity);
  tcase_add_test(tc, test_friction);
  tcase_add_test(tc, test_limit);
  tcase_add_test(tc, test_geometry);
  tcase_add_test(tc, test_option);
  tcase_add_test(tc, test_bitset_and_order);
  tcase_add_test(tc, test_first_error);
  tcase_add_test(tc, test_check_matches_reference);
  tcase_add_test(tc, test_params_flag_matches_check);
  tcase_add_test(tc, test_names);
  suite_add_tcase(s, tc);
  return s;
}
