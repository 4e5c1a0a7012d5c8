// glint/period_detector.hpp — the CSP period detector (paper §3, Fig. 4–5, Table 1).
//
// Works on the conditioned signal y16 (1/16 count). The paper's constraints
// map onto a Schmitt trigger with an adaptive envelope hi/lo:
//   C1 (candidates inside the plausibility regions): a Max candidate is only
//      confirmed once the signal has been above mid + h and then falls below
//      mid - h, a Min candidate symmetrically; h = (hi - lo)/8.
//   C2, C3 (alternation, increasing indices): the trigger alternates High/Low.
//   C4 (Max - Min > threshold): h never drops below kMinSwing/2, so every
//      confirmed half cycle swings at least kMinSwing.
// Timing does not use the extremum positions (flat or noisy minima make them
// ambiguous, paper §4.1) but the last downward crossing of the mid level
// before a falling confirmation, interpolated to 1/16 sample: the steepest
// point of the cycle, where noise moves the time least.
//
// Learning (start()) and re-learning (relax()) take the envelope from the
// channel's window of the last 128..256 conditioned samples, which the
// median and the range gate have already cleaned: one spike cannot spoil it
// (the paper learns once from 250 raw samples). After that every confirmed
// half cycle moves hi or lo a quarter of the way to its extreme, so the
// regions follow amplitude and offset drift.
#pragma once

#include "fixed.hpp"
#include "params.hpp"

namespace glint {

template <typename Cfg>
struct PeriodDetector {
  enum : uint8_t { kIdle = 0, kHigh = 1, kLow = 2, kStateMask = 3, kMidSeen = 4, kPseudo = 8 };
  /// step() result bits. kPseudoOut: the "period" runs from the start of the
  /// learning window to the first fall (time the wheel moved before it).
  enum : uint8_t { kCrossed = 1, kFall = 2, kPeriodOut = 4, kPseudoOut = 8 };

  // Per-sample members first (short displacements on AVR).
  int16_t thr_hi;    ///< mid + h, y16 (derived by set_env)
  int16_t thr_lo;    ///< mid - h, y16
  int16_t ext;       ///< extreme of the current half cycle, y16
  int16_t prev;      ///< previous y16
  uint16_t t;        ///< sample clock, advanced by the caller (wraps; periods < 4096 samples)
  uint16_t t_cross;  ///< sample clock at the last confirmed crossing
  uint8_t state;     ///< kIdle/kHigh/kLow | kMidSeen | kPseudo
  int16_t hi, lo;    ///< envelope of y16 (1/16 count); valid once learned
  /// Last downward mid crossing, q4 of the sample clock (wraps with it).
  /// After a falling confirmation it holds the period just measured (the
  /// crossing itself is then fall_q4), until the next mid crossing.
  uint16_t mid_q4;
  uint16_t fall_q4;  ///< timing reference of the last falling confirmation, q4

  void init() { zero_bytes(this, sizeof(*this)); }

  bool learned() const { return (state & kStateMask) != kIdle; }
  /// The period measured at the last falling confirmation, q4 (see mid_q4).
  uint16_t period() const { return mid_q4; }
  int16_t range() const { return int16_t(hi - lo); }

  /// Thresholds from the envelope. |y16| <= 4080, so sums stay in int16_t.
  /// One copy (four callers, none on the per-sample path).
  GLINT_NOINLINE void set_env(int16_t h_, int16_t l_) {
    hi = h_;
    lo = l_;
    const int16_t mid = int16_t((h_ + l_) >> 1);
    int16_t h = sar_i16<Cfg::kHystShift>(int16_t(h_ - l_));
    if (h < Cfg::kMinSwing / 2) h = Cfg::kMinSwing / 2;
    thr_hi = int16_t(mid + h);
    thr_lo = int16_t(mid - h);
  }

  /// Learn: envelope from the window; the signal has been moving since
  /// sample clock `t_motion`, which becomes the pseudo timing reference.
  void start(int16_t whi, int16_t wlo, uint16_t t_motion) {
    set_env(whi, wlo);
    ext = prev;
    // mid() = (whi + wlo) >> 1: the thresholds lie symmetrically around it.
    state = uint8_t((prev > mid() ? kHigh : kLow) | kPseudo);
    fall_q4 = uint16_t(t_motion << 4);
    t_cross = t;
  }

