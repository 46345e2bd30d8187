/*
 * test_bxcan.c - Check tests of the bxCAN driver (firmware/port/stm32f405/
 * bxcan.c) against the register model (bxcan_model.c): bit timing, init,
 * filters, transmit mailbox selection, FIFO0 reception and release, error
 * counters, bus-off recovery (hardware and software), bounded waits.
 */
#include <check.h>
#include <stdlib.h>
#include <string.h>

#include "bxcan.h"
#include "bxcan_model.h"

static bxcan_model model;
static bxcan dev;

static bxcan_config cfg_default(void) {
  bxcan_config c = {42000000u, 1000000u, BXCAN_RECOVERY_AUTO, 0u, 0u, 0u};
  return c;
}

static void setup(void) {
  bxcan_model_init(&model);
  bxcan_attach(&dev, &model.regs);
  dev.sync = bxcan_model_sync;
  dev.sync_ctx = &model;
  dev.wait_limit = 50u;
}

/* Init, a filter accepting every standard id, start. */
static void bring_up(bxcan_recovery rec, uint32_t holdoff) {
  bxcan_config c = cfg_default();
  c.recovery = rec;
  c.recovery_holdoff = holdoff;
  ck_assert_int_eq(bxcan_init(&dev, &c), BXCAN_OK);
  ck_assert_int_eq(bxcan_filter(&dev, 0u, 0u, 0u, 0u), BXCAN_OK);
  ck_assert_int_eq(bxcan_start(&dev), BXCAN_OK);
}

static bxcan_frame frame(uint32_t id, uint8_t dlc, uint8_t first) {
  bxcan_frame f;
  memset(&f, 0, sizeof f);
  f.id = id;
  f.dlc = dlc;
  for (unsigned i = 0; i < 8u; ++i) {
    f.data[i] = (uint8_t)(first + i);
  }
  return f;
}

/* ---- bit timing -------------------------------------------------------- */
START_TEST(timing_42mhz_1mbit) {
  bxcan_timing t;
  ck_assert_int_eq(bxcan_compute_timing(42000000u, 1000000u, &t), BXCAN_OK);
  /* 42 MHz / 3 = 14 tq per bit: 1 + 11 + 2, sample point 85.7 % */
  ck_assert_uint_eq(t.prescaler, 3u);
  ck_assert_uint_eq(t.ts1, 11u);
  ck_assert_uint_eq(t.ts2, 2u);
  ck_assert_uint_eq(t.sjw, 2u);
  ck_assert_uint_eq(42000000u / (t.prescaler * (1u + t.ts1 + t.ts2)), 1000000u);
  ck_assert_uint_eq(bxcan_btr(&t), (1u << 24) | (1u << 20) | (10u << 16) | 2u);
}
END_TEST

START_TEST(timing_hsi_and_other_rates) {
  bxcan_timing t;
  ck_assert_int_eq(bxcan_compute_timing(16000000u, 1000000u, &t), BXCAN_OK);
  ck_assert_uint_eq(t.prescaler, 1u);
  ck_assert_uint_eq(1u + t.ts1 + t.ts2, 16u);
  ck_assert_uint_eq(1u + t.ts1, 14u); /* 87.5 % exactly */
  const uint32_t rates[] = {500000u, 250000u, 125000u};
  for (unsigned i = 0; i < 3u; ++i) {
    ck_assert_int_eq(bxcan_compute_timing(42000000u, rates[i], &t), BXCAN_OK);
    ck_assert_uint_eq(42000000u % (t.prescaler * (1u + t.ts1 + t.ts2)), 0u);
    ck_assert_uint_eq(42000000u / (t.prescaler * (1u + t.ts1 + t.ts2)), rates[i]);
    ck_assert(t.ts1 >= 1u && t.ts1 <= 16u && t.ts2 >= 1u && t.ts2 <= 8u);
    ck_assert(t.sjw >= 1u && t.sjw <= 4u && t.sjw <= t.ts2);
  }
}
END_TEST

START_TEST(timing_impossible) {
  bxcan_timing t;
  ck_assert_int_eq(bxcan_compute_timing(7000000u, 1000000u, &t), BXCAN_ERR_TIMING); /* < 8 tq */
  ck_assert_int_eq(bxcan_compute_timing(42000000u, 999999u, &t), BXCAN_ERR_TIMING);
  ck_assert_int_eq(bxcan_compute_timing(42000000u, 0u, &t), BXCAN_ERR_ARG);
  ck_assert_int_eq(bxcan_compute_timing(0u, 1000000u, &t), BXCAN_ERR_ARG);
  ck_assert_int_eq(bxcan_compute_timing(42000000u, 1000000u, NULL), BXCAN_ERR_ARG);
}
END_TEST

