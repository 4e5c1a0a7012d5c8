// drive_fast.hpp (internal to sim/src) — the drive's fast path of the phase
// scheme: Drive::fast_cycle_inline() and the pieces it shares with the step
// functions in drive.cpp (both wheels as SSE2 lane pairs). Included by
// drive.cpp and by robot.cpp, whose per-cycle loop calls Drive::cycle_inline()
// with it inlined (no call, no save and restore of registers per cycle).
#pragma once

#include <algorithm>
#include <cmath>

#include "glint/sim/drive.hpp"

namespace glint {
namespace sim {

namespace simd2 {
constexpr double kTouch = 1e-7;       // m: contact tolerance
constexpr double kFastV = 0.02;       // m/s: above it Coulomb forces keep their sign over a step (fast path)
constexpr int kSlowSteps = 128;       // steps between updates of the warmth (~ 27 ms of the phase scheme)

inline double clamp1(double x) { return x < -1.0 ? -1.0 : (x > 1.0 ? 1.0 : x); }

// Both wheels at once: GCC vector extensions (SSE2 on x86-64, plain scalar
// code elsewhere). Lane w is wheel w. Every lane operation is the IEEE
// operation the scalar code did, in the same order, so the results are the
// same bits; only the instruction count drops.
typedef double v2 __attribute__((vector_size(16)));
typedef long long v2i __attribute__((vector_size(16)));
inline v2 ld(const double* p) {
  v2 r;
  __builtin_memcpy(&r, p, sizeof r);
  return r;
}
inline void st(double* p, v2 x) { __builtin_memcpy(p, &x, sizeof x); }
inline v2 sel(v2i m, v2 a, v2 b) { return (v2)((m & (v2i)a) | (~m & (v2i)b)); }
inline v2 splat(double x) { return v2{x, x}; }
inline v2 swap(v2 x) { return __builtin_shuffle(x, v2i{1, 0}); }
// A comparison's lane masks (all ones or all zeros): on SSE2 both lanes'
// sign bits in one instruction (movmskpd) instead of two moves and an or.
#if defined(__SSE2__)
inline bool all(v2i m) { return __builtin_ia32_movmskpd((v2)m) == 3; }
inline bool any(v2i m) { return __builtin_ia32_movmskpd((v2)m) != 0; }
// b < a ? a : b, lane by lane (maxpd returns its second operand unless the
// first is greater: also for NaN and equal values).
inline v2 vmax(v2 a, v2 b) { return __builtin_ia32_maxpd(a, b); }
#else
inline bool all(v2i m) { return (m[0] & m[1]) != 0; }
inline bool any(v2i m) { return (m[0] | m[1]) != 0; }
inline v2 vmax(v2 a, v2 b) { return sel(b < a, a, b); }
#endif
// Constant pairs. GCC builds a pair of equal constants (splat(0.5), or a
// scalar in a lane-pair expression) as a scalar load and a broadcast
// (movsd + unpcklpd) on SSE2; from a 16-byte object it is one load, or a
// memory operand of the operation that uses it.
struct alignas(16) K2 {
  double v[2];
};
#if defined(__SSE2__)
inline v2 kld(const K2& k) { return __builtin_ia32_loadupd(k.v); }
#else
inline v2 kld(const K2& k) { return ld(k.v); }
#endif
constexpr K2 pair(double x) { return K2{{x, x}}; }
constexpr K2 kOne = pair(1.0), kHalf = pair(0.5), kMinDrive = pair(1e-6);
constexpr K2 kSign = pair(__builtin_bit_cast(double, 0x8000000000000000ull));
constexpr K2 kAbs = pair(__builtin_bit_cast(double, 0x7fffffffffffffffull));
// x - ln(1 + x) for x < 0.5 (diode_pair(), as drive.cpp's x_minus_log1p()):
// the series' coefficients 1/2, 1/3, ..., 1/8 and the divisor 9.
constexpr K2 kSeries[8] = {pair(0.5), pair(1.0 / 3), pair(0.25), pair(0.2), pair(1.0 / 6), pair(1.0 / 7), pair(0.125),
                           pair(9.0)};
// |x| and -x lane by lane (the sign bit cleared or flipped, as the scalar
// fabs and negation).
inline v2 vabs(v2 x) { return (v2)((v2i)x & (v2i)kld(kAbs)); }
inline v2 vneg(v2 x) { return (v2)((v2i)x ^ (v2i)kld(kSign)); }
// +1 or -1 with the sign of x, x nonzero (1.0 with x's sign bit).
inline v2 sign1(v2 x) { return (v2)(((v2i)x & (v2i)kld(kSign)) | (v2i)kld(kOne)); }
}  // namespace simd2


// Both currents decaying through the diodes, the common branch of
// diode_force() for both lanes at once (the current reaches 0 within the
// step and x < 0.5); false (vae untouched) otherwise. Both currents are
// nonzero (the callers check): s = +-1 is then the sign bit on 1.0. (A NaN
// current makes x NaN: false, s unused.)
inline bool Drive::diode_pair(const StepConsts& K, double (&vae)[2]) const {
  using namespace simd2;
  double ku[2];
  st(ku, ld(k_r_) * ld(u_));
  return diode_pair(K, i_, ku, vae);
}

// (s k_r) u with s = +-1 is +-(k_r u) bit for bit (s k_r is exact, and a
// rounded product changes only its sign with the sign of a factor): the
// back-EMF term with the current's sign bit put on k_r u, which the caller
// has before the current.
inline bool Drive::diode_pair(const StepConsts& K, const double i0[2], const double ku[2], double (&vae)[2]) const {
  using namespace simd2;
  const v2 vi0 = ld(i0);
  const v2 sb = (v2)((v2i)vi0 & (v2i)kld(kSign));
  const v2 s = (v2)((v2i)sb | (v2i)kld(kOne)), a = vabs(vi0);
  const v2 dr = ld(supply_v_) + (v2)((v2i)ld(ku) ^ (v2i)sb);  // V + s k_r u
  const v2 drive = vmax(dr, kld(kMinDrive));  // std::max(1e-6, dr)
  const v2 iv = drive * ld(inv_rr_);
  const v2 end = -iv + (a + iv) * ld(K.e_el);
  const v2 x = a / iv;
  if (any(end > 0.0) || !all(x < kld(kHalf))) return false;
  // x^2 (1/2 - x (1/3 - x (1/4 - ... x (1/8 - x / 9)))), each c - x y as
  // c + (-x) y (IEEE: a - b is a + (-b), and (-x) y is -(x y)): an add with
  // the coefficient as its memory operand instead of a load and a subtract.
  const K2* const c = kSeries;
  const v2 nx = vneg(x);
  const v2 xm = x * x *
                (kld(c[0]) + nx * (kld(c[1]) + nx * (kld(c[2]) + nx * (kld(c[3]) + nx * (kld(c[4]) + nx * (kld(c[5]) +
                nx * (kld(c[6]) + nx / kld(c[7]))))))));
  const v2 q = ld(tau_d_) * iv * xm;
  st(vae, ld(k_r_) * s * q * ld(K.inv_hh));
  return true;
}

// Both bridges driven: the currents' exact exponential step and the
// battery energy (battery current = duty x motor current), at the step's
// end speeds vu (implicit in the back-EMF).
inline void Drive::commit_driven(const StepConsts& K, const double duty[2], const double vu[2]) {
  double ku[2], i1[2];
  commit_driven(K, duty, vu, ku, i1);
}

inline void Drive::commit_driven(const StepConsts& K, const double duty[2], const double vu[2], double (&ku)[2],
                                 double (&i1)[2]) {
  using namespace simd2;
  const v2 vi0 = ld(i_), vhh = ld(K.hh);
  const v2 vs = ld(supply_v_), vd = ld(duty);
  const v2 vku = ld(k_r_) * ld(vu);
  const v2 iss = (vd * vs - vku) * ld(inv_rr_);
  const v2 g = ld(K.g_el);
  const v2 imean = (kld(kOne) - g) * iss + g * vi0;
  st(energy_, ld(energy_) + vs * vd * imean * vhh);
  const v2 vi1 = iss + (vi0 - iss) * ld(K.e_el);
  st(i_, vi1);
  st(ku, vku);
  st(i1, vi1);
}

// The wheels' state after the step: rim speeds vu, contact-point speeds vc.
inline void Drive::commit_wheels(const StepConsts& K, const double vu[2], const double vc[2]) {
  using namespace simd2;
  const v2 vhh = ld(K.hh), u = ld(vu), c = ld(vc);
  st(angle_, ld(angle_) + u * vhh * ld(inv_r2_));
  st(travel_, ld(travel_) + vabs(u) * vhh);
  st(ground_, ld(ground_) + vabs(c) * vhh);
  st(u_, u);
  st(c_, c);
}

inline bool Drive::glue_outside() const {
  using namespace simd2;
  const v2 a = ld(angle_);
  return all((a > ld(glue_lo_)) & (a < ld(glue_hi_)));
}

// The fast path's solve (see fast_path in the header comment): every
// Coulomb force keeps its sign over the step, so it is a constant force and
// the system matrix's inverse is precomputed (K.ainv_d/o[combo]); then
// the grip forces on the body, F = Mb/h (c' - c) + friction, are checked
// against static friction and no wheel may pass through zero (Coulomb would
// change sign). No extra load here: a load makes the drive irregular_, and
// the fast paths are off then. `glue`: a glue residue is left on a wheel
// (glue_now_; the caller tests it once per cycle: glue_friction() skips a
// faded one).
// The 2x2 products M x as diag(M) x + offdiag(M) swap(x): lane 0 m00 x0 +
// m01 x1, lane 1 m11 x1 + m10 x0, the same sums as by columns (an IEEE sum
// does not depend on the order of its two terms), one lane swap instead of
// two broadcasts.
inline bool Drive::fast_solve(const StepConsts& K, int combo, const double vae[2], const double u0[2],
                              const double c0[2], double v0, double w0, double vel, bool glue, double (&vu)[2]) {
  using namespace simd2;
  const v2 vu0 = ld(u0), vc0 = ld(c0);
  const double iv = 1.0 / vel;
  const double fv = f_slide_ * v0 * iv, mt = f_slide_lev2_ * w0 * iv;
  const double mtb = mt * inv_b_;
  const v2 fb = {0.5 * fv - mtb, 0.5 * fv + mtb};  // friction on the body, c coords
  const v2 mb_d = ld(K.mb_d), mb_o = ld(K.mb_o);
  const v2 bq = mb_d * vc0 + mb_o * swap(vc0);
  v2 vfc = ld(coul_r_);
  if (__builtin_expect(glue, 0) && !glue_outside()) {
    double fc[2];
    st(fc, vfc);
    glue_friction(fc);
    vfc = ld(fc);
  }
  const v2 sfc = sel(vu0 > 0.0, vfc, vneg(vfc));
  const v2 r = ld(K.mw_h) * vu0 + ld(vae) - sfc + bq - fb;
  const v2 u = ld(K.ainv_d[combo]) * r + ld(K.ainv_o[combo]) * swap(r);
  const v2 dc = u - vc0;
  const v2 f = mb_d * dc + mb_o * swap(dc) + fb;
  if (any(vabs(f) > ld(ns2_)) || any(u * vu0 <= 0.0)) return false;
  st(vu, u);
  return true;
}

// One scheduler cycle of the phase scheme (motion step hm, measurement
// step hs) in the common case: both wheels driven with the same duties as
// in the last cycle, gripping, on open floor, away from rest. The wheels,
// currents, energy and warming clock get exactly what motion_step() then
// measurement_step() compute on their fast paths (the same operations in
// the same order: the same bits), with what the two steps check and look up
// done once and the state kept in registers between them. One thing is
// computed differently: the pose advances along ONE arc per cycle, with the
// cycle's total travel and turn, instead of one arc per phase at each
// phase's constant (v, w). Both are the same kind of approximation of the
// continuous path (the speeds are constant per step in either); they differ
// by about h1 h2 (v2 w1 - v1 w2) / 2 sideways per cycle (h1, h2 = 280 and
// 140 µs), below 1e-9 m at the phase scheme's speed ripple. Nothing on open
// floor feeds the pose back into the wheels; near a wall (within 1 mm) the
// step functions run.
// Returns false, having changed nothing, when the cycle is not that case
// (the caller then runs the two steps); once committed to the motion phase
// it finishes the cycle itself.
inline bool Drive::fast_cycle_inline(double hm, double hs, const double pwm[2], const Arena& arena) {
  using namespace simd2;
  if (irregular_ || !arena.objects.empty()) return false;
  const StepConsts* km = cache_[0].h == hm ? &cache_[0] : (cache_[1].h == hm ? &cache_[1] : nullptr);
  const StepConsts* ks = cache_[0].h == hs ? &cache_[0] : (cache_[1].h == hs ? &cache_[1] : nullptr);
  // (A cycle whose measurement step brings the slow update runs the step
  // functions: one in 64.)
  if (km == nullptr || ks == nullptr || slow_count_ + 2 >= kSlowSteps) return false;
  // The duties are the last motion step's, both nonzero: fast_pwm_ is the
  // PWM last found so (reset when the duties change), the test in full for
  // any other.
  if (any(ld(pwm) != ld(fast_pwm_))) {
    const double d0 = clamp1(pwm[0]), d1 = clamp1(pwm[1]);
    if (d0 == 0.0 || d1 == 0.0 || d0 != last_duty_[0] || d1 != last_duty_[1]) return false;
    fast_pwm_[0] = pwm[0];
    fast_pwm_[1] = pwm[1];
  }
  const double* const duty = last_duty_;
  const bool scrub = scrub_ > 0;
  const bool glue = any(ld(glue_now_) != 0.0);  // (update_slow() is not in this cycle)
  if (std::min(std::fabs(u_[0]), std::fabs(u_[1])) < kFastV || (u_[0] * u_[1] < 0.0 && scrub)) return false;
  const double lev = p_.contact.slide_lever_m;
  // The body's speeds at the contact speeds c_, 0.5 (c0 + c1) and (c1 - c0) / B:
  // v_ and w_ are those, bit for bit (every commit of c_ sets them from the
  // same speeds: commit_pose() and the end of this function).
  const double v0 = v_, w0 = w_;
  const double vel = std::sqrt(v0 * v0 + w0 * w0 * lev * lev);
  if (vel < kFastV) return false;
  if (arena.walls) {
    // Away from the walls for the whole cycle, so the steps' wall test
    // (kTouch) cannot fire: 1 mm of room, and no wheel moves 1 mm in the
    // cycle (checked at the start speed u_ here; the motion step's end
    // speed um is checked against the same bound below, before anything
    // is committed).
    const double rr = p_.body.radius_m, px = pose_.x, py = pose_.y;
    const double room =
        std::min(std::min(px, arena.width_m - px), std::min(py, arena.height_m - py)) - rr - kTouch;
    if (room <= 1e-3 || std::max(std::fabs(u_[0]), std::fabs(u_[1])) * (hm + hs) >= 1e-3) return false;
  }
  const StepConsts& Km = *km;
  const StepConsts& Ks = *ks;
  if (__builtin_expect(Km.visc_version != visc_version_, 0)) refresh_inverse(const_cast<StepConsts&>(Km));
  if (__builtin_expect(Ks.visc_version != visc_version_, 0)) refresh_inverse(const_cast<StepConsts&>(Ks));

  // ---- motion step (fast_step<true>'s computation).
  double um[2];
  {
    const v2 vae = ld(Km.ae_v) * ld(duty) + ld(Km.ae_i) * ld(i_);
    double ae[2];
    st(ae, vae);
    if (!fast_solve(Km, 3, ae, u_, c_, v0, w0, vel, glue, um)) return false;
    // (The measurement step starts at um with the motors off and changes
    // the speed little; the bound leaves a factor 4 at 0.6 m/s.)
    if (arena.walls && std::max(std::fabs(um[0]), std::fabs(um[1])) * (hm + hs) >= 1e-3) return false;
  }
  // Commit the motion step (preamble<true>'s bookkeeping for two driven
  // wheels, commit_driven(), commit_wheels()); its pose waits for the arc.
  driven_[0] = driven_[1] = true;
  last_on_ = true;
  st(run_s_, ld(run_s_) + ld(Km.hh));
  st(acc_drv_, ld(acc_drv_) + ld(Km.hh));
  ++slow_count_;
  const v2 vhs = ld(Ks.hh);
  double ku[2], im[2];  // k_r_ x um and the currents after the motion step (in registers)
  commit_driven(Km, duty, um, ku, im);
  commit_wheels(Km, um, um);  // gripping: the contact points move with the rims
  const double vm = 0.5 * (um[0] + um[1]), wm = (um[1] - um[0]) * inv_b_;

  // ---- measurement step (fast_step<false>'s checks and computation).
  const double v1 = vm, w1 = wm;
  const double vel1 = std::sqrt(v1 * v1 + w1 * w1 * lev * lev);
  double dp[2];
  if (any(ld(im) == 0.0) || !diode_pair(Ks, im, ku, dp) || std::min(std::fabs(um[0]), std::fabs(um[1])) < kFastV ||
      vel1 < kFastV || (um[0] * um[1] < 0.0 && scrub)) {
    finish_cycle(um, hm, hs, pwm, true, arena);
    return true;
  }
  // preamble<false> after a driven motion phase: the wheels stay driven
  // (the warming clock counts the measurement phase of a driven cycle).
  last_on_ = false;
  st(run_s_, ld(run_s_) + vhs);
  st(acc_drv_, ld(acc_drv_) + vhs);
  ++slow_count_;  // (no slow update in this cycle: checked above)
  double us[2];
  if (!fast_solve(Ks, 0, dp, um, um, v1, w1, vel1, glue, us)) {
    finish_cycle(um, hm, hs, pwm, false, arena);
    return true;
  }
  st(i_, splat(0.0));
  commit_wheels(Ks, us, us);

  // ---- the pose: one arc for the cycle (see above); walls; time.
  v_ = 0.5 * (us[0] + us[1]);
  w_ = (us[1] - us[0]) * inv_b_;
  arc(vm * hm + v_ * hs, wm * hm + w_ * hs);
  if (arena.walls) {
    const double rr = p_.body.radius_m;
    pose_.x = std::max(rr, std::min(arena.width_m - rr, pose_.x));
    pose_.y = std::max(rr, std::min(arena.height_m - rr, pose_.y));
  }
  t_ += hm;
  t_ += hs;
  ++fast_cycles_;
  return true;
}

// Advance the pose along an arc of length L (m) turning by dth (rad). x and
// y (and cos, sin) as lane pairs: x' = x + L (cos sa + (-sin) cb) is
// x + L (cos sa - sin cb) bit for bit.
inline void Drive::arc(double L, double dth) {
  using namespace simd2;
  const v2 cs = {cos_, sin_};
  v2 xy = {pose_.x, pose_.y};
  if (dth == 0.0) {
    xy += splat(L) * cs;
  } else {
    double sa, cb, sd, cd;  // sin(d)/d, (1 - cos d)/d, sin d, cos d
    if (std::fabs(dth) < 0.05) {
      // Series to d^6: the next terms are below 1e-15 for |d| < 0.05.
      const double d2 = dth * dth;
      sa = 1.0 - d2 * (1.0 / 6.0) * (1.0 - d2 * (1.0 / 20.0) * (1.0 - d2 * (1.0 / 42.0)));
      const double hc = 0.5 * (1.0 - d2 * (1.0 / 12.0) * (1.0 - d2 * (1.0 / 30.0)));  // (1 - cos d) / d^2
      cb = dth * hc;
      sd = dth * sa;
      cd = 1.0 - d2 * hc;
    } else {
      sd = std::sin(dth);
      cd = std::cos(dth);
      sa = sd / dth;
      cb = (1.0 - cd) / dth;
    }
    const v2 q = {-sin_, cos_};
    xy += splat(L) * (cs * splat(sa) + q * splat(cb));
    pose_.theta += dth;
    const v2 ncs = cs * splat(cd) + q * splat(sd);
    const double f = 1.5 - 0.5 * (ncs[0] * ncs[0] + ncs[1] * ncs[1]);  // renormalise (one Newton step)
    const v2 nf = ncs * splat(f);
    cos_ = nf[0];
    sin_ = nf[1];
  }
  pose_.x = xy[0];
  pose_.y = xy[1];
}

inline void Drive::cycle_inline(double h_motion, double h_measure, const double pwm[2], bool bridges_on,
                                const Arena& arena) {
  if (bridges_on && fast_cycle_inline(h_motion, h_measure, pwm, arena)) return;
  motion_step(h_motion, pwm, bridges_on, arena);
  measurement_step(h_measure, pwm, arena);
}

}  // namespace sim
}  // namespace glint
