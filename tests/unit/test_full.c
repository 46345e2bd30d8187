/* test_full.c - the full planar dynamics (sparky/full.h): the source's mode
 * against the closed form (with and without wheel inertia), energy along
 * integrated motions, impacts, and bad input of every kind. */
#include <math.h>
#include <stdio.h>
#include <string.h>

#include "sparky/full.h"
#include "testutil.h"

#if SPARKY_REAL_IS_FLOAT
/* the 5x5 elimination in float: a few hundred roundings of the force scale */
#define FULL_TOL 2e-3L
#define ENERGY_TOL 2e-3L
#else
#define FULL_TOL 1e-9L
#define ENERGY_TOL 1e-9L
#endif

/* A random source-mode case: a Newton-Euler parameter set whose hand
 * touches the box's rear face inside it, the box flat, moving in direction
 * s.  Returns 0 when the draw has no such geometry. */
static int source_case(rng *r, sparky_params *p, sparky_input *in, int *s) {
  random_params(r, p);
  p->eq6_inertia = R(1.0);
  random_input(r, p, in);
  const double th = (double)in->theta_rad;
  const double hL = (double)p->r1_m + (double)p->l2_m * cos(th); /* height of L */
  if (hL < 0.05)
    return 0;
  const double frac = rng_uniform(r, -0.45, 0.45); /* l_L / e_y */
  p->e_y_m = R(hL / (0.5 + frac));
  p->l_L_m = R(hL - 0.5 * (double)p->e_y_m);
  if (fabs((double)p->l_L_m) > 0.5 * (double)p->e_y_m || (double)p->e_y_m > 5.0)
    return 0;
  *s = rng_below(r, 2) ? 1 : -1;
  return sparky_params_check(p) == 0u;
}

/* The full state of that case: the box against the hand, all moving at v. */
static void source_state(const sparky_params *p, const sparky_input *in, int s,
                         sparky_full_state *x, sparky_full_input *u, sparky_full_mode *mode) {
  memset(x, 0, sizeof *x);
  const double th = (double)in->theta_rad;
  x->phi_rad = in->phi_rad;
  x->xb_m = R((double)p->l2_m * sin(th) + 0.5 * (double)p->e_x_m);
  x->yb_m = R(0.5 * (double)p->e_y_m);
  x->v_mps = R(0.5 * s);
  x->vbx_mps = x->v_mps;
  x->psi_dot_radps = R(0.5 * s / (double)p->r1_m);
  u->torque_Nm = in->torque_Nm;
  u->arm_rad = R(th - (double)in->phi_rad);
  mode->wheel = 0;
  mode->hand = SPARKY_HAND_STICK;
  mode->support = SPARKY_SUPPORT_FLAT;
  mode->floor = s;
}

/* The closed form with wheel inertia J_w (docs/model.md 10.7), in long double. */
typedef struct closed {
  ld a, N_x, N_y, F_Wx, F_Wy, F_Lx, F_Ly, F_Ox, F_Oy;
} closed;

static void closed_form(const sparky_params *p, const sparky_input *in, int s, ld J_w, closed *c) {
  const ld m1 = L(p->m1_kg), m2 = L(p->m2_kg), M = L(p->M_kg), r1 = L(p->r1_m), r2 = L(p->r2_m);
  const ld l2 = L(p->l2_m), mu3 = L(p->mu3), g = L(p->g_mps2), T = L(in->torque_Nm);
  const ld th = L(in->theta_rad), ph = L(in->phi_rad);
  const ld Kp = 2 * m1 + m2 + 2 * J_w / (r1 * r1);
  const ld S = l2 * sinl(th), C = l2 * cosl(th);
  const ld n0 = -r2 * sinl(ph) * m2 * g, n1 = 1 + C / r1;
  const ld Q = C * Kp - r2 * cosl(ph) * m2;
  const ld D = S * (M + Kp) + s * mu3 * Q;
  c->a = ((S / r1 + s * mu3 * n1) * T + s * mu3 * (n0 - S * M * g)) / D;
  c->F_Lx = T / r1 - Kp * c->a;
  c->F_Ly = (n0 + n1 * T - Q * c->a) / S;
  c->F_Oy = M * g - c->F_Ly;
  c->F_Ox = -s * mu3 * c->F_Oy;
  c->N_y = m2 * g + c->F_Ly;
  c->F_Wy = c->N_y + 2 * m1 * g;
  c->F_Wx = T / r1 - 2 * J_w * c->a / (r1 * r1);
  c->N_x = 2 * m1 * c->a - c->F_Wx;
}

