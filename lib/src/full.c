/*
 * full.c - the full planar dynamics, one contact mode at a time (full.h).
 *
 * docs/model.md section 10 derives every line: the robot's 2x2 mass matrix
 * with the wheel model of the mode folded in, the box's diagonal one, five
 * contact rows with their velocity terms, and the Schur complement J W B
 * of the KKT system, solved in a fixed order without pivoting.  Choices are
 * masks (fixed.h): every mode runs the same instructions.
 */
#include <stddef.h>

#include "fixed.h"
#include "sparky/full.h"

#define NR SPARKY_FULL_ROWS
#define ND SPARKY_FULL_DOF

/* Harmless body parameters for the harmless sparky_params of model.c
 * (m1 1 kg, r1 0.1 m, m2 1 kg, r2 0.5 m): a solid disc and a rod. */
static const sparky_body_params safe_body = {SP_R(0.005), SP_R(0.08333333333333333), SP_R(0.0)};

/* The stages of the solve are kept out of line: inlined into one function
 * their temporaries exceed the Cortex-M4F build's stack limit per function. */
#if defined(__GNUC__)
#define FULL_STAGE __attribute__((noinline)) static
#else
#define FULL_STAGE static
#endif

/* The loops of the solve have fixed trip counts (5 rows, 5 coordinates,
 * 13 margins, the result's fields).  FULL_UNROLL unrolls them completely on
 * every target, so the host's build runs them as straight-line code too
 * (fewer instructions per call: make fixed-cost).  The Cortex-M4F build
 * also needs ARM_LIB_LOOPS_full (firmware/stm32.mk: small helpers inlined
 * so that their row index is a constant, no memset); the few loops left
 * unmarked are those the pragma made longer there (make mcu-costs). */
#if defined(__GNUC__)
#define FULL_UNROLL _Pragma("GCC unroll 64")
#else
#define FULL_UNROLL
#endif

/* Sums of outputs beyond this count as an overflow (far inside both formats). */
#define FULL_OVERFLOW SP_R(1e30)

void sparky_body_params_default(const sparky_params *p, sparky_body_params *b) {
  b->J_w_kgm2 = SP_R(0.5) * p->m1_kg * p->r1_m * p->r1_m;
  b->I2_kgm2 = p->m2_kg * p->r2_m * p->r2_m / SP_R(3.0);
  b->restitution = SP_R(0.0);
}

uint32_t sparky_body_params_check(const sparky_body_params *b) {
  const sparky_real v[3] = {b->J_w_kgm2, b->I2_kgm2, b->restitution};
  uint32_t bits = 0u;
  for (int k = 0; k < 3; ++k) {
    bits |= sp_bit_if(sp_finite(v[k]) ^ 1u, 1u << SPARKY_ERR_NOT_FINITE);
    bits |= sp_bit_if(sp_bounded(v[k], (sparky_real)SPARKY_VALUE_MAX) ^ 1u, 1u << SPARKY_ERR_RANGE);
  }
  bits |= sp_bit_if(sp_neg(b->J_w_kgm2) | sp_neg(b->I2_kgm2), 1u << SPARKY_ERR_MASS);
  bits |= sp_bit_if(sp_neg(b->restitution) | (uint32_t) !(b->restitution <= SP_R(1.0)),
                    1u << SPARKY_ERR_OPTION);
  return bits;
}

static const sparky_body_params *body_sel(uint32_t c, const sparky_body_params *a,
                                          const sparky_body_params *b) {
  uintptr_t k = (uintptr_t)0 - (uintptr_t)(c & 1u);
  return (const sparky_body_params *)(((uintptr_t)a & k) | ((uintptr_t)b & ~k));
}

uint32_t sparky_full_model_init(sparky_full_model *m, const sparky_params *p,
                                const sparky_body_params *b) {
  const uint32_t pbits = sparky_model_init(&m->base, p);
  const uint32_t bbits = sparky_body_params_check(b);
  /* with the harmless sparky_params, the harmless bodies too */
  const sparky_body_params *bb = body_sel((uint32_t)((pbits | bbits) == 0u), b, &safe_body);
  const sparky_params *q = &m->base.p;
  m->b = *bb;
  m->body_check_bits = bbits;
  m->flags = m->base.flags | sp_bit_if((uint32_t)(bbits != 0u), SPARKY_FLAG_PARAMS);
  m->Ib_kgm2 = q->M_kg * (q->e_x_m * q->e_x_m + q->e_y_m * q->e_y_m) / SP_R(12.0);
  m->m2r2_kgm = q->m2_kg * q->r2_m;
  m->Iphi_kgm2 = bb->I2_kgm2 + m->m2r2_kgm * q->r2_m;
  m->wheel_mass_kg = SP_R(2.0) * bb->J_w_kgm2 * m->base.inv_r1_pm * m->base.inv_r1_pm;
  m->Kg_N = m->base.Fg1_N + m->base.Fg2_N;
  m->scale_N = m->Kg_N + m->base.FG_N;
  return pbits | bbits;
}

