/* cmd_gains.c - `sparky-dyn gains`: LQR gains for balance from the full
 * model (docs/model.md 11.1-11.4). */
#include <math.h>
#include <stdio.h>
#include <string.h>

#include "cli.h"
#include "fmt_shortest.h"
#include "gains_core.h"
#include "gnuplot.h"
#include "paramfile.h"
#include "parse.h"

enum { O_RATE = 1, O_Q, O_R, O_MAX_ITER };
static const cli_extra_opt extras[] = {{"rate-hz", 1, O_RATE, 0},
                                       {"q", 1, O_Q, 0},
                                       {"r", 1, O_R, 0},
                                       {"max-iter", 1, O_MAX_ITER, 0},
                                       {NULL, 0, 0, 0}};

/* Defaults of docs/model.md 11.3 (Bryson's rule). */
#define GAINS_DEFAULT_RATE_HZ 1000.0
static const double default_q[GAINS_N] = {400.0, 4.0, 400.0, 1.0};
#define GAINS_DEFAULT_R 0.01

static void usage(FILE *f) {
  fputs("Usage: " CLI_PROG " gains [options]\n"
        "LQR gains that balance Sparky on its wheels (docs/model.md section 11): the full\n"
        "model of the robot alone (hand separated, wheels rolling) linearised about balance\n"
        "by central differences, discretised with a zero-order hold at the sample rate, and\n"
        "the discrete Riccati equation iterated to convergence.  Writes a gains file\n"
        "(key = value: rate_Hz K_x K_v K_phi K_phi_dot, the design and its closed-loop\n"
        "eigenvalues and margins in comments) for simulate --model full --controller.\n"
        "Exit 0 written; 1 the iteration did not converge or the loop is not stable (no\n"
        "file written); 2 bad options or parameters, or a plant that cannot be stabilised.\n\n"
        "  --rate-hz HZ         controller sample rate (default 1000; 1 .. 1e6)\n"
        "  --q QX,QV,QPHI,QPD   state weights on x (1/m^2), v (s^2/m^2), phi (1/rad^2),\n"
        "                       phi' (s^2/rad^2), each >= 0 (default 400,4,400,1)\n"
        "  --r R                torque weight (1/(N m)^2, > 0; default 0.01)\n"
        "  --max-iter N         most Riccati iterations (default 1000000)\n",
        f);
  cli_print_common_help(f, 0);
}

typedef struct gains_opts {
  gains_design d;
} gains_opts;

static int parse_q(const char *arg, double q[GAINS_N]) {
  char buf[256];
  if (strlen(arg) >= sizeof buf) {
    cli_error("gains: --q: too long (four numbers QX,QV,QPHI,QPD)");
    return CLI_USAGE;
  }
  snprintf(buf, sizeof buf, "%s", arg);
  char *save = NULL, *tok = strtok_r(buf, ",", &save);
  int n = 0;
  for (; tok != NULL; tok = strtok_r(NULL, ",", &save), ++n) {
    double v = 0.0;
    if (n >= GAINS_N || cli_parse_double(tok, &v) != CLI_NUM_OK || !(v >= 0.0)) {
      cli_error("gains: --q: '%s': give four numbers >= 0, QX,QV,QPHI,QPD", arg);
      return CLI_USAGE;
    }
    q[n] = v;
  }
  if (n != GAINS_N) {
    cli_error("gains: --q: '%s': give four numbers >= 0, QX,QV,QPHI,QPD", arg);
    return CLI_USAGE;
  }
  return CLI_OK;
}

static int on_opt(int code, const char *arg, void *ctx) {
  gains_design *d = &((gains_opts *)ctx)->d;
  double v = 0.0;
  long n = 0;
  switch (code) {
  case O_RATE:
    if (cli_number_option("gains", "rate-hz", arg, &v) != CLI_OK)
      return CLI_USAGE;
    if (!(v >= 1.0 && v <= 1e6)) {
      cli_error("gains: --rate-hz: '%s' is outside 1 .. 1e6 Hz", arg);
      return CLI_USAGE;
    }
    d->rate_Hz = v;
    return CLI_OK;
  case O_Q: return parse_q(arg, d->q);
  case O_R:
    if (cli_number_option("gains", "r", arg, &v) != CLI_OK)
      return CLI_USAGE;
    if (!(v > 0.0)) {
      cli_error("gains: --r: '%s' must be above 0 (the torque must cost something)", arg);
      return CLI_USAGE;
    }
    d->r = v;
    return CLI_OK;
  default: /* O_MAX_ITER */
    if (cli_parse_whole(arg, 1, GAINS_MAX_ITER, &n) != 0) {
      cli_error("gains: --max-iter: '%s' is not a whole number in 1 .. %ld", arg, GAINS_MAX_ITER);
      return CLI_USAGE;
    }
    d->max_iter = n;
    return CLI_OK;
  }
}

