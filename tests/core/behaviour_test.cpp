// Closed-loop behaviour of the whole WheelChannel on synthetic IR wheel
// signals (tests/support/synth.hpp), scored against the generator's truth
// (tests/support/score.hpp).
//
// Every preset runs 3 seeds x 60 s (GLINT_TEST_SECONDS overrides the length)
// and is held to the DESIGN.md targets:
//   * wrong periods (more than 15 % off both the turn that just ended and the
//     one in progress) at most 1 in 2000, summed over the 3 seeds;
//   * coverage >= 98 % of the scorable turns carry a correct period, per seed;
//   * distance within 1 % of the true wheel travel, per seed;
//   * every true stall (driven and blocked) reported within 0.3 s, no false
//     stall;
//   * and, always: distance() never decreases, no kPeriod event outside
//     [min_period, max_period].
// Where the pipeline misses a target today, the target's own test is kept
// at the real threshold and skipped with GLINT_KNOWN_GAP("...") (GTEST_SKIP),
// with the numbers measured when it was written; the preset's other targets
// stay asserted in the preset's main test.
//
// Common physics: the paper robot samples each wheel at 250000/(2*(70+35)) =
// 1190.476 Hz (eq. 5); D = 11.5 mm, so one turn is pi*11.5 = 36.128 mm (eq. 2)
// and one of the 12 teeth 3.011 mm (eq. 1). The synthesiser's default
// P = 130 samples per turn is 9.158 turns/s = 330.9 mm/s: 60 s are 549.5
// turns = 19.85 m.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

#include "channel_run.hpp"

