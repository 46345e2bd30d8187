/* test_sensors.c - Check tests of the core's sensor path against the fake
 * hardware layer: SensorImu / SensorWheel frames from the bus, a scripted
 * board source (fresh, stale, stopped, NaN, out of range, measured in the
 * future, not fitted), the sensor fault and its action, DriveTorque, the
 * sensors_required parameter.  Built twice: double and float library builds. */
#include <check.h>
#include <math.h>
#include <string.h>

#include "fake_hw.h"
#include "fw_core.h"
#include "sparky_can.h"
#include "sparky_params_default.h"

#define FEQ(a, b, tol) ck_assert_double_eq_tol((double)(a), (double)(b), (double)(tol))

#define NODE 1u
#define TICK_HZ 1000u
#define TICK_US 1000u
#define BOTH (FW_SENSOR_IMU | FW_SENSOR_WHEEL)

static fake_hw hw;
static fake_sensors board;
static fw_core core;

static uint32_t id_of(uint32_t frame_id_node1) { return FW_FRAME_ID(NODE, frame_id_node1); }

static void start(uint8_t required, uint8_t action, int with_board) {
  fake_init(&hw);
  memset(&board, 0, sizeof board);
  fw_hw t = fake_table(&hw);
  fw_config cfg = fw_config_default(NODE, TICK_HZ);
  cfg.sensors_required = required;
  cfg.timeout_action = action;
  sparky_params p = SPARKY_PARAMS_DEFAULT_INIT;
  ck_assert_int_eq(fw_core_init(&core, &t, &cfg, &p, NULL), 0);
  if (with_board) {
    fw_sensor_hw s = fake_sensor_table(&board);
    fw_core_attach_sensors(&core, &s);
  }
}

static void tick(void) {
  fw_core_tick(&core);
  hw.now_us += TICK_US;
}

static void push8(uint32_t frame_id_node1, const uint8_t d[8]) {
  fake_push(&hw, id_of(frame_id_node1), d, 8, 0);
}

static void imu_raw(int16_t pitch, int16_t rate, uint8_t seq, uint32_t stamp) {
  struct sparky_can_sensor_imu_t m;
  uint8_t d[8];
  memset(&m, 0, sizeof m);
  m.pitch = pitch;
  m.pitch_rate = rate;
  m.imu_seq = seq;
  m.sample_time_us = stamp;
  ck_assert_int_eq(sparky_can_sensor_imu_pack(d, &m, 8), 8);
  push8(SPARKY_CAN_SENSOR_IMU_FRAME_ID, d);
}

static void imu(double pitch, double rate, uint8_t seq, uint32_t stamp) {
  imu_raw(sparky_can_sensor_imu_pitch_encode((float)pitch),
          sparky_can_sensor_imu_pitch_rate_encode((float)rate), seq, stamp);
}

static void wheel(double pos, double vel, uint8_t seq) {
  struct sparky_can_sensor_wheel_t m;
  uint8_t d[8];
  memset(&m, 0, sizeof m);
  m.wheel_position = sparky_can_sensor_wheel_wheel_position_encode((float)pos);
  m.wheel_velocity = sparky_can_sensor_wheel_wheel_velocity_encode((float)vel);
  m.wheel_seq = seq;
  ck_assert_int_eq(sparky_can_sensor_wheel_pack(d, &m, 8), 8);
  push8(SPARKY_CAN_SENSOR_WHEEL_FRAME_ID, d);
}

/* Both sensor frames of sample k, as a plant sends them each tick. */
static void sample(uint8_t k) {
  imu(0.01 * k, -0.1, k, 1000u * k);
  wheel(0.001 * k, 0.5, k);
}

