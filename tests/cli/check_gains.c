/* check_gains.c - Check tests of `sparky-dyn gains`' cores: the plant's
 * linearisation (numerical against the closed form), the zero-order hold,
 * the Riccati design and its failures, the margins, the gains file. */
#include <check.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "gains_core.h"
#include "gains_lqr.h"
#include "paramfile.h"

static void default_sparky(sparky_params *p) {
  char err[512];
  ck_assert_msg(cli_params_load("data/sparky.params", p, err, sizeof err) == 0, "%s", err);
}

static void default_model(sparky_full_model *m, sparky_params *p) {
  default_sparky(p);
  sparky_body_params b;
  sparky_body_params_default(p, &b);
  ck_assert_uint_eq(sparky_full_model_init(m, p, &b), 0u);
}

static double plant_diff(double A1[GAINS_N][GAINS_N], const double B1[GAINS_N],
                         double A2[GAINS_N][GAINS_N], const double B2[GAINS_N]) {
  double d = 0.0, s = 0.0;
  for (int i = 0; i < GAINS_N; ++i) {
    for (int j = 0; j < GAINS_N; ++j) {
      d = fmax(d, fabs(A1[i][j] - A2[i][j]));
      s = fmax(s, fabs(A2[i][j]));
    }
    d = fmax(d, fabs(B1[i] - B2[i]));
    s = fmax(s, fabs(B2[i]));
  }
  return d / s;
}

static void default_design(gains_design *d) {
  sparky_full_model m;
  sparky_params p;
  default_model(&m, &p);
  char err[256];
  memset(d, 0, sizeof *d);
  ck_assert_int_eq(gains_linearise_numeric(&m, d->Ac, d->Bc, err, sizeof err), 0);
  d->rate_Hz = 1000.0;
  const double q[GAINS_N] = {400.0, 4.0, 400.0, 1.0};
  memcpy(d->q, q, sizeof q);
  d->r = 0.01;
  d->max_iter = GAINS_MAX_ITER;
}

/* The numerical linearisation of the full model equals the closed form of
 * docs/model.md 11.1, for the default Sparky and for varied bodies. */
START_TEST(linearise_numeric_vs_closed_form) {
  sparky_params p;
  default_sparky(&p);
  const double scale[4] = {1.0, 0.5, 2.0, 1.3};
  for (int k = 0; k < 4; ++k) {
    sparky_params q = p;
    q.m2_kg *= (sparky_real)scale[k];
    q.r2_m *= (sparky_real)(1.0 / scale[k] + 0.2);
    q.m1_kg *= (sparky_real)scale[3 - k];
    sparky_body_params b;
    sparky_body_params_default(&q, &b);
    b.J_w_kgm2 *= (sparky_real)scale[k];
    sparky_full_model m;
    ck_assert_uint_eq(sparky_full_model_init(&m, &q, &b), 0u);
    double An[GAINS_N][GAINS_N], Bn[GAINS_N], Aa[GAINS_N][GAINS_N], Ba[GAINS_N];
    char err[256];
    ck_assert_int_eq(gains_linearise_numeric(&m, An, Bn, err, sizeof err), 0);
    gains_linearise_analytic(&m, Aa, Ba);
    const double d = plant_diff(An, Bn, Aa, Ba);
    printf("linearisation %d: numeric vs closed form %.3g relative\n", k, d);
    ck_assert_double_lt(d, 1e-8);
    ck_assert_double_gt(Aa[3][2], 0.0); /* the pendulum falls */
  }
}
END_TEST

/* Invalid parameters reach the evaluation's flags: refused. */
START_TEST(linearise_refuses_invalid_model) {
  sparky_params p;
  default_sparky(&p);
  sparky_body_params b;
  sparky_body_params_default(&p, &b);
  p.m2_kg = -1.0;
  sparky_full_model m;
  ck_assert_uint_ne(sparky_full_model_init(&m, &p, &b), 0u);
  double A[GAINS_N][GAINS_N], B[GAINS_N];
  char err[256] = "";
  ck_assert_int_eq(gains_linearise_numeric(&m, A, B, err, sizeof err), -1);
  ck_assert_ptr_nonnull(strstr(err, "cannot be evaluated"));
}
END_TEST

