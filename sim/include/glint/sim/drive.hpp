// glint/sim/drive.hpp — the mechanics of one robot: two DC micro-motors with
// gearboxes behind H-bridges on a Li-Po, the wheel–ground contact (traction,
// slip) and the differential-drive body in an arena (walls, movable objects),
// plus the inertial rotation reference. SI units throughout (m, s, rad, V, A,
// N, N·m, J) unless a name says otherwise (_mm, _deg).
//
// Every parameter's value and source is in sim/physics.toml (one place);
// read_params() reads them. Nothing here depends on the ADC or on core/.
#pragma once

#include <array>
#include <cmath>
#include <cstdint>
#include <vector>

#include "param_table.hpp"
#include "rng.hpp"

namespace glint {
namespace sim {

// --------------------------------------------------------------------------
// Motor (one per wheel). Quantities referred to the WHEEL shaft (gear ratio
// folded in): the electrical model is first order (L di/dt = u - R i - k w),
// the mechanical one J dw/dt = k i - viscous w - coulomb sgn(w) - glue(angle)
// - load. Warming lowers the viscous (grease) friction so that the steady
// speed at any duty under the phase scheme rises by warm_gain (10-20 %, a
// per-robot draw) as the warmth 1 - exp(-t / warm_tau_s) of driven time
// grows; glue residue adds friction over an arc of the gear, fading with
// driven time. Bridge on: the PWM is averaged over the phase (slow decay:
// battery current = duty x motor current); bridge off: the current decays
// through the freewheel diodes to 0 and the motor coasts (no braking).
struct MotorParams {
  double supply_v;         ///< Li-Po voltage, V (3.7 nominal)
  double supply_r_ohm;     ///< battery + H-bridge on-resistance, ohm
  double r_ohm;            ///< armature resistance, ohm
  double l_h;              ///< armature inductance, H
  double k_vs;             ///< back-EMF = torque constant at the wheel shaft, V·s/rad = N·m/A
  double j_kgm2;           ///< inertia at the wheel shaft (rotor · ratio² + gears + wheel), kg·m²
  double coulomb_nm;       ///< Coulomb friction at the wheel shaft, N·m (cold)
  double viscous_nms;      ///< viscous friction at the wheel shaft, N·m·s/rad (cold)
  double static_factor;    ///< breakaway torque / coulomb_nm (>= 1)
  double warm_gain;        ///< free-speed rise when fully warm, fraction (0.10-0.20)
  double warm_tau_s;       ///< warming time constant, s of driven time
  double cool_tau_s;       ///< cooling time constant while not driven, s
  double glue_nm;          ///< extra friction torque over the glue arc, N·m (fresh)
  double glue_arc_rad;     ///< width of the glue arc on the wheel gear, rad
  double glue_angle_rad;   ///< centre of the glue arc, rad (wheel angle)
  double glue_fade_s;      ///< glue friction fades as exp(-driven time / glue_fade_s)
};

/// Per-wheel hand-assembly spread, as relative standard deviations (and the
/// warming range), drawn by draw_motor().
struct MotorSpread {
  double k_rel;            ///< sigma of k_vs, relative
  double r_rel;            ///< sigma of r_ohm, relative
  double friction_rel;     ///< sigma of coulomb_nm and viscous_nms, relative
  double warm_gain_min;    ///< warm_gain uniform in [min, max] per robot
  double warm_gain_max;
  double glue_prob;        ///< probability a wheel has glue residue
  double glue_nm_max;      ///< glue_nm uniform in [0, max] when present
};

void read_params(ParamTable& t, MotorParams& p);
void read_params(ParamTable& t, MotorSpread& p);
/// One wheel's motor: nominal with the hand-assembly spread applied.
/// `warm_gain` is drawn once per robot by the caller (both motors of a robot
/// warm alike; pass the same value) — it overrides p.warm_gain.
MotorParams draw_motor(const MotorParams& nominal, const MotorSpread& spread, double warm_gain, Rng& rng);

// --------------------------------------------------------------------------
// Wheel-ground contact and body.
struct ContactParams {
  double mu_static;        ///< static friction coefficient wheel-floor
  double mu_kinetic;       ///< kinetic friction coefficient while slipping
  double rot_scrub;        ///< extra slip fraction of the wheels' travel while turning in place
                           ///  (sliding contacts and tyre scrub), per-robot mean; 0..0.2
  double rot_scrub_sigma;  ///< its per-manoeuvre spread (absolute)
  double slide_mu;         ///< friction coefficient of the body's sliding support points
  double slide_load_frac;  ///< fraction of the weight on the sliding support points
  double slide_lever_m;    ///< distance of the sliding support points from the wheel axle, m
                           ///  (their friction resists yaw with this lever)
};

struct BodyParams {
  double mass_kg;          ///< robot mass, kg
  double wheel_base_m;     ///< distance between the wheel contact points, m (chosen: see physics.toml)
  double wheel_diameter_m; ///< wheel diameter D, m (paper: 11.5 mm)
  double radius_m;         ///< body collision radius (30 x 30 mm body as a circle), m
  double inertia_kgm2;     ///< yaw inertia of the body, kg·m²
};

struct ImuParams {
  double gyro_noise_rad_s;   ///< white noise of the rotation rate, rad/s per sample
  double gyro_bias_rad_s;    ///< sigma of the constant bias (drawn per robot), rad/s
  double gyro_scale_sigma;   ///< sigma of the scale-factor error, relative
};

void read_params(ParamTable& t, ContactParams& p);
void read_params(ParamTable& t, BodyParams& p);
void read_params(ParamTable& t, ImuParams& p);

struct Pose {
  double x = 0, y = 0;     ///< m
  double theta = 0;        ///< heading, rad (0 = +x, counter-clockwise positive)
};

/// A movable object (a box the robots push), a disc for contact purposes.
struct Object {
  double x, y;             ///< m
  double radius_m;
  double mass_kg;
  double floor_mu;         ///< sliding friction with the floor
};

/// Rectangular arena [0, width] x [0, height] with walls, and objects.
/// Robots collide with walls and objects; they push objects (the object's
/// sliding friction is the load). Robot-robot contact is not modelled.
/// A robot heading into a wall (or an object held by a wall) by more than
/// 10° cannot move forward: its wheels slip or stall (it can still turn);
/// at a shallower angle it slides along the wall. The body has no sideways
/// motion otherwise.
struct Arena {
  double width_m = 1.0, height_m = 1.0;
  bool walls = true;
  std::vector<Object> objects;
  /// Open floor: no walls, no objects, side x side metres (start a robot in
  /// its middle).
  static Arena open(double side_m) {
    Arena a;
    a.walls = false;
    a.width_m = a.height_m = side_m;
    return a;
  }
};

/// What a robot did to the objects during a step (applied by the World after
/// all robots stepped, in robot order, so parallel stepping stays deterministic).
/// The displacement accumulates over steps until clear_push(); the robot
/// sees the object at its position plus its own pending push, so the World
/// may apply pushes every cycle or less often. One pushed object per robot
/// at a time (a second one touched meanwhile acts as a fixed obstacle).
struct ObjectPush {
  int object = -1;         ///< index into Arena::objects, -1 = none
  double dx = 0, dy = 0;   ///< displacement to apply, m
};

/// Both motors, the contact and the body of one robot.
class Drive {
 public:
  struct Params {
    MotorParams motor[2];  ///< 0 = left, 1 = right
    ContactParams contact;
    BodyParams body;
    ImuParams imu;
  };
  void init(const Params& p, const Pose& start, uint64_t seed, uint64_t robot_index);

