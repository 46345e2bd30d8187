/* test_sync.c - the Linux port's sync tick source (lx_sync.h) over the fake
 * hardware layer as its link: the frames before a Sync are the tick's, the
 * ones after wait; the clock is TickCount x PeriodUs, one period per tick;
 * refused Syncs (length, period, a count that does not advance), lost ones
 * counted as missed, a clock tick in between, a full queue counted in
 * rx_lost; and the core on it: its watchdog counts the bench's ticks, not
 * wall time, and a stale sample faults sensor in ticks. */
#include <check.h>
#include <string.h>

#include "fake_hw.h"
#include "fw_core.h"
#include "lx_sync.h"
#include "sparky_can.h"
#include "sparky_params_default.h"

#define NODE 3u
#define RATE 1000u

static fake_hw link_hw;
static fw_hw link_tab;
static lx_sync sy;
static char said[256];
static unsigned n_said;

static void log_it(void *arg, const char *msg) {
  (void)arg;
  strncpy(said, msg, sizeof said - 1);
  n_said++;
}

static void setup(void) {
  fake_init(&link_hw);
  link_tab = fake_table(&link_hw);
  lx_sync_init(&sy, &link_tab, RATE);
  sy.log = log_it;
  said[0] = '\0';
  n_said = 0;
}

static void push_sync(uint32_t count, uint32_t period_us, uint8_t dlc) {
  struct sparky_can_sync_t m = {count, period_us};
  uint8_t d[8];
  ck_assert_int_eq(sparky_can_sync_pack(d, &m, 8), 8);
  fake_push(&link_hw, SPARKY_CAN_SYNC_FRAME_ID, d, dlc, 0);
}

static void push_other(uint32_t id, uint8_t b0) {
  uint8_t d[8] = {b0};
  fake_push(&link_hw, id, d, 8, 0);
}

START_TEST(frames_before_a_sync_are_its_tick) {
  fw_hw h = lx_sync_hw(&sy);
  push_other(FW_FRAME_ID(NODE, SPARKY_CAN_SENSOR_IMU_FRAME_ID), 1);
  push_other(FW_FRAME_ID(NODE, SPARKY_CAN_SENSOR_WHEEL_FRAME_ID), 2);
  push_sync(100, 1000, 8);
  push_other(FW_FRAME_ID(NODE, SPARKY_CAN_COMMAND_FRAME_ID), 3);
  ck_assert_int_eq(lx_sync_pump(&sy), 1);
  ck_assert_uint_eq(h.now_us(h.ctx), 1000u); /* the first Sync: one period */
  fw_frame f;
  ck_assert_int_eq(h.receive(h.ctx, &f), 1);
  ck_assert_uint_eq(f.data[0], 1);
  ck_assert_int_eq(h.receive(h.ctx, &f), 1);
  ck_assert_uint_eq(f.data[0], 2);
  ck_assert_int_eq(h.receive(h.ctx, &f), 0); /* the Command waits for the next tick */
  ck_assert_int_eq(lx_sync_pump(&sy), 0);    /* no Sync yet */
  ck_assert_int_eq(h.receive(h.ctx, &f), 1);
  ck_assert_uint_eq(f.data[0], 3);
  push_sync(101, 1000, 8);
  ck_assert_int_eq(lx_sync_pump(&sy), 1);
  ck_assert_uint_eq(h.now_us(h.ctx), 2000u);
  ck_assert_uint_eq(sy.syncs, 2u);
  ck_assert_uint_eq(sy.missed, 0u);
  ck_assert_uint_eq(sy.refused, 0u);
}
END_TEST

START_TEST(lost_syncs_counted_as_missed) {
  fw_hw h = lx_sync_hw(&sy);
  push_sync(7, 1000, 8);
  ck_assert_int_eq(lx_sync_pump(&sy), 1);
  push_sync(10, 1000, 8); /* 8 and 9 lost */
  ck_assert_int_eq(lx_sync_pump(&sy), 1);
  ck_assert_uint_eq(sy.missed, 2u);
  ck_assert_uint_eq(h.now_us(h.ctx), 4000u);
  push_sync(0xFFFFFFFFu, 1000, 8); /* far behind: refused, not a wrap */
  ck_assert_int_eq(lx_sync_pump(&sy), 0);
  ck_assert_uint_eq(sy.refused, 1u);
}
END_TEST

START_TEST(bad_syncs_refused_said_once) {
  fw_hw h = lx_sync_hw(&sy);
  push_sync(5, 1000, 8);
  ck_assert_int_eq(lx_sync_pump(&sy), 1);
  push_sync(5, 1000, 8); /* the same count again */
  push_sync(6, 2000, 8); /* another period: another bench's rate */
  push_sync(6, 1000, 7); /* short */
  ck_assert_int_eq(lx_sync_pump(&sy), 0);
  ck_assert_uint_eq(sy.refused, 3u);
  ck_assert_uint_eq(n_said, 1u);
  ck_assert_ptr_nonnull(strstr(said, "TickCount does not advance"));
  ck_assert_uint_eq(h.now_us(h.ctx), 1000u);
  fw_frame f;
  ck_assert_int_eq(h.receive(h.ctx, &f), 0); /* refused Syncs reach nobody */
  push_sync(6, 1000, 8);
  ck_assert_int_eq(lx_sync_pump(&sy), 1);
  ck_assert_uint_eq(h.now_us(h.ctx), 2000u);
}
END_TEST

