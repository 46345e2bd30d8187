/* push.c - the push scenario's supervisor around the controller
 * (sparky/ctrl.h, docs/model.md 11.9).  Fixed cost: every phase's change,
 * the governor, every set point and the load estimate are computed each
 * sample and the phase selects with sp_sel. */
#include <math.h>

#include "sparky/ctrl.h"

#include "fixed.h"

#if defined(SPARKY_SINGLE)
#define sp_sqrt sqrtf
#else
#define sp_sqrt sqrt
#endif

/* A stage of the step in its own frame: each within the library's stack
 * budget per function on the microcontroller. */
#define PUSH_STAGE __attribute__((noinline)) static

/* The lean band's grid (sparky_ctrl_push_plan_lean). */
#define LEAN_STEP_RAD SP_R(0.002)
#define LEAN_MAX_RAD SP_R(0.8)

uint32_t sparky_ctrl_push_plan_init(sparky_ctrl_push_plan *pl, const sparky_params *p,
                                    sparky_real arm_rad) {
  pl->distance_m = SP_R(1.0);
  pl->release_m = SP_R(0.02);
  pl->peak_mps = SP_R(0.5);
  pl->accel_mps2 = SP_R(0.25);
  pl->approach_mps = SP_R(0.1);
  pl->back_m = SP_R(0.2);
  pl->back_mps = SP_R(0.1);
  pl->back_accel_mps2 = SP_R(0.05);
  pl->arm_rad = arm_rad;
  pl->lean_bias = SP_R(0.1);
  pl->lean_in_max_s = SP_R(3.0);
  pl->lean_in_fraction = SP_R(0.9);
  pl->lean_reached = SP_R(0.25);
  pl->mass_spread = SP_R(0.5);
  pl->est_min_mps = SP_R(0.05);
  pl->abort_rad = SP_R(0.05);
  pl->release_max_s = SP_R(2.0);
  pl->release_fraction = SP_R(1.5);
  pl->gov_fraction = SP_R(0.9);
  pl->gov_rate_per_s = SP_R(2.0);
  pl->gov_min = SP_R(0.05);
  pl->lean_lo_rad = SP_R(0.0);
  pl->lean_hi_rad = SP_R(0.0);
  pl->lean_ok = 0u;
  return sparky_ctrl_push_plan_lean(pl, p);
}

/* The pose of the pitch phi with the arm held. */
static sparky_input pose(const sparky_ctrl_push_plan *pl, sparky_real phi) {
  const sparky_input in = {phi + pl->arm_rad, phi, SP_R(0.0)};
  return in;
}

/* The plan's feed-forward at the pitch phi and the acceleration a (the
 * torque of sparky_inverse into *T_Nm) and the forward solution there. */
static void inverse_at(const sparky_ctrl_push_plan *pl, const sparky_params *p, sparky_real phi,
                       sparky_real a, sparky_real *T_Nm, sparky_state *st) {
  sparky_input in = pose(pl, phi);
  sparky_real T = SP_R(0.0);
  (void)sparky_inverse(p, &in, SPARKY_DIR_FORWARD, a, &T);
  in.torque_Nm = T;
  (void)sparky_forward(p, &in, SPARKY_DIR_FORWARD, SPARKY_MODE_PUSH, st);
  *T_Nm = T;
}

/* The least cone margin (N) of the plan's accelerations (accelerating,
 * cruising, braking) at the pitch phi. */
static sparky_real plan_margin(const sparky_ctrl_push_plan *pl, const sparky_params *p,
                               sparky_real phi) {
  sparky_real T;
  sparky_state st;
  inverse_at(pl, p, phi, pl->accel_mps2, &T, &st);
  const sparky_real up = st.margins.contact_dir_N;
  inverse_at(pl, p, phi, SP_R(0.0), &T, &st);
  const sparky_real cruise = st.margins.contact_dir_N;
  inverse_at(pl, p, phi, -pl->accel_mps2, &T, &st);
  return sp_min(up, sp_min(cruise, st.margins.contact_dir_N));
}

