/*
 * fw_hw.h - the hardware layer under the firmware core: what a port implements.
 *
 * The core (fw_core.h) never touches a device, an OS or a clock directly; it
 * calls these functions through a fw_hw table that the port fills in:
 *   firmware/port/linux/     SocketCAN raw socket, CLOCK_MONOTONIC
 *   firmware/port/stm32f405/ bxCAN, SysTick/TIM, DWT cycle counter
 *   tests/firmware/          a fake with a scripted clock and frame queues
 *
 * Contract for every function (the core relies on it):
 *   - Non-blocking and bounded: each call returns in a fixed, short time.
 *     The core calls receive() at most FW_RX_HANDLE_MAX + FW_RX_DRAIN_MAX
 *     times, send() at most FW_TX_MAX_PER_TICK times and set_torque()
 *     exactly once per fw_core_tick().
 *   - Called only from the context that runs fw_core_tick() (no locking in
 *     the core).  An interrupt-driven port buffers frames in its own queue.
 *   - ctx is the port's own pointer, passed back unchanged.
 */
#ifndef SPARKY_FW_HW_H
#define SPARKY_FW_HW_H

#include <stdint.h>

#include <sparky/sparky.h>

#ifdef __cplusplus
extern "C" {
#endif

/** Frame flags (fw_frame.flags). */
enum {
  FW_FRAME_EXT = 1u << 0, /**< 29-bit identifier (the protocol uses 11-bit only: rejected) */
  FW_FRAME_RTR = 1u << 1, /**< remote request (not used by the protocol: rejected) */
  FW_FRAME_ERR = 1u << 2  /**< an error frame reported by the controller (ignored by the core;
                               the port accounts for it in fw_bus_status) */
};

/** One classic CAN frame. */
typedef struct fw_frame {
  uint32_t id;     /**< 11-bit (0..0x7FF) unless FW_FRAME_EXT */
  uint8_t dlc;     /**< data length 0..8; the protocol's frames are all 8 */
  uint8_t flags;   /**< FW_FRAME_* */
  uint8_t data[8]; /**< payload; bytes beyond dlc are unspecified */
} fw_frame;

/** Controller-level bus health, as the port knows it. */
typedef struct fw_bus_status {
  uint8_t tx_errors;      /**< transmit error counter (TEC), 0 if the device hides it */
  uint8_t rx_errors;      /**< receive error counter (REC), 0 if unknown (saturated at 255) */
  uint32_t bus_off_count; /**< times the controller went bus-off since boot */
  uint32_t rx_lost;       /**< frames the port/driver dropped before the core saw them
                               (hardware FIFO overrun, socket queue overflow) */
  uint8_t bus_off;        /**< 1 while the controller is bus-off (or the link is down) */
} fw_bus_status;

/** The hardware layer.  All function pointers are required except cycles
 *  and bus_status, which may be NULL (then 0 / all-zero are reported). */
typedef struct fw_hw {
  void *ctx;
  /** Queue one frame for transmission.  Returns 0 when queued, non-zero when
   *  it could not be (TX queue full, link down); the core counts failures
   *  (BusHealth.TxFailures) and never retries. */
  int (*send)(void *ctx, const fw_frame *f);
  /** Take the oldest received frame.  Returns 1 and fills *f when there was
   *  one, 0 when the queue is empty.  Frames the port filtered out (other
   *  nodes' ids) need not be delivered. */
  int (*receive)(void *ctx, fw_frame *f);
  /** Monotonic time in microseconds since an arbitrary origin; never goes
   *  back.  Read once per tick.  Wraps after 2^64 us (never, in practice). */
  uint64_t (*now_us)(void *ctx);
  /** Drive the motor: total wheel torque in N*m (both wheels), T > 0 forward.
   *  Called exactly once per tick with a finite value in [-T_max, T_max]. */
  void (*set_torque)(void *ctx, sparky_real torque_Nm);
  /** Free-running cycle counter (DWT CYCCNT on the MCU; ns on Linux).  Read
   *  at the start and end of each tick; differences are taken modulo 2^32.
   *  May be NULL. */
  uint32_t (*cycles)(void *ctx);
  /** Fill *st with the current bus health.  May be NULL. */
  void (*bus_status)(void *ctx, fw_bus_status *st);
} fw_hw;

/** Two flash sectors for the saved parameters (fw_store.h), numbered 0 and
 *  1 by the store (the port maps them: STM32F405 sectors 10 and 11, two
 *  slots of a file on Linux).  Flash semantics: erase sets every byte of a
 *  sector to 0xFF; programming can only clear bits (a word programmed twice
 *  holds the AND).  Unlike fw_hw, these calls block for as long as the part
 *  needs (an erase may take seconds); the core calls them only on a
 *  ParamSave / ParamErase request, never while ACTIVE.  Each returns 0 on
 *  success, non-zero on any failure (a bad sector, offset or length, a
 *  controller error). */
typedef struct fw_flash {
  void *ctx;
  uint32_t sector_bytes; /**< usable bytes per sector, >= FW_STORE_RECORD_MAX_BYTES */
  /** Erase sector 0 or 1. */
  int (*erase)(void *ctx, unsigned sector);
  /** Program n_words 32-bit words at byte offset (a multiple of 4) of the sector. */
  int (*program)(void *ctx, unsigned sector, uint32_t offset, const uint32_t *words,
                 uint32_t n_words);
  /** Read n_bytes at byte offset of the sector into buf. */
  int (*read)(void *ctx, unsigned sector, uint32_t offset, void *buf, uint32_t n_bytes);
} fw_flash;

/** The robot's measurements, as the balance controller needs them.
 *
 * Two parts, each measured by its own sensor at its own time:
 *   IMU (torso):   pitch_rad, the torso's angle from the vertical, positive
 *                  leaning forward (the sign of Command.Phi), in
 *                  [-FW_SENSOR_PITCH_MAX_RAD, FW_SENSOR_PITCH_MAX_RAD]; and
 *                  pitch_rate_radps = d(pitch)/dt, |rate| <=
 *                  FW_SENSOR_RATE_MAX_RADPS;
 *   wheel (encoder): wheel_pos_m, the wheel's travel on the floor (wheel
 *                  radius r1 times the wheel angle), positive forward, from
 *                  an origin the source chooses (power-on), |pos| <=
 *                  FW_SENSOR_POS_MAX_M; and wheel_vel_mps = d(pos)/dt,
 *                  |vel| <= FW_SENSOR_VEL_MAX_MPS.
 *   Metres, not radians: the plans (t, v, theta, phi) and the box travel are
 *   in metres; a board converts its counts with its own wheel radius and
 *   gearing.  The ranges are those of the SensorImu / SensorWheel frames
 *   (data/sparky.dbc), so that a board and a plant on the bus are checked
 *   alike.
 * *_us is when the part was measured, on the clock of hw.now_us (never in
 * the future of the tick that reads it).  A part is FRESH in a tick when it
 * is valid (finite, in range) and its age now_us - *_us is at most
 * FW_SENSOR_MAX_AGE_TICKS tick periods; the core checks both (fw_core.h,
 * SENSORS). */
typedef struct fw_sensors {
  uint64_t imu_us;              /**< when pitch and pitch rate were measured */
  uint64_t wheel_us;            /**< when wheel position and velocity were measured */
  sparky_real pitch_rad;        /**< torso pitch from the vertical, + forward */
  sparky_real pitch_rate_radps; /**< d(pitch)/dt */
  sparky_real wheel_pos_m;      /**< wheel travel, + forward */
  sparky_real wheel_vel_mps;    /**< d(wheel travel)/dt */
  uint8_t imu_seq, wheel_seq;   /**< the source's sample counters (SensorImu.ImuSeq,
                                     SensorWheel.WheelSeq; a board counts its own) */
  uint32_t imu_stamp_us;        /**< the sender's SampleTimeUs (bus only; 0 from a board) */
} fw_sensors;

/** Ranges of fw_sensors (the DBC's SensorImu / SensorWheel ranges). */
#define FW_SENSOR_PITCH_MAX_RAD 3.1416f
#define FW_SENSOR_RATE_MAX_RADPS 30.0f
#define FW_SENSOR_POS_MAX_M 20000.0f
#define FW_SENSOR_VEL_MAX_MPS 30.0f
/** A part older than this many tick periods (of cfg.tick_hz) is stale: the
 *  default of fw_config.sensor_max_age_ticks, which a port may raise up to
 *  FW_SENSOR_MAX_AGE_TICKS_MAX (a simulated bench whose sensor frames come
 *  late or get lost on purpose). */
#define FW_SENSOR_MAX_AGE_TICKS 3u
#define FW_SENSOR_MAX_AGE_TICKS_MAX 1000u

/** Bits of a sensor read: which parts are new. */
enum {
  FW_SENSOR_IMU = 1u << 0,   /**< pitch, pitch rate and imu_us are new */
  FW_SENSOR_WHEEL = 1u << 1, /**< wheel position, velocity and wheel_us are new */
  FW_SENSOR_NOT_FITTED = -1  /**< the board has no sensor: the bus is the source */
};

/** The board's own sensors (optional; fw_core_attach_sensors(), fw_core.h).
 *  A port whose robot has an IMU and a wheel encoder on the board attaches
 *  this table; the STM32F405 port does, with weak board hooks
 *  (port/stm32f405/sensors.h).  Without it (sparky-fw), or while read()
 *  answers FW_SENSOR_NOT_FITTED, the sensors come from the bus: the
 *  SensorImu / SensorWheel frames a plant simulator or a host sends, which
 *  the core decodes and stamps with its clock of the tick that received
 *  them.  A separate table, like fw_flash, so that no port's fw_hw grows a
 *  field it may leave uninitialised. */
typedef struct fw_sensor_hw {
  void *ctx;
  /** Called once per tick, after the received frames.  Writes the parts
   *  that have a new sample since the previous call into *out (the other
   *  parts of *out are left as they are: the core's last sample) and
   *  returns their FW_SENSOR_* bits (0: nothing new), or
   *  FW_SENSOR_NOT_FITTED (then *out is untouched).  Values are as measured:
   *  the core checks range and finiteness.  Non-blocking and bounded like
   *  every fw_hw call. */
  int (*read)(void *ctx, fw_sensors *out);
} fw_sensor_hw;

/** Tick statistics only the port can see (optional).
 *
 * The core measures its own fw_core_tick() (hw.cycles); what happens around
 * it (the port's own work per tick, a timer that fired late, ticks that did
 * not run at all) only the port knows.  A port that wants these in the
 * TickStats and Counters frames calls fw_core_port_report() (fw_core.h)
 * between ticks, as often as it likes (e.g. after every tick), with its
 * running totals; the next heartbeat group carries the last report.  A port
 * that never calls it (an older port: nothing in fw_hw changed) reports 0 for
 * both.  Not part of the fw_hw table on purpose: a port that fills the table
 * field by field, without zeroing it first, cannot leave a new function
 * pointer uninitialised. */
typedef struct fw_tick_report {
  uint32_t missed_ticks;    /**< ticks that did not run on time since boot (timer overruns,
                                a schedule restarted after a stall); a running total */
  uint32_t tick_cycles_max; /**< longest whole tick since boot (port work and fw_core_tick),
                                 in the unit of hw.cycles (DWT cycles on the MCU, ns on Linux) */
} fw_tick_report;

#ifdef __cplusplus
}
#endif

#endif
