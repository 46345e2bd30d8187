/* sim_closed.c - the balance controller against the full model in closed
 * loop (sim_closed.h, docs/model.md section 11). */
#include "sim_closed.h"

#include <math.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

#include "fmt_shortest.h"
#include "gains_core.h"
#include "gnuplot.h"
#include "ode.h"
#include "output.h"
#include "paramfile.h"
#include "parse.h"
#include "sparky/ctrl.h"

/* Most rows kept (as the other simulations). */
#define SIM_CLOSED_MAX_ROWS 10000000u

void sim_closed_usage(FILE *f) {
  fputs("  --controller FILE    with --model full: the balance controller (a gains file of\n"
        "                       `sparky-dyn gains`) at its rate against the full model, the\n"
        "                       robot alone (hand separated); --phi is the initial pitch\n"
        "  --ctrl-delay N       its torque applied N samples late (0 .. 64, default 0)\n"
        "  --imu-noise RMS      Gaussian noise on the measured pitch rate (rad/s, default 0)\n"
        "  --seed N             the noise's seed (default 1)\n"
        "  --ctrl-velocity V    drive at V (m/s) from t = 0, then balance (default: balance)\n"
        "  --ctrl-stop-at T     when to stop driving (s; with --ctrl-velocity)\n",
        f);
}

int sim_closed_option(int code, const char *arg, sim_closed_opts *o) {
  double v = 0.0;
  long n = 0;
  if (code != SIM_CLOSED_O_CONTROLLER)
    o->any = 1;
  switch (code) {
  case SIM_CLOSED_O_CONTROLLER: o->controller = arg; return CLI_OK;
  case SIM_CLOSED_O_DELAY:
    if (cli_parse_whole(arg, 0, SIM_CLOSED_MAX_DELAY, &n) != 0) {
      cli_error("simulate: --ctrl-delay: '%s' is not a whole number of samples in 0 .. %d", arg,
                SIM_CLOSED_MAX_DELAY);
      return CLI_USAGE;
    }
    o->delay = n;
    return CLI_OK;
  case SIM_CLOSED_O_NOISE:
    if (cli_number_option("simulate", "imu-noise", arg, &v) != CLI_OK)
      return CLI_USAGE;
    if (!(v >= 0.0 && v <= 100.0)) {
      cli_error("simulate: --imu-noise: '%s' is outside 0 .. 100 rad/s", arg);
      return CLI_USAGE;
    }
    o->noise_radps = v;
    return CLI_OK;
  case SIM_CLOSED_O_SEED:
    if (cli_parse_whole(arg, 0, 2147483647L, &n) != 0) {
      cli_error("simulate: --seed: '%s' is not a whole number in 0 .. 2147483647", arg);
      return CLI_USAGE;
    }
    o->seed = n;
    return CLI_OK;
  case SIM_CLOSED_O_VELOCITY:
    o->velocity_given = 1;
    if (cli_number_option("simulate", "ctrl-velocity", arg, &o->velocity_mps) != CLI_OK)
      return CLI_USAGE;
    if (!(fabs(o->velocity_mps) <= 10.0)) {
      cli_error("simulate: --ctrl-velocity: '%s' is outside -10 .. 10 m/s", arg);
      return CLI_USAGE;
    }
    return CLI_OK;
  default: /* SIM_CLOSED_O_STOP_AT */
    o->stop_given = 1;
    if (cli_number_option("simulate", "ctrl-stop-at", arg, &o->stop_at_s) != CLI_OK)
      return CLI_USAGE;
    if (!(o->stop_at_s >= 0.0)) {
      cli_error("simulate: --ctrl-stop-at: '%s' must be at least 0 s", arg);
      return CLI_USAGE;
    }
    return CLI_OK;
  }
}

typedef struct crow {
  double t, x, v, phi, phi_dot, torque, command;
  uint32_t phase, limit_bits;
} crow;

typedef struct closed_run {
  const cli_common *c;
  const sim_config *cfg;
  const sim_closed_opts *o;
  sparky_full_model m;
  double torque_Nm; /* held over the sample */
  crow *rows;
  size_t n, cap;
  uint64_t rng;
  double max_abs_phi, max_abs_dx, x_start;
  long clamped;
} closed_run;

