/*
 * cli.h - shared pieces of the sparky-dyn command: exit codes, messages,
 * the options every subcommand understands.
 *
 * The CLI owns user interaction and files; every number it prints comes from
 * the library (sparky.h).  Exit status: CLI_OK (0) success, CLI_RUNTIME (1) a
 * failure while running (integrator, gnuplot, I/O), CLI_USAGE (2) bad command
 * line or bad input file; simulate's 3 and 4 below.  Data go to stdout (or
 * --output), diagnostics to stderr; nothing is printed on stderr unless
 * something goes wrong, --verbose asks for notes (simulate's events among
 * them), or the user must know it: a result breaks a physical constraint or
 * has no physical solution, a controller saturated (the violation reports
 * of constraint.h and sim_report.h), eq6_inertia = -1 (the source's printed
 * Eq. 6) is in force (a one-line note); all of these silenced by --quiet;
 * and the progress bars of sweep and simulate on a terminal (progress.h).
 * Messages are message.h's, the names of modes, directions, flags and
 * formats names.h's (both included here); what cli_common_parse checks after
 * the options has its own modules: the output files (outpaths.h) and the
 * parameter set (paramset.h).
 */
#ifndef SPARKY_CLI_CLI_H
#define SPARKY_CLI_CLI_H

#include <stddef.h>
#include <stdio.h>

#include "message.h"
#include "names.h"
#include "sparky/sparky.h"

/** simulate only: CLI_VIOLATION (3) --on-violation fail ended the run at
 *  a constraint violation; CLI_JAM (4) the motion jammed (no physical
 *  solution to continue); CLI_MODEL_END (5, --model full) the bodies
 *  reached what the model does not model (the robot falls, the box falls
 *  over, the wheels lift...).  In each the rows up to there are written. */
enum {
  CLI_OK = 0,
  CLI_RUNTIME = 1,
  CLI_USAGE = 2,
  CLI_VIOLATION = 3,
  CLI_JAM = 4,
  CLI_MODEL_END = 5
};

/** Upper bound on --set options on one command line. */
#define CLI_MAX_SETS 64

/** Options shared by the subcommands (filled by cli_common_parse). */
typedef struct cli_common {
  const char *sub;                /**< subcommand name, for messages */
  const char *params_path;        /**< --params FILE, or NULL for the default set */
  const char *sets[CLI_MAX_SETS]; /**< --set KEY=VALUE, in order */
  size_t nsets;
  sparky_params params;                     /**< loaded, --set applied, validated */
  char params_used[4096];                   /**< the file actually read */
  sparky_input in;                          /**< --theta (rad), --phi (rad), --torque (N*m) */
  int theta_given, phi_given, torque_given; /**< the option was on the command line */
  sparky_direction dir;                     /**< --direction */
  int dir_given;
  sparky_mode mode; /**< --mode */
  int mode_given;
  cli_format format;   /**< --format; resolved by cli_resolve_format */
  const char *output;  /**< --output FILE, or NULL for stdout */
  const char *gnuplot; /**< --gnuplot FILE.gp, or NULL */
  const char *plot;    /**< --plot FILE.png|svg, or NULL */
  int verbose, quiet;
  int help;
} cli_common;

/** Which shared options a subcommand accepts (bit set). */
enum {
  CLI_OPT_INPUT = 1 << 0, /* --theta --phi --torque */
  CLI_OPT_DIR = 1 << 1,   /* --direction */
  CLI_OPT_MODE = 1 << 2,  /* --mode */
  CLI_OPT_PLOT = 1 << 3,  /* --gnuplot --plot */
  CLI_OPT_ALL = 0xf,
  CLI_OPT_NPY = 1 << 4, /* --format npy (not in CLI_OPT_ALL) */
  CLI_HELP_DIR_BY_MODE =
      1 << 5 /* help text only: --direction's default follows --mode (envelope) */
};

/** A subcommand-specific long option: name, whether it takes an argument
 *  (0/1), the code handed back to the subcommand's handler, and whether an
 *  option with a value may be given more than once (0: a second one is a
 *  usage error, as for the shared options; 1: the handler decides, e.g.
 *  sweep's two --vary axes). */
typedef struct cli_extra_opt {
  const char *name;
  int has_arg;
  int code;
  int repeatable;
} cli_extra_opt;

/** Handler for subcommand options; returns CLI_OK or CLI_USAGE (after
 *  printing the error). */
