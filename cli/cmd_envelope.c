/* cmd_envelope.c - `sparky-dyn envelope`: sparky_envelope on a theta x phi grid. */
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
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
        "torque_lo,torque_hi (the feasible torque interval),limit_bits,limit (feasible:\n"
        "the constraints binding at the best torque; infeasible: those that exclude every\n"
        "torque, as the report below; none where there is no physical solution),flags.\n\n"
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
static const out_col cols[NCOLS] = {
    {"theta", "rad", 0}, {"phi", "rad", 0},       {"a_best", "m/s^2", 0},  {"torque", "N*m", 0},
    {"feasible", "", 0}, {"torque_lo", "N*m", 0}, {"torque_hi", "N*m", 0}, {"limit_bits", "", 0},
    {"limit", "", 1},    {"flags", "", 1}};

/* The sets of constraints excluding every torque that the feasibility map
 * tells apart (one colour each; those beyond share one). */
#define ENV_SETS GP_REASON_COLOURS

typedef struct env_job {
  const cli_common *c;
  env_opts *o;
  double best;
  double best_theta, best_phi;
  long feasible;
  env_tally tally; /* of the last data written */
  /* also of the last data written: for the feasibility map */
  unsigned sets[ENV_SETS]; /* the distinct conflict sets met, in order met */
  size_t nsets;
  int more_sets; /* a set beyond ENV_SETS was met */
  int any_invalid;
} env_job;

static void note_set(env_job *j, unsigned set) {
  for (size_t k = 0; k < j->nsets; ++k) {
    if (j->sets[k] == set)
      return;
  }
  if (j->nsets < ENV_SETS) {
    j->sets[j->nsets++] = set;
  } else {
    j->more_sets = 1;
  }
}

