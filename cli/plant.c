/* plant.c - see plant.h. */
#include "plant.h"

#include <errno.h>
#include <linux/can.h>
#include <linux/can/raw.h>
#include <math.h>
#include <string.h>
#include <sys/socket.h>
#include <time.h>

#include "../firmware/core/fw_core.h"
#include "../firmware/proto/sparky_can.h"
#include "can/can_util.h"
#include "cli.h"
#include "sim_closed.h"

/* ParamGet id of tick_hz (docs/protocol.md, Parameters). */
#define PARAM_TICK_HZ 38u
#define RATE_MAX_HZ 10000.0

static const char *const state_names[PLANT_STATES] = {"boot", "idle", "active", "fault", "estop"};

static int64_t mono_ns(void) {
  struct timespec ts;
  (void)clock_gettime(CLOCK_MONOTONIC, &ts); /* CLOCK_MONOTONIC always exists on Linux */
  return (int64_t)ts.tv_sec * 1000000000 + ts.tv_nsec;
}

/* Sleep until CLOCK_MONOTONIC reaches t_ns (at once when it has). */
static void sleep_until(int64_t t_ns) {
  const struct timespec ts = {(time_t)(t_ns / 1000000000), (long)(t_ns % 1000000000)};
  while (clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &ts, NULL) == EINTR) {
  }
}

typedef struct reply_match {
  uint8_t token;
} reply_match;

static int is_tick_reply(const can_msg *m, void *arg) {
  const reply_match *q = arg;
  struct sparky_can_param_reply_t r;
  return sparky_can_param_reply_unpack(&r, m->data, 8) == 0 && r.param_id == PARAM_TICK_HZ &&
         r.token == q->token;
}

/* The node's tick_hz by ParamGet.  0, or -1 (said). */
static int ask_rate(int fd, long node, double timeout_s, double *rate_Hz) {
  const struct sparky_can_param_get_t g = {PARAM_TICK_HZ, can_token_now()};
  uint8_t d[8] = {0};
  if (sparky_can_param_get_pack(d, &g, 8) != 8) {
    cli_error("plant: internal error: cannot pack ParamGet");
    return -1;
  }
  const can_msg q = can_frame(node, SPARKY_CAN_PARAM_GET_FRAME_ID, d);
  reply_match mt = {g.token};
  can_msg r;
  if (can_sock_send(fd, &q) != 0)
    return -1;
  const int w = can_wait_for(fd, FW_FRAME_ID((uint32_t)node, SPARKY_CAN_PARAM_REPLY_FRAME_ID),
                             is_tick_reply, &mt, can_mono_s() + timeout_s, &r);
  if (w <= 0) {
    if (w == 0)
      cli_error("plant: node %ld did not answer ParamGet tick_hz within %g s (is sparky-fw "
                "running with --node %ld? or give --rate)",
                node, timeout_s, node);
    return -1;
  }
  struct sparky_can_param_reply_t pr;
  (void)sparky_can_param_reply_unpack(&pr, r.data, 8); /* matched above */
  if (pr.status != 0 || !((double)pr.value >= 1.0 && (double)pr.value <= RATE_MAX_HZ)) {
    cli_error("plant: node %ld answered ParamGet tick_hz with status %u, value %g: not a tick "
              "rate in 1 .. %g Hz",
              node, (unsigned)pr.status, (double)pr.value, RATE_MAX_HZ);
    return -1;
  }
  *rate_Hz = (double)pr.value;
  return 0;
}

/* Receive the node's DriveTorque id only, its extended and remote frames
 * included (rejected when they come). */
static int filter_drive(int fd, long node) {
  struct can_filter f;
  f.can_id = FW_FRAME_ID((uint32_t)node, SPARKY_CAN_DRIVE_TORQUE_FRAME_ID);
  f.can_mask = CAN_SFF_MASK;
  if (setsockopt(fd, SOL_CAN_RAW, CAN_RAW_FILTER, &f, sizeof f) != 0) {
    cli_error("plant: setsockopt(CAN_RAW_FILTER): %s", strerror(errno));
    return -1;
  }
  return 0;
}

/* Drop what reached the socket before the filter was set. */
static void drain_all(int fd) {
  can_msg m;
  for (int i = 0; i < 4096 && can_sock_recv(fd, &m, 0.0) == 1; ++i) {
  }
}

