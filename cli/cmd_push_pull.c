/* cmd_push_pull.c - `sparky-dyn push-pull`: the strategies compared over a
 * range of one parameter (object mass M, friction mu3, ...). */
#include <math.h>
#include <stdio.h>
#include <string.h>

#include "cli.h"
#include "fmt_shortest.h"
#include "gnuplot.h"
#include "output.h"
#include "paramfile.h"
#include "parse.h"
#include "strategy_core.h"

enum { O_VARY = 1, O_THETA_GRID, O_PHI_GRID, O_HEAVIEST, O_WIDE };
static const cli_extra_opt extras[] = {
    {"vary", 1, O_VARY, 0},         {"heaviest", 0, O_HEAVIEST, 0},
    {"wide", 0, O_WIDE, 0},         {"theta-grid", 1, O_THETA_GRID, 0},
    {"phi-grid", 1, O_PHI_GRID, 0}, {NULL, 0, 0, 0}};

static void usage(FILE *f) {
  fputs("Usage: " CLI_PROG " push-pull [--vary KEY=START:STOP:N] [options]\n"
        "Compare the contact strategies (source Section 4): push and lift-push moving\n"
        "forward, lift-pull moving backward.  For every value of the varied parameter\n"
        "(default M=5:60:56, the object mass) each strategy's best feasible acceleration\n"
        "(no tipping, slipping, loss of contact, lift-off, torque limit) is maximised over\n"
        "a grid of theta and phi.\n\n"
        "  --vary KEY=START:STOP:N    parameter to vary (M, mu3 or any key but eq6_inertia;\n"
        "                             not also given by --set)\n"
        "  --theta-grid START:STOP:N  theta grid of the optimisation (default 0.1:1.5:57)\n"
        "  --phi-grid START:STOP:N    phi grid of the optimisation (default -0.6:0.6:49)\n"
        "  --heaviest                 instead of --vary: the heaviest box (M, kg) each\n"
        "                             strategy can still accelerate, by bisection on M to\n"
        "                             0.001 kg (columns strategy, M_max, theta, phi,\n"
        "                             torque, limit at M_max; none when it cannot move\n"
        "                             even 1 kg); not with --vary, --set M or a plot\n"
        "  --wide                     the table (--format table, the default on a\n"
        "                             terminal) with every column, as CSV and JSON have\n"
        "                             them; without it the table is KEY, push,\n"
        "                             lift-push, lift-pull (each one's best gain, m/s^2;\n"
        "                             - where it is infeasible) and winner\n"
        "At most 1e8 points in all (values x theta x phi; beyond: exit 2); theta in\n"
        "(0, pi), phi in (-pi/2, pi/2) (beyond: exit 2).\n\n"
        "Columns (CSV, JSON, --wide): KEY, then for S in push, lift_push, lift_pull: gain_S (m/s^2 "
        "in the\n"
        "direction of travel), feasible_S, theta_S, phi_S, torque_S, limit_S (the binding\n"
        "constraints); then winner (name or none) and winner_index (0 1 2, -1 none):\n"
        "the feasible strategy of largest gain, none where no strategy is feasible or\n"
        "every feasible one can only brake the box (its best gain <= 0).\n\n"
        "Unless --quiet, stderr says for each strategy at which values it has no\n"
        "feasible torque anywhere on the grid (\"lift-pull: no feasible torque on the\n"
        "theta x phi grid at 12 of 56 values (M 49..60)\"), and how many grid evaluations\n"
        "had no physical solution (ill_posed: friction jamming), which count as\n"
        "infeasible (exit status 0 all the same).\n\n",
        f);
  cli_print_common_help(f, CLI_OPT_PLOT);
}

typedef struct pp_opts {
  cli_range vary, theta, phi;
  int have_vary;
  int heaviest;
  int wide; /**< --wide: the table with every column */
} pp_opts;

