/* test_closed.c - Check tests of the core's closed-loop (velocity) mode
 * against the fake hardware layer: a board sensor source fed each tick from
 * a simulated plant (the linear model about balance that
 * sparky_ctrl_plant_linear() gives, stepped here with the torque the node
 * applied), so that the loop is closed through the core.  Balancing from a
 * pitch offset, following a velocity set point, the watchdog's balanced
 * stop, Estop, the clamp and its limiter bits, the refusals (no gains,
 * gains that do not stabilise, no sensors, sensors lost), the gain
 * parameters; the push scenario (ctrl_scenario = 1: its plan by ParamSet,
 * a bad plan refused, the phases against a wall that stops the wheels, its
 * watchdog and Estop).  Built twice: double and float library builds. */
#include <check.h>
#include <math.h>
#include <string.h>

#include <sparky/ctrl.h>
#include <sparky/full.h>

#include "fake_hw.h"
#include "fw_core.h"
#include "sparky_can.h"
#include "sparky_params_default.h"

#define NODE 1u
#define TICK_HZ 1000u
#define TICK_US 1000u
#define DT_S 1.0e-3
#define BOTH (FW_SENSOR_IMU | FW_SENSOR_WHEEL)

/* The design `sparky-dyn gains` writes for data/sparky.params at 1000 Hz
 * (its default weights): inputs of the test, not results. */
static const float GAINS[4] = {-194.1538f, -142.6920f, -391.7788f, -78.96825f};

static fake_hw hw;
static fake_sensors board;
static fw_core core;
static sparky_ctrl_plant plant;
static double z[4]; /* x, v, phi, phi_dot of the simulated robot */
static uint8_t seq;
static sparky_real torque_max_seen;

static uint32_t id_of(uint32_t frame_id_node1) { return FW_FRAME_ID(NODE, frame_id_node1); }

static void push8(uint32_t frame_id_node1, const uint8_t d[8]) {
  fake_push(&hw, id_of(frame_id_node1), d, 8, 0);
}

static void start_with(const float K[4], uint8_t action) {
  fake_init(&hw);
  memset(&board, 0, sizeof board);
  fw_hw t = fake_table(&hw);
  fw_config cfg = fw_config_default(NODE, TICK_HZ);
  cfg.timeout_action = action;
  for (int i = 0; i < 4; ++i) {
    cfg.ctrl_K[i] = (sparky_real)K[i];
  }
  sparky_params p = SPARKY_PARAMS_DEFAULT_INIT;
  ck_assert_int_eq(fw_core_init(&core, &t, &cfg, &p, NULL), 0);
  fw_sensor_hw s = fake_sensor_table(&board);
  fw_core_attach_sensors(&core, &s);
  sparky_full_model fm;
  sparky_body_params b;
  sparky_body_params_default(&p, &b);
  ck_assert_uint_eq(sparky_full_model_init(&fm, &p, &b), 0u);
  ck_assert_uint_eq(sparky_ctrl_plant_linear(&fm, &plant), 0u);
  memset(z, 0, sizeof z);
  seq = 0u;
  torque_max_seen = 0;
}

static void start(void) { start_with(GAINS, FW_TIMEOUT_ZERO); }

/* The board measures the plant now (both parts, stamped with the tick's clock). */
static void measure(void) {
  board.ret = BOTH;
  board.hold = 1;
  board.next.imu_us = hw.now_us;
  board.next.wheel_us = hw.now_us;
  board.next.wheel_pos_m = (sparky_real)z[0];
  board.next.wheel_vel_mps = (sparky_real)z[1];
  board.next.pitch_rad = (sparky_real)z[2];
  board.next.pitch_rate_radps = (sparky_real)z[3];
}

static void deriv(const double s[4], double u, double d[4]) {
  for (int i = 0; i < 4; ++i) {
    d[i] = (double)plant.B[i] * u;
    for (int j = 0; j < 4; ++j) {
      d[i] += (double)plant.A[i][j] * s[j];
    }
  }
}

