// WheelPhase: the wheel's angle within a turn from the signal level
// (rotations shorter than a turn, where goneDistance moves in half-turn
// steps), on a synthetic one-per-turn level.
//
// The level: y = mid + a cos(theta) in y16 (1/16 count), mid = 100 counts,
// a = 10 counts (a 20-count peak-to-peak run-out, the weak end of the paper's
// Table 2), the envelope [mid - a, mid + a] as the detector learns it. One
// turn is 1806 du (36.128 mm: the paper's 11.5 mm wheel).
#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <cstdio>
#include <random>

#include "glint/wheel_phase.hpp"

namespace {

using glint::WheelPhase;
constexpr double kPi = 3.14159265358979323846;
constexpr uint16_t kStep = 1806;
constexpr int16_t kMid = 1600, kAmp = 160, kLo = kMid - kAmp, kHi = kMid + kAmp;

int16_t level(double theta) { return int16_t(std::lround(kMid + kAmp * std::cos(theta))); }

// Credited du for a turn of `turns` from start angle theta0, in `n` readings.
double credited(double theta0, double turns, int n, double noise16 = 0, uint64_t seed = 1) {
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> g(0.0, 1.0);
  WheelPhase ph;
  ph.init();
  ph.reset();
  for (int k = 0; k <= n; ++k) {
    const double th = theta0 + 2 * kPi * turns * k / n;
    const int16_t y = int16_t(level(th) + std::lround(noise16 * g(rng)));
    ph.update(y, kLo, kHi, kStep);
  }
  return double(ph.distance());
}

// The acos table: phase_of() at the envelope's ends and middle, and at a
// quarter of the half amplitude: acos(0.5) = 60° = 85.3/256 of a half turn.
TEST(WheelPhase, PhaseOfLevel) {
  EXPECT_EQ(WheelPhase::phase_of(kHi, kLo, kHi), 0);
  EXPECT_EQ(WheelPhase::phase_of(kLo, kLo, kHi), 256);
  EXPECT_EQ(WheelPhase::phase_of(kMid, kLo, kHi), 128);
  EXPECT_NEAR(WheelPhase::phase_of(kMid + kAmp / 2, kLo, kHi), 85, 1);
  EXPECT_NEAR(WheelPhase::phase_of(kMid - kAmp / 2, kLo, kHi), 256 - 85, 1);
  // Beyond the envelope: clamped to the extreme.
  EXPECT_EQ(WheelPhase::phase_of(kHi + 50, kLo, kHi), 0);
}

// A 90° in-place rotation at the geometric 27 mm base turns each wheel 0.59
// turns (21.2 mm = 1064 du; on the effective 28.4 mm base 0.62 turns).
// From any start angle (every 15°) the credited arc is never more than
// 60 du (1.2 mm) above it: the linear interpolation of acos near an extreme
// is off by up to ~6/256 of a half turn (21 du), and the ratchet credits no
// more than the phase moved. It lags by at most kTurnBack (80/512 turn =
// 282 du) plus the start band (40/512 turn = 141 du): after an extreme the
// arc is credited only once the level has come back by kTurnBack (a
// rotation that ends less than 56° past an extreme has that part pending).
// Measured: 1061 du from the middle of a half, 832 du (-232) from 15°
// before an extreme.
TEST(WheelPhase, ShortRotationFromAnyStartAngle) {
  double worst_under = 0, worst_over = 0;
  for (int deg = 0; deg < 360; deg += 15) {
    const double e = credited(deg * kPi / 180.0, 0.589, 600) - 0.589 * kStep;
    worst_under = std::min(worst_under, e);
    worst_over = std::max(worst_over, e);
  }
  std::printf("0.589 turns (1064 du): error %+.0f .. %+.0f du\n", worst_under, worst_over);
  EXPECT_LE(worst_over, 60.0);
  EXPECT_GE(worst_under, -(282.0 + 141.0));
}

// Five turns: each extreme is credited as reached, so the error stays that
// of the start and the pending come-back (it does not grow with the turns):
// within 60 du above and 423 du below 9030 (see above).
TEST(WheelPhase, SeveralTurnsDoNotAccumulateError) {
  for (int deg = 0; deg < 360; deg += 45) {
    const double d = credited(deg * kPi / 180.0, 5.0, 5000);
    EXPECT_LE(d, 5.0 * kStep + 60.0) << deg;
    EXPECT_GE(d, 5.0 * kStep - 423.0) << deg;
  }
}

// Noise: 0.5 count rms (8 y16) on a 0.59-turn rotation: the ratchet credits
// only progress beyond the best phase so far, so noise adds at most its
// excursion (3 sigma near the middle: 0.15 of the half amplitude, 10/256 of
// a half turn, 35 du; more near an extreme), not a random walk: at most
// 120 du above, and below by the lag above (423 du).
TEST(WheelPhase, NoiseDoesNotAccumulate) {
  for (int deg = 0; deg < 360; deg += 30) {
    const double d = credited(deg * kPi / 180.0, 0.589, 600, 8.0, uint64_t(deg + 1));
    EXPECT_LE(d, 0.589 * kStep + 120.0) << deg;
    EXPECT_GE(d, 0.589 * kStep - 423.0) << deg;
  }
}

// A wheel at rest near an extreme, seen through 1 count rms noise for 10 s:
// there acos is steep (1 count below the extreme is acos(0.9) = 26° = 37/256
// of a half turn at 10 counts of half amplitude), so the phase jumps back and forth across the come-back
// threshold. Without kNear each jump would be a pass through an extreme
// (whole turns credited per second); with it, at most one false pass
// (kTurnBack + kNear = 160/512 turn = 564 du) and the ratchet's excursion.
TEST(WheelPhase, RestingWheelNearAnExtremeDoesNotRunAway) {
  for (double th : {0.05, 0.2, kPi - 0.1, kPi}) {
    const double d = credited(th, 0.0, 11900, 16.0, 7);
    std::printf("resting at %.2f rad: %.0f du credited\n", th, d);
    EXPECT_LE(d, 600.0) << th;
  }
}

// The envelope learned from whole turns (observe() on every reading of a
// straight move, turn_done() at each period) replaces the detector's,
// which after a rest can be off: here it is shifted down by 6 counts and
// narrowed to 2/3 (the simulator showed both). Three turns learned, then a
// 0.59-turn rotation from every 15°: the same bounds as with the true
// envelope (at most 60 du over, 423 du under). With the detector's wrong
// envelope alone the level sits outside it and the phase is clamped: the
// error is larger (printed, and checked to be).
TEST(WheelPhase, EnvelopeLearnedFromTurnsReplacesAWrongDetectorEnvelope) {
  const int16_t bad_lo = kLo - 96, bad_hi = int16_t(bad_lo + (2 * (kHi - kLo)) / 3);
  double worst_over = -1e9, worst_under = 1e9, worst_bad = 0;
  for (int deg = 0; deg < 360; deg += 15) {
    for (int learned = 0; learned < 2; ++learned) {
      WheelPhase ph;
      ph.init();
      if (learned)
        for (int k = 0; k < 3 * 360; ++k) {
          ph.observe(level(k * kPi / 180.0));
          if (k % 360 == 359) ph.turn_done();
        }
      ph.reset();
      const double th0 = deg * kPi / 180.0;
      const uint32_t d0 = ph.distance();
      for (int k = 0; k <= 600; ++k) ph.update(level(th0 + 2 * kPi * 0.589 * k / 600), bad_lo, bad_hi, kStep);
      const double e = double(ph.distance() - d0) - 0.589 * kStep;
      if (learned) {
        worst_over = std::max(worst_over, e);
        worst_under = std::min(worst_under, e);
      } else {
        worst_bad = std::max(worst_bad, std::fabs(e));
      }
    }
  }
  std::printf("learned envelope: error %+.0f .. %+.0f du; detector's wrong envelope: up to %.0f du\n", worst_under,
              worst_over, worst_bad);
  EXPECT_LE(worst_over, 60.0);
  EXPECT_GE(worst_under, -423.0);
  EXPECT_GT(worst_bad, std::max(worst_over, -worst_under));
}

}  // namespace

