/*
 * driver.c - calls every hot-path function of lib/ once per input, each
 * through its own non-inlined wrapper fcw_<name>, for `make fixed-cost`.
 *
 * Run under valgrind --tool=callgrind --collect-atstart=no
 * --toggle-collect='fcw_*' --dump-after=fcw_<name> ... --combine-dumps=yes:
 * instructions are counted only inside a wrapper (the library call plus the
 * wrapper's constant call overhead), and one profile part is dumped after
 * every single call, so summarize.sh gets the exact count of each call and
 * reports min and max per function.  The driver prints how many calls it
 * made of each, so the summary can check that no call went uncounted.
 *
 * The sparky_model_* and sparky_linear_* functions run on each case's own
 * model and linearisation (made by the measured sparky_model_init() and
 * sparky_model_linearize() calls), so they see every kind of bad input too.
 *
 * Inputs (>= 1,000 per function): random valid cases in every direction and
 * mode, singular theta, NaN/inf/out-of-domain inputs, invalid parameter sets
 * (every field NaN, inf, negative, zero, huge, tiny), out-of-range enums,
 * ill-posed (high friction backward) and extreme valid cases.
 */
#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <string.h>

#include "sparky/ctrl.h"
#include "sparky/full.h"
#include "sparky/sparky.h"

#define NOINLINE __attribute__((noinline, noclone))

typedef struct fc_case {
  sparky_params p;
  sparky_input in;
  int dir, mode;
  sparky_real a_target, x, mu3, F_Oy, F_Lx;
} fc_case;

enum { N_CASES = 1500 };
static fc_case cases[N_CASES];

/* Results go to a volatile sink so nothing is optimised away. */
static volatile uint32_t sink_u;
static volatile sparky_real sink_r;

/* ---- the measured wrappers ---- */
NOINLINE static void fcw_sincos(sparky_real x, sparky_real *s, sparky_real *c) {
  sparky_sincos(x, s, c);
}
/* sparky_sin and sparky_cos are HOT in their own right (they are not
 * sparky_sincos as far as the header is concerned).  The wrapper of sin is
 * fcw_sine, not fcw_sin: with --dump-after=fcw_sin beside
 * --dump-after=fcw_sincos, callgrind stopped dumping after fcw_sincos (run.sh
 * then fails it as uncounted), one name being a prefix of the other.  run.sh
 * reports fcw_sine as sparky_sin. */
NOINLINE static sparky_real fcw_sine(sparky_real x) { return sparky_sin(x); }
NOINLINE static sparky_real fcw_cos(sparky_real x) { return sparky_cos(x); }
NOINLINE static uint32_t fcw_params_check(const sparky_params *p) { return sparky_params_check(p); }
NOINLINE static uint32_t fcw_linearize(const sparky_params *p, const sparky_input *in, int d, int m,
                                       sparky_linear *lin) {
  return sparky_linearize(p, in, (sparky_direction)d, (sparky_mode)m, lin);
}
NOINLINE static uint32_t fcw_forward(const sparky_params *p, const sparky_input *in, int d, int m,
                                     sparky_state *st) {
  return sparky_forward(p, in, (sparky_direction)d, (sparky_mode)m, st);
}
NOINLINE static uint32_t fcw_inverse(const sparky_params *p, const sparky_input *in, int d,
                                     sparky_real a, sparky_real *T) {
  return sparky_inverse(p, in, (sparky_direction)d, a, T);
}
NOINLINE static void fcw_residuals(const sparky_params *p, const sparky_input *in, int d,
                                   const sparky_state *st, sparky_residual_report *rep) {
  sparky_residuals(p, in, (sparky_direction)d, st, rep);
}
NOINLINE static uint32_t fcw_torque_range(const sparky_params *p, const sparky_input *in, int d,
                                          int m, sparky_torque_interval *r) {
  return sparky_torque_range(p, in, (sparky_direction)d, (sparky_mode)m, r);
}
NOINLINE static uint32_t fcw_envelope(const sparky_params *p, const sparky_input *in, int d, int m,
                                      sparky_envelope_result *e) {
  return sparky_envelope(p, in, (sparky_direction)d, (sparky_mode)m, e);
}
NOINLINE static uint32_t fcw_push_pull(const sparky_params *p, const sparky_input *in,
                                       sparky_strategy_comparison *c) {
  return sparky_push_pull(p, in, c);
}
NOINLINE static sparky_real fcw_corner_tip_lift(sparky_real mu3, sparky_real F_Oy, sparky_real F_Lx,
                                                int d) {
  return sparky_corner_tip_lift(mu3, F_Oy, F_Lx, (sparky_direction)d);
}

