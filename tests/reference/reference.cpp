// reference.cpp - the Eigen cross-check of the library's closed form.
//
// For random parameter sets and inputs, Eqs. 1-8 of the source plus the
// Coulomb law (or, at rest, a = 0) are assembled as a dense 9x9 linear system
// in x = (a, N_x, N_y, F_Wx, F_Wy, F_Lx, F_Ly, F_Ox, F_Oy), written here from
// the source's equations (not from lib/'s code), solved with Eigen's
// FullPivLU, and compared with sparky_forward and with the fast path's
// sparky_model_forward (double build; a separate solve, on a model checked
// once).  Eq. 9 then gives the centre of pressure x_p from the moment
// balance about G.
//
// The coefficient of a after eliminating the other unknowns is the Schur
// complement det(A) / det(A without Eq. 7's row and a's column); the library
// must flag SPARKY_FLAG_ILL_POSED exactly when it (over the total mass) is
// below SPARKY_WELLPOSED_MIN, and SPARKY_FLAG_GEOMETRY when sin(theta) is
// below SPARKY_SIN_THETA_MIN.  Those cases are counted, never dropped.
//
// Prints the counts and "N passed, N failed" (a case within rounding of a
// threshold, where nothing is compared, is neither); exits non-zero on any
// failure.
#include <Eigen/Dense>

#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <random>

#include "sparky/sparky.h"

namespace {

constexpr int kCases = 40000;          // random parameter sets and inputs
constexpr double kTolRel = 1e-10;      // relative to the force scale (sparky.h)
constexpr double kBand = 1e-9;         // rounding band around the thresholds

using Mat9 = Eigen::Matrix<double, 9, 9>;
using Vec9 = Eigen::Matrix<double, 9, 1>;

enum Unknown { A = 0, NX, NY, FWX, FWY, FLX, FLY, FOX, FOY };

struct Case {
  sparky_params p;
  sparky_input in;
};

// The source's balances as rows of A x = b.  Row 0 is Eq. 7 (the one the
// coefficient of a is read from), rows 1-7 are Eqs. 1-6 and 8, row 8 is the
// friction law.
void assemble(const Case &c, int s, Mat9 &Am, Vec9 &b) {
  const sparky_params &p = c.p;
  const double th = c.in.theta_rad, ph = c.in.phi_rad, T = c.in.torque_Nm;
  const double Fg1 = 2.0 * p.m1_kg * p.g_mps2, Fg2 = p.m2_kg * p.g_mps2, FG = p.M_kg * p.g_mps2;
  Am.setZero();
  b.setZero();
  // Eq. 7: M a = F_Lx + F_Ox
  Am(0, A) = p.M_kg;
  Am(0, FLX) = -1.0;
  Am(0, FOX) = -1.0;
  // Eq. 1: 2 m1 a = N_x + F_Wx
  Am(1, A) = 2.0 * p.m1_kg;
  Am(1, NX) = -1.0;
  Am(1, FWX) = -1.0;
  // Eq. 2: 0 = -N_y - F_g1 + F_Wy
  Am(2, NY) = -1.0;
  Am(2, FWY) = 1.0;
  b(2) = Fg1;
  // Eq. 3: 0 = -T + r1 F_Wx
  Am(3, FWX) = p.r1_m;
  b(3) = T;
  // Eq. 4: m2 a = -N_x - F_Lx
  Am(4, A) = p.m2_kg;
  Am(4, NX) = 1.0;
  Am(4, FLX) = 1.0;
  // Eq. 5: 0 = N_y - F_g2 + F_y2 - F_Ly, F_y2 = 0
  Am(5, NY) = 1.0;
  Am(5, FLY) = -1.0;
  b(5) = Fg2;
  // Eq. 6: 0 = T - r2 (sin(phi) F_g2 + cos(phi) m2 a) + l2 (cos(theta) F_Lx - sin(theta) F_Ly),
  // the inertial term's sign being -eq6_inertia (eq6_inertia = -1: as printed).
  Am(6, A) = p.eq6_inertia * p.r2_m * std::cos(ph) * p.m2_kg;
  Am(6, FLX) = p.l2_m * std::cos(th);
  Am(6, FLY) = -p.l2_m * std::sin(th);
  b(6) = p.r2_m * std::sin(ph) * Fg2 - T;
  // Eq. 8: 0 = F_Ly - F_G + F_Oy
  Am(7, FLY) = 1.0;
  Am(7, FOY) = 1.0;
  b(7) = FG;
  // Coulomb friction opposing the motion: F_Ox = -s mu3 F_Oy; at rest a = 0.
  if (s != 0) {
    Am(8, FOX) = 1.0;
    Am(8, FOY) = s * p.mu3;
  } else {
    Am(8, A) = 1.0;
  }
}

class Random {
 public:
  explicit Random(std::uint64_t seed) : gen_(seed) {}
  double uniform(double lo, double hi) { return std::uniform_real_distribution<double>(lo, hi)(gen_); }
  double log_uniform(double lo, double hi) { return std::exp(uniform(std::log(lo), std::log(hi))); }
  bool coin() { return uniform(0.0, 1.0) < 0.5; }

