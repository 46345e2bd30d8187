/*
 * plant.h - the bus side of `sparky-dyn plant`: the board a motor-controller
 * node drives, in real time (docs/protocol.md, Sensors; sparky-dyn(1)).
 *
 * The full model (sim_full.h) calls plant_bus_sample() at every tick t_k =
 * k / rate_Hz of the node's tick rate and integrates the model between
 * ticks under the torque it returns (a zero-order hold).  At each tick the
 * plant:
 *   1. sleeps until the tick's deadline, origin + t_k on CLOCK_MONOTONIC
 *      (clock_nanosleep, TIMER_ABSTIME: absolute times, so that sleeps do
 *      not add up their wake-up delays); the origin is the first tick;
 *   2. reads every DriveTorque of its node that came since the last tick
 *      (at most PLANT_RX_MAX frames a tick; the rest wait for the next);
 *   3. holds over [t_k, t_k+1) the newest DriveTorque's torque; when none
 *      came in this tick it holds the last one through up to PLANT_HOLD_TICKS
 *      such ticks, and from the next on applies 0 N*m, as a drive whose command stopped
 *      cuts its torque (counted: ticks held, ticks at 0 for a lost command,
 *      and how often the command was lost); before the first DriveTorque the
 *      torque is 0;
 *   4. sends the board's samples of the state at t_k: SensorImu (pitch,
 *      pitch rate, the sample time on its clock) and SensorWheel (wheel
 *      travel r1 psi and its rate), the sequence +1 per tick;
 *   5. ends the run when the robot fell: |pitch| > fall_rad (default
 *      SIM_CLOSED_FALL_RAD, simulate's).
 * With hold_s > 0 the plant holds the robot (on a stand, as before the
 * first power-on of a balancing robot): the model's first tick, from t = 0
 * to 1 / rate_Hz at 0 N*m, is integrated at once (its first integration
 * runs code for the first time, slowly on an emulator, before anything
 * must be on time), and at its second tick every tick sends that tick's
 * state and reads the DriveTorques, until the node reports ACTIVE (at most
 * hold_s, else the run ends with an error); from the next tick on, the
 * robot is released and the model runs in real time.  The state held is
 * the initial pose moved by one tick of free motion (a lean of phi0 grows
 * by phi0 (cosh(1 / (rate_Hz tau)) - 1), tau the fall's time constant).
 * A tick reached late (the process was stopped, or the integration took
 * longer than a period) sends at once; while the plant catches up, a tick
 * reached within half a period of the last samples sent sends nothing (it
 * is counted as missed): the model still integrates through it under the
 * held torque, as the real robot would move, but the node gets no burst of
 * stale samples and no gap longer than the stall.  Ticks reached more than
 * half a period after their deadline are counted as late.
 *
 * LOCKSTEP (lockstep = 1; `plant --lockstep`): the plant is the bench's
 * sync producer (docs/protocol.md, Sync) and runs as fast as the bus
 * allows, with no sleep and no deadline.  At each tick it reads what came
 * (DriveTorques of the node's clock ticks before the first Sync: their
 * state changes are noted, their torque is not applied, counted as
 * stale_drives), sends the tick's samples (SensorImu, SensorWheel; each
 * dropped with probability drop_p; with jitter_ticks > 0 each sample is
 * delivered 0 .. jitter_ticks ticks late, drawn uniformly: at a tick the
 * frames of every sample due then go out, oldest first; the draws come
 * from rng, seeded by the caller), then Sync (TickCount
 * +1 per tick, PeriodUs the tick period), and waits up to
 * lockstep_timeout_s of wall time for the node's DriveTorque, which it
 * holds over the tick (the torque of the tick's own samples: sample age
 * 0).  A DriveTorque that does not come within the timeout is counted
 * (drive_timeouts) and said once, and the tick holds the last torque by
 * step 3's rule; after PLANT_HOLD_TICKS + 1 of them in a row the run ends
 * with an error (the node does not tick on Syncs).  The hold runs the
 * same way (a Sync per held tick), for at most hold_s of wall time.  The
 * sample time (SampleTimeUs) is the bench's clock, TickCount times the
 * period.  The summary adds the wall time, the simulated time and their
 * ratio, the wall time spent waiting for DriveTorques (mean, largest),
 * the timeouts, the frames dropped and delayed, and the longest time from
 * one frame of a part to its next (in ticks).
 *
 * The node's torque is computed from a sample the plant sent earlier: the
 * summary counts the applied torques by that sample's age in ticks (from
 * DriveTorque.SampleTimeEcho), 1 when the node answers within its tick.
 */
#ifndef SPARKY_CLI_PLANT_H
#define SPARKY_CLI_PLANT_H

#include <stdint.h>
#include <stdio.h>

#include "plant_frames.h"
#include "sim_full.h"

/** Ticks without a new DriveTorque through which the plant holds the last
 *  torque; in the next it applies 0 N*m.  The node's own freshness bound
 *  for sensor samples (docs/protocol.md, Sensors: a part survives three
 *  ticks without a sample and is stale in the fourth), the same on both
 *  sides of the loop. */
#define PLANT_HOLD_TICKS 3
/** Most frames read in one tick (a flood cannot stall the loop). */
#define PLANT_RX_MAX 256
/** Bins of the sample age of the applied torques: 0, 1, 2, 3 ticks and more. */
#define PLANT_AGE_BINS 4
/** Largest jitter_ticks of lockstep (samples delivered this many ticks late). */
#define PLANT_JITTER_MAX_TICKS 8
/** Node states as DriveTorque.State (FW_STATE_*: boot .. estop). */
#define PLANT_STATES 5

