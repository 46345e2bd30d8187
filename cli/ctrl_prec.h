/*
 * ctrl_prec.h - the controller of sparky/ctrl.h in the precision chosen
 * (`simulate --ctrl-precision double|float`): the same calls as
 * sparky_ctrl_config_init(), _reset(), _set_phase(), _step() and the push
 * supervisor's _push_plan_init(), _push_reset(), _push_step() on the
 * double library's types, run by the double library or by the float one
 * (libsparky_f32, as on the microcontroller; cli/ctrl_f32.h).
 *
 * In float every value the caller hands over (the parameters, the gains,
 * the constants, the memory, the measurements, the set point) is rounded
 * to float at the call, the float library computes, and its results come
 * back exactly (a float is a double): the structures the caller keeps hold
 * the float controller's values, so the caller may read and change them as
 * with the double one (a value it writes is rounded at the next call, as a
 * microcontroller would receive it).  Everything else the caller computes
 * (the plant; outside the push supervisor, the set point) stays double.
 */
#ifndef SPARKY_CLI_CTRL_PREC_H
#define SPARKY_CLI_CTRL_PREC_H

#include "sparky/ctrl.h"

/** The controller's precision. */
typedef enum ctrl_precision {
  CTRL_PRECISION_DOUBLE = 0, /**< libsparky (the default) */
  CTRL_PRECISION_FLOAT = 1   /**< libsparky_f32, as the microcontroller runs it */
} ctrl_precision;

/** Its name ("double", "float"). */
const char *ctrl_precision_name(ctrl_precision pr);

/** sparky_ctrl_config_init() in pr: in float of m's parameters used
 *  (m->base.p, m->b) rounded, the model built and the constants computed
 *  in float.  Returns its flags (0 when valid). */
uint32_t ctrl_prec_config_init(ctrl_precision pr, sparky_ctrl_config *c, const sparky_full_model *m,
                               const sparky_real K[4], sparky_real rate_Hz);

/** sparky_ctrl_reset() in pr. */
void ctrl_prec_reset(ctrl_precision pr, sparky_ctrl_state *s, const sparky_ctrl_meas *z);

/** sparky_ctrl_set_phase() in pr. */
uint32_t ctrl_prec_set_phase(ctrl_precision pr, sparky_ctrl_state *s, uint32_t phase);

/** sparky_ctrl_step() in pr. */
uint32_t ctrl_prec_step(ctrl_precision pr, const sparky_ctrl_config *c, sparky_ctrl_state *s,
                        const sparky_ctrl_meas *z, const sparky_ctrl_setpoint *sp,
                        sparky_ctrl_output *out);

/** sparky_ctrl_push_plan_init() in pr: in float of p rounded, the lean
 *  band searched in float. */
uint32_t ctrl_prec_push_plan_init(ctrl_precision pr, sparky_ctrl_push_plan *pl,
                                  const sparky_params *p, sparky_real arm_rad);

/** sparky_ctrl_push_reset() in pr. */
void ctrl_prec_push_reset(ctrl_precision pr, const sparky_ctrl_config *c, sparky_ctrl_state *cs,
                          sparky_ctrl_push_state *ps, const sparky_ctrl_meas *z);

/** sparky_ctrl_push_step() in pr (c, cs, ps written back). */
uint32_t ctrl_prec_push_step(ctrl_precision pr, const sparky_ctrl_push_plan *pl,
                             const sparky_params *p, sparky_ctrl_config *c, sparky_ctrl_state *cs,
                             sparky_ctrl_push_state *ps, const sparky_ctrl_meas *z,
                             sparky_ctrl_setpoint *sp, sparky_ctrl_output *out);

#endif