/* One tick of the plant at the torque held (zero-order hold), RK4. */
static void step_plant(double u) {
  double k1[4], k2[4], k3[4], k4[4], s[4];
  deriv(z, u, k1);
  for (int i = 0; i < 4; ++i)
    s[i] = z[i] + 0.5 * DT_S * k1[i];
  deriv(s, u, k2);
  for (int i = 0; i < 4; ++i)
    s[i] = z[i] + 0.5 * DT_S * k2[i];
  deriv(s, u, k3);
  for (int i = 0; i < 4; ++i)
    s[i] = z[i] + DT_S * k3[i];
  deriv(s, u, k4);
  for (int i = 0; i < 4; ++i)
    z[i] += DT_S / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]);
}

/* One closed-loop tick: measure, the node's tick, the plant at its torque. */
static void tick(void) {
  measure();
  fw_core_tick(&core);
  sparky_real a = hw.torque_Nm < 0 ? -hw.torque_Nm : hw.torque_Nm;
  torque_max_seen = a > torque_max_seen ? a : torque_max_seen;
  step_plant((double)hw.torque_Nm);
  hw.now_us += TICK_US;
}

static void velocity_cmd(double v) {
  struct sparky_can_command_t m;
  uint8_t d[8];
  sparky_can_command_init(&m);
  m.mode = FW_MODE_VELOCITY;
  m.seq = ++seq;
  m.velocity_setpoint = sparky_can_command_velocity_setpoint_encode((float)v);
  ck_assert_int_eq(sparky_can_command_pack(d, &m, 8), 8);
  push8(SPARKY_CAN_COMMAND_FRAME_ID, d);
}

/* n ticks with a velocity Command every 20 ticks (a host within its watchdog). */
static void drive(double v, unsigned n) {
  for (unsigned k = 0; k < n; ++k) {
    if (k % 20u == 0u) {
      velocity_cmd(v);
    }
    tick();
  }
}

static void idle_ticks(unsigned n) {
  for (unsigned k = 0; k < n; ++k) {
    tick();
  }
}

static unsigned faults_with(uint8_t code, uint8_t active) {
  unsigned n = 0;
  for (unsigned i = 0; i < hw.tx_count; ++i) {
    if (hw.tx[i].id != id_of(SPARKY_CAN_FAULT_FRAME_ID)) {
      continue;
    }
    struct sparky_can_fault_t m;
    ck_assert_int_eq(sparky_can_fault_unpack(&m, hw.tx[i].data, 8), 0);
    n += m.code == code && m.active == active;
  }
  return n;
}

static struct sparky_can_heartbeat_t last_heartbeat(void) {
  const fw_frame *f = fake_last(&hw, id_of(SPARKY_CAN_HEARTBEAT_FRAME_ID));
  ck_assert_ptr_nonnull(f);
  struct sparky_can_heartbeat_t m;
  ck_assert_int_eq(sparky_can_heartbeat_unpack(&m, f->data, 8), 0);
  return m;
}

START_TEST(balances_from_a_pitch_offset) {
  start();
  idle_ticks(2);
  ck_assert_uint_eq(core.ctrl_ok, 1u);
  z[2] = 0.05; /* leaning forward, at rest */
  drive(0.0, 3000);
  ck_assert_int_eq(core.state, FW_STATE_ACTIVE);
  ck_assert_uint_eq(core.cmd.mode, FW_MODE_VELOCITY);
  ck_assert(fabs(z[2]) < 1e-3);
  ck_assert(fabs(z[3]) < 1e-2);
  ck_assert(fabs(z[1]) < 1e-2);
  ck_assert(fabs(z[0]) < 0.5); /* it stepped under the lean and came back */
  ck_assert(torque_max_seen > (sparky_real)1.0f);
  ck_assert(torque_max_seen <= core.params.T_max_Nm);
  ck_assert_uint_eq(core.rejects[FW_REJ_RANGE], 0u);
  /* DriveTorque every tick of the closed loop */
  fake_clear_tx(&hw);
  drive(0.0, 100);
  ck_assert_uint_eq(fake_count(&hw, id_of(SPARKY_CAN_DRIVE_TORQUE_FRAME_ID)), 100u);
  ck_assert_uint_eq(last_heartbeat().control_mode, FW_MODE_VELOCITY);
}
END_TEST

