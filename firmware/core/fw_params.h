/*
 * fw_params.h - the parameter table of the motor controller: ids, names,
 * units, limits, read and write with validation.
 *
 * Every model parameter (struct sparky_params) and every controller limit is
 * reachable over CAN by a numeric id (ParamSet / ParamGet / ParamReply) and by
 * name in the host tools (`sparky-dyn can param get --name T_max`).  This
 * table is the one place the mapping lives; the host tools link it.
 *
 * Ids (stable; docs/protocol.md lists them):
 *   0..14   model parameters, in struct sparky_params order; names are the
 *           keys of data/sparky.params (m1 m2 M r1 r2 l2 mu3 g e_x e_y l_L
 *           mu_w mu_L T_max eq6_inertia).  A write replaces the field in a
 *           candidate copy, which must pass sparky_params_validate(), and
 *           also the protocol's own limits (T_max <= FW_TORQUE_MAX_NM, the
 *           largest torque a frame can carry).
 *   32..    controller settings (fw_config): see fw_param_table[]; 41..53
 *           the periodic messages' rate dividers (fw_periodic); 54
 *           sensors_required; 55..58 the closed-loop gains K_x K_v K_phi
 *           K_phi_dot (the keys of the gains file `sparky-dyn gains` writes),
 *           59 ctrl_accel_max (the velocity ramp of the closed loop);
 *           60 ctrl_scenario (what closed-loop mode runs: 0 drive, 1 the
 *           push scenario), 61 push_arm, 62 push_distance (its plan).
 * Values are floats on the wire (IEEE float32).  No heap, no stdio.
 */
#ifndef SPARKY_FW_PARAMS_H
#define SPARKY_FW_PARAMS_H

#include <stdint.h>

#include <sparky/sparky.h>

