/* ctrl.c - the balance and push controller (sparky/ctrl.h, docs/model.md
 * section 11).  Fixed cost: every phase's law is computed and the phase
 * selects one with sp_sel. */
#include "sparky/ctrl.h"

#include "fixed.h"

uint32_t sparky_ctrl_plant_linear(const sparky_full_model *m, sparky_ctrl_plant *pl) {
  const sparky_params *p = &m->base.p;
  const sparky_real mr = m->m2r2_kgm, Iphi = m->Iphi_kgm2;
  const sparky_real Kw = SP_R(2.0) * p->m1_kg + p->m2_kg + m->wheel_mass_kg;
  /* the robot's mass matrix is positive definite for a valid set */
  const sparky_real inv_D = SP_R(1.0) / (Kw * Iphi - mr * mr);
  for (int i = 0; i < 4; ++i) {
    for (int j = 0; j < 4; ++j)
      pl->A[i][j] = SP_R(0.0);
    pl->B[i] = SP_R(0.0);
  }
  pl->A[0][1] = SP_R(1.0);
  pl->A[2][3] = SP_R(1.0);
  pl->A[1][2] = -mr * mr * p->g_mps2 * inv_D;
  pl->A[3][2] = Kw * mr * p->g_mps2 * inv_D;
  pl->B[1] = (Iphi / p->r1_m + mr) * inv_D;
  pl->B[3] = -(mr / p->r1_m + Kw) * inv_D;
  return m->flags;
}

uint32_t sparky_ctrl_config_init(sparky_ctrl_config *c, const sparky_full_model *m,
                                 const sparky_real K[4], sparky_real rate_Hz) {
  const sparky_params *p = &m->base.p;
  sparky_ctrl_plant pl;
  const uint32_t flags = sparky_ctrl_plant_linear(m, &pl);
  uint32_t ok = sp_finite(rate_Hz) & sp_pos(rate_Hz) & sp_bounded(rate_Hz, SPARKY_VALUE_MAX);
  for (int i = 0; i < 4; ++i)
    ok &= sp_bounded(K[i], SPARKY_VALUE_MAX);
  c->rate_Hz = sp_sel(ok, rate_Hz, SP_R(1000.0));
  for (int i = 0; i < 4; ++i)
    c->K[i] = sp_sel(ok, K[i], SP_R(0.0));
  const sparky_real Kw = SP_R(2.0) * p->m1_kg + p->m2_kg + m->wheel_mass_kg;
  c->T_max_Nm = p->T_max_Nm;
  c->accel_max_mps2 = SP_R(0.5);
  c->contact_speed_mps = SP_R(0.1);
  c->ff_Nm_per_mps2 = Kw * p->r1_m;
  c->lean_rad_per_mps2 = (m->m2r2_kgm + Kw * p->r1_m) / (m->m2r2_kgm * p->g_mps2);
  c->ff_filter = SP_R(1.0) / (SP_R(1.0) + SP_R(0.2) * c->rate_Hz);
  c->push_gain_Nm_per_mps = sp_abs(c->K[1]);
  c->push_x_gain_Nm_per_m = sp_abs(c->K[0]);
  c->push_lean_rad = SP_R(0.0);
  c->pred_phi_mps2_per_rad = pl.A[1][2];
  c->pred_T_mps2_per_Nm = pl.B[1];
  c->mass_eff_kg = Kw;
  c->accel_filter = SP_R(0.05);
  c->contact_force_N = SP_R(5.0);
  c->contact_samples = 10u;
  c->load_filter = SP_R(1.0) / (SP_R(1.0) + SP_R(0.05) * c->rate_Hz);
  c->load_gain = SP_R(0.0);
  return flags | sp_bit_if(ok ^ 1u, SPARKY_FLAG_PARAMS);
}