namespace {

// A wheel that turns from theta0 by `turns` in n readings, then rests there
// for `rest` readings, with Gaussian level noise (y16 rms) at rest (and,
// with noisy_motion, also while it turns). Returns distance() and
// distance() - rest_excess() at the end, in du.
void turn_then_rest(double theta0, double turns, int n, int rest, double noise16, uint64_t seed, double& ratchet,
                    double& settled, bool noisy_motion = true) {
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> g(0.0, 1.0);
  WheelPhase ph;
  ph.init();
  ph.reset();
  for (int k = 0; k <= n + rest; ++k) {
    const double th = theta0 + 2 * kPi * turns * std::min(k, n) / n;
    const double nz = noise16 * g(rng);
    const int16_t y = int16_t(level(th) + ((noisy_motion || k > n) ? std::lround(nz) : 0));
    ph.update(y, kLo, kHi, kStep);
  }
  ratchet = double(ph.distance());
  settled = ratchet - ph.rest_excess(kStep);
}

}  // namespace

// At rest the ratchet stands at the furthest excursion of the noise, not at
// the wheel. With 1 count rms of noise (16 y16) on the 10-count half
// amplitude, in the middle of a half (slope a = 160 y16 per radian there),
// the phase's noise is 16/160 = 0.1 rad rms = 8/256 of a half turn = 28 du
// rms; the maximum of ~600 readings at rest (0.5 s at the control rate) lies
// ~3 sigma ahead of the mean: ~85 du (1.7 mm, the size of the bias seen in
// the simulator's rotations). The mean of the readings since the ratchet
// last moved is the rest position. A clean turn, then noise at rest (this
// part of the bias alone): distance() more than 50 du ahead on average,
// distance() - rest_excess() within 30 du of the truth (measured: +99 ->
// +18 du and +88 -> -1 du). Two motions: 0.223 turns (1.4 rad) within one half, from 0.2
// rad, and the 90° rotation's 0.589 turns from 1.0 rad (through the extreme
// at lo, ending 1.56 rad past it).
// With the same noise also while turning, the start adds its own bias (the
// first reading is the reference and the start band's deciding reading is
// credited): measured +156 -> +81 du and +131 -> +50 du;
// printed, not bounded here (what is left is not the rest's bias).
TEST(WheelPhase, RestExcessRemovesTheRatchetsNoiseBiasAtRest) {
  struct Case { double theta0, turns; };
  for (const Case c : {Case{0.2, 0.223}, Case{1.0, 0.589}}) {
    for (const bool noisy_motion : {false, true}) {
      double sum_r = 0, sum_s = 0;
      const int kSeeds = 40;
      const double truth = c.turns * kStep;
      for (int s = 1; s <= kSeeds; ++s) {
        double r, st;
        turn_then_rest(c.theta0, c.turns, 400, 600, 16.0, uint64_t(s), r, st, noisy_motion);
        sum_r += r - truth;
        sum_s += st - truth;
      }
      const double mean_r = sum_r / kSeeds, mean_s = sum_s / kSeeds;
      std::printf("%.3f turns from %.1f rad, noise %s: ratchet %+.0f du, ratchet - rest_excess %+.0f du (mean of %d)\n",
                  c.turns, c.theta0, noisy_motion ? "all along" : "at rest", mean_r, mean_s, kSeeds);
      if (!noisy_motion) {
        EXPECT_GT(mean_r, 50.0);
        EXPECT_LT(std::fabs(mean_s), 30.0);
      }
    }
  }
}