/* ---- init ---------------------------------------------------------------- */
START_TEST(init_programs_controller) {
  bxcan_config c = cfg_default();
  c.loopback = 1u;
  ck_assert_int_eq(bxcan_init(&dev, &c), BXCAN_OK);
  ck_assert_uint_eq(model.resets, 1u);
  uint32_t mcr = model.regs.MCR;
  ck_assert(mcr & BXCAN_MCR_INRQ);
  ck_assert(mcr & BXCAN_MCR_TXFP);
  ck_assert(mcr & BXCAN_MCR_ABOM);
  ck_assert(!(
      mcr & (BXCAN_MCR_SLEEP | BXCAN_MCR_NART | BXCAN_MCR_TTCM | BXCAN_MCR_AWUM | BXCAN_MCR_RFLM)));
  ck_assert(model.regs.MSR & BXCAN_MSR_INAK);
  bxcan_timing t;
  ck_assert_int_eq(bxcan_compute_timing(42000000u, 1000000u, &t), BXCAN_OK);
  ck_assert_uint_eq(model.regs.BTR, bxcan_btr(&t) | BXCAN_BTR_LBKM);
  ck_assert_uint_eq(model.regs.IER, 0u);
  ck_assert_uint_eq(model.regs.FA1R & 0x3FFFu, 0u); /* nothing accepted yet */
  ck_assert(!(model.regs.FMR & BXCAN_FMR_FINIT));
  ck_assert_uint_eq(model.violations, 0u);
  ck_assert_uint_eq(dev.running, 0u);
  /* Nothing is received before a filter exists. */
  uint8_t d[8] = {0};
  ck_assert_int_eq(bxcan_model_deliver(&model, 0x123u, 0, 0, 8u, d), 0);
  ck_assert_int_eq(bxcan_start(&dev), BXCAN_OK);
  ck_assert(!(model.regs.MSR & BXCAN_MSR_INAK));
  ck_assert_uint_eq(model.init_exits, 1u);
  ck_assert_uint_eq(dev.running, 1u);
}
END_TEST

START_TEST(init_software_recovery_clears_abom) {
  bxcan_config c = cfg_default();
  c.recovery = BXCAN_RECOVERY_SOFTWARE;
  c.recovery_holdoff = 2u;
  ck_assert_int_eq(bxcan_init(&dev, &c), BXCAN_OK);
  ck_assert(!(model.regs.MCR & BXCAN_MCR_ABOM));
}
END_TEST

START_TEST(init_timeout_is_bounded) {
  model.dead = 1;
  bxcan_config c = cfg_default();
  ck_assert_int_eq(bxcan_init(&dev, &c), BXCAN_ERR_TIMEOUT);
  ck_assert_uint_eq(dev.stats.timeouts, 1u);
  /* wait_limit polls (each with a sync) plus the reset and INRQ writes. */
  ck_assert_uint_le(model.syncs, dev.wait_limit + 2u);
  ck_assert_uint_eq(dev.running, 0u);
}
END_TEST

START_TEST(start_timeout_is_bounded) {
  bxcan_config c = cfg_default();
  ck_assert_int_eq(bxcan_init(&dev, &c), BXCAN_OK);
  model.dead = 1; /* stays in init mode */
  ck_assert_int_eq(bxcan_start(&dev), BXCAN_ERR_TIMEOUT);
  ck_assert_uint_eq(dev.running, 0u);
}
END_TEST

START_TEST(init_rejects_bad_arguments) {
  bxcan_config c = cfg_default();
  ck_assert_int_eq(bxcan_init(NULL, &c), BXCAN_ERR_ARG);
  ck_assert_int_eq(bxcan_init(&dev, NULL), BXCAN_ERR_ARG);
  c.recovery = BXCAN_RECOVERY_SOFTWARE;
  c.recovery_holdoff = 0u;
  ck_assert_int_eq(bxcan_init(&dev, &c), BXCAN_ERR_ARG);
  c = cfg_default();
  c.recovery = (bxcan_recovery)7;
  ck_assert_int_eq(bxcan_init(&dev, &c), BXCAN_ERR_ARG);
  c = cfg_default();
  c.pclk_hz = 7000000u;
  ck_assert_int_eq(bxcan_init(&dev, &c), BXCAN_ERR_TIMING);
  c = cfg_default();
  dev.wait_limit = 0u;
  ck_assert_int_eq(bxcan_init(&dev, &c), BXCAN_ERR_ARG);
  ck_assert_uint_eq(model.resets, 0u); /* no argument error touched the hardware */
}
END_TEST

/* ---- filters -------------------------------------------------------------- */
START_TEST(filter_node_mask) {
  bxcan_config c = cfg_default();
  ck_assert_int_eq(bxcan_init(&dev, &c), BXCAN_OK);
  /* node 3: ids 0x60..0x7F; and the broadcast id 0 */
  ck_assert_int_eq(bxcan_filter(&dev, 0u, 3u << 5, 0x7E0u, 0u), BXCAN_OK);
  ck_assert_int_eq(bxcan_filter(&dev, 1u, 0u, 0x7FFu, 0u), BXCAN_OK);
  ck_assert_int_eq(bxcan_start(&dev), BXCAN_OK);
  ck_assert_uint_eq(model.violations, 0u);
  ck_assert_uint_eq(model.regs.FA1R & 3u, 3u);
  ck_assert_uint_eq(model.regs.FS1R & 3u, 3u);  /* 32-bit */
  ck_assert_uint_eq(model.regs.FM1R & 3u, 0u);  /* mask mode */
  ck_assert_uint_eq(model.regs.FFA1R & 3u, 0u); /* FIFO0 */
  uint8_t d[8] = {0};
  ck_assert_int_eq(bxcan_model_deliver(&model, 0x63u, 0, 0, 8u, d), 1);
  ck_assert_int_eq(bxcan_model_deliver(&model, 0x7Fu, 0, 0, 8u, d), 1);
  ck_assert_int_eq(bxcan_model_deliver(&model, 0x00u, 0, 0, 8u, d), 1);
  bxcan_frame f;
  for (int i = 0; i < 3; ++i) {
    ck_assert_int_eq(bxcan_receive(&dev, &f), BXCAN_OK);
  }
  ck_assert_int_eq(bxcan_model_deliver(&model, 0x43u, 0, 0, 8u, d), 0); /* node 2 */
  ck_assert_int_eq(bxcan_model_deliver(&model, 0x01u, 0, 0, 8u, d), 0); /* not the broadcast */
  ck_assert_int_eq(bxcan_model_deliver(&model, 0x63u, 1, 0, 8u, d), 0); /* extended */
  ck_assert_int_eq(bxcan_model_deliver(&model, 0x63u, 0, 1, 0u, d), 0); /* remote */
  ck_assert_int_eq(bxcan_receive(&dev, &f), BXCAN_ERR_EMPTY);
}
END_TEST

