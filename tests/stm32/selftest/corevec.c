/* corevec.c - see corevec.h.  The script covers every state (BOOT, IDLE,
 * ACTIVE, FAULT by watchdog, ESTOP), torque and acceleration commands with and
 * without clamping, every bad-frame class, parameter get/set, a burst
 * beyond FW_RX_HANDLE_MAX, and the sensor path: sensors_required = 1, the
 * sensor frames of a plant every tick (a burst among them), DriveTorque,
 * and the sensor fault when they stop; then the closed loop (velocity
 * mode: gains by ParamSet, the controller every tick, a burst among it);
 * then the push scenario (its plan by ParamSet, the supervisor every tick). */
#include "corevec.h"

#include <math.h>
#include <string.h>

#include "fw_core.h"
#include "sparky_can.h"
#include "sparky_params_default.h"

#define NODE 3u
#define TICK_HZ 1000u
#define QMAX 96u

typedef struct fake {
  fw_frame q[QMAX];
  unsigned head, tail;
  uint64_t now_us;
  refvec_emit_fn emit;
  void *ctx;
  unsigned tick;
  unsigned count;
  unsigned sent;
} fake;

static void put(fake *f, const char *field, uint32_t bits, int is_float) {
  f->emit(f->ctx, "core", f->tick, field, bits, is_float);
  f->count++;
}

static uint32_t word(const uint8_t *b) {
  return (uint32_t)b[0] | ((uint32_t)b[1] << 8) | ((uint32_t)b[2] << 16) | ((uint32_t)b[3] << 24);
}

static int fake_send(void *ctx, const fw_frame *fr) {
  fake *f = ctx;
  put(f, "tx.id", fr->id | ((uint32_t)fr->dlc << 16) | ((uint32_t)fr->flags << 24), 0);
  put(f, "tx.lo", word(&fr->data[0]), 0);
  put(f, "tx.hi", word(&fr->data[4]), 0);
  f->sent++;
  return 0;
}

static int fake_receive(void *ctx, fw_frame *fr) {
  fake *f = ctx;
  if (f->head == f->tail) {
    return 0;
  }
  *fr = f->q[f->head];
  f->head = (f->head + 1u) % QMAX;
  return 1;
}

static uint64_t fake_now(void *ctx) { return ((fake *)ctx)->now_us; }

static void fake_torque(void *ctx, sparky_real T) {
  fake *f = ctx;
  uint32_t u;
  float t = (float)T;
  memcpy(&u, &t, sizeof u);
  put(f, "torque", u, 1);
}

static uint32_t fake_cycles(void *ctx) {
  (void)ctx;
  return 0u; /* deterministic on both sides (qemu's DWT reads 0 anyway) */
}

static void fake_bus(void *ctx, fw_bus_status *st) {
  (void)ctx;
  memset(st, 0, sizeof *st);
}

static void push(fake *f, uint32_t id_node1, const uint8_t *data, uint8_t dlc, uint8_t flags) {
  unsigned next = (f->tail + 1u) % QMAX;
  if (next == f->head) {
    return; /* full: the script never gets here */
  }
  fw_frame *fr = &f->q[f->tail];
  memset(fr, 0, sizeof *fr);
  fr->id = FW_FRAME_ID(NODE, id_node1);
  fr->dlc = dlc;
  fr->flags = flags;
  memcpy(fr->data, data, dlc);
  f->tail = next;
}

static void command(fake *f, uint8_t mode, float setpoint, float theta, float phi, uint8_t dir,
                    uint8_t contact, uint8_t seq) {
  struct sparky_can_command_t m;
  memset(&m, 0, sizeof m);
  m.mode = mode;
  m.contact_mode = contact;
  m.direction = dir;
  m.seq = seq;
  if (mode == 1u) {
    m.torque_setpoint = sparky_can_command_torque_setpoint_encode(setpoint);
  } else if (mode == 2u) {
    m.accel_setpoint = sparky_can_command_accel_setpoint_encode(setpoint);
  } else if (mode == 3u) {
    m.velocity_setpoint = sparky_can_command_velocity_setpoint_encode(setpoint);
  }
  m.theta = sparky_can_command_theta_encode(theta);
  m.phi = sparky_can_command_phi_encode(phi);
  uint8_t b[8];
  if (sparky_can_command_pack(b, &m, sizeof b) == 8) {
    push(f, SPARKY_CAN_COMMAND_FRAME_ID, b, 8u, 0u);
  }
}

