/* sim_closed_plot.c - the closed loop's plot (sim_closed_plot.h). */
#include "sim_closed_plot.h"

#include <math.h>

#include "gnuplot.h"
#include "sim_full.h"

/* The phases' colours (SPARKY_CTRL_* order; wraps beyond). */
static unsigned phase_rgb(int k) {
  static const unsigned rgb[6] = {0x4daf4au, 0x377eb8u, 0xff7f00u, 0xe41a1cu, 0x984ea3u, 0xa65628u};
  return rgb[((k % 6) + 6) % 6];
}

/* The time axis of every panel: the rows' span (widened when one point). */
static void time_axis(FILE *f, const closed_plot *p) {
  double lo = p->t_lo_s, hi = p->t_hi_s;
  if (!(hi > lo)) {
    lo -= 0.5;
    hi += 0.5;
  }
  fprintf(f, "set xrange [%.17g:%.17g]\nset xlabel 't [s]'\n", lo, hi);
}

/* Each phase's span shaded behind every panel, each event a dashed line
 * across them (objects and arrows stay set for each plot of the
 * multiplot). */
static void shading_and_events(FILE *f, const closed_plot *p) {
  for (int i = 0; i < p->nspans; ++i)
    fprintf(f,
            "set object %d rect from first %.17g, graph 0 to first %.17g, graph 1 behind fc rgb "
            "'#%06x' fs transparent solid 0.12 noborder\n",
            i + 1, p->spans[i].t0_s, p->spans[i].t1_s, phase_rgb(p->spans[i].phase));
  for (int i = 0; i < p->nevents; ++i)
    fprintf(f,
            "set arrow %d from first %.17g, graph 0 to first %.17g, graph 1 nohead dt 2 lw 1 lc "
            "rgb '#505050' front\n",
            i + 1, p->events[i].t_s, p->events[i].t_s);
}

/* The events' labels, in the first panel only; an event close to the one
 * before has its label a line lower, so that they do not overlap. */
static void event_labels(FILE *f, const closed_plot *p, int set) {
  int level = 0;
  for (int i = 0; i < p->nevents; ++i) {
    if (!set) {
      fprintf(f, "unset label %d\n", i + 1);
      continue;
    }
    const double span = p->t_hi_s > p->t_lo_s ? p->t_hi_s - p->t_lo_s : 1.0;
    level = i > 0 && p->events[i].t_s - p->events[i - 1].t_s < 0.1 * span ? (level + 1) % 4 : 0;
    fprintf(f, "set label %d ", i + 1);
    gp_quote(f, p->events[i].label);
    /* a label in the right half ends at its event: it would run past the axis */
    const int right = p->events[i].t_s > 0.5 * (p->t_lo_s + p->t_hi_s);
    fprintf(f,
            " at first %.17g, graph %.2f %s font ',8' noenhanced front textcolor rgb '#303030'\n",
            p->events[i].t_s, 0.92 - 0.12 * level,
            right ? "right offset char -0.3,0" : "left offset char 0.3,0");
  }
}

/* Panel 1: the pitch, the fall band's limits where they are in the range. */
static void pitch_panel(FILE *f, const char *data, const closed_plot *p) {
  const double m = fmax(fabs(p->phi_lo), fabs(p->phi_hi));
  const double fall = p->fall_rad;
  /* the data's range, or the whole band once the pitch uses half of it */
  const int band = m >= 0.5 * fall;
  const double half = band ? 1.1 * fall : m > 0.0 ? 1.15 * m : 0.01;
  fprintf(f,
          "set title 'torso pitch (fall band |phi| < %.3g rad: the largest |phi| %.3g rad is %.3g "
          "%% of it%s)' noenhanced\n"
          "set ylabel 'phi [rad]'\nset yrange [%.17g:%.17g]\nplot ",
          fall, m, 100.0 * m / fall, band ? "" : "; its limits are beyond the range shown", -half,
          half);
  gp_quote(f, data);
  fprintf(f, " using %d:%d every ::1 with lines lw 2 lc rgb '#1f3f8f' title 'phi'", p->col_t,
          p->col_phi);
  if (band)
    fprintf(f,
            ", %.17g with lines dt 2 lw 1.5 lc rgb '#d62728' title 'fall band', %.17g with lines "
            "dt 2 lw 1.5 lc rgb '#d62728' notitle",
            fall, -fall);
  fputc('\n', f);
}