int plant_bus_open(plant_bus *b, const char *iface, long node, double rate_Hz, double timeout_s,
                   int quiet) {
  memset(b, 0, sizeof *b);
  b->fd = -1;
  b->node = node;
  b->quiet = quiet;
  b->state = -1;
  b->fall_rad = SIM_CLOSED_FALL_RAD;
  const int fd = can_sock_open(iface, 0);
  if (fd < 0)
    return -1;
  b->fd = fd;
  if (rate_Hz > 0.0)
    b->rate_Hz = rate_Hz;
  else if (ask_rate(fd, node, timeout_s, &b->rate_Hz) != 0) {
    plant_bus_close(b);
    return -1;
  }
  if (filter_drive(fd, node) != 0) {
    plant_bus_close(b);
    return -1;
  }
  drain_all(fd);
  return 0;
}

void plant_bus_close(plant_bus *b) {
  if (b->fd >= 0)
    can_sock_close(b->fd);
  b->fd = -1;
}

/* The applied torque's sample age in ticks, from the echo of the sample's
 * time (the plant's clock, modulo 2^24 us) at the tick at now_us. */
static void count_age(plant_bus *b, const plant_drive *d, uint32_t now_us) {
  if ((d->sensors_fresh & 1u) == 0u)
    return; /* no IMU sample in force: the echo says nothing */
  const uint32_t age_us = (now_us - d->sample_echo_us) & 0xFFFFFFu;
  const long ticks = lround((double)age_us * b->rate_Hz * 1e-6);
  b->n.age[ticks < PLANT_AGE_BINS - 1 ? ticks : PLANT_AGE_BINS - 1]++;
}

/* One accepted DriveTorque at time t_s (the tick that read it). */
static void take_drive(plant_bus *b, const plant_drive *d, double t_s) {
  b->n.drive_in++;
  b->n.by_state[d->state]++;
  b->n.nonzero_state[d->state] += d->torque_Nm != 0.0;
  if (d->state != b->state && !b->quiet)
    fprintf(stderr,
            CLI_PROG ": plant: %s = %.4f s: node %ld %s -> %s, DriveTorque %.2f N*m (before: %.2f "
                     "N*m)\n",
            b->started ? "t" : "holding, t_hold", t_s, b->node,
            b->state < 0 ? "(none)" : state_names[b->state], state_names[d->state], d->torque_Nm,
            b->torque_Nm);
  b->state = d->state;
}

/* Read the DriveTorques that came: the newest into *d.  1 when one came,
 * 0 when none, -1 on a socket error (said in err). */
static int read_drives(plant_bus *b, double t_s, plant_drive *d, char *err, size_t errlen) {
  int got = 0;
  for (int i = 0; i < PLANT_RX_MAX; ++i) {
    can_msg m;
    const int r = can_sock_recv(b->fd, &m, 0.0);
    if (r == 0 || r == -2)
      break;
    if (r < 0) {
      snprintf(err, errlen, "t = %.6g s: the bus failed (see above)", t_s);
      return -1;
    }
    plant_drive one;
    const plant_reject why = plant_unpack_drive(m.ext, m.rtr, m.err, m.dlc, m.data, &one);
    if (why != PLANT_REJ_NONE) {
      b->n.rejects[why]++;
      continue;
    }
    take_drive(b, &one, t_s);
    *d = one;
    got = 1;
  }
  return got;
}

/* The torque to hold from this tick on (plant.h, step 3). */
static void hold_torque(plant_bus *b, int got, const plant_drive *d, uint32_t now_us) {
  if (got) {
    b->torque_Nm = d->torque_Nm;
    b->have_drive = 1;
    b->since_drive = 0;
    count_age(b, d, now_us);
    return;
  }
  if (!b->have_drive)
    return; /* 0 N*m until the first DriveTorque */
  b->since_drive++;
  if (b->since_drive <= PLANT_HOLD_TICKS) {
    b->n.held++;
    return;
  }
  b->n.lost_times += b->since_drive == PLANT_HOLD_TICKS + 1;
  b->n.lost++;
  b->torque_Nm = 0.0;
}

/* The board's sample of state x at now_us (the next sequence number). */
static plant_sample make_sample(plant_bus *b, const sparky_full_state *x, uint32_t now_us) {
  const double r1_m = b->r1_m;
  const plant_sample s = {(double)x->phi_rad,
                          (double)x->phi_dot_radps,
                          r1_m * (double)x->psi_rad,
                          r1_m * (double)x->psi_dot_radps,
                          b->seq++,
                          now_us};
  return s;
}

