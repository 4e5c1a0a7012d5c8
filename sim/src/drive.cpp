// The mechanics of one robot (see drive.hpp): two motors, wheel-ground
// contact, differential-drive body, arena contact, inertial reference.
//
// Model (SI units; wheel quantities as rim speeds u = omega * r and forces at
// the rim, the body as the speeds c of its two wheel contact points):
//
//   electrical  L di/dt = d V - R i - k omega      (bridge on: PWM duty d averaged
//                                                    over the phase, slow decay)
//               bridge off: the current decays through the freewheel diodes
//               against the supply to 0 and stays 0 (coast, no braking)
//   wheel       (J/r^2) du/dt = k i / r - (b/r^2) u - Fc(u) - F_contact
//   body        M dc/dt = F_contact - slide friction - loads   (M: mass and yaw
//               inertia in contact-point coordinates)
//   contact     gripping: c = T u (T = identity, or the rot_scrub map while
//               turning in place), as long as the needed force stays within
//               mu_static N; slipping: force mu_kinetic N against the slip,
//               until the slip speed changes sign.
//
// One step of length h: the current is the exact exponential solution of the
// electrical equation with omega held at its end-of-step value (tau_e << h,
// so this is the accurate choice); the mechanics are backward Euler in all
// speeds at once (one 4x4 linear solve reduced to two 2x2 ones), which is
// unconditionally stable for the stiff parts (a light wheel: tau ~ 2 ms; the
// gripping contact) and exact in the steady state. Two paths:
//   fast     both wheels grip on open floor, every speed above kFastV: each
//            Coulomb force keeps its sign over the step, so it is a constant
//            force, and the system matrix (wheels + body) is fixed per step
//            size and bridge state: its inverse is precomputed;
//   general  anything else (starting, stopping, slip, a held wheel, walls,
//            objects, turning in place with scrub): Coulomb friction is
//            linearised around the step's start speed (F sgn(u) ~ F u' /
//            max(|u|, v_lin)), which cannot overshoot zero and gives the
//            breakaway torque at rest (|u| < v_lin); the contact's grip/slip
//            state and one-sided obstacles are iterated (<= 5 solves).
// The pose integrates the exact arc of the step's constant (v, yaw rate).
// Per step (Drive::motion_step / measurement_step) the fast path runs
// without side effects, both wheels as SSE2 lane pairs; anything else falls
// back to the full step, which gives the same bits. A driven cycle on open
// floor takes fast_cycle_inline() instead: both steps' fast paths in one
// call (the same wheels, the pose as one arc per cycle); it and the
// lane-pair pieces it shares with the steps are in drive_fast.hpp, inlined
// into the robot's per-cycle loop (Drive::cycle_inline()). Cost: callgrind
// on `build/host/bench/sim_bench --benchmark_filter=OneRobot
// --benchmark_min_time=0.001` prints World::run_until's instructions for 60
// robot-seconds (127.0 M at this writing, of which the fast path is the
// largest part).
#include <algorithm>
#include <cmath>

#include "glint/phase_scheduler.hpp"
#include "glint/sim/drive.hpp"
#include "glint/sim/exact_floor.hpp"
#include "drive_fast.hpp"

