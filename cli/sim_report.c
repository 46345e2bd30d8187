/* sim_report.c - a simulate run's violations and tracking (sim_report.h). */
#include "sim_report.h"

#include <math.h>
#include <string.h>

#include "cli.h"

/* Six significant digits: a report is read, the CSV has every digit. */
#define G6_BUF 32
static const char *g6(char *buf, double v) {
  (void)snprintf(buf, G6_BUF, "%.6g", v == 0.0 ? 0.0 : v); /* no "-0" */
  return buf;
}

static void spans_init(sim_spans *sp) {
  memset(sp, 0, sizeof *sp);
  sp->worst = HUGE_VAL;
}

void sim_report_init(sim_report *r, const sim_config *c) {
  memset(r, 0, sizeof *r);
  r->mode = c->mode;
  r->tracking = c->source == SIM_TRACK || c->source == SIM_TRACK_PROFILE;
  for (int i = 0; i < SIM_V_COUNT; ++i)
    spans_init(&r->v[i]);
  spans_init(&r->no_torque);
}

static void span_close(sim_spans *sp, double t) {
  const double iv[2] = {sp->since_s, t};
  if (sp->count < SIM_REPORT_SHOWN)
    memcpy(sp->first_s[sp->count], iv, sizeof iv);
  memcpy(sp->last_s, iv, sizeof iv);
  sp->count++;
  sp->total_s += t - sp->since_s;
  sp->on = 0;
}

/* The condition's state at time t, from the previous sample's. */
static void span_step(sim_spans *sp, int on, double t) {
  if (on && !sp->on) {
    sp->on = 1;
    sp->since_s = t;
  } else if (!on && sp->on) {
    span_close(sp, t);
  }
}

static void span_margin(sim_spans *sp, double margin, double t) {
  if (margin < sp->worst) {
    sp->worst = margin;
    sp->worst_t_s = t;
  }
}

void sim_report_add(sim_report *r, const sim_sample *s) {
  if (r->samples == 0)
    r->t0_s = s->t_s;
  r->samples++;
  r->t_last_s = s->t_s;
  for (int i = 0; i < SIM_V_COUNT; ++i) {
    const int on = (s->violated & (1u << i)) != 0u;
    span_step(&r->v[i], on, s->t_s);
    if (on && i != SIM_V_SATURATION)
      span_margin(&r->v[i], cli_constraint_margin(&s->st.margins, i), s->t_s);
  }
  span_step(&r->no_torque, s->no_feasible_torque, s->t_s);
  if (!r->tracking)
    return;
  const double err = s->v_ref_mps - s->v_mps;
  r->err_last_mps = err;
  if (fabs(err) > fabs(r->err_max_mps) || r->samples == 1) {
    r->err_max_mps = err;
    r->err_max_t_s = s->t_s;
  }
}

unsigned sim_report_violated(const sim_report *r) {
  unsigned m = 0;
  for (int i = 0; i < SIM_V_COUNT; ++i) {
    if (r->v[i].count > 0 || r->v[i].on)
      m |= 1u << i;
  }
  return m;
}

/* The spans with any open one closed at the run's end. */
static sim_spans closed(const sim_report *r, const sim_spans *sp) {
  sim_spans c = *sp;
  if (c.on)
    span_close(&c, r->t_last_s);
  return c;
}

/* "from t = A to B s" for one interval, "in N intervals: A..B, C..D and
 * E..F s" for a few, with "..., last E..F s" beyond SIM_REPORT_SHOWN. */
static void when_text(const sim_spans *c, char *buf, size_t n) {
  char a[G6_BUF], b[G6_BUF];
  if (c->count == 1) {
    if (c->first_s[0][1] == c->first_s[0][0]) {
      (void)snprintf(buf, n, "at t = %s s", g6(a, c->first_s[0][0]));
    } else {
      (void)snprintf(buf, n, "from t = %s to %s s", g6(a, c->first_s[0][0]),
                     g6(b, c->first_s[0][1]));
    }
    return;
  }
  size_t len = (size_t)snprintf(buf, n, "in %ld intervals: ", c->count);
  const long shown = c->count < SIM_REPORT_SHOWN ? c->count : SIM_REPORT_SHOWN;
  for (long k = 0; k < shown && len < n; ++k) {
    const char *sep = k == 0 ? "" : (k == c->count - 1 ? " and " : ", ");
    len += (size_t)snprintf(buf + len, n - len, "%s%s..%s", sep, g6(a, c->first_s[k][0]),
                            g6(b, c->first_s[k][1]));
  }
  if (c->count > SIM_REPORT_SHOWN && len < n) {
    len += (size_t)snprintf(buf + len, n - len, ", ..., last %s..%s", g6(a, c->last_s[0]),
                            g6(b, c->last_s[1]));
  }
  if (len < n)
    (void)snprintf(buf + len, n - len, " s");
}

static void print_constraint(const sim_report *r, int i, FILE *f) {
  const sim_spans c = closed(r, &r->v[i]);
  char when[512], tot[G6_BUF], w[G6_BUF], wt[G6_BUF];
  when_text(&c, when, sizeof when);
  (void)fprintf(
      f, CLI_PROG ": simulate: %s violated %s (%s s in all), worst margin %s %s at t = %s s: %s\n",
      cli_constraint_name(i), when, g6(tot, c.total_s), g6(w, c.worst), cli_constraint_unit(i),
      g6(wt, c.worst_t_s), cli_constraint_meaning(i, r->mode));
}

static void print_controller(const sim_report *r, FILE *f) {
  const sim_spans sat = closed(r, &r->v[SIM_V_SATURATION]);
  const sim_spans none = closed(r, &r->no_torque);
  char when[512], tot[G6_BUF], run[G6_BUF];
  (void)g6(run, r->t_last_s - r->t0_s);
  if (none.count > 0) {
    when_text(&none, when, sizeof when);
    (void)fprintf(
        f,
        CLI_PROG
        ": simulate: no feasible torque %s (%s of %s s): every torque violates a constraint "
        "there: the motion shown is not physically achievable (the controller clamped into "
        "[-T_max, T_max])\n",
        when, g6(tot, none.total_s), run);
  }
  if (sat.count > 0) {
    when_text(&sat, when, sizeof when);
    (void)fprintf(
        f,
        CLI_PROG
        ": simulate: the controller saturated (its torque clamped to the feasible range) %s "
        "(%s of %s s)\n",
        when, g6(tot, sat.total_s), run);
  }
  if (sat.count > 0 || none.count > 0) {
    char e1[G6_BUF], e2[G6_BUF], et[G6_BUF];
    (void)fprintf(
        f,
        CLI_PROG
        ": simulate: the controller's tracking error v_ref - v: final %s m/s, largest %s m/s "
        "at t = %s s\n",
        g6(e1, r->err_last_mps), g6(e2, r->err_max_mps), g6(et, r->err_max_t_s));
  }
}

int sim_report_print(const sim_report *r, FILE *f) {
  int lines = 0;
  for (int i = 0; i < SIM_V_COUNT; ++i) {
    if (i == SIM_V_SATURATION || (r->v[i].count == 0 && !r->v[i].on))
      continue;
    print_constraint(r, i, f);
    ++lines;
  }
  if (r->tracking) {
    const int sat = r->v[SIM_V_SATURATION].count > 0 || r->v[SIM_V_SATURATION].on;
    const int none = r->no_torque.count > 0 || r->no_torque.on;
    print_controller(r, f);
    lines += none + sat + (sat || none);
  }
  return lines;
}