/* Two double integrators: A = [1 dt; 0 1], B = (dt^2/2, dt). */
START_TEST(zoh_double_integrator) {
  double Ac[GAINS_N][GAINS_N] = {{0, 1, 0, 0}, {0, 0, 0, 0}, {0, 0, 0, 1}, {0, 0, 0, 0}};
  double Bc[GAINS_N] = {0, 2, 0, -3};
  double A[GAINS_N][GAINS_N], B[GAINS_N];
  const double dt = 0.01;
  ck_assert_int_eq(gains_discretise((const double(*)[GAINS_N])Ac, Bc, dt, A, B), 0);
  const double Aw[GAINS_N][GAINS_N] = {{1, dt, 0, 0}, {0, 1, 0, 0}, {0, 0, 1, dt}, {0, 0, 0, 1}};
  const double Bw[GAINS_N] = {dt * dt, 2 * dt, 0, 0};
  for (int i = 0; i < GAINS_N; ++i)
    for (int j = 0; j < GAINS_N; ++j)
      ck_assert_double_eq_tol(A[i][j], Aw[i][j], 1e-15);
  ck_assert_double_eq_tol(B[0], Bw[0], 1e-16);
  ck_assert_double_eq_tol(B[1], Bw[1], 1e-16);
  ck_assert_double_eq_tol(B[2], -1.5 * dt * dt, 1e-16);
  ck_assert_double_eq_tol(B[3], -3 * dt, 1e-16);
  double nan_dt = NAN;
  ck_assert_int_eq(gains_discretise((const double(*)[GAINS_N])Ac, Bc, nan_dt, A, B), -1);
}
END_TEST

/* The default design: the Riccati equation holds (recomputed here, apart
 * from the implementation), K is its gain, every closed-loop eigenvalue is
 * inside the unit circle, the margins bracket the design's gain of 1. */
