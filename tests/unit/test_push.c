/* test_push.c - the push scenario's supervisor (sparky/ctrl.h
 * sparky_ctrl_push_*) in both precisions: the plan's lean band, each phase
 * change from scripted measurements (the contact the detector reports, the
 * lean-in's end, the plan's end, the abort, the release's end and its
 * timeout, the back away's end), the governor, bad measurements and an
 * invalid plan or belief. */
#include <check.h>
#include <math.h>
#include <stdio.h>
#include <string.h>

#include "sparky/ctrl.h"
#include "testutil.h"

/* The default design of `sparky-dyn gains`, rounded (as test_ctrl.c). */
static const sparky_real push_K[4] = {(sparky_real)-194.1538, (sparky_real)-142.6920,
                                      (sparky_real)-391.7788, (sparky_real)-78.96825};
/* The default arm's theta - phi (data/sparky.params' theta at phi = 0). */
#define PUSH_ARM_RAD 1.2309594173407745

typedef struct push_fix {
  sparky_params p;
  sparky_full_model m;
  sparky_ctrl_config c;
  sparky_ctrl_state cs;
  sparky_ctrl_push_plan pl;
  sparky_ctrl_push_state ps;
} push_fix;

static void fix_init(push_fix *f) {
  default_params(&f->p);
  sparky_body_params b;
  sparky_body_params_default(&f->p, &b);
  ck_assert_uint_eq(sparky_full_model_init(&f->m, &f->p, &b), 0u);
  ck_assert_uint_eq(sparky_ctrl_config_init(&f->c, &f->m, push_K, (sparky_real)1000.0), 0u);
  ck_assert_uint_eq(sparky_ctrl_push_plan_init(&f->pl, &f->p, (sparky_real)PUSH_ARM_RAD), 0u);
  const sparky_ctrl_meas z = {0, 0, 0, 0};
  sparky_ctrl_push_reset(&f->c, &f->cs, &f->ps, &z);
}

/* One sample at z (the detector's contact forced to contact, as it would
 * report it); returns the flags, the set point and output into *sp, *out. */
static uint32_t fix_step(push_fix *f, const sparky_ctrl_meas *z, uint32_t contact,
                         sparky_ctrl_setpoint *sp, sparky_ctrl_output *out) {
  f->cs.contact = contact;
  return sparky_ctrl_push_step(&f->pl, &f->p, &f->c, &f->cs, &f->ps, z, sp, out);
}

static void assert_finite_setpoint(const sparky_ctrl_setpoint *sp) {
  ck_assert(isfinite((double)sp->v_mps) && isfinite((double)sp->v_plan_mps) &&
            isfinite((double)sp->T_ff_Nm) && isfinite((double)sp->T_box_Nm) &&
            isfinite((double)sp->range.lo_Nm) && isfinite((double)sp->range.hi_Nm));
}

START_TEST(push_plan_lean_band) {
  push_fix f;
  fix_init(&f);
  printf("push plan (%s): lean band %.4g .. %.4g rad, ok %u\n", PRECISION_NAME,
         (double)f.pl.lean_lo_rad, (double)f.pl.lean_hi_rad, f.pl.lean_ok);
  ck_assert_uint_eq(f.pl.lean_ok, 1u);
  ck_assert(f.pl.lean_lo_rad > 0 && f.pl.lean_lo_rad < f.pl.lean_hi_rad);
  ck_assert(f.pl.lean_hi_rad <= (sparky_real)0.8);
  /* an invalid belief or plan: said, the band empty at 0 */
  sparky_params bad = f.p;
  bad.M_kg = (sparky_real)-1.0;
  sparky_ctrl_push_plan pl;
  ck_assert_uint_eq(sparky_ctrl_push_plan_init(&pl, &bad, (sparky_real)PUSH_ARM_RAD),
                    SPARKY_FLAG_PARAMS);
  ck_assert(pl.lean_lo_rad == 0 && pl.lean_hi_rad == 0 && pl.lean_ok == 0u);
  pl = f.pl;
  pl.peak_mps = (sparky_real)NAN;
  ck_assert_uint_eq(sparky_ctrl_push_plan_lean(&pl, &f.p), SPARKY_FLAG_PARAMS);
  pl = f.pl;
  pl.release_m = pl.distance_m;
  ck_assert_uint_eq(sparky_ctrl_push_plan_lean(&pl, &f.p), SPARKY_FLAG_PARAMS);
}
END_TEST

