/* test_ctrl.c - the balance and push controller (sparky/ctrl.h) in both
 * precisions: its plant, its law against the full model in closed loop
 * (balance from a pitch offset, drive to a velocity), the clamps and their
 * bits, the contact estimate, bad inputs. */
#include <check.h>
#include <math.h>
#include <stdio.h>
#include <string.h>

#include "sparky/ctrl.h"
#include "testutil.h"

/* The default design of `sparky-dyn gains` (1 kHz, Q = diag(400, 4, 400,
 * 1), R = 0.01), rounded: the tests' input, not a result they check. */
static const sparky_real default_K[4] = {(sparky_real)-194.1538, (sparky_real)-142.6920,
                                         (sparky_real)-391.7788, (sparky_real)-78.96825};

static void default_model(sparky_full_model *m) {
  sparky_params p;
  default_params(&p);
  sparky_body_params b;
  sparky_body_params_default(&p, &b);
  ck_assert_uint_eq(sparky_full_model_init(m, &p, &b), 0u);
}

static void default_config(const sparky_full_model *m, sparky_ctrl_config *c) {
  ck_assert_uint_eq(sparky_ctrl_config_init(c, m, default_K, (sparky_real)1000.0), 0u);
}

/* The robot alone, hand separated, wheels rolling: z' at z and torque T. */
static void robot_rate(const sparky_full_model *m, const double z[4], double T, double dz[4]) {
  sparky_full_state s;
  memset(&s, 0, sizeof s);
  const sparky_real r1 = m->base.p.r1_m;
  s.x_m = (sparky_real)z[0];
  s.v_mps = (sparky_real)z[1];
  s.phi_rad = (sparky_real)z[2];
  s.phi_dot_radps = (sparky_real)z[3];
  s.psi_rad = s.x_m / r1;
  s.psi_dot_radps = s.v_mps / r1;
  s.xb_m = s.x_m + (sparky_real)20.0;
  s.yb_m = m->base.p.e_y_m / 2;
  const sparky_full_mode mode = {0, SPARKY_HAND_SEPARATED, SPARKY_SUPPORT_FLAT, 0};
  const sparky_full_input in = {(sparky_real)T, (sparky_real)0.0};
  sparky_full_result r;
  const uint32_t flags = sparky_full_evaluate(m, &s, &mode, &in, &r);
  ck_assert_uint_eq(flags & (SPARKY_FLAG_INPUT | SPARKY_FLAG_ILL_POSED | SPARKY_FLAG_NUMERIC), 0u);
  dz[0] = z[1];
  dz[1] = (double)r.x_dd_mps2;
  dz[2] = z[3];
  dz[3] = (double)r.phi_dd_radps2;
}

/* One sample of the zero-order hold: RK4 in 10 steps. */
static void hold(const sparky_full_model *m, double z[4], double T, double dt) {
  const double h = dt / 10.0;
  for (int k = 0; k < 10; ++k) {
    double k1[4], k2[4], k3[4], k4[4], y[4];
    robot_rate(m, z, T, k1);
    for (int i = 0; i < 4; ++i)
      y[i] = z[i] + 0.5 * h * k1[i];
    robot_rate(m, y, T, k2);
    for (int i = 0; i < 4; ++i)
      y[i] = z[i] + 0.5 * h * k2[i];
    robot_rate(m, y, T, k3);
    for (int i = 0; i < 4; ++i)
      y[i] = z[i] + h * k3[i];
    robot_rate(m, y, T, k4);
    for (int i = 0; i < 4; ++i)
      z[i] += h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]);
  }
}

static sparky_ctrl_meas meas_of(const double z[4]) {
  sparky_ctrl_meas q = {(sparky_real)z[0], (sparky_real)z[1], (sparky_real)z[2], (sparky_real)z[3]};
  return q;
}

typedef struct run_stats {
  double max_abs_x, max_abs_phi, min_x, max_T;
  uint32_t flags_or;
} run_stats;

