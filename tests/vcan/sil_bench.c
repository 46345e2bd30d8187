/* sil_bench.c - the measurements of `make bench-sil` (bench/sil_bench.sh,
 * tests/vcan/bench-sil.sh): timer wake-up, the raw-socket echo, a node's
 * command-to-torque latency and a passive watch of the closed loop, timed
 * where the kernel can with its own receive timestamps (SO_TIMESTAMPNS).
 *
 *   sil-bench wakeup  [--period-us P] [--duration-ms D]
 *   sil-bench echo    --iface IF --tx ID --rx ID --count N [--period-us P] [--timeout-ms T]
 *   sil-bench command --iface IF --node N --count N [--period-us P] [--timeout-ms T]
 *   sil-bench loop    --iface IF --node N --duration-ms D
 *
 * "On the bus" is the kernel's receive timestamp of a frame: on vcan every
 * frame a socket writes is handed back to the interface's receive path
 * (netif_rx) once, in the writer's own system call, and every socket that
 * receives it (the writer's too, with CAN_RAW_RECV_OWN_MSGS) gets that one
 * timestamp.  A time between two frames on the bus therefore leaves out the
 * measuring process's own scheduling; "user" times (CLOCK_MONOTONIC before
 * the write, after the read) keep it in.
 *
 * wakeup   sleeps to absolute deadlines P us apart (clock_nanosleep,
 *          TIMER_ABSTIME, as sparky-fw ticks) for D ms and counts how late
 *          each wake-up came.  Needs no CAN.
 * echo     probes a responder (vcan-tool echo): per probe the time from the
 *          probe on the bus to the answer on the bus, and user to user.
 * command  torque Commands (Mode 1) to a node started with
 *          --reply-on-command, one outstanding, each with its own torque and
 *          Seq, sent P us plus a random 0 .. 999 us after the one before, or
 *          as soon as its answer came when that was later (so that Commands
 *          arrive at every phase of the node's tick); per
 *          Command the time from the Command on the bus to the first
 *          TelemetryTorque on the bus that echoes its Seq with its torque as
 *          TorqueRequested.  Also the node's MissedTicks (Counters) before
 *          and after, and its tick time (Timing.TickCycles: ns in the Linux
 *          port) and worst tick (TickStats).
 * loop     watches node N's closed loop without sending: per SensorImu the
 *          time from it on the bus to the first DriveTorque on the bus that
 *          echoes its ImuSeq while the node is ACTIVE; the gaps between the
 *          node's DriveTorques and between the plant's SensorImu frames
 *          while ACTIVE; the node's state changes, its Fault frames and its
 *          MissedTicks, each with the time since the first frame seen.
 *
 * Each prints one line "sil-bench NAME: key=value ..." on stdout (median,
 * p99 and max in us).  Identifiers are 11-bit hexadecimal.  Exit status: 0
 * measured, 1 nothing measured or a runtime error, 2 usage error.  Built
 * with -D_GNU_SOURCE (MSG_CONFIRM, CMSG_*). */
#include <errno.h>
#include <getopt.h>
#include <linux/can.h>
#include <linux/can/raw.h>
#include <poll.h>
#include <signal.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/socket.h>
#include <time.h>
#include <unistd.h>

#include "sparky_can.h"
#include "vcan_common.h"

#define CMD_MASK 0x1Fu
#define NODE_SHIFT 5u
#define ID_MASK (CAN_SFF_MASK | CAN_EFF_FLAG | CAN_RTR_FLAG)
#define STATE_ACTIVE 2u
#define SENSOR_FAULT 5u
/* The node's stale bound for a sensor part: this many tick periods. */
#define STALE_TICKS 3u
#define MAX_NOTES 100

static volatile sig_atomic_t g_stop;
static void on_signal(int sig) {
  (void)sig;
  g_stop = 1;
}

struct opts {
  const char *iface;
  long tx, rx, node, count, period_us, timeout_ms, duration_ms;
};

static canid_t node_id(long node, uint32_t frame_id_node1) {
  return ((canid_t)node << NODE_SHIFT) | (frame_id_node1 & CMD_MASK);
}

/* --- sockets with kernel timestamps ---------------------------------------- */

/* One frame read: its kernel receive time (CLOCK_REALTIME, ns), the user
 * time after the read (CLOCK_MONOTONIC, ns), and whether it is our own. */
struct rx {
  struct can_frame f;
  uint64_t bus_ns, user_ns;
  int own;
};

