/*
 * fw_core.c - the motor controller's tick: frames in, torque out, frames out.
 * See fw_core.h for the state machine, the timing and the rejection rules.
 */
#include "fw_core.h"

#include <math.h>
#include <stddef.h>
#include <string.h>

#include "fw_encode.h"
#include "sparky_can.h"

#define R(x) ((sparky_real)(x))

/* Physical ranges of the telemetry signals (data/sparky.dbc).  Values are
 * saturated to these before encoding; tests/firmware checks that they agree
 * with the generated *_is_in_phys_range() functions.  Encoded with
 * fw_encode.h (the generated *_encode()'s raw values exactly, without its
 * division and roundf call). */
#define TORQUE_LIM 300.0f
#define ACCEL_LIM 30.0f
#define FORCE_LIM 3000.0f
#define MOMENT_LIM 300.0f

/* Messages are zeroed with memset rather than the generated *_init(), whose
 * only failure (a NULL pointer) cannot happen here: no unchecked call. */

/* ------------------------------------------------------------------------ */
/* Small helpers                                                            */
/* ------------------------------------------------------------------------ */

/* Saturate to [-lim, lim]; NaN becomes 0 (never passed off as a value).
 * The usual case (a value in range) first, in one compare: NaN fails it. */
static float sat(sparky_real x, float lim) {
  float f = (float)x;
  if (fabsf(f) <= lim) {
    return f;
  }
  if (!(f == f)) {
    return 0.0f;
  }
  return f > 0.0f ? lim : -lim;
}

static uint16_t sat_u16(uint32_t x) { return x > 0xFFFFu ? (uint16_t)0xFFFFu : (uint16_t)x; }
/* The low 8 bits, on purpose: the Rejects frame's modulo-256 counters (for
 * deltas); the whole counts travel saturated in RejectTotalsA/B. */
static uint8_t low8(uint32_t x) { return (uint8_t)(x & 0xFFu); }

/* +1, saturating: a counter never wraps back to a small number. */
static void count(uint32_t *n) {
  if (*n != 0xFFFFFFFFu) {
    ++*n;
  }
}

/* Raw value sent instead of a number that the library flagged invalid: the
 * minimum of every signed 16-bit telemetry signal, below each DBC range. */
#define RAW_INVALID ((int16_t)-32768)
static int16_t or_invalid(int valid, int16_t raw) {
  if (valid) {
    return raw;
  }
  return RAW_INVALID; /* an if, not ?: (which would promote both to int) */
}

/* packed: the generated pack function's result (8 on success).  A failed
 * pack is an internal error: counted, nothing sent. */
static void send_frame(fw_core *c, uint32_t frame_id_node1, int packed, const uint8_t data[8]) {
  if (packed != 8) {
    count(&c->internal_errors);
    return;
  }
  fw_frame f;
  f.id = FW_FRAME_ID(c->cfg.node_id, frame_id_node1);
  f.dlc = 8;
  f.flags = 0;
  memcpy(f.data, data, 8);
  if (c->tx_this_tick >= FW_TX_MAX_PER_TICK) {
    count(&c->tx_failures);
    return;
  }
  c->tx_this_tick++;
  if (c->hw.send(c->hw.ctx, &f) != 0) {
    count(&c->tx_failures);
  }
}

/* Period of a rate in microseconds of the node's clock; 0 for "off".
 * 32-bit (rates >= 0.1 Hz: at most 1e7 us): a single VCVT on the MCU. */
static uint32_t period_us(sparky_real hz) {
  if (!(hz > R(0.0))) {
    return 0u;
  }
  sparky_real p = R(1.0e6) / hz + R(0.5);
  uint32_t n = p >= R(4.0e9) ? 4000000000u : (uint32_t)p;
  return n < 1u ? 1u : n;
}

static void update_periods(fw_core *c) {
  uint8_t all = 1u;
  for (unsigned k = 0; k < FW_PER_COUNT; ++k) {
    all = (uint8_t)(all && c->cfg.div[k] == 1u);
  }
  c->div_all_one = all;
  c->sens_on = (uint8_t)(c->sens_on | c->cfg.sensors_required);
  c->hb_period_us = period_us(c->cfg.heartbeat_hz);
  if (c->hb_period_us == 0u) {
    c->hb_period_us = 1000000u; /* heartbeat_hz >= 0.1 by fw_config_check */
  }
  /* tick_hz >= 1 by fw_config_check (boot() replaces a bad config first). */
  c->sens_max_age_us = c->cfg.tick_hz != 0u
                           ? (uint32_t)c->cfg.sensor_max_age_ticks * (1000000u / c->cfg.tick_hz)
                           : 0u;
  /* watchdog_s <= 60 s: the limit fits 32 bits. */
  c->wd_limit_us = (uint32_t)(c->cfg.watchdog_s * R(1.0e6) + R(0.5));
  uint32_t t = period_us(c->cfg.telemetry_hz);
  if (t != 0u && c->tlm_period_us == 0u) {
    c->next_tlm_us = c->now_us; /* telemetry switched on: start now */
  }
  c->tlm_period_us = t;
  /* A shorter period takes effect at once, not after the old one. */
  if (c->next_hb_us > c->now_us + c->hb_period_us) {
    c->next_hb_us = c->now_us + c->hb_period_us;
  }
  if (t != 0u && c->next_tlm_us > c->now_us + t) {
    c->next_tlm_us = c->now_us + t;
  }
}

/* Due at now?  Then move the deadline by one period (keeps the average
 * rate when a tick comes late), or restart from now when more than a
 * period behind (no burst after a stall). */
static int due(uint64_t now, uint64_t *next, uint32_t period) {
  if (now < *next) {
    return 0;
  }
  *next += period;
  if (*next <= now) {
    *next = now + period;
  }
  return 1;
}

/* ------------------------------------------------------------------------ */
/* Faults                                                                   */
/* ------------------------------------------------------------------------ */

static uint8_t fault_bit(fw_fault code) { return (uint8_t)(1u << ((unsigned)code - 1u)); }

static void send_fault(fw_core *c, fw_fault code, uint8_t active, uint32_t detail) {
  struct sparky_can_fault_t m;
  uint8_t d[8];
  memset(&m, 0, sizeof m);
  m.code = (uint8_t)code;
  m.active = active;
  m.fault_bits = c->fault_bits;
  m.fault_seq = c->fault_seq++;
  m.detail = detail;
  send_frame(c, SPARKY_CAN_FAULT_FRAME_ID, sparky_can_fault_pack(d, &m, sizeof d), d);
}

static void raise_fault(fw_core *c, fw_fault code, uint32_t detail) {
  if (c->fault_bits & fault_bit(code)) {
    return;
  }
  c->fault_bits = (uint8_t)(c->fault_bits | fault_bit(code));
  send_fault(c, code, 1u, detail);
  if (c->state != FW_STATE_ESTOP) {
    c->state = FW_STATE_FAULT;
  }
  /* A controlled stop only for the watchdog, and only when asked for. */
  c->ramping = (uint8_t)((code == FW_FAULT_WATCHDOG || code == FW_FAULT_SENSOR) &&
                         c->cfg.timeout_action == FW_TIMEOUT_RAMP && c->state == FW_STATE_FAULT);
  if (!c->ramping) {
    c->torque_Nm = R(0.0);
  }
  if (code != FW_FAULT_WATCHDOG && code != FW_FAULT_BUS_OFF) {
    c->balancing = 0u; /* blind or numerically lost: the balanced stop cannot go on */
  }
}

/* Clear every latched fault whose condition is gone; returns the remaining bits. */
static uint8_t clear_faults(fw_core *c) {
  for (unsigned code = 1; code < FW_FAULT_COUNT; ++code) {
    uint8_t bit = fault_bit((fw_fault)code);
    if (!(c->fault_bits & bit)) {
      continue;
    }
    int still = (code == FW_FAULT_PARAMS &&
                 (fw_model_check(&c->params) != 0u || fw_config_check(&c->cfg) != 0)) ||
                (code == FW_FAULT_BUS_OFF && c->bus.bus_off) ||
                (code == FW_FAULT_SENSOR && (c->cfg.sensors_required || c->balancing) &&
                 c->sens_fresh != (FW_SENSOR_IMU | FW_SENSOR_WHEEL));
    if (!still) {
      c->fault_bits = (uint8_t)(c->fault_bits & ~bit);
      send_fault(c, (fw_fault)code, 0u, 0u);
    }
  }
  return c->fault_bits;
}

/* ------------------------------------------------------------------------ */
/* Evaluation                                                               */
/* ------------------------------------------------------------------------ */

static sparky_direction dir_of(int8_t d) {
  return d > 0 ? SPARKY_DIR_FORWARD : (d < 0 ? SPARKY_DIR_BACKWARD : SPARKY_DIR_REST);
}

/* The direction an evaluation uses: as sent, except that an acceleration
 * setpoint at rest moves in the setpoint's direction. */
static sparky_direction direction_used(const fw_command *cmd) {
  sparky_direction dir = dir_of(cmd->dir);
  if (cmd->mode == FW_MODE_ACCEL && dir == SPARKY_DIR_REST && cmd->setpoint != R(0.0)) {
    dir = cmd->setpoint > R(0.0) ? SPARKY_DIR_FORWARD : SPARKY_DIR_BACKWARD;
  }
  return dir;
}

/* The part of an evaluation that depends on the configuration only (theta,
 * phi, the direction used and the contact mode): one linearisation, and the
 * range read off it.  Their flags stay in out->lin and out->range. */
