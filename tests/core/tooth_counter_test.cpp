// ToothCounter: the gear teeth a wheel passes in an in-place rotation,
// counted as half cycles of the teeth's ripple in its conditioned level.
//
// The level, y16 (1/16 count), as the simulator's paper robots show it at
// the rotation's speed: the wheel's once-per-turn run-out, 1600 +- 200 over
// a turn of 570 control ticks (0.48 s: ~75 mm/s on the 36.1 mm wheel), plus
// the 12 teeth's ripple, +-40 y16 (the weak end of the simulated robots,
// whose second difference peaks at 44-122 y16), 570 / 12 = 47.5 ticks per
// tooth, plus white noise of 3 y16 rms per tick (the second difference
// over 12 ticks then has an sd of sqrt(6) x 3 = 7.3 y16, the quiet end of
// the simulator's resting levels, 7-12 y16).
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <random>

#include "glint/tooth_counter.hpp"

namespace {

using glint::ToothCounter;
constexpr double kPi = 3.14159265358979323846;
constexpr double kTurnTicks = 570.0;

struct Level {
  double wheel = 200, teeth = 40, noise = 3;
  std::mt19937_64 rng{1};
  std::normal_distribution<double> g{0.0, 1.0};
  int16_t at(double theta) {
    return int16_t(std::lround(1600 + wheel * std::cos(theta) + teeth * std::cos(12 * theta) + noise * g(rng)));
  }
};

// A wheel turning at a constant speed for `turns` from `theta0`: each tooth
// is two half cycles, so 0.62 turns (a 90° rotation's arc) is 14.9 half
// teeth. The first 28 ticks fill the counter's ring (0.6 half teeth at
// this speed) and the motion's last part may not reach the next band:
// within 1.5 of turns x 24 wherever it starts.
TEST(ToothCounter, CountsTwoHalfCyclesPerTooth) {
  for (double theta0 : {0.0, 0.3, 1.1, 2.0, 3.5, 5.9}) {
    for (double turns : {0.62, 1.0, 2.5}) {
      ToothCounter<> c;
      c.reset();
      Level y;
      const int n = int(std::lround(turns * kTurnTicks));
      for (int k = 0; k <= n; ++k) c.update(y.at(theta0 + 2 * kPi * k / kTurnTicks));
      EXPECT_NEAR(double(c.half_teeth()), turns * 24, 1.5) << "theta0 " << theta0 << " turns " << turns;
    }
  }
}

// A wheel at rest: the level's noise alone. The bands +-20 y16 are 2.7 sd
// of the second difference (7.3 y16): a band is entered on ~0.7 % of the
// taken levels (one per four ticks). Over the count's window after a
// switch-off (0.1 s, 30 taken levels) the noise adds at most one half
// tooth, over 2 s 2.6 on average (52 in 20 runs; the simulator's noisier
// robots, up to 12 y16, cross more often: tooth_counter.hpp). The wheel's
// run-out without teeth, whose second difference over 12 ticks is
// 200 x (2 pi 12 / 570)^2 = 3.5 y16 at most, adds nothing to that.
TEST(ToothCounter, RestAndTheRunOutAloneCountAlmostNothing) {
  int window = 0, total = 0;
  for (uint64_t seed = 1; seed <= 20; ++seed) {
    ToothCounter<> rest;
    rest.reset();
    Level y;
    y.rng.seed(seed);
    for (int k = 0; k < 2380; ++k) {
      rest.update(y.at(1.0));
      if (k == 119) window = std::max(window, int(rest.half_teeth()));
    }
    total += rest.half_teeth();
  }
  std::printf("noise alone: at most %d half teeth in 0.1 s, %d in 20 x 2 s\n", window, total);
  EXPECT_LE(window, 1);
  EXPECT_LE(total, 20 * 4);

  ToothCounter<> smooth;
  smooth.reset();
  Level z;
  z.teeth = 0;
  for (int k = 0; k < 1140; ++k) smooth.update(z.at(2 * kPi * k / kTurnTicks));
  EXPECT_LE(smooth.half_teeth(), 4u);  // noise only: two turns, 2 x 24 half teeth if it counted the run-out
}

// Slower (a wheel coasting down to 1/3 of the speed: 142 ticks per tooth,
// where the quarter-tooth spacing of 12 ticks sees a second difference of
// 2 x 40 x (1 - cos(2 pi 12 / 142)) = 11 y16 from the ripple, plus the
// noise) the count falls short rather than counts noise: at most what the
// wheel passed, and no longer all of it.
TEST(ToothCounter, ASlowWheelIsCountedShortNotLong) {
  ToothCounter<> c;
  c.reset();
  Level y;
  const double slow = 3 * kTurnTicks;
  for (int k = 0; k <= int(slow); ++k) c.update(y.at(2 * kPi * k / slow));
  std::printf("a third of the speed, one turn: %u half teeth counted of 24\n", unsigned(c.half_teeth()));
  EXPECT_LE(double(c.half_teeth()), 24.0 + 1.0);
  EXPECT_GE(c.half_teeth(), 10u);  // (15 when written: still counting, short)
}

// Without noise the count is exact but for the ends: 2.5 turns are 60 half
// teeth; the ring's fill (0.6 of one) and the last band not reached leave
// 58-60 from any start. The bands decide which ripple counts: at a quarter
// tooth's spacing a ripple of +-a gives a second difference of +-2a, so
// +-12 y16 (+-24, just past the bands +-20; the run-out's own +-3.5 moves
// it) is counted on most half cycles (21 of 24 here), +-8 (+-16) on none:
// a wheel whose ripple is that weak keeps the phase.
TEST(ToothCounter, TheBandsDecideWhatCounts) {
  for (double theta0 : {0.0, 0.7, 2.9}) {
    ToothCounter<> c;
    c.reset();
    Level y;
    y.noise = 0;
    const int n = int(std::lround(2.5 * kTurnTicks));
    for (int k = 0; k <= n; ++k) c.update(y.at(theta0 + 2 * kPi * k / kTurnTicks));
    EXPECT_GE(c.half_teeth(), 58u) << theta0;
    EXPECT_LE(c.half_teeth(), 60u) << theta0;
  }
  for (double ripple : {12.0, 8.0}) {
    ToothCounter<> c;
    c.reset();
    Level y;
    y.noise = 0;
    y.teeth = ripple;
    for (int k = 0; k <= int(kTurnTicks); ++k) c.update(y.at(2 * kPi * k / kTurnTicks));
    std::printf("ripple +-%.0f y16: %u half teeth in one turn\n", ripple, unsigned(c.half_teeth()));
    if (ripple > 10) EXPECT_GE(c.half_teeth(), 20u);
    else EXPECT_EQ(c.half_teeth(), 0u);
  }
}

// turning(), RobotCore's witness against a false stall in a rotation: the
// last three half teeth within kTurningTicks = 96 ticks. Turning at the
// rotation's speed half teeth come every 570 / 24 = 24 ticks, so from the
// third one on (~75 ticks in, the ring's fill included) it holds on every
// tick. A wheel that stops loses it within 96 ticks of its last half
// tooth, and the noise's band entries at rest (a few per second: see
// RestAndTheRunOutAloneCountAlmostNothing) do not come three within 96
// ticks here in 2 s (printed when written: turning from tick 75, on all
// 495 ticks after it; at rest on the first 53 ticks only).
TEST(ToothCounter, TurningHoldsWhileTheTeethPassAndNotAtRest) {
  ToothCounter<> c;
  c.reset();
  EXPECT_FALSE(c.turning());
  Level y;
  int turning = 0, first = -1;
  const int n = int(kTurnTicks);
  for (int k = 0; k < n; ++k) {
    c.update(y.at(2 * kPi * k / kTurnTicks));
    if (c.turning()) {
      ++turning;
      if (first < 0) first = k;
    }
  }
  std::printf("turning from tick %d, on %d of the %d ticks after it\n", first, turning, n - first);
  EXPECT_GE(first, 0);
  EXPECT_LE(first, 100);
  EXPECT_EQ(turning, n - first);
  // The wheel stops where it is: noise alone from here.
  const double theta = 2 * kPi * n / kTurnTicks;
  int rest_turning = 0, last = -1;
  for (int k = 0; k < 2380; ++k) {
    c.update(y.at(theta));
    if (c.turning()) {
      ++rest_turning;
      last = k;
    }
  }
  std::printf("at rest: turning on %d of 2380 ticks (2 s), the last at tick %d\n", rest_turning, last);
  EXPECT_LT(last, 96);
  EXPECT_EQ(rest_turning, last + 1);
}

}  // namespace