/* n samples of the closed loop from z in the state's phase. */
static void run_loop(const sparky_full_model *m, const sparky_ctrl_config *c, sparky_ctrl_state *s,
                     const sparky_ctrl_setpoint *sp, double z[4], int n, run_stats *st) {
  for (int k = 0; k < n; ++k) {
    const sparky_ctrl_meas q = meas_of(z);
    sparky_ctrl_output out;
    st->flags_or |= sparky_ctrl_step(c, s, &q, sp, &out);
    hold(m, z, (double)out.torque_Nm, 1.0 / (double)c->rate_Hz);
    st->max_abs_x = fmax(st->max_abs_x, fabs(z[0]));
    st->min_x = fmin(st->min_x, z[0]);
    st->max_abs_phi = fmax(st->max_abs_phi, fabs(z[2]));
    st->max_T = fmax(st->max_T, fabs((double)out.torque_Nm));
  }
}

START_TEST(ctrl_plant_closed_form) {
  sparky_full_model m;
  default_model(&m);
  sparky_ctrl_plant pl;
  ck_assert_uint_eq(sparky_ctrl_plant_linear(&m, &pl), 0u);
  /* K_w = 2 m1 + m2 + m1 (solid discs), I_phi = 4/3 m2 r2^2 */
  const double Kw = 24.5, mr = 7.0, Ip = 4.0 / 3.0 * 20.0 * 0.35 * 0.35, g = 9.81;
  const double D = Kw * Ip - mr * mr;
  const double want[4] = {-mr * mr * g / D, Kw * mr * g / D, (Ip / 0.1 + mr) / D,
                          -(mr / 0.1 + Kw) / D};
  const double got[4] = {(double)pl.A[1][2], (double)pl.A[3][2], (double)pl.B[1], (double)pl.B[3]};
  for (int i = 0; i < 4; ++i)
    ck_assert_double_le(fabs(got[i] - want[i]), 10.0 * (double)TOL_REL * fabs(want[i]));
  ck_assert(pl.A[0][1] == 1 && pl.A[2][3] == 1 && pl.A[0][0] == 0 && pl.B[0] == 0);
}
END_TEST

START_TEST(ctrl_config_invalid) {
  sparky_full_model m;
  default_model(&m);
  sparky_ctrl_config c;
  sparky_real K[4] = {1, 2, (sparky_real)NAN, 4};
  ck_assert_uint_eq(sparky_ctrl_config_init(&c, &m, K, 1000) & SPARKY_FLAG_PARAMS,
                    SPARKY_FLAG_PARAMS);
  ck_assert(c.K[0] == 0 && c.K[2] == 0);
  K[2] = 3;
  ck_assert_uint_eq(sparky_ctrl_config_init(&c, &m, K, 0) & SPARKY_FLAG_PARAMS, SPARKY_FLAG_PARAMS);
  ck_assert_uint_eq(sparky_ctrl_config_init(&c, &m, K, (sparky_real)INFINITY) & SPARKY_FLAG_PARAMS,
                    SPARKY_FLAG_PARAMS);
  ck_assert_uint_eq(sparky_ctrl_config_init(&c, &m, K, 500), 0u);
  /* a step with a broken config applies no torque */
  c.rate_Hz = -1;
  sparky_ctrl_state s;
  const sparky_ctrl_meas z = {0, 0, (sparky_real)0.1, 0};
  sparky_ctrl_reset(&s, &z);
  sparky_ctrl_setpoint sp;
  memset(&sp, 0, sizeof sp);
  sparky_ctrl_output out;
  ck_assert_uint_eq(sparky_ctrl_step(&c, &s, &z, &sp, &out) & SPARKY_FLAG_PARAMS,
                    SPARKY_FLAG_PARAMS);
  ck_assert(out.torque_Nm == 0);
}
END_TEST

/* Balance against the full model: from 0.05 rad of pitch at rest the robot
 * returns to balance and stays within 5 cm of its start. */
