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

static uint32_t all_finite(const sparky_params *p) {
  return sp_finite(p->m1_kg) & sp_finite(p->m2_kg) & sp_finite(p->M_kg) & sp_finite(p->r1_m) &
         sp_finite(p->r2_m) & sp_finite(p->l2_m) & sp_finite(p->mu3) & sp_finite(p->g_mps2) &
         sp_finite(p->e_x_m) & sp_finite(p->e_y_m) & sp_finite(p->l_L_m) & sp_finite(p->mu_w) &
         sp_finite(p->mu_L) & sp_finite(p->T_max_Nm) & sp_finite(p->eq6_inertia);
}

static uint32_t all_in_range(const sparky_params *p) {
  return sp_bounded(p->m1_kg, VMAX) & sp_bounded(p->m2_kg, VMAX) & sp_bounded(p->M_kg, VMAX) &
         sp_bounded(p->r1_m, VMAX) & sp_bounded(p->r2_m, VMAX) & sp_bounded(p->l2_m, VMAX) &
         sp_bounded(p->mu3, VMAX) & sp_bounded(p->g_mps2, VMAX) & sp_bounded(p->e_x_m, VMAX) &
         sp_bounded(p->e_y_m, VMAX) & sp_bounded(p->l_L_m, VMAX) & sp_bounded(p->mu_w, VMAX) &
         sp_bounded(p->mu_L, VMAX) & sp_bounded(p->T_max_Nm, VMAX) &
         sp_bounded(p->eq6_inertia, VMAX);
}

static uint32_t positive(sparky_real x) { return sp_gt(x, SP_R(0.0)); }

/* A positive parameter below SPARKY_VALUE_MIN: tiny but legal-looking values
 * would overflow reciprocals or sink into subnormals. */
static uint32_t tiny(sparky_real x) {
  return positive(x) & sp_lt(x, (sparky_real)SPARKY_VALUE_MIN);
}

static uint32_t any_tiny(const sparky_params *p) {
  return tiny(p->m1_kg) | tiny(p->m2_kg) | tiny(p->M_kg) | tiny(p->r1_m) | tiny(p->r2_m) |
         tiny(p->l2_m) | tiny(p->g_mps2) | tiny(p->e_x_m) | tiny(p->e_y_m) | tiny(p->T_max_Nm);
}
static uint32_t nonnegative(sparky_real x) { return (uint32_t)(x >= SP_R(0.0)); }

uint32_t sparky_params_check(const sparky_params *p) {
  uint32_t finite = all_finite(p);
  uint32_t masses = positive(p->m1_kg) & positive(p->m2_kg) & positive(p->M_kg);
  uint32_t lengths = positive(p->r1_m) & positive(p->r2_m) & positive(p->l2_m) &
                     positive(p->e_x_m) & positive(p->e_y_m);
  uint32_t friction = nonnegative(p->mu3) & nonnegative(p->mu_w) & nonnegative(p->mu_L);
  uint32_t on_face = (uint32_t)(sp_abs(p->l_L_m) <= SP_R(0.5) * p->e_y_m);
  uint32_t option = (uint32_t)(p->eq6_inertia == SP_R(1.0)) | (uint32_t)(p->eq6_inertia == SP_R(-1.0));
  return err_bit(finite ^ 1u, SPARKY_ERR_NOT_FINITE) | err_bit((all_in_range(p) ^ 1u) | any_tiny(p), SPARKY_ERR_RANGE) |
         err_bit(masses ^ 1u, SPARKY_ERR_MASS) | err_bit(lengths ^ 1u, SPARKY_ERR_LENGTH) |
         err_bit(positive(p->g_mps2) ^ 1u, SPARKY_ERR_GRAVITY) |
         err_bit(friction ^ 1u, SPARKY_ERR_FRICTION) |
         err_bit(positive(p->T_max_Nm) ^ 1u, SPARKY_ERR_LIMIT) |
         err_bit(on_face ^ 1u, SPARKY_ERR_GEOMETRY) | err_bit(option ^ 1u, SPARKY_ERR_OPTION);
}

sparky_error sparky_params_validate(const sparky_params *p) {
  static const sparky_error order[] = {SPARKY_ERR_NOT_FINITE, SPARKY_ERR_RANGE,    SPARKY_ERR_MASS,
                                       SPARKY_ERR_LENGTH,     SPARKY_ERR_GRAVITY,  SPARKY_ERR_FRICTION,
                                       SPARKY_ERR_LIMIT,      SPARKY_ERR_GEOMETRY, SPARKY_ERR_OPTION};
  if (p == NULL) {
    return SPARKY_ERR_NULL;
  }
  uint32_t bits = sparky_params_check(p);
  for (unsigned i = 0; i < sizeof order / sizeof order[0]; ++i) {
    if (bits & (1u << (uint32_t)order[i])) {
      return order[i];
    }
  }
  return SPARKY_OK;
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
  uint32_t option = (uint32_t)(k == sp_to_bits(SP_R(1.0))) | (uint32_t)(k == sp_to_bits(SP_R(-1.0)));
  return pos & fri & on_face & option;
}