/* Approach until the detector reports contact; the lean-in presses from
 * below; the plan begins when the pitch reaches the band. */
START_TEST(push_approach_contact_lean_in_plan) {
  push_fix f;
  fix_init(&f);
  sparky_ctrl_setpoint sp;
  sparky_ctrl_output out;
  sparky_ctrl_meas z = {(sparky_real)0.01, (sparky_real)0.1, 0, 0};
  ck_assert_uint_eq(f.cs.phase, SPARKY_CTRL_APPROACH);
  for (int k = 0; k < 100; ++k)
    ck_assert_uint_eq(fix_step(&f, &z, 0u, &sp, &out) & SPARKY_FLAGS_INVALID, 0u);
  ck_assert_uint_eq(f.cs.phase, SPARKY_CTRL_APPROACH);
  ck_assert(sp.v_mps == f.pl.approach_mps && sp.T_ff_Nm == 0 && sp.range.hi_Nm == 0);
  ck_assert_uint_eq(f.ps.samples, 100u);
  /* contact: push, the lean-in at the band's lean, no load correction */
  (void)fix_step(&f, &z, 1u, &sp, &out);
  ck_assert_uint_eq(f.cs.phase, SPARKY_CTRL_PUSH);
  ck_assert_double_eq_tol((double)f.ps.t_push_s, 0.1, 1e-6);
  const sparky_real lean =
      f.pl.lean_lo_rad + f.pl.lean_bias * (f.pl.lean_hi_rad - f.pl.lean_lo_rad);
  ck_assert(f.ps.phi_plan_rad == lean && f.c.push_lean_rad == lean && f.c.load_gain == 0);
  ck_assert(f.ps.t_plan_s == 0 && sp.v_plan_mps == 0);
  /* the lean-in's range: from lean_in_fraction of the rest's lower edge */
  sparky_torque_interval rest;
  const sparky_input now = {z.phi_rad + f.pl.arm_rad, z.phi_rad, 0};
  (void)sparky_torque_range(&f.p, &now, SPARKY_DIR_REST, SPARKY_MODE_PUSH, &rest);
  ck_assert(sp.range.lo_Nm == rest.lo_Nm * f.pl.lean_in_fraction);
  ck_assert(sp.range.hi_Nm >= sp.range.lo_Nm);
  /* still short of the band: leaning in */
  z.v_mps = 0;
  z.phi_rad = f.pl.lean_lo_rad * (sparky_real)0.5;
  (void)fix_step(&f, &z, 1u, &sp, &out);
  ck_assert(f.cs.phase == SPARKY_CTRL_PUSH && f.ps.t_plan_s == 0);
  /* reached: the plan begins where the robot is, at the pitch now */
  z.phi_rad = lean;
  z.x_m = (sparky_real)0.02;
  (void)fix_step(&f, &z, 1u, &sp, &out);
  ck_assert(f.ps.t_plan_s > 0 && f.ps.x_plan0_m == z.x_m && f.c.load_gain == 1);
  ck_assert(f.ps.phi_plan_rad == lean && f.ps.rate == 1 && f.ps.tau_s > 0);
  ck_assert(sp.T_ff_Nm > 0 && sp.T_box_Nm > 0); /* the plan's first acceleration */
  (void)fix_step(&f, &z, 1u, &sp, &out);
  ck_assert(sp.v_plan_mps > 0 && f.ps.v_plan_mps == sp.v_plan_mps);
  assert_finite_setpoint(&sp);
}
END_TEST

