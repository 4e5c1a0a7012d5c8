// glint/wheel_channel.hpp — one wheel's odometry pipeline, one ADC sample at a time.
//
//   adc -> Conditioner (median 3, slew gate, tooth-matched boxcar) -> y16
//       -> PeriodDetector (CSP: Schmitt trigger on an adaptive envelope;
//          wheel mode: every 2nd sample)
//       -> PlausibilityFilter (accept / bridge lost crossings / merge
//          fragments / complement pairs / adopt a new level)
//       -> AveragingFilter (depth 8) and Odometer (turn-anchored goneDistance)
//   and the stall detector: a driven wheel is stalled when no crossing came
//   for an expected period while the window (current + previous 128-sample
//   block) moved less than range/8 (at least 3 counts), or, with little
//   movement, when no crossing came for 2.5 expected periods.
//
// The per-sample path is a median, a gate and a ring update; on every 2nd
// sample (wheel mode) also one 16x16 multiply, two window compares and two or
// three detector compares. Crossings and periods run in separate functions;
// the odometer rate (one 8-step division), block ends and the boxcar length
// run on the skipped samples (deferred()), never on a crossing's sample.
#pragma once

#include "conditioner.hpp"
#include "fixed.hpp"
#include "odometer.hpp"
#include "params.hpp"
#include "period_detector.hpp"
#include "plausibility_filter.hpp"

namespace glint {

template <typename Cfg = DefaultChannelConfig>
class WheelChannel : private Cfg::Params {
  typedef PeriodDetector<Cfg> Det;
  typedef PlausibilityFilter<Cfg> Filt;
  typedef typename Cfg::Params Params;

 public:
  /// Must be called before update(). Runtime parameters are copied; static
  /// ones (Cfg::Params = StaticParams) ignore `p`. p.mode must be Cfg::kMode.
  void init(const ChannelParams& p) {
    zero_bytes(this, sizeof(*this));
    Params::load(p);
    cond_.init();
    b_hi_ = p_hi_ = -32768;
    b_lo_ = p_lo_ = 32767;
  }

  /// One ADC sample (0..2^adc_bits-1; larger values saturate) and whether the
  /// motor is driven now. Returns event:: bits for this sample.
  uint8_t update(uint16_t adc, bool driven) {
    // 10-bit input is rounded to 8-bit counts; the pipeline's resolution
    // comes from smoothing, and all thresholds are in 8-bit counts.
    if (Params::adc_bits() > 8) adc = uint16_t((adc + 2u) >> 2);
    const uint8_t x = adc > 255 ? uint8_t(255) : uint8_t(adc);
    if (GLINT_UNLIKELY(!cond_.seeded())) first_sample(x);
    cond_.push(x);
    const uint16_t t = ++det_.t;
    // The boxcar's output has no content above fs/L (L >= 2): the detector
    // runs on every 2^kDecimateShift-th sample. The samples in between carry
    // the rare deferred work, so it never meets a crossing.
    if (Cfg::kDecimateShift && (uint8_t(t) & ((1u << Cfg::kDecimateShift) - 1))) {
      if (flags_ & (kPendingLen | kPendingBlock | kPendingRate)) deferred(t);
      return 0;
    }
    const int16_t y = Cfg::kMode == Mode::Wheel ? cond_.mean16() : cond_.detail16();
    if (y > b_hi_) b_hi_ = y;
    if (y < b_lo_) b_lo_ = y;

    const uint8_t d = det_.template step<Cfg::kDecimateShift>(y, odo_.rate);
    uint8_t ev = 0;
    if (d) ev = on_crossing(d);
    else if (!Cfg::kDecimateShift && (flags_ & (kPendingLen | kPendingBlock))) deferred(t);

    // Stall detector. While the motor is not driven a stall ends and the
    // wheel may coast and rest anywhere; once driven again the crossing
    // clock restarts and the wheel gets two expected periods to spin up.
    // A stall ends on the next crossing (on_crossing). The start is checked
    // every 8th sample (6.7 ms): the stall's window needs 128 samples anyway.
    if (!driven) ev |= not_driven();
    else if (flags_ & kDriveOff) drive_on(t);
    if (!(uint8_t(t) & 7)) {
      if (!(uint8_t(t) & (Cfg::kBlock - 1))) flags_ |= kPendingBlock;  // ends on the next sample
      else if (driven && uint16_t(t - det_.t_cross) >= expect()) ev |= check_stall();
    }
    return ev;
  }