static void torque_cmd(double T, uint8_t seq) {
  struct sparky_can_command_t m;
  uint8_t d[8];
  sparky_can_command_init(&m);
  m.mode = FW_MODE_TORQUE;
  m.direction = 1;
  m.seq = seq;
  m.torque_setpoint = sparky_can_command_torque_setpoint_encode((float)T);
  m.theta = sparky_can_command_theta_encode(1.2f);
  m.phi = sparky_can_command_phi_encode(0.1f);
  ck_assert_int_eq(sparky_can_command_pack(d, &m, 8), 8);
  push8(SPARKY_CAN_COMMAND_FRAME_ID, d);
}

static void clear_faults(void) {
  uint8_t d[8] = {0};
  push8(SPARKY_CAN_CLEAR_FAULTS_FRAME_ID, d);
}

static void param_set(uint8_t id, float v, uint8_t token) {
  struct sparky_can_param_set_t m;
  uint8_t d[8];
  sparky_can_param_set_init(&m);
  m.param_id = id;
  m.token = token;
  m.value = v;
  ck_assert_int_eq(sparky_can_param_set_pack(d, &m, 8), 8);
  push8(SPARKY_CAN_PARAM_SET_FRAME_ID, d);
}

static struct sparky_can_fault_t last_fault(void) {
  const fw_frame *f = fake_last(&hw, id_of(SPARKY_CAN_FAULT_FRAME_ID));
  ck_assert_ptr_nonnull(f);
  struct sparky_can_fault_t m;
  ck_assert_int_eq(sparky_can_fault_unpack(&m, f->data, 8), 0);
  return m;
}

static struct sparky_can_drive_torque_t last_drive(void) {
  const fw_frame *f = fake_last(&hw, id_of(SPARKY_CAN_DRIVE_TORQUE_FRAME_ID));
  ck_assert_ptr_nonnull(f);
  struct sparky_can_drive_torque_t m;
  ck_assert_int_eq(sparky_can_drive_torque_unpack(&m, f->data, 8), 0);
  return m;
}

/* Boot, then k samples with the node ACTIVE at torque T from the second. */
static void active_with_samples(double T, uint8_t n) {
  sample(1);
  tick(); /* boot */
  sample(2);
  torque_cmd(T, 1);
  tick();
  ck_assert_int_eq(core.state, FW_STATE_ACTIVE);
  for (uint8_t k = 3; k < 3 + n; ++k) {
    sample(k);
    torque_cmd(T, k);
    tick();
  }
}

START_TEST(bus_samples_decoded_and_fresh) {
  start(0, FW_TIMEOUT_ZERO, 0);
  tick();
  imu(0.25, -1.5, 7, 123456u);
  wheel(-12.34567, 2.5, 9);
  tick();
  unsigned fresh = 0;
  const fw_sensors *s = fw_core_sensors(&core, &fresh);
  ck_assert_uint_eq(fresh, BOTH);
  FEQ(s->pitch_rad, 0.25, 1e-4);
  FEQ(s->pitch_rate_radps, -1.5, 1e-3);
  FEQ(s->wheel_pos_m, -12.34567, 2e-5);
  FEQ(s->wheel_vel_mps, 2.5, 1e-3);
  ck_assert_uint_eq(s->imu_seq, 7);
  ck_assert_uint_eq(s->wheel_seq, 9);
  ck_assert_uint_eq(s->imu_stamp_us, 123456u);
  ck_assert_uint_eq(s->imu_us, hw.now_us - TICK_US); /* stamped with the tick's clock */
  /* Not required: no DriveTorque, no fault when the samples stop. */
  for (int k = 0; k < 10; ++k) {
    tick();
  }
  (void)fw_core_sensors(&core, &fresh);
  ck_assert_uint_eq(fresh, 0u);
  ck_assert_uint_eq(fake_count(&hw, id_of(SPARKY_CAN_DRIVE_TORQUE_FRAME_ID)), 0u);
  ck_assert_uint_eq(fake_count(&hw, id_of(SPARKY_CAN_FAULT_FRAME_ID)), 0u);
}
END_TEST

