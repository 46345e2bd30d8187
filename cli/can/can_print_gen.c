/* can_print_gen.c - GENERATED from data/sparky.dbc by cli/can/gen_print.py; do not edit
 * (run `make regen`).  See can_print_gen.h. */
#include "can_print_gen.h"

#include <stdio.h>

#include "../../firmware/proto/sparky_can.h"

/* Append to buf[0..n), keeping it terminated; k counts what fits. */
#define ADD(...)                                                          \
  do {                                                                    \
    if (k < n) {                                                          \
      int r_ = snprintf(buf + k, n - k, __VA_ARGS__);                     \
      k = r_ < 0 ? n : (k + (size_t)r_ >= n ? n - 1 : k + (size_t)r_);   \
    }                                                                     \
  } while (0)

/* The mark after a value: "!" outside its DBC range, counted in *bad. */
static const char *range_mark(int *bad, int in_range) {
  if (!in_range) {
    ++*bad;
    return "!";
  }
  return "";
}

static int fmt_estop_broadcast(const uint8_t *d, char *buf, size_t n) {
  struct sparky_can_estop_broadcast_t m;
  size_t k = 0;
  int bad = 0;
  if (sparky_can_estop_broadcast_unpack(&m, d, 8) != 0) {
    return -2;
  }
  ADD(" Source=%llu%s", (unsigned long long)m.source, range_mark(&bad, sparky_can_estop_broadcast_source_is_in_range(m.source)));
  return bad;
}

static int fmt_sync(const uint8_t *d, char *buf, size_t n) {
  struct sparky_can_sync_t m;
  size_t k = 0;
  int bad = 0;
  if (sparky_can_sync_unpack(&m, d, 8) != 0) {
    return -2;
  }
  ADD(" TickCount=%llu%s", (unsigned long long)m.tick_count, range_mark(&bad, sparky_can_sync_tick_count_is_in_range(m.tick_count)));
  ADD(" PeriodUs=%lluus%s", (unsigned long long)m.period_us, range_mark(&bad, sparky_can_sync_period_us_is_in_range(m.period_us)));
  return bad;
}

static int fmt_estop(const uint8_t *d, char *buf, size_t n) {
  struct sparky_can_estop_t m;
  size_t k = 0;
  int bad = 0;
  if (sparky_can_estop_unpack(&m, d, 8) != 0) {
    return -2;
  }
  ADD(" Source=%llu%s", (unsigned long long)m.source, range_mark(&bad, sparky_can_estop_source_is_in_range(m.source)));
  return bad;
}

static int fmt_fault(const uint8_t *d, char *buf, size_t n) {
  struct sparky_can_fault_t m;
  size_t k = 0;
  int bad = 0;
  if (sparky_can_fault_unpack(&m, d, 8) != 0) {
    return -2;
  }
  switch ((long long)m.code) {
  case 0: ADD(" Code=%s%s", "none", range_mark(&bad, sparky_can_fault_code_is_in_range(m.code))); break;
  case 1: ADD(" Code=%s%s", "watchdog", range_mark(&bad, sparky_can_fault_code_is_in_range(m.code))); break;
  case 2: ADD(" Code=%s%s", "params_invalid", range_mark(&bad, sparky_can_fault_code_is_in_range(m.code))); break;
  case 3: ADD(" Code=%s%s", "bus_off", range_mark(&bad, sparky_can_fault_code_is_in_range(m.code))); break;
  case 4: ADD(" Code=%s%s", "numeric", range_mark(&bad, sparky_can_fault_code_is_in_range(m.code))); break;
  case 5: ADD(" Code=%s%s", "sensor", range_mark(&bad, sparky_can_fault_code_is_in_range(m.code))); break;
  default: ADD(" Code=%lld%s", (long long)m.code, range_mark(&bad, sparky_can_fault_code_is_in_range(m.code))); break;
  }
  ADD(" Active=%llu%s", (unsigned long long)m.active, range_mark(&bad, sparky_can_fault_active_is_in_range(m.active)));
  ADD(" FaultBits=%llu%s", (unsigned long long)m.fault_bits, range_mark(&bad, sparky_can_fault_fault_bits_is_in_range(m.fault_bits)));
  ADD(" FaultSeq=%llu%s", (unsigned long long)m.fault_seq, range_mark(&bad, sparky_can_fault_fault_seq_is_in_range(m.fault_seq)));
  ADD(" Detail=%llu%s", (unsigned long long)m.detail, range_mark(&bad, sparky_can_fault_detail_is_in_range(m.detail)));
  return bad;
}

static int fmt_heartbeat(const uint8_t *d, char *buf, size_t n) {
  struct sparky_can_heartbeat_t m;
  size_t k = 0;
  int bad = 0;
  if (sparky_can_heartbeat_unpack(&m, d, 8) != 0) {
    return -2;
  }
  switch ((long long)m.state) {
  case 0: ADD(" State=%s%s", "boot", range_mark(&bad, sparky_can_heartbeat_state_is_in_range(m.state))); break;
  case 1: ADD(" State=%s%s", "idle", range_mark(&bad, sparky_can_heartbeat_state_is_in_range(m.state))); break;
  case 2: ADD(" State=%s%s", "active", range_mark(&bad, sparky_can_heartbeat_state_is_in_range(m.state))); break;
  case 3: ADD(" State=%s%s", "fault", range_mark(&bad, sparky_can_heartbeat_state_is_in_range(m.state))); break;
  case 4: ADD(" State=%s%s", "estop", range_mark(&bad, sparky_can_heartbeat_state_is_in_range(m.state))); break;
  default: ADD(" State=%lld%s", (long long)m.state, range_mark(&bad, sparky_can_heartbeat_state_is_in_range(m.state))); break;
  }
  switch ((long long)m.control_mode) {
  case 0: ADD(" ControlMode=%s%s", "idle", range_mark(&bad, sparky_can_heartbeat_control_mode_is_in_range(m.control_mode))); break;
  case 1: ADD(" ControlMode=%s%s", "torque", range_mark(&bad, sparky_can_heartbeat_control_mode_is_in_range(m.control_mode))); break;
  case 2: ADD(" ControlMode=%s%s", "accel", range_mark(&bad, sparky_can_heartbeat_control_mode_is_in_range(m.control_mode))); break;
  case 3: ADD(" ControlMode=%s%s", "velocity", range_mark(&bad, sparky_can_heartbeat_control_mode_is_in_range(m.control_mode))); break;
  default: ADD(" ControlMode=%lld%s", (long long)m.control_mode, range_mark(&bad, sparky_can_heartbeat_control_mode_is_in_range(m.control_mode))); break;
  }
  ADD(" WatchdogExpired=%llu%s", (unsigned long long)m.watchdog_expired, range_mark(&bad, sparky_can_heartbeat_watchdog_expired_is_in_range(m.watchdog_expired)));
  ADD(" HbSeq=%llu%s", (unsigned long long)m.hb_seq, range_mark(&bad, sparky_can_heartbeat_hb_seq_is_in_range(m.hb_seq)));
  ADD(" CmdSeqEcho=%llu%s", (unsigned long long)m.cmd_seq_echo, range_mark(&bad, sparky_can_heartbeat_cmd_seq_echo_is_in_range(m.cmd_seq_echo)));
  ADD(" FaultBits=%llu%s", (unsigned long long)m.fault_bits, range_mark(&bad, sparky_can_heartbeat_fault_bits_is_in_range(m.fault_bits)));
  ADD(" LimiterBits=%llu%s", (unsigned long long)m.limiter_bits, range_mark(&bad, sparky_can_heartbeat_limiter_bits_is_in_range(m.limiter_bits)));
  ADD(" Uptime=%.6gs%s", (double)sparky_can_heartbeat_uptime_decode(m.uptime), range_mark(&bad, sparky_can_heartbeat_uptime_is_in_range(m.uptime)));
  return bad;
}