/* The robot alone, hand separated, wheels rolling: the rates of
 * y = (x, v, phi, phi'), and the flags of the evaluation in *flags. */
static uint32_t robot(const closed_run *r, const double *y, double T, double *dy,
                      sparky_full_result *f) {
  const sparky_params *p = &r->m.base.p;
  sparky_full_state s;
  memset(&s, 0, sizeof s);
  s.x_m = y[0];
  s.v_mps = y[1];
  s.phi_rad = y[2];
  s.phi_dot_radps = y[3];
  s.psi_rad = y[0] / p->r1_m;
  s.psi_dot_radps = y[1] / p->r1_m;
  s.xb_m = y[0] + p->l2_m + p->e_x_m + 10.0; /* out of reach */
  s.yb_m = p->e_y_m / 2;
  const sparky_full_mode mode = {0, SPARKY_HAND_SEPARATED, SPARKY_SUPPORT_FLAT, 0};
  const sparky_full_input in = {T, 0.0};
  const uint32_t flags = sparky_full_evaluate(&r->m, &s, &mode, &in, f);
  dy[0] = y[1];
  dy[1] = f->x_dd_mps2;
  dy[2] = y[3];
  dy[3] = f->phi_dd_radps2;
  return flags;
}

static int rhs(double t, const double *y, double *ydot, void *user) {
  (void)t;
  const closed_run *r = user;
  sparky_full_result f;
  const uint32_t flags = robot(r, y, r->torque_Nm, ydot, &f);
  return (flags & SPARKY_FLAGS_INVALID) != 0u ? -1 : 0;
}

/* A standard normal deviate (xorshift64*, Box-Muller). */
static double uniform01(uint64_t *s) {
  *s ^= *s >> 12;
  *s ^= *s << 25;
  *s ^= *s >> 27;
  return ((double)((*s * 2685821657736338717ull) >> 11) + 0.5) / 9007199254740992.0;
}
static double gauss(uint64_t *s) {
  const double u = uniform01(s), v = uniform01(s);
  return sqrt(-2.0 * log(u)) * cos(6.283185307179586 * v);
}

static int add_row(closed_run *r, const crow *w) {
  if (r->n == r->cap) {
    const size_t ncap = r->cap == 0 ? 1024 : 2 * r->cap;
    crow *q = ncap <= SIM_CLOSED_MAX_ROWS ? realloc(r->rows, ncap * sizeof *q) : NULL;
    if (q == NULL)
      return -1;
    r->rows = q;
    r->cap = ncap;
  }
  r->rows[r->n++] = *w;
  return 0;
}

/* The mode's conditions at y under the torque held: "" when they hold,
 * else what failed. */
static const char *mode_broken(const closed_run *r, const double *y) {
  double dy[4];
  sparky_full_result f;
  const uint32_t flags = robot(r, y, r->torque_Nm, dy, &f);
  if ((flags & SPARKY_FLAGS_INVALID) != 0u)
    return "the full model cannot be evaluated";
  if (f.margins.wheel_load_N < 0.0)
    return "the wheels would leave the floor";
  if (f.margins.wheel_slip_N < 0.0)
    return "the wheels would slip";
  if (fabs(y[2]) > SIM_CLOSED_FALL_RAD)
    return "the robot fell (pitch beyond 1 rad)";
  return "";
}

/* The controller's phase at t. */
static uint32_t phase_at(const sim_closed_opts *o, double t) {
  if (!o->velocity_given)
    return SPARKY_CTRL_BALANCE;
  return o->stop_given && t >= o->stop_at_s ? SPARKY_CTRL_BALANCE : SPARKY_CTRL_DRIVE;
}

/* The loop: the controller every sample, CVODE between.  0, or -1 with
 * the reason in err (the rows up to there kept). */