static ld worst_rel = 0;

/* The full model's forces and accelerations against c, relative to the
 * force scale (and its acceleration equivalent). */
static void expect_closed(const sparky_full_result *f, const closed *c, ld scale, ld Mt, ld len) {
  const ld got[9] = {L(f->x_dd_mps2), L(f->N_x_N),  L(f->N_y_N),  L(f->F_Wx_N), L(f->F_Wy_N),
                     L(f->F_Lx_N),    L(f->F_Ly_N), L(f->F_Ox_N), L(f->F_Oy_N)};
  const ld want[9] = {c->a, c->N_x, c->N_y, c->F_Wx, c->F_Wy, c->F_Lx, c->F_Ly, c->F_Ox, c->F_Oy};
  for (int k = 0; k < 9; ++k) {
    const ld sc = k == 0 ? scale / Mt : scale;
    const ld rel = fabsl(got[k] - want[k]) / sc;
    if (rel > worst_rel)
      worst_rel = rel;
    ck_assert_msg(rel <= FULL_TOL, "field %d: full %.17Lg, closed form %.17Lg (rel %.3Lg)", k,
                  got[k], want[k], rel);
  }
  /* the box moves with the robot, the pitch and the box's tilt are locked */
  const ld acc = scale / Mt;
  ck_assert(fabsl(L(f->xb_dd_mps2) - c->a) <= FULL_TOL * acc);
  ck_assert(fabsl(L(f->yb_dd_mps2)) <= FULL_TOL * acc);
  ck_assert(fabsl(L(f->phi_dd_radps2)) <= FULL_TOL * acc / len);
  ck_assert(fabsl(L(f->beta_dd_radps2)) <= FULL_TOL * acc / len);
}

static ld case_scale(const sparky_params *p, const sparky_input *in, const closed *c) {
  sparky_state none;
  memset(&none, 0, sizeof none);
  ld sc = force_scale(p, in, &none);
  const ld f[8] = {c->N_x, c->N_y, c->F_Wx, c->F_Wy, c->F_Lx, c->F_Ly, c->F_Ox, c->F_Oy};
  for (int k = 0; k < 8; ++k)
    sc = fmaxl(sc, fabsl(f[k]));
  return sc;
}

START_TEST(test_full_source_mode_is_closed_form) {
  rng r;
  rng_init(&r, 0xf011);
  int compared = 0;
  worst_rel = 0;
  for (int i = 0; i < 20000 && compared < 2000; ++i) {
    sparky_params p;
    sparky_input in;
    int s;
    if (!source_case(&r, &p, &in, &s))
      continue;
    sparky_state st;
    const uint32_t fl = sparky_forward(&p, &in, (sparky_direction)s, SPARKY_MODE_PUSH, &st);
    if ((fl & SPARKY_FLAGS_INVALID) != 0u)
      continue; /* well-posed cases only */
    sparky_body_params b;
    sparky_body_params_default(&p, &b);
    b.J_w_kgm2 = R(0.0);
    sparky_full_model m;
    ck_assert_uint_eq(sparky_full_model_init(&m, &p, &b), 0u);
    sparky_full_state x;
    sparky_full_input u;
    sparky_full_mode mode;
    source_state(&p, &in, s, &x, &u, &mode);
    sparky_full_result f;
    const uint32_t ff = sparky_full_evaluate(&m, &x, &mode, &u, &f);
    if ((ff & SPARKY_FLAG_ILL_POSED) != 0u)
      continue; /* a near-singular geometry for the full solve */
    ck_assert_uint_eq(ff & SPARKY_FLAGS_INVALID, 0u);
    const closed c = {L(st.a_mps2), L(st.N_x_N),  L(st.N_y_N),  L(st.F_Wx_N), L(st.F_Wy_N),
                      L(st.F_Lx_N), L(st.F_Ly_N), L(st.F_Ox_N), L(st.F_Oy_N)};
    const ld Mt = L(p.M_kg) + 2 * L(p.m1_kg) + L(p.m2_kg);
    expect_closed(&f, &c, case_scale(&p, &in, &c), Mt, length_scale(&p));
    /* the centre of pressure, and the box's margins, are the snapshot's */
    ck_assert(fabsl(L(f.x_p_m) - L(st.x_p_m)) * fabsl(L(st.F_Oy_N)) <=
              FULL_TOL * case_scale(&p, &in, &c) * length_scale(&p));
    ck_assert(fabsl(L(f.margins.tip_front_Nm) - L(st.margins.tip_front_Nm)) <=
              FULL_TOL * case_scale(&p, &in, &c) * length_scale(&p));
    ck_assert_msg(fabsl(L(f.margins.wellposed) - L(st.margins.wellposed)) <= FULL_TOL,
                  "wellposed: full %.17Lg, snapshot %.17Lg", L(f.margins.wellposed),
                  L(st.margins.wellposed));
    ck_assert(fabsl(L(f.margins.cone_N) - L(st.margins.contact_dir_N)) <=
              FULL_TOL * case_scale(&p, &in, &c));
    compared++;
  }
  printf("full: source mode vs sparky_forward (J_w = 0): %d cases, worst %.3Lg of the scale\n",
         compared, worst_rel);
  ck_assert_int_ge(compared, 1000);
}
END_TEST

