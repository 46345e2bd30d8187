/* sim.c - forward motion with CVODE and events (sim.h). */
#include "sim.h"

#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <string.h>

#include "cli.h"
#include "constraint.h"
#include "fmt_shortest.h"
#include "ode.h"
#include "tracker.h"

/* Roots: g[0] (v reaches 0, or the stick margin at rest), the violations,
 * then the well-posedness margin (a jam). */
#define R_JAM (1 + SIM_V_COUNT)
#define NROOTS (2 + SIM_V_COUNT)
#define MAX_SAMPLES 50000000.0

static const char *const vnames[SIM_V_COUNT] = {"floor",    "contact", "contact_dir", "tip_front",
                                                "tip_back", "slip",    "torque",      "saturation"};
static const char *const vcleared[SIM_V_COUNT] = {
    "floor_cleared",    "contact_cleared", "contact_dir_cleared", "tip_front_cleared",
    "tip_back_cleared", "slip_cleared",    "torque_cleared",      "saturation_cleared"};

const char *sim_violation_name(int i) { return (i >= 0 && i < SIM_V_COUNT) ? vnames[i] : NULL; }

void sim_config_defaults(sim_config *c) {
  memset(c, 0, sizeof *c);
  c->mode = SPARKY_MODE_PUSH;
  c->source = SIM_CONST;
  c->duration_s = 2.0;
  c->dt_out_s = 0.01;
  c->rtol = 1e-10;
  c->atol = 1e-12;
  c->gain_per_s = 5.0;
  c->max_events = 10000;
}

typedef struct sim {
  const sim_config *c;
  double tol; /* margins count as violated below -tol (see margin_tol) */
  sparky_direction dir;
  int invalid; /* the model became invalid inside the RHS */
  double invalid_t;
  uint32_t invalid_flags;
  double t_seg;  /* where the current integration started (0 or the last restart) */
  double v_rest; /* below this |v| a box is at rest where its plan is (see sim_run) */
} sim;

/* Whether knot time k is within rounding of t, as far as CVODE is
 * concerned: it refuses an output or stop time that close to its start. */
static int within_rounding(double t, double k) { return k - t <= 1e-10 * fmax(1.0, fabs(t)); }

/* The first knot after t that is not within rounding of it (p->n if none):
 * the knots in between (1 and 1.0000000000000002) bound a sliver that
 * integration steps over; the motion from t goes on in the segment ending
 * at this knot. */
static size_t next_real_knot(const cli_profile *p, double t) {
  size_t k = cli_profile_next_knot(p, t);
  while (k < p->n && within_rounding(t, p->t_s[k]))
    ++k;
  return k;
}

/* The controller's reference at time t: velocity and its slope.  The slope
 * is that of the segment which integration from t_seg goes through (t_seg
 * = t, except inside CVODE, see evaluate), past a sliver there. */
static void reference(const sim_config *c, double t, double t_seg, double *v_ref, double *a_ref) {
  if (c->source == SIM_TRACK_PROFILE) {
    const cli_profile *p = c->profile;
    double v_seg;
    cli_profile_ref_at(p, t, v_ref, a_ref);
    size_t k = next_real_knot(p, t_seg);
    /* the start of that segment: t_seg, or the sliver's last knot */
    double from = k > 0 && p->t_s[k - 1] > t_seg ? p->t_s[k - 1] : t_seg;
    if (from != t)
      cli_profile_ref_at(p, from, &v_seg, a_ref);
    return;
  }
  *v_ref = c->source == SIM_TRACK ? c->v_ref_mps : 0.0;
  *a_ref = 0.0;
}

static sparky_direction sign_dir(double x) {
  return x > 0.0 ? SPARKY_DIR_FORWARD : (x < 0.0 ? SPARKY_DIR_BACKWARD : SPARKY_DIR_REST);
}

/* The direction the controller computes its torque for: the motion's, and
 * at rest the reference's (its slope's where v_ref is 0), the way the rest
 * solution's stick margin sees the torque. */
static sparky_direction controller_dir(sparky_direction dir, double v_ref, double a_ref) {
  return dir != SPARKY_DIR_REST ? dir : sign_dir(v_ref != 0.0 ? v_ref : a_ref);
}

