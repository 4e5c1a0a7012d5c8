// glint/conditioner.hpp — spike rejection and tooth-matched smoothing.
//
// raw counts -> median of 3 (kills single-sample spikes)
//            -> range gate (kills bursts: samples far outside the learned
//               envelope are replaced by the last good sample)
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
  static_assert(Cfg::kRing <= 16, "sum of kRing 8-bit samples must fit 12 bits");
  static_assert((Cfg::kBlock & (Cfg::kBlock - 1)) == 0 && Cfg::kBlock <= 128, "block: power of two <= 128");

  uint8_t ring[Cfg::kRing];  ///< last kRing gated samples, counts
  uint16_t sum;              ///< sum of the last L ring entries, counts (<= 16*255 = 4080)
  uint8_t idx;               ///< next ring slot
  uint8_t len;               ///< boxcar length L, samples (kMinBoxcar..kRing)
  uint8_t recip;             ///< round(256/L): y16 = sum*recip >> 4 (gain error < 2 %)
  uint8_t m1, m2;            ///< previous two raw samples (median of 3)
  uint8_t good;              ///< last sample that passed the gate, counts
  uint8_t env_hi, env_lo;    ///< learned raw envelope, counts (0/255 = not learned: gate open)
  uint8_t blk_hi, blk_lo;    ///< max/min of gated samples in the current block, counts
  uint8_t run;               ///< consecutive gated-out samples

  void init() {
    for (uint8_t i = 0; i < Cfg::kRing; ++i) ring[i] = 0;
    sum = 0;
    idx = 0;
    m1 = m2 = 0;
    good = 0;
    env_hi = 255;
    env_lo = 0;
    blk_hi = 0;
    blk_lo = 255;
    run = 0;
    len = Cfg::kStartBoxcar;
    recip = recip_of(len);
  }

  static constexpr uint8_t recip_of(uint8_t l) { return uint8_t((256u + l / 2u) / l); }

  /// One raw sample (counts) in; returns the boxcar sum's new value (state updated).
  /// Cost: constant, no division. `sum` cannot overflow: at most kRing (16) samples
  /// of 255 are summed (4080 < 65535).
  GLINT_ALWAYS_INLINE void push(uint8_t x) {
    // Median of three: the middle of (m2, m1, x).
    uint8_t a = m2, b = m1, c = x;
    m2 = m1;
    m1 = x;
    uint8_t med;
    if (a > b) { uint8_t t = a; a = b; b = t; }  // a <= b
    med = (c <= a) ? a : (c >= b ? b : c);

    // Range gate around the learned envelope.
    const uint8_t span = uint8_t(env_hi - env_lo);
    const uint8_t margin = max_of<uint8_t>(Cfg::kGateMargin, uint8_t(span >> 1));
    const int16_t lo = int16_t(env_lo) - margin, hi = int16_t(env_hi) + margin;
    if ((int16_t(med) < lo || int16_t(med) > hi) && run < Cfg::kGateMaxRun) {
      ++run;
      med = good;
    } else {
      run = 0;
      good = med;
    }
    if (med > blk_hi) blk_hi = med;
    if (med < blk_lo) blk_lo = med;

    // Boxcar over the last `len` samples.
    const uint8_t mask = Cfg::kRing - 1;
    sum = uint16_t(sum + med - ring[uint8_t(idx - len) & mask]);
    ring[idx & mask] = med;
    idx = uint8_t((idx + 1) & mask);
  }

  /// Wheel mode output: boxcar mean, y16. sum*recip <= 4080*128 < 2^20 (32-bit product).
  GLINT_ALWAYS_INLINE int16_t mean16() const { return int16_t((uint32_t(sum) * recip) >> 4); }

  /// Tooth mode output: centre of the window minus its mean, y16 (signed).
  GLINT_ALWAYS_INLINE int16_t detail16() const {
    const uint8_t mask = Cfg::kRing - 1;
    // newest sample is ring[idx-1]; the boxcar centre is (len-1)/2 samples older.
    const uint8_t c1 = uint8_t(idx - 1 - ((len - 1) >> 1)) & mask;
    const uint8_t c2 = uint8_t(idx - 1 - (len >> 1)) & mask;
    return int16_t(int16_t(uint16_t(ring[c1] + ring[c2]) << 3) - mean16());
  }

  /// End of a monitor block: update the raw envelope the gate uses.
  /// First block: adopt it (the gate was open). Later: expand by half the
  /// excess at once, shrink by 1/8 per block (a block may hold less than a turn).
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

  /// Change the boxcar length (rare: when the period level moves by a tooth
  /// sample). Re-sums the ring: at most kRing additions.
  void set_len(uint8_t l) {
    l = clamp_to<uint8_t>(l, Cfg::kMinBoxcar, Cfg::kRing);
    if (l == len) return;
    len = l;
    recip = recip_of(l);
    const uint8_t mask = Cfg::kRing - 1;
    uint16_t s = 0;
    for (uint8_t i = 1; i <= l; ++i) s = uint16_t(s + ring[uint8_t(idx - i) & mask]);
    sum = s;
  }
};

}  // namespace glint
