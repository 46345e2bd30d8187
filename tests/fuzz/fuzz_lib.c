/*
 * fuzz_lib.c - libFuzzer target: the library's validation, forward and
 * inverse dynamics, residuals, torque range, envelope, push-pull, corner
 * tipping and trigonometry, fed arbitrary bit patterns.
 *
 * Built twice: fuzz_lib (double, libsparky) and fuzz_lib_f32 (float, with
 * -DSPARKY_SINGLE against libsparky_f32).
 *
 * Input layout (all of it optional: missing bytes read as 0):
 *   15 parameter fields, then theta, phi, torque, a target acceleration and
 *   a trig argument, each decoded by take_real() (one kind byte, then
 *   payload); then the direction and the mode (take_enum()); then the
 *   corner-tip arguments.
 * take_real() mixes raw bit patterns (NaN payloads, infinities, denormals,
 * anything) with values near the default Sparky, so the fuzzer reaches
 * both the rejection paths and the physical region where the residual and
 * envelope invariants bite.
 *
 * Invariants checked on every input (each FUZZ_REQUIRE below says which):
 *   - sparky_params_check() / sparky_params_validate() agree with an
 *     independent reference implementation of the header's rules;
 *   - every numeric output is finite, whatever the input;
 *   - the INPUT and PARAMS flags are set exactly when the header says;
 *   - each constraint flag is consistent with its margin (set => margin < 0,
 *     margin >= 0 => clear; margin clearly negative => set);
 *   - without a SPARKY_FLAGS_INVALID bit, the residuals of Eqs. 1-9 and of
 *     the friction law are small relative to the forces involved;
 *   - torque range: lo <= hi, INFEASIBLE => lo = hi = 0;
 *   - envelope: feasible => lo <= T <= hi, |T| <= T_max, the state at T
 *     violates no constraint, and REST gives a = 0; infeasible => T = a = 0;
 *   - inverse: without invalid flags, forward(T) gives back the target a;
 *   - push-pull: winner, feasible mask and gains consistent with the three
 *     envelopes;
 *   - sin/cos: within sparky_precision() of libm inside the domain, exactly
 *     sin(0)/cos(0) outside it.
 */
#include <float.h>
#include <math.h>

#include "fuzz_common.h"
#include "sparky/sparky.h"

#if SPARKY_REAL_IS_FLOAT
#define R_EPS ((double)FLT_EPSILON)
#define R_MIN ((double)FLT_MIN)
#else
#define R_EPS DBL_EPSILON
#define R_MIN DBL_MIN
#endif

/* Values worth trying in every field: zeros, infinities, NaNs, extremes,
 * denormals, and the library's own thresholds on either side. */
static sparky_real special_value(uint8_t i) {
  static const double table[] = {0.0,
                                 -0.0,
                                 1.0,
                                 -1.0,
                                 0.5,
                                 1e-3,
                                 1.0000000001e-3,
                                 0.0009999999,
                                 SPARKY_VALUE_MAX,
                                 -SPARKY_VALUE_MAX,
                                 1000000.0000001,
                                 SPARKY_TRIG_MAX_RAD,
                                 -SPARKY_TRIG_MAX_RAD,
                                 4096.000001,
                                 3.141592653589793,
                                 1.5707963267948966,
                                 0.0010000001666667, /* asin(1e-3) */
                                 3.1405926535231266, /* pi - asin(1e-3) */
                                 1e-30,
                                 1e-300,
                                 4.9406564584124654e-324,
                                 1e30,
                                 1e300,
                                 3.4028234663852886e38};
  uint8_t n = (uint8_t)(sizeof table / sizeof table[0]);
  if (i % (n + 4u) >= n) {
    switch (i % (n + 4u) - n) {
    case 0: return (sparky_real)NAN;
    case 1: return (sparky_real)-NAN;
    case 2: return (sparky_real)INFINITY;
    default: return (sparky_real)-INFINITY;
    }
  }
  return (sparky_real)table[i % (n + 4u)];
}

/* One real from the fuzz bytes.  nominal is a typical value and span the
 * width of the interesting region around it. */
static sparky_real take_real(fuzz_reader *r, double nominal, double span) {
  uint8_t kind = fuzz_u8(r);
  switch (kind & 7u) {
  case 0:
  case 1: { /* raw bit pattern */
    sparky_real x;
    fuzz_take(r, &x, sizeof x);
    return x;
  }
  case 2: return (sparky_real)nominal;
  case 3:
  case 4: { /* uniform around the nominal value */
    double u = (double)(int16_t)fuzz_u16(r) / 32768.0;
    return (sparky_real)(nominal + span * u);
  }
  case 5: return special_value(fuzz_u8(r));
  case 6: { /* the nominal value times 2^(-16..16) */
    double e = (double)(int8_t)fuzz_u8(r) / 8.0;
    return (sparky_real)(nominal * exp2(e));
  }
  default: /* negated or zeroed nominal */ return (sparky_real)((kind & 8u) ? -nominal : 0.0);
  }
}

/* An enum value: mostly in range, sometimes any int32 (out-of-range enums
 * must be flagged, never used as an index). */
