// File formats and the command-line tools.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <sstream>
#include <string>

#include "score.hpp"
#include "synth.hpp"
#include "trace_io.hpp"

using namespace glint::test;
using namespace glint::tools;

namespace {

// A scratch directory, removed at exit.
struct ScratchDir {
  std::string path;
  ~ScratchDir() {
    if (!path.empty() && std::system(("rm -rf '" + path + "'").c_str()) != 0) std::fprintf(stderr, "cannot remove %s\n", path.c_str());
  }
};

std::string tmpdir() {
  static ScratchDir dir;
  std::string& d = dir.path;
  if (d.empty()) {
    char tmpl[] = "/tmp/glint_tools_test_XXXXXX";
    const char* p = mkdtemp(tmpl);
    if (!p) std::abort();
    d = p;
  }
  return d;
}

std::string slurp(const std::string& path) {
  std::ifstream in(path);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

int run(const std::string& cmd, std::string* out = nullptr) {
  const std::string full = cmd + " > " + tmpdir() + "/stdout.txt 2> " + tmpdir() + "/stderr.txt";
  const int rc = std::system(full.c_str());
  if (out) *out = slurp(tmpdir() + "/stdout.txt");
  return WIFEXITED(rc) ? WEXITSTATUS(rc) : -1;
}

}  // namespace

TEST(TraceIo, CsvAndTruthRoundTrip) {
  const SynthTrace tr = generate(preset("mixed"), 3, 120);
  const std::string csv = tmpdir() + "/t.csv", js = tmpdir() + "/t.json";
  write_trace_csv(csv, tr);
  TruthMeta meta{"mixed", 3, param_values(preset("mixed"))};
  write_truth_json(js, tr.truth, meta);

  std::ifstream in(csv);
  std::string line;
  std::getline(in, line);
  EXPECT_EQ(line, "sample,t,adc,driven");
  uint64_t n = 0;
  while (std::getline(in, line)) {
    unsigned long long s;
    double t;
    unsigned adc, drv;
    ASSERT_EQ(std::sscanf(line.c_str(), "%llu,%lf,%u,%u", &s, &t, &adc, &drv), 4) << line;
    ASSERT_EQ(s, n);
    ASSERT_EQ(adc, tr.adc[n]);
    ASSERT_EQ(drv, tr.driven[n]);
    ASSERT_NEAR(t, n / tr.truth.sample_rate, 1e-6);
    ++n;
  }
  EXPECT_EQ(n, tr.size());

  const SynthTruth back = read_truth_json(js);
  EXPECT_EQ(back.samples, tr.truth.samples);
  EXPECT_DOUBLE_EQ(back.sample_rate, tr.truth.sample_rate);
  EXPECT_DOUBLE_EQ(back.distance_mm, tr.truth.distance_mm);
  ASSERT_EQ(back.rev_pos.size(), tr.truth.rev_pos.size());
  for (size_t i = 0; i < back.rev_pos.size(); ++i) ASSERT_NEAR(back.rev_pos[i], tr.truth.rev_pos[i], 5e-4);
  ASSERT_EQ(back.tooth_pos.size(), tr.truth.tooth_pos.size());
  ASSERT_EQ(back.stalls.size(), tr.truth.stalls.size());
  for (size_t i = 0; i < back.stalls.size(); ++i) {
    EXPECT_EQ(back.stalls[i].start, tr.truth.stalls[i].start);
    EXPECT_EQ(back.stalls[i].end, tr.truth.stalls[i].end);
  }
  EXPECT_EQ(back.not_driven.size(), tr.truth.not_driven.size());
  ASSERT_EQ(back.speed_changes.size(), tr.truth.speed_changes.size());
  EXPECT_GT(back.speed_changes.size(), 5u);  // mixed: speed and load steps
}

TEST(TraceIo, EventsCsvParsing) {
  const std::string p = tmpdir() + "/ev.csv";
  {
    std::ofstream f(p);
    f << "# comment\nsample,event,value\n10,period,130.5\n12,rejected,260\n20,stall_start,0\n30,stall_end,0\n40,other,1\n";
  }
  PipelineOutput o;
  read_events_csv(p, o);
  ASSERT_EQ(o.periods.size(), 1u);
  EXPECT_EQ(o.periods[0].sample, 10u);
  EXPECT_DOUBLE_EQ(o.periods[0].value, 130.5);
  ASSERT_EQ(o.rejected.size(), 1u);
  ASSERT_EQ(o.stall_starts.size(), 1u);
  ASSERT_EQ(o.stall_ends.size(), 1u);
  {
    std::ofstream f(p);
    f << "sample,event,value\n10,period,abc\n";
  }
  PipelineOutput bad;
  try {
    read_events_csv(p, bad);
    FAIL() << "no throw";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find(":2:"), std::string::npos) << e.what();
  }
  {
    std::ofstream f(p);
  }
  EXPECT_THROW(read_events_csv(p, bad), std::runtime_error);
}