START_TEST(test_full_source_mode_with_wheel_inertia) {
  rng r;
  rng_init(&r, 0xf012);
  int compared = 0;
  worst_rel = 0;
  for (int i = 0; i < 20000 && compared < 2000; ++i) {
    sparky_params p;
    sparky_input in;
    int s;
    if (!source_case(&r, &p, &in, &s))
      continue;
    sparky_body_params b;
    sparky_body_params_default(&p, &b);
    b.J_w_kgm2 = R(rng_uniform(&r, 0.2, 3.0) * (double)b.J_w_kgm2);
    b.I2_kgm2 = R(rng_uniform(&r, 0.0, 2.0) * (double)b.I2_kgm2);
    const ld J_w = L(b.J_w_kgm2);
    /* well posed: the coefficient of a clearly positive */
    const ld Kp = 2 * L(p.m1_kg) + L(p.m2_kg) + 2 * J_w / (L(p.r1_m) * L(p.r1_m));
    const ld S = L(p.l2_m) * sinl(L(in.theta_rad)), C = L(p.l2_m) * cosl(L(in.theta_rad));
    const ld D = S * (L(p.M_kg) + Kp) +
                 s * L(p.mu3) * (C * Kp - L(p.r2_m) * cosl(L(in.phi_rad)) * L(p.m2_kg));
    if (S < 1e-2L * L(p.l2_m) || D < 1e-2L * S * (L(p.M_kg) + Kp))
      continue;
    sparky_full_model m;
    ck_assert_uint_eq(sparky_full_model_init(&m, &p, &b), 0u);
    sparky_full_state x;
    sparky_full_input u;
    sparky_full_mode mode;
    source_state(&p, &in, s, &x, &u, &mode);
    sparky_full_result f;
    const uint32_t ff = sparky_full_evaluate(&m, &x, &mode, &u, &f);
    if ((ff & SPARKY_FLAG_ILL_POSED) != 0u)
      continue;
    ck_assert_uint_eq(ff & SPARKY_FLAGS_INVALID, 0u);
    closed c;
    closed_form(&p, &in, s, J_w, &c);
    expect_closed(&f, &c, case_scale(&p, &in, &c), L(p.M_kg) + Kp, length_scale(&p));
    /* the wheels roll with the robot */
    ck_assert(fabsl(L(f.psi_dd_radps2) * L(p.r1_m) - c.a) <=
              FULL_TOL * case_scale(&p, &in, &c) / (L(p.M_kg) + Kp));
    compared++;
  }
  printf("full: source mode vs the closed form with J_w > 0: %d cases, worst %.3Lg of the scale\n",
         compared, worst_rel);
  ck_assert_int_ge(compared, 1000);
}
END_TEST

/* Friction jamming (the Painleve case): in the source's mode the full
 * model's well-posedness is the snapshot's, so it flags ILL_POSED where
 * sparky_forward does, moving backward with high floor friction. */
