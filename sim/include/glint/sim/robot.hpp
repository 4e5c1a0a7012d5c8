// glint/sim/robot.hpp — one simulated robot in closed loop: its drive, its two
// gear sensors with noise and ADC, the core phase scheduler that switches
// them, and the core pipeline (one WheelChannel per wheel) on its own samples,
// exactly as the firmware would run it; ground truth recorded beside it.
#pragma once

#include <cmath>
#include <cstdint>
#include <string>
#include <vector>

#include "drive.hpp"
#include "glint/params.hpp"
#include "glint/phase_scheduler.hpp"
#include "glint/robot_core.hpp"
#include "glint/wheel_channel.hpp"
#include "optics.hpp"
#include "profiles.hpp"

namespace glint {
namespace sim {

/// A timed command in a robot's timeline (scenario).
struct Action {
  enum Kind : uint8_t {
    Pwm,        ///< a = left duty, b = right duty (-1..1)
    Speed,      ///< a = left, b = right wheel speed, mm/s (open-loop feed-forward from the nominal motor)
    Stop,       ///< both motors off (not driven)
    Block,      ///< a = wheel (0 left, 1 right): held, cannot turn
    Unblock,    ///< a = wheel
    Load,       ///< a = extra force against the motion, N (0 = none)
    // The robot's own controller (core RobotCore: calibrator + motion
    // controller, as the firmware runs it). Any of these switches the robot
    // to controller mode; Pwm / Speed switch it back to open loop.
    Move,       ///< a = mm (signed)
    Rotate,     ///< a = degrees (signed, > 0 counter-clockwise); b != 0: end on the inertial heading
    SetSpeed,   ///< a = speed index 0..9 (P = 90 ... 160)
    Calibrate,  ///< calibrate all 10 speeds
    Halt,       ///< the controller's stop
    Restart,    ///< the motor board restarts (power cycle) on the record it holds, as if stored just before (restart())
  };
  double t_s;
  Kind kind;
  double a = 0, b = 0;
};

struct RobotOptions {
  bool record_trace = false;    ///< keep every ADC sample (for trace CSVs)
  bool record_events = true;    ///< keep the pipeline's events
  int adc_bits = 8;             ///< 8 (ADLAR) or 10
  SensorNoise::Switches noise;
  double pose_interval_s = 0.01;  ///< truth pose recording interval (0 = never)
};

struct PipelineEvent {
  uint64_t sample;              ///< this wheel's sample index (0-based)
  uint8_t kind;                 ///< glint::event bits (one bit per record)
  double value;                 ///< period in samples (period/rejected), 0 otherwise
};

struct TruthPose {
  double t_s;
  Pose pose;
  double gyro_heading;          ///< the inertial reference's integrated heading, rad
};

/// Per-wheel ground truth and records.
struct WheelRecord {
  std::vector<uint16_t> adc;            ///< every sample (if record_trace)
  std::vector<uint8_t> driven;          ///< the driven flag the pipeline got per sample (if record_trace)
  std::vector<PipelineEvent> events;    ///< pipeline events (if record_events)
  std::vector<uint64_t> revolutions;    ///< sample index at which the true |angle| completed each turn
                                        ///  (appended by the robot only: it keeps the next turn's count)
  struct Interval { uint64_t start, end; };  ///< samples [start, end)
  std::vector<Interval> stalls;         ///< true stalls: driven while held, or driven and standing still
                                        ///  (|omega| < 0.5 rad/s) for >= 0.1 s (end = UINT64_MAX while on)
  uint64_t samples = 0;                 ///< samples taken so far
  double amp_min = 1e9, amp_max = -1e9; ///< extremes of the ADC samples (8-bit counts)
};

class Robot {
 public:
  Robot(const RobotProfile& profile, const RobotOptions& opt, uint64_t seed, uint64_t index,
        const Pose& start);

  /// The motor board starts again (a power cycle) with `record`
  /// (CalibrationRecord::kSize bytes, as read from its EEPROM; null: none,
  /// the defaults): its core is initialised as at power-up (channels,
  /// calibrator, motion controller: nothing learned since), the motors are
  /// off (PWM, brakes; an open-loop Pwm action too), and the physics goes
  /// on (pose, warmth, the glue's wear). Without a valid record the
  /// profile's manual correction is set again. The timeline is kept.
  void restart(const uint8_t* record);
  /// The robot's commands; sorted by t_s (stable). Replaces any previous.
  void set_timeline(std::vector<Action> actions);
  /// Run scheduler cycles until the simulated time reaches t_s.
  void run_until(double t_s, const Arena& arena);

  double time_s() const { return t_s_; }
  /// The scheduler's per-wheel sample rate, Hz (1190.476 at the paper's timing).
  static double sample_rate_hz();
  /// Duration of one scheduler cycle (one sample of one wheel), s.
  static double cycle_s();

