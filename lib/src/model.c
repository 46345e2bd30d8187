/*
 * model.c - the pre-validated model: parameters checked once, and the direct
 * forward solution at one torque.
 *
 * sparky_model_forward() is the library's cheapest full evaluation: it
 * solves the balances at the given torque with scalars (one value per
 * unknown where the linearisation carries two), skips the parameter check
 * the model already holds, and tests the eight constraint groups on their
 * margins with one rounding tolerance.  See docs/model.md for each line.
 */
#include "solve.h"
#include "trig.h"

/* A harmless, valid parameter set substituted when the caller's is invalid,
 * so that invalid input still runs the same instructions and yields finite
 * numbers (flagged SPARKY_FLAG_PARAMS). */
static const sparky_params safe_params = {
    SP_R(1.0), SP_R(1.0), SP_R(1.0), SP_R(0.1), SP_R(0.5), SP_R(1.0), SP_R(0.0), SP_R(9.81),
    SP_R(1.0), SP_R(1.0), SP_R(0.0), SP_R(0.0), SP_R(0.0), SP_R(1.0), SP_R(-1.0)};

/* c ? a : b for pointers, without a branch. */
static const sparky_params *params_sel(uint32_t c, const sparky_params *a, const sparky_params *b) {
  uintptr_t k = (uintptr_t)0 - (uintptr_t)(c & 1u);
  return (const sparky_params *)(((uintptr_t)a & k) | ((uintptr_t)b & ~k));
}

void sp_model_fill(sparky_model *m, const sparky_params *p, uint32_t valid, uint32_t check_bits) {
  const sparky_params *q = params_sel(valid, p, &safe_params);
  m->p = *q;
  m->flags = sp_bit_if(valid ^ 1u, SPARKY_FLAG_PARAMS);
  m->check_bits = check_bits;
  m->two_m1_kg = SP_R(2.0) * q->m1_kg;
  m->K_kg = m->two_m1_kg + q->m2_kg;
  m->Mt_kg = q->M_kg + m->K_kg;
  m->Fg1_N = m->two_m1_kg * q->g_mps2;
  m->Fg2_N = q->m2_kg * q->g_mps2;
  m->FG_N = q->M_kg * q->g_mps2;
  m->inv_r1_pm = SP_R(1.0) / q->r1_m;
  m->gain_ref = m->inv_r1_pm / m->Mt_kg;
  m->r2_Fg2_Nm = q->r2_m * m->Fg2_N;
  m->r2_m2_eq6 = q->eq6_inertia * q->r2_m * q->m2_kg;
  m->half_ex_m = SP_R(0.5) * q->e_x_m;
  m->half_ey_m = SP_R(0.5) * q->e_y_m;
}

uint32_t sparky_model_init(sparky_model *m, const sparky_params *p) {
  uint32_t bits = sparky_params_check(p);
  sp_model_fill(m, p, (uint32_t)(bits == 0u), bits);
  return bits;
}

uint32_t sparky_model_linearize(const sparky_model *m, const sparky_input *in, sparky_direction dir,
                                sparky_mode mode, sparky_linear *lin) {
  sp_inputs x;
  sp_sanitize_inputs(in, dir, mode, &x);
  sp_model_linearize_raw(m, &x, lin);
  return sp_linearize_finish(lin);
}