START_TEST(follows_a_velocity_setpoint) {
  start();
  idle_ticks(2);
  drive(0.3, 6000);
  ck_assert_int_eq(core.state, FW_STATE_ACTIVE);
  ck_assert(fabs(z[1] - 0.3) < 0.01);
  ck_assert(fabs(z[2]) < 5e-3);
  ck_assert(z[0] > 1.0); /* it went forward */
  drive(-0.2, 6000);
  ck_assert(fabs(z[1] + 0.2) < 0.01);
  ck_assert(fabs(z[2]) < 5e-3);
}
END_TEST

static void balanced_stop(uint8_t action) {
  start_with(GAINS, action);
  idle_ticks(2);
  drive(0.3, 4000);
  ck_assert(fabs(z[1] - 0.3) < 0.02);
  /* the host stops talking: fault watchdog, but the robot keeps balancing */
  fake_clear_tx(&hw);
  idle_ticks(150);
  ck_assert_int_eq(core.state, FW_STATE_FAULT);
  ck_assert_uint_eq(faults_with(FW_FAULT_WATCHDOG, 1u), 1u);
  ck_assert_uint_eq(core.balancing, 1u);
  idle_ticks(5000);
  ck_assert_int_eq(core.state, FW_STATE_FAULT);
  ck_assert(fabs(z[1]) < 0.01); /* at rest */
  ck_assert(fabs(z[2]) < 5e-3); /* upright */
  ck_assert(hw.torque_calls > 0u);
  double x_hold = z[0];
  idle_ticks(1000);
  ck_assert(fabs(z[0] - x_hold) < 0.01); /* holding its place */
  fake_clear_tx(&hw);
  idle_ticks(100);
  ck_assert_uint_eq(fake_count(&hw, id_of(SPARKY_CAN_DRIVE_TORQUE_FRAME_ID)), 100u);
  /* ClearFaults ends the stop: IDLE, torque 0 */
  uint8_t d[8] = {0};
  push8(SPARKY_CAN_CLEAR_FAULTS_FRAME_ID, d);
  tick();
  ck_assert_int_eq(core.state, FW_STATE_IDLE);
  ck_assert_uint_eq(core.balancing, 0u);
  ck_assert(hw.torque_Nm == 0);
}

START_TEST(watchdog_is_a_balanced_stop) { balanced_stop(FW_TIMEOUT_ZERO); }
END_TEST

START_TEST(watchdog_balanced_stop_also_with_ramp_action) { balanced_stop(FW_TIMEOUT_RAMP); }
END_TEST

START_TEST(estop_is_torque_off_at_once) {
  start();
  idle_ticks(2);
  z[2] = 0.05;
  drive(0.0, 20);
  ck_assert(hw.torque_Nm != 0);
  uint8_t d[8] = {0};
  push8(SPARKY_CAN_ESTOP_FRAME_ID, d);
  tick();
  ck_assert_int_eq(core.state, FW_STATE_ESTOP);
  ck_assert(hw.torque_Nm == 0);
  /* also during a balanced stop */
  start();
  idle_ticks(2);
  z[2] = 0.05;
  drive(0.0, 20);
  idle_ticks(150);
  ck_assert_uint_eq(core.balancing, 1u);
  ck_assert(hw.torque_Nm != 0);
  push8(SPARKY_CAN_ESTOP_FRAME_ID, d);
  tick();
  ck_assert_int_eq(core.state, FW_STATE_ESTOP);
  ck_assert_uint_eq(core.balancing, 0u);
  ck_assert(hw.torque_Nm == 0);
  idle_ticks(5);
  ck_assert(hw.torque_Nm == 0);
}
END_TEST

