/*
 * icount.c - instructions executed per call, measured with SysTick under
 * qemu's -icount.
 *
 * With -icount shift=10 qemu advances its virtual clock by 2^10 ns per guest
 * instruction and derives SysTick (processor clock, 168 MHz on
 * netduinoplus2) from that clock, so the counter moves by a constant number
 * of ticks per instruction (about 172).  The constant is calibrated here
 * rather than assumed: a call to a function of 200 NOPs against a call to an
 * empty function of the same shape.  A count is then
 *   round((ticks(wrapper) - ticks(empty)) * 200 / (ticks(nops) - ticks(empty)))
 * i.e. the instructions of the wrapper's body: the library call itself plus
 * its argument set-up (a handful of moves and loads, the same for every
 * input).  Interrupts are masked during each measurement.  Deltas are taken
 * modulo 2^24 (SysTick's width): one wrap is handled, and nothing measured
 * here runs long enough for two (about 97 000 instructions).
 */
#include "icount.h"

#include <math.h>
#include <stdio.h>
#include <string.h>

#include "regs.h"
#include "selftest_core.h"
#include "sparky/ctrl.h"
#include "sparky/full.h"

typedef struct bench_case {
  const char *name;
  sparky_params p;
  sparky_input in;
  sparky_direction dir;
  sparky_mode mode;
  float a_mps2; /* inverse */
  float x;      /* sincos */
  /* Prepared outside the measurement (make_cases): the case's model and its
   * linearisation, for the sparky_model_* and sparky_linear_* functions. */
  sparky_model model;
  sparky_linear lin;
} bench_case;

typedef void (*bench_fn)(const bench_case *c);

/* Outputs go to globals so the calls cannot be optimised away. */
static sparky_state out_state;
static sparky_linear out_lin;
static sparky_residual_report out_res;
static sparky_torque_interval out_range;
static sparky_envelope_result out_env;
static sparky_strategy_comparison out_cmp;
static sparky_model out_model;
static volatile float out_f[2];
static volatile uint32_t out_u;

#define NOINLINE __attribute__((noinline))

static NOINLINE void run_empty(const bench_case *c) { __asm volatile("" ::"r"(c) : "memory"); }
static NOINLINE void run_nops(const bench_case *c) {
  __asm volatile(".rept 200\n\tnop\n\t.endr" ::"r"(c) : "memory");
}
static NOINLINE void run_sincos(const bench_case *c) {
  float s, k;
  sparky_sincos(c->x, &s, &k);
  out_f[0] = s;
  out_f[1] = k;
}
static NOINLINE void run_sin(const bench_case *c) { out_f[0] = sparky_sin(c->x); }
static NOINLINE void run_cos(const bench_case *c) { out_f[0] = sparky_cos(c->x); }
static NOINLINE void run_params_check(const bench_case *c) { out_u = sparky_params_check(&c->p); }
static NOINLINE void run_linearize(const bench_case *c) {
  out_u = sparky_linearize(&c->p, &c->in, c->dir, c->mode, &out_lin);
}
static NOINLINE void run_forward(const bench_case *c) {
  out_u = sparky_forward(&c->p, &c->in, c->dir, c->mode, &out_state);
}
static NOINLINE void run_inverse(const bench_case *c) {
  float T;
  out_u = sparky_inverse(&c->p, &c->in, c->dir, c->a_mps2, &T);
  out_f[0] = T;
}
static NOINLINE void run_residuals(const bench_case *c) {
  sparky_residuals(&c->p, &c->in, c->dir, &out_state, &out_res);
}
static NOINLINE void run_torque_range(const bench_case *c) {
  out_u = sparky_torque_range(&c->p, &c->in, c->dir, c->mode, &out_range);
}
static NOINLINE void run_envelope(const bench_case *c) {
  out_u = sparky_envelope(&c->p, &c->in, c->dir, c->mode, &out_env);
}
static NOINLINE void run_push_pull(const bench_case *c) {
  out_u = sparky_push_pull(&c->p, &c->in, &out_cmp);
}
static NOINLINE void run_model_init(const bench_case *c) {
  out_u = sparky_model_init(&out_model, &c->p);
}
static NOINLINE void run_model_forward(const bench_case *c) {
  out_u = sparky_model_forward(&c->model, &c->in, c->dir, c->mode, &out_state);
}
static NOINLINE void run_model_linearize(const bench_case *c) {
  out_u = sparky_model_linearize(&c->model, &c->in, c->dir, c->mode, &out_lin);
}
static NOINLINE void run_linear_evaluate(const bench_case *c) {
  out_u = sparky_linear_evaluate(&c->lin, c->in.torque_Nm, &out_state);
}
static NOINLINE void run_linear_torque_range(const bench_case *c) {
  out_u = sparky_linear_torque_range(&c->lin, &out_range);
}
static NOINLINE void run_linear_inverse(const bench_case *c) {
  float T;
  out_u = sparky_linear_inverse(&c->lin, c->a_mps2, &T);
  out_f[0] = T;
}
static NOINLINE void run_linear_envelope(const bench_case *c) {
  out_u = sparky_linear_envelope(&c->lin, &out_env);
}
static NOINLINE void run_corner(const bench_case *c) {
  out_f[0] = sparky_corner_tip_lift(c->p.mu3, c->in.torque_Nm, c->a_mps2, c->dir);
}

