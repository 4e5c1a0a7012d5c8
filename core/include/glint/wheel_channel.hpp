// glint/wheel_channel.hpp — one wheel's odometry pipeline, one ADC sample at a time.
//
//   adc -> Conditioner (median 3, range gate, tooth-matched boxcar) -> y16
//       -> PeriodDetector (CSP: Schmitt trigger on an adaptive envelope)
//       -> PlausibilityFilter (accept / split doubles / merge fragments / adopt)
//       -> AveragingFilter (depth 8) and Odometer (turn-anchored goneDistance)
//   and the stall detector (no crossing for an expected period while the
//   signal's recent window moves less than a quarter of its learned range,
//   or no crossing for 2.5 expected periods).
//
// Per-sample work is adds, compares and one 16x8 multiply. Divisions happen
// only on the sample after a new period is accepted (odometer rate, one
// 16/16 division) and on the one after that (boxcar length, one 16/8
// division), never together with a crossing's work.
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
 public:
  /// Must be called before update(). `p` must outlive the channel.
  void init(const ChannelParams& p) {
    p_ = &p;
    cond_.init();
    det_.init();
    filt_.init();
    avg_.init();
    odo_.init();
    b_hi_ = p_hi_ = w_hi_ = -32768;
    b_lo_ = p_lo_ = w_lo_ = 32767;
    blk_n_ = 0;
    warm_ = 0;
    period_ = rejected_ = 0;
    turns_ = 0;
    flags_ = 0;
    learn_t_ = 0;
  }

  /// One ADC sample (0..2^adc_bits-1; larger values saturate) and whether the
  /// motor is driven now. Returns event:: bits for this sample.
  uint8_t update(uint16_t adc, bool driven) {
    // 10-bit input is rounded to 8-bit counts; the pipeline's resolution
    // comes from smoothing, and all thresholds are in 8-bit counts.
    uint16_t v = p_->adc_bits > 8 ? uint16_t((adc + 2u) >> 2) : adc;
    cond_.push(v > 255 ? uint8_t(255) : uint8_t(v));
    if (GLINT_UNLIKELY(warm_ < Cfg::kRing)) {  // boxcar and median still filling
      ++warm_;
      return 0;
    }
    const int16_t y = p_->mode == Mode::Wheel ? cond_.mean16() : cond_.detail16();

    // Window monitor: the current block and the previous two, for the stall
    // detector and the envelope's relax(). w_* spans the two previous blocks.
    if (y > b_hi_) b_hi_ = y;
    if (y < b_lo_) b_lo_ = y;
    const bool block_end = ++blk_n_ == Cfg::kBlock;

    uint16_t raw = 0;
    const uint8_t d = det_.step(y, raw);
    const uint16_t step_du = uint16_t(p_->step_q8 >> 8);
    odo_.tick(step_du);

    uint8_t ev = 0;
    if (GLINT_UNLIKELY(d & PeriodDetector<Cfg>::kLearned)) learn_t_ = uint16_t(det_.t - Cfg::kLearn);
    if (d & PeriodDetector<Cfg>::kFall) {
      if (d & PeriodDetector<Cfg>::kPeriodOut) {
        ev = on_period(raw);
      } else if (!turns_) {
        // First fall: the wheel was moving since the learning window began
        // (plus the warm-up, if learning succeeded at once). Count that time
        // at the first rate (Odometer::backlog), at most two periods.
        odo_.backlog = uint16_t(det_.t - learn_t_ + (learn_t_ == 0 ? Cfg::kRing : 0));
      }
      flags_ = uint8_t(flags_ & ~kInterrupted);
    } else if (flags_ & kPendingRate) {  // deferred: never on a crossing's sample
      flags_ = uint8_t(flags_ & ~kPendingRate);
      const uint16_t n = uint16_t((period_ + 8u) >> 4);
      odo_.set_rate(n, step_du);
      if (odo_.backlog > 2 * n) odo_.backlog = uint16_t(2 * n);
    } else if (flags_ & kPendingLen) {
      flags_ = uint8_t(flags_ & ~kPendingLen);
      cond_.set_len(tooth_samples());
    }

    // Stall detector and envelope relax.
    const uint16_t since = det_.since_cross();
    const uint16_t expect = filt_.ref ? uint16_t((filt_.ref + 8u) >> 4) : Cfg::kDefaultPeriod;
    if (since >= uint16_t(4 * expect)) flags_ |= kInterrupted;  // a gap: the next period spans it
    if (flags_ & kStalled) {
      if (!driven || (d & PeriodDetector<Cfg>::kCrossed)) {
        flags_ = uint8_t(flags_ & ~kStalled);
        ev |= event::kStallEnd;
      }
    }
    if (det_.learned() && since >= expect) {
      const int16_t whi = max_of(b_hi_, w_hi_), wlo = min_of(b_lo_, w_lo_);
      const int16_t wr = int16_t(whi - wlo);
      const int16_t thr = stall_threshold();
      if (!(flags_ & kStalled) && driven &&
          (wr < thr || since >= uint16_t((uint32_t(expect) * Cfg::kStallTimeoutQ2) >> 2))) {
        flags_ |= kStalled | kInterrupted;
        ev |= event::kStallStart;
      } else if (block_end && wr >= ((flags_ & kStalled) ? int16_t(2 * thr) : thr)) {
        det_.relax(whi, wlo);  // moving but not crossing: the envelope is stale
      }
    }
    if (block_end) {
      blk_n_ = 0;
      // Window = the last two complete blocks: w keeps the older one merged
      // in through p*_ (two blocks, 128 samples >= 0.8 turn at P = 160).
      w_hi_ = max_of(b_hi_, p_hi_);
      w_lo_ = min_of(b_lo_, p_lo_);
      p_hi_ = b_hi_;
      p_lo_ = b_lo_;
      b_hi_ = -32768;
      b_lo_ = 32767;
      cond_.end_block();
    }
    return ev;
  }

  uint16_t period_q4() const { return period_; }
  uint16_t rejected_q4() const { return rejected_; }
  uint16_t period_avg_q4() const { return avg_.value_q4(); }
  uint16_t level_q4() const { return filt_.ref; }
  uint32_t distance() const { return odo_.distance(); }
  uint32_t turns() const { return turns_; }
  bool stalled() const { return (flags_ & kStalled) != 0; }
  bool locked() const { return filt_.ref != 0; }
  /// Learned peak-to-peak of the conditioned signal, 1/16 count (0 before learning).
  int16_t amplitude16() const { return det_.learned() ? det_.range() : int16_t(0); }
  uint8_t boxcar_len() const { return cond_.len; }

 private:
  enum : uint8_t { kStalled = 1, kInterrupted = 2, kPendingRate = 4, kPendingLen = 8 };

  uint8_t on_period(uint16_t raw) {
    uint8_t ev = 0;
    const uint16_t min_q4 = uint16_t(p_->min_period << 4), max_q4 = uint16_t(p_->max_period << 4);
    const typename PlausibilityFilter<Cfg>::Out o =
        filt_.feed(raw, (flags_ & kInterrupted) != 0, min_q4, max_q4);
    if (o.turns) {
      odo_.credit(o.turns, p_->step_q8);
      turns_ += o.turns;
    }
    if (o.rejected) {
      rejected_ = o.rejected;
      ev |= event::kRejected;
    }
    if (o.accepted) {
      period_ = o.accepted;
      ev |= event::kPeriod;
      if (o.adopted) avg_.restart(o.accepted);
      else avg_.add(o.accepted);
      flags_ |= kPendingRate | kPendingLen;
    }
    return ev;
  }

  /// One tooth period in whole samples, from the accepted level (16/8 division).
  uint8_t tooth_samples() const {
    const uint16_t per_tooth_q4 =
        p_->mode == Mode::Wheel ? uint16_t(filt_.ref / p_->teeth) : filt_.ref;
    const uint16_t s = uint16_t((per_tooth_q4 + 8u) >> 4);
    return s > 255 ? uint8_t(255) : uint8_t(s);
  }

  int16_t stall_threshold() const {
    return clamp_to<int16_t>(int16_t(det_.range() >> Cfg::kStallAmpShift), Cfg::kStallFloor,
                             Cfg::kStallCap);
  }

  const ChannelParams* p_;
  Conditioner<Cfg> cond_;
  PeriodDetector<Cfg> det_;
  PlausibilityFilter<Cfg> filt_;
  AveragingFilter<Cfg> avg_;
  Odometer odo_;
  int16_t b_hi_, b_lo_;  ///< current block max/min, y16
  int16_t p_hi_, p_lo_;  ///< previous block, y16
  int16_t w_hi_, w_lo_;  ///< previous two blocks merged, y16
  uint16_t period_;      ///< last accepted period, q4
  uint16_t rejected_;    ///< last rejected raw period, q4
  uint32_t turns_;       ///< credited periods (a double counts 2); 2^32 periods > 4 years
  uint16_t learn_t_;     ///< detector clock where the successful learning window began
  uint8_t blk_n_;        ///< samples in the current block
  uint8_t warm_;         ///< warm-up samples seen (< kRing)
  uint8_t flags_;
};

typedef WheelChannel<> DefaultWheelChannel;

}  // namespace glint