uint32_t sparky_model_forward(const sparky_model *m, const sparky_input *in, sparky_direction dir,
                              sparky_mode mode, sparky_state *out) {
  const sparky_params *q = &m->p;
  sp_inputs x;
  sp_sanitize_inputs(in, dir, mode, &x);
  sparky_real s = x.s;
  sparky_real moving = s * s;
  sparky_real T = x.T;

  sparky_real st, ct, sphi, cphi;
  sp_sincos_in_domain(x.theta, &st, &ct); /* checked by sp_sanitize_inputs */
  sp_sincos_in_domain(x.phi, &sphi, &cphi);

  /* The same solve as sp_model_linearize_raw(), evaluated at T. */
  sparky_real geometry_margin = st - ((sparky_real)SPARKY_SIN_THETA_MIN);
  uint32_t geometry_ok = (uint32_t)(geometry_margin >= SP_R(0.0));
  sparky_real S = q->l2_m * sp_sel(geometry_ok, st, ((sparky_real)SPARKY_SIN_THETA_MIN));
  sparky_real C = q->l2_m * ct;
  sparky_real n0 = -m->r2_Fg2_Nm * sphi;
  sparky_real n1 = SP_R(1.0) + C * m->inv_r1_pm;
  sparky_real Q = C * m->K_kg - m->r2_m2_eq6 * cphi;
  sparky_real smu = s * q->mu3;
  sparky_real SMt = S * m->Mt_kg;
  sparky_real D = SMt + smu * Q;
  sparky_real wellposed_margin = D / SMt - ((sparky_real)SPARKY_WELLPOSED_MIN);
  uint32_t wellposed_ok = (uint32_t)(wellposed_margin >= SP_R(0.0));
  sparky_real D_safe = sp_sel(wellposed_ok, D, ((sparky_real)SPARKY_WELLPOSED_MIN) * SMt);

  sparky_real inv_S = SP_R(1.0) / S;
  sparky_real F_Wx = T * m->inv_r1_pm;                                        /* Eq. 3 */
  sparky_real a = (smu * (n0 - S * m->FG_N) + moving * (S * F_Wx + smu * n1 * T)) / D_safe;
  sparky_real Ka = m->K_kg * a;
  sparky_real F_Lx = F_Wx - Ka;                                               /* Eq. 11 */
  sparky_real F_Ly = (n0 + n1 * T - Q * a) * inv_S;                                /* Eq. 12 */
  sparky_real F_Oy = m->FG_N - F_Ly;                                          /* Eq. 8 */
  sparky_real F_Ox = sp_sel(x.moving, -smu * F_Oy, q->M_kg * a - F_Lx);
  sparky_real F_Wy = m->Fg1_N + m->Fg2_N + F_Ly;                              /* Eqs. 2, 5 */

  uint32_t is_push = (uint32_t)(x.mode == (int32_t)SPARKY_MODE_PUSH);
  uint32_t is_pull = (uint32_t)(x.mode == (int32_t)SPARKY_MODE_LIFT_PULL);
  sparky_real h = sp_sel(is_push, q->l_L_m, m->half_ey_m);
  sparky_real m_L = h * F_Lx + m->half_ex_m * F_Ly - m->half_ey_m * F_Ox;     /* Eq. 9 about G */

  sparky_real N_x = m->two_m1_kg * a - F_Wx;                                 /* Eq. 1 */
  sparky_real N_y = m->Fg2_N + F_Ly;                                          /* Eq. 5 */
  sparky_real x_p = sp_ratio_or_zero(m_L, F_Oy, SP_R(1e-30)); /* 0 without a floor reaction */

  sparky_real at_rest = SP_R(1.0) - moving;
  sparky_real tip_base = m->half_ex_m * F_Oy;
  sparky_real F_Ox_rest = at_rest * F_Ox;
  sparky_real g_floor = F_Oy;
  sparky_real g_contact = sp_sel(is_pull, -F_Lx, F_Lx);
  sparky_real g_dir = sp_sel(is_push, q->mu_L * F_Lx - sp_abs(F_Ly), F_Ly);
  sparky_real g_front = tip_base - m_L;
  sparky_real g_back = tip_base + m_L;
  sparky_real g_slip = q->mu_w * F_Wy - sp_abs(F_Wx);
  sparky_real g_torque = q->T_max_Nm - sp_abs(T);
  sparky_real g_stick = at_rest * q->mu3 * F_Oy - sp_abs(F_Ox_rest);

  /* Rounding tolerance of each margin: 64 epsilons of the sum of the
   * magnitudes of the forces (moments) it adds up, which bounds the
   * rounding error of that sum. */
  sparky_real aLx = sp_abs(F_Wx) + sp_abs(Ka);
  sparky_real aLy = sp_abs(F_Ly);
  sparky_real aOy = m->FG_N + aLy;
  sparky_real aOx = sp_abs(F_Ox);
  sparky_real tip_sc = sp_abs(h) * aLx + m->half_ex_m * (aOy + aLy) + m->half_ey_m * aOx;
  sparky_real tiny = SP_TINY;
  uint32_t flags = m->flags | sp_bit_if(x.bad, SPARKY_FLAG_INPUT) |
                   sp_bit_if(geometry_ok ^ 1u, SPARKY_FLAG_GEOMETRY) |
                   sp_bit_if(wellposed_ok ^ 1u, SPARKY_FLAG_ILL_POSED) |
                   sp_below_bit(g_floor, SP_TOL * aOy + tiny, 0u) |
                   sp_below_bit(g_contact, SP_TOL * aLx + tiny, 1u) |
                   sp_below_bit(g_dir, SP_TOL * (q->mu_L * aLx + aLy) + tiny, 2u) |
                   sp_below_bit(g_front, SP_TOL * tip_sc + tiny, 3u) |
                   sp_below_bit(g_back, SP_TOL * tip_sc + tiny, 4u) |
                   sp_below_bit(g_slip, SP_TOL * (q->mu_w * (m->Fg1_N + m->Fg2_N + aLy) + sp_abs(F_Wx)) + tiny, 5u) |
                   sp_below_bit(g_torque, SP_TOL * q->T_max_Nm + tiny, 6u) |
                   sp_below_bit(g_stick, SP_TOL * at_rest * (q->mu3 * aOy + aOx) + tiny, 7u);

  /* An overflow anywhere makes the plain sum of the outputs infinite or NaN
   * (or they are within a factor 20 of overflow, where they mean nothing
   * either); then every output is zeroed and only the invalid flags kept. */
  sparky_real sum = a + N_x + N_y + F_Wx + F_Wy + F_Lx + F_Ly + F_Ox + F_Oy + x_p + g_floor + g_contact + g_dir +
                    g_front + g_back + g_slip + g_torque + g_stick + geometry_margin + wellposed_margin;
  uint32_t overflow = sp_finite(sum) ^ 1u;
  sp_zero4_if(overflow, &a, &N_x, &N_y, &F_Wx);
  sp_zero4_if(overflow, &F_Wy, &F_Lx, &F_Ly, &F_Ox);
  sp_zero4_if(overflow, &F_Oy, &x_p, &g_floor, &g_contact);
  sp_zero4_if(overflow, &g_dir, &g_front, &g_back, &g_slip);
  sp_zero4_if(overflow, &g_torque, &g_stick, &geometry_margin, &wellposed_margin);
  flags = sp_usel(overflow, (flags & SPARKY_FLAGS_INVALID) | SPARKY_FLAG_NUMERIC, flags);

  out->a_mps2 = a;
  out->N_x_N = N_x;
  out->N_y_N = N_y;
  out->F_Wx_N = F_Wx;
  out->F_Wy_N = F_Wy;
  out->F_Lx_N = F_Lx;
  out->F_Ly_N = F_Ly;
  out->F_Ox_N = F_Ox;
  out->F_Oy_N = F_Oy;
  out->x_p_m = x_p;
  out->h_L_m = h;
  sparky_margins *g = &out->margins;
  g->floor_N = g_floor;
  g->contact_N = g_contact;
  g->contact_dir_N = g_dir;
  g->tip_front_Nm = g_front;
  g->tip_back_Nm = g_back;
  g->slip_N = g_slip;
  g->torque_Nm = g_torque;
  g->stick_N = g_stick;
  g->geometry = geometry_margin;
  g->wellposed = wellposed_margin;
  out->flags = flags;
  return out->flags;
}

uint32_t sparky_linear_inverse(const sparky_linear *lin, sparky_real a_mps2, sparky_real *torque_Nm) {
  uint32_t a_ok = sp_bounded(a_mps2, (sparky_real)SPARKY_VALUE_MAX);
  /* The torque must move a noticeably, against the frictionless gain. */
  sparky_real gain = lin->a.c1;
  uint32_t gain_ok = sp_gt(sp_abs(gain), SP_R(1e-6) * lin->gain_ref);
  sparky_real T = (sp_sel(a_ok, a_mps2, SP_R(0.0)) - lin->a.c0) / sp_sel(gain_ok, gain, SP_R(1.0));
  uint32_t T_ok = sp_finite(T);
  uint32_t flags = lin->flags | sp_bit_if(a_ok ^ 1u, SPARKY_FLAG_INPUT) |
                   sp_bit_if(gain_ok ^ 1u, SPARKY_FLAG_ILL_POSED) | sp_bit_if(T_ok ^ 1u, SPARKY_FLAG_NUMERIC);
  *torque_Nm = sp_sel((uint32_t)((flags & SPARKY_FLAGS_INVALID) == 0u), T, SP_R(0.0));
  return flags;
}
