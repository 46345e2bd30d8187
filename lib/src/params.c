/*
 * params.c - parameter validation.
 *
 * sparky_params_check() is branch-free so the hot path can call it on every
 * evaluation; sparky_params_validate() turns its bit set into the first
 * error, for callers that report one message.
 */
#include "fixed.h"

#define VMAX ((sparky_real)SPARKY_VALUE_MAX)

static uint32_t err_bit(uint32_t c, sparky_error e) { return sp_bit_if(c, 1u << (uint32_t)e); }

/* The tests work on the IEEE bit patterns: each is one or two integer
 * operations, where a floating-point compare costs five on the Cortex-M4F
 * (VCMP, VMRS, IT and two moves).  Magnitudes (sign cleared) order like the
 * values they encode, with the infinities and the NaNs above every finite
 * one; positive numbers are the patterns 1 .. +inf. */
static sp_bits bits_of(sparky_real x) { return sp_to_bits(x); }
static sp_bits magnitude(sparky_real x) { return sp_to_bits(x) & ~SP_SIGN_MASK; }

/* Top bit set when magnitude a exceeds k (both below the sign bit): k - a
 * wraps then.  OR-ing these words over many parameters tests "any exceeds"
 * with one shift at the end. */
static sp_bits over(sparky_real x, sp_bits k) { return k - magnitude(x); }
static uint32_t top_bit(sp_bits w) { return (uint32_t)(w >> SP_SIGN_SHIFT); }

#define SP_MAX_FINITE (SP_EXP_MASK - 1u)
#define SP_VMAX_BITS sp_to_bits(VMAX)
#define SP_VMIN_BITS sp_to_bits((sparky_real)SPARKY_VALUE_MIN)

/* Not x > 0: +0, every negative pattern (-0 too) and NaN. */
static uint32_t not_positive(sparky_real x) { return (uint32_t)(bits_of(x) - 1u >= SP_EXP_MASK); }

/* 0 < x < SPARKY_VALUE_MIN: tiny but legal-looking values would overflow
 * reciprocals or sink into subnormals. */
static uint32_t tiny(sparky_real x) { return (uint32_t)(bits_of(x) - 1u < SP_VMIN_BITS - 1u); }

/* Not x >= 0: a negative number (not -0) or a NaN of either sign. */
static uint32_t not_nonnegative(sparky_real x) {
  sp_bits b = bits_of(x);
  return (uint32_t)(b > SP_EXP_MASK) & (uint32_t)(b != SP_SIGN_MASK);
}

/* clang-format off */
/* Applies X to every field of sparky_params. */
#define SP_EACH_PARAM(X)                                                                         \
  X(m1_kg) X(m2_kg) X(M_kg) X(r1_m) X(r2_m) X(l2_m) X(mu3) X(g_mps2) X(e_x_m) X(e_y_m) X(l_L_m) \
  X(mu_w) X(mu_L) X(T_max_Nm) X(eq6_inertia)
/* ... and to the ten that must be positive. */
#define SP_EACH_POSITIVE(X)                                                                      \
  X(m1_kg) X(m2_kg) X(M_kg) X(r1_m) X(r2_m) X(l2_m) X(g_mps2) X(e_x_m) X(e_y_m) X(T_max_Nm)
/* clang-format on */

