/* strategy_core.c - best strategy over a theta x phi grid (strategy_core.h). */
#include "strategy_core.h"
#include "cli.h"
#include "fmt_shortest.h"

#include <math.h>
#include <stdio.h>
#include <string.h>

int pp_grid_option(const char *sub, const char *name, const char *arg, cli_range *r) {
  char err[512];
  if (cli_parse_grid(name, arg, r, err, sizeof err) != 0) {
    cli_error("%s: --%s-grid %s", sub, name, err);
    return CLI_USAGE;
  }
  return CLI_OK;
}

static int check_angle_grid(const cli_range *r, cli_angle a, const char *opt, char *err,
                            size_t errlen) {
  /* Outside the angle's range a grid point means nothing (degrees by
   * mistake, a pose the robot cannot take): refused, as sweep refuses such
   * an axis (same wording). */
  const double end[2] = {r->start, r->stop};
  for (int e = 0; e < 2; ++e) {
    char why[256];
    if (cli_angle_check(a, end[e], why, sizeof why) != 0) {
      char b0[FMT_SHORTEST_BUF], b1[FMT_SHORTEST_BUF];
      snprintf(err, errlen, "%s %s:%s: %s %s: %s", opt, fmt_num(b0, r->start), fmt_num(b1, r->stop),
               e == 0 ? "START" : "STOP", e == 0 ? b0 : b1, why);
      return -1;
    }
  }
  return 0;
}

int pp_check_angle_grids(const char *sub, const cli_range *theta, const cli_range *phi) {
  char err[512];
  if (check_angle_grid(theta, CLI_ANGLE_THETA, "--theta-grid", err, sizeof err) != 0 ||
      check_angle_grid(phi, CLI_ANGLE_PHI, "--phi-grid", err, sizeof err) != 0) {
    cli_error("%s: %s", sub, err);
    return CLI_USAGE;
  }
  return CLI_OK;
}

void pp_default_grids(cli_range *theta, cli_range *phi) {
  memset(theta, 0, sizeof *theta);
  memset(phi, 0, sizeof *phi);
  strcpy(theta->name, "theta");
  theta->start = 0.1;
  theta->stop = 1.5;
  theta->n = 57;
  strcpy(phi->name, "phi");
  phi->start = -0.6;
  phi->stop = 0.6;
  phi->n = 49;
  cli_range_prepare(theta);
  cli_range_prepare(phi);
}

unsigned pp_best_over_grid(const sparky_params *p, const cli_range *theta, const cli_range *phi,
                           pp_best *out) {
  memset(out, 0, sizeof *out);
  out->winner = -1;
  out->least_bad = -1;
  unsigned bad = 0;
  sparky_input in;
  in.torque_Nm = 0;
  sparky_strategy_comparison cmp;
  for (long i = 0; i < theta->n; ++i) {
    in.theta_rad = (sparky_real)cli_range_value(theta, i);
    for (long j = 0; j < phi->n; ++j) {
      in.phi_rad = (sparky_real)cli_range_value(phi, j);
      uint32_t b = sparky_push_pull(p, &in, &cmp);
      bad |= b;
      out->invalid_points += b != 0u;
      for (int m = 0; m < SPARKY_MODE_COUNT; ++m) {
        if ((cmp.feasible_mask & (1u << m)) == 0u)
          continue;
        out->feasible_points[m]++;
        double g = (double)cmp.gain_mps2[m];
        if (!out->feasible[m] || g > out->gain_mps2[m]) {
          out->feasible[m] = 1;
          out->gain_mps2[m] = g;
          out->theta_rad[m] = (double)in.theta_rad;
          out->phi_rad[m] = (double)in.phi_rad;
          out->torque_Nm[m] = (double)cmp.env[m].torque_Nm;
          out->limit_bits[m] = cmp.env[m].limit_bits;
        }
      }
    }
  }
  for (int m = 0; m < SPARKY_MODE_COUNT; ++m) {
    if (out->feasible[m] &&
        (out->least_bad < 0 || out->gain_mps2[m] > out->gain_mps2[out->least_bad])) {
      out->least_bad = m;
    }
  }
  /* A strategy that can only brake the box does not win anything. */
  out->winner = out->least_bad >= 0 && out->gain_mps2[out->least_bad] > 0.0 ? out->least_bad : -1;
  return bad;
}

