/* testutil.c - random cases and the independent evaluation of the source's
 * equations used by every suite (see testutil.h). */
#include "testutil.h"

#include <math.h>
#include <stdlib.h>

uint64_t test_seed(void) {
  const char *env = getenv("SPARKY_TEST_SEED");
  if (env != NULL && env[0] != '\0') {
    return (uint64_t)strtoull(env, NULL, 0);
  }
  return 0x5eed5ba4c0ffee01ull;
}

void rng_init(rng *r, uint64_t salt) { r->s = test_seed() ^ (salt * 0x9e3779b97f4a7c15ull); }

/* splitmix64 (Steele, Lea, Flood 2014): small, fast, good enough for test
 * case generation. */
uint64_t rng_next(rng *r) {
  uint64_t z = (r->s += 0x9e3779b97f4a7c15ull);
  z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ull;
  z = (z ^ (z >> 27)) * 0x94d049bb133111ebull;
  return z ^ (z >> 31);
}

double rng_uniform(rng *r, double lo, double hi) {
  double u = (double)(rng_next(r) >> 11) * 0x1.0p-53;
  return lo + (hi - lo) * u;
}

double rng_log_uniform(rng *r, double lo, double hi) {
  return exp(rng_uniform(r, log(lo), log(hi)));
}

unsigned rng_below(rng *r, unsigned n) { return (unsigned)(rng_next(r) % (uint64_t)n); }

/* Ranges: a small to a large balancing robot (wheels 0.2-5 kg each, torso
 * 5-80 kg), light to heavy boxes (1-150 kg), floors from ice to rubber
 * (mu3 0-1.2).  Chosen wide on purpose so that the high-friction backward
 * cases that jam (ill-posed) occur. */
void random_params(rng *r, sparky_params *p) {
  p->m1_kg = R(rng_uniform(r, 0.2, 5.0));
  p->m2_kg = R(rng_uniform(r, 5.0, 80.0));
  p->M_kg = R(rng_log_uniform(r, 1.0, 150.0));
  p->r1_m = R(rng_uniform(r, 0.03, 0.3));
  p->r2_m = R(rng_uniform(r, 0.1, 1.0));
  p->l2_m = R(rng_uniform(r, 0.2, 1.5));
  p->mu3 = R(rng_uniform(r, 0.0, 1.2));
  p->g_mps2 = R(rng_uniform(r, 1.6, 25.0));
  p->e_x_m = R(rng_uniform(r, 0.1, 1.0));
  p->e_y_m = R(rng_uniform(r, 0.1, 1.0));
  p->l_L_m = R(rng_uniform(r, -0.5, 0.5) * D(p->e_y_m));
  p->mu_w = R(rng_uniform(r, 0.2, 1.5));
  p->mu_L = R(rng_uniform(r, 0.0, 1.5));
  p->T_max_Nm = R(rng_uniform(r, 1.0, 200.0));
  p->eq6_inertia = R((rng_next(r) & 1u) ? 1.0 : -1.0);
}

void random_input(rng *r, const sparky_params *p, sparky_input *in) {
  in->theta_rad = R(rng_uniform(r, 0.05, 3.14159265358979 - 0.05));
  in->phi_rad = R(rng_uniform(r, -1.2, 1.2));
  in->torque_Nm = R(rng_uniform(r, -1.5, 1.5) * D(p->T_max_Nm));
}

sparky_direction random_dir(rng *r) { return (sparky_direction)((int)rng_below(r, 3) - 1); }

sparky_mode random_mode(rng *r) { return (sparky_mode)rng_below(r, (unsigned)SPARKY_MODE_COUNT); }

/* Valid but extreme parameter sets: every positive parameter log-uniform
 * over its whole valid range [SPARKY_VALUE_MIN, SPARKY_VALUE_MAX], friction
 * coefficients over [1e-6, 1e6], angles over the whole trig domain. */
