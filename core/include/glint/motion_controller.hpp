// glint/motion_controller.hpp — move(mm), rotate(deg), stop, on goneDistance.
//
// Units: distances in du (1/50 mm, the odometer's unit: goneDistance of
// each wheel, WheelChannel::distance()); angles in degrees; the ramp as a
// q8 factor on the calibrated duty (256 = full).
//
//  * move(mm): both wheels forward (mm > 0) or backward by |mm| x 50 du.
//  * rotate(deg): in place, deg > 0 counter-clockwise (left wheel back,
//    right wheel forward), each wheel an arc of |deg| / 360 x pi x B.
//  * Slow start (paper §4.1: above ~400 mm/s the wheel turns 1-2 times
//    without traction): the duty rises from kRampStartQ8 / 256 of the
//    calibrated duty to full over kRampTicks control ticks.
//  * Each wheel stops when its goneDistance since the command reaches
//    target - coast; coast (how far a wheel runs on after power-off) is
//    learned per wheel from the previous commands' overshoot.
//  * A rotation on the wheels alone (the caller passes the wheels' phase
//    within the turn as the distance: WheelPhase) runs at a constant duty
//    (kRotateQ8); the first one this way stops on the phase minus a coast
//    prior, later ones on a switch-off time learned from the arcs measured
//    at rest.
//  * Heading trim while moving straight: the wheel that is ahead gets a
//    longer target period (VelocityCalibrator::set_bias_q4), proportional
//    to the distance difference: the robot keeps its heading, not only equal
//    speeds.
//  * A stalled wheel (the channel's stall detector) ends the command: both
//    wheels off, state kStalled.
//  * Optional inertial reference: with a heading (1/100 degree) supplied on
//    every tick, rotate() ends on the heading instead of the wheel arcs.
#pragma once

#include "fixed.hpp"

