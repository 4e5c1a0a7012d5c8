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

/// The paper profile: 10 robots whose per-wheel max / min / peak-to-peak
/// reproduce Table 2 (within ±3 counts), motors drawn from the spread.
std::vector<RobotProfile> paper_profiles(const Physics& phys, uint64_t seed);
/// A random robot from the same distributions (index = robot number).
RobotProfile random_profile(const Physics& phys, uint64_t seed, uint64_t index);

}  // namespace sim
}  // namespace glint