/* ---- inputs ---------------------------------------------------------------- */

/* The sanitised inputs of one evaluation. */
typedef struct fm_x {
  sparky_real x, phi, xb, yb, beta, v, phid, vbx, vby, bd, psid, T, arm;
  int32_t wheel, hand, support, floor;
  uint32_t flags;
} fm_x;

static uint32_t in_set(int32_t v, int32_t lo, int32_t hi) {
  return (uint32_t)(v >= lo) & (uint32_t)(v <= hi);
}

/* Every field checked; one bad field replaces all of them by the source's
 * pose at rest (arm horizontal, box against the hand, flat) in the
 * source's mode. */
static void sanitize(const sparky_full_model *m, const sparky_full_state *s,
                     const sparky_full_mode *mode, const sparky_full_input *in, fm_x *x) {
  const sparky_real vmax = (sparky_real)SPARKY_VALUE_MAX, amax = (sparky_real)SPARKY_TRIG_MAX_RAD;
  uint32_t ok = sp_bounded(s->x_m, vmax) & sp_bounded(s->xb_m, vmax) & sp_bounded(s->yb_m, vmax) &
                sp_bounded(s->v_mps, vmax) & sp_bounded(s->phi_dot_radps, vmax) &
                sp_bounded(s->vbx_mps, vmax) & sp_bounded(s->vby_mps, vmax) &
                sp_bounded(s->beta_dot_radps, vmax) & sp_bounded(s->psi_dot_radps, vmax) &
                sp_bounded(in->torque_Nm, vmax);
  ok &= sp_bounded(s->phi_rad, amax) & sp_bounded(s->beta_rad, amax) &
        sp_bounded(s->psi_rad, amax) & sp_bounded(in->arm_rad, amax) &
        sp_bounded(s->phi_rad + in->arm_rad, amax);
  ok &= in_set(mode->wheel, -1, 1) & in_set(mode->hand, -1, 2) & in_set(mode->support, -1, 1) &
        in_set(mode->floor, -1, 1);
  const sparky_params *q = &m->base.p;
  const sparky_real z = SP_R(0.0);
  x->x = sp_sel(ok, s->x_m, z);
  x->phi = sp_sel(ok, s->phi_rad, z);
  x->xb = sp_sel(ok, s->xb_m, q->l2_m + m->base.half_ex_m);
  x->yb = sp_sel(ok, s->yb_m, m->base.half_ey_m);
  x->beta = sp_sel(ok, s->beta_rad, z);
  x->v = sp_sel(ok, s->v_mps, z);
  x->phid = sp_sel(ok, s->phi_dot_radps, z);
  x->vbx = sp_sel(ok, s->vbx_mps, z);
  x->vby = sp_sel(ok, s->vby_mps, z);
  x->bd = sp_sel(ok, s->beta_dot_radps, z);
  x->psid = sp_sel(ok, s->psi_dot_radps, z);
  x->T = sp_sel(ok, in->torque_Nm, z);
  x->arm = sp_sel(ok, in->arm_rad, SP_R(1.5707963267948966));
  x->wheel = (int32_t)sp_usel(ok, (uint32_t)mode->wheel, 0u);
  x->hand = (int32_t)sp_usel(ok, (uint32_t)mode->hand, 0u);
  x->support = (int32_t)sp_usel(ok, (uint32_t)mode->support, 0u);
  x->floor = (int32_t)sp_usel(ok, (uint32_t)mode->floor, 1u);
  x->flags = m->flags | sp_bit_if(ok ^ 1u, SPARKY_FLAG_INPUT);
}

/* ---- the system ------------------------------------------------------------ */

/* The mode as numbers, and the inverse of the block-diagonal mass matrix. */
typedef struct fm_sys {
  sparky_real active[NR]; /* 1 for the mode's rows, else 0 */
  sparky_real roll, sig_w, sig_L, sig_3, s_w, s_L, s_3, flat, c_a;
  sparky_real Wa, Wb, Wc, Wd; /* robot block of W = M^-1 */
  sparky_real inv_M, inv_Ib;
  sparky_real sphi, cphi, sb, cb;
  sparky_real live; /* 1 evaluating, 0 for an impulse (no finite forces) */
  uint32_t flags;
} fm_sys;

