// bench_eval.cpp - cost of one evaluation of the dynamics on the host.
//
// Contenders, all in this one process and interleaved round by round (the
// machine is shared and noisy, so only ratios measured together mean much):
//   sparky_d / sparky_f   sparky_forward(), libsparky (double) / libsparky_f32
//   model_d / model_f     sparky_model_forward() on a sparky_model made once
//   eigen_d / eigen_f     assemble the 9x9 Newton-Euler system, Eigen PartialPivLU
//   mujoco                MuJoCo on bench/sparky_mujoco.xml (double): BMJ_ITERATIONS
//                         mj_forward() calls per evaluation (friction fixed point)
//   grid_d / grid_f       sparky_forward() over a theta x T grid, inputs made in the loop
//   bare_d                Eq. 13 alone with libm sin/cos (a floor, not the library)
//   bare9_d               the closed form's bare solve: Eq. 13 + the eight forces,
//                         libm sin/cos, no checks (like for like with eigen_d)
// Before timing, the answers are cross-checked (closed form against the dense
// solve, and MuJoCo's equivalent model against the closed form at
// eq6_inertia = +1) and the program fails if they disagree.  Prints a table and, with
// --out, "key value" lines for bench/RESULTS.md.
//
// Usage: bench_eval [--params FILE] [--mujoco XML] [--rounds N] [--batch-ms MS]
//                   [--grid NTHETA NTORQUE] [--out FILE] [--smoke]
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>
#include <vector>

#include "bench_common.h"
#include "bench_sparky.h"
#include "eval_bare.h"
#include "eval_eigen.h"
#include "eval_mujoco.h"

