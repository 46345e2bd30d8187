/* options.c - the options every subcommand shares: their table, the
 * command-line parser over getopt_long, and their help text (see cli.h).
 * What is checked after the parse has modules of its own: the output
 * files (outpaths.h) and the parameter set (paramset.h). */
#include <getopt.h>
#include <stdio.h>
#include <string.h>

#include "cli.h"
#include "constraint.h"
#include "outpaths.h"
#include "paramset.h"
#include "parse.h"

enum {
  OPT_PARAMS = 1000,
  OPT_SET,
  OPT_THETA,
  OPT_PHI,
  OPT_TORQUE,
  OPT_DIRECTION,
  OPT_MODE,
  OPT_FORMAT,
  OPT_OUTPUT,
  OPT_GNUPLOT,
  OPT_PLOT,
  OPT_VERBOSE,
  OPT_QUIET,
  OPT_HELP,
  OPT_REFUSED = CLI_OPT_REFUSED /* cli_next_option: a long option given by a prefix */
};
#define MAX_OPTS 64

/* One command line being parsed by cli_common_parse. */
typedef struct parser {
  cli_common *c;
  unsigned accept;
  const cli_extra_opt *extras;
  cli_extra_fn fn;
  void *ctx;
  char **argv;
  const struct option *longopts; /* getopt_long's table, n entries */
  size_t n;
  unsigned given;                     /* bits (code - OPT_PARAMS) of the value options seen */
  unsigned char extra_seen[MAX_OPTS]; /* by index in extras */
} parser;

/* Takes shared option code (its long form's) with its value arg (NULL for
 * a flag); CLI_OK or CLI_USAGE (message printed). */
typedef int (*opt_handler)(parser *p, int code, const char *arg);

int cli_number_option(const char *sub, const char *opt, const char *arg, double *out) {
  cli_num_status st = cli_parse_double(arg, out);
  if (st != CLI_NUM_OK) {
    cli_error("%s: --%s: '%s' %s", sub, opt, arg, cli_num_status_text(st));
    return CLI_USAGE;
  }
  return CLI_OK;
}

static int number_opt(const cli_common *c, const char *opt, const char *arg, double *out) {
  return cli_number_option(c->sub, opt, arg, out);
}

/* --theta or --phi: a number in the angle's range, where the model is
 * regular.  An angle in degrees by mistake would otherwise be taken as
 * radians and give numbers for a pose never meant. */
static int angle_opt(const cli_common *c, cli_angle a, const char *arg, double *out) {
  const char *opt = a == CLI_ANGLE_THETA ? "theta" : "phi";
  double v = 0.0;
  if (number_opt(c, opt, arg, &v) != CLI_OK) {
    return CLI_USAGE;
  }
  char why[256];
  if (cli_angle_check(a, v, why, sizeof why) != 0 ||
      (a == CLI_ANGLE_THETA && cli_theta_usable(v, why, sizeof why) != 0)) {
    cli_error("%s: --%s %s: %s", c->sub, opt, arg, why);
    return CLI_USAGE;
  }
  *out = v;
  return CLI_OK;
}

/* -h/--help, -q/--quiet, -v/--verbose. */
static int on_flag(parser *p, int code, const char *arg) {
  (void)arg;
  if (code == OPT_HELP) {
    p->c->help = 1;
  } else if (code == OPT_QUIET) {
    p->c->quiet = 1;
  } else {
    p->c->verbose = 1;
  }
  return CLI_OK;
}

/* --params, -o/--output, --gnuplot, --plot: file names, checked once the
 * whole command line is read. */
static int on_file(parser *p, int code, const char *arg) {
  cli_common *c = p->c;
  if (code == OPT_PARAMS) {
    c->params_path = arg;
  } else if (code == OPT_OUTPUT) {
    c->output = arg;
  } else if (code == OPT_GNUPLOT) {
    c->gnuplot = arg;
  } else {
    c->plot = arg;
  }
  return CLI_OK;
}

/* --set KEY=VALUE, repeatable: applied (and each key checked to be given
 * once) when the parameters are loaded. */