static int fmt_command(const uint8_t *d, char *buf, size_t n) {
  struct sparky_can_command_t m;
  size_t k = 0;
  int bad = 0;
  if (sparky_can_command_unpack(&m, d, 8) != 0) {
    return -2;
  }
  switch ((long long)m.mode) {
  case 0: ADD(" Mode=%s%s", "idle", range_mark(&bad, sparky_can_command_mode_is_in_range(m.mode))); break;
  case 1: ADD(" Mode=%s%s", "torque", range_mark(&bad, sparky_can_command_mode_is_in_range(m.mode))); break;
  case 2: ADD(" Mode=%s%s", "accel", range_mark(&bad, sparky_can_command_mode_is_in_range(m.mode))); break;
  case 3: ADD(" Mode=%s%s", "velocity", range_mark(&bad, sparky_can_command_mode_is_in_range(m.mode))); break;
  default: ADD(" Mode=%lld%s", (long long)m.mode, range_mark(&bad, sparky_can_command_mode_is_in_range(m.mode))); break;
  }
  switch ((long long)m.contact_mode) {
  case 0: ADD(" ContactMode=%s%s", "push", range_mark(&bad, sparky_can_command_contact_mode_is_in_range(m.contact_mode))); break;
  case 1: ADD(" ContactMode=%s%s", "lift_push", range_mark(&bad, sparky_can_command_contact_mode_is_in_range(m.contact_mode))); break;
  case 2: ADD(" ContactMode=%s%s", "lift_pull", range_mark(&bad, sparky_can_command_contact_mode_is_in_range(m.contact_mode))); break;
  default: ADD(" ContactMode=%lld%s", (long long)m.contact_mode, range_mark(&bad, sparky_can_command_contact_mode_is_in_range(m.contact_mode))); break;
  }
  switch ((long long)m.direction) {
  case 0: ADD(" Direction=%s%s", "rest", range_mark(&bad, sparky_can_command_direction_is_in_range(m.direction))); break;
  case 1: ADD(" Direction=%s%s", "forward", range_mark(&bad, sparky_can_command_direction_is_in_range(m.direction))); break;
  case 2: ADD(" Direction=%s%s", "backward", range_mark(&bad, sparky_can_command_direction_is_in_range(m.direction))); break;
  default: ADD(" Direction=%lld%s", (long long)m.direction, range_mark(&bad, sparky_can_command_direction_is_in_range(m.direction))); break;
  }
  ADD(" Seq=%llu%s", (unsigned long long)m.seq, range_mark(&bad, sparky_can_command_seq_is_in_range(m.seq)));
  if (m.mode == 1) {
    ADD(" TorqueSetpoint=%.6gNm%s", (double)sparky_can_command_torque_setpoint_decode(m.torque_setpoint), range_mark(&bad, sparky_can_command_torque_setpoint_is_in_range(m.torque_setpoint)));
  }
  if (m.mode == 2) {
    ADD(" AccelSetpoint=%.6gm/s^2%s", (double)sparky_can_command_accel_setpoint_decode(m.accel_setpoint), range_mark(&bad, sparky_can_command_accel_setpoint_is_in_range(m.accel_setpoint)));
  }
  if (m.mode == 3) {
    ADD(" VelocitySetpoint=%.6gm/s%s", (double)sparky_can_command_velocity_setpoint_decode(m.velocity_setpoint), range_mark(&bad, sparky_can_command_velocity_setpoint_is_in_range(m.velocity_setpoint)));
  }
  if (m.mode == 1 || m.mode == 2) {
    ADD(" Theta=%.6grad%s", (double)sparky_can_command_theta_decode(m.theta), range_mark(&bad, sparky_can_command_theta_is_in_range(m.theta)));
    ADD(" Phi=%.6grad%s", (double)sparky_can_command_phi_decode(m.phi), range_mark(&bad, sparky_can_command_phi_is_in_range(m.phi)));
  }
  return bad;
}

static int fmt_clear_faults(const uint8_t *d, char *buf, size_t n) {
  struct sparky_can_clear_faults_t m;
  size_t k = 0;
  int bad = 0;
  if (sparky_can_clear_faults_unpack(&m, d, 8) != 0) {
    return -2;
  }
  ADD(" ClearEstop=%llu%s", (unsigned long long)m.clear_estop, range_mark(&bad, sparky_can_clear_faults_clear_estop_is_in_range(m.clear_estop)));
  return bad;
}

static int fmt_param_set(const uint8_t *d, char *buf, size_t n) {
  struct sparky_can_param_set_t m;
  size_t k = 0;
  int bad = 0;
  if (sparky_can_param_set_unpack(&m, d, 8) != 0) {
    return -2;
  }
  switch ((long long)m.param_id) {
  case 0: ADD(" ParamId=%s%s", "m1", range_mark(&bad, sparky_can_param_set_param_id_is_in_range(m.param_id))); break;
  case 1: ADD(" ParamId=%s%s", "m2", range_mark(&bad, sparky_can_param_set_param_id_is_in_range(m.param_id))); break;
  case 2: ADD(" ParamId=%s%s", "M", range_mark(&bad, sparky_can_param_set_param_id_is_in_range(m.param_id))); break;
  case 3: ADD(" ParamId=%s%s", "r1", range_mark(&bad, sparky_can_param_set_param_id_is_in_range(m.param_id))); break;
  case 4: ADD(" ParamId=%s%s", "r2", range_mark(&bad, sparky_can_param_set_param_id_is_in_range(m.param_id))); break;
  case 5: ADD(" ParamId=%s%s", "l2", range_mark(&bad, sparky_can_param_set_param_id_is_in_range(m.param_id))); break;
  case 6: ADD(" ParamId=%s%s", "mu3", range_mark(&bad, sparky_can_param_set_param_id_is_in_range(m.param_id))); break;
  case 7: ADD(" ParamId=%s%s", "g", range_mark(&bad, sparky_can_param_set_param_id_is_in_range(m.param_id))); break;
  case 8: ADD(" ParamId=%s%s", "e_x", range_mark(&bad, sparky_can_param_set_param_id_is_in_range(m.param_id))); break;
  case 9: ADD(" ParamId=%s%s", "e_y", range_mark(&bad, sparky_can_param_set_param_id_is_in_range(m.param_id))); break;
  case 10: ADD(" ParamId=%s%s", "l_L", range_mark(&bad, sparky_can_param_set_param_id_is_in_range(m.param_id))); break;
  case 11: ADD(" ParamId=%s%s", "mu_w", range_mark(&bad, sparky_can_param_set_param_id_is_in_range(m.param_id))); break;
  case 12: ADD(" ParamId=%s%s", "mu_L", range_mark(&bad, sparky_can_param_set_param_id_is_in_range(m.param_id))); break;
  case 13: ADD(" ParamId=%s%s", "T_max", range_mark(&bad, sparky_can_param_set_param_id_is_in_range(m.param_id))); break;
  case 14: ADD(" ParamId=%s%s", "eq6_inertia", range_mark(&bad, sparky_can_param_set_param_id_is_in_range(m.param_id))); break;
  case 32: ADD(" ParamId=%s%s", "watchdog_s", range_mark(&bad, sparky_can_param_set_param_id_is_in_range(m.param_id))); break;
  case 33: ADD(" ParamId=%s%s", "timeout_action", range_mark(&bad, sparky_can_param_set_param_id_is_in_range(m.param_id))); break;
  case 34: ADD(" ParamId=%s%s", "stop_ramp_Nmps", range_mark(&bad, sparky_can_param_set_param_id_is_in_range(m.param_id))); break;
  case 35: ADD(" ParamId=%s%s", "telemetry_hz", range_mark(&bad, sparky_can_param_set_param_id_is_in_range(m.param_id))); break;
  case 36: ADD(" ParamId=%s%s", "heartbeat_hz", range_mark(&bad, sparky_can_param_set_param_id_is_in_range(m.param_id))); break;
  case 37: ADD(" ParamId=%s%s", "reply_on_command", range_mark(&bad, sparky_can_param_set_param_id_is_in_range(m.param_id))); break;
  case 38: ADD(" ParamId=%s%s", "tick_hz", range_mark(&bad, sparky_can_param_set_param_id_is_in_range(m.param_id))); break;
  case 39: ADD(" ParamId=%s%s", "node_id", range_mark(&bad, sparky_can_param_set_param_id_is_in_range(m.param_id))); break;
  case 40: ADD(" ParamId=%s%s", "boot_node_id", range_mark(&bad, sparky_can_param_set_param_id_is_in_range(m.param_id))); break;
  case 41: ADD(" ParamId=%s%s", "div_telemetry_torque", range_mark(&bad, sparky_can_param_set_param_id_is_in_range(m.param_id))); break;
  case 42: ADD(" ParamId=%s%s", "div_telemetry_forces", range_mark(&bad, sparky_can_param_set_param_id_is_in_range(m.param_id))); break;
  case 43: ADD(" ParamId=%s%s", "div_telemetry_margins_a", range_mark(&bad, sparky_can_param_set_param_id_is_in_range(m.param_id))); break;
  case 44: ADD(" ParamId=%s%s", "div_telemetry_margins_b", range_mark(&bad, sparky_can_param_set_param_id_is_in_range(m.param_id))); break;
  case 45: ADD(" ParamId=%s%s", "div_telemetry_range", range_mark(&bad, sparky_can_param_set_param_id_is_in_range(m.param_id))); break;
  case 46: ADD(" ParamId=%s%s", "div_telemetry_status", range_mark(&bad, sparky_can_param_set_param_id_is_in_range(m.param_id))); break;
  case 47: ADD(" ParamId=%s%s", "div_bus_health", range_mark(&bad, sparky_can_param_set_param_id_is_in_range(m.param_id))); break;
  case 48: ADD(" ParamId=%s%s", "div_rejects", range_mark(&bad, sparky_can_param_set_param_id_is_in_range(m.param_id))); break;
  case 49: ADD(" ParamId=%s%s", "div_reject_totals_a", range_mark(&bad, sparky_can_param_set_param_id_is_in_range(m.param_id))); break;
  case 50: ADD(" ParamId=%s%s", "div_reject_totals_b", range_mark(&bad, sparky_can_param_set_param_id_is_in_range(m.param_id))); break;
  case 51: ADD(" ParamId=%s%s", "div_timing", range_mark(&bad, sparky_can_param_set_param_id_is_in_range(m.param_id))); break;
  case 52: ADD(" ParamId=%s%s", "div_tick_stats", range_mark(&bad, sparky_can_param_set_param_id_is_in_range(m.param_id))); break;
  case 53: ADD(" ParamId=%s%s", "div_counters", range_mark(&bad, sparky_can_param_set_param_id_is_in_range(m.param_id))); break;
  case 54: ADD(" ParamId=%s%s", "sensors_required", range_mark(&bad, sparky_can_param_set_param_id_is_in_range(m.param_id))); break;
  case 55: ADD(" ParamId=%s%s", "K_x", range_mark(&bad, sparky_can_param_set_param_id_is_in_range(m.param_id))); break;
  case 56: ADD(" ParamId=%s%s", "K_v", range_mark(&bad, sparky_can_param_set_param_id_is_in_range(m.param_id))); break;
  case 57: ADD(" ParamId=%s%s", "K_phi", range_mark(&bad, sparky_can_param_set_param_id_is_in_range(m.param_id))); break;
  case 58: ADD(" ParamId=%s%s", "K_phi_dot", range_mark(&bad, sparky_can_param_set_param_id_is_in_range(m.param_id))); break;
  case 59: ADD(" ParamId=%s%s", "ctrl_accel_max", range_mark(&bad, sparky_can_param_set_param_id_is_in_range(m.param_id))); break;
  case 60: ADD(" ParamId=%s%s", "ctrl_scenario", range_mark(&bad, sparky_can_param_set_param_id_is_in_range(m.param_id))); break;
  case 61: ADD(" ParamId=%s%s", "push_arm", range_mark(&bad, sparky_can_param_set_param_id_is_in_range(m.param_id))); break;
  case 62: ADD(" ParamId=%s%s", "push_distance", range_mark(&bad, sparky_can_param_set_param_id_is_in_range(m.param_id))); break;
  default: ADD(" ParamId=%lld%s", (long long)m.param_id, range_mark(&bad, sparky_can_param_set_param_id_is_in_range(m.param_id))); break;
  }
  ADD(" Token=%llu%s", (unsigned long long)m.token, range_mark(&bad, sparky_can_param_set_token_is_in_range(m.token)));
  ADD(" Value=%.9g%s", (double)m.value, range_mark(&bad, sparky_can_param_set_value_is_in_range(m.value)));
  return bad;
}