/* A raw socket receiving ids[0..n-1], with SO_TIMESTAMPNS and SO_RXQ_OVFL;
 * own != 0 also receives its own frames.  The descriptor, or -1 (said). */
static int open_stamped(const char *iface, const canid_t *ids, size_t n, int own) {
  struct can_filter flt[8];
  if (n > sizeof flt / sizeof flt[0])
    return -1;
  for (size_t i = 0; i < n; i++) {
    flt[i].can_id = ids[i];
    flt[i].can_mask = ID_MASK;
  }
  int fd = vt_open_filters(iface, flt, n);
  if (fd < 0)
    return -1;
  int one = 1, big = 4 * 1024 * 1024;
  if (setsockopt(fd, SOL_SOCKET, SO_TIMESTAMPNS, &one, sizeof one) != 0 ||
      setsockopt(fd, SOL_SOCKET, SO_RXQ_OVFL, &one, sizeof one) != 0 ||
      (own && setsockopt(fd, SOL_CAN_RAW, CAN_RAW_RECV_OWN_MSGS, &one, sizeof one) != 0)) {
    fprintf(stderr, "sil-bench: setsockopt: %s\n", strerror(errno));
    (void)close(fd);
    return -1;
  }
  if (setsockopt(fd, SOL_SOCKET, SO_RCVBUFFORCE, &big, sizeof big) != 0 &&
      setsockopt(fd, SOL_SOCKET, SO_RCVBUF, &big, sizeof big) != 0) {
    fprintf(stderr, "sil-bench: SO_RCVBUF: %s\n", strerror(errno));
    (void)close(fd);
    return -1;
  }
  return fd;
}

static uint32_t g_overflow; /* frames the kernel dropped from our queue */

/* Wait up to timeout_ms for a frame.  1 read, 0 none, -1 error (said). */
static int recv_stamped(int fd, int timeout_ms, struct rx *r) {
  struct pollfd p = {.fd = fd, .events = POLLIN, .revents = 0};
  int pr = poll(&p, 1, timeout_ms);
  if (pr <= 0) {
    if (pr < 0 && errno != EINTR) {
      fprintf(stderr, "sil-bench: poll: %s\n", strerror(errno));
      return -1;
    }
    return 0;
  }
  char ctrl[CMSG_SPACE(sizeof(struct timespec)) + CMSG_SPACE(sizeof(uint32_t))];
  struct iovec iov = {.iov_base = &r->f, .iov_len = sizeof r->f};
  struct msghdr msg;
  memset(&msg, 0, sizeof msg);
  msg.msg_iov = &iov;
  msg.msg_iovlen = 1;
  msg.msg_control = ctrl;
  msg.msg_controllen = sizeof ctrl;
  ssize_t n = recvmsg(fd, &msg, 0);
  r->user_ns = vt_now_ns();
  if (n < 0 && errno == EINTR)
    return 0;
  if (n != (ssize_t)sizeof r->f) {
    fprintf(stderr, "sil-bench: recvmsg: %s\n", n < 0 ? strerror(errno) : "short frame");
    return -1;
  }
  r->own = (msg.msg_flags & MSG_CONFIRM) != 0;
  r->bus_ns = 0;
  for (struct cmsghdr *c = CMSG_FIRSTHDR(&msg); c != NULL; c = CMSG_NXTHDR(&msg, c)) {
    if (c->cmsg_level != SOL_SOCKET)
      continue;
    if (c->cmsg_type == SCM_TIMESTAMPNS) {
      struct timespec ts;
      memcpy(&ts, CMSG_DATA(c), sizeof ts);
      r->bus_ns = (uint64_t)ts.tv_sec * 1000000000u + (uint64_t)ts.tv_nsec;
    } else if (c->cmsg_type == SO_RXQ_OVFL) {
      memcpy(&g_overflow, CMSG_DATA(c), sizeof g_overflow);
    }
  }
  if (r->bus_ns == 0) {
    fprintf(stderr, "sil-bench: the kernel gave no receive timestamp\n");
    return -1;
  }
  return 1;
}

static void print_stats(const char *key, uint64_t *ns, size_t n) {
  struct vt_stats st;
  vt_stats(ns, n, &st);
  printf(" %s_n=%zu %s_median_us=%.1f %s_p99_us=%.1f %s_max_us=%.1f", key, n, key, st.median_us,
         key, st.p99_us, key, st.max_us);
}

/* --- wakeup ------------------------------------------------------------------- */