/* Send sample s: SensorImu when imu, SensorWheel when wheel.  0, or -1 (said). */
static int send_frames(plant_bus *b, const plant_sample *s, int imu, int wheel) {
  uint8_t di[8], dw[8];
  const int bad = plant_pack_sensors(s, di, dw);
  if (bad < 0) {
    cli_error("plant: internal error: cannot pack the sensor frames");
    return -1;
  }
  b->n.bad_samples += bad != 0;
  const can_msg mi = can_frame(b->node, SPARKY_CAN_SENSOR_IMU_FRAME_ID, di);
  const can_msg mw = can_frame(b->node, SPARKY_CAN_SENSOR_WHEEL_FRAME_ID, dw);
  if ((imu && can_sock_send(b->fd, &mi) != 0) || (wheel && can_sock_send(b->fd, &mw) != 0))
    return -1;
  b->n.frames_out += imu + wheel;
  return 0;
}

/* Send the board's samples of state x (step 4).  0, or -1 (said). */
static int send_samples(plant_bus *b, const sparky_full_state *x, uint32_t now_us) {
  const plant_sample s = make_sample(b, x, now_us);
  if (send_frames(b, &s, 1, 1) != 0)
    return -1;
  const int64_t now_ns = mono_ns();
  if (b->sent_ns != 0)
    b->n.max_gap_s = fmax(b->n.max_gap_s, (double)(now_ns - b->sent_ns) * 1e-9);
  b->sent_ns = now_ns;
  return 0;
}

/* plant.h's hold, at the second tick smp: it is released in the tick
 * after the one that saw ACTIVE.  0, or -1 with the reason in err. */
static int hold(plant_bus *b, const sim_full_sample *smp, char *err, size_t errlen) {
  const sparky_full_state *x = smp->x;
  const int64_t period_ns = (int64_t)llround(1e9 / b->rate_Hz);
  const int64_t start_ns = mono_ns();
  for (int64_t due_ns = start_ns;; due_ns += period_ns) {
    sleep_until(due_ns);
    const int64_t now_ns = mono_ns();
    if (now_ns - due_ns > period_ns)
      due_ns = now_ns; /* stopped for longer than a tick: the held pose, no burst */
    const double t_s = (double)(due_ns - start_ns) * 1e-9;
    plant_drive d;
    if (read_drives(b, t_s, &d, err, errlen) < 0 ||
        send_samples(b, x, (uint32_t)((due_ns / 1000) & 0xFFFFFF)) != 0) {
      snprintf(err, errlen, "holding the robot: the bus failed (see above)");
      return -1;
    }
    b->n.hold_ticks++;
    if (b->state == FW_STATE_ACTIVE) {
      b->origin_ns = due_ns + period_ns - (int64_t)llround(smp->t_s * 1e9);
      b->done_ns = due_ns;
      b->started = 1;
      return 0;
    }
    if (t_s >= b->hold_s) {
      snprintf(err, errlen,
               "--hold: node %ld did not go active within %g s (its state: %s); the robot was "
               "never released",
               b->node, b->hold_s, b->state < 0 ? "no DriveTorque" : state_names[b->state]);
      return -1;
    }
  }
}

/* ---- lockstep (plant.h, LOCKSTEP) ---------------------------------------- */

/* A uniform deviate in [0, 1) (xorshift64*). */
static double draw01(uint64_t *r) {
  *r ^= *r >> 12;
  *r ^= *r << 25;
  *r ^= *r >> 27;
  return (double)((*r * 2685821657736338717ull) >> 11) / 9007199254740992.0;
}

/* The tick's period in us, and the bench's clock at the next Sync. */
static uint32_t period_us(const plant_bus *b) { return (uint32_t)lround(1e6 / b->rate_Hz); }
static uint32_t bench_us(const plant_bus *b) {
  return (uint32_t)(((uint64_t)b->tick_count * period_us(b)) & 0xFFFFFFu);
}

/* A part's frame of a sample: kept, or dropped (drop_p; counted). */
static int keep_part(plant_bus *b, long *dropped) {
  if (b->drop_p > 0.0 && draw01(&b->rng) < b->drop_p) {
    (*dropped)++;
    return 0;
  }
  return 1;
}

/* A part's frame arrived at tick k: the longest run of ticks without one. */
static void part_arrived(plant_bus *b, long *last_tick, long k) {
  const long gap = k - *last_tick;
  b->n.longest_gap_ticks = gap > b->n.longest_gap_ticks ? gap : b->n.longest_gap_ticks;
  *last_tick = k;
}

