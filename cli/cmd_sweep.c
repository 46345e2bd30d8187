/* cmd_sweep.c - `sparky-dyn sweep`: a grid of forward (or inverse) evaluations. */
#include <errno.h>
#include <fcntl.h>
#include <math.h>
#include <stdio.h>
#include <string.h>
#include <sys/stat.h>
#include <time.h>
#include <unistd.h>

#include "cli.h"
#include "gnuplot.h"
#include "output.h"
#include "paramfile.h"
#include "parse.h"
#include "progress.h"
#include "statecols.h"
#include "sweep_core.h"
#include "sweep_writer.h"

enum { O_VARY = 1, O_ALL, O_STATS, O_ACCEL };
static const cli_extra_opt extras[] = {{"vary", 1, O_VARY, 1},
                                       {"all-columns", 0, O_ALL, 0},
                                       {"stats", 0, O_STATS, 0},
                                       {"accel", 1, O_ACCEL, 0},
                                       {NULL, 0, 0, 0}};

static void usage(FILE *f) {
  fputs("Usage: " CLI_PROG " sweep --vary NAME=START:STOP:N [--vary NAME=START:STOP:N] [options]\n"
        "Evaluate the forward (or inverse) dynamics on a grid of one or two inputs or\n"
        "parameters.\n"
        "NAME is theta, phi, torque, accel or a parameter key (m1 m2 M r1 r2 l2 mu3 g e_x\n"
        "e_y l_L mu_w mu_L T_max); N points from START to STOP inclusive.  The other inputs\n"
        "come from --theta --phi --torque --accel --direction --mode (not for a varied one:\n"
        "a varied input or parameter given --theta/--phi/--torque/--accel or --set too is a\n"
        "usage error).  The first axis is the outer loop.\n"
        "With torque as the last (inner) axis each row shares one linearisation: the\n"
        "fastest grid, and eval's numbers exactly (else equal up to rounding).\n\n"
        "Inverse dynamics: with --accel A or --vary accel=..., every point solves the\n"
        "torque that gives that acceleration (m/s^2, |A| <= 1e6) and is evaluated at it,\n"
        "exactly eval --accel's numbers; a column torque follows the axes, constraints are\n"
        "not applied (see flags and feasible).  Not with --torque, --vary torque or\n"
        "--direction rest.  Where no torque gives A (ill_posed: the torque hardly moves\n"
        "the box) or it lies beyond |torque| <= 1e6 (input), only those invalid flags are\n"
        "kept.\n\n"
        "  --vary NAME=START:STOP:N   an axis (one or two)\n"
        "  --accel A                  the target acceleration of the inverse dynamics\n"
        "  --all-columns              every state column (as eval), not the short set\n"
        "  --stats                    one summary row instead of the grid: points, feasible,\n"
        "                             invalid, a_min, a_max, and the largest feasible a with\n"
        "                             its axis values (no plot); a_min, a_max empty (null)\n"
        "                             when no point has a solution, best_* when none is\n"
        "                             feasible (best_feasible 0).  Inverse: torque_min,\n"
        "                             torque_max, and the feasible point of least |torque|\n"
        "                             (best_torque and its axis values)\n\n"
        "Columns: the axes, then a,F_Lx,F_Ly,F_Ox,F_Oy,x_p,feasible,flag_bits,flags\n"
        "(--all-columns: the axes, then eval's state columns; inverse: torque after the\n"
        "axes); feasible = 1 when no flag is set.  At points with no physical solution\n"
        "(flags geometry, ill_posed, input, params or numeric) the result fields are\n"
        "empty in CSV, null in JSON and NaN in npy; the axes, flags, flag_bits and feasible\n"
        "(0) are kept.  CSV numbers are the shortest decimals that read back exactly.\n\n"
        "--format npy writes a NumPy .npy file (format 1.0) for large grids:\n"
        "numpy.load(FILE) gives a record array of shape (N,) (N = all grid points, axis 0\n"
        "outer) with the CSV's columns as fields except the text column flags: the axes\n"
        "and results as float64, flag_bits as uint32, feasible as uint8.  NaN in a result\n"
        "field means no physical solution at that point (flag_bits & 0x1f00 != 0: geometry,\n"
        "ill_posed, input, params, numeric); NaN appears nowhere else.  Binary: never\n"
        "written to a terminal (exit 2); not with --stats.  --plot/--gnuplot still read a\n"
        "CSV copy.\n\n",
        f);
  fputs("In the two-axis plot's feasibility map each point has the colour of the first\n"
        "constraint it violates, in the order of the flags (green: feasible, grey: no\n"
        "physical solution); the key names each colour present.\n"
        "At most 1e8 grid points; theta in (0, pi), phi in (-pi/2, pi/2), |torque| <=\n"
        "1e6 N*m and |accel| <= 1e6 m/s^2 (beyond: exit 2).  The plot is a heat map of a\n"
        "(inverse: of the torque) and of feasibility for two axes, curves for one.  A\n"
        "progress bar is drawn on stderr when it is a terminal and the grid has more than\n"
        "a million points (not with -q, nor while the data go to that terminal); it is\n"
        "erased when done.\n\n"
        "Unless --quiet, stderr then says every constraint violated anywhere on the grid,\n"
        "one line each (also with --stats and --format npy; the data are unchanged):\n"
        "  sparky-dyn: sweep: slip violated at 340 of 4800 points; worst margin -12.3 N at\n"
        "  theta=0.9, torque=40: the wheels slip on the floor: |F_Wx| > mu_w F_Wy\n"
        "(how many points, the most negative margin with its unit, the point where it is\n"
        "worst, what it means), and where no physical solution exists: \"no physical\n"
        "solution at 15 of 4800 points (geometry 3, ill_posed 12)\".  Exit status 0.\n\n",
        f);
  cli_print_common_help(f, CLI_OPT_ALL | CLI_OPT_NPY);
}

