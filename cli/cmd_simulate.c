/* cmd_simulate.c - `sparky-dyn simulate`: forward motion with CVODE. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "cli.h"
#include "fmt_shortest.h"
#include "gnuplot.h"
#include "outpaths.h"
#include "output.h"
#include "paramfile.h"
#include "parse.h"
#include "profile.h"
#include "progress.h"
#include "sim.h"
#include "sim_closed.h"
#include "sim_full.h"
#include "sim_report.h"
#include "statecols.h"

enum {
  O_X0 = 1,
  O_V0,
  O_DURATION,
  O_DT_OUT,
  O_PROFILE,
  O_TRACK,
  O_TRACK_PROFILE,
  O_GAIN,
  O_RTOL,
  O_ATOL,
  O_ON_VIOLATION,
  O_MAX_EVENTS
};

/* Largest --max-events. */
#define SIM_MAX_EVENTS_LIMIT 100000000L

static const cli_extra_opt extras[] = {{"x0", 1, O_X0, 0},
                                       {"v0", 1, O_V0, 0},
                                       {"duration", 1, O_DURATION, 0},
                                       {"dt-out", 1, O_DT_OUT, 0},
                                       {"profile", 1, O_PROFILE, 0},
                                       {"track-velocity", 1, O_TRACK, 0},
                                       {"track-profile", 1, O_TRACK_PROFILE, 0},
                                       {"gain", 1, O_GAIN, 0},
                                       {"rtol", 1, O_RTOL, 0},
                                       {"atol", 1, O_ATOL, 0},
                                       {"on-violation", 1, O_ON_VIOLATION, 0},
                                       {"max-events", 1, O_MAX_EVENTS, 0},
                                       {"model", 1, SIM_FULL_O_MODEL, 0},
                                       {"wheel-inertia", 1, SIM_FULL_O_JW, 0},
                                       {"torso-inertia", 1, SIM_FULL_O_I2, 0},
                                       {"restitution", 1, SIM_FULL_O_RESTITUTION, 0},
                                       {"compare", 0, SIM_FULL_O_COMPARE, 0},
                                       {"controller", 1, SIM_CLOSED_O_CONTROLLER, 0},
                                       {"ctrl-delay", 1, SIM_CLOSED_O_DELAY, 0},
                                       {"imu-noise", 1, SIM_CLOSED_O_NOISE, 0},
                                       {"seed", 1, SIM_CLOSED_O_SEED, 0},
                                       {"ctrl-velocity", 1, SIM_CLOSED_O_VELOCITY, 0},
                                       {"ctrl-stop-at", 1, SIM_CLOSED_O_STOP_AT, 0},
                                       {"phi-rate0", 1, SIM_FULL_O_INIT + SFI_PHI_RATE, 0},
                                       {"wheel-slip0", 1, SIM_FULL_O_INIT + SFI_WHEEL_SLIP, 0},
                                       {"wheel-angle0", 1, SIM_FULL_O_INIT + SFI_WHEEL_ANG, 0},
                                       {"gap0", 1, SIM_FULL_O_INIT + SFI_GAP, 0},
                                       {"box-tilt0", 1, SIM_FULL_O_INIT + SFI_TILT, 0},
                                       {"box-tilt-rate0", 1, SIM_FULL_O_INIT + SFI_TILT_RATE, 0},
                                       {"box-v0", 1, SIM_FULL_O_INIT + SFI_BOX_V, 0},
                                       {"box-y0", 1, SIM_FULL_O_INIT + SFI_BOX_Y, 0},
                                       {"ctrl-scenario", 1, SIM_CLOSED_O_SCENARIO, 0},
                                       {"ctrl-box-mass", 1, SIM_CLOSED_O_CTRL_MASS, 0},
                                       {"ctrl-mu3", 1, SIM_CLOSED_O_CTRL_MU3, 0},
                                       {"ctrl-precision", 1, SIM_CLOSED_O_PRECISION, 0},
                                       {NULL, 0, 0, 0}};