static void param_set(fake *f, uint8_t id, float value, uint8_t token) {
  struct sparky_can_param_set_t m;
  memset(&m, 0, sizeof m);
  m.param_id = id;
  m.token = token;
  m.value = value;
  uint8_t b[8];
  if (sparky_can_param_set_pack(b, &m, sizeof b) == 8) {
    push(f, SPARKY_CAN_PARAM_SET_FRAME_ID, b, 8u, 0u);
  }
}

static void param_get(fake *f, uint8_t id, uint8_t token) {
  struct sparky_can_param_get_t m;
  memset(&m, 0, sizeof m);
  m.param_id = id;
  m.token = token;
  uint8_t b[8];
  if (sparky_can_param_get_pack(b, &m, sizeof b) == 8) {
    push(f, SPARKY_CAN_PARAM_GET_FRAME_ID, b, 8u, 0u);
  }
}

static void clear_faults(fake *f, uint8_t estop) {
  struct sparky_can_clear_faults_t m;
  memset(&m, 0, sizeof m);
  m.clear_estop = estop;
  uint8_t b[8];
  if (sparky_can_clear_faults_pack(b, &m, sizeof b) == 8) {
    push(f, SPARKY_CAN_CLEAR_FAULTS_FRAME_ID, b, 8u, 0u);
  }
}

static void estop(fake *f) {
  struct sparky_can_estop_t m;
  memset(&m, 0, sizeof m);
  uint8_t b[8];
  if (sparky_can_estop_pack(b, &m, sizeof b) == 8) {
    push(f, SPARKY_CAN_ESTOP_FRAME_ID, b, 8u, 0u);
  }
}

/* The two sensor frames a plant sends before each tick (sample k). */
static void sensors(fake *f, uint8_t k) {
  struct sparky_can_sensor_imu_t a;
  struct sparky_can_sensor_wheel_t w;
  memset(&a, 0, sizeof a);
  memset(&w, 0, sizeof w);
  a.pitch = sparky_can_sensor_imu_pitch_encode(0.001f * (float)k);
  a.pitch_rate = sparky_can_sensor_imu_pitch_rate_encode(-0.02f);
  a.imu_seq = k;
  a.sample_time_us = 1000u * k;
  w.wheel_position = sparky_can_sensor_wheel_wheel_position_encode(0.0005f * (float)k);
  w.wheel_velocity = sparky_can_sensor_wheel_wheel_velocity_encode(0.5f);
  w.wheel_seq = k;
  uint8_t b[8];
  if (sparky_can_sensor_imu_pack(b, &a, sizeof b) == 8) {
    push(f, SPARKY_CAN_SENSOR_IMU_FRAME_ID, b, 8u, 0u);
  }
  if (sparky_can_sensor_wheel_pack(b, &w, sizeof b) == 8) {
    push(f, SPARKY_CAN_SENSOR_WHEEL_FRAME_ID, b, 8u, 0u);
  }
}

/* Ticks 240..279: a closed loop with a plant (sensors_required = 1). */
static void script_sensors(fake *f, unsigned t) {
  if (t == 240u) {
    command(f, 0u, 0.0f, 1.0f, 0.0f, 1u, 0u, 44u); /* -> IDLE, for the ParamSet */
  } else if (t == 241u) {
    param_set(f, 54u, 1.0f, 11u); /* sensors_required */
  }
  if (t >= 242u && t < 270u) {
    sensors(f, (uint8_t)(t - 241u));
  }
  if (t == 243u || t == 250u || t == 256u) {
    command(f, 1u, 5.0f + (float)(t - 243u), 1.2f, 0.1f, 1u, 0u, (uint8_t)(t - 198u));
  } else if (t == 260u) {
    for (uint8_t i = 0; i < 20u; ++i) { /* a burst with the sensor frames of the tick */
      command(f, 1u, (float)i, 1.2f, 0.1f, 1u, 0u, (uint8_t)(70u + i));
    }
  } else if (t > 260u && t < 280u) {
    command(f, 1u, 3.0f, 1.2f, 0.1f, 1u, 0u, (uint8_t)(t - 170u)); /* sensors stop at 270 */
  }
}