  const RobotProfile& profile() const { return profile_; }
  const Drive& drive() const { return drive_; }
  Drive& drive() { return drive_; }
  const WheelChannel<>& channel(int w) const { return core_.channel(uint8_t(w)); }
  /// The motor board's logic (calibrator, motion controller, record).
  const RobotCore<>& core() const { return core_; }
  RobotCore<>& core() { return core_; }
  /// Controller mode: the last controller command has finished (or none was given).
  bool controller_idle() const { return !controller_ || !core_.motion().busy(); }
  /// Run until the controller is idle (and not calibrating) or t_s is reached.
  void run_until_idle(double t_max_s, const Arena& arena);
  const WheelRecord& record(int w) const { return rec_[w]; }
  WheelRecord& record(int w) { return rec_[w]; }
  const std::vector<TruthPose>& poses() const { return poses_; }
  /// Reserve the truth pose records up to time t_s (no reallocation while
  /// running there; the records are the same).
  void reserve_poses(double t_s);
  /// True distance travelled by wheel w (|angle| integral), mm.
  double true_travel_mm(int w) const { return drive_.wheel_travel(w) * 1000.0; }
  /// The pipeline's goneDistance for wheel w, mm.
  double odometer_mm(int w) const;
  /// Duty that gives `mm_s` at the wheel in steady state on the nominal
  /// motor under the phase scheme (the open-loop feed-forward of Speed).
  double pwm_for_speed(double mm_s) const;

 private:
  void apply(const Action& a);
  /// The nominal feed-forward of the factory record for this profile's drive
  /// (RobotCore::set_feed_forward's arguments).
  void feed_forward(uint32_t& k_q8, uint16_t& offset_q8) const;
  /// No PWM, no brake (the board's outputs off; the controller mode unchanged).
  void outputs_off();
  /// wheel_driven_ and bridges_on_ from driven_, braking_ and pwm_ (after each change of them).
  void update_drive_flags();
  /// One scheduler cycle sampling wheel W (the scheduler's current wheel),
  /// ending at t1 = (cycles_ + 1) x cycle_s(). The wheel is a template
  /// argument so that every per-wheel member is at a fixed offset.
  template <int W>
  __attribute__((always_inline)) inline void cycle(const Arena& arena, double t1);
  /// run_until()'s and run_until_idle()'s step: the cycle of the scheduler's current wheel.
  __attribute__((always_inline)) inline void next_cycle(const Arena& arena, double t1);
  /// The sample of wheel W at the end of a measurement phase; its noise voltage drawn by the caller.
  template <int W>
  __attribute__((always_inline)) inline void sample(bool driven, double noise_v);
  void build_feed_forward() const;
  void enter_controller();
  int32_t heading_cdeg() const;

  RobotProfile profile_;
  RobotOptions opt_;
  Drive drive_;
  GearOptics optics_[2];
  SensorNoise noise_[2];
  RobotCore<> core_;
  bool controller_ = false;       ///< PWM from core_ (Move/Rotate/...) or from the timeline (Pwm/Speed)
  bool ff_ready_ = false;
  PhaseScheduler<> sched_;
  WheelRecord rec_[2];
  std::vector<TruthPose> poses_;
  std::vector<Action> timeline_;
  size_t next_action_ = 0;
  double next_action_s_ = HUGE_VAL;  ///< timeline_[next_action_].t_s (+inf when none is left)
  double t_s_ = 0;                   ///< always cycles_ x cycle_s()
  double next_pose_s_ = HUGE_VAL;  ///< +inf when poses are not recorded
  double pwm_[2] = {0, 0};
  bool driven_ = false;
  bool braking_ = false;          ///< a wheel brakes (the controller's Output::brake): its bridge works in the motion phase
  bool wheel_driven_[2] = {false, false};  ///< driven_ && pwm_[w] != 0 (the sample's driven flag)
  bool bridges_on_ = false;       ///< driven_ || braking_ (the motion phase's bridges)
  bool blocked_[2] = {false, false};
  bool in_stall_[2] = {false, false};
  uint64_t still_since_[2] = {UINT64_MAX, UINT64_MAX};  ///< sample since which a driven wheel stands still
  uint64_t cycles_ = 0;
  double turn_m_ = 0;               ///< M_PI x wheel diameter: one wheel turn, m
  double next_turn_[2] = {1, 1};    ///< rec_[w].revolutions.size() + 1 (the next completed turn)
  // Speed feed-forward table (duty -> steady mm/s), built on first use.
  mutable std::vector<double> ff_duty_, ff_speed_;
};

}  // namespace sim
}  // namespace glint