START_TEST(clock_tick_then_sync_continues) {
  fw_hw h = lx_sync_hw(&sy);
  lx_sync_clock_tick(&sy);
  lx_sync_clock_tick(&sy);
  ck_assert_uint_eq(h.now_us(h.ctx), 2000u);
  push_sync(500, 1000, 8);
  ck_assert_int_eq(lx_sync_pump(&sy), 1);
  ck_assert_uint_eq(h.now_us(h.ctx), 3000u);
  lx_sync_clock_tick(&sy); /* a loss: back on the clock */
  push_sync(9, 1000, 8);   /* a new bench: any count starts afresh */
  ck_assert_int_eq(lx_sync_pump(&sy), 1);
  ck_assert_uint_eq(h.now_us(h.ctx), 5000u);
  ck_assert_uint_eq(sy.missed, 0u);
}
END_TEST

START_TEST(full_queue_dropped_in_rx_lost) {
  fw_hw h = lx_sync_hw(&sy);
  for (unsigned i = 0; i < FAKE_RX_CAP; ++i) {
    push_other(FW_FRAME_ID(NODE, SPARKY_CAN_PARAM_GET_FRAME_ID), (uint8_t)i);
  }
  ck_assert_int_eq(lx_sync_pump(&sy), 0);
  ck_assert_uint_eq(sy.n, FAKE_RX_CAP);
  ck_assert_uint_eq(sy.dropped, 0u);
  for (unsigned i = 0; i < FAKE_RX_CAP + 10u; ++i) {
    if (link_hw.rx_count == FAKE_RX_CAP) {
      ck_assert_int_eq(lx_sync_pump(&sy), 0);
    }
    push_other(FW_FRAME_ID(NODE, SPARKY_CAN_PARAM_GET_FRAME_ID), 0);
  }
  ck_assert_int_eq(lx_sync_pump(&sy), 0);
  ck_assert_uint_eq(sy.n, LX_SYNC_QUEUE);
  ck_assert_uint_eq(sy.dropped, 2u * FAKE_RX_CAP + 10u - LX_SYNC_QUEUE);
  link_hw.bus.rx_lost = 5u;
  fw_bus_status st;
  h.bus_status(h.ctx, &st);
  ck_assert_uint_eq(st.rx_lost, 5u + sy.dropped);
}
END_TEST

/* The core on the sync clock: one tick per Sync; the watchdog and the
 * stale-sensor bound count the bench's ticks, whatever the wall time
 * (the fake link's own clock never moves). */
static fw_core core;

static void core_on_sync(void) {
  fw_hw h = lx_sync_hw(&sy);
  fw_config cfg = fw_config_default((uint8_t)NODE, RATE);
  cfg.watchdog_s = (sparky_real)0.005; /* 5 ticks */
  cfg.sensors_required = 1u;
  sparky_params p = SPARKY_PARAMS_DEFAULT_INIT;
  ck_assert_int_eq(fw_core_init(&core, &h, &cfg, &p, NULL), 0);
}

static void sensors(uint8_t seq) {
  struct sparky_can_sensor_imu_t im;
  struct sparky_can_sensor_wheel_t wh;
  memset(&im, 0, sizeof im);
  memset(&wh, 0, sizeof wh);
  im.imu_seq = seq;
  wh.wheel_seq = seq;
  uint8_t d[8];
  ck_assert_int_eq(sparky_can_sensor_imu_pack(d, &im, 8), 8);
  fake_push(&link_hw, FW_FRAME_ID(NODE, SPARKY_CAN_SENSOR_IMU_FRAME_ID), d, 8, 0);
  ck_assert_int_eq(sparky_can_sensor_wheel_pack(d, &wh, 8), 8);
  fake_push(&link_hw, FW_FRAME_ID(NODE, SPARKY_CAN_SENSOR_WHEEL_FRAME_ID), d, 8, 0);
}

static void sync_tick(uint32_t count) {
  push_sync(count, 1000, 8);
  ck_assert_int_eq(lx_sync_pump(&sy), 1);
  fw_core_tick(&core);
}