/* The tick's samples of x, then Sync.  Each sample draws its delay in
 * ticks (0 .. jitter_ticks) and whether each part's frame is lost; at
 * tick k the frames of the samples due at k go out, oldest first (the
 * node keeps the newest).  0, or -1 (said). */
static int send_tick(plant_bus *b, const sparky_full_state *x) {
  const long k = (long)b->tick_count;
  memmove(b->past + 1, b->past, PLANT_JITTER_MAX_TICKS * sizeof b->past[0]);
  plant_pending *q = &b->past[0];
  q->s = make_sample(b, x, bench_us(b));
  q->due = k;
  if (b->jitter_ticks > 0)
    q->due += (long)(draw01(&b->rng) * (double)(b->jitter_ticks + 1));
  q->imu = keep_part(b, &b->n.dropped_imu);
  q->wheel = keep_part(b, &b->n.dropped_wheel);
  b->n.delayed[q->due - k]++;
  b->npast += b->npast <= PLANT_JITTER_MAX_TICKS;
  for (long i = b->npast - 1; i >= 0; --i) {
    const plant_pending *p = &b->past[i];
    if (p->due != k)
      continue;
    if (p->imu)
      part_arrived(b, &b->last_imu_tick, k);
    if (p->wheel)
      part_arrived(b, &b->last_wheel_tick, k);
    if ((p->imu || p->wheel) && send_frames(b, &p->s, p->imu, p->wheel) != 0)
      return -1;
  }
  const struct sparky_can_sync_t sy = {b->tick_count, period_us(b)};
  can_msg m;
  memset(&m, 0, sizeof m);
  m.id = SPARKY_CAN_SYNC_FRAME_ID;
  m.dlc = 8;
  if (sparky_can_sync_pack(m.data, &sy, 8) != 8) {
    cli_error("plant: internal error: cannot pack Sync");
    return -1;
  }
  if (can_sock_send(b->fd, &m) != 0)
    return -1;
  b->tick_count++;
  return 0;
}

/* Wait for the tick's DriveTorque: 1 with it in *d, 0 on the timeout, -1
 * on a socket error (said in err). */
static int wait_drive(plant_bus *b, double t_s, plant_drive *d, char *err, size_t errlen) {
  const int64_t t0 = mono_ns();
  const int64_t end = t0 + (int64_t)llround(b->lockstep_timeout_s * 1e9);
  int got = 0;
  for (int64_t now = t0; !got && now < end; now = mono_ns()) {
    can_msg m;
    const int r = can_sock_recv(b->fd, &m, (double)(end - now) * 1e-9);
    if (r == 0)
      break;
    if (r == -2)
      continue;
    if (r < 0) {
      snprintf(err, errlen, "t = %.6g s: the bus failed (see above)", t_s);
      return -1;
    }
    const plant_reject why = plant_unpack_drive(m.ext, m.rtr, m.err, m.dlc, m.data, d);
    if (why != PLANT_REJ_NONE) {
      b->n.rejects[why]++;
      continue;
    }
    take_drive(b, d, t_s);
    got = 1;
  }
  const double w = (double)(mono_ns() - t0) * 1e-9;
  b->n.wait_s += w;
  b->n.max_wait_s = fmax(b->n.max_wait_s, w);
  return got;
}

/* One lockstep tick of state x: 1 a DriveTorque came (in *d), 0 it did
 * not (counted), -1 the run ends (err). */
static int lockstep_tick(plant_bus *b, const sparky_full_state *x, double t_s, plant_drive *d,
                         char *err, size_t errlen) {
  plant_drive stale;
  const long before = b->n.drive_in;
  if (read_drives(b, t_s, &stale, err, errlen) < 0)
    return -1;
  b->n.stale_drives += b->n.drive_in - before;
  b->n.drive_in = before;
  if (send_tick(b, x) != 0) {
    snprintf(err, errlen, "t = %.6g s: sending the tick's frames failed (see above)", t_s);
    return -1;
  }
  const int got = wait_drive(b, t_s, d, err, errlen);
  if (got < 0)
    return -1;
  if (got) {
    b->timeouts_in_row = 0;
    return 1;
  }
  b->n.drive_timeouts++;
  if (b->n.drive_timeouts == 1)
    cli_error("plant: warning: --lockstep: t = %.6g s: no DriveTorque from node %ld within %g s of "
              "Sync %lu (counted: drive_timeouts in the summary)",
              t_s, b->node, b->lockstep_timeout_s, (unsigned long)(b->tick_count - 1u));
  if (++b->timeouts_in_row > PLANT_HOLD_TICKS) {
    snprintf(err, errlen,
             "t = %.6g s: --lockstep: no DriveTorque from node %ld for %ld Syncs in a row (%g s "
             "each): the node does not tick on Syncs (sparky-fw --tick sync?)",
             t_s, b->node, b->timeouts_in_row, b->lockstep_timeout_s);
    return -1;
  }
  return 0;
}

