/* test_proto.c - round trip of every message of data/sparky.dbc through the
 * cantools-generated pack/unpack code; the id scheme; the physical ranges
 * the core saturates to agree with the DBC. */
#include <check.h>
#include <errno.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "fw_core.h"
#include "sparky_can.h"

#define FEQ(a, b, tol) ck_assert_double_eq_tol((double)(a), (double)(b), (double)(tol))

/* Pack, unpack, compare the structs; pack into too short a buffer fails;
 * every frame is 8 bytes.  Fills the struct from `fill` with seed s. */
#define ROUND_TRIP(name, fill)                                                                     \
  do {                                                                                             \
    for (unsigned s = 0; s < 64; ++s) {                                                            \
      struct sparky_can_##name##_t a, b;                                                           \
      uint8_t buf[8];                                                                              \
      memset(&a, 0, sizeof a);                                                                     \
      memset(&b, 0, sizeof b); /* (unselected multiplexed signals stay 0) */                       \
      fill;                                                                                        \
      ck_assert_int_eq(sparky_can_##name##_pack(buf, &a, sizeof buf), 8);                          \
      ck_assert_int_eq(sparky_can_##name##_unpack(&b, buf, sizeof buf), 0);                        \
      /* bit-exact round trip; both zero-filled first, so padding agrees */                        \
      ck_assert_int_eq(                                                                            \
          memcmp(&a, &b, sizeof a),                                                                \
          0); /* NOLINT(bugprone-suspicious-memory-comparison,cert-exp42-c,cert-flp37-c) */        \
      ck_assert_int_eq(sparky_can_##name##_pack(buf, &a, 7), -EINVAL);                             \
      ck_assert_int_eq(sparky_can_##name##_unpack(&b, buf, 7), -EINVAL);                           \
    }                                                                                              \
  } while (0)

/* Pseudo-random raw values, including the extremes (seeds 0 and 1). */
static uint32_t rv(unsigned s, unsigned salt) {
  if (s == 0) {
    return 0u;
  }
  if (s == 1) {
    return 0xFFFFFFFFu;
  }
  uint32_t x = s * 2654435761u ^ (salt * 40503u + 0x9E3779B9u);
  x ^= x >> 13;
  x *= 0x5bd1e995u;
  return x ^ (x >> 15);
}
#define U(bits, salt) ((uint32_t)(rv(s, salt) & (uint32_t)((1ull << (bits)) - 1u)))
#define S16(salt) ((int16_t)(uint16_t)rv(s, salt))
static float fv(unsigned s, unsigned salt) {
  if (s == 0) {
    return 0.0f;
  }
  return ((float)(rv(s, salt) % 2000001u) - 1e6f) * 0.37f;
}

START_TEST(rt_host_to_node) {
  ROUND_TRIP(estop_broadcast, a.source = (uint8_t)U(8, 1));
  ROUND_TRIP(estop, a.source = (uint8_t)U(8, 1));
  ROUND_TRIP(command, {
    a.mode = (uint8_t)(s % 3);
    a.contact_mode = (uint8_t)U(2, 2);
    a.direction = (uint8_t)U(2, 3);
    a.seq = (uint8_t)U(8, 4);
    if (a.mode == 1)
      a.torque_setpoint = S16(5);
    if (a.mode == 2)
      a.accel_setpoint = S16(6);
    /* Theta and Phi belong to the torque and accel modes: an idle Command
     * carries neither (bytes 4..7 are 0). */
    if (a.mode != 0)
      a.theta = (uint16_t)U(16, 7);
    if (a.mode != 0)
      a.phi = S16(8);
  });
  ROUND_TRIP(clear_faults, a.clear_estop = (uint8_t)U(1, 1));
  ROUND_TRIP(param_set, {
    a.param_id = (uint8_t)U(8, 1);
    a.token = (uint8_t)U(8, 2);
    a.value = fv(s, 3);
  });
  ROUND_TRIP(param_get, {
    a.param_id = (uint8_t)U(8, 1);
    a.token = (uint8_t)U(8, 2);
  });
  ROUND_TRIP(version_get, a.token = (uint8_t)U(8, 1));
  ROUND_TRIP(sensor_imu, {
    a.pitch = S16(1);
    a.pitch_rate = S16(2);
    a.imu_seq = (uint8_t)U(8, 3);
    a.sample_time_us = U(24, 4);
  });
  ROUND_TRIP(sensor_wheel, {
    a.wheel_position = (int32_t)U(32, 1);
    a.wheel_velocity = S16(2);
    a.wheel_seq = (uint8_t)U(8, 3);
  });
}
END_TEST

START_TEST(rt_node_to_host) {
  ROUND_TRIP(fault, {
    a.code = (uint8_t)U(8, 1);
    a.active = (uint8_t)U(1, 2);
    a.fault_bits = (uint8_t)U(8, 3);
    a.fault_seq = (uint8_t)U(8, 4);
    a.detail = U(32, 5);
  });
  ROUND_TRIP(heartbeat, {
    a.state = (uint8_t)U(3, 1);
    a.control_mode = (uint8_t)U(2, 2);
    a.watchdog_expired = (uint8_t)U(1, 3);
    a.hb_seq = (uint8_t)U(8, 4);
    a.cmd_seq_echo = (uint8_t)U(8, 5);
    a.fault_bits = (uint8_t)U(8, 6);
    a.limiter_bits = (uint16_t)U(14, 7);
    a.uptime = (uint16_t)U(16, 8);
  });
  ROUND_TRIP(param_reply, {
    a.param_id = (uint8_t)U(8, 1);
    a.token = (uint8_t)U(8, 2);
    a.status = (uint8_t)U(8, 3);
    a.error = (uint8_t)U(8, 4);
    a.value = fv(s, 5);
  });
  ROUND_TRIP(version, {
    a.protocol_major = (uint8_t)U(8, 1);
    a.protocol_minor = (uint8_t)U(8, 2);
    a.firmware_major = (uint8_t)U(8, 3);
    a.firmware_minor = (uint8_t)U(8, 4);
    a.firmware_patch = (uint8_t)U(8, 5);
    a.build_id = U(24, 6);
  });
  ROUND_TRIP(drive_torque, {
    a.torque_applied = S16(1);
    a.state = (uint8_t)U(3, 2);
    a.sensors_fresh = (uint8_t)U(2, 3);
    a.imu_seq_echo = (uint8_t)U(8, 4);
    a.wheel_seq_echo = (uint8_t)U(8, 5);
    a.sample_time_echo = U(24, 6);
  });
  ROUND_TRIP(telemetry_torque, {
    a.torque_applied = S16(1);
    a.torque_requested = S16(2);
    a.accel_predicted = S16(3);
    a.cmd_seq_echo = (uint8_t)U(8, 4);
    a.tlm_seq = (uint8_t)U(8, 5);
  });
  ROUND_TRIP(telemetry_forces, {
    a.f_lx = S16(1);
    a.f_ly = S16(2);
    a.f_ox = S16(3);
    a.f_oy = S16(4);
  });
  ROUND_TRIP(telemetry_margins_a, {
    a.margin_floor = S16(1);
    a.margin_contact = S16(2);
    a.margin_contact_dir = S16(3);
    a.margin_slip = S16(4);
  });
  ROUND_TRIP(telemetry_margins_b, {
    a.margin_tip_front = S16(1);
    a.margin_tip_back = S16(2);
    a.margin_torque = S16(3);
    a.margin_stick = S16(4);
  });
  ROUND_TRIP(telemetry_range, {
    a.torque_lo = S16(1);
    a.torque_hi = S16(2);
    a.lo_bits = (uint16_t)U(14, 3);
    a.hi_bits = (uint16_t)U(14, 4);
  });
  ROUND_TRIP(bus_health, {
    a.tx_errors = (uint8_t)U(8, 1);
    a.rx_errors = (uint8_t)U(8, 2);
    a.bus_off_count = (uint16_t)U(16, 3);
    a.rx_overrun = (uint16_t)U(16, 4);
    a.tx_failures = (uint16_t)U(16, 5);
  });
  ROUND_TRIP(rejects, {
    a.rej_dlc = (uint8_t)U(8, 1);
    a.rej_unknown_id = (uint8_t)U(8, 2);
    a.rej_format = (uint8_t)U(8, 3);
    a.rej_not_finite = (uint8_t)U(8, 4);
    a.rej_range = (uint8_t)U(8, 5);
    a.rej_state = (uint8_t)U(8, 6);
    a.rej_seq = (uint8_t)U(8, 7);
    a.rej_overrun = (uint8_t)U(8, 8);
  });
  ROUND_TRIP(timing, {
    a.uptime_ms = U(32, 1);
    a.tick_cycles = U(32, 2);
  });
  ROUND_TRIP(tick_stats, {
    a.tick_cycles_max = U(32, 1);
    a.port_tick_cycles_max = U(32, 2);
  });
  ROUND_TRIP(counters, {
    a.missed_ticks = U(32, 1);
    a.commands_superseded = (uint16_t)U(16, 2);
    a.internal_errors = (uint16_t)U(16, 3);
  });
  ROUND_TRIP(reject_totals_a, {
    a.rej_dlc = (uint16_t)U(16, 1);
    a.rej_unknown_id = (uint16_t)U(16, 2);
    a.rej_format = (uint16_t)U(16, 3);
    a.rej_not_finite = (uint16_t)U(16, 4);
  });
  ROUND_TRIP(reject_totals_b, {
    a.rej_range = (uint16_t)U(16, 1);
    a.rej_state = (uint16_t)U(16, 2);
    a.rej_seq = (uint16_t)U(16, 3);
    a.rej_overrun = (uint16_t)U(16, 4);
  });
  ROUND_TRIP(telemetry_status, {
    a.forward_flags = (uint16_t)U(14, 1);
    a.eval_flags = (uint16_t)U(14, 2);
    a.tlm_seq = (uint8_t)U(8, 3);
    a.uptime_ms = U(24, 4);
  });
}
END_TEST

/* A hand-computed frame: the byte layout is little-endian as documented. */
START_TEST(command_layout) {
  struct sparky_can_command_t m;
  uint8_t d[8];
  sparky_can_command_init(&m);
  m.mode = 1;
  m.contact_mode = 2;
  m.direction = 1;
  m.seq = 0x7B;
  m.torque_setpoint = sparky_can_command_torque_setpoint_encode(12.34f); /* 1234 = 0x04D2 */
  m.theta = sparky_can_command_theta_encode(1.5708f);                    /* 15708 = 0x3D5C */
  m.phi = sparky_can_command_phi_encode(-0.1f);                          /* -1000 = 0xFC18 */
  sparky_can_command_pack(d, &m, 8);
  const uint8_t want[8] = {0x19, 0x7B, 0xD2, 0x04, 0x5C, 0x3D, 0x18, 0xFC};
  ck_assert_int_eq(memcmp(d, want, 8), 0);
  FEQ(sparky_can_command_torque_setpoint_decode(m.torque_setpoint), 12.34f, 1e-4f);
}
END_TEST

/* Physical values survive encode/decode to within half a step. */
START_TEST(phys_round_trip) {
  for (int i = -300; i <= 300; ++i) {
    float T = (float)i * 0.9973f;
    FEQ(sparky_can_command_torque_setpoint_decode(sparky_can_command_torque_setpoint_encode(T)), T,
        0.005f + 1e-4f);
    float a = (float)i * 0.0997f;
    FEQ(sparky_can_command_accel_setpoint_decode(sparky_can_command_accel_setpoint_encode(a)), a,
        0.0005f + 1e-5f);
    float F = (float)i * 9.97f;
    FEQ(sparky_can_telemetry_forces_f_lx_decode(sparky_can_telemetry_forces_f_lx_encode(F)), F,
        0.05f + 1e-3f);
  }
}
END_TEST

/* The limits the core saturates telemetry to (300 N*m, 30 m/s^2, 3000 N)
 * are the DBC's: just inside passes is_in_phys_range, just outside fails. */
START_TEST(saturation_limits_match_dbc) {
  ck_assert(sparky_can_telemetry_torque_torque_applied_is_in_phys_range(300.0f));
  ck_assert(!sparky_can_telemetry_torque_torque_applied_is_in_phys_range(300.01f));
  ck_assert(sparky_can_telemetry_torque_torque_applied_is_in_phys_range(-300.0f));
  ck_assert(sparky_can_telemetry_torque_accel_predicted_is_in_phys_range(30.0f));
  ck_assert(!sparky_can_telemetry_torque_accel_predicted_is_in_phys_range(30.01f));
  ck_assert(sparky_can_telemetry_forces_f_oy_is_in_phys_range(3000.0f));
  ck_assert(!sparky_can_telemetry_forces_f_oy_is_in_phys_range(3000.1f));
  ck_assert(sparky_can_telemetry_margins_b_margin_tip_front_is_in_phys_range(300.0f));
  ck_assert(!sparky_can_telemetry_margins_b_margin_tip_front_is_in_phys_range(300.1f));
  ck_assert(sparky_can_telemetry_range_torque_hi_is_in_phys_range((float)FW_TORQUE_MAX_NM));
  ck_assert(sparky_can_command_torque_setpoint_is_in_phys_range((float)FW_TORQUE_MAX_NM));
  ck_assert(!sparky_can_command_torque_setpoint_is_in_phys_range((float)FW_TORQUE_MAX_NM + 0.01f));
  ck_assert(sparky_can_drive_torque_torque_applied_is_in_phys_range(300.0f));
  ck_assert(!sparky_can_drive_torque_torque_applied_is_in_phys_range(300.01f));
  /* The sensor ranges the core checks a board's samples against (fw_hw.h)
   * are the frames' ranges: a board and a plant are judged alike. */
  ck_assert(sparky_can_sensor_imu_pitch_is_in_phys_range(FW_SENSOR_PITCH_MAX_RAD));
  ck_assert(!sparky_can_sensor_imu_pitch_is_in_phys_range(FW_SENSOR_PITCH_MAX_RAD + 1e-3f));
  ck_assert(sparky_can_sensor_imu_pitch_rate_is_in_phys_range(-FW_SENSOR_RATE_MAX_RADPS));
  ck_assert(!sparky_can_sensor_imu_pitch_rate_is_in_phys_range(FW_SENSOR_RATE_MAX_RADPS + 1e-2f));
  ck_assert(sparky_can_sensor_wheel_wheel_position_is_in_phys_range(FW_SENSOR_POS_MAX_M));
  ck_assert(!sparky_can_sensor_wheel_wheel_position_is_in_phys_range(FW_SENSOR_POS_MAX_M + 1.0f));
  ck_assert(sparky_can_sensor_wheel_wheel_velocity_is_in_phys_range(FW_SENSOR_VEL_MAX_MPS));
  ck_assert(
      !sparky_can_sensor_wheel_wheel_velocity_is_in_phys_range(FW_SENSOR_VEL_MAX_MPS + 1e-2f));
  /* The "no measurement" raw minimum is below each sensor signal's range. */
  ck_assert(!sparky_can_sensor_imu_pitch_is_in_range(-32768));
  ck_assert(!sparky_can_sensor_imu_pitch_rate_is_in_range(-32768));
  ck_assert(!sparky_can_sensor_wheel_wheel_velocity_is_in_range(-32768));
}
END_TEST

START_TEST(id_scheme) {
  const uint32_t ids[] = {SPARKY_CAN_ESTOP_FRAME_ID,
                          SPARKY_CAN_FAULT_FRAME_ID,
                          SPARKY_CAN_HEARTBEAT_FRAME_ID,
                          SPARKY_CAN_COMMAND_FRAME_ID,
                          SPARKY_CAN_CLEAR_FAULTS_FRAME_ID,
                          SPARKY_CAN_PARAM_SET_FRAME_ID,
                          SPARKY_CAN_PARAM_GET_FRAME_ID,
                          SPARKY_CAN_PARAM_REPLY_FRAME_ID,
                          SPARKY_CAN_VERSION_GET_FRAME_ID,
                          SPARKY_CAN_VERSION_FRAME_ID,
                          SPARKY_CAN_TELEMETRY_TORQUE_FRAME_ID,
                          SPARKY_CAN_TELEMETRY_FORCES_FRAME_ID,
                          SPARKY_CAN_TELEMETRY_MARGINS_A_FRAME_ID,
                          SPARKY_CAN_TELEMETRY_MARGINS_B_FRAME_ID,
                          SPARKY_CAN_TELEMETRY_RANGE_FRAME_ID,
                          SPARKY_CAN_BUS_HEALTH_FRAME_ID,
                          SPARKY_CAN_REJECTS_FRAME_ID,
                          SPARKY_CAN_TIMING_FRAME_ID,
                          SPARKY_CAN_TICK_STATS_FRAME_ID,
                          SPARKY_CAN_COUNTERS_FRAME_ID,
                          SPARKY_CAN_TELEMETRY_STATUS_FRAME_ID,
                          SPARKY_CAN_REJECT_TOTALS_A_FRAME_ID,
                          SPARKY_CAN_REJECT_TOTALS_B_FRAME_ID,
                          SPARKY_CAN_PARAM_SAVE_FRAME_ID,
                          SPARKY_CAN_PARAM_ERASE_FRAME_ID,
                          SPARKY_CAN_PARAM_STORE_REPLY_FRAME_ID,
                          SPARKY_CAN_SENSOR_IMU_FRAME_ID,
                          SPARKY_CAN_SENSOR_WHEEL_FRAME_ID,
                          SPARKY_CAN_DRIVE_TORQUE_FRAME_ID};
  for (unsigned i = 0; i < sizeof ids / sizeof ids[0]; ++i) {
    ck_assert_uint_eq(ids[i] >> FW_NODE_SHIFT, 1u); /* the DBC describes node 1 */
    ck_assert_uint_eq(ids[i] & FW_CMD_MASK, i);     /* command ids 0..28 in order */
    ck_assert_uint_eq(FW_FRAME_ID(63, ids[i]), (63u << 5) | i);
    ck_assert_uint_le(FW_FRAME_ID(63, ids[i]), 0x7FFu);
  }
  ck_assert_uint_eq(SPARKY_CAN_ESTOP_BROADCAST_FRAME_ID, 0u);
  ck_assert_uint_eq(SPARKY_CAN_COMMAND_LENGTH, 8u);
  ck_assert_uint_eq(SPARKY_CAN_TIMING_LENGTH, 8u);
}
END_TEST

Suite *proto_suite(void);
Suite *proto_suite(void) {
  Suite *s = suite_create("firmware-proto");
  TCase *tc = tcase_create("round-trip");
  tcase_add_test(tc, rt_host_to_node);
  tcase_add_test(tc, rt_node_to_host);
  tcase_add_test(tc, command_layout);
  tcase_add_test(tc, phys_round_trip);
  tcase_add_test(tc, saturation_limits_match_dbc);
  tcase_add_test(tc, id_scheme);
  suite_add_tcase(s, tc);
  return s;
}