TEST(Tools, SynthAndScoreCommandLine) {
  const std::string d = tmpdir();
  ASSERT_EQ(run(std::string(GLINT_SYNTH_EXE) + " --preset blocked --seed 4 --seconds 40 --out " + d +
                "/c.csv --truth " + d + "/c.json"),
            0);
  const SynthTruth truth = read_truth_json(d + "/c.json");
  const SynthTrace tr = generate(preset("blocked"), 4, 40);
  EXPECT_EQ(truth.samples, tr.size());
  EXPECT_EQ(truth.rev_pos.size(), tr.truth.rev_pos.size());
  // oracle events as `glint detect` would write them
  {
    std::ofstream f(d + "/EVENTS.csv");
    f << "sample,event,value\n";
    const auto& c = truth.rev_pos;
    size_t si = 0;
    for (size_t k = 1; k < c.size(); ++k) {
      const uint64_t s = static_cast<uint64_t>(std::ceil(c[k]));
      while (si < truth.stalls.size() && truth.stalls[si].start + 50 < s) {
        f << truth.stalls[si].start + 50 << ",stall_start,0\n" << truth.stalls[si].end + 50 << ",stall_end,0\n";
        ++si;
      }
      f << s << ",period," << (c[k] - c[k - 1]) << "\n";
    }
    std::ofstream g(d + "/SUMMARY.json");
    g << "{\"samples\": " << truth.samples << ", \"revolutions\": 1, \"distance_mm\": " << truth.distance_mm * 1.002
      << ", \"mean_period\": 130, \"stalls\": 1}\n";
  }
  std::string out;
  ASSERT_EQ(run(std::string(GLINT_SCORE_EXE) + " --truth " + d + "/c.json --events " + d + "/EVENTS.csv --summary " +
                    d + "/SUMMARY.json --json " + d + "/score.json --max-wrong-rate 0.0005 --max-latency 0.3",
                &out),
            0)
      << out;
  EXPECT_NE(out.find("wrong=0"), std::string::npos) << out;
  EXPECT_NE(out.find("dist_err=+0.200%"), std::string::npos) << out;
  EXPECT_NE(out.find("false=0"), std::string::npos) << out;
  EXPECT_NE(slurp(d + "/score.json").find("\"coverage\""), std::string::npos);
  ASSERT_EQ(run(std::string(GLINT_SCORE_EXE) + " --truth " + d + "/c.json --events " + d + "/EVENTS.csv --summary " +
                    d + "/SUMMARY.json --explain 3",
                &out),
            0);
  EXPECT_NE(out.find("wrong periods by situation:"), std::string::npos) << out;
  // a limit broken -> exit 3
  EXPECT_EQ(run(std::string(GLINT_SCORE_EXE) + " --truth " + d + "/c.json --events " + d + "/EVENTS.csv --summary " +
                d + "/SUMMARY.json --max-dist-err 0.1"),
            3);
  // bad input -> exit 1
  EXPECT_EQ(run(std::string(GLINT_SCORE_EXE) + " --truth " + d + "/nope.json --events " + d + "/EVENTS.csv --summary " +
                d + "/SUMMARY.json"),
            1);
  EXPECT_NE(run(std::string(GLINT_SYNTH_EXE) + " --preset nope --out " + d + "/x.csv"), 0);
  EXPECT_NE(run(std::string(GLINT_SYNTH_EXE) + " --set bogus=1 --out " + d + "/x.csv"), 0);
  ASSERT_EQ(run(std::string(GLINT_SYNTH_EXE) + " --list", &out), 0);
  EXPECT_NE(out.find("flat_minima"), std::string::npos);
}