static int cmd_wakeup(const struct opts *o) {
  long n = o->duration_ms * 1000 / o->period_us;
  uint64_t *late = calloc((size_t)n, sizeof *late);
  if (late == NULL) {
    fprintf(stderr, "sil-bench wakeup: out of memory\n");
    return 1;
  }
  const uint64_t period = (uint64_t)o->period_us * 1000u;
  uint64_t due = vt_now_ns() + period;
  const uint64_t end = due + (uint64_t)o->duration_ms * 1000000u;
  long over_half = 0, over_period = 0, taken = 0, skipped = 0;
  for (; taken < n && due < end && !g_stop; due += period) {
    vt_sleep_until(due);
    uint64_t now = vt_now_ns();
    late[taken++] = now - due;
    over_half += now - due > period / 2;
    if (now - due > period) {
      /* As sparky-fw does: the schedule restarts from now, no burst. */
      over_period++;
      skipped += (long)((now - due) / period);
      due = now;
    }
  }
  printf("sil-bench wakeup: period_us=%ld wakeups=%ld over_half_period=%ld over_period=%ld "
         "periods_skipped=%ld",
         o->period_us, taken, over_half, over_period, skipped);
  print_stats("late", late, (size_t)taken);
  printf("\n");
  free(late);
  return taken > 0 ? 0 : 1;
}

/* --- echo ------------------------------------------------------------------------ */

static void put_seq(uint8_t d[8], uint32_t seq) {
  for (unsigned i = 0; i < 4; i++) {
    d[i] = (uint8_t)(seq >> (8 * i));
    d[4 + i] = (uint8_t)~d[i];
  }
}

static uint32_t get_seq(const uint8_t d[8]) {
  uint32_t s = 0;
  for (unsigned i = 0; i < 4; i++)
    s |= (uint32_t)d[i] << (8 * i);
  return s;
}

/* Wait for our own copy of the frame sent (its bus time into *own_ns, when
 * not yet set) and for the answer accepted by is_answer; *ans filled.
 * 1 both came, 0 timeout, -1 error. */
static int await_pair(int fd, uint64_t deadline, int (*is_answer)(const struct rx *, void *),
                      void *arg, uint64_t *own_ns, struct rx *ans) {
  int have_ans = 0;
  while (*own_ns == 0 || !have_ans) {
    uint64_t now = vt_now_ns();
    if (now >= deadline)
      return 0;
    struct rx r;
    int got = recv_stamped(fd, (int)((deadline - now) / 1000000u) + 1, &r);
    if (got < 0)
      return -1;
    if (got == 0)
      continue;
    if (r.own) {
      if (*own_ns == 0)
        *own_ns = r.bus_ns;
    } else if (!have_ans && is_answer(&r, arg)) {
      *ans = r;
      have_ans = 1;
    }
  }
  return 1;
}

struct echo_want {
  canid_t id;
  uint32_t seq;
};

static int is_echo(const struct rx *r, void *arg) {
  const struct echo_want *w = arg;
  return r->f.can_id == w->id && r->f.len == 8 && get_seq(r->f.data) == w->seq;
}

struct samples {
  uint64_t *bus, *user;
  size_t n;
};

static int samples_alloc(struct samples *s, long n) {
  s->n = 0;
  s->bus = calloc((size_t)n, sizeof *s->bus);
  s->user = calloc((size_t)n, sizeof *s->user);
  if (s->bus != NULL && s->user != NULL)
    return 0;
  free(s->bus);
  free(s->user);
  fprintf(stderr, "sil-bench: out of memory\n");
  return -1;
}

static void samples_free(struct samples *s) {
  free(s->bus);
  free(s->user);
}

