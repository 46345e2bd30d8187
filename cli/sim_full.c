/* sim_full.c - `simulate --model full`: the hybrid integration (sim_full.h). */
#include "sim_full.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "fmt_shortest.h"
#include "gnuplot.h"
#include "ode.h"
#include "output.h"
#include "sparky/full.h"

#define NY 12 /* the state: sparky_full_state's twelve numbers */
#define NM 13 /* the margins of the mode's conditions (sparky_full_margins, but wellposed) */
#define R_WELLPOSED NM
#define NROOTS (NM + 1)
#define MAX_ROWS 20000000u
#define MAX_SAMPLES 50000000.0

_Static_assert(sizeof(sparky_full_state) == NY * sizeof(double), "the state is twelve doubles");
_Static_assert(NROOTS <= ODE_MAX_ROOTS && NY <= ODE_MAX_N, "ode.h holds the full model");

int sim_full_option(int code, const char *arg, sim_full_opts *o) {
  switch (code) {
  case SIM_FULL_O_MODEL:
    if (strcmp(arg, "full") == 0) {
      o->full = 1;
    } else if (strcmp(arg, "quasi-static") == 0) {
      o->full = 0;
    } else {
      cli_error("simulate: --model: '%s' is not quasi-static or full", arg);
      return CLI_USAGE;
    }
    return CLI_OK;
  case SIM_FULL_O_JW:
    o->jw_given = o->body_given = 1;
    return cli_number_option("simulate", "wheel-inertia", arg, &o->J_w_kgm2);
  case SIM_FULL_O_I2:
    o->i2_given = o->body_given = 1;
    return cli_number_option("simulate", "torso-inertia", arg, &o->I2_kgm2);
  case SIM_FULL_O_RESTITUTION:
    o->e_given = o->body_given = 1;
    return cli_number_option("simulate", "restitution", arg, &o->restitution);
  case SIM_FULL_O_COMPARE: o->compare = 1; return CLI_OK;
  default: return CLI_USAGE;
  }
}

void sim_full_usage(FILE *f) {
  fputs("  --model M            quasi-static (the default: the source's snapshot, robot and\n"
        "                       box moving together) or full (every body's own motion and\n"
        "                       every contact's mode, with constant inputs; see\n"
        "                       sparky-dyn(1), SIMULATE)\n"
        "  --wheel-inertia J    (--model full) inertia of each wheel, kg m^2 (default a\n"
        "                       solid disc, m1 r1^2 / 2)\n"
        "  --torso-inertia I    (--model full) inertia of the torso about its centre of\n"
        "                       mass, kg m^2 (default a rod from the axle, m2 r2^2 / 3)\n"
        "  --restitution E      (--model full) restitution of impacts, 0..1 (default 0:\n"
        "                       plastic)\n"
        "  --compare            (--model full) run the quasi-static model on the same\n"
        "                       inputs too: its x, v, a and the differences as columns\n"
        "                       x_qs v_qs a_qs dx dv, and their largest on stderr\n",
        f);
}

/* ---- the run ---------------------------------------------------------------- */

/* Tolerances of the mode logic (SI units): a root fires a margin's tol past
 * zero (CVODE needs a root function that does not stay at 0); a candidate
 * mode's margins must be above -tol/10, its relative velocities within 10
 * tol of the mode's; the integrator's error is far below. */
typedef struct tols {
  double force, moment, vel, pos, ang, acc;
} tols;

typedef struct row {
  double t;
  sparky_full_state x;
  sparky_full_mode mode;
  const char *event;
} row;

typedef struct full_run {
  const cli_common *c;
  const sim_config *cfg;
  sparky_full_model m;  /* with the user's restitution: impacts */
  sparky_full_model m0; /* plastic: projections */
  sparky_full_input u;
  sparky_full_mode mode;
  tols tol;
  row *rows;
  size_t n, cap;
  long events, steps;
  int jammed;
  double jam_t;
  int invalid;
  uint32_t invalid_flags;
  /* --compare: the quasi-static model's samples */
  int compare;
  double *qs; /* t, x, v, a per sample */
  size_t nq, capq;
  size_t mq; /* matching cursor while writing */
} full_run;

static void to_state(const double *y, sparky_full_state *x) { memcpy(x, y, sizeof *x); }
static void from_state(const sparky_full_state *x, double *y) { memcpy(y, x, sizeof *x); }

static const double *margin_array(const sparky_full_result *f) { return &f->margins.wheel_load_N; }

/* The kind of each margin: 0 force, 1 moment, 2 velocity, 3 length, 4 angle. */
static const int margin_kind[NM] = {0, 0, 2, 0, 0, 2, 3, 0, 1, 1, 4, 0, 2};
static const char *const margin_names[NM] = {
    "wheel_load", "wheel_slip", "wheel_dir", "contact", "cone",  "hand_dir", "gap",
    "floor",      "tip_front",  "tip_back",  "tilt",    "stick", "floor_dir"};

static double kind_tol(const tols *t, int kind) {
  const double k[5] = {t->force, t->moment, t->vel, t->pos, t->ang};
  return k[kind];
}

