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
#include "paramfile.h"
#include "sim_report.h"
#include "sparky/full.h"
#include "tracker.h"

#define NY 12 /* the state: sparky_full_state's twelve numbers */
#define NM 13 /* the margins of the mode's conditions (sparky_full_margins, but wellposed) */
#define R_WELLPOSED NM
#define R_SAT (NM + 1)  /* the controller's saturation margin */
#define R_GEOM (NM + 2) /* where the model's geometry ends (geometry_margin) */
#define NROOTS (NM + 3)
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
  default:
    return code >= SIM_FULL_O_INIT && code < SIM_FULL_O_INIT + SFI_COUNT
               ? sim_full_init_option(code - SIM_FULL_O_INIT, arg, &o->init)
               : CLI_USAGE;
  }
}

void sim_full_usage(FILE *f) {
  fputs("  --model M            quasi-static (the default: the source's snapshot, robot and\n"
        "                       box moving together) or full (every body's own motion and\n"
        "                       every contact's mode; see sparky-dyn(1), FULL MODEL).\n"
        "                       With full: --profile gives the torque (its first knot the\n"
        "                       pose; theta - phi must not change: the arm is rigid),\n"
        "                       the controllers see the full model's state (column\n"
        "                       v_ref), --on-violation stop/fail ends the run at the\n"
        "                       first mode change away from the source's mode (wheels\n"
        "                       rolling, hand sticking, box flat; exit 0/3, rows kept),\n"
        "                       --mode push only (the lift modes are not modelled).\n"
        "                       A run ends early at a jam (no unique contact solution:\n"
        "                       event jam, exit 4) or at an end of the model (the bodies\n"
        "                       reach what it does not model: events end_fall,\n"
        "                       end_box_falls, end_wheels_lift, end_box_lifts,\n"
        "                       end_hand_off_face, end_hand_in_box, end_wheels_in_box;\n"
        "                       exit 5), its rows kept, a line on stderr (also with -q)\n"
        "  --wheel-inertia J    (--model full) inertia of each wheel, kg m^2 (default the\n"
        "                       parameter key J_w, else a solid disc, m1 r1^2 / 2)\n"
        "  --torso-inertia I    (--model full) inertia of the torso about its centre of\n"
        "                       mass, kg m^2 (default the parameter key I2, else a rod\n"
        "                       from the axle, m2 r2^2 / 3)\n"
        "  --restitution E      (--model full) restitution of impacts, 0..1 (default the\n"
        "                       parameter key restitution, else 0: plastic); the keys\n"
        "                       J_w I2 restitution may be in --params files and --set\n"
        "  --compare            (--model full) run the quasi-static model on the same\n"
        "                       inputs too: its x, v, a and the differences as columns\n"
        "                       x_qs v_qs a_qs dx dv, and their largest on stderr\n",
        f);
  sim_full_init_usage(f);
}

/* ---- the run ---------------------------------------------------------------- */

/* Tolerances of the mode logic (SI units): a root fires a margin's tol past
 * zero (CVODE needs a root function that does not stay at 0); a candidate
 * mode's margins must be above -tol/10, its relative velocities within 10
 * tol of the mode's; the integrator's error is far below. */
typedef struct tols {
  double force, moment, vel, pos, ang, acc;
} tols;

/* How a run ends before --duration: a jam (the contact problem has no
 * unique solution: docs/model.md 10.5, 10.6), or an end of the model (its
 * assumptions stop holding: the bodies reach what it does not model).
 * Each is the event of the run's last row (end_event). */
typedef enum end_kind {
  END_NONE,
  END_JAM,           /* no consistent mode or several; an impact with no outcome */
  END_FALL,          /* the torso reaches the horizontal or the hand the floor */
  END_BOX_FALLS,     /* the box tips past its tipping range */
  END_WHEELS_LIFT,   /* the wheels would leave the floor (a hop) */
  END_BOX_LIFTS,     /* the box would leave the floor (a flight) */
  END_HAND_OFF_FACE, /* the hand reaches an edge of the rear face, or the top or bottom */
  END_HAND_IN_BOX,   /* the hand crossed the rear face without an impact */
  END_WHEELS_IN_BOX  /* the wheels reach the box */
} end_kind;
static const char *const end_event[] = {"none",
                                        "jam",
                                        "end_fall",
                                        "end_box_falls",
                                        "end_wheels_lift",
                                        "end_box_lifts",
                                        "end_hand_off_face",
                                        "end_hand_in_box",
                                        "end_wheels_in_box"};

typedef struct row {
  double t;
  sparky_full_state x;
  sparky_full_mode mode;
  const char *event;
  double held_Nm; /* a sampler's torque held from t on */
  long sample_k;  /* the sampler's sample in force (-1 before the first) */
} row;

typedef struct full_run {
  const cli_common *c;
  const sim_config *cfg;
  sparky_full_model m;         /* with the user's restitution: impacts */
  sparky_full_model m0;        /* plastic: projections */
  sparky_full_model m_free;    /* mu_w 0: the wheels unloaded for an impact's instant */
  double arm_rad;              /* theta - phi, held by the arm's joints */
  double tip_range_rad;        /* the box's tipping range (sim_full_tip_range_rad) */
  double theta0_rad, phi0_rad; /* the start pose (--theta --phi, or the profile at t = 0) */
  double t_seg;                /* where the current integration started (0 or a restart) */
  int tracking;                /* a velocity controller sets the torque */
  int stopped;                 /* --on-violation: the run ended where it left the source's mode */
  sparky_full_mode mode;
  tols tol;
  row *rows;
  size_t n, cap;
  long events, steps;
  end_kind end; /* why the run ended before --duration (its message in the caller's err) */
  double end_t;
  int invalid;
  uint32_t invalid_flags;
  /* --compare: the quasi-static model's samples */
  int compare;
  double *qs; /* t, x, v, a per sample */
  size_t nq, capq;
  size_t mq; /* matching cursor while writing */
  /* a sampled torque (sim_full_command_sampled): held between samples */
  const sim_full_sampler *sampler;
  const sim_full_record *record; /* the sampler's columns and plot, or NULL */
  double held_Nm;
  long sample_k;     /* the last sample taken */
  int sampler_ended; /* the sampler ended the run (its message): rows kept, exit 1 */
} full_run;

static void to_state(const double *y, sparky_full_state *x) { memcpy(x, y, sizeof *x); }

/* The state as the library is given it.  The wheels' angle enters no force
 * (its rate does), so the library sees it modulo 2 pi: a long run's angle
 * never leaves the library's range (SPARKY_TRIG_MAX_RAD), while the state
 * integrated, and the rows, keep the angle turned through. */
static sparky_full_state lib_state(const sparky_full_state *x) {
  sparky_full_state s = *x;
  s.psi_rad = remainder(x->psi_rad, 2.0 * M_PI);
  return s;
}

/* sparky_full_evaluate() of x (lib_state). */
static uint32_t full_eval(const sparky_full_model *m, const sparky_full_state *x,
                          const sparky_full_mode *md, const sparky_full_input *u,
                          sparky_full_result *f) {
  const sparky_full_state s = lib_state(x);
  return sparky_full_evaluate(m, &s, md, u, f);
}

/* sparky_full_impulse() of x (lib_state), *after keeping x's angle. */
static uint32_t full_impulse(const sparky_full_model *m, const sparky_full_state *x,
                             const sparky_full_mode *md, const sparky_full_input *u,
                             sparky_full_state *after, sparky_full_result *f) {
  const sparky_full_state s = lib_state(x);
  const uint32_t fl = sparky_full_impulse(m, &s, md, u, after, f);
  after->psi_rad = x->psi_rad;
  return fl;
}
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

/* ---- inputs: constant, a torque profile, or the velocity controller ---------- */

/* The controller's findings at one state: its reference, its saturation
 * margin (N*m, 1 without a controller) and whether no torque was feasible. */
typedef struct ctl_out {
  double v_ref_mps, sat_Nm;
  int no_feasible;
} ctl_out;

static sparky_direction sign_dir(double v) {
  return v > 0.0 ? SPARKY_DIR_FORWARD : (v < 0.0 ? SPARKY_DIR_BACKWARD : SPARKY_DIR_REST);
}

/* The reference at t: v_ref and the slope a_ref of the segment that the
 * integration from t_seg goes through (sim.h, INPUTS: CVODE evaluates at
 * its stop time, the next knot, with the slope of the segment ending there). */
static void reference(const sim_config *c, double t, double t_seg, double *v_ref, double *a_ref) {
  *v_ref = c->v_ref_mps;
  *a_ref = 0.0;
  if (c->source != SIM_TRACK_PROFILE)
    return;
  double unused;
  cli_profile_ref_at(c->profile, t, v_ref, &unused);
  cli_profile_ref_at(c->profile, t_seg, &unused, a_ref);
}

/* The quasi-static simulate's velocity controller (tracker.h) on the full
 * model's state: the axle's v, the torque for the current pitch (theta =
 * phi + the arm), clamped into [-T_max, T_max] where the feasible interval
 * is empty or invalid, for the direction of the box's floor mode (the
 * reference's while the box sticks). */
static double controller_torque(const full_run *r, double t, double t_seg,
                                const sparky_full_state *x, const sparky_full_mode *md,
                                ctl_out *k) {
  const sim_config *c = r->cfg;
  double v_ref, a_ref;
  reference(c, t, t_seg, &v_ref, &a_ref);
  k->v_ref_mps = v_ref;
  const sparky_direction dc = md->floor > 0   ? SPARKY_DIR_FORWARD
                              : md->floor < 0 ? SPARKY_DIR_BACKWARD
                                              : sign_dir(v_ref != 0.0 ? v_ref : a_ref);
  if (dc == SPARKY_DIR_REST)
    return 0.0;
  const uint32_t wide = SPARKY_FLAG_INFEASIBLE | SPARKY_FLAGS_INVALID;
  const sparky_input in = {(sparky_real)(x->phi_rad + r->arm_rad), (sparky_real)x->phi_rad, 0};
  const tracker_ref ref = {v_ref, a_ref, c->gain_per_s};
  const tracker_out o = tracker_torque(&c->p, &in, dc, c->mode, &ref, x->v_mps, wide);
  if ((o.range_flags & wide) != 0u)
    k->no_feasible = 1;
  k->sat_Nm = o.sat_Nm;
  return o.torque_Nm;
}