static int fmt_param_get(const uint8_t *d, char *buf, size_t n) {
  struct sparky_can_param_get_t m;
  size_t k = 0;
  int bad = 0;
  if (sparky_can_param_get_unpack(&m, d, 8) != 0) {
    return -2;
  }
  switch ((long long)m.param_id) {
  case 0: ADD(" ParamId=%s%s", "m1", range_mark(&bad, sparky_can_param_get_param_id_is_in_range(m.param_id))); break;
  case 1: ADD(" ParamId=%s%s", "m2", range_mark(&bad, sparky_can_param_get_param_id_is_in_range(m.param_id))); break;
  case 2: ADD(" ParamId=%s%s", "M", range_mark(&bad, sparky_can_param_get_param_id_is_in_range(m.param_id))); break;
  case 3: ADD(" ParamId=%s%s", "r1", range_mark(&bad, sparky_can_param_get_param_id_is_in_range(m.param_id))); break;
  case 4: ADD(" ParamId=%s%s", "r2", range_mark(&bad, sparky_can_param_get_param_id_is_in_range(m.param_id))); break;
  case 5: ADD(" ParamId=%s%s", "l2", range_mark(&bad, sparky_can_param_get_param_id_is_in_range(m.param_id))); break;
  case 6: ADD(" ParamId=%s%s", "mu3", range_mark(&bad, sparky_can_param_get_param_id_is_in_range(m.param_id))); break;
  case 7: ADD(" ParamId=%s%s", "g", range_mark(&bad, sparky_can_param_get_param_id_is_in_range(m.param_id))); break;
  case 8: ADD(" ParamId=%s%s", "e_x", range_mark(&bad, sparky_can_param_get_param_id_is_in_range(m.param_id))); break;
  case 9: ADD(" ParamId=%s%s", "e_y", range_mark(&bad, sparky_can_param_get_param_id_is_in_range(m.param_id))); break;
  case 10: ADD(" ParamId=%s%s", "l_L", range_mark(&bad, sparky_can_param_get_param_id_is_in_range(m.param_id))); break;
  case 11: ADD(" ParamId=%s%s", "mu_w", range_mark(&bad, sparky_can_param_get_param_id_is_in_range(m.param_id))); break;
  case 12: ADD(" ParamId=%s%s", "mu_L", range_mark(&bad, sparky_can_param_get_param_id_is_in_range(m.param_id))); break;
  case 13: ADD(" ParamId=%s%s", "T_max", range_mark(&bad, sparky_can_param_get_param_id_is_in_range(m.param_id))); break;
  case 14: ADD(" ParamId=%s%s", "eq6_inertia", range_mark(&bad, sparky_can_param_get_param_id_is_in_range(m.param_id))); break;
  case 32: ADD(" ParamId=%s%s", "watchdog_s", range_mark(&bad, sparky_can_param_get_param_id_is_in_range(m.param_id))); break;
  case 33: ADD(" ParamId=%s%s", "timeout_action", range_mark(&bad, sparky_can_param_get_param_id_is_in_range(m.param_id))); break;
  case 34: ADD(" ParamId=%s%s", "stop_ramp_Nmps", range_mark(&bad, sparky_can_param_get_param_id_is_in_range(m.param_id))); break;
  case 35: ADD(" ParamId=%s%s", "telemetry_hz", range_mark(&bad, sparky_can_param_get_param_id_is_in_range(m.param_id))); break;
  case 36: ADD(" ParamId=%s%s", "heartbeat_hz", range_mark(&bad, sparky_can_param_get_param_id_is_in_range(m.param_id))); break;
  case 37: ADD(" ParamId=%s%s", "reply_on_command", range_mark(&bad, sparky_can_param_get_param_id_is_in_range(m.param_id))); break;
  case 38: ADD(" ParamId=%s%s", "tick_hz", range_mark(&bad, sparky_can_param_get_param_id_is_in_range(m.param_id))); break;
  case 39: ADD(" ParamId=%s%s", "node_id", range_mark(&bad, sparky_can_param_get_param_id_is_in_range(m.param_id))); break;
  case 40: ADD(" ParamId=%s%s", "boot_node_id", range_mark(&bad, sparky_can_param_get_param_id_is_in_range(m.param_id))); break;
  case 41: ADD(" ParamId=%s%s", "div_telemetry_torque", range_mark(&bad, sparky_can_param_get_param_id_is_in_range(m.param_id))); break;
  case 42: ADD(" ParamId=%s%s", "div_telemetry_forces", range_mark(&bad, sparky_can_param_get_param_id_is_in_range(m.param_id))); break;
  case 43: ADD(" ParamId=%s%s", "div_telemetry_margins_a", range_mark(&bad, sparky_can_param_get_param_id_is_in_range(m.param_id))); break;
  case 44: ADD(" ParamId=%s%s", "div_telemetry_margins_b", range_mark(&bad, sparky_can_param_get_param_id_is_in_range(m.param_id))); break;
  case 45: ADD(" ParamId=%s%s", "div_telemetry_range", range_mark(&bad, sparky_can_param_get_param_id_is_in_range(m.param_id))); break;
  case 46: ADD(" ParamId=%s%s", "div_telemetry_status", range_mark(&bad, sparky_can_param_get_param_id_is_in_range(m.param_id))); break;
  case 47: ADD(" ParamId=%s%s", "div_bus_health", range_mark(&bad, sparky_can_param_get_param_id_is_in_range(m.param_id))); break;
  case 48: ADD(" ParamId=%s%s", "div_rejects", range_mark(&bad, sparky_can_param_get_param_id_is_in_range(m.param_id))); break;
  case 49: ADD(" ParamId=%s%s", "div_reject_totals_a", range_mark(&bad, sparky_can_param_get_param_id_is_in_range(m.param_id))); break;
  case 50: ADD(" ParamId=%s%s", "div_reject_totals_b", range_mark(&bad, sparky_can_param_get_param_id_is_in_range(m.param_id))); break;
  case 51: ADD(" ParamId=%s%s", "div_timing", range_mark(&bad, sparky_can_param_get_param_id_is_in_range(m.param_id))); break;
  case 52: ADD(" ParamId=%s%s", "div_tick_stats", range_mark(&bad, sparky_can_param_get_param_id_is_in_range(m.param_id))); break;
  case 53: ADD(" ParamId=%s%s", "div_counters", range_mark(&bad, sparky_can_param_get_param_id_is_in_range(m.param_id))); break;
  case 54: ADD(" ParamId=%s%s", "sensors_required", range_mark(&bad, sparky_can_param_get_param_id_is_in_range(m.param_id))); break;
  case 55: ADD(" ParamId=%s%s", "K_x", range_mark(&bad, sparky_can_param_get_param_id_is_in_range(m.param_id))); break;
  case 56: ADD(" ParamId=%s%s", "K_v", range_mark(&bad, sparky_can_param_get_param_id_is_in_range(m.param_id))); break;
  case 57: ADD(" ParamId=%s%s", "K_phi", range_mark(&bad, sparky_can_param_get_param_id_is_in_range(m.param_id))); break;
  case 58: ADD(" ParamId=%s%s", "K_phi_dot", range_mark(&bad, sparky_can_param_get_param_id_is_in_range(m.param_id))); break;
  case 59: ADD(" ParamId=%s%s", "ctrl_accel_max", range_mark(&bad, sparky_can_param_get_param_id_is_in_range(m.param_id))); break;
  case 60: ADD(" ParamId=%s%s", "ctrl_scenario", range_mark(&bad, sparky_can_param_get_param_id_is_in_range(m.param_id))); break;
  case 61: ADD(" ParamId=%s%s", "push_arm", range_mark(&bad, sparky_can_param_get_param_id_is_in_range(m.param_id))); break;
  case 62: ADD(" ParamId=%s%s", "push_distance", range_mark(&bad, sparky_can_param_get_param_id_is_in_range(m.param_id))); break;
  default: ADD(" ParamId=%lld%s", (long long)m.param_id, range_mark(&bad, sparky_can_param_get_param_id_is_in_range(m.param_id))); break;
  }
  ADD(" Token=%llu%s", (unsigned long long)m.token, range_mark(&bad, sparky_can_param_get_token_is_in_range(m.token)));
  return bad;
}

