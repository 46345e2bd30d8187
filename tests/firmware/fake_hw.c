/* fake_hw.c - see fake_hw.h. */
#include "fake_hw.h"

#include <string.h>

static int f_send(void *ctx, const fw_frame *fr) {
  fake_hw *f = ctx;
  if (f->tx_fail || f->tx_count >= FAKE_TX_CAP) {
    return -1;
  }
  f->tx[f->tx_count++] = *fr;
  return 0;
}

static int f_receive(void *ctx, fw_frame *fr) {
  fake_hw *f = ctx;
  f->rx_calls++;
  if (f->rx_count == 0) {
    return 0;
  }
  *fr = f->rx[f->rx_head];
  f->rx_head = (f->rx_head + 1) % FAKE_RX_CAP;
  f->rx_count--;
  return 1;
}

static uint64_t f_now(void *ctx) { return ((fake_hw *)ctx)->now_us; }

static void f_torque(void *ctx, sparky_real t) {
  fake_hw *f = ctx;
  f->torque_Nm = t;
  f->torque_calls++;
}

static uint32_t f_cycles(void *ctx) {
  fake_hw *f = ctx;
  /* each read cycles_step (default 1000) later: a tick "takes" that many */
  f->cycles += f->cycles_step != 0u ? f->cycles_step : 1000u;
  return f->cycles;
}

static void f_bus(void *ctx, fw_bus_status *st) { *st = ((fake_hw *)ctx)->bus; }

void fake_init(fake_hw *f) { memset(f, 0, sizeof *f); }

fw_hw fake_table(fake_hw *f) {
  fw_hw hw;
  hw.ctx = f;
  hw.send = f_send;
  hw.receive = f_receive;
  hw.now_us = f_now;
  hw.set_torque = f_torque;
  hw.cycles = f_cycles;
  hw.bus_status = f_bus;
  return hw;
}

void fake_push(fake_hw *f, uint32_t id, const uint8_t *data, uint8_t dlc, uint8_t flags) {
  if (f->rx_count >= FAKE_RX_CAP) {
    return;
  }
  fw_frame *fr = &f->rx[(f->rx_head + f->rx_count) % FAKE_RX_CAP];
  memset(fr, 0, sizeof *fr);
  fr->id = id;
  fr->dlc = dlc;
  fr->flags = flags;
  if (data != NULL) {
    memcpy(fr->data, data, 8);
  }
  f->rx_count++;
}

unsigned fake_count(const fake_hw *f, uint32_t id) {
  unsigned n = 0;
  for (unsigned i = 0; i < f->tx_count; ++i) {
    n += f->tx[i].id == id;
  }
  return n;
}

const fw_frame *fake_last(const fake_hw *f, uint32_t id) {
  for (unsigned i = f->tx_count; i-- > 0;) {
    if (f->tx[i].id == id) {
      return &f->tx[i];
    }
  }
  return NULL;
}

void fake_clear_tx(fake_hw *f) { f->tx_count = 0; }

static int f_sensors(void *ctx, fw_sensors *out) {
  fake_sensors *s = ctx;
  s->calls++;
  int r = s->ret;
  if (r > 0 && (r & FW_SENSOR_IMU)) {
    out->imu_us = s->next.imu_us;
    out->pitch_rad = s->next.pitch_rad;
    out->pitch_rate_radps = s->next.pitch_rate_radps;
    out->imu_seq = s->next.imu_seq;
  }
  if (r > 0 && (r & FW_SENSOR_WHEEL)) {
    out->wheel_us = s->next.wheel_us;
    out->wheel_pos_m = s->next.wheel_pos_m;
    out->wheel_vel_mps = s->next.wheel_vel_mps;
    out->wheel_seq = s->next.wheel_seq;
  }
  if (!s->hold && r > 0) {
    s->ret = 0;
  }
  return r;
}

fw_sensor_hw fake_sensor_table(fake_sensors *s) {
  fw_sensor_hw t;
  t.ctx = s;
  t.read = f_sensors;
  return t;
}