static NOINLINE uint32_t measure(bench_fn fn, const bench_case *c) {
  __asm volatile("cpsid i" ::: "memory");
  uint32_t a = SYST_CVR;
  fn(c);
  uint32_t b = SYST_CVR;
  __asm volatile("cpsie i" ::: "memory");
  return (a - b) & SYST_MAX;
}

static float nanf_bits(void) {
  uint32_t u = 0x7FC00000u;
  float f;
  memcpy(&f, &u, sizeof f);
  return f;
}

#define NCASES 16u

static void make_cases(const sparky_params *p, bench_case *c) {
  const float nan = nanf_bits();
  const float inf = HUGE_VALF;
  for (unsigned i = 0; i < NCASES; ++i) {
    c[i].p = *p;
    c[i].in.theta_rad = 1.1f;
    c[i].in.phi_rad = 0.05f;
    c[i].in.torque_Nm = 8.0f;
    c[i].dir = SPARKY_DIR_FORWARD;
    c[i].mode = SPARKY_MODE_PUSH;
    c[i].a_mps2 = 0.5f;
    c[i].x = 0.7f;
  }
  c[0].name = "normal-push";
  c[1].name = "normal-lift-push";
  c[1].mode = SPARKY_MODE_LIFT_PUSH, c[1].in.theta_rad = 0.6f, c[1].x = -2.0f;
  c[2].name = "normal-lift-pull";
  c[2].mode = SPARKY_MODE_LIFT_PULL, c[2].dir = SPARKY_DIR_BACKWARD, c[2].in.torque_Nm = -12.0f,
  c[2].x = 100.0f, c[2].a_mps2 = -1.0f;
  c[3].name = "rest";
  c[3].dir = SPARKY_DIR_REST, c[3].x = 4096.0f;
  c[4].name = "nan-theta";
  c[4].in.theta_rad = nan, c[4].x = nan, c[4].a_mps2 = nan;
  c[5].name = "singular-theta-0";
  c[5].in.theta_rad = 0.0f, c[5].x = 0.0f;
  c[6].name = "theta-beyond-domain";
  c[6].in.theta_rad = 5000.0f, c[6].x = 5000.0f;
  c[7].name = "inf-torque";
  c[7].in.torque_Nm = inf, c[7].x = inf, c[7].a_mps2 = inf;
  c[8].name = "nan-params";
  c[8].p.M_kg = nan, c[8].x = -inf;
  c[9].name = "negative-friction";
  c[9].p.mu3 = -1.0f, c[9].x = 1e-40f;
  c[10].name = "bad-enums";
  c[10].dir = (sparky_direction)5, c[10].mode = (sparky_mode)9, c[10].x = -0.0f;
  c[11].name = "over-torque-tipping";
  c[11].in.torque_Nm = 60.0f, c[11].in.phi_rad = -0.8f, c[11].x = 3.1415927f;
  /* theta (and phi) in every quadrant of the trigonometric range reduction
   * (q = round(2x/pi) mod 4), so the library's internal sincos calls see
   * quadrants 1, 2 and 3 too. */
  c[12].name = "theta-quadrant-1";
  c[12].in.theta_rad = 1.5f, c[12].in.phi_rad = 1.6f, c[12].x = 1.5707964f;
  c[13].name = "theta-quadrant-2";
  c[13].in.theta_rad = 2.9f, c[13].in.phi_rad = -3.0f, c[13].x = 2.9f;
  c[14].name = "theta-quadrant-3";
  c[14].in.theta_rad = 4.6f, c[14].in.phi_rad = -1.5f, c[14].x = 4.712389f;
  c[15].name = "theta-negative-quadrant-1";
  c[15].in.theta_rad = -4.7f, c[15].in.phi_rad = 7.8f, c[15].x = -4.712389f;
  /* Each case's own model (invalid parameters: the harmless set, flagged)
   * and linearisation (bad inputs: flagged, coefficients harmless). */
  for (unsigned i = 0; i < NCASES; ++i) {
    (void)sparky_model_init(&c[i].model, &c[i].p);
    (void)sparky_model_linearize(&c[i].model, &c[i].in, c[i].dir, c[i].mode, &c[i].lin);
  }
}