static sparky_real as_real(uint32_t c) { return sp_sel(c, SP_R(1.0), SP_R(0.0)); }

/* max by mask: gcc turned sp_max's conditional form into a branch
 * here (make fixed-cost saw the count vary). */
static sparky_real fm_max(sparky_real a, sparky_real b) { return sp_sel(sp_gt(a, b), a, b); }

FULL_STAGE void mode_numbers(const sparky_full_model *m, const fm_x *x, fm_sys *y) {
  const sparky_params *q = &m->base.p;
  y->roll = as_real((uint32_t)(x->wheel == 0));
  y->s_w = (sparky_real)x->wheel;
  y->sig_w = -q->mu_w * y->s_w;
  y->s_L = as_real((uint32_t)(x->hand == 1)) - as_real((uint32_t)(x->hand == -1));
  y->sig_L = q->mu_L * y->s_L;
  y->s_3 = (sparky_real)x->floor;
  y->sig_3 = -q->mu3 * y->s_3;
  y->flat = as_real((uint32_t)(x->support == 0));
  y->c_a = (sparky_real)x->support * m->base.half_ex_m;
  y->active[0] = as_real((uint32_t)(x->hand != 2));
  y->active[1] = as_real((uint32_t)(x->hand == 0));
  y->active[2] = SP_R(1.0);
  y->active[3] = as_real((uint32_t)(x->floor == 0));
  y->active[4] = y->flat;
}

/* The robot's mass matrix with the wheels' mode folded in (10.4), inverted
 * in closed form; ILL_POSED when its determinant is not clearly positive. */
FULL_STAGE void mass_inverse(const sparky_full_model *m, fm_sys *y) {
  const sparky_real M11 = m->base.K_kg + y->roll * m->wheel_mass_kg;
  const sparky_real M12 = m->m2r2_kgm * (y->cphi + y->sig_w * y->sphi);
  const sparky_real M21 = m->m2r2_kgm * y->cphi;
  const sparky_real M22 = m->Iphi_kgm2;
  const sparky_real ref = M11 * M22;
  const sparky_real det = ref - M12 * M21;
  const uint32_t ok = (uint32_t)(det >= (sparky_real)SPARKY_WELLPOSED_MIN * ref);
  const sparky_real inv = SP_R(1.0) / sp_sel(ok, det, ref);
  y->flags |= sp_bit_if(ok ^ 1u, SPARKY_FLAG_ILL_POSED);
  y->Wa = M22 * inv;
  y->Wb = -M12 * inv;
  y->Wc = -M21 * inv;
  y->Wd = M11 * inv;
  y->inv_M = SP_R(1.0) / m->base.p.M_kg;
  y->inv_Ib = SP_R(1.0) / m->Ib_kgm2;
}

static void apply_W(const fm_sys *y, const sparky_real in[ND], sparky_real o[ND]) {
  o[0] = y->Wa * in[0] + y->Wb * in[1];
  o[1] = y->Wc * in[0] + y->Wd * in[1];
  o[2] = y->inv_M * in[2];
  o[3] = y->inv_M * in[3];
  o[4] = y->inv_Ib * in[4];
}

static sparky_real dot(const sparky_real a[ND], const sparky_real b[ND]) {
  return a[0] * b[0] + a[1] * b[1] + a[2] * b[2] + a[3] * b[3] + a[4] * b[4];
}

/* The five rows J_k and velocity terms c_k (10.3), and the relative motion
 * that does not need the accelerations. */
