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
#include "sim_closed_plot.h"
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
        "  --ctrl-stop-at T     when to stop driving (s; with --ctrl-velocity)\n"
        "  --ctrl-scenario push the push scenario against the full model with the box: 0.3 m\n"
        "                       behind it at rest, approach, push 1 m (peak 0.5 m/s), release,\n"
        "                       back away 0.2 m, balance; the full model's rows, figures on\n"
        "                       stderr (run --duration 17 or more for 5 s of balance); a\n"
        "                       push that cannot follow its plan is said, exit 1\n"
        "  --ctrl-box-mass M    with push: the box mass the controller assumes before its\n"
        "                       load estimate corrects it (kg; default the plant's M)\n"
        "  --ctrl-mu3 MU        with push: the box-floor friction it assumes (default mu3)\n"
        "  --ctrl-precision P   the controller's library: double (libsparky, the default) or\n"
        "                       float (libsparky_f32, as the microcontroller runs it)\n",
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
  case SIM_CLOSED_O_PRECISION:
    if (strcmp(arg, "double") != 0 && strcmp(arg, "float") != 0) {
      cli_error("simulate: --ctrl-precision: '%s' is not a precision (double, float)", arg);
      return CLI_USAGE;
    }
    o->precision = strcmp(arg, "float") == 0 ? CTRL_PRECISION_FLOAT : CTRL_PRECISION_DOUBLE;
    return CLI_OK;
  case SIM_CLOSED_O_SCENARIO:
    if (strcmp(arg, "push") != 0) {
      cli_error("simulate: --ctrl-scenario: '%s' is not a scenario (push)", arg);
      return CLI_USAGE;
    }
    o->push = 1;
    return CLI_OK;
  case SIM_CLOSED_O_CTRL_MASS:
  case SIM_CLOSED_O_CTRL_MU3: {
    const int mass = code == SIM_CLOSED_O_CTRL_MASS;
    if (cli_number_option("simulate", mass ? "ctrl-box-mass" : "ctrl-mu3", arg, &v) != CLI_OK)
      return CLI_USAGE;
    if (!(mass ? v > 0.0 && v <= 1e4 : v >= 0.0 && v <= 10.0)) {
      cli_error("simulate: --%s: '%s' is outside %s", mass ? "ctrl-box-mass" : "ctrl-mu3", arg,
                mass ? "(0, 1e4] kg" : "0 .. 10");
      return CLI_USAGE;
    }
    *(mass ? &o->mass_given : &o->mu3_given) = 1;
    *(mass ? &o->ctrl_mass_kg : &o->ctrl_mu3) = v;
    return CLI_OK;
  }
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
  double v_ref, v_set, lo, hi; /* the reference, the set point, the clamp's interval */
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

/* Room for one more of the n elements of size each in *buf (its
 * capacity *cap, from first, doubled, at most SIM_CLOSED_MAX_ROWS): 0, or
 * -1 out of memory. */
static int room_for_one(void **buf, size_t *cap, size_t n, size_t size, size_t first) {
  if (n < *cap)
    return 0;
  const size_t ncap = *cap == 0 ? first : 2 * *cap;
  void *q = ncap <= SIM_CLOSED_MAX_ROWS ? realloc(*buf, ncap * size) : NULL;
  if (q == NULL)
    return -1;
  *buf = q;
  *cap = ncap;
  return 0;
}