START_TEST(clamped_torque_sets_the_limiter_bits) {
  start();
  idle_ticks(100); /* at rest, torque 0; the next heartbeat group is due at 100 ms */
  z[2] = 0.3;      /* far out: the law asks more than T_max */
  velocity_cmd(0.0);
  unsigned hb = fake_count(&hw, id_of(SPARKY_CAN_HEARTBEAT_FRAME_ID));
  tick();
  ck_assert_int_eq(core.state, FW_STATE_ACTIVE);
  sparky_real tmax = core.params.T_max_Nm;
  ck_assert(hw.torque_Nm == tmax || hw.torque_Nm == -tmax);
  ck_assert(fabs((double)core.ctrl_out.command_Nm) > (double)tmax);
  ck_assert_uint_eq(core.ctrl_out.limit_bits, SPARKY_FLAG_TORQUE);
  ck_assert_uint_eq(fake_count(&hw, id_of(SPARKY_CAN_HEARTBEAT_FRAME_ID)), hb + 1u);
  ck_assert_uint_eq(last_heartbeat().limiter_bits, SPARKY_FLAG_TORQUE & 0x3FFFu);
  /* within a small offset nothing clamps */
  start();
  idle_ticks(2);
  z[2] = 0.01;
  velocity_cmd(0.0);
  tick();
  ck_assert_uint_eq(core.ctrl_out.limit_bits, 0u);
  ck_assert(hw.torque_Nm == core.ctrl_out.command_Nm);
}
END_TEST

START_TEST(refused_without_gains) {
  static const float zero[4] = {0.0f, 0.0f, 0.0f, 0.0f};
  start_with(zero, FW_TIMEOUT_ZERO);
  idle_ticks(2);
  ck_assert_uint_eq(core.ctrl_ok, 0u);
  velocity_cmd(0.0);
  tick();
  ck_assert_uint_eq(core.rejects[FW_REJ_RANGE], 1u);
  ck_assert_int_eq(core.state, FW_STATE_IDLE);
  ck_assert(hw.torque_Nm == 0);
  /* gains of the wrong sign do not stabilise: refused too */
  static const float wrong[4] = {194.15f, 142.69f, 391.78f, 78.97f};
  start_with(wrong, FW_TIMEOUT_ZERO);
  idle_ticks(2);
  ck_assert_uint_eq(core.ctrl_ok, 0u);
  velocity_cmd(0.0);
  tick();
  ck_assert_uint_eq(core.rejects[FW_REJ_RANGE], 1u);
  ck_assert_int_eq(core.state, FW_STATE_IDLE);
  /* without the pitch-rate gain the loop is not damped: refused */
  const float no_damping[4] = {GAINS[0], GAINS[1], GAINS[2], 0.0f};
  start_with(no_damping, FW_TIMEOUT_ZERO);
  idle_ticks(2);
  ck_assert_uint_eq(core.ctrl_ok, 0u);
}
END_TEST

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

START_TEST(gains_by_param_set) {
  static const float zero[4] = {0.0f, 0.0f, 0.0f, 0.0f};
  start_with(zero, FW_TIMEOUT_ZERO);
  idle_ticks(2);
  for (uint8_t i = 0; i < 4u; ++i) {
    ck_assert_uint_eq(core.ctrl_ok, 0u);
    param_set((uint8_t)(FW_PARAM_K_X + i), GAINS[i], i);
    tick();
  }
  ck_assert_uint_eq(core.ctrl_ok, 1u);
  float v = 0.0f;
  ck_assert_int_eq(fw_param_get(&core.params, &core.cfg, FW_PARAM_K_PHI, &v), FW_PARAM_OK);
  ck_assert(v == GAINS[2]);
  ck_assert_int_eq(fw_param_get(&core.params, &core.cfg, FW_PARAM_CTRL_ACCEL_MAX, &v), FW_PARAM_OK);
  ck_assert(v == 0.5f);
  ck_assert_ptr_nonnull(fw_param_by_name("K_phi_dot"));
  /* the ramp's limits */
  param_set(FW_PARAM_CTRL_ACCEL_MAX, 0.0f, 9);
  tick();
  ck_assert_uint_eq(core.rejects[FW_REJ_RANGE], 1u);
  param_set(FW_PARAM_CTRL_ACCEL_MAX, 2.0f, 10);
  tick();
  ck_assert(core.ctrl_cfg.accel_max_mps2 == (sparky_real)2.0f);
  /* refused while ACTIVE, as every ParamSet */
  drive(0.0, 20);
  ck_assert_int_eq(core.state, FW_STATE_ACTIVE);
  param_set(FW_PARAM_K_X, 0.0f, 11);
  tick();
  ck_assert_uint_eq(core.rejects[FW_REJ_STATE], 1u);
  ck_assert_uint_eq(core.ctrl_ok, 1u);
}
END_TEST

