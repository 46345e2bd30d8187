// gains_lqr.cc - discretisation, Riccati iteration and margins of `sparky-dyn
// gains` (gains_lqr.h, docs/model.md 11.2-11.4).  The CLI's only Eigen
// module; the interface is C.
#include "gains_lqr.h"

#include <Eigen/Dense>
#include <cmath>
#include <complex>
#include <cstdio>
#include <limits>
#include <unsupported/Eigen/MatrixFunctions>

namespace {

using Mat = Eigen::Matrix<double, GAINS_N, GAINS_N>;
using Vec = Eigen::Matrix<double, GAINS_N, 1>;
using Row = Eigen::Matrix<double, 1, GAINS_N>;
using CMat = Eigen::Matrix<std::complex<double>, GAINS_N, GAINS_N>;
using CVec = Eigen::Matrix<std::complex<double>, GAINS_N, 1>;

constexpr double kPi = 3.14159265358979323846;

Mat to_mat(const double a[GAINS_N][GAINS_N]) {
  Mat m;
  for (int i = 0; i < GAINS_N; ++i)
    for (int j = 0; j < GAINS_N; ++j)
      m(i, j) = a[i][j];
  return m;
}

Vec to_vec(const double b[GAINS_N]) {
  Vec v;
  for (int i = 0; i < GAINS_N; ++i)
    v(i) = b[i];
  return v;
}

void from_mat(const Mat &m, double a[GAINS_N][GAINS_N]) {
  for (int i = 0; i < GAINS_N; ++i)
    for (int j = 0; j < GAINS_N; ++j)
      a[i][j] = m(i, j);
}

bool finite_mat(const Mat &m) { return m.allFinite(); }

// Right-hand side of the Riccati equation at P.
Mat riccati_map(const Mat &A, const Vec &B, const Mat &Q, double R, const Mat &P) {
  const Row BtPA = B.transpose() * P * A;
  const double s = R + B.dot(P * B);
  return Q + A.transpose() * P * A - BtPA.transpose() * BtPA / s;
}

// Hautus test of every eigenvalue on or outside the unit circle: the
// smallest singular value of [A - lambda I, B] against 1e-12 of its
// largest.  Returns the index of the first that fails, or -1.
int unreachable_mode(const Mat &A, const Vec &B, const Eigen::Matrix<std::complex<double>, GAINS_N, 1> &ev) {
  for (int k = 0; k < GAINS_N; ++k) {
    if (std::abs(ev(k)) < 1.0 - 1e-12)
      continue;
    Eigen::Matrix<std::complex<double>, GAINS_N, GAINS_N + 1> H;
    H.leftCols<GAINS_N>() = A.cast<std::complex<double>>() - ev(k) * CMat::Identity();
    H.col(GAINS_N) = B.cast<std::complex<double>>();
    Eigen::JacobiSVD<Eigen::Matrix<std::complex<double>, GAINS_N, GAINS_N + 1>> svd(H);
    const auto &sv = svd.singularValues();
    if (!(sv(GAINS_N - 1) > 1e-12 * sv(0)))
      return k;
  }
  return -1;
}

double radius(const Mat &A, const Vec &B, const Row &K, double k) {
  const Mat Acl = A - k * B * K;
  Eigen::EigenSolver<Mat> es(Acl, false);
  return es.eigenvalues().cwiseAbs().maxCoeff();
}

// Bisection between a stable and an unstable gain.
double gain_edge(const Mat &A, const Vec &B, const Row &K, double stable, double unstable) {
  for (int i = 0; i < 60; ++i) {
    const double mid = 0.5 * (stable + unstable);
    if (radius(A, B, K, mid) < 1.0)
      stable = mid;
    else
      unstable = mid;
  }
  return 0.5 * (stable + unstable);
}

// Loop gain L = K (e^{jw/fs} I - A)^-1 B.
std::complex<double> loop_gain(const Mat &A, const Vec &B, const Row &K, double w_radps,
                               double rate_Hz) {
  const std::complex<double> z = std::polar(1.0, w_radps / rate_Hz);
  const CMat M = z * CMat::Identity() - A.cast<std::complex<double>>();
  const CVec x = M.partialPivLu().solve(B.cast<std::complex<double>>());
  return (K.cast<std::complex<double>>() * x)(0, 0);
}

// Phase margin (deg), its crossover and the delay margin over the
// crossovers |L| = 1 on a logarithmic grid up to Nyquist.
void phase_margins(const Mat &A, const Vec &B, const Row &K, double rate_Hz, gains_result *r) {
  r->phase_margin_deg = 180.0;
  r->crossover_radps = 0.0;
  r->delay_margin_s = std::numeric_limits<double>::infinity();
  const int n = 4000;
  const double w0 = 1e-3, w1 = kPi * rate_Hz * (1.0 - 1e-9);
  auto w_at = [&](int i) { return w0 * std::pow(w1 / w0, static_cast<double>(i) / (n - 1)); };
  auto excess = [&](double w) { return std::abs(loop_gain(A, B, K, w, rate_Hz)) - 1.0; };
  double wa = w_at(0), fa = excess(wa);
  for (int i = 1; i < n; ++i) {
    const double wb = w_at(i), fb = excess(wb);
    if ((fa > 0.0) != (fb > 0.0)) {
      double lo = wa, hi = wb, flo = fa;
      for (int it = 0; it < 60; ++it) {
        const double mid = std::sqrt(lo * hi), fm = excess(mid);
        if ((fm > 0.0) == (flo > 0.0)) {
          lo = mid;
          flo = fm;
        } else {
          hi = mid;
        }
      }
      const double wc = std::sqrt(lo * hi);
      const double pm_rad = kPi - std::abs(std::arg(loop_gain(A, B, K, wc, rate_Hz)));
      const double pm_deg = pm_rad * 180.0 / kPi;
      if (pm_deg < r->phase_margin_deg) {
        r->phase_margin_deg = pm_deg;
        r->crossover_radps = wc;
      }
      r->delay_margin_s = std::fmin(r->delay_margin_s, pm_rad / wc);
    }
    wa = wb;
    fa = fb;
  }
}

void margins(const Mat &A, const Vec &B, const Row &K, double rate_Hz, gains_result *r) {
  r->gain_lo = radius(A, B, K, 0.0) < 1.0 ? 0.0 : gain_edge(A, B, K, 1.0, 0.0);
  r->gain_hi = radius(A, B, K, GAINS_GAIN_CAP) < 1.0 ? GAINS_GAIN_CAP
                                                     : gain_edge(A, B, K, 1.0, GAINS_GAIN_CAP);
  phase_margins(A, B, K, rate_Hz, r);
}

bool design_valid(const gains_design *d) {
  bool ok = std::isfinite(d->rate_Hz) && d->rate_Hz > 0.0 && std::isfinite(d->r) && d->r > 0.0 &&
            d->max_iter >= 1 && d->max_iter <= GAINS_MAX_ITER;
  for (int i = 0; i < GAINS_N; ++i) {
    ok = ok && std::isfinite(d->Bc[i]) && std::isfinite(d->q[i]) && d->q[i] >= 0.0;
    for (int j = 0; j < GAINS_N; ++j)
      ok = ok && std::isfinite(d->Ac[i][j]);
  }
  return ok;
}

// The iteration of docs/model.md 11.3 from P = Q; true when it converged.
bool iterate(const Mat &A, const Vec &B, const Mat &Q, double R, long max_iter, Mat *P,
             gains_result *r) {
  Mat p = Q;
  r->step = std::numeric_limits<double>::infinity();
  for (long j = 1; j <= max_iter; ++j) {
    // Symmetrised: rounding would otherwise grow an antisymmetric part.
    const Mat raw = riccati_map(A, B, Q, R, p);
    const Mat next = 0.5 * (raw + raw.transpose());
    if (!finite_mat(next)) {
      r->iterations = j;
      return false;
    }
    const double scale = next.cwiseAbs().maxCoeff();
    r->step = (next - p).cwiseAbs().maxCoeff() / (scale > 0.0 ? scale : 1.0);
    p = next;
    r->iterations = j;
    if (r->step <= GAINS_STEP_TOL) {
      *P = p;
      return true;
    }
  }
  *P = p;
  return false;
}

}  // namespace