START_TEST(filter_extended_and_off) {
  bring_up(BXCAN_RECOVERY_AUTO, 0u);
  ck_assert_int_eq(bxcan_filter(&dev, 2u, 0x18DAF100u, 0x1FFFFF00u, 1u), BXCAN_OK);
  uint8_t d[8] = {0};
  ck_assert_int_eq(bxcan_model_deliver(&model, 0x18DAF1AAu, 1, 0, 8u, d), 1);
  ck_assert_int_eq(bxcan_model_deliver(&model, 0x18DAF2AAu, 1, 0, 8u, d), 0);
  bxcan_frame f;
  ck_assert_int_eq(bxcan_receive(&dev, &f), BXCAN_OK);
  ck_assert_uint_eq(f.id, 0x18DAF1AAu);
  ck_assert_uint_eq(f.extended, 1u);
  ck_assert_int_eq(bxcan_filter_off(&dev, 0u), BXCAN_OK);
  ck_assert_int_eq(bxcan_model_deliver(&model, 0x123u, 0, 0, 8u, d), 0);
  ck_assert_uint_eq(model.violations, 0u);
}
END_TEST

START_TEST(filter_rejects_bad_arguments) {
  bring_up(BXCAN_RECOVERY_AUTO, 0u);
  uint32_t fa = model.regs.FA1R;
  ck_assert_int_eq(bxcan_filter(&dev, BXCAN_FILTER_BANKS, 0u, 0u, 0u), BXCAN_ERR_ARG); /* CAN2's */
  ck_assert_int_eq(bxcan_filter(&dev, 0u, 0x800u, 0x7FFu, 0u), BXCAN_ERR_ARG);
  ck_assert_int_eq(bxcan_filter(&dev, 0u, 0x7FFu, 0x800u, 0u), BXCAN_ERR_ARG);
  ck_assert_int_eq(bxcan_filter(&dev, 0u, 0x20000000u, 0u, 1u), BXCAN_ERR_ARG);
  ck_assert_int_eq(bxcan_filter(&dev, 0u, 0u, 0u, 2u), BXCAN_ERR_ARG);
  ck_assert_int_eq(bxcan_filter_off(&dev, 14u), BXCAN_ERR_ARG);
  ck_assert_uint_eq(model.regs.FA1R, fa);
}
END_TEST

/* ---- transmission ---------------------------------------------------------- */
START_TEST(tx_fills_mailbox_registers) {
  bring_up(BXCAN_RECOVERY_AUTO, 0u);
  bxcan_frame f = frame(0x123u, 6u, 0x10u);
  uint32_t mb = 9u;
  ck_assert_int_eq(bxcan_send(&dev, &f, &mb), BXCAN_OK);
  ck_assert_uint_eq(mb, 0u);
  ck_assert_uint_eq(model.tx_n, 1u);
  ck_assert_uint_eq(model.tx_log[0][0], (0x123u << 21) | BXCAN_IR_TXRQ);
  ck_assert_uint_eq(model.tx_log[0][1] & 0xFu, 6u);
  ck_assert_uint_eq(model.tx_log[0][2], 0x13121110u); /* byte 0 in bits 7:0 */
  ck_assert_uint_eq(model.tx_log[0][3], 0x17161514u);
  bxcan_frame e = frame(0x1ABCDEF0u, 8u, 0u);
  e.extended = 1u;
  ck_assert_int_eq(bxcan_send(&dev, &e, &mb), BXCAN_OK);
  ck_assert_uint_eq(mb, 1u);
  ck_assert_uint_eq(model.tx_log[1][0], (0x1ABCDEF0u << 3) | BXCAN_IR_IDE | BXCAN_IR_TXRQ);
  bxcan_frame r = frame(0x7FFu, 0u, 0u);
  r.rtr = 1u;
  ck_assert_int_eq(bxcan_send(&dev, &r, &mb), BXCAN_OK);
  ck_assert_uint_eq(model.tx_log[2][0], (0x7FFu << 21) | BXCAN_IR_RTR | BXCAN_IR_TXRQ);
  ck_assert_uint_eq(dev.stats.tx_queued, 3u);
  ck_assert_uint_eq(model.violations, 0u);
}
END_TEST

