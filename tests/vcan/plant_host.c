/* plant_host.c - the host of the vcan closed-loop tests (suite-plant.sh):
 * it streams velocity Commands (Command Mode 3, protocol 1.4) to a node, as
 * a robot's planner would, through the packing code generated from
 * data/sparky.dbc.
 *
 *   plant-host --iface IF --node N [--period-ms P] --phase V:MS [--phase V:MS ...]
 *              [--max-gap-ms G] [--sync [--sync-timeout-ms T]] [--estop-after-ms E]
 *
 * Each phase sends VelocitySetpoint V (m/s) every P ms (default 20) for MS
 * ms, on absolute deadlines; the phases follow each other in one session
 * (Seq +1 per Command, modulo 256).  Then it stops sending: the node's
 * watchdog takes over.  Prints one line per phase ("plant-host: phase K: V
 * m/s, N Commands over MS ms, largest gap G ms") and exits 0; 1 on a
 * socket error; 2 on a usage error; 3 when a gap between two Commands
 * exceeded --max-gap-ms (the machine stopped the host for longer than the
 * node's watchdog: the test's precondition did not hold).
 *
 * --sync: the bench's time instead of the wall clock (docs/protocol.md,
 * Sync): the host reads the Sync frames of the plant (the sync producer)
 * and its clock is TickCount x PeriodUs; a Command is due every P ms of
 * that time and the phases last MS ms of it; the gaps are measured on it
 * too.  --estop-after-ms E: E ms (of the clock in use) after the last
 * phase, an Estop to the node (a line says when).  The first Sync starts the clock (the first phase's first Command
 * goes out at once); a Command goes out after the Sync it is due at, so
 * the node takes it in its next tick.  No Sync for T ms of wall time
 * (default 5000) ends the run: exit 1, said. */
#define _GNU_SOURCE
#include <getopt.h>
#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "sparky_can.h"
#include "vcan_common.h"

#define MAX_PHASES 8
#define CMD_MASK 0x1Fu
#define NODE_SHIFT 5u
#define MODE_VELOCITY 3u

typedef struct phase {
  double v_mps;
  long ms;
} phase;

static int usage(void) {
  fprintf(stderr, "usage: plant-host --iface IF --node N [--period-ms P] --phase V:MS "
                  "[--phase V:MS ...] [--max-gap-ms G] [--sync [--sync-timeout-ms T]] "
                  "[--estop-after-ms E]\n");
  return 2;
}

/* The bench's clock (--sync): the time of the newest Sync, in ns. */
typedef struct bench_clock {
  int fd;
  long timeout_ms;
  int started;
  uint64_t t_ns;
} bench_clock;

/* Wait for the next Sync: 0 with c->t_ns its time, -1 (said). */
static int next_sync(bench_clock *c) {
  for (;;) {
    struct can_frame f;
    const int r = vt_recv(c->fd, &f, (int)c->timeout_ms, NULL);
    if (r == 0) {
      fprintf(stderr, "plant-host: --sync: no Sync for %ld ms (the plant stopped?)\n",
              c->timeout_ms);
      return -1;
    }
    if (r < 0)
      return -1;
    struct sparky_can_sync_t sy;
    if (f.can_dlc != 8 || sparky_can_sync_unpack(&sy, f.data, 8) != 0)
      continue;
    c->t_ns = (uint64_t)sy.tick_count * sy.period_us * 1000u;
    c->started = 1;
    return 0;
  }
}

/* Until the bench's clock reaches due_ns: 0, or -1 (said). */
static int bench_until(bench_clock *c, uint64_t due_ns) {
  while (!c->started || c->t_ns < due_ns)
    if (next_sync(c) != 0)
      return -1;
  return 0;
}

static int parse_phase(const char *s, phase *p) {
  char *end = NULL;
  p->v_mps = strtod(s, &end);
  if (end == s || *end != ':' || !(fabs(p->v_mps) <= 5.0))
    return 0;
  return vt_parse_long(end + 1, 1, 600000, &p->ms);
}

/* One velocity Command. */
static int send_velocity(int fd, long node, double v_mps, uint8_t seq) {
  struct sparky_can_command_t c;
  memset(&c, 0, sizeof c);
  c.mode = MODE_VELOCITY;
  c.seq = seq;
  c.velocity_setpoint = (int16_t)lround(v_mps * 1000.0);
  struct can_frame f;
  memset(&f, 0, sizeof f);
  f.can_id = ((canid_t)node << NODE_SHIFT) | (SPARKY_CAN_COMMAND_FRAME_ID & CMD_MASK);
  f.can_dlc = 8;
  if (sparky_can_command_pack(f.data, &c, 8) != 8) {
    fprintf(stderr, "plant-host: cannot pack a Command\n");
    return -1;
  }
  return vt_send(fd, &f);
}

