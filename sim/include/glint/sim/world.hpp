// glint/sim/world.hpp — many robots of one scenario in one arena, in parallel.
//
// The World owns one Robot per scenario robot and the arena. It advances in
// chunks of simulated time (WorldOptions::chunk_s): every robot runs its own
// scheduler cycles up to the chunk's end (Robot::run_until, robots in
// parallel on oneTBB, each reading the arena as it was at the chunk's start),
// then the pushes on movable objects are applied serially in robot order.
// Robots share nothing but the read-only arena during a chunk, so the result
// does not depend on the number of threads or on how TBB splits the work:
// the same scenario and seed give the same bytes with 1 or 64 threads.
#pragma once

#include <cstddef>
#include <cstdint>
#include <functional>
#include <memory>
#include <vector>

#include "robot.hpp"
#include "scenario.hpp"

namespace glint {
namespace sim {

struct WorldOptions {
  int threads = 0;          ///< worker threads (0 = all cores; 1 = serial, no TBB)
  /// Simulated time per chunk, s. Objects move between chunks, so a pushed
  /// object lags its pusher by at most one chunk (10 ms: 3 mm at 300 mm/s).
  /// Without movable objects the World uses at least 1 s (nothing couples
  /// the robots then, and the result is the same for any chunk length).
  double chunk_s = 0.01;
};

class World {
 public:
  /// Builds the robots (Robot(profile, options, seed, k, start), the
  /// scenario's timeline each). Keeps its own copy of the scenario.
  explicit World(Scenario s, const WorldOptions& opt = WorldOptions());
  ~World();
  World(const World&) = delete;
  World& operator=(const World&) = delete;

  /// Called after every chunk, on the calling thread, with the simulated time
  /// reached. A robot's records may be read (and drained) there.
  using Progress = std::function<void(double t_s)>;

  /// Advance every robot to t_s (clamped to the scenario's duration). Chunks
  /// end on the grid k * chunk_s; a t_s between grid points ends a chunk
  /// early, so with movable objects stopping at other times than run() does
  /// applies the pushes at other times (without objects it changes nothing).
  void run_until(double t_s, const Progress& progress = Progress());
  /// Run to the scenario's end.
  void run(const Progress& progress = Progress()) { run_until(scenario_.duration_s, progress); }

  double time_s() const { return t_s_; }
  size_t size() const { return robots_.size(); }
  Robot& robot(size_t i) { return *robots_[i]; }
  const Robot& robot(size_t i) const { return *robots_[i]; }
  const Arena& arena() const { return arena_; }
  const Scenario& scenario() const { return scenario_; }
  /// Total displacement applied to each object so far (path length), m.
  const std::vector<double>& object_moved_m() const { return moved_; }

 private:
  void step_robots(double t_s);
  void apply_pushes();

  struct Pool;  // the oneTBB task arena (world.cpp)

  Scenario scenario_;
  WorldOptions opt_;
  Arena arena_;
  std::vector<std::unique_ptr<Robot>> robots_;
  std::unique_ptr<Pool> pool_;
  std::vector<double> moved_;
  double t_s_ = 0;
  uint64_t chunks_ = 0;
};

}  // namespace sim
}  // namespace glint
