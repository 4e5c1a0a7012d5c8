// The closed-loop robot (see robot.hpp).
#include "glint/sim/robot.hpp"

#include <algorithm>
#include <cmath>

#include "drive_fast.hpp"

namespace glint {
namespace sim {

namespace {

typedef PaperTiming Timing;
constexpr double kTickS = 1.0 / double(Timing::kTimerHz);
constexpr double kMotionS = Timing::kMotionTicks * kTickS;            // 280 µs
constexpr double kMeasurementS = Timing::kMeasurementTicks * kTickS;  // 140 µs: the emitters' exposure

}  // namespace

double Robot::cycle_s() { return Timing::kCycleTicks * kTickS; }
double Robot::sample_rate_hz() { return double(Timing::kTimerHz) / (2.0 * Timing::kCycleTicks); }

Robot::Robot(const RobotProfile& profile, const RobotOptions& opt, uint64_t seed, uint64_t index,
             const Pose& start)
    : profile_(profile), opt_(opt) {
  drive_.init(profile_.drive, start, seed, index);
  for (int w = 0; w < 2; ++w) {
    optics_[w].init(profile_.optics[w], seed, index, w);
    noise_[w].init(profile_.noise, opt_.noise, seed, index, w);
  }
  core_.init(default_params(Mode::Wheel, uint8_t(opt_.adc_bits)), nullptr, 0, 0);
  core_.set_manual(1, int8_t(profile_.manual_correction));
  sched_.start();
  turn_m_ = M_PI * profile_.drive.body.wheel_diameter_m;
  if (opt_.pose_interval_s > 0) {
    poses_.push_back(TruthPose{0.0, drive_.pose(), 0.0});
    next_pose_s_ = opt_.pose_interval_s;
  }
}

void Robot::reserve_poses(double t_s) {
  if (opt_.pose_interval_s > 0 && t_s > 0 && t_s / opt_.pose_interval_s < 1e8)
    poses_.reserve(size_t(t_s / opt_.pose_interval_s) + 2);
}

void Robot::set_timeline(std::vector<Action> actions) {
  std::stable_sort(actions.begin(), actions.end(),
                   [](const Action& a, const Action& b) { return a.t_s < b.t_s; });
  timeline_ = std::move(actions);
  next_action_ = 0;
  next_action_s_ = timeline_.empty() ? HUGE_VAL : timeline_[0].t_s;
}

double Robot::odometer_mm(int w) const { return double(channel(w).distance()) / 50.0; }

void Robot::apply(const Action& a) {
  switch (a.kind) {
    case Action::Pwm:
      pwm_[0] = std::max(-1.0, std::min(1.0, a.a));
      pwm_[1] = std::max(-1.0, std::min(1.0, a.b));
      driven_ = pwm_[0] != 0.0 || pwm_[1] != 0.0;
      break;
    case Action::Speed:
      pwm_[0] = pwm_for_speed(a.a);
      pwm_[1] = pwm_for_speed(a.b);
      driven_ = pwm_[0] != 0.0 || pwm_[1] != 0.0;
      break;
    case Action::Stop:
      outputs_off();
      break;
    case Action::Block:
    case Action::Unblock: {
      const int w = a.a != 0.0 ? 1 : 0;
      blocked_[w] = a.kind == Action::Block;
      drive_.set_blocked(w, blocked_[w]);
      break;
    }
    case Action::Load:
      drive_.set_extra_load(std::max(0.0, a.a));
      break;
    case Action::Restart: {
      uint8_t bytes[CalibrationRecord::kSize];
      core_.record().encode(bytes);
      restart(bytes);
      return;  // (restart() has set the outputs)
    }
    case Action::Move:
    case Action::Rotate:
    case Action::SetSpeed:
    case Action::Calibrate:
    case Action::Halt:
      enter_controller();
      if (a.kind == Action::Move) core_.move(int16_t(std::lround(a.a)));
      if (a.kind == Action::Rotate) {
        if (a.b != 0.0) drive_.gyro_rate();  // the heading at the command
        core_.rotate(int16_t(std::lround(a.a)), a.b != 0.0, heading_cdeg());
      }
      if (a.kind == Action::SetSpeed) core_.set_speed(uint8_t(std::max(0.0, std::min(9.0, a.a))));
      if (a.kind == Action::Calibrate) core_.calibrate();
      if (a.kind == Action::Halt) core_.stop();
      break;
  }
  if (a.kind == Action::Pwm || a.kind == Action::Speed || a.kind == Action::Stop) {
    controller_ = false;
    drive_.set_brake(0, false);
    drive_.set_brake(1, false);
    braking_ = false;
  }
  update_drive_flags();
}

void Robot::outputs_off() {
  pwm_[0] = pwm_[1] = 0.0;
  driven_ = false;
  braking_ = false;
  drive_.set_brake(0, false);
  drive_.set_brake(1, false);
  update_drive_flags();
}

void Robot::update_drive_flags() {
  wheel_driven_[0] = driven_ && pwm_[0] != 0.0;
  wheel_driven_[1] = driven_ && pwm_[1] != 0.0;
  bridges_on_ = driven_ || braking_;
}

void Robot::run_until(double t_s, const Arena& arena) {
  // Whole cycles: the robot's clock is (cycles done) x cycle_s(), so it never
  // drifts from the scheduler's timing by float accumulation. (The count
  // converts as a signed integer: the same value below 2^63, and x86-64
  // has a single instruction for it, not for unsigned.)
  const double dt = cycle_s();
  while (true) {
    const double next = double(int64_t(cycles_ + 1)) * dt;
    if (next > t_s + 1e-12) break;
    next_cycle(arena, next);
  }
}

inline void Robot::next_cycle(const Arena& arena, double t1) {
  if (sched_.current().wheel == 0) {
    cycle<0>(arena, t1);
  } else {
    cycle<1>(arena, t1);
  }
}

template <int W>
inline void Robot::cycle(const Arena& arena, double t1) {
  const double t0 = t_s_;
  while (next_action_s_ <= t0 + 1e-12) {
    apply(timeline_[next_action_++]);
    next_action_s_ = next_action_ < timeline_.size() ? timeline_[next_action_].t_s : HUGE_VAL;
  }
  // Motion phase: H-bridges driven with the PWM (if the robot is driven);
  // measurement phase: bridges off (coast), emitters on; its end samples
  // wheel W (the scheduler alternates them). The sample's noise does not
  // depend on the mechanics: it is drawn first, where the processor can
  // work on it while the drive waits on its long chain of dependent
  // operations (the same draws in the same order).
  sched_.next();
  ++cycles_;
  t_s_ = t1;
  const bool driven = wheel_driven_[W];  // driven_ && pwm_[W] != 0.0
  const double noise_v = noise_[W].volts(t_s_, driven);
  // (A braking wheel needs its bridge in the motion phase too, both
  // low-side switches on, even when neither wheel is driven.)
  drive_.cycle_inline(kMotionS, kMeasurementS, pwm_, bridges_on_, arena);
  sample<W>(driven, noise_v);
  sched_.next();
  // The controller ticks once per pair of samples (1190 Hz) and sets the
  // PWM for the next motion phases, as the firmware's main loop would.
  if (W == 1 && controller_) {
    // The inertial reference is read only when a rotation ends on it (and
    // at the truth records below): each reading is the mean rate since the
    // previous one, so fewer readings integrate the same heading.
    if (core_.uses_heading()) drive_.gyro_rate();
    core_.tick(core_.uses_heading() ? heading_cdeg() : 0);
    const RobotCore<>::Output o = core_.output();
    for (int w = 0; w < 2; ++w) {
      pwm_[w] = o.on[w] ? o.dir[w] * (o.duty_q8[w] / 65280.0) : 0.0;
      drive_.set_brake(w, o.brake[w]);
    }
    braking_ = o.brake[0] || o.brake[1];
    driven_ = o.on[0] || o.on[1];
    update_drive_flags();
  }

  // (next_pose_s_ is +inf when poses are not recorded.)
  if (t_s_ + 1e-12 >= next_pose_s_) {
    drive_.gyro_rate();
    poses_.push_back(TruthPose{t_s_, drive_.pose(), drive_.gyro_heading()});
    next_pose_s_ += opt_.pose_interval_s;
  }
}

template <int W>
inline void Robot::sample(bool driven, double noise_v) {
  WheelRecord& r = rec_[W];
  // True turns of the wheel's travelled angle (clocks the displacement
  // events; completed turns are the truth below).
  const double turns = drive_.wheel_travel(W) / turn_m_;
  const double v = optics_[W].volts(drive_.wheel_angle(W), kMeasurementS, turns) + noise_v;
  const uint16_t adc = adc_convert(v, profile_.optics[W].adc_vref_v, opt_.adc_bits);
  const uint64_t n = r.samples++;
  if (opt_.record_trace) {
    r.adc.push_back(adc);
    r.driven.push_back(driven ? 1 : 0);
  }
  const double a8 = opt_.adc_bits > 8 ? adc / 4.0 : double(adc);
  r.amp_min = std::min(r.amp_min, a8);
  r.amp_max = std::max(r.amp_max, a8);

  const uint8_t ev = controller_ ? core_.sample(uint8_t(W), adc)
                                 : core_.sample_open_loop(uint8_t(W), adc, driven);
  if (ev && opt_.record_events) {
    // The same order as `glint detect` writes them.
    if (ev & event::kRejected) r.events.push_back({n, event::kRejected, channel(W).rejected_q4() / 16.0});
    if (ev & event::kPeriod) r.events.push_back({n, event::kPeriod, channel(W).period_q4() / 16.0});
    if (ev & event::kStallStart) r.events.push_back({n, event::kStallStart, 0.0});
    if (ev & event::kStallEnd) r.events.push_back({n, event::kStallEnd, 0.0});
  }

  // Truth: completed turns of the wheel's travelled angle (what goneDistance
  // counts: forward and backward alike), and true stalls (driven, blocked).
  // (next_turn_[W] is double(r.revolutions.size() + 1), kept beside the
  // record: the robot alone appends to it.)
  while (next_turn_[W] <= turns + 1e-12) {
    r.revolutions.push_back(n);
    next_turn_[W] += 1.0;
  }
  // A wheel is truly stalled while driven and held (a scenario block), or
  // while driven and not turning for 0.1 s (119 samples) on its own (a robot
  // pressed against a wall or an object its motor cannot move, a glue arc
  // its torque cannot pass): |omega| < 0.5 rad/s (< 0.08 turns/s, a turn
  // would take 12 s). The first 0.1 s of such a stall counts too (the
  // interval starts where the wheel stopped).
  const bool still = driven && std::fabs(drive_.wheel_omega(W)) < 0.5;
  if (!still) still_since_[W] = UINT64_MAX;
  else if (still_since_[W] == UINT64_MAX) still_since_[W] = n;
  const bool stalled = driven && (blocked_[W] || (still && n - still_since_[W] >= 119));
  if (stalled && !in_stall_[W])
    r.stalls.push_back({blocked_[W] || still_since_[W] == UINT64_MAX ? n : still_since_[W], UINT64_MAX});
  if (!stalled && in_stall_[W]) r.stalls.back().end = n;
  in_stall_[W] = stalled;
}

int32_t Robot::heading_cdeg() const {
  return int32_t(std::lround(drive_.gyro_heading() * 18000.0 / M_PI));
}

void Robot::feed_forward(uint32_t& k_q8, uint16_t& offset_q8) const {
  // The factory record: duty = K / P + offset through the feed-forward
  // table's points at P = 90 and P = 160 (478 and 269 mm/s).
  const double k_mm = M_PI * profile_.drive.body.wheel_diameter_m * 1000.0 * sample_rate_hz();
  const double d90 = std::fabs(pwm_for_speed(k_mm / 90.0)), d160 = std::fabs(pwm_for_speed(k_mm / 160.0));
  // d = K / P + off: K = (d90 - d160) / (1/90 - 1/160), off = d160 - K / 160 (duty as a fraction).
  const double K = (d90 - d160) / (1.0 / 90.0 - 1.0 / 160.0);
  const double off = d160 - K / 160.0;
  const double full = 65280.0;  // duty_q8 of full PWM (255 << 8)
  k_q8 = uint32_t(std::max(0.0, K * full));
  offset_q8 = uint16_t(std::max(0.0, std::min(65535.0, off * full)));
}

void Robot::restart(const uint8_t* record) {
  uint32_t k = 0;
  uint16_t off = 0;
  feed_forward(k, off);
  core_.init(default_params(Mode::Wheel, uint8_t(opt_.adc_bits)), record, k, off);
  if (core_.record().flags & CalibrationRecord::kDefaulted) core_.set_manual(1, int8_t(profile_.manual_correction));
  ff_ready_ = true;
  // The board's outputs are off at power-up, whoever drove the motors
  // before (the controller's next tick drives them from the new core; an
  // open-loop Pwm action is not re-applied).
  outputs_off();
}

void Robot::enter_controller() {
  if (!ff_ready_) {
    uint32_t k = 0;
    uint16_t off = 0;
    feed_forward(k, off);
    core_.set_feed_forward(k, off);
    ff_ready_ = true;
  }
  controller_ = true;
}

void Robot::run_until_idle(double t_max_s, const Arena& arena) {
  const double dt = cycle_s();
  // Let a command given at the current time be applied first.
  while (true) {
    const double next = double(int64_t(cycles_ + 1)) * dt;
    if (!(next <= t_max_s + 1e-12)) break;
    next_cycle(arena, next);
    if (next_action_ >= timeline_.size() && controller_ && !core_.motion().busy() && !core_.calibrating()) break;
  }
}

double Robot::pwm_for_speed(double mm_s) const {
  if (mm_s == 0.0) return 0.0;
  if (ff_speed_.empty()) build_feed_forward();
  const double s = std::fabs(mm_s);
  const double sign = mm_s < 0 ? -1.0 : 1.0;
  // ff_speed_ rises with ff_duty_; interpolate (clamped at the ends).
  if (s <= ff_speed_.front()) return sign * ff_duty_.front();
  for (size_t i = 1; i < ff_speed_.size(); ++i) {
    if (s <= ff_speed_[i]) {
      const double f = (s - ff_speed_[i - 1]) / (ff_speed_[i] - ff_speed_[i - 1]);
      return sign * (ff_duty_[i - 1] + f * (ff_duty_[i] - ff_duty_[i - 1]));
    }
  }
  return sign * ff_duty_.back();
}

void Robot::build_feed_forward() const {
  // The manufacturer's table: a robot whose both motors are the mean of this
  // robot's two (cold), driven under the phase scheme on open floor, steady
  // wheel speed after 1 s at each of 13 duties. Per-wheel differences then show as
  // the robot's slew, as on the real robots before calibration.
  Drive::Params p = profile_.drive;
  MotorParams m = p.motor[0];
  const MotorParams& b = p.motor[1];
  m.k_vs = 0.5 * (m.k_vs + b.k_vs);
  m.r_ohm = 0.5 * (m.r_ohm + b.r_ohm);
  m.coulomb_nm = 0.5 * (m.coulomb_nm + b.coulomb_nm);
  m.viscous_nms = 0.5 * (m.viscous_nms + b.viscous_nms);
  m.glue_nm = 0.0;
  m.warm_gain = 0.0;
  p.motor[0] = p.motor[1] = m;
  const Arena open = Arena::open(100.0);
  ff_duty_.clear();
  ff_speed_.clear();
  const double r_mm = 0.5 * p.body.wheel_diameter_m * 1000.0;
  for (int i = 1; i <= 13; ++i) {
    const double duty = 0.1 + 0.075 * (i - 1);  // 0.10 ... 1.00
    Drive d;
    Pose start;
    start.x = start.y = 50.0;
    d.init(p, start, 0, 0);
    const double pwm[2] = {duty, duty};
    const int cycles = int(1.0 / cycle_s());
    double a0 = 0, t_avg = 0;
    for (int c = 0; c < cycles; ++c) {
      d.cycle(kMotionS, kMeasurementS, pwm, true, open);
      if (c == cycles - int(0.25 / cycle_s())) a0 = d.wheel_angle(0), t_avg = 0;
      if (c >= cycles - int(0.25 / cycle_s())) t_avg += cycle_s();
    }
    const double speed = (d.wheel_angle(0) - a0) / t_avg * r_mm;  // mean over the last 0.25 s
    if (!ff_speed_.empty() && speed <= ff_speed_.back()) continue;  // not moving yet / flat
    ff_duty_.push_back(duty);
    ff_speed_.push_back(speed);
  }
  if (ff_speed_.empty()) {  // a motor that cannot move at all: full duty
    ff_duty_.push_back(1.0);
    ff_speed_.push_back(0.0);
  }
}

}  // namespace sim
}  // namespace glint