int main(int argc, char **argv) {
  const char *iface = NULL;
  long node = 0, period_ms = 20, max_gap_ms = 0, sync_timeout_ms = 5000, estop_ms = -1;
  int sync = 0, sync_timeout_given = 0;
  phase ph[MAX_PHASES];
  int nph = 0;
  static const struct option opts[] = {{"iface", 1, NULL, 'i'},
                                       {"node", 1, NULL, 'n'},
                                       {"period-ms", 1, NULL, 'p'},
                                       {"phase", 1, NULL, 'v'},
                                       {"max-gap-ms", 1, NULL, 'g'},
                                       {"sync", 0, NULL, 's'},
                                       {"sync-timeout-ms", 1, NULL, 't'},
                                       {"estop-after-ms", 1, NULL, 'e'},
                                       {NULL, 0, NULL, 0}};
  int ch;
  while ((ch = getopt_long(argc, argv, "", opts, NULL)) != -1) {
    int ok = 1;
    switch (ch) {
    case 'i': iface = optarg; break;
    case 'n': ok = vt_parse_long(optarg, 1, 63, &node); break;
    case 'p': ok = vt_parse_long(optarg, 1, 10000, &period_ms); break;
    case 'g': ok = vt_parse_long(optarg, 1, 600000, &max_gap_ms); break;
    case 'v': ok = nph < MAX_PHASES && parse_phase(optarg, &ph[nph++]); break;
    case 's': sync = 1; break;
    case 'e': ok = vt_parse_long(optarg, 0, 600000, &estop_ms); break;
    case 't':
      sync_timeout_given = 1;
      ok = vt_parse_long(optarg, 1, 600000, &sync_timeout_ms);
      break;
    default: ok = 0;
    }
    if (!ok)
      return usage();
  }
  if (iface == NULL || node == 0 || nph == 0 || optind != argc || (sync_timeout_given && !sync))
    return usage();
  const int fd = vt_open_filters(iface, NULL, 0); /* sends only */
  if (fd < 0)
    return 1;
  bench_clock bc = {-1, sync_timeout_ms, 0, 0};
  if (sync) {
    bc.fd = vt_open(iface, SPARKY_CAN_SYNC_FRAME_ID, CAN_SFF_MASK | CAN_EFF_FLAG | CAN_RTR_FLAG);
    if (bc.fd < 0 || next_sync(&bc) != 0)
      return 1;
  }
  const uint64_t period_ns = (uint64_t)period_ms * 1000000u;
  uint64_t due = sync ? bc.t_ns : vt_now_ns(), last = 0, gap_max = 0;
  uint8_t seq = 1;
  for (int k = 0; k < nph; ++k) {
    const uint64_t end = due + (uint64_t)ph[k].ms * 1000000u;
    long sent = 0;
    for (; due < end; due += period_ns) {
      uint64_t now;
      if (sync) {
        if (bench_until(&bc, due) != 0)
          return 1;
        now = bc.t_ns;
      } else {
        vt_sleep_until(due);
        now = vt_now_ns();
      }
      if (now > due + 8u * period_ns)
        due = now; /* stopped for long: skip the slots missed, send no burst */
      if (last != 0 && now - last > gap_max)
        gap_max = now - last;
      last = now;
      if (send_velocity(fd, node, ph[k].v_mps, seq++) != 0)
        return 1;
      sent++;
    }
    printf("plant-host: phase %d: %g m/s, %ld Commands over %ld ms, largest gap so far %.1f ms\n",
           k + 1, ph[k].v_mps, sent, ph[k].ms, (double)gap_max * 1e-6);
  }
  if (estop_ms >= 0) {
    const uint64_t at = due + (uint64_t)estop_ms * 1000000u;
    if (sync) {
      if (bench_until(&bc, at) != 0)
        return 1;
    } else {
      vt_sleep_until(at);
    }
    struct can_frame f;
    memset(&f, 0, sizeof f);
    f.can_id = ((canid_t)node << NODE_SHIFT) | (SPARKY_CAN_ESTOP_FRAME_ID & CMD_MASK);
    f.can_dlc = 8;
    if (vt_send(fd, &f) != 0)
      return 1;
    printf("plant-host: Estop sent %ld ms after the last phase%s\n", estop_ms,
           sync ? " (the bench's time)" : "");
  }
  if (max_gap_ms > 0 && gap_max > (uint64_t)max_gap_ms * 1000000u) {
    printf("plant-host: starved: a gap of %.1f ms between Commands (more than %ld ms)\n",
           (double)gap_max * 1e-6, max_gap_ms);
    return 3;
  }
  return 0;
}
