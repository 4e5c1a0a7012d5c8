// The closed-loop robot: the core pipeline on the robot's own simulated
// samples, and the ground truth recorded beside it.
//
// Numbers used throughout: the scheduler samples each wheel at
// 250000 / (2 x 105) = 1190.476 Hz (eq. 5); the wheel perimeter is
// pi x 11.5 = 36.128 mm, so a wheel at v mm/s shows P = 1190.476 x 36.128 / v
// samples per turn (P = 70 <-> 614 mm/s, P = 170 <-> 253 mm/s).
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>

#include "glint/calibration_record.hpp"
#include "glint/sim/profiles.hpp"
#include "glint/sim/robot.hpp"

namespace {

using namespace glint::sim;

constexpr double kPerimeterMm = M_PI * 11.5;

Arena open_floor() { return Arena::open(100.0); }

Pose centre() {
  Pose p;
  p.x = p.y = 50.0;
  return p;
}

RobotOptions trace_options() {
  RobotOptions o;
  o.record_trace = true;
  return o;
}

// Mean samples per true wheel turn over the last `turns` completed turns.
double true_period(const WheelRecord& r, size_t turns) {
  const auto& v = r.revolutions;
  if (v.size() < turns + 1) return 0.0;
  return double(v.back() - v[v.size() - 1 - turns]) / double(turns);
}

TEST(Robot, SampleRateIsEq5) {
  EXPECT_NEAR(Robot::sample_rate_hz(), 1190.476, 0.001);
  EXPECT_NEAR(Robot::cycle_s(), 105.0 / 250000.0, 1e-12);
}

// The truth's turn count is the travelled wheel angle / 2 pi, to the turn:
// a turn is recorded at the sample where the travelled angle passes k x 2 pi.
TEST(Robot, TruthRevolutionsEqualTravelledAngle) {
  const Physics& phys = physics_defaults();
  const auto robots = paper_profiles(phys, 1);
  Robot r(robots[2], trace_options(), 1, 2, centre());
  r.set_timeline({{0.0, Action::Pwm, 0.5, 0.6}, {6.0, Action::Pwm, -0.5, 0.4}});
  r.run_until(10.0, open_floor());
  for (int w = 0; w < 2; ++w) {
    const double turns = r.drive().wheel_travel(w) / (M_PI * 11.5e-3);
    EXPECT_EQ(double(r.record(w).revolutions.size()), std::floor(turns)) << "wheel " << w;
    EXPECT_GT(turns, 30.0);  // it really drove
    // Each wheel got every 2nd cycle's sample: 10 s x 1190.476 Hz.
    EXPECT_NEAR(double(r.record(w).samples), 11905.0, 1.0);
  }
}

// In closed loop the pipeline's periods are the true samples per turn: at a
// middle calibrated speed (duty 0.55, P = 105..120) the mean of the last 20
// accepted periods agrees with the last 20 true turns to within 2 % for
// every paper robot's wheels,
// and goneDistance with the true wheel travel to within 1 % (DESIGN budget).
TEST(Robot, PipelinePeriodAndDistanceMatchTruthOnPaperRobots) {
  const Physics& phys = physics_defaults();
  const auto robots = paper_profiles(phys, 7);
  int checked = 0;
  for (size_t i = 0; i < robots.size(); ++i) {
    Robot r(robots[i], RobotOptions(), 7, i, centre());
    r.set_timeline({{0.0, Action::Pwm, 0.55, 0.55}});
    r.run_until(20.0, open_floor());
    for (int w = 0; w < 2; ++w) {
      const double p_true = true_period(r.record(w), 20);
      // The pipeline's periods over the same last 20 turns (the accepted
      // periods, one per detected turn).
      double sum = 0;
      int n = 0;
      for (auto it = r.record(w).events.rbegin(); it != r.record(w).events.rend() && n < 20; ++it)
        if (it->kind == glint::event::kPeriod) sum += it->value, ++n;
      ASSERT_EQ(n, 20);
      const double p_pipe = sum / n;
      const double d_true = r.true_travel_mm(w), d_odo = r.odometer_mm(w);
      std::printf("robot %-10s %s: P true %.1f pipeline %.1f | distance true %.1f mm odometer %.1f mm (%+.2f %%)\n",
                  robots[i].name.c_str(), w ? "right" : "left", p_true, p_pipe, d_true, d_odo,
                  100.0 * (d_odo - d_true) / d_true);
      ASSERT_GT(p_true, 60.0);
      EXPECT_NEAR(p_pipe, p_true, 0.02 * p_true) << robots[i].name << " wheel " << w;
      EXPECT_NEAR(d_odo, d_true, 0.01 * d_true) << robots[i].name << " wheel " << w;
      ++checked;
    }
  }
  EXPECT_EQ(checked, 20);
}

// The trace holds exactly the samples (and driven flags) the robot's pipeline
// saw: a fresh WheelChannel on the recorded trace reproduces its distance.
TEST(Robot, RecordedTraceReproducesThePipeline) {
  const Physics& phys = physics_defaults();
  const auto robots = paper_profiles(phys, 3);
  Robot r(robots[0], trace_options(), 3, 0, centre());
  r.set_timeline({{0.0, Action::Pwm, 0.6, 0.5}, {4.0, Action::Stop}, {5.0, Action::Pwm, 0.4, 0.7}});
  r.run_until(8.0, open_floor());
  for (int w = 0; w < 2; ++w) {
    glint::WheelChannel<> ch;
    ch.init(glint::default_params());
    const WheelRecord& rec = r.record(w);
    ASSERT_EQ(rec.adc.size(), rec.samples);
    size_t events = 0;
    for (size_t n = 0; n < rec.adc.size(); ++n) {
      const uint8_t ev = ch.update(rec.adc[n], rec.driven[n] != 0);
      events += __builtin_popcount(ev);
    }
    EXPECT_EQ(events, rec.events.size());
    EXPECT_EQ(ch.distance(), r.channel(w).distance());
  }
}

// A blocked wheel (Fig. 8: driven, not turning) is a true stall in the
// truth, and the in-loop pipeline reports it within 0.3 s (357 samples).
TEST(Robot, BlockedWheelIsReportedWithin300ms) {
  const Physics& phys = physics_defaults();
  const auto robots = paper_profiles(phys, 5);
  Robot r(robots[1], RobotOptions(), 5, 1, centre());
  r.set_timeline({{0.0, Action::Pwm, 0.55, 0.55},
                  {5.0, Action::Block, 1.0},
                  {8.0, Action::Unblock, 1.0}});
  r.run_until(10.0, open_floor());
  const WheelRecord& rec = r.record(1);
  ASSERT_EQ(rec.stalls.size(), 1u);
  const uint64_t start = rec.stalls[0].start;
  EXPECT_NEAR(double(start), 5.0 * 1190.476, 2.0);
  EXPECT_NEAR(double(rec.stalls[0].end), 8.0 * 1190.476, 2.0);
  uint64_t reported = UINT64_MAX;
  for (const auto& e : rec.events)
    if (e.kind == glint::event::kStallStart && e.sample >= start) {
      reported = e.sample;
      break;
    }
  ASSERT_NE(reported, UINT64_MAX) << "stall never reported";
  std::printf("stall reported after %.3f s\n", double(reported - start) / 1190.476);
  EXPECT_LE(double(reported - start), 0.3 * 1190.476);
  EXPECT_TRUE(r.record(0).stalls.empty());  // the other wheel turned on
}

// Same seed: the same bytes; another seed: another signal.
TEST(Robot, DeterministicPerSeed) {
  const Physics& phys = physics_defaults();
  auto run = [&](uint64_t seed) {
    const auto robots = paper_profiles(phys, seed);
    Robot r(robots[4], trace_options(), seed, 4, centre());
    r.set_timeline({{0.0, Action::Pwm, 0.5, 0.5}});
    r.run_until(3.0, open_floor());
    return r.record(0).adc;
  };
  EXPECT_EQ(run(11), run(11));
  EXPECT_NE(run(11), run(12));
}

}  // namespace