/* Ticks without a sample from the board. */
static void blind_ticks(int ret, unsigned n) {
  for (unsigned k = 0; k < n; ++k) {
    board.ret = ret;
    board.hold = 1;
    fw_core_tick(&core);
    hw.now_us += TICK_US;
  }
}

/* A configuration that fails the boot checks is replaced by the defaults,
 * whose gains are none: its own gains never drive the robot. */
START_TEST(gains_of_a_rejected_config_not_used) {
  fake_init(&hw);
  memset(&board, 0, sizeof board);
  fw_hw t = fake_table(&hw);
  fw_config cfg = fw_config_default(NODE, TICK_HZ);
  for (int i = 0; i < 4; ++i) {
    cfg.ctrl_K[i] = (sparky_real)GAINS[i];
  }
  cfg.watchdog_s = 0; /* invalid */
  sparky_params p = SPARKY_PARAMS_DEFAULT_INIT;
  ck_assert_int_eq(fw_core_init(&core, &t, &cfg, &p, NULL), 0);
  fw_sensor_hw s = fake_sensor_table(&board);
  fw_core_attach_sensors(&core, &s);
  memset(z, 0, sizeof z);
  idle_ticks(2);
  ck_assert_int_eq(core.state, FW_STATE_FAULT);
  ck_assert_uint_eq(core.ctrl_ok, 0u);
  uint8_t d[8] = {0};
  push8(SPARKY_CAN_CLEAR_FAULTS_FRAME_ID, d);
  tick();
  ck_assert_int_eq(core.state, FW_STATE_IDLE);
  velocity_cmd(0.0);
  tick();
  ck_assert_uint_eq(core.rejects[FW_REJ_RANGE], 1u);
  ck_assert_int_eq(core.state, FW_STATE_IDLE);
}
END_TEST

START_TEST(refused_without_fresh_sensors) {
  start();
  blind_ticks(FW_SENSOR_NOT_FITTED, 2); /* no sensor at all */
  velocity_cmd(0.0);
  blind_ticks(FW_SENSOR_NOT_FITTED, 1);
  ck_assert_int_eq(core.state, FW_STATE_FAULT);
  ck_assert_uint_eq(faults_with(FW_FAULT_SENSOR, 1u), 1u);
  ck_assert(hw.torque_Nm == 0);
  ck_assert_uint_eq(core.balancing, 0u);
  ck_assert_uint_ne(core.fault_bits & (1u << (FW_FAULT_SENSOR - 1)), 0u);
  /* samples a few ticks old are still fresh; older ones are not */
  start();
  idle_ticks(2);
  blind_ticks(0, 4);
  velocity_cmd(0.0);
  blind_ticks(0, 1);
  ck_assert_int_eq(core.state, FW_STATE_FAULT);
  ck_assert(hw.torque_Nm == 0);
}
END_TEST

START_TEST(sensors_lost_in_closed_loop_fault) {
  start();
  idle_ticks(2);
  drive(0.2, 500);
  ck_assert_int_eq(core.state, FW_STATE_ACTIVE);
  /* the samples stop: stale in the fourth tick */
  for (unsigned k = 0; k < 4u; ++k) {
    if (k == 0u) {
      velocity_cmd(0.2);
    }
    board.ret = 0;
    board.hold = 0;
    fw_core_tick(&core);
    hw.now_us += TICK_US;
  }
  ck_assert_int_eq(core.state, FW_STATE_FAULT);
  ck_assert_uint_eq(faults_with(FW_FAULT_SENSOR, 1u), 1u);
  ck_assert(hw.torque_Nm == 0);
  /* and in the balanced stop, too */
  start();
  idle_ticks(2);
  drive(0.0, 20);
  idle_ticks(150);
  ck_assert_uint_eq(core.balancing, 1u);
  for (unsigned k = 0; k < 4u; ++k) {
    board.ret = 0;
    board.hold = 0;
    fw_core_tick(&core);
    hw.now_us += TICK_US;
  }
  ck_assert_uint_eq(faults_with(FW_FAULT_SENSOR, 1u), 1u);
  ck_assert_uint_eq(core.balancing, 0u);
  ck_assert(hw.torque_Nm == 0);
}
END_TEST

