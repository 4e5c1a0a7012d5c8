// glint/plausibility_filter.hpp — adaptive plausibility filter (paper §3.1, Fig. 7).
//
// Input: raw periods from the detector (q4, 1/16 sample). Output, per raw
// period: how many wheel turns (or teeth) it spans, and whether a period is
// accepted (with its value) or the raw one rejected.
//
//  * |p - ref| <= ref/8                  accepted, 1 turn; ref follows it.
//  * |p - k ref| <= k ref/16, k = 2, 3   a lost crossing: raw p rejected, k
//                                        turns credited, p/k accepted. The
//                                        paper drops such periods and loses
//                                        the distance; we count it.
//  * p < ref/3 or p < min_period         a fragment (spurious crossing pair):
//                                        held and merged with what follows.
//  * otherwise                           rejected, 1 turn credited (every
//                                        confirmed fall-to-fall interval is
//                                        one turn), and a candidate for a new
//                                        level: kAdopt consistent candidates
//                                        in a row make it the level (a robot
//                                        that starts pushing an object really
//                                        is slower; paper Fig. 7).
// The paper adapts after "depth of the averaging filter" errors; we adopt
// after kAdopt = 2 consistent ones, because the level is only ever taken
// from periods that agree with each other within 1/8, which an isolated
// wrong period cannot do.
#pragma once

#include "fixed.hpp"
#include "params.hpp"

namespace glint {

template <typename Cfg>
struct PlausibilityFilter {
  uint16_t ref;    ///< accepted period level, q4; 0 = none yet
  uint16_t cand;   ///< candidate new level, q4
  uint16_t frag;   ///< pending fragment time, q4 (0 = none)
  uint8_t cand_n;  ///< consistent candidates seen

  struct Out {
    uint8_t turns;     ///< turns (teeth) credited now: 0..3
    uint16_t accepted; ///< accepted period, q4; 0 = none
    uint16_t rejected; ///< rejected raw period, q4; 0 = none
    bool adopted;      ///< the level jumped (averaging filter restarts)
  };

  void init() { ref = cand = frag = 0; cand_n = 0; }

  static GLINT_ALWAYS_INLINE bool near(uint16_t p, uint16_t level) {
    return abs_diff(p, level) <= uint16_t(level >> Cfg::kAcceptShift);
  }

  /// `interrupted`: a stall or an undriven interval lies inside p (the
  /// wheel stopped, so p is one turn of no particular duration).
  /// min_q4/max_q4: plausible range; nothing outside is ever accepted.
  /// Overflow: q4 values are < 2^16; k*ref and sums are formed in 32 bits.
  Out feed(uint16_t p, bool interrupted, uint16_t min_q4, uint16_t max_q4) {
    Out o = {1, 0, 0, false};
    if (interrupted) {
      frag = 0;
      cand_n = 0;
      o.rejected = p;
      return o;
    }
    const uint16_t third = uint16_t((uint32_t(ref) * 21846u) >> 16);
    if (p < min_q4 || p < third) {  // fragment: wait for the rest of the turn
      const uint32_t f = uint32_t(frag) + p;
      frag = f > 0xFFFFu ? 0xFFFFu : uint16_t(f);
      if (ref && near(frag, ref)) {
        o.accepted = frag;
        frag = 0;
        return o;
      }
      if (ref && frag > ref + (ref >> Cfg::kAcceptShift)) {  // fragments that add up to nothing
        o.rejected = frag;
        frag = 0;
        return o;
      }
      o.turns = 0;
      return o;
    }
    if (frag) {  // a fragment before this period belongs to the same turn
      const uint32_t s = uint32_t(frag) + p;
      frag = 0;
      p = s > 0xFFFFu ? 0xFFFFu : uint16_t(s);
    }
    if (ref && near(p, ref)) {
      ref = uint16_t(ref + ((int16_t)(p - ref) >> 1));
      cand_n = 0;
      return accept(o, p, min_q4, max_q4);
    }
    if (ref) {
      for (uint8_t k = 2; k <= 3; ++k) {
        const uint32_t kr = uint32_t(ref) * k;
        const uint32_t tol = kr >> Cfg::kMultipleShift;
        const uint32_t d = p > kr ? p - kr : kr - p;
        if (d <= tol) {
          o.turns = k;
          o.rejected = p;
          const uint16_t each = k == 2 ? uint16_t(p >> 1) : uint16_t((uint32_t(p) * 21846u) >> 16);
          if (each >= min_q4 && each <= max_q4) o.accepted = each;
          cand_n = 0;
          return o;
        }
      }
    }
    // A candidate for a new level.
    if (cand_n && near(p, cand)) {
      cand = uint16_t((uint32_t(cand) + p) >> 1);
      if (++cand_n >= Cfg::kAdopt && cand >= min_q4 && cand <= max_q4) {
        ref = cand;
        cand_n = 0;
        o.adopted = true;
        return accept(o, p, min_q4, max_q4);
      }
    } else {
      cand = p;
      cand_n = 1;
    }
    o.rejected = p;
    return o;
  }

 private:
  static Out accept(Out o, uint16_t p, uint16_t min_q4, uint16_t max_q4) {
    if (p >= min_q4 && p <= max_q4) o.accepted = p;
    else o.rejected = p;
    return o;
  }
};

/// Averaging filter (paper §4): exponential average of accepted periods with
/// depth 2^kAvgShift, shifts only. State acc = average << kAvgShift in q4:
/// acc <= max_period*16 << 3 = 400*16*8 = 51200 < 2^16 for max_period <= 511.
template <typename Cfg>
struct AveragingFilter {
  uint16_t acc;  ///< average period, q4 << kAvgShift; 0 = none yet
  void init() { acc = 0; }
  void restart(uint16_t p) { acc = uint16_t(p << Cfg::kAvgShift); }
  void add(uint16_t p) {
    if (!acc) restart(p);
    else acc = uint16_t(acc - (acc >> Cfg::kAvgShift) + p);
  }
  uint16_t value_q4() const { return uint16_t(acc >> Cfg::kAvgShift); }
};

}  // namespace glint