  /// Advance by h seconds. pwm[w] in [-1, 1] (sign = direction, magnitude =
  /// duty); bridges_on = false means the H-bridges are off (motors coast:
  /// the measurement phase or a stop); a wheel with pwm 0 coasts too. The
  /// arena is read only; a push on an object is accumulated into push() for
  /// the caller. Any h works (exact electrical solution, implicit
  /// mechanics); the exponentials are cached for the last two distinct h
  /// (the scheduler's 280 and 140 µs), so other sizes cost exp() calls.
  /// The warming clock counts a bridges-off step that follows a driven step
  /// as driven (the measurement phase of a driven cycle).
  void step(double h, const double pwm[2], bool bridges_on, const Arena& arena);
  /// One scheduler cycle: step(h_motion, pwm, bridges_on, arena) then
  /// step(h_measure, pwm, false, arena): the same wheels, currents and
  /// energy bit for bit; in the phase scheme's common case (a driven cycle
  /// on open floor, fast_cycle_inline() in drive_fast.hpp) the pose moves
  /// along one arc per cycle instead of one per step (nanometres apart:
  /// Drive.FastCycleMatchesTheTwoSteps prints the largest difference).
  void cycle(double h_motion, double h_measure, const double pwm[2], bool bridges_on, const Arena& arena);
  /// cycle() inlined into the caller (the robot's per-cycle loop): defined
  /// in sim/src/drive_fast.hpp, for code that includes it; cycle() is this,
  /// out of line.
  __attribute__((always_inline)) inline void cycle_inline(double h_motion, double h_measure, const double pwm[2],
                                                          bool bridges_on, const Arena& arena);
  /// step(h, pwm, bridges_on, arena) and step(h, pwm, false, arena) with
  /// the per-step fast path: what cycle() runs when its one-call path does
  /// not apply.
  void motion_step(double h, const double pwm[2], bool bridges_on, const Arena& arena);
  void measurement_step(double h, const double pwm[2], const Arena& arena);

