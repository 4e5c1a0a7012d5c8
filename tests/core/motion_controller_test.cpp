// Motion controller: move(mm), rotate(deg), stop on goneDistance, slow start,
// learned coast, stall — on a tiny plant.
//
// The plant: each wheel's speed (mm/s) follows 300 mm/s x duty-factor with a
// 40 ms lag while on, and coasts down with a 25 ms time constant when off
// (so a wheel at 300 mm/s runs on ~7.5 mm = 375 du after power-off). goneDistance
// is the integral of |speed| in du (1/50 mm), as the odometer reports it.
#include <gtest/gtest.h>

#include <cmath>
#include <algorithm>
#include <cstdio>

#include "glint/motion_controller.hpp"

namespace {

typedef glint::MotionController<> Mot;
constexpr double kTickS = 1.0 / 1190.0;

struct Plant {
  double v[2] = {0, 0};      // mm/s, signed
  double gone_du[2] = {0, 0};
  bool blocked[2] = {false, false};
  void step(const Mot& m) {
    for (int w = 0; w < 2; ++w) {
      const double tau = m.on(uint8_t(w)) ? 0.040 : 0.025;
      const double target = m.on(uint8_t(w)) ? 300.0 * m.dir(uint8_t(w)) * m.ramp_q8() / 256.0 : 0.0;
      v[w] += (target - v[w]) * (kTickS / tau);
      if (blocked[w]) v[w] = 0;
      gone_du[w] += std::fabs(v[w]) * kTickS * 50.0;
    }
  }
  uint32_t gone(int w) const { return uint32_t(gone_du[w]); }
  // The period the channel would report: 1190 samples/s x 36.128 mm / v,
  // in 1/16 sample (0 while the wheel stands still).
  uint16_t period_q4(int w) const {
    const double v = std::fabs(this->v[w]);
    return v < 20.0 ? uint16_t(0) : uint16_t(std::min(32000.0, 16.0 * 1190.0 * 36.128 / v));
  }
};

// Runs until the command is over and the wheels rest (or `max_s`).
void run(Mot& m, Plant& p, double max_s, bool stall_l = false) {
  for (int i = 0; i < int(max_s / kTickS); ++i) {
    p.step(m);
    m.tick(p.gone(0), p.gone(1), stall_l && p.blocked[0], false, 0, p.period_q4(0), p.period_q4(1));
    if (!m.busy() && std::fabs(p.v[0]) < 1e-3 && std::fabs(p.v[1]) < 1e-3 && i > 10) {
      // Let the controller see the rest (coast learning).
      for (int k = 0; k < 300; ++k) m.tick(p.gone(0), p.gone(1), false, false, 0, 0, 0);
      return;
    }
  }
}

// move(180) = 9000 du per wheel. The first move stops the wheels at 9000 du
// and overshoots by the coast (~375 du = 7.5 mm: 4 %); the controller
// measures that coast (as coast x period at switch-off: at 300 mm/s the
// period is 1190 x 36.128 / 300 = 143 samples), and from the second move on
// each wheel ends within 1 % (90 du) of 180 mm.
TEST(MotionController, Move180LearnsCoastAndStopsWithinOnePercent) {
  Mot m;
  m.init();
  Plant p;
  double first_err = 0, last_err = 0;
  for (int k = 0; k < 5; ++k) {
    const double g0 = p.gone_du[0];
    m.move(180, p.gone(0), p.gone(1));
    EXPECT_EQ(m.target_du(), 9000u);
    run(m, p, 5.0);
    EXPECT_EQ(m.state(), Mot::kDone);
    const double err = (p.gone_du[0] - g0) - 9000.0;
    std::printf("move %d: overshoot %.0f du (%.2f %%)\n", k, err, err / 90.0);
    if (k == 0) first_err = err;
    if (k >= 1) {
      EXPECT_LE(std::fabs(err), 90.0) << "move " << k;
    }
    last_err = err;
  }
  EXPECT_GT(first_err, 200.0);  // the coast really exists in the plant
  EXPECT_LE(std::fabs(last_err), 90.0);
}

// rotate(90): each wheel travels an arc of 90/360 x pi x 28.4 mm = 22.31 mm
// = 1115 du (the rotation's effective wheel base, MotionConfig::kRotBaseDu:
// the geometric 27 mm over the body's scrub while turning in place), left
// backward and right forward (counter-clockwise).
TEST(MotionController, Rotate90ArcsAndDirections) {
  Mot m;
  m.init();
  m.rotate(90, 0, 0);
  EXPECT_EQ(m.target_du(), 1115u);
  EXPECT_EQ(m.dir(0), -1);
  EXPECT_EQ(m.dir(1), 1);
  m.rotate(-45, 0, 0);
  EXPECT_EQ(m.target_du(), 558u);
  EXPECT_EQ(m.dir(0), 1);
  EXPECT_EQ(m.dir(1), -1);
}

// Slow start (paper §4.1): the duty factor starts at 144/256 = 56 % and
// reaches full after 0.25 s (297 ticks); it never jumps.
TEST(MotionController, SlowStartRamp) {
  Mot m;
  m.init();
  m.move(100, 0, 0);
  EXPECT_EQ(m.ramp_q8(), 144u);
  uint16_t prev = m.ramp_q8();
  for (int i = 0; i < 297; ++i) {
    m.tick(0, 0, false, false);
    EXPECT_GE(m.ramp_q8(), prev);
    EXPECT_LE(m.ramp_q8() - prev, 1u);
    prev = m.ramp_q8();
  }
  EXPECT_EQ(m.ramp_q8(), 256u);
}

// A wheel that blocks during the move (the channel reports the stall) ends
// the move at once: both wheels off, state stalled.
TEST(MotionController, StallEndsTheMove) {
  Mot m;
  m.init();
  Plant p;
  m.move(300, 0, 0);
  for (int i = 0; i < 600; ++i) {
    p.step(m);
    m.tick(p.gone(0), p.gone(1), false, false);
  }
  ASSERT_TRUE(m.busy());
  p.blocked[0] = true;
  m.tick(p.gone(0), p.gone(1), true, false);
  EXPECT_EQ(m.state(), Mot::kStalled);
  EXPECT_FALSE(m.on(0));
  EXPECT_FALSE(m.on(1));
}

// Heading trim: the left wheel 100 du (2 mm) ahead gives a trim of
// 100 x 32 / 256 = 12 q4 (0.75 samples): the left target period lengthens.
TEST(MotionController, HeadingTrimFollowsDistanceDifference) {
  Mot m;
  m.init();
  m.move(500, 0, 0);
  m.tick(1100, 1000, false, false);
  EXPECT_EQ(m.trim_q4(), 12);
  m.tick(1000, 3000, false, false);
  EXPECT_EQ(m.trim_q4(), -128);  // clamped: 8 samples
}

// With the inertial reference, rotate ends on the heading: after 90.00
// degrees (9000 cdeg) both wheels stop even though the arcs are not done.
TEST(MotionController, RotateEndsOnInertialHeading) {
  Mot m;
  m.init();
  m.rotate(90, 0, 0, true, 500);
  m.tick(500, 500, false, false, 500 + 8999);
  EXPECT_TRUE(m.busy());
  m.tick(600, 600, false, false, 500 + 9000);
  EXPECT_EQ(m.state(), Mot::kDone);
}

// Rotation on the inertial reference, on a yaw plant: the body's rate
// follows 600 °/s x the ramp with a 40 ms lag while driven, and after
// switch-off decays as exp(-t / tau) (the brake against the body's yaw
// momentum), so it turns on by rate_off x tau. The controller switches off
// early by rate x its coast time: the prior 0.1 s before any rotation, then
// the learned one.
struct YawPlant {
  double rate = 0, heading = 0;  // °/s, °
  double tau;                    // coast time constant, s
  explicit YawPlant(double t) : tau(t) {}
  int32_t cdeg() const { return int32_t(std::lround(heading * 100.0)); }
  void step(const Mot& m) {
    const bool on = m.busy() && m.on(0);
    if (on) rate += (600.0 * m.ramp_q8() / 256.0 - rate) * (kTickS / 0.040);
    else rate -= rate * (kTickS / tau);
    heading += rate * kTickS;
  }
};

double rotate_on_heading(Mot& m, YawPlant& y) {
  const double h0 = y.heading;
  m.rotate(90, 0, 0, true, y.cdeg());
  for (int k = 0; k < 1190 * 2; ++k) {  // 2 s: done, at rest, coast learned
    y.step(m);
    m.tick(0, 0, false, false, y.cdeg());
  }
  return y.heading - h0;
}

// With the plant's coast time equal to the prior (kCoastTauQ4: 0.065 s)
// the first rotation lands within 2° of 90° (the rate is read over 13 ms,
// so it lags the true rate a little: printed). With a coast time of 0.1 s
// the first rotation switches off too late: it predicts rate x 0.065 s of
// coast and gets 0.1 s worth, so it overshoots (above 92°); from the
// second on it uses the learned 0.1 s: within 2° (printed).
TEST(MotionController, GyroRotationPredictsTheCoastFromTheYawRate) {
  const double prior_s = glint::MotionConfig<>::kCoastTauQ4 / 16.0 / 1190.0;
  {
    Mot m;
    m.init();
    YawPlant y(prior_s);
    const double a = rotate_on_heading(m, y);
    std::printf("tau %.3f s (the prior): first rotation %.2f°\n", prior_s, a);
    EXPECT_NEAR(a, 90.0, 2.0);
  }
  Mot m;
  m.init();
  YawPlant y(0.100);
  const double first = rotate_on_heading(m, y);
  const double second = rotate_on_heading(m, y);
  const double third = rotate_on_heading(m, y);
  std::printf("tau 0.1 s: rotations %.2f°, %.2f°, %.2f°\n", first, second, third);
  EXPECT_GT(first, 92.0);
  EXPECT_NEAR(second, 90.0, 2.0);
  EXPECT_NEAR(third, 90.0, 2.0);
}

// A rotation on the wheels alone, on the plant: each wheel an arc of
// 90 x 3172 / 256 = 1115 du (22.3 mm, the effective base) at the constant rotation duty
// (kRotateQ8 = 128: 150 mm/s, reached with the 40 ms lag), coasting
// 150 mm/s x 25 ms = 3.75 mm (188 du) after switch-off. The distance fed
// is the plant's (as the phase would report it, without its error; no
// period: a rotation has none). The first rotation each way stops on the
// distance minus the prior coast (285 du): 97 du more than the coast it
// gets, so it falls short by about that. From then on the switch-off time
// is learned from the arc at rest; by the fifth rotation each way every
// wheel ends within 20 du (0.4 mm, 2 %) of the target (measured: printed).
TEST(MotionController, RotationLearnsItsSwitchOffTime) {
  Mot m;
  m.init();
  Plant p;
  double first = 0, last_err[2] = {0, 0};
  for (int k = 0; k < 10; ++k) {
    const uint32_t g0[2] = {p.gone(0), p.gone(1)};
    m.rotate(k % 2 == 0 ? 90 : -90, g0[0], g0[1]);
    for (int i = 0; i < 1190 && (m.busy() || std::fabs(p.v[0]) + std::fabs(p.v[1]) > 1e-3 || i < 10); ++i) {
      p.step(m);
      m.tick(p.gone(0), p.gone(1), false, false, 0, 0, 0);
    }
    for (int i = 0; i < 300; ++i) m.tick(p.gone(0), p.gone(1), false, false, 0, 0, 0);  // at rest: learn
    const double arc[2] = {double(p.gone(0) - g0[0]), double(p.gone(1) - g0[1])};
    std::printf("rotation %d: arcs %.0f %.0f du (target %u)\n", k, arc[0], arc[1], m.target_du());
    if (k == 0) first = arc[0];
    if (k >= 8)
      for (int w = 0; w < 2; ++w) last_err[w] = std::max(last_err[w], std::fabs(arc[w] - m.target_du()));
  }
  EXPECT_NEAR(first, 1115.0 + (188.0 - 285.0), 40.0);
  EXPECT_LE(last_err[0], 20.0);
  EXPECT_LE(last_err[1], 20.0);
}

}  // namespace