static int on_opt(int code, const char *arg, void *ctx) {
  pp_opts *o = ctx;
  char err[512];
  switch (code) {
  case O_VARY:
    if (cli_parse_range(arg, &o->vary, err, sizeof err) != 0) {
      cli_error("push-pull: --vary %s", err);
      return CLI_USAGE;
    }
    o->have_vary = 1;
    return CLI_OK;
  case O_HEAVIEST: o->heaviest = 1; return CLI_OK;
  case O_WIDE: o->wide = 1; return CLI_OK;
  case O_THETA_GRID: return pp_grid_option("push-pull", "theta", arg, &o->theta);
  case O_PHI_GRID: return pp_grid_option("push-pull", "phi", arg, &o->phi);
  default: return CLI_USAGE;
  }
}

static const char *const sname[SPARKY_MODE_COUNT] = {"push", "lift_push", "lift_pull"};
#define PER 6
#define NCOLS (1 + PER * SPARKY_MODE_COUNT + 2)

typedef struct pp_job {
  const cli_common *c;
  pp_opts *o;
  char colnames[NCOLS][40];
  out_col cols[NCOLS];
  pp_best *best; /* one per value */
} pp_job;

static void build_cols(pp_job *j) {
  const char *k = j->o->vary.name;
  const char *unit = cli_param_unit(k);
  if (unit == NULL)
    unit = "";
  j->cols[0] = (out_col){k, unit, 0};
  static const char *const what[PER] = {"gain", "feasible", "theta", "phi", "torque", "limit"};
  static const char *const units[PER] = {"m/s^2", "", "rad", "rad", "N*m", ""};
  for (int m = 0; m < SPARKY_MODE_COUNT; ++m) {
    for (int w = 0; w < PER; ++w) {
      int idx = 1 + m * PER + w;
      snprintf(j->colnames[idx], sizeof j->colnames[idx], "%s_%s", what[w], sname[m]);
      j->cols[idx] = (out_col){j->colnames[idx], units[w], w == PER - 1};
    }
  }
  j->cols[NCOLS - 2] = (out_col){"winner", "", 1};
  j->cols[NCOLS - 1] = (out_col){"winner_index", "", 0};
}

/* The table a terminal shows by default: every column is about 300
 * characters wide, so only what answers "which strategy, how well". */
static int write_narrow(FILE *f, const pp_job *j) {
  enum { NARROW = 2 + SPARKY_MODE_COUNT };
  out_col cols[NARROW];
  cols[0] = j->cols[0];
  for (int m = 0; m < SPARKY_MODE_COUNT; ++m) {
    cols[1 + m] = (out_col){sparky_mode_name((sparky_mode)m), "m/s^2", 0};
  }
  cols[NARROW - 1] = (out_col){"winner", "", 1};
  out_writer w;
  out_begin(&w, f, CLI_FMT_TABLE, cols, NARROW, 0);
  for (long i = 0; i < j->o->vary.n; ++i) {
    const pp_best *b = &j->best[i];
    out_cell cells[NARROW];
    cells[0] = (out_cell){cli_range_value(&j->o->vary, i), NULL};
    for (int m = 0; m < SPARKY_MODE_COUNT; ++m) {
      /* a gain of 0 where infeasible would read as a result */
      cells[1 + m] = (out_cell){b->gain_mps2[m], b->feasible[m] ? NULL : "-"};
    }
    cells[NARROW - 1] =
        (out_cell){0.0, b->winner >= 0 ? sparky_mode_name((sparky_mode)b->winner) : "none"};
    if (out_row(&w, cells) != 0) {
      cli_error("push-pull: internal error: a non-finite number");
      return -1;
    }
  }
  return out_end(&w) != 0 ? CLI_DATA_WRITE_ERROR : 0;
}