static int cmd_echo(const struct opts *o) {
  if (o->tx < 0 || o->rx < 0 || o->count <= 0) {
    fprintf(stderr, "sil-bench echo: --iface, --tx, --rx and --count are required\n");
    return 2;
  }
  const canid_t ids[2] = {(canid_t)o->tx, (canid_t)o->rx};
  int fd = open_stamped(o->iface, ids, 2, 1);
  struct samples s;
  if (fd < 0 || samples_alloc(&s, o->count) != 0) {
    if (fd >= 0)
      (void)close(fd);
    return 1;
  }
  int err = 0;
  uint64_t next = vt_now_ns();
  for (long i = 0; i < o->count && !err && !g_stop; i++) {
    vt_sleep_until(next);
    next += (uint64_t)o->period_us * 1000u;
    struct can_frame f;
    memset(&f, 0, sizeof f);
    f.can_id = (canid_t)o->tx;
    f.len = 8;
    put_seq(f.data, (uint32_t)i);
    uint64_t t0 = vt_now_ns(), own_ns = 0;
    if (vt_send(fd, &f) != 0) {
      err = 1;
      break;
    }
    struct echo_want w = {(canid_t)o->rx, (uint32_t)i};
    struct rx ans;
    int r = await_pair(fd, t0 + (uint64_t)o->timeout_ms * 1000000u, is_echo, &w, &own_ns, &ans);
    err = r < 0;
    if (r == 1) {
      s.bus[s.n] = ans.bus_ns - own_ns;
      s.user[s.n++] = ans.user_ns - t0;
    }
  }
  printf("sil-bench echo: sent=%ld answered=%zu lost=%ld rx_overflow=%u", o->count, s.n,
         o->count - (long)s.n, g_overflow);
  print_stats("bus", s.bus, s.n);
  print_stats("user", s.user, s.n);
  printf("\n");
  samples_free(&s);
  (void)close(fd);
  return (err || s.n == 0) ? 1 : 0;
}

/* --- command ---------------------------------------------------------------------- */

/* What the node said besides its answers: counters and tick times. */
struct node_seen {
  long node;
  int have_counters, have_hb;
  uint32_t missed0, missed1;
  uint8_t cmd_seq_echo;
  uint32_t tick_stats_max, port_tick_max;
  uint64_t *tick_ns; /* Timing.TickCycles, ns in the Linux port */
  size_t n_tick, cap_tick;
  long faults;
  unsigned last_fault;
};

/* Account for a node frame that is not an answer. */
static void node_frame(struct node_seen *ns, const struct rx *r) {
  uint32_t id = r->f.can_id & CMD_MASK;
  if (id == (SPARKY_CAN_COUNTERS_FRAME_ID & CMD_MASK)) {
    struct sparky_can_counters_t c;
    if (sparky_can_counters_unpack(&c, r->f.data, 8) != 0)
      return;
    if (!ns->have_counters)
      ns->missed0 = c.missed_ticks;
    ns->missed1 = c.missed_ticks;
    ns->have_counters = 1;
  } else if (id == (SPARKY_CAN_HEARTBEAT_FRAME_ID & CMD_MASK)) {
    struct sparky_can_heartbeat_t h;
    if (sparky_can_heartbeat_unpack(&h, r->f.data, 8) != 0)
      return;
    ns->cmd_seq_echo = h.cmd_seq_echo;
    ns->have_hb = 1;
  } else if (id == (SPARKY_CAN_TIMING_FRAME_ID & CMD_MASK)) {
    struct sparky_can_timing_t t;
    if (sparky_can_timing_unpack(&t, r->f.data, 8) == 0 && ns->n_tick < ns->cap_tick)
      ns->tick_ns[ns->n_tick++] = t.tick_cycles;
  } else if (id == (SPARKY_CAN_TICK_STATS_FRAME_ID & CMD_MASK)) {
    struct sparky_can_tick_stats_t t;
    if (sparky_can_tick_stats_unpack(&t, r->f.data, 8) == 0) {
      ns->tick_stats_max = t.tick_cycles_max;
      ns->port_tick_max = t.port_tick_cycles_max;
    }
  } else if (id == (SPARKY_CAN_FAULT_FRAME_ID & CMD_MASK)) {
    struct sparky_can_fault_t f;
    if (sparky_can_fault_unpack(&f, r->f.data, 8) == 0 && f.active) {
      ns->faults++;
      ns->last_fault = f.code;
    }
  }
}

struct cmd_want {
  struct node_seen *ns;
  uint8_t seq;
  int16_t torque_raw;
  int16_t applied_raw;
};

static int is_torque_answer(const struct rx *r, void *arg) {
  struct cmd_want *w = arg;
  if ((r->f.can_id & CMD_MASK) != (SPARKY_CAN_TELEMETRY_TORQUE_FRAME_ID & CMD_MASK)) {
    node_frame(w->ns, r);
    return 0;
  }
  struct sparky_can_telemetry_torque_t t;
  if (sparky_can_telemetry_torque_unpack(&t, r->f.data, 8) != 0)
    return 0;
  if (t.cmd_seq_echo != w->seq || t.torque_requested != w->torque_raw)
    return 0;
  w->applied_raw = t.torque_applied;
  return 1;
}

/* One torque Command (Mode 1, a feasible push: theta 1.4 rad, phi 0, push,
 * forward; the torques sent, 2.00 .. 5.99 N*m, are feasible there with the
 * default parameters), or the idle Command (Mode 0). */