static int fmt_param_reply(const uint8_t *d, char *buf, size_t n) {
  struct sparky_can_param_reply_t m;
  size_t k = 0;
  int bad = 0;
  if (sparky_can_param_reply_unpack(&m, d, 8) != 0) {
    return -2;
  }
  switch ((long long)m.param_id) {
  case 0: ADD(" ParamId=%s%s", "m1", range_mark(&bad, sparky_can_param_reply_param_id_is_in_range(m.param_id))); break;
  case 1: ADD(" ParamId=%s%s", "m2", range_mark(&bad, sparky_can_param_reply_param_id_is_in_range(m.param_id))); break;
  case 2: ADD(" ParamId=%s%s", "M", range_mark(&bad, sparky_can_param_reply_param_id_is_in_range(m.param_id))); break;
  case 3: ADD(" ParamId=%s%s", "r1", range_mark(&bad, sparky_can_param_reply_param_id_is_in_range(m.param_id))); break;
  case 4: ADD(" ParamId=%s%s", "r2", range_mark(&bad, sparky_can_param_reply_param_id_is_in_range(m.param_id))); break;
  case 5: ADD(" ParamId=%s%s", "l2", range_mark(&bad, sparky_can_param_reply_param_id_is_in_range(m.param_id))); break;
  case 6: ADD(" ParamId=%s%s", "mu3", range_mark(&bad, sparky_can_param_reply_param_id_is_in_range(m.param_id))); break;
  case 7: ADD(" ParamId=%s%s", "g", range_mark(&bad, sparky_can_param_reply_param_id_is_in_range(m.param_id))); break;
  case 8: ADD(" ParamId=%s%s", "e_x", range_mark(&bad, sparky_can_param_reply_param_id_is_in_range(m.param_id))); break;
  case 9: ADD(" ParamId=%s%s", "e_y", range_mark(&bad, sparky_can_param_reply_param_id_is_in_range(m.param_id))); break;
  case 10: ADD(" ParamId=%s%s", "l_L", range_mark(&bad, sparky_can_param_reply_param_id_is_in_range(m.param_id))); break;
  case 11: ADD(" ParamId=%s%s", "mu_w", range_mark(&bad, sparky_can_param_reply_param_id_is_in_range(m.param_id))); break;
  case 12: ADD(" ParamId=%s%s", "mu_L", range_mark(&bad, sparky_can_param_reply_param_id_is_in_range(m.param_id))); break;
  case 13: ADD(" ParamId=%s%s", "T_max", range_mark(&bad, sparky_can_param_reply_param_id_is_in_range(m.param_id))); break;
  case 14: ADD(" ParamId=%s%s", "eq6_inertia", range_mark(&bad, sparky_can_param_reply_param_id_is_in_range(m.param_id))); break;
  case 32: ADD(" ParamId=%s%s", "watchdog_s", range_mark(&bad, sparky_can_param_reply_param_id_is_in_range(m.param_id))); break;
  case 33: ADD(" ParamId=%s%s", "timeout_action", range_mark(&bad, sparky_can_param_reply_param_id_is_in_range(m.param_id))); break;
  case 34: ADD(" ParamId=%s%s", "stop_ramp_Nmps", range_mark(&bad, sparky_can_param_reply_param_id_is_in_range(m.param_id))); break;
  case 35: ADD(" ParamId=%s%s", "telemetry_hz", range_mark(&bad, sparky_can_param_reply_param_id_is_in_range(m.param_id))); break;
  case 36: ADD(" ParamId=%s%s", "heartbeat_hz", range_mark(&bad, sparky_can_param_reply_param_id_is_in_range(m.param_id))); break;
  case 37: ADD(" ParamId=%s%s", "reply_on_command", range_mark(&bad, sparky_can_param_reply_param_id_is_in_range(m.param_id))); break;
  case 38: ADD(" ParamId=%s%s", "tick_hz", range_mark(&bad, sparky_can_param_reply_param_id_is_in_range(m.param_id))); break;
  case 39: ADD(" ParamId=%s%s", "node_id", range_mark(&bad, sparky_can_param_reply_param_id_is_in_range(m.param_id))); break;
  case 40: ADD(" ParamId=%s%s", "boot_node_id", range_mark(&bad, sparky_can_param_reply_param_id_is_in_range(m.param_id))); break;
  case 41: ADD(" ParamId=%s%s", "div_telemetry_torque", range_mark(&bad, sparky_can_param_reply_param_id_is_in_range(m.param_id))); break;
  case 42: ADD(" ParamId=%s%s", "div_telemetry_forces", range_mark(&bad, sparky_can_param_reply_param_id_is_in_range(m.param_id))); break;
  case 43: ADD(" ParamId=%s%s", "div_telemetry_margins_a", range_mark(&bad, sparky_can_param_reply_param_id_is_in_range(m.param_id))); break;
  case 44: ADD(" ParamId=%s%s", "div_telemetry_margins_b", range_mark(&bad, sparky_can_param_reply_param_id_is_in_range(m.param_id))); break;
  case 45: ADD(" ParamId=%s%s", "div_telemetry_range", range_mark(&bad, sparky_can_param_reply_param_id_is_in_range(m.param_id))); break;
  case 46: ADD(" ParamId=%s%s", "div_telemetry_status", range_mark(&bad, sparky_can_param_reply_param_id_is_in_range(m.param_id))); break;
  case 47: ADD(" ParamId=%s%s", "div_bus_health", range_mark(&bad, sparky_can_param_reply_param_id_is_in_range(m.param_id))); break;
  case 48: ADD(" ParamId=%s%s", "div_rejects", range_mark(&bad, sparky_can_param_reply_param_id_is_in_range(m.param_id))); break;
  case 49: ADD(" ParamId=%s%s", "div_reject_totals_a", range_mark(&bad, sparky_can_param_reply_param_id_is_in_range(m.param_id))); break;
  case 50: ADD(" ParamId=%s%s", "div_reject_totals_b", range_mark(&bad, sparky_can_param_reply_param_id_is_in_range(m.param_id))); break;
  case 51: ADD(" ParamId=%s%s", "div_timing", range_mark(&bad, sparky_can_param_reply_param_id_is_in_range(m.param_id))); break;
  case 52: ADD(" ParamId=%s%s", "div_tick_stats", range_mark(&bad, sparky_can_param_reply_param_id_is_in_range(m.param_id))); break;
  case 53: ADD(" ParamId=%s%s", "div_counters", range_mark(&bad, sparky_can_param_reply_param_id_is_in_range(m.param_id))); break;
  case 54: ADD(" ParamId=%s%s", "sensors_required", range_mark(&bad, sparky_can_param_reply_param_id_is_in_range(m.param_id))); break;
  case 55: ADD(" ParamId=%s%s", "K_x", range_mark(&bad, sparky_can_param_reply_param_id_is_in_range(m.param_id))); break;
  case 56: ADD(" ParamId=%s%s", "K_v", range_mark(&bad, sparky_can_param_reply_param_id_is_in_range(m.param_id))); break;
  case 57: ADD(" ParamId=%s%s", "K_phi", range_mark(&bad, sparky_can_param_reply_param_id_is_in_range(m.param_id))); break;
  case 58: ADD(" ParamId=%s%s", "K_phi_dot", range_mark(&bad, sparky_can_param_reply_param_id_is_in_range(m.param_id))); break;
  case 59: ADD(" ParamId=%s%s", "ctrl_accel_max", range_mark(&bad, sparky_can_param_reply_param_id_is_in_range(m.param_id))); break;
  case 60: ADD(" ParamId=%s%s", "ctrl_scenario", range_mark(&bad, sparky_can_param_reply_param_id_is_in_range(m.param_id))); break;
  case 61: ADD(" ParamId=%s%s", "push_arm", range_mark(&bad, sparky_can_param_reply_param_id_is_in_range(m.param_id))); break;
  case 62: ADD(" ParamId=%s%s", "push_distance", range_mark(&bad, sparky_can_param_reply_param_id_is_in_range(m.param_id))); break;
  default: ADD(" ParamId=%lld%s", (long long)m.param_id, range_mark(&bad, sparky_can_param_reply_param_id_is_in_range(m.param_id))); break;
  }
  ADD(" Token=%llu%s", (unsigned long long)m.token, range_mark(&bad, sparky_can_param_reply_token_is_in_range(m.token)));
  switch ((long long)m.status) {
  case 0: ADD(" Status=%s%s", "ok", range_mark(&bad, sparky_can_param_reply_status_is_in_range(m.status))); break;
  case 1: ADD(" Status=%s%s", "unknown_id", range_mark(&bad, sparky_can_param_reply_status_is_in_range(m.status))); break;
  case 2: ADD(" Status=%s%s", "not_finite", range_mark(&bad, sparky_can_param_reply_status_is_in_range(m.status))); break;
  case 3: ADD(" Status=%s%s", "out_of_range", range_mark(&bad, sparky_can_param_reply_status_is_in_range(m.status))); break;
  case 4: ADD(" Status=%s%s", "invalid", range_mark(&bad, sparky_can_param_reply_status_is_in_range(m.status))); break;
  case 5: ADD(" Status=%s%s", "wrong_state", range_mark(&bad, sparky_can_param_reply_status_is_in_range(m.status))); break;
  case 6: ADD(" Status=%s%s", "read_only", range_mark(&bad, sparky_can_param_reply_status_is_in_range(m.status))); break;
  default: ADD(" Status=%lld%s", (long long)m.status, range_mark(&bad, sparky_can_param_reply_status_is_in_range(m.status))); break;
  }
  ADD(" Error=%llu%s", (unsigned long long)m.error, range_mark(&bad, sparky_can_param_reply_error_is_in_range(m.error)));
  ADD(" Value=%.9g%s", (double)m.value, range_mark(&bad, sparky_can_param_reply_value_is_in_range(m.value)));
  return bad;
}

