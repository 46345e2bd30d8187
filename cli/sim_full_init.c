/* sim_full_init.c - the full model's initial state (sim_full_init.h). */
#include "sim_full_init.h"

#include <math.h>
#include <string.h>

#include "cli.h"
#include "fmt_shortest.h"

const char *const sim_full_init_names[SFI_COUNT] = {"gap0",        "box-y0",         "box-tilt0",
                                                    "box-v0",      "box-tilt-rate0", "phi-rate0",
                                                    "wheel-slip0", "wheel-angle0"};

/* The largest magnitude of each option: the tilt as the library's sin/cos
 * domain, the rest (the wheels' angle too: it enters no force, and the
 * library sees it modulo 2 pi) as its values. */
static double option_max(int k) { return k == SFI_TILT ? SPARKY_TRIG_MAX_RAD : SPARKY_VALUE_MAX; }

int sim_full_init_option(int k, const char *arg, sim_full_init *o) {
  double v = 0.0;
  if (k < 0 || k >= SFI_COUNT ||
      cli_number_option("simulate", sim_full_init_names[k], arg, &v) != CLI_OK)
    return CLI_USAGE;
  if (!(fabs(v) <= option_max(k))) {
    cli_error("simulate: --%s %s: must be at most %s in magnitude", sim_full_init_names[k], arg,
              option_max(k) == SPARKY_VALUE_MAX ? "1e6" : "4096 rad");
    return CLI_USAGE;
  }
  o->given[k] = 1;
  o->value[k] = v;
  o->any = 1;
  return CLI_OK;
}

void sim_full_init_usage(FILE *f) {
  fputs("  The initial state (--model full; default the source's configuration at rest,\n"
        "  in contact; with --x0 --v0 --theta --phi):\n"
        "  --phi-rate0 W        torso pitch rate, rad/s (default 0)\n"
        "  --wheel-slip0 S      the wheels' slip v - r1 psi', m/s (default 0: rolling;\n"
        "                       slipping needs J_w > 0)\n"
        "  --wheel-angle0 A     the wheels' angle psi, rad (default 0; no effect on the\n"
        "                       motion, at most 1e6 in magnitude)\n"
        "  --gap0 G             gap from the hand to the box's rear face, m, >= 0 (default\n"
        "                       0: in contact); the box's x follows\n"
        "  --box-tilt0 B        the box's tilt, rad, positive forward, within its tipping\n"
        "                       range |B| < atan(e_x / e_y) (default 0: flat); it stands\n"
        "                       on the edge it tilts about\n"
        "  --box-tilt-rate0 W   the box's tilt rate, rad/s (default 0; from flat it lifts\n"
        "                       onto the edge it turns about)\n"
        "  --box-v0 V           the box centre's x velocity, m/s (default: in contact the\n"
        "                       hand's pace, the gap's rate 0, e.g. --v0; with a gap 0);\n"
        "                       its y velocity follows from its tilt rate\n"
        "  --box-y0 Y           the box centre's height, m: it must stand on the floor\n"
        "                       (default: e_y/2 flat, higher on an edge)\n",
        f);
}

/* The box's frame at tilt b: f forward along its bottom, u up along its faces. */
typedef struct frame {
  double fx, fy, ux, uy;
} frame;

static frame box_frame(double b) { return (frame){cos(b), -sin(b), sin(b), cos(b)}; }

/* The value of option k if given, else dflt. */
static double opt_or(const sim_full_init *o, int k, double dflt) {
  return o->given[k] ? o->value[k] : dflt;
}

/* The box's tilt and its edge on the floor: J_w, the tipping range. */
static int check_options(const sparky_full_model *m, const sim_full_init *o, char *err,
                         size_t errlen) {
  const sparky_params *p = &m->base.p;
  char b0[FMT_SHORTEST_BUF], b1[FMT_SHORTEST_BUF];
  const double tip = sim_full_tip_range_rad(p);
  const double b = opt_or(o, SFI_TILT, 0.0);
  if (fabs(b) >= tip) {
    snprintf(err, errlen,
             "--box-tilt0 %s: beyond the box's tipping range (|tilt| < atan(e_x / e_y) = %s rad, "
             "its centre over the edge it stands on): past it the box falls over onto a face, "
             "which the full model does not model",
             fmt_num(b0, b), fmt_num(b1, tip));
    return -1;
  }
  if (opt_or(o, SFI_GAP, 0.0) < 0.0) {
    snprintf(err, errlen,
             "--gap0 %s: the hand is inside the box (penetration): the gap from the hand to the "
             "box's rear face must be at least 0",
             fmt_num(b0, o->value[SFI_GAP]));
    return -1;
  }
  if (opt_or(o, SFI_WHEEL_SLIP, 0.0) != 0.0 && (double)m->b.J_w_kgm2 < SPARKY_VALUE_MIN) {
    snprintf(err, errlen,
             "--wheel-slip0 %s: slipping wheels need a wheel inertia J_w of at least %g kg m^2 "
             "(here %s: --wheel-inertia or the key J_w); without inertia they would spin up at "
             "once",
             fmt_num(b0, o->value[SFI_WHEEL_SLIP]), SPARKY_VALUE_MIN,
             fmt_num(b1, (double)m->b.J_w_kgm2));
    return -1;
  }
  return 0;
}

