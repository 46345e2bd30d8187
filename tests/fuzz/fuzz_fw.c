/*
 * fuzz_fw.c - libFuzzer target: the firmware core (firmware/core/fw_core.h)
 * fed arbitrary sequences of CAN frames, clock steps, bus events and
 * transmit failures, with invariant checks after every tick.
 *
 * Built twice: fuzz_fw (core and library in double) and fuzz_fw_f32 (float,
 * as on the Cortex-M4F).
 *
 * Input layout: a configuration header (node id, tick rate, timeout action,
 * reply-on-command, telemetry rate, an optional parameter tweak), then
 * events until the bytes run out (at most MAX_EVENTS), each one op byte and
 * its payload; see the switch in LLVMFuzzerTestOneInput.  Frames come both
 * well formed (packed with the generated code, so the fuzzer reaches the
 * ACTIVE state and the clamp) and as raw bytes (any id, dlc, flags).
 *
 * Invariants after every tick:
 *   - set_torque() called exactly once, with a finite value, |T| <= T_max of
 *     the parameters in force and <= FW_TORQUE_MAX_NM;
 *   - the state is one of BOOT..ESTOP, and BOOT only before the first tick;
 *   - the torque is 0 in every state but ACTIVE, except a controlled stop
 *     (FAULT after a watchdog with the ramp action), which never grows;
 *   - ACTIVE: the torque lies in the feasible interval of the evaluation
 *     (0 if infeasible), the evaluation has no invalid flags, and the last
 *     accepted Command is younger than the watchdog;
 *   - ESTOP: torque 0; an Estop handled this tick (and no ClearFaults after
 *     it) leaves the core in ESTOP;
 *   - receive() called at most FW_RX_HANDLE_MAX + FW_RX_DRAIN_MAX times,
 *     send() at most FW_TX_MAX_PER_TICK; every frame sent is a standard
 *     8-byte data frame with the core's node id;
 *   - counters never decrease; rejects + frames ignored can only grow by
 *     what was received; ticks counts the ticks;
 *   - a tick in which the setpoint, the parameters and the state did not
 *     change (and no ramp runs) applies the same torque as the tick before:
 *     rejected frames never change the torque.
 */
#include <math.h>

#include "fuzz_common.h"
#include "fw_core.h"
#include "sparky_can.h"
#include "sparky_params_default.h"

#define RX_CAP 512u
#define MAX_EVENTS 4000u

typedef struct fake {
  fw_frame rx[RX_CAP];
  unsigned head, count;
  uint64_t now_us;
  fw_bus_status bus;
  int tx_fail;
  uint8_t node_id;
  /* per tick */
  unsigned rx_calls, rx_taken, tx_calls, torque_calls;
  sparky_real torque;
  /* the frames taken from the queue this tick, for the Estop invariant */
  fw_frame taken[FW_RX_HANDLE_MAX + FW_RX_DRAIN_MAX];
} fake;

static int hw_send(void *ctx, const fw_frame *f) {
  fake *k = ctx;
  k->tx_calls++;
  FUZZ_REQUIRE(f->dlc == 8u && f->flags == 0u && f->id <= 0x7FFu, "sent id 0x%x dlc %u flags %u",
               (unsigned)f->id, (unsigned)f->dlc, (unsigned)f->flags);
  FUZZ_REQUIRE(((f->id >> FW_NODE_SHIFT) & FW_NODE_MAX) == k->node_id, "sent id 0x%x, node %u",
               (unsigned)f->id, (unsigned)k->node_id);
  return k->tx_fail ? -1 : 0;
}

static int hw_receive(void *ctx, fw_frame *f) {
  fake *k = ctx;
  k->rx_calls++;
  if (k->count == 0u) {
    return 0;
  }
  *f = k->rx[k->head];
  if (k->rx_taken < sizeof k->taken / sizeof k->taken[0]) {
    k->taken[k->rx_taken] = *f;
  }
  k->rx_taken++;
  k->head = (k->head + 1u) % RX_CAP;
  k->count--;
  return 1;
}

static uint64_t hw_now(void *ctx) { return ((fake *)ctx)->now_us; }

static void hw_torque(void *ctx, sparky_real t) {
  fake *k = ctx;
  k->torque_calls++;
  k->torque = t;
}

static uint32_t hw_cycles(void *ctx) { return (uint32_t)((fake *)ctx)->now_us; }

static void hw_bus(void *ctx, fw_bus_status *st) { *st = ((fake *)ctx)->bus; }