static int fmt_version_get(const uint8_t *d, char *buf, size_t n) {
  struct sparky_can_version_get_t m;
  size_t k = 0;
  int bad = 0;
  if (sparky_can_version_get_unpack(&m, d, 8) != 0) {
    return -2;
  }
  ADD(" Token=%llu%s", (unsigned long long)m.token, range_mark(&bad, sparky_can_version_get_token_is_in_range(m.token)));
  return bad;
}

static int fmt_version(const uint8_t *d, char *buf, size_t n) {
  struct sparky_can_version_t m;
  size_t k = 0;
  int bad = 0;
  if (sparky_can_version_unpack(&m, d, 8) != 0) {
    return -2;
  }
  ADD(" ProtocolMajor=%llu%s", (unsigned long long)m.protocol_major, range_mark(&bad, sparky_can_version_protocol_major_is_in_range(m.protocol_major)));
  ADD(" ProtocolMinor=%llu%s", (unsigned long long)m.protocol_minor, range_mark(&bad, sparky_can_version_protocol_minor_is_in_range(m.protocol_minor)));
  ADD(" FirmwareMajor=%llu%s", (unsigned long long)m.firmware_major, range_mark(&bad, sparky_can_version_firmware_major_is_in_range(m.firmware_major)));
  ADD(" FirmwareMinor=%llu%s", (unsigned long long)m.firmware_minor, range_mark(&bad, sparky_can_version_firmware_minor_is_in_range(m.firmware_minor)));
  ADD(" FirmwarePatch=%llu%s", (unsigned long long)m.firmware_patch, range_mark(&bad, sparky_can_version_firmware_patch_is_in_range(m.firmware_patch)));
  ADD(" BuildId=%llu%s", (unsigned long long)m.build_id, range_mark(&bad, sparky_can_version_build_id_is_in_range(m.build_id)));
  return bad;
}

static int fmt_telemetry_torque(const uint8_t *d, char *buf, size_t n) {
  struct sparky_can_telemetry_torque_t m;
  size_t k = 0;
  int bad = 0;
  if (sparky_can_telemetry_torque_unpack(&m, d, 8) != 0) {
    return -2;
  }
  ADD(" TorqueApplied=%.6gNm%s", (double)sparky_can_telemetry_torque_torque_applied_decode(m.torque_applied), range_mark(&bad, sparky_can_telemetry_torque_torque_applied_is_in_range(m.torque_applied)));
  ADD(" TorqueRequested=%.6gNm%s", (double)sparky_can_telemetry_torque_torque_requested_decode(m.torque_requested), range_mark(&bad, sparky_can_telemetry_torque_torque_requested_is_in_range(m.torque_requested)));
  ADD(" AccelPredicted=%.6gm/s^2%s", (double)sparky_can_telemetry_torque_accel_predicted_decode(m.accel_predicted), range_mark(&bad, sparky_can_telemetry_torque_accel_predicted_is_in_range(m.accel_predicted)));
  ADD(" CmdSeqEcho=%llu%s", (unsigned long long)m.cmd_seq_echo, range_mark(&bad, sparky_can_telemetry_torque_cmd_seq_echo_is_in_range(m.cmd_seq_echo)));
  ADD(" TlmSeq=%llu%s", (unsigned long long)m.tlm_seq, range_mark(&bad, sparky_can_telemetry_torque_tlm_seq_is_in_range(m.tlm_seq)));
  return bad;
}

static int fmt_telemetry_forces(const uint8_t *d, char *buf, size_t n) {
  struct sparky_can_telemetry_forces_t m;
  size_t k = 0;
  int bad = 0;
  if (sparky_can_telemetry_forces_unpack(&m, d, 8) != 0) {
    return -2;
  }
  ADD(" FLx=%.6gN%s", (double)sparky_can_telemetry_forces_f_lx_decode(m.f_lx), range_mark(&bad, sparky_can_telemetry_forces_f_lx_is_in_range(m.f_lx)));
  ADD(" FLy=%.6gN%s", (double)sparky_can_telemetry_forces_f_ly_decode(m.f_ly), range_mark(&bad, sparky_can_telemetry_forces_f_ly_is_in_range(m.f_ly)));
  ADD(" FOx=%.6gN%s", (double)sparky_can_telemetry_forces_f_ox_decode(m.f_ox), range_mark(&bad, sparky_can_telemetry_forces_f_ox_is_in_range(m.f_ox)));
  ADD(" FOy=%.6gN%s", (double)sparky_can_telemetry_forces_f_oy_decode(m.f_oy), range_mark(&bad, sparky_can_telemetry_forces_f_oy_is_in_range(m.f_oy)));
  return bad;
}