START_TEST(torque_mode_unchanged_after_closed_loop) {
  start();
  idle_ticks(2);
  drive(0.0, 20);
  /* back to idle: torque 0, the controller off */
  struct sparky_can_command_t m;
  uint8_t d[8];
  sparky_can_command_init(&m);
  m.mode = FW_MODE_IDLE;
  m.seq = ++seq;
  ck_assert_int_eq(sparky_can_command_pack(d, &m, 8), 8);
  push8(SPARKY_CAN_COMMAND_FRAME_ID, d);
  tick();
  ck_assert_int_eq(core.state, FW_STATE_IDLE);
  ck_assert(hw.torque_Nm == 0);
  unsigned n = fake_count(&hw, id_of(SPARKY_CAN_DRIVE_TORQUE_FRAME_ID));
  idle_ticks(5);
  ck_assert_uint_eq(fake_count(&hw, id_of(SPARKY_CAN_DRIVE_TORQUE_FRAME_ID)), n);
}
END_TEST

/* ---- the push scenario (ctrl_scenario = 1) ---------------------------------- */

#define WALL_M 0.3 /* the box's face ahead of the robot at the start */

static int wall_on;
static unsigned wall_hits; /* ticks that ended at the wall */

/* One closed-loop tick against the plant with a wall at WALL_M when
 * wall_on: a box that does not move (the scripted contact: the wheels
 * stop there). */
static void tick_wall(void) {
  tick();
  if (wall_on && z[0] >= WALL_M) {
    z[0] = WALL_M;
    z[1] = z[1] > 0.0 ? 0.0 : z[1];
    ++wall_hits;
  }
}

/* n ticks of the scenario, a Command every 20 (any velocity: not used). */
static void push_ticks(unsigned n) {
  for (unsigned k = 0; k < n; ++k) {
    if (k % 20u == 0u) {
      velocity_cmd(0.0);
    }
    tick_wall();
  }
}

/* IDLE with ctrl_scenario = 1 (and push_arm when arm >= 0). */
static void start_push(float arm) {
  start();
  wall_on = 0;
  wall_hits = 0u;
  idle_ticks(2);
  param_set(FW_PARAM_CTRL_SCENARIO, 1.0f, 1);
  if (arm >= 0.0f) {
    param_set(FW_PARAM_PUSH_ARM, arm, 2);
  }
  idle_ticks(1);
  ck_assert_uint_eq(core.cfg.ctrl_scenario, FW_SCENARIO_PUSH);
}

START_TEST(push_plan_by_param_set) {
  start();
  idle_ticks(2);
  ck_assert_uint_eq(core.push_ok, 0u); /* drive by default: no plan */
  param_set(FW_PARAM_CTRL_SCENARIO, 1.0f, 1);
  param_set(FW_PARAM_PUSH_DISTANCE, 0.5f, 2);
  idle_ticks(1);
  ck_assert_uint_eq(core.push_ok, 1u);
  ck_assert_uint_eq(core.push_plan.lean_ok, 1u);
  ck_assert(fabs((double)core.push_plan.arm_rad - 1.0) < 1e-6);
  ck_assert(fabs((double)core.push_plan.distance_m - 0.5) < 1e-6);
  ck_assert(core.push_plan.lean_hi_rad > core.push_plan.lean_lo_rad);
  float v = 0.0f;
  ck_assert_int_eq(fw_param_get(&core.params, &core.cfg, FW_PARAM_PUSH_DISTANCE, &v), FW_PARAM_OK);
  ck_assert(fabs((double)v - 0.5) < 1e-6);
  /* out of its limits: refused, the plan kept */
  unsigned rej = core.rejects[FW_REJ_RANGE];
  param_set(FW_PARAM_CTRL_SCENARIO, 2.0f, 3);
  param_set(FW_PARAM_PUSH_DISTANCE, 0.05f, 4);
  param_set(FW_PARAM_PUSH_ARM, -0.1f, 5);
  idle_ticks(1);
  ck_assert_uint_eq(core.rejects[FW_REJ_RANGE], rej + 3u);
  ck_assert_uint_eq(core.cfg.ctrl_scenario, FW_SCENARIO_PUSH);
  ck_assert_uint_eq(core.push_ok, 1u);
  /* back to drive: velocity mode as before */
  param_set(FW_PARAM_CTRL_SCENARIO, 0.0f, 6);
  idle_ticks(1);
  ck_assert_uint_eq(core.push_ok, 0u);
  drive(0.2, 3000);
  ck_assert_int_eq(core.state, FW_STATE_ACTIVE);
  ck_assert_uint_eq(core.ctrl.phase, SPARKY_CTRL_DRIVE);
  ck_assert(fabs(z[1] - 0.2) < 0.02);
}
END_TEST