/* 1 when every field of pl is usable (ctrl.h's validity). */
static uint32_t plan_ok(const sparky_ctrl_push_plan *pl) {
  const sparky_real lim = SPARKY_VALUE_MAX, one = SP_R(1.0);
  const sparky_real plan_m = pl->distance_m - pl->release_m;
  uint32_t ok = sp_bounded(pl->distance_m, lim) & sp_bounded(pl->release_m, lim) &
                (uint32_t)(pl->release_m >= SP_R(0.0)) & (uint32_t)(plan_m > SP_R(0.0)) &
                sp_pos(pl->peak_mps) & sp_bounded(pl->peak_mps, lim) & sp_pos(pl->accel_mps2) &
                sp_bounded(pl->accel_mps2, lim) & sp_pos(pl->approach_mps) &
                sp_bounded(pl->approach_mps, lim) & sp_pos(pl->back_m) &
                sp_bounded(pl->back_m, lim) & sp_pos(pl->back_mps) & sp_bounded(pl->back_mps, lim) &
                sp_pos(pl->back_accel_mps2) & sp_bounded(pl->back_accel_mps2, lim) &
                sp_bounded(pl->arm_rad, SPARKY_TRIG_MAX_RAD) & sp_pos(pl->lean_in_max_s) &
                sp_bounded(pl->lean_in_max_s, lim) & sp_pos(pl->release_max_s) &
                sp_bounded(pl->release_max_s, lim) & sp_pos(pl->gov_rate_per_s) &
                sp_bounded(pl->gov_rate_per_s, lim);
  ok &= (uint32_t)(pl->lean_bias >= SP_R(0.0)) & (uint32_t)(pl->lean_bias <= one) &
        (uint32_t)(pl->lean_in_fraction >= SP_R(0.0)) & (uint32_t)(pl->lean_in_fraction <= one) &
        (uint32_t)(pl->lean_reached >= SP_R(0.0)) & (uint32_t)(pl->lean_reached <= one) &
        (uint32_t)(pl->mass_spread >= SP_R(0.0)) & (uint32_t)(pl->mass_spread < one) &
        (uint32_t)(pl->est_min_mps >= SP_R(0.0)) & sp_bounded(pl->est_min_mps, lim) &
        sp_pos(pl->abort_rad) & sp_bounded(pl->abort_rad, lim) &
        (uint32_t)(pl->release_fraction >= one) & sp_bounded(pl->release_fraction, lim) &
        sp_pos(pl->gov_fraction) & (uint32_t)(pl->gov_fraction <= one) & sp_pos(pl->gov_min) &
        (uint32_t)(pl->gov_min <= one) & (uint32_t)(pl->lean_lo_rad >= SP_R(0.0)) &
        (uint32_t)(pl->lean_lo_rad <= pl->lean_hi_rad) & (uint32_t)(pl->lean_hi_rad <= one);
  return ok;
}

uint32_t sparky_ctrl_push_plan_lean(sparky_ctrl_push_plan *pl, const sparky_params *p) {
  pl->lean_lo_rad = SP_R(0.0);
  pl->lean_hi_rad = SP_R(0.0);
  pl->lean_ok = 0u;
  if (!plan_ok(pl) || !sp_params_ok(p))
    return SPARKY_FLAG_PARAMS;
  int first = -1, last = -1, best = 0;
  sparky_real best_m = -(sparky_real)SPARKY_VALUE_MAX;
  const int n = (int)(LEAN_MAX_RAD / LEAN_STEP_RAD + SP_R(0.5));
  for (int k = 0; k <= n; ++k) {
    const sparky_real m = plan_margin(pl, p, (sparky_real)k * LEAN_STEP_RAD);
    if (m > best_m) {
      best_m = m;
      best = k;
    }
    if (m >= SP_R(0.0) && first < 0)
      first = last = k;
    else if (m >= SP_R(0.0) && last == k - 1) /* the first band only */
      last = k;
  }
  if (first < 0)
    first = last = best;
  pl->lean_lo_rad = (sparky_real)first * LEAN_STEP_RAD;
  pl->lean_hi_rad = (sparky_real)last * LEAN_STEP_RAD;
  pl->lean_ok = (uint32_t)(best_m >= SP_R(0.0));
  return 0u;
}

