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

/* Each constraint's bound on T: t[i] = -c0/c1, and bit i of below (above)
 * set when it bounds T from below (above); a constraint with c1 = 0 bounds
 * nothing but may fail outright (bit i of never).  lo, hi: the tightest. */
typedef struct bounds {
  sparky_real t[SPARKY_CONSTRAINT_COUNT];
  uint32_t below, above, never;
  sparky_real lo, hi;
} bounds;

/* The running interval and the bound sets while constraints are folded in:
 * kept in registers over a pair. */
typedef struct running {
  uint32_t below, above, never;
  sparky_real lo, hi;
} running;

/* Folds constraint i into r and stores its bound in t[i]. */
static inline void fold_one(running *r, sparky_real *t, const sparky_affine *c, unsigned i) {
  sparky_real c0 = c[i].c0, c1 = c[i].c1;
  /* Sign tests on the bits: gcc joined two float compares into a branch. */
  uint32_t pos = sp_pos(c1), neg = sp_neg(c1);
  sparky_real ti = -c0 / sp_sel(pos | neg, c1, SP_R(1.0));
  t[i] = ti;
  r->below |= pos << i;
  r->above |= neg << i;
  r->never |= ((pos | neg) ^ 1u) & sp_neg(c0);
  r->lo = sp_max(r->lo, sp_sel(pos, ti, -SP_BIG));
  r->hi = sp_min(r->hi, sp_sel(neg, ti, SP_BIG));
}

/* Folds constraints i and i + 1 into b.  A function for two, not inlined
 * twelve times: twelve copies inline spill past the stack budget and double
 * the code; a pair halves the calls and the round trips of the running
 * values through memory. */
__attribute__((noinline)) static void fold_pair(bounds *b, const sparky_affine *c, unsigned i) {
  running r = {b->below, b->above, b->never, b->lo, b->hi};
  fold_one(&r, b->t, c, i);
  fold_one(&r, b->t, c, i + 1u);
  b->below = r.below;
  b->above = r.above;
  b->never = r.never;
  b->lo = r.lo;
  b->hi = r.hi;
}

/* Constraint index bits (bit i for constraint[i]) to their flag bits: the
 * twelve constraints map onto eight flags (sp_constraint_bit), pairs of
 * sides sharing one. */
static uint32_t flags_of_constraints(uint32_t m) {
  return (m & 0x3u) | (((m >> 2) | (m >> 3)) & 1u) << 2 | ((m >> 4) & 0x3u) << 3 |
         (((m >> 6) | (m >> 7)) & 1u) << 5 | (((m >> 8) | (m >> 9)) & 1u) << 6 |
         (((m >> 10) | (m >> 11)) & 1u) << 7;
}

/* 1 if x is below +0 (sign bit set). */
static uint32_t sign_set(sparky_real x) { return (uint32_t)(sp_to_bits(x) >> SP_SIGN_SHIFT); }

/* Index bits of the constraints whose bound is (within rounding) t:
 * |t_i - t| <= tol, read off the sign of tol - |t_i - t| (a move and two
 * integer instructions where a compare costs five; an exact difference is +0,
 * and a nonzero one never rounds to zero).  A NaN there needs a non-finite
 * coefficient or bound, and then the interval is empty and these bits are
 * dropped. */
static uint32_t near_bits(const bounds *b, sparky_real t) {
  sparky_real tol = SP_R(1024.0) * SP_EPS * (sp_abs(t) + SP_R(1.0));
  uint32_t m = 0u;
  /* m collects the constraints NOT near t; inverted once at the end */
/* clang-format off */
#define SP_NEAR(i) m |= sign_set(tol - sp_abs(b->t[i] - t)) << (i);
  SP_NEAR(0) SP_NEAR(1) SP_NEAR(2) SP_NEAR(3) SP_NEAR(4) SP_NEAR(5)
  SP_NEAR(6) SP_NEAR(7) SP_NEAR(8) SP_NEAR(9) SP_NEAR(10) SP_NEAR(11)
#undef SP_NEAR
      /* clang-format on */
      return ~m &
      ((1u << SPARKY_CONSTRAINT_COUNT) - 1u);
}

/* 0 if every coefficient is finite, NaN otherwise (x * 0 is NaN exactly for
 * NaN and infinite x): two instructions a coefficient. */
static sparky_real constraints_poison(const sparky_affine *c) {
  sparky_real z = SP_R(0.0);
/* clang-format off */
#define SP_POISON(i) z += c[i].c0 * SP_R(0.0) + c[i].c1 * SP_R(0.0);
  SP_POISON(0) SP_POISON(1) SP_POISON(2) SP_POISON(3) SP_POISON(4) SP_POISON(5)
  SP_POISON(6) SP_POISON(7) SP_POISON(8) SP_POISON(9) SP_POISON(10) SP_POISON(11)
#undef SP_POISON
      /* clang-format on */
      return z;
}

