/* refvec.c - see refvec.h.  The case lists are fixed; do not reorder them
 * without regenerating (the expected file is regenerated on every build). */
#include "refvec.h"

#include <stddef.h>
#include <stdio.h>
#include <string.h>

#include "sparky/full.h"

typedef struct sink {
  refvec_emit_fn emit;
  void *ctx;
  unsigned count;
  const char *group;
  unsigned index;
} sink;

static uint32_t fbits(float x) {
  uint32_t u;
  memcpy(&u, &x, sizeof u);
  return u;
}

static float from_bits(uint32_t u) {
  float x;
  memcpy(&x, &u, sizeof x);
  return x;
}

static void putf(sink *s, const char *field, float x) {
  s->emit(s->ctx, s->group, s->index, field, fbits(x), 1);
  s->count++;
}

static void putu(sink *s, const char *field, uint32_t u) {
  s->emit(s->ctx, s->group, s->index, field, u, 0);
  s->count++;
}

static void put_state(sink *s, const sparky_state *st) {
  putf(s, "a", st->a_mps2);
  putf(s, "N_x", st->N_x_N);
  putf(s, "N_y", st->N_y_N);
  putf(s, "F_Wx", st->F_Wx_N);
  putf(s, "F_Wy", st->F_Wy_N);
  putf(s, "F_Lx", st->F_Lx_N);
  putf(s, "F_Ly", st->F_Ly_N);
  putf(s, "F_Ox", st->F_Ox_N);
  putf(s, "F_Oy", st->F_Oy_N);
  putf(s, "x_p", st->x_p_m);
  putf(s, "h_L", st->h_L_m);
  putf(s, "m.floor", st->margins.floor_N);
  putf(s, "m.contact", st->margins.contact_N);
  putf(s, "m.contact_dir", st->margins.contact_dir_N);
  putf(s, "m.tip_front", st->margins.tip_front_Nm);
  putf(s, "m.tip_back", st->margins.tip_back_Nm);
  putf(s, "m.slip", st->margins.slip_N);
  putf(s, "m.torque", st->margins.torque_Nm);
  putf(s, "m.stick", st->margins.stick_N);
  putf(s, "m.geometry", st->margins.geometry);
  putf(s, "m.wellposed", st->margins.wellposed);
  putu(s, "flags", st->flags);
}

static void put_range(sink *s, const sparky_torque_interval *r) {
  putf(s, "lo", r->lo_Nm);
  putf(s, "hi", r->hi_Nm);
  putu(s, "lo_bits", r->lo_bits);
  putu(s, "hi_bits", r->hi_bits);
  putu(s, "range_flags", r->flags);
}

static void put_affine(sink *s, const char *c0, const char *c1, const sparky_affine *a) {
  putf(s, c0, a->c0);
  putf(s, c1, a->c1);
}

/* Every field of a linearisation, the constraints by index. */
static void put_linear(sink *s, const sparky_linear *lin) {
  put_affine(s, "a.c0", "a.c1", &lin->a);
  put_affine(s, "N_x.c0", "N_x.c1", &lin->N_x);
  put_affine(s, "N_y.c0", "N_y.c1", &lin->N_y);
  put_affine(s, "F_Wx.c0", "F_Wx.c1", &lin->F_Wx);
  put_affine(s, "F_Wy.c0", "F_Wy.c1", &lin->F_Wy);
  put_affine(s, "F_Lx.c0", "F_Lx.c1", &lin->F_Lx);
  put_affine(s, "F_Ly.c0", "F_Ly.c1", &lin->F_Ly);
  put_affine(s, "F_Ox.c0", "F_Ox.c1", &lin->F_Ox);
  put_affine(s, "F_Oy.c0", "F_Oy.c1", &lin->F_Oy);
  put_affine(s, "tip.c0", "tip.c1", &lin->tip_moment);
  putf(s, "h_L", lin->h_L_m);
  putu(s, "flags", lin->flags);
  putf(s, "geometry", lin->geometry_margin);
  putf(s, "wellposed", lin->wellposed_margin);
  for (unsigned k = 0; k < (unsigned)SPARKY_CONSTRAINT_COUNT; ++k) {
    static const char *const c0_name[SPARKY_CONSTRAINT_COUNT] = {
        "con0.c0", "con1.c0", "con2.c0", "con3.c0", "con4.c0",  "con5.c0",
        "con6.c0", "con7.c0", "con8.c0", "con9.c0", "con10.c0", "con11.c0"};
    static const char *const c1_name[SPARKY_CONSTRAINT_COUNT] = {
        "con0.c1", "con1.c1", "con2.c1", "con3.c1", "con4.c1",  "con5.c1",
        "con6.c1", "con7.c1", "con8.c1", "con9.c1", "con10.c1", "con11.c1"};
    put_affine(s, c0_name[k], c1_name[k], &lin->constraint[k]);
  }
  putf(s, "gain_ref", lin->gain_ref);
  putf(s, "s", lin->s);
  putu(s, "mode", (uint32_t)lin->mode);
}