static int add_row(closed_run *r, const crow *w) {
  void *buf = r->rows;
  const int rc = room_for_one(&buf, &r->cap, r->n, sizeof *r->rows, 1024);
  r->rows = buf;
  if (rc != 0)
    return -1;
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
  ctrl_prec_reset(r->o->precision, &st, &z0);
  double pending[SIM_CLOSED_MAX_DELAY + 1] = {0.0};
  const long nsteps = (long)ceil(cfg->duration_s * g->rate_Hz - 1e-9);
  const long every = lround(fmax(1.0, cfg->dt_out_s * g->rate_Hz));
  int rc = 0;
  for (long k = 0; k <= nsteps && rc == 0; ++k) {
    const double t = (double)k * dt;
    (void)ctrl_prec_set_phase(r->o->precision, &st, phase_at(r->o, t));
    sparky_ctrl_meas z = {y[0], y[1], y[2], y[3] + r->o->noise_radps * gauss(&r->rng)};
    sparky_ctrl_setpoint sp;
    memset(&sp, 0, sizeof sp);
    sp.v_mps = r->o->velocity_mps;
    sparky_ctrl_output out;
    (void)ctrl_prec_step(r->o->precision, cc, &st, &z, &sp, &out);
    memmove(pending + 1, pending, (size_t)r->o->delay * sizeof pending[0]);
    pending[0] = out.torque_Nm;
    r->torque_Nm = pending[r->o->delay];
    r->clamped += (out.flags & SPARKY_CTRL_FLAG_CLAMPED) != 0u;
    r->max_abs_phi = fmax(r->max_abs_phi, fabs(y[2]));
    r->max_abs_dx = fmax(r->max_abs_dx, fabs(y[0] - r->x_start));
    const double v_set = st.phase == SPARKY_CTRL_BALANCE ? 0.0 : sp.v_mps;
    const crow w = {
        t,        y[0],           y[1],         y[2],  y[3],      r->torque_Nm, out.command_Nm,
        st.phase, out.limit_bits, st.v_ref_mps, v_set, out.lo_Nm, out.hi_Nm};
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

/* The rows' columns (write_rows) and the phase column's values. */
static const out_col closed_cols[] = {
    {"t", "s", 0},           {"x", "m", 0},        {"v", "m/s", 0},       {"phi", "rad", 0},
    {"phi_dot", "rad/s", 0}, {"torque", "N*m", 0}, {"command", "N*m", 0}, {"phase", "", 1},
    {"limit_bits", "", 0},   {"v_ref", "m/s", 0},  {"v_set", "m/s", 0},   {"torque_lo", "N*m", 0},
    {"torque_hi", "N*m", 0}};
static const char *const phase_names[SPARKY_CTRL_PHASES] = {"balance", "drive",   "approach",
                                                            "push",    "release", "back_away"};

static int write_rows(FILE *f, cli_format fmt, void *ctx) {
  const closed_run *r = ctx;
  const out_col *cols = closed_cols;
  const size_t nc = sizeof closed_cols / sizeof closed_cols[0];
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
                              {(double)q->limit_bits, NULL},
                              {q->v_ref, NULL},
                              {q->v_set, NULL},
                              {q->lo, NULL},
                              {q->hi, NULL}};
    if (out_row(&w, cells) != 0) {
      cli_error("simulate: internal error: a non-finite number in the closed loop's rows");
      return -1;
    }
  }
  return out_end(&w) != 0 ? CLI_DATA_WRITE_ERROR : 0;
}

/* Column of name as gnuplot counts (from 1). */
static int closed_col(const char *name) {
  for (size_t i = 0; i < sizeof closed_cols / sizeof closed_cols[0]; ++i)
    if (strcmp(closed_cols[i].name, name) == 0)
      return (int)i + 1;
  return 0;
}

/* An event of the plot (the count of all, the first CLOSED_PLOT_MAX_EVENTS kept). */
static void plot_event(closed_plot *p, double t, const char *label) {
  if (p->nevents < CLOSED_PLOT_MAX_EVENTS)
    p->events[p->nevents++] = (closed_plot_event){t, label};
  p->events_total++;
}

/* The phase at t of the rows (or samples) in time order, t_next the next
 * one's time (t at the last), *prev the one before (-1 at the first): a
 * new span and an event where it changes, the current span extended. */
static void plot_phase_at(closed_plot *p, double t, double t_next, uint32_t phase, int *prev) {
  const int ph = (int)(phase % SPARKY_CTRL_PHASES);
  if (ph != *prev) {
    if (*prev >= 0)
      plot_event(p, t, phase_names[ph]);
    if (p->nspans < CLOSED_PLOT_MAX_SPANS)
      p->spans[p->nspans++] = (closed_plot_span){t, t, ph};
    p->spans_total++;
    *prev = ph;
  }
  if (p->spans_total == p->nspans)
    p->spans[p->nspans - 1].t1_s = t_next;
}

