/* test_model.c - the pre-validated model (sparky_model_*) and the functions
 * on a linearisation (sparky_linear_*): the same answers as the parameter
 * functions (bit for bit where the arithmetic is shared, within rounding for
 * sparky_model_forward), invalid sets and inputs flagged, outputs finite. */
#include <float.h>
#include <math.h>
#include <stdio.h>
#include <string.h>

#include "testutil.h"

#if SPARKY_REAL_IS_FLOAT
#define AGREE_REL 2e-4L /* model_forward vs forward, of the force scale */
#define BAND_REL 3e-5L  /* margins this close to 0 may flag either way (4x the tolerance) */
#define STEP_REL 1e-3
#else
#define AGREE_REL 1e-9L
#define BAND_REL 6e-14L
#define STEP_REL 1e-8
#endif

static const sparky_direction DIRS[3] = {SPARKY_DIR_BACKWARD, SPARKY_DIR_REST, SPARKY_DIR_FORWARD};

static long rounding_calls = 0;

static int same_real(sparky_real a, sparky_real b) { return memcmp(&a, &b, sizeof a) == 0; }

static int same_state(const sparky_state *a, const sparky_state *b) {
  const sparky_margins *x = &a->margins, *y = &b->margins;
  return same_real(a->a_mps2, b->a_mps2) && same_real(a->N_x_N, b->N_x_N) &&
         same_real(a->N_y_N, b->N_y_N) && same_real(a->F_Wx_N, b->F_Wx_N) &&
         same_real(a->F_Wy_N, b->F_Wy_N) && same_real(a->F_Lx_N, b->F_Lx_N) &&
         same_real(a->F_Ly_N, b->F_Ly_N) && same_real(a->F_Ox_N, b->F_Ox_N) &&
         same_real(a->F_Oy_N, b->F_Oy_N) && same_real(a->x_p_m, b->x_p_m) &&
         same_real(a->h_L_m, b->h_L_m) && same_real(x->floor_N, y->floor_N) &&
         same_real(x->contact_N, y->contact_N) && same_real(x->contact_dir_N, y->contact_dir_N) &&
         same_real(x->tip_front_Nm, y->tip_front_Nm) && same_real(x->tip_back_Nm, y->tip_back_Nm) &&
         same_real(x->slip_N, y->slip_N) && same_real(x->torque_Nm, y->torque_Nm) &&
         same_real(x->stick_N, y->stick_N) && same_real(x->geometry, y->geometry) &&
         same_real(x->wellposed, y->wellposed) && a->flags == b->flags;
}

static int same_linear(const sparky_linear *a, const sparky_linear *b) {
  const sparky_affine *x = &a->a, *y = &b->a;
  /* a .. tip_moment are ten consecutive affine members */
  for (int i = 0; i < 10; ++i) {
    if (!same_real(x[i].c0, y[i].c0) || !same_real(x[i].c1, y[i].c1))
      return 0;
  }
  for (int i = 0; i < SPARKY_CONSTRAINT_COUNT; ++i) {
    if (!same_real(a->constraint[i].c0, b->constraint[i].c0) ||
        !same_real(a->constraint[i].c1, b->constraint[i].c1))
      return 0;
  }
  return a->flags == b->flags && same_real(a->h_L_m, b->h_L_m) &&
         same_real(a->gain_ref, b->gain_ref) && same_real(a->geometry_margin, b->geometry_margin) &&
         same_real(a->wellposed_margin, b->wellposed_margin) && same_real(a->s, b->s) &&
         a->mode == b->mode;
}

/* sparky_model's derived fields against their definitions in sparky.h. */
static void check_model_fields(const sparky_model *mp, const sparky_params *pp) {
  const sparky_model m = *mp;
  const sparky_params p = *pp;
  ld m1 = L(p.m1_kg), m2 = L(p.m2_kg), M = L(p.M_kg), g = L(p.g_mps2), r1 = L(p.r1_m);
  const struct {
    sparky_real got;
    ld want;
    const char *name;
  } f[] = {{m.K_kg, 2.0L * m1 + m2, "K"},
           {m.Mt_kg, M + 2.0L * m1 + m2, "Mt"},
           {m.two_m1_kg, 2.0L * m1, "two_m1"},
           {m.Fg1_N, 2.0L * m1 * g, "Fg1"},
           {m.Fg2_N, m2 * g, "Fg2"},
           {m.FG_N, M * g, "FG"},
           {m.inv_r1_pm, 1.0L / r1, "inv_r1"},
           {m.gain_ref, 1.0L / (r1 * (M + 2.0L * m1 + m2)), "gain_ref"},
           {m.r2_Fg2_Nm, L(p.r2_m) * m2 * g, "r2_Fg2"},
           {m.r2_m2_eq6, L(p.eq6_inertia) * L(p.r2_m) * m2, "r2_m2_eq6"},
           {m.half_ex_m, L(p.e_x_m) / 2.0L, "half_ex"},
           {m.half_ey_m, L(p.e_y_m) / 2.0L, "half_ey"}};
  for (size_t k = 0; k < sizeof f / sizeof f[0]; ++k)
    ck_assert_msg(fabsl(L(f[k].got) - f[k].want) <= 8.0L * TOL_REL * fabsl(f[k].want),
                  "%s = %g, want %Lg", f[k].name, D(f[k].got), f[k].want);
}

