/*
 * dynamics.c - the closed-form solution of the Newton-Euler balances.
 *
 * Every unknown is affine in the torque T once theta, phi, the direction and
 * the mode are fixed, so the solve produces coefficient pairs (c0, c1) and
 * the forward dynamics, the envelope and the inverse all read off them.
 * See docs/model.md for the derivation of each line.
 */
#include <math.h> /* NAN only: the library calls nothing of libm */

#include "solve.h"
#include "trig.h"

const uint32_t sp_constraint_bit[SPARKY_CONSTRAINT_COUNT] = {
    SPARKY_FLAG_FLOOR,     SPARKY_FLAG_CONTACT,  SPARKY_FLAG_CONTACT_DIR, SPARKY_FLAG_CONTACT_DIR,
    SPARKY_FLAG_TIP_FRONT, SPARKY_FLAG_TIP_BACK, SPARKY_FLAG_SLIP,        SPARKY_FLAG_SLIP,
    SPARKY_FLAG_TORQUE,    SPARKY_FLAG_TORQUE,   SPARKY_FLAG_STICK,       SPARKY_FLAG_STICK};

static sparky_affine aff(sparky_real c0, sparky_real c1) {
  sparky_affine r;
  r.c0 = c0;
  r.c1 = c1;
  return r;
}

static sparky_affine aff_scale(sparky_real k, sparky_affine x) { return aff(k * x.c0, k * x.c1); }

static sparky_affine aff_add(sparky_affine x, sparky_affine y) {
  return aff(x.c0 + y.c0, x.c1 + y.c1);
}

static sparky_affine aff_sel(uint32_t c, sparky_affine x, sparky_affine y) {
  return aff(sp_sel(c, x.c0, y.c0), sp_sel(c, x.c1, y.c1));
}

/* The contact-direction constraints of each mode, as two affine functions:
 * push: friction cone mu_L F_Lx -/+ F_Ly; lift modes: F_Ly >= 0 (twice). */
static void contact_dir_constraints(uint32_t is_push, sparky_real mu_L, sparky_affine F_Lx,
                                    sparky_affine F_Ly, sparky_affine *c_a, sparky_affine *c_b) {
  sparky_affine cone = aff_scale(mu_L, F_Lx);
  *c_a = aff_sel(is_push, aff_add(cone, aff_scale(SP_R(-1.0), F_Ly)), F_Ly);
  *c_b = aff_sel(is_push, aff_add(cone, F_Ly), F_Ly);
}

/* Applies X to the affine members of a linearisation two at a time. */
#define SP_EACH_AFFINE_PAIR(X, lin)                                                              \
  X((lin)->a, (lin)->N_x) X((lin)->N_y, (lin)->F_Wx) X((lin)->F_Wy, (lin)->F_Lx)                 \
  X((lin)->F_Ly, (lin)->F_Ox) X((lin)->F_Oy, (lin)->tip_moment)                                  \
  X((lin)->constraint[0], (lin)->constraint[1]) X((lin)->constraint[2], (lin)->constraint[3])    \
  X((lin)->constraint[4], (lin)->constraint[5]) X((lin)->constraint[6], (lin)->constraint[7])    \
  X((lin)->constraint[8], (lin)->constraint[9]) X((lin)->constraint[10], (lin)->constraint[11])

/* If any coefficient overflowed, zero them all (a flagged zero map is safer
 * for a caller that ignores flags than infinities).  Returns 1 then.  x * 0
 * is NaN exactly for a NaN or infinite x, so one sum tests them all; the
 * clearing is one predicated store a word on the Cortex-M4F. */
static uint32_t sanitize_linear(sparky_linear *lin) {
  sparky_real z = lin->geometry_margin * SP_R(0.0) + lin->wellposed_margin * SP_R(0.0);
#define SP_POISON(x, y) z += (x).c0 * SP_R(0.0) + (x).c1 * SP_R(0.0) + (y).c0 * SP_R(0.0) + (y).c1 * SP_R(0.0);
  SP_EACH_AFFINE_PAIR(SP_POISON, lin)
#undef SP_POISON
  uint32_t bad = sp_finite(z) ^ 1u;
#define SP_CLEAR(x, y) sp_clear4_if(bad, &(x).c0, &(x).c1, &(y).c0, &(y).c1);
  SP_EACH_AFFINE_PAIR(SP_CLEAR, lin)
#undef SP_CLEAR
  sp_bits keep = ~sp_mask(bad);
  lin->geometry_margin = sp_from_bits(sp_to_bits(lin->geometry_margin) & keep);
  lin->wellposed_margin = sp_from_bits(sp_to_bits(lin->wellposed_margin) & keep);
  return bad;
}