namespace glint {

/// 1 - e^-x at x = k / 4, k = 0..24, x 256 (capped at 255): the spin-up of
/// a first-order motor, for MotionController::rot_time_for (rounded from
/// the formula; its check is in tests/core/motion_controller_test.cpp).
GLINT_FLASH_TABLE static constexpr uint8_t kSpinUpQ8[25] = {0,   57,  101, 135, 162, 183, 199, 212, 221,
                                                             229, 235, 240, 243, 246, 248, 250, 251, 252,
                                                             253, 254, 254, 255, 255, 255, 255};

/// Compile-time geometry and tuning.
///   kWheelBaseDu      distance between the wheels' contact points, du
///   kTickHz           control ticks per second (the caller's rate)
template <uint16_t WheelBaseDu = 1350u /* 27 mm */, uint16_t TickHz = 1190u>
struct MotionConfig {
  static constexpr uint16_t kWheelBaseDu = WheelBaseDu;
  static constexpr uint16_t kTickHz = TickHz;
  /// Effective wheel base of an in-place rotation, du: the geometric base
  /// over the body's turn per wheel arc. Turning in place the contacts
  /// scrub (the tyres' width, the sliding supports): the body turns less
  /// than the wheels roll, so a rotation drives each wheel the arc of a
  /// longer base. A robot-design constant like a real robot's calibrated
  /// wheel base (UMBmark-style: turn, compare the turn with the wheels'
  /// arcs), not a per-robot fit. Here it is the simulator's: measured once
  /// during development (temporary instrumentation, no command prints it)
  /// on seeds 11-13 (10 paper robots x 20 rotations each, 600 turns; true
  /// body turn over the mean true wheel arc: 0.949 +- 0.027), 27 / 0.949 =
  /// 28.45 mm, rounded to 28.4 mm. That ratio is essentially the
  /// simulator's own mean scrub read back (sim/physics.toml rot_scrub =
  /// 0.06 +- 0.03 per manoeuvre): other seeds only redraw the scatter
  /// around the same mean, so they are no test of the number. A real robot
  /// must measure its own. Scales with the geometric base (x 1420 / 1350).
  static constexpr uint16_t kRotBaseDu = uint16_t((uint32_t(WheelBaseDu) * 1420u + 675u) / 1350u);
  /// One wheel's arc per degree of in-place rotation, du x 256:
  /// pi x kRotBaseDu / 360 x 256 (1420 du: 3172, i.e. 12.39 du = 0.248 mm
  /// per degree; on the geometric 1350 du it would be 11.78 du).
  static constexpr uint32_t kArcPerDegQ8 = uint32_t((3.14159265358979 * kRotBaseDu * 256.0) / 360.0 + 0.5);
  static constexpr uint16_t kRampTicks = TickHz / 4;   ///< slow start over 0.25 s
  /// A wheel switched off before kSpeedTicks (0.375 s) may not have
  /// reached its speed: its coast is not a full-speed one. (A stop at
  /// 0.25-0.3 s after the start, then a move the other way: that move's
  /// median error over the 20 wheels of the paper robots was 14.8-17.8 mm
  /// with the coast learned from such a stop, now 5.0-7.6 mm; 4.3 mm after
  /// a stop at 0.4 s; a temporary probe.)
  static constexpr uint16_t kSpeedTicks = kRampTicks + kRampTicks / 2;
  /// Start at 9/16 of the calibrated duty: at the slowest speed (P = 160,
  /// ~40 % duty) that is still above a micro gearmotor's breakaway (~20 %).
  static constexpr uint8_t kRampStartQ8 = 144;
  // The rotation figures below (coasts, the rotate90 errors at other duties,
  // the phase's error) were measured in the simulator during development
  // (commits a708d35..e788cd3, and a730aab for the effective base), partly
  // with temporary instrumentation that is not in the tree: re-measure with
  // `glint experiment rotate90` (its `coast °` columns: 0.248 mm of arc per
  // commanded degree on the effective base) after changing a constant.
  /// In-place rotations run at a constant half of the slowest speed's
  /// calibrated duty (P = 160: ~40 % duty, so ~20 %, about a micro
  /// gearmotor's breakaway; the wheel turns at ~1/4 of its P = 160 speed),
  /// without the slow start (which is for traction above ~400 mm/s). A 90°
  /// turn (0.59 wheel turns at the geometric base, then) otherwise ends inside the slow start, still
  /// accelerating: the body then turned on after switch-off by as much as
  /// it had turned before (36 +- 15°), in proportion to the speed reached.
  /// At this duty the wheels reach their speed early and coast 5.7 +- 1.1 mm
  /// (simulator, 10 paper robots x 10, before the effective base; 5.9 +-
  /// 0.8 mm after it, seeds 1-3 x 100, repeating to 0.4 mm per wheel and
  /// direction). The 285 du (5.7 mm) coast prior of the first rotation is
  /// the former figure. Measured rotate90 with odometry
  /// alone: typical error 30.9 % with the slow start to full duty, 16.3 %
  /// at 128, 19.0 % at 160. A rotation on the inertial reference keeps the
  /// slow start to full duty: it ends on the heading and predicts the coast
  /// from the yaw rate (typical 2.7 %, max 8.9 %; at 128: 2.5 %, max 15.6 %;
  /// measured while the simulator let stopped wheels freewheel; with the
  /// brakes working, rotate90 prints typical 2.1 %, max 6.8 %).
  static constexpr uint8_t kRotateQ8 = 128;
  /// The coast of such a rotation before one is learned, du: 5.7 mm
  /// (measured there, 100 rotations: 5.65 +- 1.12 mm). Learned coasts are
  /// averaged 1:1 from it (the first measurement, through the phase, is
  /// off by +-3.6 mm: taken as is, the second rotation missed by up to 66 %).
  static constexpr uint16_t kRotateCoastDu = 285;
  /// A rotation's switch-off time, learned or from the record, is at most
  /// 3 s (1/16 tick; 3 x 16 x 1190 = 57120 < 2^16).
  static constexpr uint16_t kRotTimeMaxQ4 = uint16_t(3u * 16u * TickHz);
  /// Rotations by other angles. The learned switch-off times are for a
  /// 90° rotation (kRefArcDu, rotate(90)'s arc; only 90° rotations learn
  /// them and the rotation coast). A rotation by less scales its wheel's
  /// time (rot_time_for) by a spin-up model fitted to that wheel's 90°
  /// time: after a dead time d the wheel's speed rises as v (1 - e^-t/tau),
  /// its arc is v (t - tau (1 - e^-t/tau)), and it coasts in proportion to
  /// its speed at the switch-off (c, the learned 90° coast, at the 90°
  /// time); v follows from the 90° time and the switch-off time of the
  /// command from the model by bisection. A rotation by more ends on its
  /// arc: the phase's, or the teeth counted if they get there first.
  /// Before, every rotation on a learned time stopped at the 90° time
  /// (temporary probes, main at 7f24e04: rotate(360) turned 83-93°,
  /// rotate(-180) 89-96°, rotate(45) 98-110°, 3 robots; 154 %, 46 % and
  /// 76 % off typical in a mixed sequence on 10).
  /// tau = 0.10 s, d = 0.025 s: the wheels spin up with d + tau ~ 0.12 s
  /// of lag (paper-80's right wheel, rotate(360): 90.8 mm/s at 0.25 s, 105
  /// mm/s from 0.45 s); chosen with temporary probes (the 10 calibrated
  /// paper robots, seed 1, rotate(+-A) four times each, A = 5 ... 60; the
  /// first rows a double-precision development build of the same model):
  ///   tau, d (s)     5°     10°    20°    30°    45°    60°  (typical %)
  ///   0.105, 0     66     48     29     20     11      7
  ///   0.09, 0.03   42     19     11      7      5      4
  ///   0.10, 0.02   19     16     12      8      6      4
  ///   0.085, 0.035 63     25     12      8      5      4
  /// and the straight-line model L + (T90 - L)(A - c)/(A90 - c), L = 0.105
  /// s, at least L: 371, 137, 26, 11, 6.5, 5 %. This integer version
  /// (kSpinUpQ8 interpolated to 1/4096, 12 bisection steps), +A / -A:
  ///   0.10, 0.02   19.3/17.5  16.6/16.3  11.6/10.4  9.5/6.9  6.8/4.2
  ///   0.095, 0.025 23.7/22.9  15.3/14.1  10.6/9.4   8.5/6.3  6.2/3.8
  ///   0.10, 0.025  25.0/24.7  15.7/14.4  10.0/9.1   7.8/6.0  5.8/3.6 (kept)
  ///   0.09, 0.03   39.2/40.0  17.5/17.8  10.0/9.6   7.6/6.2  5.7/3.8
  /// MotionClosedLoop.RotationsByOtherAnglesThan90ScaleOrMeasure has the
  /// figures of a mixed sequence.
  /// One wheel's arc of an in-place rotation by `deg` degrees, du
  /// (rounded; deg <= 32768 and kArcPerDegQ8 < 2^16: the product < 2^31).
  static constexpr uint32_t arc_du(uint16_t deg) { return (uint32_t(deg) * kArcPerDegQ8 + 128u) >> 8; }
  static constexpr uint16_t kRefArcDu = uint16_t(arc_du(90));
  static constexpr uint16_t kRotTauQ4 = uint16_t(16u * TickHz / 10u);   ///< tau = 0.10 s, 1/16 tick (1904)
  static constexpr uint16_t kRotDeadQ4 = uint16_t(16u * TickHz / 40u);  ///< d = 0.025 s, 1/16 tick (476)
  /// 64 / kRotTauQ4 x 2^16, rounded: t / tau in 1/64 as a multiply (2203).
  static constexpr uint32_t kRotTauRecipQ16 = (64u * 65536u + kRotTauQ4 / 2u) / kRotTauQ4;
  static constexpr uint16_t kRestTicks = TickHz / 5;   ///< no motion for 0.2 s = at rest (learn coast)
  /// A command that reverses a coasting wheel waits for its rest
  /// (MotionController::hold()) at most 1.5 s: a freewheeling wheel's coast
  /// from the fastest speed is over within ~0.4 s, and the rest is learned
  /// 0.2 s after it.
  static constexpr uint16_t kHoldMaxTicks = uint16_t(uint32_t(TickHz) * 3u / 2u);
  /// Coast estimate at most 120 mm. A freewheeling micro gearmotor under a
  /// 20 g robot runs on for a few turns (the simulator: ~70 mm from 330 mm/s).
  static constexpr uint16_t kCoastMaxDu = 6000;
  /// Heading trim: q4 of target period per du ahead, x 1/256 (32: 0.125 q4
  /// = 1/128 sample per du, 0.4 samples per mm). At 300 mm/s = 15000 du/s
  /// and P = 120 the distance difference then decays with time constant
  /// P / (v x k) = 120 / (15000 / 128) = 1.0 s: slower than the
  /// calibrator's ~10 updates/s, so the two loops do not fight.
  static constexpr int16_t kTrimQ8 = 32;
  static constexpr int16_t kTrimMaxQ4 = 128;           ///< trim at most 8 samples (~7 % speed)
  /// Rotations on the inertial reference: the yaw rate is the heading's
  /// change over kRateTicks ticks (13 ms), and the body turns on after
  /// switch-off for about rate x tau (the brake works against the body's
  /// yaw momentum: speed-proportional). tau is learned from every rotation
  /// (1/16 tick); before the first, kCoastTauQ4: 0.065 s = 77.4 ticks x 16
  /// (the simulator's paper robots, the braking wheels' bridges working
  /// until rest: learned 0.060-0.070 s after six rotations, printed by
  /// MotionClosedLoop.GyroRotationsLandWithin10Percent; it was 0.1 s while
  /// the simulator let the wheels freewheel once both were off).
  static constexpr uint8_t kRateTicks = 16;
  static constexpr uint16_t kCoastTauQ4 = 1238;
  static constexpr uint16_t kCoastTauMaxQ4 = 9520;     ///< at most 0.5 s
  static_assert(WheelBaseDu >= 250 && WheelBaseDu <= 5000, "wheel base must be 5..100 mm");
  static_assert(kArcPerDegQ8 < 65536u, "arc per degree must fit 16 bits");
  static_assert(uint32_t(TickHz) * 3u / 2u < 65536u, "kHoldMaxTicks must fit 16 bits");
  static_assert(3u * 16u * uint32_t(TickHz) < 65536u, "kRotTimeMaxQ4 must fit 16 bits");
};

template <typename Cfg = MotionConfig<> >
class MotionController {
 public:
  enum State : uint8_t { kIdle = 0, kBusy = 1, kDone = 2, kStalled = 3 };

  void init() {
    zero_bytes(this, sizeof(*this));
  }

