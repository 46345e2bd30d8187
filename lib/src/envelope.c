/*
 * envelope.c - feasible torque interval, best acceleration, strategy
 * comparison.
 *
 * Each constraint is c0 + c1 T >= 0, so the feasible set is an interval:
 * a positive c1 bounds T from below at -c0/c1, a negative one from above,
 * and a zero one either always holds or never does.
 */
#include "solve.h"

#define SP_BIG ((sparky_real)(4.0 * SPARKY_VALUE_MAX))

typedef struct bound_acc {
  sparky_real lo, hi;
  uint32_t never; /* some torque-independent constraint fails */
} bound_acc;

static sparky_real bound_of(sparky_affine c) {
  uint32_t zero = (sp_pos(c.c1) | sp_neg(c.c1)) ^ 1u;
  return -c.c0 / sp_sel(zero, SP_R(1.0), c.c1);
}

static void add_bound(bound_acc *b, sparky_affine c) {
  sparky_real t = bound_of(c);
  uint32_t pos = sp_pos(c.c1);
  uint32_t neg = sp_neg(c.c1);
  b->lo = sp_max(b->lo, sp_sel(pos, t, -SP_BIG));
  b->hi = sp_min(b->hi, sp_sel(neg, t, SP_BIG));
  b->never |= ((pos | neg) ^ 1u) & sp_neg(c.c0);
}

/* Bit of constraint i if it is the one bounding the interval at t. */
static uint32_t binds(sparky_affine c, uint32_t bit, sparky_real t, uint32_t side_pos) {
  uint32_t on_side = sp_usel(side_pos, sp_pos(c.c1), sp_neg(c.c1));
  sparky_real b = bound_of(c);
  sparky_real tol = SP_R(1024.0) * SP_EPS * (sp_abs(t) + SP_R(1.0));
  return sp_bit_if(on_side & (uint32_t)(sp_abs(b - t) <= tol), bit);
}

/* 0 if every coefficient is finite, NaN otherwise (x * 0 is NaN exactly for
 * NaN and infinite x): two instructions a coefficient. */
static sparky_real constraints_poison(const sparky_affine *c) {
  sparky_real z = SP_R(0.0);
#define SP_POISON(i) z += c[i].c0 * SP_R(0.0) + c[i].c1 * SP_R(0.0);
  SP_POISON(0) SP_POISON(1) SP_POISON(2) SP_POISON(3) SP_POISON(4) SP_POISON(5)
  SP_POISON(6) SP_POISON(7) SP_POISON(8) SP_POISON(9) SP_POISON(10) SP_POISON(11)
#undef SP_POISON
  return z;
}

#define SP_ADD(i) add_bound(&acc, c[i])
#define SP_BINDS(i, t, side) binds(c[i], sp_constraint_bit[i], (t), (side))
#define SP_BINDS_ALL(t, side)                                                                   \
  (SP_BINDS(0, t, side) | SP_BINDS(1, t, side) | SP_BINDS(2, t, side) | SP_BINDS(3, t, side) |   \
   SP_BINDS(4, t, side) | SP_BINDS(5, t, side) | SP_BINDS(6, t, side) | SP_BINDS(7, t, side) |   \
   SP_BINDS(8, t, side) | SP_BINDS(9, t, side) | SP_BINDS(10, t, side) | SP_BINDS(11, t, side))

static uint32_t range_of(const sparky_linear *lin, sparky_torque_interval *r) {
  const sparky_affine *c = lin->constraint;
  bound_acc acc;
  acc.lo = -SP_BIG;
  acc.hi = SP_BIG;
  acc.never = 0u;
  SP_ADD(0);
  SP_ADD(1);
  SP_ADD(2);
  SP_ADD(3);
  SP_ADD(4);
  SP_ADD(5);
  SP_ADD(6);
  SP_ADD(7);
  SP_ADD(8);
  SP_ADD(9);
  SP_ADD(10);
  SP_ADD(11);
  /* A non-finite coefficient (overflow) poisons the bounds: treat as empty. */
  uint32_t overflow = sp_finite(constraints_poison(c)) ^ 1u;
  uint32_t empty = sp_gt(acc.lo, acc.hi) | acc.never | overflow |
                   (uint32_t)((lin->flags & SPARKY_FLAGS_INVALID) != 0u);
  r->lo_bits = sp_usel(empty, 0u, SP_BINDS_ALL(acc.lo, 1u));
  r->hi_bits = sp_usel(empty, 0u, SP_BINDS_ALL(acc.hi, 0u));
  r->lo_Nm = sp_sel(empty, SP_R(0.0), acc.lo);
  r->hi_Nm = sp_sel(empty, SP_R(0.0), acc.hi);
  r->flags = lin->flags | sp_bit_if(empty, SPARKY_FLAG_INFEASIBLE) |
             sp_bit_if(overflow, SPARKY_FLAG_NUMERIC);
  return r->flags;
}