void sparky_ctrl_reset(sparky_ctrl_state *s, const sparky_ctrl_meas *z) {
  const uint32_t x_ok = sp_bounded(z->x_m, SPARKY_VALUE_MAX);
  const uint32_t v_ok = sp_bounded(z->v_mps, SPARKY_VALUE_MAX);
  s->phase = SPARKY_CTRL_BALANCE;
  s->x_ref_m = sp_sel(x_ok, z->x_m, SP_R(0.0));
  s->v_ref_mps = SP_R(0.0);
  s->a_ref_mps2 = SP_R(0.0);
  s->v_prev_mps = sp_sel(v_ok, z->v_mps, SP_R(0.0));
  s->accel_err_mps2 = SP_R(0.0);
  s->torque_prev_Nm = SP_R(0.0);
  s->force_est_N = SP_R(0.0);
  s->lean_rad = SP_R(0.0);
  s->above = 0u;
  s->below = 0u;
  s->contact = 0u;
  s->load_Nm = SP_R(0.0);
}

uint32_t sparky_ctrl_set_phase(sparky_ctrl_state *s, uint32_t phase) {
  const uint32_t ok = (uint32_t)(phase < (uint32_t)SPARKY_CTRL_PHASES);
  /* the push's plan starts where the contact stopped the robot: its
   * velocity reference from the last measured velocity, not the approach's */
  const uint32_t enter_push =
      ok & (uint32_t)(phase == SPARKY_CTRL_PUSH) & (uint32_t)(s->phase != SPARKY_CTRL_PUSH);
  s->v_ref_mps = sp_sel(enter_push, s->v_prev_mps, s->v_ref_mps);
  s->a_ref_mps2 = sp_sel(enter_push, SP_R(0.0), s->a_ref_mps2);
  s->phase = sp_usel(ok, phase, s->phase);
  return sp_bit_if(ok ^ 1u, SPARKY_FLAG_INPUT);
}

static sparky_real clamp(sparky_real x, sparky_real lo, sparky_real hi) {
  return sp_min(sp_max(x, lo), hi);
}

/* 1 when every constant of c is usable (ctrl.h's validity). */
static uint32_t config_ok(const sparky_ctrl_config *c) {
  const sparky_real lim = SPARKY_VALUE_MAX;
  uint32_t ok = sp_pos(c->rate_Hz) & sp_bounded(c->rate_Hz, lim) & sp_pos(c->T_max_Nm) &
                sp_bounded(c->T_max_Nm, lim) & sp_pos(c->accel_max_mps2) &
                sp_bounded(c->accel_max_mps2, lim) & sp_pos(c->contact_speed_mps) &
                sp_bounded(c->contact_speed_mps, lim) & sp_pos(c->contact_force_N) &
                sp_bounded(c->contact_force_N, lim) & sp_pos(c->mass_eff_kg) &
                sp_bounded(c->mass_eff_kg, lim) & sp_pos(c->accel_filter) & sp_pos(c->ff_filter) &
                (uint32_t)(c->ff_filter <= SP_R(1.0)) & (uint32_t)(c->accel_filter <= SP_R(1.0)) &
                (uint32_t)(c->contact_samples >= 1u) & sp_pos(c->load_filter) &
                (uint32_t)(c->load_filter <= SP_R(1.0)) & (uint32_t)(c->load_gain >= SP_R(0.0)) &
                (uint32_t)(c->load_gain <= SP_R(1.0));
  /* written out: a loop would be a backward branch on the Cortex-M4F */
  ok &= sp_bounded(c->K[0], lim) & sp_bounded(c->K[1], lim) & sp_bounded(c->K[2], lim) &
        sp_bounded(c->K[3], lim) & sp_bounded(c->ff_Nm_per_mps2, lim) &
        sp_bounded(c->lean_rad_per_mps2, lim) & sp_bounded(c->push_gain_Nm_per_mps, lim) &
        sp_bounded(c->push_x_gain_Nm_per_m, lim) & sp_bounded(c->push_lean_rad, SP_R(1.0)) &
        sp_bounded(c->pred_phi_mps2_per_rad, lim) & sp_bounded(c->pred_T_mps2_per_Nm, lim);
  return ok;
}

/* 1 when the measurements and the set point are usable. */
static uint32_t input_ok(const sparky_ctrl_meas *z, const sparky_ctrl_setpoint *sp) {
  const sparky_real lim = SPARKY_VALUE_MAX;
  return sp_bounded(z->x_m, lim) & sp_bounded(z->v_mps, lim) &
         sp_bounded(z->phi_rad, SPARKY_TRIG_MAX_RAD) & sp_bounded(z->phi_dot_radps, lim) &
         sp_bounded(sp->v_mps, lim) & sp_bounded(sp->v_plan_mps, lim) &
         sp_bounded(sp->T_ff_Nm, lim) & sp_bounded(sp->T_box_Nm, lim) &
         sp_bounded(sp->range.lo_Nm, lim) & sp_bounded(sp->range.hi_Nm, lim);
}