  /// Start a straight move of `mm` (sign = direction) from the wheels'
  /// current goneDistance values.
  void move(int16_t mm, uint32_t gone_l, uint32_t gone_r) {
    const uint16_t a = uint16_t(mm < 0 ? -int32_t(mm) : mm);
    const int8_t d = mm < 0 ? int8_t(-1) : int8_t(1);
    begin(uint32_t(a) * 50u, d, d, gone_l, gone_r, false);  // |mm| <= 32768: < 2^21 du
  }
  /// Start an in-place rotation of `deg` (> 0 counter-clockwise).
  /// `heading_cdeg`: the inertial heading now, if use_heading.
  void rotate(int16_t deg, uint32_t gone_l, uint32_t gone_r, bool use_heading = false,
              int32_t heading_cdeg = 0) {
    const uint16_t a = uint16_t(deg < 0 ? -int32_t(deg) : deg);
    const uint32_t arc = Cfg::arc_du(a);
    begin(arc, deg > 0 ? int8_t(-1) : int8_t(1), deg > 0 ? int8_t(1) : int8_t(-1), gone_l, gone_r,
          use_heading);
    head_start_ = heading_cdeg;
    head_target_ = int32_t(a) * 100;
    rate_head_ = heading_cdeg;
  }
  /// Would a command turning the wheels dl, dr (+1 forward, -1 backward)
  /// reverse a wheel that may still be turning the other way: the last
  /// command is running, or its wheels still coast (its rest not yet
  /// learned)? Such a command must wait for the rest (hold()): started at
  /// once, it drives against the coast, the wheel stops and turns back
  /// inside the slow start without the spin-up allowance its channel gives
  /// only after an undriven rest, and is reported stalled (alternating
  /// moves and rotations commanded on kDone: 23 of 80 commands stalled,
  /// MotionClosedLoop.ReversalsCommandedOnDoneWaitForTheRest before the
  /// hold); the forward coast would also be counted as the new command's
  /// travel.
  bool must_settle(int8_t dl, int8_t dr) const {
    return (state_ == kBusy || learning()) && (dl != dir_[0] || dr != dir_[1]);
  }
  /// Hold a command back until the wheels rest: the running command is
  /// stopped (its coast is learned as after stop()), and the controller
  /// reports kBusy with both wheels off (braking) until the caller sees
  /// hold_over() and issues the held command. stop() ends a hold.
  void hold() {
    const bool again = held_;
    stop();
    held_ = true;
    if (again) return;  // another held command replaces the first: the wait goes on
    hold_ticks_ = 0;
    hold_min_ = !learning();
  }
  /// A hold may end: the last command's rest is learned (its wheels have
  /// not moved for kRestTicks); when there was nothing to learn (a
  /// pre-empted rotation on the inertial reference, whose wheels then
  /// brake), after kRestTicks; in any case after kHoldMaxTicks (a coast
  /// that never settles, say on a slope, must not hold the command for
  /// ever). Counted from the first hold(): a re-sent command does not
  /// restart the wait.
  bool hold_over() const {
    return held_ && ((!learning() && (!hold_min_ || hold_ticks_ >= Cfg::kRestTicks)) ||
                     hold_ticks_ >= Cfg::kHoldMaxTicks);
  }
  bool held() const { return held_; }

  /// Stop now (both wheels off); the command counts as done. The coast
  /// that follows is learned like that of a command that reached its target.
  void stop() {
    held_ = false;
    if (state_ == kBusy) {
      for (uint8_t w = 0; w < 2; ++w)
        if (on_[w]) switch_off(w, last_[w]);
      state_ = kDone;
      rest_ = 0;
      learn_ = !use_heading_;
      // A straight move stopped before a wheel got past the rest it counts
      // from (a command sent while that wheel still coasted: since() reads
      // 0): its coast is measured from its reading now instead (the next
      // tick moves its start there, rebase_), so learn_rest brackets the
      // real coast (with the clamped distance it learned only the part past
      // the start: move(180), a chained move(180) halted after 20 ms, a
      // rest, move(180) had the last one's wheels at 210.1-220.3 mm,
      // MotionClosedLoop.CommandsBeforeTheWheelsRestKeepTheirBearings).
      for (uint8_t w = 0; w < 2; ++w)
        if (kind() == 0 && last_[w] == 0) {
          rest_known_ = uint8_t(rest_known_ & ~(1u << w));
          rebase_ = uint8_t(rebase_ | (1u << w));
        }
    }
    on_[0] = on_[1] = false;
  }

  /// Before tick(): how far wheel w's distance is ahead of its mean
  /// position at rest, du (WheelPhase::rest_excess(); 0 when the distance
  /// has no such bias). Only a rotation's learned switch-off time uses it:
  /// the arc at rest is the distance minus it.
  void set_rest_excess(uint8_t w, uint16_t du) { excess_[w] = du; }
  /// Before tick(), during a rotation and its coast: the half teeth wheel w
  /// has passed since the rotation started (ToothCounter; 0: none seen).
  /// A rotation's switch-off time then learns from that arc instead of the
  /// phase's at rest (see the learning below). Needs set_half_tooth_q8().
  void set_rot_teeth(uint8_t w, uint16_t half_teeth) { teeth_[w] = half_teeth; }
  /// Arc of half a gear tooth, du x 256 (one turn / (2 x teeth)).
  void set_half_tooth_q8(uint16_t q8) { half_tooth_q8_ = q8; }
  /// Half a wheel turn, du (the odometer's half period): straight moves then
  /// learn where the wheel rests (learn_rest); 0 (init) leaves that off.
  void set_half_turn_du(uint16_t du) { half_du_ = du; }
  /// The selected speed's period, samples per turn (before move(): the
  /// bracketed coast scales with it). At least 1.
  void set_speed_period(uint8_t p) { t_speed_ = p ? p : uint8_t(1); }

