/* test_core.c - Check tests of the firmware core against a fake hardware
 * layer and a fake clock: state transitions, watchdog timing to the tick,
 * every bad-frame class, parameters, sequence counters, clamp and limiter
 * reports, periodic frame rates.  Built twice: double and float
 * (SPARKY_SINGLE) library builds. */
#include <check.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "fake_hw.h"
#include "fw_core.h"
#include "sparky_can.h"

#define FEQ(a, b, tol) ck_assert_double_eq_tol((double)(a), (double)(b), (double)(tol))
#include "sparky_params_default.h"

#define NODE 1u
#define TICK_HZ 1000u
#define TICK_US 1000u

#if SPARKY_REAL_IS_FLOAT
#define TOL 1e-3
#else
#define TOL 1e-9
#endif

static fake_hw hw;
static fw_core core;

static uint32_t id_of(uint32_t frame_id_node1) { return FW_FRAME_ID(NODE, frame_id_node1); }

static void setup_with(const fw_config *cfg, const sparky_params *p) {
  fake_init(&hw);
  fw_hw t = fake_table(&hw);
  fw_identity ident = {0x123456u};
  ck_assert_int_eq(fw_core_init(&core, &t, cfg, p, &ident), 0);
}

static void setup(void) {
  fw_config cfg = fw_config_default(NODE, TICK_HZ);
  sparky_params p = SPARKY_PARAMS_DEFAULT_INIT;
  setup_with(&cfg, &p);
}

/* One tick at the current time, then advance the clock by one period. */
static void tick(void) {
  fw_core_tick(&core);
  hw.now_us += TICK_US;
}

static void ticks(unsigned n) {
  for (unsigned i = 0; i < n; ++i) {
    tick();
  }
}

static void push8(uint32_t frame_id_node1, const uint8_t d[8]) {
  fake_push(&hw, id_of(frame_id_node1), d, 8, 0);
}

static void send_cmd(uint8_t mode, double setpoint, double theta, double phi, uint8_t contact,
                     uint8_t dir, uint8_t seq) {
  struct sparky_can_command_t m;
  uint8_t d[8];
  sparky_can_command_init(&m);
  m.mode = mode;
  m.contact_mode = contact;
  m.direction = dir;
  m.seq = seq;
  if (mode == FW_MODE_TORQUE) {
    m.torque_setpoint = sparky_can_command_torque_setpoint_encode((float)setpoint);
  } else if (mode == FW_MODE_ACCEL) {
    m.accel_setpoint = sparky_can_command_accel_setpoint_encode((float)setpoint);
  }
  m.theta = sparky_can_command_theta_encode((float)theta);
  m.phi = sparky_can_command_phi_encode((float)phi);
  ck_assert_int_eq(sparky_can_command_pack(d, &m, 8), 8);
  push8(SPARKY_CAN_COMMAND_FRAME_ID, d);
}

/* Torque command at theta = 1.2 rad, phi = 0.1 rad, push, forward. */
static void torque_cmd(double T, uint8_t seq) { send_cmd(FW_MODE_TORQUE, T, 1.2, 0.1, 0, 1, seq); }

static void param_set(uint8_t id, float v, uint8_t token) {
  struct sparky_can_param_set_t m;
  uint8_t d[8];
  sparky_can_param_set_init(&m);
  m.param_id = id;
  m.token = token;
  m.value = v;
  ck_assert_int_eq(sparky_can_param_set_pack(d, &m, 8), 8);
  push8(SPARKY_CAN_PARAM_SET_FRAME_ID, d);
}

static void param_get(uint8_t id, uint8_t token) {
  uint8_t d[8] = {id, token, 0, 0, 0, 0, 0, 0};
  push8(SPARKY_CAN_PARAM_GET_FRAME_ID, d);
}

static void clear_faults(uint8_t clear_estop) {
  uint8_t d[8] = {clear_estop, 0, 0, 0, 0, 0, 0, 0};
  push8(SPARKY_CAN_CLEAR_FAULTS_FRAME_ID, d);
}

static void estop(void) {
  uint8_t d[8] = {0};
  push8(SPARKY_CAN_ESTOP_FRAME_ID, d);
}

static struct sparky_can_param_reply_t last_reply(void) {
  const fw_frame *f = fake_last(&hw, id_of(SPARKY_CAN_PARAM_REPLY_FRAME_ID));
  ck_assert_ptr_nonnull(f);
  struct sparky_can_param_reply_t r;
  ck_assert_int_eq(sparky_can_param_reply_unpack(&r, f->data, f->dlc), 0);
  return r;
}

static struct sparky_can_heartbeat_t last_hb(void) {
  const fw_frame *f = fake_last(&hw, id_of(SPARKY_CAN_HEARTBEAT_FRAME_ID));
  ck_assert_ptr_nonnull(f);
  struct sparky_can_heartbeat_t h;
  ck_assert_int_eq(sparky_can_heartbeat_unpack(&h, f->data, f->dlc), 0);
  return h;
}

static struct sparky_can_fault_t last_fault(void) {
  const fw_frame *f = fake_last(&hw, id_of(SPARKY_CAN_FAULT_FRAME_ID));
  ck_assert_ptr_nonnull(f);
  struct sparky_can_fault_t m;
  ck_assert_int_eq(sparky_can_fault_unpack(&m, f->data, f->dlc), 0);
  return m;
}

/* The last frame sent with this command id (node NODE); it must exist. */
static const fw_frame *last_of(uint32_t frame_id_node1) {
  const fw_frame *f = fake_last(&hw, id_of(frame_id_node1));
  ck_assert_ptr_nonnull(f);
  return f;
}

/* Boot and go ACTIVE with a torque command of T (seq 1). */
static void boot_active(double T) {
  tick();
  torque_cmd(T, 1);
  tick();
  ck_assert_int_eq(core.state, FW_STATE_ACTIVE);
}

/* For the tests of command handling that apply torques up to 20 N*m at
 * torque_cmd's posture: there the default push is feasible only up to
 * 6.7 N*m (beyond, the hand slides up the box and it tips), and a clamped
 * torque would hide what they check.  A heavier box held more firmly takes
 * up to 26.9 N*m at the same posture. */
static void setup_wide_range(void) {
  fw_config cfg = fw_config_default(NODE, TICK_HZ);
  sparky_params p = SPARKY_PARAMS_DEFAULT_INIT;
  p.M_kg = (sparky_real)60.0;
  p.mu_L = (sparky_real)0.8;
  setup_with(&cfg, &p);
  sparky_input in = {(sparky_real)1.2, (sparky_real)0.1, 0};
  sparky_torque_interval r;
  ck_assert_uint_eq(
      sparky_torque_range(&core.params, &in, SPARKY_DIR_FORWARD, SPARKY_MODE_PUSH, &r), 0u);
  ck_assert((double)r.lo_Nm < 1.0 && (double)r.hi_Nm > 20.5);
}

static uint32_t rejects_total(void) {
  uint32_t n = 0;
  for (int i = 0; i < FW_REJ_COUNT; ++i) {
    n += core.rejects[i];
  }
  return n;
}

/* ------------------------------------------------------------------------ */
/* States                                                                   */
/* ------------------------------------------------------------------------ */

START_TEST(boot_to_idle) {
  ck_assert_int_eq(core.state, FW_STATE_BOOT);
  tick();
  ck_assert_int_eq(core.state, FW_STATE_IDLE);
  ck_assert_uint_eq(fake_count(&hw, id_of(SPARKY_CAN_VERSION_FRAME_ID)), 1);
  const fw_frame *v = fake_last(&hw, id_of(SPARKY_CAN_VERSION_FRAME_ID));
  struct sparky_can_version_t m;
  sparky_can_version_unpack(&m, v->data, 8);
  ck_assert_uint_eq(m.protocol_major, FW_PROTOCOL_MAJOR);
  ck_assert_uint_eq(m.build_id, 0x123456u);
  ck_assert_uint_eq(last_hb().state, FW_STATE_IDLE);
  ck_assert(hw.torque_Nm == 0);
  ck_assert_uint_eq(hw.torque_calls, 1);
}
END_TEST

/* docs/protocol.md: Version goes out at boot (also when the boot faults)
 * and on VersionGet, whose Token is not echoed; it carries protocol 1.1
 * (the document's and the DBC's VERSION: bump them together), the firmware
 * version and the low 24 bits of the build id. */
START_TEST(version_frame_contents) {
  fw_config cfg = fw_config_default(NODE, TICK_HZ);
  sparky_params p = SPARKY_PARAMS_DEFAULT_INIT;
  fake_init(&hw);
  fw_hw t = fake_table(&hw);
  fw_identity ident = {0xAB123456u};
  ck_assert_int_eq(fw_core_init(&core, &t, &cfg, &p, &ident), 0);
  tick();
  ck_assert_uint_eq(fake_count(&hw, id_of(SPARKY_CAN_VERSION_FRAME_ID)), 1);
  const fw_frame *v = last_of(SPARKY_CAN_VERSION_FRAME_ID);
  uint8_t boot_data[8];
  memcpy(boot_data, v->data, 8);
  ck_assert_uint_eq(v->dlc, 8);
  struct sparky_can_version_t m;
  ck_assert_int_eq(sparky_can_version_unpack(&m, v->data, 8), 0);
  ck_assert_uint_eq(m.protocol_major, 1);
  ck_assert_uint_eq(m.protocol_minor, 5);
  ck_assert_uint_eq(m.firmware_major, FW_VERSION_MAJOR);
  ck_assert_uint_eq(m.firmware_minor, FW_VERSION_MINOR);
  ck_assert_uint_eq(m.firmware_patch, FW_VERSION_PATCH);
  ck_assert_uint_eq(m.build_id, 0x123456u);
  uint8_t d[8] = {0x5A, 0, 0, 0, 0, 0, 0, 0};
  push8(SPARKY_CAN_VERSION_GET_FRAME_ID, d);
  tick();
  ck_assert_uint_eq(fake_count(&hw, id_of(SPARKY_CAN_VERSION_FRAME_ID)), 2);
  ck_assert_int_eq(memcmp(last_of(SPARKY_CAN_VERSION_FRAME_ID)->data, boot_data, 8), 0);
  ck_assert_uint_eq(rejects_total(), 0);
  /* A boot that faults still says its version. */
  p.m1_kg = (sparky_real)-1.0;
  setup_with(&cfg, &p);
  tick();
  ck_assert_int_eq(core.state, FW_STATE_FAULT);
  ck_assert_uint_eq(fake_count(&hw, id_of(SPARKY_CAN_VERSION_FRAME_ID)), 1);
}
END_TEST

START_TEST(boot_invalid_params_faults) {
  fw_config cfg = fw_config_default(NODE, TICK_HZ);
  sparky_params p = SPARKY_PARAMS_DEFAULT_INIT;
  p.m1_kg = (sparky_real)-1.0;
  setup_with(&cfg, &p);
  tick();
  ck_assert_int_eq(core.state, FW_STATE_FAULT);
  struct sparky_can_fault_t f = last_fault();
  ck_assert_uint_eq(f.code, FW_FAULT_PARAMS);
  ck_assert_uint_eq(f.active, 1);
  ck_assert_uint_eq(f.detail, 1u << SPARKY_ERR_MASS);
  /* The core's model is the harmless set, flagging every result. */
  ck_assert_uint_eq(core.model.flags, SPARKY_FLAG_PARAMS);
  ck_assert_uint_eq(core.out.flags & SPARKY_FLAG_PARAMS, SPARKY_FLAG_PARAMS);
  /* ClearFaults cannot clear it while the parameters stay invalid. */
  clear_faults(0);
  tick();
  ck_assert_int_eq(core.state, FW_STATE_FAULT);
  /* Fix m1 by ParamSet (allowed in FAULT), then clear. */
  param_set(FW_PARAM_M1, 1.5f, 9);
  tick();
  ck_assert_uint_eq(last_reply().status, FW_PARAM_OK);
  ck_assert_uint_eq(core.model.flags, 0); /* re-checked by the ParamSet */
  ck_assert_uint_eq(core.out.flags, 0);
  clear_faults(0);
  tick();
  ck_assert_int_eq(core.state, FW_STATE_IDLE);
  f = last_fault();
  ck_assert_uint_eq(f.code, FW_FAULT_PARAMS);
  ck_assert_uint_eq(f.active, 0);
}
END_TEST

/* T_max beyond what a frame carries is refused at boot as by ParamSet. */
START_TEST(boot_tmax_beyond_protocol_faults) {
  fw_config cfg = fw_config_default(NODE, TICK_HZ);
  sparky_params p = SPARKY_PARAMS_DEFAULT_INIT;
  p.T_max_Nm = (sparky_real)400.0;
  setup_with(&cfg, &p);
  tick();
  ck_assert_int_eq(core.state, FW_STATE_FAULT);
  ck_assert_uint_eq(last_fault().detail, FW_MODEL_TMAX_BIT);
  clear_faults(0);
  tick();
  ck_assert_int_eq(core.state, FW_STATE_FAULT);
  param_set(FW_PARAM_T_MAX, 30.0f, 1);
  clear_faults(0);
  tick();
  ck_assert_int_eq(core.state, FW_STATE_IDLE);
}
END_TEST

START_TEST(boot_invalid_config_faults) {
  fw_config cfg = fw_config_default(NODE, TICK_HZ);
  cfg.watchdog_s = (sparky_real)0.0;
  sparky_params p = SPARKY_PARAMS_DEFAULT_INIT;
  setup_with(&cfg, &p);
  tick();
  ck_assert_int_eq(core.state, FW_STATE_FAULT);
  ck_assert_uint_eq(last_fault().detail, 0x80000000u);
  /* As protocol.md says: the settings in force are the defaults, so a
   * ClearFaults clears the fault and the node runs on them. */
  param_get(FW_PARAM_WATCHDOG_S, 3);
  tick();
  ck_assert_uint_eq(last_reply().status, FW_PARAM_OK);
  ck_assert_double_eq_tol((double)last_reply().value, 0.1, 1e-7);
  clear_faults(0);
  tick();
  ck_assert_int_eq(core.state, FW_STATE_IDLE);
}
END_TEST

START_TEST(idle_active_idle) {
  tick();
  torque_cmd(5.0, 1);
  tick();
  ck_assert_int_eq(core.state, FW_STATE_ACTIVE);
  ck_assert_double_eq_tol((double)hw.torque_Nm, 5.0, 1e-4);
  ck_assert_uint_eq(core.out.limiter_bits, 0);
  send_cmd(FW_MODE_IDLE, 0, 0, 0, 0, 0, 2); /* idle: theta/phi not checked */
  tick();
  ck_assert_int_eq(core.state, FW_STATE_IDLE);
  ck_assert(hw.torque_Nm == 0);
  ck_assert_uint_eq(rejects_total(), 0);
}
END_TEST

START_TEST(estop_from_active) {
  boot_active(5.0);
  estop();
  tick();
  ck_assert_int_eq(core.state, FW_STATE_ESTOP);
  ck_assert(hw.torque_Nm == 0);
  /* Any command is rejected (wrong state). */
  torque_cmd(5.0, 2);
  send_cmd(FW_MODE_IDLE, 0, 1.2, 0, 0, 0, 3);
  tick();
  ck_assert_uint_eq(core.rejects[FW_REJ_STATE], 2);
  ck_assert(hw.torque_Nm == 0);
  /* ClearFaults without ClearEstop: rejected. */
  clear_faults(0);
  tick();
  ck_assert_uint_eq(core.rejects[FW_REJ_STATE], 3);
  ck_assert_int_eq(core.state, FW_STATE_ESTOP);
  clear_faults(1);
  tick();
  ck_assert_int_eq(core.state, FW_STATE_IDLE);
  /* New session: any seq accepted. */
  torque_cmd(2.0, 200);
  tick();
  ck_assert_int_eq(core.state, FW_STATE_ACTIVE);
}
END_TEST

START_TEST(estop_broadcast) {
  boot_active(5.0);
  uint8_t d[8] = {0};
  fake_push(&hw, SPARKY_CAN_ESTOP_BROADCAST_FRAME_ID, d, 8, 0);
  tick();
  ck_assert_int_eq(core.state, FW_STATE_ESTOP);
  ck_assert(hw.torque_Nm == 0);
}
END_TEST

/* A frame failing several checks is counted once, in the first class
 * (protocol.md, Rejected frames): range before state before Seq. */
START_TEST(reject_class_order) {
  tick();
  estop();
  tick();
  ck_assert_int_eq(core.state, FW_STATE_ESTOP);
  send_cmd(FW_MODE_TORQUE, 5.0, 1.2, 0.1, 3, 1, 1); /* ContactMode 3: range, and refused in ESTOP */
  tick();
  ck_assert_uint_eq(core.rejects[FW_REJ_RANGE], 1);
  ck_assert_uint_eq(core.rejects[FW_REJ_STATE], 0);
  torque_cmd(5.0, 1); /* in range: state */
  tick();
  ck_assert_uint_eq(core.rejects[FW_REJ_RANGE], 1);
  ck_assert_uint_eq(core.rejects[FW_REJ_STATE], 1);
  ck_assert_uint_eq(rejects_total(), 2);
  ck_assert_int_eq(core.state, FW_STATE_ESTOP);
}
END_TEST

START_TEST(estop_from_idle_and_fault) {
  tick();
  estop();
  tick();
  ck_assert_int_eq(core.state, FW_STATE_ESTOP);
  clear_faults(1);
  tick();
  ck_assert_int_eq(core.state, FW_STATE_IDLE);
  hw.bus.bus_off = 1;
  tick();
  ck_assert_int_eq(core.state, FW_STATE_FAULT);
  estop();
  tick();
  ck_assert_int_eq(core.state, FW_STATE_ESTOP);
  /* Leaving ESTOP while a fault condition remains goes to FAULT. */
  clear_faults(1);
  tick();
  ck_assert_int_eq(core.state, FW_STATE_FAULT);
  hw.bus.bus_off = 0;
  tick();
  clear_faults(0);
  tick();
  ck_assert_int_eq(core.state, FW_STATE_IDLE);
}
END_TEST

START_TEST(bus_off_fault) {
  boot_active(5.0);
  hw.bus.bus_off = 1;
  hw.bus.bus_off_count = 1;
  torque_cmd(5.0, 2); /* same tick: the bus fault is seen first, the command is then refused */
  tick();
  ck_assert_int_eq(core.state, FW_STATE_FAULT);
  ck_assert(hw.torque_Nm == 0);
  struct sparky_can_fault_t f = last_fault();
  ck_assert_uint_eq(f.code, FW_FAULT_BUS_OFF);
  ck_assert_uint_eq(f.detail, 1);
  clear_faults(0);
  tick();
  ck_assert_int_eq(core.state, FW_STATE_FAULT); /* still bus-off */
  hw.bus.bus_off = 0;
  clear_faults(0);
  tick();
  ck_assert_int_eq(core.state, FW_STATE_IDLE);
}
END_TEST

START_TEST(torque_mode_in_fault_rejected) {
  boot_active(5.0);
  ticks(100); /* watchdog */
  ck_assert_int_eq(core.state, FW_STATE_FAULT);
  send_cmd(FW_MODE_IDLE, 0, 1.2, 0, 0, 0, 1);
  tick();
  ck_assert_uint_eq(rejects_total(), 0); /* idle commands are accepted in FAULT */
  torque_cmd(5.0, 2);
  tick();
  ck_assert_uint_eq(core.rejects[FW_REJ_STATE], 1);
  ck_assert(hw.torque_Nm == 0);
}
END_TEST

/* The defensive path: an evaluation the library flags as invalid while
 * ACTIVE (commands are validated first, so this is forced white-box by
 * corrupting the setpoint in force) faults with torque 0. */
START_TEST(active_invalid_evaluation_faults) {
  boot_active(5.0);
  core.cmd.theta_rad = (sparky_real)0.0; /* sin(theta) = 0: GEOMETRY */
  tick();
  ck_assert_int_eq(core.state, FW_STATE_FAULT);
  ck_assert(hw.torque_Nm == 0);
  struct sparky_can_fault_t f = last_fault();
  ck_assert_uint_eq(f.code, FW_FAULT_NUMERIC);
  ck_assert_uint_ne(f.detail & SPARKY_FLAG_GEOMETRY, 0);
  clear_faults(0);
  tick();
  ck_assert_int_eq(core.state, FW_STATE_IDLE);
}
END_TEST

START_TEST(clear_faults_when_none) {
  tick();
  clear_faults(0);
  tick();
  ck_assert_int_eq(core.state, FW_STATE_IDLE);
  ck_assert_uint_eq(rejects_total(), 0);
}
END_TEST

