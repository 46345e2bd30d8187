/* eval_mujoco.c - see eval_mujoco.h. */
#include "eval_mujoco.h"

#include <math.h>
#include <mujoco/mujoco.h>
#include <stdio.h>

static mjModel *model;
static mjData *data;
/* qpos / qvel addresses and actuator indices, looked up once by name. */
static int q_x, q_z, q_phi, q_theta, q_bx, q_bz, v_x, v_bx;
static int a_T, a_phi, a_theta;
static double l2_m, hand_r_m, box_half_m;

static int joint_adr(const char *name, int *qadr, int *vadr) {
  int id = mj_name2id(model, mjOBJ_JOINT, name);
  if (id < 0) {
    fprintf(stderr, "bench: MuJoCo model has no joint '%s'\n", name);
    return -1;
  }
  *qadr = model->jnt_qposadr[id];
  if (vadr != NULL) *vadr = model->jnt_dofadr[id];
  return 0;
}

static int actuator(const char *name, int *id) {
  *id = mj_name2id(model, mjOBJ_ACTUATOR, name);
  if (*id < 0) {
    fprintf(stderr, "bench: MuJoCo model has no actuator '%s'\n", name);
    return -1;
  }
  return 0;
}

static int check_mass(const char *body, double want) {
  int id = mj_name2id(model, mjOBJ_BODY, body);
  if (id < 0 || fabs(model->body_mass[id] - want) > 1e-9 * want) {
    fprintf(stderr, "bench: MuJoCo body '%s' mass %g differs from the parameters' %g\n", body,
            id < 0 ? -1.0 : model->body_mass[id], want);
    return -1;
  }
  return 0;
}

int bmj_open(const char *xml_path, const bench_params *b) {
  char err[1000] = "";
  model = mj_loadXML(xml_path, NULL, err, (int)sizeof err);
  if (model == NULL) {
    fprintf(stderr, "bench: MuJoCo cannot load %s: %s\n", xml_path, err);
    return -1;
  }
  data = mj_makeData(model);
  if (data == NULL) {
    fprintf(stderr, "bench: mj_makeData failed\n");
    return -1;
  }
  int dummy;
  if (joint_adr("x", &q_x, &v_x) || joint_adr("z", &q_z, NULL) || joint_adr("phi", &q_phi, NULL) ||
      joint_adr("theta", &q_theta, NULL) || joint_adr("bx", &q_bx, &v_bx) ||
      joint_adr("bz", &q_bz, &dummy) || actuator("T", &a_T) || actuator("hold_phi", &a_phi) ||
      actuator("hold_theta", &a_theta))
    return -1;
  if (check_mass("wheel", 2.0 * b->m1) || check_mass("torso", b->m2) || check_mass("box", b->M))
    return -1;
  int hand = mj_name2id(model, mjOBJ_GEOM, "hand");
  int box = mj_name2id(model, mjOBJ_GEOM, "box");
  if (hand < 0 || box < 0) {
    fprintf(stderr, "bench: MuJoCo model lacks the hand or box geom\n");
    return -1;
  }
  l2_m = model->geom_pos[3 * hand + 2];
  hand_r_m = model->geom_size[3 * hand];
  box_half_m = model->geom_size[3 * box];
  return 0;
}

/* The state for one input: the hand 1 mm into the box's rear face, wheel and
 * box 1 mm into the floor, both moving at 0.1 m/s in the input's direction. */
static void set_state(const bench_input *in) {
  mjtNum *q = data->qpos, *v = data->qvel;
  mju_zero(q, (int)model->nq);
  mju_zero(v, (int)model->nv);
  q[q_z] = -0.001;
  q[q_bz] = -0.001;
  q[q_phi] = in->phi_rad;
  q[q_theta] = in->theta_rad;
  q[q_bx] = l2_m * sin(in->theta_rad) + hand_r_m + box_half_m - 0.001;
  v[v_x] = 0.1 * in->dir;
  v[v_bx] = 0.1 * in->dir;
  data->ctrl[a_T] = in->torque_Nm;
  data->ctrl[a_phi] = in->phi_rad;
  data->ctrl[a_theta] = in->theta_rad;
}

int bmj_eval(const bench_input *in, int *ncon, double *qacc_x) {
  long i;
  set_state(in);
  mj_forward(model, data);
  *ncon = (int)data->ncon;
  *qacc_x = data->qacc[v_x];
  for (i = 0; i < model->nv; i++)
    if (!isfinite(data->qacc[i])) return -1;
  return 0;
}

double bmj_time_ns(const bench_input *in, size_t n, size_t reps, double *sink) {
  size_t i, r;
  double acc = 0.0;
  double t0 = bench_now_ns();
  for (r = 0; r < reps; r++) {
    for (i = 0; i < n; i++) {
      set_state(&in[i]);
      mj_forward(model, data);
      acc += data->qacc[v_x];
    }
  }
  double t1 = bench_now_ns();
  *sink += acc;
  return (t1 - t0) / ((double)reps * (double)n);
}

const char *bmj_version(void) { return mj_versionString(); }

void bmj_close(void) {
  if (data != NULL) mj_deleteData(data);
  if (model != NULL) mj_deleteModel(model);
  data = NULL;
  model = NULL;
}
