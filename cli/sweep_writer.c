/* sweep_writer.c - the grid's columns and its CSV and npy writers
 * (sweep_writer.h). */
#include "sweep_writer.h"

#include <errno.h>
#include <math.h>
#include <stddef.h>
#include <stdio.h>
#include <string.h>

#include "cli.h"
#include "fmt_shortest.h"
#include "output.h"
#include "paramfile.h"

/* ------------------------------------------------------------- columns */

/* What each state column of statecols.h reads, in cli_state_cols' order
 * (names and units come from there; tests/cli checks that the values
 * agree with cli_state_cells column by column). */
typedef struct state_src {
  sweep_col_kind kind;
  size_t off;
} state_src;

#define REAL_AT(field)                                                                             \
  { SWEEP_COL_REAL, offsetof(sparky_state, field) }
static const state_src state_srcs[CLI_STATE_NCOLS] = {
    REAL_AT(a_mps2),
    REAL_AT(N_x_N),
    REAL_AT(N_y_N),
    REAL_AT(F_Wx_N),
    REAL_AT(F_Wy_N),
    REAL_AT(F_Lx_N),
    REAL_AT(F_Ly_N),
    REAL_AT(F_Ox_N),
    REAL_AT(F_Oy_N),
    REAL_AT(x_p_m),
    REAL_AT(h_L_m),
    {SWEEP_COL_FLAGS, 0},
    {SWEEP_COL_FLAG_BITS, 0},
    {SWEEP_COL_FEASIBLE, 0},
    REAL_AT(margins.floor_N),
    REAL_AT(margins.contact_N),
    REAL_AT(margins.contact_dir_N),
    REAL_AT(margins.tip_front_Nm),
    REAL_AT(margins.tip_back_Nm),
    REAL_AT(margins.slip_N),
    REAL_AT(margins.torque_Nm),
    REAL_AT(margins.stick_N),
    REAL_AT(margins.geometry),
    REAL_AT(margins.wellposed),
};
#undef REAL_AT

/* The short set: indices into cli_state_cols. */
static const size_t short_cols[] = {0, 5, 6, 7, 8, 9, 13, 12, 11};
#define N_SHORT (sizeof short_cols / sizeof short_cols[0])

static const char *axis_unit(const char *name) {
  if (strcmp(name, "theta") == 0 || strcmp(name, "phi") == 0)
    return "rad";
  if (strcmp(name, "torque") == 0)
    return "N*m";
  if (strcmp(name, "accel") == 0)
    return "m/s^2";
  const char *u = cli_param_unit(name);
  return u != NULL ? u : "";
}

size_t sweep_columns(const sweep_spec *s, int all, int npy, sweep_col *cols) {
  size_t n = 0;
  for (size_t a = 0; a < s->naxes && a < 2; ++a) {
    cols[n++] = (sweep_col){s->axis[a].name, axis_unit(s->axis[a].name), SWEEP_COL_AXIS, a, 0};
  }
  if (s->accel_mode)
    cols[n++] = (sweep_col){"torque", "N*m", SWEEP_COL_SOLVED, 2, 0};
  size_t count = all ? CLI_STATE_NCOLS : N_SHORT;
  for (size_t k = 0; k < count; ++k) {
    size_t i = all ? k : short_cols[k];
    if (npy && state_srcs[i].kind == SWEEP_COL_FLAGS)
      continue;
    cols[n++] = (sweep_col){cli_state_cols[i].name, cli_state_cols[i].unit, state_srcs[i].kind,
                            state_srcs[i].off, i};
  }
  return n;
}

/* -------------------------------------------------------------- writer */

/* Longest CSV field besides the flag names: a number (fmt_shortest.h). */
#define FIELD_MAX FMT_SHORTEST_BUF

/* Hand the buffer to the stream.  A short write sets failed (errno from
 * fwrite); nothing more is written after that. */
static int flush_buf(sweep_writer *w) {
  if (w->failed)
    return -1;
  if (w->used > 0 && fwrite(w->buf, 1, w->used, w->f) != w->used) {
    w->failed = 1;
    if (errno == 0)
      errno = EIO;
    return -1;
  }
  w->used = 0;
  return 0;
}