static void usage(FILE *f) {
  fputs("Usage: " CLI_PROG " simulate [options]\n"
        "Integrate the motion of robot and object (moving together) with SUNDIALS CVODE,\n"
        "with Coulomb and static friction and events found by root finding.\n\n"
        "Simulation:\n"
        "  --x0 M               initial position (default 0)\n"
        "  --v0 M/S             initial velocity (default 0)\n"
        "  --duration S         simulated time (default 2)\n"
        "  --dt-out S           sample spacing (default 0.01)\n"
        "  --profile FILE       inputs from a CSV t,torque,theta,phi (linear interpolation;\n"
        "                       at most 512 MiB, 1e7 knots; held from t = 0 to the first\n"
        "                       knot and from the last to --duration, said on stderr; a\n"
        "                       first knot at or after --duration is an error)\n"
        "  --track-velocity V   velocity controller: torque from the inverse dynamics,\n"
        "                       clamped into the feasible torque range\n"
        "  --track-profile FILE the same controller on a planned motion, a CSV\n"
        "                       t,v,theta,phi (v in m/s, |v| <= 1e6): the reference v\n"
        "                       and the angles interpolated linearly, the segment's slope\n"
        "                       fed forward, a_cmd = dv_ref/dt + K (v_ref - v); limits as\n"
        "                       --profile; start at --v0 = the first v to follow it exactly;\n"
        "                       a box within rtol x the plan's top speed + atol of rest\n"
        "                       stops where the plan rests at a knot (v 0)\n"
        "  --gain K             controller gain, a_cmd = K (V - v) (1/s, default 5; with\n"
        "                       --track-profile a_cmd = dv_ref/dt + K (v_ref - v);\n"
        "                       only with --track-velocity or --track-profile)\n"
        "  --rtol R, --atol A   CVODE tolerances (default 1e-10, 1e-12; rtol in [1e-14, 1),\n"
        "                       atol >= 1e-30)\n"
        "  --on-violation W     at a constraint violation: continue (the default), stop\n"
        "                       (end the run there, exit 0) or fail (end it there, exit 3);\n"
        "                       the rows up to the violation are written either way\n"
        "  --max-events N       give up after N events (1 to 100000000, in digits;\n"
        "                       default 10000)\n",
        f);
  sim_full_usage(f);
  sim_closed_usage(f);
  fputs("\n"
        "Inputs are constant (--theta --phi --torque) unless --profile or --track-profile\n"
        "(which exclude --theta --phi --torque) or --track-velocity (which excludes\n"
        "--torque).  Columns: t,x,v,a,N_x,...,margin_wellposed (as eval), torque,theta,\n"
        "phi, v_ref (with a controller: the reference velocity), direction, event.\n"
        "Event rows repeat the state at the event time with `event` set to its kind\n"
        "(start stop reverse jam floor contact contact_dir tip_front tip_back slip\n"
        "torque saturation, and NAME_cleared when a violation ends); regular rows have\n"
        "event none.  With -v each event is also noted on stderr.\n"
        "A progress bar (simulated time, then rows written) is drawn on stderr when it is\n"
        "a terminal and the run has more than 100000 rows (--duration / --dt-out); not\n"
        "with -q, nor while the rows go to that terminal; it is erased when done.\n\n"
        "Unless -q, stderr says what the user must know of the run: one line per\n"
        "violated constraint (from when to when, the worst margin with its unit, what it\n"
        "means physically), and with a controller when it saturated or found no feasible\n"
        "torque, with its final and largest tracking error.  The plot's first panel\n"
        "labels each event dot with its kind (at most 24, in three rows; the title says\n"
        "how many of how many when some are left out), its last panel shows the\n"
        "violated constraints over time.\n\n"
        "A direction with no physical solution (ill_posed: friction jamming) is refused\n"
        "at t = 0 only if the run starts in it (exit 2).  When the motion reaches one\n"
        "(it must slide in a jammed direction), the run ends there with the event jam\n"
        "and a line on stderr (also with -q); the rows up to it are written.\n"
        "Exit status: 0 ok (also when a constraint is violated: see stderr and the\n"
        "flags), 1 runtime failure, 2 usage error or bad input, 3 --on-violation fail\n"
        "ended the run at a violation (the rows up to it are written),\n"
        "4 the motion jammed (no physical solution to continue; the rows up to the jam\n"
        "are written), 5 (--model full) an end of the model: the bodies reached what it\n"
        "does not model (the event end_*; the rows up to it are written).\n\n",
        f);
  cli_print_common_help(f, CLI_OPT_INPUT | CLI_OPT_MODE | CLI_OPT_PLOT);
}

typedef struct sim_opts {
  sim_config cfg;
  const char *profile_path;
  const char *track_profile_path;
  int track;
  int gain_given;
  int fail_on_violation;  /**< --on-violation fail: exit CLI_VIOLATION at a violation */
  sim_full_opts full;     /**< --model and the full model's body parameters */
  sim_closed_opts closed; /**< --controller and the closed loop's options */
} sim_opts;

static int num(const char *opt, const char *arg, double *out) {
  return cli_number_option("simulate", opt, arg, out);
}

