/* can_util.c - what the `sparky-dyn can` subcommands share (can_util.h). */
#include "can_util.h"

#include <stdarg.h>
#include <stddef.h>
#include <string.h>
#include <time.h>

#include "../../firmware/core/fw_core.h"
#include "../../firmware/port/linux/lx_ifname.h"
#include "../parse.h"
#include "can_cmd.h"

/* ------------------------------------------------------------------------ */
/* Options                                                                  */
/* ------------------------------------------------------------------------ */

typedef struct opt_def {
  const char *name;
  size_t str_off; /* offset of a const char * field, or (size_t)-1 */
  size_t flag_off;
} opt_def;

#define S(f)                                                                                       \
  { "--" #f, offsetof(can_opts, f), (size_t)-1 }
#define SN(n, f)                                                                                   \
  { n, offsetof(can_opts, f), (size_t)-1 }
#define F(n, f)                                                                                    \
  { n, (size_t)-1, offsetof(can_opts, f) }
static const opt_def opt_table[] = {
    S(iface),
    S(node),
    S(mode),
    S(setpoint),
    S(theta),
    S(phi),
    SN("--contact-mode", contact),
    S(direction),
    S(seq),
    S(name),
    S(id),
    S(value),
    S(timeout),
    S(output),
    S(input),
    S(count),
    S(duration),
    S(repeat),
    SN("--period-ms", period_ms),
    F("--wait-reply", wait_reply),
    F("--clear-estop", clear_estop),
    F("--all", all),
    F("--strict", strict),
    F("--help", help),
    F("-h", help),
};

/* "sparky-dyn: can: MESSAGE SUFFIX\n" on stderr, every control byte of
 * MESSAGE as \xNN: option values, file names and log lines quoted in it
 * could otherwise move the cursor, recolour or clear the user's terminal,
 * or split the one-line message.  A message over 1023 bytes is cut there. */
__attribute__((format(printf, 2, 0))) static void can_verror(const char *suffix, const char *fmt,
                                                             va_list ap) {
  char msg[1024];
  int n = vsnprintf(msg, sizeof msg, fmt, ap);
  (void)fputs("sparky-dyn: can: ", stderr);
  for (const unsigned char *p =
           (const unsigned char *)(n < 0 ? "(message could not be formatted)" : msg);
       *p != '\0'; ++p) {
    if (*p < 0x20u || *p == 0x7fu) {
      (void)fprintf(stderr, "\\x%02x", (unsigned)*p);
    } else {
      (void)fputc(*p, stderr);
    }
  }
  (void)fputs(suffix, stderr);
  (void)fputc('\n', stderr);
}

__attribute__((format(printf, 1, 2))) void can_error(const char *fmt, ...) {
  va_list ap;
  va_start(ap, fmt);
  can_verror("", fmt, ap);
  va_end(ap);
}

__attribute__((format(printf, 1, 2))) int can_usage_error(const char *fmt, ...) {
  va_list ap;
  va_start(ap, fmt);
  can_verror(" (try sparky-dyn can --help)", fmt, ap);
  va_end(ap);
  return RC_USAGE;
}

/* The options each subcommand takes (as its usage line lists them; --help
 * and -h always): any other is a usage error, not silently ignored. */
static const struct {
  const char *sub;
  const char *opts;
} sub_opts[] = {
    {"send",
     " --iface --node --mode --setpoint --theta --phi --contact-mode --direction --seq --repeat "
     "--period-ms --wait-reply --timeout "},
    {"param get", " --iface --node --name --id --timeout "},
    {"param set", " --iface --node --name --id --value --timeout "},
    {"param list", " "},
    {"param dump", " --iface --node --output --timeout "},
    {"param load", " --iface --node --input --timeout "},
    {"monitor", " --iface --node --count --duration "},
    {"log", " --iface --output --count --duration "},
    {"decode", " --input --node --strict "},
    {"estop", " --iface --node --all "},
    {"clear-faults", " --iface --node --clear-estop --timeout "},
    {"version", " --iface --node --timeout "},
};

/* 1 if subcommand sub takes option name; an unknown sub takes all (it is
 * refused afterwards as a subcommand). */
static int sub_takes(const char *sub, const char *name) {
  if (strcmp(name, "--help") == 0 || strcmp(name, "-h") == 0) {
    return 1;
  }
  char word[40];
  (void)snprintf(word, sizeof word, " %s ", name);
  for (size_t k = 0; k < sizeof sub_opts / sizeof sub_opts[0]; ++k) {
    if (strcmp(sub_opts[k].sub, sub) == 0) {
      return strstr(sub_opts[k].opts, word) != NULL;
    }
  }
  return 1;
}

/* The option of opt_table that command-line element elt names, in full:
 * "--name" or "--name=VALUE" (as getopt_long takes them in the rest of
 * sparky-dyn); NULL if none. */
static const opt_def *opt_named(const char *elt) {
  size_t len = strncmp(elt, "--", 2) == 0 ? strcspn(elt, "=") : strlen(elt);
  for (size_t k = 0; k < sizeof opt_table / sizeof opt_table[0]; ++k) {
    if (strlen(opt_table[k].name) == len && strncmp(elt, opt_table[k].name, len) == 0) {
      return &opt_table[k];
    }
  }
  return NULL;
}

const char *cli_can_subcommand(size_t i, const char **opts) {
  if (i >= sizeof sub_opts / sizeof sub_opts[0]) {
    return NULL;
  }
  *opts = sub_opts[i].opts;
  return sub_opts[i].sub;
}

int cli_can_option_takes_value(const char *opt) {
  const opt_def *d = opt_named(opt);
  if (d == NULL || strchr(opt, '=') != NULL) {
    return -1;
  }
  return d->flag_off == (size_t)-1;
}

int can_parse_opts(int argc, char **argv, int first, const char *sub, can_opts *o) {
  memset(o, 0, sizeof *o);
  unsigned char seen[sizeof opt_table / sizeof opt_table[0]] = {0};
  for (int i = first; i < argc; ++i) {
    const opt_def *d = opt_named(argv[i]);
    if (d == NULL) {
      return can_usage_error("unknown option or argument '%s'%s", argv[i], "");
    }
    if (!sub_takes(sub, d->name)) {
      return can_usage_error("%s does not take %s%s", sub, d->name, "");
    }
    /* the last of two values silently winning hides a typo in a script */
    if (seen[d - opt_table]++ != 0) {
      return can_usage_error("option '%s' given twice%s", d->name, "");
    }
    const char *eq = strchr(argv[i], '=');
    if (d->flag_off != (size_t)-1) {
      if (eq != NULL) {
        return can_usage_error("%s takes no value%s", d->name, "");
      }
      *(int *)(void *)((char *)o + d->flag_off) = 1;
      continue;
    }
    if (eq == NULL && i + 1 >= argc) {
      return can_usage_error("%s needs a value%s", argv[i], "");
    }
    *(const char **)(void *)((char *)o + d->str_off) = eq != NULL ? eq + 1 : argv[++i];
  }
  if (o->iface != NULL && !lx_iface_name_ok(o->iface)) {
    int printable = 1;
    for (const unsigned char *p = (const unsigned char *)o->iface; *p != '\0'; ++p) {
      printable = printable && *p >= ' ' && *p != 0x7fu;
    }
    /* a name with control bytes is not echoed: they would reach the terminal */
    return can_usage_error(
        "--iface: '%s'%s is not a network interface name (1 to 15 characters, no '/', ':' or "
        "spaces)",
        printable ? o->iface : "", printable ? "" : " (with control characters)");
  }
  return RC_OK;
}

int can_parse_or_help(int argc, char **argv, int first, const char *sub, can_opts *o, int *rc) {
  *rc = can_parse_opts(argc, argv, first, sub, o);
  if (*rc == RC_OK && o->help) {
    can_usage(stdout);
    return 1;
  }
  return *rc != RC_OK;
}

/* A decimal number in [lo, hi], as everywhere in sparky-dyn (parse.h). */
int can_num(const char *opt, const char *s, double lo, double hi, double *out) {
  double v = 0.0;
  if (cli_parse_double(s, &v) != CLI_NUM_OK || !(v >= lo && v <= hi)) {
    can_error("%s: '%s' is not a number in [%g, %g]", opt, s, lo, hi);
    return -1;
  }
  *out = v;
  return 0;
}

/* A whole number in [lo, hi], in decimal digits. */
int can_whole(const char *opt, const char *s, long lo, long hi, long *out) {
  if (cli_parse_whole(s, lo, hi, out) != 0) {
    can_error("%s: '%s' is not a whole number in [%ld, %ld] (in digits)", opt, s, lo, hi);
    return -1;
  }
  return 0;
}

int can_need(const char *v, const char *opt) {
  if (v == NULL) {
    (void)fprintf(stderr, "sparky-dyn: can: %s is required (try sparky-dyn can --help)\n", opt);
    return -1;
  }
  return 0;
}

/* --iface and --node (1..63) shared by the bus subcommands. */
int can_bus_opts(const can_opts *o, long *node, double *timeout_s) {
  if (can_need(o->iface, "--iface") != 0 || can_need(o->node, "--node") != 0 ||
      can_whole("--node", o->node, 1, 63, node) != 0) {
    return -1;
  }
  *timeout_s = 1.0;
  if (o->timeout != NULL && can_num("--timeout", o->timeout, 0.001, 3600, timeout_s) != 0) {
    return -1;
  }
  return 0;
}

double can_mono_s(void) {
  struct timespec ts;
  if (clock_gettime(CLOCK_MONOTONIC, &ts) != 0) {
    /* CLOCK_MONOTONIC always exists on Linux; fall back to the wall clock. */
    return can_now_s();
  }
  return (double)ts.tv_sec + (double)ts.tv_nsec * 1e-9;
}

/* ------------------------------------------------------------------------ */
/* Frames                                                                   */
/* ------------------------------------------------------------------------ */

can_msg can_frame(long node, uint32_t frame_id_node1, const uint8_t d[8]) {
  can_msg m;
  memset(&m, 0, sizeof m);
  m.id = FW_FRAME_ID((uint32_t)node, frame_id_node1);
  m.dlc = 8;
  memcpy(m.data, d, 8);
  return m;
}

int can_wait_for(int fd, uint32_t id, can_match_fn match, void *arg, double deadline,
                 can_msg *out) {
  for (;;) {
    double left = deadline - can_mono_s();
    if (left <= 0) {
      return 0;
    }
    int r = can_sock_recv(fd, out, left);
    if (r == 0) {
      continue;
    }
    if (r < 0) {
      return r == -2 ? 0 : -1;
    }
    if (!out->ext && !out->rtr && !out->err && out->id == id && out->dlc == 8 &&
        (match == NULL || match(out, arg))) {
      return 1;
    }
  }
}

uint8_t can_token_now(void) { return (uint8_t)((unsigned long)(can_now_s() * 1000.0) & 0xFFu); }

void can_usage(FILE *f) {
  (void)fprintf(
      f,
      "usage: sparky-dyn can SUBCOMMAND [options]   (protocol: data/sparky.dbc, docs/protocol.md)\n"
      "  send --iface I --node N --mode idle|torque|accel [--setpoint X]\n"
      "       [--theta RAD (1.5708)] [--phi RAD (0)] [--contact-mode push|lift-push|lift-pull]\n"
      "       [--direction forward|rest|backward] [--seq S (default: node's echo + 1)]\n"
      "       [--repeat N] [--period-ms P (10)] [--wait-reply] [--timeout S (1)]\n"
      "       setpoint in N*m (torque) or m/s^2 (accel); --mode idle takes no setpoint,\n"
      "       angle, contact mode or direction; --wait-reply waits for the\n"
      "       TelemetryTorque echoing each seq and prints the latencies\n"
      "  param get --iface I --node N --name KEY | --id ID [--timeout S]\n"
      "  param set --iface I --node N --name KEY | --id ID --value V [--timeout S]\n"
      "  param list                      the parameter table (names, ids, units, limits)\n"
      "  param dump --iface I --node N [--output FILE] [--timeout S]\n"
      "       the node's model parameters as a parameter file (data/sparky.params keys)\n"
      "  param load --iface I --node N --input FILE [--timeout S]\n"
      "       write a parameter file's model to the node: the changed keys only, in an\n"
      "       order the node accepts; the file is checked first (invalid: status 2, nothing sent)\n"
      "  monitor --iface I [--node N] [--count N] [--duration S]   one decoded line per frame\n"
      "  log --iface I --output FILE [--count N] [--duration S]\n"
      "       candump -L log format (canplayer -I FILE replays it); FILE appears when done;\n"
      "       if receiving fails part-way, FILE keeps the frames read and the status is 1\n"
      "  decode [--input FILE|-] [--node N] [--strict]   decode a candump log (-L or default "
      "format)\n"
      "       --node (monitor, decode): only node N's frames and the EstopBroadcast\n"
      "  estop --iface I (--node N | --all)\n"
      "  clear-faults --iface I --node N [--clear-estop] [--timeout S (1)]\n"
      "  version --iface I --node N [--timeout S]\n"
      "options take their value as the next argument or as --option=VALUE; numbers are\n"
      "decimal, whole numbers (node, id, seq, count, repeat) digits only\n"
      "exit status: 0 ok, 1 failure (no CAN, no reply, refused; decode: a line that is no\n"
      "candump line, and with --strict a frame not decoded cleanly), 2 usage\n");
}
