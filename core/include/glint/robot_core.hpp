// glint/robot_core.hpp — the motor board's logic in one object: two wheel
// channels, the velocity calibrator, the motion controller and the
// calibration record. The firmware and the simulator run this same code:
// the caller feeds each wheel's ADC sample (from the measurement interrupt
// or the simulated sensor), calls tick() at the control rate, and applies
// output() to the H-bridges. No globals, no target-specific code.
//
// Flow per sample: channel.update(adc, driven) -> on a new period, while the
// wheel is driven at full ramp and past its first two periods, the calibrator
// corrects that wheel's duty. tick(): the motion controller checks
// goneDistance, stalls and the ramp, and passes its heading trim to the
// calibrator. Calibration (calibrate()): for each of the 10 speeds, drive
// (alternately forward and backward, so the robot stays near its place) until
// both wheels are settled, store the duties, next speed; then four in-place
// rotations of 90°, alternately left and right (they learn the rotations'
// switch-off times), and the slowest speed once more (the wheels' rests
// known again). The record is marked calibrated once all speeds are done.
#pragma once

#include "calibration_record.hpp"
#include "motion_controller.hpp"
#include "tooth_counter.hpp"
#include "params.hpp"
#include "velocity_calibrator.hpp"
#include "wheel_channel.hpp"
#include "wheel_phase.hpp"

namespace glint {

template <typename ChCfg = DefaultChannelConfig, typename CalCfg = DefaultCalibratorConfig,
          typename MotCfg = MotionConfig<> >
class RobotCore {
 public:
  /// Nominal feed-forward of the defaults (CalibrationRecord::set_defaults):
  /// duty_q8 = kFeedK / P + kFeedOffset.
  struct Output {
    int8_t dir[2];       ///< +1 forward, -1 backward
    uint16_t duty_q8[2]; ///< PWM counts x 256 (0 when off)
    bool on[2];          ///< H-bridge of the wheel driven
    bool brake[2];       ///< not driven: short the motor (both low-side switches on) to stop it
  };

  /// `eeprom`: kSize bytes of a stored record, or null (defaults).
  void init(const ChannelParams& p, const uint8_t* eeprom, uint32_t feed_k_q8, uint16_t feed_offset_q8) {
    for (uint8_t w = 0; w < 2; ++w) {
      ch_[w].init(p);
      ph_[w].init();
      tc_[w].reset();
      tc_gate_[w] = 0;
    }
    step_du_ = uint16_t(p.step_q8 >> 8);
    track_ = false;
    feed_k_ = feed_k_q8;
    feed_off_ = feed_offset_q8;
    if (eeprom) rec_.decode(eeprom, feed_k_q8, feed_offset_q8);
    else {
      rec_.set_defaults(feed_k_q8, feed_offset_q8);
      rec_.flags = CalibrationRecord::kDefaulted;
    }
    cal_.init(rec_);
    mot_.init();
    mot_.set_half_turn_du(uint16_t(step_du_ >> 1));
    // Half a tooth, du x 256: step_q8 / (2 teeth) (step_q8 < 2^24: < 2^23).
    // Only in wheel mode (in tooth mode a period is one tooth already) and
    // only where it fits 16 bits (12 teeth: wheels under 40 mm); otherwise
    // 0: no tooth arcs, rotations learn from the phase as before.
    {
      const uint32_t ht = p.teeth ? p.step_q8 / (2u * p.teeth) : 0u;
      mot_.set_half_tooth_q8(ChCfg::kMode == Mode::Wheel && ht <= 0xFFFFu ? uint16_t(ht) : uint16_t(0));
    }
    mot_.set_speed_period(SpeedTable::target_period(cal_.speed()));
    calibrating_ = false;
    cal_all_settled_ = false;
    cal_resting_ = false;
    cal_rot_ = kNoCalRot;
    rotating_ = false;
    saved_speed_ = 0;
    pending_ = kHeldNone;
    pending_arg_ = 0;
    pending_heading_ = false;
    cal_speed_ = 0;
    cal_ticks_ = 0;
    periods_[0] = periods_[1] = 0;
  }