  /// Period the odometer uses now (the accepted level), 1/16 sample; 0 = none yet.
  uint16_t period_q4() const { return filt_.ref; }
  /// Last raw period the filter refused, 1/16 sample.
  uint16_t rejected_q4() const { return rejected_; }
  /// Averaging-filter output, 1/16 sample; 0 = none yet.
  uint16_t period_avg_q4() const { return avg_.value_q4(); }
  /// goneDistance, du (1/50 mm). Monotone. Costs a 32/16 division (read it
  /// outside the sample interrupt, or rarely).
  uint32_t distance() const {
    return odo_.distance(det_.t, uint16_t(Params::step_q8() >> 8), (flags_ & kSecondHalf) != 0);
  }
  /// Whole periods credited (the backlog's whole periods included); derived.
  uint32_t turns() const {
    return uint32_t(((uint64_t(odo_.anchor) << 8) + odo_.frac) / Params::step_q8());
  }
  bool stalled() const { return (flags_ & kStalled) != 0; }
  bool locked() const { return filt_.ref != 0; }
  /// Learned peak-to-peak of the conditioned signal, 1/16 count (0 before learning).
  int16_t amplitude16() const { return det_.learned() ? det_.range() : int16_t(0); }
  uint8_t boxcar_len() const { return cond_.len; }

 private:
  enum : uint8_t { kStalled = 1, kInterrupted = 2, kSecondHalf = 4, kPendingLen = 8, kStarting = 16, kDriveOff = 32, kPendingBlock = 64,
                   kPendingRate = 128 };

  /// How long without a crossing is late: one expected period (the
  /// odometer's rate, or a default), at least kMinLate samples (a tooth
  /// period is far shorter than the 128-sample window that judges a stop),
  /// doubled while the wheel spins up after an undriven rest.
  uint16_t expect() const {
    const uint16_t e = period_samples();
    return (flags_ & kStarting) ? uint16_t(e << 1) : e;
  }
  /// Expected samples per period (rate or default), at least kMinLate.
  uint16_t period_samples() const {
    const uint16_t e = odo_.rate ? odo_.rate : Cfg::kDefaultPeriod;
    return e < Cfg::kMinLate ? uint16_t(Cfg::kMinLate) : e;
  }

  /// Window (current + previous block) range and the stall threshold, y16.
  int16_t window_range() const { return int16_t(max_of(b_hi_, p_hi_) - min_of(b_lo_, p_lo_)); }
  int16_t stall_threshold() const {
    const int16_t r = det_.learned() ? int16_t(det_.range() >> Cfg::kStallAmpShift) : int16_t(0);
    return r < Cfg::kStallFloor * 16 ? int16_t(Cfg::kStallFloor * 16)
                                      : (r > Cfg::kStallCap * 16 ? int16_t(Cfg::kStallCap * 16) : r);
  }

  /// Not driven: a stall ends; the wheel may coast and rest anywhere (the
  /// detector keeps counting its crossings).
  GLINT_NOINLINE uint8_t not_driven() {
    const uint8_t f = flags_;
    flags_ = uint8_t((f | kStarting | kDriveOff) & ~kStalled);
    return (f & kStalled) ? uint8_t(event::kStallEnd) : uint8_t(0);
  }

  /// Driven again: the stall clock starts now, not at the last crossing.
  GLINT_NOINLINE void drive_on(uint16_t t) {
    det_.t_cross = t;
    flags_ = uint8_t(flags_ & ~kDriveOff);
  }

  /// Driven, learned or not, no crossing for an expected period: stalled?
  GLINT_NOINLINE uint8_t check_stall() {
    if (flags_ & kStalled) return 0;
    if (!det_.learned()) {
      // Never moved enough to learn (blocked since power-on): the window
      // still shows whether anything moves at all.
      if (window_range() >= int16_t(2 * 16 * Cfg::kStallFloor)) return 0;
      flags_ |= kStalled | kInterrupted;
      return event::kStallStart;
    }
    const int16_t wr = window_range(), thr = stall_threshold();
    const uint16_t since = uint16_t(det_.t - det_.t_cross);
    const uint16_t e = period_samples();
    if (wr < thr) {  // resting: the period that ends this spans a stop
      flags_ |= kStalled | kInterrupted;
      return event::kStallStart;
    }
    if (wr < int16_t(thr << 1) && since >= uint16_t((uint32_t(e) * Cfg::kStallTimeoutQ2) >> 2)) {
      // Moving a little but not turning (vibration of a blocked wheel, or a
      // deep dip): reported, but the next period is still judged on its
      // length, since crossings may only have been lost.
      flags_ |= kStalled;
      return event::kStallStart;
    }
    return 0;
  }

  GLINT_NOINLINE void first_sample(uint8_t x) {
    cond_.seed(x);  // the first sample seeds the filters
  }

  GLINT_NOINLINE uint8_t on_crossing(uint8_t d) {
    const uint16_t raw = det_.period();
    const uint8_t stall_end = (flags_ & kStalled) ? uint8_t(event::kStallEnd) : uint8_t(0);
    flags_ = uint8_t(flags_ & ~(kStarting | kStalled));
    if (!(d & Det::kFall)) flags_ |= kSecondHalf;  // a rise: half a turn since the fall
    return uint8_t(stall_end | on_period(d, raw));
  }

