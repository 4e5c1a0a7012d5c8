// `glint simulate` end to end (run_simulate, as main() calls it): the files
// it writes, that `glint detect` on a simulated trace sees exactly what the
// robot's own pipeline saw, byte-identical reruns, and that a bad scenario
// is one line, exit 2 and no output.
#include <gtest/gtest.h>

#include <algorithm>
#include <filesystem>
#include <sstream>
#include <string>

#include <nlohmann/json.hpp>

#include "app_test_util.hpp"
#include "detect.hpp"
#include "simulate.hpp"

namespace glint::app {
namespace {

using testing::read_file;
using testing::TempDir;
namespace fs = std::filesystem;

// One robot, 4 s: driven at 300 mm/s, its left wheel held from 1.5 s to
// 2.5 s while driven (a true stall, which the pipeline must see from the
// trace's `driven` column as well), stopped at 3.5 s (not driven: no stall).
const char* const kTiny =
    "name = \"tiny\"\n"
    "duration_s = 4\n"
    "seed = 3\n"
    "[arena]\nwidth_mm = 1000\nheight_mm = 3000\nwalls = false\n"
    "[[robot]]\nprofile = \"paper:54\"\nx_mm = 500\ny_mm = 100\nheading_deg = 90\n"
    "[[robot.command]]\nat_s = 0\nspeed_mm_s = [300, 300]\n"
    "[[robot.command]]\nat_s = 1.5\nblock = \"left\"\n"
    "[[robot.command]]\nat_s = 2.5\nunblock = \"left\"\n"
    "[[robot.command]]\nat_s = 3.5\nstop = true\n";

int simulate(const std::string& scenario, const std::string& out, std::string* err_text = nullptr,
             std::optional<uint64_t> seed = std::nullopt) {
  SimulateOptions o;
  o.scenario = scenario;
  o.out = out;
  o.seed = seed;
  o.threads = 1;
  std::ostringstream so, se;
  const int rc = run_simulate(o, so, se);
  if (err_text) *err_text = se.str();
  return rc;
}

TEST(Simulate, WritesEveryFileAndDetectAgreesWithTheInLoopPipeline) {
  TempDir d;
  const std::string sc = d.write("tiny.toml", kTiny);
  const std::string out = d.file("out");
  std::string err;
  ASSERT_EQ(simulate(sc, out, &err), kExitOk) << err;
  // Nothing but the scenario and the output directory (no temporaries).
  EXPECT_EQ(d.entries(), (std::vector<std::string>{"out", "tiny.toml"}));
  for (const char* f : {"summary.json", "scenario.toml", "paper-54/left.trace.csv", "paper-54/right.trace.csv",
                        "paper-54/left.events.csv", "paper-54/right.events.csv", "paper-54/truth.json"})
    EXPECT_TRUE(fs::is_regular_file(out + "/" + f)) << f;
  EXPECT_EQ(read_file(out + "/scenario.toml"), kTiny);

  const auto summary = nlohmann::json::parse(read_file(out + "/summary.json"));
  const auto& left = summary["robot"][0]["wheels"]["left"];
  // 4 s of 420 us scheduler cycles is 9523 whole cycles; the wheels take
  // turns starting with the left one: 4762 left samples, 4761 right.
  EXPECT_EQ(left["samples"], 4762);
  EXPECT_EQ(summary["robot"][0]["wheels"]["right"]["samples"], 4761);
  EXPECT_EQ(left["stalls_true"], 1);

  // The trace: a header and one row per sample; 0-based sample, the time
  // of the sample (wheel 0 in cycle 2i, at the end of it: (2i+1) x 420 us),
  // the ADC value and the driven flag.
  const std::string trace = read_file(out + "/paper-54/left.trace.csv");
  EXPECT_EQ(trace.rfind("sample,t,adc,driven\n0,0.000420,", 0), 0u) << trace.substr(0, 60);
  EXPECT_EQ(std::count(trace.begin(), trace.end(), '\n'), 4762 + 1);
  const std::string rtrace = read_file(out + "/paper-54/right.trace.csv");
  EXPECT_EQ(rtrace.rfind("sample,t,adc,driven\n0,0.000840,", 0), 0u) << rtrace.substr(0, 60);

  for (const char* w : {"left", "right"}) {
    SCOPED_TRACE(w);
    DetectOptions o;
    o.trace = out + "/paper-54/" + w + ".trace.csv";
    o.events = d.file(std::string(w) + ".detect-events.csv");
    o.summary = d.file(std::string(w) + ".detect-summary.json");
    std::ostringstream e;
    ASSERT_EQ(run_detect(o, e), kExitOk) << e.str();
    // Byte for byte what the robot's own pipeline emitted in the loop.
    const std::string in_loop = read_file(out + "/paper-54/" + w + ".events.csv");
    EXPECT_EQ(read_file(o.events), in_loop);
    const auto ds = nlohmann::json::parse(read_file(o.summary));
    const auto& sw = summary["robot"][0]["wheels"][w];
    EXPECT_EQ(ds["samples"], sw["samples"]);
    EXPECT_EQ(ds["revolutions"], sw["revolutions_pipeline"]);
    EXPECT_EQ(ds["stalls"], sw["stalls_detected"]);
    EXPECT_NEAR(ds["distance_mm"].get<double>(), sw["distance_odometer_mm"].get<double>(), 1e-9);
    // The run is not empty: the wheel turned (300 mm/s x ~3 s is ~25 turns).
    EXPECT_GT(sw["revolutions_true"].get<int>(), 10);
    EXPECT_GT(ds["periods"].get<int>(), 5);
  }
  // The held wheel: the pipeline reports the stall (it is in the events the
  // detect run reproduced above).
  EXPECT_NE(read_file(out + "/paper-54/left.events.csv").find(",stall_start,0\n"), std::string::npos);

  // Truth: the held interval, in samples: [1.5 s, 2.5 s) / 840 us.
  const auto truth = nlohmann::json::parse(read_file(out + "/paper-54/truth.json"));
  const auto& st = truth["wheels"]["left"]["stall_intervals"];
  ASSERT_EQ(st.size(), 1u);
  EXPECT_NEAR(st[0][0].get<double>(), 1.5 / 840e-6, 2);
  EXPECT_NEAR(st[0][1].get<double>(), 2.5 / 840e-6, 2);
  EXPECT_EQ(truth["wheels"]["left"]["revolution_samples"].size(), left["revolutions_true"].get<size_t>());
  EXPECT_GT(truth["pose"]["rows"].size(), 300u);  // every 10 ms
}

TEST(Simulate, SameSeedSameBytesOtherSeedOtherTrace) {
  TempDir d;
  const std::string sc = d.write("tiny.toml", kTiny);
  ASSERT_EQ(simulate(sc, d.file("a")), kExitOk);
  ASSERT_EQ(simulate(sc, d.file("b")), kExitOk);
  ASSERT_EQ(simulate(sc, d.file("c"), nullptr, uint64_t(4)), kExitOk);
  for (const char* f : {"summary.json", "paper-54/left.trace.csv", "paper-54/right.trace.csv",
                        "paper-54/left.events.csv", "paper-54/right.events.csv", "paper-54/truth.json"}) {
    EXPECT_EQ(read_file(d.file("a") + "/" + f), read_file(d.file("b") + "/" + f)) << f;
  }
  EXPECT_NE(read_file(d.file("a") + "/paper-54/left.trace.csv"), read_file(d.file("c") + "/paper-54/left.trace.csv"));
  EXPECT_NE(read_file(d.file("c") + "/summary.json").find("\"seed\": 4"), std::string::npos);
}

TEST(Simulate, TenBitTracesNeedDetectAdcBits10AndTracesCanBeOff) {
  TempDir d;
  // The 10-bit ADC read in full: values up to 1023, four times the 8-bit
  // counts; `glint detect --adc-bits 10` reproduces the in-loop events.
  std::string ten = kTiny;
  ten.replace(ten.find("[arena]"), 7, "[sample]\nadc_bits = 10\n[arena]");
  const std::string sc = d.write("ten.toml", ten);
  ASSERT_EQ(simulate(sc, d.file("out")), kExitOk);
  DetectOptions o;
  o.trace = d.file("out/paper-54/left.trace.csv");
  o.events = d.file("ev.csv");
  o.summary = d.file("sum.json");
  o.adc_bits = 10;
  std::ostringstream e;
  ASSERT_EQ(run_detect(o, e), kExitOk) << e.str();
  EXPECT_EQ(read_file(o.events), read_file(d.file("out/paper-54/left.events.csv")));
  const auto summary = nlohmann::json::parse(read_file(d.file("out/summary.json")));
  EXPECT_EQ(summary["adc_bits"], 10);
  // Robot 54's left wheel peaks near Table 2's 86 counts (8-bit; the
  // summary's signal levels stay in 8-bit counts): in 10 bits that is about
  // 344, above 255, which an 8-bit read must refuse.
  EXPECT_GT(summary["robot"][0]["wheels"]["left"]["signal_max"].get<double>(), 64.0);
  o.adc_bits = 8;
  EXPECT_EQ(run_detect(o, e), kExitBadInput) << "an 8-bit read of a 10-bit trace must fail (out of range)";

  // record_trace = false: events, truth and summary, no traces; and keeping
  // the trace or not changes nothing the pipeline sees (same events).
  std::string off = kTiny;
  off.replace(off.find("[arena]"), 7, "[sample]\nrecord_trace = false\n[arena]");
  ASSERT_EQ(simulate(d.write("off.toml", off), d.file("off")), kExitOk);
  ASSERT_EQ(simulate(d.write("ref.toml", kTiny), d.file("ref")), kExitOk);
  EXPECT_FALSE(fs::exists(d.file("off/paper-54/left.trace.csv")));
  EXPECT_TRUE(fs::exists(d.file("off/paper-54/truth.json")));
  EXPECT_EQ(read_file(d.file("off/paper-54/left.events.csv")), read_file(d.file("ref/paper-54/left.events.csv")));
  EXPECT_GT(read_file(d.file("ref/paper-54/left.events.csv")).size(), 100u);
}

TEST(Simulate, BadScenarioIsOneLineExit2AndNoOutput) {
  TempDir d;
  // Line 4: the robot has no profile.
  const std::string sc = d.write("bad.toml", "duration_s = 1\n\n# a robot\n[[robot]]\nx_mm = 100\ny_mm = 100\n");
  std::string err;
  EXPECT_EQ(simulate(sc, d.file("out"), &err), kExitBadInput);
  EXPECT_EQ(err.rfind("glint simulate: " + sc + ":4:", 0), 0u) << err;
  EXPECT_NE(err.find("key 'robot[0].profile'"), std::string::npos) << err;
  EXPECT_EQ(std::count(err.begin(), err.end(), '\n'), 1) << err;
  EXPECT_EQ(d.entries(), std::vector<std::string>{"bad.toml"});

  // Negative duration, missing file: the same.
  d.write("neg.toml", "duration_s = -1\n[[robot]]\nprofile = \"paper:54\"\n");
  EXPECT_EQ(simulate(d.file("neg.toml"), d.file("out"), &err), kExitBadInput);
  EXPECT_NE(err.find("key 'duration_s'"), std::string::npos) << err;
  EXPECT_EQ(simulate(d.file("missing.toml"), d.file("out"), &err), kExitBadInput);
  EXPECT_NE(err.find("cannot read"), std::string::npos) << err;
  EXPECT_EQ(d.entries(), (std::vector<std::string>{"bad.toml", "neg.toml"}));
}

TEST(Simulate, ReplacesAnEarlierOutputButNotOtherDirectories) {
  TempDir d;
  const std::string sc = d.write("tiny.toml", kTiny);
  // An earlier output is replaced as a whole (a stale robot directory goes).
  ASSERT_EQ(simulate(sc, d.file("out")), kExitOk);
  fs::create_directory(d.file("out/stale-robot"));
  ASSERT_EQ(simulate(sc, d.file("out")), kExitOk);
  EXPECT_FALSE(fs::exists(d.file("out/stale-robot")));
  EXPECT_TRUE(fs::exists(d.file("out/summary.json")));
  EXPECT_EQ(d.entries(), (std::vector<std::string>{"out", "tiny.toml"}));
  // A directory with other things in it is left alone: exit 2.
  fs::create_directory(d.file("mine"));
  d.write("mine/notes.txt", "keep");
  std::string err;
  EXPECT_EQ(simulate(sc, d.file("mine"), &err), kExitBadInput);
  EXPECT_NE(err.find("refusing"), std::string::npos) << err;
  EXPECT_EQ(read_file(d.file("mine/notes.txt")), "keep");
  // A file where the directory should go: exit 2.
  d.write("afile", "x");
  EXPECT_EQ(simulate(sc, d.file("afile"), &err), kExitBadInput);
  EXPECT_EQ(read_file(d.file("afile")), "x");
}

}  // namespace
}  // namespace glint::app