static void push(fake *k, uint32_t id, uint8_t dlc, uint8_t flags, const uint8_t data[8]) {
  if (k->count == RX_CAP) {
    k->bus.rx_lost++; /* as a driver would: the queue is full */
    return;
  }
  fw_frame *f = &k->rx[(k->head + k->count) % RX_CAP];
  f->id = id;
  f->dlc = dlc;
  f->flags = flags;
  memcpy(f->data, data, 8);
  k->count++;
}

static uint32_t node_id_of(const fake *k, uint32_t frame_id_node1) {
  return FW_FRAME_ID(k->node_id, frame_id_node1);
}

/* A float worth sending as a parameter value. */
static float take_value(fuzz_reader *r) {
  static const float special[] = {0.0f,     -0.0f, 1.0f,   -1.0f,  0.5f,    1e-3f,
                                  9.99e-4f, 1e6f,  1.1e6f, 300.0f, 301.0f,  30.0f,
                                  5.0f,     1e-9f, 60.0f,  0.1f,   10000.0f};
  uint8_t kind = fuzz_u8(r);
  if (kind < 64u) {
    float v;
    uint32_t bits = fuzz_u32(r);
    memcpy(&v, &bits, sizeof v);
    return v; /* NaN, infinities, subnormals, anything */
  }
  if (kind < 160u) {
    return special[kind % (sizeof special / sizeof special[0])];
  }
  return (float)(int16_t)fuzz_u16(r) / 100.0f;
}

static void push_command(fake *k, fuzz_reader *r, uint8_t *auto_seq) {
  struct sparky_can_command_t m;
  uint8_t d[8];
  sparky_can_command_init(&m);
  uint8_t b = fuzz_u8(r);
  m.mode = (uint8_t)(b % 4u); /* 3 is out of range */
  m.contact_mode = (uint8_t)((b >> 2) % 4u);
  m.direction = (uint8_t)((b >> 4) % 4u);
  if (b & 0x40u) {
    m.seq = fuzz_u8(r); /* any sequence number: repeats and jumps back */
  } else {
    m.seq = ++*auto_seq;
  }
  uint8_t v = fuzz_u8(r);
  m.torque_setpoint = (int16_t)((v & 1u) ? (int16_t)fuzz_u16(r) : (int16_t)((int8_t)v * 40));
  m.accel_setpoint = m.torque_setpoint;
  m.theta = (v & 2u) ? fuzz_u16(r) : (uint16_t)(9000u + (unsigned)fuzz_u8(r) * 40u);
  m.phi = (v & 4u) ? (int16_t)fuzz_u16(r) : (int16_t)(int8_t)fuzz_u8(r) * 20;
  if (sparky_can_command_pack(d, &m, sizeof d) < 0) {
    return;
  }
  push(k, node_id_of(k, SPARKY_CAN_COMMAND_FRAME_ID), 8u, 0u, d);
}

typedef struct snapshot {
  fw_state state;
  fw_command cmd;
  sparky_params params;
  sparky_real torque;
  uint8_t ramping;
  uint32_t rejects[FW_REJ_COUNT];
  uint32_t frames_handled, tx_failures;
  uint64_t ticks;
} snapshot;

static void take_snapshot(const fw_core *c, const fake *k, snapshot *s) {
  memset(s, 0, sizeof *s);
  s->state = c->state;
  s->cmd = c->cmd;
  s->params = c->params;
  s->torque = k->torque;
  s->ramping = c->ramping;
  memcpy(s->rejects, c->rejects, sizeof s->rejects);
  s->frames_handled = c->frames_handled;
  s->tx_failures = c->tx_failures;
  s->ticks = c->ticks;
}

static int same_command(const fw_command *a, const fw_command *b) {
  return a->mode == b->mode && a->contact_mode == b->contact_mode && a->dir == b->dir &&
         memcmp(&a->setpoint, &b->setpoint, sizeof a->setpoint) == 0 &&
         memcmp(&a->theta_rad, &b->theta_rad, sizeof a->theta_rad) == 0 &&
         memcmp(&a->phi_rad, &b->phi_rad, sizeof a->phi_rad) == 0;
}

static int is_estop_frame(const fake *k, const fw_frame *f) {
  return f->flags == 0u && f->dlc == 8u &&
         (f->id == SPARKY_CAN_ESTOP_BROADCAST_FRAME_ID ||
          f->id == node_id_of(k, SPARKY_CAN_ESTOP_FRAME_ID));
}