  /// One control tick: goneDistance of both wheels (du), their stall flags,
  /// (if the command uses it) the inertial heading, 1/100 degree, and the
  /// wheels' current periods (1/16 sample, 0 = unknown) for the coast.
  void tick(uint32_t gone_l, uint32_t gone_r, bool stall_l, bool stall_r, int32_t heading_cdeg = 0,
            uint16_t p_l_q4 = 0, uint16_t p_r_q4 = 0) {
    // du since the command (wraps safely); 0 while a wheel still coasts
    // towards the rest a move counts from (begin(): predict_rest), where the
    // difference is negative: the start is at most kCoastMaxDu ahead of the
    // reading and the readings (goneDistance, WheelPhase) never decrease,
    // while a command is < 2^21 du, so a difference of 2^31 or more is one.
    if (rebase_) {  // see stop()
      if (rebase_ & 1u) start_[0] = gone_l;
      if (rebase_ & 2u) start_[1] = gone_r;
      rebase_ = 0;
    }
    const uint32_t gone[2] = {since(gone_l, start_[0]), since(gone_r, start_[1])};
    // The coast prediction divides by the period: only when a period
    // changes (~10 times a second per wheel), not on every tick.
    const uint16_t pn[2] = {p_l_q4, p_r_q4};
    for (uint8_t w = 0; w < 2; ++w)
      if (pn[w] != p_now_[w]) {
        p_now_[w] = pn[w];
        coast_now_[w] = coast_for(w);
      }
    if (state_ == kBusy) {
      if ((stall_l && on_[0]) || (stall_r && on_[1])) {
        on_[0] = on_[1] = false;
        state_ = kStalled;
        return;
      }
      if (ramp_ < Cfg::kRampTicks) ++ramp_;
      if (cmd_ticks_ < 0xFFFFu) ++cmd_ticks_;
      if (use_heading_) {
        // End on the inertial heading, early by the angle the body will
        // turn on after switch-off while the wheels brake: the yaw rate
        // now x the learned coast time.
        const int32_t turned = heading_cdeg - head_start_;
        const int32_t mag = turned < 0 ? -turned : turned;
        if (++rate_n_ >= Cfg::kRateTicks) {
          const int32_t d = heading_cdeg - rate_head_;
          rate_ = min_of<int32_t>(d < 0 ? -d : d, 9000);  // cdeg per kRateTicks, <= 90°
          rate_head_ = heading_cdeg;
          rate_n_ = 0;
        }
        // rate_ <= 9000, tau <= kCoastTauMaxQ4 < 2^14: product < 2^27.
        // rate_ / kRateTicks cdeg per tick x tau / 16 ticks.
        const int32_t coast = (rate_ * int32_t(head_seen_ ? coast_tau_q4_ : Cfg::kCoastTauQ4)) /
                              (16 * int32_t(Cfg::kRateTicks));
        // (At most 3/4 of the turn early: the body must start turning.)
        const int32_t early = min_of<int32_t>(coast, head_target_ - (head_target_ >> 2));
        if (mag + early >= head_target_) {
          on_[0] = on_[1] = false;
          head_off_ = heading_cdeg;
          rate_off_ = rate_;
        }
      }
      for (uint8_t w = 0; w < 2; ++w) {
        if (!on_[w]) continue;
        // Switch off a coast before the target, but not before a quarter
        // of it: a learned coast as long as the whole command (a short
        // rotation) would otherwise switch off before the wheel moved.
        const uint16_t coast = coast_now_[w];
        const uint32_t floor = target_ >> 2;
        const uint32_t stop_at = target_ > uint32_t(coast) + floor ? target_ - coast : floor;
        bool reached = gone[w] >= stop_at;
        // A rotation beyond 90° on the wheels alone ends on its arc: the
        // phase's, or the teeth counted if they get there first (a count
        // falls short where a wheel's ripple is weak, never long while
        // driven).
        if (kind() == 1 && !use_heading_ && target_ > Cfg::kRefArcDu && teeth_[w] && half_tooth_q8_)
          reached = reached || tooth_arc(w) >= stop_at;
        // A rotation on the wheels alone, once its switch-off time is
        // learned for this wheel and direction: on the time (see
        // kRotateQ8: at a constant duty the arc driven is a line in the
        // time since the command to 0.5 mm, the phase only to 3 mm),
        // scaled to this rotation's angle (rot_time_for).
        // (cmd_ticks_ <= 65535: x 16 < 2^20.)
        if (kind() == 1 && rot_cmd_q4_[w]) reached = (uint32_t(cmd_ticks_) << 4) >= rot_cmd_q4_[w];
        if (reached && !use_heading_) {
          on_[w] = false;
          off_ticks_[w] = cmd_ticks_;
          switch_off(w, gone[w]);
        }
        // With the inertial reference the arc is a limit only (x 1.5).
        if (use_heading_ && gone[w] >= target_ + (target_ >> 1)) on_[w] = false;
      }
      last_[0] = gone[0];
      last_[1] = gone[1];
      if (!on_[0] && !on_[1]) {
        state_ = kDone;
        rest_ = 0;
        learn_ = !use_heading_;
        learn_head_ = use_heading_;
        head_last_ = heading_cdeg;
      }
    } else if (learn_head_) {
      // After a rotation on the inertial reference: once the heading has
      // not moved for kRestTicks, learn how far the body turned on.
      const int32_t dh = heading_cdeg - head_last_;
      if (dh > -5 && dh < 5) {  // within 0.05° per tick: at rest
        if (++rest_ >= Cfg::kRestTicks) {
          int32_t on = heading_cdeg - head_off_;
          if (on < 0) on = -on;
          if (on > 9000) on = 9000;  // at most 90° (a sane bound)
          coast_cdeg_ = head_seen_ ? (coast_cdeg_ + on) / 2 : on;
          // The coast time: on / (rate_off / kRateTicks) ticks, x 16
          // (on <= 9000: on x 16 x 16 < 2^22). Only from a rotation that
          // was turning at switch-off (0.1° in 13 ms, 7.4°/s, at least).
          if (rate_off_ >= 10) {
            int32_t tau = (on * 16 * int32_t(Cfg::kRateTicks)) / rate_off_;
            if (tau > Cfg::kCoastTauMaxQ4) tau = Cfg::kCoastTauMaxQ4;
            coast_tau_q4_ = learn_half(head_seen_, coast_tau_q4_, uint16_t(tau));
            head_seen_ = true;
          }
          learn_head_ = false;
        }
      } else {
        rest_ = 0;
      }
      head_last_ = heading_cdeg;
    } else if (learn_) {
      // Wait for rest, then learn how far each wheel ran on after power-off.
      if (gone[0] == last_[0] && gone[1] == last_[1]) {
        if (++rest_ >= Cfg::kRestTicks) {
          for (uint8_t w = 0; w < 2; ++w) {
            // A rotation measured by a phase without its envelope (see
            // set_phase_ok) does not move a switch-off time this wheel
            // has from the record (seed_rot_time): it teaches nothing.
            if (kind() == 1 && !phase_ok_ && (rot_seeded_ & (1u << rot_slot(w)))) continue;
            // Rotations learn their coast and switch-off time from 90°
            // ones only: the times are kept for 90° (kRefArcDu) and other
            // angles scale them (rot_time_for), with the 90° coast.
            // Learned from other angles they went wrong at 90° (temporary
            // probes, 10 calibrated paper robots, seed 1: after four
            // rotate(+-45) learned through the scaling's inverse, the
            // next rotate(90) turned 11.6 % off typical, 4.2 % without;
            // a short rotation's coast, from a lower speed, lengthened
            // the next short ones: rotate(+-30) 10.9, 13.5, 17.4, 16.1 %
            // in a row).
            if (kind() == 1 && target_ != Cfg::kRefArcDu) continue;
            const uint32_t over = gone[w] - stopped_at_[w];  // coasting distance, du
            // The coast is observed directly (independent of the estimate
            // used). A wheel freewheels down from its speed, so the coast
            // is about proportional to the speed, 1 / period: it is kept as
            // coast x period at switch-off (du x 1/16 sample; <= 6000 x
            // 32752 < 2^28) and predicted for the speed of the next stop.
            // The first observation is taken as is, later ones averaged
            // 1:1 (floor and warmth vary); at most kCoastMaxDu.
            // Straight moves and rotations coast differently (the body's
            // mass vs its yaw inertia and the supports' friction): learned
            // apart, index kind().
            const uint8_t k = kind();
            const uint16_t raw = uint16_t(min_of<uint32_t>(over, Cfg::kCoastMaxDu));
            if (k == 0 && half_du_) {
              // A straight move with the half turn known: the coast
              // bracketed by the crossings (learn_rest) is the one used.
              learn_rest(w, raw);
            } else {
              // Without a period at switch-off the speed-normalised form
              // keeps its value (or, first time, 0 x p: nothing); the raw one learns.
              const uint32_t seen = uint32_t(raw) * p_off_[w];
              if (p_off_[w]) {
                coast_k_[k][w] = (seen_[k][w] & 1) ? (coast_k_[k][w] >> 1) + (seen >> 1) : seen;
                seen_[k][w] |= 1;
              }
              const uint16_t before = (seen_[k][w] & 2) ? coast_raw_[k][w] : k == 1 ? uint16_t(Cfg::kRotateCoastDu) : raw;
              coast_raw_[k][w] = uint16_t((uint32_t(before) + raw) >> 1);
              seen_[k][w] |= 2;
            }
            coast_now_[w] = coast_for(w);
            // A rotation's switch-off time for the next one this way: the
            // arc measured at rest (the phase, gone) against the target,
            // converted at the mean speed while driven (arc at switch-off
            // over its time; below the final speed, so the step is larger
            // than needed: halved), then averaged 1:1 with the last (the
            // phase at rest is off by +-3.6 mm per rotation). The arc at
            // rest is the phase's distance less its rest_excess() (the
            // ratchet stands at the noise's furthest excursion).
            // In 1/16 tick (a tick is ~6 du of arc at the rotation speed:
            // whole ticks stall the learning a few ticks short).
            // |err| <= 8192 du, t_off <= 3 x kTickHz < 2^12, x 16: product < 2^30.
            if (k == 1 && stopped_at_[w] >= 16 && off_ticks_[w] && off_ticks_[w] <= 3u * Cfg::kTickHz) {
              const uint8_t dd = rot_slot(w);
              int32_t arc = int32_t(gone[w]) - int32_t(excess_[w]);
              // The teeth counted while it turned, if any and within a
              // factor 2 of the phase's arc (a robot whose ripple the
              // counter cannot see keeps the phase): at rest the phase
              // reads the level with the teeth's ripple of the rest angle
              // in it, the same error at each return to that angle; the
              // count has none (ToothCounter: per-wheel bias 0.67-1.68 mm
              // on the paper robots against the phase's 2.15 mm, temporary
              // probes). A count a wheel's weak ripple leaves short passes
              // this guard (README, "Not yet reached").
              if (teeth_[w] && half_tooth_q8_) {
                const int32_t ta = int32_t(tooth_arc(w));  // < 2^24
                if (2 * ta >= arc && ta <= 2 * arc) arc = ta;
              }
              int32_t err = int32_t(target_) - arc;
              if (err > 8192) err = 8192;
              if (err < -8192) err = -8192;
              const int32_t t_off = int32_t(off_ticks_[w]) * 16;
              int32_t t = t_off + (err * t_off) / (2 * int32_t(stopped_at_[w]));
              // One rotation moves the learned time by at most a quarter
              // of it before the 1:1 mean (an eighth after it). At a
              // constant duty a 90° turn takes about the same time every
              // time; an arc read at rest a half turn off (the phase's
              // ratchet: 73° of turn) otherwise moved the time by half, and
              // errors fed each other: in `glint experiment rotate90
              // --trials 30` (seed 1) paper-71's last rotations turned
              // -30 %, +53 %, +35 %, +114 % off; with the bound the worst
              // of those 300 rotations was 27.9 %, and 19.7 % since the
              // calibration learns the times (its Overall line).
              if (rot_t_seen_ & (1u << dd)) {
                // t < 2^25 before (8192 x 3 x 16 x kTickHz / 32 + t_off), < 2^17 after.
                const int32_t old = rot_t_q4_[dd], lim = old >> 2;
                if (t > old + lim) t = old + lim;
                if (t < old - lim) t = old - lim;
              }
              if (t < 16) t = 16;
              if (t > int32_t(Cfg::kRotTimeMaxQ4)) t = Cfg::kRotTimeMaxQ4;
              rot_t_q4_[dd] = learn_half((rot_t_seen_ & (1u << dd)) != 0, rot_t_q4_[dd], uint16_t(t));
              rot_t_seen_ = uint8_t(rot_t_seen_ | (1u << dd));
            }
          }
          learn_ = false;
        }
      } else {
        rest_ = 0;
        last_[0] = gone[0];
        last_[1] = gone[1];
      }
    }
    if (held_ && hold_ticks_ < 0xFFFFu) ++hold_ticks_;
    // Heading trim (straight moves only): the wheel ahead by x du gets a
    // target period longer by x x kTrimQ8 / 256 / 16 samples, the other
    // shorter; bounded to kTrimMaxQ4.
    if (state_ == kBusy && dir_[0] == dir_[1]) {
      const int32_t ahead = int32_t(gone[0]) - int32_t(gone[1]) - trim_zero_;  // |.| < 2^21 + 2^15
      int32_t b = (ahead * Cfg::kTrimQ8) / 256;  // |ahead x 32| < 2^26
      if (b > Cfg::kTrimMaxQ4) b = Cfg::kTrimMaxQ4;
      if (b < -Cfg::kTrimMaxQ4) b = -Cfg::kTrimMaxQ4;
      trim_q4_ = int16_t(b);
    } else {
      trim_q4_ = 0;
    }
  }