/* The hold in lockstep: a Sync per held tick until the node goes active
 * (at most hold_s of wall time).  0, or -1 with the reason in err. */
static int lockstep_hold(plant_bus *b, const sim_full_sample *smp, char *err, size_t errlen) {
  const int64_t start_ns = mono_ns();
  for (;;) {
    plant_drive d;
    if (lockstep_tick(b, smp->x, 0.0, &d, err, errlen) < 0)
      return -1;
    b->n.hold_ticks++;
    if (b->state == FW_STATE_ACTIVE)
      return 0;
    if ((double)(mono_ns() - start_ns) * 1e-9 >= b->hold_s) {
      snprintf(err, errlen,
               "--hold: node %ld did not go active within %g s (its state: %s); the robot was "
               "never released",
               b->node, b->hold_s, b->state < 0 ? "no DriveTorque" : state_names[b->state]);
      return -1;
    }
  }
}

/* The fall check of step 5: 0, or -1 with the reason in err. */
static int check_fall(plant_bus *b, const sim_full_sample *s, char *err, size_t errlen) {
  if (fabs((double)s->x->phi_rad) <= b->fall_rad)
    return 0;
  b->fell = 1;
  b->fell_t_s = s->t_s;
  b->fell_pitch_rad = (double)s->x->phi_rad;
  snprintf(err, errlen, "t = %.6g s: the robot fell (pitch %.4g rad, beyond %g rad)", s->t_s,
           (double)s->x->phi_rad, b->fall_rad);
  return -1;
}

static int lockstep_sample(plant_bus *b, const sim_full_sample *s, double *torque_Nm, char *err,
                           size_t errlen) {
  if (!b->started && b->hold_s > 0.0) {
    if (s->t_s <= 0.0) {
      *torque_Nm = 0.0; /* the first tick integrates at once, before the hold */
      return 0;
    }
    if (lockstep_hold(b, s, err, errlen) != 0)
      return -1;
  }
  if (!b->started) {
    b->started = 1;
    b->wall0_ns = mono_ns();
  }
  b->n.ticks++;
  const uint32_t now_us = bench_us(b);
  plant_drive d;
  memset(&d, 0, sizeof d);
  const int got = lockstep_tick(b, s->x, s->t_s, &d, err, errlen);
  b->wall1_ns = mono_ns();
  if (got < 0)
    return -1;
  hold_torque(b, got, &d, now_us);
  *torque_Nm = b->torque_Nm;
  return check_fall(b, s, err, errlen);
}

int plant_bus_sample(void *ctx, const sim_full_sample *s, double *torque_Nm, char *err,
                     size_t errlen) {
  plant_bus *b = ctx;
  if (b->lockstep)
    return lockstep_sample(b, s, torque_Nm, err, errlen);
  if (!b->started && b->hold_s > 0.0) {
    if (s->t_s <= 0.0) {
      *torque_Nm = 0.0; /* the first tick integrates at once, before the hold */
      return 0;
    }
    if (hold(b, s, err, errlen) != 0)
      return -1;
  }
  b->n.ticks++;
  const int64_t entry_ns = mono_ns();
  if (!b->started) {
    b->origin_ns = entry_ns;
    b->started = 1;
  } else {
    const double work_s = (double)(entry_ns - b->done_ns) * 1e-9;
    b->n.work_s += work_s;
    b->n.max_work_s = fmax(b->n.max_work_s, work_s);
  }
  const int64_t period_ns = (int64_t)llround(1e9 / b->rate_Hz);
  const int64_t due_ns = b->origin_ns + (int64_t)llround(s->t_s * 1e9);
  sleep_until(due_ns);
  const int64_t late_ns = mono_ns() - due_ns;
  const uint32_t now_us = (uint32_t)((due_ns / 1000) & 0xFFFFFF);
  plant_drive d;
  memset(&d, 0, sizeof d);
  const int got = read_drives(b, s->t_s, &d, err, errlen);
  if (got < 0)
    return -1;
  hold_torque(b, got, &d, now_us);
  *torque_Nm = b->torque_Nm;
  b->n.late += late_ns > period_ns / 2;
  b->n.max_late_s = fmax(b->n.max_late_s, (double)late_ns * 1e-9);
  /* Catching up after a stall, the ticks come faster than their period:
   * the node gets no burst of stale samples, but never a gap longer than
   * the stall either (only a tick within half a period of the last samples
   * sent is skipped). */
  if (b->sent_ns != 0 && mono_ns() - b->sent_ns < period_ns / 2) {
    b->n.missed++;
  } else if (send_samples(b, s->x, now_us) != 0) {
    snprintf(err, errlen, "t = %.6g s: sending the sensor frames failed (see above)", s->t_s);
    return -1;
  }
  b->done_ns = mono_ns();
  return check_fall(b, s, err, errlen);
}