// A command that reverses a wheel while the last command's wheels still
// coast must wait for their rest (MotionController::must_settle / hold; the
// closed-loop reason is in tests/sim/motion_closed_loop_test.cpp,
// ReversalsCommandedOnDoneWaitForTheRest). On the plant a wheel switched off
// at 300 mm/s coasts down with a 25 ms time constant: its goneDistance
// moves by less than one du per tick after ln(300 / 0.84) x 25 ms = 147 ms
// (0.84 mm/s x 1/1190 s x 50 = 0.035 du per tick, and the whole rest of
// the coast, v x tau x 50 du, is then below 1 du), and the rest is learned
// kRestTicks = 238 ticks (0.2 s) later: the hold ends about 0.35 s after
// kDone, well inside kHoldMaxTicks (1.5 s). Meanwhile the controller
// reports kBusy with both wheels off.
TEST(MotionController, AReversalWaitsForTheRestOfTheLastCommand) {
  Mot m;
  m.init();
  Plant p;
  m.move(180, p.gone(0), p.gone(1));
  int i = 0;
  for (; i < 5000 && m.busy(); ++i) {
    p.step(m);
    m.tick(p.gone(0), p.gone(1), false, false, 0, p.period_q4(0), p.period_q4(1));
  }
  ASSERT_EQ(m.state(), Mot::kDone);
  EXPECT_GT(std::fabs(p.v[0]), 250.0);  // kDone at switch-off: the wheels still run
  // The same way needs no wait; either wheel reversed does.
  EXPECT_FALSE(m.must_settle(1, 1));
  EXPECT_TRUE(m.must_settle(-1, -1));
  EXPECT_TRUE(m.must_settle(-1, 1));
  EXPECT_TRUE(m.must_settle(1, -1));
  m.hold();
  EXPECT_TRUE(m.held());
  EXPECT_TRUE(m.busy());
  EXPECT_EQ(m.state(), Mot::kBusy);
  int ticks = 0;
  for (; ticks < 3000 && !m.hold_over(); ++ticks) {
    p.step(m);
    EXPECT_FALSE(m.on(0));
    EXPECT_FALSE(m.on(1));
    m.tick(p.gone(0), p.gone(1), false, false, 0, p.period_q4(0), p.period_q4(1));
  }
  const double t = ticks * kTickS;
  std::printf("hold over %.3f s after kDone; the wheels at %.3f / %.3f mm/s\n", t, p.v[0], p.v[1]);
  EXPECT_GE(t, 0.147 + 0.2 - 0.02);
  EXPECT_LE(t, 0.147 + 0.2 + 0.05);
  EXPECT_LT(std::fabs(p.v[0]), 1.0);
  // At rest with the rest learned, a reversal needs no wait any more; the
  // held command starts like any other (the caller issues it) and ends the hold.
  EXPECT_FALSE(m.must_settle(-1, -1));
  m.move(-180, p.gone(0), p.gone(1));
  EXPECT_FALSE(m.held());
  EXPECT_TRUE(m.on(0) && m.on(1));
  EXPECT_EQ(m.dir(0), -1);
  // A reversal while a command runs: hold() stops it at once.
  for (int k = 0; k < 600; ++k) {
    p.step(m);
    m.tick(p.gone(0), p.gone(1), false, false, 0, p.period_q4(0), p.period_q4(1));
  }
  ASSERT_TRUE(m.busy() && m.on(0));
  EXPECT_TRUE(m.must_settle(1, 1));
  m.hold();
  EXPECT_FALSE(m.on(0));
  EXPECT_FALSE(m.on(1));
  EXPECT_EQ(m.state(), Mot::kBusy);
  // stop() cancels a hold: done, nothing pending.
  m.stop();
  EXPECT_FALSE(m.held());
  EXPECT_EQ(m.state(), Mot::kDone);
  EXPECT_FALSE(m.busy());
  // A coast that never settles (the readings keep moving) holds the
  // command at most kHoldMaxTicks.
  m.hold();
  uint32_t g = p.gone(0) + p.gone(1);  // (ahead of both starts)
  for (ticks = 0; ticks < 3000 && !m.hold_over(); ++ticks) {
    g += 3;
    m.tick(g, g, false, false);
  }
  EXPECT_EQ(ticks, int(glint::MotionConfig<>::kHoldMaxTicks));
}

// The spin-up table rot_time_for() bisects over: 1 - e^-x at x = k / 4,
// x 256, rounded and capped at 255 (the motor's speed after a dead time,
// in units of its final speed; x = t / tau, tau = 0.10 s).
TEST(MotionController, SpinUpTableIsOneMinusExp) {
  for (int k = 0; k < 25; ++k) {
    const double want = std::min(255.0, std::round((1.0 - std::exp(-k / 4.0)) * 256.0));
    EXPECT_EQ(int(glint::kSpinUpQ8[k]), int(want)) << "k " << k;
  }
}
