// glint/period_detector.hpp — the CSP period detector (paper §3, Fig. 4–5, Table 1).
//
// Works on the conditioned signal y16 (1/16 count). The paper's constraints
// map onto a Schmitt trigger with an adaptive envelope:
//   C1 (candidates inside the plausibility regions): a Max candidate is only
//      confirmed once the signal has been above mid + h and then falls below
//      mid - h, a Min candidate symmetrically; h = (hi - lo)/4, so the regions
//      are the outer quarters of the learned range (paper: outer fifths).
//   C2, C3 (alternation, increasing indices): the trigger alternates High/Low.
//   C4 (Max - Min > threshold): h never drops below kMinSwing/2, so every
//      confirmed half cycle swings at least kMinSwing.
// Timing does not use the extremum positions (flat or noisy minima make them
// ambiguous, paper §4.1) but the last downward crossing of the mid level
// before a falling confirmation, interpolated to 1/16 sample: the steepest
// point of the cycle, where noise moves the time least.
//
// Learning: the first kLearn conditioned samples (after the filters warm up)
// set hi/lo; afterwards every confirmed half cycle moves hi or lo a quarter
// of the way to its extreme, and relax() pulls the envelope towards the
// recent window when the signal moves but stops crossing (amplitude drop,
// offset jump). One spike cannot spoil learning: the conditioner has already
// removed it (median of 3 and range gate).
#pragma once

#include "fixed.hpp"
#include "params.hpp"

namespace glint {

template <typename Cfg>
struct PeriodDetector {
  enum : uint8_t { kLearn = 0, kHigh = 1, kLow = 2, kStateMask = 3, kMidSeen = 4, kHaveFall = 8 };
  /// step() result bits
  enum : uint8_t { kCrossed = 1, kFall = 2, kPeriodOut = 4, kLearned = 8 };

  int16_t hi, lo;     ///< envelope of y16 (1/16 count); valid once learned
  int16_t ext;        ///< extreme of the current half cycle, y16
  int16_t prev;       ///< previous y16
  uint16_t t;         ///< sample clock, samples (wraps; periods < 4096 samples are exact)
  uint16_t t_cross;   ///< sample clock at the last confirmed crossing
  uint16_t mid_q4;    ///< last downward mid crossing, q4 of the sample clock (wraps with it)
  uint16_t fall_q4;   ///< timing reference of the last falling confirmation, q4
  uint8_t state;      ///< kLearn/kHigh/kLow | kMidSeen | kHaveFall
  uint8_t learn_n;    ///< samples learned so far

  void init() {
    hi = -32768;
    lo = 32767;
    ext = prev = 0;
    t = t_cross = 0;
    mid_q4 = fall_q4 = 0;
    state = kLearn;
    learn_n = 0;
  }

  bool learned() const { return (state & kStateMask) != kLearn; }
  int16_t range() const { return int16_t(hi - lo); }
  uint16_t since_cross() const { return uint16_t(t - t_cross); }

  GLINT_ALWAYS_INLINE int16_t hyst() const {
    const int16_t h = int16_t((hi - lo) >> Cfg::kHystShift);
    return h < Cfg::kMinSwing / 2 ? int16_t(Cfg::kMinSwing / 2) : h;
  }

  /// One conditioned sample. On kPeriodOut, `period_q4` receives the time
  /// between this and the previous falling reference (1/16 sample; the
  /// difference of two wrapping q4 clocks, exact below 4096 samples).
  /// Overflow: y16 values are within +-4080, so hi+lo, hi-lo and y-mid stay
  /// inside int16_t.
  GLINT_ALWAYS_INLINE uint8_t step(int16_t y, uint16_t& period_q4) {
    uint8_t out = 0;
    ++t;
    const uint8_t st = state & kStateMask;
    if (GLINT_UNLIKELY(st == kLearn)) {
      if (y > hi) hi = y;
      if (y < lo) lo = y;
      if (++learn_n >= Cfg::kLearn) {
        if (int16_t(hi - lo) >= Cfg::kMinSwing * 2) {
          const int16_t mid = int16_t((hi + lo) >> 1);
          state = y > mid ? kHigh : kLow;
          ext = y;
          t_cross = t;
          out = kLearned;
        } else {  // nothing moving yet: learn again
          hi = -32768;
          lo = 32767;
        }
        learn_n = 0;
      }
      prev = y;
      return out;
    }
    const int16_t mid = int16_t((hi + lo) >> 1);
    const int16_t h = hyst();
    if (st == kHigh) {
      if (y > ext) ext = y;
      if (prev >= mid && y < mid) {
        // Interpolated crossing: it lies frac4(prev-mid, prev-y)/16 of a sample
        // after the previous sample, i.e. (t-1) + frac.
        mid_q4 = uint16_t((uint16_t(t - 1) << 4) + frac4(uint16_t(prev - mid), uint16_t(prev - y)));
        state |= kMidSeen;
      }
      if (y < int16_t(mid - h)) {
        if (!(state & kMidSeen)) mid_q4 = uint16_t(t << 4);
        hi = int16_t(hi + ((ext - hi) >> Cfg::kEnvShift));
        out = kCrossed | kFall;
        if (state & kHaveFall) {
          period_q4 = uint16_t(mid_q4 - fall_q4);
          out |= kPeriodOut;
        }
        fall_q4 = mid_q4;
        state = kLow | kHaveFall;
        ext = y;
        t_cross = t;
      }
    } else {  // kLow
      if (y < ext) ext = y;
      if (y > int16_t(mid + h)) {
        lo = int16_t(lo + ((ext - lo) >> Cfg::kEnvShift));
        state = uint8_t(kHigh | (state & kHaveFall));  // kMidSeen cleared
        ext = y;
        t_cross = t;
        out = kCrossed;
      }
    }
    prev = y;
    return out;
  }

  /// The signal still moves (window range whi-wlo) but has not crossed for
  /// longer than expected: move the envelope half way to the window.
  void relax(int16_t whi, int16_t wlo) {
    hi = int16_t((hi + whi) >> 1);
    lo = int16_t((lo + wlo) >> 1);
    t_cross = t;  // try again after another expected period
  }

  /// Forget the timing reference (the next fall starts a new chain).
  void drop_reference() { state = uint8_t(state & ~kHaveFall); }
};

}  // namespace glint
