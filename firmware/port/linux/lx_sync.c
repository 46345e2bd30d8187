/*
 * lx_sync.c - the sync tick source (see lx_sync.h).
 */
#include "lx_sync.h"

#include <stdio.h>
#include <string.h>

#include "fw_core.h"
#include "sparky_can.h"

void lx_sync_init(lx_sync *s, const fw_hw *link, uint32_t tick_hz) {
  memset(s, 0, sizeof *s);
  s->link = *link;
  s->period_us = (uint32_t)((1000000u + tick_hz / 2u) / tick_hz);
}

static int sync_receive(void *ctx, fw_frame *f) {
  lx_sync *s = ctx;
  if (s->n == 0u) {
    return 0;
  }
  *f = s->q[s->head];
  s->head = (s->head + 1u) % LX_SYNC_QUEUE;
  s->n--;
  return 1;
}

static uint64_t sync_now(void *ctx) { return ((lx_sync *)ctx)->now_us; }

static int sync_send(void *ctx, const fw_frame *f) {
  lx_sync *s = ctx;
  return s->link.send(s->link.ctx, f);
}

static void sync_set_torque(void *ctx, sparky_real torque_Nm) {
  lx_sync *s = ctx;
  s->link.set_torque(s->link.ctx, torque_Nm);
}

static uint32_t sync_cycles(void *ctx) {
  lx_sync *s = ctx;
  return s->link.cycles != NULL ? s->link.cycles(s->link.ctx) : 0u;
}

static void sync_bus_status(void *ctx, fw_bus_status *st) {
  lx_sync *s = ctx;
  if (s->link.bus_status != NULL) {
    s->link.bus_status(s->link.ctx, st);
  } else {
    memset(st, 0, sizeof *st);
  }
  uint64_t lost = (uint64_t)st->rx_lost + s->dropped;
  st->rx_lost = lost > 0xFFFFFFFFu ? 0xFFFFFFFFu : (uint32_t)lost;
}

fw_hw lx_sync_hw(lx_sync *s) {
  fw_hw h;
  memset(&h, 0, sizeof h);
  h.ctx = s;
  h.send = sync_send;
  h.receive = sync_receive;
  h.now_us = sync_now;
  h.set_torque = sync_set_torque;
  h.cycles = sync_cycles;
  h.bus_status = sync_bus_status;
  return h;
}

static void refuse(lx_sync *s, const char *why, unsigned long a, unsigned long b) {
  s->refused++;
  if (s->refused == 1u && s->log != NULL) {
    char msg[200];
    (void)snprintf(msg, sizeof msg, "Sync refused (%s: %lu, want %lu); further refusals counted",
                   why, a, b);
    s->log(s->log_arg, msg);
  }
}

/* A Sync frame: 1 when it ticks (the clock moved), 0 when refused. */
static int take_sync(lx_sync *s, const fw_frame *f) {
  if ((f->flags & (FW_FRAME_EXT | FW_FRAME_RTR)) != 0u || f->dlc != 8u) {
    refuse(s, "not an 8-byte data frame, length", f->dlc, 8u);
    return 0;
  }
  struct sparky_can_sync_t m;
  if (sparky_can_sync_unpack(&m, f->data, 8) != 0) {
    refuse(s, "cannot unpack, length", f->dlc, 8u);
    return 0;
  }
  if (m.period_us != s->period_us) {
    refuse(s, "PeriodUs is not the node's tick period, us", m.period_us, s->period_us);
    return 0;
  }
  uint32_t step = s->have_count ? m.tick_count - s->last_count : 1u;
  if (step == 0u || step >= 0x80000000u) {
    refuse(s, "TickCount does not advance, got", m.tick_count, s->last_count + 1u);
    return 0;
  }
  s->missed += step - 1u;
  s->now_us += (uint64_t)step * s->period_us;
  s->last_count = m.tick_count;
  s->have_count = 1;
  s->syncs++;
  return 1;
}

static void enqueue(lx_sync *s, const fw_frame *f) {
  if (s->n == LX_SYNC_QUEUE) {
    s->dropped++;
    return;
  }
  s->q[(s->head + s->n) % LX_SYNC_QUEUE] = *f;
  s->n++;
}

int lx_sync_pump(lx_sync *s) {
  fw_frame f;
  for (unsigned i = 0; i < LX_SYNC_PUMP_MAX && s->link.receive(s->link.ctx, &f) == 1; ++i) {
    if ((f.flags & FW_FRAME_ERR) == 0u && f.id == SPARKY_CAN_SYNC_FRAME_ID) {
      if (take_sync(s, &f)) {
        return 1;
      }
      continue;
    }
    enqueue(s, &f);
  }
  return 0;
}

void lx_sync_clock_tick(lx_sync *s) {
  s->now_us += s->period_us;
  s->have_count = 0;
}