static int rhs(double t, const double *y, double *ydot, void *user) {
  (void)t;
  full_run *r = user;
  sparky_full_state x;
  sparky_full_result f;
  to_state(y, &x);
  const uint32_t fl = sparky_full_evaluate(&r->m, &x, &r->mode, &r->u, &f);
  /* ill-posed alone stays finite: the wellposed root locates it */
  if ((fl & SPARKY_FLAGS_INVALID & ~(uint32_t)SPARKY_FLAG_ILL_POSED) != 0u) {
    r->invalid = 1;
    r->invalid_flags = fl;
    return -1;
  }
  memcpy(ydot, y + 6, 6 * sizeof *y);
  const double acc[6] = {f.x_dd_mps2,  f.phi_dd_radps2,  f.xb_dd_mps2,
                         f.yb_dd_mps2, f.beta_dd_radps2, f.psi_dd_radps2};
  memcpy(ydot + 6, acc, sizeof acc);
  return 0;
}

static int roots(double t, const double *y, double *g, void *user) {
  (void)t;
  full_run *r = user;
  sparky_full_state x;
  sparky_full_result f;
  to_state(y, &x);
  (void)sparky_full_evaluate(&r->m, &x, &r->mode, &r->u, &f); /* flags: rhs checks them */
  const double *mg = margin_array(&f);
  for (int k = 0; k < NM; ++k)
    g[k] = (f.applies & (1u << k)) != 0u ? mg[k] + kind_tol(&r->tol, margin_kind[k]) : 1.0;
  g[R_WELLPOSED] = f.margins.wellposed;
  return 0;
}

/* ---- choosing the mode -------------------------------------------------------- */

/* Whether a mode's relative velocities and positions allow it at x (within
 * ten tolerances). */
static int admissible(const full_run *r, const sparky_full_result *f, const sparky_full_state *x,
                      const sparky_full_mode *md) {
  const tols *t = &r->tol;
  const double tv = 10 * t->vel, tp = 10 * t->pos, ta = 10 * t->ang;
  if (md->wheel == 0 ? fabs(f->wheel_slip_mps) > tv : md->wheel * f->wheel_slip_mps < -tv)
    return 0;
  if (md->hand == SPARKY_HAND_SEPARATED) {
    if (f->gap_m < -tp)
      return 0;
  } else {
    if (fabs(f->gap_m) > tp || fabs(f->gap_dot_mps) > tv)
      return 0;
    if (md->hand == SPARKY_HAND_STICK ? fabs(f->h_dot_mps) > tv : md->hand * f->h_dot_mps < -tv)
      return 0;
  }
  if (md->support == SPARKY_SUPPORT_FLAT) {
    if (fabs(x->beta_rad) > ta || fabs(x->beta_dot_radps) > tv)
      return 0;
  } else if (md->support * x->beta_rad < -ta) {
    return 0;
  }
  if (fabs(f->support_height_m) > tp)
    return 0;
  if (md->floor == 0 ? fabs(f->floor_slip_mps) > tv : md->floor * f->floor_slip_mps < -tv)
    return 0;
  return 1;
}

/* Whether the mode's forces satisfy its conditions and each relative
 * motion starting from rest starts the way the mode assumes. */
static int consistent(const full_run *r, const sparky_full_result *f, const sparky_full_state *x,
                      const sparky_full_mode *md) {
  if ((f->flags & SPARKY_FLAGS_INVALID) != 0u)
    return 0;
  const tols *t = &r->tol;
  const double *mg = margin_array(f);
  for (int k = 0; k < NM; ++k) {
    const int kind = margin_kind[k];
    if ((f->applies & (1u << k)) == 0u || kind >= 2)
      continue; /* motion margins below */
    if (mg[k] < -0.1 * kind_tol(t, kind))
      return 0;
  }
  const double tv = 10 * t->vel, ta = -t->acc;
  if (md->wheel != 0 && fabs(f->wheel_slip_mps) <= tv && md->wheel * f->wheel_slip_dd_mps2 < ta)
    return 0;
  if ((md->hand == 1 || md->hand == -1) && fabs(f->h_dot_mps) <= tv && md->hand * f->h_dd_mps2 < ta)
    return 0;
  if (md->hand == SPARKY_HAND_SEPARATED && f->gap_m <= 10 * t->pos && fabs(f->gap_dot_mps) <= tv &&
      f->gap_dd_mps2 < ta)
    return 0;
  if (md->support != 0 && fabs(x->beta_rad) <= 10 * t->ang && fabs(x->beta_dot_radps) <= tv &&
      md->support * f->beta_dd_radps2 < ta)
    return 0;
  if (md->floor != 0 && fabs(f->floor_slip_mps) <= tv && md->floor * f->floor_slip_dd_mps2 < ta)
    return 0;
  return 1;
}

static int same_motion(const sparky_full_result *a, const sparky_full_result *b) {
  const double p[6] = {a->x_dd_mps2,  a->phi_dd_radps2,  a->xb_dd_mps2,
                       a->yb_dd_mps2, a->beta_dd_radps2, a->psi_dd_radps2};
  const double q[6] = {b->x_dd_mps2,  b->phi_dd_radps2,  b->xb_dd_mps2,
                       b->yb_dd_mps2, b->beta_dd_radps2, b->psi_dd_radps2};
  for (int k = 0; k < 6; ++k)
    if (fabs(p[k] - q[k]) > 1e-6 * (1.0 + fabs(p[k])))
      return 0;
  return 1;
}