static int on_opt(int code, const char *arg, void *ctx) {
  sim_opts *o = ctx;
  sim_config *c = &o->cfg;
  switch (code) {
  case O_X0: return num("x0", arg, &c->x0_m);
  case O_V0: return num("v0", arg, &c->v0_mps);
  case O_DURATION: return num("duration", arg, &c->duration_s);
  case O_DT_OUT: return num("dt-out", arg, &c->dt_out_s);
  case O_PROFILE: o->profile_path = arg; return CLI_OK;
  case O_TRACK: o->track = 1; return num("track-velocity", arg, &c->v_ref_mps);
  case O_TRACK_PROFILE: o->track_profile_path = arg; return CLI_OK;
  case O_GAIN: o->gain_given = 1; return num("gain", arg, &c->gain_per_s);
  case O_RTOL: return num("rtol", arg, &c->rtol);
  case O_ATOL: return num("atol", arg, &c->atol);
  case O_ON_VIOLATION:
    o->fail_on_violation = strcmp(arg, "fail") == 0;
    if (strcmp(arg, "stop") == 0 || o->fail_on_violation) {
      c->stop_on_violation = 1;
    } else if (strcmp(arg, "continue") == 0) {
      c->stop_on_violation = 0;
    } else {
      cli_error("simulate: --on-violation: '%s' is not continue, stop or fail", arg);
      return CLI_USAGE;
    }
    return CLI_OK;
  case O_MAX_EVENTS:
    if (cli_parse_count(arg, SIM_MAX_EVENTS_LIMIT, &c->max_events) != 0) {
      /* the bound as the parser takes it: digits, not 1e8 */
      cli_error("simulate: --max-events: '%s' is not a whole number from 1 to %ld (in digits)", arg,
                SIM_MAX_EVENTS_LIMIT);
      return CLI_USAGE;
    }
    return CLI_OK;
  default:
    if (code >= SIM_CLOSED_O_CONTROLLER)
      return sim_closed_option(code, arg, &o->closed);
    return code >= SIM_FULL_O_MODEL ? sim_full_option(code, arg, &o->full) : CLI_USAGE;
  }
}

/* Compact record of one row; the state is recomputed when writing. */
typedef struct row {
  double t, x, v;
  double v_ref;
  sparky_input in;
  int dir;
  const char *event;
} row;

typedef struct sim_job {
  const cli_common *c;
  const sim_config *cfg;
  int tracking; /* a controller: the v_ref column */
  row *rows;
  size_t n, cap;
  int too_many;
  sim_report report;
  int progress;     /* a bar wanted: not --quiet, a long run */
  cli_progress bar; /* simulated time, then rows written */
} sim_job;

#define MAX_ROWS 20000000u

/* Runs of more rows than this draw a progress bar on a terminal: shorter
 * ones take well under a second. */
#define PROGRESS_MIN_ROWS 1e5

static int sink(const sim_sample *s, void *ctx) {
  sim_job *j = ctx;
  sim_report_add(&j->report, s);
  if (s->event != NULL && j->c->verbose) {
    cli_progress_clear(&j->bar); /* the note on a line of its own */
    fprintf(stderr,
            CLI_PROG ": simulate: t=%.9g s: event %s (x=%.6g m, v=%.6g m/s, direction %s)\n",
            s->t_s, s->event, s->x_m, s->v_mps, cli_direction_name(s->dir));
  }
  if (j->n == j->cap) {
    size_t ncap = j->cap == 0 ? 1024 : 2 * j->cap;
    row *q = ncap <= MAX_ROWS ? realloc(j->rows, ncap * sizeof *q) : NULL;
    if (q == NULL) {
      j->too_many = 1;
      return -1;
    }
    j->rows = q;
    j->cap = ncap;
  }
  j->rows[j->n++] = (row){s->t_s, s->x_m, s->v_mps, s->v_ref_mps, s->in, (int)s->dir, s->event};
  cli_progress_update(&j->bar, s->t_s);
  return 0;
}

/* Most columns: t, x, v, the state, torque, theta, phi, v_ref, direction, event. */
#define NCOLS (3 + CLI_STATE_NCOLS + 6)
#define C_INPUTS (3 + CLI_STATE_NCOLS) /* torque, theta, phi */

/* The columns in order (v_ref only with a controller); returns the count. */
static int columns(int tracking, out_col *cols) {
  int n = 0;
  cols[n++] = (out_col){"t", "s", 0};
  cols[n++] = (out_col){"x", "m", 0};
  cols[n++] = (out_col){"v", "m/s", 0};
  memcpy(cols + n, cli_state_cols, sizeof cli_state_cols);
  n += CLI_STATE_NCOLS;
  cols[n++] = (out_col){"torque", "N*m", 0};
  cols[n++] = (out_col){"theta", "rad", 0};
  cols[n++] = (out_col){"phi", "rad", 0};
  if (tracking)
    cols[n++] = (out_col){"v_ref", "m/s", 0};
  cols[n++] = (out_col){"direction", "", 1};
  cols[n++] = (out_col){"event", "", 1};
  return n;
}

/* Column of name as gnuplot counts (from 1), 0 when there is none. */
static int col_index(int tracking, const char *name) {
  out_col cols[NCOLS];
  int n = columns(tracking, cols);
  for (int i = 0; i < n; ++i) {
    if (strcmp(cols[i].name, name) == 0)
      return i + 1;
  }
  return 0;
}