/* The plot's columns, ranges, phase spans and events (phase changes, the
 * run's end when it ended early) from the rows. */
static void plot_setup(const closed_run *r, const char *end_why, closed_plot *p) {
  *p = (closed_plot){.col_t = closed_col("t"),
                     .col_v = closed_col("v"),
                     .col_v_ref = closed_col("v_ref"),
                     .col_v_set = closed_col("v_set"),
                     .col_phi = closed_col("phi"),
                     .col_torque = closed_col("torque"),
                     .col_command = closed_col("command"),
                     .col_lo = closed_col("torque_lo"),
                     .col_hi = closed_col("torque_hi"),
                     .col_phase = closed_col("phase"),
                     .col_limit_bits = closed_col("limit_bits"),
                     .phase_names = phase_names,
                     .nphases = SPARKY_CTRL_PHASES,
                     .fall_rad = SIM_CLOSED_FALL_RAD,
                     .t_lo_s = r->rows[0].t,
                     .t_hi_s = r->rows[r->n - 1].t,
                     .phi_lo = r->rows[0].phi,
                     .phi_hi = r->rows[0].phi};
  int prev = -1;
  for (size_t i = 0; i < r->n; ++i) {
    const crow *q = &r->rows[i];
    p->phi_lo = fmin(p->phi_lo, q->phi);
    p->phi_hi = fmax(p->phi_hi, q->phi);
    plot_phase_at(p, q->t, i + 1 < r->n ? r->rows[i + 1].t : q->t, q->phase, &prev);
  }
  if (end_why != NULL) {
    /* loop()'s "t = T s: WHY; the closed loop ends there": WHY */
    const char *why = strstr(end_why, ": "), *tail = strstr(end_why, "; the closed loop");
    why = why != NULL ? why + 2 : end_why;
    const int len = tail != NULL && tail > why ? (int)(tail - why) : (int)strlen(why);
    snprintf(p->end_label, sizeof p->end_label, "the run ends: %.*s", len, why);
    plot_event(p, p->t_hi_s, p->end_label);
  }
}

static void plot_rows(FILE *f, const char *data, void *ctx) { closed_plot_write(f, data, ctx); }

/* The rows (at least one) and their plot (cli_emit); end_why says why the
 * run ended early (loop()'s message), NULL when it did not. */
static int emit_rows(closed_run *r, const char *end_why) {
  closed_plot *plot = calloc(1, sizeof *plot);
  if (plot == NULL) {
    cli_error("simulate: out of memory");
    return CLI_RUNTIME;
  }
  plot_setup(r, end_why, plot);
  const int rc = cli_emit(r->c, write_rows, r, plot_rows, plot);
  free(plot);
  return rc;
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
          CLI_PROG
          ": simulate: closed loop at %.6g Hz (delay %ld samples, IMU noise %.3g rad/s%s): "
          "largest |phi| %.4g rad, largest |x - x0| %.4g m; at t = %.6g s x = %.6g m, v = "
          "%.4g m/s, phi = %.4g rad; %ld clamped samples\n",
          g->rate_Hz, r->o->delay, r->o->noise_radps,
          r->o->precision == CTRL_PRECISION_FLOAT ? ", the float controller" : "", r->max_abs_phi,
          r->max_abs_dx, e->t, e->x, e->v, e->phi, r->clamped);
}

/* ---- the push scenario (docs/model.md 11.9) ------------------------------------- */

#define PUSH_GAP_M 0.3  /* the box ahead of the hand at the start */
#define PUSH_DIST_M 1.0 /* the box's distance (the plan's, sparky_ctrl_push_plan_init) */
/* After the impact the contact settles (the impact's velocity jump, the
 * estimate's filter): margins are judged from this long after the hand
 * closes (docs/model.md 11.9). */
#define PUSH_TRANSIENT_S 0.05
/* The push followed its plan when the box ends this close to PUSH_DIST_M
 * (otherwise the scenario says so and exits 1). */
#define PUSH_BOX_TOL_M 0.02

/* The controller's record of one sample (its columns in the rows: push_cols). */
typedef struct push_rec {
  uint32_t phase, limit_bits, contact;
  double v_ref, v_set, command, lo, hi, force_est;
} push_rec;