void sparky_ctrl_push_reset(const sparky_ctrl_config *c, sparky_ctrl_state *cs,
                            sparky_ctrl_push_state *ps, const sparky_ctrl_meas *z) {
  sparky_ctrl_reset(cs, z);
  (void)sparky_ctrl_set_phase(cs, SPARKY_CTRL_APPROACH);
  ps->samples = 0u;
  ps->accel_max_mps2 = c->accel_max_mps2;
  ps->t_push_s = SP_R(0.0);
  ps->phi_contact_rad = SP_R(0.0);
  ps->t_plan_s = SP_R(0.0);
  ps->t_release_s = SP_R(0.0);
  ps->t_back_s = SP_R(0.0);
  ps->t_balance_s = SP_R(0.0);
  ps->phi_plan_rad = SP_R(0.0);
  ps->x_plan0_m = SP_R(0.0);
  ps->x_back_m = SP_R(0.0);
  ps->plan_end_err_m = SP_R(0.0);
  ps->tau_s = SP_R(0.0);
  ps->rate = SP_R(1.0);
  ps->rate_min = SP_R(1.0);
  ps->v_plan_mps = SP_R(0.0);
  ps->a_plan_mps2 = SP_R(0.0);
  ps->v_prev_mps = cs->v_prev_mps; /* the reset's: finite */
  ps->a_filt_mps2 = SP_R(0.0);
  ps->rho = SP_R(1.0);
  ps->est_on = 0u;
  ps->back_given = 0u;
  ps->aborted = 0u;
  ps->release_timeout = 0u;
}

/* The sample's new memory: the supervisor's (n), the controller's
 * constants it sets and the next phase; committed only for a good sample. */
typedef struct push_next {
  sparky_ctrl_push_state n;
  sparky_real lean_rad, load_gain, accel_max_mps2, x_ref_m;
  uint32_t phase;
} push_next;

/* The plan's duration (s). */
static sparky_real plan_s(const sparky_ctrl_push_plan *pl) {
  return pl->peak_mps / pl->accel_mps2 + (pl->distance_m - pl->release_m) / pl->peak_mps;
}

/* The phase changes at t (docs/model.md 11.9) into x from what the robot
 * measures (the contact cs detected) and the plan's clock. */
PUSH_STAGE void next_phase(const sparky_ctrl_push_plan *pl, const sparky_ctrl_state *cs,
                           const sparky_ctrl_push_state *ps, const sparky_ctrl_meas *z,
                           sparky_real t, push_next *x) {
  sparky_ctrl_push_state *n = &x->n;
  const uint32_t ph = cs->phase, planned = (uint32_t)(ps->t_plan_s > SP_R(0.0));
  const uint32_t in_push = (uint32_t)(ph == SPARKY_CTRL_PUSH);
  const sparky_real lo = pl->lean_lo_rad, hi = pl->lean_hi_rad;
  const uint32_t contact = (uint32_t)(ph == SPARKY_CTRL_APPROACH) & (uint32_t)(cs->contact != 0u);
  const uint32_t plan = in_push & (planned ^ 1u) &
                        ((uint32_t)(z->phi_rad >= lo + pl->lean_reached * (ps->phi_plan_rad - lo)) |
                         (uint32_t)(t - ps->t_push_s >= pl->lean_in_max_s));
  const uint32_t release = in_push & planned &
                           ((uint32_t)(ps->tau_s >= plan_s(pl)) |
                            (uint32_t)(sp_abs(z->phi_rad - ps->phi_plan_rad) > pl->abort_rad));
  const uint32_t back =
      (uint32_t)(ph == SPARKY_CTRL_RELEASE) &
      ((uint32_t)(cs->contact == 0u) | (uint32_t)(t - ps->t_release_s >= pl->release_max_s));
  const uint32_t balance =
      (uint32_t)(ph == SPARKY_CTRL_BACK_AWAY) & (uint32_t)(z->x_m <= ps->x_back_m - pl->back_m);
  x->phase = sp_usel(contact, SPARKY_CTRL_PUSH, ph);
  x->phase = sp_usel(release, SPARKY_CTRL_RELEASE, x->phase);
  x->phase = sp_usel(back, SPARKY_CTRL_BACK_AWAY, x->phase);
  x->phase = sp_usel(balance, SPARKY_CTRL_BALANCE, x->phase);
  /* contact: the lean-in presses at rest, no plan to correct yet */
  n->t_push_s = sp_sel(contact, t, ps->t_push_s);
  n->phi_contact_rad = sp_sel(contact, z->phi_rad, ps->phi_contact_rad);
  const sparky_real lean_band = lo + pl->lean_bias * (hi - lo);
  /* the plan leans as the torso stands now, inside the cone's band */
  const sparky_real lean_now = sp_min(sp_max(z->phi_rad, lo), hi);
  n->phi_plan_rad = sp_sel(contact, lean_band, sp_sel(plan, lean_now, ps->phi_plan_rad));
  x->lean_rad = n->phi_plan_rad;
  x->load_gain = sp_sel(contact, SP_R(0.0), sp_sel(plan, SP_R(1.0), x->load_gain));
  n->t_plan_s = sp_sel(plan, t, ps->t_plan_s);
  n->tau_s = sp_sel(plan, SP_R(0.0), ps->tau_s);
  n->rate = sp_sel(plan, SP_R(1.0), ps->rate);
  n->rate_min = sp_sel(plan, SP_R(1.0), ps->rate_min);
  /* the plan's distance from where the lean-in left the robot */
  x->x_ref_m = sp_sel(plan, z->x_m, x->x_ref_m);
  n->x_plan0_m = sp_sel(plan, z->x_m, ps->x_plan0_m);
  n->t_release_s = sp_sel(release, t, ps->t_release_s);
  n->aborted = sp_usel(release, (uint32_t)(ps->tau_s < plan_s(pl)), ps->aborted);
  n->plan_end_err_m = sp_sel(release, (pl->distance_m - pl->release_m) - (z->x_m - ps->x_plan0_m),
                             ps->plan_end_err_m);
  /* backing away gently: a balancing robot starts backward by rolling
   * forward first, and the hand has just left the face */
  n->release_timeout = sp_usel(back, (uint32_t)(cs->contact != 0u), ps->release_timeout);
  n->x_back_m = sp_sel(back, z->x_m, ps->x_back_m);
  n->t_back_s = sp_sel(back, t, ps->t_back_s);
  n->back_given = sp_usel(back, 1u, ps->back_given);
  /* away from the box: the usual ramp */
  x->accel_max_mps2 =
      sp_sel(back, pl->back_accel_mps2, sp_sel(balance, ps->accel_max_mps2, x->accel_max_mps2));
  n->t_balance_s = sp_sel(balance, t, ps->t_balance_s);
}

