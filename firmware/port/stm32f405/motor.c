/* motor.c - see motor.h. */
#include "motor.h"

static volatile float last_Nm;
static uint32_t rejected;
static volatile float board_Nm;

__attribute__((weak)) void board_motor_apply(float torque_Nm) { board_Nm = torque_Nm; }

void motor_output_set(float torque_Nm) {
  /* Bit test instead of isfinite(): no libm, and safe with any FP mode. */
  union {
    float f;
    uint32_t u;
  } v;
  v.f = torque_Nm;
  if ((v.u & 0x7F800000u) == 0x7F800000u) {
    rejected++;
    torque_Nm = 0.0f;
  }
  last_Nm = torque_Nm;
  board_motor_apply(torque_Nm);
}

void motor_output_safe(void) {
  last_Nm = 0.0f;
  board_motor_apply(0.0f);
}

float motor_output_last(void) { return last_Nm; }

uint32_t motor_output_rejected(void) { return rejected; }
