/* fw_client.c - the vcan harness's test client for the firmware's Linux port
 * (sparky-fw).  It speaks the protocol through the packing code generated
 * from data/sparky.dbc (firmware/proto/sparky_can.[ch]) and checks what the
 * firmware answers; it shares no other code with the firmware.
 *
 *   fw-client SCENARIO --iface IF [--node N] [options]
 *
 * Scenarios (each prints "fw-client SCENARIO: ..." lines and exits 0 only
 * when every check held; 1 on a failed check, 2 on a usage error; stream
 * exits 3 when its only failures are the machine's: the client could not
 * keep its rate, or answers came late while the client itself had been
 * stopped for half the bound, or the client was stopped for longer than the
 * watchdog; watchdog exits 3 in that last case too):
 *   version     VersionGet -> Version; protocol version equals --expect-protocol.
 *   heartbeat   Heartbeats for --duration-ms: HbSeq advances by exactly 1, the
 *               rate is the firmware's heartbeat_hz, each heartbeat comes with
 *               BusHealth, Rejects and Timing, and CmdSeqEcho follows an
 *               accepted (idle) Command.
 *   param       ParamGet/ParamSet over the table: every id readable, a write
 *               read back, NaN / out of range / read-only / unknown id / an
 *               invalid model rejected with their status codes and counted,
 *               nothing changed by a rejected write.
 *   roundtrip   --count torque Commands, each answered by TelemetryTorque
 *               echoing its Seq, with the requested and applied torque.
 *   stream      A Command stream at --rate-hz, rate_hz * duration_ms / 1000
 *               Commands: every one answered (reply_on_command) within
 *               --bound-ms, no TlmSeq or HbSeq gap, no frame rejected, no
 *               fault, at most STREAM_SKIP_MAX_PCT % of the slots skipped;
 *               latency median / p99 / max.
 *   watchdog    Commands stop: the torque drops in the first tick at or after
 *               last accepted Command + watchdog_s, never before (no
 *               TelemetryTorque lost in between; Fault.Detail >= the timeout);
 *               Fault watchdog reported; torque Commands in FAULT rejected
 *               (state).  Reads after the stop until the firmware's clock
 *               shows the frames the checks need have come (an emulated
 *               client may read slower than the node reports); exits 3 when
 *               the client could not send for 90 % of the watchdog.
 *   badframes   Every rejected-frame class, in IDLE and in ACTIVE with a
 *               torque applied: its Rejects counter moves by exactly the frames
 *               sent, no other counter moves, and the applied torque and the
 *               state never change.  --hold-pid PID (the node's process):
 *               the burst that must overrun is queued while PID is stopped,
 *               so that it lands before the node's next tick.
 *   recover     After the interface came back: ClearFaults until the firmware
 *               answers (within --timeout-ms), then a torque round trip.
 *   sensors     A plant's sensor frames (SensorImu, SensorWheel) at --rate-hz
 *               for --duration-ms with sensors_required = 1 and torque
 *               Commands at 50 Hz: DriveTorque every tick with the torque,
 *               state ACTIVE, both parts fresh, the samples' Seq echoed, no
 *               fault; then the frames stop: Fault sensor (both parts stale,
 *               more than 3 ticks old) and DriveTorque at 0 N*m in FAULT; an
 *               out-of-range SensorImu counted (range); the node left IDLE
 *               with sensors_required = 0.  Exits 3 when a fault in the
 *               first phase came with the client itself stopped for longer
 *               than the node's stale bound (3 tick periods).
 *   idle        Send an idle Command and ClearFaults: leave the node in IDLE.
 *
 * Pose of the torque Commands (defaults): --theta 1.4 --phi 0 --contact 0
 * (push) --dir 1 (forward) --torque 10 (N*m).  That torque is beyond the
 * pose's feasible range (contact_dir and tip_front with the default
 * parameters), so the node applies the range's end: the scenarios check
 * the clamped torque the node reports, not the one asked for. */
#define _GNU_SOURCE
#include <errno.h>
#include <getopt.h>
#include <linux/can.h>
#include <math.h>
#include <signal.h>
#include <stdarg.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/socket.h>
#include <time.h>
#include <unistd.h>

#include "fw_params.h"
#include "sparky_can.h"
#include "vcan_common.h"

/* id = node << 5 | command id (data/sparky.dbc's comment; the DBC lists node 1). */
#define CMD_MASK 0x1Fu
static canid_t node_id_of(unsigned node, uint32_t frame_id_node1) {
  return (canid_t)((node << 5) | (frame_id_node1 & CMD_MASK));
}

enum { ST_BOOT = 0, ST_IDLE = 1, ST_ACTIVE = 2, ST_FAULT = 3, ST_ESTOP = 4 };
static const char *state_name(unsigned s) {
  static const char *n[] = {"boot", "idle", "active", "fault", "estop"};
  return s < 5 ? n[s] : "?";
}

#define REJ_CLASSES 8
static const char *const rej_names[REJ_CLASSES] = {"dlc",   "unknown_id", "format", "not_finite",
                                                   "range", "state",      "seq",    "overrun"};

/* Rejects carries the low 8 bits of each count (data/sparky.dbc: modulo 256,
 * for deltas between two frames fewer than 256 rejections apart; every
 * scenario here sends fewer between its two reads). */
static int rej_delta(uint8_t now, uint8_t was) { return (int)(uint8_t)(now - was); }

struct opts {
  const char *iface;
  unsigned node;
  long count, duration_ms, rate_hz, bound_ms, timeout_ms;
  double theta, phi, torque;
  unsigned contact, dir;
  const char *expect_protocol;
  long hold_pid; /* 0, or the node's process: stopped while a burst is sent */
};

/* What the client has seen of the firmware; updated by every frame read. */
struct fc {
  int fd;
  unsigned node;
  const struct opts *o;
  uint8_t token;
  uint8_t seq; /* Seq of the last Command sent */
  /* Heartbeat */
  struct sparky_can_heartbeat_t hb;
  unsigned long hb_count, hb_gaps;
  /* Rejects */
  struct sparky_can_rejects_t rej;
  unsigned long rej_count;
  /* Timing (per heartbeat): uptime of the tick that sent it */
  uint32_t uptime_ms;
  unsigned long timing_count, bus_health_count;
  /* TelemetryTorque */
  struct sparky_can_telemetry_torque_t tt;
  unsigned long tt_count, tt_gaps;
  /* TelemetryStatus; those with the UptimeMs of the last Timing (modulo
     * 2^24): sent in the tick of a heartbeat group */
  unsigned long ts_count, ts_with_hb;
  uint64_t tt_t_ns;
  /* Version, ParamReply, Fault */
  struct sparky_can_version_t ver;
  unsigned long ver_count;
  struct sparky_can_param_reply_t pr;
  unsigned long pr_count;
  struct sparky_can_fault_t fault;
  unsigned long fault_count;
  /* DriveTorque (sensors_required = 1) */
  struct sparky_can_drive_torque_t dt;
  unsigned long dt_count;
  unsigned long frames, others;
  /* Called for every TelemetryTorque / Heartbeat, in arrival order (after the
     * fields above are updated). */
  void (*on_tt)(struct fc *, uint64_t t_ns, void *arg);
  void (*on_hb)(struct fc *, void *arg);
  void *arg;
};

static int failures;
static const char *g_scenario = "?";
static void check(int ok, const char *fmt, ...) __attribute__((format(printf, 2, 3)));
static void check(int ok, const char *fmt, ...) {
  if (ok)
    return;
  va_list ap;
  va_start(ap, fmt);
  printf("fw-client %s: FAIL ", g_scenario);
  vprintf(fmt, ap);
  printf("\n");
  va_end(ap);
  fflush(stdout);
  failures++;
}

/* Read one frame (up to timeout_ms) and account for it.  Returns 1 when a
 * frame was read, 0 on timeout, -1 on error, -2 when the interface is down. */
static int fc_poll(struct fc *c, int timeout_ms) {
  struct can_frame f;
  uint64_t t = 0;
  int r = vt_recv(c->fd, &f, timeout_ms, &t);
  if (r <= 0)
    return r;
  c->frames++;
  if ((f.can_id & (CAN_EFF_FLAG | CAN_RTR_FLAG | CAN_ERR_FLAG)) != 0 || f.len != 8 ||
      ((f.can_id >> 5) & 0x3Fu) != c->node) {
    c->others++;
    return 1;
  }
  switch (f.can_id & CMD_MASK) {
  case SPARKY_CAN_HEARTBEAT_FRAME_ID &CMD_MASK: {
    uint8_t prev = c->hb.hb_seq;
    sparky_can_heartbeat_unpack(&c->hb, f.data, 8);
    if (c->hb_count > 0 && (uint8_t)(prev + 1u) != c->hb.hb_seq)
      c->hb_gaps++;
    c->hb_count++;
    if (c->on_hb != NULL)
      c->on_hb(c, c->arg);
    break;
  }
  case SPARKY_CAN_REJECTS_FRAME_ID &CMD_MASK:
    sparky_can_rejects_unpack(&c->rej, f.data, 8);
    c->rej_count++;
    break;
  case SPARKY_CAN_TIMING_FRAME_ID &CMD_MASK: {
    struct sparky_can_timing_t tm;
    sparky_can_timing_unpack(&tm, f.data, 8);
    c->uptime_ms = tm.uptime_ms;
    c->timing_count++;
    break;
  }
  case SPARKY_CAN_BUS_HEALTH_FRAME_ID &CMD_MASK: c->bus_health_count++; break;
  case SPARKY_CAN_TELEMETRY_STATUS_FRAME_ID &CMD_MASK: {
    struct sparky_can_telemetry_status_t ts;
    sparky_can_telemetry_status_unpack(&ts, f.data, 8);
    if (c->timing_count > 0 && ts.uptime_ms == (c->uptime_ms & 0xFFFFFFu))
      c->ts_with_hb++;
    c->ts_count++;
    break;
  }
  case SPARKY_CAN_TELEMETRY_TORQUE_FRAME_ID &CMD_MASK: {
    uint8_t prev = c->tt.tlm_seq;
    sparky_can_telemetry_torque_unpack(&c->tt, f.data, 8);
    if (c->tt_count > 0 && (uint8_t)(prev + 1u) != c->tt.tlm_seq)
      c->tt_gaps++;
    c->tt_count++;
    c->tt_t_ns = t;
    if (c->on_tt != NULL)
      c->on_tt(c, t, c->arg);
    break;
  }
  case SPARKY_CAN_VERSION_FRAME_ID &CMD_MASK:
    sparky_can_version_unpack(&c->ver, f.data, 8);
    c->ver_count++;
    break;
  case SPARKY_CAN_PARAM_REPLY_FRAME_ID &CMD_MASK:
    sparky_can_param_reply_unpack(&c->pr, f.data, 8);
    c->pr_count++;
    break;
  case SPARKY_CAN_FAULT_FRAME_ID &CMD_MASK:
    sparky_can_fault_unpack(&c->fault, f.data, 8);
    c->fault_count++;
    break;
  case SPARKY_CAN_DRIVE_TORQUE_FRAME_ID &CMD_MASK:
    sparky_can_drive_torque_unpack(&c->dt, f.data, 8);
    c->dt_count++;
    break;
  default: break;
  }
  return 1;
}

