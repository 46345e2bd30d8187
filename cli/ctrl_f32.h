/*
 * ctrl_f32.h - the float build of the controller (libsparky_f32's
 * sparky_f32_ctrl_*, as the microcontroller runs it) called from the
 * double CLI, through precision-neutral copies of its types.
 *
 * The CLI is compiled against the double library: its sparky_real is
 * double, and the float library's types (the same names, float fields)
 * cannot be named in the same translation unit.  So the one file that
 * calls the float library, cli/ctrl_f32.c, is compiled as float
 * (SPARKY_SINGLE), and the values cross between the two as the
 * structures below, whose fields are double (or uint32_t) whatever the
 * precision: double -> float rounds (to nearest) at the boundary, float ->
 * double is exact.  cli/ctrl_prec.h is the CLI's side (the double types).
 *
 * Each CTRL_F32_* list names the fields of one library structure in their
 * order, each by its kind: R a sparky_real, A an array of four, U a
 * uint32_t, I a sparky_torque_interval.  The lists declare the neutral
 * types here and the copies (CTRL_F32_CONVERT below), field by field by
 * name.  The copies check at compile time that each listed field is the
 * library's, of its kind, and that none is left out (a mirror of the list
 * has the structure's size: exact in the float build, where every field is
 * four bytes and there is no padding), so a field added to sparky/ctrl.h
 * fails cli/ctrl_f32.c's build until it is listed here.
 */
#ifndef SPARKY_CLI_CTRL_F32_H
#define SPARKY_CLI_CTRL_F32_H

#include <stddef.h>
#include <stdint.h>

/* clang-format off */
#define CTRL_F32_PARAMS(R, A, U, I)                                                               \
  R(m1_kg) R(m2_kg) R(M_kg) R(r1_m) R(r2_m) R(l2_m) R(mu3) R(g_mps2) R(e_x_m) R(e_y_m) R(l_L_m) \
  R(mu_w) R(mu_L) R(T_max_Nm) R(eq6_inertia)
#define CTRL_F32_BODY(R, A, U, I) R(J_w_kgm2) R(I2_kgm2) R(restitution)
#define CTRL_F32_INTERVAL(R, A, U, I) R(lo_Nm) R(hi_Nm) U(lo_bits) U(hi_bits) U(flags)
#define CTRL_F32_CONFIG(R, A, U, I)                                                               \
  R(rate_Hz) A(K) R(T_max_Nm) R(accel_max_mps2) R(contact_speed_mps) R(ff_Nm_per_mps2)           \
  R(lean_rad_per_mps2) R(ff_filter) R(push_gain_Nm_per_mps) R(push_x_gain_Nm_per_m)              \
  R(push_lean_rad) R(pred_phi_mps2_per_rad) R(pred_T_mps2_per_Nm) R(mass_eff_kg)                 \
  R(accel_filter) R(contact_force_N) U(contact_samples) R(load_filter) R(load_gain)
#define CTRL_F32_STATE(R, A, U, I)                                                                \
  U(phase) R(x_ref_m) R(v_ref_mps) R(a_ref_mps2) R(v_prev_mps) R(accel_err_mps2)                 \
  R(torque_prev_Nm) R(force_est_N) R(lean_rad) U(above) U(below) U(contact) R(load_Nm)
#define CTRL_F32_MEAS(R, A, U, I) R(x_m) R(v_mps) R(phi_rad) R(phi_dot_radps)
#define CTRL_F32_SETPOINT(R, A, U, I) R(v_mps) R(v_plan_mps) R(T_ff_Nm) R(T_box_Nm) I(range)
#define CTRL_F32_OUTPUT(R, A, U, I)                                                               \
  R(torque_Nm) R(command_Nm) R(lo_Nm) R(hi_Nm) U(limit_bits) U(contact) R(force_est_N)            \
  R(load_Nm) U(flags)
#define CTRL_F32_PUSH_PLAN(R, A, U, I)                                                            \
  R(distance_m) R(release_m) R(peak_mps) R(accel_mps2) R(approach_mps) R(back_m) R(back_mps)     \
  R(back_accel_mps2) R(arm_rad) R(lean_bias) R(lean_in_max_s) R(lean_in_fraction)                \
  R(lean_reached) R(mass_spread) R(est_min_mps) R(abort_rad) R(release_max_s)                    \
  R(release_fraction) R(gov_fraction) R(gov_rate_per_s) R(gov_min) R(lean_lo_rad) R(lean_hi_rad) \
  U(lean_ok)
#define CTRL_F32_PUSH_STATE(R, A, U, I)                                                           \
  U(samples) R(accel_max_mps2) R(t_push_s) R(phi_contact_rad) R(t_plan_s) R(t_release_s)         \
  R(t_back_s) R(t_balance_s) R(phi_plan_rad) R(x_plan0_m) R(x_back_m) R(plan_end_err_m) R(tau_s) \
  R(rate) R(rate_min) R(v_plan_mps) R(a_plan_mps2) R(v_prev_mps) R(a_filt_mps2) R(rho)           \
  U(est_on) U(back_given) U(aborted) U(release_timeout)