static int is_clear_frame(const fake *k, const fw_frame *f) {
  return f->id == node_id_of(k, SPARKY_CAN_CLEAR_FAULTS_FRAME_ID);
}

/* Equal bit for bit (as reals compare; no NaN reaches these). */
static int same_eval(const fw_eval *a, const fw_eval *b) {
  return a->torque_req_Nm == b->torque_req_Nm && a->torque_Nm == b->torque_Nm &&
         a->limiter_bits == b->limiter_bits && a->flags == b->flags && a->dir == b->dir &&
         a->range.lo_Nm == b->range.lo_Nm && a->range.hi_Nm == b->range.hi_Nm &&
         a->range.flags == b->range.flags && a->range.lo_bits == b->range.lo_bits &&
         a->range.hi_bits == b->range.hi_bits;
}

static int same_state(const sparky_state *a, const sparky_state *b) {
  const sparky_margins *g = &a->margins, *h = &b->margins;
  return a->flags == b->flags && a->a_mps2 == b->a_mps2 && a->N_x_N == b->N_x_N &&
         a->N_y_N == b->N_y_N && a->F_Wx_N == b->F_Wx_N && a->F_Wy_N == b->F_Wy_N &&
         a->F_Lx_N == b->F_Lx_N && a->F_Ly_N == b->F_Ly_N && a->F_Ox_N == b->F_Ox_N &&
         a->F_Oy_N == b->F_Oy_N && a->x_p_m == b->x_p_m && a->h_L_m == b->h_L_m &&
         g->floor_N == h->floor_N && g->contact_N == h->contact_N &&
         g->contact_dir_N == h->contact_dir_N && g->tip_front_Nm == h->tip_front_Nm &&
         g->tip_back_Nm == h->tip_back_Nm && g->slip_N == h->slip_N &&
         g->torque_Nm == h->torque_Nm && g->stick_N == h->stick_N;
}