typedef int (*cli_extra_fn)(int code, const char *arg, void *ctx);

/** Parse argv (argv[0] is the subcommand name): shared options and the
 *  subcommand's extras.  Then, unless --help was given: check the output
 *  paths before anything is computed (writable directory, not a directory,
 *  --plot extension, -o/--plot/--gnuplot and the files derived from them all
 *  different, none the parameter file; -q with -v is an error), and load the
 *  parameters (file + --set + validation; an invalid value is reported as
 *  FILE:LINE: key 'K': reason, or --set K=V: reason; a key given twice with
 *  --set is an error).  Positional arguments are rejected.  With
 *  eq6_inertia = -1 in force and no -q, a one-line note on stderr says so.
 *  Returns CLI_OK or CLI_USAGE (message printed). */
int cli_common_parse(int argc, char **argv, unsigned accept, const cli_extra_opt *extras,
                     cli_extra_fn fn, void *ctx, cli_common *c);

struct option; /* <getopt.h> */

/** What cli_next_option returns for a refused option. */
enum { CLI_OPT_REFUSED = -2 };

/** getopt_long(argc, argv, shortopts, longopts) of the options
 *  longopts[0..n) (terminated), which the caller has reset (optind = 1,
 *  opterr = 0): the next option's code, '?' or ':' as getopt_long gives
 *  them, -1 at the end; or CLI_OPT_REFUSED, after the usage error "sub:
 *  unknown option '--pre' (see sparky-dyn sub --help)", for a long option
 *  given by a mere prefix of its name (getopt_long takes any unique one: a
 *  prefix would silently become another option, --theta as --theta-grid). */
int cli_next_option(const char *sub, int argc, char **argv, const char *shortopts,
                    const struct option *longopts, size_t n);

/** The usage error for cli_next_option's '?' (an unknown option, or a
 *  value given to a flag) or ':' (a value missing), said as "sub: ... (see
 *  sparky-dyn sub --help)"; longopts[0..n) names the option of a code.
 *  Returns CLI_USAGE. */
int cli_option_error(const char *sub, int code, char **argv, const struct option *longopts,
                     size_t n);

/** Receives the long options a subcommand accepts (shared and its own, n
 *  of them; code and repeatable as given to getopt_long) and its accept
 *  bits; see cli_set_describer. */
typedef void (*cli_describe_fn)(const char *sub, unsigned accept, const cli_extra_opt *opts,
                                size_t n, void *ctx);

/** While fn is not NULL, cli_common_parse parses nothing: it hands fn the
 *  options it would accept and returns CLI_USAGE, so that a subcommand run
 *  then stops there.  `sparky-dyn completion` reads every subcommand's
 *  options so, from the tables the parser itself uses. */
void cli_set_describer(cli_describe_fn fn, void *ctx);

/** Usage error (message printed, CLI_USAGE returned) when the quantity
 *  name, varied by a --vary axis, is also fixed on the command line: by
 *  --theta, --phi or --torque, or by a --set of that key; else CLI_OK.
 *  axis names the axis in the message (e.g. "--vary M"). */
int cli_check_varied(const cli_common *c, const char *name, const char *axis);

/** Parse the number of option --opt of subcommand sub (cli_parse_double's
 *  rules) into *out.  CLI_OK, or CLI_USAGE after the one-line message
 *  "sub: --opt: 'arg' why". */
int cli_number_option(const char *sub, const char *opt, const char *arg, double *out);

/** Help text of the shared options (printed by each subcommand's --help). */
void cli_print_common_help(FILE *f, unsigned accept);

/* Subcommands: argv[0] is the subcommand's name. */
int cmd_eval(int argc, char **argv);
int cmd_simulate(int argc, char **argv);
int cmd_sweep(int argc, char **argv);
int cmd_push_pull(int argc, char **argv);
int cmd_envelope(int argc, char **argv);
int cmd_can(int argc, char **argv);
int cmd_gains(int argc, char **argv);
int cmd_plant(int argc, char **argv);

/** For the shell completion: the i-th subcommand of `can` ("send", "param
 *  get", ...) with its options in *opts (" --iface --node ... "), NULL past
 *  the last (cli/can/can_util.c). */
const char *cmd_can_subcommand(size_t i, const char **opts);

/** 1 when the `can` option opt ("--iface") takes a value, 0 when it is a
 *  flag, -1 when there is no such option. */
int cmd_can_option_takes_value(const char *opt);

#endif