/* Inputs and solution at (t, v) for direction dir; *sat is the controller's
 * saturation margin (1 when there is no controller).  in_cvode: called by
 * CVODE (rhs, roots) within the current integration, whose segment of a
 * velocity profile feeds its slope forward up to and including the segment's
 * end: CVODE also evaluates at the stop time, the next knot, where the slope
 * of the next segment would put a wrong acceleration into the segment's last
 * step (1.4e-8 m/s off at a knot, 300 times rtol) and a jump into the margins
 * (a root at the knot).  Otherwise the time from which the motion goes on
 * (a sample, an event, a restart) is in the segment that starts there. */
static void evaluate(const sim *s, double t, int in_cvode, double v, sparky_direction dir,
                     sparky_input *in, sparky_state *st, double *sat) {
  const sim_config *c = s->c;
  *sat = 1.0;
  switch (c->source) {
  case SIM_CONST: *in = c->u; break;
  case SIM_PROFILE: cli_profile_at(c->profile, t, in); break;
  case SIM_TRACK:
  case SIM_TRACK_PROFILE: {
    *in = c->u;
    if (c->source == SIM_TRACK_PROFILE)
      cli_profile_at(c->profile, t, in);
    double v_ref, a_ref;
    reference(c, t, in_cvode ? s->t_seg : t, &v_ref, &a_ref);
    /* invalid inputs reappear in the flags of the sparky_forward call
     * below, which the caller checks */
    const tracker_ref ref = {v_ref, a_ref, c->gain_per_s};
    const tracker_out k = tracker_torque(&c->p, in, controller_dir(dir, v_ref, a_ref), c->mode,
                                         &ref, v, SPARKY_FLAG_INFEASIBLE);
    *sat = k.sat_Nm;
    in->torque_Nm = (sparky_real)k.torque_Nm;
    break;
  }
  }
  (void)sparky_forward(&c->p, in, dir, c->mode, st); /* the flags are in st->flags */
}

/* A constraint counts as violated when its margin is below -tol, not below
 * 0: a clamping controller holds the binding margin at exactly 0, and a root
 * function that stays at 0 is an error for CVODE.  tol is 1e-9 of the total
 * weight (in N; the moment margins use it as N*m, a smaller relative
 * tolerance), i.e. far below any physical effect. */
static double margin_tol(const sparky_params *p) {
  return 1e-9 * (double)((p->M_kg + 2 * p->m1_kg + p->m2_kg) * p->g_mps2);
}

/* Margin of violation i: constraint i of constraint.h (the SIM_V_* order
 * up to torque), or the controller's saturation margin. */
static double violation_margin(const sparky_state *st, double sat, int i) {
  return i == SIM_V_SATURATION ? sat : cli_constraint_margin(&st->margins, i);
}

static unsigned violated_mask(const sparky_state *st, double sat, double tol) {
  unsigned mask = 0;
  for (int i = 0; i < SIM_V_COUNT; ++i) {
    /* False positive: both callers pass a state that evaluate() has just
     * filled (sparky_forward writes every margin, *sat is set first); the
     * analyzer loses that through the inlined evaluate(). */
    if (violation_margin(st, sat, i) < -tol)
      mask |= 1u << i; /* NOLINT(clang-analyzer-core.UndefinedBinaryOperatorResult) */
  }
  return mask;
}

static int rhs(double t, const double *y, double *ydot, void *user) {
  sim *s = user;
  if (s->dir == SPARKY_DIR_REST) {
    ydot[0] = 0.0;
    ydot[1] = 0.0;
    return 0;
  }
  sparky_input in;
  sparky_state st;
  double sat;
  evaluate(s, t, 1, y[1], s->dir, &in, &st, &sat);
  /* Ill-posed alone, the library's solution stays finite and continuous
   * where the well-posedness margin crosses zero: CVODE has to step past
   * that point for its root finding to locate the jam there. */
  if ((st.flags & SPARKY_FLAGS_INVALID & ~(uint32_t)SPARKY_FLAG_ILL_POSED) != 0u) {
    s->invalid = 1;
    s->invalid_t = t;
    s->invalid_flags = st.flags;
    return -1;
  }
  ydot[0] = y[1];
  ydot[1] = (double)st.a_mps2;
  return 0;
}

