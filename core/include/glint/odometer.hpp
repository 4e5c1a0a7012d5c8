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

/// q = n / d and r = n % d by restoring division, for d >= 1. Eight steps
/// when the quotient fits 8 bits (d << 8 > n: the paper robot, S/P = 36),
/// otherwise the compiler's 16-bit division. Cost on AVR: ~100 cycles.
inline void divmod_u16(uint16_t n, uint16_t d, uint16_t& q, uint16_t& r) {
  if (d <= 255 && uint16_t(d << 8) > n) {
    uint8_t qq = 0;
    for (uint8_t i = 8; i-- > 0;) {
      const uint16_t s = uint16_t(d << i);
      if (n >= s) {
        n = uint16_t(n - s);
        qq = uint8_t(qq | (1u << i));
      }
    }
    q = qq;
    r = n;
  } else {
    q = uint16_t(n / d);
    r = uint16_t(n % d);
  }
}

struct Odometer {
  uint32_t anchor;    ///< du at the last credited period boundary
  uint16_t t_anchor;  ///< sample clock at the last credit (wraps like the clock)
  uint16_t rate;      ///< samples per period used for interpolation; 0 = not yet
  uint8_t q;          ///< du per sample, integer part: step_du / rate (< 256)
  uint8_t frac;       ///< anchor carry, du/256

  void init() { zero_bytes(this, sizeof(*this)); }

  /// Credit k periods of step_q8 (du x 256) each, at sample clock t.
  /// anchor + k*step cannot wrap within a day (see header comment).
  void credit(uint8_t k, uint32_t step_q8, uint16_t t) {
    while (k--) {
      const uint16_t f = uint16_t(frac + uint8_t(step_q8));
      anchor += (step_q8 >> 8) + (f >> 8);
      frac = uint8_t(f);
    }
    t_anchor = t;
  }

  /// New interpolation rate: `samples` per period (>= 1). step_du/samples
  /// must be < 256 (true for any period >= step_du/255: 7.1 samples per turn
  /// for the paper robot). Returns the remainder for backlog().
  void set_rate(uint16_t samples, uint16_t step_du) {
    if (samples == 0) samples = 1;
    rate = samples;
    uint16_t qq, rr;
    divmod_u16(step_du, samples, qq, rr);
    q = uint8_t(qq > 255 ? 255 : qq);
  }

  /// Add the distance of `samples` moved before the first credit, at the
  /// current rate (whole periods exactly, the rest at q du per sample).
  void backlog(uint16_t samples, uint32_t step_q8) {
    uint8_t k = 0;
    while (samples >= rate && k < 2) {
      samples = uint16_t(samples - rate);
      ++k;
    }
    if (k == 2) samples = 0;  // more than two periods: not believable, cap
    credit(k, step_q8, t_anchor);
    anchor += uint16_t(samples * q);
  }

  /// Keep a saturated interpolation saturated across the clock's wrap
  /// (65536 samples = 55 s): call at least once per 32768 samples.
  void hold(uint16_t t) {
    if (rate && uint16_t(t - t_anchor) >= rate) t_anchor = uint16_t(t - rate);
  }

  /// goneDistance at sample clock t: anchor + min((t - t_anchor) * S/n, S).
  /// The 16x16 product and the division run on read, not per sample.
  uint32_t distance(uint16_t t, uint16_t step_du) const {
    if (!rate) return anchor;
    const uint16_t dt = uint16_t(t - t_anchor);
    if (dt >= rate) return anchor + step_du;
    return anchor + uint16_t((uint32_t(dt) * step_du) / rate);
  }
};

}  // namespace glint