static int write_rows(sim_job *j, FILE *f, cli_format fmt) {
  out_col cols[NCOLS];
  int ncols = columns(j->tracking, cols);
  out_writer w;
  out_begin(&w, f, fmt, cols, (size_t)ncols, 0);
  for (size_t i = 0; i < j->n; ++i) {
    const row *r = &j->rows[i];
    sparky_state st;
    (void)sparky_forward(&j->cfg->p, &r->in, (sparky_direction)r->dir, j->cfg->mode,
                         &st); /* flags: st.flags */
    out_cell cells[NCOLS];
    char flagbuf[512];
    cells[0] = (out_cell){r->t, NULL};
    cells[1] = (out_cell){r->x, NULL};
    cells[2] = (out_cell){r->v, NULL};
    cli_state_cells(&st, cells + 3, flagbuf, sizeof flagbuf);
    int k = C_INPUTS;
    cells[k++] = (out_cell){(double)r->in.torque_Nm, NULL};
    cells[k++] = (out_cell){(double)r->in.theta_rad, NULL};
    cells[k++] = (out_cell){(double)r->in.phi_rad, NULL};
    if (j->tracking)
      cells[k++] = (out_cell){r->v_ref, NULL};
    cells[k++] = (out_cell){0.0, cli_direction_name((sparky_direction)r->dir)};
    cells[k] = (out_cell){0.0, r->event != NULL ? r->event : "none"};
    if (out_row(&w, cells) != 0) {
      cli_progress_end(&j->bar);
      cli_error("simulate: internal error: a non-finite number at t = %.9g s", r->t);
      return -1;
    }
    cli_progress_update(&j->bar, (double)i);
  }
  if (out_end(&w) != 0) {
    return CLI_DATA_WRITE_ERROR;
  }
  return 0;
}

/* Writing the rows of a long run can take longer than computing them: its
 * own bar. */
static int write_sim(FILE *f, cli_format fmt, void *ctx) {
  sim_job *j = ctx;
  cli_progress_begin(&j->bar, "simulate (writing)", (double)j->n, j->progress, f);
  int rc = write_rows(j, f, fmt);
  cli_progress_end(&j->bar);
  return rc;
}

/* The last panel: a bar for each constraint over the times its flag is set
 * (flag_bits), one row per constraint the run violated; a frame saying so
 * when it violated none. */
static void plot_violations(FILE *f, const char *data, const sim_job *j) {
  const int tr = j->tracking;
  const int t = col_index(tr, "t"), fb = col_index(tr, "flag_bits");
  const unsigned seen = sim_report_violated(&j->report) & ~(1u << SIM_V_SATURATION);
  fputs("set offsets 0, 0, 0, 0\nset title 'violated constraints (bars: while violated)'\nunset "
        "ylabel\n",
        f);
  if (seen == 0u) {
    gp_empty_panel(f, "no constraint violated", j->report.t0_s, j->report.t_last_s, 0, 0.0, 0.0);
    return;
  }
  int rows = 0;
  fputs("set ytics (", f);
  for (int i = 0; i < SIM_V_COUNT; ++i) {
    if ((seen & (1u << i)) == 0u)
      continue;
    fprintf(f, "%s'%s' %d", rows == 0 ? "" : ", ", cli_constraint_name(i), rows + 1);
    ++rows;
  }
  fprintf(f, ") noenhanced\nset yrange [0.5:%d.5]\nplot ", rows);
  rows = 0;
  for (int i = 0; i < SIM_V_COUNT; ++i) {
    if ((seen & (1u << i)) == 0u)
      continue;
    if (rows == 0) {
      gp_quote(f, data);
    } else {
      fputs(", ''", f);
    }
    ++rows;
    fprintf(f,
            " using %d:((int(column(%d)) & %u) != 0 ? %d : 1/0) every ::1 with lines lw 8 notitle",
            t, fb, cli_constraint_flag(i), rows);
  }
  fputc('\n', f);
}

/* The event labels of the first panel: in EV_LANES rows of text above the
 * curves, each label in the lowest row where it does not run into the one
 * before it.  A label that finds no free row, and every one past
 * EV_MAX_LABELS, is left out (counted in the title): hundreds of events
 * (chattering) would otherwise be a black smear. */
#define EV_LANES 3
#define EV_MAX_LABELS 24
/* Share of the panel's height kept for the labels' rows. */
#define EV_BAND 0.42
/* A label's width as a share of the panel's width: per character, and the
 * gap to the next label (sans 8 on the 690-pixel-wide frame). */
#define EV_CHAR_W (5.5 / 690.0)
#define EV_GAP_W (14.0 / 690.0)

typedef struct ev_layout {
  int *lane;     /* per event, in order: its row, 1..EV_LANES (negative: the
                    label ends at the event), or 0: none */
  long n;        /* events up to the last labelled one */
  long events;   /* events in all */
  long labelled; /* labels drawn */
} ev_layout;

static void ev_place(const sim_job *j, ev_layout *L) {
  memset(L, 0, sizeof *L);
  for (size_t i = 0; i < j->n; ++i)
    L->events += j->rows[i].event != NULL;
  if (L->events == 0)
    return;
  L->lane = calloc((size_t)L->events, sizeof *L->lane);
  if (L->lane == NULL)
    return; /* no labels: the dots are drawn all the same */
  const double span =
      j->report.t_last_s > j->report.t0_s ? j->report.t_last_s - j->report.t0_s : 1.0;
  double free_from[EV_LANES];
  for (int k = 0; k < EV_LANES; ++k)
    free_from[k] = -HUGE_VAL;
  long e = 0;
  for (size_t i = 0; i < j->n; ++i) {
    const row *r = &j->rows[i];
    if (r->event == NULL)
      continue;
    ++e;
    const double w = span * ((double)strlen(r->event) * EV_CHAR_W + EV_GAP_W);
    const int right = r->t + w > j->report.t_last_s; /* drawn ending at r->t */
    for (int k = 0; k < EV_LANES && L->labelled < EV_MAX_LABELS; ++k) {
      if ((right ? r->t - w : r->t) < free_from[k])
        continue;
      free_from[k] = right ? r->t + span * EV_GAP_W : r->t + w;
      L->lane[e - 1] = right ? -(k + 1) : k + 1;
      L->labelled++;
      L->n = e;
      break;
    }
  }
}