/* The plan at tau from its start: its velocity into *v and acceleration
 * into *a (a trapezoid at accel_mps2 up to peak_mps, as long at the peak
 * as the distance needs). */
static void plan_at(const sparky_ctrl_push_plan *pl, sparky_real tau, sparky_real *v,
                    sparky_real *a) {
  const sparky_real tr = pl->peak_mps / pl->accel_mps2;
  const sparky_real tc = (pl->distance_m - pl->release_m) / pl->peak_mps - tr; /* the cruise */
  const uint32_t on = (uint32_t)(tau >= SP_R(0.0)) & (uint32_t)(tau < SP_R(2.0) * tr + tc);
  const uint32_t up = on & (uint32_t)(tau < tr);
  const uint32_t cruise = on & (up ^ 1u) & (uint32_t)(tau < tr + tc);
  const uint32_t down = on & (up ^ 1u) & (cruise ^ 1u);
  const sparky_real v_down = pl->peak_mps - pl->accel_mps2 * (tau - tr - tc);
  *v = sp_sel(up, pl->accel_mps2 * tau,
              sp_sel(cruise, pl->peak_mps, sp_sel(down, v_down, SP_R(0.0))));
  *a = sp_sel(up, pl->accel_mps2, sp_sel(down, -pl->accel_mps2, SP_R(0.0)));
}

/* The box the limiter uses: p with its mass scaled by rho when use is 1
 * (field by field: a structure copy would be a memcpy call). */
PUSH_STAGE void box_of(const sparky_params *p, uint32_t use, sparky_real rho, sparky_params *o) {
  o->m1_kg = p->m1_kg;
  o->m2_kg = p->m2_kg;
  o->M_kg = sp_sel(use, rho * p->M_kg, p->M_kg);
  o->r1_m = p->r1_m;
  o->r2_m = p->r2_m;
  o->l2_m = p->l2_m;
  o->mu3 = p->mu3;
  o->g_mps2 = p->g_mps2;
  o->e_x_m = p->e_x_m;
  o->e_y_m = p->e_y_m;
  o->l_L_m = p->l_L_m;
  o->mu_w = p->mu_w;
  o->mu_L = p->mu_L;
  o->T_max_Nm = p->T_max_Nm;
  o->eq6_inertia = p->eq6_inertia;
}