static int write_pp(FILE *f, cli_format fmt, void *ctx) {
  pp_job *j = ctx;
  if (fmt == CLI_FMT_TABLE && !j->o->wide) {
    return write_narrow(f, j);
  }
  out_writer w;
  out_begin(&w, f, fmt, j->cols, NCOLS, 0);
  for (long i = 0; i < j->o->vary.n; ++i) {
    const pp_best *b = &j->best[i];
    out_cell cells[NCOLS];
    char limits[SPARKY_MODE_COUNT][256];
    cells[0] = (out_cell){cli_range_value(&j->o->vary, i), NULL};
    for (int m = 0; m < SPARKY_MODE_COUNT; ++m) {
      int k = 1 + m * PER;
      cells[k + 0] = (out_cell){b->gain_mps2[m], NULL};
      cells[k + 1] = (out_cell){b->feasible[m] ? 1.0 : 0.0, NULL};
      cells[k + 2] = (out_cell){b->theta_rad[m], NULL};
      cells[k + 3] = (out_cell){b->phi_rad[m], NULL};
      cells[k + 4] = (out_cell){b->torque_Nm[m], NULL};
      cells[k + 5] = (out_cell){0.0, cli_flag_names(b->limit_bits[m], limits[m], sizeof limits[m])};
    }
    cells[NCOLS - 2] =
        (out_cell){0.0, b->winner >= 0 ? sparky_mode_name((sparky_mode)b->winner) : "none"};
    cells[NCOLS - 1] = (out_cell){(double)b->winner, NULL};
    if (out_row(&w, cells) != 0) {
      cli_error("push-pull: internal error: a non-finite number");
      return -1;
    }
  }
  if (out_end(&w) != 0) {
    return CLI_DATA_WRITE_ERROR;
  }
  return 0;
}

static int any_feasible(const pp_job *j) {
  for (long i = 0; i < j->o->vary.n; ++i) {
    for (int m = 0; m < SPARKY_MODE_COUNT; ++m) {
      if (j->best[i].feasible[m])
        return 1;
    }
  }
  return 0;
}

static void plot_pp(FILE *f, const char *data, void *ctx) {
  const pp_job *j = ctx;
  fprintf(f,
          "set multiplot title 'sparky-dyn push-pull: best feasible acceleration per strategy'\n");
  fprintf(f, "set xlabel '%s%s%s%s'\n", j->cols[0].name, j->cols[0].unit[0] ? " [" : "",
          j->cols[0].unit, j->cols[0].unit[0] ? "]" : "");
  /* one x range for both panels, whatever each draws (autoscaling skips
   * the infeasible values), the end points clear of the frame */
  const double lo = j->o->vary.start < j->o->vary.stop ? j->o->vary.start : j->o->vary.stop;
  const double hi = j->o->vary.start < j->o->vary.stop ? j->o->vary.stop : j->o->vary.start;
  const double pad = hi > lo ? 0.02 * (hi - lo) : (lo != 0.0 ? 0.5 * fabs(lo) : 1.0);
  char xrange[128];
  snprintf(xrange, sizeof xrange, "set xrange [%.17g:%.17g]\n", lo - pad, hi + pad);
  fputs(xrange, f);
  gp_panel_margins(f, 0, 2, 0);
  /* the data's "gain": the acceleration in the strategy's direction of
   * travel (-a for lift-pull), named for what it is */
  fputs("set ylabel 'best feasible acceleration [m/s^2]'\nset title 'best feasible "
        "acceleration in each strategy''s direction of travel (gaps: infeasible)'\n",
        f);
  if (!any_feasible(j)) {
    /* gnuplot cannot autoscale a panel with no valid point */
    gp_empty_panel(f, "no strategy is feasible at any grid value", lo - pad, hi + pad, 0, 0.0, 0.0);
  } else {
    fputs("plot ", f);
    gp_quote(f, data);
    for (int m = 0; m < SPARKY_MODE_COUNT; ++m) {
      int g = 2 + m * PER, fe = 3 + m * PER;
      fprintf(f, "%s using 1:($%d > 0 ? $%d : 1/0) with linespoints lw 2 pt %d title '%s'",
              m > 0 ? ", ''" : "", fe, g, 5 + 2 * m, sparky_mode_name((sparky_mode)m));
    }
    fputs("\n", f);
  }
  fputs(xrange, f); /* gp_empty_panel autoscales after it */
  gp_panel_margins(f, 1, 2, 0);
  fputs("set title 'winning strategy'\nset ylabel 'winner'\nset yrange [-1.5:2.5]\n"
        "set ytics ('none' -1, 'push' 0, 'lift-push' 1, 'lift-pull' 2)\nplot ",
        f);
  gp_quote(f, data);
  fprintf(f, " using 1:%d with steps lw 3 title 'winner'\nunset multiplot\n", NCOLS);
}