FULL_STAGE void contact_rows(const sparky_full_model *m, const fm_x *x, fm_sys *y,
                             sparky_full_result *out) {
  const sparky_params *q = &m->base.p;
  sparky_real sth, cth;
  sparky_sincos(x->phi, &y->sphi, &y->cphi);
  sparky_sincos(x->phi + x->arm, &sth, &cth);
  sparky_sincos(x->beta, &y->sb, &y->cb);
  const sparky_real sb = y->sb, cb = y->cb, bd = x->bd, bd2 = bd * bd;
  const sparky_real l2 = q->l2_m, p2 = x->phid * x->phid;
  /* the hand L, its velocity and the velocity-squared part of its acceleration */
  const sparky_real dx = x->x + l2 * sth - x->xb, dy = q->r1_m + l2 * cth - x->yb;
  const sparky_real dvx = x->v + l2 * cth * x->phid - x->vbx, dvy = -l2 * sth * x->phid - x->vby;
  const sparky_real Lqx = -l2 * sth * p2, Lqy = -l2 * cth * p2;
  const sparky_real df = dx * cb - dy * sb, du = dx * sb + dy * cb;
  const sparky_real dvf = dvx * cb - dvy * sb, dvu = dvx * sb + dvy * cb;
  const sparky_real f_dL = l2 * (cb * cth + sb * sth), u_dL = l2 * (sb * cth - cb * sth);
  const sparky_real Jn[ND] = {-cb, -f_dL, cb, -sb, du};
  const sparky_real Jt[ND] = {-sb, -u_dL, sb, cb, -df};
  /* the box's support point P = G + c_a f - (e_y/2) u */
  const sparky_real hey = m->base.half_ey_m;
  const sparky_real px = y->c_a * cb - hey * sb, py = -y->c_a * sb - hey * cb;
  FULL_UNROLL
  for (int j = 0; j < ND; ++j) {
    out->J[0][j] = Jn[j];
    out->J[1][j] = Jt[j];
    out->J[2][j] = SP_R(0.0);
    out->J[3][j] = SP_R(0.0);
    out->J[4][j] = SP_R(0.0);
  }
  out->J[2][3] = SP_R(1.0);
  out->J[2][4] = -px;
  out->J[3][2] = SP_R(1.0);
  out->J[3][4] = py;
  out->J[4][4] = SP_R(1.0);
  out->c[0] = -(Lqx * cb - Lqy * sb) + SP_R(2.0) * bd * dvu + bd2 * df;
  out->c[1] = -(Lqx * sb + Lqy * cb + SP_R(2.0) * bd * dvf - bd2 * du);
  out->c[2] = -bd2 * py;
  out->c[3] = -bd2 * px;
  out->c[4] = SP_R(0.0);
  out->gap_m = -df - m->base.half_ex_m;
  out->gap_dot_mps = -dvf + bd * du;
  out->h_m = du;
  out->h_dot_mps = dvu + bd * df;
  out->wheel_slip_mps = x->v - q->r1_m * x->psid;
  out->floor_slip_mps = x->vbx + bd * py;
  out->support_height_m = x->yb + py;
}

/* Generalised force per unit multiplier of each row (10.3-10.4): the row's
 * J^T with the sliding friction of its contact and the slipping wheels'
 * share of the hand's vertical force; zero for inactive rows. */
static void force_column(const fm_sys *y, const sparky_full_result *out, int k, sparky_real B[ND]) {
  FULL_UNROLL
  for (int j = 0; j < ND; ++j)
    B[j] = out->J[k][j];
  /* k 0: + sig_L J_t, k 2: + sig_3 J_3 (tangential of its contact) */
  const sparky_real sig = k == 0 ? y->sig_L : (k == 2 ? y->sig_3 : SP_R(0.0));
  FULL_UNROLL
  for (int j = 0; j < ND; ++j)
    B[j] += sig * out->J[k + (k == 0 || k == 2)][j];
  /* F_Ly per unit multiplier: f_y + sig_L u_y for lambda_n, u_y for lambda_t */
  const sparky_real Fly = k == 0 ? -y->sb + y->sig_L * y->cb : (k == 1 ? y->cb : SP_R(0.0));
  B[0] += y->sig_w * Fly;
  FULL_UNROLL
  for (int j = 0; j < ND; ++j)
    B[j] *= y->active[k];
}

/* The forces on q that no multiplier carries (10.2), times y->live. */
static void free_forces(const sparky_full_model *m, const fm_x *x, const fm_sys *y,
                        sparky_real f[ND]) {
  const sparky_real p2 = x->phid * x->phid, m2r2 = m->m2r2_kgm;
  f[0] = m2r2 * y->sphi * p2 + y->roll * x->T * m->base.inv_r1_pm +
         y->sig_w * (m->Kg_N - m2r2 * y->cphi * p2);
  f[1] = -x->T + m2r2 * m->base.p.g_mps2 * y->sphi;
  f[2] = SP_R(0.0);
  f[3] = -m->base.FG_N;
  f[4] = SP_R(0.0);
  FULL_UNROLL
  for (int j = 0; j < ND; ++j)
    f[j] *= y->live;
}

/* A = J W B over the active rows (identity elsewhere) and, in A's last
 * column, the right-hand side; the rows' scales J_k diag(M)^-1 J_k^T. */
