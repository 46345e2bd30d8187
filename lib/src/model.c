/*
 * model.c - the pre-validated model: parameters checked once, and the direct
 * forward solution at one torque.
 *
 * sparky_model_forward() is the library's cheapest full evaluation: it
 * solves the balances (equations.h, the linearisation's source) at the given
 * torque with scalars (one value per unknown where the linearisation carries
 * two), skips the parameter check the model already holds, and tests the
 * eight constraint groups on their margins with one rounding tolerance.
 */
#include "solve.h"
#include "trig.h"

/* A harmless, valid parameter set substituted when the caller's is invalid,
 * so that invalid input still runs the same instructions and yields finite
 * numbers (flagged SPARKY_FLAG_PARAMS). */
static const sparky_params safe_params = {SP_R(1.0), SP_R(1.0), SP_R(1.0),  SP_R(0.1), SP_R(0.5),
                                          SP_R(1.0), SP_R(0.0), SP_R(9.81), SP_R(1.0), SP_R(1.0),
                                          SP_R(0.0), SP_R(0.0), SP_R(0.0),  SP_R(1.0), SP_R(-1.0)};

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

/* The solve of equations.h with plain reals, at the torque T. */
#define SP_EN(x) x##_at
#define sp_num sparky_real
#define sp_npair sparky_real
#define SP_NC(k) (k)
#define SP_NT(k) (T * (k))
#define SP_NLIN(k0, k1) ((k0) + (k1)*T)
#define SP_NADD(x, y) ((x) + (y))
#define SP_NSUB(x, y) ((x) - (y))
#define SP_NSCALE(k, x) ((k) * (x))
#define SP_NDIV(x, d) ((x) / (d))
#define SP_NSEL(c, x, y) sp_sel(c, x, y)
#define SP_NNEG_IF(c, x) sp_sel(c, -(x), x)
#define SP_NPAIR_PM(b, x) ((b)-sp_abs(x))
#define SP_NPAIR_T(k) ((k)-sp_abs(T))
#define SP_NPAIR1(x) (x)
#define SP_NPAIR_SEL(c, x, y) sp_sel(c, x, y)
/* The unknowns and the margin of each constraint group at T. */
typedef struct sp_solution_at {
  sparky_real a, N_x, N_y, F_Wx, F_Wy, F_Lx, F_Ly, F_Ox, F_Oy, tip_moment, h_L_m;
  sparky_real geometry_margin, wellposed_margin;
  sparky_real floor, contact, contact_dir, tip_front, tip_back, slip, torque, stick;
} sp_solution_at;
#define sp_eout sp_solution_at
#define SP_EPUT(u, f, x) ((u)->f = (x))
#define SP_ECON(u, c, x) ((u)->c = (x))
#define SP_ECON2(u, c, x) ((u)->c = (x))
#include "equations.h"

uint32_t sparky_model_forward(const sparky_model *m, const sparky_input *in, sparky_direction dir,
                              sparky_mode mode, sparky_state *out) {
  const sparky_params *q = &m->p;
  sp_inputs x;
  sp_sanitize_inputs(in, dir, mode, &x);
  sparky_real T = x.T;
  sp_solution_at u;
  uint32_t solve_flags = sp_solve_at(m, &x, T, &u);

  sparky_real a = u.a, N_x = u.N_x, N_y = u.N_y, F_Wx = u.F_Wx, F_Wy = u.F_Wy;
  sparky_real F_Lx = u.F_Lx, F_Ly = u.F_Ly, F_Ox = u.F_Ox, F_Oy = u.F_Oy;
  sparky_real h = u.h_L_m;
  sparky_real geometry_margin = u.geometry_margin, wellposed_margin = u.wellposed_margin;
  /* 0 without a floor reaction */
  sparky_real x_p = sp_ratio_or_zero(u.tip_moment, F_Oy, SP_R(1e-30));
  sparky_real g_floor = u.floor, g_contact = u.contact, g_dir = u.contact_dir;
  sparky_real g_front = u.tip_front, g_back = u.tip_back, g_slip = u.slip;
  sparky_real g_torque = u.torque, g_stick = u.stick;
  sparky_real at_rest = SP_R(1.0) - x.s * x.s;

  /* Rounding tolerance of each margin: 64 epsilons of the sum of the
   * magnitudes of the forces (moments) it adds up, which bounds the
   * rounding error of that sum. */
  sparky_real aLx = sp_abs(F_Wx) + sp_abs(m->K_kg * a);
  sparky_real aLy = sp_abs(F_Ly);
  sparky_real aOy = m->FG_N + aLy;
  sparky_real aOx = sp_abs(F_Ox);
  sparky_real tip_sc = sp_abs(h) * aLx + m->half_ex_m * (aOy + aLy) + m->half_ey_m * aOx;
  sparky_real tiny = SP_TINY;
  uint32_t flags =
      m->flags | sp_bit_if(x.bad, SPARKY_FLAG_INPUT) | solve_flags |
      sp_below_bit(g_floor, SP_TOL * aOy + tiny, 0u) |
      sp_below_bit(g_contact, SP_TOL * aLx + tiny, 1u) |
      sp_below_bit(g_dir, SP_TOL * (q->mu_L * aLx + aLy) + tiny, 2u) |
      sp_below_bit(g_front, SP_TOL * tip_sc + tiny, 3u) |
      sp_below_bit(g_back, SP_TOL * tip_sc + tiny, 4u) |
      sp_below_bit(g_slip, SP_TOL * (q->mu_w * (m->Fg1_N + m->Fg2_N + aLy) + sp_abs(F_Wx)) + tiny,
                   5u) |
      sp_below_bit(g_torque, SP_TOL * q->T_max_Nm + tiny, 6u) |
      sp_below_bit(g_stick, SP_TOL * at_rest * (q->mu3 * aOy + aOx) + tiny, 7u);

  /* An overflow anywhere makes the plain sum of the outputs infinite or NaN
   * (or they are within a factor 20 of overflow, where they mean nothing
   * either); then every output is zeroed and only the invalid flags kept. */
  sparky_real sum = a + N_x + N_y + F_Wx + F_Wy + F_Lx + F_Ly + F_Ox + F_Oy + x_p + g_floor +
                    g_contact + g_dir + g_front + g_back + g_slip + g_torque + g_stick +
                    geometry_margin + wellposed_margin;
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

uint32_t sparky_linear_inverse(const sparky_linear *lin, sparky_real a_mps2,
                               sparky_real *torque_Nm) {
  uint32_t a_ok = sp_bounded(a_mps2, (sparky_real)SPARKY_VALUE_MAX);
  /* The torque must move a noticeably, against the frictionless gain. */
  sparky_real gain = lin->a.c1;
  uint32_t gain_ok = sp_gt(sp_abs(gain), SP_R(1e-6) * lin->gain_ref);
  sparky_real T = (sp_sel(a_ok, a_mps2, SP_R(0.0)) - lin->a.c0) / sp_sel(gain_ok, gain, SP_R(1.0));
  uint32_t T_ok = sp_finite(T);
  uint32_t flags = lin->flags | sp_bit_if(a_ok ^ 1u, SPARKY_FLAG_INPUT) |
                   sp_bit_if(gain_ok ^ 1u, SPARKY_FLAG_ILL_POSED) |
                   sp_bit_if(T_ok ^ 1u, SPARKY_FLAG_NUMERIC);
  *torque_Nm = sp_sel((uint32_t)((flags & SPARKY_FLAGS_INVALID) == 0u), T, SP_R(0.0));
  return flags;
}