/* Read frames until ms have passed. */
static int fc_drain(struct fc *c, long ms) {
  uint64_t end = vt_now_ns() + (uint64_t)ms * 1000000u;
  for (uint64_t now; (now = vt_now_ns()) < end;) {
    int r = fc_poll(c, (int)((end - now) / 1000000u) + 1);
    if (r == -1)
      return -1;
  }
  return 0;
}

static double tt_applied(const struct fc *c) {
  return (double)sparky_can_telemetry_torque_torque_applied_decode(c->tt.torque_applied);
}
static double tt_requested(const struct fc *c) {
  return (double)sparky_can_telemetry_torque_torque_requested_decode(c->tt.torque_requested);
}

/* Wait for the next n frames of a counter (e.g. &c->hb_count) or timeout. */
static int fc_wait_count(struct fc *c, const unsigned long *counter, unsigned long n,
                         long timeout_ms) {
  unsigned long target = *counter + n;
  uint64_t end = vt_now_ns() + (uint64_t)timeout_ms * 1000000u;
  while (*counter < target) {
    uint64_t now = vt_now_ns();
    if (now >= end)
      return 0;
    if (fc_poll(c, (int)((end - now) / 1000000u) + 1) == -1)
      return 0;
  }
  return 1;
}

static int fc_send_raw(struct fc *c, canid_t id, const uint8_t *data, uint8_t len) {
  struct can_frame f;
  memset(&f, 0, sizeof f);
  f.can_id = id;
  f.len = len;
  if (data != NULL)
    memcpy(f.data, data, len);
  return vt_send(c->fd, &f);
}

static int fc_send(struct fc *c, uint32_t frame_id_node1, const uint8_t data[8]) {
  return fc_send_raw(c, node_id_of(c->node, frame_id_node1), data, 8);
}

/* Pack a Command (mode 0 idle, 1 torque) with the pose of the options. */
static void pack_command(const struct fc *c, unsigned mode, double torque, uint8_t seq,
                         uint8_t d[8]) {
  struct sparky_can_command_t m;
  sparky_can_command_init(&m);
  m.mode = (uint8_t)mode;
  m.contact_mode = (uint8_t)c->o->contact;
  m.direction = (uint8_t)c->o->dir;
  m.seq = seq;
  m.torque_setpoint = sparky_can_command_torque_setpoint_encode((float)torque);
  m.theta = sparky_can_command_theta_encode((float)c->o->theta);
  m.phi = sparky_can_command_phi_encode((float)c->o->phi);
  sparky_can_command_pack(d, &m, 8);
}

static int fc_command(struct fc *c, unsigned mode, double torque) {
  uint8_t d[8];
  c->seq = (uint8_t)(c->seq + 1u);
  pack_command(c, mode, torque, c->seq, d);
  return fc_send(c, SPARKY_CAN_COMMAND_FRAME_ID, d);
}

static int fc_clear_faults(struct fc *c, unsigned clear_estop) {
  struct sparky_can_clear_faults_t m;
  uint8_t d[8];
  sparky_can_clear_faults_init(&m);
  m.clear_estop = (uint8_t)clear_estop;
  sparky_can_clear_faults_pack(d, &m, 8);
  return fc_send(c, SPARKY_CAN_CLEAR_FAULTS_FRAME_ID, d);
}

/* ParamGet (set == 0) or ParamSet; waits for the ParamReply with our token.
 * Returns 1 with *r filled, 0 when no reply came. */
static int fc_param(struct fc *c, int set, unsigned id, float value,
                    struct sparky_can_param_reply_t *r) {
  uint8_t d[8];
  memset(r, 0, sizeof *r);
  r->status = 255; /* no reply */
  c->token = (uint8_t)(c->token + 1u);
  if (set) {
    struct sparky_can_param_set_t m;
    sparky_can_param_set_init(&m);
    m.param_id = (uint8_t)id;
    m.token = c->token;
    m.value = value;
    sparky_can_param_set_pack(d, &m, 8);
    if (fc_send(c, SPARKY_CAN_PARAM_SET_FRAME_ID, d) != 0)
      return 0;
  } else {
    struct sparky_can_param_get_t m;
    sparky_can_param_get_init(&m);
    m.param_id = (uint8_t)id;
    m.token = c->token;
    sparky_can_param_get_pack(d, &m, 8);
    if (fc_send(c, SPARKY_CAN_PARAM_GET_FRAME_ID, d) != 0)
      return 0;
  }
  uint64_t end = vt_now_ns() + 1000000000u;
  unsigned long seen = c->pr_count;
  while (vt_now_ns() < end) {
    if (fc_poll(c, 50) == -1)
      return 0;
    if (c->pr_count != seen) {
      seen = c->pr_count;
      if (c->pr.token == c->token && c->pr.param_id == (uint8_t)id) {
        *r = c->pr;
        return 1;
      }
    }
  }
  return 0;
}

static int fc_get(struct fc *c, unsigned id, float *v) {
  struct sparky_can_param_reply_t r;
  if (!fc_param(c, 0, id, 0.0f, &r) || r.status != 0)
    return 0;
  *v = r.value;
  return 1;
}

/* ParamSet that must succeed (the node must be idle). */
static int fc_set_ok(struct fc *c, unsigned id, float v) {
  struct sparky_can_param_reply_t r;
  int ok = fc_param(c, 1, id, v, &r) && r.status == 0;
  check(ok, "ParamSet id %u = %g: %s (status %u)", id, (double)v, ok ? "ok" : "no ok reply",
        ok ? 0u : (unsigned)r.status);
  return ok;
}

/* Wait until the node has handled every frame sent so far: frames are
 * handled in order, so the answer to a ParamGet sent now comes after them.
 * Then wait for `groups` heartbeat groups sent after that point. */
static int fc_sync(struct fc *c, unsigned long groups) {
  struct sparky_can_param_reply_t r;
  for (int attempt = 0; attempt < 5; attempt++) {
    if (fc_param(c, 0, FW_PARAM_NODE_ID, 0.0f, &r))
      return groups == 0 || fc_wait_count(c, &c->rej_count, groups, 3000);
  }
  check(0, "the node does not answer ParamGet (sync)");
  return 0;
}

/* Open, then learn the node's state from one heartbeat, and continue the
 * Command sequence from the last one it accepted. */
static int fc_open(struct fc *c, const struct opts *o, int need_heartbeat) {
  memset(c, 0, sizeof *c);
  c->o = o;
  c->node = o->node;
  /* The node's answers that the scenarios read, and nothing else: the
     * kernel filters the rest (other nodes' traffic, e.g. a flood, and the
     * telemetry frames no scenario checks: TelemetryStatus is read for its
     * UptimeMs), so this process keeps up. */
  static const uint32_t wanted[] = {SPARKY_CAN_FAULT_FRAME_ID,
                                    SPARKY_CAN_HEARTBEAT_FRAME_ID,
                                    SPARKY_CAN_PARAM_REPLY_FRAME_ID,
                                    SPARKY_CAN_VERSION_FRAME_ID,
                                    SPARKY_CAN_TELEMETRY_TORQUE_FRAME_ID,
                                    SPARKY_CAN_BUS_HEALTH_FRAME_ID,
                                    SPARKY_CAN_REJECTS_FRAME_ID,
                                    SPARKY_CAN_TIMING_FRAME_ID,
                                    SPARKY_CAN_TELEMETRY_STATUS_FRAME_ID,
                                    SPARKY_CAN_DRIVE_TORQUE_FRAME_ID};
  struct can_filter flt[sizeof wanted / sizeof wanted[0]];
  for (size_t i = 0; i < sizeof wanted / sizeof wanted[0]; i++) {
    flt[i].can_id = node_id_of(o->node, wanted[i]);
    flt[i].can_mask = CAN_SFF_MASK | CAN_EFF_FLAG | CAN_RTR_FLAG;
  }
  c->fd = vt_open_filters(o->iface, flt, sizeof flt / sizeof flt[0]);
  if (c->fd < 0)
    return 0;
  /* Room for bursts of replies while this process is not scheduled. */
  int bufsize = 4 * 1024 * 1024;
  if (setsockopt(c->fd, SOL_SOCKET, SO_RCVBUFFORCE, &bufsize, sizeof bufsize) != 0)
    (void)setsockopt(c->fd, SOL_SOCKET, SO_RCVBUF, &bufsize, sizeof bufsize);
  c->token = (uint8_t)(getpid() & 0xFF);
  if (!need_heartbeat)
    return 1;
  if (!fc_wait_count(c, &c->hb_count, 1, 2000)) {
    check(0, "no Heartbeat from node %u within 2 s", c->node);
    return 0;
  }
  c->seq = c->hb.cmd_seq_echo;
  return 1;
}

/* Bring the node to IDLE (idle Command, ClearFaults) and wait for a
 * heartbeat that shows it. */
static int fc_to_idle(struct fc *c) {
  for (int attempt = 0; attempt < 5; attempt++) {
    if (c->hb.state == ST_ESTOP || c->hb.state == ST_FAULT)
      (void)fc_clear_faults(c, 1);
    (void)fc_command(c, 0, 0.0);
    /* A heartbeat sent after our frames were handled. */
    if (!fc_sync(c, 2))
      continue;
    if (c->hb.state == ST_IDLE)
      return 1;
  }
  check(0, "the node does not come to IDLE (state %s)", state_name(c->hb.state));
  return 0;
}

/* --- version ------------------------------------------------------------- */
static int sc_version(struct fc *c) {
  struct sparky_can_version_get_t m;
  uint8_t d[8];
  sparky_can_version_get_init(&m);
  m.token = 0x5A;
  sparky_can_version_get_pack(d, &m, 8);
  unsigned long seen = c->ver_count;
  uint64_t t0 = vt_now_ns();
  if (fc_send(c, SPARKY_CAN_VERSION_GET_FRAME_ID, d) != 0)
    return 1;
  if (!fc_wait_count(c, &c->ver_count, 1, 1000) || c->ver_count == seen) {
    check(0, "no Version answer to VersionGet within 1 s");
    return 1;
  }
  double ms = (double)(vt_now_ns() - t0) / 1e6;
  char proto[32];
  snprintf(proto, sizeof proto, "%u.%u", c->ver.protocol_major, c->ver.protocol_minor);
  printf("fw-client version: protocol=%s firmware=%u.%u.%u build_id=0x%06x answer_ms=%.2f\n", proto,
         c->ver.firmware_major, c->ver.firmware_minor, c->ver.firmware_patch,
         (unsigned)c->ver.build_id, ms);
  if (c->o->expect_protocol != NULL)
    check(strcmp(proto, c->o->expect_protocol) == 0, "protocol %s, the DBC says %s", proto,
          c->o->expect_protocol);
  return 0;
}

