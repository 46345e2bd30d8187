/* system.c - port_system_init (see port.h). */
#include "clock.h"
#include "motor.h"
#include "port.h"
#include "regs.h"

void port_system_init(void) {
  /* Separate handlers for MemManage, BusFault, UsageFault (all routed to the
   * fault path, which then reports the precise cause from CFSR). */
  SCB_SHCSR |= SCB_SHCSR_FAULTS_ENA;
  motor_output_safe();
  (void)clock_setup();
}
