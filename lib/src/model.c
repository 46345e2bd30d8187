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

void sp_sanitize_inputs(const sparky_input *in, sparky_direction dir, sparky_mode mode, sp_inputs *x) {
  int32_t d = (int32_t)dir;
  int32_t md = (int32_t)mode;
  uint32_t dir_ok = (uint32_t)(d >= -1) & (uint32_t)(d <= 1);
  uint32_t mode_ok = (uint32_t)(md >= 0) & (uint32_t)(md < (int32_t)SPARKY_MODE_COUNT);
  uint32_t angles_ok = sp_bounded(in->theta_rad, (sparky_real)SPARKY_TRIG_MAX_RAD) &
                       sp_bounded(in->phi_rad, (sparky_real)SPARKY_TRIG_MAX_RAD);
  uint32_t torque_ok = sp_bounded(in->torque_Nm, (sparky_real)SPARKY_VALUE_MAX);
  uint32_t bad = (dir_ok & mode_ok & angles_ok & torque_ok) ^ 1u;
  x->s = (sparky_real)(int32_t)sp_usel(dir_ok, (uint32_t)d, 0u);
  x->mode = (int32_t)sp_usel(mode_ok, (uint32_t)md, 0u);
  x->theta = sp_sel(angles_ok, in->theta_rad, SP_R(1.5707963267948966));
  x->phi = sp_sel(angles_ok, in->phi_rad, SP_R(0.0));
  /* Any bad input zeroes the torque too, as sparky_forward() documents. */
  x->T = sp_sel(bad ^ 1u, in->torque_Nm, SP_R(0.0));
  x->bad = bad;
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
  sparky_sincos(x.theta, &st, &ct);
  sparky_sincos(x.phi, &sphi, &cphi);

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
  sparky_real F_Ox = sp_sel((uint32_t)(moving > SP_R(0.5)), -smu * F_Oy, q->M_kg * a - F_Lx);
  sparky_real F_Wy = m->Fg1_N + m->Fg2_N + F_Ly;                              /* Eqs. 2, 5 */

  uint32_t is_push = (uint32_t)(x.mode == (int32_t)SPARKY_MODE_PUSH);
  uint32_t is_pull = (uint32_t)(x.mode == (int32_t)SPARKY_MODE_LIFT_PULL);
  sparky_real h = sp_sel(is_push, q->l_L_m, m->half_ey_m);
  sparky_real m_L = h * F_Lx + m->half_ex_m * F_Ly - m->half_ey_m * F_Ox;     /* Eq. 9 about G */

  out->a_mps2 = a;
  out->N_x_N = m->two_m1_kg * a - F_Wx;                                       /* Eq. 1 */
  out->N_y_N = m->Fg2_N + F_Ly;                                               /* Eq. 5 */
  out->F_Wx_N = F_Wx;
  out->F_Wy_N = F_Wy;
  out->F_Lx_N = F_Lx;
  out->F_Ly_N = F_Ly;
  out->F_Ox_N = F_Ox;
  out->F_Oy_N = F_Oy;
  out->h_L_m = h;
  uint32_t has_floor = sp_gt(sp_abs(F_Oy), SP_R(1e-30));
  out->x_p_m = sp_sel(has_floor, m_L / sp_sel(has_floor, F_Oy, SP_R(1.0)), SP_R(0.0));

  sparky_margins *g = &out->margins;
  sparky_real at_rest = SP_R(1.0) - moving;
  sparky_real cone = q->mu_L * F_Lx;
  sparky_real tip_base = m->half_ex_m * F_Oy;
  sparky_real F_Ox_rest = at_rest * F_Ox;
  g->floor_N = F_Oy;
  g->contact_N = sp_sel(is_pull, -F_Lx, F_Lx);
  g->contact_dir_N = sp_sel(is_push, cone - sp_abs(F_Ly), F_Ly);
  g->tip_front_Nm = tip_base - m_L;
  g->tip_back_Nm = tip_base + m_L;
  g->slip_N = q->mu_w * F_Wy - sp_abs(F_Wx);
  g->torque_Nm = q->T_max_Nm - sp_abs(T);
  g->stick_N = at_rest * q->mu3 * F_Oy - sp_abs(F_Ox_rest);
  g->geometry = geometry_margin;
  g->wellposed = wellposed_margin;

  /* Rounding scale of each margin: the largest of the forces it is the sum
   * of, as sparky_forward() takes the largest term of its affine form. */
  sparky_real Lx_sc = sp_max(sp_abs(F_Wx), sp_abs(Ka));
  sparky_real Ly_sc = sp_abs(F_Ly);
  sparky_real Oy_sc = sp_max(m->FG_N, Ly_sc);
  sparky_real Ox_sc = sp_max(sp_abs(F_Ox), sp_sel((uint32_t)(moving > SP_R(0.5)), sp_abs(smu) * Oy_sc,
                                                  sp_max(sp_abs(q->M_kg * a), Lx_sc)));
  sparky_real dir_sc = sp_sel(is_push, sp_max(q->mu_L * Lx_sc, Ly_sc), Ly_sc);
  sparky_real tip_sc = sp_max(sp_max(sp_abs(h) * Lx_sc, m->half_ex_m * Oy_sc), m->half_ey_m * Ox_sc);
  sparky_real slip_sc = sp_max(q->mu_w * sp_max(m->Fg1_N + m->Fg2_N, Ly_sc), sp_abs(F_Wx));
  sparky_real torque_sc = sp_max(q->T_max_Nm, sp_abs(T));
  sparky_real stick_sc = at_rest * sp_max(q->mu3 * Oy_sc, Ox_sc);
#define SP_BELOW(margin, scale, bit) sp_bit_if(sp_lt(margin, -(SP_TOL * (scale) + SP_TINY)), bit)
  uint32_t flags = m->flags | sp_bit_if(x.bad, SPARKY_FLAG_INPUT) |
                   sp_bit_if(geometry_ok ^ 1u, SPARKY_FLAG_GEOMETRY) |
                   sp_bit_if(wellposed_ok ^ 1u, SPARKY_FLAG_ILL_POSED) |
                   SP_BELOW(g->floor_N, Oy_sc, SPARKY_FLAG_FLOOR) |
                   SP_BELOW(g->contact_N, Lx_sc, SPARKY_FLAG_CONTACT) |
                   SP_BELOW(g->contact_dir_N, dir_sc, SPARKY_FLAG_CONTACT_DIR) |
                   SP_BELOW(g->tip_front_Nm, tip_sc, SPARKY_FLAG_TIP_FRONT) |
                   SP_BELOW(g->tip_back_Nm, tip_sc, SPARKY_FLAG_TIP_BACK) |
                   SP_BELOW(g->slip_N, slip_sc, SPARKY_FLAG_SLIP) |
                   SP_BELOW(g->torque_Nm, torque_sc, SPARKY_FLAG_TORQUE) |
                   SP_BELOW(g->stick_N, stick_sc, SPARKY_FLAG_STICK);
#undef SP_BELOW
  uint32_t overflow = sp_outputs_finite(out) ^ 1u;
  sp_zero_outputs(overflow, out);
  out->flags = flags | sp_bit_if(overflow, SPARKY_FLAG_NUMERIC);
  return out->flags;
}

uint32_t sparky_linear_evaluate(const sparky_linear *lin, sparky_real torque_Nm, sparky_state *out) {
  /* With any bad input the torque is 0, as in sparky_forward(). */
  uint32_t ok = sp_bounded(torque_Nm, (sparky_real)SPARKY_VALUE_MAX) &
                (uint32_t)((lin->flags & SPARKY_FLAG_INPUT) == 0u);
  sp_evaluate(lin, sp_sel(ok, torque_Nm, SP_R(0.0)), ok ^ 1u, out);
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