/* docs/protocol.md: a session (any Seq accepted next) starts after a
 * ClearFaults in FAULT or ESTOP, even one that leaves the node in FAULT; in
 * IDLE or ACTIVE a ClearFaults changes nothing, so it cannot be used to
 * replay an old Seq. */
START_TEST(clear_faults_restarts_session_only_in_fault_or_estop) {
  tick();
  send_cmd(FW_MODE_IDLE, 0, 0, 0, 0, 0, 10);
  tick();
  clear_faults(0);
  tick();
  clear_faults(1);
  tick();
  ck_assert_int_eq(core.state, FW_STATE_IDLE);
  send_cmd(FW_MODE_IDLE, 0, 0, 0, 0, 0, 10); /* duplicate of the last accepted */
  tick();
  ck_assert_uint_eq(core.rejects[FW_REJ_SEQ], 1);
  torque_cmd(5.0, 11);
  tick();
  ck_assert_int_eq(core.state, FW_STATE_ACTIVE);
  clear_faults(1);
  tick();
  ck_assert_int_eq(core.state, FW_STATE_ACTIVE);
  ck_assert_double_eq_tol((double)hw.torque_Nm, 5.0, 1e-4);
  torque_cmd(6.0, 200); /* 189 ahead: behind, still in the same session */
  tick();
  ck_assert_uint_eq(core.rejects[FW_REJ_SEQ], 2);
  ck_assert_double_eq_tol((double)hw.torque_Nm, 5.0, 1e-4);
  /* A ClearFaults in FAULT that cannot clear (bus still off) still starts a
   * new session. */
  hw.bus.bus_off = 1;
  tick();
  ck_assert_int_eq(core.state, FW_STATE_FAULT);
  clear_faults(0);
  tick();
  ck_assert_int_eq(core.state, FW_STATE_FAULT);
  send_cmd(FW_MODE_IDLE, 0, 0, 0, 0, 0, 200);
  tick();
  ck_assert_uint_eq(core.rejects[FW_REJ_SEQ], 2);
  ck_assert_uint_eq(core.cmd.seq, 200);
}
END_TEST

/* docs/protocol.md: ParamGet, VersionGet and Estop are accepted in every
 * state; ParamSet in IDLE, FAULT and ESTOP. */
START_TEST(queries_answered_in_every_state) {
  tick();
  ck_assert_int_eq(core.state, FW_STATE_IDLE);
  static const fw_state states[4] = {FW_STATE_IDLE, FW_STATE_ACTIVE, FW_STATE_FAULT,
                                     FW_STATE_ESTOP};
  for (unsigned step = 0; step < 4; ++step) {
    fw_state want = states[step];
    if (step == 1) {
      torque_cmd(5.0, 1);
      tick();
    } else if (step == 2) {
      ticks(100); /* watchdog */
    } else if (step == 3) {
      estop();
      tick();
    }
    ck_assert_int_eq(core.state, want);
    unsigned versions = fake_count(&hw, id_of(SPARKY_CAN_VERSION_FRAME_ID));
    uint8_t d[8] = {0};
    push8(SPARKY_CAN_VERSION_GET_FRAME_ID, d);
    param_get(FW_PARAM_WATCHDOG_S, (uint8_t)(10 + step));
    tick();
    ck_assert_uint_eq(fake_count(&hw, id_of(SPARKY_CAN_VERSION_FRAME_ID)), versions + 1);
    struct sparky_can_param_reply_t r = last_reply();
    ck_assert_uint_eq(r.token, 10 + step);
    ck_assert_uint_eq(r.status, FW_PARAM_OK);
    FEQ(r.value, 0.1f, 1e-6);
    if (want != FW_STATE_ACTIVE) {
      param_set(FW_PARAM_STOP_RAMP, (float)(50 + step), (uint8_t)(20 + step));
      tick();
      ck_assert_uint_eq(last_reply().status, FW_PARAM_OK);
      FEQ(core.cfg.stop_ramp_Nmps, 50.0 + step, 1e-6);
    }
    ck_assert_uint_eq(rejects_total(), 0);
    ck_assert_int_eq(core.state, want);
  }
}
END_TEST

/* docs/protocol.md, States: FAULT takes Commands with Mode = idle only and
 * ESTOP none, so an acceleration Command is refused (state) in both, as a
 * torque one is, and the torque stays 0. */
START_TEST(accel_command_refused_in_fault_and_estop) {
  boot_active(5.0);
  ticks(100); /* watchdog */
  ck_assert_int_eq(core.state, FW_STATE_FAULT);
  uint32_t n = rejects_total();
  send_cmd(FW_MODE_ACCEL, 0.2, 1.2, 0.1, 0, 1, 2);
  tick();
  ck_assert_int_eq(core.state, FW_STATE_FAULT);
  ck_assert_uint_eq(core.rejects[FW_REJ_STATE], 1);
  ck_assert(hw.torque_Nm == 0);
  estop();
  tick();
  ck_assert_int_eq(core.state, FW_STATE_ESTOP);
  send_cmd(FW_MODE_ACCEL, 0.2, 1.2, 0.1, 0, 1, 3);
  tick();
  ck_assert_int_eq(core.state, FW_STATE_ESTOP);
  ck_assert_uint_eq(core.rejects[FW_REJ_STATE], 2);
  ck_assert_uint_eq(rejects_total(), n + 2);
  ck_assert(hw.torque_Nm == 0);
}
END_TEST

/* The Fault frames sent since the test's last fake_clear_tx(), unpacked into
 * out (at most max); returns how many. */
static unsigned fault_frames(struct sparky_can_fault_t *out, unsigned max) {
  unsigned n = 0;
  for (unsigned i = 0; i < hw.tx_count && n < max; ++i) {
    if (hw.tx[i].id == id_of(SPARKY_CAN_FAULT_FRAME_ID)) {
      ck_assert_int_eq(sparky_can_fault_unpack(&out[n], hw.tx[i].data, hw.tx[i].dlc), 0);
      ++n;
    }
  }
  return n;
}

/* docs/protocol.md: faults are latched; each sends a Fault frame when raised
 * and another when cleared, FaultBits the latched faults after the event,
 * FaultSeq +1 per Fault frame; a ClearFaults clears only the faults whose
 * condition is gone (and sends nothing for the others); Heartbeat.FaultBits
 * has bit (code - 1) of each latched fault. */
START_TEST(fault_frames_raised_and_cleared) {
  boot_active(5.0);
  fake_clear_tx(&hw);
  ticks(100); /* watchdog */
  ck_assert_int_eq(core.state, FW_STATE_FAULT);
  hw.bus.bus_off = 1;
  hw.bus.bus_off_count = 2;
  tick();
  ticks(100);
  ck_assert_uint_eq(last_hb().fault_bits, 0x05u);
  ck_assert_uint_eq(last_hb().state, FW_STATE_FAULT);
  clear_faults(0); /* the watchdog's clears, bus_off stays */
  tick();
  ck_assert_int_eq(core.state, FW_STATE_FAULT);
  clear_faults(0); /* nothing more can clear: no frame */
  tick();
  hw.bus.bus_off = 0;
  tick();
  ck_assert_int_eq(core.state, FW_STATE_FAULT); /* latched */
  clear_faults(0);
  tick();
  ck_assert_int_eq(core.state, FW_STATE_IDLE);
  ticks(100);
  ck_assert_uint_eq(last_hb().fault_bits, 0u);
  struct sparky_can_fault_t f[8];
  ck_assert_uint_eq(fault_frames(f, 8), 4);
  static const struct {
    uint8_t code, active, bits;
    uint32_t detail;
  } want[4] = {{FW_FAULT_WATCHDOG, 1, 0x01, 100},
               {FW_FAULT_BUS_OFF, 1, 0x05, 2},
               {FW_FAULT_WATCHDOG, 0, 0x04, 0},
               {FW_FAULT_BUS_OFF, 0, 0x00, 0}};
  for (unsigned i = 0; i < 4; ++i) {
    ck_assert_uint_eq(f[i].code, want[i].code);
    ck_assert_uint_eq(f[i].active, want[i].active);
    ck_assert_uint_eq(f[i].fault_bits, want[i].bits);
    ck_assert_uint_eq(f[i].fault_seq, i);
    ck_assert_uint_eq(f[i].detail, want[i].detail);
  }
}
END_TEST

/* docs/protocol.md: leaving ESTOP (ClearEstop = 1) clears the latched
 * faults whose condition is gone, a watchdog fault among them: IDLE. */
START_TEST(estop_clear_also_clears_watchdog_fault) {
  boot_active(5.0);
  ticks(100); /* watchdog */
  ck_assert_uint_eq(core.fault_bits, 1u << (FW_FAULT_WATCHDOG - 1));
  estop();
  tick();
  ck_assert_int_eq(core.state, FW_STATE_ESTOP);
  clear_faults(1);
  tick();
  ck_assert_int_eq(core.state, FW_STATE_IDLE);
  ck_assert_uint_eq(core.fault_bits, 0u);
  struct sparky_can_fault_t f = last_fault();
  ck_assert_uint_eq(f.code, FW_FAULT_WATCHDOG);
  ck_assert_uint_eq(f.active, 0);
}
END_TEST

/* A receive() that reports the bus off once it has delivered bus_off_after
 * frames: the link lost while the tick reads its frames. */
static int (*real_receive)(void *ctx, fw_frame *f);
static unsigned bus_off_after;
static int receive_then_bus_off(void *ctx, fw_frame *f) {
  int r = real_receive(ctx, f);
  if (r == 1 && bus_off_after > 0u && --bus_off_after == 0u) {
    hw.bus.bus_off = 1;
    hw.bus.bus_off_count++;
  }
  return r;
}

/* docs/protocol.md, Timing steps 4-5: the bus status is read again after the
 * frames, so a bus-off that comes while the tick receives faults in this
 * same tick, and a Command received before it does not take effect
 * (rejected, state): the torque never leaves 0. */
START_TEST(bus_off_while_receiving_refuses_command) {
  tick();
  real_receive = core.hw.receive;
  core.hw.receive = receive_then_bus_off;
  bus_off_after = 1;
  torque_cmd(5.0, 1);
  tick();
  ck_assert_int_eq(core.state, FW_STATE_FAULT);
  ck_assert(hw.torque_Nm == 0);
  ck_assert_uint_eq(core.rejects[FW_REJ_STATE], 1);
  ck_assert_uint_eq(core.last_cmd_us, 0u); /* not accepted: the watchdog was not fed */
  struct sparky_can_fault_t f = last_fault();
  ck_assert_uint_eq(f.code, FW_FAULT_BUS_OFF);
  ck_assert_uint_eq(f.detail, 1u);
}
END_TEST

/* ------------------------------------------------------------------------ */
/* Watchdog                                                                 */
/* ------------------------------------------------------------------------ */

/* Command at the tick at t = 1 ms; watchdog 0.1 s: the tick at 101 ms is the
 * first whose age reaches 100 ms, and the torque is 0 in that very tick. */
START_TEST(watchdog_to_the_tick) {
  tick(); /* t = 0: boot */
  torque_cmd(5.0, 1);
  tick(); /* t = 1 ms: accepted */
  for (unsigned i = 0; i < 99; ++i) {
    tick(); /* t = 2 .. 100 ms: age 1 .. 99 ms */
    ck_assert_int_eq(core.state, FW_STATE_ACTIVE);
    ck_assert_double_eq_tol((double)hw.torque_Nm, 5.0, 1e-4);
  }
  ck_assert_uint_eq(hw.now_us, 101000u);
  tick(); /* t = 101 ms: age 100 ms */
  ck_assert_int_eq(core.state, FW_STATE_FAULT);
  ck_assert(hw.torque_Nm == 0);
  struct sparky_can_fault_t f = last_fault();
  ck_assert_uint_eq(f.code, FW_FAULT_WATCHDOG);
  ck_assert_uint_eq(f.active, 1);
  ck_assert_uint_eq(f.detail, 100);
  ticks(100);
  ck_assert_uint_eq(last_hb().watchdog_expired, 1);
  ck_assert_uint_eq(last_hb().fault_bits, 1u << (FW_FAULT_WATCHDOG - 1));
}
END_TEST

START_TEST(watchdog_fed_by_commands_only) {
  tick();
  torque_cmd(5.0, 1);
  tick(); /* t = 1 ms */
  for (unsigned i = 0; i < 99; ++i) {
    param_get(FW_PARAM_T_MAX, 1);
    uint8_t d[8] = {0};
    push8(SPARKY_CAN_VERSION_GET_FRAME_ID, d);
    torque_cmd(5.0, 1);   /* duplicate seq: rejected, must not feed */
    torque_cmd(999.0, 2); /* out of range: rejected, must not feed */
    tick();
  }
  ck_assert_int_eq(core.state, FW_STATE_ACTIVE);
  tick(); /* t = 101 ms */
  ck_assert_int_eq(core.state, FW_STATE_FAULT);
  ck_assert(hw.torque_Nm == 0);
}
END_TEST

START_TEST(watchdog_kept_alive) {
  tick();
  for (unsigned i = 0; i < 1000; ++i) {
    if (i % 50 == 0) {
      torque_cmd(5.0, (uint8_t)(i / 50 + 1));
    }
    tick();
    ck_assert_int_eq(core.state, FW_STATE_ACTIVE);
  }
}
END_TEST

START_TEST(watchdog_controlled_stop) {
  tick();
  param_set(FW_PARAM_TIMEOUT_ACTION, 1.0f, 1);
  param_set(FW_PARAM_STOP_RAMP, 1000.0f, 2); /* 1 N*m per tick */
  tick();
  ck_assert_uint_eq(last_reply().status, FW_PARAM_OK);
  torque_cmd(5.0, 1);
  tick(); /* t = 2 ms */
  ticks(99);
  ck_assert_int_eq(core.state, FW_STATE_ACTIVE);
  ck_assert_double_eq_tol((double)hw.torque_Nm, 5.0, 1e-4);
  tick(); /* deadline: the ramp starts in this tick */
  ck_assert_int_eq(core.state, FW_STATE_FAULT);
  ck_assert_double_eq_tol((double)hw.torque_Nm, 4.0, 1e-3);
  tick();
  ck_assert_double_eq_tol((double)hw.torque_Nm, 3.0, 1e-3);
  ticks(3);
  ck_assert(fabs((double)hw.torque_Nm) < 1e-3);
  ticks(2);
  ck_assert(hw.torque_Nm == 0);
  ck_assert_uint_eq(core.ramping, 0);
}
END_TEST

/* A T_max lowered during the controlled stop caps the ramp at once. */
START_TEST(ramp_capped_by_new_tmax) {
  setup_wide_range();
  tick();
  param_set(FW_PARAM_TIMEOUT_ACTION, 1.0f, 1);
  param_set(FW_PARAM_STOP_RAMP, 1.0f, 2);
  tick();
  torque_cmd(20.0, 1);
  ticks(101);
  tick();
  ck_assert_int_eq(core.state, FW_STATE_FAULT);
  ck_assert((double)hw.torque_Nm > 19.9);
  param_set(FW_PARAM_T_MAX, 5.0f, 3);
  tick();
  ck_assert_uint_eq(last_reply().status, FW_PARAM_OK);
  ck_assert_double_eq_tol((double)hw.torque_Nm, 5.0, 1e-6);
  ck_assert_uint_eq(core.ramping, 1);
  ticks(10);
  ck_assert((double)hw.torque_Nm < 5.0);
}
END_TEST

START_TEST(ramp_cut_by_estop) {
  tick();
  param_set(FW_PARAM_TIMEOUT_ACTION, 1.0f, 1);
  param_set(FW_PARAM_STOP_RAMP, 1.0f, 2);
  tick();
  torque_cmd(5.0, 1);
  ticks(101);
  tick();
  ck_assert_int_eq(core.state, FW_STATE_FAULT);
  ck_assert((double)hw.torque_Nm > 4.9);
  estop();
  tick();
  ck_assert(hw.torque_Nm == 0);
}
END_TEST

/* ------------------------------------------------------------------------ */
/* Bad frames: counted, and the torque never changes                        */
/* ------------------------------------------------------------------------ */

static void expect_rejected(fw_reject cls, uint32_t before) {
  ck_assert_uint_eq(core.rejects[cls], before + 1);
  ck_assert_int_eq(core.state, FW_STATE_ACTIVE);
  ck_assert_double_eq_tol((double)hw.torque_Nm, 5.0, 1e-4);
  ck_assert_uint_eq(core.cmd.seq, 1);
}

START_TEST(reject_dlc) {
  boot_active(5.0);
  for (uint8_t dlc = 0; dlc < 8; ++dlc) {
    uint32_t before = core.rejects[FW_REJ_DLC];
    struct sparky_can_command_t m;
    uint8_t d[8];
    sparky_can_command_init(&m);
    m.mode = FW_MODE_TORQUE;
    m.seq = 2;
    m.torque_setpoint = 1000;
    m.theta = 12000;
    sparky_can_command_pack(d, &m, 8);
    fake_push(&hw, id_of(SPARKY_CAN_COMMAND_FRAME_ID), d, dlc, 0);
    tick();
    expect_rejected(FW_REJ_DLC, before);
  }
}
END_TEST

START_TEST(reject_unknown_id) {
  boot_active(5.0);
  uint8_t d[8] = {0};
  uint32_t before = core.rejects[FW_REJ_UNKNOWN_ID];
  fake_push(&hw, FW_FRAME_ID(NODE, 0x1F), d, 8, 0); /* unused command id */
  tick();
  expect_rejected(FW_REJ_UNKNOWN_ID, before);
  fake_push(&hw, id_of(SPARKY_CAN_HEARTBEAT_FRAME_ID), d, 8, 0); /* node-to-host id */
  tick();
  expect_rejected(FW_REJ_UNKNOWN_ID, before + 1);
  fake_push(&hw, 0x003, d, 8, 0); /* broadcast id other than estop */
  tick();
  expect_rejected(FW_REJ_UNKNOWN_ID, before + 2);
}
END_TEST

/* docs/protocol.md, Identifiers and RejUnknownId: of this node's command ids
 * only Estop, Command, ClearFaults, ParamSet, ParamGet, VersionGet,
 * ParamSave, ParamErase, SensorImu and SensorWheel are received; every
 * node-to-host id and the reserved 0x1D..0x1F are rejected
 * (unknown id), as is every broadcast id but 0 (EstopBroadcast) and 1
 * (Sync: the port's tick source, ignored and not counted, not even as
 * handled); nothing else moves. */
START_TEST(reject_unknown_id_every_other_id) {
  boot_active(5.0);
  uint8_t d[8] = {0};
  uint32_t n = 0;
  for (uint32_t cmd = 0; cmd <= FW_CMD_MASK; ++cmd) {
    int received = cmd == 0x00u || cmd == 0x03u || cmd == 0x04u || cmd == 0x05u || cmd == 0x06u ||
                   cmd == 0x08u || cmd == 0x17u || cmd == 0x18u || cmd == 0x1Au || cmd == 0x1Bu;
    if (!received) {
      fake_push(&hw, FW_FRAME_ID(NODE, cmd), d, 8, 0);
      ++n;
    }
    uint32_t handled = core.frames_handled;
    if (cmd != 0u) {
      fake_push(&hw, cmd, d, 8, 0); /* broadcast (node 0) */
      n += cmd != SPARKY_CAN_SYNC_FRAME_ID;
    }
    tick();
    if (cmd == SPARKY_CAN_SYNC_FRAME_ID) {
      ck_assert_uint_eq(core.frames_handled, handled + 1u); /* this node's id 1 (Fault) only */
    }
    ck_assert_int_eq(core.state, FW_STATE_ACTIVE);
    FEQ(hw.torque_Nm, 5.0, 1e-4);
    ck_assert_uint_eq(core.cmd.seq, 1);
    ck_assert_uint_eq(core.rejects[FW_REJ_UNKNOWN_ID], n);
    ck_assert_uint_eq(rejects_total(), n);
  }
  ck_assert_uint_eq(n, 22u + 30u);
}
END_TEST

START_TEST(other_nodes_ignored) {
  boot_active(5.0);
  uint8_t d[8] = {0};
  fake_push(&hw, FW_FRAME_ID(2, SPARKY_CAN_ESTOP_FRAME_ID), d, 8, 0);
  fake_push(&hw, FW_FRAME_ID(63, SPARKY_CAN_COMMAND_FRAME_ID), d, 8, 0);
  tick();
  ck_assert_uint_eq(rejects_total(), 0);
  ck_assert_int_eq(core.state, FW_STATE_ACTIVE);
}
END_TEST

