// glint/params.hpp — units, run-time parameters and compile-time configuration
// of one wheel channel.
//
// Units used throughout core/ (each declaration repeats the one it uses):
//   counts      8-bit ADC counts (0..255). 10-bit input is scaled to this.
//   y16         conditioned signal, 1/16 count (int16_t; |y16| <= 255*16 = 4080).
//   samples     one ADC sample of this wheel (1/1190.476 s at the paper's timing).
//   q4          period in 1/16 sample (uint16_t; Q12.4, max 4095.94 samples).
//   du          distance unit, 1/50 mm = 20 um. goneDistance is uint32_t du:
//               2^32 du = 85.9 km, more than a day of driving at the fastest
//               accepted period (see ChannelParams::min_period).
//   du_q8       distance in du x 256 (uint32_t), for the per-period step.
#pragma once

#include "compiler.hpp"

namespace glint {

/// Distance unit of the odometer in micrometres: 1 du = 20 um = 1/50 mm.
static const uint16_t kDistanceUnitUm = 20;

enum class Mode : uint8_t {
  Wheel = 0,  ///< one period per wheel turn (low-frequency eccentricity component)
  Tooth = 1,  ///< one period per gear tooth (high-frequency component), `teeth` per turn
};

/// Event bits returned by WheelChannel::update() for the sample just fed.
namespace event {
enum : uint8_t {
  kPeriod = 1,      ///< period_q4() holds a newly accepted period; the odometer uses it from now on
  kRejected = 2,    ///< rejected_q4() holds a raw period the plausibility filter refused
  kStallStart = 4,  ///< the wheel is driven but does not turn
  kStallEnd = 8,    ///< it turns again, or is no longer driven
};
}

/// Longest period the pipeline supports, whole samples: q4 periods stay
/// below 2^15, so the filter's sums of two periods fit 16 bits.
static const uint16_t kMaxPeriodLimit = 2047;

/// Parameters of a channel, as the caller states them. The channel copies
/// them (RuntimeParams) or has them at compile time (StaticParams).
/// Build with make_channel_params(), which fills the derived fields.
struct ChannelParams {
  Mode mode;             ///< wheel or tooth mode
  uint8_t adc_bits;      ///< 8 or 10: input range 0..255 or 0..1023
  uint8_t teeth;         ///< gear teeth per wheel turn (paper: 12)
  uint32_t perimeter_q8; ///< wheel perimeter pi*D, du x 256 (D = 11.5 mm: 462442)
  /// Shortest and longest plausible period, whole samples, in the selected mode
  /// (wheel: per turn; tooth: per tooth). Nothing outside is ever reported.
  /// min_period bounds the speed and so the odometer: at 50 samples per turn
  /// and 1190.476 Hz a day is 74.3 km < 85.9 km (goneDistance cannot wrap).
  uint16_t min_period;
  uint16_t max_period;  ///< at most kMaxPeriodLimit
  /// Derived: distance of one detected period (perimeter, or perimeter/teeth
  /// in tooth mode), du x 256. Must be < 2^24 (one period < 65536 du = 1.31 m).
  uint32_t step_q8;
  /// Derived: round(4096/teeth), so one tooth of a wheel period is
  /// (period * tooth_recip_q12) >> 12 without a division.
  uint16_t tooth_recip_q12;
};

/// Perimeter pi*D in du x 256 from the wheel diameter in micrometres
/// (integer arithmetic: pi ~ 355/113, error 8.5e-8).
/// Overflow: diameter_um <= 100000 (0.1 m) keeps 355*D*256 below 2^34 — computed in
/// 64-bit on the host; on the MCU this runs at compile time (constexpr).
constexpr uint32_t perimeter_q8_from_diameter_um(uint32_t diameter_um) {
  return uint32_t((uint64_t(diameter_um) * 355u * 256u + uint64_t(113u * kDistanceUnitUm) / 2) /
                  uint64_t(113u * kDistanceUnitUm));
}

constexpr ChannelParams make_channel_params(Mode mode, uint8_t adc_bits, uint8_t teeth,
                                            uint32_t perimeter_q8, uint16_t min_period,
                                            uint16_t max_period) {
  return ChannelParams{mode,       adc_bits,   teeth, perimeter_q8,
                       min_period, max_period,
                       mode == Mode::Tooth ? (perimeter_q8 + teeth / 2u) / teeth : perimeter_q8,
                       uint16_t((4096u + teeth / 2u) / (teeth ? teeth : 1u))};
}

/// Paper robot: D = 11.5 mm, 12 teeth, periods 50..400 samples per turn at
/// 1190.476 Hz (paper observes 70..170; margin on both sides), tooth mode
/// 4..34 samples per tooth.
constexpr ChannelParams default_params(Mode mode = Mode::Wheel, uint8_t adc_bits = 8) {
  return make_channel_params(mode, adc_bits, 12, perimeter_q8_from_diameter_um(11500),
                             mode == Mode::Tooth ? 4 : 50, mode == Mode::Tooth ? 34 : 400);
}

/// Parameters held at run time (host: `glint detect --diameter ...`).
/// init() copies the ChannelParams.
struct RuntimeParams {
  ChannelParams v;
  void load(const ChannelParams& p) { v = p; }
  uint8_t adc_bits() const { return v.adc_bits; }
  uint16_t min_period() const { return v.min_period; }
  uint16_t max_period() const { return v.max_period; }
  uint32_t step_q8() const { return v.step_q8; }
  uint16_t tooth_recip_q12() const { return v.tooth_recip_q12; }
};

/// Parameters fixed at compile time (the MCU image): folded into the code,
/// no RAM. init()'s ChannelParams argument is ignored.
template <uint32_t StepQ8, uint16_t MinPeriod, uint16_t MaxPeriod, uint16_t ToothRecipQ12,
          uint8_t AdcBits>
struct StaticParams {
  void load(const ChannelParams&) {}
  static constexpr uint8_t adc_bits() { return AdcBits; }
  static constexpr uint16_t min_period() { return MinPeriod; }
  static constexpr uint16_t max_period() { return MaxPeriod; }
  static constexpr uint32_t step_q8() { return StepQ8; }
  static constexpr uint16_t tooth_recip_q12() { return ToothRecipQ12; }
};

/// Compile-time configuration (mode, parameter storage, thresholds, depths).
/// Derive and override members to tune; every member is a constant
/// expression. The mode is compile-time so the MCU image carries only the
/// mode it runs (ChannelParams::mode must agree: it selects the step).
struct DefaultChannelConfig {
  static const Mode kMode = Mode::Wheel;
  typedef RuntimeParams Params;