START_TEST(tx_mailbox_selection_and_busy) {
  bring_up(BXCAN_RECOVERY_AUTO, 0u);
  uint32_t mb;
  bxcan_frame f = frame(0x100u, 8u, 0u);
  ck_assert_uint_eq(bxcan_tx_free(&dev), 3u);
  for (uint32_t i = 0; i < 3u; ++i) {
    ck_assert_int_eq(bxcan_send(&dev, &f, &mb), BXCAN_OK);
    ck_assert_uint_eq(mb, i);
  }
  ck_assert_uint_eq(bxcan_tx_free(&dev), 0u);
  ck_assert_int_eq(bxcan_send(&dev, &f, &mb), BXCAN_ERR_BUSY);
  ck_assert_uint_eq(dev.stats.tx_busy, 1u);
  ck_assert_uint_eq(model.tx_n, 3u);
  bxcan_model_complete(&model, 1u, 1);
  ck_assert_uint_eq(bxcan_tx_free(&dev), 1u);
  ck_assert_int_eq(bxcan_send(&dev, &f, &mb), BXCAN_OK);
  ck_assert_uint_eq(mb, 1u); /* the one that became empty */
  ck_assert_uint_eq(model.violations, 0u);
}
END_TEST

START_TEST(tx_follows_tsr_code) {
  bring_up(BXCAN_RECOVERY_AUTO, 0u);
  model.prefer_highest = 1;
  bxcan_model_sync(&model);
  ck_assert_uint_eq((model.regs.TSR >> BXCAN_TSR_CODE_SHIFT) & 3u, 2u);
  uint32_t mb;
  bxcan_frame f = frame(0x100u, 8u, 0u);
  ck_assert_int_eq(bxcan_send(&dev, &f, &mb), BXCAN_OK);
  ck_assert_uint_eq(mb, 2u);
  ck_assert_int_eq(bxcan_send(&dev, &f, &mb), BXCAN_OK);
  ck_assert_uint_eq(mb, 1u);
  ck_assert_uint_eq(model.tx_log_mailbox[0], 2u);
  ck_assert_uint_eq(model.tx_log_mailbox[1], 1u);
}
END_TEST

START_TEST(tx_rejects_bad_frames) {
  bring_up(BXCAN_RECOVERY_AUTO, 0u);
  bxcan_frame f = frame(0x800u, 8u, 0u);
  ck_assert_int_eq(bxcan_send(&dev, &f, NULL), BXCAN_ERR_ARG);
  f = frame(0x100u, 9u, 0u);
  ck_assert_int_eq(bxcan_send(&dev, &f, NULL), BXCAN_ERR_ARG);
  f = frame(0x20000000u, 8u, 0u);
  f.extended = 1u;
  ck_assert_int_eq(bxcan_send(&dev, &f, NULL), BXCAN_ERR_ARG);
  ck_assert_int_eq(bxcan_send(&dev, NULL, NULL), BXCAN_ERR_ARG);
  ck_assert_uint_eq(model.tx_n, 0u);
  ck_assert_uint_eq(dev.stats.tx_queued, 0u);
}
END_TEST

START_TEST(tx_completion_accounting) {
  bring_up(BXCAN_RECOVERY_AUTO, 0u);
  bxcan_frame f = frame(0x100u, 8u, 0u);
  for (int i = 0; i < 3; ++i) {
    ck_assert_int_eq(bxcan_send(&dev, &f, NULL), BXCAN_OK);
  }
  bxcan_model_complete(&model, 0u, 1);
  bxcan_model_complete(&model, 2u, 0);
  ck_assert_int_eq(bxcan_poll(&dev), BXCAN_OK);
  ck_assert_uint_eq(dev.stats.tx_ok, 1u);
  ck_assert_uint_eq(dev.stats.tx_failed, 1u);
  /* RQCP acknowledged: a second poll counts nothing new. */
  ck_assert_uint_eq(model.regs.TSR & (BXCAN_TSR_RQCP(0) | BXCAN_TSR_RQCP(2)), 0u);
  ck_assert_int_eq(bxcan_poll(&dev), BXCAN_OK);
  ck_assert_uint_eq(dev.stats.tx_ok, 1u);
  ck_assert_uint_eq(dev.stats.tx_failed, 1u);
}
END_TEST

/* ---- reception ---------------------------------------------------------------- */
START_TEST(rx_fifo_order_and_release) {
  bring_up(BXCAN_RECOVERY_AUTO, 0u);
  uint8_t a[8] = {1, 2, 3, 4, 5, 6, 7, 8};
  uint8_t b[8] = {9, 10, 11, 12, 0, 0, 0, 0};
  ck_assert_int_eq(bxcan_model_deliver(&model, 0x101u, 0, 0, 8u, a), 1);
  ck_assert_int_eq(bxcan_model_deliver(&model, 0x102u, 0, 0, 4u, b), 1);
  ck_assert_uint_eq(model.regs.RF0R & BXCAN_RFR_FMP_MASK, 2u);
  bxcan_frame f;
  ck_assert_int_eq(bxcan_receive(&dev, &f), BXCAN_OK);
  ck_assert_uint_eq(f.id, 0x101u);
  ck_assert_uint_eq(f.dlc, 8u);
  ck_assert_uint_eq(f.extended, 0u);
  ck_assert_uint_eq(f.rtr, 0u);
  ck_assert_mem_eq(f.data, a, 8u);
  ck_assert_uint_eq(model.regs.RF0R & BXCAN_RFR_FMP_MASK, 1u); /* released */
  ck_assert_int_eq(bxcan_receive(&dev, &f), BXCAN_OK);
  ck_assert_uint_eq(f.id, 0x102u);
  ck_assert_uint_eq(f.dlc, 4u);
  ck_assert_mem_eq(f.data, b, 4u);
  ck_assert_int_eq(bxcan_receive(&dev, &f), BXCAN_ERR_EMPTY);
  ck_assert_uint_eq(dev.stats.rx_frames, 2u);
  ck_assert_int_eq(bxcan_receive(&dev, NULL), BXCAN_ERR_ARG);
}
END_TEST