START_TEST(test_full_jam_where_the_snapshot_jams) {
  rng r;
  rng_init(&r, 0xf014);
  int jammed = 0, free_ = 0, extra = 0;
  for (int i = 0; i < 20000; ++i) {
    sparky_params p;
    sparky_input in;
    int s;
    if (!source_case(&r, &p, &in, &s))
      continue;
    p.mu3 = R(rng_uniform(&r, 0.5, 20.0));
    s = -1;
    sparky_state st;
    const uint32_t fl = sparky_forward(&p, &in, SPARKY_DIR_BACKWARD, SPARKY_MODE_PUSH, &st);
    if ((fl & (SPARKY_FLAGS_INVALID & ~(uint32_t)SPARKY_FLAG_ILL_POSED)) != 0u)
      continue;
    if (fabsl(L(st.margins.wellposed)) < 1e3L * FULL_TOL)
      continue; /* within rounding of the boundary */
    sparky_body_params b;
    sparky_body_params_default(&p, &b);
    b.J_w_kgm2 = R(0.0);
    sparky_full_model m;
    ck_assert_uint_eq(sparky_full_model_init(&m, &p, &b), 0u);
    sparky_full_state x;
    sparky_full_input u;
    sparky_full_mode mode;
    source_state(&p, &in, s, &x, &u, &mode);
    sparky_full_result f;
    const uint32_t ff = sparky_full_evaluate(&m, &x, &mode, &u, &f);
    const int a = (fl & SPARKY_FLAG_ILL_POSED) != 0u, b2 = (ff & SPARKY_FLAG_ILL_POSED) != 0u;
#if SPARKY_REAL_IS_FLOAT
    /* float also flags a solve whose fixed order would lose its accuracy */
    extra += b2 && !a;
    if (b2 && !a)
      continue;
#endif
    ck_assert_msg(a == b2, "theta %g phi %g mu3 %g: snapshot ill-posed %d (%g), full %d (%g)",
                  D(in.theta_rad), D(in.phi_rad), D(p.mu3), a, D(st.margins.wellposed), b2,
                  D(f.margins.wellposed));
    jammed += a;
    free_ += !a;
  }
  printf("full: friction jamming moving backward: %d jammed, %d free, flagged alike; %d more "
         "flagged by the full model (float: its solve's accuracy)\n",
         jammed, free_, extra);
  ck_assert_int_le(extra, free_ / 10);
  ck_assert_int_ge(jammed, 500);
  ck_assert_int_ge(free_, 500);
}
END_TEST

/* ---- integrated motion (classical Runge-Kutta, in the test) ---- */

static void derivative(const sparky_full_model *m, const sparky_full_state *x,
                       const sparky_full_mode *mode, const sparky_full_input *u,
                       sparky_full_state *dx, uint32_t *flags) {
  sparky_full_result f;
  *flags |= sparky_full_evaluate(m, x, mode, u, &f);
  dx->x_m = x->v_mps;
  dx->phi_rad = x->phi_dot_radps;
  dx->xb_m = x->vbx_mps;
  dx->yb_m = x->vby_mps;
  dx->beta_rad = x->beta_dot_radps;
  dx->psi_rad = x->psi_dot_radps;
  dx->v_mps = f.x_dd_mps2;
  dx->phi_dot_radps = f.phi_dd_radps2;
  dx->vbx_mps = f.xb_dd_mps2;
  dx->vby_mps = f.yb_dd_mps2;
  dx->beta_dot_radps = f.beta_dd_radps2;
  dx->psi_dot_radps = f.psi_dd_radps2;
}

#define NSTATE (sizeof(sparky_full_state) / sizeof(sparky_real))

static void axpy(sparky_full_state *o, const sparky_full_state *x, double h,
                 const sparky_full_state *d) {
  const sparky_real *a = (const sparky_real *)(const void *)x,
                    *b = (const sparky_real *)(const void *)d;
  sparky_real *r = (sparky_real *)(void *)o;
  for (size_t k = 0; k < NSTATE; ++k)
    r[k] = R((double)a[k] + h * (double)b[k]);
}

static void rk4_step(const sparky_full_model *m, sparky_full_state *x, const sparky_full_mode *mode,
                     const sparky_full_input *u, double h, uint32_t *flags) {
  sparky_full_state k1, k2, k3, k4, t;
  derivative(m, x, mode, u, &k1, flags);
  axpy(&t, x, h / 2, &k1);
  derivative(m, &t, mode, u, &k2, flags);
  axpy(&t, x, h / 2, &k2);
  derivative(m, &t, mode, u, &k3, flags);
  axpy(&t, x, h, &k3);
  derivative(m, &t, mode, u, &k4, flags);
  sparky_real *r = (sparky_real *)(void *)x;
  const sparky_real *a = (const sparky_real *)(const void *)&k1,
                    *b = (const sparky_real *)(const void *)&k2;
  const sparky_real *c = (const sparky_real *)(const void *)&k3,
                    *d = (const sparky_real *)(const void *)&k4;
  for (size_t k = 0; k < NSTATE; ++k)
    r[k] = R((double)r[k] +
             h / 6 * ((double)a[k] + 2 * (double)b[k] + 2 * (double)c[k] + (double)d[k]));
}

typedef struct scenario {
  const char *name;
  sparky_full_mode mode;
  int frictionless; /* 1: energy is conserved; 0: it must not increase */
} scenario;