/* The pre-validated model and the functions on a linearisation. */
NOINLINE static uint32_t fcw_model_init(sparky_model *m, const sparky_params *p) {
  return sparky_model_init(m, p);
}
NOINLINE static uint32_t fcw_model_forward(const sparky_model *m, const sparky_input *in, int d,
                                           int mo, sparky_state *st) {
  return sparky_model_forward(m, in, (sparky_direction)d, (sparky_mode)mo, st);
}
NOINLINE static uint32_t fcw_model_linearize(const sparky_model *m, const sparky_input *in, int d,
                                             int mo, sparky_linear *lin) {
  return sparky_model_linearize(m, in, (sparky_direction)d, (sparky_mode)mo, lin);
}
NOINLINE static uint32_t fcw_linear_evaluate(const sparky_linear *lin, sparky_real T,
                                             sparky_state *st) {
  return sparky_linear_evaluate(lin, T, st);
}
NOINLINE static uint32_t fcw_linear_torque_range(const sparky_linear *lin,
                                                 sparky_torque_interval *r) {
  return sparky_linear_torque_range(lin, r);
}
NOINLINE static uint32_t fcw_linear_inverse(const sparky_linear *lin, sparky_real a,
                                            sparky_real *T) {
  return sparky_linear_inverse(lin, a, T);
}
NOINLINE static uint32_t fcw_linear_envelope(const sparky_linear *lin, sparky_envelope_result *e) {
  return sparky_linear_envelope(lin, e);
}

/* The full planar dynamics (sparky/full.h). */
NOINLINE static uint32_t fcw_body_params_check(const sparky_body_params *b) {
  return sparky_body_params_check(b);
}
NOINLINE static uint32_t fcw_full_model_init(sparky_full_model *m, const sparky_params *p,
                                             const sparky_body_params *b) {
  return sparky_full_model_init(m, p, b);
}
NOINLINE static uint32_t fcw_full_evaluate(const sparky_full_model *m, const sparky_full_state *x,
                                           const sparky_full_mode *mo, const sparky_full_input *u,
                                           sparky_full_result *r) {
  return sparky_full_evaluate(m, x, mo, u, r);
}
NOINLINE static uint32_t fcw_full_impulse(const sparky_full_model *m, const sparky_full_state *x,
                                          const sparky_full_mode *mo, const sparky_full_input *u,
                                          sparky_full_state *after, sparky_full_result *r) {
  return sparky_full_impulse(m, x, mo, u, after, r);
}
NOINLINE static sparky_real fcw_full_energy(const sparky_full_model *m,
                                            const sparky_full_state *x) {
  return sparky_full_energy(m, x);
}

NOINLINE static void fcw_ctrl_reset(sparky_ctrl_state *s, const sparky_ctrl_meas *z) {
  sparky_ctrl_reset(s, z);
}
NOINLINE static uint32_t fcw_ctrl_set_phase(sparky_ctrl_state *s, uint32_t phase) {
  return sparky_ctrl_set_phase(s, phase);
}
NOINLINE static uint32_t fcw_ctrl_step(const sparky_ctrl_config *c, sparky_ctrl_state *s,
                                       const sparky_ctrl_meas *z, const sparky_ctrl_setpoint *sp,
                                       sparky_ctrl_output *out) {
  return sparky_ctrl_step(c, s, z, sp, out);
}

NOINLINE static void fcw_ctrl_push_reset(const sparky_ctrl_config *c, sparky_ctrl_state *cs,
                                         sparky_ctrl_push_state *ps, const sparky_ctrl_meas *z) {
  sparky_ctrl_push_reset(c, cs, ps, z);
}
NOINLINE static uint32_t fcw_ctrl_push_step(const sparky_ctrl_push_plan *pl, const sparky_params *p,
                                            sparky_ctrl_config *c, sparky_ctrl_state *cs,
                                            sparky_ctrl_push_state *ps, const sparky_ctrl_meas *z,
                                            sparky_ctrl_setpoint *sp, sparky_ctrl_output *out) {
  return sparky_ctrl_push_step(pl, p, c, cs, ps, z, sp, out);
}

/* A control that is NOT fixed-cost (a data-dependent loop): run.sh requires
 * its count to vary, which shows the measurement can see variation. */
NOINLINE static uint32_t fcw_control_loop(uint32_t n) {
  volatile uint32_t acc = 0u;
  for (uint32_t k = 0; k < (n & 7u); ++k) {
    acc = acc + k;
  }
  return acc;
}