/* clang-format on */

#define CTRL_F32_DECL_R(f) double f;
#define CTRL_F32_DECL_A(f) double f[4];
#define CTRL_F32_DECL_U(f) uint32_t f;
#define CTRL_F32_DECL_I(f) ctrl_f32_interval f;
#define CTRL_F32_DECL(list) list(CTRL_F32_DECL_R, CTRL_F32_DECL_A, CTRL_F32_DECL_U, CTRL_F32_DECL_I)

/** The neutral copies: the library's sparky_params, sparky_body_params,
 *  sparky_torque_interval, sparky_ctrl_config, _state, _meas, _setpoint
 *  and _output, sparky_ctrl_push_plan and _push_state, their fields double (units and meaning as there). */
typedef struct ctrl_f32_params {
  CTRL_F32_DECL(CTRL_F32_PARAMS)
} ctrl_f32_params;
typedef struct ctrl_f32_body {
  CTRL_F32_DECL(CTRL_F32_BODY)
} ctrl_f32_body;
typedef struct ctrl_f32_interval {
  CTRL_F32_DECL(CTRL_F32_INTERVAL)
} ctrl_f32_interval;
typedef struct ctrl_f32_config {
  CTRL_F32_DECL(CTRL_F32_CONFIG)
} ctrl_f32_config;
typedef struct ctrl_f32_state {
  CTRL_F32_DECL(CTRL_F32_STATE)
} ctrl_f32_state;
typedef struct ctrl_f32_meas {
  CTRL_F32_DECL(CTRL_F32_MEAS)
} ctrl_f32_meas;
typedef struct ctrl_f32_setpoint {
  CTRL_F32_DECL(CTRL_F32_SETPOINT)
} ctrl_f32_setpoint;
typedef struct ctrl_f32_output {
  CTRL_F32_DECL(CTRL_F32_OUTPUT)
} ctrl_f32_output;
typedef struct ctrl_f32_push_plan {
  CTRL_F32_DECL(CTRL_F32_PUSH_PLAN)
} ctrl_f32_push_plan;
typedef struct ctrl_f32_push_state {
  CTRL_F32_DECL(CTRL_F32_PUSH_STATE)
} ctrl_f32_push_state;

/** sparky_f32_full_model_init() of p and b, then sparky_f32_ctrl_config_init()
 *  of that model with K and rate_Hz (all rounded to float) into *c: the
 *  float controller's constants as the microcontroller computes them.
 *  Returns the model's flags | the config's (0 when both are valid). */
uint32_t ctrl_f32_config_init(const ctrl_f32_params *p, const ctrl_f32_body *b, const double K[4],
                              double rate_Hz, ctrl_f32_config *c);

/** sparky_f32_ctrl_reset(), sparky_f32_ctrl_set_phase() and
 *  sparky_f32_ctrl_step() on the values given (rounded to float), the
 *  state written back (exact).  Returns as those. */
void ctrl_f32_reset(ctrl_f32_state *s, const ctrl_f32_meas *z);
uint32_t ctrl_f32_set_phase(ctrl_f32_state *s, uint32_t phase);
uint32_t ctrl_f32_step(const ctrl_f32_config *c, ctrl_f32_state *s, const ctrl_f32_meas *z,
                       const ctrl_f32_setpoint *sp, ctrl_f32_output *out);

/** sparky_f32_ctrl_push_plan_init(), _push_reset() and _push_step() on
 *  the values given (rounded to float), the memory written back (exact).
 *  Returns as those. */
uint32_t ctrl_f32_push_plan_init(ctrl_f32_push_plan *pl, const ctrl_f32_params *p, double arm_rad);
void ctrl_f32_push_reset(const ctrl_f32_config *c, ctrl_f32_state *cs, ctrl_f32_push_state *ps,
                         const ctrl_f32_meas *z);
uint32_t ctrl_f32_push_step(const ctrl_f32_push_plan *pl, const ctrl_f32_params *p,
                            ctrl_f32_config *c, ctrl_f32_state *cs, ctrl_f32_push_state *ps,
                            const ctrl_f32_meas *z, ctrl_f32_setpoint *sp, ctrl_f32_output *out);

/* ---- the copies between the neutral types and the library's --------------
 * Defined where CTRL_F32_CONVERT is, after sparky/ctrl.h of the file's
 * precision: ctrl_f32_to_lib_NAME(neutral, library) rounds into the
 * library's sparky_real, ctrl_f32_from_lib_NAME(library, neutral) widens. */
#ifdef CTRL_F32_CONVERT
#include "sparky/ctrl.h"