static void linearize_configuration(const sparky_model *m, const fw_command *cmd,
                                    sparky_direction dir, fw_eval *out) {
  sparky_input in;
  in.theta_rad = cmd->theta_rad;
  in.phi_rad = cmd->phi_rad;
  in.torque_Nm = R(0.0);
  out->dir = dir;
  /* The range's flags include the linearisation's: apply_setpoint() reads
   * them from out->range. */
  (void)sparky_model_linearize(m, &in, dir, (sparky_mode)cmd->contact_mode, &out->lin);
  (void)sparky_linear_torque_range(&out->lin, &out->range);
}

/* The part that depends on the setpoint: the inverse (acceleration mode) and
 * the clamp, on out's linearisation and range. */
static void apply_setpoint(const fw_command *cmd, fw_eval *out) {
  uint32_t flags = out->range.flags;
  sparky_real req = R(0.0);
  if (cmd->mode == FW_MODE_TORQUE) {
    req = cmd->setpoint;
  } else if (cmd->mode == FW_MODE_ACCEL && out->dir != SPARKY_DIR_REST) {
    flags |= sparky_linear_inverse(&out->lin, cmd->setpoint, &req);
  }
  out->flags = flags & SPARKY_FLAGS_INVALID;
  out->torque_req_Nm = req;
  if (cmd->mode == FW_MODE_IDLE || cmd->mode == FW_MODE_VELOCITY || out->flags != 0u) {
    out->torque_Nm = R(0.0);
    out->limiter_bits = 0u;
    return;
  }
  if (out->range.flags & SPARKY_FLAG_INFEASIBLE) {
    out->torque_Nm = R(0.0);
    out->limiter_bits = FW_LIMIT_INFEASIBLE;
  } else if (req < out->range.lo_Nm) {
    out->torque_Nm = out->range.lo_Nm;
    out->limiter_bits = out->range.lo_bits;
  } else if (req > out->range.hi_Nm) {
    out->torque_Nm = out->range.hi_Nm;
    out->limiter_bits = out->range.hi_bits;
  } else {
    out->torque_Nm = req;
    out->limiter_bits = 0u;
  }
}

void fw_core_evaluate(const sparky_model *m, const fw_command *cmd, fw_eval *out) {
  linearize_configuration(m, cmd, direction_used(cmd), out);
  apply_setpoint(cmd, out);
}

/* ------------------------------------------------------------------------ */
/* Received frames                                                          */
/* ------------------------------------------------------------------------ */

static void reject(fw_core *c, fw_reject r) { count(&c->rejects[r]); }

/* A generated unpack that fails (never expected: the buffer is 8 bytes) is an
 * internal error; the frame is then not obeyed. */
static int unpacked(fw_core *c, int rc) {
  if (rc != 0) {
    count(&c->internal_errors);
    return 0;
  }
  return 1;
}

static void go_estop(fw_core *c) {
  c->state = FW_STATE_ESTOP;
  c->ramping = 0u;
  c->balancing = 0u;
  c->torque_Nm = R(0.0);
  c->cmd.mode = FW_MODE_IDLE;
  /* This tick's Commands came before the stop: rejected (state) now, so that
   * a ClearFaults later in the tick cannot let one take effect. */
  for (unsigned k = 0; k < c->n_cand; ++k) {
    reject(c, FW_REJ_STATE);
  }
  c->n_cand = 0u;
}

/* New session: any Seq accepted next; setpoint back to idle. */
static void to_idle(fw_core *c) {
  c->state = FW_STATE_IDLE;
  c->ramping = 0u;
  c->balancing = 0u;
  c->torque_Nm = R(0.0);
  c->cmd.mode = FW_MODE_IDLE;
  c->have_seq = 0u;
}

/* Byte 0 of Command: Mode bits 0-1, ContactMode 2-3, Direction 4-5; bits 6-7
 * are reserved and must be 0 (a sender that sets them speaks another
 * protocol). */
#define CMD_BYTE0_RESERVED 0xC0u

static void handle_command(fw_core *c, const uint8_t *data) {
  if (data[0] & CMD_BYTE0_RESERVED) {
    reject(c, FW_REJ_FORMAT);
    return;
  }
  struct sparky_can_command_t m;
  if (!unpacked(c, sparky_can_command_unpack(&m, data, 8))) {
    return;
  }
  fw_command cmd = c->cmd;
  if (m.mode > FW_MODE_VELOCITY || !sparky_can_command_contact_mode_is_in_range(m.contact_mode) ||
      !sparky_can_command_direction_is_in_range(m.direction)) {
    reject(c, FW_REJ_RANGE);
    return;
  }
  cmd.mode = m.mode;
  cmd.seq = m.seq;
  if (m.mode == FW_MODE_VELOCITY) {
    /* the robot alone: the configuration of the setpoint before is kept */
    if (!sparky_can_command_velocity_setpoint_is_in_range(m.velocity_setpoint)) {
      reject(c, FW_REJ_RANGE);
      return;
    }
    cmd.setpoint = (sparky_real)sparky_can_command_velocity_setpoint_decode(m.velocity_setpoint);
  } else if (m.mode != FW_MODE_IDLE) {
    int ok =
        sparky_can_command_theta_is_in_range(m.theta) && sparky_can_command_phi_is_in_range(m.phi);
    if (m.mode == FW_MODE_TORQUE) {
      ok = ok && sparky_can_command_torque_setpoint_is_in_range(m.torque_setpoint);
      cmd.setpoint = (sparky_real)sparky_can_command_torque_setpoint_decode(m.torque_setpoint);
    } else {
      ok = ok && sparky_can_command_accel_setpoint_is_in_range(m.accel_setpoint);
      cmd.setpoint = (sparky_real)sparky_can_command_accel_setpoint_decode(m.accel_setpoint);
    }
    if (!ok) {
      reject(c, FW_REJ_RANGE);
      return;
    }
    cmd.contact_mode = m.contact_mode;
    cmd.dir = (int8_t)(m.direction == 1u ? 1 : (m.direction == 2u ? -1 : 0));
    cmd.theta_rad = (sparky_real)sparky_can_command_theta_decode(m.theta);
    cmd.phi_rad = (sparky_real)sparky_can_command_phi_decode(m.phi);
  } else {
    cmd.setpoint = R(0.0);
  }
  if (c->state == FW_STATE_ESTOP || c->state == FW_STATE_BOOT ||
      (c->state == FW_STATE_FAULT && m.mode != FW_MODE_IDLE)) {
    reject(c, FW_REJ_STATE);
    return;
  }
  /* Against the last ACCEPTED Command only: a candidate of this tick that
   * may still be rejected by the library must not move the reference. */
  if (c->have_seq) {
    uint8_t d = (uint8_t)(m.seq - c->cmd.seq);
    if (d == 0u || d >= 128u) {
      reject(c, FW_REJ_SEQ);
      return;
    }
  }
  /* Passed the frame checks: a candidate until the end of the frame phase
   * (commit_command).  Only the newest FW_CMD_CANDIDATES are kept (fixed
   * work); an older one pushed out is superseded. */
  if (c->n_cand == FW_CMD_CANDIDATES) {
    count(&c->commands_superseded);
    for (unsigned k = 1; k < FW_CMD_CANDIDATES; ++k) {
      c->cand[k - 1u] = c->cand[k];
    }
    c->n_cand--;
  }
  c->cand[c->n_cand++] = cmd;
}

/* Bit for bit: -0 and +0 (or two NaNs) are different values here. */
static int same_real(sparky_real x, sparky_real y) {
#ifdef SPARKY_SINGLE
  uint32_t bx, by;
#else
  uint64_t bx, by;
#endif
  _Static_assert(sizeof bx == sizeof x, "sparky_real is 4 or 8 bytes");
  memcpy(&bx, &x, sizeof bx);
  memcpy(&by, &y, sizeof by);
  return bx == by;
}

/* The fields of a setpoint its evaluation depends on (not seq). */
static int same_setpoint(const fw_command *a, const fw_command *b) {
  return a->mode == b->mode && a->contact_mode == b->contact_mode && a->dir == b->dir &&
         same_real(a->setpoint, b->setpoint) && same_real(a->theta_rad, b->theta_rad) &&
         same_real(a->phi_rad, b->phi_rad);
}

/* c->model was replaced: every kept evaluation was on the old one. */
static void model_replaced(fw_core *c) {
  c->out_cached = 0u;
  c->st_cached = 0u;
}

/* The fields of a setpoint its linearisation and range depend on: theta,
 * phi, the contact mode and the direction used (not the mode, the value or
 * seq).  kept is the kept evaluation, of kept_cmd. */
static int same_configuration(const fw_eval *kept, const fw_command *kept_cmd,
                              const fw_command *cmd) {
  return kept_cmd->contact_mode == cmd->contact_mode && kept->dir == direction_used(cmd) &&
         same_real(kept_cmd->theta_rad, cmd->theta_rad) &&
         same_real(kept_cmd->phi_rad, cmd->phi_rad);
}

/* A new setpoint at the kept configuration (a host streaming torques or
 * accelerations at one theta, phi) keeps the linearisation and the range,
 * which are pure functions of the model and the configuration: only the
 * inverse and the clamp run, with the result of a full evaluation bit for
 * bit.  The forward solution kept in st stays valid too (same
 * linearisation; fw_core_forward() re-evaluates it when the torque changed). */
static void evaluate_setpoint(fw_core *c, const fw_command *cmd) {
  count(&c->evaluations);
  if (c->out_cached && same_configuration(&c->out, &c->out_cmd, cmd)) {
    apply_setpoint(cmd, &c->out);
  } else {
    count(&c->linearizations);
    fw_core_evaluate(&c->model, cmd, &c->out);
    c->st_cached = 0u;
  }
  c->out_cmd = *cmd;
  c->out_cached = 1u;
}