/* 1 if some strategy is feasible but none gains speed in its direction. */
static int slows_only(const pp_best *b) { return b->winner < 0 && b->least_bad >= 0; }

/* One line per run of equal winners, on stderr (--verbose). */
static void summary(const pp_opts *o, const pp_best *best) {
  long start = 0;
  for (long i = 1; i <= o->vary.n; ++i) {
    if (i < o->vary.n && best[i].winner == best[start].winner)
      continue;
    int w = best[start].winner;
    if (w < 0 && slows_only(&best[start])) { /* said below, with the least bad */
      start = i;
      continue;
    }
    double g0 = w >= 0 ? best[start].gain_mps2[w] : 0.0,
           g1 = w >= 0 ? best[i - 1].gain_mps2[w] : 0.0;
    fprintf(stderr, CLI_PROG ": push-pull: %s %.6g .. %.6g: %s", o->vary.name,
            cli_range_value(&o->vary, start), cli_range_value(&o->vary, i - 1),
            w >= 0 ? sparky_mode_name((sparky_mode)w) : "no strategy feasible");
    if (w >= 0) {
      fprintf(stderr, " wins (best %.4g .. %.4g m/s^2", g0, g1);
      for (int m = 0; m < SPARKY_MODE_COUNT; ++m) {
        if (best[start].feasible[m] && best[i - 1].feasible[m]) {
          fprintf(stderr, "; %s %.4g .. %.4g", sparky_mode_name((sparky_mode)m),
                  best[start].gain_mps2[m], best[i - 1].gain_mps2[m]);
        } else {
          fprintf(stderr, "; %s infeasible at an end", sparky_mode_name((sparky_mode)m));
        }
      }
      fputc(')', stderr);
    }
    fputc('\n', stderr);
    start = i;
  }
  /* A winner with a gain <= 0 can only slow the object down: say where, so
   * that "wins" is not read as "moves the box". */
  for (long i = 0; i < o->vary.n; ++i) {
    if (!slows_only(&best[i]))
      continue;
    long end = i;
    while (end + 1 < o->vary.n && slows_only(&best[end + 1]))
      ++end;
    const int lb = best[i].least_bad;
    fprintf(stderr,
            CLI_PROG
            ": push-pull: %s %.6g .. %.6g: no strategy accelerates the object (the least bad, %s, "
            "only brakes it: best gain %.4g .. %.4g m/s^2)\n",
            o->vary.name, cli_range_value(&o->vary, i), cli_range_value(&o->vary, end),
            sparky_mode_name((sparky_mode)lb), best[i].gain_mps2[lb],
            best[end].gain_mps2[best[end].least_bad]);
    i = end;
  }
}

/* ------------------------------------------------------------ --heaviest */

typedef struct heavy_job {
  pp_heavy h[SPARKY_MODE_COUNT];
  int found[SPARKY_MODE_COUNT];
} heavy_job;

static int write_heavy(FILE *f, cli_format fmt, void *ctx) {
  const heavy_job *j = ctx;
  static const out_col cols[] = {{"strategy", "", 1}, {"M_max", "kg", 0},   {"theta", "rad", 0},
                                 {"phi", "rad", 0},   {"torque", "N*m", 0}, {"limit", "", 1}};
  out_writer w;
  out_begin(&w, f, fmt, cols, sizeof cols / sizeof cols[0], 0);
  for (int m = 0; m < SPARKY_MODE_COUNT; ++m) {
    const pp_heavy *h = &j->h[m];
    char limits[256];
    const char *none = j->found[m] ? NULL : ""; /* blank: it cannot move even the lightest box */
    out_cell cells[6] = {
        {0.0, sparky_mode_name((sparky_mode)m)},
        {h->M_kg, none},
        {h->at.theta_rad[m], none},
        {h->at.phi_rad[m], none},
        {h->at.torque_Nm[m], none},
        {0.0, j->found[m] ? cli_flag_names(h->at.limit_bits[m], limits, sizeof limits) : "none"}};
    if (out_row(&w, cells) != 0) {
      cli_error("push-pull: internal error: a non-finite number");
      return -1;
    }
  }
  return out_end(&w) != 0 ? CLI_DATA_WRITE_ERROR : 0;
}