/* The reference's target velocity for the phase. */
static sparky_real target_velocity(const sparky_ctrl_config *c, uint32_t phase,
                                   const sparky_ctrl_setpoint *sp) {
  const sparky_real cs = c->contact_speed_mps;
  sparky_real vt = sp->v_mps;
  vt = sp_sel((uint32_t)(phase == SPARKY_CTRL_APPROACH), clamp(vt, -cs, cs), vt);
  vt = sp_sel((uint32_t)(phase == SPARKY_CTRL_BACK_AWAY), -sp_abs(vt), vt);
  vt = sp_sel((uint32_t)(phase == SPARKY_CTRL_BALANCE) | (uint32_t)(phase == SPARKY_CTRL_RELEASE),
              SP_R(0.0), vt);
  return sp_sel((uint32_t)(phase == SPARKY_CTRL_PUSH), sp->v_plan_mps, vt);
}

/* The new reference (x_ref, v_ref, a_ref) of the sample into ref[0..2]:
 * the velocity ramped at accel_max towards the target, the position its
 * integral (in push the plan's distance), its acceleration filtered
 * (ff_filter) for the lean and the feed-forward. */
static void advance_reference(const sparky_ctrl_config *c, const sparky_ctrl_state *s,
                              uint32_t phase, const sparky_ctrl_meas *z,
                              const sparky_ctrl_setpoint *sp, sparky_real ref[4]) {
  const sparky_real dt = SP_R(1.0) / c->rate_Hz;
  const sparky_real dv_max = c->accel_max_mps2 * dt;
  const sparky_real dv = clamp(target_velocity(c, phase, sp) - s->v_ref_mps, -dv_max, dv_max);
  const sparky_real v = s->v_ref_mps + dv;
  /* leaving the contact the plan is over: the position follows the
   * robot, so that backing away and balance hold where it let go */
  ref[0] = sp_sel((uint32_t)(phase == SPARKY_CTRL_RELEASE), z->x_m, s->x_ref_m + v * dt);
  ref[1] = v;
  ref[2] = s->a_ref_mps2 + c->ff_filter * (dv * c->rate_Hz - s->a_ref_mps2);
}

/* The law's torque before the clamp (docs/model.md 11.5), and the lean
 * into ref[3]: the free robot's of a_ref, in push filtered (ff_filter)
 * towards the plan's. */
static sparky_real command(const sparky_ctrl_config *c, const sparky_ctrl_state *s, uint32_t phase,
                           const sparky_ctrl_meas *z, const sparky_ctrl_setpoint *sp,
                           sparky_real ref[4]) {
  const uint32_t push = (uint32_t)(phase == SPARKY_CTRL_PUSH);
  /* in contact the robot and the box are one mass pushed by the wheels:
   * position and velocity feedback with that plant's sign (not the
   * balance's, which leans first) give the torque the push wants ... */
  const sparky_real T_want = sp->T_ff_Nm + c->load_gain * (s->load_Nm - sp->T_box_Nm) +
                             c->push_x_gain_Nm_per_m * (ref[0] - z->x_m) +
                             c->push_gain_Nm_per_mps * (ref[1] - z->v_mps);
  /* ... which the hand holds only at a lean (the plan's): the pitch
   * feedback as in balance, on that lean, which the hand reaches by
   * sliding down the face (less torque first: the torso falls onto the
   * box) */
  /* leaving the contact the lean returns to the free robot's as smoothly:
   * a step of it would throw the torso back at once */
  const uint32_t release = (uint32_t)(phase == SPARKY_CTRL_RELEASE);
  const sparky_real lean_free = c->lean_rad_per_mps2 * ref[2];
  const sparky_real lean_to = sp_sel(push, c->push_lean_rad, lean_free);
  ref[3] = sp_sel(push | release, s->lean_rad + c->ff_filter * (lean_to - s->lean_rad), lean_free);
  const sparky_real u_pitch = -(c->K[2] * (z->phi_rad - ref[3]) + c->K[3] * z->phi_dot_radps);
  const sparky_real u_bal = -(c->K[0] * (z->x_m - ref[0]) + c->K[1] * (z->v_mps - ref[1]) +
                              c->K[2] * (z->phi_rad - ref[3]) + c->K[3] * z->phi_dot_radps) +
                            c->ff_Nm_per_mps2 * ref[2];
  return sp_sel(push, T_want + u_pitch, u_bal);
}