/* The push's panel: the axle's and the box's positions, the box's target. */
static void position_panel(FILE *f, const char *data, const closed_plot *p) {
  fputs("set autoscale y\nset offsets 0, 0, graph 0.08, graph 0.08\n"
        "set title 'positions: the axle and the box (its target dashed)'\n"
        "set ylabel 'x [m]'\nplot ",
        f);
  gp_quote(f, data);
  fprintf(f,
          " using %d:%d every ::1 with lines lw 2 lc rgb '#1f3f8f' title 'axle x', '' using %d:%d "
          "every ::1 with lines lw 2 lc rgb '#8c564b' title 'box x_b', %.17g with lines dt 2 lw "
          "1.5 lc rgb '#8c564b' title 'box target'\n",
          p->col_t, p->col_x, p->col_t, p->col_xb, p->box_target_m);
}

/* Panel 2: the wheel velocity, the ramped reference and the set point (and
 * in the push the box's velocity). */
static void velocity_panel(FILE *f, const char *data, const closed_plot *p) {
  fprintf(f,
          "set autoscale y\nset offsets 0, 0, graph 0.08, graph 0.08\n"
          "set title 'wheel velocity%s, the reference (ramped) and the set point'\n"
          "set ylabel 'v [m/s]'\nplot ",
          p->col_vb > 0 ? " and the box''s" : "");
  gp_quote(f, data);
  fprintf(f,
          " using %d:%d every ::1 with lines lw 2 lc rgb '#1f3f8f' title 'v', '' using %d:%d "
          "every ::1 with lines lw 1.5 lc rgb '#ff7f0e' title 'v_{ref}', '' using %d:%d every ::1 "
          "with lines dt 2 lw 1.5 lc rgb '#202020' title 'set point'",
          p->col_t, p->col_v, p->col_t, p->col_v_ref, p->col_t, p->col_v_set);
  if (p->col_vb > 0)
    fprintf(f, ", '' using %d:%d every ::1 with lines lw 1.5 lc rgb '#8c564b' title 'box v_b'",
            p->col_t, p->col_vb);
  fputc('\n', f);
}

/* Panel 3: the torque, its command and the clamp's interval. */
static void torque_panel(FILE *f, const char *data, const closed_plot *p) {
  fputs("set title 'motor torque (both wheels) and its feasible band (points: clamped)'\n"
        "set ylabel 'torque [N m]'\nplot ",
        f);
  gp_quote(f, data);
  fprintf(f,
          " using %d:%d:%d every ::1 with filledcurves fc rgb '#969696' fs transparent solid 0.3 "
          "title 'feasible band', '' using %d:%d every ::1 with lines lw 1 lc rgb '#636363' "
          "notitle, '' using %d:%d every ::1 with lines lw 1 lc rgb '#636363' notitle, '' using "
          "%d:%d every ::1 with lines dt 2 lw 1 lc rgb '#606060' title "
          "'command', '' using %d:%d every ::1 with lines lw 2 lc rgb '#1f3f8f' title 'torque', "
          "'' using %d:($%d != 0 ? $%d : 1/0) every ::1 with points pt 7 ps 0.5 lc rgb '#d62728' "
          "title 'clamped'\n",
          p->col_t, p->col_lo, p->col_hi, p->col_t, p->col_lo, p->col_t, p->col_hi, p->col_t,
          p->col_command, p->col_t, p->col_torque, p->col_t, p->col_limit_bits, p->col_torque);
}

/* Whether phase k is shown in the key: one of the spans', or all when
 * some spans were left out. */
