/*
 * _kernels.c - the array loops of the sparky extension over libsparky, in
 * one precision: compiled once as is (libsparky, double) and once from
 * _kernels_f32.c with SPARKY_SINGLE (libsparky_f32, float).  No Python here:
 * the module (_core.c) calls these with the GIL released.
 *
 * Every loop takes n inputs in contiguous arrays of sparky_real and writes
 * n rows of a struct declared here; the module builds the numpy dtype of
 * each row from the field tables below (offsetof, so nothing is guessed).
 * Where an evaluation is invalid (SPARKY_FLAGS_INVALID) its result fields
 * are NaN and only the invalid flags are kept, as `sparky-dyn sweep
 * --format npy` writes them: the library's finite stand-in numbers carry no
 * meaning and must not pass for results.
 */
#include "_kernels.h"

#include <math.h>
#include <string.h>

#include "sparky/sparky.h"

/* Inputs sharing theta and phi with the previous one share its
 * linearisation; at most this many torques are evaluated per call of
 * sparky_linear_evaluate_n (the block lives on the stack, small enough that
 * the states stay in the first-level cache until copied into the rows). */
#define KBLOCK 64

typedef struct state_row {
  sparky_real a, N_x, N_y, F_Wx, F_Wy, F_Lx, F_Ly, F_Ox, F_Oy, x_p, h_L;
  uint32_t flag_bits;
  uint8_t feasible;
  uint8_t reserved[3]; /* written 0: no field (the padding before margin) */
  sparky_real margin[10];
} state_row;

typedef struct inverse_row {
  sparky_real torque;
  state_row st;
} inverse_row;

/* No padding but reserved: every byte of a row is one its loop writes. */
_Static_assert(offsetof(state_row, margin) == offsetof(state_row, reserved) + 3 &&
                   sizeof(state_row) == offsetof(state_row, margin) + 10 * sizeof(sparky_real),
               "state_row: padding other than reserved");
_Static_assert(offsetof(inverse_row, st) == sizeof(sparky_real) &&
                   sizeof(inverse_row) == sizeof(sparky_real) + sizeof(state_row),
               "inverse_row: padding");

typedef struct range_row {
  sparky_real torque_lo, torque_hi;
  uint32_t lo_bits, hi_bits, flag_bits;
  uint8_t feasible;
} range_row;

typedef struct envelope_row {
  sparky_real a_best, torque;
  uint8_t feasible;
  sparky_real torque_lo, torque_hi;
  uint32_t limit_bits, flag_bits;
} envelope_row;

typedef struct strategy_cols {
  sparky_real gain, torque;
  uint8_t feasible;
  uint32_t limit_bits;
} strategy_cols;

typedef struct push_pull_row {
  strategy_cols s[SPARKY_MODE_COUNT];
  int32_t winner_index, least_bad_index;
  uint32_t flag_bits;
} push_pull_row;

typedef struct residual_row {
  sparky_real eq[9];
  sparky_real friction, force_scale;
} residual_row;