  /// The signal still moves (window range whi-wlo) but has not crossed for
  /// longer than expected: move the envelope half way to the window.
  void relax(int16_t whi, int16_t wlo) { set_env(int16_t((hi + whi) >> 1), int16_t((lo + wlo) >> 1)); }

  /// pre_step() result: which rare path the sample needs (0: none).
  enum : uint8_t { kNeedHigh = 1, kNeedRise = 2 };

  /// One conditioned sample (the caller has advanced t, and stores y in
  /// `prev` after it: the rare path reads the previous sample first): the
  /// common path, two or three compares. A non-zero result names the rare
  /// path to run with the same sample: on_high() and, if it says so,
  /// confirm(), or (kNeedRise) confirm() directly.
  GLINT_ALWAYS_INLINE uint8_t pre_step(int16_t y) {
    const uint8_t st = state;
    if (st & kHigh) {
      if (y > ext) ext = y;
      // on_high() has work only below the mid level (which lies below thr_hi).
      if (y < mid()) return kNeedHigh;
    } else if (st & kLow) {
      if (y < ext) ext = y;
      if (y > thr_hi) return kNeedRise;
    }
    return 0;
  }

  /// The mid level between the thresholds. on_high() has work only below
  /// it (a downward mid crossing, or a falling confirmation below thr_lo).
  GLINT_ALWAYS_INLINE int16_t mid() const { return int16_t((thr_hi + thr_lo) >> 1); }

  /// High state, y below thr_hi: times a downward mid crossing (into
  /// mid_q4). `p` is the previous sample, 2^Shift samples earlier (the
  /// channel decimates the smooth signal). Returns whether y is below
  /// thr_lo: then the falling confirmation is due (confirm()).
  template <uint8_t Shift>
  GLINT_ALWAYS_INLINE bool on_high(int16_t y, int16_t p) {
    const int16_t mid = int16_t((thr_hi + thr_lo) >> 1);
    if (p >= mid && y < mid) {
      // The crossing lies frac4(p-mid, p-y)/16 of a step (2^Shift samples)
      // after the previous step's sample.
      mid_q4 = uint16_t(shl_u16<4>(uint16_t(t - (1u << Shift))) + (frac4(uint16_t(p - mid), uint16_t(p - y)) << Shift));
      state = uint8_t(state | kMidSeen);
    }
    return y < thr_lo;
  }

  /// A confirmation is due: in the high state y fell below thr_lo
  /// (on_high()), in the low state y rose above thr_hi. Returns its step
  /// bits, or 0 if it comes too soon: `rate` is the expected samples per
  /// period (0 = unknown), and a half cycle shorter than rate/8 is noise (a
  /// blocked wheel's jitter across the band, a burst's edge), not a
  /// confirmed Max or Min: it is ignored.
  /// A fall gives kPeriodOut or kPseudoOut: period() is then the time
  /// between this falling reference and the previous one (difference of two
  /// wrapping q4 clocks, exact below 4096 samples).
  GLINT_ALWAYS_INLINE uint8_t confirm(uint16_t rate) {
    if (too_soon(rate)) return 0;
    const uint8_t st = state;
    t_cross = t;
    if (!(st & kHigh)) {  // the rising confirmation
      state = uint8_t(kHigh | (st & kPseudo));  // kMidSeen cleared
      return kCrossed;
    }
    if (!(st & kMidSeen)) mid_q4 = shl_u16<4>(t);
    const uint16_t m = mid_q4;
    mid_q4 = uint16_t(m - fall_q4);  // the period, read by period()
    fall_q4 = m;
    state = kLow;
    return uint8_t(kCrossed | kFall | ((st & kPseudo) ? kPseudoOut : kPeriodOut));
  }

  /// After a confirmation (d: its step bits), before the next sample: the
  /// envelope moves a quarter of the way to the half cycle's extreme, and
  /// the new half cycle's extreme starts at the confirming sample (prev).
  /// The channel runs it at once, or (decimated) on the next skipped sample.
  void settle(uint8_t d) {
    int16_t h = hi, l = lo;
    if (d & kFall) h = int16_t(h + sar_i16<Cfg::kEnvShift>(int16_t(ext - h)));
    else l = int16_t(l + sar_i16<Cfg::kEnvShift>(int16_t(ext - l)));
    set_env(h, l);
    ext = prev;
  }

 private:
  bool too_soon(uint16_t rate) const { return uint16_t(t - t_cross) < shr_u16<3>(rate); }
};

}  // namespace glint