  /// One ADC sample of wheel w. Returns the channel's event bits.
  uint8_t sample(uint8_t w, uint16_t adc) {
    const bool driven = mot_.busy() && mot_.on(w);
    const uint8_t ev = ch_[w].update(adc, driven);
    if ((ev & event::kPeriod) && driven) {
      if (periods_[w] < 255) ++periods_[w];
      if (!track_) ph_[w].turn_done();  // a straight move's turn: the level's envelope
      // The first two periods span the start; during the slow start the
      // duty is below the calibrated one: neither says anything about it.
      if (periods_[w] > 2 && mot_.ramp_q8() >= 256) cal_.on_period(w, ch_[w].period_q4());
    }
    return ev;
  }

  /// Open loop (the caller drives the motors itself): only the channel, with
  /// the caller's driven flag; no calibration.
  uint8_t sample_open_loop(uint8_t w, uint16_t adc, bool driven) { return ch_[w].update(adc, driven); }

  /// Replace the nominal feed-forward; a record holding defaults (not one
  /// decoded from EEPROM) is rebuilt from it. Call while idle.
  void set_feed_forward(uint32_t feed_k_q8, uint16_t feed_offset_q8) {
    feed_k_ = feed_k_q8;
    feed_off_ = feed_offset_q8;
    if (rec_.flags & CalibrationRecord::kDefaulted) {
      const int8_t m0 = rec_.manual[0], m1 = rec_.manual[1];
      rec_.set_defaults(feed_k_q8, feed_offset_q8);
      rec_.manual[0] = m0;
      rec_.manual[1] = m1;
      rec_.flags = CalibrationRecord::kDefaulted;
      cal_.select(rec_, cal_.speed());
    }
  }

  /// One control tick (MotCfg::kTickHz per second). `heading_cdeg`: the
  /// inertial heading (1/100 degree) if rotations use it.
  void tick(int32_t heading_cdeg = 0) {
    const bool was_busy = mot_.busy();
    if (!track_ && mot_.busy())
      for (uint8_t w = 0; w < 2; ++w)
        // Only once the detector has learned its envelope: before, its
        // level is not yet a conditioned reading (0 on the first samples
        // after power-up, which became the phase envelope's low end: a
        // robot that moved 300 mm after starting and then turned in place
        // read its phase against an envelope of 637..2026 and rotated up to
        // 22 turns; see MotionClosedLoop.RotationsAfterAShortFirstMoveStop).
        if (ch_[w].amplitude16()) ph_[w].observe(ch_[w].level16());
    if (track_) {
      // A rotation (and its coast after it) is measured by the wheels'
      // phase within the turn (WheelPhase: goneDistance moves in half-turn
      // steps before a rotation's first period); the coast is predicted
      // without a speed correction (period 0: the channels' periods are
      // those of an earlier motion).
      for (uint8_t w = 0; w < 2; ++w)
        ph_[w].update(ch_[w].level16(), ch_[w].env_lo16(), int16_t(ch_[w].env_lo16() + ch_[w].amplitude16()),
                      step_du_);
      for (uint8_t w = 0; w < 2; ++w) {
        mot_.set_rest_excess(w, ph_[w].rest_excess(step_du_));
        // The teeth it passes (ToothCounter), from the start to
        // kGateTicks after its switch-off (then it is about at rest).
        if (tc_gate_[w]) {
          tc_[w].update(ch_[w].level16());
          if (!(mot_.busy() && mot_.on(w))) --tc_gate_[w];
        }
        mot_.set_rot_teeth(w, tc_[w].half_teeth());
      }
      // A wheel whose teeth pass the sensor turns: its channel's stall is
      // not passed on (ToothCounterConfig::kTurningTicks).
      bool stall[2];
      for (uint8_t w = 0; w < 2; ++w) stall[w] = ch_[w].stalled() && !tc_[w].turning();
      const bool learning = mot_.learning();
      mot_.tick(ph_[0].distance(), ph_[1].distance(), stall[0], stall[1], heading_cdeg, 0, 0);
      // A rotation's learning is done (at its rest, while track_ still
      // holds: it ends at the next move): its switch-off times into the record.
      if (learning && !mot_.learning())
        for (uint8_t i = 0; i < CalibrationRecord::kRotTimes; ++i)
          if (const uint16_t t = mot_.rot_time_q4(i)) rec_.rot_t_q4[i] = t;
    } else {
      mot_.set_rest_excess(0, 0);
      mot_.set_rest_excess(1, 0);
      mot_.tick(ch_[0].distance(), ch_[1].distance(), ch_[0].stalled(), ch_[1].stalled(), heading_cdeg,
                ch_[0].period_q4(), ch_[1].period_q4());
    }
    if (pending_ && mot_.hold_over()) {
      // The wheels rest: the held command starts now, from the readings
      // (and the inertial heading) of this tick.
      const uint8_t k = pending_;
      pending_ = kHeldNone;
      if (k == kHeldMove) start_move(pending_arg_);
      else start_rotate(pending_arg_, pending_heading_, heading_cdeg);
    }
    const int16_t trim = mot_.trim_q4();
    cal_.set_bias_q4(0, int16_t(-trim));
    cal_.set_bias_q4(1, trim);
    if (was_busy && !mot_.busy()) {
      if (mot_.state() == MotionController<MotCfg>::kDone) cal_.store(rec_);  // keep the warm duties
      cal_.reset_periods();
      if (rotating_) leave_rotation();
    }
    if (calibrating_) calibration_tick();
  }