/* The inputs at t in mode md (t_seg as reference()); k may be NULL. */
static sparky_full_input inputs_at(const full_run *r, double t, double t_seg,
                                   const sparky_full_state *x, const sparky_full_mode *md,
                                   ctl_out *k) {
  ctl_out none;
  if (k == NULL)
    k = &none;
  *k = (ctl_out){0.0, 1.0, 0};
  sparky_full_input u = {r->cfg->u.torque_Nm, (sparky_real)r->arm_rad};
  if (r->sampler != NULL) {
    u.torque_Nm = (sparky_real)r->held_Nm;
  } else if (r->cfg->source == SIM_PROFILE) {
    sparky_input in;
    cli_profile_at(r->cfg->profile, t, &in);
    u.torque_Nm = in.torque_Nm;
  } else if (r->tracking) {
    u.torque_Nm = (sparky_real)controller_torque(r, t, t_seg, x, md, k);
  }
  return u;
}

static uint32_t evaluate_at(const full_run *r, double t, double t_seg, const sparky_full_state *x,
                            const sparky_full_mode *md, sparky_full_result *f) {
  const sparky_full_input u = inputs_at(r, t, t_seg, x, md, NULL);
  return full_eval(&r->m, x, md, &u, f);
}

static int rhs(double t, const double *y, double *ydot, void *user) {
  full_run *r = user;
  sparky_full_state x;
  sparky_full_result f;
  to_state(y, &x);
  const uint32_t fl = evaluate_at(r, t, r->t_seg, &x, &r->mode, &f);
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

/* Where the model's geometry ends, each >= 0 inside it, in its own unit
 * (m or rad; geometry_names[k] says what its end means, geometry_end[k]
 * its event): the hand in contact within the height of the box's rear face
 * (a corner is not modelled), a separated hand behind the face's plane
 * (beyond rounding) only above or below the box, the torso above the
 * horizontal and the hand above the floor (a fall is not modelled), the
 * box within its tipping range (past it, it falls over onto a face), the
 * wheels outside the box (to the start's tolerance).  Returns the least,
 * its index into *least. */
#define N_GEOM 6
static const char *const geometry_names[N_GEOM] = {
    "the hand reaches the top or bottom edge of the box's rear face",
    "the hand reaches the box's top or bottom face",
    "the torso reaches the floor (the robot falls over)",
    "the hand reaches the floor (the robot falls over)",
    "the box tips past its tipping range, atan(e_x / e_y) (over its edge: it falls over)",
    "the wheels reach the box"};
static const end_kind geometry_end[N_GEOM] = {
    END_HAND_OFF_FACE, END_HAND_OFF_FACE, END_FALL, END_FALL, END_BOX_FALLS, END_WHEELS_IN_BOX};
static double geometry_margin(const full_run *r, const sparky_full_state *x,
                              const sparky_full_result *f, const sparky_full_mode *md, int *least) {
  const sparky_params *p = &r->m.base.p;
  const double hey = (double)r->m.base.half_ey_m, hand = fabs(f->h_m);
  const int on = md->hand != SPARKY_HAND_SEPARATED;
  const double g[N_GEOM] = {on ? hey - hand : 1.0,
                            !on && f->gap_m < -10 * r->tol.pos ? hand - hey : 1.0,
                            0.5 * M_PI - fabs(x->phi_rad),
                            (double)p->r1_m + (double)p->l2_m * cos(x->phi_rad + r->arm_rad),
                            r->tip_range_rad - fabs(x->beta_rad),
                            sim_full_wheel_clearance_m(p, x) + 10 * r->tol.pos};
  int k = 0;
  for (int i = 1; i < N_GEOM; ++i)
    if (g[i] < g[k])
      k = i;
  if (least != NULL)
    *least = k;
  return g[k];
}

static int roots(double t, const double *y, double *g, void *user) {
  full_run *r = user;
  sparky_full_state x;
  sparky_full_result f;
  to_state(y, &x);
  ctl_out ctl;
  const sparky_full_input u = inputs_at(r, t, r->t_seg, &x, &r->mode, &ctl);
  (void)full_eval(&r->m, &x, &r->mode, &u, &f); /* flags: rhs checks them */
  const double *mg = margin_array(&f);
  for (int k = 0; k < NM; ++k)
    g[k] = (f.applies & (1u << k)) != 0u ? mg[k] + kind_tol(&r->tol, margin_kind[k]) : 1.0;
  /* the separated hand closes on the face only within its height */
  if (r->mode.hand == SPARKY_HAND_SEPARATED)
    g[6] = fmax(f.gap_m, fabs(f.h_m) - (double)r->m.base.half_ey_m) + r->tol.pos;
  g[R_WELLPOSED] = f.margins.wellposed;
  g[R_GEOM] = geometry_margin(r, &x, &f, &r->mode, NULL);
  /* as the quasi-static simulate: a clamping controller holds the margin at 0 */
  g[R_SAT] = r->tracking ? ctl.sat_Nm + r->tol.force : 1.0;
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
    if (fabs(f->gap_m) > tp || fabs(f->gap_dot_mps) > tv ||
        fabs(f->h_m) > (double)r->m.base.half_ey_m + tp)
      return 0;
    if (md->hand == SPARKY_HAND_STICK ? fabs(f->h_dot_mps) > tv : md->hand * f->h_dot_mps < -tv)
      return 0;
  }
  if (md->support == SPARKY_SUPPORT_FLAT) {
    if (fabs(x->beta_rad) > ta || fabs(x->beta_dot_radps) > tv)
      return 0;
  } else if (md->support * x->beta_rad < -ta ||
             (fabs(x->beta_rad) <= ta && md->support * x->beta_dot_radps < -tv)) {
    return 0; /* on the other side, or at beta = 0 tipping the other way (an edge sinks) */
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

/* The mode the controller aims its torque by while the next mode is
 * chosen: the box's motion at x, or the reference's at rest (as the
 * quasi-static simulate's controller from rest), one torque for every
 * candidate. */
static sparky_full_mode aim_at(const full_run *r, const sparky_full_state *x) {
  const double tv = 10 * r->tol.vel;
  sparky_full_mode aim = {0, SPARKY_HAND_STICK, SPARKY_SUPPORT_FLAT, 0};
  aim.floor = x->vbx_mps > tv ? 1 : (x->vbx_mps < -tv ? -1 : 0);
  return aim;
}

/* The relative motion at the contacts of every mode with support s at x
 * into kin[s + 1]: the gap, the hand's place and rate on the face, the
 * wheels' and the support point's slip and its height, all that
 * admissible() reads of an evaluation, depend on the state and, through
 * the support point, on the box's support alone (the same input flags in
 * every mode).  So one evaluation per support tells which modes can be
 * admissible before any of them is solved. */
static void support_motion(const full_run *r, const sparky_full_state *x,
                           const sparky_full_input *u, sparky_full_result kin[3]) {
  for (int s = SPARKY_SUPPORT_TIP_BACK; s <= SPARKY_SUPPORT_TIP_FRONT; ++s) {
    const sparky_full_mode md = {0, SPARKY_HAND_STICK, s, 0};
    (void)full_eval(&r->m, x, &md, u, &kin[s + 1]); /* flags: each candidate's own */
  }
}

/* The mode at x: 1 found (*out), 0 none, 2 several with different
 * motions (both a jam). */
static int choose_mode(const full_run *r, double t, const sparky_full_state *x,
                       sparky_full_mode *out) {
  int found = 0;
  sparky_full_result first, f, kin[3];
  memset(&first, 0, sizeof first);
  const sparky_full_mode aim = aim_at(r, x);
  const sparky_full_input u = inputs_at(r, t, t, x, &aim, NULL);
  support_motion(r, x, &u, kin);
  for (int i = 0; i < N_MODES; ++i) {
    sparky_full_mode md;
    nth_mode(i, &md);
    if (!admissible(r, &kin[md.support + 1], x, &md))
      continue; /* pruned before its solve: the same answer, admissible() reads motion only */
    (void)full_eval(&r->m, x, &md, &u, &f); /* flags: consistent() */
    if (!consistent(r, &f, x, &md))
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
static void project(const full_run *r, double t, sparky_full_state *x, const sparky_full_mode *md) {
  sparky_full_state after;
  sparky_full_result f;
  const sparky_full_input u = inputs_at(r, t, t, x, md, NULL);
  (void)full_impulse(&r->m0, x, md, &u, &after, &f); /* same model as the choice */
  *x = after;
}

/* ---- impacts ------------------------------------------------------------------ */

/* An impact (docs/model.md 10.6) is the velocity-level complementarity
 * problem over all three contacts at once: each candidate is an impulse
 * mode of every contact (sparky_full_impulse into one of the 108 modes),
 * and it is an outcome when its impulses press and keep their friction law
 * and its velocities after satisfy every contact's conditions. */

/* Whether the geometry at x lets candidate md's contacts carry an impulse:
 * the hand in contact only at a closed gap, the flat support only at
 * beta = 0, a tipping one only on its side, rolling wheels only where they
 * roll (the rolling impulse assumes no slip before it). */
static int impact_geometry(const full_run *r, const sparky_full_result *pre,
                           const sparky_full_state *x, const sparky_full_mode *md) {
  const tols *t = &r->tol;
  if (md->hand != SPARKY_HAND_SEPARATED && fabs(pre->gap_m) > 10 * t->pos)
    return 0;
  if (md->support == SPARKY_SUPPORT_FLAT ? fabs(x->beta_rad) > 10 * t->ang
                                         : md->support * x->beta_rad < -10 * t->ang)
    return 0;
  if (md->wheel == 0 && fabs(pre->wheel_slip_mps) > 10 * t->vel)
    return 0;
  return 1;
}

/* The hop below which the wheels count as staying on the floor at an
 * impact whose load impulse on them is negative (m): 10 micrometres, far
 * below a tyre's deflection under the robot's weight. */
#define HOP_MAX_M 1e-5

/* Whether the impulses of f press and keep their laws: the hand's and the
 * floor's normal impulses at least 0, the flat box's impulse inside its
 * bottom, sticking contacts' impulses inside their cones.  The wheels'
 * load impulse: at least 0 for loaded wheels (rolling or slipping); for
 * unloaded ones (no friction impulse) at most 0, and so small that the
 * hop it would start (v^2 / 2g with v its share of the robot's mass)
 * stays below hop_max_m (HOP_MAX_M: the axle is held at r1, a hop is not
 * modelled; HUGE_VAL asks whether a hop would be the outcome). */
static int impulses_press(const full_run *r, const sparky_full_result *f, int unloaded,
                          double hop_max_m) {
  if ((f->flags & SPARKY_FLAGS_INVALID) != 0u)
    return 0;
  const double *mg = margin_array(f);
  for (int k = 0; k < NM; ++k) {
    const int kind = margin_kind[k];
    if (unloaded && kind == 0 && (k == 0 || k == 1))
      continue; /* the wheels' load and cone, below */
    if ((f->applies & (1u << k)) != 0u && kind < 2 && mg[k] < -0.1 * kind_tol(&r->tol, kind))
      return 0;
  }
  const double load = (double)f->F_Wy_N, tol = 0.1 * r->tol.force;
  if (!unloaded)
    return load >= -tol;
  const double hop = (double)r->m.base.K_kg * sqrt(2.0 * (double)r->m.base.p.g_mps2 * hop_max_m);
  return load <= tol && load >= -hop;
}

/* The vertical velocity of the box's bottom edge on side `side` (+1 front,
 * -1 back): the box's material point G + side (e_x/2) f - (e_y/2) u. */
static double edge_velocity(const full_run *r, const sparky_full_state *x, int side) {
  const double c = side * 0.5 * (double)r->m.base.p.e_x_m, hey = 0.5 * (double)r->m.base.p.e_y_m;
  return x->vby_mps - x->beta_dot_radps * (c * cos(x->beta_rad) - hey * sin(x->beta_rad));
}

/* Whether the velocities after candidate md (*after, evaluated into *post)
 * satisfy every contact's conditions: a contact without an impulse (the
 * separating hand, a lifting bottom edge) moves apart at least at -e times
 * its closing velocity before; a sliding contact slides the way its
 * friction opposes.  Contacts with an impulse meet their targets in the
 * solve itself. */
static int velocities_after(const full_run *r, const sparky_full_result *pre,
                            const sparky_full_state *x, const sparky_full_state *after,
                            const sparky_full_result *post, const sparky_full_mode *md) {
  const double tv = 10 * r->tol.vel, e = (double)r->m.b.restitution;
  if (md->hand == SPARKY_HAND_SEPARATED) {
    if (fabs(pre->gap_m) <= 10 * r->tol.pos &&
        post->gap_dot_mps < -e * fmin(pre->gap_dot_mps, 0.0) - tv)
      return 0;
  } else if (md->hand != SPARKY_HAND_STICK && md->hand * post->h_dot_mps < -tv) {
    return 0;
  }
  for (int side = -1; side <= 1; side += 2) {
    const int lifts = md->support != SPARKY_SUPPORT_FLAT && md->support != side;
    if (lifts && fabs(x->beta_rad) <= 10 * r->tol.ang &&
        edge_velocity(r, after, side) < -e * fmin(edge_velocity(r, x, side), 0.0) - tv)
      return 0;
  }
  if (md->floor != 0 && md->floor * post->floor_slip_mps < -tv)
    return 0;
  if (md->wheel != 0 && md->wheel * post->wheel_slip_mps < -tv)
    return 0;
  return 1;
}

/* Candidate i of an impact (nth_mode's modes, then those with unloaded
 * wheels): its impulse from x into *after; 1 when it is an outcome. */
static int impact_candidate(const full_run *r, double t, const sparky_full_result *pre,
                            const sparky_full_state *x, int i, double hop_max_m,
                            sparky_full_state *after, sparky_full_result *f) {
  const int unloaded = i >= N_MODES;
  sparky_full_mode md;
  nth_mode(unloaded ? i - N_MODES : i, &md);
  if (unloaded && md.wheel != 1)
    return 0; /* without friction the slip's direction does not matter */
  /* wheels of no inertia cannot slip (ILL_POSED), but rolling they take no
   * friction impulse: unloaded, they roll (wheels of some inertia below
   * SPARKY_VALUE_MIN have no unloaded candidate: their slip is ILL_POSED) */
  const int massless = !((double)r->m.b.J_w_kgm2 > 0.0);
  if (unloaded && massless)
    md.wheel = 0;
  if (!impact_geometry(r, pre, x, &md))
    return 0;
  sparky_full_result post;
  const sparky_full_input u = inputs_at(r, t, t, x, &md, NULL);
  (void)full_impulse(unloaded && !massless ? &r->m_free : &r->m, x, &md, &u, after, f);
  if (!impulses_press(r, f, unloaded, hop_max_m))
    return 0;
  (void)full_eval(&r->m, after, &md, &u, &post); /* its relative velocities */
  if (unloaded)
    md.wheel = 0; /* no friction: any slip after */
  return velocities_after(r, pre, x, after, &post, &md);
}

/* An impact: the hand reaching the face (gap closing) or a tipping box
 * landing.  Every combination of the contacts' impulse modes is solved;
 * of the outcomes (impact_candidate), the one that leaves the least
 * energy (maximal dissipation; the first in the candidates' order among
 * those within rounding of it); the wheels may unload at most a hop of
 * hop_max_m.  Returns 1 done (x updated, *imp its impulses), 0 no impact
 * at x, -1 no outcome. */
static int impact(const full_run *r, double t, sparky_full_state *x, int hand_closes, int lands,
                  double hop_max_m, sparky_full_result *imp) {
  if (!hand_closes && !lands)
    return 0;
  sparky_full_result pre;
  (void)evaluate_at(r, t, t, x, &r->mode, &pre); /* flags checked by rhs */
  sparky_full_state best = *x;
  double best_J = HUGE_VAL;
  const double tol_J = 1e-9 * fmax(1.0, fabs((double)sparky_full_energy(&r->m, x)));
  for (int i = 0; i < 2 * N_MODES; ++i) {
    sparky_full_state after;
    sparky_full_result f;
    if (!impact_candidate(r, t, &pre, x, i, hop_max_m, &after, &f))
      continue;
    const double J = (double)sparky_full_energy(&r->m, &after);
    if (J < best_J - tol_J) {
      best_J = J;
      best = after;
      *imp = f;
    }
  }
  if (best_J == HUGE_VAL)
    return -1;
  *x = best;
  return 1;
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
  r->rows[r->n++] = (row){t, *x, r->mode, event, r->held_Nm, r->sample_k};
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
  fprintf(stderr, CLI_PROG ": %s: t=%.9g s: %s: wheels %s, hand %s, box %s, box support %s\n",
          r->c->sub, t, why, wheel_name(r->mode.wheel), hand_name(r->mode.hand),
          support_name(r->mode.support), floor_name(r->mode.floor));
}

/* -v: an impact's impulses (N s; F_L robot on box, F_O floor on box, F_W
 * floor on the wheels) and the energy it leaves. */
static void note_impact(const full_run *r, double t, const sparky_full_result *f, double before_J,
                        double after_J) {
  if (!r->c->verbose)
    return;
  fprintf(stderr,
          CLI_PROG
          ": %s: t=%.9g s: impact impulses (N s): F_Lx %.9g F_Ly %.9g lambda_n %.9g "
          "lambda_t %.9g F_Ox %.9g F_Oy %.9g tau_O %.9g F_Wx %.9g F_Wy %.9g; energy %.12g J "
          "to %.12g J\n",
          r->c->sub, t, (double)f->F_Lx_N, (double)f->F_Ly_N, (double)f->lambda_n_N,
          (double)f->lambda_t_N, (double)f->F_Ox_N, (double)f->F_Oy_N, (double)f->tau_O_Nm,
          (double)f->F_Wx_N, (double)f->F_Wy_N, before_J, after_J);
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

/* Whether a contact whose closing root fell is reached at rest: by the
 * integration's measure it still opens (rate at least 0), but its
 * acceleration closes it before the opening carries it farther than its
 * position tolerance (10 tol, as admissible()).  The margin then fell
 * within the integration's error at the contact's turning point; kept
 * open, the margin would stay below its root and the closing that follows
 * would be no event (docs/model.md 10.6). */
static int reached_at_rest(double rate, double acc, double tol_acc, double tol_pos) {
  return rate >= 0.0 && acc < -tol_acc && rate * rate <= 2.0 * 10.0 * tol_pos * -acc;
}

/* -v: a contact reached at rest (reached_at_rest), its normal velocity
 * projected to zero. */
static void note_at_rest(const full_run *r, double t, int hand, double rate) {
  if (r->c->verbose)
    fprintf(stderr,
            CLI_PROG ": %s: t=%.9g s: %s reached at rest (opening at %.3g %s by the "
                     "integration, its acceleration closing it: projected to 0)\n",
            r->c->sub, t, hand ? "the hand's gap" : "the box's tilt", rate, hand ? "m/s" : "rad/s");
}

/* The hand's mode on reaching the face at rest: sliding the way it moves
 * along the face, else sticking. */
static int32_t hand_on_face(const full_run *r, const sparky_full_result *f) {
  const double tv = 10 * r->tol.vel;
  return f->h_dot_mps > tv ? 1 : (f->h_dot_mps < -tv ? -1 : SPARKY_HAND_STICK);
}

/* At a falling gap or tilt root where the hand or the landing box is
 * reached at rest (reached_at_rest): its normal velocity projected to zero
 * (the flight within the tolerance and the plastic impact ending it, taken
 * at once), so that the mode is chosen at the contact.  Returns 1 when x
 * was projected. */
static int reach_at_rest(const full_run *r, double t, sparky_full_state *x,
                         const sparky_full_result *f, const int *rr) {
  const tols *tl = &r->tol;
  sparky_full_mode md = r->mode;
  const double s = (double)md.support;
  const double gap_rate = (double)f->gap_dot_mps, tilt_rate = s * x->beta_dot_radps;
  const int hand = md.hand == SPARKY_HAND_SEPARATED && rr[6] != 0 &&
                   reached_at_rest(gap_rate, f->gap_dd_mps2, tl->acc, tl->pos);
  const int land = md.support != 0 && rr[10] != 0 &&
                   reached_at_rest(tilt_rate, s * f->beta_dd_radps2, tl->acc, tl->ang);
  if (!hand && !land)
    return 0;
  if (hand)
    md.hand = hand_on_face(r, f);
  if (land)
    md.support = SPARKY_SUPPORT_FLAT;
  project(r, t, x, &md);
  note_at_rest(r, t, hand, hand ? gap_rate : tilt_rate);
  return 1;
}

/* Where mode md, chosen at x, leaves a contact at its closing root (a
 * separated hand at the face, within its height; a tipping box at
 * beta = 0) opening so slowly that its acceleration in md closes it again
 * within its position tolerance (reached_at_rest): an impact let the
 * contact go, then another event (the wheels' slip stopping) turned its
 * acceleration.  Its margin starts at its root, so that return would
 * cross no root: the hand would pass into the box unseen.  Such a
 * contact is reached at rest there: x projected onto md with it closed.
 * Returns 1 when x was projected. */
static int settle_at_rest(const full_run *r, double t, sparky_full_state *x,
                          const sparky_full_mode *md) {
  const tols *tl = &r->tol;
  sparky_full_result f;
  (void)evaluate_at(r, t, t, x, md, &f); /* flags: the mode's choice checked them */
  const double s = (double)md->support;
  const double gap_rate = (double)f.gap_dot_mps, tilt_rate = s * x->beta_dot_radps;
  const int hand = md->hand == SPARKY_HAND_SEPARATED && fabs(f.gap_m) <= 10 * tl->pos &&
                   fabs(f.h_m) <= (double)r->m.base.half_ey_m &&
                   reached_at_rest(gap_rate, f.gap_dd_mps2, tl->acc, tl->pos);
  const int land = md->support != 0 && fabs(x->beta_rad) <= 10 * tl->ang &&
                   reached_at_rest(tilt_rate, s * f.beta_dd_radps2, tl->acc, tl->ang);
  if (!hand && !land)
    return 0;
  sparky_full_mode contact = *md;
  if (hand)
    contact.hand = hand_on_face(r, &f);
  if (land)
    contact.support = SPARKY_SUPPORT_FLAT;
  project(r, t, x, &contact);
  note_at_rest(r, t, hand, hand ? gap_rate : tilt_rate);
  return 1;
}

/* The mode at x (choose_mode), where it would leave a contact to close
 * again unseen first settling it (settle_at_rest) and choosing again. */
static int choose_at_rest(const full_run *r, double t, sparky_full_state *x,
                          sparky_full_mode *out) {
  const int got = choose_mode(r, t, x, out);
  if (got != 1 || !settle_at_rest(r, t, x, out))
    return got;
  return choose_mode(r, t, x, out);
}

static uint32_t failing_margins(const full_run *r, const sparky_full_result *f);

/* The force margins that every mode fitting x's motion (admissible) fails
 * (SPARKY_FULL_M_* bits; 0 when no mode fits), as the start's explanation
 * reads them: SPARKY_FULL_M_WHEEL_LOAD, no mode keeps the wheels on the
 * floor (they would lift: a hop); SPARKY_FULL_M_FLOOR, none keeps the box
 * on it (a flight).  Neither is modelled. */
static uint32_t failing_everywhere(const full_run *r, double t, const sparky_full_state *x) {
  const sparky_full_mode aim = aim_at(r, x);
  const sparky_full_input u = inputs_at(r, t, t, x, &aim, NULL);
  uint32_t common = ~0u;
  int fitting = 0;
  for (int i = 0; i < N_MODES; ++i) {
    sparky_full_mode md;
    sparky_full_result f;
    nth_mode(i, &md);
    (void)full_eval(&r->m, x, &md, &u, &f); /* flags: below */
    if (!admissible(r, &f, x, &md) || (f.flags & SPARKY_FLAGS_INVALID) != 0u)
      continue;
    common &= failing_margins(r, &f);
    fitting++;
  }
  return fitting > 0 ? common : 0u;
}

/* Where no mode (got 0) or several (2) are consistent at x: the run's
 * end, into r->end, and its message: the wheels or the box lifting off
 * the floor (failing_everywhere) ends the model, anything else is a jam.
 * where names the occasion (a root's margin, a knot). */
static void no_mode_end(full_run *r, double t, const sparky_full_state *x, int got,
                        const char *where, char *err, size_t errlen) {
  const uint32_t common = got == 0 ? failing_everywhere(r, t, x) : 0u;
  if ((common & (SPARKY_FULL_M_WHEEL_LOAD | SPARKY_FULL_M_FLOOR)) != 0u) {
    const int wheels = (common & SPARKY_FULL_M_WHEEL_LOAD) != 0u;
    r->end = wheels ? END_WHEELS_LIFT : END_BOX_LIFTS;
    snprintf(err, errlen,
             "%s would leave the floor (at %s: %s below 0 in every mode that fits the "
             "motion), which the full model does not model (%s)",
             wheels ? "the wheels" : "the box", where, wheels ? "F_Wy" : "F_Oy",
             wheels ? "a hop" : "a flight");
    return;
  }
  r->end = END_JAM;
  snprintf(err, errlen, "%s at t = %.9g s (%s)",
           got == 0 ? "no contact mode is consistent"
                    : "several contact modes with different motions are consistent",
           t, where);
}

/* An impact at x with no outcome: the wheels lifting ends the model
 * where an outcome exists once the wheels may hop (impulses_press), else
 * a jam; into r->end and err. */
static void no_impact_end(full_run *r, double t, const sparky_full_state *x, int hand_closes,
                          int lands, char *err, size_t errlen) {
  sparky_full_state hop = *x;
  sparky_full_result imp;
  memset(&imp, 0, sizeof imp);
  if (impact(r, t, &hop, hand_closes, lands, HUGE_VAL, &imp) > 0) {
    const double v = -(double)imp.F_Wy_N / (double)r->m.base.K_kg;
    r->end = END_WHEELS_LIFT;
    snprintf(err, errlen,
             "the impact at t = %.9g s would lift the wheels off the floor (a load impulse of "
             "%.3g N s, a hop of %.3g m, beyond the %g m the model takes as staying on the "
             "floor), which the full model does not model",
             t, (double)imp.F_Wy_N, v * v / (2.0 * (double)r->m.base.p.g_mps2), HOP_MAX_M);
    return;
  }
  r->end = END_JAM;
  snprintf(err, errlen, "impact at t = %.9g s with no consistent outcome", t);
}

/* At a root: impact if a contact closes, then the next mode; 0 go on, 1
 * the run ends (r->end), -1 failure (message). */
static int on_root(full_run *r, double t, double *y, const int *rr, char *err, size_t errlen) {
  sparky_full_state x;
  sparky_full_result f;
  to_state(y, &x);
  (void)evaluate_at(r, t, t, &x, &r->mode, &f); /* flags checked by rhs */
  const int hand_closes = r->mode.hand == SPARKY_HAND_SEPARATED && rr[6] != 0 && f.gap_dot_mps < 0;
  const int lands = r->mode.support != 0 && rr[10] != 0 && r->mode.support * x.beta_dot_radps < 0;
  (void)reach_at_rest(r, t, &x, &f, rr);
  sparky_full_result imp;
  memset(&imp, 0, sizeof imp);
  const double energy_before = (double)sparky_full_energy(&r->m, &x);
  const int im = impact(r, t, &x, hand_closes, lands, HOP_MAX_M, &imp);
  if (im > 0)
    note_impact(r, t, &imp, energy_before, (double)sparky_full_energy(&r->m, &x));
  if (im < 0) {
    no_impact_end(r, t, &x, hand_closes, lands, err, errlen);
    return 1;
  }
  sparky_full_mode next;
  const int got = choose_at_rest(r, t, &x, &next);
  if (got != 1) {
    no_mode_end(r, t, &x, got, root_event(rr), err, errlen);
    return 1;
  }
  r->mode = next;
  project(r, t, &x, &next);
  from_state(&x, y);
  if (add_row(r, t, &x, im > 0 ? "impact" : root_event(rr)) != 0) {
    snprintf(err, errlen, "too many rows (at most %u); use a larger --dt-out", MAX_ROWS);
    return -1;
  }
  note_mode(r, t, im > 0 ? "impact" : root_event(rr));
  return 0;
}

/* The initial state: the source's configuration at rest (or at --v0),
 * the box against the hand, unless the initial-state options say
 * otherwise (sim_full_init.h). */
static int initial_state(const full_run *r, const sim_full_opts *o, sparky_full_state *x, char *err,
                         size_t errlen) {
  const sim_full_start s = {r->cfg->x0_m, r->cfg->v0_mps, r->theta0_rad, r->phi0_rad,
                            10 * r->tol.pos};
  return sim_full_init_state(&r->m, &s, &o->init, x, err, errlen);
}

/* The body parameters: the documented defaults, over them the body keys of
 * the parameter file (and its bases), then --set, then the options; who
 * gave each into where[k] (sparky_body_params' order).  -1 (message) when
 * the file cannot be read or a --set is malformed. */
static int body_params(const full_run *r, const sim_full_opts *o, sparky_body_params *b,
                       cli_body_set *given, char *err, size_t errlen) {
  sparky_body_params_default(&r->cfg->p, b);
  if (cli_params_load_body(r->c->params_used, given, err, errlen) != 0)
    return -1;
  for (size_t i = 0; i < r->c->nsets; ++i)
    if (cli_params_set_body(given, r->c->sets[i], err, errlen) < 0)
      return -1;
  const int opt[CLI_BODY_KEY_COUNT] = {o->jw_given, o->i2_given, o->e_given};
  const double val[CLI_BODY_KEY_COUNT] = {o->J_w_kgm2, o->I2_kgm2, o->restitution};
  static const char *const name[CLI_BODY_KEY_COUNT] = {"--wheel-inertia", "--torso-inertia",
                                                       "--restitution"};
  sparky_real *field[CLI_BODY_KEY_COUNT] = {&b->J_w_kgm2, &b->I2_kgm2, &b->restitution};
  for (int k = 0; k < CLI_BODY_KEY_COUNT; ++k) {
    if (opt[k]) {
      given->given[k] = 1;
      given->value[k] = val[k];
      snprintf(given->where[k], sizeof given->where[k], "%s", name[k]);
    }
    if (given->given[k])
      *field[k] = (sparky_real)given->value[k];
    else
      snprintf(given->where[k], sizeof given->where[k], "the default");
  }
  return 0;
}

/* The first invalid body parameter of b, named with who gave it: each
 * checked by sparky_body_params_check with the others at their (valid)
 * defaults. */
static void body_error(const full_run *r, const sparky_body_params *b, const cli_body_set *given,
                       char *err, size_t errlen) {
  for (int k = 0; k < CLI_BODY_KEY_COUNT; ++k) {
    sparky_body_params one;
    sparky_body_params_default(&r->cfg->p, &one);
    const double v[CLI_BODY_KEY_COUNT] = {(double)b->J_w_kgm2, (double)b->I2_kgm2,
                                          (double)b->restitution};
    sparky_real *field[CLI_BODY_KEY_COUNT] = {&one.J_w_kgm2, &one.I2_kgm2, &one.restitution};
    *field[k] = (sparky_real)v[k];
    const uint32_t bits = sparky_body_params_check(&one);
    if (bits == 0u)
      continue;
    char bv[FMT_SHORTEST_BUF];
    snprintf(err, errlen, "%s = %s (%s): %s", cli_body_keys[k], fmt_num(bv, v[k]), given->where[k],
             k == 2 ? "the restitution must be in [0, 1]"
                    : "an inertia must be finite, at least 0 and at most 1e6 kg m^2");
    return;
  }
  snprintf(err, errlen, "invalid body parameters");
}

static int init_models(full_run *r, const sim_full_opts *o, char *err, size_t errlen) {
  const sparky_params *p = &r->cfg->p;
  sparky_body_params b;
  cli_body_set given;
  if (body_params(r, o, &b, &given, err, errlen) != 0)
    return -1;
  const uint32_t bits = sparky_full_model_init(&r->m, p, &b);
  if (bits != 0u) {
    body_error(r, &b, &given, err, errlen);
    return -1;
  }
  if (r->c->verbose) {
    char b0[FMT_SHORTEST_BUF], b1[FMT_SHORTEST_BUF], b2[FMT_SHORTEST_BUF];
    fprintf(stderr,
            CLI_PROG ": %s: body parameters: J_w = %s kg m^2 (%s), I2 = %s kg m^2 (%s), "
                     "restitution = %s (%s)\n",
            r->c->sub, fmt_num(b0, (double)b.J_w_kgm2), given.where[0],
            fmt_num(b1, (double)b.I2_kgm2), given.where[1], fmt_num(b2, (double)b.restitution),
            given.where[2]);
  }
  sparky_params p_free = *p;
  p_free.mu_w = 0.0;
  (void)sparky_full_model_init(&r->m_free, &p_free, &b); /* valid: mu_w 0 is */
  b.restitution = 0.0;
  (void)sparky_full_model_init(&r->m0, p, &b); /* valid: the set above less its restitution */
  const double w = (double)r->m.scale_N;
  const double len = (double)(p->e_x_m + p->e_y_m);
  /* the mode logic can tell no finer than the integration is accurate */
  const double k = fmax(1e-9, fmax(100.0 * r->cfg->atol, 10.0 * r->cfg->rtol));
  r->tol = (tols){k * w, k * w * len, k, k, k, k * (double)p->g_mps2};
  r->tip_range_rad = sim_full_tip_range_rad(p);
  return 0;
}

/* The coarsest integration the mode logic works with: its tolerances
 * follow the integration's (init_models), and coarser ones blur the
 * contact conditions (several modes consistent at once). */
#define FULL_RTOL_MAX 1e-3
#define FULL_ATOL_MAX 1e-6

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
  if (cfg->rtol > FULL_RTOL_MAX || cfg->atol > FULL_ATOL_MAX) {
    snprintf(err, errlen,
             "--model full: --rtol must be at most %g and --atol at most %g (the contact modes "
             "are told apart to the integration's accuracy: coarser, they are not)",
             FULL_RTOL_MAX, FULL_ATOL_MAX);
    return -1;
  }
  if (!isfinite(cfg->x0_m) || !isfinite(cfg->v0_mps) || fabs(cfg->x0_m) > SPARKY_VALUE_MAX ||
      fabs(cfg->v0_mps) > SPARKY_VALUE_MAX || !(fabs(cfg->u.torque_Nm) <= SPARKY_VALUE_MAX)) {
    snprintf(err, errlen, "--x0, --v0 and --torque must be finite and at most 1e6 in magnitude");
    return -1;
  }
  return 0;
}

/* The source's mode (docs/model.md 10.7): wheels rolling, hand sticking,
 * box flat, its support sliding or at rest. */
static int in_source_mode(const sparky_full_mode *m) {
  return m->wheel == 0 && m->hand == SPARKY_HAND_STICK && m->support == SPARKY_SUPPORT_FLAT;
}

/* --on-violation stop or fail: a constraint of the source's mode ending is
 * the full model leaving that mode; the run ends at the first such change
 * (its event row kept). */
static int stops_here(full_run *r) {
  if (r->cfg->stop_on_violation && !in_source_mode(&r->mode))
    r->stopped = 1;
  return r->stopped;
}

/* Profiles restart the integration at their knots (the inputs' kinks). */
static int has_knots(const sim_config *c) {
  return c->source == SIM_PROFILE || c->source == SIM_TRACK_PROFILE;
}

/* The first knot after t not within rounding of it (CVODE refuses a stop
 * time that close to its start), HUGE_VAL if none. */
static double knot_after(const sim_config *c, double t) {
  if (!has_knots(c))
    return HUGE_VAL;
  const cli_profile *p = c->profile;
  size_t k = cli_profile_next_knot(p, t);
  while (k < p->n && p->t_s[k] - t <= 1e-10 * fmax(1.0, fabs(t)))
    ++k;
  return k < p->n ? p->t_s[k] : HUGE_VAL;
}

/* Integration stops: a profile's knots or a sampler's samples. */
static int has_breaks(const full_run *r) { return has_knots(r->cfg) || r->sampler != NULL; }

/* The time of sample k. */
static double sample_time(const full_run *r, long k) { return (double)k / r->sampler->rate_Hz; }

/* The first knot or sample after t (knot_after). */
static double break_after(const full_run *r, double t) {
  const double knot = knot_after(r->cfg, t);
  if (r->sampler == NULL)
    return knot;
  return fmin(knot, sample_time(r, r->sample_k + 1));
}

/* A sample at t when one is due: the sampler's torque held from t on.  0,
 * or -1 (its message). */
static int take_sample(full_run *r, double t, const double *y, char *err, size_t errlen) {
  if (r->sampler == NULL || t < sample_time(r, r->sample_k + 1) - 1e-10 * fmax(1.0, fabs(t)))
    return 0;
  r->sample_k++;
  sparky_full_state x;
  sparky_full_result f;
  to_state(y, &x);
  const sparky_full_input u = inputs_at(r, t, t, &x, &r->mode, NULL);
  (void)full_eval(&r->m, &x, &r->mode, &u, &f); /* flags: the sampler's */
  const sim_full_sample smp = {t, &x, &r->mode, &u, &f};
  if (r->sampler->sample(r->sampler->ctx, &smp, &r->held_Nm, err, errlen) == 0)
    return 0;
  r->sampler_ended = 1;
  return -1;
}

/* At a knot the controller's torque jumps with the slope fed forward (a
 * torque profile's only bends): the mode is kept while it stays
 * consistent, else chosen again (the event "knot").  Where a velocity
 * plan rests (v_ref 0) with the box at rest to within rounding, it is
 * chosen again all the same: the controller aims by the plan there, where
 * a sliding mode's torque would hold the box creeping on (sim.h, INPUTS).
 * 0 go on, 1 the run ends (r->end), -1 failure. */
static int at_knot(full_run *r, double t, double *y, char *err, size_t errlen) {
  sparky_full_state x;
  sparky_full_result f;
  to_state(y, &x);
  (void)evaluate_at(r, t, t, &x, &r->mode, &f); /* flags: consistent() */
  double v_ref = 1.0, a_ref = 0.0;
  if (r->cfg->source == SIM_TRACK_PROFILE)
    reference(r->cfg, t, t, &v_ref, &a_ref);
  const int plan_rest = v_ref == 0.0 && aim_at(r, &x).floor == 0;
  if (!plan_rest && admissible(r, &f, &x, &r->mode) && consistent(r, &f, &x, &r->mode) &&
      !settle_at_rest(r, t, &x, &r->mode))
    return 0;
  sparky_full_mode next;
  const int got = choose_at_rest(r, t, &x, &next);
  if (got != 1) {
    no_mode_end(r, t, &x, got, "a profile knot", err, errlen);
    return 1;
  }
  const int same = memcmp(&next, &r->mode, sizeof next) == 0;
  r->mode = next;
  project(r, t, &x, &next);
  from_state(&x, y);
  if (same)
    return 0;
  if (add_row(r, t, &x, "knot") != 0) {
    snprintf(err, errlen, "too many rows (at most %u); use a larger --dt-out", MAX_ROWS);
    return -1;
  }
  note_mode(r, t, "knot");
  return 0;
}

/* The roots at t: the controller saturating or no longer (an event row,
 * the mode kept), then a mode change for any other.  0 go on, 1 the run
 * ends (r->end: a jam or an end of the model), -1 failure. */
static int at_roots(full_run *r, double t, double *y, const int *rr, char *err, size_t errlen) {
  if (rr[R_GEOM] < 0) {
    sparky_full_state x;
    sparky_full_result f;
    int k;
    to_state(y, &x);
    (void)evaluate_at(r, t, t, &x, &r->mode, &f); /* flags: checked by rhs */
    (void)geometry_margin(r, &x, &f, &r->mode, &k);
    /* behind the face's plane within its height: the hand is in the box */
    const int inside = k == 1 && fabs(f.h_m) < (double)r->m.base.half_ey_m - 10 * r->tol.pos;
    r->end = inside ? END_HAND_IN_BOX : geometry_end[k];
    snprintf(err, errlen, "%s, which the full model does not model",
             inside ? "the hand is inside the box (it crossed the rear face without an impact)"
                    : geometry_names[k]);
    return 1;
  }
  if (rr[R_SAT] != 0) {
    sparky_full_state x;
    to_state(y, &x);
    if (add_row(r, t, &x, rr[R_SAT] < 0 ? "saturation" : "saturation_cleared") != 0) {
      snprintf(err, errlen, "too many rows (at most %u); use a larger --dt-out", MAX_ROWS);
      return -1;
    }
  }
  /* a margin rising through its root is no event: it only starts below
   * its tolerance where a mode change left it there (a contact an impact
   * closed and the next mode opens with zero velocity, at the gap's root) */
  int rr_fall[ODE_MAX_ROOTS] = {0};
  int any = 0;
  for (int k = 0; k < R_SAT; ++k) {
    rr_fall[k] = rr[k] < 0 ? rr[k] : 0;
    any |= rr_fall[k] != 0;
  }
  return any ? on_root(r, t, y, rr_fall, err, errlen) : 0;
}

/* The run ends at t, a jam or an end of the model (r->end): its row kept,
 * its event the end's. */
static int end_run(full_run *r, double t, const double *y) {
  if (r->end == END_NONE)
    r->end = END_JAM;
  r->end_t = t;
  sparky_full_state x;
  to_state(y, &x);
  return add_row(r, t, &x, end_event[r->end]) != 0 ? -1 : 0;
}

/* The message of a failed CVODE step. */
static void advance_error(const full_run *r, const ode *o, double t, char *err, size_t errlen) {
  if (r->invalid) {
    char names[256];
    snprintf(err, errlen, "at t = %.9g s the model became invalid (%s)", t,
             cli_flag_names(r->invalid_flags & SPARKY_FLAGS_INVALID, names, sizeof names));
  } else {
    snprintf(err, errlen, "%s", ode_message(o));
  }
}

/* One step of the loop below: from t to the next sample, event or knot.
 * 0 go on, 1 the run ends (duration, jam, --on-violation), -1 failure. */
static int step(full_run *r, ode *o, double *t, double *y, long *k, char *err, size_t errlen) {
  const sim_config *cfg = r->cfg;
  const double tout = fmin((double)*k * cfg->dt_out_s, cfg->duration_s);
  int a = ODE_REACHED, rr[ODE_MAX_ROOTS];
  const double knot = break_after(r, *t);
  if (tout - *t > 1e-10 * fmax(1.0, *t)) {
    if (has_breaks(r) && ode_set_stop(o, fmin(knot, cfg->duration_s)) != 0) {
      snprintf(err, errlen, "%s", ode_message(o));
      return -1;
    }
    a = ode_advance(o, tout, t, y, rr);
  }
  if (a < 0) {
    advance_error(r, o, *t, err, errlen);
    return -1;
  }
  int e = a == ODE_ROOT ? at_roots(r, *t, y, rr, err, errlen) : 0;
  if (e == 0 && *t >= knot)
    e = take_sample(r, *t, y, err, errlen);
  if (e == 0 && *t >= knot)
    e = at_knot(r, *t, y, err, errlen);
  if (e != 0)
    return e < 0 || end_run(r, *t, y) != 0 ? -1 : 1;
  if (a == ODE_ROOT && r->events > cfg->max_events) {
    snprintf(err, errlen, "more than %ld events by t = %.9g s (chattering?)", cfg->max_events, *t);
    return -1;
  }
  if (stops_here(r))
    return 1;
  if (a == ODE_ROOT || *t >= knot) {
    r->steps += ode_steps(o);
    r->t_seg = *t;
    if (ode_reinit(o, *t, y) != 0) {
      snprintf(err, errlen, "%s", ode_message(o));
      return -1;
    }
  }
  if (a == ODE_ROOT || (a == ODE_TSTOP && *t < tout))
    return 0;
  sparky_full_state x;
  to_state(y, &x);
  if (add_row(r, tout, &x, NULL) != 0) {
    snprintf(err, errlen, "too many rows (at most %u); use a larger --dt-out", MAX_ROWS);
    return -1;
  }
  *t = tout;
  ++*k;
  return tout >= cfg->duration_s ? 1 : 0;
}

/* The integration from the initial mode to --duration (or a jam, or the
 * first change away from the source's mode with --on-violation). */
static int integrate(full_run *r, double *y, char *err, size_t errlen) {
  const sim_config *cfg = r->cfg;
  const ode_problem pb = {NY, NROOTS, rhs, roots, r};
  ode *o = ode_create(&pb, 0.0, y, cfg->rtol, cfg->atol, err, errlen);
  if (o == NULL)
    return -1;
  double t = 0.0;
  long k = 1;
  int rc = has_breaks(r) ? 0 : (ode_set_stop(o, cfg->duration_s) != 0 ? -1 : 0);
  if (rc != 0)
    snprintf(err, errlen, "%s", ode_message(o));
  while (rc == 0)
    rc = step(r, o, &t, y, &k, err, errlen);
  r->steps += ode_steps(o);
  ode_free(o);
  return rc < 0 ? -1 : 0;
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
#define NCOLS (1 + NY + N_RES + NM + 1 + 3 + 1 + 4 + 2 + 5 + 2)
/* Bits of the column set: --compare's columns, the controller's v_ref. */
#define COLS_COMPARE 1
#define COLS_TRACK 2

static int col_set(const full_run *r) {
  return (r->compare ? COLS_COMPARE : 0) | (r->tracking ? COLS_TRACK : 0);
}

static int columns(out_col *cols, int set) {
  const int compare = (set & COLS_COMPARE) != 0;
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
  if ((set & COLS_TRACK) != 0)
    cols[n++] = (out_col){"v_ref", "m/s", 0};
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
  out_col cols[NCOLS + SIM_FULL_MAX_RECORD_COLS];
  int ncols = columns(cols, col_set(r));
  const size_t own = r->record != NULL ? r->record->ncols : 0;
  for (size_t k = 0; k < own; ++k)
    cols[ncols++] = r->record->cols[k];
  out_writer w;
  out_begin(&w, f, fmt, cols, (size_t)ncols, 0);
  for (size_t i = 0; i < r->n; ++i) {
    const row *rw = &r->rows[i];
    sparky_full_result res;
    ctl_out ctl;
    sparky_full_input u = inputs_at(r, rw->t, rw->t, &rw->x, &rw->mode, &ctl);
    if (r->sampler != NULL)
      u.torque_Nm = (sparky_real)rw->held_Nm;
    const uint32_t fl = full_eval(&r->m, &rw->x, &rw->mode, &u, &res);
    out_cell cells[NCOLS + SIM_FULL_MAX_RECORD_COLS];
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
    cells[n++] = (out_cell){u.torque_Nm, NULL};
    cells[n++] = (out_cell){rw->x.phi_rad + u.arm_rad, NULL};
    cells[n++] = (out_cell){sparky_full_energy(&r->m, &rw->x), NULL};
    if (r->tracking)
      cells[n++] = (out_cell){ctl.v_ref_mps, NULL};
    if (r->compare)
      n += compare_cells(r, rw, cells + n);
    cells[n++] = (out_cell){0.0, wheel_name(rw->mode.wheel)};
    cells[n++] = (out_cell){0.0, hand_name(rw->mode.hand)};
    cells[n++] = (out_cell){0.0, support_name(rw->mode.support)};
    cells[n++] = (out_cell){0.0, floor_name(rw->mode.floor)};
    flag_text(fl, flags, sizeof flags);
    cells[n++] = (out_cell){0.0, flags};
    cells[n++] = (out_cell){0.0, rw->event != NULL ? rw->event : "none"};
    if (own > 0)
      r->record->cells(r->record->ctx, rw->sample_k, cells + n);
    if (out_row(&w, cells) != 0) {
      cli_error("%s: internal error: a non-finite number at t = %.9g s", r->c->sub, rw->t);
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
void sim_full_plot_modes(FILE *f, const char *data, const int col[5]) {
  /* each contact's modes, coloured 1, 2, 3 (4: separated) in this order */
  static const char *const names[4][3] = {{"roll", "slip_fwd", "slip_back"},
                                          {"stick", "slide_up", "slide_down"},
                                          {"flat", "tip_front", "tip_back"},
                                          {"stick", "slide_fwd", "slide_back"}};
  const int t = col[0];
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
    const int c = col[k + 1];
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
  const int cmp = col_set(r);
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
  const int modes[5] = {t, col_of(cmp, "wheels"), col_of(cmp, "hand"), col_of(cmp, "box"),
                        col_of(cmp, "box_floor")};
  sim_full_plot_modes(f, data, modes);
  fputs("unset multiplot\n", f);
}

int sim_full_record_col(const sim_full_record *rec, const char *name) {
  const int n = col_of(0, name);
  if (n > 0)
    return n;
  out_col cols[NCOLS];
  const int own0 = columns(cols, 0);
  for (size_t k = 0; k < rec->ncols; ++k)
    if (strcmp(rec->cols[k].name, name) == 0)
      return own0 + (int)k + 1;
  return 0;
}

/* The plot of a sampled run: the sampler's when it has one. */
static void plot_run(FILE *f, const char *data, void *ctx) {
  const full_run *r = ctx;
  if (r->record != NULL && r->record->plot != NULL)
    r->record->plot(f, data, r->record->ctx);
  else
    plot_full(f, data, ctx);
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
  sim_config qc = *r->cfg; /* at the full model's start pose (without --theta, source_theta) */
  if (!has_knots(&qc))
    qc.u.theta_rad = (sparky_real)r->theta0_rad;
  const int rc = sim_run(&qc, qs_sink, r, &res, err, errlen);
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
          CLI_PROG ": %s: --compare: the full and the quasi-static model differ by up to "
                   "%.6g m in x (t = %.6g s) and %.6g m/s in v (t = %.6g s); ",
          r->c->sub, dx, tx, dv, tv);
  if (left < 0)
    fprintf(stderr, "the full model stays in the source's mode (wheels rolling, hand sticking, box "
                    "flat and sliding) throughout\n");
  else
    fprintf(stderr, "the full model is out of the source's mode from t = %.9g s\n", left);
  if (res.jammed)
    fprintf(stderr, CLI_PROG ": %s: --compare: the quasi-static run jammed at t = %.9g s\n",
            r->c->sub, res.jam_t_s);
  return 0;
}

/* The link angle of the source's configuration: the hand at the contact
 * height l_L above the box's centre, cos(theta) = (e_y/2 + l_L - r1) / l2;
 * fallback where no angle reaches it. */
static double source_theta(const sparky_params *p, double fallback) {
  const double c = (0.5 * (double)p->e_y_m + (double)p->l_L_m - (double)p->r1_m) / (double)p->l2_m;
  return fabs(c) < 1.0 ? acos(c) : fallback;
}

/* The start pose and the arm's angle: --theta (default the source's
 * configuration's, source_theta) and --phi, or a profile's first knot
 * (t = 0).  The arm is rigid: a profile whose theta - phi
 * changes is refused; its later theta and phi are not followed (the pitch
 * is a state), said on stderr. */
static int start_pose(full_run *r, char *err, size_t errlen) {
  const sim_config *cfg = r->cfg;
  r->theta0_rad = (double)cfg->u.theta_rad;
  r->phi0_rad = (double)cfg->u.phi_rad;
  if (has_knots(cfg)) {
    sparky_input in;
    cli_profile_at(cfg->profile, 0.0, &in);
    r->theta0_rad = (double)in.theta_rad;
    r->phi0_rad = (double)in.phi_rad;
  }
  if (!has_knots(cfg) && !r->c->theta_given)
    r->theta0_rad = source_theta(&cfg->p, r->theta0_rad);
  r->arm_rad = r->theta0_rad - r->phi0_rad;
  if (!has_knots(cfg))
    return 0;
  const cli_profile *p = cfg->profile;
  int moves = 0;
  for (size_t k = 0; k < p->n; ++k) {
    const double arm = p->theta_rad[k] - p->phi_rad[k];
    if (fabs(arm - r->arm_rad) > 1e-9) {
      char bt[FMT_SHORTEST_BUF], b0[FMT_SHORTEST_BUF], b1[FMT_SHORTEST_BUF];
      snprintf(err, errlen,
               "profile knot %zu (t=%s s): theta - phi = %s, at t = 0 %s: the full model holds the "
               "arm rigid (theta - phi fixed by its joints)",
               k + 1, fmt_num(bt, p->t_s[k]), fmt_num(b0, arm), fmt_num(b1, r->arm_rad));
      return -1;
    }
    moves |= p->phi_rad[k] != r->phi0_rad;
  }
  if (moves && !r->c->quiet)
    fprintf(stderr,
            CLI_PROG ": %s: --model full: the profile's theta and phi give the start pose "
                     "(t = 0); their later values are not followed (the pitch is a state)\n",
            r->c->sub);
  return 0;
}

/* The controller's settings, as the quasi-static simulate checks them. */
static int check_controller(const sim_config *cfg, char *err, size_t errlen) {
  if (cfg->source != SIM_TRACK && cfg->source != SIM_TRACK_PROFILE)
    return 0;
  if (!(cfg->gain_per_s > 0.0) || cfg->gain_per_s > SPARKY_VALUE_MAX ||
      !(fabs(cfg->v_ref_mps) <= SPARKY_VALUE_MAX)) {
    snprintf(err, errlen,
             "--gain must be positive, --gain and --track-velocity finite and at most "
             "1e6 in magnitude");
    return -1;
  }
  for (size_t k = 0; cfg->source == SIM_TRACK_PROFILE && k < cfg->profile->n; ++k) {
    if (!(fabs(cfg->profile->v_mps[k]) <= SPARKY_VALUE_MAX)) {
      char bt[FMT_SHORTEST_BUF];
      snprintf(err, errlen, "profile knot %zu (t=%s s): v must be at most 1e6 m/s in magnitude",
               k + 1, fmt_num(bt, cfg->profile->t_s[k]));
      return -1;
    }
  }
  return 0;
}

/* The torque applied beyond T_max (constant, or at a profile's knots),
 * said on stderr: the full model applies it all the same. */
static void note_torque(const full_run *r) {
  const sim_config *cfg = r->cfg;
  if (r->c->quiet)
    return;
  const double Tmax = (double)cfg->p.T_max_Nm;
  if (cfg->source == SIM_CONST && fabs(cfg->u.torque_Nm) > Tmax)
    fprintf(stderr,
            CLI_PROG ": %s: the torque %.9g N*m exceeds T_max %.9g N*m (applied all the same)\n",
            r->c->sub, (double)cfg->u.torque_Nm, Tmax);
  if (cfg->source != SIM_PROFILE)
    return;
  /* linear between knots: the largest |T| of the run is at a knot inside
   * it or at one of its ends */
  const cli_profile *p = cfg->profile;
  double worst = 0.0, worst_t = 0.0;
  for (size_t k = 0; k <= p->n + 1; ++k) {
    const double t = k < p->n ? p->t_s[k] : (k == p->n ? 0.0 : cfg->duration_s);
    if (t < 0.0 || t > cfg->duration_s)
      continue;
    sparky_input in;
    cli_profile_at(p, t, &in);
    if (fabs((double)in.torque_Nm) > fabs(worst)) {
      worst = (double)in.torque_Nm;
      worst_t = t;
    }
  }
  if (fabs(worst) > Tmax)
    fprintf(stderr,
            CLI_PROG ": %s: the profile's torque exceeds T_max %.9g N*m, up to %.9g N*m at t "
                     "= %.9g s (applied all the same)\n",
            r->c->sub, Tmax, worst, worst_t);
}

/* With a controller: its saturation, infeasibility and tracking error as
 * the quasi-static simulate reports them (sim_report), from the rows. */
static void report_controller(const full_run *r) {
  if (!r->tracking || r->c->quiet)
    return;
  sim_report rep;
  sim_report_init(&rep, r->cfg);
  for (size_t i = 0; i < r->n; ++i) {
    const row *rw = &r->rows[i];
    ctl_out k;
    (void)inputs_at(r, rw->t, rw->t, &rw->x, &rw->mode, &k);
    sim_sample s;
    memset(&s, 0, sizeof s);
    s.t_s = rw->t;
    s.x_m = rw->x.x_m;
    s.v_mps = rw->x.v_mps;
    s.v_ref_mps = k.v_ref_mps;
    s.violated = k.sat_Nm < -r->tol.force ? 1u << SIM_V_SATURATION : 0u;
    s.no_feasible_torque = k.no_feasible;
    s.event = rw->event;
    sim_report_add(&rep, &s);
  }
  (void)sim_report_print(&rep, stderr);
}

/* What the margins' failing at the start mean (margin_names' order). */
static const char *const margin_meaning[NM] = {
    "the wheels would leave the floor (F_Wy < 0; a hop is not modelled)",
    "the wheels cannot roll (|F_Wx| > mu_w F_Wy)",
    "the wheels slip against their direction",
    "the hand would have to pull the box",
    "the hand's force leaves its friction cone",
    "the hand slides against its direction",
    "the hand is inside the box",
    "the box would leave the floor (F_Oy < 0)",
    "the box would tip forward",
    "the box would tip backward",
    "the box's tilt has the other sign",
    "the box's support leaves its friction cone",
    "the box slides against its direction"};

/* The force margins of f below their tolerance (bits as applies). */
static uint32_t failing_margins(const full_run *r, const sparky_full_result *f) {
  const double *mg = margin_array(f);
  uint32_t bits = 0u;
  for (int k = 0; k < NM; ++k) {
    const int kind = margin_kind[k];
    if ((f->applies & (1u << k)) != 0u && kind < 2 && mg[k] < -0.1 * kind_tol(&r->tol, kind))
      bits |= 1u << k;
  }
  return bits;
}

/* Why the mode md fails at the start (f its evaluation), appended to buf. */
static void append_reason(const full_run *r, const sparky_full_mode *md,
                          const sparky_full_result *f, char *buf, size_t len) {
  const uint32_t bits = failing_margins(r, f);
  const char *why = "its relative motions would start against the mode";
  if ((f->flags & SPARKY_FLAG_ILL_POSED) != 0u)
    why = "ill_posed (friction jamming, or slipping wheels without inertia)";
  else if ((f->flags & SPARKY_FLAGS_INVALID) != 0u)
    why = "the model is invalid there";
  for (int k = NM - 1; k >= 0; --k)
    if ((bits & (1u << k)) != 0u && (f->flags & SPARKY_FLAGS_INVALID) == 0u)
      why = margin_meaning[k];
  const size_t u = strlen(buf);
  snprintf(buf + u, len - u, "%swheels %s, hand %s, box %s, support %s: %s", u > 0 ? "; " : "",
           wheel_name(md->wheel), hand_name(md->hand), support_name(md->support),
           floor_name(md->floor), why);
}

/* Why no mode is consistent at the start: the condition every mode that
 * fits the state's motion fails, or the wheels that can neither roll nor
 * (J_w = 0) slip, or else each fitting mode's (the first three). */
static void explain_no_start(const full_run *r, const sparky_full_state *x, char *err,
                             size_t errlen) {
  const sparky_full_mode aim = aim_at(r, x);
  const sparky_full_input u = inputs_at(r, 0.0, 0.0, x, &aim, NULL);
  uint32_t common = ~0u, rolling = ~0u;
  int fitting = 0;
  char each[600] = "";
  for (int i = 0; i < N_MODES; ++i) {
    sparky_full_mode md;
    sparky_full_result f;
    nth_mode(i, &md);
    (void)full_eval(&r->m, x, &md, &u, &f); /* flags: below */
    if (!admissible(r, &f, x, &md))
      continue;
    const uint32_t bits = failing_margins(r, &f);
    if ((f.flags & SPARKY_FLAGS_INVALID) == 0u)
      common &= bits;
    if (md.wheel == 0)
      rolling &= bits;
    if (fitting++ < 3)
      append_reason(r, &md, &f, each, sizeof each);
  }
  const double jw = (double)r->m.b.J_w_kgm2;
  if (fitting && (rolling & SPARKY_FULL_M_WHEEL_SLIP) != 0u && jw < SPARKY_VALUE_MIN) {
    char bj[FMT_SHORTEST_BUF];
    snprintf(err, errlen,
             "at t = 0 the wheels cannot roll (the floor's friction mu_w F_Wy is less than the "
             "|F_Wx| rolling needs) and slipping needs a wheel inertia J_w of at least %g kg m^2 "
             "(here %s: --wheel-inertia or the key J_w): no physical start",
             SPARKY_VALUE_MIN, fmt_num(bj, jw));
    return;
  }
  for (int k = 0; fitting && common != ~0u && k < NM; ++k) {
    if ((common & (1u << k)) != 0u) {
      snprintf(err, errlen,
               "at t = 0 no contact mode is consistent: in every mode that fits the initial "
               "motion %s (margin_%s): no physical start",
               margin_meaning[k], margin_names[k]);
      return;
    }
  }
  snprintf(err, errlen,
           "at t = 0 no contact mode is consistent with the initial state and inputs (%d modes "
           "fit its motion%s%s%s): no physical start (jam)",
           fitting, fitting > 0 ? ": " : "", each, fitting > 3 ? "; ..." : "");
}

/* A start with the hand on the face moving into it: an impact at t = 0
 * (the hand's velocity makes it, as at an event).  0 none, 1 done (the
 * state before it a row), -1 no consistent outcome (message). */
static int start_impact(full_run *r, sparky_full_state *x, char *err, size_t errlen) {
  sparky_full_result f;
  (void)evaluate_at(r, 0.0, 0.0, x, &r->mode, &f); /* flags: choose_mode's */
  if (r->mode.hand != SPARKY_HAND_SEPARATED || fabs(f.gap_m) > 10 * r->tol.pos ||
      !(f.gap_dot_mps < -10 * r->tol.vel))
    return 0;
  if (add_row(r, 0.0, x, NULL) != 0) {
    snprintf(err, errlen, "out of memory");
    return -2;
  }
  sparky_full_result imp;
  memset(&imp, 0, sizeof imp);
  const double energy_before = (double)sparky_full_energy(&r->m, x);
  const int im = impact(r, 0.0, x, 1, 0, HOP_MAX_M, &imp);
  if (im > 0)
    note_impact(r, 0.0, &imp, energy_before, (double)sparky_full_energy(&r->m, x));
  if (im < 0) {
    snprintf(err, errlen,
             "at t = 0 the hand moves into the box's face (the gap's rate %.9g m/s at gap 0): an "
             "impact with no consistent outcome: no physical start",
             f.gap_dot_mps);
    return -1;
  }
  return 1;
}

/* The mode at t = 0 (chosen by choose_mode, as at an event); -1 (message)
 * without a physical start. */
static int start_mode(full_run *r, sparky_full_state *x, char *err, size_t errlen) {
  const int got = choose_mode(r, 0.0, x, &r->mode);
  if (got == 0)
    explain_no_start(r, x, err, errlen);
  else if (got != 1)
    snprintf(err, errlen,
             "at t = 0 several contact modes with different motions are consistent (the "
             "Painleve case: friction jamming): no physical start (jam)");
  return got == 1 ? 0 : -1;
}

/* The start: the mode at t = 0 (after an impact where the hand moves into
 * the face), its rows, the controller saturated from the start.  0, -1
 * (message) without a physical start, -2 out of memory. */
static int start(full_run *r, sparky_full_state *x, char *err, size_t errlen) {
  if (start_mode(r, x, err, errlen) != 0)
    return -1;
  const int im = start_impact(r, x, err, errlen);
  if (im < 0)
    return im;
  if (im > 0 && start_mode(r, x, err, errlen) != 0)
    return -1;
  project(r, 0.0, x, &r->mode);
  ctl_out k;
  (void)inputs_at(r, 0.0, 0.0, x, &r->mode, &k);
  if ((im == 0 && add_row(r, 0.0, x, NULL) != 0) ||
      add_row(r, 0.0, x, im > 0 ? "impact" : "start") != 0 ||
      (r->tracking && k.sat_Nm < -r->tol.force && add_row(r, 0.0, x, "saturation") != 0)) {
    snprintf(err, errlen, "out of memory");
    return -2;
  }
  note_mode(r, 0.0, im > 0 ? "impact" : "start");
  return 0;
}

/* What is refused before the run: a lift mode, bad settings. */
static int check_command(const cli_common *c, const sim_config *cfg, char *err, size_t errlen) {
  if (c->mode_given && cfg->mode != SPARKY_MODE_PUSH) {
    snprintf(err, errlen,
             "--model full: --mode %s is not available (the full model is the side push: the hand "
             "on the box's rear face; the lift modes' corner holds are not part of it)",
             sparky_mode_name(cfg->mode));
    return -1;
  }
  return check_settings(cfg, err, errlen) != 0 || check_controller(cfg, err, errlen) != 0 ? -1 : 0;
}

/* After the run (not with -q, nor with --on-violation stop or fail, which
 * say where they end it): where the full model first left the source's
 * mode, and how many mode changes followed (the event column, -v). */
static void note_left_mode(const full_run *r) {
  if (r->c->quiet || r->cfg->stop_on_violation)
    return;
  size_t first = r->n, changes = 0;
  for (size_t i = 0; i < r->n; ++i) {
    const row *rw = &r->rows[i];
    if (first == r->n && !in_source_mode(&rw->mode))
      first = i;
    if (i > 0 && memcmp(&rw->mode, &r->rows[i - 1].mode, sizeof rw->mode) != 0)
      changes++;
  }
  if (first == r->n)
    return;
  const row *rw = &r->rows[first];
  fprintf(stderr,
          CLI_PROG ": %s: the full model leaves the source's mode at t = %.9g s (wheels %s, "
                   "hand %s, box %s); %zu mode changes in the run (the event column; -v names "
                   "each)\n",
          r->c->sub, rw->t, wheel_name(rw->mode.wheel), hand_name(rw->mode.hand),
          support_name(rw->mode.support), changes);
}

/* After the run (not with -q): where --on-violation ended it. */
static void note_stop(const full_run *r, const sim_full_opts *o) {
  if (!r->stopped || r->c->quiet)
    return;
  const row *last = &r->rows[r->n - 1];
  fprintf(stderr,
          CLI_PROG ": %s: the run ends at t = %.6g s, where the full model leaves the "
                   "source's mode (wheels %s, hand %s, box %s; --on-violation %s)\n",
          r->c->sub, last->t, wheel_name(last->mode.wheel), hand_name(last->mode.hand),
          support_name(last->mode.support), o->fail_on_violation ? "fail" : "stop");
}

/* The run of sim_full_command(), its torque from s when not NULL, rec's
 * columns and plot when not NULL. */
static int run_full(const cli_common *c, const sim_config *cfg, const sim_full_opts *o,
                    const sim_full_sampler *s, const sim_full_record *rec, int *stopped) {
  char err[1024];
  *stopped = 0;
  full_run r;
  memset(&r, 0, sizeof r);
  r.c = c;
  r.cfg = cfg;
  r.sampler = s;
  r.record = s != NULL ? rec : NULL;
  r.sample_k = -1; /* the first at t = 0 */
  r.tracking = cfg->source == SIM_TRACK || cfg->source == SIM_TRACK_PROFILE;
  if (s != NULL && (o->compare || (rec != NULL && rec->ncols > SIM_FULL_MAX_RECORD_COLS))) {
    cli_error("%s: %s", c->sub,
              o->compare ? "a sampled torque: not with --compare"
                         : "internal error: too many columns of the sampler");
    return CLI_USAGE;
  }
  sparky_full_state x;
  if (check_command(c, cfg, err, sizeof err) != 0 || start_pose(&r, err, sizeof err) != 0 ||
      init_models(&r, o, err, sizeof err) != 0 || initial_state(&r, o, &x, err, sizeof err) != 0) {
    cli_error("%s: %s", c->sub, err);
    return CLI_USAGE;
  }
  if (s != NULL)
    x.xb_m += s->box_gap_m;
  const int st = start(&r, &x, err, sizeof err);
  if (st != 0) {
    cli_error("%s: %s", c->sub, err);
    free(r.rows);
    return st == -1 ? CLI_USAGE : CLI_RUNTIME;
  }
  note_torque(&r);
  double y[NY];
  from_state(&x, y);
  /* the first sample at t = 0, in the mode chosen there without it */
  if (s != NULL && (take_sample(&r, 0.0, y, err, sizeof err) != 0 ||
                    at_knot(&r, 0.0, y, err, sizeof err) != 0)) {
    cli_error("%s: %s", c->sub, err);
    free(r.rows);
    return CLI_RUNTIME;
  }
  if (!stops_here(&r) && integrate(&r, y, err, sizeof err) != 0) {
    cli_error("%s: %s%s", c->sub, err, r.sampler_ended ? "; the run ends there" : "");
    if (!r.sampler_ended) {
      free(r.rows);
      return CLI_RUNTIME;
    }
  }
  if (r.end == END_JAM)
    cli_error("%s: jam at t = %.9g s: %s; the run ends there", c->sub, r.end_t, err);
  else if (r.end != END_NONE)
    cli_error("%s: end of the model at t = %.9g s (%s): %s; the run ends there", c->sub, r.end_t,
              end_event[r.end], err);
  report_controller(&r);
  note_stop(&r, o);
  note_left_mode(&r);
  *stopped = r.stopped;
  r.compare = o->compare;
  if (r.compare && o->init.any && !c->quiet)
    fprintf(stderr,
            CLI_PROG ": %s: --compare: the quasi-static model starts from --x0 --v0 "
                     "alone (robot and box together, in contact), not from the full "
                     "model's initial-state options\n",
            c->sub);
  if (r.compare && run_compare(&r, err, sizeof err) != 0) {
    cli_error("%s: --compare: the quasi-static model: %s", c->sub, err);
    free(r.rows);
    free(r.qs);
    return CLI_RUNTIME;
  }
  if (c->verbose)
    fprintf(stderr, CLI_PROG ": %s: full model: %zu rows, %ld events, %ld CVODE steps\n", c->sub,
            r.n, r.events, r.steps);
  int rc = cli_emit(c, write_rows, &r, plot_run, &r);
  free(r.rows);
  free(r.qs);
  if (rc == CLI_OK && r.stopped && o->fail_on_violation)
    rc = CLI_VIOLATION;
  if (rc == CLI_OK && r.sampler_ended)
    rc = CLI_RUNTIME;
  if (rc == CLI_OK && r.end != END_NONE)
    rc = r.end == END_JAM ? CLI_JAM : CLI_MODEL_END;
  return rc;
}

int sim_full_command(const cli_common *c, const sim_config *cfg, const sim_full_opts *o,
                     int *stopped) {
  return run_full(c, cfg, o, NULL, NULL, stopped);
}

int sim_full_command_sampled(const cli_common *c, const sim_config *cfg, const sim_full_opts *o,
                             const sim_full_sampler *s, int *stopped) {
  return run_full(c, cfg, o, s, NULL, stopped);
}

int sim_full_command_recorded(const cli_common *c, const sim_config *cfg, const sim_full_opts *o,
                              const sim_full_sampler *s, const sim_full_record *rec, int *stopped) {
  return run_full(c, cfg, o, s, rec, stopped);
}
