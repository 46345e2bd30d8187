/* plant_frames.c - see plant_frames.h. */
#include "plant_frames.h"

#include <math.h>
#include <stdbool.h>
#include <string.h>

#include "../firmware/proto/sparky_can.h"

/* The DBC's scales of the signals sent (check_cli's plant tests compare
 * them with the generated decoders). */
#define PITCH_SCALE 1e-4
#define PITCH_RATE_SCALE 1e-3
#define WHEEL_SCALE 1e-5
#define WHEEL_RATE_SCALE 1e-3
#define TORQUE_SCALE 1e-2

/* v / scale rounded into a 16-bit raw, or INT16_MIN when not finite or
 * when ok() refuses the raw (outside the signal's range). */
static int16_t raw16(double v, double scale, bool (*ok)(int16_t), int *bad, int bit) {
  const double r = round(v / scale);
  if (isfinite(r) && r >= -32767.0 && r <= 32767.0 && ok((int16_t)r))
    return (int16_t)r;
  *bad |= bit;
  return INT16_MIN;
}

int plant_pack_sensors(const plant_sample *s, uint8_t imu[8], uint8_t wheel[8]) {
  int bad = 0;
  struct sparky_can_sensor_imu_t im;
  memset(&im, 0, sizeof im);
  im.pitch = raw16(s->pitch_rad, PITCH_SCALE, sparky_can_sensor_imu_pitch_is_in_range, &bad,
                   PLANT_BAD_PITCH);
  im.pitch_rate = raw16(s->pitch_rate_radps, PITCH_RATE_SCALE,
                        sparky_can_sensor_imu_pitch_rate_is_in_range, &bad, PLANT_BAD_PITCH_RATE);
  im.imu_seq = s->seq;
  im.sample_time_us = s->sample_time_us & 0xFFFFFFu;
  struct sparky_can_sensor_wheel_t wh;
  memset(&wh, 0, sizeof wh);
  const double w = round(s->wheel_m / WHEEL_SCALE);
  if (isfinite(w) && fabs(w) <= 2147483647.0 &&
      sparky_can_sensor_wheel_wheel_position_is_in_range((int32_t)w)) {
    wh.wheel_position = (int32_t)w;
  } else {
    wh.wheel_position = INT32_MIN;
    bad |= PLANT_BAD_WHEEL;
  }
  wh.wheel_velocity =
      raw16(s->wheel_mps, WHEEL_RATE_SCALE, sparky_can_sensor_wheel_wheel_velocity_is_in_range,
            &bad, PLANT_BAD_WHEEL_RATE);
  wh.wheel_seq = s->seq;
  if (sparky_can_sensor_imu_pack(imu, &im, 8) != 8 ||
      sparky_can_sensor_wheel_pack(wheel, &wh, 8) != 8)
    return -1;
  return bad;
}

const char *plant_reject_name(plant_reject r) {
  switch (r) {
  case PLANT_REJ_FORMAT: return "format";
  case PLANT_REJ_DLC: return "dlc";
  case PLANT_REJ_RANGE: return "range";
  default: return "none";
  }
}

plant_reject plant_unpack_drive(int ext, int rtr, int err, unsigned dlc, const uint8_t data[8],
                                plant_drive *out) {
  if (ext || rtr || err)
    return PLANT_REJ_FORMAT;
  if (dlc != 8)
    return PLANT_REJ_DLC;
  struct sparky_can_drive_torque_t d;
  if (sparky_can_drive_torque_unpack(&d, data, 8) != 0 ||
      !sparky_can_drive_torque_torque_applied_is_in_range(d.torque_applied) ||
      !sparky_can_drive_torque_state_is_in_range(d.state) ||
      !sparky_can_drive_torque_sensors_fresh_is_in_range(d.sensors_fresh))
    return PLANT_REJ_RANGE;
  out->torque_Nm = (double)d.torque_applied * TORQUE_SCALE;
  out->state = d.state;
  out->sensors_fresh = d.sensors_fresh;
  out->imu_seq_echo = d.imu_seq_echo;
  out->sample_echo_us = d.sample_time_echo;
  return PLANT_REJ_NONE;
}