static int send_command(int fd, long node, unsigned mode, int16_t torque_raw, uint8_t seq) {
  struct sparky_can_command_t m;
  if (sparky_can_command_init(&m) != 0)
    return -1;
  m.mode = (uint8_t)mode;
  m.direction = 1;
  m.seq = seq;
  m.torque_setpoint = torque_raw;
  m.theta = sparky_can_command_theta_encode(1.4f);
  m.phi = sparky_can_command_phi_encode(0.0f);
  struct can_frame f;
  memset(&f, 0, sizeof f);
  f.can_id = node_id(node, SPARKY_CAN_COMMAND_FRAME_ID);
  f.len = 8;
  if (sparky_can_command_pack(f.data, &m, 8) != 8) {
    fprintf(stderr, "sil-bench: cannot pack a Command\n");
    return -1;
  }
  return vt_send(fd, &f);
}

/* Read node frames (not answers) for up to ms, or until cond holds. */
static int read_node(int fd, struct node_seen *ns, long ms, const int *cond) {
  uint64_t end = vt_now_ns() + (uint64_t)ms * 1000000u;
  for (uint64_t now; (now = vt_now_ns()) < end && !(cond != NULL && *cond);) {
    struct rx r;
    int got = recv_stamped(fd, (int)((end - now) / 1000000u) + 1, &r);
    if (got < 0)
      return -1;
    if (got == 1 && !r.own)
      node_frame(ns, &r);
  }
  return 0;
}

static int open_command_socket(const struct opts *o) {
  const canid_t ids[] = {node_id(o->node, SPARKY_CAN_COMMAND_FRAME_ID),
                         node_id(o->node, SPARKY_CAN_TELEMETRY_TORQUE_FRAME_ID),
                         node_id(o->node, SPARKY_CAN_HEARTBEAT_FRAME_ID),
                         node_id(o->node, SPARKY_CAN_COUNTERS_FRAME_ID),
                         node_id(o->node, SPARKY_CAN_TIMING_FRAME_ID),
                         node_id(o->node, SPARKY_CAN_TICK_STATS_FRAME_ID),
                         node_id(o->node, SPARKY_CAN_FAULT_FRAME_ID)};
  return open_stamped(o->iface, ids, sizeof ids / sizeof ids[0], 1);
}

/* The Commands, one outstanding; the samples into s, the torques applied
 * other than requested into *clamped, the last Seq sent into *last_seq.
 * 0, or -1 on a socket error. */
static int command_run(int fd, const struct opts *o, struct node_seen *ns, struct samples *s,
                       long *clamped, uint8_t *last_seq) {
  uint8_t seq = ns->cmd_seq_echo;
  uint64_t next = vt_now_ns();
  for (long i = 0; i < o->count && !g_stop; i++) {
    seq = (uint8_t)(seq + 1u);
    *last_seq = seq;
    vt_sleep_until(next);
    struct cmd_want w = {ns, seq, (int16_t)(200 + i % 400), 0};
    uint64_t t0 = vt_now_ns(), own_ns = 0;
    if (send_command(fd, o->node, 1, w.torque_raw, seq) != 0)
      return -1;
    struct rx ans;
    int r = await_pair(fd, t0 + (uint64_t)o->timeout_ms * 1000000u, is_torque_answer, &w, &own_ns,
                       &ans);
    if (r < 0)
      return -1;
    if (r == 1) {
      s->bus[s->n] = ans.bus_ns - own_ns;
      s->user[s->n++] = ans.user_ns - t0;
      *clamped += w.applied_raw != w.torque_raw;
    }
    /* From the send: P plus a random part of a 1 ms tick, so that the
     * Commands meet the node's tick at every phase. */
    next = t0 + (uint64_t)o->period_us * 1000u + (uint64_t)(random() % 1000) * 1000u;
  }
  return 0;
}