/* Whether mode's best gain is positive at a few masses below M_kg, as the
 * bisection assumes; else the first mass where it is not, in *at_kg. */
static int gain_falls_with_mass(const sparky_params *p, const pp_opts *o, int mode, double M_kg,
                                double *at_kg) {
  for (int k = 1; k < 8; ++k) {
    const double M = PP_HEAVY_M_MIN + (M_kg - PP_HEAVY_M_MIN) * k / 8.0;
    pp_best b;
    if (!(pp_gain_at_mass(p, &o->theta, &o->phi, mode, M, &b) > 0.0)) {
      *at_kg = (double)(sparky_real)M;
      return 0;
    }
  }
  return 1;
}

static void say_heaviest(const heavy_job *j, int m, const sparky_params *p, const pp_opts *o) {
  const char *name = sparky_mode_name((sparky_mode)m);
  const pp_heavy *h = &j->h[m];
  double bad_kg = 0.0;
  if (!j->found[m]) {
    fprintf(stderr, CLI_PROG ": push-pull: %s cannot accelerate even a %g kg box\n", name,
            PP_HEAVY_M_MIN);
  } else if (!h->bounded) {
    fprintf(stderr, CLI_PROG ": push-pull: %s still accelerates a %g kg box (the search's limit)\n",
            name, h->M_kg);
  } else if (!gain_falls_with_mass(p, o, m, h->M_kg, &bad_kg)) {
    fprintf(stderr,
            CLI_PROG
            ": push-pull: %s: its best gain is not positive at %.6g kg, below the %.6g kg found: "
            "it does "
            "not fall steadily with M, so the bisection's answer is one boundary of several\n",
            name, bad_kg, h->M_kg);
  }
}

static int run_heaviest(const cli_common *c, const pp_opts *o) {
  if (o->have_vary || c->plot != NULL || c->gnuplot != NULL) {
    cli_error(
        "push-pull: --heaviest and %s exclude each other (it searches M itself and has no plot)",
        o->have_vary ? "--vary" : (c->plot != NULL ? "--plot" : "--gnuplot"));
    return CLI_USAGE;
  }
  if (cli_check_varied(c, "M", "--heaviest (which searches M)") != CLI_OK)
    return CLI_USAGE;
  if (pp_check_angle_grids("push-pull", &o->theta, &o->phi) != CLI_OK)
    return CLI_USAGE;
  heavy_job j;
  memset(&j, 0, sizeof j);
  for (int m = 0; m < SPARKY_MODE_COUNT; ++m) {
    j.found[m] = pp_heaviest(&c->params, &o->theta, &o->phi, m, &j.h[m]) == 0;
  }
  int rc = cli_emit(c, write_heavy, &j, NULL, NULL);
  if (rc == CLI_OK && !c->quiet) {
    for (int m = 0; m < SPARKY_MODE_COUNT; ++m)
      say_heaviest(&j, m, &c->params, o);
  }
  return rc;
}

/* The --vary axis (default M=5:60:56): a parameter key not fixed too, the
 * grids not too large, a valid parameter set at both ends.  *field is the
 * varied field of *p. */
