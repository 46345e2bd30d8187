/* options.c - the options every subcommand shares (see cli.h). */
#include <getopt.h>
#include <limits.h>
#include <sys/stat.h>
#include <stdarg.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "atomic.h"
#include "cli.h"
#include "constraint.h"
#include "paramfile.h"
#include "parse.h"

/* Writes msg with every control byte as \xNN: file contents and
 * arguments quoted in a message could otherwise move the cursor, recolour
 * or clear the user's terminal, or split the one-line message. */
static void put_escaped(const char *msg, FILE *f) {
  for (const unsigned char *p = (const unsigned char *)msg; *p != '\0'; ++p) {
    if (*p < 0x20u || *p == 0x7fu) {
      fprintf(f, "\\x%02x", (unsigned)*p);
    } else {
      fputc(*p, f);
    }
  }
}

void cli_error(const char *fmt, ...) {
  char small[1024];
  va_list ap;
  va_start(ap, fmt);
  va_list again;
  va_copy(again, ap);
  int n = vsnprintf(small, sizeof small, fmt, ap);
  va_end(ap);
  char *msg = small;
  if (n >= (int)sizeof small) {
    char *big = malloc((size_t)n + 1u);
    if (big != NULL && vsnprintf(big, (size_t)n + 1u, fmt, again) == n) {
      msg = big;
    } else {
      free(big); /* the first 1023 bytes are shown */
    }
  }
  va_end(again);
  fputs(CLI_PROG ": ", stderr);
  put_escaped(n < 0 ? "(message could not be formatted)" : msg, stderr);
  fputc('\n', stderr);
  if (msg != small) {
    free(msg);
  }
}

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

typedef struct common_opt {
  const char *name;
  int has_arg;
  int code;
  unsigned need; /* CLI_OPT_* bit that enables it; 0 = always */
} common_opt;

static const common_opt common_opts[] = {
    {"params", 1, OPT_PARAMS, 0},       {"set", 1, OPT_SET, 0},
    {"theta", 1, OPT_THETA, CLI_OPT_INPUT}, {"phi", 1, OPT_PHI, CLI_OPT_INPUT},
    {"torque", 1, OPT_TORQUE, CLI_OPT_INPUT}, {"direction", 1, OPT_DIRECTION, CLI_OPT_DIR},
    {"mode", 1, OPT_MODE, CLI_OPT_MODE}, {"format", 1, OPT_FORMAT, 0},
    {"output", 1, OPT_OUTPUT, 0},       {"gnuplot", 1, OPT_GNUPLOT, CLI_OPT_PLOT},
    {"plot", 1, OPT_PLOT, CLI_OPT_PLOT}, {"verbose", 0, OPT_VERBOSE, 0},
    {"quiet", 0, OPT_QUIET, 0},         {"help", 0, OPT_HELP, 0},
};
#define N_COMMON (sizeof common_opts / sizeof common_opts[0])
#define MAX_OPTS 64

int cli_parse_mode(const char *s, sparky_mode *m) {
  for (int i = 0; i < SPARKY_MODE_COUNT; ++i) {
    if (strcmp(s, sparky_mode_name((sparky_mode)i)) == 0) {
      *m = (sparky_mode)i;
      return 0;
    }
  }
  return -1;
}

int cli_parse_direction(const char *s, sparky_direction *d) {
  if (strcmp(s, "forward") == 0) {
    *d = SPARKY_DIR_FORWARD;
  } else if (strcmp(s, "backward") == 0) {
    *d = SPARKY_DIR_BACKWARD;
  } else if (strcmp(s, "rest") == 0) {
    *d = SPARKY_DIR_REST;
  } else {
    return -1;
  }
  return 0;
}

const char *cli_direction_name(sparky_direction d) {
  switch (d) {
  case SPARKY_DIR_FORWARD: return "forward";
  case SPARKY_DIR_BACKWARD: return "backward";
  case SPARKY_DIR_REST: return "rest";
  }
  return "?";
}