/* The scenario: the supervisor (sparky_ctrl_push_*, the library's, in the
 * precision chosen) and what the simulation records of it. */
typedef struct push_run {
  const sim_closed_opts *o;
  const sim_full_record *rec_cols; /* its record's columns (the plot numbers them) */
  push_rec *rec;                   /* every sample's, in order */
  size_t nrec, caprec;
  double phi_lo, phi_hi; /* the pitch's range at the samples */
  double rate_Hz;        /* the samples' */
  sparky_params p_ctrl;  /* what the controller assumes (--ctrl-box-mass, --ctrl-mu3) */
  sparky_ctrl_config cc;
  sparky_ctrl_state st;
  sparky_ctrl_push_plan plan;
  sparky_ctrl_push_state ps;
  int started;
  double pending[SIM_CLOSED_MAX_DELAY + 1];
  uint64_t rng;
  double t_closed, v_closed, v_prev; /* the hand's first contact, the speed before it */
  int closed;
  double xb0, xb_end, t_end;
  double phi_max_dev, phi_push_dev; /* largest |phi| outside / in push */
  double margin_min;
  const char *margin_name;
  double margin_t;
  long left_mode, clamped, samples;
  uint32_t clamp_bits; /* every constraint that clamped in the push */
} push_run;

/* The margins of the source's constraints that apply in the push (after
 * the contact's transient): the least so far, and samples out of the
 * source's mode. */
static void push_margins(push_run *q, double t, const sparky_full_mode *md,
                         const sparky_full_result *f) {
  if (q->st.phase != SPARKY_CTRL_PUSH || !q->closed || t < q->t_closed + PUSH_TRANSIENT_S)
    return;
  const sparky_full_margins *m = &f->margins;
  const double v[7] = {m->wheel_load_N, m->wheel_slip_N, m->contact_N,  m->cone_N,
                       m->floor_N,      m->tip_front_Nm, m->tip_back_Nm};
  static const uint32_t bit[7] = {
      SPARKY_FULL_M_WHEEL_LOAD, SPARKY_FULL_M_WHEEL_SLIP, SPARKY_FULL_M_CONTACT, SPARKY_FULL_M_CONE,
      SPARKY_FULL_M_FLOOR,      SPARKY_FULL_M_TIP_FRONT,  SPARKY_FULL_M_TIP_BACK};
  static const char *const name[7] = {"wheel_load", "wheel_slip", "contact", "cone",
                                      "floor",      "tip_front",  "tip_back"};
  for (int k = 0; k < 7; ++k) {
    if ((f->applies & bit[k]) != 0u && (q->margin_name == NULL || v[k] < q->margin_min)) {
      q->margin_min = v[k];
      q->margin_name = name[k];
      q->margin_t = t;
    }
  }
  q->left_mode +=
      md->wheel != 0 || md->hand != SPARKY_HAND_STICK || md->support != SPARKY_SUPPORT_FLAT;
}

/* The first sample: the plan for the arm held, the controller at rest
 * where the robot stands, approaching. */
static void push_start(push_run *q, const sparky_full_state *x, const sparky_ctrl_meas *z,
                       double arm_rad) {
  (void)ctrl_prec_push_plan_init(q->o->precision, &q->plan, &q->p_ctrl, (sparky_real)arm_rad);
  ctrl_prec_push_reset(q->o->precision, &q->cc, &q->st, &q->ps, z);
  q->started = 1;
  q->xb0 = x->xb_m;
  q->v_prev = x->v_mps;
}

/* The figures of the sample (push_report). */
static void push_record(push_run *q, double t, const sparky_full_state *x,
                        const sparky_ctrl_output *out) {
  q->clamped += (out->flags & SPARKY_CTRL_FLAG_CLAMPED) != 0u;
  const double dev = fabs(x->phi_rad);
  if (q->st.phase == SPARKY_CTRL_PUSH)
    q->phi_push_dev = fmax(q->phi_push_dev, dev);
  else
    q->phi_max_dev = fmax(q->phi_max_dev, dev);
  q->xb_end = x->xb_m;
  q->t_end = t;
  q->v_prev = x->v_mps;
  q->samples++;
}