static int roots(double t, const double *y, double *g, void *user) {
  sim *s = user;
  sparky_input in;
  sparky_state st;
  double sat;
  evaluate(s, t, 1, y[1], s->dir, &in, &st, &sat);
  const sparky_margins *m = &st.margins;
  const double tol = s->tol;
  g[0] = s->dir == SPARKY_DIR_REST ? (double)m->stick_N + tol : y[1] * (double)s->dir;
  for (int i = 0; i < SIM_V_COUNT; ++i)
    g[1 + i] = violation_margin(&st, sat, i) + tol;
  /* Dimensionless, flagged below 0 itself: no tolerance in N here. */
  g[R_JAM] = (double)m->wellposed;
  return 0;
}

/* Whether the box slides from rest in direction dir with the inputs in: 1
 * it does, 0 it does not, 2 that way is jammed (ill-posed alone: it cannot
 * slide that way), -1 invalid otherwise (the flags in *bad). */
static int slides(const sim *s, const sparky_input *in, sparky_direction dir, uint32_t *bad) {
  sparky_state st;
  (void)sparky_forward(&s->c->p, in, dir, s->c->mode, &st); /* the flags are in st.flags */
  const uint32_t inv = st.flags & SPARKY_FLAGS_INVALID;
  if (inv == (uint32_t)SPARKY_FLAG_ILL_POSED)
    return 2;
  if (inv != 0u) {
    *bad = st.flags;
    return -1;
  }
  return (double)st.a_mps2 * (double)dir > 0.0 ? 1 : 0;
}

/* Direction taken from rest at time t (see sim.h): 0; 1 at a jam (static
 * friction cannot hold the box and the way it would slide is jammed: *out
 * is that way); -1 if invalid.  With a controller the torque is the one it
 * applies at rest (aimed by the reference's direction, as the rest
 * solution's stick margin sees it), and the box goes where that torque
 * drives it: one braked to rest a rounding error before its plan is not
 * driven backwards by a braking command re-aimed at backward motion, and
 * one whose torque beats static friction moves even against the way the
 * plan points. */
static int decide(const sim *s, double t, sparky_direction *out, uint32_t *bad) {
  sparky_input in;
  sparky_state rest;
  double sat;
  evaluate(s, t, 0, 0.0, SPARKY_DIR_REST, &in, &rest, &sat);
  if ((rest.flags & SPARKY_FLAGS_INVALID) != 0u) {
    *bad = rest.flags;
    return -1;
  }
  const int fwd = slides(s, &in, SPARKY_DIR_FORWARD, bad);
  if (fwd < 0)
    return -1;
  *out = SPARKY_DIR_FORWARD;
  if (fwd == 1)
    return 0;
  const int back = slides(s, &in, SPARKY_DIR_BACKWARD, bad);
  if (back < 0)
    return -1;
  *out = back == 1 ? SPARKY_DIR_BACKWARD : SPARKY_DIR_REST;
  if (back == 1)
    return 0;
  /* A well-posed way the box is pushed beyond static friction has a of its
   * sign (the stick margin and a's numerator change sign together), so
   * what is left is a box that sticks, or one pushed towards a jammed way:
   * against F_Ox, which holds it at rest. */
  const sparky_direction way = rest.F_Ox_N < 0 ? SPARKY_DIR_FORWARD : SPARKY_DIR_BACKWARD;
  const int jammed = way == SPARKY_DIR_FORWARD ? fwd == 2 : back == 2;
  if (!jammed || rest.F_Ox_N == 0 || (double)rest.margins.stick_N >= -s->tol)
    return 0;
  *out = way;
  return 1;
}

/* Whether the controller had no feasible torque to choose from at in (the
 * inputs it applied) in direction dc; 0 without a controller. */
static int no_feasible_torque(const sim *s, const sparky_input *in, sparky_direction dc) {
  const sim_source src = s->c->source;
  if ((src != SIM_TRACK && src != SIM_TRACK_PROFILE) || dc == SPARKY_DIR_REST)
    return 0;
  sparky_torque_interval r;
  (void)sparky_torque_range(&s->c->p, in, dc, s->c->mode, &r); /* the flags are in r.flags */
  return (r.flags & SPARKY_FLAG_INFEASIBLE) != 0u;
}