void plant_bus_summary(const plant_bus *b, FILE *f) {
  const plant_counts *n = &b->n;
  long rej = 0;
  for (int i = 1; i < PLANT_REJ_COUNT; ++i)
    rej += n->rejects[i];
  fprintf(
      f,
      CLI_PROG ": plant: summary: node=%ld rate_hz=%g ticks=%ld late=%ld missed=%ld "
               "max_late_ms=%.3f work_mean_ms=%.3f work_max_ms=%.3f max_gap_ms=%.3f frames_out=%ld "
               "bad_samples=%ld drive_in=%ld rejects=%ld "
               "rej_format=%ld rej_dlc=%ld rej_range=%ld held=%ld lost=%ld lost_times=%ld "
               "idle=%ld active=%ld fault=%ld estop=%ld nonzero_idle=%ld nonzero_active=%ld "
               "nonzero_fault=%ld nonzero_estop=%ld age0=%ld age1=%ld age2=%ld age3plus=%ld "
               "hold_ticks=%ld\n",
      b->node, b->rate_Hz, n->ticks, n->late, n->missed, n->max_late_s * 1e3,
      n->ticks > 1 ? n->work_s * 1e3 / (double)(n->ticks - 1) : 0.0, n->max_work_s * 1e3,
      n->max_gap_s * 1e3, n->frames_out, n->bad_samples, n->drive_in, rej,
      n->rejects[PLANT_REJ_FORMAT], n->rejects[PLANT_REJ_DLC], n->rejects[PLANT_REJ_RANGE], n->held,
      n->lost, n->lost_times, n->by_state[FW_STATE_IDLE], n->by_state[FW_STATE_ACTIVE],
      n->by_state[FW_STATE_FAULT], n->by_state[FW_STATE_ESTOP], n->nonzero_state[FW_STATE_IDLE],
      n->nonzero_state[FW_STATE_ACTIVE], n->nonzero_state[FW_STATE_FAULT],
      n->nonzero_state[FW_STATE_ESTOP], n->age[0], n->age[1], n->age[2], n->age[3], n->hold_ticks);
  if (b->lockstep) {
    const double wall_s = (double)(b->wall1_ns - b->wall0_ns) * 1e-9;
    const double sim_s = (double)n->ticks / b->rate_Hz;
    fprintf(f,
            CLI_PROG ": plant: lockstep: sim_s=%.3f wall_s=%.3f sim_per_wall=%.3f "
                     "wait_mean_ms=%.3f wait_max_ms=%.3f drive_timeouts=%ld stale_drives=%ld "
                     "syncs=%lu dropped_imu=%ld dropped_wheel=%ld longest_gap_ticks=%ld "
                     "jitter_ticks=%d delayed0=%ld delayed1=%ld delayed2=%ld\n",
            sim_s, wall_s, wall_s > 0.0 ? sim_s / wall_s : 0.0,
            n->ticks + n->hold_ticks > 0 ? n->wait_s * 1e3 / (double)(n->ticks + n->hold_ticks)
                                         : 0.0,
            n->max_wait_s * 1e3, n->drive_timeouts, n->stale_drives, (unsigned long)b->tick_count,
            n->dropped_imu, n->dropped_wheel, n->longest_gap_ticks, b->jitter_ticks, n->delayed[0],
            n->delayed[1], n->delayed[2]);
  }
  if (n->drive_in == 0)
    fprintf(f,
            CLI_PROG ": plant: warning: no DriveTorque from node %ld: the torque stayed 0 N*m "
                     "(a node sends it with sensors_required = 1 or in velocity mode)\n",
            b->node);
}