extern "C" int gains_discretise(const double Ac[GAINS_N][GAINS_N], const double Bc[GAINS_N],
                                double dt_s, double A[GAINS_N][GAINS_N], double B[GAINS_N]) {
  Eigen::Matrix<double, GAINS_N + 1, GAINS_N + 1> M =
      Eigen::Matrix<double, GAINS_N + 1, GAINS_N + 1>::Zero();
  M.topLeftCorner<GAINS_N, GAINS_N>() = to_mat(Ac) * dt_s;
  M.topRightCorner<GAINS_N, 1>() = to_vec(Bc) * dt_s;
  if (!std::isfinite(dt_s) || !M.allFinite())
    return -1;
  const Eigen::Matrix<double, GAINS_N + 1, GAINS_N + 1> E = M.exp();
  if (!E.allFinite())
    return -1;
  from_mat(E.topLeftCorner<GAINS_N, GAINS_N>(), A);
  for (int i = 0; i < GAINS_N; ++i)
    B[i] = E(i, GAINS_N);
  return 0;
}

extern "C" double gains_spectral_radius(const double A[GAINS_N][GAINS_N], const double B[GAINS_N],
                                        const double K[GAINS_N], double k) {
  Row Kr;
  for (int i = 0; i < GAINS_N; ++i)
    Kr(i) = K[i];
  return radius(to_mat(A), to_vec(B), Kr, k);
}

