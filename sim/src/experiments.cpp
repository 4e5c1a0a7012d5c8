// The paper's experiments on simulated robots (see experiments.hpp).
#include "glint/sim/experiments.hpp"

#include <tbb/blocked_range.h>
#include <tbb/info.h>
#include <tbb/parallel_for.h>
#include <tbb/task_arena.h>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <stdexcept>

#include "glint/calibration_record.hpp"
#include "glint/motion_controller.hpp"
#include "glint/velocity_calibrator.hpp"

namespace glint {
namespace sim {

namespace {

using Motion = MotionController<MotionConfig<> >;

constexpr double kPi = 3.14159265358979323846;
constexpr double kWatchStepS = 0.01;   // the straightness watch looks every 10 ms
constexpr int16_t kLongMoveMm = 30000; // a "long move": 30 m, ~90 s at P = 129
constexpr double kCalibrateMaxS = 300; // 10 speeds x (10 s timeout + 0.3 s rest) is 103 s at most
constexpr double kRestS = 1.0;         // after a command: wheels at rest, coast learned (0.2 s)

// One robot's open floor: no walls, 1 km square (a 3-minute drive at
// 330 mm/s is 60 m), the robot in its middle.
Arena open_floor() { return Arena::open(1000.0); }
Pose start_pose() {
  Pose p;
  p.x = p.y = 500.0;
  return p;
}

RobotOptions quiet_options() {
  RobotOptions o;
  o.record_trace = false;
  o.record_events = false;
  o.pose_interval_s = 0;  // the experiments read drive().pose() directly
  return o;
}

void command(Robot& r, Action::Kind k, double a = 0, double b = 0) {
  r.set_timeline({Action{r.time_s(), k, a, b}});
}

// Run f(i) for every robot, in parallel (threads: 0 = all cores, 1 = serial).
template <typename F>
void for_robots(const ExperimentOptions& o, size_t n, F f) {
  std::atomic<int> done{0};
  auto one = [&](size_t i) {
    f(i);
    const int d = ++done;
    if (o.progress) o.progress(d, int(n));
  };
  if (o.threads == 1 || n <= 1) {
    for (size_t i = 0; i < n; ++i) one(i);
    return;
  }
  tbb::task_arena arena(o.threads > 0 ? std::min(o.threads, tbb::info::default_concurrency())
                                      : tbb::task_arena::automatic);
  arena.execute([&] {
    tbb::parallel_for(tbb::blocked_range<size_t>(0, n, 1), [&](const tbb::blocked_range<size_t>& r) {
      for (size_t i = r.begin(); i != r.end(); ++i) one(i);
    });
  });
}

int table2_row_of(const RobotProfile& p, size_t i) {
  return p.name.rfind("paper-", 0) == 0 ? int(i) + 1 : 0;
}

// The table's robot columns of any result row.
template <typename Row>
void identify(Row& row, const RobotProfile& p, size_t i) {
  row.name = p.name;
  row.robot_id = p.id;
  row.table2_row = table2_row_of(p, i);
}

// A robot built and calibrated (Action::Calibrate until idle).
struct Calibrated {
  double calibrate_s = 0;
  bool calibrated = false;
};
Calibrated calibrate(Robot& r, const Arena& arena) {
  const double t0 = r.time_s();
  command(r, Action::Calibrate);
  r.run_until_idle(t0 + kCalibrateMaxS, arena);
  Calibrated c;
  c.calibrate_s = r.time_s() - t0;
  c.calibrated = (r.core().record().flags & CalibrationRecord::kCalibrated) != 0;
  return c;
}

// Averaged period of wheel w, samples (0 = none yet).
double avg_period(const Robot& r, int w) { return r.channel(w).period_avg_q4() / 16.0; }

// A sustained-window tracker: time of the first window of `hold` seconds in
// which ok() held throughout.
struct Window {
  double start = -1, found = -1;
  void update(bool ok, double t) {
    if (found >= 0) return;
    if (!ok) {
      start = -1;
      return;
    }
    if (start < 0) start = t;
    if (t - start >= kStraightHoldS - 1e-9) found = start;
  }
};

// Samples of the last completed true turn of wheel w (0 = fewer than two
// turns since sample `from`).
double last_true_period(const Robot& r, int w, uint64_t from) {
  const auto& v = r.record(w).revolutions;
  if (v.size() < 2 || v[v.size() - 2] < from) return 0.0;
  return double(v.back() - v[v.size() - 2]);
}

// Accepted periods of wheel w since its sample `from` (events are recorded).
int fresh_periods(const Robot& r, int w, uint64_t from) {
  int n = 0;
  const auto& ev = r.record(w).events;
  for (size_t k = ev.size(); k-- > 0 && ev[k].sample >= from;)
    if (ev[k].kind & event::kPeriod) ++n;
  return n;
}

// Watch a long move (already commanded at the robot's current time; the
// robot records events) until the averaged periods agree (see
// experiments.hpp), or max_s. Moves are chained if one ends (30 m) and
// re-commanded after a stall (counted).
StraightRun watch_straight(Robot& r, const Arena& arena, double max_s) {
  StraightRun s;
  const double t0 = r.time_s();
  const uint64_t from[2] = {r.record(0).samples, r.record(1).samples};
  Window diff, abs, truth;
  bool first = true;
  double t_fresh = 0;
  int fresh[2] = {0, 0};
  while (r.time_s() - t0 < max_s - 1e-9) {
    r.run_until(r.time_s() + kWatchStepS, arena);
    if (r.core().motion().state() == Motion::kStalled) ++s.stalls;
    if (!r.core().motion().busy()) command(r, Action::Move, kLongMoveMm);
    const double t = r.time_s() - t0;
    const double tl = last_true_period(r, 0, from[0]), tr = last_true_period(r, 1, from[1]);
    truth.update(tl > 0 && tr > 0 && std::fabs(tl - tr) <= kStraightTolSamples, t);
    for (int w = 0; w < 2; ++w)
      if (fresh[w] < kFreshPeriods) fresh[w] = fresh_periods(r, w, from[w]);
    const double pl = avg_period(r, 0), pr = avg_period(r, 1);
    if (fresh[0] < kFreshPeriods || fresh[1] < kFreshPeriods || pl <= 0 || pr <= 0) {
      diff.update(false, t);
      abs.update(false, t);
      continue;
    }
    const double dp = std::fabs(pl - pr);
    // The calibrator's own targets: the speed's period plus the wheel's manual correction.
    const double T = SpeedTable::target_period(r.core().calibrator().speed());
    const double ab = std::max(std::fabs(pl - T - r.core().record().manual[0]),
                               std::fabs(pr - T - r.core().record().manual[1]));
    if (first) t_fresh = t, first = false;
    if (t - t_fresh <= 3.0 + 1e-9) {
      s.dp_initial = std::max(s.dp_initial, dp);
      s.abs_initial = std::max(s.abs_initial, ab);
    }
    s.dp_final = dp;
    s.p_left_final = pl;
    s.p_right_final = pr;
    diff.update(dp <= kStraightTolSamples, t);
    abs.update(ab <= kStraightTolSamples, t);
    if (diff.found >= 0 && abs.found >= 0 && truth.found >= 0) break;
  }
  s.settled = diff.found >= 0;
  s.time_s = diff.found;
  s.abs_settled = abs.found >= 0;
  s.abs_time_s = abs.found;
  s.true_settled = truth.found >= 0;
  s.true_time_s = truth.found;
  s.run_s = r.time_s() - t0;
  command(r, Action::Halt);
  r.run_until(r.time_s() + kRestS, arena);
  return s;
}

// Robot i of the experiment (the same seeds as `glint simulate` gives robot i).
Robot make_robot(const RobotProfile& p, const ExperimentOptions& o, size_t i, bool events = false) {
  RobotOptions opt = quiet_options();
  opt.record_events = events;
  return Robot(p, opt, o.seed, uint64_t(i), start_pose());
}

// Every experiment's start: the speed index (o.speed clamped to 0..9) and
// its target period into the result, one row per robot; returns the robots.
template <typename Result>
std::vector<RobotProfile> begin_result(Result& res, const ExperimentOptions& o) {
  res.speed = std::max(0, std::min(9, o.speed));
  res.target_period = SpeedTable::target_period(uint8_t(res.speed));
  std::vector<RobotProfile> profiles = experiment_profiles(o);
  res.rows.resize(profiles.size());
  return profiles;
}

// A calibrated robot at speed S, rested (kRestS): where move180 and rotate90
// start. `calibrated`: the record came out kCalibrated.
Robot calibrated_at_speed(const RobotProfile& p, const ExperimentOptions& o, size_t i, uint8_t S,
                          const Arena& arena, bool& calibrated) {
  Robot r = make_robot(p, o, i);
  calibrated = calibrate(r, arena).calibrated;
  command(r, Action::SetSpeed, S);
  r.run_until(r.time_s() + kRestS, arena);
  return r;
}

}  // namespace

void mean_stdev(const std::vector<double>& v, double& mean, double& stdev) {
  mean = stdev = 0;
  if (v.empty()) return;
  for (double x : v) mean += x;
  mean /= double(v.size());
  if (v.size() < 2) return;
  double ss = 0;
  for (double x : v) ss += (x - mean) * (x - mean);
  stdev = std::sqrt(ss / double(v.size() - 1));
}

std::vector<RobotProfile> experiment_profiles(const ExperimentOptions& o) {
  const Physics& phys = physics_defaults();
  std::vector<RobotProfile> v = paper_profiles(phys, o.seed);
  const int n = std::max(1, o.robots);
  if (int(v.size()) > n) v.resize(size_t(n));
  for (int i = int(v.size()); i < n; ++i) v.push_back(random_profile(phys, o.seed, uint64_t(i)));
  return v;
}

// ---------------------------------------------------------------------------
// Table 2 and the first experiment of §5.

CalibrationResult run_calibration(const ExperimentOptions& o) {
  CalibrationResult res;
  const auto profiles = begin_result(res, o);
  const uint8_t S = uint8_t(res.speed);
  res.warm_s = 180;
  const Arena arena = open_floor();
  for_robots(o, profiles.size(), [&](size_t i) {
    const RobotProfile& p = profiles[i];
    CalibrationRow& row = res.rows[i];
    identify(row, p, i);
    for (int w = 0; w < 2; ++w) row.levels[w] = measure_table2_levels(p.optics[w], p.noise, o.seed, i, w);

    // --- Large ΔP: calibrate, then lengthen the right wheel's period by 20.
    {
      Robot r = make_robot(p, o, i, true);
      const Calibrated c = calibrate(r, arena);
      row.calibrate_s = c.calibrate_s;
      row.calibrated = c.calibrated;
      CalibrationRecord& rec = r.core().record();
      row.cold_duty[0] = rec.duty_q8[S][0];
      row.cold_duty[1] = rec.duty_q8[S][1];
      // The calibrator's plant model P ~ 1 / (duty - offset): the period
      // P + ΔP needs (duty - offset) x P / (P + ΔP) (P: the wheel's target).
      const double off = DefaultCalibratorConfig::kOffset;
      const double T = SpeedTable::target_period(S) + rec.manual[1];
      const double d = rec.duty_q8[S][1];
      row.duty_before = rec.duty_q8[S][1];
      row.duty_after = uint16_t(std::lround(off + (d - off) * T / (T + kDeltaP)));
      // SetSpeed stores the selected speed's duties before loading S: select
      // another speed first if S is the one selected, so the store does not
      // overwrite the offset.
      if (r.core().calibrator().speed() == S) {
        command(r, Action::SetSpeed, (S + 1) % 10);
        r.run_until(r.time_s() + r.cycle_s() * 4, arena);
      }
      rec.duty_q8[S][1] = row.duty_after;
      r.set_timeline({Action{r.time_s(), Action::SetSpeed, double(S)},
                      Action{r.time_s(), Action::Move, double(kLongMoveMm)}});
      row.large = watch_straight(r, arena, 90.0);
    }

    // --- Small ΔP: warm corrections on cold motors.
    {
      Robot warm = make_robot(p, o, i);
      calibrate(warm, arena);
      warm.set_timeline({Action{warm.time_s(), Action::SetSpeed, double(S)},
                         Action{warm.time_s(), Action::Move, double(kLongMoveMm)}});
      const double t_end = warm.time_s() + res.warm_s;
      while (warm.time_s() + Robot::cycle_s() <= t_end + 1e-12) {  // run_until stops on whole cycles
        warm.run_until(std::min(t_end, warm.time_s() + 0.1), arena);
        if (warm.core().motion().state() == Motion::kStalled) ++row.warm_stalls;
        if (!warm.core().motion().busy()) command(warm, Action::Move, kLongMoveMm);  // chained / retried
      }
      command(warm, Action::Halt);  // a finished move keeps its warm duties (store)
      warm.run_until(warm.time_s() + kRestS, arena);
      uint8_t bytes[CalibrationRecord::kSize];
      warm.core().record().encode(bytes);
      row.warm_duty[0] = warm.core().record().duty_q8[S][0];
      row.warm_duty[1] = warm.core().record().duty_q8[S][1];

      Robot cold = make_robot(p, o, i, true);
      cold.core().record().decode(bytes, 0, 0);
      cold.set_timeline({Action{0.0, Action::SetSpeed, double(S)}, Action{0.0, Action::Move, double(kLongMoveMm)}});
      row.small = watch_straight(cold, arena, 60.0);
    }
  });
  return res;
}

// ---------------------------------------------------------------------------
// Table 3: move(180).

MoveResult run_move180(const ExperimentOptions& o) {
  MoveResult res;
  const auto profiles = begin_result(res, o);
  const uint8_t S = uint8_t(res.speed);
  const int trials = o.trials > 0 ? o.trials : 3;
  const Arena arena = open_floor();
  for_robots(o, profiles.size(), [&](size_t i) {
    const RobotProfile& p = profiles[i];
    MoveRow& row = res.rows[i];
    identify(row, p, i);
    Robot r = calibrated_at_speed(p, o, i, S, arena, row.calibrated);
    for (int k = 0; k < trials; ++k) {
      MoveTrial t;
      const Pose p0 = r.drive().pose();
      double odo0[2], wheel0[2], ground0[2];
      for (int w = 0; w < 2; ++w) {
        odo0[w] = r.odometer_mm(w);
        wheel0[w] = r.true_travel_mm(w);
        ground0[w] = r.drive().ground_travel(w) * 1000.0;
      }
      const double t0 = r.time_s();
      command(r, Action::Move, res.target_mm);
      r.run_until_idle(t0 + 10.0, arena);
      t.stalled = r.core().motion().state() == Motion::kStalled;
      t.timeout = r.core().motion().busy();
      if (t.timeout) command(r, Action::Halt);
      const double off_travel = 0.5 * (r.true_travel_mm(0) + r.true_travel_mm(1));
      const double t_off = r.time_s();
      r.run_until(r.time_s() + kRestS, arena);
      t.coast_mm = 0.5 * (r.true_travel_mm(0) + r.true_travel_mm(1)) - off_travel;
      t.duration_s = t_off - t0;
      const Pose p1 = r.drive().pose();
      const double dx = (p1.x - p0.x) * 1000.0, dy = (p1.y - p0.y) * 1000.0;
      const double c = std::cos(p0.theta), s = std::sin(p0.theta);
      t.dh_mm = dx * c + dy * s - res.target_mm;
      t.dv_mm = -dx * s + dy * c;
      t.heading_deg = (p1.theta - p0.theta) * 180.0 / kPi;
      for (int w = 0; w < 2; ++w) {
        t.odo_mm += 0.5 * (r.odometer_mm(w) - odo0[w]);
        t.wheel_mm += 0.5 * (r.true_travel_mm(w) - wheel0[w]);
        t.ground_mm += 0.5 * (r.drive().ground_travel(w) * 1000.0 - ground0[w]);
      }
      row.trials.push_back(t);
    }
  });
  return res;
}

// ---------------------------------------------------------------------------
// 90° rotations.

namespace {

// The truth-learned set's learning step (see RotateRow::truth_learned):
// after a rotation of `deg` that started on the record's times `before`,
// each wheel's slot moves by half its relative arc error on the true arc
// `true_mm`, t (1 + (target - true) / (2 true)), at most a quarter of t.
// (The controller's own rule on the phase's arc steps by about 0.29 of the
// error, at most an eighth after its 1:1 mean; a review rebuilt this set
// with that rule: 1.6, 1.8, 1.3 % typical on seeds 1-3 against 1.7, 2.0,
// 1.5 % with this one.) The record goes back into the core through
// load_record() (at rest, after the learning: the only way a time learned
// since the start is replaced).
void learn_from_truth(Robot& r, double deg, const uint16_t (&before)[CalibrationRecord::kRotTimes],
                      const double (&true_mm)[2]) {
  CalibrationRecord rec = r.core().record();
  for (int i = 0; i < CalibrationRecord::kRotTimes; ++i) rec.rot_t_q4[i] = before[i];
  const double target_mm = double(r.core().motion().target_du()) / 50.0;  // the rotation's arc per wheel (du: 1/50 mm)
  for (int w = 0; w < 2; ++w) {
    // deg > 0: the left wheel turns back (slot 0), the right forward (slot 3).
    const int slot = w == 0 ? (deg > 0 ? 0 : 1) : (deg > 0 ? 3 : 2);
    const double old = before[slot];
    if (old <= 0 || true_mm[w] <= 0.5) continue;
    double t = old * (1.0 + 0.5 * (target_mm - true_mm[w]) / true_mm[w]);
    t = std::min(std::max(t, 0.75 * old), 1.25 * old);
    t = std::min(std::max(t, 16.0), double(MotionConfig<>::kRotTimeMaxQ4));
    rec.rot_t_q4[slot] = uint16_t(std::lround(t));
  }
  uint8_t bytes[CalibrationRecord::kSize];
  rec.encode(bytes);
  if (!r.core().load_record(bytes)) throw std::logic_error("rotate90: load_record refused the truth-learned record");
}

void rotations(Robot& r, const Arena& arena, int n, bool gyro, std::vector<RotateTrial>& out,
               bool truth_learned = false) {
  // Arc per degree the controller uses (MotionConfig: the effective wheel
  // base of an in-place turn, kRotBaseDu).
  const double arc_mm_per_deg = kPi * MotionConfig<>::kRotBaseDu / 50.0 / 360.0;
  for (int k = 0; k < n; ++k) {
    uint16_t before[CalibrationRecord::kRotTimes];
    for (int i = 0; i < CalibrationRecord::kRotTimes; ++i) before[i] = r.core().record().rot_t_q4[i];
    const double travel0[2] = {r.drive().wheel_travel(0), r.drive().wheel_travel(1)};
    RotateTrial t;
    t.command_deg = (k % 2 == 0) ? 90.0 : -90.0;
    // The inertial reference integrates when it is read (Drive::gyro_rate):
    // read it at the start and the end of each rotation.
    r.drive().gyro_rate();
    const double th0 = r.drive().pose().theta, g0 = r.drive().gyro_heading();
    const double odo0 = r.odometer_mm(0) + r.odometer_mm(1);
    const double t0 = r.time_s();
    command(r, Action::Rotate, t.command_deg, gyro ? 1.0 : 0.0);
    r.run_until_idle(t0 + 10.0, arena);
    t.stalled = r.core().motion().state() == Motion::kStalled;
    t.timeout = r.core().motion().busy();
    if (t.timeout) command(r, Action::Halt);
    const double th_off = r.drive().pose().theta;
    r.run_until(r.time_s() + kRestS, arena);
    t.coast_deg = (r.drive().pose().theta - th_off) * 180.0 / kPi;
    t.true_deg = (r.drive().pose().theta - th0) * 180.0 / kPi;
    r.drive().gyro_rate();
    t.gyro_deg = (r.drive().gyro_heading() - g0) * 180.0 / kPi;
    const double odo = 0.5 * (r.odometer_mm(0) + r.odometer_mm(1) - odo0);  // mean wheel arc, mm
    t.odo_deg = (t.command_deg > 0 ? 1.0 : -1.0) * odo / arc_mm_per_deg;
    out.push_back(t);
    if (truth_learned) {
      const double true_mm[2] = {1000.0 * (r.drive().wheel_travel(0) - travel0[0]),
                                 1000.0 * (r.drive().wheel_travel(1) - travel0[1])};
      learn_from_truth(r, t.command_deg, before, true_mm);
    }
  }
}

}  // namespace

RotateResult run_rotate90(const ExperimentOptions& o) {
  RotateResult res;
  const auto profiles = begin_result(res, o);
  const uint8_t S = uint8_t(res.speed);
  const int trials = o.trials > 0 ? o.trials : 10;
  const Arena arena = open_floor();
  for_robots(o, profiles.size(), [&](size_t i) {
    const RobotProfile& p = profiles[i];
    RotateRow& row = res.rows[i];
    identify(row, p, i);
    Robot r = calibrated_at_speed(p, o, i, S, arena, row.calibrated);
    // The same calibrated robot three times: rotating on odometry alone,
    // (a copy from this state) on the inertial heading, and (another
    // copy) on odometry alone after a rest and a restart on its record.
    Robot g = r, b = r, tl = r;
    rotations(r, arena, trials, false, row.odo);
    rotations(g, arena, trials, true, row.gyro);
    uint8_t bytes[CalibrationRecord::kSize];
    b.core().record().encode(bytes);
    b.run_until(b.time_s() + kRestartRestS, arena);
    b.restart(bytes);
    command(b, Action::SetSpeed, S);
    b.run_until(b.time_s() + kRestS, arena);
    rotations(b, arena, trials, false, row.restart);
    std::vector<RotateTrial> learning;
    rotations(tl, arena, kTruthLearnTrials, false, learning, true);
    rotations(tl, arena, trials, false, row.truth_learned, true);
  });
  return res;
}

// ---------------------------------------------------------------------------
// Fig. 9: periods over 3 minutes from cold, open loop and auto-corrected.

namespace {

// Mean accepted period and mean true samples per turn of wheel w in bins.
void bin_periods(const Robot& r, int w, double bin_s, size_t nbins, std::vector<DriftBin>& bins, bool closed) {
  const double rate = Robot::sample_rate_hz();
  std::vector<double> sum(nbins, 0.0), sum_true(nbins, 0.0);
  std::vector<int> cnt(nbins, 0), cnt_true(nbins, 0);
  for (const PipelineEvent& e : r.record(w).events) {
    if (!(e.kind & event::kPeriod)) continue;
    const size_t b = size_t(double(e.sample) / rate / bin_s);
    if (b >= nbins) continue;
    sum[b] += e.value;
    ++cnt[b];
  }
  const auto& rev = r.record(w).revolutions;
  for (size_t k = 1; k < rev.size(); ++k) {
    const size_t b = size_t(double(rev[k]) / rate / bin_s);
    if (b >= nbins) continue;
    sum_true[b] += double(rev[k] - rev[k - 1]);
    ++cnt_true[b];
  }
  for (size_t b = 0; b < nbins; ++b) {
    double& p = closed ? bins[b].p_closed[w] : bins[b].p_open[w];
    double& pt = closed ? bins[b].p_closed_true[w] : bins[b].p_open_true[w];
    p = cnt[b] ? sum[b] / cnt[b] : 0.0;
    pt = cnt_true[b] ? sum_true[b] / cnt_true[b] : 0.0;
  }
}

}  // namespace

DriftResult run_drift(const ExperimentOptions& o) {
  DriftResult res;
  const auto profiles = begin_result(res, o);
  const uint8_t S = uint8_t(res.speed);
  const Arena arena = open_floor();
  const size_t nbins = size_t(std::lround(res.duration_s / res.bin_s));
  for_robots(o, profiles.size(), [&](size_t i) {
    const RobotProfile& p = profiles[i];
    DriftRow& row = res.rows[i];
    identify(row, p, i);
    row.bins.resize(nbins);
    for (size_t b = 0; b < nbins; ++b) row.bins[b].t0_s = double(b) * res.bin_s;

    // The robot's initial calibration (a robot of its own; the two runs
    // below start from cold with its record).
    uint8_t bytes[CalibrationRecord::kSize];
    {
      Robot c = make_robot(p, o, i);
      calibrate(c, arena);
      c.core().record().encode(bytes);
      row.duty[0] = c.core().record().duty_q8[S][0];
      row.duty[1] = c.core().record().duty_q8[S][1];
    }
    RobotOptions opt = quiet_options();
    opt.record_events = true;
    {
      // Open loop: the calibrated duties, fixed (as the motor board without
      // auto-correction would drive).
      Robot r(p, opt, o.seed, uint64_t(i), start_pose());
      r.set_timeline({Action{0.0, Action::Pwm, row.duty[0] / 65280.0, row.duty[1] / 65280.0}});
      r.run_until(res.duration_s, arena);
      bin_periods(r, 0, res.bin_s, nbins, row.bins, false);
      bin_periods(r, 1, res.bin_s, nbins, row.bins, false);
    }
    {
      // Closed loop: the same record, a long move at the same speed
      // (auto-correction on), chained if a move ends.
      Robot r(p, opt, o.seed, uint64_t(i), start_pose());
      r.core().record().decode(bytes, 0, 0);
      r.set_timeline({Action{0.0, Action::SetSpeed, double(S)}, Action{0.0, Action::Move, double(kLongMoveMm)}});
      while (r.time_s() + Robot::cycle_s() <= res.duration_s + 1e-12) {
        r.run_until(std::min(res.duration_s, r.time_s() + 0.1), arena);
        if (r.core().motion().state() == Motion::kStalled) ++row.closed_stalls;
        if (!r.core().motion().busy()) {
          command(r, Action::Move, kLongMoveMm);  // chained, or retried after a stall
          ++row.closed_restarts;
        }
      }
      bin_periods(r, 0, res.bin_s, nbins, row.bins, true);
      bin_periods(r, 1, res.bin_s, nbins, row.bins, true);
    }
  });
  return res;
}

}  // namespace sim
}  // namespace glint