/* Ticks 282..339: velocity mode, the controller on the plant's samples. */
static void script_closed(fake *f, unsigned t) {
  static const float K[4] = {-194.1538f, -142.6920f, -391.7788f, -78.96825f};
  if (t == 282u) {
    for (uint8_t i = 0; i < 4u; ++i) {
      param_set(f, (uint8_t)(55u + i), K[i], (uint8_t)(20u + i)); /* K_x .. K_phi_dot */
    }
  }
  if (t >= 283u) {
    sensors(f, (uint8_t)(t - 241u));
  }
  if (t == 286u) {
    clear_faults(f, 0u); /* the sensors are fresh again: FAULT -> IDLE */
  } else if (t == 288u || t == 300u || t == 310u || t == 320u || t == 330u) {
    command(f, 3u, 0.2f, 1.0f, 0.0f, 0u, 0u, (uint8_t)(t - 168u)); /* velocity */
  } else if (t == 315u) {
    for (uint8_t i = 0; i < 20u; ++i) { /* a burst while the controller runs */
      command(f, 3u, 0.01f * (float)i, 1.0f, 0.0f, 0u, 0u, (uint8_t)(200u + i));
    }
  }
}

/* Ticks 340..399: the push scenario (ctrl_scenario = 1): out of the
 * closed loop by Estop, then the supervisor every tick on the plant's
 * samples.  The parameter that computes the plan is written between ticks
 * (corevec_run): its search is longer than SysTick's window that counts a
 * tick's instructions (icount.c). */
static void script_push(fake *f, unsigned t) {
  sensors(f, (uint8_t)(t - 241u));
  if (t == 340u) {
    estop(f);
  } else if (t == 341u) {
    clear_faults(f, 1u); /* IDLE, a new session: any Seq */
  } else if (t == 346u || t == 366u || t == 386u) {
    command(f, 3u, 0.0f, 1.0f, 0.0f, 0u, 0u, (uint8_t)(t - 345u)); /* push scenario */
  }
}