/* --- heartbeat ------------------------------------------------------------ */
static int sc_heartbeat(struct fc *c) {
  if (!fc_to_idle(c))
    return 1;
  float hz = 0.0f;
  check(fc_get(c, FW_PARAM_HEARTBEAT_HZ, &hz) && hz > 0.0f, "cannot read heartbeat_hz");
  /* An accepted idle Command: CmdSeqEcho must follow it. */
  (void)fc_command(c, 0, 0.0);
  uint8_t sent = c->seq;
  if (!fc_wait_count(c, &c->hb_count, 2, 2000))
    check(0, "no heartbeat after the idle Command");
  check(c->hb.cmd_seq_echo == sent, "CmdSeqEcho %u after Command Seq %u", c->hb.cmd_seq_echo, sent);
  float tl_hz = 0.0f;
  check(fc_get(c, FW_PARAM_TELEMETRY_HZ, &tl_hz), "cannot read telemetry_hz");
  float tick_hz = 0.0f;
  check(fc_get(c, FW_PARAM_TICK_HZ, &tick_hz) && tick_hz > 0.0f, "cannot read tick_hz");
  unsigned long hb0 = c->hb_count, gaps0 = c->hb_gaps, rj0 = c->rej_count, tm0 = c->timing_count,
                bh0 = c->bus_health_count, tt0 = c->tt_count, ts0 = c->ts_count,
                tw0 = c->ts_with_hb;
  uint8_t first = c->hb.hb_seq;
  uint32_t up0 = c->uptime_ms;
  uint64_t t0 = vt_now_ns();
  if (fc_drain(c, c->o->duration_ms) != 0)
    return 1;
  double secs = (double)(vt_now_ns() - t0) / 1e9;
  unsigned long n = c->hb_count - hb0;
  double rate = (double)n / secs;
  double fw_secs = (double)(c->uptime_ms - up0) / 1e3;
  printf(
      "fw-client heartbeat: heartbeats=%lu first_seq=%u last_seq=%u gaps=%lu rate_hz=%.1f "
      "(heartbeat_hz %.1f; firmware uptime advanced %.3f s in %.3f s) state=%s cmd_seq_echo=%u\n",
      n, first, c->hb.hb_seq, c->hb_gaps - gaps0, rate, (double)hz, fw_secs, secs,
      state_name(c->hb.state), c->hb.cmd_seq_echo);
  check(n >= 3, "only %lu heartbeats in %.1f s", n, secs);
  check(c->hb_gaps == gaps0, "%lu HbSeq gaps", c->hb_gaps - gaps0);
  /* Heartbeats come every round(tick_hz / heartbeat_hz) ticks and
     * telemetry every round(tick_hz / telemetry_hz) ticks.  A port that
     * drops ticks when its host is slow (an emulator on a busy machine)
     * sends both less often than the wall clock says, but in the same
     * ratio: that ratio is checked, and the rate only for gross errors. */
  double tl_per_hb = (double)(c->tt_count - tt0) / (double)(n > 0 ? n : 1);
  double want_ratio = (double)tl_hz / (double)hz;
  printf("fw-client heartbeat: %.2f TelemetryTorque per heartbeat (telemetry_hz / heartbeat_hz = "
         "%.2f)\n",
         tl_per_hb, want_ratio);
  /* The node sends the two groups in different ticks (docs/protocol.md,
     * periodic frames) unless telemetry runs above half the tick rate: a
     * TelemetryStatus with the UptimeMs of the heartbeat group's Timing came
     * from the same tick, or from the next one run at once after a late
     * tick (sparky-fw catches up after a stall, and a stall of 5 ms makes
     * both groups due together).  So the check is that this is rare, where
     * schedules started together meet at every heartbeat. */
  unsigned long ts_n = c->ts_count - ts0, ts_hb = c->ts_with_hb - tw0;
  printf("fw-client heartbeat: %lu of %lu TelemetryStatus with the UptimeMs of a heartbeat group's "
         "Timing "
         "(%lu heartbeats, tick_hz %.0f)\n",
         ts_hb, ts_n, n, (double)tick_hz);
  if (tl_hz > 0.0f && 2.0f * tl_hz <= tick_hz) {
    check(ts_n > 0, "no TelemetryStatus in %.1f s", secs);
    check(2 * ts_hb < n,
          "%lu of %lu TelemetryStatus in the tick of a heartbeat group (%lu heartbeats)", ts_hb,
          ts_n, n);
  }
  check(fabs(tl_per_hb - want_ratio) <=
            0.1 * want_ratio + 1.0 / (double)(n > 0 ? n : 1) * want_ratio,
        "%.2f TelemetryTorque per heartbeat, want %.2f", tl_per_hb, want_ratio);
  check(rate >= 0.2 * (double)hz && rate <= 1.25 * (double)hz + 1.0,
        "heartbeat rate %.1f Hz, configured %.1f Hz", rate, (double)hz);
  long d_rj = (long)(c->rej_count - rj0) - (long)n, d_tm = (long)(c->timing_count - tm0) - (long)n,
       d_bh = (long)(c->bus_health_count - bh0) - (long)n;
  check(labs(d_rj) <= 1 && labs(d_tm) <= 1 && labs(d_bh) <= 1,
        "Rejects/Timing/BusHealth not one per heartbeat (%+ld %+ld %+ld)", d_rj, d_tm, d_bh);
  check(c->hb.cmd_seq_echo == sent, "CmdSeqEcho changed to %u without a Command",
        c->hb.cmd_seq_echo);
  check(c->hb.state == ST_IDLE, "state %s, want idle", state_name(c->hb.state));
  return 0;
}

/* --- param ------------------------------------------------------------------ */
static int sc_param(struct fc *c) {
  if (!fc_to_idle(c))
    return 1;
  struct sparky_can_param_reply_t r;
  /* Every id of the table reads back ok; a neighbour that is not an id is unknown. */
  unsigned readable = 0;
  for (unsigned i = 0; i < FW_PARAM_COUNT; i++) {
    unsigned id = fw_param_table[i].id;
    int ok = fc_param(c, 0, id, 0.0f, &r) && r.status == 0 && isfinite(r.value);
    check(ok, "ParamGet %s (id %u) failed", fw_param_table[i].name, id);
    readable += (unsigned)ok;
  }
  struct sparky_can_rejects_t rj0 = c->rej;
  unsigned long rjn0 = c->rej_count;
  /* A write, read back, then restored. */
  float wd0 = 0.0f, wd1 = 0.0f;
  check(fc_get(c, FW_PARAM_WATCHDOG_S, &wd0), "ParamGet watchdog_s");
  float want = wd0 == 0.25f ? 0.3f : 0.25f;
  check(fc_param(c, 1, FW_PARAM_WATCHDOG_S, want, &r) && r.status == 0 && r.value == want,
        "ParamSet watchdog_s = %g: status %u value %g", (double)want, r.status, (double)r.value);
  check(fc_get(c, FW_PARAM_WATCHDOG_S, &wd1) && wd1 == want, "watchdog_s reads %g after writing %g",
        (double)wd1, (double)want);
  /* Rejected writes: each with its status; the value stays. */
  struct {
    const char *what;
    unsigned id;
    float v;
    unsigned status;
    int rej; /* Rejects class that must count it */
  } bad[] = {
      {"NaN", FW_PARAM_WATCHDOG_S, NAN, 2, 3},
      {"+inf", FW_PARAM_WATCHDOG_S, INFINITY, 2, 3},
      {"out of range (1e5 s)", FW_PARAM_WATCHDOG_S, 1.0e5f, 3, 4},
      {"read-only tick_hz", FW_PARAM_TICK_HZ, 500.0f, 6, 4},
      {"unknown id 200", 200, 1.0f, 1, 4},
      {"invalid model (m2 = -1)", FW_PARAM_M2, -1.0f, 4, 4},
  };
  unsigned expect_rej[REJ_CLASSES] = {0};
  for (size_t i = 0; i < sizeof bad / sizeof bad[0]; i++) {
    int got = fc_param(c, 1, bad[i].id, bad[i].v, &r);
    check(got && r.status == bad[i].status, "ParamSet %s: status %u, want %u", bad[i].what,
          got ? (unsigned)r.status : 99u, bad[i].status);
    expect_rej[bad[i].rej]++;
  }
  check(fc_get(c, FW_PARAM_WATCHDOG_S, &wd1) && wd1 == want,
        "watchdog_s changed to %g by a rejected write", (double)wd1);
  float m2 = 0.0f;
  check(fc_get(c, FW_PARAM_M2, &m2) && m2 > 0.0f, "m2 reads %g after a rejected write", (double)m2);
  /* ParamGet of an unknown id: status unknown, counted as range. */
  check(fc_param(c, 0, 201, 0.0f, &r) && r.status == 1, "ParamGet unknown id: status %u", r.status);
  expect_rej[4]++;
  check(fc_set_ok(c, FW_PARAM_WATCHDOG_S, wd0), "restore watchdog_s");
  /* The counters, from a Rejects frame sent after all of the above. */
  if (!fc_wait_count(c, &c->rej_count, 2, 2000) || c->rej_count == rjn0)
    check(0, "no Rejects frame");
  uint8_t now[REJ_CLASSES] = {c->rej.rej_dlc,        c->rej.rej_unknown_id, c->rej.rej_format,
                              c->rej.rej_not_finite, c->rej.rej_range,      c->rej.rej_state,
                              c->rej.rej_seq,        c->rej.rej_overrun};
  uint8_t was[REJ_CLASSES] = {rj0.rej_dlc,   rj0.rej_unknown_id, rj0.rej_format, rj0.rej_not_finite,
                              rj0.rej_range, rj0.rej_state,      rj0.rej_seq,    rj0.rej_overrun};
  for (unsigned k = 0; k < REJ_CLASSES; k++)
    check(rej_delta(now[k], was[k]) == (int)expect_rej[k], "Rejects.%s moved by %d, want %u",
          rej_names[k], rej_delta(now[k], was[k]), expect_rej[k]);
  printf(
      "fw-client param: %u of %d ids read; watchdog_s %g -> %g -> %g; 6 bad writes and 1 bad read "
      "rejected with their status (not_finite +%u, range +%u)\n",
      readable, FW_PARAM_COUNT, (double)wd0, (double)want, (double)wd0, expect_rej[3],
      expect_rej[4]);
  return 0;
}

/* --- roundtrip -------------------------------------------------------------- */
static int sc_roundtrip(struct fc *c) {
  if (!fc_to_idle(c) || !fc_set_ok(c, FW_PARAM_REPLY_ON_COMMAND, 1.0f))
    return 1;
  uint64_t *lat = calloc((size_t)c->o->count, sizeof *lat);
  if (lat == NULL)
    return 1;
  size_t n = 0;
  double applied = 0.0, requested = 0.0;
  for (long i = 0; i < c->o->count; i++) {
    uint64_t t0 = vt_now_ns();
    if (fc_command(c, 1, c->o->torque) != 0)
      break;
    uint64_t end = t0 + 500000000u;
    int got = 0;
    while (!got && vt_now_ns() < end) {
      unsigned long seen = c->tt_count;
      if (fc_poll(c, 20) == -1)
        break;
      if (c->tt_count != seen && c->tt.cmd_seq_echo == c->seq) {
        got = 1;
        lat[n++] = c->tt_t_ns - t0;
        applied = tt_applied(c);
        requested = tt_requested(c);
      }
    }
    check(got, "Command Seq %u: no TelemetryTorque echoing it within 500 ms", c->seq);
    check(!got || fabs(requested - c->o->torque) < 0.006, "requested torque %.2f, sent %.2f",
          requested, c->o->torque);
    (void)fc_drain(c, 5);
  }
  /* Keep the watchdog fed while two heartbeats come. */
  unsigned long hb_target = c->hb_count + 2;
  uint64_t hb_end = vt_now_ns() + 2000000000u;
  while (c->hb_count < hb_target && vt_now_ns() < hb_end) {
    (void)fc_command(c, 1, c->o->torque);
    (void)fc_drain(c, 20);
  }
  check(c->hb.state == ST_ACTIVE, "state %s while torque Commands come, want active",
        state_name(c->hb.state));
  check((uint8_t)(c->seq - c->hb.cmd_seq_echo) <= 2, "Heartbeat CmdSeqEcho %u, last Command %u",
        c->hb.cmd_seq_echo, c->seq);
  struct vt_stats st;
  vt_stats(lat, n, &st);
  printf("fw-client roundtrip: %zu of %ld answered; torque requested %.2f applied %.2f N*m "
         "limiter_bits=0x%x "
         "state=%s; latency median_us=%.1f p99_us=%.1f max_us=%.1f\n",
         n, c->o->count, requested, applied, (unsigned)c->hb.limiter_bits, state_name(c->hb.state),
         st.median_us, st.p99_us, st.max_us);
  free(lat);
  (void)fc_to_idle(c);
  (void)fc_set_ok(c, FW_PARAM_REPLY_ON_COMMAND, 0.0f);
  return 0;
}