/* The measurements of the controller: the last valid sensor samples. */
static sparky_ctrl_meas ctrl_meas(const fw_core *c) {
  sparky_ctrl_meas z;
  z.x_m = c->sens.wheel_pos_m;
  z.v_mps = c->sens.wheel_vel_mps;
  z.phi_rad = c->sens.pitch_rad;
  z.phi_dot_radps = c->sens.pitch_rate_radps;
  return z;
}

/* Velocity mode begins: at rest in balance where the robot stands. */
static void start_closed_loop(fw_core *c) {
  sparky_ctrl_meas z = ctrl_meas(c);
  if (c->cfg.ctrl_scenario == FW_SCENARIO_PUSH) {
    /* a scenario run before may have left the supervisor's settings */
    c->ctrl_cfg.accel_max_mps2 = c->cfg.ctrl_accel_max_mps2;
    c->ctrl_cfg.push_lean_rad = R(0.0);
    c->ctrl_cfg.load_gain = R(0.0);
    sparky_ctrl_push_reset(&c->ctrl_cfg, &c->ctrl, &c->push, &z);
  } else {
    sparky_ctrl_reset(&c->ctrl, &z);
    (void)sparky_ctrl_set_phase(&c->ctrl, SPARKY_CTRL_DRIVE);
  }
  c->sens_on = 1u;
}

static void accept_command(fw_core *c, const fw_command *cmd) {
  if (cmd->mode == FW_MODE_VELOCITY && c->cmd.mode != FW_MODE_VELOCITY) {
    start_closed_loop(c);
  }
  c->cmd = *cmd;
  c->have_seq = 1u;
  c->last_cmd_us = c->now_us;
  c->wd_expired = 0u;
  c->reply_due = c->cfg.reply_on_command;
  if (c->state == FW_STATE_IDLE && cmd->mode != FW_MODE_IDLE) {
    c->state = FW_STATE_ACTIVE;
  } else if (c->state == FW_STATE_ACTIVE && cmd->mode == FW_MODE_IDLE) {
    c->state = FW_STATE_IDLE;
  }
}

/* After every frame of the tick: the newest candidate that passes every
 * check takes effect.  The state may have changed since a candidate arrived
 * (Estop, bus-off: rejected, state), and the library must find the model
 * valid for it (else rejected, range).  Newest first, at most
 * FW_CMD_CANDIDATES evaluations; older candidates left unevaluated because a
 * newer one took effect are superseded.  The evaluation that succeeds is the
 * tick's (control() finds it cached and does not evaluate again).  A
 * candidate with the setpoint of the kept evaluation (a host repeating its
 * setpoint with a new Seq) is judged on that evaluation: it is a pure
 * function of the model and the setpoint, so evaluating again would give it
 * bit for bit. */
static void commit_command(fw_core *c) {
  unsigned n = c->n_cand;
  c->n_cand = 0u;
  for (unsigned k = n; k-- > 0u;) {
    const fw_command *cmd = &c->cand[k];
    if (c->state == FW_STATE_ESTOP || c->state == FW_STATE_BOOT ||
        (c->state == FW_STATE_FAULT && cmd->mode != FW_MODE_IDLE)) {
      reject(c, FW_REJ_STATE);
      continue;
    }
    if (!c->out_cached || !same_setpoint(&c->out_cmd, cmd)) {
      evaluate_setpoint(c, cmd);
    }
    if ((cmd->mode != FW_MODE_IDLE && c->out.flags != 0u) ||
        (cmd->mode == FW_MODE_VELOCITY &&
         (!c->ctrl_ok || (c->cfg.ctrl_scenario == FW_SCENARIO_PUSH && !c->push_ok)))) {
      reject(c, FW_REJ_RANGE);
      continue;
    }
    accept_command(c, cmd);
    for (unsigned i = 0; i < k; ++i) {
      count(&c->commands_superseded);
    }
    return;
  }
}

static void send_param_reply(fw_core *c, uint8_t id, uint8_t token, fw_param_status st,
                             sparky_error err) {
  struct sparky_can_param_reply_t r;
  uint8_t d[8];
  float v = 0.0f;
  memset(&r, 0, sizeof r);
  /* The value now in force; an unknown id has none: 0 (Status says why). */
  if (fw_param_get(&c->params, &c->cfg, id, &v) != FW_PARAM_OK) {
    v = 0.0f;
  }
  r.param_id = id;
  r.token = token;
  r.status = (uint8_t)st;
  r.error = (uint8_t)err;
  r.value = v;
  send_frame(c, SPARKY_CAN_PARAM_REPLY_FRAME_ID, sparky_can_param_reply_pack(d, &r, sizeof d), d);
}

/* ------------------------------------------------------------------------ */
/* The closed loop's configuration                                          */
/* ------------------------------------------------------------------------ */

/* 1 when u = -K z stabilises the plant about balance: every root of the
 * closed loop's characteristic polynomial det(sI - (A - B K)) =
 * s^4 + a3 s^3 + a2 s^2 + a1 s + a0 in the open left half plane
 * (Routh-Hurwitz for a quartic).  The coefficients in closed form for the
 * plant's shape (ctrl.h: x' = v, phi' = phi_dot, and only A[1][2],
 * A[3][2], B[1], B[3] beyond them): straight-line code, no loops.  Zero
 * gains never stabilise (a0 = 0). */
static int gains_stabilise(const sparky_ctrl_plant *pl, const sparky_real K[4]) {
  const sparky_real b1 = pl->B[1], b3 = pl->B[3], a12 = pl->A[1][2], a32 = pl->A[3][2];
  const sparky_real coupling = a12 * b3 - a32 * b1;
  const sparky_real a3 = b1 * K[1] + b3 * K[3];
  const sparky_real a2 = b1 * K[0] + b3 * K[2] - a32;
  const sparky_real a1 = K[1] * coupling;
  const sparky_real a0 = K[0] * coupling;
  return a3 > R(0.0) && a2 > R(0.0) && a1 > R(0.0) && a0 > R(0.0) && a3 * a2 - a1 > R(0.0) &&
         a3 * a2 * a1 - a1 * a1 - a3 * a3 * a0 > R(0.0);
}

/* The push scenario's plan for the parameters and cfg in force (the lean
 * band's search: the expensive part, here and never in a tick).  The band
 * does not depend on the distance (ctrl.h), set after it. */
static void configure_push(fw_core *c) {
  c->push_ok = 0u;
  if (c->cfg.ctrl_scenario != FW_SCENARIO_PUSH) {
    return;
  }
  count(&c->push_plans);
  uint32_t bad = sparky_ctrl_push_plan_init(&c->push_plan, &c->params, c->cfg.push_arm_rad);
  c->push_plan.distance_m = c->cfg.push_distance_m;
  c->push_ok = (uint8_t)(bad == 0u && c->push_plan.lean_ok == 1u &&
                         c->push_plan.distance_m > c->push_plan.release_m);
}

/* The controller's constants from the parameters in force and the gains in
 * cfg, at the tick rate; ctrl_ok says whether velocity mode may start.
 * Called whenever a parameter changes (not per tick). */
static void configure_ctrl(fw_core *c) {
  sparky_full_model fm;
  sparky_body_params b;
  sparky_ctrl_plant pl;
  sparky_body_params_default(&c->params, &b);
  uint32_t bad = sparky_full_model_init(&fm, &c->params, &b);
  bad |= sparky_ctrl_config_init(&c->ctrl_cfg, &fm, c->cfg.ctrl_K, (sparky_real)c->cfg.tick_hz);
  bad |= sparky_ctrl_plant_linear(&fm, &pl);
  c->ctrl_cfg.accel_max_mps2 = c->cfg.ctrl_accel_max_mps2;
  c->ctrl_ok = (uint8_t)(bad == 0u && gains_stabilise(&pl, c->cfg.ctrl_K));
  configure_push(c);
}

static void handle_param_set(fw_core *c, const uint8_t *data) {
  struct sparky_can_param_set_t m;
  if (!unpacked(c, sparky_can_param_set_unpack(&m, data, 8))) {
    return;
  }
  fw_param_status st;
  sparky_error err = SPARKY_OK;
  if (!(m.value == m.value) || m.value - m.value != 0.0f) {
    st = FW_PARAM_NOT_FINITE; /* a bad value is a bad frame, in any state */
  } else if (c->state == FW_STATE_ACTIVE || c->state == FW_STATE_BOOT || c->balancing) {
    /* the balanced stop runs the controller: its constants stay (and the
     * push plan's search stays out of a tick that applies a torque) */
    st = FW_PARAM_WRONG_STATE;
  } else {
    /* a model parameter's new set is checked once, into c->model */
    st = fw_param_set_checked(&c->params, &c->cfg, &c->model, m.param_id, m.value, &err);
  }
  switch (st) {
  case FW_PARAM_OK:
    update_periods(c);
    if (fw_param_is_model(m.param_id)) {
      model_replaced(c);
    }
    configure_ctrl(c);
    break;
  case FW_PARAM_NOT_FINITE: reject(c, FW_REJ_NOT_FINITE); break;
  case FW_PARAM_WRONG_STATE: reject(c, FW_REJ_STATE); break;
  default: reject(c, FW_REJ_RANGE); break;
  }
  send_param_reply(c, m.param_id, m.token, st, err);
}

enum { STORE_OP_SAVE = 0, STORE_OP_ERASE = 1, STORE_OP_BOOT = 2 };

static void send_store_reply(fw_core *c, uint8_t token, uint8_t op, fw_store_status st) {
  struct sparky_can_param_store_reply_t r;
  uint8_t d[8];
  memset(&r, 0, sizeof r);
  r.token = token;
  r.op = op;
  r.status = (uint8_t)st;
  r.valid_copies = (uint8_t)(c->store.valid_copies & 3u);
  r.copy_seq = c->store.seq;
  send_frame(c, SPARKY_CAN_PARAM_STORE_REPLY_FRAME_ID,
             sparky_can_param_store_reply_pack(d, &r, sizeof d), d);
}