/* The lean-in ends after lean_in_max_s even if the pitch never reaches
 * the band, the plan's lean then the band's lower end. */
START_TEST(push_lean_in_timeout) {
  push_fix f;
  fix_init(&f);
  sparky_ctrl_setpoint sp;
  sparky_ctrl_output out;
  const sparky_ctrl_meas z = {0, 0, 0, 0};
  (void)fix_step(&f, &z, 1u, &sp, &out);
  ck_assert_uint_eq(f.cs.phase, SPARKY_CTRL_PUSH);
  const int n = (int)lround((double)f.pl.lean_in_max_s * 1000.0);
  int k = 0;
  while (f.ps.t_plan_s == 0 && k < n + 10) {
    (void)fix_step(&f, &z, 1u, &sp, &out);
    ++k;
  }
  printf("push lean-in timeout (%s): the plan began after %d samples\n", PRECISION_NAME, k);
  ck_assert_int_ge(k, n - 1);
  ck_assert_int_le(k, n + 1);
  ck_assert(f.ps.phi_plan_rad == f.pl.lean_lo_rad);
}
END_TEST

/* The plan runs its clock out (the release, not aborted); the release
 * ends when the contact is no longer detected; back away back_m at its
 * ramp, then balance at the usual ramp. */
START_TEST(push_plan_release_back_balance) {
  push_fix f;
  fix_init(&f);
  const sparky_real accel0 = f.c.accel_max_mps2;
  sparky_ctrl_setpoint sp;
  sparky_ctrl_output out;
  sparky_ctrl_meas z = {0, 0, 0, 0};
  (void)fix_step(&f, &z, 1u, &sp, &out);
  z.phi_rad = f.ps.phi_plan_rad;
  int k = 0;
  while (f.cs.phase == SPARKY_CTRL_PUSH && k < 20000) {
    z.v_mps = sp.v_plan_mps; /* the robot follows its plan */
    z.x_m += z.v_mps * (sparky_real)1e-3;
    (void)fix_step(&f, &z, 1u, &sp, &out);
    ++k;
  }
  const double plan_s = (double)(f.pl.peak_mps / f.pl.accel_mps2 +
                                 (f.pl.distance_m - f.pl.release_m) / f.pl.peak_mps);
  printf("push plan (%s): released after %.4g s of plan (%.4g s at rate 1), clock rate >= %.3g, "
         "%.4g m short\n",
         PRECISION_NAME, (double)(f.ps.t_release_s - f.ps.t_plan_s), plan_s, (double)f.ps.rate_min,
         (double)f.ps.plan_end_err_m);
  ck_assert_uint_eq(f.cs.phase, SPARKY_CTRL_RELEASE);
  ck_assert_uint_eq(f.ps.aborted, 0u);
  ck_assert(f.ps.rate_min >= f.pl.gov_min && f.ps.rate_min <= 1);
  ck_assert_double_ge((double)(f.ps.t_release_s - f.ps.t_plan_s), plan_s - 2e-3);
  ck_assert_double_lt(fabs((double)f.ps.plan_end_err_m), 0.05);
  /* in the release: the range widened above, down to -T_max */
  ck_assert(sp.range.lo_Nm == -f.c.T_max_Nm && sp.range.lo_bits == SPARKY_FLAG_TORQUE);
  ck_assert(sp.T_ff_Nm == 0 && sp.v_plan_mps == 0);
  /* still in contact: still releasing */
  z.v_mps = 0;
  (void)fix_step(&f, &z, 1u, &sp, &out);
  ck_assert_uint_eq(f.cs.phase, SPARKY_CTRL_RELEASE);
  /* the contact gone: back away, gently */
  (void)fix_step(&f, &z, 0u, &sp, &out);
  ck_assert_uint_eq(f.cs.phase, SPARKY_CTRL_BACK_AWAY);
  ck_assert(f.ps.back_given == 1u && f.ps.x_back_m == z.x_m && f.ps.release_timeout == 0u);
  ck_assert(f.c.accel_max_mps2 == f.pl.back_accel_mps2);
  ck_assert(sp.v_mps == f.pl.back_mps);
  /* not yet back_m behind */
  const sparky_real x_back = f.ps.x_back_m;
  z.x_m = x_back - f.pl.back_m * (sparky_real)0.5;
  (void)fix_step(&f, &z, 0u, &sp, &out);
  ck_assert_uint_eq(f.cs.phase, SPARKY_CTRL_BACK_AWAY);
  z.x_m = x_back - f.pl.back_m * (sparky_real)1.01;
  (void)fix_step(&f, &z, 0u, &sp, &out);
  ck_assert_uint_eq(f.cs.phase, SPARKY_CTRL_BALANCE);
  ck_assert(f.c.accel_max_mps2 == accel0 && f.ps.t_balance_s > f.ps.t_back_s);
  /* balance stays */
  (void)fix_step(&f, &z, 1u, &sp, &out);
  ck_assert_uint_eq(f.cs.phase, SPARKY_CTRL_BALANCE);
}
END_TEST

