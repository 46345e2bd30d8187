/* ctrl_prec.c - the controller in either precision (ctrl_prec.h). */
#include "ctrl_prec.h"

#define CTRL_F32_CONVERT
#include "ctrl_f32.h"

const char *ctrl_precision_name(ctrl_precision pr) {
  return pr == CTRL_PRECISION_FLOAT ? "float" : "double";
}

uint32_t ctrl_prec_config_init(ctrl_precision pr, sparky_ctrl_config *c, const sparky_full_model *m,
                               const sparky_real K[4], sparky_real rate_Hz) {
  if (pr != CTRL_PRECISION_FLOAT)
    return sparky_ctrl_config_init(c, m, K, rate_Hz);
  ctrl_f32_params p;
  ctrl_f32_body b;
  ctrl_f32_config cf;
  ctrl_f32_from_lib_params(&m->base.p, &p);
  ctrl_f32_from_lib_body(&m->b, &b);
  const double Kd[4] = {K[0], K[1], K[2], K[3]};
  const uint32_t flags = ctrl_f32_config_init(&p, &b, Kd, rate_Hz, &cf);
  ctrl_f32_to_lib_config(&cf, c);
  return flags;
}

void ctrl_prec_reset(ctrl_precision pr, sparky_ctrl_state *s, const sparky_ctrl_meas *z) {
  if (pr != CTRL_PRECISION_FLOAT) {
    sparky_ctrl_reset(s, z);
    return;
  }
  ctrl_f32_state sf;
  ctrl_f32_meas zf;
  ctrl_f32_from_lib_state(s, &sf);
  ctrl_f32_from_lib_meas(z, &zf);
  ctrl_f32_reset(&sf, &zf);
  ctrl_f32_to_lib_state(&sf, s);
}

uint32_t ctrl_prec_set_phase(ctrl_precision pr, sparky_ctrl_state *s, uint32_t phase) {
  if (pr != CTRL_PRECISION_FLOAT)
    return sparky_ctrl_set_phase(s, phase);
  ctrl_f32_state sf;
  ctrl_f32_from_lib_state(s, &sf);
  const uint32_t flags = ctrl_f32_set_phase(&sf, phase);
  ctrl_f32_to_lib_state(&sf, s);
  return flags;
}

uint32_t ctrl_prec_step(ctrl_precision pr, const sparky_ctrl_config *c, sparky_ctrl_state *s,
                        const sparky_ctrl_meas *z, const sparky_ctrl_setpoint *sp,
                        sparky_ctrl_output *out) {
  if (pr != CTRL_PRECISION_FLOAT)
    return sparky_ctrl_step(c, s, z, sp, out);
  ctrl_f32_config cf;
  ctrl_f32_state sf;
  ctrl_f32_meas zf;
  ctrl_f32_setpoint spf;
  ctrl_f32_output of;
  ctrl_f32_from_lib_config(c, &cf);
  ctrl_f32_from_lib_state(s, &sf);
  ctrl_f32_from_lib_meas(z, &zf);
  ctrl_f32_from_lib_setpoint(sp, &spf);
  const uint32_t flags = ctrl_f32_step(&cf, &sf, &zf, &spf, &of);
  ctrl_f32_to_lib_state(&sf, s);
  ctrl_f32_to_lib_output(&of, out);
  return flags;
}

uint32_t ctrl_prec_push_plan_init(ctrl_precision pr, sparky_ctrl_push_plan *pl,
                                  const sparky_params *p, sparky_real arm_rad) {
  if (pr != CTRL_PRECISION_FLOAT)
    return sparky_ctrl_push_plan_init(pl, p, arm_rad);
  ctrl_f32_params pf;
  ctrl_f32_push_plan plf;
  ctrl_f32_from_lib_params(p, &pf);
  const uint32_t flags = ctrl_f32_push_plan_init(&plf, &pf, arm_rad);
  ctrl_f32_to_lib_push_plan(&plf, pl);
  return flags;
}

void ctrl_prec_push_reset(ctrl_precision pr, const sparky_ctrl_config *c, sparky_ctrl_state *cs,
                          sparky_ctrl_push_state *ps, const sparky_ctrl_meas *z) {
  if (pr != CTRL_PRECISION_FLOAT) {
    sparky_ctrl_push_reset(c, cs, ps, z);
    return;
  }
  ctrl_f32_config cf;
  ctrl_f32_state sf;
  ctrl_f32_push_state psf;
  ctrl_f32_meas zf;
  ctrl_f32_from_lib_config(c, &cf);
  ctrl_f32_from_lib_state(cs, &sf);
  ctrl_f32_from_lib_push_state(ps, &psf);
  ctrl_f32_from_lib_meas(z, &zf);
  ctrl_f32_push_reset(&cf, &sf, &psf, &zf);
  ctrl_f32_to_lib_state(&sf, cs);
  ctrl_f32_to_lib_push_state(&psf, ps);
}

/* the library's eight parameters and the precision */
// NOLINTNEXTLINE(readability-function-size)
uint32_t ctrl_prec_push_step(ctrl_precision pr, const sparky_ctrl_push_plan *pl,
                             const sparky_params *p, sparky_ctrl_config *c, sparky_ctrl_state *cs,
                             sparky_ctrl_push_state *ps, const sparky_ctrl_meas *z,
                             sparky_ctrl_setpoint *sp, sparky_ctrl_output *out) {
  if (pr != CTRL_PRECISION_FLOAT)
    return sparky_ctrl_push_step(pl, p, c, cs, ps, z, sp, out);
  ctrl_f32_push_plan plf;
  ctrl_f32_params pf;
  ctrl_f32_config cf;
  ctrl_f32_state sf;
  ctrl_f32_push_state psf;
  ctrl_f32_meas zf;
  ctrl_f32_setpoint spf;
  ctrl_f32_output of;
  ctrl_f32_from_lib_push_plan(pl, &plf);
  ctrl_f32_from_lib_params(p, &pf);
  ctrl_f32_from_lib_config(c, &cf);
  ctrl_f32_from_lib_state(cs, &sf);
  ctrl_f32_from_lib_push_state(ps, &psf);
  ctrl_f32_from_lib_meas(z, &zf);
  const uint32_t flags = ctrl_f32_push_step(&plf, &pf, &cf, &sf, &psf, &zf, &spf, &of);
  ctrl_f32_to_lib_config(&cf, c);
  ctrl_f32_to_lib_state(&sf, cs);
  ctrl_f32_to_lib_push_state(&psf, ps);
  ctrl_f32_to_lib_setpoint(&spf, sp);
  ctrl_f32_to_lib_output(&of, out);
  return flags;
}
