/*
 * eval_sparky.c - the library's closed form as a benchmark contender.
 *
 * Compiled twice: once against libsparky (double) and once with
 * -DSPARKY_SINGLE against libsparky_f32; BENCH_SFX names the two copies
 * (_d, _f) so both link into one program and are timed in the same run.
 */
#include <stdlib.h>

#include "bench_sparky.h"
#include "sparky/sparky.h"

#ifdef SPARKY_SINGLE
#define BENCH_FN(x) x##_f
#else
#define BENCH_FN(x) x##_d
#endif

static sparky_params to_params(const bench_params *b) {
  sparky_params p;
  p.m1_kg = (sparky_real)b->m1;
  p.m2_kg = (sparky_real)b->m2;
  p.M_kg = (sparky_real)b->M;
  p.r1_m = (sparky_real)b->r1;
  p.r2_m = (sparky_real)b->r2;
  p.l2_m = (sparky_real)b->l2;
  p.mu3 = (sparky_real)b->mu3;
  p.g_mps2 = (sparky_real)b->g;
  p.e_x_m = (sparky_real)b->e_x;
  p.e_y_m = (sparky_real)b->e_y;
  p.l_L_m = (sparky_real)b->l_L;
  p.mu_w = (sparky_real)b->mu_w;
  p.mu_L = (sparky_real)b->mu_L;
  p.T_max_Nm = (sparky_real)b->T_max;
  p.eq6_inertia = (sparky_real)b->eq6_inertia;
  return p;
}

static sparky_input to_input(const bench_input *b) {
  sparky_input in;
  in.theta_rad = (sparky_real)b->theta_rad;
  in.phi_rad = (sparky_real)b->phi_rad;
  in.torque_Nm = (sparky_real)b->torque_Nm;
  return in;
}

/* The nine unknowns of a state, in double. */
static void to_solution(const sparky_state *st, bench_solution *sol) {
  sol->x[BX_A] = (double)st->a_mps2;
  sol->x[BX_NX] = (double)st->N_x_N;
  sol->x[BX_NY] = (double)st->N_y_N;
  sol->x[BX_FWX] = (double)st->F_Wx_N;
  sol->x[BX_FWY] = (double)st->F_Wy_N;
  sol->x[BX_FLX] = (double)st->F_Lx_N;
  sol->x[BX_FLY] = (double)st->F_Ly_N;
  sol->x[BX_FOX] = (double)st->F_Ox_N;
  sol->x[BX_FOY] = (double)st->F_Oy_N;
}

int BENCH_FN(bsp_params_ok)(const bench_params *b) {
  sparky_params p = to_params(b);
  return sparky_params_validate(&p) == SPARKY_OK;
}

void BENCH_FN(bsp_solve)(const bench_params *b, const bench_input *bi, bench_solution *sol) {
  sparky_params p = to_params(b);
  sparky_input in = to_input(bi);
  sparky_state st;
  sol->flags = sparky_forward(&p, &in, (sparky_direction)bi->dir, (sparky_mode)bi->mode, &st);
  to_solution(&st, sol);
}

void BENCH_FN(bsp_model_solve)(const bench_params *b, const bench_input *bi, bench_solution *sol) {
  sparky_params p = to_params(b);
  sparky_model m;
  sparky_input in = to_input(bi);
  sparky_state st;
  sol->flags = sparky_model_init(&m, &p) != 0u ? 0xffffffffu : 0u;
  sol->flags |=
      sparky_model_forward(&m, &in, (sparky_direction)bi->dir, (sparky_mode)bi->mode, &st);
  to_solution(&st, sol);
}

struct bsp_item {
  sparky_input in;
  sparky_direction dir;
  sparky_mode mode;
};

/* The inputs in the library's types, made before timing; NULL if out of memory. */
static struct bsp_item *make_items(const bench_input *bi, size_t n) {
  struct bsp_item *items = malloc(n * sizeof *items);
  for (size_t i = 0; items != NULL && i < n; i++) {
    items[i].in = to_input(&bi[i]);
    items[i].dir = (sparky_direction)bi[i].dir;
    items[i].mode = (sparky_mode)bi[i].mode;
  }
  return items;
}

double BENCH_FN(bsp_time_ns)(const bench_params *b, const bench_input *bi, size_t n, size_t reps,
                             double *sink) {
  sparky_params p = to_params(b);
  struct bsp_item *items = make_items(bi, n);
  size_t i, r;
  sparky_real acc = 0;
  if (items == NULL)
    return -1.0;
  double t0 = bench_now_ns();
  for (r = 0; r < reps; r++) {
    for (i = 0; i < n; i++) {
      sparky_state st;
      sparky_forward(&p, &items[i].in, items[i].dir, items[i].mode, &st);
      acc += st.a_mps2;
    }
  }
  double t1 = bench_now_ns();
  free(items);
  *sink += (double)acc;
  return (t1 - t0) / ((double)reps * (double)n);
}

double BENCH_FN(bsp_model_time_ns)(const bench_params *b, const bench_input *bi, size_t n,
                                   size_t reps, double *sink) {
  sparky_params p = to_params(b);
  sparky_model m;
  struct bsp_item *items = make_items(bi, n);
  size_t i, r;
  sparky_real acc = 0;
  if (items == NULL || sparky_model_init(&m, &p) != 0u) {
    free(items);
    return -1.0;
  }
  /* The model is made once, as a controller or a sweep does. */
  double t0 = bench_now_ns();
  for (r = 0; r < reps; r++) {
    for (i = 0; i < n; i++) {
      sparky_state st;
      sparky_model_forward(&m, &items[i].in, items[i].dir, items[i].mode, &st);
      acc += st.a_mps2;
    }
  }
  double t1 = bench_now_ns();
  free(items);
  *sink += (double)acc;
  return (t1 - t0) / ((double)reps * (double)n);
}

double BENCH_FN(bsp_grid_ns)(const bench_params *b, size_t n_theta, size_t n_torque, double *sink) {
  sparky_params p = to_params(b);
  sparky_real acc = 0;
  size_t i, j;
  /* Inputs computed in the loop, as a sweep over theta x T does. */
  sparky_real th0 = (sparky_real)1.1, dth = (sparky_real)(0.3 / (double)n_theta);
  sparky_real T0 = (sparky_real)-20.0, dT = (sparky_real)(40.0 / (double)n_torque);
  double t0 = bench_now_ns();
  for (i = 0; i < n_theta; i++) {
    for (j = 0; j < n_torque; j++) {
      sparky_input in;
      sparky_state st;
      in.theta_rad = th0 + (sparky_real)i * dth;
      in.phi_rad = (sparky_real)0.05;
      in.torque_Nm = T0 + (sparky_real)j * dT;
      sparky_forward(&p, &in, SPARKY_DIR_FORWARD, SPARKY_MODE_PUSH, &st);
      acc += st.a_mps2;
    }
  }
  double t1 = bench_now_ns();
  *sink += (double)acc;
  return (t1 - t0) / ((double)n_theta * (double)n_torque);
}