/* The set point's velocity the controller aims at in the phase (as
 * sparky_ctrl_step's target before the ramp). */
static double push_v_set(const sparky_ctrl_config *cc, uint32_t phase,
                         const sparky_ctrl_setpoint *sp) {
  const double cs = (double)cc->contact_speed_mps, v = (double)sp->v_mps;
  switch (phase) {
  case SPARKY_CTRL_DRIVE: return v;
  case SPARKY_CTRL_APPROACH: return fmin(fmax(v, -cs), cs);
  case SPARKY_CTRL_PUSH: return (double)sp->v_plan_mps;
  case SPARKY_CTRL_BACK_AWAY: return -fabs(v);
  default: return 0.0;
  }
}

/* The sample's record kept (push_cells, push_plot); -1 out of memory. */
static int push_keep(push_run *q, double phi, const sparky_ctrl_setpoint *sp,
                     const sparky_ctrl_output *out) {
  void *buf = q->rec;
  const int rc = room_for_one(&buf, &q->caprec, q->nrec, sizeof *q->rec, 4096);
  q->rec = buf;
  if (rc != 0)
    return -1;
  q->phi_lo = q->nrec == 0 ? phi : fmin(q->phi_lo, phi);
  q->phi_hi = q->nrec == 0 ? phi : fmax(q->phi_hi, phi);
  q->rec[q->nrec++] = (push_rec){q->st.phase,
                                 out->limit_bits,
                                 out->contact,
                                 (double)q->st.v_ref_mps,
                                 push_v_set(&q->cc, q->st.phase, sp),
                                 (double)out->command_Nm,
                                 (double)out->lo_Nm,
                                 (double)out->hi_Nm,
                                 (double)out->force_est_N};
  return 0;
}

/* The controller's columns after the full model's (sim_full_record). */
static const out_col push_cols[] = {
    {"phase", "", 1},      {"v_ref", "m/s", 0},     {"v_set", "m/s", 0},
    {"command", "N*m", 0}, {"torque_lo", "N*m", 0}, {"torque_hi", "N*m", 0},
    {"limit_bits", "", 0}, {"force_est", "N", 0},   {"contact_detected", "", 0}};
#define PUSH_NCOLS (sizeof push_cols / sizeof push_cols[0])

/* The cells of a row from sample k (blank before the first). */
static void push_cells(void *ctx, long k, out_cell *cells) {
  const push_run *q = ctx;
  if (k < 0 || (size_t)k >= q->nrec) {
    for (size_t i = 0; i < PUSH_NCOLS; ++i)
      cells[i] = (out_cell){0.0, OUT_BLANK};
    return;
  }
  const push_rec *w = &q->rec[k];
  const double num[PUSH_NCOLS - 1] = {
      w->v_ref,     w->v_set,          w->command, w->lo, w->hi, (double)w->limit_bits,
      w->force_est, (double)w->contact};
  cells[0] = (out_cell){0.0, phase_names[w->phase % SPARKY_CTRL_PHASES]};
  for (size_t i = 1; i < PUSH_NCOLS; ++i)
    cells[i] = (out_cell){num[i - 1], NULL};
}

/* The push's plot (sim_closed_plot.h): its phases and events from the
 * samples, its columns the full model's and the controller's. */
