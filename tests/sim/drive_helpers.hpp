// Helpers for the motor and drive tests: the nominal robot from
// sim/physics.toml and the paper's phase scheme (Fig. 3, eq. 5) around
// Drive::step, as the robot integrator calls it.
#pragma once

#include <cmath>

#include "glint/phase_scheduler.hpp"
#include "glint/sim/drive.hpp"
#include "glint/sim/profiles.hpp"

namespace glint {
namespace sim {
namespace test {

// 70 and 35 ticks of the 250 kHz timer: 280 µs motion, 140 µs measurement.
constexpr double kMotionS = double(PaperTiming::kMotionTicks) / PaperTiming::kTimerHz;
constexpr double kMeasureS = double(PaperTiming::kMeasurementTicks) / PaperTiming::kTimerHz;
constexpr double kCycleS = kMotionS + kMeasureS;
// One wheel is sampled every other cycle: 250000 / (2 * 105) = 1190.476 Hz.
constexpr double kSampleHz = 1.0 / (2.0 * kCycleS);
constexpr double kPerimeterM = M_PI * 0.0115;  // 36.128 mm (paper eq. 2)

/// The nominal robot: both motors the nominal motor of physics.toml, cold,
/// without glue; warming off unless a test turns it on.
inline Drive::Params nominal_params() {
  const Physics& ph = physics_defaults();
  Drive::Params p;
  p.motor[0] = p.motor[1] = ph.motor;
  p.motor[0].warm_gain = p.motor[1].warm_gain = 0.0;
  p.motor[0].glue_nm = p.motor[1].glue_nm = 0.0;
  p.contact = ph.contact;
  p.body = ph.body;
  p.imu = ph.imu;
  return p;
}

/// An open floor: no walls, nothing to hit.
inline Arena open_floor() { return Arena::open(100.0); }

/// `cycles` scheduler cycles: motion phase (bridges on if `driven`), then
/// the measurement phase (bridges off).
inline void run(Drive& d, double pwm_l, double pwm_r, long cycles, const Arena& a, bool driven = true) {
  const double pwm[2] = {pwm_l, pwm_r};
  for (long c = 0; c < cycles; ++c) {
    d.step(kMotionS, pwm, driven, a);
    d.step(kMeasureS, pwm, false, a);
  }
}

inline long cycles_for(double seconds) { return long(std::lround(seconds / kCycleS)); }

/// Mean wheel-0 rim speed (m/s) over `window_s` after `settle_s` of driving
/// both wheels at `duty` under the phase scheme, from rest, nominal robot.
inline double steady_speed(const Drive::Params& p, double duty, double settle_s = 1.5, double window_s = 0.5) {
  Drive d;
  d.init(p, Pose{}, 1, 0);
  const Arena a = open_floor();
  run(d, duty, duty, cycles_for(settle_s), a);
  const double a0 = d.wheel_angle(0);
  const long n = cycles_for(window_s);
  run(d, duty, duty, n, a);
  return (d.wheel_angle(0) - a0) * 0.5 * p.body.wheel_diameter_m / (double(n) * kCycleS);
}

/// The duty that gives the steady speed v (m/s): bisection (speed rises with duty).
inline double duty_for_speed(const Drive::Params& p, double v) {
  double lo = 0.0, hi = 1.0;
  for (int i = 0; i < 30; ++i) {
    const double mid = 0.5 * (lo + hi);
    (steady_speed(p, mid) < v ? lo : hi) = mid;
  }
  return 0.5 * (lo + hi);
}

}  // namespace test
}  // namespace sim
}  // namespace glint
