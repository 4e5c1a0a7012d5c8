// The `glint` command line: argument parsing only; the work is in detect.cpp,
// compare.cpp, demo.cpp, simulate.cpp, experiment.cpp.
#include <CLI/CLI.hpp>

#include <iostream>
#include <string>

#include "compare.hpp"
#include "demo.hpp"
#include "detect.hpp"
#include "experiment.hpp"
#include "simulate.hpp"

namespace {

// The trace options `glint detect` and `glint compare` share.
void add_trace_options(CLI::App* c, double& rate_hz, double& diameter_mm, unsigned& adc_bits) {
  c->add_option("--rate", rate_hz, "Sampling rate per wheel in Hz")->default_str("1190.476")->check(CLI::PositiveNumber);
  c->add_option("--diameter", diameter_mm, "Wheel diameter in mm")
      ->capture_default_str()
      ->check(CLI::Range(0.001, 400.0));
  c->add_option("--adc-bits", adc_bits, "ADC resolution of the trace")
      ->capture_default_str()
      ->check(CLI::IsMember({8u, 10u}));
}

}  // namespace

int main(int argc, char** argv) {
  using glint::app::DetectOptions;

  CLI::App app{"glint: encoder-free wheel odometry for microrobots"};
  app.require_subcommand(1);

  DetectOptions det;
  auto* detect = app.add_subcommand(
      "detect", "Run one wheel's ADC trace (CSV) through the pipeline; write events and a summary");
  detect->add_option("trace", det.trace, "Input trace CSV (header row; column 'adc', optional 'driven')")
      ->required();
  detect->add_option("--events", det.events, "Output events CSV (sample,event,value)")->required();
  detect->add_option("--summary", det.summary, "Output summary JSON")->required();
  add_trace_options(detect, det.rate_hz, det.diameter_mm, det.adc_bits);
  detect->add_option("--teeth", det.teeth, "Gear teeth per wheel turn")
      ->capture_default_str()
      ->check(CLI::Range(1, 255));
  std::string mode = "wheel";
  detect->add_option("--mode", mode, "One period per wheel turn, or one per gear tooth")
      ->capture_default_str()
      ->check(CLI::IsMember({"wheel", "tooth"}));

  glint::app::CompareOptions cmp;
  auto* compare = app.add_subcommand(
      "compare", "Run a robot's left and right wheel traces through the pipeline; print both and which way it curves");
  compare->add_option("left", cmp.left, "Left wheel's trace CSV (as glint detect reads)")->required();
  compare->add_option("right", cmp.right, "Right wheel's trace CSV")->required();
  compare->add_option("--json", cmp.json, "Also write the report as JSON (atomically)");
  add_trace_options(compare, cmp.rate_hz, cmp.diameter_mm, cmp.adc_bits);
  compare->add_option("--base", cmp.base_mm, "Distance between the wheels' contact points in mm")
      ->capture_default_str()
      ->check(CLI::Range(1.0, 1000.0));

  app.add_subcommand("demo", "Run the pipeline on a built-in example signal and print the result");

  glint::app::SimulateOptions sim;
  auto* simulate = app.add_subcommand(
      "simulate", "Run a scenario (TOML) in the simulator; write traces, events, truth and a summary");
  simulate->add_option("scenario", sim.scenario, "Scenario TOML file (format: README.md)")->required();
  simulate->add_option("--out", sim.out, "Output directory (created; an earlier glint simulate output is replaced)")
      ->required();
  uint64_t sim_seed = 0;
  auto* seed_opt = simulate->add_option("--seed", sim_seed, "Replaces the scenario's seed");
  simulate->add_option("--threads", sim.threads, "Worker threads (0 = all cores)")
      ->capture_default_str()
      ->check(CLI::Range(0, 1024));
  simulate->add_flag("--progress", sim.progress, "Print the simulated time on stderr as it goes");

  glint::app::ExperimentOptions exp;
  auto* experiment = app.add_subcommand(
      "experiment", "Run one of the paper's experiments on simulated robots; print paper vs glint (README: Experiments)");
  experiment->add_option("name", exp.name, "calibration | move180 | rotate90 | drift")
      ->required()
      ->check(CLI::IsMember({"calibration", "move180", "rotate90", "drift"}));
  experiment->add_option("--robots", exp.robots, "Robots: Table 2 rows first, then random ones")
      ->capture_default_str()
      ->check(CLI::Range(1, 100000));
  experiment->add_option("--seed", exp.seed, "Seed of every random draw")->capture_default_str();
  experiment->add_option("--trials", exp.trials, "Attempts per robot (0 = default: move180 3, rotate90 10)")
      ->capture_default_str()
      ->check(CLI::Range(0, 10000));
  experiment->add_option("--json", exp.json, "Also write the results as JSON (atomically)");
  experiment->add_option("--plot", exp.plot, "drift: plot directory (default: beside --json, or ./glint-drift)");
  experiment->add_option("--threads", exp.threads, "Worker threads (0 = all cores)")
      ->capture_default_str()
      ->check(CLI::Range(0, 1024));

  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    const int code = app.exit(e);  // prints help, or the error message to stderr
    return code == 0 ? 0 : glint::app::kExitBadInput;
  }

  if (app.got_subcommand("detect")) {
    det.mode = mode == "tooth" ? glint::Mode::Tooth : glint::Mode::Wheel;
    return glint::app::run_detect(det, std::cerr);
  }
  if (app.got_subcommand("compare")) return glint::app::run_compare(cmp, std::cout, std::cerr);
  if (app.got_subcommand("experiment")) return glint::app::run_experiment(exp, std::cout, std::cerr);
  if (app.got_subcommand("simulate")) {
    if (*seed_opt) sim.seed = sim_seed;
    return glint::app::run_simulate(sim, std::cout, std::cerr);
  }
  return glint::app::run_demo(std::cout, std::cerr);
}