  /// A wheel held by an obstacle or a finger: its angle does not move, the
  /// motor stalls (scenario "blocked" intervals).
  void set_blocked(int wheel, bool blocked);
  /// Brake wheel w: in the motion phase its bridge shorts the motor (duty 0,
  /// both low-side switches on): the back-EMF current brakes it. Only while
  /// its PWM is 0; the measurement phase still freewheels.
  void set_brake(int wheel, bool brake);
  /// An external force against the robot's motion (pushing), N (>= 0).
  void set_extra_load(double force_n);

  // --- truth -------------------------------------------------------------
  double wheel_angle(int w) const { return angle_[w]; }   ///< rad, unbounded, signed (forward positive)
  double wheel_omega(int w) const { return u_[w] / r_; }  ///< rad/s
  double wheel_travel(int w) const { return travel_[w]; } ///< m, integral of |omega| * D/2 (what the odometer should see)
  double ground_travel(int w) const;   ///< m, integral of |contact-point ground speed|
  bool slipping(int w) const;
  double motor_current(int w) const;   ///< A
  double energy_j() const;             ///< drawn from the battery so far, J
  double running_time_s(int w) const;  ///< driven time so far (warming clock), s
  const Pose& pose() const;
  double speed_m_s() const;            ///< body forward speed
  double yaw_rate() const;             ///< body yaw rate, rad/s (truth)
  /// The inertial reference: measured yaw rate (noise, bias, scale), rad/s:
  /// the mean true rate since the previous reading (an anti-aliased gyro).
  /// Each reading also advances gyro_heading() by reading x (time since the
  /// previous reading): read it regularly (the robot does, once per cycle).
  double gyro_rate();
  /// Integrated gyro heading since init, rad.
  double gyro_heading() const;
  ObjectPush push() const;
  void clear_push();