static int32_t take_enum(fuzz_reader *r, int32_t lo, int32_t count) {
  uint8_t b = fuzz_u8(r);
  if (b & 0x80u) {
    return (int32_t)fuzz_u32(r);
  }
  return lo + (int32_t)(b % (uint8_t)count);
}

static int is_finite_r(sparky_real x) { return isfinite(x) != 0; }

/* ------------------------------------------------------------------------ */
/* Reference rules, written from the header, not from the library's code.  */
/* ------------------------------------------------------------------------ */

static const sparky_real *param_field(const sparky_params *p, unsigned i) {
  const sparky_real *f[] = {&p->m1_kg, &p->m2_kg, &p->M_kg,   &p->r1_m,     &p->r2_m,
                            &p->l2_m,  &p->mu3,   &p->g_mps2, &p->e_x_m,    &p->e_y_m,
                            &p->l_L_m, &p->mu_w,  &p->mu_L,   &p->T_max_Nm, &p->eq6_inertia};
  return f[i];
}
#define PARAM_FIELDS 15u

/* Bit set of the error codes that apply to a parameter set whose fields are
 * all finite (the header's list, one rule per code). */
static uint32_t ref_check_finite(const sparky_params *p) {
  uint32_t b = 0;
  for (unsigned i = 0; i < PARAM_FIELDS; ++i) {
    if (fabs((double)*param_field(p, i)) > SPARKY_VALUE_MAX) {
      b |= 1u << SPARKY_ERR_RANGE;
    }
  }
  const sparky_real positive[] = {p->m1_kg, p->m2_kg,  p->M_kg,  p->r1_m,  p->r2_m,
                                  p->l2_m,  p->g_mps2, p->e_x_m, p->e_y_m, p->T_max_Nm};
  for (unsigned i = 0; i < sizeof positive / sizeof positive[0]; ++i) {
    if (positive[i] > 0 && (double)positive[i] < SPARKY_VALUE_MIN) {
      b |= 1u << SPARKY_ERR_RANGE;
    }
  }
  if (p->m1_kg <= 0 || p->m2_kg <= 0 || p->M_kg <= 0) {
    b |= 1u << SPARKY_ERR_MASS;
  }
  if (p->r1_m <= 0 || p->r2_m <= 0 || p->l2_m <= 0 || p->e_x_m <= 0 || p->e_y_m <= 0) {
    b |= 1u << SPARKY_ERR_LENGTH;
  }
  if (p->g_mps2 <= 0) {
    b |= 1u << SPARKY_ERR_GRAVITY;
  }
  if (p->mu3 < 0 || p->mu_w < 0 || p->mu_L < 0) {
    b |= 1u << SPARKY_ERR_FRICTION;
  }
  if (p->T_max_Nm <= 0) {
    b |= 1u << SPARKY_ERR_LIMIT;
  }
  if (fabs((double)p->l_L_m) > (double)((sparky_real)0.5 * p->e_y_m)) {
    b |= 1u << SPARKY_ERR_GEOMETRY;
  }
  if (p->eq6_inertia != (sparky_real)1 && p->eq6_inertia != (sparky_real)-1) {
    b |= 1u << SPARKY_ERR_OPTION;
  }
  return b;
}

static int params_all_finite(const sparky_params *p) {
  for (unsigned i = 0; i < PARAM_FIELDS; ++i) {
    if (!is_finite_r(*param_field(p, i))) {
      return 0;
    }
  }
  return 1;
}

static void check_validation(const sparky_params *p) {
  uint32_t bits = sparky_params_check(p);
  sparky_error first = sparky_params_validate(p);
  FUZZ_REQUIRE(sparky_params_validate(NULL) == SPARKY_ERR_NULL, "validate(NULL)");
  FUZZ_REQUIRE(sparky_error_name(first) != NULL, "error name of %d", (int)first);
  FUZZ_REQUIRE((bits == 0u) == (first == SPARKY_OK), "check 0x%x, validate %d", (unsigned)bits,
               (int)first);
  FUZZ_REQUIRE(first == SPARKY_OK || (bits & (1u << first)) != 0u, "validate %d not in 0x%x",
               (int)first, (unsigned)bits);
  if (!params_all_finite(p)) {
    FUZZ_REQUIRE(bits & (1u << SPARKY_ERR_NOT_FINITE), "non-finite field, check 0x%x",
                 (unsigned)bits);
    FUZZ_REQUIRE(first == SPARKY_ERR_NOT_FINITE, "non-finite field, validate %d", (int)first);
    return;
  }
  uint32_t ref = ref_check_finite(p);
  FUZZ_REQUIRE(bits == ref, "check 0x%x, reference 0x%x", (unsigned)bits, (unsigned)ref);
  /* validate() returns the lowest code set (the header's order is the code order). */
  sparky_error want = SPARKY_OK;
  for (int e = SPARKY_ERR_NOT_FINITE; e <= SPARKY_ERR_OPTION; ++e) {
    if (ref & (1u << e)) {
      want = (sparky_error)e;
      break;
    }
  }
  FUZZ_REQUIRE(first == want, "validate %d, reference %d", (int)first, (int)want);
}