double pp_gain_at_mass(const sparky_params *p, const cli_range *theta, const cli_range *phi,
                       int mode, double M, pp_best *at) {
  sparky_params q = *p;
  q.M_kg = (sparky_real)M;
  (void)pp_best_over_grid(&q, theta, phi, at); /* invalid points count as infeasible */
  return at->feasible[mode] ? at->gain_mps2[mode] : -HUGE_VAL;
}

int pp_heaviest(const sparky_params *p, const cli_range *theta, const cli_range *phi, int mode,
                pp_heavy *out) {
  memset(out, 0, sizeof *out);
  double lo = PP_HEAVY_M_MIN, hi;
  if (!(pp_gain_at_mass(p, theta, phi, mode, lo, &out->at) > 0.0))
    return -1;
  out->evaluations = 1;
  /* bracket: double until the mode no longer accelerates the box */
  pp_best probe;
  for (;;) {
    hi = 2.0 * lo;
    if (hi > PP_HEAVY_M_MAX) {
      out->M_kg = lo;
      out->bounded = 0;
      return 0;
    }
    out->evaluations++;
    if (!(pp_gain_at_mass(p, theta, phi, mode, hi, &probe) > 0.0))
      break;
    lo = hi;
    out->at = probe;
  }
  while (hi - lo > PP_HEAVY_TOL_KG) {
    const double mid = 0.5 * (lo + hi);
    out->evaluations++;
    if (pp_gain_at_mass(p, theta, phi, mode, mid, &probe) > 0.0) {
      lo = mid;
      out->at = probe;
    } else {
      hi = mid;
    }
  }
  out->M_kg = lo;
  out->M_fail_kg = hi;
  out->bounded = 1;
  return 0;
}

/* ------------------------------------------------ the infeasible report */

unsigned pp_conflict(const sparky_linear *lin) {
  if ((lin->flags & SPARKY_FLAGS_INVALID) != 0u)
    return 0u;
  /* each constraint holds iff c0 + c1 T >= 0: the library's interval
   * (sparky_torque_range), here to name its ends when it is empty */
  double lo = -HUGE_VAL, hi = HUGE_VAL;
  int lo_k = -1, hi_k = -1;
  unsigned never = 0u;
  for (int k = 0; k < SPARKY_CONSTRAINT_COUNT; ++k) {
    const double c0 = (double)lin->constraint[k].c0, c1 = (double)lin->constraint[k].c1;
    if (c1 > 0.0 && -c0 / c1 > lo) {
      lo = -c0 / c1;
      lo_k = k;
    } else if (c1 < 0.0 && -c0 / c1 < hi) {
      hi = -c0 / c1;
      hi_k = k;
    } else if (c1 == 0.0 && c0 < 0.0) {
      never |= 1u << cli_constraint_of_affine(k);
    }
  }
  if (lo_k >= 0 && hi_k >= 0 && lo > hi) {
    never |= 1u << cli_constraint_of_affine(lo_k) | 1u << cli_constraint_of_affine(hi_k);
  }
  return never;
}

void env_tally_init(env_tally *e) {
  memset(e, 0, sizeof *e);
  cli_tally_init(&e->t);
}

unsigned env_conflict(const sparky_params *p, const sparky_input *in, sparky_direction dir,
                      sparky_mode mode, uint32_t flags) {
  if ((flags & SPARKY_FLAG_INFEASIBLE) == 0u || (flags & SPARKY_FLAGS_INVALID) != 0u)
    return 0u;
  sparky_linear lin;
  (void)sparky_linearize(p, in, dir, mode, &lin); /* its flags are in lin.flags */
  return pp_conflict(&lin);
}

void env_tally_add(env_tally *e, const sparky_params *p, const sparky_input *in,
                   sparky_direction dir, sparky_mode mode, uint32_t flags) {
  env_tally_add_conflict(e, in, flags, env_conflict(p, in, dir, mode, flags));
}