typedef struct sweep_opts {
  cli_range axis[2];
  size_t naxes;
  int all;
  int stats;
  int accel_given;
  double accel_mps2;
} sweep_opts;

static int on_opt(int code, const char *arg, void *ctx) {
  sweep_opts *o = ctx;
  if (code == O_ACCEL) {
    o->accel_given = 1;
    return cli_number_option("sweep", "accel", arg, &o->accel_mps2);
  }
  if (code == O_ALL) {
    o->all = 1;
    return CLI_OK;
  }
  if (code == O_STATS) {
    o->stats = 1;
    return CLI_OK;
  }
  if (o->naxes >= 2) {
    cli_error("sweep: at most two --vary axes");
    return CLI_USAGE;
  }
  char err[512];
  if (cli_parse_range(arg, &o->axis[o->naxes], err, sizeof err) != 0) {
    cli_error("sweep: --vary %s", err);
    return CLI_USAGE;
  }
  o->naxes++;
  return CLI_OK;
}

#define MAX_COLS SWEEP_MAX_COLS

typedef struct sweep_job {
  const cli_common *c;
  sweep_spec spec;
  int all;
  sweep_col scols[MAX_COLS]; /* CSV (and plot data) columns */
  size_t nscols;
  sweep_col ncols_npy[MAX_COLS]; /* npy columns: no text column */
  size_t nnpy;
  out_col cols[MAX_COLS]; /* the same CSV columns for table/JSON and the plot */
  size_t ncols;
  out_writer w;
  sweep_writer sw;   /* the fast writer (CSV, npy) */
  sweep_block block; /* the points between sweep_run_blocks and the writer */
  /* progress */
  int progress; /* wanted: not --quiet, a large grid */
  cli_progress bar;
  double total, done;
  cli_tally tally; /* of the last data written (the plot's): violations, points solved */
  /* of the last data written: the points of each point_class */
  unsigned long long classes[1 + CLI_CONSTRAINT_COUNT + 1];
} sweep_job;

/* A point's class in the feasibility map: feasible, the first constraint it
 * violates in the table's order (constraint i is flag bit i), or no
 * physical solution.  One colour per class tells why a region is
 * infeasible. */
enum { CLASS_FEASIBLE = 0, CLASS_INVALID = 1 + CLI_CONSTRAINT_COUNT, NCLASSES };

static int point_class(uint32_t flags) {
  if ((flags & SPARKY_FLAGS_INVALID) != 0u)
    return CLASS_INVALID;
  const uint32_t c = flags & ((1u << CLI_CONSTRAINT_COUNT) - 1u);
  return c == 0u ? CLASS_FEASIBLE : 1 + __builtin_ctz(c);
}