extern "C" gains_status gains_design_lqr(const gains_design *d, gains_result *r, char *err,
                                         size_t errlen) {
  *r = gains_result{};
  if (!design_valid(d)) {
    std::snprintf(err, errlen,
                  "invalid design: the plant must be finite, the rate > 0, every q >= 0, r > 0");
    return GAINS_BAD_INPUT;
  }
  if (gains_discretise(d->Ac, d->Bc, 1.0 / d->rate_Hz, r->A, r->B) != 0) {
    std::snprintf(err, errlen, "the discretised plant is not finite (rate too low?)");
    return GAINS_BAD_INPUT;
  }
  const Mat A = to_mat(r->A);
  const Vec B = to_vec(r->B);
  Eigen::EigenSolver<Mat> open(A, false);
  for (int i = 0; i < GAINS_N; ++i) {
    r->open_re[i] = open.eigenvalues()(i).real();
    r->open_im[i] = open.eigenvalues()(i).imag();
  }
  r->unreachable = unreachable_mode(A, B, open.eigenvalues());
  if (r->unreachable >= 0) {
    const std::complex<double> ev = open.eigenvalues()(r->unreachable);
    std::snprintf(err, errlen,
                  "the plant is not stabilisable: its mode z = %.9g%+.9gi (|z| >= 1) cannot be "
                  "reached by the torque",
                  ev.real(), ev.imag());
    return GAINS_NOT_STABILISABLE;
  }
  const Mat Q = to_vec(d->q).asDiagonal();
  Mat P;
  const bool converged = iterate(A, B, Q, d->r, d->max_iter, &P, r);
  from_mat(P, r->P);
  if (!converged) {
    std::snprintf(err, errlen,
                  "the Riccati iteration did not converge: %ld iterations, last relative step %.3g "
                  "(limit %.3g)",
                  r->iterations, r->step, GAINS_STEP_TOL);
    return GAINS_NO_CONVERGENCE;
  }
  const Row K = (B.transpose() * P * A) / (d->r + B.dot(P * B));
  for (int i = 0; i < GAINS_N; ++i)
    r->K[i] = K(i);
  const double pn = P.cwiseAbs().maxCoeff();
  r->residual = (riccati_map(A, B, Q, d->r, P) - P).cwiseAbs().maxCoeff() / (pn > 0.0 ? pn : 1.0);
  if (!(r->residual <= GAINS_RESIDUAL_TOL)) {
    std::snprintf(err, errlen, "the Riccati residual %.3g exceeds %.3g", r->residual,
                  GAINS_RESIDUAL_TOL);
    return GAINS_RESIDUAL;
  }
  Eigen::EigenSolver<Mat> cl(A - B * K, false);
  r->cl_abs_max = 0.0;
  for (int i = 0; i < GAINS_N; ++i) {
    r->cl_re[i] = cl.eigenvalues()(i).real();
    r->cl_im[i] = cl.eigenvalues()(i).imag();
    r->cl_abs_max = std::fmax(r->cl_abs_max, std::abs(cl.eigenvalues()(i)));
  }
  if (!(r->cl_abs_max < 1.0)) {
    std::snprintf(err, errlen, "a closed-loop eigenvalue is not inside the unit circle (|z| = %.9g)",
                  r->cl_abs_max);
    return GAINS_UNSTABLE;
  }
  margins(A, B, K, d->rate_Hz, r);
  return GAINS_OK;
}
