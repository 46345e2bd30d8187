/*
 * dynamics.c - the linearisation and its evaluation.
 *
 * Every unknown is affine in the torque T once theta, phi, the direction and
 * the mode are fixed: here the solve of equations.h produces coefficient
 * pairs (c0, c1), and the forward dynamics, the envelope and the inverse all
 * read off them; the evaluation at T is evaluate_lanes.h at one lane.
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

static sparky_affine aff_sub(sparky_affine x, sparky_affine y) {
  return aff(x.c0 - y.c0, x.c1 - y.c1);
}

static sparky_affine aff_sel(uint32_t c, sparky_affine x, sparky_affine y) {
  return aff(sp_sel(c, x.c0, y.c0), sp_sel(c, x.c1, y.c1));
}

/* x / d: one division for both coefficients. */
static sparky_affine aff_div(sparky_affine x, sparky_real d) { return aff_scale(SP_R(1.0) / d, x); }

/* A constraint pair: both sides must be >= 0. */
typedef struct sp_aff_pair {
  sparky_affine lo, hi;
} sp_aff_pair;

static sp_aff_pair aff_pair(sparky_affine lo, sparky_affine hi) {
  sp_aff_pair r;
  r.lo = lo;
  r.hi = hi;
  return r;
}

static sp_aff_pair aff_pair_sel(uint32_t c, sp_aff_pair x, sp_aff_pair y) {
  return aff_pair(aff_sel(c, x.lo, y.lo), aff_sel(c, x.hi, y.hi));
}

/* The solve of equations.h as affine functions of T. */
#define SP_EN(x) x##_affine
#define sp_num sparky_affine
#define sp_npair sp_aff_pair
#define SP_NC(k) aff(k, SP_R(0.0))
#define SP_NT(k) aff(SP_R(0.0), k)
#define SP_NLIN(k0, k1) aff(k0, k1)
#define SP_NADD(x, y) aff_add(x, y)
#define SP_NSUB(x, y) aff_sub(x, y)
#define SP_NSCALE(k, x) aff_scale(k, x)
#define SP_NDIV(x, d) aff_div(x, d)
#define SP_NSEL(c, x, y) aff_sel(c, x, y)
#define SP_NNEG_IF(c, x) aff_scale(sp_sel(c, SP_R(-1.0), SP_R(1.0)), x)
#define SP_NPAIR_PM(b, x) aff_pair(aff_sub(b, x), aff_add(b, x))
#define SP_NPAIR_T(k) aff_pair(aff(k, SP_R(-1.0)), aff(k, SP_R(1.0)))
#define SP_NPAIR1(x) aff_pair(x, x)
#define SP_NPAIR_SEL(c, x, y) aff_pair_sel(c, x, y)
/* Into a sparky_linear, the constraints in the order of sparky.h. */
enum {
  SP_C_floor,
  SP_C_contact,
  SP_C_contact_dir,
  SP_C_tip_front = 4,
  SP_C_tip_back,
  SP_C_slip,
  SP_C_torque = 8,
  SP_C_stick = 10
};
#define sp_eout sparky_linear
#define SP_EPUT(u, f, x) ((u)->f = (x))
#define SP_ECON(u, c, x) ((u)->constraint[SP_C_##c] = (x))
#define SP_ECON2(u, c, p)                                                                          \
  do {                                                                                             \
    sp_aff_pair p_ = (p);                                                                          \
    (u)->constraint[SP_C_##c] = p_.lo;                                                             \
    (u)->constraint[SP_C_##c + 1] = p_.hi;                                                         \
  } while (0)
#include "equations.h"

/* Applies X to the affine members of a linearisation two at a time. */
/* clang-format off */
#define SP_EACH_AFFINE_PAIR(X, lin)                                                              \
  X((lin)->a, (lin)->N_x) X((lin)->N_y, (lin)->F_Wx) X((lin)->F_Wy, (lin)->F_Lx)                 \
  X((lin)->F_Ly, (lin)->F_Ox) X((lin)->F_Oy, (lin)->tip_moment)                                  \
  X((lin)->constraint[0], (lin)->constraint[1]) X((lin)->constraint[2], (lin)->constraint[3])    \
  X((lin)->constraint[4], (lin)->constraint[5]) X((lin)->constraint[6], (lin)->constraint[7])    \
  X((lin)->constraint[8], (lin)->constraint[9]) X((lin)->constraint[10], (lin)->constraint[11])
/* clang-format on */

/* If any coefficient overflowed, zero them all (a flagged zero map is safer
 * for a caller that ignores flags than infinities).  Returns 1 then.  x * 0
 * is NaN exactly for a NaN or infinite x, so one sum tests them all; the
 * clearing is one predicated store a word on the Cortex-M4F. */
static uint32_t sanitize_linear(sparky_linear *lin) {
  sparky_real z = lin->geometry_margin * SP_R(0.0) + lin->wellposed_margin * SP_R(0.0);
#define SP_POISON(x, y)                                                                            \
  z += (x).c0 * SP_R(0.0) + (x).c1 * SP_R(0.0) + (y).c0 * SP_R(0.0) + (y).c1 * SP_R(0.0);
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
  uint32_t flags = sp_solve_affine(m, x, SP_R(0.0), lin);
  lin->gain_ref = m->gain_ref;
  lin->s = x->s;
  lin->mode = x->mode;
  lin->flags = flags | sp_bit_if(x->bad, SPARKY_FLAG_INPUT) | m->flags;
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

uint32_t sparky_linear_evaluate(const sparky_linear *lin, sparky_real torque_Nm,
                                sparky_state *out) {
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
  res->eq[8] = -state->F_Lx_N * state->h_L_m - state->F_Ly_N * SP_R(0.5) * p->e_x_m +
               state->F_Oy_N * state->x_p_m + state->F_Ox_N * SP_R(0.5) * p->e_y_m;
  res->friction = sp_sel(sp_gt(s * s, SP_R(0.5)), state->F_Ox_N + s * p->mu3 * state->F_Oy_N, a);
  sparky_real scale = sp_max(sp_abs(T / p->r1_m), sp_max(FG, Fg1 + Fg2));
  scale = sp_max(scale, sp_max(sp_abs(state->N_x_N), sp_abs(state->N_y_N)));
  scale = sp_max(scale, sp_max(sp_abs(state->F_Wx_N), sp_abs(state->F_Wy_N)));
  scale = sp_max(scale, sp_max(sp_abs(state->F_Lx_N), sp_abs(state->F_Ly_N)));
  scale = sp_max(scale, sp_max(sp_abs(state->F_Ox_N), sp_abs(state->F_Oy_N)));
  res->force_scale_N = scale;
}