/* Every mode, the likely ones first (sticking, rolling, flat, in contact). */
static void nth_mode(int i, sparky_full_mode *md) {
  static const int32_t wheel[3] = {0, 1, -1}, hand[4] = {0, 1, -1, 2}, sup[3] = {0, 1, -1},
                       fl[3] = {0, 1, -1};
  md->wheel = wheel[i % 3];
  md->hand = hand[i / 3 % 4];
  md->support = sup[i / 12 % 3];
  md->floor = fl[i / 36 % 3];
}
#define N_MODES 108

/* The mode at x: 1 found (*out), 0 none, 2 several with different
 * motions (both a jam). */
static int choose_mode(const full_run *r, const sparky_full_state *x, sparky_full_mode *out) {
  int found = 0;
  sparky_full_result first, f;
  memset(&first, 0, sizeof first);
  for (int i = 0; i < N_MODES; ++i) {
    sparky_full_mode md;
    nth_mode(i, &md);
    (void)sparky_full_evaluate(&r->m, x, &md, &r->u, &f); /* flags: consistent() */
    if (!admissible(r, &f, x, &md) || !consistent(r, &f, x, &md))
      continue;
    if (found == 0) {
      *out = md;
      first = f;
      found = 1;
    } else if (!same_motion(&first, &f)) {
      return 2;
    }
  }
  return found;
}

/* Project the velocities onto the mode's rows (a plastic impulse of the
 * size of the integration's error). */
static void project(const full_run *r, sparky_full_state *x, const sparky_full_mode *md) {
  sparky_full_state after;
  sparky_full_result f;
  (void)sparky_full_impulse(&r->m0, x, md, &r->u, &after, &f); /* same model as the choice */
  *x = after;
}

/* An impact: the hand reaching the face (gap closing) or a tipping box
 * landing.  The impulse into the first post-impact mode whose impulses
 * press and stay in their cones; returns 1 done (x updated), 0 no impact
 * at x, -1 no consistent outcome. */
static int impact(const full_run *r, sparky_full_state *x, int hand_closes, int lands) {
  if (!hand_closes && !lands)
    return 0;
  for (int i = 0; i < N_MODES; ++i) {
    sparky_full_mode md;
    nth_mode(i, &md);
    if (md.wheel != r->mode.wheel)
      continue;
    if (hand_closes ? md.hand == SPARKY_HAND_SEPARATED : md.hand != r->mode.hand)
      continue;
    if (lands ? md.support != SPARKY_SUPPORT_FLAT : md.support != r->mode.support)
      continue;
    sparky_full_state after;
    sparky_full_result f;
    const uint32_t fl = sparky_full_impulse(&r->m, x, &md, &r->u, &after, &f);
    if ((fl & SPARKY_FLAGS_INVALID) != 0u)
      continue;
    const double *mg = margin_array(&f);
    int ok = 1;
    for (int k = 0; k < NM; ++k) {
      const int kind = margin_kind[k];
      if ((f.applies & (1u << k)) != 0u && kind < 2 && k != 0 &&
          mg[k] < -0.1 * kind_tol(&r->tol, kind))
        ok = 0;
    }
    if (ok) {
      *x = after;
      return 1;
    }
  }
  return -1;
}

/* ---- rows and events ---------------------------------------------------------------- */

static int add_row(full_run *r, double t, const sparky_full_state *x, const char *event) {
  if (r->n == r->cap) {
    size_t ncap = r->cap == 0 ? 1024 : 2 * r->cap;
    row *q = ncap <= MAX_ROWS ? realloc(r->rows, ncap * sizeof *q) : NULL;
    if (q == NULL)
      return -1;
    r->rows = q;
    r->cap = ncap;
  }
  r->rows[r->n++] = (row){t, *x, r->mode, event};
  if (event != NULL)
    r->events++;
  return 0;
}

static const char *wheel_name(int32_t w) {
  return w == 0 ? "roll" : (w > 0 ? "slip_fwd" : "slip_back");
}
static const char *hand_name(int32_t h) {
  static const char *const n[4] = {"slide_down", "stick", "slide_up", "separated"};
  return n[h + 1];
}
static const char *support_name(int32_t s) {
  return s == 0 ? "flat" : (s > 0 ? "tip_front" : "tip_back");
}
static const char *floor_name(int32_t f) {
  return f == 0 ? "stick" : (f > 0 ? "slide_fwd" : "slide_back");
}

static void note_mode(const full_run *r, double t, const char *why) {
  if (!r->c->verbose)
    return;
  fprintf(stderr, CLI_PROG ": simulate: t=%.9g s: %s: wheels %s, hand %s, box %s, box support %s\n",
          t, why, wheel_name(r->mode.wheel), hand_name(r->mode.hand), support_name(r->mode.support),
          floor_name(r->mode.floor));
}

/* The names of the roots that fired (their margins), for the event row. */
static const char *root_event(const int *rr) {
  if (rr[R_WELLPOSED] != 0)
    return "ill_posed";
  for (int k = 0; k < NM; ++k)
    if (rr[k] != 0)
      return margin_names[k];
  return "mode";
}

/* At a root: impact if a contact closes, then the next mode; 0 go on, 1
 * jam, -1 failure (message). */
