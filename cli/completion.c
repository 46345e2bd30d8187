/* completion.c - the bash completion script (completion.h). */
#include "completion.h"

#include <string.h>

#include "cli.h"
#include "paramfile.h"

/* Most options of one subcommand (options.c's MAX_OPTS). */
#define MAX_SUB_OPTS 64

typedef struct described {
  int seen;
  unsigned accept;
  size_t n;
  cli_extra_opt opts[MAX_SUB_OPTS];
} described;

static void collect(const char *sub, unsigned accept, const cli_extra_opt *opts, size_t n,
                    void *ctx) {
  (void)sub;
  described *d = ctx;
  d->seen = 1;
  d->accept = accept;
  d->n = n < MAX_SUB_OPTS ? n : MAX_SUB_OPTS;
  memcpy(d->opts, opts, d->n * sizeof *opts);
}

/* Options whose value is a file name.  The parsers take any text there;
 * which of them names a file is said only in --help (e2e.py checks every
 * "--OPT FILE" of every --help is here). */
static int takes_file(const char *name) {
  static const char *const files[] = {"params",  "output",        "gnuplot", "plot",
                                      "profile", "track-profile", "input",   "controller"};
  const char *bare = strncmp(name, "--", 2) == 0 ? name + 2 : name;
  for (size_t i = 0; i < sizeof files / sizeof files[0]; ++i) {
    if (strcmp(bare, files[i]) == 0)
      return 1;
  }
  return 0;
}

static void put_modes(FILE *f) {
  for (int i = 0; i < SPARKY_MODE_COUNT; ++i) {
    fprintf(f, "%s%s", i > 0 ? " " : "", sparky_mode_name((sparky_mode)i));
  }
}

/* The parameter keys, but those a --vary axis cannot take: eq6_inertia is
 * a sign (-1 or +1), not a range; with inputs, the inputs too. */
static void put_keys(FILE *f, int for_vary, const described *d) {
  int first = 1;
  if (for_vary && (d->accept & CLI_OPT_INPUT) != 0u) {
    fputs("theta phi torque", f);
    first = 0;
    for (size_t i = 0; i < d->n; ++i) {
      if (strcmp(d->opts[i].name, "accel") == 0)
        fputs(" accel", f);
    }
  }
  for (size_t i = 0; i < CLI_PARAM_COUNT; ++i) {
    if (for_vary && strcmp(cli_param_keys[i], "eq6_inertia") == 0)
      continue;
    fprintf(f, "%s%s", first ? "" : " ", cli_param_keys[i]);
    first = 0;
  }
}

/* What the value of option o of a subcommand (described by d) is, as the
 * script's _sparky_dyn_values gives it: a word list, @file, @key WORDS (a
 * KEY= to complete) or @none (a number or a name: nothing to offer). */
static void put_value(FILE *f, const described *d, const char *o) {
  if (takes_file(o)) {
    fputs("@file", f);
  } else if (strcmp(o, "mode") == 0) {
    put_modes(f);
  } else if (strcmp(o, "direction") == 0) {
    fprintf(f, "%s %s %s", cli_direction_name(SPARKY_DIR_FORWARD),
            cli_direction_name(SPARKY_DIR_BACKWARD), cli_direction_name(SPARKY_DIR_REST));
  } else if (strcmp(o, "format") == 0) {
    /* the names cli_parse_format (names.h) takes */
    fputs((d->accept & CLI_OPT_NPY) != 0u ? "table csv json npy" : "table csv json", f);
  } else if (strcmp(o, "on-violation") == 0) {
    fputs("continue stop fail", f); /* cmd_simulate.c's */
  } else if (strcmp(o, "set") == 0 || strcmp(o, "vary") == 0) {
    fputs("@key ", f);
    put_keys(f, strcmp(o, "vary") == 0, d);
  } else {
    fputs("@none", f);
  }
}

static void put_sub(FILE *f, const char *name, const described *d) {
  fprintf(f, "  '%s') r='", name);
  for (size_t i = 0; i < d->n; ++i) {
    fprintf(f, "%s--%s", i > 0 ? " " : "", d->opts[i].name);
  }
  fputs("' ;;\n", f);
}

static void put_sub_values(FILE *f, const char *name, const described *d) {
  for (size_t i = 0; i < d->n; ++i) {
    if (!d->opts[i].has_arg)
      continue;
    fprintf(f, "  '%s --%s'", name, d->opts[i].name);
    if (strcmp(d->opts[i].name, "output") == 0) {
      fprintf(f, " | '%s -o'", name); /* its short form (options.c) */
    }
    fputs(") r='", f);
    put_value(f, d, d->opts[i].name);
    fputs("' ;;\n", f);
  }
}

/* The `can` subcommands' first words ("send", "param", ...) and the second
 * words of "param ...". */