START_TEST(not_required_runs_without_sensors) {
  start(0, FW_TIMEOUT_ZERO, 0);
  tick();
  torque_cmd(1.0, 1);
  tick();
  ck_assert_int_eq(core.state, FW_STATE_ACTIVE);
  FEQ(hw.torque_Nm, 1.0, 1e-4);
  ck_assert_uint_eq(core.fault_bits, 0u);
}
END_TEST

START_TEST(drive_torque_every_tick_when_required) {
  start(1, FW_TIMEOUT_ZERO, 0);
  active_with_samples(1.0, 20);
  /* boot tick + 21 more: one DriveTorque in each */
  ck_assert_uint_eq(fake_count(&hw, id_of(SPARKY_CAN_DRIVE_TORQUE_FRAME_ID)), 22u);
  struct sparky_can_drive_torque_t d = last_drive();
  FEQ(sparky_can_drive_torque_torque_applied_decode(d.torque_applied), 1.0, 0.005);
  ck_assert_uint_eq(d.state, FW_STATE_ACTIVE);
  ck_assert_uint_eq(d.sensors_fresh, BOTH);
  ck_assert_uint_eq(d.imu_seq_echo, 22u);
  ck_assert_uint_eq(d.wheel_seq_echo, 22u);
  ck_assert_uint_eq(d.sample_time_echo, 22000u);
  /* DriveTorque is the last frame of its tick. */
  ck_assert_uint_eq(hw.tx[hw.tx_count - 1u].id, id_of(SPARKY_CAN_DRIVE_TORQUE_FRAME_ID));
  ck_assert_uint_eq(core.fault_bits, 0u);
}
END_TEST

/* Samples stop: the parts survive 3 ticks and fault in the 4th, torque 0. */
START_TEST(stopped_samples_fault_in_the_fourth_tick) {
  start(1, FW_TIMEOUT_ZERO, 0);
  active_with_samples(1.0, 3); /* last sample in the tick at t = 4 ms */
  for (uint8_t k = 0; k < 3; ++k) {
    torque_cmd(1.0, (uint8_t)(10 + k)); /* Commands go on: only the sensors stop */
    tick();
    ck_assert_int_eq(core.state, FW_STATE_ACTIVE);
    FEQ(hw.torque_Nm, 1.0, 1e-4);
  }
  torque_cmd(1.0, 13);
  tick();
  ck_assert_int_eq(core.state, FW_STATE_FAULT);
  ck_assert(hw.torque_Nm == (sparky_real)0);
  struct sparky_can_fault_t f = last_fault();
  ck_assert_uint_eq(f.code, FW_FAULT_SENSOR);
  ck_assert_uint_eq(f.active, 1u);
  ck_assert_uint_eq(f.fault_bits, 1u << (FW_FAULT_SENSOR - 1));
  ck_assert_uint_eq(f.detail & 0xFFFFu, FW_SENSOR_DETAIL_IMU_STALE | FW_SENSOR_DETAIL_WHEEL_STALE);
  ck_assert_uint_eq(f.detail >> 16, 4u); /* four tick periods old */
  struct sparky_can_drive_torque_t d = last_drive();
  ck_assert_uint_eq(d.state, FW_STATE_FAULT);
  ck_assert_uint_eq(d.sensors_fresh, 0u);
  ck_assert_int_eq(d.torque_applied, 0);
  /* Torque/accel Commands are refused in FAULT; ClearFaults keeps it while stale. */
  clear_faults();
  tick();
  ck_assert_int_eq(core.state, FW_STATE_FAULT);
  /* Fresh samples again: ClearFaults (judged on the previous tick) clears it. */
  sample(50);
  tick();
  sample(51);
  clear_faults();
  tick();
  ck_assert_int_eq(core.state, FW_STATE_IDLE);
  f = last_fault();
  ck_assert_uint_eq(f.code, FW_FAULT_SENSOR);
  ck_assert_uint_eq(f.active, 0u);
}
END_TEST