  // --- conditioner ---------------------------------------------------------
  /// Boxcar ring size (power of two) = longest boxcar. The boxcar length L
  /// follows one tooth period (wheel: P/teeth) so the tooth ripple is nulled.
  static const uint8_t kRing = 16;
  static const uint8_t kMinBoxcar = 2;
  static const uint8_t kStartBoxcar = 8;  ///< before any period is known (P ~ 96)
  /// Slew gate: the smallest limit on the step between consecutive samples
  /// (a wheel with 30-count teeth at P = 70 steps ~10 counts a sample; the
  /// limit adapts upwards to twice the largest step seen per block).
  static const uint8_t kSlew = 14;
  static const uint8_t kSlewMax = 60;       ///< the limit never opens wider than this
  static const uint8_t kSlewHeadroom = 8;   ///< counts above the largest step seen in a block
  /// ... unless this many in a row are outside: then it is a real level change.
  static const uint8_t kGateMaxRun = 24;
  /// Samples per monitor block (stall window, learning, relax). Power of two.
  /// The window is the current block plus the previous one.
  static const uint8_t kBlock = 128;

  // --- period detector (CSP) -------------------------------------------------
  /// The detector runs on every 2^kDecimateShift-th conditioned sample (the
  /// wheel signal's 50..400 samples per period are 12..100 detector steps;
  /// the boxcar over a tooth period has already removed the teeth), and the
  /// interpolated crossing keeps 1/4-sample resolution. Every 4th (measured
  /// against every 2nd on the behaviour suite: no wrong period more, coverage
  /// and stall latency as good or better, distance error up to 0.006 % points
  /// more) leaves three samples in four to the conditioner alone: the
  /// two-wheel AVR mean drops from 165 to 148 cycles per sample.
  static const uint8_t kDecimateShift = 2;
  /// Hysteresis: thresholds at mid +- range >> kHystShift (3: 37.5 % / 62.5 %).
  static const uint8_t kHystShift = 3;
  /// Envelope tracking: hi/lo += (extreme - hi/lo) >> kEnvShift per half cycle.
  static const uint8_t kEnvShift = 2;
  /// C4: a half cycle must swing at least this much (y16) to count (3 counts).
  static const int16_t kMinSwing = 3 * 16;