/* The default Sparky with the given friction and a consistent initial
 * state for the scenario's mode. */
static void scenario_start(const scenario *sc, sparky_params *p, sparky_full_model *m,
                           sparky_full_state *x, sparky_full_input *u) {
  default_params(p);
  p->eq6_inertia = R(1.0);
  if (sc->frictionless) {
    p->mu3 = R(0.0);
    p->mu_L = R(0.0);
    p->mu_w = R(0.0);
  }
  sparky_body_params b;
  sparky_body_params_default(p, &b);
  ck_assert_uint_eq(sparky_full_model_init(m, p, &b), 0u);
  memset(x, 0, sizeof *x);
  u->torque_Nm = R(0.0);
  const double phi = 0.1, arm = 1.1, th = phi + arm;
  x->phi_rad = R(phi);
  u->arm_rad = R(arm);
  const double l2 = (double)p->l2_m, r1 = (double)p->r1_m, hey = 0.5 * (double)p->e_y_m;
  const double hex = 0.5 * (double)p->e_x_m;
  x->xb_m = R(l2 * sin(th) + hex);
  x->yb_m = R(hey);
  if (sc->mode.hand == SPARKY_HAND_SEPARATED)
    x->xb_m = R((double)x->xb_m + 0.3); /* clear of the hand */
  x->v_mps = R(sc->mode.wheel != 0 ? 0.8 * sc->mode.wheel : 0.3);
  x->psi_dot_radps = R(sc->mode.wheel != 0 ? 0.0 : (double)x->v_mps / r1);
  if (sc->mode.hand != SPARKY_HAND_SEPARATED && sc->mode.hand != SPARKY_HAND_STICK) {
    /* sliding along the face: the box keeps the hand's horizontal speed */
    x->phi_dot_radps = R(-0.4 * sc->mode.hand); /* leaning back raises the hand */
    x->vbx_mps = R((double)x->v_mps + l2 * cos(th) * (double)x->phi_dot_radps);
  } else if (sc->mode.hand == SPARKY_HAND_STICK) {
    x->vbx_mps = x->v_mps;
  }
  if (sc->mode.support != SPARKY_SUPPORT_FLAT) {
    /* on an edge, tipped a little, the edge at rest */
    const double beta = 0.05 * sc->mode.support, bd = 0.2 * sc->mode.support;
    const double ca = sc->mode.support * hex;
    const double px = ca * cos(beta) - hey * sin(beta), py = -ca * sin(beta) - hey * cos(beta);
    x->beta_rad = R(beta);
    x->beta_dot_radps = R(bd);
    x->yb_m = R(-py);
    x->vbx_mps = R(-bd * py);
    x->vby_mps = R(bd * px);
  }
  if (sc->mode.floor != 0 && sc->mode.support == SPARKY_SUPPORT_FLAT &&
      sc->mode.hand == SPARKY_HAND_SEPARATED)
    x->vbx_mps = R(0.5 * sc->mode.floor);
}