START_TEST(test_model_init) {
  rng r;
  rng_init(&r, 91);
  sparky_params p;
  sparky_model m;
  default_params(&p);
  ck_assert_uint_eq(sparky_model_init(&m, &p), 0u);
  ck_assert_uint_eq(m.flags, 0u);
  ck_assert(memcmp(&m.p, &p, sizeof p) == 0);
  /* the derived fields are what sparky.h says they are (a few roundings),
   * on sets where e_x != e_y and the eq6 sign varies */
  for (int i = 0; i < 200; ++i) {
    sparky_params q;
    random_params(&r, &q);
    ck_assert_uint_eq(sparky_model_init(&m, &q), 0u);
    check_model_fields(&m, &q);
  }
  ck_assert_uint_eq(sparky_model_init(&m, &p), 0u);
  check_model_fields(&m, &p);
  /* invalid sets: the bits of sparky_params_check, a valid stand-in, PARAMS on every result */
  long invalid = 0;
  for (int i = 0; i < 2000; ++i) {
    random_params(&r, &p);
    sparky_real *field = &p.m1_kg + rng_below(&r, 15);
    static const double bad[] = {NAN, INFINITY, -1.0, 0.0, 1e-4, 2e6, 0.5};
    *field = R(bad[rng_below(&r, 7)]);
    uint32_t bits = sparky_model_init(&m, &p);
    ck_assert_uint_eq(bits, sparky_params_check(&p));
    ck_assert_uint_eq(m.check_bits, bits);
    if (bits == 0u) {
      ck_assert_uint_eq(m.flags, 0u);
      continue;
    }
    invalid++;
    ck_assert_uint_eq(m.flags, SPARKY_FLAG_PARAMS);
    ck_assert_uint_eq(sparky_params_check(&m.p), 0u);
    sparky_input in;
    random_input(&r, &m.p, &in);
    sparky_state st;
    sparky_linear lin;
    sparky_torque_interval rg;
    sparky_envelope_result env;
    sparky_real T = R(1.0);
    ck_assert(sparky_model_forward(&m, &in, SPARKY_DIR_FORWARD, SPARKY_MODE_PUSH, &st) &
              SPARKY_FLAG_PARAMS);
    ck_assert(state_all_finite(&st));
    ck_assert(sparky_model_linearize(&m, &in, SPARKY_DIR_FORWARD, SPARKY_MODE_PUSH, &lin) &
              SPARKY_FLAG_PARAMS);
    ck_assert(sparky_linear_evaluate(&lin, in.torque_Nm, &st) & SPARKY_FLAG_PARAMS);
    ck_assert(sparky_linear_torque_range(&lin, &rg) & SPARKY_FLAG_INFEASIBLE);
    ck_assert(rg.lo_Nm == R(0.0) && rg.hi_Nm == R(0.0));
    ck_assert(sparky_linear_inverse(&lin, R(0.5), &T) & SPARKY_FLAG_PARAMS);
    ck_assert(T == R(0.0));
    ck_assert(sparky_linear_envelope(&lin, &env) & SPARKY_FLAG_PARAMS);
    ck_assert(env.torque_Nm == R(0.0));
  }
  printf("model init (%s): %ld invalid sets replaced by the stand-in and flagged\n", PRECISION_NAME,
         invalid);
  ck_assert_int_gt(invalid, 1000);
}
END_TEST

/* The functions on a linearisation share the parameter functions'
 * arithmetic, so they must agree bit for bit. */
START_TEST(test_linear_same_as_params) {
  rng r;
  rng_init(&r, 92);
  long numeric = 0;
  for (int i = 0; i < 6000; ++i) {
    sparky_params p;
    sparky_input in;
    random_params(&r, &p);
    random_input(&r, &p, &in);
    if (i % 7 == 0)
      extreme_case(&r, &p, &in);
    sparky_direction dir = DIRS[i % 3];
    sparky_mode mode = (sparky_mode)((i / 3) % SPARKY_MODE_COUNT);
    sparky_model m;
    sparky_model_init(&m, &p);
    sparky_linear la, lb;
    sparky_linearize(&p, &in, dir, mode, &la);
    sparky_model_linearize(&m, &in, dir, mode, &lb);
    ck_assert_msg(same_linear(&la, &lb), "case %d: linearisations differ", i);
    if (la.flags & SPARKY_FLAG_NUMERIC) {
      /* The linearisation overflowed and was zeroed; the parameter functions
       * work on the raw one and find the overflow in their own outputs. */
      sparky_state st;
      sparky_torque_interval rg;
      sparky_real T = R(1.0);
      ck_assert(sparky_linear_evaluate(&lb, in.torque_Nm, &st) & SPARKY_FLAG_NUMERIC);
      ck_assert(sparky_linear_torque_range(&lb, &rg) & SPARKY_FLAG_INFEASIBLE);
      ck_assert(sparky_linear_inverse(&lb, R(1.0), &T) & SPARKY_FLAG_NUMERIC);
      ck_assert(state_all_finite(&st) && T == R(0.0));
      numeric++;
      continue;
    }

    sparky_state sa, sb;
    sparky_forward(&p, &in, dir, mode, &sa);
    sparky_linear_evaluate(&lb, in.torque_Nm, &sb);
    ck_assert_msg(same_state(&sa, &sb),
                  "case %d: sparky_linear_evaluate differs from sparky_forward", i);

    sparky_torque_interval ra, rb;
    ck_assert_uint_eq(sparky_torque_range(&p, &in, dir, mode, &ra),
                      sparky_linear_torque_range(&lb, &rb));
    ck_assert(same_real(ra.lo_Nm, rb.lo_Nm) && same_real(ra.hi_Nm, rb.hi_Nm));
    ck_assert(ra.lo_bits == rb.lo_bits && ra.hi_bits == rb.hi_bits && ra.flags == rb.flags);

    sparky_envelope_result ea, eb;
    ck_assert_uint_eq(sparky_envelope(&p, &in, dir, mode, &ea), sparky_linear_envelope(&lb, &eb));
    ck_assert(same_real(ea.a_mps2, eb.a_mps2) && same_real(ea.torque_Nm, eb.torque_Nm));
    ck_assert(ea.limit_bits == eb.limit_bits && same_state(&ea.state, &eb.state));

    sparky_real Ta = R(0.0), Tb = R(0.0), acc = R(rng_uniform(&r, -3.0, 3.0));
    ck_assert_uint_eq(sparky_inverse(&p, &in, dir, acc, &Ta), sparky_linear_inverse(&lb, acc, &Tb));
    ck_assert(same_real(Ta, Tb));
  }
  printf(
      "linear functions (%s): 6000 cases bit-identical to the parameter functions; %ld overflowed "
      "linearisations flagged NUMERIC instead\n",
      PRECISION_NAME, numeric);
}
END_TEST