static int fmt_telemetry_margins_a(const uint8_t *d, char *buf, size_t n) {
  struct sparky_can_telemetry_margins_a_t m;
  size_t k = 0;
  int bad = 0;
  if (sparky_can_telemetry_margins_a_unpack(&m, d, 8) != 0) {
    return -2;
  }
  ADD(" MarginFloor=%.6gN%s", (double)sparky_can_telemetry_margins_a_margin_floor_decode(m.margin_floor), range_mark(&bad, sparky_can_telemetry_margins_a_margin_floor_is_in_range(m.margin_floor)));
  ADD(" MarginContact=%.6gN%s", (double)sparky_can_telemetry_margins_a_margin_contact_decode(m.margin_contact), range_mark(&bad, sparky_can_telemetry_margins_a_margin_contact_is_in_range(m.margin_contact)));
  ADD(" MarginContactDir=%.6gN%s", (double)sparky_can_telemetry_margins_a_margin_contact_dir_decode(m.margin_contact_dir), range_mark(&bad, sparky_can_telemetry_margins_a_margin_contact_dir_is_in_range(m.margin_contact_dir)));
  ADD(" MarginSlip=%.6gN%s", (double)sparky_can_telemetry_margins_a_margin_slip_decode(m.margin_slip), range_mark(&bad, sparky_can_telemetry_margins_a_margin_slip_is_in_range(m.margin_slip)));
  return bad;
}

static int fmt_telemetry_margins_b(const uint8_t *d, char *buf, size_t n) {
  struct sparky_can_telemetry_margins_b_t m;
  size_t k = 0;
  int bad = 0;
  if (sparky_can_telemetry_margins_b_unpack(&m, d, 8) != 0) {
    return -2;
  }
  ADD(" MarginTipFront=%.6gNm%s", (double)sparky_can_telemetry_margins_b_margin_tip_front_decode(m.margin_tip_front), range_mark(&bad, sparky_can_telemetry_margins_b_margin_tip_front_is_in_range(m.margin_tip_front)));
  ADD(" MarginTipBack=%.6gNm%s", (double)sparky_can_telemetry_margins_b_margin_tip_back_decode(m.margin_tip_back), range_mark(&bad, sparky_can_telemetry_margins_b_margin_tip_back_is_in_range(m.margin_tip_back)));
  ADD(" MarginTorque=%.6gNm%s", (double)sparky_can_telemetry_margins_b_margin_torque_decode(m.margin_torque), range_mark(&bad, sparky_can_telemetry_margins_b_margin_torque_is_in_range(m.margin_torque)));
  ADD(" MarginStick=%.6gN%s", (double)sparky_can_telemetry_margins_b_margin_stick_decode(m.margin_stick), range_mark(&bad, sparky_can_telemetry_margins_b_margin_stick_is_in_range(m.margin_stick)));
  return bad;
}

static int fmt_telemetry_range(const uint8_t *d, char *buf, size_t n) {
  struct sparky_can_telemetry_range_t m;
  size_t k = 0;
  int bad = 0;
  if (sparky_can_telemetry_range_unpack(&m, d, 8) != 0) {
    return -2;
  }
  ADD(" TorqueLo=%.6gNm%s", (double)sparky_can_telemetry_range_torque_lo_decode(m.torque_lo), range_mark(&bad, sparky_can_telemetry_range_torque_lo_is_in_range(m.torque_lo)));
  ADD(" TorqueHi=%.6gNm%s", (double)sparky_can_telemetry_range_torque_hi_decode(m.torque_hi), range_mark(&bad, sparky_can_telemetry_range_torque_hi_is_in_range(m.torque_hi)));
  ADD(" LoBits=%llu%s", (unsigned long long)m.lo_bits, range_mark(&bad, sparky_can_telemetry_range_lo_bits_is_in_range(m.lo_bits)));
  ADD(" HiBits=%llu%s", (unsigned long long)m.hi_bits, range_mark(&bad, sparky_can_telemetry_range_hi_bits_is_in_range(m.hi_bits)));
  return bad;
}

static int fmt_bus_health(const uint8_t *d, char *buf, size_t n) {
  struct sparky_can_bus_health_t m;
  size_t k = 0;
  int bad = 0;
  if (sparky_can_bus_health_unpack(&m, d, 8) != 0) {
    return -2;
  }
  ADD(" TxErrors=%llu%s", (unsigned long long)m.tx_errors, range_mark(&bad, sparky_can_bus_health_tx_errors_is_in_range(m.tx_errors)));
  ADD(" RxErrors=%llu%s", (unsigned long long)m.rx_errors, range_mark(&bad, sparky_can_bus_health_rx_errors_is_in_range(m.rx_errors)));
  ADD(" BusOffCount=%llu%s", (unsigned long long)m.bus_off_count, range_mark(&bad, sparky_can_bus_health_bus_off_count_is_in_range(m.bus_off_count)));
  ADD(" RxOverrun=%llu%s", (unsigned long long)m.rx_overrun, range_mark(&bad, sparky_can_bus_health_rx_overrun_is_in_range(m.rx_overrun)));
  ADD(" TxFailures=%llu%s", (unsigned long long)m.tx_failures, range_mark(&bad, sparky_can_bus_health_tx_failures_is_in_range(m.tx_failures)));
  return bad;
}

static int fmt_rejects(const uint8_t *d, char *buf, size_t n) {
  struct sparky_can_rejects_t m;
  size_t k = 0;
  int bad = 0;
  if (sparky_can_rejects_unpack(&m, d, 8) != 0) {
    return -2;
  }
  ADD(" RejDlc=%llu%s", (unsigned long long)m.rej_dlc, range_mark(&bad, sparky_can_rejects_rej_dlc_is_in_range(m.rej_dlc)));
  ADD(" RejUnknownId=%llu%s", (unsigned long long)m.rej_unknown_id, range_mark(&bad, sparky_can_rejects_rej_unknown_id_is_in_range(m.rej_unknown_id)));
  ADD(" RejFormat=%llu%s", (unsigned long long)m.rej_format, range_mark(&bad, sparky_can_rejects_rej_format_is_in_range(m.rej_format)));
  ADD(" RejNotFinite=%llu%s", (unsigned long long)m.rej_not_finite, range_mark(&bad, sparky_can_rejects_rej_not_finite_is_in_range(m.rej_not_finite)));
  ADD(" RejRange=%llu%s", (unsigned long long)m.rej_range, range_mark(&bad, sparky_can_rejects_rej_range_is_in_range(m.rej_range)));
  ADD(" RejState=%llu%s", (unsigned long long)m.rej_state, range_mark(&bad, sparky_can_rejects_rej_state_is_in_range(m.rej_state)));
  ADD(" RejSeq=%llu%s", (unsigned long long)m.rej_seq, range_mark(&bad, sparky_can_rejects_rej_seq_is_in_range(m.rej_seq)));
  ADD(" RejOverrun=%llu%s", (unsigned long long)m.rej_overrun, range_mark(&bad, sparky_can_rejects_rej_overrun_is_in_range(m.rej_overrun)));
  return bad;
}

static int fmt_timing(const uint8_t *d, char *buf, size_t n) {
  struct sparky_can_timing_t m;
  size_t k = 0;
  int bad = 0;
  if (sparky_can_timing_unpack(&m, d, 8) != 0) {
    return -2;
  }
  ADD(" UptimeMs=%llums%s", (unsigned long long)m.uptime_ms, range_mark(&bad, sparky_can_timing_uptime_ms_is_in_range(m.uptime_ms)));
  ADD(" TickCycles=%llucycles%s", (unsigned long long)m.tick_cycles, range_mark(&bad, sparky_can_timing_tick_cycles_is_in_range(m.tick_cycles)));
  return bad;
}

static int fmt_tick_stats(const uint8_t *d, char *buf, size_t n) {
  struct sparky_can_tick_stats_t m;
  size_t k = 0;
  int bad = 0;
  if (sparky_can_tick_stats_unpack(&m, d, 8) != 0) {
    return -2;
  }
  ADD(" TickCyclesMax=%llucycles%s", (unsigned long long)m.tick_cycles_max, range_mark(&bad, sparky_can_tick_stats_tick_cycles_max_is_in_range(m.tick_cycles_max)));
  ADD(" PortTickCyclesMax=%llucycles%s", (unsigned long long)m.port_tick_cycles_max, range_mark(&bad, sparky_can_tick_stats_port_tick_cycles_max_is_in_range(m.port_tick_cycles_max)));
  return bad;
}

