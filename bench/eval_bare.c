/*
 * eval_bare.c - a floor for any closed form: Eq. 13 alone (the acceleration,
 * nothing else: no forces, margins, flags or input checks), with libm's sin
 * and cos, in double.  Not the library; it shows how much of the library's
 * cost is the physics and how much is the rest of what sparky_forward()
 * delivers.  Same conventions as lib/src/dynamics.c (docs/model.md).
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

double bbare_time_ns(const bench_params *p, const bench_input *in, size_t n, size_t reps,
                     double *sink) {
  size_t i, r;
  double acc = 0.0;
  double t0 = bench_now_ns();
  for (r = 0; r < reps; r++)
    for (i = 0; i < n; i++) acc += bbare_accel(p, &in[i]);
  double t1 = bench_now_ns();
  *sink += acc;
  return (t1 - t0) / ((double)reps * (double)n);
}
