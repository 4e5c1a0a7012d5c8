// glint/wheel_phase.hpp — the wheel's angle within a turn from the signal
// level, for motions shorter than a turn.
//
// In wheel mode the channel measures one period per turn (36 mm): a 90°
// in-place rotation (22 mm of arc per wheel, 0.62 turns) ends before the
// first period, so goneDistance moves only in half-turn steps at the
// crossings. But the conditioned signal is one cycle of the wheel's run-out
// per turn, y = mid + a cos(theta - theta0) (plus the teeth, which the
// tooth-matched boxcar removes, and a little second harmonic from the
// inverse-square optics), and the detector has learned its envelope
// [lo, hi]. So
//     phi = acos((2 y - hi - lo) / (hi - lo))       in [0, pi]
// is the wheel angle folded into a triangle wave: while the wheel turns one
// way, phi rises from 0 to pi, falls back to 0, rises again, with slope +-1.
// The angle turned is the sum of |d phi|, with the turning points at the
// extremes (phi = 0 or pi, where the level is at hi or lo).
//
// The tracker is a ratchet: in a rising half it credits only increases of
// phi, in a falling half only decreases, so noise cannot accumulate. A half
// ends when phi has come back from its best value by kTurnBack (the wheel
// went through the extreme); the extreme is credited as reached (pi or 0):
// the level's true peak is often a little short of the envelope. A new
// start (reset()) does not know the half: the first move beyond kStartBand
// decides it.
//
// Units: phi in 1/256 of a half turn (256 = pi, 512 per turn); the credited
// distance in du (1/50 mm) with a 1/512-du carry.
//
// Accuracy: on a clean synthetic cosine (tests/core/wheel_phase_test.cpp)
// never more than 60 du above the truth, and behind it by at most the
// pending come-back after an extreme plus the start band (423 du). On the
// simulator's paper robots (measured during development with temporary
// instrumentation, not printed by a command in the tree) during 90°
// rotations (kRotateQ8 duty, envelope
// learned from the straight moves' turns, 100 rotations): +2.0 +- 3.0 mm at
// switch-off, +2.0 +- 3.6 mm at rest after the coast. (With the detector's
// envelope instead: +2.1 +- 3.9 mm and +3.4 +- 5.7 mm at the full-duty
// rotations, and it degenerated into a half-turn counter whenever the level
// lay outside it.) What remains: the teeth's ripple (the boxcar is matched
// to the teeth at the last straight speed, not the rotation's quarter
// speed) near an extreme looks like a pass through it (the largest
// errors, an over-count of ~6 mm), and flat extremes (unmodified gears)
// are credited only up to the extreme.
// Measured again after the effective wheel base and kBigBack (same kind of
// temporary instrumentation: true wheel angle vs the phase of the same
// reading; seeds 1-3, 300 rotations): the arc at rest reads +1.0 +- 3.1 mm
// long per wheel. Its cause is the position, not noise: one reading's
// phase is off by 16° rms (9° with the level mid-way, 19° within 30° of an
// extreme, where one count of level is +-21° of angle: the teeth's ripple
// at rest, +-2 counts, and the envelope learned from moving turns, which
// the resting level near an extreme does not reach). Alternating left /
// right rotations bring each wheel back to the same two angles, so the
// error repeats from rotation to rotation (a wheel resting near both
// extremes read 5.5 mm long every time: paper-64 right, seed 1) and
// averaging the learned switch-off time does not remove it (tried: a 1/n
// mean, a full instead of a halved step: no better).
//
// Cost: one 32/16 division per reading and one per rest_excess() (the
// controller reads both once per tick, only while a rotation runs or
// coasts); 31 bytes of state per wheel on the AVR (avr-g++ sizeof).
#pragma once

#include "fixed.hpp"

