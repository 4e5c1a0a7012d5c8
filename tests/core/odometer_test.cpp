// Odometer: goneDistance in du = 1/50 mm (20 um), anchored to credited
// periods, interpolated at S/n per sample in between (paper eq. 6-8).
//
// The paper robot's step: D = 11.5 mm, S = pi*D = 36.1283 mm = 1806.4158 du.
// perimeter_q8_from_diameter_um(11500) = round(11500 x 355/113 x 256 / 20)
// = 462442 du/256 = 1806.4141 du (pi ~ 355/113 and the 1/256 rounding: the
// step is 1.7e-3 du = 35 nm short of the true perimeter, 1e-6).
#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>

#include "glint/odometer.hpp"
#include "glint/params.hpp"

namespace glint {
namespace {

constexpr uint32_t kStepQ8 = 462442;           // du x 256 per wheel turn
constexpr uint16_t kStepDu = kStepQ8 >> 8;     // 1806 du
constexpr uint32_t kToothQ8 = (kStepQ8 + 6) / 12;  // 38537: 150.535 du = 3.0107 mm (eq. 1)

TEST(Odometer, PaperRobotStep) {
  EXPECT_EQ(perimeter_q8_from_diameter_um(11500), kStepQ8);
  EXPECT_EQ(default_params(Mode::Wheel).step_q8, kStepQ8);
  EXPECT_EQ(default_params(Mode::Tooth).step_q8, kToothQ8);
  // 36.128 mm within 1e-5 of pi x 11.5 mm.
  EXPECT_NEAR(kStepQ8 / 256.0 * kDistanceUnitUm / 1000.0, 3.14159265358979 * 11.5, 36.128 * 1e-5);
}

// The anchor carries the 1/256-du fraction, so no rounding accumulates:
// 1000 turns of 462442/256 du are 462442000/256 = 1806414.0625 du, i.e.
// anchor 1806414 du (36.128 m) and a carry of 0.0625 x 256 = 16. 256 turns
// are exactly 462442 du (9.249 m), carry 0. Crediting k at once is the same
// as k single credits.
TEST(Odometer, CreditArithmeticCarriesTheFraction) {
  Odometer o;
  o.init();
  for (int i = 0; i < 1000; ++i) o.credit(1, kStepQ8, uint16_t(i * 130));
  EXPECT_EQ(o.anchor, 1806414u);
  EXPECT_EQ(o.frac, 16);

  Odometer a;
  a.init();
  for (int i = 0; i < 256; ++i) a.credit(1, kStepQ8, 0);
  EXPECT_EQ(a.anchor, 462442u);
  EXPECT_EQ(a.frac, 0);

  Odometer b, c;
  b.init();
  c.init();
  for (int i = 0; i < 100; ++i) {
    b.credit(3, kStepQ8, 0);
    for (int j = 0; j < 3; ++j) c.credit(1, kStepQ8, 0);
  }
  EXPECT_EQ(b.anchor, c.anchor);
  EXPECT_EQ(b.frac, c.frac);
  EXPECT_EQ(b.anchor, uint32_t(300ull * kStepQ8 >> 8));  // 5419242 du
}

// Tooth mode credits a twelfth of a turn: 12000 teeth of 38537/256 du =
// 462444000/256 = 1806421.875 du (carry 224): 1000 turns, 7.5 du (0.15 mm)
// more than in wheel mode (the tooth step is rounded up by 2/256 du x 12).
TEST(Odometer, ToothCredits) {
  Odometer o;
  o.init();
  for (int i = 0; i < 12000; ++i) o.credit(1, kToothQ8, 0);
  EXPECT_EQ(o.anchor, 1806421u);
  EXPECT_EQ(o.frac, 224);
}

// goneDistance cannot wrap within a day: at the fastest accepted period
// (min_period = 50 samples per turn, 860 mm/s) a day is 1190.476 x 86400 / 50
// = 2057142 turns = 3716034750 du (74.3 km) < 2^32 du (85.9 km).
TEST(Odometer, ADayAtTheFastestSpeedDoesNotWrap) {
  Odometer o;
  o.init();
  const uint32_t turns = 2057142;
  for (uint32_t i = 0; i < turns; ++i) o.credit(1, kStepQ8, 0);
  const uint64_t exact = uint64_t(turns) * kStepQ8;
  EXPECT_EQ(o.anchor, uint32_t(exact >> 8));
  EXPECT_EQ(o.frac, uint8_t(exact & 255));
  EXPECT_GT(o.anchor, 3700000000u);  // and it did not wrap
}

/// An odometer at rate `n` samples per turn, with one credit at clock t0.
Odometer running(uint16_t n, uint16_t t0, uint32_t credits = 10) {
  Odometer o;
  o.init();
  o.set_rate(n, kStepQ8, uint16_t(t0 - 1));
  o.credit(uint8_t(credits), kStepQ8, t0);
  return o;
}

// Between credits the distance grows by S/n per sample (paper eq. 7: at
// P = 130, 1806/130 = 13.9 du = 0.278 mm per sample) and never by more than
// one step S: a wheel that stops or slows is over-counted by at most a
// turn, and the next credit absorbs it.
TEST(Odometer, InterpolationNeverExceedsOneStep) {
  for (uint16_t n : {uint16_t(50), uint16_t(90), uint16_t(130), uint16_t(160), uint16_t(400)}) {
    const uint16_t t0 = 1000;
    const Odometer o = running(n, t0);
    const uint32_t base = o.anchor;
    for (uint32_t dt = 0; dt < 3000; ++dt) {
      const uint16_t t = uint16_t(t0 + dt);
      const uint32_t d = o.distance(t, kStepDu, true);
      ASSERT_LE(d - base, kStepDu) << "n " << n << " dt " << dt;
      ASSERT_GE(d, base);
      if (dt < n) {
        EXPECT_NEAR(double(d - base), double(dt) * kStepDu / n, 1.0) << "n " << n << " dt " << dt;
      } else {
        EXPECT_EQ(d - base, kStepDu) << "n " << n << " dt " << dt;
      }
    }
  }
}

// Through a stop longer than the 16-bit sample clock's period (65536 samples
// = 55 s): the interpolation stays saturated at one step as long as hold()
// runs at least every 32768 samples (the channel calls it every 128-sample
// block), and the distance neither drops nor grows.
TEST(Odometer, HoldKeepsSaturationAcrossClockWrap) {
  const uint16_t t0 = 60000;
  Odometer o = running(130, t0);
  const uint32_t full = o.anchor + kStepDu;
  for (uint32_t dt = 1; dt <= 200000; ++dt) {
    const uint16_t t = uint16_t(t0 + dt);
    if ((t & 127) == 0) o.hold(t);
    if (dt >= 130) {
      ASSERT_EQ(o.distance(t, kStepDu, true), full) << "dt " << dt;
    }
  }
}

// distance() is monotone over a drive as the channel calls the odometer: per
// turn one credit at the falling crossing (interpolation starts anew), a new
// rate on the sample after it, the rising half seen mid-turn; turns from 50
// to 400 samples, speeding up and slowing down, periods that come early (the
// interpolation had not reached the step) and late (saturated), and double
// periods credited as 2.
TEST(Odometer, DistanceIsMonotoneOverADrive) {
  Odometer o;
  o.init();
  uint16_t t = 0;
  uint32_t last = 0;
  uint32_t x = 1;
  uint16_t rate = 130;
  bool second_half = false;
  uint32_t credits = 0;
  for (int turn = 0; turn < 3000; ++turn) {
    x = x * 1664525u + 1013904223u;
    const uint16_t len = uint16_t(50 + (x >> 8) % 351);  // this turn: 50..400 samples
    const uint8_t k = ((x >> 4) & 15) == 0 ? 2 : 1;     // 1 in 16 is a double
    for (uint16_t i = 1; i <= len * k; ++i) {
      ++t;
      if (i == 1 && turn > 0) o.set_rate(rate, kStepQ8, t);  // the sample after the credit
      if (i == len / 2) second_half = true;
      const uint32_t d = o.distance(t, kStepDu, second_half);
      ASSERT_GE(d, last) << "turn " << turn << " sample " << i;
      last = d;
    }
    ++t;
    o.credit(k, kStepQ8, t);
    credits += k;
    second_half = false;
    rate = len;
    const uint32_t d = o.distance(t, kStepDu, second_half);
    ASSERT_GE(d, last) << "credit after turn " << turn;
    last = d;
  }
  EXPECT_EQ(o.anchor, uint32_t(uint64_t(credits) * kStepQ8 >> 8));
}

}  // namespace
}  // namespace glint
