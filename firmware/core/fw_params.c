/*
 * fw_params.c - parameter table, read and write with validation.
 */
#include "fw_params.h"

#include "fw_hw.h"

#include <stddef.h>
#include <string.h>

_Static_assert(FW_PARAM_SENSORS_REQUIRED == FW_PARAM_DIV_FIRST + FW_PER_COUNT,
               "sensors_required follows the last rate divider");

#define VMAX 1e6f /* SPARKY_VALUE_MAX as a float constant */

const fw_param_desc fw_param_table[FW_PARAM_COUNT] = {
    {"m1", "kg", -VMAX, VMAX, FW_PARAM_M1, 0, 0},
    {"m2", "kg", -VMAX, VMAX, FW_PARAM_M2, 0, 0},
    {"M", "kg", -VMAX, VMAX, FW_PARAM_M, 0, 0},
    {"r1", "m", -VMAX, VMAX, FW_PARAM_R1, 0, 0},
    {"r2", "m", -VMAX, VMAX, FW_PARAM_R2, 0, 0},
    {"l2", "m", -VMAX, VMAX, FW_PARAM_L2, 0, 0},
    {"mu3", "", -VMAX, VMAX, FW_PARAM_MU3, 0, 0},
    {"g", "m/s^2", -VMAX, VMAX, FW_PARAM_G, 0, 0},
    {"e_x", "m", -VMAX, VMAX, FW_PARAM_E_X, 0, 0},
    {"e_y", "m", -VMAX, VMAX, FW_PARAM_E_Y, 0, 0},
    {"l_L", "m", -VMAX, VMAX, FW_PARAM_L_L, 0, 0},
    {"mu_w", "", -VMAX, VMAX, FW_PARAM_MU_W, 0, 0},
    {"mu_L", "", -VMAX, VMAX, FW_PARAM_MU_L, 0, 0},
    {"T_max", "Nm", -VMAX, FW_TORQUE_MAX_NM_F, FW_PARAM_T_MAX, 0, 0},
    {"eq6_inertia", "", -VMAX, VMAX, FW_PARAM_EQ6_INERTIA, 0, 1},
    {"watchdog_s", "s", 0.001f, 60.0f, FW_PARAM_WATCHDOG_S, 0, 0},
    {"timeout_action", "", 0.0f, 1.0f, FW_PARAM_TIMEOUT_ACTION, 0, 1},
    {"stop_ramp_Nmps", "Nm/s", 0.001f, 1e5f, FW_PARAM_STOP_RAMP, 0, 0},
    {"telemetry_hz", "Hz", 0.0f, 10000.0f, FW_PARAM_TELEMETRY_HZ, 0, 0},
    {"heartbeat_hz", "Hz", 0.1f, 10000.0f, FW_PARAM_HEARTBEAT_HZ, 0, 0},
    {"reply_on_command", "", 0.0f, 1.0f, FW_PARAM_REPLY_ON_COMMAND, 0, 1},
    {"tick_hz", "Hz", 1.0f, 10000.0f, FW_PARAM_TICK_HZ, 1, 1},
    {"node_id", "", 1.0f, 63.0f, FW_PARAM_NODE_ID, 1, 1},
    {"boot_node_id", "", 0.0f, 63.0f, FW_PARAM_BOOT_NODE_ID, 0, 1},
#define DIV(name, k)                                                                               \
  { name, "", 0.0f, (float)FW_DIV_MAX, FW_PARAM_DIV_FIRST + (k), 0, 1 }
    DIV("div_telemetry_torque", FW_PER_TLM_TORQUE),
    DIV("div_telemetry_forces", FW_PER_TLM_FORCES),
    DIV("div_telemetry_margins_a", FW_PER_TLM_MARGINS_A),
    DIV("div_telemetry_margins_b", FW_PER_TLM_MARGINS_B),
    DIV("div_telemetry_range", FW_PER_TLM_RANGE),
    DIV("div_telemetry_status", FW_PER_TLM_STATUS),
    DIV("div_bus_health", FW_PER_HB_BUS_HEALTH),
    DIV("div_rejects", FW_PER_HB_REJECTS),
    DIV("div_reject_totals_a", FW_PER_HB_REJECT_TOTALS_A),
    DIV("div_reject_totals_b", FW_PER_HB_REJECT_TOTALS_B),
    DIV("div_timing", FW_PER_HB_TIMING),
    DIV("div_tick_stats", FW_PER_HB_TICK_STATS),
    DIV("div_counters", FW_PER_HB_COUNTERS),
#undef DIV
    {"sensors_required", "", 0.0f, 1.0f, FW_PARAM_SENSORS_REQUIRED, 0, 1},
    {"K_x", "N*m/m", -VMAX, VMAX, FW_PARAM_K_X, 0, 0},
    {"K_v", "N*m*s/m", -VMAX, VMAX, FW_PARAM_K_V, 0, 0},
    {"K_phi", "N*m/rad", -VMAX, VMAX, FW_PARAM_K_PHI, 0, 0},
    {"K_phi_dot", "N*m*s/rad", -VMAX, VMAX, FW_PARAM_K_PHI_DOT, 0, 0},
    {"ctrl_accel_max", "m/s^2", 0.01f, 10.0f, FW_PARAM_CTRL_ACCEL_MAX, 0, 0},
    {"ctrl_scenario", "", 0.0f, 1.0f, FW_PARAM_CTRL_SCENARIO, 0, 1},
    {"push_arm", "rad", 0.0f, 3.14f, FW_PARAM_PUSH_ARM, 0, 0},
    {"push_distance", "m", 0.1f, 10.0f, FW_PARAM_PUSH_DISTANCE, 0, 0},
};

