/* fake_hw.h - a scripted hardware layer for the core's tests: a receive
 * queue, a log of sent frames, a clock the test advances, the last torque. */
#ifndef SPARKY_TESTS_FAKE_HW_H
#define SPARKY_TESTS_FAKE_HW_H

#include <stdint.h>

#include "fw_core.h"

#define FAKE_RX_CAP 256
#define FAKE_TX_CAP 4096

typedef struct fake_hw {
  fw_frame rx[FAKE_RX_CAP];
  unsigned rx_head, rx_count;
  unsigned rx_calls; /* receive() calls, for the per-tick bound */
  fw_frame tx[FAKE_TX_CAP];
  unsigned tx_count;
  int tx_fail; /* send() fails while non-zero */
  uint64_t now_us;
  sparky_real torque_Nm;
  unsigned torque_calls;
  uint32_t cycles;
  uint32_t cycles_step; /* cycles between two reads (0: 1000) */
  fw_bus_status bus;
} fake_hw;

/* A scripted board sensor source (fw_sensor_hw): read() answers ret and,
 * for the FW_SENSOR_* bits in ret, copies those parts of next; then ret
 * drops to 0 (one sample per script step) unless hold is set. */
typedef struct fake_sensors {
  int ret;
  int hold;
  fw_sensors next;
  unsigned calls;
} fake_sensors;

void fake_init(fake_hw *f);
fw_sensor_hw fake_sensor_table(fake_sensors *s);
fw_hw fake_table(fake_hw *f);
/* Queue a frame for the core to receive. */
void fake_push(fake_hw *f, uint32_t id, const uint8_t *data, uint8_t dlc, uint8_t flags);
/* Number of frames sent with id, and the last one (NULL if none). */
unsigned fake_count(const fake_hw *f, uint32_t id);
const fw_frame *fake_last(const fake_hw *f, uint32_t id);
void fake_clear_tx(fake_hw *f);

#endif