static int cmd_command(const struct opts *o) {
  if (o->node <= 0 || o->count <= 0) {
    fprintf(stderr, "sil-bench command: --iface, --node and --count are required\n");
    return 2;
  }
  int fd = open_command_socket(o);
  struct samples s;
  struct node_seen ns;
  memset(&ns, 0, sizeof ns);
  ns.node = o->node;
  ns.cap_tick = 100000;
  ns.tick_ns = calloc(ns.cap_tick, sizeof *ns.tick_ns);
  if (fd < 0 || ns.tick_ns == NULL || samples_alloc(&s, o->count) != 0) {
    if (fd >= 0)
      (void)close(fd);
    free(ns.tick_ns);
    return 1;
  }
  srandom((unsigned)vt_now_ns());
  long clamped = 0;
  int err = read_node(fd, &ns, 2000, &ns.have_counters) != 0;
  if (!err && (!ns.have_counters || !ns.have_hb)) {
    fprintf(stderr, "sil-bench command: no Heartbeat group from node %ld in 2 s\n", o->node);
    err = 1;
  }
  uint32_t missed_start = ns.missed1;
  uint8_t seq = ns.cmd_seq_echo;
  err = err || command_run(fd, o, &ns, &s, &clamped, &seq) != 0;
  uint32_t missed_end = ns.missed1;
  /* End the session; the Counters of a heartbeat group after it. */
  err = err || send_command(fd, o->node, 0, 0, (uint8_t)(seq + 1u)) != 0;
  ns.have_counters = 0;
  err = err || read_node(fd, &ns, 300, &ns.have_counters) != 0;
  printf("sil-bench command: sent=%ld answered=%zu lost=%ld applied_not_requested=%ld faults=%ld "
         "last_fault=%u missed_ticks_during=%lu node_missed_ticks_total=%lu tick_max_us=%.1f "
         "port_tick_max_us=%.1f rx_overflow=%u",
         o->count, s.n, o->count - (long)s.n, clamped, ns.faults, ns.last_fault,
         (unsigned long)(missed_end - missed_start), (unsigned long)ns.missed1,
         (double)ns.tick_stats_max / 1e3, (double)ns.port_tick_max / 1e3, g_overflow);
  print_stats("bus", s.bus, s.n);
  print_stats("user", s.user, s.n);
  print_stats("tick", ns.tick_ns, ns.n_tick);
  printf("\n");
  samples_free(&s);
  free(ns.tick_ns);
  (void)close(fd);
  return (err || s.n == 0) ? 1 : 0;
}

/* --- loop ------------------------------------------------------------------------- */

struct gaps {
  uint64_t last_ns, max_ns;
  long over_stale; /* gaps longer than the node's stale bound */
};

static void gap(struct gaps *g, uint64_t t, uint64_t stale_ns, int counting) {
  if (counting && g->last_ns != 0) {
    uint64_t d = t - g->last_ns;
    g->max_ns = d > g->max_ns ? d : g->max_ns;
    g->over_stale += d > stale_ns;
  }
  g->last_ns = t;
}

struct loop {
  uint64_t t0_ns;       /* bus time of the first frame seen */
  uint64_t imu_ns[256]; /* bus time of SensorImu by ImuSeq, 0 once answered */
  uint64_t *lat;        /* sample to torque, ns */
  size_t n, cap;
  int state;              /* the node's in its last DriveTorque, -1 before */
  long drives, not_fresh; /* DriveTorques while ACTIVE; of those, not both parts fresh */
  struct gaps drive_gap, imu_gap;
  int have_counters;
  uint32_t missed0, missed1;
  char notes[MAX_NOTES][48];
  int n_notes;
};

static void note(struct loop *L, uint64_t t, const char *what, unsigned a, unsigned b) {
  if (L->n_notes < MAX_NOTES) {
    (void)snprintf(L->notes[L->n_notes++], sizeof L->notes[0], "%s%u:%u@%.3f", what, a, b,
                   (double)(t - L->t0_ns) / 1e9);
  }
}

static void loop_drive(struct loop *L, const struct rx *r, uint64_t stale_ns) {
  struct sparky_can_drive_torque_t d;
  if (sparky_can_drive_torque_unpack(&d, r->f.data, 8) != 0)
    return;
  if ((int)d.state != L->state)
    note(L, r->bus_ns, "state", L->state < 0 ? 9u : (unsigned)L->state, d.state);
  L->state = d.state;
  int active = d.state == STATE_ACTIVE;
  gap(&L->drive_gap, r->bus_ns, stale_ns, active);
  if (!active)
    return;
  L->drives++;
  L->not_fresh += d.sensors_fresh != 3u;
  uint64_t t_imu = L->imu_ns[d.imu_seq_echo];
  if (t_imu != 0 && r->bus_ns >= t_imu && L->n < L->cap)
    L->lat[L->n++] = r->bus_ns - t_imu;
  L->imu_ns[d.imu_seq_echo] = 0;
}