/* Offsets of the model fields, indexed by id 0..14 (struct order). */
static const size_t model_offset[FW_PARAM_EQ6_INERTIA + 1] = {
    offsetof(sparky_params, m1_kg),       offsetof(sparky_params, m2_kg),
    offsetof(sparky_params, M_kg),        offsetof(sparky_params, r1_m),
    offsetof(sparky_params, r2_m),        offsetof(sparky_params, l2_m),
    offsetof(sparky_params, mu3),         offsetof(sparky_params, g_mps2),
    offsetof(sparky_params, e_x_m),       offsetof(sparky_params, e_y_m),
    offsetof(sparky_params, l_L_m),       offsetof(sparky_params, mu_w),
    offsetof(sparky_params, mu_L),        offsetof(sparky_params, T_max_Nm),
    offsetof(sparky_params, eq6_inertia),
};

static sparky_real *model_field(sparky_params *p, uint32_t id) {
  return (sparky_real *)(void *)((unsigned char *)p + model_offset[id]);
}

static sparky_real model_value(const sparky_params *p, uint32_t id) {
  return *(const sparky_real *)(const void *)((const unsigned char *)p + model_offset[id]);
}

/* The table holds the model ids 0..14 at their own index and the controller
 * ids 32..39 right after them: ParamGet/ParamSet find theirs in one look
 * (the search below takes a compare per entry before it).  The search
 * stays as the fallback, so an edit of the table
 * that breaks the layout costs time, never a wrong answer. */
#define CFG_FIRST_ID FW_PARAM_WATCHDOG_S
#define CFG_FIRST_INDEX (FW_PARAM_EQ6_INERTIA + 1u)

const fw_param_desc *fw_param_by_id(uint32_t id) {
  uint32_t k = id <= FW_PARAM_EQ6_INERTIA ? id : id - CFG_FIRST_ID + CFG_FIRST_INDEX;
  if ((id <= FW_PARAM_EQ6_INERTIA || id >= CFG_FIRST_ID) && k < FW_PARAM_COUNT &&
      fw_param_table[k].id == id) {
    return &fw_param_table[k];
  }
  for (unsigned i = 0; i < FW_PARAM_COUNT; ++i) {
    if (fw_param_table[i].id == id) {
      return &fw_param_table[i];
    }
  }
  return NULL;
}

const fw_param_desc *fw_param_by_name(const char *name) {
  if (name == NULL) {
    return NULL;
  }
  for (unsigned i = 0; i < FW_PARAM_COUNT; ++i) {
    if (strcmp(fw_param_table[i].name, name) == 0) {
      return &fw_param_table[i];
    }
  }
  return NULL;
}