/* Extra inputs for sparky_sincos alone: every quadrant of the reduction
 * (q = round(2x/pi) mod 4, both signs, near and at the quadrant boundaries),
 * the domain limit and just beyond it, NaN, +-inf, subnormals, -0. */
#define NSINCOS 26u
static struct {
  const char *name;
  float x;
} sincos_cases[NSINCOS];

static void make_sincos_cases(void) {
  static const struct {
    const char *name;
    float x;
  } finite[] = {
      {"q0-zero", 0.0f},         {"q0-small", 0.3f},         {"q0-edge", 0.785f},
      {"q1-edge", 0.786f},       {"q1-pi/2", 1.5707964f},    {"q1-mid", 1.9f},
      {"q2-edge", 2.357f},       {"q2-pi", 3.1415927f},      {"q2-mid", 3.6f},
      {"q3-3pi/2", 4.712389f},   {"q3-mid", 5.2f},           {"q0-2pi", 6.2831855f},
      {"neg-q3", -1.5707964f},   {"neg-q2", -3.1415927f},    {"neg-q1", -4.712389f},
      {"neg-q0", -6.2831855f},   {"large-q1", 1000.0f},      {"large-neg", -2047.3f},
      {"domain-limit", 4096.0f}, {"beyond-domain", 4096.5f}, {"subnormal", 1e-40f},
  };
  unsigned n = 0u;
  for (; n < sizeof finite / sizeof finite[0]; ++n) {
    sincos_cases[n].name = finite[n].name;
    sincos_cases[n].x = finite[n].x;
  }
  const char *special_name[] = {"nan", "+inf", "-inf", "-0", "huge"};
  const float special_x[] = {nanf_bits(), HUGE_VALF, -HUGE_VALF, -0.0f, 3.0e38f};
  for (unsigned i = 0; i < 5u && n < NSINCOS; ++i, ++n) {
    sincos_cases[n].name = special_name[i];
    sincos_cases[n].x = special_x[i];
  }
}

/* The full model (sparky/full.h): its own cases, each with its model
 * prepared outside the measurement, a state, a mode and an input, and the
 * flag bits its evaluation must raise (checked, so that every case really
 * takes the path it is named after: a harness whose bad inputs are not
 * seen as bad would measure one path sixteen times). */
typedef struct full_case {
  const char *name;
  sparky_params p;
  sparky_body_params b;
  sparky_full_model m;
  sparky_full_state s;
  sparky_full_mode mode;
  sparky_full_input in;
  uint32_t init_expect;     /* bits sparky_full_model_init must return */
  uint32_t evaluate_expect; /* flags sparky_full_evaluate must set */
} full_case;

static sparky_full_model out_full_model;
static sparky_full_result out_full;
static sparky_full_state out_full_after;