/* The model's derived fields (its parameters are the caller's or the
 * harmless set: p is emitted whole too). */
static void put_model(sink *s, const sparky_model *m) {
  const sparky_real *p = &m->p.m1_kg;
  static const char *const pname[15] = {"p.m1",  "p.m2",   "p.M",    "p.r1",    "p.r2",
                                        "p.l2",  "p.mu3",  "p.g",    "p.e_x",   "p.e_y",
                                        "p.l_L", "p.mu_w", "p.mu_L", "p.T_max", "p.eq6"};
  for (unsigned k = 0; k < 15u; ++k) {
    putf(s, pname[k], p[k]);
  }
  putu(s, "flags", m->flags);
  putu(s, "check_bits", m->check_bits);
  putf(s, "K", m->K_kg);
  putf(s, "Mt", m->Mt_kg);
  putf(s, "two_m1", m->two_m1_kg);
  putf(s, "Fg1", m->Fg1_N);
  putf(s, "Fg2", m->Fg2_N);
  putf(s, "FG", m->FG_N);
  putf(s, "inv_r1", m->inv_r1_pm);
  putf(s, "gain_ref", m->gain_ref);
  putf(s, "r2_Fg2", m->r2_Fg2_Nm);
  putf(s, "r2_m2_eq6", m->r2_m2_eq6);
  putf(s, "half_ex", m->half_ex_m);
  putf(s, "half_ey", m->half_ey_m);
}

/* Inputs: ordinary values, the edges of each domain, and every class of
 * bad input (NaN, infinities, singular geometry, beyond the trig domain). */
static const uint32_t trig_x_bits[] = {
    0x00000000u, /* 0 */
    0x80000000u, /* -0 */
    0x00000001u, /* smallest subnormal */
    0x0DA24260u, /* 1e-30 */
    0x3DCCCCCDu, /* 0.1 */
    0xBDCCCCCDu, /* -0.1 */
    0x3F000000u, /* 0.5 */
    0x3F490FDBu, /* pi/4 */
    0x3F800000u, /* 1 */
    0x3FC90FDBu, /* pi/2 */
    0x40000000u, /* 2 */
    0x40490FDBu, /* pi */
    0xC0490FDBu, /* -pi */
    0x40800000u, /* 4 */
    0x40C90FDBu, /* 2 pi */
    0x41200000u, /* 10 */
    0xC1200000u, /* -10 */
    0x42C80000u, /* 100 */
    0x447A0000u, /* 1000 */
    0x457FF000u, /* 4095 */
    0x45800000u, /* 4096: domain edge */
    0xC5800000u, /* -4096 */
    0x45800800u, /* 4096.5: outside */
    0x49742400u, /* 1e6 */
    0x7F800000u, /* +inf */
    0xFF800000u, /* -inf */
    0x7FC00000u, /* NaN */
    0xFFC00001u, /* negative NaN with payload */
};

static const float theta_list[] = {0.3f, 0.8f,  1.2f,    1.5707964f, 2.5f,
                                   0.0f, 1e-4f, 3.1415f, 5000.0f};
static const float phi_list[] = {0.0f, 0.1f, -0.2f};
static const float torque_list[] = {-40.0f, -5.0f, 0.0f, 3.0f, 12.0f, 35.0f, 0.5f};
static const int dir_list[] = {-1, 0, 1};
static const int mode_list[] = {0, 1, 2};
static const float accel_list[] = {-3.0f, -0.5f, 0.0f, 0.25f, 1.0f, 4.0f};

#define N(a) (sizeof(a) / sizeof((a)[0]))

