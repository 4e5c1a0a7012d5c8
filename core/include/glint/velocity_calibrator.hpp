// glint/velocity_calibrator.hpp — the linear differential velocity
// controller of paper §4, Fig. 10: corrects the left and right PWM so both
// wheels turn with the same period (differential velocity) and that period is
// the selected speed's target (absolute velocity).
//
// Plant model behind the control law: a DC motor's wheel speed is nearly
// proportional to its duty above a friction offset, and the period is the
// inverse of the speed: P ~ 1 / (duty - offset). For a period error
// e = P - T, the duty that gives T is (duty - offset) x P / T, so one update
//     duty += (duty - offset) x e / T x gain            (velocity form)
// moves a fraction `gain` of the way there. The gain is low (1/4 per update
// while calibrating, 1/8 while running) because the period a wheel reports
// lags its duty by the motor's mechanical time constant (~0.2 s, two or
// three periods at P = 120): a higher gain overshoots and oscillates. It runs once per new period of a
// wheel (about 10 Hz per wheel at P = 120), never per sample. The error
// combines the wheel's own absolute error and half the differential error
// against the other wheel's latest period (the wheels pull together first):
//     e_w = (P_w - T_w) / 4 + ((P_w - m_w) - (P_o - m_o)) / 4
// m_w is the wheel's manual correction (samples per turn, paper §4.1) and
// T_w = P*(speed) + m_w - bias_w (bias: the motion controller's heading trim).
// Anti-windup: the state IS the duty (velocity form), clamped to
// [duty_min, duty_max]; saturation never accumulates a hidden integral.
// Rate limit: one update changes the duty by at most 1/32 of its value, so
// the period moves by ~3 % per turn at most: always inside the plausibility
// filter's acceptance (3/16), which would otherwise hold the old level for
// two or three turns and turn the loop's delay into an oscillation. It also
// bounds the effect of a single wrong period.
#pragma once

#include "calibration_record.hpp"
#include "fixed.hpp"

namespace glint {

/// Compile-time tuning. Units: duty_q8 = PWM counts x 256 (8-bit timer).
struct DefaultCalibratorConfig {
  static constexpr uint16_t kDutyMin = 20u << 8;    ///< lowest duty ever commanded, duty_q8 (8 % of full)
  static constexpr uint16_t kDutyMax = 255u << 8;   ///< full PWM, duty_q8
  static constexpr uint16_t kOffset = 20u << 8;     ///< friction offset of the plant model, duty_q8
  static constexpr uint8_t kGainShiftCal = 0;       ///< calibrating: the combined error x 2^-0 (1/4 own, 1/4 diff)
  static constexpr uint8_t kGainShiftRun = 1;       ///< running auto-correction: half that
  static constexpr int32_t kDiffWeight = 0;         ///< differential error weight, quarters (0..4)
  static constexpr uint8_t kSettleTurns = 8;        ///< smoothed |e| <= 1 sample for this many updates of each wheel = settled
};

template <typename Cfg = DefaultCalibratorConfig>
class VelocityCalibrator {
 public:
  enum Mode : uint8_t { kRun = 0, kCalibrate = 1 };

  /// The record is the caller's (RAM copy of the EEPROM one; CMSIS style:
  /// the calibrator keeps no pointer to it, so its owner can be copied):
  /// select() reads a speed's duties and the manual corrections from it,
  /// store() writes the current duties back.
  void init(const CalibrationRecord& rec) {
    mode_ = kRun;
    select(rec, 0);
  }
  /// Select speed 0..9 (P = 90 ... 160): duties and manual corrections
  /// from the record.
  void select(const CalibrationRecord& rec, uint8_t speed) {
    if (speed >= SpeedTable::kSpeeds) speed = SpeedTable::kSpeeds - 1;
    speed_ = speed;
    for (uint8_t w = 0; w < 2; ++w) {
      manual_[w] = rec.manual[w];
      duty_[w] = clamp(rec.duty_q8[speed][w]);
      last_q4_[w] = 0;
      settled_[w] = 0;
      bias_q4_[w] = 0;
      ema_q4_[w] = 0;
    }
  }
  uint8_t speed() const { return speed_; }
  void set_mode(Mode m) { mode_ = m; }
  /// Heading trim from the motion controller: shortens wheel w's target
  /// period by bias (1/16 sample; +-32 samples at most).
  void set_bias_q4(uint8_t w, int16_t bias) {
    bias_q4_[w] = bias > 512 ? int16_t(512) : bias < -512 ? int16_t(-512) : bias;
  }

  /// Target period of wheel w, 1/16 sample (<= (160 + 127 + 32) x 16 < 2^13).
  int16_t target_q4(uint8_t w) const {
    return int16_t(int16_t(SpeedTable::target_period(speed_) + manual_[w]) * 16 - bias_q4_[w]);
  }