namespace {

// Paper robot 54 (seed 1) after Action::Calibrate and 1 s at rest.
Robot calibrated_paper54() {
  const auto robots = paper_profiles(physics_defaults(), 1);
  Robot r(robots[0], RobotOptions(), 1, 0, centre());
  r.set_timeline({{0.0, Action::Calibrate}});
  r.run_until_idle(200.0, open_floor());
  r.run_until(r.time_s() + 1.0, open_floor());
  return r;
}

// A restart of the motor board (Robot::restart) is a power cycle: the
// board's outputs go off at once, whoever drove the motors (here an
// open-loop Pwm 0.5), so the wheel only coasts: over the next 2 s it
// turns less than a fifth of what the same robot, not restarted, turns
// (printed), and the core starts with nothing learned: no period,
// goneDistance 0, the record decoded from the bytes given.
TEST(Robot, RestartSwitchesTheBoardOffAndStartsTheCoreAgain) {
  const auto robots = paper_profiles(physics_defaults(), 1);
  Robot r(robots[0], RobotOptions(), 1, 0, centre());
  r.set_timeline({{0.0, Action::Pwm, 0.5, 0.5}});
  r.run_until(1.0, open_floor());
  ASSERT_GT(r.channel(0).distance(), 0u);
  glint::CalibrationRecord rec;
  rec.set_defaults(1u << 22, 20u << 8);
  rec.duty_q8[5][0] = 0x5A5A;
  rec.rot_t_q4[1] = 4321;
  rec.flags = glint::CalibrationRecord::kCalibrated;
  uint8_t bytes[glint::CalibrationRecord::kSize];
  rec.encode(bytes);
  const double a0 = r.drive().wheel_angle(0);
  Robot on = r;
  on.run_until(3.0, open_floor());
  r.restart(bytes);
  EXPECT_EQ(r.channel(0).distance(), 0u);
  EXPECT_EQ(r.channel(0).period_q4(), 0u);
  EXPECT_EQ(r.channel(0).amplitude16(), 0);
  r.run_until(3.0, open_floor());
  const double coast = std::fabs(r.drive().wheel_angle(0) - a0), driven = std::fabs(on.drive().wheel_angle(0) - a0);
  std::printf("2 s after the restart the left wheel turned %.1f rad (not restarted: %.1f rad)\n", coast, driven);
  EXPECT_LT(coast, 0.2 * driven);
  EXPECT_EQ(r.core().record().flags, glint::CalibrationRecord::kCalibrated);
  EXPECT_EQ(r.core().record().duty_q8[5][0], 0x5A5A);
  EXPECT_EQ(r.core().record().rot_t_q4[1], 4321);
}

// The scenario action `restart = true` (Action::Restart) power-cycles the
// board on the record it holds: after a calibration the core starts again
// (goneDistance 0, no period) with the calibrated record, its rotation
// times included.
TEST(Robot, RestartActionKeepsTheRecordItHeld) {
  Robot r = calibrated_paper54();
  const glint::CalibrationRecord before = r.core().record();
  ASSERT_EQ(before.flags, glint::CalibrationRecord::kCalibrated);
  r.set_timeline({{r.time_s(), Action::Restart}});
  r.run_until(r.time_s() + 0.01, open_floor());
  EXPECT_EQ(r.channel(0).distance(), 0u);
  EXPECT_EQ(r.channel(0).period_q4(), 0u);
  EXPECT_EQ(r.core().record().flags, glint::CalibrationRecord::kCalibrated);
  for (int s = 0; s < 10; ++s) EXPECT_EQ(r.core().record().duty_q8[s][1], before.duty_q8[s][1]) << s;
  for (int k = 0; k < 4; ++k) {
    EXPECT_NE(before.rot_t_q4[k], 0);
    EXPECT_EQ(r.core().record().rot_t_q4[k], before.rot_t_q4[k]) << k;
  }
}

// RobotCore::load_record replaces the rotation times the controller has
// learned: a calibrated robot at rest takes a record whose times are 0.8 x
// its own, and the next rotation starts on them (the controller's slots
// hold the new times when the rotation begins; a record written into
// record() would only fill slots not learned since the start). It refuses,
// changing nothing, a damaged record, and a record while a command runs or
// while the last rotation's time is still to be learned (0.2 s at rest
// after it: that learning would overwrite the new time).
TEST(Robot, LoadRecordReplacesTheRotationTimes) {
  Robot r = calibrated_paper54();
  glint::CalibrationRecord rec = r.core().record();
  for (int k = 0; k < 4; ++k) {
    ASSERT_NE(r.core().motion().rot_time_q4(uint8_t(k)), 0u) << k;
    rec.rot_t_q4[k] = uint16_t(r.core().motion().rot_time_q4(uint8_t(k)) * 4 / 5);
  }
  uint8_t bytes[glint::CalibrationRecord::kSize];
  rec.encode(bytes);
  uint8_t damaged[glint::CalibrationRecord::kSize];
  std::copy(bytes, bytes + glint::CalibrationRecord::kSize, damaged);
  damaged[10] ^= 4;
  const uint16_t before = r.core().record().duty_q8[3][0];
  EXPECT_FALSE(r.core().load_record(damaged));
  EXPECT_EQ(r.core().record().flags, glint::CalibrationRecord::kCalibrated);
  EXPECT_EQ(r.core().record().duty_q8[3][0], before);
  ASSERT_TRUE(r.core().load_record(bytes));
  r.set_timeline({{r.time_s(), Action::Rotate, 90.0, 0.0}});
  r.run_until(r.time_s() + 0.01, open_floor());
  for (int k = 0; k < 4; ++k) EXPECT_EQ(r.core().motion().rot_time_q4(uint8_t(k)), rec.rot_t_q4[k]) << k;
  EXPECT_FALSE(r.core().load_record(bytes));  // rotating
  r.run_until_idle(r.time_s() + 5.0, open_floor());
  EXPECT_FALSE(r.core().load_record(bytes));  // done, its time not yet learned
  r.run_until(r.time_s() + 1.0, open_floor());
  EXPECT_TRUE(r.core().load_record(bytes));
}

}  // namespace