static void loop_frame(struct loop *L, const struct rx *r, uint64_t stale_ns) {
  if (L->t0_ns == 0)
    L->t0_ns = r->bus_ns;
  uint32_t id = r->f.can_id & CMD_MASK;
  if (id == (SPARKY_CAN_SENSOR_IMU_FRAME_ID & CMD_MASK)) {
    struct sparky_can_sensor_imu_t m;
    if (sparky_can_sensor_imu_unpack(&m, r->f.data, 8) != 0)
      return;
    L->imu_ns[m.imu_seq] = r->bus_ns;
    gap(&L->imu_gap, r->bus_ns, stale_ns, L->state == (int)STATE_ACTIVE);
  } else if (id == (SPARKY_CAN_DRIVE_TORQUE_FRAME_ID & CMD_MASK)) {
    loop_drive(L, r, stale_ns);
  } else if (id == (SPARKY_CAN_FAULT_FRAME_ID & CMD_MASK)) {
    struct sparky_can_fault_t f;
    if (sparky_can_fault_unpack(&f, r->f.data, 8) == 0)
      note(L, r->bus_ns, f.active ? "fault" : "cleared", f.code, (unsigned)(f.detail >> 16));
  } else if (id == (SPARKY_CAN_COUNTERS_FRAME_ID & CMD_MASK)) {
    struct sparky_can_counters_t c;
    if (sparky_can_counters_unpack(&c, r->f.data, 8) != 0)
      return;
    if (!L->have_counters)
      L->missed0 = c.missed_ticks;
    L->missed1 = c.missed_ticks;
    L->have_counters = 1;
  }
}

static void loop_print(const struct loop *L, double secs) {
  printf("sil-bench loop: seconds=%.1f drive_active=%ld not_fresh=%ld node_missed_ticks=%lu "
         "node_missed_total=%lu drive_gap_max_ms=%.2f drive_gaps_over_stale=%ld "
         "imu_gap_max_ms=%.2f imu_gaps_over_stale=%ld rx_overflow=%u",
         secs, L->drives, L->not_fresh, (unsigned long)(L->missed1 - L->missed0),
         (unsigned long)L->missed1, (double)L->drive_gap.max_ns / 1e6, L->drive_gap.over_stale,
         (double)L->imu_gap.max_ns / 1e6, L->imu_gap.over_stale, g_overflow);
  uint64_t *lat = L->lat;
  print_stats("sample_to_torque", lat, L->n);
  printf(" notes=");
  for (int i = 0; i < L->n_notes; i++)
    printf("%s%s", i ? "," : "", L->notes[i]);
  printf("%s\n", L->n_notes ? "" : "none");
}

static int cmd_loop(const struct opts *o) {
  if (o->node <= 0 || o->duration_ms <= 0) {
    fprintf(stderr, "sil-bench loop: --iface, --node and --duration-ms are required\n");
    return 2;
  }
  const canid_t ids[] = {node_id(o->node, SPARKY_CAN_SENSOR_IMU_FRAME_ID),
                         node_id(o->node, SPARKY_CAN_DRIVE_TORQUE_FRAME_ID),
                         node_id(o->node, SPARKY_CAN_FAULT_FRAME_ID),
                         node_id(o->node, SPARKY_CAN_COUNTERS_FRAME_ID)};
  int fd = open_stamped(o->iface, ids, sizeof ids / sizeof ids[0], 0);
  static struct loop L;
  memset(&L, 0, sizeof L);
  L.state = -1;
  L.cap = (size_t)(o->duration_ms * 20 + 1000);
  L.lat = calloc(L.cap, sizeof *L.lat);
  if (fd < 0 || L.lat == NULL) {
    if (fd >= 0)
      (void)close(fd);
    free(L.lat);
    return 1;
  }
  /* The stale bound at the node's 1 kHz: 3 tick periods. */
  const uint64_t stale_ns = (uint64_t)STALE_TICKS * 1000000u;
  uint64_t t_start = vt_now_ns(), end = t_start + (uint64_t)o->duration_ms * 1000000u;
  int err = 0;
  for (uint64_t now; !g_stop && (now = vt_now_ns()) < end;) {
    struct rx r;
    int got = recv_stamped(fd, (int)((end - now) / 1000000u) + 1, &r);
    if (got < 0) {
      err = 1;
      break;
    }
    if (got == 1)
      loop_frame(&L, &r, stale_ns);
  }
  loop_print(&L, (double)(vt_now_ns() - t_start) / 1e9);
  free(L.lat);
  (void)close(fd);
  return (err || L.t0_ns == 0) ? 1 : 0;
}