 private:
  std::mt19937_64 gen_;
};

Case random_case(Random &r, int i) {
  Case c;
  sparky_params &p = c.p;
  p.m1_kg = r.uniform(0.2, 5.0);
  p.m2_kg = r.uniform(5.0, 80.0);
  p.M_kg = r.log_uniform(1.0, 150.0);
  p.r1_m = r.uniform(0.03, 0.3);
  p.r2_m = r.uniform(0.1, 1.0);
  p.l2_m = r.uniform(0.2, 1.5);
  p.mu3 = r.uniform(0.0, 1.2);
  p.g_mps2 = r.uniform(1.6, 25.0);
  p.e_x_m = r.uniform(0.1, 1.0);
  p.e_y_m = r.uniform(0.1, 1.0);
  p.l_L_m = r.uniform(-0.5, 0.5) * p.e_y_m;
  p.mu_w = r.uniform(0.2, 1.5);
  p.mu_L = r.uniform(0.0, 1.5);
  p.T_max_Nm = r.uniform(1.0, 200.0);
  p.eq6_inertia = r.coin() ? 1.0 : -1.0;
  // 1 case in 25 near a singular theta (0 or pi), the rest in the valid range.
  if (i % 25 == 0) {
    c.in.theta_rad = r.coin() ? r.uniform(-0.01, 0.003) : r.uniform(M_PI - 0.003, M_PI + 0.01);
  } else {
    c.in.theta_rad = r.uniform(0.05, M_PI - 0.05);
  }
  c.in.phi_rad = r.uniform(-1.2, 1.2);
  c.in.torque_Nm = r.uniform(-1.5, 1.5) * p.T_max_Nm;
  return c;
}

double force_scale(const Case &c, const Vec9 &x) {
  const sparky_params &p = c.p;
  double sc = std::max(p.M_kg * p.g_mps2, (2.0 * p.m1_kg + p.m2_kg) * p.g_mps2);
  sc = std::max(sc, std::fabs(c.in.torque_Nm / p.r1_m));
  for (int k = 1; k < 9; ++k) sc = std::max(sc, std::fabs(x(k)));
  return sc;
}

double length_scale(const sparky_params &p) {
  return std::max({p.r1_m, p.r2_m, p.l2_m, p.e_x_m, p.e_y_m});
}

struct Worst {
  double unknowns = 0.0, x_p = 0.0;
};

struct Counts {
  long compared = 0, ill_posed = 0, geometry = 0, at_threshold = 0, mismatched_flag = 0;
  long passed = 0, failed = 0;
  Worst forward, model; // sparky_forward, sparky_model_forward
};

const char *kNames[9] = {"a", "N_x", "N_y", "F_Wx", "F_Wy", "F_Lx", "F_Ly", "F_Ox", "F_Oy"};

void fail(Counts &n, const Case &c, int s, int mode, const char *what) {
  n.failed++;
  if (n.failed <= 10) {
    std::printf("FAIL %s: theta %.17g phi %.17g T %.17g dir %d mode %d mu3 %.17g e6 %g\n", what,
                c.in.theta_rad, c.in.phi_rad, c.in.torque_Nm, s, mode, c.p.mu3, c.p.eq6_inertia);
  }
}

// The nine unknowns of one solution (mode 0) and each mode's x_p against
// Eigen's x; false after reporting the first difference beyond kTolRel.
bool compare_solution(const Case &c, int s, const sparky_state st[SPARKY_MODE_COUNT], const Vec9 &x,
                      const char *who, Worst &w, Counts &n) {
  const double Mt = c.p.M_kg + 2.0 * c.p.m1_kg + c.p.m2_kg;
  const double Fs = force_scale(c, x);
  const double lib[9] = {st[0].a_mps2, st[0].N_x_N,  st[0].N_y_N,  st[0].F_Wx_N, st[0].F_Wy_N,
                         st[0].F_Lx_N, st[0].F_Ly_N, st[0].F_Ox_N, st[0].F_Oy_N};
  for (int k = 0; k < 9; ++k) {
    // a is compared as the force Mt a, the rest directly
    const double err = std::fabs(lib[k] - x(k)) * (k == A ? Mt : 1.0) / Fs;
    w.unknowns = std::max(w.unknowns, err);
    if (!(err <= kTolRel)) {
      char what[128];
      std::snprintf(what, sizeof what,
                    "%s %s: library %.17g, Eigen %.17g (%.3g of the force scale)", who, kNames[k],
                    lib[k], x(k), err);
      fail(n, c, s, 0, what);
      return false;
    }
  }
  // Eq. 9 about G: 0 = -h F_Lx - (e_x/2) F_Ly + x_p F_Oy + (e_y/2) F_Ox, for each mode's h.
  const double Ls = length_scale(c.p);
  for (int m = 0; m < SPARKY_MODE_COUNT; ++m) {
    const double h = m == SPARKY_MODE_PUSH ? c.p.l_L_m : 0.5 * c.p.e_y_m;
    const double mL = h * x(FLX) + 0.5 * c.p.e_x_m * x(FLY) - 0.5 * c.p.e_y_m * x(FOX);
    if (std::fabs(x(FOY)) < 1e-6 * Fs)
      continue; // x_p undefined without floor load
    const double xp = mL / x(FOY);
    const double err =
        std::fabs(st[m].x_p_m - xp) * std::fabs(x(FOY)) / (Fs * (Ls + std::fabs(xp)));
    w.x_p = std::max(w.x_p, err);
    if (!(err <= kTolRel)) {
      char what[128];
      std::snprintf(what, sizeof what, "%s x_p: library %.17g, Eigen %.17g", who, st[m].x_p_m, xp);
      fail(n, c, s, m, what);
      return false;
    }
  }
  return true;
}

void check_one(const Case &c, const sparky_model &model, int s, Counts &n) {
  const sparky_direction dir = static_cast<sparky_direction>(s);
  Mat9 Am;
  Vec9 b;
  assemble(c, s, Am, b);
  const double Mt = c.p.M_kg + 2.0 * c.p.m1_kg + c.p.m2_kg;
  const double sin_theta = std::sin(c.in.theta_rad);

  sparky_state st[SPARKY_MODE_COUNT];
  std::uint32_t f[SPARKY_MODE_COUNT];
  for (int m = 0; m < SPARKY_MODE_COUNT; ++m) {
    f[m] = sparky_forward(&c.p, &c.in, dir, static_cast<sparky_mode>(m), &st[m]);
    // the solve does not depend on the mode, only Eq. 9's contact height does
    if ((f[m] & SPARKY_FLAGS_INVALID) != (f[0] & SPARKY_FLAGS_INVALID)) {
      fail(n, c, s, m, "invalid flags differ between modes");
      return;
    }
  }
  // The fast path: its own solve, on the model; the same invalid flags.
  sparky_state sm[SPARKY_MODE_COUNT];
  for (int m = 0; m < SPARKY_MODE_COUNT; ++m) {
    const std::uint32_t fm =
        sparky_model_forward(&model, &c.in, dir, static_cast<sparky_mode>(m), &sm[m]);
    if ((fm & SPARKY_FLAGS_INVALID) != (f[m] & SPARKY_FLAGS_INVALID)) {
      fail(n, c, s, m, "sparky_model_forward's invalid flags differ from sparky_forward's");
      return;
    }
  }
  const std::uint32_t flags = f[0];
  if (flags & (SPARKY_FLAG_INPUT | SPARKY_FLAG_PARAMS | SPARKY_FLAG_NUMERIC)) {
    fail(n, c, s, 0, "valid case flagged input/params/numeric");
    return;
  }

  // Geometry: the library must flag exactly the singular angles.
  const bool geom_flag = (flags & SPARKY_FLAG_GEOMETRY) != 0u;
  const double gmargin = sin_theta - SPARKY_SIN_THETA_MIN;
  if (std::fabs(gmargin) <= kBand) {
    n.at_threshold++; // either flag is right, and nothing else is compared: not a pass
    return;
  }
  if (geom_flag != (gmargin < 0.0)) {
    n.mismatched_flag++;
    fail(n, c, s, 0, "geometry flag disagrees with sin(theta)");
    return;
  }
  if (geom_flag) {
    n.geometry++;
    n.passed++;
    return;
  }

  // Well-posedness from the matrix: coefficient of a = det(A) / det(B).
  Eigen::FullPivLU<Mat9> lu(Am);
  if (s != 0) {
    const Eigen::Matrix<double, 8, 8> B = Am.bottomRightCorner<8, 8>();
    const double coef = lu.determinant() / Eigen::FullPivLU<Eigen::Matrix<double, 8, 8>>(B).determinant();
    const double c_norm = coef / Mt;
    const bool ill_flag = (flags & SPARKY_FLAG_ILL_POSED) != 0u;
    const double wmargin = c_norm - SPARKY_WELLPOSED_MIN;
    if (std::fabs(wmargin) <= kBand * (1.0 + std::fabs(c_norm))) {
      n.at_threshold++; // as above: skipped, not passed
      return;
    }
    if (ill_flag != (wmargin < 0.0)) {
      n.mismatched_flag++;
      fail(n, c, s, 0, "ill-posed flag disagrees with the matrix's coefficient of a");
      return;
    }
    if (std::fabs(st[0].margins.wellposed - wmargin) > 1e-9 * (1.0 + std::fabs(c_norm)) ||
        std::fabs(sm[0].margins.wellposed - wmargin) > 1e-9 * (1.0 + std::fabs(c_norm))) {
      fail(n, c, s, 0, "well-posedness margin differs from the matrix's coefficient of a");
      return;
    }
    if (ill_flag) {
      n.ill_posed++;
      n.passed++;
      return;
    }
  } else if (flags & SPARKY_FLAG_ILL_POSED) {
    fail(n, c, s, 0, "ill-posed flagged at rest");
    return;
  }

  // Compare every unknown, from both solvers.
  const Vec9 x = lu.solve(b);
  n.compared++;
  if (compare_solution(c, s, st, x, "sparky_forward", n.forward, n) &&
      compare_solution(c, s, sm, x, "sparky_model_forward", n.model, n)) {
    n.passed++;
  }
}

}  // namespace