  // --- commands -----------------------------------------------------------
  /// Commands that reverse a wheel while the last command's wheels may still
  /// turn the other way (MotionController::must_settle) are held back until
  /// the wheels rest (~0.2 s after the coast; motion().state() is kBusy
  /// meanwhile, both wheels off and braking), then start as they would have
  /// after a rest. A later command replaces a held one.
  /// A command during calibrate() ends it (the record as far as it got:
  /// kCalibrated only once all speeds are done).
  void move(int16_t mm) {
    const int8_t d = mm < 0 ? int8_t(-1) : int8_t(1);
    if (!held_back(kHeldMove, mm, false, d, d)) start_move(mm);
  }
  /// In-place rotation at the slowest calibrated speed (P = 160): an
  /// in-place turn at wheel speed v turns the body at 2 v / B (at 269 mm/s
  /// and B = 27 mm: 1140 °/s), so a 90° turn is over within the spin-up at
  /// any faster speed and its coast would dominate. The selected speed
  /// returns when the rotation ends. A held rotation (see move()) turns
  /// from where the robot rests when it starts: on the inertial reference,
  /// from the heading then, not `heading_cdeg` (the last move's coast may
  /// turn the body meanwhile).
  void rotate(int16_t deg, bool use_heading = false, int32_t heading_cdeg = 0) {
    const int8_t dl = deg > 0 ? int8_t(-1) : int8_t(1);
    if (!held_back(kHeldRotate, deg, use_heading, dl, int8_t(-dl))) start_rotate(deg, use_heading, heading_cdeg);
  }
  /// The inertial heading is needed on this tick (a rotation ends on it, or
  /// one that will is held back).
  bool uses_heading() const { return mot_.uses_heading() || (pending_ == kHeldRotate && pending_heading_); }
  void stop() {
    pending_ = kHeldNone;
    end_calibration();
    mot_.stop();
    // A halted rotation: back to the selected speed now (tick() does it
    // only for a command that ends by itself).
    if (rotating_) leave_rotation();
  }
  /// Select speed 0..9 (P = 90 ... 160); takes effect now.
  void set_speed(uint8_t s) {
    cal_.store(rec_);
    if (rotating_) saved_speed_ = s;  // takes effect after the rotation
    else cal_.select(rec_, s);
  }
  /// Calibrate all 10 speeds (see the file comment).
  void calibrate() {
    pending_ = kHeldNone;
    calibrating_ = true;
    cal_speed_ = 0;
    rec_.flags = 0;
    // The rotation times are learned again at the end (the old ones, in
    // the record and in the controller, belong to the old duties; a halt
    // before the closing rotations leaves none).
    for (uint8_t i = 0; i < CalibrationRecord::kRotTimes; ++i) rec_.rot_t_q4[i] = 0;
    mot_.forget_rot_times();
    cal_all_settled_ = true;
    cal_resting_ = false;
    cal_rot_ = kNoCalRot;
    begin_cal_speed();
  }