/** What the summary counts. */
typedef struct plant_counts {
  long ticks; /**< ticks taken (samples of the model) */
  long late;  /**< ticks reached more than half a period after their deadline */
  long
      missed; /**< ticks that sent nothing, catching up: within half a period of the last samples sent */
  double max_late_s;             /**< the latest a tick was reached after its deadline */
  double work_s, max_work_s;     /**< the integration between ticks (from one tick's end to the
                                next one's start): its sum and its largest */
  long frames_out;               /**< SensorImu and SensorWheel frames sent */
  double max_gap_s;              /**< the longest time between two ticks' samples sent */
  long bad_samples;              /**< ticks with a signal sent as "no valid measurement" */
  long drive_in;                 /**< DriveTorque frames accepted */
  long rejects[PLANT_REJ_COUNT]; /**< DriveTorque frames rejected, by class */
  long held;                     /**< ticks without a new DriveTorque, the last torque held */
  long lost;                     /**< ticks at 0 N*m after PLANT_HOLD_TICKS without a DriveTorque */
  long lost_times;               /**< how often the drive's command was lost so */
  long by_state[PLANT_STATES];   /**< DriveTorque frames by the node's state */
  long nonzero_state[PLANT_STATES]; /**< of those, with a torque other than 0 */
  long age[PLANT_AGE_BINS];         /**< applied torques by their sample's age (ticks) */
  long hold_ticks;                  /**< ticks of plant_bus_hold() (not in ticks) */
  /* lockstep only */
  long drive_timeouts; /**< ticks whose DriveTorque did not come within the timeout */
  long stale_drives;   /**< DriveTorques read before a tick's Sync (not applied) */
  long dropped_imu;    /**< SensorImu frames dropped (drop_p) */
  long dropped_wheel;  /**< SensorWheel frames dropped */
  long delayed[PLANT_JITTER_MAX_TICKS + 1]; /**< samples sent by their delay in ticks */
  long longest_gap_ticks;    /**< most ticks from one frame of a part to its next (1: every
                              tick; the node's stale bound: a part is stale at 4) */
  double wait_s, max_wait_s; /**< wall time waiting for DriveTorques: sum, largest */
} plant_counts;

/** A sample of lockstep on its way: due at tick due (its own tick plus the
 *  delay drawn), with the parts whose frames are not lost. */
typedef struct plant_pending {
  plant_sample s;
  long due;
  int imu, wheel;
} plant_pending;

/** One plant on one bus.  Fill it with plant_bus_open(); the fields are
 *  read-only for the caller. */
typedef struct plant_bus {
  int fd;
  long node;
  double rate_Hz;
  double r1_m;       /**< the model's wheel radius (the caller sets it): travel = r1 psi */
  int quiet;         /**< no notes of the node's state changes */
  double hold_s;     /**< the caller sets it: > 0 hold the robot (below) up to this long */
  double fall_rad;   /**< a pitch beyond this is a fall (the caller may set it) */
  int started;       /**< the clock's origin is set */
  int64_t origin_ns; /**< CLOCK_MONOTONIC of tick 0 */
  int64_t done_ns;   /**< CLOCK_MONOTONIC at the end of the last tick */
  int64_t sent_ns;   /**< CLOCK_MONOTONIC of the last samples sent (0 before) */
  double torque_Nm;  /**< the torque held */
  long since_drive;  /**< ticks since the last DriveTorque */
  int have_drive;    /**< a DriveTorque came */
  uint8_t seq;       /**< the next sample's ImuSeq / WheelSeq */
  int state;         /**< the node's state in its last DriveTorque, -1 before one */
  double fell_t_s;   /**< when the robot fell (valid when fell) */
  double fell_pitch_rad;
  int fell;
  /* lockstep (the caller sets the first five before the first tick) */
  int lockstep;
  double lockstep_timeout_s; /**< wall time to wait for a tick's DriveTorque (> 0) */
  double drop_p;             /**< probability of dropping each sensor frame, 0 .. 0.5 */
  int jitter_ticks;          /**< 0 .. PLANT_JITTER_MAX_TICKS */
  uint64_t rng;              /**< the draws' state (seeded by the caller, not 0) */
  uint32_t tick_count;       /**< the next Sync's TickCount */
  long timeouts_in_row;
  long last_imu_tick, last_wheel_tick; /**< the ticks the parts' last frames went out */
  int64_t wall0_ns, wall1_ns;          /**< CLOCK_MONOTONIC at the first and the last tick */
  plant_pending past[PLANT_JITTER_MAX_TICKS + 1]; /**< the last ticks' samples, newest first */
  long npast;
  plant_counts n;
} plant_bus;

/** Open the bus: a CAN_RAW socket on iface (can_sock_open), the node's
 *  tick rate asked with ParamGet tick_hz (id 38) unless rate_Hz > 0 is
 *  given, waiting up to timeout_s for the answer; then the socket receives
 *  the node's DriveTorque id only (and its extended and remote frames, to
 *  be rejected).  0, or -1 after printing the error (no CAN, no such
 *  interface, no answer, a rate outside 1 .. 10000 Hz). */
int plant_bus_open(plant_bus *b, const char *iface, long node, double rate_Hz, double timeout_s,
                   int quiet);

/** The sampler of sim_full.h (ctx: the plant_bus): one tick, steps 1-5
 *  above.  0, or -1 with the reason in err: the robot fell, a send or a
 *  receive failed. */
int plant_bus_sample(void *ctx, const sim_full_sample *s, double *torque_Nm, char *err,
                     size_t errlen);

/** The summary on f: one line of NAME=value counts (sparky-dyn(1) lists
 *  them), and a warning when no DriveTorque came at all. */
void plant_bus_summary(const plant_bus *b, FILE *f);

/** Close the socket. */
void plant_bus_close(plant_bus *b);

#endif