  /// Simulated time so far (sum of the steps), s.
  double time_s() const { return t_; }
  /// The warm fraction of wheel w's motor (0 cold .. 1 fully warm; follows
  /// the driven time in updates every 128 steps, ~27 ms).
  double warmth(int w) const { return warm_[w]; }
  /// Diagnostics: cycles that took the one-call path (fast_cycle_inline()) so far.
  uint64_t fast_cycles() const { return fast_cycles_; }
  /// Current glue-residue friction amplitude of wheel w (fades with driving), N·m.
  double glue_nm(int w) const { return glue_now_[w]; }
  /// The stall current of wheel w at duty |pwm| (blocked wheel, bridge on), A.
  double stall_current(int w, double pwm) const;
  /// Energy drawn from the battery by each motor so far, J (sum = energy_j()).
  double motor_energy_j(int w) const { return energy_[w]; }

 public:
  struct M2 {  ///< a 2x2 matrix, row-major (internal)
    double a, b, c, d;
  };

 private:
  // Plain value state (copyable, no heap; many robots per process).
  // Per-step constants that depend only on the step size h (and the
  // parameters): the exponentials, computed once per distinct h (the
  // scheduler uses two: 280 µs and 140 µs), so step() calls no exp().
  struct StepConsts {
    double h = -1;
    double inv_h = 0;
    double hh[2] = {0, 0};       ///< {h, h} and {1/h, 1/h} (lane pairs: one load)
    double inv_hh[2] = {0, 0};
    double e_el[2] = {0, 0};     ///< exp(-h / tau_e): electrical decay over the step
    double g_el[2] = {0, 0};     ///< (1 - e_el) tau_e / h: mean of the transient over the step
    double de_on[2] = {0, 0};    ///< back-EMF damping at the rim while driven, (1-g) k^2 / (R r^2), N s/m
    double ae_v[2] = {0, 0};     ///< drive force at the rim per unit duty, (1-g) k V / (R r), N
    double ae_i[2] = {0, 0};     ///< force at the rim per A of the start current, g k / r, N/A
    double mw_h[2] = {0, 0};     ///< wheel mass / h, kg/s
    double mb_h[2][2] = {{0, 0}, {0, 0}};  ///< body mass matrix / h, kg/s
    M2 ainv[4] = {};             ///< (W + Mb/h)^-1 per bridge state (bit w: wheel w driven), fast path
    double ainv_d[4][2] = {};    ///< its diagonal (a, d) and off-diagonal (b, c)
    double ainv_o[4][2] = {};
    double mb_d[2] = {0, 0};     ///< the diagonal and off-diagonal of mb_h
    double mb_o[2] = {0, 0};
    int visc_version = -1;       ///< the viscous friction ainv was computed with
  };
  const StepConsts& consts(double h);
  const StepConsts& fill_consts(double h);
  void solve(const double wdiag[2], const double wrhs[2], const double mq[2][2], const double bq[2],
             const double kst[2], const double fslip[2], double sigma, double u[2], double c[2]) const;
  // The step's solve when anything beyond two gripping wheels on open floor
  // is involved: slip, a held wheel, walls, objects, turning in place.
  void solve_general(const double wd[2], const double wr[2], double mq[2][2], const double bq[2],
                     double dir, const Arena& arena, double u[2], double c[2]);
  template <bool BridgesOn>
  void step_phase(const StepConsts& K, double h, const double pwm[2], const Arena& arena);
  // (step_phase's parts and the fast path, inline in drive.cpp)
  template <bool BridgesOn>
  __attribute__((always_inline)) inline void preamble(double h, const double pwm[2], double duty[2], bool on[2]);
  template <bool BridgesOn>
  void body(const StepConsts& K, double h, const double duty[2], const bool on[2], const Arena& arena);
  template <bool BridgesOn>
  __attribute__((always_inline)) inline bool fast_step(const StepConsts& K, double h, const double duty[2],
                                                      const Arena& arena);
  __attribute__((always_inline)) inline bool fast_cycle_inline(double hm, double hs, const double pwm[2],
                                                               const Arena& arena);
  __attribute__((noinline, cold)) void finish_cycle(const double um[2], double hm, double hs, const double pwm[2],
                                                    bool with_preamble, const Arena& arena);
  __attribute__((always_inline)) inline void arc(double L, double dth);
  void glue_friction(double (&fc)[2]);
  /// No glue friction now, and glue_friction() would change nothing: each
  /// wheel's angle is inside its interval (glue_lo_, glue_hi_): off the arc
  /// of a residue not yet faded out, or anywhere without residue.
  __attribute__((always_inline)) inline bool glue_outside() const;
  void update_irregular();
  __attribute__((always_inline)) inline void commit_pose(double c0, double c1, double h, const Arena& arena);
  double diode_force(int w, const StepConsts& K, double h, double i0, double& i_end) const;
  // The pieces body() and fast_step() share (both wheels at once, the same
  // operations in the same order in both): the diodes' common branch (both
  // currents decay to 0 within the step; false: not that case, vae
  // untouched), the driven commit of currents and energy, and the wheels'
  // commit of angle, travel, ground travel and speeds.
  // diode_pair() from given currents i0 and back-EMF terms ku = k_r_ x
  // (rim speed), lane by lane (fast_cycle_inline() passes the motion step's
  // results in registers: no store and reload on its chain of dependent
  // operations). commit_driven() gives k_r_ x vu (its own product) and the
  // new currents the same way.
  __attribute__((always_inline)) inline bool diode_pair(const StepConsts& K, double (&vae)[2]) const;
  __attribute__((always_inline)) inline bool diode_pair(const StepConsts& K, const double i0[2], const double ku[2],
                                                        double (&vae)[2]) const;
  __attribute__((always_inline)) inline void commit_driven(const StepConsts& K, const double duty[2],
                                                           const double vu[2]);
  __attribute__((always_inline)) inline void commit_driven(const StepConsts& K, const double duty[2],
                                                           const double vu[2], double (&ku)[2], double (&i1)[2]);
  __attribute__((always_inline)) inline void commit_wheels(const StepConsts& K, const double vu[2], const double vc[2]);
  // The fast path's solve, shared by fast_step() and both phases of
  // fast_cycle_inline(): from rim speeds u0 and contact speeds c0, the body's
  // (v0, w0, vel) and the drive force vae, the rim speeds after a step of
  // K with bridge state `combo` (0 off, 3 both on); false if a grip force
  // exceeds static friction or a wheel would pass through zero.
  __attribute__((always_inline)) inline bool fast_solve(const StepConsts& K, int combo, const double vae[2],
                                                        const double u0[2], const double c0[2], double v0,
                                                        double w0, double vel, bool glue, double (&vu)[2]);
  void push_objects(const Arena& arena);
  void update_slow();
  void refresh_inverse(StepConsts& c) const;

