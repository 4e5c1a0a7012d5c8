// glint/sim/profiles.hpp — the physics defaults (sim/physics.toml) and the
// robots: the paper's 10 (Table 2) and random robots from the same spread.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "drive.hpp"
#include "optics.hpp"
#include "param_table.hpp"

namespace glint {
namespace sim {

/// Every physics parameter, nominal values (sim/physics.toml).
struct Physics {
  MotorParams motor;
  MotorSpread motor_spread;
  ContactParams contact;
  BodyParams body;
  ImuParams imu;
  OpticsParams optics;          ///< a modified (ground) gear, nominal levels
  OpticsParams optics_unmodified;  ///< an unmodified gear (weaker, flatter signal)
  NoiseParams noise;
};

/// Read all sections of a physics table ([motor], [motor_spread], [contact],
/// [body], [imu], [optics], [optics_unmodified], [noise]) into p. Require
/// mode for the defaults, Override mode for a scenario's [physics].
void read_physics(ParamTable& t, Physics& p);

/// The defaults: sim/physics.toml as embedded at build time (parsed once,
/// Require mode, every key present).
const Physics& physics_defaults();
/// The embedded text of sim/physics.toml.
const char* physics_toml_text();

/// One robot: everything the simulator needs, already drawn.
struct RobotProfile {
  std::string name;             ///< e.g. "paper-54" or "random-17"
  int id = 0;                   ///< the paper's robot ID, or the random index
  bool modified_gear[2] = {true, true};  ///< ground gear (Fig. 12b), per wheel (0 = left)
  Drive::Params drive;
  OpticsParams optics[2];       ///< 0 = left, 1 = right
  NoiseParams noise;
  double manual_correction = 0; ///< the paper's manual correction coefficient (§4.1; robot 64: 3)
};

/// Table 2 of the paper: signal levels (8-bit ADC counts, averaged over 10
/// wheel rotations) and calibration times.
struct Table2Row {
  int n, robot_id;
  int r_max, r_min, r_pp;
  int l_max, l_min, l_pp;
  double large_dp_s, small_dp_s;
  bool modified;                ///< rows 8-10 are the unmodified gears
};
extern const Table2Row kTable2[10];

/// How Table 2's levels are measured here (the paper: "averaged for 10
/// rotations of the wheels"): the wheel turns at a constant P = 120 samples
/// per turn (the middle of the calibrated P = 90..160; 9.92 turns/s,
/// 358 mm/s), sampled at the paper's rate (one sample per wheel every
/// 2 x 105 ticks at 250 kHz = 840 µs, wheel 1 half a cycle after wheel 0),
/// exposure 140 µs, motor driven, noise on with the default switches
/// (white, H-bridge, MCU, communication; second board off), displacement
/// events off (Table 2 describes the undisturbed signal). Per turn (120
/// consecutive samples from angle 0) the max and min of the 8-bit ADC
/// values; max and min are the means over `turns` turns, pp = max - min.
struct Table2Levels {
  double max = 0, min = 0, pp = 0;
};
Table2Levels measure_table2_levels(const OpticsParams& optics, const NoiseParams& noise, uint64_t seed,
                                   uint64_t robot_index, int wheel, int turns = 10);

/// Fit one wheel's gain_v and eccentricity (and, above the eccentricity cap
/// of 0.095 mm, the gap) so that measure_table2_levels() gives `max` / `min`
/// averaged over `seeds` fixed noise seeds of the fit's own (so a profile
/// does not depend on the run's seed). Returns the fitted parameters (displacement settings kept).
OpticsParams fit_optics_levels(const OpticsParams& base, const NoiseParams& noise, double max, double min,
                               uint64_t robot_index, int wheel, double tol = 0.25, int seeds = 1);

/// The paper profile: 10 robots (index i = Table 2 row i + 1) whose
/// per-wheel max / min / peak-to-peak reproduce Table 2 (within ±3 counts,
/// measured as measure_table2_levels() says). Per wheel the optics start
/// from phys.optics (rows 1-7, ground gears) or phys.optics_unmodified
/// (rows 8-10); gain_v and ecc_mm are fitted to the row's max / min (an
/// override of them only moves the fit's start), gap_mm is kept unless the
/// run-out would exceed 0.095 mm (then the gap shrinks instead), every other
/// key (noise, tooth depth, flats, alpha, ...) is honoured and the fit keeps
/// Table 2's levels under it. The gears (run-out phase, per-tooth
/// irregularities via gear_seed) are fixed, independent of `seed`; the
/// motors are drawn from `seed` (draw_motor, streams MotorLeft / MotorRight,
/// one warm_gain per robot). About 15 ms for the 10 robots.
std::vector<RobotProfile> paper_profiles(const Physics& phys, uint64_t seed);
/// A random robot from the same distributions (index = robot number): per
/// wheel peak-to-peak uniform in [21, 44] and min uniform in [44, 138] with
/// max = min + pp <= 177 (Table 2's ranges), 30 % unmodified gears (3 of
/// Table 2's 10), levels fitted as for the paper robots. Its draws use the
/// robot index + 1000000 so random robot i never shares draws with paper
/// robot i under the same seed.
RobotProfile random_profile(const Physics& phys, uint64_t seed, uint64_t index);

}  // namespace sim
}  // namespace glint
