/*
 * motor.h - the motor-output hook: where the controller's torque command
 * leaves the firmware for the board's drive.
 *
 * motor_output_set() is called once per tick with the commanded torque
 * (both wheels together, N*m); it records the value and calls
 * board_motor_apply(), which a board port provides (PWM duty or the current
 * set-point of its FOC loop: torque / (k_t * gear)).  This port's default
 * board_motor_apply() is weak and only records, because the drive stage is
 * board-specific (no board is chosen for this port); a board file overrides it.
 * motor_output_safe() commands zero torque from any context (faults).
 */
#ifndef STM32F405_MOTOR_H
#define STM32F405_MOTOR_H

#include <stdint.h>

/** Command torque_Nm (non-finite values become 0 and are counted). */
void motor_output_set(float torque_Nm);

/** Zero torque now (fault handlers, start-up). */
void motor_output_safe(void);

/** Last torque handed to the board (N*m). */
float motor_output_last(void);

/** Commands replaced by 0 because they were NaN or infinite. */
uint32_t motor_output_rejected(void);

/** Board hook: apply torque_Nm.  Weak default in motor.c (records only). */
void board_motor_apply(float torque_Nm);

#endif