/* The default Sparky's linearisation at a plain forward push (valid). */
static void default_push_linear(sparky_linear *lin) {
  sparky_params p;
  default_params(&p);
  sparky_model m;
  sparky_model_init(&m, &p);
  sparky_input in = {R(1.2), R(0.05), R(0.0)};
  ck_assert_uint_eq(sparky_model_linearize(&m, &in, SPARKY_DIR_FORWARD, SPARKY_MODE_PUSH, lin), 0u);
}

START_TEST(test_linear_bad_torque) {
  sparky_linear lin;
  default_push_linear(&lin);
  const double bad[] = {NAN, INFINITY, -INFINITY, 2e6, -2e6};
  for (unsigned i = 0; i < sizeof bad / sizeof bad[0]; ++i) {
    sparky_state st, zero;
    uint32_t f = sparky_linear_evaluate(&lin, R(bad[i]), &st);
    ck_assert_msg(f & SPARKY_FLAG_INPUT, "torque %g not flagged", bad[i]);
    ck_assert(state_all_finite(&st));
    sparky_linear_evaluate(&lin, R(0.0), &zero);
    ck_assert(same_real(st.a_mps2, zero.a_mps2)); /* evaluated at 0 instead */
    sparky_real T = R(1.0);
    ck_assert(sparky_linear_inverse(&lin, R(bad[i]), &T) & SPARKY_FLAG_INPUT);
    ck_assert(T == R(0.0));
  }
}
END_TEST

/* The inverse of a linearisation whose torque has (practically) no effect
 * on a, moving: flagged ILL_POSED and 0, not a torque beyond any valid
 * value; and one whose torque overflows: flagged NUMERIC and 0 (an
 * overflowed output is zeroed).  The coefficients are set by hand (any
 * sparky_linear is accepted). */
START_TEST(test_linear_inverse_singular) {
  sparky_linear lin;
  default_push_linear(&lin);
  ck_assert(lin.s == R(1.0));
  sparky_real T = R(1.0);
  ck_assert_uint_eq(sparky_linear_inverse(&lin, R(0.5), &T), 0u);
  ck_assert(T != R(0.0));
  const sparky_real gains[] = {R(0.0), R(-0.0), R(1e-30) * lin.gain_ref, R(-1e-30) * lin.gain_ref,
                               R(1e-20) * lin.gain_ref};
  for (size_t k = 0; k < sizeof gains / sizeof gains[0]; ++k) {
    sparky_linear x = lin;
    x.a.c1 = gains[k];
    T = R(1.0);
    uint32_t f = sparky_linear_inverse(&x, R(0.5), &T);
    ck_assert_msg(f & SPARKY_FLAG_ILL_POSED, "gain %g of the frictionless %g: flags 0x%x, T %g",
                  D(gains[k]), D(lin.gain_ref), f, D(T));
    ck_assert(T == R(0.0));
  }
  /* the threshold of sparky.h: |da/dT| <= 1e-6 of the frictionless gain */
  const struct {
    double k;
    int ill;
  } edge[] = {{0.5e-6, 1}, {-0.5e-6, 1}, {2e-6, 0}, {-2e-6, 0}};
  for (size_t k = 0; k < sizeof edge / sizeof edge[0]; ++k) {
    sparky_linear x = lin;
    x.a.c1 = R(edge[k].k) * lin.gain_ref;
    T = R(1.0);
    uint32_t f = sparky_linear_inverse(&x, R(0.5), &T);
    ck_assert_msg(((f & SPARKY_FLAG_ILL_POSED) != 0u) == edge[k].ill,
                  "gain %g of the frictionless: flags 0x%x", edge[k].k, f);
    ck_assert(edge[k].ill ? T == R(0.0) : T != R(0.0));
  }
  /* a finite gain, but (a - a0) / a1 beyond the format */
  sparky_linear x = lin;
#if SPARKY_REAL_IS_FLOAT
  x.a.c0 = R(-0.25) * FLT_MAX;
#else
  x.a.c0 = R(-0.25) * DBL_MAX;
#endif
  x.a.c1 = R(1e-3) * lin.gain_ref;
  T = R(1.0);
  uint32_t f = sparky_linear_inverse(&x, R(0.5), &T);
  ck_assert_msg(f & SPARKY_FLAG_NUMERIC, "overflowing torque: flags 0x%x, T %g", f, D(T));
  ck_assert(T == R(0.0));
}
END_TEST

/* The rounding tolerance of a margin, on the torque limit (margin T_max - |T|,
 * whose largest term is T_max or |T|): sparky_model_forward counts a margin
 * as violated below minus 64 machine epsilons of that term (sparky.h), and
 * sparky_forward does the same on the two terms of its affine form.  A
 * torque 256 epsilons beyond the limit is flagged TORQUE, one 16 epsilons
 * beyond is not (rounding). */