namespace {

struct Options {
  const char *params = "data/sparky.params";
  const char *mujoco_xml = "bench/sparky_mujoco.xml";
  const char *out = nullptr;
  int rounds = 15;
  double batch_ms = 20.0;
  size_t grid_theta = 500, grid_torque = 400;
  bool smoke = false;
};

const size_t kInputs = 64;
std::vector<bench_input> g_in;
bench_params g_p;
double g_sink = 0.0;
Options g_opt;

enum Contender { SPARKY_D, SPARKY_F, EIGEN_D, EIGEN_F, MUJOCO, GRID_D, GRID_F, BARE_D, BARE9_D, MODEL_D, MODEL_F, NCONT };
const char *kName[NCONT] = {"sparky_d", "sparky_f", "eigen_d", "eigen_f", "mujoco",
                            "grid_d",   "grid_f",   "bare_d",  "bare9_d", "model_d", "model_f"};
const char *kWhat[NCONT] = {
    "sparky_forward, double (closed form)",
    "sparky_forward, float (closed form)",
    "Eigen 9x9 assemble + PartialPivLU, double",
    "Eigen 9x9 assemble + PartialPivLU, float",
    "MuJoCo, 4 x mj_forward per evaluation (double)",
    "sparky_forward over a theta x T grid, double",
    "sparky_forward over a theta x T grid, float",
    "Eq. 13 alone, a only, libm sin/cos (floor; not the library)",
    "closed form bare: Eq. 13 + 8 forces, libm sin/cos, no checks (like Eigen)",
    "sparky_model_forward, double (parameters checked once)",
    "sparky_model_forward, float (parameters checked once)"};

// One timed batch of contender c with the given repetition count; ns/call.
double run_batch(int c, size_t reps) {
  const bench_input *in = g_in.data();
  size_t n = g_in.size();
  switch (c) {
    case SPARKY_D: return bsp_time_ns_d(&g_p, in, n, reps, &g_sink);
    case SPARKY_F: return bsp_time_ns_f(&g_p, in, n, reps, &g_sink);
    case EIGEN_D: return beigen_time_ns_d(&g_p, in, n, reps, &g_sink);
    case EIGEN_F: return beigen_time_ns_f(&g_p, in, n, reps, &g_sink);
    case MUJOCO: return bmj_time_ns(in, n, reps, &g_sink);
    case BARE_D: return bbare_time_ns(&g_p, in, n, reps, &g_sink);
    case BARE9_D: return bbare_solve_time_ns(&g_p, in, n, reps, &g_sink);
    case MODEL_D: return bsp_model_time_ns_d(&g_p, in, n, reps, &g_sink);
    case MODEL_F: return bsp_model_time_ns_f(&g_p, in, n, reps, &g_sink);
    case GRID_D: {
      double t = 0.0;
      for (size_t r = 0; r < reps; r++)
        t += bsp_grid_ns_d(&g_p, g_opt.grid_theta, g_opt.grid_torque, &g_sink);
      return t / double(reps);
    }
    case GRID_F: {
      double t = 0.0;
      for (size_t r = 0; r < reps; r++)
        t += bsp_grid_ns_f(&g_p, g_opt.grid_theta, g_opt.grid_torque, &g_sink);
      return t / double(reps);
    }
  }
  return -1.0;
}

size_t calls_per_rep(int c) {
  return (c == GRID_D || c == GRID_F) ? g_opt.grid_theta * g_opt.grid_torque : g_in.size();
}

void usage() {
  std::fprintf(stderr,
               "usage: bench_eval [--params FILE] [--mujoco XML] [--rounds N] [--batch-ms MS]\n"
               "                  [--grid NTHETA NTORQUE] [--out FILE] [--smoke]\n");
}

bool parse_args(int argc, char **argv) {
  for (int i = 1; i < argc; i++) {
    std::string a = argv[i];
    bool has1 = i + 1 < argc, has2 = i + 2 < argc;
    if (a == "--params" && has1) {
      g_opt.params = argv[++i];
    } else if (a == "--mujoco" && has1) {
      g_opt.mujoco_xml = argv[++i];
    } else if (a == "--out" && has1) {
      g_opt.out = argv[++i];
    } else if (a == "--rounds" && has1) {
      g_opt.rounds = std::atoi(argv[++i]);
      if (g_opt.rounds < 1 || g_opt.rounds > 1000) return false;
    } else if (a == "--batch-ms" && has1) {
      g_opt.batch_ms = std::atof(argv[++i]);
      if (!(g_opt.batch_ms > 0.0 && g_opt.batch_ms < 10000.0)) return false;
    } else if (a == "--grid" && has2) {
      long nt = std::atol(argv[++i]), nT = std::atol(argv[++i]);
      if (nt < 1 || nT < 1 || nt > 100000 || nT > 100000) return false;
      g_opt.grid_theta = size_t(nt);
      g_opt.grid_torque = size_t(nT);
    } else if (a == "--smoke") {
      g_opt.smoke = true;
      g_opt.rounds = 3;
      g_opt.batch_ms = 1.0;
      g_opt.grid_theta = 50;
      g_opt.grid_torque = 40;
    } else {
      return false;
    }
  }
  return true;
}

// Largest difference over the unknowns, relative to the largest force of the
// reference solution (accelerations are scaled by the total mass first so
// that all nine entries are in newtons).
double rel_diff(const bench_solution &x, const bench_solution &ref) {
  double mt = g_p.M + 2.0 * g_p.m1 + g_p.m2;
  double scale = std::fabs(ref.x[BX_A]) * mt, d = std::fabs(x.x[BX_A] - ref.x[BX_A]) * mt;
  for (int i = 1; i < BX_COUNT; i++) scale = std::fmax(scale, std::fabs(ref.x[i]));
  for (int i = 1; i < BX_COUNT; i++) d = std::fmax(d, std::fabs(x.x[i] - ref.x[i]));
  return d / scale;
}

// Closed form against the dense solve, and the engine's sanity.  Returns the
// number of failures.
int cross_check(FILE *out) {
  int fails = 0;
  double e_d = 0.0, e_f = 0.0, e_ef = 0.0, e_bare = 0.0, e_b9 = 0.0, e_md = 0.0, e_mf = 0.0;
  for (size_t i = 0; i < g_in.size(); i++) {
    bench_solution sd, sf, ed, ef;
    bsp_solve_d(&g_p, &g_in[i], &sd);
    bsp_solve_f(&g_p, &g_in[i], &sf);
    beigen_solve_d(&g_p, &g_in[i], &ed);
    beigen_solve_f(&g_p, &g_in[i], &ef);
    if (sd.flags & (1u << 9 | 1u << 8 | 1u << 10 | 1u << 11 | 1u << 12)) {
      std::fprintf(stderr, "bench: input %zu flagged invalid by the library (0x%x)\n", i, sd.flags);
      fails++;
    }
    e_d = std::fmax(e_d, rel_diff(sd, ed));
    e_f = std::fmax(e_f, rel_diff(sf, ed));
    e_ef = std::fmax(e_ef, rel_diff(ef, ed));
    bench_solution md, mf;
    bsp_model_solve_d(&g_p, &g_in[i], &md);
    bsp_model_solve_f(&g_p, &g_in[i], &mf);
    if ((md.flags ^ sd.flags) & 0x1fffu) {
      std::fprintf(stderr, "bench: input %zu: sparky_model_forward flags 0x%x, sparky_forward 0x%x\n", i,
                   md.flags, sd.flags);
      fails++;
    }
    e_md = std::fmax(e_md, rel_diff(md, ed));
    e_mf = std::fmax(e_mf, rel_diff(mf, ed));
    bench_solution b9;
    bbare_solve(&g_p, &g_in[i], &b9);
    e_b9 = std::fmax(e_b9, rel_diff(b9, ed));
    e_bare = std::fmax(e_bare, std::fabs(bbare_accel(&g_p, &g_in[i]) - sd.x[BX_A]) /
                                   std::fmax(1.0, std::fabs(sd.x[BX_A])));
  }
  std::printf("cross-check over %zu inputs (max difference / largest force):\n", g_in.size());
  std::printf("  sparky_d vs eigen_d %.2e (limit 1e-9)\n", e_d);
  std::printf("  sparky_f vs eigen_d %.2e (limit 1e-4)\n", e_f);
  std::printf("  eigen_f  vs eigen_d %.2e (limit 1e-4)\n", e_ef);
  std::printf("  model_d  vs eigen_d %.2e (limit 1e-9)\n", e_md);
  std::printf("  model_f  vs eigen_d %.2e (limit 1e-4)\n", e_mf);
  if (!(e_md <= 1e-9)) fails++;
  if (!(e_mf <= 1e-4)) fails++;
  std::printf("  bare_d a vs sparky_d a %.2e (relative, limit 1e-12)\n", e_bare);
  std::printf("  bare9_d  vs eigen_d %.2e (limit 1e-9)\n", e_b9);
  if (!(e_b9 <= 1e-9)) fails++;
  if (!(e_bare <= 1e-12)) fails++;
  if (!(e_d <= 1e-9)) fails++;
  if (!(e_f <= 1e-4)) fails++;
  if (!(e_ef <= 1e-4)) fails++;
  // MuJoCo's answer against the closed form's, at eq6_inertia = +1 (a
  // Newton-Euler engine cannot give the source's printed sign): the axle's
  // and the box's acceleration and the floor's normal force, within
  // kMjTolA m/s^2 and kMjTolF N (the soft-constraint residual of MuJoCo at
  // solimp 0.9999 is about 1e-3 m/s^2).  Inputs at rest that the closed form
  // flags as sliding (|F_Ox| > mu3 F_Oy: static friction cannot hold; the
  // closed form still reports a = 0 there) are left out and counted.
  const double kMjTolA = 5e-3, kMjTolF = 0.05;
  bench_params pn = g_p;
  pn.eq6_inertia = 1.0;
  double d_max = 0.0, d_sum = 0.0, f_max = 0.0;
  int n_cmp = 0, n_skip = 0, n_bad = 0;
  for (size_t i = 0; i < g_in.size(); i++) {
    double ax = 0.0, abox = 0.0, foy = 0.0;
    if (bmj_eval(&g_in[i], &ax, &abox, &foy) != 0) {
      std::fprintf(stderr, "bench: MuJoCo qacc not finite at input %zu\n", i);
      fails++;
      continue;
    }
    bench_solution sn;
    bsp_solve_d(&pn, &g_in[i], &sn);
    if (g_in[i].dir == 0 && std::fabs(sn.x[BX_FOX]) > g_p.mu3 * sn.x[BX_FOY]) {
      n_skip++;
      continue;
    }
    double a = sn.x[BX_A];
    double d = std::fmax(std::fabs(ax - a), std::fabs(abox - a));
    double df = std::fabs(foy - sn.x[BX_FOY]);
    n_cmp++;
    d_sum += d;
    d_max = std::fmax(d_max, d);
    f_max = std::fmax(f_max, df);
    if (!(d <= kMjTolA && df <= kMjTolF)) {
      std::fprintf(stderr,
                   "bench: MuJoCo disagrees at input %zu (theta %.3f phi %.3f T %.2f dir %d): a %.6f"
                   " (box %.6f) vs %.6f m/s^2, F_Oy %.4f vs %.4f N\n",
                   i, g_in[i].theta_rad, g_in[i].phi_rad, g_in[i].torque_Nm, g_in[i].dir, ax, abox,
                   a, foy, sn.x[BX_FOY]);
      n_bad++;
    }
  }
  std::printf("  mujoco vs closed form (eq6_inertia = +1), %d inputs compared (%d at rest left out:"
              " static friction cannot hold them): max |a diff| %.2e m/s^2 (mean %.2e; limit %.0e),"
              " max |F_Oy diff| %.2e N (limit %.0e), %d outside\n",
              n_cmp, n_skip, d_max, n_cmp ? d_sum / n_cmp : 0.0, kMjTolA, f_max, kMjTolF, n_bad);
  if (n_bad > 0 || n_cmp < int(g_in.size()) / 2) fails++;
  if (out) {
    std::fprintf(out, "check_sparky_d_vs_eigen %.3e\ncheck_sparky_f_vs_eigen %.3e\n", e_d, e_f);
    std::fprintf(out, "check_eigen_f_vs_eigen %.3e\n", e_ef);
    std::fprintf(out, "mujoco_a_diff_max %.3e\nmujoco_a_diff_mean %.3e\nmujoco_F_Oy_diff_max %.3e\n"
                      "mujoco_tol_a %g\nmujoco_tol_F %g\nmujoco_compared %d\nmujoco_skipped_rest %d\n"
                      "mujoco_iterations %d\n",
                 d_max, n_cmp ? d_sum / n_cmp : 0.0, f_max, kMjTolA, kMjTolF, n_cmp, n_skip,
                 BMJ_ITERATIONS);
    std::fprintf(out, "check_bare9_vs_eigen %.3e\n", e_b9);
    std::fprintf(out, "check_model_d_vs_eigen %.3e\ncheck_model_f_vs_eigen %.3e\n", e_md, e_mf);
  }
  return fails;
}

}  // namespace

