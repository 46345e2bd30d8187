/* hal.c - see hal.h. */
#include "hal.h"

#include "clock.h"
#include "cycles.h"
#include "motor.h"
#include "regs.h"
#include "tick.h"
#include "tick_time.h"

#define CAN_BITRATE 1000000u
#define NODE_MASK 0x7E0u /* id = node << 5 | command: the node bits */

/* The instance the CAN interrupts serve (set when CAN1 is up). */
static stm32_hal *volatile active;

void CAN1_TX_IRQHandler(void);
void CAN1_RX0_IRQHandler(void);

void CAN1_TX_IRQHandler(void) {
  stm32_hal *h = active;
  if (h != NULL) {
    bxcan_isr_tx(&h->can);
  }
}

void CAN1_RX0_IRQHandler(void) {
  stm32_hal *h = active;
  if (h != NULL) {
    bxcan_isr_rx0(&h->can);
  }
}

static int hal_send(void *ctx, const fw_frame *f) {
  stm32_hal *h = ctx;
  if (h->can_status != BXCAN_OK || f->dlc > 8u) {
    return 1;
  }
  bxcan_frame b;
  b.id = f->id;
  b.extended = (uint8_t)((f->flags & FW_FRAME_EXT) != 0u);
  b.rtr = (uint8_t)((f->flags & FW_FRAME_RTR) != 0u);
  b.dlc = f->dlc;
  for (unsigned i = 0; i < 8u; ++i) {
    b.data[i] = f->data[i];
  }
  if (bxcan_enqueue(&h->can, &b) != BXCAN_OK) {
    return 1;
  }
  /* Let the transmit interrupt start an idle mailbox (it also runs on every
   * completion, draining the ring). */
  NVIC_ISPR(IRQ_CAN1_TX >> 5) = 1u << (IRQ_CAN1_TX & 31u);
  return 0;
}

static int hal_receive(void *ctx, fw_frame *f) {
  stm32_hal *h = ctx;
  if (h->can_status != BXCAN_OK) {
    return 0;
  }
  bxcan_frame b;
  if (bxcan_dequeue(&h->can, &b) != BXCAN_OK) {
    return 0;
  }
  f->id = b.id;
  f->dlc = b.dlc;
  f->flags = (uint8_t)((b.extended ? FW_FRAME_EXT : 0u) | (b.rtr ? FW_FRAME_RTR : 0u));
  for (unsigned i = 0; i < 8u; ++i) {
    f->data[i] = b.data[i];
  }
  return 1;
}

/* 64-bit microseconds from the 32-bit tick time: the core reads it once per
 * tick (at least every 10 ms), far more often than its 71-minute wrap. */
static uint64_t hal_now_us(void *ctx) {
  stm32_hal *h = ctx;
  return tick_time_extend(tick_time_us(), &h->time_last_us, &h->time_high_us);
}

static void hal_set_torque(void *ctx, sparky_real torque_Nm) {
  (void)ctx;
  motor_output_set((float)torque_Nm);
}

static uint32_t hal_cycles(void *ctx) {
  (void)ctx;
  return cycles_now();
}

static void hal_bus_status(void *ctx, fw_bus_status *st) {
  const stm32_hal *h = ctx;
  st->tx_errors = h->can.err.tec;
  st->rx_errors = h->can.err.rec;
  st->bus_off_count = h->can.stats.bus_off;
  st->rx_lost = bxcan_rx_lost(&h->can);
  /* CAN never came up: report it as bus-off so the core faults. */
  st->bus_off = (uint8_t)(h->can.err.bus_off || h->can_status != BXCAN_OK);
}

/* PB8 = CAN1_RX, PB9 = CAN1_TX: alternate function 9 (DS8626 table 9). */
static void can_pins(void) {
  RCC_AHB1ENR |= RCC_AHB1ENR_GPIOBEN;
  (void)RCC_AHB1ENR;
  GPIOB_MODER = (GPIOB_MODER & ~((3u << 16) | (3u << 18))) | (2u << 16) | (2u << 18);
  GPIOB_OSPEEDR |= (3u << 16) | (3u << 18);
  GPIOB_PUPDR = (GPIOB_PUPDR & ~((3u << 16) | (3u << 18))) | (1u << 16); /* pull-up on RX */
  GPIOB_AFRH = (GPIOB_AFRH & ~0xFFu) | (9u << 0) | (9u << 4);
}

bxcan_status stm32_hal_init(stm32_hal *hal, uint8_t node_id, bxcan_regs *regs, fw_hw *hw) {
  hal->time_last_us = 0u;
  hal->time_high_us = 0u;
  can_pins();
  RCC_APB1ENR |= RCC_APB1ENR_CAN1EN;
  (void)RCC_APB1ENR;
  bxcan_attach(&hal->can, regs);
  bxcan_config cfg = {clock_get()->pclk1_hz, CAN_BITRATE, BXCAN_RECOVERY_AUTO, 0u, 0u, 0u};
  bxcan_status st = bxcan_init(&hal->can, &cfg);
  if (st == BXCAN_OK) {
    st = bxcan_filter(&hal->can, 0u, (uint32_t)node_id << 5, NODE_MASK, 0u);
  }
  if (st == BXCAN_OK) {
    st = bxcan_filter(&hal->can, 1u, 0u, 0x7FFu, 0u);
  }
  if (st == BXCAN_OK) {
    st = bxcan_start(&hal->can);
  }
  hal->can_status = st;
  if (st == BXCAN_OK) {
    active = hal;
    bxcan_irq_enable(&hal->can);
    nvic_enable(IRQ_CAN1_RX0, 1u); /* above the tick: FIFO0 holds only three frames */
    nvic_enable(IRQ_CAN1_TX, 1u);
  }
  hw->ctx = hal;
  hw->send = hal_send;
  hw->receive = hal_receive;
  hw->now_us = hal_now_us;
  hw->set_torque = hal_set_torque;
  hw->cycles = hal_cycles;
  hw->bus_status = hal_bus_status;
  return st;
}

void stm32_hal_poll(stm32_hal *hal) {
  if (hal->can_status == BXCAN_OK) {
    (void)bxcan_poll(&hal->can);
    /* After a bus-off no completion interrupt comes: restart the drain. */
    if (bxcan_tx_pending(&hal->can) != 0u) {
      NVIC_ISPR(IRQ_CAN1_TX >> 5) = 1u << (IRQ_CAN1_TX & 31u);
    }
  }
}