START_TEST(test_margin_tolerance_64_eps) {
#if SPARKY_REAL_IS_FLOAT
  const sparky_real eps = FLT_EPSILON;
#else
  const sparky_real eps = DBL_EPSILON;
#endif
  sparky_params p;
  default_params(&p);
  sparky_model m;
  ck_assert_uint_eq(sparky_model_init(&m, &p), 0u);
  const struct {
    sparky_real k;
    int flagged;
  } cases[] = {{R(256.0), 1}, {R(16.0), 0}, {R(1024.0), 1}, {R(4.0), 0}};
  for (size_t i = 0; i < sizeof cases / sizeof cases[0]; ++i) {
    for (int sign = -1; sign <= 1; sign += 2) {
      sparky_input in = {R(1.2), R(0.05),
                         R((double)sign) * p.T_max_Nm * (R(1.0) + cases[i].k * eps)};
      ck_assert(fabsl(L(in.torque_Nm)) > L(p.T_max_Nm));
      sparky_state st;
      uint32_t fm = sparky_model_forward(&m, &in, SPARKY_DIR_FORWARD, SPARKY_MODE_PUSH, &st);
      uint32_t ff = sparky_forward(&p, &in, SPARKY_DIR_FORWARD, SPARKY_MODE_PUSH, &st);
      ck_assert_msg(((fm & SPARKY_FLAG_TORQUE) != 0u) == cases[i].flagged,
                    "model_forward, T = %d (1 + %g eps) T_max: flags 0x%x", sign, D(cases[i].k),
                    fm);
      ck_assert_msg(((ff & SPARKY_FLAG_TORQUE) != 0u) == cases[i].flagged,
                    "forward, T = %d (1 + %g eps) T_max: flags 0x%x", sign, D(cases[i].k), ff);
    }
  }
}
END_TEST

/* sparky_model_forward against sparky_forward: outputs within rounding of
 * the force scale, flags equal except for margins within rounding of 0. */
START_TEST(test_model_forward_agrees) {
  rng r;
  rng_init(&r, 93);
  long n = 0, banded = 0;
  ld worst = 0.0L;
  for (int i = 0; i < SAMPLES(30000); ++i) {
    sparky_params p;
    sparky_input in;
    random_params(&r, &p);
    random_input(&r, &p, &in);
    sparky_direction dir = DIRS[i % 3];
    sparky_mode mode = (sparky_mode)((i / 3) % SPARKY_MODE_COUNT);
    sparky_model m;
    sparky_model_init(&m, &p);
    sparky_state a, b;
    uint32_t fa = sparky_forward(&p, &in, dir, mode, &a);
    uint32_t fb = sparky_model_forward(&m, &in, dir, mode, &b);
    ck_assert_uint_eq(fb, b.flags);
    ck_assert(state_all_finite(&b));
    ck_assert_uint_eq(fa & SPARKY_FLAGS_INVALID, fb & SPARKY_FLAGS_INVALID);
    if (fa & SPARKY_FLAGS_INVALID)
      continue;
    n++;
    ld F = force_scale(&p, &in, &a);
    ld Lsc = length_scale(&p);
    ld acc_scale = F / L(p.M_kg + 2 * p.m1_kg + p.m2_kg);
    ld d = fabsl(L(a.a_mps2) - L(b.a_mps2)) / acc_scale;
    const sparky_real fa_v[] = {a.N_x_N,
                                a.N_y_N,
                                a.F_Wx_N,
                                a.F_Wy_N,
                                a.F_Lx_N,
                                a.F_Ly_N,
                                a.F_Ox_N,
                                a.F_Oy_N,
                                a.margins.floor_N,
                                a.margins.contact_N,
                                a.margins.contact_dir_N,
                                a.margins.slip_N,
                                a.margins.stick_N};
    const sparky_real fb_v[] = {b.N_x_N,
                                b.N_y_N,
                                b.F_Wx_N,
                                b.F_Wy_N,
                                b.F_Lx_N,
                                b.F_Ly_N,
                                b.F_Ox_N,
                                b.F_Oy_N,
                                b.margins.floor_N,
                                b.margins.contact_N,
                                b.margins.contact_dir_N,
                                b.margins.slip_N,
                                b.margins.stick_N};
    for (unsigned k = 0; k < sizeof fa_v / sizeof fa_v[0]; ++k)
      d = fmaxl(d, fabsl(L(fa_v[k]) - L(fb_v[k])) / F);
    d = fmaxl(d, fabsl(L(a.margins.tip_front_Nm) - L(b.margins.tip_front_Nm)) / (F * Lsc));
    d = fmaxl(d, fabsl(L(a.margins.tip_back_Nm) - L(b.margins.tip_back_Nm)) / (F * Lsc));
    d = fmaxl(d, fabsl(L(a.margins.torque_Nm) - L(b.margins.torque_Nm)) / L(p.T_max_Nm));
    ck_assert(same_real(a.margins.geometry, b.margins.geometry));
    ck_assert(a.h_L_m == b.h_L_m);
    if (fabsl(L(a.F_Oy_N)) >
        1e-3L * F) { /* x_p = m_L / F_Oy: relative to the moment scale over F_Oy */
      d = fmaxl(d, fabsl(L(a.x_p_m) - L(b.x_p_m)) * fabsl(L(a.F_Oy_N)) / (F * Lsc));
    }
    ck_assert_msg(d <= AGREE_REL, "case %d: model_forward differs by %Lg of the scale", i, d);
    worst = fmaxl(worst, d);
    uint32_t diff = (fa ^ fb) & TORQUE_FLAGS;
    if (diff != 0u) {
      /* only a constraint whose margin is within rounding of 0 may differ */
      const sparky_real mg[] = {a.margins.floor_N,       a.margins.contact_N,
                                a.margins.contact_dir_N, a.margins.tip_front_Nm,
                                a.margins.tip_back_Nm,   a.margins.slip_N,
                                a.margins.torque_Nm,     a.margins.stick_N};
      const ld sc[] = {F, F, F, F * Lsc, F * Lsc, F, L(p.T_max_Nm), F};
      for (unsigned k = 0; k < 8; ++k) {
        if (diff & (1u << k)) {
          ck_assert_msg(fabsl(L(mg[k])) <= BAND_REL * sc[k],
                        "case %d: flag %s differs with margin %g", i, sparky_flag_name(1u << k),
                        D(mg[k]));
        }
      }
      banded++;
    }
  }
  printf("model forward (%s): %ld valid cases, worst difference %.3Lg of the scale (limit %.0Lg); "
         "%ld with a "
         "flag differing at a margin within rounding of 0\n",
         PRECISION_NAME, n, worst, AGREE_REL, banded);
  ck_assert_int_gt(n, SAMPLES(20000));
}
END_TEST