/* The hand L's position and velocity for the robot's start. */
static void hand_motion(const sparky_params *p, const sim_full_start *s, double phi_rate,
                        double L[2], double Ld[2]) {
  const double l2 = (double)p->l2_m, th = s->theta_rad;
  L[0] = s->x0_m + l2 * sin(th);
  L[1] = (double)p->r1_m + l2 * cos(th);
  Ld[0] = s->v0_mps + l2 * cos(th) * phi_rate;
  Ld[1] = -l2 * sin(th) * phi_rate;
}

/* The hand above the floor and at the height of the box's rear face
 * (h: along the face from the box's centre). */
static int check_hand(const sparky_params *p, const sim_full_start *s, const double L[2], double h,
                      char *err, size_t errlen) {
  char b0[FMT_SHORTEST_BUF], b1[FMT_SHORTEST_BUF];
  if (L[1] < -s->tol_m) {
    snprintf(err, errlen,
             "theta=%s: the hand is below the floor (at height r1 + l2 cos(theta) = %s m: "
             "penetration)",
             fmt_num(b0, s->theta_rad), fmt_num(b1, L[1]));
    return -1;
  }
  const double hey = 0.5 * (double)p->e_y_m;
  if (fabs(h) > hey + s->tol_m) {
    char b2[FMT_SHORTEST_BUF], b3[FMT_SHORTEST_BUF];
    snprintf(err, errlen,
             "theta=%s: the hand (at height %s m, %s m from the box's centre along its rear "
             "face) does not touch the box's rear face (at most e_y/2 = %s m from its centre): "
             "the face is the full model's only hand contact",
             fmt_num(b0, s->theta_rad), fmt_num(b1, L[1]), fmt_num(b2, h), fmt_num(b3, hey));
    return -1;
  }
  return 0;
}

double sim_full_tip_range_rad(const sparky_params *p) {
  return atan2((double)p->e_x_m, (double)p->e_y_m);
}

double sim_full_wheel_clearance_m(const sparky_params *p, const sparky_full_state *x) {
  const frame F = box_frame(x->beta_rad);
  const double dx = x->x_m - x->xb_m, dy = (double)p->r1_m - x->yb_m;
  const double a = dx * F.fx + dy * F.fy, c = dx * F.ux + dy * F.uy;
  const double hx = 0.5 * (double)p->e_x_m, hy = 0.5 * (double)p->e_y_m;
  const double ca = fmax(-hx, fmin(hx, a)), cc = fmax(-hy, fmin(hy, c));
  return hypot(a - ca, c - cc) - (double)p->r1_m;
}

/* The wheels (a disc of radius r1 about the axle) outside the box. */
static int check_wheels(const sparky_params *p, const sparky_full_state *x, double tol, char *err,
                        size_t errlen) {
  const double clear = sim_full_wheel_clearance_m(p, x);
  if (clear >= -tol)
    return 0;
  char b0[FMT_SHORTEST_BUF], b1[FMT_SHORTEST_BUF];
  snprintf(err, errlen,
           "the wheels are inside the box (penetration: the axle %s m from it, the wheels' "
           "radius r1 = %s m); the hand reaches too little ahead of the axle for this gap and "
           "tilt",
           fmt_num(b0, clear + (double)p->r1_m), fmt_num(b1, (double)p->r1_m));
  return -1;
}