int main() {
  Random r(0x5eed5ba4c0ffee02ull);
  Counts n;
  long e6[2] = {0, 0};
  for (int i = 0; i < kCases; ++i) {
    const Case c = random_case(r, i);
    if (sparky_params_validate(&c.p) != SPARKY_OK) {
      std::printf("FAIL generator made an invalid parameter set\n");
      n.failed++;
      continue;
    }
    e6[c.p.eq6_inertia > 0.0]++;
    sparky_model model;
    if (sparky_model_init(&model, &c.p) != 0u) {
      std::printf("FAIL sparky_model_init flagged a valid parameter set\n");
      n.failed++;
      continue;
    }
    for (int s = -1; s <= 1; ++s)
      check_one(c, model, s, n);
  }
  std::printf("reference (Eigen %d.%d.%d FullPivLU, 9x9): %d random parameter sets x 3 directions "
              "(eq6_inertia -1: %ld, +1: %ld)\n",
              EIGEN_WORLD_VERSION, EIGEN_MAJOR_VERSION, EIGEN_MINOR_VERSION, kCases, e6[0], e6[1]);
  std::printf("  compared: %ld; worst error of the force scale (limit %.0e): sparky_forward %.3g "
              "(x_p %.3g), sparky_model_forward %.3g (x_p %.3g)\n",
              n.compared, kTolRel, n.forward.unknowns, n.forward.x_p, n.model.unknowns,
              n.model.x_p);
  std::printf("  flagged ILL_POSED, matrix coefficient of a below %.0e: %ld\n", SPARKY_WELLPOSED_MIN,
              n.ill_posed);
  std::printf("  flagged GEOMETRY, sin(theta) below %.0e: %ld\n", SPARKY_SIN_THETA_MIN, n.geometry);
  std::printf("  within %.0e of a threshold (either answer accepted, nothing compared; counted in "
              "neither passed nor failed): %ld\n",
              kBand, n.at_threshold);
  std::printf("  flag disagreeing with the matrix: %ld\n", n.mismatched_flag);
  std::printf("%ld passed, %ld failed\n", n.passed, n.failed);
  return n.failed == 0 ? EXIT_SUCCESS : EXIT_FAILURE;
}