static int input_valid(const sparky_input *in, int32_t dir, int32_t mode) {
  return dir >= -1 && dir <= 1 && mode >= 0 && mode < SPARKY_MODE_COUNT &&
         is_finite_r(in->theta_rad) && fabs((double)in->theta_rad) <= SPARKY_TRIG_MAX_RAD &&
         is_finite_r(in->phi_rad) && fabs((double)in->phi_rad) <= SPARKY_TRIG_MAX_RAD &&
         is_finite_r(in->torque_Nm) && fabs((double)in->torque_Nm) <= SPARKY_VALUE_MAX;
}

/* ------------------------------------------------------------------------ */
/* Forward dynamics                                                         */
/* ------------------------------------------------------------------------ */

static void check_state_finite(const sparky_state *s, const char *who) {
  const sparky_margins *g = &s->margins;
  const sparky_real v[] = {
      s->a_mps2,    s->N_x_N,         s->N_y_N,        s->F_Wx_N,      s->F_Wy_N, s->F_Lx_N,
      s->F_Ly_N,    s->F_Ox_N,        s->F_Oy_N,       s->x_p_m,       s->h_L_m,  g->floor_N,
      g->contact_N, g->contact_dir_N, g->tip_front_Nm, g->tip_back_Nm, g->slip_N, g->torque_Nm,
      g->stick_N,   g->geometry,      g->wellposed};
  for (unsigned i = 0; i < sizeof v / sizeof v[0]; ++i) {
    FUZZ_REQUIRE(is_finite_r(v[i]), "%s: output %u is %g (flags 0x%x)", who, i, (double)v[i],
                 (unsigned)s->flags);
  }
  FUZZ_REQUIRE((s->flags >> SPARKY_FLAG_COUNT) == 0u, "%s: undefined flag bits 0x%x", who,
               (unsigned)s->flags);
}

/* Flag bit <-> margin.  The library decides with a relative rounding
 * tolerance, so a set bit needs a negative margin, a non-negative margin a
 * clear bit, and a margin far below zero (relative to scale) a set bit. */
static void check_flag_margin(uint32_t flags, uint32_t bit, sparky_real margin, double scale,
                              const char *who) {
  const char *name = sparky_flag_name(bit);
  if (flags & bit) {
    FUZZ_REQUIRE(margin < 0, "%s: flag %s set, margin %.17g", who, name, (double)margin);
  }
  if (margin >= 0) {
    FUZZ_REQUIRE((flags & bit) == 0u, "%s: margin %.17g >= 0, flag %s set", who, (double)margin,
                 name);
  }
  if ((double)margin < -1e4 * R_EPS * scale - 1e-300) {
    FUZZ_REQUIRE(flags & bit, "%s: margin %.17g (scale %g), flag %s clear", who, (double)margin,
                 scale, name);
  }
}

static double dmax(double a, double b) { return a > b ? a : b; }

static double state_force_scale(const sparky_state *s) {
  double f = 0.0;
  const sparky_real v[] = {s->N_x_N,  s->N_y_N,  s->F_Wx_N, s->F_Wy_N,
                           s->F_Lx_N, s->F_Ly_N, s->F_Ox_N, s->F_Oy_N};
  for (unsigned i = 0; i < sizeof v / sizeof v[0]; ++i) {
    f = dmax(f, fabs((double)v[i]));
  }
  return f;
}

/* Largest force in the state, and the largest length: the scales of the
 * force and moment balances. */
static double force_scale(const sparky_params *p, const sparky_input *in, const sparky_state *s) {
  double f = dmax(fabs((double)in->torque_Nm / (double)p->r1_m), state_force_scale(s));
  double mt = (double)p->M_kg + 2.0 * (double)p->m1_kg + (double)p->m2_kg;
  f = dmax(f, mt * (double)p->g_mps2);
  f = dmax(f, mt * fabs((double)s->a_mps2));
  return f;
}

static double length_scale(const sparky_params *p, const sparky_state *s) {
  double l = dmax((double)p->r1_m, (double)p->r2_m);
  l = dmax(l, (double)p->l2_m);
  l = dmax(l, (double)p->e_x_m);
  l = dmax(l, (double)p->e_y_m);
  l = dmax(l, fabs((double)s->x_p_m));
  return l;
}