/* The pitch off the plan's lean aborts the push (released at once, said);
 * a release that does not let go ends after release_max_s (said). */
START_TEST(push_abort_and_release_timeout) {
  push_fix f;
  fix_init(&f);
  sparky_ctrl_setpoint sp;
  sparky_ctrl_output out;
  sparky_ctrl_meas z = {0, 0, 0, 0};
  (void)fix_step(&f, &z, 1u, &sp, &out);
  z.phi_rad = f.ps.phi_plan_rad;
  for (int k = 0; k < 500; ++k)
    (void)fix_step(&f, &z, 1u, &sp, &out);
  ck_assert(f.cs.phase == SPARKY_CTRL_PUSH && f.ps.t_plan_s > 0);
  z.phi_rad = f.ps.phi_plan_rad + f.pl.abort_rad * (sparky_real)1.1;
  (void)fix_step(&f, &z, 1u, &sp, &out);
  ck_assert_uint_eq(f.cs.phase, SPARKY_CTRL_RELEASE);
  ck_assert_uint_eq(f.ps.aborted, 1u);
  const int n = (int)lround((double)f.pl.release_max_s * 1000.0);
  int k = 0;
  while (f.cs.phase == SPARKY_CTRL_RELEASE && k < n + 10) {
    (void)fix_step(&f, &z, 1u, &sp, &out);
    ++k;
  }
  ck_assert_uint_eq(f.cs.phase, SPARKY_CTRL_BACK_AWAY);
  ck_assert_uint_eq(f.ps.release_timeout, 1u);
  ck_assert_int_ge(k, n - 1);
  ck_assert_int_le(k, n + 1);
}
END_TEST

/* A box the believed one cannot accelerate as planned (a floor of mu3 0.9:
 * the envelope is below the plan's ramp): the governor slows the plan's
 * clock, never faster than gov_rate_per_s, never below gov_min. */
START_TEST(push_governor_slows) {
  push_fix f;
  fix_init(&f);
  f.p.mu3 = (sparky_real)0.9;
  ck_assert_uint_eq(sparky_ctrl_push_plan_lean(&f.pl, &f.p), 0u);
  sparky_ctrl_setpoint sp;
  sparky_ctrl_output out;
  sparky_ctrl_meas z = {0, 0, 0, 0};
  (void)fix_step(&f, &z, 1u, &sp, &out);
  z.phi_rad = f.ps.phi_plan_rad;
  double worst_fall = 0.0;
  sparky_real prev = 1;
  for (int k = 0; k < 1000; ++k) {
    (void)fix_step(&f, &z, 1u, &sp, &out);
    if (f.ps.t_plan_s > 0) {
      worst_fall = fmax(worst_fall, (double)(prev - f.ps.rate));
      prev = f.ps.rate;
    }
  }
  printf("push governor (%s): mu3 0.9: clock rate %.3g after 1 s, largest fall per sample %.3g\n",
         PRECISION_NAME, (double)f.ps.rate, worst_fall);
  ck_assert(f.ps.rate < (sparky_real)0.9 && f.ps.rate >= f.pl.gov_min);
  ck_assert_double_le(worst_fall, (double)f.pl.gov_rate_per_s * 1e-3 * (1.0 + 1e-5));
}
END_TEST