/* Case i of a 63-long sweep: co-prime strides through each list. */
static void sweep_input(unsigned i, sparky_input *in, sparky_direction *dir, sparky_mode *mode) {
  in->theta_rad = theta_list[i % N(theta_list)];
  in->phi_rad = phi_list[(i / 3u) % N(phi_list)];
  in->torque_Nm = torque_list[i % N(torque_list)];
  *dir = (sparky_direction)dir_list[(i / 2u) % N(dir_list)];
  *mode = (sparky_mode)mode_list[(i / 7u) % N(mode_list)];
}

#define SWEEP 63u

/* Special inputs appended after the sweep: NaN, infinite, huge, bad enums,
 * bad parameters. */
typedef struct special {
  float theta, phi, torque;
  int dir, mode;
  int bad_params; /* 0 none, 1 NaN mass, 2 negative friction, 3 l_L off the face,
                     4 valid but extreme: the linearisation overflows in float */
} special;

static const special specials[] = {
    {0x1p0f, 0.0f, 5.0f, 1, 0, 0},
    {0.9f, 0.0f, 5.0f, 1, 0, 1},
    {0.9f, 0.0f, 5.0f, -1, 2, 2},
    {0.9f, 0.0f, 5.0f, 0, 1, 3},
    {0.9f, 0.0f, 5.0f, 2, 0, 0},   /* direction out of range */
    {0.9f, 0.0f, 5.0f, 1, 7, 0},   /* mode out of range */
    {0.9f, 0.0f, 2e6f, 1, 0, 0},   /* torque beyond SPARKY_VALUE_MAX */
    {-0.4f, 0.3f, 10.0f, 1, 1, 0}, /* contact behind the axle */
    {1.1f, 0.05f, 0.0f, 1, 0, 0},  /* torque +inf, acceleration NaN (special_input) */
    {1.1f, 0.05f, 0.0f, -1, 2, 0}, /* torque NaN, acceleration -inf (special_input) */
    {0x1.0a8086p+0f, -0x1.f118f4p-2f, 1e6f, -1, 0, 4}, /* coefficients overflow: zeroed, NUMERIC */
};

static sparky_params bad_params(const sparky_params *p, int kind) {
  sparky_params q = *p;
  if (kind == 1) {
    q.M_kg = from_bits(0x7FC00000u);
  } else if (kind == 2) {
    q.mu3 = -0.1f;
  } else if (kind == 3) {
    q.l_L_m = q.e_y_m;
  } else if (kind == 4) {
    /* found by a random search over valid sets: heavy, long, slippery */
    const sparky_params x = {
        0x1.b257eep+12f, 0x1.01c0f6p+12f, 0x1.0b2c3ap-2f,  0x1.915fe2p+13f, 0x1.3d9b92p+16f,
        0x1.d74642p-9f,  0x1.e306cap+17f, 0x1.3d493ep+17f, 0x1.6430bep+18f, 0x1.6e259cp+8f,
        0x1.6e259cp+6f,  0x1.1a0104p+1f,  0x1.f842cep+17f, 0x1.88acb6p-3f,  -1.0f};
    q = x;
  }
  return q;
}

static void special_input(unsigned k, const sparky_params *p, sparky_params *q, sparky_input *in,
                          sparky_direction *dir, sparky_mode *mode, float *accel) {
  const special *sp = &specials[k];
  in->theta_rad = sp->theta;
  in->phi_rad = sp->phi;
  in->torque_Nm = sp->torque;
  *dir = (sparky_direction)sp->dir;
  *mode = (sparky_mode)sp->mode;
  *q = bad_params(p, sp->bad_params);
  if (k == 0u) {
    in->theta_rad = from_bits(0x7FC00000u); /* NaN angle */
  } else if (k == 8u) {
    in->torque_Nm = from_bits(0x7F800000u); /* +inf */
    *accel = from_bits(0x7FC00000u);        /* NaN */
  } else if (k == 9u) {
    in->torque_Nm = from_bits(0xFFC00001u); /* negative NaN */
    *accel = from_bits(0xFF800000u);        /* -inf */
  }
}

/* Every real output of the full model up to its margins (the fields are
 * all float, without padding), then the bit sets. */
static void put_full(sink *s, const sparky_full_result *r) {
  const float *v = (const float *)(const void *)r;
  const size_t n = offsetof(sparky_full_result, applies) / sizeof(float);
  for (size_t k = 0; k < n; ++k) {
    char field[16];
    (void)snprintf(field, sizeof field, "out%u", (unsigned)k);
    putf(s, field, v[k]);
  }
  putu(s, "applies", r->applies);
  putu(s, "flags", r->flags);
}