typedef struct emitter {
  sim *s;
  sim_sink sink;
  void *ctx;
  sim_result *res;
  unsigned violated;
} emitter;

static int emit(emitter *e, double t, const double *y, const char *event) {
  sim_sample smp;
  double sat;
  smp.t_s = t;
  smp.x_m = y[0];
  smp.v_mps = y[1];
  smp.dir = e->s->dir;
  double a_ref;
  reference(e->s->c, t, t, &smp.v_ref_mps, &a_ref);
  evaluate(e->s, t, 0, y[1], e->s->dir, &smp.in, &smp.st, &sat);
  smp.violated = violated_mask(&smp.st, sat, e->s->tol);
  smp.no_feasible_torque =
      no_feasible_torque(e->s, &smp.in, controller_dir(e->s->dir, smp.v_ref_mps, a_ref));
  smp.event = event;
  if (event != NULL) {
    e->res->events++;
  } else {
    e->res->samples++;
  }
  return e->sink(&smp, e->ctx);
}

/* Report violations that started or ended; *entered is set when one started. */
static int check_violations(emitter *e, double t, const double *y, int *entered) {
  sparky_input in;
  sparky_state st;
  double sat;
  evaluate(e->s, t, 0, y[1], e->s->dir, &in, &st, &sat);
  unsigned now = violated_mask(&st, sat, e->s->tol);
  unsigned diff = now ^ e->violated;
  e->violated = now;
  *entered = 0;
  for (int i = 0; i < SIM_V_COUNT; ++i) {
    if ((diff & (1u << i)) == 0u)
      continue;
    int on = (now & (1u << i)) != 0u;
    if (on && i != SIM_V_SATURATION)
      *entered = 1;
    if (emit(e, t, y, on ? vnames[i] : vcleared[i]) != 0)
      return -1;
  }
  return 0;
}

static int check_config(const sim_config *c, char *err, size_t errlen) {
  const double vals[] = {c->x0_m, c->v0_mps, c->duration_s, c->dt_out_s,
                         c->rtol, c->atol,   c->v_ref_mps,  c->gain_per_s};
  static const char *const names[] = {"--x0",   "--v0",   "--duration",       "--dt-out",
                                      "--rtol", "--atol", "--track-velocity", "--gain"};
  for (size_t i = 0; i < sizeof vals / sizeof vals[0]; ++i) {
    if (!isfinite(vals[i]) || fabs(vals[i]) > SPARKY_VALUE_MAX) {
      char b[FMT_SHORTEST_BUF];
      snprintf(err, errlen, "%s %s: must be finite and at most 1e6 in magnitude", names[i],
               fmt_num(b, vals[i]));
      return -1;
    }
  }
  if (!(c->duration_s > 0.0)) {
    snprintf(err, errlen, "--duration must be positive");
    return -1;
  }
  if (!(c->dt_out_s > 0.0)) {
    snprintf(err, errlen, "--dt-out must be positive");
    return -1;
  }
  if (c->duration_s / c->dt_out_s > MAX_SAMPLES) {
    snprintf(err, errlen, "--duration / --dt-out gives more than %.0f samples", MAX_SAMPLES);
    return -1;
  }
  if (!(c->rtol >= SIM_RTOL_MIN) || c->rtol >= 1.0) {
    char b[FMT_SHORTEST_BUF];
    snprintf(err, errlen, "--rtol %s: must be in [1e-14, 1) (tighter is beyond double precision)",
             fmt_num(b, c->rtol));
    return -1;
  }
  if (!(c->atol >= SIM_ATOL_MIN)) {
    char b[FMT_SHORTEST_BUF];
    snprintf(err, errlen, "--atol %s: must be at least 1e-30", fmt_num(b, c->atol));
    return -1;
  }
  if ((c->source == SIM_TRACK || c->source == SIM_TRACK_PROFILE) && !(c->gain_per_s > 0.0)) {
    snprintf(err, errlen, "--gain must be positive");
    return -1;
  }
  if (c->source == SIM_PROFILE || c->source == SIM_TRACK_PROFILE) {
    cli_profile_kind want = c->source == SIM_PROFILE ? CLI_PROFILE_TORQUE : CLI_PROFILE_VELOCITY;
    if (c->profile == NULL || c->profile->n == 0 || c->profile->kind != want) {
      snprintf(err, errlen, "empty profile, or not a %s profile",
               want == CLI_PROFILE_TORQUE ? "torque" : "velocity");
      return -1;
    }
  }
  if (c->source == SIM_TRACK_PROFILE) {
    for (size_t k = 0; k < c->profile->n; ++k) {
      if (!(fabs(c->profile->v_mps[k]) <= SPARKY_VALUE_MAX)) {
        char b[FMT_SHORTEST_BUF], bt[FMT_SHORTEST_BUF];
        snprintf(err, errlen,
                 "profile knot %zu (t=%s s): v %s: must be at most 1e6 m/s in magnitude", k + 1,
                 fmt_num(bt, c->profile->t_s[k]), fmt_num(b, c->profile->v_mps[k]));
        return -1;
      }
    }
  }
  return 0;
}