static int on_set(parser *p, int code, const char *arg) {
  (void)code;
  cli_common *c = p->c;
  if (c->nsets >= CLI_MAX_SETS) {
    cli_error("%s: too many --set options (at most %d)", c->sub, CLI_MAX_SETS);
    return CLI_USAGE;
  }
  c->sets[c->nsets++] = arg;
  return CLI_OK;
}

/* --theta, --phi, --torque: the input point. */
static int on_input(parser *p, int code, const char *arg) {
  cli_common *c = p->c;
  double v = 0.0;
  if (code == OPT_THETA) {
    if (angle_opt(c, CLI_ANGLE_THETA, arg, &v) != CLI_OK)
      return CLI_USAGE;
    c->in.theta_rad = v;
    c->theta_given = 1;
  } else if (code == OPT_PHI) {
    if (angle_opt(c, CLI_ANGLE_PHI, arg, &v) != CLI_OK)
      return CLI_USAGE;
    c->in.phi_rad = v;
    c->phi_given = 1;
  } else {
    if (number_opt(c, "torque", arg, &v) != CLI_OK)
      return CLI_USAGE;
    c->in.torque_Nm = v;
    c->torque_given = 1;
  }
  return CLI_OK;
}

/* --direction, --mode, --format: one word of a list (names.h). */
static int on_choice(parser *p, int code, const char *arg) {
  cli_common *c = p->c;
  if (code == OPT_DIRECTION) {
    if (cli_parse_direction(arg, &c->dir) != 0) {
      cli_error("%s: --direction: '%s' is not forward, backward or rest", c->sub, arg);
      return CLI_USAGE;
    }
    c->dir_given = 1;
  } else if (code == OPT_MODE) {
    if (cli_parse_mode(arg, &c->mode) != 0) {
      cli_error("%s: --mode: '%s' is not push, lift-push or lift-pull", c->sub, arg);
      return CLI_USAGE;
    }
    c->mode_given = 1;
  } else {
    const int npy = (p->accept & CLI_OPT_NPY) != 0u;
    if (cli_parse_format(arg, npy, &c->format) != 0) {
      cli_error("%s: --format: '%s' is not table, csv%s or json", c->sub, arg, npy ? ", npy" : "");
      return CLI_USAGE;
    }
  }
  return CLI_OK;
}

typedef struct common_opt {
  const char *name;
  int has_arg;
  int code;
  unsigned need; /* CLI_OPT_* bit that enables it; 0 = always */
  opt_handler handle;
} common_opt;

static const common_opt common_opts[] = {
    {"params", 1, OPT_PARAMS, 0, on_file},
    {"set", 1, OPT_SET, 0, on_set},
    {"theta", 1, OPT_THETA, CLI_OPT_INPUT, on_input},
    {"phi", 1, OPT_PHI, CLI_OPT_INPUT, on_input},
    {"torque", 1, OPT_TORQUE, CLI_OPT_INPUT, on_input},
    {"direction", 1, OPT_DIRECTION, CLI_OPT_DIR, on_choice},
    {"mode", 1, OPT_MODE, CLI_OPT_MODE, on_choice},
    {"format", 1, OPT_FORMAT, 0, on_choice},
    {"output", 1, OPT_OUTPUT, 0, on_file},
    {"gnuplot", 1, OPT_GNUPLOT, CLI_OPT_PLOT, on_file},
    {"plot", 1, OPT_PLOT, CLI_OPT_PLOT, on_file},
    {"verbose", 0, OPT_VERBOSE, 0, on_flag},
    {"quiet", 0, OPT_QUIET, 0, on_flag},
    {"help", 0, OPT_HELP, 0, on_flag},
};
#define N_COMMON (sizeof common_opts / sizeof common_opts[0])

/* The shared option of code (a long option's, or a short option's
 * letter), or NULL when code is a subcommand's. */
static const common_opt *common_opt_of(int code) {
  switch (code) {
  case 'h': code = OPT_HELP; break;
  case 'q': code = OPT_QUIET; break;
  case 'v': code = OPT_VERBOSE; break;
  case 'o': code = OPT_OUTPUT; break;
  default: break;
  }
  for (size_t i = 0; i < N_COMMON; ++i) {
    if (common_opts[i].code == code)
      return &common_opts[i];
  }
  return NULL;
}