static int on_root(full_run *r, double t, double *y, const int *rr, char *err, size_t errlen) {
  sparky_full_state x;
  sparky_full_result f;
  to_state(y, &x);
  (void)sparky_full_evaluate(&r->m, &x, &r->mode, &r->u, &f); /* flags checked by rhs */
  const int hand_closes = r->mode.hand == SPARKY_HAND_SEPARATED && rr[6] != 0 && f.gap_dot_mps < 0;
  const int lands = r->mode.support != 0 && rr[10] != 0 && r->mode.support * x.beta_dot_radps < 0;
  const int im = impact(r, &x, hand_closes, lands);
  if (im < 0) {
    snprintf(err, errlen, "impact at t = %.9g s with no consistent outcome", t);
    return 1;
  }
  sparky_full_mode next;
  const int got = choose_mode(r, &x, &next);
  if (got != 1) {
    /* the wheels' load reaching zero: they would leave the floor, a hop */
    const int hop = rr[0] != 0;
    snprintf(err, errlen, "%s at t = %.9g s (%s%s)",
             got == 0 ? "no contact mode is consistent"
                      : "several contact modes with different motions are consistent",
             t, root_event(rr),
             hop ? ": the wheels would leave the floor, which the full model does not model" : "");
    return 1;
  }
  r->mode = next;
  project(r, &x, &next);
  from_state(&x, y);
  if (add_row(r, t, &x, im > 0 ? "impact" : root_event(rr)) != 0) {
    snprintf(err, errlen, "too many rows (at most %u); use a larger --dt-out", MAX_ROWS);
    return -1;
  }
  note_mode(r, t, im > 0 ? "impact" : root_event(rr));
  return 0;
}

/* The source's configuration at rest (or at --v0), the box against the hand. */
static int initial_state(const full_run *r, sparky_full_state *x, char *err, size_t errlen) {
  const sparky_params *p = &r->m.base.p;
  const double th = (double)r->cfg->u.theta_rad, phi = (double)r->cfg->u.phi_rad;
  const double hL = (double)p->r1_m + (double)p->l2_m * cos(th); /* height of L */
  memset(x, 0, sizeof *x);
  if (!(sin(th) > 0.0) || hL <= 0.0 || hL >= (double)p->e_y_m) {
    char b0[FMT_SHORTEST_BUF], b1[FMT_SHORTEST_BUF];
    snprintf(err, errlen,
             "theta=%s: the hand (at height %s m, ahead of the axle: %s) does not touch the box's "
             "rear face (height e_y)",
             fmt_num(b0, th), fmt_num(b1, hL), sin(th) > 0.0 ? "yes" : "no");
    return -1;
  }
  x->x_m = r->cfg->x0_m;
  x->phi_rad = phi;
  x->xb_m = r->cfg->x0_m + (double)p->l2_m * sin(th) + 0.5 * (double)p->e_x_m;
  x->yb_m = 0.5 * (double)p->e_y_m;
  x->v_mps = r->cfg->v0_mps;
  x->vbx_mps = r->cfg->v0_mps;
  x->psi_dot_radps = r->cfg->v0_mps / (double)p->r1_m;
  return 0;
}

static int init_models(full_run *r, const sim_full_opts *o, char *err, size_t errlen) {
  const sparky_params *p = &r->cfg->p;
  sparky_body_params b;
  sparky_body_params_default(p, &b);
  if (o->jw_given)
    b.J_w_kgm2 = o->J_w_kgm2;
  if (o->i2_given)
    b.I2_kgm2 = o->I2_kgm2;
  if (o->e_given)
    b.restitution = o->restitution;
  const uint32_t bits = sparky_full_model_init(&r->m, p, &b);
  if (bits != 0u) {
    snprintf(err, errlen, "--wheel-inertia %.9g, --torso-inertia %.9g, --restitution %.9g: %s",
             (double)b.J_w_kgm2, (double)b.I2_kgm2, (double)b.restitution,
             sparky_error_name(sparky_params_first_error(bits)));
    return -1;
  }
  b.restitution = 0.0;
  (void)sparky_full_model_init(&r->m0, p, &b); /* valid: the set above less its restitution */
  const double w = (double)r->m.scale_N;
  const double len = (double)(p->e_x_m + p->e_y_m);
  r->tol = (tols){1e-9 * w, 1e-9 * w * len, 1e-9, 1e-9, 1e-9, 1e-9 * (double)p->g_mps2};
  return 0;
}

static int check_settings(const sim_config *cfg, char *err, size_t errlen) {
  if (!(cfg->duration_s > 0.0) || !(cfg->dt_out_s > 0.0) || !isfinite(cfg->duration_s) ||
      cfg->duration_s > SPARKY_VALUE_MAX) {
    snprintf(err, errlen, "--duration and --dt-out must be positive and finite");
    return -1;
  }
  if (cfg->duration_s / cfg->dt_out_s > MAX_SAMPLES) {
    snprintf(err, errlen, "--duration / --dt-out gives more than %.0f samples", MAX_SAMPLES);
    return -1;
  }
  if (!(cfg->rtol >= SIM_RTOL_MIN) || cfg->rtol >= 1.0 || !(cfg->atol >= SIM_ATOL_MIN)) {
    snprintf(err, errlen, "--rtol must be in [1e-14, 1) and --atol at least 1e-30");
    return -1;
  }
  if (!isfinite(cfg->x0_m) || !isfinite(cfg->v0_mps) || fabs(cfg->x0_m) > SPARKY_VALUE_MAX ||
      fabs(cfg->v0_mps) > SPARKY_VALUE_MAX || !(fabs(cfg->u.torque_Nm) <= SPARKY_VALUE_MAX)) {
    snprintf(err, errlen, "--x0, --v0 and --torque must be finite and at most 1e6 in magnitude");
    return -1;
  }
  return 0;
}