/* --- stream -------------------------------------------------------------------- */
struct stream {
  uint64_t *sent_ns;  /* by counter */
  uint64_t *lat_ns;   /* by counter, 0 = not answered */
  long sent;          /* counters 0..sent-1 sent */
  long answered_upto; /* counters < this are answered */
  long exact;         /* answers that echoed exactly their own Seq */
  uint8_t seq0;       /* Seq of counter 0 */
  int tl_wrong;       /* telemetry with a torque other than the stream's */
  double torque_seen;
  int not_active; /* heartbeats after the first answer not saying ACTIVE */
};

/* Judged per heartbeat as it arrives, not after a batch of frames: a
 * heartbeat the node sent before it took the first Command may be read in
 * the same batch as the first answer (a client held up for a while reads
 * many frames at once) and is not "after the first answer". */
static void stream_on_hb(struct fc *c, void *arg) {
  struct stream *s = arg;
  if (s->answered_upto > 0 && c->hb.state != ST_ACTIVE)
    s->not_active++;
}

static void stream_on_tt(struct fc *c, uint64_t t, void *arg) {
  struct stream *s = arg;
  if (s->sent == 0)
    return;
  /* The newest counter whose Seq is the echo. */
  long last = s->sent - 1;
  uint8_t last_seq = (uint8_t)(s->seq0 + (uint8_t)last);
  long k = last - (long)(uint8_t)(last_seq - c->tt.cmd_seq_echo);
  if (k < s->answered_upto || k < 0)
    return; /* periodic telemetry repeating an old echo */
  for (long j = s->answered_upto; j <= k; j++)
    s->lat_ns[j] = t - s->sent_ns[j];
  s->exact++;
  s->answered_upto = k + 1;
  s->torque_seen = tt_requested(c);
}

/* A stream counts as running at its rate when at most this share of its
 * slots was skipped (the client not scheduled in time: an emulator on a
 * busy machine); skipped slots are never sent in a burst. */
#define STREAM_SKIP_MAX_PCT 5
#define STREAM_CATCH_UP 8u

static int sc_stream(struct fc *c) {
  const struct opts *o = c->o;
  long n = o->rate_hz * o->duration_ms / 1000;
  if (n <= 0)
    return 2;
  float wd_s = 0.0f;
  if (!fc_to_idle(c) || !fc_get(c, FW_PARAM_WATCHDOG_S, &wd_s) ||
      !fc_set_ok(c, FW_PARAM_REPLY_ON_COMMAND, 1.0f))
    return 1;
  uint64_t max_gap = 0, prev_send = 0;
  struct stream s;
  memset(&s, 0, sizeof s);
  s.sent_ns = calloc((size_t)n, sizeof *s.sent_ns);
  s.lat_ns = calloc((size_t)n, sizeof *s.lat_ns);
  if (s.sent_ns == NULL || s.lat_ns == NULL)
    return 1;
  (void)fc_wait_count(c, &c->rej_count, 1, 1000);
  struct sparky_can_rejects_t rj0 = c->rej;
  unsigned long fault0 = c->fault_count, gaps0 = c->tt_gaps, hbg0 = c->hb_gaps;
  c->on_tt = stream_on_tt;
  c->on_hb = stream_on_hb;
  c->arg = &s;
  s.seq0 = (uint8_t)(c->seq + 1u);
  uint64_t period = 1000000000u / (uint64_t)o->rate_hz;
  uint64_t next = vt_now_ns(), t_start = next;
  long skipped = 0;
  for (long i = 0; i < n; i++) {
    /* Read what came in until the next send time. */
    for (uint64_t now; (now = vt_now_ns()) < next;) {
      int wait_ms = (int)((next - now) / 1000000u);
      if (wait_ms == 0) {
        vt_sleep_until(next);
        break;
      }
      if (fc_poll(c, wait_ms) == -1)
        break;
    }
    while (fc_poll(c, 0) == 1) {
    }
    s.sent_ns[i] = vt_now_ns();
    if (i > 0 && s.sent_ns[i] - prev_send > max_gap)
      max_gap = s.sent_ns[i] - prev_send;
    prev_send = s.sent_ns[i];
    if (fc_command(c, 1, o->torque) != 0)
      break;
    s.sent = i + 1;
    /* Behind by up to STREAM_CATCH_UP periods (this process was not
         * scheduled in time): the missed Commands go out back to back, a
         * burst well inside the FW_RX_HANDLE_MAX (16) frames a tick handles.
         * Further behind: skip the missed slots, as a periodic controller
         * host would, rather than send a burst the node must drop. */
    if (s.sent_ns[i] > next + STREAM_CATCH_UP * period) {
      skipped += (long)((s.sent_ns[i] - next) / period);
      next = s.sent_ns[i];
    }
    next += period;
  }
  double secs = (double)(vt_now_ns() - t_start) / 1e9;
  /* The tail: answers still on their way. */
  uint64_t end = vt_now_ns() + (uint64_t)(o->bound_ms > 200 ? o->bound_ms : 200) * 1000000u;
  while (s.answered_upto < s.sent && vt_now_ns() < end)
    (void)fc_poll(c, 10);
  c->on_tt = NULL;
  c->on_hb = NULL;
  /* End the session before the watchdog does, then read the counters. */
  (void)fc_command(c, 0, 0.0);
  (void)fc_sync(c, 2);
  long lost = s.sent - s.answered_upto, late = 0;
  uint64_t bound = (uint64_t)o->bound_ms * 1000000u;
  for (long j = 0; j < s.answered_upto; j++)
    if (s.lat_ns[j] > bound)
      late++;
  struct vt_stats st;
  vt_stats(s.lat_ns, (size_t)s.answered_upto, &st);
  uint8_t now[REJ_CLASSES] = {c->rej.rej_dlc,        c->rej.rej_unknown_id, c->rej.rej_format,
                              c->rej.rej_not_finite, c->rej.rej_range,      c->rej.rej_state,
                              c->rej.rej_seq,        c->rej.rej_overrun};
  uint8_t was[REJ_CLASSES] = {rj0.rej_dlc,   rj0.rej_unknown_id, rj0.rej_format, rj0.rej_not_finite,
                              rj0.rej_range, rj0.rej_state,      rj0.rej_seq,    rj0.rej_overrun};
  unsigned rejected = 0;
  char classes[160] = "";
  size_t cl = 0;
  for (unsigned k = 0; k < REJ_CLASSES; k++) {
    unsigned dk = (unsigned)rej_delta(now[k], was[k]);
    rejected += dk;
    if (dk != 0 && cl < sizeof classes - 24)
      cl += (size_t)snprintf(classes + cl, sizeof classes - cl, " %s+%u", rej_names[k], dk);
  }
  printf("fw-client stream: sent=%ld in %.2f s (%.0f Hz, %ld slots skipped, longest gap %.1f ms) "
         "answered=%ld lost=%ld late=%ld (bound %ld ms) "
         "exact_echo=%ld tlm_gaps=%lu hb_gaps=%lu rejected=%u faults=%lu "
         "median_us=%.1f p99_us=%.1f max_us=%.1f\n",
         s.sent, secs, (double)s.sent / secs, skipped, (double)max_gap / 1e6, s.answered_upto, lost,
         late, o->bound_ms, s.exact, c->tt_gaps - gaps0, c->hb_gaps - hbg0, rejected,
         c->fault_count - fault0, st.median_us, st.p99_us, st.max_us);
  /* Failures that are the node's whatever the machine did. */
  int f0 = failures;
  check(s.sent == n, "sent only %ld of %ld", s.sent, n);
  check(lost == 0, "%ld Commands never answered", lost);
  check(c->tt_gaps == gaps0, "%lu TelemetryTorque frames lost (TlmSeq gaps)", c->tt_gaps - gaps0);
  check(c->hb_gaps == hbg0, "%lu Heartbeats lost (HbSeq gaps)", c->hb_gaps - hbg0);
  /* Overrun (more frames for the node in one tick than it handles) is
     * judged below with the machine's failures: it follows from a stall of the
     * client or the node (a backlog of queued Commands arriving at once). */
  int od = rej_delta(now[REJ_CLASSES - 1], was[REJ_CLASSES - 1]);
  unsigned overrun = od < 0 ? 1000u : (unsigned)od; /* as in the sum above */
  check(rejected - overrun == 0, "%u frames rejected:%s", rejected - overrun, classes);
  check(c->fault_count == fault0, "%lu Fault frames (last: code %u active %u detail %u)",
        c->fault_count - fault0, c->fault.code, c->fault.active, (unsigned)c->fault.detail);
  /* Heartbeats sent after the first answer must all say ACTIVE. */
  check(s.not_active == 0, "%d heartbeats not active during the stream", s.not_active);
  check(fabs(s.torque_seen - o->torque) < 0.006, "requested torque %.2f, sent %.2f", s.torque_seen,
        o->torque);
  int hard = failures - f0;
  /* Failures the machine can cause: the stream must really have been at
     * the rate asked for, and every answer within the bound.  A late answer
     * counts against the node unless the client itself could not run for
     * half the bound in that run (the whole VM stopped). */
  double gap_ms = (double)max_gap / 1e6;
  int rate_ok = skipped * 100 <= (n + skipped) * STREAM_SKIP_MAX_PCT;
  check(rate_ok,
        "the client could not keep %ld Hz: %ld of %ld slots skipped, more than %d%% (this machine "
        "is too slow or "
        "too busy for the test; see the firmware's late-tick count in its log)",
        o->rate_hz, skipped, n + skipped, STREAM_SKIP_MAX_PCT);
  check(late == 0, "%ld Commands answered later than %ld ms%s", late, o->bound_ms,
        gap_ms >= 0.5 * (double)o->bound_ms ? " (the client itself was stopped for as long)" : "");
  int late_by_stall = late == 0 || gap_ms >= 0.5 * (double)o->bound_ms;
  /* A stall long enough to queue more Commands than one tick handles
     * (FW_RX_HANDLE_MAX = 16 at 1 kHz), or a run the machine starved, explains
     * an overrun; otherwise it is the node's. */
  int overrun_by_stall = !rate_ok || gap_ms >= 16.0 * 1000.0 / (double)o->rate_hz;
  if (overrun != 0 && !overrun_by_stall)
    hard++;
  check(overrun == 0, "%u frames rejected as overrun%s", overrun,
        overrun_by_stall ? " (after a stall of the client or a starved run)" : "");
  late_by_stall = late_by_stall && (overrun == 0 || overrun_by_stall);
  /* Exit status 3 (a starved run, tried again by the suite) when only the
     * machine's failures occurred. */
  int starved_only = f0 == 0 && hard == 0 && failures > 0 && late_by_stall;
  /* The client itself could not send for longer than the watchdog: the
     * whole machine stopped, and whatever the node did then (a watchdog
     * fault is its right) says nothing about it.  The run does not count. */
  if (gap_ms >= 0.9 * (double)wd_s * 1000.0) {
    printf("fw-client stream: the client could not send for %.1f ms (watchdog %.0f ms): the "
           "machine stopped "
           "the stream; this run does not count\n",
           gap_ms, (double)wd_s * 1000.0);
    starved_only = 1;
    if (failures == 0)
      failures = 1;
  }
  int before_idle = failures;
  free(s.sent_ns);
  free(s.lat_ns);
  (void)fc_to_idle(c);
  (void)fc_set_ok(c, FW_PARAM_REPLY_ON_COMMAND, 0.0f);
  return starved_only && failures == before_idle ? 3 : 0;
}

