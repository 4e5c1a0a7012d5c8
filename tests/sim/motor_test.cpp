// The motor model (sim/src/motor.cpp, drive.cpp) against the paper's numbers:
// samples per wheel turn at its speeds (§2), the calibrated speed range (§4),
// warming (§4), a blocked wheel (§3.2), the electrical step and the coasting
// measurement phase (Fig. 3), hand-assembly spread and glue (§4.1).
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <vector>

#include "drive_helpers.hpp"

namespace glint {
namespace sim {
namespace {

using namespace test;

// Samples per turn of the wheel that the odometer sees at a steady rim speed
// v: one turn is 36.128 mm, one sample of this wheel every 1/1190.476 s.
double samples_per_turn(double v) { return kPerimeterM / v * kSampleHz; }

// Duty for a steady P samples per turn: P <-> v = 36.128 mm x 1190.476 / P.
double duty_for_period(const Drive::Params& p, double period) {
  return duty_for_speed(p, kPerimeterM * kSampleHz / period);
}

TEST(Motor, SamplesPerTurnAtThePaperSpeeds) {
  // Paper §2: n = 70 ... 170 samples per turn "points to a velocity between
  // 614 mm/s and 252 mm/s": 36.128 mm x 1190.476 Hz / 70 = 614.4 mm/s and
  // / 170 = 253.0 mm/s (the paper rounds the latter down). Find the PWM that
  // gives P = 70 and P = 170 under the phase scheme, then measure the robot
  // as the odometer would: count this wheel's samples (every other cycle)
  // over 10 true turns, and the ground speed of the body.
  const Drive::Params p = nominal_params();
  for (const double period : {70.0, 170.0}) {
    const double duty = duty_for_period(p, period);
    Drive d;
    d.init(p, Pose{}, 1, 0);
    const Arena a = open_floor();
    run(d, duty, duty, cycles_for(1.5), a);  // settle (start transient, no slip below 400 mm/s)
    const double a0 = d.wheel_angle(0), g0 = d.ground_travel(0);
    long cycles = 0;
    while (d.wheel_angle(0) - a0 < 10 * 2 * M_PI) {
      run(d, duty, duty, 1, a);
      ++cycles;
    }
    const double samples = cycles / 2.0;  // this wheel is sampled every other cycle
    const double measured_p = samples / ((d.wheel_angle(0) - a0) / (2 * M_PI));
    const double ground_mm_s = (d.ground_travel(0) - g0) / (cycles * kCycleS) * 1000.0;
    std::printf("  [motor] P = %.0f: duty %.3f, measured %.2f samples/turn, ground %.1f mm/s (36.128 x 1190.476 / P = %.1f)\n",
                period, duty, measured_p, ground_mm_s, 36.128 * 1190.476 / period);
    EXPECT_NEAR(measured_p, period, 0.05 * 2) << "duty " << duty;
    EXPECT_NEAR(ground_mm_s, 36.128 * 1190.476 / period, 0.005 * 36.128 * 1190.476 / period)
        << "P = " << period << " must be " << 36.128 * 1190.476 / period << " mm/s";
    // Sane duties: the fastest needs a high duty, the slowest a low one, both
    // well inside (0, 1).
    if (period == 70.0) {
      EXPECT_GT(duty, 0.75);
      EXPECT_LT(duty, 0.95);
    } else {
      EXPECT_GT(duty, 0.25);
      EXPECT_LT(duty, 0.45);
    }
  }
}

TEST(Motor, CalibratedSpeedRangeAtComfortableDuties) {
  // Paper §4: 10 calibrated speeds P = 90 ... 160 (478 ... 269 mm/s). The
  // calibrator needs room above and below: the cold nominal motor reaches
  // P = 160 at duty 0.35-0.45 and P = 90 at 0.65-0.75 (physics.toml: v ~
  // 0.80 m/s x (d - 0.085)).
  const Drive::Params p = nominal_params();
  const double d160 = duty_for_period(p, 160.0), d90 = duty_for_period(p, 90.0);
  std::printf("  [motor] cold nominal: P = 160 at duty %.3f, P = 90 at duty %.3f, P = 70 at duty %.3f\n", d160, d90,
              duty_for_period(p, 70.0));
  EXPECT_GT(d160, 0.35);
  EXPECT_LT(d160, 0.45);
  EXPECT_GT(d90, 0.65);
  EXPECT_LT(d90, 0.75);
  // The fastest, P = 70, is reachable cold and warm: even the slowest robot
  // of the spread (3 sigma more viscous friction) gets there below full duty.
  Drive::Params slow = p;
  for (auto& m : slow.motor) m.viscous_nms *= 1.0 + 3 * physics_defaults().motor_spread.friction_rel;
  EXPECT_GT(samples_per_turn(steady_speed(slow, 1.0)), 0.0);
  EXPECT_LT(samples_per_turn(steady_speed(slow, 1.0)), 70.0);
}

TEST(Motor, WarmingRaisesTheSpeedByTheDrawnGainWithinThreeMinutes) {
  // Paper §4: "within the first two to three minutes of motion their rotation
  // frequency increases, sometimes by as much as 10-20 %", per robot. Draw
  // warm_gain as the profiles do (uniform in [0.10, 0.20]), drive 3 minutes
  // at a fixed PWM and compare with the same robot that does not warm (the
  // only difference: warm_gain = 0). The warmth follows 1 - exp(-t / 50 s):
  // 91 % at 2 min, 95 % at 2.5 min, 97 % at 3 min, and the speed rise follows
  // it (slightly below proportional: the gain acts through 1/(1 + s alpha)).
  const MotorSpread& sp = physics_defaults().motor_spread;
  Rng rng(7, 0, Stream::RobotDraw);
  const Arena a = open_floor();
  for (int draw = 0; draw < 3; ++draw) {
    const double gain = rng.uniform(sp.warm_gain_min, sp.warm_gain_max);
    Drive::Params pw = nominal_params(), pc = nominal_params();
    pw.motor[0].warm_gain = pw.motor[1].warm_gain = gain;
    Drive warm, cold;
    warm.init(pw, Pose{}, 1, 0);
    cold.init(pc, Pose{}, 1, 0);
    const double duty = 0.55;
    double rise_at[4] = {0, 0, 0, 0};  // at 60, 120, 150, 180 s
    const double at[4] = {60, 120, 150, 180};
    double t = 0;
    for (int k = 0; k < 4; ++k) {
      run(warm, duty, duty, cycles_for(at[k] - 1 - t), a);
      run(cold, duty, duty, cycles_for(at[k] - 1 - t), a);
      const double w0 = warm.wheel_angle(0), c0 = cold.wheel_angle(0);
      run(warm, duty, duty, cycles_for(1), a);  // the speed over the last second
      run(cold, duty, duty, cycles_for(1), a);
      rise_at[k] = (warm.wheel_angle(0) - w0) / (cold.wheel_angle(0) - c0) - 1.0;
      t = at[k];
    }
    std::printf("  [motor] warm_gain %.3f: speed rise %.1f %% at 1 min, %.1f %% at 2 min, %.1f %% at 2.5 min, %.1f %% at 3 min\n",
                gain, 100 * rise_at[0], 100 * rise_at[1], 100 * rise_at[2], 100 * rise_at[3]);
    EXPECT_NEAR(warm.running_time_s(0), 180.0, 0.01);
    EXPECT_GT(rise_at[3], 0.95 * gain) << "gain " << gain;
    EXPECT_LT(rise_at[3], 1.0 * gain) << "gain " << gain;
    EXPECT_GE(rise_at[3], 0.095);  // 10-20 % (the lowest draw at 97 % warmth)
    EXPECT_LE(rise_at[3], 0.20);
    EXPECT_GT(rise_at[1], 0.80 * gain) << "most of it within 2 minutes";
    EXPECT_GT(rise_at[2], 0.85 * gain);
    EXPECT_LT(rise_at[0], 0.80 * gain) << "not instantaneous: 63 % warmth at 1 min";
  }
}

TEST(Motor, CoolsWhileStopped) {
  // A warm motor cools with cool_tau_s = 300 s while not driven: after 3 min
  // of driving (warmth 1 - e^-3.6 = 0.973) and 5 min stopped, e^-1 of it.
  Drive::Params p = nominal_params();
  p.motor[0].warm_gain = p.motor[1].warm_gain = 0.15;
  Drive d;
  d.init(p, Pose{}, 1, 0);
  const Arena a = open_floor();
  run(d, 0.5, 0.5, cycles_for(180), a);
  const double w = d.warmth(0);
  EXPECT_NEAR(w, 1.0 - std::exp(-180.0 / 50.0), 0.002);
  run(d, 0.0, 0.0, cycles_for(300), a, false);
  EXPECT_NEAR(d.warmth(0), w * std::exp(-1.0), 0.002);
  EXPECT_NEAR(d.running_time_s(0), 180.0, 0.01) << "the warming clock counts driven time only";
}

TEST(Motor, BlockedWheelStallsAtTheStallCurrent) {
  // A held wheel (scenario "blocked", paper §3.2 / Fig. 8): it does not
  // turn, the motor is still driven and draws the stall current
  // i = d V / (R + R_supply) = 0.6 x 3.7 / 140 = 15.86 mA at the end of each
  // motion phase (tau_e = 14 µs << 280 µs), and nothing in the measurement
  // phase (bridges off).
  const Drive::Params p = nominal_params();
  Drive d;
  d.init(p, Pose{}, 1, 0);
  const Arena a = open_floor();
  run(d, 0.6, 0.6, cycles_for(0.5), a);
  d.set_blocked(0, true);
  const double pwm[2] = {0.6, 0.6};
  const double angle = d.wheel_angle(0), travel = d.wheel_travel(0);
  const double stall = 0.6 * p.motor[0].supply_v / (p.motor[0].r_ohm + p.motor[0].supply_r_ohm);
  EXPECT_NEAR(stall, 0.01586, 0.00001);
  EXPECT_DOUBLE_EQ(d.stall_current(0, 0.6), stall);
  for (int c = 0; c < cycles_for(1.0); ++c) {
    d.step(kMotionS, pwm, true, a);
    ASSERT_EQ(d.wheel_omega(0), 0.0);
    // i_ss (1 - e^{-280/14.3}): e^-19.6 = 3e-9 short of it.
    ASSERT_NEAR(d.motor_current(0), stall, 1e-8 * stall);
    d.step(kMeasureS, pwm, false, a);
    ASSERT_EQ(d.wheel_omega(0), 0.0);
    ASSERT_EQ(d.motor_current(0), 0.0);
  }
  EXPECT_EQ(d.wheel_angle(0), angle);
  EXPECT_EQ(d.wheel_travel(0), travel);
  EXPECT_GT(d.wheel_travel(1), travel + 0.01) << "the other wheel still turns (the robot pivots)";
  // Energy of the blocked motor: V d x the mean current x 2/3 of the time;
  // the mean current of a motion phase is i_stall (1 - g), g = (tau/h)(1 -
  // e^{-h/tau}) = 14.29/280 = 0.051 (the rise from 0 at each phase start):
  // 3.7 x 0.6 x 15.86 mA x 0.949 x 2/3 = 22.27 mW.
  const double tau = p.motor[0].l_h / (p.motor[0].r_ohm + p.motor[0].supply_r_ohm);
  const double g = tau / kMotionS * (1.0 - std::exp(-kMotionS / tau));
  EXPECT_NEAR(g, 0.051, 0.001);
  const double e0 = d.motor_energy_j(0);
  const long n = cycles_for(1.0);
  run(d, 0.6, 0.6, n, a);
  EXPECT_NEAR(d.motor_energy_j(0) - e0, 3.7 * 0.6 * stall * (1.0 - g) * n * kMotionS, 1e-6 * 0.0223);
  d.set_blocked(0, false);
  run(d, 0.6, 0.6, cycles_for(0.5), a);
  EXPECT_GT(d.wheel_travel(0), travel + 0.05) << "released, it turns again";
}

TEST(Motor, ElectricalStepIsTheExactExponential) {
  // With the wheel held (omega = 0) the armature is L di/dt = dV - R i:
  // i(t) = i_ss (1 - e^{-t / tau}), tau = L / R = 2 mH / 140 ohm = 14.29 µs.
  // One step of any length gives it exactly: 10 µs -> 50.4 % of i_ss, and
  // ten steps of 10 µs give the same as one of 100 µs.
  const Drive::Params p = nominal_params();
  const double R = p.motor[0].r_ohm + p.motor[0].supply_r_ohm, tau = p.motor[0].l_h / R;
  const double iss = 0.8 * p.motor[0].supply_v / R;
  const Arena a = open_floor();
  const double pwm[2] = {0.8, 0.0};
  Drive one, ten;
  one.init(p, Pose{}, 1, 0);
  ten.init(p, Pose{}, 1, 0);
  one.set_blocked(0, true);
  ten.set_blocked(0, true);
  one.step(10e-6, pwm, true, a);
  EXPECT_NEAR(one.motor_current(0), iss * (1.0 - std::exp(-10e-6 / tau)), 1e-12);
  EXPECT_NEAR(one.motor_current(0) / iss, 0.504, 0.001);
  one.step(90e-6, pwm, true, a);
  for (int i = 0; i < 10; ++i) ten.step(10e-6, pwm, true, a);
  EXPECT_NEAR(one.motor_current(0), iss * (1.0 - std::exp(-100e-6 / tau)), 1e-12);
  EXPECT_NEAR(ten.motor_current(0), one.motor_current(0), 1e-12);
}

TEST(Motor, MeasurementPhaseCoastsWithoutReverseCurrentOrBraking) {
  // Bridges off (Fig. 3, measurement phase): the motor current decays
  // through the freewheel diodes against the supply, in about
  // tau ln(1 + i R / (V + k omega)) ~ 2 µs, then stays 0; it never reverses
  // (no regenerative braking: |k omega| < V). Over a long coast the robot
  // only slows down by friction: the speed never changes sign either.
  const Drive::Params p = nominal_params();
  Drive d;
  d.init(p, Pose{}, 1, 0);
  const Arena a = open_floor();
  run(d, 0.7, 0.7, cycles_for(1.0), a);
  const double pwm[2] = {0.7, 0.7};
  d.step(kMotionS, pwm, true, a);
  const double i_on = d.motor_current(0), e_on = d.energy_j();
  EXPECT_GT(i_on, 0.0);
  d.step(kMeasureS, pwm, false, a);
  EXPECT_EQ(d.motor_current(0), 0.0);
  EXPECT_EQ(d.energy_j(), e_on) << "nothing drawn while the bridges are off";
  double prev = d.wheel_omega(0);
  for (int c = 0; c < cycles_for(1.0); ++c) {
    run(d, 0.7, 0.7, 1, a, false);
    ASSERT_EQ(d.motor_current(0), 0.0);
    ASSERT_GE(d.wheel_omega(0), 0.0);
    ASSERT_LE(d.wheel_omega(0), prev);
    prev = d.wheel_omega(0);
  }
  EXPECT_EQ(d.energy_j(), e_on);
  EXPECT_LT(d.wheel_omega(0), 1e-3) << "friction has stopped it within a second";
}

TEST(Motor, HandAssemblySpread) {
  // draw_motor: k, R and both frictions vary per wheel with the relative
  // sigmas of [motor_spread]; glue on glue_prob of the wheels with an
  // amplitude uniform in [0, glue_nm_max]; warm_gain is the robot's.
  const Physics& ph = physics_defaults();
  Rng rng(3, 0, Stream::MotorLeft);
  const int n = 4000;
  double sk = 0, sk2 = 0, sf = 0, sf2 = 0, glue_max = 0;
  int glued = 0;
  for (int i = 0; i < n; ++i) {
    const MotorParams m = draw_motor(ph.motor, ph.motor_spread, 0.13, rng);
    EXPECT_EQ(m.warm_gain, 0.13);
    const double k = m.k_vs / ph.motor.k_vs - 1.0, f = m.viscous_nms / ph.motor.viscous_nms - 1.0;
    sk += k, sk2 += k * k, sf += f, sf2 += f * f;
    if (m.glue_nm > 0) ++glued;
    glue_max = std::max(glue_max, m.glue_nm);
    EXPECT_GE(m.glue_angle_rad, 0.0);
    EXPECT_LT(m.glue_angle_rad, 2 * M_PI);
  }
  EXPECT_NEAR(std::sqrt(sk2 / n - (sk / n) * (sk / n)), ph.motor_spread.k_rel, 0.1 * ph.motor_spread.k_rel);
  EXPECT_NEAR(std::sqrt(sf2 / n - (sf / n) * (sf / n)), ph.motor_spread.friction_rel,
              0.1 * ph.motor_spread.friction_rel);
  EXPECT_NEAR(glued / double(n), ph.motor_spread.glue_prob, 0.03);
  EXPECT_LE(glue_max, ph.motor_spread.glue_nm_max);
  EXPECT_GT(glue_max, 0.9 * ph.motor_spread.glue_nm_max);
  // Same seed, same motors.
  Rng a(5, 2, Stream::MotorRight), b(5, 2, Stream::MotorRight);
  const MotorParams ma = draw_motor(ph.motor, ph.motor_spread, 0.1, a);
  const MotorParams mb = draw_motor(ph.motor, ph.motor_spread, 0.1, b);
  EXPECT_EQ(ma.k_vs, mb.k_vs);
  EXPECT_EQ(ma.r_ohm, mb.r_ohm);
  EXPECT_EQ(ma.glue_nm, mb.glue_nm);
}

TEST(Motor, LeftRightDifferenceMakesDifferentPeriods) {
  // Paper §4, Fig. 9: the periods of the two motors differ. A 15 % more
  // viscous left motor (one sigma of friction_rel) at P ~ 130 turns slower
  // by alpha' = 0.15 alpha / (1 + alpha) = 4.7 % (alpha = 0.45): ~6 samples
  // per turn more on the left.
  Drive::Params p = nominal_params();
  p.motor[0].viscous_nms *= 1.15;
  Drive d;
  d.init(p, Pose{}, 1, 0);
  const Arena a = open_floor();
  run(d, 0.5, 0.5, cycles_for(2.0), a);
  const double l0 = d.wheel_angle(0), r0 = d.wheel_angle(1);
  run(d, 0.5, 0.5, cycles_for(2.0), a);
  const double ratio = (d.wheel_angle(1) - r0) / (d.wheel_angle(0) - l0);
  EXPECT_NEAR(ratio - 1.0, 0.15 * 0.45 / 1.45, 0.01);
}

TEST(Motor, GlueResidueSlowsTheWheelOverItsArcAndFades) {
  // Paper §4.1: glue residue "increases the friction in that part ... usually
  // this effect disappears over time". A wheel with 3e-5 N m of glue over a
  // 60° arc (twice its Coulomb friction, half of its running load at
  // P ~ 130) turns slower while the arc passes the mesh; after 3 fade times of driving the friction is e^-3 = 5 % of it.
  Drive::Params p = nominal_params();
  p.motor[0].glue_nm = 3e-5;
  p.motor[0].glue_angle_rad = M_PI;
  p.motor[0].glue_fade_s = 10.0;  // shortened for the test (physics.toml: 120 s)
  Drive d;
  d.init(p, Pose{}, 1, 0);
  const Arena a = open_floor();
  run(d, 0.5, 0.5, cycles_for(1.0), a);
  // The glued wheel's speed relative to the clean one over one second (~3
  // turns): it dips once per turn (the body's inertia smooths and delays the
  // dip: the wheel + body time constant is ~50 ms, the arc passes in ~18 ms),
  // and the glued wheel is slower on average. The clean pair of wheels
  // turns at one steady speed.
  double lo = 1e9, hi = -1e9;
  const double l0 = d.wheel_angle(0), r0 = d.wheel_angle(1);
  for (int c = 0; c < cycles_for(1.0); ++c) {
    run(d, 0.5, 0.5, 1, a);
    const double rel = d.wheel_omega(0) / d.wheel_omega(1);
    lo = std::min(lo, rel);
    hi = std::max(hi, rel);
  }
  EXPECT_GT(hi - lo, 0.01) << "a once-per-turn dip of ~2 %";
  EXPECT_LT((d.wheel_angle(0) - l0) / (d.wheel_angle(1) - r0), 0.995) << "slower on average";
  Drive clean;
  clean.init(nominal_params(), Pose{}, 1, 0);
  run(clean, 0.5, 0.5, cycles_for(1.0), a);
  double clo = 1e9, chi = -1e9;
  for (int c = 0; c < cycles_for(1.0); ++c) {
    run(clean, 0.5, 0.5, 1, a);
    const double rel = clean.wheel_omega(0) / clean.wheel_omega(1);
    clo = std::min(clo, rel);
    chi = std::max(chi, rel);
  }
  EXPECT_LT(chi - clo, 1e-6);
  const double g0 = d.glue_nm(0);
  run(d, 0.5, 0.5, cycles_for(30.0), a);
  EXPECT_NEAR(d.glue_nm(0) / g0, std::exp(-3.0), 0.01);
}

}  // namespace
}  // namespace sim
}  // namespace glint