/* The integration from the initial mode to --duration (or a jam). */
static int integrate(full_run *r, double *y, char *err, size_t errlen) {
  const sim_config *cfg = r->cfg;
  const ode_problem pb = {NY, NROOTS, rhs, roots, r};
  ode *o = ode_create(&pb, 0.0, y, cfg->rtol, cfg->atol, err, errlen);
  if (o == NULL)
    return -1;
  int rc = 0;
  double t = 0.0;
  if (ode_set_stop(o, cfg->duration_s) != 0) {
    snprintf(err, errlen, "%s", ode_message(o));
    ode_free(o);
    return -1;
  }
  for (long k = 1;;) {
    const double tout = fmin((double)k * cfg->dt_out_s, cfg->duration_s);
    int rr[ODE_MAX_ROOTS];
    const int a = tout - t <= 1e-10 * fmax(1.0, t) ? ODE_REACHED : ode_advance(o, tout, &t, y, rr);
    if (a < 0) {
      if (r->invalid) {
        char names[256];
        snprintf(err, errlen, "at t = %.9g s the model became invalid (%s)", t,
                 cli_flag_names(r->invalid_flags & SPARKY_FLAGS_INVALID, names, sizeof names));
      } else {
        snprintf(err, errlen, "%s", ode_message(o));
      }
      rc = -1;
      break;
    }
    if (a == ODE_ROOT) {
      const int e = on_root(r, t, y, rr, err, errlen);
      if (e < 0) {
        rc = -1;
        break;
      }
      if (e > 0) {
        r->jammed = 1;
        r->jam_t = t;
        sparky_full_state x;
        to_state(y, &x);
        rc = add_row(r, t, &x, "jam") != 0 ? -1 : 0;
        break;
      }
      if (r->events > cfg->max_events) {
        snprintf(err, errlen, "more than %ld events by t = %.9g s (chattering?)", cfg->max_events,
                 t);
        rc = -1;
        break;
      }
      r->steps += ode_steps(o);
      if (ode_reinit(o, t, y) != 0) {
        snprintf(err, errlen, "%s", ode_message(o));
        rc = -1;
        break;
      }
      continue;
    }
    sparky_full_state x;
    to_state(y, &x);
    if (add_row(r, tout, &x, NULL) != 0) {
      snprintf(err, errlen, "too many rows (at most %u); use a larger --dt-out", MAX_ROWS);
      rc = -1;
      break;
    }
    t = tout;
    if (tout >= cfg->duration_s)
      break;
    ++k;
  }
  r->steps += ode_steps(o);
  ode_free(o);
  return rc;
}

/* ---- output -------------------------------------------------------------------- */

static const char *const state_names[NY] = {"x", "phi",     "xb",  "yb",  "beta",     "psi",
                                            "v", "phi_dot", "vbx", "vby", "beta_dot", "psi_dot"};
static const char *const state_units[NY] = {"m",   "rad",   "m",   "m",   "rad",   "rad",
                                            "m/s", "rad/s", "m/s", "m/s", "rad/s", "rad/s"};
#define N_RES 23 /* result columns before the margins */
static const char *const res_names[N_RES] = {
    "x_dd", "phi_dd", "xb_dd",        "yb_dd",        "beta_dd",       "psi_dd",
    "N_x",  "N_y",    "F_Wx",         "F_Wy",         "F_Lx",          "F_Ly",
    "F_Ox", "F_Oy",   "lambda_n",     "lambda_t",     "tau_O",         "x_p",
    "gap",  "h",      "wheel_slip_v", "floor_slip_v", "support_height"};
static const char *const res_units[N_RES] = {
    "m/s^2", "rad/s^2", "m/s^2", "m/s^2", "rad/s^2", "rad/s^2", "N", "N", "N",   "N",   "N", "N",
    "N",     "N",       "N",     "N",     "N*m",     "m",       "m", "m", "m/s", "m/s", "m"};
static const char *const margin_units[5] = {"N", "N*m", "m/s", "m", "rad"};
#define NCOLS (1 + NY + N_RES + NM + 1 + 3 + 4 + 2 + 5 + 2)

static int columns(out_col *cols, int compare) {
  int n = 0;
  static char names[NM][32];
  cols[n++] = (out_col){"t", "s", 0};
  for (int k = 0; k < NY; ++k)
    cols[n++] = (out_col){state_names[k], state_units[k], 0};
  for (int k = 0; k < N_RES; ++k)
    cols[n++] = (out_col){res_names[k], res_units[k], 0};
  for (int k = 0; k < NM; ++k) {
    snprintf(names[k], sizeof names[k], "margin_%s", margin_names[k]);
    cols[n++] = (out_col){names[k], margin_units[margin_kind[k]], 0};
  }
  cols[n++] = (out_col){"margin_wellposed", "", 0};
  cols[n++] = (out_col){"torque", "N*m", 0};
  cols[n++] = (out_col){"theta", "rad", 0};
  cols[n++] = (out_col){"energy", "J", 0};
  if (compare) {
    static const char *const cn[5] = {"x_qs", "v_qs", "a_qs", "dx", "dv"};
    static const char *const cu[5] = {"m", "m/s", "m/s^2", "m", "m/s"};
    for (int k = 0; k < 5; ++k)
      cols[n++] = (out_col){cn[k], cu[k], 0};
  }
  cols[n++] = (out_col){"wheels", "", 1};
  cols[n++] = (out_col){"hand", "", 1};
  cols[n++] = (out_col){"box", "", 1};
  cols[n++] = (out_col){"box_floor", "", 1};
  cols[n++] = (out_col){"flags", "", 1};
  cols[n++] = (out_col){"event", "", 1};
  return n;
}

