// glint/odometer.hpp — goneDistance from periods (paper eq. 6–8), anchored to turns.
//
// The paper adds delta = S/n every sample. Summed over a turn that is S only
// if n is exact, and errors of n accumulate. glint keeps two parts:
//   anchor  — exact: step S per credited period (turn or tooth), added when
//             the filter credits it (a double period credits two);
//   interp  — the paper's per-sample delta = S/n since the last credit,
//             capped at one step, so it can never run ahead by more than a
//             period and is absorbed by the next credit.
// distance() = anchor + interp is monotone: a credit replaces interp
// (<= one step) by at least one step.
//
// Per-sample cost: an add and a compare (Bresenham: q = S div n and
// r = S mod n are computed once per new period, in set_rate()).
// Units: du = 1/50 mm (20 um). anchor is uint32_t du: 2^32 du = 85.9 km,
// beyond a day at the fastest accepted period (see ChannelParams).
#pragma once

#include "fixed.hpp"
#include "params.hpp"

namespace glint {

struct Odometer {
  uint32_t anchor;  ///< du at the last credited period boundary
  uint16_t interp;  ///< du since the anchor, <= step (one period)
  uint16_t q;       ///< du per sample, integer part: step_du / rate
  uint16_t r;       ///< remainder: step_du % rate, < rate
  uint16_t racc;    ///< Bresenham accumulator, < rate
  uint16_t rate;    ///< samples per period used for interpolation; 0 = not yet
  uint16_t backlog; ///< samples before the first credit still to be counted
  uint8_t frac;     ///< anchor carry, du/256

  void init() { zero_bytes(this, sizeof(*this)); }

  /// Per sample. step_du = step_q8 >> 8 < 65536.
  /// Overflow: interp + q + 1 <= 2*step_du + 1 < 2^17 is formed in 32 bits
  /// only conceptually: interp < step_du is checked first and q <= step_du,
  /// so the sum wraps only if step_du > 32767 du (0.65 m); it is then clamped.
  GLINT_ALWAYS_INLINE void tick(uint16_t step_du) {
    if (!rate) return;
    uint16_t add = q;
    racc = uint16_t(racc + r);
    if (racc >= rate) {
      racc = uint16_t(racc - rate);
      ++add;
    }
    if (GLINT_UNLIKELY(backlog)) {  // count the time before the first credit, once
      --backlog;
      anchor += add;
    }
    if (interp < step_du) {
      const uint16_t n = uint16_t(interp + add);
      interp = (n > step_du || n < interp) ? step_du : n;
    }
  }

  /// Credit k periods of step_q8 (du x 256) each. anchor + k*step cannot wrap
  /// within a day (see header comment).
  void credit(uint8_t k, uint32_t step_q8) {
    for (uint8_t i = 0; i < k; ++i) {
      const uint16_t f = uint16_t(frac + uint8_t(step_q8));
      anchor += (step_q8 >> 8) + (f >> 8);
      frac = uint8_t(f);
    }
    if (k) {
      interp = 0;
      racc = 0;
    }
  }

  /// New interpolation rate: `samples` per period (>= 1). One 16-bit division;
  /// called once per accepted period, never on the plain per-sample path.
  void set_rate(uint16_t samples, uint16_t step_du) {
    if (samples == 0) samples = 1;
    rate = samples;
    q = uint16_t(step_du / samples);
    r = uint16_t(step_du % samples);
    if (racc >= rate) racc = 0;
  }

  uint32_t distance() const { return anchor + interp; }
};

}  // namespace glint
