/* tracker.c - the velocity controller's law (tracker.h). */
#include "tracker.h"

#include <math.h>

tracker_out tracker_torque(const sparky_params *p, const sparky_input *in, sparky_direction dc,
                           sparky_mode mode, const tracker_ref *ref, double v_mps,
                           uint32_t wide_flags) {
  tracker_out o = {0.0, 1.0, 0u};
  if (dc == SPARKY_DIR_REST)
    return o;
  /* Within the inverse's domain: beyond it the torque would be 0 (and
   * flagged), where a huge command means the largest torque there is. */
  const double a_cmd =
      fmin(fmax(ref->a_ref_mps2 + ref->gain_per_s * (ref->v_ref_mps - v_mps), -SPARKY_VALUE_MAX),
           SPARKY_VALUE_MAX);
  sparky_real tq = 0;
  /* Invalid inputs leave tq at 0 and reappear in the flags of the model
   * evaluated with the torque, which the caller checks; the range's own
   * flags are returned. */
  (void)sparky_inverse(p, in, dc, (sparky_real)a_cmd, &tq);
  sparky_torque_interval r;
  (void)sparky_torque_range(p, in, dc, mode, &r);
  double lo = (double)r.lo_Nm, hi = (double)r.hi_Nm;
  if ((r.flags & wide_flags) != 0u) {
    lo = -(double)p->T_max_Nm;
    hi = (double)p->T_max_Nm;
  }
  const double T = (double)tq;
  o.sat_Nm = fmin(T - lo, hi - T);
  o.torque_Nm = fmin(fmax(T, lo), hi);
  o.range_flags = r.flags;
  return o;
}