static void check_residuals(const sparky_params *p, const sparky_input *in, sparky_direction dir,
                            const sparky_state *s, const char *who) {
  sparky_residual_report res;
  sparky_residuals(p, in, dir, s, &res);
  double F = force_scale(p, in, s);
  double L = length_scale(p, s);
  /* The closed form divides by l2 sin(theta) and by the well-posedness
   * coefficient D; rounding errors grow with their inverses. */
  double st = (double)s->margins.geometry + SPARKY_SIN_THETA_MIN;
  double wp = (double)s->margins.wellposed + SPARKY_WELLPOSED_MIN;
  /* Eq. 12 divides by S = l2 sin(theta): what matters is S against the
   * other lengths, not sin(theta) alone (a tiny l2 is as singular as a
   * tiny sin(theta); see lib-requests, "short l2"). */
  double lever = L / ((double)p->l2_m * st);
  double cond = (1.0 + 1.0 / st) * (1.0 + 1.0 / wp) * (1.0 + lever) * (1.0 + (double)p->mu3);
#ifdef FUZZ_STRICT
  /* KNOWN, left as is by the lead: the library does not flag a contact
   * lever l2 sin(theta) that is small against the other lengths (ratios up
   * to 1e9 are valid); the residuals then lose digits as the conditioning
   * says, and the tolerance above grows with the ratio.  -DFUZZ_STRICT
   * demands a ratio that leaves at least 6 correct digits. */
  FUZZ_REQUIRE(lever * R_EPS < 1e-6,
               "%s: unflagged ill-conditioned geometry: l2 sin(theta) %g "
               "against lengths up to %g (flags 0x%x)",
               who, (double)p->l2_m * st, L, (unsigned)s->flags);
#endif
  double tol = 256.0 * R_EPS * cond;
  static const int moment_eq[9] = {0, 0, 1, 0, 0, 1, 0, 0, 1};
  for (int i = 0; i < 9; ++i) {
    if (i == 8 && fabs((double)s->F_Oy_N) <= 1e-30) {
      continue; /* x_p is defined as 0 when F_Oy is 0: no moment balance to check */
    }
    double scale = moment_eq[i] ? F * L : F;
    FUZZ_REQUIRE(is_finite_r(res.eq[i]) && fabs((double)res.eq[i]) <= tol * scale,
                 "%s: residual of Eq. %d is %.17g, scale %g, tol %g (flags 0x%x)", who, i + 1,
                 (double)res.eq[i], scale, tol, (unsigned)s->flags);
  }
  double fscale = dir == SPARKY_DIR_REST ? 0.0 : F;
  FUZZ_REQUIRE(fabs((double)res.friction) <= tol * fscale,
               "%s: friction residual %.17g, scale %g (flags 0x%x)", who, (double)res.friction,
               fscale, (unsigned)s->flags);
}

/* The contact height the header promises for each mode. */
static int h_ok(const sparky_params *p, int32_t mode, sparky_real h) {
  sparky_real want = mode == SPARKY_MODE_PUSH ? p->l_L_m : (sparky_real)0.5 * p->e_y_m;
  return h == want;
}

