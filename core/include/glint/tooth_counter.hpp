// glint/tooth_counter.hpp — the gear teeth a wheel passes during an
// in-place rotation, counted in its conditioned level.
//
// A 90° rotation turns each wheel 0.62 turns (22.3 mm of arc), too short
// for a period; WheelPhase reads the arc from the level at rest, and a
// resting wheel's level carries the teeth's ripple at the angle it rests at
// (the boxcar is matched to the teeth at the straight speed; at rest it
// averages nothing): 47 y16 rms of difference to the wheel's mean level at
// that angle, 1-3 mm of arc per reading, the same error every time a wheel
// comes back to the same rest angle (README, "Not yet reached"). While the
// wheel turns at the rotation's speed (~75 mm/s, a tooth every ~48 control
// ticks) the ripple is a clear oscillation in the level, and its half
// cycles are counted here: each tooth passing the sensor is two.
//
// The ripple is found by a second difference over a quarter of the tooth
// period, v = 2 y(t - d) - y(t) - y(t - 2d): at 48 ticks per tooth and
// d = 12, a tooth's ripple of amplitude a gives +-2a (cos(pi/2) = 0), the
// wheel's own once-per-turn swing (200 y16 over ~570 ticks) under 3 %
// of that. Each passage of v into the other band (above +kHyst, below
// -kHyst) is a half cycle the wheel turned through, the first one too
// (from its rest to the first band). kHyst = 20 y16 is about twice the sd
// of v at rest on the simulator's paper robots (7-12 y16); their teeth's v
// peaks at 44-122 y16 at the rotation's speed (seed 1, temporary probes,
// like the figures below). Noise still crosses the bands now and then at
// rest (4.5-5.7 half teeth per second per wheel on those robots, seeds
// 1-3; 14.6 at kHyst = 15, 0.9 at 25, seed 1), which is why the count
// stops after the coast. The level is taken every kDecim-th tick (the
// boxcar has already smoothed it over ~11 samples).
//
// The caller (RobotCore) feeds the level from the rotation's start to
// kGateTicks after the wheel was switched off: the simulated wheels come
// to a near stop (|omega| < 0.5 rad/s) 0.08-0.16 s after a rotation's
// switch-off (median 0.108 s, 360 rotations, seeds 1-3; a temporary probe).
// Measured against the true wheel arcs (temporary probes, seeds 1-3, the
// 10 calibrated paper robots x 10 alternating rotations): the counted
// arc's mean error -1.39 to -0.28 mm, its bias per wheel 0.67-1.68 mm
// (mean |bias|; the phase at rest: 2.15 mm on seed 1). With the count
// ending 0.15 s after the switch-off instead: -0.77 to +0.24 mm, 0.74-1.46
// mm. `glint experiment rotate90` typical on seeds 1-3 at a gate of 0.07,
// 0.1 and 0.15 s: 5.3/4.0/4.2, 3.6/3.2/3.2, 3.4/4.3/4.0 %.
//
// Units: y16 (1/16 count) in, half teeth out. State: 2 x 7 + 9 bytes.
#pragma once

#include "fixed.hpp"

