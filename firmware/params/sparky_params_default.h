/* sparky_params_default.h - GENERATED from data/sparky.params by
 * firmware/params/gen_params.py; do not edit (run `make regen`).
 *
 * The default Sparky: SPARKY_PARAMS_DEFAULT_INIT initialises a
 * sparky_params (C99 designated initializers; C++20).  Include
 * <sparky/sparky.h> first (sparky_real is float or double by
 * SPARKY_SINGLE).  `make install` puts it beside sparky.h, as
 * <sparky/sparky_params_default.h>.  The firmware compiles it in and
 * validates it at boot with sparky_params_validate(); an invalid set puts
 * the controller in FAULT (params_invalid). */
#ifndef SPARKY_PARAMS_DEFAULT_H
#define SPARKY_PARAMS_DEFAULT_H

#define SPARKY_DEFAULT_M1_KG (1.5) /* m1 = 1.5 */
#define SPARKY_DEFAULT_M2_KG (20.0) /* m2 = 20.0 */
#define SPARKY_DEFAULT_M_KG (15.0) /* M = 15.0 */
#define SPARKY_DEFAULT_R1_M (0.1) /* r1 = 0.1 */
#define SPARKY_DEFAULT_R2_M (0.35) /* r2 = 0.35 */
#define SPARKY_DEFAULT_L2_M (0.6) /* l2 = 0.6 */
#define SPARKY_DEFAULT_MU3 (0.4) /* mu3 = 0.4 */
#define SPARKY_DEFAULT_G_MPS2 (9.81) /* g = 9.81 */
#define SPARKY_DEFAULT_E_X_M (0.4) /* e_x = 0.4 */
#define SPARKY_DEFAULT_E_Y_M (0.4) /* e_y = 0.4 */
#define SPARKY_DEFAULT_L_L_M (0.1) /* l_L = 0.1 */
#define SPARKY_DEFAULT_MU_W (0.9) /* mu_w = 0.9 */
#define SPARKY_DEFAULT_MU_L (0.5) /* mu_L = 0.5 */
#define SPARKY_DEFAULT_T_MAX_NM (30.0) /* T_max = 30.0 */
#define SPARKY_DEFAULT_EQ6_INERTIA (1.0) /* eq6_inertia = 1 */

/** Initializer for a struct sparky_params holding the defaults. */
#define SPARKY_PARAMS_DEFAULT_INIT \
  { \
    .m1_kg = (sparky_real)SPARKY_DEFAULT_M1_KG, \
    .m2_kg = (sparky_real)SPARKY_DEFAULT_M2_KG, \
    .M_kg = (sparky_real)SPARKY_DEFAULT_M_KG, \
    .r1_m = (sparky_real)SPARKY_DEFAULT_R1_M, \
    .r2_m = (sparky_real)SPARKY_DEFAULT_R2_M, \
    .l2_m = (sparky_real)SPARKY_DEFAULT_L2_M, \
    .mu3 = (sparky_real)SPARKY_DEFAULT_MU3, \
    .g_mps2 = (sparky_real)SPARKY_DEFAULT_G_MPS2, \
    .e_x_m = (sparky_real)SPARKY_DEFAULT_E_X_M, \
    .e_y_m = (sparky_real)SPARKY_DEFAULT_E_Y_M, \
    .l_L_m = (sparky_real)SPARKY_DEFAULT_L_L_M, \
    .mu_w = (sparky_real)SPARKY_DEFAULT_MU_W, \
    .mu_L = (sparky_real)SPARKY_DEFAULT_MU_L, \
    .T_max_Nm = (sparky_real)SPARKY_DEFAULT_T_MAX_NM, \
    .eq6_inertia = (sparky_real)SPARKY_DEFAULT_EQ6_INERTIA, \
  }

#endif