static sparky_real margin_of(const sparky_margins *g, unsigned k) {
  const sparky_real v[8] = {g->floor_N,     g->contact_N, g->contact_dir_N, g->tip_front_Nm,
                            g->tip_back_Nm, g->slip_N,    g->torque_Nm,     g->stick_N};
  return v[k];
}

/* flags, plus the bits of want whose margin is within rounding of 0 (the
 * documented exception: such a violation is too small to tell from rounding
 * at the scale of the forces involved). */
static uint32_t flagged_or_within_rounding(uint32_t flags, const sparky_state *st,
                                           const sparky_params *p, const sparky_input *in,
                                           uint32_t want) {
  ld F = force_scale(p, in, st);
  ld sc[8] = {F, F, F, F * length_scale(p), F * length_scale(p), F, L(p->T_max_Nm), F};
  for (unsigned k = 0; k < 8; ++k) {
    if ((want & (1u << k)) && !(flags & (1u << k)) &&
        fabsl(L(margin_of(&st->margins, k))) <= BAND_REL * sc[k]) {
      flags |= 1u << k;
      rounding_calls++;
    }
  }
  return flags;
}

/* Just outside the feasible range, model_forward flags the bounding
 * constraint (or its margin is within rounding of 0); inside it flags none. */
START_TEST(test_model_forward_range) {
  rng r;
  rng_init(&r, 94);
  long checked = 0;
  for (int i = 0; i < 6000; ++i) {
    sparky_params p;
    sparky_input in;
    random_params(&r, &p);
    random_input(&r, &p, &in);
    sparky_direction dir = DIRS[i % 3];
    sparky_mode mode = (sparky_mode)((i / 3) % SPARKY_MODE_COUNT);
    sparky_model m;
    sparky_model_init(&m, &p);
    sparky_linear lin;
    sparky_torque_interval rg;
    sparky_model_linearize(&m, &in, dir, mode, &lin);
    if (sparky_linear_torque_range(&lin, &rg) & SPARKY_FLAG_INFEASIBLE)
      continue;
    checked++;
    ld lo = L(rg.lo_Nm), hi = L(rg.hi_Nm), Tm = L(p.T_max_Nm);
    sparky_state st;
    for (int k = 1; k < 16; ++k) {
      in.torque_Nm = R((double)(lo + (hi - lo) * (ld)k / 16.0L));
      if (L(in.torque_Nm) <= lo || L(in.torque_Nm) >= hi)
        continue;
      uint32_t f = sparky_model_forward(&m, &in, dir, mode, &st);
      ck_assert_msg((f & TORQUE_FLAGS) == 0u, "case %d: T = %g inside [%Lg, %Lg] flagged 0x%x", i,
                    D(in.torque_Nm), lo, hi, f);
    }
    in.torque_Nm = R((double)(lo - STEP_REL * (fabsl(lo) + 1e-3L * Tm)));
    uint32_t flo = sparky_model_forward(&m, &in, dir, mode, &st), fhi;
    flo = flagged_or_within_rounding(flo, &st, &p, &in, rg.lo_bits);
    ck_assert_msg(flo & rg.lo_bits, "case %d: just below lo = %Lg: flags 0x%x, lo_bits 0x%x", i, lo,
                  flo, rg.lo_bits);
    in.torque_Nm = R((double)(hi + STEP_REL * (fabsl(hi) + 1e-3L * Tm)));
    fhi = sparky_model_forward(&m, &in, dir, mode, &st);
    fhi = flagged_or_within_rounding(fhi, &st, &p, &in, rg.hi_bits);
    ck_assert_msg(fhi & rg.hi_bits, "case %d: just above hi = %Lg: flags 0x%x, hi_bits 0x%x", i, hi,
                  fhi, rg.hi_bits);
  }
  printf("model forward range (%s): %ld feasible intervals checked inside and just outside; %ld "
         "bounds within "
         "rounding of 0 just outside (not flagged, margin below %.0Lg of the scale)\n",
         PRECISION_NAME, checked, rounding_calls, BAND_REL);
  ck_assert_int_lt(rounding_calls, checked / 20);
  ck_assert_int_gt(checked, 500);
}
END_TEST

/* Extreme and bad inputs: finite outputs, the same invalid flags as forward. */
START_TEST(test_model_forward_robust) {
  rng r;
  rng_init(&r, 95);
  long numeric = 0;
  for (int i = 0; i < 20000; ++i) {
    sparky_params p;
    sparky_input in;
    extreme_case(&r, &p, &in);
    if (i % 5 == 0)
      in.theta_rad = R(NAN);
    if (i % 11 == 0)
      in.torque_Nm = R(INFINITY);
    if (i % 13 == 0)
      in.phi_rad = R(1e9);
    sparky_direction dir = (sparky_direction)((int)rng_below(&r, 5) - 2);
    sparky_mode mode = (sparky_mode)((int)rng_below(&r, 5) - 1);
    sparky_model m;
    sparky_model_init(&m, &p);
    sparky_state a, b;
    uint32_t fa = sparky_forward(&p, &in, dir, mode, &a);
    uint32_t fb = sparky_model_forward(&m, &in, dir, mode, &b);
    ck_assert_msg(state_all_finite(&b), "case %d: model_forward output not finite (flags 0x%x)", i,
                  fb);
    const uint32_t same = SPARKY_FLAG_INPUT | SPARKY_FLAG_PARAMS | SPARKY_FLAG_GEOMETRY;
    ck_assert_uint_eq(fa & same, fb & same);
    if (fb & SPARKY_FLAG_NUMERIC) {
      numeric++;
      ck_assert(b.a_mps2 == R(0.0) && b.F_Ly_N == R(0.0) && b.margins.floor_N == R(0.0));
      /* "only the invalid flags are kept": no constraint bit of the overflowed numbers */
      ck_assert_msg((fb & ~(uint32_t)SPARKY_FLAGS_INVALID) == 0u,
                    "case %d: NUMERIC with flags 0x%x", i, fb);
    }
    int bad_in = (int)dir < -1 || (int)dir > 1 || (int)mode < 0 || (int)mode >= SPARKY_MODE_COUNT ||
                 isnan(D(in.theta_rad)) || isinf(D(in.torque_Nm)) || fabs(D(in.phi_rad)) > 4096.0;
    ck_assert_int_eq(bad_in, (fb & SPARKY_FLAG_INPUT) != 0u);
  }
  printf("model forward robust (%s): 20000 extreme or bad cases, all outputs finite, %ld NUMERIC\n",
         PRECISION_NAME, numeric);
}
END_TEST