START_TEST(push_bad_plan_refused) {
  start_push(3.0f); /* an arm for which no lean holds the hand in its cone */
  ck_assert_uint_eq(core.push_plan.lean_ok, 0u);
  ck_assert_uint_eq(core.push_ok, 0u);
  unsigned rej = core.rejects[FW_REJ_RANGE];
  velocity_cmd(0.0);
  tick();
  ck_assert_int_eq(core.state, FW_STATE_IDLE);
  ck_assert_uint_eq(core.rejects[FW_REJ_RANGE], rej + 1u);
  ck_assert(hw.torque_Nm == 0);
  /* a good arm: accepted */
  param_set(FW_PARAM_PUSH_ARM, 1.0f, 9);
  idle_ticks(1);
  ck_assert_uint_eq(core.push_ok, 1u);
  velocity_cmd(0.0);
  tick();
  ck_assert_int_eq(core.state, FW_STATE_ACTIVE);
}
END_TEST

START_TEST(push_phases_from_a_scripted_contact) {
  start_push(-1.0f);
  wall_on = 1;
  push_ticks(1);
  ck_assert_int_eq(core.state, FW_STATE_ACTIVE);
  ck_assert_uint_eq(core.ctrl.phase, SPARKY_CTRL_APPROACH);
  /* approaching at the contact speed, balanced, no contact yet */
  push_ticks(2000);
  ck_assert_uint_eq(core.ctrl.phase, SPARKY_CTRL_APPROACH);
  ck_assert(fabs(z[1] - 0.1) < 0.01);
  ck_assert(fabs(z[2]) < 0.02);
  ck_assert_uint_eq(core.ctrl_out.contact, 0u);
  ck_assert(z[0] < WALL_M);
  ck_assert_uint_eq(wall_hits, 0u);
  /* the wall stops the wheels: the contact is detected from the sensors
   * and the supervisor leans onto the box */
  unsigned k = 0;
  while (core.ctrl.phase == SPARKY_CTRL_APPROACH && k < 3000u) {
    push_ticks(1);
    ++k;
  }
  ck_assert_uint_eq(core.ctrl.phase, SPARKY_CTRL_PUSH);
  /* detected after the wall stopped the wheels, not before, the robot
   * still at it */
  ck_assert_uint_gt(wall_hits, 0u);
  ck_assert_msg(fabs(z[0] - WALL_M) < 0.01, "x %g v %g phi %g k %u", z[0], z[1], z[2], k);
  ck_assert(core.push.t_push_s > 0);
  ck_assert_uint_eq(core.ctrl_out.contact, 1u);
  ck_assert_int_eq(core.state, FW_STATE_ACTIVE);
  ck_assert(hw.torque_Nm == hw.torque_Nm);
  ck_assert_uint_eq(fake_count(&hw, id_of(SPARKY_CAN_DRIVE_TORQUE_FRAME_ID)) > 0u, 1u);
  ck_assert_uint_eq(last_heartbeat().control_mode, FW_MODE_VELOCITY);
  /* a box that does not move: the pitch leaves the plan's lean, the push
   * is aborted (and says so), released, the robot backs away and balances */
  k = 0;
  while (core.ctrl.phase != SPARKY_CTRL_BALANCE && k < 20000u) {
    push_ticks(1);
    ++k;
  }
  ck_assert_uint_eq(core.ctrl.phase, SPARKY_CTRL_BALANCE);
  ck_assert_uint_eq(core.push.aborted, 1u);
  ck_assert(core.push.t_release_s > core.push.t_push_s);
  ck_assert(core.push.t_back_s > core.push.t_release_s);
  ck_assert(core.push.t_balance_s > core.push.t_back_s);
  ck_assert(z[0] < WALL_M - 0.1); /* backed away */
  push_ticks(3000);
  ck_assert_int_eq(core.state, FW_STATE_ACTIVE);
  ck_assert(fabs(z[1]) < 0.02);
  ck_assert(fabs(z[2]) < 0.01);
}
END_TEST