const char *cli_flag_names(unsigned flags, char *buf, size_t len) {
  size_t used = 0;
  buf[0] = '\0';
  for (unsigned i = 0; i < SPARKY_FLAG_COUNT; ++i) {
    if ((flags & (1u << i)) == 0u) continue;
    const char *name = sparky_flag_name(1u << i);
    size_t n = strlen(name);
    if (used + n + 2 > len) break;
    if (used > 0) buf[used++] = '|';
    memcpy(buf + used, name, n + 1);
    used += n;
  }
  if (used == 0 && len >= 5) {
    memcpy(buf, "none", 5);
  }
  return buf;
}

cli_format cli_resolve_format(cli_format f, FILE *dest) {
  if (f != CLI_FMT_AUTO) {
    return f;
  }
  return isatty(fileno(dest)) ? CLI_FMT_TABLE : CLI_FMT_CSV;
}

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

/* The last --set of key idx, or -1. */
static long set_of_key(const cli_common *c, size_t idx) {
  long found = -1;
  size_t klen = strlen(cli_param_keys[idx]);
  for (size_t i = 0; i < c->nsets; ++i) {
    if (strncmp(c->sets[i], cli_param_keys[idx], klen) == 0 && c->sets[i][klen] == '=') found = (long)i;
  }
  return found;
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

static size_t key_index(const char *k) {
  for (size_t i = 0; i < CLI_PARAM_COUNT; ++i) {
    if (strcmp(cli_param_keys[i], k) == 0) return i;
  }
  return CLI_PARAM_COUNT;
}

/* An invalid parameter set: name the key and where it was given (the
 * file of the chain of bases that gave it). */
static void explain_invalid(const cli_common *c, const cli_param_origin *o, sparky_error e) {
  for (size_t i = 0; i < CLI_PARAM_COUNT; ++i) {
    char reason[512];
    if (cli_param_key_check(&c->params, i, reason, sizeof reason) == 0) continue;
    long s = set_of_key(c, i);
    size_t l_L = key_index("l_L"), e_y = key_index("e_y");
    if (s < 0 && i == l_L && set_of_key(c, e_y) >= 0) {
      s = set_of_key(c, e_y); /* l_L from the file, made invalid by --set e_y */
    }
    /* l_L from a base, made invalid by an e_y of a file over it */
    size_t k = s < 0 && i == l_L && o->file_of[e_y] < o->file_of[l_L] ? e_y : i;
    if (s >= 0) {
      cli_error("%s: --set %s: %s", c->sub, c->sets[s], reason);
    } else {
      cli_error("%s: %s:%d: key '%s': %s", c->sub, o->files[o->file_of[k]], o->line_of[k],
                cli_param_keys[k], reason);
    }
    return;
  }
  cli_error("%s: %s%s: invalid parameters: %s", c->sub, c->params_used, c->nsets > 0 ? " with --set" : "",
            sparky_error_name(e));
}

static int load_params(cli_common *c) {
  char err[8192];
  for (size_t i = 0; i < c->nsets; ++i) {
    const char *eq = strchr(c->sets[i], '=');
    size_t klen = eq != NULL ? (size_t)(eq - c->sets[i]) : strlen(c->sets[i]);
    for (size_t k = 0; k < i; ++k) {
      if (strncmp(c->sets[k], c->sets[i], klen) == 0 && c->sets[k][klen] == '=' && eq != NULL) {
        cli_error("%s: --set %s: key '%.*s' already set by --set %s", c->sub, c->sets[i], (int)klen, c->sets[i],
                  c->sets[k]);
        return CLI_USAGE;
      }
    }
  }
  if (c->params_path != NULL) {
    snprintf(c->params_used, sizeof c->params_used, "%s", c->params_path);
  } else if (cli_params_default_path(c->params_used, sizeof c->params_used, err, sizeof err) != 0) {
    cli_error("%s: %s", c->sub, err);
    return CLI_USAGE;
  }
  if (c->verbose) {
    fprintf(stderr, CLI_PROG ": %s: parameters from %s\n", c->sub, c->params_used);
  }
  static cli_param_origin origin; /* 33 kB: not on the stack */
  if (cli_params_load_origin(c->params_used, &c->params, &origin, err, sizeof err) != 0) {
    cli_error("%s: %s", c->sub, err);
    return CLI_USAGE;
  }
  for (size_t i = 1; i < origin.nfiles; ++i) {
    if (c->verbose) {
      fprintf(stderr, CLI_PROG ": %s: over the base %s\n", c->sub, origin.files[i]);
    }
    /* a base is an input too: an output must not overwrite it */
    if (cli_check_input(c, "--params' base", origin.files[i]) != CLI_OK) {
      return CLI_USAGE;
    }
  }
  for (size_t i = 0; i < c->nsets; ++i) {
    if (cli_params_set(&c->params, c->sets[i], err, sizeof err) != 0) {
      cli_error("%s: %s", c->sub, err);
      return CLI_USAGE;
    }
  }
  sparky_error e = sparky_params_validate(&c->params);
  if (e != SPARKY_OK) {
    explain_invalid(c, &origin, e);
    return CLI_USAGE;
  }
  return CLI_OK;
}

/* Canonical name of a path that may not exist yet. */
static int canonical(const char *path, char *out, size_t len) {
  char *r = realpath(path, NULL);
  if (r != NULL) {
    int ok = (size_t)snprintf(out, len, "%s", r) < len;
    free(r);
    return ok ? 0 : -1;
  }
  char dir[4096];
  const char *slash = strrchr(path, '/');
  const char *base = slash != NULL ? slash + 1 : path;
  if (slash == NULL) {
    snprintf(dir, sizeof dir, ".");
  } else if (slash == path) {
    snprintf(dir, sizeof dir, "/");
  } else {
    snprintf(dir, sizeof dir, "%.*s", (int)(slash - path), path);
  }
  r = realpath(dir, NULL);
  if (r == NULL) {
    return -1;
  }
  int ok = (size_t)snprintf(out, len, "%s/%s", strcmp(r, "/") == 0 ? "" : r, base) < len;
  free(r);
  return ok ? 0 : -1;
}

int cli_same_file(const char *a, const char *b) {
  struct stat sa, sb;
  if (stat(a, &sa) == 0 && stat(b, &sb) == 0) {
    return sa.st_dev == sb.st_dev && sa.st_ino == sb.st_ino;
  }
  char ca[4200], cb[4200];
  if (canonical(a, ca, sizeof ca) != 0 || canonical(b, cb, sizeof cb) != 0) {
    return strcmp(a, b) == 0;
  }
  return strcmp(ca, cb) == 0;
}

/* The output files of c (option name and path), derived ones included. */
typedef struct out_name {
  const char *opt;
  char path[4200];
} out_name;

static size_t output_names(const cli_common *c, out_name *o) {
  size_t n = 0;
  if (c->output != NULL) {
    o[n].opt = "--output";
    snprintf(o[n++].path, sizeof o[0].path, "%s", c->output);
  }
  if (c->gnuplot != NULL) {
    o[n].opt = "--gnuplot";
    snprintf(o[n++].path, sizeof o[0].path, "%s", c->gnuplot);
  }
  if (c->plot != NULL) {
    o[n].opt = "--plot";
    snprintf(o[n++].path, sizeof o[0].path, "%s", c->plot);
  }
  int data_in_output = c->output != NULL && (c->format == CLI_FMT_AUTO || c->format == CLI_FMT_CSV);
  if (c->gnuplot != NULL) {
    char base[4200];
    snprintf(base, sizeof base, "%s", c->gnuplot);
    size_t len = strlen(base);
    if (len > 3 && strcmp(base + len - 3, ".gp") == 0) base[len - 3] = '\0';
    if (!data_in_output) {
      o[n].opt = "--gnuplot's data file";
      snprintf(o[n++].path, sizeof o[0].path, "%s.csv", base);
    }
    if (c->plot == NULL) {
      o[n].opt = "--gnuplot's image";
      snprintf(o[n++].path, sizeof o[0].path, "%s.png", base);
    }
  } else if (c->plot != NULL && !data_in_output) {
    o[n].opt = "--plot's data file";
    snprintf(o[n++].path, sizeof o[0].path, "%s.data.csv", c->plot);
  }
  return n;
}

int cli_check_input(const cli_common *c, const char *opt, const char *path) {
  out_name o[6];
  size_t n = output_names(c, o);
  for (size_t i = 0; i < n; ++i) {
    if (cli_same_file(path, o[i].path)) {
      cli_error("%s: %s %s is also %s: it would be overwritten", c->sub, opt, path, o[i].opt);
      return CLI_USAGE;
    }
  }
  return CLI_OK;
}

static int has_control_char(const char *s) {
  for (; *s != '\0'; ++s) {
    if ((unsigned char)*s < 0x20 || *s == 0x7f)
      return 1;
  }
  return 0;
}

/* A file named after --gnuplot's (its data, the image its script draws)
 * must not replace one that exists: the user did not name it.  The
 * message says how to name it. */
static int derived_exists(const cli_common *c, const out_name *o) {
  const int data = strcmp(o->opt, "--gnuplot's data file") == 0;
  if (!data && strcmp(o->opt, "--gnuplot's image") != 0) return CLI_OK;
  struct stat st;
  if (lstat(o->path, &st) != 0) return CLI_OK;
  cli_error("%s: --gnuplot %s would %s %s, which exists and was not named: %s", c->sub, c->gnuplot,
            data ? "write its data to" : "have gnuplot draw into", o->path,
            data ? "name it with -o (CSV) to replace it, or choose another --gnuplot name"
                 : "name it with --plot to replace it, or choose another --gnuplot name");
  return CLI_USAGE;
}

/* Before anything is computed: every output can be written, and they are
 * different files. */
static int check_outputs(const cli_common *c) {
  out_name o[6];
  size_t n = output_names(c, o);
  for (size_t i = 0; i < n; ++i) {
    char resolved[4096], err[8192];
    atomic_kind k = atomic_classify(o[i].path, resolved, sizeof resolved, err, sizeof err);
    if (k == ATOMIC_REFUSED) {
      cli_error("%s: %s %s", c->sub, o[i].opt, err);
      return CLI_USAGE;
    }
    if (k == ATOMIC_REPLACE && atomic_probe_create(o[i].path, resolved, err, sizeof err) != 0) {
      cli_error("%s: %s %s", c->sub, o[i].opt, err);
      return CLI_USAGE;
    }
    /* These names are written into a gnuplot script, where a quoted string
     * cannot hold a line break: the rest of the name would run as gnuplot
     * commands (system("...") included). */
    if ((c->plot != NULL || c->gnuplot != NULL) &&
        (has_control_char(o[i].path) || has_control_char(resolved))) {
      cli_error("%s: %s: the file name has a control character (a line break?); with --plot or "
                "--gnuplot it goes into a gnuplot script, which cannot quote it",
                c->sub, o[i].opt);
      return CLI_USAGE;
    }
    if (k == ATOMIC_DIRECT && strcmp(o[i].opt, "--output") != 0) {
      cli_error("%s: %s %s: must be a regular file (only --output may be a device or FIFO)", c->sub, o[i].opt,
                o[i].path);
      return CLI_USAGE;
    }
    for (size_t j = 0; j < i; ++j) {
      if (cli_same_file(o[i].path, o[j].path)) {
        cli_error("%s: %s %s and %s %s are the same file", c->sub, o[j].opt, o[j].path, o[i].opt, o[i].path);
        return CLI_USAGE;
      }
    }
    if (derived_exists(c, &o[i]) != CLI_OK) return CLI_USAGE;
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

/* The parameter file's last check; then, said without --verbose since the
 * printed sign is the wrong physics and a parameter file can bring it in
 * unseen, a note when eq6_inertia = -1 is in force. */
static int params_accepted(const cli_common *c) {
  int rc = cli_check_input(c, "--params", c->params_used);
  if (rc == CLI_OK && !c->quiet && c->params.eq6_inertia < 0.0) {
    fprintf(stderr,
            CLI_PROG
            ": %s: note: eq6_inertia = -1: Eq. 6 as printed in the source (not Newton-Euler; "
            "docs/model.md E5), to reproduce its numbers\n",
            c->sub);
  }
  return rc;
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
      longopts[n++] = (struct option){common_opts[i].name, common_opts[i].has_arg, NULL, common_opts[i].code};
    }
  }
  for (size_t i = 0; extras != NULL && extras[i].name != NULL && n + 1 < MAX_OPTS; ++i) {
    longopts[n++] = (struct option){extras[i].name, extras[i].has_arg, NULL, extras[i].code};
  }
  longopts[n] = (struct option){NULL, 0, NULL, 0};
  return n;
}

int cli_common_parse(int argc, char **argv, unsigned accept, const cli_extra_opt *extras, cli_extra_fn fn,
                     void *ctx, cli_common *c) {
  struct option longopts[MAX_OPTS];
  size_t n = build_longopts(accept, extras, longopts);
  if (describer != NULL) {
    describe(argv[0], accept, longopts, n);
    return CLI_USAGE;
  }

  c->sub = argv[0];
  c->in.theta_rad = 1.0;
  c->in.phi_rad = 0.1;
  c->in.torque_Nm = 10.0;
  c->dir = SPARKY_DIR_FORWARD;
  c->mode = SPARKY_MODE_PUSH;

  optind = 1;
  opterr = 0;
  unsigned given = 0; /* bits (code - OPT_PARAMS) of the value options seen */
  unsigned char extra_seen[MAX_OPTS] = {0}; /* by index in extras */
  int code;
  while ((code = cli_next_option(c->sub, argc, argv, ":hqvo:", longopts, n)) != -1) {
    if (code == OPT_REFUSED)
      return CLI_USAGE;
    const char *arg = optarg;
    /* A shared option with a value given twice: the first would be silently
     * ignored (--set is repeatable; each key once, checked later). */
    if (code >= OPT_PARAMS && code <= OPT_PLOT && code != OPT_SET) {
      unsigned bit = 1u << (code - OPT_PARAMS);
      if ((given & bit) != 0u) {
        const char *name = "?";
        for (size_t i = 0; i < N_COMMON; ++i) {
          if (common_opts[i].code == code) name = common_opts[i].name;
        }
        cli_error("%s: option '--%s' given twice", c->sub, name);
        return CLI_USAGE;
      }
      given |= bit;
    } else if (code == 'o') {
      unsigned bit = 1u << (OPT_OUTPUT - OPT_PARAMS);
      if ((given & bit) != 0u) {
        cli_error("%s: option '-o/--output' given twice", c->sub);
        return CLI_USAGE;
      }
      given |= bit;
    }
    switch (code) {
    case '?':
      /* getopt_long sets optopt to the option's code also for a long option
       * given a value it does not take (--quiet=1): a code is not a letter. */
      if (optopt > ' ' && optopt < 127) {
        cli_error("%s: unknown option '-%c' (see %s %s --help)", c->sub, optopt, CLI_PROG, c->sub);
      } else if (optopt != 0) {
        const char *name = "?";
        for (size_t i = 0; i < n; ++i) {
          if (longopts[i].val == optopt)
            name = longopts[i].name;
        }
        cli_error("%s: option '--%s' takes no value (see %s %s --help)", c->sub, name, CLI_PROG,
                  c->sub);
      } else {
        cli_error("%s: unknown option '%s' (see %s %s --help)", c->sub, argv[optind - 1], CLI_PROG, c->sub);
      }
      return CLI_USAGE;
    case ':':
      cli_error("%s: option '%s' needs a value", c->sub, argv[optind - 1]);
      return CLI_USAGE;
    case 'h':
    case OPT_HELP: c->help = 1; break;
    case 'q':
    case OPT_QUIET: c->quiet = 1; break;
    case 'v':
    case OPT_VERBOSE: c->verbose = 1; break;
    case 'o':
    case OPT_OUTPUT: c->output = arg; break;
    case OPT_PARAMS: c->params_path = arg; break;
    case OPT_SET:
      if (c->nsets >= CLI_MAX_SETS) {
        cli_error("%s: too many --set options (at most %d)", c->sub, CLI_MAX_SETS);
        return CLI_USAGE;
      }
      c->sets[c->nsets++] = arg;
      break;
    case OPT_THETA: {
      double v = 0.0;
      if (angle_opt(c, CLI_ANGLE_THETA, arg, &v) != CLI_OK)
        return CLI_USAGE;
      c->in.theta_rad = v;
      c->theta_given = 1;
      break;
    }
    case OPT_PHI: {
      double v = 0.0;
      if (angle_opt(c, CLI_ANGLE_PHI, arg, &v) != CLI_OK)
        return CLI_USAGE;
      c->in.phi_rad = v;
      c->phi_given = 1;
      break;
    }
    case OPT_TORQUE: {
      double v = 0.0;
      if (number_opt(c, "torque", arg, &v) != CLI_OK) return CLI_USAGE;
      c->in.torque_Nm = v;
      c->torque_given = 1;
      break;
    }
    case OPT_DIRECTION:
      if (cli_parse_direction(arg, &c->dir) != 0) {
        cli_error("%s: --direction: '%s' is not forward, backward or rest", c->sub, arg);
        return CLI_USAGE;
      }
      c->dir_given = 1;
      break;
    case OPT_MODE:
      if (cli_parse_mode(arg, &c->mode) != 0) {
        cli_error("%s: --mode: '%s' is not push, lift-push or lift-pull", c->sub, arg);
        return CLI_USAGE;
      }
      c->mode_given = 1;
      break;
    case OPT_FORMAT:
      if (strcmp(arg, "table") == 0) {
        c->format = CLI_FMT_TABLE;
      } else if (strcmp(arg, "csv") == 0) {
        c->format = CLI_FMT_CSV;
      } else if (strcmp(arg, "json") == 0) {
        c->format = CLI_FMT_JSON;
      } else if (strcmp(arg, "npy") == 0 && (accept & CLI_OPT_NPY) != 0u) {
        c->format = CLI_FMT_NPY;
      } else {
        cli_error("%s: --format: '%s' is not table, csv%s or json", c->sub, arg,
                  (accept & CLI_OPT_NPY) != 0u ? ", npy" : "");
        return CLI_USAGE;
      }
      break;
    case OPT_GNUPLOT: c->gnuplot = arg; break;
    case OPT_PLOT: c->plot = arg; break;
    default:
      /* A subcommand option with a value given twice: the first would be
       * silently overridden (unless the subcommand accepts repeats). */
      for (size_t i = 0; extras != NULL && extras[i].name != NULL && i < MAX_OPTS; ++i) {
        if (extras[i].code != code || !extras[i].has_arg || extras[i].repeatable)
          continue;
        if (extra_seen[i]) {
          cli_error("%s: option '--%s' given twice", c->sub, extras[i].name);
          return CLI_USAGE;
        }
        extra_seen[i] = 1;
      }
      /* a subcommand option: its handler prints its own message */
      if (fn == NULL || fn(code, arg, ctx) != CLI_OK) {
        if (fn == NULL) {
          cli_error("%s: option '%s' is not handled", c->sub, argv[optind - 1]);
        }
        return CLI_USAGE;
      }
      break;
    }
  }
  if (optind < argc) {
    cli_error("%s: unexpected argument '%s' (see %s %s --help)", c->sub, argv[optind], CLI_PROG, c->sub);
    return CLI_USAGE;
  }
  if (c->help) {
    return CLI_OK;
  }
  if (c->quiet && c->verbose) {
    cli_error("%s: -q/--quiet and -v/--verbose exclude each other", c->sub);
    return CLI_USAGE;
  }
  if (c->output != NULL && c->output[0] == '\0') {
    cli_error("%s: -o/--output: empty file name", c->sub);
    return CLI_USAGE;
  }
  if (c->output != NULL && strcmp(c->output, "-") == 0) {
    c->output = NULL; /* the Unix habit: "-" is standard output */
  }
  if (c->gnuplot != NULL && c->gnuplot[0] == '\0') {
    cli_error("%s: --gnuplot: empty file name", c->sub);
    return CLI_USAGE;
  }
  if (c->plot != NULL) {
    size_t len = strlen(c->plot);
    if (!(len > 4 && (strcmp(c->plot + len - 4, ".png") == 0 || strcmp(c->plot + len - 4, ".svg") == 0))) {
      cli_error("%s: --plot: '%s' must end in .png or .svg", c->sub, c->plot);
      return CLI_USAGE;
    }
  }
  if (check_outputs(c) != CLI_OK) {
    return CLI_USAGE;
  }
  int rc = load_params(c);
  if (rc != CLI_OK) {
    return rc;
  }
  return params_accepted(c);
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
  fputs((accept & CLI_OPT_NPY) != 0u
            ? "Output:\n  --format F           table|csv|json|npy (default: table on a terminal, else csv)\n"
            : "Output:\n  --format F           table|csv|json (default: table on a terminal, else csv)\n",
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
