/* sweep_core.c - grid evaluation and its writers (sweep_core.h). */
#include "sweep_core.h"

#include <errno.h>
#include <math.h>
#include <stddef.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "cli.h"
#include "fmt_shortest.h"
#include "output.h"
#include "paramfile.h"

/* Where an axis writes its value: an input, the target acceleration or a
 * parameter field. */
static sparky_real *target(sparky_params *p, sparky_input *in, sparky_real *accel, const char *name) {
  if (strcmp(name, "theta") == 0) return &in->theta_rad;
  if (strcmp(name, "phi") == 0) return &in->phi_rad;
  if (strcmp(name, "torque") == 0) return &in->torque_Nm;
  if (strcmp(name, "accel") == 0) return accel;
  return cli_param_field(p, name);
}

static int is_axis(const sweep_spec *s, const char *name) {
  for (size_t a = 0; a < s->naxes; ++a) {
    if (strcmp(s->axis[a].name, name) == 0) return 1;
  }
  return 0;
}

/* What accel_mode asks of the axes and the direction. */
static int check_accel_mode(const sweep_spec *s, char *err, size_t errlen) {
  if (!s->accel_mode) {
    if (is_axis(s, "accel")) {
      snprintf(err, errlen, "--vary accel: an acceleration axis needs the inverse mode (accel_mode)");
      return -1;
    }
    return 0;
  }
  if (is_axis(s, "torque")) {
    /* The advice fits what was given: with both axes there is no --accel
     * to drop, and accel is already varied. */
    if (is_axis(s, "accel")) {
      snprintf(err, errlen,
               "--vary torque and --vary accel exclude each other (the torque is the result)");
    } else {
      snprintf(err, errlen,
               "--vary torque: with a target acceleration the torque is the result "
               "(vary accel, or drop --accel)");
    }
    return -1;
  }
  if (s->dir == SPARKY_DIR_REST) {
    snprintf(err, errlen, "a target acceleration with --direction rest: the box does not move, so no "
                          "torque sets its acceleration (give forward or backward)");
    return -1;
  }
  return 0;
}

/* theta and phi in their ranges (parse.h), varied (both ends) or fixed:
 * an angle in degrees by mistake is otherwise a grid of meaningless
 * numbers. */
static int check_angles(const sweep_spec *s, char *err, size_t errlen) {
  static const char *const names[2] = {"theta", "phi"};
  const double fixed[2] = {(double)s->in.theta_rad, (double)s->in.phi_rad};
  for (int k = 0; k < 2; ++k) {
    char why[256], b0[FMT_SHORTEST_BUF], b1[FMT_SHORTEST_BUF];
    int varied = 0;
    for (size_t a = 0; a < s->naxes; ++a) {
      if (strcmp(s->axis[a].name, names[k]) != 0)
        continue;
      varied = 1;
      const double end[2] = {s->axis[a].start, s->axis[a].stop};
      for (int e = 0; e < 2; ++e) {
        if (cli_angle_check((cli_angle)k, end[e], why, sizeof why) != 0) {
          snprintf(err, errlen, "--vary %s=%s:%s: %s %s: %s", names[k], fmt_num(b0, end[0]),
                   fmt_num(b1, end[1]), e == 0 ? "START" : "STOP", e == 0 ? b0 : b1, why);
          return -1;
        }
      }
    }
    if (!varied && cli_angle_check((cli_angle)k, fixed[k], why, sizeof why) != 0) {
      snprintf(err, errlen, "--%s %s: %s", names[k], fmt_num(b0, fixed[k]), why);
      return -1;
    }
  }
  return 0;
}

