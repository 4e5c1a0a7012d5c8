// The World (glint/sim/world.hpp): many robots in parallel must give exactly
// what they give one by one. Every random draw comes from the robot's own
// streams of (seed, robot index), robots share only the arena, read-only
// during a chunk, and object pushes are applied in robot order after it, so
// the number of threads cannot change a single bit.
#include <gtest/gtest.h>

#include <cmath>
#include <string>
#include <vector>

#include "glint/sim/world.hpp"

namespace glint {
namespace sim {
namespace {

// Two robots with all noise on and a busy communication schedule (spikes),
// robot 0 driving into a 40 mm disc 60 mm ahead (it pushes it), robot 1
// driving a curve with its left wheel held for a second (a stall). 3 s.
const char* const kScenario =
    "duration_s = 3\n"
    "[noise]\ncomm_rate_hz = 20\n"
    "[arena]\nwidth_mm = 1000\nheight_mm = 1000\n"
    "[[arena.object]]\nx_mm = 200\ny_mm = 100\nradius_mm = 20\nmass_g = 20\nfloor_mu = 0.3\n"
    "[[robot]]\nprofile = \"paper:54\"\nx_mm = 100\ny_mm = 100\nheading_deg = 0\n"
    "[[robot.command]]\nat_s = 0\npwm = [0.7, 0.7]\n"
    "[[robot]]\nprofile = \"random\"\nx_mm = 500\ny_mm = 500\nheading_deg = 90\n"
    "[[robot.command]]\nat_s = 0\npwm = [0.5, 0.6]\n"
    "[[robot.command]]\nat_s = 1\nblock = \"left\"\n"
    "[[robot.command]]\nat_s = 2\nunblock = \"left\"\n";

Scenario scenario(std::optional<uint64_t> seed = std::nullopt, const char* text = kScenario) {
  return parse_scenario(text, "world.toml", seed);
}

struct Snapshot {
  std::vector<std::vector<uint16_t>> adc;
  std::vector<std::vector<uint8_t>> driven;
  std::vector<std::vector<uint64_t>> ev_sample, revs;
  std::vector<std::vector<double>> ev_value;
  std::vector<double> pose, objects;
};

Snapshot snapshot(const World& w) {
  Snapshot s;
  for (size_t i = 0; i < w.size(); ++i) {
    const Robot& r = w.robot(i);
    for (int k = 0; k < 2; ++k) {
      const WheelRecord& rec = r.record(k);
      s.adc.push_back(rec.adc);
      s.driven.push_back(rec.driven);
      s.revs.push_back(rec.revolutions);
      std::vector<uint64_t> es;
      std::vector<double> ev;
      for (const PipelineEvent& e : rec.events) {
        es.push_back(e.sample * 16 + e.kind);
        ev.push_back(e.value);
      }
      s.ev_sample.push_back(es);
      s.ev_value.push_back(ev);
    }
    for (const TruthPose& p : r.poses()) {
      s.pose.push_back(p.pose.x);
      s.pose.push_back(p.pose.y);
      s.pose.push_back(p.pose.theta);
      s.pose.push_back(p.gyro_heading);
    }
  }
  for (const Object& o : w.arena().objects) {
    s.objects.push_back(o.x);
    s.objects.push_back(o.y);
  }
  return s;
}

// Bit-for-bit equal (doubles compared with ==, not a tolerance).
void expect_same(const Snapshot& a, const Snapshot& b) {
  EXPECT_TRUE(a.adc == b.adc);
  EXPECT_TRUE(a.driven == b.driven);
  EXPECT_TRUE(a.revs == b.revs);
  EXPECT_TRUE(a.ev_sample == b.ev_sample);
  EXPECT_TRUE(a.ev_value == b.ev_value);
  EXPECT_TRUE(a.pose == b.pose);
  EXPECT_TRUE(a.objects == b.objects);
}

Snapshot run(const Scenario& s, int threads, double chunk_s = 0.01) {
  WorldOptions o;
  o.threads = threads;
  o.chunk_s = chunk_s;
  World w(s, o);
  w.run();
  return snapshot(w);
}

TEST(World, SameSeedSameBitsAndThePushIsReal) {
  const Scenario s = scenario();
  World w(s);
  w.run();
  const Snapshot a = snapshot(w);
  // 3 s at the paper's rate: 3 / 840 us = 3571 samples per wheel.
  EXPECT_EQ(w.robot(0).record(0).samples, 3571u);
  ASSERT_EQ(a.adc[0].size(), 3571u);
  // The test means something only if the object was pushed: robot 0 drives
  // at a few hundred mm/s towards a disc whose centre is 100 mm ahead; with
  // the body's collision radius (about 21 mm) and the disc's 20 mm, contact
  // comes after about 60 mm, well within the 3 s.
  EXPECT_GT(w.object_moved_m()[0], 0.005) << "the object was not pushed";
  // Robot 1's left wheel was held from 1 s to 2 s while driven: one true stall.
  EXPECT_EQ(w.robot(1).record(0).stalls.size(), 1u);
  expect_same(a, run(s, 0));
}

TEST(World, DifferentSeedsDiffer) {
  const Snapshot a = run(scenario(uint64_t(1)), 1);
  const Snapshot b = run(scenario(uint64_t(2)), 1);
  ASSERT_EQ(a.adc.size(), b.adc.size());
  for (size_t i = 0; i < a.adc.size(); ++i) EXPECT_FALSE(a.adc[i] == b.adc[i]) << "wheel trace " << i;
  EXPECT_FALSE(a.pose == b.pose);
}

TEST(World, OneTwoAndFourThreadsGiveTheSameBits) {
  const Scenario s = scenario();
  const Snapshot one = run(s, 1);
  expect_same(one, run(s, 2));
  expect_same(one, run(s, 4));
}

TEST(World, ManyRobotsOnThreadsEqualSerial) {
  // 40 random robots, no objects: 1 vs 3 threads.
  const Scenario s = parse_scenario(
      "duration_s = 1\n[arena]\nwidth_mm = 2000\nheight_mm = 2000\nplacement = \"spread\"\n"
      "[[command]]\nat_s = 0\npwm = [0.6, 0.55]\n"
      "[[robot]]\nprofile = \"random\"\ncount = 40\nrandom_heading = true\n",
      "many.toml");
  expect_same(run(s, 1), run(s, 3));
}

TEST(World, ChunksDoNotChangeARobotWithoutObjects) {
  // Without movable objects a robot in the World is the robot alone: its
  // scheduler runs whole 420 us cycles whatever the chunk boundaries are.
  const Scenario s = parse_scenario(
      "duration_s = 2\n[[robot]]\nprofile = \"paper:28\"\n[[robot.command]]\nat_s = 0\npwm = [0.6, 0.6]\n"
      "[[robot.command]]\nat_s = 1.2345\nstop = true\n",
      "alone.toml");
  World w(s);
  std::vector<double> times;
  w.run([&](double t) { times.push_back(t); });
  Robot alone(s.robots[0].profile, s.options, s.seed, 0, s.robots[0].start);
  alone.set_timeline(s.robots[0].timeline);
  alone.run_until(2.0, s.arena);
  for (int k = 0; k < 2; ++k) {
    EXPECT_TRUE(w.robot(0).record(k).adc == alone.record(k).adc);
    EXPECT_EQ(w.robot(0).record(k).events.size(), alone.record(k).events.size());
  }
  EXPECT_EQ(w.robot(0).drive().pose().x, alone.drive().pose().x);
  // Progress: increasing, ending at the duration.
  ASSERT_FALSE(times.empty());
  for (size_t i = 1; i < times.size(); ++i) EXPECT_GT(times[i], times[i - 1]);
  EXPECT_EQ(times.back(), 2.0);
  EXPECT_EQ(w.time_s(), 2.0);
}

TEST(World, TruthRevolutionsMatchTheWheelTravel) {
  // The truth's completed turns are the travelled wheel angle / 2 pi:
  // wheel_travel / (pi D), D = 11.5 mm (perimeter 36.128 mm), floored.
  World w(scenario());
  w.run();
  for (size_t i = 0; i < w.size(); ++i) {
    const double d_mm = w.robot(i).profile().drive.body.wheel_diameter_m * 1000.0;
    EXPECT_NEAR(d_mm, 11.5, 1e-9);
    for (int k = 0; k < 2; ++k) {
      const double turns = w.robot(i).true_travel_mm(k) / (M_PI * d_mm);
      EXPECT_EQ(double(w.robot(i).record(k).revolutions.size()), std::floor(turns + 1e-9)) << i << " " << k;
    }
  }
}

}  // namespace
}  // namespace sim
}  // namespace glint