/* The reference governor's step (docs/model.md 11.9) into x->n: the
 * plan's clock rate so that the governed plan's acceleration stays within
 * gov_fraction of the envelope at the pose now of the box lim, then the
 * clock, the governed velocity and acceleration; active in push once the
 * plan began (else the memory as it was).  A plan the range allows runs at
 * rate 1, unchanged. */
PUSH_STAGE void govern(const sparky_ctrl_push_plan *pl, const sparky_params *lim,
                       sparky_real rate_Hz, const sparky_ctrl_meas *z, push_next *x) {
  sparky_ctrl_push_state *n = &x->n;
  const uint32_t on =
      (uint32_t)(x->phase == SPARKY_CTRL_PUSH) & (uint32_t)(n->t_plan_s > SP_R(0.0));
  const sparky_real dt = SP_R(1.0) / rate_Hz;
  const sparky_input now = pose(pl, z->phi_rad);
  sparky_envelope_result env;
  const uint32_t f = sparky_envelope(lim, &now, SPARKY_DIR_FORWARD, SPARKY_MODE_PUSH, &env);
  const uint32_t bad = (uint32_t)((f & (SPARKY_FLAGS_INVALID | SPARKY_FLAG_INFEASIBLE)) != 0u);
  /* the maxima with a constant written as selects: as sp_max, gcc made
   * branches of them on x86-64 */
  const sparky_real a_pos = sp_sel(sp_gt(env.a_mps2, SP_R(0.0)), env.a_mps2, SP_R(0.0));
  const sparky_real a_ok = sp_sel(bad, SP_R(0.0), pl->gov_fraction * a_pos);
  sparky_real V, A;
  plan_at(pl, n->tau_s, &V, &A);
  const uint32_t accel = (uint32_t)(A > SP_R(0.0));
  const sparky_real target =
      sp_sel(accel, sp_min(SP_R(1.0), sp_sqrt(a_ok / sp_sel(accel, A, SP_R(1.0)))), SP_R(1.0));
  /* rising, the clock's own acceleration V s' counts against a_ok */
  const sparky_real rate = n->rate;
  const sparky_real room = a_ok - rate * rate * A;
  const sparky_real up = sp_sel(sp_gt(SP_R(0.0), room), SP_R(0.0), room) /
                         sp_sel(sp_gt(V, SP_R(0.05)), V, SP_R(0.05)) * dt;
  const sparky_real down = pl->gov_rate_per_s * dt;
  const sparky_real r = sp_max(pl->gov_min, rate + sp_min(sp_max(target - rate, -down), up));
  n->rate = sp_sel(on, r, rate);
  n->rate_min = sp_sel(on, sp_min(n->rate_min, r), n->rate_min);
  n->tau_s = sp_sel(on, n->tau_s + r * dt, n->tau_s);
  n->v_plan_mps = sp_sel(on, r * V, n->v_plan_mps);
  n->a_plan_mps2 = sp_sel(on, r * r * A + V * (r - rate) / dt, n->a_plan_mps2);
}

/* The set point of the phase x->phase into *sp (ctrl.h's
 * sparky_ctrl_push_step), the range's box lim (push) or rel (release). */