  Output output() const {
    Output o;
    for (uint8_t w = 0; w < 2; ++w) {
      o.on[w] = mot_.busy() && mot_.on(w);
      o.dir[w] = mot_.dir(w);
      // duty_q8 x ramp_q8 / 256: < 2^16 x 2^9 / 2^8 -> clamp to 16 bits.
      const uint32_t d = (uint32_t(cal_.duty_q8(w)) * mot_.ramp_q8()) >> 8;
      o.duty_q8[w] = o.on[w] ? uint16_t(d > 0xFFFFu ? 0xFFFFu : d) : uint16_t(0);
      // A wheel switched off by a command (its target reached, or stop)
      // brakes until the next command: a freewheeling gearmotor under the
      // robot's mass runs on for turns. A stalled wheel is left free.
      const uint8_t st = mot_.state();
      o.brake[w] = !o.on[w] && (st == MotionController<MotCfg>::kBusy || st == MotionController<MotCfg>::kDone);
    }
    return o;
  }

  const WheelChannel<ChCfg>& channel(uint8_t w) const { return ch_[w]; }
  const WheelPhase& phase(uint8_t w) const { return ph_[w]; }
  const MotionController<MotCfg>& motion() const { return mot_; }
  const VelocityCalibrator<CalCfg>& calibrator() const { return cal_; }
  /// The record. After changing it, select a speed (set_speed) for the
  /// calibrator to read it again. Its rotation times reach the motion
  /// controller only for slots it has not learned since the start
  /// (load_record() replaces them all).
  CalibrationRecord& record() { return rec_; }
  /// A new record (kSize bytes, e.g. written by the main board): taken
  /// only at rest (not calibrating, no command running or held, nothing
  /// left to learn from the last one: a rotation's time learned 0.2 s
  /// after it ends would overwrite the new one) and only if it decodes;
  /// then the speed is reselected and the rotation times the controller
  /// holds are forgotten, so the record's are used from the next
  /// rotation. Otherwise false, and nothing changes (a damaged transfer
  /// does not wipe the calibration in RAM).
  bool load_record(const uint8_t* bytes) {
    if (calibrating_ || pending_ != kHeldNone || mot_.busy() || mot_.learning()) return false;
    CalibrationRecord r;
    if (!r.decode(bytes, feed_k_, feed_off_)) return false;
    rec_ = r;
    mot_.forget_rot_times();
    cal_.select(rec_, cal_.speed());
    return true;
  }
  /// Manual correction of wheel w (samples per turn, paper §4.1), now.
  void set_manual(uint8_t w, int8_t m) {
    rec_.manual[w & 1u] = m;
    cal_.select(rec_, cal_.speed());
  }
  const CalibrationRecord& record() const { return rec_; }
  bool calibrating() const { return calibrating_; }
  uint8_t calibration_speed() const { return cal_speed_; }