fw_param_status fw_param_get(const sparky_params *p, const fw_config *cfg, uint32_t id,
                             float *value) {
  if (fw_param_by_id(id) == NULL) {
    *value = 0.0f;
    return FW_PARAM_UNKNOWN_ID;
  }
  if (id <= FW_PARAM_EQ6_INERTIA) {
    *value = (float)model_value(p, id);
    return FW_PARAM_OK;
  }
  if (id >= FW_PARAM_DIV_FIRST && id < FW_PARAM_SENSORS_REQUIRED) {
    *value = (float)cfg->div[id - FW_PARAM_DIV_FIRST];
    return FW_PARAM_OK;
  }
  switch (id) {
  case FW_PARAM_WATCHDOG_S: *value = (float)cfg->watchdog_s; break;
  case FW_PARAM_TIMEOUT_ACTION: *value = (float)cfg->timeout_action; break;
  case FW_PARAM_STOP_RAMP: *value = (float)cfg->stop_ramp_Nmps; break;
  case FW_PARAM_TELEMETRY_HZ: *value = (float)cfg->telemetry_hz; break;
  case FW_PARAM_HEARTBEAT_HZ: *value = (float)cfg->heartbeat_hz; break;
  case FW_PARAM_REPLY_ON_COMMAND: *value = (float)cfg->reply_on_command; break;
  case FW_PARAM_TICK_HZ: *value = (float)cfg->tick_hz; break;
  case FW_PARAM_BOOT_NODE_ID: *value = (float)cfg->boot_node_id; break;
  case FW_PARAM_SENSORS_REQUIRED: *value = (float)cfg->sensors_required; break;
  case FW_PARAM_K_X:
  case FW_PARAM_K_V:
  case FW_PARAM_K_PHI:
  case FW_PARAM_K_PHI_DOT: *value = (float)cfg->ctrl_K[id - FW_PARAM_K_X]; break;
  case FW_PARAM_CTRL_ACCEL_MAX: *value = (float)cfg->ctrl_accel_max_mps2; break;
  case FW_PARAM_CTRL_SCENARIO: *value = (float)cfg->ctrl_scenario; break;
  case FW_PARAM_PUSH_ARM: *value = (float)cfg->push_arm_rad; break;
  case FW_PARAM_PUSH_DISTANCE: *value = (float)cfg->push_distance_m; break;
  default: *value = (float)cfg->node_id; break; /* FW_PARAM_NODE_ID */
  }
  return FW_PARAM_OK;
}

static int is_finite_f(float v) { return v == v && v - v == 0.0f; }

/* Rate limits that depend on the tick rate: 0 (telemetry only) or >= 0.1 Hz
 * and no faster than the tick. */
static int rate_ok(sparky_real hz, uint32_t tick_hz, int allow_zero) {
  if (allow_zero && hz == (sparky_real)0.0) {
    return 1;
  }
  return hz >= (sparky_real)0.1 && hz <= (sparky_real)tick_hz;
}

int fw_param_is_model(uint32_t id) { return id <= FW_PARAM_EQ6_INERTIA; }

/* The candidate set with one model parameter changed, checked once: into
 * *model when the caller keeps one, else by sparky_params_check().  An
 * invalid candidate's model is replaced by *p's again (a model is a function
 * of its parameters: the same bits), so that the valid case, the one that
 * counts in a tick, copies no model (116 bytes: a memcpy call). */
static fw_param_status set_model_param(sparky_params *p, sparky_model *model, uint32_t id,
                                       float value, sparky_error *sparky_err) {
  sparky_params cand = *p;
  *model_field(&cand, id) = (sparky_real)value;
  sparky_error e;
  if (model != NULL) {
    e = sparky_params_first_error(sparky_model_init(model, &cand));
    if (e != SPARKY_OK) {
      (void)sparky_model_init(model, p);
    }
  } else {
    e = sparky_params_first_error(sparky_params_check(&cand)); /* = sparky_params_validate(&cand) */
  }
  if (e != SPARKY_OK) {
    *sparky_err = e;
    return FW_PARAM_INVALID;
  }
  *p = cand;
  return FW_PARAM_OK;
}

fw_param_status fw_param_set(sparky_params *p, fw_config *cfg, uint32_t id, float value,
                             sparky_error *sparky_err) {
  return fw_param_set_checked(p, cfg, NULL, id, value, sparky_err);
}