uint32_t sparky_torque_range(const sparky_params *p, const sparky_input *in, sparky_direction dir,
                             sparky_mode mode, sparky_torque_interval *range) {
  sparky_linear lin;
  sp_linearize_raw(p, in, dir, mode, &lin);
  return range_of(&lin, range);
}

uint32_t sparky_envelope(const sparky_params *p, const sparky_input *in, sparky_direction dir,
                         sparky_mode mode, sparky_envelope_result *env) {
  sparky_linear lin;
  sp_linearize_raw(p, in, dir, mode, &lin);
  uint32_t flags = range_of(&lin, &env->range);
  uint32_t feasible = (uint32_t)((flags & SPARKY_FLAG_INFEASIBLE) == 0u);
  sparky_real lo = env->range.lo_Nm;
  sparky_real hi = env->range.hi_Nm;
  /* Maximise s * a = s (a0 + a1 T): the upper end if s a1 > 0, the lower if
   * s a1 < 0; with no gain (at rest) hold the torque nearest zero. */
  sparky_real gain = lin.s * lin.a.c1;
  sparky_real hold = sp_min(sp_max(SP_R(0.0), lo), hi);
  sparky_real T = sp_sel(sp_gt(gain, SP_R(0.0)), hi, sp_sel(sp_lt(gain, SP_R(0.0)), lo, hold));
  sp_evaluate(&lin, T, 0u, &env->state);
  env->torque_Nm = sp_sel(feasible, T, SP_R(0.0));
  env->a_mps2 = sp_sel(feasible, env->state.a_mps2, SP_R(0.0));
  env->limit_bits = sp_usel(feasible,
                            sp_usel((uint32_t)(T == hi), env->range.hi_bits, 0u) |
                                sp_usel((uint32_t)(T == lo), env->range.lo_bits, 0u),
                            0u);
  env->flags = flags;
  return flags;
}

sparky_real sparky_corner_tip_lift(sparky_real mu3, sparky_real F_Oy_N, sparky_real F_Lx_N,
                                   sparky_direction dir) {
  /* Square box, Eq. 9 with h = e_x/2 = e_y/2 and F_Ox = -s mu3 F_Oy:
   * F_Ly = F_Oy + F_Ox - F_Lx = F_Oy (1 - s mu3) - F_Lx. */
  sparky_real s = (sparky_real)(int32_t)dir;
  s = sp_sel((uint32_t)(s >= SP_R(-1.0)) & (uint32_t)(s <= SP_R(1.0)), s, SP_R(0.0));
  return F_Oy_N * (SP_R(1.0) - s * mu3) - F_Lx_N;
}

uint32_t sparky_push_pull(const sparky_params *p, const sparky_input *in, sparky_strategy_comparison *cmp) {
  uint32_t f0 = sparky_envelope(p, in, SPARKY_DIR_FORWARD, SPARKY_MODE_PUSH, &cmp->env[0]);
  uint32_t f1 = sparky_envelope(p, in, SPARKY_DIR_FORWARD, SPARKY_MODE_LIFT_PUSH, &cmp->env[1]);
  uint32_t f2 = sparky_envelope(p, in, SPARKY_DIR_BACKWARD, SPARKY_MODE_LIFT_PULL, &cmp->env[2]);
  uint32_t ok0 = (uint32_t)((f0 & SPARKY_FLAG_INFEASIBLE) == 0u);
  uint32_t ok1 = (uint32_t)((f1 & SPARKY_FLAG_INFEASIBLE) == 0u);
  uint32_t ok2 = (uint32_t)((f2 & SPARKY_FLAG_INFEASIBLE) == 0u);
  sparky_real g0 = sp_sel(ok0, cmp->env[0].a_mps2, SP_R(0.0));
  sparky_real g1 = sp_sel(ok1, cmp->env[1].a_mps2, SP_R(0.0));
  sparky_real g2 = sp_sel(ok2, -cmp->env[2].a_mps2, SP_R(0.0));
  cmp->gain_mps2[0] = g0;
  cmp->gain_mps2[1] = g1;
  cmp->gain_mps2[2] = g2;
  cmp->feasible_mask = ok0 | (ok1 << 1) | (ok2 << 2);
  /* Arg-max over the feasible ones; ties go to the lower index.  The first
   * feasible strategy is taken whatever its gain (it may be any negative
   * number), later ones only when strictly better. */
  sparky_real best = g0;
  int32_t win = (int32_t)sp_usel(ok0, 0u, 0xffffffffu);
  uint32_t take1 = ok1 & ((ok0 ^ 1u) | sp_gt(g1, best));
  best = sp_sel(take1, g1, best);
  win = (int32_t)sp_usel(take1, 1u, (uint32_t)win);
  uint32_t take2 = ok2 & (((ok0 | ok1) ^ 1u) | sp_gt(g2, best));
  win = (int32_t)sp_usel(take2, 2u, (uint32_t)win);
  cmp->winner = win;
  return (f0 | f1 | f2) & SPARKY_FLAGS_INVALID;
}