/* Only one part stops: that part's bit alone. */
START_TEST(one_part_stale) {
  start(1, FW_TIMEOUT_ZERO, 0);
  active_with_samples(1.0, 3);
  for (uint8_t k = 0; k < 4; ++k) {
    wheel(0.0, 0.0, (uint8_t)(100 + k));
    torque_cmd(1.0, (uint8_t)(20 + k));
    tick();
  }
  ck_assert_int_eq(core.state, FW_STATE_FAULT);
  ck_assert_uint_eq(last_fault().detail & 0xFFFFu, FW_SENSOR_DETAIL_IMU_STALE);
}
END_TEST

START_TEST(stale_fault_ramps_with_timeout_action_ramp) {
  start(1, FW_TIMEOUT_RAMP, 0);
  active_with_samples(5.0, 3);
  for (uint8_t k = 0; k < 4; ++k) {
    torque_cmd(5.0, (uint8_t)(10 + k));
    tick();
  }
  ck_assert_int_eq(core.state, FW_STATE_FAULT);
  /* 100 N*m/s: 0.1 N*m per 1 ms tick, from 5 N*m */
  FEQ(hw.torque_Nm, 4.9, 1e-4);
  tick();
  FEQ(hw.torque_Nm, 4.8, 1e-4);
  for (int k = 0; k < 60; ++k) {
    tick();
  }
  ck_assert(hw.torque_Nm == (sparky_real)0);
}
END_TEST

/* A Seq that repeats is the same sample: it does not keep the part fresh. */
START_TEST(repeated_seq_is_not_new) {
  start(1, FW_TIMEOUT_ZERO, 0);
  active_with_samples(1.0, 3);
  for (uint8_t k = 0; k < 4; ++k) {
    sample(5); /* the last sample again */
    torque_cmd(1.0, (uint8_t)(10 + k));
    tick();
  }
  ck_assert_int_eq(core.state, FW_STATE_FAULT);
  ck_assert_uint_eq(last_fault().code, FW_FAULT_SENSOR);
}
END_TEST

/* Going ACTIVE without any sample: the fault in that tick, no torque. */
START_TEST(never_received_faults_before_any_torque) {
  start(1, FW_TIMEOUT_ZERO, 0);
  tick();
  torque_cmd(1.0, 1);
  tick();
  ck_assert_int_eq(core.state, FW_STATE_FAULT);
  ck_assert(hw.torque_Nm == (sparky_real)0);
  struct sparky_can_fault_t f = last_fault();
  ck_assert_uint_eq(f.code, FW_FAULT_SENSOR);
  ck_assert_uint_eq(f.detail & 0xFFFFu, FW_SENSOR_DETAIL_IMU_STALE | FW_SENSOR_DETAIL_WHEEL_STALE |
                                            FW_SENSOR_DETAIL_NEVER);
  ck_assert_uint_eq(f.detail >> 16, 0xFFFFu);
}
END_TEST

/* Out of range (the raw -32768 "no measurement" included): rejected
 * (range), not used, and the fault in that tick. */
START_TEST(out_of_range_frame_rejected_and_faults) {
  start(1, FW_TIMEOUT_ZERO, 0);
  active_with_samples(1.0, 3);
  uint32_t rej = core.rejects[FW_REJ_RANGE];
  imu_raw(-32768, 0, 40, 0u);
  wheel(0.0, 0.0, 40);
  torque_cmd(1.0, 30);
  tick();
  ck_assert_uint_eq(core.rejects[FW_REJ_RANGE], rej + 1u);
  ck_assert_int_eq(core.state, FW_STATE_FAULT);
  struct sparky_can_fault_t f = last_fault();
  ck_assert_uint_eq(f.detail & 0xFFFFu, FW_SENSOR_DETAIL_IMU_STALE | FW_SENSOR_DETAIL_IMU_INVALID);
  FEQ(fw_core_sensors(&core, NULL)->pitch_rad, 0.05, 1e-4); /* sample 5 kept */
  /* a rate beyond 30 rad/s and a wheel velocity beyond 30 m/s too */
  start(0, FW_TIMEOUT_ZERO, 0);
  tick();
  imu_raw(0, 30001, 1, 0u);
  wheel(0.0, 0.0, 1);
  tick();
  struct sparky_can_sensor_wheel_t m;
  uint8_t d[8];
  memset(&m, 0, sizeof m);
  m.wheel_velocity = -30001;
  ck_assert_int_eq(sparky_can_sensor_wheel_pack(d, &m, 8), 8);
  push8(SPARKY_CAN_SENSOR_WHEEL_FRAME_ID, d);
  tick();
  ck_assert_uint_eq(core.rejects[FW_REJ_RANGE], 2u);
  ck_assert_uint_eq(core.fault_bits, 0u); /* not required: counted only */
}
END_TEST