static int write_env(FILE *f, cli_format fmt, void *ctx) {
  env_job *j = ctx;
  out_writer w;
  out_begin(&w, f, fmt, cols, NCOLS, 0);
  sparky_input in;
  in.torque_Nm = 0;
  j->feasible = 0;
  env_tally_init(&j->tally); /* the plot's copy and stdout's each count anew */
  j->nsets = 0;
  j->more_sets = 0;
  j->any_invalid = 0;
  for (long i = 0; i < j->o->theta.n; ++i) {
    in.theta_rad = (sparky_real)cli_range_value(&j->o->theta, i);
    for (long k = 0; k < j->o->phi.n; ++k) {
      in.phi_rad = (sparky_real)cli_range_value(&j->o->phi, k);
      sparky_envelope_result env;
      uint32_t fl = sparky_envelope(&j->c->params, &in, j->c->dir, j->c->mode, &env);
      int ok = (fl & SPARKY_FLAG_INFEASIBLE) == 0u;
      const unsigned conflict = env_conflict(&j->c->params, &in, j->c->dir, j->c->mode, fl);
      env_tally_add_conflict(&j->tally, &in, fl, conflict);
      /* "limit none" at an infeasible point would say nothing: there the
       * limit is what excludes every torque */
      const unsigned limit = ok ? env.limit_bits : conflict;
      if ((fl & SPARKY_FLAGS_INVALID) != 0u) {
        j->any_invalid = 1;
      } else if (!ok) {
        note_set(j, conflict);
      }
      double gain = (double)env.a_mps2 * (j->c->dir == SPARKY_DIR_BACKWARD ? -1.0 : 1.0);
      if (ok && (j->feasible == 0 || gain > j->best)) {
        j->best = gain;
        j->best_theta = (double)in.theta_rad;
        j->best_phi = (double)in.phi_rad;
      }
      j->feasible += ok;
      char lim[256], fls[256];
      out_cell cells[NCOLS] = {{(double)in.theta_rad, NULL},
                               {(double)in.phi_rad, NULL},
                               {(double)env.a_mps2, NULL},
                               {(double)env.torque_Nm, NULL},
                               {ok ? 1.0 : 0.0, NULL},
                               {(double)env.range.lo_Nm, NULL},
                               {(double)env.range.hi_Nm, NULL},
                               {(double)limit, NULL},
                               {0.0, cli_flag_names(limit, lim, sizeof lim)},
                               {0.0, cli_flag_names(fl, fls, sizeof fls)}};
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

static int cmp_unsigned(const void *a, const void *b) {
  const unsigned x = *(const unsigned *)a, y = *(const unsigned *)b;
  return (x > y) - (x < y);
}

/* The feasibility panel: feasible, each set of constraints that excludes
 * every torque (in one colour, named in the key), no physical solution. */
static void plot_reasons(const env_job *j, FILE *f, const char *data) {
  enum { MAXC = ENV_SETS + 3 };
  gp_class cls[MAXC];
  char labels[ENV_SETS][160];
  unsigned sets[ENV_SETS];
  memcpy(sets, j->sets, sizeof sets);
  qsort(sets, j->nsets, sizeof sets[0], cmp_unsigned); /* the key in the table's order */
  size_t n = 0;
  if (j->feasible > 0)
    cls[n++] = (gp_class){"feasible", GP_RGB_FEASIBLE};
  char expr[4096];
  int len = snprintf(expr, sizeof expr, "($5 > 0) ? 1 : ");
  if (j->any_invalid) {
    /* no flag_bits column here: the invalid flags by name */
    len += snprintf(expr + len, sizeof expr - (size_t)len, "(0");
    for (uint32_t b = 1u; b != 0u; b <<= 1) {
      if ((b & SPARKY_FLAGS_INVALID) == 0u)
        continue;
      len += snprintf(expr + len, sizeof expr - (size_t)len, " + strstrt(strcol(10), '%s')",
                      sparky_flag_name(b));
    }
    len += snprintf(expr + len, sizeof expr - (size_t)len, " > 0) ? %zu : ", n + j->nsets + 1);
  }
  for (size_t k = 0; k < j->nsets; ++k) {
    size_t used = 0;
    labels[k][0] = '\0';
    for (int i = 0; i < CLI_CONSTRAINT_COUNT; ++i) {
      if ((sets[k] >> i & 1u) == 0u)
        continue;
      used += (size_t)snprintf(labels[k] + used, sizeof labels[k] - used, "%s%s",
                               used > 0 ? " + " : "", cli_constraint_name(i));
      if (used >= sizeof labels[k])
        break;
    }
    cls[n] = (gp_class){labels[k][0] != '\0' ? labels[k] : "infeasible", gp_reason_rgb((int)k)};
    ++n;
    len += snprintf(expr + len, sizeof expr - (size_t)len, "(int($8) == %u) ? %zu : ", sets[k], n);
  }
  if (j->any_invalid)
    cls[n++] = (gp_class){"no physical solution", GP_RGB_INVALID};
  if (j->more_sets)
    cls[n++] = (gp_class){"other sets", 0x000000u};
  /* the rest: the sets beyond those named, else nothing reaches it */
  snprintf(expr + len, sizeof expr - (size_t)len, "%zu", n);
  gp_class_map(f, data, expr, cls, n);
}

static void plot_env(FILE *f, const char *data, void *ctx) {
  const env_job *j = ctx;
  fprintf(f, "set multiplot title 'sparky-dyn envelope: mode %s, direction %s'\n",
          sparky_mode_name(j->c->mode), cli_direction_name(j->c->dir));
  fputs("unset key\nset xlabel 'theta [rad]'\nset ylabel 'phi [rad]'\n", f);
  const cli_range *th = &j->o->theta, *ph = &j->o->phi;
  gp_map_ranges(f, th->start, th->stop, th->n, ph->start, ph->stop, ph->n);
  gp_panel_margins(f, 0, 2, 1);
  /* the label clear of the tick labels: gnuplot places it by its estimate
   * of their width, which a minus sign beats */
  fputs("set title \"best feasible acceleration\\na [m/s^2] (blank: infeasible)\"\n"
        "set cblabel 'a [m/s^2]' offset char 1.5,0\nset palette rgbformulae 33,13,10\nplot ",
        f);
  gp_quote(f, data);
  fputs(" using 1:2:($5 > 0 ? $3 : 1/0) with image title 'a_best'\n", f);
  gp_panel_margins(f, 1, 2, 1);
  fputs("set title \"feasible, or the constraints\\nthat exclude every torque\"\n", f);
  plot_reasons(j, f, data);
  fputs("unset multiplot\n", f);
}

int cmd_envelope(int argc, char **argv) {
  env_opts o;
  pp_default_grids(&o.theta, &o.phi);
  cli_common c;
  memset(&c, 0, sizeof c);
  int rc = cli_common_parse(argc, argv, CLI_OPT_DIR | CLI_OPT_MODE | CLI_OPT_PLOT, extras, on_opt,
                            &o, &c);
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
      fprintf(stderr,
              CLI_PROG ": envelope: %ld feasible points; best %.6g m/s^2 at theta=%.6g phi=%.6g\n",
              j.feasible, j.best, j.best_theta, j.best_phi);
    } else {
      fprintf(stderr, CLI_PROG ": envelope: no feasible point on the grid\n");
    }
  }
  return rc;
}