START_TEST(core_watchdog_counts_sync_ticks) {
  core_on_sync();
  sensors(1);
  sync_tick(1); /* boot */
  struct sparky_can_command_t c;
  memset(&c, 0, sizeof c);
  c.mode = 1; /* torque */
  c.seq = 1;
  c.torque_setpoint = 100;
  c.theta = 15708;
  uint8_t d[8];
  ck_assert_int_eq(sparky_can_command_pack(d, &c, 8), 8);
  fake_push(&link_hw, FW_FRAME_ID(NODE, SPARKY_CAN_COMMAND_FRAME_ID), d, 8, 0);
  sensors(2);
  sync_tick(2);
  ck_assert_int_eq(core.state, FW_STATE_ACTIVE);
  for (uint32_t k = 3; k < 7; ++k) { /* 4 more ticks: 4 ms of the bench's time */
    sensors((uint8_t)k);
    sync_tick(k);
    ck_assert_int_eq(core.state, FW_STATE_ACTIVE);
  }
  sensors(7);
  sync_tick(7); /* 5 ms after the Command: the watchdog */
  ck_assert_int_eq(core.state, FW_STATE_FAULT);
  ck_assert_uint_eq(core.fault_bits, 1u);
}
END_TEST

START_TEST(core_sensor_stale_in_sync_ticks) {
  core_on_sync();
  sensors(1);
  sync_tick(1);
  struct sparky_can_command_t c;
  memset(&c, 0, sizeof c);
  c.mode = 1;
  c.seq = 1;
  c.theta = 15708;
  uint8_t d[8];
  ck_assert_int_eq(sparky_can_command_pack(d, &c, 8), 8);
  fake_push(&link_hw, FW_FRAME_ID(NODE, SPARKY_CAN_COMMAND_FRAME_ID), d, 8, 0);
  sensors(2);
  sync_tick(2);
  ck_assert_int_eq(core.state, FW_STATE_ACTIVE);
  sync_tick(3);
  sync_tick(4);
  sync_tick(5); /* three ticks without a sample: still fresh */
  ck_assert_int_eq(core.state, FW_STATE_ACTIVE);
  sync_tick(6); /* stale in the fourth */
  ck_assert_int_eq(core.state, FW_STATE_FAULT);
  ck_assert_uint_eq(core.fault_bits, 1u << (FW_FAULT_SENSOR - 1));
  /* a lost Sync moves the clock as far: 7 and 8 lost, 9 counts 3 ticks */
  ck_assert_uint_eq(core.now_us, 6000u);
  sync_tick(9);
  ck_assert_uint_eq(core.now_us, 9000u);
  ck_assert_uint_eq(sy.missed, 2u);
}
END_TEST

/* A port's stale bound (fw_config.sensor_max_age_ticks): 6 ticks without a
 * sample are still fresh, the 7th is stale; 0 is not a valid config. */
START_TEST(core_sensor_bound_set_by_the_port) {
  fw_hw h = lx_sync_hw(&sy);
  fw_config cfg = fw_config_default((uint8_t)NODE, RATE);
  cfg.sensors_required = 1u;
  cfg.sensor_max_age_ticks = 0u;
  ck_assert_int_ne(fw_config_check(&cfg), 0);
  cfg.sensor_max_age_ticks = 6u;
  ck_assert_int_eq(fw_config_check(&cfg), 0);
  sparky_params p = SPARKY_PARAMS_DEFAULT_INIT;
  ck_assert_int_eq(fw_core_init(&core, &h, &cfg, &p, NULL), 0);
  sensors(1);
  sync_tick(1);
  struct sparky_can_command_t c;
  memset(&c, 0, sizeof c);
  c.mode = 1;
  c.seq = 1;
  c.theta = 15708;
  uint8_t d[8];
  ck_assert_int_eq(sparky_can_command_pack(d, &c, 8), 8);
  fake_push(&link_hw, FW_FRAME_ID(NODE, SPARKY_CAN_COMMAND_FRAME_ID), d, 8, 0);
  sensors(2);
  sync_tick(2);
  for (uint32_t k = 3; k <= 8; ++k) { /* six ticks without a sample */
    sync_tick(k);
    ck_assert_int_eq(core.state, FW_STATE_ACTIVE);
  }
  sync_tick(9);
  ck_assert_int_eq(core.state, FW_STATE_FAULT);
  ck_assert_uint_eq(core.fault_bits, 1u << (FW_FAULT_SENSOR - 1));
}
END_TEST

Suite *sync_suite(void);
Suite *sync_suite(void) {
  Suite *s = suite_create("firmware-port-linux-sync");
  TCase *tc = tcase_create("sync");
  tcase_add_checked_fixture(tc, setup, NULL);
  tcase_add_test(tc, frames_before_a_sync_are_its_tick);
  tcase_add_test(tc, lost_syncs_counted_as_missed);
  tcase_add_test(tc, bad_syncs_refused_said_once);
  tcase_add_test(tc, clock_tick_then_sync_continues);
  tcase_add_test(tc, full_queue_dropped_in_rx_lost);
  tcase_add_test(tc, core_watchdog_counts_sync_ticks);
  tcase_add_test(tc, core_sensor_stale_in_sync_ticks);
  tcase_add_test(tc, core_sensor_bound_set_by_the_port);
  suite_add_tcase(s, tc);
  return s;
}
