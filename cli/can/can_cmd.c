/*
 * can_cmd.c - `sparky-dyn can ...`: host tools for the Sparky motor
 * controller on SocketCAN (protocol: data/sparky.dbc, docs/protocol.md).
 *
 *   can send     --iface I --node N --mode torque|accel|idle [--setpoint X] ...
 *   can send     --iface I --node N --mode velocity --velocity V ...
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
 * This file has the bus subcommands but param, which is can_param.c;
 * cli/cmd_can.c dispatches to them; what they share (options, frames) is
 * can_util.h.
 */
#include "can_cmd.h"

#include <errno.h>
#include <math.h>
#include <signal.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>
#include <unistd.h>

#include "../../firmware/core/fw_core.h"
#include "../../firmware/proto/sparky_can.h"
#include "../atomic.h"
#include "can_print_gen.h"
#include "can_sock.h"
#include "can_util.h"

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
  cli_error("can: %s: '%s' is not one of%s", opt, v, list);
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
  int r = can_wait_for(fd, hb, NULL, NULL, can_mono_s() + timeout_s, &m);
  if (r <= 0) {
    if (r == 0) {
      cli_error("can: send: no Heartbeat from node %ld within %g s to take the sequence number "
                "from (give --seq, or is the node running?)",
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

/* The option s of opt as a number in the DBC range [lo, hi] of the Command
 * signal it sets (CAN_LIMIT_COMMAND_*): 0 (in *out; nothing when s is
 * NULL), or -1 (said). */
static int command_num(const char *opt, const char *s, double lo, double hi, double *out) {
  return s == NULL ? 0 : can_num(opt, s, lo, hi, out);
}

/* What `can send` sends, from its options: the Command (its seq set per
 * frame) and how often, to whom. */
typedef struct send_plan {
  struct sparky_can_command_t cmd;
  long node;
  double timeout_s;
  long seq;    /* of the first frame; -1: the node's CmdSeqEcho + 1 */
  long repeat; /* frames */
  double period_ms;
  int wait_reply;
} send_plan;

/* --mode, --contact-mode and --direction into p->cmd. */
static int send_enums(const can_opts *o, send_plan *p) {
  static const char *const modes[] = {"idle", "torque", "accel", "velocity"};
  static const char *const contacts[] = {"push", "lift-push", "lift-pull"};
  static const char *const dirs[] = {"rest", "forward", "backward"};
  int mode = 0, contact = 0, dir = 1;
  if (pick("--mode", o->mode, modes, 4, &mode) != 0 ||
      (o->contact != NULL && pick("--contact-mode", o->contact, contacts, 3, &contact) != 0) ||
      (o->direction != NULL && pick("--direction", o->direction, dirs, 3, &dir) != 0)) {
    return -1;
  }
  p->cmd.mode = (uint8_t)mode;
  p->cmd.contact_mode = (uint8_t)contact;
  p->cmd.direction = (uint8_t)dir;
  return 0;
}

/* The Command modes (the DBC's Mode values) as bits of which take an option. */
#define MODE_BIT(m) (1u << (m))
#define TORQUE_ACCEL                                                                               \
  (MODE_BIT(SPARKY_CAN_COMMAND_MODE_TORQUE_CHOICE) | MODE_BIT(SPARKY_CAN_COMMAND_MODE_ACCEL_CHOICE))

/* The node reads each set point option in some modes only (docs/protocol.md:
 * an idle Command none, a velocity Command its VelocitySetpoint alone): one
 * given to another mode would be silently dropped, so it is refused. */
static int mode_takes_them(const can_opts *o, unsigned mode) {
  static const struct {
    const char *name;
    size_t off;
    unsigned modes;
    const char *takers;
  } setpoint_only[] = {
      {"--setpoint", offsetof(can_opts, setpoint), TORQUE_ACCEL, "torque and accel do"},
      {"--theta", offsetof(can_opts, theta), TORQUE_ACCEL, "torque and accel do"},
      {"--phi", offsetof(can_opts, phi), TORQUE_ACCEL, "torque and accel do"},
      {"--contact-mode", offsetof(can_opts, contact), TORQUE_ACCEL, "torque and accel do"},
      {"--direction", offsetof(can_opts, direction), TORQUE_ACCEL, "torque and accel do"},
      {"--velocity", offsetof(can_opts, velocity),
       MODE_BIT(SPARKY_CAN_COMMAND_MODE_VELOCITY_CHOICE), "velocity does"}};
  for (size_t k = 0; k < sizeof setpoint_only / sizeof setpoint_only[0]; ++k) {
    if (*(const char *const *)(const void *)((const char *)o + setpoint_only[k].off) == NULL ||
        (setpoint_only[k].modes & MODE_BIT(mode)) != 0u) {
      continue;
    }
    if (mode == SPARKY_CAN_COMMAND_MODE_IDLE_CHOICE)
      cli_error("can: send: %s: --mode idle takes none (only %s)" CAN_SEE_HELP,
                setpoint_only[k].name, setpoint_only[k].takers);
    else
      cli_error("can: send: %s: --mode %s does not take it (only %s)" CAN_SEE_HELP,
                setpoint_only[k].name, o->mode, setpoint_only[k].takers);
    return -1;
  }
  return 0;
}

/* The setpoint (or --velocity), --theta and --phi, each within its
 * signal's DBC range, encoded into p->cmd. */
static int send_setpoint(const can_opts *o, send_plan *p) {
  double setpoint = 0, theta = 1.5708, phi = 0, velocity = 0;
  int torque = p->cmd.mode == SPARKY_CAN_COMMAND_MODE_TORQUE_CHOICE,
      accel = p->cmd.mode == SPARKY_CAN_COMMAND_MODE_ACCEL_CHOICE,
      vel = p->cmd.mode == SPARKY_CAN_COMMAND_MODE_VELOCITY_CHOICE;
  if ((torque && command_num("--setpoint (N*m)", o->setpoint, CAN_LIMIT_COMMAND_TORQUE_SETPOINT_MIN,
                             CAN_LIMIT_COMMAND_TORQUE_SETPOINT_MAX, &setpoint) != 0) ||
      (accel && command_num("--setpoint (m/s^2)", o->setpoint, CAN_LIMIT_COMMAND_ACCEL_SETPOINT_MIN,
                            CAN_LIMIT_COMMAND_ACCEL_SETPOINT_MAX, &setpoint) != 0) ||
      (vel && command_num("--velocity (m/s)", o->velocity, CAN_LIMIT_COMMAND_VELOCITY_SETPOINT_MIN,
                          CAN_LIMIT_COMMAND_VELOCITY_SETPOINT_MAX, &velocity) != 0) ||
      command_num("--theta (rad)", o->theta, CAN_LIMIT_COMMAND_THETA_MIN,
                  CAN_LIMIT_COMMAND_THETA_MAX, &theta) != 0 ||
      command_num("--phi (rad)", o->phi, CAN_LIMIT_COMMAND_PHI_MIN, CAN_LIMIT_COMMAND_PHI_MAX,
                  &phi) != 0) {
    return -1;
  }
  if (torque) {
    p->cmd.torque_setpoint = sparky_can_command_torque_setpoint_encode((float)setpoint);
  } else if (accel) {
    p->cmd.accel_setpoint = sparky_can_command_accel_setpoint_encode((float)setpoint);
  } else if (vel) {
    p->cmd.velocity_setpoint = sparky_can_command_velocity_setpoint_encode((float)velocity);
  }
  p->cmd.theta = sparky_can_command_theta_encode((float)theta);
  p->cmd.phi = sparky_can_command_phi_encode((float)phi);
  return 0;
}

/* Every option of `can send` into *p, checked before the bus is opened:
 * 0, or -1 (a usage error, said). */
static int send_plan_from(const can_opts *o, send_plan *p) {
  memset(p, 0, sizeof *p);
  sparky_can_command_init(&p->cmd);
  p->seq = -1;
  p->repeat = 1;
  p->period_ms = 10;
  p->wait_reply = o->wait_reply;
  if (can_bus_opts(o, &p->node, &p->timeout_s) != 0 || can_need(o->mode, "--mode") != 0 ||
      send_enums(o, p) != 0) {
    return -1;
  }
  const unsigned mode = p->cmd.mode;
  if (mode_takes_them(o, mode) != 0 ||
      (mode == SPARKY_CAN_COMMAND_MODE_VELOCITY_CHOICE &&
       can_need(o->velocity, "--velocity (for --mode velocity)") != 0) ||
      ((MODE_BIT(mode) & TORQUE_ACCEL) != 0u &&
       can_need(o->setpoint, "--setpoint (for --mode torque|accel)") != 0)) {
    return -1;
  }
  if (send_setpoint(o, p) != 0 ||
      (o->seq != NULL && can_whole("--seq", o->seq, (long)CAN_LIMIT_COMMAND_SEQ_MIN,
                                   (long)CAN_LIMIT_COMMAND_SEQ_MAX, &p->seq) != 0) ||
      (o->repeat != NULL && can_whole("--repeat", o->repeat, 1, 100000000, &p->repeat) != 0) ||
      (o->period_ms != NULL &&
       can_num("--period-ms", o->period_ms, 0, 60000, &p->period_ms) != 0)) {
    return -1;
  }
  return 0;
}

/* What the frames sent so far came to: the replies waited for and their
 * latencies (microseconds, as many as replies). */
typedef struct send_tally {
  long sent, replies;
  double *lat_us;
} send_tally;

/* With --wait-reply: the TelemetryTorque echoing the seq of the Command
 * sent at t0 (can_mono_s), its latency into t (printed for a few frames).
 * 0 (also when none came in time: counted by the caller), -1 a receive
 * error. */
static int await_echo(int fd, const send_plan *p, uint8_t seq, double t0, send_tally *t) {
  can_msg r;
  echo_arg e = {seq};
  uint32_t tlm_id = FW_FRAME_ID((uint32_t)p->node, SPARKY_CAN_TELEMETRY_TORQUE_FRAME_ID);
  int w = can_wait_for(fd, tlm_id, echo_match, &e, t0 + p->timeout_s, &r);
  if (w < 0) {
    return -1;
  }
  if (w == 1) {
    double us = (can_mono_s() - t0) * 1e6;
    t->lat_us[t->replies++] = us;
    if (p->repeat <= 10) {
      char desc[600];
      (void)can_describe(&r, desc, sizeof desc);
      (void)printf("reply %s latency_us=%.0f\n", desc, us);
    }
  }
  return 0;
}

/* One Command with sequence number seq, said for a few frames, and its
 * echo waited for with --wait-reply.  0, or -1 (said by can_sock). */
static int send_one(int fd, const send_plan *p, uint8_t seq, send_tally *t) {
  struct sparky_can_command_t m = p->cmd;
  m.seq = seq;
  uint8_t d[8];
  sparky_can_command_pack(d, &m, 8);
  can_msg f = can_frame(p->node, SPARKY_CAN_COMMAND_FRAME_ID, d);
  double t0 = can_mono_s();
  if (can_sock_send(fd, &f) != 0) {
    return -1;
  }
  t->sent++;
  if (p->repeat <= 10) {
    char desc[600];
    (void)can_describe(&f, desc, sizeof desc); /* the text says what is wrong */
    (void)printf("sent %s\n", desc);
  }
  return p->wait_reply ? await_echo(fd, p, seq, t0, t) : 0;
}

/* Sleep until *t_next (can_mono_s seconds), then set the next deadline. */
static void pace(double *t_next, double period_ms) {
  *t_next += period_ms * 1e-3;
  double wait = *t_next - can_mono_s();
  if (wait > 0) {
    struct timespec ts = {(time_t)wait, (long)((wait - floor(wait)) * 1e9)};
    nanosleep(&ts, NULL);
  }
}

/* The summary lines on stdout; with --wait-reply a Command without its echo
 * is a failure (CLI_RUNTIME, said), unless rc already is one. */
static int send_summary(const send_plan *p, uint8_t s8, send_tally *t, int rc) {
  (void)printf("sent %ld command(s) to node %ld, seq %u..%u\n", t->sent, p->node, (unsigned)s8,
               (unsigned)(uint8_t)(s8 + (uint8_t)(t->sent > 0 ? t->sent - 1 : 0)));
  if (!p->wait_reply) {
    return rc;
  }
  if (t->replies > 0) {
    double *lat = t->lat_us;
    size_t n = (size_t)t->replies;
    qsort(lat, n, sizeof *lat, cmp_double);
    (void)printf("replies %ld/%ld median_us=%.0f p99_us=%.0f max_us=%.0f\n", t->replies, t->sent,
                 lat[(n - 1) / 2], lat[(size_t)((double)(n - 1) * 0.99)], lat[n - 1]);
  } else {
    (void)printf("replies 0/%ld\n", t->sent);
  }
  if (t->replies != t->sent && rc == CLI_OK) {
    cli_error("can: send: %ld of %ld commands got no TelemetryTorque echoing their seq within %g s",
              t->sent - t->replies, t->sent, p->timeout_s);
    rc = CLI_RUNTIME;
  }
  return rc;
}

/* --repeat Commands, one each --period-ms, from sequence number s8 on. */
static int send_all(int fd, const send_plan *p, uint8_t s8) {
  send_tally t = {0, 0, NULL};
  if (p->wait_reply && (t.lat_us = calloc((size_t)p->repeat, sizeof *t.lat_us)) == NULL) {
    cli_error("can: send: out of memory");
    return CLI_RUNTIME;
  }
  int rc = CLI_OK;
  double t_next = can_mono_s();
  for (long i = 0; i < p->repeat && rc == CLI_OK; ++i) {
    if (send_one(fd, p, (uint8_t)(s8 + (uint8_t)i), &t) != 0) {
      rc = CLI_RUNTIME;
    } else if (i + 1 < p->repeat) {
      pace(&t_next, p->period_ms);
    }
  }
  rc = send_summary(p, s8, &t, rc);
  free(t.lat_us);
  return rc;
}

int can_send_command_data(const can_opts *o, uint8_t data[8]) {
  send_plan p;
  if (send_plan_from(o, &p) != 0) {
    return -1;
  }
  p.cmd.seq = (uint8_t)(p.seq < 0 ? 0 : p.seq);
  return sparky_can_command_pack(data, &p.cmd, 8) == 8 ? 0 : -1;
}

int can_cmd_send(const can_opts *o) {
  send_plan p;
  if (send_plan_from(o, &p) != 0) {
    return CLI_USAGE;
  }
  int fd = can_sock_open(o->iface, 0);
  if (fd < 0) {
    return CLI_RUNTIME;
  }
  uint8_t s8 = (uint8_t)p.seq;
  int rc =
      p.seq < 0 && next_seq(fd, p.node, p.timeout_s, &s8) != 0 ? CLI_RUNTIME : send_all(fd, &p, s8);
  can_sock_close(fd);
  return rc;
}

/* ------------------------------------------------------------------------ */
/* monitor, log, decode                                                     */
/* ------------------------------------------------------------------------ */

static int limits(const can_opts *o, long *count, double *duration) {
  *count = -1;
  *duration = -1;
  if ((o->count != NULL && can_whole("--count", o->count, 1, 1000000000000L, count) != 0) ||
      (o->duration != NULL && can_num("--duration", o->duration, 0, 1e9, duration) != 0)) {
    return -1;
  }
  return 0;
}

/* --node of monitor and decode: 1..FW_NODE_MAX into *node, or -1 (every node). */
static int node_filter(const can_opts *o, long *node) {
  *node = -1;
  return o->node != NULL ? can_whole("--node", o->node, 1, (long)FW_NODE_MAX, node) : 0;
}

/* 1 if m is to be shown under node_filter()'s node: a frame of that node
 * (standard identifier node << 5 | command), or the EstopBroadcast, which
 * every node obeys.  Frames of no Sparky node (extended identifiers) are
 * left out. */
static int of_node(const can_msg *m, long node) {
  return node < 0 ||
         (!m->ext && ((long)(m->id >> 5) == node || m->id == SPARKY_CAN_ESTOP_BROADCAST_FRAME_ID));
}

/* A frame received (receive_frames): 0 taken (counted), 1 left out, -1
 * a failure that ends the capture (said by the callee). */
typedef int (*frame_fn)(const can_msg *m, void *ctx);

enum { RECV_DONE = 0, RECV_FAILED = -1, TAKE_FAILED = -2 };

/* Frames from fd, each to take, until count of them were taken (count < 0:
 * no limit), duration seconds passed (< 0: none), or SIGINT/SIGTERM.
 * RECV_DONE, RECV_FAILED (a receive error, said by can_sock) or
 * TAKE_FAILED; *n is the number taken either way. */
static int receive_frames(int fd, long count, double duration, frame_fn take, void *ctx, long *n) {
  catch_stop_signals();
  double end = duration >= 0 ? can_mono_s() + duration : -1;
  *n = 0;
  while (!g_stop && (count < 0 || *n < count)) {
    double left = end < 0 ? -1 : end - can_mono_s();
    if (end >= 0 && left <= 0) {
      break;
    }
    can_msg m;
    int r = can_sock_recv(fd, &m, left);
    if (r == -1) {
      return RECV_FAILED;
    }
    int t = r == 1 ? take(&m, ctx) : 1;
    if (t < 0) {
      return TAKE_FAILED;
    }
    *n += t == 0;
  }
  return RECV_DONE;
}

typedef struct monitor_ctx {
  const char *iface;
  long node;
} monitor_ctx;

/* One decoded line on stdout per frame of the --node (all without). */
static int monitor_frame(const can_msg *m, void *ctx) {
  const monitor_ctx *c = ctx;
  if (!of_node(m, c->node)) {
    return 1;
  }
  char log[64], desc[600];
  can_format_log(m, c->iface, log, sizeof log);
  (void)can_describe(m, desc, sizeof desc);
  if (printf("%s %s\n", log, desc) < 0 || fflush(stdout) != 0) {
    cli_error("can: monitor: write error on standard output");
    return -1;
  }
  return 0;
}

int can_cmd_monitor(const can_opts *o) {
  long count;
  double duration;
  monitor_ctx c = {o->iface, -1};
  if (can_need(o->iface, "--iface") != 0 || limits(o, &count, &duration) != 0 ||
      node_filter(o, &c.node) != 0) {
    return CLI_USAGE;
  }
  int fd = can_sock_open(o->iface, 1);
  if (fd < 0) {
    return CLI_RUNTIME;
  }
  long n;
  int r = receive_frames(fd, count, duration, monitor_frame, &c, &n);
  can_sock_close(fd);
  return r == RECV_DONE ? CLI_OK : CLI_RUNTIME;
}

typedef struct log_ctx {
  const char *iface;
  FILE *f;
} log_ctx;

/* One candump -L line per frame. */
static int log_frame(const can_msg *m, void *ctx) {
  const log_ctx *c = ctx;
  char line[64];
  can_format_log(m, c->iface, line, sizeof line);
  return fprintf(c->f, "%s\n", line) < 0 ? -1 : 0;
}

/* The capture's file in place (atomic.h: it appears whole, when done) and
 * the outcome said.  A capture cut short by a receive error is kept: the
 * frames read before the interface failed (taken down, say) are a true
 * record of the bus up to then; the status says it is short. */
static int log_finish(atomic_file *af, const can_opts *o, int r, long n) {
  char err[8400];
  if (r == TAKE_FAILED) {
    atomic_abort(af);
    cli_error("can: log: write error on %s; not written", o->output);
    return CLI_RUNTIME;
  }
  if (atomic_commit(af, err, sizeof err) != 0) {
    cli_error("can: log: %s", err);
    return CLI_RUNTIME;
  }
  if (r == RECV_FAILED) {
    cli_error("can: log: capture on %s stopped early by a receive error; the %ld frame(s) read "
              "before it are in %s",
              o->iface, n, o->output);
    return CLI_RUNTIME;
  }
  (void)printf("logged %ld frame(s) to %s\n", n, o->output);
  return CLI_OK;
}

int can_cmd_log(const can_opts *o) {
  long count;
  double duration;
  if (can_need(o->iface, "--iface") != 0 || can_need(o->output, "--output") != 0 ||
      limits(o, &count, &duration) != 0) {
    return CLI_USAGE;
  }
  int fd = can_sock_open(o->iface, 1);
  if (fd < 0) {
    return CLI_RUNTIME;
  }
  atomic_file af;
  char err[8400];
  if (atomic_open(&af, o->output, err, sizeof err) != 0) {
    cli_error("can: log: %s", err);
    can_sock_close(fd);
    return CLI_RUNTIME;
  }
  log_ctx c = {o->iface, af.f};
  long n;
  int r = receive_frames(fd, count, duration, log_frame, &c, &n);
  can_sock_close(fd);
  return log_finish(&af, o, r, n);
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

/* What decode has read so far. */
typedef struct decode_tally {
  long lineno, bad_lines, undecoded, frames;
} decode_tally;

/* One whole line (no NUL byte): a comment or blank line is skipped, a
 * candump line of the --node decoded onto stdout, anything else a bad line
 * (said).  0, or an errno value when stdout failed. */
static int decode_line(char *line, long node, decode_tally *t) {
  line[strcspn(line, "\r")] = '\0';
  const char *p = line + strspn(line, " \t");
  if (*p == '\0' || *p == '#') {
    return 0;
  }
  can_msg m;
  char iface[64];
  if (can_parse_line(line, &m, iface, sizeof iface) != 0) {
    /* quoted up to 120 characters: enough to recognise it */
    cli_error("can: decode: line %ld: not a candump line: %.120s%s", t->lineno, line,
              strlen(line) > 120 ? "..." : "");
    t->bad_lines++;
    return 0;
  }
  if (!of_node(&m, node)) {
    return 0;
  }
  t->frames++;
  char log[64], desc[600];
  can_format_log(&m, iface, log, sizeof log);
  if (can_describe(&m, desc, sizeof desc) != 0) {
    t->undecoded++;
  }
  return printf("%s %s\n", log, desc) < 0 ? (errno != 0 ? errno : EIO) : 0;
}

/* Every line of in through decode_line: 0, or an errno value when stdout
 * failed (what follows would be lost too, so reading stops there). */
static int decode_stream(FILE *in, long node, decode_tally *t) {
  char line[1024];
  for (;;) {
    size_t len = 0;
    int nul = 0;
    line_status ls = read_line(in, line, sizeof line, &len, &nul);
    if (ls == LINE_EOF) {
      return 0;
    }
    t->lineno++;
    if (nul || ls == LINE_LONG) {
      /* Reported at once, before the rest of a long line is skipped: that
       * rest may never end (/dev/zero), and the message is then already out. */
      if (nul) {
        cli_error("can: decode: line %ld: NUL byte, not a candump line (binary data?)", t->lineno);
      } else {
        cli_error("can: decode: line %ld: longer than %zu characters, not a candump line",
                  t->lineno, sizeof line - 1);
      }
      t->bad_lines++;
      if (ls == LINE_LONG) {
        drop_rest_of_line(in);
      }
      continue;
    }
    int e = decode_line(line, node, t);
    if (e != 0) {
      return e;
    }
  }
}

int can_cmd_decode(const can_opts *o) {
  long node;
  if (node_filter(o, &node) != 0) {
    return CLI_USAGE;
  }
  FILE *in = stdin;
  if (o->input != NULL && strcmp(o->input, "-") != 0 && (in = fopen(o->input, "r")) == NULL) {
    cli_error("can: decode: %s: %s", o->input, strerror(errno));
    return CLI_RUNTIME;
  }
  /* A stream filter (candump | decode | grep): each line out as it is
   * decoded, not in 4 KiB blocks when stdout is a pipe. */
  (void)setvbuf(stdout, NULL, _IOLBF, 0);
  decode_tally t = {0, 0, 0, 0};
  int wr_err = decode_stream(in, node, &t);
  if (!wr_err && fflush(stdout) != 0) {
    wr_err = errno != 0 ? errno : EIO;
  }
  int rd_err = ferror(in);
  if (in != stdin) {
    (void)fclose(in); /* read-only: nothing to lose */
  }
  if (wr_err) {
    cli_error("can: decode: standard output: write error: %s", strerror(wr_err));
    return CLI_RUNTIME;
  }
  if (rd_err) {
    cli_error("can: decode: read error");
    return CLI_RUNTIME;
  }
  if (o->strict) {
    cli_error("can: decode: %ld frame(s), %ld not decoded cleanly, %ld bad line(s)", t.frames,
              t.undecoded, t.bad_lines);
  }
  return t.bad_lines > 0 || (o->strict && t.undecoded > 0) ? CLI_RUNTIME : CLI_OK;
}

/* ------------------------------------------------------------------------ */
/* estop, clear-faults, version                                             */
/* ------------------------------------------------------------------------ */

int can_cmd_estop(const can_opts *o) {
  long node = 0;
  if (can_need(o->iface, "--iface") != 0) {
    return CLI_USAGE;
  }
  if (o->all && o->node != NULL) {
    /* EstopBroadcast stops every node: a --node beside it would be ignored */
    cli_error("can: estop: --node and --all exclude each other" CAN_SEE_HELP);
    return CLI_USAGE;
  }
  if (!o->all && (can_need(o->node, "--node (or --all)") != 0 ||
                  can_whole("--node", o->node, 1, (long)FW_NODE_MAX, &node) != 0)) {
    return CLI_USAGE;
  }
  int fd = can_sock_open(o->iface, 0);
  if (fd < 0) {
    return CLI_RUNTIME;
  }
  uint8_t d[8] = {0};
  can_msg f =
      can_frame(node, o->all ? SPARKY_CAN_ESTOP_BROADCAST_FRAME_ID : SPARKY_CAN_ESTOP_FRAME_ID, d);
  if (o->all) {
    f.id = SPARKY_CAN_ESTOP_BROADCAST_FRAME_ID;
  }
  int rc = can_sock_send(fd, &f) == 0 ? CLI_OK : CLI_RUNTIME;
  can_sock_close(fd);
  if (rc == CLI_OK) {
    (void)printf(o->all ? "sent EstopBroadcast (every node)\n" : "sent Estop to node %ld\n", node);
  }
  return rc;
}

int can_cmd_clear_faults(const can_opts *o) {
  long node;
  double timeout_s;
  if (can_bus_opts(o, &node, &timeout_s) != 0) {
    return CLI_USAGE;
  }
  int fd = can_sock_open(o->iface, 0);
  if (fd < 0) {
    return CLI_RUNTIME;
  }
  uint8_t d[8] = {(uint8_t)(o->clear_estop ? 1 : 0), 0, 0, 0, 0, 0, 0, 0};
  can_msg f = can_frame(node, SPARKY_CAN_CLEAR_FAULTS_FRAME_ID, d);
  int rc = can_sock_send(fd, &f) == 0 ? CLI_OK : CLI_RUNTIME;
  if (rc == CLI_OK) {
    /* Report the state of the next heartbeat sent after the request. */
    can_msg hb;
    double t0 = can_mono_s();
    int w = can_wait_for(fd, FW_FRAME_ID((uint32_t)node, SPARKY_CAN_HEARTBEAT_FRAME_ID), NULL, NULL,
                         t0 + timeout_s, &hb);
    if (w == 1) {
      char desc[600];
      (void)can_describe(&hb, desc, sizeof desc);
      (void)printf("sent ClearFaults%s to node %ld; next %s\n",
                   o->clear_estop ? " (ClearEstop)" : "", node, desc);
    } else {
      (void)printf("sent ClearFaults%s to node %ld (no heartbeat seen within %g s)\n",
                   o->clear_estop ? " (ClearEstop)" : "", node, timeout_s);
    }
  }
  can_sock_close(fd);
  return rc;
}

int can_cmd_version(const can_opts *o) {
  long node;
  double timeout_s;
  if (can_bus_opts(o, &node, &timeout_s) != 0) {
    return CLI_USAGE;
  }
  int fd = can_sock_open(o->iface, 0);
  if (fd < 0) {
    return CLI_RUNTIME;
  }
  uint8_t d[8] = {can_token_now(), 0, 0, 0, 0, 0, 0, 0};
  can_msg f = can_frame(node, SPARKY_CAN_VERSION_GET_FRAME_ID, d);
  if (can_sock_send(fd, &f) != 0) {
    can_sock_close(fd);
    return CLI_RUNTIME;
  }
  can_msg v;
  int w = can_wait_for(fd, FW_FRAME_ID((uint32_t)node, SPARKY_CAN_VERSION_FRAME_ID), NULL, NULL,
                       can_mono_s() + timeout_s, &v);
  can_sock_close(fd);
  if (w != 1) {
    if (w == 0) {
      cli_error("can: version: no Version frame from node %ld within %g s", node, timeout_s);
    }
    return CLI_RUNTIME;
  }
  struct sparky_can_version_t m;
  sparky_can_version_unpack(&m, v.data, 8);
  (void)printf("node %ld: protocol %u.%u, firmware %u.%u.%u, build %06x\n", node,
               (unsigned)m.protocol_major, (unsigned)m.protocol_minor, (unsigned)m.firmware_major,
               (unsigned)m.firmware_minor, (unsigned)m.firmware_patch, (unsigned)m.build_id);
  return CLI_OK;
}