static void tick_and_check(fw_core *c, fake *k, const snapshot *before, int first) {
  k->rx_calls = k->rx_taken = k->tx_calls = k->torque_calls = 0u;
  fw_core_tick(c);
  sparky_real T = k->torque;
  if (getenv("FUZZ_DUMP") != NULL) { /* to read a reproducer: FUZZ_DUMP=1 fuzz_fw FILE */
    fprintf(stderr,
            "tick %llu t %llu us: state %d torque %.9g T_max %.9g ramping %u rx %u tx %u "
            "cmd mode %u seq %u rejects",
            (unsigned long long)c->ticks, (unsigned long long)c->now_us, (int)c->state, (double)T,
            (double)c->params.T_max_Nm, (unsigned)c->ramping, k->rx_taken, k->tx_calls,
            (unsigned)c->cmd.mode, (unsigned)c->cmd.seq);
    for (int i = 0; i < FW_REJ_COUNT; ++i) {
      fprintf(stderr, " %u", (unsigned)c->rejects[i]);
    }
    fputc('\n', stderr);
  }
  FUZZ_REQUIRE(k->torque_calls == 1u, "set_torque called %u times", k->torque_calls);
  FUZZ_REQUIRE(isfinite(T), "torque %g", (double)T);
  int params_ok = sparky_params_check(&c->params) == 0u;
  /* The core's checked model follows its parameters (re-initialised on every
   * change): the same set when valid, the flagged harmless set when not. */
  FUZZ_REQUIRE(
      params_ok ? (c->model.flags == 0u && memcmp(&c->model.p, &c->params, sizeof c->params) == 0)
                : c->model.flags == SPARKY_FLAG_PARAMS,
      "model out of step with the parameters (model flags 0x%x, params %s)",
      (unsigned)c->model.flags, params_ok ? "valid" : "invalid");
  FUZZ_REQUIRE(params_ok || T == 0, "invalid parameters (boot fault) and torque %g", (double)T);
  FUZZ_REQUIRE(!params_ok || fabs((double)T) <= (double)c->params.T_max_Nm,
               "|torque| %.9g > T_max %.9g (state %d, ramping %u)", (double)T,
               (double)c->params.T_max_Nm, (int)c->state, (unsigned)c->ramping);
  FUZZ_REQUIRE(fabs((double)T) <= FW_TORQUE_MAX_NM, "|torque| %g > %g", (double)T,
               FW_TORQUE_MAX_NM);
  FUZZ_REQUIRE(T == c->torque_Nm, "set_torque %g, core says %g", (double)T, (double)c->torque_Nm);
  FUZZ_REQUIRE(c->state >= FW_STATE_BOOT && c->state <= FW_STATE_ESTOP, "state %d", (int)c->state);
  FUZZ_REQUIRE(c->state != FW_STATE_BOOT, "still BOOT after a tick");
  /* fw_core.h's bound: the handling loop stops at its 16th frame and the
   * drain at its 64th without asking again; an empty answer ends either. */
  FUZZ_REQUIRE(k->rx_calls <= FW_RX_HANDLE_MAX + FW_RX_DRAIN_MAX, "receive() called %u times",
               k->rx_calls);
  FUZZ_REQUIRE(k->tx_calls <= FW_TX_MAX_PER_TICK, "send() called %u times", k->tx_calls);
  FUZZ_REQUIRE(c->ticks == before->ticks + 1u, "ticks %llu after %llu",
               (unsigned long long)c->ticks, (unsigned long long)before->ticks);
  FUZZ_REQUIRE(c->cmd.mode <= FW_MODE_ACCEL && c->cmd.contact_mode < SPARKY_MODE_COUNT &&
                   c->cmd.dir >= -1 && c->cmd.dir <= 1,
               "setpoint mode %u contact %u dir %d", (unsigned)c->cmd.mode,
               (unsigned)c->cmd.contact_mode, (int)c->cmd.dir);

  /* Counters: monotonic, and bounded by what arrived. */
  uint32_t grew = 0u;
  for (int i = 0; i < FW_REJ_COUNT; ++i) {
    FUZZ_REQUIRE(c->rejects[i] >= before->rejects[i], "rejects[%d] went down", i);
    grew += c->rejects[i] - before->rejects[i];
  }
  FUZZ_REQUIRE(c->frames_handled >= before->frames_handled, "frames_handled went down");
  FUZZ_REQUIRE(c->tx_failures >= before->tx_failures, "tx_failures went down");
  uint32_t handled = c->frames_handled - before->frames_handled;
  /* Each frame received is handled or drained at most once, and rejected at
   * most once (a malformed frame is rejected before or after it counts as
   * handled, depending on what is wrong with it). */
  uint32_t overrun = c->rejects[FW_REJ_OVERRUN] - before->rejects[FW_REJ_OVERRUN];
  FUZZ_REQUIRE(handled + overrun <= k->rx_taken, "handled %u + overrun %u > received %u",
               (unsigned)handled, (unsigned)overrun, k->rx_taken);
  FUZZ_REQUIRE(overrun <= FW_RX_DRAIN_MAX, "overrun %u in one tick", (unsigned)overrun);
  FUZZ_REQUIRE(grew <= k->rx_taken, "rejects grew by %u for %u frames received", (unsigned)grew,
               k->rx_taken);
  FUZZ_REQUIRE(k->tx_fail || c->tx_failures == before->tx_failures,
               "tx_failures grew while send() succeeded");

  /* Torque by state. */
  if (c->state == FW_STATE_ACTIVE) {
    FUZZ_REQUIRE(c->out.flags == 0u, "ACTIVE with invalid evaluation flags 0x%x",
                 (unsigned)c->out.flags);
    if (c->out.range.flags & SPARKY_FLAG_INFEASIBLE) {
      FUZZ_REQUIRE(T == 0, "ACTIVE, infeasible, torque %g", (double)T);
    } else {
      FUZZ_REQUIRE(c->out.range.lo_Nm <= T && T <= c->out.range.hi_Nm,
                   "ACTIVE torque %.9g outside [%.9g, %.9g]", (double)T, (double)c->out.range.lo_Nm,
                   (double)c->out.range.hi_Nm);
    }
    uint64_t limit = (uint64_t)(c->cfg.watchdog_s * (sparky_real)1.0e6 + (sparky_real)0.5);
    FUZZ_REQUIRE(c->now_us - c->last_cmd_us < limit,
                 "ACTIVE %llu us after the last Command (watchdog %llu us)",
                 (unsigned long long)(c->now_us - c->last_cmd_us), (unsigned long long)limit);
  } else if (c->state == FW_STATE_FAULT && c->ramping) {
    FUZZ_REQUIRE(fabs((double)T) <= fabs((double)before->torque), "ramp grew from %g to %g",
                 (double)before->torque, (double)T);
  } else {
    FUZZ_REQUIRE(T == 0, "state %d (ramping %u) with torque %g", (int)c->state,
                 (unsigned)c->ramping, (double)T);
  }

  /* The evaluation control() reused is what it would have computed afresh
   * (it is cached across ticks, and its linearisation across setpoints at one
   * configuration); the kept forward solution is the fresh one at the torque
   * it was computed for, and what Telemetry or a port reads (fw_core_forward,
   * on a copy: the core's own laziness stays under test) is the fresh one at
   * the applied torque. */
  {
    fw_eval fresh;
    fw_core_evaluate(&c->model, &c->cmd, &fresh);
    FUZZ_REQUIRE(same_eval(&fresh, &c->out),
                 "cached evaluation differs from a fresh one of the setpoint");
    sparky_state st;
    if (c->st_cached) {
      uint32_t fk = sparky_linear_evaluate(&fresh.lin, c->st_torque_Nm, &st);
      FUZZ_REQUIRE(fk == c->st.flags && same_state(&st, &c->st),
                   "kept forward solution differs from a fresh one at its torque %g",
                   (double)c->st_torque_Nm);
    }
    uint32_t ff = sparky_linear_evaluate(&fresh.lin, c->torque_Nm, &st);
    static fw_core copy;
    copy = *c;
    const sparky_state *got = fw_core_forward(&copy);
    FUZZ_REQUIRE(ff == got->flags && same_state(&st, got),
                 "forward solution differs from a fresh one at torque %g", (double)c->torque_Nm);
  }

  /* Estop obeyed in the tick it was received. */
  unsigned n = k->rx_taken < sizeof k->taken / sizeof k->taken[0]
                   ? k->rx_taken
                   : (unsigned)(sizeof k->taken / sizeof k->taken[0]);
  int estop = 0;
  for (unsigned i = 0; i < n; ++i) {
    if (is_estop_frame(k, &k->taken[i])) {
      estop = 1;
    } else if (is_clear_frame(k, &k->taken[i]) && i < FW_RX_HANDLE_MAX) {
      estop = 0;
    }
  }
  if (estop && !first) {
    FUZZ_REQUIRE(c->state == FW_STATE_ESTOP && T == 0, "Estop received, state %d torque %g",
                 (int)c->state, (double)T);
  }

  /* Same setpoint, parameters and state: same torque. */
  if (!first && c->state == before->state && !c->ramping && !before->ramping &&
      same_command(&c->cmd, &before->cmd) &&
      memcmp(&c->params, &before->params, sizeof c->params) == 0) {
    FUZZ_REQUIRE(memcmp(&T, &before->torque, sizeof T) == 0,
                 "torque changed from %.17g to %.17g with nothing changed (state %d)",
                 (double)before->torque, (double)T, (int)c->state);
  }
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size) {
  fuzz_reader r = fuzz_reader_init(data, size);
  static fake k; /* large: keep it off the stack */
  memset(&k, 0, sizeof k);
  uint8_t hdr = fuzz_u8(&r);
  k.node_id = (uint8_t)(1u + hdr % 63u);
  static const uint32_t rates[] = {1000u, 100u, 500u, 1u, 10000u, 250u, 3u, 2000u};
  uint32_t tick_hz = rates[(hdr >> 6) | ((fuzz_u8(&r) & 1u) << 2)];
  fw_config cfg = fw_config_default(k.node_id, tick_hz);
  uint8_t opt = fuzz_u8(&r);
  cfg.timeout_action = (uint8_t)(opt & 1u);
  cfg.reply_on_command = (uint8_t)((opt >> 1) & 1u);
  if (opt & 4u) {
    cfg.telemetry_hz = (sparky_real)0.0;
  }
  sparky_params params = SPARKY_PARAMS_DEFAULT_INIT;
  if (opt & 8u) { /* a bad or odd parameter set at boot */
    sparky_real *f = &params.m1_kg + (fuzz_u8(&r) % 15u);
    *f = (sparky_real)take_value(&r);
  }
  fw_hw hw = {&k,
              hw_send,
              hw_receive,
              hw_now,
              hw_torque,
              (opt & 16u) ? hw_cycles : NULL,
              (opt & 32u) ? hw_bus : NULL};
  fw_identity ident = {0x123456u};
  static fw_core c;
  FUZZ_REQUIRE(fw_core_init(&c, &hw, &cfg, &params, &ident) == 0, "fw_core_init failed");
  FUZZ_REQUIRE(c.state == FW_STATE_BOOT, "init state %d", (int)c.state);
  k.now_us = (uint64_t)fuzz_u32(&r);
  uint64_t period_us = 1000000u / tick_hz;
  uint8_t seq = 0;
  snapshot before;
  take_snapshot(&c, &k, &before);
  int first = 1;
  uint8_t zero[8] = {0};

  for (unsigned ev = 0; ev < MAX_EVENTS && r.n > 0; ++ev) {
    uint8_t op = fuzz_u8(&r);
    uint8_t d[8];
    switch (op % 12u) {
    case 0:
    case 1: /* a regular tick */
      k.now_us += period_us;
      tick_and_check(&c, &k, &before, first);
      first = 0;
      take_snapshot(&c, &k, &before);
      break;
    case 2: /* a tick after a clock jump (watchdog, stale commands) */
      k.now_us += (uint64_t)fuzz_u16(&r) * 64u;
      tick_and_check(&c, &k, &before, first);
      first = 0;
      take_snapshot(&c, &k, &before);
      break;
    case 3:
    case 4: push_command(&k, &r, &seq); break;
    case 5: { /* a raw frame: any id, length, flags, payload */
      uint16_t id = fuzz_u16(&r);
      uint8_t dl = fuzz_u8(&r);
      fuzz_take(&r, d, 8);
      uint32_t fid = (dl & 0x80u) ? (uint32_t)id & 0x7FFu : node_id_of(&k, id & FW_CMD_MASK);
      if ((dl & 0x60u) == 0x60u) {
        fid |= (uint32_t)fuzz_u16(&r) << 11; /* a 29-bit id */
      }
      push(&k, fid, (uint8_t)((dl & 0x10u) ? dl % 16u : 8u),
           (uint8_t)((dl >> 5) & 7u) & (uint8_t)~4u, d);
      break;
    }
    case 6: /* Estop, ours or broadcast */
      push(&k,
           (op & 0x10u) ? SPARKY_CAN_ESTOP_BROADCAST_FRAME_ID
                        : node_id_of(&k, SPARKY_CAN_ESTOP_FRAME_ID),
           8u, 0u, zero);
      break;
    case 7: { /* ClearFaults */
      struct sparky_can_clear_faults_t m;
      sparky_can_clear_faults_init(&m);
      m.clear_estop = (uint8_t)((op >> 4) & 1u);
      if (sparky_can_clear_faults_pack(d, &m, sizeof d) >= 0) {
        push(&k, node_id_of(&k, SPARKY_CAN_CLEAR_FAULTS_FRAME_ID), 8u, 0u, d);
      }
      break;
    }
    case 8: { /* ParamSet: a table id or any id, any value */
      struct sparky_can_param_set_t m;
      sparky_can_param_set_init(&m);
      uint8_t idb = fuzz_u8(&r);
      m.param_id = (idb & 0x80u) ? idb : fw_param_table[idb % FW_PARAM_COUNT].id;
      m.token = op;
      m.value = take_value(&r);
      if (sparky_can_param_set_pack(d, &m, sizeof d) >= 0) {
        push(&k, node_id_of(&k, SPARKY_CAN_PARAM_SET_FRAME_ID), 8u, 0u, d);
      }
      break;
    }
    case 9: /* ParamGet or VersionGet */
      memset(d, 0, sizeof d);
      d[0] = fuzz_u8(&r);
      push(&k,
           node_id_of(&k, (op & 0x10u) ? SPARKY_CAN_PARAM_GET_FRAME_ID
                                       : SPARKY_CAN_VERSION_GET_FRAME_ID),
           8u, 0u, d);
      break;
    case 10: { /* bus events */
      uint8_t b = fuzz_u8(&r);
      if (b & 1u) {
        k.bus.bus_off = (uint8_t)!k.bus.bus_off;
        k.bus.bus_off_count += k.bus.bus_off;
      }
      k.bus.tx_errors = (uint8_t)(b & 0xF0u);
      k.bus.rx_errors = (uint8_t)(b << 4);
      k.tx_fail = (b >> 1) & 1u;
      break;
    }
    default: { /* flood: many copies of one frame (another node's, ours, or garbage) */
      unsigned copies = fuzz_u8(&r);
      uint16_t id = fuzz_u16(&r);
      fuzz_take(&r, d, 8);
      for (unsigned i = 0; i < copies; ++i) {
        push(&k, (uint32_t)id & 0x7FFu, 8u, 0u, d);
      }
      break;
    }
    }
  }
  /* Always end with a tick, so every input checks at least one. */
  k.now_us += period_us;
  tick_and_check(&c, &k, &before, first);
  return 0;
}