/* ---- sparky_linear_evaluate_n: bit for bit sparky_linear_evaluate ---- */

#if SPARKY_REAL_IS_FLOAT
#define REAL_MAX_T 3.4028234663852886e38
#define REAL_TRUE_MIN 1.4e-45
#define REAL_MIN_NORMAL 1.1754943508222875e-38
#else
#define REAL_MAX_T 1.7976931348623157e308
#define REAL_TRUE_MIN 4.9406564584124654e-324
#define REAL_MIN_NORMAL 2.2250738585072014e-308
#endif

/* Torques that take every path of the evaluation: zeros of both signs, the
 * SPARKY_VALUE_MAX edges, beyond them, infinities, NaNs of both signs,
 * subnormals, the format's extremes, the torque limit's edges. */
static size_t special_torques(const sparky_params *p, sparky_real *t) {
  const sparky_real vmax = R(SPARKY_VALUE_MAX), tmax = p->T_max_Nm;
  const sparky_real list[] = {R(0.0),
                              R(-0.0),
                              R(1.0),
                              R(-1.0),
                              R(0.5),
                              vmax,
                              -vmax,
                              next_toward(vmax, R(0.0)),
                              next_toward(-vmax, R(0.0)),
                              next_toward(vmax, R(INFINITY)),
                              next_toward(-vmax, R(-INFINITY)),
                              R(2e6),
                              R(-2e6),
                              R(INFINITY),
                              R(-INFINITY),
                              R(NAN),
                              R(-NAN),
                              R(REAL_TRUE_MIN),
                              R(-REAL_TRUE_MIN),
                              R(REAL_MIN_NORMAL),
                              next_toward(R(REAL_MIN_NORMAL), R(0.0)),
                              R(REAL_MAX_T),
                              R(-REAL_MAX_T),
                              tmax,
                              -tmax,
                              next_toward(tmax, R(INFINITY)),
                              next_toward(-tmax, R(-INFINITY)),
                              R(1e5),
                              R(-3e5),
                              R(1e-30),
                              R(-1e-30)};
  memcpy(t, list, sizeof list);
  return sizeof list / sizeof list[0];
}

/* Every out[k] of one call against sparky_linear_evaluate at torque t[k]; the
 * return value against the OR of the flags; out[n] (a sentinel) untouched. */
static long evaluate_n_flagged[SPARKY_FLAG_COUNT]; /* states with each flag bit, over all checks */

/* Internal (lib/src/solve.h, linked from the static library): the function
 * by one path, 0 the single calls, 1 SSE2 lanes, 2 AVX2 lanes (a path the
 * build or the CPU lacks falls back; *used says which ran).  So that each
 * path is checked on a machine where the public function takes another. */
#if SPARKY_REAL_IS_FLOAT
#define sp_evaluate_n_path sp_f32_evaluate_n_path
#endif
uint32_t sp_evaluate_n_path(const sparky_linear *lin, const sparky_real *torque_Nm, size_t n,
                            sparky_state *out, int path, int *used);
static long evaluate_n_path_runs[3]; /* calls in which each path ran */

/* Every out[k] of one call, the public function's and each path's, against
 * sparky_linear_evaluate at torque t[k]; the return value against the OR of
 * the flags; out[n] (a sentinel) untouched. */
static void check_evaluate_n(const sparky_linear *lin, const sparky_real *t, size_t n,
                             const char *what, long *count) {
  enum { MAXN = 1100 };
  static sparky_state got[MAXN + 1], want[MAXN];
  if (n > MAXN)
    ck_abort_msg("%s: n %zu > %d", what, n, (int)MAXN);
  uint32_t expect = 0u;
  for (size_t k = 0; k < n; ++k) {
    memset(&want[k], 0xa5, sizeof want[k]);
    uint32_t f = sparky_linear_evaluate(lin, t[k], &want[k]);
    expect |= f;
    /* sparky.h: an overflow keeps only the invalid bits */
    if ((f & SPARKY_FLAG_NUMERIC) && (f & ~(uint32_t)SPARKY_FLAGS_INVALID) != 0u)
      ck_abort_msg("%s: torque %.9g: NUMERIC with constraint bits, flags 0x%x", what, D(t[k]), f);
    for (int b = 0; b < SPARKY_FLAG_COUNT; ++b)
      evaluate_n_flagged[b] += (f >> b) & 1u;
  }
  for (int path = -1; path <= 2; ++path) { /* -1: sparky_linear_evaluate_n itself */
    memset(got, 0xa5, (n + 1) * sizeof got[0]);
    sparky_state sentinel = got[n];
    int used = -1;
    uint32_t all = path < 0 ? sparky_linear_evaluate_n(lin, t, n, got)
                            : sp_evaluate_n_path(lin, t, n, got, path, &used);
    /* ck_abort_msg only on a failure: each ck_assert costs Check a write to
     * its pipe, and these are millions of comparisons. */
    if (path >= 0) {
      if (used < 0 || used > path)
        ck_abort_msg("%s: path %d ran as %d", what, path, used);
      evaluate_n_path_runs[used]++;
    }
    for (size_t k = 0; k < n; ++k) {
      if (!same_state(&got[k], &want[k]))
        ck_abort_msg(
            "%s: path %d, n %zu, k %zu, torque %.9g: evaluate_n differs (flags 0x%x, 0x%x)", what,
            path, n, k, D(t[k]), got[k].flags, want[k].flags);
    }
    if (all != expect)
      ck_abort_msg("%s: path %d, n %zu: returned 0x%x, the OR of the flags is 0x%x", what, path, n,
                   all, expect);
    if (memcmp(&got[n], &sentinel, sizeof sentinel) != 0)
      ck_abort_msg("%s: path %d, n %zu: wrote past out[n - 1]", what, path, n);
  }
  *count += (long)n;
}