namespace glint {
namespace {

using coretest::Run;
using test::Score;
using test::SynthParams;

constexpr uint64_t kSeeds[] = {1, 2, 3};

/// Which targets a test asserts.
enum Target : unsigned {
  kWrong = 1,      ///< wrong periods <= 1 in 2000 over all seeds
  kCoverage = 2,   ///< coverage >= 98 % per seed
  kDistance = 4,   ///< |distance error| <= 1 % per seed
  kStalls = 8,     ///< every stall within 0.3 s, no false stall
  kAll = 15,
};

struct Totals {
  uint64_t events = 0, wrong = 0, units_scored = 0, units_covered = 0;
  double min_coverage = 1.0, max_abs_dist_err_pct = 0.0, max_latency_s = 0.0;
  uint64_t stalls_true = 0, missed = 0, late = 0, false_stalls = 0;
};

/// Run `sp` for every seed through WheelChannel<Cfg> with `params`, print one
/// line per seed, and assert the targets selected in `targets`. The
/// invariants (monotone distance, no reported period out of range) are
/// asserted always.
template <typename Cfg>
Totals run_preset(const SynthParams& sp, const ChannelParams& params, unsigned targets) {
  Totals t;
  const double seconds = coretest::trace_seconds();
  for (uint64_t seed : kSeeds) {
    const test::SynthTrace tr = test::generate(sp, seed, seconds);
    const coretest::Run r = coretest::run_channel<Cfg>(tr, params);
    const Score s = test::score(tr.truth, r.out);
    std::printf("  seed %llu: %s\n", static_cast<unsigned long long>(seed), s.to_string().c_str());
    EXPECT_TRUE(r.monotone) << "seed " << seed << ": distance() decreased";
    EXPECT_EQ(r.periods_outside, 0u) << "seed " << seed << ": kPeriod outside [min_period, max_period]";
    t.events += s.period_events;
    t.wrong += s.wrong;
    t.units_scored += s.units_scored;
    t.units_covered += s.units_covered;
    t.min_coverage = std::min(t.min_coverage, s.coverage);
    t.max_abs_dist_err_pct = std::max(t.max_abs_dist_err_pct, std::fabs(s.distance_error_pct));
    t.max_latency_s = std::max(t.max_latency_s, s.stall_latency_max_s);
    t.stalls_true += s.stalls_true;
    t.missed += s.stalls_missed;
    t.late += s.stalls_late;
    t.false_stalls += s.false_stalls;
    if (targets & kCoverage) {
      EXPECT_GE(s.coverage, 0.98) << "seed " << seed << ": " << s.to_string();
    }
    if (targets & kDistance) {
      EXPECT_LE(std::fabs(s.distance_error_pct), 1.0) << "seed " << seed << ": " << s.to_string();
    }
    if (targets & kStalls) {
      EXPECT_EQ(s.stalls_missed, 0u) << "seed " << seed << ": " << s.to_string();
      EXPECT_EQ(s.stalls_late, 0u) << "seed " << seed << ": " << s.to_string();
      EXPECT_EQ(s.false_stalls, 0u) << "seed " << seed << ": " << s.to_string();
    }
  }
  if (targets & kWrong) {  // wrong/events <= 1/2000, in integers
    EXPECT_LE(t.wrong * 2000, t.events) << t.wrong << " wrong of " << t.events << " period events";
    EXPECT_GT(t.events, 0u);
  }
  std::printf("  total: wrong %llu/%llu, coverage %.2f%% pooled (min %.2f%%), |dist err| <= %.3f%%, "
              "stalls %llu (missed %llu, late %llu, latency <= %.3f s), false %llu\n",
              static_cast<unsigned long long>(t.wrong), static_cast<unsigned long long>(t.events),
              t.units_scored ? 100.0 * t.units_covered / t.units_scored : 100.0, 100.0 * t.min_coverage,
              t.max_abs_dist_err_pct, static_cast<unsigned long long>(t.stalls_true),
              static_cast<unsigned long long>(t.missed), static_cast<unsigned long long>(t.late), t.max_latency_s,
              static_cast<unsigned long long>(t.false_stalls));
  return t;
}

Totals run_wheel(const SynthParams& sp, unsigned targets = kAll) {
  static const ChannelParams params = default_params(Mode::Wheel, 8);
  return run_preset<DefaultChannelConfig>(sp, params, targets);
}

Totals run_wheel10(SynthParams sp, unsigned targets = kAll) {
  static const ChannelParams params = default_params(Mode::Wheel, 10);
  sp.adc_bits = 10;
  return run_preset<DefaultChannelConfig>(sp, params, targets);
}

Totals run_tooth(const SynthParams& sp, unsigned targets = kAll) {
  static const ChannelParams params = default_params(Mode::Tooth, 8);
  return run_preset<ToothChannelConfig>(sp, params, targets);
}

// --- clean and noisy signals -------------------------------------------------

// Clean: offset 90, eccentric pk-pk 30, tooth ripple 6, white noise 1 count,
// P = 130: 549.5 turns = 19.85 m per seed. The boxcar of 130/12 = 11 samples
// nulls the 12-per-turn tooth ripple, leaving a 30-count swing against a
// hysteresis of 30/8 = 3.75 counts: every turn is found.
TEST(Behaviour, CleanSinusoidPlusTeeth) { run_wheel(test::preset("clean")); }

// Spikes of +-60 counts on 1 % of samples: at P = 130 that is 1.3 spikes per
// turn, each twice the 30-count swing. The median of 3 removes every single
// spike (two spikes in adjacent samples, probability 1e-4 per sample, pass
// the median and are held by the slew gate: 60 > kSlew = 14 counts).
TEST(Behaviour, Spikes60AtOnePercent) {
  SynthParams sp = test::preset("spikes");
  sp.spike_amp_min = 60;
  sp.spike_amp_max = 60;
  run_wheel(sp);
}

// The preset's spikes, uniform in 20..60 counts: the median removes every
// single one; of a rare adjacent pair the slew gate holds the jump.
TEST(Behaviour, SpikesPreset) { run_wheel(test::preset("spikes")); }

// Weak: eccentric pk-pk 20 (paper §5: below 20 is unreliable), tooth 5,
// noise 1. After the boxcar the swing is still ~20 counts = 320 y16 against
// a hysteresis of max(20/8, kMinSwing/2 = 1.5) = 2.5 counts: 8 sigma of the
// smoothed noise (1/sqrt(11) = 0.3 counts).
TEST(Behaviour, WeakPeakToPeak20) { run_wheel(test::preset("weak")); }

// Flat minima (paper §4.1: "extremely elongated Min peaks"): the minimum is
// flat over 35 % of the turn (45 samples at P = 130). Timing from the
// downward mid-level crossing, not from the extremum, keeps the period exact.
TEST(Behaviour, FlatMinima) { run_wheel(test::preset("flat_minima")); }

// Skewed: rise and fall of different lengths (warp 0.6) plus a 15 % second
// harmonic: the turn's shape is asymmetric but still one cycle per turn.
TEST(Behaviour, SkewedShape) { run_wheel(test::preset("skewed")); }

// Offset drift of 30 counts per minute (IR LED warming): over the minute the
// mean moves from 90 to 120, a full swing (30) in 60 s = 550 turns, so about
// 0.055 counts per turn; the envelope moves a quarter of the way to each
// extreme per half cycle and follows it easily.
TEST(Behaviour, OffsetDrift30PerMinute) { run_wheel(test::preset("offset_drift")); }

// Amplitude drift: -20 %/min down to 50 % of the swing, then back.
TEST(Behaviour, AmplitudeDrift) { run_wheel(test::preset("amp_drift")); }

// Motor warming: speed +15 % with a 50 s time constant: P goes from 130 to
// 130/(1 + 0.15*(1 - e^-1.2)) = 117.7 within the minute, at most 0.03 % per
// turn (0.3 %/s at the start).
TEST(Behaviour, Warming) { run_wheel(test::preset("warming")); }

// Strong teeth: tooth ripple 36 counts pk-pk, larger than the eccentric 30.
// In wheel mode the 11-sample boxcar (one tooth at P = 130) must null it.
TEST(Behaviour, StrongTeeth) { run_wheel(test::preset("strong_teeth")); }

// High offset: mean 240, so the maxima (240 + 15 + 3 tooth) clip at 255.
// The clipped top is flat; the falling mid crossing (at 240) still times it.
TEST(Behaviour, HighOffsetClipped) { run_wheel(test::preset("high_offset")); }

// Sideways wheel displacement (paper §3.1): 6 dips a minute, 2-10 turns each,
// amplitude down to 30-60 %, half of them also flatten the maxima. A lost
// crossing gives a double period, which is credited as two turns.
TEST(Behaviour, Dips) { run_wheel(test::preset("dips")); }

// --- speed and load --------------------------------------------------------

// Load step: the robot starts pushing an object and slows by 35 %: P = 130
// becomes 130/0.65 = 200 samples (9.16 -> 5.95 turns/s), for 6-15 s, then is
// released. 200/130 = 1.54 is neither within 1/8 nor a multiple: the filter
// must adopt the new level (2 consistent periods) and credit every turn
// meanwhile, so the distance stays within 1 %. Coverage is asserted
// separately below: the first turn after a step is accepted when it is
// within 3/16 of the old level; the turns while a bigger step is adopted
// carry no accepted period.
TEST(Behaviour, LoadStep35Percent) { run_wheel(test::preset("load_step"), kAll & ~kCoverage); }

TEST(Behaviour, LoadStep35PercentCoverage) {
  run_wheel(test::preset("load_step"), kCoverage);
}

// Speed steps: random sequence of the 10 calibrated speeds P = 90 ... 160
// (36.128 mm x 1190.476 / P: 478 ... 269 mm/s), dwell 2-6 s, about 12 steps
// a minute. A step from 90 to 160 is x1.78: a new level the filter must
// adopt, and the turns before it is adopted carry no accepted period; at
// 600 turns a minute that leaves little margin (98.0-98.2 % at core 4eb3c77).
TEST(Behaviour, SpeedStepsRandom) { run_wheel(test::preset("speed_steps")); }

// Every one of the 10 speeds in turn, 6 s each (60 s): P = 90, 98, ..., 160,
// i.e. 13.2 ... 7.44 turns/s. Up the ladder each step is +4 ... +9 %
// (inside the 1/8 acceptance band: the level follows without a rejection).
TEST(Behaviour, SpeedStepsAcrossTheTenSpeeds) {
  SynthParams sp = test::preset("clean");
  sp.period = 90;
  const double speeds[] = {90, 98, 106, 114, 122, 130, 138, 146, 154, 160};
  for (int i = 1; i < 10; ++i) sp.speed_schedule.push_back({6.0 * i, speeds[i]});
  run_wheel(sp);
}

// Down the ladder in one jump and back: 160 -> 90 is -44 %, 90 -> 160 is
// +78 %, every 10 s. Each jump must be adopted, never credited as a multiple.
TEST(Behaviour, SpeedJumpsBetweenExtremes) {
  SynthParams sp = test::preset("clean");
  sp.period = 160;
  for (int i = 1; i < 6; ++i) sp.speed_schedule.push_back({10.0 * i, i % 2 ? 90.0 : 160.0});
  run_wheel(sp);
}

// --- interruptions -----------------------------------------------------------

// Blocked: the wheel is held while driven, 0.5-2 s, about 6 times a minute.
// At P = 130 the expected period is 0.109 s; the stall detector fires once
// no crossing came for an expected period and the 128..256-sample window
// (0.11-0.22 s) moved less than a quarter of the range: within 0.3 s.
TEST(Behaviour, BlockedIntervals) { run_wheel(test::preset("blocked")); }

// Not driven: the motor is off 0.5-3 s, about 6 times a minute; the wheel
// coasts to rest with tau = 50 ms. A wheel that is not driven is never a
// stall, and the turn that spans the stop is credited once.
TEST(Behaviour, MotorStoppedNotDriven) { run_wheel(test::preset("not_driven")); }

// --- burst noise ---------------------------------------------------------------

// Bursts: 3-20 corrupted samples of +-(10..80) counts plus 6 counts of noise,
// Poisson 1/s plus a 4 Hz communication schedule with 30 % occupancy: 2.2
// bursts a second, one every 4 turns. The slew gate holds the last good
// sample (a jump of more than kSlew = 14 counts in one sample is held).
TEST(Behaviour, Bursts) { run_wheel(test::preset("bursts")); }

// Everything at once (noise 1.2, skew, spikes, bursts, dips, drifts, load
// steps, speed steps, warming, 1 blocked and 1 not-driven interval a minute).
// Coverage separately.
TEST(Behaviour, Mixed) { run_wheel(test::preset("mixed"), kAll & ~kCoverage); }

TEST(Behaviour, MixedCoverage) {
  run_wheel(test::preset("mixed"), kCoverage);
}

// --- an hour of driving ----------------------------------------------------------

// DESIGN.md: a blocked wheel is reported within 0.3 s, "no false alarm in an
// hour of driving". 60 one-minute traces (seeds 1000..1059) cycling through
// clean, not_driven, speed_steps, load_step and mixed without its blocked
// intervals: 3600 s, about 33000 turns = 1.2 km. No stall_start at all, wrong
// periods <= 1 in 2000 over the hour, every minute's distance within 1 %.
TEST(Behaviour, AnHourOfDrivingWithoutFalseStall) {
  static const ChannelParams params = default_params(Mode::Wheel, 8);
  const char* names[] = {"clean", "not_driven", "speed_steps", "load_step", "mixed"};
  uint64_t events = 0, wrong = 0, false_stalls = 0;
  double worst = 0;
  for (int i = 0; i < 60; ++i) {
    SynthParams sp = test::preset(names[i % 5]);
    sp.blocked_per_min = 0;
    const uint64_t seed = 1000 + static_cast<uint64_t>(i);
    const test::SynthTrace tr = test::generate(sp, seed, 60.0);
    const coretest::Run r = coretest::run_channel<DefaultChannelConfig>(tr, params);
    const Score s = test::score(tr.truth, r.out);
    EXPECT_EQ(s.false_stalls, 0u) << names[i % 5] << " seed " << seed << ": " << s.to_string();
    EXPECT_LE(std::fabs(s.distance_error_pct), 1.0) << names[i % 5] << " seed " << seed << ": " << s.to_string();
    EXPECT_TRUE(r.monotone) << names[i % 5] << " seed " << seed;
    events += s.period_events;
    wrong += s.wrong;
    false_stalls += s.false_stalls;
    worst = std::max(worst, std::fabs(s.distance_error_pct));
  }
  std::printf("  hour: wrong %llu/%llu, false stalls %llu, |dist err| <= %.3f %%\n",
              static_cast<unsigned long long>(wrong), static_cast<unsigned long long>(events),
              static_cast<unsigned long long>(false_stalls), worst);
  EXPECT_LE(wrong * 2000, events);
}

// An hour of the blocked preset (60 seeds, 2000..2059): about 6 blocked
// intervals a minute (at least 3 s apart), 257 stalls of 0.5-2 s. Every one
// reported within 0.3 s, no false one. A stall that starts less than 0.3 s before the end of
// its minute cannot be reported in time and is not counted.
TEST(Behaviour, AnHourOfBlockedStalls) {
  static const ChannelParams params = default_params(Mode::Wheel, 8);
  uint64_t stalls = 0, counted = 0;
  double worst = 0;
  for (uint64_t seed = 2000; seed < 2060; ++seed) {
    const test::SynthTrace tr = test::generate(test::preset("blocked"), seed, 60.0);
    const coretest::Run r = coretest::run_channel<DefaultChannelConfig>(tr, params);
    const Score s = test::score(tr.truth, r.out);
    EXPECT_EQ(s.false_stalls, 0u) << "seed " << seed << ": " << s.to_string();
    const double fs = tr.truth.sample_rate;
    for (size_t i = 0; i < tr.truth.stalls.size(); ++i) {
      ++stalls;
      if (static_cast<double>(tr.truth.stalls[i].start) + 0.3 * fs > static_cast<double>(tr.size())) continue;
      ++counted;
      const double lat = s.stall_latency_s[i];
      EXPECT_GE(lat, 0.0) << "seed " << seed << ": stall at " << tr.truth.stalls[i].start / fs << " s missed";
      EXPECT_LE(lat, 0.3) << "seed " << seed << ": stall at " << tr.truth.stalls[i].start / fs << " s";
      worst = std::max(worst, lat);
    }
  }
  std::printf("  hour: %llu stalls (%llu counted), latency <= %.3f s\n", static_cast<unsigned long long>(stalls),
              static_cast<unsigned long long>(counted), worst);
  EXPECT_GT(counted, 200u);
}

// Found by an hour of mixed driving (seed 156, mixed without its blocked
// intervals): at 53.65 s a speed step 130 -> 91 samples per turn, then back
// to 127; two short raw periods (66.5 and ~60 samples: half turns) agreed
// within 1/8 and were adopted as the level, 63.1. From then on every true
// turn of ~128 samples was within 2 x 63.1 x (1 +- 1/16) and taken for a
// double period, credited as 2 turns: the level never recovered, +10.06 %
// distance over the minute (core 284f47b). Fixed in d77e2d9/7e591e8 (a
// period agreeing with the candidate level is adopted before it is read as
// lost crossings). This trace pins it: distance within 1 % and the turn
// count within 3 of the truth (a lock-in adds one turn per turn). Its wrong
// periods (2 of 491 at core 90c7190, short, around the step) are held to
// the pooled 1-in-2000 target by the mixed and hour tests, not here.
TEST(Behaviour, MixedHalfLevelLockIn) {
  SynthParams sp = test::preset("mixed");
  sp.blocked_per_min = 0;
  static const ChannelParams params = default_params(Mode::Wheel, 8);
  const test::SynthTrace tr = test::generate(sp, 156, 60.0);
  const coretest::Run r = coretest::run_channel<DefaultChannelConfig>(tr, params);
  const Score s = test::score(tr.truth, r.out);
  std::printf("  %s\n", s.to_string().c_str());
  EXPECT_LE(std::fabs(s.distance_error_pct), 1.0);
  EXPECT_LE(std::fabs(static_cast<double>(r.turns) - static_cast<double>(tr.revolutions())), 3.0);
  EXPECT_TRUE(r.monotone);
}

// --- 10-bit ADC ------------------------------------------------------------------

// 10-bit ADC (ATmega ADC at full resolution): the same light gives 4x the
// counts (offset 360, swing 120), rounded back to 8-bit counts by
// (adc + 2) >> 2 on entry; the pipeline must behave as in 8 bits.
TEST(Behaviour, Adc10BitClean) { run_wheel10(test::preset("clean")); }

// 10-bit with +-60-count (240 in 10 bits) spikes on 1 % of samples.
TEST(Behaviour, Adc10BitSpikes) {
  SynthParams sp = test::preset("spikes");
  sp.spike_amp_min = 60;
  sp.spike_amp_max = 60;
  run_wheel10(sp);
}

// 10-bit at the top of the range: offset 240 counts = 960 in 10 bits, the
// maxima clip at 1023.
TEST(Behaviour, Adc10BitHighOffset) { run_wheel10(test::preset("high_offset")); }

// --- tooth mode -----------------------------------------------------------------

// Tooth mode: one period per tooth, 12 per turn, so at P = 130 a tooth is
// 10.83 samples (109.9 Hz) and 60 s are 6594 teeth of 3.011 mm. The detail
// signal (centre sample minus the tooth-long boxcar mean) removes the
// eccentric swing. With the strong-teeth preset (36 counts pk-pk, noise 1)
// every target is met; periods are per tooth (scored against tooth_pos).
TEST(Behaviour, ToothModeStrongTeeth) { run_tooth(test::preset("strong_teeth")); }

/// A preset with the strong-teeth optics (offset 100, tooth ripple 36 counts
/// pk-pk): tooth mode needs a tooth signal well above kMinSwing = 3 counts.
SynthParams strong_teeth(const char* name) {
  SynthParams sp = test::preset(name);
  sp.offset = 100;
  sp.tooth_pkpk = 36;
  return sp;
}

// Tooth mode, wheel blocked while driven (0.5-2 s, ~6 a minute): at P = 130
// the expected tooth period is 10.8 samples, but the stall detector's window
// is the same 128..256 samples: every stall within 0.3 s, no false one.
TEST(Behaviour, ToothModeBlocked) { run_tooth(strong_teeth("blocked")); }

// Tooth mode, 35 % load step: 10.8 -> 16.7 samples per tooth.
TEST(Behaviour, ToothModeLoadStep) { run_tooth(strong_teeth("load_step")); }

// Tooth mode, offset drift of 30 counts a minute: the detail signal (centre
// minus boxcar mean) removes the offset altogether.
TEST(Behaviour, ToothModeOffsetDrift) { run_tooth(strong_teeth("offset_drift")); }

// Tooth mode, sideways-displacement dips: they scale the eccentric swing,
// which the detail signal removes anyway.
TEST(Behaviour, ToothModeDips) { run_tooth(strong_teeth("dips")); }

// Tooth mode, motor stopped 0.5-3 s about 6 times a minute: distance, stalls
// and coverage are met; wrong periods separately (known gap).
TEST(Behaviour, ToothModeNotDriven) { run_tooth(strong_teeth("not_driven"), kAll & ~kWrong); }

TEST(Behaviour, ToothModeNotDrivenWrongPeriods) {
  GLINT_KNOWN_GAP("core 4eb3c77: wrong periods 5/6161, 7/5759, 3/5989 (15 of 17909, 1 in 1194; 14 short, 1 long); "
                  "coverage 99.1-99.6 %, distance -0.14 .. +0.10 %.");
  run_tooth(strong_teeth("not_driven"), kWrong);
}

// Tooth mode, +-(20..60)-count spikes on 1 % of samples (0.11 per tooth):
// distance and stalls are met; wrong periods and coverage separately.
TEST(Behaviour, ToothModeSpikes) { run_tooth(strong_teeth("spikes"), kDistance | kStalls); }

TEST(Behaviour, ToothModeSpikesPeriodsCoverage) {
  GLINT_KNOWN_GAP("core 4eb3c77: wrong periods 9/6349, 16/6320, 9/6299 (34 of 18968, 1 in 558, mostly long); "
                  "coverage 96.40 %, 95.76 %, 95.59 %; distance -0.35 .. -0.40 %.");
  run_tooth(strong_teeth("spikes"), kWrong | kCoverage);
}

// Tooth mode, random steps among the 10 speeds (7.5 .. 13.3 samples per
// tooth): distance and stalls are met; wrong periods and coverage separately.
TEST(Behaviour, ToothModeSpeedSteps) { run_tooth(strong_teeth("speed_steps"), kDistance | kStalls); }

TEST(Behaviour, ToothModeSpeedStepsPeriodsCoverage) {
  GLINT_KNOWN_GAP("core 4eb3c77: wrong periods 21/6935, 18/6813, 10/6926 (49 of 20674, 1 in 422, mostly long); "
                  "coverage 94.67 %, 92.87 %, 95.05 %; distance -0.80 .. -0.90 %.");
  run_tooth(strong_teeth("speed_steps"), kWrong | kCoverage);
}

// Tooth mode, bursts: wrong periods (8 of 18965), distance and stalls are met;
// coverage separately.
TEST(Behaviour, ToothModeBursts) { run_tooth(strong_teeth("bursts"), kAll & ~kCoverage); }

TEST(Behaviour, ToothModeBurstsCoverage) {
  GLINT_KNOWN_GAP("core 4eb3c77: coverage 96.40 %, 96.43 %, 95.78 %; 180/185/223 raw periods rejected; "
                  "distance -0.58 .. -0.69 %.");
  run_tooth(strong_teeth("bursts"), kCoverage);
}

// Tooth mode on the default 6-count tooth ripple (noise sigma 1): the tooth
// swing is 6 counts, barely twice kMinSwing = 3 counts.
TEST(Behaviour, ToothModeCleanSixCountTeeth) {
  GLINT_KNOWN_GAP("core 4eb3c77, tooth_pkpk 6 (clean preset): coverage 23.2 %, 25.9 %, 14.6 %; distance "
                  "-55.8 %, -53.9 %, -60.6 %; wrong 1026 of 5212 periods (all long); 24 false stalls. At d729905 "
                  "tooth_pkpk 10 gave coverage 74-81 %, 15: 92-94 %, 20: 95-97 %, 25: 96.9-98.5 %, 36: 99.2-99.7 % "
                  "(all targets met at 36, see ToothModeStrongTeeth).");
  run_tooth(test::preset("clean"));
}

}  // namespace
}  // namespace glint