/* The full model: every mode of every contact (and invalid ones) over the
 * sweep's angles (singular and beyond the trig domain among them) and
 * torques, from the source's pose with small velocities. */
static void run_full(sink *s, const sparky_params *p) {
  /* static: the result's matrices would exceed the self-test's stack limit */
  static sparky_full_result r;
  static sparky_full_model m;
  sparky_body_params b;
  sparky_body_params_default(p, &b);
  s->group = "full_model_init";
  s->index = 0u;
  putu(s, "ret", sparky_full_model_init(&m, p, &b));
  for (unsigned i = 0; i < 24u; ++i) {
    const float theta = theta_list[i % N(theta_list)], phi = phi_list[i % N(phi_list)];
    float st, ct;
    sparky_sincos(theta, &st, &ct);
    sparky_full_state x = {0.1f,
                           phi,
                           p->l2_m * st + 0.5f * p->e_x_m,
                           0.5f * p->e_y_m,
                           0.02f * (float)((int)(i % 5u) - 2),
                           0.3f,
                           0.2f,
                           -0.3f,
                           0.2f,
                           0.01f,
                           0.1f,
                           2.0f};
    const sparky_full_input in = {torque_list[i % N(torque_list)], theta - phi};
    const sparky_full_mode mode = {(int32_t)(i % 3u) - 1, (int32_t)(i % 5u) - 1,
                                   (int32_t)(i / 3u % 3u) - 1, (int32_t)(i / 2u % 4u) - 1};
    s->index = i;
    s->group = "full_evaluate";
    putu(s, "ret", sparky_full_evaluate(&m, &x, &mode, &in, &r));
    put_full(s, &r);
    sparky_full_state after;
    s->group = "full_impulse";
    putu(s, "ret", sparky_full_impulse(&m, &x, &mode, &in, &after, &r));
    put_full(s, &r);
    const float *a = (const float *)(const void *)&after;
    for (size_t k = 0; k < sizeof after / sizeof(float); ++k) {
      char field[16];
      (void)snprintf(field, sizeof field, "after%u", (unsigned)k);
      putf(s, field, a[k]);
    }
    s->group = "full_energy";
    putf(s, "energy", sparky_full_energy(&m, &x));
  }
}