static int loop(closed_run *r, const sparky_ctrl_config *cc, const gains_file *g, char *err,
                size_t errlen) {
  const sim_config *cfg = r->cfg;
  const double dt = 1.0 / g->rate_Hz;
  double y[4] = {cfg->x0_m, cfg->v0_mps, r->c->phi_given ? (double)r->c->in.phi_rad : 0.0, 0.0};
  r->x_start = y[0];
  const ode_problem pb = {4, 0, rhs, NULL, r};
  ode *od = ode_create(&pb, 0.0, y, cfg->rtol, cfg->atol, err, errlen);
  if (od == NULL)
    return -1;
  sparky_ctrl_state st;
  const sparky_ctrl_meas z0 = {y[0], y[1], y[2], y[3]};
  sparky_ctrl_reset(&st, &z0);
  double pending[SIM_CLOSED_MAX_DELAY + 1] = {0.0};
  const long nsteps = (long)ceil(cfg->duration_s * g->rate_Hz - 1e-9);
  const long every = lround(fmax(1.0, cfg->dt_out_s * g->rate_Hz));
  int rc = 0;
  for (long k = 0; k <= nsteps && rc == 0; ++k) {
    const double t = (double)k * dt;
    (void)sparky_ctrl_set_phase(&st, phase_at(r->o, t));
    sparky_ctrl_meas z = {y[0], y[1], y[2], y[3] + r->o->noise_radps * gauss(&r->rng)};
    sparky_ctrl_setpoint sp;
    memset(&sp, 0, sizeof sp);
    sp.v_mps = r->o->velocity_mps;
    sparky_ctrl_output out;
    (void)sparky_ctrl_step(cc, &st, &z, &sp, &out);
    memmove(pending + 1, pending, (size_t)r->o->delay * sizeof pending[0]);
    pending[0] = out.torque_Nm;
    r->torque_Nm = pending[r->o->delay];
    r->clamped += (out.flags & SPARKY_CTRL_FLAG_CLAMPED) != 0u;
    r->max_abs_phi = fmax(r->max_abs_phi, fabs(y[2]));
    r->max_abs_dx = fmax(r->max_abs_dx, fabs(y[0] - r->x_start));
    const crow w = {t,        y[0],          y[1], y[2], y[3], r->torque_Nm, out.command_Nm,
                    st.phase, out.limit_bits};
    if ((k % every == 0 || k == nsteps) && add_row(r, &w) != 0) {
      snprintf(err, errlen, "too many rows; use a larger --dt-out");
      rc = -1;
    }
    const char *why = mode_broken(r, y);
    if (rc == 0 && why[0] != '\0') {
      snprintf(err, errlen, "t = %.6g s: %s; the closed loop ends there", t, why);
      rc = -1;
      if (k % every != 0 && k != nsteps)
        (void)add_row(r, &w); /* the last state: a full table keeps the rows before */
    }
    if (rc == 0 && k < nsteps) {
      double tr = 0.0;
      int roots[ODE_MAX_ROOTS];
      if (ode_reinit(od, t, y) != 0 || ode_set_stop(od, t + dt) != 0 ||
          ode_advance(od, t + dt, &tr, y, roots) < 0) {
        snprintf(err, errlen, "t = %.6g s: %s", t, ode_message(od));
        rc = -1;
      }
    }
  }
  ode_free(od);
  return rc;
}

static int write_rows(FILE *f, cli_format fmt, void *ctx) {
  const closed_run *r = ctx;
  static const out_col cols[] = {
      {"t", "s", 0},         {"x", "m", 0},           {"v", "m/s", 0},
      {"phi", "rad", 0},     {"phi_dot", "rad/s", 0}, {"torque", "N*m", 0},
      {"command", "N*m", 0}, {"phase", "", 1},        {"limit_bits", "", 0}};
  static const char *const phase_names[SPARKY_CTRL_PHASES] = {"balance", "drive",   "approach",
                                                              "push",    "release", "back_away"};
  const size_t nc = sizeof cols / sizeof cols[0];
  out_writer w;
  out_begin(&w, f, fmt, cols, nc, 0);
  for (size_t i = 0; i < r->n; ++i) {
    const crow *q = &r->rows[i];
    const out_cell cells[] = {{q->t, NULL},
                              {q->x, NULL},
                              {q->v, NULL},
                              {q->phi, NULL},
                              {q->phi_dot, NULL},
                              {q->torque, NULL},
                              {q->command, NULL},
                              {0.0, phase_names[q->phase % SPARKY_CTRL_PHASES]},
                              {(double)q->limit_bits, NULL}};
    if (out_row(&w, cells) != 0) {
      cli_error("simulate: internal error: a non-finite number in the closed loop's rows");
      return -1;
    }
  }
  return out_end(&w) != 0 ? CLI_DATA_WRITE_ERROR : 0;
}