START_TEST(reject_format) {
  boot_active(5.0);
  uint8_t d[8] = {0};
  uint32_t before = core.rejects[FW_REJ_FORMAT];
  fake_push(&hw, id_of(SPARKY_CAN_ESTOP_FRAME_ID), d, 8, FW_FRAME_EXT);
  tick();
  expect_rejected(FW_REJ_FORMAT, before);
  fake_push(&hw, id_of(SPARKY_CAN_ESTOP_FRAME_ID), d, 8, FW_FRAME_RTR);
  tick();
  expect_rejected(FW_REJ_FORMAT, before + 1);
  fake_push(&hw, id_of(SPARKY_CAN_ESTOP_FRAME_ID), d, 8, FW_FRAME_ERR); /* ignored */
  tick();
  ck_assert_uint_eq(rejects_total(), 2);
  ck_assert_int_eq(core.state, FW_STATE_ACTIVE);
}
END_TEST

START_TEST(reject_not_finite) {
  boot_active(5.0);
  uint32_t before = core.rejects[FW_REJ_NOT_FINITE];
  param_set(FW_PARAM_T_MAX, NAN, 1);
  tick();
  ck_assert_uint_eq(last_reply().status, FW_PARAM_NOT_FINITE);
  expect_rejected(FW_REJ_NOT_FINITE, before);
  param_set(FW_PARAM_WATCHDOG_S, INFINITY, 2);
  tick();
  expect_rejected(FW_REJ_NOT_FINITE, before + 1);
  param_set(FW_PARAM_MU3, -INFINITY, 3);
  tick();
  expect_rejected(FW_REJ_NOT_FINITE, before + 2);
  /* Even in IDLE (where writes are allowed), a NaN changes nothing. */
  send_cmd(FW_MODE_IDLE, 0, 0, 0, 0, 0, 2);
  tick();
  param_set(FW_PARAM_T_MAX, NAN, 4);
  tick();
  ck_assert_uint_eq(last_reply().status, FW_PARAM_NOT_FINITE);
  ck_assert_double_eq_tol((double)core.params.T_max_Nm, 30.0, 1e-6);
}
END_TEST

static void raw_cmd(uint8_t b0, uint8_t seq, int16_t sp, uint16_t theta, int16_t phi) {
  uint8_t d[8] = {b0,
                  seq,
                  (uint8_t)((uint16_t)sp & 0xFF),
                  (uint8_t)((uint16_t)sp >> 8),
                  (uint8_t)(theta & 0xFF),
                  (uint8_t)(theta >> 8),
                  (uint8_t)((uint16_t)phi & 0xFF),
                  (uint8_t)((uint16_t)phi >> 8)};
  push8(SPARKY_CAN_COMMAND_FRAME_ID, d);
}

START_TEST(reject_range) {
  boot_active(5.0);
  uint32_t n = core.rejects[FW_REJ_RANGE];
  raw_cmd(3, 2, 5001, 12000, 0); /* velocity 5.001 m/s */
  tick();
  expect_rejected(FW_REJ_RANGE, n++);
  raw_cmd(1 | (3 << 2), 2, 100, 12000, 0); /* contact mode 3 */
  tick();
  expect_rejected(FW_REJ_RANGE, n++);
  raw_cmd(1 | (3 << 4), 2, 100, 12000, 0); /* direction 3 */
  tick();
  expect_rejected(FW_REJ_RANGE, n++);
  raw_cmd(1, 2, 30001, 12000, 0); /* torque 300.01 N*m */
  tick();
  expect_rejected(FW_REJ_RANGE, n++);
  raw_cmd(1, 2, -30001, 12000, 0);
  tick();
  expect_rejected(FW_REJ_RANGE, n++);
  raw_cmd(2, 2, 30001, 12000, 0); /* accel 30.001 m/s^2 */
  tick();
  expect_rejected(FW_REJ_RANGE, n++);
  raw_cmd(1, 2, 100, 0, 0); /* theta 0: singular */
  tick();
  expect_rejected(FW_REJ_RANGE, n++);
  raw_cmd(1, 2, 100, 40000, 0); /* theta 4 rad */
  tick();
  expect_rejected(FW_REJ_RANGE, n++);
  raw_cmd(1, 2, 100, 12000, 15709); /* phi beyond pi/2 */
  tick();
  expect_rejected(FW_REJ_RANGE, n++);
  /* Out-of-range parameter values. */
  send_cmd(FW_MODE_IDLE, 0, 0, 0, 0, 0, 2);
  tick();
  param_set(FW_PARAM_T_MAX, 400.0f, 1);
  tick();
  ck_assert_uint_eq(last_reply().status, FW_PARAM_OUT_OF_RANGE);
  ck_assert_uint_eq(core.rejects[FW_REJ_RANGE], n++ + 1);
  /* The accepted range edges: 300 N*m, theta at its minimum. */
  raw_cmd(1, 3, 30000, 20, 0);
  tick();
  ck_assert_uint_eq(core.rejects[FW_REJ_RANGE], n);
  ck_assert_int_eq(core.state, FW_STATE_ACTIVE);
}
END_TEST

/* Frame-valid, but the library finds the model invalid for it (friction
 * jamming at theta = 0.002, phi = -pi/2, pushing backward): rejected when
 * it would take effect; nothing changes. */
START_TEST(reject_range_by_library) {
  boot_active(5.0);
  fw_command bad = {FW_MODE_TORQUE,
                    SPARKY_MODE_PUSH,
                    -1,
                    0,
                    (sparky_real)1.0,
                    (sparky_real)sparky_can_command_theta_decode(20),
                    (sparky_real)sparky_can_command_phi_decode(-15708)};
  fw_eval ev;
  fw_core_evaluate(&core.model, &bad, &ev);
  ck_assert_msg(ev.flags != 0, "the test's configuration is valid for the model: pick another");
  uint32_t n = core.rejects[FW_REJ_RANGE];
  uint64_t fed = core.last_cmd_us;
  raw_cmd(1 | (0 << 2) | (2 << 4), 2, 100, 20, -15708);
  tick();
  expect_rejected(FW_REJ_RANGE, n);
  ck_assert_uint_eq(core.last_cmd_us, fed); /* the watchdog was not fed */
  /* The next Command may use Seq 2: the rejected one did not count. */
  torque_cmd(6.0, 2);
  tick();
  ck_assert_double_eq_tol((double)hw.torque_Nm, 6.0, 1e-4);
}
END_TEST

/* Several Commands in one tick: each is checked against the last ACCEPTED
 * Seq (1 here), the last valid one wins, the others are superseded. */
START_TEST(last_command_of_tick_wins) {
  setup_wide_range();
  boot_active(5.0);
  torque_cmd(6.0, 2);
  torque_cmd(7.0, 3);
  torque_cmd(8.0, 1); /* repeats the accepted Seq 1: rejected */
  torque_cmd(9.0, 2); /* advances from 1: a candidate, the newest */
  tick();
  ck_assert_double_eq_tol((double)hw.torque_Nm, 9.0, 1e-4);
  ck_assert_uint_eq(core.cmd.seq, 2);
  ck_assert_uint_eq(core.rejects[FW_REJ_SEQ], 1);
  ck_assert_uint_eq(core.commands_superseded, 2);
}
END_TEST

/* An Estop after a Command in the same tick: the Command does not act. */
START_TEST(estop_after_command_same_tick) {
  tick();
  torque_cmd(5.0, 1);
  estop();
  tick();
  ck_assert_int_eq(core.state, FW_STATE_ESTOP);
  ck_assert(hw.torque_Nm == 0);
  ck_assert_uint_eq(core.rejects[FW_REJ_STATE], 1);
}
END_TEST

/* docs/protocol.md, Timing step 5: a Command followed in its tick by an
 * Estop is rejected (state), also when a ClearFaults with ClearEstop = 1
 * later in the same tick has left ESTOP again: a setpoint sent before the
 * stop never moves the motor after it. */
/* An Estop and a ClearFaults (ClearEstop = 1) in one tick, after the
 * Commands queued by the caller: IDLE, no torque, state_rejects in all. */
static void estop_and_clear_in_one_tick(uint32_t state_rejects) {
  estop();
  clear_faults(1);
  tick();
  ck_assert_int_eq(core.state, FW_STATE_IDLE);
  ck_assert(hw.torque_Nm == 0);
  ck_assert_uint_eq(core.rejects[FW_REJ_STATE], state_rejects);
}

START_TEST(estop_then_clear_same_tick_drops_earlier_command) {
  tick();
  torque_cmd(5.0, 1);
  estop_and_clear_in_one_tick(1);
  ck_assert_uint_eq(core.commands_superseded, 0);
  /* From ACTIVE, with two candidates before the Estop. */
  torque_cmd(3.0, 7);
  tick();
  ck_assert_int_eq(core.state, FW_STATE_ACTIVE);
  torque_cmd(8.0, 8);
  torque_cmd(9.0, 9);
  estop_and_clear_in_one_tick(3);
  ck_assert_uint_eq(core.cmd.seq, 7);
  /* The clear started a session: a Command after it may use any Seq. */
  torque_cmd(4.0, 9);
  tick();
  ck_assert_int_eq(core.state, FW_STATE_ACTIVE);
  FEQ(hw.torque_Nm, 4.0, 1e-4);
}
END_TEST

START_TEST(reject_state_param_set_active) {
  boot_active(5.0);
  uint32_t before = core.rejects[FW_REJ_STATE];
  param_set(FW_PARAM_T_MAX, 10.0f, 7);
  tick();
  struct sparky_can_param_reply_t r = last_reply();
  ck_assert_uint_eq(r.status, FW_PARAM_WRONG_STATE);
  ck_assert_uint_eq(r.token, 7);
  FEQ(r.value, 30.0f, 1e-6f);
  expect_rejected(FW_REJ_STATE, before);
}
END_TEST

START_TEST(reject_seq) {
  setup_wide_range();
  boot_active(5.0);
  uint32_t n = core.rejects[FW_REJ_SEQ];
  torque_cmd(7.0, 1); /* duplicate */
  tick();
  expect_rejected(FW_REJ_SEQ, n++);
  torque_cmd(7.0, 0); /* back by one */
  tick();
  expect_rejected(FW_REJ_SEQ, n++);
  torque_cmd(7.0, 129); /* 128 ahead: treated as behind */
  tick();
  expect_rejected(FW_REJ_SEQ, n++);
  torque_cmd(7.0, 128); /* 127 ahead: accepted */
  tick();
  ck_assert_uint_eq(core.rejects[FW_REJ_SEQ], n);
  ck_assert_double_eq_tol((double)hw.torque_Nm, 7.0, 1e-4);
  /* Wrap-around 255 -> 0 is forward. */
  torque_cmd(6.0, 255);
  tick();
  torque_cmd(5.0, 0);
  tick();
  ck_assert_uint_eq(core.rejects[FW_REJ_SEQ], n);
  ck_assert_uint_eq(core.cmd.seq, 0);
}
END_TEST

START_TEST(seq_restarts_after_silence) {
  tick();
  send_cmd(FW_MODE_IDLE, 0, 0, 0, 0, 0, 100);
  tick();
  ticks(150); /* longer than watchdog_s without a command */
  send_cmd(FW_MODE_IDLE, 0, 0, 0, 0, 0, 5);
  tick();
  ck_assert_uint_eq(core.rejects[FW_REJ_SEQ], 0);
  ck_assert_uint_eq(core.cmd.seq, 5);
  ck_assert_int_eq(core.state, FW_STATE_IDLE);
}
END_TEST

START_TEST(overrun_counted_estop_obeyed) {
  boot_active(5.0);
  uint8_t d[8] = {0};
  for (unsigned i = 0; i < FW_RX_HANDLE_MAX; ++i) {
    param_get(FW_PARAM_T_MAX, (uint8_t)i);
  }
  for (unsigned i = 0; i < 10; ++i) {
    param_get(FW_PARAM_T_MAX, 99);
  }
  tick();
  ck_assert_uint_eq(core.rejects[FW_REJ_OVERRUN], 10);
  ck_assert_uint_eq(hw.rx_count, 0);
  ck_assert_int_eq(core.state, FW_STATE_ACTIVE);
  ck_assert_uint_eq(last_reply().token, FW_RX_HANDLE_MAX - 1);
  /* More than the drain bound stays queued for the next tick. */
  for (unsigned i = 0; i < FW_RX_HANDLE_MAX + FW_RX_DRAIN_MAX + 5; ++i) {
    param_get(FW_PARAM_T_MAX, 1);
  }
  tick();
  ck_assert_uint_eq(hw.rx_count, 5);
  ck_assert_uint_eq(core.rejects[FW_REJ_OVERRUN], 10 + FW_RX_DRAIN_MAX);
  ticks(1);
  /* An Estop beyond the handled frames is still obeyed. */
  for (unsigned i = 0; i < FW_RX_HANDLE_MAX + 3; ++i) {
    param_get(FW_PARAM_T_MAX, 1);
  }
  push8(SPARKY_CAN_ESTOP_FRAME_ID, d);
  tick();
  ck_assert_int_eq(core.state, FW_STATE_ESTOP);
  ck_assert(hw.torque_Nm == 0);
}
END_TEST

/* ------------------------------------------------------------------------ */
/* Parameters                                                               */
/* ------------------------------------------------------------------------ */

START_TEST(param_get_every_id) {
  tick();
  for (unsigned i = 0; i < FW_PARAM_COUNT; ++i) {
    const fw_param_desc *d = &fw_param_table[i];
    param_get(d->id, (uint8_t)i);
    tick();
    struct sparky_can_param_reply_t r = last_reply();
    ck_assert_uint_eq(r.status, FW_PARAM_OK);
    ck_assert_uint_eq(r.param_id, d->id);
    ck_assert_uint_eq(r.token, i);
    float v;
    ck_assert_int_eq(fw_param_get(&core.params, &core.cfg, d->id, &v), FW_PARAM_OK);
    ck_assert(r.value == v);
    ck_assert_ptr_eq(fw_param_by_name(d->name), d);
    ck_assert_ptr_eq(fw_param_by_id(d->id), d);
  }
  param_get(FW_PARAM_NODE_ID, 2);
  tick();
  FEQ(last_reply().value, (float)NODE, 1e-6);
  param_get(200, 3);
  tick();
  ck_assert_uint_eq(last_reply().status, FW_PARAM_UNKNOWN_ID);
  ck_assert(last_reply().value ==
            0.0f); /* no value for an unknown id: 0, not the previous reply's */
  ck_assert_ptr_null(fw_param_by_name("nope"));
  ck_assert_ptr_null(fw_param_by_name(NULL));
  /* fw_param_by_id's direct index agrees with a plain search for every id a
   * frame can carry (and beyond): the entry with that id, or NULL. */
  for (uint32_t id = 0; id < 300u; ++id) {
    const fw_param_desc *want = NULL;
    for (unsigned i = 0; i < FW_PARAM_COUNT; ++i) {
      want = fw_param_table[i].id == id ? &fw_param_table[i] : want;
    }
    ck_assert_ptr_eq(fw_param_by_id(id), want);
  }
  ck_assert_ptr_null(fw_param_by_id(0xFFFFFFFFu));
}
END_TEST

/* docs/protocol.md, Rejected frames: a ParamSet of a read-only or unknown id
 * and a ParamGet of an unknown id count in RejRange (their Status says
 * which); a ParamSet in ACTIVE in RejState, also when its value would be
 * out of limits; a non-finite value in RejNotFinite before anything else. */
START_TEST(param_refusals_counted_by_class) {
  tick();
  param_set(FW_PARAM_TICK_HZ, 500.0f, 1);
  param_set(63, 1.0f, 2);
  param_get(63, 3);
  param_set(FW_PARAM_WATCHDOG_S, 100.0f, 4);
  tick();
  ck_assert_uint_eq(core.rejects[FW_REJ_RANGE], 4);
  ck_assert_uint_eq(last_reply().status, FW_PARAM_OUT_OF_RANGE);
  torque_cmd(5.0, 1);
  tick();
  ck_assert_int_eq(core.state, FW_STATE_ACTIVE);
  param_set(FW_PARAM_WATCHDOG_S, 100.0f, 5);
  tick();
  ck_assert_uint_eq(last_reply().status, FW_PARAM_WRONG_STATE);
  param_set(FW_PARAM_TICK_HZ, NAN, 6);
  tick();
  ck_assert_uint_eq(last_reply().status, FW_PARAM_NOT_FINITE);
  ck_assert_uint_eq(core.rejects[FW_REJ_RANGE], 4);
  ck_assert_uint_eq(core.rejects[FW_REJ_STATE], 1);
  ck_assert_uint_eq(core.rejects[FW_REJ_NOT_FINITE], 1);
  ck_assert_uint_eq(rejects_total(), 6);
  FEQ(core.cfg.watchdog_s, 0.1, 1e-6);
  ck_assert_uint_eq(core.cfg.tick_hz, TICK_HZ);
}
END_TEST

/* docs/protocol.md, Parameters: the order of the ParamSet checks as a host
 * sees it.  A NaN or infinite value is Status 2 in every state and for every
 * id; then ACTIVE refuses every write (5), whatever the id or value; then an
 * unknown id (1), a read-only one (6, also with a value beyond its limits),
 * the firmware's limits (3: beyond +-1e6, T_max above 300, a fractional
 * eq6_inertia) before the library's validation (4, Error its sparky_error).
 * Error is 0 unless Status is 4; Value is the value in force (0 for an
 * unknown id); each refusal is counted in its class and changes nothing. */
START_TEST(param_set_status_order) {
  static const struct {
    uint8_t active, id;
    float v;
    uint8_t status, error;
    fw_reject cls;
  } cases[] = {
      {0, 63, NAN, FW_PARAM_NOT_FINITE, 0, FW_REJ_NOT_FINITE},
      {0, FW_PARAM_NODE_ID, INFINITY, FW_PARAM_NOT_FINITE, 0, FW_REJ_NOT_FINITE},
      {0, FW_PARAM_M1, -INFINITY, FW_PARAM_NOT_FINITE, 0, FW_REJ_NOT_FINITE},
      {0, 63, 1.0f, FW_PARAM_UNKNOWN_ID, 0, FW_REJ_RANGE},
      {0, 15, 2e6f, FW_PARAM_UNKNOWN_ID, 0, FW_REJ_RANGE},
      {0, FW_PARAM_TICK_HZ, 20000.0f, FW_PARAM_READ_ONLY, 0, FW_REJ_RANGE},
      {0, FW_PARAM_NODE_ID, 0.5f, FW_PARAM_READ_ONLY, 0, FW_REJ_RANGE},
      {0, FW_PARAM_M1, 2e6f, FW_PARAM_OUT_OF_RANGE, 0, FW_REJ_RANGE},
      {0, FW_PARAM_M1, -2e6f, FW_PARAM_OUT_OF_RANGE, 0, FW_REJ_RANGE},
      {0, FW_PARAM_T_MAX, 300.5f, FW_PARAM_OUT_OF_RANGE, 0, FW_REJ_RANGE},
      {0, FW_PARAM_EQ6_INERTIA, 0.5f, FW_PARAM_OUT_OF_RANGE, 0, FW_REJ_RANGE},
      {0, FW_PARAM_EQ6_INERTIA, 2.0f, FW_PARAM_INVALID, SPARKY_ERR_OPTION, FW_REJ_RANGE},
      {0, FW_PARAM_M1, -1.0f, FW_PARAM_INVALID, SPARKY_ERR_MASS, FW_REJ_RANGE},
      {1, FW_PARAM_WATCHDOG_S, NAN, FW_PARAM_NOT_FINITE, 0, FW_REJ_NOT_FINITE},
      {1, 63, INFINITY, FW_PARAM_NOT_FINITE, 0, FW_REJ_NOT_FINITE},
      {1, 63, 1.0f, FW_PARAM_WRONG_STATE, 0, FW_REJ_STATE},
      {1, FW_PARAM_TICK_HZ, 500.0f, FW_PARAM_WRONG_STATE, 0, FW_REJ_STATE},
      {1, FW_PARAM_M1, 2e6f, FW_PARAM_WRONG_STATE, 0, FW_REJ_STATE},
      {1, FW_PARAM_M1, -1.0f, FW_PARAM_WRONG_STATE, 0, FW_REJ_STATE},
  };
  tick();
  uint8_t seq = 1;
  for (unsigned i = 0; i < sizeof cases / sizeof cases[0]; ++i) {
    if (cases[i].active && core.state != FW_STATE_ACTIVE) {
      torque_cmd(5.0, seq++);
      tick();
      ck_assert_int_eq(core.state, FW_STATE_ACTIVE);
    }
    sparky_params params = core.params;
    fw_config cfg = core.cfg;
    uint32_t rej[FW_REJ_COUNT];
    memcpy(rej, core.rejects, sizeof rej);
    param_set(cases[i].id, cases[i].v, (uint8_t)i);
    if (cases[i].active) {
      torque_cmd(5.0, seq++); /* the watchdog fed: ACTIVE throughout */
    }
    tick();
    struct sparky_can_param_reply_t r = last_reply();
    ck_assert_msg(r.status == cases[i].status, "case %u: status %u, want %u", i, (unsigned)r.status,
                  (unsigned)cases[i].status);
    ck_assert_uint_eq(r.error, cases[i].error);
    ck_assert_uint_eq(r.token, i);
    ck_assert_uint_eq(r.param_id, cases[i].id);
    float v = 0.0f;
    (void)fw_param_get(&core.params, &core.cfg, cases[i].id, &v);
    ck_assert(r.value == v);
    for (int k = 0; k < FW_REJ_COUNT; ++k) {
      ck_assert_uint_eq(core.rejects[k], rej[k] + (k == (int)cases[i].cls ? 1u : 0u));
    }
    for (unsigned k = 0; k < FW_PARAM_COUNT; ++k) { /* nothing changed */
      float before = 0.0f, after = 0.0f;
      (void)fw_param_get(&params, &cfg, fw_param_table[k].id, &before);
      (void)fw_param_get(&core.params, &core.cfg, fw_param_table[k].id, &after);
      ck_assert(before == after);
    }
  }
}
END_TEST