unsigned refvec_run(const sparky_params *p, refvec_emit_fn emit, void *ctx) {
  sink s = {emit, ctx, 0u, "", 0u};

  s.group = "sincos";
  for (unsigned i = 0; i < N(trig_x_bits); ++i) {
    float sn, cs;
    s.index = i;
    sparky_sincos(from_bits(trig_x_bits[i]), &sn, &cs);
    putf(&s, "sin", sn);
    putf(&s, "cos", cs);
  }

  s.group = "params_check";
  for (unsigned k = 0; k < 4u; ++k) {
    sparky_params q = bad_params(p, (int)k);
    s.index = k;
    putu(&s, "bits", sparky_params_check(&q));
  }

  unsigned total = SWEEP + (unsigned)N(specials);
  for (unsigned i = 0; i < total; ++i) {
    sparky_input in;
    sparky_direction dir;
    sparky_mode mode;
    sparky_params q = *p;
    float accel = accel_list[i % N(accel_list)];
    if (i < SWEEP) {
      sweep_input(i, &in, &dir, &mode);
    } else {
      special_input(i - SWEEP, p, &q, &in, &dir, &mode, &accel);
    }

    sparky_state st;
    s.group = "forward";
    s.index = i;
    putu(&s, "ret", sparky_forward(&q, &in, dir, mode, &st));
    put_state(&s, &st);

    sparky_residual_report res;
    sparky_residuals(&q, &in, dir, &st, &res);
    s.group = "residuals";
    for (unsigned e = 0; e < 9u; ++e) {
      static const char *const eq_name[9] = {"eq1", "eq2", "eq3", "eq4", "eq5",
                                             "eq6", "eq7", "eq8", "eq9"};
      putf(&s, eq_name[e], res.eq[e]);
    }
    putf(&s, "friction", res.friction);
    putf(&s, "scale", res.force_scale_N);

    float T = 0.0f;
    s.group = "inverse";
    putu(&s, "ret", sparky_inverse(&q, &in, dir, accel, &T));
    putf(&s, "torque", T);

    sparky_torque_interval r;
    s.group = "torque_range";
    putu(&s, "ret", sparky_torque_range(&q, &in, dir, mode, &r));
    put_range(&s, &r);

    sparky_envelope_result env;
    s.group = "envelope";
    putu(&s, "ret", sparky_envelope(&q, &in, dir, mode, &env));
    putf(&s, "a", env.a_mps2);
    putf(&s, "torque", env.torque_Nm);
    putu(&s, "limit_bits", env.limit_bits);
    putu(&s, "flags", env.flags);
    put_range(&s, &env.range);
    put_state(&s, &env.state);

    s.group = "corner_tip_lift";
    putf(&s, "lift", sparky_corner_tip_lift(q.mu3, st.F_Oy_N, st.F_Lx_N, dir));

    /* The pre-validated model and the functions on one linearisation (the
     * firmware's tick): the same case, the same torque and acceleration. */
    sparky_model m;
    s.group = "model_init";
    putu(&s, "ret", sparky_model_init(&m, &q));
    put_model(&s, &m);

    s.group = "model_forward";
    putu(&s, "ret", sparky_model_forward(&m, &in, dir, mode, &st));
    put_state(&s, &st);

    sparky_linear lin;
    s.group = "model_linearize";
    putu(&s, "ret", sparky_model_linearize(&m, &in, dir, mode, &lin));
    put_linear(&s, &lin);

    s.group = "linear_evaluate";
    putu(&s, "ret", sparky_linear_evaluate(&lin, in.torque_Nm, &st));
    put_state(&s, &st);

    s.group = "linear_torque_range";
    putu(&s, "ret", sparky_linear_torque_range(&lin, &r));
    put_range(&s, &r);

    s.group = "linear_inverse";
    putu(&s, "ret", sparky_linear_inverse(&lin, accel, &T));
    putf(&s, "torque", T);

    s.group = "linear_envelope";
    putu(&s, "ret", sparky_linear_envelope(&lin, &env));
    putf(&s, "a", env.a_mps2);
    putf(&s, "torque", env.torque_Nm);
    putu(&s, "limit_bits", env.limit_bits);
    putu(&s, "flags", env.flags);
    put_range(&s, &env.range);
    put_state(&s, &env.state);
  }

  /* An overflow in the evaluation itself (finite coefficients): a centre of
   * pressure m_L / F_Oy beyond the format's range.  Every output zeroed,
   * NUMERIC set, by the predicated moves of sp_evaluate on the MCU. */
  {
    sparky_input in = {theta_list[0], phi_list[0], 0.0f};
    sparky_linear lin;
    sparky_state st;
    (void)sparky_linearize(p, &in, SPARKY_DIR_FORWARD, SPARKY_MODE_PUSH, &lin);
    lin.F_Oy.c0 = 1e-29f;
    lin.F_Oy.c1 = 0.0f;
    lin.tip_moment.c0 = 1e20f;
    s.group = "evaluate_overflow";
    s.index = 0u;
    putu(&s, "ret", sparky_linear_evaluate(&lin, 1.0f, &st));
    put_state(&s, &st);
    /* no floor reaction (|F_Oy| at or below 1e-30): x_p is 0, not m_L / F_Oy */
    static const float no_floor[3] = {1e-31f, -1e-30f, 0.0f};
    for (unsigned k = 0; k < 3u; ++k) {
      lin.F_Oy.c0 = no_floor[k];
      s.index = 1u + k;
      putu(&s, "ret", sparky_linear_evaluate(&lin, 1.0f, &st));
      put_state(&s, &st);
    }
  }

  s.group = "push_pull";
  for (unsigned i = 0; i < 9u; ++i) {
    sparky_input in = {theta_list[i], phi_list[i % N(phi_list)], 0.0f};
    sparky_strategy_comparison cmp;
    s.index = i;
    putu(&s, "ret", sparky_push_pull(p, &in, &cmp));
    for (unsigned m = 0; m < (unsigned)SPARKY_MODE_COUNT; ++m) {
      static const char *const gain_name[3] = {"gain.push", "gain.lift_push", "gain.lift_pull"};
      static const char *const torque_name[3] = {"T.push", "T.lift_push", "T.lift_pull"};
      putf(&s, gain_name[m], cmp.gain_mps2[m]);
      putf(&s, torque_name[m], cmp.env[m].torque_Nm);
    }
    putu(&s, "feasible", cmp.feasible_mask);
    putu(&s, "winner", (uint32_t)cmp.winner);
  }
  run_full(&s, p);
  return s.count;
}