/* Each listed field where the library's structure has it, of its kind
 * (lib_ a pointer to the structure); the list complete: a mirror of the
 * list has the structure's size. */
#define CTRL_F32_CHK_R(f) _Static_assert(sizeof(lib_->f) == sizeof(sparky_real), #f);
#define CTRL_F32_CHK_A(f) _Static_assert(sizeof(lib_->f) == 4 * sizeof(sparky_real), #f);
#define CTRL_F32_CHK_U(f) _Static_assert(sizeof(lib_->f) == sizeof(uint32_t), #f);
#define CTRL_F32_CHK_I(f) _Static_assert(sizeof(lib_->f) == sizeof(sparky_torque_interval), #f);
#define CTRL_F32_MIR_R(f) sparky_real f;
#define CTRL_F32_MIR_A(f) sparky_real f[4];
#define CTRL_F32_MIR_U(f) uint32_t f;
#define CTRL_F32_MIR_I(f) sparky_torque_interval f;
#define CTRL_F32_TO_R(f) to->f = (sparky_real)from->f;
#define CTRL_F32_TO_A(f)                                                                           \
  for (int i_ = 0; i_ < 4; ++i_)                                                                   \
    to->f[i_] = (sparky_real)from->f[i_];
#define CTRL_F32_TO_U(f) to->f = from->f;
#define CTRL_F32_TO_I(f) ctrl_f32_to_lib_interval(&from->f, &to->f);
#define CTRL_F32_FROM_R(f) to->f = (double)from->f;
#define CTRL_F32_FROM_A(f)                                                                         \
  for (int i_ = 0; i_ < 4; ++i_)                                                                   \
    to->f[i_] = (double)from->f[i_];
#define CTRL_F32_FROM_U(f) to->f = from->f;
#define CTRL_F32_FROM_I(f) ctrl_f32_from_lib_interval(&from->f, &to->f);

/* The checks and both copies of one list between ctrl_f32_NAME and the
 * library's structure LIB. */
#define CTRL_F32_COPIES(NAME, LIB, list)                                                           \
  typedef LIB ctrl_f32_lib_##NAME; /* NOLINT(bugprone-macro-parentheses): a type name */           \
  static inline void ctrl_f32_check_##NAME(void) {                                                 \
    const ctrl_f32_lib_##NAME *lib_ = NULL;                                                        \
    (void)lib_;                                                                                    \
    list(CTRL_F32_CHK_R, CTRL_F32_CHK_A, CTRL_F32_CHK_U, CTRL_F32_CHK_I)                           \
  }                                                                                                \
  typedef struct ctrl_f32_mirror_##NAME {                                                          \
    list(CTRL_F32_MIR_R, CTRL_F32_MIR_A, CTRL_F32_MIR_U, CTRL_F32_MIR_I)                           \
  } ctrl_f32_mirror_##NAME;                                                                        \
  _Static_assert(sizeof(ctrl_f32_mirror_##NAME) == sizeof(ctrl_f32_lib_##NAME),                    \
                 #NAME ": a field of the library's not listed");                                   \
  static inline void ctrl_f32_to_lib_##NAME(const ctrl_f32_##NAME *from,                           \
                                            ctrl_f32_lib_##NAME *to) {                             \
    list(CTRL_F32_TO_R, CTRL_F32_TO_A, CTRL_F32_TO_U, CTRL_F32_TO_I)                               \
  }                                                                                                \
  static inline void ctrl_f32_from_lib_##NAME(const ctrl_f32_lib_##NAME *from,                     \
                                              ctrl_f32_##NAME *to) {                               \
    list(CTRL_F32_FROM_R, CTRL_F32_FROM_A, CTRL_F32_FROM_U, CTRL_F32_FROM_I)                       \
  }

/* Every structure (the interval first: the set point's copy calls it). */
#define CTRL_F32_STRUCTS(X)                                                                        \
  X(interval, sparky_torque_interval, CTRL_F32_INTERVAL)                                           \
  X(params, sparky_params, CTRL_F32_PARAMS)                                                        \
  X(body, sparky_body_params, CTRL_F32_BODY)                                                       \
  X(config, sparky_ctrl_config, CTRL_F32_CONFIG)                                                   \
  X(state, sparky_ctrl_state, CTRL_F32_STATE)                                                      \
  X(meas, sparky_ctrl_meas, CTRL_F32_MEAS)                                                         \
  X(setpoint, sparky_ctrl_setpoint, CTRL_F32_SETPOINT)                                             \
  X(output, sparky_ctrl_output, CTRL_F32_OUTPUT)                                                   \
  X(push_plan, sparky_ctrl_push_plan, CTRL_F32_PUSH_PLAN)                                          \
  X(push_state, sparky_ctrl_push_state, CTRL_F32_PUSH_STATE)
CTRL_F32_STRUCTS(CTRL_F32_COPIES)
#endif /* CTRL_F32_CONVERT */

#endif
