/*
 * fw_core.h - the Sparky motor controller: state machine, watchdog, command
 * handling, CAN protocol.  One call of fw_core_tick() is one control tick.
 *
 * Platform-independent C11: no heap, no stdio, no OS, no global mutable
 * state (everything lives in struct fw_core, owned by the port).  Compiles
 * against either build of the library (define SPARKY_SINGLE for the float
 * build used on the Cortex-M4F).  The port supplies the hardware layer
 * (fw_hw.h) and calls fw_core_tick() at cfg.tick_hz.
 *
 * PROTOCOL (data/sparky.dbc, docs/protocol.md): 11-bit ids
 *   id = node_id << 5 | command_id, node_id 1..63, command_id 0..31;
 *   node id 0 is the broadcast address: EstopBroadcast (id 0) and Sync
 *   (id 1, a simulated bench's tick: the port's tick source, firmware/port/
 *   linux/lx_sync.h; the core ignores it, uncounted, as another node's
 *   traffic).
 *   All frames are 8 bytes, little-endian; packing is the cantools-generated
 *   firmware/proto/sparky_can.[ch].
 *
 * STATES (Heartbeat.State) and transitions:
 *   BOOT   -> IDLE    first tick, when the parameters and config are valid
 *   BOOT   -> FAULT   first tick otherwise (fault params_invalid)
 *   IDLE   -> ACTIVE  accepted Command with mode torque, accel or velocity
 *   ACTIVE -> IDLE    accepted Command with mode idle
 *   ACTIVE -> FAULT   watchdog expiry (fault watchdog; timeout action),
 *                     bus-off (fault bus_off), invalid evaluation (numeric),
 *                     sensors_required without fresh sensors (sensor;
 *                     timeout action); velocity mode: see COMMANDS (the
 *                     watchdog's balanced stop, the sensor fault)
 *   IDLE   -> FAULT   bus-off
 *   FAULT  -> IDLE    ClearFaults, once no fault condition remains
 *                     (params valid, bus not off)
 *   any    -> ESTOP   Estop or EstopBroadcast: torque 0 in the same tick
 *   ESTOP  -> IDLE    ClearFaults with ClearEstop = 1 (-> FAULT if a fault
 *                     condition remains)
 *   Torque is 0 in every state but ACTIVE, except during a controlled stop
 *   (FAULT by watchdog or sensor with timeout_action = ramp: linear ramp to
 *   0 at stop_ramp_Nmps over the node's clock, its magnitude also capped at
 *   the T_max in force).
 *
 * PER TICK (fixed work; the order matters for the timing guarantees):
 *   1. read the clock once (now);
 *   2. BOOT only: validate, send Version;
 *   3. bus status (bus-off fault);
 *   4. handle up to FW_RX_HANDLE_MAX received frames; then take up to
 *      FW_RX_DRAIN_MAX more without decoding them (counted as overrun),
 *      except that an Estop among them is still obeyed; bus status again
 *      (a link lost while receiving faults in this same tick);
 *   4b. of the Commands of the tick that passed the frame checks (ranges,
 *      state, sequence), the LAST one that also passes the library's
 *      evaluation takes effect.  The work is bounded: the core keeps the
 *      newest two candidates and evaluates the newest; only if it fails
 *      (state changed since it arrived: state; model invalid for it: range)
 *      is the one before it evaluated.  Candidates not evaluated because a
 *      newer one took effect, or pushed out of the two slots, are
 *      superseded (commands_superseded, Counters.CommandsSuperseded:
 *      neither accepted nor rejected).  So a valid Command followed by an
 *      invalid one in the same tick still takes effect and feeds the
 *      watchdog; one followed by an Estop never does (state), also when a
 *      ClearFaults later in the tick leaves ESTOP;
 *   5. watchdog: in ACTIVE, if now - (time of the last accepted Command)
 *      >= watchdog_s, the fault is raised and the torque drops in this
 *      same tick, so the drop comes at most one tick period after the
 *      deadline;
 *   5b. sensors (see SENSORS): the board's read() when attached, else the
 *      sensor frames of step 4; which parts are fresh; then, with
 *      sensors_required = 1, in ACTIVE, a part that is not fresh raises
 *      fault sensor, before step 6 applies a torque;
 *   6. evaluate the setpoint with the library (reused from 4b when a
 *      Command took effect, and from an earlier tick while the setpoint
 *      and the parameters are unchanged: an evaluation is a pure function
 *      of them, so a tick without news runs no library code): ONE
 *      linearisation of the pre-validated model (sparky_model_linearize: parameters are checked when they change,
 *      not per tick), then the torque range and the inverse dynamics from
 *      that linearisation (sparky_linear_*), and call set_torque() once.
 *      The forward solution at the applied torque is read off the same
 *      linearisation, so the two agree exactly, but only when a Telemetry
 *      frame needs it (fw_core_forward(), step 7) and the torque changed
 *      since it was last computed (its flags kept in st.flags and sent in
 *      TelemetryStatus; numbers it flags invalid are sent as the raw
 *      minimum -32768, below every DBC range, never as values);
 *   7. periodic frames: Heartbeat + BusHealth + Rejects + Timing +
 *      TickStats + Counters + RejectTotalsA/B every 1/heartbeat_hz, the six Telemetry* frames
 *      (TelemetryStatus last) every 1/telemetry_hz
 *      (periods rounded to 1 us), on the node's clock: each group goes out
 *      in the first tick at or after its due time, the next due time is one
 *      period later (so late ticks keep the average rate), or one period
 *      from now when the node fell more than a period behind.  The
 *      heartbeat group starts in the first tick, telemetry half its period
 *      later, so that the two groups (14 frames) do not share a tick; with
 *      rates changed later, a telemetry group due in a tick that sends the
 *      heartbeat group goes out in the next tick (due times unchanged),
 *      unless it waited in the previous tick or its period is under two
 *      ticks.  With ticks on time and a rate dividing tick_hz this is
 *      exactly every tick_hz / rate ticks.  Last, while sensors_required
 *      = 1: DriveTorque, every tick (the torque of step 6, for a plant).
 *
 * SENSORS (fw_sensors, fw_hw.h): the IMU part (pitch, pitch rate) and the
 *   wheel part (position, velocity) each have their own time.  Source: the
 *   board (fw_core_attach_sensors()) while its read() answers anything but
 *   FW_SENSOR_NOT_FITTED; otherwise the bus: SensorImu / SensorWheel frames,
 *   decoded in step 4 and stamped with the tick's now_us.  A board sample
 *   not finite is counted as not_finite, one out of range (or measured
 *   after now) as range; a sensor frame out of range (the raw -32768 of a
 *   sender without a measurement included) is rejected, range; a sensor
 *   frame at a node whose board is the source is rejected, state.  A
 *   rejected sample is not used.  A bus sample whose Seq repeats the last
 *   one's is not new (not counted, not used).  A part is fresh when its last
 *   valid sample is at most cfg.sensor_max_age_ticks tick periods old
 *   (FW_SENSOR_MAX_AGE_TICKS by default; on
 *   time ticks: a part survives 3 ticks without a sample and is stale in
 *   the 4th) and no sample of it was rejected in this tick.
 *   With sensors_required = 0 (the default) this is all: the samples are
 *   kept for the controller (fw_core_sensors()), nothing faults.  With
 *   sensors_required = 1, in ACTIVE, a part that is not fresh raises fault
 *   sensor in that tick; its action is the watchdog's (timeout_action:
 *   torque 0 at once, or the ramp).  A balancing robot without its sensors
 *   cannot balance: it falls over either way (the ramp only spares the
 *   drive train the step), which is why the Fault frame (code 5, the reason
 *   and age in Detail) goes out at once.  The fault clears with ClearFaults
 *   once both parts are fresh again (as seen at the previous tick's end).
 *
 * COMMANDS: the setpoint stays in force until the next accepted Command.
 *   torque mode: the requested torque is clamped into the feasible interval
 *     (sparky_linear_torque_range() of the tick's linearisation: the
 *     interval of sparky_torque_range()) (torque limit, traction, tipping, contact,
 *     floor, stick); LimiterBits = lo_bits or hi_bits of the side that
 *     clamps (0 when nothing clamps); INFEASIBLE (bit 13) when no torque is
 *     feasible: the torque is then 0.  Clamping is not a fault.
 *   accel mode: torque = sparky_linear_inverse(setpoint) (sparky_inverse()
 *     on the same linearisation), then clamped the same
 *     way.  Direction REST with a non-zero acceleration uses the sign of the
 *     acceleration (the object starts to slide that way); REST with 0 holds
 *     torque 0 clamped into the rest interval.
 *   idle mode: torque 0; Theta, Phi and the setpoint are not checked.
 *   velocity mode (closed loop, VelocitySetpoint in m/s): every tick the
 *     node runs sparky_ctrl_step() (lib ctrl.h, phase drive) on its sensors
 *     (fw_core_sensors()) with the gains of parameters K_x K_v K_phi
 *     K_phi_dot (ids 55..58) and ctrl_accel_max (59): the reference
 *     velocity ramps to the setpoint, the torque is clamped to T_max as the
 *     library clamps away from the box, and LimiterBits say what clamped
 *     (SPARKY_FLAG_TORQUE).  Theta, Phi, ContactMode and Direction are not
 *     used (the robot alone; the evaluation kept for telemetry is that of
 *     the last torque / accel setpoint's configuration).  A velocity
 *     Command is refused (rejected, range) while the gains are not valid:
 *     zero, or not stabilising the plant about balance
 *     (sparky_ctrl_plant_linear(): every closed-loop pole of A - B K in
 *     the left half plane); fw_core.ctrl_ok says which.  Closed loop needs
 *     its sensors as sensors_required = 1 does: a velocity Command
 *     without fresh sensors raises fault sensor in the tick it is
 *     accepted, before any torque is applied (torque 0: the robot cannot
 *     balance blind), and so does a part going stale later; DriveTorque
 *     goes out every tick.  The controller starts at rest at the measured
 *     position (sparky_ctrl_reset()) when velocity mode begins.
 *   WATCHDOG in velocity mode: a balancing robot falls over at torque 0, so
 *     the timeout action is a BALANCED STOP whatever timeout_action says:
 *     fault watchdog as always (state FAULT, Fault frame), but the
 *     controller keeps running with setpoint 0 m/s (the reference
 *     decelerates on the ramp and the robot holds its place, balancing)
 *     until ClearFaults (-> IDLE: torque 0; the host takes the robot back
 *     first), Estop, or a sensor / numeric fault (torque 0).  Estop is the
 *     hard cut-off: torque 0 in the same tick, in every mode.
 *   push scenario (closed loop with parameter ctrl_scenario = 1, id 60): a
 *     velocity-mode Command runs sparky_ctrl_push_step() (lib ctrl.h, the
 *     push supervisor) every tick instead, the node's parameters as the
 *     box it believes: approach at 0.1 m/s from where it stands, contact
 *     detected from the sensors, lean-in, push push_distance (62) along
 *     the plan, release, back away, balance; the VelocitySetpoint is not
 *     used.  The plan (sparky_ctrl_push_plan_init() for the arm's
 *     push_arm, 61) is computed when the parameters change (every accepted
 *     ParamSet and at boot while ctrl_scenario = 1: a search over 401
 *     pitches, never in a tick that applies a torque, since ParamSet is
 *     refused in ACTIVE); a velocity Command is refused (range) while the
 *     plan is invalid or no lean holds the hand in its cone through it
 *     (fw_core.push_ok).  Each Command that starts closed-loop mode from
 *     another mode starts the scenario again where the robot stands
 *     (sparky_ctrl_push_reset()); Commands repeated within the watchdog
 *     keep it running.  Its watchdog is the balanced stop above: the
 *     supervisor stops, the controller's phase becomes balance (the robot
 *     takes its weight back from the box and holds its place); Estop is
 *     torque 0 at once.
 *
 * REJECTED FRAMES (counted per class in 32 bits, saturating; reported whole
 * in RejectTotalsA/B, 16 bits saturating at 65535, and as their low 8 bits,
 * modulo 256, in Rejects; a rejected frame never changes the torque, the
 * state, the watchdog or the sequence):
 *   format     malformed frame: extended (29-bit) id, remote frame, a
 *              standard id > 0x7FF, or a Command with reserved bits (6-7 of
 *              byte 0) set
 *   unknown_id command id not in the protocol for this direction, or a
 *              broadcast id other than EstopBroadcast and Sync
 *   dlc        length != 8
 *   not_finite ParamSet value NaN or infinite
 *   range      a signal outside its DBC range (a sensor frame's too), an enum
 *              out of range, a
 *              Command whose theta/phi/mode make the model invalid
 *              (SPARKY_FLAGS_INVALID), ParamSet out of limits / invalid
 *              model / read-only / unknown parameter id, ParamGet of an unknown id,
 *              ParamSave / ParamErase without a store (fw_core_attach_store),
 *              ParamSave of a set that fails the boot checks
 *   state      a sensor frame while the board is the sensor source,
 *              Command with mode torque/accel in FAULT, any Command in
 *              ESTOP, ParamSet / ParamSave / ParamErase in ACTIVE (ParamSet
 *              also during the watchdog's balanced stop),
 *              ClearFaults without ClearEstop in ESTOP
 *   seq        Command whose Seq does not advance from the last ACCEPTED
 *              Command's (Heartbeat.CmdSeqEcho): (seq - last) mod 256 is 0
 *              or >= 128.  Commands that were rejected or superseded do not
 *              move the reference.  The check restarts (any Seq accepted) at
 *              boot, after a ClearFaults in FAULT or ESTOP (in IDLE or
 *              ACTIVE it changes nothing), and when no Command was accepted
 *              for watchdog_s (a new session)
 *   overrun    frames taken undecoded after FW_RX_HANDLE_MAX in one tick (at
 *              most FW_RX_DRAIN_MAX; an Estop among them is obeyed, not
 *              counted; the rest stay queued)
 * ESTOP is obeyed whatever its length: an Estop data frame (this node's id
 * or the broadcast id) of any DLC 0..8 (or a bogus DLC > 8) stops the motor
 * in that tick; a wrong length is also counted (dlc).  A malformed Estop is
 * still an Estop.  A remote frame with an Estop id is a request, not a
 * command: rejected (format), not obeyed.
 * Frames for other node ids are ignored and not counted; error frames are
 * the port's (fw_bus_status).
 *
 * INTERNAL ERRORS: every generated pack/unpack call is checked; one that
 * fails (never expected: fixed 8-byte buffers) is counted in
 * internal_errors (Counters.InternalErrors) and its frame is not sent / not
 * obeyed.
 */
