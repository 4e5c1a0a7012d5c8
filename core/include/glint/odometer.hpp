// glint/odometer.hpp — goneDistance from periods (paper eq. 6–8), anchored to turns.
//
// The paper adds delta = S/n every sample. Summed over a turn that is S only
// if n is exact, and errors of n accumulate. glint keeps two parts:
//   anchor  — exact: step S per credited period (turn or tooth), added when
//             the filter credits it (a double period credits two);
//   interp  — the paper's sum of delta = S/n over the samples since the last
//             credit, capped at one step, so it never runs ahead by more than
//             a period and is absorbed by the next credit.
// distance() = anchor + interp is monotone: a credit replaces interp
// (<= one step) by at least one step.
//
// interp is a closed form of the paper's per-sample sum, evaluated when
// read: (samples since the credit) * S/n. The per-sample path does nothing
// at all; set_rate() does one small division per accepted period.
// Units: du = 1/50 mm (20 um). anchor is uint32_t du: 2^32 du = 85.9 km,
// beyond a day at the fastest accepted period (see ChannelParams).
#pragma once

#include "fixed.hpp"
#include "params.hpp"

namespace glint {

/// q = n / d and r = n % d for d >= 1. When the quotient fits 8 bits
/// (n < d << 8: the paper robot, S/P = 36 du per sample) by div_q8() (an
/// 8-step restoring division on AVR, ~87 cycles), otherwise by the
/// compiler's 16-bit division.
GLINT_ALWAYS_INLINE void divmod_u16(uint16_t n, uint16_t d, uint16_t& q, uint16_t& r) {
  if (d < 0x8000u && uint16_t(n >> 8) < d) {
    uint8_t qq;
    div_q8(n, d, qq, r);
    q = qq;
  } else {
    q = uint16_t(n / d);
    r = uint16_t(n % d);
  }
}

struct Odometer {
  // rate and t_anchor first (the channel's per-sample code reads them).
  uint16_t rate;      ///< samples per period used for interpolation; 0 = not yet
  /// Sample clock at the last credit (wraps like the clock). Before the first
  /// rate (rate == 0, interpolation off) it holds the backlog instead: the
  /// samples the wheel moved before its first fall.
  uint16_t t_anchor;
  uint32_t anchor;    ///< du at the last credited period boundary
  uint8_t frac;       ///< anchor carry, du/256

  void init() { zero_bytes(this, sizeof(*this)); }

  /// Credit k periods of step_q8 (du x 256) each, at sample clock t.
  /// anchor + k*step cannot wrap within a day (see header comment). k <= 255.
  GLINT_ALWAYS_INLINE void credit(uint8_t k, uint32_t step_q8, uint16_t t, uint16_t extra_du = 0) {
    // k * step in one go (step_q8 = s2:s1:s0 < 2^24): the carries of k
    // frac additions are those of one. Three 8x8 products in unsigned 16-bit
    // arithmetic, each sum below 2^16: f = frac + k*s0 <= 255 + 255*255,
    // m = k*s1 + (f >> 8), h = k*s2; k*step_du + carry = (h << 8) + m < 2^24.
    // `extra_du` (< 2^16) is added with it.
    const uint16_t f = uint16_t(frac + uint16_t(uint16_t(uint8_t(step_q8)) * k));
    const uint16_t m = uint16_t(uint16_t(uint16_t(uint8_t(step_q8 >> 8)) * k) + (f >> 8));
    const uint16_t h = uint16_t(uint16_t(uint8_t(step_q8 >> 16)) * k);
    anchor += (uint32_t(h) << 8) + m + extra_du;
    frac = uint8_t(f);
    if (rate) t_anchor = t;
  }

  /// New interpolation rate at sample clock t: `samples` per period (>= 1).
  /// The first rate also credits the backlog: whole
  /// periods exactly (at most two: more is not believable), the rest at q
  /// du per sample.
  void set_rate(uint16_t samples, uint32_t step_q8, uint16_t t) {
    if (samples == 0) samples = 1;
    if (!rate) {
      // du per sample, integer part: step_du / samples (only needed here).
      uint16_t q, rr;
      divmod_u16(uint16_t(step_q8 >> 8), samples, q, rr);
      rate = samples;
      uint16_t b = t_anchor;
      uint8_t k = 0;
      while (b >= samples && k < 2) {
        b = uint16_t(b - samples);
        ++k;
      }
      credit(k, step_q8, t);
      if (k < 2) anchor += uint16_t(b * q);  // b < samples, so b*q < step_du < 2^16
    }
    rate = samples;
    t_anchor = t;
  }

  /// The rate half of credit_and_rate(): sets the rate (`samples` per
  /// period, 0 taken as 1) and returns the periods to credit, k plus, at
  /// the first rate, the backlog's whole periods (at most two); the
  /// backlog's rest at q du per sample goes to `rest_du` (else 0). The
  /// caller then credits the returned count and rest_du at sample clock t
  /// (credit(), which also restarts the interpolation there: rate is set now).
  GLINT_ALWAYS_INLINE uint8_t take_rate(uint8_t k, uint16_t samples, uint32_t step_q8, uint16_t& rest_du) {
    rest_du = 0;
    if (samples == 0) samples = 1;
    if (!rate) {
      uint16_t b = t_anchor;
      uint8_t kb = 0;
      while (b >= samples && kb < 2) {
        b = uint16_t(b - samples);
        ++kb;
      }
      if (kb < 2) {
        uint16_t q, rr;
        divmod_u16(uint16_t(step_q8 >> 8), samples, q, rr);
        rest_du = uint16_t(b * q);  // b < samples, so b*q < step_du < 2^16
      }
      k = uint8_t(k + kb);
    }
    rate = samples;
    return k;
  }

  /// credit(k, step_q8, t) and then set_rate(samples, step_q8, t), with
  /// one credit for the k periods and the first rate's backlog together
  /// (the same sum: k frac additions carry as one).
  GLINT_ALWAYS_INLINE void credit_and_rate(uint8_t k, uint16_t samples, uint32_t step_q8, uint16_t t) {
    uint16_t rest;
    k = take_rate(k, samples, step_q8, rest);
    credit(k, step_q8, t, rest);
    t_anchor = t;
  }

  /// Keep a saturated interpolation saturated across the clock's wrap
  /// (65536 samples = 55 s): call at least once per 32768 samples.
  void hold(uint16_t t) {
    if (rate && uint16_t(t - t_anchor) >= rate) t_anchor = uint16_t(t - rate);
  }

  /// goneDistance at sample clock t: anchor + min((t - t_anchor) * S/n, cap)
  /// with cap = S once the rising half of the turn has been seen, S/2 before
  /// (`second_half`, which only a credit clears): a wheel that stops is
  /// over-counted by at most half a turn until it moves again. Monotone:
  /// dt only grows between credits, the rate only changes at a credit, and
  /// a credit adds k*S >= the interpolation it resets. The product and the
  /// division run on read.
  uint32_t distance(uint16_t t, uint16_t step_du, bool second_half) const {
    if (!rate) return anchor;
    const uint16_t cap = second_half ? step_du : uint16_t(step_du >> 1);
    const uint16_t dt = uint16_t(t - t_anchor);
    // dt < rate: dt * step_du < rate << 16, so the quotient fits 16 bits.
    const uint16_t d = dt >= rate ? step_du : div_u32_q16(uint32_t(dt) * step_du, rate);
    return anchor + (d > cap ? cap : d);
  }
};

}  // namespace glint