static int check_vary(const cli_common *c, pp_opts *o, sparky_params *p, sparky_real **field) {
  if (!o->have_vary) {
    char err[256];
    cli_parse_range("M=5:60:56", &o->vary, err, sizeof err);
  }
  char axis[64];
  snprintf(axis, sizeof axis, o->have_vary ? "--vary %s" : "the default --vary %s=5:60:56",
           o->vary.name);
  if (cli_check_varied(c, o->vary.name, axis) != CLI_OK) {
    return CLI_USAGE;
  }
  *field = cli_param_field(p, o->vary.name);
  if (*field == NULL || strcmp(o->vary.name, "eq6_inertia") == 0) {
    cli_error("push-pull: --vary: '%s' is not a parameter key (m1 m2 M r1 r2 l2 mu3 g e_x e_y l_L "
              "mu_w mu_L T_max)",
              o->vary.name);
    return CLI_USAGE;
  }
  if (pp_check_angle_grids("push-pull", &o->theta, &o->phi) != CLI_OK) {
    return CLI_USAGE;
  }
  if (o->vary.n > 100000) {
    cli_error("push-pull: --vary: at most 100000 values");
    return CLI_USAGE;
  }
  /* As sweep and envelope: a typo in N must not start a run of days. */
  double evals = (double)o->vary.n * (double)o->theta.n * (double)o->phi.n;
  if (evals > 1e8) {
    cli_error("push-pull: --vary x --theta-grid x --phi-grid is %.0f grid points, more than 1e8",
              evals);
    return CLI_USAGE;
  }
  for (int end = 0; end < 2; ++end) {
    **field = (sparky_real)(end ? o->vary.stop : o->vary.start);
    sparky_error e = sparky_params_validate(p);
    if (e != SPARKY_OK) {
      char b[FMT_SHORTEST_BUF];
      cli_error("push-pull: --vary %s=%s: invalid parameters: %s", o->vary.name,
                fmt_num(b, (double)**field), sparky_error_name(e));
      return CLI_USAGE;
    }
  }
  return CLI_OK;
}

/* Each strategy's best over the theta x phi grid at every value of the
 * axis, into best[]; the evaluations without a physical solution said. */
static void best_over_axis(const cli_common *c, const pp_opts *o, sparky_params *p,
                           sparky_real *field, pp_best *best) {
  unsigned bad_all = 0;
  long bad_points = 0;
  for (long i = 0; i < o->vary.n; ++i) {
    *field = (sparky_real)cli_range_value(&o->vary, i);
    unsigned bad = pp_best_over_grid(p, &o->theta, &o->phi, &best[i]);
    if (bad != 0u) {
      bad_all |= bad;
      bad_points += best[i].invalid_points;
    }
  }
  /* a jammed solution counts as infeasible: said by default, not only with -v */
  if (!c->quiet && bad_all != 0u) {
    char names[256];
    fprintf(stderr,
            CLI_PROG ": push-pull: %ld of %.0f theta x phi evaluations had no physical solution "
                     "for some strategy (%s); they count as infeasible\n",
            bad_points, (double)o->vary.n * (double)o->theta.n * (double)o->phi.n,
            cli_flag_names(bad_all, names, sizeof names));
  }
}

int cmd_push_pull(int argc, char **argv) {
  static pp_opts o;
  memset(&o, 0, sizeof o);
  pp_default_grids(&o.theta, &o.phi);
  cli_common c;
  memset(&c, 0, sizeof c);
  int rc = cli_common_parse(argc, argv, CLI_OPT_PLOT, extras, on_opt, &o, &c);
  if (rc != CLI_OK) {
    return rc;
  }
  if (c.help) {
    usage(stdout);
    return CLI_OK;
  }
  if (o.heaviest) {
    return run_heaviest(&c, &o);
  }
  sparky_params p = c.params;
  sparky_real *field = NULL;
  if (check_vary(&c, &o, &p, &field) != CLI_OK) {
    return CLI_USAGE;
  }
  static pp_best best[100000];
  best_over_axis(&c, &o, &p, field, best);
  if (c.verbose) {
    summary(&o, best);
  }
  pp_job j;
  memset(&j, 0, sizeof j);
  j.c = &c;
  j.o = &o;
  j.best = best;
  build_cols(&j);
  rc = cli_emit(&c, write_pp, &j, plot_pp, &j);
  if (rc == CLI_OK && !c.quiet) {
    /* gain 0 with feasible 0 is easily read as a result */
    (void)pp_report_infeasible(stderr, best, &o.vary); /* stderr failing: nowhere to say it */
  }
  return rc;
}