START_TEST(ctrl_balance_from_pitch_offset) {
  sparky_full_model m;
  default_model(&m);
  sparky_ctrl_config c;
  default_config(&m, &c);
  double z[4] = {0.0, 0.0, 0.05, 0.0};
  sparky_ctrl_state s;
  const sparky_ctrl_meas q = meas_of(z);
  sparky_ctrl_reset(&s, &q);
  sparky_ctrl_setpoint sp;
  memset(&sp, 0, sizeof sp);
  run_stats st = {0, 0, 0, 0, 0};
  run_loop(&m, &c, &s, &sp, z, 5000, &st);
  printf("ctrl balance (%s): after 5 s x %.3g m, phi %.3g rad; largest |x| %.4g m, |phi| %.4g rad, "
         "|T| %.4g N m\n",
         PRECISION_NAME, z[0], z[2], st.max_abs_x, st.max_abs_phi, st.max_T);
  ck_assert_double_lt(st.max_abs_x, 0.05);
  ck_assert_double_lt(fabs(z[2]), 1e-3);
  ck_assert_double_lt(fabs(z[1]), 1e-3);
  ck_assert_double_le(st.max_abs_phi, 0.05 + 1e-9);
  ck_assert_uint_eq(st.flags_or & (SPARKY_FLAG_INPUT | SPARKY_FLAG_PARAMS), 0u);
}
END_TEST

/* Drive to 0.3 m/s: the wheels first roll backward (the lean), the velocity
 * settles on the set point; then balance stops the robot. */
START_TEST(ctrl_drive_and_stop) {
  sparky_full_model m;
  default_model(&m);
  sparky_ctrl_config c;
  default_config(&m, &c);
  double z[4] = {0.0, 0.0, 0.0, 0.0};
  sparky_ctrl_state s;
  const sparky_ctrl_meas q = meas_of(z);
  sparky_ctrl_reset(&s, &q);
  ck_assert_uint_eq(sparky_ctrl_set_phase(&s, SPARKY_CTRL_DRIVE), 0u);
  sparky_ctrl_setpoint sp;
  memset(&sp, 0, sizeof sp);
  sp.v_mps = (sparky_real)0.3;
  run_stats st = {0, 0, 0, 0, 0};
  run_loop(&m, &c, &s, &sp, z, 3000, &st);
  printf("ctrl drive (%s): after 3 s v %.4g m/s, x %.4g m, phi %.3g rad; lowest x %.3g m\n",
         PRECISION_NAME, z[1], z[0], z[2], st.min_x);
  ck_assert_double_lt(fabs(z[1] - 0.3), 0.01);
  ck_assert_double_lt(st.min_x, 0.0);   /* non-minimum phase: back first */
  ck_assert_double_gt(st.min_x, -0.05); /* within the 5 cm band of balance */
  ck_assert_uint_eq(sparky_ctrl_set_phase(&s, SPARKY_CTRL_BALANCE), 0u);
  run_loop(&m, &c, &s, &sp, z, 4000, &st);
  printf("ctrl stop (%s): after 4 s more v %.3g m/s, x %.4g m (reference %.4g m)\n", PRECISION_NAME,
         z[1], z[0], (double)s.x_ref_m);
  ck_assert_double_lt(fabs(z[1]), 0.005);
  ck_assert_double_lt(fabs(z[0] - (double)s.x_ref_m), 0.01);
  ck_assert_double_lt(st.max_abs_phi, 0.2);
}
END_TEST

START_TEST(ctrl_approach_speed_and_back_away) {
  sparky_full_model m;
  default_model(&m);
  sparky_ctrl_config c;
  default_config(&m, &c);
  const sparky_ctrl_meas q = {0, 0, 0, 0};
  sparky_ctrl_state s;
  sparky_ctrl_reset(&s, &q);
  sparky_ctrl_setpoint sp;
  memset(&sp, 0, sizeof sp);
  sp.v_mps = (sparky_real)0.5;
  sparky_ctrl_output out;
  ck_assert_uint_eq(sparky_ctrl_set_phase(&s, SPARKY_CTRL_APPROACH), 0u);
  for (int k = 0; k < 2000; ++k)
    (void)sparky_ctrl_step(&c, &s, &q, &sp, &out);
  ck_assert_double_eq_tol(s.v_ref_mps, 0.1, 1e-4);
  ck_assert_uint_eq(sparky_ctrl_set_phase(&s, SPARKY_CTRL_BACK_AWAY), 0u);
  for (int k = 0; k < 2000; ++k)
    (void)sparky_ctrl_step(&c, &s, &q, &sp, &out);
  ck_assert_double_eq_tol(s.v_ref_mps, -0.5, 1e-4);
  ck_assert_uint_eq(sparky_ctrl_set_phase(&s, 6u), SPARKY_FLAG_INPUT);
  ck_assert_uint_eq(s.phase, SPARKY_CTRL_BACK_AWAY);
}
END_TEST