int sweep_check(const sweep_spec *s, char *err, size_t errlen) {
  if (s->naxes < 1 || s->naxes > 2) {
    snprintf(err, errlen, "give one or two --vary axes");
    return -1;
  }
  if (s->naxes == 2 && strcmp(s->axis[0].name, s->axis[1].name) == 0) {
    snprintf(err, errlen, "--vary %s given twice", s->axis[0].name);
    return -1;
  }
  sparky_params p = s->p;
  sparky_input in = s->in;
  sparky_real accel = (sparky_real)s->accel_mps2;
  for (size_t a = 0; a < s->naxes; ++a) {
    if (strcmp(s->axis[a].name, "eq6_inertia") == 0) {
      snprintf(err, errlen, "--vary eq6_inertia: it is a switch (-1 or +1), not a range; use --set");
      return -1;
    }
    if (target(&p, &in, &accel, s->axis[a].name) == NULL) {
      snprintf(err, errlen, "--vary: unknown name '%s' (theta, phi, torque, accel or a parameter key: m1 m2 M r1 r2 l2 mu3 g e_x e_y l_L mu_w mu_L T_max)",
               s->axis[a].name);
      return -1;
    }
  }
  if (check_accel_mode(s, err, errlen) != 0) return -1;
  double total = sweep_points(s);
  if (total > SWEEP_MAX_POINTS) {
    snprintf(err, errlen, "--vary: the grid has %.0f points, more than 1e8", total);
    return -1;
  }
  /* Inputs in the documented domain: outside it the library flags INPUT and
   * the numbers mean nothing.  The torque is an input only in the forward
   * mode, the acceleration only in accel_mode. */
  if (check_angles(s, err, errlen) != 0)
    return -1;
  static const char *const inputs[2] = {"torque", "accel"};
  static const char *const units[2] = {" N*m (SPARKY_VALUE_MAX)", " m/s^2 (SPARKY_VALUE_MAX)"};
  const double fixed[2] = {(double)s->in.torque_Nm, s->accel_mps2};
  for (int k = 0; k < 2; ++k) {
    if ((k == 0 && s->accel_mode) || (k == 1 && !s->accel_mode))
      continue;
    double lim = SPARKY_VALUE_MAX;
    const char *unit = units[k];
    int varied = 0;
    for (size_t a = 0; a < s->naxes; ++a) {
      if (strcmp(s->axis[a].name, inputs[k]) != 0) continue;
      varied = 1;
      if (fabs(s->axis[a].start) > lim || fabs(s->axis[a].stop) > lim) {
        char b0[FMT_SHORTEST_BUF], b1[FMT_SHORTEST_BUF];
        snprintf(err, errlen, "--vary %s=%s:%s: |%s| must be at most %g%s", inputs[k],
                 fmt_num(b0, s->axis[a].start), fmt_num(b1, s->axis[a].stop), inputs[k], lim, unit);
        return -1;
      }
    }
    if (!varied && !(fabs(fixed[k]) <= lim)) { /* NaN too (a caller's spec) */
      char b[FMT_SHORTEST_BUF];
      snprintf(err, errlen, "--%s %s: |%s| must be at most %g%s", inputs[k], fmt_num(b, fixed[k]),
               inputs[k], lim, unit);
      return -1;
    }
  }
  for (int corner = 0; corner < (1 << s->naxes); ++corner) {
    p = s->p;
    for (size_t a = 0; a < s->naxes; ++a) {
      sparky_real *f = target(&p, &in, &accel, s->axis[a].name);
      double v = (corner >> a) & 1 ? s->axis[a].stop : s->axis[a].start;
      *f = (sparky_real)v;
    }
    sparky_error e = sparky_params_validate(&p);
    if (e != SPARKY_OK) {
      char where[256];
      int used = 0;
      for (size_t a = 0; a < s->naxes && used >= 0 && (size_t)used < sizeof where; ++a) {
        char b[FMT_SHORTEST_BUF];
        used += snprintf(where + used, sizeof where - (size_t)used, "%s%s=%s", a > 0 ? " " : "",
                         s->axis[a].name,
                         fmt_num(b, (corner >> a) & 1 ? s->axis[a].stop : s->axis[a].start));
      }
      snprintf(err, errlen, "--vary: the grid reaches invalid parameters at %s: %s", where, sparky_error_name(e));
      return -1;
    }
  }
  return 0;
}

double sweep_points(const sweep_spec *s) {
  double n = (double)s->axis[0].n;
  if (s->naxes > 1) n *= (double)s->axis[1].n;
  return n;
}

/* The library's pre-validated model (sparky.h): the parameters are checked
 * once per parameter set (sparky_model_init: once per grid, or again when a
 * parameter axis moves).  Two ways through the grid:
 *  - torque the inner (or only) axis: each row shares one linearisation
 *    (sparky_model_linearize once per theta, phi, parameters), evaluated at
 *    each torque (sparky_linear_evaluate_n, a block's worth of torques per
 *    call).  That is sparky_forward()'s own computation without its
 *    parameter check, so the results equal eval's bit for bit, at the least
 *    cost per point;
 *  - otherwise every point is new: sparky_model_forward(), the library's
 *    cheapest full evaluation (about half of sparky_forward()), equal to it
 *    up to rounding (sparky.h says how close, flags included). */