int cli_check_varied(const cli_common *c, const char *name, const char *axis) {
  /* A varied quantity given a fixed value too: one of the two would be
   * silently ignored (the --vary axis wins), so the run would not be the
   * one asked for. */
  const char *input = NULL;
  if (strcmp(name, "theta") == 0 && c->theta_given) {
    input = "--theta";
  } else if (strcmp(name, "phi") == 0 && c->phi_given) {
    input = "--phi";
  } else if (strcmp(name, "torque") == 0 && c->torque_given) {
    input = "--torque";
  }
  if (input != NULL) {
    cli_error("%s: %s and %s exclude each other (%s is either varied or fixed)", c->sub, axis,
              input, name);
    return CLI_USAGE;
  }
  size_t klen = strlen(name);
  for (size_t i = 0; i < c->nsets; ++i) {
    if (strncmp(c->sets[i], name, klen) == 0 && c->sets[i][klen] == '=') {
      cli_error("%s: %s and --set %s exclude each other (%s is either varied or fixed)", c->sub,
                axis, c->sets[i], name);
      return CLI_USAGE;
    }
  }
  return CLI_OK;
}

/* 1 when the command-line element elt, which getopt_long took as a long
 * option, spells one of longopts[0..n) in full (before any "=VALUE").
 * getopt_long also takes any unique prefix (--tor for --torque); the man
 * page promises that an option not listed is a usage error, and a prefix
 * silently becomes another option (--theta as --theta-grid). */
static int long_name_exact(const struct option *longopts, size_t n, const char *elt) {
  if (strncmp(elt, "--", 2) != 0) {
    return 1; /* a short option: no prefixes there */
  }
  const char *name = elt + 2;
  size_t len = strcspn(name, "=");
  for (size_t i = 0; i < n; ++i) {
    if (strlen(longopts[i].name) == len && strncmp(longopts[i].name, name, len) == 0) {
      return 1;
    }
  }
  return 0;
}

int cli_next_option(const char *sub, int argc, char **argv, const char *shortopts,
                    const struct option *longopts, size_t n) {
  int longindex = -1;
  int code = getopt_long(argc, argv, shortopts, longopts, &longindex);
  if (code == -1) {
    return -1;
  }
  /* The element getopt_long just read: a value given as the next element
   * is argv[optind - 1] itself (the same pointer), the option before it. */
  const char *elt = optind >= 2 && optarg != NULL && optarg == argv[optind - 1] ? argv[optind - 2]
                                                                                : argv[optind - 1];
  /* optopt is the letter for a short option's error, a long option's code
   * (or 0, unknown) for a long one's */
  int is_long = longindex >= 0 || ((code == '?' || code == ':') && !(optopt > ' ' && optopt < 127));
  if (is_long && !long_name_exact(longopts, n, elt)) {
    cli_error("%s: unknown option '%s' (see %s %s --help)", sub, elt, CLI_PROG, sub);
    return OPT_REFUSED;
  }
  return code;
}

static cli_describe_fn describer;
static void *describer_ctx;

void cli_set_describer(cli_describe_fn fn, void *ctx) {
  describer = fn;
  describer_ctx = ctx;
}

static void describe(const char *sub, unsigned accept, const struct option *longopts, size_t n) {
  cli_extra_opt opts[MAX_OPTS];
  for (size_t i = 0; i < n; ++i) {
    opts[i] = (cli_extra_opt){longopts[i].name, longopts[i].has_arg, longopts[i].val, 0};
  }
  describer(sub, accept, opts, n, describer_ctx);
}

/* getopt_long's table of the options a subcommand accepts, terminated;
 * returns how many. */
static size_t build_longopts(unsigned accept, const cli_extra_opt *extras,
                             struct option *longopts) {
  size_t n = 0;
  for (size_t i = 0; i < N_COMMON; ++i) {
    if (common_opts[i].need == 0 || (accept & common_opts[i].need) != 0) {
      longopts[n++] =
          (struct option){common_opts[i].name, common_opts[i].has_arg, NULL, common_opts[i].code};
    }
  }
  for (size_t i = 0; extras != NULL && extras[i].name != NULL && n + 1 < MAX_OPTS; ++i) {
    longopts[n++] = (struct option){extras[i].name, extras[i].has_arg, NULL, extras[i].code};
  }
  longopts[n] = (struct option){NULL, 0, NULL, 0};
  return n;
}

