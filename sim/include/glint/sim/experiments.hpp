// glint/sim/experiments.hpp — the paper's experiments (§5, Tables 2 and 3,
// Fig. 9, the 90° rotations) on simulated robots running the core's
// RobotCore in closed loop. Each experiment returns plain result structs;
// printing and JSON are the caller's (app/experiment.cpp).
//
// Robots: rows 1..10 of Table 2 (paper_profiles) first, then random robots
// (random_profile) for --robots > 10. Every robot is fully independent (its
// own Robot, its own open floor): they run in parallel on oneTBB, and the
// results do not depend on the number of threads.
//
// Ground truth: the Drive's pose (heading theta unbounded), wheel travel
// (integral of |wheel angle rate| x D/2) and ground travel (contact points'
// path over the floor). Nothing of the core is changed or tuned here: the
// experiments only command the robot the way the main board would and
// measure.
#pragma once

#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include "profiles.hpp"
#include "robot.hpp"

namespace glint {
namespace sim {

struct ExperimentOptions {
  int robots = 10;      ///< robots: Table 2 rows first, then random ones
  uint64_t seed = 1;    ///< motors (paper_profiles), noise, gyro: everything random
  int trials = 0;       ///< attempts per robot (0 = the experiment's default: move180 3, rotate90 10)
  int threads = 0;      ///< worker threads (0 = all cores, 1 = serial)
  /// Speed index used for moves and rotations: 5 = P 129 (the paper used
  /// "the second calibrated velocity with P = 130" for move(180)).
  int speed = 5;
  /// Called after each robot finishes, from a worker thread (the callee
  /// synchronises): robots done, total.
  std::function<void(int done, int total)> progress;
};

/// The robots an experiment uses (profiles and their index for the seeds).
std::vector<RobotProfile> experiment_profiles(const ExperimentOptions& o);

/// Straightness criterion of the calibration experiment: the channels'
/// averaged periods (WheelChannel::period_avg_q4() / 16, as measured: the
/// simulated gears give unbiased periods, so equal measured periods are
/// equal wheel speeds; robot 64's manual correction of 3 samples makes its
/// calibrator aim for a difference) differ by at most kStraightTolSamples for
/// kStraightHoldS without interruption. An average counts only once both
/// wheels have given kFreshPeriods accepted periods since the move's start
/// (before, it still holds the previous command's level). The watch
/// continues until the absolute and the truth criteria (below) hold too, or
/// its limit. A move the controller ends as stalled is commanded again (the
/// main board's retry) and counted.
constexpr double kStraightTolSamples = 1.0;
constexpr double kStraightHoldS = 3.0;
constexpr int kFreshPeriods = 3;
constexpr double kDeltaP = 20.0;  ///< the large offset of §5, samples per turn

/// One "drive straight again" measurement.
struct StraightRun {
  bool settled = false;       ///< the criterion was met within the run
  double time_s = -1;         ///< start of the sustained window, from the start of the move (-1: never)
  double dp_initial = 0;      ///< max |P_l - P_r| over the first 3 s of fresh averages, samples
  double dp_final = 0;        ///< |P_l - P_r| at the end of the run, samples
  double p_left_final = 0, p_right_final = 0;  ///< averaged periods at the end, samples
  /// Absolute velocity too: both averaged periods within
  /// kStraightTolSamples of the calibrator's targets (the speed's period plus
  /// the wheel's manual correction) for kStraightHoldS.
  bool abs_settled = false;
  double abs_time_s = -1;     ///< start of that window, from the start of the move (-1: never)
  double abs_initial = 0;     ///< max |P_w - T_w| over the first 3 s of fresh averages, samples
  /// Truth: the last completed true turn of each wheel (samples per turn,
  /// from WheelRecord::revolutions) within kStraightTolSamples of each
  /// other for kStraightHoldS (independent of the pipeline's averages).
  bool true_settled = false;
  double true_time_s = -1;
  double run_s = 0;           ///< how long it was watched (until all criteria held, or the limit)
  int stalls = 0;             ///< moves the motion controller ended as stalled (each re-commanded)
};

struct CalibrationRow {
  std::string name;
  int robot_id = 0;
  int table2_row = 0;         ///< 1..10, 0 for random robots
  Table2Levels levels[2];     ///< 0 left, 1 right (measure_table2_levels)
  double calibrate_s = 0;     ///< how long Action::Calibrate ran
  bool calibrated = false;    ///< the record came out kCalibrated (every speed settled)
  uint16_t duty_before = 0, duty_after = 0;  ///< right wheel's duty_q8 at the speed, before/after the ΔP offset
  StraightRun large;          ///< ΔP = 20 on the right wheel
  StraightRun small;          ///< warm record on cold motors
  uint16_t warm_duty[2] = {0, 0}, cold_duty[2] = {0, 0};  ///< duty_q8 at the speed: after 3 min warm; first calibration
  int warm_stalls = 0;        ///< moves of the warm-up drive ended as stalled (re-commanded)
};

struct CalibrationResult {
  int speed = 0, target_period = 0;
  double warm_s = 0;          ///< warm-up drive before keeping the record
  std::vector<CalibrationRow> rows;
};
CalibrationResult run_calibration(const ExperimentOptions& o);

/// One move(180) attempt. Along / lateral: in the frame of the heading at
/// the start of the attempt (the robot "placed on the line").
struct MoveTrial {
  double dh_mm = 0;           ///< forward displacement - 180
  double dv_mm = 0;           ///< lateral displacement (> 0 to the left)
  double odo_mm = 0;          ///< goneDistance gained, mean of both wheels (incl. coast)
  double wheel_mm = 0;        ///< true wheel travel, mean of both wheels
  double ground_mm = 0;       ///< contact points' ground travel, mean of both wheels
  double heading_deg = 0;     ///< heading change over the attempt
  double duration_s = 0;      ///< command to rest
  double coast_mm = 0;        ///< true wheel travel after the controller switched both wheels off (mean)
  bool stalled = false, timeout = false;
};
struct MoveRow {
  std::string name;
  int robot_id = 0, table2_row = 0;
  bool calibrated = false;
  std::vector<MoveTrial> trials;
};
struct MoveResult {
  int speed = 0, target_period = 0;
  double target_mm = 180;
  std::vector<MoveRow> rows;
};
MoveResult run_move180(const ExperimentOptions& o);

/// One 90° rotation (sign: > 0 counter-clockwise).
struct RotateTrial {
  double command_deg = 0;
  double true_deg = 0;        ///< pose heading change, signed
  double odo_deg = 0;         ///< the odometer's view: (right - left goneDistance signed) / wheel base
  double gyro_deg = 0;        ///< the inertial reference's heading change
  double coast_deg = 0;       ///< true turn after the controller switched both wheels off
  bool stalled = false, timeout = false;
  double error_pct() const { return (true_deg - command_deg) / command_deg * 100.0; }  // > 0: too far
};
struct RotateRow {
  std::string name;
  int robot_id = 0, table2_row = 0;
  bool calibrated = false;
  std::vector<RotateTrial> odo;   ///< odometry alone
  std::vector<RotateTrial> gyro;  ///< ending on the inertial heading (Action::Rotate, b = 1)
  /// Odometry alone again, on the calibrated robot after kRestartRestS at
  /// rest (its motors cool) and a restart of its motor board on the record
  /// it stored (Robot::restart): what a robot calibrated once does later.
  std::vector<RotateTrial> restart;
  /// Odometry alone, on a copy of the calibrated robot whose switch-off
  /// times learn from the TRUE wheel arcs (the simulator's truth, loaded
  /// into the core through load_record() after each rotation's rest)
  /// instead of the wheels' phase: kTruthLearnTrials rotations to learn,
  /// then these. Not something a robot can do: it separates the
  /// switch-off control's own error from the phase measurement's.
  std::vector<RotateTrial> truth_learned;
};
/// Rotations the truth-learned set of rotate90 runs before it is measured.
constexpr int kTruthLearnTrials = 10;
/// Rest before the rotate90 experiment's restart, s (cool_tau_s = 300 s:
/// the motors have given up ~63 % of their warmth).
constexpr double kRestartRestS = 300.0;
struct RotateResult {
  int speed = 0, target_period = 0;
  std::vector<RotateRow> rows;
};
RotateResult run_rotate90(const ExperimentOptions& o);

/// Fig. 9 as numbers: per 5 s bin, each wheel's mean accepted period (the
/// pipeline's) and the mean true samples per turn.
struct DriftBin {
  double t0_s = 0;
  double p_open[2] = {0, 0}, p_closed[2] = {0, 0};            ///< pipeline, samples per turn (0 = no period)
  double p_open_true[2] = {0, 0}, p_closed_true[2] = {0, 0};  ///< truth
};
struct DriftRow {
  std::string name;
  int robot_id = 0, table2_row = 0;
  uint16_t duty[2] = {0, 0};  ///< the open loop's fixed duties (the first calibration), duty_q8
  std::vector<DriftBin> bins;
  int closed_restarts = 0;    ///< moves commanded after the first (a 30 m move ended, or a stall)
  int closed_stalls = 0;      ///< of them, after a stall
};
struct DriftResult {
  int speed = 0, target_period = 0;
  double duration_s = 180, bin_s = 5;
  std::vector<DriftRow> rows;
};
DriftResult run_drift(const ExperimentOptions& o);

/// Mean and sample standard deviation (n - 1; 0 for n < 2).
void mean_stdev(const std::vector<double>& v, double& mean, double& stdev);

}  // namespace sim
}  // namespace glint
