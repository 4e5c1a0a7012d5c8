// Scenario files (glint/sim/scenario.hpp): what a good one turns into, and
// that every bad one is refused with one line naming the file, the line and
// the full key, e.g. "s.toml:4:1: key 'robot[0].profile': missing (required)".
#include <gtest/gtest.h>

#include <cmath>
#include <string>

#include "glint/sim/scenario.hpp"

namespace glint {
namespace sim {
namespace {

constexpr double kPi = 3.14159265358979323846;

// The repository root, from this file's path (CMake compiles it by absolute path).
std::string source_dir() {
  const std::string f = __FILE__;
  const auto p = f.rfind("/tests/sim/");
  return p == std::string::npos ? std::string(".") : f.substr(0, p);
}

// The ConfigError text of parse_scenario(text), or "" if it loaded.
std::string error_of(const std::string& text) {
  try {
    parse_scenario(text, "s.toml");
  } catch (const ConfigError& e) {
    return e.what();
  }
  return "";
}

// The message must start with "s.toml:LINE:" and name the key.
void expect_error(const std::string& text, int line, const std::string& key, const std::string& what = "") {
  const std::string e = error_of(text);
  SCOPED_TRACE(text);
  ASSERT_FALSE(e.empty()) << "loaded, but should have failed at line " << line << " key " << key;
  EXPECT_EQ(e.rfind("s.toml:" + std::to_string(line) + ":", 0), 0u) << e;
  EXPECT_NE(e.find("key '" + key + "'"), std::string::npos) << e;
  if (!what.empty()) {
    EXPECT_NE(e.find(what), std::string::npos) << e;
  }
  EXPECT_EQ(e.find('\n'), std::string::npos) << "one line: " << e;
}

const char* const kMinimal =
    "duration_s = 2\n"
    "[[robot]]\n"
    "profile = \"paper:54\"\n";

TEST(Scenario, MinimalLoadsWithDefaults) {
  const Scenario s = parse_scenario(kMinimal, "dir/minimal.toml");
  EXPECT_EQ(s.name, "minimal");  // the file name without .toml
  EXPECT_EQ(s.duration_s, 2.0);
  EXPECT_EQ(s.seed, 1u);
  EXPECT_EQ(s.options.adc_bits, 8);
  EXPECT_TRUE(s.options.record_trace);
  EXPECT_TRUE(s.options.noise.white && s.options.noise.comm && !s.options.noise.second_board);
  // Default arena: 1 m x 1 m with walls.
  EXPECT_EQ(s.arena.width_m, 1.0);
  EXPECT_TRUE(s.arena.walls);
  ASSERT_EQ(s.robots.size(), 1u);
  EXPECT_EQ(s.robots[0].name, "paper-54");  // Table 2 row 1 is robot 54
  EXPECT_EQ(s.robots[0].profile.id, 54);
  EXPECT_TRUE(s.robots[0].timeline.empty());  // robots start stopped
  // Packed placement: the first grid cell's middle is one robot radius +
  // 10 mm from each wall (pitch = diameter + 20 mm).
  const double r = s.robots[0].profile.drive.body.radius_m;
  EXPECT_NEAR(s.robots[0].start.x, r + 0.010, 1e-12);
  EXPECT_NEAR(s.robots[0].start.y, r + 0.010, 1e-12);
}

TEST(Scenario, CommandsBecomeActionsSharedFirstThenOwnSortedByTime) {
  const Scenario s = parse_scenario(
      "duration_s = 10\n"
      "[[command]]\n at_s = 0\n speed_mm_s = [300, 280]\n"
      "[[command]]\n at_s = 5\n stop = true\n"
      "[[robot]]\n profile = \"paper:row2\"\n x_mm = 200\n y_mm = 300\n heading_deg = 90\n"
      "[[robot.command]]\n at_s = 5\n block = \"both\"\n"
      "[[robot.command]]\n at_s = 1\n pwm = [0.5, -0.25]\n"
      "[[robot.command]]\n at_s = 2\n load_n = 0.1\n"
      "[[robot.command]]\n at_s = 6\n unblock = \"right\"\n",
      "s.toml");
  ASSERT_EQ(s.robots.size(), 1u);
  const ScenarioRobot& r = s.robots[0];
  EXPECT_EQ(r.profile.id, 80);  // row 2
  EXPECT_NEAR(r.start.x, 0.2, 1e-12);
  EXPECT_NEAR(r.start.y, 0.3, 1e-12);
  EXPECT_NEAR(r.start.theta, kPi / 2, 1e-12);
  const std::vector<Action>& t = r.timeline;
  ASSERT_EQ(t.size(), 7u);  // "both" is two actions
  EXPECT_EQ(t[0].kind, Action::Speed);
  EXPECT_EQ(t[0].a, 300.0);
  EXPECT_EQ(t[0].b, 280.0);
  EXPECT_EQ(t[1].kind, Action::Pwm);
  EXPECT_EQ(t[1].t_s, 1.0);
  EXPECT_EQ(t[1].b, -0.25);
  EXPECT_EQ(t[2].kind, Action::Load);
  EXPECT_EQ(t[2].a, 0.1);
  // At 5 s the shared stop comes before the robot's own block (stable sort).
  EXPECT_EQ(t[3].kind, Action::Stop);
  EXPECT_EQ(t[4].kind, Action::Block);
  EXPECT_EQ(t[4].a, 0.0);
  EXPECT_EQ(t[5].kind, Action::Block);
  EXPECT_EQ(t[5].a, 1.0);
  EXPECT_EQ(t[6].kind, Action::Unblock);
  EXPECT_EQ(t[6].a, 1.0);
}

TEST(Scenario, ControllerCommands) {
  // The robot's own controller (core RobotCore): calibrate, pick calibrated
  // speed index 4 (of 0..9), move 180 mm (the paper's move(180)), rotate
  // -90 degrees ending on the inertial heading, halt, restart the board.
  const Scenario s = parse_scenario(
      "duration_s = 60\n[[robot]]\nprofile = \"paper:54\"\n"
      "[[robot.command]]\nat_s = 0\ncalibrate = true\n"
      "[[robot.command]]\nat_s = 20\nset_speed = 4\n"
      "[[robot.command]]\nat_s = 21\nmove_mm = 180\n"
      "[[robot.command]]\nat_s = 30\nrotate_deg = -90\nuse_gyro = true\n"
      "[[robot.command]]\nat_s = 40\nhalt = true\n"
      "[[robot.command]]\nat_s = 45\nrestart = true\n",
      "s.toml");
  const std::vector<Action>& t = s.robots[0].timeline;
  ASSERT_EQ(t.size(), 6u);
  EXPECT_EQ(t[0].kind, Action::Calibrate);
  EXPECT_EQ(t[1].kind, Action::SetSpeed);
  EXPECT_EQ(t[1].a, 4.0);
  EXPECT_EQ(t[2].kind, Action::Move);
  EXPECT_EQ(t[2].a, 180.0);
  EXPECT_EQ(t[3].kind, Action::Rotate);
  EXPECT_EQ(t[3].a, -90.0);
  EXPECT_EQ(t[3].b, 1.0);
  EXPECT_EQ(t[4].kind, Action::Halt);
  EXPECT_EQ(t[5].kind, Action::Restart);
  const std::string head = "duration_s = 10\n[[robot]]\nprofile = \"paper:54\"\n[[robot.command]]\nat_s = 1\n";
  expect_error(head + "set_speed = 10\n", 6, "robot[0].command[0].set_speed", "outside");
  expect_error(head + "move_mm = 10\nuse_gyro = true\n", 7, "robot[0].command[0].use_gyro", "only with rotate_deg");
  expect_error(head + "calibrate = false\n", 6, "robot[0].command[0].calibrate");
  expect_error(head + "restart = false\n", 6, "robot[0].command[0].restart");
}

TEST(Scenario, PaperAllIsTable2InOrderAndRandomRobotsAreNumbered) {
  const Scenario s = parse_scenario(
      "duration_s = 1\n"
      "[arena]\n width_mm = 2000\n height_mm = 2000\n placement = \"spread\"\n"
      "[[arena.object]]\n x_mm = 1000\n y_mm = 1000\n radius_mm = 40\n mass_g = 30\n floor_mu = 0.3\n"
      "[[robot]]\n profile = \"paper:all\"\n"
      "[[robot]]\n profile = \"random\"\n count = 3\n random_heading = true\n"
      "[[robot]]\n profile = \"paper:54\"\n",
      "s.toml");
  ASSERT_EQ(s.robots.size(), 14u);
  for (int i = 0; i < 10; ++i) EXPECT_EQ(s.robots[size_t(i)].profile.id, kTable2[i].robot_id);
  EXPECT_EQ(s.robots[10].name, "random-0");
  EXPECT_EQ(s.robots[12].name, "random-2");
  EXPECT_EQ(s.robots[13].name, "paper-54-2");  // unique output names
  // Random headings differ from robot to robot; the others are 0.
  EXPECT_NE(s.robots[10].start.theta, s.robots[11].start.theta);
  EXPECT_EQ(s.robots[0].start.theta, 0.0);
  // Automatic placement: inside the walls, off the object, no two robots
  // overlapping.
  for (size_t i = 0; i < s.robots.size(); ++i) {
    const Pose& p = s.robots[i].start;
    const double r = s.robots[i].profile.drive.body.radius_m;
    EXPECT_GE(p.x - r, 0.0);
    EXPECT_LE(p.x + r, 2.0);
    EXPECT_GE(p.y - r, 0.0);
    EXPECT_LE(p.y + r, 2.0);
    EXPECT_GT(std::hypot(p.x - 1.0, p.y - 1.0), 0.040 + r);
    for (size_t j = 0; j < i; ++j) {
      const Pose& q = s.robots[j].start;
      EXPECT_GT(std::hypot(p.x - q.x, p.y - q.y), 2 * r) << i << " " << j;
    }
  }
  // Spread: the 14 robots use the arena, not one corner (4 x 4 cells of
  // 500 mm, the middle ones sit beside the object).
  double ymax = 0;
  for (const ScenarioRobot& r : s.robots) ymax = std::max(ymax, r.start.y);
  EXPECT_GT(ymax, 1.5);
}

TEST(Scenario, SeedOverrideAndArenaUnits) {
  const Scenario s = parse_scenario(
      "name = \"x\"\nduration_s = 1\nseed = 7\n"
      "[sample]\n adc_bits = 10\n record_trace = false\n pose_interval_s = 0\n"
      "[noise]\n comm = false\n second_board = true\n comm_rate_hz = 9\n"
      "[arena]\n width_mm = 500\n height_mm = 400\n walls = false\n"
      "[[robot]]\n profile = \"paper:18\"\n",
      "s.toml", uint64_t(42));
  EXPECT_EQ(s.name, "x");
  EXPECT_EQ(s.seed, 42u);  // --seed wins over the file's
  EXPECT_EQ(s.options.adc_bits, 10);
  EXPECT_FALSE(s.options.record_trace);
  EXPECT_EQ(s.options.pose_interval_s, 0.0);
  EXPECT_FALSE(s.options.noise.comm);
  EXPECT_TRUE(s.options.noise.second_board);
  EXPECT_EQ(s.physics.noise.comm_rate_hz, 9.0);  // the schedule override
  EXPECT_EQ(s.robots[0].profile.noise.comm_rate_hz, 9.0);
  EXPECT_EQ(s.arena.width_m, 0.5);
  EXPECT_EQ(s.arena.height_m, 0.4);
  EXPECT_FALSE(s.arena.walls);
}

TEST(Scenario, PhysicsOverridesApplyToAllOrOneRobot) {
  const Physics& d = physics_defaults();
  const double v = d.motor.supply_v * 0.9;  // a weaker battery: 90 % of the nominal Li-Po
  const std::string sv = std::to_string(v);
  const Scenario all = parse_scenario("duration_s = 1\n[physics.motor]\nsupply_v = " + sv +
                                          "\n[[robot]]\nprofile = \"paper:54\"\n",
                                      "s.toml");
  EXPECT_NEAR(all.physics.motor.supply_v, v, 1e-6);
  EXPECT_NEAR(all.robots[0].profile.drive.motor[0].supply_v, v, 1e-6);
  const Scenario one = parse_scenario("duration_s = 1\n[[robot]]\nprofile = \"paper:54\"\n"
                                      "[robot.physics.motor]\nsupply_v = " + sv +
                                          "\n[[robot]]\nprofile = \"paper:54\"\n",
                                      "s.toml");
  EXPECT_NEAR(one.robots[0].profile.drive.motor[0].supply_v, v, 1e-6);
  EXPECT_EQ(one.robots[1].profile.drive.motor[0].supply_v, d.motor.supply_v);
  EXPECT_EQ(one.physics.motor.supply_v, d.motor.supply_v);
}

TEST(Scenario, ShippedScenariosLoad) {
  // scenarios/*.toml as documented in the README.
  for (const char* f : {"paper-straight", "warming-3min", "blocked-wheel", "swarm-10", "restart"}) {
    const std::string path = source_dir() + "/scenarios/" + f + ".toml";
    SCOPED_TRACE(path);
    Scenario s;
    ASSERT_NO_THROW(s = load_scenario(path));
    EXPECT_EQ(s.name, f);
    EXPECT_GT(s.duration_s, 0);
  }
  EXPECT_EQ(load_scenario(source_dir() + "/scenarios/paper-straight.toml").robots.size(), 10u);
  EXPECT_EQ(load_scenario(source_dir() + "/scenarios/swarm-10.toml").robots.size(), 10u);
}

// ---- bad files: the line and the key --------------------------------------

TEST(ScenarioErrors, UnknownKeys) {
  // A typo at the top level (line 2), in a robot (line 4), in a command
  // (line 7), in a physics section (line 3): never silently ignored.
  expect_error("duration_s = 1\ncolour = \"red\"\n[[robot]]\nprofile = \"paper:54\"\n", 2, "colour", "unknown key");
  expect_error("duration_s = 1\n[[robot]]\nprofile = \"paper:54\"\nspeed = 3\n", 4, "robot[0].speed", "unknown key");
  expect_error("duration_s = 1\n[[robot]]\nprofile = \"paper:54\"\n[[robot.command]]\nat_s = 0\nstop = true\nnow = 1\n",
               7, "robot[0].command[0].now", "unknown key");
  expect_error("duration_s = 1\n[physics.motor]\nnot_a_param = 3\n[[robot]]\nprofile = \"paper:54\"\n", 3,
               "physics.motor.not_a_param", "unknown key");
  expect_error("duration_s = 1\n[physics.nosuchsection]\nx = 3\n[[robot]]\nprofile = \"paper:54\"\n", 2,
               "physics.nosuchsection", "unknown key");
  expect_error("duration_s = 1\n[arena]\nwidht_mm = 3\n[[robot]]\nprofile = \"paper:54\"\n", 3, "arena.widht_mm");
}

TEST(ScenarioErrors, WrongTypes) {
  expect_error("duration_s = \"long\"\n[[robot]]\nprofile = \"paper:54\"\n", 1, "duration_s", "expected a number");
  expect_error("duration_s = 1\n[[robot]]\nprofile = 54\n", 3, "robot[0].profile", "expected a string");
  expect_error("duration_s = 1\n[[robot]]\nprofile = \"paper:54\"\n[[robot.command]]\nat_s = 0\npwm = \"fast\"\n", 6,
               "robot[0].command[0].pwm", "array");
  expect_error("duration_s = 1\n[sample]\nrecord_trace = 1\n[[robot]]\nprofile = \"paper:54\"\n", 3,
               "sample.record_trace", "true or false");
  expect_error("duration_s = 1\n[sample]\nadc_bits = 9\n[[robot]]\nprofile = \"paper:54\"\n", 3, "sample.adc_bits",
               "8 or 10");
  expect_error("duration_s = 1\nrobot = 3\n", 2, "robot", "array of tables");
}

TEST(ScenarioErrors, DurationMustBePositive) {
  expect_error("duration_s = -5\n[[robot]]\nprofile = \"paper:54\"\n", 1, "duration_s", "> 0");
  expect_error("duration_s = 0\n[[robot]]\nprofile = \"paper:54\"\n", 1, "duration_s", "> 0");
  // Absent: named, with the table's line (the document starts at line 1).
  expect_error("[[robot]]\nprofile = \"paper:54\"\n", 1, "duration_s", "missing");
}

TEST(ScenarioErrors, RobotProfileMissingOrUnknown) {
  // The [[robot]] header is on line 3: a missing key is reported there.
  expect_error("duration_s = 1\n\n[[robot]]\nx_mm = 100\ny_mm = 100\n", 3, "robot[0].profile", "missing");
  expect_error("duration_s = 1\n[[robot]]\nprofile = \"paper:54\"\n[[robot]]\nprofile = \"paper:99\"\n", 5,
               "robot[1].profile", "no paper robot with ID 99");
  expect_error("duration_s = 1\n[[robot]]\nprofile = \"paper:row11\"\n", 3, "robot[0].profile", "no Table 2 row");
  expect_error("duration_s = 1\n[[robot]]\nprofile = \"jasmine\"\n", 3, "robot[0].profile", "unknown profile");
  expect_error("duration_s = 1\n", 1, "robot", "no robots");
}

TEST(ScenarioErrors, BadCommands) {
  const std::string head = "duration_s = 10\n[[robot]]\nprofile = \"paper:54\"\n[[robot.command]]\n";  // 4 lines
  expect_error(head + "at_s = 11\nstop = true\n", 5, "robot[0].command[0].at_s", "outside");
  expect_error(head + "at_s = -1\nstop = true\n", 5, "robot[0].command[0].at_s", "outside");
  expect_error(head + "stop = true\n", 4, "robot[0].command[0].at_s", "missing");
  expect_error(head + "at_s = 1\nblock = \"middle\"\n", 6, "robot[0].command[0].block", "\"left\"");
  // Two actions in one command: the command's table (line 4) is named.
  expect_error(head + "at_s = 1\nstop = true\npwm = [1, 1]\n", 4, "robot[0].command[0]", "exactly one");
  expect_error(head + "at_s = 1\n", 4, "robot[0].command[0]", "needs one of");
  expect_error(head + "at_s = 1\npwm = [1.5, 1]\n", 6, "robot[0].command[0].pwm", "outside");
  expect_error(head + "at_s = 1\npwm = [1]\n", 6, "robot[0].command[0].pwm", "got 1");
  expect_error(head + "at_s = 1\nstop = false\n", 6, "robot[0].command[0].stop");
  expect_error(head + "at_s = 1\nload_n = -1\n", 6, "robot[0].command[0].load_n", "outside");
}

TEST(ScenarioErrors, BadPlacementAndNames) {
  // x_mm without y_mm; a start pose for an entry of 10 robots; a robot
  // against the wall (radius > 10 mm); a name that cannot be a directory.
  expect_error("duration_s = 1\n[[robot]]\nprofile = \"paper:54\"\nx_mm = 100\n", 4, "robot[0].x_mm", "together");
  expect_error("duration_s = 1\n[[robot]]\nprofile = \"paper:all\"\nx_mm = 100\ny_mm = 100\n", 4, "robot[0].x_mm",
               "one robot");
  expect_error("duration_s = 1\n[[robot]]\nprofile = \"paper:54\"\nx_mm = 5\ny_mm = 100\n", 4, "robot[0].x_mm",
               "walls");
  expect_error("duration_s = 1\n[[robot]]\nprofile = \"paper:54\"\nname = \"../up\"\n", 4, "robot[0].name");
  // 200 robots do not fit into 300 x 300 mm.
  expect_error("duration_s = 1\n[arena]\nwidth_mm = 300\nheight_mm = 300\n[[robot]]\nprofile = \"random\"\ncount = 200\n",
               2, "arena", "no room");
}

TEST(ScenarioErrors, SyntaxErrorAndMissingFile) {
  const std::string e = error_of("duration_s = 1\n[[robot]\n");
  EXPECT_EQ(e.rfind("s.toml:2:", 0), 0u) << e;
  try {
    load_scenario("/nonexistent/x.toml");
    FAIL() << "loaded a missing file";
  } catch (const ConfigError& ex) {
    EXPECT_NE(std::string(ex.what()).find("/nonexistent/x.toml: cannot read"), std::string::npos) << ex.what();
  }
}

}  // namespace
}  // namespace sim
}  // namespace glint