/* The id's own limits: known, writable, finite, within min/max, whole. */
static fw_param_status desc_check(uint32_t id, float value) {
  const fw_param_desc *d = fw_param_by_id(id);
  if (d == NULL) {
    return FW_PARAM_UNKNOWN_ID;
  }
  if (d->read_only) {
    return FW_PARAM_READ_ONLY;
  }
  if (!is_finite_f(value)) {
    return FW_PARAM_NOT_FINITE;
  }
  if (value < d->min || value > d->max || (d->integer && value != (float)(int32_t)value)) {
    return FW_PARAM_OUT_OF_RANGE;
  }
  return FW_PARAM_OK;
}

/* A controller setting's value as stored: real fields in real, the whole
 * numbers (dividers, flags, ids) in whole. */
typedef struct cfg_value {
  sparky_real real;
  uint16_t whole;
} cfg_value;

static cfg_value cfg_value_of(uint32_t id, float value) {
  const fw_param_desc *d = fw_param_by_id(id);
  cfg_value v = {(sparky_real)value, 0u};
  v.whole = d != NULL && d->integer ? (uint16_t)value : 0u;
  return v;
}

/* The field of a writable controller setting id: for restoring it exactly. */
static cfg_value read_cfg(const fw_config *cfg, uint32_t id) {
  cfg_value v = {(sparky_real)0.0f, 0u};
  if (id >= FW_PARAM_DIV_FIRST && id < FW_PARAM_SENSORS_REQUIRED) {
    v.whole = cfg->div[id - FW_PARAM_DIV_FIRST];
    return v;
  }
  switch (id) {
  case FW_PARAM_WATCHDOG_S: v.real = cfg->watchdog_s; break;
  case FW_PARAM_TIMEOUT_ACTION: v.whole = cfg->timeout_action; break;
  case FW_PARAM_STOP_RAMP: v.real = cfg->stop_ramp_Nmps; break;
  case FW_PARAM_TELEMETRY_HZ: v.real = cfg->telemetry_hz; break;
  case FW_PARAM_HEARTBEAT_HZ: v.real = cfg->heartbeat_hz; break;
  case FW_PARAM_BOOT_NODE_ID: v.whole = cfg->boot_node_id; break;
  case FW_PARAM_SENSORS_REQUIRED: v.whole = cfg->sensors_required; break;
  case FW_PARAM_K_X:
  case FW_PARAM_K_V:
  case FW_PARAM_K_PHI:
  case FW_PARAM_K_PHI_DOT: v.real = cfg->ctrl_K[id - FW_PARAM_K_X]; break;
  case FW_PARAM_CTRL_ACCEL_MAX: v.real = cfg->ctrl_accel_max_mps2; break;
  case FW_PARAM_CTRL_SCENARIO: v.whole = cfg->ctrl_scenario; break;
  case FW_PARAM_PUSH_ARM: v.real = cfg->push_arm_rad; break;
  case FW_PARAM_PUSH_DISTANCE: v.real = cfg->push_distance_m; break;
  default: v.whole = cfg->reply_on_command; break; /* FW_PARAM_REPLY_ON_COMMAND */
  }
  return v;
}

/* A writable controller setting (desc_check passed) into *cfg. */
static void write_cfg(fw_config *cfg, uint32_t id, cfg_value v) {
  if (id >= FW_PARAM_DIV_FIRST && id < FW_PARAM_SENSORS_REQUIRED) {
    cfg->div[id - FW_PARAM_DIV_FIRST] = v.whole;
    return;
  }
  switch (id) {
  case FW_PARAM_WATCHDOG_S: cfg->watchdog_s = v.real; break;
  case FW_PARAM_TIMEOUT_ACTION: cfg->timeout_action = (uint8_t)v.whole; break;
  case FW_PARAM_STOP_RAMP: cfg->stop_ramp_Nmps = v.real; break;
  case FW_PARAM_TELEMETRY_HZ: cfg->telemetry_hz = v.real; break;
  case FW_PARAM_HEARTBEAT_HZ: cfg->heartbeat_hz = v.real; break;
  case FW_PARAM_BOOT_NODE_ID: cfg->boot_node_id = (uint8_t)v.whole; break;
  case FW_PARAM_SENSORS_REQUIRED: cfg->sensors_required = (uint8_t)v.whole; break;
  case FW_PARAM_K_X:
  case FW_PARAM_K_V:
  case FW_PARAM_K_PHI:
  case FW_PARAM_K_PHI_DOT: cfg->ctrl_K[id - FW_PARAM_K_X] = v.real; break;
  case FW_PARAM_CTRL_ACCEL_MAX: cfg->ctrl_accel_max_mps2 = v.real; break;
  case FW_PARAM_CTRL_SCENARIO: cfg->ctrl_scenario = (uint8_t)v.whole; break;
  case FW_PARAM_PUSH_ARM: cfg->push_arm_rad = v.real; break;
  case FW_PARAM_PUSH_DISTANCE: cfg->push_distance_m = v.real; break;
  default: cfg->reply_on_command = (uint8_t)v.whole; break; /* FW_PARAM_REPLY_ON_COMMAND */
  }
}