/* The torque list at every start offset and for the lengths around every
 * lane count (1, 2 and 4 lanes), so each special value meets every lane. */
static void check_evaluate_n_all(const sparky_linear *lin, const sparky_real *t, size_t nt,
                                 const char *what, long *count) {
  static const size_t lens[] = {1, 2, 3, 4, 5, 6, 7, 8, 9, 11, 12, 13, 15, 16, 17};
  for (size_t off = 0; off < 4 && off < nt; ++off) {
    check_evaluate_n(lin, t + off, nt - off, what, count);
    for (size_t i = 0; i < sizeof lens / sizeof lens[0]; ++i) {
      if (off + lens[i] <= nt)
        check_evaluate_n(lin, t + off, lens[i], what, count);
    }
  }
}

START_TEST(test_linear_evaluate_n_identical) {
  rng r;
  rng_init(&r, 96);
  enum { NT = 96 };
  sparky_real t[NT];
  long count = 0;
  const long *flagged = evaluate_n_flagged;
  for (int i = 0; i < SAMPLES(2000); ++i) {
    sparky_params p;
    sparky_input in;
    random_params(&r, &p);
    random_input(&r, &p, &in);
    if (i % 5 == 1)
      extreme_case(&r, &p, &in);
    if (i % 11 == 2)
      in.theta_rad = R(rng_uniform(&r, -1e-3, 2e-3)); /* singular geometry */
    if (i % 13 == 3)
      in.theta_rad = R(3.14159265358979 - rng_uniform(&r, 0.0, 2e-3));
    if (i % 17 == 4)
      p.mu3 = R(rng_log_uniform(&r, 1.0, 1e3)); /* jamming: ill-posed */
    if (i % 19 == 5)
      *(&p.m1_kg + rng_below(&r, 15)) = R(NAN); /* invalid parameters */
    if (i % 23 == 6)
      in.phi_rad = R(INFINITY); /* invalid input: torque 0 */
    if (i % 29 == 7)
      in.torque_Nm = R(NAN);
    sparky_direction dir = DIRS[i % 3];
    sparky_mode mode = (sparky_mode)((i / 3) % SPARKY_MODE_COUNT);
    sparky_model m;
    sparky_model_init(&m, &p);
    sparky_linear lin;
    sparky_model_linearize(&m, &in, dir, mode, &lin);

    size_t nt = special_torques(&p, t);
    while (nt < NT) {
      double u = rng_uniform(&r, 0.0, 1.0);
      double T =
          u < 0.5 ? rng_uniform(&r, -1.5, 1.5) * D(p.T_max_Nm) : rng_log_uniform(&r, 1e-40, 1e6);
      t[nt++] = R(rng_below(&r, 2) ? T : -T);
    }
    check_evaluate_n_all(&lin, t, nt, "random linearisation", &count);

    /* Outputs that overflow at some torques and not at others (NUMERIC in
     * some lanes of a group only): the coefficients made huge. */
    if (i % 4 == 0) {
      sparky_linear big = lin;
      sparky_affine *aff[] = {&big.a,    &big.N_x,  &big.N_y,  &big.F_Wx, &big.F_Wy,
                              &big.F_Lx, &big.F_Ly, &big.F_Ox, &big.F_Oy, &big.tip_moment};
      const sparky_real huge = R(REAL_MAX_T * 1e-5);
      for (size_t a = 0; a < sizeof aff / sizeof aff[0]; ++a) {
        if (rng_below(&r, 3) == 0)
          aff[a]->c1 = rng_below(&r, 2) ? huge : -huge;
      }
      for (int c = 0; c < SPARKY_CONSTRAINT_COUNT; ++c) {
        if (rng_below(&r, 4) == 0)
          big.constraint[c].c1 = rng_below(&r, 2) ? huge : -huge;
      }
      check_evaluate_n_all(&big, t, nt, "huge coefficients", &count);
    }
    /* F_Oy around the centre of pressure's 1e-30 threshold, and a NaN
     * coefficient (not from sparky_linearize, but any struct is accepted). */
    if (i % 50 == 0) {
      sparky_linear tiny = lin;
      tiny.F_Oy.c0 = R(1e-30);
      tiny.F_Oy.c1 = R(1e-36);
      sparky_real tt[8] = {R(0.0), R(1.0), R(-1.0), R(1e6), R(-1e6), R(0.5), R(-0.5), R(2.0)};
      check_evaluate_n_all(&tiny, tt, 8, "F_Oy near 1e-30", &count);
      sparky_linear nan = lin;
      nan.constraint[rng_below(&r, SPARKY_CONSTRAINT_COUNT)].c0 = R(NAN);
      nan.F_Lx.c1 = R(-NAN);
      check_evaluate_n_all(&nan, t, nt, "NaN coefficient", &count);
    }
    /* Margins that are zeros of either sign (the stick constraints are, when
     * moving): min(-0, +0) is +0 and min(+0, -0) is -0, so the operand order
     * of each minimum shows. */
    if (i % 10 == 0) {
      sparky_linear zeros = lin;
      for (int c = 0; c < SPARKY_CONSTRAINT_COUNT; ++c) {
        zeros.constraint[c].c0 = rng_below(&r, 2) ? R(0.0) : R(-0.0);
        zeros.constraint[c].c1 = rng_below(&r, 2) ? R(0.0) : R(-0.0);
      }
      sparky_real tz[8] = {R(0.0), R(-0.0), R(1.0), R(-1.0), R(0.0), R(-1.0), R(-0.0), R(1.0)};
      check_evaluate_n_all(&zeros, tz, 8, "signed zero margins", &count);
    }
  }
  /* the cases reach every flag (INFEASIBLE is the range's, not a state's) */
  for (int b = 0; b < SPARKY_FLAG_COUNT; ++b) {
    if ((1u << b) == SPARKY_FLAG_INFEASIBLE)
      continue;
    ck_assert_msg(flagged[b] > 0, "no case raised flag bit %d", b);
  }
#if defined(__SSE2__)
  ck_assert_msg(evaluate_n_path_runs[1] > 0, "the SSE2 path never ran");
#endif
  printf("linear evaluate_n (%s): %ld states bit-identical to sparky_linear_evaluate (flags, "
         "return value) by the public function and each path (calls by single calls %ld, SSE2 %ld, "
         "AVX2 %ld; AVX2 only where the CPU has it); GEOMETRY %ld ILL_POSED %ld INPUT %ld "
         "PARAMS %ld NUMERIC %ld\n",
         PRECISION_NAME, count, evaluate_n_path_runs[0], evaluate_n_path_runs[1],
         evaluate_n_path_runs[2], flagged[8], flagged[9], flagged[10], flagged[11], flagged[12]);
}
END_TEST