/* The columns as runs: consecutive axes, and reals that lie next to each
 * other in sparky_state, are copied (npy) or formatted (CSV) in one step. */
static void build_ops(sweep_writer *w) {
  w->nops = 0;
  for (size_t i = 0; i < w->ncols; ++i) {
    const sweep_col *c = &w->cols[i];
    sweep_op *last = w->nops > 0 ? &w->ops[w->nops - 1] : NULL;
    if (last != NULL && last->kind == (uint8_t)c->kind && last->n < UINT8_MAX &&
        ((c->kind == SWEEP_COL_AXIS && c->arg == (size_t)last->off + last->n) ||
         (c->kind == SWEEP_COL_REAL &&
          c->arg == (size_t)last->off + last->n * sizeof(sparky_real)))) {
      last->n++;
      continue;
    }
    w->ops[w->nops++] = (sweep_op){(uint8_t)c->kind, 1, (uint16_t)c->arg};
  }
}

/* Whether cols is one of sweep_columns' npy sets (axes first, then the
 * short or the full state set in order): those have fixed-copy writers. */
static sweep_layout npy_layout(const sweep_col *cols, size_t ncols, size_t *naxes) {
  size_t na = 0;
  while (na < ncols && na < 2 && cols[na].kind == SWEEP_COL_AXIS && cols[na].arg == na)
    ++na;
  *naxes = na;
  if (na == 0)
    return SWEEP_LAYOUT_GENERIC;
  size_t short_n = 0, all_n = 0; /* the sets without the text column */
  int is_short = 1, is_all = 1;
  for (size_t k = 0; k < N_SHORT; ++k) {
    if (state_srcs[short_cols[k]].kind == SWEEP_COL_FLAGS)
      continue;
    is_short &= na + short_n < ncols && cols[na + short_n].kind == state_srcs[short_cols[k]].kind &&
                cols[na + short_n].state == short_cols[k] &&
                cols[na + short_n].arg == state_srcs[short_cols[k]].off;
    ++short_n;
  }
  for (size_t k = 0; k < CLI_STATE_NCOLS; ++k) {
    if (state_srcs[k].kind == SWEEP_COL_FLAGS)
      continue;
    is_all &= na + all_n < ncols && cols[na + all_n].kind == state_srcs[k].kind &&
              cols[na + all_n].state == k && cols[na + all_n].arg == state_srcs[k].off;
    ++all_n;
  }
  if (is_short && ncols == na + short_n)
    return SWEEP_LAYOUT_SHORT;
  if (is_all && ncols == na + all_n)
    return SWEEP_LAYOUT_ALL;
  return SWEEP_LAYOUT_GENERIC;
}