/* A shared option with a value given twice: the first would be silently
 * ignored (--set is repeatable; each key once, checked later). */
static int note_given(parser *p, int code) {
  const int short_o = code == 'o';
  const int opt = short_o ? OPT_OUTPUT : code;
  if (opt < OPT_PARAMS || opt > OPT_PLOT || opt == OPT_SET) {
    return CLI_OK;
  }
  unsigned bit = 1u << (opt - OPT_PARAMS);
  if ((p->given & bit) != 0u) {
    const common_opt *o = common_opt_of(opt);
    if (short_o) {
      cli_error("%s: option '-o/--output' given twice", p->c->sub);
    } else {
      cli_error("%s: option '--%s' given twice", p->c->sub, o != NULL ? o->name : "?");
    }
    return CLI_USAGE;
  }
  p->given |= bit;
  return CLI_OK;
}

int cli_option_error(const char *sub, int code, char **argv, const struct option *longopts,
                     size_t n) {
  if (code == ':') {
    cli_error("%s: option '%s' needs a value (see %s %s --help)", sub, argv[optind - 1], CLI_PROG,
              sub);
  } else if (optopt > ' ' && optopt < 127) {
    cli_error("%s: unknown option '-%c' (see %s %s --help)", sub, optopt, CLI_PROG, sub);
  } else if (optopt != 0) {
    /* getopt_long sets optopt to the option's code also for a long option
     * given a value it does not take (--quiet=1): a code is not a letter. */
    const char *name = "?";
    for (size_t i = 0; i < n; ++i) {
      if (longopts[i].val == optopt)
        name = longopts[i].name;
    }
    cli_error("%s: option '--%s' takes no value (see %s %s --help)", sub, name, CLI_PROG, sub);
  } else {
    cli_error("%s: unknown option '%s' (see %s %s --help)", sub, argv[optind - 1], CLI_PROG, sub);
  }
  return CLI_USAGE;
}

/* A subcommand's option: a value given twice is refused unless the option
 * is repeatable; then its handler takes it (and prints its own message). */
static int on_extra(parser *p, int code, const char *arg) {
  for (size_t i = 0; p->extras != NULL && p->extras[i].name != NULL && i < MAX_OPTS; ++i) {
    const cli_extra_opt *e = &p->extras[i];
    if (e->code != code || !e->has_arg || e->repeatable)
      continue;
    if (p->extra_seen[i]) {
      cli_error("%s: option '--%s' given twice", p->c->sub, e->name);
      return CLI_USAGE;
    }
    p->extra_seen[i] = 1;
  }
  if (p->fn == NULL) {
    cli_error("%s: option '%s' is not handled", p->c->sub, p->argv[optind - 1]);
    return CLI_USAGE;
  }
  return p->fn(code, arg, p->ctx) == CLI_OK ? CLI_OK : CLI_USAGE;
}

/* One option getopt_long returned, with its value arg. */
static int take_option(parser *p, int code, const char *arg) {
  if (code == '?' || code == ':') {
    return cli_option_error(p->c->sub, code, p->argv, p->longopts, p->n);
  }
  if (note_given(p, code) != CLI_OK) {
    return CLI_USAGE;
  }
  const common_opt *o = common_opt_of(code);
  return o != NULL ? o->handle(p, o->code, arg) : on_extra(p, code, arg);
}

static void set_defaults(cli_common *c, const char *sub) {
  c->sub = sub;
  c->in.theta_rad = 1.0;
  c->in.phi_rad = 0.1;
  c->in.torque_Nm = 10.0;
  c->dir = SPARKY_DIR_FORWARD;
  c->mode = SPARKY_MODE_PUSH;
}

/* After the options: no positional argument; then, unless --help, the
 * options together, the output files and the parameters. */
static int finish(const parser *p, int argc) {
  cli_common *c = p->c;
  if (optind < argc) {
    cli_error("%s: unexpected argument '%s' (see %s %s --help)", c->sub, p->argv[optind], CLI_PROG,
              c->sub);
    return CLI_USAGE;
  }
  if (c->help) {
    return CLI_OK;
  }
  if (c->quiet && c->verbose) {
    cli_error("%s: -q/--quiet and -v/--verbose exclude each other", c->sub);
    return CLI_USAGE;
  }
  if (cli_outputs_check(c) != CLI_OK) {
    return CLI_USAGE;
  }
  return cli_paramset_load(c);
}

