// The drive (sim/src/drive.cpp): wheel-ground contact and slip (paper §4.1),
// the differential-drive body and its exact-arc pose, walls and pushed
// objects (§5), loads, the inertial reference, energy (§2), determinism.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <cstring>
#include <vector>

#include "drive_helpers.hpp"

namespace glint {
namespace sim {
namespace {

using namespace test;

double wheel_slip_m(const Drive& d, int w) { return d.wheel_travel(w) - d.ground_travel(w); }

// Abrupt start from rest to the duty of `v` (m/s), 2 s of the phase scheme.
Drive abrupt_start(const Drive::Params& p, double v, bool* slipped = nullptr) {
  const double duty = duty_for_speed(p, v);
  Drive d;
  d.init(p, Pose{}, 1, 0);
  const Arena a = open_floor();
  bool s = false;
  for (long c = 0; c < cycles_for(2.0); ++c) {
    run(d, duty, duty, 1, a);
    s = s || d.slipping(0) || d.slipping(1);
  }
  if (slipped) *slipped = s;
  return d;
}

TEST(Drive, NoSlipStartingAt300) {
  // Paper §4.1: only above about 400 mm/s does the wheel turn without
  // traction at the start. At 300 mm/s (duty ~0.46) the stall force of the
  // motor at the rim, k/r x dV/R x (1 - g) = 3.17 N/A x 12.2 mA x 0.95 =
  // 0.037 N, stays below the grip mu_s N = 0.53 x 0.0785 N = 0.0416 N: the
  // wheels never slip and roll exactly the ground distance.
  const Drive::Params p = nominal_params();
  bool slipped = true;
  const Drive d = abrupt_start(p, 0.300, &slipped);
  EXPECT_FALSE(slipped);
  for (int w = 0; w < 2; ++w) {
    EXPECT_GT(d.wheel_travel(w), 0.5);
    EXPECT_LT(std::fabs(wheel_slip_m(d, w)), 0.01 * d.wheel_travel(w));
    EXPECT_LT(std::fabs(wheel_slip_m(d, w)), 1e-9);  // gripping is rigid: exactly equal
  }
}

TEST(Drive, OneToTwoTurnsOfSlipStartingAt550) {
  // Above the threshold the stall force exceeds the grip: the wheels spin
  // up with only kinetic friction (mu_k N = 0.19 x 0.0785 = 0.0149 N per
  // wheel) accelerating the 20 g body at ~1.3 m/s^2 until the body has
  // caught up with the wheels. Paper §4.1: "the wheel turns 1-2 rotations
  // without surface cohesion": 36.1 to 72.3 mm more wheel travel than ground
  // travel.
  const Drive::Params p = nominal_params();
  bool slipped = false;
  const Drive d = abrupt_start(p, 0.550, &slipped);
  EXPECT_TRUE(slipped);
  EXPECT_FALSE(d.slipping(0) || d.slipping(1)) << "gripping again after 2 s";
  std::printf("  [drive] abrupt start to 550 mm/s: slip %.1f / %.1f mm = %.2f / %.2f turns (left / right)\n",
              1000 * wheel_slip_m(d, 0), 1000 * wheel_slip_m(d, 1), wheel_slip_m(d, 0) / kPerimeterM,
              wheel_slip_m(d, 1) / kPerimeterM);
  for (int w = 0; w < 2; ++w) {
    const double turns = wheel_slip_m(d, w) / kPerimeterM;
    EXPECT_GE(turns, 1.0) << "wheel " << w;
    EXPECT_LE(turns, 2.0) << "wheel " << w;
  }
}

TEST(Drive, SlipThresholdNear400) {
  // The smallest abrupt-start target speed that slips at all lies near the
  // paper's "about 400 mm/s" (physics.toml: mu_static sets it).
  const Drive::Params p = nominal_params();
  double first = 0;
  for (double v = 0.300; v <= 0.600; v += 0.025) {
    const Drive d = abrupt_start(p, v);
    if (wheel_slip_m(d, 0) > 1e-3) {
      first = v;
      break;
    }
  }
  std::printf("  [drive] smallest abrupt-start target that slips: %.0f mm/s\n", 1000 * first);
  EXPECT_GE(first, 0.350);
  EXPECT_LE(first, 0.450);
}

TEST(Drive, SlowStartAvoidsSlip) {
  // Paper §4.1: "the robot should start moving slowly". Ramping the duty up
  // to the 550 mm/s one over 0.5 s keeps the force within the grip.
  const Drive::Params p = nominal_params();
  const double duty = duty_for_speed(p, 0.550);
  Drive d;
  d.init(p, Pose{}, 1, 0);
  const Arena a = open_floor();
  const long ramp = cycles_for(0.5);
  for (long c = 0; c < cycles_for(2.0); ++c) {
    const double dc = duty * std::min(1.0, double(c + 1) / ramp);
    run(d, dc, dc, 1, a);
    ASSERT_FALSE(d.slipping(0) || d.slipping(1)) << "at cycle " << c;
  }
  EXPECT_LT(std::fabs(wheel_slip_m(d, 0)), 1e-9);
}

TEST(Drive, ConstantWheelSpeedsDriveAnExactCircle) {
  // A differential drive with constant wheel speeds uL, uR moves on a circle
  // of radius R = (B/2) (uR + uL) / (uR - uL) about the centre c = p + R
  // (-sin th, cos th), at yaw rate (uR - uL) / B. Drive continuously (the
  // bridges on in both steps: the speeds are then truly constant in the
  // steady state) and follow one full turn: the centre stays put and every
  // pose lies on the circle, to rounding (an Euler integration of the same
  // steps would drift outwards by R (w h)^2 / 2 per step: ~1 µm per turn).
  const Drive::Params p = nominal_params();
  Drive d;
  d.init(p, Pose{}, 1, 0);
  const Arena a = open_floor();
  const double pwm[2] = {0.45, 0.6};
  for (long c = 0; c < cycles_for(2.0); ++c) {
    d.step(kMotionS, pwm, true, a);
    d.step(kMotionS, pwm, true, a);
  }
  const double B = p.body.wheel_base_m, r = 0.5 * p.body.wheel_diameter_m;
  const double uL = d.wheel_omega(0) * r, uR = d.wheel_omega(1) * r;
  const double R = 0.5 * B * (uR + uL) / (uR - uL);
  EXPECT_NEAR(d.speed_m_s() / d.yaw_rate(), R, 1e-12);
  EXPECT_NEAR(d.yaw_rate(), (uR - uL) / B, 1e-12);
  auto centre = [&](double& cx, double& cy) {
    cx = d.pose().x - R * std::sin(d.pose().theta);
    cy = d.pose().y + R * std::cos(d.pose().theta);
  };
  double cx0, cy0;
  centre(cx0, cy0);
  const double th0 = d.pose().theta;
  double worst = 0;
  while (d.pose().theta < th0 + 2 * M_PI) {
    d.step(kMotionS, pwm, true, a);
    double cx, cy;
    centre(cx, cy);
    worst = std::max(worst, std::hypot(cx - cx0, cy - cy0));
    worst = std::max(worst, std::fabs(std::hypot(d.pose().x - cx0, d.pose().y - cy0) - R));
  }
  EXPECT_GT(R, 0.05);
  EXPECT_LT(worst, 1e-10) << "R = " << R;
}

TEST(Drive, LongStepFollowsTheArcOfItsSpeeds) {
  // One step of 50 ms (yaw ~0.3 rad: the sin/cos branch, not the series):
  // the pose moves along the exact arc of the step's (v, w): the chord
  // 2 (v/w) sin(w h / 2) at the mid-angle.
  const Drive::Params p = nominal_params();
  Drive d;
  d.init(p, Pose{0.5, 0.5, 0.3}, 1, 0);
  const Arena a = open_floor();
  run(d, 0.4, 0.7, cycles_for(1.0), a);
  const Pose p0 = d.pose();
  const double pwm[2] = {0.4, 0.7};
  d.step(0.05, pwm, true, a);
  const double v = d.speed_m_s(), w = d.yaw_rate(), dth = w * 0.05;
  ASSERT_GT(std::fabs(dth), 0.05);
  const double chord = 2 * v / w * std::sin(dth / 2), mid = p0.theta + dth / 2;
  EXPECT_NEAR(d.pose().x, p0.x + chord * std::cos(mid), 1e-12);
  EXPECT_NEAR(d.pose().y, p0.y + chord * std::sin(mid), 1e-12);
  EXPECT_NEAR(d.pose().theta, p0.theta + dth, 1e-15);
}

TEST(Drive, InPlaceRotationAngleIsTheTravelDifferenceOverTheWheelBase) {
  // Without scrub, turning in place with gripping wheels turns the body by
  // (sR - sL) / B (s: signed wheel travel r x angle): B = 27 mm, so 10 mm
  // of each wheel in opposite directions is 2 x 10 / 27 = 0.741 rad = 42°.
  Drive::Params p = nominal_params();
  p.contact.rot_scrub = 0.0;
  p.contact.rot_scrub_sigma = 0.0;
  Drive d;
  d.init(p, Pose{}, 1, 0);
  const Arena a = open_floor();
  run(d, -0.45, 0.45, cycles_for(1.0), a);
  ASSERT_FALSE(d.slipping(0) || d.slipping(1));
  const double r = 0.5 * p.body.wheel_diameter_m, B = p.body.wheel_base_m;
  const double ds = r * (d.wheel_angle(1) - d.wheel_angle(0));
  EXPECT_GT(ds, 0.1);
  EXPECT_NEAR(d.pose().theta, ds / B, 1e-9 * ds / B);
  EXPECT_NEAR(d.pose().x, 0.0, 1e-12);
  EXPECT_NEAR(d.pose().y, 0.0, 1e-12);
}

TEST(Drive, RotScrubMakesTheWheelsRollMoreThanTheBodyTurns) {
  // With rot_scrub = 0.06 (and no spread) the body turns 94 % of (sR - sL)/B
  // in place; the contact points move 6 % less than the wheels roll (the
  // odometer, which sees the wheels, over-estimates the rotation: paper §5).
  Drive::Params p = nominal_params();
  p.contact.rot_scrub = 0.06;
  p.contact.rot_scrub_sigma = 0.0;
  Drive d;
  d.init(p, Pose{}, 1, 0);
  const Arena a = open_floor();
  run(d, -0.45, 0.45, cycles_for(1.0), a);
  const double r = 0.5 * p.body.wheel_diameter_m, B = p.body.wheel_base_m;
  const double ds = r * (d.wheel_angle(1) - d.wheel_angle(0));
  // (Exact but for the very first step from rest, where the turning
  // fraction is still unknown: 4e-6 of the turn.)
  EXPECT_NEAR(d.pose().theta, 0.94 * ds / B, 1e-5 * ds / B);
  EXPECT_NEAR(d.ground_travel(0), 0.94 * d.wheel_travel(0), 1e-5 * d.wheel_travel(0));
}

TEST(Drive, RotScrubVariesPerManoeuvre) {
  // Each in-place manoeuvre draws its scrub from N(rot_scrub, sigma) (0.06,
  // 0.03; Stream::Contact): 60 alternating quarter-second turns.
  const Drive::Params p = nominal_params();
  Drive d;
  d.init(p, Pose{}, 11, 0);
  const Arena a = open_floor();
  const double r = 0.5 * p.body.wheel_diameter_m, B = p.body.wheel_base_m;
  std::vector<double> s;
  for (int k = 0; k < 60; ++k) {
    const double sign = k % 2 ? 1.0 : -1.0;
    run(d, 0.0, 0.0, cycles_for(0.3), a, false);  // stop between manoeuvres
    const double th = d.pose().theta, l = d.wheel_angle(0), rr = d.wheel_angle(1);
    run(d, -0.45 * sign, 0.45 * sign, cycles_for(0.25), a);
    run(d, 0.0, 0.0, cycles_for(0.3), a, false);  // coast out (still the same manoeuvre's scrub)
    const double ds = r * ((d.wheel_angle(1) - rr) - (d.wheel_angle(0) - l));
    s.push_back(1.0 - (d.pose().theta - th) / (ds / B));
  }
  double m = 0, m2 = 0;
  for (double x : s) m += x, m2 += x * x;
  m /= s.size();
  const double sd = std::sqrt(m2 / s.size() - m * m);
  // The coasting ends of a manoeuvre pivot partly (one wheel stops first,
  // less scrub), so the effective mean is a little below 0.06.
  EXPECT_NEAR(m, p.contact.rot_scrub, 0.015);
  EXPECT_NEAR(sd, p.contact.rot_scrub_sigma, 0.012);
}

TEST(Drive, WallStopsTheRobotAndItsWheelsSlipOrStall) {
  // A robot cannot pass a wall: its centre stays at least radius_m = 16 mm
  // from it. Then, pushing against it, the wheels either slip (duty 0.8:
  // stall force 3.17 N/A x 21.1 mA x 0.95 = 0.064 N > grip 0.042 N) or stall
  // (duty 0.35: 0.028 N < 0.042 N, the wheel stands and the motor draws its
  // stall current).
  const Drive::Params p = nominal_params();
  Arena a;
  a.width_m = a.height_m = 0.3;
  for (const double duty : {0.8, 0.35}) {
    Drive d;
    d.init(p, Pose{0.15, 0.15, 0.0}, 1, 0);
    for (long c = 0; c < cycles_for(2.0); ++c) {
      run(d, duty, duty, 1, a);
      ASSERT_LE(d.pose().x, 0.3 - p.body.radius_m + 1e-12);
    }
    EXPECT_NEAR(d.pose().x, 0.3 - p.body.radius_m, 1e-6) << "at the wall";
    const double g0 = d.ground_travel(0), w0 = d.wheel_travel(0);
    run(d, duty, duty, cycles_for(1.0), a);
    EXPECT_LT(d.ground_travel(0) - g0, 1e-4) << "the body stays";
    if (duty == 0.8) {
      EXPECT_TRUE(d.slipping(0));
      EXPECT_GT(d.wheel_travel(0) - w0, 0.1) << "spinning wheels";
    } else {
      EXPECT_FALSE(d.slipping(0));
      EXPECT_LT(d.wheel_travel(0) - w0, 1e-4) << "stalled wheels";
      const double pwm[2] = {duty, duty};
      d.step(kMotionS, pwm, true, a);
      EXPECT_NEAR(d.motor_current(0), d.stall_current(0, duty), 1e-3 * d.stall_current(0, duty));
    }
  }
}

TEST(Drive, NeverLeavesTheArena) {
  // Curving around a small walled arena for 20 s, hitting walls at all
  // angles (and turning away from them in place every second): the body
  // circle always stays inside. (Pressed against a wall at more than 10°
  // the body cannot move forward, only turn: it has no sideways motion.)
  const Drive::Params p = nominal_params();
  Arena a;
  a.width_m = 0.2;
  a.height_m = 0.15;
  Drive d;
  d.init(p, Pose{0.1, 0.07, 1.0}, 1, 0);
  const double rr = p.body.radius_m;
  for (long c = 0; c < cycles_for(20.0); ++c) {
    if (c % 2381 < 300) run(d, -0.45, 0.45, 1, a);
    else run(d, 0.75, 0.55, 1, a);
    ASSERT_GE(d.pose().x, rr - 1e-12);
    ASSERT_LE(d.pose().x, a.width_m - rr + 1e-12);
    ASSERT_GE(d.pose().y, rr - 1e-12);
    ASSERT_LE(d.pose().y, a.height_m - rr + 1e-12);
  }
  EXPECT_GT(d.ground_travel(0), 1.0);
}

// The steady speed drop under an extra force F against the motion, shared by
// both wheels: per wheel F/2 against the motor line. Under the phase scheme
// the mean motor force is k/r (dV - k u / r) / R / phi, phi = cycle / (motion
// phase x (1 - g)) = 420 / (280 x 0.949) = 1.580, so du/dF_w = -1 / ((k/r)^2 /
// (phi R) + b / r^2) = -1 / (0.0455 + 0.0205) N s/m = -15.2 m/s per N.
double speed_drop_m_s(const Drive::Params& p, double force) {
  const MotorParams& m = p.motor[0];
  const double r = 0.5 * p.body.wheel_diameter_m, R = m.r_ohm + m.supply_r_ohm, tau = m.l_h / R;
  const double g = tau / kMotionS * (1.0 - std::exp(-kMotionS / tau));
  const double phi = kCycleS / (kMotionS * (1.0 - g));
  const double kr = m.k_vs / r;
  return 0.5 * force / (kr * kr / (phi * R) + m.viscous_nms / (r * r));
}

TEST(Drive, ExtraLoadSlowsTheRobotAlongTheMotorLine) {
  // set_extra_load(5 mN): 2.5 mN per wheel x 15.2 m/s/N = 38 mm/s slower.
  const Drive::Params p = nominal_params();
  const double free_v = steady_speed(p, 0.6);
  Drive d;
  d.init(p, Pose{}, 1, 0);
  d.set_extra_load(0.005);
  const Arena a = open_floor();
  run(d, 0.6, 0.6, cycles_for(1.5), a);
  const double a0 = d.wheel_angle(0);
  run(d, 0.6, 0.6, cycles_for(0.5), a);
  const double v = (d.wheel_angle(0) - a0) * 0.5 * p.body.wheel_diameter_m / (cycles_for(0.5) * kCycleS);
  EXPECT_NEAR(speed_drop_m_s(p, 0.005), 0.038, 0.001);
  EXPECT_NEAR(free_v - v, speed_drop_m_s(p, 0.005), 0.02 * speed_drop_m_s(p, 0.005));
}

TEST(Drive, PushesAnObjectAndFeelsItsFriction) {
  // A 5 g disc (r = 10 mm, floor mu 0.2: friction 0.2 x 5 g x 9.81 = 9.8 mN)
  // 10 cm ahead. The robot drives into it and pushes it: the object moves
  // with the robot (the World applies each push; here after every cycle),
  // staying in contact, and the robot slows by 9.8 mN x 7.6 m/s/N = 75 mm/s
  // (paper §5: moving an object "imposes a load on the locomotive system").
  const Drive::Params p = nominal_params();
  Arena a = open_floor();
  a.objects.push_back(Object{50.1, 50.0, 0.010, 0.005, 0.2});
  Drive d;
  d.init(p, Pose{50.0, 50.0, 0.0}, 1, 0);
  const double free_v = steady_speed(p, 0.6);
  bool touched = false;
  double v_push = 0, pushed = 0, g_contact = 0;
  for (long c = 0; c < cycles_for(3.0); ++c) {
    run(d, 0.6, 0.6, 1, a);
    const ObjectPush ps = d.push();
    if (ps.object == 0) {
      if (!touched) g_contact = d.ground_travel(0);
      touched = true;
      a.objects[0].x += ps.dx;
      a.objects[0].y += ps.dy;
      pushed += std::hypot(ps.dx, ps.dy);
      d.clear_push();
    }
    if (touched) {
      ASSERT_NEAR(a.objects[0].x - d.pose().x, p.body.radius_m + 0.010, 1e-4) << "in contact";
    }
  }
  ASSERT_TRUE(touched);
  EXPECT_NEAR(pushed, d.ground_travel(0) - g_contact, 1e-3);
  const double a0 = d.wheel_angle(0);
  long n = cycles_for(0.5);
  for (long c = 0; c < n; ++c) {
    run(d, 0.6, 0.6, 1, a);
    const ObjectPush ps = d.push();
    a.objects[0].x += ps.dx;
    a.objects[0].y += ps.dy;
    d.clear_push();
  }
  v_push = (d.wheel_angle(0) - a0) * 0.5 * p.body.wheel_diameter_m / (n * kCycleS);
  const double drop = speed_drop_m_s(p, 0.2 * 0.005 * 9.80665);
  EXPECT_NEAR(drop, 0.075, 0.002);
  EXPECT_NEAR(free_v - v_push, drop, 0.03 * drop);
}

TEST(Drive, ObjectAgainstAWallStopsTheRobot) {
  // An object held by a wall cannot give way: the robot stops at it.
  const Drive::Params p = nominal_params();
  Arena a;
  a.width_m = a.height_m = 0.3;
  a.objects.push_back(Object{0.29, 0.15, 0.010, 0.005, 0.2});
  Drive d;
  d.init(p, Pose{0.15, 0.15, 0.0}, 1, 0);
  for (long c = 0; c < cycles_for(2.0); ++c) {
    run(d, 0.35, 0.35, 1, a);
    const ObjectPush ps = d.push();
    a.objects[0].x += ps.dx;
    a.objects[0].y += ps.dy;
    d.clear_push();
    ASSERT_LE(a.objects[0].x, 0.29 + 1e-12);
  }
  EXPECT_NEAR(d.pose().x, 0.29 - 0.010 - p.body.radius_m, 1e-6);
  EXPECT_LT(std::fabs(d.speed_m_s()), 1e-4);
}

TEST(Drive, GyroMeasuresTheYawRateWithBiasScaleAndNoise) {
  // The inertial reference: rate = (1 + scale) w + bias + noise, bias ~
  // N(0, 0.009 rad/s) and scale ~ N(0, 1 %) per robot, noise 0.006 rad/s
  // per reading. Over 150 robots: at rest the mean reading is the bias; in
  // a steady in-place turn the reading's excess over the true rate is
  // scale x w + bias; the heading is the integral of the readings.
  const Drive::Params p = nominal_params();
  const Arena a = open_floor();
  const int robots = 150;
  double sb = 0, sb2 = 0, ss = 0, ss2 = 0, noise2 = 0;
  long nn = 0;
  for (int i = 0; i < robots; ++i) {
    Drive d;
    d.init(p, Pose{}, 99, uint64_t(i));
    double m = 0, m2 = 0;
    const int n = 400;
    for (int k = 0; k < n; ++k) {
      run(d, 0, 0, 1, a, false);
      const double g = d.gyro_rate();
      m += g, m2 += g * g;
    }
    const double bias = m / n;
    noise2 += m2 / n - bias * bias, ++nn;
    sb += bias, sb2 += bias * bias;
    run(d, -0.5, 0.5, cycles_for(1.0), a);
    d.gyro_rate();  // a reading integrates over the time since the previous one
    const double w = d.yaw_rate(), h0 = d.gyro_heading(), th0 = d.pose().theta;
    double gm = 0;
    for (int k = 0; k < n; ++k) {
      const double th = d.pose().theta;
      run(d, -0.5, 0.5, 1, a);
      gm += d.gyro_rate() - (d.pose().theta - th) / kCycleS;  // reading minus the cycle's mean true rate
    }
    gm /= n;
    const double scale = (gm - bias) / w;
    ss += scale, ss2 += scale * scale;
    // Heading: integral of readings = (1 + scale) x true turn + bias x time (+ noise).
    const double turned = d.pose().theta - th0, t = n * kCycleS;
    // The noise integrates to 0.006 rad/s x sqrt(t x cycle) = 5e-5 rad (1 sigma).
    EXPECT_NEAR(d.gyro_heading() - h0, (1 + scale) * turned + bias * t, 5 * 0.006 * std::sqrt(t * kCycleS));
  }
  const double sd_b = std::sqrt(sb2 / robots - (sb / robots) * (sb / robots));
  const double sd_s = std::sqrt(ss2 / robots - (ss / robots) * (ss / robots));
  EXPECT_NEAR(sd_b, p.imu.gyro_bias_rad_s, 0.2 * p.imu.gyro_bias_rad_s);
  EXPECT_NEAR(sd_s, p.imu.gyro_scale_sigma, 0.25 * p.imu.gyro_scale_sigma);
  EXPECT_NEAR(std::sqrt(noise2 / nn), p.imu.gyro_noise_rad_s, 0.05 * p.imu.gyro_noise_rad_s);
}

TEST(Drive, EnergyOfThePhaseSchemeVersusContinuousDrive) {
  // Paper §2: switching the H-bridges off for the measurement phase "allows
  // a saving of about 1/2-2/3 of the energy required for continuously-
  // powered motors". The honest comparison is the same PWM over the same
  // time (what the firmware changes is only the bridges' off phase): the
  // battery current is d x i while driven, nothing while off. In the steady
  // state the mean motor torque equals the load in both cases, so the phase
  // scheme must push the same mean current through 2/3 of the time: 1.5x the
  // current while on, at a ~17 % lower speed (more back-EMF margin needed).
  // The battery energy ratio is then the ratio of the loads, i.e. only the
  // lower viscous loss of the slower robot: ~0.88, a 12 % saving, not 1/2-2/3.
  // Per distance the phase scheme costs MORE (~4-9 %: the 1.5x current's
  // 1.5x I^2 R loss). Both are what this motor model gives; the paper's
  // figure is not reproduced (it likely counted 1/3 off-time against the
  // continuous motor at its own, higher, speed and current without load).
  const Drive::Params p = nominal_params();
  const Arena a = open_floor();
  for (const double duty : {0.42, 0.55, 0.68}) {
    Drive phase, cont;
    phase.init(p, Pose{}, 1, 0);
    cont.init(p, Pose{}, 1, 0);
    const double pwm[2] = {duty, duty};
    for (long c = 0; c < cycles_for(10.0); ++c) {
      phase.step(kMotionS, pwm, true, a);
      phase.step(kMeasureS, pwm, false, a);
      cont.step(kMotionS, pwm, true, a);
      cont.step(kMeasureS, pwm, true, a);
    }
    const double same_time = phase.energy_j() / cont.energy_j();
    const double per_m = (phase.energy_j() / phase.ground_travel(0)) / (cont.energy_j() / cont.ground_travel(0));
    std::printf("  [drive] duty %.2f, 10 s: phase scheme / continuous energy = %.3f (same PWM, same time), "
                "%.3f per metre\n", duty, same_time, per_m);
    EXPECT_GT(same_time, 0.84) << "duty " << duty;
    EXPECT_LT(same_time, 0.92) << "duty " << duty;
    EXPECT_GT(per_m, 1.0) << "duty " << duty;
    EXPECT_LT(per_m, 1.12) << "duty " << duty;
    // The paper's range (a saving of 1/2-2/3, ratio 1/3-1/2) is out of reach:
    EXPECT_GT(same_time, 0.5);
    // Energy bookkeeping: E = integral of V d i over the motion phases.
    EXPECT_GT(phase.energy_j(), 0.0);
  }
}

TEST(Drive, WheelTravelIsTheOdometersDistance) {
  // wheel_travel = integral |omega| r dt: forward then backward, it keeps
  // adding (like goneDistance), while the angle goes back.
  const Drive::Params p = nominal_params();
  Drive d;
  d.init(p, Pose{}, 1, 0);
  const Arena a = open_floor();
  run(d, 0.5, 0.5, cycles_for(1.0), a);
  const double r = 0.5 * p.body.wheel_diameter_m;
  EXPECT_NEAR(d.wheel_travel(0), d.wheel_angle(0) * r, 1e-12);
  run(d, 0.0, 0.0, cycles_for(1.0), a, false);
  run(d, -0.5, -0.5, cycles_for(2.0), a);
  EXPECT_LT(d.wheel_angle(0), 0.0);
  EXPECT_GT(d.wheel_travel(0), -d.wheel_angle(0) * r);
}

TEST(Drive, SameSeedSameStateBitwise) {
  // Determinism: every draw from the robot's own Rng streams; the same seed
  // gives the same bits, another seed another gyro and other scrub draws.
  Drive::Params p = nominal_params();
  p.motor[0].warm_gain = 0.15;
  p.motor[1].warm_gain = 0.15;
  p.motor[1].glue_nm = 2e-5;
  auto drive = [&](uint64_t seed) {
    Drive d;
    d.init(p, Pose{0.1, 0.1, 0.2}, seed, 3);
    Arena a;
    a.objects.push_back(Object{0.5, 0.5, 0.01, 0.005, 0.2});
    for (int k = 0; k < 6; ++k) {
      run(d, 0.8, 0.6, cycles_for(0.7), a);
      run(d, -0.5, 0.5, cycles_for(0.3), a);
      d.gyro_rate();
    }
    return d;
  };
  const Drive x = drive(42), y = drive(42), z = drive(43);
  auto bits = [](const Drive& d) {
    std::vector<double> v = {d.pose().x, d.pose().y, d.pose().theta, d.wheel_angle(0), d.wheel_angle(1),
                             d.wheel_travel(0), d.ground_travel(1), d.energy_j(), d.gyro_heading(),
                             d.motor_current(0), d.warmth(1)};
    return v;
  };
  const std::vector<double> bx = bits(x), by = bits(y), bz = bits(z);
  EXPECT_EQ(0, std::memcmp(bx.data(), by.data(), bx.size() * sizeof(double)));
  EXPECT_NE(bx[8], bz[8]) << "another seed, another gyro";
  EXPECT_NE(bx[2], bz[2]) << "another seed, other scrub draws";
  Drive copy = x;  // plain value: copies are independent and equal
  EXPECT_EQ(0, std::memcmp(bits(copy).data(), bx.data(), bx.size() * sizeof(double)));
}

TEST(Drive, FastCycleMatchesTheTwoSteps) {
  // Drive::cycle() takes fast_cycle_inline() for a driven cycle on open floor:
  // both phases' fast paths in one call, written out again for speed. It
  // must give the same wheels as the two step functions it replaces
  // (motion_step() then measurement_step(), themselves checked against
  // the general solve): angles, travels, currents, energy, warming, bit
  // for bit. Only the pose is integrated differently (one arc per cycle
  // instead of one per phase): the two differ sideways by about
  // h_m h_s (v_s w_m - v_m w_s) / 2 per cycle, which on a curve at 0.6 / 0.5
  // duty adds up to nanometres per second (measured: printed), far below
  // anything the sensors or the walls resolve; bound 0.1 um, 1e-12 rad
  // (the heading sums the same yaw increments). The run has
  // what the fast path must fall out of and back into: the start from rest
  // (breakaway, slip-free start below 400 mm/s), glue friction, warming, a
  // turn in place (scrub: general path), a coast to rest, a restart, and
  // walls far away (a walled arena: the fast path's wall-room check).
  Drive::Params p = nominal_params();
  p.motor[0].warm_gain = 0.15;
  p.motor[1].warm_gain = 0.12;
  p.motor[1].glue_nm = 2e-5;
  Arena a;
  a.walls = true;
  a.width_m = a.height_m = 2.0;
  Drive fast, ref;
  fast.init(p, Pose{1.0, 1.0, 0.3}, 7, 2);
  ref.init(p, Pose{1.0, 1.0, 0.3}, 7, 2);
  struct Leg { double l, r, s; bool on; };
  const Leg legs[] = {{0.6, 0.5, 1.5, true}, {0.45, -0.45, 0.4, true}, {0.0, 0.0, 0.3, false},
                      {0.8, 0.7, 1.0, true}, {0.3, 0.35, 1.0, true}};
  double worst_m = 0;
  for (const Leg& g : legs) {
    const double pwm[2] = {g.l, g.r};
    for (long c = cycles_for(g.s); c > 0; --c) {
      fast.cycle(kMotionS, kMeasureS, pwm, g.on, a);
      ref.motion_step(kMotionS, pwm, g.on, a);
      ref.measurement_step(kMeasureS, pwm, a);
    }
    auto wheels = [](const Drive& d) {
      return std::vector<double>{d.wheel_angle(0),  d.wheel_angle(1),   d.wheel_travel(0), d.wheel_travel(1),
                                 d.ground_travel(0), d.ground_travel(1), d.motor_current(0), d.motor_current(1),
                                 d.motor_energy_j(0), d.motor_energy_j(1), d.warmth(0),     d.warmth(1),
                                 d.wheel_omega(0),   d.wheel_omega(1)};
    };
    const std::vector<double> wf = wheels(fast), wr = wheels(ref);
    for (size_t k = 0; k < wf.size(); ++k)
      EXPECT_EQ(0, std::memcmp(&wf[k], &wr[k], sizeof(double))) << "quantity " << k << ": " << wf[k] << " vs " << wr[k];
    const double dp = std::hypot(fast.pose().x - ref.pose().x, fast.pose().y - ref.pose().y);
    worst_m = std::max(worst_m, dp);
    EXPECT_LE(dp, 1e-7);
    EXPECT_NEAR(fast.pose().theta, ref.pose().theta, 1e-12);
  }
  std::printf("pose: one arc per cycle vs one per phase, at most %.2g m apart\n", worst_m);
  // Both paths of cycle() ran: the one-call path for most of the 4 s of
  // straight driving, the two steps for the start from rest, the turn in
  // place, the coast and near the walls.
  std::printf("fast_cycle_inline() took %llu of %ld cycles\n", (unsigned long long)fast.fast_cycles(),
              cycles_for(4.2));
  EXPECT_GT(fast.fast_cycles(), uint64_t(cycles_for(2.0)));
  EXPECT_LT(fast.fast_cycles(), uint64_t(cycles_for(4.2)) - uint64_t(cycles_for(0.2)));
}

}  // namespace
}  // namespace sim

}  // namespace glint