/* Inner axes up to this many points get their values computed once per
 * grid (a table of 8 MiB at most); longer ones point by point. */
#define INNER_TABLE_MAX (1L << 20)

/* The inner axis' values, computed once; NULL (a failed allocation, or an
 * axis too long or absent) only means computing them at each point. */
static double *inner_table(const sweep_spec *s) {
  const long n1 = s->axis[1].n;
  if (s->naxes < 2 || n1 > INNER_TABLE_MAX) return NULL;
  double *tab = malloc((size_t)n1 * sizeof *tab);
  for (long j = 0; tab != NULL && j < n1; ++j) tab[j] = cli_range_value(&s->axis[1], j);
  return tab;
}

/* The states at the torques that give accelerations a[0..n-1] on lin (n <=
 * SWEEP_BLOCK), into st, and the torques (0 where there is none) into
 * vals[k][2].  The inverse is cheap; the evaluations go through
 * sparky_linear_evaluate_n (several per SIMD register, each bit for bit
 * sparky_linear_evaluate's).  Where the inverse or the evaluation is
 * invalid (no torque gives a, or one beyond the model's domain) only the
 * invalid flags are kept: constraint bits of a torque that is not the answer
 * would mislead (as the library does on overflow). */
static void solve_accel_n(const sparky_linear *lin, const sparky_real *a, size_t n, sparky_state *st,
                          double (*vals)[SWEEP_VALS]) {
  sparky_real torque[SWEEP_BLOCK];
  uint32_t inv[SWEEP_BLOCK];
  for (size_t k = 0; k < n; ++k) {
    torque[k] = 0.0;
    inv[k] = sparky_linear_inverse(lin, a[k], &torque[k]);
  }
  (void)sparky_linear_evaluate_n(lin, torque, n, st); /* the flags are in st[k].flags */
  for (size_t k = 0; k < n; ++k) {
    uint32_t all = inv[k] | st[k].flags;
    int invalid = (all & SPARKY_FLAGS_INVALID) != 0u;
    st[k].flags = invalid ? all & SPARKY_FLAGS_INVALID : st[k].flags;
    vals[k][2] = invalid ? 0.0 : (double)torque[k];
  }
}

/* accel_mode.  With accel the inner (or only) axis a row shares one
 * linearisation, solved a block's worth of accelerations at a time; with
 * another inner axis every point has its own linearisation. */
static int run_accel(const sweep_spec *s, sweep_block *b, sweep_block_fn fn, void *ctx) {
  sparky_params p = s->p;
  sparky_input in = s->in;
  in.torque_Nm = 0.0; /* not read: the torque is the answer */
  sparky_real accel = (sparky_real)s->accel_mps2;
  const int two = s->naxes > 1;
  sparky_real *f0 = target(&p, &in, &accel, s->axis[0].name);
  sparky_real *fin = two ? target(&p, &in, &accel, s->axis[1].name) : f0; /* the inner axis */
  const int param0 = f0 != &accel && f0 != &in.theta_rad && f0 != &in.phi_rad;
  const int param_in = fin != &accel && fin != &in.theta_rad && fin != &in.phi_rad;
  const int rows = fin == &accel;
  const cli_range *inner = two ? &s->axis[1] : &s->axis[0];
  const long nrows = two ? s->axis[0].n : 1;
  double *tab = inner_table(s); /* axis 1's values, or NULL */
  sparky_model m;
  sparky_linear lin;
  (void)sparky_model_init(&m, &p); /* valid: sweep_check proved the corners */
  sparky_real a[SWEEP_BLOCK];
  int rc = 0;
  b->n = 0;
  for (long i = 0; i < nrows && rc == 0; ++i) {
    const double v0 = two ? cli_range_value(&s->axis[0], i) : 0.0;
    if (two) {
      *f0 = (sparky_real)v0;
      if (param0) (void)sparky_model_init(&m, &p);
    }
    for (long j = 0; j < inner->n && rc == 0;) {
      const size_t room = SWEEP_BLOCK - b->n;
      const size_t cnt = !rows ? 1u : (size_t)(inner->n - j) < room ? (size_t)(inner->n - j) : room;
      for (size_t t = 0; t < cnt; ++t) {
        const long jt = j + (long)t;
        const double v = tab != NULL ? tab[jt] : cli_range_value(inner, jt);
        double *vals = b->vals[b->n + t];
        vals[0] = two ? v0 : v;
        vals[1] = two ? v : 0.0;
        if (!rows) {
          *fin = (sparky_real)v;
          if (param_in) (void)sparky_model_init(&m, &p);
        }
        a[t] = rows ? (sparky_real)v : accel;
      }
      if (!rows || j == 0) {
        (void)sparky_model_linearize(&m, &in, s->dir, s->mode, &lin); /* flags in lin.flags */
      }
      solve_accel_n(&lin, a, cnt, &b->st[b->n], &b->vals[b->n]);
      b->n += cnt;
      j += (long)cnt;
      if (b->n == SWEEP_BLOCK) {
        rc = fn(b, ctx);
        b->n = 0;
      }
    }
  }
  if (rc == 0 && b->n > 0) rc = fn(b, ctx);
  free(tab);
  return rc;
}