START_TEST(short_sensor_frame_rejected_dlc) {
  start(0, FW_TIMEOUT_ZERO, 0);
  tick();
  uint8_t d[8] = {0};
  fake_push(&hw, id_of(SPARKY_CAN_SENSOR_IMU_FRAME_ID), d, 6, 0);
  tick();
  ck_assert_uint_eq(core.rejects[FW_REJ_DLC], 1u);
  unsigned fresh = 7;
  (void)fw_core_sensors(&core, &fresh);
  ck_assert_uint_eq(fresh, 0u);
}
END_TEST

/* The board as the source: fresh samples, then stale, then NaN. */
START_TEST(board_fresh_stale_nan) {
  start(1, FW_TIMEOUT_ZERO, 1);
  board.ret = BOTH;
  board.hold = 1;
  tick();
  for (uint8_t k = 1; k < 6; ++k) {
    board.next.imu_us = hw.now_us;
    board.next.wheel_us = hw.now_us;
    board.next.pitch_rad = (sparky_real)0.02;
    board.next.wheel_vel_mps = (sparky_real)-0.3;
    board.next.imu_seq = k;
    torque_cmd(1.0, k);
    tick();
    ck_assert_int_eq(core.state, FW_STATE_ACTIVE);
  }
  FEQ(fw_core_sensors(&core, NULL)->pitch_rad, 0.02, 1e-6);
  /* The board sends samples measured 3 periods ago: still fresh. */
  board.next.imu_us = hw.now_us - 3u * TICK_US;
  board.next.wheel_us = hw.now_us;
  torque_cmd(1.0, 6);
  tick();
  ck_assert_int_eq(core.state, FW_STATE_ACTIVE);
  /* NaN pitch: not_finite, the fault at once. */
  board.next.imu_us = hw.now_us;
  board.next.pitch_rad = (sparky_real)NAN;
  torque_cmd(1.0, 7);
  tick();
  ck_assert_uint_eq(core.rejects[FW_REJ_NOT_FINITE], 1u);
  ck_assert_int_eq(core.state, FW_STATE_FAULT);
  ck_assert_uint_eq(last_fault().detail & 0xFFFFu,
                    FW_SENSOR_DETAIL_IMU_STALE | FW_SENSOR_DETAIL_IMU_INVALID);
  FEQ(fw_core_sensors(&core, NULL)->pitch_rad, 0.02, 1e-6); /* the NaN never kept */
}
END_TEST

