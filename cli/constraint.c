/* constraint.c - the physical constraints, for messages (constraint.h). */
#include "constraint.h"

#include <stdio.h>

typedef struct constraint_row {
  uint32_t flag;
  const char *unit;
  const char *meaning;
} constraint_row;

static const constraint_row rows[CLI_CONSTRAINT_COUNT] = {
    {SPARKY_FLAG_FLOOR, "N", "the box lifts off the floor: F_Oy < 0"},
    {SPARKY_FLAG_CONTACT, "N", NULL},     /* mode-dependent, see mode_meaning */
    {SPARKY_FLAG_CONTACT_DIR, "N", NULL}, /* mode-dependent, see mode_meaning */
    {SPARKY_FLAG_TIP_FRONT, "N*m", "the box tips forward over its front edge (not the robot)"},
    {SPARKY_FLAG_TIP_BACK, "N*m", "the box tips backward over its rear edge (not the robot)"},
    {SPARKY_FLAG_SLIP, "N", "the wheels slip on the floor: |F_Wx| > mu_w F_Wy"},
    {SPARKY_FLAG_TORQUE, "N*m", "the motor torque exceeds T_max"},
    {SPARKY_FLAG_STICK, "N", "at rest, static friction cannot hold the box: it would slide"},
};

static int in_range(int i) { return i >= 0 && i < CLI_CONSTRAINT_COUNT; }

const char *cli_constraint_name(int i) {
  return in_range(i) ? sparky_flag_name(rows[i].flag) : NULL;
}

uint32_t cli_constraint_flag(int i) { return in_range(i) ? rows[i].flag : 0u; }

const char *cli_constraint_unit(int i) { return in_range(i) ? rows[i].unit : ""; }

/* The meanings that depend on the grasp.  The side push holds the box by
 * friction at the hand; the corner grasps hook under the corner, where a
 * downward force would need a grip they do not have.  Only lift-pull pulls. */
static const char *mode_meaning(uint32_t flag, sparky_mode mode) {
  if (flag == SPARKY_FLAG_CONTACT) {
    return mode == SPARKY_MODE_LIFT_PULL
               ? "the hand loses contact with the box: it would have to push (F_Lx > 0) "
                 "where it pulls"
               : "the hand loses contact with the box: it would have to pull (F_Lx < 0) "
                 "where it pushes";
  }
  return mode == SPARKY_MODE_PUSH
             ? "the hand's force leaves its friction cone on the box's face: |F_Ly| > mu_L F_Lx"
             : "the hand presses down on the box's corner (F_Ly < 0), which a corner grasp "
               "cannot";
}

const char *cli_constraint_meaning(int i, sparky_mode mode) {
  if (!in_range(i))
    return "";
  return rows[i].meaning != NULL ? rows[i].meaning : mode_meaning(rows[i].flag, mode);
}

double cli_constraint_margin(const sparky_margins *m, int i) {
  const sparky_real g[CLI_CONSTRAINT_COUNT] = {m->floor_N,      m->contact_N,   m->contact_dir_N,
                                               m->tip_front_Nm, m->tip_back_Nm, m->slip_N,
                                               m->torque_Nm,    m->stick_N};
  return in_range(i) ? (double)g[i] : 0.0;
}

char *cli_constraint_describe(int i, sparky_mode mode, char *buf, size_t n) {
  if (n == 0)
    return buf;
  if (!in_range(i)) {
    buf[0] = '\0';
    return buf;
  }
  (void)snprintf(buf, n, "%s (%s)", cli_constraint_name(i), cli_constraint_meaning(i, mode));
  return buf;
}