/* Clamp cmd to the phase's interval into out (torque, lo, hi, limit_bits,
 * flags). */
static void clamp_torque(const sparky_ctrl_config *c, uint32_t push, const sparky_ctrl_setpoint *sp,
                         sparky_real cmd, sparky_ctrl_output *out) {
  const sparky_real T = c->T_max_Nm;
  const uint32_t empty = push & (((sp->range.flags & SPARKY_FLAG_INFEASIBLE) != 0u) |
                                 (uint32_t)(sp->range.lo_Nm > sp->range.hi_Nm));
  const sparky_real rlo = sp_max(sp->range.lo_Nm, -T), rhi = sp_min(sp->range.hi_Nm, T);
  const sparky_real lo = sp_sel(empty, SP_R(0.0), sp_sel(push, rlo, -T));
  const sparky_real hi = sp_sel(empty, SP_R(0.0), sp_sel(push, rhi, T));
  const uint32_t lo_bits =
      sp_usel(push, sp->range.lo_bits, 0u) | sp_bit_if((uint32_t)(lo <= -T), SPARKY_FLAG_TORQUE);
  const uint32_t hi_bits =
      sp_usel(push, sp->range.hi_bits, 0u) | sp_bit_if((uint32_t)(hi >= T), SPARKY_FLAG_TORQUE);
  const uint32_t below = (uint32_t)(cmd < lo), above = (uint32_t)(cmd > hi);
  out->command_Nm = cmd;
  out->lo_Nm = lo;
  out->hi_Nm = hi;
  /* chosen with the flags already computed: as sp_min beside the same
   * compare, gcc made a branch of it */
  out->torque_Nm = sp_sel(below, lo, sp_sel(above, hi, cmd));
  out->limit_bits = sp_usel(below, lo_bits, 0u) | sp_usel(above, hi_bits, 0u);
  out->flags |=
      sp_bit_if(below | above, SPARKY_CTRL_FLAG_CLAMPED) | sp_bit_if(empty, SPARKY_CTRL_FLAG_RANGE);
}

/* The contact estimate of docs/model.md 11.7 and the load estimate of 11.9
 * into n's fields of them (n's phase already the sample's), from s, the
 * measurement and the previous sample's torque. */
static void update_contact(const sparky_ctrl_config *c, const sparky_ctrl_state *s,
                           const sparky_ctrl_meas *z, sparky_ctrl_state *n) {
  const sparky_real a_meas = (z->v_mps - s->v_prev_mps) * c->rate_Hz;
  const sparky_real pred =
      c->pred_phi_mps2_per_rad * z->phi_rad + c->pred_T_mps2_per_Nm * s->torque_prev_Nm;
  /* the residual is filtered, not the measurement alone: a filtered
   * measurement against an unfiltered prediction lags it in every
   * transient of the free robot's own torque, and reads as a force */
  const sparky_real err =
      s->accel_err_mps2 + c->accel_filter * ((pred - a_meas) - s->accel_err_mps2);
  const sparky_real F = c->mass_eff_kg * err;
  const uint32_t above = (uint32_t)(F > c->contact_force_N);
  const uint32_t below = (uint32_t)(F < SP_R(0.5) * c->contact_force_N);
  const uint32_t cap = 0x7fffffffu;
  n->above = sp_usel(above, s->above + (uint32_t)(s->above < cap), 0u);
  n->below = sp_usel(below, s->below + (uint32_t)(s->below < cap), 0u);
  const uint32_t on = (uint32_t)(n->above >= c->contact_samples);
  const uint32_t off = (uint32_t)(n->below >= c->contact_samples);
  n->contact = sp_usel(s->contact & 1u, off ^ 1u, on);
  n->v_prev_mps = z->v_mps;
  n->accel_err_mps2 = err;
  n->force_est_N = F;
  /* the load (docs/model.md 11.9): in push the hand holds the pitch, so
   * the x row alone says what the box takes of the torque applied; the
   * free robot's model of the contact estimate does not hold there */
  const sparky_real load_max = SP_R(2.0) * c->T_max_Nm;
  const sparky_real raw =
      clamp(s->torque_prev_Nm - c->ff_Nm_per_mps2 * a_meas, -load_max, load_max);
  const sparky_real in_push = s->load_Nm + c->load_filter * (raw - s->load_Nm);
  n->load_Nm = sp_sel((uint32_t)(n->phase == SPARKY_CTRL_PUSH), in_push,
                      clamp(c->ff_Nm_per_mps2 * err, -load_max, load_max));
}

