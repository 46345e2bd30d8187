/* cmd_envelope.c - `sparky-dyn envelope`: sparky_envelope on a theta x phi grid. */
#include <stdio.h>
#include <string.h>

#include "cli.h"
#include "gnuplot.h"
#include "output.h"
#include "parse.h"
#include "strategy_core.h"

enum { O_THETA_GRID = 1, O_PHI_GRID };
static const cli_extra_opt extras[] = {
    {"theta-grid", 1, O_THETA_GRID, 0}, {"phi-grid", 1, O_PHI_GRID, 0}, {NULL, 0, 0, 0}};

static void usage(FILE *f) {
  fputs("Usage: " CLI_PROG " envelope [--mode M] [--direction D] [options]\n"
        "The largest feasible acceleration in the direction of motion (sparky_envelope)\n"
        "at every point of a theta x phi grid, for one contact mode.  The direction\n"
        "defaults to forward for push and lift-push and backward for lift-pull.\n\n"
        "  --theta-grid START:STOP:N  (default 0.1:1.5:57)\n"
        "  --phi-grid START:STOP:N    (default -0.6:0.6:49)\n"
        "At most 1e8 points; theta in (0, pi), phi in (-pi/2, pi/2) (beyond: exit 2).\n\n"
        "Columns: theta,phi,a_best (m/s^2, 0 when infeasible),torque (N*m),feasible,\n"
        "torque_lo,torque_hi (the feasible torque interval),limit_bits,limit (binding\n"
        "constraints),flags.\n\n"
        "Unless --quiet, stderr says where no torque is feasible: \"no feasible torque at N\n"
        "of M grid points (theta A..B, phi C..D)\", then one line per constraint that\n"
        "excludes every torque the others allow at some of them (how many, and what it\n"
        "means physically), and \"no physical solution at N of M grid points (FLAG N)\"\n"
        "where the model has none (exit status 0 all the same).\n\n",
        f);
  cli_print_common_help(f, CLI_OPT_DIR | CLI_OPT_MODE | CLI_OPT_PLOT | CLI_HELP_DIR_BY_MODE);
}

typedef struct env_opts {
  cli_range theta, phi;
} env_opts;

static int on_opt(int code, const char *arg, void *ctx) {
  env_opts *o = ctx;
  return code == O_THETA_GRID ? pp_grid_option("envelope", "theta", arg, &o->theta)
                              : pp_grid_option("envelope", "phi", arg, &o->phi);
}

#define NCOLS 10
static const out_col cols[NCOLS] = {{"theta", "rad", 0},     {"phi", "rad", 0},       {"a_best", "m/s^2", 0},
                                    {"torque", "N*m", 0},    {"feasible", "", 0},     {"torque_lo", "N*m", 0},
                                    {"torque_hi", "N*m", 0}, {"limit_bits", "", 0},   {"limit", "", 1},
                                    {"flags", "", 1}};

typedef struct env_job {
  const cli_common *c;
  env_opts *o;
  double best;
  double best_theta, best_phi;
  long feasible;
  env_tally tally; /* of the last data written */
} env_job;

