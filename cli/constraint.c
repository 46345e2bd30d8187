/* constraint.c - the physical constraints, for messages (constraint.h). */
#include "constraint.h"

#include <stddef.h>
#include <stdio.h>
#include <string.h>

#include "cli.h"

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

/* Where each constraint's margin lies in sparky_margins: one lookup, also
 * on the sweep tally's path. */
static const size_t margin_off[CLI_CONSTRAINT_COUNT] = {
    offsetof(sparky_margins, floor_N),       offsetof(sparky_margins, contact_N),
    offsetof(sparky_margins, contact_dir_N), offsetof(sparky_margins, tip_front_Nm),
    offsetof(sparky_margins, tip_back_Nm),   offsetof(sparky_margins, slip_N),
    offsetof(sparky_margins, torque_Nm),     offsetof(sparky_margins, stick_N)};

/* Margin i, in range. */
static double margin_at(const sparky_margins *m, int i) {
  sparky_real r;
  memcpy(&r, (const unsigned char *)m + margin_off[i], sizeof r);
  return (double)r;
}

double cli_constraint_margin(const sparky_margins *m, int i) {
  return in_range(i) ? margin_at(m, i) : 0.0;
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

int cli_constraint_of_affine(int k) {
  /* sparky_linear.constraint's order: the two-sided constraints have two
   * affine rows (one per side) and one flag */
  static const signed char of[SPARKY_CONSTRAINT_COUNT] = {0, 1, 2, 2, 3, 4, 5, 5, 6, 6, 7, 7};
  return k >= 0 && k < SPARKY_CONSTRAINT_COUNT ? of[k] : -1;
}

/* ------------------------------------------------------------ reports */

/* The invalid flags, SPARKY_FLAGS_INVALID in bit order. */
static const uint32_t invalid_flags[CLI_INVALID_COUNT] = {SPARKY_FLAG_GEOMETRY,
                                                          SPARKY_FLAG_ILL_POSED, SPARKY_FLAG_INPUT,
                                                          SPARKY_FLAG_PARAMS, SPARKY_FLAG_NUMERIC};

void cli_tally_init(cli_tally *t) { memset(t, 0, sizeof *t); }

void cli_tally_flagged(cli_tally *t, uint32_t flags, const sparky_margins *m, const double *at) {
  if ((flags & SPARKY_FLAGS_INVALID) != 0u) {
    t->invalid++;
    for (int k = 0; k < CLI_INVALID_COUNT; ++k) {
      t->invalid_by[k] += (flags & invalid_flags[k]) != 0u;
    }
    return;
  }
  /* a sweep calls this at every violating point: only the bits set are
   * visited (constraint i is flag bit i, see rows) */
  for (uint32_t left = flags & ((1u << CLI_CONSTRAINT_COUNT) - 1u); left != 0u; left &= left - 1u) {
    const int i = __builtin_ctz(left);
    const double g = margin_at(m, i);
    /* strictly lower: the first point in order keeps a tie */
    if (t->violated[i] == 0u || g < t->worst[i]) {
      t->worst[i] = g;
      t->at[i][0] = at[0];
      t->at[i][1] = at[1];
    }
    t->violated[i]++;
  }
}

int cli_tally_report_invalid(FILE *f, const cli_tally *t, const char *sub, const char *noun) {
  if (t->invalid == 0u)
    return 0;
  int bad = fprintf(f, CLI_PROG ": %s: no physical solution at %llu of %llu %s (", sub, t->invalid,
                    t->points, noun) < 0;
  const char *sep = "";
  for (int k = 0; k < CLI_INVALID_COUNT; ++k) {
    if (t->invalid_by[k] == 0u)
      continue;
    bad |= fprintf(f, "%s%s %llu", sep, sparky_flag_name(invalid_flags[k]), t->invalid_by[k]) < 0;
    sep = ", ";
  }
  bad |= fputs(")\n", f) < 0;
  return bad ? -1 : 0;
}

int cli_tally_report(FILE *f, const cli_tally *t, const char *sub, sparky_mode mode,
                     const char *const *axis, size_t naxes) {
  int bad = 0;
  for (int i = 0; i < CLI_CONSTRAINT_COUNT; ++i) {
    if (t->violated[i] == 0u)
      continue;
    bad |= fprintf(f, CLI_PROG ": %s: %s violated at %llu of %llu points; worst margin %.6g %s at ",
                   sub, cli_constraint_name(i), t->violated[i], t->points, t->worst[i],
                   rows[i].unit) < 0;
    for (size_t a = 0; a < naxes && a < 2; ++a) {
      bad |= fprintf(f, "%s%s=%.6g", a > 0 ? ", " : "", axis[a], t->at[i][a]) < 0;
    }
    bad |= fprintf(f, ": %s\n", cli_constraint_meaning(i, mode)) < 0;
  }
  bad |= cli_tally_report_invalid(f, t, sub, "points") != 0;
  return bad ? -1 : 0;
}

int cli_report_state(FILE *f, const char *sub, const char *by, sparky_mode mode,
                     const sparky_state *st) {
  if ((st->flags & SPARKY_FLAGS_INVALID) != 0u)
    return 0;
  int bad = 0;
  for (int i = 0; i < CLI_CONSTRAINT_COUNT; ++i) {
    if ((st->flags & rows[i].flag) == 0u)
      continue;
    bad |= fprintf(f, CLI_PROG ": %s: %s violated%s%s, margin %.6g %s: %s\n", sub,
                   cli_constraint_name(i), by != NULL ? " " : "", by != NULL ? by : "",
                   cli_constraint_margin(&st->margins, i), rows[i].unit,
                   cli_constraint_meaning(i, mode)) < 0;
  }
  return bad ? -1 : 0;
}

const char *cli_invalid_meaning(uint32_t flag) {
  switch (flag) {
  case SPARKY_FLAG_GEOMETRY:
    return "sin(theta) < 0.001: the link points (nearly) straight up or down, the contact has no "
           "horizontal lever arm and Eq. 12 is singular";
  case SPARKY_FLAG_ILL_POSED:
    return "friction jamming: sliding that way has no unique solution (Coulomb friction locks it)";
  case SPARKY_FLAG_INPUT: return "an input is NaN, infinite or out of range";
  case SPARKY_FLAG_PARAMS: return "the parameter set is invalid";
  case SPARKY_FLAG_NUMERIC: return "an output overflowed (outputs zeroed)";
  case SPARKY_FLAG_INFEASIBLE: return "no torque satisfies every constraint at once";
  default: return "";
  }
}

/* "  NAME         TEXT", TEXT wrapped at word boundaries to 80 columns
 * under a 16-column indent. */
static void help_entry(FILE *f, const char *name, const char *text) {
  enum { INDENT = 16, WIDTH = 80 };
  int col = fprintf(f, "  %-13s ", name);
  const char *p = text;
  while (*p != '\0') {
    size_t word = strcspn(p, " ");
    if (col > INDENT && col + 1 + (int)word > WIDTH) {
      col = fprintf(f, "\n%*s", INDENT, "") - 1;
    } else if (col > INDENT) {
      col += fprintf(f, " ");
    }
    col += fprintf(f, "%.*s", (int)word, p);
    p += word;
    while (*p == ' ')
      ++p;
  }
  fputc('\n', f);
}

void cli_constraint_print_help(FILE *f) {
  fputs("\nFlags (the flags and flag_bits columns; a constraint is violated when its\n"
        "margin_* column is negative, and feasible is 1 when none is):\n",
        f);
  char text[512];
  for (int i = 0; i < CLI_CONSTRAINT_COUNT; ++i) {
    const char *push = cli_constraint_meaning(i, SPARKY_MODE_PUSH);
    const char *lift = cli_constraint_meaning(i, SPARKY_MODE_LIFT_PUSH);
    const char *pull = cli_constraint_meaning(i, SPARKY_MODE_LIFT_PULL);
    if (strcmp(push, lift) != 0) {
      (void)snprintf(text, sizeof text, "push: %s; %s: %s; margin in %s", push,
                     strcmp(lift, pull) == 0 ? "lift-push, lift-pull" : "lift-push", lift,
                     cli_constraint_unit(i));
    } else if (strcmp(push, pull) != 0) {
      (void)snprintf(text, sizeof text, "push, lift-push: %s; lift-pull: %s; margin in %s", push,
                     pull, cli_constraint_unit(i));
    } else {
      (void)snprintf(text, sizeof text, "%s; margin in %s", push, cli_constraint_unit(i));
    }
    help_entry(f, cli_constraint_name(i), text);
  }
  fputs("No physical solution (the numbers beside these flags are not to be used):\n", f);
  for (unsigned b = 0; b < SPARKY_FLAG_COUNT; ++b) {
    const char *m = cli_invalid_meaning(1u << b);
    if (m[0] != '\0')
      help_entry(f, sparky_flag_name(1u << b), m);
  }
}