/* docs/protocol.md, parameter table: the controller settings' defaults
 * (watchdog 0.1 s, zero torque on timeout, ramp 100 N*m/s, telemetry 100 Hz,
 * heartbeat 10 Hz, no reply on command) and the start-up tick_hz and
 * node_id, read over the bus. */
START_TEST(param_defaults_as_documented) {
  static const struct {
    uint8_t id;
    float v;
  } want[] = {{FW_PARAM_WATCHDOG_S, 0.1f},        {FW_PARAM_TIMEOUT_ACTION, 0.0f},
              {FW_PARAM_STOP_RAMP, 100.0f},       {FW_PARAM_TELEMETRY_HZ, 100.0f},
              {FW_PARAM_HEARTBEAT_HZ, 10.0f},     {FW_PARAM_REPLY_ON_COMMAND, 0.0f},
              {FW_PARAM_TICK_HZ, (float)TICK_HZ}, {FW_PARAM_NODE_ID, (float)NODE}};
  tick();
  for (unsigned i = 0; i < sizeof want / sizeof want[0]; ++i) {
    param_get(want[i].id, (uint8_t)i);
    tick();
    struct sparky_can_param_reply_t r = last_reply();
    ck_assert_uint_eq(r.status, FW_PARAM_OK);
    ck_assert_uint_eq(r.error, 0);
    ck_assert_msg(r.value == want[i].v, "id %u: %g, want %g", (unsigned)want[i].id, (double)r.value,
                  (double)want[i].v);
  }
}
END_TEST

START_TEST(param_set_valid_and_used) {
  tick();
  param_set(FW_PARAM_T_MAX, 4.0f, 1);
  tick();
  struct sparky_can_param_reply_t r = last_reply();
  ck_assert_uint_eq(r.status, FW_PARAM_OK);
  FEQ(r.value, 4.0f, 1e-6);
  ck_assert_double_eq_tol((double)core.params.T_max_Nm, 4.0, 1e-6);
  torque_cmd(10.0, 1);
  tick();
  ck_assert((double)hw.torque_Nm <= 4.0 + 1e-4);
  ck_assert_uint_ne(core.out.limiter_bits, 0);
}
END_TEST

START_TEST(param_set_validated_by_library) {
  tick();
  struct {
    uint8_t id;
    float v;
    sparky_error e;
  } cases[] = {
      {FW_PARAM_M1, -1.0f, SPARKY_ERR_MASS},      {FW_PARAM_M, 0.0f, SPARKY_ERR_MASS},
      {FW_PARAM_R1, 0.0f, SPARKY_ERR_LENGTH},     {FW_PARAM_G, -9.81f, SPARKY_ERR_GRAVITY},
      {FW_PARAM_MU3, -0.1f, SPARKY_ERR_FRICTION}, {FW_PARAM_T_MAX, 0.0f, SPARKY_ERR_LIMIT},
      {FW_PARAM_L_L, 0.3f, SPARKY_ERR_GEOMETRY},  {FW_PARAM_EQ6_INERTIA, 0.0f, SPARKY_ERR_OPTION},
  };
  for (unsigned i = 0; i < sizeof cases / sizeof cases[0]; ++i) {
    sparky_params before = core.params;
    param_set(cases[i].id, cases[i].v, (uint8_t)i);
    tick();
    struct sparky_can_param_reply_t r = last_reply();
    ck_assert_uint_eq(r.status, FW_PARAM_INVALID);
    ck_assert_uint_eq(r.error, cases[i].e);
    ck_assert_int_eq(
        memcmp(&before, &core.params, sizeof before),
        0); /* NOLINT(bugprone-suspicious-memory-comparison,cert-exp42-c,cert-flp37-c): bit-exact, no padding */
  }
  /* eq6_inertia is an integer option: 0.5 out of range, 1 valid. */
  sparky_error e;
  ck_assert_int_eq(fw_param_set(&core.params, &core.cfg, FW_PARAM_EQ6_INERTIA, 0.5f, &e),
                   FW_PARAM_OUT_OF_RANGE);
  ck_assert_int_eq(fw_param_set(&core.params, &core.cfg, FW_PARAM_EQ6_INERTIA, 2.0f, &e),
                   FW_PARAM_INVALID);
  ck_assert_int_eq(e, SPARKY_ERR_OPTION);
  ck_assert_int_eq(fw_param_set(&core.params, &core.cfg, FW_PARAM_EQ6_INERTIA, 1.0f, &e),
                   FW_PARAM_OK);
  /* Read-only and unknown ids. */
  param_set(FW_PARAM_NODE_ID, 5.0f, 1);
  tick();
  ck_assert_uint_eq(last_reply().status, FW_PARAM_READ_ONLY);
  param_set(FW_PARAM_TICK_HZ, 5.0f, 1);
  tick();
  ck_assert_uint_eq(last_reply().status, FW_PARAM_READ_ONLY);
  param_set(15, 5.0f, 1);
  tick();
  ck_assert_uint_eq(last_reply().status, FW_PARAM_UNKNOWN_ID);
}
END_TEST

START_TEST(param_controller_limits) {
  tick();
  sparky_error e;
  fw_config *c = &core.cfg;
  sparky_params *p = &core.params;
  ck_assert_int_eq(fw_param_set(p, c, FW_PARAM_WATCHDOG_S, 0.0005f, &e), FW_PARAM_OUT_OF_RANGE);
  ck_assert_int_eq(fw_param_set(p, c, FW_PARAM_WATCHDOG_S, 61.0f, &e), FW_PARAM_OUT_OF_RANGE);
  ck_assert_int_eq(fw_param_set(p, c, FW_PARAM_WATCHDOG_S, 0.5f, &e), FW_PARAM_OK);
  ck_assert_int_eq(fw_param_set(p, c, FW_PARAM_TIMEOUT_ACTION, 2.0f, &e), FW_PARAM_OUT_OF_RANGE);
  ck_assert_int_eq(fw_param_set(p, c, FW_PARAM_STOP_RAMP, 0.0f, &e), FW_PARAM_OUT_OF_RANGE);
  ck_assert_int_eq(fw_param_set(p, c, FW_PARAM_TELEMETRY_HZ, 2000.0f, &e), FW_PARAM_OUT_OF_RANGE);
  ck_assert_int_eq(fw_param_set(p, c, FW_PARAM_TELEMETRY_HZ, 0.05f, &e), FW_PARAM_OUT_OF_RANGE);
  ck_assert_int_eq(fw_param_set(p, c, FW_PARAM_TELEMETRY_HZ, 0.0f, &e), FW_PARAM_OK);
  ck_assert_int_eq(fw_param_set(p, c, FW_PARAM_HEARTBEAT_HZ, 0.0f, &e), FW_PARAM_OUT_OF_RANGE);
  ck_assert_int_eq(fw_param_set(p, c, FW_PARAM_REPLY_ON_COMMAND, 0.5f, &e), FW_PARAM_OUT_OF_RANGE);
  ck_assert_int_eq(fw_config_check(c), 0);
  fw_config bad = *c;
  bad.node_id = 0;
  ck_assert_int_ne(fw_config_check(&bad), 0);
  bad = *c;
  bad.tick_hz = 20000;
  ck_assert_int_ne(fw_config_check(&bad), 0);
}
END_TEST

/* fw_param_set_checked() against fw_param_set(): the same status, error and
 * parameters for every case; the kept model replaced, bit for bit by a fresh
 * sparky_model_init() of the new set, only when a model parameter is set. */
START_TEST(param_set_checked_matches_param_set) {
  static const struct {
    uint32_t id;
    float v;
  } cases[] = {
      {FW_PARAM_MU3, 0.25f},
      {FW_PARAM_M, -3.0f},
      {FW_PARAM_L_L, 0.3f},
      {FW_PARAM_EQ6_INERTIA, -1.0f},
      {FW_PARAM_EQ6_INERTIA, 2.0f},
      {FW_PARAM_T_MAX, 1e9f},
      {FW_PARAM_WATCHDOG_S, 0.5f},
      {FW_PARAM_WATCHDOG_S, 99.0f},
      {FW_PARAM_NODE_ID, 5.0f},
      {15u, 1.0f},
      {FW_PARAM_G, NAN},
  };
  tick();
  for (unsigned i = 0; i < sizeof cases / sizeof cases[0]; ++i) {
    sparky_params p1 = core.params, p2 = core.params;
    fw_config c1 = core.cfg, c2 = core.cfg;
    sparky_model m;
    (void)sparky_model_init(&m, &p2);
    sparky_model kept = m;
    sparky_error e1 = SPARKY_ERR_NULL, e2 = SPARKY_ERR_NULL;
    fw_param_status s1 = fw_param_set(&p1, &c1, cases[i].id, cases[i].v, &e1);
    fw_param_status s2 = fw_param_set_checked(&p2, &c2, &m, cases[i].id, cases[i].v, &e2);
    ck_assert_int_eq(s1, s2);
    ck_assert_int_eq(e1, e2);
    ck_assert_int_eq(
        memcmp(&p1, &p2, sizeof p1),
        0); /* NOLINT(bugprone-suspicious-memory-comparison,cert-exp42-c,cert-flp37-c): bit-exact, no padding */
    ck_assert_int_eq(
        memcmp(&c1, &c2, sizeof c1),
        0); /* NOLINT(bugprone-suspicious-memory-comparison,cert-exp42-c,cert-flp37-c): both copies of one struct */
    if (s2 == FW_PARAM_OK && fw_param_is_model(cases[i].id)) {
      sparky_model fresh;
      ck_assert_uint_eq(sparky_model_init(&fresh, &p2), 0u);
      ck_assert_int_eq(
          memcmp(&fresh, &m, sizeof m),
          0); /* NOLINT(bugprone-suspicious-memory-comparison,cert-exp42-c,cert-flp37-c): bit-exact */
      ck_assert_int_ne(
          memcmp(&kept, &m, sizeof m),
          0); /* NOLINT(bugprone-suspicious-memory-comparison,cert-exp42-c,cert-flp37-c): it did change */
    } else {
      ck_assert_int_eq(
          memcmp(&kept, &m, sizeof m),
          0); /* NOLINT(bugprone-suspicious-memory-comparison,cert-exp42-c,cert-flp37-c): untouched */
    }
  }
  ck_assert(fw_param_is_model(FW_PARAM_EQ6_INERTIA) && !fw_param_is_model(FW_PARAM_WATCHDOG_S));
}
END_TEST

/* ------------------------------------------------------------------------ */
/* Clamp and limiter reports                                                */
/* ------------------------------------------------------------------------ */

static sparky_torque_interval range_at(double theta, double phi, sparky_direction dir,
                                       sparky_mode mode) {
  sparky_input in = {(sparky_real)theta, (sparky_real)phi, 0};
  sparky_torque_interval r;
  (void)sparky_torque_range(&core.params, &in, dir, mode, &r);
  return r;
}

START_TEST(torque_clamped_and_reported) {
  tick();
  /* theta/phi as the wire carries them (0.1 mrad steps). */
  double th = (double)sparky_can_command_theta_decode(sparky_can_command_theta_encode(1.2f));
  double ph = (double)sparky_can_command_phi_decode(sparky_can_command_phi_encode(0.1f));
  sparky_torque_interval r = range_at(th, ph, SPARKY_DIR_FORWARD, SPARKY_MODE_PUSH);
  ck_assert_uint_eq(r.flags & SPARKY_FLAG_INFEASIBLE, 0);
  torque_cmd(250.0, 1);
  tick();
  ck_assert_double_eq_tol((double)hw.torque_Nm, (double)r.hi_Nm, TOL);
  ck_assert_uint_eq(core.out.limiter_bits, r.hi_bits);
  ck_assert_uint_ne(core.out.limiter_bits, 0);
  ck_assert_int_eq(core.state, FW_STATE_ACTIVE); /* clamping is not a fault */
  ck_assert_uint_eq(core.fault_bits, 0);
  ticks(100 - 2);
  torque_cmd(-250.0, 2);
  tick(); /* tick 100: a heartbeat tick */
  ck_assert_double_eq_tol((double)hw.torque_Nm, (double)r.lo_Nm, TOL);
  ck_assert_uint_eq(core.out.limiter_bits, r.lo_bits);
  /* Heartbeat carries the limiter bits; telemetry (tick 105) the requested torque. */
  ck_assert_uint_eq(last_hb().limiter_bits, r.lo_bits & 0x3FFF);
  ticks(5);
  const fw_frame *t = fake_last(&hw, id_of(SPARKY_CAN_TELEMETRY_TORQUE_FRAME_ID));
  struct sparky_can_telemetry_torque_t m;
  sparky_can_telemetry_torque_unpack(&m, t->data, 8);
  ck_assert_int_eq(m.torque_requested, -25000);
  ck_assert_double_eq_tol(
      (double)sparky_can_telemetry_torque_torque_applied_decode(m.torque_applied), (double)r.lo_Nm,
      0.006);
  const fw_frame *rf = fake_last(&hw, id_of(SPARKY_CAN_TELEMETRY_RANGE_FRAME_ID));
  struct sparky_can_telemetry_range_t rm;
  sparky_can_telemetry_range_unpack(&rm, rf->data, 8);
  ck_assert_uint_eq(rm.lo_bits, r.lo_bits & 0x3FFF);
  ck_assert_uint_eq(rm.hi_bits, r.hi_bits & 0x3FFF);
  /* Inside the interval: no limiter. */
  torque_cmd(0.5 * (double)(r.lo_Nm + r.hi_Nm), 3);
  tick();
  ck_assert_uint_eq(core.out.limiter_bits, 0);
}
END_TEST

START_TEST(accel_mode_inverse_then_clamp) {
  tick();
  fw_command cmd = {FW_MODE_ACCEL,    SPARKY_MODE_PUSH, 1, 0, (sparky_real)0.2,
                    (sparky_real)1.2, (sparky_real)0.1};
  fw_eval ev;
  fw_core_evaluate(&core.model, &cmd, &ev);
  ck_assert_uint_eq(ev.flags, 0);
  sparky_input in = {cmd.theta_rad, cmd.phi_rad, 0};
  sparky_real T;
  ck_assert_uint_eq(sparky_inverse(&core.params, &in, SPARKY_DIR_FORWARD, cmd.setpoint, &T), 0);
  ck_assert_double_eq_tol((double)ev.torque_req_Nm, (double)T, TOL);
  ck_assert_double_eq_tol((double)ev.torque_Nm, (double)T, TOL);
  ck_assert_uint_eq(ev.limiter_bits, 0);
  /* Through the frame: the predicted acceleration equals the setpoint. */
  send_cmd(FW_MODE_ACCEL, 0.2, 1.2, 0.1, 0, 1, 1);
  tick();
  ck_assert_int_eq(core.state, FW_STATE_ACTIVE);
  ck_assert_double_eq_tol((double)fw_core_forward(&core)->a_mps2, 0.2, 1e-3);
  /* Far beyond the envelope: clamped to the end of the interval. */
  send_cmd(FW_MODE_ACCEL, 29.0, 1.2, 0.1, 0, 1, 2);
  tick();
  sparky_torque_interval r = core.out.range;
  ck_assert_double_eq_tol((double)hw.torque_Nm, (double)r.hi_Nm, TOL);
  ck_assert_uint_eq(core.out.limiter_bits, r.hi_bits);
  ck_assert_uint_ne(core.out.limiter_bits, 0);
  /* REST with a = 0: torque 0 clamped into the rest interval. */
  cmd.dir = 0;
  cmd.setpoint = 0;
  fw_core_evaluate(&core.model, &cmd, &ev);
  ck_assert_int_eq(ev.dir, SPARKY_DIR_REST);
  ck_assert(ev.torque_req_Nm == 0);
  /* REST with a < 0: the direction follows the sign. */
  cmd.setpoint = (sparky_real)-0.1;
  fw_core_evaluate(&core.model, &cmd, &ev);
  ck_assert_int_eq(ev.dir, SPARKY_DIR_BACKWARD);
}
END_TEST

START_TEST(infeasible_gives_zero_torque) {
  /* Push mode, the link nearly horizontal and leaning back: find a command
   * where sparky_torque_range says infeasible, and check the core's answer. */
  tick();
  fw_command cmd = {FW_MODE_TORQUE, SPARKY_MODE_LIFT_PULL, 1, 0, (sparky_real)5.0, 0, 0};
  int found = 0;
  for (int i = 1; i < 300 && !found; ++i) {
    for (int j = -150; j <= 150 && !found; j += 10) {
      cmd.theta_rad = (sparky_real)(0.01 * i);
      cmd.phi_rad = (sparky_real)(0.01 * j);
      fw_eval ev;
      fw_core_evaluate(&core.model, &cmd, &ev);
      if (ev.flags == 0 && (ev.range.flags & SPARKY_FLAG_INFEASIBLE)) {
        found = 1;
        ck_assert(ev.torque_Nm == 0);
        ck_assert_uint_eq(ev.limiter_bits, FW_LIMIT_INFEASIBLE);
      }
    }
  }
  ck_assert_msg(found, "no infeasible configuration found to test");
}
END_TEST

/* The tick's range, inverse and forward solution come from one
 * linearisation: a torque clamped to an end of the range is exactly
 * feasible there (no constraint flag from rounding), over a sweep that
 * clamps often, in every mode and direction; and the range agrees with the
 * raw-parameter sparky_torque_range(). */
START_TEST(clamped_torque_exactly_feasible) {
  tick();
  const uint32_t constraint_bits =
      SPARKY_FLAG_FLOOR | SPARKY_FLAG_CONTACT | SPARKY_FLAG_CONTACT_DIR | SPARKY_FLAG_TIP_FRONT |
      SPARKY_FLAG_TIP_BACK | SPARKY_FLAG_SLIP | SPARKY_FLAG_TORQUE | SPARKY_FLAG_STICK;
  unsigned clamped = 0, evaluated = 0;
  for (int i = 1; i < 60; ++i) {
    for (int j = -12; j <= 12; j += 3) {
      for (unsigned k = 0; k < 18u; ++k) {
        fw_command cmd = {(uint8_t)(k % 2u ? FW_MODE_ACCEL : FW_MODE_TORQUE),
                          (uint8_t)(k / 2u % 3u),
                          (int8_t)((int)(k / 6u % 3u) - 1),
                          0,
                          0,
                          (sparky_real)(0.05 * i),
                          (sparky_real)(0.1 * j)};
        cmd.setpoint = (sparky_real)(cmd.mode == FW_MODE_TORQUE ? 300.0 * ((i + j) % 2 ? 1 : -1)
                                                                : 29.0 * ((i + j) % 2 ? 1 : -1));
        fw_eval ev;
        fw_core_evaluate(&core.model, &cmd, &ev);
        if (ev.flags != 0u || (ev.range.flags & SPARKY_FLAG_INFEASIBLE)) {
          continue;
        }
        evaluated++;
        clamped += ev.limiter_bits != 0u;
        sparky_state st;
        uint32_t fl = sparky_linear_evaluate(&ev.lin, ev.torque_Nm, &st);
        ck_assert_msg((fl & constraint_bits) == 0u,
                      "theta %g phi %g mode %u dir %d: torque %.9g in [%.9g, %.9g] flagged 0x%x",
                      (double)cmd.theta_rad, (double)cmd.phi_rad, (unsigned)cmd.contact_mode,
                      (int)cmd.dir, (double)ev.torque_Nm, (double)ev.range.lo_Nm,
                      (double)ev.range.hi_Nm, (unsigned)fl);
        sparky_input in = {cmd.theta_rad, cmd.phi_rad, 0};
        sparky_torque_interval r;
        ck_assert_uint_eq(
            sparky_torque_range(&core.params, &in, ev.dir, (sparky_mode)cmd.contact_mode, &r) &
                SPARKY_FLAGS_INVALID,
            0);
        FEQ(ev.range.lo_Nm, r.lo_Nm, TOL * (1.0 + fabs((double)r.lo_Nm)));
        FEQ(ev.range.hi_Nm, r.hi_Nm, TOL * (1.0 + fabs((double)r.hi_Nm)));
      }
    }
  }
  ck_assert_uint_gt(evaluated, 500);
  ck_assert_uint_gt(clamped, 200); /* the sweep must clamp often, or it tests nothing */
  /* Through the tick: clamped to hi, the telemetry's forward flags carry no constraint bit. */
  torque_cmd(250.0, 1);
  tick();
  ck_assert_uint_ne(core.out.limiter_bits, 0);
  ck_assert(hw.torque_Nm == core.out.range.hi_Nm);
  ck_assert_uint_eq(fw_core_forward(&core)->flags & constraint_bits, 0);
}
END_TEST

