/* cmd_eval.c - `sparky-dyn eval`: one forward evaluation. */
#include <stdio.h>
#include <string.h>

#include "cli.h"
#include "eval_core.h"
#include "gnuplot.h"
#include "output.h"
#include "statecols.h"

static void usage(FILE *f) {
  fputs("Usage: " CLI_PROG " eval [options]\n"
        "One forward evaluation of the Sparky model: the acceleration a, the eight internal\n"
        "forces, the centre of pressure, every constraint's flag and margin (SI units).\n"
        "CSV columns: theta,phi,torque,direction,mode, then a,N_x,N_y,F_Wx,F_Wy,F_Lx,F_Ly,\n"
        "F_Ox,F_Oy,x_p,h_L,flags,flag_bits,feasible,margin_* (see sparky-dyn(1)).\n"
        "Exit 0 also when a constraint is violated (see flags); 2 when the input makes the\n"
        "model singular (e.g. theta = 0).\n\n",
        f);
  cli_print_common_help(f, CLI_OPT_INPUT | CLI_OPT_DIR | CLI_OPT_MODE);
}

typedef struct eval_job {
  const cli_common *c;
  sparky_state st;
} eval_job;

static int write_eval(FILE *f, cli_format fmt, void *ctx) {
  eval_job *j = ctx;
  out_col cols[EVAL_NCOLS];
  out_cell cells[EVAL_NCOLS];
  char flagbuf[512];
  eval_columns(cols);
  eval_cells(&j->c->in, j->c->dir, j->c->mode, &j->st, cells, flagbuf, sizeof flagbuf);
  out_writer w;
  out_begin(&w, f, fmt, cols, EVAL_NCOLS, 1);
  if (out_row(&w, cells) != 0) {
    cli_error("eval: internal error: a non-finite number in the result");
    return -1;
  }
  if (out_end(&w) != 0) {
    return CLI_DATA_WRITE_ERROR;
  }
  return 0;
}

int cmd_eval(int argc, char **argv) {
  cli_common c;
  memset(&c, 0, sizeof c);
  int rc = cli_common_parse(argc, argv, CLI_OPT_INPUT | CLI_OPT_DIR | CLI_OPT_MODE, NULL, NULL, NULL, &c);
  if (rc != CLI_OK) {
    return rc;
  }
  if (c.help) {
    usage(stdout);
    return CLI_OK;
  }
  eval_job j;
  memset(&j, 0, sizeof j);
  j.c = &c;
  char err[512];
  if (eval_run(&c.params, &c.in, c.dir, c.mode, &j.st, err, sizeof err) != 0) {
    cli_error("eval: %s", err);
    return CLI_USAGE;
  }
  return cli_emit(&c, write_eval, &j, NULL, NULL);
}