/* --box-y0 against the height the floor gives the box. */
static int check_box_height(const sim_full_init *o, double yb_floor, double tol, char *err,
                            size_t errlen) {
  if (!o->given[SFI_BOX_Y])
    return 0;
  const double d = o->value[SFI_BOX_Y] - yb_floor;
  if (fabs(d) <= tol)
    return 0;
  char b0[FMT_SHORTEST_BUF], b1[FMT_SHORTEST_BUF];
  if (d < 0.0)
    snprintf(err, errlen,
             "--box-y0 %s: the box is below the floor (penetration: standing on the floor at its "
             "tilt its centre is at %s m)",
             fmt_num(b0, o->value[SFI_BOX_Y]), fmt_num(b1, yb_floor));
  else
    snprintf(err, errlen,
             "--box-y0 %s: the box is above the floor (standing on it at its tilt its centre is "
             "at %s m): the full model keeps the box on the floor, a drop is not modelled",
             fmt_num(b0, o->value[SFI_BOX_Y]), fmt_num(b1, yb_floor));
  return -1;
}

/* Every field within the model's range (sparky_full_state). */
static int check_range(const sparky_full_state *x, char *err, size_t errlen) {
  static const char *const what[12] = {
      "x (--x0)",
      "phi",
      "xb (from --x0 --theta --gap0)",
      "yb",
      "beta",
      "psi (--wheel-angle0)",
      "v (--v0)",
      "phi_dot (--phi-rate0)",
      "vbx (--box-v0, or the hand's pace)",
      "vby (from --box-tilt-rate0)",
      "beta_dot (--box-tilt-rate0)",
      "psi_dot, the wheels' rate (v - wheel slip) / r1 (--v0 --wheel-slip0),"};
  const double *y = &x->x_m;
  for (int k = 0; k < 12; ++k) {
    const int angle = k == 1 || k == 4; /* psi enters no sin or cos */
    const double lim = angle ? SPARKY_TRIG_MAX_RAD : SPARKY_VALUE_MAX;
    if (fabs(y[k]) <= lim)
      continue;
    char b0[FMT_SHORTEST_BUF];
    snprintf(err, errlen,
             "the initial %s = %s is beyond the full model's range (at most %s in magnitude)",
             what[k], fmt_num(b0, y[k]), angle ? "4096 rad" : "1e6");
    return -1;
  }
  return 0;
}

int sim_full_init_state(const sparky_full_model *m, const sim_full_start *s, const sim_full_init *o,
                        sparky_full_state *x, char *err, size_t errlen) {
  const sparky_params *p = &m->base.p;
  memset(x, 0, sizeof *x);
  if (check_options(m, o, err, errlen) != 0)
    return -1;
  const double b = opt_or(o, SFI_TILT, 0.0), bd = opt_or(o, SFI_TILT_RATE, 0.0);
  const double w = opt_or(o, SFI_PHI_RATE, 0.0), gap = opt_or(o, SFI_GAP, 0.0);
  const double hx = 0.5 * (double)p->e_x_m, hy = 0.5 * (double)p->e_y_m;
  /* the edge the box stands on: the one it tilts (or, flat, turns) about */
  const double side = b > 0.0 ? 1.0 : (b < 0.0 ? -1.0 : (bd > 0.0 ? 1.0 : (bd < 0.0 ? -1.0 : 0.0)));
  const double c = side * hx;
  const double yb = c * sin(b) + hy * cos(b);
  const frame F = box_frame(b);
  double L[2], Ld[2];
  hand_motion(p, s, w, L, Ld);
  /* the gap -(L - G).f - e_x/2 gives the box's x */
  const double dy = L[1] - yb;
  const double xb = L[0] + (gap + hx + dy * F.fy) / F.fx;
  const double h = (L[0] - xb) * F.ux + dy * F.uy;
  if (check_hand(p, s, L, h, err, errlen) != 0)
    return -1;
  /* the support edge stays on the floor: P = G + c f - (e_y/2) u, P'_y = 0 */
  const double vby = bd * (c * cos(b) - hy * sin(b));
  /* the gap's rate -L'.f + G'.f + beta' h, 0 at the hand's pace */
  const double Lf = Ld[0] * F.fx + Ld[1] * F.fy;
  const double vbx = opt_or(o, SFI_BOX_V, gap > 0.0 ? 0.0 : (Lf - vby * F.fy - bd * h) / F.fx);
  *x = (sparky_full_state){
      s->x0_m,   s->phi_rad,
      xb,        o->given[SFI_BOX_Y] ? o->value[SFI_BOX_Y] : yb,
      b,         opt_or(o, SFI_WHEEL_ANG, 0.0),
      s->v0_mps, w,
      vbx,       vby,
      bd,        (s->v0_mps - opt_or(o, SFI_WHEEL_SLIP, 0.0)) / (double)p->r1_m};
  if (check_box_height(o, yb, s->tol_m, err, errlen) != 0 ||
      check_wheels(p, x, s->tol_m, err, errlen) != 0 || check_range(x, err, errlen) != 0)
    return -1;
  return 0;
}