int sweep_run_blocks(const sweep_spec *s, sweep_block *b, sweep_block_fn fn, void *ctx) {
  if (s->accel_mode) return run_accel(s, b, fn, ctx);
  sparky_params p = s->p;
  sparky_input in = s->in;
  sparky_real accel = 0.0; /* no axis writes it: sweep_check */
  sparky_real *f0 = target(&p, &in, &accel, s->axis[0].name);
  sparky_real *f1 = s->naxes > 1 ? target(&p, &in, &accel, s->axis[1].name) : NULL;
  const int param0 = f0 != &in.torque_Nm && f0 != &in.theta_rad && f0 != &in.phi_rad;
  const int param1 = f1 != NULL && f1 != &in.torque_Nm && f1 != &in.theta_rad && f1 != &in.phi_rad;
  const int rows = (f1 != NULL ? f1 : f0) == &in.torque_Nm; /* torque innermost */
  const long n1 = s->naxes > 1 ? s->axis[1].n : 1;
  double *tab = inner_table(s);
  sparky_model m;
  sparky_linear lin;
  /* sweep_check proved every grid corner valid (validity is convex), so no
   * model is the harmless substitute; were one, its points would carry
   * SPARKY_FLAG_PARAMS and be written as invalid. */
  (void)sparky_model_init(&m, &p);
  int rc = 0;
  b->n = 0;
  if (rows) {
    /* One linearisation per row, its torques evaluated by chunks that fill
     * the block (sparky_linear_evaluate_n: several torques per SIMD
     * register, each state bit for bit sparky_linear_evaluate's). */
    const long nrows = s->naxes > 1 ? s->axis[0].n : 1;
    const cli_range *inner = s->naxes > 1 ? &s->axis[1] : &s->axis[0];
    const long ncols = s->naxes > 1 ? n1 : s->axis[0].n; /* tab holds n1 values */
    sparky_real torques[SWEEP_BLOCK];
    for (long i = 0; i < nrows && rc == 0; ++i) {
      double v0 = 0.0;
      if (s->naxes > 1) {
        v0 = cli_range_value(&s->axis[0], i);
        *f0 = (sparky_real)v0;
        if (param0) (void)sparky_model_init(&m, &p);
      }
      for (long j = 0; j < ncols && rc == 0;) {
        const size_t room = SWEEP_BLOCK - b->n;
        const size_t cnt = (size_t)(ncols - j) < room ? (size_t)(ncols - j) : room;
        for (size_t t = 0; t < cnt; ++t) {
          const long jt = j + (long)t;
          const double v = tab != NULL ? tab[jt] : cli_range_value(inner, jt);
          double *vals = b->vals[b->n + t];
          vals[0] = s->naxes > 1 ? v0 : v;
          vals[1] = s->naxes > 1 ? v : 0.0;
          vals[2] = 0.0;
          torques[t] = (sparky_real)v;
        }
        if (j == 0) {
          /* at the row's first torque, as a point-by-point evaluation would
           * (its flags go into st.flags) */
          in.torque_Nm = torques[0];
          (void)sparky_model_linearize(&m, &in, s->dir, s->mode, &lin);
        }
        /* the flags are in st.flags, for fn */
        (void)sparky_linear_evaluate_n(&lin, torques, cnt, &b->st[b->n]);
        b->n += cnt;
        j += (long)cnt;
        if (b->n == SWEEP_BLOCK) {
          rc = fn(b, ctx);
          b->n = 0;
        }
      }
    }
  }
  /* otherwise every point on its own (sparky_model_forward) */
  for (long i = 0; !rows && i < s->axis[0].n && rc == 0; ++i) {
    const double v0 = cli_range_value(&s->axis[0], i);
    *f0 = (sparky_real)v0;
    if (param0) (void)sparky_model_init(&m, &p);
    for (long j = 0; j < n1; ++j) {
      double v1 = 0.0;
      if (f1 != NULL) {
        v1 = tab != NULL ? tab[j] : cli_range_value(&s->axis[1], j);
        *f1 = (sparky_real)v1;
        if (param1) (void)sparky_model_init(&m, &p);
      }
      const size_t k = b->n;
      b->vals[k][0] = v0;
      b->vals[k][1] = v1;
      b->vals[k][2] = 0.0;
      /* the flags are in st.flags, for fn */
      (void)sparky_model_forward(&m, &in, s->dir, s->mode, &b->st[k]);
      if (++b->n == SWEEP_BLOCK) {
        rc = fn(b, ctx);
        b->n = 0;
        if (rc != 0) break;
      }
    }
  }
  if (rc == 0 && b->n > 0) rc = fn(b, ctx);
  free(tab);
  return rc;
}