/* Points with a physical solution in the last data written. */
static double solved(const sweep_job *j) { return (double)(j->tally.points - j->tally.invalid); }

static void build_columns(sweep_job *j) {
  j->nscols = sweep_columns(&j->spec, j->all, 0, j->scols);
  j->nnpy = sweep_columns(&j->spec, j->all, 1, j->ncols_npy);
  for (size_t i = 0; i < j->nscols; ++i) {
    j->cols[i] = (out_col){j->scols[i].name, j->scols[i].unit, j->scols[i].kind == SWEEP_COL_FLAGS};
  }
  j->ncols = j->nscols;
}

static void tick(sweep_job *j) {
  j->done += 1.0;
  if (((long)j->done & 0xffff) == 0)
    cli_progress_update(&j->bar, j->done);
}

/* Table and JSON (small grids): the generic writer, cell by cell. */
static int on_cell(const double *vals, const sparky_state *st, void *ctx) {
  sweep_job *j = ctx;
  out_cell state[CLI_STATE_NCOLS];
  out_cell cells[MAX_COLS];
  char flagbuf[512];
  cli_state_cells(st, state, flagbuf, sizeof flagbuf);
  int invalid = (st->flags & SPARKY_FLAGS_INVALID) != 0u;
  cli_tally_add(&j->tally, st->flags, &st->margins, vals);
  j->classes[point_class(st->flags)]++;
  for (size_t i = 0; i < j->nscols; ++i) {
    const sweep_col *c = &j->scols[i];
    if (c->kind == SWEEP_COL_AXIS) {
      cells[i] = (out_cell){vals[c->arg], NULL};
      continue;
    }
    if (c->kind == SWEEP_COL_SOLVED) {
      cells[i] = (out_cell){vals[2], invalid ? OUT_BLANK : NULL};
      continue;
    }
    cells[i] = state[c->state];
    if (invalid && c->kind == SWEEP_COL_REAL) {
      cells[i].text = OUT_BLANK; /* no physical solution: blank, keep the flags */
    }
  }
  if (out_row(&j->w, cells) != 0) {
    cli_error("sweep: internal error: a non-finite number");
    return -1;
  }
  tick(j);
  return 0;
}

/* CSV and npy: the fast writer, a block at a time. */
static int on_block(const sweep_block *b, void *ctx) {
  sweep_job *j = ctx;
  sweep_tally_block(&j->tally, b);
  for (size_t k = 0; k < b->n; ++k) {
    j->classes[point_class(b->st[k].flags)]++;
  }
  int rc = sweep_writer_block(&j->sw, b);
  if (rc != 0) {
    if (rc != SWEEP_WRITE_ERROR)
      cli_error("sweep: internal error: a non-finite number");
    return rc;
  }
  j->done += (double)b->n;
  cli_progress_update(&j->bar, j->done);
  return 0;
}

/* The grid into f in format fmt: 0, -1 or CLI_DATA_WRITE_ERROR. */
static int sweep_grid(sweep_job *j, FILE *f, cli_format fmt) {
  if (fmt == CLI_FMT_CSV || fmt == CLI_FMT_NPY) {
    int npy = fmt == CLI_FMT_NPY;
    char err[512];
    if (sweep_writer_begin(&j->sw, f, npy ? SWEEP_ENC_NPY : SWEEP_ENC_CSV,
                           npy ? j->ncols_npy : j->scols, npy ? j->nnpy : j->nscols,
                           (unsigned long long)j->total, err, sizeof err) != 0) {
      cli_error("%s", err);
      return -1;
    }
    int rc = sweep_run_blocks(&j->spec, &j->block, on_block, j);
    if (rc == SWEEP_WRITE_ERROR)
      return CLI_DATA_WRITE_ERROR;
    if (rc != 0)
      return -1;
    if (sweep_writer_end(&j->sw) != 0)
      return CLI_DATA_WRITE_ERROR;
  } else {
    out_begin(&j->w, f, fmt, j->cols, j->ncols, 0);
    if (sweep_run(&j->spec, on_cell, j) != 0) {
      return -1;
    }
    if (out_end(&j->w) != 0) {
      return CLI_DATA_WRITE_ERROR;
    }
  }
  return 0;
}