static void put_can_words(FILE *f) {
  const char *opts;
  const char *sub;
  fputs("_sparky_dyn_can='", f);
  const char *prev = "";
  size_t prev_len = 0;
  for (size_t i = 0; (sub = cmd_can_subcommand(i, &opts)) != NULL; ++i) {
    size_t len = strcspn(sub, " ");
    if (len == prev_len && strncmp(sub, prev, len) == 0)
      continue;
    fprintf(f, "%s%.*s", i > 0 ? " " : "", (int)len, sub);
    prev = sub;
    prev_len = len;
  }
  fputs("'\n_sparky_dyn_can_param='", f);
  int first = 1;
  for (size_t i = 0; (sub = cmd_can_subcommand(i, &opts)) != NULL; ++i) {
    if (strncmp(sub, "param ", 6) != 0)
      continue;
    fprintf(f, "%s%s", first ? "" : " ", sub + 6);
    first = 0;
  }
  fputs("'\n", f);
}

/* One case line per can subcommand: its options (and --help). */
static void put_can_options(FILE *f) {
  const char *opts;
  const char *sub;
  for (size_t i = 0; (sub = cmd_can_subcommand(i, &opts)) != NULL; ++i) {
    size_t a = strspn(opts, " "), b = strlen(opts);
    while (b > a && opts[b - 1] == ' ')
      --b;
    fprintf(f, "  'can %s') r='%.*s%s--help' ;;\n", sub, (int)(b - a), opts + a, b > a ? " " : "");
  }
}

/* Each can option that takes a value: a file, or nothing to offer. */
static void put_can_values(FILE *f) {
  const char *opts;
  const char *sub;
  for (size_t i = 0; (sub = cmd_can_subcommand(i, &opts)) != NULL; ++i) {
    for (const char *p = opts; *p != '\0';) {
      p += strspn(p, " ");
      size_t len = strcspn(p, " ");
      char name[40];
      if (len == 0 || len >= sizeof name)
        break;
      memcpy(name, p, len);
      name[len] = '\0';
      p += len;
      if (cmd_can_option_takes_value(name) != 1)
        continue;
      fprintf(f, "  'can %s %s') r=%s ;;\n", sub, name, takes_file(name) ? "@file" : "@none");
    }
  }
}

/* The completion function itself: fixed text, the tables above it. */
static void put_function(FILE *f) {
  fputs("# The words up to the cursor as the program will see them: bash splits\n"
        "# --opt=VALUE and KEY=VALUE at '=' (COMP_WORDBREAKS); they are joined again.\n"
        "_sparky_dyn_words() {\n"
        "  local i x join=0\n"
        "  w=()\n"
        "  for ((i = 0; i <= COMP_CWORD; i++)); do\n"
        "    x=${COMP_WORDS[i]}\n"
        "    if [[ $x == \"=\" && ${#w[@]} -gt 1 ]]; then\n"
        "      w[${#w[@]}-1]+=\"=\"\n"
        "      join=1\n"
        "    elif ((join)); then\n"
        "      w[${#w[@]}-1]+=$x\n"
        "      join=0\n"
        "    else\n"
        "      w+=(\"$x\")\n"
        "    fi\n"
        "  done\n"
        "}\n\n"
        "# COMPREPLY: the candidates in words $1 (or files for @file) for the value $2\n"
        "_sparky_dyn_reply() {\n"
        "  local words=$1 val=$2\n"
        "  case $words in\n"
        "  @none | @flag) ;;\n"
        "  @file)\n"
        "    compopt -o filenames 2>/dev/null\n"
        "    mapfile -t COMPREPLY < <(compgen -f -- \"$val\")\n"
        "    ;;\n"
        "  @key*)\n"
        "    # KEY=VALUE: the key and its '=', then a number (nothing to offer)\n"
        "    if [[ $val != *=* ]]; then\n"
        "      compopt -o nospace 2>/dev/null\n"
        "      mapfile -t COMPREPLY < <(compgen -S = -W \"${words#@key}\" -- \"$val\")\n"
        "    fi\n"
        "    ;;\n"
        "  *) mapfile -t COMPREPLY < <(compgen -W \"$words\" -- \"$val\") ;;\n"
        "  esac\n"
        "  # bash replaces only what follows the last '=' of the word\n"
        "  if [[ $val == *=* && $COMP_WORDBREAKS == *=* ]]; then\n"
        "    COMPREPLY=(\"${COMPREPLY[@]#\"${val%=*}=\"}\")\n"
        "  fi\n"
        "}\n\n",
        f);
  fputs("_sparky_dyn() {\n"
        "  local w cur n sub first=2 r opt= val=\n"
        "  _sparky_dyn_words\n"
        "  n=${#w[@]}\n"
        "  cur=${w[n-1]}\n"
        "  COMPREPLY=()\n"
        "  if ((n == 2)); then\n"
        "    _sparky_dyn_reply \"$_sparky_dyn_subs --help --version\" \"$cur\"\n"
        "    return\n"
        "  fi\n"
        "  sub=${w[1]}\n"
        "  case $sub in\n"
        "  help)\n"
        "    ((n == 3)) && _sparky_dyn_reply \"$_sparky_dyn_subs\" \"$cur\"\n"
        "    return\n"
        "    ;;\n"
        "  completion)\n"
        "    ((n == 3)) && _sparky_dyn_reply 'bash --help' \"$cur\"\n"
        "    return\n"
        "    ;;\n"
        "  can)\n"
        "    if ((n == 3)); then\n"
        "      _sparky_dyn_reply \"$_sparky_dyn_can --help\" \"$cur\"\n"
        "      return\n"
        "    fi\n"
        "    sub=\"can ${w[2]}\"\n"
        "    first=3\n"
        "    if [[ ${w[2]} == param ]]; then\n"
        "      if ((n == 4)); then\n"
        "        _sparky_dyn_reply \"$_sparky_dyn_can_param --help\" \"$cur\"\n"
        "        return\n"
        "      fi\n"
        "      sub=\"can param ${w[3]}\"\n"
        "      first=4\n"
        "    fi\n"
        "    ;;\n"
        "  esac\n"
        "  # an option's value: --opt=VALUE, or the word after an option that takes one\n"
        "  if [[ $cur == --*=* ]]; then\n"
        "    opt=${cur%%=*}\n"
        "    val=${cur#*=}\n"
        "  elif ((n - 1 > first)); then\n"
        "    opt=${w[n-2]}\n"
        "    val=$cur\n"
        "  fi\n"
        "  if [[ -n $opt ]]; then\n"
        "    _sparky_dyn_values \"$sub\" \"$opt\"\n"
        "    if [[ $r != @flag || $cur == --*=* ]]; then\n"
        "      _sparky_dyn_reply \"$r\" \"$val\"\n"
        "      return\n"
        "    fi\n"
        "  fi\n"
        "  _sparky_dyn_options \"$sub\"\n"
        "  _sparky_dyn_reply \"$r\" \"$cur\"\n"
        "}\n"
        "complete -F _sparky_dyn sparky-dyn\n",
        f);
}