  /// Learned switch-off time of a rotation on the wheels alone, slot
  /// 2 w + forward (rot_slot), 1/16 tick; 0 = not learned. (A slot
  /// without a time from the record learns even on a phase without its
  /// envelope, and the record keeps what it learned: a review's probe,
  /// restarted twice on a version-1 record, turned 21.6 % off typical
  /// after the second restart on those times, against 34.5 % on none.)
  uint16_t rot_time_q4(uint8_t slot) const { return (rot_t_seen_ & (1u << slot)) ? rot_t_q4_[slot] : uint16_t(0); }
  /// Forget the rotations' switch-off times (a calibration learns them
  /// again; a new record brings its own).
  void forget_rot_times() { rot_t_seen_ = rot_seeded_ = 0; }
  /// A switch-off time from elsewhere (the calibration record) for a slot
  /// not learned here yet; 0 leaves the slot unlearned. The next rotation
  /// that way learns from it as from one of its own (the 1:1 mean, a
  /// quarter at most per rotation).
  void seed_rot_time(uint8_t slot, uint16_t t_q4) {
    if (slot >= 4 || !t_q4 || (rot_t_seen_ & (1u << slot))) return;
    if (t_q4 > Cfg::kRotTimeMaxQ4) t_q4 = Cfg::kRotTimeMaxQ4;  // as learned
    rot_t_q4_[slot] = t_q4;
    rot_t_seen_ = uint8_t(rot_t_seen_ | (1u << slot));
    rot_seeded_ = uint8_t(rot_seeded_ | (1u << slot));
  }

  /// Whether the readings of a rotation (WheelPhase) stand on both
  /// wheels' envelopes learned from straight turns. A robot that has not
  /// driven straight since it started has none, and its boxcar is not
  /// matched to the teeth. Learning from that phase moved the times the
  /// wrong way rotation after rotation (a temporary probe during
  /// development, paper-54 restarted on its record after 10 min: -15.7 %
  /// on its first rotation, -33.5 % on its tenth). A wheel whose time came
  /// from the record keeps it (nor learns a coast) until the envelopes are
  /// learned; one without learns as before (its stop on the phase alone
  /// is worse still: the same probe, restarted on records without the
  /// times, seeds 1-3, 34-37 % typical learning, 41-49 % not learning).
  /// Set before each rotation (the envelope changes only in straight moves).
  void set_phase_ok(bool ok) { phase_ok_ = ok; }

