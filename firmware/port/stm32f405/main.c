/*
 * main.c - the flash image: the firmware core (firmware/core) on the
 * STM32F405.
 *
 * Reset_Handler has enabled the FPU, set up .data/.bss and the clocks
 * (port_system_init).  Here: the DWT, the saved parameters (flash sectors
 * 10 and 11, flash.h; else the compiled-in ones, data/sparky.params through
 * firmware/params), the hardware layer (CAN1 at 1 Mbit/s, at the saved
 * boot_node_id, else FW_NODE_ID), the core with the board's sensor hooks
 * (sensors.h), and the timer tick at FW_TICK_HZ.  Each tick runs in
 * thread mode: bus upkeep, fw_core_tick() (which drives the motor hook
 * exactly once), and the DWT cycle count of the whole tick.
 * A fault anywhere sets zero torque and resets the MCU; so does the
 * independent watchdog (iwdg.h), started before the first tick and refreshed
 * only when a tick completes, when the loop stalls.
 */
#include "cycles.h"
#include "flash.h"
#include "fw_core.h"
#include "hal.h"
#include "iwdg.h"
#include "motor.h"
#include "port.h"
#include "regs.h"
#include "sensors.h"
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
static stm32_flash flash;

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

/* A sector erase stalls the core for up to 2 s (flash.h), far beyond the
 * tick's watchdog timeout: for each erase and program call of a ParamSave /
 * ParamErase the watchdog is stretched to FLASH_WATCHDOG_MS at the typical
 * LSI (over 2.7 s even at the fastest), then set back to the tick's. */
#define FLASH_WATCHDOG_MS 4000u

static void watchdog_stretch(uint8_t *prescaler, uint16_t *reload) {
  *prescaler = watchdog.prescaler;
  *reload = watchdog.reload;
  uint8_t p = IWDG_PR_MAX;
  uint16_t r = IWDG_RLR_MAX;
  (void)iwdg_settings(FLASH_WATCHDOG_MS, IWDG_LSI_TYP_HZ, &p, &r);
  (void)iwdg_start(&watchdog, p, r);
}

static void watchdog_back(uint8_t prescaler, uint16_t reload) {
  (void)iwdg_start(&watchdog, prescaler, reload);
}

static int guarded_erase(void *ctx, unsigned sector) {
  uint8_t p;
  uint16_t r;
  watchdog_stretch(&p, &r);
  int rc = stm32_flash_erase((stm32_flash *)ctx, sector);
  watchdog_back(p, r);
  return rc;
}

static int guarded_program(void *ctx, unsigned sector, uint32_t offset, const uint32_t *w,
                           uint32_t n) {
  uint8_t p;
  uint16_t r;
  watchdog_stretch(&p, &r);
  int rc = stm32_flash_program((stm32_flash *)ctx, sector, offset, w, n);
  watchdog_back(p, r);
  return rc;
}

/* End of what the image occupies in flash (code, then .data's initial values):
 * the linker script's symbols (stm32f405.ld). */
extern const uint32_t
    _sidata;                  /* NOLINT(bugprone-reserved-identifier,cert-dcl37-c,cert-dcl51-cpp) */
extern const uint32_t _sdata; /* NOLINT(bugprone-reserved-identifier,cert-dcl37-c,cert-dcl51-cpp) */
extern const uint32_t _edata; /* NOLINT(bugprone-reserved-identifier,cert-dcl37-c,cert-dcl51-cpp) */

/* The saved parameters over the defaults in *p, *cfg; the store's table in
 * *t, or no store (NULL) if the image reaches the store's sectors. */
static const fw_flash *load_saved(fw_flash *t, sparky_params *p, fw_config *cfg,
                                  fw_store_info *info) {
  uintptr_t image_end = (uintptr_t)&_sidata + ((uintptr_t)&_edata - (uintptr_t)&_sdata);
  if (image_end > FLASH_STORE_BASE) {
    (void)fw_store_load(NULL, p, cfg, info);
    return NULL;
  }
  stm32_flash_attach(&flash);
  *t = stm32_flash_table(&flash);
  t->erase = guarded_erase;
  t->program = guarded_program;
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
  if (fw_core_init(&core, &hw, &cfg, &params, &ident) != 0 ||
      tick_start((uint32_t)FW_TICK_HZ) != TICK_OK) {
    motor_output_safe();
    port_reset();
  }
  fw_core_attach_store(&core, st, &stored);
  const fw_sensor_hw sensors = stm32_sensors_table(&hal);
  fw_core_attach_sensors(&core, &sensors);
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
