// glint/conditioner.hpp — spike rejection and tooth-matched smoothing.
//
// raw counts -> median of 3 (kills single-sample spikes)
//            -> range gate (kills bursts: samples far outside the learned
//               raw envelope are replaced by the last good sample)
//            -> boxcar over L samples, L = one tooth period.
// Wheel mode outputs the boxcar mean (teeth nulled, eccentricity kept);
// tooth mode outputs the centre sample minus the mean (eccentricity removed,
// teeth kept). Output y16 is in 1/16 count.
#pragma once

#include "fixed.hpp"
#include "params.hpp"

namespace glint {

/// Caller-owned state (CMSIS style: plain struct, functions below).
template <typename Cfg>
struct Conditioner {
  static_assert((Cfg::kRing & (Cfg::kRing - 1)) == 0, "ring size must be a power of two");
  static_assert(Cfg::kRing <= 16, "sum of kRing 8-bit samples must stay below 2^12");

  uint16_t sum;            ///< sum of the last `len` ring entries, counts (<= 16*255 = 4080)
  uint8_t idx;             ///< next ring slot
  uint8_t len;             ///< boxcar length L, samples (kMinBoxcar..kRing)
  uint8_t recip;           ///< round(256/L): y16 = sum*recip >> 4 (gain error < 2 %)
  uint8_t m1, m2;          ///< previous two raw samples (median of 3)
  uint8_t good;            ///< last sample that passed the gate, counts
  uint8_t env_hi, env_lo;  ///< learned raw envelope, counts (255/0 = not learned: gate open)
  uint8_t blk_hi, blk_lo;  ///< max/min of gated samples in the current block, counts
  uint8_t run;             ///< consecutive gated-out samples
  uint8_t ring[Cfg::kRing];  ///< last kRing gated samples, counts

  void init() {
    zero_bytes(this, sizeof(*this));
    env_hi = blk_lo = 255;
    len = 1;  // the ring is all zeros: growing to the start length keeps sum = 0
    set_len(Cfg::kStartBoxcar);
  }

  /// One raw sample (counts). Constant time, no division. `sum` cannot
  /// overflow: at most kRing (16) samples of 255 are summed (4080).
  GLINT_ALWAYS_INLINE void push(uint8_t x) {
    // Median of three: the middle of (m2, m1, x).
    uint8_t a = m2, b = m1;
    m2 = m1;
    m1 = x;
    if (a > b) {
      const uint8_t s = a;
      a = b;
      b = s;
    }
    uint8_t v = x <= a ? a : (x >= b ? b : x);

    // Range gate: margin = max(kGateMargin, span/2) around the raw envelope.
    uint8_t m = uint8_t((env_hi - env_lo) >> 1);
    if (m < Cfg::kGateMargin) m = Cfg::kGateMargin;
    const bool out = (v < env_lo && uint8_t(env_lo - v) > m) || (v > env_hi && uint8_t(v - env_hi) > m);
    if (out && run < Cfg::kGateMaxRun) {
      ++run;
      v = good;
    } else {
      run = 0;
      good = v;
    }
    if (v > blk_hi) blk_hi = v;
    if (v < blk_lo) blk_lo = v;

    const uint8_t mask = Cfg::kRing - 1;
    sum = uint16_t(sum + v - ring[uint8_t(idx - len) & mask]);
    ring[idx] = v;
    idx = uint8_t((idx + 1) & mask);
  }

  /// Wheel mode output: boxcar mean in y16. sum*recip <= 4080*128 < 2^19:
  /// formed from two 8x8 products, (hi*256 + lo) >> 4 = hi*16 + lo >> 4.
  GLINT_ALWAYS_INLINE int16_t mean16() const {
    return int16_t((uint16_t(uint8_t(sum >> 8) * recip) << 4) + (uint16_t(uint8_t(sum) * recip) >> 4));
  }

  /// Tooth mode output: centre of the window minus its mean, y16 (signed).
  GLINT_ALWAYS_INLINE int16_t detail16() const {
    const uint8_t mask = Cfg::kRing - 1;
    // newest sample is ring[idx-1]; the boxcar centre is (len-1)/2 samples older.
    const uint8_t c1 = uint8_t(idx - 1 - ((len - 1) >> 1)) & mask;
    const uint8_t c2 = uint8_t(idx - 1 - (len >> 1)) & mask;
    return int16_t(int16_t(uint16_t(ring[c1] + ring[c2]) << 3) - mean16());
  }

  /// End of a monitor block: update the raw envelope the gate uses. First
  /// block: adopt it (the gate was open). Later: expand by half the excess at
  /// once, shrink by 1/8 per block (a block may hold less than a turn).
  void end_block() {
    if (env_hi == 255 && env_lo == 0) {
      env_hi = blk_hi;
      env_lo = blk_lo;
    } else {
      if (blk_hi > env_hi) env_hi = uint8_t(env_hi + ((blk_hi - env_hi + 1) >> 1));
      else env_hi = uint8_t(env_hi - ((env_hi - blk_hi) >> 3));
      if (blk_lo < env_lo) env_lo = uint8_t(env_lo - ((env_lo - blk_lo + 1) >> 1));
      else env_lo = uint8_t(env_lo + ((blk_lo - env_lo) >> 3));
    }
    blk_hi = 0;
    blk_lo = 255;
  }

  /// Set the boxcar length (rare: when the period level moves by a tooth
  /// sample). No division: recip by an 8-step restoring division; the sum
  /// is adjusted by the samples that enter or leave the window.
  void set_len(uint8_t l) {
    if (l < Cfg::kMinBoxcar) l = Cfg::kMinBoxcar;
    if (l > Cfg::kRing) l = Cfg::kRing;
    const uint8_t mask = Cfg::kRing - 1;
    while (len < l) sum = uint16_t(sum + ring[uint8_t(idx - ++len) & mask]);
    while (len > l) sum = uint16_t(sum - ring[uint8_t(idx - len--) & mask]);
    // recip = round(256/l) = floor((256 + l/2) / l), quotient < 256 for l >= 2.
    uint16_t n = uint16_t(256u + (l >> 1));
    uint8_t q = 0;
    for (uint8_t i = 8; i-- > 0;) {
      const uint16_t s = uint16_t(uint16_t(l) << i);
      if (n >= s) {
        n = uint16_t(n - s);
        q = uint8_t(q | (1u << i));
      }
    }
    recip = q;
  }
};

}  // namespace glint