static NOINLINE void run_body_params_check(void *ctx) {
  const full_case *c = ctx;
  out_u = sparky_body_params_check(&c->b);
}
static NOINLINE void run_full_model_init(void *ctx) {
  const full_case *c = ctx;
  out_u = sparky_full_model_init(&out_full_model, &c->p, &c->b);
}
static NOINLINE void run_full_evaluate(void *ctx) {
  const full_case *c = ctx;
  out_u = sparky_full_evaluate(&c->m, &c->s, &c->mode, &c->in, &out_full);
}
static NOINLINE void run_full_impulse(void *ctx) {
  const full_case *c = ctx;
  out_u = sparky_full_impulse(&c->m, &c->s, &c->mode, &c->in, &out_full_after, &out_full);
}
static NOINLINE void run_full_energy(void *ctx) {
  const full_case *c = ctx;
  out_f[0] = sparky_full_energy(&c->m, &c->s);
}

#define NFULL 16u
static full_case full_cases[NFULL];

/* The controller on each full case's model: gains, measurements and set
 * point from the case's state and input (its NaN/inf among them), a phase
 * per case (every phase, and invalid ones), in and out of contact. */
static sparky_ctrl_config ctrl_cfg[NFULL];
static sparky_ctrl_state ctrl_st[NFULL];
static sparky_ctrl_meas ctrl_z[NFULL];
static sparky_ctrl_setpoint ctrl_sp[NFULL];
static sparky_ctrl_output out_ctrl;

static NOINLINE void run_ctrl_step(void *ctx) {
  const unsigned i = (unsigned)((const full_case *)ctx - full_cases);
  out_u = sparky_ctrl_step(&ctrl_cfg[i], &ctrl_st[i], &ctrl_z[i], &ctrl_sp[i], &out_ctrl);
}

static NOINLINE void run_ctrl_reset(void *ctx) {
  const unsigned i = (unsigned)((const full_case *)ctx - full_cases);
  sparky_ctrl_state st;
  sparky_ctrl_reset(&st, &ctrl_z[i]);
  out_f[0] = st.x_ref_m;
}
static NOINLINE void run_ctrl_set_phase(void *ctx) {
  const unsigned i = (unsigned)((const full_case *)ctx - full_cases);
  out_u = sparky_ctrl_set_phase(&ctrl_st[i], (i * 3u) % 9u);
}

static void make_ctrl_cases(void) {
  static const float K[4] = {-194.15f, -142.69f, -391.78f, -78.97f};
  for (unsigned i = 0; i < NFULL; ++i) {
    const full_case *c = &full_cases[i];
    (void)sparky_ctrl_config_init(&ctrl_cfg[i], &c->m, K, i == 5u ? -1.0f : 1000.0f);
    const sparky_ctrl_meas z = {c->s.x_m, c->s.v_mps, c->s.phi_rad, c->s.phi_dot_radps};
    ctrl_z[i] = z;
    sparky_ctrl_reset(&ctrl_st[i], &z);
    ctrl_st[i].phase = i % 8u;
    ctrl_st[i].contact = i & 1u;
    memset(&ctrl_sp[i], 0, sizeof ctrl_sp[i]);
    ctrl_sp[i].v_mps = c->s.v_mps;
    ctrl_sp[i].v_plan_mps = c->s.vbx_mps;
    ctrl_sp[i].T_ff_Nm = c->in.torque_Nm;
    ctrl_sp[i].range.lo_Nm = -5.0f;
    ctrl_sp[i].range.hi_Nm = i == 3u ? -6.0f : 5.0f;
    ctrl_sp[i].range.hi_bits = SPARKY_FLAG_SLIP;
  }
}

/* The push supervisor on each full case's controller and belief (its
 * invalid parameters among them): the plan of the default box (one case's
 * invalid), every phase and stage of the plan, with and without contact
 * and the load estimate. */
static sparky_ctrl_push_plan push_pl[NFULL];
static sparky_ctrl_push_state push_ps[NFULL];
static sparky_ctrl_setpoint push_sp;