FULL_STAGE void build_system(const fm_sys *y, const sparky_real f[ND], const sparky_real qd[ND],
                             sparky_real restitution, sparky_full_result *out,
                             sparky_real scale[NR]) {
  sparky_real Wf[ND], B[ND], WB[ND];
  apply_W(y, f, Wf);
  FULL_UNROLL
  for (int j = 0; j < NR; ++j) {
    force_column(y, out, j, B);
    apply_W(y, B, WB);
    for (int i = 0; i < NR; ++i) {
      const sparky_real id = as_real((uint32_t)(i == j));
      out->A[i][j] = sp_sel((uint32_t)(y->active[i] > SP_R(0.0)), dot(out->J[i], WB), id);
    }
  }
  const sparky_real Md[ND] = {y->Wa, y->Wd, y->inv_M, y->inv_M, y->inv_Ib};
  FULL_UNROLL
  for (int i = 0; i < NR; ++i) {
    /* normal rows (hand, floor, the floor's rotation) bounce with e */
    const sparky_real normal = as_real((uint32_t)(i == 0 || i == 2 || i == 4));
    const sparky_real jqd = dot(out->J[i], qd);
    const sparky_real rhs = y->live * (-out->c[i] - dot(out->J[i], Wf)) -
                            (SP_R(1.0) - y->live) * (SP_R(1.0) + restitution * normal) * jqd;
    out->A[i][NR] = rhs * y->active[i];
    sparky_real sc = SP_R(0.0);
    FULL_UNROLL
    for (int j = 0; j < ND; ++j)
      sc += out->J[i][j] * out->J[i][j] * sp_abs(Md[j]);
    scale[i] = sp_sel((uint32_t)(y->active[i] > SP_R(0.0)), sc, SP_R(1.0));
  }
}

/* The frictionless system's matrix J W J^T over the active rows (identity
 * elsewhere) into out->A0: the reference of the well-posedness ratio. */
FULL_STAGE void build_reference(const fm_sys *y, sparky_full_result *out) {
  sparky_real B[ND], WB[ND];
  FULL_UNROLL
  for (int j = 0; j < NR; ++j) {
    for (int i = 0; i < ND; ++i)
      B[i] = out->J[j][i] * y->active[j];
    apply_W(y, B, WB);
    for (int i = 0; i < NR; ++i) {
      const sparky_real id = as_real((uint32_t)(i == j));
      out->A0[i][j] = sp_sel((uint32_t)(y->active[i] > SP_R(0.0)), dot(out->J[i], WB), id);
    }
  }
  FULL_UNROLL
  for (int i = 0; i < NR; ++i)
    out->A0[i][NR] = SP_R(0.0);
}

/* A pivot below this share of its row's scale makes the fixed order's
 * rounding exceed the build's accuracy (the error grows as eps / share):
 * 1e-9 in double, 1e-3 in float. */
#if SPARKY_REAL_IS_FLOAT
#define FULL_PIVOT_MIN SP_R(1e-3)
#else
#define FULL_PIVOT_MIN SP_R(1e-9)
#endif

/* Gaussian elimination in row order, no pivoting (10.4): the pivots into
 * piv, the solution into lam.  Returns 1 when a pivot is below
 * FULL_PIVOT_MIN of its row's scale (or not finite): the order without
 * pivoting cannot solve it accurately; the scale is used instead (finite
 * numbers, flagged by the caller). */
FULL_STAGE uint32_t eliminate(sparky_real A[NR][NR + 1], const sparky_real scale[NR],
                              sparky_real lam[NR], sparky_real piv[NR]) {
  sparky_real inv[NR];
  uint32_t singular = 0u;
  FULL_UNROLL
  for (int k = 0; k < NR; ++k)
    lam[k] = SP_R(0.0);
  FULL_UNROLL
  for (int k = 0; k < NR; ++k) {
    const sparky_real sc = fm_max(scale[k], SP_R(1e-30));
    const uint32_t ok = (uint32_t)(sp_abs(A[k][k]) >= FULL_PIVOT_MIN * sc);
    singular |= ok ^ 1u;
    piv[k] = sp_sel(ok, A[k][k], sc);
    inv[k] = SP_R(1.0) / piv[k];
    FULL_UNROLL
    for (int i = k + 1; i < NR; ++i) {
      const sparky_real fct = A[i][k] * inv[k];
      FULL_UNROLL
      for (int j = k; j <= NR; ++j)
        A[i][j] -= fct * A[k][j];
    }
  }
  FULL_UNROLL
  for (int k = NR - 1; k >= 0; --k) {
    sparky_real r = A[k][NR];
    FULL_UNROLL
    for (int j = k + 1; j < NR; ++j)
      r -= A[k][j] * lam[j];
    lam[k] = r * inv[k];
  }
  return singular;
}

