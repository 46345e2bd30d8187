/* cmd_eval.c - `sparky-dyn eval`: one forward evaluation. */
#include <stdio.h>
#include <string.h>

#include "cli.h"
#include "constraint.h"
#include "eval_core.h"
#include "fmt_shortest.h"
#include "gnuplot.h"
#include "output.h"
#include "parse.h"
#include "statecols.h"

enum { O_ACCEL = 1 };
static const cli_extra_opt extras[] = {{"accel", 1, O_ACCEL, 0}, {NULL, 0, 0, 0}};

static void usage(FILE *f) {
  fputs("Usage: " CLI_PROG " eval [options]\n"
        "One forward evaluation of the Sparky model: the acceleration a, the eight internal\n"
        "forces, the centre of pressure, every constraint's flag and margin (SI units).\n"
        "CSV columns: theta,phi,torque,direction,mode, then a,N_x,N_y,F_Wx,F_Wy,F_Lx,F_Ly,\n"
        "F_Ox,F_Oy,x_p,h_L,flags,flag_bits,feasible,margin_* (see sparky-dyn(1)).\n"
        "Exit 0 also when a constraint is violated (see flags); 2 when the input makes the\n"
        "model singular (e.g. theta = 0).  Each violated constraint is also said on stderr\n"
        "(not with --quiet), one line each: its name, its margin with the unit, and what\n"
        "it means for the robot and the box, e.g.\n"
        "  sparky-dyn: eval: slip violated, margin -8.46823 N: the wheels slip on the floor: ...\n"
        "(with --accel: \"violated by the torque found, T N*m for a = A m/s^2\").\n\n"
        "  --accel A            inverse dynamics: the torque that gives acceleration A\n"
        "                       (m/s^2, instead of --torque; not with --direction rest,\n"
        "                       where the torque does not move the box), then the\n"
        "                       evaluation at it; constraints are not applied (see flags)\n",
        f);
  cli_print_common_help(f, CLI_OPT_INPUT | CLI_OPT_DIR | CLI_OPT_MODE);
}

typedef struct accel_opt {
  int given;
  double a_mps2;
} accel_opt;

static int on_opt(int code, const char *arg, void *ctx) {
  accel_opt *o = ctx;
  (void)code; /* O_ACCEL, the only one */
  o->given = 1;
  return cli_number_option("eval", "accel", arg, &o->a_mps2);
}

/* The torque for acceleration a at c's configuration into c->in.torque_Nm
 * (sparky_inverse).  CLI_OK, or CLI_USAGE with the reason said. */
static int torque_for(cli_common *c, double a_mps2) {
  char b0[FMT_SHORTEST_BUF], b1[FMT_SHORTEST_BUF];
  if (c->torque_given) {
    cli_error("eval: --accel and --torque exclude each other (give one)");
    return CLI_USAGE;
  }
  if (c->dir == SPARKY_DIR_REST) {
    cli_error("eval: --accel with --direction rest: the box does not move, so no torque sets its "
              "acceleration (give forward or backward)");
    return CLI_USAGE;
  }
  sparky_real T = 0.0;
  uint32_t flags = sparky_inverse(&c->params, &c->in, c->dir, (sparky_real)a_mps2, &T);
  if ((flags & SPARKY_FLAGS_INVALID) != 0u) {
    char b2[FMT_SHORTEST_BUF], why[512];
    cli_error("eval: theta=%s phi=%s accel=%s: no torque gives this acceleration (%s)",
              fmt_num(b0, (double)c->in.theta_rad), fmt_num(b1, (double)c->in.phi_rad),
              fmt_num(b2, a_mps2), eval_invalid_text(flags, why, sizeof why));
    return CLI_USAGE;
  }
  c->in.torque_Nm = T;
  if (c->verbose) {
    (void)fprintf(stderr, "sparky-dyn: eval: torque %s N*m gives a = %s m/s^2 (inverse dynamics)\n",
                  fmt_num(b0, (double)T), fmt_num(b1, a_mps2));
  }
  return CLI_OK;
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
  accel_opt acc = {0, 0.0};
  int rc = cli_common_parse(argc, argv, CLI_OPT_INPUT | CLI_OPT_DIR | CLI_OPT_MODE, extras, on_opt,
                            &acc, &c);
  if (rc != CLI_OK) {
    return rc;
  }
  if (c.help) {
    usage(stdout);
    return CLI_OK;
  }
  if (acc.given && torque_for(&c, acc.a_mps2) != CLI_OK) {
    return CLI_USAGE;
  }
  eval_job j;
  memset(&j, 0, sizeof j);
  j.c = &c;
  char err[512];
  if (eval_run(&c.params, &c.in, c.dir, c.mode, &j.st, err, sizeof err) != 0) {
    cli_error("eval: %s", err);
    return CLI_USAGE;
  }
  rc = cli_emit(&c, write_eval, &j, NULL, NULL);
  if (rc == CLI_OK && !c.quiet) {
    /* A violated constraint is a result (exit 0), so it is said here, not
     * left to a flags column the user may not read. */
    char by[160];
    if (acc.given) {
      (void)snprintf(by, sizeof by, "by the torque found, %.6g N*m for a = %.6g m/s^2",
                     (double)c.in.torque_Nm, acc.a_mps2);
    }
    /* a failed write to stderr has nowhere to be reported */
    (void)cli_report_state(stderr, "eval", acc.given ? by : NULL, c.mode, &j.st);
  }
  return rc;
}