// Near the extreme ahead, readings behind the ratchet may be the wheel
// coming back up the other side: rest_excess() is 0 there (the caller then
// keeps the ratchet's value). A stop 10° before the extreme at lo.
TEST(WheelPhase, RestExcessIsZeroNearTheExtremeAhead) {
  double r, st;
  // From theta 0 (hi) the extreme at lo is at pi: stop at 170° = 0.472 turns.
  turn_then_rest(0.0, 170.0 / 360.0, 400, 600, 8.0, 3, r, st);
  EXPECT_EQ(r, st);
}

namespace {

// The envelope wider than the level on one side (a sideways displacement
// shifted the level during a straight move's turns, or one reading far
// below the level widened it since reset()): the level's minimum then maps
// to a phase well short of pi, and without kBigBack the ratchet never came
// within kNear of it and stood still while the wheel turned on (the
// simulator's seed 3, paper-51 right: 96 mm turned, 17 mm credited). With
// it, every half still ends, that side of the envelope moves to the
// extreme reached, and over 3 turns from any start the credit stays within
// 25 % of the truth. The rule's reach: the come-back of kBigBack (128/256)
// from the level's extreme needs that extreme to map past mid-envelope,
// i.e. an envelope less than 2x the level's span on that side (at 2x the
// minimum maps to 128 exactly and a noise-free cosine only just fires it;
// one count more and the credit is 97 % short, as without the rule).
// Checked at 1.25x, 1.5x and 1.9x the span.
TEST(WheelPhase, EnvelopeWiderThanTheLevelStillCountsHalves) {
  for (const double widen : {0.25, 0.5, 0.9}) {
    // lo side widened by `widen` x the level's span (2 kAmp): the level's
    // minimum at phase 256 - acos((1 - widen) / (1 + widen)) x 256/pi
    // (1.5x: 156/256; 1.9x: 137/256).
    const int16_t wide_lo = int16_t(kLo - std::lround(widen * 2 * kAmp));
    double worst = 0;
    for (int deg = 0; deg < 360; deg += 15) {
      WheelPhase ph;
      ph.init();
      ph.reset();
      const double th0 = deg * kPi / 180.0;
      const int n = 3 * 600;
      for (int k = 0; k <= n; ++k) ph.update(level(th0 + 2 * kPi * 3.0 * k / n), wide_lo, kHi, kStep);
      const double e = (double(ph.distance()) - 3.0 * kStep) / (3.0 * kStep);
      worst = std::max(worst, std::fabs(e));
    }
    std::printf("envelope %.2f x the level's span on the lo side: worst 3-turn error %.1f %%\n", 1.0 + widen,
                100.0 * worst);
    EXPECT_LE(worst, 0.25) << "envelope " << 1.0 + widen << " x the level's span";
  }
}

}  // namespace