  /// kBusy also while a command is held back (hold()).
  State state() const { return held_ ? kBusy : State(state_); }
  bool busy() const { return state_ == kBusy || held_; }
  bool on(uint8_t w) const { return on_[w]; }
  /// Direction of wheel w: +1 forward, -1 backward.
  int8_t dir(uint8_t w) const { return dir_[w]; }
  /// Slow-start factor on the calibrated duty, q8 (256 = full); for a
  /// rotation on the wheels alone the constant kRotateQ8.
  uint16_t ramp_q8() const {
    if (kind() == 1 && !use_heading_) return Cfg::kRotateQ8;  // in place on the wheels: constant, no slow start
    // kRampStartQ8 + (256 - kRampStartQ8) x ramp / kRampTicks; ramp <= kRampTicks < 2^16, product < 2^24.
    return uint16_t(Cfg::kRampStartQ8 +
                    (uint32_t(256u - Cfg::kRampStartQ8) * ramp_) / Cfg::kRampTicks);
  }
  /// Heading trim, 1/16 sample: > 0 when the left wheel is ahead. The
  /// caller passes it as set_bias_q4(0, -trim), set_bias_q4(1, +trim)
  /// (a negative bias lengthens the target period: that wheel slows).
  int16_t trim_q4() const { return trim_q4_; }
  /// Learned coast time of a rotation on the inertial reference, 1/16 tick
  /// (kCoastTauQ4 before the first such rotation has ended).
  uint16_t coast_tau_q4() const { return head_seen_ ? coast_tau_q4_ : uint16_t(Cfg::kCoastTauQ4); }
  /// Coast expected if wheel w were switched off now, du: the learned
  /// coast x period over the current period (kept from the last period
  /// change or command).
  uint16_t coast_du(uint8_t w) const { return coast_now_[w]; }
  /// 0: the last command was straight (both wheels one way), 1: a rotation.
  uint8_t kind() const { return dir_[0] == dir_[1] ? uint8_t(0) : uint8_t(1); }

 private:
  static uint32_t since(uint32_t reading, uint32_t start) {
    const uint32_t d = reading - start;
    return (d & 0x80000000u) ? 0u : d;
  }
  /// The rot_t_q4_ slot (bit of rot_t_seen_) of wheel w's current direction.
  uint8_t rot_slot(uint8_t w) const { return uint8_t(w * 2u + (dir_[w] > 0 ? 1u : 0u)); }
  /// A learned value's update: the first measurement as is, later the mean
  /// of the old value and the new one (both < 2^16: the sum fits 32 bits).
  static uint16_t learn_half(bool seen, uint16_t old, uint16_t now) {
    return seen ? uint16_t((uint32_t(old) + now) >> 1) : now;
  }
  /// A straight move's coast from where the wheel rests, bracketed by the
  /// crossings. At rest goneDistance stands at the end of the half turn the
  /// wheel rests in (the last crossing's credit plus the interpolation's
  /// cap), so the coast since switch-off, read at rest (`seen`, du), is an
  /// upper bound of the true one and seen - half a turn a lower bound.
  /// Stop after stop the wheel switches off at another phase of its turn,
  /// so the brackets move while the coast itself repeats (the simulator's
  /// paper robots at speed 5, measured with a temporary probe during
  /// development: to +-0.5 mm per wheel): the estimate is kept and moved
  /// into each new bracket (the first one: its middle). It is kept as
  /// coast x the speed's period (about constant: the same probe's coast /
  /// speed was 0.11, 0.12, 0.13 s at P = 160, 129, 90), so a move at
  /// another speed starts from a scaled estimate. Where the wheel rests is
  /// then the switch-off reading plus the estimate (within the bracket),
  /// and the next straight move starts there.
  /// A wheel switched off inside the slow start (switch_off) coasts from
  /// below its speed: its bracket places its rest (the middle, as a first
  /// observation), but it teaches no coast (a reversal pre-empting a move
  /// 0.05 s after its start taught a coast of 0 du, and the move after it,
  /// switched off that much late, ran 206-218 mm; the rested moves after
  /// that stayed 5-8 mm off, median, for four moves: a review's probe).
  void learn_rest(uint8_t w, uint16_t seen) {
    const uint16_t lo = seen > half_du_ ? uint16_t(seen - half_du_) : uint16_t(0);
    const bool full = !(slow_off_ & (1u << w));
    const uint16_t c = uint16_t(
        into_bracket(full && (seen_[0][w] & 4) ? coast_br_now(w) : uint16_t((uint32_t(lo) + seen) >> 1), seen));
    if (full) {
      coast_br_[w] = uint32_t(c) * t_speed_;  // <= 6000 x 255 < 2^21
      seen_[0][w] = uint8_t(seen_[0][w] | 4);
    }
    set_rest(w, c);
  }
  /// x moved into the bracket [hi - S/2, hi] of a reading hi at rest (du;
  /// differences modulo 2^32, like goneDistance: both < 2^31 apart).
  uint32_t into_bracket(uint32_t x, uint32_t hi) const {
    if (int32_t(x - hi) > 0) return hi;
    if (int32_t(hi - x) > int32_t(half_du_)) return hi - half_du_;
    return x;
  }
  /// Wheel w rests `coast` du past its switch-off (learn_rest, predict_rest).
  void set_rest(uint8_t w, uint16_t coast) {
    rest_at_[w] = start_[w] + stopped_at_[w] + coast;  // (wraps like goneDistance; differences only)
    rest_known_ = uint8_t(rest_known_ | (1u << w));
    rest_dir_ = dir_[0];
  }
  /// Wheel w is switched off now (its target reached, or stop()) at `at` du
  /// since the command: the bookkeeping of its coast (the period then;
  /// whether before it can have reached its speed, inside the slow start or
  /// the half of it after, the wheel following the duty with the motor's
  /// lag: learn_rest then learns no coast from it; the predicted rest).
  void switch_off(uint8_t w, uint32_t at) {
    stopped_at_[w] = at;
    p_off_[w] = p_now_[w];
    const uint8_t b = uint8_t(1u << w);
    slow_off_ = cmd_ticks_ < Cfg::kSpeedTicks ? uint8_t(slow_off_ | b) : uint8_t(slow_off_ & ~b);
    predict_rest(w);
  }
  /// At a straight move's switch-off of wheel w (target reached or stop()):
  /// where the wheel will rest, predicted from the bracketed coast learned
  /// at earlier stops (nothing before the first). A command that comes
  /// before the rest is seen (learn_rest needs kRestTicks without motion
  /// after the coast, so a command sent on kDone always does) then starts
  /// from there, not from the reading: that would count the rest of the
  /// coast as the new move's travel (commanded at once, all of it: 29-38 mm
  /// per move at speed 5, `glint experiment move180`'s coast column), or
  /// the reading's lead at rest (up to half a turn). learn_rest
  /// replaces the prediction by the bracketed one once at rest.
  void predict_rest(uint8_t w) {
    // (Not inside the slow start: the learned coast is a full-speed one.)
    if (kind() != 0 || !half_du_ || !(seen_[0][w] & 4) || ramp_ < Cfg::kRampTicks) return;
    set_rest(w, coast_br_now(w));
  }
  /// The bracketed straight coast at the current speed's period, du.
  uint16_t coast_br_now(uint8_t w) const {
    const uint32_t c = coast_br_[w] / t_speed_;
    return c > Cfg::kCoastMaxDu ? uint16_t(Cfg::kCoastMaxDu) : uint16_t(c);
  }
  /// coast_du() computed: one 32/16 division.
  uint16_t coast_for(uint8_t w) const {
    const uint8_t k = kind();
    if (k == 0 && (seen_[0][w] & 4)) return coast_br_now(w);  // bracketed (learn_rest)
    // No period yet (a short rotation is over before its first full turn):
    // the coast as observed, without the speed correction.
    if (!p_now_[w] || !(seen_[k][w] & 1))
      return (seen_[k][w] & 2) ? coast_raw_[k][w] : k == 1 ? uint16_t(Cfg::kRotateCoastDu) : uint16_t(0);
    const uint32_t c = coast_k_[k][w] / p_now_[w];
    return c > Cfg::kCoastMaxDu ? uint16_t(Cfg::kCoastMaxDu) : uint16_t(c);
  }