/* ParamSave / ParamErase: blocks for the flash (the torque is 0: never in
 * ACTIVE).  A refusal of the frame is counted (state: ACTIVE; range: no
 * store, or a set that fails the boot checks); a flash error is not the
 * frame's fault and only reported. */
static void handle_store(fw_core *c, const uint8_t *data, uint8_t op) {
  struct sparky_can_param_save_t m; /* ParamErase has the same layout: Token in byte 0 */
  if (!unpacked(c, sparky_can_param_save_unpack(&m, data, 8))) {
    return;
  }
  fw_store_status st;
  if (c->state == FW_STATE_ACTIVE || c->state == FW_STATE_BOOT) {
    st = FW_STORE_WRONG_STATE;
  } else if (!c->have_store) {
    st = FW_STORE_NONE;
  } else if (op == STORE_OP_SAVE) {
    st = fw_store_save(&c->flash, &c->params, &c->cfg, &c->store);
  } else {
    st = fw_store_erase(&c->flash, &c->store);
  }
  if (st == FW_STORE_WRONG_STATE) {
    reject(c, FW_REJ_STATE);
  } else if (st == FW_STORE_NONE || st == FW_STORE_INVALID) {
    reject(c, FW_REJ_RANGE);
  }
  send_store_reply(c, m.token, op, st);
}

void fw_core_attach_store(fw_core *c, const fw_flash *flash, const fw_store_info *loaded) {
  if (c == NULL || flash == NULL) {
    return;
  }
  c->flash = *flash;
  c->have_store = 1u;
  if (loaded != NULL) {
    c->store = *loaded;
  }
}

static void handle_param_get(fw_core *c, const uint8_t *data) {
  struct sparky_can_param_get_t m;
  if (!unpacked(c, sparky_can_param_get_unpack(&m, data, 8))) {
    return;
  }
  float v;
  fw_param_status st = fw_param_get(&c->params, &c->cfg, m.param_id, &v);
  if (st != FW_PARAM_OK) {
    reject(c, FW_REJ_RANGE);
  }
  send_param_reply(c, m.param_id, m.token, st, SPARKY_OK);
}

static void send_version(fw_core *c) {
  struct sparky_can_version_t m;
  uint8_t d[8];
  memset(&m, 0, sizeof m);
  m.protocol_major = FW_PROTOCOL_MAJOR;
  m.protocol_minor = FW_PROTOCOL_MINOR;
  m.firmware_major = FW_VERSION_MAJOR;
  m.firmware_minor = FW_VERSION_MINOR;
  m.firmware_patch = FW_VERSION_PATCH;
  m.build_id = c->ident.build_id & 0xFFFFFFu;
  send_frame(c, SPARKY_CAN_VERSION_FRAME_ID, sparky_can_version_pack(d, &m, sizeof d), d);
}

static void handle_clear_faults(fw_core *c, const uint8_t *data) {
  struct sparky_can_clear_faults_t m;
  if (!unpacked(c, sparky_can_clear_faults_unpack(&m, data, 8))) {
    return;
  }
  if (c->state == FW_STATE_ESTOP && !m.clear_estop) {
    reject(c, FW_REJ_STATE);
    return;
  }
  if (c->state != FW_STATE_ESTOP && c->state != FW_STATE_FAULT) {
    return; /* nothing to clear: accepted, no effect */
  }
  if (clear_faults(c) == 0u) {
    to_idle(c);
  } else {
    c->state = FW_STATE_FAULT;
    c->ramping = 0u;
    c->torque_Nm = R(0.0);
    c->cmd.mode = FW_MODE_IDLE;
    c->have_seq = 0u;
  }
}

/* ------------------------------------------------------------------------ */
/* Sensors                                                                  */
/* ------------------------------------------------------------------------ */

/* A sensor frame is the board's stand-in: refused while the board is the
 * source (a plant and a board must not both steer the controller). */
static int sensor_frame_wanted(fw_core *c) {
  c->sens_on = 1u;
  if (c->sens_board) {
    reject(c, FW_REJ_STATE);
    return 0;
  }
  return 1;
}

static void handle_sensor_imu(fw_core *c, const uint8_t *data) {
  struct sparky_can_sensor_imu_t m;
  if (!sensor_frame_wanted(c) || !unpacked(c, sparky_can_sensor_imu_unpack(&m, data, 8))) {
    return;
  }
  if (!sparky_can_sensor_imu_pitch_is_in_range(m.pitch) ||
      !sparky_can_sensor_imu_pitch_rate_is_in_range(m.pitch_rate)) {
    reject(c, FW_REJ_RANGE);
    c->sens_bad = (uint8_t)(c->sens_bad | FW_SENSOR_IMU);
    return;
  }
  if ((c->sens_have & FW_SENSOR_IMU) && m.imu_seq == c->sens.imu_seq) {
    return; /* the same sample again: not new */
  }
  c->sens.pitch_rad = (sparky_real)sparky_can_sensor_imu_pitch_decode(m.pitch);
  c->sens.pitch_rate_radps = (sparky_real)sparky_can_sensor_imu_pitch_rate_decode(m.pitch_rate);
  c->sens.imu_seq = m.imu_seq;
  c->sens.imu_stamp_us = m.sample_time_us;
  c->sens.imu_us = c->now_us;
  c->sens_have = (uint8_t)(c->sens_have | FW_SENSOR_IMU);
}

static void handle_sensor_wheel(fw_core *c, const uint8_t *data) {
  struct sparky_can_sensor_wheel_t m;
  if (!sensor_frame_wanted(c) || !unpacked(c, sparky_can_sensor_wheel_unpack(&m, data, 8))) {
    return;
  }
  if (!sparky_can_sensor_wheel_wheel_position_is_in_range(m.wheel_position) ||
      !sparky_can_sensor_wheel_wheel_velocity_is_in_range(m.wheel_velocity)) {
    reject(c, FW_REJ_RANGE);
    c->sens_bad = (uint8_t)(c->sens_bad | FW_SENSOR_WHEEL);
    return;
  }
  if ((c->sens_have & FW_SENSOR_WHEEL) && m.wheel_seq == c->sens.wheel_seq) {
    return;
  }
  c->sens.wheel_pos_m =
      (sparky_real)sparky_can_sensor_wheel_wheel_position_decode(m.wheel_position);
  c->sens.wheel_vel_mps =
      (sparky_real)sparky_can_sensor_wheel_wheel_velocity_decode(m.wheel_velocity);
  c->sens.wheel_seq = m.wheel_seq;
  c->sens.wheel_us = c->now_us;
  c->sens_have = (uint8_t)(c->sens_have | FW_SENSOR_WHEEL);
}

/* Finite and within +-lim (NaN fails the compare). */
static int in_range(sparky_real x, float lim) { return fabsf((float)x) <= lim; }
/* Not finite: NaN or infinite (x - x is NaN for both). */
static int not_finite(sparky_real x) { return !(x - x == R(0.0)); }

/* One part of a board sample: valid (kept), else counted and marked bad. */
static int board_part_ok(fw_core *c, uint8_t part, uint64_t t_us, sparky_real a, float lim_a,
                         sparky_real b, float lim_b) {
  if (not_finite(a) || not_finite(b)) {
    reject(c, FW_REJ_NOT_FINITE);
  } else if (!in_range(a, lim_a) || !in_range(b, lim_b) || t_us > c->now_us) {
    reject(c, FW_REJ_RANGE);
  } else {
    c->sens_have = (uint8_t)(c->sens_have | part);
    return 1;
  }
  c->sens_bad = (uint8_t)(c->sens_bad | part);
  return 0;
}

/* The board's new parts into c->sens, each only when valid. */
static void read_board_sensors(fw_core *c) {
  fw_sensors s = c->sens;
  int bits = c->sens_hw.read(c->sens_hw.ctx, &s);
  c->sens_board = (uint8_t)(bits != FW_SENSOR_NOT_FITTED);
  if (bits == FW_SENSOR_NOT_FITTED) {
    return;
  }
  if ((bits & FW_SENSOR_IMU) &&
      board_part_ok(c, FW_SENSOR_IMU, s.imu_us, s.pitch_rad, FW_SENSOR_PITCH_MAX_RAD,
                    s.pitch_rate_radps, FW_SENSOR_RATE_MAX_RADPS)) {
    c->sens.imu_us = s.imu_us;
    c->sens.pitch_rad = s.pitch_rad;
    c->sens.pitch_rate_radps = s.pitch_rate_radps;
    c->sens.imu_seq = s.imu_seq;
    c->sens.imu_stamp_us = 0u;
  }
  if ((bits & FW_SENSOR_WHEEL) &&
      board_part_ok(c, FW_SENSOR_WHEEL, s.wheel_us, s.wheel_pos_m, FW_SENSOR_POS_MAX_M,
                    s.wheel_vel_mps, FW_SENSOR_VEL_MAX_MPS)) {
    c->sens.wheel_us = s.wheel_us;
    c->sens.wheel_pos_m = s.wheel_pos_m;
    c->sens.wheel_vel_mps = s.wheel_vel_mps;
    c->sens.wheel_seq = s.wheel_seq;
  }
}

/* Is a part with a valid sample taken at t_us young enough at now? */
static int young(const fw_core *c, uint64_t t_us) {
  return c->now_us - t_us <= (uint64_t)c->sens_max_age_us;
}