/* Names of the full model's own flag bits after the library's. */
static void flag_text(uint32_t fl, char *buf, size_t len) {
  static const char *const own[4] = {"wheel_lift", "slide_dir", "gap", "tilt"};
  cli_flag_names(fl & ((1u << SPARKY_FLAG_COUNT) - 1u), buf, len);
  for (int k = 0; k < 4; ++k) {
    if ((fl & (1u << (SPARKY_FLAG_COUNT + k))) == 0u)
      continue;
    const size_t u = strlen(buf);
    const int none = strcmp(buf, "none") == 0 || u == 0;
    snprintf(buf + (none ? 0 : u), len - (none ? 0 : u), "%s%s", none ? "" : "|", own[k]);
  }
}

/* The quasi-static sample at a regular row's time (a blank cell where it
 * has none: event rows, or after its run ended). */
static const double *qs_at(full_run *r, const row *rw) {
  if (rw->event != NULL)
    return NULL;
  while (r->mq < r->nq && r->qs[4 * r->mq] < rw->t - 1e-9 * fmax(1.0, rw->t))
    r->mq++;
  if (r->mq < r->nq && fabs(r->qs[4 * r->mq] - rw->t) <= 1e-9 * fmax(1.0, rw->t))
    return &r->qs[4 * r->mq];
  return NULL;
}

static int compare_cells(full_run *r, const row *rw, out_cell *cells) {
  const double *q = qs_at(r, rw);
  const double v[5] = {q ? q[1] : 0, q ? q[2] : 0, q ? q[3] : 0, q ? rw->x.x_m - q[1] : 0,
                       q ? rw->x.v_mps - q[2] : 0};
  for (int k = 0; k < 5; ++k)
    cells[k] = (out_cell){v[k], q ? NULL : OUT_BLANK};
  return 5;
}

static int write_rows(FILE *f, cli_format fmt, void *ctx) {
  full_run *r = ctx;
  r->mq = 0;
  out_col cols[NCOLS];
  const int ncols = columns(cols, r->compare);
  out_writer w;
  out_begin(&w, f, fmt, cols, (size_t)ncols, 0);
  for (size_t i = 0; i < r->n; ++i) {
    const row *rw = &r->rows[i];
    sparky_full_result res;
    const uint32_t fl = sparky_full_evaluate(&r->m, &rw->x, &rw->mode, &r->u, &res);
    out_cell cells[NCOLS];
    char flags[512];
    int n = 0;
    cells[n++] = (out_cell){rw->t, NULL};
    double xs[NY];
    from_state(&rw->x, xs);
    for (int k = 0; k < NY; ++k)
      cells[n++] = (out_cell){xs[k], NULL};
    const double rv[N_RES] = {
        res.x_dd_mps2,      res.phi_dd_radps2,  res.xb_dd_mps2,      res.yb_dd_mps2,
        res.beta_dd_radps2, res.psi_dd_radps2,  res.N_x_N,           res.N_y_N,
        res.F_Wx_N,         res.F_Wy_N,         res.F_Lx_N,          res.F_Ly_N,
        res.F_Ox_N,         res.F_Oy_N,         res.lambda_n_N,      res.lambda_t_N,
        res.tau_O_Nm,       res.x_p_m,          res.gap_m,           res.h_m,
        res.wheel_slip_mps, res.floor_slip_mps, res.support_height_m};
    for (int k = 0; k < N_RES; ++k)
      cells[n++] = (out_cell){rv[k], NULL};
    const double *mg = margin_array(&res);
    for (int k = 0; k < NM; ++k)
      cells[n++] = (out_cell){mg[k], (res.applies & (1u << k)) != 0u ? NULL : OUT_BLANK};
    cells[n++] = (out_cell){res.margins.wellposed, NULL};
    cells[n++] = (out_cell){r->u.torque_Nm, NULL};
    cells[n++] = (out_cell){rw->x.phi_rad + r->u.arm_rad, NULL};
    cells[n++] = (out_cell){sparky_full_energy(&r->m, &rw->x), NULL};
    if (r->compare)
      n += compare_cells(r, rw, cells + n);
    cells[n++] = (out_cell){0.0, wheel_name(rw->mode.wheel)};
    cells[n++] = (out_cell){0.0, hand_name(rw->mode.hand)};
    cells[n++] = (out_cell){0.0, support_name(rw->mode.support)};
    cells[n++] = (out_cell){0.0, floor_name(rw->mode.floor)};
    flag_text(fl, flags, sizeof flags);
    cells[n++] = (out_cell){0.0, flags};
    cells[n++] = (out_cell){0.0, rw->event != NULL ? rw->event : "none"};
    if (out_row(&w, cells) != 0) {
      cli_error("simulate: internal error: a non-finite number at t = %.9g s", rw->t);
      return -1;
    }
  }
  return out_end(&w) != 0 ? CLI_DATA_WRITE_ERROR : 0;
}