START_TEST(board_stops_out_of_range_future) {
  /* stopped: read() answers 0 (nothing new) */
  start(1, FW_TIMEOUT_ZERO, 1);
  board.ret = BOTH;
  board.next.imu_us = 0u;
  board.next.wheel_us = 0u;
  tick();
  torque_cmd(1.0, 1);
  tick();
  ck_assert_int_eq(core.state, FW_STATE_ACTIVE);
  for (uint8_t k = 0; k < 3; ++k) {
    torque_cmd(1.0, (uint8_t)(2 + k));
    tick();
  }
  ck_assert_int_eq(core.state, FW_STATE_FAULT);
  ck_assert_uint_eq(last_fault().detail >> 16, 4u);
  /* out of range: an infinite velocity is not finite, 31 m/s is range */
  start(0, FW_TIMEOUT_ZERO, 1);
  tick();
  board.ret = FW_SENSOR_WHEEL;
  board.next.wheel_us = hw.now_us;
  board.next.wheel_vel_mps = (sparky_real)INFINITY;
  tick();
  board.ret = FW_SENSOR_WHEEL;
  board.next.wheel_us = hw.now_us;
  board.next.wheel_vel_mps = (sparky_real)31.0;
  tick();
  board.ret = FW_SENSOR_IMU;
  board.next.imu_us = hw.now_us;
  board.next.pitch_rad = (sparky_real)-3.2;
  tick();
  /* measured after now: a clock mix-up, range */
  board.ret = FW_SENSOR_IMU;
  board.next.imu_us = hw.now_us + 1u;
  board.next.pitch_rad = (sparky_real)0.0;
  tick();
  ck_assert_uint_eq(core.rejects[FW_REJ_NOT_FINITE], 1u);
  ck_assert_uint_eq(core.rejects[FW_REJ_RANGE], 3u);
  unsigned fresh = 7;
  (void)fw_core_sensors(&core, &fresh);
  ck_assert_uint_eq(fresh, 0u);
  ck_assert_uint_eq(core.fault_bits, 0u);
}
END_TEST

/* With the board as the source, sensor frames are refused (state). */
START_TEST(bus_frames_refused_while_board_is_source) {
  start(0, FW_TIMEOUT_ZERO, 1);
  board.ret = 0; /* fitted, nothing new */
  board.hold = 1;
  tick();
  sample(1);
  tick();
  ck_assert_uint_eq(core.rejects[FW_REJ_STATE], 2u);
  unsigned fresh = 7;
  (void)fw_core_sensors(&core, &fresh);
  ck_assert_uint_eq(fresh, 0u);
}
END_TEST

/* A board without sensors (the STM32F405 default hooks): the bus is the
 * source, and the fault says "not fitted" when nothing comes. */
START_TEST(board_not_fitted_uses_the_bus) {
  start(1, FW_TIMEOUT_ZERO, 1);
  board.ret = FW_SENSOR_NOT_FITTED;
  board.hold = 1;
  tick();
  sample(1);
  torque_cmd(1.0, 1);
  tick();
  ck_assert_int_eq(core.state, FW_STATE_ACTIVE);
  ck_assert_uint_eq(core.rejects[FW_REJ_STATE], 0u);
  for (uint8_t k = 0; k < 4; ++k) {
    torque_cmd(1.0, (uint8_t)(2 + k));
    tick();
  }
  ck_assert_int_eq(core.state, FW_STATE_FAULT);
  ck_assert_uint_eq(last_fault().detail & FW_SENSOR_DETAIL_NOT_FITTED, FW_SENSOR_DETAIL_NOT_FITTED);
  ck_assert_uint_gt(board.calls, 5u); /* read() once per tick */
}
END_TEST

START_TEST(sensors_required_parameter) {
  start(0, FW_TIMEOUT_ZERO, 0);
  tick();
  ck_assert_ptr_nonnull(fw_param_by_name("sensors_required"));
  ck_assert_uint_eq(fw_param_by_id(FW_PARAM_SENSORS_REQUIRED)->id, FW_PARAM_SENSORS_REQUIRED);
  param_set(FW_PARAM_SENSORS_REQUIRED, 2.0f, 1); /* 0 or 1 only */
  param_set(FW_PARAM_SENSORS_REQUIRED, 0.5f, 2);
  tick();
  ck_assert_uint_eq(core.cfg.sensors_required, 0u);
  ck_assert_uint_eq(core.rejects[FW_REJ_RANGE], 2u);
  param_set(FW_PARAM_SENSORS_REQUIRED, 1.0f, 3);
  tick();
  ck_assert_uint_eq(core.cfg.sensors_required, 1u);
  float v = 0.0f;
  ck_assert_int_eq(fw_param_get(&core.params, &core.cfg, FW_PARAM_SENSORS_REQUIRED, &v),
                   FW_PARAM_OK);
  ck_assert(v == 1.0f);
  /* DriveTorque from the tick after the write (the write's own tick too) */
  ck_assert_uint_ge(fake_count(&hw, id_of(SPARKY_CAN_DRIVE_TORQUE_FRAME_ID)), 1u);
  /* the dividers still end at 53 */
  v = 9.0f;
  ck_assert_int_eq(
      fw_param_get(&core.params, &core.cfg, FW_PARAM_DIV_FIRST + FW_PER_COUNT - 1u, &v),
      FW_PARAM_OK);
  ck_assert(v == 1.0f);
  ck_assert_int_eq(fw_param_get(&core.params, &core.cfg, 63u, &v), FW_PARAM_UNKNOWN_ID);
}
END_TEST