/* --- main --------------------------------------------------------------------------- */

static void usage(FILE *f) {
  fprintf(f, "usage: sil-bench wakeup  [--period-us P] [--duration-ms D]\n"
             "       sil-bench echo    --iface IF --tx ID --rx ID --count N [--period-us P] "
             "[--timeout-ms T]\n"
             "       sil-bench command --iface IF --node N --count N [--period-us P] "
             "[--timeout-ms T]\n"
             "       sil-bench loop    --iface IF --node N --duration-ms D\n"
             "Timings of the vcan bench (make bench-sil); see the header of "
             "tests/vcan/sil_bench.c.\n"
             "Defaults: --period-us 1000, --timeout-ms 200, --duration-ms 10000.\n"
             "Exit status: 0 measured, 1 nothing measured or a runtime error, 2 usage error.\n");
}

/* 1 parsed, 0 bad (said), -1 --help. */
static int parse_opts(int argc, char **argv, struct opts *o) {
  static const struct option lo[] = {
      {"iface", required_argument, NULL, 'i'},
      {"tx", required_argument, NULL, 't'},
      {"rx", required_argument, NULL, 'r'},
      {"node", required_argument, NULL, 'n'},
      {"count", required_argument, NULL, 'c'},
      {"period-us", required_argument, NULL, 'p'},
      {"timeout-ms", required_argument, NULL, 'T'},
      {"duration-ms", required_argument, NULL, 'd'},
      {"help", no_argument, NULL, 'h'},
      {NULL, 0, NULL, 0},
  };
  *o = (struct opts){NULL, -1, -1, 0, 0, 1000, 200, 10000};
  int ch;
  optind = 1;
  while ((ch = getopt_long(argc, argv, "", lo, NULL)) != -1) {
    int ok = 1;
    switch (ch) {
    case 'i': o->iface = optarg; break;
    case 't': ok = vt_parse_id(optarg, &o->tx); break;
    case 'r': ok = vt_parse_id(optarg, &o->rx); break;
    case 'n': ok = vt_parse_long(optarg, 1, 63, &o->node); break;
    case 'c': ok = vt_parse_long(optarg, 1, 10000000L, &o->count); break;
    case 'p': ok = vt_parse_long(optarg, 100, 1000000L, &o->period_us); break;
    case 'T': ok = vt_parse_long(optarg, 1, 60000L, &o->timeout_ms); break;
    case 'd': ok = vt_parse_long(optarg, 1, 3600000L, &o->duration_ms); break;
    case 'h': return -1;
    default: return 0;
    }
    if (!ok) {
      fprintf(stderr, "sil-bench: bad value '%s'\n", optarg);
      return 0;
    }
  }
  if (optind != argc) {
    fprintf(stderr, "sil-bench: unexpected argument '%s'\n", argv[optind]);
    return 0;
  }
  return 1;
}

int main(int argc, char **argv) {
  if (argc >= 2 && (strcmp(argv[1], "--help") == 0 || strcmp(argv[1], "-h") == 0)) {
    usage(stdout);
    return 0;
  }
  if (argc < 2) {
    usage(stderr);
    return 2;
  }
  struct sigaction sa;
  memset(&sa, 0, sizeof sa);
  sa.sa_handler = on_signal;
  if (sigaction(SIGTERM, &sa, NULL) != 0 || sigaction(SIGINT, &sa, NULL) != 0) {
    perror("sil-bench: sigaction");
    return 1;
  }
  struct opts o;
  int pr = parse_opts(argc - 1, argv + 1, &o);
  if (pr <= 0) {
    usage(pr < 0 ? stdout : stderr);
    return pr < 0 ? 0 : 2;
  }
  static const struct {
    const char *name;
    int (*fn)(const struct opts *);
    int needs_iface;
  } cmds[] = {{"wakeup", cmd_wakeup, 0},
              {"echo", cmd_echo, 1},
              {"command", cmd_command, 1},
              {"loop", cmd_loop, 1}};
  for (size_t i = 0; i < sizeof cmds / sizeof cmds[0]; i++) {
    if (strcmp(argv[1], cmds[i].name) != 0)
      continue;
    if (cmds[i].needs_iface && o.iface == NULL) {
      fprintf(stderr, "sil-bench %s: --iface is required\n", cmds[i].name);
      usage(stderr);
      return 2;
    }
    return cmds[i].fn(&o);
  }
  fprintf(stderr, "sil-bench: unknown command '%s'\n", argv[1]);
  usage(stderr);
  return 2;
}