 public:
  /// The last command's coast or rest is still to be learned (at rest).
  bool learning() const { return learn_ || learn_head_; }
  /// The current command ends on the inertial heading (tick() reads it).
  bool uses_heading() const { return (state_ == kBusy && use_heading_) || learn_head_; }
  uint32_t target_du() const { return target_; }
  /// Wheel w's goneDistance the current (or last) command counts from, du:
  /// its reading at the command, or where the wheel rests (learn_rest).
  uint32_t start_du(uint8_t w) const { return start_[w]; }

 private:
  void begin(uint32_t target, int8_t dl, int8_t dr, uint32_t gl, uint32_t gr, bool use_heading) {
    const bool after_rotation = dir_[0] != dir_[1];
    target_ = target;
    dir_[0] = dl;
    dir_[1] = dr;
    coast_now_[0] = coast_for(0);  // the kind may have changed
    coast_now_[1] = coast_for(1);
    start_[0] = gl;
    start_[1] = gr;
    // A straight move right after a straight move's learned rest starts
    // where the wheel rests (learn_rest), not at the reading ahead of it:
    // the same way, the reading's lead e = reading - rest (0..S/2) less.
    // The other way the wheel first goes back over the crossing it rested
    // past (going forwards the odometer credits at falls, backwards at
    // rises, half a turn apart): the distance counts from the reading less
    // S/2 - e, but the heading trim keeps the readings' difference (each
    // wheel's offset after a reversal is less certain than their mean:
    // with it in the trim, a temporary probe during development measured
    // the median lateral error of a 500 mm move after calibration over 30
    // simulated robots at 39.6 mm instead of 25.0 mm).
    trim_zero_ = 0;
    // A predicted rest (predict_rest) with the wheels still for half the
    // rest time: the reading now stands at the end of the half turn the
    // wheel rests in (no crossing is coming), so the rest lies within
    // [reading - S/2, reading], as learn_rest's bracket: the prediction is
    // moved into it.
    if (learn_ && rest_ >= Cfg::kRestTicks / 2)
      for (uint8_t w = 0; w < 2; ++w)
        if (rest_known_ & (1u << w)) rest_at_[w] = into_bracket(rest_at_[w], w ? gr : gl);
    if (dl == dr)
      for (uint8_t w = 0; w < 2; ++w) {
        if (!(rest_known_ & (1u << w))) continue;
        // The same way while the wheel still coasts towards its predicted
        // rest (predict_rest: the reading is behind it): from the rest,
        // where the last command meant to leave the wheel. Only with both
        // wheels' rests known: a command that pre-empts a move after one
        // wheel is off would otherwise count that wheel from its rest and
        // the other from its reading (the robot turned 84.5-122° in the
        // test named above). (A reversal while coasting still counts
        // from the reading: the forward coast is taken as its travel.)
        if (rest_known_ == 3u && dl == rest_dir_ && rest_at_[w] - start_[w] <= Cfg::kCoastMaxDu) {
          start_[w] = rest_at_[w];
          continue;
        }
        const uint32_t e = start_[w] - rest_at_[w];
        if (e > half_du_) continue;
        const uint16_t back = uint16_t(dl == rest_dir_ ? e : half_du_ - e);  // <= half_du_
        start_[w] -= back;
        if (dl != rest_dir_) trim_zero_ = int16_t(trim_zero_ + (w == 0 ? int16_t(back) : int16_t(-int16_t(back))));
      }
    // A straight move after a rotation (which learns no rest in goneDistance:
    // it is measured by the wheels' phase): each reading stands at the end of
    // the half turn its wheel rests in, the rest somewhere in [reading - S/2,
    // reading] either way the wheel turned; the move counts from the middle
    // (off by S/4 = 9 mm at most instead of S/2, and by none on average
    // instead of S/4). Both wheels by the same: the heading trim still
    // keeps the readings' difference. (Counted from the readings, the
    // moves of MotionClosedLoop.AMoveAfterARotationCountsFromTheMiddleOfTheRestBracket
    // ran +11.0 mm over on average; from the middle +1.2 mm.)
    if (dl == dr && after_rotation && half_du_ && !rest_known_ && !learn_) {
      start_[0] -= half_du_ >> 1;
      start_[1] -= half_du_ >> 1;
    }
    rest_known_ = 0;
    rebase_ = 0;  // (begin() has just set the starts)
    held_ = false;
    slow_off_ = 0;
    on_[0] = on_[1] = target > 0;
    ramp_ = 0;
    cmd_ticks_ = 0;
    off_ticks_[0] = off_ticks_[1] = 0;
    use_heading_ = use_heading;
    learn_head_ = false;
    rate_ = rate_off_ = 0;
    rate_n_ = 0;
    learn_ = false;
    trim_q4_ = 0;
    stopped_at_[0] = stopped_at_[1] = 0;
    last_[0] = last_[1] = 0;
    state_ = target > 0 ? kBusy : kDone;
    for (uint8_t w = 0; w < 2; ++w) {
      const uint8_t dd = rot_slot(w);
      rot_cmd_q4_[w] = (kind() == 1 && !use_heading && (rot_t_seen_ & (1u << dd))) ? rot_time_for(rot_t_q4_[dd], w)
                                                                                   : uint16_t(0);
    }
  }
  /// The arc of the half teeth wheel w passed (set_rot_teeth), du:
  /// teeth_ x half_tooth_q8_ < 2^16 x 2^16, / 256 < 2^24.
  uint32_t tooth_arc(uint8_t w) const { return (uint32_t(teeth_[w]) * half_tooth_q8_) >> 8; }
  /// The coast a rotation's time scaling uses, du: the learned one (from
  /// 90° rotations), at most A90 - A90 / 4 (837 du: the scaling divides by
  /// A90 - c).
  uint16_t rot_coast(uint8_t w) const {
    const uint16_t c = coast_now_[w], cmax = uint16_t(Cfg::kRefArcDu - Cfg::kRefArcDu / 4u);
    return c < cmax ? c : cmax;
  }
  /// 1 - e^-(t / tau) x 4096 for t (1/16 tick, < 2^16): kSpinUpQ8 (x 256)
  /// and linear between its points, kept in 1/4096 (rounded to 1/256 the
  /// steps of the interpolation made the model's arc fall by up to 29 q4
  /// at each, and the bisection's result jump by up to 95 q4 between
  /// neighbouring 90° times: a review's sweep). t / tau in 1/64 by a
  /// multiply: t x kRotTauRecipQ16 < 2^16 x 2^12 = 2^28.
  static uint16_t spin_q12(uint32_t t_q4) {
    const uint32_t x = (t_q4 * Cfg::kRotTauRecipQ16) >> 16;
    const uint32_t k = x >> 4;
    if (k >= 24u) return 4096;
    const uint16_t a = flash_u8(&kSpinUpQ8[k]), b = flash_u8(&kSpinUpQ8[k + 1u]);
    return uint16_t((a << 4) + uint16_t(b - a) * uint16_t(x & 15u));  // <= 255 x 16 + 57 x 15 < 2^13
  }
  /// Switch-off time of the current rotation (arc target_) from the slot's
  /// 90° time t90, 1/16 tick: t90 itself for a 90° rotation, 0 beyond 90°
  /// (no time: its arc ends it), else the spin-up model's (kRotTauQ4):
  /// with s = t - d and F(s) = 1 - e^-s/tau, the arc to the rest is
  /// (A90 - c) (s - tau F(s)) / (s90 - tau F(s90)) + c F(s) / F(s90),
  /// A90 at t90 by construction; bisected for A over [0, s90] in 12 steps
  /// (s90 / 4096 < 14 q4: under a tick; the lower end, so early by up to
  /// that). Once per command and wheel: 25 divisions of a 32-bit number by
  /// a 16-bit one with a 16-bit quotient (div_u32_q16, ~190 cycles each on
  /// AVR): 12,000-12,800 cycles a call (1.6 ms at 8 MHz; simavr, the
  /// project's bench harness on an atmega168 image calling it for four
  /// inputs: a temporary probe), ~27,000 with libgcc's 32/32 division (a
  /// review's). A command computes it for both wheels. Ranges: tau F(s)
  /// <= s (F(s) <= s / tau; the table's chords lie below the curve), so
  /// s - tau F(s) in [0, s], s < 2^16;
  /// kRotTauQ4 x F < 2^11 x 2^12; A90 - c <= 1115 < 2^11: the first
  /// product < 2^27, its quotient <= A90 (s <= s90); c <= 837, F <= 4096:
  /// the second < 2^22, its quotient <= c; the divisors run90 >= 16
  /// (checked) and F(s90) >= 57 (s90 > 32 by the first check: t / tau
  /// >= 1/64, the table's first chord).
  uint16_t rot_time_for(uint16_t t90, uint8_t w) const {
    if (target_ == Cfg::kRefArcDu) return t90;
    if (target_ > Cfg::kRefArcDu) return 0;
    if (t90 <= Cfg::kRotDeadQ4 + 32u) return t90;
    const uint32_t s90 = uint32_t(t90) - Cfg::kRotDeadQ4;
    const uint16_t f90 = spin_q12(s90);
    const uint32_t tf90 = (uint32_t(Cfg::kRotTauQ4) * f90) >> 12;
    const uint32_t run90 = s90 > tf90 ? s90 - tf90 : 0u;
    const uint32_t c = rot_coast(w), a90 = Cfg::kRefArcDu;
    if (run90 < 16u) return t90;
    uint32_t lo = 0, hi = s90;
    for (uint8_t i = 0; i < 12; ++i) {
      const uint32_t s = (lo + hi) >> 1;
      const uint16_t f = spin_q12(s);
      const uint32_t tf = (uint32_t(Cfg::kRotTauQ4) * f) >> 12;
      const uint32_t run = s > tf ? s - tf : 0u;
      const uint32_t arc = uint32_t(div_u32_q16((a90 - c) * run, uint16_t(run90))) + div_u32_q16(c * f, f90);
      if (arc < target_) lo = s;
      else hi = s;
    }
    return uint16_t(lo + Cfg::kRotDeadQ4);
  }