START_TEST(rx_dlc_codes_above_8_read_as_8) {
  bring_up(BXCAN_RECOVERY_AUTO, 0u);
  uint8_t a[8] = {0};
  ck_assert_int_eq(bxcan_model_deliver(&model, 0x55u, 0, 0, 15u, a), 1);
  bxcan_frame f;
  ck_assert_int_eq(bxcan_receive(&dev, &f), BXCAN_OK);
  ck_assert_uint_eq(f.dlc, 8u);
}
END_TEST

START_TEST(rx_overrun_counted_and_cleared) {
  bring_up(BXCAN_RECOVERY_AUTO, 0u);
  uint8_t a[8] = {0};
  for (uint32_t i = 0; i < 4u; ++i) {
    a[0] = (uint8_t)i;
    (void)bxcan_model_deliver(&model, 0x200u + i, 0, 0, 8u, a);
  }
  ck_assert(model.regs.RF0R & BXCAN_RFR_FULL);
  ck_assert(model.regs.RF0R & BXCAN_RFR_FOVR);
  bxcan_frame f;
  ck_assert_int_eq(bxcan_receive(&dev, &f), BXCAN_OK);
  ck_assert_uint_eq(dev.stats.rx_overrun, 1u);
  ck_assert(!(model.regs.RF0R & BXCAN_RFR_FOVR));
  ck_assert_uint_eq(f.id, 0x200u);
  ck_assert_int_eq(bxcan_receive(&dev, &f), BXCAN_OK);
  ck_assert_int_eq(bxcan_receive(&dev, &f), BXCAN_OK);
  ck_assert_uint_eq(f.id, 0x203u); /* FIFO not locked: the newest replaced the last */
  ck_assert_int_eq(bxcan_receive(&dev, &f), BXCAN_ERR_EMPTY);
  ck_assert_uint_eq(dev.stats.rx_overrun, 1u);
  ck_assert_uint_eq(dev.stats.rx_frames, 3u);
  ck_assert_uint_eq(bxcan_rx_lost(&dev), 1u);
}
END_TEST

/* Overruns at the top of the counter: it stays there, as does the total of
 * lost frames, so the core's RxOverrun never goes down. */
START_TEST(rx_loss_counters_saturate) {
  bring_up(BXCAN_RECOVERY_AUTO, 0u);
  dev.stats.rx_overrun = 0xFFFFFFFEu;
  uint8_t a[8] = {0};
  bxcan_frame f;
  for (uint32_t round = 0; round < 2u; ++round) {
    for (uint32_t i = 0; i < 4u; ++i) {
      (void)bxcan_model_deliver(&model, 0x200u + i, 0, 0, 8u, a);
    }
    while (bxcan_receive(&dev, &f) == BXCAN_OK) {
    }
  }
  ck_assert_uint_eq(dev.stats.rx_overrun, 0xFFFFFFFFu);
  ck_assert_uint_eq(bxcan_rx_lost(&dev), 0xFFFFFFFFu);
  /* the sum saturates where each term alone would not */
  dev.stats.rx_overrun = 0x80000000u;
  dev.stats.rx_dropped = 0x80000000u;
  ck_assert_uint_eq(bxcan_rx_lost(&dev), 0xFFFFFFFFu);
  dev.stats.rx_dropped = 0x7FFFFFFEu;
  ck_assert_uint_eq(bxcan_rx_lost(&dev), 0xFFFFFFFEu);
  ck_assert_uint_eq(bxcan_rx_lost(NULL), 0u);
}
END_TEST

/* ---- errors and bus-off ---------------------------------------------------------- */
START_TEST(error_counters_and_lec) {
  bring_up(BXCAN_RECOVERY_AUTO, 0u);
  bxcan_model_set_errors(&model, 100u, 5u, 3u); /* ack error */
  ck_assert_int_eq(bxcan_poll(&dev), BXCAN_OK);
  ck_assert_uint_eq(dev.err.tec, 100u);
  ck_assert_uint_eq(dev.err.rec, 5u);
  ck_assert_uint_eq(dev.err.lec, 3u);
  ck_assert_uint_eq(dev.err.warning, 1u);
  ck_assert_uint_eq(dev.err.passive, 0u);
  ck_assert_uint_eq(dev.err.bus_off, 0u);
  ck_assert_uint_eq(dev.stats.bus_errors, 1u);
  /* LEC set to 7 ("no error since") by the driver. */
  ck_assert_uint_eq((model.regs.ESR & BXCAN_ESR_LEC_MASK) >> BXCAN_ESR_LEC_SHIFT, 7u);
  ck_assert_int_eq(bxcan_poll(&dev), BXCAN_OK);
  ck_assert_uint_eq(dev.stats.bus_errors, 1u);
  bxcan_model_set_errors(&model, 130u, 0u, 5u);
  ck_assert_int_eq(bxcan_poll(&dev), BXCAN_OK);
  ck_assert_uint_eq(dev.err.passive, 1u);
  ck_assert_uint_eq(dev.stats.bus_errors, 2u);
}
END_TEST