/* Column of name as gnuplot counts (from 1). */
static int col_of(int compare, const char *name) {
  out_col cols[NCOLS];
  const int n = columns(cols, compare);
  for (int i = 0; i < n; ++i)
    if (strcmp(cols[i].name, name) == 0)
      return i + 1;
  return 0;
}

/* One bar per contact over time, coloured by its mode (the legend in the
 * panel's title): where each contact's mode changes. */
static void plot_modes(FILE *f, const char *data, int cmp) {
  static const char *const col[4] = {"wheels", "hand", "box", "box_floor"};
  /* each contact's modes, coloured 1, 2, 3 (4: separated) in this order */
  static const char *const names[4][3] = {{"roll", "slip_fwd", "slip_back"},
                                          {"stick", "slide_up", "slide_down"},
                                          {"flat", "tip_front", "tip_back"},
                                          {"stick", "slide_fwd", "slide_back"}};
  const int t = col_of(cmp, "t");
  fputs("set title 'contact modes (blue roll/stick/flat, orange slip or slide forward, up, tip "
        "front, red backward, down, tip back, grey separated)' noenhanced\n"
        "set ytics ('wheels' 4, 'hand' 3, 'box' 2, 'box floor' 1)\nset yrange [0.5:4.5]\n"
        "unset ylabel\nset cbrange [0.5:4.5]\nunset colorbox\nset palette maxcolors 4\n"
        "set palette defined (1 '#2166ac', 2 '#f4a582', 3 '#b2182b', 4 '#999999')\nplot ",
        f);
  for (int k = 0; k < 4; ++k) {
    if (k == 0) {
      gp_quote(f, data);
    } else {
      fputs(", ''", f);
    }
    const int c = col_of(cmp, col[k]);
    fprintf(
        f,
        " using %d:(%d):(strcol(%d) eq '%s' ? 1 : strcol(%d) eq '%s' ? 2 : strcol(%d) eq '%s' ? "
        "3 : 4) every ::1 with lines lw 10 palette notitle",
        t, 4 - k, c, names[k][0], c, names[k][1], c, names[k][2]);
  }
  fputc('\n', f);
}

static void plot_full(FILE *f, const char *data, void *ctx) {
  const full_run *r = ctx;
  const int cmp = r->compare;
  const int t = col_of(cmp, "t"), x = col_of(cmp, "x"), xb = col_of(cmp, "xb"),
            ev = col_of(cmp, "event"), phi = col_of(cmp, "phi"), beta = col_of(cmp, "beta");
  const int flx = col_of(cmp, "F_Lx"), fly = col_of(cmp, "F_Ly"), foy = col_of(cmp, "F_Oy"),
            fwy = col_of(cmp, "F_Wy");
  fputs("set multiplot layout 4,1 title 'sparky-dyn simulate --model full'\n"
        "set lmargin at screen 0.09\nset rmargin at screen 0.78\nset xlabel 't [s]'\n"
        "set title 'positions (points: events)'\nset ylabel 'x [m]'\nplot ",
        f);
  gp_quote(f, data);
  fprintf(f,
          " using %d:%d every ::1 with lines lw 2 title 'axle x', '' using %d:%d every ::1 with "
          "lines lw 2 title 'box x_b', '' using %d:(strcol(%d) ne 'none' ? $%d : 1/0) every ::1 "
          "with points pt 7 title 'event'\n",
          t, x, t, xb, t, ev, x);
  fputs("set title 'torso pitch and box tilt'\nset ylabel 'angle [rad]'\nplot ", f);
  gp_quote(f, data);
  fprintf(f,
          " using %d:%d every ::1 with lines lw 2 title 'phi', '' using %d:%d every ::1 with lines "
          "lw 2 title 'beta'\n",
          t, phi, t, beta);
  fputs("set title 'contact forces'\nset ylabel 'force [N]'\nplot ", f);
  gp_quote(f, data);
  fprintf(f,
          " using %d:%d every ::1 with lines title 'F_{Lx}', '' using %d:%d every ::1 with lines "
          "title 'F_{Ly}', '' using %d:%d every ::1 with lines title 'F_{Oy}', '' using %d:%d "
          "every ::1 with lines title 'F_{Wy}'\n",
          t, flx, t, fly, t, foy, t, fwy);
  plot_modes(f, data, cmp);
  fputs("unset multiplot\n", f);
}

static int qs_sink(const sim_sample *s, void *ctx) {
  full_run *r = ctx;
  if (s->event != NULL)
    return 0;
  if (r->nq == r->capq) {
    const size_t ncap = r->capq == 0 ? 1024 : 2 * r->capq;
    double *q = ncap <= MAX_ROWS ? realloc(r->qs, 4 * ncap * sizeof *q) : NULL;
    if (q == NULL)
      return -1;
    r->qs = q;
    r->capq = ncap;
  }
  double *q = &r->qs[4 * r->nq++];
  q[0] = s->t_s;
  q[1] = s->x_m;
  q[2] = s->v_mps;
  q[3] = (double)s->st.a_mps2;
  return 0;
}