/* Kept out of line: its bound table would otherwise sit in the caller's
 * frame, over the microcontroller's 256-byte stack budget per function. */
__attribute__((noinline)) static uint32_t range_of(const sparky_linear *lin,
                                                   sparky_torque_interval *r) {
  const sparky_affine *c = lin->constraint;
  bounds b;
  b.below = 0u;
  b.above = 0u;
  b.never = 0u;
  b.lo = -SP_BIG;
  b.hi = SP_BIG;
  fold_pair(&b, c, 0);
  fold_pair(&b, c, 2);
  fold_pair(&b, c, 4);
  fold_pair(&b, c, 6);
  fold_pair(&b, c, 8);
  fold_pair(&b, c, 10);
  sparky_real lo = b.lo, hi = b.hi;
  /* A non-finite coefficient (overflow) poisons the bounds: treat as empty. */
  uint32_t overflow = sp_finite(constraints_poison(c)) ^ 1u;
  uint32_t empty =
      sp_gt(lo, hi) | b.never | overflow | (uint32_t)((lin->flags & SPARKY_FLAGS_INVALID) != 0u);
  uint32_t keep = 0u - (empty ^ 1u);
  r->lo_bits = flags_of_constraints(near_bits(&b, lo) & b.below) & keep;
  r->hi_bits = flags_of_constraints(near_bits(&b, hi) & b.above) & keep;
  r->lo_Nm = sp_sel(empty, SP_R(0.0), lo);
  r->hi_Nm = sp_sel(empty, SP_R(0.0), hi);
  r->flags = lin->flags | sp_bit_if(empty, SPARKY_FLAG_INFEASIBLE) |
             sp_bit_if(overflow, SPARKY_FLAG_NUMERIC);
  return r->flags;
}

uint32_t sparky_linear_torque_range(const sparky_linear *lin, sparky_torque_interval *range) {
  return range_of(lin, range);
}

uint32_t sparky_torque_range(const sparky_params *p, const sparky_input *in, sparky_direction dir,
                             sparky_mode mode, sparky_torque_interval *range) {
  sparky_linear lin;
  sp_linearize_raw(p, in, dir, mode, &lin);
  return range_of(&lin, range);
}

uint32_t sparky_linear_envelope(const sparky_linear *lin, sparky_envelope_result *env) {
  uint32_t flags = range_of(lin, &env->range);
  uint32_t feasible = (uint32_t)((flags & SPARKY_FLAG_INFEASIBLE) == 0u);
  sparky_real lo = env->range.lo_Nm;
  sparky_real hi = env->range.hi_Nm;
  /* Maximise s * a = s (a0 + a1 T): the upper end if s a1 > 0, the lower if
   * s a1 < 0; with no gain (at rest) hold the torque nearest zero. */
  sparky_real gain = lin->s * lin->a.c1;
  sparky_real hold = sp_min(sp_max(SP_R(0.0), lo), hi);
  sparky_real T = sp_sel(sp_gt(gain, SP_R(0.0)), hi, sp_sel(sp_lt(gain, SP_R(0.0)), lo, hold));
  sp_evaluate(lin, T, 0u, &env->state);
  env->torque_Nm = sp_sel(feasible, T, SP_R(0.0));
  env->a_mps2 = sp_sel(feasible, env->state.a_mps2, SP_R(0.0));
  env->limit_bits = sp_usel(feasible,
                            sp_usel((uint32_t)(T == hi), env->range.hi_bits, 0u) |
                                sp_usel((uint32_t)(T == lo), env->range.lo_bits, 0u),
                            0u);
  env->flags = flags;
  return flags;
}

uint32_t sparky_envelope(const sparky_params *p, const sparky_input *in, sparky_direction dir,
                         sparky_mode mode, sparky_envelope_result *env) {
  sparky_linear lin;
  sp_linearize_raw(p, in, dir, mode, &lin);
  return sparky_linear_envelope(&lin, env);
}

sparky_real sparky_corner_tip_lift(sparky_real mu3, sparky_real F_Oy_N, sparky_real F_Lx_N,
                                   sparky_direction dir) {
  /* Square box, Eq. 9 with h = e_x/2 = e_y/2 and F_Ox = -s mu3 F_Oy:
   * F_Ly = F_Oy + F_Ox - F_Lx = F_Oy (1 - s mu3) - F_Lx. */
  sparky_real s = (sparky_real)(int32_t)dir;
  s = sp_sel((uint32_t)(s >= SP_R(-1.0)) & (uint32_t)(s <= SP_R(1.0)), s, SP_R(0.0));
  return F_Oy_N * (SP_R(1.0) - s * mu3) - F_Lx_N;
}

uint32_t sparky_push_pull(const sparky_params *p, const sparky_input *in,
                          sparky_strategy_comparison *cmp) {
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
