/* names.c - static names for codes, flags and modes (for messages and CSV). */
#include "fixed.h"

const char *sparky_error_name(sparky_error e) {
  switch (e) {
  case SPARKY_OK: return "ok";
  case SPARKY_ERR_NULL: return "null pointer";
  case SPARKY_ERR_NOT_FINITE: return "parameter is NaN or infinite";
  case SPARKY_ERR_RANGE:
    return "parameter out of range (magnitude above 1e6, or a positive parameter below 1e-3)";
  case SPARKY_ERR_MASS: return "mass must be positive";
  case SPARKY_ERR_LENGTH: return "length must be positive";
  case SPARKY_ERR_GRAVITY: return "gravity must be positive";
  case SPARKY_ERR_FRICTION: return "friction coefficient must not be negative";
  case SPARKY_ERR_LIMIT: return "torque limit must be positive";
  case SPARKY_ERR_GEOMETRY:
    return "contact height l_L must lie on the object's face (|l_L| <= e_y/2)";
  case SPARKY_ERR_OPTION: return "eq6_inertia must be -1 or +1";
  }
  return "unknown error";
}

const char *sparky_flag_name(uint32_t bit) {
  static const char *const names[SPARKY_FLAG_COUNT] = {
      "floor", "contact",  "contact_dir", "tip_front", "tip_back", "slip",    "torque",
      "stick", "geometry", "ill_posed",   "input",     "params",   "numeric", "infeasible"};
  for (unsigned i = 0; i < SPARKY_FLAG_COUNT; ++i) {
    if (bit == (1u << i)) {
      return names[i];
    }
  }
  return NULL;
}

const char *sparky_mode_name(sparky_mode m) {
  switch (m) {
  case SPARKY_MODE_PUSH: return "push";
  case SPARKY_MODE_LIFT_PUSH: return "lift-push";
  case SPARKY_MODE_LIFT_PULL: return "lift-pull";
  case SPARKY_MODE_COUNT: break;
  }
  return NULL;
}