/* *s = ok ? *n : *s, field by field. */
static void commit_state(uint32_t ok, const sparky_ctrl_state *n, sparky_ctrl_state *s) {
  s->x_ref_m = sp_sel(ok, n->x_ref_m, s->x_ref_m);
  s->v_ref_mps = sp_sel(ok, n->v_ref_mps, s->v_ref_mps);
  s->a_ref_mps2 = sp_sel(ok, n->a_ref_mps2, s->a_ref_mps2);
  s->v_prev_mps = sp_sel(ok, n->v_prev_mps, s->v_prev_mps);
  s->accel_err_mps2 = sp_sel(ok, n->accel_err_mps2, s->accel_err_mps2);
  s->torque_prev_Nm = sp_sel(ok, n->torque_prev_Nm, s->torque_prev_Nm);
  s->force_est_N = sp_sel(ok, n->force_est_N, s->force_est_N);
  s->lean_rad = sp_sel(ok, n->lean_rad, s->lean_rad);
  s->above = sp_usel(ok, n->above, s->above);
  s->below = sp_usel(ok, n->below, s->below);
  s->contact = sp_usel(ok, n->contact, s->contact);
  s->load_Nm = sp_sel(ok, n->load_Nm, s->load_Nm);
  s->phase = sp_usel(ok, n->phase, s->phase);
}

uint32_t sparky_ctrl_step(const sparky_ctrl_config *c, sparky_ctrl_state *s,
                          const sparky_ctrl_meas *z, const sparky_ctrl_setpoint *sp,
                          sparky_ctrl_output *out) {
  const uint32_t cfg = config_ok(c), in = input_ok(z, sp);
  const uint32_t phase_ok = (uint32_t)(s->phase < (uint32_t)SPARKY_CTRL_PHASES);
  const uint32_t ok = cfg & in & phase_ok;
  const uint32_t phase = sp_usel(phase_ok, s->phase, SPARKY_CTRL_BALANCE);
  out->flags =
      sp_bit_if(cfg ^ 1u, SPARKY_FLAG_PARAMS) | sp_bit_if((in & phase_ok) ^ 1u, SPARKY_FLAG_INPUT);
  sparky_real ref[4];
  advance_reference(c, s, phase, z, sp, ref);
  const sparky_real cmd = command(c, s, phase, z, sp, ref);
  /* in contact (push, release) the set point's feasible range clamps */
  clamp_torque(c, (uint32_t)(phase == SPARKY_CTRL_PUSH) | (uint32_t)(phase == SPARKY_CTRL_RELEASE),
               sp, cmd, out);
  sparky_ctrl_state n; /* every field is written below: a copy of *s would be a memcpy call */
  n.phase = phase;
  n.x_ref_m = ref[0];
  n.v_ref_mps = ref[1];
  n.a_ref_mps2 = ref[2];
  n.lean_rad = ref[3];
  update_contact(c, s, z, &n);
  /* a bad sample applies no torque and leaves the memory as it was */
  out->torque_Nm = sp_sel(ok, out->torque_Nm, SP_R(0.0));
  out->command_Nm = sp_sel(ok, out->command_Nm, SP_R(0.0));
  out->lo_Nm = sp_sel(ok, out->lo_Nm, SP_R(0.0));
  out->hi_Nm = sp_sel(ok, out->hi_Nm, SP_R(0.0));
  out->limit_bits = sp_usel(ok, out->limit_bits, 0u);
  n.torque_prev_Nm = out->torque_Nm;
  commit_state(ok, &n, s);
  out->contact = s->contact;
  out->force_est_N = s->force_est_N;
  out->load_Nm = s->load_Nm;
  return out->flags;
}
