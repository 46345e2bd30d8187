/*
 * statecols.h - the columns of one solved state (eval, simulate, sweep):
 * acceleration, the eight internal forces, centre of pressure, contact
 * height, flags (names joined by '|', and the bit set as a number), a
 * feasibility bit and every margin.  SI units.
 */
#ifndef SPARKY_CLI_STATECOLS_H
#define SPARKY_CLI_STATECOLS_H

#include "output.h"
#include "sparky/sparky.h"

/** Number of state columns. */
#define CLI_STATE_NCOLS 24

/** Column descriptors, in output order:
 *  a N_x N_y F_Wx F_Wy F_Lx F_Ly F_Ox F_Oy x_p h_L flags flag_bits feasible
 *  margin_floor margin_contact margin_contact_dir margin_tip_front
 *  margin_tip_back margin_slip margin_torque margin_stick margin_geometry
 *  margin_wellposed. */
extern const out_col cli_state_cols[CLI_STATE_NCOLS];

/** Fill CLI_STATE_NCOLS cells from st; flagbuf (>= 256 bytes) holds the
 *  flag names the cells point to. */
void cli_state_cells(const sparky_state *st, out_cell *cells, char *flagbuf, size_t flaglen);

#endif
