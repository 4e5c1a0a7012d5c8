// glint/phase_scheduler.hpp — the motion/measurement phase scheme (paper §2,
// Fig. 3, eq. 5) as a pure state machine that tells its caller what to switch.
//
// One cycle per ADC sample:
//   Motion       timerMotion ticks: H-bridges driven with the PWM, IR emitters
//                off;
//   Measurement  timerMeasurement ticks: H-bridges off (motors coast), IR
//                emitters on (the exposure time sets the reflected intensity);
//                at its end the ADC of one wheel starts and the emitters go off.
// Wheels alternate from cycle to cycle, so each wheel is sampled every
// 2 * (timerMotion + timerMeasurement) ticks: 250000 / (2 * 105) = 1190.476 Hz
// at the paper's 70 / 35 ticks of a 250 kHz timer.
//
// firmware/ executes it from the timer interrupt (the returned Phase says
// which pins to switch and what to load into the compare register); sim/
// executes it in simulated time. Both share this code, so the simulator's
// timing is the firmware's timing.
#pragma once

#include <stdint.h>

namespace glint {

/// Compile-time timing of the phase scheme. All durations in timer ticks.
///   kTimerHz            the timer's tick rate, Hz (paper: 250 kHz = 8 MHz / 32)
///   kMotionTicks        timerMotion (paper: 70)
///   kMeasurementTicks   timerMeasurement (paper: 35)
/// A wrong setting is a compile error, not a slow robot: both phases must fit
/// the 8-bit compare register, and the measurement must outlast one ADC
/// conversion (13 ADC clocks; the caller states the ADC clock).
template <uint32_t TimerHz = 250000u, uint8_t MotionTicks = 70, uint8_t MeasurementTicks = 35,
          uint32_t AdcClockHz = 250000u>
struct PhaseTiming {
  static constexpr uint32_t kTimerHz = TimerHz;
  static constexpr uint8_t kMotionTicks = MotionTicks;
  static constexpr uint8_t kMeasurementTicks = MeasurementTicks;
  static constexpr uint16_t kCycleTicks = uint16_t(MotionTicks) + MeasurementTicks;
  /// Samples per second per wheel, times 1000 (1190476 at the paper's timing).
  static constexpr uint32_t kWheelRateMilliHz =
      uint32_t((uint64_t(TimerHz) * 1000u) / (2u * kCycleTicks));
  static_assert(MotionTicks > 0 && MeasurementTicks > 0, "both phases need at least one tick");
  static_assert(TimerHz >= 1000u, "timer slower than 1 kHz: sampling far below the wheel's tooth rate");
  // 13 ADC clocks per conversion: the conversion of this cycle must finish
  // before the next measurement phase, i.e. within one cycle.
  static_assert(uint64_t(13u) * TimerHz <= uint64_t(kCycleTicks) * AdcClockHz,
                "one ADC conversion (13 ADC clocks) does not fit into a phase cycle");
};

/// The paper's timing: 250 kHz timer, 70 + 35 ticks, ADC clock 250 kHz.
typedef PhaseTiming<> PaperTiming;

/// What the caller switches at the start of a phase.
struct Phase {
  enum Kind : uint8_t { Motion = 0, Measurement = 1 };
  uint8_t kind;   ///< Motion or Measurement
  uint8_t ticks;  ///< duration of this phase, timer ticks
  uint8_t wheel;  ///< Measurement: the wheel whose ADC sample is taken at its end (0 = left, 1 = right)
  bool motors_on() const { return kind == Motion; }
  bool emitters_on() const { return kind == Measurement; }
};

/// The state machine: two bytes. The caller owns it; start() then next() at
/// each timer compare.
template <typename Timing = PaperTiming>
class PhaseScheduler {
  // Instantiates Timing here, so its checks fire where the scheduler is declared.
  static_assert(Timing::kCycleTicks > 0, "PhaseTiming required");

 public:
  /// Begin with a motion phase; the first measurement samples wheel 0.
  Phase start() {
    kind_ = Phase::Motion;
    wheel_ = 0;
    return current();
  }
  /// The timer expired: the next phase. After a Measurement phase the caller
  /// starts the ADC of current().wheel *before* calling next() (the wheel
  /// alternates in next()).
  Phase next() {
    if (kind_ == Phase::Motion) {
      kind_ = Phase::Measurement;
    } else {
      kind_ = Phase::Motion;
      wheel_ ^= 1u;
    }
    return current();
  }
  Phase current() const {
    Phase p;
    p.kind = kind_;
    p.ticks = kind_ == Phase::Motion ? Timing::kMotionTicks : Timing::kMeasurementTicks;
    p.wheel = wheel_;
    return p;
  }

 private:
  uint8_t kind_ = Phase::Motion;
  uint8_t wheel_ = 0;
};

}  // namespace glint
