/*
 * sensors.h - the board's sensor hooks: where the IMU's and the wheel
 * encoder's measurements enter the firmware (fw_sensor_hw, fw_hw.h).
 *
 * Once per tick the core's sensor read calls board_imu_read() and
 * board_encoder_read(), in the tick's context (thread mode).  A board file
 * overrides them (a strong definition) with its drivers: an IMU's fused
 * pitch and gyro rate, an encoder's counts times r1 and the gearing over
 * the counts per turn.  This port's defaults are weak and answer
 * "no sensor fitted" (the issue names no board): with both defaults the
 * core takes its sensors from the bus (SensorImu / SensorWheel frames, as
 * sparky-fw does), and with sensors_required = 1 and no such frames it
 * faults (Fault code sensor, Detail bit FW_SENSOR_DETAIL_NOT_FITTED).
 *
 * Each hook returns 1 with a new sample (written to its outputs), 0 when
 * there is none since the previous call (outputs untouched), or -1 when the
 * sensor is not fitted.  Units and ranges as fw_sensors (fw_hw.h): pitch in
 * rad from the vertical, + forward; rate in rad/s; wheel travel in m and
 * m/s, + forward.  *measured_us: when the sample was taken, on
 * tick_time_us() (tick_time.h; a driver stamps its data-ready interrupt),
 * at most 2^31 us before the call.  Bounded and non-blocking (a driver
 * reads what its interrupt or DMA left, never the bus itself).  A board
 * with only one sensor fitted leaves that part never fresh.
 */
#ifndef STM32F405_SENSORS_H
#define STM32F405_SENSORS_H

#include <stdint.h>

#include "fw_hw.h"
#include "hal.h"

/** Board hook: the torso IMU.  Weak default: -1 (not fitted). */
int board_imu_read(float *pitch_rad, float *pitch_rate_radps, uint32_t *measured_us);

/** Board hook: the wheel encoder.  Weak default: -1 (not fitted). */
int board_encoder_read(float *wheel_pos_m, float *wheel_vel_mps, uint32_t *measured_us);

/** The sensor table for fw_core_attach_sensors(); hal gives the clock
 *  (its 64-bit extension of tick_time_us(), as hw.now_us). */
fw_sensor_hw stm32_sensors_table(stm32_hal *hal);

#endif