static int write_sweep(FILE *f, cli_format fmt, void *ctx) {
  sweep_job *j = ctx;
  j->done = 0.0;
  cli_tally_init(&j->tally); /* the plot's copy and stdout's each count anew */
  memset(j->classes, 0, sizeof j->classes);
  struct timespec t0, t1;
  cli_clock(&t0);
  cli_progress_begin(&j->bar, "sweep", j->total, j->progress, f);
  int rc = sweep_grid(j, f, fmt);
  cli_progress_end(&j->bar);
  cli_clock(&t1);
  if (rc == 0 && j->c->verbose) {
    char note[256];
    fprintf(stderr, CLI_PROG ": sweep: %s\n",
            cli_rate_text(note, sizeof note, j->total, "points", cli_seconds(&t0, &t1),
                          ", evaluation and formatting"));
  }
  return rc;
}

static int col_of(const sweep_job *j, const char *name) {
  for (size_t i = 0; i < j->ncols; ++i) {
    if (strcmp(j->cols[i].name, name) == 0)
      return (int)i + 1;
  }
  return 1;
}

static void axis_label(FILE *f, const char *which, const out_col *c) {
  fprintf(f, "set %s '%s%s%s%s'\n", which, c->name, c->unit[0] ? " [" : "", c->unit,
          c->unit[0] ? "]" : "");
}

/* The acceleration panel when no point has a physical solution: gnuplot
 * cannot autoscale data with no valid point. */
#define NO_SOLUTION "no grid point has a physical solution (see the flags column)"
#define NO_SOLUTION_MAP "no grid point has a physical solution"

/* What the first panel shows: the acceleration, or in the inverse mode the
 * torque that gives the target one. */
typedef struct plot_value {
  const char *col, *label, *what;
} plot_value;

static plot_value plotted(const sweep_job *j) {
  if (j->spec.accel_mode)
    return (plot_value){"torque", "torque [N*m]", "torque for the acceleration"};
  return (plot_value){"a", "a [m/s^2]", "acceleration"};
}

/* The feasibility panel of a two-axis grid: one colour per point_class
 * present in the data, each named in the key. */
static void plot_classes(const sweep_job *j, FILE *f, const char *data, int bits) {
  gp_class cls[NCLASSES];
  int index[NCLASSES]; /* 1-based index in cls, 0 when absent */
  size_t n = 0;
  for (int k = 0; k < NCLASSES; ++k) {
    index[k] = 0;
    if (j->classes[k] == 0u)
      continue;
    if (k == CLASS_FEASIBLE) {
      cls[n] = (gp_class){"feasible", GP_RGB_FEASIBLE};
    } else if (k == CLASS_INVALID) {
      cls[n] = (gp_class){"no physical solution", GP_RGB_INVALID};
    } else {
      /* a colour per constraint, not per rank: the same in every plot */
      cls[n] = (gp_class){cli_constraint_name(k - 1), gp_reason_rgb(k - 1)};
    }
    index[k] = (int)++n;
  }
  /* point_class in gnuplot; a constraint absent here is never the first
   * violated, so the tests of the present ones in order suffice */
  char expr[1024];
  int len = snprintf(expr, sizeof expr, "(");
  if (index[CLASS_INVALID] != 0) {
    len += snprintf(expr + len, sizeof expr - (size_t)len, "(int($%d) & %u) ? %d : ", bits,
                    (unsigned)SPARKY_FLAGS_INVALID, index[CLASS_INVALID]);
  }
  for (int i = 0; i < CLI_CONSTRAINT_COUNT; ++i) {
    if (index[1 + i] == 0)
      continue;
    len += snprintf(expr + len, sizeof expr - (size_t)len, "(int($%d) & %u) ? %d : ", bits,
                    (unsigned)cli_constraint_flag(i), index[1 + i]);
  }
  snprintf(expr + len, sizeof expr - (size_t)len, "%d)",
           index[CLASS_FEASIBLE] != 0 ? index[CLASS_FEASIBLE] : (int)n);
  gp_class_map(f, data, expr, cls, n);
}