/* Solve the mode's system for the multipliers and measure its
 * well-posedness: det(J W B) / det(J W J^T), the factor by which sliding
 * friction scales the contacts' effective inverse mass (the snapshot's
 * D / (S Mt) in the source's mode).  *ratio is -1 when not finite; returns
 * 1 when either elimination met a numerically zero pivot. */
FULL_STAGE uint32_t solve_contacts(const fm_sys *y, sparky_full_result *out,
                                   const sparky_real scale[NR], sparky_real lam[NR],
                                   sparky_real *ratio) {
  sparky_real piv[NR], piv0[NR], lam0[NR];
  uint32_t singular = eliminate(out->A, scale, lam, piv);
  build_reference(y, out);
  singular |= eliminate(out->A0, scale, lam0, piv0);
  sparky_real r = SP_R(1.0);
  FULL_UNROLL
  for (int k = 0; k < NR; ++k)
    r *= piv[k] / piv0[k];
  *ratio = sp_sel(sp_finite(r), r, SP_R(-1.0));
  return singular;
}

/* q'' (or the velocity change) from the multipliers: W (f + B lambda). */
FULL_STAGE void accelerations(const fm_sys *y, const sparky_real f[ND], const sparky_real lam[NR],
                              const sparky_full_result *out, sparky_real qdd[ND]) {
  sparky_real Q[ND], B[ND];
  FULL_UNROLL
  for (int j = 0; j < ND; ++j)
    Q[j] = f[j];
  FULL_UNROLL
  for (int k = 0; k < NR; ++k) {
    force_column(y, out, k, B);
    FULL_UNROLL
    for (int j = 0; j < ND; ++j)
      Q[j] += B[j] * lam[k];
  }
  apply_W(y, Q, qdd);
}

/* Forces, wheel acceleration and the relative accelerations from q''. */
FULL_STAGE void forces(const sparky_full_model *m, const fm_x *x, const fm_sys *y,
                       const sparky_real lam[NR], const sparky_real qdd[ND],
                       sparky_full_result *out) {
  const sparky_params *q = &m->base.p;
  out->x_dd_mps2 = qdd[0];
  out->phi_dd_radps2 = qdd[1];
  out->xb_dd_mps2 = qdd[2];
  out->yb_dd_mps2 = qdd[3];
  out->beta_dd_radps2 = qdd[4];
  out->lambda_n_N = lam[0];
  out->lambda_t_N = lam[1] + y->sig_L * lam[0];
  out->F_Oy_N = lam[2];
  out->F_Ox_N = lam[3] + y->sig_3 * lam[2];
  out->tau_O_Nm = lam[4];
  out->F_Lx_N = out->lambda_n_N * y->cb + out->lambda_t_N * y->sb;
  out->F_Ly_N = -out->lambda_n_N * y->sb + out->lambda_t_N * y->cb;
  const sparky_real p2 = x->phid * x->phid;
  out->F_Wy_N =
      y->live * m->Kg_N + out->F_Ly_N - m->m2r2_kgm * (y->sphi * qdd[1] + y->live * y->cphi * p2);
  out->F_Wx_N = y->roll * (y->live * x->T * m->base.inv_r1_pm - m->wheel_mass_kg * qdd[0]) +
                y->sig_w * out->F_Wy_N;
  const sparky_real two_Jw = SP_R(2.0) * fm_max(m->b.J_w_kgm2, (sparky_real)SPARKY_VALUE_MIN);
  out->psi_dd_radps2 = sp_sel((uint32_t)(x->wheel == 0), qdd[0] * m->base.inv_r1_pm,
                              (y->live * x->T - q->r1_m * out->F_Wx_N) / two_Jw);
  out->N_x_N = m->base.two_m1_kg * qdd[0] - out->F_Wx_N;
  out->N_y_N = out->F_Wy_N - y->live * m->base.Fg1_N;
  out->x_p_m =
      sp_sel((uint32_t)(x->support == 0), sp_ratio_or_zero(-lam[4], lam[2], SP_R(1e-30)), y->c_a);
  out->gap_dd_mps2 = dot(out->J[0], qdd) + y->live * out->c[0];
  out->h_dd_mps2 = -(dot(out->J[1], qdd) + y->live * out->c[1]);
  out->wheel_slip_dd_mps2 = qdd[0] - q->r1_m * out->psi_dd_radps2;
  out->floor_slip_dd_mps2 = dot(out->J[3], qdd) + y->live * out->c[3];
}

/* ---- margins and flags ----------------------------------------------------- */