START_TEST(design_default) {
  gains_design d;
  default_design(&d);
  gains_result r;
  char err[256] = "";
  ck_assert_int_eq(gains_design_lqr(&d, &r, err, sizeof err), GAINS_OK);
  double PA[GAINS_N][GAINS_N], PB[GAINS_N], BPA[GAINS_N], BPB = 0.0, pmax = 0.0, res = 0.0;
  for (int i = 0; i < GAINS_N; ++i) {
    PB[i] = 0.0;
    for (int j = 0; j < GAINS_N; ++j) {
      PA[i][j] = 0.0;
      for (int k = 0; k < GAINS_N; ++k)
        PA[i][j] += r.P[i][k] * r.A[k][j];
      PB[i] += r.P[i][j] * r.B[j];
    }
  }
  for (int j = 0; j < GAINS_N; ++j) {
    BPA[j] = 0.0;
    for (int k = 0; k < GAINS_N; ++k)
      BPA[j] += r.B[k] * PA[k][j];
    BPB += r.B[j] * PB[j];
  }
  for (int i = 0; i < GAINS_N; ++i) {
    const double K = BPA[i] / (d.r + BPB);
    ck_assert_double_eq_tol(r.K[i], K, 1e-9 * fabs(K));
    for (int j = 0; j < GAINS_N; ++j) {
      double APA = 0.0;
      for (int k = 0; k < GAINS_N; ++k)
        APA += r.A[k][i] * PA[k][j];
      const double rhs = (i == j ? d.q[i] : 0.0) + APA - BPA[i] * BPA[j] / (d.r + BPB);
      res = fmax(res, fabs(rhs - r.P[i][j]));
      pmax = fmax(pmax, fabs(r.P[i][j]));
    }
  }
  printf("design: %ld iterations, residual %.3g (recomputed %.3g); K = %.6g %.6g %.6g %.6g\n",
         r.iterations, r.residual, res / pmax, r.K[0], r.K[1], r.K[2], r.K[3]);
  ck_assert_double_lt(res / pmax, 1e-9);
  ck_assert_double_lt(r.residual, 1e-9);
  for (int i = 0; i < GAINS_N; ++i)
    printf("closed-loop eigenvalue %d: %.9g%+.3gi, |z| %.9g\n", i, r.cl_re[i], r.cl_im[i],
           hypot(r.cl_re[i], r.cl_im[i]));
  ck_assert_double_lt(r.cl_abs_max, 1.0);
  ck_assert_double_lt(gains_spectral_radius((const double(*)[GAINS_N])r.A, r.B, r.K, 1.0), 1.0);
  printf("margins: gain (%.6g, %.6g), phase %.6g deg at %.6g rad/s, delay %.6g s\n", r.gain_lo,
         r.gain_hi, r.phase_margin_deg, r.crossover_radps, r.delay_margin_s);
  ck_assert_double_gt(r.gain_lo, 0.0); /* the pendulum needs some torque */
  ck_assert_double_lt(r.gain_lo, 1.0);
  ck_assert_double_gt(r.gain_hi, 1.0);
  ck_assert_double_ge(
      gains_spectral_radius((const double(*)[GAINS_N])r.A, r.B, r.K, r.gain_lo * 0.99), 1.0);
  ck_assert_double_lt(
      gains_spectral_radius((const double(*)[GAINS_N])r.A, r.B, r.K, r.gain_lo * 1.01), 1.0);
  ck_assert_double_gt(r.phase_margin_deg, 30.0);
  ck_assert_double_gt(r.delay_margin_s, 2e-3); /* more than the two samples simulated */
}
END_TEST

/* An unstable mode the torque cannot reach. */
START_TEST(design_not_stabilisable) {
  gains_design d;
  default_design(&d);
  memset(d.Ac, 0, sizeof d.Ac);
  d.Ac[0][1] = 1.0;
  d.Ac[2][2] = 2.0; /* grows, and nothing drives it */
  d.Ac[3][3] = -1.0;
  const double B[GAINS_N] = {0.0, 1.0, 0.0, 1.0};
  memcpy(d.Bc, B, sizeof B);
  gains_result r;
  char err[256] = "";
  ck_assert_int_eq(gains_design_lqr(&d, &r, err, sizeof err), GAINS_NOT_STABILISABLE);
  ck_assert_ptr_nonnull(strstr(err, "not stabilisable"));
  ck_assert_double_eq_tol(hypot(r.open_re[r.unreachable], r.open_im[r.unreachable]), exp(2e-3),
                          1e-12);
}
END_TEST

START_TEST(design_no_convergence) {
  gains_design d;
  default_design(&d);
  d.max_iter = 10;
  gains_result r;
  char err[256] = "";
  ck_assert_int_eq(gains_design_lqr(&d, &r, err, sizeof err), GAINS_NO_CONVERGENCE);
  ck_assert_int_eq(r.iterations, 10);
  ck_assert_ptr_nonnull(strstr(err, "did not converge"));
}
END_TEST

START_TEST(design_bad_inputs) {
  gains_design d0;
  default_design(&d0);
  gains_result r;
  char err[256];
  for (int k = 0; k < 7; ++k) {
    gains_design d = d0;
    switch (k) {
    case 0: d.rate_Hz = 0.0; break;
    case 1: d.rate_Hz = NAN; break;
    case 2: d.r = 0.0; break;
    case 3: d.q[2] = -1.0; break;
    case 4: d.Ac[1][2] = INFINITY; break;
    case 5: d.Bc[3] = NAN; break;
    default: d.max_iter = 0; break;
    }
    ck_assert_int_eq(gains_design_lqr(&d, &r, err, sizeof err), GAINS_BAD_INPUT);
  }
}
END_TEST

