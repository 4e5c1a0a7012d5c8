// PhaseScheduler: the paper's motion/measurement scheme (§2, Fig. 3, eq. 5).
#include <gtest/gtest.h>

#include "glint/phase_scheduler.hpp"

namespace {

using glint::Phase;
using glint::PhaseScheduler;
using glint::PaperTiming;

// Eq. 5: F = 250000 / (2 (timerMotion + timerMeasurement)) = 250000 / 210
// = 1190.476 Hz per wheel; the constant is in mHz.
TEST(PhaseScheduler, PaperTimingGivesEq5SampleRate) {
  EXPECT_EQ(PaperTiming::kCycleTicks, 105);
  EXPECT_EQ(PaperTiming::kWheelRateMilliHz, 1190476u);
}

// Two cycles (one per wheel) are motion 70, measurement 35 (wheel 0),
// motion 70, measurement 35 (wheel 1): each wheel is sampled every 210 ticks,
// motors are driven 140 of 210 ticks (2/3), emitters on only while measuring.
TEST(PhaseScheduler, AlternatesPhasesAndWheels) {
  PhaseScheduler<> s;
  Phase p = s.start();
  unsigned motion_ticks = 0, total = 0, samples[2] = {0, 0};
  for (int i = 0; i < 400; ++i) {
    if (i % 2 == 0) {
      EXPECT_EQ(p.kind, Phase::Motion);
      EXPECT_TRUE(p.motors_on());
      EXPECT_FALSE(p.emitters_on());
      EXPECT_EQ(p.ticks, 70);
      motion_ticks += p.ticks;
    } else {
      EXPECT_EQ(p.kind, Phase::Measurement);
      EXPECT_FALSE(p.motors_on());
      EXPECT_TRUE(p.emitters_on());
      EXPECT_EQ(p.ticks, 35);
      EXPECT_EQ(p.wheel, unsigned((i / 2) % 2));  // 0, 1, 0, 1, ...
      ++samples[p.wheel];
    }
    total += p.ticks;
    p = s.next();
  }
  EXPECT_EQ(total, 200u * 105u);
  EXPECT_EQ(samples[0], 100u);
  EXPECT_EQ(samples[1], 100u);
  EXPECT_EQ(motion_ticks * 3, total * 2);  // driven 2/3 of the time
}

// A faster timer with the same ratio samples faster; the state is 2 bytes.
TEST(PhaseScheduler, OtherTimingsAndSize) {
  typedef glint::PhaseTiming<500000u, 140, 70, 500000u> Fast;
  EXPECT_EQ(Fast::kWheelRateMilliHz, 1190476u);
  typedef glint::PhaseTiming<250000u, 100, 50> Slow;
  EXPECT_EQ(Slow::kWheelRateMilliHz, 833333u);  // 250000 / 300
  EXPECT_EQ(sizeof(PhaseScheduler<>), 2u);
}

}  // namespace