START_TEST(bus_off_auto_recovery) {
  bring_up(BXCAN_RECOVERY_AUTO, 0u);
  bxcan_model_bus_off(&model);
  ck_assert_int_eq(bxcan_poll(&dev), BXCAN_ERR_BUS_OFF);
  ck_assert_uint_eq(dev.stats.bus_off, 1u);
  ck_assert_uint_eq(dev.err.bus_off, 1u);
  ck_assert_uint_eq(dev.err.tec, 255u);
  bxcan_frame f = frame(0x100u, 8u, 0u);
  ck_assert_int_eq(bxcan_send(&dev, &f, NULL), BXCAN_ERR_BUS_OFF);
  ck_assert_int_eq(bxcan_poll(&dev), BXCAN_ERR_BUS_OFF);
  ck_assert_uint_eq(dev.stats.bus_off, 1u); /* one entry, counted once */
  ck_assert_uint_eq(dev.stats.recoveries, 0u);
  unsigned entries = model.init_entries;
  bxcan_model_bus_idle(&model); /* ABOM: the hardware recovers itself */
  ck_assert_int_eq(bxcan_poll(&dev), BXCAN_OK);
  ck_assert_uint_eq(dev.err.bus_off, 0u);
  ck_assert_uint_eq(model.init_entries, entries); /* no software restart */
  ck_assert_int_eq(bxcan_send(&dev, &f, NULL), BXCAN_OK);
  bxcan_model_bus_off(&model);
  ck_assert_int_eq(bxcan_poll(&dev), BXCAN_ERR_BUS_OFF);
  ck_assert_uint_eq(dev.stats.bus_off, 2u);
}
END_TEST

START_TEST(bus_off_software_recovery) {
  bring_up(BXCAN_RECOVERY_SOFTWARE, 3u);
  bxcan_model_bus_off(&model);
  bxcan_model_bus_idle(&model); /* without ABOM and without a restart: stays off */
  ck_assert_int_eq(bxcan_poll(&dev), BXCAN_ERR_BUS_OFF);
  ck_assert_int_eq(bxcan_poll(&dev), BXCAN_ERR_BUS_OFF);
  ck_assert_uint_eq(dev.stats.recoveries, 0u); /* hold-off: 3 polls */
  bxcan_model_bus_idle(&model);
  ck_assert(model.regs.ESR & BXCAN_ESR_BOFF);
  unsigned entries = model.init_entries, exits = model.init_exits;
  ck_assert_int_eq(bxcan_poll(&dev), BXCAN_ERR_BUS_OFF);
  ck_assert_uint_eq(dev.stats.recoveries, 1u);
  ck_assert_uint_eq(model.init_entries, entries + 1u);
  ck_assert_uint_eq(model.init_exits, exits + 1u);
  ck_assert_uint_eq(dev.running, 1u);
  bxcan_model_bus_idle(&model); /* 128 x 11 recessive bits */
  ck_assert_int_eq(bxcan_poll(&dev), BXCAN_OK);
  ck_assert_uint_eq(dev.err.bus_off, 0u);
  ck_assert_uint_eq(dev.stats.bus_off, 1u);
  bxcan_frame f = frame(0x100u, 8u, 0u);
  ck_assert_int_eq(bxcan_send(&dev, &f, NULL), BXCAN_OK);
  ck_assert_uint_eq(model.violations, 0u);
}
END_TEST

START_TEST(bus_off_software_recovery_timeout) {
  bring_up(BXCAN_RECOVERY_SOFTWARE, 1u);
  bxcan_model_bus_off(&model);
  model.dead = 1;
  ck_assert_int_eq(bxcan_poll(&dev), BXCAN_ERR_BUS_OFF);
  ck_assert_uint_eq(dev.stats.recoveries, 1u);
  ck_assert_uint_eq(dev.stats.timeouts, 1u);
  ck_assert_uint_eq(dev.running, 0u);
}
END_TEST

START_TEST(status_names) {
  for (int s = 0; s <= (int)BXCAN_ERR_EMPTY; ++s) {
    ck_assert_ptr_nonnull(bxcan_status_name((bxcan_status)s));
    ck_assert_str_ne(bxcan_status_name((bxcan_status)s), "unknown status");
  }
  ck_assert_str_eq(bxcan_status_name((bxcan_status)99), "unknown status");
  ck_assert_int_eq(bxcan_poll(NULL), BXCAN_ERR_ARG);
  ck_assert_int_eq(bxcan_start(NULL), BXCAN_ERR_ARG);
}
END_TEST

/* ---- interrupt-driven rings ------------------------------------------------------ */
static void bring_up_irq(void) {
  bring_up(BXCAN_RECOVERY_AUTO, 0u);
  bxcan_irq_enable(&dev);
  ck_assert_uint_eq(model.regs.IER, BXCAN_IER_TMEIE | BXCAN_IER_FMPIE0);
  ck_assert_uint_eq(dev.irq_mode, 1u);
}

static uint32_t logged_id(unsigned i) { return model.tx_log[i][0] >> BXCAN_IR_STID_SHIFT; }