  uint8_t on_period(uint8_t d, uint16_t raw) {
    if (d & Det::kPseudoOut) {
      // Time the wheel moved before the first fall: the odometer counts it
      // at the first rate (Odometer::set_rate).
      odo_.t_anchor = uint16_t(raw >> 4);
      flags_ = uint8_t(flags_ & ~kInterrupted);
      return 0;
    }
    if (!(d & Det::kPeriodOut)) return 0;
    uint8_t ev = 0;
    uint16_t p = raw;
    const uint8_t r = filt_.feed(p, (flags_ & kInterrupted) != 0, uint16_t(Params::min_period() << 4),
                                 uint16_t(Params::max_period() << 4));
    flags_ = uint8_t(flags_ & ~kInterrupted);
    const uint8_t k = r & Filt::kTurnsMask;
    if (k) {
      odo_.credit(k, Params::step_q8(), det_.t);
      flags_ = uint8_t(flags_ & ~kSecondHalf);
    }
    if (r & Filt::kRejected) {
      rejected_ = raw;
      ev |= event::kRejected;
    }
    if (r & Filt::kAccepted) {
      ev |= event::kPeriod;
      if (r & Filt::kAdopted) avg_.restart(p);
      else avg_.add(p);
      // The new rate restarts the interpolation from zero. The credit has
      // just set it to zero (t_anchor = t), so doing this on the very next
      // sample keeps distance() monotone: decimated, that sample is always a
      // skipped one, whose deferred work takes the rate first.
      if (Cfg::kDecimateShift) flags_ |= kPendingRate | kPendingLen;
      else {
        set_rate();
        flags_ |= kPendingLen;
      }
    }
    return ev;
  }

  /// Deferred work, on the samples the detector skips (never a crossing's).
  void set_rate() { odo_.set_rate(uint16_t((filt_.ref + 8u) >> 4), Params::step_q8(), det_.t); }

  GLINT_NOINLINE void deferred(uint16_t t) {
    if (flags_ & kPendingRate) {
      flags_ = uint8_t(flags_ & ~kPendingRate);
      set_rate();
    } else if (flags_ & kPendingBlock) {
      end_block(t);
    } else {
      flags_ = uint8_t(flags_ & ~kPendingLen);
      // One tooth period in whole samples, from the level (no division).
      const uint16_t per_tooth_q4 =
          Cfg::kMode == Mode::Wheel ? uint16_t((uint32_t(filt_.ref) * Params::tooth_recip_q12()) >> 12)
                                    : filt_.ref;
      const uint16_t s = uint16_t((per_tooth_q4 + 8u) >> 4);
      cond_.set_len(s > 255 ? uint8_t(255) : uint8_t(s));
    }
  }

  /// Every kBlock samples: learn or relax the detector's envelope from the
  /// window, mark a resting wheel, start a new block.
  void end_block(uint16_t t) {
    flags_ = uint8_t(flags_ & ~kPendingBlock);
    const int16_t whi = max_of(b_hi_, p_hi_), wlo = min_of(b_lo_, p_lo_);
    const int16_t wr = int16_t(whi - wlo);
    if (!det_.learned()) {
      // Moving: the window spans >= 2 x kMinSwing. Motion began at most at
      // the window's start (or at the first sample, if that is later).
      if (int16_t(whi - wlo) >= 2 * Cfg::kMinSwing) {
        // If the older block was still, motion began in the newer one.
        const uint16_t back = int16_t(p_hi_ - p_lo_) < 2 * Cfg::kMinSwing ? uint16_t(Cfg::kBlock)
                                                                          : uint16_t(2u * Cfg::kBlock);
        det_.start(whi, wlo, t > back ? uint16_t(t - back) : 0);
      }
    } else if (uint16_t(t - det_.t_cross) >= expect() || (flags_ & kStarting)) {
      // Late, or not driven (the crossing clock is held then): a window that
      // barely moves means the wheel rests.
      const int16_t thr = stall_threshold();
      if (wr < thr) {
        flags_ |= kInterrupted;  // the wheel rests: the next period spans a stop
      } else if (!(flags_ & kStarting) && uint16_t(t - det_.t_cross) >= expect() &&
                 int16_t(b_hi_ - b_lo_) >= ((flags_ & kStalled) ? int16_t(thr << 1) : thr)) {
        // Moving but not crossing: the envelope is stale. Only once the stall
        // detector has had a clean block to see a stop (a resting wheel's
        // noise must not become the envelope), and only if this block moved.
        det_.relax(b_hi_, b_lo_);
      }
    }
    odo_.hold(t);
    cond_.end_block();
    p_hi_ = b_hi_;
    p_lo_ = b_lo_;
    b_hi_ = -32768;
    b_lo_ = 32767;
  }

  // Per-sample state first: on AVR it is then reached with one-instruction
  // displacements from the object pointer (0..63).
  Conditioner<Cfg> cond_;
  int16_t b_hi_, b_lo_;  ///< current block max/min of the conditioned signal, y16
  uint8_t flags_;
  PeriodDetector<Cfg> det_;
  Odometer odo_;
  int16_t p_hi_, p_lo_;  ///< previous block, y16
  PlausibilityFilter<Cfg> filt_;
  AveragingFilter<Cfg> avg_;
  uint16_t rejected_;    ///< last rejected raw period, q4
};

typedef WheelChannel<> DefaultWheelChannel;

}  // namespace glint