static NOINLINE void run_ctrl_push_step(void *ctx) {
  const unsigned i = (unsigned)((const full_case *)ctx - full_cases);
  out_u = sparky_ctrl_push_step(&push_pl[i], &full_cases[i].p, &ctrl_cfg[i], &ctrl_st[i],
                                &push_ps[i], &ctrl_z[i], &push_sp, &out_ctrl);
}
static NOINLINE void run_ctrl_push_reset(void *ctx) {
  const unsigned i = (unsigned)((const full_case *)ctx - full_cases);
  sparky_ctrl_state st;
  sparky_ctrl_push_state ps;
  sparky_ctrl_push_reset(&ctrl_cfg[i], &st, &ps, &ctrl_z[i]);
  out_f[0] = ps.v_prev_mps;
}

static void make_push_cases(const sparky_params *p) {
  sparky_ctrl_push_plan pl;
  (void)sparky_ctrl_push_plan_init(&pl, p, 1.2309594f);
  for (unsigned i = 0; i < NFULL; ++i) {
    push_pl[i] = pl;
    if (i == 9u)
      push_pl[i].gov_min = 0.0f;
    sparky_ctrl_state st;
    sparky_ctrl_push_reset(&ctrl_cfg[i], &st, &push_ps[i], &ctrl_z[i]);
    push_ps[i].t_plan_s = (i & 2u) != 0u ? 1.0f : 0.0f;
    push_ps[i].t_push_s = 0.5f;
    push_ps[i].tau_s = 0.3f * (float)i;
    push_ps[i].rate = 0.1f * (float)(i % 10u);
    push_ps[i].est_on = (i >> 2) & 1u;
    push_ps[i].rho = 1.2f;
    push_ps[i].phi_plan_rad = 0.04f;
    push_ps[i].samples = 1000u * i;
  }
}

/* The source's configuration at rest, in contact: arm at theta - phi, the
 * box's rear face at the hand, flat on the floor. */
static void full_base(const sparky_params *p, float theta, float phi, full_case *c) {
  float st, ct;
  sparky_sincos(theta, &st, &ct);
  memset(c, 0, sizeof *c);
  c->p = *p;
  sparky_body_params_default(p, &c->b);
  c->s.phi_rad = phi;
  c->s.xb_m = p->l2_m * st + 0.5f * p->e_x_m;
  c->s.yb_m = 0.5f * p->e_y_m;
  c->in.torque_Nm = 8.0f;
  c->in.arm_rad = theta - phi;
  c->mode.floor = 1;
}