/* The core's model follows its parameters: accepted ParamSets re-check it,
 * rejected ones leave it; fw_core_params_changed() after a direct write. */
START_TEST(model_follows_params) {
  tick();
  ck_assert_int_eq(
      memcmp(&core.model.p, &core.params, sizeof core.params),
      0); /* NOLINT(bugprone-suspicious-memory-comparison,cert-exp42-c,cert-flp37-c): bit-exact, no padding */
  ck_assert_uint_eq(core.model.flags, 0);
  param_set(FW_PARAM_MU3, 0.25f, 1);
  tick();
  ck_assert_uint_eq(last_reply().status, FW_PARAM_OK);
  FEQ(core.model.p.mu3, 0.25, 1e-7);
  sparky_model before = core.model;
  param_set(FW_PARAM_M, -3.0f, 2); /* invalid: rejected, nothing changes */
  tick();
  ck_assert_uint_eq(last_reply().status, FW_PARAM_INVALID);
  ck_assert_int_eq(
      memcmp(&before, &core.model, sizeof before),
      0); /* NOLINT(bugprone-suspicious-memory-comparison,cert-exp42-c,cert-flp37-c): bit-exact copy */
  core.params.T_max_Nm = (sparky_real)2.0;
  fw_core_params_changed(&core);
  FEQ(core.model.p.T_max_Nm, 2.0, 1e-7);
  torque_cmd(20.0, 1);
  tick();
  FEQ(hw.torque_Nm, 2.0, 1e-5);
  ck_assert_uint_ne(core.out.limiter_bits & SPARKY_FLAG_TORQUE, 0);
}
END_TEST

/* An evaluation is reused while the setpoint and the parameters stay: the
 * ticks between Commands give the same torque and telemetry as evaluating
 * afresh; a parameter change or a new setpoint evaluates again. */
START_TEST(evaluation_reused_until_a_change) {
  setup_wide_range();
  tick();
  torque_cmd(20.0, 1);
  tick();
  FEQ(hw.torque_Nm, 20.0, 1e-5);
  fw_command evaluated = core.out_cmd;
  fw_eval first = core.out;
  ticks(50); /* no frame in (watchdog 0.1 s): the cached evaluation, unchanged */
  ck_assert_uint_eq(core.out_cached, 1);
  ck_assert(core.out.torque_Nm == first.torque_Nm && core.out.range.hi_Nm == first.range.hi_Nm);
  ck_assert_int_eq(
      memcmp(&core.out_cmd, &evaluated, sizeof evaluated),
      0); /* NOLINT(bugprone-suspicious-memory-comparison,cert-exp42-c,cert-flp37-c): the same copy */
  FEQ(hw.torque_Nm, 20.0, 1e-5);
  /* A direct write (port code may do it) with fw_core_params_changed(): the
   * next tick, without a Command, is evaluated on the new model. */
  core.params.T_max_Nm = (sparky_real)2.0;
  fw_core_params_changed(&core);
  ck_assert_uint_eq(core.out_cached, 0);
  tick();
  FEQ(hw.torque_Nm, 2.0, 1e-5);
  ck_assert_uint_ne(core.out.limiter_bits & SPARKY_FLAG_TORQUE, 0);
  ck_assert_uint_eq(fw_core_forward(&core)->flags & SPARKY_FLAG_TORQUE,
                    0); /* on the range's end: feasible */
  /* The same Command with only another Seq: the evaluation is kept (its
   * result cannot differ); another setpoint is evaluated. */
  ck_assert_uint_eq(core.out_cmd.seq, 1);
  torque_cmd(20.0, 2);
  tick();
  FEQ(hw.torque_Nm, 2.0, 1e-5);
  ck_assert_uint_eq(core.cmd.seq, 2);     /* accepted */
  ck_assert_uint_eq(core.out_cmd.seq, 1); /* judged on the kept evaluation: not evaluated again */
  ck_assert_uint_eq(core.st_cached, 1);   /* the forward solution computed above is kept too */
  torque_cmd(1.0, 3);
  tick();
  FEQ(hw.torque_Nm, 1.0, 1e-5);
  ck_assert(core.out_cmd.setpoint == (sparky_real)1.0);
}
END_TEST

/* The kept evaluation equals a fresh one of the setpoint in force, and the
 * forward solution equals a fresh one at the applied torque. */
static void expect_as_fresh(void) {
  fw_eval fresh;
  fw_core_evaluate(&core.model, &core.cmd, &fresh);
  ck_assert(fresh.torque_Nm == core.out.torque_Nm && fresh.torque_req_Nm == core.out.torque_req_Nm);
  ck_assert_uint_eq(fresh.limiter_bits, core.out.limiter_bits);
  ck_assert_uint_eq(fresh.flags, core.out.flags);
  ck_assert_int_eq(fresh.dir, core.out.dir);
  ck_assert(fresh.range.lo_Nm == core.out.range.lo_Nm && fresh.range.hi_Nm == core.out.range.hi_Nm);
  ck_assert_uint_eq(fresh.range.flags, core.out.range.flags);
  ck_assert_uint_eq(fresh.range.lo_bits, core.out.range.lo_bits);
  ck_assert_uint_eq(fresh.range.hi_bits, core.out.range.hi_bits);
  sparky_state st;
  const sparky_state *kept = fw_core_forward(&core);
  ck_assert_uint_eq(sparky_linear_evaluate(&fresh.lin, hw.torque_Nm, &st), kept->flags);
  ck_assert_uint_eq(core.st.flags, kept->flags);
  ck_assert(st.a_mps2 == kept->a_mps2 && st.F_Lx_N == kept->F_Lx_N && st.F_Ly_N == kept->F_Ly_N);
  ck_assert(st.margins.slip_N == kept->margins.slip_N &&
            st.margins.tip_front_Nm == kept->margins.tip_front_Nm);
}

/* A new setpoint at the kept configuration (theta, phi, contact mode,
 * direction used) is evaluated on the kept linearisation and range; any of
 * them changing, or the model, linearises again. */
START_TEST(linearisation_kept_for_the_configuration) {
  boot_active(20.0);
  uint32_t lin = core.linearizations, ev = core.evaluations;
  expect_as_fresh();
  torque_cmd(5.0, 2); /* a new torque: kept */
  tick();
  ck_assert_uint_eq(core.evaluations, ev + 1u);
  ck_assert_uint_eq(core.linearizations, lin);
  FEQ(hw.torque_Nm, 5.0, 1e-5);
  expect_as_fresh();
  torque_cmd(500.0, 3); /* clamped on the kept range */
  tick();
  ck_assert_uint_eq(core.linearizations, lin);
  ck_assert_uint_ne(core.out.limiter_bits, 0);
  expect_as_fresh();
  /* Acceleration at rest with a positive setpoint moves forward, as the
   * torque Commands did (direction 1): kept.  A negative one moves
   * backward: another direction, linearised again. */
  send_cmd(FW_MODE_ACCEL, 0.2, 1.2, 0.1, 0, 0, 4);
  tick();
  ck_assert_uint_eq(core.linearizations, lin);
  ck_assert_int_eq(core.out.dir, SPARKY_DIR_FORWARD);
  expect_as_fresh();
  send_cmd(FW_MODE_ACCEL, -0.2, 1.2, 0.1, 0, 0, 5);
  tick();
  ck_assert_uint_eq(core.linearizations, ++lin);
  ck_assert_int_eq(core.out.dir, SPARKY_DIR_BACKWARD);
  expect_as_fresh();
  /* theta, phi or the contact mode changing: linearised again. */
  send_cmd(FW_MODE_TORQUE, 5.0, 1.2, 0.1, 0, 1, 6); /* direction back to forward */
  tick();
  ck_assert_uint_eq(core.linearizations, ++lin);
  send_cmd(FW_MODE_TORQUE, 5.0, 1.1, 0.1, 0, 1, 7);
  tick();
  ck_assert_uint_eq(core.linearizations, ++lin);
  expect_as_fresh();
  send_cmd(FW_MODE_TORQUE, 5.0, 1.1, 0.0, 0, 1, 8);
  tick();
  ck_assert_uint_eq(core.linearizations, ++lin);
  expect_as_fresh();
  send_cmd(FW_MODE_TORQUE, 5.0, 1.1, 0.0, 1, 1, 9);
  tick();
  ck_assert_uint_eq(core.linearizations, ++lin);
  expect_as_fresh();
  /* A new model: linearised again at the same configuration. */
  core.params.T_max_Nm = (sparky_real)3.0;
  fw_core_params_changed(&core);
  tick();
  ck_assert_uint_eq(core.linearizations, ++lin);
  ck_assert(hw.torque_Nm <= (sparky_real)3.0);
  expect_as_fresh();
}
END_TEST

/* The forward solution is computed when Telemetry (or a port) needs it, not
 * in the tick whose torque changed, and Telemetry carries the fresh one. */
START_TEST(forward_solution_when_needed) {
  setup_wide_range();
  boot_active(20.0);
  ticks(9); /* past the tick's Telemetry (every 10th) */
  torque_cmd(12.0, 2);
  hw.tx_count = 0;
  tick(); /* a new torque, no Telemetry due in this tick */
  ck_assert_uint_eq(fake_count(&hw, id_of(SPARKY_CAN_TELEMETRY_STATUS_FRAME_ID)), 0);
  FEQ(hw.torque_Nm, 12.0, 1e-5);
  ck_assert(core.st_cached == 0u || !(core.st_torque_Nm == core.torque_Nm));
  unsigned waited = 0;
  do {
    hw.tx_count = 0;
    tick();
  } while (fake_count(&hw, id_of(SPARKY_CAN_TELEMETRY_STATUS_FRAME_ID)) == 0u && ++waited < 20u);
  ck_assert_uint_lt(waited, 10);
  ck_assert_uint_eq(core.st_cached, 1); /* computed for the Telemetry just sent */
  ck_assert(core.st_torque_Nm == core.torque_Nm);
  fw_eval fresh;
  fw_core_evaluate(&core.model, &core.cmd, &fresh);
  sparky_state st;
  uint32_t ff = sparky_linear_evaluate(&fresh.lin, core.torque_Nm, &st);
  struct sparky_can_telemetry_torque_t tt;
  struct sparky_can_telemetry_status_t ts;
  const fw_frame *ft = fake_last(&hw, id_of(SPARKY_CAN_TELEMETRY_TORQUE_FRAME_ID));
  const fw_frame *fs = fake_last(&hw, id_of(SPARKY_CAN_TELEMETRY_STATUS_FRAME_ID));
  ck_assert_ptr_nonnull(ft);
  ck_assert_ptr_nonnull(fs);
  ck_assert_int_eq(sparky_can_telemetry_torque_unpack(&tt, ft->data, 8), 0);
  ck_assert_int_eq(sparky_can_telemetry_status_unpack(&ts, fs->data, 8), 0);
  ck_assert_int_eq(tt.accel_predicted,
                   sparky_can_telemetry_torque_accel_predicted_encode((float)st.a_mps2));
  ck_assert_uint_eq(ts.forward_flags, ff & 0x3FFFu);
  ck_assert(st.a_mps2 != (sparky_real)0.0); /* a real prediction, not a default */
}
END_TEST

/* ------------------------------------------------------------------------ */
/* Sequence counters and periodic frames                                    */
/* ------------------------------------------------------------------------ */

START_TEST(heartbeat_sequence_and_echo) {
  tick();
  torque_cmd(5.0, 42);
  ticks(999); /* ticks 0 .. 999: heartbeats at 0, 100, ..., 900 */
  unsigned n = fake_count(&hw, id_of(SPARKY_CAN_HEARTBEAT_FRAME_ID));
  ck_assert_uint_eq(n, 10);
  /* Walk the heartbeats: HbSeq 0, 1, 2, ...; echo 0 before the command. */
  unsigned k = 0;
  for (unsigned i = 0; i < hw.tx_count; ++i) {
    if (hw.tx[i].id != id_of(SPARKY_CAN_HEARTBEAT_FRAME_ID)) {
      continue;
    }
    struct sparky_can_heartbeat_t h;
    sparky_can_heartbeat_unpack(&h, hw.tx[i].data, 8);
    ck_assert_uint_eq(h.hb_seq, k);
    ck_assert_uint_eq(h.cmd_seq_echo, k == 0 ? 0 : 42);
    ++k;
  }
  /* TelemetryTorque carries its own counter and the same echo. */
  k = 0;
  for (unsigned i = 0; i < hw.tx_count; ++i) {
    if (hw.tx[i].id != id_of(SPARKY_CAN_TELEMETRY_TORQUE_FRAME_ID)) {
      continue;
    }
    struct sparky_can_telemetry_torque_t t;
    sparky_can_telemetry_torque_unpack(&t, hw.tx[i].data, 8);
    ck_assert_uint_eq(t.tlm_seq, k & 0xFF);
    ++k;
  }
  ck_assert_uint_gt(k, 0);
}
END_TEST

START_TEST(periodic_rates) {
  /* 1000 ticks at 1 kHz = 1 s: 10 heartbeats (each with BusHealth, Rejects,
   * Timing) and 100 of each telemetry frame. */
  ticks(1000);
  ck_assert_uint_eq(fake_count(&hw, id_of(SPARKY_CAN_HEARTBEAT_FRAME_ID)), 10);
  ck_assert_uint_eq(fake_count(&hw, id_of(SPARKY_CAN_BUS_HEALTH_FRAME_ID)), 10);
  ck_assert_uint_eq(fake_count(&hw, id_of(SPARKY_CAN_REJECTS_FRAME_ID)), 10);
  ck_assert_uint_eq(fake_count(&hw, id_of(SPARKY_CAN_TIMING_FRAME_ID)), 10);
  ck_assert_uint_eq(fake_count(&hw, id_of(SPARKY_CAN_TELEMETRY_TORQUE_FRAME_ID)), 100);
  ck_assert_uint_eq(fake_count(&hw, id_of(SPARKY_CAN_TELEMETRY_FORCES_FRAME_ID)), 100);
  ck_assert_uint_eq(fake_count(&hw, id_of(SPARKY_CAN_TELEMETRY_MARGINS_A_FRAME_ID)), 100);
  ck_assert_uint_eq(fake_count(&hw, id_of(SPARKY_CAN_TELEMETRY_MARGINS_B_FRAME_ID)), 100);
  ck_assert_uint_eq(fake_count(&hw, id_of(SPARKY_CAN_TELEMETRY_RANGE_FRAME_ID)), 100);
  /* 250 Hz telemetry, 50 Hz heartbeat. */
  param_set(FW_PARAM_TELEMETRY_HZ, 250.0f, 1);
  param_set(FW_PARAM_HEARTBEAT_HZ, 50.0f, 2);
  tick();
  fake_clear_tx(&hw);
  ticks(1000);
  /* Every fifth group is due in a heartbeat tick and goes out one tick
   * later (periodic_groups_apart): the window's last may fall outside it. */
  ck_assert_uint_ge(fake_count(&hw, id_of(SPARKY_CAN_TELEMETRY_TORQUE_FRAME_ID)), 249);
  ck_assert_uint_le(fake_count(&hw, id_of(SPARKY_CAN_TELEMETRY_TORQUE_FRAME_ID)), 250);
  ck_assert_uint_eq(fake_count(&hw, id_of(SPARKY_CAN_HEARTBEAT_FRAME_ID)), 50);
  /* Telemetry off. */
  param_set(FW_PARAM_TELEMETRY_HZ, 0.0f, 3);
  tick();
  fake_clear_tx(&hw);
  ticks(1000);
  ck_assert_uint_eq(fake_count(&hw, id_of(SPARKY_CAN_TELEMETRY_TORQUE_FRAME_ID)), 0);
  ck_assert_uint_eq(fake_count(&hw, id_of(SPARKY_CAN_HEARTBEAT_FRAME_ID)), 50);
  /* Timing and uptime. */
  const fw_frame *t = fake_last(&hw, id_of(SPARKY_CAN_TIMING_FRAME_ID));
  struct sparky_can_timing_t tm;
  sparky_can_timing_unpack(&tm, t->data, 8);
  ck_assert_uint_eq(tm.tick_cycles, 1000); /* the fake counter */
  ck_assert_uint_eq(tm.uptime_ms, 3000);   /* last heartbeat at tick 3000 */
}
END_TEST

/* docs/protocol.md, Bus budget: each periodic message but Heartbeat has a
 * rate divider (every N-th group, the first included; 0 off), a parameter
 * like any other (limits, ACTIVE refused), kept per message. */
START_TEST(periodic_message_dividers) {
  tick();
  param_set(FW_PARAM_DIV_FIRST + FW_PER_TLM_FORCES, 0.0f, 1);
  param_set(FW_PARAM_DIV_FIRST + FW_PER_TLM_RANGE, 4.0f, 2);
  param_set(FW_PARAM_DIV_FIRST + FW_PER_TLM_TORQUE, 2.0f, 3);
  param_set(FW_PARAM_DIV_FIRST + FW_PER_HB_TIMING, 5.0f, 4);
  param_set(FW_PARAM_DIV_FIRST + FW_PER_HB_REJECTS, 0.0f, 5);
  tick();
  ck_assert_uint_eq(core.cfg.div[FW_PER_TLM_RANGE], 4);
  fake_clear_tx(&hw);
  ticks(2000); /* 200 telemetry groups, 20 heartbeat groups */
  ck_assert_uint_eq(fake_count(&hw, id_of(SPARKY_CAN_TELEMETRY_FORCES_FRAME_ID)), 0);
  ck_assert_uint_eq(fake_count(&hw, id_of(SPARKY_CAN_TELEMETRY_RANGE_FRAME_ID)), 50);
  ck_assert_uint_eq(fake_count(&hw, id_of(SPARKY_CAN_TELEMETRY_TORQUE_FRAME_ID)), 100);
  ck_assert_uint_eq(fake_count(&hw, id_of(SPARKY_CAN_TELEMETRY_MARGINS_A_FRAME_ID)), 200);
  ck_assert_uint_eq(fake_count(&hw, id_of(SPARKY_CAN_TELEMETRY_STATUS_FRAME_ID)), 200);
  ck_assert_uint_eq(fake_count(&hw, id_of(SPARKY_CAN_HEARTBEAT_FRAME_ID)), 20);
  ck_assert_uint_eq(fake_count(&hw, id_of(SPARKY_CAN_TIMING_FRAME_ID)), 4);
  ck_assert_uint_eq(fake_count(&hw, id_of(SPARKY_CAN_REJECTS_FRAME_ID)), 0);
  ck_assert_uint_eq(fake_count(&hw, id_of(SPARKY_CAN_BUS_HEALTH_FRAME_ID)), 20);
  /* TelemetryStatus names the last TelemetryTorque sent. */
  const fw_frame *st = fake_last(&hw, id_of(SPARKY_CAN_TELEMETRY_STATUS_FRAME_ID));
  const fw_frame *tq = fake_last(&hw, id_of(SPARKY_CAN_TELEMETRY_TORQUE_FRAME_ID));
  ck_assert_uint_eq(st->data[4], tq->data[7]);
  /* Limits: whole numbers 0..1000. */
  param_set(FW_PARAM_DIV_FIRST + FW_PER_TLM_RANGE, 1001.0f, 6);
  tick();
  ck_assert_uint_eq(last_reply().status, FW_PARAM_OUT_OF_RANGE);
  param_set(FW_PARAM_DIV_FIRST + FW_PER_TLM_RANGE, 2.5f, 7);
  tick();
  ck_assert_uint_eq(last_reply().status, FW_PARAM_OUT_OF_RANGE);
  ck_assert_uint_eq(core.cfg.div[FW_PER_TLM_RANGE], 4);
  /* Back to 1: every group again. */
  param_set(FW_PARAM_DIV_FIRST + FW_PER_TLM_FORCES, 1.0f, 8);
  tick();
  fake_clear_tx(&hw);
  ticks(1000);
  ck_assert_uint_eq(fake_count(&hw, id_of(SPARKY_CAN_TELEMETRY_FORCES_FRAME_ID)), 100);
  ck_assert_ptr_eq(fw_param_by_name("div_telemetry_forces"),
                   fw_param_by_id(FW_PARAM_DIV_FIRST + FW_PER_TLM_FORCES));
}
END_TEST