namespace glint {

struct WheelPhase {
  /// Come-back from the best phi that ends a half: 80/256 of a half turn
  /// (56° of wheel angle; the level back from the extreme by 1 - cos 56° =
  /// 44 % of the half amplitude). Above the ripple near an extreme: the
  /// boxcar is matched to the teeth at the last speed, not to a slow
  /// spin-up, and a weak wheel's teeth ripple by 1.6 counts on a 7.5-count
  /// half amplitude (simulator, paper-54 right): 60/256 there.
  static constexpr int16_t kTurnBack = 80;
  /// A half ends only once the ratchet has come within 80/256 (56°) of
  /// its extreme: ripple in the middle of a half, or a wheel resting near
  /// an extreme and seen through noise, is not a pass through the extreme
  /// (without this a resting wheel's noise across a threshold would credit
  /// whole turns).
  static constexpr int16_t kNear = 80;
  /// First move after reset() that decides the half: 40/256 (28°). The
  /// level's noise at rest must not decide it: a wrong half is credited
  /// backwards (measured on a synthetic level with 0.5 count rms noise on a
  /// 10-count half amplitude: with 12/256 some starts lost 80 % of a
  /// 0.59-turn rotation, the arc of 90° at the geometric 27 mm base, or
  /// credited 60 % too much).
  static constexpr int16_t kStartBand = 40;
  /// A come-back this large ends a half wherever the ratchet stands: the
  /// level went through an extreme that lies inside the envelope (since
  /// reset() the envelope holds every level seen: a sideways displacement
  /// or a flat extreme can widen it past the level's later extremes, and
  /// the ratchet then never came within kNear of one and stood still while
  /// the wheel turned on: simulator seed 3, paper-51 right, 96 mm turned
  /// and 17 mm credited). 128/256 (90° of wheel angle): far above the
  /// teeth's ripple away from the extremes (~10/256 at rest). The level
  /// where the ratchet stood is the extreme: that side of the envelope
  /// moves there, the half is credited up to it (as at kTurnBack) and the
  /// new half starts on the corrected envelope.
  /// Reach: the ratchet can only come back by 128 from a best phase of at
  /// least 128, so the rule needs the level's extreme to map past
  /// mid-envelope: an envelope less than twice the level's span on that
  /// side (tests/core/wheel_phase_test.cpp checks 1.25x-1.9x). Wider than
  /// that it does not fire and a half is lost as before.
  static constexpr int16_t kBigBack = 128;

  /// acos(k / 32) / pi x 256, k = 0..32 (acos(-u) = pi - acos(u)).
  static int16_t acos_table(uint8_t k) {
    static const uint8_t t[33] = {128, 125, 123, 120, 118, 115, 113, 110, 107, 105, 102,
                                  99,  97,  94,  91,  88,  85,  82,  79,  76,  73,  70,
                                  66,  63,  59,  55,  51,  46,  41,  36,  29,  20,  0};
    return t[k];
  }

  /// phi of level y between lo and hi (all y16, 1/16 count; hi - lo >= 16),
  /// 1/256 half turn, 0 at hi, 256 at lo.
  static int16_t phase_of(int16_t y, int16_t lo, int16_t hi) {
    const int32_t span = int32_t(hi) - int32_t(lo);
    // |2y - hi - lo| <= 2 x 2^13 (y16 <= 4080): x 256 < 2^22, int32.
    int32_t u = ((2 * int32_t(y) - int32_t(hi) - int32_t(lo)) * 256) / span;  // q8, -256..256
    if (u > 256) u = 256;
    if (u < -256) u = -256;
    const uint16_t a = uint16_t(u < 0 ? -u : u);
    const uint8_t k = uint8_t(a >> 3), f = uint8_t(a & 7u);
    int16_t h = acos_table(k);
    if (k < 32) h = int16_t(h + ((acos_table(uint8_t(k + 1)) - h) * int16_t(f)) / 8);  // |.| <= 23 x 7
    return u >= 0 ? h : int16_t(256 - h);
  }