static void make_full_cases(const sparky_params *p) {
  const float nan = nanf_bits();
  const float inf = HUGE_VALF;
  const uint32_t params_bit = 1u << SPARKY_ERR_NOT_FINITE;
  for (unsigned i = 0; i < NFULL; ++i) {
    full_base(p, 1.1f, 0.05f, &full_cases[i]);
  }
  full_case *c = full_cases;
  c[0].name = "source-mode-sliding";
  c[0].s.v_mps = 0.3f, c[0].s.vbx_mps = 0.3f, c[0].s.psi_dot_radps = 0.3f / p->r1_m;
  c[1].name = "hand-up-tip-front";
  c[1].mode.hand = SPARKY_HAND_SLIDE_UP, c[1].mode.support = SPARKY_SUPPORT_TIP_FRONT,
  c[1].mode.floor = 0, c[1].s.beta_rad = 0.05f, c[1].s.beta_dot_radps = 0.2f,
  c[1].s.phi_dot_radps = -0.4f, c[1].in.torque_Nm = 30.0f;
  c[2].name = "slip-back-tip-back";
  c[2].mode.wheel = -1, c[2].mode.hand = SPARKY_HAND_SLIDE_DOWN,
  c[2].mode.support = SPARKY_SUPPORT_TIP_BACK, c[2].mode.floor = -1, c[2].in.torque_Nm = -12.0f,
  c[2].s.beta_rad = -0.05f, c[2].s.v_mps = -0.2f, c[2].s.psi_dot_radps = 40.0f,
  c[2].s.vbx_mps = -0.2f;
  c[3].name = "rest-sticking";
  c[3].mode.floor = 0, c[3].in.torque_Nm = 0.0f;
  c[4].name = "hand-separated";
  c[4].mode.hand = SPARKY_HAND_SEPARATED, c[4].s.xb_m += 0.1f, c[4].s.vbx_mps = 0.1f;
  c[5].name = "nan-pitch";
  c[5].s.phi_rad = nan;
  c[5].evaluate_expect = SPARKY_FLAG_INPUT;
  c[6].name = "inf-torque";
  c[6].in.torque_Nm = inf;
  c[6].evaluate_expect = SPARKY_FLAG_INPUT;
  c[7].name = "angle-beyond-domain";
  c[7].s.psi_rad = 5000.0f;
  c[7].evaluate_expect = SPARKY_FLAG_INPUT;
  c[8].name = "bad-modes";
  c[8].mode.wheel = 2, c[8].mode.hand = 3, c[8].mode.support = -2, c[8].mode.floor = 9;
  c[8].evaluate_expect = SPARKY_FLAG_INPUT;
  c[9].name = "nan-params";
  c[9].p.M_kg = nan, c[9].b.I2_kgm2 = inf;
  c[9].init_expect = params_bit, c[9].evaluate_expect = SPARKY_FLAG_PARAMS;
  c[10].name = "bad-body-params";
  c[10].b.J_w_kgm2 = -1.0f, c[10].b.I2_kgm2 = nan, c[10].b.restitution = 2.0f;
  c[10].init_expect = params_bit | (1u << SPARKY_ERR_MASS) | (1u << SPARKY_ERR_OPTION);
  c[10].evaluate_expect = SPARKY_FLAG_PARAMS;
  c[11].name = "massless-wheel-slipping";
  c[11].b.J_w_kgm2 = 0.0f, c[11].mode.wheel = 1, c[11].s.psi_dot_radps = -5.0f;
  c[11].evaluate_expect = SPARKY_FLAG_ILL_POSED;
  /* the source's mode moving backward, steep arm, high floor friction */
  full_base(p, 0.3f, 0.05f, &c[12]);
  c[12].name = "painleve-high-friction";
  c[12].p.mu3 = 5.0f, c[12].mode.floor = -1, c[12].s.v_mps = -0.3f, c[12].s.vbx_mps = -0.3f,
  c[12].in.torque_Nm = -8.0f;
  c[12].evaluate_expect = SPARKY_FLAG_ILL_POSED;
  /* valid but extreme: a wheel of 1e6 m, a torso of 1e6 kg, fast */
  c[13].name = "overflow";
  c[13].p.m2_kg = 1e6f, c[13].p.r1_m = 1e6f, c[13].p.g_mps2 = 1.0f, c[13].p.e_y_m = 1.0f,
  c[13].p.mu_L = 0.01f;
  sparky_body_params_default(&c[13].p, &c[13].b);
  c[13].b.J_w_kgm2 = 1e-3f;
  c[13].mode = (sparky_full_mode){-1, SPARKY_HAND_SLIDE_DOWN, SPARKY_SUPPORT_TIP_BACK, 1};
  c[13].s = (sparky_full_state){0.01f,   2.997f, 1000.0f, 1e6f, 2.214f, 1.062f,
                                1000.0f, -1e6f,  1e6f,    0.5f, 0.01f,  0.01f};
  c[13].in.torque_Nm = 0.5f, c[13].in.arm_rad = 0.153f;
  c[13].evaluate_expect = SPARKY_FLAG_NUMERIC;
  /* angles in every quadrant of the trigonometric range reduction */
  full_base(p, 4.6f, 2.9f, &c[14]);
  c[14].name = "angles-quadrants-1-2-3";
  c[14].s.beta_rad = -3.0f, c[14].s.psi_rad = 1.6f, c[14].s.phi_dot_radps = 1.0f;
  full_base(p, 0.0f, 0.0f, &c[15]);
  c[15].name = "arm-vertical-elastic";
  c[15].b.restitution = 1.0f, c[15].s.psi_rad = -4.7f, c[15].s.vbx_mps = -0.3f;
  for (unsigned i = 0; i < NFULL; ++i) {
    (void)sparky_full_model_init(&full_cases[i].m, &full_cases[i].p, &full_cases[i].b);
  }
}