/* Profiles restart the integration at their knots. */
static int has_knots(const sim_config *c) {
  return c->source == SIM_PROFILE || c->source == SIM_TRACK_PROFILE;
}

/* The invalid flags that direction dir has at time t (at v0). */
static uint32_t invalid_at(const sim *s, double t, sparky_direction dir, sparky_input *in) {
  sparky_state st;
  double sat;
  evaluate(s, t, 0, s->c->v0_mps, dir, in, &st, &sat);
  return st.flags & SPARKY_FLAGS_INVALID;
}

/* The inputs must give a valid model at every knot (profiles) or at all, in
 * some direction: a direction the motion does not take may be jammed
 * (ill-posed), and the way the run starts is checked by start_direction(). */
static int check_inputs(const sim *s, char *err, size_t errlen) {
  const sim_config *c = s->c;
  size_t n = has_knots(c) ? c->profile->n : 1;
  for (size_t k = 0; k < n; ++k) {
    double t = has_knots(c) ? c->profile->t_s[k] : 0.0;
    sparky_input in;
    const uint32_t bad = invalid_at(s, t, SPARKY_DIR_FORWARD, &in) &
                         invalid_at(s, t, SPARKY_DIR_BACKWARD, &in) &
                         invalid_at(s, t, SPARKY_DIR_REST, &in);
    if (bad == 0u)
      continue;
    char names[256];
    cli_flag_names(bad, names, sizeof names);
    char b0[FMT_SHORTEST_BUF], b1[FMT_SHORTEST_BUF];
    if (has_knots(c)) {
      char bt[FMT_SHORTEST_BUF];
      snprintf(err, errlen,
               "profile knot %zu (t=%s s, theta=%s, phi=%s): no physical solution (%s)", k + 1,
               fmt_num(bt, t), fmt_num(b0, (double)in.theta_rad), fmt_num(b1, (double)in.phi_rad),
               names);
    } else {
      snprintf(err, errlen, "theta=%s phi=%s: no physical solution (%s)",
               fmt_num(b0, (double)in.theta_rad), fmt_num(b1, (double)in.phi_rad), names);
    }
    return -1;
  }
  return 0;
}

/* The direction the run starts in, into s->dir (*first_event "start" when
 * it leaves rest): v0's sign, or decided from rest.  -1 (message) when that
 * direction has no physical solution at t = 0. */
static int start_direction(sim *s, const char **first_event, char *err, size_t errlen) {
  const sim_config *c = s->c;
  uint32_t bad = 0;
  const char *why = "the direction of --v0";
  if (c->v0_mps != 0.0) {
    s->dir = sign_dir(c->v0_mps);
  } else {
    int d = decide(s, 0.0, &s->dir, &bad);
    if (d < 0) {
      snprintf(err, errlen, "the model is invalid at t = 0");
      return -1;
    }
    if (s->dir != SPARKY_DIR_REST)
      *first_event = "start";
    why = "static friction cannot hold the box at rest";
  }
  sparky_input in;
  bad = invalid_at(s, 0.0, s->dir, &in);
  if (bad == 0u)
    return 0;
  char names[256], b0[FMT_SHORTEST_BUF], b1[FMT_SHORTEST_BUF];
  cli_flag_names(bad, names, sizeof names);
  snprintf(err, errlen, "theta=%s phi=%s: no physical solution (%s) moving %s at t = 0 (%s)",
           fmt_num(b0, (double)in.theta_rad), fmt_num(b1, (double)in.phi_rad), names,
           cli_direction_name(s->dir), why);
  return -1;
}

