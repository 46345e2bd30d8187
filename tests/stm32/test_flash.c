/*
 * test_flash.c - the STM32F405 flash driver (firmware/port/stm32f405/flash.c)
 * against the register model (flash_model.c), and the parameter store
 * (firmware/core/fw_store.c) over the driver.
 */
#include <check.h>
#include <stdlib.h>
#include <string.h>

#include "flash.h"
#include "flash_model.h"
#include "fw_core.h"
#include "fw_store.h"
#include "sparky_params_default.h"

static flash_model m;
static stm32_flash f;

static void setup(void) {
  flash_model_init(&m);
  flash_model_driver(&m, &f);
}

START_TEST(erase_program_read_follow_the_sequence) {
  setup();
  m.regs.ACR = FLASH_ACR_DCEN | FLASH_ACR_ICEN | 5u;
  m.cell[1][3] = 0x12345678u;
  memcpy(m.bus, m.cell, sizeof m.bus);
  ck_assert_int_eq(stm32_flash_erase(&f, 1), 0);
  ck_assert_uint_eq(m.erases, 1);
  ck_assert_uint_eq(m.snb_erased[FLASH_STORE_SECTOR1], 1);
  ck_assert_uint_eq(m.cell[1][3], 0xFFFFFFFFu);
  ck_assert_uint_eq(m.cache_resets, 1);
  ck_assert_uint_eq(m.regs.ACR, FLASH_ACR_DCEN | FLASH_ACR_ICEN | 5u); /* caches back on */
  ck_assert(m.hw_cr & FLASH_CR_LOCK);                                  /* locked again */
  const uint32_t w[3] = {0xDEADBEEFu, 0u, 0xA5A5A5A5u};
  ck_assert_int_eq(stm32_flash_program(&f, 1, 8, w, 3), 0);
  ck_assert_uint_eq(m.programs, 3);
  ck_assert_uint_eq(m.cell[1][2], 0xDEADBEEFu);
  ck_assert_uint_eq(m.cell[1][4], 0xA5A5A5A5u);
  ck_assert(m.hw_cr & FLASH_CR_LOCK);
  uint32_t back[3];
  ck_assert_int_eq(stm32_flash_read(&f, 1, 8, back, sizeof back), 0);
  ck_assert_mem_eq(back, w, sizeof w);
  ck_assert_uint_eq(m.violations, 0);
  ck_assert_int_eq(m.locked_hard, 0);
  ck_assert_uint_eq(f.last_error, 0);
}
END_TEST

START_TEST(errors_fail_and_leave_it_locked) {
  setup();
  m.inject_error = FLASH_SR_WRPERR;
  ck_assert_int_eq(stm32_flash_erase(&f, 0), -1);
  ck_assert_uint_eq(f.last_error, FLASH_SR_WRPERR);
  ck_assert_uint_eq(m.hw_sr & FLASH_SR_ERRORS, 0); /* cleared */
  ck_assert(m.hw_cr & FLASH_CR_LOCK);
  ck_assert_int_eq(stm32_flash_erase(&f, 0), 0); /* the next one works */
  const uint32_t w = 1u;
  m.inject_error = FLASH_SR_PGAERR;
  ck_assert_int_eq(stm32_flash_program(&f, 0, 0, &w, 1), -1);
  ck_assert_uint_eq(f.last_error, FLASH_SR_PGAERR);
  ck_assert(m.hw_cr & FLASH_CR_LOCK);
  /* a word not erased reads back the AND: refused */
  m.cell[0][5] = 0x0000FFFFu;
  memcpy(m.bus, m.cell, sizeof m.bus);
  const uint32_t x = 0xFFFF0001u;
  ck_assert_int_eq(stm32_flash_program(&f, 0, 20, &x, 1), -1);
  ck_assert_uint_eq(f.last_error, FLASH_SR_PGSERR);
  ck_assert_uint_eq(m.violations, 0);
}
END_TEST