/* Step 5b, first half: the board's sample (when it is the source), then freshness. */
static void update_sensors(fw_core *c) {
  if (c->have_sens_hw) {
    read_board_sensors(c);
  }
  unsigned imu = (c->sens_have & FW_SENSOR_IMU) && young(c, c->sens.imu_us) ? FW_SENSOR_IMU : 0u;
  unsigned wheel =
      (c->sens_have & FW_SENSOR_WHEEL) && young(c, c->sens.wheel_us) ? FW_SENSOR_WHEEL : 0u;
  c->sens_fresh = (uint8_t)((imu | wheel) & ~(unsigned)c->sens_bad);
}

/* Age in tick periods of a part that is not fresh (65535: never, or more). */
static uint32_t age_ticks(const fw_core *c, uint8_t part, uint64_t t_us) {
  if (!(c->sens_have & part)) {
    return 0xFFFFu;
  }
  /* 32-bit division (hardware on the MCU; a 64-bit one is a library call):
   * an age past 2^32 us is past 65535 ticks at any tick rate. */
  uint32_t period = c->cfg.sensor_max_age_ticks != 0u
                        ? c->sens_max_age_us / c->cfg.sensor_max_age_ticks
                        : 0u; /* never 0: fw_config_check */
  uint64_t age_us = c->now_us - t_us;
  uint32_t age32 = age_us > 0xFFFFFFFFu ? 0xFFFFFFFFu : (uint32_t)age_us;
  uint32_t n = period != 0u ? age32 / period : 0xFFFFu;
  return n > 0xFFFFu ? 0xFFFFu : n;
}

/* Fault.Detail of a sensor fault: the reasons and the older part's age. */
static uint32_t sensor_detail(const fw_core *c) {
  uint32_t d = 0u, age = 0u;
  if (!(c->sens_fresh & FW_SENSOR_IMU)) {
    d |= FW_SENSOR_DETAIL_IMU_STALE;
    age = age_ticks(c, FW_SENSOR_IMU, c->sens.imu_us);
  }
  if (!(c->sens_fresh & FW_SENSOR_WHEEL)) {
    d |= FW_SENSOR_DETAIL_WHEEL_STALE;
    uint32_t a = age_ticks(c, FW_SENSOR_WHEEL, c->sens.wheel_us);
    age = a > age ? a : age;
  }
  d |= (c->sens_bad & FW_SENSOR_IMU) ? FW_SENSOR_DETAIL_IMU_INVALID : 0u;
  d |= (c->sens_bad & FW_SENSOR_WHEEL) ? FW_SENSOR_DETAIL_WHEEL_INVALID : 0u;
  d |= (c->have_sens_hw && !c->sens_board) ? FW_SENSOR_DETAIL_NOT_FITTED : 0u;
  d |= (c->sens_have != (FW_SENSOR_IMU | FW_SENSOR_WHEEL)) ? FW_SENSOR_DETAIL_NEVER : 0u;
  return d | age << 16;
}

/* Step 5b: a node that needs its sensors cannot go on without them.  The
 * tick's rejected samples are forgotten after it. */
static int closed_loop(const fw_core *c) {
  return (c->state == FW_STATE_ACTIVE && c->cmd.mode == FW_MODE_VELOCITY) || c->balancing;
}

static int sensors_needed(const fw_core *c) {
  return (c->cfg.sensors_required && c->state == FW_STATE_ACTIVE) || closed_loop(c);
}

static void check_sensors(fw_core *c) {
  if (sensors_needed(c) && c->sens_fresh != (FW_SENSOR_IMU | FW_SENSOR_WHEEL)) {
    raise_fault(c, FW_FAULT_SENSOR, sensor_detail(c));
    c->cmd.mode = FW_MODE_IDLE;
  }
  c->sens_bad = 0u;
}

void fw_core_attach_sensors(fw_core *c, const fw_sensor_hw *s) {
  if (c == NULL || s == NULL || s->read == NULL) {
    return;
  }
  c->sens_hw = *s;
  c->have_sens_hw = 1u;
  c->sens_on = 1u;
  c->sens_board = 1u; /* until its first read() says otherwise */
}

const fw_sensors *fw_core_sensors(const fw_core *c, unsigned *fresh) {
  if (fresh != NULL) {
    *fresh = c->sens_fresh;
  }
  return &c->sens;
}

/* A standard data frame with this node's Estop id or the broadcast Estop
 * id, of any length: a malformed Estop is still an Estop.  (A remote frame
 * is a request, not a command: rejected, format.) */
static int is_estop(const fw_core *c, const fw_frame *f) {
  return !(f->flags & (FW_FRAME_EXT | FW_FRAME_RTR | FW_FRAME_ERR)) &&
         (f->id == SPARKY_CAN_ESTOP_BROADCAST_FRAME_ID ||
          f->id == FW_FRAME_ID(c->cfg.node_id, SPARKY_CAN_ESTOP_FRAME_ID));
}

/* Obey an Estop; count what is wrong with its form (it still stops). */
static void handle_estop(fw_core *c, const fw_frame *f) {
  if (f->dlc != 8u) {
    reject(c, FW_REJ_DLC);
  }
  go_estop(c);
}

static void handle_frame(fw_core *c, const fw_frame *f) {
  if (f->flags & FW_FRAME_ERR) {
    return;
  }
  if ((f->flags & FW_FRAME_EXT) || f->id > 0x7FFu) {
    reject(c, FW_REJ_FORMAT); /* no 29-bit ids; a standard id has 11 bits */
    return;
  }
  if (is_estop(c, f)) {
    c->frames_handled++;
    handle_estop(c, f);
    return;
  }
  if (f->flags & FW_FRAME_RTR) {
    reject(c, FW_REJ_FORMAT);
    return;
  }
  if (f->id == SPARKY_CAN_SYNC_FRAME_ID) {
    return; /* a bench's tick (Sync): the port's tick source, not a frame for the core */
  }
  uint32_t node = (f->id >> FW_NODE_SHIFT) & FW_NODE_MAX;
  uint32_t cmd = f->id & FW_CMD_MASK;
  if (node != c->cfg.node_id && node != 0u) {
    return; /* another node's traffic */
  }
  c->frames_handled++;
  int known = node == 0u ? 0 /* EstopBroadcast, the only broadcast, is handled above */
                         : (cmd == (SPARKY_CAN_COMMAND_FRAME_ID & FW_CMD_MASK) ||
                            cmd == (SPARKY_CAN_CLEAR_FAULTS_FRAME_ID & FW_CMD_MASK) ||
                            cmd == (SPARKY_CAN_PARAM_SET_FRAME_ID & FW_CMD_MASK) ||
                            cmd == (SPARKY_CAN_PARAM_GET_FRAME_ID & FW_CMD_MASK) ||
                            cmd == (SPARKY_CAN_VERSION_GET_FRAME_ID & FW_CMD_MASK) ||
                            cmd == (SPARKY_CAN_PARAM_SAVE_FRAME_ID & FW_CMD_MASK) ||
                            cmd == (SPARKY_CAN_PARAM_ERASE_FRAME_ID & FW_CMD_MASK) ||
                            cmd == (SPARKY_CAN_SENSOR_IMU_FRAME_ID & FW_CMD_MASK) ||
                            cmd == (SPARKY_CAN_SENSOR_WHEEL_FRAME_ID & FW_CMD_MASK));
  if (!known) {
    reject(c, FW_REJ_UNKNOWN_ID);
    return;
  }
  if (f->dlc != 8u) {
    reject(c, FW_REJ_DLC);
    return;
  }
  switch (cmd) {
  case SPARKY_CAN_COMMAND_FRAME_ID &FW_CMD_MASK: handle_command(c, f->data); break;
  case SPARKY_CAN_CLEAR_FAULTS_FRAME_ID &FW_CMD_MASK: handle_clear_faults(c, f->data); break;
  case SPARKY_CAN_PARAM_SET_FRAME_ID &FW_CMD_MASK: handle_param_set(c, f->data); break;
  case SPARKY_CAN_PARAM_GET_FRAME_ID &FW_CMD_MASK: handle_param_get(c, f->data); break;
  case SPARKY_CAN_PARAM_SAVE_FRAME_ID &FW_CMD_MASK: handle_store(c, f->data, STORE_OP_SAVE); break;
  case SPARKY_CAN_PARAM_ERASE_FRAME_ID &FW_CMD_MASK:
    handle_store(c, f->data, STORE_OP_ERASE);
    break;
  case SPARKY_CAN_SENSOR_IMU_FRAME_ID &FW_CMD_MASK: handle_sensor_imu(c, f->data); break;
  case SPARKY_CAN_SENSOR_WHEEL_FRAME_ID &FW_CMD_MASK: handle_sensor_wheel(c, f->data); break;
  default: send_version(c); break; /* VersionGet */
  }
}

/* ------------------------------------------------------------------------ */
/* Periodic frames                                                          */
/* ------------------------------------------------------------------------ */

/* Does periodic message m go out in this group?  Every cfg.div[m]-th group,
 * the first included; never with a divider 0. */
static int periodic_due(fw_core *c, fw_periodic m) {
  uint16_t d = c->cfg.div[m];
  if (d == 0u) {
    return 0;
  }
  int due_now = c->per_count[m] == 0u;
  c->per_count[m] = (uint16_t)(c->per_count[m] + 1u >= d ? 0u : c->per_count[m] + 1u);
  return due_now;
}