  /// A new accepted period of wheel w (the channel's period_q4(), 1/16
  /// sample). Division: one 32/16 per call (a new period, ~10 Hz).
  void on_period(uint8_t w, uint16_t period_q4) {
    const uint8_t o = uint8_t(w ^ 1u);
    const int16_t T = target_q4(w);
    // A period off the target by more than a factor 2 is not this speed's
    // control error but a pipeline still acquiring the level after a start
    // (a spin-up period adopted as the level, or lost crossings): acting on
    // it runs away (the duty rises, the true period falls, the filter merges
    // the short ones as fragments and still reports a long one). Ignored.
    if (int32_t(period_q4) > 2 * int32_t(T) || 2 * int32_t(period_q4) < int32_t(T)) return;
    // |e terms| < 2^15: periods are < 2^15 q4 (kMaxPeriodLimit 2047 x 16).
    int32_t e = int32_t(period_q4) - T;  // own error (x 1/4 below)
    if (last_q4_[o]) {
      const int32_t diff = (int32_t(period_q4) - manual_[w] * 16) -
                           (int32_t(last_q4_[o]) - manual_[o] * 16);
      e += diff * Cfg::kDiffWeight / 4;  // x 1/4 below
    }
    last_q4_[w] = period_q4;
    // Clamp |e| to 2 T (a period error of a whole target is already a
    // full-scale correction; more is an outlier).
    if (e > int32_t(T) * 2) e = int32_t(T) * 2;
    if (e < -int32_t(T) * 2) e = -int32_t(T) * 2;
    const int32_t eff = int32_t(duty_[w]) - int32_t(Cfg::kOffset) > 256 ? int32_t(duty_[w]) - int32_t(Cfg::kOffset) : 256;
    // eff < 2^16, |e| <= 2 T < 2^14: |eff x e| < 2^30 fits int32.
    int32_t step = (eff * e) / (int32_t(T) * 4);
    step >>= (mode_ == kCalibrate ? Cfg::kGainShiftCal : Cfg::kGainShiftRun);
    const int32_t lim = int32_t(duty_[w] >> 5);  // one update moves at most 1/32
    if (step > lim) step = lim;
    if (step < -lim) step = -lim;
    duty_[w] = clamp_i32(int32_t(duty_[w]) + step);
    // Settled: the own error, smoothed over ~4 periods (a turn's period
    // jitters by a sample or two: glue arcs, tooth irregularities, noise),
    // within one sample (16 q4) for kSettleTurns consecutive updates.
    int32_t own = int32_t(period_q4) - T;  // |own| < 2^15
    if (own > 1024) own = 1024;
    if (own < -1024) own = -1024;
    ema_q4_[w] = int16_t(ema_q4_[w] + ((own - ema_q4_[w]) >> 2));  // |ema| <= 1024
    if (ema_q4_[w] <= 16 && ema_q4_[w] >= -16) {
      if (settled_[w] < 255) ++settled_[w];
    } else {
      settled_[w] = 0;
    }
  }

  /// Both wheels settled at the selected speed.
  bool settled() const { return settled_[0] >= Cfg::kSettleTurns && settled_[1] >= Cfg::kSettleTurns; }
  /// Store the current duties as the selected speed's calibration.
  void store(CalibrationRecord& rec) const {
    rec.duty_q8[speed_][0] = duty_[0];
    rec.duty_q8[speed_][1] = duty_[1];
  }
  /// Duty to drive wheel w with now, duty_q8: the calibrated duty plus the
  /// feed-forward of the heading trim. A bias b (1/16 sample) shortens the
  /// target period T by b, which by the plant model needs
  /// (duty - offset) x b / T more duty: applied at once, so the trim acts
  /// as a proportional heading controller. (Through the integrating period
  /// loop alone, a distance-based trim makes a double integrator: it
  /// oscillates.) The period loop is biased the same way, so it does not
  /// fight the trim.
  uint16_t duty_q8(uint8_t w) const {
    const int32_t b = bias_q4_[w];
    if (!b) return duty_[w];
    const int32_t eff = int32_t(duty_[w]) - int32_t(Cfg::kOffset);
    // |eff| < 2^16, |b| <= 512: |eff x b| < 2^25; T >= 90 x 16 - 512 > 0.
    return clamp_i32(int32_t(duty_[w]) + (eff > 0 ? eff * b / target_q4(w) : 0));
  }
  /// The calibrated duty alone (what store() keeps), duty_q8.
  uint16_t base_duty_q8(uint8_t w) const { return duty_[w]; }
  /// Forget the latest periods (after a stop: the wheels restart from rest).
  void reset_periods() {
    last_q4_[0] = last_q4_[1] = 0;
    settled_[0] = settled_[1] = 0;
    ema_q4_[0] = ema_q4_[1] = 0;
  }

 private:
  static uint16_t clamp(uint16_t d) {
    return d < Cfg::kDutyMin ? Cfg::kDutyMin : d > Cfg::kDutyMax ? Cfg::kDutyMax : d;
  }
  static uint16_t clamp_i32(int32_t d) {
    return d < int32_t(Cfg::kDutyMin) ? Cfg::kDutyMin : d > int32_t(Cfg::kDutyMax) ? Cfg::kDutyMax : uint16_t(d);
  }

  int8_t manual_[2];      ///< manual correction per wheel (copied from the record by select()), samples per turn
  uint16_t duty_[2];      ///< duty_q8 per wheel
  uint16_t last_q4_[2];   ///< latest period per wheel, 1/16 sample (0 = none since select/reset)
  int16_t bias_q4_[2];    ///< heading trim, 1/16 sample
  int16_t ema_q4_[2];     ///< smoothed own period error, 1/16 sample (|.| <= 1024)
  uint8_t settled_[2];    ///< consecutive in-tolerance updates
  uint8_t speed_;
  uint8_t mode_;
};

}  // namespace glint