/* The motor's clamp away from the box, the feasible range's in push. */
START_TEST(ctrl_clamps_and_bits) {
  sparky_full_model m;
  default_model(&m);
  sparky_ctrl_config c;
  default_config(&m, &c);
  const sparky_ctrl_meas tilted = {0, 0, (sparky_real)0.3, 0};
  sparky_ctrl_state s;
  sparky_ctrl_reset(&s, &tilted);
  sparky_ctrl_setpoint sp;
  memset(&sp, 0, sizeof sp);
  sparky_ctrl_output out;
  uint32_t f = sparky_ctrl_step(&c, &s, &tilted, &sp, &out);
  ck_assert(out.torque_Nm == c.T_max_Nm && out.command_Nm > c.T_max_Nm);
  ck_assert_uint_eq(out.limit_bits, SPARKY_FLAG_TORQUE);
  ck_assert_uint_eq(f & SPARKY_CTRL_FLAG_CLAMPED, SPARKY_CTRL_FLAG_CLAMPED);
  const sparky_ctrl_meas still = {0, 0, 0, 0};
  sparky_ctrl_reset(&s, &still);
  f = sparky_ctrl_step(&c, &s, &still, &sp, &out);
  ck_assert(out.torque_Nm == 0 && out.limit_bits == 0u && (f & SPARKY_CTRL_FLAG_CLAMPED) == 0u);
  ck_assert_uint_eq(sparky_ctrl_set_phase(&s, SPARKY_CTRL_PUSH), 0u);
  sp.T_ff_Nm = 12;
  sp.v_plan_mps = (sparky_real)0.5;
  sp.range.lo_Nm = -5;
  sp.range.hi_Nm = 8;
  sp.range.lo_bits = SPARKY_FLAG_CONTACT;
  sp.range.hi_bits = SPARKY_FLAG_SLIP | SPARKY_FLAG_TIP_FRONT;
  f = sparky_ctrl_step(&c, &s, &still, &sp, &out);
  ck_assert(out.torque_Nm == 8 && out.hi_Nm == 8 && out.lo_Nm == -5);
  ck_assert_uint_eq(out.limit_bits, SPARKY_FLAG_SLIP | SPARKY_FLAG_TIP_FRONT);
  sp.T_ff_Nm = -40;
  sp.v_plan_mps = 0;
  (void)sparky_ctrl_step(&c, &s, &still, &sp, &out);
  ck_assert(out.torque_Nm == -5);
  ck_assert_uint_eq(out.limit_bits, SPARKY_FLAG_CONTACT);
  /* inside the range the law's command passes (its pitch and position
   * terms beside the feed-forward) */
  sp.T_ff_Nm = 3;
  f = sparky_ctrl_step(&c, &s, &still, &sp, &out);
  ck_assert(out.torque_Nm == out.command_Nm && out.torque_Nm > -5 && out.torque_Nm < 8);
  ck_assert(out.limit_bits == 0u && (f & SPARKY_CTRL_FLAG_CLAMPED) == 0u);
  sp.range.flags = SPARKY_FLAG_INFEASIBLE;
  f = sparky_ctrl_step(&c, &s, &still, &sp, &out);
  ck_assert(out.torque_Nm == 0);
  ck_assert_uint_eq(f & SPARKY_CTRL_FLAG_RANGE, SPARKY_CTRL_FLAG_RANGE);
}
END_TEST