/* The integration's rounding in v for a velocity plan: rtol of the plan's
 * top speed, plus atol.  A plan followed exactly reaches its rest at a knot
 * only to within that, from either side (4e-13 m/s from above is seen). */
static double plan_rest_speed(const sim_config *c) {
  double top = 0.0;
  for (size_t k = 0; k < c->profile->n; ++k)
    top = fmax(top, fabs(c->profile->v_mps[k]));
  return c->rtol * top + c->atol;
}

/* The next knot after t where the integration must stop, HUGE_VAL if none.
 * Knots within rounding of t are stepped over (CVODE refuses a stop time
 * that close to its start); reference() takes the slope of the segment
 * after them, not the sliver's (a step in v over two ulps has a slope of
 * 1e15). */
static double knot_after(const sim_config *c, double t) {
  if (!has_knots(c))
    return HUGE_VAL;
  size_t kn = next_real_knot(c->profile, t);
  return kn < c->profile->n ? c->profile->t_s[kn] : HUGE_VAL;
}

/* A root of g[0] at t: v reached 0 (a stop, or a reverse), or the stick
 * margin fell through zero at rest (a start).  Sets *ev, *restart and the
 * direction; 1 at a jam (the direction is the jammed way), -1 when the
 * model is invalid there. */
static int on_motion_root(sim *s, double t, double *y, int rising_or_falling, const char **ev,
                          int *restart) {
  sparky_direction nd = s->dir;
  uint32_t bad = 0;
  int d = 0;
  if (s->dir != SPARKY_DIR_REST) {
    y[1] = 0.0;
    *restart = 1;
    d = decide(s, t, &nd, &bad);
    if (d < 0)
      return -1;
    *ev = nd == SPARKY_DIR_REST ? "stop" : (nd != s->dir ? "reverse" : NULL);
  } else if (rising_or_falling < 0) {
    d = decide(s, t, &nd, &bad);
    if (d < 0)
      return -1;
    if (nd != SPARKY_DIR_REST) {
      *ev = "start";
      *restart = 1;
    }
  }
  s->dir = nd;
  return d;
}

/* At a knot of a velocity plan the slope fed forward, and with it the
 * torque, jumps.  A box at rest there may start (a root finding cannot see
 * a jump at the start of an integration), and where the plan is at rest (v
 * 0) a box within rounding of rest has stopped (reaching v = 0 just after its
 * plan, it would else creep on at 1e-13 m/s, pushed against friction, with
 * no root to stop it: the plan holds v_ref = 0, so v never changes sign).
 * Sets *ev and the direction; 1 at a jam, -1 when the model is invalid
 * there (as decide). */
static int at_plan_knot(sim *s, double t, double *y, const char **ev) {
  double v_ref = 0.0, a_ref = 0.0;
  reference(s->c, t, t, &v_ref, &a_ref);
  const int plan_stop = s->dir != SPARKY_DIR_REST && v_ref == 0.0 && fabs(y[1]) <= s->v_rest;
  if (plan_stop)
    y[1] = 0.0;
  if (s->dir != SPARKY_DIR_REST && !plan_stop)
    return 0;
  sparky_direction nd = s->dir;
  uint32_t bad = 0;
  const int d = decide(s, t, &nd, &bad);
  if (d < 0)
    return -1;
  if (plan_stop) {
    *ev = nd == SPARKY_DIR_REST ? "stop" : (nd != s->dir ? "reverse" : NULL);
  } else if (nd != SPARKY_DIR_REST) {
    *ev = "start";
  }
  s->dir = nd;
  return d;
}

/* Whether the moving box jams at t: the well-posedness margin fell through
 * zero (root < 0), or the solution is ill-posed there all the same (a root
 * on a profile knot, which CVODE may report as its stop time instead). */
