/* statecols.c - columns of one solved state (statecols.h). */
#include "statecols.h"

#include "cli.h"

const out_col cli_state_cols[CLI_STATE_NCOLS] = {
    {"a", "m/s^2", 0},
    {"N_x", "N", 0},
    {"N_y", "N", 0},
    {"F_Wx", "N", 0},
    {"F_Wy", "N", 0},
    {"F_Lx", "N", 0},
    {"F_Ly", "N", 0},
    {"F_Ox", "N", 0},
    {"F_Oy", "N", 0},
    {"x_p", "m", 0},
    {"h_L", "m", 0},
    {"flags", "", 1},
    {"flag_bits", "", 0},
    {"feasible", "", 0},
    {"margin_floor", "N", 0},
    {"margin_contact", "N", 0},
    {"margin_contact_dir", "N", 0},
    {"margin_tip_front", "N*m", 0},
    {"margin_tip_back", "N*m", 0},
    {"margin_slip", "N", 0},
    {"margin_torque", "N*m", 0},
    {"margin_stick", "N", 0},
    {"margin_geometry", "", 0},
    {"margin_wellposed", "", 0},
};

void cli_state_cells(const sparky_state *st, out_cell *c, char *flagbuf, size_t flaglen) {
  const sparky_margins *m = &st->margins;
  const double v[CLI_STATE_NCOLS] = {
      (double)st->a_mps2,     (double)st->N_x_N,           (double)st->N_y_N,
      (double)st->F_Wx_N,     (double)st->F_Wy_N,          (double)st->F_Lx_N,
      (double)st->F_Ly_N,     (double)st->F_Ox_N,          (double)st->F_Oy_N,
      (double)st->x_p_m,      (double)st->h_L_m,           0.0,
      (double)st->flags,      st->flags == 0u ? 1.0 : 0.0, (double)m->floor_N,
      (double)m->contact_N,   (double)m->contact_dir_N,    (double)m->tip_front_Nm,
      (double)m->tip_back_Nm, (double)m->slip_N,           (double)m->torque_Nm,
      (double)m->stick_N,     (double)m->geometry,         (double)m->wellposed};
  for (size_t i = 0; i < CLI_STATE_NCOLS; ++i) {
    c[i].num = v[i];
    c[i].text = NULL;
  }
  c[11].text = cli_flag_names(st->flags, flagbuf, flaglen);
}
