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

static int check_angle_grid(const cli_range *r, const char *opt, char *err, size_t errlen) {
  /* Beyond the sin/cos domain every point is flagged input and means
   * nothing: refused, as sweep refuses such an axis (same wording). */
  if (fabs(r->start) > SPARKY_TRIG_MAX_RAD || fabs(r->stop) > SPARKY_TRIG_MAX_RAD) {
    char b0[FMT_SHORTEST_BUF], b1[FMT_SHORTEST_BUF];
    snprintf(err, errlen, "%s %s:%s: |%s| must be at most %g rad (SPARKY_TRIG_MAX_RAD)", opt,
             fmt_num(b0, r->start), fmt_num(b1, r->stop), r->name, SPARKY_TRIG_MAX_RAD);
    return -1;
  }
  return 0;
}

int pp_check_angle_grids(const char *sub, const cli_range *theta, const cli_range *phi) {
  char err[512];
  if (check_angle_grid(theta, "--theta-grid", err, sizeof err) != 0 ||
      check_angle_grid(phi, "--phi-grid", err, sizeof err) != 0) {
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

unsigned pp_best_over_grid(const sparky_params *p, const cli_range *theta, const cli_range *phi, pp_best *out) {
  memset(out, 0, sizeof *out);
  out->winner = -1;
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
        if ((cmp.feasible_mask & (1u << m)) == 0u) continue;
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
    if (out->feasible[m] && (out->winner < 0 || out->gain_mps2[m] > out->gain_mps2[out->winner])) {
      out->winner = m;
    }
  }
  return bad;
}
