// glint/wheel_channel.hpp — one wheel's odometry pipeline, one ADC sample at a time.
//
//   adc -> Conditioner (median 3, range gate, tooth-matched boxcar) -> y16
//       -> PeriodDetector (CSP: Schmitt trigger on an adaptive envelope)
//       -> PlausibilityFilter (accept / split doubles / merge fragments / adopt)
//       -> AveragingFilter (depth 8) and Odometer (turn-anchored goneDistance)
//   and the stall detector: a driven wheel is stalled when no crossing came
//   for an expected period while the window (current + previous 128-sample
//   block) moved less than a quarter of the learned range, or when no
//   crossing came for 2.5 expected periods.
//
// Per-sample work is adds, compares and two 8x8 multiplies. The only
// division is the odometer rate (an 8-step restoring division), on the
// sample after a new period is accepted, never on a crossing's sample.
#pragma once

#include "conditioner.hpp"
#include "fixed.hpp"
#include "odometer.hpp"
#include "params.hpp"
#include "period_detector.hpp"
#include "plausibility_filter.hpp"

namespace glint {

template <typename Cfg = DefaultChannelConfig>
class WheelChannel {
  typedef PeriodDetector<Cfg> Det;
  typedef PlausibilityFilter<Cfg> Filt;

 public:
  /// Must be called before update(). `p` must outlive the channel; its mode
  /// must be Cfg::kMode.
  void init(const ChannelParams& p) {
    zero_bytes(this, sizeof(*this));
    p_ = &p;
    cond_.init();
    b_lo_ = p_lo_ = 255;
  }

  /// One ADC sample (0..2^adc_bits-1; larger values saturate) and whether the
  /// motor is driven now. Returns event:: bits for this sample.
  uint8_t update(uint16_t adc, bool driven) {
    // 10-bit input is rounded to 8-bit counts; the pipeline's resolution
    // comes from smoothing, and all thresholds are in 8-bit counts.
    if (p_->adc_bits > 8) adc = uint16_t((adc + 2u) >> 2);
    cond_.push(adc > 255 ? uint8_t(255) : uint8_t(adc));
    const uint16_t t = ++det_.t;
    if (GLINT_UNLIKELY(!(flags_ & kWarm))) {  // boxcar and median still filling
      if (t < Cfg::kRing) return 0;
      flags_ |= kWarm;
    }
    const int16_t y = Cfg::kMode == Mode::Wheel ? cond_.mean16() : cond_.detail16();

    // Window monitor in counts (tooth mode: offset by 128).
    int16_t yc = int16_t((y >> 4) + (Cfg::kMode == Mode::Wheel ? 0 : 128));
    const uint8_t c = yc < 0 ? uint8_t(0) : (yc > 255 ? uint8_t(255) : uint8_t(yc));
    if (c > b_hi_) b_hi_ = c;
    if (c < b_lo_) b_lo_ = c;

    uint16_t raw = 0;
    const uint8_t d = det_.step(y, raw);
    const uint16_t step_du = uint16_t(p_->step_q8 >> 8);

    uint8_t ev = 0;
    if (d & Det::kPeriodOut) {
      ev = on_period(raw);
      flags_ = uint8_t(flags_ & ~kInterrupted);
    } else if (d & Det::kPseudoOut) {
      // Time the wheel moved before the first fall: counted at the first
      // rate (Odometer::backlog, at most two periods).
      backlog_ = uint16_t(raw >> 4);
      flags_ = uint8_t(flags_ & ~kInterrupted);
    } else if (flags_ & kPendingRate) {  // deferred: never on a crossing's sample
      flags_ = uint8_t(flags_ & ~kPendingRate);
      const bool first = !odo_.rate;
      odo_.set_rate(uint16_t((filt_.ref + 8u) >> 4), step_du);
      if (first) odo_.backlog(backlog_, p_->step_q8);
    } else if (flags_ & kPendingLen) {
      flags_ = uint8_t(flags_ & ~kPendingLen);
      cond_.set_len(tooth_samples());
    }

    // Stall detector. While the motor is not driven the wheel may rest
    // anywhere: the crossing clock restarts, and once driven again the wheel
    // gets two expected periods to spin up and cross.
    if (!driven) {
      det_.t_cross = t;
      flags_ |= kStarting;
    }
    if (d & Det::kCrossed) flags_ = uint8_t(flags_ & ~kStarting);
    const uint16_t since = det_.since_cross();
    const uint16_t expect = filt_.ref ? uint16_t((filt_.ref + 8u) >> 4) : Cfg::kDefaultPeriod;
    if (flags_ & kStalled) {
      if (!driven || (d & Det::kCrossed)) {
        flags_ = uint8_t(flags_ & ~kStalled);
        ev |= event::kStallEnd;
      }
    } else if (driven && det_.learned() && since >= ((flags_ & kStarting) ? uint16_t(expect << 1) : expect)) {
      const uint8_t wr = window_range(), thr = stall_threshold();
      if (wr < thr || (wr < uint8_t(thr << 1) &&
                       since >= uint16_t((uint32_t(expect) * Cfg::kStallTimeoutQ2) >> 2))) {
        flags_ |= kStalled | kInterrupted;
        ev |= event::kStallStart;
      }
    }

    if (!(uint8_t(t) & (Cfg::kBlock - 1))) end_block(t, since >= expect);
    return ev;
  }