/* A measurement that is not finite: no torque, the memory unchanged. */
START_TEST(ctrl_bad_measurement) {
  sparky_full_model m;
  default_model(&m);
  sparky_ctrl_config c;
  default_config(&m, &c);
  const sparky_ctrl_meas q = {0, 0, (sparky_real)0.1, 0};
  sparky_ctrl_state s;
  sparky_ctrl_reset(&s, &q);
  sparky_ctrl_setpoint sp;
  memset(&sp, 0, sizeof sp);
  sparky_ctrl_output out;
  (void)sparky_ctrl_step(&c, &s, &q, &sp, &out);
  const sparky_ctrl_state before = s;
  const sparky_real bad[3] = {(sparky_real)NAN, (sparky_real)INFINITY, (sparky_real)1e30};
  for (int k = 0; k < 3; ++k) {
    sparky_ctrl_meas z = q;
    z.phi_rad = bad[k];
    ck_assert_uint_eq(sparky_ctrl_step(&c, &s, &z, &sp, &out) & SPARKY_FLAG_INPUT,
                      SPARKY_FLAG_INPUT);
    ck_assert(out.torque_Nm == 0 && isfinite((double)out.force_est_N));
    ck_assert_int_eq(memcmp(&s, &before, sizeof s), 0);
  }
  sp.v_mps = (sparky_real)NAN;
  ck_assert_uint_eq(sparky_ctrl_step(&c, &s, &q, &sp, &out) & SPARKY_FLAG_INPUT, SPARKY_FLAG_INPUT);
  s.phase = 99u;
  sp.v_mps = 0;
  ck_assert_uint_eq(sparky_ctrl_step(&c, &s, &q, &sp, &out) & SPARKY_FLAG_INPUT, SPARKY_FLAG_INPUT);
  ck_assert(out.torque_Nm == 0);
}
END_TEST

/* The free robot's own transients are no contact: approaching from rest
 * (the torque's kick, the lean, the non-minimum-phase roll back) and
 * stopping, the force estimate stays below the threshold. */
START_TEST(ctrl_no_contact_when_free) {
  sparky_full_model m;
  default_model(&m);
  sparky_ctrl_config c;
  default_config(&m, &c);
  double z[4] = {0.0, 0.0, 0.0, 0.0};
  sparky_ctrl_state s;
  const sparky_ctrl_meas q0 = meas_of(z);
  sparky_ctrl_reset(&s, &q0);
  ck_assert_uint_eq(sparky_ctrl_set_phase(&s, SPARKY_CTRL_APPROACH), 0u);
  sparky_ctrl_setpoint sp;
  memset(&sp, 0, sizeof sp);
  sp.v_mps = (sparky_real)0.1;
  double worst = 0.0;
  uint32_t any = 0u;
  for (int k = 0; k < 4000; ++k) {
    if (k == 2000)
      ck_assert_uint_eq(sparky_ctrl_set_phase(&s, SPARKY_CTRL_BACK_AWAY), 0u);
    const sparky_ctrl_meas q = meas_of(z);
    sparky_ctrl_output out;
    (void)sparky_ctrl_step(&c, &s, &q, &sp, &out);
    hold(&m, z, (double)out.torque_Nm, 1.0 / (double)c.rate_Hz);
    worst = fmax(worst, fabs((double)out.force_est_N));
    any |= out.contact;
  }
  printf("ctrl free robot (%s): largest |force estimate| %.4g N (threshold %.4g N)\n",
         PRECISION_NAME, worst, (double)c.contact_force_N);
  ck_assert_uint_eq(any, 0u);
  ck_assert_double_lt(worst, 0.5 * (double)c.contact_force_N);
}
END_TEST

/* A robot that decelerates without a torque that explains it is pressing
 * on something: contact after contact_samples, released after as many
 * samples of a small estimate. */
