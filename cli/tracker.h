/*
 * tracker.h - the velocity controller of `sparky-dyn simulate`
 * (--track-velocity, --track-profile): one law for the quasi-static model
 * (sim.c) and the full model (sim_full.c).
 *
 * LAW.  a_cmd = a_ref + gain (v_ref - v), limited to |a_cmd| <=
 * SPARKY_VALUE_MAX (the inverse's domain: a huge command saturates the
 * torque instead of being refused); the torque is sparky_inverse(a_cmd) for
 * the direction dc at the pose in (theta, phi; its torque is not read),
 * clamped into sparky_torque_range(dc, mode) = [lo, hi].  Where the range's
 * flags have a bit of wide_flags (the caller's choice: an empty interval,
 * SPARKY_FLAG_INFEASIBLE, and for the full model also an invalid one) the
 * interval is [-T_max, T_max] instead.  Inputs for which sparky_inverse
 * is invalid give the torque 0 before the clamp (flagged where the caller
 * evaluates the model with it).
 */
#ifndef SPARKY_CLI_TRACKER_H
#define SPARKY_CLI_TRACKER_H

#include <stdint.h>

#include "sparky/sparky.h"

/** The reference the controller follows at one time, and its gain. */
typedef struct tracker_ref {
  double v_ref_mps;  /**< reference velocity */
  double a_ref_mps2; /**< its slope (the feed forward) */
  double gain_per_s; /**< K > 0 */
} tracker_ref;

/** What the controller found at one state. */
typedef struct tracker_out {
  double torque_Nm;     /**< the torque applied: the law's, clamped into [lo, hi] */
  double sat_Nm;        /**< min(T - lo, hi - T) of the unclamped torque T: < 0 saturated */
  uint32_t range_flags; /**< sparky_torque_range's flags at the pose */
} tracker_out;

/** The law above for direction dc (SPARKY_DIR_REST: no torque, torque 0,
 *  sat_Nm 1, range_flags 0) and the reference ref at the velocity v_mps. */
tracker_out tracker_torque(const sparky_params *p, const sparky_input *in, sparky_direction dc,
                           sparky_mode mode, const tracker_ref *ref, double v_mps,
                           uint32_t wide_flags);

#endif