/* --- watchdog ---------------------------------------------------------------- */
struct wd {
  uint8_t last_seq;
  int armed;       /* last_seq is the last Command's */
  int have_accept; /* tick that first echoed the last Seq seen */
  uint32_t accept_ms;
  int have_drop;
  uint32_t drop_ms, before_drop_ms; /* drop tick; the tick before it */
  uint64_t drop_t_ns;
  uint32_t prev_ms;
  double applied_before;
  long nonzero_after_drop;
  /* From the accept to the drop: TelemetryTorque frames lost (TlmSeq gaps:
     * they would hide which tick came before the drop), and frames that came
     * without a Timing since the previous one (their tick's time is then the
     * previous Timing's; reported, since the node's two schedules, at the
     * same rate, need not fall in the same ticks). */
  unsigned long gaps_at_accept, gaps_at_drop, untimed, timing_seen;
  /* For the diagnosis of a failed run: the firmware's time between
     * consecutive ticks (consecutive TlmSeq), and while the Commands are fed
     * (before the last one) between the ticks that first echoed successive
     * Commands, and how many ticks reported. */
  uint32_t tick_gap_max_ms;
  int have_echo;
  uint8_t echo_seq;
  uint32_t echo_ms, echo_gap_max_ms, feed_first_ms, feed_last_ms;
  unsigned long feed_ticks, tt_seen;
};

static void wd_on_tt(struct fc *c, uint64_t t, void *arg) {
  struct wd *w = arg;
  /* heartbeat_hz = telemetry_hz = tick_hz: each tick sends Timing, then
     * TelemetryTorque, so c->uptime_ms is this tick's time when a Timing
     * came since the previous TelemetryTorque. */
  int timed = c->timing_count != w->timing_seen;
  w->timing_seen = c->timing_count;
  if (w->tt_seen++ > 0 && c->tt_gaps == w->gaps_at_drop &&
      c->uptime_ms - w->prev_ms > w->tick_gap_max_ms)
    w->tick_gap_max_ms = c->uptime_ms - w->prev_ms;
  if (w->armed && !w->have_accept && c->tt.cmd_seq_echo == w->last_seq) {
    w->have_accept = 1;
    w->accept_ms = c->uptime_ms;
    w->gaps_at_accept = c->tt_gaps;
    w->untimed = 0;
  }
  if (!w->armed) {
    if (w->feed_ticks++ == 0)
      w->feed_first_ms = c->uptime_ms;
    w->feed_last_ms = c->uptime_ms;
    if (!w->have_echo || c->tt.cmd_seq_echo != w->echo_seq) {
      if (w->have_echo && c->uptime_ms - w->echo_ms > w->echo_gap_max_ms)
        w->echo_gap_max_ms = c->uptime_ms - w->echo_ms;
      w->have_echo = 1;
      w->echo_seq = c->tt.cmd_seq_echo;
      w->echo_ms = c->uptime_ms;
    }
  }
  double a = tt_applied(c);
  if (w->have_accept && !w->have_drop) {
    w->untimed += !timed;
    if (a == 0.0) {
      w->have_drop = 1;
      w->drop_ms = c->uptime_ms;
      w->before_drop_ms = w->prev_ms;
      w->drop_t_ns = t;
    } else {
      w->applied_before = a;
    }
  } else if (w->have_drop && a != 0.0) {
    w->nonzero_after_drop++;
  }
  if (!w->have_drop)
    w->gaps_at_drop = c->tt_gaps;
  w->prev_ms = c->uptime_ms;
}

/* After the last Command: read until the firmware's own clock shows that
 * every frame the checks need has been read (the drop, 200 ms of ticks after
 * it, and the Fault frame), or, when no drop comes, until 300 ms of the
 * firmware's time past its deadline.  Never shorter than watchdog + 300 ms
 * of the client's time; at most WD_READ_MAX_MS, for a client that reads
 * slower than the node reports (an emulator). */
#define WD_READ_MAX_MS 10000
static void wd_read_after(struct fc *c, struct wd *w, unsigned long faults0, uint32_t up_at_send,
                          double wd_ms) {
  uint64_t t0 = vt_now_ns(), min_ns = (uint64_t)(wd_ms + 300.0) * 1000000u;
  uint64_t max_ns = (uint64_t)WD_READ_MAX_MS * 1000000u;
  uint32_t wd32 = (uint32_t)wd_ms;
  for (uint64_t now; (now = vt_now_ns()) - t0 < max_ns;) {
    if (fc_poll(c, 10) == -1)
      return;
    if (now - t0 < min_ns)
      continue;
    uint32_t from = w->have_accept ? w->accept_ms : up_at_send;
    int done = w->have_drop ? c->fault_count > faults0 && c->uptime_ms - w->drop_ms >= 200u
                            : c->uptime_ms - from >= wd32 + 300u;
    if (done)
      return;
  }
}

static int sc_watchdog(struct fc *c) {
  if (!fc_to_idle(c))
    return 1;
  float tick_hz = 0.0f, wd_s = 0.0f, hb_hz = 0.0f, tl_hz = 0.0f, action = 0.0f, reply = 0.0f;
  int ok = fc_get(c, FW_PARAM_TICK_HZ, &tick_hz) && fc_get(c, FW_PARAM_WATCHDOG_S, &wd_s) &&
           fc_get(c, FW_PARAM_HEARTBEAT_HZ, &hb_hz) && fc_get(c, FW_PARAM_TELEMETRY_HZ, &tl_hz) &&
           fc_get(c, FW_PARAM_TIMEOUT_ACTION, &action) &&
           fc_get(c, FW_PARAM_REPLY_ON_COMMAND, &reply);
  check(ok && tick_hz > 0.0f, "cannot read tick_hz / watchdog_s");
  if (!ok)
    return 1;
  /* Every tick reports (Timing + TelemetryTorque), zero torque on timeout.
     * A group at tick_hz still skips a tick whose wake-up came earlier after
     * its deadline than the one its schedule started from (docs/protocol.md:
     * the first tick at or after its due time); reply_on_command puts a
     * TelemetryTorque into the very tick that accepted the last Command, so
     * the accept is not seen a tick late (seen once: "dropped 99 ms after"
     * with the node's own age 100 ms). */
  if (!fc_set_ok(c, FW_PARAM_HEARTBEAT_HZ, tick_hz) ||
      !fc_set_ok(c, FW_PARAM_TELEMETRY_HZ, tick_hz) ||
      !fc_set_ok(c, FW_PARAM_TIMEOUT_ACTION, 0.0f) ||
      !fc_set_ok(c, FW_PARAM_REPLY_ON_COMMAND, 1.0f))
    return 1;
  struct wd w;
  memset(&w, 0, sizeof w);
  w.timing_seen = c->timing_count;
  c->on_tt = wd_on_tt;
  c->arg = &w;
  /* 300 ms of torque Commands every 10 ms, well inside the watchdog. */
  unsigned long feed_faults0 = c->fault_count;
  uint8_t feed_rej_state0 = c->rej.rej_state;
  uint64_t next = vt_now_ns(), prev_send = 0, send_gap_max = 0;
  for (int i = 0; i < 29; i++) {
    uint64_t ts = vt_now_ns();
    if (i > 0 && ts - prev_send > send_gap_max)
      send_gap_max = ts - prev_send;
    prev_send = ts;
    (void)fc_command(c, 1, c->o->torque);
    next += 10000000u;
    for (uint64_t now; (now = vt_now_ns()) < next;)
      (void)fc_poll(c, (int)((next - now) / 1000000u) + 1);
  }
  check(c->hb.state == ST_ACTIVE && tt_applied(c) != 0.0,
        "not active with a torque before the stop (state %s, %.2f N*m)", state_name(c->hb.state),
        tt_applied(c));
  unsigned long faults0 = c->fault_count;
  unsigned state_at_last = c->hb.state;
  uint32_t up_at_send = c->uptime_ms;
  w.last_seq = (uint8_t)(c->seq + 1u);
  w.armed = 1;
  (void)fc_command(c, 1, c->o->torque); /* the last one */
  uint64_t t_last = vt_now_ns();
  if (t_last - prev_send > send_gap_max)
    send_gap_max = t_last - prev_send;
  double tick_ms = 1000.0 / (double)tick_hz, wd_ms = (double)wd_s * 1000.0;
  wd_read_after(c, &w, faults0, up_at_send, wd_ms);
  c->on_tt = NULL;
  check(w.have_accept, "no telemetry echoed the last Command");
  check(w.have_drop, "the torque did not drop after the Commands stopped");
  /* The feed is the test's precondition: Commands every 10 ms, each well
     * inside the watchdog.  A client that could not send for most of the
     * watchdog (the machine stopped it) leaves the node's fault its right. */
  double gap_ms = (double)send_gap_max / 1e6;
  int starved = gap_ms >= 0.9 * wd_ms;
  if (!w.have_accept || !w.have_drop || starved)
    printf("fw-client watchdog: feeding: longest gap between sends %.1f ms (client clock); %lu "
           "ticks reported "
           "over %u ms of firmware time, ticks at most %u ms apart; longest firmware time between "
           "ticks echoing "
           "successive Commands %u ms; Fault frames while feeding %lu, after %lu (last: code %u "
           "detail %u ms); "
           "Rejects.state %u -> %u; heartbeat state at the last send %s, now %s; last Seq sent %u, "
           "echo seen %u\n",
           gap_ms, w.feed_ticks, w.feed_last_ms - w.feed_first_ms, w.tick_gap_max_ms,
           w.echo_gap_max_ms, faults0 - feed_faults0, c->fault_count - faults0, c->fault.code,
           (unsigned)c->fault.detail, feed_rej_state0, c->rej.rej_state, state_name(state_at_last),
           state_name(c->hb.state), w.last_seq, c->tt.cmd_seq_echo);
  if (w.have_accept && w.have_drop) {
    double d = (double)(w.drop_ms - w.accept_ms), before = (double)(w.before_drop_ms - w.accept_ms);
    double wall = (double)(w.drop_t_ns - t_last) / 1e6;
    printf("fw-client watchdog: watchdog %.0f ms, tick %.2f ms: last Command accepted at %u ms, "
           "torque "
           "%.2f -> 0 at %u ms (+%.0f ms firmware time; previous tick at +%.0f ms; bound %.0f + "
           "%.2f ms); "
           "seen %.1f ms after the last send; fault frames %lu (code %u detail %u ms)\n",
           wd_ms, tick_ms, w.accept_ms, w.applied_before, w.drop_ms, d, before, wd_ms, tick_ms,
           wall, c->fault_count - faults0, c->fault.code, (unsigned)c->fault.detail);
    /* The tick before the drop is known only when no TelemetryTorque was
         * lost in between. */
    check(w.gaps_at_drop == w.gaps_at_accept,
          "cannot tell the tick before the drop: %lu TelemetryTorque frames lost between the "
          "accept and the drop",
          w.gaps_at_drop - w.gaps_at_accept);
    if (w.untimed != 0)
      printf("fw-client watchdog: note: %lu TelemetryTorque frames between the accept and the drop "
             "came in ticks "
             "without a Timing frame (timed by the previous one)\n",
             w.untimed);
    /* UptimeMs is whole milliseconds: 1 ms of slack each way. */
    check(d >= wd_ms - 1.0,
          "torque dropped %.0f ms after the last Command, before the %.0f ms timeout", d, wd_ms);
    check(before < wd_ms + 1.0,
          "the tick before the drop (+%.0f ms) was already past the timeout: late", before);
    if (d > wd_ms + tick_ms + 1.0)
      printf("fw-client watchdog: note: the drop came %.0f ms after the deadline, more than one "
             "nominal tick, "
             "because the firmware's ticks were %.0f ms apart there (host scheduling); it was the "
             "first tick "
             "past the deadline\n",
             d - wd_ms, d - before);
  }
  check(w.nonzero_after_drop == 0, "%ld telemetry frames with torque after the drop",
        w.nonzero_after_drop);
  check(c->fault_count > faults0 && c->fault.code == 1 && c->fault.active == 1,
        "no Fault watchdog frame (code %u)", c->fault.code);
  /* The node's own age of the last Command at the expiry, whole ms of its
     * microsecond clock: never before the timeout either. */
  check(c->fault_count == faults0 || c->fault.code != 1 || (double)c->fault.detail >= floor(wd_ms),
        "the Fault frame says the watchdog expired at %u ms, before the %.0f ms timeout",
        (unsigned)c->fault.detail, wd_ms);
  (void)fc_sync(c, 2);
  check(c->hb.state == ST_FAULT && c->hb.watchdog_expired == 1,
        "state %s watchdog_expired %u, want fault 1", state_name(c->hb.state),
        c->hb.watchdog_expired);
  /* A torque Command in FAULT: rejected (state), torque stays 0. */
  uint8_t st0 = c->rej.rej_state;
  (void)fc_sync(c, 1);
  st0 = c->rej.rej_state;
  (void)fc_command(c, 1, c->o->torque);
  (void)fc_sync(c, 2);
  check(rej_delta(c->rej.rej_state, st0) == 1,
        "torque Command in FAULT: Rejects.state moved by %d, want 1",
        rej_delta(c->rej.rej_state, st0));
  check(tt_applied(c) == 0.0 && c->hb.state == ST_FAULT,
        "torque Command in FAULT changed torque/state (%.2f, %s)", tt_applied(c),
        state_name(c->hb.state));
  (void)fc_to_idle(c);
  (void)fc_set_ok(c, FW_PARAM_HEARTBEAT_HZ, hb_hz);
  (void)fc_set_ok(c, FW_PARAM_TELEMETRY_HZ, tl_hz);
  (void)fc_set_ok(c, FW_PARAM_TIMEOUT_ACTION, action);
  (void)fc_set_ok(c, FW_PARAM_REPLY_ON_COMMAND, reply);
  if (starved) {
    /* Exit 3: tried again by the suite (as a starved stream is). */
    printf("fw-client watchdog: the client could not send for %.1f ms (watchdog %.0f ms): the "
           "machine stopped "
           "the feed; this run does not count\n",
           gap_ms, wd_ms);
    return 3;
  }
  return 0;
}