/* Each case's flags (the paths the counts cover), and the bits each must
 * raise; 0 when every case raised them. */
static int check_full_cases(void) {
  int rc = 0;
  for (unsigned i = 0; i < NFULL; ++i) {
    const full_case *c = &full_cases[i];
    sparky_full_model m;
    const uint32_t init = sparky_full_model_init(&m, &c->p, &c->b);
    const uint32_t ev = sparky_full_evaluate(&c->m, &c->s, &c->mode, &c->in, &out_full);
    const uint32_t im =
        sparky_full_impulse(&c->m, &c->s, &c->mode, &c->in, &out_full_after, &out_full);
    const int ok = (init & c->init_expect) == c->init_expect &&
                   (init == 0u) == (c->init_expect == 0u) &&
                   (ev & c->evaluate_expect) == c->evaluate_expect;
    printf("icount-full-case %s init 0x%lx evaluate 0x%lx impulse 0x%lx: %s\n", c->name,
           (unsigned long)init, (unsigned long)ev, (unsigned long)im,
           ok ? "ok" : "MISSING an expected bit");
    rc |= !ok;
  }
  return rc;
}

typedef struct full_bench {
  const char *name;
  void (*fn)(void *ctx);
} full_bench;

static const full_bench full_benches[] = {
    {"sparky_body_params_check", run_body_params_check},
    {"sparky_full_model_init", run_full_model_init},
    {"sparky_full_evaluate", run_full_evaluate},
    {"sparky_full_impulse", run_full_impulse},
    {"sparky_full_energy", run_full_energy},
    {"sparky_ctrl_reset", run_ctrl_reset},
    {"sparky_ctrl_set_phase", run_ctrl_set_phase},
    {"sparky_ctrl_step", run_ctrl_step},
    {"sparky_ctrl_push_reset", run_ctrl_push_reset},
    {"sparky_ctrl_push_step", run_ctrl_push_step},
};

/* As the loop of icount_run, over the full model's cases: 1 when a count
 * varied, 4 when a case did not raise its flags (OR-ed). */
static int run_full_benches(void) {
  int rc = check_full_cases() ? 4 : 0;
  for (unsigned b = 0; b < sizeof full_benches / sizeof full_benches[0]; ++b) {
    uint32_t lo = UINT32_MAX, hi = 0u;
    for (unsigned i = 0; i < NFULL; ++i) {
      (void)icount_instructions(full_benches[b].fn, &full_cases[i]);
      uint32_t n = icount_instructions(full_benches[b].fn, &full_cases[i]);
      printf("icount %s %s %lu\n", full_benches[b].name, full_cases[i].name, (unsigned long)n);
      lo = n < lo ? n : lo;
      hi = n > hi ? n : hi;
    }
    printf("icount-summary %s %lu %s %lu %lu %u\n", full_benches[b].name, (unsigned long)hi,
           lo == hi ? "same" : "VARIES", (unsigned long)lo, (unsigned long)hi, NFULL);
    rc |= lo != hi ? 1 : 0;
  }
  return rc;
}

typedef struct bench {
  const char *name;
  bench_fn fn;
} bench;

static const bench benches[] = {
    {"sparky_sincos", run_sincos},
    {"sparky_sin", run_sin},
    {"sparky_cos", run_cos},
    {"sparky_params_check", run_params_check},
    {"sparky_linearize", run_linearize},
    {"sparky_forward", run_forward},
    {"sparky_inverse", run_inverse},
    {"sparky_residuals", run_residuals},
    {"sparky_torque_range", run_torque_range},
    {"sparky_envelope", run_envelope},
    {"sparky_push_pull", run_push_pull},
    {"sparky_corner_tip_lift", run_corner},
    {"sparky_model_init", run_model_init},
    {"sparky_model_forward", run_model_forward},
    {"sparky_model_linearize", run_model_linearize},
    {"sparky_linear_evaluate", run_linear_evaluate},
    {"sparky_linear_torque_range", run_linear_torque_range},
    {"sparky_linear_inverse", run_linear_inverse},
    {"sparky_linear_envelope", run_linear_envelope},
};

