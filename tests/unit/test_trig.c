/* test_trig.c - the fixed-cost sin/cos against libm over the whole domain
 * |x| <= SPARKY_TRIG_MAX_RAD, and outside it. */
#include <math.h>
#include <stdio.h>

#include "testutil.h"

typedef struct trig_err {
  double max_sin, max_cos, at_sin, at_cos;
} trig_err;

static void measure(sparky_real x, trig_err *e) {
  sparky_real s, c;
  sparky_sincos(x, &s, &c);
  /* libm in long double as the reference for both builds */
  double es = (double)fabsl(L(s) - sinl(L(x)));
  double ec = (double)fabsl(L(c) - cosl(L(x)));
  if (es > e->max_sin) {
    e->max_sin = es;
    e->at_sin = D(x);
  }
  if (ec > e->max_cos) {
    e->max_cos = ec;
    e->at_cos = D(x);
  }
  /* the single-output forms agree bit for bit with sincos */
  ck_assert(sparky_sin(x) == s);
  ck_assert(sparky_cos(x) == c);
}

START_TEST(test_trig_domain) {
  trig_err e = {0.0, 0.0, 0.0, 0.0};
  const double X = SPARKY_TRIG_MAX_RAD;
  /* a uniform grid over the whole domain */
  const long n = SAMPLES(400000);
  for (long i = 0; i <= n; ++i) {
    measure(R(-X + 2.0 * X * (double)i / (double)n), &e);
  }
  /* random points, and a dense look at small arguments */
  rng r;
  rng_init(&r, 21);
  for (int i = 0; i < SAMPLES(200000); ++i) {
    measure(R(rng_uniform(&r, -X, X)), &e);
    measure(R(rng_uniform(&r, -4.0, 4.0)), &e);
  }
  /* around every multiple of pi/4 (quadrant and reduction boundaries) */
  for (long k = -(long)(X / 0.7853981633974483); k <= (long)(X / 0.7853981633974483); ++k) {
    double c = (double)k * 0.78539816339744830962;
    sparky_real x = R(c);
    measure(x, &e);
    measure(next_toward(x, R(INFINITY)), &e);
    measure(next_toward(x, R(-INFINITY)), &e);
    measure(R(c + 1e-7), &e);
    measure(R(c - 1e-7), &e);
  }
  /* the ends of the domain and tiny arguments */
  const sparky_real ends[] = {
      R(X), R(-X), next_toward(R(X), R(0.0)), R(0.0), R(-0.0), R(1e-30), R(-1e-30), R(1e-20)};
  for (size_t i = 0; i < sizeof ends / sizeof ends[0]; ++i) {
    measure(ends[i], &e);
  }
  printf("trig (%s): max |sin - libm| = %.3g at x = %.17g, max |cos - libm| = %.3g at x = %.17g; "
         "documented bound sparky_precision() = %.3g\n",
         PRECISION_NAME, e.max_sin, e.at_sin, e.max_cos, e.at_cos, D(sparky_precision()));
  ck_assert_msg(e.max_sin <= D(sparky_precision()), "sin error %g at %.17g exceeds %g", e.max_sin,
                e.at_sin, D(sparky_precision()));
  ck_assert_msg(e.max_cos <= D(sparky_precision()), "cos error %g at %.17g exceeds %g", e.max_cos,
                e.at_cos, D(sparky_precision()));
  /* the bounds sparky.h documents for sparky_precision() (float ~1e-6, double ~1e-15) */
#if SPARKY_REAL_IS_FLOAT
  ck_assert(D(sparky_precision()) <= 2e-6);
#else
  ck_assert(D(sparky_precision()) <= 5e-15);
#endif
}
END_TEST

START_TEST(test_trig_outside) {
  const double X = SPARKY_TRIG_MAX_RAD;
  const sparky_real bad[] = {R(NAN),       R(-NAN),      R(INFINITY),
                             R(-INFINITY), R(X * 1.001), R(-X * 1.001),
                             R(1e7),       R(-1e30),     next_toward(R(X), R(INFINITY))};
  for (size_t i = 0; i < sizeof bad / sizeof bad[0]; ++i) {
    sparky_real s = R(7.0), c = R(7.0);
    sparky_sincos(bad[i], &s, &c);
    ck_assert_msg(s == R(0.0) && c == R(1.0), "x = %g: sin %g cos %g, want 0 and 1", D(bad[i]),
                  D(s), D(c));
    ck_assert(sparky_sin(bad[i]) == R(0.0));
    ck_assert(sparky_cos(bad[i]) == R(1.0));
  }
}
END_TEST

/* sin^2 + cos^2 = 1 and the symmetries, as a check independent of libm. */
START_TEST(test_trig_identities) {
  rng r;
  rng_init(&r, 22);
  const double X = SPARKY_TRIG_MAX_RAD;
  for (int i = 0; i < SAMPLES(200000); ++i) {
    sparky_real x = R(rng_uniform(&r, -X, X));
    sparky_real s, c, sn, cn;
    sparky_sincos(x, &s, &c);
    sparky_sincos(-x, &sn, &cn);
    ld one = L(s) * L(s) + L(c) * L(c);
    ck_assert_msg(fabsl(one - 1.0L) <= 4.0L * L(sparky_precision()), "x=%g: s^2+c^2-1 = %Lg", D(x),
                  one - 1.0L);
    ck_assert_msg(fabsl(L(sn) + L(s)) <= 2.0L * L(sparky_precision()), "odd sin at %g", D(x));
    ck_assert_msg(fabsl(L(cn) - L(c)) <= 2.0L * L(sparky_precision()), "even cos at %g", D(x));
  }
}
END_TEST

Suite *suite_trig(void) {
  Suite *s = suite_create("trig");
  TCase *tc = tcase_create("sincos");
  tcase_set_timeout(tc, 600);
  tcase_add_test(tc, test_trig_domain);
  tcase_add_test(tc, test_trig_outside);
  tcase_add_test(tc, test_trig_identities);
  suite_add_tcase(s, tc);
  return s;
}
