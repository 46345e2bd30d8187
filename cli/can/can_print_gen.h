/* can_print_gen.h - GENERATED from data/sparky.dbc by cli/can/gen_print.py; do not edit.
 *
 * Printing of decoded frames for `sparky-dyn can monitor`, through the
 * cantools-generated unpack/decode functions. frame_id is the id as the
 * DBC defines it (node 1; EstopBroadcast 0): map other nodes with
 * (id & 0x1F) | 0x20 first. */
#ifndef SPARKY_CLI_CAN_PRINT_GEN_H
#define SPARKY_CLI_CAN_PRINT_GEN_H

#include <stddef.h>
#include <stdint.h>

/** Message name for a DBC frame id, NULL if the DBC has none. */
const char *can_print_name(uint32_t frame_id);

/** Write " Name=value ..." for every signal into buf (always terminated,
 *  truncated to n), a value outside its DBC range marked "!".  Returns
 *  the number of such values (0: decoded cleanly), -1 for an id the DBC
 *  does not define, -2 for a length other than the message's. */
int can_print_signals(uint32_t frame_id, const uint8_t *data, uint8_t dlc, char *buf, size_t n);

/* The range the DBC gives each signal of the frames the host sends, in
 * its physical unit: CAN_LIMIT_<MESSAGE>_<SIGNAL>_MIN and _MAX, for the
 * host tools to check what they are asked to send. */
#define CAN_LIMIT_ESTOP_BROADCAST_SOURCE_MIN (0.0)
#define CAN_LIMIT_ESTOP_BROADCAST_SOURCE_MAX (255.0)
#define CAN_LIMIT_SYNC_TICK_COUNT_MIN (0.0)
#define CAN_LIMIT_SYNC_TICK_COUNT_MAX (4294967295.0)
#define CAN_LIMIT_SYNC_PERIOD_US_MIN (1.0)
#define CAN_LIMIT_SYNC_PERIOD_US_MAX (1000000.0)
#define CAN_LIMIT_ESTOP_SOURCE_MIN (0.0)
#define CAN_LIMIT_ESTOP_SOURCE_MAX (255.0)
#define CAN_LIMIT_COMMAND_MODE_MIN (0.0)
#define CAN_LIMIT_COMMAND_MODE_MAX (3.0)
#define CAN_LIMIT_COMMAND_CONTACT_MODE_MIN (0.0)
#define CAN_LIMIT_COMMAND_CONTACT_MODE_MAX (2.0)
#define CAN_LIMIT_COMMAND_DIRECTION_MIN (0.0)
#define CAN_LIMIT_COMMAND_DIRECTION_MAX (2.0)
#define CAN_LIMIT_COMMAND_SEQ_MIN (0.0)
#define CAN_LIMIT_COMMAND_SEQ_MAX (255.0)
#define CAN_LIMIT_COMMAND_TORQUE_SETPOINT_MIN (-300.0)
#define CAN_LIMIT_COMMAND_TORQUE_SETPOINT_MAX (300.0)
#define CAN_LIMIT_COMMAND_ACCEL_SETPOINT_MIN (-30.0)
#define CAN_LIMIT_COMMAND_ACCEL_SETPOINT_MAX (30.0)
#define CAN_LIMIT_COMMAND_VELOCITY_SETPOINT_MIN (-5.0)
#define CAN_LIMIT_COMMAND_VELOCITY_SETPOINT_MAX (5.0)
#define CAN_LIMIT_COMMAND_THETA_MIN (0.002)
#define CAN_LIMIT_COMMAND_THETA_MAX (3.1396)
#define CAN_LIMIT_COMMAND_PHI_MIN (-1.5708)
#define CAN_LIMIT_COMMAND_PHI_MAX (1.5708)
#define CAN_LIMIT_CLEAR_FAULTS_CLEAR_ESTOP_MIN (0.0)
#define CAN_LIMIT_CLEAR_FAULTS_CLEAR_ESTOP_MAX (1.0)
#define CAN_LIMIT_PARAM_SET_PARAM_ID_MIN (0.0)
#define CAN_LIMIT_PARAM_SET_PARAM_ID_MAX (255.0)
#define CAN_LIMIT_PARAM_SET_TOKEN_MIN (0.0)
#define CAN_LIMIT_PARAM_SET_TOKEN_MAX (255.0)
#define CAN_LIMIT_PARAM_SET_VALUE_MIN (-1000000.0)
#define CAN_LIMIT_PARAM_SET_VALUE_MAX (1000000.0)
#define CAN_LIMIT_PARAM_GET_PARAM_ID_MIN (0.0)
#define CAN_LIMIT_PARAM_GET_PARAM_ID_MAX (255.0)
#define CAN_LIMIT_PARAM_GET_TOKEN_MIN (0.0)
#define CAN_LIMIT_PARAM_GET_TOKEN_MAX (255.0)
#define CAN_LIMIT_VERSION_GET_TOKEN_MIN (0.0)
#define CAN_LIMIT_VERSION_GET_TOKEN_MAX (255.0)
#define CAN_LIMIT_PARAM_SAVE_TOKEN_MIN (0.0)
#define CAN_LIMIT_PARAM_SAVE_TOKEN_MAX (255.0)
#define CAN_LIMIT_PARAM_ERASE_TOKEN_MIN (0.0)
#define CAN_LIMIT_PARAM_ERASE_TOKEN_MAX (255.0)
#define CAN_LIMIT_SENSOR_IMU_PITCH_MIN (-3.1416)
#define CAN_LIMIT_SENSOR_IMU_PITCH_MAX (3.1416)
#define CAN_LIMIT_SENSOR_IMU_PITCH_RATE_MIN (-30.0)
#define CAN_LIMIT_SENSOR_IMU_PITCH_RATE_MAX (30.0)
#define CAN_LIMIT_SENSOR_IMU_IMU_SEQ_MIN (0.0)
#define CAN_LIMIT_SENSOR_IMU_IMU_SEQ_MAX (255.0)
#define CAN_LIMIT_SENSOR_IMU_SAMPLE_TIME_US_MIN (0.0)
#define CAN_LIMIT_SENSOR_IMU_SAMPLE_TIME_US_MAX (16777215.0)
#define CAN_LIMIT_SENSOR_WHEEL_WHEEL_POSITION_MIN (-20000.0)
#define CAN_LIMIT_SENSOR_WHEEL_WHEEL_POSITION_MAX (20000.0)
#define CAN_LIMIT_SENSOR_WHEEL_WHEEL_VELOCITY_MIN (-30.0)
#define CAN_LIMIT_SENSOR_WHEEL_WHEEL_VELOCITY_MAX (30.0)
#define CAN_LIMIT_SENSOR_WHEEL_WHEEL_SEQ_MIN (0.0)
#define CAN_LIMIT_SENSOR_WHEEL_WHEEL_SEQ_MAX (255.0)

#endif