/* A range [*lo, *hi] over the values with 8 % to spare each side and, with
 * band, EV_BAND of the height above them for the event labels. */
static void pad_range(double *lo, double *hi, int band) {
  const double pad = *hi > *lo ? 0.08 * (*hi - *lo) : fmax(0.05 * fabs(*hi), 0.05);
  *lo -= pad;
  *hi += pad;
  if (band)
    *hi += (*hi - *lo) * EV_BAND / (1.0 - EV_BAND);
}

/* The velocity axis over v and v_ref with 8 % to spare each side, so that a
 * reference held at the extreme is not drawn on the border (gnuplot's
 * offsets do not apply to the second axis); the position axis likewise when
 * the event labels need room above the curves. */
static void velocity_range(FILE *f, const sim_job *j, int band) {
  double lo = HUGE_VAL, hi = -HUGE_VAL, xlo = HUGE_VAL, xhi = -HUGE_VAL;
  for (size_t i = 0; i < j->n; ++i) {
    const double v[2] = {j->rows[i].v, j->tracking ? j->rows[i].v_ref : j->rows[i].v};
    lo = fmin(lo, fmin(v[0], v[1]));
    hi = fmax(hi, fmax(v[0], v[1]));
    xlo = fmin(xlo, j->rows[i].x);
    xhi = fmax(xhi, j->rows[i].x);
  }
  if (j->n == 0)
    return;
  pad_range(&lo, &hi, band);
  fprintf(f, "set y2range [%.17g:%.17g]\n", lo, hi);
  if (band) {
    pad_range(&xlo, &xhi, band);
    fprintf(f, "set yrange [%.17g:%.17g]\n", xlo, xhi);
    /* the rows' centres, from the top, in the position axis */
    fprintf(f, "evy(k) = %.17g - (k - 0.5) * %.17g\n", xhi, (xhi - xlo) * EV_BAND / EV_LANES);
  }
}

/* The labels from the event column: gnuplot counts the event rows as it
 * reads them and looks up each one's row in evlane (0: not labelled), with a
 * dotted line from the event's dot up to its label. */
static void declare_event_lanes(FILE *f, const ev_layout *L) {
  fprintf(f, "array evlane[%ld] = [", L->n);
  for (long i = 0; i < L->n; ++i)
    fprintf(f, "%s%d", i > 0 ? ", " : "", L->lane[i]);
  fputs("]\nevk = 0\nevj = 0\nevr = 0\n", f);
}

/* "the next event row, if it is labelled and test holds: ": counter
 * counts the event rows as gnuplot reads them (one per plot element). */
static void ev_when(FILE *f, int ev, const char *counter, long n, const char *test) {
  fprintf(f, "strcol(%d) ne 'none' ? (%s = %s + 1, %s <= %ld && evlane[%s] %s ? ", ev, counter,
          counter, counter, n, counter, test);
}

static void plot_event_labels(FILE *f, const ev_layout *L, int t, int x, int ev) {
  fprintf(f, ", '' every ::1 using %d:%d:(0):(", t, x);
  ev_when(f, ev, "evj", L->n, "!= 0");
  fprintf(
      f,
      "evy(abs(evlane[evj])) - $%d : 1/0) : 1/0) with vectors nohead dt 3 lc rgb '#a0a0a0' notitle",
      x);
  /* a label that would run past the end of the time axis ends at its event */
  static const char *const side[2][3] = {{"evk", "> 0", "left offset char 0.3,0"},
                                         {"evr", "< 0", "right offset char -0.3,0"}};
  for (int s = 0; s < 2; ++s) {
    fprintf(f, ", '' every ::1 using %d:(", t);
    ev_when(f, ev, side[s][0], L->n, side[s][1]);
    fprintf(f,
            "evy(abs(evlane[%s])) : 1/0) : 1/0):(strcol(%d)) with labels %s font ',8' noenhanced "
            "notitle",
            side[s][0], ev, side[s][2]);
  }
}