static void plot_sweep(FILE *f, const char *data, void *ctx) {
  const sweep_job *j = ctx;
  const plot_value pv = plotted(j);
  int a = col_of(j, pv.col), feas = col_of(j, "feasible"), bits = col_of(j, "flag_bits");
  const unsigned invalid = SPARKY_FLAGS_INVALID;
  if (j->spec.naxes == 1) {
    fputs("set multiplot title 'sparky-dyn sweep'\n", f);
    gp_panel_margins(f, 0, 2, 0);
    axis_label(f, "xlabel", &j->cols[0]);
    fprintf(f, "set ylabel '%s'\nset title '%s (points: all constraints satisfied)'\n", pv.label,
            pv.what);
    if (solved(j) == 0.0) {
      gp_empty_panel(f, NO_SOLUTION, j->spec.axis[0].start, j->spec.axis[0].stop, 0, 0.0, 0.0);
    } else {
      fputs("plot ", f);
      gp_quote(f, data);
      fprintf(f,
              " using 1:((int($%d) & %u) ? 1/0 : $%d) with lines lw 2 title '%s', '' using "
              "1:($%d > 0 ? $%d : 1/0) with points pt 7 ps 0.6 title 'feasible'\n",
              bits, invalid, a, pv.label, feas, a);
    }
    gp_panel_margins(f, 1, 2, 0);
    fputs("set ylabel 'feasible (1 = yes)'\nset yrange [-0.1:1.1]\nset title 'feasibility'\nplot ",
          f);
    gp_quote(f, data);
    fprintf(f, " using 1:%d with steps lw 2 title 'feasible'\n", feas);
    fputs("unset multiplot\n", f);
    return;
  }
  fputs("set multiplot title 'sparky-dyn sweep'\nunset key\n", f);
  const cli_range *ax = j->spec.axis;
  gp_map_ranges(f, ax[0].start, ax[0].stop, ax[0].n, ax[1].start, ax[1].stop, ax[1].n);
  axis_label(f, "xlabel", &j->cols[0]);
  axis_label(f, "ylabel", &j->cols[1]);
  gp_panel_margins(f, 0, 2, 1);
  /* the label clear of the tick labels: gnuplot places it by its estimate
   * of their width, which a minus sign beats */
  fprintf(
      f,
      "set title '%s %s'\nset cblabel '%s' offset char 1.5,0\nset palette rgbformulae 33,13,10\n",
      pv.what, j->spec.accel_mode ? "[N*m]" : "a [m/s^2]", pv.label);
  if (solved(j) == 0.0) {
    /* the frame of the map beside it; the message short enough for it
     * (that map's key says why) */
    const double p0 = gp_map_pad(ax[0].start, ax[0].stop, ax[0].n);
    const double p1 = gp_map_pad(ax[1].start, ax[1].stop, ax[1].n);
    gp_empty_panel(f, NO_SOLUTION_MAP, fmin(ax[0].start, ax[0].stop) - p0,
                   fmax(ax[0].start, ax[0].stop) + p0, 1, fmin(ax[1].start, ax[1].stop) - p1,
                   fmax(ax[1].start, ax[1].stop) + p1);
    gp_map_ranges(f, ax[0].start, ax[0].stop, ax[0].n, ax[1].start, ax[1].stop, ax[1].n);
  } else {
    fputs("plot ", f);
    gp_quote(f, data);
    fprintf(f, " using 1:2:((int($%d) & %u) ? 1/0 : $%d) with image title '%s'\n", bits, invalid, a,
            pv.col);
  }
  gp_panel_margins(f, 1, 2, 1);
  fputs("set title \"feasible, or the first constraint\\nviolated (in the order of the flags)\"\n",
        f);
  plot_classes(j, f, data, bits);
  fputs("unset multiplot\n", f);
}

/* --stats: aggregate over the grid, no per-point output.  The value
 * summarised is a (the best: the largest feasible), or in the inverse mode
 * the torque (the best: the feasible one of least magnitude, the cheapest
 * way to reach the acceleration; the first in grid order among equals). */
typedef struct stats_acc {
  cli_tally *tally;
  int inverse;
  double points, feasible, invalid;
  double v_min, v_max, best_v;
  double best[2];
  int have_best;
} stats_acc;

static int better(const stats_acc *s, double v) {
  if (!s->have_best)
    return 1;
  return s->inverse ? fabs(v) < fabs(s->best_v) : v > s->best_v;
}