static void push_plot(FILE *f, const char *data, void *ctx) {
  const push_run *q = ctx;
  const sim_full_record *s = q->rec_cols;
  closed_plot *p = calloc(1, sizeof *p);
  if (p == NULL || q->nrec == 0) {
    gp_empty_panel(f, p == NULL ? "out of memory" : "no samples", 0.0, 1.0, 0, 0.0, 1.0);
    free(p);
    return;
  }
  const double dt = 1.0 / q->rate_Hz;
  *p = (closed_plot){.col_t = sim_full_record_col(s, "t"),
                     .col_v = sim_full_record_col(s, "v"),
                     .col_v_ref = sim_full_record_col(s, "v_ref"),
                     .col_v_set = sim_full_record_col(s, "v_set"),
                     .col_phi = sim_full_record_col(s, "phi"),
                     .col_torque = sim_full_record_col(s, "torque"),
                     .col_command = sim_full_record_col(s, "command"),
                     .col_lo = sim_full_record_col(s, "torque_lo"),
                     .col_hi = sim_full_record_col(s, "torque_hi"),
                     .col_phase = sim_full_record_col(s, "phase"),
                     .col_limit_bits = sim_full_record_col(s, "limit_bits"),
                     .phase_names = phase_names,
                     .nphases = SPARKY_CTRL_PHASES,
                     .fall_rad = SIM_CLOSED_FALL_RAD,
                     .t_lo_s = 0.0,
                     .t_hi_s = q->t_end,
                     .phi_lo = q->phi_lo,
                     .phi_hi = q->phi_hi,
                     .col_x = sim_full_record_col(s, "x"),
                     .col_xb = sim_full_record_col(s, "xb"),
                     .col_vb = sim_full_record_col(s, "vbx"),
                     .col_modes = {sim_full_record_col(s, "t"), sim_full_record_col(s, "wheels"),
                                   sim_full_record_col(s, "hand"), sim_full_record_col(s, "box"),
                                   sim_full_record_col(s, "box_floor")},
                     .box_target_m = q->xb0 + PUSH_DIST_M};
  int prev = -1;
  for (size_t k = 0; k < q->nrec; ++k) {
    if (q->closed && k > 0 && (double)k * dt >= q->t_closed && (double)(k - 1) * dt < q->t_closed)
      plot_event(p, q->t_closed, "hand closes");
    plot_phase_at(p, (double)k * dt, k + 1 < q->nrec ? (double)(k + 1) * dt : (double)k * dt,
                  q->rec[k].phase, &prev);
  }
  closed_plot_write(f, data, p);
  free(p);
}

/* The sampler (sim_full.h): the controller's sample at t. */
static int push_sample(void *ctx, const sim_full_sample *smp, double *torque_Nm, char *err,
                       size_t errlen) {
  push_run *q = ctx;
  const double t = smp->t_s;
  const sparky_full_state *x = smp->x;
  const sparky_full_mode *md = smp->md;
  const sim_closed_opts *o = q->o;
  sparky_ctrl_meas z = {x->x_m, x->v_mps, x->phi_rad,
                        x->phi_dot_radps + o->noise_radps * gauss(&q->rng)};
  if (!q->started)
    push_start(q, x, &z, smp->u->arm_rad);
  if (!q->closed && md->hand != SPARKY_HAND_SEPARATED) {
    q->closed = 1;
    q->t_closed = t;
    q->v_closed = q->v_prev;
  }
  sparky_ctrl_setpoint sp;
  sparky_ctrl_output out;
  (void)ctrl_prec_push_step(o->precision, &q->plan, &q->p_ctrl, &q->cc, &q->st, &q->ps, &z, &sp,
                            &out);
  push_margins(q, t, md, smp->f);
  if (q->st.phase == SPARKY_CTRL_PUSH)
    q->clamp_bits |= out.limit_bits;
  memmove(q->pending + 1, q->pending, (size_t)o->delay * sizeof q->pending[0]);
  q->pending[0] = out.torque_Nm;
  *torque_Nm = q->pending[o->delay];
  push_record(q, t, x, &out);
  if (push_keep(q, x->phi_rad, &sp, &out) != 0) {
    snprintf(err, errlen, "t = %.6g s: out of memory", t);
    return -1;
  }
  if (fabs(x->phi_rad) > SIM_CLOSED_FALL_RAD) {
    snprintf(err, errlen, "t = %.6g s: the robot fell (pitch beyond 1 rad)", t);
    return -1;
  }
  return 0;
}

/* "at t = T s" of a stage reached, "not reached" otherwise, into buf. */
static const char *stage_at(char *buf, size_t len, int reached, double t) {
  if (reached)
    snprintf(buf, len, "at t = %.6g s", t);
  else
    snprintf(buf, len, "not reached");
  return buf;
}

