// WheelChannel as a whole, on hand-chosen synthetic signals: what a caller
// (firmware ISR, `glint detect`) relies on.
//
// Physics used below: 1190.476 samples/s per wheel (paper eq. 5), D = 11.5 mm,
// one turn = pi*D = 36.128 mm = 1806.414 du (1 du = 1/50 mm). At the clean
// preset's P = 130 samples per turn the wheel turns 9.158 times a second
// (330.9 mm/s); 60 s are 549.5 turns = 19.85 m.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <vector>

#include "channel_run.hpp"

namespace glint {
namespace {

constexpr double kFs = 250000.0 / 210.0;  // 1190.476 Hz
constexpr double kTurnDu = 462442.0 / 256.0;  // 1806.414 du per turn

const ChannelParams& wheel_params() {
  static const ChannelParams p = default_params(Mode::Wheel, 8);
  return p;
}

// distance() is goneDistance: it may stand still but never run backwards,
// sample by sample, over a minute of the clean signal (549 turns) and of the
// mixed preset (spikes, bursts, dips, load and speed steps, a stall and a stop).
TEST(WheelChannel, DistanceIsMonotone) {
  for (const char* name : {"clean", "mixed", "blocked", "not_driven"}) {
    const test::SynthTrace tr = test::generate(test::preset(name), 7, 60.0);
    WheelChannel<> ch;
    ch.init(wheel_params());
    uint32_t last = 0;
    for (uint64_t n = 0; n < tr.size(); ++n) {
      ch.update(tr.adc[n], tr.driven[n] != 0);
      ASSERT_GE(ch.distance(), last) << name << ": sample " << n;
      last = ch.distance();
    }
    EXPECT_GT(last, 0u) << name;
  }
}

// On the clean signal every turn is one credited period: 60 s at P = 130 are
// 549.5 true turns; the channel needs the first turn to learn (the time moved
// before its first fall is counted at the first rate, not as a turn), and the
// last turn is in progress, so turns() is within 2 of the true count. The
// distance is turns x 1806.414 du plus the learning backlog and the
// interpolation of the current turn: within one turn (36.128 mm) of the
// truth, i.e. 0.18 %.
TEST(WheelChannel, TurnsMatchTruthOnCleanSignal) {
  for (uint64_t seed = 1; seed <= 3; ++seed) {
    const test::SynthTrace tr = test::generate(test::preset("clean"), seed, 60.0);
    const coretest::Run r = coretest::run_channel<DefaultChannelConfig>(tr, wheel_params());
    const double rev = static_cast<double>(tr.revolutions());
    EXPECT_NEAR(rev, 549.5, 1.5) << "seed " << seed;
    EXPECT_LE(std::fabs(static_cast<double>(r.turns) - rev), 2.0) << "seed " << seed;
    EXPECT_NEAR(r.distance_du / coretest::kDuPerMm, tr.truth.distance_mm, 36.128) << "seed " << seed;
  }
}

// Once locked (after the first 3 turns), the accepted period on the clean
// signal is the commanded 130 samples: the synthesiser's speed wander is
// 0.3 % and the friction ripple 1 % within a turn, so every period event lies
// within 130 +- 3 % (126.1 .. 133.9). The averaging filter (depth 8) lies
// within 130 +- 2 %.
TEST(WheelChannel, PeriodMatchesCommandedSpeed) {
  const test::SynthTrace tr = test::generate(test::preset("clean"), 11, 30.0);
  WheelChannel<> ch;
  ch.init(wheel_params());
  int events = 0;
  for (uint64_t n = 0; n < tr.size(); ++n) {
    const uint8_t ev = ch.update(tr.adc[n], true);
    if (n < 3 * 130) continue;
    if (ev & event::kPeriod) {
      ++events;
      EXPECT_NEAR(ch.period_q4() / 16.0, 130.0, 130.0 * 0.03) << "sample " << n;
      EXPECT_NEAR(ch.period_avg_q4() / 16.0, 130.0, 130.0 * 0.02) << "sample " << n;
    }
  }
  // 30 s = 274.7 turns, less the first 3.
  EXPECT_GE(events, 265);
  EXPECT_TRUE(ch.locked());
  // Learned amplitude: the 30-count swing, smoothed by the 11-sample boxcar
  // (tooth ripple removed, the eccentric fundamental kept at 99 %): 25..33 counts.
  EXPECT_GE(ch.amplitude16(), 25 * 16);
  EXPECT_LE(ch.amplitude16(), 33 * 16);
  // Boxcar = one tooth: 130/12 = 10.8 -> 11 samples.
  EXPECT_EQ(ch.boxcar_len(), 11);
}

struct StallRun {
  std::vector<uint64_t> starts, ends;
  uint32_t dist_at_block_start = 0, dist_at_block_end = 0;
  bool stalled_inside = true;
};

StallRun run_blocked(const test::SynthParams& sp, double a_s, double b_s, uint64_t seed) {
  const test::SynthTrace tr = test::generate(sp, seed, 30.0);
  WheelChannel<> ch;
  ch.init(wheel_params());
  StallRun s;
  const uint64_t a = static_cast<uint64_t>(std::llround(a_s * kFs));
  const uint64_t b = static_cast<uint64_t>(std::llround(b_s * kFs));
  for (uint64_t n = 0; n < tr.size(); ++n) {
    const uint8_t ev = ch.update(tr.adc[n], tr.driven[n] != 0);
    if (ev & event::kStallStart) s.starts.push_back(n);
    if (ev & event::kStallEnd) s.ends.push_back(n);
    if (n == a) s.dist_at_block_start = ch.distance();
    if (n == b - 1) s.dist_at_block_end = ch.distance();
    // From 0.3 s after the block starts to its end the wheel is reported stalled.
    if (n >= a + static_cast<uint64_t>(0.3 * kFs) && n < b && !ch.stalled()) s.stalled_inside = false;
  }
  return s;
}

// A wheel blocked while driven, from 20.0 s to 21.5 s (1.5 s = 1786 samples
// = 13.7 expected periods at P = 130). The stall must be reported within
// 0.3 s (357 samples; the detector needs one expected period, 0.109 s,
// without a crossing and a quiet 128..256-sample window), exactly once, and
// held until the wheel turns again: stall_end comes after the block ends,
// and within 0.5 s of it (the motor spins up with tau = 30 ms; the first
// crossing after release comes within a turn, 0.11 s). While blocked the
// distance may only finish interpolating the turn in progress: it grows by at
// most one turn (1806 du).
TEST(WheelChannel, BlockedIntervalReportsStall) {
  test::SynthParams sp = test::preset("clean");
  sp.blocked_intervals = {{20.0, 21.5}};
  for (uint64_t seed = 1; seed <= 3; ++seed) {
    const StallRun s = run_blocked(sp, 20.0, 21.5, seed);
    ASSERT_EQ(s.starts.size(), 1u) << "seed " << seed;
    ASSERT_EQ(s.ends.size(), 1u) << "seed " << seed;
    const double t0 = s.starts[0] / kFs, t1 = s.ends[0] / kFs;
    std::printf("  seed %llu: stall_start at %.3f s (+%.3f s), stall_end at %.3f s (+%.3f s after release)\n",
                static_cast<unsigned long long>(seed), t0, t0 - 20.0, t1, t1 - 21.5);
    EXPECT_GE(t0, 20.0) << "seed " << seed;
    EXPECT_LE(t0, 20.3) << "seed " << seed;
    EXPECT_GE(t1, 21.5) << "seed " << seed;
    EXPECT_LE(t1, 22.0) << "seed " << seed;
    EXPECT_TRUE(s.stalled_inside) << "seed " << seed;
    EXPECT_LE(s.dist_at_block_end - s.dist_at_block_start, static_cast<uint32_t>(kTurnDu + 1)) << "seed " << seed;
  }
}

// The same 1.5 s with the motor not driven (the firmware stopped it, the
// wheel coasts to rest with tau = 50 ms): not a stall, no event at all; and
// when the wheel is blocked only while not driven, not a stall either.
TEST(WheelChannel, NotDrivenIsNeverAStall) {
  test::SynthParams sp = test::preset("clean");
  sp.not_driven_intervals = {{20.0, 21.5}};
  EXPECT_TRUE(run_blocked(sp, 20.0, 21.5, 1).starts.empty());
  sp.blocked_intervals = {{20.0, 21.5}};
  EXPECT_TRUE(run_blocked(sp, 20.0, 21.5, 2).starts.empty());
}

// A stop (not driven for 2 s) must not cost turns: after the restart the
// wheel is back at P = 130 within 2 turns, the turn that spans the stop is
// credited once (not as a multiple of the level), and over 30 s the turn
// count matches the truth within 2.
TEST(WheelChannel, StopAndRestartKeepsCount) {
  test::SynthParams sp = test::preset("clean");
  sp.not_driven_intervals = {{10.0, 12.0}};
  const test::SynthTrace tr = test::generate(sp, 5, 30.0);
  const coretest::Run r = coretest::run_channel<DefaultChannelConfig>(tr, wheel_params());
  EXPECT_LE(std::fabs(static_cast<double>(r.turns) - static_cast<double>(tr.revolutions())), 2.0);
  EXPECT_TRUE(r.out.stall_starts.empty());
  // First accepted period after the restart: within 2 turns (0.22 s) plus
  // the spin-up (3 tau = 0.09 s) and the filter's 2 re-adoption turns.
  bool found = false;
  for (const test::PeriodEvent& e : r.out.periods)
    if (e.sample >= static_cast<uint64_t>(12.0 * kFs)) {
      EXPECT_LE(e.sample / kFs, 12.0 + 0.6);
      found = true;
      break;
    }
  EXPECT_TRUE(found);
}

// A wheel blocked from power-on (the robot starts against a wall) while
// driven for 5 s, then free for 55 s (504 turns at P = 130): the channel has
// never seen the wheel move, so it has no envelope and no expected period —
// but a driven wheel that does not turn is still a stall (DESIGN.md:
// "reported at once"), within 0.3 s, and once free the minute's distance is
// within 1 %.
TEST(WheelChannel, BlockedFromPowerOnReportsStall) {
  test::SynthParams sp = test::preset("clean");
  sp.blocked_intervals = {{0.0, 5.0}};
  const test::SynthTrace tr = test::generate(sp, 3, 60.0);
  const coretest::Run r = coretest::run_channel<DefaultChannelConfig>(tr, wheel_params());
  const test::Score s = test::score(tr.truth, r.out);
  std::printf("  %s\n", s.to_string().c_str());
  ASSERT_EQ(s.stalls_true, 1u);
  EXPECT_EQ(s.stalls_missed, 0u);
  EXPECT_EQ(s.stalls_late, 0u);
  EXPECT_EQ(s.false_stalls, 0u);
  EXPECT_LE(std::fabs(s.distance_error_pct), 1.0);
}

// init() resets everything: a channel re-initialised after 10 s of one
// signal gives, on a second signal, exactly the outputs of a fresh channel.
TEST(WheelChannel, InitResetsState) {
  const test::SynthTrace a = test::generate(test::preset("speed_steps"), 1, 10.0);
  const test::SynthTrace b = test::generate(test::preset("blocked"), 2, 20.0);
  WheelChannel<> used, fresh;
  used.init(wheel_params());
  for (uint64_t n = 0; n < a.size(); ++n) used.update(a.adc[n], a.driven[n] != 0);
  used.init(wheel_params());
  fresh.init(wheel_params());
  for (uint64_t n = 0; n < b.size(); ++n) {
    const bool d = b.driven[n] != 0;
    ASSERT_EQ(used.update(b.adc[n], d), fresh.update(b.adc[n], d)) << "sample " << n;
    ASSERT_EQ(used.distance(), fresh.distance()) << "sample " << n;
    ASSERT_EQ(used.period_q4(), fresh.period_q4()) << "sample " << n;
  }
  EXPECT_EQ(used.turns(), fresh.turns());
}

// Two wheels share one const ChannelParams (the firmware keeps one instance):
// the channels do not interfere. Left at P = 130, right at P = 160 (the
// slowest calibrated speed): 30 s are 274.7 and 223.2 turns.
TEST(WheelChannel, TwoChannelsShareParams) {
  test::SynthParams sl = test::preset("clean"), sr = test::preset("clean");
  sr.period = 160;
  const test::SynthTrace l = test::generate(sl, 1, 30.0), r = test::generate(sr, 2, 30.0);
  WheelChannel<> cl, cr;
  cl.init(wheel_params());
  cr.init(wheel_params());
  for (uint64_t n = 0; n < l.size(); ++n) {
    cl.update(l.adc[n], true);
    cr.update(r.adc[n], true);
  }
  EXPECT_LE(std::fabs(static_cast<double>(cl.turns()) - static_cast<double>(l.revolutions())), 2.0);
  EXPECT_LE(std::fabs(static_cast<double>(cr.turns()) - static_cast<double>(r.revolutions())), 2.0);
  EXPECT_NEAR(cl.period_q4() / 16.0, 130.0, 4.0);
  EXPECT_NEAR(cr.period_q4() / 16.0, 160.0, 5.0);
}

// Tooth mode: a period per tooth. At P = 130 a tooth is 130/12 = 10.83
// samples; with the strong-teeth signal (36 counts pk-pk) the accepted
// period is 10.83 +- 15 % (tooth irregularity: 3 % phase jitter, 10 %
// amplitude), turns() counts teeth: 30 s are 274.7 x 12 = 3296 teeth, and
// the distance (3.0107 mm per tooth, eq. 1) is within 1 % of the truth.
TEST(WheelChannel, ToothModeCountsTeeth) {
  static const ChannelParams tp = default_params(Mode::Tooth, 8);
  const test::SynthTrace tr = test::generate(test::preset("strong_teeth"), 4, 30.0);
  const coretest::Run r = coretest::run_channel<ToothChannelConfig>(tr, tp);
  const double teeth = static_cast<double>(tr.truth.tooth_pos.size());
  EXPECT_NEAR(teeth, 3296.0, 20.0);
  EXPECT_LE(std::fabs(static_cast<double>(r.turns) - teeth), 0.01 * teeth);
  EXPECT_NEAR(r.out.distance_mm, tr.truth.distance_mm, 0.01 * tr.truth.distance_mm);
  ASSERT_FALSE(r.out.periods.empty());
  int far = 0;
  for (const test::PeriodEvent& e : r.out.periods)
    if (std::fabs(e.value - 130.0 / 12.0) > 0.15 * 130.0 / 12.0) ++far;
  EXPECT_LE(far * 2000, static_cast<int>(r.out.periods.size()));
}

}  // namespace
}  // namespace glint