/* sensors_required switched on by ParamSet (the node booted without it):
 * the same checks from then on. */
START_TEST(required_by_param_set_faults_when_stale) {
  start(0, FW_TIMEOUT_ZERO, 0);
  tick();
  param_set(FW_PARAM_SENSORS_REQUIRED, 1.0f, 1);
  tick();
  ck_assert_uint_eq(core.cfg.sensors_required, 1u);
  sample(1);
  torque_cmd(1.0, 1);
  tick();
  ck_assert_int_eq(core.state, FW_STATE_ACTIVE);
  for (uint8_t k = 0; k < 4; ++k) {
    torque_cmd(1.0, (uint8_t)(2 + k));
    tick();
  }
  ck_assert_int_eq(core.state, FW_STATE_FAULT);
  ck_assert_uint_eq(last_fault().code, FW_FAULT_SENSOR);
}
END_TEST

/* A rejected sample spoils its own tick only: the next valid one is fresh. */
START_TEST(rejected_sample_spoils_its_tick_only) {
  start(0, FW_TIMEOUT_ZERO, 0);
  tick();
  sample(1);
  tick();
  imu_raw(-32768, 0, 2, 0u);
  tick();
  unsigned fresh = 0;
  (void)fw_core_sensors(&core, &fresh);
  ck_assert_uint_eq(fresh, FW_SENSOR_WHEEL); /* the IMU's last valid one is young, but spoiled */
  imu(0.1, 0.0, 3, 0u);
  tick();
  (void)fw_core_sensors(&core, &fresh);
  ck_assert_uint_eq(fresh, BOTH);
}
END_TEST

Suite *sensors_suite(void);
Suite *sensors_suite(void) {
  Suite *s = suite_create(SPARKY_REAL_IS_FLOAT ? "firmware-sensors-f32" : "firmware-sensors");
  TCase *bus = tcase_create("bus");
  tcase_add_test(bus, bus_samples_decoded_and_fresh);
  tcase_add_test(bus, not_required_runs_without_sensors);
  tcase_add_test(bus, drive_torque_every_tick_when_required);
  tcase_add_test(bus, stopped_samples_fault_in_the_fourth_tick);
  tcase_add_test(bus, one_part_stale);
  tcase_add_test(bus, stale_fault_ramps_with_timeout_action_ramp);
  tcase_add_test(bus, repeated_seq_is_not_new);
  tcase_add_test(bus, never_received_faults_before_any_torque);
  tcase_add_test(bus, out_of_range_frame_rejected_and_faults);
  tcase_add_test(bus, short_sensor_frame_rejected_dlc);
  tcase_add_test(bus, sensors_required_parameter);
  tcase_add_test(bus, required_by_param_set_faults_when_stale);
  tcase_add_test(bus, rejected_sample_spoils_its_tick_only);
  suite_add_tcase(s, bus);
  TCase *brd = tcase_create("board");
  tcase_add_test(brd, board_fresh_stale_nan);
  tcase_add_test(brd, board_stops_out_of_range_future);
  tcase_add_test(brd, bus_frames_refused_while_board_is_source);
  tcase_add_test(brd, board_not_fitted_uses_the_bus);
  suite_add_tcase(s, brd);
  return s;
}