fw_param_status fw_param_put(sparky_params *p, fw_config *cfg, uint32_t id, float value) {
  fw_param_status st = desc_check(id, value);
  if (st != FW_PARAM_OK) {
    return st;
  }
  if (fw_param_is_model(id)) {
    *model_field(p, id) = (sparky_real)value;
  } else {
    write_cfg(cfg, id, cfg_value_of(id, value));
  }
  return FW_PARAM_OK;
}

fw_param_status fw_param_set_checked(sparky_params *p, fw_config *cfg, sparky_model *model,
                                     uint32_t id, float value, sparky_error *sparky_err) {
  *sparky_err = SPARKY_OK;
  fw_param_status st = desc_check(id, value);
  if (st != FW_PARAM_OK) {
    return st;
  }
  if (fw_param_is_model(id)) {
    return set_model_param(p, model, id, value, sparky_err);
  }
  /* In place, the old value kept: a copy of the whole fw_config would be a
   * memcpy call on the MCU (outside the traced, fixed-cost code). */
  cfg_value old = read_cfg(cfg, id);
  write_cfg(cfg, id, cfg_value_of(id, value));
  if (fw_config_check(cfg) != 0) {
    write_cfg(cfg, id, old);
    return FW_PARAM_OUT_OF_RANGE;
  }
  return FW_PARAM_OK;
}

int fw_config_check(const fw_config *cfg) {
  int ok = cfg->node_id >= 1u && cfg->node_id <= 63u && cfg->tick_hz >= 1u &&
           cfg->tick_hz <= 10000u && cfg->watchdog_s >= (sparky_real)0.001 &&
           cfg->watchdog_s <= (sparky_real)60.0 && cfg->timeout_action <= 1u &&
           cfg->stop_ramp_Nmps >= (sparky_real)0.001 && cfg->stop_ramp_Nmps <= (sparky_real)1e5 &&
           rate_ok(cfg->telemetry_hz, cfg->tick_hz, 1) &&
           rate_ok(cfg->heartbeat_hz, cfg->tick_hz, 0) && cfg->reply_on_command <= 1u &&
           cfg->boot_node_id <= 63u && cfg->sensors_required <= 1u &&
           cfg->ctrl_accel_max_mps2 >= (sparky_real)0.01f &&
           cfg->ctrl_accel_max_mps2 <= (sparky_real)10.0f && cfg->sensor_max_age_ticks >= 1u &&
           cfg->sensor_max_age_ticks <= FW_SENSOR_MAX_AGE_TICKS_MAX && cfg->ctrl_scenario <= 1u &&
           cfg->push_arm_rad >= (sparky_real)0.0f && cfg->push_arm_rad <= (sparky_real)3.14f &&
           cfg->push_distance_m >= (sparky_real)0.1f && cfg->push_distance_m <= (sparky_real)10.0f;
  for (unsigned k = 0; k < 4u; ++k) {
    ok = ok && cfg->ctrl_K[k] >= (sparky_real)-VMAX && cfg->ctrl_K[k] <= (sparky_real)VMAX;
  }
  for (unsigned k = 0; k < FW_PER_COUNT; ++k) {
    ok = ok && cfg->div[k] <= FW_DIV_MAX;
  }
  return ok ? 0 : -1;
}

uint32_t fw_model_check(const sparky_params *p) {
  return fw_model_check_bits(p, sparky_params_check(p));
}

uint32_t fw_model_check_bits(const sparky_params *p, uint32_t check_bits) {
  uint32_t bits = check_bits;
  if (!(p->T_max_Nm <= (sparky_real)FW_TORQUE_MAX_NM_F)) {
    bits |= FW_MODEL_TMAX_BIT;
  }
  return bits;
}