static void check_forward(const sparky_params *p, const sparky_input *in, int32_t dir, int32_t mode,
                          sparky_state *s) {
  uint32_t flags = sparky_forward(p, in, (sparky_direction)dir, (sparky_mode)mode, s);
  FUZZ_REQUIRE(flags == s->flags, "forward: returned 0x%x, stored 0x%x", (unsigned)flags,
               (unsigned)s->flags);
  check_state_finite(s, "forward");
  int ok_in = input_valid(in, dir, mode);
  FUZZ_REQUIRE(((flags & SPARKY_FLAG_INPUT) != 0u) == !ok_in,
               "forward: INPUT flag %u, input valid %d",
               (unsigned)((flags & SPARKY_FLAG_INPUT) != 0u), ok_in);
  int ok_p = sparky_params_check(p) == 0u;
  FUZZ_REQUIRE(((flags & SPARKY_FLAG_PARAMS) != 0u) == !ok_p, "forward: PARAMS flag, params ok %d",
               ok_p);
  FUZZ_REQUIRE((flags & SPARKY_FLAG_INFEASIBLE) == 0u, "forward: INFEASIBLE is for ranges only");
  if (flags & SPARKY_FLAG_NUMERIC) {
    /* Overflow: outputs were zeroed, margins no longer explain the flags. */
    FUZZ_REQUIRE(s->a_mps2 == 0 && s->F_Oy_N == 0 && s->margins.torque_Nm == 0,
                 "forward: NUMERIC but outputs not zeroed");
    return;
  }
  const sparky_margins *g = &s->margins;
  /* With invalid parameters the library computes with a substitute set
   * (finite, flagged PARAMS) that the caller does not see: then the scales
   * come from the state alone, and the lengths of the substitute are O(1). */
  double F, L, mu_L = 0.0, mu_w = 0.0, mu3 = 0.0;
  if (ok_p) {
    F = force_scale(p, in, s);
    L = length_scale(p, s);
    mu_L = (double)p->mu_L;
    mu_w = (double)p->mu_w;
    mu3 = (double)p->mu3;
  } else {
    F = state_force_scale(s) + 100.0 * fabs((double)in->torque_Nm) + 100.0;
    L = 1.0 + fabs((double)s->x_p_m);
  }
  check_flag_margin(flags, SPARKY_FLAG_FLOOR, g->floor_N, F, "forward");
  check_flag_margin(flags, SPARKY_FLAG_CONTACT, g->contact_N, F, "forward");
  check_flag_margin(flags, SPARKY_FLAG_CONTACT_DIR, g->contact_dir_N, F * (1.0 + mu_L), "forward");
  check_flag_margin(flags, SPARKY_FLAG_TIP_FRONT, g->tip_front_Nm, F * L, "forward");
  check_flag_margin(flags, SPARKY_FLAG_TIP_BACK, g->tip_back_Nm, F * L, "forward");
  check_flag_margin(flags, SPARKY_FLAG_SLIP, g->slip_N, F * (1.0 + mu_w), "forward");
  check_flag_margin(flags, SPARKY_FLAG_STICK, g->stick_N, F * (1.0 + mu3), "forward");
  /* The torque limit and the geometry and well-posedness margins are exact. */
  if (ok_p && ok_in) {
    /* "Violated beyond rounding": a relative tolerance of a few ulps. */
    double absT = fabs((double)in->torque_Nm), Tmax = (double)p->T_max_Nm;
    FUZZ_REQUIRE(absT <= Tmax ? (flags & SPARKY_FLAG_TORQUE) == 0u
                              : absT <= Tmax * (1.0 + 1e3 * R_EPS) || (flags & SPARKY_FLAG_TORQUE),
                 "forward: TORQUE flag 0x%x for |T| %.9g, T_max %.9g",
                 (unsigned)(flags & SPARKY_FLAG_TORQUE), absT, Tmax);
    FUZZ_REQUIRE(g->torque_Nm == p->T_max_Nm - (sparky_real)fabs((double)in->torque_Nm),
                 "forward: torque margin %.17g", (double)g->torque_Nm);
    double sin_theta = sin((double)in->theta_rad);
    double slack = SPARKY_REAL_IS_FLOAT ? 1e-5 : 1e-12;
    if (sin_theta > SPARKY_SIN_THETA_MIN + slack) {
      FUZZ_REQUIRE((flags & SPARKY_FLAG_GEOMETRY) == 0u, "forward: GEOMETRY at sin(theta) %.17g",
                   sin_theta);
    }
    if (sin_theta < SPARKY_SIN_THETA_MIN - slack) {
      FUZZ_REQUIRE(flags & SPARKY_FLAG_GEOMETRY, "forward: no GEOMETRY at sin(theta) %.17g",
                   sin_theta);
    }
    FUZZ_REQUIRE(h_ok(p, mode, s->h_L_m), "forward: contact height %g for mode %d",
                 (double)s->h_L_m, (int)mode);
  }
  FUZZ_REQUIRE(((flags & SPARKY_FLAG_GEOMETRY) != 0u) == (g->geometry < 0),
               "forward: GEOMETRY vs margin %.17g", (double)g->geometry);
  FUZZ_REQUIRE(((flags & SPARKY_FLAG_ILL_POSED) != 0u) == !(g->wellposed >= 0),
               "forward: ILL_POSED vs margin %.17g", (double)g->wellposed);
  if (ok_in && (dir == 0)) {
    FUZZ_REQUIRE(s->a_mps2 == 0, "forward: at rest but a = %.17g", (double)s->a_mps2);
  }
  if ((flags & SPARKY_FLAGS_INVALID) == 0u) {
    check_residuals(p, in, (sparky_direction)dir, s, "forward");
  }
}

/* ------------------------------------------------------------------------ */
/* Torque range, envelope, inverse, push-pull                               */
/* ------------------------------------------------------------------------ */

#define TORQUE_BITS                                                                                \
  ((uint32_t)(SPARKY_FLAG_FLOOR | SPARKY_FLAG_CONTACT | SPARKY_FLAG_CONTACT_DIR |                  \
              SPARKY_FLAG_TIP_FRONT | SPARKY_FLAG_TIP_BACK | SPARKY_FLAG_SLIP |                    \
              SPARKY_FLAG_TORQUE | SPARKY_FLAG_STICK))

static void check_range(const sparky_params *p, const sparky_input *in, int32_t dir, int32_t mode,
                        sparky_torque_interval *r) {
  uint32_t flags = sparky_torque_range(p, in, (sparky_direction)dir, (sparky_mode)mode, r);
  FUZZ_REQUIRE(flags == r->flags, "range: returned 0x%x, stored 0x%x", (unsigned)flags,
               (unsigned)r->flags);
  FUZZ_REQUIRE(is_finite_r(r->lo_Nm) && is_finite_r(r->hi_Nm), "range: lo %g hi %g",
               (double)r->lo_Nm, (double)r->hi_Nm);
  FUZZ_REQUIRE((r->lo_bits & ~TORQUE_BITS) == 0u && (r->hi_bits & ~TORQUE_BITS) == 0u,
               "range: bounding bits 0x%x 0x%x", (unsigned)r->lo_bits, (unsigned)r->hi_bits);
  if (flags & SPARKY_FLAGS_INVALID) {
    FUZZ_REQUIRE(flags & SPARKY_FLAG_INFEASIBLE, "range: invalid flags 0x%x but not INFEASIBLE",
                 (unsigned)flags);
  }
  if (flags & SPARKY_FLAG_INFEASIBLE) {
    FUZZ_REQUIRE(r->lo_Nm == 0 && r->hi_Nm == 0 && r->lo_bits == 0u && r->hi_bits == 0u,
                 "range: infeasible but lo %g hi %g", (double)r->lo_Nm, (double)r->hi_Nm);
    return;
  }
  FUZZ_REQUIRE(r->lo_Nm <= r->hi_Nm, "range: lo %.17g > hi %.17g", (double)r->lo_Nm,
               (double)r->hi_Nm);
  FUZZ_REQUIRE(-p->T_max_Nm <= r->lo_Nm && r->hi_Nm <= p->T_max_Nm,
               "range: [%.17g, %.17g] outside +-T_max %.17g", (double)r->lo_Nm, (double)r->hi_Nm,
               (double)p->T_max_Nm);
  /* The torque limit is one of the constraints: each end is bounded by something. */
  FUZZ_REQUIRE(r->lo_bits != 0u && r->hi_bits != 0u,
               "range: unnamed bound (0x%x, 0x%x) [%.17g, %.17g]", (unsigned)r->lo_bits,
               (unsigned)r->hi_bits, (double)r->lo_Nm, (double)r->hi_Nm);
}