/* ---- inputs ---- */
static uint64_t rng_state = 0x5eedf1c0c0a51ull;
static uint64_t next_u64(void) {
  uint64_t z = (rng_state += 0x9e3779b97f4a7c15ull);
  z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ull;
  z = (z ^ (z >> 27)) * 0x94d049bb133111ebull;
  return z ^ (z >> 31);
}
static double uni(double lo, double hi) {
  return lo + (hi - lo) * (double)(next_u64() >> 11) * 0x1.0p-53;
}
static sparky_real R(double x) { return (sparky_real)x; }

static void default_params(sparky_params *p) {
  const sparky_params d = {R(1.5), R(20.0), R(15.0), R(0.1), R(0.35), R(0.6),  R(0.4), R(9.81),
                           R(0.4), R(0.4),  R(0.1),  R(0.9), R(0.5),  R(30.0), R(-1.0)};
  *p = d;
}

static void random_params(sparky_params *p) {
  p->m1_kg = R(uni(0.2, 5.0));
  p->m2_kg = R(uni(5.0, 80.0));
  p->M_kg = R(uni(1.0, 150.0));
  p->r1_m = R(uni(0.03, 0.3));
  p->r2_m = R(uni(0.1, 1.0));
  p->l2_m = R(uni(0.2, 1.5));
  p->mu3 = R(uni(0.0, 1.2));
  p->g_mps2 = R(uni(1.6, 25.0));
  p->e_x_m = R(uni(0.1, 1.0));
  p->e_y_m = R(uni(0.1, 1.0));
  p->l_L_m = R(uni(-0.5, 0.5) * (double)p->e_y_m);
  p->mu_w = R(uni(0.2, 1.5));
  p->mu_L = R(uni(0.0, 1.5));
  p->T_max_Nm = R(uni(1.0, 200.0));
  p->eq6_inertia = R(next_u64() & 1u ? 1.0 : -1.0);
}

static const double bad_values[] = {NAN,  INFINITY, -INFINITY, 0.0,  -0.0, -1.0, 2e6,
                                    -2e6, 1e-4,     1e-30,     1e30, 0.5,  3.0};
#define N_BAD (sizeof bad_values / sizeof bad_values[0])

static void make_cases(void) {
  for (int i = 0; i < N_CASES; ++i) {
    fc_case *c = &cases[i];
    random_params(&c->p);
    c->in.theta_rad = R(uni(0.05, 3.09));
    c->in.phi_rad = R(uni(-1.2, 1.2));
    c->in.torque_Nm = R(uni(-1.5, 1.5) * (double)c->p.T_max_Nm);
    c->dir = (int)(next_u64() % 3u) - 1;
    c->mode = (int)(next_u64() % 3u);
    c->a_target = R(uni(-5.0, 5.0));
    c->x = R(uni(-4096.0, 4096.0));
    c->mu3 = R(uni(0.0, 1.5));
    c->F_Oy = R(uni(-100.0, 1000.0));
    c->F_Lx = R(uni(-500.0, 500.0));
    int kind = i % 10;
    switch (kind) {
    case 0: /* singular theta */
    {
      const double th[] = {0.0,  -0.0, 3.141592653589793, 1e-4, 9.99e-4,
                           -0.5, 4.0,  6.283185307179586};
      c->in.theta_rad = R(th[(unsigned)i / 10u % 8u]);
      break;
    }
    case 1: /* bad inputs */
    {
      double v = bad_values[(unsigned)i / 10u % N_BAD];
      unsigned which = (unsigned)i / 130u % 4u;
      if (which == 0)
        c->in.theta_rad = R(v);
      if (which == 1)
        c->in.phi_rad = R(v);
      if (which == 2)
        c->in.torque_Nm = R(v * 1e7);
      if (which == 3)
        c->a_target = R(v * 1e7);
      c->x = R(v * 1e4);
      c->mu3 = R(v);
      c->F_Oy = R(v * 1e3);
      break;
    }
    case 2: /* invalid parameter sets: one field bad */
    {
      unsigned f = (unsigned)i / 10u % 15u;
      ((sparky_real *)(void *)&c->p)[f] = R(bad_values[(unsigned)i / 150u % N_BAD]);
      break;
    }
    case 3: /* out-of-range enums */
      c->dir = (int)((unsigned)i / 10u % 2u ? 7 : -9);
      c->mode = (int)((unsigned)i / 20u % 2u ? 3 : -1);
      break;
    case 4: /* ill-posed: high friction moving backward */
      c->p.mu3 = R(uni(2.0, 50.0));
      c->dir = -1;
      break;
    case 5: /* extreme but valid values */
      c->p.M_kg = R(1e6);
      c->p.g_mps2 = R(1e6);
      c->p.mu3 = R(uni(1.0, 1e6));
      c->p.r2_m = R(uni(1.0, 1e6));
      c->p.m2_kg = R(1e6);
      c->p.l2_m = R(1e-3);
      c->in.theta_rad = R(uni(-4096.0, 4096.0));
      c->in.phi_rad = R(uni(-4096.0, 4096.0));
      c->in.torque_Nm = R(uni(-1e6, 1e6));
      break;
    case 6: /* the default robot at rest */
      default_params(&c->p);
      c->dir = 0;
      break;
    default: /* random valid */ break;
    }
  }
}