int sweep_writer_begin(sweep_writer *w, FILE *f, sweep_enc enc, const sweep_col *cols, size_t ncols,
                       unsigned long long npoints, char *err, size_t errlen) {
  w->f = f;
  w->enc = enc;
  w->cols = cols;
  w->ncols = ncols;
  w->expect = npoints;
  w->written = 0;
  w->used = 0;
  w->failed = 0;
  w->rec_bytes = 0;
  w->layout = SWEEP_LAYOUT_GENERIC;
  w->layout_axes = 0;
  w->axis0_len = 0;
  w->axis0_bits = 0;
  for (size_t i = 0; i < SWEEP_FLAG_CACHE; ++i)
    w->flag_cache[i].flags = UINT32_MAX;
  if (ncols > SWEEP_MAX_COLS) {
    snprintf(err, errlen, "sweep: %zu columns, at most %d", ncols, SWEEP_MAX_COLS);
    return -1;
  }
  for (size_t i = 0; i < ncols; ++i) {
    if ((cols[i].kind == SWEEP_COL_AXIS && cols[i].arg > 1) ||
        (cols[i].kind == SWEEP_COL_SOLVED && cols[i].arg != 2) ||
        (cols[i].kind == SWEEP_COL_REAL &&
         cols[i].arg + sizeof(sparky_real) > sizeof(sparky_state))) {
      snprintf(err, errlen, "sweep: column '%s' reads outside the point", cols[i].name);
      return -1;
    }
  }
  build_ops(w);
  w->row_max = ncols * (FIELD_MAX + 1) + sizeof w->flag_cache[0].text + 2;
  if (enc == SWEEP_ENC_CSV) {
    for (size_t i = 0; i < ncols; ++i) {
      size_t len = strlen(cols[i].name);
      if (w->used + len + 2 > sizeof w->buf) {
        snprintf(err, errlen, "sweep: column names too long");
        return -1;
      }
      if (i > 0)
        w->buf[w->used++] = ',';
      memcpy(w->buf + w->used, cols[i].name, len);
      w->used += len;
    }
    w->buf[w->used++] = '\n';
    return 0;
  }
  out_npy_field fields[SWEEP_MAX_COLS];
  for (size_t i = 0; i < ncols; ++i) {
    out_npy_type t = OUT_NPY_F8;
    if (cols[i].kind == SWEEP_COL_FLAG_BITS)
      t = OUT_NPY_U4;
    if (cols[i].kind == SWEEP_COL_FEASIBLE)
      t = OUT_NPY_U1;
    if (cols[i].kind == SWEEP_COL_FLAGS) {
      snprintf(err, errlen, "sweep: npy has no text column '%s' (flag_bits holds the flags)",
               cols[i].name);
      return -1;
    }
    fields[i] = (out_npy_field){cols[i].name, t};
    w->rec_bytes += out_npy_size(t);
  }
  w->row_max = w->rec_bytes;
  w->layout = npy_layout(cols, ncols, &w->layout_axes);
  size_t h = out_npy_header((char *)w->buf, sizeof w->buf, fields, ncols, npoints, err, errlen);
  if (h == 0)
    return -1;
  w->used = h;
  return 0;
}

/* The flag names of one flag set as a CSV field, from the cache. */
static const sweep_flag_text *flag_text(sweep_writer *w, uint32_t flags) {
  sweep_flag_text *e = &w->flag_cache[((flags * 2654435761u) >> 26) & (SWEEP_FLAG_CACHE - 1)];
  if (e->flags == flags)
    return e;
  char names[256];
  cli_flag_names(flags, names, sizeof names);
  size_t n = 0;
  if (strpbrk(names, ",\"\n\r") == NULL) {
    n = strlen(names);
    if (n > sizeof e->text)
      n = sizeof e->text;
    memcpy(e->text, names, n);
  } else { /* quoted, quotes doubled (no flag name needs it today) */
    e->text[n++] = '"';
    for (const char *p = names; *p != '\0' && n + 3 < sizeof e->text; ++p) {
      if (*p == '"')
        e->text[n++] = '"';
      e->text[n++] = *p;
    }
    e->text[n++] = '"';
  }
  e->len = (uint16_t)n;
  e->flags = flags;
  return e;
}

static size_t put_u32(char *p, uint32_t v) {
  char tmp[10];
  size_t n = 0;
  do {
    tmp[n++] = (char)('0' + (int)(v % 10u));
    v /= 10u;
  } while (v != 0u);
  for (size_t i = 0; i < n; ++i)
    p[i] = tmp[n - 1 - i];
  return n;
}

/* Real k of a run as a double; *bad gets 1 when it is not finite (exponent
 * bits all ones: an integer test). */
static double real_k(const sparky_state *st, const sweep_op *op, size_t k, int *bad) {
  sparky_real r;
  memcpy(&r, (const unsigned char *)st + op->off + k * sizeof r, sizeof r);
  double v = (double)r;
  uint64_t bits;
  memcpy(&bits, &v, sizeof bits);
  *bad = (bits & 0x7ff0000000000000ull) == 0x7ff0000000000000ull;
  return v;
}

