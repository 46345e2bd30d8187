/*
 * main.c - the flash image: the firmware core (firmware/core) on the
 * STM32F405.
 *
 * Reset_Handler has enabled the FPU, set up .data/.bss and the clocks
 * (port_system_init).  Here: the DWT, the hardware layer (CAN1 at 1 Mbit/s),
 * the core with the compiled-in parameters (data/sparky.params through
 * firmware/params), and the timer tick at FW_TICK_HZ.  Each tick runs in
 * thread mode: bus upkeep, fw_core_tick() (which drives the motor hook
 * exactly once), and the DWT cycle count of the whole tick.
 * A fault anywhere sets zero torque and resets the MCU; so does the
 * independent watchdog (iwdg.h), started before the first tick and refreshed
 * only when a tick completes, when the loop stalls.
 */
#include "cycles.h"
#include "fw_core.h"
#include "hal.h"
#include "iwdg.h"
#include "motor.h"
#include "port.h"
#include "regs.h"
#include "sparky_params_default.h"
#include "tick.h"

#ifndef FW_NODE_ID
#define FW_NODE_ID 1
#endif
#ifndef FW_TICK_HZ
#define FW_TICK_HZ TICK_RATE_DEFAULT_HZ
#endif
#ifndef FW_BUILD_ID
#define FW_BUILD_ID 0
#endif

static fw_core core;
static stm32_hal hal;
static iwdg watchdog;

/* IWDG_TICK_TIMEOUT_MS at the typical LSI.  Should the settings or the wait
 * for the LSI domain fail, it still runs (on the reset values, 512 ms
 * typical): a slower reset, never none. */
static void watchdog_start(void) {
  iwdg_attach(&watchdog, (iwdg_regs *)(uintptr_t)IWDG_BASE);
  uint8_t prescaler = 0u;
  uint16_t reload = IWDG_RLR_MAX;
  if (iwdg_settings(IWDG_TICK_TIMEOUT_MS, IWDG_LSI_TYP_HZ, &prescaler, &reload) != IWDG_OK) {
    prescaler = 0u;
    reload = IWDG_RLR_MAX;
  }
  (void)iwdg_start(&watchdog, prescaler, reload);
}

int main(void) {
  cycles_init();
  fw_hw hw;
  /* A CAN set-up failure is not fatal here on purpose: it is kept in
   * hal.can_status, bus_status() then reports bus-off and the core enters
   * FAULT with zero torque, which is what a node without a bus must do. */
  (void)stm32_hal_init(&hal, (uint8_t)FW_NODE_ID, (bxcan_regs *)(uintptr_t)CAN1_BASE, &hw);
  fw_config cfg = fw_config_default((uint8_t)FW_NODE_ID, (uint32_t)FW_TICK_HZ);
  const sparky_params params = SPARKY_PARAMS_DEFAULT_INIT;
  const fw_identity ident = {(uint32_t)FW_BUILD_ID};
  if (fw_core_init(&core, &hw, &cfg, &params, &ident) != 0 || tick_start((uint32_t)FW_TICK_HZ) != TICK_OK) {
    motor_output_safe();
    port_reset();
  }
  watchdog_start();
  uint32_t last = tick_count();
  for (;;) {
    last = tick_wait(last);
    uint32_t start = cycles_now();
    stm32_hal_poll(&hal);
    fw_core_tick(&core);
    cycles_tick_done(start);
    /* Missed ticks and the longest whole tick (port work included) reach the
     * TickStats and Counters frames. */
    const fw_tick_report rep = {tick_missed(), cycles_get()->worst};
    fw_core_port_report(&core, &rep);
    iwdg_refresh(&watchdog);
  }
}

void port_main_returned(int status) {
  (void)status;
  motor_output_safe();
  port_reset();
}

void port_fatal(uint32_t exception, uint32_t cfsr, uint32_t hfsr, uint32_t bfar) {
  (void)exception;
  (void)cfsr;
  (void)hfsr;
  (void)bfar;
  motor_output_safe();
  port_reset();
}
