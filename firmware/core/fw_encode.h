/*
 * fw_encode.h - the telemetry signals' physical-to-raw encoding, as the
 * cantools-generated *_encode() of firmware/proto/sparky_can.c computes it
 * (raw = (int16_t)roundf(value / scale)), without a division or a libm call.
 *
 * Why: the generated encoder is a VDIV (14 cycles on the Cortex-M4F) and a
 * call of newlib's roundf per signal, 17 signals per telemetry group; this
 * is a few instructions inline, one of them a 1-cycle multiply and two
 * fused multiply-adds (VFMA, 3 cycles each); docs/mcu-costs.md has the
 * measured counts.
 *
 * How, and why it is exact:
 *   1. the quotient: q0 = value * (1/scale) rounded, corrected by one
 *      Newton-Raphson step on the exact remainder (Markstein):
 *      e = fmaf(-q0, scale, value) (exact), q = fmaf(e, 1/scale, q0).  Done
 *      at twice the scale (2/scale, scale/2: exact powers of two), so q is
 *      2 * value / scale;
 *   2. round half away from zero, as roundf: t = trunc(q) (VCVT, exact for
 *      |q| < 2^31), raw = (t + sign(t)) / 2 truncated: for q >= 0,
 *      floor(q/2 + 1/2) = floor((floor(q) + 1) / 2), and symmetric below 0.
 * The result is the generated encoder's for EVERY float value whose raw
 * value is in range: tests/firmware/test_encode.c compares the two over
 * every tie k + 1/2 and its neighbours, +-limits, +-0 and denormals, and
 * with FW_ENCODE_EXHAUSTIVE=1 over every float of each signal's
 * saturated range (about 2.3e9 per scale, all identical; minutes).  The
 * quotient itself may differ from value / scale in its last bit for
 * denormal values (step 1 assumes no underflow), which all encode to 0.
 *
 * Preconditions: value finite and within the signal's DBC physical range
 * (the core saturates with sat(): NaN -> 0, +-lim), so |raw| <= 32767.
 * Needs fmaf: the VFMA instruction on the Cortex-M4F (-mfpu=fpv4-sp-d16),
 * libm's correctly rounded fmaf on a host without FMA.
 */
#ifndef SPARKY_FW_ENCODE_H
#define SPARKY_FW_ENCODE_H

#include <math.h>
#include <stdint.h>

/** raw = (int16_t)roundf(value / scale) for a scale of the DBC, given as
 *  half_scale = scale / 2 and twice_recip = 2 * (1 / scale rounded to float)
 *  (both exact scalings of the float scale and its rounded reciprocal).
 *  value: physical units of the signal, finite, |value / scale| <= 32767.5. */
static inline int16_t fw_enc_scaled(float value, float half_scale, float twice_recip) {
  float q0 = value * twice_recip;
  float e = fmaf(-q0, half_scale, value);
  float q = fmaf(e, twice_recip, q0);
  int32_t t = (int32_t)q;
  int32_t away = t < 0 ? -1 : 1;
  return (int16_t)((t + away) / 2);
}

/* One per scale of the telemetry signals (data/sparky.dbc).  The constant
 * expressions are evaluated in float (FLT_EVAL_METHOD 0 on both targets). */
#define FW_ENC_HALF(scale) ((scale)*0.5f)
#define FW_ENC_TWICE_RECIP(scale) (2.0f * (1.0f / (scale)))

/** raw = roundf(value / 0.1f): forces, floor/contact/slip/stick margins (N). */
static inline int16_t fw_enc_scale_0_1(float value) {
  return fw_enc_scaled(value, FW_ENC_HALF(0.1f), FW_ENC_TWICE_RECIP(0.1f));
}
/** raw = roundf(value / 0.01f): torques, torque range, tip margins (N*m). */
static inline int16_t fw_enc_scale_0_01(float value) {
  return fw_enc_scaled(value, FW_ENC_HALF(0.01f), FW_ENC_TWICE_RECIP(0.01f));
}
/** raw = roundf(value / 0.001f): AccelPredicted (m/s^2). */
static inline int16_t fw_enc_scale_0_001(float value) {
  return fw_enc_scaled(value, FW_ENC_HALF(0.001f), FW_ENC_TWICE_RECIP(0.001f));
}

/* Which encoder each telemetry signal uses: the signal's DBC scale.  The core
 * calls these names; tests/firmware/test_encode.c checks each against the
 * signal's generated *_encode() (so a scale changed in the DBC and
 * regenerated fails the test until this table follows). */
#define FW_ENC_TORQUE_APPLIED fw_enc_scale_0_01
#define FW_ENC_TORQUE_REQUESTED fw_enc_scale_0_01
#define FW_ENC_ACCEL_PREDICTED fw_enc_scale_0_001
#define FW_ENC_F_LX fw_enc_scale_0_1
#define FW_ENC_F_LY fw_enc_scale_0_1
#define FW_ENC_F_OX fw_enc_scale_0_1
#define FW_ENC_F_OY fw_enc_scale_0_1
#define FW_ENC_MARGIN_FLOOR fw_enc_scale_0_1
#define FW_ENC_MARGIN_CONTACT fw_enc_scale_0_1
#define FW_ENC_MARGIN_CONTACT_DIR fw_enc_scale_0_1
#define FW_ENC_MARGIN_SLIP fw_enc_scale_0_1
#define FW_ENC_MARGIN_TIP_FRONT fw_enc_scale_0_01
#define FW_ENC_MARGIN_TIP_BACK fw_enc_scale_0_01
#define FW_ENC_MARGIN_TORQUE fw_enc_scale_0_01
#define FW_ENC_MARGIN_STICK fw_enc_scale_0_1
#define FW_ENC_TORQUE_LO fw_enc_scale_0_01
#define FW_ENC_TORQUE_HI fw_enc_scale_0_01

#endif