static void check_envelope(const sparky_params *p, const sparky_input *in, int32_t dir,
                           int32_t mode, const sparky_torque_interval *r) {
  sparky_envelope_result env;
  uint32_t flags = sparky_envelope(p, in, (sparky_direction)dir, (sparky_mode)mode, &env);
  FUZZ_REQUIRE(flags == env.flags && flags == r->flags, "envelope: flags 0x%x 0x%x, range 0x%x",
               (unsigned)flags, (unsigned)env.flags, (unsigned)r->flags);
  FUZZ_REQUIRE(memcmp(&env.range.lo_Nm, &r->lo_Nm, sizeof r->lo_Nm) == 0 &&
                   memcmp(&env.range.hi_Nm, &r->hi_Nm, sizeof r->hi_Nm) == 0 &&
                   env.range.lo_bits == r->lo_bits && env.range.hi_bits == r->hi_bits,
               "envelope: range differs from sparky_torque_range");
  FUZZ_REQUIRE(is_finite_r(env.a_mps2) && is_finite_r(env.torque_Nm), "envelope: a %g T %g",
               (double)env.a_mps2, (double)env.torque_Nm);
  check_state_finite(&env.state, "envelope state");
  if (flags & SPARKY_FLAG_INFEASIBLE) {
    FUZZ_REQUIRE(env.a_mps2 == 0 && env.torque_Nm == 0 && env.limit_bits == 0u,
                 "envelope: infeasible but a %g T %g bits 0x%x", (double)env.a_mps2,
                 (double)env.torque_Nm, (unsigned)env.limit_bits);
    return;
  }
  sparky_real T = env.torque_Nm;
  FUZZ_REQUIRE(r->lo_Nm <= T && T <= r->hi_Nm, "envelope: T %.17g outside [%.17g, %.17g]",
               (double)T, (double)r->lo_Nm, (double)r->hi_Nm);
  FUZZ_REQUIRE(fabs((double)T) <= (double)p->T_max_Nm, "envelope: |T| %.17g > T_max %.17g",
               (double)T, (double)p->T_max_Nm);
  FUZZ_REQUIRE((env.state.flags & TORQUE_BITS) == 0u,
               "envelope: the optimum T %.17g violates 0x%x (range [%.17g, %.17g])", (double)T,
               (unsigned)(env.state.flags & TORQUE_BITS), (double)r->lo_Nm, (double)r->hi_Nm);
  FUZZ_REQUIRE(env.a_mps2 == env.state.a_mps2, "envelope: a %g, state a %g", (double)env.a_mps2,
               (double)env.state.a_mps2);
  FUZZ_REQUIRE((env.limit_bits & ~TORQUE_BITS) == 0u, "envelope: limit bits 0x%x",
               (unsigned)env.limit_bits);
  if (dir == 0) {
    FUZZ_REQUIRE(env.a_mps2 == 0, "envelope: REST gives a = %.17g", (double)env.a_mps2);
  }
  /* The envelope's state is the forward solution at its torque. */
  sparky_input at = *in;
  at.torque_Nm = T;
  sparky_state fwd;
  sparky_forward(p, &at, (sparky_direction)dir, (sparky_mode)mode, &fwd);
  FUZZ_REQUIRE(fwd.a_mps2 == env.state.a_mps2 && fwd.F_Oy_N == env.state.F_Oy_N,
               "envelope: forward at T %.17g gives a %.17g, envelope %.17g", (double)T,
               (double)fwd.a_mps2, (double)env.state.a_mps2);
  /* Optimality: the other end of the interval is no better in the
   * direction of motion. */
  if (dir != 0) {
    sparky_input other = *in;
    other.torque_Nm = T == r->hi_Nm ? r->lo_Nm : r->hi_Nm;
    sparky_state o;
    sparky_forward(p, &other, (sparky_direction)dir, (sparky_mode)mode, &o);
    double s = (double)dir;
    double slack = 1e3 * R_EPS * (fabs((double)env.a_mps2) + fabs((double)o.a_mps2)) + 1e-300;
    FUZZ_REQUIRE(s * (double)o.a_mps2 <= s * (double)env.a_mps2 + slack,
                 "envelope: T %.17g gives a %.17g but T %.17g gives %.17g", (double)other.torque_Nm,
                 (double)o.a_mps2, (double)T, (double)env.a_mps2);
  }
}