int cli_completion_bash(FILE *f, const cli_subcommand *subs, size_t n) {
  static described d[16];
  if (n > sizeof d / sizeof d[0]) {
    cli_error("completion: %zu subcommands, at most %zu", n, sizeof d / sizeof d[0]);
    return -1;
  }
  for (size_t i = 0; i < n; ++i) {
    memset(&d[i], 0, sizeof d[i]);
    if (strcmp(subs[i].name, "can") == 0 || strcmp(subs[i].name, "completion") == 0)
      continue;
    char name[32];
    snprintf(name, sizeof name, "%s", subs[i].name);
    char *argv[] = {name, NULL};
    cli_set_describer(collect, &d[i]);
    (void)subs[i].run(1, argv); /* stops in cli_common_parse, CLI_USAGE */
    cli_set_describer(NULL, NULL);
    if (!d[i].seen) {
      cli_error("completion: subcommand %s did not describe its options", subs[i].name);
      return -1;
    }
  }
  fputs("# bash completion of sparky-dyn: subcommands, their options, the values of\n"
        "# --mode, --direction, --format, --on-violation, the keys of --set and --vary,\n"
        "# file names.  Generated by `sparky-dyn completion bash` from the program's own\n"
        "# tables; make install puts it in share/bash-completion/completions/sparky-dyn.\n"
        "# To try it: source <(sparky-dyn completion bash)\n\n",
        f);
  fputs("_sparky_dyn_subs='help", f);
  for (size_t i = 0; i < n; ++i)
    fprintf(f, " %s", subs[i].name);
  fputs("'\n", f);
  put_can_words(f);
  fputs("\n# r: the options of subcommand $1\n_sparky_dyn_options() {\n  case $1 in\n", f);
  for (size_t i = 0; i < n; ++i) {
    if (d[i].seen)
      put_sub(f, subs[i].name, &d[i]);
  }
  put_can_options(f);
  fputs("  *) r= ;;\n  esac\n}\n\n", f);
  fputs("# r: the values of option $2 of subcommand $1: words, @file (a file name),\n"
        "# @key WORDS (WORD=VALUE), @none (nothing to offer), @flag (it takes none)\n"
        "_sparky_dyn_values() {\n  case \"$1 $2\" in\n",
        f);
  for (size_t i = 0; i < n; ++i) {
    if (d[i].seen)
      put_sub_values(f, subs[i].name, &d[i]);
  }
  put_can_values(f);
  fputs("  *) r=@flag ;;\n  esac\n}\n\n", f);
  put_function(f);
  return 0;
}