/* Late ticks (1, 3, 2 ms apart) keep the rates: the schedule is on the
 * node's clock, not on the tick count. */
START_TEST(periodic_rates_with_late_ticks) {
  static const unsigned step_us[3] = {1000, 3000, 2000};
  unsigned i = 0;
  while (hw.now_us < 1000000u) {
    fw_core_tick(&core);
    hw.now_us += step_us[i++ % 3];
  }
  ck_assert_uint_lt(core.ticks, 600); /* about 500 ticks in the second */
  ck_assert_uint_eq(fake_count(&hw, id_of(SPARKY_CAN_HEARTBEAT_FRAME_ID)), 10);
  ck_assert_uint_eq(fake_count(&hw, id_of(SPARKY_CAN_TELEMETRY_TORQUE_FRAME_ID)), 100);
  /* A stall of 350 ms: one heartbeat when it ends, not a burst of three,
   * and the next one a period later. */
  fake_clear_tx(&hw);
  hw.now_us += 350000u;
  tick();
  ck_assert_uint_eq(fake_count(&hw, id_of(SPARKY_CAN_HEARTBEAT_FRAME_ID)), 1);
  ticks(99);
  ck_assert_uint_eq(fake_count(&hw, id_of(SPARKY_CAN_HEARTBEAT_FRAME_ID)), 1);
  tick();
  ck_assert_uint_eq(fake_count(&hw, id_of(SPARKY_CAN_HEARTBEAT_FRAME_ID)), 2);
}
END_TEST

/* Ticks n times; returns how many of them sent both a Heartbeat and a
 * TelemetryTorque, and adds up the TelemetryTorque frames in *tlm, the
 * Heartbeats in *hb and, if off is not NULL, in *off the telemetry ticks off
 * the phase of the defaults (ticks 5, 15, ...). */
static unsigned ticks_counting_both(unsigned n, unsigned *tlm, unsigned *hb, unsigned *off) {
  unsigned both = 0;
  for (unsigned i = 0; i < n; ++i) {
    fake_clear_tx(&hw);
    uint64_t t = core.ticks;
    tick();
    unsigned nt = fake_count(&hw, id_of(SPARKY_CAN_TELEMETRY_TORQUE_FRAME_ID));
    unsigned nh = fake_count(&hw, id_of(SPARKY_CAN_HEARTBEAT_FRAME_ID));
    both += (nt > 0u && nh > 0u) ? 1u : 0u;
    *tlm += nt;
    *hb += nh;
    if (off != NULL && nt > 0u && t % 10u != 5u) {
      ++*off;
    }
  }
  return both;
}

/* The two periodic groups do not share a tick (14 frames at once): with the
 * defaults telemetry runs half a period after the heartbeat (ticks 5, 15,
 * ...); with rates set later a telemetry group due in a heartbeat tick goes
 * out in the next one.  The rates are kept, and a telemetry group at the
 * tick rate (a period under two ticks) never waits. */
START_TEST(periodic_groups_apart) {
  unsigned tlm = 0, hb = 0, off = 0;
  ck_assert_uint_eq(ticks_counting_both(1000, &tlm, &hb, &off), 0);
  ck_assert_uint_eq(tlm, 100);
  ck_assert_uint_eq(hb, 10);
  ck_assert_uint_eq(off, 0);
  /* Rates from a ParamSet, over 2 s each: 250 Hz with a 50 Hz heartbeat
   * (both schedules restart in the same tick, so every fifth telemetry group
   * falls on a heartbeat tick), 500 Hz (a period of two ticks), still apart;
   * 1 kHz, every tick: waiting would lose a group, so the heartbeat ticks
   * carry both. */
  static const struct {
    float tlm_hz;
    unsigned both, tlm_min, tlm_max;
  } rates[] = {{250.0f, 0, 499, 500}, {500.0f, 0, 999, 1000}, {1000.0f, 100, 2000, 2000}};
  param_set(FW_PARAM_HEARTBEAT_HZ, 50.0f, 1);
  for (unsigned k = 0; k < sizeof rates / sizeof rates[0]; ++k) {
    param_set(FW_PARAM_TELEMETRY_HZ, rates[k].tlm_hz, (uint8_t)(2u + k));
    tick();
    tlm = hb = 0;
    ck_assert_uint_eq(ticks_counting_both(2000, &tlm, &hb, NULL), rates[k].both);
    ck_assert_uint_ge(tlm, rates[k].tlm_min);
    ck_assert_uint_le(tlm, rates[k].tlm_max);
    ck_assert_uint_eq(hb, 100);
  }
}
END_TEST

START_TEST(reply_on_command) {
  tick();
  param_set(FW_PARAM_REPLY_ON_COMMAND, 1.0f, 1);
  param_set(FW_PARAM_TELEMETRY_HZ, 0.0f, 2);
  tick();
  fake_clear_tx(&hw);
  for (unsigned i = 1; i <= 20; ++i) {
    torque_cmd(1.0, (uint8_t)i);
    tick();
    const fw_frame *t = fake_last(&hw, id_of(SPARKY_CAN_TELEMETRY_TORQUE_FRAME_ID));
    struct sparky_can_telemetry_torque_t m;
    sparky_can_telemetry_torque_unpack(&m, t->data, 8);
    ck_assert_uint_eq(m.cmd_seq_echo, i);
    ck_assert_int_eq(m.torque_requested, 100);
  }
  ck_assert_uint_eq(fake_count(&hw, id_of(SPARKY_CAN_TELEMETRY_TORQUE_FRAME_ID)), 20);
  ticks(5); /* no command, no reply */
  ck_assert_uint_eq(fake_count(&hw, id_of(SPARKY_CAN_TELEMETRY_TORQUE_FRAME_ID)), 20);
}
END_TEST

/* docs/protocol.md: with reply_on_command the Command is answered in its own
 * tick; when the periodic group goes out in that tick its TelemetryTorque is
 * the answer, so the tick carries one TelemetryTorque, never two. */
START_TEST(reply_on_command_with_periodic_telemetry) {
  tick();
  param_set(FW_PARAM_REPLY_ON_COMMAND, 1.0f, 1);
  tick();
  unsigned groups = 0;
  for (unsigned i = 1; i <= 30; ++i) {
    fake_clear_tx(&hw);
    torque_cmd(1.0, (uint8_t)i);
    tick();
    ck_assert_uint_eq(fake_count(&hw, id_of(SPARKY_CAN_TELEMETRY_TORQUE_FRAME_ID)), 1);
    const fw_frame *t = fake_last(&hw, id_of(SPARKY_CAN_TELEMETRY_TORQUE_FRAME_ID));
    struct sparky_can_telemetry_torque_t m;
    ck_assert_int_eq(sparky_can_telemetry_torque_unpack(&m, t->data, t->dlc), 0);
    ck_assert_uint_eq(m.cmd_seq_echo, i);
    groups += fake_count(&hw, id_of(SPARKY_CAN_TELEMETRY_STATUS_FRAME_ID));
  }
  ck_assert_uint_eq(groups, 3); /* 100 Hz over 30 ticks of 1 ms */
}
END_TEST

/* The last BusHealth frame sent, unpacked. */
static struct sparky_can_bus_health_t last_bus_health(void) {
  struct sparky_can_bus_health_t m;
  ck_assert_int_eq(
      sparky_can_bus_health_unpack(&m, last_of(SPARKY_CAN_BUS_HEALTH_FRAME_ID)->data, 8), 0);
  return m;
}

START_TEST(tx_failures_counted) {
  tick();
  hw.tx_fail = 1;
  ticks(100);
  hw.tx_fail = 0;
  ck_assert_uint_gt(core.tx_failures, 0);
  ticks(100);
  const fw_frame *b = fake_last(&hw, id_of(SPARKY_CAN_BUS_HEALTH_FRAME_ID));
  struct sparky_can_bus_health_t m;
  sparky_can_bus_health_unpack(&m, b->data, 8);
  ck_assert_uint_eq(m.tx_failures, core.tx_failures);
}
END_TEST

/* The 32-bit count saturates (white-box: one below the top), and BusHealth
 * carries 65535, never a wrapped small number. */
START_TEST(tx_failures_saturate) {
  tick();
  core.tx_failures = 0xFFFFFFFEu;
  hw.tx_fail = 1;
  ticks(100);
  hw.tx_fail = 0;
  ck_assert_uint_eq(core.tx_failures, 0xFFFFFFFFu);
  ticks(100);
  ck_assert_uint_eq(last_bus_health().tx_failures, 65535);
}
END_TEST

/* docs/protocol.md, Timing step 8: the heartbeat group is Heartbeat,
 * BusHealth, Rejects, Timing, TickStats, Counters, RejectTotalsA and
 * RejectTotalsB, one of each in one tick; the telemetry group the six
 * Telemetry* frames in one tick, TelemetryStatus last. */
START_TEST(periodic_groups_contents) {
  static const uint32_t hb_group[8] = {
      SPARKY_CAN_HEARTBEAT_FRAME_ID,       SPARKY_CAN_BUS_HEALTH_FRAME_ID,
      SPARKY_CAN_REJECTS_FRAME_ID,         SPARKY_CAN_TIMING_FRAME_ID,
      SPARKY_CAN_TICK_STATS_FRAME_ID,      SPARKY_CAN_COUNTERS_FRAME_ID,
      SPARKY_CAN_REJECT_TOTALS_A_FRAME_ID, SPARKY_CAN_REJECT_TOTALS_B_FRAME_ID};
  static const uint32_t tlm_group[6] = {
      SPARKY_CAN_TELEMETRY_TORQUE_FRAME_ID,    SPARKY_CAN_TELEMETRY_FORCES_FRAME_ID,
      SPARKY_CAN_TELEMETRY_MARGINS_A_FRAME_ID, SPARKY_CAN_TELEMETRY_MARGINS_B_FRAME_ID,
      SPARKY_CAN_TELEMETRY_RANGE_FRAME_ID,     SPARKY_CAN_TELEMETRY_STATUS_FRAME_ID};
  unsigned hb_ticks = 0, tlm_ticks = 0;
  for (unsigned i = 0; i < 200; ++i) {
    fake_clear_tx(&hw);
    tick();
    unsigned nh = fake_count(&hw, id_of(SPARKY_CAN_HEARTBEAT_FRAME_ID));
    unsigned nt = fake_count(&hw, id_of(SPARKY_CAN_TELEMETRY_TORQUE_FRAME_ID));
    for (unsigned k = 0; k < 8; ++k) {
      ck_assert_uint_eq(fake_count(&hw, id_of(hb_group[k])), nh);
    }
    for (unsigned k = 0; k < 6; ++k) {
      ck_assert_uint_eq(fake_count(&hw, id_of(tlm_group[k])), nt);
    }
    ck_assert_uint_le(nh, 1);
    ck_assert_uint_le(nt, 1);
    if (nt == 1u) {
      unsigned last_tlm = 0;
      for (unsigned k = 0; k < hw.tx_count; ++k) {
        uint32_t cmd = hw.tx[k].id & FW_CMD_MASK;
        if (cmd >= (SPARKY_CAN_TELEMETRY_TORQUE_FRAME_ID & FW_CMD_MASK) &&
            cmd <= (SPARKY_CAN_TELEMETRY_RANGE_FRAME_ID & FW_CMD_MASK)) {
          last_tlm = k;
        }
      }
      ck_assert_uint_eq(hw.tx[hw.tx_count - 1u].id, id_of(SPARKY_CAN_TELEMETRY_STATUS_FRAME_ID));
      ck_assert_uint_lt(last_tlm, hw.tx_count - 1u);
    }
    hb_ticks += nh;
    tlm_ticks += nt;
  }
  ck_assert_uint_eq(hb_ticks, 2);
  ck_assert_uint_eq(tlm_ticks, 20);
}
END_TEST

/* docs/protocol.md, Heartbeat: ControlMode is the mode of the setpoint in
 * force (0 idle, 1 torque, 2 accel; idle again after a watchdog timeout),
 * WatchdogExpired is 1 from the timeout until the next accepted Command
 * (also across the ClearFaults), CmdSeqEcho the last accepted Seq. */
START_TEST(heartbeat_mode_and_watchdog_flag) {
  tick();
  torque_cmd(5.0, 1);
  ticks(100); /* the heartbeat at 100 ms; the watchdog expires at 101 ms */
  struct sparky_can_heartbeat_t h = last_hb();
  ck_assert_uint_eq(h.state, FW_STATE_ACTIVE);
  ck_assert_uint_eq(h.control_mode, FW_MODE_TORQUE);
  ck_assert_uint_eq(h.watchdog_expired, 0);
  ck_assert_uint_eq(h.cmd_seq_echo, 1);
  ticks(100);
  h = last_hb();
  ck_assert_uint_eq(h.state, FW_STATE_FAULT);
  ck_assert_uint_eq(h.control_mode, FW_MODE_IDLE);
  ck_assert_uint_eq(h.watchdog_expired, 1);
  clear_faults(0);
  ticks(100);
  h = last_hb();
  ck_assert_uint_eq(h.state, FW_STATE_IDLE);
  ck_assert_uint_eq(h.watchdog_expired, 1);
  send_cmd(FW_MODE_ACCEL, 0.2, 1.2, 0.1, 0, 1, 9);
  ticks(100); /* accepted at 301 ms, the heartbeat at 400 ms */
  h = last_hb();
  ck_assert_uint_eq(h.state, FW_STATE_ACTIVE);
  ck_assert_uint_eq(h.control_mode, FW_MODE_ACCEL);
  ck_assert_uint_eq(h.watchdog_expired, 0);
  ck_assert_uint_eq(h.cmd_seq_echo, 9);
  ck_assert_uint_eq(h.limiter_bits, core.out.limiter_bits);
}
END_TEST

/* docs/protocol.md: HbSeq, TlmSeq and FaultSeq wrap modulo 256 (each +1 per
 * frame of its kind), and TelemetryTorque.CmdSeqEcho is the last accepted
 * Seq like Heartbeat's. */
START_TEST(own_counters_wrap) {
  tick();
  param_set(FW_PARAM_HEARTBEAT_HZ, 1000.0f, 1);
  param_set(FW_PARAM_TELEMETRY_HZ, 1000.0f, 2);
  send_cmd(FW_MODE_IDLE, 0, 0, 0, 0, 0, 77);
  tick();
  fake_clear_tx(&hw);
  ticks(270); /* 14 frames a tick: within the fake's FAKE_TX_CAP */
  unsigned nh = 0, nt = 0;
  uint8_t want_hb = 0, want_tlm = 0;
  for (unsigned i = 0; i < hw.tx_count; ++i) {
    if (hw.tx[i].id == id_of(SPARKY_CAN_HEARTBEAT_FRAME_ID)) {
      struct sparky_can_heartbeat_t h;
      ck_assert_int_eq(sparky_can_heartbeat_unpack(&h, hw.tx[i].data, 8), 0);
      if (nh == 0u) {
        want_hb = h.hb_seq;
      }
      ck_assert_uint_eq(h.hb_seq, want_hb);
      want_hb = (uint8_t)(want_hb + 1u);
      ++nh;
    } else if (hw.tx[i].id == id_of(SPARKY_CAN_TELEMETRY_TORQUE_FRAME_ID)) {
      struct sparky_can_telemetry_torque_t t;
      ck_assert_int_eq(sparky_can_telemetry_torque_unpack(&t, hw.tx[i].data, 8), 0);
      if (nt == 0u) {
        want_tlm = t.tlm_seq;
      }
      ck_assert_uint_eq(t.tlm_seq, want_tlm);
      ck_assert_uint_eq(t.cmd_seq_echo, 77);
      want_tlm = (uint8_t)(want_tlm + 1u);
      ++nt;
    }
  }
  ck_assert_uint_eq(nh, 270);
  ck_assert_uint_eq(nt, 270);
  /* 130 bus-off events, each raised and cleared: 260 Fault frames. */
  fake_clear_tx(&hw);
  for (unsigned i = 0; i < 130; ++i) {
    hw.bus.bus_off = 1;
    tick();
    hw.bus.bus_off = 0;
    clear_faults(0);
    tick();
    ck_assert_int_eq(core.state, FW_STATE_IDLE);
  }
  unsigned nf = 0;
  for (unsigned i = 0; i < hw.tx_count; ++i) {
    if (hw.tx[i].id == id_of(SPARKY_CAN_FAULT_FRAME_ID)) {
      struct sparky_can_fault_t f;
      ck_assert_int_eq(sparky_can_fault_unpack(&f, hw.tx[i].data, 8), 0);
      ck_assert_uint_eq(f.fault_seq, nf & 0xFFu);
      ck_assert_uint_eq(f.active, (nf + 1u) % 2u);
      ++nf;
    }
  }
  ck_assert_uint_eq(nf, 260);
}
END_TEST

/* docs/protocol.md, BusHealth: the controller's TxErrors and RxErrors as the
 * port reports them, BusOffCount saturating at 65535, RxOverrun =
 * RejOverrun + the port's losses, TxFailures. */
START_TEST(bus_health_contents) {
  tick();
  hw.bus.tx_errors = 130;
  hw.bus.rx_errors = 7;
  hw.bus.bus_off_count = 70000u;
  hw.bus.rx_lost = 3;
  ticks(100);
  struct sparky_can_bus_health_t b = last_bus_health();
  ck_assert_uint_eq(b.tx_errors, 130);
  ck_assert_uint_eq(b.rx_errors, 7);
  ck_assert_uint_eq(b.bus_off_count, 65535);
  ck_assert_uint_eq(b.rx_overrun, 3);
  ck_assert_uint_eq(b.tx_failures, 0);
  ck_assert_int_eq(core.state, FW_STATE_IDLE); /* a count alone is no bus-off */
}
END_TEST

/* The DBC's GenMsgCycleTime of each periodic message (generated into
 * sparky_can.h) is what the node does at its default rates: over 2 s of
 * 1 ms ticks, 2000 / period frames of each, in idle and in torque mode
 * (a Command every 50 ms, inside the watchdog; reply_on_command is off by
 * default, so no TelemetryTorque answers them). */
START_TEST(dbc_cycle_times_are_the_default_rates) {
  static const struct {
    uint32_t id;
    unsigned period_ms;
  } periodic[] = {
      {SPARKY_CAN_HEARTBEAT_FRAME_ID, SPARKY_CAN_HEARTBEAT_CYCLE_TIME_MS},
      {SPARKY_CAN_TELEMETRY_TORQUE_FRAME_ID, SPARKY_CAN_TELEMETRY_TORQUE_CYCLE_TIME_MS},
      {SPARKY_CAN_TELEMETRY_FORCES_FRAME_ID, SPARKY_CAN_TELEMETRY_FORCES_CYCLE_TIME_MS},
      {SPARKY_CAN_TELEMETRY_MARGINS_A_FRAME_ID, SPARKY_CAN_TELEMETRY_MARGINS_A_CYCLE_TIME_MS},
      {SPARKY_CAN_TELEMETRY_MARGINS_B_FRAME_ID, SPARKY_CAN_TELEMETRY_MARGINS_B_CYCLE_TIME_MS},
      {SPARKY_CAN_TELEMETRY_RANGE_FRAME_ID, SPARKY_CAN_TELEMETRY_RANGE_CYCLE_TIME_MS},
      {SPARKY_CAN_BUS_HEALTH_FRAME_ID, SPARKY_CAN_BUS_HEALTH_CYCLE_TIME_MS},
      {SPARKY_CAN_REJECTS_FRAME_ID, SPARKY_CAN_REJECTS_CYCLE_TIME_MS},
      {SPARKY_CAN_TIMING_FRAME_ID, SPARKY_CAN_TIMING_CYCLE_TIME_MS},
      {SPARKY_CAN_TICK_STATS_FRAME_ID, SPARKY_CAN_TICK_STATS_CYCLE_TIME_MS},
      {SPARKY_CAN_COUNTERS_FRAME_ID, SPARKY_CAN_COUNTERS_CYCLE_TIME_MS},
      {SPARKY_CAN_TELEMETRY_STATUS_FRAME_ID, SPARKY_CAN_TELEMETRY_STATUS_CYCLE_TIME_MS},
      {SPARKY_CAN_REJECT_TOTALS_A_FRAME_ID, SPARKY_CAN_REJECT_TOTALS_A_CYCLE_TIME_MS},
      {SPARKY_CAN_REJECT_TOTALS_B_FRAME_ID, SPARKY_CAN_REJECT_TOTALS_B_CYCLE_TIME_MS},
  };
  tick();
  fake_clear_tx(&hw);
  for (int active = 0; active < 2; ++active) {
    for (unsigned ms = 0; ms < 2000; ++ms) {
      if (active && ms % 50u == 25u) {
        torque_cmd(2.0, (uint8_t)(ms / 50u + 1u));
      }
      tick();
    }
    if (active) {
      ck_assert_int_eq(core.state, FW_STATE_ACTIVE);
    }
    for (size_t k = 0; k < sizeof periodic / sizeof periodic[0]; ++k) {
      unsigned n = fake_count(&hw, id_of(periodic[k].id));
      unsigned want = 2000u / periodic[k].period_ms;
      ck_assert_msg(n + 1u >= want && n <= want + 1u,
                    "%s: id 0x%03x: %u frames in 2 s, the DBC's %u ms says %u",
                    active ? "torque mode" : "idle", (unsigned)periodic[k].id, n,
                    periodic[k].period_ms, want);
    }
    fake_clear_tx(&hw);
  }
}
END_TEST