static const char *tmp_file(const char *text) {
  static char path[64];
  snprintf(path, sizeof path, "/tmp/check_gains.XXXXXX");
  int fd = mkstemp(path);
  ck_assert_int_ge(fd, 0);
  FILE *f = fdopen(fd, "w");
  ck_assert_ptr_nonnull(f);
  fputs(text, f);
  fclose(f);
  return path;
}

/* Written and read back, every number to the last bit. */
START_TEST(file_round_trip) {
  gains_design d;
  default_design(&d);
  gains_result r;
  char err[256] = "";
  ck_assert_int_eq(gains_design_lqr(&d, &r, err, sizeof err), GAINS_OK);
  char path[] = "/tmp/check_gains.XXXXXX";
  int fd = mkstemp(path);
  FILE *f = fdopen(fd, "w");
  const gains_provenance pv = {"data/sparky.params", 0.0};
  ck_assert_int_eq(gains_write_file(f, &pv, &d, &r), 0);
  fclose(f);
  gains_file g;
  ck_assert_int_eq(gains_read_file(path, &g, err, sizeof err), 0);
  unlink(path);
  ck_assert(g.rate_Hz == d.rate_Hz);
  for (int i = 0; i < GAINS_N; ++i)
    ck_assert(g.K[i] == r.K[i]);
}
END_TEST

START_TEST(file_rejects) {
  static const char *const bad[][2] = {
      {"rate_Hz = 1000\nK_x = 1\nK_v = 2\nK_phi = 3\n", "key 'K_phi_dot' is missing"},
      {"rate_Hz = 1000\nK_x = 1\nK_x = 1\nK_v = 2\nK_phi = 3\nK_phi_dot = 4\n", ":3: duplicate"},
      {"rate_Hz = 1000\nK_y = 1\n", ":2: unknown key 'K_y'"},
      {"rate_Hz = 1000\nK_x = one\n", ":2: key 'K_x': 'one'"},
      {"rate_Hz = 1000\nK_x = nan\n", ":2: key 'K_x': 'nan'"},
      {"rate_Hz = 0\n", ":1: key 'rate_Hz': '0' is not a rate"},
      {"rate_Hz 1000\n", ":1: expected 'key = value'"},
  };
  for (size_t k = 0; k < sizeof bad / sizeof bad[0]; ++k) {
    const char *path = tmp_file(bad[k][0]);
    gains_file g;
    char err[512] = "";
    ck_assert_int_eq(gains_read_file(path, &g, err, sizeof err), -1);
    unlink(path);
    ck_assert_msg(strstr(err, bad[k][1]) != NULL, "case %zu: %s", k, err);
  }
  gains_file g;
  char err[512] = "";
  ck_assert_int_eq(gains_read_file("/nonexistent/gains", &g, err, sizeof err), -1);
  ck_assert_ptr_nonnull(strstr(err, "cannot open"));
}
END_TEST

static Suite *suite(void) {
  Suite *s = suite_create("gains");
  TCase *t = tcase_create("core");
  tcase_set_timeout(t, 60);
  tcase_add_test(t, linearise_numeric_vs_closed_form);
  tcase_add_test(t, linearise_refuses_invalid_model);
  tcase_add_test(t, zoh_double_integrator);
  tcase_add_test(t, design_default);
  tcase_add_test(t, design_not_stabilisable);
  tcase_add_test(t, design_no_convergence);
  tcase_add_test(t, design_bad_inputs);
  tcase_add_test(t, file_round_trip);
  tcase_add_test(t, file_rejects);
  suite_add_tcase(s, t);
  return s;
}

int main(void) {
  SRunner *r = srunner_create(suite());
  srunner_run_all(r, CK_NORMAL);
  int failed = srunner_ntests_failed(r);
  srunner_free(r);
  return failed == 0 ? EXIT_SUCCESS : EXIT_FAILURE;
}
