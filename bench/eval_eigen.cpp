// eval_eigen.cpp - see eval_eigen.h.  Fixed-size 9x9 matrices (the fastest
// form Eigen offers for a system of known size), partial-pivoting LU.
#include "eval_eigen.h"

#include <Eigen/Dense>
#include <cmath>
#include <vector>

namespace {

template <typename S>
struct Params {
  S m1, m2, M, r1, r2, l2, mu3, g, eq6;
  explicit Params(const bench_params &b)
      : m1(S(b.m1)), m2(S(b.m2)), M(S(b.M)), r1(S(b.r1)), r2(S(b.r2)), l2(S(b.l2)),
        mu3(S(b.mu3)), g(S(b.g)), eq6(S(b.eq6_inertia)) {}
};

template <typename S>
struct Input {
  S theta, phi, T;
  int dir;
};

// Unknowns x = (a, N_x, N_y, F_Wx, F_Wy, F_Lx, F_Ly, F_Ox, F_Oy).
template <typename S>
inline Eigen::Matrix<S, 9, 1> solve(const Params<S> &p, const Input<S> &in) {
  typedef Eigen::Matrix<S, 9, 9> Mat;
  typedef Eigen::Matrix<S, 9, 1> Vec;
  const S st = std::sin(in.theta), ct = std::cos(in.theta);
  const S sphi = std::sin(in.phi), cphi = std::cos(in.phi);
  const S Fg1 = S(2) * p.m1 * p.g, Fg2 = p.m2 * p.g, FG = p.M * p.g;
  const S s = S(in.dir);
  Mat A = Mat::Zero();
  Vec b = Vec::Zero();
  // Eq. 1: 2 m1 a = N_x + F_Wx
  A(0, 0) = S(2) * p.m1; A(0, 1) = S(-1); A(0, 3) = S(-1);
  // Eq. 2: 0 = -N_y - Fg1 + F_Wy
  A(1, 2) = S(-1); A(1, 4) = S(1); b(1) = Fg1;
  // Eq. 3: 0 = -T + r1 F_Wx
  A(2, 3) = p.r1; b(2) = in.T;
  // Eq. 4: m2 a = -N_x - F_Lx
  A(3, 0) = p.m2; A(3, 1) = S(1); A(3, 5) = S(1);
  // Eq. 5 (F_y2 = 0): 0 = N_y - Fg2 - F_Ly
  A(4, 2) = S(1); A(4, 6) = S(-1); b(4) = Fg2;
  // Eq. 6: 0 = T - r2 (sin phi Fg2 - eq6 cos phi m2 a) + l2 (cos theta F_Lx - sin theta F_Ly)
  A(5, 0) = p.eq6 * p.r2 * cphi * p.m2; A(5, 5) = p.l2 * ct; A(5, 6) = -p.l2 * st;
  b(5) = p.r2 * sphi * Fg2 - in.T;
  // Eq. 7: M a = F_Lx + F_Ox
  A(6, 0) = p.M; A(6, 5) = S(-1); A(6, 7) = S(-1);
  // Eq. 8: 0 = F_Ly - F_G + F_Oy
  A(7, 6) = S(1); A(7, 8) = S(1); b(7) = FG;
  // Friction: moving, F_Ox = -s mu3 F_Oy; at rest, a = 0.
  if (in.dir != 0) {
    A(8, 7) = S(1); A(8, 8) = s * p.mu3;
  } else {
    A(8, 0) = S(1);
  }
  return A.partialPivLu().solve(b);
}

template <typename S>
void solve_into(const bench_params *b, const bench_input *bi, bench_solution *sol) {
  Params<S> p(*b);
  Input<S> in = {S(bi->theta_rad), S(bi->phi_rad), S(bi->torque_Nm), bi->dir};
  Eigen::Matrix<S, 9, 1> x = solve(p, in);
  for (int i = 0; i < 9; i++) sol->x[i] = double(x(i));
  sol->flags = 0;
}

template <typename S>
double time_ns(const bench_params *b, const bench_input *bi, size_t n, size_t reps, double *sink) {
  Params<S> p(*b);
  std::vector<Input<S> > in(n);
  for (size_t i = 0; i < n; i++)
    in[i] = Input<S>{S(bi[i].theta_rad), S(bi[i].phi_rad), S(bi[i].torque_Nm), bi[i].dir};
  S acc = S(0);
  double t0 = bench_now_ns();
  for (size_t r = 0; r < reps; r++)
    for (size_t i = 0; i < n; i++) acc += solve(p, in[i])(0);
  double t1 = bench_now_ns();
  *sink += double(acc);
  return (t1 - t0) / (double(reps) * double(n));
}

}  // namespace

void beigen_solve_d(const bench_params *b, const bench_input *in, bench_solution *sol) {
  solve_into<double>(b, in, sol);
}
void beigen_solve_f(const bench_params *b, const bench_input *in, bench_solution *sol) {
  solve_into<float>(b, in, sol);
}
double beigen_time_ns_d(const bench_params *b, const bench_input *in, size_t n, size_t reps,
                        double *sink) {
  return time_ns<double>(b, in, n, reps, sink);
}
double beigen_time_ns_f(const bench_params *b, const bench_input *in, size_t n, size_t reps,
                        double *sink) {
  return time_ns<float>(b, in, n, reps, sink);
}