void extreme_case(rng *r, sparky_params *p, sparky_input *in) {
  const double lo = SPARKY_VALUE_MIN, hi = SPARKY_VALUE_MAX;
  p->m1_kg = R(rng_log_uniform(r, lo, hi));
  p->m2_kg = R(rng_log_uniform(r, lo, hi));
  p->M_kg = R(rng_log_uniform(r, lo, hi));
  p->r1_m = R(rng_log_uniform(r, lo, hi));
  p->r2_m = R(rng_log_uniform(r, lo, hi));
  p->l2_m = R(rng_log_uniform(r, lo, hi));
  p->mu3 = R(rng_log_uniform(r, 1e-6, hi));
  p->g_mps2 = R(rng_log_uniform(r, lo, hi));
  p->e_x_m = R(rng_log_uniform(r, lo, hi));
  p->e_y_m = R(rng_log_uniform(r, lo, hi));
  p->l_L_m = R(rng_uniform(r, -0.5, 0.5) * D(p->e_y_m));
  p->mu_w = R(rng_log_uniform(r, 1e-6, hi));
  p->mu_L = R(rng_log_uniform(r, 1e-6, hi));
  p->T_max_Nm = R(rng_log_uniform(r, lo, hi));
  p->eq6_inertia = R((rng_next(r) & 1u) ? 1.0 : -1.0);
  in->theta_rad = R(rng_uniform(r, -4096.0, 4096.0));
  in->phi_rad = R(rng_uniform(r, -4096.0, 4096.0));
  in->torque_Nm = R(rng_uniform(r, -1e6, 1e6));
}

void default_params(sparky_params *p) {
  p->m1_kg = R(1.5);
  p->m2_kg = R(20.0);
  p->M_kg = R(15.0);
  p->r1_m = R(0.1);
  p->r2_m = R(0.35);
  p->l2_m = R(0.6);
  p->mu3 = R(0.4);
  p->g_mps2 = R(9.81);
  p->e_x_m = R(0.4);
  p->e_y_m = R(0.4);
  p->l_L_m = R(0.1);
  p->mu_w = R(0.9);
  p->mu_L = R(0.5);
  p->T_max_Nm = R(30.0);
  p->eq6_inertia = R(1.0);
}

ld mode_height(const sparky_params *p, sparky_mode mode) {
  return mode == SPARKY_MODE_PUSH ? L(p->l_L_m) : L(p->e_y_m) / 2.0L;
}

void indep_residuals_eval(const sparky_params *p, const sparky_input *in, sparky_direction dir,
                          sparky_mode mode, const sparky_state *st, indep_residuals *out) {
  ld th = L(in->theta_rad), ph = L(in->phi_rad), T = L(in->torque_Nm);
  ld m1 = L(p->m1_kg), m2 = L(p->m2_kg), M = L(p->M_kg), g = L(p->g_mps2);
  ld Fg1 = 2.0L * m1 * g, Fg2 = m2 * g, FG = M * g;
  ld a = L(st->a_mps2);
  ld Nx = L(st->N_x_N), Ny = L(st->N_y_N), FWx = L(st->F_Wx_N), FWy = L(st->F_Wy_N);
  ld FLx = L(st->F_Lx_N), FLy = L(st->F_Ly_N), FOx = L(st->F_Ox_N), FOy = L(st->F_Oy_N);
  ld s = (ld)(int)dir;
  /* Eq. 1: 2 m1 a = N_x + F_Wx */
  out->eq[0] = 2.0L * m1 * a - (Nx + FWx);
  /* Eq. 2: 0 = -N_y - F_g1 + F_Wy */
  out->eq[1] = -Ny - Fg1 + FWy;
  /* Eq. 3: 0 = -T + r1 F_Wx */
  out->eq[2] = -T + L(p->r1_m) * FWx;
  /* Eq. 4: m2 a = -N_x - F_Lx */
  out->eq[3] = m2 * a - (-Nx - FLx);
  /* Eq. 5: 0 = N_y - F_g2 + F_y2 - F_Ly with F_y2 = 0 */
  out->eq[4] = Ny - Fg2 - FLy;
  /* Eq. 6: 0 = T - r2 (sin(phi) F_g2 + cos(phi) m2 a) + l2 (cos(theta) F_Lx - sin(theta) F_Ly)
   * as printed for eq6_inertia = -1; the inertial term's sign flips for +1. */
  out->eq[5] = T - L(p->r2_m) * (sinl(ph) * Fg2 - L(p->eq6_inertia) * cosl(ph) * m2 * a) +
               L(p->l2_m) * (cosl(th) * FLx - sinl(th) * FLy);
  /* Eq. 7: M a = F_Lx + F_Ox */
  out->eq[6] = M * a - (FLx + FOx);
  /* Eq. 8: 0 = F_Ly - F_G + F_Oy */
  out->eq[7] = FLy - FG + FOy;
  /* Eq. 9 about G, floor reaction at x_p, friction moment +(e_y/2) F_Ox. */
  out->eq[8] = -FLx * mode_height(p, mode) - FLy * L(p->e_x_m) / 2.0L + FOy * L(st->x_p_m) +
               FOx * L(p->e_y_m) / 2.0L;
  out->friction = dir == SPARKY_DIR_REST ? a : FOx + s * L(p->mu3) * FOy;
}