START_TEST(ctrl_contact_estimate) {
  sparky_full_model m;
  default_model(&m);
  sparky_ctrl_config c;
  default_config(&m, &c);
  c.K[0] = c.K[1] = c.K[2] = c.K[3] = 0; /* torque 0: the prediction is the pitch's */
  sparky_ctrl_meas z = {0, (sparky_real)0.1, 0, 0};
  sparky_ctrl_state s;
  sparky_ctrl_reset(&s, &z);
  sparky_ctrl_setpoint sp;
  memset(&sp, 0, sizeof sp);
  sparky_ctrl_output out;
  int first = -1;
  for (int k = 0; k < 400; ++k) { /* -2 m/s^2: 49 N on 24.5 kg */
    z.v_mps = (sparky_real)(0.1 - 2.0 * (k + 1) * 1e-3);
    (void)sparky_ctrl_step(&c, &s, &z, &sp, &out);
    if (out.contact && first < 0)
      first = k;
  }
  printf("ctrl contact (%s): detected after %d samples, estimate %.4g N\n", PRECISION_NAME,
         first + 1, (double)out.force_est_N);
  ck_assert_int_ge(first, (int)c.contact_samples - 1);
  ck_assert_int_lt(first, 60);
  ck_assert_double_eq_tol(out.force_est_N, 49.0, 0.5);
  int released = -1;
  for (int k = 0; k < 400; ++k) {
    (void)sparky_ctrl_step(&c, &s, &z, &sp, &out); /* constant velocity: no force */
    if (!out.contact && released < 0)
      released = k;
  }
  ck_assert_int_ge(released, (int)c.contact_samples - 1);
  ck_assert_int_lt(released, 200);
}
END_TEST

/* The push law in contact, in this build's precision: the hand sticking at
 * the plan's lean (the source's mode, sparky_forward as the plant, the box
 * held by its friction at rest), the plan a trapezoid of 0.25 m/s^2 to
 * 0.5 m/s over 0.98 m (as the push scenario's, docs/model.md 11.9), its
 * feed-forward sparky_inverse and its clamp sparky_torque_range at the
 * pose: the robot ends within 5 mm of the plan's distance, at rest, and
 * follows it within 3 cm/s (the start from rest lags); the float build as
 * the double one. */
START_TEST(ctrl_push_follows_plan) {
  sparky_full_model m;
  default_model(&m);
  sparky_ctrl_config c;
  default_config(&m, &c);
  const sparky_params *p = &m.base.p;
  const double lean = 0.04, tr = 2.0, tc = 0.98 / 0.5 - tr, dt = 1e-3;
  c.push_lean_rad = (sparky_real)lean;
  const sparky_input pose = {(sparky_real)(1.2309594173407745 + lean), (sparky_real)lean, 0};
  double x = 0.0, v = 0.0, worst = 0.0;
  sparky_ctrl_meas z = {0, 0, (sparky_real)lean, 0};
  sparky_ctrl_state s;
  sparky_ctrl_reset(&s, &z);
  ck_assert_uint_eq(sparky_ctrl_set_phase(&s, SPARKY_CTRL_PUSH), 0u);
  uint32_t flags = 0u;
  long clamped = 0;
  const int n = (int)lround((2.0 * tr + tc + 1.0) / dt);
  for (int k = 0; k < n; ++k) {
    const double t = k * dt;
    const double a_plan = t < tr ? 0.25 : (t < tr + tc ? 0.0 : (t < 2.0 * tr + tc ? -0.25 : 0.0));
    const double v_plan =
        t < tr ? 0.25 * t : (t < tr + tc ? 0.5 : fmax(0.0, 0.5 - 0.25 * (t - tr - tc)));
    sparky_ctrl_setpoint sp;
    memset(&sp, 0, sizeof sp);
    sp.v_plan_mps = (sparky_real)v_plan;
    (void)sparky_inverse(p, &pose, SPARKY_DIR_FORWARD, (sparky_real)a_plan, &sp.T_ff_Nm);
    (void)sparky_torque_range(p, &pose, SPARKY_DIR_FORWARD, SPARKY_MODE_PUSH, &sp.range);
    z.x_m = (sparky_real)x;
    z.v_mps = (sparky_real)v;
    sparky_ctrl_output out;
    flags |= sparky_ctrl_step(&c, &s, &z, &sp, &out);
    clamped += (out.flags & SPARKY_CTRL_FLAG_CLAMPED) != 0u;
    sparky_input in = pose;
    in.torque_Nm = out.torque_Nm;
    sparky_state st;
    (void)sparky_forward(p, &in, SPARKY_DIR_FORWARD, SPARKY_MODE_PUSH, &st);
    double a = (double)st.a_mps2;
    if (v <= 0.0 && a < 0.0) /* at rest the floor's friction holds the box */
      a = 0.0;
    v = fmax(0.0, v + a * dt);
    x += v * dt;
    worst = fmax(worst, fabs(v - v_plan));
  }
  printf("ctrl push in contact (%s): %.5g m of 0.98 m, v %.3g m/s at the end, largest |v - v_plan| "
         "%.3g m/s, %ld clamped samples\n",
         PRECISION_NAME, x, v, worst, clamped);
  ck_assert_uint_eq(flags & (SPARKY_FLAG_INPUT | SPARKY_FLAG_PARAMS), 0u);
  ck_assert_double_lt(fabs(x - 0.98), 0.005);
  ck_assert_double_lt(v, 1e-3);
  ck_assert_double_lt(worst, 0.03);
}
END_TEST