void sweep_tally_block(cli_tally *t, const sweep_block *b) {
  /* A feasible block (the common case on a useful grid) costs one pass of
   * ORs and no branch per point. */
  uint32_t any = 0u;
  for (size_t k = 0; k < b->n; ++k) {
    any |= b->st[k].flags;
  }
  t->points += b->n;
  if (any == 0u) {
    return;
  }
  for (size_t k = 0; k < b->n; ++k) {
    if (b->st[k].flags != 0u) {
      cli_tally_flagged(t, b->st[k].flags, &b->st[k].margins, b->vals[k]);
    }
  }
}

/* sweep_run's callback, point by point. */
typedef struct each_point {
  sweep_fn fn;
  void *ctx;
} each_point;

static int each_point_of(const sweep_block *b, void *ctx) {
  const each_point *e = ctx;
  for (size_t k = 0; k < b->n; ++k) {
    int rc = e->fn(b->vals[k], &b->st[k], e->ctx);
    if (rc != 0) return rc;
  }
  return 0;
}

int sweep_run(const sweep_spec *s, sweep_fn fn, void *ctx) {
  sweep_block b;
  each_point e = {fn, ctx};
  return sweep_run_blocks(s, &b, each_point_of, &e);
}

/* ------------------------------------------------------------- columns */

/* What each state column of statecols.h reads, in cli_state_cols' order
 * (names and units come from there; tests/cli checks that the values
 * agree with cli_state_cells column by column). */
typedef struct state_src {
  sweep_col_kind kind;
  size_t off;
} state_src;

#define REAL_AT(field) {SWEEP_COL_REAL, offsetof(sparky_state, field)}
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
  if (strcmp(name, "theta") == 0 || strcmp(name, "phi") == 0) return "rad";
  if (strcmp(name, "torque") == 0) return "N*m";
  if (strcmp(name, "accel") == 0) return "m/s^2";
  const char *u = cli_param_unit(name);
  return u != NULL ? u : "";
}

size_t sweep_columns(const sweep_spec *s, int all, int npy, sweep_col *cols) {
  size_t n = 0;
  for (size_t a = 0; a < s->naxes && a < 2; ++a) {
    cols[n++] = (sweep_col){s->axis[a].name, axis_unit(s->axis[a].name), SWEEP_COL_AXIS, a, 0};
  }
  if (s->accel_mode) cols[n++] = (sweep_col){"torque", "N*m", SWEEP_COL_SOLVED, 2, 0};
  size_t count = all ? CLI_STATE_NCOLS : N_SHORT;
  for (size_t k = 0; k < count; ++k) {
    size_t i = all ? k : short_cols[k];
    if (npy && state_srcs[i].kind == SWEEP_COL_FLAGS) continue;
    cols[n++] = (sweep_col){cli_state_cols[i].name, cli_state_cols[i].unit, state_srcs[i].kind, state_srcs[i].off, i};
  }
  return n;
}