static ld maxl(ld a, ld b) { return a > b ? a : b; }

ld force_scale(const sparky_params *p, const sparky_input *in, const sparky_state *st) {
  ld g = L(p->g_mps2);
  ld sc = maxl(L(p->M_kg) * g, (2.0L * L(p->m1_kg) + L(p->m2_kg)) * g);
  sc = maxl(sc, fabsl(L(in->torque_Nm) / L(p->r1_m)));
  const sparky_real f[8] = {st->N_x_N,  st->N_y_N,  st->F_Wx_N, st->F_Wy_N,
                            st->F_Lx_N, st->F_Ly_N, st->F_Ox_N, st->F_Oy_N};
  for (int i = 0; i < 8; ++i) {
    sc = maxl(sc, fabsl(L(f[i])));
  }
  return sc;
}

ld length_scale(const sparky_params *p) {
  ld sc = L(p->r1_m);
  sc = maxl(sc, L(p->r2_m));
  sc = maxl(sc, L(p->l2_m));
  sc = maxl(sc, L(p->e_x_m));
  sc = maxl(sc, L(p->e_y_m));
  return sc;
}

ld indep_coefficient_of_a(const sparky_params *p, const sparky_input *in, int s) {
  ld th = L(in->theta_rad), ph = L(in->phi_rad);
  ld K = 2.0L * L(p->m1_kg) + L(p->m2_kg), M = L(p->M_kg), mu = L(p->mu3);
  ld l2s = L(p->l2_m) * sinl(th), l2c = L(p->l2_m) * cosl(th);
  /* Eq. 13's denominator 1 + K/M + mu3 l2 cos K / (M l2 sin), plus the a term of
   * its numerator (-mu3 r2 cos(phi) m2 a / (M l2 sin), sign e6) moved to the
   * left; times M / (M + K). */
  ld den = 1.0L + K / M + (ld)s * mu * l2c * K / (M * l2s) -
           (ld)s * mu * L(p->eq6_inertia) * L(p->r2_m) * cosl(ph) * L(p->m2_kg) / (M * l2s);
  return den * M / (M + K);
}

int is_finite_real(sparky_real x) { return isfinite(x) ? 1 : 0; }

int state_all_finite(const sparky_state *st) {
  const sparky_margins *g = &st->margins;
  const sparky_real v[] = {
      st->a_mps2,   st->N_x_N,        st->N_y_N,       st->F_Wx_N,     st->F_Wy_N, st->F_Lx_N,
      st->F_Ly_N,   st->F_Ox_N,       st->F_Oy_N,      st->x_p_m,      st->h_L_m,  g->floor_N,
      g->contact_N, g->contact_dir_N, g->tip_front_Nm, g->tip_back_Nm, g->slip_N,  g->torque_Nm,
      g->stick_N,   g->geometry,      g->wellposed};
  for (size_t i = 0; i < sizeof v / sizeof v[0]; ++i) {
    if (!isfinite(v[i])) {
      return 0;
    }
  }
  return 1;
}

static int affine_finite(sparky_affine a) { return isfinite(a.c0) && isfinite(a.c1); }

int linear_all_finite(const sparky_linear *lin) {
  const sparky_affine v[] = {lin->a,    lin->N_x,  lin->N_y,  lin->F_Wx, lin->F_Wy,
                             lin->F_Lx, lin->F_Ly, lin->F_Ox, lin->F_Oy, lin->tip_moment};
  for (size_t i = 0; i < sizeof v / sizeof v[0]; ++i) {
    if (!affine_finite(v[i])) {
      return 0;
    }
  }
  for (int i = 0; i < SPARKY_CONSTRAINT_COUNT; ++i) {
    if (!affine_finite(lin->constraint[i])) {
      return 0;
    }
  }
  const sparky_real w[] = {lin->h_L_m, lin->geometry_margin, lin->wellposed_margin, lin->gain_ref,
                           lin->s};
  for (size_t i = 0; i < sizeof w / sizeof w[0]; ++i) {
    if (!isfinite(w[i])) {
      return 0;
    }
  }
  return 1;
}
