/* sensors.c - see sensors.h. */
#include "sensors.h"

#include "tick.h"
#include "tick_time.h"

/* The defaults write no output (nothing is fitted): the parameters are a
 * board's outputs all the same. */
/* NOLINTBEGIN(readability-non-const-parameter) */
__attribute__((weak)) int board_imu_read(float *pitch_rad, float *pitch_rate_radps,
                                         uint32_t *measured_us) {
  (void)pitch_rad;
  (void)pitch_rate_radps;
  (void)measured_us;
  return -1;
}

__attribute__((weak)) int board_encoder_read(float *wheel_pos_m, float *wheel_vel_mps,
                                             uint32_t *measured_us) {
  (void)wheel_pos_m;
  (void)wheel_vel_mps;
  (void)measured_us;
  return -1;
}
/* NOLINTEND(readability-non-const-parameter) */

/* A hook's 32-bit time on the core's 64-bit clock: now minus the age. */
static uint64_t on_core_clock(stm32_hal *h, uint32_t measured_us) {
  uint32_t now32 = tick_time_us();
  uint64_t now = tick_time_extend(now32, &h->time_last_us, &h->time_high_us);
  uint32_t age = now32 - measured_us;
  return age <= now ? now - age : 0u;
}

static int sensors_read(void *ctx, fw_sensors *out) {
  stm32_hal *h = ctx;
  float a, b;
  uint32_t t;
  int bits = 0;
  int imu = board_imu_read(&a, &b, &t);
  if (imu == 1) {
    out->pitch_rad = (sparky_real)a;
    out->pitch_rate_radps = (sparky_real)b;
    out->imu_us = on_core_clock(h, t);
    out->imu_seq++;
    bits |= FW_SENSOR_IMU;
  }
  int enc = board_encoder_read(&a, &b, &t);
  if (enc == 1) {
    out->wheel_pos_m = (sparky_real)a;
    out->wheel_vel_mps = (sparky_real)b;
    out->wheel_us = on_core_clock(h, t);
    out->wheel_seq++;
    bits |= FW_SENSOR_WHEEL;
  }
  return imu < 0 && enc < 0 ? FW_SENSOR_NOT_FITTED : bits;
}

fw_sensor_hw stm32_sensors_table(stm32_hal *hal) {
  fw_sensor_hw s;
  s.ctx = hal;
  s.read = sensors_read;
  return s;
}