static int fmt_counters(const uint8_t *d, char *buf, size_t n) {
  struct sparky_can_counters_t m;
  size_t k = 0;
  int bad = 0;
  if (sparky_can_counters_unpack(&m, d, 8) != 0) {
    return -2;
  }
  ADD(" MissedTicks=%llu%s", (unsigned long long)m.missed_ticks, range_mark(&bad, sparky_can_counters_missed_ticks_is_in_range(m.missed_ticks)));
  ADD(" CommandsSuperseded=%llu%s", (unsigned long long)m.commands_superseded, range_mark(&bad, sparky_can_counters_commands_superseded_is_in_range(m.commands_superseded)));
  ADD(" InternalErrors=%llu%s", (unsigned long long)m.internal_errors, range_mark(&bad, sparky_can_counters_internal_errors_is_in_range(m.internal_errors)));
  return bad;
}

static int fmt_telemetry_status(const uint8_t *d, char *buf, size_t n) {
  struct sparky_can_telemetry_status_t m;
  size_t k = 0;
  int bad = 0;
  if (sparky_can_telemetry_status_unpack(&m, d, 8) != 0) {
    return -2;
  }
  ADD(" ForwardFlags=%llu%s", (unsigned long long)m.forward_flags, range_mark(&bad, sparky_can_telemetry_status_forward_flags_is_in_range(m.forward_flags)));
  ADD(" EvalFlags=%llu%s", (unsigned long long)m.eval_flags, range_mark(&bad, sparky_can_telemetry_status_eval_flags_is_in_range(m.eval_flags)));
  ADD(" TlmSeq=%llu%s", (unsigned long long)m.tlm_seq, range_mark(&bad, sparky_can_telemetry_status_tlm_seq_is_in_range(m.tlm_seq)));
  ADD(" UptimeMs=%llums%s", (unsigned long long)m.uptime_ms, range_mark(&bad, sparky_can_telemetry_status_uptime_ms_is_in_range(m.uptime_ms)));
  return bad;
}

static int fmt_reject_totals_a(const uint8_t *d, char *buf, size_t n) {
  struct sparky_can_reject_totals_a_t m;
  size_t k = 0;
  int bad = 0;
  if (sparky_can_reject_totals_a_unpack(&m, d, 8) != 0) {
    return -2;
  }
  ADD(" RejDlc=%llu%s", (unsigned long long)m.rej_dlc, range_mark(&bad, sparky_can_reject_totals_a_rej_dlc_is_in_range(m.rej_dlc)));
  ADD(" RejUnknownId=%llu%s", (unsigned long long)m.rej_unknown_id, range_mark(&bad, sparky_can_reject_totals_a_rej_unknown_id_is_in_range(m.rej_unknown_id)));
  ADD(" RejFormat=%llu%s", (unsigned long long)m.rej_format, range_mark(&bad, sparky_can_reject_totals_a_rej_format_is_in_range(m.rej_format)));
  ADD(" RejNotFinite=%llu%s", (unsigned long long)m.rej_not_finite, range_mark(&bad, sparky_can_reject_totals_a_rej_not_finite_is_in_range(m.rej_not_finite)));
  return bad;
}

static int fmt_reject_totals_b(const uint8_t *d, char *buf, size_t n) {
  struct sparky_can_reject_totals_b_t m;
  size_t k = 0;
  int bad = 0;
  if (sparky_can_reject_totals_b_unpack(&m, d, 8) != 0) {
    return -2;
  }
  ADD(" RejRange=%llu%s", (unsigned long long)m.rej_range, range_mark(&bad, sparky_can_reject_totals_b_rej_range_is_in_range(m.rej_range)));
  ADD(" RejState=%llu%s", (unsigned long long)m.rej_state, range_mark(&bad, sparky_can_reject_totals_b_rej_state_is_in_range(m.rej_state)));
  ADD(" RejSeq=%llu%s", (unsigned long long)m.rej_seq, range_mark(&bad, sparky_can_reject_totals_b_rej_seq_is_in_range(m.rej_seq)));
  ADD(" RejOverrun=%llu%s", (unsigned long long)m.rej_overrun, range_mark(&bad, sparky_can_reject_totals_b_rej_overrun_is_in_range(m.rej_overrun)));
  return bad;
}

static int fmt_param_save(const uint8_t *d, char *buf, size_t n) {
  struct sparky_can_param_save_t m;
  size_t k = 0;
  int bad = 0;
  if (sparky_can_param_save_unpack(&m, d, 8) != 0) {
    return -2;
  }
  ADD(" Token=%llu%s", (unsigned long long)m.token, range_mark(&bad, sparky_can_param_save_token_is_in_range(m.token)));
  return bad;
}

static int fmt_param_erase(const uint8_t *d, char *buf, size_t n) {
  struct sparky_can_param_erase_t m;
  size_t k = 0;
  int bad = 0;
  if (sparky_can_param_erase_unpack(&m, d, 8) != 0) {
    return -2;
  }
  ADD(" Token=%llu%s", (unsigned long long)m.token, range_mark(&bad, sparky_can_param_erase_token_is_in_range(m.token)));
  return bad;
}

static int fmt_param_store_reply(const uint8_t *d, char *buf, size_t n) {
  struct sparky_can_param_store_reply_t m;
  size_t k = 0;
  int bad = 0;
  if (sparky_can_param_store_reply_unpack(&m, d, 8) != 0) {
    return -2;
  }
  ADD(" Token=%llu%s", (unsigned long long)m.token, range_mark(&bad, sparky_can_param_store_reply_token_is_in_range(m.token)));
  switch ((long long)m.op) {
  case 0: ADD(" Op=%s%s", "save", range_mark(&bad, sparky_can_param_store_reply_op_is_in_range(m.op))); break;
  case 1: ADD(" Op=%s%s", "erase", range_mark(&bad, sparky_can_param_store_reply_op_is_in_range(m.op))); break;
  case 2: ADD(" Op=%s%s", "boot", range_mark(&bad, sparky_can_param_store_reply_op_is_in_range(m.op))); break;
  default: ADD(" Op=%lld%s", (long long)m.op, range_mark(&bad, sparky_can_param_store_reply_op_is_in_range(m.op))); break;
  }
  switch ((long long)m.status) {
  case 0: ADD(" Status=%s%s", "ok", range_mark(&bad, sparky_can_param_store_reply_status_is_in_range(m.status))); break;
  case 1: ADD(" Status=%s%s", "no_store", range_mark(&bad, sparky_can_param_store_reply_status_is_in_range(m.status))); break;
  case 2: ADD(" Status=%s%s", "wrong_state", range_mark(&bad, sparky_can_param_store_reply_status_is_in_range(m.status))); break;
  case 3: ADD(" Status=%s%s", "flash_error", range_mark(&bad, sparky_can_param_store_reply_status_is_in_range(m.status))); break;
  case 4: ADD(" Status=%s%s", "invalid", range_mark(&bad, sparky_can_param_store_reply_status_is_in_range(m.status))); break;
  case 5: ADD(" Status=%s%s", "defaults", range_mark(&bad, sparky_can_param_store_reply_status_is_in_range(m.status))); break;
  case 6: ADD(" Status=%s%s", "bad_copies", range_mark(&bad, sparky_can_param_store_reply_status_is_in_range(m.status))); break;
  default: ADD(" Status=%lld%s", (long long)m.status, range_mark(&bad, sparky_can_param_store_reply_status_is_in_range(m.status))); break;
  }
  ADD(" ValidCopies=%llucopies%s", (unsigned long long)m.valid_copies, range_mark(&bad, sparky_can_param_store_reply_valid_copies_is_in_range(m.valid_copies)));
  ADD(" CopySeq=%llu%s", (unsigned long long)m.copy_seq, range_mark(&bad, sparky_can_param_store_reply_copy_seq_is_in_range(m.copy_seq)));
  return bad;
}

static int fmt_sensor_imu(const uint8_t *d, char *buf, size_t n) {
  struct sparky_can_sensor_imu_t m;
  size_t k = 0;
  int bad = 0;
  if (sparky_can_sensor_imu_unpack(&m, d, 8) != 0) {
    return -2;
  }
  ADD(" Pitch=%.6grad%s", (double)sparky_can_sensor_imu_pitch_decode(m.pitch), range_mark(&bad, sparky_can_sensor_imu_pitch_is_in_range(m.pitch)));
  ADD(" PitchRate=%.6grad/s%s", (double)sparky_can_sensor_imu_pitch_rate_decode(m.pitch_rate), range_mark(&bad, sparky_can_sensor_imu_pitch_rate_is_in_range(m.pitch_rate)));
  ADD(" ImuSeq=%llu%s", (unsigned long long)m.imu_seq, range_mark(&bad, sparky_can_sensor_imu_imu_seq_is_in_range(m.imu_seq)));
  ADD(" SampleTimeUs=%lluus%s", (unsigned long long)m.sample_time_us, range_mark(&bad, sparky_can_sensor_imu_sample_time_us_is_in_range(m.sample_time_us)));
  return bad;
}

