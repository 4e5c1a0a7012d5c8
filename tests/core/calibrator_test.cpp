// Velocity calibrator (paper §4, Fig. 10) and calibration record, on a tiny
// plant in the PX4 style.
//
// The plant: each wheel's speed (turns/s) follows gain_w x (duty - offset_w)
// with a first-order lag of 0.2 s (the simulated gearmotor's mechanical time
// constant with the robot's mass: sim/physics.toml); the calibrator gets one period per completed turn, in samples
// at 1190.476 Hz, as the channel would report it (1/16-sample resolution).
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>

#include "glint/calibration_record.hpp"
#include "glint/velocity_calibrator.hpp"
#include "record_v1.hpp"

namespace {

using glint::CalibrationRecord;
using glint::SpeedTable;
typedef glint::VelocityCalibrator<> Cal;

constexpr double kFs = 250000.0 / 210.0;  // samples per second per wheel
// Defaults of the record: duty_q8 = K / P + offset. K chosen so the nominal
// plant below runs at P at that duty: duty - off = fs / (P gain) counts.
constexpr double kGain = 0.10;             // turns/s per PWM count above the offset (nominal)
constexpr double kOffset = 20.0;           // PWM counts
constexpr uint32_t kFeedK = uint32_t(kFs / kGain * 256.0);  // duty_q8 x P
constexpr uint16_t kFeedOff = uint16_t(kOffset * 256.0);

struct Plant {
  double gain[2] = {kGain, kGain};
  double offset[2] = {kOffset, kOffset};
  double v[2] = {0, 0};          // turns/s
  double phase[2] = {0, 0};      // fraction of the current turn
  double since[2] = {0, 0};      // samples since the last turn
  // Advance 1 ms with the given duties (PWM counts); returns period events.
  template <typename F>
  void step(const double duty[2], F&& on_period) {
    const double dt = 1e-3, tau = 0.20;
    for (int w = 0; w < 2; ++w) {
      const double target = std::max(0.0, gain[w] * (duty[w] - offset[w]));
      v[w] += (target - v[w]) * (dt / tau);
      phase[w] += v[w] * dt;
      since[w] += kFs * dt;
      if (phase[w] >= 1.0) {
        // The sample at which the turn completed, interpolated.
        const double over = (phase[w] - 1.0) / (v[w] * dt) * kFs * dt;
        const double p = since[w] - over;
        phase[w] -= 1.0;
        since[w] = over;
        on_period(w, uint16_t(std::lround(p * 16.0)));
      }
    }
  }
};

struct Loop {
  CalibrationRecord rec;
  Cal cal;
  Plant plant;
  double last_p[2] = {0, 0};
  Loop() {
    rec.set_defaults(kFeedK, kFeedOff);
    cal.init(rec);
  }
  // Run `seconds`; calls watch(t, P_left, P_right) after each period.
  template <typename W>
  void run(double seconds, W&& watch) {
    for (int i = 0; i < int(seconds * 1000); ++i) {
      const double duty[2] = {cal.duty_q8(0) / 256.0, cal.duty_q8(1) / 256.0};
      plant.step(duty, [&](int w, uint16_t p) {
        cal.on_period(uint8_t(w), p);
        last_p[w] = p / 16.0;
        watch(i * 1e-3, last_p[0], last_p[1]);
      });
    }
  }
};

// The record's defaults put the nominal plant on target: at speed 4
// (P = 121) duty = K / 121 + 20 = 9.84 / 0.1 ... gives 1190.476 / 121 = 9.84
// turns/s; the calibrator then has nothing to do.
TEST(Calibrator, NominalPlantStartsOnTarget) {
  Loop l;
  l.cal.select(l.rec, 4);
  ASSERT_EQ(SpeedTable::target_period(4), 121);
  double p0 = 0, p1 = 0;
  l.run(5.0, [&](double, double a, double b) { p0 = a, p1 = b; });
  EXPECT_NEAR(p0, 121.0, 1.0);
  EXPECT_NEAR(p1, 121.0, 1.0);
}

// A right motor 15 % weaker than nominal turns at P = 121 / 0.85 = 142 with
// the default duty: the robot slews. Calibration brings both wheels to
// P = 121 within 1 sample in under 3 s (about 30 turns), and the period
// overshoots the target by at most 3 samples on the way (no oscillation).
TEST(Calibrator, WeakRightMotorConvergesWithoutOvershoot) {
  Loop l;
  l.plant.gain[1] = 0.85 * kGain;
  l.cal.select(l.rec, 4);
  l.cal.set_mode(Cal::kCalibrate);
  double settled_at = -1, min_right = 1e9;
  bool crossed = false;
  l.run(8.0, [&](double t, double, double pr) {
    if (t > 1.0 && pr < 121.0) crossed = true;
    if (crossed) min_right = std::min(min_right, pr);
    if (settled_at < 0 && l.cal.settled()) settled_at = t;
  });
  std::printf("settled after %.2f s; right wheel's lowest period after crossing %.2f\n", settled_at,
              min_right);
  ASSERT_GE(settled_at, 0.0);
  EXPECT_LE(settled_at, 3.0);
  EXPECT_NEAR(l.last_p[0], 121.0, 1.0);
  EXPECT_NEAR(l.last_p[1], 121.0, 1.0);
  if (crossed) {
    EXPECT_GE(min_right, 121.0 - 3.0);
  }
  // The weak wheel needs (121 -> duty) (98.4 / 0.85 + 20) vs 98.4 + 20 counts.
  EXPECT_NEAR(l.cal.duty_q8(1) / 256.0, 9.838 / 0.085 + 20.0, 2.0);
}

// Paper §5, first experiment: the correction of one wheel offset by
// Delta P = 20. Time until |P_left - P_right| <= 1 sustained for 3 s, in
// running (auto-correction) mode: the paper needed 24-62 s; glint's
// target is <= 10 s.
TEST(Calibrator, DeltaP20RecoversWithinTenSeconds) {
  Loop l;
  l.cal.select(l.rec, 4);
  // Offset the right wheel's duty so it runs at P = 141 (121 + 20).
  l.rec.duty_q8[4][1] = uint16_t((1190.476 / 141.0 / kGain + kOffset) * 256.0);
  l.cal.select(l.rec, 4);
  double ok_since = -1, straight_at = -1;
  l.run(20.0, [&](double t, double a, double b) {
    if (straight_at >= 0) return;
    if (std::fabs(a - b) <= 1.0) {
      if (ok_since < 0) ok_since = t;
      if (t - ok_since >= 3.0) straight_at = ok_since;
    } else {
      ok_since = -1;
    }
  });
  std::printf("Delta P = 20: straight after %.2f s\n", straight_at);
  ASSERT_GE(straight_at, 0.0);
  EXPECT_LE(straight_at, 10.0);
}

// Anti-windup: a target the plant cannot reach. A weak motor (0.052 turns/s
// per count instead of 0.1) at full PWM (235 counts above the offset) turns
// at P = 1190.476 / (0.052 x 235) = 97 > 90, so speed 0 (P = 90) saturates
// the duty at full (it starts at the default duty, P = 173: within the
// factor 2 of the target that the calibrator acts on). When the target
// becomes reachable (speed 9, P = 160) the duty leaves the limit at the very
// next updates: no hidden integral has to unwind first.
TEST(Calibrator, AntiWindupAtFullPwm) {
  Loop l;
  l.plant.gain[0] = l.plant.gain[1] = 0.052;  // full duty -> P = 97
  l.cal.select(l.rec, 0);  // P = 90: unreachable
  l.cal.set_mode(Cal::kCalibrate);
  l.run(5.0, [](double, double, double) {});
  EXPECT_EQ(l.cal.duty_q8(0), 255u << 8);
  EXPECT_EQ(l.cal.duty_q8(1), 255u << 8);
  // Now speed 9 (P = 160), starting from the saturated duties.
  l.rec.duty_q8[9][0] = l.rec.duty_q8[9][1] = 255u << 8;
  l.cal.select(l.rec, 9);
  int updates = 0, below = -1;
  l.run(3.0, [&](double, double, double) {
    ++updates;
    if (below < 0 && l.cal.duty_q8(0) < (255u << 8)) below = updates;
  });
  EXPECT_GT(below, 0);
  EXPECT_LE(below, 4);  // one or two periods per wheel
  EXPECT_NEAR(l.last_p[0], 160.0, 1.5);
}

// ---------------------------------------------------------------------------
// Calibration record.

// CRC-16/CCITT-FALSE check value: "123456789" -> 0x29B1.
TEST(CalibrationRecord, CrcCheckValue) {
  const uint8_t s[] = {'1', '2', '3', '4', '5', '6', '7', '8', '9'};
  EXPECT_EQ(glint::crc16_ccitt(s, 9), 0x29B1);
}

CalibrationRecord sample_record() {
  CalibrationRecord r;
  r.set_defaults(kFeedK, kFeedOff);
  for (uint8_t s = 0; s < CalibrationRecord::kSpeeds; ++s) {
    r.duty_q8[s][0] = uint16_t(0x1234 + 517 * s);
    r.duty_q8[s][1] = uint16_t(0xF00D - 311 * s);
  }
  r.manual[0] = 3;
  r.manual[1] = -7;
  // Rotation switch-off times, 1/16 tick: 5224 = 0.274 s at 1190 Hz (a
  // calibrated paper robot's left wheel backwards); one slot not learned.
  r.rot_t_q4[0] = 5224;
  r.rot_t_q4[1] = 0xBEEF;
  r.rot_t_q4[2] = 0;
  r.rot_t_q4[3] = 4755;
  r.flags = CalibrationRecord::kCalibrated;
  return r;
}

// The byte layout is the documented one and round-trips exactly.
TEST(CalibrationRecord, RoundTripAndLayout) {
  const CalibrationRecord r = sample_record();
  uint8_t b[CalibrationRecord::kSize];
  r.encode(b);
  EXPECT_EQ(b[0], 0x67);
  EXPECT_EQ(b[1], 2);
  EXPECT_EQ(b[2], 1);
  EXPECT_EQ(b[3], 10);
  EXPECT_EQ(b[4], 0x34);  // speed 0, left, little-endian
  EXPECT_EQ(b[5], 0x12);
  EXPECT_EQ(b[6], 0x0D);  // speed 0, right
  EXPECT_EQ(b[7], 0xF0);
  EXPECT_EQ(int8_t(b[44]), 3);
  EXPECT_EQ(int8_t(b[45]), -7);
  EXPECT_EQ(b[46], 0x68);  // rotation time [0] = 5224 = 0x1468, little-endian
  EXPECT_EQ(b[47], 0x14);
  EXPECT_EQ(b[48], 0xEF);  // [1] = 0xBEEF
  EXPECT_EQ(b[49], 0xBE);
  EXPECT_EQ(b[50], 0x00);  // [2] not learned
  EXPECT_EQ(b[51], 0x00);
  const uint16_t crc = glint::crc16_ccitt(b, 54);
  EXPECT_EQ(b[54], uint8_t(crc));
  EXPECT_EQ(b[55], uint8_t(crc >> 8));
  CalibrationRecord q;
  ASSERT_TRUE(q.decode(b, kFeedK, kFeedOff));
  EXPECT_EQ(q.flags, r.flags);
  for (int s = 0; s < 10; ++s)
    for (int w = 0; w < 2; ++w) EXPECT_EQ(q.duty_q8[s][w], r.duty_q8[s][w]);
  EXPECT_EQ(q.manual[0], 3);
  EXPECT_EQ(q.manual[1], -7);
  for (int i = 0; i < 4; ++i) EXPECT_EQ(q.rot_t_q4[i], r.rot_t_q4[i]) << i;
}

// A version-1 record (before the rotation times) is still read: duties
// and manual corrections as stored, no rotation times; the 8 bytes after
// its 48 are not looked at. What a robot calibrated by the older firmware
// keeps after the update.
TEST(CalibrationRecord, AVersionOneRecordKeepsItsDuties) {
  const CalibrationRecord r = sample_record();
  uint8_t b[CalibrationRecord::kSize];
  glint_test::encode_record_v1(r, b);
  for (int i = 48; i < CalibrationRecord::kSize; ++i) b[i] = 0xA5;  // whatever the EEPROM held there
  CalibrationRecord q;
  ASSERT_TRUE(q.decode(b, kFeedK, kFeedOff));
  EXPECT_EQ(q.flags, CalibrationRecord::kCalibrated);
  for (int s = 0; s < 10; ++s)
    for (int w = 0; w < 2; ++w) EXPECT_EQ(q.duty_q8[s][w], r.duty_q8[s][w]);
  EXPECT_EQ(q.manual[1], -7);
  for (int i = 0; i < 4; ++i) EXPECT_EQ(q.rot_t_q4[i], 0) << i;
  // encode() writes version 2 again.
  uint8_t c[CalibrationRecord::kSize];
  q.encode(c);
  EXPECT_EQ(c[1], 2);
}

// Every single flipped bit of the 56 bytes (448 cases) is detected: the
// record is not used, the defaults are, and the flag says so. (CRC-16
// detects all single-bit errors; magic/version/count are checked too. A
// flip in the version byte cannot make 2 into 1: two bits differ.) The
// same for a version-1 record's 48 bytes (384 cases).
TEST(CalibrationRecord, EverySingleBitFlipIsDetected) {
  const CalibrationRecord r = sample_record();
  uint8_t v2[CalibrationRecord::kSize], v1[CalibrationRecord::kSize] = {};
  r.encode(v2);
  glint_test::encode_record_v1(r, v1);
  CalibrationRecord defaults;
  defaults.set_defaults(kFeedK, kFeedOff);
  const struct {
    const uint8_t* good;
    int bytes;
  } layouts[] = {{v2, CalibrationRecord::kSize}, {v1, CalibrationRecord::kSizeV1}};
  for (const auto& l : layouts) {
    for (int bit = 0; bit < l.bytes * 8; ++bit) {
      uint8_t b[CalibrationRecord::kSize];
      for (int i = 0; i < CalibrationRecord::kSize; ++i) b[i] = l.good[i];
      b[bit / 8] ^= uint8_t(1u << (bit % 8));
      CalibrationRecord q;
      EXPECT_FALSE(q.decode(b, kFeedK, kFeedOff)) << l.bytes << " bytes, bit " << bit;
      EXPECT_EQ(q.flags, CalibrationRecord::kDefaulted);
      for (int s = 0; s < 10; ++s) EXPECT_EQ(q.duty_q8[s][0], defaults.duty_q8[s][0]);
      EXPECT_EQ(q.manual[0], 0);
      EXPECT_EQ(q.rot_t_q4[0], 0);
    }
  }
}

}  // namespace

namespace {

// A period more than twice the target (or under half) is a pipeline still
// acquiring the level after a start, not a control error: at speed 4
// (T = 121) a reported 290 or 55 leaves the duty alone; 140 moves it up.
TEST(Calibrator, IgnoresPeriodsOffByMoreThanTwice) {
  CalibrationRecord rec;
  rec.set_defaults(kFeedK, kFeedOff);
  Cal cal;
  cal.init(rec);
  cal.select(rec, 4);
  cal.set_mode(Cal::kCalibrate);
  const uint16_t d0 = cal.duty_q8(0);
  cal.on_period(0, 290 * 16);
  cal.on_period(0, 55 * 16);
  EXPECT_EQ(cal.duty_q8(0), d0);
  cal.on_period(0, 140 * 16);
  EXPECT_GT(cal.duty_q8(0), d0);
}

}  // namespace
