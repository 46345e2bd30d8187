/*
 * can_cmd.c - `sparky-dyn can ...`: host tools for the Sparky motor
 * controller on SocketCAN (protocol: data/sparky.dbc, docs/protocol.md).
 *
 *   can send     --iface I --node N --mode torque|accel|idle [--setpoint X] ...
 *   can param    get|set|list --iface I --node N --name KEY [--value V]
 *   can param    dump|load --iface I --node N [--output FILE | --input FILE]
 *   can monitor  --iface I [--count N] [--duration S]
 *   can log      --iface I --output FILE [--count N] [--duration S]
 *   can decode   [--input FILE] [--strict]
 *   can estop    --iface I (--node N | --all)
 *   can clear-faults --iface I --node N [--clear-estop]
 *   can version  --iface I --node N
 *
 * Exit status: 0 ok, 1 runtime failure (no CAN, timeout, refused), 2 usage.
 */
#include "can_cmd.h"

#include <errno.h>
#include <float.h>
#include <math.h>
#include <signal.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>
#include <unistd.h>

#include "../../firmware/core/fw_core.h"
#include "../../firmware/core/fw_params.h"
#include "../../firmware/port/linux/lx_ifname.h"
#include "../../firmware/proto/sparky_can.h"
#include "../atomic.h"
#include "../paramfile.h"
#include "../parse.h"
#include "can_sock.h"

enum { RC_OK = 0, RC_RUNTIME = 1, RC_USAGE = 2 };

/* ------------------------------------------------------------------------ */
/* Options                                                                  */
/* ------------------------------------------------------------------------ */

typedef struct can_opts {
  const char *iface, *node, *mode, *setpoint, *theta, *phi, *contact, *direction, *seq;
  const char *name, *id, *value, *timeout, *output, *input, *count, *duration, *repeat, *period_ms;
  int wait_reply, clear_estop, all, strict, help;
} can_opts;

typedef struct opt_def {
  const char *name;
  size_t str_off; /* offset of a const char * field, or (size_t)-1 */
  size_t flag_off;
} opt_def;

