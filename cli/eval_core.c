/* eval_core.c - one forward evaluation (eval_core.h). */
#include "eval_core.h"

#include <stdio.h>
#include <string.h>

#include "cli.h"
#include "fmt_shortest.h"

/* The limits as sparky.h spells them (1e6, 4096.0). */
#define EVAL_STR2(x) #x
#define EVAL_STR(x) EVAL_STR2(x)

const char *eval_invalid_text(uint32_t flags, char *buf, size_t len) {
  char names[256];
  (void)cli_flag_names(flags & SPARKY_FLAGS_INVALID, names, sizeof names);
  if ((flags & SPARKY_FLAG_INPUT) != 0u) {
    /* "input" alone does not say which limit was passed */
    snprintf(buf, len,
             "%s: an input beyond the model's domain, |torque| and |accel| <= " EVAL_STR(
                 SPARKY_VALUE_MAX) ", |theta| and |phi| <= " EVAL_STR(SPARKY_TRIG_MAX_RAD) " rad",
             names);
  } else {
    snprintf(buf, len, "%s", names);
  }
  return buf;
}

int eval_run(const sparky_params *p, const sparky_input *in, sparky_direction dir, sparky_mode mode,
             sparky_state *st, char *err, size_t errlen) {
  uint32_t flags = sparky_forward(p, in, dir, mode, st);
  if ((flags & SPARKY_FLAGS_INVALID) != 0u) {
    char why[512];
    char b0[FMT_SHORTEST_BUF], b1[FMT_SHORTEST_BUF], b2[FMT_SHORTEST_BUF];
    snprintf(err, errlen, "theta=%s phi=%s torque=%s: no physical solution (%s)",
             fmt_num(b0, (double)in->theta_rad), fmt_num(b1, (double)in->phi_rad),
             fmt_num(b2, (double)in->torque_Nm), eval_invalid_text(flags, why, sizeof why));
    return -1;
  }
  return 0;
}

void eval_columns(out_col *cols) {
  static const out_col head[5] = {{"theta", "rad", 0},
                                  {"phi", "rad", 0},
                                  {"torque", "N*m", 0},
                                  {"direction", "", 1},
                                  {"mode", "", 1}};
  memcpy(cols, head, sizeof head);
  memcpy(cols + 5, cli_state_cols, sizeof cli_state_cols);
}

void eval_cells(const sparky_input *in, sparky_direction dir, sparky_mode mode,
                const sparky_state *st, out_cell *cells, char *flagbuf, size_t flaglen) {
  cells[0] = (out_cell){(double)in->theta_rad, NULL};
  cells[1] = (out_cell){(double)in->phi_rad, NULL};
  cells[2] = (out_cell){(double)in->torque_Nm, NULL};
  cells[3] = (out_cell){0.0, cli_direction_name(dir)};
  cells[4] = (out_cell){0.0, sparky_mode_name(mode)};
  cli_state_cells(st, cells + 5, flagbuf, flaglen);
}