namespace glint {
namespace sim {

using namespace simd2;

namespace {

constexpr double kG = 9.80665;        // m/s^2
constexpr double kVLin = 1e-4;        // m/s: Coulomb regularisation speed (creep below breakaway < 0.1 mm/s)
constexpr double kEpsStick = 1e-9;    // m/s: gripping contact stiffness mu_s N / kEpsStick (creep < 1 nm/s)
constexpr double kWallC = 1e5;        // N s/m: a wall's (one-sided) damping of forward motion
constexpr double kBlocked = 1e15;     // kg/s: a held wheel's "inertia"
constexpr double kWallSin = 0.17364817766693033;  // sin 10°: heading into a wall by more: stopped

// The phase scheme's fixed steps (paper eq. 5: 70 and 35 ticks of 250 kHz).
constexpr double kMotionS = double(PaperTiming::kMotionTicks) / PaperTiming::kTimerHz;
constexpr double kMeasureS = double(PaperTiming::kMeasurementTicks) / PaperTiming::kTimerHz;

// 2x2 helpers (row-major).
typedef Drive::M2 M2;
inline M2 inv(const M2& m) {
  const double r = 1.0 / (m.a * m.d - m.b * m.c);
  return {m.d * r, -m.b * r, -m.c * r, m.a * r};
}
inline M2 mul(const M2& x, const M2& y) {
  return {x.a * y.a + x.b * y.c, x.a * y.b + x.b * y.d, x.c * y.a + x.d * y.c, x.c * y.b + x.d * y.d};
}

// x - ln(1 + x) for the diode decay (a series for small x).
inline double x_minus_log1p(double x) {
  if (x < 0.5) {  // sum (-1)^n x^n / n from n = 2 to 9: relative error < 1e-3 (of a ~1 % effect)
    return x * x * (0.5 - x * (1.0 / 3 - x * (0.25 - x * (0.2 - x * (1.0 / 6 - x * (1.0 / 7 - x * (0.125 - x / 9)))))));
  }
  return x - std::log1p(x);
}

}  // namespace

// --------------------------------------------------------------------------
void read_params(ParamTable& t, ContactParams& p) {
  t.get("mu_static", p.mu_static, 0.0, 5.0);
  t.get("mu_kinetic", p.mu_kinetic, 0.0, 5.0);
  t.get("rot_scrub", p.rot_scrub, 0.0, 0.5);
  t.get("rot_scrub_sigma", p.rot_scrub_sigma, 0.0, 0.5);
  t.get("slide_mu", p.slide_mu, 0.0, 5.0);
  t.get("slide_load_frac", p.slide_load_frac, 0.0, 0.95);
  t.get("slide_lever_m", p.slide_lever_m, 0.0, 0.1);
  if (p.mu_kinetic > p.mu_static) t.fail("mu_kinetic", "must be <= mu_static");
  t.finish();
}

void read_params(ParamTable& t, BodyParams& p) {
  t.get("mass_kg", p.mass_kg, 1e-4, 10.0);
  t.get("wheel_base_m", p.wheel_base_m, 1e-3, 1.0);
  t.get("wheel_diameter_m", p.wheel_diameter_m, 1e-4, 0.5);
  t.get("radius_m", p.radius_m, 1e-3, 1.0);
  t.get("inertia_kgm2", p.inertia_kgm2, 1e-12, 1.0);
  t.finish();
}

void read_params(ParamTable& t, ImuParams& p) {
  t.get("gyro_noise_rad_s", p.gyro_noise_rad_s, 0.0, 10.0);
  t.get("gyro_bias_rad_s", p.gyro_bias_rad_s, 0.0, 10.0);
  t.get("gyro_scale_sigma", p.gyro_scale_sigma, 0.0, 0.5);
  t.finish();
}

// --------------------------------------------------------------------------
void Drive::init(const Params& p, const Pose& start, uint64_t seed, uint64_t robot_index) {
  *this = Drive();
  p_ = p;
  const BodyParams& b = p_.body;
  r_ = 0.5 * b.wheel_diameter_m;
  inv_r_ = 1.0 / r_;
  inv_r2_[0] = inv_r2_[1] = inv_r_;
  inv_b_ = 1.0 / b.wheel_base_m;
  const double weight = b.mass_kg * kG;
  n_wheel_ = 0.5 * (1.0 - p_.contact.slide_load_frac) * weight;
  f_slide_ = p_.contact.slide_mu * p_.contact.slide_load_frac * weight;
  ns_ = p_.contact.mu_static * n_wheel_;
  ns2_[0] = ns2_[1] = ns_;
  nk_ = p_.contact.mu_kinetic * n_wheel_;
  f_slide_lev2_ = f_slide_ * p_.contact.slide_lever_m * p_.contact.slide_lever_m;
  lev2_b2_ = p_.contact.slide_lever_m * p_.contact.slide_lever_m * inv_b_ * inv_b_;
  // Kinetic energy 1/2 m v^2 + 1/2 I w^2 with v = (cL + cR)/2, w = (cR - cL)/B.
  const double m4 = 0.25 * b.mass_kg, ib = b.inertia_kgm2 * inv_b_ * inv_b_;
  mb_[0][0] = mb_[1][1] = m4 + ib;
  mb_[0][1] = mb_[1][0] = m4 - ib;
  for (int w = 0; w < 2; ++w) {
    const MotorParams& m = p_.motor[w];
    const double R = m.r_ohm + m.supply_r_ohm;
    mw_[w] = m.j_kgm2 * inv_r_ * inv_r_;
    inv_rr_[w] = 1.0 / R;
    k_r_[w] = m.k_vs * inv_r_;
    visc_r2_[w] = m.viscous_nms * inv_r_ * inv_r_;
    coul_r_[w] = m.coulomb_nm * inv_r_;
    stat_v_[w] = m.static_factor / kVLin;
    visc_now_[w] = visc_r2_[w];
    supply_v_[w] = m.supply_v;
    tau_d_[w] = m.l_h * inv_rr_[w];
    // Warming lowers the gearbox's viscous friction (grease). Under the phase
    // scheme the steady wheel speed is
    //   omega = (d V - phi R tau_c / k) / (k (1 + alpha)),  alpha = phi R b / k^2,
    // phi = cycle / effective driven time (1.5 for a 2/3 duty, slightly more
    // for the current's rise time), so lowering b by the factor s raises the
    // speed by (1 + alpha) / (1 + s alpha) at every duty: s is chosen so
    // that this is 1 + warm_gain (s is clamped to [0, 1]: a motor with too
    // little viscous friction cannot reach a large gain).
    const double tau_e = m.l_h / R;
    const double g_on = tau_e / kMotionS * (1.0 - std::exp(-kMotionS / tau_e));
    const double phi = (kMotionS + kMeasureS) / (kMotionS * (1.0 - g_on));
    const double alpha = phi * R * m.viscous_nms / (m.k_vs * m.k_vs);
    double s = 1.0;
    if (alpha > 0) s = ((1.0 + alpha) / (1.0 + m.warm_gain) - 1.0) / alpha;
    visc_warm_[w] = std::max(0.0, std::min(1.0, s));
    glue_now_[w] = m.glue_nm;
    glue_c_[w] = m.glue_angle_rad;
    glue_min_[w] = 1e-3 * m.coulomb_nm;
    glue_lo_[w] = m.glue_nm == 0.0 ? -HUGE_VAL : 0.0;  // (0, 0): not known yet
    glue_hi_[w] = m.glue_nm == 0.0 ? HUGE_VAL : 0.0;
  }
  pose_ = start;
  gyro_theta_ = start.theta;
  cos_ = std::cos(start.theta);
  sin_ = std::sin(start.theta);
  contact_rng_ = Rng(seed, robot_index, Stream::Contact);
  scrub_ = p_.contact.rot_scrub;
  imu_rng_ = Rng(seed, robot_index, Stream::Imu);
  gyro_bias_ = p_.imu.gyro_bias_rad_s * imu_rng_.normal();
  gyro_scale_ = p_.imu.gyro_scale_sigma * imu_rng_.normal();
}

inline const Drive::StepConsts& Drive::consts(double h) {
  if (cache_[0].h == h) return cache_[0];
  if (cache_[1].h == h) return cache_[1];
  return fill_consts(h);
}

const Drive::StepConsts& Drive::fill_consts(double h) {
  StepConsts& c = cache_[cache_next_];
  cache_next_ ^= 1;
  c.h = h;
  c.visc_version = -1;  // the fast-path inverses follow on first use
  c.inv_h = 1.0 / h;
  c.hh[0] = c.hh[1] = h;
  c.inv_hh[0] = c.inv_hh[1] = c.inv_h;
  for (int w = 0; w < 2; ++w) {
    const MotorParams& m = p_.motor[w];
    const double R = m.r_ohm + m.supply_r_ohm, tau_e = m.l_h / R;
    c.e_el[w] = std::exp(-h / tau_e);
    c.g_el[w] = (1.0 - c.e_el[w]) * tau_e / h;
    c.de_on[w] = (1.0 - c.g_el[w]) * k_r_[w] * k_r_[w] / R;
    c.ae_v[w] = (1.0 - c.g_el[w]) * k_r_[w] * m.supply_v / R;
    c.ae_i[w] = c.g_el[w] * k_r_[w];
    c.mw_h[w] = mw_[w] / h;
  }
  for (int i = 0; i < 2; ++i)
    for (int j = 0; j < 2; ++j) c.mb_h[i][j] = mb_[i][j] / h;
  c.mb_d[0] = c.mb_h[0][0];
  c.mb_d[1] = c.mb_h[1][1];
  c.mb_o[0] = c.mb_h[0][1];
  c.mb_o[1] = c.mb_h[1][0];
  return c;
}

double Drive::stall_current(int w, double pwm) const {
  return std::fabs(pwm) * p_.motor[w].supply_v * inv_rr_[w];
}

// Backward-Euler solve of wheels + body for one step:
//   wheels  W u' - T K (c' - T u') = wr - f     (W diagonal; f: slip forces on the body, T = I then)
//   body    Mq c' + K (c' - T u')  = bq + f
// with K = diag(gripping stiffness). Eliminating c' leaves a 2x2 system in u'.
void Drive::solve(const double wdiag[2], const double wrhs[2], const double mq[2][2], const double bq[2],
                  const double kst[2], const double fslip[2], double sigma, double u[2], double c[2]) const {
  const M2 T = {1.0 - 0.5 * sigma, 0.5 * sigma, 0.5 * sigma, 1.0 - 0.5 * sigma};
  const M2 Mq = {mq[0][0], mq[0][1], mq[1][0], mq[1][1]};
  const M2 Q = {Mq.a + kst[0], Mq.b, Mq.c, Mq.d + kst[1]};
  const M2 Qi = inv(Q);
  const double b0 = bq[0] + fslip[0], b1 = bq[1] + fslip[1];
  // Z = K Q^-1; K - K Q^-1 K = Z Mq (no cancellation of the stiff terms).
  const M2 Z = {kst[0] * Qi.a, kst[0] * Qi.b, kst[1] * Qi.c, kst[1] * Qi.d};
  const M2 TZ = mul(T, Z);
  const M2 S0 = mul(mul(TZ, Mq), T);
  const M2 S = {wdiag[0] + S0.a, S0.b, S0.c, wdiag[1] + S0.d};
  const double r0 = wrhs[0] - fslip[0] + TZ.a * b0 + TZ.b * b1;
  const double r1 = wrhs[1] - fslip[1] + TZ.c * b0 + TZ.d * b1;
  const M2 Si = inv(S);
  u[0] = Si.a * r0 + Si.b * r1;
  u[1] = Si.c * r0 + Si.d * r1;
  const double tu0 = T.a * u[0] + T.b * u[1], tu1 = T.c * u[0] + T.d * u[1];
  const double e0 = b0 + kst[0] * tu0, e1 = b1 + kst[1] * tu1;
  c[0] = Qi.a * e0 + Qi.b * e1;
  c[1] = Qi.c * e0 + Qi.d * e1;
}

// Bridge off, current i0 != 0 (wheel w): the current flows on through the
// freewheel diodes into the supply (terminal voltage -V sgn(i)) until it
// reaches 0. Returns the drive force at the rim (mean over the step); the
// current at the end of the step in i_end.
inline double Drive::diode_force(int w, const StepConsts& K, double h, double i0, double& i_end) const {
  const MotorParams& m = p_.motor[w];
  const double s = i0 > 0 ? 1.0 : -1.0, a = std::fabs(i0);
  const double drive = std::max(1e-6, m.supply_v + s * k_r_[w] * u_[w]);  // V + back-EMF, > 0
  const double tau = tau_d_[w], iv = drive * inv_rr_[w];
  const double end = -iv + (a + iv) * K.e_el[w];
  double q;  // charge through the motor over the step (along i0)
  if (end > 0) {
    q = -iv * h + (a + iv) * tau * (1.0 - K.e_el[w]);
    i_end = s * end;
  } else {
    q = tau * iv * x_minus_log1p(a / iv);
  }
  return k_r_[w] * s * q * K.inv_h;
}

// The glue residue's extra friction over its arc, added to the Coulomb
// forces fc (a faded-out residue is dropped). A wheel found outside its arc
// gets the open interval of wheel angles up to the neighbouring arcs' edges
// (less kGlueMargin) as glue_lo_/glue_hi_: inside it the computation below
// gives |x| >= 1 (no friction) and is skipped, here and in glue_outside().
// (Sound: the interval's ends and the computed x are within 1e-9 rad of
// their exact values while |angle| < kGlueMaxAngle, 1e6 rad = 160,000 turns;
// beyond that no interval is kept.) A wheel without residue has the whole
// line; update_slow() empties the interval of a residue that has faded
// below glue_min_, so that the next call drops it, as before.
void Drive::glue_friction(double (&fc)[2]) {
  constexpr double kGlueMargin = 1e-7, kGlueMaxAngle = 1e6;
  for (int w = 0; w < 2; ++w) {
    if (glue_now_[w] == 0.0) continue;
    const MotorParams& m = p_.motor[w];
    if (glue_now_[w] < 1e-3 * m.coulomb_nm) {
      glue_now_[w] = 0.0;  // faded out
      glue_lo_[w] = -HUGE_VAL;
      glue_hi_[w] = HUGE_VAL;
    } else if (!(angle_[w] > glue_lo_[w] && angle_[w] < glue_hi_[w])) {
      double dphi = angle_[w] - glue_c_[w];
      const double k = exact_floor(dphi * (0.5 / M_PI) + 0.5);
      dphi -= 2.0 * M_PI * k;  // to [-pi, pi)
      const double x = 2.0 * dphi / m.glue_arc_rad;
      if (x > -1.0 && x < 1.0) {
        fc[w] += glue_now_[w] * inv_r_ * (1.0 - x * x);
      } else if (std::fabs(angle_[w]) < kGlueMaxAngle) {
        // Between the arc centred at glue_c_ + 2 pi k and the next one
        // (dphi >= 0) or the previous one.
        const double half = 0.5 * m.glue_arc_rad, c = glue_c_[w] + 2.0 * M_PI * (dphi >= 0.0 ? k : k - 1.0);
        glue_lo_[w] = c + half + kGlueMargin;
        glue_hi_[w] = c + 2.0 * M_PI - half - kGlueMargin;
      }
    }
  }
}

void Drive::step(double h, const double pwm[2], bool bridges_on, const Arena& arena) {
  const StepConsts& K = consts(h);
  if (bridges_on) {
    step_phase<true>(K, h, pwm, arena);
  } else {
    step_phase<false>(K, h, pwm, arena);
  }
}


void Drive::motion_step(double h, const double pwm[2], bool bridges_on, const Arena& arena) {
  const StepConsts& K = consts(h);
  if (bridges_on) {
    double duty[2];
    bool on[2];
    preamble<true>(h, pwm, duty, on);
    if (!(on[0] && on[1] && duty[0] != 0.0 && duty[1] != 0.0 && fast_step<true>(K, h, duty, arena)))
      body<true>(K, h, duty, on, arena);
  } else {
    step_phase<false>(K, h, pwm, arena);
  }
}

void Drive::measurement_step(double h, const double pwm[2], const Arena& arena) {
  const StepConsts& K = consts(h);
  double duty[2];
  bool on[2];
  preamble<false>(h, pwm, duty, on);
  if (!fast_step<false>(K, h, duty, arena)) body<false>(K, h, duty, on, arena);
}

template <bool On>
void Drive::step_phase(const StepConsts& K, double h, const double pwm[2], const Arena& arena) {
  double duty[2];
  bool on[2];
  preamble<On>(h, pwm, duty, on);
  body<On>(K, h, duty, on, arena);
}

// The bookkeeping at the start of every step: duties, bridge states, the
// warming clock, the slow updates, a new manoeuvre's scrub draw.
template <bool On>
inline void Drive::preamble(double h, const double pwm[2], double duty[2], bool on[2]) {
  duty[0] = On ? clamp1(pwm[0]) : 0.0;
  duty[1] = On ? clamp1(pwm[1]) : 0.0;
  // A wheel's bridge conducts while driven, or while braking in the motion
  // phase (both low-side switches on: the motor shorted, duty 0).
  on[0] = duty[0] != 0.0 || (On && brake_[0]);
  on[1] = duty[1] != 0.0 || (On && brake_[1]);
  // Warming clock: a wheel is "driven" in a cycle whose motion phase drove
  // it; the measurement phase that follows belongs to the same cycle. The
  // warmth, the glue fade and the viscous friction follow every kSlowSteps
  // steps (exactly: the accumulated driven / idle time enters the exponentials).
  if (On) {
    driven_[0] = duty[0] != 0.0;
    driven_[1] = duty[1] != 0.0;
  } else if (!last_on_) {
    driven_[0] = driven_[1] = false;
  }
  last_on_ = On;
  {
    for (int w = 0; w < 2; ++w) {
      if (driven_[w]) {
        run_s_[w] += h;
        acc_drv_[w] += h;
      } else {
        acc_idle_[w] += h;
      }
    }
  }
  if (++slow_count_ >= kSlowSteps) update_slow();

  // A new command pattern; a turning manoeuvre (wheels commanded in opposite
  // directions) draws its own scrub fraction.
  if (On && (duty[0] != last_duty_[0] || duty[1] != last_duty_[1])) {
    last_duty_[0] = duty[0];
    last_duty_[1] = duty[1];
    fast_pwm_[0] = fast_pwm_[1] = NAN;  // (fast_cycle_inline() checks the PWM anew)
    const int pattern = ((duty[0] > 0) - (duty[0] < 0)) * 3 + ((duty[1] > 0) - (duty[1] < 0));
    if (pattern != manoeuvre_ && pattern != 0) {
      manoeuvre_ = pattern;
      if (duty[0] * duty[1] < 0.0) {
        const ContactParams& cp = p_.contact;
        scrub_ = std::max(0.0, std::min(0.5, cp.rot_scrub + cp.rot_scrub_sigma * contact_rng_.normal()));
      }
    }
  }

}

// The step after the preamble: electrical drive, the solve (fast or
// general path), the commit and the pose.
template <bool On>
void Drive::body(const StepConsts& K, double h, const double duty[2], const bool on[2], const Arena& arena) {
  const double rr = p_.body.radius_m;
  // ---- wheels: electrical drive (ae: force at the rim; de: back-EMF
  // damping, implicit in u', only on while the bridge conducts) and the
  // rim's Coulomb + glue friction fc.
  const v2 vi0 = ld(i_), vu0 = ld(u_);
  v2 vae = splat(0.0), voff_end = splat(0.0);
  const bool both_on = On && on[0] && on[1];
  if (both_on) {
    // Bridge on: i(t) = i_ss + (i0 - i_ss) e^{-t/tau_e}, i_ss = (dV - k u'/r)/R.
    // (Braking: d = 0 with the bridge on, the motor shorted.)
    // Mean over the step: (1-g) i_ss + g i0 (implicit in u').
    vae = ld(K.ae_v) * ld(duty) + ld(K.ae_i) * vi0;
  } else if (!On && i_[0] != 0.0 && i_[1] != 0.0) {
    // Both bridges off, both currents decaying through the diodes: the
    // usual measurement phase (diode_pair(); otherwise diode_force() per wheel).
    double dp[2];
    if (diode_pair(K, dp)) {
      vae = ld(dp);
    } else {
      for (int w = 0; w < 2; ++w) {
        double e = 0.0;
        vae[w] = diode_force(w, K, h, i_[w], e);
        voff_end[w] = e;
      }
    }
  } else {
    for (int w = 0; w < 2; ++w) {
      if (on[w]) {
        vae[w] = K.ae_v[w] * duty[w] + K.ae_i[w] * i_[w];
      } else if (i_[w] != 0.0) {
        double e = 0.0;
        vae[w] = diode_force(w, K, h, i_[w], e);
        voff_end[w] = e;
      }
    }
  }
  v2 vfc = ld(coul_r_);
  if (glue_now_[0] != 0.0 || glue_now_[1] != 0.0) {
    double fc[2];
    st(fc, vfc);
    glue_friction(fc);
    vfc = ld(fc);
  }

  // ---- body: the sliding supports' Coulomb friction acts against the
  // support's velocity (v, w lever): force f v/|vel| and yaw torque
  // f lever (w lever)/|vel|.
  const double v0 = 0.5 * (c_[0] + c_[1]), w0 = (c_[1] - c_[0]) * inv_b_;
  const double lev = p_.contact.slide_lever_m;
  const double vel = std::sqrt(v0 * v0 + w0 * w0 * lev * lev);

  // ---- solve.
  v2 vu, vc;
  const double px = pose_.x, py = pose_.y;
  const bool near_wall =
      arena.walls && std::min(std::min(px, arena.width_m - px), std::min(py, arena.height_m - py)) - rr <= kTouch;
  const double umin = std::min(std::fabs(u_[0]), std::fabs(u_[1]));
  bool general = (slip_[0] | slip_[1] | int(blocked_[0]) | int(blocked_[1])) != 0 || near_wall ||
                 !arena.objects.empty() || umin < kFastV || vel < kFastV || (u_[0] * u_[1] < 0.0 && scrub_ > 0) ||
                 (extra_load_ > 0 && std::fabs(v0) < kFastV);
  const v2 vc0 = ld(c_);
  if (!general) {
    // The fast path: both wheels grip (c = u) on open floor, well away from
    // rest, so every Coulomb force keeps its sign over the step and is a
    // constant force; the system matrix (W + Mb/h) is then fixed per step
    // size and bridge state, its inverse precomputed.
    if (K.visc_version != visc_version_) refresh_inverse(const_cast<StepConsts&>(K));
    const M2& A = K.ainv[int(on[0]) | int(on[1]) << 1];
    const double sv = v0 > 0 ? 1.0 : -1.0;
    const double iv = 1.0 / vel;
    const double fv = f_slide_ * v0 * iv + extra_load_ * sv, mt = f_slide_lev2_ * w0 * iv;
    const double mtb = mt * inv_b_;
    const v2 fb = {0.5 * fv - mtb, 0.5 * fv + mtb};  // friction on the body, c coords
    // Mb/h by columns: (Mb/h) x = col0 x0 + col1 x1.
    const v2 mb_c0 = {K.mb_h[0][0], K.mb_h[1][0]}, mb_c1 = {K.mb_h[0][1], K.mb_h[1][1]};
    const v2 bq = mb_c0 * splat(vc0[0]) + mb_c1 * splat(vc0[1]);
    const v2 sfc = sel(vu0 > 0.0, vfc, -vfc);
    const v2 r = ld(K.mw_h) * vu0 + vae - sfc + bq - fb;
    vu = v2{A.a, A.c} * splat(r[0]) + v2{A.b, A.d} * splat(r[1]);
    vc = vu;
    // The grip forces on the body, F = Mb/h (c' - c) + friction, within
    // static friction? And no wheel through zero (then Coulomb changes sign)?
    const v2 dc = vc - vc0;
    const v2 f = mb_c0 * splat(dc[0]) + mb_c1 * splat(dc[1]) + fb;
    if (any(vabs(f) > splat(ns_)) || any(vu * vu0 <= 0.0)) {
      general = true;  // solved again below, with the full contact model
    }
  }
  if (general) {
    // Every Coulomb force linearised around the start speed (implicit: it
    // cannot overshoot zero; breakaway below kVLin), the contact with its
    // grip/slip state, obstacles and loads.
    double wd[2], wr[2];
    for (int w = 0; w < 2; ++w) {
      const double de = on[w] ? K.de_on[w] : 0.0;
      const double au = std::fabs(u_[w]);
      const double cc = au < kVLin ? vfc[w] * stat_v_[w] : vfc[w] / au;  // at rest: breakaway
      wd[w] = K.mw_h[w] + de + visc_now_[w] + cc;
      wr[w] = K.mw_h[w] * u_[w] + vae[w];
    }
    const double cs = f_slide_ / (vel > kVLin ? vel : kVLin);
    const double cv = 0.25 * cs, cw = cs * lev2_b2_;
    double mq[2][2] = {{K.mb_h[0][0] + cv + cw, K.mb_h[0][1] + cv - cw},
                       {K.mb_h[1][0] + cv - cw, K.mb_h[1][1] + cv + cw}};
    const double bq[2] = {K.mb_h[0][0] * c_[0] + K.mb_h[0][1] * c_[1],
                          K.mb_h[1][0] * c_[0] + K.mb_h[1][1] * c_[1]};
    const double dir = std::fabs(v0) > kVLin ? (v0 > 0 ? 1.0 : -1.0)
                                             : double((duty[0] + duty[1] > 0) - (duty[0] + duty[1] < 0));
    double u[2], c[2];
    solve_general(wd, wr, mq, bq, dir, arena, u, c);
    vu = ld(u);
    vc = ld(c);
  }

  // ---- commit: wheels, currents, energy.
  double au[2], ac[2];
  st(au, vu);
  st(ac, vc);
  if (both_on) {
    commit_driven(K, duty, au);
  } else if (!On) {
    st(i_, voff_end);
  } else {
    for (int w = 0; w < 2; ++w) {
      if (on[w]) {
        const double vs = p_.motor[w].supply_v;
        const double iss = (duty[w] * vs - k_r_[w] * vu[w]) * inv_rr_[w];
        const double g = K.g_el[w];
        const double imean = (1.0 - g) * iss + g * i_[w];
        energy_[w] += vs * duty[w] * imean * h;
        i_[w] = iss + (i_[w] - iss) * K.e_el[w];
      } else {
        i_[w] = voff_end[w];
      }
    }
  }
  commit_wheels(K, au, ac);
  commit_pose(vc[0], vc[1], h, arena);
}

// The fast path of one step when nothing but two gripping wheels on open
// floor is involved and (motion) both bridges drive or (measurement) both
// currents decay through the diodes: exactly body()'s computation in that
// case. Returns false, having changed nothing, when body() is needed.
template <bool On>
inline bool Drive::fast_step(const StepConsts& K, double h, const double duty[2], const Arena& arena) {
  if (irregular_ || !arena.objects.empty()) return false;
  const v2 vi0 = ld(i_);
  v2 vae;
  if (On) {
    vae = ld(K.ae_v) * ld(duty) + ld(K.ae_i) * vi0;
  } else {
    double dp[2];
    if (i_[0] == 0.0 || i_[1] == 0.0 || !diode_pair(K, dp)) return false;
    vae = ld(dp);
  }
  const double v0 = 0.5 * (c_[0] + c_[1]), w0 = (c_[1] - c_[0]) * inv_b_;
  const double lev = p_.contact.slide_lever_m;
  const double vel = std::sqrt(v0 * v0 + w0 * w0 * lev * lev);
  const double rr = p_.body.radius_m, px = pose_.x, py = pose_.y;
  if (arena.walls && std::min(std::min(px, arena.width_m - px), std::min(py, arena.height_m - py)) - rr <= kTouch)
    return false;
  if (std::min(std::fabs(u_[0]), std::fabs(u_[1])) < kFastV || vel < kFastV || (u_[0] * u_[1] < 0.0 && scrub_ > 0))
    return false;
  if (K.visc_version != visc_version_) refresh_inverse(const_cast<StepConsts&>(K));
  double ae[2], au[2];
  st(ae, vae);
  if (!fast_solve(K, On ? 3 : 0, ae, u_, c_, v0, w0, vel, glue_now_[0] != 0.0 || glue_now_[1] != 0.0, au)) return false;
  // Commit (as body(); gripping: the contact points move with the rims).
  if (On) {
    commit_driven(K, duty, au);
  } else {
    st(i_, splat(0.0));
  }
  commit_wheels(K, au, au);
  commit_pose(au[0], au[1], h, arena);
  return true;
}

void Drive::cycle(double h_motion, double h_measure, const double pwm[2], bool bridges_on, const Arena& arena) {
  cycle_inline(h_motion, h_measure, pwm, bridges_on, arena);
}

// fast_cycle_inline()'s rare ends, out of line: the motion step's pose, then
// the measurement step by the step functions (its preamble too, or, when
// fast_cycle_inline() did that bookkeeping already, body<false>() alone).
void Drive::finish_cycle(const double um[2], double hm, double hs, const double pwm[2], bool with_preamble,
                         const Arena& arena) {
  commit_pose(um[0], um[1], hm, arena);
  if (with_preamble) {
    measurement_step(hs, pwm, arena);
    return;
  }
  const double duty0[2] = {0.0, 0.0};
  const bool on0[2] = {false, false};
  body<false>(consts(hs), hs, duty0, on0, arena);
}

// The pose: the exact arc of constant (v, w) over the step; walls, objects, time.
inline void Drive::commit_pose(double c0, double c1, double h, const Arena& arena) {
  const double rr = p_.body.radius_m;
  const double vc[2] = {c0, c1};
  // ---- pose: the exact arc of constant (v, w) over the step (arc()).
  v_ = 0.5 * (vc[0] + vc[1]);
  w_ = (vc[1] - vc[0]) * inv_b_;
  const double dth = w_ * h, vh = v_ * h;
  arc(vh, dth);

  // ---- arena: walls hold the body; objects are pushed out of it.
  if (arena.walls) {
    pose_.x = std::max(rr, std::min(arena.width_m - rr, pose_.x));
    pose_.y = std::max(rr, std::min(arena.height_m - rr, pose_.y));
  }
  if (!arena.objects.empty()) push_objects(arena);
  t_ += h;
}

void Drive::refresh_inverse(StepConsts& c) const {
  // (W + Mb/h)^-1 for the four bridge states: W = wheel mass / h + back-EMF
  // damping (bridge on) + viscous friction at the present warmth.
  for (int combo = 0; combo < 4; ++combo) {
    const double w0 = c.mw_h[0] + ((combo & 1) ? c.de_on[0] : 0.0) + visc_now_[0];
    const double w1 = c.mw_h[1] + ((combo & 2) ? c.de_on[1] : 0.0) + visc_now_[1];
    c.ainv[combo] = inv(M2{w0 + c.mb_h[0][0], c.mb_h[0][1], c.mb_h[1][0], w1 + c.mb_h[1][1]});
    c.ainv_d[combo][0] = c.ainv[combo].a;
    c.ainv_d[combo][1] = c.ainv[combo].d;
    c.ainv_o[combo][0] = c.ainv[combo].b;
    c.ainv_o[combo][1] = c.ainv[combo].c;
  }
  c.visc_version = visc_version_;
}

void Drive::update_slow() {
  slow_count_ = 0;
  for (int w = 0; w < 2; ++w) {
    const MotorParams& m = p_.motor[w];
    if (acc_drv_[w] > 0) {
      const double e = std::exp(-acc_drv_[w] / m.warm_tau_s);
      warm_[w] = 1.0 - (1.0 - warm_[w]) * e;
      if (glue_now_[w] != 0.0) {
        glue_now_[w] *= std::exp(-acc_drv_[w] / m.glue_fade_s);
        if (glue_now_[w] < glue_min_[w]) glue_lo_[w] = glue_hi_[w] = 0.0;  // glue_friction() drops it
      }
    }
    if (acc_idle_[w] > 0 && warm_[w] > 0) warm_[w] *= std::exp(-acc_idle_[w] / m.cool_tau_s);
    acc_drv_[w] = acc_idle_[w] = 0;
    visc_now_[w] = visc_r2_[w] * (1.0 - warm_[w] * (1.0 - visc_warm_[w]));
  }
  ++visc_version_;
}

void Drive::solve_general(const double wd_in[2], const double wr_in[2], double mq[2][2], const double bq[2],
                          double dir, const Arena& arena, double u[2], double c[2]) {
  double wd[2] = {wd_in[0], wd_in[1]}, wr[2] = {wr_in[0], wr_in[1]};
  for (int w = 0; w < 2; ++w) {
    if (blocked_[w]) {
      wd[w] = kBlocked;
      wr[w] = 0.0;
    }
  }
  auto damp_v = [&mq](double cv) {  // damping cv of the forward speed v = (cL + cR)/2
    const double q = 0.25 * cv;
    mq[0][0] += q;
    mq[0][1] += q;
    mq[1][0] += q;
    mq[1][1] += q;
  };
  // Obstacles: walls touched, objects that cannot give way; loads: objects pushed.
  const double rr = p_.body.radius_m, px = pose_.x, py = pose_.y;
  const double v0 = 0.5 * (c_[0] + c_[1]);
  double load = extra_load_;
  int n_obst = 0;
  double obst[6][2];
  if (arena.walls) {
    if (px - rr <= kTouch) obst[n_obst][0] = -1, obst[n_obst++][1] = 0;
    if (px + rr >= arena.width_m - kTouch) obst[n_obst][0] = 1, obst[n_obst++][1] = 0;
    if (py - rr <= kTouch) obst[n_obst][0] = 0, obst[n_obst++][1] = -1;
    if (py + rr >= arena.height_m - kTouch) obst[n_obst][0] = 0, obst[n_obst++][1] = 1;
  }
  for (size_t j = 0; j < arena.objects.size(); ++j) {
    const Object& o = arena.objects[j];
    double ox = o.x, oy = o.y;
    if (push_.object == int(j)) ox += push_.dx, oy += push_.dy;
    const double dx = ox - px, dy = oy - py, d2 = dx * dx + dy * dy, rs = rr + o.radius_m + kTouch;
    if (d2 > rs * rs || d2 == 0.0) continue;
    const double d = std::sqrt(d2), nx = dx / d, ny = dy / d;
    const double hn = cos_ * nx + sin_ * ny;
    if (dir * hn <= 0.0) continue;  // moving away from it
    // One pushed object per robot at a time; an object against a wall in
    // the push direction cannot give way: both are obstacles like a wall.
    bool stuck = push_.object >= 0 && push_.object != int(j);
    if (arena.walls) {
      const double ro = o.radius_m + kTouch;
      if ((ox - ro <= 0 && nx < -0.1) || (ox + ro >= arena.width_m && nx > 0.1) ||
          (oy - ro <= 0 && ny < -0.1) || (oy + ro >= arena.height_m && ny > 0.1))
        stuck = true;
    }
    if (stuck) {
      if (n_obst < 6) obst[n_obst][0] = nx, obst[n_obst++][1] = ny;
    } else {
      // Its sliding friction, against the robot's forward motion (the share
      // along the heading of a push along the contact normal).
      load += o.floor_mu * o.mass_kg * kG * std::fabs(hn);
    }
  }
  if (load > 0) damp_v(load / std::max(std::fabs(v0), kVLin));

  // Turning in place (wheels in opposite directions): the body turns
  // (1 - sigma) of what the wheels roll; sigma = scrub in place, fading to 0
  // when one wheel stands (a pivot on one wheel, or any forward arc, rolls).
  double sigma = 0;
  if (u_[0] * u_[1] < 0.0 && scrub_ > 0 && slip_[0] == 0 && slip_[1] == 0) {
    const double um = std::fabs(u_[0] + u_[1]), ud = std::fabs(u_[1] - u_[0]);
    sigma = scrub_ * (ud - um) / (ud + um);
  }

  bool wall = false;
  for (int iter = 0; iter < 5; ++iter) {
    double kst[2], fs[2];
    for (int w = 0; w < 2; ++w) {
      kst[w] = slip_[w] == 0 ? ns_ / kEpsStick : 0.0;
      fs[w] = slip_[w] == 0 ? 0.0 : -nk_ * slip_[w];
    }
    solve(wd, wr, mq, bq, kst, fs, sigma, u, c);
    bool again = false;
    // Gripping wheels whose needed force exceeds static friction start slipping.
    const double ts = 1.0 - 0.5 * sigma, to = 0.5 * sigma;
    for (int w = 0; w < 2; ++w) {
      if (slip_[w] != 0) continue;
      const double s = c[w] - (ts * u[w] + to * u[1 - w]);
      if (std::fabs(kst[w] * s) > ns_) {
        slip_[w] = s > 0 ? 1 : -1;
        sigma = 0;
        again = true;
      }
    }
    if (!wall && n_obst > 0) {
      const double v1 = 0.5 * (c[0] + c[1]);
      for (int k = 0; k < n_obst; ++k) {
        const double hn = cos_ * obst[k][0] + sin_ * obst[k][1];
        if (std::fabs(hn) > kWallSin && v1 * hn > 0.0) {
          wall = true;
          damp_v(kWallC);
          again = true;
          break;
        }
      }
    }
    if (!again) break;
  }
  // Slipping wheels grip again once the slip speed has reversed.
  for (int w = 0; w < 2; ++w) {
    if (slip_[w] != 0 && (c[w] - u[w]) * slip_[w] <= 0.0) slip_[w] = 0;
    if (blocked_[w]) u[w] = 0.0;
  }
  update_irregular();
}

void Drive::push_objects(const Arena& arena) {
  const double rr = p_.body.radius_m;
  for (size_t j = 0; j < arena.objects.size(); ++j) {
    const Object& o = arena.objects[j];
    const bool mine = push_.object == int(j);
    double ox = o.x + (mine ? push_.dx : 0.0), oy = o.y + (mine ? push_.dy : 0.0);
    double dx = ox - pose_.x, dy = oy - pose_.y;
    const double rs = rr + o.radius_m;
    const double d2 = dx * dx + dy * dy;
    if (d2 >= rs * rs) continue;
    double d = std::sqrt(d2), nx, ny;
    if (d > 0.0) {
      nx = dx / d;
      ny = dy / d;
    } else {
      nx = cos_;
      ny = sin_;
    }
    if (push_.object < 0 || mine) {
      // Push it along the normal; an object held by a wall moves only as far as it can.
      double nxo = ox + nx * (rs - d), nyo = oy + ny * (rs - d);
      if (arena.walls) {
        nxo = std::max(o.radius_m, std::min(arena.width_m - o.radius_m, nxo));
        nyo = std::max(o.radius_m, std::min(arena.height_m - o.radius_m, nyo));
      }
      push_.object = int(j);
      push_.dx += nxo - ox;
      push_.dy += nyo - oy;
      ox = nxo, oy = nyo;
      dx = ox - pose_.x, dy = oy - pose_.y;
      d = std::sqrt(dx * dx + dy * dy);
    }
    if (d < rs - 1e-12) {  // what the object could not give way: the robot stays outside
      const double back = rs - d;
      pose_.x -= nx * back;
      pose_.y -= ny * back;
    }
  }
}

void Drive::set_brake(int wheel, bool brake) { brake_[wheel & 1] = brake; }
void Drive::set_blocked(int wheel, bool blocked) {
  blocked_[wheel & 1] = blocked;
  update_irregular();
}
void Drive::set_extra_load(double force_n) {
  extra_load_ = std::max(0.0, force_n);
  update_irregular();
}
void Drive::update_irregular() {
  irregular_ = (slip_[0] | slip_[1] | int(blocked_[0]) | int(blocked_[1])) != 0 || extra_load_ > 0;
}

double Drive::ground_travel(int w) const { return ground_[w]; }
bool Drive::slipping(int w) const { return slip_[w] != 0; }
double Drive::motor_current(int w) const { return i_[w]; }
double Drive::energy_j() const { return energy_[0] + energy_[1]; }
double Drive::running_time_s(int w) const { return run_s_[w]; }
const Pose& Drive::pose() const { return pose_; }
double Drive::speed_m_s() const { return v_; }
double Drive::yaw_rate() const { return w_; }

double Drive::gyro_rate() {
  // A rate gyro with its anti-alias filter: it reports the mean yaw rate
  // since the previous reading (the body's rate ripples with the phase
  // scheme at the reading rate itself), with scale error, bias and noise.
  const double dt = t_ - gyro_t_;
  const double mean = dt > 0 ? (pose_.theta - gyro_theta_) / dt : w_;
  // gyro_noise_rad_s is the noise of one reading at the reference rate of
  // 2381 Hz (one per scheduler cycle); the mean over a longer interval dt
  // averages white noise down by sqrt(dt_ref / dt), so the heading's random
  // walk is the same however often the caller reads.
  constexpr double kRefDt = 105.0 / 250000.0;
  const double noise = dt > 0 ? p_.imu.gyro_noise_rad_s * std::sqrt(kRefDt / dt) : p_.imu.gyro_noise_rad_s;
  const double rate = (1.0 + gyro_scale_) * mean + gyro_bias_ + noise * imu_rng_.normal();
  gyro_heading_ += rate * dt;
  gyro_t_ = t_;
  gyro_theta_ = pose_.theta;
  return rate;
}
double Drive::gyro_heading() const { return gyro_heading_; }
ObjectPush Drive::push() const { return push_; }
void Drive::clear_push() { push_ = ObjectPush(); }

}  // namespace sim
}  // namespace glint