static void push_report(const push_run *q) {
  char b[6][48], lean[128], fmt_release[32];
  snprintf(fmt_release, sizeof fmt_release, "%g s", (double)q->plan.release_max_s);
  const int pushed = (double)q->ps.t_push_s > 0.0, released = (double)q->ps.t_release_s > 0.0,
            bal = (double)q->ps.t_balance_s > 0.0;
  if (pushed)
    snprintf(lean, sizeof lean, "plan lean %.4g rad (cone band %.4g .. %.4g rad%s)",
             (double)q->ps.phi_plan_rad, (double)q->plan.lean_lo_rad, (double)q->plan.lean_hi_rad,
             q->plan.lean_ok ? "" : ", empty: the largest margin's");
  else
    snprintf(lean, sizeof lean, "no plan made");
  fprintf(
      stderr,
      CLI_PROG ": simulate: push scenario: hand closes %s at %.4g m/s; contact detected %s "
               "(pitch %.4g rad); release %s; back away %s; balance %s, %.4g s stood; box "
               "moved %.5g m; largest |phi| %.4g rad outside the push, %.4g rad in it; least "
               "push margin %s %.4g (at t = %.6g s); %ld push samples out of the source's "
               "mode; %ld clamped samples; %s; the plan began %s, its clock at least %.3g of real "
               "time%s%s\n",
      stage_at(b[0], sizeof b[0], q->closed, q->t_closed), q->v_closed,
      stage_at(b[1], sizeof b[1], pushed, (double)q->ps.t_push_s), (double)q->ps.phi_contact_rad,
      stage_at(b[2], sizeof b[2], released, (double)q->ps.t_release_s),
      stage_at(b[3], sizeof b[3], (int)q->ps.back_given, (double)q->ps.t_back_s),
      stage_at(b[4], sizeof b[4], bal, (double)q->ps.t_balance_s),
      bal ? q->t_end - (double)q->ps.t_balance_s : 0.0, q->xb_end - q->xb0, q->phi_max_dev,
      q->phi_push_dev, q->margin_name != NULL ? q->margin_name : "none", q->margin_min, q->margin_t,
      q->left_mode, q->clamped, lean,
      stage_at(b[5], sizeof b[5], (double)q->ps.t_plan_s > 0.0, (double)q->ps.t_plan_s),
      (double)q->ps.t_plan_s > 0.0 ? (double)q->ps.rate_min : 1.0,
      q->ps.release_timeout ? "; the release did not let go: backed away after " : "",
      q->ps.release_timeout ? fmt_release : "");
}

/* The names of the constraint bits into buf ("none" for 0). */
static const char *bit_names(uint32_t bits, char *buf, size_t len) {
  size_t n = 0;
  buf[0] = '\0';
  for (unsigned k = 0; k < SPARKY_FLAG_COUNT; ++k) {
    const char *name = (bits & (1u << k)) != 0u ? sparky_flag_name(1u << k) : NULL;
    if (name != NULL && n < len)
      n += (size_t)snprintf(buf + n, len - n, "%s%s", n > 0 ? ", " : "", name);
  }
  if (n == 0)
    snprintf(buf, len, "none");
  return buf;
}

/* CLI_OK when the push followed its plan (the box at PUSH_DIST_M within
 * PUSH_BOX_TOL_M), else CLI_RUNTIME with what happened on stderr: a push
 * that cannot follow its plan is never a silent success. */
static int push_outcome(const push_run *q) {
  const double moved = q->xb_end - q->xb0;
  char bits[160];
  if (q->ps.aborted) {
    cli_error("simulate: push scenario: the push did not follow its plan: aborted at t = %.6g s, "
              "the pitch more than %g rad from the plan's lean (the box tipping or the hand "
              "sliding); the box moved %.4g m; %ld clamped samples (by %s)",
              (double)q->ps.t_release_s, (double)q->plan.abort_rad, moved, q->clamped,
              bit_names(q->clamp_bits, bits, sizeof bits));
    return CLI_RUNTIME;
  }
  if (fabs(moved - PUSH_DIST_M) <= PUSH_BOX_TOL_M)
    return CLI_OK;
  cli_error("simulate: push scenario: the push did not follow its plan: the box moved %.4g m, "
            "not %g m +- %g m; %s%.4g m short of the plan at its end; %ld clamped samples (by "
            "%s)%s",
            moved, PUSH_DIST_M, PUSH_BOX_TOL_M,
            (double)q->ps.t_release_s > 0.0 ? "the robot " : "no release, ",
            (double)q->ps.t_release_s > 0.0 ? (double)q->ps.plan_end_err_m : 0.0, q->clamped,
            bit_names(q->clamp_bits, bits, sizeof bits),
            q->plan.lean_ok ? "" : "; no lean holds the hand in its cone through the plan");
  return CLI_RUNTIME;
}