uint32_t sparky_params_check(const sparky_params *p) {
  sp_bits nonfinite = 0u, beyond = 0u;
#define SP_OVER(f)                                                                                 \
  nonfinite |= over(p->f, SP_MAX_FINITE);                                                          \
  beyond |= over(p->f, SP_VMAX_BITS);
  SP_EACH_PARAM(SP_OVER)
#undef SP_OVER
  uint32_t small = 0u;
#define SP_TINY_OR(f) small |= tiny(p->f);
  SP_EACH_POSITIVE(SP_TINY_OR)
#undef SP_TINY_OR
  uint32_t masses = not_positive(p->m1_kg) | not_positive(p->m2_kg) | not_positive(p->M_kg);
  uint32_t lengths = not_positive(p->r1_m) | not_positive(p->r2_m) | not_positive(p->l2_m) |
                     not_positive(p->e_x_m) | not_positive(p->e_y_m);
  uint32_t friction = not_nonnegative(p->mu3) | not_nonnegative(p->mu_w) | not_nonnegative(p->mu_L);
  /* false for a NaN on either side, as it must be */
  uint32_t on_face = (uint32_t)(sp_abs(p->l_L_m) <= SP_R(0.5) * p->e_y_m);
  uint32_t option = (uint32_t)(magnitude(p->eq6_inertia) == sp_to_bits(SP_R(1.0)));
  return err_bit(top_bit(nonfinite), SPARKY_ERR_NOT_FINITE) |
         err_bit(top_bit(beyond) | small, SPARKY_ERR_RANGE) | err_bit(masses, SPARKY_ERR_MASS) |
         err_bit(lengths, SPARKY_ERR_LENGTH) |
         err_bit(not_positive(p->g_mps2), SPARKY_ERR_GRAVITY) |
         err_bit(friction, SPARKY_ERR_FRICTION) |
         err_bit(not_positive(p->T_max_Nm), SPARKY_ERR_LIMIT) |
         err_bit(on_face ^ 1u, SPARKY_ERR_GEOMETRY) | err_bit(option ^ 1u, SPARKY_ERR_OPTION);
}

sparky_error sparky_params_first_error(uint32_t bits) {
  static const sparky_error order[] = {
      SPARKY_ERR_NOT_FINITE, SPARKY_ERR_RANGE,    SPARKY_ERR_MASS,
      SPARKY_ERR_LENGTH,     SPARKY_ERR_GRAVITY,  SPARKY_ERR_FRICTION,
      SPARKY_ERR_LIMIT,      SPARKY_ERR_GEOMETRY, SPARKY_ERR_OPTION};
  for (unsigned i = 0; i < sizeof order / sizeof order[0]; ++i) {
    if (bits & (1u << (uint32_t)order[i])) {
      return order[i];
    }
  }
  return SPARKY_OK;
}

sparky_error sparky_params_validate(const sparky_params *p) {
  if (p == NULL) {
    return SPARKY_ERR_NULL;
  }
  return sparky_params_first_error(sparky_params_check(p));
}

/* The hot path only needs "valid or not".  On IEEE bits, positive finite
 * numbers order like unsigned integers, and negative ones, NaN and infinity
 * fall outside any range of positive patterns, so each range test is one
 * unsigned compare.  Must agree with sparky_params_check() == 0 (tested). */
static uint32_t bits_in(sparky_real x, sparky_real lo, sparky_real hi) {
  sp_bits b = sp_to_bits(x) - sp_to_bits(lo);
  return (uint32_t)(b <= sp_to_bits(hi) - sp_to_bits(lo));
}

static uint32_t positive_ok(sparky_real x) {
  return bits_in(x, (sparky_real)SPARKY_VALUE_MIN, VMAX);
}

static uint32_t friction_ok(sparky_real x) {
  sp_bits b = sp_to_bits(x);
  return (uint32_t)(b <= sp_to_bits(VMAX)) | (uint32_t)(b == SP_SIGN_MASK);
}

uint32_t sp_params_ok(const sparky_params *p) {
  uint32_t pos = positive_ok(p->m1_kg) & positive_ok(p->m2_kg) & positive_ok(p->M_kg) &
                 positive_ok(p->r1_m) & positive_ok(p->r2_m) & positive_ok(p->l2_m) &
                 positive_ok(p->g_mps2) & positive_ok(p->e_x_m) & positive_ok(p->e_y_m) &
                 positive_ok(p->T_max_Nm);
  uint32_t fri = friction_ok(p->mu3) & friction_ok(p->mu_w) & friction_ok(p->mu_L);
  uint32_t on_face = (uint32_t)(sp_abs(p->l_L_m) <= SP_R(0.5) * p->e_y_m);
  sp_bits k = sp_to_bits(p->eq6_inertia);
  uint32_t option =
      (uint32_t)(k == sp_to_bits(SP_R(1.0))) | (uint32_t)(k == sp_to_bits(SP_R(-1.0)));
  return pos & fri & on_face & option;
}