/* --- badframes ---------------------------------------------------------------- */
struct bf {
  double want; /* the torque every telemetry frame must show */
  long wrong;  /* frames that showed another */
  double worst;
};

static void bf_on_tt(struct fc *c, uint64_t t, void *arg) {
  (void)t;
  struct bf *b = arg;
  double a = tt_applied(c);
  if (fabs(a - b->want) > 0.006) {
    b->wrong++;
    b->worst = a;
  }
}

static void rej_vector(const struct sparky_can_rejects_t *r, uint8_t v[REJ_CLASSES]) {
  v[0] = r->rej_dlc;
  v[1] = r->rej_unknown_id;
  v[2] = r->rej_format;
  v[3] = r->rej_not_finite;
  v[4] = r->rej_range;
  v[5] = r->rej_state;
  v[6] = r->rej_seq;
  v[7] = r->rej_overrun;
}

/* The state letter of process pid from /proc (after the last ')' of the
 * command name); '?' when it cannot be read. */
static char proc_state(long pid) {
  char path[64], buf[512];
  snprintf(path, sizeof path, "/proc/%ld/stat", pid);
  FILE *f = fopen(path, "r");
  if (f == NULL)
    return '?';
  size_t n = fread(buf, 1, sizeof buf - 1, f);
  fclose(f);
  buf[n] = '\0';
  const char *paren = strrchr(buf, ')');
  return paren != NULL && paren[1] == ' ' && paren[2] != '\0' ? paren[2] : '?';
}

/* Stop the node's process and wait (at most 1 s) until the kernel shows it
 * stopped, so that nothing it does can overlap what is sent next. */
static int hold_node(long pid) {
  if (kill((pid_t)pid, SIGSTOP) != 0)
    return 0;
  for (int i = 0; i < 5000; i++) {
    if (proc_state(pid) == 'T')
      return 1;
    struct timespec ts = {0, 200000};
    nanosleep(&ts, NULL);
  }
  (void)kill((pid_t)pid, SIGCONT);
  return 0;
}

/* Send nframes frames in as few sendmmsg calls as the socket allows (retrying
 * on a full send queue for at most 2 s).  Returns the frames sent. */
static unsigned send_burst(struct fc *c, const char *name, const struct can_frame *frames,
                           unsigned nframes) {
  struct mmsghdr *mm = calloc(nframes, sizeof *mm);
  struct iovec *iov = calloc(nframes, sizeof *iov);
  unsigned done = 0;
  if (mm == NULL || iov == NULL) {
    check(0, "%s: out of memory", name);
    free(mm);
    free(iov);
    return 0;
  }
  for (unsigned i = 0; i < nframes; i++) {
    iov[i].iov_base = (void *)&frames[i];
    iov[i].iov_len = sizeof frames[i];
    mm[i].msg_hdr.msg_iov = &iov[i];
    mm[i].msg_hdr.msg_iovlen = 1;
  }
  uint64_t give_up = vt_now_ns() + 2000000000u;
  while (done < nframes) {
    int r = sendmmsg(c->fd, mm + done, nframes - done, 0);
    if (r < 0 && errno == ENOBUFS && vt_now_ns() < give_up)
      continue;
    if (r < 0) {
      check(0, "%s: sendmmsg after %u of %u frames: %s", name, done, nframes, strerror(errno));
      break;
    }
    done += (unsigned)r;
  }
  free(mm);
  free(iov);
  return done;
}

/* Send the bad frames of one class (already in frames[]), then check that
 * Rejects.cls moved by exactly expect (or at least -expect with expect < 0) and
 * nothing else did, and that the state is still want_state. */
static void bf_case(struct fc *c, const char *name, int cls, int expect,
                    const struct can_frame *frames, unsigned nframes, unsigned want_state) {
  uint8_t v0[REJ_CLASSES], v1[REJ_CLASSES];
  (void)fc_sync(c, 1);
  rej_vector(&c->rej, v0);
  if (nframes > 1) {
    /* A burst must be queued before the node's next tick takes frames.
         * Sent as it is, that holds only when the whole sendmmsg fits in a
         * tick (1 ms): on an emulated machine it took several ticks, each of
         * which found fewer frames than it handles.  With --hold-pid the
         * node's process is stopped while the burst is queued, as a node
         * held up by a long interrupt would find one on a real bus. */
    long pid = c->o->hold_pid;
    if (pid != 0 && !hold_node(pid)) {
      check(0, "%s: could not stop the node's process %ld (%s)", name, pid, strerror(errno));
      return;
    }
    (void)send_burst(c, name, frames, nframes);
    if (pid != 0 && kill((pid_t)pid, SIGCONT) != 0)
      check(0, "%s: could not resume the node's process %ld: %s", name, pid, strerror(errno));
  } else {
    (void)vt_send(c->fd, &frames[0]);
  }
  (void)fc_sync(c, 2);
  rej_vector(&c->rej, v1);
  char moved[160] = "";
  size_t len = 0;
  int others = 0;
  for (int k = 0; k < REJ_CLASSES; k++) {
    int dk = rej_delta(v1[k], v0[k]);
    if (dk != 0 && len < sizeof moved - 20)
      len += (size_t)snprintf(moved + len, sizeof moved - len, "%s%s%+d", len ? "," : "",
                              rej_names[k], dk);
    if (k != cls && dk != 0)
      others++;
  }
  unsigned d = (unsigned)rej_delta(v1[cls], v0[cls]);
  const int moved_ok = expect < 0 ? d >= (unsigned)-expect : d == (unsigned)expect;
  int ok = moved_ok && others == 0;
  printf("fw-client badframes: %-28s -> %s (%s)\n", name, ok ? "rejected" : "WRONG",
         len ? moved : "no counter moved");
  check(moved_ok, "%s: Rejects.%s moved by %u, want %s%d", name, rej_names[cls], d,
        expect < 0 ? "at least " : "", expect < 0 ? -expect : expect);
  check(others == 0, "%s: other counters moved (%s)", name, moved);
  check(c->hb.state == want_state, "%s: state %s, want %s", name, state_name(c->hb.state),
        state_name(want_state));
}

static struct can_frame mkframe(canid_t id, const uint8_t *d, uint8_t len) {
  struct can_frame f;
  memset(&f, 0, sizeof f);
  f.can_id = id;
  f.len = len;
  if (d != NULL)
    memcpy(f.data, d, len);
  return f;
}

