/* sweep_core.c - the grid: its checks and its evaluation (sweep_core.h). */
#include "sweep_core.h"

#include <math.h>
#include <stddef.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "fmt_shortest.h"
#include "paramfile.h"

/* Where an axis writes its value: an input, the target acceleration or a
 * parameter field. */
static sparky_real *target(sparky_params *p, sparky_input *in, sparky_real *accel,
                           const char *name) {
  if (strcmp(name, "theta") == 0)
    return &in->theta_rad;
  if (strcmp(name, "phi") == 0)
    return &in->phi_rad;
  if (strcmp(name, "torque") == 0)
    return &in->torque_Nm;
  if (strcmp(name, "accel") == 0)
    return accel;
  return cli_param_field(p, name);
}

static int is_axis(const sweep_spec *s, const char *name) {
  for (size_t a = 0; a < s->naxes; ++a) {
    if (strcmp(s->axis[a].name, name) == 0)
      return 1;
  }
  return 0;
}

/* What accel_mode asks of the axes and the direction. */
static int check_accel_mode(const sweep_spec *s, char *err, size_t errlen) {
  if (!s->accel_mode) {
    if (is_axis(s, "accel")) {
      snprintf(err, errlen,
               "--vary accel: an acceleration axis needs the inverse mode (accel_mode)");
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
    snprintf(err, errlen,
             "a target acceleration with --direction rest: the box does not move, so no "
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

/* The axes' names: one or two, different, each an input or a parameter
 * that takes a range. */
static int check_axis_names(const sweep_spec *s, char *err, size_t errlen) {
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
      snprintf(err, errlen,
               "--vary eq6_inertia: it is a switch (-1 or +1), not a range; use --set");
      return -1;
    }
    if (target(&p, &in, &accel, s->axis[a].name) == NULL) {
      snprintf(err, errlen,
               "--vary: unknown name '%s' (theta, phi, torque, accel or a parameter key: m1 m2 M "
               "r1 r2 l2 mu3 g e_x e_y l_L mu_w mu_L T_max)",
               s->axis[a].name);
      return -1;
    }
  }
  return 0;
}

/* |torque| (forward mode) or |accel| (accel_mode) at most SPARKY_VALUE_MAX,
 * at both ends of its axis or as the fixed value. */
static int check_magnitudes(const sweep_spec *s, char *err, size_t errlen) {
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
      if (strcmp(s->axis[a].name, inputs[k]) != 0)
        continue;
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
  return 0;
}

/* Every corner of the grid a valid parameter set (validity is convex in
 * every key, so the corners suffice). */
static int check_corners(const sweep_spec *s, char *err, size_t errlen) {
  sparky_params p;
  sparky_input in = s->in;
  sparky_real accel = (sparky_real)s->accel_mps2;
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
      snprintf(err, errlen, "--vary: the grid reaches invalid parameters at %s: %s", where,
               sparky_error_name(e));
      return -1;
    }
  }
  return 0;
}

int sweep_check(const sweep_spec *s, char *err, size_t errlen) {
  if (check_axis_names(s, err, errlen) != 0 || check_accel_mode(s, err, errlen) != 0)
    return -1;
  double total = sweep_points(s);
  if (total > SWEEP_MAX_POINTS) {
    snprintf(err, errlen, "--vary: the grid has %.0f points, more than 1e8", total);
    return -1;
  }
  /* Inputs in the documented domain: outside it the library flags INPUT and
   * the numbers mean nothing.  The torque is an input only in the forward
   * mode, the acceleration only in accel_mode. */
  if (check_angles(s, err, errlen) != 0 || check_magnitudes(s, err, errlen) != 0)
    return -1;
  return check_corners(s, err, errlen);
}