static int write_env(FILE *f, cli_format fmt, void *ctx) {
  env_job *j = ctx;
  out_writer w;
  out_begin(&w, f, fmt, cols, NCOLS, 0);
  sparky_input in;
  in.torque_Nm = 0;
  j->feasible = 0;
  env_tally_init(&j->tally); /* the plot's copy and stdout's each count anew */
  for (long i = 0; i < j->o->theta.n; ++i) {
    in.theta_rad = (sparky_real)cli_range_value(&j->o->theta, i);
    for (long k = 0; k < j->o->phi.n; ++k) {
      in.phi_rad = (sparky_real)cli_range_value(&j->o->phi, k);
      sparky_envelope_result env;
      uint32_t fl = sparky_envelope(&j->c->params, &in, j->c->dir, j->c->mode, &env);
      int ok = (fl & SPARKY_FLAG_INFEASIBLE) == 0u;
      env_tally_add(&j->tally, &j->c->params, &in, j->c->dir, j->c->mode, fl);
      double gain = (double)env.a_mps2 * (j->c->dir == SPARKY_DIR_BACKWARD ? -1.0 : 1.0);
      if (ok && (j->feasible == 0 || gain > j->best)) {
        j->best = gain;
        j->best_theta = (double)in.theta_rad;
        j->best_phi = (double)in.phi_rad;
      }
      j->feasible += ok;
      char lim[256], fls[256];
      out_cell cells[NCOLS] = {
          {(double)in.theta_rad, NULL}, {(double)in.phi_rad, NULL},       {(double)env.a_mps2, NULL},
          {(double)env.torque_Nm, NULL}, {ok ? 1.0 : 0.0, NULL},          {(double)env.range.lo_Nm, NULL},
          {(double)env.range.hi_Nm, NULL}, {(double)env.limit_bits, NULL},
          {0.0, cli_flag_names(env.limit_bits, lim, sizeof lim)}, {0.0, cli_flag_names(fl, fls, sizeof fls)}};
      if (out_row(&w, cells) != 0) {
        cli_error("envelope: internal error: a non-finite number");
        return -1;
      }
    }
  }
  if (out_end(&w) != 0) {
    return CLI_DATA_WRITE_ERROR;
  }
  return 0;
}

static void plot_env(FILE *f, const char *data, void *ctx) {
  const env_job *j = ctx;
  fprintf(f, "set multiplot layout 1,2 title 'sparky-dyn envelope: mode %s, direction %s'\n",
          sparky_mode_name(j->c->mode), cli_direction_name(j->c->dir));
  fputs("unset key\nset autoscale xfix\nset autoscale yfix\nset xlabel 'theta [rad]'\nset ylabel 'phi [rad]'\n"
        "set title 'best feasible acceleration a [m/s^2] (blank: infeasible)'\nset cblabel 'a [m/s^2]'\n"
        "set palette rgbformulae 33,13,10\nplot ",
        f);
  gp_quote(f, data);
  fputs(" using 1:2:($5 > 0 ? $3 : 1/0) with image title 'a_best'\n", f);
  fputs("set title 'feasible (green) / infeasible (red)'\nset cblabel 'feasible'\nset cbrange [0:1]\n"
        "set palette defined (0 'red', 1 'green')\nplot ",
        f);
  gp_quote(f, data);
  fputs(" using 1:2:5 with image title 'feasible'\nunset multiplot\n", f);
}

int cmd_envelope(int argc, char **argv) {
  env_opts o;
  pp_default_grids(&o.theta, &o.phi);
  cli_common c;
  memset(&c, 0, sizeof c);
  int rc = cli_common_parse(argc, argv, CLI_OPT_DIR | CLI_OPT_MODE | CLI_OPT_PLOT, extras, on_opt, &o, &c);
  if (rc != CLI_OK) {
    return rc;
  }
  if (c.help) {
    usage(stdout);
    return CLI_OK;
  }
  if (pp_check_angle_grids("envelope", &o.theta, &o.phi) != CLI_OK) {
    return CLI_USAGE;
  }
  if (!c.dir_given) {
    c.dir = c.mode == SPARKY_MODE_LIFT_PULL ? SPARKY_DIR_BACKWARD : SPARKY_DIR_FORWARD;
  }
  if ((double)o.theta.n * (double)o.phi.n > 1e8) {
    cli_error("envelope: the grid has more than 1e8 points");
    return CLI_USAGE;
  }
  env_job j;
  memset(&j, 0, sizeof j);
  j.c = &c;
  j.o = &o;
  rc = cli_emit(&c, write_env, &j, plot_env, &j);
  if (rc == CLI_OK && !c.quiet) {
    /* a cell with a_best 0 reads as a result: where no torque is feasible,
     * and why, is said */
    (void)env_tally_report(stderr, &j.tally, c.mode); /* stderr failing: nowhere to say it */
  }
  if (rc == CLI_OK && c.verbose) {
    if (j.feasible > 0) {
      fprintf(stderr, CLI_PROG ": envelope: %ld feasible points; best %.6g m/s^2 at theta=%.6g phi=%.6g\n", j.feasible,
              j.best, j.best_theta, j.best_phi);
    } else {
      fprintf(stderr, CLI_PROG ": envelope: no feasible point on the grid\n");
    }
  }
  return rc;
}
