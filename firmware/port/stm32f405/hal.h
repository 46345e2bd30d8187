/*
 * hal.h - the firmware core's hardware layer (firmware/core/fw_hw.h) on the
 * STM32F405: bxCAN1 (bxcan.h), the timer tick as the clock (tick.h), the
 * motor-output hook (motor.h) and the DWT cycle counter (cycles.h).
 *
 * CAN1 on PB8 (RX) / PB9 (TX), alternate function 9, 1 Mbit/s.  Filters:
 * bank 0 accepts this node's 32 command ids (node_id << 5 | 0..31, mask
 * 0x7E0), bank 1 the broadcast EstopBroadcast (id 0); everything else is
 * dropped by the hardware and never reaches the core.  Reception and
 * transmission go through the driver's interrupt-driven rings (CAN1_RX0 and
 * CAN1_TX interrupts, priority 1, above the tick's 2): send() queues and
 * pends the transmit interrupt, receive() takes from the receive ring.
 */
#ifndef STM32F405_HAL_H
#define STM32F405_HAL_H

#include <stdint.h>

#include "bxcan.h"
#include "fw_hw.h"

typedef struct stm32_hal {
  bxcan can;
  bxcan_status can_status; /**< result of the CAN set-up (BXCAN_OK when on the bus) */
  uint32_t time_last_us;   /**< last 32-bit tick_time_us() seen */
  uint64_t time_high_us;   /**< accumulated wraps of it */
} stm32_hal;

/** Set up CAN1 for node_id (pins, clock, 1 Mbit/s at the APB1 clock of
 *  clock_get(), filters, start) and fill hw with this port's functions.
 *  Returns the CAN status (also kept in hal->can_status); the hardware layer
 *  works either way: with CAN down, bus_status reports bus-off, so the core
 *  faults instead of running blind. */
bxcan_status stm32_hal_init(stm32_hal *hal, uint8_t node_id, bxcan_regs *regs, fw_hw *hw);

/** Per tick, before fw_core_tick(): TX accounting, error counters, bus-off recovery. */
void stm32_hal_poll(stm32_hal *hal);

#endif
