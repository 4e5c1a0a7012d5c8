// `glint compare` (compare_traces, run_compare as main() calls it): a robot's
// two wheel traces say which way and how fast it curves.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <sstream>
#include <string>

#include <nlohmann/json.hpp>

#include "app_test_util.hpp"
#include "compare.hpp"
#include "simulate.hpp"

namespace glint::app {
namespace {

using testing::read_file;
using testing::TempDir;

// One paper robot driven open loop for 10 s: the same commanded speed on
// both wheels (the nominal motor's feed-forward, no calibrator), so its
// hand-assembled wheels turn at different speeds, as in
// scenarios/paper-straight.toml.
const char* const kOpenLoop =
    "name = \"open\"\n"
    "duration_s = 10\n"
    "seed = 1\n"
    "[sample]\npose_interval_s = 0.01\n"
    "[arena]\nwidth_mm = 4000\nheight_mm = 4000\nwalls = false\n"
    "[[robot]]\nprofile = \"paper:54\"\nx_mm = 2000\ny_mm = 2000\nheading_deg = 90\n"
    "[[robot.command]]\nat_s = 0\nspeed_mm_s = [344, 344]\n";

// The options for paper-54's two traces in `dir` (as simulated() leaves them).
CompareOptions paper54(const std::string& dir) {
  CompareOptions o;
  o.left = dir + "left.trace.csv";
  o.right = dir + "right.trace.csv";
  return o;
}

std::string simulated(const TempDir& d) {
  SimulateOptions o;
  o.scenario = d.write("open.toml", kOpenLoop);
  o.out = d.file("out");
  o.threads = 1;
  std::ostringstream so, se;
  EXPECT_EQ(run_simulate(o, so, se), kExitOk) << se.str();
  return o.out + "/paper-54/";
}

// Differential drive: the body turns at (v_right - v_left) / B. Each
// wheel's goneDistance from its second to its last period (whole turns)
// over the time between is that wheel's speed while turning (within 0.1 %
// of the true wheel travel on such traces: README, Status), so the yaw
// rate compare predicts from the two traces must agree with the
// simulator's true heading change over the same span (~0.5-9.9 s).
// paper-54's left wheel turns ~20 % faster than its right at the same
// command: ~155 °/s clockwise on B = 27 mm (the simulated body's wheel
// base; its truth's turn counts gave 26.8-27.1 mm, a temporary probe).
// Within 2 %, and the
// verdict's direction is the truth's.
TEST(Compare, TheTwoTracesPredictTheTrueTurnRate) {
  TempDir d;
  const std::string dir = simulated(d);
  CompareOptions o = paper54(dir);
  const CompareResult r = compare_traces(o);
  const auto truth = nlohmann::json::parse(read_file(dir + "truth.json"));
  // The truth over the same span: from the later wheel's second period to
  // the earlier one's last (pose rows every 10 ms).
  const auto& rows = truth["pose"]["rows"];
  const double ta = std::max(r.wheel[0].first_period_s, r.wheel[1].first_period_s);
  const double tb = std::min(r.wheel[0].last_period_s, r.wheel[1].last_period_s);
  size_t ia = 0, ib = rows.size() - 1;
  while (ia + 1 < rows.size() && double(rows[ia][0]) < ta) ++ia;
  while (ib > 0 && double(rows[ib][0]) > tb) --ib;
  ASSERT_GT(ib, ia + 500);  // more than 5 s
  const double true_deg_s = (double(rows[ib][3]) - double(rows[ia][3])) / (double(rows[ib][0]) - double(rows[ia][0]));
  std::printf("predicted %.2f deg/s, true %.2f deg/s; left faster by %.1f %%, radius %.0f mm\n", r.turn_deg_s,
              true_deg_s, r.left_faster_pct, r.radius_mm);
  EXPECT_EQ(r.verdict, CompareResult::kCurves);
  EXPECT_TRUE(r.turning_speeds);
  EXPECT_GT(std::fabs(true_deg_s), 30.0);  // the open-loop robot does curve
  EXPECT_NEAR(r.turn_deg_s, true_deg_s, 0.02 * std::fabs(true_deg_s));
  EXPECT_EQ(r.left_faster_pct > 0, true_deg_s < 0);  // left faster: clockwise (heading falls)

  // Swapped, the same robot mirrored: the other way, as fast.
  CompareOptions s = o;
  std::swap(s.left, s.right);
  const CompareResult m = compare_traces(s);
  EXPECT_DOUBLE_EQ(m.turn_deg_s, -r.turn_deg_s);
  EXPECT_DOUBLE_EQ(m.radius_mm, r.radius_mm);

  // The same trace for both wheels: straight.
  CompareOptions same = o;
  same.right = same.left;
  const CompareResult st = compare_traces(same);
  EXPECT_EQ(st.verdict, CompareResult::kStraight);
  EXPECT_EQ(st.turn_deg_s, 0.0);
}

// The report and the JSON carry the same verdict; a missing or bad trace is
// one line naming it, exit 2, and no JSON left behind.
TEST(Compare, ReportsAndRefusesBadTraces) {
  TempDir d;
  const std::string dir = simulated(d);
  CompareOptions o = paper54(dir);
  o.json = d.file("cmp.json");
  std::ostringstream out, err;
  ASSERT_EQ(run_compare(o, out, err), kExitOk) << err.str();
  EXPECT_NE(out.str().find("curves to the right (clockwise)"), std::string::npos) << out.str();
  const auto j = nlohmann::json::parse(read_file(o.json));
  EXPECT_EQ(j["verdict"], "curves");
  EXPECT_LT(j["turn_deg_s"].get<double>(), -30.0);
  EXPECT_GT(j["left"]["mean_speed_mm_s"].get<double>(), j["right"]["mean_speed_mm_s"].get<double>());

  CompareOptions bad = o;
  bad.json = d.file("bad.json");
  bad.right = d.file("missing.csv");
  std::ostringstream o2, e2;
  EXPECT_EQ(run_compare(bad, o2, e2), kExitBadInput);
  EXPECT_NE(e2.str().find("glint compare: "), std::string::npos);
  EXPECT_NE(e2.str().find("missing.csv"), std::string::npos) << e2.str();
  EXPECT_EQ(e2.str().find('\n'), e2.str().size() - 1) << "one line";
  EXPECT_TRUE(o2.str().empty());

  bad.right = d.write("bad.csv", "sample,adc\n0,100\n1,abc\n");
  std::ostringstream o3, e3;
  EXPECT_EQ(run_compare(bad, o3, e3), kExitBadInput);
  EXPECT_NE(e3.str().find("bad.csv:3:"), std::string::npos) << e3.str();

  bad.right = o.right;
  bad.base_mm = -1;
  std::ostringstream o4, e4;
  EXPECT_EQ(run_compare(bad, o4, e4), kExitBadInput);
  EXPECT_NE(e4.str().find("--base"), std::string::npos) << e4.str();
  EXPECT_FALSE(std::filesystem::exists(d.file("bad.json")));
}

// A synthetic wheel: 100 samples per turn, the level 100 +- 30 counts,
// `turning` samples of it, then `still` samples at rest (driven: a stall).
std::string synthetic(const TempDir& d, const std::string& name, int turning, int still) {
  std::string t = "sample,adc,driven\n";
  int k = 0;
  for (; k < turning; ++k)
    t += std::to_string(k) + "," + std::to_string(int(std::lround(100 + 30 * std::cos(2 * M_PI * k / 100.0)))) + ",1\n";
  for (; k < turning + still; ++k) t += std::to_string(k) + ",130,1\n";
  return d.write(name, t);
}

// Robots that do not drive as one: a wheel that stops halfway, one that
// never turns, a trace too short for a span both wheels turn in.
TEST(Compare, AWheelThatStopsOrNeverTurnsIsNotStraight) {
  TempDir d;
  CompareOptions o;
  o.left = synthetic(d, "full.csv", 20000, 0);
  o.right = synthetic(d, "half.csv", 10000, 10000);
  // Both turn at 100 samples per turn until 8.4 s: on that span the robot
  // drives straight; the stop is a stall and says so.
  CompareResult r = compare_traces(o);
  EXPECT_TRUE(r.turning_speeds);
  EXPECT_EQ(r.verdict, CompareResult::kStraight);
  EXPECT_LT(r.span_s, 8.5);
  EXPECT_EQ(r.wheel[1].stats.stalls, 1u);
  std::ostringstream out;
  print_compare(o, r, out);
  EXPECT_NE(out.str().find("right wheel stalled"), std::string::npos) << out.str();

  // A wheel that never turns: no verdict (not "straight").
  o.right = synthetic(d, "flat.csv", 0, 20000);
  r = compare_traces(o);
  EXPECT_EQ(r.verdict, CompareResult::kNone);
  EXPECT_EQ(compare_json(o, r)["verdict"], "none");
  o.left = o.right;
  EXPECT_EQ(compare_traces(o).verdict, CompareResult::kNone);

  // 0.5 s of each: no span of 1 s; the verdict falls back to the mean
  // speeds, and says so.
  o.left = synthetic(d, "short_l.csv", 600, 0);
  o.right = synthetic(d, "short_r.csv", 600, 0);
  r = compare_traces(o);
  EXPECT_FALSE(r.turning_speeds);
  EXPECT_EQ(r.verdict, CompareResult::kStraight);
  std::ostringstream out2;
  print_compare(o, r, out2);
  EXPECT_NE(out2.str().find("mean speeds"), std::string::npos) << out2.str();
}

}  // namespace
}  // namespace glint::app