#ifndef SPARKY_FW_CORE_H
#define SPARKY_FW_CORE_H

#include <stdint.h>

#include <sparky/ctrl.h>
#include <sparky/sparky.h>

#include "fw_hw.h"
#include "fw_params.h"
#include "fw_store.h"

#ifdef __cplusplus
extern "C" {
#endif

#define FW_PROTOCOL_MAJOR 1
#define FW_PROTOCOL_MINOR 5
#define FW_VERSION_MAJOR 1
#define FW_VERSION_MINOR 5
#define FW_VERSION_PATCH 0

/** Frames fully handled per tick. */
#define FW_RX_HANDLE_MAX 16
/** Frames discarded (counted as overrun) per tick after the handled ones. */
#define FW_RX_DRAIN_MAX 64
/** Upper bound of send() calls per tick: one reply per handled frame, five
 *  fault events, Version and the boot ParamStoreReply, eight heartbeat-group
 *  and six telemetry frames, one reply-on-command TelemetryTorque, one
 *  DriveTorque. */
#define FW_TX_MAX_PER_TICK (FW_RX_HANDLE_MAX + 5 + 2 + 8 + 6 + 1 + 1)
/** Command candidates kept per tick (see 4b): evaluated newest first. */
#define FW_CMD_CANDIDATES 2

/** Command id = low 5 bits of the frame id. */
#define FW_NODE_SHIFT 5u
#define FW_CMD_MASK 0x1Fu
#define FW_NODE_MAX 63u
/** Frame id of command cmd_id (a *_FRAME_ID of sparky_can.h, node 1) for node. */
#define FW_FRAME_ID(node, frame_id_node1)                                                          \
  ((((uint32_t)(node)) << FW_NODE_SHIFT) | ((uint32_t)(frame_id_node1)&FW_CMD_MASK))

typedef enum fw_state {
  FW_STATE_BOOT = 0,
  FW_STATE_IDLE = 1,
  FW_STATE_ACTIVE = 2,
  FW_STATE_FAULT = 3,
  FW_STATE_ESTOP = 4
} fw_state;

typedef enum fw_control_mode {
  FW_MODE_IDLE = 0,
  FW_MODE_TORQUE = 1,
  FW_MODE_ACCEL = 2,
  FW_MODE_VELOCITY = 3 /**< closed loop: the node balances with sparky_ctrl_step() on its
                            sensors and drives at the setpoint's velocity, or runs the push
                            scenario (cfg.ctrl_scenario; COMMANDS) */
} fw_control_mode;

/** Fault codes (Fault.Code); latched fault bit = 1 << (code - 1). */
typedef enum fw_fault {
  FW_FAULT_NONE = 0,
  FW_FAULT_WATCHDOG =
      1, /**< no valid Command for watchdog_s while ACTIVE; detail: ms since the last */
  FW_FAULT_PARAMS = 2,  /**< parameter set invalid at boot; detail: fw_model_check() bits
                              (sparky_params_check() bits, FW_MODEL_TMAX_BIT when T_max
                              > FW_TORQUE_MAX_NM), or 0x80000000 when the controller config
                              is invalid */
  FW_FAULT_BUS_OFF = 3, /**< the CAN controller went bus-off / the link went down; detail: count */
  FW_FAULT_NUMERIC =
      4,               /**< the library flagged an invalid evaluation while ACTIVE; detail: flags */
  FW_FAULT_SENSOR = 5, /**< sensors_required and a sensor part not fresh while ACTIVE;
                             detail: FW_SENSOR_DETAIL_* bits | age in ticks << 16 */
  FW_FAULT_COUNT = 6
} fw_fault;

/** Fault.Detail of FW_FAULT_SENSOR: why (bits 0-5) and how old (bits 16-31, whole periods:
 *  the age in tick periods of the older part that is not fresh, saturated at
 *  65535, which also means "never received"). */
enum {
  FW_SENSOR_DETAIL_IMU_STALE = 1u << 0,     /**< no fresh IMU sample (stale or none yet) */
  FW_SENSOR_DETAIL_WHEEL_STALE = 1u << 1,   /**< no fresh wheel sample (stale or none yet) */
  FW_SENSOR_DETAIL_IMU_INVALID = 1u << 2,   /**< an IMU sample of this tick was rejected */
  FW_SENSOR_DETAIL_WHEEL_INVALID = 1u << 3, /**< a wheel sample of this tick was rejected */
  FW_SENSOR_DETAIL_NOT_FITTED = 1u << 4,    /**< the board's table says no sensor fitted */
  FW_SENSOR_DETAIL_NEVER = 1u << 5          /**< a part never had a valid sample since boot */
};

/** Rejected-frame classes (index into fw_core.rejects). */
typedef enum fw_reject {
  FW_REJ_DLC = 0,
  FW_REJ_UNKNOWN_ID,
  FW_REJ_FORMAT,
  FW_REJ_NOT_FINITE,
  FW_REJ_RANGE,
  FW_REJ_STATE,
  FW_REJ_SEQ,
  FW_REJ_OVERRUN,
  FW_REJ_COUNT
} fw_reject;

/** LimiterBits value when no torque is feasible. */
#define FW_LIMIT_INFEASIBLE SPARKY_FLAG_INFEASIBLE

/** The setpoint in force. */
typedef struct fw_command {
  uint8_t mode;         /**< fw_control_mode */
  uint8_t contact_mode; /**< sparky_mode */
  int8_t dir;           /**< sparky_direction as sent */
  uint8_t seq;
  sparky_real setpoint; /**< N*m (torque) or m/s^2 (accel) */
  sparky_real theta_rad, phi_rad;
} fw_command;

/** Result of evaluating a setpoint. */
typedef struct fw_eval {
  sparky_real torque_req_Nm; /**< before clamping */
  sparky_real torque_Nm;     /**< after clamping */
  uint32_t limiter_bits;     /**< constraint bits that clamp (0: none) */
  uint32_t flags;            /**< invalid flags of the evaluation (0 if usable) */
  sparky_direction dir;      /**< direction used */
  sparky_torque_interval range;
  /** The one linearisation of the tick (sparky_model_linearize() at the
   *  setpoint's theta, phi, direction dir and contact mode): range, the
   *  inverse and the forward solution are all read off it, so the forward
   *  solution at a clamped torque is exactly on the range's end (never
   *  flagged by rounding). */
  sparky_linear lin;
} fw_eval;

/** Firmware identity for the Version frame. */
typedef struct fw_identity {
  uint32_t build_id; /**< 24 bits of the source revision, 0 if unknown */
} fw_identity;

/** The controller's whole state (owned by the port; no other state exists).
 *  Fields are grouped by size (64-bit, structs, 32-bit, 8-bit) to keep the
 *  padding small. */
typedef struct fw_core {
  /* time */
  uint64_t now_us;                  /**< clock at this tick */
  uint64_t boot_us;                 /**< clock at the first tick */
  uint64_t last_now_us;             /**< clock at the previous tick */
  uint64_t last_cmd_us;             /**< time of the last accepted Command */
  uint64_t next_hb_us, next_tlm_us; /**< due times on the node's clock */
  uint64_t ticks;                   /**< ticks run */

  /* configuration and model */
  fw_hw hw;
  fw_config cfg;
  sparky_params params; /**< the parameters in force (ParamGet reads them) */
  /** params checked once (sparky_model_init()): what every evaluation
   *  uses.  Re-initialised whenever params change (fw_core_init, the first
   *  tick, every accepted ParamSet); code that writes params directly must
   *  call fw_core_params_changed(). */
  sparky_model model;
  fw_identity ident;

  /* setpoint and output */
  fw_command cmd;                     /**< the setpoint in force */
  fw_command cand[FW_CMD_CANDIDATES]; /**< this tick's newest Commands that passed the frame
                                            checks, oldest first (n_cand of them) */
  fw_eval out;              /**< the last evaluation (fw_core_evaluate() of out_cmd on model,
                              bit for bit); after control() always that of cmd */
  fw_command out_cmd;       /**< the setpoint out was evaluated for (valid while out_cached) */
  sparky_state st;          /**< forward solution (sparky_linear_evaluate() on out.lin at
                              st_torque_Nm; valid while st_cached): read it through
                              fw_core_forward(), which computes it when needed */
  sparky_real st_torque_Nm; /**< the torque st was evaluated at */
  sparky_real torque_Nm;    /**< torque given to set_torque() this tick */
  fw_state state;
  fw_bus_status bus;

  /* counters and periods (every counter but frames_handled saturates at 2^32 - 1) */
  uint32_t rejects[FW_REJ_COUNT];        /**< frames rejected, by fw_reject reason */
  uint32_t tx_failures;                  /**< frames not sent: over FW_TX_MAX_PER_TICK in a tick,
                                             or refused by hw.send (BusHealth.TxFailures) */
  uint32_t frames_handled;               /**< received standard data frames addressed to this
                                             node or broadcast (Estops included), rejected
                                             later or not; not other nodes' traffic, extended
                                             or remote frames, or the drained ones; modulo
                                             2^32, for deltas (not sent on the bus) */
  uint32_t commands_superseded;          /**< Commands replaced by a later one in the same tick */
  uint32_t internal_errors;              /**< failed generated pack/unpack calls */
  uint32_t evaluations;                  /**< setpoint evaluations since fw_core_init() (a new
                                             setpoint or model), for diagnostics and the cycle
                                             report */
  uint32_t linearizations;               /**< those that linearised (a new model, theta, phi,
                                             contact mode or direction used: the expensive part
                                             of a tick); the others only ran the inverse and the
                                             clamp on the kept linearisation and range */
  uint32_t push_plans;                   /**< push plans computed (the lean band's search:
                                             configure_push), for the cycle report */
  fw_tick_report port;                   /**< the port's last fw_core_port_report() (0s if none) */
  fw_flash flash;                        /**< the parameter store (valid while have_store) */
  fw_sensor_hw sens_hw;                  /**< the board's sensors (valid while have_sens_hw) */
  fw_sensors sens;                       /**< the last valid sample of each part */
  uint32_t sens_max_age_us;              /**< cfg.sensor_max_age_ticks tick periods */
  fw_store_info store;                   /**< the last load / save (fw_core_attach_store) */
  uint32_t hb_period_us, tlm_period_us;  /**< tlm 0: off */
  uint32_t wd_limit_us;                  /**< watchdog_s in us */
  uint32_t uptime_ms, uptime_rem_us;     /**< uptime since boot (ms wraps after 49 days) */
  uint32_t dt_us;                        /**< time since the previous tick (saturated) */
  uint32_t tick_cycles, tick_cycles_max; /**< fw_core_tick() duration, hw.cycles units */
  uint32_t tx_this_tick;
  uint16_t per_count[FW_PER_COUNT]; /**< groups since each periodic message went out,
                                             modulo its divider (periodic_due) */

  /* flags and 8-bit counters */
  uint8_t fault_bits; /**< latched faults */
  uint8_t n_cand;     /**< candidates in cand[] */
  /** An evaluation is a pure function of (model, setpoint) and the forward
   *  solution of (out.lin, torque), so they are reused while neither
   *  changed: a tick without a new Command or parameter runs no library
   *  code (the forward solution is computed only when Telemetry needs it);
   *  and a new setpoint at out's configuration (theta, phi, contact mode,
   *  direction used) keeps out.lin and out.range, functions of the model and
   *  the configuration only.  out_cached is cleared whenever model is replaced
   *  (fw_core_params_changed(), an accepted ParamSet of a model parameter). */
  uint8_t out_cached; /**< out is the evaluation of out_cmd on the current model */
  uint8_t st_cached;  /**< st is the forward solution on out.lin at st_torque_Nm */
  uint8_t have_seq;   /**< a Command was accepted in the current session */
  uint8_t wd_expired; /**< the watchdog has expired since the last accepted Command */
  uint8_t ramping;    /**< controlled stop in progress */
  uint8_t reply_due;  /**< send TelemetryTorque at the end of this tick */
  uint8_t tlm_waited; /**< telemetry waited in the previous tick (periodic) */
  uint8_t hb_seq, tlm_seq, fault_seq;
  uint8_t bus_off_prev;
  uint8_t have_store;   /**< fw_core_attach_store() was called with a flash */
  uint8_t div_all_one;  /**< every cfg.div is 1 (the default): the groups send every frame
                              without consulting per_count (set by each change of cfg) */
  uint8_t have_sens_hw; /**< fw_core_attach_sensors() was called with a table */
  uint8_t sens_on;      /**< the sensor steps run: a board attached, a sensor frame seen,
                             or sensors_required set (once set, for good) */
  uint8_t sens_board;   /**< the board is the sensor source (its last read() was fitted) */
  uint8_t sens_have;    /**< FW_SENSOR_* parts with a valid sample since boot */
  uint8_t sens_bad;     /**< FW_SENSOR_* parts with a sample rejected in this tick */
  uint8_t sens_fresh;   /**< FW_SENSOR_* parts fresh in this tick (step 5b) */
  uint8_t ctrl_ok;      /**< the gains in cfg are valid (velocity mode allowed) */
  uint8_t balancing;    /**< the watchdog's balanced stop is running (state FAULT) */
  uint8_t push_ok;      /**< cfg.ctrl_scenario is push and its plan is valid (push_plan) */

  /* closed loop (velocity mode) */
  sparky_ctrl_config ctrl_cfg;     /**< from the model and cfg's gains (fw_core_params_changed) */
  sparky_ctrl_state ctrl;          /**< the controller's memory */
  sparky_ctrl_output ctrl_out;     /**< its last output (telemetry: requested torque, limiter) */
  sparky_ctrl_push_plan push_plan; /**< push scenario: the plan (sparky_ctrl_push_plan_init() of
                                        params and cfg, when they change: not in the tick) */
  sparky_ctrl_push_state push;     /**< push scenario: the supervisor's memory */
} fw_core;

/** Prepare the core: state BOOT, torque 0, counters 0.  hw functions send,
 *  receive, now_us and set_torque must be non-NULL.  cfg and params are
 *  copied (params: usually SPARKY_PARAMS_DEFAULT_INIT from
 *  firmware/params/sparky_params_default.h); they are validated in the first
 *  tick.  Returns 0, or -1 if a required pointer is NULL. */
int fw_core_init(fw_core *c, const fw_hw *hw, const fw_config *cfg, const sparky_params *params,
                 const fw_identity *ident);

/** Default controller settings for node_id at tick_hz: watchdog 0.1 s, zero
 *  torque on timeout, ramp 100 N*m/s, telemetry 100 Hz (capped at tick_hz),
 *  heartbeat 10 Hz (capped at tick_hz), no reply on command. */
fw_config fw_config_default(uint8_t node_id, uint32_t tick_hz);

/** One control tick (see the file comment). */
void fw_core_tick(fw_core *c);

/** The forward solution at the torque applied in the last tick (c->torque_Nm),
 *  on the linearisation of the setpoint in force: what Telemetry reports
 *  (predicted acceleration, forces, margins, flags in ->flags).  Computed on
 *  the first call after the torque or the setpoint changed, then kept: the
 *  tick itself does not compute it.  Call between ticks from the tick's
 *  context (before the first tick: the boot setpoint at torque 0).  Never
 *  NULL for a non-NULL c. */
const sparky_state *fw_core_forward(fw_core *c);

/** The port's tick statistics (fw_hw.h, fw_tick_report): copied, sent in the
 *  next heartbeat group (TickStats.PortTickCyclesMax, Counters.MissedTicks).
 *  Optional; call between ticks from the tick's context.  NULL r: ignored. */
void fw_core_port_report(fw_core *c, const fw_tick_report *r);

/** Give the core the port's parameter store (fw_store.h) and what the port's
 *  fw_store_load() found at boot (params and cfg given to fw_core_init()
 *  are its result).  Optional; call after fw_core_init(), before the first
 *  tick.  Then ParamSave / ParamErase work (else they are answered
 *  no_store), and the first tick sends a ParamStoreReply (Op = boot) after
 *  Version.  NULL flash: ignored. */
void fw_core_attach_store(fw_core *c, const fw_flash *flash, const fw_store_info *loaded);

/** Give the core the board's sensors (fw_sensor_hw, fw_hw.h).  Optional
 *  (without it the sensors come from the bus); call after fw_core_init(),
 *  before the first tick.  NULL s or s->read: ignored. */
void fw_core_attach_sensors(fw_core *c, const fw_sensor_hw *s);

/** The last valid sample of each sensor part (what a controller uses) and,
 *  in *fresh (may be NULL), the FW_SENSOR_* bits of the parts fresh in the
 *  last tick.  A part never received reads 0 and is not fresh. */
const fw_sensors *fw_core_sensors(const fw_core *c, unsigned *fresh);

/** Evaluate a setpoint on a checked model (usually &c->model; pure, used by
 *  the tick and by tests): one sparky_model_linearize() into out->lin, then
 *  sparky_linear_torque_range() and, in accel mode, sparky_linear_inverse()
 *  on it, and the clamp.  The tick gives the same result more cheaply for a
 *  setpoint at the configuration of the kept evaluation (fw_core.linearizations). */
void fw_core_evaluate(const sparky_model *m, const fw_command *cmd, fw_eval *out);

/** Re-check c->params into c->model (sparky_model_init()).  The core does it
 *  itself whenever it changes the parameters; call it after writing
 *  c->params directly (tests).  Not for the hot path (a few hundred
 *  instructions). */
void fw_core_params_changed(fw_core *c);

#ifdef __cplusplus
}
#endif

#endif