#define F(type, field, kind)                                                                       \
  { #field, kind, offsetof(type, field) }
#define FN(name, type, field, kind)                                                                \
  { name, kind, offsetof(type, field) }

static const kfield state_fields[] = {F(state_row, a, 'f'),
                                      F(state_row, N_x, 'f'),
                                      F(state_row, N_y, 'f'),
                                      F(state_row, F_Wx, 'f'),
                                      F(state_row, F_Wy, 'f'),
                                      F(state_row, F_Lx, 'f'),
                                      F(state_row, F_Ly, 'f'),
                                      F(state_row, F_Ox, 'f'),
                                      F(state_row, F_Oy, 'f'),
                                      F(state_row, x_p, 'f'),
                                      F(state_row, h_L, 'f'),
                                      F(state_row, flag_bits, 'u'),
                                      F(state_row, feasible, 'b'),
                                      FN("margin_floor", state_row, margin[0], 'f'),
                                      FN("margin_contact", state_row, margin[1], 'f'),
                                      FN("margin_contact_dir", state_row, margin[2], 'f'),
                                      FN("margin_tip_front", state_row, margin[3], 'f'),
                                      FN("margin_tip_back", state_row, margin[4], 'f'),
                                      FN("margin_slip", state_row, margin[5], 'f'),
                                      FN("margin_torque", state_row, margin[6], 'f'),
                                      FN("margin_stick", state_row, margin[7], 'f'),
                                      FN("margin_geometry", state_row, margin[8], 'f'),
                                      FN("margin_wellposed", state_row, margin[9], 'f'),
                                      {NULL, 0, 0}};

static const kfield range_fields[] = {F(range_row, torque_lo, 'f'),
                                      F(range_row, torque_hi, 'f'),
                                      F(range_row, lo_bits, 'u'),
                                      F(range_row, hi_bits, 'u'),
                                      F(range_row, flag_bits, 'u'),
                                      F(range_row, feasible, 'b'),
                                      {NULL, 0, 0}};

static const kfield envelope_fields[] = {
    F(envelope_row, a_best, 'f'),    F(envelope_row, torque, 'f'),
    F(envelope_row, feasible, 'b'),  F(envelope_row, torque_lo, 'f'),
    F(envelope_row, torque_hi, 'f'), F(envelope_row, limit_bits, 'u'),
    F(envelope_row, flag_bits, 'u'), {NULL, 0, 0}};

#define PP(m, sname)                                                                               \
  FN("gain_" sname, push_pull_row, s[m].gain, 'f'),                                                \
      FN("feasible_" sname, push_pull_row, s[m].feasible, 'b'),                                    \
      FN("torque_" sname, push_pull_row, s[m].torque, 'f'),                                        \
      FN("limit_bits_" sname, push_pull_row, s[m].limit_bits, 'u')
static const kfield push_pull_fields[] = {PP(0, "push"),
                                          PP(1, "lift_push"),
                                          PP(2, "lift_pull"),
                                          F(push_pull_row, winner_index, 'i'),
                                          F(push_pull_row, least_bad_index, 'i'),
                                          F(push_pull_row, flag_bits, 'u'),
                                          {NULL, 0, 0}};

static const kfield residual_fields[] = {
    FN("eq1", residual_row, eq[0], 'f'), FN("eq2", residual_row, eq[1], 'f'),
    FN("eq3", residual_row, eq[2], 'f'), FN("eq4", residual_row, eq[3], 'f'),
    FN("eq5", residual_row, eq[4], 'f'), FN("eq6", residual_row, eq[5], 'f'),
    FN("eq7", residual_row, eq[6], 'f'), FN("eq8", residual_row, eq[7], 'f'),
    FN("eq9", residual_row, eq[8], 'f'), F(residual_row, friction, 'f'),
    F(residual_row, force_scale, 'f'),   {NULL, 0, 0}};

const kfield *KNAME(fields)(int kind, size_t *itemsize) {
  switch (kind) {
  case KIND_STATE: *itemsize = sizeof(state_row); return state_fields;
  case KIND_RANGE: *itemsize = sizeof(range_row); return range_fields;
  case KIND_ENVELOPE: *itemsize = sizeof(envelope_row); return envelope_fields;
  case KIND_PUSH_PULL: *itemsize = sizeof(push_pull_row); return push_pull_fields;
  case KIND_RESIDUALS: *itemsize = sizeof(residual_row); return residual_fields;
  default: *itemsize = 0; return NULL;
  }
}

size_t KNAME(inverse_torque_offset)(void) { return offsetof(inverse_row, torque); }
size_t KNAME(inverse_state_offset)(void) { return offsetof(inverse_row, st); }
size_t KNAME(inverse_itemsize)(void) { return sizeof(inverse_row); }

size_t KNAME(model_size)(void) { return sizeof(sparky_model); }
size_t KNAME(real_size)(void) { return sizeof(sparky_real); }

static void params_from(const double v[KPARAM_COUNT], sparky_params *p) {
  sparky_real *f[KPARAM_COUNT] = {&p->m1_kg, &p->m2_kg, &p->M_kg,   &p->r1_m,     &p->r2_m,
                                  &p->l2_m,  &p->mu3,   &p->g_mps2, &p->e_x_m,    &p->e_y_m,
                                  &p->l_L_m, &p->mu_w,  &p->mu_L,   &p->T_max_Nm, &p->eq6_inertia};
  for (size_t i = 0; i < KPARAM_COUNT; ++i)
    *f[i] = (sparky_real)v[i];
}

uint32_t KNAME(model_init)(void *model, const double v[KPARAM_COUNT], int *first_error) {
  sparky_params p;
  params_from(v, &p);
  uint32_t bits = sparky_model_init((sparky_model *)model, &p);
  *first_error = (int)sparky_params_first_error(bits);
  return bits;
}

const char *KNAME(error_name)(int code) { return sparky_error_name((sparky_error)code); }
const char *KNAME(flag_name)(uint32_t bit) { return sparky_flag_name(bit); }
const char *KNAME(mode_name)(int mode) { return sparky_mode_name((sparky_mode)mode); }

static const sparky_real knan = (sparky_real)NAN;

/* The real at byte offset k * stride of p (stride 0: a broadcast value). */
static sparky_real real_at(const char *p, ptrdiff_t stride, size_t k) {
  return *(const sparky_real *)(const void *)(p + (ptrdiff_t)k * stride);
}

static void *row_at(char *rows, ptrdiff_t stride, size_t k) { return rows + (ptrdiff_t)k * stride; }

/* Every byte of the row is written, padding included, so that the result
 * array needs no zero-fill of its own and equal results are equal bytes.
 * The row's value and margin blocks have sparky_state's order (a .. h_L,
 * then sparky_margins), so each is one copy. */
static void state_to_row(const sparky_state *st, state_row *r) {
  _Static_assert(offsetof(sparky_state, h_L_m) == (KSTATE_COUNT - 1) * sizeof(sparky_real) &&
                     offsetof(state_row, h_L) == (KSTATE_COUNT - 1) * sizeof(sparky_real),
                 "a .. h_L: eleven reals in both");
  _Static_assert(sizeof r->margin == sizeof st->margins, "margins: ten reals");
  if ((st->flags & SPARKY_FLAGS_INVALID) != 0u) {
    sparky_real *v = &r->a;
    for (int i = 0; i < KSTATE_COUNT; ++i)
      v[i] = knan;
    for (int i = 0; i < 10; ++i)
      r->margin[i] = knan;
    r->flag_bits = st->flags & SPARKY_FLAGS_INVALID;
  } else {
    memcpy(&r->a, &st->a_mps2, KSTATE_COUNT * sizeof(sparky_real));
    memcpy(r->margin, &st->margins, sizeof r->margin);
    r->flag_bits = st->flags;
  }
  r->feasible = st->flags == 0u ? 1u : 0u;
  memset(r->reserved, 0, sizeof r->reserved);
}

/* The input at k with a torque of 0 (the linearisation checks it too). */
static sparky_input angles_at(const char *const data[], const ptrdiff_t stride[], size_t k) {
  sparky_input in = {real_at(data[0], stride[0], k), real_at(data[1], stride[1], k), 0.0};
  return in;
}

/* How many points from k (at most KBLOCK) share the angles of point k, so
 * share its linearisation.  A NaN angle shares with nothing. */
static size_t same_angles_run(const char *const data[], const ptrdiff_t stride[], size_t k,
                              size_t n) {
  size_t most = n - k < KBLOCK ? n - k : KBLOCK;
  if (stride[0] == 0 && stride[1] == 0)
    return most;
  const sparky_real t = real_at(data[0], stride[0], k), p = real_at(data[1], stride[1], k);
  size_t run = 1;
  while (run < most && real_at(data[0], stride[0], k + run) == t &&
         real_at(data[1], stride[1], k + run) == p)
    ++run;
  return run;
}

/* The run of third inputs from k as a contiguous array: in place when they
 * are, else gathered into buf. */
static const sparky_real *run_values(const char *p, ptrdiff_t stride, size_t k, size_t run,
                                     sparky_real buf[KBLOCK]) {
  if (stride == (ptrdiff_t)sizeof(sparky_real))
    return (const sparky_real *)(const void *)(p + (ptrdiff_t)k * stride);
  for (size_t j = 0; j < run; ++j)
    buf[j] = real_at(p, stride, k + j);
  return buf;
}

/* Whether point k needs a linearisation of its own: the first point, or
 * angles that differ from the previous point's (a run ended at KBLOCK with
 * the same angles keeps the linearisation, which is a pure function of
 * them). */
static int new_angles(const char *const data[], const ptrdiff_t stride[], size_t k) {
  if (k == 0)
    return 1;
  if (stride[0] == 0 && stride[1] == 0)
    return 0;
  return !(real_at(data[0], stride[0], k) == real_at(data[0], stride[0], k - 1) &&
           real_at(data[1], stride[1], k) == real_at(data[1], stride[1], k - 1));
}

uint32_t KNAME(forward)(const void *model, char *const data[], const ptrdiff_t stride[], size_t n,
                        int dir, int mode) {

  const sparky_model *m = model;
  sparky_state st[KBLOCK];
  sparky_real buf[KBLOCK];
  sparky_linear lin;
  uint32_t all = 0u;
  size_t k = 0;
  while (k < n) {
    if (new_angles((const char *const *)data, stride, k)) {
      sparky_input in = angles_at((const char *const *)data, stride, k);
      (void)sparky_model_linearize(m, &in, (sparky_direction)dir, (sparky_mode)mode, &lin);
    }
    size_t run = same_angles_run((const char *const *)data, stride, k, n);
    all |= sparky_linear_evaluate_n(&lin, run_values(data[2], stride[2], k, run, buf), run, st);
    for (size_t j = 0; j < run; ++j)
      state_to_row(&st[j], row_at(data[3], stride[3], k + j));
    k += run;
  }
  return all;
}

uint32_t KNAME(inverse)(const void *model, char *const data[], const ptrdiff_t stride[], size_t n,
                        int dir, int mode) {
  const sparky_model *m = model;
  sparky_state st[KBLOCK];
  sparky_real torque[KBLOCK];
  uint32_t inv[KBLOCK];
  sparky_linear lin;
  uint32_t all = 0u;
  size_t k = 0;
  while (k < n) {
    if (new_angles((const char *const *)data, stride, k)) {
      sparky_input in = angles_at((const char *const *)data, stride, k);
      (void)sparky_model_linearize(m, &in, (sparky_direction)dir, (sparky_mode)mode, &lin);
    }
    size_t run = same_angles_run((const char *const *)data, stride, k, n);
    for (size_t j = 0; j < run; ++j) {
      torque[j] = 0.0;
      inv[j] = sparky_linear_inverse(&lin, real_at(data[2], stride[2], k + j), &torque[j]);
    }
    (void)sparky_linear_evaluate_n(&lin, torque, run, st);
    for (size_t j = 0; j < run; ++j) {
      inverse_row *row = row_at(data[3], stride[3], k + j);
      /* no torque gives a: the evaluation at the stand-in 0 is no answer */
      uint32_t bad = (inv[j] | st[j].flags) & SPARKY_FLAGS_INVALID;
      if (bad != 0u)
        st[j].flags = bad;
      row->torque = bad != 0u ? knan : torque[j];
      state_to_row(&st[j], &row->st);
      all |= st[j].flags;
    }
    k += run;
  }
  return all;
}

static void range_to_row(const sparky_torque_interval *r, range_row *dst) {
  range_row row, *o = &row;
  memset(o, 0, sizeof row);
  const int invalid = (r->flags & SPARKY_FLAGS_INVALID) != 0u;
  o->torque_lo = invalid ? knan : r->lo_Nm;
  o->torque_hi = invalid ? knan : r->hi_Nm;
  o->lo_bits = r->lo_bits;
  o->hi_bits = r->hi_bits;
  o->flag_bits = r->flags;
  o->feasible = (r->flags & SPARKY_FLAG_INFEASIBLE) == 0u ? 1u : 0u;
  memcpy(dst, o, sizeof row);
}

uint32_t KNAME(torque_range)(const void *model, char *const data[], const ptrdiff_t stride[],
                             size_t n, int dir, int mode) {
  const sparky_model *m = model;
  uint32_t all = 0u;
  for (size_t k = 0; k < n; ++k) {
    sparky_input in = angles_at((const char *const *)data, stride, k);
    sparky_linear lin;
    sparky_torque_interval r;
    (void)sparky_model_linearize(m, &in, (sparky_direction)dir, (sparky_mode)mode, &lin);
    all |= sparky_linear_torque_range(&lin, &r);
    range_to_row(&r, row_at(data[2], stride[2], k));
  }
  return all;
}

static void envelope_to_row(const sparky_envelope_result *e, envelope_row *dst) {
  envelope_row row, *o = &row;
  memset(o, 0, sizeof row);
  const int invalid = (e->flags & SPARKY_FLAGS_INVALID) != 0u;
  const int feasible = (e->flags & SPARKY_FLAG_INFEASIBLE) == 0u;
  o->a_best = invalid ? knan : e->a_mps2;
  o->torque = invalid ? knan : e->torque_Nm;
  o->feasible = feasible ? 1u : 0u;
  o->torque_lo = invalid ? knan : e->range.lo_Nm;
  o->torque_hi = invalid ? knan : e->range.hi_Nm;
  o->limit_bits = e->limit_bits;
  o->flag_bits = e->flags;
  memcpy(dst, o, sizeof row);
}

uint32_t KNAME(envelope)(const void *model, char *const data[], const ptrdiff_t stride[], size_t n,
                         int dir, int mode) {
  const sparky_model *m = model;
  uint32_t all = 0u;
  for (size_t k = 0; k < n; ++k) {
    sparky_input in = angles_at((const char *const *)data, stride, k);
    sparky_linear lin;
    sparky_envelope_result e;
    (void)sparky_model_linearize(m, &in, (sparky_direction)dir, (sparky_mode)mode, &lin);
    all |= sparky_linear_envelope(&lin, &e);
    envelope_to_row(&e, row_at(data[2], stride[2], k));
  }
  return all;
}

uint32_t KNAME(push_pull)(const void *model, char *const data[], const ptrdiff_t stride[], size_t n,
                          int dir, int mode) {
  (void)dir;
  (void)mode;
  const sparky_model *m = model;
  uint32_t all = 0u;
  for (size_t k = 0; k < n; ++k) {
    sparky_input in = angles_at((const char *const *)data, stride, k);
    sparky_strategy_comparison c;
    uint32_t bad = sparky_push_pull(&m->p, &in, &c) | m->flags;
    push_pull_row row, *o = &row;
    memset(o, 0, sizeof row);
    for (int s = 0; s < SPARKY_MODE_COUNT; ++s) {
      const int invalid = (c.env[s].flags & SPARKY_FLAGS_INVALID) != 0u;
      o->s[s].gain = invalid ? knan : c.gain_mps2[s];
      o->s[s].torque = invalid ? knan : c.env[s].torque_Nm;
      o->s[s].feasible = (c.feasible_mask >> s) & 1u ? 1u : 0u;
      o->s[s].limit_bits = c.env[s].limit_bits;
    }
    o->least_bad_index = c.winner;
    /* the CLI's rule: a strategy that can only brake the box wins nothing */
    o->winner_index = (c.winner >= 0 && c.gain_mps2[c.winner] > (sparky_real)0.0) ? c.winner : -1;
    o->flag_bits = bad & SPARKY_FLAGS_INVALID;
    all |= o->flag_bits;
    memcpy(row_at(data[2], stride[2], k), o, sizeof row);
  }
  return all;
}

void KNAME(residuals)(const void *model, const void *theta_v, const void *phi_v,
                      const void *torque_v, const void *state_v, size_t n, int dir, void *rows_v) {
  const sparky_model *m = model;
  const sparky_real *theta = theta_v, *phi = phi_v, *torque = torque_v;
  /* a, N_x, N_y, F_Wx, F_Wy, F_Lx, F_Ly, F_Ox, F_Oy, x_p, h_L */
  const sparky_real(*state)[KSTATE_COUNT] = (const sparky_real(*)[KSTATE_COUNT])state_v;
  residual_row *rows = rows_v;
  for (size_t k = 0; k < n; ++k) {
    sparky_input in = {theta[k], phi[k], torque[k]};
    sparky_state st;
    memset(&st, 0, sizeof st);
    st.a_mps2 = state[k][0];
    st.N_x_N = state[k][1];
    st.N_y_N = state[k][2];
    st.F_Wx_N = state[k][3];
    st.F_Wy_N = state[k][4];
    st.F_Lx_N = state[k][5];
    st.F_Ly_N = state[k][6];
    st.F_Ox_N = state[k][7];
    st.F_Oy_N = state[k][8];
    st.x_p_m = state[k][9];
    st.h_L_m = state[k][10];
    sparky_residual_report res;
    sparky_residuals(&m->p, &in, (sparky_direction)dir, &st, &res);
    for (int i = 0; i < 9; ++i)
      rows[k].eq[i] = res.eq[i];
    rows[k].friction = res.friction;
    rows[k].force_scale = res.force_scale_N;
  }
}