/* The frames arriving before tick t. */
static void script(fake *f, unsigned t) {
  static const uint8_t junk[8] = {1, 2, 3, 4, 5, 6, 7, 8};
  switch (t) {
  case 2: command(f, 1u, 10.0f, 1.0f, 0.05f, 1u, 0u, 1u); break; /* IDLE -> ACTIVE */
  case 5: command(f, 1u, 50.0f, 1.0f, 0.05f, 1u, 0u, 2u); break; /* clamped */
  case 8: command(f, 2u, 0.5f, 1.1f, 0.0f, 1u, 1u, 3u); break;   /* accel, lift-push */
  case 10:
    push(f, SPARKY_CAN_COMMAND_FRAME_ID, junk, 4u, 0u);           /* dlc */
    push(f, 0x1Fu, junk, 8u, 0u);                                 /* unknown id */
    push(f, SPARKY_CAN_COMMAND_FRAME_ID, junk, 8u, FW_FRAME_EXT); /* format */
    param_set(f, 6u, NAN, 1u);                                    /* NaN value */
    command(f, 1u, 5.0f, 1.0f, 0.0f, 1u, 0u, 1u);                 /* seq back */
    command(f, 1u, 5.0f, 0.0f, 0.0f, 1u, 0u, 4u);                 /* theta 0: range */
    break;
  case 12:
    param_get(f, 13u, 7u);
    param_set(f, 6u, 0.3f, 8u);
    break;                                                      /* set in ACTIVE: state */
  case 15: command(f, 0u, 0.0f, 1.0f, 0.0f, 1u, 0u, 5u); break; /* -> IDLE */
  case 16:
    param_set(f, 6u, 0.3f, 9u);
    param_get(f, 6u, 10u);
    break;                                                        /* mu3 = 0.3 */
  case 25: command(f, 2u, -1.0f, 0.9f, -0.1f, 2u, 2u, 6u); break; /* lift-pull back, Telemetry */
  case 40: command(f, 2u, -0.5f, 0.9f, -0.1f, 2u, 2u, 7u); break;
  /* no Command from tick 41: the watchdog (0.1 s) expires near tick 140 */
  case 170: clear_faults(f, 0u); break;                          /* FAULT -> IDLE */
  case 180: command(f, 1u, 4.0f, 1.2f, 0.0f, 0u, 0u, 8u); break; /* rest, torque */
  case 190: estop(f); break;                                     /* -> ESTOP */
  case 195: command(f, 1u, 4.0f, 1.2f, 0.0f, 1u, 0u, 9u); break; /* refused in ESTOP */
  case 200:
    clear_faults(f, 0u);
    clear_faults(f, 1u);
    break; /* state, then IDLE */
  case 215:
    for (uint8_t i = 0; i < 20u; ++i) { /* over the max, Telemetry */
      command(f, 1u, (float)i, 1.0f, 0.0f, 1u, 0u, (uint8_t)(10u + i));
    }
    break;
  case 230: command(f, 2u, 30.0f, 1.0f, 0.0f, 1u, 0u, 40u); break; /* envelope clamp */
  case 232: command(f, 2u, 30.0f, 1.0f, 0.0f, 1u, 0u, 41u); break; /* the same setpoint again */
  case 234: command(f, 1u, 20.0f, 1.2f, 0.1f, 1u, 0u, 42u); break; /* feasible, new config */
  case 236: command(f, 1u, 10.0f, 1.2f, 0.1f, 1u, 0u, 43u); break; /* new torque, kept config */
  default:
    if (t < 282u) {
      script_sensors(f, t);
    } else if (t < 340u) {
      script_closed(f, t);
    } else {
      script_push(f, t);
    }
    break;
  }
}

/* Before this tick the push scenario's plan is computed (script_push). */
#define PUSH_PLAN_TICK 343u

static void plain_tick(void *ctx, fw_core *core, unsigned tick) {
  (void)ctx;
  (void)tick;
  fw_core_tick(core);
}

static fake fk;
static fw_core core;

unsigned corevec_run(refvec_emit_fn emit, void *ctx, corevec_tick_fn tick_fn, void *tick_ctx) {
  memset(&fk, 0, sizeof fk);
  fk.emit = emit;
  fk.ctx = ctx;
  fk.now_us = 1000000u;
  fw_hw hw = {&fk, fake_send, fake_receive, fake_now, fake_torque, fake_cycles, fake_bus};
  fw_config cfg = fw_config_default((uint8_t)NODE, TICK_HZ);
  const sparky_params params = SPARKY_PARAMS_DEFAULT_INIT;
  const fw_identity ident = {0x123456u};
  if (fw_core_init(&core, &hw, &cfg, &params, &ident) != 0) {
    put(&fk, "init-failed", 1u, 0);
    return fk.count;
  }
  corevec_tick_fn run = tick_fn != NULL ? tick_fn : plain_tick;
  for (unsigned t = 0; t < COREVEC_TICKS; ++t) {
    fk.tick = t;
    if (t == PUSH_PLAN_TICK) {
      (void)fw_param_put(&core.params, &core.cfg, FW_PARAM_CTRL_SCENARIO, 1.0f);
      fw_core_params_changed(&core); /* the plan, outside the ticks */
      put(&fk, "push_ok", core.push_ok, 0);
    }
    script(&fk, t);
    run(tick_ctx, &core, t);
    put(&fk, "state", (uint32_t)core.state, 0);
    put(&fk, "faults", (uint32_t)core.fault_bits, 0);
    fk.now_us += 1000000u / TICK_HZ;
  }
  for (unsigned r = 0; r < (unsigned)FW_REJ_COUNT; ++r) {
    put(&fk, "rejects", core.rejects[r], 0);
  }
  put(&fk, "frames_sent", fk.sent, 0);
  return fk.count;
}