  uint32_t start_[2];       ///< goneDistance at the command, du
  uint32_t target_;         ///< per-wheel distance to go, du
  uint32_t stopped_at_[2];  ///< distance since the command when the wheel was switched off, du
  uint32_t last_[2];        ///< distances at the previous tick (rest detection), du
  int32_t head_start_, head_target_;  ///< inertial heading at the command and the turn to make, 1/100 degree
  int32_t head_off_, head_last_;      ///< heading at switch-off, at the previous tick, 1/100 degree
  int32_t coast_cdeg_;                ///< learned turn after switch-off on the inertial reference, 1/100 degree (<= 9000)
  int32_t rate_head_;                 ///< heading at the start of the current rate window, 1/100 degree
  int32_t rate_, rate_off_;           ///< yaw rate now and at switch-off, 1/100 degree per kRateTicks ticks (<= 9000)
  uint16_t coast_tau_q4_;             ///< learned coast time after switch-off, 1/16 tick (<= kCoastTauMaxQ4)
  uint8_t rate_n_;                    ///< ticks into the current rate window
  uint32_t coast_k_[2][2];  ///< learned coast x period at switch-off, [straight, rotation][wheel], du x 1/16 sample (< 2^28)
  uint16_t coast_raw_[2][2];  ///< learned coast as observed, du (<= kCoastMaxDu)
  uint16_t p_now_[2];       ///< the wheels' periods at the last tick, 1/16 sample (0 = unknown)
  uint16_t coast_now_[2];   ///< coast_for(w) at p_now_ and the command's kind, du
  uint32_t rest_at_[2];     ///< goneDistance where each wheel rests after a straight move (learn_rest), du
  uint32_t coast_br_[2];    ///< straight coast bracketed by the crossings x t_speed_ (learn_rest), du x samples (< 2^21)
  uint16_t half_du_;        ///< half a wheel turn, du (0: no rest learning)
  uint8_t rest_known_;      ///< bit w: rest_at_[w] holds where wheel w rests now
  uint8_t rebase_;          ///< bit w: the next tick moves start_[w] to the reading (stop())
  uint8_t t_speed_;         ///< the selected speed's period, samples per turn (set_speed_period)
  int8_t rest_dir_;         ///< direction of the straight move rest_at_ was learned after
  uint16_t p_off_[2];       ///< period of each wheel when it was switched off, 1/16 sample
  uint16_t ramp_;           ///< ticks since the start, saturates at kRampTicks
  uint16_t cmd_ticks_;      ///< ticks since the command (saturates)
  uint16_t off_ticks_[2];   ///< cmd_ticks_ at each wheel's switch-off
  uint16_t rot_t_q4_[4];    ///< learned switch-off time of a 90° rotation, 1/16 tick (<= kRotTimeMaxQ4), [wheel x 2 + forward]
  uint16_t rot_cmd_q4_[2];  ///< the current rotation's switch-off time per wheel (rot_time_for), 1/16 tick; 0: none (the phase's arc)
  uint8_t rot_t_seen_;      ///< bit per rot_t_ entry: learned
  uint8_t rot_seeded_;      ///< bit per rot_t_ entry: its time came from seed_rot_time() (kept while !phase_ok_)
  uint16_t rest_;           ///< ticks at rest after a command
  uint16_t hold_ticks_;     ///< ticks since the first hold() of a wait (saturates)
  bool hold_min_;           ///< nothing was left to learn at hold(): wait kRestTicks at least
  uint8_t slow_off_;        ///< bit w: wheel w was switched off before kSpeedTicks (switch_off)
  uint16_t excess_[2];      ///< set_rest_excess(): distance ahead of the rest position, du
  uint16_t teeth_[2];       ///< set_rot_teeth(): half teeth passed in this rotation (0: none)
  uint16_t half_tooth_q8_;  ///< set_half_tooth_q8(): arc of half a tooth, du x 256 (0: no tooth arcs)
  int16_t trim_q4_;
  int16_t trim_zero_;       ///< left minus right start offset after a reversal, du (|.| <= half a turn): not trimmed
  int8_t dir_[2];
  bool on_[2];
  bool use_heading_, learn_, learn_head_, head_seen_;
  bool held_;               ///< a command waits for the wheels' rest (hold())
  bool phase_ok_;           ///< set_phase_ok(): a rotation's phase is measurable (learning on)
  uint8_t seen_[2][2];      ///< coasts learned, [straight, rotation][wheel]: bit 0 coast_k_, bit 1 coast_raw_, bit 2 coast_br_
  uint8_t state_;
};

}  // namespace glint
