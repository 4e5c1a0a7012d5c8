// `glint simulate SCENARIO.toml --out DIR [--seed S] [--threads N]`: run a
// scenario (glint/sim/scenario.hpp) in the simulator and write, per robot and
// wheel, the trace that `glint detect` reads, the in-loop pipeline's events,
// the ground truth, and a summary. Formats: README.md, "glint simulate".
//
// DIR/
//   summary.json                  per robot and wheel: truth vs pipeline; overall
//   scenario.toml                 a copy of the scenario as read
//   <robot>/left.trace.csv        sample,t,adc,driven  (the samples the pipeline saw)
//   <robot>/left.events.csv       sample,event,value   (as `glint detect` writes them)
//   <robot>/right.trace.csv, <robot>/right.events.csv
//   <robot>/truth.json            revolutions, stall intervals, wheel travel, pose over time
//
// All of it is written into a hidden temporary directory beside DIR and
// renamed to DIR only when complete: on any error DIR is untouched (a previous
// output there survives) and nothing is left behind.
#pragma once

#include <cstdint>
#include <optional>
#include <ostream>
#include <string>

namespace glint::app {

struct SimulateOptions {
  std::string scenario;              // input SCENARIO.toml
  std::string out;                   // output directory
  std::optional<uint64_t> seed;      // replaces the scenario's seed
  int threads = 0;                   // 0 = all cores
  bool progress = false;             // progress lines on stderr
};

// Runs `glint simulate`. Errors are one line on `err`; returns kExitOk,
// kExitBadInput (bad scenario or options: nothing is created) or
// kExitIoError (an output could not be written: nothing is left).
// On success one line on `out` (robots, simulated time, wall time, speed).
int run_simulate(const SimulateOptions& o, std::ostream& out, std::ostream& err);

}  // namespace glint::app