  void init() {
    zero_bytes(this, sizeof(*this));
    seg_lo_ = 32767;
    seg_hi_ = -32768;
  }
  /// While the wheel turns (a straight move), every reading: the level's
  /// extremes within the current turn.
  void observe(int16_t y) {
    if (y < seg_lo_) seg_lo_ = y;
    if (y > seg_hi_) seg_hi_ = y;
  }
  /// A turn ended (the channel measured a period): its extremes become the
  /// envelope (the first one as is, then a quarter of the way each turn).
  /// The detector's own envelope serves crossing detection and moves with
  /// it (a quarter of the way to each half cycle's extreme, relaxed when
  /// late); the level's true extremes are what the phase needs.
  void turn_done() {
    if (int16_t(seg_hi_ - seg_lo_) >= 16) {
      if (!env_ok_) {
        env_lo_ = seg_lo_;
        env_hi_ = seg_hi_;
        env_ok_ = true;
      } else {
        // |seg - env| < 2^13: sums in int16_t.
        env_lo_ = int16_t(env_lo_ + sar_i16<2>(int16_t(seg_lo_ - env_lo_)));
        env_hi_ = int16_t(env_hi_ + sar_i16<2>(int16_t(seg_hi_ - env_hi_)));
      }
    }
    seg_lo_ = 32767;
    seg_hi_ = -32768;
  }
  /// The envelope has been learned from a straight move's turns (turn_done()).
  bool envelope_learned() const { return env_ok_; }
  /// A new motion starts: the half is unknown, the current phase is the reference.
  void reset() {
    dir_ = 0;
    armed_ = false;
    since_sum_ = 0;
    since_n_ = 0;
  }
  /// One reading: the channel's conditioned level and envelope (y16) and
  /// the turn's length, du. Without a usable envelope (not learned, or less
  /// than one count), nothing.
  void update(int16_t y, int16_t lo, int16_t hi, uint16_t step_du) {
    if (!armed_) {
      if (env_ok_) {
        lo = env_lo_;
        hi = env_hi_;
      }
      if (int16_t(hi - lo) < 16) return;
      // The envelope is the detector's at the start, widened at once to
      // hold every level seen since: after a rest the level can lie
      // outside the detector's envelope (relaxed or shifted; simulator:
      // 6 counts below it on a 30-count range), and the detector re-learns
      // it during the motion (there it narrowed by a third while the
      // level still spanned the old range): a clamped phase would count
      // half turns.
      lo_ = min_of(lo, y);
      hi_ = max_of(hi, y);
      ref_ = phase_of(y, lo_, hi_);
      ref_y_ = y;
      armed_ = true;
      return;
    }
    if (y < lo_) lo_ = y;
    if (y > hi_) hi_ = y;
    const int16_t phi = phase_of(y, lo_, hi_);
    // Every branch that credits moves the ratchet (to `to`, at level y):
    // all credits are > 0 (kStartBand, kNear or a phase step ahead).
    int16_t credit = 0, to = phi;
    if (dir_ == 0) {
      const int16_t d = int16_t(phi - ref_);
      if (d >= kStartBand || d <= -kStartBand) {
        dir_ = d > 0 ? int8_t(1) : int8_t(-1);
        credit = d > 0 ? d : int16_t(-d);
      }
    } else if (dir_ > 0) {
      if (phi > ref_) {
        credit = int16_t(phi - ref_);
      } else if (ref_ >= 256 - kNear && phi <= ref_ - kTurnBack) {  // through the extreme at lo (pi)
        credit = int16_t((256 - ref_) + (256 - phi));
        dir_ = -1;
      } else if (phi <= ref_ - kBigBack) {  // through an extreme inside the envelope (at lo)
        lo_ = ref_y_;
        to = phase_of(y, lo_, hi_);
        credit = int16_t((256 - ref_) + (256 - to));
        dir_ = -1;
      }
    } else {
      if (phi < ref_) {
        credit = int16_t(ref_ - phi);
      } else if (ref_ <= kNear && phi >= ref_ + kTurnBack) {  // through the extreme at hi (0)
        credit = int16_t(ref_ + phi);
        dir_ = 1;
      } else if (phi >= ref_ + kBigBack) {  // through an extreme inside the envelope (at hi)
        hi_ = ref_y_;
        to = phase_of(y, lo_, hi_);
        credit = int16_t(ref_ + to);
        dir_ = 1;
      }
    }
    if (credit) {
      ref_ = to;
      ref_y_ = y;
      // credit <= 512 (a half turn each side of an extreme), step_du < 2^16:
      // product < 2^25, plus the carry < 512.
      const uint32_t q = uint32_t(uint16_t(credit)) * step_du + frac_;
      du_ += q >> 9;
      frac_ = uint16_t(q & 511u);
      since_sum_ = 0;
      since_n_ = 0;
    } else if (dir_ != 0 && since_n_ < kSinceMax) {
      // The ratchet stands: this reading is at or behind it.
      since_sum_ += dir_ > 0 ? int32_t(ref_ - phi) : int32_t(phi - ref_);
      ++since_n_;
    }
  }
  /// How far distance() is ahead of the wheel's mean position since the
  /// ratchet last moved, du (0 with fewer than kSinceMin readings since).
  /// The ratchet credits the furthest phase seen, so at rest it stands at
  /// the furthest excursion of the level's noise and of the teeth's ripple
  /// while the wheel crept to a stop, not at the rest position; the mean
  /// phase of the readings since it last moved is the rest position
  /// (noise at rest is symmetric). Use: distance() - rest_excess() when
  /// the wheel has come to rest.
  /// Near the extreme ahead (within kNear) the readings behind the ratchet
  /// are ambiguous: the wheel may have gone through the extreme and be
  /// coming back up the other side (ahead, not behind), so there: 0.
  /// `step_du`: the turn's length, du (as passed to update()).
  uint16_t rest_excess(uint16_t step_du) const {
    if (since_n_ < kSinceMin) return 0;
    if (dir_ > 0 ? ref_ >= 256 - kNear : ref_ <= kNear) return 0;
    // since_sum_ <= kSinceMax x 512 < 2^19; mean < 2^9; x step_du < 2^25.
    const uint32_t mean = uint32_t(since_sum_) / since_n_;
    return uint16_t(min_of<uint32_t>((mean * step_du) >> 9, 65535u));
  }
  /// Distance credited so far, du (wraps; use differences).
  uint32_t distance() const { return du_; }