static int phase_shown(const closed_plot *p, int k) {
  if (p->spans_total > p->nspans)
    return 1;
  for (int i = 0; i < p->nspans; ++i)
    if (p->spans[i].phase == k)
      return 1;
  return 0;
}

/* Panel 4: the phase as a bar coloured by it, the contact mode in the
 * title, a key entry per phase present. */
static void phase_panel(FILE *f, const char *data, const closed_plot *p) {
  fputs("set offsets 0, 0, 0, 0\nset title 'controller phase (contact modes: wheels roll, hand "
        "separated throughout; the run ends where they fail)' noenhanced\n"
        "unset ylabel\nset ytics ('phase' 1)\nset yrange [0.5:1.5]\nunset colorbox\n",
        f);
  fprintf(f, "set cbrange [-0.5:%d.5]\nset palette maxcolors %d\nset palette defined (",
          p->nphases - 1, p->nphases);
  for (int k = 0; k < p->nphases; ++k)
    fprintf(f, "%s%d '#%06x'", k > 0 ? ", " : "", k, phase_rgb(k));
  fputs(")\nset key noenhanced\n", f);
  /* each span a bar; when not all were kept, a line through every row
   * coloured by its phase (a thick line's joins show, so not always) */
  const int all = p->spans_total == p->nspans;
  for (int i = 0; all && i < p->nspans; ++i)
    fprintf(f,
            "set object %d rect from first %.17g, first 0.75 to first %.17g, first 1.25 front fc "
            "rgb '#%06x' fs solid 1.0 noborder\n",
            CLOSED_PLOT_MAX_SPANS + i + 1, p->spans[i].t0_s, p->spans[i].t1_s,
            phase_rgb(p->spans[i].phase));
  fputs("plot ", f);
  gp_quote(f, data);
  fprintf(f, " using %d:(%s):(", p->col_t, all ? "1/0" : "1");
  for (int k = 0; k < p->nphases; ++k) {
    fprintf(f, "strcol(%d) eq ", p->col_phase);
    gp_quote(f, p->phase_names[k]);
    fprintf(f, " ? %d : ", k);
  }
  fputs("1/0) every ::1 with lines lw 12 palette notitle", f);
  for (int k = 0; k < p->nphases; ++k) {
    if (!phase_shown(p, k))
      continue;
    fprintf(f, ", keyentry with boxes fill solid 1.0 border lc rgb 'black' fc rgb '#%06x' title ",
            phase_rgb(k));
    gp_quote(f, p->phase_names[k]);
  }
  fputc('\n', f);
}

void closed_plot_write(FILE *f, const char *data, const closed_plot *p) {
  const int push = p->col_xb > 0;
  if (push)
    gp_canvas_height(f, CLOSED_PLOT_PUSH_HEIGHT_PX);
  fprintf(f,
          "set multiplot layout %d,1 title 'sparky-dyn simulate --controller (%s; shading: phase; "
          "dashed: events",
          push ? 5 : 4,
          push ? "the push scenario, the full model with the box" : "the robot alone");
  if (p->events_total > p->nevents || p->spans_total > p->nspans)
    fprintf(f, "; %d of %ld events and %d of %ld phase spans drawn", p->nevents, p->events_total,
            p->nspans, p->spans_total);
  fputs(")' noenhanced\nset lmargin at screen 0.09\nset rmargin at screen 0.78\n", f);
  time_axis(f, p);
  shading_and_events(f, p);
  event_labels(f, p, 1);
  pitch_panel(f, data, p);
  event_labels(f, p, 0);
  if (push)
    position_panel(f, data, p);
  velocity_panel(f, data, p);
  torque_panel(f, data, p);
  if (push) {
    fputs("set offsets 0, 0, 0, 0\n", f);
    sim_full_plot_modes(f, data, p->col_modes);
  } else {
    phase_panel(f, data, p);
  }
  fputs("unset multiplot\nunset object\nunset arrow\n", f);
}