static void send_bus_health(fw_core *c) {
  uint8_t d[8];
  struct sparky_can_bus_health_t bh;
  memset(&bh, 0, sizeof bh);
  bh.tx_errors = c->bus.tx_errors;
  bh.rx_errors = c->bus.rx_errors;
  bh.bus_off_count = sat_u16(c->bus.bus_off_count);
  /* Each term alone may be near 2^32: a 32-bit sum could wrap to a small number. */
  uint64_t overrun = (uint64_t)c->rejects[FW_REJ_OVERRUN] + c->bus.rx_lost;
  bh.rx_overrun = overrun > 0xFFFFu ? (uint16_t)0xFFFFu : (uint16_t)overrun;
  bh.tx_failures = sat_u16(c->tx_failures);
  send_frame(c, SPARKY_CAN_BUS_HEALTH_FRAME_ID, sparky_can_bus_health_pack(d, &bh, sizeof d), d);
}

static void send_rejects(fw_core *c) {
  uint8_t d[8];
  struct sparky_can_rejects_t rj;
  memset(&rj, 0, sizeof rj);
  rj.rej_dlc = low8(c->rejects[FW_REJ_DLC]);
  rj.rej_unknown_id = low8(c->rejects[FW_REJ_UNKNOWN_ID]);
  rj.rej_format = low8(c->rejects[FW_REJ_FORMAT]);
  rj.rej_not_finite = low8(c->rejects[FW_REJ_NOT_FINITE]);
  rj.rej_range = low8(c->rejects[FW_REJ_RANGE]);
  rj.rej_state = low8(c->rejects[FW_REJ_STATE]);
  rj.rej_seq = low8(c->rejects[FW_REJ_SEQ]);
  rj.rej_overrun = low8(c->rejects[FW_REJ_OVERRUN]);
  send_frame(c, SPARKY_CAN_REJECTS_FRAME_ID, sparky_can_rejects_pack(d, &rj, sizeof d), d);
}

static void send_reject_totals_a(fw_core *c) {
  uint8_t d[8];
  struct sparky_can_reject_totals_a_t ra;
  memset(&ra, 0, sizeof ra);
  ra.rej_dlc = sat_u16(c->rejects[FW_REJ_DLC]);
  ra.rej_unknown_id = sat_u16(c->rejects[FW_REJ_UNKNOWN_ID]);
  ra.rej_format = sat_u16(c->rejects[FW_REJ_FORMAT]);
  ra.rej_not_finite = sat_u16(c->rejects[FW_REJ_NOT_FINITE]);
  send_frame(c, SPARKY_CAN_REJECT_TOTALS_A_FRAME_ID,
             sparky_can_reject_totals_a_pack(d, &ra, sizeof d), d);
}

static void send_reject_totals_b(fw_core *c) {
  uint8_t d[8];
  struct sparky_can_reject_totals_b_t rb;
  memset(&rb, 0, sizeof rb);
  rb.rej_range = sat_u16(c->rejects[FW_REJ_RANGE]);
  rb.rej_state = sat_u16(c->rejects[FW_REJ_STATE]);
  rb.rej_seq = sat_u16(c->rejects[FW_REJ_SEQ]);
  rb.rej_overrun = sat_u16(c->rejects[FW_REJ_OVERRUN]);
  send_frame(c, SPARKY_CAN_REJECT_TOTALS_B_FRAME_ID,
             sparky_can_reject_totals_b_pack(d, &rb, sizeof d), d);
}

static void send_timing(fw_core *c) {
  uint8_t d[8];
  struct sparky_can_timing_t tm;
  memset(&tm, 0, sizeof tm);
  tm.uptime_ms = c->uptime_ms;
  tm.tick_cycles = c->tick_cycles;
  send_frame(c, SPARKY_CAN_TIMING_FRAME_ID, sparky_can_timing_pack(d, &tm, sizeof d), d);
}

static void send_tick_stats(fw_core *c) {
  uint8_t d[8];
  struct sparky_can_tick_stats_t ts;
  memset(&ts, 0, sizeof ts);
  ts.tick_cycles_max = c->tick_cycles_max;
  ts.port_tick_cycles_max = c->port.tick_cycles_max;
  send_frame(c, SPARKY_CAN_TICK_STATS_FRAME_ID, sparky_can_tick_stats_pack(d, &ts, sizeof d), d);
}

static void send_counters(fw_core *c) {
  uint8_t d[8];
  struct sparky_can_counters_t ct;
  memset(&ct, 0, sizeof ct);
  ct.missed_ticks = c->port.missed_ticks;
  ct.commands_superseded = sat_u16(c->commands_superseded);
  ct.internal_errors = sat_u16(c->internal_errors);
  send_frame(c, SPARKY_CAN_COUNTERS_FRAME_ID, sparky_can_counters_pack(d, &ct, sizeof d), d);
}

/* What clamps the torque now: the controller's limit in closed loop. */
static uint32_t limiter_bits(const fw_core *c) {
  return closed_loop(c) ? c->ctrl_out.limit_bits : c->out.limiter_bits;
}

static sparky_real torque_requested(const fw_core *c) {
  return closed_loop(c) ? c->ctrl_out.command_Nm : c->out.torque_req_Nm;
}

static void send_heartbeat_group(fw_core *c) {
  uint8_t d[8];

  struct sparky_can_heartbeat_t hb;
  memset(&hb, 0, sizeof hb);
  hb.state = (uint8_t)c->state;
  hb.control_mode = c->cmd.mode;
  hb.watchdog_expired = c->wd_expired;
  hb.hb_seq = c->hb_seq++;
  hb.cmd_seq_echo = c->cmd.seq;
  hb.fault_bits = c->fault_bits;
  hb.limiter_bits = (uint16_t)(limiter_bits(c) & 0x3FFFu);
  hb.uptime = (uint16_t)((c->uptime_ms / 100u) & 0xFFFFu);
  send_frame(c, SPARKY_CAN_HEARTBEAT_FRAME_ID, sparky_can_heartbeat_pack(d, &hb, sizeof d), d);

  int every = c->div_all_one; /* as in send_telemetry */
  if (every || periodic_due(c, FW_PER_HB_BUS_HEALTH)) {
    send_bus_health(c);
  }

  if (every || periodic_due(c, FW_PER_HB_REJECTS)) {
    send_rejects(c);
  }

  if (every || periodic_due(c, FW_PER_HB_REJECT_TOTALS_A)) {
    send_reject_totals_a(c);
  }

  if (every || periodic_due(c, FW_PER_HB_REJECT_TOTALS_B)) {
    send_reject_totals_b(c);
  }

  if (every || periodic_due(c, FW_PER_HB_TIMING)) {
    send_timing(c);
  }

  if (every || periodic_due(c, FW_PER_HB_TICK_STATS)) {
    send_tick_stats(c);
  }

  if (every || periodic_due(c, FW_PER_HB_COUNTERS)) {
    send_counters(c);
  }
}

/* Are the numbers of the forward solution / the setpoint's evaluation usable? */
static int fwd_valid(const sparky_state *s) { return (s->flags & SPARKY_FLAGS_INVALID) == 0u; }
static int eval_valid(const fw_core *c) { return c->out.flags == 0u; }

static void send_telemetry_torque(fw_core *c) {
  uint8_t d[8];
  const sparky_state *s = fw_core_forward(c);
  struct sparky_can_telemetry_torque_t t;
  memset(&t, 0, sizeof t);
  t.torque_applied = FW_ENC_TORQUE_APPLIED(sat(c->torque_Nm, TORQUE_LIM));
  t.torque_requested =
      or_invalid(eval_valid(c), FW_ENC_TORQUE_REQUESTED(sat(torque_requested(c), TORQUE_LIM)));
  t.accel_predicted = or_invalid(fwd_valid(s), FW_ENC_ACCEL_PREDICTED(sat(s->a_mps2, ACCEL_LIM)));
  t.cmd_seq_echo = c->cmd.seq;
  t.tlm_seq = c->tlm_seq++;
  send_frame(c, SPARKY_CAN_TELEMETRY_TORQUE_FRAME_ID,
             sparky_can_telemetry_torque_pack(d, &t, sizeof d), d);
}

static void send_drive_torque(fw_core *c) {
  uint8_t d[8];
  struct sparky_can_drive_torque_t t;
  memset(&t, 0, sizeof t);
  t.torque_applied = FW_ENC_TORQUE_APPLIED(sat(c->torque_Nm, TORQUE_LIM));
  t.state = (uint8_t)c->state;
  t.sensors_fresh = c->sens_fresh;
  t.imu_seq_echo = c->sens.imu_seq;
  t.wheel_seq_echo = c->sens.wheel_seq;
  t.sample_time_echo = c->sens.imu_stamp_us & 0xFFFFFFu;
  send_frame(c, SPARKY_CAN_DRIVE_TORQUE_FRAME_ID, sparky_can_drive_torque_pack(d, &t, sizeof d), d);
}

static void send_telemetry_forces(fw_core *c, const sparky_state *s, int v) {
  uint8_t d[8];
  struct sparky_can_telemetry_forces_t f;
  memset(&f, 0, sizeof f);
  f.f_lx = or_invalid(v, FW_ENC_F_LX(sat(s->F_Lx_N, FORCE_LIM)));
  f.f_ly = or_invalid(v, FW_ENC_F_LY(sat(s->F_Ly_N, FORCE_LIM)));
  f.f_ox = or_invalid(v, FW_ENC_F_OX(sat(s->F_Ox_N, FORCE_LIM)));
  f.f_oy = or_invalid(v, FW_ENC_F_OY(sat(s->F_Oy_N, FORCE_LIM)));
  send_frame(c, SPARKY_CAN_TELEMETRY_FORCES_FRAME_ID,
             sparky_can_telemetry_forces_pack(d, &f, sizeof d), d);
}