 private:
  enum : uint8_t { kHeldNone = 0, kHeldMove = 1, kHeldRotate = 2 };
  void end_calibration() {
    if (!calibrating_) return;
    calibrating_ = false;
    cal_rot_ = kNoCalRot;
    cal_resting_ = false;
    cal_.set_mode(VelocityCalibrator<CalCfg>::kRun);
  }
  /// A command turning the wheels dl, dr: it ends a calibration, and is
  /// held back (true) if it must wait for the wheels' rest
  /// (MotionController::must_settle); otherwise it replaces a held one.
  bool held_back(uint8_t kind, int16_t arg, bool use_heading, int8_t dl, int8_t dr) {
    end_calibration();
    if (!mot_.must_settle(dl, dr)) {
      pending_ = kHeldNone;
      return false;
    }
    pending_ = kind;
    pending_arg_ = arg;
    pending_heading_ = use_heading;
    mot_.hold();
    return true;
  }
  /// A rotation is over: back to the speed selected before it.
  void leave_rotation() {
    rotating_ = false;
    cal_.select(rec_, saved_speed_);
  }
  GLINT_NOINLINE void start_move(int16_t mm) {
    if (rotating_) {  // a move right after a rotation: back to the selected speed
      cal_.store(rec_);
      leave_rotation();
    }
    start();
    track_ = false;
    mot_.set_speed_period(SpeedTable::target_period(cal_.speed()));
    mot_.move(mm, ch_[0].distance(), ch_[1].distance());
  }
  GLINT_NOINLINE void start_rotate(int16_t deg, bool use_heading, int32_t heading_cdeg) {
    if (!rotating_) saved_speed_ = cal_.speed();
    cal_.store(rec_);
    cal_.select(rec_, SpeedTable::kSpeeds - 1);
    rotating_ = true;
    start();
    track_ = true;
    for (uint8_t w = 0; w < 2; ++w) {
      ph_[w].reset();
      tc_[w].reset();
      // (+1: the count goes on for kGateTicks ticks after the switch-off.)
      tc_gate_[w] = uint8_t(ToothCounterConfig::kGateTicks + 1u);
    }
    // Switch-off times from the record (stored by an earlier calibration,
    // decoded from EEPROM) for the slots this robot has not learned since
    // it started.
    for (uint8_t i = 0; i < CalibrationRecord::kRotTimes; ++i) mot_.seed_rot_time(i, rec_.rot_t_q4[i]);
    mot_.set_phase_ok(ph_[0].envelope_learned() && ph_[1].envelope_learned());
    mot_.rotate(deg, ph_[0].distance(), ph_[1].distance(), use_heading, heading_cdeg);
  }
  void start() {
    periods_[0] = periods_[1] = 0;
    cal_.reset_periods();
  }
  void begin_cal_speed() {
    cal_.select(rec_, cal_speed_);
    cal_.set_mode(VelocityCalibrator<CalCfg>::kCalibrate);
    cal_ticks_ = 0;
    start();
    track_ = false;
    // 5 m: more than 10 s at the fastest speed (the timeout ends it first);
    // alternate directions so the robot stays near its place.
    mot_.set_speed_period(SpeedTable::target_period(cal_speed_));
    mot_.move((cal_speed_ & 1u) ? int16_t(-5000) : int16_t(5000), ch_[0].distance(), ch_[1].distance());
  }
  void calibration_tick() {
    ++cal_ticks_;
    const bool timeout = cal_ticks_ >= uint16_t(MotCfg::kTickHz) * 10u;  // 10 s per speed at most
    if (mot_.state() == MotionController<MotCfg>::kStalled) {
      // A blocked wheel ends calibration; the record stays uncalibrated
      // (after all speeds are done, in the rotations or the last run, it
      // keeps them).
      end_calibration();
      return;
    }
    if (cal_resting_) {
      // Between speeds the wheels come to rest (0.8 s, undriven): the next
      // speed starts from rest, the direction reverses without skidding,
      // the channels see a new start (their spin-up allowance), and the
      // motion controller learns the coast (a freewheeling wheel runs on
      // for ~0.4 s) or a rotation's switch-off time.
      if (cal_ticks_ >= uint16_t(MotCfg::kTickHz * 8u / 10u)) {
        cal_resting_ = false;
        cal_ticks_ = 0;
        if (cal_rot_ == kNoCalRot) {
          begin_cal_speed();
        } else if (cal_rot_ < kCalRotations) {
          // rotate(90), rotate(-90), ...: alternating, so the turns
          // roughly cancel (each is some degrees off).
          start_rotate((cal_rot_ & 1u) ? int16_t(-90) : int16_t(90), false, 0);
          ++cal_rot_;
        } else {
          // The last run: the slowest speed once more, straight, so the
          // calibration ends with the wheels' rests known (after a rotation
          // the heading trim cannot know the wheels' leads: ended on the
          // rotations, branch cal-rotations, the weak-motor known gap's
          // 500 mm moves after calibrate() were 7.8-235.7 mm off the line,
          // mean 126.6 mm; the same test prints 7.6-158.6 mm, mean 43.3
          // mm, now).
          cal_rot_ = kCalLastRun;
          cal_speed_ = SpeedTable::kSpeeds - 1;
          begin_cal_speed();
        }
      }
      return;
    }
    if (cal_rot_ != kNoCalRot && cal_rot_ != kCalLastRun) {
      // A rotation: rest when it is done; 10 s at most.
      if (!mot_.busy() || timeout) {
        if (mot_.busy()) mot_.stop();
        cal_resting_ = true;
        cal_ticks_ = 0;
      }
      return;
    }
    if (cal_.settled() || timeout || !mot_.busy()) {
      if (cal_rot_ == kCalLastRun) {
        // (Its duties are not stored, nor does it count for kCalibrated:
        // the speeds' record is complete, see below.)
        mot_.stop();
        end_calibration();
        cal_.select(rec_, 0);
        return;
      }
      if (!cal_.settled()) cal_all_settled_ = false;  // stored anyway: the best duties found
      cal_.store(rec_);
      mot_.stop();
      cal_resting_ = true;
      cal_ticks_ = 0;
      if (++cal_speed_ >= SpeedTable::kSpeeds) {
        // The speeds are done. Then kCalRotations in-place rotations on
        // the wheels alone, alternating, each after the rest: a rotation's
        // first turn each way stops on the wheels' phase, later ones on a
        // switch-off time learned per wheel and direction from the arcs
        // measured at rest, and the first two each way are the least
        // accurate (`glint experiment rotate90 --trials 30 --json F`, seeds
        // 1-3 x 10 robots, without them, the trials' error_pct by trial
        // index: 11.6 and 10.6 % typical for the first two rotations, 8.8
        // and 7.6 % for the next two, 4.6-7.5 % after). Learned here, at
        // the end, the motors are as warm as they will be soon after
        // (learned first, before the other speeds, in a development
        // variant not kept, the times were stale: rotate90 max up to
        // 70.2 %). The learned times go into the record (rot_t_q4, as
        // each is learned: tick()), so a robot restarted on it stops its
        // first rotations on them too (`glint experiment rotate90`, the
        // restart columns). Then the last run (above). The
        // record is complete now: a halt or a stall in the rotations or
        // the last run leaves it calibrated.
        rec_.flags = cal_all_settled_ ? uint8_t(CalibrationRecord::kCalibrated) : uint8_t(0);
        cal_.set_mode(VelocityCalibrator<CalCfg>::kRun);
        cal_.select(rec_, 0);  // (what a halt from here leaves selected)
        cal_rot_ = 0;
      }
    }
  }