  /// Period the odometer uses now (the accepted level), 1/16 sample; 0 = none yet.
  uint16_t period_q4() const { return filt_.ref; }
  /// Last raw period the filter refused, 1/16 sample.
  uint16_t rejected_q4() const { return rejected_; }
  /// Averaging-filter output, 1/16 sample; 0 = none yet.
  uint16_t period_avg_q4() const { return avg_.value_q4(); }
  /// goneDistance, du (1/50 mm). Monotone.
  uint32_t distance() const { return odo_.distance(det_.t, uint16_t(p_->step_q8 >> 8)); }
  /// Credited periods (a double counts 2). 2^32 periods > 4 years.
  uint32_t turns() const { return turns_; }
  bool stalled() const { return (flags_ & kStalled) != 0; }
  bool locked() const { return filt_.ref != 0; }
  /// Learned peak-to-peak of the conditioned signal, 1/16 count (0 before learning).
  int16_t amplitude16() const { return det_.learned() ? det_.range() : int16_t(0); }
  uint8_t boxcar_len() const { return cond_.len; }

 private:
  enum : uint8_t { kStalled = 1, kInterrupted = 2, kPendingRate = 4, kPendingLen = 8, kStarting = 16, kWarm = 32 };

  static int16_t to_y16(uint8_t c) {
    return int16_t((int16_t(c) - (Cfg::kMode == Mode::Wheel ? 0 : 128)) << 4);
  }
  uint8_t window_range() const {
    return uint8_t(max_of(b_hi_, p_hi_) - min_of(b_lo_, p_lo_));
  }
  uint8_t stall_threshold() const {
    const int16_t r = int16_t(det_.range() >> (4 + Cfg::kStallAmpShift));
    return r < Cfg::kStallFloor ? Cfg::kStallFloor : (r > Cfg::kStallCap ? Cfg::kStallCap : uint8_t(r));
  }

  /// Every kBlock samples: learn or relax the detector's envelope from the
  /// window, update the gate's raw envelope, and start a new block.
  void end_block(uint16_t t, bool late) {
    const uint8_t whi = max_of(b_hi_, p_hi_), wlo = min_of(b_lo_, p_lo_);
    const uint8_t wr = uint8_t(whi - wlo);
    if (!det_.learned()) {
      // Moving: the window spans >= 2 x kMinSwing. Motion began at most at
      // the window's start (or at the first sample, if that is later).
      if (int16_t(wr) << 4 >= 2 * Cfg::kMinSwing)
        det_.start(to_y16(whi), to_y16(wlo), t > 2u * Cfg::kBlock ? uint16_t(t - 2u * Cfg::kBlock) : 0);
    } else if (late) {
      const uint8_t thr = stall_threshold();
      if (wr < thr) flags_ |= kInterrupted;  // the wheel rests: the next period spans a stop
      else if (wr >= ((flags_ & kStalled) ? uint8_t(thr << 1) : thr))
        det_.relax(to_y16(b_hi_), to_y16(b_lo_));  // moving but not crossing: the envelope is stale
    }
    odo_.hold(t);
    p_hi_ = b_hi_;
    p_lo_ = b_lo_;
    b_hi_ = 0;
    b_lo_ = 255;
    cond_.end_block();
  }

  uint8_t on_period(uint16_t raw) {
    uint8_t ev = 0;
    uint16_t p = raw;
    const uint8_t r = filt_.feed(p, (flags_ & kInterrupted) != 0, uint16_t(p_->min_period << 4),
                                 uint16_t(p_->max_period << 4));
    const uint8_t k = r & Filt::kTurnsMask;
    if (k) {
      odo_.credit(k, p_->step_q8, det_.t);
      turns_ += k;
    }
    if (r & Filt::kRejected) {
      rejected_ = raw;
      ev |= event::kRejected;
    }
    if (r & Filt::kAccepted) {
      ev |= event::kPeriod;
      if (r & Filt::kAdopted) avg_.restart(p);
      else avg_.add(p);
      flags_ |= kPendingRate | kPendingLen;
    }
    return ev;
  }

  /// One tooth period in whole samples, from the accepted level (no division).
  uint8_t tooth_samples() const {
    const uint16_t per_tooth_q4 =
        Cfg::kMode == Mode::Wheel ? uint16_t((uint32_t(filt_.ref) * p_->tooth_recip_q12) >> 12) : filt_.ref;
    const uint16_t s = uint16_t((per_tooth_q4 + 8u) >> 4);
    return s > 255 ? uint8_t(255) : uint8_t(s);
  }

  const ChannelParams* p_;
  PeriodDetector<Cfg> det_;
  PlausibilityFilter<Cfg> filt_;
  Odometer odo_;
  AveragingFilter<Cfg> avg_;
  uint16_t rejected_;  ///< last rejected raw period, q4
  uint16_t backlog_;   ///< samples moved before the first fall, until the first rate
  uint32_t turns_;     ///< credited periods
  uint8_t b_hi_, b_lo_;  ///< current block max/min of the conditioned signal, counts
  uint8_t p_hi_, p_lo_;  ///< previous block, counts
  uint8_t flags_;
  Conditioner<Cfg> cond_;  ///< last: its ring is the largest member
};

typedef WheelChannel<> DefaultWheelChannel;

}  // namespace glint
