/* eval_mujoco.c - see eval_mujoco.h. */
#include "eval_mujoco.h"

#include <math.h>
#include <mujoco/mujoco.h>
#include <stdio.h>

static mjModel *model;
static mjData *data;
static int v_x, v_phi, v_bx, b_torso, s_hand, s_anchor, e_hold;
static bench_params P;

static int dof(const char *name, int *vadr) {
  int id = mj_name2id(model, mjOBJ_JOINT, name);
  if (id < 0) {
    fprintf(stderr, "bench: MuJoCo model has no joint '%s'\n", name);
    return -1;
  }
  *vadr = model->jnt_dofadr[id];
  return 0;
}

static int named(mjtObj type, const char *name, int *id) {
  *id = mj_name2id(model, type, name);
  if (*id < 0) {
    fprintf(stderr, "bench: MuJoCo model has no '%s'\n", name);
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
  if (dof("x", &v_x) || dof("phi", &v_phi) || dof("bx", &v_bx) ||
      named(mjOBJ_BODY, "torso", &b_torso) || named(mjOBJ_SITE, "hand", &s_hand) ||
      named(mjOBJ_SITE, "anchor", &s_anchor) || named(mjOBJ_EQUALITY, "hold", &e_hold))
    return -1;
  if (check_mass("base", 2.0 * b->m1) || check_mass("torso", b->m2) || check_mass("box", b->M))
    return -1;
  P = *b;
  return 0;
}

/* The geometry, state and motor forces for one input.  The box body sits at
 * x = 1 m, its centre 0.2 m up; the axle at 0.1 m; the anchor is put where
 * the hand is, so the connect equality starts satisfied. */
static void set_state(const bench_input *in) {
  double st = sin(in->theta_rad), ct = cos(in->theta_rad);
  double hx = P.l2 * st, hz = 0.1 + P.l2 * ct;
  model->body_ipos[3 * b_torso + 0] = P.r2 * sin(in->phi_rad);
  model->body_ipos[3 * b_torso + 2] = P.r2 * cos(in->phi_rad);
  model->site_pos[3 * s_hand + 0] = hx;
  model->site_pos[3 * s_hand + 2] = P.l2 * ct;
  model->site_pos[3 * s_anchor + 0] = hx - 1.0;
  model->site_pos[3 * s_anchor + 2] = hz - 0.2;
  mju_zero(data->qpos, (int)model->nq);
  mju_zero(data->qvel, (int)model->nv);
  mju_zero(data->qfrc_applied, (int)model->nv);
  data->qvel[v_x] = (double)in->dir;
  data->qvel[v_bx] = (double)in->dir;
  /* Massless wheels rolling without slip (Eq. 3): the floor pushes the axle
   * with T/r1; the motor's reaction acts on the torso. */
  data->qfrc_applied[v_x] = in->torque_Nm / P.r1;
  data->qfrc_applied[v_phi] = -in->torque_Nm;
}

/* BMJ_ITERATIONS mj_forward calls: friction mu3 F_Oy with F_Oy from the
 * hand's vertical force on the box in the previous call.  Returns F_Oy. */
static double solve(void) {
  double F_Oy = P.M * P.g;
  for (int k = 0; k < BMJ_ITERATIONS; k++) {
    model->dof_frictionloss[v_bx] = P.mu3 * (F_Oy > 0.0 ? F_Oy : 0.0);
    mj_forward(model, data);
    /* The connect's rows: the world-frame force on the hand (body 1) is
     * +f, on the box -f; its z component is the third row. */
    int seen = 0;
    double fz = 0.0;
    for (int i = 0; i < data->nefc; i++) {
      if (data->efc_type[i] == mjCNSTR_EQUALITY && data->efc_id[i] == e_hold) {
        if (seen == 2)
          fz = data->efc_force[i];
        seen++;
      }
    }
    F_Oy = P.M * P.g + fz;
  }
  return F_Oy;
}

int bmj_eval(const bench_input *in, double *a_mps2, double *box_mps2, double *F_Oy_N) {
  set_state(in);
  *F_Oy_N = solve();
  *a_mps2 = data->qacc[v_x];
  *box_mps2 = data->qacc[v_bx];
  for (long i = 0; i < model->nv; i++)
    if (!isfinite(data->qacc[i]))
      return -1;
  return 0;
}

double bmj_time_ns(const bench_input *in, size_t n, size_t reps, double *sink) {
  size_t i, r;
  double acc = 0.0;
  double t0 = bench_now_ns();
  for (r = 0; r < reps; r++) {
    for (i = 0; i < n; i++) {
      set_state(&in[i]);
      acc += solve();
      acc += data->qacc[v_x];
    }
  }
  double t1 = bench_now_ns();
  *sink += acc;
  return (t1 - t0) / ((double)reps * (double)n);
}

const char *bmj_version(void) { return mj_versionString(); }

void bmj_close(void) {
  if (data != NULL)
    mj_deleteData(data);
  if (model != NULL)
    mj_deleteModel(model);
  data = NULL;
  model = NULL;
}