  WheelChannel<ChCfg> ch_[2];
  WheelPhase ph_[2];       ///< the wheels' phase within a turn (rotations)
  ToothCounter<> tc_[2];   ///< the teeth each wheel passes in a rotation
  uint8_t tc_gate_[2];     ///< ticks tc_ still counts after the wheel's switch-off (+1; 0: not counting)
  uint16_t step_du_;       ///< one turn (period), du
  bool track_;             ///< a rotation (or its coast) is measured by ph_, not goneDistance
  CalibrationRecord rec_;
  VelocityCalibrator<CalCfg> cal_;
  MotionController<MotCfg> mot_;
  uint32_t feed_k_;
  uint16_t feed_off_;
  uint16_t cal_ticks_;
  uint8_t periods_[2];
  uint8_t cal_speed_;
  bool calibrating_;
  bool cal_all_settled_;
  bool cal_resting_;
  /// Calibration rotations done (0..kCalRotations), kCalLastRun in the
  /// last straight run, kNoCalRot otherwise.
  uint8_t cal_rot_;
  static const uint8_t kNoCalRot = 0xFF, kCalLastRun = 0xFE;
  static const uint8_t kCalRotations = 4;
  bool rotating_;          ///< a rotation runs at the slowest speed; saved_speed_ returns after it
  uint8_t saved_speed_;
  uint8_t pending_;        ///< a command held back until the wheels rest (kHeld*), or kHeldNone
  int16_t pending_arg_;    ///< its mm or degrees
  bool pending_heading_;   ///< a held rotation ends on the inertial heading
};

}  // namespace glint