uint32_t sp_model_linearize_raw(const sparky_model *m, const sp_inputs *x, sparky_linear *lin) {
  const sparky_params *q = &m->p;
  sparky_real s = x->s;
  sparky_real moving = s * s;
  int32_t md = x->mode;

  sparky_real st, ct, sphi, cphi;
  sp_sincos_in_domain(x->theta, &st, &ct); /* checked by sp_sanitize_inputs */
  sp_sincos_in_domain(x->phi, &sphi, &cphi);

  sparky_real K = m->K_kg;
  sparky_real Mt = m->Mt_kg;
  sparky_real Fg1 = m->Fg1_N;
  sparky_real Fg2 = m->Fg2_N;
  sparky_real FG = m->FG_N;
  sparky_real inv_r1 = m->inv_r1_pm;

  /* Eq. 12 divides by S = l2 sin(theta); keep S away from 0. */
  sparky_real geometry_margin = st - ((sparky_real)SPARKY_SIN_THETA_MIN);
  uint32_t geometry_ok = (uint32_t)(geometry_margin >= SP_R(0.0));
  sparky_real S = q->l2_m * sp_sel(geometry_ok, st, ((sparky_real)SPARKY_SIN_THETA_MIN));
  sparky_real C = q->l2_m * ct;

  /* Eq. 6 solved for F_Ly with F_Lx = T/r1 - K a (Eq. 11):
   *   S F_Ly = n0 + n1 T - Q a. */
  sparky_real n0 = -m->r2_Fg2_Nm * sphi;
  sparky_real n1 = SP_R(1.0) + C * inv_r1;
  sparky_real Q = C * K - m->r2_m2_eq6 * cphi;

  /* Eq. 7 with Coulomb friction F_Ox = -s mu3 F_Oy and Eq. 8, times S:
   *   D a = (S/r1 + s mu3 n1) T + s mu3 (n0 - S FG). */
  sparky_real smu = s * q->mu3;
  sparky_real D = S * Mt + smu * Q;
  sparky_real wellposed_margin = D / (S * Mt) - ((sparky_real)SPARKY_WELLPOSED_MIN);
  uint32_t wellposed_ok = (uint32_t)(wellposed_margin >= SP_R(0.0));
  sparky_real D_safe = sp_sel(wellposed_ok, D, ((sparky_real)SPARKY_WELLPOSED_MIN) * S * Mt);
  sparky_real inv_D = SP_R(1.0) / D_safe;
  sparky_real inv_S = SP_R(1.0) / S;

  sparky_affine a = aff(smu * (n0 - S * FG) * inv_D, moving * (S * inv_r1 + smu * n1) * inv_D);
  sparky_affine F_Wx = aff(SP_R(0.0), inv_r1);                                  /* Eq. 3 */
  sparky_affine N_x = aff_add(aff_scale(m->two_m1_kg, a), aff_scale(SP_R(-1.0), F_Wx)); /* Eq. 1 */
  sparky_affine F_Lx = aff_add(F_Wx, aff_scale(-K, a));                         /* Eq. 11 */
  sparky_affine F_Ly = aff_scale(inv_S, aff_add(aff(n0, n1), aff_scale(-Q, a))); /* Eq. 12 */
  sparky_affine N_y = aff_add(aff(Fg2, SP_R(0.0)), F_Ly);                       /* Eq. 5 */
  sparky_affine F_Wy = aff_add(aff(Fg1, SP_R(0.0)), N_y);                       /* Eq. 2 */
  sparky_affine F_Oy = aff_add(aff(FG, SP_R(0.0)), aff_scale(SP_R(-1.0), F_Ly)); /* Eq. 8 */
  /* Moving: Coulomb.  At rest: whatever Eq. 7 needs (a = 0). */
  sparky_affine F_Ox = aff_sel(x->moving, aff_scale(-smu, F_Oy),
                               aff_add(aff_scale(q->M_kg, a), aff_scale(SP_R(-1.0), F_Lx)));

  uint32_t is_push = (uint32_t)(md == (int32_t)SPARKY_MODE_PUSH);
  uint32_t is_pull = (uint32_t)(md == (int32_t)SPARKY_MODE_LIFT_PULL);
  sparky_real h = sp_sel(is_push, q->l_L_m, m->half_ey_m);
  sparky_real half_ex = m->half_ex_m;
  /* Moment of the robot's and the friction's forces about G (Eq. 9). */
  sparky_affine tip_moment = aff_add(aff_add(aff_scale(h, F_Lx), aff_scale(half_ex, F_Ly)),
                                     aff_scale(-m->half_ey_m, F_Ox));

  lin->a = a;
  lin->N_x = N_x;
  lin->N_y = N_y;
  lin->F_Wx = F_Wx;
  lin->F_Wy = F_Wy;
  lin->F_Lx = F_Lx;
  lin->F_Ly = F_Ly;
  lin->F_Ox = F_Ox;
  lin->F_Oy = F_Oy;
  lin->tip_moment = tip_moment;
  lin->h_L_m = h;
  lin->geometry_margin = geometry_margin;
  lin->wellposed_margin = wellposed_margin;
  lin->gain_ref = m->gain_ref;
  lin->s = s;
  lin->mode = md;

  sparky_affine *c = lin->constraint;
  c[0] = F_Oy;
  c[1] = aff_scale(sp_sel(is_pull, SP_R(-1.0), SP_R(1.0)), F_Lx);
  contact_dir_constraints(is_push, q->mu_L, F_Lx, F_Ly, &c[2], &c[3]);
  c[4] = aff_add(aff_scale(half_ex, F_Oy), aff_scale(SP_R(-1.0), tip_moment));
  c[5] = aff_add(aff_scale(half_ex, F_Oy), tip_moment);
  c[6] = aff_add(aff_scale(q->mu_w, F_Wy), aff_scale(SP_R(-1.0), F_Wx));
  c[7] = aff_add(aff_scale(q->mu_w, F_Wy), F_Wx);
  c[8] = aff(q->T_max_Nm, SP_R(-1.0));
  c[9] = aff(q->T_max_Nm, SP_R(1.0));
  sparky_real at_rest = SP_R(1.0) - moving;
  sparky_affine stick = aff_scale(at_rest * q->mu3, F_Oy);
  sparky_affine F_Ox_rest = aff_scale(at_rest, F_Ox);
  c[10] = aff_add(stick, aff_scale(SP_R(-1.0), F_Ox_rest));
  c[11] = aff_add(stick, F_Ox_rest);

  lin->flags = sp_bit_if(geometry_ok ^ 1u, SPARKY_FLAG_GEOMETRY) |
               sp_bit_if(wellposed_ok ^ 1u, SPARKY_FLAG_ILL_POSED) |
               sp_bit_if(x->bad, SPARKY_FLAG_INPUT) | m->flags;
  return lin->flags;
}