static int sc_badframes(struct fc *c) {
  if (!fc_to_idle(c))
    return 1;
  float wd0 = 0.0f, hb0 = 0.0f;
  if (!fc_get(c, FW_PARAM_WATCHDOG_S, &wd0) || !fc_get(c, FW_PARAM_HEARTBEAT_HZ, &hb0))
    return 1;
  /* A long watchdog, so one Command holds the torque for the whole test,
     * and fast Rejects reports. */
  if (!fc_set_ok(c, FW_PARAM_WATCHDOG_S, 30.0f) || !fc_set_ok(c, FW_PARAM_HEARTBEAT_HZ, 100.0f))
    return 1;
  struct bf b = {0.0, 0, 0.0};
  c->on_tt = bf_on_tt;
  c->arg = &b;
  canid_t cmd_id = node_id_of(c->node, SPARKY_CAN_COMMAND_FRAME_ID);
  uint8_t d[8];
  struct can_frame f[200];
  struct sparky_can_param_set_t ps;
  sparky_can_param_set_init(&ps);

  /* Phase 1, IDLE, torque 0: ParamSet values that are not finite. */
  ps.param_id = FW_PARAM_STOP_RAMP;
  ps.value = NAN;
  sparky_can_param_set_pack(d, &ps, 8);
  f[0] = mkframe(node_id_of(c->node, SPARKY_CAN_PARAM_SET_FRAME_ID), d, 8);
  bf_case(c, "ParamSet NaN (idle)", 3, 1, f, 1, ST_IDLE);
  ps.value = -INFINITY;
  sparky_can_param_set_pack(d, &ps, 8);
  f[0] = mkframe(node_id_of(c->node, SPARKY_CAN_PARAM_SET_FRAME_ID), d, 8);
  bf_case(c, "ParamSet -inf (idle)", 3, 1, f, 1, ST_IDLE);

  /* Phase 2, ACTIVE with the torque of one accepted Command. */
  (void)fc_command(c, 1, c->o->torque);
  (void)fc_wait_count(c, &c->hb_count, 2, 1000);
  (void)fc_wait_count(c, &c->tt_count, 2, 1000);
  b.want = tt_applied(c);
  b.wrong = 0;
  check(c->hb.state == ST_ACTIVE && b.want != 0.0, "not active with a torque (state %s, %.2f N*m)",
        state_name(c->hb.state), b.want);
  uint8_t good_seq = c->seq;

  pack_command(c, 1, c->o->torque, (uint8_t)(good_seq + 1u), d);
  f[0] = mkframe(cmd_id, d, 7);
  bf_case(c, "Command of 7 bytes", 0, 1, f, 1, ST_ACTIVE);
  f[0] = mkframe(cmd_id, d, 0);
  bf_case(c, "Command of 0 bytes", 0, 1, f, 1, ST_ACTIVE);
  f[0] = mkframe(node_id_of(c->node, 0x1F), d, 8);
  bf_case(c, "unknown command id 31", 1, 1, f, 1, ST_ACTIVE);
  f[0] = mkframe(node_id_of(c->node, SPARKY_CAN_HEARTBEAT_FRAME_ID), d, 8);
  bf_case(c, "Heartbeat id sent to the node", 1, 1, f, 1, ST_ACTIVE);
  f[0] = mkframe(0x005, d, 8);
  bf_case(c, "broadcast id 5", 1, 1, f, 1, ST_ACTIVE);
  f[0] = mkframe(cmd_id | CAN_EFF_FLAG, d, 8);
  bf_case(c, "29-bit Command id", 2, 1, f, 1, ST_ACTIVE);
  f[0] = mkframe(cmd_id | CAN_RTR_FLAG, NULL, 8);
  bf_case(c, "remote frame", 2, 1, f, 1, ST_ACTIVE);
  {
    /* Out of range: a torque beyond the DBC's +-300 N*m, theta 0, mode 3,
         * contact mode 3, direction 3. */
    struct sparky_can_command_t m;
    sparky_can_command_unpack(&m, d, 8);
    struct sparky_can_command_t v = m;
    v.torque_setpoint = 31000; /* 310 N*m */
    sparky_can_command_pack(d, &v, 8);
    f[0] = mkframe(cmd_id, d, 8);
    v = m;
    v.theta = 0;
    sparky_can_command_pack(d, &v, 8);
    f[1] = mkframe(cmd_id, d, 8);
    v = m;
    v.mode = 3;
    sparky_can_command_pack(d, &v, 8);
    f[2] = mkframe(cmd_id, d, 8);
    v = m;
    v.contact_mode = 3;
    sparky_can_command_pack(d, &v, 8);
    f[3] = mkframe(cmd_id, d, 8);
    v = m;
    v.direction = 3;
    sparky_can_command_pack(d, &v, 8);
    f[4] = mkframe(cmd_id, d, 8);
    for (int i = 0; i < 5; i++) {
      static const char *what[] = {"Command torque 310 N*m", "Command theta 0", "Command mode 3",
                                   "Command contact mode 3", "Command direction 3"};
      bf_case(c, what[i], 4, 1, &f[i], 1, ST_ACTIVE);
    }
  }
  ps.param_id = FW_PARAM_WATCHDOG_S;
  ps.value = 1.0f;
  sparky_can_param_set_pack(d, &ps, 8);
  f[0] = mkframe(node_id_of(c->node, SPARKY_CAN_PARAM_SET_FRAME_ID), d, 8);
  bf_case(c, "ParamSet while active", 5, 1, f, 1, ST_ACTIVE);
  pack_command(c, 1, c->o->torque * 0.5, good_seq, d);
  f[0] = mkframe(cmd_id, d, 8);
  bf_case(c, "Command repeating its Seq", 6, 1, f, 1, ST_ACTIVE);
  pack_command(c, 1, c->o->torque * 0.5, (uint8_t)(good_seq - 3u), d);
  f[0] = mkframe(cmd_id, d, 8);
  bf_case(c, "Command Seq going back by 3", 6, 1, f, 1, ST_ACTIVE);
  pack_command(c, 1, c->o->torque * 0.5, (uint8_t)(good_seq + 128u), d);
  f[0] = mkframe(cmd_id, d, 8);
  bf_case(c, "Command Seq jumping 128", 6, 1, f, 1, ST_ACTIVE);
  {
    /* A burst of queries larger than one tick handles: the rest is
         * counted as overrun. */
    struct sparky_can_version_get_t vg;
    sparky_can_version_get_init(&vg);
    sparky_can_version_get_pack(d, &vg, 8);
    for (int i = 0; i < 200; i++)
      f[i] = mkframe(node_id_of(c->node, SPARKY_CAN_VERSION_GET_FRAME_ID), d, 8);
    /* Held (--hold-pid), all 200 are queued at the node's next tick:
         * each tick handles 16 (FW_RX_HANDLE_MAX) and drops up to 64 more
         * (FW_RX_DRAIN_MAX), so ticks take 16+64, 16+64, 16+24: at least
         * 152 overruns, more when the client's next query joins the
         * backlog before it is drained (153 seen under ASan).  Not held,
         * how many land in one tick depends on the machine: at least one. */
    bf_case(c, "burst of 200 VersionGet", 7, c->o->hold_pid != 0 ? -(200 - 3 * 16) : -1, f, 200,
            ST_ACTIVE);
  }
  (void)fc_drain(c, 50);
  c->on_tt = NULL;
  printf("fw-client badframes: torque %.2f N*m held through every class: %s (%ld telemetry frames "
         "differed%s)\n",
         b.want, b.wrong == 0 ? "yes" : "NO", b.wrong, b.wrong ? ", e.g. torque changed" : "");
  check(b.wrong == 0, "the applied torque changed in %ld telemetry frames (to %.2f)", b.wrong,
        b.worst);
  check(c->hb.cmd_seq_echo == good_seq, "CmdSeqEcho %u, the last good Command was %u",
        c->hb.cmd_seq_echo, good_seq);
  c->seq = good_seq;
  (void)fc_to_idle(c);
  (void)fc_set_ok(c, FW_PARAM_WATCHDOG_S, wd0);
  (void)fc_set_ok(c, FW_PARAM_HEARTBEAT_HZ, hb0);
  return 0;
}

/* --- recover ------------------------------------------------------------------ */
static int sc_recover(struct fc *c) {
  uint64_t t0 = vt_now_ns(), end = t0 + (uint64_t)c->o->timeout_ms * 1000000u;
  int up = 0;
  while (!up && vt_now_ns() < end) {
    (void)fc_clear_faults(c, 1);
    (void)fc_command(c, 0, 0.0);
    unsigned long seen = c->hb_count;
    (void)fc_drain(c, 200);
    up = c->hb_count > seen && c->hb.state == ST_IDLE;
  }
  double ms = (double)(vt_now_ns() - t0) / 1e6;
  check(up, "the node is not back in IDLE within %ld ms (state %s)", c->o->timeout_ms,
        state_name(c->hb.state));
  if (!up)
    return 1;
  if (!fc_set_ok(c, FW_PARAM_REPLY_ON_COMMAND, 1.0f))
    return 1;
  (void)fc_command(c, 1, c->o->torque);
  int got = 0;
  uint64_t e2 = vt_now_ns() + 500000000u;
  while (!got && vt_now_ns() < e2) {
    unsigned long seen = c->tt_count;
    (void)fc_poll(c, 20);
    got = c->tt_count != seen && c->tt.cmd_seq_echo == c->seq;
  }
  check(got, "no answer to a torque Command after the recovery");
  printf("fw-client recover: idle again %.0f ms after the first try; torque Command answered: %s "
         "(%.2f N*m); "
         "bus-off fault bits 0x%02x\n",
         ms, got ? "yes" : "no", got ? tt_applied(c) : 0.0, (unsigned)c->hb.fault_bits);
  (void)fc_to_idle(c);
  (void)fc_set_ok(c, FW_PARAM_REPLY_ON_COMMAND, 0.0f);
  return 0;
}

/* --- sensors ------------------------------------------------------------- */
/* One sample pair as a plant sends it (raw_pitch: the encoded pitch, or a
 * raw value out of range). */
static int send_sample(struct fc *c, int16_t raw_pitch, uint8_t seq) {
  struct sparky_can_sensor_imu_t a;
  struct sparky_can_sensor_wheel_t w;
  uint8_t d[8];
  memset(&a, 0, sizeof a);
  memset(&w, 0, sizeof w);
  a.pitch = raw_pitch;
  a.pitch_rate = sparky_can_sensor_imu_pitch_rate_encode(0.05f);
  a.imu_seq = seq;
  a.sample_time_us = (uint32_t)((vt_now_ns() / 1000u) & 0xFFFFFFu);
  w.wheel_position = sparky_can_sensor_wheel_wheel_position_encode(0.001f * (float)seq);
  w.wheel_velocity = sparky_can_sensor_wheel_wheel_velocity_encode(0.2f);
  w.wheel_seq = seq;
  sparky_can_sensor_imu_pack(d, &a, 8);
  if (fc_send(c, SPARKY_CAN_SENSOR_IMU_FRAME_ID, d) != 0)
    return -1;
  sparky_can_sensor_wheel_pack(d, &w, 8);
  return fc_send(c, SPARKY_CAN_SENSOR_WHEEL_FRAME_ID, d);
}

/* Phase 1: n sample pairs at the period, a torque Command every 20 ms.
 * Returns the largest gap between two sends (ns); *seq is the last Seq. */
static uint64_t sensor_phase(struct fc *c, long n, uint64_t period, uint8_t *seq) {
  uint64_t next = vt_now_ns(), prev = 0, max_gap = 0, last_cmd = 0;
  int16_t pitch = sparky_can_sensor_imu_pitch_encode(0.02f);
  for (long i = 0; i < n; i++) {
    for (uint64_t now; (now = vt_now_ns()) < next;) {
      int wait_ms = (int)((next - now) / 1000000u);
      if (wait_ms == 0) {
        vt_sleep_until(next);
        break;
      }
      if (fc_poll(c, wait_ms) == -1)
        break;
    }
    while (fc_poll(c, 0) == 1) {
    }
    uint64_t t = vt_now_ns();
    if (prev != 0 && t - prev > max_gap)
      max_gap = t - prev;
    prev = t;
    *seq = (uint8_t)(*seq + 1u);
    if (send_sample(c, pitch, *seq) != 0)
      break;
    /* The first Command after a few samples, so that both parts are fresh. */
    if (i >= 5 && t - last_cmd >= 20000000u) {
      (void)fc_command(c, 1, c->o->torque);
      last_cmd = t;
    }
    next += period;
    if (next + 4u * period < vt_now_ns())
      next = vt_now_ns(); /* far behind: no burst, the gap is counted */
  }
  return max_gap;
}