  Params p_{};
  StepConsts cache_[2];
  int cache_next_ = 0;

  // Derived constants.
  double r_ = 0;            ///< wheel radius, m
  double inv_r_ = 0, inv_b_ = 0;  ///< 1 / r, 1 / wheel base
  double inv_rr_[2] = {0, 0};     ///< 1 / (r_ohm + supply_r_ohm)
  double k_r_[2] = {0, 0};        ///< k / r, N/A at the rim (and V per m/s of rim speed)
  double visc_r2_[2] = {0, 0};    ///< viscous / r^2 (cold), N s/m
  double coul_r_[2] = {0, 0};     ///< coulomb / r, N
  double stat_v_[2] = {0, 0};     ///< static_factor / v_lin, 1/(m/s): the breakaway regularisation
  double visc_now_[2] = {0, 0};   ///< viscous / r^2 at the current warmth, N s/m
  double ns_ = 0, nk_ = 0;        ///< static / kinetic friction force limit per wheel, N
  double ns2_[2] = {0, 0};        ///< {ns_, ns_}, and {inv_r_, inv_r_} (lane pairs: one load)
  double inv_r2_[2] = {0, 0};
  double lev2_b2_ = 0;            ///< (slide lever / wheel base)^2
  double f_slide_lev2_ = 0;       ///< f_slide_ * lever * lever, N m^2
  double supply_v_[2] = {0, 0};   ///< supply_v per motor, V
  double tau_d_[2] = {0, 0};      ///< l_h / (r_ohm + supply_r_ohm) as l_h * inv_rr_, s
  double mw_[2] = {0, 0};   ///< wheel-side inertia as a mass at the rim, kg
  double n_wheel_ = 0;      ///< normal force per wheel, N
  double f_slide_ = 0;      ///< sliding supports' friction force, N
  double mb_[2][2] = {{0, 0}, {0, 0}};  ///< body mass matrix in contact-speed coordinates, kg
  double visc_warm_[2] = {1, 1};        ///< viscous factor when fully warm (from warm_gain)
  double glue_c_[2] = {0, 0};           ///< centre of the glue arc, rad
  double glue_min_[2] = {0, 0};         ///< 1e-3 coulomb_nm: a residue below it has faded out (update_slow())