PUSH_STAGE void setpoint(const sparky_ctrl_push_plan *pl, const sparky_params *p,
                         const sparky_params *lim, const sparky_ctrl_config *c,
                         const sparky_ctrl_meas *z, const push_next *x, sparky_ctrl_setpoint *sp) {
  const sparky_ctrl_push_state *n = &x->n;
  const uint32_t push = (uint32_t)(x->phase == SPARKY_CTRL_PUSH);
  const uint32_t release = (uint32_t)(x->phase == SPARKY_CTRL_RELEASE);
  const uint32_t planned = (uint32_t)(n->t_plan_s > SP_R(0.0));
  const sparky_real a = sp_sel(planned, n->a_plan_mps2, SP_R(0.0));
  sparky_real T_ff;
  sparky_state st;
  inverse_at(pl, p, n->phi_plan_rad, a, &T_ff, &st);
  const sparky_input now = pose(pl, z->phi_rad);
  sparky_torque_interval rest, r;
  (void)sparky_torque_range(p, &now, SPARKY_DIR_REST, SPARKY_MODE_PUSH, &rest);
  (void)sparky_torque_range(lim, &now, SPARKY_DIR_FORWARD, SPARKY_MODE_PUSH, &r);
  /* the lean-in: below the cone's lower edge the hand slides down the face
   * and the torso leans onto the box (docs/model.md 11.5); the hand keeps
   * pressing so throughout */
  const sparky_real lo_press = rest.lo_Nm * pl->lean_in_fraction;
  const uint32_t lean_in = push & (planned ^ 1u);
  const uint32_t raise = (uint32_t)(r.lo_Nm < lo_press);
  sparky_torque_interval q;
  q.lo_Nm = sp_sel(lean_in | raise, lo_press, r.lo_Nm);
  q.lo_bits = sp_usel(lean_in | raise, rest.lo_bits, r.lo_bits);
  q.hi_Nm = sp_sel(lean_in, sp_max(rest.hi_Nm, lo_press), r.hi_Nm);
  q.hi_bits = sp_usel(lean_in, rest.hi_bits, r.hi_bits);
  q.flags = sp_usel(lean_in, rest.flags, r.flags);
  /* taking the weight back: the torso rises as the hand slides up the
   * face, past the cone's upper edge while the box moves on a little */
  const sparky_real rel_hi = r.hi_Nm * pl->release_fraction;
  sp->v_mps = sp_sel((uint32_t)(x->phase == SPARKY_CTRL_BACK_AWAY), pl->back_mps, pl->approach_mps);
  sp->v_plan_mps = sp_sel(push & planned, n->v_plan_mps, SP_R(0.0));
  sp->T_ff_Nm = sp_sel(push, T_ff, SP_R(0.0));
  sp->T_box_Nm = sp_sel(push, p->r1_m * st.F_Lx_N, SP_R(0.0));
  sp->range.lo_Nm = sp_sel(push, q.lo_Nm, sp_sel(release, -c->T_max_Nm, SP_R(0.0)));
  sp->range.hi_Nm = sp_sel(push, q.hi_Nm, sp_sel(release, rel_hi, SP_R(0.0)));
  sp->range.lo_bits = sp_usel(push, q.lo_bits, sp_usel(release, SPARKY_FLAG_TORQUE, 0u));
  sp->range.hi_bits = sp_usel(push, q.hi_bits, sp_usel(release, r.hi_bits, 0u));
  sp->range.flags = sp_usel(push, q.flags, sp_usel(release, r.flags, 0u));
}

/* The governor and the set point of the sample (x's phase already the
 * next one) with the limiter's box: in push the estimated one once it
 * feeds it, in the release the last estimate once the plan began. */
PUSH_STAGE void governed_setpoint(const sparky_ctrl_push_plan *pl, const sparky_params *p,
                                  const sparky_ctrl_config *c, const sparky_ctrl_push_state *ps,
                                  const sparky_ctrl_meas *z, sparky_real rate_Hz, push_next *x,
                                  sparky_ctrl_setpoint *sp) {
  const uint32_t use_est = sp_usel((uint32_t)(x->phase == SPARKY_CTRL_RELEASE),
                                   (uint32_t)(x->n.t_plan_s > SP_R(0.0)), ps->est_on);
  sparky_params lim;
  box_of(p, use_est, ps->rho, &lim);
  govern(pl, &lim, rate_Hz, z, x);
  setpoint(pl, p, &lim, c, z, x, sp);
}

/* The load estimate's update after the sample's step (docs/model.md 11.9)
 * into x->n: the limiter's boxes from it.  The resistance alone does not
 * tell a heavier box from a rougher floor, so the box of the belief with
 * its mass scaled to resist as measured (rho times the believed box's),
 * by at most mass_spread either way; fed to the limiter in push once the
 * plan began. */
