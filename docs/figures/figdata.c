/*
 * figdata.c - prints the data behind the figures of docs/model.md, using
 * only the library's public API and data/sparky.params' values (through the
 * header generated from it, so that the figures follow the file).
 *   figdata accel-vs-torque THETA PHI   a(T) of each mode, feasible or not
 *   figdata wellposed                   backward well-posedness over (theta, mu3)
 */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "sparky/sparky.h"
#include "sparky_params_default.h"

static const sparky_params defaults = SPARKY_PARAMS_DEFAULT_INIT;

static int accel_vs_torque(double theta, double phi) {
  printf("# T_Nm a_push a_push_ok a_liftpush a_liftpush_ok a_liftpull a_liftpull_ok\n");
  for (int i = 0; i <= 600; ++i) {
    double T = -30.0 + 0.1 * i;
    printf("%.3f", T);
    for (int m = 0; m < SPARKY_MODE_COUNT; ++m) {
      sparky_input in = {theta, phi, T};
      sparky_state st;
      sparky_direction dir = m == SPARKY_MODE_LIFT_PULL ? SPARKY_DIR_BACKWARD : SPARKY_DIR_FORWARD;
      uint32_t f = sparky_forward(&defaults, &in, dir, (sparky_mode)m, &st);
      printf(" %.6g %s", st.a_mps2, f ? "NaN" : "1");
    }
    printf("\n");
  }
  return 0;
}

static int wellposed(void) {
  printf("# theta_rad mu3 wellposed_margin\n");
  sparky_params p = defaults;
  for (int i = 0; i <= 120; ++i) {
    double theta = 0.02 + i * (3.1 - 0.02) / 120.0;
    for (int j = 0; j <= 100; ++j) {
      p.mu3 = j * 0.02;
      sparky_input in = {theta, 0.0, 0.0};
      sparky_state st;
      sparky_forward(&p, &in, SPARKY_DIR_BACKWARD, SPARKY_MODE_PUSH, &st);
      printf("%.4f %.3f %.6g\n", theta, p.mu3, st.margins.wellposed);
    }
    printf("\n");
  }
  return 0;
}

int main(int argc, char **argv) {
  if (argc == 4 && strcmp(argv[1], "accel-vs-torque") == 0) {
    return accel_vs_torque(strtod(argv[2], NULL), strtod(argv[3], NULL));
  }
  if (argc == 2 && strcmp(argv[1], "wellposed") == 0) {
    return wellposed();
  }
  fprintf(stderr, "usage: figdata accel-vs-torque THETA PHI | figdata wellposed\n");
  return 2;
}