  // State.
  bool brake_[2] = {false, false};
  double t_ = 0;
  double u_[2] = {0, 0};       ///< wheel rim speed omega*r, m/s
  double c_[2] = {0, 0};       ///< body speed at the wheel's contact point, m/s
  double i_[2] = {0, 0};       ///< motor current, A
  double angle_[2] = {0, 0};   ///< wheel angle, rad (unbounded)
  double travel_[2] = {0, 0};  ///< integral |u| dt, m
  double ground_[2] = {0, 0};  ///< integral |c| dt, m
  double warm_[2] = {0, 0};    ///< warm fraction 0..1
  double glue_now_[2] = {0, 0};
  double glue_lo_[2] = {0, 0}, glue_hi_[2] = {0, 0};  ///< wheel angles (open interval) off the glue arc (glue_friction())
  double run_s_[2] = {0, 0};
  double acc_drv_[2] = {0, 0}, acc_idle_[2] = {0, 0};  ///< driven / idle time not yet applied to the warmth
  int slow_count_ = 0;
  uint64_t fast_cycles_ = 0;         ///< cycles done by fast_cycle_inline() (diagnostics)
  int visc_version_ = 0;
  double last_duty_[2] = {0, 0};
  double fast_pwm_[2] = {NAN, NAN};  ///< a PWM whose duties are last_duty_, both nonzero (NaN: none yet)
  double energy_[2] = {0, 0};
  int slip_[2] = {0, 0};       ///< 0 = gripping, +1/-1 = slipping with sign of (body - wheel) speed
  bool blocked_[2] = {false, false};
  bool driven_[2] = {false, false};  ///< wheel driven in the last motion phase (warming clock)
  bool last_on_ = false;             ///< the last step had the bridges on
  double extra_load_ = 0;
  bool irregular_ = false;           ///< a wheel slips or is held, or an extra load acts (fast path off)
  Pose pose_;
  double cos_ = 1, sin_ = 0;   ///< cos/sin of pose_.theta (kept by rotation recurrence)
  double v_ = 0, w_ = 0;       ///< body forward speed, yaw rate (last step)
  // Contact draws (rot_scrub per manoeuvre).
  Rng contact_rng_;
  double scrub_ = 0;           ///< this manoeuvre's scrub fraction
  int manoeuvre_ = 0;          ///< sign pattern of the last driven command (new manoeuvre = new draw)
  // Object pushing.
  ObjectPush push_;
  // IMU.
  Rng imu_rng_;
  double gyro_bias_ = 0, gyro_scale_ = 0, gyro_heading_ = 0, gyro_t_ = 0, gyro_theta_ = 0;
};

}  // namespace sim
}  // namespace glint