static void plot_sim(FILE *f, const char *data, void *ctx) {
  const sim_job *j = ctx;
  const int tr = j->tracking;
  int t = col_index(tr, "t"), x = col_index(tr, "x"), v = col_index(tr, "v"),
      a = col_index(tr, "a");
  int T = col_index(tr, "torque"), ev = col_index(tr, "event"), vref = col_index(tr, "v_ref");
  int flx = col_index(tr, "F_Lx"), fly = col_index(tr, "F_Ly"), fox = col_index(tr, "F_Ox"),
      foy = col_index(tr, "F_Oy");
  /* Fixed margins: the panels' time axes line up whatever their tic labels
   * and keys; the offsets keep a line at an axis' extreme (v_ref held)
   * off the border. */
  fputs("set multiplot layout 4,1 title 'sparky-dyn simulate'\n"
        "set lmargin at screen 0.09\nset rmargin at screen 0.78\n"
        "set offsets 0, 0, graph 0.08, graph 0.08\n",
        f);
  fputs("set xlabel 't [s]'\nset ylabel 'x [m]'\nset y2label 'v [m/s]'\nset y2tics\nset ytics "
        "nomirror\n",
        f);
  ev_layout L;
  ev_place(j, &L);
  velocity_range(f, j, L.labelled > 0);
  fputs("set title 'position and velocity (points: events", f);
  if (L.labelled < L.events)
    fprintf(f, "; %ld of %ld labelled, the rest in the event column", L.labelled, L.events);
  fputs(")' noenhanced\n", f);
  if (L.labelled > 0)
    declare_event_lanes(f, &L);
  fputs("plot ", f);
  gp_quote(f, data);
  fprintf(f,
          " using %d:%d every ::1 with lines lw 2 title 'x [m]', '' using %d:%d axes x1y2 with "
          "lines lw 2 title 'v [m/s]', "
          "'' using %d:(strcol(%d) ne 'none' ? $%d : 1/0) with points pt 7 ps 1 title 'event'",
          t, x, t, v, t, ev, x);
  if (vref > 0) {
    fprintf(f, ", '' using %d:%d axes x1y2 with lines lw 1 dt 2 title 'v_{ref} [m/s]'", t, vref);
  }
  if (L.labelled > 0)
    plot_event_labels(f, &L, t, x, ev);
  free(L.lane);
  fputc('\n', f);
  fputs("set autoscale y\n", f); /* the labels' room is the first panel's only */
  fputs("set autoscale y2\nset ylabel 'a [m/s^2]'\nset y2label 'torque [N m]'\nset title "
        "'acceleration and motor "
        "torque'\nplot ",
        f);
  gp_quote(f, data);
  fprintf(f,
          " using %d:%d with lines lw 2 title 'a [m/s^2]', '' using %d:%d axes x1y2 with lines lw "
          "2 title 'torque [N m]'\n",
          t, a, t, T);
  fputs("unset y2tics\nunset y2label\nset ytics mirror\nset ylabel 'force [N]'\nset title 'contact "
        "forces'\nplot ",
        f);
  gp_quote(f, data);
  fprintf(f,
          " using %d:%d with lines title 'F_{Lx}', '' using %d:%d with lines title 'F_{Ly}', "
          "'' using %d:%d with lines title 'F_{Ox}', '' using %d:%d with lines title 'F_{Oy}'\n",
          t, flx, t, fly, t, fox, t, foy);
  plot_violations(f, data, j);
  fputs("unset multiplot\n", f);
}

/* The profile's span against --duration.  The run starts at t = 0 and ends
 * at --duration; before the first knot and after the last the inputs (a
 * velocity profile's v, theta and phi) are held at that knot's values.  A
 * profile that starts at or after the end is never reached: refused. */
static int check_profile_span(const char *opt, const char *path, const cli_profile *p,
                              double duration_s) {
  /* a duration that is not positive is refused by sim_run itself */
  if (duration_s > 0.0 && p->t_s[0] >= duration_s) {
    char b0[FMT_SHORTEST_BUF], b1[FMT_SHORTEST_BUF];
    cli_error("simulate: %s %s: its first knot is at t = %s s, at or after --duration %s s: the "
              "run would end before the profile starts",
              opt, path, fmt_num(b0, p->t_s[0]), fmt_num(b1, duration_s));
    return CLI_USAGE;
  }
  return CLI_OK;
}

/* After a run (not with -q): a note when it started before the profile,
 * ended before its last knot or went on past it, as check_profile_span
 * describes: a user reading the file would expect the run to follow it
 * from start to end.  A run stopped at a violation is said to end there
 * instead (the notes on its end would not hold). */
static void note_profile_span(const char *opt, const cli_profile *p, double duration_s,
                              int stopped) {
  char b0[FMT_SHORTEST_BUF], b1[FMT_SHORTEST_BUF];
  const double first = p->t_s[0], last = p->t_s[p->n - 1];
  const char *what = p->kind == CLI_PROFILE_VELOCITY ? "v, theta and phi" : "torque, theta and phi";
  if (first > 0.0) {
    fprintf(stderr,
            CLI_PROG ": simulate: the %s starts at t = %s s (its first knot): until then its first "
                     "knot's %s are held from t = 0\n",
            opt, fmt_num(b0, first), what);
  }
  if (stopped) {
    return;
  }
  if (last > duration_s) {
    fprintf(stderr,
            CLI_PROG ": simulate: --duration %s s ends the run before the %s's last knot (t = %s "
                     "s): the knots after %s s are not used\n",
            fmt_num(b0, duration_s), opt, fmt_num(b1, last), b0);
  } else if (last < duration_s) {
    fprintf(stderr,
            CLI_PROG ": simulate: the %s ends at t = %s s (its last knot): from there to "
                     "--duration %s s its last knot's %s are held\n",
            opt, fmt_num(b0, last), fmt_num(b1, duration_s), what);
  }
}