static void check_inverse(const sparky_params *p, const sparky_input *in, int32_t dir,
                          sparky_real a_target) {
  sparky_real T = (sparky_real)12345;
  uint32_t flags = sparky_inverse(p, in, (sparky_direction)dir, a_target, &T);
  FUZZ_REQUIRE(is_finite_r(T), "inverse: T %g (flags 0x%x)", (double)T, (unsigned)flags);
  FUZZ_REQUIRE((flags >> SPARKY_FLAG_COUNT) == 0u, "inverse: undefined flag bits 0x%x",
               (unsigned)flags);
  if (dir == 0 && input_valid(in, dir, 0)) {
    FUZZ_REQUIRE(flags & SPARKY_FLAG_ILL_POSED, "inverse: REST without ILL_POSED (0x%x)",
                 (unsigned)flags);
  }
  if (flags & SPARKY_FLAGS_INVALID) {
    FUZZ_REQUIRE(T == 0, "inverse: invalid flags 0x%x but T %g", (unsigned)flags, (double)T);
    return;
  }
  if (fabs((double)T) > SPARKY_VALUE_MAX) {
    return; /* a legitimate answer that forward() refuses as input */
  }
  sparky_input at = *in;
  at.torque_Nm = T;
  sparky_state s;
  uint32_t fflags = sparky_forward(p, &at, (sparky_direction)dir, SPARKY_MODE_PUSH, &s);
  if (fflags & SPARKY_FLAGS_INVALID) {
    return;
  }
  double scale = fabs((double)a_target) + fabs((double)s.a_mps2) +
                 fabs((double)T) / ((double)p->r1_m *
                                    ((double)p->M_kg + 2.0 * (double)p->m1_kg + (double)p->m2_kg)) +
                 (double)p->g_mps2 * (1.0 + (double)p->mu3);
  double wp = (double)s.margins.wellposed + SPARKY_WELLPOSED_MIN;
  double tol = 1e4 * R_EPS * (1.0 + 1.0 / wp) * scale;
  FUZZ_REQUIRE(fabs((double)s.a_mps2 - (double)a_target) <= tol,
               "inverse: target a %.17g, T %.17g, forward a %.17g (tol %g)", (double)a_target,
               (double)T, (double)s.a_mps2, tol);
}

static void check_push_pull(const sparky_params *p, const sparky_input *in) {
  sparky_strategy_comparison cmp;
  uint32_t flags = sparky_push_pull(p, in, &cmp);
  FUZZ_REQUIRE((flags & ~(uint32_t)SPARKY_FLAGS_INVALID) == 0u, "push_pull: flags 0x%x",
               (unsigned)flags);
  FUZZ_REQUIRE(cmp.winner >= -1 && cmp.winner < SPARKY_MODE_COUNT, "push_pull: winner %d",
               (int)cmp.winner);
  FUZZ_REQUIRE((cmp.feasible_mask & ~7u) == 0u, "push_pull: mask 0x%x",
               (unsigned)cmp.feasible_mask);
  double best = -HUGE_VAL;
  int want = -1;
  for (int m = 0; m < SPARKY_MODE_COUNT; ++m) {
    int feasible = (cmp.env[m].flags & SPARKY_FLAG_INFEASIBLE) == 0u;
    FUZZ_REQUIRE(((cmp.feasible_mask >> m) & 1u) == (unsigned)feasible, "push_pull: mask bit %d",
                 m);
    FUZZ_REQUIRE(is_finite_r(cmp.gain_mps2[m]), "push_pull: gain %d is %g", m,
                 (double)cmp.gain_mps2[m]);
    double gain =
        m == SPARKY_MODE_LIFT_PULL ? -(double)cmp.env[m].a_mps2 : (double)cmp.env[m].a_mps2;
    FUZZ_REQUIRE(feasible ? (double)cmp.gain_mps2[m] == gain : cmp.gain_mps2[m] == 0,
                 "push_pull: gain %d %g vs envelope %g", m, (double)cmp.gain_mps2[m], gain);
    if (feasible && (double)cmp.gain_mps2[m] > best) {
      best = (double)cmp.gain_mps2[m];
      want = m;
    }
  }
  FUZZ_REQUIRE(cmp.winner == want, "push_pull: winner %d, expected %d", (int)cmp.winner, want);
}

/* ------------------------------------------------------------------------ */
/* Trigonometry, corner tipping, names                                      */
/* ------------------------------------------------------------------------ */

static void check_trig(sparky_real x) {
  sparky_real s, c;
  sparky_sincos(x, &s, &c);
  FUZZ_REQUIRE(s == sparky_sin(x) && c == sparky_cos(x), "sincos differs from sin/cos at %a",
               (double)x);
  if (!(is_finite_r(x) && fabs((double)x) <= SPARKY_TRIG_MAX_RAD)) {
    FUZZ_REQUIRE(s == 0 && c == 1, "trig outside the domain at %a: %g %g", (double)x, (double)s,
                 (double)c);
    return;
  }
  double bound = (double)sparky_precision();
  double es = fabs((double)s - sin((double)x));
  double ec = fabs((double)c - cos((double)x));
  FUZZ_REQUIRE(es <= bound && ec <= bound, "trig at %a: sin error %g, cos error %g, bound %g",
               (double)x, es, ec, bound);
}