namespace glint {

struct ToothCounterConfig {
  static constexpr uint8_t kDecim = 4;      ///< level taken every 4th control tick
  static constexpr uint8_t kSpacing = 3;    ///< d = 3 taken levels = 12 ticks (a quarter tooth at ~48 ticks per tooth)
  static constexpr int16_t kHyst = 20;      ///< y16: v must pass +-20 to count (about 2 sd of v at rest, see above)
  static constexpr uint8_t kGateTicks = 119;  ///< counting ends 0.1 s (at 1190 ticks/s) after the wheel's switch-off
  static_assert(kGateTicks < 255, "RobotCore keeps kGateTicks + 1 in 8 bits");
  /// turning(): the last three half teeth all came within the last
  /// kTurningTicks ticks (81 ms). At a rotation's speed half teeth come
  /// every ~24 ticks; RobotCore does not pass a rotating wheel's channel
  /// stall on while it is turning(). The channel's stall check judges the
  /// level's movement over a 256-sample window, and a wheel with a weak
  /// once-per-turn wave, early in a rotation (the window still holds the
  /// rest before it), moves its level less than the threshold while it
  /// turns: 6 of the 700 rotations of `glint experiment rotate90`, seeds
  /// 1-7, ended as stalled (its `S` flags, main at 7f24e04), and paper-78's
  /// fourth chained rotation in
  /// MotionClosedLoop.ReversalsCommandedOnDoneWaitForTheRest, at 17 rad/s.
  /// Now 1 of the 700 (seed 1, paper-54's first rotation: its counter saw
  /// three half teeth in 115 ticks, a weak ripple), 0 of 80 in the chain.
  /// (A longer stall expectation in the channel throughout a rotation
  /// cured that one too, but a wheel held in a long rotation, once the
  /// channel's level had adapted to the rotation's ~385 samples per turn,
  /// was reported up to 0.65 s after the hold instead of 0.33 s, and a left
  /// wheel held 0.15 s into rotate(90) in 0 of 10 rotations instead of 3: a
  /// review's probes; not kept.) Three counts, not one or two: a held
  /// wheel's level shows noise spikes, each a pair of counts ~12 ticks
  /// apart (a temporary probe, wheel 1 held from a rotation's start: 1-2
  /// pairs in 0.27 s); with "two counts within 96 ticks" a held wheel was
  /// reported in 5 of 10 rotations instead of 7 (the others end on their
  /// time first), with three in 7 as before (and 4 of 10 held 0.15 s in,
  /// 0.13 s after the hold, as before).
  static constexpr uint8_t kTurningTicks = 96;
};

template <typename Cfg = ToothCounterConfig>
struct ToothCounter {
  static constexpr uint8_t kRing = uint8_t(2 * Cfg::kSpacing + 1);

  void reset() {
    zero_bytes(this, sizeof(*this));
    since_[0] = since_[1] = since_[2] = 0xFFu;
  }
  /// One control tick's level (y16).
  void update(int16_t y16) {
    for (uint8_t k = 0; k < 3; ++k)
      if (since_[k] != 0xFFu) ++since_[k];
    if (++tick_ < Cfg::kDecim) return;
    tick_ = 0;
    ring_[pos_] = y16;
    const uint8_t now = pos_;
    pos_ = uint8_t(pos_ + 1 == kRing ? 0 : pos_ + 1);
    if (n_ < kRing) {
      ++n_;
      return;
    }
    // pos_ is now the oldest entry (t - 2d); the middle one is d after it.
    const uint8_t mid = uint8_t(pos_ + Cfg::kSpacing >= kRing ? pos_ + Cfg::kSpacing - kRing : pos_ + Cfg::kSpacing);
    // |y16| <= 4080: |v| <= 4 x 4080 < 2^15.
    const int16_t v = int16_t(2 * ring_[mid] - ring_[now] - ring_[pos_]);
    // Every passage into the other band is a half cycle the wheel turned
    // through, the first one too (from where it rested to the first band).
    const int8_t band = v > Cfg::kHyst ? int8_t(1) : v < -Cfg::kHyst ? int8_t(-1) : int8_t(0);
    if (band != 0 && band != state_) {
      if (half_ != 0xFFFFu) ++half_;
      state_ = band;
      since_[2] = since_[1];
      since_[1] = since_[0];
      since_[0] = 0;
    }
  }
  /// Half teeth counted since reset() (saturates at 65535: 2730 turns of 12 teeth).
  uint16_t half_teeth() const { return half_; }
  /// The last three half teeth came within the last kTurningTicks updates.
  bool turning() const { return since_[2] < Cfg::kTurningTicks; }

 private:
  int16_t ring_[kRing];  ///< the last kRing taken levels, y16
  uint16_t half_;        ///< half teeth counted
  uint8_t pos_;          ///< next ring slot
  uint8_t n_;            ///< levels in the ring (< kRing: not full yet)
  uint8_t tick_;         ///< ticks since the last taken level
  int8_t state_;         ///< +1: v last above +kHyst, -1: below -kHyst, 0: neither yet
  uint8_t since_[3];     ///< updates since the last three half teeth, newest first (saturate at 255)
};

}  // namespace glint
