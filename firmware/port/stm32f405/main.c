/*
 * main.c - the flash image: the firmware core (firmware/core) on the
 * STM32F405.
 *
 * Reset_Handler has enabled the FPU, set up .data/.bss and the clocks
 * (port_system_init).  Here: the DWT, the saved parameters (flash sectors
 * 10 and 11, flash.h; else the compiled-in ones, data/sparky.params through
 * firmware/params), the hardware layer (CAN1 at 1 Mbit/s, at the saved
 * boot_node_id, else FW_NODE_ID), the core, and the TIM2 tick at FW_TICK_HZ.  Each tick runs in
 * thread mode: bus upkeep, fw_core_tick() (which drives the motor hook
 * exactly once), and the DWT cycle count of the whole tick.
 * A fault anywhere sets zero torque and resets the MCU.
 */
#include "cycles.h"
#include "flash.h"
#include "fw_core.h"
#include "hal.h"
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
static stm32_flash flash;

/* End of what the image occupies in flash (code, then .data's initial values). */
/* The linker script's symbols (stm32f405.ld). */
extern const uint32_t _sidata; /* NOLINT(bugprone-reserved-identifier,cert-dcl37-c,cert-dcl51-cpp) */
extern const uint32_t _sdata;  /* NOLINT(bugprone-reserved-identifier,cert-dcl37-c,cert-dcl51-cpp) */
extern const uint32_t _edata;  /* NOLINT(bugprone-reserved-identifier,cert-dcl37-c,cert-dcl51-cpp) */

/* The saved parameters over the defaults in *p, *cfg; the store's table in
 * *t, or no store (NULL) if the image reaches the store's sectors. */
static const fw_flash *load_saved(fw_flash *t, sparky_params *p, fw_config *cfg, fw_store_info *info) {
  uintptr_t image_end = (uintptr_t)&_sidata + ((uintptr_t)&_edata - (uintptr_t)&_sdata);
  if (image_end > FLASH_STORE_BASE) {
    (void)fw_store_load(NULL, p, cfg, info);
    return NULL;
  }
  stm32_flash_attach(&flash);
  *t = stm32_flash_table(&flash);
  (void)fw_store_load(t, p, cfg, info);
  return t;
}

int main(void) {
  cycles_init();
  fw_config cfg = fw_config_default((uint8_t)FW_NODE_ID, (uint32_t)FW_TICK_HZ);
  sparky_params params = SPARKY_PARAMS_DEFAULT_INIT;
  fw_flash store;
  fw_store_info stored;
  const fw_flash *st = load_saved(&store, &params, &cfg, &stored);
  cfg.node_id = cfg.boot_node_id != 0u ? cfg.boot_node_id : (uint8_t)FW_NODE_ID;
  fw_hw hw;
  /* A CAN set-up failure is not fatal here on purpose: it is kept in
   * hal.can_status, bus_status() then reports bus-off and the core enters
   * FAULT with zero torque, which is what a node without a bus must do. */
  (void)stm32_hal_init(&hal, cfg.node_id, (bxcan_regs *)(uintptr_t)CAN1_BASE, &hw);
  const fw_identity ident = {(uint32_t)FW_BUILD_ID};
  if (fw_core_init(&core, &hw, &cfg, &params, &ident) != 0 || tick_start((uint32_t)FW_TICK_HZ) != TICK_OK) {
    motor_output_safe();
    port_reset();
  }
  fw_core_attach_store(&core, st, &stored);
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