PUSH_STAGE void estimate(const sparky_ctrl_push_plan *pl, const sparky_params *p,
                         const sparky_ctrl_config *c, const sparky_ctrl_meas *z,
                         const sparky_ctrl_output *out, push_next *x) {
  sparky_ctrl_push_state *n = &x->n;
  const sparky_real a_meas = (z->v_mps - n->v_prev_mps) * c->rate_Hz;
  n->a_filt_mps2 = n->a_filt_mps2 + c->load_filter * (a_meas - n->a_filt_mps2);
  n->est_on = (uint32_t)(n->t_plan_s > SP_R(0.0)) & (uint32_t)(x->phase == SPARKY_CTRL_PUSH);
  /* a box held by static friction resists at least what the hand gives
   * it: at rest the estimate only raises the mass from the belief */
  const sparky_real mlo = SP_R(1.0) - pl->mass_spread, mhi = SP_R(1.0) + pl->mass_spread;
  const sparky_real at_least = sp_sel((uint32_t)(z->v_mps > pl->est_min_mps), mlo, SP_R(1.0));
  sparky_real T;
  sparky_state st;
  inverse_at(pl, p, n->phi_plan_rad, n->a_filt_mps2, &T, &st);
  const sparky_real ref = p->r1_m * st.F_Lx_N;
  const uint32_t pos = (uint32_t)(ref > SP_R(0.0));
  const sparky_real ratio = out->load_Nm / sp_sel(pos, ref, SP_R(1.0));
  const sparky_real rho = sp_sel(pos, sp_min(sp_max(ratio, at_least), mhi), SP_R(1.0));
  n->rho = sp_sel(n->est_on, rho, n->rho);
  n->v_prev_mps = z->v_mps;
  n->samples = n->samples + (uint32_t)(n->samples < 0xffffffffu);
}

/* *o = ok ? *a : *b, field by field (a structure copy would be a memcpy
 * call). */
static void blend(uint32_t ok, const sparky_ctrl_push_state *a, const sparky_ctrl_push_state *b,
                  sparky_ctrl_push_state *o) {
  o->samples = sp_usel(ok, a->samples, b->samples);
  o->accel_max_mps2 = sp_sel(ok, a->accel_max_mps2, b->accel_max_mps2);
  o->t_push_s = sp_sel(ok, a->t_push_s, b->t_push_s);
  o->phi_contact_rad = sp_sel(ok, a->phi_contact_rad, b->phi_contact_rad);
  o->t_plan_s = sp_sel(ok, a->t_plan_s, b->t_plan_s);
  o->t_release_s = sp_sel(ok, a->t_release_s, b->t_release_s);
  o->t_back_s = sp_sel(ok, a->t_back_s, b->t_back_s);
  o->t_balance_s = sp_sel(ok, a->t_balance_s, b->t_balance_s);
  o->phi_plan_rad = sp_sel(ok, a->phi_plan_rad, b->phi_plan_rad);
  o->x_plan0_m = sp_sel(ok, a->x_plan0_m, b->x_plan0_m);
  o->x_back_m = sp_sel(ok, a->x_back_m, b->x_back_m);
  o->plan_end_err_m = sp_sel(ok, a->plan_end_err_m, b->plan_end_err_m);
  o->tau_s = sp_sel(ok, a->tau_s, b->tau_s);
  o->rate = sp_sel(ok, a->rate, b->rate);
  o->rate_min = sp_sel(ok, a->rate_min, b->rate_min);
  o->v_plan_mps = sp_sel(ok, a->v_plan_mps, b->v_plan_mps);
  o->a_plan_mps2 = sp_sel(ok, a->a_plan_mps2, b->a_plan_mps2);
  o->v_prev_mps = sp_sel(ok, a->v_prev_mps, b->v_prev_mps);
  o->a_filt_mps2 = sp_sel(ok, a->a_filt_mps2, b->a_filt_mps2);
  o->rho = sp_sel(ok, a->rho, b->rho);
  o->est_on = sp_usel(ok, a->est_on, b->est_on);
  o->back_given = sp_usel(ok, a->back_given, b->back_given);
  o->aborted = sp_usel(ok, a->aborted, b->aborted);
  o->release_timeout = sp_usel(ok, a->release_timeout, b->release_timeout);
}

/* x: the memory as it is (the supervisor's, the controller's constants
 * it sets) before the sample changes it. */
static void next_init(const sparky_ctrl_config *c, const sparky_ctrl_state *cs,
                      const sparky_ctrl_push_state *ps, push_next *x) {
  blend(1u, ps, ps, &x->n);
  x->lean_rad = c->push_lean_rad;
  x->load_gain = c->load_gain;
  x->accel_max_mps2 = c->accel_max_mps2;
  x->x_ref_m = cs->x_ref_m;
  x->phase = cs->phase;
}