/* --compare: the quasi-static run, then (not with -q) the largest
 * differences and where the full model left the source's mode. */
static int run_compare(full_run *r, char *err, size_t errlen) {
  sim_result res;
  const int rc = sim_run(r->cfg, qs_sink, r, &res, err, errlen);
  if (rc != 0)
    return -1;
  if (r->c->quiet)
    return 0;
  double dx = 0, dv = 0, tx = 0, tv = 0, left = -1;
  r->mq = 0;
  for (size_t i = 0; i < r->n; ++i) {
    const row *rw = &r->rows[i];
    const sparky_full_mode *m = &rw->mode;
    if (left < 0 &&
        (m->wheel != 0 || m->hand != SPARKY_HAND_STICK || m->support != 0 || m->floor == 0))
      left = rw->t;
    const double *q = qs_at(r, rw);
    if (q == NULL)
      continue;
    if (fabs(rw->x.x_m - q[1]) > dx)
      dx = fabs(rw->x.x_m - q[1]), tx = rw->t;
    if (fabs(rw->x.v_mps - q[2]) > dv)
      dv = fabs(rw->x.v_mps - q[2]), tv = rw->t;
  }
  fprintf(stderr,
          CLI_PROG ": simulate: --compare: the full and the quasi-static model differ by up to "
                   "%.6g m in x (t = %.6g s) and %.6g m/s in v (t = %.6g s); ",
          dx, tx, dv, tv);
  if (left < 0)
    fprintf(stderr, "the full model stays in the source's mode (wheels rolling, hand sticking, box "
                    "flat and sliding) throughout\n");
  else
    fprintf(stderr, "the full model is out of the source's mode from t = %.9g s\n", left);
  if (res.jammed)
    fprintf(stderr, CLI_PROG ": simulate: --compare: the quasi-static run jammed at t = %.9g s\n",
            res.jam_t_s);
  return 0;
}

int sim_full_command(const cli_common *c, const sim_config *cfg, const sim_full_opts *o) {
  char err[1024];
  if (cfg->source != SIM_CONST) {
    cli_error("simulate: --model full takes constant inputs (--theta --phi --torque) for now; "
              "--profile, --track-velocity and --track-profile are the quasi-static model's");
    return CLI_USAGE;
  }
  if (cfg->stop_on_violation || c->mode_given) {
    cli_error("simulate: --model full: %s is not available (%s)",
              cfg->stop_on_violation ? "--on-violation" : "--mode",
              cfg->stop_on_violation ? "a constraint's end is a mode change there, not a violation"
                                     : "the full model is the side push");
    return CLI_USAGE;
  }
  if (check_settings(cfg, err, sizeof err) != 0) {
    cli_error("simulate: %s", err);
    return CLI_USAGE;
  }
  full_run r;
  memset(&r, 0, sizeof r);
  r.c = c;
  r.cfg = cfg;
  r.u.torque_Nm = cfg->u.torque_Nm;
  r.u.arm_rad = cfg->u.theta_rad - cfg->u.phi_rad;
  sparky_full_state x;
  if (init_models(&r, o, err, sizeof err) != 0 || initial_state(&r, &x, err, sizeof err) != 0) {
    cli_error("simulate: %s", err);
    return CLI_USAGE;
  }
  const int got = choose_mode(&r, &x, &r.mode);
  if (got != 1) {
    cli_error("simulate: at t = 0 %s: no physical start (jam)",
              got == 0 ? "no contact mode is consistent" : "several contact modes are consistent");
    return CLI_USAGE;
  }
  project(&r, &x, &r.mode);
  double y[NY];
  from_state(&x, y);
  int rc = CLI_OK;
  if (add_row(&r, 0.0, &x, NULL) != 0 || add_row(&r, 0.0, &x, "start") != 0) {
    cli_error("simulate: out of memory");
    free(r.rows);
    return CLI_RUNTIME;
  }
  note_mode(&r, 0.0, "start");
  if (!c->quiet && fabs(cfg->u.torque_Nm) > cfg->p.T_max_Nm)
    fprintf(stderr,
            CLI_PROG
            ": simulate: the torque %.9g N*m exceeds T_max %.9g N*m (applied all the same)\n",
            cfg->u.torque_Nm, cfg->p.T_max_Nm);
  if (integrate(&r, y, err, sizeof err) != 0) {
    cli_error("simulate: %s", err);
    free(r.rows);
    return CLI_RUNTIME;
  }
  if (r.jammed)
    cli_error("simulate: jam at t = %.9g s: %s; the run ends there", r.jam_t, err);
  r.compare = o->compare;
  if (r.compare && run_compare(&r, err, sizeof err) != 0) {
    cli_error("simulate: --compare: the quasi-static model: %s", err);
    free(r.rows);
    free(r.qs);
    return CLI_RUNTIME;
  }
  if (c->verbose)
    fprintf(stderr, CLI_PROG ": simulate: full model: %zu rows, %ld events, %ld CVODE steps\n", r.n,
            r.events, r.steps);
  rc = cli_emit(c, write_rows, &r, plot_full, &r);
  free(r.rows);
  free(r.qs);
  return rc == CLI_OK && r.jammed ? CLI_JAM : rc;
}
