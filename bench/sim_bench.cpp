// Google Benchmark of the simulator (sim/): robot-seconds simulated per
// wall-clock second, at full signal fidelity (every noise source on, the
// closed loop: drive, optics, ADC, both WheelChannels, truth recording; the
// trace itself is not kept, as in a large experiment).
//   BM_OneRobot      one paper robot, 60 s, one thread.
//                    Target (issue 3): >= 5,000x real time on one core
//                    (one robot-second in <= 200 us).
//   BM_Robots/1000   1,000 random robots in a 6 m x 6 m arena with walls,
//                    2 s, on 2 threads (oneTBB). Target: >= 10x real time
//                    (10,000 robot-seconds per wall-second).
// After the runs it prints one line per benchmark with the rates and
// whether the target is met. Setting up a swarm (drawing 1,000 profiles,
// each fitted to its signal levels) is done once and not timed; building the
// World (the robots) is not timed either.
#include <benchmark/benchmark.h>

#include <glint/sim/scenario.hpp>
#include <glint/sim/world.hpp>

#include <time.h>

#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <map>
#include <memory>
#include <string>

namespace {

using glint::sim::Scenario;
using glint::sim::World;
using glint::sim::WorldOptions;

const Scenario& one_robot() {
  static const Scenario s = glint::sim::parse_scenario(
      "name = \"bench-one\"\nduration_s = 60\n"
      "[sample]\nrecord_trace = false\npose_interval_s = 0.01\n"
      "[arena]\nwidth_mm = 1000\nheight_mm = 30000\nwalls = false\n"
      "[[command]]\nat_s = 0\npwm = [0.6, 0.6]\n"
      "[[robot]]\nprofile = \"paper:54\"\nheading_deg = 90\n",
      "bench-one.toml");
  return s;
}

const Scenario& swarm(int n) {
  static std::map<int, Scenario> cache;
  auto it = cache.find(n);
  if (it != cache.end()) return it->second;
  // Curving drives (left 0.55, right 0.6) so the robots stay inside the
  // walls and hit them now and then.
  const std::string text =
      "name = \"bench-swarm\"\nduration_s = 2\n"
      "[sample]\nrecord_trace = false\npose_interval_s = 0.1\n"
      "[arena]\nwidth_mm = 6000\nheight_mm = 6000\nwalls = true\nplacement = \"spread\"\n"
      "[[command]]\nat_s = 0\npwm = [0.55, 0.6]\n"
      "[[robot]]\nprofile = \"random\"\nrandom_heading = true\ncount = " + std::to_string(n) + "\n";
  return cache.emplace(n, glint::sim::parse_scenario(text, "bench-swarm.toml")).first->second;
}

struct Rate {
  double robot_s = 0, wall_s = 0, cpu_s = 0;  // cpu_s: the whole process's CPU time (all threads)
};

double process_cpu_s() {
  timespec ts;
  clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &ts);
  return double(ts.tv_sec) + 1e-9 * double(ts.tv_nsec);
}
std::map<std::string, Rate>& rates() {
  static std::map<std::string, Rate> r;
  return r;
}

void run(benchmark::State& state, const Scenario& s, int threads, const std::string& key) {
  WorldOptions o;
  o.threads = threads;
  Rate r;
  for (auto _ : state) {
    state.PauseTiming();
    auto w = std::make_unique<World>(s, o);
    state.ResumeTiming();
    const auto t0 = std::chrono::steady_clock::now();
    const double c0 = process_cpu_s();
    w->run();
    r.cpu_s += process_cpu_s() - c0;
    r.wall_s += std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    r.robot_s += w->time_s() * double(w->size());
    benchmark::DoNotOptimize(w->robot(0).channel(0).distance());
    state.PauseTiming();
    w.reset();
    state.ResumeTiming();
  }
  rates()[key] = r;
  state.counters["robot_s_per_s"] = benchmark::Counter(r.robot_s / r.wall_s);
  state.counters["x_realtime"] = benchmark::Counter(r.robot_s / r.wall_s / double(s.robots.size()));
  state.counters["us_per_robot_s"] = benchmark::Counter(1e6 * r.wall_s / r.robot_s);
  state.counters["cpu_us_per_robot_s"] = benchmark::Counter(1e6 * r.cpu_s / r.robot_s);
}

void BM_OneRobot(benchmark::State& state) { run(state, one_robot(), 1, "one"); }
void BM_Robots(benchmark::State& state) {
  run(state, swarm(int(state.range(0))), int(state.range(1)), "swarm" + std::to_string(state.range(0)));
}

}  // namespace

BENCHMARK(BM_OneRobot)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_Robots)->Args({1000, 2})->ArgNames({"robots", "threads"})->Unit(benchmark::kMillisecond)->UseRealTime();

int main(int argc, char** argv) {
  benchmark::Initialize(&argc, argv);
  if (benchmark::ReportUnrecognizedArguments(argc, argv)) return 1;
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  int rc = 0;
  for (const auto& kv : rates()) {
    const Rate& r = kv.second;
    if (r.wall_s <= 0) continue;
    const double rs = r.robot_s / r.wall_s;
    if (kv.first == "one") {
      const bool met = rs >= 5000;
      std::printf("simulator, one robot, full fidelity, 1 thread: %.0f robot-s per wall-s (%.0fx real time, %.1f us per robot-second) - target >= 5,000x: %s\n",
                  rs, rs, 1e6 / rs, met ? "met" : "NOT MET");
      std::printf("  CPU time %.1f us per robot-second (%.0fx real time on an otherwise idle core)\n",
                  1e6 * r.cpu_s / r.robot_s, r.robot_s / r.cpu_s);
      if (!met) rc = 2;
    } else {
      const int n = std::stoi(kv.first.substr(5));
      const bool met = rs / n >= 10;
      std::printf("simulator, %d robots, 2 threads: %.0f robot-s per wall-s (%.1fx real time) - target >= 10x: %s\n", n,
                  rs, rs / n, met ? "met" : "NOT MET");
      std::printf("  CPU time %.1f us per robot-second over all threads (%.1fx real time on 2 otherwise idle cores)\n",
                  1e6 * r.cpu_s / r.robot_s, 2.0 * r.robot_s / r.cpu_s / n);
      if (!met) rc = 2;
    }
  }
  // Exit status 2 when a target is missed (run-bench.sh reports it); the
  // ctest smoke run ignores it (it only checks that the benchmark runs).
  return std::getenv("GLINT_SIM_BENCH_ENFORCE") ? rc : 0;
}