/* The sources of the inputs exclude each other: each check names the pair. */
static int check_input_sources(const sim_opts *o, const cli_common *c) {
  const int tracking = o->track || o->track_profile_path != NULL;
  if (o->track && o->profile_path != NULL) {
    cli_error("simulate: --profile and --track-velocity exclude each other");
    return CLI_USAGE;
  }
  if (o->track_profile_path != NULL && (o->track || o->profile_path != NULL)) {
    cli_error("simulate: --track-profile and %s exclude each other (one source of inputs)",
              o->track ? "--track-velocity" : "--profile");
    return CLI_USAGE;
  }
  if (o->gain_given && !tracking) {
    /* the gain belongs to the velocity controller: without it, it would be
     * silently ignored */
    cli_error("simulate: --gain needs --track-velocity or --track-profile (it is the velocity "
              "controller's gain)");
    return CLI_USAGE;
  }
  if (o->track && c->torque_given) {
    cli_error("simulate: --torque and --track-velocity exclude each other (the controller sets the "
              "torque)");
    return CLI_USAGE;
  }
  const char *given = c->theta_given ? "theta" : c->phi_given ? "phi" : "torque";
  if (o->profile_path != NULL && (c->theta_given || c->phi_given || c->torque_given)) {
    cli_error(
        "simulate: --%s and --profile exclude each other (the profile gives torque, theta and phi)",
        given);
    return CLI_USAGE;
  }
  if (o->track_profile_path != NULL && (c->theta_given || c->phi_given || c->torque_given)) {
    cli_error("simulate: --%s and --track-profile exclude each other (the profile gives theta and "
              "phi, the "
              "controller the torque)",
              given);
    return CLI_USAGE;
  }
  if (o->profile_path != NULL && cli_check_input(c, "--profile", o->profile_path) != CLI_OK) {
    return CLI_USAGE;
  }
  if (o->track_profile_path != NULL &&
      cli_check_input(c, "--track-profile", o->track_profile_path) != CLI_OK) {
    return CLI_USAGE;
  }
  return CLI_OK;
}

/* The profile of --profile or --track-profile, if one is given, loaded into
 * prof and set as the run's source (else --track-velocity's, or the constant
 * torque's). */
static int load_input_source(sim_opts *o, cli_profile *prof, char *err, size_t err_size) {
  const char *prof_path = o->profile_path != NULL ? o->profile_path : o->track_profile_path;
  if (prof_path == NULL) {
    if (o->track)
      o->cfg.source = SIM_TRACK;
    return CLI_OK;
  }
  const char *prof_opt = o->profile_path != NULL ? "--profile" : "--track-profile";
  cli_profile_kind kind = o->profile_path != NULL ? CLI_PROFILE_TORQUE : CLI_PROFILE_VELOCITY;
  if (cli_profile_load_kind(prof_path, kind, prof, err, err_size) != 0) {
    cli_error("simulate: %s", err);
    return CLI_USAGE;
  }
  if (check_profile_span(prof_opt, prof_path, prof, o->cfg.duration_s) != CLI_OK) {
    return CLI_USAGE;
  }
  o->cfg.source = kind == CLI_PROFILE_TORQUE ? SIM_PROFILE : SIM_TRACK_PROFILE;
  o->cfg.profile = prof;
  return CLI_OK;
}

/* The full model's options and --set keys, refused without --model full
 * (they would otherwise be silently ignored). */
static int check_full_only(const sim_opts *o, const cli_common *c, char *err, size_t err_size) {
  if (o->full.full)
    return CLI_OK;
  for (size_t i = 0; i < c->nsets; ++i) {
    cli_body_set unused;
    memset(&unused, 0, sizeof unused);
    if (cli_params_set_body(&unused, c->sets[i], err, err_size) == 1) {
      cli_error("simulate: --set %s: the body keys J_w, I2 and restitution need --model full",
                c->sets[i]);
      return CLI_USAGE;
    }
  }
  if (o->full.body_given || o->full.compare) {
    cli_error("simulate: --wheel-inertia, --torso-inertia, --restitution and --compare need "
              "--model full");
    return CLI_USAGE;
  }
  for (int k = 0; k < SFI_COUNT; ++k) {
    if (o->full.init.given[k]) {
      cli_error("simulate: --%s needs --model full (the quasi-static model's only state is --x0 "
                "--v0: robot and box move together)",
                sim_full_init_names[k]);
      return CLI_USAGE;
    }
  }
  return CLI_OK;
}

/* The closed loop's options belong to --controller, and it to --model full. */
static int check_closed_only(const sim_opts *o) {
  if ((o->closed.controller != NULL || o->closed.any) &&
      (!o->full.full || o->closed.controller == NULL)) {
    cli_error("simulate: --controller needs --model full, and --ctrl-delay, --imu-noise, --seed, "
              "--ctrl-velocity, --ctrl-stop-at need --controller");
    return CLI_USAGE;
  }
  return CLI_OK;
}