static uint32_t to_instructions(uint32_t ticks, uint32_t base, uint32_t per200) {
  uint32_t d = ticks > base ? ticks - base : 0u;
  return (uint32_t)(((uint64_t)d * 200u + per200 / 2u) / per200);
}

static uint32_t cal_per200;

static NOINLINE uint32_t measure_ctx(void (*fn)(void *ctx), void *ctx) {
  __asm volatile("cpsid i" ::: "memory");
  uint32_t a = SYST_CVR;
  fn(ctx);
  uint32_t b = SYST_CVR;
  __asm volatile("cpsie i" ::: "memory");
  return (a - b) & SYST_MAX;
}

static NOINLINE void ctx_empty(void *ctx) { __asm volatile("" ::"r"(ctx) : "memory"); }

uint32_t icount_instructions(void (*fn)(void *ctx), void *ctx) {
  uint32_t base = measure_ctx(ctx_empty, ctx);
  return to_instructions(measure_ctx(fn, ctx), base, cal_per200);
}

static bench_case cases[NCASES];

int icount_run(const sparky_params *p) {
  SYST_RVR = SYST_MAX;
  SYST_CVR = 0u;
  SYST_CSR = SYST_CSR_ENABLE | SYST_CSR_CLKSOURCE;
  make_cases(p, cases);
  make_sincos_cases();
  (void)measure(run_empty, &cases[0]); /* warm-up: first read after enable */
  uint32_t base = measure(run_empty, &cases[0]);
  uint32_t base2 = measure(run_empty, &cases[0]);
  uint32_t nops = measure(run_nops, &cases[0]);
  uint32_t per200 = nops > base ? nops - base : 0u;
  printf("icount-calibration: empty call %lu ticks (again %lu), +200 nop %lu ticks: %.3f ticks per "
         "instruction\n",
         (unsigned long)base, (unsigned long)base2, (unsigned long)per200, (double)per200 / 200.0);
  /* The two empty calls may differ by a tick or so (the virtual clock's
   * rounding, which moves with the code's placement); more than half an
   * instruction's worth means the counter does not follow instructions. */
  uint32_t jitter = base > base2 ? base - base2 : base2 - base;
  if (per200 < 200u || jitter * 400u >= per200) {
    printf("icount: SysTick does not advance per instruction (run under qemu -icount shift=10)\n");
    return 2;
  }
  cal_per200 = per200;
  int rc = 0;
  for (unsigned b = 0; b < sizeof benches / sizeof benches[0]; ++b) {
    uint32_t lo = UINT32_MAX, hi = 0u;
    for (unsigned i = 0; i < NCASES; ++i) {
      (void)measure(benches[b].fn, &cases[i]);
      uint32_t n = to_instructions(measure(benches[b].fn, &cases[i]), base, per200);
      printf("icount %s %s %lu\n", benches[b].name, cases[i].name, (unsigned long)n);
      lo = n < lo ? n : lo;
      hi = n > hi ? n : hi;
    }
    unsigned ncases = NCASES;
    if (benches[b].fn == run_sincos || benches[b].fn == run_sin || benches[b].fn == run_cos) {
      bench_case extra = cases[0];
      for (unsigned i = 0; i < NSINCOS; ++i) {
        extra.x = sincos_cases[i].x;
        (void)measure(benches[b].fn, &extra);
        uint32_t n = to_instructions(measure(benches[b].fn, &extra), base, per200);
        printf("icount %s x-%s %lu\n", benches[b].name, sincos_cases[i].name, (unsigned long)n);
        lo = n < lo ? n : lo;
        hi = n > hi ? n : hi;
      }
      ncases += NSINCOS;
    }
    printf("icount-summary %s %lu %s %lu %lu %u\n", benches[b].name, (unsigned long)hi,
           lo == hi ? "same" : "VARIES", (unsigned long)lo, (unsigned long)hi, ncases);
    if (lo != hi) {
      rc = 1;
    }
  }
  make_full_cases(p);
  make_ctrl_cases();
  make_push_cases(p);
  rc |= run_full_benches();
  rc |= selftest_core_icount();
  printf("icount: %s\n", rc == 0 ? "PASS" : "FAIL");
  return rc;
}
