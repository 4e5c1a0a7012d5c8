// `glint experiment NAME [--robots N] [--seed S] [--trials T] [--json FILE]
// [--plot DIR] [--threads N]`: the paper's experiments (§5) on simulated
// robots running the core in closed loop (glint/sim/experiments.hpp). Each
// prints a fixed-width table with the paper's figure beside glint's and a
// "how to read" line, and (with --json) writes the same numbers as JSON
// (atomically). NAME is one of
//   calibration   Table 2 levels, calibration time for ΔP = 20 and warm-on-cold
//   move180       Table 3: move(180), Δh / Δv, odometer and slip errors
//   rotate90      90° rotations, odometry alone and with the inertial reference
//   drift         Fig. 9 as numbers: periods over 3 min, open loop and auto-corrected;
//                 also a gnuplot .dat + .gp and the PNG / SVG they render
// Progress (robots done / total, elapsed) goes to stderr when it is a terminal.
#pragma once

#include <cstdint>
#include <ostream>
#include <string>

namespace glint::app {

struct ExperimentOptions {
  std::string name;      // calibration | move180 | rotate90 | drift
  int robots = 10;       // Table 2 rows first, then random robots
  uint64_t seed = 1;
  int trials = 0;        // 0 = the experiment's default (move180 3, rotate90 10)
  int threads = 0;       // 0 = all cores
  std::string json;      // output JSON file ("" = none)
  std::string plot;      // drift: plot directory ("" = beside --json, or ./glint-drift)
};

// Runs one experiment. Errors are one line on `err`; returns kExitOk,
// kExitBadInput (unknown name, bad option) or kExitIoError (an output
// could not be written; a JSON file is then left as it was).
int run_experiment(const ExperimentOptions& o, std::ostream& out, std::ostream& err);

}  // namespace glint::app