static void send_telemetry_margins_a(fw_core *c, const sparky_state *s, int v) {
  uint8_t d[8];
  struct sparky_can_telemetry_margins_a_t a;
  memset(&a, 0, sizeof a);
  a.margin_floor = or_invalid(v, FW_ENC_MARGIN_FLOOR(sat(s->margins.floor_N, FORCE_LIM)));
  a.margin_contact = or_invalid(v, FW_ENC_MARGIN_CONTACT(sat(s->margins.contact_N, FORCE_LIM)));
  a.margin_contact_dir =
      or_invalid(v, FW_ENC_MARGIN_CONTACT_DIR(sat(s->margins.contact_dir_N, FORCE_LIM)));
  a.margin_slip = or_invalid(v, FW_ENC_MARGIN_SLIP(sat(s->margins.slip_N, FORCE_LIM)));
  send_frame(c, SPARKY_CAN_TELEMETRY_MARGINS_A_FRAME_ID,
             sparky_can_telemetry_margins_a_pack(d, &a, sizeof d), d);
}

static void send_telemetry_margins_b(fw_core *c, const sparky_state *s, int v) {
  uint8_t d[8];
  struct sparky_can_telemetry_margins_b_t b;
  memset(&b, 0, sizeof b);
  b.margin_tip_front =
      or_invalid(v, FW_ENC_MARGIN_TIP_FRONT(sat(s->margins.tip_front_Nm, MOMENT_LIM)));
  b.margin_tip_back =
      or_invalid(v, FW_ENC_MARGIN_TIP_BACK(sat(s->margins.tip_back_Nm, MOMENT_LIM)));
  b.margin_torque = or_invalid(v, FW_ENC_MARGIN_TORQUE(sat(s->margins.torque_Nm, TORQUE_LIM)));
  b.margin_stick = or_invalid(v, FW_ENC_MARGIN_STICK(sat(s->margins.stick_N, FORCE_LIM)));
  send_frame(c, SPARKY_CAN_TELEMETRY_MARGINS_B_FRAME_ID,
             sparky_can_telemetry_margins_b_pack(d, &b, sizeof d), d);
}

static void send_telemetry_range(fw_core *c) {
  uint8_t d[8];
  struct sparky_can_telemetry_range_t r;
  memset(&r, 0, sizeof r);
  int ev = eval_valid(c);
  r.torque_lo = or_invalid(ev, FW_ENC_TORQUE_LO(sat(c->out.range.lo_Nm, TORQUE_LIM)));
  r.torque_hi = or_invalid(ev, FW_ENC_TORQUE_HI(sat(c->out.range.hi_Nm, TORQUE_LIM)));
  r.lo_bits = (uint16_t)(c->out.range.lo_bits & 0x3FFFu);
  r.hi_bits = (uint16_t)(c->out.range.hi_bits & 0x3FFFu);
  send_frame(c, SPARKY_CAN_TELEMETRY_RANGE_FRAME_ID,
             sparky_can_telemetry_range_pack(d, &r, sizeof d), d);
}

static void send_telemetry_status(fw_core *c, const sparky_state *s) {
  uint8_t d[8];
  struct sparky_can_telemetry_status_t ts;
  memset(&ts, 0, sizeof ts);
  ts.forward_flags = (uint16_t)(s->flags & 0x3FFFu);
  ts.eval_flags = (uint16_t)(c->out.flags & 0x3FFFu);
  ts.tlm_seq = (uint8_t)(c->tlm_seq - 1u); /* the last TelemetryTorque sent */
  ts.uptime_ms = c->uptime_ms & 0xFFFFFFu; /* modulo 2^24, as the DBC says */
  send_frame(c, SPARKY_CAN_TELEMETRY_STATUS_FRAME_ID,
             sparky_can_telemetry_status_pack(d, &ts, sizeof d), d);
}

/* The telemetry group; returns 1 when its TelemetryTorque went out. */
static int send_telemetry(fw_core *c) {
  const sparky_state *s = fw_core_forward(c);
  /* With every divider 1 (the default) the group sends every frame
   * without a look at the dividers: the tick that sends is the dearest of
   * the quiet ones (docs/mcu-costs.md). */
  int every = c->div_all_one;
  int torque_sent = every || periodic_due(c, FW_PER_TLM_TORQUE);
  if (torque_sent) {
    send_telemetry_torque(c);
  }
  int v = fwd_valid(s);
  if (every || periodic_due(c, FW_PER_TLM_FORCES)) {
    send_telemetry_forces(c, s, v);
  }
  if (every || periodic_due(c, FW_PER_TLM_MARGINS_A)) {
    send_telemetry_margins_a(c, s, v);
  }
  if (every || periodic_due(c, FW_PER_TLM_MARGINS_B)) {
    send_telemetry_margins_b(c, s, v);
  }
  if (every || periodic_due(c, FW_PER_TLM_RANGE)) {
    send_telemetry_range(c);
  }
  if (every || periodic_due(c, FW_PER_TLM_STATUS)) {
    send_telemetry_status(c, s);
  }
  return torque_sent;
}

/* ------------------------------------------------------------------------ */
/* The tick                                                                 */
/* ------------------------------------------------------------------------ */

fw_config fw_config_default(uint8_t node_id, uint32_t tick_hz) {
  fw_config cfg;
  cfg.node_id = node_id;
  cfg.tick_hz = tick_hz;
  cfg.watchdog_s = R(0.1);
  cfg.timeout_action = FW_TIMEOUT_ZERO;
  cfg.stop_ramp_Nmps = R(100.0);
  cfg.telemetry_hz = (sparky_real)tick_hz < R(100.0) ? (sparky_real)tick_hz : R(100.0);
  cfg.heartbeat_hz = (sparky_real)tick_hz < R(10.0) ? (sparky_real)tick_hz : R(10.0);
  cfg.reply_on_command = 0u;
  cfg.boot_node_id = 0u;
  cfg.sensors_required = 0u;
  for (unsigned k = 0; k < 4u; ++k) {
    cfg.ctrl_K[k] = R(0.0);
  }
  cfg.ctrl_accel_max_mps2 = R(0.5);
  cfg.ctrl_scenario = (uint8_t)FW_SCENARIO_DRIVE;
  cfg.push_arm_rad = R(1.0);
  cfg.push_distance_m = R(1.0);
  cfg.sensor_max_age_ticks = (uint16_t)FW_SENSOR_MAX_AGE_TICKS;
  for (unsigned k = 0; k < FW_PER_COUNT; ++k) {
    cfg.div[k] = 1u;
  }
  return cfg;
}

int fw_core_init(fw_core *c, const fw_hw *hw, const fw_config *cfg, const sparky_params *params,
                 const fw_identity *ident) {
  if (c == NULL || hw == NULL || cfg == NULL || params == NULL || hw->send == NULL ||
      hw->receive == NULL || hw->now_us == NULL || hw->set_torque == NULL) {
    return -1;
  }
  memset(c, 0, sizeof *c);
  c->hw = *hw;
  c->cfg = *cfg;
  c->params = *params;
  fw_core_params_changed(c);
  if (ident != NULL) {
    c->ident = *ident;
  }
  c->state = FW_STATE_BOOT;
  c->cmd.mode = FW_MODE_IDLE;
  c->cmd.contact_mode = SPARKY_MODE_PUSH;
  c->cmd.dir = 0;
  c->cmd.theta_rad = R(1.5707963267948966);
  c->cmd.phi_rad = R(0.0);
  return 0;
}

void fw_core_params_changed(fw_core *c) {
  /* Invalid parameters leave a harmless model that flags every result
   * SPARKY_FLAG_PARAMS; the fault itself comes from fw_model_check_bits(). */
  (void)sparky_model_init(&c->model, &c->params);
  model_replaced(c);
  configure_ctrl(c);
}

static void boot(fw_core *c) {
  c->boot_us = c->now_us;
  c->last_now_us = c->now_us;
  fw_core_params_changed(c); /* params may have been written since fw_core_init() */
  uint32_t bits = fw_model_check_bits(&c->params, c->model.check_bits); /* checked once, just now */
  int cfg_bad = fw_config_check(&c->cfg) != 0;
  if (cfg_bad) {
    /* Keep running with sane periods so the fault can be reported. */
    fw_config d = fw_config_default(
        c->cfg.node_id >= 1u && c->cfg.node_id <= 63u ? c->cfg.node_id : 63u,
        c->cfg.tick_hz >= 1u && c->cfg.tick_hz <= 10000u ? c->cfg.tick_hz : 1000u);
    c->cfg = d;
    configure_ctrl(c); /* the defaults' gains (none), not the rejected ones */
  }
  update_periods(c);
  c->next_hb_us = c->now_us;
  c->next_tlm_us = c->now_us + c->tlm_period_us / 2u; /* apart: periodic() */
  send_version(c);
  if (c->have_store) {
    send_store_reply(c, 0u, STORE_OP_BOOT, (fw_store_status)c->store.status);
  }
  if (bits != 0u || cfg_bad) {
    raise_fault(c, FW_FAULT_PARAMS, cfg_bad ? 0x80000000u : bits);
  } else {
    c->state = FW_STATE_IDLE;
  }
}

/* Uptime in ms (modulo 2^32), counted per tick in 32 bits: no 64-bit
 * division unless the node stood still for more than 35 min (a stopped
 * sparky-fw, a halted core), which still counts exactly. */
static void count_uptime(fw_core *c) {
  uint64_t d = c->now_us - c->last_now_us;
  uint32_t d32 = d > 0x7FFFFFFFu ? 0x7FFFFFFFu : (uint32_t)d;
  if (d == d32) {
    uint32_t tot = c->uptime_rem_us + d32;
    c->uptime_ms += tot / 1000u;
    c->uptime_rem_us = tot % 1000u;
  } else {
    uint64_t tot = c->uptime_rem_us + d;
    c->uptime_ms += (uint32_t)(tot / 1000u); /* the low 32 bits: the count wraps */
    c->uptime_rem_us = (uint32_t)(tot % 1000u);
  }
  c->last_now_us = c->now_us;
  c->dt_us = d32; /* saturated: the stop ramp only needs "long enough" */
}

