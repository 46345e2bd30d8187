/* can_util.c - what the `sparky-dyn can` subcommands share (can_util.h). */
#include "can_util.h"

#include <getopt.h>
#include <stddef.h>
#include <string.h>
#include <time.h>

#include "../../firmware/core/fw_core.h"
#include "../../firmware/port/linux/lx_ifname.h"
#include "../parse.h"

/* ------------------------------------------------------------------------ */
/* Options                                                                  */
/* ------------------------------------------------------------------------ */

/* Each option of the subcommands: a text field of can_opts (str_off) or a
 * flag (flag_off); the other offset is NO_FIELD. */
#define NO_FIELD ((size_t)-1)
typedef struct opt_def {
  const char *name; /* without the "--" */
  size_t str_off;
  size_t flag_off;
} opt_def;

#define S(f)                                                                                       \
  { #f, offsetof(can_opts, f), NO_FIELD }
#define SN(n, f)                                                                                   \
  { n, offsetof(can_opts, f), NO_FIELD }
#define F(n, f)                                                                                    \
  { n, NO_FIELD, offsetof(can_opts, f) }
static const opt_def opt_table[] = {
    S(iface),
    S(node),
    S(mode),
    S(setpoint),
    S(theta),
    S(phi),
    SN("contact-mode", contact),
    S(direction),
    S(seq),
    S(velocity),
    S(name),
    S(id),
    S(value),
    S(timeout),
    S(output),
    S(input),
    S(count),
    S(duration),
    S(repeat),
    SN("period-ms", period_ms),
    F("wait-reply", wait_reply),
    F("clear-estop", clear_estop),
    F("all", all),
    F("strict", strict),
    F("help", help), /* the last: HELP_K */
};
#define N_OPTS (sizeof opt_table / sizeof opt_table[0])
#define HELP_K (N_OPTS - 1)

/* The options each subcommand takes (as its usage line lists them; --help
 * and -h always): any other is a usage error, not silently ignored. */
static const struct {
  const char *sub;
  const char *opts;
} sub_opts[] = {
    {"send",
     " --iface --node --mode --setpoint --theta --phi --contact-mode --direction --seq --repeat "
     "--period-ms --wait-reply --timeout --velocity "},
    {"param get", " --iface --node --name --id --timeout "},
    {"param set", " --iface --node --name --id --value --timeout "},
    {"param list", " "},
    {"param dump", " --iface --node --output --timeout "},
    {"param load", " --iface --node --input --timeout "},
    {"param save", " --iface --node --timeout "},
    {"param erase", " --iface --node --timeout "},
    {"monitor", " --iface --node --count --duration "},
    {"log", " --iface --output --count --duration "},
    {"decode", " --input --node --strict "},
    {"estop", " --iface --node --all "},
    {"clear-faults", " --iface --node --clear-estop --timeout "},
    {"version", " --iface --node --timeout "},
};

/* 1 if subcommand sub takes option --name; an unknown sub takes all (it is
 * refused afterwards as a subcommand). */
static int sub_takes(const char *sub, const char *name) {
  if (strcmp(name, "help") == 0) {
    return 1;
  }
  char word[40];
  (void)snprintf(word, sizeof word, " --%s ", name);
  for (size_t k = 0; k < sizeof sub_opts / sizeof sub_opts[0]; ++k) {
    if (strcmp(sub_opts[k].sub, sub) == 0) {
      return strstr(sub_opts[k].opts, word) != NULL;
    }
  }
  return 1;
}

const char *cmd_can_subcommand(size_t i, const char **opts) {
  if (i >= sizeof sub_opts / sizeof sub_opts[0]) {
    return NULL;
  }
  *opts = sub_opts[i].opts;
  return sub_opts[i].sub;
}

int cmd_can_option_takes_value(const char *opt) {
  for (size_t k = 0; k < N_OPTS; ++k) {
    if (strncmp(opt, "--", 2) == 0 && strcmp(opt + 2, opt_table[k].name) == 0) {
      return opt_table[k].flag_off == NO_FIELD;
    }
  }
  return -1;
}

/* Option opt_table[k] with getopt_long's optarg into *o, once. */
static int take_option(const char *sub, size_t k, unsigned char *seen, can_opts *o) {
  const opt_def *d = &opt_table[k];
  if (!sub_takes(sub, d->name)) {
    cli_error("can: %s does not take --%s" CAN_SEE_HELP, sub, d->name);
    return CLI_USAGE;
  }
  /* the last of two values silently winning hides a typo in a script */
  if (seen[k]++ != 0 && k != HELP_K) {
    cli_error("can: option '--%s' given twice" CAN_SEE_HELP, d->name);
    return CLI_USAGE;
  }
  if (d->flag_off != NO_FIELD) {
    *(int *)(void *)((char *)o + d->flag_off) = 1;
  } else {
    *(const char **)(void *)((char *)o + d->str_off) = optarg;
  }
  return CLI_OK;
}

/* --iface: a name Linux could give an interface, checked up front so that
 * a typo is a usage error rather than "no such interface". */
static int iface_ok(const char *iface) {
  if (iface == NULL || lx_iface_name_ok(iface)) {
    return CLI_OK;
  }
  cli_error("can: --iface: '%s' is not a network interface name (1 to 15 characters, no '/', "
            "':' or spaces)",
            iface);
  return CLI_USAGE;
}

static int parse_opts(int argc, char **argv, const char *sub, can_opts *o) {
  memset(o, 0, sizeof *o);
  /* every option of every subcommand, so that one of another is named as
   * such (sub_takes); the code of opt_table[k] is k + 1 */
  struct option longopts[N_OPTS + 1];
  for (size_t k = 0; k < N_OPTS; ++k) {
    longopts[k] = (struct option){
        opt_table[k].name, opt_table[k].flag_off == NO_FIELD ? required_argument : no_argument,
        NULL, (int)k + 1};
  }
  longopts[N_OPTS] = (struct option){NULL, 0, NULL, 0};
  unsigned char seen[N_OPTS] = {0};
  optind = 1;
  opterr = 0;
  int code;
  while ((code = cli_next_option("can", argc, argv, ":h", longopts, N_OPTS)) != -1) {
    if (code == CLI_OPT_REFUSED) {
      return CLI_USAGE;
    }
    if (code == '?' || code == ':') {
      return cli_option_error("can", code, argv, longopts, N_OPTS);
    }
    size_t k = code == 'h' ? HELP_K : (size_t)code - 1;
    if (take_option(sub, k, seen, o) != CLI_OK) {
      return CLI_USAGE;
    }
  }
  if (optind < argc) {
    cli_error("can: unexpected argument '%s'" CAN_SEE_HELP, argv[optind]);
    return CLI_USAGE;
  }
  return iface_ok(o->iface);
}

int can_parse_or_help(int argc, char **argv, const char *sub, can_opts *o, int *rc) {
  *rc = parse_opts(argc, argv, sub, o);
  if (*rc == CLI_OK && o->help) {
    can_usage(stdout);
    return 1;
  }
  return *rc != CLI_OK;
}

/* A decimal number in [lo, hi], as everywhere in sparky-dyn (parse.h). */
int can_num(const char *opt, const char *s, double lo, double hi, double *out) {
  double v = 0.0;
  if (cli_parse_double(s, &v) != CLI_NUM_OK || !(v >= lo && v <= hi)) {
    cli_error("can: %s: '%s' is not a number in [%g, %g]", opt, s, lo, hi);
    return -1;
  }
  *out = v;
  return 0;
}

/* A whole number in [lo, hi], in decimal digits. */
int can_whole(const char *opt, const char *s, long lo, long hi, long *out) {
  if (cli_parse_whole(s, lo, hi, out) != 0) {
    cli_error("can: %s: '%s' is not a whole number in [%ld, %ld] (in digits)", opt, s, lo, hi);
    return -1;
  }
  return 0;
}

int can_need(const char *v, const char *opt) {
  if (v == NULL) {
    cli_error("can: %s is required" CAN_SEE_HELP, opt);
    return -1;
  }
  return 0;
}

/* --iface and --node (1..FW_NODE_MAX) shared by the bus subcommands. */
int can_bus_opts(const can_opts *o, long *node, double *timeout_s) {
  if (can_need(o->iface, "--iface") != 0 || can_need(o->node, "--node") != 0 ||
      can_whole("--node", o->node, 1, (long)FW_NODE_MAX, node) != 0) {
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
      "  send --iface I --node N --mode idle|torque|accel|velocity [--setpoint X]\n"
      "       [--theta RAD (1.5708)] [--phi RAD (0)] [--contact-mode push|lift-push|lift-pull]\n"
      "       [--direction forward|rest|backward] [--velocity V]\n"
      "       [--seq S (default: node's echo + 1)]\n"
      "       [--repeat N] [--period-ms P (10)] [--wait-reply] [--timeout S (1)]\n"
      "       setpoint in N*m (torque) or m/s^2 (accel); --mode idle takes no setpoint,\n"
      "       angle, contact mode or direction; --mode velocity (closed loop: the node\n"
      "       balances and drives) takes --velocity in m/s and none of the others;\n"
      "       --wait-reply waits for the TelemetryTorque echoing each seq and prints the\n"
      "       latencies\n"
      "  param get --iface I --node N --name KEY | --id ID [--timeout S]\n"
      "  param set --iface I --node N --name KEY | --id ID --value V [--timeout S]\n"
      "  param list                      the parameter table (names, ids, units, limits)\n"
      "  param dump --iface I --node N [--output FILE] [--timeout S]\n"
      "       the node's model parameters as a parameter file (data/sparky.params keys)\n"
      "  param load --iface I --node N --input FILE [--timeout S]\n"
      "       write a parameter file's model to the node: the changed keys only, in an\n"
      "       order the node accepts; the file is checked first (invalid: status 2, nothing sent)\n"
      "  param save --iface I --node N [--timeout S (5)]\n"
      "  param erase --iface I --node N [--timeout S (5)]\n"
      "       save the parameters in force to the node's flash (ParamSave), or erase the\n"
      "       saved copies (ParamErase: the next boot uses the compiled-in defaults);\n"
      "       prints the node's status; refused while the node is ACTIVE (status 1)\n"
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
