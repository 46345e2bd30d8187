/* ctrl_f32.c - the float controller behind precision-neutral types
 * (ctrl_f32.h).  This file alone is compiled as float: it calls
 * libsparky_f32 (sparky_f32_*), whose symbols are its own (the float build
 * renames every one; check-lib-symbols), so the CLI links both libraries. */
#ifndef SPARKY_SINGLE
#define SPARKY_SINGLE
#endif
#define CTRL_F32_CONVERT
#include "ctrl_f32.h"

#include "sparky/ctrl.h"
#include "sparky/full.h"

uint32_t ctrl_f32_config_init(const ctrl_f32_params *p, const ctrl_f32_body *b, const double K[4],
                              double rate_Hz, ctrl_f32_config *c) {
  sparky_params pf;
  sparky_body_params bf;
  ctrl_f32_to_lib_params(p, &pf);
  ctrl_f32_to_lib_body(b, &bf);
  sparky_full_model m;
  const uint32_t mflags = sparky_full_model_init(&m, &pf, &bf);
  const sparky_real Kf[4] = {(sparky_real)K[0], (sparky_real)K[1], (sparky_real)K[2],
                             (sparky_real)K[3]};
  sparky_ctrl_config cf;
  const uint32_t cflags = sparky_ctrl_config_init(&cf, &m, Kf, (sparky_real)rate_Hz);
  ctrl_f32_from_lib_config(&cf, c);
  return mflags | cflags;
}

void ctrl_f32_reset(ctrl_f32_state *s, const ctrl_f32_meas *z) {
  sparky_ctrl_state sf;
  sparky_ctrl_meas zf;
  ctrl_f32_to_lib_state(s, &sf);
  ctrl_f32_to_lib_meas(z, &zf);
  sparky_ctrl_reset(&sf, &zf);
  ctrl_f32_from_lib_state(&sf, s);
}

uint32_t ctrl_f32_set_phase(ctrl_f32_state *s, uint32_t phase) {
  sparky_ctrl_state sf;
  ctrl_f32_to_lib_state(s, &sf);
  const uint32_t flags = sparky_ctrl_set_phase(&sf, phase);
  ctrl_f32_from_lib_state(&sf, s);
  return flags;
}

uint32_t ctrl_f32_step(const ctrl_f32_config *c, ctrl_f32_state *s, const ctrl_f32_meas *z,
                       const ctrl_f32_setpoint *sp, ctrl_f32_output *out) {
  sparky_ctrl_config cf;
  sparky_ctrl_state sf;
  sparky_ctrl_meas zf;
  sparky_ctrl_setpoint spf;
  sparky_ctrl_output of;
  ctrl_f32_to_lib_config(c, &cf);
  ctrl_f32_to_lib_state(s, &sf);
  ctrl_f32_to_lib_meas(z, &zf);
  ctrl_f32_to_lib_setpoint(sp, &spf);
  const uint32_t flags = sparky_ctrl_step(&cf, &sf, &zf, &spf, &of);
  ctrl_f32_from_lib_state(&sf, s);
  ctrl_f32_from_lib_output(&of, out);
  return flags;
}

uint32_t ctrl_f32_push_plan_init(ctrl_f32_push_plan *pl, const ctrl_f32_params *p, double arm_rad) {
  sparky_params pf;
  sparky_ctrl_push_plan plf;
  ctrl_f32_to_lib_params(p, &pf);
  const uint32_t flags = sparky_ctrl_push_plan_init(&plf, &pf, (sparky_real)arm_rad);
  ctrl_f32_from_lib_push_plan(&plf, pl);
  return flags;
}

void ctrl_f32_push_reset(const ctrl_f32_config *c, ctrl_f32_state *cs, ctrl_f32_push_state *ps,
                         const ctrl_f32_meas *z) {
  sparky_ctrl_config cf;
  sparky_ctrl_state sf;
  sparky_ctrl_push_state psf;
  sparky_ctrl_meas zf;
  ctrl_f32_to_lib_config(c, &cf);
  ctrl_f32_to_lib_state(cs, &sf);
  ctrl_f32_to_lib_push_state(ps, &psf);
  ctrl_f32_to_lib_meas(z, &zf);
  sparky_ctrl_push_reset(&cf, &sf, &psf, &zf);
  ctrl_f32_from_lib_state(&sf, cs);
  ctrl_f32_from_lib_push_state(&psf, ps);
}

uint32_t ctrl_f32_push_step(const ctrl_f32_push_plan *pl, const ctrl_f32_params *p,
                            ctrl_f32_config *c, ctrl_f32_state *cs, ctrl_f32_push_state *ps,
                            const ctrl_f32_meas *z, ctrl_f32_setpoint *sp, ctrl_f32_output *out) {
  sparky_ctrl_push_plan plf;
  sparky_params pf;
  sparky_ctrl_config cf;
  sparky_ctrl_state sf;
  sparky_ctrl_push_state psf;
  sparky_ctrl_meas zf;
  sparky_ctrl_setpoint spf;
  sparky_ctrl_output of;
  ctrl_f32_to_lib_push_plan(pl, &plf);
  ctrl_f32_to_lib_params(p, &pf);
  ctrl_f32_to_lib_config(c, &cf);
  ctrl_f32_to_lib_state(cs, &sf);
  ctrl_f32_to_lib_push_state(ps, &psf);
  ctrl_f32_to_lib_meas(z, &zf);
  const uint32_t flags = sparky_ctrl_push_step(&plf, &pf, &cf, &sf, &psf, &zf, &spf, &of);
  ctrl_f32_from_lib_config(&cf, c);
  ctrl_f32_from_lib_state(&sf, cs);
  ctrl_f32_from_lib_push_state(&psf, ps);
  ctrl_f32_from_lib_setpoint(&spf, sp);
  ctrl_f32_from_lib_output(&of, out);
  return flags;
}