static uint32_t below(sparky_real margin, sparky_real tol, uint32_t applies, uint32_t bit) {
  return sp_bit_if((uint32_t)(margin < -tol) & applies, bit);
}

FULL_STAGE void margins(const sparky_full_model *m, const fm_x *x, const fm_sys *y,
                        sparky_real worst, sparky_full_result *out) {
  const sparky_params *q = &m->base.p;
  sparky_full_margins *g = &out->margins;
  const uint32_t motion = (uint32_t)(y->live > SP_R(0.0));
  const uint32_t roll = (uint32_t)(x->wheel == 0), on = (uint32_t)(x->hand != 2);
  const uint32_t stick = (uint32_t)(x->hand == 0), flat = (uint32_t)(x->support == 0);
  const uint32_t fstick = (uint32_t)(x->floor == 0);
  const uint32_t a[13] = {1u,
                          roll,
                          (roll ^ 1u) & motion,
                          on,
                          stick,
                          (on & (stick ^ 1u)) & motion,
                          (on ^ 1u) & motion,
                          1u,
                          flat,
                          flat,
                          (flat ^ 1u) & motion,
                          fstick,
                          (fstick ^ 1u) & motion};
  const sparky_real v[13] = {out->F_Wy_N,
                             q->mu_w * out->F_Wy_N - sp_abs(out->F_Wx_N),
                             y->s_w * out->wheel_slip_mps,
                             out->lambda_n_N,
                             q->mu_L * out->lambda_n_N - sp_abs(out->lambda_t_N),
                             y->s_L * out->h_dot_mps,
                             out->gap_m,
                             out->F_Oy_N,
                             m->base.half_ex_m * out->F_Oy_N + out->tau_O_Nm,
                             m->base.half_ex_m * out->F_Oy_N - out->tau_O_Nm,
                             (sparky_real)x->support * x->beta,
                             q->mu3 * out->F_Oy_N - sp_abs(out->F_Ox_N),
                             y->s_3 * out->floor_slip_mps};
  static const uint32_t bits[13] = {
      SPARKY_FULL_FLAG_WHEEL_LIFT, SPARKY_FLAG_SLIP,        SPARKY_FULL_FLAG_SLIDE_DIR,
      SPARKY_FLAG_CONTACT,         SPARKY_FLAG_CONTACT_DIR, SPARKY_FULL_FLAG_SLIDE_DIR,
      SPARKY_FULL_FLAG_GAP,        SPARKY_FLAG_FLOOR,       SPARKY_FLAG_TIP_FRONT,
      SPARKY_FLAG_TIP_BACK,        SPARKY_FULL_FLAG_TILT,   SPARKY_FLAG_STICK,
      SPARKY_FULL_FLAG_SLIDE_DIR};
  /* tolerance per margin kind: force, moment, motion */
  const sparky_real tf = SP_TOL * m->scale_N, tm = tf * (q->e_x_m + q->e_y_m), tv = SP_TOL;
  static const uint8_t kind[13] = {0, 0, 2, 0, 0, 2, 2, 0, 1, 1, 2, 0, 2};
  sparky_real *dst = &g->wheel_load_N;
  uint32_t applies = 0u, flags = 0u;
  FULL_UNROLL
  for (int k = 0; k < 13; ++k) {
    const sparky_real tol = kind[k] == 0 ? tf : (kind[k] == 1 ? tm : tv);
    dst[k] = sp_sel(a[k], v[k], SP_R(0.0));
    applies |= sp_bit_if(a[k], 1u << k);
    flags |= below(v[k], tol, a[k], bits[k]);
  }
  g->wellposed = worst - (sparky_real)SPARKY_WELLPOSED_MIN;
  flags |= sp_bit_if((uint32_t)(worst < (sparky_real)SPARKY_WELLPOSED_MIN), SPARKY_FLAG_ILL_POSED);
  out->applies = applies;
  out->flags = x->flags | y->flags | flags;
}

/* Every output up to the margins as one array of reals (all fields are
 * sparky_real, without padding). */
#define FULL_NOUT (offsetof(sparky_full_result, applies) / sizeof(sparky_real))

/* NUMERIC: the sum of the outputs overflowed; then every output is 0 and
 * only the invalid flags are kept. */
FULL_STAGE void overflow_check(sparky_full_result *out) {
  sparky_real *r = (sparky_real *)(void *)out;
  sparky_real sum = SP_R(0.0);
  FULL_UNROLL
  for (size_t k = 0; k < FULL_NOUT; ++k)
    sum += sp_abs(r[k]);
  const uint32_t bad = sp_bounded(sum, FULL_OVERFLOW) ^ 1u;
  FULL_UNROLL
  for (size_t k = 0; k < FULL_NOUT; ++k)
    r[k] = sp_sel(bad, SP_R(0.0), r[k]);
  out->flags = sp_usel(bad, (out->flags & SPARKY_FLAGS_INVALID) | SPARKY_FLAG_NUMERIC, out->flags);
}

