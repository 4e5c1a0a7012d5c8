// glint/conditioner.hpp — spike rejection and tooth-matched smoothing.
//
// raw counts -> median of 3 (kills single-sample spikes)
//            -> slew gate (kills bursts: a sample that jumps more than the
//               slew limit from the last good sample is replaced by that
//               sample, until the signal comes back or kGateMaxRun samples in
//               a row say the level really moved; the limit follows the
//               signal's own steps)
//            -> boxcar over L samples, L = one tooth period.
// Wheel mode outputs the boxcar mean (teeth nulled, eccentricity kept);
// tooth mode outputs the centre sample minus the mean (eccentricity removed,
// teeth kept). Output y16 is in 1/16 count.
#pragma once

#include "fixed.hpp"
#include "odometer.hpp"
#include "params.hpp"

namespace glint {

/// round(256/l) = floor((256 + l/2) / l) for boxcar lengths l = 2..16 (index
/// l - 2): the boxcar gain without a division (checked against the formula below).
GLINT_FLASH_TABLE static constexpr uint8_t kBoxcarRecip[15] = {128, 85, 64, 51, 43, 37, 32, 28,
                                                          26,  23, 21, 20, 18, 17, 16};
constexpr bool boxcar_recip_ok(uint8_t l) {
  return l > 16 || (kBoxcarRecip[l - 2] == (256u + l / 2u) / l && boxcar_recip_ok(uint8_t(l + 1)));
}
static_assert(boxcar_recip_ok(2), "kBoxcarRecip[l - 2] = round(256/l)");

/// Caller-owned state (CMSIS style: plain struct; the channel runs push()).
template <typename Cfg>
struct Conditioner {
  static_assert((Cfg::kRing & (Cfg::kRing - 1)) == 0, "ring size must be a power of two");
  static_assert(Cfg::kRing <= 16, "sum of kRing 8-bit samples must stay below 2^12 (and kBoxcarRecip covers 2..16)");
  static_assert(Cfg::kMinBoxcar >= 2, "kBoxcarRecip starts at 2");

  /// Last kRing gated samples, counts. First: on AVR its slots are then
  /// addressed from the object pointer without an offset.
  uint8_t ring[Cfg::kRing];
  uint8_t m1, m2;  ///< previous two raw samples (median of 3)
  uint8_t good;    ///< last sample that passed the gate, counts
  uint8_t run;     ///< consecutive gated-out samples (kUnseeded before the first)
  uint8_t slew;    ///< slew limit, counts per sample (kSlew..kSlewMax), set per block
  uint8_t jmax;    ///< largest step between accepted samples in this block, counts
  uint8_t idx;     ///< next ring slot
  uint8_t len;     ///< boxcar length L, samples (kMinBoxcar..kRing)
  uint16_t sum;    ///< sum of the last `len` ring entries, counts (<= 16*255 = 4080)
  uint16_t gain;   ///< round(256/L)*16: y16 = (sum*gain) >> 8 (gain error < 2 %)

  void init() {
    zero_bytes(this, sizeof(*this));
    slew = Cfg::kSlew;
    run = kUnseeded;
    set_len(Cfg::kStartBoxcar);  // (the ring is all zeros: sum = 0)
  }

  /// `run` before the first sample (seed() clears it; a push accepts it).
  static const uint8_t kUnseeded = 0xFF;
  bool seeded() const { return run != kUnseeded; }

  /// The first sample: fill the median, the gate's last good sample and the
  /// ring with it, as if the signal had always been there.
  GLINT_NOINLINE void seed(uint8_t x) {
    m1 = m2 = good = x;
    for (uint8_t i = 0; i < Cfg::kRing; ++i) ring[i] = x;
    sum = uint16_t(uint16_t(x) * len);
    run = 0;
  }