static int fmt_sensor_wheel(const uint8_t *d, char *buf, size_t n) {
  struct sparky_can_sensor_wheel_t m;
  size_t k = 0;
  int bad = 0;
  if (sparky_can_sensor_wheel_unpack(&m, d, 8) != 0) {
    return -2;
  }
  ADD(" WheelPosition=%.6gm%s", (double)sparky_can_sensor_wheel_wheel_position_decode(m.wheel_position), range_mark(&bad, sparky_can_sensor_wheel_wheel_position_is_in_range(m.wheel_position)));
  ADD(" WheelVelocity=%.6gm/s%s", (double)sparky_can_sensor_wheel_wheel_velocity_decode(m.wheel_velocity), range_mark(&bad, sparky_can_sensor_wheel_wheel_velocity_is_in_range(m.wheel_velocity)));
  ADD(" WheelSeq=%llu%s", (unsigned long long)m.wheel_seq, range_mark(&bad, sparky_can_sensor_wheel_wheel_seq_is_in_range(m.wheel_seq)));
  return bad;
}

static int fmt_drive_torque(const uint8_t *d, char *buf, size_t n) {
  struct sparky_can_drive_torque_t m;
  size_t k = 0;
  int bad = 0;
  if (sparky_can_drive_torque_unpack(&m, d, 8) != 0) {
    return -2;
  }
  ADD(" TorqueApplied=%.6gNm%s", (double)sparky_can_drive_torque_torque_applied_decode(m.torque_applied), range_mark(&bad, sparky_can_drive_torque_torque_applied_is_in_range(m.torque_applied)));
  switch ((long long)m.state) {
  case 0: ADD(" State=%s%s", "boot", range_mark(&bad, sparky_can_drive_torque_state_is_in_range(m.state))); break;
  case 1: ADD(" State=%s%s", "idle", range_mark(&bad, sparky_can_drive_torque_state_is_in_range(m.state))); break;
  case 2: ADD(" State=%s%s", "active", range_mark(&bad, sparky_can_drive_torque_state_is_in_range(m.state))); break;
  case 3: ADD(" State=%s%s", "fault", range_mark(&bad, sparky_can_drive_torque_state_is_in_range(m.state))); break;
  case 4: ADD(" State=%s%s", "estop", range_mark(&bad, sparky_can_drive_torque_state_is_in_range(m.state))); break;
  default: ADD(" State=%lld%s", (long long)m.state, range_mark(&bad, sparky_can_drive_torque_state_is_in_range(m.state))); break;
  }
  ADD(" SensorsFresh=%llu%s", (unsigned long long)m.sensors_fresh, range_mark(&bad, sparky_can_drive_torque_sensors_fresh_is_in_range(m.sensors_fresh)));
  ADD(" ImuSeqEcho=%llu%s", (unsigned long long)m.imu_seq_echo, range_mark(&bad, sparky_can_drive_torque_imu_seq_echo_is_in_range(m.imu_seq_echo)));
  ADD(" WheelSeqEcho=%llu%s", (unsigned long long)m.wheel_seq_echo, range_mark(&bad, sparky_can_drive_torque_wheel_seq_echo_is_in_range(m.wheel_seq_echo)));
  ADD(" SampleTimeEcho=%lluus%s", (unsigned long long)m.sample_time_echo, range_mark(&bad, sparky_can_drive_torque_sample_time_echo_is_in_range(m.sample_time_echo)));
  return bad;
}

const char *can_print_name(uint32_t frame_id) {
  switch (frame_id) {
  case 0x000u: return "EstopBroadcast";
  case 0x001u: return "Sync";
  case 0x020u: return "Estop";
  case 0x021u: return "Fault";
  case 0x022u: return "Heartbeat";
  case 0x023u: return "Command";
  case 0x024u: return "ClearFaults";
  case 0x025u: return "ParamSet";
  case 0x026u: return "ParamGet";
  case 0x027u: return "ParamReply";
  case 0x028u: return "VersionGet";
  case 0x029u: return "Version";
  case 0x02au: return "TelemetryTorque";
  case 0x02bu: return "TelemetryForces";
  case 0x02cu: return "TelemetryMarginsA";
  case 0x02du: return "TelemetryMarginsB";
  case 0x02eu: return "TelemetryRange";
  case 0x02fu: return "BusHealth";
  case 0x030u: return "Rejects";
  case 0x031u: return "Timing";
  case 0x032u: return "TickStats";
  case 0x033u: return "Counters";
  case 0x034u: return "TelemetryStatus";
  case 0x035u: return "RejectTotalsA";
  case 0x036u: return "RejectTotalsB";
  case 0x037u: return "ParamSave";
  case 0x038u: return "ParamErase";
  case 0x039u: return "ParamStoreReply";
  case 0x03au: return "SensorImu";
  case 0x03bu: return "SensorWheel";
  case 0x03cu: return "DriveTorque";
  default: return NULL;
  }
}

int can_print_signals(uint32_t frame_id, const uint8_t *data, uint8_t dlc, char *buf, size_t n) {
  if (n > 0) {
    buf[0] = '\0';
  }
  switch (frame_id) {
  case 0x000u: return dlc == 8 ? fmt_estop_broadcast(data, buf, n) : -2;
  case 0x001u: return dlc == 8 ? fmt_sync(data, buf, n) : -2;
  case 0x020u: return dlc == 8 ? fmt_estop(data, buf, n) : -2;
  case 0x021u: return dlc == 8 ? fmt_fault(data, buf, n) : -2;
  case 0x022u: return dlc == 8 ? fmt_heartbeat(data, buf, n) : -2;
  case 0x023u: return dlc == 8 ? fmt_command(data, buf, n) : -2;
  case 0x024u: return dlc == 8 ? fmt_clear_faults(data, buf, n) : -2;
  case 0x025u: return dlc == 8 ? fmt_param_set(data, buf, n) : -2;
  case 0x026u: return dlc == 8 ? fmt_param_get(data, buf, n) : -2;
  case 0x027u: return dlc == 8 ? fmt_param_reply(data, buf, n) : -2;
  case 0x028u: return dlc == 8 ? fmt_version_get(data, buf, n) : -2;
  case 0x029u: return dlc == 8 ? fmt_version(data, buf, n) : -2;
  case 0x02au: return dlc == 8 ? fmt_telemetry_torque(data, buf, n) : -2;
  case 0x02bu: return dlc == 8 ? fmt_telemetry_forces(data, buf, n) : -2;
  case 0x02cu: return dlc == 8 ? fmt_telemetry_margins_a(data, buf, n) : -2;
  case 0x02du: return dlc == 8 ? fmt_telemetry_margins_b(data, buf, n) : -2;
  case 0x02eu: return dlc == 8 ? fmt_telemetry_range(data, buf, n) : -2;
  case 0x02fu: return dlc == 8 ? fmt_bus_health(data, buf, n) : -2;
  case 0x030u: return dlc == 8 ? fmt_rejects(data, buf, n) : -2;
  case 0x031u: return dlc == 8 ? fmt_timing(data, buf, n) : -2;
  case 0x032u: return dlc == 8 ? fmt_tick_stats(data, buf, n) : -2;
  case 0x033u: return dlc == 8 ? fmt_counters(data, buf, n) : -2;
  case 0x034u: return dlc == 8 ? fmt_telemetry_status(data, buf, n) : -2;
  case 0x035u: return dlc == 8 ? fmt_reject_totals_a(data, buf, n) : -2;
  case 0x036u: return dlc == 8 ? fmt_reject_totals_b(data, buf, n) : -2;
  case 0x037u: return dlc == 8 ? fmt_param_save(data, buf, n) : -2;
  case 0x038u: return dlc == 8 ? fmt_param_erase(data, buf, n) : -2;
  case 0x039u: return dlc == 8 ? fmt_param_store_reply(data, buf, n) : -2;
  case 0x03au: return dlc == 8 ? fmt_sensor_imu(data, buf, n) : -2;
  case 0x03bu: return dlc == 8 ? fmt_sensor_wheel(data, buf, n) : -2;
  case 0x03cu: return dlc == 8 ? fmt_drive_torque(data, buf, n) : -2;
  default: return -1;
  }
}