/* --ctrl-scenario push. */
static int push_command(const cli_common *c, const sim_config *cfg, const sim_full_opts *full,
                        const sim_closed_opts *o, const gains_file *g, closed_run *r) {
  if (c->theta_given || c->torque_given || cfg->source != SIM_CONST || full->compare ||
      o->velocity_given || o->stop_given) {
    cli_error("simulate: --ctrl-scenario push sets its own start and phases: not with --theta, "
              "--torque, a profile, --track-velocity, --compare, --ctrl-velocity, --ctrl-stop-at");
    return CLI_USAGE;
  }
  push_run *q = calloc(1, sizeof *q);
  if (q == NULL) {
    cli_error("simulate: out of memory");
    return CLI_RUNTIME;
  }
  q->o = o;
  q->rng = r->rng;
  q->p_ctrl = c->params;
  if (o->mass_given)
    q->p_ctrl.M_kg = (sparky_real)o->ctrl_mass_kg;
  if (o->mu3_given)
    q->p_ctrl.mu3 = (sparky_real)o->ctrl_mu3;
  const sparky_real K[4] = {g->K[0], g->K[1], g->K[2], g->K[3]};
  (void)ctrl_prec_config_init(o->precision, &q->cc, &r->m, K,
                              g->rate_Hz); /* checked by the caller */
  sim_config run = *cfg;
  run.u.phi_rad = c->phi_given ? c->in.phi_rad : 0; /* balanced: upright */
  const sim_full_sampler smp = {g->rate_Hz, PUSH_GAP_M, push_sample, q};
  const sim_full_record rec = {PUSH_NCOLS, push_cols, push_cells, push_plot, q};
  q->rec_cols = &rec;
  q->rate_Hz = g->rate_Hz;
  int stopped = 0;
  const int rc = sim_full_command_recorded(c, &run, full, &smp, &rec, &stopped);
  if (q->started && !c->quiet)
    push_report(q);
  /* judged when the plan was carried out (a shorter run says how far it
   * got in the report) */
  const int outcome = rc == CLI_OK && (double)q->ps.t_release_s > 0.0 ? push_outcome(q) : rc;
  free(q->rec);
  free(q);
  return outcome;
}

int sim_closed_command(const cli_common *c, const sim_config *cfg, const sim_full_opts *full,
                       const sim_closed_opts *o) {
  if ((o->mass_given || o->mu3_given) && !o->push) {
    cli_error("simulate: --ctrl-box-mass and --ctrl-mu3 need --ctrl-scenario push");
    return CLI_USAGE;
  }
  if (!o->push && (full->compare || full->e_given || cfg->source != SIM_CONST || c->torque_given ||
                   c->theta_given || (o->stop_given && !o->velocity_given))) {
    cli_error("simulate: --controller runs the robot alone: not with --compare, --restitution, "
              "--theta, --torque, a profile or --track-velocity; --ctrl-stop-at needs "
              "--ctrl-velocity");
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
  if (ctrl_prec_config_init(o->precision, &cc, &r.m, K, g.rate_Hz) != 0u) {
    cli_error("simulate: --controller %s: gains or rate out of range", o->controller);
    return CLI_USAGE;
  }
  if (o->push) {
    const int prc = push_command(c, cfg, full, o, &g, &r);
    free(r.rows);
    return prc;
  }
  const int lrc = loop(&r, &cc, &g, err, sizeof err);
  if (lrc != 0)
    cli_error("simulate: %s", err);
  if (r.n > 0 && !c->quiet)
    report(&r, &g);
  int rc = r.n > 0 ? emit_rows(&r, lrc != 0 ? err : NULL) : CLI_OK;
  free(r.rows);
  return lrc != 0 ? CLI_RUNTIME : rc;
}