static int run_full(sim_opts *o, cli_common *c) {
  int stopped = 0;
  o->full.fail_on_violation = o->fail_on_violation;
  int rc = sim_full_command(c, &o->cfg, &o->full, &stopped);
  if (rc != CLI_USAGE && rc != CLI_RUNTIME && !c->quiet && o->cfg.profile != NULL)
    note_profile_span(o->profile_path != NULL ? "--profile" : "--track-profile", o->cfg.profile,
                      o->cfg.duration_s, stopped || rc == CLI_JAM || rc == CLI_MODEL_END);
  return rc;
}

/* What the user must know of a finished quasi-static run, on stderr. */
static void report_quasi_static(const sim_opts *o, const cli_common *c, const sim_job *j,
                                const sim_result *res) {
  if (!c->quiet) {
    if (o->cfg.profile != NULL) {
      note_profile_span(o->profile_path != NULL ? "--profile" : "--track-profile", o->cfg.profile,
                        o->cfg.duration_s, res->stopped);
    }
    (void)sim_report_print(&j->report, stderr);
    if (res->stopped) {
      fprintf(
          stderr,
          CLI_PROG
          ": simulate: the run ends at t = %.6g s, at the first violation (--on-violation %s)\n",
          res->t_end_s, o->fail_on_violation ? "fail" : "stop");
    }
  }
  if (c->verbose) {
    fprintf(stderr,
            CLI_PROG ": simulate: %ld samples, %ld events, %ld CVODE steps, end t=%.9g s x=%.9g m "
                     "v=%.9g m/s%s\n",
            res->samples, res->events, res->steps, res->t_end_s, res->x_end_m, res->v_end_mps,
            res->stopped ? " (stopped at a violation)" : (res->jammed ? " (ended at a jam)" : ""));
  }
  if (res->jammed) {
    cli_error(
        "simulate: jam at t = %.9g s (x = %.9g m, v = %.9g m/s, direction %s): ill_posed (friction "
        "jamming: no unique sliding solution); the run ends there",
        res->jam_t_s, res->x_end_m, res->v_end_mps, cli_direction_name(res->jam_dir));
  }
}

static int run_quasi_static(const sim_opts *o, cli_common *c, char *err, size_t err_size) {
  sim_job j;
  memset(&j, 0, sizeof j);
  j.c = c;
  j.cfg = &o->cfg;
  j.tracking = o->track || o->track_profile_path != NULL;
  sim_report_init(&j.report, &o->cfg);
  j.progress = !c->quiet && o->cfg.duration_s / o->cfg.dt_out_s > PROGRESS_MIN_ROWS;
  cli_progress_begin(&j.bar, "simulate", o->cfg.duration_s, j.progress, NULL);
  sim_result res;
  int src = sim_run(&o->cfg, sink, &j, &res, err, err_size);
  cli_progress_end(&j.bar);
  if (src != 0) {
    if (j.too_many) {
      cli_error("simulate: too many rows (at most %u); use a larger --dt-out", MAX_ROWS);
    } else {
      cli_error("simulate: %s", err);
    }
    free(j.rows);
    return src == 2 ? CLI_USAGE : CLI_RUNTIME;
  }
  report_quasi_static(o, c, &j, &res);
  int rc = cli_emit(c, write_sim, &j, plot_sim, &j);
  if (rc == CLI_OK && res.stopped && o->fail_on_violation)
    rc = CLI_VIOLATION;
  free(j.rows);
  return rc == CLI_OK && res.jammed ? CLI_JAM : rc;
}

int cmd_simulate(int argc, char **argv) {
  sim_opts o;
  memset(&o, 0, sizeof o);
  sim_config_defaults(&o.cfg);
  cli_common c;
  memset(&c, 0, sizeof c);
  int rc = cli_common_parse(argc, argv, CLI_OPT_INPUT | CLI_OPT_MODE | CLI_OPT_PLOT, extras, on_opt,
                            &o, &c);
  if (rc != CLI_OK) {
    return rc;
  }
  if (c.help) {
    usage(stdout);
    return CLI_OK;
  }
  rc = check_input_sources(&o, &c);
  if (rc != CLI_OK)
    return rc;
  cli_profile prof;
  memset(&prof, 0, sizeof prof);
  char err[8192];
  rc = load_input_source(&o, &prof, err, sizeof err);
  o.cfg.p = c.params;
  o.cfg.mode = c.mode;
  o.cfg.u = c.in;
  if (rc == CLI_OK)
    rc = check_full_only(&o, &c, err, sizeof err);
  if (rc == CLI_OK)
    rc = check_closed_only(&o);
  if (rc == CLI_OK && o.closed.controller != NULL)
    rc = sim_closed_command(&c, &o.cfg, &o.full, &o.closed);
  else if (rc == CLI_OK)
    rc = o.full.full ? run_full(&o, &c) : run_quasi_static(&o, &c, err, sizeof err);
  cli_profile_free(&prof);
  return rc;
}