START_TEST(a_controller_that_stays_busy_times_out) {
  setup();
  m.busy_polls = 5000u; /* longer than wait_limit */
  ck_assert_int_eq(stm32_flash_erase(&f, 0), -1);
  ck_assert_uint_eq(f.last_error, FLASH_SR_BSY);
  m.busy_left = 0u;
  m.hw_sr &= ~FLASH_SR_BSY;
  m.busy_polls = 2u;
  ck_assert_int_eq(stm32_flash_erase(&f, 0), 0);
}
END_TEST

START_TEST(bad_arguments_touch_nothing) {
  setup();
  const uint32_t w[2] = {0, 0};
  uint32_t b[2];
  ck_assert_int_eq(stm32_flash_erase(&f, 2), -1);
  ck_assert_int_eq(stm32_flash_program(&f, 2, 0, w, 1), -1);
  ck_assert_int_eq(stm32_flash_program(&f, 0, 2, w, 1), -1);
  ck_assert_int_eq(stm32_flash_program(&f, 0, MODEL_SECTOR_BYTES - 4u, w, 2), -1);
  ck_assert_int_eq(stm32_flash_program(&f, 0, 0, NULL, 1), -1);
  ck_assert_int_eq(stm32_flash_read(&f, 0, MODEL_SECTOR_BYTES - 4u, b, 8), -1);
  ck_assert_int_eq(stm32_flash_read(&f, 3, 0, b, 4), -1);
  ck_assert_uint_eq(m.erases + m.programs, 0);
  ck_assert(m.hw_cr & FLASH_CR_LOCK); /* never unlocked */
}
END_TEST

/* The parameter store over the driver over the model: save twice, load the
 * newest, erase. */
START_TEST(store_over_the_driver) {
  setup();
  fw_flash t = stm32_flash_table(&f);
  sparky_params p = SPARKY_PARAMS_DEFAULT_INIT;
  fw_config cfg = fw_config_default(1, 1000);
  fw_store_info info;
  ck_assert_int_eq(fw_store_load(&t, &p, &cfg, &info), FW_STORE_DEFAULTS);
  p.T_max_Nm = 12;
  ck_assert_int_eq(fw_store_save(&t, &p, &cfg, &info), FW_STORE_OK);
  p.T_max_Nm = 14;
  cfg.boot_node_id = 7;
  ck_assert_int_eq(fw_store_save(&t, &p, &cfg, &info), FW_STORE_OK);
  sparky_params q = SPARKY_PARAMS_DEFAULT_INIT;
  fw_config qc = fw_config_default(1, 1000);
  ck_assert_int_eq(fw_store_load(&t, &q, &qc, &info), FW_STORE_OK);
  ck_assert(q.T_max_Nm == (sparky_real)14);
  ck_assert_uint_eq(qc.boot_node_id, 7);
  ck_assert_uint_eq(info.seq, 2);
  ck_assert_uint_eq(info.valid_copies, 2);
  ck_assert_int_eq(fw_store_erase(&t, &info), FW_STORE_OK);
  ck_assert_int_eq(fw_store_load(&t, &q, &qc, &info), FW_STORE_DEFAULTS);
  ck_assert_uint_eq(m.violations, 0);
  ck_assert_uint_eq(m.erases, 4);
}
END_TEST

int main(void) {
  Suite *s = suite_create("stm32-flash");
  TCase *tc = tcase_create("flash");
  tcase_add_test(tc, erase_program_read_follow_the_sequence);
  tcase_add_test(tc, errors_fail_and_leave_it_locked);
  tcase_add_test(tc, a_controller_that_stays_busy_times_out);
  tcase_add_test(tc, bad_arguments_touch_nothing);
  tcase_add_test(tc, store_over_the_driver);
  suite_add_tcase(s, tc);
  SRunner *sr = srunner_create(s);
  srunner_run_all(sr, CK_NORMAL);
  int failed = srunner_ntests_failed(sr);
  srunner_free(sr);
  return failed == 0 ? EXIT_SUCCESS : EXIT_FAILURE;
}