static void read_frames(fw_core *c) {
  fw_frame f;
  unsigned n = 0;
  while (n < FW_RX_HANDLE_MAX && c->hw.receive(c->hw.ctx, &f) == 1) {
    handle_frame(c, &f);
    ++n;
  }
  if (n < FW_RX_HANDLE_MAX) {
    return;
  }
  for (unsigned i = 0; i < FW_RX_DRAIN_MAX && c->hw.receive(c->hw.ctx, &f) == 1; ++i) {
    if (is_estop(c, &f)) {
      handle_estop(c, &f); /* obeyed (not an overrun), not decoded (not handled) */
    } else {
      reject(c, FW_REJ_OVERRUN);
    }
  }
}

static void update_bus(fw_core *c) {
  if (c->hw.bus_status != NULL) {
    c->hw.bus_status(c->hw.ctx, &c->bus);
  }
  if (c->bus.bus_off && !c->bus_off_prev) {
    raise_fault(c, FW_FAULT_BUS_OFF, c->bus.bus_off_count);
  }
  c->bus_off_prev = c->bus.bus_off;
}

static void watchdog(fw_core *c) {
  if (!c->have_seq && c->state != FW_STATE_ACTIVE) {
    return;
  }
  uint64_t age_us = c->now_us - c->last_cmd_us;
  if (age_us < c->wd_limit_us) {
    return;
  }
  c->have_seq = 0u; /* session over: the next Command may use any Seq */
  if (c->state == FW_STATE_ACTIVE) {
    c->wd_expired = 1u;
    uint32_t age32 = age_us > 0xFFFFFFFFu ? 0xFFFFFFFFu : (uint32_t)age_us;
    int was_closed = c->cmd.mode == FW_MODE_VELOCITY;
    raise_fault(c, FW_FAULT_WATCHDOG, age32 / 1000u); /* 32-bit division: hardware on the MCU */
    c->cmd.mode = FW_MODE_IDLE;
    if (was_closed) {
      /* a balancing robot falls at torque 0: stop, balancing (fw_core.h) */
      c->balancing = 1u;
      c->ramping = 0u;
      if (c->cfg.ctrl_scenario == FW_SCENARIO_PUSH) {
        /* the supervisor stops: balance where the reference is, on the
         * ramp of drive mode (backing away may have lowered it) */
        c->ctrl_cfg.accel_max_mps2 = c->cfg.ctrl_accel_max_mps2;
        (void)sparky_ctrl_set_phase(&c->ctrl, SPARKY_CTRL_BALANCE);
      }
    }
  }
}

/* c->out becomes the evaluation of c->cmd (kept while neither changed). */
static void evaluate_command(fw_core *c) {
  if (!c->out_cached || !same_setpoint(&c->out_cmd, &c->cmd)) {
    evaluate_setpoint(c, &c->cmd);
  }
}

/* The forward solution at the applied torque, on the linearisation the
 * range came from: a torque clamped to an end of the range is exactly
 * feasible.  Only telemetry (and a port, through this call) reads it, so it
 * is computed when a frame needs it, not in every tick whose torque changed,
 * and kept while the linearisation and the torque are: a pure function of
 * them, the same numbers as an evaluation in control() would give.  Its
 * flags travel in TelemetryStatus; numbers it flags invalid are not sent as
 * values (or_invalid). */
const sparky_state *fw_core_forward(fw_core *c) {
  evaluate_command(c);
  if (!c->st_cached || !same_real(c->st_torque_Nm, c->torque_Nm)) {
    (void)sparky_linear_evaluate(&c->out.lin, c->torque_Nm, &c->st); /* its flags are st.flags */
    c->st_torque_Nm = c->torque_Nm;
    c->st_cached = 1u;
  }
  return &c->st;
}

/* One sample of the closed loop (velocity mode, balanced stop). */
static void control_closed_loop(fw_core *c) {
  sparky_ctrl_meas z = ctrl_meas(c);
  /* field by field: a memset of it is a library call at this size, which
   * the tick's fixed-cost trace does not follow */
  sparky_ctrl_setpoint sp;
  sp.v_mps = c->balancing ? R(0.0) : c->cmd.setpoint;
  sp.v_plan_mps = R(0.0);
  sp.T_ff_Nm = R(0.0);
  sp.T_box_Nm = R(0.0);
  sp.range.lo_Nm = R(0.0);
  sp.range.hi_Nm = R(0.0);
  sp.range.lo_bits = 0u;
  sp.range.hi_bits = 0u;
  sp.range.flags = 0u;
  uint32_t f = c->cfg.ctrl_scenario == FW_SCENARIO_PUSH && !c->balancing
                   ? sparky_ctrl_push_step(&c->push_plan, &c->params, &c->ctrl_cfg, &c->ctrl,
                                           &c->push, &z, &sp, &c->ctrl_out)
                   : sparky_ctrl_step(&c->ctrl_cfg, &c->ctrl, &z, &sp, &c->ctrl_out);
  if (f & SPARKY_FLAGS_INVALID) {
    raise_fault(c, FW_FAULT_NUMERIC, f);
    c->cmd.mode = FW_MODE_IDLE;
    c->torque_Nm = R(0.0);
    return;
  }
  c->torque_Nm = c->ctrl_out.torque_Nm;
}

static void control(fw_core *c) {
  evaluate_command(c);
  if (closed_loop(c)) {
    control_closed_loop(c);
    if (closed_loop(c)) {
      c->hw.set_torque(c->hw.ctx, c->torque_Nm);
      return;
    }
  }
  if (c->state == FW_STATE_ACTIVE) {
    if (c->out.flags != 0u) {
      raise_fault(c, FW_FAULT_NUMERIC, c->out.flags);
    } else {
      c->torque_Nm = c->out.torque_Nm;
    }
  }
  if (c->state != FW_STATE_ACTIVE) {
    if (c->ramping) {
      /* By the time since the previous tick: late ticks do not slow the stop. */
      sparky_real step = c->cfg.stop_ramp_Nmps * (sparky_real)c->dt_us * R(1.0e-6);
      sparky_real t = c->torque_Nm;
      t = t > step ? t - step : (t < -step ? t + step : R(0.0));
      /* T_max may have been lowered by a ParamSet during the stop. */
      sparky_real lim = c->params.T_max_Nm;
      t = t > lim ? lim : (t < -lim ? -lim : t);
      c->torque_Nm = t;
      c->ramping = (uint8_t)(t != R(0.0));
    } else {
      c->torque_Nm = R(0.0);
    }
  }
  c->hw.set_torque(c->hw.ctx, c->torque_Nm);
}

/* Both groups in one tick would be 14 frames: 1.8 ms of a 1 Mbit/s bus from
 * one node, and the dearest tick that only sends.  boot() starts telemetry
 * half a period after the heartbeat, which keeps them apart with the
 * defaults; for rates set later, a telemetry group due in a heartbeat tick
 * waits for the next tick (it carries its own UptimeMs), unless it waited in
 * the previous one or its period is under two ticks (waiting would cost it a
 * period: due() restarts a schedule that fell a period behind). */
static int telemetry_waits(const fw_core *c, int heartbeat_now) {
  return heartbeat_now && c->tlm_period_us != 0u && !c->tlm_waited && c->now_us >= c->next_tlm_us &&
         c->cfg.tick_hz != 0u && c->tlm_period_us >= 2000000u / c->cfg.tick_hz;
}

static void periodic(fw_core *c) {
  int hb = due(c->now_us, &c->next_hb_us, c->hb_period_us);
  if (hb) {
    send_heartbeat_group(c);
  }
  int tlm_waits = telemetry_waits(c, hb);
  c->tlm_waited = (uint8_t)tlm_waits;
  if (!tlm_waits && c->tlm_period_us != 0u && due(c->now_us, &c->next_tlm_us, c->tlm_period_us)) {
    if (send_telemetry(c)) {
      c->reply_due = 0u; /* the periodic TelemetryTorque already carries the echo */
    }
  }
  if (c->reply_due) {
    send_telemetry_torque(c);
    c->reply_due = 0u;
  }
  if (c->cfg.sensors_required || closed_loop(c)) {
    send_drive_torque(c);
  }
}

void fw_core_port_report(fw_core *c, const fw_tick_report *r) {
  if (c != NULL && r != NULL) {
    c->port = *r;
  }
}

void fw_core_tick(fw_core *c) {
  uint32_t c0 = c->hw.cycles != NULL ? c->hw.cycles(c->hw.ctx) : 0u;
  c->tx_this_tick = 0u;
  c->now_us = c->hw.now_us(c->hw.ctx);
  if (c->state == FW_STATE_BOOT) {
    boot(c);
  }
  count_uptime(c);
  update_bus(c);
  read_frames(c);
  update_bus(c); /* a link lost while receiving counts in this tick */
  commit_command(c);
  watchdog(c);
  /* A node without a board sensor, a sensor frame or sensors_required has
   * nothing fresh and nothing to check: one test per tick. */
  if (c->sens_on) {
    update_sensors(c);
    check_sensors(c);
  }
  control(c);
  periodic(c);
  c->ticks++;
  uint32_t c1 = c->hw.cycles != NULL ? c->hw.cycles(c->hw.ctx) : 0u;
  c->tick_cycles = c1 - c0;
  if (c->tick_cycles > c->tick_cycles_max) {
    c->tick_cycles_max = c->tick_cycles;
  }
}