#define S(f) {"--" #f, offsetof(can_opts, f), (size_t)-1}
#define SN(n, f) {n, offsetof(can_opts, f), (size_t)-1}
#define F(n, f) {n, (size_t)-1, offsetof(can_opts, f)}
static const opt_def opt_table[] = {
    S(iface),  S(node),   S(mode),  S(setpoint), S(theta),  S(phi),
    SN("--contact-mode", contact),  S(direction), S(seq),   S(name),
    S(id),     S(value),  S(timeout), S(output), S(input),  S(count),
    S(duration), S(repeat), SN("--period-ms", period_ms),
    F("--wait-reply", wait_reply), F("--clear-estop", clear_estop), F("--all", all),
    F("--strict", strict), F("--help", help), F("-h", help),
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

__attribute__((format(printf, 1, 2))) static void can_error(const char *fmt, ...) {
  va_list ap;
  va_start(ap, fmt);
  can_verror("", fmt, ap);
  va_end(ap);
}

__attribute__((format(printf, 1, 2))) static int usage_error(const char *fmt, ...) {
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
    {"monitor", " --iface --count --duration "},
    {"log", " --iface --output --count --duration "},
    {"decode", " --input --strict "},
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

static int parse_opts(int argc, char **argv, int first, const char *sub, can_opts *o) {
  memset(o, 0, sizeof *o);
  unsigned char seen[sizeof opt_table / sizeof opt_table[0]] = {0};
  for (int i = first; i < argc; ++i) {
    const opt_def *d = opt_named(argv[i]);
    if (d == NULL) {
      return usage_error("unknown option or argument '%s'%s", argv[i], "");
    }
    if (!sub_takes(sub, d->name)) {
      return usage_error("%s does not take %s%s", sub, d->name, "");
    }
    /* the last of two values silently winning hides a typo in a script */
    if (seen[d - opt_table]++ != 0) {
      return usage_error("option '%s' given twice%s", d->name, "");
    }
    const char *eq = strchr(argv[i], '=');
    if (d->flag_off != (size_t)-1) {
      if (eq != NULL) {
        return usage_error("%s takes no value%s", d->name, "");
      }
      *(int *)(void *)((char *)o + d->flag_off) = 1;
      continue;
    }
    if (eq == NULL && i + 1 >= argc) {
      return usage_error("%s needs a value%s", argv[i], "");
    }
    *(const char **)(void *)((char *)o + d->str_off) = eq != NULL ? eq + 1 : argv[++i];
  }
  if (o->iface != NULL && !lx_iface_name_ok(o->iface)) {
    int printable = 1;
    for (const unsigned char *p = (const unsigned char *)o->iface; *p != '\0'; ++p) {
      printable = printable && *p >= ' ' && *p != 0x7fu;
    }
    /* a name with control bytes is not echoed: they would reach the terminal */
    return usage_error(
        "--iface: '%s'%s is not a network interface name (1 to 15 characters, no '/', ':' or "
        "spaces)",
        printable ? o->iface : "", printable ? "" : " (with control characters)");
  }
  return RC_OK;
}

/* A decimal number in [lo, hi], as everywhere in sparky-dyn (parse.h). */
static int num(const char *opt, const char *s, double lo, double hi, double *out) {
  double v = 0.0;
  if (cli_parse_double(s, &v) != CLI_NUM_OK || !(v >= lo && v <= hi)) {
    can_error("%s: '%s' is not a number in [%g, %g]", opt, s, lo, hi);
    return -1;
  }
  *out = v;
  return 0;
}

/* A whole number in [lo, hi], in decimal digits. */
static int whole(const char *opt, const char *s, long lo, long hi, long *out) {
  if (cli_parse_whole(s, lo, hi, out) != 0) {
    can_error("%s: '%s' is not a whole number in [%ld, %ld] (in digits)", opt, s, lo, hi);
    return -1;
  }
  return 0;
}

static int need(const char *v, const char *opt) {
  if (v == NULL) {
    (void)fprintf(stderr, "sparky-dyn: can: %s is required (try sparky-dyn can --help)\n", opt);
    return -1;
  }
  return 0;
}

/* --iface and --node (1..63) shared by the bus subcommands. */
static int bus_opts(const can_opts *o, long *node, double *timeout_s) {
  if (need(o->iface, "--iface") != 0 || need(o->node, "--node") != 0 ||
      whole("--node", o->node, 1, 63, node) != 0) {
    return -1;
  }
  *timeout_s = 1.0;
  if (o->timeout != NULL && num("--timeout", o->timeout, 0.001, 3600, timeout_s) != 0) {
    return -1;
  }
  return 0;
}

/* ------------------------------------------------------------------------ */
/* Signals (monitor, log)                                                   */
/* ------------------------------------------------------------------------ */

static volatile sig_atomic_t g_stop;
static void on_stop(int sig) {
  (void)sig;
  g_stop = 1;
}

static void catch_stop_signals(void) {
  struct sigaction sa;
  memset(&sa, 0, sizeof sa);
  sa.sa_handler = on_stop;
  sigemptyset(&sa.sa_mask);
  sigaction(SIGINT, &sa, NULL);
  sigaction(SIGTERM, &sa, NULL);
  g_stop = 0;
}

static double mono_s(void) {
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

static can_msg frame(long node, uint32_t frame_id_node1, const uint8_t d[8]) {
  can_msg m;
  memset(&m, 0, sizeof m);
  m.id = FW_FRAME_ID((uint32_t)node, frame_id_node1);
  m.dlc = 8;
  memcpy(m.data, d, 8);
  return m;
}

/* Wait for a frame with id from the node until deadline (monotonic s);
 * match() may reject it.  1 found, 0 timeout, -1 error. */
typedef int (*match_fn)(const can_msg *m, void *arg);
static int wait_for(int fd, uint32_t id, match_fn match, void *arg, double deadline, can_msg *out) {
  for (;;) {
    double left = deadline - mono_s();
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

static uint8_t token_now(void) { return (uint8_t)((unsigned long)(can_now_s() * 1000.0) & 0xFFu); }

/* ------------------------------------------------------------------------ */
/* send                                                                     */
/* ------------------------------------------------------------------------ */

static int pick(const char *opt, const char *v, const char *const *names, int n, int *out) {
  for (int i = 0; i < n; ++i) {
    if (strcmp(v, names[i]) == 0) {
      *out = i;
      return 0;
    }
  }
  char list[256] = "";
  size_t used = 0;
  for (int i = 0; i < n && used < sizeof list; ++i) {
    int w = snprintf(list + used, sizeof list - used, " %s", names[i]);
    used += w > 0 ? (size_t)w : 0u;
  }
  can_error("%s: '%s' is not one of%s", opt, v, list);
  return -1;
}

typedef struct echo_arg {
  uint8_t seq;
} echo_arg;

static int echo_match(const can_msg *m, void *arg) {
  echo_arg *e = arg;
  struct sparky_can_telemetry_torque_t t;
  sparky_can_telemetry_torque_unpack(&t, m->data, 8);
  return t.cmd_seq_echo == e->seq;
}

/* Next sequence number: one more than the node's CmdSeqEcho (heartbeat). */
static int next_seq(int fd, long node, double timeout_s, uint8_t *seq) {
  can_msg m;
  uint32_t hb = FW_FRAME_ID((uint32_t)node, SPARKY_CAN_HEARTBEAT_FRAME_ID);
  int r = wait_for(fd, hb, NULL, NULL, mono_s() + timeout_s, &m);
  if (r <= 0) {
    if (r == 0) {
      (void)fprintf(stderr,
              "sparky-dyn: can: send: no Heartbeat from node %ld within %g s to take the sequence number "
              "from (give --seq, or is the node running?)\n",
              node, timeout_s);
    }
    return -1;
  }
  struct sparky_can_heartbeat_t h;
  sparky_can_heartbeat_unpack(&h, m.data, 8);
  *seq = (uint8_t)(h.cmd_seq_echo + 1u);
  return 0;
}

static int cmp_double(const void *a, const void *b) {
  double x = *(const double *)a, y = *(const double *)b;
  return x < y ? -1 : x > y;
}

static int cmd_send(const can_opts *o) {
  long node;
  double timeout_s;
  if (bus_opts(o, &node, &timeout_s) != 0 || need(o->mode, "--mode") != 0) {
    return RC_USAGE;
  }
  static const char *const modes[] = {"idle", "torque", "accel"};
  static const char *const contacts[] = {"push", "lift-push", "lift-pull"};
  static const char *const dirs[] = {"rest", "forward", "backward"};
  int mode = 0, contact = 0, dir = 1;
  double setpoint = 0, theta = 1.5708, phi = 0, period_ms = 10;
  long seq = -1, repeat = 1;
  if (pick("--mode", o->mode, modes, 3, &mode) != 0 ||
      (o->contact != NULL && pick("--contact-mode", o->contact, contacts, 3, &contact) != 0) ||
      (o->direction != NULL && pick("--direction", o->direction, dirs, 3, &dir) != 0)) {
    return RC_USAGE;
  }
  if (mode != 0 && need(o->setpoint, "--setpoint (for --mode torque|accel)") != 0) {
    return RC_USAGE;
  }
  /* The node takes none of these from an idle Command (docs/protocol.md):
   * a value given would be silently dropped. */
  static const struct {
    const char *name;
    size_t off;
  } setpoint_only[] = {{"--setpoint", offsetof(can_opts, setpoint)},
                       {"--theta", offsetof(can_opts, theta)},
                       {"--phi", offsetof(can_opts, phi)},
                       {"--contact-mode", offsetof(can_opts, contact)},
                       {"--direction", offsetof(can_opts, direction)}};
  for (size_t k = 0; mode == 0 && k < sizeof setpoint_only / sizeof setpoint_only[0]; ++k) {
    if (*(const char *const *)(const void *)((const char *)o + setpoint_only[k].off) != NULL) {
      return usage_error("send: %s: --mode idle takes none (only torque and accel do)",
                         setpoint_only[k].name);
    }
  }
  if ((mode == 1 && num("--setpoint (N*m)", o->setpoint, -300, 300, &setpoint) != 0) ||
      (mode == 2 && num("--setpoint (m/s^2)", o->setpoint, -30, 30, &setpoint) != 0) ||
      (o->theta != NULL && num("--theta (rad)", o->theta, 0.002, 3.1396, &theta) != 0) ||
      (o->phi != NULL && num("--phi (rad)", o->phi, -1.5708, 1.5708, &phi) != 0) ||
      (o->seq != NULL && whole("--seq", o->seq, 0, 255, &seq) != 0) ||
      (o->repeat != NULL && whole("--repeat", o->repeat, 1, 100000000, &repeat) != 0) ||
      (o->period_ms != NULL && num("--period-ms", o->period_ms, 0, 60000, &period_ms) != 0)) {
    return RC_USAGE;
  }
  int fd = can_sock_open(o->iface, 0);
  if (fd < 0) {
    return RC_RUNTIME;
  }
  uint8_t s8;
  if (seq >= 0) {
    s8 = (uint8_t)seq;
  } else if (next_seq(fd, node, timeout_s, &s8) != 0) {
    can_sock_close(fd);
    return RC_RUNTIME;
  }
  struct sparky_can_command_t m;
  sparky_can_command_init(&m);
  m.mode = (uint8_t)mode;
  m.contact_mode = (uint8_t)contact;
  m.direction = (uint8_t)dir;
  if (mode == 1) {
    m.torque_setpoint = sparky_can_command_torque_setpoint_encode((float)setpoint);
  } else if (mode == 2) {
    m.accel_setpoint = sparky_can_command_accel_setpoint_encode((float)setpoint);
  }
  m.theta = sparky_can_command_theta_encode((float)theta);
  m.phi = sparky_can_command_phi_encode((float)phi);
  double *lat = o->wait_reply ? calloc((size_t)repeat, sizeof *lat) : NULL;
  if (o->wait_reply && lat == NULL) {
    (void)fprintf(stderr, "sparky-dyn: can: send: out of memory\n");
    can_sock_close(fd);
    return RC_RUNTIME;
  }
  long sent = 0, replies = 0;
  int rc = RC_OK;
  double t_next = mono_s();
  uint32_t tlm_id = FW_FRAME_ID((uint32_t)node, SPARKY_CAN_TELEMETRY_TORQUE_FRAME_ID);
  for (long i = 0; i < repeat && rc == RC_OK; ++i) {
    m.seq = (uint8_t)(s8 + (uint8_t)i);
    uint8_t d[8];
    sparky_can_command_pack(d, &m, 8);
    can_msg f = frame(node, SPARKY_CAN_COMMAND_FRAME_ID, d);
    double t0 = mono_s();
    if (can_sock_send(fd, &f) != 0) {
      rc = RC_RUNTIME;
      break;
    }
    sent++;
    if (repeat <= 10) {
      char desc[600];
      (void)can_describe(&f, desc, sizeof desc); /* the text says what is wrong */
      (void)printf("sent %s\n", desc);
    }
    if (o->wait_reply) {
      can_msg r;
      echo_arg e = {m.seq};
      int w = wait_for(fd, tlm_id, echo_match, &e, t0 + timeout_s, &r);
      if (w < 0) {
        rc = RC_RUNTIME;
      } else if (w == 1) {
        lat[replies++] = (mono_s() - t0) * 1e6;
        if (repeat <= 10) {
          char desc[600];
          (void)can_describe(&r, desc, sizeof desc);
          (void)printf("reply %s latency_us=%.0f\n", desc, lat[replies - 1]);
        }
      }
    }
    t_next += period_ms * 1e-3;
    double wait = t_next - mono_s();
    if (i + 1 < repeat && wait > 0) {
      struct timespec ts = {(time_t)wait, (long)((wait - floor(wait)) * 1e9)};
      nanosleep(&ts, NULL);
    }
  }
  (void)printf("sent %ld command(s) to node %ld, seq %u..%u\n", sent, node, (unsigned)s8,
         (unsigned)(uint8_t)(s8 + (uint8_t)(sent > 0 ? sent - 1 : 0)));
  if (o->wait_reply) {
    if (replies > 0) {
      qsort(lat, (size_t)replies, sizeof *lat, cmp_double);
      (void)printf("replies %ld/%ld median_us=%.0f p99_us=%.0f max_us=%.0f\n", replies, sent,
             lat[(size_t)(replies - 1) / 2], lat[(size_t)((double)(replies - 1) * 0.99)], lat[replies - 1]);
    } else {
      (void)printf("replies 0/%ld\n", sent);
    }
    if (replies != sent && rc == RC_OK) {
      (void)fprintf(stderr, "sparky-dyn: can: send: %ld of %ld commands got no TelemetryTorque echoing their seq within %g s\n",
              sent - replies, sent, timeout_s);
      rc = RC_RUNTIME;
    }
  }
  free(lat);
  can_sock_close(fd);
  return rc;
}

/* ------------------------------------------------------------------------ */
/* param                                                                    */
/* ------------------------------------------------------------------------ */

static const char *status_name(unsigned s) {
  static const char *const names[] = {"ok", "unknown parameter id", "value not finite", "out of range",
                                      "invalid model", "refused in this state (ACTIVE)", "read-only"};
  return s < sizeof names / sizeof names[0] ? names[s] : "unknown status";
}

typedef struct reply_arg {
  uint8_t id, token;
} reply_arg;

static int reply_match(const can_msg *m, void *arg) {
  reply_arg *a = arg;
  struct sparky_can_param_reply_t r;
  sparky_can_param_reply_unpack(&r, m->data, 8);
  return r.param_id == a->id && r.token == a->token;
}

/* One ParamGet (set 0) or ParamSet (set 1, of value) of parameter id, and
 * the node's ParamReply to it (the same id and token) into *reply: 1
 * answered, 0 no answer within timeout_s, -1 a send or receive error (said
 * by can_sock). */
static int param_request(int fd, long node, uint8_t id, uint8_t token, int set, float value,
                         double timeout_s, struct sparky_can_param_reply_t *reply) {
  uint8_t data[8];
  if (set) {
    struct sparky_can_param_set_t m;
    sparky_can_param_set_init(&m);
    m.param_id = id;
    m.token = token;
    m.value = value;
    sparky_can_param_set_pack(data, &m, 8);
  } else {
    struct sparky_can_param_get_t m;
    sparky_can_param_get_init(&m);
    m.param_id = id;
    m.token = token;
    sparky_can_param_get_pack(data, &m, 8);
  }
  can_msg f =
      frame(node, set ? SPARKY_CAN_PARAM_SET_FRAME_ID : SPARKY_CAN_PARAM_GET_FRAME_ID, data);
  if (can_sock_send(fd, &f) != 0) {
    return -1;
  }
  can_msg rep;
  reply_arg ra = {id, token};
  int w = wait_for(fd, FW_FRAME_ID((uint32_t)node, SPARKY_CAN_PARAM_REPLY_FRAME_ID), reply_match,
                   &ra, mono_s() + timeout_s, &rep);
  if (w == 1) {
    sparky_can_param_reply_unpack(reply, rep.data, 8);
  }
  return w;
}

/* The shortest decimal that reads back as the same 32-bit float (0.1, not
 * 0.100000001): the node holds floats, and the file should say what a
 * person would have written. */
static void float_text(char *buf, size_t n, float v) {
  int prec = 1;
  while (prec < 9) {
    (void)snprintf(buf, n, "%.*g", prec, (double)v);
    if (strtof(buf, NULL) == v) {
      break;
    }
    ++prec;
  }
  (void)snprintf(buf, n, "%.*g", prec, (double)v);
  /* %g writes 20 at one digit as 2e+01: an exponent of at least the
   * digits means a whole number, written out where that stays short
   * (%.0f prints a float's exact value, which reads back the same) */
  if (strchr(buf, 'e') != NULL && fabsf(v) >= 1.0f && fabsf(v) < 1e9f) {
    (void)snprintf(buf, n, "%.0f", (double)v);
  }
}

/* "param OP NAME: refused by node N: why (value in force: V)" on stderr. */
static void say_refused(const char *op, const char *name, long node,
                        const struct sparky_can_param_reply_t *pr) {
  char v[32];
  float_text(v, sizeof v, pr->value);
  if (pr->status == FW_PARAM_INVALID) {
    (void)fprintf(
        stderr, "sparky-dyn: can: param %s %s: refused by node %ld: %s: %s (value in force: %s)\n",
        op, name, node, status_name(pr->status), sparky_error_name((sparky_error)pr->error), v);
  } else {
    (void)fprintf(stderr,
                  "sparky-dyn: can: param %s %s: refused by node %ld: %s (value in force: %s)\n",
                  op, name, node, status_name(pr->status), v);
  }
}

static int param_list(void) {
  (void)printf("%-4s %-18s %-6s %-12s %-12s %s\n", "id", "name", "unit", "min", "max", "access");
  for (unsigned i = 0; i < FW_PARAM_COUNT; ++i) {
    const fw_param_desc *d = &fw_param_table[i];
    (void)printf("%-4u %-18s %-6s %-12g %-12g %s\n", (unsigned)d->id, d->name, d->unit[0] ? d->unit : "-",
           (double)d->min, (double)d->max, d->read_only ? "read-only" : (d->id <= FW_PARAM_EQ6_INERTIA ? "rw (library-validated)" : "rw"));
  }
  return RC_OK;
}

/* ------------------------------------------------------------------------ */
/* param dump, param load: the node's model as a parameter file             */
/* ------------------------------------------------------------------------ */

/* The firmware's entry for model key i (cli_param_keys order). */
static const fw_param_desc *model_desc(size_t i) {
  const fw_param_desc *d = fw_param_by_name(cli_param_keys[i]);
  return d != NULL && d->id <= FW_PARAM_EQ6_INERTIA ? d : NULL;
}

/* The 15 model parameters in force on the node into v, by ParamGet. */
static int read_model(int fd, long node, const char *op, double timeout_s,
                      float v[CLI_PARAM_COUNT]) {
  uint8_t token = token_now();
  for (size_t i = 0; i < CLI_PARAM_COUNT; ++i) {
    const fw_param_desc *d = model_desc(i);
    if (d == NULL) {
      can_error("param %s: %s is not a model parameter of the firmware (its table and the CLI's "
                "keys differ)",
                op, cli_param_keys[i]);
      return -1;
    }
    struct sparky_can_param_reply_t pr;
    int w = param_request(fd, node, d->id, (uint8_t)(token + i), 0, 0.0f, timeout_s, &pr);
    if (w == 0) {
      can_error("param %s: no ParamReply for %s from node %ld within %g s", op, d->name, node,
                timeout_s);
    }
    if (w != 1) {
      return -1;
    }
    if (pr.status != FW_PARAM_OK) {
      say_refused(op, d->name, node, &pr);
      return -1;
    }
    v[i] = pr.value;
  }
  return 0;
}

static int write_model_file(FILE *f, long node, const float v[CLI_PARAM_COUNT]) {
  int bad =
      fprintf(
          f,
          "# Model parameters in force on node %ld (sparky-dyn can param dump): the keys of\n"
          "# data/sparky.params, SI units; the node holds each as a 32-bit float.\n"
          "# sparky-dyn --params FILE evaluates with them; can param load FILE writes them back.\n",
          node) < 0;
  for (size_t i = 0; i < CLI_PARAM_COUNT; ++i) {
    char text[32];
    float_text(text, sizeof text, v[i]);
    const char *unit = cli_param_unit(cli_param_keys[i]);
    bad |= fprintf(f, "%s = %s%s%s\n", cli_param_keys[i], text, unit[0] != '\0' ? "  # " : "",
                   unit) < 0;
  }
  return bad ? -1 : 0;
}

static int param_dump(const can_opts *o, long node, double timeout_s) {
  char resolved[4096], err[8400];
  if (o->output != NULL &&
      atomic_classify(o->output, resolved, sizeof resolved, err, sizeof err) == ATOMIC_REFUSED) {
    /* found before the bus is asked anything */
    can_error("param dump: %s", err);
    return RC_USAGE;
  }
  int fd = can_sock_open(o->iface, 0);
  if (fd < 0) {
    return RC_RUNTIME;
  }
  float v[CLI_PARAM_COUNT];
  int r = read_model(fd, node, "dump", timeout_s, v);
  can_sock_close(fd);
  if (r != 0) {
    return RC_RUNTIME;
  }
  if (o->output == NULL) {
    if (write_model_file(stdout, node, v) != 0 || fflush(stdout) != 0) {
      can_error("param dump: write error on standard output: %s", strerror(errno));
      return RC_RUNTIME;
    }
    return RC_OK;
  }
  /* whole or not at all, as every output file of sparky-dyn */
  atomic_file af;
  if (atomic_open(&af, o->output, err, sizeof err) != 0) {
    can_error("param dump: %s", err);
    return RC_RUNTIME;
  }
  if (write_model_file(af.f, node, v) != 0) {
    atomic_abort(&af);
    can_error("param dump: write error on %s; not written", o->output);
    return RC_RUNTIME;
  }
  if (atomic_commit(&af, err, sizeof err) != 0) {
    can_error("param dump: %s", err);
    return RC_RUNTIME;
  }
  return RC_OK;
}

/* sparky_params_validate() of the model of values v (as the node would hold
 * them), which the node applies to every write. */
static sparky_error model_error(const float v[CLI_PARAM_COUNT]) {
  sparky_params p;
  memset(&p, 0, sizeof p);
  for (size_t i = 0; i < CLI_PARAM_COUNT; ++i) {
    *cli_param_field(&p, cli_param_keys[i]) = (sparky_real)v[i];
  }
  return sparky_params_validate(&p);
}

/* The file's values as 32-bit floats into want, checked as the node will
 * check them: each within the firmware's limits, the set valid.  0, or
 * RC_USAGE (said). */
static int load_values(const char *path, float want[CLI_PARAM_COUNT]) {
  sparky_params p;
  char err[8400];
  if (cli_params_load(path, &p, err, sizeof err) != 0) {
    can_error("param load: %s", err);
    return RC_USAGE;
  }
  for (size_t i = 0; i < CLI_PARAM_COUNT; ++i) {
    const fw_param_desc *d = model_desc(i);
    double v = (double)*cli_param_field(&p, cli_param_keys[i]);
    if (d == NULL || !(v >= (double)d->min && v <= (double)d->max) ||
        (d->integer && v != floor(v))) {
      can_error("param load: %s: %s = %.9g is beyond the node's limits [%g, %g]%s (sparky-dyn can "
                "param list)",
                path, cli_param_keys[i], v, d != NULL ? (double)d->min : 0.0,
                d != NULL ? (double)d->max : 0.0,
                d != NULL && d->integer ? ", a whole number" : "");
      return RC_USAGE;
    }
    want[i] = (float)v;
  }
  sparky_error e = model_error(want);
  if (e != SPARKY_OK) {
    can_error("param load: %s: the node would refuse this set: %s", path, sparky_error_name(e));
    return RC_USAGE;
  }
  return 0;
}

/* The same 32-bit pattern: -0 differs from 0 here, as it would on the node. */
static int same_float(float a, float b) {
  uint32_t x, y;
  memcpy(&x, &a, sizeof x);
  memcpy(&y, &b, sizeof y);
  return x == y;
}

/* Index of a key still to write whose write keeps the node's set valid, or
 * -1.  The one rule that ties two keys (|l_L| <= e_y/2) always leaves one
 * of them writable first, as both the old and the new set keep it. */
static int next_write(const float cur[CLI_PARAM_COUNT], const float want[CLI_PARAM_COUNT]) {
  for (size_t i = 0; i < CLI_PARAM_COUNT; ++i) {
    if (!same_float(cur[i], want[i])) {
      float cand[CLI_PARAM_COUNT];
      memcpy(cand, cur, sizeof cand);
      cand[i] = want[i];
      if (model_error(cand) == SPARKY_OK) {
        return (int)i;
      }
    }
  }
  return -1;
}

static int param_load(const can_opts *o, long node, double timeout_s) {
  float want[CLI_PARAM_COUNT], cur[CLI_PARAM_COUNT];
  if (need(o->input, "--input") != 0) {
    return RC_USAGE;
  }
  int r = load_values(o->input, want);
  if (r != 0) {
    return r;
  }
  int fd = can_sock_open(o->iface, 0);
  if (fd < 0) {
    return RC_RUNTIME;
  }
  if (read_model(fd, node, "load", timeout_s, cur) != 0) {
    can_sock_close(fd);
    return RC_RUNTIME;
  }
  int written = 0, todo = 0;
  for (size_t i = 0; i < CLI_PARAM_COUNT; ++i) {
    todo += !same_float(cur[i], want[i]);
  }
  const int changed = todo;
  uint8_t token = token_now();
  int rc = RC_OK;
  for (; todo > 0; --todo) {
    int i = next_write(cur, want);
    if (i < 0) {
      can_error("param load: no order of writes keeps node %ld's set valid", node);
      rc = RC_RUNTIME;
      break;
    }
    const fw_param_desc *d = model_desc((size_t)i);
    struct sparky_can_param_reply_t pr;
    int w = param_request(fd, node, d->id, (uint8_t)(token + written), 1, want[i], timeout_s, &pr);
    if (w == 0) {
      can_error("param load: no ParamReply for %s from node %ld within %g s", d->name, node,
                timeout_s);
    }
    if (w == 1 && pr.status != FW_PARAM_OK) {
      say_refused("load", d->name, node, &pr);
    }
    if (w != 1 || pr.status != FW_PARAM_OK || !same_float(pr.value, want[i])) {
      rc = RC_RUNTIME;
      break;
    }
    char from[32], to[32];
    float_text(from, sizeof from, cur[i]);
    float_text(to, sizeof to, want[i]);
    (void)printf("%s: %s -> %s\n", d->name, from, to);
    cur[i] = want[i];
    written++;
  }
  can_sock_close(fd);
  if (rc != RC_OK) {
    /* what the node holds now, so that nothing is left unsaid */
    can_error("param load: stopped: %d of the %d changed parameter(s) written (listed above), the "
              "other %d keep "
              "their values on node %ld",
              written, changed, changed - written, node);
    return rc;
  }
  (void)printf("node %ld: %d parameter(s) written, %d already as in %s\n", node, written,
               CLI_PARAM_COUNT - changed, o->input);
  return RC_OK;
}

static void usage(FILE *f);

static int cmd_param(int argc, char **argv) {
  if (argc >= 2 && (strcmp(argv[1], "--help") == 0 || strcmp(argv[1], "-h") == 0)) {
    usage(stdout);
    return RC_OK;
  }
  if (argc < 2 || argv[1][0] == '-') {
    (void)fprintf(
        stderr,
        "sparky-dyn: can: param needs get, set, list, dump or load (try sparky-dyn can --help)\n");
    return RC_USAGE;
  }
  const char *op = argv[1];
  char sub[32];
  (void)snprintf(sub, sizeof sub, "param %s", op);
  can_opts o;
  int r = parse_opts(argc, argv, 2, sub, &o);
  if (r != RC_OK) {
    return r;
  }
  /* --help wins over what is missing, as in the other subcommands */
  if (o.help) {
    usage(stdout);
    return RC_OK;
  }
  if (strcmp(op, "list") == 0) {
    return param_list();
  }
  if (strcmp(op, "dump") == 0 || strcmp(op, "load") == 0) {
    long node;
    double timeout_s;
    if (bus_opts(&o, &node, &timeout_s) != 0) {
      return RC_USAGE;
    }
    return op[0] == 'd' ? param_dump(&o, node, timeout_s) : param_load(&o, node, timeout_s);
  }
  int set = strcmp(op, "set") == 0;
  if (!set && strcmp(op, "get") != 0) {
    return usage_error("param: '%s' is not get, set, list, dump or load%s", op, "");
  }
  if (o.name != NULL && o.id != NULL) {
    /* one parameter per request: which of the two was meant is a guess */
    return usage_error("param %s: --name and --id exclude each other (give one)%s", op, "");
  }
  long node;
  double timeout_s;
  if (bus_opts(&o, &node, &timeout_s) != 0) {
    return RC_USAGE;
  }
  const fw_param_desc *d = NULL;
  if (o.name != NULL) {
    d = fw_param_by_name(o.name);
    if (d == NULL) {
      can_error("param: unknown name '%s' (sparky-dyn can param list)", o.name);
      return RC_USAGE;
    }
  } else if (o.id != NULL) {
    long id;
    if (whole("--id", o.id, 0, 255, &id) != 0) {
      return RC_USAGE;
    }
    d = fw_param_by_id((uint32_t)id);
    if (d == NULL) {
      (void)fprintf(stderr, "sparky-dyn: can: param: no parameter has id %ld (sending anyway)\n", id);
    }
    static fw_param_desc unknown;
    if (d == NULL) {
      unknown.id = (uint8_t)id;
      unknown.name = o.id;
      unknown.unit = "";
      d = &unknown;
    }
  } else {
    (void)fprintf(stderr, "sparky-dyn: can: param %s needs --name KEY (or --id N)\n", op);
    return RC_USAGE;
  }
  float value = 0.0f;
  if (set) {
    double v = 0.0;
    if (need(o.value, "--value") != 0) {
      return RC_USAGE;
    }
    cli_num_status st = cli_parse_double(o.value, &v);
    if (st == CLI_NUM_EMPTY || st == CLI_NUM_SYNTAX) {
      can_error("--value: '%s' is not a number", o.value);
      return RC_USAGE;
    }
    /* The value travels as a 32-bit float: NaN, infinity and anything that
     * rounds to infinity can only be refused by the node, so they are a
     * usage error here, before a socket is opened.  A finite value beyond a
     * parameter's limits is still sent: the node judges it (and says why). */
    if (st != CLI_NUM_OK || fabs(v) > (double)FLT_MAX) {
      return usage_error("--value: '%s' is not a finite number (a 32-bit float, |V| <= %.17g)%s",
                         o.value, (double)FLT_MAX, "");
    }
    value = (float)v;
  }
  int fd = can_sock_open(o.iface, 0);
  if (fd < 0) {
    return RC_RUNTIME;
  }
  struct sparky_can_param_reply_t pr;
  int w = param_request(fd, node, d->id, token_now(), set, value, timeout_s, &pr);
  can_sock_close(fd);
  if (w <= 0) {
    if (w == 0) {
      (void)fprintf(stderr, "sparky-dyn: can: param %s %s: no ParamReply from node %ld within %g s\n", op, d->name, node,
              timeout_s);
    }
    return RC_RUNTIME;
  }
  if (pr.status != FW_PARAM_OK) {
    say_refused(op, d->name, node, &pr);
    return RC_RUNTIME;
  }
  (void)printf("%s = %.9g%s%s\n", d->name, (double)pr.value, d->unit[0] ? " " : "", d->unit);
  return RC_OK;
}

/* ------------------------------------------------------------------------ */
/* monitor, log, decode                                                     */
/* ------------------------------------------------------------------------ */

static int limits(const can_opts *o, long *count, double *duration) {
  *count = -1;
  *duration = -1;
  if ((o->count != NULL && whole("--count", o->count, 1, 1000000000000L, count) != 0) ||
      (o->duration != NULL && num("--duration", o->duration, 0, 1e9, duration) != 0)) {
    return -1;
  }
  return 0;
}

static int cmd_monitor(const can_opts *o) {
  long count;
  double duration;
  if (need(o->iface, "--iface") != 0 || limits(o, &count, &duration) != 0) {
    return RC_USAGE;
  }
  int fd = can_sock_open(o->iface, 1);
  if (fd < 0) {
    return RC_RUNTIME;
  }
  catch_stop_signals();
  double end = duration >= 0 ? mono_s() + duration : -1;
  long n = 0;
  int rc = RC_OK;
  while (!g_stop && (count < 0 || n < count)) {
    double left = end < 0 ? -1 : end - mono_s();
    if (end >= 0 && left <= 0) {
      break;
    }
    can_msg m;
    int r = can_sock_recv(fd, &m, left);
    if (r == -1) {
      rc = RC_RUNTIME;
      break;
    }
    if (r != 1) {
      continue;
    }
    char log[64], desc[600];
    can_format_log(&m, o->iface, log, sizeof log);
    (void)can_describe(&m, desc, sizeof desc);
    if (printf("%s %s\n", log, desc) < 0 || fflush(stdout) != 0) {
      (void)fprintf(stderr, "sparky-dyn: can: monitor: write error on standard output\n");
      rc = RC_RUNTIME;
      break;
    }
    n++;
  }
  can_sock_close(fd);
  return rc;
}

static int cmd_log(const can_opts *o) {
  long count;
  double duration;
  if (need(o->iface, "--iface") != 0 || need(o->output, "--output") != 0 || limits(o, &count, &duration) != 0) {
    return RC_USAGE;
  }
  int fd = can_sock_open(o->iface, 1);
  if (fd < 0) {
    return RC_RUNTIME;
  }
  size_t len = strlen(o->output);
  char *tmp = malloc(len + 16);
  if (tmp == NULL) {
    can_sock_close(fd);
    return RC_RUNTIME;
  }
  (void)snprintf(tmp, len + 16, "%s.tmpXXXXXX", o->output);
  int tfd = mkstemp(tmp);
  FILE *out = tfd >= 0 ? fdopen(tfd, "w") : NULL;
  if (out == NULL) {
    can_error("log: cannot create %s: %s", tmp, strerror(errno));
    if (tfd >= 0) {
      /* Nothing was written to it: a failing close loses nothing. */
      (void)close(tfd);
      unlink(tmp);
    }
    free(tmp);
    can_sock_close(fd);
    return RC_RUNTIME;
  }
  catch_stop_signals();
  double end = duration >= 0 ? mono_s() + duration : -1;
  long n = 0;
  int write_failed = 0;
  int receive_failed = 0;
  while (!g_stop && (count < 0 || n < count)) {
    double left = end < 0 ? -1 : end - mono_s();
    if (end >= 0 && left <= 0) {
      break;
    }
    can_msg m;
    int r = can_sock_recv(fd, &m, left);
    if (r == -1) {
      receive_failed = 1;
      break;
    }
    if (r != 1) {
      continue;
    }
    char line[64];
    can_format_log(&m, o->iface, line, sizeof line);
    if (fprintf(out, "%s\n", line) < 0) {
      write_failed = 1;
      break;
    }
    n++;
  }
  can_sock_close(fd);
  if (fclose(out) != 0 || write_failed) {
    can_error("log: write error on %s; %s not written", tmp, o->output);
    unlink(tmp);
    free(tmp);
    return RC_RUNTIME;
  }
  if (rename(tmp, o->output) != 0) {
    can_error("log: rename %s -> %s: %s", tmp, o->output, strerror(errno));
    unlink(tmp);
    free(tmp);
    return RC_RUNTIME;
  }
  free(tmp);
  if (receive_failed) {
    /* The frames read before the interface failed (taken down, say) are a
       true record of the bus up to then: keep them, and say the capture
       is short, with status 1. */
    can_error(
        "log: capture on %s stopped early by a receive error; the %ld frame(s) read before it "
        "are in %s",
        o->iface, n, o->output);
    return RC_RUNTIME;
  }
  (void)printf("logged %ld frame(s) to %s\n", n, o->output);
  return RC_OK;
}

/* One input line, read byte by byte: fgets() cannot tell a NUL byte from
 * the end of its buffer, so "023#00<NUL>junk" was decoded as "023#00", and a
 * run of NULs with no line break (/dev/zero) was skipped chunk after chunk,
 * endlessly and without a word, as empty lines. */
typedef enum { LINE_EOF, LINE_WHOLE, LINE_LONG } line_status;

/* Reads up to the next '\n' (not stored) into buf, which gets at most
 * size - 1 bytes and a terminator; *len is the number stored and *nul says
 * whether one of them was a NUL byte.  LINE_LONG when the line has more than
 * size - 1 bytes: the rest is not read yet (drop_rest_of_line), so that the
 * bad line can be reported before an endless one is skipped.  A last line
 * without a newline is whole; LINE_EOF only when nothing was read. */
static line_status read_line(FILE *in, char *buf, size_t size, size_t *len, int *nul) {
  size_t n = 0;
  *nul = 0;
  int ch;
  while ((ch = getc(in)) != EOF && ch != '\n') {
    if (n + 1 == size) {
      buf[n] = '\0';
      *len = n;
      return LINE_LONG;
    }
    *nul |= ch == '\0';
    buf[n++] = (char)ch;
  }
  buf[n] = '\0';
  *len = n;
  return ch == EOF && n == 0 ? LINE_EOF : LINE_WHOLE;
}

static void drop_rest_of_line(FILE *in) {
  int ch;
  do {
    ch = getc(in);
  } while (ch != EOF && ch != '\n');
}

static int cmd_decode(const can_opts *o) {
  FILE *in = stdin;
  if (o->input != NULL && strcmp(o->input, "-") != 0) {
    in = fopen(o->input, "r");
    if (in == NULL) {
      can_error("decode: %s: %s", o->input, strerror(errno));
      return RC_RUNTIME;
    }
  }
  /* A stream filter (candump | decode | grep): each line out as it is
   * decoded, not in 4 KiB blocks when stdout is a pipe. */
  (void)setvbuf(stdout, NULL, _IOLBF, 0);
  char line[1024];
  long lineno = 0, bad_lines = 0, undecoded = 0, frames = 0;
  int wr_err = 0;
  for (;;) {
    size_t len = 0;
    int nul = 0;
    line_status ls = read_line(in, line, sizeof line, &len, &nul);
    if (ls == LINE_EOF) {
      break;
    }
    lineno++;
    if (nul || ls == LINE_LONG) {
      /* Reported at once, before the rest of a long line is skipped: that
       * rest may never end (/dev/zero), and the message is then already out. */
      if (nul) {
        can_error("decode: line %ld: NUL byte, not a candump line (binary data?)", lineno);
      } else {
        can_error("decode: line %ld: longer than %zu characters, not a candump line", lineno,
                  sizeof line - 1);
      }
      bad_lines++;
      if (ls == LINE_LONG) {
        drop_rest_of_line(in);
      }
      continue;
    }
    line[strcspn(line, "\r")] = '\0';
    const char *p = line + strspn(line, " \t");
    if (*p == '\0' || *p == '#') {
      continue;
    }
    can_msg m;
    char iface[64];
    if (can_parse_line(line, &m, iface, sizeof iface) != 0) {
      /* quoted up to 120 characters: enough to recognise it */
      can_error("decode: line %ld: not a candump line: %.120s%s", lineno, line,
                strlen(line) > 120 ? "..." : "");
      bad_lines++;
      continue;
    }
    frames++;
    char log[64], desc[600];
    can_format_log(&m, iface, log, sizeof log);
    if (can_describe(&m, desc, sizeof desc) != 0) {
      undecoded++;
    }
    if (printf("%s %s\n", log, desc) < 0) {
      wr_err = errno != 0 ? errno : EIO;
      break; /* what follows would be lost too */
    }
  }
  if (!wr_err && fflush(stdout) != 0) {
    wr_err = errno != 0 ? errno : EIO;
  }
  int rd_err = ferror(in);
  if (in != stdin) {
    (void)fclose(in); /* read-only: nothing to lose */
  }
  if (wr_err) {
    can_error("decode: standard output: write error: %s", strerror(wr_err));
    return RC_RUNTIME;
  }
  if (rd_err) {
    (void)fprintf(stderr, "sparky-dyn: can: decode: read error\n");
    return RC_RUNTIME;
  }
  if (o->strict) {
    (void)fprintf(stderr, "sparky-dyn: can: decode: %ld frame(s), %ld not decoded cleanly, %ld bad line(s)\n", frames,
            undecoded, bad_lines);
  }
  return bad_lines > 0 || (o->strict && undecoded > 0) ? RC_RUNTIME : RC_OK;
}

/* ------------------------------------------------------------------------ */
/* estop, clear-faults, version                                             */
/* ------------------------------------------------------------------------ */

static int cmd_estop(const can_opts *o) {
  long node = 0;
  if (need(o->iface, "--iface") != 0) {
    return RC_USAGE;
  }
  if (o->all && o->node != NULL) {
    /* EstopBroadcast stops every node: a --node beside it would be ignored */
    return usage_error("estop: --node and --all exclude each other%s", "");
  }
  if (!o->all && (need(o->node, "--node (or --all)") != 0 || whole("--node", o->node, 1, 63, &node) != 0)) {
    return RC_USAGE;
  }
  int fd = can_sock_open(o->iface, 0);
  if (fd < 0) {
    return RC_RUNTIME;
  }
  uint8_t d[8] = {0};
  can_msg f = frame(node, o->all ? SPARKY_CAN_ESTOP_BROADCAST_FRAME_ID : SPARKY_CAN_ESTOP_FRAME_ID, d);
  if (o->all) {
    f.id = SPARKY_CAN_ESTOP_BROADCAST_FRAME_ID;
  }
  int rc = can_sock_send(fd, &f) == 0 ? RC_OK : RC_RUNTIME;
  can_sock_close(fd);
  if (rc == RC_OK) {
    (void)printf(o->all ? "sent EstopBroadcast (every node)\n" : "sent Estop to node %ld\n", node);
  }
  return rc;
}

static int cmd_clear_faults(const can_opts *o) {
  long node;
  double timeout_s;
  if (bus_opts(o, &node, &timeout_s) != 0) {
    return RC_USAGE;
  }
  int fd = can_sock_open(o->iface, 0);
  if (fd < 0) {
    return RC_RUNTIME;
  }
  uint8_t d[8] = {(uint8_t)(o->clear_estop ? 1 : 0), 0, 0, 0, 0, 0, 0, 0};
  can_msg f = frame(node, SPARKY_CAN_CLEAR_FAULTS_FRAME_ID, d);
  int rc = can_sock_send(fd, &f) == 0 ? RC_OK : RC_RUNTIME;
  if (rc == RC_OK) {
    /* Report the state of the next heartbeat sent after the request. */
    can_msg hb;
    double t0 = mono_s();
    int w = wait_for(fd, FW_FRAME_ID((uint32_t)node, SPARKY_CAN_HEARTBEAT_FRAME_ID), NULL, NULL, t0 + timeout_s, &hb);
    if (w == 1) {
      char desc[600];
      (void)can_describe(&hb, desc, sizeof desc);
      (void)printf("sent ClearFaults%s to node %ld; next %s\n", o->clear_estop ? " (ClearEstop)" : "", node, desc);
    } else {
      (void)printf("sent ClearFaults%s to node %ld (no heartbeat seen within %g s)\n", o->clear_estop ? " (ClearEstop)" : "",
             node, timeout_s);
    }
  }
  can_sock_close(fd);
  return rc;
}

static int cmd_version(const can_opts *o) {
  long node;
  double timeout_s;
  if (bus_opts(o, &node, &timeout_s) != 0) {
    return RC_USAGE;
  }
  int fd = can_sock_open(o->iface, 0);
  if (fd < 0) {
    return RC_RUNTIME;
  }
  uint8_t d[8] = {token_now(), 0, 0, 0, 0, 0, 0, 0};
  can_msg f = frame(node, SPARKY_CAN_VERSION_GET_FRAME_ID, d);
  if (can_sock_send(fd, &f) != 0) {
    can_sock_close(fd);
    return RC_RUNTIME;
  }
  can_msg v;
  int w = wait_for(fd, FW_FRAME_ID((uint32_t)node, SPARKY_CAN_VERSION_FRAME_ID), NULL, NULL, mono_s() + timeout_s, &v);
  can_sock_close(fd);
  if (w != 1) {
    if (w == 0) {
      (void)fprintf(stderr, "sparky-dyn: can: version: no Version frame from node %ld within %g s\n", node, timeout_s);
    }
    return RC_RUNTIME;
  }
  struct sparky_can_version_t m;
  sparky_can_version_unpack(&m, v.data, 8);
  (void)printf("node %ld: protocol %u.%u, firmware %u.%u.%u, build %06x\n", node, (unsigned)m.protocol_major,
         (unsigned)m.protocol_minor, (unsigned)m.firmware_major, (unsigned)m.firmware_minor,
         (unsigned)m.firmware_patch, (unsigned)m.build_id);
  return RC_OK;
}

/* ------------------------------------------------------------------------ */

static void usage(FILE *f) {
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
      "  monitor --iface I [--count N] [--duration S]   one decoded line per frame\n"
      "  log --iface I --output FILE [--count N] [--duration S]\n"
      "       candump -L log format (canplayer -I FILE replays it); FILE appears when done;\n"
      "       if receiving fails part-way, FILE keeps the frames read and the status is 1\n"
      "  decode [--input FILE|-] [--strict]   decode a candump log (-L or default format)\n"
      "  estop --iface I (--node N | --all)\n"
      "  clear-faults --iface I --node N [--clear-estop] [--timeout S (1)]\n"
      "  version --iface I --node N [--timeout S]\n"
      "options take their value as the next argument or as --option=VALUE; numbers are\n"
      "decimal, whole numbers (node, id, seq, count, repeat) digits only\n"
      "exit status: 0 ok, 1 failure (no CAN, no reply, refused; decode: a line that is no\n"
      "candump line, and with --strict a frame not decoded cleanly), 2 usage\n");
}

int cli_can_main(int argc, char **argv) {
  if (argc < 2 || strcmp(argv[1], "--help") == 0 || strcmp(argv[1], "-h") == 0 || strcmp(argv[1], "help") == 0) {
    usage(argc < 2 ? stderr : stdout);
    return argc < 2 ? RC_USAGE : RC_OK;
  }
  const char *sub = argv[1];
  if (strcmp(sub, "param") == 0) {
    return cmd_param(argc - 1, argv + 1);
  }
  can_opts o;
  int r = parse_opts(argc, argv, 2, sub, &o);
  if (r != RC_OK) {
    return r;
  }
  if (o.help) {
    usage(stdout);
    return RC_OK;
  }
  if (strcmp(sub, "send") == 0) {
    return cmd_send(&o);
  }
  if (strcmp(sub, "monitor") == 0) {
    return cmd_monitor(&o);
  }
  if (strcmp(sub, "log") == 0) {
    return cmd_log(&o);
  }
  if (strcmp(sub, "decode") == 0) {
    return cmd_decode(&o);
  }
  if (strcmp(sub, "estop") == 0) {
    return cmd_estop(&o);
  }
  if (strcmp(sub, "clear-faults") == 0) {
    return cmd_clear_faults(&o);
  }
  if (strcmp(sub, "version") == 0) {
    return cmd_version(&o);
  }
  return usage_error("unknown subcommand '%s'%s", sub, "");
}