/* -------------------------------------------------------------- writer */

/* Longest CSV field besides the flag names: a number (fmt_shortest.h). */
#define FIELD_MAX FMT_SHORTEST_BUF

/* Hand the buffer to the stream.  A short write sets failed (errno from
 * fwrite); nothing more is written after that. */
static int flush_buf(sweep_writer *w) {
  if (w->failed) return -1;
  if (w->used > 0 && fwrite(w->buf, 1, w->used, w->f) != w->used) {
    w->failed = 1;
    if (errno == 0) errno = EIO;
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
         (c->kind == SWEEP_COL_REAL && c->arg == (size_t)last->off + last->n * sizeof(sparky_real)))) {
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
  while (na < ncols && na < 2 && cols[na].kind == SWEEP_COL_AXIS && cols[na].arg == na) ++na;
  *naxes = na;
  if (na == 0) return SWEEP_LAYOUT_GENERIC;
  size_t short_n = 0, all_n = 0; /* the sets without the text column */
  int is_short = 1, is_all = 1;
  for (size_t k = 0; k < N_SHORT; ++k) {
    if (state_srcs[short_cols[k]].kind == SWEEP_COL_FLAGS) continue;
    is_short &= na + short_n < ncols && cols[na + short_n].kind == state_srcs[short_cols[k]].kind &&
                cols[na + short_n].state == short_cols[k] && cols[na + short_n].arg == state_srcs[short_cols[k]].off;
    ++short_n;
  }
  for (size_t k = 0; k < CLI_STATE_NCOLS; ++k) {
    if (state_srcs[k].kind == SWEEP_COL_FLAGS) continue;
    is_all &= na + all_n < ncols && cols[na + all_n].kind == state_srcs[k].kind && cols[na + all_n].state == k &&
              cols[na + all_n].arg == state_srcs[k].off;
    ++all_n;
  }
  if (is_short && ncols == na + short_n) return SWEEP_LAYOUT_SHORT;
  if (is_all && ncols == na + all_n) return SWEEP_LAYOUT_ALL;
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
  for (size_t i = 0; i < SWEEP_FLAG_CACHE; ++i) w->flag_cache[i].flags = UINT32_MAX;
  if (ncols > SWEEP_MAX_COLS) {
    snprintf(err, errlen, "sweep: %zu columns, at most %d", ncols, SWEEP_MAX_COLS);
    return -1;
  }
  for (size_t i = 0; i < ncols; ++i) {
    if ((cols[i].kind == SWEEP_COL_AXIS && cols[i].arg > 1) ||
        (cols[i].kind == SWEEP_COL_SOLVED && cols[i].arg != 2) ||
        (cols[i].kind == SWEEP_COL_REAL && cols[i].arg + sizeof(sparky_real) > sizeof(sparky_state))) {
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
      if (i > 0) w->buf[w->used++] = ',';
      memcpy(w->buf + w->used, cols[i].name, len);
      w->used += len;
    }
    w->buf[w->used++] = '\n';
    return 0;
  }
  out_npy_field fields[SWEEP_MAX_COLS];
  for (size_t i = 0; i < ncols; ++i) {
    out_npy_type t = OUT_NPY_F8;
    if (cols[i].kind == SWEEP_COL_FLAG_BITS) t = OUT_NPY_U4;
    if (cols[i].kind == SWEEP_COL_FEASIBLE) t = OUT_NPY_U1;
    if (cols[i].kind == SWEEP_COL_FLAGS) {
      snprintf(err, errlen, "sweep: npy has no text column '%s' (flag_bits holds the flags)", cols[i].name);
      return -1;
    }
    fields[i] = (out_npy_field){cols[i].name, t};
    w->rec_bytes += out_npy_size(t);
  }
  w->row_max = w->rec_bytes;
  w->layout = npy_layout(cols, ncols, &w->layout_axes);
  size_t h = out_npy_header((char *)w->buf, sizeof w->buf, fields, ncols, npoints, err, errlen);
  if (h == 0) return -1;
  w->used = h;
  return 0;
}