START_TEST(irq_tx_ring_keeps_order) {
  bring_up_irq();
  for (uint32_t i = 0; i < 10u; ++i) {
    bxcan_frame f = frame(0x100u + i, 8u, (uint8_t)i);
    ck_assert_int_eq(bxcan_enqueue(&dev, &f), BXCAN_OK);
  }
  ck_assert_uint_eq(bxcan_tx_pending(&dev), 10u);
  ck_assert_uint_eq(model.tx_n, 0u); /* nothing starts before the interrupt */
  bxcan_isr_tx(&dev);
  ck_assert_uint_eq(model.tx_n, 3u);
  ck_assert_uint_eq(bxcan_tx_pending(&dev), 7u);
  unsigned rounds = 0;
  while (model.tx_n < 10u && rounds++ < 10u) {
    for (unsigned n = 0; n < 3u; ++n) {
      bxcan_model_complete(&model, n, 1);
    }
    bxcan_isr_tx(&dev); /* the completion interrupt */
  }
  ck_assert_uint_eq(model.tx_n, 10u);
  for (unsigned i = 0; i < 10u; ++i) {
    ck_assert_uint_eq(logged_id(i), 0x100u + i);
    ck_assert_uint_eq(model.tx_log[i][2] & 0xFFu, i);
  }
  for (unsigned n = 0; n < 3u; ++n) {
    bxcan_model_complete(&model, n, 1);
  }
  bxcan_isr_tx(&dev);
  ck_assert_uint_eq(dev.stats.tx_ok, 10u);
  ck_assert_uint_eq(dev.stats.tx_busy, 0u);
  ck_assert_uint_eq(bxcan_tx_pending(&dev), 0u);
  ck_assert_uint_eq(model.violations, 0u);
}
END_TEST

START_TEST(irq_tx_ring_full_and_bad_frames) {
  bring_up_irq();
  bxcan_frame f = frame(0x100u, 8u, 0u);
  for (uint32_t i = 0; i < BXCAN_RING_LEN; ++i) {
    ck_assert_int_eq(bxcan_enqueue(&dev, &f), BXCAN_OK);
  }
  ck_assert_int_eq(bxcan_enqueue(&dev, &f), BXCAN_ERR_BUSY);
  ck_assert_uint_eq(dev.stats.tx_dropped, 1u);
  f.dlc = 9u;
  ck_assert_int_eq(bxcan_enqueue(&dev, &f), BXCAN_ERR_ARG);
  ck_assert_int_eq(bxcan_enqueue(&dev, NULL), BXCAN_ERR_ARG);
  ck_assert_uint_eq(bxcan_tx_pending(&dev), BXCAN_RING_LEN);
}
END_TEST

START_TEST(irq_tx_waits_out_bus_off) {
  bring_up_irq();
  bxcan_frame f = frame(0x100u, 8u, 0u);
  ck_assert_int_eq(bxcan_enqueue(&dev, &f), BXCAN_OK);
  bxcan_model_bus_off(&model);
  ck_assert_int_eq(bxcan_enqueue(&dev, &f), BXCAN_ERR_BUS_OFF);
  bxcan_isr_tx(&dev);
  ck_assert_uint_eq(model.tx_n, 0u);
  ck_assert_uint_eq(bxcan_tx_pending(&dev), 1u); /* kept for after the recovery */
  ck_assert_int_eq(bxcan_poll(&dev), BXCAN_ERR_BUS_OFF);
  bxcan_model_bus_idle(&model);
  ck_assert_int_eq(bxcan_poll(&dev), BXCAN_OK);
  bxcan_isr_tx(&dev); /* the port pends it when frames wait */
  ck_assert_uint_eq(model.tx_n, 1u);
  ck_assert_uint_eq(bxcan_tx_pending(&dev), 0u);
}
END_TEST

START_TEST(irq_poll_leaves_completions_to_the_isr) {
  bring_up_irq();
  bxcan_frame f = frame(0x100u, 8u, 0u);
  ck_assert_int_eq(bxcan_enqueue(&dev, &f), BXCAN_OK);
  bxcan_isr_tx(&dev);
  bxcan_model_complete(&model, 0u, 0);
  ck_assert_int_eq(bxcan_poll(&dev), BXCAN_OK);
  ck_assert_uint_eq(dev.stats.tx_failed, 0u);
  ck_assert(model.regs.TSR & BXCAN_TSR_RQCP(0)); /* still requesting the interrupt */
  bxcan_isr_tx(&dev);
  ck_assert_uint_eq(dev.stats.tx_failed, 1u);
  ck_assert(!(model.regs.TSR & BXCAN_TSR_RQCP(0)));
}
END_TEST

START_TEST(irq_rx_ring_order) {
  bring_up_irq();
  uint8_t d[8] = {0};
  for (uint32_t round = 0; round < 2u; ++round) {
    for (uint32_t i = 0; i < 3u; ++i) {
      d[0] = (uint8_t)(3u * round + i);
      ck_assert_int_eq(bxcan_model_deliver(&model, 0x300u + 3u * round + i, 0, 0, 8u, d), 1);
    }
    bxcan_isr_rx0(&dev); /* FIFO0 pending interrupt */
    ck_assert_uint_eq(model.regs.RF0R & BXCAN_RFR_FMP_MASK, 0u);
  }
  bxcan_frame f;
  for (uint32_t i = 0; i < 6u; ++i) {
    ck_assert_int_eq(bxcan_dequeue(&dev, &f), BXCAN_OK);
    ck_assert_uint_eq(f.id, 0x300u + i);
    ck_assert_uint_eq(f.data[0], i);
  }
  ck_assert_int_eq(bxcan_dequeue(&dev, &f), BXCAN_ERR_EMPTY);
  ck_assert_int_eq(bxcan_dequeue(&dev, NULL), BXCAN_ERR_ARG);
  ck_assert_uint_eq(dev.stats.rx_frames, 6u);
  ck_assert_uint_eq(dev.stats.rx_overrun, 0u);
}
END_TEST