/* RxOverrun is the core's overrun rejections plus the port's drops, each
 * possibly near 2^32 (both saturate there): their sum must not wrap. */
START_TEST(rx_overrun_sum_saturates) {
  tick();
  hw.bus.rx_lost = 7u;
  ticks(100);
  ck_assert_uint_eq(last_bus_health().rx_overrun, 7u + core.rejects[FW_REJ_OVERRUN]);
  core.rejects[FW_REJ_OVERRUN] = 0xFFFFFFFFu; /* white-box: saturated; + 7 wraps to 6 */
  ticks(100);
  ck_assert_uint_eq(last_bus_health().rx_overrun, 65535);
}
END_TEST

START_TEST(node_id_in_frame_ids) {
  fw_config cfg = fw_config_default(37, TICK_HZ);
  sparky_params p = SPARKY_PARAMS_DEFAULT_INIT;
  setup_with(&cfg, &p);
  tick();
  ck_assert_uint_eq(fake_count(&hw, (37u << 5) | 0x02u), 1); /* heartbeat */
  ck_assert_uint_eq(fake_count(&hw, (37u << 5) | 0x09u), 1); /* version */
  uint8_t d[8] = {0};
  fake_push(&hw, (37u << 5) | 0x00u, d, 8, 0);
  tick();
  ck_assert_int_eq(core.state, FW_STATE_ESTOP);
}
END_TEST

START_TEST(init_rejects_null) {
  fw_hw t = fake_table(&hw);
  fw_config cfg = fw_config_default(NODE, TICK_HZ);
  sparky_params p = SPARKY_PARAMS_DEFAULT_INIT;
  ck_assert_int_eq(fw_core_init(NULL, &t, &cfg, &p, NULL), -1);
  t.send = NULL;
  ck_assert_int_eq(fw_core_init(&core, &t, &cfg, &p, NULL), -1);
}
END_TEST

/* Every tick calls set_torque exactly once, with a finite torque within T_max. */
/* Deterministic pseudo-random bytes (xorshift32): reproducible runs. */
static uint32_t rng_state = 7u;
static uint32_t rnd(void) {
  rng_state ^= rng_state << 13;
  rng_state ^= rng_state >> 17;
  rng_state ^= rng_state << 5;
  return rng_state;
}

START_TEST(torque_always_finite_and_bounded) {
  rng_state = 7u;
  tick();
  for (unsigned i = 0; i < 3000; ++i) {
    if (rnd() % 3u == 0u) {
      uint8_t d[8];
      for (int k = 0; k < 8; ++k) {
        d[k] = (uint8_t)rnd();
      }
      uint32_t cmds[] = {SPARKY_CAN_COMMAND_FRAME_ID, SPARKY_CAN_PARAM_SET_FRAME_ID, 0x3F};
      fake_push(&hw, id_of(cmds[rnd() % 3u]), d, (uint8_t)(rnd() % 9u), 0);
    }
    unsigned before = hw.torque_calls;
    tick();
    ck_assert_uint_eq(hw.torque_calls, before + 1);
    ck_assert(isfinite((double)hw.torque_Nm));
    ck_assert((double)fabs((double)hw.torque_Nm) <= (double)core.params.T_max_Nm + 1e-6);
    if (core.state == FW_STATE_ESTOP || core.state == FW_STATE_FAULT) {
      clear_faults(1);
    }
  }
}
END_TEST

/* ------------------------------------------------------------------------ */
/* Review findings (each test names the defect it guards against)           */
/* ------------------------------------------------------------------------ */

/* A Command the library rejects (theta 0.002 rad, phi -pi/2: model invalid
 * for it, as in reject_range_by_library). */
static void invalid_model_cmd(uint8_t seq) {
  raw_cmd(1 | (0 << 2) | (2 << 4), seq, 100, 20, -15708);
}

static struct sparky_can_counters_t last_counters(void) {
  struct sparky_can_counters_t m;
  ck_assert_int_eq(sparky_can_counters_unpack(&m, last_of(SPARKY_CAN_COUNTERS_FRAME_ID)->data, 8),
                   0);
  return m;
}

/* Finding 1 (the reviewer's scenario): every 1 ms tick brings a valid
 * Command and then one the library rejects.  For 1 s the valid one takes
 * effect in its own tick (torque follows it, the watchdog stays fed), only
 * the invalid ones are rejected, and their Seq never becomes the reference
 * (no sequence rejects after 64 ticks, nor ever). */
START_TEST(valid_then_invalid_every_tick) {
  setup_wide_range();
  boot_active(5.0);
  uint32_t range0 = core.rejects[FW_REJ_RANGE];
  uint8_t seq = 1;
  for (unsigned i = 0; i < 1000; ++i) {
    double T = 2.0 + (double)(i % 7);
    uint8_t good = ++seq;
    torque_cmd(T, good);
    invalid_model_cmd(++seq);
    tick();
    ck_assert_msg(core.state == FW_STATE_ACTIVE, "tick %u: state %d (faults 0x%x)", i,
                  (int)core.state, (unsigned)core.fault_bits);
    FEQ(hw.torque_Nm, T, 1e-4);
    ck_assert_uint_eq(core.cmd.seq, good);
  }
  ck_assert_uint_eq(core.fault_bits, 0);
  ck_assert_uint_eq(core.wd_expired, 0);
  ck_assert_uint_eq(core.rejects[FW_REJ_RANGE], range0 + 1000);
  ck_assert_uint_eq(core.rejects[FW_REJ_SEQ], 0);
  ck_assert_uint_eq(core.commands_superseded, 0);     /* the valid one was not superseded */
  ck_assert_uint_eq(last_hb().cmd_seq_echo % 2u, 0u); /* a valid one's Seq (even) */
}
END_TEST

/* Finding 1: the newest valid one of three wins; one pushed out of the two
 * candidate slots and one left unevaluated are superseded, and the count
 * reaches the bus (Counters.CommandsSuperseded). */
START_TEST(superseded_counted_and_reported) {
  setup_wide_range();
  boot_active(5.0);
  torque_cmd(6.0, 2);   /* pushed out by the third: superseded */
  torque_cmd(7.0, 3);   /* the newest valid one: wins */
  invalid_model_cmd(4); /* newest: evaluated first, rejected */
  tick();
  FEQ(hw.torque_Nm, 7.0, 1e-4);
  ck_assert_uint_eq(core.cmd.seq, 3);
  ck_assert_uint_eq(core.commands_superseded, 1);
  torque_cmd(8.0, 4); /* superseded: the next one is valid */
  torque_cmd(9.0, 5);
  tick();
  FEQ(hw.torque_Nm, 9.0, 1e-4);
  ck_assert_uint_eq(core.commands_superseded, 2);
  /* Both invalid: neither acts, both counted, the torque stays. */
  uint32_t r0 = core.rejects[FW_REJ_RANGE];
  invalid_model_cmd(6);
  invalid_model_cmd(7);
  tick();
  FEQ(hw.torque_Nm, 9.0, 1e-4);
  ck_assert_uint_eq(core.rejects[FW_REJ_RANGE], r0 + 2);
  ck_assert_uint_eq(core.cmd.seq, 5);
  /* Reported with the next heartbeat group. */
  for (unsigned i = 0; i < 100; ++i) {
    torque_cmd(9.0, (uint8_t)(8 + i));
    tick();
  }
  ck_assert_uint_eq(last_counters().commands_superseded, 2);
  ck_assert_uint_eq(last_counters().internal_errors, 0);
}
END_TEST

/* Finding 2: the forward solution's flags reach TelemetryStatus, and
 * numbers it flags invalid are sent as the raw minimum, not as values
 * (forced white-box as in active_invalid_evaluation_faults). */
START_TEST(invalid_telemetry_not_sent_as_values) {
  boot_active(5.0);
  ticks(10);
  struct sparky_can_telemetry_status_t st;
  ck_assert_int_eq(sparky_can_telemetry_status_unpack(
                       &st, last_of(SPARKY_CAN_TELEMETRY_STATUS_FRAME_ID)->data, 8),
                   0);
  ck_assert_uint_eq(st.forward_flags & SPARKY_FLAGS_INVALID, 0);
  ck_assert_uint_eq(st.eval_flags, 0);
  struct sparky_can_telemetry_forces_t fo;
  ck_assert_int_eq(sparky_can_telemetry_forces_unpack(
                       &fo, last_of(SPARKY_CAN_TELEMETRY_FORCES_FRAME_ID)->data, 8),
                   0);
  ck_assert_int_ne(fo.f_oy, -32768);
  core.cmd.theta_rad = (sparky_real)0.0; /* sin(theta) = 0: GEOMETRY */
  ticks(10);
  ck_assert_int_eq(sparky_can_telemetry_status_unpack(
                       &st, last_of(SPARKY_CAN_TELEMETRY_STATUS_FRAME_ID)->data, 8),
                   0);
  ck_assert_uint_ne(st.forward_flags & SPARKY_FLAG_GEOMETRY, 0);
  ck_assert_uint_ne(st.eval_flags & SPARKY_FLAG_GEOMETRY, 0);
  struct sparky_can_telemetry_torque_t tt;
  ck_assert_int_eq(sparky_can_telemetry_torque_unpack(
                       &tt, last_of(SPARKY_CAN_TELEMETRY_TORQUE_FRAME_ID)->data, 8),
                   0);
  ck_assert_uint_eq(st.tlm_seq, tt.tlm_seq);
  ck_assert_int_eq(tt.torque_applied, 0); /* what set_torque() got: always valid */
  ck_assert_int_eq(tt.accel_predicted, -32768);
  ck_assert_int_eq(tt.torque_requested, -32768);
  ck_assert_int_eq(sparky_can_telemetry_forces_unpack(
                       &fo, last_of(SPARKY_CAN_TELEMETRY_FORCES_FRAME_ID)->data, 8),
                   0);
  ck_assert_int_eq(fo.f_lx, -32768);
  ck_assert_int_eq(fo.f_ly, -32768);
  ck_assert_int_eq(fo.f_ox, -32768);
  ck_assert_int_eq(fo.f_oy, -32768);
  ck_assert(!sparky_can_telemetry_forces_f_oy_is_in_range(fo.f_oy)); /* outside the DBC range */
  struct sparky_can_telemetry_margins_a_t ma;
  ck_assert_int_eq(sparky_can_telemetry_margins_a_unpack(
                       &ma, last_of(SPARKY_CAN_TELEMETRY_MARGINS_A_FRAME_ID)->data, 8),
                   0);
  ck_assert_int_eq(ma.margin_floor, -32768);
  ck_assert_int_eq(ma.margin_slip, -32768);
  struct sparky_can_telemetry_margins_b_t mb;
  ck_assert_int_eq(sparky_can_telemetry_margins_b_unpack(
                       &mb, last_of(SPARKY_CAN_TELEMETRY_MARGINS_B_FRAME_ID)->data, 8),
                   0);
  ck_assert_int_eq(mb.margin_tip_front, -32768);
  ck_assert_int_eq(mb.margin_stick, -32768);
  struct sparky_can_telemetry_range_t rg;
  ck_assert_int_eq(
      sparky_can_telemetry_range_unpack(&rg, last_of(SPARKY_CAN_TELEMETRY_RANGE_FRAME_ID)->data, 8),
      0);
  ck_assert_int_eq(rg.torque_lo, -32768);
  ck_assert_int_eq(rg.torque_hi, -32768);
  ck_assert_uint_eq(core.internal_errors, 0);
}
END_TEST

/* The core's saturation rule as it was with the generated encoders: NaN ->
 * 0, beyond the DBC range -> its end. */
static float sat_ref(sparky_real x, float lim) {
  float f = (float)x;
  if (!(f == f)) {
    return 0.0f;
  }
  return f > lim ? lim : (f < -lim ? -lim : f);
}

/* The telemetry frames carry exactly what the generated *_encode() of the
 * saturated value gives (fw_encode.h replaced them): NaN, +-inf, huge, +-0,
 * exact .5 ties of the raw value and the range ends, through the whole tick
 * (forced white-box into the forward solution, which control() reuses while
 * the torque does not change). */
START_TEST(telemetry_encoding_matches_generated) {
  static const float probe[] = {NAN,     INFINITY, -INFINITY, 1e30f,  -1e30f,  -0.0f, 0.0f,
                                3000.0f, -3000.0f, 3000.05f,  300.0f, -300.0f, 0.05f, -0.05f,
                                0.005f,  -0.0005f, 2.5f,      -2.5f,  12.345f, 1e-40f};
  const unsigned n = sizeof probe / sizeof probe[0];
  boot_active(5.0);
  ticks(10);
  for (unsigned i = 0; i < n; ++i) {
    sparky_real v = (sparky_real)probe[i];
    sparky_real w = (sparky_real)probe[(i + 7u) % n];
    sparky_margins *mg = &core.st.margins;
    core.st.a_mps2 = (sparky_real)probe[(i + 3u) % n] * (sparky_real)0.01;
    core.st.F_Lx_N = v;
    core.st.F_Ly_N = w;
    core.st.F_Ox_N = -v;
    core.st.F_Oy_N = -w;
    mg->floor_N = v, mg->contact_N = w, mg->contact_dir_N = -v, mg->slip_N = -w;
    mg->tip_front_Nm = v * (sparky_real)0.1, mg->tip_back_Nm = w, mg->torque_Nm = -v,
    mg->stick_N = v;
    core.out.range.lo_Nm = w * (sparky_real)0.1;
    core.out.range.hi_Nm = v;
    core.out.torque_req_Nm = -w;
    core.last_cmd_us = hw.now_us; /* the watchdog fed: ACTIVE at 5 N*m throughout */
    ticks(10);
    ck_assert_int_eq(core.state, FW_STATE_ACTIVE);
    struct sparky_can_telemetry_torque_t tt;
    struct sparky_can_telemetry_forces_t fo;
    struct sparky_can_telemetry_margins_a_t ma;
    struct sparky_can_telemetry_margins_b_t mb;
    struct sparky_can_telemetry_range_t rg;
    ck_assert_int_eq(sparky_can_telemetry_torque_unpack(
                         &tt, last_of(SPARKY_CAN_TELEMETRY_TORQUE_FRAME_ID)->data, 8),
                     0);
    ck_assert_int_eq(sparky_can_telemetry_forces_unpack(
                         &fo, last_of(SPARKY_CAN_TELEMETRY_FORCES_FRAME_ID)->data, 8),
                     0);
    ck_assert_int_eq(sparky_can_telemetry_margins_a_unpack(
                         &ma, last_of(SPARKY_CAN_TELEMETRY_MARGINS_A_FRAME_ID)->data, 8),
                     0);
    ck_assert_int_eq(sparky_can_telemetry_margins_b_unpack(
                         &mb, last_of(SPARKY_CAN_TELEMETRY_MARGINS_B_FRAME_ID)->data, 8),
                     0);
    ck_assert_int_eq(sparky_can_telemetry_range_unpack(
                         &rg, last_of(SPARKY_CAN_TELEMETRY_RANGE_FRAME_ID)->data, 8),
                     0);
    ck_assert_uint_eq(core.st.flags & SPARKY_FLAGS_INVALID, 0); /* sent as values, not -32768 */
    ck_assert_uint_eq(core.out.flags, 0);
    ck_assert_int_eq(tt.torque_applied, sparky_can_telemetry_torque_torque_applied_encode(
                                            sat_ref(core.torque_Nm, 300.0f)));
    ck_assert_int_eq(tt.torque_requested,
                     sparky_can_telemetry_torque_torque_requested_encode(sat_ref(-w, 300.0f)));
    ck_assert_int_eq(tt.accel_predicted, sparky_can_telemetry_torque_accel_predicted_encode(
                                             sat_ref(core.st.a_mps2, 30.0f)));
    ck_assert_int_eq(fo.f_lx, sparky_can_telemetry_forces_f_lx_encode(sat_ref(v, 3000.0f)));
    ck_assert_int_eq(fo.f_ly, sparky_can_telemetry_forces_f_ly_encode(sat_ref(w, 3000.0f)));
    ck_assert_int_eq(fo.f_ox, sparky_can_telemetry_forces_f_ox_encode(sat_ref(-v, 3000.0f)));
    ck_assert_int_eq(fo.f_oy, sparky_can_telemetry_forces_f_oy_encode(sat_ref(-w, 3000.0f)));
    ck_assert_int_eq(ma.margin_floor,
                     sparky_can_telemetry_margins_a_margin_floor_encode(sat_ref(v, 3000.0f)));
    ck_assert_int_eq(ma.margin_contact,
                     sparky_can_telemetry_margins_a_margin_contact_encode(sat_ref(w, 3000.0f)));
    ck_assert_int_eq(
        ma.margin_contact_dir,
        sparky_can_telemetry_margins_a_margin_contact_dir_encode(sat_ref(-v, 3000.0f)));
    ck_assert_int_eq(ma.margin_slip,
                     sparky_can_telemetry_margins_a_margin_slip_encode(sat_ref(-w, 3000.0f)));
    ck_assert_int_eq(mb.margin_tip_front, sparky_can_telemetry_margins_b_margin_tip_front_encode(
                                              sat_ref(mg->tip_front_Nm, 300.0f)));
    ck_assert_int_eq(mb.margin_tip_back,
                     sparky_can_telemetry_margins_b_margin_tip_back_encode(sat_ref(w, 300.0f)));
    ck_assert_int_eq(mb.margin_torque,
                     sparky_can_telemetry_margins_b_margin_torque_encode(sat_ref(-v, 300.0f)));
    ck_assert_int_eq(mb.margin_stick,
                     sparky_can_telemetry_margins_b_margin_stick_encode(sat_ref(v, 3000.0f)));
    ck_assert_int_eq(rg.torque_lo, sparky_can_telemetry_range_torque_lo_encode(
                                       sat_ref(core.out.range.lo_Nm, 300.0f)));
    ck_assert_int_eq(rg.torque_hi, sparky_can_telemetry_range_torque_hi_encode(sat_ref(v, 300.0f)));
    if (!(probe[i] == probe[i])) {
      ck_assert_int_eq(fo.f_lx, 0); /* NaN is sent as 0, never as a value */
    }
  }
  ck_assert_uint_eq(core.internal_errors, 0);
}
END_TEST

/* Finding 3: tick durations beyond 16 bits are reported whole, and the
 * port's statistics (fw_core_port_report) reach TickStats / Counters. */
START_TEST(tick_cycles_wide_and_port_stats) {
  hw.cycles_step = 200000u; /* 1.19 ms at 168 MHz: more than 65535 */
  tick();
  struct sparky_can_timing_t tm;
  ck_assert_int_eq(sparky_can_timing_unpack(&tm, last_of(SPARKY_CAN_TIMING_FRAME_ID)->data, 8), 0);
  ck_assert_uint_eq(tm.tick_cycles, 0); /* the first group goes out before the first measurement */
  hw.cycles_step = 150000u;
  ticks(99);
  fw_tick_report rep = {7u, 333333u};
  fw_core_port_report(&core, &rep);
  fw_core_port_report(&core, NULL); /* ignored */
  tick();
  ck_assert_int_eq(sparky_can_timing_unpack(&tm, last_of(SPARKY_CAN_TIMING_FRAME_ID)->data, 8), 0);
  ck_assert_uint_eq(tm.tick_cycles, 150000u);
  struct sparky_can_tick_stats_t ts;
  ck_assert_int_eq(
      sparky_can_tick_stats_unpack(&ts, last_of(SPARKY_CAN_TICK_STATS_FRAME_ID)->data, 8), 0);
  ck_assert_uint_eq(ts.tick_cycles_max, 200000u);
  ck_assert_uint_eq(ts.port_tick_cycles_max, 333333u);
  ck_assert_uint_eq(last_counters().missed_ticks, 7u);
}
END_TEST

