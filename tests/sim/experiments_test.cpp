// The paper's experiments (glint/sim/experiments.hpp) on one or two robots:
// the result structs are filled, and consistent with the ground truth and
// with each other. These tests do not hold the numbers to the paper's (that
// is what `glint experiment` prints); they check that the experiments
// measure what they say.
//
// Numbers used: speed 5 is P = 129 samples per wheel turn; at 1190.476
// samples/s and a 36.128 mm perimeter that is 1190.476 x 36.128 / 129 =
// 333 mm/s. The calibrator's plant model is P ~ 1 / (duty - offset) with
// offset = 20 x 256 = 5120 duty_q8.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>

#include "glint/calibration_record.hpp"
#include "glint/sim/experiments.hpp"
#include "glint/velocity_calibrator.hpp"

namespace {

using namespace glint::sim;

ExperimentOptions one_robot(int trials = 1) {
  ExperimentOptions o;
  o.robots = 1;
  o.trials = trials;
  o.seed = 3;
  o.threads = 1;
  return o;
}

TEST(Experiments, MeanStdevIsTheSampleStdev) {
  double m, s;
  mean_stdev({1.0, 2.0, 3.0, 6.0}, m, s);
  EXPECT_DOUBLE_EQ(m, 3.0);
  // Squares about the mean: 4 + 1 + 0 + 9 = 14, / (n - 1) = 14 / 3.
  EXPECT_NEAR(s, std::sqrt(14.0 / 3.0), 1e-12);
  mean_stdev({5.0}, m, s);
  EXPECT_DOUBLE_EQ(m, 5.0);
  EXPECT_DOUBLE_EQ(s, 0.0);
}

// Robots: Table 2 rows first, then random robots.
TEST(Experiments, ProfilesArePaperRowsThenRandom) {
  ExperimentOptions o;
  o.robots = 12;
  const auto p = experiment_profiles(o);
  ASSERT_EQ(p.size(), 12u);
  EXPECT_EQ(p[0].id, 54);   // Table 2 row 1
  EXPECT_EQ(p[9].id, 37);   // row 10
  EXPECT_EQ(p[10].name, "random-10");
}

// Table 2 / §5 on robot 54 (row 1).
TEST(Experiments, CalibrationOffsetsTheRightWheelAndMeasuresTheReturn) {
  const CalibrationResult r = run_calibration(one_robot());
  ASSERT_EQ(r.rows.size(), 1u);
  const CalibrationRow& c = r.rows[0];
  EXPECT_EQ(c.robot_id, 54);
  EXPECT_EQ(r.target_period, 129);
  // Levels: the profile is fitted to Table 2 within 3 counts (right wheel
  // 98 / 74, left 86 / 44), measured by measure_table2_levels.
  EXPECT_NEAR(c.levels[1].max, 98, 3);
  EXPECT_NEAR(c.levels[1].min, 74, 3);
  EXPECT_NEAR(c.levels[0].max, 86, 3);
  EXPECT_NEAR(c.levels[0].min, 44, 3);
  EXPECT_NEAR(c.levels[0].pp, c.levels[0].max - c.levels[0].min, 1e-9);
  // Calibration ran: 10 speeds of at least ~1 s each (6 settled periods of
  // both wheels at 7-13 turns/s plus the 0.25 s slow start and 0.3 s rest).
  EXPECT_GT(c.calibrate_s, 10.0);
  EXPECT_LT(c.calibrate_s, 110.0);  // 10 x (10 s timeout + 0.3 s rest) at most
  // The offset follows the plant model: (d' - 5120) = (d - 5120) x T / (T + 20)
  // with T = 129: the effective duty drops to 129 / 149 = 86.6 %.
  const double off = glint::DefaultCalibratorConfig::kOffset;
  EXPECT_NEAR(c.duty_after - off, (c.duty_before - off) * 129.0 / 149.0, 1.0);
  // The right wheel then turns ~20 samples slower until the calibrator has
  // corrected it: the averages (depth 8, lagging) show a clear difference
  // at first, well outside the 1-sample straightness tolerance (how much
  // depends on how fast the calibrator gets there: the experiment's dP0
  // column, seed 1, is 4.9-18.4 samples over the 10 paper robots), and the
  // run ends once it is straight again.
  EXPECT_GT(c.large.dp_initial, 3.0 * kStraightTolSamples);
  if (c.large.settled) {
    EXPECT_GE(c.large.time_s, 0.0);
    // The window of 3 s lies inside the watch.
    EXPECT_LE(c.large.time_s + kStraightHoldS, c.large.run_s + 0.02);
    EXPECT_LE(c.large.dp_final, kStraightTolSamples);
  }
  // Warm motors turn faster at the same duty (warming: 10-20 % in 2-3 min),
  // so 3 min of auto-correction lowers both wheels' duties.
  EXPECT_LT(c.warm_duty[0], c.cold_duty[0]);
  EXPECT_LT(c.warm_duty[1], c.cold_duty[1]);
  // On cold motors those duties are too low: both periods start long, by
  // more than one sample against the target.
  EXPECT_GT(c.small.abs_initial, 1.0);
}

// Table 3 on one robot, one attempt: the truth columns are consistent.
TEST(Experiments, Move180IsConsistentWithGroundTruth) {
  const MoveResult r = run_move180(one_robot());
  ASSERT_EQ(r.rows.size(), 1u);
  ASSERT_EQ(r.rows[0].trials.size(), 1u);
  const MoveTrial& t = r.rows[0].trials[0];
  EXPECT_FALSE(t.timeout);
  // The robot's centre moves at the mean of its contact points' speeds, so
  // its straight-line displacement is at most the mean ground travel of the
  // two contact points; that is at most the wheels' own travel (slip only
  // loses ground).
  const double disp = std::hypot(t.dh_mm + 180.0, t.dv_mm);
  EXPECT_LE(disp, t.ground_mm + 1e-6);
  EXPECT_LE(t.ground_mm, t.wheel_mm + 1e-6);
  // It went forward, about 180 mm (not backwards, not nowhere): 0.5-2 x.
  EXPECT_GT(t.dh_mm + 180.0, 90.0);
  EXPECT_LT(t.dh_mm + 180.0, 360.0);
  // The odometer measured the wheels (goneDistance within 10 % of the true
  // travel: the DESIGN budget is 1 %, held in tests/sim/robot_test.cpp for
  // steady driving; here starts and stops are included).
  EXPECT_NEAR(t.odo_mm, t.wheel_mm, 0.1 * t.wheel_mm);
  // The coast is a part of the wheel travel.
  EXPECT_GE(t.coast_mm, 0.0);
  EXPECT_LT(t.coast_mm, t.wheel_mm);
  // 180 mm at <= 333 mm/s takes more than 0.5 s.
  EXPECT_GT(t.duration_s, 0.5);
}

// 90° rotations: left then right, with and without the inertial reference,
// and on odometry again after a restart on the stored record.
TEST(Experiments, Rotate90TurnsBothWaysAndTheGyroSeesIt) {
  const RotateResult r = run_rotate90(one_robot(2));
  ASSERT_EQ(r.rows.size(), 1u);
  for (const auto* v : {&r.rows[0].odo, &r.rows[0].gyro, &r.rows[0].restart, &r.rows[0].truth_learned}) {
    ASSERT_EQ(v->size(), 2u);
    EXPECT_EQ((*v)[0].command_deg, 90.0);
    EXPECT_EQ((*v)[1].command_deg, -90.0);
    for (const RotateTrial& t : *v) {
      EXPECT_FALSE(t.timeout);
      // The turn has the commanded sign, and the inertial reference (noise,
      // bias and scale error of a few %) agrees with the truth within 10 %.
      EXPECT_GT(t.true_deg * t.command_deg, 0.0);
      EXPECT_NEAR(t.gyro_deg, t.true_deg, 0.1 * std::fabs(t.true_deg));
      EXPECT_NEAR(t.error_pct(), (t.true_deg - t.command_deg) / t.command_deg * 100.0, 1e-9);
    }
  }
}

// Where rotate90's error comes from. A 90° turn on the wheels alone is
// 0.62 wheel turns (22.3 mm of arc per wheel, no period in it): the
// controller switches each wheel off at a time it learned from the arc the
// wheel's phase said it turned (WheelPhase, read at rest). Learned from the
// TRUE arcs instead (the set truth_learned: half the error per rotation,
// the simulator's wheel travel in place of the phase), the
// same robots turn 1.7 % off typical (seed 1; this test prints it), the
// scrub's spread per manoeuvre included: a constant-duty switch-off time
// repeats well. The rest of the odometry-alone error (3.8 % with the arcs
// counted in teeth, ToothCounter; 5.2 % on the phase's reading of the arc
// at rest before) is the measurement. This holds the control to <= 3 %.
TEST(Experiments, Rotate90OnTimesLearnedFromTheTrueArcsIsWithinThreePercent) {
  ExperimentOptions o;
  o.seed = 1;
  o.robots = 10;
  const RotateResult r = run_rotate90(o);
  double sum_odo = 0, sum_truth = 0;
  size_t n_odo = 0, n_truth = 0;
  for (const RotateRow& row : r.rows) {
    ASSERT_EQ(row.truth_learned.size(), 10u) << row.name;
    for (const RotateTrial& t : row.odo) sum_odo += std::fabs(t.error_pct()), ++n_odo;
    for (const RotateTrial& t : row.truth_learned) {
      EXPECT_FALSE(t.timeout) << row.name;
      sum_truth += std::fabs(t.error_pct()), ++n_truth;
    }
  }
  const double odo = sum_odo / double(n_odo), truth = sum_truth / double(n_truth);
  std::printf("rotate90 seed 1: typical %.1f %% on the phase's arcs, %.1f %% on the true arcs\n", odo, truth);
  EXPECT_LE(truth, 3.0);
  EXPECT_LT(truth, odo);
}

// Fig. 9 as numbers: 36 bins of 5 s; the open loop drifts as the motors
// warm, the auto-corrected loop holds the target; the pipeline's mean period
// agrees with the true samples per turn.
TEST(Experiments, DriftOpenLoopWarmsClosedLoopHolds) {
  const DriftResult r = run_drift(one_robot());
  ASSERT_EQ(r.rows.size(), 1u);
  const DriftRow& row = r.rows[0];
  ASSERT_EQ(row.bins.size(), 36u);
  for (int w = 0; w < 2; ++w) {
    // Warming raises the free speed 10-20 % over 2-3 min: the period falls
    // by at least 5 % from the first to the last bin.
    EXPECT_LT(row.bins.back().p_open[w], 0.95 * row.bins.front().p_open[w]) << "wheel " << w;
    // Auto-corrected, the last minute stays within 3 samples of P = 129.
    for (size_t b = 24; b < 36; ++b) EXPECT_NEAR(row.bins[b].p_closed[w], 129.0, 3.0) << "bin " << b;
    // Pipeline vs truth within 2 % wherever both have a period.
    for (const DriftBin& b : row.bins) {
      if (b.p_open[w] > 0 && b.p_open_true[w] > 0) {
        EXPECT_NEAR(b.p_open[w], b.p_open_true[w], 0.02 * b.p_open_true[w]);
      }
      if (b.p_closed[w] > 0 && b.p_closed_true[w] > 0) {
        EXPECT_NEAR(b.p_closed[w], b.p_closed_true[w], 0.02 * b.p_closed_true[w]);
      }
    }
  }
}

// The robots are independent: 1 thread or several give the same results.
TEST(Experiments, ResultsDoNotDependOnThreads) {
  ExperimentOptions o = one_robot();
  o.robots = 3;
  const MoveResult a = run_move180(o);
  o.threads = 3;
  const MoveResult b = run_move180(o);
  ASSERT_EQ(a.rows.size(), 3u);
  ASSERT_EQ(b.rows.size(), 3u);
  for (size_t i = 0; i < 3; ++i) {
    EXPECT_EQ(a.rows[i].trials[0].dh_mm, b.rows[i].trials[0].dh_mm);
    EXPECT_EQ(a.rows[i].trials[0].dv_mm, b.rows[i].trials[0].dv_mm);
    EXPECT_EQ(a.rows[i].trials[0].odo_mm, b.rows[i].trials[0].odo_mm);
  }
}

}  // namespace