/* The load estimate (docs/model.md 11.9) in push on a plant that is the
 * x row with the pitch held: the robot's mass K_w r1 per torque and a
 * constant load L (N m) the box takes, x'' = (T - L) / (K_w r1).  It
 * converges to L within its filter's time constant and a few samples, and
 * the feed-forward's correction makes the push follow the plan of a box
 * that resists more than the set point believes. */
START_TEST(ctrl_load_estimate_converges) {
  sparky_full_model m;
  default_model(&m);
  sparky_ctrl_config c;
  default_config(&m, &c);
  const double load = 6.5, believed = 4.5, dt = 1e-3;
  const double tau = 0.05; /* the default's time constant */
  c.load_gain = (sparky_real)1.0;
  sparky_ctrl_meas z = {0, 0, 0, 0};
  sparky_ctrl_state s;
  sparky_ctrl_reset(&s, &z);
  ck_assert_uint_eq(sparky_ctrl_set_phase(&s, SPARKY_CTRL_PUSH), 0u);
  double x = 0.0, v = 0.0, at_5tau = 0.0, worst_after = 0.0;
  const int n = 3000;
  for (int k = 0; k < n; ++k) {
    const double v_plan = fmin(0.25 * k * dt, 0.3);
    sparky_ctrl_setpoint sp;
    memset(&sp, 0, sizeof sp);
    sp.v_plan_mps = (sparky_real)v_plan;
    sp.T_ff_Nm = (sparky_real)believed;
    sp.T_box_Nm = (sparky_real)believed;
    sp.range.lo_Nm = (sparky_real)-30.0;
    sp.range.hi_Nm = (sparky_real)30.0;
    z.x_m = (sparky_real)x;
    z.v_mps = (sparky_real)v;
    sparky_ctrl_output out;
    const uint32_t f = sparky_ctrl_step(&c, &s, &z, &sp, &out);
    ck_assert_uint_eq(f & (SPARKY_FLAG_INPUT | SPARKY_FLAG_PARAMS), 0u);
    ck_assert(isfinite((double)out.load_Nm));
    const double a = ((double)out.torque_Nm - load) / (double)c.ff_Nm_per_mps2;
    v += a * dt;
    x += v * dt;
    if (k == (int)lround(5.0 * tau / dt))
      at_5tau = (double)out.load_Nm;
    if (k * dt > 10.0 * tau)
      worst_after = fmax(worst_after, fabs((double)out.load_Nm - load));
  }
  printf("ctrl load estimate (%s): %.4g N m after 5 tau, within %.3g N m of %g after 10 tau; "
         "v %.4g m/s of 0.3\n",
         PRECISION_NAME, at_5tau, worst_after, load, v);
  ck_assert_double_lt(fabs(at_5tau - load), 0.05 * load);
  ck_assert_double_lt(worst_after, 0.01 * load);
  ck_assert_double_lt(fabs(v - 0.3), 0.01);
}
END_TEST