/* The full model of the parameters: the body keys of the file and --set
 * over the documented defaults.  CLI_OK, or CLI_USAGE with the reason. */
static int full_model(const cli_common *c, sparky_full_model *m) {
  char err[4400];
  cli_body_set given;
  sparky_body_params b;
  sparky_body_params_default(&c->params, &b);
  int bad = cli_params_load_body(c->params_used, &given, err, sizeof err) != 0;
  for (size_t i = 0; !bad && i < c->nsets; ++i)
    bad = cli_params_set_body(&given, c->sets[i], err, sizeof err) < 0;
  if (bad) {
    cli_error("gains: %s", err);
    return CLI_USAGE;
  }
  sparky_real *field[CLI_BODY_KEY_COUNT] = {&b.J_w_kgm2, &b.I2_kgm2, &b.restitution};
  for (int k = 0; k < CLI_BODY_KEY_COUNT; ++k)
    if (given.given[k])
      *field[k] = (sparky_real)given.value[k];
  if (sparky_full_model_init(m, &c->params, &b) != 0u) {
    cli_error("gains: invalid body parameters (J_w, I2 >= 0 and at most 1e6 kg m^2, restitution "
              "in [0, 1])");
    return CLI_USAGE;
  }
  return CLI_OK;
}

/* Largest |a - b| over the largest |a| of the plant's entries. */
static double plant_difference(const gains_design *d, const gains_design *e) {
  double diff = 0.0, scale = 0.0;
  for (int i = 0; i < GAINS_N; ++i) {
    for (int j = 0; j < GAINS_N; ++j) {
      diff = fmax(diff, fabs(d->Ac[i][j] - e->Ac[i][j]));
      scale = fmax(scale, fabs(d->Ac[i][j]));
    }
    diff = fmax(diff, fabs(d->Bc[i] - e->Bc[i]));
    scale = fmax(scale, fabs(d->Bc[i]));
  }
  return scale > 0.0 ? diff / scale : diff;
}

typedef struct gains_job {
  gains_provenance pv;
  const gains_design *d;
  gains_result r;
} gains_job;

static int write_gains(FILE *f, cli_format fmt, void *ctx) {
  const gains_job *j = ctx;
  (void)fmt; /* a gains file has one format */
  return gains_write_file(f, &j->pv, j->d, &j->r) == 0 ? 0 : CLI_DATA_WRITE_ERROR;
}

static void report(const gains_result *r) {
  fprintf(stderr,
          CLI_PROG ": gains: %ld Riccati iterations, residual %.3g; K = %.6g %.6g %.6g %.6g; "
                   "largest closed-loop |z| %.9g; gain margin (%.4g, %.4g), phase margin %.4g deg "
                   "at %.4g rad/s, delay margin %.4g s\n",
          r->iterations, r->residual, r->K[0], r->K[1], r->K[2], r->K[3], r->cl_abs_max, r->gain_lo,
          r->gain_hi, r->phase_margin_deg, r->crossover_radps, r->delay_margin_s);
}

int cmd_gains(int argc, char **argv) {
  cli_common c;
  memset(&c, 0, sizeof c);
  gains_opts o;
  memset(&o, 0, sizeof o);
  o.d.rate_Hz = GAINS_DEFAULT_RATE_HZ;
  memcpy(o.d.q, default_q, sizeof o.d.q);
  o.d.r = GAINS_DEFAULT_R;
  o.d.max_iter = GAINS_MAX_ITER;
  int rc = cli_common_parse(argc, argv, 0, extras, on_opt, &o, &c);
  if (rc != CLI_OK)
    return rc;
  if (c.help) {
    usage(stdout);
    return CLI_OK;
  }
  if (c.format != CLI_FMT_AUTO) {
    cli_error("gains: --format does not apply: a gains file is key = value");
    return CLI_USAGE;
  }
  sparky_full_model m;
  if (full_model(&c, &m) != CLI_OK)
    return CLI_USAGE;
  char err[512];
  if (gains_linearise_numeric(&m, o.d.Ac, o.d.Bc, err, sizeof err) != 0) {
    cli_error("gains: %s", err);
    return CLI_USAGE;
  }
  gains_design closed_form = o.d;
  gains_linearise_analytic(&m, closed_form.Ac, closed_form.Bc);
  gains_job j;
  memset(&j, 0, sizeof j);
  j.pv.params = c.params_used;
  j.pv.numeric_vs_analytic = plant_difference(&o.d, &closed_form);
  j.d = &o.d;
  const gains_status st = gains_design_lqr(&o.d, &j.r, err, sizeof err);
  if (st != GAINS_OK) {
    cli_error("gains: %s; no gains written", err);
    return st == GAINS_BAD_INPUT || st == GAINS_NOT_STABILISABLE ? CLI_USAGE : CLI_RUNTIME;
  }
  if (c.verbose)
    report(&j.r);
  return cli_emit(&c, write_gains, &j, NULL, NULL);
}