START_TEST(test_full_energy) {
  static const scenario scs[] = {
      {"stick, box sliding, rolling (no friction)", {0, SPARKY_HAND_STICK, 0, 1}, 1},
      {"hand separated, pendulum on rolling wheels", {0, SPARKY_HAND_SEPARATED, 0, 0}, 1},
      {"box tipping on its front edge, alone", {0, SPARKY_HAND_SEPARATED, 1, 0}, 1},
      {"box tipping on its back edge, alone", {0, SPARKY_HAND_SEPARATED, -1, 0}, 1},
      {"hand sliding up the face (no friction)", {0, SPARKY_HAND_SLIDE_UP, 0, 1}, 1},
      {"hand sliding down the face (no friction)", {0, SPARKY_HAND_SLIDE_DOWN, 0, 1}, 1},
      {"wheels slipping (no friction)", {1, SPARKY_HAND_SEPARATED, 0, 0}, 1},
      {"stick, box sliding with friction", {0, SPARKY_HAND_STICK, 0, 1}, 0},
      {"box sliding alone with friction", {0, SPARKY_HAND_SEPARATED, 0, 1}, 0},
      {"wheels slipping with friction", {1, SPARKY_HAND_SEPARATED, 0, 0}, 0},
      {"hand sliding up with friction", {0, SPARKY_HAND_SLIDE_UP, 0, 1}, 0},
  };
  for (size_t i = 0; i < sizeof scs / sizeof scs[0]; ++i) {
    const scenario *sc = &scs[i];
    sparky_params p;
    sparky_full_model m;
    sparky_full_state x;
    sparky_full_input u;
    scenario_start(sc, &p, &m, &x, &u);
    const ld E0 = L(sparky_full_energy(&m, &x));
    const ld Escale = fabsl(E0);
    ld Eprev = E0, worst = 0, dropped = 0;
    uint32_t flags = 0u;
    const double h = 1e-4;
    int steps = 0;
    for (; steps < 3000; ++steps) {
      sparky_full_state before = x;
      rk4_step(&m, &x, &sc->mode, &u, h, &flags);
      sparky_full_result f;
      (void)sparky_full_evaluate(&m, &x, &sc->mode, &u, &f);
      /* stop where the scenario's sliding ends (the mode would change) */
      if ((f.flags & (SPARKY_FULL_FLAG_SLIDE_DIR | SPARKY_FULL_FLAG_TILT)) != 0u) {
        x = before;
        break;
      }
      const ld E = L(sparky_full_energy(&m, &x));
      worst = fmaxl(worst, fabsl(E - E0));
      if (!sc->frictionless) {
        ck_assert_msg(E <= Eprev + ENERGY_TOL * Escale, "%s: energy rose at step %d by %.3Lg J",
                      sc->name, steps, E - Eprev);
        Eprev = E;
      }
    }
    ck_assert_uint_eq(flags & SPARKY_FLAGS_INVALID, 0u);
    ck_assert_int_ge(steps, sc->frictionless ? 300 : 20);
    dropped = E0 - L(sparky_full_energy(&m, &x));
    printf("full: energy, %s: %d steps, largest change %.3Lg of %.6Lg J\n", sc->name, steps, worst,
           E0);
    if (sc->frictionless) {
      ck_assert_msg(worst <= ENERGY_TOL * Escale, "%s: energy changed by %.3Lg J", sc->name, worst);
    } else {
      ck_assert_msg(dropped > 1e-3L * Escale, "%s: friction dissipated only %.3Lg J", sc->name,
                    dropped);
    }
  }
}
END_TEST

/* A tipping box landing flat: a plastic impact stops its support and tilt,
 * an elastic frictionless one keeps the kinetic energy. */
START_TEST(test_full_impact) {
  sparky_params p;
  default_params(&p);
  p.eq6_inertia = R(1.0);
  for (int elastic = 0; elastic <= 1; ++elastic) {
    sparky_body_params b;
    sparky_body_params_default(&p, &b);
    b.restitution = R(elastic);
    if (elastic)
      p.mu3 = R(0.0);
    sparky_full_model m;
    ck_assert_uint_eq(sparky_full_model_init(&m, &p, &b), 0u);
    sparky_full_state x, after;
    memset(&x, 0, sizeof x);
    const double hex = 0.5 * (double)p.e_x_m, hey = 0.5 * (double)p.e_y_m;
    /* landing from a forward tip: beta 0, falling back about the front edge */
    const double bd = -0.7;
    x.phi_rad = R(0.1);
    x.xb_m = R(3.0);
    x.yb_m = R(hey);
    x.vbx_mps = R(bd * hey);
    x.vby_mps = R(bd * hex);
    x.beta_dot_radps = R(bd);
    const sparky_full_mode flat = {0, SPARKY_HAND_SEPARATED, SPARKY_SUPPORT_FLAT, elastic ? 1 : 0};
    const sparky_full_input u = {R(0.0), R(1.1)};
    sparky_full_result f;
    const uint32_t fl = sparky_full_impulse(&m, &x, &flat, &u, &after, &f);
    ck_assert_uint_eq(fl & SPARKY_FLAGS_INVALID, 0u);
    ck_assert(f.F_Oy_N > 0);
    const ld ke0 =
        L(sparky_full_energy(&m, &x)) -
        L(sparky_full_energy(&m, &(sparky_full_state){.phi_rad = x.phi_rad, .yb_m = x.yb_m}));
    const ld ke1 =
        L(sparky_full_energy(&m, &after)) -
        L(sparky_full_energy(&m, &(sparky_full_state){.phi_rad = x.phi_rad, .yb_m = x.yb_m}));
    if (elastic) {
      ck_assert_msg(fabsl(ke1 - ke0) <= 1e3L * ENERGY_TOL * ke0, "elastic: %.9Lg J -> %.9Lg J", ke0,
                    ke1);
      ck_assert(fabsl(L(after.beta_dot_radps) + bd) <= 1e-6L);
    } else {
      ck_assert(ke1 < ke0);
      ck_assert(fabsl(L(after.beta_dot_radps)) <= 1e-6L);
      ck_assert(fabsl(L(after.vby_mps)) <= 1e-6L);
      ck_assert(fabsl(L(after.vbx_mps)) <= 1e-6L); /* sticking */
    }
  }
}
END_TEST

