// glint/sim/scenario.hpp — a simulation scenario, read from TOML.
//
// A scenario says which robots drive where, what they are commanded over
// time, for how long, with which noise and which physics. It is strict: an
// unknown key, a wrong type or a value out of range is a ConfigError
// "FILE:LINE:COL: key 'robot[0].profile': message" (glint::sim::ParamTable).
// Lengths in a scenario are mm, angles degrees, times s (the names say so).
//
//   name = "paper-straight"      # optional; default: the file name without .toml
//   duration_s = 60               # required, > 0 (at most 1e6)
//   seed = 1                      # optional (default 1); `glint simulate --seed` overrides it
//
//   [sample]                      # optional
//   adc_bits = 8                  # 8 (ADLAR, the paper) or 10
//   record_trace = true           # keep every ADC sample (the trace CSVs); default true
//   pose_interval_s = 0.01        # truth pose interval, s (0 = none); default 0.01
//
//   [noise]                       # optional: switches (all default true but second_board)
//   white = true                  # white noise at the ADC input
//   hbridge = true                # H-bridge interference after a driven motion phase
//   mcu = true                    # micro-controller switching interference
//   comm = true                   # IR communication spikes and bursts
//   second_board = false          # the main board running beside the motor board (Fig. 8b)
//   comm_rate_hz = 2.0            # communication schedule: messages per second (overrides
//   comm_len_s = 0.02             #   physics noise.comm_rate_hz / noise.comm_len_s)
//
//   [arena]                       # optional; default 1000 x 1000 mm with walls, no objects
//   width_mm = 1000
//   height_mm = 1000
//   walls = true
//   placement = "packed"          # automatic start positions: "packed" (rows from the
//                                 #   (0, 0) corner, diameter + 20 mm apart) or "spread"
//                                 #   (over the whole arena)
//   [[arena.object]]              # movable discs the robots can push (all keys required)
//   x_mm = 500
//   y_mm = 600
//   radius_mm = 25
//   mass_g = 30
//   floor_mu = 0.3
//
//   [physics.motor]               # optional: any key of any section of sim/physics.toml,
//   warm_gain = 0.15              #   applied over the defaults for all robots
//
//   [[command]]                   # optional: a timeline shared by all robots (see below)
//   at_s = 0
//   speed_mm_s = [300, 300]
//
//   [[robot]]                     # at least one
//   profile = "paper:54"          # required: "paper:<ID>" (Table 2 robot ID),
//                                 #   "paper:row<N>" (Table 2 row 1..10), "paper:all"
//                                 #   (the 10 paper robots), or "random"
//   count = 1                     # optional: repeat this entry (random robots: how many)
//   name = "left-pusher"          # optional: output name (default: the profile's name,
//                                 #   e.g. "paper-54", "random-3"; "-<k>" added for count > 1)
//   x_mm = 100                    # optional start pose (x_mm and y_mm together; only for an
//   y_mm = 100                    #   entry that makes one robot); without them the robots
//   heading_deg = 0               #   are placed on a grid over the arena (heading_deg or
//   random_heading = false        #   0; random_heading = true draws one per robot)
//   [robot.physics.optics]        # optional: physics overrides for this entry's robots
//   gap_mm = 1.1                  #   (over the defaults and the scenario's [physics])
//   [[robot.command]]             # optional: this entry's own timeline
//   at_s = 10
//   block = "left"
//
// A command is `at_s` (0 <= at_s <= duration_s) and exactly one of
//   pwm = [l, r]           duties -1..1 (sign: direction); [0, 0] = not driven
//   speed_mm_s = [l, r]    wheel speeds, mm/s (-2000..2000), open-loop feed-forward
//                          from the nominal motor (Robot::pwm_for_speed)
//   stop = true            both motors off (not driven)
//   block = "left" | "right" | "both"    the wheel is held and cannot turn
//   unblock = "left" | "right" | "both"
//   load_n = F             extra force against the motion, N (0..10; 0 = none)
// or one of the robot's own controller (core RobotCore, as the firmware runs
// it: calibrator + motion controller; pwm / speed_mm_s return to open loop):
//   move_mm = D            move D mm (signed) at the selected speed, stop at goneDistance
//   rotate_deg = A         rotate in place A degrees (> 0 counter-clockwise);
//                          with use_gyro = true: end on the inertial heading
//   set_speed = i          calibrated speed index 0..9 (P = 90 ... 160 samples per turn)
//   calibrate = true       calibrate all 10 speeds
//   halt = true            the controller's stop
// A robot's timeline is the shared [[command]] list followed by its own
// [[robot.command]] list, sorted by at_s (stable: at the same time the shared
// commands come first, then in file order). Robots start stopped.
//
// Random draws are deterministic in the seed: robot k of the scenario (0-based,
// in file order, "paper:all" expanding to rows 1..10) is Robot(profile, options,
// seed, k, start); random robots are random_profile(physics, seed, j) for the
// j-th random robot; random headings come from Rng(seed, k, Stream::Scenario).
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "drive.hpp"
#include "param_table.hpp"
#include "profiles.hpp"
#include "robot.hpp"

namespace glint {
namespace sim {

struct ScenarioRobot {
  std::string name;             ///< unique in the scenario (an output directory name)
  RobotProfile profile;         ///< drawn, with the physics overrides applied
  Pose start;                   ///< SI (m, rad)
  std::vector<Action> timeline; ///< sorted by t_s
};

struct Scenario {
  std::string file;             ///< where it was read from (messages)
  std::string name;
  double duration_s = 0;
  uint64_t seed = 1;
  RobotOptions options;         ///< the same for every robot
  double comm_rate_hz = -1, comm_len_s = -1;  ///< the [noise] schedule override (< 0 = none)
  Arena arena;                  ///< SI
  Physics physics;              ///< defaults + [physics] (+ the [noise] schedule)
  std::vector<ScenarioRobot> robots;
};

/// Reads and checks a scenario file; `seed` (if set) replaces the file's seed
/// (before any draw). Throws ConfigError (one line, FILE:LINE:COL: key ...).
Scenario load_scenario(const std::string& path, std::optional<uint64_t> seed = std::nullopt);
/// The same from text; `file` names the source in messages.
Scenario parse_scenario(const std::string& text, const std::string& file,
                        std::optional<uint64_t> seed = std::nullopt);

/// The time of sample `i` of wheel `w` (the end of the measurement phase
/// that took it): the scheduler samples wheel 0 in cycle 0, wheel 1 in
/// cycle 1, ..., so t = (2 i + w + 1) * Robot::cycle_s().
inline double sample_time_s(uint64_t i, int w) { return double(2 * i + uint64_t(w) + 1) * Robot::cycle_s(); }

}  // namespace sim
}  // namespace glint