/* The load estimate stays bounded (2 T_max) under an absurd measurement,
 * keeps its value on a bad one (no NaN into the memory), and a bad
 * load_gain or load_filter is a parameter error with 0 N m. */
START_TEST(ctrl_load_estimate_bounded) {
  sparky_full_model m;
  default_model(&m);
  sparky_ctrl_config c;
  default_config(&m, &c);
  sparky_ctrl_meas z = {0, 0, 0, 0};
  sparky_ctrl_state s;
  sparky_ctrl_reset(&s, &z);
  ck_assert_uint_eq(sparky_ctrl_set_phase(&s, SPARKY_CTRL_PUSH), 0u);
  sparky_ctrl_setpoint sp;
  memset(&sp, 0, sizeof sp);
  sp.range.lo_Nm = (sparky_real)-30.0;
  sp.range.hi_Nm = (sparky_real)30.0;
  sparky_ctrl_output out;
  const double bound = 2.0 * (double)c.T_max_Nm;
  for (int k = 0; k < 2000; ++k) {
    z.v_mps = (sparky_real)((k % 2) ? -1e5 : 1e5); /* a differenced velocity of 2e8 m/s^2 */
    (void)sparky_ctrl_step(&c, &s, &z, &sp, &out);
    ck_assert(isfinite((double)out.load_Nm));
    ck_assert_double_le(fabs((double)out.load_Nm), bound);
  }
  const sparky_real kept = s.load_Nm;
  const sparky_real bad[3] = {(sparky_real)NAN, (sparky_real)INFINITY, (sparky_real)1e30};
  for (int i = 0; i < 3; ++i) {
    z.v_mps = bad[i];
    const uint32_t f = sparky_ctrl_step(&c, &s, &z, &sp, &out);
    ck_assert_uint_ne(f & SPARKY_FLAG_INPUT, 0u);
    ck_assert(s.load_Nm == kept);
    ck_assert(isfinite((double)out.load_Nm));
    z.v_mps = 0;
    sp.T_box_Nm = bad[i];
    ck_assert_uint_ne(sparky_ctrl_step(&c, &s, &z, &sp, &out) & SPARKY_FLAG_INPUT, 0u);
    ck_assert(s.load_Nm == kept);
    ck_assert(out.torque_Nm == (sparky_real)0.0);
    sp.T_box_Nm = 0;
  }
  const sparky_real gains[3] = {(sparky_real)-0.1, (sparky_real)1.5, (sparky_real)NAN};
  for (int i = 0; i < 3; ++i) {
    sparky_ctrl_config b = c;
    b.load_gain = gains[i];
    ck_assert_uint_ne(sparky_ctrl_step(&b, &s, &z, &sp, &out) & SPARKY_FLAG_PARAMS, 0u);
    ck_assert(out.torque_Nm == (sparky_real)0.0);
    b = c;
    b.load_filter = gains[i] - (sparky_real)0.1; /* <= 0, > 1, NaN */
    ck_assert_uint_ne(sparky_ctrl_step(&b, &s, &z, &sp, &out) & SPARKY_FLAG_PARAMS, 0u);
  }
}
END_TEST

Suite *suite_ctrl(void) {
  Suite *s = suite_create("ctrl");
  TCase *t = tcase_create("ctrl");
  tcase_set_timeout(t, 60);
  tcase_add_test(t, ctrl_plant_closed_form);
  tcase_add_test(t, ctrl_config_invalid);
  tcase_add_test(t, ctrl_balance_from_pitch_offset);
  tcase_add_test(t, ctrl_drive_and_stop);
  tcase_add_test(t, ctrl_approach_speed_and_back_away);
  tcase_add_test(t, ctrl_clamps_and_bits);
  tcase_add_test(t, ctrl_bad_measurement);
  tcase_add_test(t, ctrl_contact_estimate);
  tcase_add_test(t, ctrl_no_contact_when_free);
  tcase_add_test(t, ctrl_push_follows_plan);
  tcase_add_test(t, ctrl_load_estimate_converges);
  tcase_add_test(t, ctrl_load_estimate_bounded);
  suite_add_tcase(s, t);
  return s;
}