double sweep_points(const sweep_spec *s) {
  double n = (double)s->axis[0].n;
  if (s->naxes > 1)
    n *= (double)s->axis[1].n;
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
  if (s->naxes < 2 || n1 > INNER_TABLE_MAX)
    return NULL;
  double *tab = malloc((size_t)n1 * sizeof *tab);
  for (long j = 0; tab != NULL && j < n1; ++j)
    tab[j] = cli_range_value(&s->axis[1], j);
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
static void solve_accel_n(const sparky_linear *lin, const sparky_real *a, size_t n,
                          sparky_state *st, double (*vals)[SWEEP_VALS]) {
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
      if (param0)
        (void)sparky_model_init(&m, &p);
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
          if (param_in)
            (void)sparky_model_init(&m, &p);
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
  if (rc == 0 && b->n > 0)
    rc = fn(b, ctx);
  free(tab);
  return rc;
}

/* A forward grid being evaluated: the model at the current parameters,
 * the fields the axes write (in p or in), and the block being filled. */
typedef struct fwd_grid {
  const sweep_spec *s;
  sparky_params p;
  sparky_input in;
  sparky_real accel;  /* no axis writes it: sweep_check */
  sparky_real *f0;    /* what axis 0 writes */
  sparky_real *f1;    /* what axis 1 writes, NULL with one axis */
  int param0, param1; /* the axis is a parameter: the model follows it */
  const double *tab;  /* inner_table(s), or NULL */
  sparky_model m;
  sweep_block *b;
  sweep_block_fn fn;
  void *ctx;
} fwd_grid;

/* Torque the inner (or only) axis: one linearisation per row, its torques
 * evaluated by chunks that fill the block (sparky_linear_evaluate_n:
 * several torques per SIMD register, each state bit for bit
 * sparky_linear_evaluate's). */
static int run_rows(fwd_grid *g) {
  const sweep_spec *s = g->s;
  sweep_block *b = g->b;
  const long nrows = s->naxes > 1 ? s->axis[0].n : 1;
  const cli_range *inner = s->naxes > 1 ? &s->axis[1] : &s->axis[0];
  const long ncols = inner->n; /* tab holds them */
  sparky_real torques[SWEEP_BLOCK];
  sparky_linear lin;
  int rc = 0;
  for (long i = 0; i < nrows && rc == 0; ++i) {
    double v0 = 0.0;
    if (s->naxes > 1) {
      v0 = cli_range_value(&s->axis[0], i);
      *g->f0 = (sparky_real)v0;
      if (g->param0)
        (void)sparky_model_init(&g->m, &g->p);
    }
    for (long j = 0; j < ncols && rc == 0;) {
      const size_t room = SWEEP_BLOCK - b->n;
      const size_t cnt = (size_t)(ncols - j) < room ? (size_t)(ncols - j) : room;
      for (size_t t = 0; t < cnt; ++t) {
        const long jt = j + (long)t;
        const double v = g->tab != NULL ? g->tab[jt] : cli_range_value(inner, jt);
        double *vals = b->vals[b->n + t];
        vals[0] = s->naxes > 1 ? v0 : v;
        vals[1] = s->naxes > 1 ? v : 0.0;
        vals[2] = 0.0;
        torques[t] = (sparky_real)v;
      }
      if (j == 0) {
        /* at the row's first torque, as a point-by-point evaluation would
         * (its flags go into st.flags) */
        g->in.torque_Nm = torques[0];
        (void)sparky_model_linearize(&g->m, &g->in, s->dir, s->mode, &lin);
      }
      /* the flags are in st.flags, for fn */
      (void)sparky_linear_evaluate_n(&lin, torques, cnt, &b->st[b->n]);
      b->n += cnt;
      j += (long)cnt;
      if (b->n == SWEEP_BLOCK) {
        rc = g->fn(b, g->ctx);
        b->n = 0;
      }
    }
  }
  return rc;
}

/* Any other grid: every point on its own (sparky_model_forward). */
static int run_points(fwd_grid *g) {
  const sweep_spec *s = g->s;
  sweep_block *b = g->b;
  const long n1 = s->naxes > 1 ? s->axis[1].n : 1;
  int rc = 0;
  for (long i = 0; i < s->axis[0].n && rc == 0; ++i) {
    const double v0 = cli_range_value(&s->axis[0], i);
    *g->f0 = (sparky_real)v0;
    if (g->param0)
      (void)sparky_model_init(&g->m, &g->p);
    for (long j = 0; j < n1; ++j) {
      double v1 = 0.0;
      if (g->f1 != NULL) {
        v1 = g->tab != NULL ? g->tab[j] : cli_range_value(&s->axis[1], j);
        *g->f1 = (sparky_real)v1;
        if (g->param1)
          (void)sparky_model_init(&g->m, &g->p);
      }
      const size_t k = b->n;
      b->vals[k][0] = v0;
      b->vals[k][1] = v1;
      b->vals[k][2] = 0.0;
      /* the flags are in st.flags, for fn */
      (void)sparky_model_forward(&g->m, &g->in, s->dir, s->mode, &b->st[k]);
      if (++b->n == SWEEP_BLOCK) {
        rc = g->fn(b, g->ctx);
        b->n = 0;
        if (rc != 0)
          break;
      }
    }
  }
  return rc;
}

static int is_input(const sparky_input *in, const sparky_real *f) {
  return f == &in->torque_Nm || f == &in->theta_rad || f == &in->phi_rad;
}

int sweep_run_blocks(const sweep_spec *s, sweep_block *b, sweep_block_fn fn, void *ctx) {
  if (s->accel_mode)
    return run_accel(s, b, fn, ctx);
  fwd_grid g = {.s = s, .p = s->p, .in = s->in, .accel = 0.0, .b = b, .fn = fn, .ctx = ctx};
  g.f0 = target(&g.p, &g.in, &g.accel, s->axis[0].name);
  g.f1 = s->naxes > 1 ? target(&g.p, &g.in, &g.accel, s->axis[1].name) : NULL;
  g.param0 = !is_input(&g.in, g.f0);
  g.param1 = g.f1 != NULL && !is_input(&g.in, g.f1);
  const int rows = (g.f1 != NULL ? g.f1 : g.f0) == &g.in.torque_Nm; /* torque innermost */
  double *tab = inner_table(s);
  g.tab = tab;
  /* sweep_check proved every grid corner valid (validity is convex), so no
   * model is the harmless substitute; were one, its points would carry
   * SPARKY_FLAG_PARAMS and be written as invalid. */
  (void)sparky_model_init(&g.m, &g.p);
  g.b->n = 0;
  int rc = rows ? run_rows(&g) : run_points(&g);
  if (rc == 0 && g.b->n > 0)
    rc = fn(g.b, ctx); /* the last, partial block */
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
    if (rc != 0)
      return rc;
  }
  return 0;
}

int sweep_run(const sweep_spec *s, sweep_fn fn, void *ctx) {
  sweep_block b;
  each_point e = {fn, ctx};
  return sweep_run_blocks(s, &b, each_point_of, &e);
}