/* The flag names of one flag set as a CSV field, from the cache. */
static const sweep_flag_text *flag_text(sweep_writer *w, uint32_t flags) {
  sweep_flag_text *e = &w->flag_cache[((flags * 2654435761u) >> 26) & (SWEEP_FLAG_CACHE - 1)];
  if (e->flags == flags) return e;
  char names[256];
  cli_flag_names(flags, names, sizeof names);
  size_t n = 0;
  if (strpbrk(names, ",\"\n\r") == NULL) {
    n = strlen(names);
    if (n > sizeof e->text) n = sizeof e->text;
    memcpy(e->text, names, n);
  } else { /* quoted, quotes doubled (no flag name needs it today) */
    e->text[n++] = '"';
    for (const char *p = names; *p != '\0' && n + 3 < sizeof e->text; ++p) {
      if (*p == '"') e->text[n++] = '"';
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
  for (size_t i = 0; i < n; ++i) p[i] = tmp[n - 1 - i];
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
        if (!isfinite(vals[2])) return -1; /* as a real column: used not advanced */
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
          if (bad) return -1; /* used not advanced: nothing written */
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
_Static_assert(sizeof(sparky_real) == sizeof(double), "sweep's npy writer copies sparky_real as float64");
/* The state's result runs (statecols.h order) lie packed in sparky_state. */
_Static_assert(offsetof(sparky_state, h_L_m) - offsetof(sparky_state, a_mps2) == 10 * sizeof(sparky_real),
               "a .. h_L are consecutive");
_Static_assert(offsetof(sparky_state, x_p_m) - offsetof(sparky_state, F_Lx_N) == 4 * sizeof(sparky_real),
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
  for (size_t k = 0; k < n; ++k) carry |= (b[k] & EXP_BITS) + (1ull << 52);
  if (invalid) {
    for (size_t k = 0; k < n; ++k) b[k] = NAN_BITS; /* documented: no physical solution */
    carry = 0;
  }
  memcpy(p, b, n * sizeof b[0]);
  return carry >> 63;
}

/* The axis values (one or two). */
static inline unsigned char *put_axes(unsigned char *p, const double *vals, size_t na) {
  memcpy(p, &vals[0], sizeof vals[0]);
  if (na > 1) memcpy(p + sizeof vals[0], &vals[1], sizeof vals[1]);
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
  if (bad != 0u) return -1;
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
  if (bad != 0u) return -1;
  w->used += w->rec_bytes;
  return 0;
}

/* Any other column list, column by column. */
static int npy_point(sweep_writer *w, const double *vals, const sparky_state *st, int invalid) {
  if (w->layout == SWEEP_LAYOUT_SHORT) return npy_short(w, vals, st, invalid);
  if (w->layout == SWEEP_LAYOUT_ALL) return npy_all(w, vals, st, invalid);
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
  if (bad != 0u) return -1; /* used not advanced: nothing written */
  w->used += w->rec_bytes;
  return 0;
}

static inline int writer_point(sweep_writer *w, const double *vals, const sparky_state *st) {
  if (w->used + w->row_max > sizeof w->buf && flush_buf(w) != 0) return SWEEP_WRITE_ERROR;
  int invalid = (st->flags & SPARKY_FLAGS_INVALID) != 0u;
  int rc = w->enc == SWEEP_ENC_NPY ? npy_point(w, vals, st, invalid) : csv_point(w, vals, st, invalid);
  if (rc != 0) return rc;
  w->written++;
  return 0;
}

int sweep_writer_point(sweep_writer *w, const double *vals, const sparky_state *st) {
  return writer_point(w, vals, st);
}

int sweep_writer_block(sweep_writer *w, const sweep_block *b) {
  for (size_t k = 0; k < b->n; ++k) {
    int rc = writer_point(w, b->vals[k], &b->st[k]);
    if (rc != 0) return rc;
  }
  return 0;
}

int sweep_writer_end(sweep_writer *w) {
  if (flush_buf(w) != 0) return -1;
  if (fflush(w->f) != 0 || ferror(w->f)) {
    if (errno == 0) errno = EIO;
    return -1;
  }
  if (w->enc == SWEEP_ENC_NPY && w->written != w->expect) {
    errno = EINVAL;
    return -1;
  }
  return 0;
}