int main(int argc, char **argv) {
  if (!parse_args(argc, argv)) {
    usage();
    return 2;
  }
  if (bench_load_params(g_opt.params, &g_p) != 0) return 1;
  if (!bsp_params_ok_d(&g_p) || !bsp_params_ok_f(&g_p)) {
    std::fprintf(stderr, "bench: the library rejects %s\n", g_opt.params);
    return 1;
  }
  if (bmj_open(g_opt.mujoco_xml, &g_p) != 0) return 1;
  g_in.resize(kInputs);
  bench_make_inputs(g_in.data(), g_in.size(), 12345u);

  FILE *out = nullptr;
  if (g_opt.out) {
    out = std::fopen(g_opt.out, "w");
    if (!out) {
      std::perror(g_opt.out);
      return 1;
    }
  }
  std::printf("MuJoCo %s; %zu inputs; %d rounds of ~%.0f ms per contender; grid %zux%zu\n",
              bmj_version(), g_in.size(), g_opt.rounds, g_opt.batch_ms, g_opt.grid_theta,
              g_opt.grid_torque);
  int fails = cross_check(out);

  // Calibrate: repetitions per batch so that one batch lasts about batch_ms.
  size_t reps[NCONT];
  for (int c = 0; c < NCONT; c++) {
    double ns = run_batch(c, 1);
    double per_rep_ms = ns * double(calls_per_rep(c)) * 1e-6;
    double r = g_opt.batch_ms / (per_rep_ms > 1e-6 ? per_rep_ms : 1e-6);
    reps[c] = r < 1.0 ? 1 : size_t(r);
  }
  std::vector<double> t[NCONT];
  for (int round = 0; round < g_opt.rounds; round++) {
    for (int k = 0; k < NCONT; k++) {
      int c = (k + round) % NCONT;  // rotate the order every round
      t[c].push_back(run_batch(c, reps[c]));
    }
  }
  double med[NCONT];
  std::printf("\n%-9s %10s %10s %10s %14s  %s\n", "name", "median ns", "min ns", "max ns",
              "calls/s/core", "what");
  for (int c = 0; c < NCONT; c++) {
    std::vector<double> v = t[c];
    double lo = v[0], hi = v[0];
    for (double x : v) {
      lo = std::fmin(lo, x);
      hi = std::fmax(hi, x);
      if (!(x > 0.0) || !std::isfinite(x)) {
        std::fprintf(stderr, "bench: %s: bad time %g\n", kName[c], x);
        fails++;
      }
    }
    med[c] = bench_median(v.data(), v.size());
    std::printf("%-9s %10.1f %10.1f %10.1f %14.3e  %s\n", kName[c], med[c], lo, hi, 1e9 / med[c],
                kWhat[c]);
    if (out)
      std::fprintf(out, "ns_%s %.2f\nns_min_%s %.2f\nns_max_%s %.2f\nreps_%s %zu\n", kName[c],
                   med[c], kName[c], lo, kName[c], hi, kName[c], reps[c] * calls_per_rep(c));
  }
  struct Ratio {
    const char *key;
    int num, den;
  } ratios[] = {{"eigen_d_over_sparky_d", EIGEN_D, SPARKY_D},
                {"eigen_f_over_sparky_f", EIGEN_F, SPARKY_F},
                {"mujoco_over_sparky_d", MUJOCO, SPARKY_D},
                {"mujoco_over_sparky_f", MUJOCO, SPARKY_F},
                {"eigen_d_over_model_d", EIGEN_D, MODEL_D},
                {"eigen_f_over_model_f", EIGEN_F, MODEL_F},
                {"mujoco_over_model_d", MUJOCO, MODEL_D},
                {"mujoco_over_model_f", MUJOCO, MODEL_F},
                {"sparky_d_over_model_d", SPARKY_D, MODEL_D},
                {"eigen_d_over_bare9_d", EIGEN_D, BARE9_D},
                {"mujoco_over_bare9_d", MUJOCO, BARE9_D}};
  std::printf("\nratios of medians (goal >= 100)%s:\n", g_opt.smoke ? " [smoke run: timings not meaningful]" : "");
  for (const Ratio &r : ratios) {
    double q = med[r.num] / med[r.den];
    std::printf("  %-24s %8.1f  %s\n", r.key, q, q >= 100.0 ? "meets" : "MISSES");
    if (out) std::fprintf(out, "ratio_%s %.2f\n", r.key, q);
  }
  // Per-round ratios, to show the spread the noise causes.
  if (out) {
    for (const Ratio &r : ratios) {
      std::vector<double> q;
      for (size_t i = 0; i < t[r.num].size(); i++) q.push_back(t[r.num][i] / t[r.den][i]);
      double lo = q[0], hi = q[0];
      for (double x : q) lo = std::fmin(lo, x), hi = std::fmax(hi, x);
      std::fprintf(out, "ratio_range_%s %.1f..%.1f\n", r.key, lo, hi);
    }
    std::fprintf(out, "eq6_inertia %g\n", g_p.eq6_inertia);
    std::fprintf(out, "rounds %d\nbatch_ms %.1f\ngrid %zux%zu\nmujoco_version %s\n", g_opt.rounds,
                 g_opt.batch_ms, g_opt.grid_theta, g_opt.grid_torque, bmj_version());
    if (std::fclose(out) != 0) {
      std::perror(g_opt.out);
      fails++;
    }
  }
  bmj_close();
  std::printf("(sink %g)\n", g_sink);
  std::printf("bench_eval: %s (%d problem(s))\n", fails == 0 ? "ok" : "FAILED", fails);
  return fails == 0 ? 0 : 1;
}