static int csv_point(sweep_writer *w, const double *vals, const sparky_state *st, int invalid) {
  char *start = (char *)w->buf + w->used;
  char *p = start;
  for (size_t i = 0; i < w->nops; ++i) {
    const sweep_op *op = &w->ops[i];
    switch ((sweep_col_kind)op->kind) {
    case SWEEP_COL_AXIS:
      for (size_t k = op->off; k < (size_t)op->off + op->n; ++k) {
        if (k == 0) { /* the outer axis changes once per row of the grid */
          uint64_t bits;
          memcpy(&bits, &vals[0], sizeof bits);
          if (w->axis0_len == 0 || bits != w->axis0_bits) {
            w->axis0_len = fmt_shortest(w->axis0_text, vals[0]);
            w->axis0_bits = bits;
          }
          memcpy(p, w->axis0_text, w->axis0_len);
          p += w->axis0_len;
        } else {
          p += fmt_shortest(p, vals[k]);
        }
        *p++ = ',';
      }
      break;
    case SWEEP_COL_SOLVED:
      if (!invalid) {
        if (!isfinite(vals[2]))
          return -1; /* as a real column: used not advanced */
        p += fmt_shortest(p, vals[2]);
      }
      *p++ = ',';
      break;
    case SWEEP_COL_REAL:
      if (invalid) { /* no physical solution: empty fields */
        memset(p, ',', op->n);
        p += op->n;
      } else {
        for (size_t k = 0; k < op->n; ++k) {
          int bad;
          double v = real_k(st, op, k, &bad);
          if (bad)
            return -1; /* used not advanced: nothing written */
          p += fmt_shortest(p, v);
          *p++ = ',';
        }
      }
      break;
    case SWEEP_COL_FLAGS: {
      const sweep_flag_text *t = flag_text(w, st->flags);
      memcpy(p, t->text, t->len);
      p += t->len;
      *p++ = ',';
      break;
    }
    case SWEEP_COL_FLAG_BITS:
      p += put_u32(p, st->flags);
      *p++ = ',';
      break;
    case SWEEP_COL_FEASIBLE:
      *p++ = st->flags == 0u ? '1' : '0';
      *p++ = ',';
      break;
    }
  }
  p[-1] = '\n'; /* the last field's comma */
  w->used += (size_t)(p - start);
  return 0;
}

/* npy: the CLI links the double library, so a real is copied as it is. */
_Static_assert(sizeof(sparky_real) == sizeof(double),
               "sweep's npy writer copies sparky_real as float64");
/* The state's result runs (statecols.h order) lie packed in sparky_state. */
_Static_assert(offsetof(sparky_state, h_L_m) - offsetof(sparky_state, a_mps2) ==
                   10 * sizeof(sparky_real),
               "a .. h_L are consecutive");
_Static_assert(offsetof(sparky_state, x_p_m) - offsetof(sparky_state, F_Lx_N) ==
                   4 * sizeof(sparky_real),
               "F_Lx .. x_p are consecutive");
_Static_assert(sizeof(sparky_margins) == 10 * sizeof(sparky_real), "ten margins, packed");

#define EXP_BITS 0x7ff0000000000000ull
#define NAN_BITS 0x7ff8000000000000ull

/* Copy n reals from src (NaN instead when invalid); returns non-zero when
 * one is not finite.  Checked on the bits: an exponent of all ones plus one
 * carries into bit 63, so one OR per value and one test per run. */
static inline uint64_t put_reals(unsigned char *p, const void *src, size_t n, int invalid) {
  uint64_t b[CLI_STATE_NCOLS];
  memcpy(b, src, n * sizeof b[0]);
  uint64_t carry = 0;
  for (size_t k = 0; k < n; ++k)
    carry |= (b[k] & EXP_BITS) + (1ull << 52);
  if (invalid) {
    for (size_t k = 0; k < n; ++k)
      b[k] = NAN_BITS; /* documented: no physical solution */
    carry = 0;
  }
  memcpy(p, b, n * sizeof b[0]);
  return carry >> 63;
}

/* The axis values (one or two). */
static inline unsigned char *put_axes(unsigned char *p, const double *vals, size_t na) {
  memcpy(p, &vals[0], sizeof vals[0]);
  if (na > 1)
    memcpy(p + sizeof vals[0], &vals[1], sizeof vals[1]);
  return p + na * sizeof vals[0];
}