static int on_stat(const sweep_block *b, void *ctx) {
  stats_acc *s = ctx;
  sweep_tally_block(s->tally, b);
  for (size_t k = 0; k < b->n; ++k) {
    const sparky_state *st = &b->st[k];
    double v = s->inverse ? b->vals[k][2] : (double)st->a_mps2;
    s->points += 1.0;
    if ((st->flags & SPARKY_FLAGS_INVALID) != 0u) {
      s->invalid += 1.0;
      continue;
    }
    if (v < s->v_min)
      s->v_min = v;
    if (v > s->v_max)
      s->v_max = v;
    if (st->flags == 0u) {
      s->feasible += 1.0;
      if (better(s, v)) {
        s->best_v = v;
        s->best[0] = b->vals[k][0];
        s->best[1] = b->vals[k][1];
        s->have_best = 1;
      }
    }
  }
  return 0;
}

static int write_stats(FILE *f, cli_format fmt, void *ctx) {
  sweep_job *j = ctx;
  stats_acc s;
  memset(&s, 0, sizeof s);
  s.tally = &j->tally;
  cli_tally_init(&j->tally);
  s.inverse = j->spec.accel_mode;
  s.v_min = 1e300;
  s.v_max = -1e300;
  struct timespec t0, t1;
  cli_clock(&t0);
  if (sweep_run_blocks(&j->spec, &j->block, on_stat, &s) !=
      0) { /* on_stat never stops it; checked all the same */
    cli_error("sweep: --stats: internal error");
    return -1;
  }
  cli_clock(&t1);
  /* No valid point: no a_min / a_max; no feasible one: no best.  Blank
   * (empty in CSV, null in JSON), never a made-up 0 that reads as a result. */
  const char *no_range = s.points == s.invalid ? OUT_BLANK : NULL;
  const char *no_best = s.have_best ? NULL : OUT_BLANK;
  char n0[48], n1[48];
  snprintf(n0, sizeof n0, "best_%s", j->spec.axis[0].name);
  snprintf(n1, sizeof n1, "best_%s", j->spec.naxes > 1 ? j->spec.axis[1].name : "");
  const char *vunit = s.inverse ? "N*m" : "m/s^2";
  const out_col cols[9] = {{"points", "", 0},
                           {"feasible", "", 0},
                           {"invalid", "", 0},
                           {s.inverse ? "torque_min" : "a_min", vunit, 0},
                           {s.inverse ? "torque_max" : "a_max", vunit, 0},
                           {"best_feasible", "", 0},
                           {s.inverse ? "best_torque" : "best_a", vunit, 0},
                           {n0, j->cols[0].unit, 0},
                           {n1, j->spec.naxes > 1 ? j->cols[1].unit : "", 0}};
  out_cell cells[9] = {{s.points, NULL},    {s.feasible, NULL},   {s.invalid, NULL},
                       {s.v_min, no_range}, {s.v_max, no_range},  {s.have_best ? 1.0 : 0.0, NULL},
                       {s.best_v, no_best}, {s.best[0], no_best}, {s.best[1], no_best}};
  /* one best_ column per axis: a one-axis grid has no second one */
  size_t ncols = j->spec.naxes > 1 ? 9u : 8u;
  out_writer w;
  out_begin(&w, f, fmt, cols, ncols, 1);
  if (out_row(&w, cells) != 0 || out_end(&w) != 0) {
    return CLI_DATA_WRITE_ERROR;
  }
  if (j->c->verbose) {
    char note[256];
    fprintf(stderr, CLI_PROG ": sweep --stats: %s\n",
            cli_rate_text(note, sizeof note, s.points, "evaluations", cli_seconds(&t0, &t1), ""));
  }
  return 0;
}

/* --format npy is binary: never onto a terminal, whether stdout or a
 * terminal device named by -o (checked before anything is computed). */
static int npy_target_ok(const cli_common *c) {
  int tty = 0;
  const char *where = "standard output";
  if (c->output == NULL) {
    tty = isatty(STDOUT_FILENO);
  } else {
    struct stat sb;
    if (stat(c->output, &sb) == 0 && S_ISCHR(sb.st_mode)) {
      /* only opened to ask; O_NONBLOCK: a serial line must not wait for carrier */
      int fd = open(c->output, O_WRONLY | O_NOCTTY | O_NONBLOCK | O_CLOEXEC);
      if (fd >= 0) {
        tty = isatty(fd);
        (void)close(fd); /* nothing was written: nothing to lose */
      }
      where = c->output;
    }
  }
  if (tty) {
    cli_error(
        "sweep: --format npy is binary and %s is a terminal: give -o FILE or redirect the output",
        where);
    return CLI_USAGE;
  }
  return CLI_OK;
}