START_TEST(irq_rx_ring_full) {
  bring_up_irq();
  uint8_t d[8] = {0};
  uint32_t id = 0u;
  for (uint32_t round = 0; round < 11u; ++round) {
    for (uint32_t i = 0; i < 3u; ++i, ++id) {
      ck_assert_int_eq(bxcan_model_deliver(&model, id, 0, 0, 8u, d), 1);
    }
    bxcan_isr_rx0(&dev);
  }
  ck_assert_uint_eq(dev.stats.rx_frames, 33u);
  ck_assert_uint_eq(dev.stats.rx_dropped, 1u); /* 33 frames, 32 places */
  ck_assert_uint_eq(bxcan_rx_lost(&dev), 1u);
  /* at the top the drop counter stays there (the ring is still full) */
  dev.stats.rx_dropped = 0xFFFFFFFFu;
  ck_assert_int_eq(bxcan_model_deliver(&model, 0x7FFu, 0, 0, 8u, d), 1);
  bxcan_isr_rx0(&dev);
  ck_assert_uint_eq(dev.stats.rx_frames, 34u);
  ck_assert_uint_eq(dev.stats.rx_dropped, 0xFFFFFFFFu);
  ck_assert_uint_eq(bxcan_rx_lost(&dev), 0xFFFFFFFFu);
  bxcan_frame f;
  for (uint32_t i = 0; i < BXCAN_RING_LEN; ++i) {
    ck_assert_int_eq(bxcan_dequeue(&dev, &f), BXCAN_OK);
    ck_assert_uint_eq(f.id, i); /* the oldest kept, the newest dropped */
  }
  ck_assert_int_eq(bxcan_dequeue(&dev, &f), BXCAN_ERR_EMPTY);
}
END_TEST

static Suite *bxcan_suite(void) {
  Suite *s = suite_create("bxcan");
  TCase *t = tcase_create("timing");
  tcase_add_test(t, timing_42mhz_1mbit);
  tcase_add_test(t, timing_hsi_and_other_rates);
  tcase_add_test(t, timing_impossible);
  suite_add_tcase(s, t);
  t = tcase_create("init");
  tcase_add_checked_fixture(t, setup, NULL);
  tcase_add_test(t, init_programs_controller);
  tcase_add_test(t, init_software_recovery_clears_abom);
  tcase_add_test(t, init_timeout_is_bounded);
  tcase_add_test(t, start_timeout_is_bounded);
  tcase_add_test(t, init_rejects_bad_arguments);
  tcase_add_test(t, status_names);
  suite_add_tcase(s, t);
  t = tcase_create("filters");
  tcase_add_checked_fixture(t, setup, NULL);
  tcase_add_test(t, filter_node_mask);
  tcase_add_test(t, filter_extended_and_off);
  tcase_add_test(t, filter_rejects_bad_arguments);
  suite_add_tcase(s, t);
  t = tcase_create("tx");
  tcase_add_checked_fixture(t, setup, NULL);
  tcase_add_test(t, tx_fills_mailbox_registers);
  tcase_add_test(t, tx_mailbox_selection_and_busy);
  tcase_add_test(t, tx_follows_tsr_code);
  tcase_add_test(t, tx_rejects_bad_frames);
  tcase_add_test(t, tx_completion_accounting);
  suite_add_tcase(s, t);
  t = tcase_create("rx");
  tcase_add_checked_fixture(t, setup, NULL);
  tcase_add_test(t, rx_fifo_order_and_release);
  tcase_add_test(t, rx_dlc_codes_above_8_read_as_8);
  tcase_add_test(t, rx_overrun_counted_and_cleared);
  tcase_add_test(t, rx_loss_counters_saturate);
  suite_add_tcase(s, t);
  t = tcase_create("irq");
  tcase_add_checked_fixture(t, setup, NULL);
  tcase_add_test(t, irq_tx_ring_keeps_order);
  tcase_add_test(t, irq_tx_ring_full_and_bad_frames);
  tcase_add_test(t, irq_tx_waits_out_bus_off);
  tcase_add_test(t, irq_poll_leaves_completions_to_the_isr);
  tcase_add_test(t, irq_rx_ring_order);
  tcase_add_test(t, irq_rx_ring_full);
  suite_add_tcase(s, t);
  t = tcase_create("errors");
  tcase_add_checked_fixture(t, setup, NULL);
  tcase_add_test(t, error_counters_and_lec);
  tcase_add_test(t, bus_off_auto_recovery);
  tcase_add_test(t, bus_off_software_recovery);
  tcase_add_test(t, bus_off_software_recovery_timeout);
  suite_add_tcase(s, t);
  return s;
}

int main(void) {
  SRunner *sr = srunner_create(bxcan_suite());
  srunner_run_all(sr, CK_NORMAL);
  int failed = srunner_ntests_failed(sr);
  srunner_free(sr);
  return failed == 0 ? EXIT_SUCCESS : EXIT_FAILURE;
}