void env_tally_add_conflict(env_tally *e, const sparky_input *in, uint32_t flags,
                            unsigned conflict) {
  const double at[2] = {(double)in->theta_rad, (double)in->phi_rad};
  /* only the invalid bits: the envelope's constraint bits are not a
   * violation of a chosen torque */
  cli_tally_add(&e->t, flags & SPARKY_FLAGS_INVALID, NULL, at);
  if ((flags & SPARKY_FLAG_INFEASIBLE) == 0u)
    return;
  if (e->infeasible == 0u || at[0] < e->theta_lo)
    e->theta_lo = at[0];
  if (e->infeasible == 0u || at[0] > e->theta_hi)
    e->theta_hi = at[0];
  if (e->infeasible == 0u || at[1] < e->phi_lo)
    e->phi_lo = at[1];
  if (e->infeasible == 0u || at[1] > e->phi_hi)
    e->phi_hi = at[1];
  e->infeasible++;
  if ((flags & SPARKY_FLAGS_INVALID) != 0u)
    return;
  for (int i = 0; i < CLI_CONSTRAINT_COUNT; ++i) {
    e->conflict[i] += (conflict >> i) & 1u;
  }
}

int env_tally_report(FILE *f, const env_tally *e, sparky_mode mode) {
  if (e->infeasible == 0u)
    return 0;
  int bad = fprintf(f,
                    CLI_PROG ": envelope: no feasible torque at %llu of %llu grid points "
                             "(theta %.6g..%.6g, phi %.6g..%.6g)\n",
                    e->infeasible, e->t.points, e->theta_lo, e->theta_hi, e->phi_lo, e->phi_hi) < 0;
  for (int i = 0; i < CLI_CONSTRAINT_COUNT; ++i) {
    if (e->conflict[i] == 0u)
      continue;
    bad |= fprintf(f,
                   CLI_PROG ": envelope: %s excludes every torque the other constraints allow "
                            "at %llu of them: %s\n",
                   cli_constraint_name(i), e->conflict[i], cli_constraint_meaning(i, mode)) < 0;
  }
  bad |= cli_tally_report_invalid(f, &e->t, "envelope", "grid points") != 0;
  return bad ? -1 : 0;
}

/* Runs of values listed in a push-pull line; more are shown as "...". */
#define PP_RUNS_SHOWN 4

/* The runs of consecutive values of vary where strategy m is infeasible,
 * as ", A..B" / ", A" (the first PP_RUNS_SHOWN). */
static int put_runs(FILE *f, const pp_best *best, const cli_range *vary, int m) {
  int bad = 0, runs = 0;
  for (long i = 0; i < vary->n; ++i) {
    if (best[i].feasible[m])
      continue;
    long end = i;
    while (end + 1 < vary->n && !best[end + 1].feasible[m])
      ++end;
    if (runs == PP_RUNS_SHOWN) {
      bad |= fputs(", ...", f) < 0;
      break;
    }
    bad |= fprintf(f, "%s%.6g", runs > 0 ? ", " : " ", cli_range_value(vary, i)) < 0;
    if (end > i)
      bad |= fprintf(f, "..%.6g", cli_range_value(vary, end)) < 0;
    ++runs;
    i = end;
  }
  return bad;
}

int pp_report_infeasible(FILE *f, const pp_best *best, const cli_range *vary) {
  int bad = 0;
  for (int m = 0; m < SPARKY_MODE_COUNT; ++m) {
    long none = 0;
    for (long i = 0; i < vary->n; ++i) {
      none += !best[i].feasible[m];
    }
    if (none == 0)
      continue;
    bad |= fprintf(f,
                   CLI_PROG ": push-pull: %s: no feasible torque on the theta x phi grid at "
                            "%ld of %ld values (%s",
                   sparky_mode_name((sparky_mode)m), none, vary->n, vary->name) < 0;
    bad |= put_runs(f, best, vary, m);
    bad |= fputs(")\n", f) < 0;
  }
  return bad ? -1 : 0;
}