/* A measurement not finite: INPUT, 0 N m, every memory kept, the set
 * point finite; an invalid plan or belief: PARAMS, the same. */
START_TEST(push_bad_inputs) {
  push_fix f;
  fix_init(&f);
  sparky_ctrl_setpoint sp;
  sparky_ctrl_output out;
  sparky_ctrl_meas z = {0, 0, 0, 0};
  (void)fix_step(&f, &z, 1u, &sp, &out);
  z.phi_rad = f.ps.phi_plan_rad;
  for (int k = 0; k < 300; ++k)
    (void)fix_step(&f, &z, 1u, &sp, &out);
  ck_assert(f.cs.phase == SPARKY_CTRL_PUSH && f.ps.t_plan_s > 0);
  const sparky_real bad_vals[3] = {(sparky_real)NAN, (sparky_real)INFINITY, (sparky_real)1e30};
  for (int i = 0; i < 12; ++i) {
    const push_fix keep = f;
    sparky_ctrl_meas zb = z;
    sparky_real *field[4] = {&zb.x_m, &zb.v_mps, &zb.phi_rad, &zb.phi_dot_radps};
    *field[i % 4] = bad_vals[i / 4];
    const uint32_t flags = fix_step(&f, &zb, 1u, &sp, &out);
    ck_assert_uint_ne(flags & SPARKY_FLAG_INPUT, 0u);
    ck_assert(out.torque_Nm == 0);
    f.cs.contact = keep.cs.contact;
    ck_assert(memcmp(&f.ps, &keep.ps, sizeof f.ps) == 0);
    ck_assert(memcmp(&f.cs, &keep.cs, sizeof f.cs) == 0);
    ck_assert(memcmp(&f.c, &keep.c, sizeof f.c) == 0);
    assert_finite_setpoint(&sp);
  }
  /* an invalid plan, an invalid belief */
  for (int i = 0; i < 3; ++i) {
    const push_fix keep = f;
    if (i == 0)
      f.pl.gov_min = 0;
    else if (i == 1)
      f.pl.distance_m = (sparky_real)NAN;
    else
      f.p.mu3 = (sparky_real)-1;
    const uint32_t flags = fix_step(&f, &z, 1u, &sp, &out);
    ck_assert_uint_eq(flags & (SPARKY_FLAG_PARAMS | SPARKY_FLAG_INPUT), SPARKY_FLAG_PARAMS);
    ck_assert(out.torque_Nm == 0);
    ck_assert(memcmp(&f.ps, &keep.ps, sizeof f.ps) == 0);
    ck_assert(memcmp(&f.cs, &keep.cs, sizeof f.cs) == 0);
    assert_finite_setpoint(&sp);
    f = keep;
  }
  /* and the push goes on */
  ck_assert_uint_eq(fix_step(&f, &z, 1u, &sp, &out) & SPARKY_FLAGS_INVALID, 0u);
  ck_assert(out.torque_Nm != 0);
}
END_TEST

Suite *suite_push(void) {
  Suite *s = suite_create("push");
  TCase *t = tcase_create("push");
  tcase_set_timeout(t, 60);
  tcase_add_test(t, push_plan_lean_band);
  tcase_add_test(t, push_approach_contact_lean_in_plan);
  tcase_add_test(t, push_lean_in_timeout);
  tcase_add_test(t, push_plan_release_back_balance);
  tcase_add_test(t, push_abort_and_release_timeout);
  tcase_add_test(t, push_governor_slows);
  tcase_add_test(t, push_bad_inputs);
  suite_add_tcase(s, t);
  return s;
}