int main(void) {
  make_cases();
  sparky_params push_p;
  default_params(&push_p);
  sparky_ctrl_push_plan push_plan;
  (void)sparky_ctrl_push_plan_init(&push_plan, &push_p, R(1.2309594173407745));
  long calls = 0;
  for (int i = 0; i < N_CASES; ++i) {
    fc_case *c = &cases[i];
    sparky_real s, co, T;
    sparky_linear lin;
    sparky_state st;
    sparky_residual_report rep;
    sparky_torque_interval rg;
    sparky_envelope_result env;
    sparky_strategy_comparison cmp;
    fcw_sincos(c->x, &s, &co);
    sink_r = s + co;
    sink_r = fcw_sine(c->x);
    sink_r = fcw_cos(c->x);
    sink_u = fcw_params_check(&c->p);
    sink_u = fcw_linearize(&c->p, &c->in, c->dir, c->mode, &lin);
    sink_u = fcw_forward(&c->p, &c->in, c->dir, c->mode, &st);
    sink_u = fcw_inverse(&c->p, &c->in, c->dir, c->a_target, &T);
    sink_r = T;
    /* the residuals of the forward state, and of a state with garbage in it */
    if (i % 2 == 1) {
      st.a_mps2 = R(c->x);
      st.F_Oy_N = c->F_Oy;
      st.x_p_m = c->mu3;
    }
    fcw_residuals(&c->p, &c->in, c->dir, &st, &rep);
    sink_r = rep.eq[0];
    sink_u = fcw_torque_range(&c->p, &c->in, c->dir, c->mode, &rg);
    sink_u = fcw_envelope(&c->p, &c->in, c->dir, c->mode, &env);
    sink_u = fcw_push_pull(&c->p, &c->in, &cmp);
    sink_r = fcw_corner_tip_lift(c->mu3, c->F_Oy, c->F_Lx, c->dir);
    /* The model of this case's parameters (invalid ones: the harmless set,
     * flagged), and everything on its linearisation with the case's torque
     * and target (NaN, inf and huge ones among them). */
    sparky_model m;
    sink_u = fcw_model_init(&m, &c->p);
    sink_u = fcw_model_forward(&m, &c->in, c->dir, c->mode, &st);
    sink_u = fcw_model_linearize(&m, &c->in, c->dir, c->mode, &lin);
    sink_u = fcw_linear_evaluate(&lin, c->in.torque_Nm, &st);
    sink_u = fcw_linear_torque_range(&lin, &rg);
    sink_u = fcw_linear_inverse(&lin, c->a_target, &T);
    sink_r = T;
    sink_u = fcw_linear_envelope(&lin, &env);
    /* The full model on this case's parameters with default bodies (bad
     * ones in the invalid cases), a state built from the case's values
     * (NaN, inf and huge ones among them) and every mode, valid or not. */
    sparky_body_params bp;
    sparky_body_params_default(&c->p, &bp);
    if (i % 10 == 2)
      ((sparky_real *)(void *)&bp)[(unsigned)i / 10u % 3u] =
          R(bad_values[(unsigned)i / 30u % N_BAD]);
    sparky_full_model fm;
    sparky_full_state fx, fafter;
    sparky_full_result fr;
    sink_u = fcw_body_params_check(&bp);
    sink_u = fcw_full_model_init(&fm, &c->p, &bp);
    fx.x_m = c->x;
    fx.phi_rad = c->in.phi_rad;
    fx.xb_m = c->F_Lx;
    fx.yb_m = c->mu3;
    fx.beta_rad = R(uni(-0.3, 0.3));
    fx.psi_rad = c->x;
    fx.v_mps = c->a_target;
    fx.phi_dot_radps = R(uni(-2.0, 2.0));
    fx.vbx_mps = c->a_target;
    fx.vby_mps = R(uni(-1.0, 1.0));
    fx.beta_dot_radps = R(uni(-2.0, 2.0));
    fx.psi_dot_radps = R(uni(-50.0, 50.0));
    const sparky_full_input fu = {c->in.torque_Nm, c->in.theta_rad - c->in.phi_rad};
    const sparky_full_mode fmo = {(int32_t)(next_u64() % 4u) - 1, (int32_t)(next_u64() % 5u) - 1,
                                  (int32_t)(next_u64() % 4u) - 1, (int32_t)(next_u64() % 4u) - 2};
    sink_u = fcw_full_evaluate(&fm, &fx, &fmo, &fu, &fr);
    sink_u = fcw_full_impulse(&fm, &fx, &fmo, &fu, &fafter, &fr);
    sink_r = fcw_full_energy(&fm, &fx);
    /* The controller on this model, with gains and measurements from the
     * case's values (bad ones among them), every phase (valid or not), in
     * and out of contact, the range of this case's linearisation. */
    const sparky_real K[4] = {c->F_Lx, c->a_target, c->in.torque_Nm, c->mu3};
    sparky_ctrl_config cc;
    sink_u = sparky_ctrl_config_init(&cc, &fm, K, R(uni(-10.0, 2000.0)));
    const sparky_ctrl_meas cz = {c->x, c->a_target, c->in.phi_rad, fx.phi_dot_radps};
    sparky_ctrl_state cs;
    fcw_ctrl_reset(&cs, &cz);
    sink_u = fcw_ctrl_set_phase(&cs, (uint32_t)(next_u64() % 8u));
    cs.phase = (uint32_t)(next_u64() % 8u);
    cs.above = (uint32_t)(next_u64() % 12u);
    cs.contact = (uint32_t)(next_u64() % 2u);
    sparky_ctrl_setpoint csp;
    csp.v_mps = c->a_target;
    csp.v_plan_mps = c->F_Lx;
    csp.T_ff_Nm = c->in.torque_Nm;
    csp.range = rg;
    sparky_ctrl_output cout;
    sink_u = fcw_ctrl_step(&cc, &cs, &cz, &csp, &cout);
    /* The push supervisor on this case's belief (bad ones among them) and
     * the plan of the default box, sometimes invalid, in every phase and
     * stage of its plan, with and without contact and the load estimate. */
    sparky_ctrl_push_plan ppl = push_plan;
    if (i % 13 == 5)
      ppl.gov_min = R(bad_values[(unsigned)i / 13u % N_BAD]);
    sparky_ctrl_push_state pps;
    fcw_ctrl_push_reset(&cc, &cs, &pps, &cz);
    cs.phase = (uint32_t)(next_u64() % 8u);
    cs.contact = (uint32_t)(next_u64() % 2u);
    pps.t_plan_s = R(uni(-0.5, 1.0));
    pps.t_push_s = R(uni(0.0, 1.0));
    pps.tau_s = R(uni(-1.0, 5.0));
    pps.rate = R(uni(0.0, 1.0));
    pps.est_on = (uint32_t)(next_u64() % 2u);
    pps.rho = R(uni(0.5, 1.5));
    pps.samples = (uint32_t)next_u64();
    pps.phi_plan_rad = R(uni(0.0, 0.4));
    sink_u = fcw_ctrl_push_step(&ppl, &c->p, &cc, &cs, &pps, &cz, &csp, &cout);
    sink_u = fcw_control_loop((uint32_t)i);
    calls++;
  }
  static const char *const names[] = {
      "sincos",          "params_check",      "linearize",           "forward",
      "inverse",         "residuals",         "torque_range",        "envelope",
      "push_pull",       "corner_tip_lift",   "model_init",          "model_forward",
      "model_linearize", "linear_evaluate",   "linear_torque_range", "linear_inverse",
      "linear_envelope", "body_params_check", "full_model_init",     "full_evaluate",
      "full_impulse",    "full_energy",       "control_loop",        "ctrl_step",
      "ctrl_reset",      "ctrl_set_phase",    "ctrl_push_reset",     "ctrl_push_step"};
  for (size_t k = 0; k < sizeof names / sizeof names[0]; ++k) {
    printf("calls fcw_%s %ld\n", names[k], calls);
  }
  printf("calls fcw_sine %ld\ncalls fcw_cos %ld\n", calls, calls);
  return 0;
}
