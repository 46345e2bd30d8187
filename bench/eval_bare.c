/*
 * eval_bare.c - a floor for any closed form: Eq. 13 alone (the acceleration,
 * nothing else: no forces, margins, flags or input checks), with libm's sin
 * and cos, in double.  Not the library; it shows how much of the library's
 * cost is the physics and how much is the rest of what sparky_forward()
 * delivers.  Same conventions as lib/src/dynamics.c (docs/model.md).
 *
 * bbare_solve() is the like-for-like contender for the Eigen solve: the same
 * closed form (Eq. 13, then the eight forces by back-substitution: Eqs. 3, 1,
 * 11, 12, 5, 2, 8, 7) returning the nine unknowns Eigen returns, with libm's
 * sin and cos and nothing else (no parameter or input checks, no margins,
 * flags or centre of pressure, no finiteness checks).
 */
#include <math.h>

#include "eval_bare.h"

double bbare_accel(const bench_params *p, const bench_input *in) {
  double st = sin(in->theta_rad), ct = cos(in->theta_rad);
  double sphi = sin(in->phi_rad), cphi = cos(in->phi_rad);
  double K = 2.0 * p->m1 + p->m2, Mt = p->M + K;
  double S = p->l2 * st, C = p->l2 * ct;
  double n0 = -p->r2 * sphi * p->m2 * p->g;
  double n1 = 1.0 + C / p->r1;
  double Q = C * K - p->eq6_inertia * p->r2 * cphi * p->m2;
  double smu = (double)in->dir * p->mu3;
  double D = S * Mt + smu * Q;
  double moving = (double)(in->dir * in->dir);
  return (smu * (n0 - S * p->M * p->g) + moving * (S / p->r1 + smu * n1) * in->torque_Nm) / D;
}

void bbare_solve(const bench_params *p, const bench_input *in, bench_solution *sol) {
  double st = sin(in->theta_rad), ct = cos(in->theta_rad);
  double sphi = sin(in->phi_rad), cphi = cos(in->phi_rad);
  double K = 2.0 * p->m1 + p->m2, Mt = p->M + K;
  double S = p->l2 * st, C = p->l2 * ct;
  double Fg2 = p->m2 * p->g, FG = p->M * p->g;
  double n0 = -p->r2 * sphi * Fg2;
  double n1 = 1.0 + C / p->r1;
  double Q = C * K - p->eq6_inertia * p->r2 * cphi * p->m2;
  double smu = (double)in->dir * p->mu3;
  double moving = (double)(in->dir * in->dir);
  double T = in->torque_Nm;
  double a = (smu * (n0 - S * FG) + moving * (S / p->r1 + smu * n1) * T) / (S * Mt + smu * Q);
  double F_Wx = T / p->r1;                 /* Eq. 3 */
  double F_Lx = F_Wx - K * a;              /* Eq. 11 */
  double F_Ly = (n0 + n1 * T - Q * a) / S; /* Eq. 12 */
  double N_y = Fg2 + F_Ly;                 /* Eq. 5 */
  sol->x[BX_A] = a;
  sol->x[BX_NX] = 2.0 * p->m1 * a - F_Wx; /* Eq. 1 */
  sol->x[BX_NY] = N_y;
  sol->x[BX_FWX] = F_Wx;
  sol->x[BX_FWY] = 2.0 * p->m1 * p->g + N_y; /* Eq. 2 */
  sol->x[BX_FLX] = F_Lx;
  sol->x[BX_FLY] = F_Ly;
  sol->x[BX_FOX] = p->M * a - F_Lx; /* Eq. 7 (Coulomb when moving, static at rest) */
  sol->x[BX_FOY] = FG - F_Ly;       /* Eq. 8 */
  sol->flags = 0u;
}

double bbare_solve_time_ns(const bench_params *p, const bench_input *in, size_t n, size_t reps,
                           double *sink) {
  size_t i, r;
  double acc = 0.0;
  bench_solution sol;
  double t0 = bench_now_ns();
  for (r = 0; r < reps; r++)
    for (i = 0; i < n; i++) {
      bbare_solve(p, &in[i], &sol);
      acc += sol.x[BX_A] + sol.x[BX_FOY];
    }
  double t1 = bench_now_ns();
  *sink += acc;
  return (t1 - t0) / ((double)reps * (double)n);
}

double bbare_time_ns(const bench_params *p, const bench_input *in, size_t n, size_t reps,
                     double *sink) {
  size_t i, r;
  double acc = 0.0;
  double t0 = bench_now_ns();
  for (r = 0; r < reps; r++)
    for (i = 0; i < n; i++)
      acc += bbare_accel(p, &in[i]);
  double t1 = bench_now_ns();
  *sink += acc;
  return (t1 - t0) / ((double)reps * (double)n);
}