  /// One raw sample (counts) in; constant time, no division. `sum` cannot
  /// overflow: at most kRing (16) samples of 255 are summed (4080).
  GLINT_ALWAYS_INLINE void push(uint8_t x) {
    // Median of three: the middle of (m2, m1, x).
    uint8_t a = m2, b = m1;
    m2 = b;
    m1 = x;
    if (a > b) {
      const uint8_t s = a;
      a = b;
      b = s;
    }
    uint8_t v = x <= a ? a : (x >= b ? b : x);
    // Slew gate: a jump no wheel signal makes in one sample (bursts of 2-3
    // samples survive the median; longer ones stay far from `good`). An
    // envelope gate was measured to add nothing on top of it.
    const uint8_t jump = v > good ? uint8_t(v - good) : uint8_t(good - v);
    if (jump <= slew) {
      if (jump > jmax) jmax = jump;
      run = 0;
      good = v;
    } else if (run < Cfg::kGateMaxRun) {
      ++run;
      v = good;
    } else {  // a real level change: accepted, but not a measure of the signal's steps
      run = 0;
      good = v;
    }
    const uint8_t i = idx;
    sum = uint16_t(sum + v - ring[uint8_t(i - len) & (Cfg::kRing - 1)]);
    ring[i] = v;
    idx = uint8_t((i + 1) & (Cfg::kRing - 1));
  }

  /// Wheel mode output: boxcar mean in y16. sum*gain <= 4080*2048 < 2^23.
  GLINT_ALWAYS_INLINE int16_t mean16() const { return int16_t(mul16_shr8(sum, gain)); }

  /// Tooth mode output: centre of the window minus its mean, y16 (signed).
  GLINT_ALWAYS_INLINE int16_t detail16() const {
    const uint8_t mask = Cfg::kRing - 1;
    // newest sample is ring[idx-1]; the boxcar centre is (len-1)/2 samples older.
    const uint8_t c1 = uint8_t(idx - 1 - ((len - 1) >> 1)) & mask;
    const uint8_t c2 = uint8_t(idx - 1 - (len >> 1)) & mask;
    return int16_t(int16_t(uint16_t(ring[c1] + ring[c2]) << 3) - mean16());
  }

  /// End of a 128-sample block: the slew limit follows the signal's own
  /// steps (strong gear teeth step 10+ counts a sample): the largest
  /// accepted step plus kSlewHeadroom, within kSlew..kSlewMax.
  /// jmax <= slew <= max(kSlew, kSlewMax) (only steps within the limit are
  /// recorded), so the sum fits 8 bits.
  void end_block() {
    static_assert(unsigned(Cfg::kSlew) + Cfg::kSlewHeadroom < 256 && unsigned(Cfg::kSlewMax) + Cfg::kSlewHeadroom < 256,
                  "8-bit slew limit");
    const uint8_t l = uint8_t(jmax + Cfg::kSlewHeadroom);
    slew = l < Cfg::kSlew ? Cfg::kSlew : (l > Cfg::kSlewMax ? Cfg::kSlewMax : l);
    jmax = 0;
  }

  /// Set the boxcar length (rare: when the period level moves by a tooth
  /// sample). No division: the gain from a table, the sum of the last l
  /// ring entries added up anew (at most 16: <= 4080, no overflow).
  void set_len(uint8_t l) {
    if (l < Cfg::kMinBoxcar) l = Cfg::kMinBoxcar;
    if (l > Cfg::kRing) l = Cfg::kRing;
    len = l;
    // round(256/l) = floor((256 + l/2) / l) < 256 for l >= 2: from the table.
    gain = uint16_t(flash_u8(&kBoxcarRecip[l - 2]) << 4);
    uint8_t i = idx;  // the newest entry is ring[idx - 1]
    uint16_t s = 0;
    do {
      i = uint8_t((i - 1) & (Cfg::kRing - 1));
      s = uint16_t(s + ring[i]);
    } while (--l);
    sum = s;
  }
};

}  // namespace glint
