// glint/plausibility_filter.hpp — adaptive plausibility filter (paper §3.1, Fig. 7)
// and the averaging filter (§4).
//
// Input: raw periods from the detector (q4, 1/16 sample). Output, per raw
// period: how many wheel turns (or teeth) it spans, and whether a period is
// accepted or the raw one rejected. ref is the accepted level.
//
//  * |p - ref| <= 3 ref/16         accepted, 1 turn; ref moves half way to p.
//  * |p - k ref| <= k ref/16 (+ k ref >> kMultipleShift2), k = 2..kMaxMultiple
//                                  lost crossings: raw p rejected, k turns
//                                  credited at the level, ref stays. The paper
//                                  drops such a period and loses the distance.
//  * p < ref/2 or p < min_period    a fragment (a spurious crossing pair split
//                                  the turn; the speed cannot double within a
//                                  turn): held, and merged with what follows,
//                                  never credited as a turn on its own.
//  * interrupted (a stall or a rest lies inside p): rejected, 1 turn
//                                  credited, and the level forgotten.
//  * (cand + p)/2 near ref after one refused period
//                                  a shifted crossing: accepted as the mean.
//  * otherwise                     rejected, 1 turn credited (a confirmed
//                                  fall-to-fall interval is one turn), and a
//                                  candidate for a new level: kAdopt consistent
//                                  candidates in a row become the level (a
//                                  robot that starts pushing an object really
//                                  is slower, Fig. 7).
// The paper adapts after "depth of the averaging filter" errors; glint adopts
// after kAdopt = 2, because a level is only taken from periods that agree
// with each other within the acceptance tolerance, which isolated wrong
// periods do not.
#pragma once

#include "fixed.hpp"
#include "params.hpp"

namespace glint {

template <typename Cfg>
struct PlausibilityFilter {
  uint16_t ref;    ///< accepted period level, q4; 0 = none yet
  uint16_t cand;   ///< candidate new level, q4; only ever set to in-range periods and their means
  uint16_t frag;   ///< pending fragment time, q4 (0 = none)
  uint8_t cand_n;  ///< consistent candidates seen

  enum : uint8_t { kTurnsMask = 7, kAccepted = 8, kRejected = 16, kAdopted = 32 };
  static_assert(Cfg::kMaxMultiple <= kTurnsMask, "turns must fit the result bits");

  void init() { zero_bytes(this, sizeof(*this)); }

  /// Acceptance tolerance of a level: level/8 + level/16 (18.75 %, shifts
  /// only; kAcceptShift2 = 0 drops the second term). `l8` = level >> kAcceptShift.
  static GLINT_ALWAYS_INLINE uint16_t tolerance(uint16_t level, uint16_t l8) {
    if (!Cfg::kAcceptShift2) return l8;
    if (Cfg::kAcceptShift2 == Cfg::kAcceptShift + 1) return uint16_t(l8 + shr1_u16(l8));  // (l >> 3) >> 1 = l >> 4
    return uint16_t(l8 + shr_u16<Cfg::kAcceptShift2>(level));
  }

  /// |p - level| <= tolerance(level).
  static GLINT_NOINLINE bool near(uint16_t p, uint16_t level) {
    return abs_diff(p, level) <= tolerance(level, shr_u16<Cfg::kAcceptShift>(level));
  }

  /// Mean of two periods that are both at most max_q4 < 2^15
  /// (kMaxPeriodLimit): the sum fits 16 bits.
  static GLINT_ALWAYS_INLINE uint16_t mean2(uint16_t a, uint16_t b) { return shr1_u16(uint16_t(a + b)); }

  /// A period agreeing with the candidate: kAdopt of them make the level.
  /// cand and p are in range here (cand is only ever set from in-range
  /// periods and their means): mean2() cannot wrap. One copy (two callers).
  GLINT_NOINLINE uint8_t adopt(uint16_t& p) {
    cand = mean2(cand, p);  // the mean of two in-range periods is in range
    if (++cand_n < Cfg::kAdopt) return 1 | kRejected;
    ref = cand;
    cand_n = 0;
    return 1 | kAccepted | kAdopted;
  }