uint32_t sparky_ctrl_push_step(const sparky_ctrl_push_plan *pl, const sparky_params *p,
                               sparky_ctrl_config *c, sparky_ctrl_state *cs,
                               sparky_ctrl_push_state *ps, const sparky_ctrl_meas *z,
                               sparky_ctrl_setpoint *sp, sparky_ctrl_output *out) {
  const uint32_t good = plan_ok(pl) & sp_params_ok(p);
  const uint32_t z_ok =
      sp_bounded(z->x_m, SPARKY_VALUE_MAX) & sp_bounded(z->v_mps, SPARKY_VALUE_MAX) &
      sp_bounded(z->phi_rad, SPARKY_TRIG_MAX_RAD) & sp_bounded(z->phi_dot_radps, SPARKY_VALUE_MAX);
  const sparky_real rate_Hz = sp_sel(sp_pos(c->rate_Hz), c->rate_Hz, SP_R(1000.0));
  const sparky_real t = (sparky_real)ps->samples / rate_Hz;
  push_next x;
  next_init(c, cs, ps, &x);
  next_phase(pl, cs, ps, z, t, &x);
  governed_setpoint(pl, p, c, ps, z, rate_Hz, &x, sp);
  /* what the sample may change, to restore when it is rejected */
  const uint32_t phase0 = cs->phase;
  const sparky_real v_ref0 = cs->v_ref_mps, a_ref0 = cs->a_ref_mps2, x_ref0 = cs->x_ref_m;
  const sparky_real lean0 = c->push_lean_rad, gain0 = c->load_gain, accel0 = c->accel_max_mps2;
  (void)sparky_ctrl_set_phase(cs, x.phase);
  cs->x_ref_m = x.x_ref_m;
  c->push_lean_rad = x.lean_rad;
  c->load_gain = x.load_gain;
  c->accel_max_mps2 = x.accel_max_mps2;
  /* an invalid plan or belief: the controller rejects the sample as it
   * rejects a bad measurement (0 N m, its memory kept) */
  sp->v_mps = sp_sel(good, sp->v_mps, (sparky_real)NAN);
  (void)sparky_ctrl_step(c, cs, z, sp, out);
  sp->v_mps = sp_sel(good, sp->v_mps, SP_R(0.0));
  const uint32_t ok =
      good & (uint32_t)((out->flags & (SPARKY_FLAG_INPUT | SPARKY_FLAG_PARAMS)) == 0u);
  estimate(pl, p, c, z, out, &x);
  blend(ok, &x.n, ps, ps);
  cs->phase = sp_usel(ok, cs->phase, phase0);
  cs->v_ref_mps = sp_sel(ok, cs->v_ref_mps, v_ref0);
  cs->a_ref_mps2 = sp_sel(ok, cs->a_ref_mps2, a_ref0);
  cs->x_ref_m = sp_sel(ok, cs->x_ref_m, x_ref0);
  c->push_lean_rad = sp_sel(ok, c->push_lean_rad, lean0);
  c->load_gain = sp_sel(ok, c->load_gain, gain0);
  c->accel_max_mps2 = sp_sel(ok, c->accel_max_mps2, accel0);
  /* the set point finite whatever the sample (a rejected one's is 0) */
  sp->v_plan_mps = sp_sel(ok, sp->v_plan_mps, SP_R(0.0));
  sp->T_ff_Nm = sp_sel(ok, sp->T_ff_Nm, SP_R(0.0));
  sp->T_box_Nm = sp_sel(ok, sp->T_box_Nm, SP_R(0.0));
  sp->range.lo_Nm = sp_sel(ok, sp->range.lo_Nm, SP_R(0.0));
  sp->range.hi_Nm = sp_sel(ok, sp->range.hi_Nm, SP_R(0.0));
  sp->v_mps = sp_sel(ok, sp->v_mps, SP_R(0.0));
  /* the controller's INPUT of the poisoned set point is not the caller's */
  const uint32_t keep = sp_usel(good, 0xffffffffu, ~(uint32_t)SPARKY_FLAG_INPUT);
  out->flags = (out->flags & keep) | sp_bit_if(z_ok ^ 1u, SPARKY_FLAG_INPUT) |
               sp_bit_if(good ^ 1u, SPARKY_FLAG_PARAMS);
  return out->flags;
}
