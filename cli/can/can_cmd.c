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
 * This file has the entry point and the bus subcommands but param, which is
 * can_param.c; what they share (options, messages, frames) is can_util.h.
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
  int r = can_wait_for(fd, hb, NULL, NULL, can_mono_s() + timeout_s, &m);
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
  if (can_bus_opts(o, &node, &timeout_s) != 0 || can_need(o->mode, "--mode") != 0) {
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
  if (mode != 0 && can_need(o->setpoint, "--setpoint (for --mode torque|accel)") != 0) {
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
      return can_usage_error("send: %s: --mode idle takes none (only torque and accel do)",
                             setpoint_only[k].name);
    }
  }
  if ((mode == 1 && can_num("--setpoint (N*m)", o->setpoint, -300, 300, &setpoint) != 0) ||
      (mode == 2 && can_num("--setpoint (m/s^2)", o->setpoint, -30, 30, &setpoint) != 0) ||
      (o->theta != NULL && can_num("--theta (rad)", o->theta, 0.002, 3.1396, &theta) != 0) ||
      (o->phi != NULL && can_num("--phi (rad)", o->phi, -1.5708, 1.5708, &phi) != 0) ||
      (o->seq != NULL && can_whole("--seq", o->seq, 0, 255, &seq) != 0) ||
      (o->repeat != NULL && can_whole("--repeat", o->repeat, 1, 100000000, &repeat) != 0) ||
      (o->period_ms != NULL && can_num("--period-ms", o->period_ms, 0, 60000, &period_ms) != 0)) {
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
  double t_next = can_mono_s();
  uint32_t tlm_id = FW_FRAME_ID((uint32_t)node, SPARKY_CAN_TELEMETRY_TORQUE_FRAME_ID);
  for (long i = 0; i < repeat && rc == RC_OK; ++i) {
    m.seq = (uint8_t)(s8 + (uint8_t)i);
    uint8_t d[8];
    sparky_can_command_pack(d, &m, 8);
    can_msg f = can_frame(node, SPARKY_CAN_COMMAND_FRAME_ID, d);
    double t0 = can_mono_s();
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
      int w = can_wait_for(fd, tlm_id, echo_match, &e, t0 + timeout_s, &r);
      if (w < 0) {
        rc = RC_RUNTIME;
      } else if (w == 1) {
        lat[replies++] = (can_mono_s() - t0) * 1e6;
        if (repeat <= 10) {
          char desc[600];
          (void)can_describe(&r, desc, sizeof desc);
          (void)printf("reply %s latency_us=%.0f\n", desc, lat[replies - 1]);
        }
      }
    }
    t_next += period_ms * 1e-3;
    double wait = t_next - can_mono_s();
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

/* --node of monitor and decode: 1..63 into *node, or -1 (every node). */
static int node_filter(const can_opts *o, long *node) {
  *node = -1;
  return o->node != NULL ? can_whole("--node", o->node, 1, 63, node) : 0;
}

/* 1 if m is to be shown under node_filter()'s node: a frame of that node
 * (standard identifier node << 5 | command), or the EstopBroadcast, which
 * every node obeys.  Frames of no Sparky node (extended identifiers) are
 * left out. */
static int of_node(const can_msg *m, long node) {
  return node < 0 ||
         (!m->ext && ((long)(m->id >> 5) == node || m->id == SPARKY_CAN_ESTOP_BROADCAST_FRAME_ID));
}

static int cmd_monitor(const can_opts *o) {
  long count;
  double duration;
  long node;
  if (can_need(o->iface, "--iface") != 0 || limits(o, &count, &duration) != 0 ||
      node_filter(o, &node) != 0) {
    return RC_USAGE;
  }
  int fd = can_sock_open(o->iface, 1);
  if (fd < 0) {
    return RC_RUNTIME;
  }
  catch_stop_signals();
  double end = duration >= 0 ? can_mono_s() + duration : -1;
  long n = 0;
  int rc = RC_OK;
  while (!g_stop && (count < 0 || n < count)) {
    double left = end < 0 ? -1 : end - can_mono_s();
    if (end >= 0 && left <= 0) {
      break;
    }
    can_msg m;
    int r = can_sock_recv(fd, &m, left);
    if (r == -1) {
      rc = RC_RUNTIME;
      break;
    }
    if (r != 1 || !of_node(&m, node)) {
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
  if (can_need(o->iface, "--iface") != 0 || can_need(o->output, "--output") != 0 ||
      limits(o, &count, &duration) != 0) {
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
  double end = duration >= 0 ? can_mono_s() + duration : -1;
  long n = 0;
  int write_failed = 0;
  int receive_failed = 0;
  while (!g_stop && (count < 0 || n < count)) {
    double left = end < 0 ? -1 : end - can_mono_s();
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
  long node;
  if (node_filter(o, &node) != 0) {
    return RC_USAGE;
  }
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
    if (!of_node(&m, node)) {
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
    (void)fprintf(
        stderr, "sparky-dyn: can: decode: %ld frame(s), %ld not decoded cleanly, %ld bad line(s)\n",
        frames, undecoded, bad_lines);
  }
  return bad_lines > 0 || (o->strict && undecoded > 0) ? RC_RUNTIME : RC_OK;
}

/* ------------------------------------------------------------------------ */
/* estop, clear-faults, version                                             */
/* ------------------------------------------------------------------------ */

static int cmd_estop(const can_opts *o) {
  long node = 0;
  if (can_need(o->iface, "--iface") != 0) {
    return RC_USAGE;
  }
  if (o->all && o->node != NULL) {
    /* EstopBroadcast stops every node: a --node beside it would be ignored */
    return can_usage_error("estop: --node and --all exclude each other%s", "");
  }
  if (!o->all && (can_need(o->node, "--node (or --all)") != 0 ||
                  can_whole("--node", o->node, 1, 63, &node) != 0)) {
    return RC_USAGE;
  }
  int fd = can_sock_open(o->iface, 0);
  if (fd < 0) {
    return RC_RUNTIME;
  }
  uint8_t d[8] = {0};
  can_msg f =
      can_frame(node, o->all ? SPARKY_CAN_ESTOP_BROADCAST_FRAME_ID : SPARKY_CAN_ESTOP_FRAME_ID, d);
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
  if (can_bus_opts(o, &node, &timeout_s) != 0) {
    return RC_USAGE;
  }
  int fd = can_sock_open(o->iface, 0);
  if (fd < 0) {
    return RC_RUNTIME;
  }
  uint8_t d[8] = {(uint8_t)(o->clear_estop ? 1 : 0), 0, 0, 0, 0, 0, 0, 0};
  can_msg f = can_frame(node, SPARKY_CAN_CLEAR_FAULTS_FRAME_ID, d);
  int rc = can_sock_send(fd, &f) == 0 ? RC_OK : RC_RUNTIME;
  if (rc == RC_OK) {
    /* Report the state of the next heartbeat sent after the request. */
    can_msg hb;
    double t0 = can_mono_s();
    int w = can_wait_for(fd, FW_FRAME_ID((uint32_t)node, SPARKY_CAN_HEARTBEAT_FRAME_ID), NULL, NULL,
                         t0 + timeout_s, &hb);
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
  if (can_bus_opts(o, &node, &timeout_s) != 0) {
    return RC_USAGE;
  }
  int fd = can_sock_open(o->iface, 0);
  if (fd < 0) {
    return RC_RUNTIME;
  }
  uint8_t d[8] = {can_token_now(), 0, 0, 0, 0, 0, 0, 0};
  can_msg f = can_frame(node, SPARKY_CAN_VERSION_GET_FRAME_ID, d);
  if (can_sock_send(fd, &f) != 0) {
    can_sock_close(fd);
    return RC_RUNTIME;
  }
  can_msg v;
  int w = can_wait_for(fd, FW_FRAME_ID((uint32_t)node, SPARKY_CAN_VERSION_FRAME_ID), NULL, NULL,
                       can_mono_s() + timeout_s, &v);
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

/* ------------------------------------------------------------------------ */

int cli_can_main(int argc, char **argv) {
  if (argc < 2 || strcmp(argv[1], "--help") == 0 || strcmp(argv[1], "-h") == 0 || strcmp(argv[1], "help") == 0) {
    can_usage(argc < 2 ? stderr : stdout);
    return argc < 2 ? RC_USAGE : RC_OK;
  }
  const char *sub = argv[1];
  if (strcmp(sub, "param") == 0) {
    return can_cmd_param(argc - 1, argv + 1);
  }
  can_opts o;
  int r;
  if (can_parse_or_help(argc, argv, 2, sub, &o, &r)) {
    return r;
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
  return can_usage_error("unknown subcommand '%s'%s", sub, "");
}