  /// rest_excess(): readings needed for a mean, and the most summed
  /// (1023 readings = 0.86 s of control ticks: since_sum_ < 1023 x 512).
  static constexpr uint16_t kSinceMin = 16, kSinceMax = 1023;

 private:
  uint32_t du_;     ///< credited distance, du
  uint16_t frac_;   ///< carry, du / 512
  int16_t ref_;     ///< phi where the ratchet stands, 1/256 half turn
  int16_t lo_, hi_; ///< envelope since reset(), y16
  int16_t seg_lo_, seg_hi_;  ///< the level's extremes in the current turn (observe()), y16
  int16_t env_lo_, env_hi_;  ///< learned envelope of the level over whole turns, y16
  bool env_ok_;              ///< env_lo_/env_hi_ learned
  int8_t dir_;      ///< +1: phi rising (towards lo), -1: falling, 0: not known yet
  bool armed_;      ///< ref_ holds a reading since reset()
  int32_t since_sum_;  ///< sum of (ref_ - phi) along dir_ over the readings since the ratchet moved, 1/256 half turn (< 2^19)
  uint16_t since_n_;   ///< readings in since_sum_ (<= kSinceMax)
  int16_t ref_y_;      ///< the level where the ratchet stands (at ref_), y16
};

}  // namespace glint