uint32_t sp_linearize_raw(const sparky_params *p, const sparky_input *in, sparky_direction dir,
                          sparky_mode mode, sparky_linear *lin) {
  sparky_model m;
  sp_model_fill(&m, p, sp_params_ok(p), 0u);
  sp_inputs x;
  sp_sanitize_inputs(in, dir, mode, &x);
  return sp_model_linearize_raw(&m, &x, lin);
}

uint32_t sp_linearize_finish(sparky_linear *lin) {
  lin->flags |= sp_bit_if(sanitize_linear(lin), SPARKY_FLAG_NUMERIC);
  return lin->flags;
}

uint32_t sparky_linearize(const sparky_params *p, const sparky_input *in, sparky_direction dir,
                          sparky_mode mode, sparky_linear *lin) {
  sp_linearize_raw(p, in, dir, mode, lin);
  return sp_linearize_finish(lin);
}

/* sp_evaluate() is the lane kernel of evaluate_lanes.h at one lane: the
 * plain scalar operations of fixed.h. */
#define SP_LN(x) x##_1
#define sp_lreal sparky_real
#define sp_lmask uint32_t
#define sp_lbits uint32_t
#define SP_LSET1(x) (x)
#define SP_LBITS(x) (x)
#define SP_LMASK1(c) (c)
#define SP_LNOT(m) ((m) ^ 1u)
#define SP_LLT(a, b) sp_lt(a, b)
#define SP_LIS_ZERO(x) ((uint32_t)((x) == SP_R(0.0)))
#define SP_LBIT_IF(m, b) sp_bit_if(m, b)
#define SP_LUSEL(m, a, b) sp_usel(m, a, b)
#define SP_LSEL(m, a, b) sp_sel(m, a, b)
#define SP_LABS(x) sp_abs(x)
#define SP_LMIN(a, b) sp_min(a, b)
#define SP_LMAX(a, b) sp_max(a, b)
#define SP_LRATIO_OR_ZERO(n, d, lim) sp_ratio_or_zero(n, d, lim)
#define SP_LZERO4_IF(m, a, b, x, y) sp_zero4_if(m, a, b, x, y)
#define SP_LBOUNDED(x, lim) sp_bounded(x, lim)
#define SP_LPUT(out, f, x) ((out)->f = (x))
#define SP_LPUT_FLAGS(out, x) ((out)->flags = (x))
#include "evaluate_lanes.h"