/* Phase 2: Commands go on, samples stop; wait for the sensor fault.
 * Returns the ms from the last sample to the Fault frame, -1 if none. */
static double stale_phase(struct fc *c, unsigned long faults0) {
  uint64_t t0 = vt_now_ns(), last_cmd = 0, end = t0 + 1000000000u;
  while (vt_now_ns() < end) {
    uint64_t t = vt_now_ns();
    if (t - last_cmd >= 20000000u) {
      (void)fc_command(c, 1, c->o->torque);
      last_cmd = t;
    }
    if (fc_poll(c, 5) == -1)
      return -1.0;
    if (c->fault_count != faults0 && c->fault.code == 5u && c->fault.active == 1u)
      return (double)(vt_now_ns() - t0) / 1e6;
  }
  return -1.0;
}

/* An out-of-range SensorImu (raw -32768, "no measurement"): counted, range. */
static void range_phase(struct fc *c, uint8_t seq) {
  (void)fc_sync(c, 1);
  uint8_t range0 = c->rej.rej_range;
  (void)send_sample(c, (int16_t)-32768, (uint8_t)(seq + 1u));
  (void)fc_sync(c, 1);
  check(rej_delta(c->rej.rej_range, range0) == 1, "out-of-range SensorImu: RejRange moved by %d",
        rej_delta(c->rej.rej_range, range0));
}

static int sc_sensors(struct fc *c) {
  const struct opts *o = c->o;
  long n = o->rate_hz * o->duration_ms / 1000;
  if (n <= 0)
    return 2;
  if (!fc_to_idle(c) || !fc_set_ok(c, FW_PARAM_SENSORS_REQUIRED, 1.0f))
    return 1;
  unsigned long faults0 = c->fault_count, dt0 = c->dt_count;
  uint8_t seq = 0;
  uint64_t period = 1000000000u / (uint64_t)o->rate_hz;
  uint64_t max_gap = sensor_phase(c, n, period, &seq);
  (void)fc_drain(c, 20);
  unsigned long dts = c->dt_count - dt0;
  int faulted = c->fault_count != faults0;
  struct sparky_can_drive_torque_t d1 = c->dt;
  double stale_bound_ms = 3.0 * 1000.0 / (double)o->rate_hz;
  if (faulted && (double)max_gap / 1e6 > stale_bound_ms) {
    printf("fw-client sensors: the client was stopped for %.1f ms (> the stale bound %.1f ms): "
           "fault %u detail 0x%08x\n",
           (double)max_gap / 1e6, stale_bound_ms, (unsigned)c->fault.code,
           (unsigned)c->fault.detail);
    (void)fc_set_ok(c, FW_PARAM_SENSORS_REQUIRED, 0.0f);
    (void)fc_to_idle(c);
    return 3;
  }
  check(!faulted,
        "a fault while the samples came (code %u, detail 0x%08x; largest send gap %.1f ms)",
        (unsigned)c->fault.code, (unsigned)c->fault.detail, (double)max_gap / 1e6);
  check(dts >= (unsigned long)(n * 8 / 10), "%lu DriveTorque frames for %ld samples", dts, n);
  /* The torque applied is the Command's, clamped into the feasible range:
   * what TelemetryTorque.TorqueApplied says too, and not 0. */
  double T1 = (double)sparky_can_drive_torque_torque_applied_decode(d1.torque_applied);
  check(d1.state == ST_ACTIVE && d1.sensors_fresh == 3u && T1 != 0.0 && c->tt_count > 0 &&
            fabs(T1 - tt_applied(c)) < 0.006,
        "DriveTorque at the end of the samples: state %s, fresh %u, %.2f N*m (want active, 3, "
        "TelemetryTorque's %.2f N*m)",
        state_name(d1.state), (unsigned)d1.sensors_fresh, T1, tt_applied(c));
  check(rej_delta(seq, d1.imu_seq_echo) <= 8 && d1.imu_seq_echo == d1.wheel_seq_echo,
        "DriveTorque echoes Seq %u / %u, the last sent %u", (unsigned)d1.imu_seq_echo,
        (unsigned)d1.wheel_seq_echo, (unsigned)seq);
  faults0 = c->fault_count;
  double fault_ms = stale_phase(c, faults0);
  check(fault_ms >= 0.0, "no Fault sensor within 1 s of the last sample");
  uint32_t detail = c->fault.detail;
  /* Stale = more than 3 tick periods old: Detail's whole periods are at
   * least 3 (4 on punctual ticks; a late tick is stale at 3.x). */
  check(fault_ms < 0.0 || ((detail & 0x3Fu) == 0x03u && (detail >> 16) >= 3u),
        "Fault sensor detail 0x%08x (want both parts stale, age >= 3 ticks)", (unsigned)detail);
  (void)fc_wait_count(c, &c->dt_count, 3, 1000);
  struct sparky_can_drive_torque_t d2 = c->dt;
  check(d2.state == ST_FAULT && d2.torque_applied == 0 && d2.sensors_fresh == 0u,
        "DriveTorque after the fault: state %s, raw torque %d, fresh %u (want fault, 0, 0)",
        state_name(d2.state), (int)d2.torque_applied, (unsigned)d2.sensors_fresh);
  range_phase(c, seq);
  int back = fc_set_ok(c, FW_PARAM_SENSORS_REQUIRED, 0.0f) && fc_to_idle(c);
  printf("fw-client sensors: %ld sample pairs at %ld Hz (largest send gap %.1f ms), %lu "
         "DriveTorque, %.2f N*m, fresh %u; samples stop -> Fault sensor %.1f ms after the last "
         "(detail 0x%08x: age %u ticks), DriveTorque %s at 0 N*m; out-of-range sample counted\n",
         n, o->rate_hz, (double)max_gap / 1e6, dts, T1, (unsigned)d1.sensors_fresh, fault_ms,
         (unsigned)detail, (unsigned)(detail >> 16), state_name(d2.state));
  return back ? 0 : 1;
}

static int sc_idle(struct fc *c) { return fc_to_idle(c) ? 0 : 1; }

static void usage(void) {
  fprintf(
      stderr,
      "usage: fw-client "
      "version|heartbeat|param|roundtrip|stream|watchdog|badframes|recover|sensors|idle\n"
      "         --iface IF [--node N] [--count N] [--duration-ms MS] [--rate-hz HZ] [--bound-ms "
      "MS]\n"
      "         [--timeout-ms MS] [--theta RAD] [--phi RAD] [--contact 0..2] [--dir 0..2]\n"
      "         [--torque NM] [--expect-protocol MAJOR.MINOR] [--hold-pid PID]\n");
}

static int parse_double(const char *s, double *out) {
  char *end;
  errno = 0;
  double v = strtod(s, &end);
  if (errno != 0 || end == s || *end != '\0' || !isfinite(v))
    return 0;
  *out = v;
  return 1;
}

int main(int argc, char **argv) {
  if (argc < 2) {
    usage();
    return 2;
  }
  static const struct option lo[] = {
      {"iface", required_argument, NULL, 'i'},
      {"node", required_argument, NULL, 'n'},
      {"count", required_argument, NULL, 'c'},
      {"duration-ms", required_argument, NULL, 'd'},
      {"rate-hz", required_argument, NULL, 'r'},
      {"bound-ms", required_argument, NULL, 'b'},
      {"timeout-ms", required_argument, NULL, 'T'},
      {"theta", required_argument, NULL, 't'},
      {"phi", required_argument, NULL, 'p'},
      {"contact", required_argument, NULL, 'm'},
      {"dir", required_argument, NULL, 'D'},
      {"torque", required_argument, NULL, 'q'},
      {"expect-protocol", required_argument, NULL, 'P'},
      {"hold-pid", required_argument, NULL, 'H'},
      {NULL, 0, NULL, 0},
  };
  struct opts o = {NULL, 1, 10, 1000, 1000, 20, 3000, 1.4, 0.0, 10.0, 0, 1, NULL, 0};
  int ch;
  long v;
  while ((ch = getopt_long(argc - 1, argv + 1, "", lo, NULL)) != -1) {
    int ok = 1;
    switch (ch) {
    case 'i': o.iface = optarg; break;
    case 'n':
      ok = vt_parse_long(optarg, 1, 63, &v);
      o.node = (unsigned)v;
      break;
    case 'c': ok = vt_parse_long(optarg, 1, 1000000, &o.count); break;
    case 'd': ok = vt_parse_long(optarg, 1, 600000, &o.duration_ms); break;
    case 'r': ok = vt_parse_long(optarg, 1, 10000, &o.rate_hz); break;
    case 'b': ok = vt_parse_long(optarg, 1, 60000, &o.bound_ms); break;
    case 'T': ok = vt_parse_long(optarg, 1, 600000, &o.timeout_ms); break;
    case 't': ok = parse_double(optarg, &o.theta); break;
    case 'p': ok = parse_double(optarg, &o.phi); break;
    case 'm':
      ok = vt_parse_long(optarg, 0, 2, &v);
      o.contact = (unsigned)v;
      break;
    case 'D':
      ok = vt_parse_long(optarg, 0, 2, &v);
      o.dir = (unsigned)v;
      break;
    case 'q': ok = parse_double(optarg, &o.torque); break;
    case 'P': o.expect_protocol = optarg; break;
    case 'H': ok = vt_parse_long(optarg, 2, 4194304, &o.hold_pid); break;
    default: usage(); return 2;
    }
    if (!ok) {
      fprintf(stderr, "fw-client: bad value '%s'\n", optarg);
      return 2;
    }
  }
  if (o.iface == NULL || optind + 1 != argc) {
    usage();
    return 2;
  }
  static const struct {
    const char *name;
    int (*fn)(struct fc *);
  } sc[] = {{"version", sc_version},     {"heartbeat", sc_heartbeat},
            {"param", sc_param},         {"roundtrip", sc_roundtrip},
            {"stream", sc_stream},       {"watchdog", sc_watchdog},
            {"badframes", sc_badframes}, {"recover", sc_recover},
            {"sensors", sc_sensors},     {"idle", sc_idle}};
  for (size_t i = 0; i < sizeof sc / sizeof sc[0]; i++) {
    if (strcmp(argv[1], sc[i].name) != 0)
      continue;
    g_scenario = sc[i].name;
    struct fc c;
    if (!fc_open(&c, &o, sc[i].fn != sc_recover))
      return 1;
    int rc = sc[i].fn(&c);
    close(c.fd);
    if (rc == 2) {
      usage();
      return 2;
    }
    if (rc == 3)
      return 3;
    return (rc != 0 || failures != 0) ? 1 : 0;
  }
  fprintf(stderr, "fw-client: unknown scenario '%s'\n", argv[1]);
  usage();
  return 2;
}