/* An evaluation that overflows where a constraint is violated (hand-set
 * coefficients: the floor margin -inf and the torque margin negative at a
 * torque beyond T_max): NUMERIC and zeros, without the constraint bits
 * tested on the overflowed numbers; the same from each path of _n. */
START_TEST(test_numeric_drops_constraint_bits) {
  sparky_linear lin;
  default_push_linear(&lin);
  const sparky_real big = R(REAL_MAX_T * 0.75);
  lin.constraint[0].c0 = -big;
  lin.constraint[0].c1 = -big;
  sparky_state st;
  uint32_t f = sparky_linear_evaluate(&lin, R(1e3), &st);
  ck_assert_msg(f == SPARKY_FLAG_NUMERIC, "flags 0x%x", f);
  ck_assert(st.flags == f && st.margins.floor_N == R(0.0) && st.margins.torque_Nm == R(0.0));
  sparky_linear ok = lin;
  ok.constraint[0].c1 = R(0.0);
  const uint32_t both = SPARKY_FLAG_FLOOR | SPARKY_FLAG_TORQUE; /* without the overflow */
  ck_assert_uint_eq(sparky_linear_evaluate(&ok, R(1e3), &st) & (both | SPARKY_FLAG_NUMERIC), both);
  sparky_real t[9] = {R(1e3), R(-1e3), R(1.0), R(2.0), R(3.0), R(4.0), R(5.0), R(6.0), R(7.0)};
  sparky_state many[9];
  for (int path = 0; path <= 2; ++path) {
    int used;
    uint32_t all = sp_evaluate_n_path(&lin, t, 9, many, path, &used);
    ck_assert_msg(all == SPARKY_FLAG_NUMERIC, "path %d (ran %d): flags 0x%x", path, used, all);
  }
}
END_TEST

START_TEST(test_linear_evaluate_n_lengths) {
  sparky_linear lin;
  default_push_linear(&lin);
  /* n == 0: nothing read or written, NULL allowed, 0 returned */
  ck_assert_uint_eq(sparky_linear_evaluate_n(&lin, NULL, 0, NULL), 0u);
  static sparky_real t[1000];
  for (size_t k = 0; k < 1000; ++k)
    t[k] = R(-40.0 + 0.08 * (double)k);
  t[500] = R(NAN); /* one bad torque flags its own state only */
  long count = 0;
  static const size_t lens[] = {0,  1,  2,  3,  4,  5,  6,  7,  8,  9,  15,  16,
                                17, 23, 24, 25, 31, 32, 33, 63, 64, 65, 999, 1000};
  for (size_t i = 0; i < sizeof lens / sizeof lens[0]; ++i)
    check_evaluate_n(&lin, t, lens[i], "lengths", &count);
  static sparky_state st[1000];
  uint32_t all = sparky_linear_evaluate_n(&lin, t, 1000, st);
  ck_assert(all & SPARKY_FLAG_INPUT);
  ck_assert(st[500].flags & SPARKY_FLAG_INPUT);
  ck_assert(!(st[499].flags & SPARKY_FLAG_INPUT) && !(st[501].flags & SPARKY_FLAG_INPUT));
}
END_TEST

Suite *suite_model(void) {
  Suite *s = suite_create("model");
  TCase *tc = tcase_create("model");
  tcase_set_timeout(tc, 120);
  tcase_add_test(tc, test_model_init);
  tcase_add_test(tc, test_linear_same_as_params);
  tcase_add_test(tc, test_linear_bad_torque);
  tcase_add_test(tc, test_linear_inverse_singular);
  tcase_add_test(tc, test_numeric_drops_constraint_bits);
  tcase_add_test(tc, test_margin_tolerance_64_eps);
  tcase_add_test(tc, test_linear_evaluate_n_identical);
  tcase_add_test(tc, test_linear_evaluate_n_lengths);
  tcase_add_test(tc, test_model_forward_agrees);
  tcase_add_test(tc, test_model_forward_range);
  tcase_add_test(tc, test_model_forward_robust);
  suite_add_tcase(s, tc);
  return s;
}
