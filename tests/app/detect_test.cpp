#include "detect.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <sstream>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "app_test_util.hpp"

namespace glint::app {
namespace {

using testing::read_file;
using testing::TempDir;

// A clean synthetic wheel: offset 90, eccentricity 30 pk-pk at `period`
// samples per turn, 12 teeth of 6 counts.
std::string wheel_trace(int samples, double period, bool with_driven = true,
                        double ecc_pp = 30, double tooth_pp = 6) {
  std::string s = with_driven ? "sample,adc,driven\n" : "sample,adc\n";
  for (int n = 0; n < samples; ++n) {
    const double ph = 2.0 * 3.14159265358979323846 * n / period;
    const long v = std::lround(90 + ecc_pp / 2 * std::sin(ph) + tooth_pp / 2 * std::sin(12 * ph));
    s += std::to_string(n) + "," + std::to_string(v) + (with_driven ? ",1\n" : "\n");
  }
  return s;
}

struct DetectRun {
  int rc;
  std::string err;
};

DetectRun detect(const TempDir& d, const std::string& trace_content, DetectOptions o = {}) {
  o.trace = d.write("trace.csv", trace_content);
  o.events = d.file("events.csv");
  o.summary = d.file("summary.json");
  std::ostringstream err;
  const int rc = run_detect(o, err);
  return {rc, err.str()};
}

// On every failure: exit 2, one line naming file and line, no files left.
void expect_bad_input(const std::string& content, const std::string& needle) {
  TempDir d;
  const DetectRun r = detect(d, content);
  EXPECT_EQ(r.rc, kExitBadInput) << r.err;
  EXPECT_NE(r.err.find(needle), std::string::npos) << r.err;
  EXPECT_EQ(r.err.rfind("glint detect: ", 0), 0u) << r.err;
  ASSERT_FALSE(r.err.empty());
  EXPECT_EQ(r.err.find('\n'), r.err.size() - 1) << "exactly one line: " << r.err;
  EXPECT_EQ(d.entries(), std::vector<std::string>{"trace.csv"}) << "output or temp file left behind";
}

TEST(FormatQ4, TrimsTrailingZeros) {
  char b[16];
  auto f = [&](uint32_t q4) { return std::string(b, format_q4(b, q4)); };
  EXPECT_EQ(f(0), "0");
  EXPECT_EQ(f(16 * 130), "130");
  EXPECT_EQ(f(16 * 130 + 8), "130.5");
  EXPECT_EQ(f(16 * 130 + 4), "130.25");
  EXPECT_EQ(f(16 * 130 + 1), "130.0625");
  EXPECT_EQ(f(0xFFFF), "4095.9375");
}

TEST(ChannelParams, DerivedFromOptions) {
  DetectOptions o;
  auto p = channel_params_for(o);
  EXPECT_EQ(p.min_period, 50);  // 860 mm/s at 1190 Hz: the odometer's day without wrap
  EXPECT_EQ(p.max_period, 400);
  EXPECT_EQ(p.teeth, 12);
  EXPECT_EQ(p.adc_bits, 8);
  EXPECT_NEAR(p.perimeter_q8 / 256.0 / 50.0, 3.14159265 * 11.5, 1e-3);  // mm
  o.mode = glint::Mode::Tooth;
  p = channel_params_for(o);
  EXPECT_EQ(p.min_period, 4);   // max(2, floor(50/12))
  EXPECT_EQ(p.max_period, 34);  // ceil(400/12)
  o.mode = glint::Mode::Wheel;
  o.rate_hz = 2 * kPaperRateHz;
  p = channel_params_for(o);
  EXPECT_EQ(p.min_period, 100);
  EXPECT_EQ(p.max_period, 800);
  o.rate_hz = 100 * kPaperRateHz;  // longest period beyond Q12.4
  EXPECT_THROW(channel_params_for(o), std::invalid_argument);
}

TEST(RunDetect, WritesEventsAndSummary) {
  TempDir d;
  const int n = 20000;
  const DetectRun r = detect(d, "# synthetic\n" + wheel_trace(n, 130.0));
  ASSERT_EQ(r.rc, kExitOk) << r.err;
  EXPECT_TRUE(r.err.empty()) << r.err;
  EXPECT_EQ(d.entries(), (std::vector<std::string>{"events.csv", "summary.json", "trace.csv"}));

  const auto j = nlohmann::json::parse(read_file(d.file("summary.json")));
  EXPECT_EQ(j.at("samples").get<int>(), n);
  for (const char* key : {"revolutions", "distance_mm", "mean_period", "stalls", "mode", "rate_hz",
                          "diameter_mm", "teeth", "adc_bits", "rejected", "mean_speed_mm_s",
                          "stalled_at_end", "stall_samples"})
    EXPECT_TRUE(j.contains(key)) << key;
  EXPECT_EQ(j.at("mode"), "wheel");
  EXPECT_TRUE(j.at("revolutions").is_number());
  EXPECT_TRUE(j.at("distance_mm").is_number());
  EXPECT_TRUE(j.at("mean_period").is_number() || j.at("mean_period").is_null());
  EXPECT_TRUE(j.at("stalled_at_end").is_boolean());

  // Events: header, known names, non-decreasing samples, in-range indices,
  // and as many stall_start rows as the summary's stalls.
  std::istringstream ev(read_file(d.file("events.csv")));
  std::string line;
  ASSERT_TRUE(std::getline(ev, line));
  EXPECT_EQ(line, "sample,event,value");
  long last = -1;
  int stall_starts = 0, periods = 0;
  double period_sum = 0;
  while (std::getline(ev, line)) {
    const auto c1 = line.find(',');
    const auto c2 = line.find(',', c1 + 1);
    ASSERT_NE(c2, std::string::npos) << line;
    const long sample = std::stol(line.substr(0, c1));
    const std::string name = line.substr(c1 + 1, c2 - c1 - 1);
    const double value = std::stod(line.substr(c2 + 1));
    EXPECT_GE(sample, last);
    EXPECT_LT(sample, n);
    last = sample;
    EXPECT_TRUE(name == "period" || name == "rejected" || name == "stall_start" ||
                name == "stall_end")
        << name;
    if (name == "stall_start") ++stall_starts;
    if (name == "period") {
      ++periods;
      period_sum += value;
    }
  }
  EXPECT_EQ(stall_starts, j.at("stalls").get<int>());
  if (periods) {
    EXPECT_NEAR(j.at("mean_period").get<double>(), period_sum / periods, 1e-9);
  }
}

TEST(RunDetect, ToothModeRevolutionsAreTurnsOverTeeth) {
  TempDir d;
  DetectOptions o;
  o.mode = glint::Mode::Tooth;
  // Strong teeth, weak eccentricity: a clear signal for the tooth detector.
  const DetectRun r = detect(d, wheel_trace(20000, 130.0, false, 4, 30), o);
  ASSERT_EQ(r.rc, kExitOk) << r.err;
  const auto j = nlohmann::json::parse(read_file(d.file("summary.json")));
  EXPECT_EQ(j.at("mode"), "tooth");
  EXPECT_TRUE(j.at("revolutions").is_number());
  EXPECT_EQ(j.at("min_period"), 4);
  EXPECT_EQ(j.at("max_period"), 34);
  // The tooth-mode channel is used: periods are per tooth (130/12 samples).
  ASSERT_TRUE(j.at("mean_period").is_number()) << j.dump();
  EXPECT_NEAR(j.at("mean_period").get<double>(), 130.0 / 12, 2.0);
}

TEST(RunDetect, OverwritesExistingOutputsOnlyOnSuccess) {
  TempDir d;
  d.write("events.csv", "old");
  d.write("summary.json", "old");
  DetectRun r = detect(d, "adc\n1\nx\n");
  EXPECT_EQ(r.rc, kExitBadInput);
  EXPECT_EQ(read_file(d.file("events.csv")), "old");
  EXPECT_EQ(read_file(d.file("summary.json")), "old");
  r = detect(d, wheel_trace(1000, 130.0));
  EXPECT_EQ(r.rc, kExitOk) << r.err;
  EXPECT_NE(read_file(d.file("summary.json")), "old");
}

TEST(RunDetect, BadInputLeavesNothing) {
  expect_bad_input("", "trace.csv:1: ");
  expect_bad_input("# nothing\n", "trace.csv:1: no header");
  expect_bad_input("sample,value\n0,1\n", "trace.csv:1: header has no 'adc' column");
  expect_bad_input("adc\n", "trace.csv:1: no data rows");
  expect_bad_input(wheel_trace(3000, 130.0) + "3000,abc,1\n", "trace.csv:3002: 'abc' in column adc is not an integer");
  expect_bad_input(wheel_trace(3000, 130.0) + "3000,256,1\n", "trace.csv:3002: '256' in column adc is out of range");
  expect_bad_input("adc,driven\n1,1\n2\n", "trace.csv:3: 1 field, expected 2");
  expect_bad_input("adc,driven\n1,3\n", "trace.csv:2: '3' in column driven");
}

TEST(RunDetect, TenBitRange) {
  TempDir d;
  DetectOptions o;
  o.adc_bits = 10;
  EXPECT_EQ(detect(d, "adc\n1023\n0\n", o).rc, kExitOk);
  TempDir d2;
  const DetectRun r = detect(d2, "adc\n1023\n1024\n", o);
  EXPECT_EQ(r.rc, kExitBadInput);
  EXPECT_NE(r.err.find("trace.csv:3: '1024' in column adc is out of range 0..1023"), std::string::npos)
      << r.err;
  EXPECT_EQ(d2.entries(), std::vector<std::string>{"trace.csv"});
}

TEST(RunDetect, MissingTrace) {
  TempDir d;
  DetectOptions o;
  o.trace = d.file("nope.csv");
  o.events = d.file("events.csv");
  o.summary = d.file("summary.json");
  std::ostringstream err;
  EXPECT_EQ(run_detect(o, err), kExitBadInput);
  EXPECT_NE(err.str().find("nope.csv: cannot open"), std::string::npos) << err.str();
  EXPECT_TRUE(d.entries().empty());
}

TEST(RunDetect, UnwritableOutputDirectory) {
  TempDir d;
  DetectOptions o;
  o.trace = d.write("trace.csv", "adc\n1\n");
  o.events = d.file("no/such/dir/events.csv");
  o.summary = d.file("summary.json");
  std::ostringstream err;
  EXPECT_EQ(run_detect(o, err), kExitIoError);
  EXPECT_NE(err.str().find("events.csv"), std::string::npos) << err.str();
  EXPECT_EQ(d.entries(), std::vector<std::string>{"trace.csv"});
}

TEST(RunDetect, SameOutputTwiceIsRefused) {
  TempDir d;
  DetectOptions o;
  o.trace = d.write("trace.csv", "adc\n1\n");
  o.events = o.summary = d.file("out");
  std::ostringstream err;
  EXPECT_EQ(run_detect(o, err), kExitBadInput);
  EXPECT_EQ(d.entries(), std::vector<std::string>{"trace.csv"});
}

}  // namespace
}  // namespace glint::app