  // --- plausibility filter ---------------------------------------------------
  /// Accept |p - ref| <= ref >> kAcceptShift + ref >> kAcceptShift2 = 18.75 %:
  /// measured against 12.5 % (3 >> 4 = 0 extra), it covers a speed or load
  /// step's first turn (coverage 97.4 -> 98.4 % on "mixed") with no wrong
  /// period more (a wrong one is > 15 % off the truth, and bursts shift
  /// crossings by more than that, or not at all).
  static const uint8_t kAcceptShift = 3;
  static const uint8_t kAcceptShift2 = 4;
  static const uint8_t kAdopt = 2;        ///< consistent periods to adopt a new level
  static const uint8_t kMaxMultiple = 6;  ///< longest run of lost crossings bridged
  /// Lost crossings: p within k ref +- k (ref >> 4 + ref >> kMultipleShift2)
  /// spans k turns (0: k ref/16 only). 5: +-9.4 % of k ref. Measured in the
  /// simulator with a temporary probe during development (the rejected
  /// periods of the two worst wheels below; paper robots at duty 0.55, 20 s,
  /// as in Robot.PipelinePeriodAndDistanceMatchTruthOnPaperRobots): a span of two turns with
  /// one crossing lost came 224-240 samples long at ref ~ 110 (up to +9.1 %:
  /// the other crossings shift with the envelope), so at +-6.25 % such spans
  /// were credited as one turn; the worst wheels' goneDistance went from
  /// -0.69 / -0.62 % to -0.21 / +0.35 % of the true travel
  /// (Robot.PipelinePeriodAndDistanceMatchTruthOnPaperRobots prints each),
  /// scenarios/paper-straight.toml -0.086 -> +0.012 % in total, worst wheel
  /// 0.90 -> 0.55 %; the behaviour suite's figures did not change. The cost:
  /// a turn really slowed to about twice the level (against a wall, a push)
  /// now reads as two: scenarios/swarm-10.toml (walls, a pushed disc) went
  /// from +1.1 to +1.9 % in total, worst wheel 4.9 -> 5.1 %.
  static const uint8_t kMultipleShift2 = 5;
  /// A period agreeing with a pending candidate is adopted before it is
  /// read as lost crossings (wheel mode: stops a level locked at half the
  /// period). Tooth mode loses crossings in runs, so it reads doubles first.
  static const bool kCandidateFirst = true;

  // --- averaging filter --------------------------------------------------------
  static const uint8_t kAvgShift = 3;  ///< exponential average, depth 2^3 = 8 periods

  // --- stall detector ----------------------------------------------------------
  /// A driven wheel is stalled when no crossing came for one expected period
  /// and the window (current + previous block: 128..256 samples, >= 0.8 turn
  /// at P = 160) moved less than the stall threshold, or, with a window below
  /// twice the threshold, when no crossing came for kStallTimeoutQ2/4
  /// expected periods.
  static const uint8_t kStallFloor = 3;       ///< counts: noise floor of the smoothed signal
  static const uint8_t kStallCap = 15;        ///< counts: paper's blocked pk-pk (§3.2)
  static const uint8_t kStallAmpShift = 3;    ///< threshold = envelope range / 4
  static const uint8_t kStallTimeoutQ2 = 10;  ///< 2.5 expected periods
  static const uint16_t kDefaultPeriod = 170; ///< samples, before a period is known
  static const uint16_t kMinLate = 64;        ///< samples: shortest "no crossing for too long"
  /// Samples a wheel starting from an undriven rest gets before a stall (at
  /// least; two expected periods if longer): a gearmotor's mechanical time
  /// constant plus the slow start, 0.235 s at 1190 Hz. A wheel blocked at
  /// the start is still reported within 0.3 s (280 + 8 + the window; a
  /// review's probe, 600 blocked starts: median 0.274 s, max 0.286 s).
  /// A crossing within kMinLate samples of the start keeps the allowance
  /// (WheelChannel::detect_work()): a wheel blocked 1 ms after such a
  /// crossing was reported 0.271-0.275 s after the block (0.154-0.208 s
  /// without the rule, which reported a spinning-up wheel stalled).
  static const uint16_t kSpinUpSamples = 280;
};

/// Tooth mode: one period per gear tooth.
struct ToothChannelConfig : DefaultChannelConfig {
  static const Mode kMode = Mode::Tooth;
  static const uint8_t kDecimateShift = 0;  ///< 4..34 samples per tooth: every sample counts
  static const bool kCandidateFirst = false;
  static const uint8_t kAcceptShift2 = 0;  ///< 12.5 %: measured better on teeth with bursts
  static const uint8_t kMultipleShift2 = 0;  ///< k ref/16 (the teeth's lost runs were tuned with it)
  static const uint8_t kSlewMax = 14;  ///< fixed limit (measured: adapting it let bursts through here)
  static const uint16_t kDefaultPeriod = 15;
};

/// The paper robot's motor board: wheel mode, 8-bit ADC (ADLAR), D = 11.5 mm,
/// 12 teeth, periods 50..400 samples — all compile-time (no RAM, folded).
struct PaperRobotConfig : DefaultChannelConfig {
  typedef StaticParams<default_params().step_q8, 50, 400, default_params().tooth_recip_q12, 8> Params;
};

}  // namespace glint