static void check_corner(fuzz_reader *r) {
  sparky_real mu3 = take_real(r, 0.4, 0.4);
  sparky_real F_Oy = take_real(r, 100.0, 100.0);
  sparky_real F_Lx = take_real(r, 50.0, 50.0);
  int32_t dir = take_enum(r, -1, 3);
  sparky_real lift = sparky_corner_tip_lift(mu3, F_Oy, F_Lx, (sparky_direction)dir);
  double lim = SPARKY_VALUE_MAX;
  if (fabs((double)mu3) <= lim && fabs((double)F_Oy) <= lim && fabs((double)F_Lx) <= lim) {
    FUZZ_REQUIRE(is_finite_r(lift), "corner lift %g for bounded inputs", (double)lift);
    double s = (dir >= -1 && dir <= 1) ? (double)dir : 0.0;
    double want = (double)F_Oy * (1.0 - s * (double)mu3) - (double)F_Lx;
    double tol =
        64.0 * R_EPS * (fabs((double)F_Oy) * (1.0 + fabs((double)mu3)) + fabs((double)F_Lx)) +
        64.0 * R_MIN; /* subnormal results */
    FUZZ_REQUIRE(fabs((double)lift - want) <= tol, "corner lift %.17g, expected %.17g",
                 (double)lift, want);
  }
}

static void check_names(uint32_t word) {
  FUZZ_REQUIRE(sparky_error_name((sparky_error)(int32_t)word) != NULL, "error name NULL");
  const char *f = sparky_flag_name(word);
  int one_bit = word != 0u && (word & (word - 1u)) == 0u && word < (1u << SPARKY_FLAG_COUNT);
  FUZZ_REQUIRE((f != NULL) == one_bit, "flag name of 0x%x", (unsigned)word);
  int32_t m = (int32_t)word;
  FUZZ_REQUIRE((sparky_mode_name((sparky_mode)m) != NULL) == (m >= 0 && m < SPARKY_MODE_COUNT),
               "mode name of %d", (int)m);
}

/* ------------------------------------------------------------------------ */

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size) {
  fuzz_reader r = fuzz_reader_init(data, size);
  /* The default Sparky (data/sparky.params) is the nominal point. */
  static const double nominal[PARAM_FIELDS] = {1.5, 20.0, 15.0, 0.1, 0.35, 0.6,  0.4, 9.81,
                                               0.4, 0.4,  0.1,  0.9, 0.5,  30.0, -1.0};
  sparky_params p;
  sparky_real *field[PARAM_FIELDS] = {&p.m1_kg, &p.m2_kg, &p.M_kg,   &p.r1_m,     &p.r2_m,
                                      &p.l2_m,  &p.mu3,   &p.g_mps2, &p.e_x_m,    &p.e_y_m,
                                      &p.l_L_m, &p.mu_w,  &p.mu_L,   &p.T_max_Nm, &p.eq6_inertia};
  for (unsigned i = 0; i < PARAM_FIELDS; ++i) {
    *field[i] = take_real(&r, nominal[i], nominal[i]);
  }
  /* eq6_inertia is a sign: make +1 as easy to reach as -1. */
  if (fuzz_u8(&r) & 1u) {
    p.eq6_inertia = -p.eq6_inertia;
  }
  sparky_input in;
  in.theta_rad = take_real(&r, 0.9, 3.2);
  in.phi_rad = take_real(&r, 0.1, 1.6);
  in.torque_Nm = take_real(&r, 10.0, 40.0);
  sparky_real a_target = take_real(&r, 0.5, 4.0);
  int32_t dir = take_enum(&r, -1, 3);
  int32_t mode = take_enum(&r, 0, 3);
  sparky_real x = take_real(&r, 0.0, 4096.0);

  if (getenv("FUZZ_DUMP") != NULL) { /* to read a reproducer: FUZZ_DUMP=1 fuzz_lib FILE */
    for (unsigned i = 0; i < PARAM_FIELDS; ++i) {
      fprintf(stderr, "param %u = %.17g\n", i, (double)*field[i]);
    }
    fprintf(stderr, "theta %.17g phi %.17g torque %.17g a %.17g dir %d mode %d x %.17g\n",
            (double)in.theta_rad, (double)in.phi_rad, (double)in.torque_Nm, (double)a_target,
            (int)dir, (int)mode, (double)x);
  }
  check_validation(&p);
  sparky_state s;
  check_forward(&p, &in, dir, mode, &s);
  sparky_torque_interval range;
  check_range(&p, &in, dir, mode, &range);
  check_envelope(&p, &in, dir, mode, &range);
  check_inverse(&p, &in, dir, a_target);
  check_push_pull(&p, &in);
  check_trig(x);
  check_corner(&r);
  check_names(fuzz_u32(&r));
  return 0;
}
