// The World: robots of a scenario in parallel (see world.hpp).
#include "glint/sim/world.hpp"

#include <tbb/blocked_range.h>
#include <tbb/info.h>
#include <tbb/parallel_for.h>
#include <tbb/task_arena.h>

#include <algorithm>
#include <cmath>

namespace glint {
namespace sim {

struct World::Pool {
  // More threads than the machine has cores run no faster (and make oneTBB
  // warn): at most the default concurrency.
  explicit Pool(int threads)
      : arena(threads > 0 ? std::min(threads, tbb::info::default_concurrency()) : tbb::task_arena::automatic) {}
  tbb::task_arena arena;
};

World::World(Scenario s, const WorldOptions& opt) : scenario_(std::move(s)), opt_(opt), arena_(scenario_.arena) {
  if (!(opt_.chunk_s > 0)) opt_.chunk_s = 0.01;
  // Without movable objects nothing couples the robots, and a longer chunk
  // changes no result (each robot runs whole scheduler cycles either way):
  // 1 s keeps the scheduling overhead negligible and each robot's state
  // (~15 kB: gear tables, channels, records) in the core's caches for 2381
  // cycles at a time (with 1,000 robots the states do not fit the L2 cache:
  // at 0.1 s the swarm benchmark spent ~6 % more CPU time reloading them).
  if (arena_.objects.empty()) opt_.chunk_s = std::max(opt_.chunk_s, 1.0);
  robots_.reserve(scenario_.robots.size());
  for (size_t k = 0; k < scenario_.robots.size(); ++k) {
    const ScenarioRobot& r = scenario_.robots[k];
    robots_.push_back(std::make_unique<Robot>(r.profile, scenario_.options, scenario_.seed, k, r.start));
    robots_.back()->set_timeline(r.timeline);
    robots_.back()->reserve_poses(scenario_.duration_s);
  }
  moved_.assign(arena_.objects.size(), 0.0);
  if (opt_.threads != 1 && robots_.size() > 1) pool_ = std::make_unique<Pool>(opt_.threads);
}

World::~World() = default;

void World::step_robots(double t_s) {
  const size_t n = robots_.size();
  if (!pool_) {
    for (size_t i = 0; i < n; ++i) robots_[i]->run_until(t_s, arena_);
    return;
  }
  const Arena& arena = arena_;
  auto& robots = robots_;
  pool_->arena.execute([&] {
    tbb::parallel_for(tbb::blocked_range<size_t>(0, n), [&](const tbb::blocked_range<size_t>& r) {
      for (size_t i = r.begin(); i != r.end(); ++i) robots[i]->run_until(t_s, arena);
    });
  });
}

void World::apply_pushes() {
  if (arena_.objects.empty()) return;
  // Robot order, on one thread: the object ends where the same pushes in the
  // same order put it, whatever the threads did.
  for (auto& r : robots_) {
    const ObjectPush p = r->drive().push();
    r->drive().clear_push();
    if (p.object < 0 || size_t(p.object) >= arena_.objects.size()) continue;
    Object& o = arena_.objects[size_t(p.object)];
    o.x += p.dx;
    o.y += p.dy;
    if (arena_.walls) {  // an object stops at the walls
      o.x = std::min(std::max(o.x, o.radius_m), arena_.width_m - o.radius_m);
      o.y = std::min(std::max(o.y, o.radius_m), arena_.height_m - o.radius_m);
    }
    moved_[size_t(p.object)] += std::hypot(p.dx, p.dy);
  }
}

void World::run_until(double t_s, const Progress& progress) {
  t_s = std::min(t_s, scenario_.duration_s);
  while (t_s_ < t_s) {
    // Chunk ends on a fixed grid (k * chunk_s), not accumulated.
    double next = double(chunks_ + 1) * opt_.chunk_s;
    if (next > t_s) {
      next = t_s;
    } else {
      ++chunks_;
    }
    step_robots(next);
    apply_pushes();
    t_s_ = next;
    if (progress) progress(t_s_);
    if (next == t_s) break;
  }
}

}  // namespace sim
}  // namespace glint