/* The two column sets of sweep_columns, written with fixed copies. */
static int npy_short(sweep_writer *w, const double *vals, const sparky_state *st, int invalid) {
  unsigned char *p = w->buf + w->used;
  p = put_axes(p, vals, w->layout_axes);
  uint64_t bad = put_reals(p, &st->a_mps2, 1, invalid);
  bad |= put_reals(p + sizeof(double), &st->F_Lx_N, 5, invalid);
  p += 6 * sizeof(double);
  *p++ = st->flags == 0u ? 1u : 0u; /* feasible */
  memcpy(p, &st->flags, sizeof st->flags);
  if (bad != 0u)
    return -1;
  w->used += w->rec_bytes;
  return 0;
}

static int npy_all(sweep_writer *w, const double *vals, const sparky_state *st, int invalid) {
  unsigned char *p = w->buf + w->used;
  p = put_axes(p, vals, w->layout_axes);
  uint64_t bad = put_reals(p, &st->a_mps2, 11, invalid);
  p += 11 * sizeof(double);
  memcpy(p, &st->flags, sizeof st->flags);
  p += sizeof st->flags;
  *p++ = st->flags == 0u ? 1u : 0u; /* feasible */
  bad |= put_reals(p, &st->margins, 10, invalid);
  if (bad != 0u)
    return -1;
  w->used += w->rec_bytes;
  return 0;
}

/* Any other column list, column by column. */
static int npy_point(sweep_writer *w, const double *vals, const sparky_state *st, int invalid) {
  if (w->layout == SWEEP_LAYOUT_SHORT)
    return npy_short(w, vals, st, invalid);
  if (w->layout == SWEEP_LAYOUT_ALL)
    return npy_all(w, vals, st, invalid);
  unsigned char *p = w->buf + w->used;
  uint64_t bad = 0;
  for (size_t i = 0; i < w->ncols; ++i) {
    const sweep_col *c = &w->cols[i];
    switch (c->kind) {
    case SWEEP_COL_AXIS:
      memcpy(p, &vals[c->arg], sizeof(double));
      p += sizeof(double);
      break;
    case SWEEP_COL_REAL:
      bad |= put_reals(p, (const unsigned char *)st + c->arg, 1, invalid);
      p += sizeof(double);
      break;
    case SWEEP_COL_SOLVED:
      bad |= put_reals(p, &vals[2], 1, invalid);
      p += sizeof(double);
      break;
    case SWEEP_COL_FLAG_BITS:
      memcpy(p, &st->flags, sizeof st->flags);
      p += sizeof st->flags;
      break;
    case SWEEP_COL_FEASIBLE: *p++ = st->flags == 0u ? 1u : 0u; break;
    case SWEEP_COL_FLAGS: break; /* refused by sweep_writer_begin */
    }
  }
  if (bad != 0u)
    return -1; /* used not advanced: nothing written */
  w->used += w->rec_bytes;
  return 0;
}

static inline int writer_point(sweep_writer *w, const double *vals, const sparky_state *st) {
  if (w->used + w->row_max > sizeof w->buf && flush_buf(w) != 0)
    return SWEEP_WRITE_ERROR;
  int invalid = (st->flags & SPARKY_FLAGS_INVALID) != 0u;
  int rc =
      w->enc == SWEEP_ENC_NPY ? npy_point(w, vals, st, invalid) : csv_point(w, vals, st, invalid);
  if (rc != 0)
    return rc;
  w->written++;
  return 0;
}

int sweep_writer_point(sweep_writer *w, const double *vals, const sparky_state *st) {
  return writer_point(w, vals, st);
}

int sweep_writer_block(sweep_writer *w, const sweep_block *b) {
  for (size_t k = 0; k < b->n; ++k) {
    int rc = writer_point(w, b->vals[k], &b->st[k]);
    if (rc != 0)
      return rc;
  }
  return 0;
}

int sweep_writer_end(sweep_writer *w) {
  if (flush_buf(w) != 0)
    return -1;
  if (fflush(w->f) != 0 || ferror(w->f)) {
    if (errno == 0)
      errno = EIO;
    return -1;
  }
  if (w->enc == SWEEP_ENC_NPY && w->written != w->expect) {
    errno = EINVAL;
    return -1;
  }
  return 0;
}