static int moving_jam(const sim *s, double t, const double *y, int root) {
  if (s->dir == SPARKY_DIR_REST)
    return 0;
  if (root < 0)
    return 1;
  sparky_input in;
  sparky_state st;
  double sat;
  evaluate(s, t, 0, y[1], s->dir, &in, &st, &sat);
  return (st.flags & SPARKY_FLAGS_INVALID) == (uint32_t)SPARKY_FLAG_ILL_POSED;
}

/* The run ends at a jam at t, in the direction the box had to move in. */
static int end_at_jam(emitter *e, double t, const double *y) {
  e->res->jammed = 1;
  e->res->jam_t_s = t;
  e->res->jam_dir = e->s->dir;
  return emit(e, t, y, "jam");
}

/* One integration: what the steps of sim_run share. */
typedef struct run {
  sim *s;
  ode *o;
  emitter e;
  double t;
  double y[2];
  long k;            /* the next output sample is at k dt_out (or at the end) */
  int entered;       /* check_violations: a violation started at t */
  long steps_before; /* CVODE's step count restarts at every reinitialisation */
  char *err;
  size_t errlen;
} run;

/* What a step of a run leads to. */
enum { RUN_ON, RUN_OVER, RUN_FAILED /* the message is in err */ };

__attribute__((format(printf, 2, 3))) static int run_failed(run *r, const char *fmt, ...) {
  va_list ap;
  va_start(ap, fmt);
  vsnprintf(r->err, r->errlen, fmt, ap);
  va_end(ap);
  return RUN_FAILED;
}

static int ode_failed(run *r) { return run_failed(r, "%s", ode_message(r->o)); }

/* The output sample at t, due at tout; the run is over at the last. */
static int sample(run *r, double tout) {
  if (emit(&r->e, r->t, r->y, NULL) != 0) {
    return run_failed(r, "output failed");
  }
  if (tout >= r->s->c->duration_s) {
    return RUN_OVER;
  }
  ++r->k;
  return RUN_ON;
}

/* The rows at t = 0: the state, the event the start decided, the
 * violations there. */
static int start(run *r, const char *first_event) {
  const sim_config *c = r->s->c;
  if (emit(&r->e, r->t, r->y, NULL) != 0 ||
      (first_event != NULL && emit(&r->e, r->t, r->y, first_event) != 0) ||
      check_violations(&r->e, r->t, r->y, &r->entered) != 0) {
    return run_failed(r, "output failed");
  }
  if (r->entered && c->stop_on_violation) {
    r->e.res->stopped = 1;
    return RUN_OVER;
  }
  if (!has_knots(c) && ode_set_stop(r->o, c->duration_s) != 0) {
    return ode_failed(r);
  }
  return RUN_ON;
}

/* CVODE towards tout, stopping at the next knot (knot) and at roots; its
 * return code in *code. */
static int advance(run *r, double tout, double knot, int *code, int *rr) {
  const sim_config *c = r->s->c;
  if (has_knots(c) && ode_set_stop(r->o, fmin(knot, c->duration_s)) != 0) {
    return ode_failed(r);
  }
  *code = ode_advance(r->o, tout, &r->t, r->y, rr);
  if (*code < 0) {
    if (r->s->invalid) {
      char names[256];
      return run_failed(
          r, "at t = %.9g s the model became invalid (%s)", r->s->invalid_t,
          cli_flag_names(r->s->invalid_flags & SPARKY_FLAGS_INVALID, names, sizeof names));
    }
    return ode_failed(r);
  }
  if (r->e.res->events > c->max_events) {
    return run_failed(r, "more than %ld events by t = %.9g s (chattering?)", c->max_events, r->t);
  }
  return RUN_ON;
}

/* Where CVODE's return code leaves the motion at t: 1 at a jam, -1 when the
 * model became invalid, else 0, with *ev the event to report and *restart
 * set when the integration must start afresh here. */