static int result_finite(const sparky_full_result *f) {
  const sparky_real *r = (const sparky_real *)(const void *)f;
  for (size_t k = 0; k < sizeof *f / sizeof(sparky_real); ++k) {
    if ((const char *)&r[k] >= (const char *)&f->applies &&
        (const char *)&r[k] < (const char *)&f->J[0][0])
      continue; /* the two flag words */
    if (!is_finite_real(r[k]))
      return 0;
  }
  return 1;
}

START_TEST(test_full_bad_input) {
  sparky_params p;
  default_params(&p);
  sparky_body_params b;
  sparky_body_params_default(&p, &b);
  sparky_full_model m;
  ck_assert_uint_eq(sparky_full_model_init(&m, &p, &b), 0u);
  sparky_full_state x;
  sparky_full_input u = {R(5.0), R(1.1)};
  sparky_full_mode mode = {0, 0, 0, 1};
  sparky_full_result f;
  static const double bad[] = {NAN, INFINITY, -INFINITY, 2e6, -2e6};
  for (size_t k = 0; k < NSTATE + 2; ++k) {
    for (size_t v = 0; v < sizeof bad / sizeof bad[0]; ++v) {
      memset(&x, 0, sizeof x);
      x.xb_m = R(1.0);
      x.yb_m = R(0.2);
      u.torque_Nm = R(5.0);
      u.arm_rad = R(1.1);
      if (k < NSTATE)
        ((sparky_real *)(void *)&x)[k] = R(bad[v] * (k == 1 || k == 4 || k == 5 ? 1e3 : 1.0));
      else if (k == NSTATE)
        u.torque_Nm = R(bad[v]);
      else
        u.arm_rad = R(bad[v] * 1e3);
      const uint32_t fl = sparky_full_evaluate(&m, &x, &mode, &u, &f);
      ck_assert_msg((fl & SPARKY_FLAG_INPUT) != 0u, "field %zu value %g not flagged", k, bad[v]);
      ck_assert(result_finite(&f));
    }
  }
  /* modes out of range */
  memset(&x, 0, sizeof x);
  const sparky_full_mode badm[] = {{2, 0, 0, 0}, {-2, 0, 0, 0}, {0, 3, 0, 0}, {0, -2, 0, 0},
                                   {0, 0, 2, 0}, {0, 0, -2, 0}, {0, 0, 0, 2}, {0, 0, 0, -7}};
  for (size_t k = 0; k < sizeof badm / sizeof badm[0]; ++k) {
    ck_assert((sparky_full_evaluate(&m, &x, &badm[k], &u, &f) & SPARKY_FLAG_INPUT) != 0u);
    ck_assert(result_finite(&f));
  }
  /* slipping wheels without inertia: no finite wheel acceleration */
  u.torque_Nm = R(5.0);
  u.arm_rad = R(1.1);
  b.J_w_kgm2 = R(0.0);
  ck_assert_uint_eq(sparky_full_model_init(&m, &p, &b), 0u);
  const sparky_full_mode slip = {1, SPARKY_HAND_SEPARATED, 0, 0};
  ck_assert((sparky_full_evaluate(&m, &x, &slip, &u, &f) & SPARKY_FLAG_ILL_POSED) != 0u);
  ck_assert(result_finite(&f));
}
END_TEST

