/*
 * lx_sync.h - sparky-fw's sync tick source (--tick sync): one control tick
 * per Sync frame of a simulated bench (docs/protocol.md, Sync).
 *
 * A hardware-in-the-loop or software-in-the-loop bench slaves every
 * participant to one tick, as CANopen's SYNC does: the plant simulator is
 * the sync producer.  Each tick it sends the sensor frames of that tick,
 * then Sync (broadcast id 0x001: TickCount, PeriodUs), and waits for the
 * node's DriveTorque before it integrates the next period.  Simulated time
 * then runs as fast as the bus allows, and a stall of any process (an
 * emulated VM stops them for tens of milliseconds) stops the whole bench
 * instead of ageing the samples.
 *
 * This layer sits between the link (lx_link.h) and the core (fw_core.h):
 *   - lx_sync_pump() reads the link's frames (through its fw_hw table) into
 *     a queue of LX_SYNC_QUEUE frames, up to and including the first Sync it
 *     accepts: the frames before a Sync are that tick's input (the core
 *     takes them in the tick), the frames after it wait in the socket for
 *     the next;
 *   - the core's table (lx_sync_hw()) receives from that queue and reads
 *     the sync clock: now_us advances one tick period per tick (PeriodUs
 *     times the TickCount's step on a Sync, one period on a clock tick), so
 *     the watchdog, the stale-sensor bound and every age count in the
 *     bench's ticks, not in wall time; send, set_torque and cycles are the
 *     link's; bus_status is the link's with the frames the queue had to drop
 *     (full) added to rx_lost (BusHealth.RxOverrun);
 *   - a Sync is refused (counted in refused, the first one said) when it is
 *     not a standard data frame of 8 bytes, when its PeriodUs is not the
 *     node's tick period (1e6 / tick_hz, rounded), or when its TickCount
 *     does not advance from the last accepted one ((count - last) mod 2^32
 *     is 0 or at least 2^31); a TickCount that skips k counts k - 1 missed
 *     ticks (a Sync lost on the bus; the clock still moves to the count).
 * main.c ticks on the node's own clock (CLOCK_MONOTONIC at tick_hz, as
 * --tick clock) until the first Sync, so that parameters can be written
 * before the bench starts; from then on only Syncs tick it.  When no Sync
 * came for the timeout (wall time: the producer stopped or died), it says
 * so once, counts the loss and goes back to its own clock: the node keeps
 * answering (Estop, ClearFaults, ParamGet, its heartbeat), and the clock
 * still advances a period per tick, so a closed loop's samples go stale
 * within FW_SENSOR_MAX_AGE_TICKS ticks and the core raises fault sensor
 * with its documented action (torque 0, or the ramp; fw_core.h, SENSORS);
 * the next Sync resumes sync ticks.
 */
#ifndef SPARKY_LX_SYNC_H
#define SPARKY_LX_SYNC_H

#include <stdint.h>

#include "fw_hw.h"

/** Frames the queue holds between two ticks (more are dropped, counted). */
#define LX_SYNC_QUEUE 512u
/** Frames lx_sync_pump() reads at most in one call (a flood cannot hold
 *  the port in it for ever). */
#define LX_SYNC_PUMP_MAX 1024u

typedef struct lx_sync {
  fw_hw link; /**< the link's table: frames are read and sent through it */
  fw_frame q[LX_SYNC_QUEUE];
  unsigned head, n;   /**< the queue: oldest at head, n frames */
  uint32_t period_us; /**< the node's tick period */
  uint64_t now_us;    /**< the core's clock: one period per tick */
  int have_count;     /**< a Sync was accepted since the last clock tick */
  uint32_t last_count;
  uint64_t syncs;   /**< Syncs accepted (ticks run on them) */
  uint64_t missed;  /**< ticks skipped by TickCount (lost Syncs) */
  uint64_t refused; /**< Syncs refused (period, count, form) */
  uint64_t dropped; /**< frames dropped: the queue was full */
  uint64_t losses;  /**< times the Syncs stopped for the timeout (main.c) */
  /** Message sink for the first refusal (may be NULL). */
  void (*log)(void *arg, const char *msg);
  void *log_arg;
} lx_sync;

/** Prepare s over the link's table at tick_hz (1 .. 10000). */
void lx_sync_init(lx_sync *s, const fw_hw *link, uint32_t tick_hz);

/** The core's table (see above); ctx is s. */
fw_hw lx_sync_hw(lx_sync *s);

/** Read the link's frames into the queue until a Sync is accepted (1: a
 *  tick is due, the clock moved to it) or the link has none left (0). */
int lx_sync_pump(lx_sync *s);

/** A tick on the node's own clock: the clock moves one period, and the
 *  next accepted Sync continues from it (its TickCount starts afresh). */
void lx_sync_clock_tick(lx_sync *s);

#endif