  /// k in 2..kMaxMultiple if |p - k ref| <= k ref/16 (p spans k turns whose
  /// crossings were lost: sideways displacement weakens whole stretches of
  /// peaks, §3.1), else 0. Additions only, in 16 bits.
  uint8_t multiple(uint16_t p) const {
    const uint16_t r = ref;
    if (!r) return 0;
    // The bands k ref +- k b (b = ref/16, or ref/16 + ref/32 = 3/32 ref with
    // kMultipleShift2 = 5) do not overlap while (2k+1) b < ref (k <= 7 for
    // 1/16, k <= 4 for 3/32): where they would, the first k whose band's
    // upper edge reaches p decides (the fewer lost crossings).
    // b <= 3/32 ref < 2^12 and k <= kMaxMultiple: band < 2^15.
    const uint16_t r16 =
        Cfg::kMultipleShift2 ? uint16_t(shr_u16<4>(r) + shr_u16<Cfg::kMultipleShift2>(r)) : shr_u16<4>(r);
    uint16_t kr = r, band = r16;
    for (uint8_t k = 2; k <= Cfg::kMaxMultiple; ++k) {
      if (kr > uint16_t(0xFFFFu - r)) return 0;  // ref < 2^15: k ref stops before it would wrap
      kr = uint16_t(kr + r);
      band = uint16_t(band + r16);  // k ref/16
      uint16_t up = uint16_t(kr + band);
      if (up < kr) up = 0xFFFFu;
      if (p <= up) return p >= uint16_t(kr - band) ? k : uint8_t(0);
    }
    return 0;
  }

  /// One raw period p (q4, < 2^15). `interrupted`: a stall or a gap lies
  /// inside p (one turn of no meaningful duration). Returns the turns
  /// credited (kTurnsMask) | kAccepted | kRejected | kAdopted; `p` is
  /// replaced by the period the bits refer to (merged or halved). Accepted
  /// periods are always within [min_q4, max_q4].
  /// Overflow: ref, p < 2^15 (max_period <= 2047 samples), so 2*ref and
  /// frag + p fit 16 bits.
  GLINT_ALWAYS_INLINE uint8_t feed(uint16_t& p, bool interrupted, uint16_t min_q4, uint16_t max_q4) {
    if (interrupted) {  // after a stop the speed is anyone's guess: acquire anew
      frag = 0;
      cand_n = 0;
      ref = 0;
      return 1 | kRejected;
    }
    const uint16_t rf = ref;
    // A pending fragment belongs to this turn, whether p completes it or is one.
    const uint16_t whole = uint16_t(frag + p);
    if (p < min_q4 || (rf && p < shr1_u16(rf))) {  // fragment: wait for the rest of the turn
      if (whole < min_q4 || (rf && whole < uint16_t(rf - shr_u16<Cfg::kAcceptShift>(rf)))) {
        frag = whole;
        return 0;
      }
      // the fragments make a turn (never credited below min_period)
    }
    p = whole;
    frag = 0;
    const bool in_range = p >= min_q4 && p <= max_q4;  // the level never leaves the range
    uint8_t r;
    if (in_range && rf && near(p, rf)) {
      ref = uint16_t(rf + (int16_t(p - rf) >> 1));
      cand_n = 0;
      r = 1 | kAccepted;
    } else if (Cfg::kCandidateFirst && in_range && cand_n && near(p, cand)) {
      // A second period at the candidate level: adopt it. Checked before
      // the lost-crossing hypothesis, which a stale level would otherwise
      // keep confirming (a level locked at half the period makes every turn
      // look like a double).
      return adopt(p);
    } else if (uint8_t k = multiple(p)) {
      // k lost crossings' worth: k turns at the level (which stays). The
      // raw period becomes the candidate: if the next one agrees with it,
      // the level was wrong, not the crossings.
      if (Cfg::kCandidateFirst && in_range) {
        cand = p;
        cand_n = 1;
      } else {
        cand_n = 0;
      }
      p = ref;
      return uint8_t(k | kRejected | kAccepted);
    } else if (!in_range) {
      cand_n = 0;
      return 1 | kRejected;
    } else if (cand_n == 1 && rf && near(mean2(cand, p), rf)) {
      // The previous period was refused and this one is off the other way by
      // as much: one crossing was shifted (a burst at the mid level), the two
      // turns together are two levels. Their mean is this turn's period.
      p = mean2(cand, p);  // both in range (see adopt()), and so is their mean
      cand_n = 0;
      r = 1 | kAccepted;
    } else if (!Cfg::kCandidateFirst && cand_n && near(p, cand)) {
      // (Candidate first, this was tested above already: p is in range
      // here, and cand and cand_n have not changed since.)
      return adopt(p);
    } else {
      cand = p;
      cand_n = 1;
      return 1 | kRejected;
    }
    return r;
  }
};

/// Averaging filter (paper §4): exponential average of accepted periods with
/// depth 2^kAvgShift, shifts only: avg += (p - avg) >> kAvgShift. avg is a
/// q4 period itself, so it stays between the smallest and the largest
/// period added; periods below 2^15 (kMaxPeriodLimit) keep p - avg in int16_t.
template <typename Cfg>
struct AveragingFilter {
  uint16_t avg;  ///< average period, q4; 0 = none yet
  void restart(uint16_t p) { avg = p; }
  void add(uint16_t p) {
    if (!avg) restart(p);
    else avg = uint16_t(avg + (int16_t(p - avg) >> Cfg::kAvgShift));
  }
  uint16_t value_q4() const { return avg; }
};

}  // namespace glint