START_TEST(test_full_bad_params) {
  sparky_params p;
  default_params(&p);
  sparky_body_params b;
  sparky_body_params_default(&p, &b);
  ck_assert_uint_eq(sparky_body_params_check(&b), 0u);
  static const double bad[] = {NAN, INFINITY, -1.0, 2e6};
  static const uint32_t want[3][4] = {{(1u << SPARKY_ERR_NOT_FINITE) | (1u << SPARKY_ERR_RANGE),
                                       (1u << SPARKY_ERR_NOT_FINITE) | (1u << SPARKY_ERR_RANGE),
                                       1u << SPARKY_ERR_MASS, 1u << SPARKY_ERR_RANGE},
                                      {(1u << SPARKY_ERR_NOT_FINITE) | (1u << SPARKY_ERR_RANGE),
                                       (1u << SPARKY_ERR_NOT_FINITE) | (1u << SPARKY_ERR_RANGE),
                                       1u << SPARKY_ERR_MASS, 1u << SPARKY_ERR_RANGE},
                                      {(1u << SPARKY_ERR_NOT_FINITE) | (1u << SPARKY_ERR_RANGE),
                                       (1u << SPARKY_ERR_NOT_FINITE) | (1u << SPARKY_ERR_RANGE),
                                       1u << SPARKY_ERR_OPTION,
                                       (1u << SPARKY_ERR_RANGE) | (1u << SPARKY_ERR_OPTION)}};
  for (int field = 0; field < 3; ++field) {
    for (int v = 0; v < 4; ++v) {
      sparky_body_params c = b;
      ((sparky_real *)(void *)&c)[field] = R(bad[v]);
      const uint32_t bits = sparky_body_params_check(&c);
      /* NaN and -inf have the sign bit or not: MASS/OPTION may join them */
      ck_assert_msg((bits & want[field][v]) == want[field][v], "field %d value %g: bits 0x%x",
                    field, bad[v], bits);
      sparky_full_model m;
      ck_assert_uint_eq(sparky_full_model_init(&m, &p, &c), bits);
      ck_assert_uint_eq(m.flags, (uint32_t)SPARKY_FLAG_PARAMS);
      sparky_full_state x;
      memset(&x, 0, sizeof x);
      const sparky_full_mode mode = {0, 0, 0, 1};
      const sparky_full_input u = {R(1.0), R(1.1)};
      sparky_full_result f;
      ck_assert((sparky_full_evaluate(&m, &x, &mode, &u, &f) & SPARKY_FLAG_PARAMS) != 0u);
      ck_assert(result_finite(&f));
    }
  }
  sparky_body_params c = b;
  c.restitution = R(1.5);
  ck_assert_uint_eq(sparky_body_params_check(&c), 1u << SPARKY_ERR_OPTION);
  /* invalid sparky_params: flagged through the base model */
  p.M_kg = R(-1.0);
  sparky_full_model m;
  ck_assert_uint_ne(sparky_full_model_init(&m, &p, &b), 0u);
  ck_assert_uint_eq(m.flags, (uint32_t)SPARKY_FLAG_PARAMS);
}
END_TEST

/* Random garbage of every kind: outputs always finite, invalid inputs flagged. */
START_TEST(test_full_random_finite) {
  rng r;
  rng_init(&r, 0xf013);
  for (int i = 0; i < SAMPLES(20000); ++i) {
    sparky_params p;
    random_params(&r, &p);
    sparky_body_params b;
    sparky_body_params_default(&p, &b);
    sparky_full_model m;
    (void)sparky_full_model_init(&m, &p, &b);
    sparky_full_state x;
    sparky_real *xs = (sparky_real *)(void *)&x;
    for (size_t k = 0; k < NSTATE; ++k)
      xs[k] = R(rng_uniform(&r, -3.0, 3.0));
    const sparky_full_mode mode = {(int32_t)rng_below(&r, 3) - 1, (int32_t)rng_below(&r, 4) - 1,
                                   (int32_t)rng_below(&r, 3) - 1, (int32_t)rng_below(&r, 3) - 1};
    const sparky_full_input u = {R(rng_uniform(&r, -100.0, 100.0)), R(rng_uniform(&r, -3.0, 3.0))};
    sparky_full_result f;
    const uint32_t fl = sparky_full_evaluate(&m, &x, &mode, &u, &f);
    ck_assert_uint_eq(fl & SPARKY_FLAG_INPUT, 0u);
    ck_assert(result_finite(&f));
    /* each flagged margin applies and is negative */
    ck_assert_uint_eq(fl & SPARKY_FLAG_NUMERIC, 0u);
    sparky_full_state after;
    (void)sparky_full_impulse(&m, &x, &mode, &u, &after, &f);
    ck_assert(result_finite(&f));
  }
}
END_TEST

Suite *suite_full(void) {
  Suite *s = suite_create("full");
  TCase *tc = tcase_create("full");
  tcase_set_timeout(tc, 120);
  tcase_add_test(tc, test_full_source_mode_is_closed_form);
  tcase_add_test(tc, test_full_source_mode_with_wheel_inertia);
  tcase_add_test(tc, test_full_jam_where_the_snapshot_jams);
  tcase_add_test(tc, test_full_energy);
  tcase_add_test(tc, test_full_impact);
  tcase_add_test(tc, test_full_bad_input);
  tcase_add_test(tc, test_full_bad_params);
  tcase_add_test(tc, test_full_random_finite);
  suite_add_tcase(s, tc);
  return s;
}
