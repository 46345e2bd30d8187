/*
 * plant_frames.h - the frames of `sparky-dyn plant` (data/sparky.dbc,
 * docs/protocol.md, Sensors): the board's sensor samples it sends
 * (SensorImu, SensorWheel) and the node's DriveTorque it applies.
 *
 * Pure packing on the generated code of firmware/proto/: no socket, no
 * clock, so that every value and every rejection is testable.  Physical
 * values are rounded to the DBC's scale in double precision (the generated
 * *_encode helpers go through float, which loses wheel positions beyond a
 * few hundred metres); a value outside its DBC range is sent as the
 * signal's raw minimum (INT16_MIN, INT32_MIN), below every range, which the
 * node rejects as "no valid measurement" (class range): a sensor never
 * saturates a reading silently.
 */
#ifndef SPARKY_CLI_PLANT_FRAMES_H
#define SPARKY_CLI_PLANT_FRAMES_H

#include <stdint.h>

/** One sample of the board's sensors, in the units of fw_sensors
 *  (firmware/core/fw_hw.h): pitch from the vertical (rad, + leaning
 *  forward), its rate (rad/s), wheel travel r1 * wheel angle (m, +
 *  forward) and its rate (m/s). */
typedef struct plant_sample {
  double pitch_rad, pitch_rate_radps;
  double wheel_m, wheel_mps;
  uint8_t seq;             /**< ImuSeq and WheelSeq: +1 per sample, modulo 256 */
  uint32_t sample_time_us; /**< the plant's clock at the sample, modulo 2^24 us */
} plant_sample;

/** Bits of plant_pack_sensors()' result: which signals went out as "no
 *  valid measurement" (outside their DBC range, or not finite). */
enum {
  PLANT_BAD_PITCH = 1u << 0,
  PLANT_BAD_PITCH_RATE = 1u << 1,
  PLANT_BAD_WHEEL = 1u << 2,
  PLANT_BAD_WHEEL_RATE = 1u << 3
};

/** Pack s into the 8 data bytes of SensorImu (imu) and SensorWheel
 *  (wheel).  Returns the PLANT_BAD_* bits of the signals sent as "no
 *  valid measurement" (0: all in range), or -1 when the generated packing
 *  failed (an internal error: not expected with 8-byte buffers). */
int plant_pack_sensors(const plant_sample *s, uint8_t imu[8], uint8_t wheel[8]);

/** DriveTorque, decoded. */
typedef struct plant_drive {
  double torque_Nm;        /**< TorqueApplied */
  uint8_t state;           /**< FW_STATE_* of the node after its tick */
  uint8_t sensors_fresh;   /**< bit 0 IMU, bit 1 wheel */
  uint8_t imu_seq_echo;    /**< ImuSeq of the sample in force */
  uint32_t sample_echo_us; /**< SampleTimeUs of the sample in force (0 before the first) */
} plant_drive;

/** Why a DriveTorque frame was rejected. */
typedef enum plant_reject {
  PLANT_REJ_NONE = 0,
  PLANT_REJ_FORMAT, /**< an extended, remote or error frame with the id */
  PLANT_REJ_DLC,    /**< a length other than 8 */
  PLANT_REJ_RANGE,  /**< a signal outside its DBC range (or the unpack failed) */
  PLANT_REJ_COUNT
} plant_reject;

/** Name of a rejection class ("format", "dlc", "range"). */
const char *plant_reject_name(plant_reject r);

/** Decode one frame that carries the DriveTorque id: flags as received
 *  (ext, rtr, err), its length dlc and data.  PLANT_REJ_NONE with *out
 *  filled, or why it is rejected (*out untouched). */
plant_reject plant_unpack_drive(int ext, int rtr, int err, unsigned dlc, const uint8_t data[8],
                                plant_drive *out);

#endif