void sp_evaluate(const sparky_linear *lin, sparky_real T, uint32_t input_bad, sparky_state *out) {
  sp_evaluate_lanes_1(lin, T, input_bad, out);
}

uint32_t sparky_linear_evaluate(const sparky_linear *lin, sparky_real torque_Nm, sparky_state *out) {
  uint32_t ok = sp_torque_ok_1(lin, torque_Nm);
  sp_evaluate(lin, sp_sel(ok, torque_Nm, SP_R(0.0)), ok ^ 1u, out);
  return out->flags;
}

uint32_t sparky_forward(const sparky_params *p, const sparky_input *in, sparky_direction dir,
                        sparky_mode mode, sparky_state *out) {
  /* Through the linearisation, not sparky_model_forward(): so that the
   * result is exactly the envelope's at the ends of the torque range. */
  sparky_linear lin;
  uint32_t flags = sp_linearize_raw(p, in, dir, mode, &lin);
  sparky_real T = sp_sel((flags & SPARKY_FLAG_INPUT) == 0u, in->torque_Nm, SP_R(0.0));
  sp_evaluate(&lin, T, 0u, out);
  return out->flags;
}

uint32_t sparky_inverse(const sparky_params *p, const sparky_input *in, sparky_direction dir,
                        sparky_real a_mps2, sparky_real *torque_Nm) {
  sparky_linear lin;
  sp_linearize_raw(p, in, dir, SPARKY_MODE_PUSH, &lin);
  return sparky_linear_inverse(&lin, a_mps2, torque_Nm);
}

void sparky_residuals(const sparky_params *p, const sparky_input *in, sparky_direction dir,
                      const sparky_state *state, sparky_residual_report *res) {
  sparky_real st, ct, sphi, cphi;
  sparky_sincos(in->theta_rad, &st, &ct);
  sparky_sincos(in->phi_rad, &sphi, &cphi);
  sparky_real T = in->torque_Nm;
  sparky_real a = state->a_mps2;
  sparky_real s = (sparky_real)(int32_t)dir;
  sparky_real Fg1 = SP_R(2.0) * p->m1_kg * p->g_mps2;
  sparky_real Fg2 = p->m2_kg * p->g_mps2;
  sparky_real FG = p->M_kg * p->g_mps2;
  res->eq[0] = SP_R(2.0) * p->m1_kg * a - state->N_x_N - state->F_Wx_N;
  res->eq[1] = -state->N_y_N - Fg1 + state->F_Wy_N;
  res->eq[2] = -T + p->r1_m * state->F_Wx_N;
  res->eq[3] = p->m2_kg * a + state->N_x_N + state->F_Lx_N;
  res->eq[4] = state->N_y_N - Fg2 - state->F_Ly_N;
  /* A checker hides nothing: an angle outside the sin/cos domain (NaN
   * included) makes the one balance that uses the angles NaN, where
   * sparky_sincos() alone would check it at the angle 0. */
  sparky_real angle_poison = sp_sel(sp_angles_ok(in), SP_R(0.0), (sparky_real)NAN);
  res->eq[5] = T - p->r2_m * (sphi * Fg2 - p->eq6_inertia * cphi * p->m2_kg * a) +
               p->l2_m * (ct * state->F_Lx_N - st * state->F_Ly_N) + angle_poison;
  res->eq[6] = p->M_kg * a - state->F_Lx_N - state->F_Ox_N;
  res->eq[7] = state->F_Ly_N - FG + state->F_Oy_N;
  res->eq[8] = -state->F_Lx_N * state->h_L_m - state->F_Ly_N * SP_R(0.5) * p->e_x_m + state->F_Oy_N * state->x_p_m +
               state->F_Ox_N * SP_R(0.5) * p->e_y_m;
  res->friction = sp_sel(sp_gt(s * s, SP_R(0.5)), state->F_Ox_N + s * p->mu3 * state->F_Oy_N, a);
  sparky_real scale = sp_max(sp_abs(T / p->r1_m), sp_max(FG, Fg1 + Fg2));
  scale = sp_max(scale, sp_max(sp_abs(state->N_x_N), sp_abs(state->N_y_N)));
  scale = sp_max(scale, sp_max(sp_abs(state->F_Wx_N), sp_abs(state->F_Wy_N)));
  scale = sp_max(scale, sp_max(sp_abs(state->F_Lx_N), sp_abs(state->F_Ly_N)));
  scale = sp_max(scale, sp_max(sp_abs(state->F_Ox_N), sp_abs(state->F_Oy_N)));
  res->force_scale_N = scale;
}