/* Finding 3: a port that never reports (the STM32 port today) sends 0s. */
START_TEST(port_stats_default_zero) {
  ticks(101);
  struct sparky_can_tick_stats_t ts;
  ck_assert_int_eq(
      sparky_can_tick_stats_unpack(&ts, last_of(SPARKY_CAN_TICK_STATS_FRAME_ID)->data, 8), 0);
  ck_assert_uint_eq(ts.port_tick_cycles_max, 0u);
  ck_assert_uint_eq(ts.tick_cycles_max, 1000u);
  ck_assert_uint_eq(last_counters().missed_ticks, 0u);
  ck_assert_uint_eq(fake_count(&hw, id_of(SPARKY_CAN_COUNTERS_FRAME_ID)), 2);
  ck_assert_uint_eq(fake_count(&hw, id_of(SPARKY_CAN_TICK_STATS_FRAME_ID)), 2);
}
END_TEST

/* Finding 4: past 255 rejections the whole count is still on the bus
 * (RejectTotalsA/B, 16 bits); Rejects keeps the low 8 bits (modulo 256, as
 * documented, for deltas); 16-bit totals saturate instead of wrapping. */
START_TEST(reject_totals_wide_and_saturating) {
  boot_active(5.0);
  uint8_t d[8] = {0};
  for (unsigned t = 0; t < 30; ++t) {
    for (unsigned i = 0; i < 10; ++i) {
      fake_push(&hw, FW_FRAME_ID(NODE, 0x1F), d, 8, 0);
    }
    torque_cmd(5.0, (uint8_t)(2 + t));
    tick();
  }
  ck_assert_uint_eq(core.rejects[FW_REJ_UNKNOWN_ID], 300);
  for (unsigned i = 0; i < 100; ++i) {
    torque_cmd(5.0, (uint8_t)(32 + i));
    tick();
  }
  struct sparky_can_reject_totals_a_t ra;
  ck_assert_int_eq(
      sparky_can_reject_totals_a_unpack(&ra, last_of(SPARKY_CAN_REJECT_TOTALS_A_FRAME_ID)->data, 8),
      0);
  ck_assert_uint_eq(ra.rej_unknown_id, 300);
  ck_assert_uint_eq(ra.rej_dlc, 0);
  struct sparky_can_rejects_t rj;
  ck_assert_int_eq(sparky_can_rejects_unpack(&rj, last_of(SPARKY_CAN_REJECTS_FRAME_ID)->data, 8),
                   0);
  ck_assert_uint_eq(rj.rej_unknown_id, 300 % 256);
  /* Every class reaches its total (B: range, state, seq, overrun). */
  invalid_model_cmd(200);
  torque_cmd(5.0, 131); /* repeats the accepted Seq: seq */
  for (unsigned i = 0; i < 100; ++i) {
    tick();
  }
  struct sparky_can_reject_totals_b_t rb;
  ck_assert_int_eq(
      sparky_can_reject_totals_b_unpack(&rb, last_of(SPARKY_CAN_REJECT_TOTALS_B_FRAME_ID)->data, 8),
      0);
  ck_assert_uint_eq(rb.rej_range, core.rejects[FW_REJ_RANGE]);
  ck_assert_uint_eq(rb.rej_seq, core.rejects[FW_REJ_SEQ]);
  ck_assert_uint_ge(rb.rej_seq, 1);
  /* Beyond 16 bits: 65535, never a small number (white-box: 2^16 + 5). */
  core.rejects[FW_REJ_STATE] = 65541u;
  core.rejects[FW_REJ_OVERRUN] = 0xFFFFFFFFu;
  ticks(100);
  ck_assert_int_eq(
      sparky_can_reject_totals_b_unpack(&rb, last_of(SPARKY_CAN_REJECT_TOTALS_B_FRAME_ID)->data, 8),
      0);
  ck_assert_uint_eq(rb.rej_state, 65535);
  ck_assert_uint_eq(rb.rej_overrun, 65535);
  /* The 32-bit count itself saturates too. */
  uint8_t bad[8] = {0};
  for (unsigned i = 0; i < 20; ++i) {
    fake_push(&hw, FW_FRAME_ID(NODE, 0x1F), bad, 8, 0);
  }
  for (unsigned i = 0; i < FW_RX_DRAIN_MAX + 10; ++i) {
    param_get(FW_PARAM_T_MAX, 1);
  }
  tick();
  ck_assert_uint_eq(core.rejects[FW_REJ_OVERRUN], 0xFFFFFFFFu);
}
END_TEST

/* Finding 5: reserved bits 6-7 of Command byte 0 make it malformed. */
START_TEST(reject_command_reserved_bits) {
  setup_wide_range();
  boot_active(5.0);
  uint32_t n = core.rejects[FW_REJ_FORMAT];
  raw_cmd(0x40 | 0x11, 2, 700, 12000, 1000); /* torque 7 N*m, push, forward */
  tick();
  expect_rejected(FW_REJ_FORMAT, n++);
  raw_cmd(0x80 | 0x11, 2, 700, 12000, 1000);
  tick();
  expect_rejected(FW_REJ_FORMAT, n++);
  raw_cmd(0x11, 2, 700, 12000, 1000); /* the same without them: accepted */
  tick();
  FEQ(hw.torque_Nm, 7.0, 1e-4);
}
END_TEST

/* Finding 5: a standard frame with an id beyond 11 bits is counted. */
START_TEST(reject_standard_id_beyond_11_bits) {
  boot_active(5.0);
  uint8_t d[8] = {0};
  uint32_t n = core.rejects[FW_REJ_FORMAT];
  fake_push(&hw, 0x800u | id_of(SPARKY_CAN_ESTOP_FRAME_ID), d, 8, 0);
  tick();
  expect_rejected(FW_REJ_FORMAT, n++);
  fake_push(&hw, 0xFFFFFFFFu, d, 8, 0);
  tick();
  expect_rejected(FW_REJ_FORMAT, n);
}
END_TEST

/* Finding 5: an Estop of any length stops the motor and is counted (dlc);
 * so does a short broadcast Estop, and one beyond the handled frames. */
START_TEST(estop_of_any_length_obeyed) {
  uint8_t d[8] = {0};
  uint8_t seq = 1;
  for (uint8_t dlc = 0; dlc <= 9; ++dlc) {
    if (dlc == 8) {
      continue;
    }
    tick();
    clear_faults(1);
    tick();
    torque_cmd(5.0, seq++);
    tick();
    ck_assert_int_eq(core.state, FW_STATE_ACTIVE);
    uint32_t n = core.rejects[FW_REJ_DLC];
    fake_push(&hw, dlc % 2 ? id_of(SPARKY_CAN_ESTOP_FRAME_ID) : SPARKY_CAN_ESTOP_BROADCAST_FRAME_ID,
              d, dlc, 0);
    tick();
    ck_assert_msg(core.state == FW_STATE_ESTOP, "Estop of %u bytes not obeyed", (unsigned)dlc);
    ck_assert(hw.torque_Nm == 0);
    ck_assert_uint_eq(core.rejects[FW_REJ_DLC], n + 1);
  }
  /* In the drain phase (after FW_RX_HANDLE_MAX frames). */
  clear_faults(1);
  tick();
  torque_cmd(5.0, seq++);
  tick();
  ck_assert_int_eq(core.state, FW_STATE_ACTIVE);
  for (unsigned i = 0; i < FW_RX_HANDLE_MAX; ++i) {
    param_get(FW_PARAM_T_MAX, 1);
  }
  uint32_t n = core.rejects[FW_REJ_DLC], h = core.frames_handled, o = core.rejects[FW_REJ_OVERRUN];
  fake_push(&hw, id_of(SPARKY_CAN_ESTOP_FRAME_ID), d, 7, 0);
  tick();
  ck_assert_int_eq(core.state, FW_STATE_ESTOP);
  ck_assert(hw.torque_Nm == 0);
  ck_assert_uint_eq(core.rejects[FW_REJ_DLC], n + 1);
  /* Each frame counted once: 16 handled, the Estop obeyed beyond them (not
   * an overrun: it was acted on). */
  ck_assert_uint_eq(core.frames_handled, h + FW_RX_HANDLE_MAX);
  ck_assert_uint_eq(core.rejects[FW_REJ_OVERRUN], o);
}
END_TEST

/* Heartbeat.Uptime (0.1 s in 16 bits) wraps modulo 6553.6 s like the other
 * counters, where the node saturates the physical values it sends; the whole
 * uptime is in Timing.UptimeMs. */
/* Timing.UptimeMs of the last heartbeat group sent. */
static uint32_t last_timing_uptime_ms(void) {
  const fw_frame *f = fake_last(&hw, id_of(SPARKY_CAN_TIMING_FRAME_ID));
  ck_assert_ptr_nonnull(f);
  struct sparky_can_timing_t tm;
  ck_assert_int_eq(sparky_can_timing_unpack(&tm, f->data, f->dlc), 0);
  return tm.uptime_ms;
}

START_TEST(heartbeat_uptime_wraps) {
  tick();
  for (uint64_t k = 1; k <= 4; ++k) {
    hw.now_us = k * 2000000000u; /* 2000 s per tick: below the 2147 s a tick counts */
    fw_core_tick(&core);
  }
  ck_assert_uint_eq(core.uptime_ms, 8000000u);
  struct sparky_can_heartbeat_t h = last_hb();
  ck_assert_uint_eq(h.uptime, 80000u % 65536u);
  ck_assert_uint_eq(last_timing_uptime_ms(), 8000000u);
  ck_assert_int_eq(core.state, FW_STATE_IDLE);
}
END_TEST

/* A node that stood still for hours (a stopped sparky-fw, a halted core)
 * counts the whole gap, not the 2147 s a 32-bit count of microseconds
 * holds, and the count wraps modulo 2^32 ms past 49.7 days. */
START_TEST(uptime_exact_after_long_stall) {
  tick();                    /* uptime 0; the clock is 1 ms on */
  hw.now_us += 10800000500u; /* 3 h and 0.5 ms more */
  fw_core_tick(&core);
  ck_assert_uint_eq(core.uptime_ms, 10800001u);
  ck_assert_uint_eq(core.uptime_rem_us, 500u);
  ck_assert_uint_eq(core.dt_us, 0x7FFFFFFFu); /* the ramp's step saturates */
  hw.now_us += 500u;
  fw_core_tick(&core);
  ck_assert_uint_eq(core.uptime_ms, 10800002u);
  ck_assert_uint_eq(core.uptime_rem_us, 0u);
  ck_assert_uint_eq(core.dt_us, 500u);
  hw.now_us += 5000000000000u; /* 5e9 ms */
  fw_core_tick(&core);
  ck_assert_uint_eq(core.uptime_ms, (uint32_t)((10800002u + 5000000000u) % 4294967296u));
  ck_assert_uint_eq(last_timing_uptime_ms(), core.uptime_ms);
}
END_TEST

/* Each telemetry group carries the node's clock of the tick that sent it
 * (TelemetryStatus.UptimeMs), modulo 2^24 ms. */
static uint32_t last_status_uptime_ms(void) {
  struct sparky_can_telemetry_status_t m;
  ck_assert_int_eq(sparky_can_telemetry_status_unpack(
                       &m, last_of(SPARKY_CAN_TELEMETRY_STATUS_FRAME_ID)->data, 8),
                   0);
  return m.uptime_ms;
}

START_TEST(telemetry_status_uptime) {
  tick(); /* the first tick sends the heartbeat group; telemetry starts 5 ms later */
  ck_assert_ptr_null(fake_last(&hw, id_of(SPARKY_CAN_TELEMETRY_STATUS_FRAME_ID)));
  ticks(20); /* groups at 5 and 15 ms */
  ck_assert_uint_eq(core.uptime_ms, 20u);
  ck_assert_uint_eq(last_status_uptime_ms(), 15u);
  for (uint64_t k = 1; k <= 9; ++k) {
    hw.now_us = k * 2000000000u; /* 2000 s per tick: both groups due in each */
    fw_core_tick(&core);
  }
  ck_assert_uint_eq(core.uptime_ms, 18000000u);
  /* The telemetry group waited for the heartbeat's (every other tick): it
   * goes out in the next tick, with that tick's clock. */
  ck_assert_uint_eq(last_status_uptime_ms(), 16000000u);
  hw.now_us += 1000u;
  fw_core_tick(&core);
  ck_assert_uint_eq(last_status_uptime_ms(), 18000001u - 16777216u);
}
END_TEST

/* The per-tick receive bound of docs/safety.md: at most FW_RX_HANDLE_MAX +
 * FW_RX_DRAIN_MAX = 80 receive() calls, and one more only when the queue
 * runs dry before that.  200 queued frames: 80, 80 and 16 + 24 frames (152
 * overruns), as tests/vcan fw-bad-frames expects on a real bus. */
START_TEST(receive_calls_bounded_per_tick) {
  tick();
  for (unsigned i = 0; i < 200; ++i) {
    param_get(FW_PARAM_T_MAX, (uint8_t)i);
  }
  const unsigned want_calls[3] = {80, 80, 41};
  const unsigned want_left[3] = {120, 40, 0};
  for (unsigned t = 0; t < 3; ++t) {
    hw.rx_calls = 0;
    tick();
    ck_assert_uint_eq(hw.rx_calls, want_calls[t]);
    ck_assert_uint_eq(hw.rx_count, want_left[t]);
  }
  ck_assert_uint_eq(core.rejects[FW_REJ_OVERRUN], 152);
  hw.rx_calls = 0;
  tick();
  ck_assert_uint_eq(hw.rx_calls, 1);
}
END_TEST

Suite *core_suite(void);
Suite *core_suite(void) {
  Suite *s = suite_create(SPARKY_REAL_IS_FLOAT ? "firmware-core-f32" : "firmware-core");
  TCase *st = tcase_create("states");
  tcase_add_checked_fixture(st, setup, NULL);
  tcase_add_test(st, boot_to_idle);
  tcase_add_test(st, version_frame_contents);
  tcase_add_test(st, boot_invalid_params_faults);
  tcase_add_test(st, boot_invalid_config_faults);
  tcase_add_test(st, boot_tmax_beyond_protocol_faults);
  tcase_add_test(st, idle_active_idle);
  tcase_add_test(st, estop_from_active);
  tcase_add_test(st, estop_broadcast);
  tcase_add_test(st, estop_from_idle_and_fault);
  tcase_add_test(st, reject_class_order);
  tcase_add_test(st, bus_off_fault);
  tcase_add_test(st, torque_mode_in_fault_rejected);
  tcase_add_test(st, clear_faults_when_none);
  tcase_add_test(st, clear_faults_restarts_session_only_in_fault_or_estop);
  tcase_add_test(st, queries_answered_in_every_state);
  tcase_add_test(st, accel_command_refused_in_fault_and_estop);
  tcase_add_test(st, fault_frames_raised_and_cleared);
  tcase_add_test(st, estop_clear_also_clears_watchdog_fault);
  tcase_add_test(st, bus_off_while_receiving_refuses_command);
  tcase_add_test(st, active_invalid_evaluation_faults);
  tcase_add_test(st, node_id_in_frame_ids);
  tcase_add_test(st, init_rejects_null);
  suite_add_tcase(s, st);
  TCase *wd = tcase_create("watchdog");
  tcase_add_checked_fixture(wd, setup, NULL);
  tcase_add_test(wd, watchdog_to_the_tick);
  tcase_add_test(wd, watchdog_fed_by_commands_only);
  tcase_add_test(wd, watchdog_kept_alive);
  tcase_add_test(wd, watchdog_controlled_stop);
  tcase_add_test(wd, ramp_cut_by_estop);
  tcase_add_test(wd, ramp_capped_by_new_tmax);
  suite_add_tcase(s, wd);
  TCase *bad = tcase_create("bad-frames");
  tcase_add_checked_fixture(bad, setup, NULL);
  tcase_add_test(bad, reject_dlc);
  tcase_add_test(bad, reject_unknown_id);
  tcase_add_test(bad, reject_unknown_id_every_other_id);
  tcase_add_test(bad, other_nodes_ignored);
  tcase_add_test(bad, reject_format);
  tcase_add_test(bad, reject_not_finite);
  tcase_add_test(bad, reject_range);
  tcase_add_test(bad, reject_state_param_set_active);
  tcase_add_test(bad, reject_range_by_library);
  tcase_add_test(bad, last_command_of_tick_wins);
  tcase_add_test(bad, estop_after_command_same_tick);
  tcase_add_test(bad, estop_then_clear_same_tick_drops_earlier_command);
  tcase_add_test(bad, reject_seq);
  tcase_add_test(bad, seq_restarts_after_silence);
  tcase_add_test(bad, overrun_counted_estop_obeyed);
  tcase_add_test(bad, receive_calls_bounded_per_tick);
  tcase_add_test(bad, torque_always_finite_and_bounded);
  tcase_add_test(bad, valid_then_invalid_every_tick);
  tcase_add_test(bad, superseded_counted_and_reported);
  tcase_add_test(bad, invalid_telemetry_not_sent_as_values);
  tcase_add_test(bad, telemetry_encoding_matches_generated);
  tcase_add_test(bad, tick_cycles_wide_and_port_stats);
  tcase_add_test(bad, port_stats_default_zero);
  tcase_add_test(bad, reject_totals_wide_and_saturating);
  tcase_add_test(bad, reject_command_reserved_bits);
  tcase_add_test(bad, reject_standard_id_beyond_11_bits);
  tcase_add_test(bad, estop_of_any_length_obeyed);
  suite_add_tcase(s, bad);
  TCase *pa = tcase_create("params");
  tcase_add_checked_fixture(pa, setup, NULL);
  tcase_add_test(pa, param_get_every_id);
  tcase_add_test(pa, param_refusals_counted_by_class);
  tcase_add_test(pa, param_set_status_order);
  tcase_add_test(pa, param_defaults_as_documented);
  tcase_add_test(pa, param_set_valid_and_used);
  tcase_add_test(pa, param_set_validated_by_library);
  tcase_add_test(pa, param_controller_limits);
  tcase_add_test(pa, param_set_checked_matches_param_set);
  tcase_add_test(pa, model_follows_params);
  tcase_add_test(pa, evaluation_reused_until_a_change);
  tcase_add_test(pa, linearisation_kept_for_the_configuration);
  tcase_add_test(pa, forward_solution_when_needed);
  suite_add_tcase(s, pa);
  TCase *cl = tcase_create("clamp");
  tcase_add_checked_fixture(cl, setup, NULL);
  tcase_add_test(cl, torque_clamped_and_reported);
  tcase_add_test(cl, accel_mode_inverse_then_clamp);
  tcase_add_test(cl, infeasible_gives_zero_torque);
  tcase_add_test(cl, clamped_torque_exactly_feasible);
  suite_add_tcase(s, cl);
  TCase *pe = tcase_create("periodic");
  tcase_add_checked_fixture(pe, setup, NULL);
  tcase_add_test(pe, heartbeat_sequence_and_echo);
  tcase_add_test(pe, periodic_rates);
  tcase_add_test(pe, periodic_rates_with_late_ticks);
  tcase_add_test(pe, periodic_groups_apart);
  tcase_add_test(pe, periodic_groups_contents);
  tcase_add_test(pe, heartbeat_mode_and_watchdog_flag);
  tcase_add_test(pe, own_counters_wrap);
  tcase_add_test(pe, bus_health_contents);
  tcase_add_test(pe, reply_on_command);
  tcase_add_test(pe, reply_on_command_with_periodic_telemetry);
  tcase_add_test(pe, tx_failures_counted);
  tcase_add_test(pe, tx_failures_saturate);
  tcase_add_test(pe, rx_overrun_sum_saturates);
  tcase_add_test(pe, dbc_cycle_times_are_the_default_rates);
  tcase_add_test(pe, heartbeat_uptime_wraps);
  tcase_add_test(pe, periodic_message_dividers);
  tcase_add_test(pe, telemetry_status_uptime);
  tcase_add_test(pe, uptime_exact_after_long_stall);
  suite_add_tcase(s, pe);
  return s;
}