/* The full model of the parameters: body keys of the file and --set over
 * the defaults, then --wheel-inertia --torso-inertia. */
static int init_model(closed_run *r, const sim_full_opts *full, char *err, size_t errlen) {
  const cli_common *c = r->c;
  sparky_body_params b;
  sparky_body_params_default(&c->params, &b);
  cli_body_set given;
  if (cli_params_load_body(c->params_used, &given, err, errlen) != 0)
    return -1;
  for (size_t i = 0; i < c->nsets; ++i)
    if (cli_params_set_body(&given, c->sets[i], err, errlen) < 0)
      return -1;
  if (given.given[0])
    b.J_w_kgm2 = given.value[0];
  if (given.given[1])
    b.I2_kgm2 = given.value[1];
  if (full->jw_given)
    b.J_w_kgm2 = full->J_w_kgm2;
  if (full->i2_given)
    b.I2_kgm2 = full->I2_kgm2;
  if (sparky_full_model_init(&r->m, &c->params, &b) != 0u) {
    snprintf(err, errlen, "invalid body parameters (J_w, I2 >= 0 and at most 1e6 kg m^2)");
    return -1;
  }
  return 0;
}

static void report(const closed_run *r, const gains_file *g) {
  const crow *e = &r->rows[r->n - 1];
  fprintf(stderr,
          CLI_PROG ": simulate: closed loop at %.6g Hz (delay %ld samples, IMU noise %.3g rad/s): "
                   "largest |phi| %.4g rad, largest |x - x0| %.4g m; at t = %.6g s x = %.6g m, v = "
                   "%.4g m/s, phi = %.4g rad; %ld clamped samples\n",
          g->rate_Hz, r->o->delay, r->o->noise_radps, r->max_abs_phi, r->max_abs_dx, e->t, e->x,
          e->v, e->phi, r->clamped);
}

int sim_closed_command(const cli_common *c, const sim_config *cfg, const sim_full_opts *full,
                       const sim_closed_opts *o) {
  if (full->compare || full->e_given || cfg->source != SIM_CONST || c->torque_given ||
      c->theta_given || (o->stop_given && !o->velocity_given)) {
    cli_error("simulate: --controller runs the robot alone: not with --compare, --restitution, "
              "--theta, --torque, a profile or --track-velocity; --ctrl-stop-at needs "
              "--ctrl-velocity");
    return CLI_USAGE;
  }
  if (c->plot != NULL || c->gnuplot != NULL) {
    cli_error("simulate: --controller writes its rows only: --plot and --gnuplot are not drawn "
              "for the closed loop (plot the CSV)");
    return CLI_USAGE;
  }
  for (int i = 0; i < SFI_COUNT; ++i) {
    if (full->init.given[i]) {
      cli_error("simulate: --controller starts balanced at rest from --x0 --v0 --phi: not with "
                "--%s",
                sim_full_init_names[i]);
      return CLI_USAGE;
    }
  }
  gains_file g;
  char err[8192];
  if (gains_read_file(o->controller, &g, err, sizeof err) != 0) {
    cli_error("simulate: --controller: %s", err);
    return CLI_USAGE;
  }
  closed_run r;
  memset(&r, 0, sizeof r);
  r.c = c;
  r.cfg = cfg;
  r.o = o;
  r.rng = 0x9e3779b97f4a7c15ull ^ (uint64_t)(o->seed + 1);
  if (init_model(&r, full, err, sizeof err) != 0) {
    cli_error("simulate: %s", err);
    return CLI_USAGE;
  }
  sparky_ctrl_config cc;
  const sparky_real K[4] = {g.K[0], g.K[1], g.K[2], g.K[3]};
  if (sparky_ctrl_config_init(&cc, &r.m, K, g.rate_Hz) != 0u) {
    cli_error("simulate: --controller %s: gains or rate out of range", o->controller);
    return CLI_USAGE;
  }
  const int lrc = loop(&r, &cc, &g, err, sizeof err);
  if (lrc != 0)
    cli_error("simulate: %s", err);
  if (r.n > 0 && !c->quiet)
    report(&r, &g);
  int rc = r.n > 0 ? cli_emit(c, write_rows, &r, NULL, NULL) : CLI_OK;
  free(r.rows);
  return lrc != 0 ? CLI_RUNTIME : rc;
}