/* The shared solve: live 1 evaluates the mode, 0 the impact into it. */
static void solve(const sparky_full_model *m, const fm_x *x, sparky_real live,
                  sparky_full_result *out) {
  fm_sys y;
  y.flags = 0u;
  y.live = live;
  mode_numbers(m, x, &y);
  contact_rows(m, x, &y, out);
  mass_inverse(m, &y);
  /* a slipping wheel needs inertia */
  y.flags |= sp_bit_if((uint32_t)(x->wheel != 0) &
                           (uint32_t)(m->b.J_w_kgm2 < (sparky_real)SPARKY_VALUE_MIN),
                       SPARKY_FLAG_ILL_POSED);
  sparky_real f[ND], qd[ND] = {x->v, x->phid, x->vbx, x->vby, x->bd}, scale[NR], lam[NR], qdd[ND];
  free_forces(m, x, &y, f);
  build_system(&y, f, qd, m->b.restitution, out, scale);
  sparky_real worst;
  y.flags |= sp_bit_if(solve_contacts(&y, out, scale, lam, &worst), SPARKY_FLAG_ILL_POSED);
  accelerations(&y, f, lam, out, qdd);
  forces(m, x, &y, lam, qdd, out);
  margins(m, x, &y, worst, out);
  overflow_check(out);
}

uint32_t sparky_full_evaluate(const sparky_full_model *m, const sparky_full_state *s,
                              const sparky_full_mode *mode, const sparky_full_input *in,
                              sparky_full_result *out) {
  fm_x x;
  sanitize(m, s, mode, in, &x);
  solve(m, &x, SP_R(1.0), out);
  return out->flags;
}

uint32_t sparky_full_impulse(const sparky_full_model *m, const sparky_full_state *s,
                             const sparky_full_mode *mode, const sparky_full_input *in,
                             sparky_full_state *after, sparky_full_result *out) {
  fm_x x;
  sanitize(m, s, mode, in, &x);
  solve(m, &x, SP_R(0.0), out);
  after->x_m = x.x;
  after->phi_rad = x.phi;
  after->xb_m = x.xb;
  after->yb_m = x.yb;
  after->beta_rad = x.beta;
  after->psi_rad =
      sp_sel((uint32_t)((out->flags & SPARKY_FLAG_INPUT) == 0u), s->psi_rad, SP_R(0.0));
  after->v_mps = x.v + out->x_dd_mps2;
  after->phi_dot_radps = x.phid + out->phi_dd_radps2;
  after->vbx_mps = x.vbx + out->xb_dd_mps2;
  after->vby_mps = x.vby + out->yb_dd_mps2;
  after->beta_dot_radps = x.bd + out->beta_dd_radps2;
  after->psi_dot_radps = sp_sel((uint32_t)(x.wheel == 0), after->v_mps * m->base.inv_r1_pm,
                                x.psid + out->psi_dd_radps2);
  return out->flags;
}

sparky_real sparky_full_energy(const sparky_full_model *m, const sparky_full_state *s) {
  const sparky_params *q = &m->base.p;
  sparky_real sphi, cphi;
  sparky_sincos(s->phi_rad, &sphi, &cphi);
  const sparky_real v = s->v_mps, w = s->phi_dot_radps;
  const sparky_real wheels =
      SP_R(0.5) * m->base.two_m1_kg * v * v + m->b.J_w_kgm2 * s->psi_dot_radps * s->psi_dot_radps;
  const sparky_real torso =
      SP_R(0.5) * q->m2_kg *
          (v * v + SP_R(2.0) * q->r2_m * cphi * v * w + q->r2_m * q->r2_m * w * w) +
      SP_R(0.5) * m->b.I2_kgm2 * w * w;
  const sparky_real box =
      SP_R(0.5) * q->M_kg * (s->vbx_mps * s->vbx_mps + s->vby_mps * s->vby_mps) +
      SP_R(0.5) * m->Ib_kgm2 * s->beta_dot_radps * s->beta_dot_radps;
  const sparky_real pot =
      m->base.Fg1_N * q->r1_m + m->base.Fg2_N * (q->r1_m + q->r2_m * cphi) + m->base.FG_N * s->yb_m;
  return wheels + torso + box + pot;
}