START_TEST(push_watchdog_is_a_balanced_stop) {
  start_push(-1.0f);
  push_ticks(1500); /* approaching */
  ck_assert_uint_eq(core.ctrl.phase, SPARKY_CTRL_APPROACH);
  ck_assert(z[1] > 0.05);
  idle_ticks(150); /* the host stops talking */
  ck_assert_int_eq(core.state, FW_STATE_FAULT);
  ck_assert_uint_eq(faults_with(FW_FAULT_WATCHDOG, 1u), 1u);
  ck_assert_uint_eq(core.balancing, 1u);
  ck_assert_uint_eq(core.ctrl.phase, SPARKY_CTRL_BALANCE);
  idle_ticks(5000);
  ck_assert(fabs(z[1]) < 0.01); /* at rest */
  ck_assert(fabs(z[2]) < 5e-3); /* upright */
  double x_hold = z[0];
  idle_ticks(1000);
  ck_assert(fabs(z[0] - x_hold) < 0.01);
  ck_assert(hw.torque_calls > 0u);
  /* the controller's constants stay during the stop */
  unsigned rej = core.rejects[FW_REJ_STATE];
  param_set(FW_PARAM_PUSH_ARM, 0.5f, 7);
  tick();
  ck_assert_uint_eq(core.rejects[FW_REJ_STATE], rej + 1u);
  ck_assert(fabs((double)core.cfg.push_arm_rad - 1.0) < 1e-6);
  /* Estop: torque off at once */
  uint8_t d[8] = {0};
  push8(SPARKY_CAN_ESTOP_FRAME_ID, d);
  tick();
  ck_assert_int_eq(core.state, FW_STATE_ESTOP);
  ck_assert_uint_eq(core.balancing, 0u);
  ck_assert(hw.torque_Nm == 0);
}
END_TEST

START_TEST(push_estop_is_torque_off_at_once) {
  start_push(-1.0f);
  wall_on = 1;
  push_ticks(4000); /* in contact, leaning on the box */
  ck_assert_uint_eq(core.ctrl.phase >= SPARKY_CTRL_PUSH, 1u);
  ck_assert(hw.torque_Nm != 0);
  uint8_t d[8] = {0};
  push8(SPARKY_CAN_ESTOP_FRAME_ID, d);
  tick_wall();
  ck_assert_int_eq(core.state, FW_STATE_ESTOP);
  ck_assert(hw.torque_Nm == 0);
  idle_ticks(5);
  ck_assert(hw.torque_Nm == 0);
}
END_TEST

Suite *closed_suite(void);
Suite *closed_suite(void) {
  Suite *s = suite_create(SPARKY_REAL_IS_FLOAT ? "firmware-closed-f32" : "firmware-closed");
  TCase *tc = tcase_create("closed");
  tcase_set_timeout(tc, 30);
  tcase_add_test(tc, balances_from_a_pitch_offset);
  tcase_add_test(tc, follows_a_velocity_setpoint);
  tcase_add_test(tc, watchdog_is_a_balanced_stop);
  tcase_add_test(tc, watchdog_balanced_stop_also_with_ramp_action);
  tcase_add_test(tc, estop_is_torque_off_at_once);
  tcase_add_test(tc, clamped_torque_sets_the_limiter_bits);
  tcase_add_test(tc, refused_without_gains);
  tcase_add_test(tc, gains_by_param_set);
  tcase_add_test(tc, gains_of_a_rejected_config_not_used);
  tcase_add_test(tc, refused_without_fresh_sensors);
  tcase_add_test(tc, sensors_lost_in_closed_loop_fault);
  tcase_add_test(tc, torque_mode_unchanged_after_closed_loop);
  tcase_add_test(tc, push_plan_by_param_set);
  tcase_add_test(tc, push_bad_plan_refused);
  tcase_add_test(tc, push_phases_from_a_scripted_contact);
  tcase_add_test(tc, push_watchdog_is_a_balanced_stop);
  tcase_add_test(tc, push_estop_is_torque_off_at_once);
  suite_add_tcase(s, tc);
  return s;
}