static int motion_at(run *r, int code, const int *rr, double knot, const char **ev, int *restart) {
  sim *s = r->s;
  int jam = moving_jam(s, r->t, r->y, code == ODE_ROOT ? rr[R_JAM] : 0);
  if (!jam && code == ODE_ROOT && rr[0] != 0)
    jam = on_motion_root(s, r->t, r->y, rr[0], ev, restart);
  if (jam < 0) {
    return -1;
  }
  /* A profile knot (CVODE says "reached" when it is also the output time,
   * and "root" when it found one there): the inputs have a kink here,
   * which the history of the segment before it must not carry across, and
   * the segment that the integration goes through from here is the next
   * one (t_seg). */
  if (code == ODE_TSTOP || r->t >= knot)
    *restart = 1;
  if (!jam && s->c->source == SIM_TRACK_PROFILE && r->t >= knot && *ev == NULL)
    jam = at_plan_knot(s, r->t, r->y, ev);
  return jam < 0 ? -1 : jam;
}

/* CVODE starts afresh at t. */
static int restart_at(run *r) {
  r->steps_before += ode_steps(r->o);
  if (ode_reinit(r->o, r->t, r->y) != 0) {
    return ode_failed(r);
  }
  r->s->t_seg = r->t;
  return RUN_ON;
}

/* One step: to the next output sample, root or knot, and what it brings. */
static int step(run *r) {
  const sim_config *c = r->s->c;
  double tout = fmin((double)r->k * c->dt_out_s, c->duration_s);
  /* A sample within rounding of the current time (a profile knot or an
   * event landing on the output grid): CVODE refuses an output time that
   * close to a fresh start, so emit the sample here. */
  if (within_rounding(r->t, tout)) {
    return sample(r, tout);
  }
  const double knot = knot_after(c, r->t); /* where the inputs have a kink */
  int code = 0;
  int rr[ODE_MAX_ROOTS];
  if (advance(r, tout, knot, &code, rr) != RUN_ON) {
    return RUN_FAILED;
  }
  const char *ev = NULL;
  int restart = 0;
  int jam = motion_at(r, code, rr, knot, &ev, &restart);
  if (jam < 0) {
    return run_failed(r, "at t = %.9g s the model became invalid", r->t);
  }
  if (jam) {
    return end_at_jam(&r->e, r->t, r->y) != 0 ? run_failed(r, "output failed") : RUN_OVER;
  }
  if (restart && restart_at(r) != RUN_ON) {
    return RUN_FAILED;
  }
  if ((ev != NULL && emit(&r->e, r->t, r->y, ev) != 0) ||
      check_violations(&r->e, r->t, r->y, &r->entered) != 0) {
    return run_failed(r, "output failed");
  }
  if (r->entered && c->stop_on_violation) {
    r->e.res->stopped = 1;
    return RUN_OVER;
  }
  if (code == ODE_REACHED || (code == ODE_TSTOP && r->t >= tout)) {
    return sample(r, tout);
  }
  return RUN_ON;
}

int sim_run(const sim_config *c, sim_sink sink, void *ctx, sim_result *res, char *err,
            size_t errlen) {
  memset(res, 0, sizeof *res);
  if (check_config(c, err, errlen) != 0) {
    return 2;
  }
  sim s = {c, margin_tol(&c->p), SPARKY_DIR_REST, 0, 0.0, 0u, 0.0, c->atol};
  if (c->source == SIM_TRACK_PROFILE)
    s.v_rest = plan_rest_speed(c);
  const char *first_event = NULL;
  if (check_inputs(&s, err, errlen) != 0 || start_direction(&s, &first_event, err, errlen) != 0) {
    return 2;
  }
  run r = {.s = &s, .y = {c->x0_m, c->v0_mps}, .k = 1, .err = err, .errlen = errlen};
  const ode_problem pb = {2, NROOTS, rhs, roots, &s};
  r.o = ode_create(&pb, 0.0, r.y, c->rtol, c->atol, err, errlen);
  if (r.o == NULL) {
    return 1;
  }
  r.e = (emitter){&s, sink, ctx, res, 0u};
  int st = start(&r, first_event);
  while (st == RUN_ON) {
    st = step(&r);
  }
  res->t_end_s = r.t;
  res->x_end_m = r.y[0];
  res->v_end_mps = r.y[1];
  res->steps = r.steps_before + ode_steps(r.o);
  ode_free(r.o);
  return st == RUN_FAILED ? 1 : 0;
}