int cli_common_parse(int argc, char **argv, unsigned accept, const cli_extra_opt *extras,
                     cli_extra_fn fn, void *ctx, cli_common *c) {
  struct option longopts[MAX_OPTS];
  size_t n = build_longopts(accept, extras, longopts);
  if (describer != NULL) {
    describe(argv[0], accept, longopts, n);
    return CLI_USAGE;
  }
  set_defaults(c, argv[0]);
  parser p = {.c = c,
              .accept = accept,
              .extras = extras,
              .fn = fn,
              .ctx = ctx,
              .argv = argv,
              .longopts = longopts,
              .n = n};
  optind = 1;
  opterr = 0;
  int code;
  while ((code = cli_next_option(c->sub, argc, argv, ":hqvo:", longopts, n)) != -1) {
    if (code == OPT_REFUSED || take_option(&p, code, optarg) != CLI_OK)
      return CLI_USAGE;
  }
  return finish(&p, argc);
}

void cli_print_common_help(FILE *f, unsigned accept) {
  fputs("Parameters:\n"
        "  --params FILE        parameter file, `key = value` lines, # comments, at most\n"
        "                       1 MiB of text (default: $SPARKY_DYN_PARAMS, else the Sparky\n"
        "                       set beside the program; -v names the file used); a first\n"
        "                       line `base = default` or `base = FILE` (relative to the\n"
        "                       file) lets it give only the keys it overrides\n"
        "  --set KEY=VALUE      override one parameter (repeatable, each key once); keys:\n"
        "                       m1 m2 M r1 r2 l2 mu3 g e_x e_y l_L mu_w mu_L T_max eq6_inertia\n",
        f);
  if (accept & CLI_OPT_INPUT) {
    fputs("Inputs:\n"
          "  --theta RAD          link angle at the contact, from vertical, in (0, pi) with\n"
          "                       sin(theta) >= 1e-3 (default 1.0)\n"
          "  --phi RAD            torso lean, from vertical, in (-pi/2, pi/2) (default 0.1)\n"
          "  --torque NM          motor torque, both wheels (default 10)\n",
          f);
  }
  /* Only envelope's direction follows the mode: another command's help
   * must not describe it. */
  if ((accept & CLI_OPT_DIR) && (accept & CLI_HELP_DIR_BY_MODE)) {
    fputs(
        "  --direction D        forward|backward|rest: sign of Coulomb friction (default forward;\n"
        "                       backward with --mode lift-pull)\n",
        f);
  } else if (accept & CLI_OPT_DIR) {
    fputs("  --direction D        forward|backward|rest: sign of Coulomb friction (default "
          "forward)\n",
          f);
  }
  if (accept & CLI_OPT_MODE) {
    fputs("  --mode M             push|lift-push|lift-pull contact strategy (default push)\n", f);
  }
  fputs((accept & CLI_OPT_NPY) != 0u ? "Output:\n  --format F           table|csv|json|npy "
                                       "(default: table on a terminal, else csv)\n"
                                     : "Output:\n  --format F           table|csv|json (default: "
                                       "table on a terminal, else csv)\n",
        f);
  fputs("  -o, --output FILE    write the data to FILE (whole or not at all; a device or\n"
        "                       FIFO is written directly; a symlink's target is replaced;\n"
        "                       - is standard output)\n",
        f);
  if (accept & CLI_OPT_PLOT) {
    fputs("  --gnuplot FILE.gp    also write a gnuplot script (data beside it, FILE.csv, if no\n"
          "                       --output; it draws FILE.png if no --plot; neither may\n"
          "                       replace an existing file)\n"
          "  --plot FILE.png|svg  render the plot with gnuplot (its messages only on failure\n"
          "                       or with -v); all outputs are written only if all succeed\n",
          f);
  }
  fputs("  -q, --quiet          no notes on stderr (errors only; not even the lines that\n"
        "                       name violated constraints)\n"
        "  -v, --verbose        extra notes on stderr (not with -q)\n"
        "  -h, --help           this help\n",
        f);
  cli_constraint_print_help(f);
}