#ifdef __cplusplus
extern "C" {
#endif

/** Largest |torque| a frame carries (TorqueSetpoint, TelemetryTorque): T_max
 *  may not exceed it. */
#define FW_TORQUE_MAX_NM 300.0
/** The same as a float constant (the core computes in float on the MCU). */
#define FW_TORQUE_MAX_NM_F 300.0f

/** What the controller does when the watchdog expires in ACTIVE. */
typedef enum fw_timeout_action {
  FW_TIMEOUT_ZERO = 0, /**< torque 0 in the tick that detects the timeout */
  FW_TIMEOUT_RAMP = 1  /**< controlled stop: torque ramps linearly to 0 at
                            stop_ramp_Nmps, starting in that tick */
} fw_timeout_action;

/** The periodic messages beside Heartbeat, each with a rate divider
 *  (parameters FW_PARAM_DIV_FIRST + index): the message goes out in every
 *  N-th group of its kind, the first group included (N = its divider,
 *  1 = every group, 0 = never).  Order: the telemetry group, then the
 *  heartbeat group, as sent. */
typedef enum fw_periodic {
  FW_PER_TLM_TORQUE = 0,
  FW_PER_TLM_FORCES,
  FW_PER_TLM_MARGINS_A,
  FW_PER_TLM_MARGINS_B,
  FW_PER_TLM_RANGE,
  FW_PER_TLM_STATUS,
  FW_PER_HB_BUS_HEALTH,
  FW_PER_HB_REJECTS,
  FW_PER_HB_REJECT_TOTALS_A,
  FW_PER_HB_REJECT_TOTALS_B,
  FW_PER_HB_TIMING,
  FW_PER_HB_TICK_STATS,
  FW_PER_HB_COUNTERS,
  FW_PER_COUNT
} fw_periodic;
/** Largest rate divider. */
#define FW_DIV_MAX 1000u

/** Controller settings (runtime-changeable ones have a parameter id). */
typedef struct fw_config {
  uint8_t node_id;                 /**< 1..63 (read-only at run time) */
  uint32_t tick_hz;                /**< control rate, 1..10000 Hz (read-only at run time) */
  sparky_real watchdog_s;          /**< time without a valid Command before the
                                     timeout action, [0.001, 60] s */
  uint8_t timeout_action;          /**< fw_timeout_action */
  sparky_real stop_ramp_Nmps;      /**< ramp rate of the controlled stop, (0, 1e5] N*m/s */
  sparky_real telemetry_hz;        /**< telemetry rate, 0 (off) or [0.1, tick_hz] Hz */
  sparky_real heartbeat_hz;        /**< heartbeat rate, [0.1, tick_hz] Hz */
  uint8_t reply_on_command;        /**< 1: also send TelemetryTorque in the tick of each
                                     accepted Command (round-trip replies) */
  uint8_t boot_node_id;            /**< node id for the next boot once saved (ParamSave):
                                     0 = the port's own (--node, FW_NODE_ID), else 1..63;
                                     never changes node_id at run time */
  uint16_t div[FW_PER_COUNT];      /**< rate dividers of the periodic messages (fw_periodic),
                                     0 (off) .. FW_DIV_MAX; 1 by default */
  uint8_t sensors_required;        /**< 1: the node needs fresh, valid sensor samples (fw_sensors,
                                     fw_hw.h) while ACTIVE, faults (FW_FAULT_SENSOR) without
                                     them, and sends DriveTorque every tick; 0 (default): the
                                     sensors are only reported */
  sparky_real ctrl_K[4];           /**< closed-loop gains (sparky_ctrl_config.K): K_x N*m/m, K_v
                                     N*m*s/m, K_phi N*m/rad, K_phi_dot N*m*s/rad, each within
                                     +-1e6; 0 by default (no gains: velocity mode refused) */
  sparky_real ctrl_accel_max_mps2; /**< the closed loop's velocity ramp, [0.01, 10] m/s^2
                                     (default 0.5, sparky_ctrl_config_init()'s) */
  uint16_t sensor_max_age_ticks;   /**< a sensor part older than this many tick periods is
                                     stale, 1..FW_SENSOR_MAX_AGE_TICKS_MAX (default
                                     FW_SENSOR_MAX_AGE_TICKS); the port's setting (sparky-fw
                                     --sensor-max-age-ticks), not a parameter: never saved */
  uint8_t ctrl_scenario;           /**< what closed-loop mode runs (fw_ctrl_scenario; default
                                     FW_SCENARIO_DRIVE) */
  sparky_real push_arm_rad;        /**< push: the arm's theta - phi, held by its joints,
                                     [0, 3.14] rad (default 1.0) */
  sparky_real push_distance_m;     /**< push: the box's planned distance, [0.1, 10] m
                                     (default 1.0) */
} fw_config;

/** What closed-loop mode (a Command with Mode = 3) runs. */
typedef enum fw_ctrl_scenario {
  FW_SCENARIO_DRIVE = 0, /**< drive at the Command's velocity (sparky_ctrl_step()) */
  FW_SCENARIO_PUSH = 1   /**< the push scenario (sparky_ctrl_push_step()): approach, push
                              push_distance_m, release, back away, balance; the velocity
                              set point is not used */
} fw_ctrl_scenario;

/** Parameter ids. */
enum {
  FW_PARAM_M1 = 0,
  FW_PARAM_M2,
  FW_PARAM_M,
  FW_PARAM_R1,
  FW_PARAM_R2,
  FW_PARAM_L2,
  FW_PARAM_MU3,
  FW_PARAM_G,
  FW_PARAM_E_X,
  FW_PARAM_E_Y,
  FW_PARAM_L_L,
  FW_PARAM_MU_W,
  FW_PARAM_MU_L,
  FW_PARAM_T_MAX,
  FW_PARAM_EQ6_INERTIA, /* 14 */
  FW_PARAM_WATCHDOG_S = 32,
  FW_PARAM_TIMEOUT_ACTION = 33,
  FW_PARAM_STOP_RAMP = 34,
  FW_PARAM_TELEMETRY_HZ = 35,
  FW_PARAM_HEARTBEAT_HZ = 36,
  FW_PARAM_REPLY_ON_COMMAND = 37,
  FW_PARAM_TICK_HZ = 38, /* read-only */
  FW_PARAM_NODE_ID = 39, /* read-only */
  FW_PARAM_BOOT_NODE_ID = 40,
  FW_PARAM_DIV_FIRST = 41,        /* 41..53: the rate dividers, in fw_periodic order */
  FW_PARAM_SENSORS_REQUIRED = 54, /* right after the dividers (fw_params.c asserts it) */
  FW_PARAM_K_X = 55,              /* 55..58: the closed-loop gains, the gains file's keys */
  FW_PARAM_K_V = 56,
  FW_PARAM_K_PHI = 57,
  FW_PARAM_K_PHI_DOT = 58,
  FW_PARAM_CTRL_ACCEL_MAX = 59,
  FW_PARAM_CTRL_SCENARIO = 60, /* fw_ctrl_scenario */
  FW_PARAM_PUSH_ARM = 61,
  FW_PARAM_PUSH_DISTANCE = 62
};

/** ParamReply status codes (ParamReply.Status). */
typedef enum fw_param_status {
  FW_PARAM_OK = 0,
  FW_PARAM_UNKNOWN_ID = 1,   /**< no parameter has this id */
  FW_PARAM_NOT_FINITE = 2,   /**< the value is NaN or infinite */
  FW_PARAM_OUT_OF_RANGE = 3, /**< outside the controller's own limit for this id */
  FW_PARAM_INVALID = 4,      /**< the model would fail sparky_params_validate();
                                 ParamReply.Error is the sparky_error code */
  FW_PARAM_WRONG_STATE = 5,  /**< writes are refused while ACTIVE */
  FW_PARAM_READ_ONLY = 6     /**< the id cannot be written */
} fw_param_status;

/** Description of one parameter. */
typedef struct fw_param_desc {
  const char *name; /**< key (data/sparky.params key for model parameters) */
  const char *unit; /**< SI unit, "" when dimensionless */
  float min, max;   /**< the controller's own limits (model parameters:
                          +-SPARKY_VALUE_MAX; the library validates the rest);
                          float so that the MCU needs no double arithmetic */
  uint8_t id;
  uint8_t read_only;
  uint8_t integer; /**< 1 when only whole numbers are meaningful */
} fw_param_desc;

/** The table, terminated by FW_PARAM_COUNT entries. */
#define FW_PARAM_COUNT (33 + FW_PER_COUNT)
extern const fw_param_desc fw_param_table[FW_PARAM_COUNT];

/** Descriptor by id, NULL if unknown. */
const fw_param_desc *fw_param_by_id(uint32_t id);
/** Descriptor by name (exact match), NULL if unknown. */
const fw_param_desc *fw_param_by_name(const char *name);

/** Read parameter id into *value.  Returns FW_PARAM_OK or FW_PARAM_UNKNOWN_ID. */
fw_param_status fw_param_get(const sparky_params *p, const fw_config *cfg, uint32_t id,
                             float *value);

/** Write parameter id.  On success the new value is in *p or *cfg; on any
 *  failure nothing changes and the status says why (*sparky_err is the
 *  library's code for FW_PARAM_INVALID, else SPARKY_OK).  The state check
 *  (WRONG_STATE) is the caller's. */
fw_param_status fw_param_set(sparky_params *p, fw_config *cfg, uint32_t id, float value,
                             sparky_error *sparky_err);

/** fw_param_set() for a caller that keeps a sparky_model of *p (the core):
 *  a model parameter's candidate set is checked once, by sparky_model_init()
 *  into *model, where fw_param_set() followed by sparky_model_init() checks
 *  it twice (docs/mcu-costs.md gives a check's cost: sparky_model_init).
 *  *model must be the model of *p on entry; it is the model of the new *p
 *  on FW_PARAM_OK, and the same as on entry (bit for bit) after any failure
 *  or for a controller parameter, which it does not depend on.  Returns the
 *  same statuses and *sparky_err as fw_param_set(). */
fw_param_status fw_param_set_checked(sparky_params *p, fw_config *cfg, sparky_model *model,
                                     uint32_t id, float value, sparky_error *sparky_err);

/** Write parameter id as a load from flash does: the id's own limits
 *  (known, writable, finite, min/max, whole number) but not the checks of
 *  the whole set, which the caller makes once after the last write
 *  (fw_model_check, fw_config_check).  Returns FW_PARAM_OK or why not
 *  (nothing changes then). */
fw_param_status fw_param_put(sparky_params *p, fw_config *cfg, uint32_t id, float value);

/** 1 if id names a model parameter (one of sparky_params), 0 otherwise. */
int fw_param_is_model(uint32_t id);

/** Bit of fw_model_check(): T_max above FW_TORQUE_MAX_NM (or not a number). */
#define FW_MODEL_TMAX_BIT 0x40000000u

/** The firmware's check of a whole model: sparky_params_check() bits, plus
 *  FW_MODEL_TMAX_BIT when T_max exceeds what a frame can carry; 0 if valid.
 *  Used at boot and by ClearFaults (ParamSet applies the same limits). */
uint32_t fw_model_check(const sparky_params *p);

/** fw_model_check() from the bits sparky_params_check() (or
 *  sparky_model_init()) already returned for p: for a caller that must not
 *  check the set twice. */
uint32_t fw_model_check_bits(const sparky_params *p, uint32_t check_bits);

/** Check a whole configuration (used at boot): 0 if valid. */
int fw_config_check(const fw_config *cfg);

#ifdef __cplusplus
}
#endif

#endif