/* The axes and the options that fix what they vary: no quantity both
 * varied and fixed, no torque given where it is the result, no npy where
 * it cannot go.  *accel_axis: an axis is "accel". */
static int check_axes(const cli_common *c, const sweep_opts *o, int *accel_axis) {
  if (o->naxes == 0) {
    cli_error("sweep: give at least one --vary NAME=START:STOP:N");
    return CLI_USAGE;
  }
  *accel_axis = 0;
  for (size_t a = 0; a < o->naxes; ++a) {
    char axis[64];
    snprintf(axis, sizeof axis, "--vary %s", o->axis[a].name);
    if (cli_check_varied(c, o->axis[a].name, axis) != CLI_OK)
      return CLI_USAGE;
    *accel_axis |= strcmp(o->axis[a].name, "accel") == 0;
  }
  if (o->accel_given && *accel_axis) {
    cli_error(
        "sweep: --vary accel and --accel exclude each other (accel is either varied or fixed)");
    return CLI_USAGE;
  }
  if ((o->accel_given || *accel_axis) && c->torque_given) {
    cli_error("sweep: %s and --torque exclude each other (the torque is the result)",
              o->accel_given ? "--accel" : "--vary accel");
    return CLI_USAGE;
  }
  if (c->format == CLI_FMT_NPY) {
    if (o->stats) {
      cli_error("sweep: --stats writes one summary row: --format table, csv or json, not npy");
      return CLI_USAGE;
    }
    if (npy_target_ok(c) != CLI_OK)
      return CLI_USAGE;
  }
  return CLI_OK;
}

/* The grid of the command line, checked (sweep_check); its columns. */
static int prepare_job(sweep_job *j, const cli_common *c, const sweep_opts *o, int accel_axis) {
  memset(j, 0, sizeof *j);
  j->c = c;
  j->all = o->all;
  j->spec.p = c->params;
  j->spec.in = c->in;
  j->spec.dir = c->dir;
  j->spec.mode = c->mode;
  j->spec.naxes = o->naxes;
  memcpy(j->spec.axis, o->axis, sizeof o->axis);
  j->spec.accel_mode = o->accel_given || accel_axis;
  j->spec.accel_mps2 = o->accel_mps2;
  char err[512];
  if (sweep_check(&j->spec, err, sizeof err) != 0) {
    cli_error("sweep: %s", err);
    return CLI_USAGE;
  }
  build_columns(j);
  j->total = sweep_points(&j->spec);
  j->progress = !c->quiet && isatty(STDERR_FILENO) && j->total > 1e6;
  return CLI_OK;
}

int cmd_sweep(int argc, char **argv) {
  sweep_opts o;
  memset(&o, 0, sizeof o);
  cli_common c;
  memset(&c, 0, sizeof c);
  int rc = cli_common_parse(argc, argv, CLI_OPT_ALL | CLI_OPT_NPY, extras, on_opt, &o, &c);
  if (rc != CLI_OK) {
    return rc;
  }
  if (c.help) {
    usage(stdout);
    return CLI_OK;
  }
  int accel_axis = 0;
  if (check_axes(&c, &o, &accel_axis) != CLI_OK) {
    return CLI_USAGE;
  }
  static sweep_job j; /* large; one per process */
  if (prepare_job(&j, &c, &o, accel_axis) != CLI_OK) {
    j.c = NULL;
    return CLI_USAGE;
  }
  if (o.stats) {
    if (c.plot != NULL || c.gnuplot != NULL) {
      cli_error("sweep: --stats makes no plot (drop --plot/--gnuplot)");
      j.c = NULL;
      return CLI_USAGE;
    }
    rc = cli_emit(&c, write_stats, &j, NULL, NULL);
  } else {
    rc = cli_emit(&c, write_sweep, &j, plot_sweep, &j);
  }
  if (rc == CLI_OK && !c.quiet) {
    /* every violation on the grid is said: a CSV of thousands of rows hides
     * its flags column */
    const char *names[2] = {j.spec.axis[0].name, j.spec.axis[1].name};
    /* a failed write to stderr has nowhere to be reported */
    (void)cli_tally_report(stderr, &j.tally, "sweep", j.spec.mode, names, j.spec.naxes);
  }
  j.c = NULL; /* c lives in this frame; the static j outlives it */
  return rc;
}
