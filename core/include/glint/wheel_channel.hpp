// glint/wheel_channel.hpp — one wheel's odometry pipeline, one ADC sample at a time.
//
//   adc -> Conditioner (median 3, slew gate, tooth-matched boxcar) -> y16
//       -> PeriodDetector (CSP: Schmitt trigger on an adaptive envelope;
//          wheel mode: every 4th sample)
//       -> PlausibilityFilter (accept / bridge lost crossings / merge
//          fragments / complement pairs / adopt a new level)
//       -> AveragingFilter (depth 8) and Odometer (turn-anchored goneDistance)
//   and the stall detector: a driven wheel is stalled when no crossing came
//   for an expected period while the window (current + previous 128-sample
//   block) moved less than range/8 (at least 3 counts), or, with little
//   movement, when no crossing came for 2.5 expected periods.
//
// The per-sample path is a median, a gate and a ring update; on every 4th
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
    // Power-on is a rest without drive: the first drive is a spin-up (two
    // expected periods before a stall), as after any undriven rest.
    flags_ = uint8_t(kStarting | kDriveOff);
  }

  /// One ADC sample (0..2^adc_bits-1; larger values saturate) and whether the
  /// motor is driven now. Returns event:: bits for this sample.
  ///
  /// The common path is leaf code (on AVR: no call-saved register, no stack
  /// frame); everything rarer leaves it through a tail call.
  uint8_t update(uint16_t adc, bool driven) {
    // 10-bit input is rounded to 8-bit counts; the pipeline's resolution
    // comes from smoothing, and all thresholds are in 8-bit counts.
    if (Params::adc_bits() > 8) adc = uint16_t((adc + 2u) >> 2);
    const uint8_t x = uint8_t(adc >> 8) ? uint8_t(255) : uint8_t(adc);  // (8-bit test: one TST on AVR)
    if (GLINT_UNLIKELY(!cond_.seeded())) return first_sample(x, driven);
    cond_.push(x);
    const uint16_t t = ++det_.t;
    // The boxcar's output has no content above fs/L (L >= 2): the detector
    // runs on every 2^kDecimateShift-th sample. The samples in between
    // carry the deferred work (the period just measured, block ends, the
    // boxcar length), so it never meets a crossing.
    if (Cfg::kDecimateShift && low_bits<(1u << Cfg::kDecimateShift) - 1u>(t)) {
      if (flags2_ & kPendingAny) return deferred(t);
      return 0;
    }
    const int16_t y = Cfg::kMode == Mode::Wheel ? cond_.mean16() : cond_.detail16();
    if (y > b_hi_) b_hi_ = y;
    if (y < b_lo_) b_lo_ = y;
    // (need and driven share a byte: the arguments stay in call-clobbered
    // registers, so this is a tail call on AVR. detect_work() reads the
    // previous sample before it stores y.)
    if (const uint8_t need = det_.pre_step(y)) return detect_work(y, uint8_t(need | (driven ? kDrivenArg : 0)));
    det_.prev = y;
    if (!Cfg::kDecimateShift && (flags2_ & kPendingAny)) return deferred_then_checks(t, driven);
    // Drive changes, and every 8th sample a block end or (no crossing for
    // kMinLate, the shortest expected period, at least) the stall check
    // (after_detect() sorts the latter out).
    if (!driven || (flags_ & kDriveOff)) return checks(0, driven);
    if (!low_bits<7>(t)) return after_detect(0, driven);
    return 0;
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
  /// The detector's latest conditioned sample and the envelope's low end,
  /// y16 (1/16 count; the high end is env_lo16() + amplitude16()): the
  /// wheel's phase within a turn (WheelPhase).
  int16_t level16() const { return det_.prev; }
  int16_t env_lo16() const { return det_.lo; }

 private:
  static_assert(Cfg::kDecimateShift <= 2, "the detector runs on every sample, every 2nd or every 4th");
  enum : uint8_t { kStalled = 1, kInterrupted = 2, kSecondHalf = 4, kStarting = 16, kDriveOff = 32,
                   kEnvFall = 64, kRatePending = 128 };
  /// Deferred work (flags2_): the period measured at the last fall (or the
  /// pseudo period before the first), a block end, a new boxcar length.
  static const uint8_t kDrivenArg = 0x80;
  /// Decimated, the confirmation's envelope update (kPendEnv; kEnvFall in
  /// flags_ says which) and the period's odometer part wait too: the turns
  /// to credit in bits 4..6 (kRatePending in flags_).
  enum : uint8_t { kPendPeriod = 1, kPendPseudo = 2, kPendBlock = 4, kPendLen = 8, kCreditShift = 4,
                   kPendOdo = 0x70, kPendEnv = 128, kPendingAny = 0xFF };

  /// t & M for a mask M < 256, in 8 bits (avr-gcc widens `uint8_t(t) & M`
  /// to 16 bits: two instructions more on every sample).
  template <unsigned M>
  static GLINT_ALWAYS_INLINE uint8_t low_bits(uint16_t t) {
    static_assert(M < 256, "8-bit mask");
    return uint8_t(uint8_t(t) & uint8_t(M));
  }

  /// How long without a crossing is late: one expected period (the
  /// odometer's rate, or a default), at least kMinLate samples (a tooth
  /// period is far shorter than the 128-sample window that judges a stop),
  /// doubled while the wheel spins up after an undriven rest.
  GLINT_ALWAYS_INLINE uint16_t expect() const { return expect(period_samples()); }
  /// expect() from period_samples() = e.
  GLINT_ALWAYS_INLINE uint16_t expect(uint16_t e) const {
    if (!(flags_ & kStarting)) return e;
    // Spinning up from rest: two expected periods, at least Cfg::kSpinUpSamples.
    const uint16_t s = uint16_t(e << 1);
    return s < Cfg::kSpinUpSamples ? uint16_t(Cfg::kSpinUpSamples) : s;
  }
  /// Expected samples per period (rate or default), at least kMinLate.
  GLINT_ALWAYS_INLINE uint16_t period_samples() const {
    static_assert(Cfg::kMinLate > 0, "rate 0 (none yet) must be below kMinLate");
    // = max(rate ? rate : kDefaultPeriod, kMinLate), with one compare.
    const uint16_t e = odo_.rate;
    if (e >= Cfg::kMinLate) return e;
    return (!e && Cfg::kDefaultPeriod > Cfg::kMinLate) ? uint16_t(Cfg::kDefaultPeriod) : uint16_t(Cfg::kMinLate);
  }

  /// Window (current + previous block) range and the stall threshold, y16.
  GLINT_ALWAYS_INLINE int16_t window_range() const { return int16_t(max_of(b_hi_, p_hi_) - min_of(b_lo_, p_lo_)); }
  GLINT_ALWAYS_INLINE int16_t stall_threshold() const {
    const int16_t r = det_.learned() ? sar_i16<Cfg::kStallAmpShift>(det_.range()) : int16_t(0);
    return r < Cfg::kStallFloor * 16 ? int16_t(Cfg::kStallFloor * 16)
                                      : (r > Cfg::kStallCap * 16 ? int16_t(Cfg::kStallCap * 16) : r);
  }

  /// Driven, learned or not, no crossing for an expected period: stalled?
  GLINT_NOINLINE uint8_t check_stall() {
    const uint8_t f = flags_;
    if (f & kStalled) return 0;
    const int16_t wr = window_range();
    uint8_t set = kStalled | kInterrupted;  // resting: the period that ends this spans a stop
    if (!det_.learned()) {
      // Never moved enough to learn (blocked since power-on): the window
      // still shows whether anything moves at all.
      if (wr >= int16_t(2 * 16 * Cfg::kStallFloor)) return 0;
    } else {
      const int16_t thr = stall_threshold();
      if (wr >= thr) {
        // Moving a little but not turning (vibration of a blocked wheel, or a
        // deep dip): reported, but the next period is still judged on its
        // length, since crossings may only have been lost.
        if (wr >= int16_t(thr << 1)) return 0;
        // Spinning up from rest (kStarting) the wheel turns slowly and its
        // window moves little: the timeout doubles with expect().
        // e <= 2 * kMaxPeriodLimit: e * kStallTimeoutQ2 fits 16 bits.
        static_assert(uint32_t(Cfg::kStallTimeoutQ2) * 2u * kMaxPeriodLimit < 65536u, "16-bit stall timeout");
        const uint16_t since = uint16_t(det_.t - det_.t_cross);
        if (since < uint16_t(uint16_t(expect() * Cfg::kStallTimeoutQ2) >> 2)) return 0;
        set = kStalled;
      }
    }
    flags_ = uint8_t(f | set);
    return event::kStallStart;
  }

  /// The first sample seeds the filters, then runs as any other (the
  /// argument is scaled back to the input range: update() rounds it to x).
  GLINT_NOINLINE uint8_t first_sample(uint8_t x, bool driven) {
    cond_.seed(x);
    return update(uint16_t(uint16_t(x) << (Params::adc_bits() - 8)), driven);
  }


  /// The checks after a detector sample, as on the common path.
  GLINT_NOINLINE uint8_t after_detect(uint8_t ev, bool driven) {
    if (!driven || (flags_ & kDriveOff)) return checks(ev, driven);
    const uint16_t t = det_.t;
    if (!low_bits<7>(t)) {
      if (!low_bits<Cfg::kBlock - 1>(t)) flags2_ |= kPendBlock;  // ends on the next sample
      else if (uint16_t(t - det_.t_cross) >= Cfg::kMinLate) return checks(ev, driven);
    }
    return ev;
  }

  /// The detector's rare paths (below the mid level in the high state, or
  /// past thr_hi in the low state), then the checks.
  /// `nd`: Det::kNeed* | kDrivenArg if driven.
  GLINT_NOINLINE uint8_t detect_work(int16_t y, uint8_t nd) {
    const int16_t p = det_.prev;  // the previous detector sample
    det_.prev = y;
    const bool driven = (nd & kDrivenArg) != 0;
    const uint16_t since = uint16_t(det_.t - det_.t_cross);  // (before confirm() moves t_cross)
    const uint8_t d =
        (!(nd & Det::kNeedHigh) || det_.template on_high<Cfg::kDecimateShift>(y, p)) ? det_.confirm(odo_.rate) : 0;
    uint8_t ev = 0;
    if (d) {
      if (Cfg::kDecimateShift) {
        // The envelope update (kEnvFall: which half) and the period wait
        // for the next (skipped) samples; on_crossing()'s flags in the same
        // read-modify-write.
        flags2_ |= uint8_t(kPendEnv | ((d & Det::kPseudoOut)   ? kPendPseudo
                                       : (d & Det::kPeriodOut) ? kPendPeriod
                                                               : 0));
        const uint8_t f = flags_;
        ev = (f & kStalled) ? uint8_t(event::kStallEnd) : uint8_t(0);
        // a rise: half a turn since the fall
        // A crossing ends the spin-up allowance (kStarting), unless it
        // comes within kMinLate samples of the drive's start (t_cross is
        // set there): a wheel that rested just short of a crossing
        // confirms it after a fraction of a millimetre and is still
        // spinning up; without its allowance it was reported stalled
        // 0.17 s into a move while turning at 25 rad/s (a calibrated
        // paper-78 in MotionClosedLoop.ReversalsCommandedOnDoneWaitForTheRest's
        // chain, traced during development: 2 of its 80 commands stalled
        // without this rule). Wheel mode only: the undecimated tooth mode
        // (on_crossing) has no closed-loop user yet and keeps the old rule.
        const uint8_t keep = (since < Cfg::kMinLate) ? uint8_t(f & kStarting) : uint8_t(0);
        flags_ = uint8_t((f & ~(kStarting | kStalled | kEnvFall)) | keep | ((d & Det::kFall) ? kEnvFall : kSecondHalf));
      } else {
        det_.settle(d);
        ev = on_crossing(d);
      }
    }
    else if (!Cfg::kDecimateShift && (flags2_ & kPendingAny)) ev = deferred(det_.t);
    // As on the common path: checks() only when it has work (after a
    // crossing the stall check has none: t_cross = t).
    return after_detect(ev, driven);
  }

  /// Undecimated (tooth mode): deferred work on a sample without a crossing.
  GLINT_NOINLINE uint8_t deferred_then_checks(uint16_t t, bool driven) {
    return checks(deferred(t), driven);
  }

  /// Stall detector, on the detector's samples. While the motor is not
  /// driven a stall ends and the wheel may coast and rest anywhere (the
  /// detector keeps counting its crossings); once driven again the crossing
  /// clock restarts and the wheel gets two expected periods to spin up. A
  /// stall ends on the next crossing (on_crossing). The start is checked
  /// every 8th sample (6.7 ms): the stall's window needs 128 samples anyway.
  GLINT_NOINLINE uint8_t checks(uint8_t ev, bool driven) {
    const uint16_t t = det_.t;
    const uint8_t f = flags_;
    if (!driven) {
      // Undriven, the wheel coasts down and rests: the period that ends
      // this spans it (a slower turn or a stop, never lost crossings of the
      // driven speed), so it is credited as the one turn it is.
      flags_ = uint8_t((f | kStarting | kDriveOff | kInterrupted) & ~kStalled);
      if (f & kStalled) ev |= event::kStallEnd;
    } else if (f & kDriveOff) {
      det_.t_cross = t;  // driven again: the stall clock starts now, not at the last crossing
      flags_ = uint8_t(f & ~kDriveOff);
    }
    if (!low_bits<7>(t)) {
      if (!low_bits<Cfg::kBlock - 1>(t)) flags2_ |= kPendBlock;  // ends on the next sample
      else if (driven) {
        // expect() >= kMinLate: the cheap compare first (right after a
        // crossing, since = 0, nothing else is needed).
        const uint16_t since = uint16_t(t - det_.t_cross);
        if (since >= Cfg::kMinLate && since >= expect()) ev |= check_stall();
      }
    }
    return ev;
  }

  /// Undecimated: a confirmed crossing (detect_work() has the decimated
  /// version, which defers the period to the next samples; C++14 has no
  /// if constexpr, so this is compiled for it too, and not called).
  uint8_t on_crossing(uint8_t d) {
    const uint8_t stall_end = (flags_ & kStalled) ? uint8_t(event::kStallEnd) : uint8_t(0);
    flags_ = uint8_t(flags_ & ~(kStarting | kStalled));
    if (!(d & Det::kFall)) flags_ |= kSecondHalf;  // a rise: half a turn since the fall
    return uint8_t(stall_end | on_period(d, det_.period()));
  }

  /// The period just measured (d: Det::kPseudoOut or kPeriodOut) through
  /// the plausibility and averaging filters. Undecimated, the odometer
  /// follows at once (credit()); decimated, on a later skipped sample.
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
    if (r & Filt::kRejected) {
      rejected_ = raw;
      ev |= event::kRejected;
    }
    if (r & Filt::kAccepted) {
      ev |= event::kPeriod;
      if (r & Filt::kAdopted) avg_.restart(p);
      else avg_.add(p);
    }
    const uint8_t k = r & Filt::kTurnsMask;  // accepted implies k >= 1
    static_assert(Filt::kTurnsMask == 7, "three bits of flags2_");
    if (Cfg::kDecimateShift) {
      flags2_ |= uint8_t(k << kCreditShift);
      if (r & Filt::kAccepted) flags_ |= kRatePending;
    } else {
      credit(k, (r & Filt::kAccepted) != 0);
    }
    return ev;
  }

  /// The odometer's part of a period: k turns credited and, for an accepted
  /// period, the new rate. The rate restarts the interpolation from zero
  /// together with the credit that has just set it to zero (t_anchor = t),
  /// so distance() stays monotone.
  /// Decimated, the interpolation restarts where it would have without
  /// the wait: on the sample after the fall (t_cross + 1; a credit adds k
  /// steps, at least the interpolation it replaces, so distance() stays
  /// monotone all the same).
  void credit(uint8_t k, bool rate) {
    const uint16_t tc = Cfg::kDecimateShift ? uint16_t(det_.t_cross + 1u) : det_.t;
    // One inlined credit for both cases (Odometer::credit_and_rate split
    // in two): with a new rate, the credit restarts the interpolation at tc.
    uint16_t rest = 0;
    if (rate) {
      // An accepted level is within [min_q4, max_q4], so the rounded rate
      // is within [min_period, max_period]; the clamps never act, but tell
      // the compiler so (static params: the odometer's 8-bit-quotient
      // division then always applies, and the 16-bit fallback is not built).
      uint16_t n = shr_u16<4>(uint16_t(filt_.ref + 8u));
      if (n < Params::min_period()) n = Params::min_period();
      if (n > Params::max_period()) n = Params::max_period();
      k = odo_.take_rate(k, n, Params::step_q8(), rest);
      flags2_ |= kPendLen;
    }
    if (k || rate) odo_.credit(k, Params::step_q8(), tc, rest);  // (rate set: t_anchor = tc)
    // A credit closes the turn, unless the rise of the next one came before
    // this (decimated) credit: then its second half has begun.
    if (k && (!Cfg::kDecimateShift || !(det_.state & Det::kHigh))) flags_ = uint8_t(flags_ & ~kSecondHalf);
  }

  /// Deferred work, one item per call: on the samples the detector skips
  /// (never a crossing's), or (undecimated) on samples without a crossing.
  /// Order: the period's filters first (kInterrupted is the one it was
  /// measured with), then a block end, then the period's odometer part,
  /// then the boxcar length. A dispatcher: every item is a tail call.
  GLINT_NOINLINE uint8_t deferred(uint16_t t) {
    const uint8_t f2 = flags2_;
    // The envelope first: the next detector sample needs it.
    if (Cfg::kDecimateShift && (f2 & kPendEnv)) return env_step(f2);
    if (Cfg::kDecimateShift && (f2 & (kPendPeriod | kPendPseudo))) {
      // The odometer's part of the previous period still pending (only
      // before a rate exists: the detector's half cycles are not held to
      // rate/8 then) goes first; this period waits one more step.
      if (f2 & kPendOdo) return odo_step(f2);
      return period_step(f2);
    }
    if (f2 & kPendBlock) return end_block(t);
    if (Cfg::kDecimateShift && (f2 & kPendOdo)) return odo_step(f2);
    return len_step(f2);
  }

  GLINT_NOINLINE uint8_t env_step(uint8_t f2) {
    flags2_ = uint8_t(f2 & ~kPendEnv);
    det_.settle((flags_ & kEnvFall) ? uint8_t(Det::kFall) : uint8_t(0));
    return 0;
  }

  GLINT_NOINLINE uint8_t period_step(uint8_t f2) {
    flags2_ = uint8_t(f2 & ~(kPendPeriod | kPendPseudo));
    return on_period((f2 & kPendPseudo) ? uint8_t(Det::kPseudoOut) : uint8_t(Det::kPeriodOut), det_.period());
  }

  GLINT_NOINLINE uint8_t odo_step(uint8_t f2) {
    flags2_ = uint8_t(f2 & ~kPendOdo);
    const uint8_t f = flags_;
    flags_ = uint8_t(f & ~kRatePending);
    credit(uint8_t((f2 >> kCreditShift) & 7u), (f & kRatePending) != 0);
    return 0;
  }

  /// The boxcar follows the level: one tooth period in whole samples (no division).
  GLINT_NOINLINE uint8_t len_step(uint8_t f2) {
    flags2_ = uint8_t(f2 & ~kPendLen);
    // s = one tooth period in whole samples, rounded: (per_tooth_q4 + 8) >> 4.
    uint16_t s;
    if (Cfg::kMode != Mode::Wheel) {
      s = uint16_t((filt_.ref + 8u) >> 4);
    } else if (Params::tooth_recip_q12() <= 512u) {
      // ref < 2^15: with tooth_recip_q12 <= 512 (8 teeth or more) the
      // product's middle bytes hold all of m = (ref * recip) >> 8, and
      // ((m >> 4) + 8) >> 4 = round(m / 256) = (m >> 8) + bit 7 of m
      // (no 16-bit sum that could wrap).
      const uint16_t m = mul16_shr8(filt_.ref, Params::tooth_recip_q12());
      s = uint16_t((m >> 8) + (uint8_t(m) >> 7));
    } else {
      s = uint16_t((uint16_t((uint32_t(filt_.ref) * Params::tooth_recip_q12()) >> 12) + 8u) >> 4);
    }
    cond_.set_len(s > 255 ? uint8_t(255) : uint8_t(s));
    return 0;
  }

  /// Every kBlock samples: learn or relax the detector's envelope from the
  /// window, mark a resting wheel, start a new block. (t = det_.t.)
  GLINT_NOINLINE uint8_t end_block(uint16_t t) {
    flags2_ = uint8_t(flags2_ & ~kPendBlock);
    if (!det_.learned()) learn(t);
    else {
      const uint16_t since = uint16_t(t - det_.t_cross);
      const uint16_t ps = period_samples();
      const bool late = since >= expect(ps);
      if (late || (flags_ & kStarting)) block_late(late, since >= ps);
    }
    odo_.hold(t);
    cond_.end_block();
    p_hi_ = b_hi_;
    p_lo_ = b_lo_;
    b_hi_ = -32768;
    b_lo_ = 32767;
    return 0;
  }

  /// Not learned yet. Moving: the window spans >= 2 x kMinSwing. Motion
  /// began at most at the window's start (or at the first sample, if that
  /// is later).
  GLINT_NOINLINE void learn(uint16_t t) {
    const int16_t whi = max_of(b_hi_, p_hi_), wlo = min_of(b_lo_, p_lo_);
    if (int16_t(whi - wlo) >= 2 * Cfg::kMinSwing) {
      // If the older block was still, motion began in the newer one.
      const uint16_t back = int16_t(p_hi_ - p_lo_) < 2 * Cfg::kMinSwing ? uint16_t(Cfg::kBlock)
                                                                        : uint16_t(2u * Cfg::kBlock);
      det_.start(whi, wlo, t > back ? uint16_t(t - back) : 0);
    }
  }

  /// Late, or not driven (the crossing clock is held then): a window that
  /// barely moves means the wheel rests.
  GLINT_NOINLINE void block_late(bool late, bool one_period) {
    const int16_t thr = stall_threshold();
    const uint8_t f = flags_;
    const int16_t moved = int16_t(b_hi_ - b_lo_);
    if (window_range() < thr) {
      flags_ = uint8_t(f | kInterrupted);  // the wheel rests: the next period spans a stop
    } else if ((f & kStarting) ? (one_period && moved >= int16_t(thr << 1))
                               : (late && moved >= ((f & kStalled) ? int16_t(thr << 1) : thr))) {
      // Moving but not crossing: the envelope is stale. Only if this block
      // moved (a resting wheel's noise must not become the envelope): by
      // the stall threshold once the stall detector has had a clean block
      // to see a stop; twice that while spinning up from rest, already
      // after one expected period (a wheel starting after a pause can
      // turn at a lower level than the envelope it stopped with: with no
      // relax its first turns went uncounted, 2 of the first 3 in the
      // simulator).
      det_.relax(b_hi_, b_lo_);
    }
  }

  // Per-sample state first: on AVR it is then reached with one-instruction
  // displacements from the object pointer (0..63).
  Conditioner<Cfg> cond_;
  int16_t b_hi_, b_lo_;  ///< current block max/min of the conditioned signal, y16
  uint8_t flags_;
  uint8_t flags2_;       ///< kPend* (deferred work)
  PeriodDetector<Cfg> det_;
  Odometer odo_;
  int16_t p_hi_, p_lo_;  ///< previous block, y16
  PlausibilityFilter<Cfg> filt_;
  AveragingFilter<Cfg> avg_;
  uint16_t rejected_;    ///< last rejected raw period, q4
};

typedef WheelChannel<> DefaultWheelChannel;

}  // namespace glint
