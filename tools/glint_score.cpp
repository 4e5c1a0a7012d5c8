// glint-score: score `glint detect` outputs against a glint-synth truth file.
//   glint-score --truth truth.json --events EVENTS.csv --summary SUMMARY.json [--mode wheel|tooth] [--json score.json]
//               [--explain N]
// Prints one line (Score::to_string()); --explain N adds where the wrong periods
// happened (counts by situation, then the first N with their references). Exit 0 on success, 1 on bad input; with
// --max-wrong-rate / --min-coverage / --max-dist-err / --max-latency given, 3 if a limit is broken.
#include <CLI/CLI.hpp>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>
#include <string>

#include "score.hpp"
#include "trace_io.hpp"

namespace {

using glint::test::Interval;

// Situations a sample can be in, judged from the truth file.
std::string situation(const glint::test::SynthTruth& t, uint64_t s) {
  const double fs = t.sample_rate;
  auto in = [&](const std::vector<Interval>& v, double before, double after) {
    for (const Interval& iv : v)
      if (static_cast<double>(s) >= static_cast<double>(iv.start) - before &&
          static_cast<double>(s) < static_cast<double>(iv.end) + after)
        return true;
    return false;
  };
  std::string tags;
  auto add = [&](const char* x) { tags += tags.empty() ? x : std::string("+") + x; };
  if (in(t.stalls, 0, 0)) add("in_stall");
  else if (in(t.not_driven, 0, 0)) add("not_driven");
  else if (in(t.stalls, 0, 1.0 * fs) || in(t.not_driven, 0, 1.0 * fs)) add("<1s_after_gap");
  if (in(t.dips, 0, 150)) add("dip");
  if (in(t.bursts, 200, 0)) add("burst");  // a burst within the last ~1.5 turns
  for (size_t i = 1; i < t.speed_changes.size(); ++i) {
    const double d = static_cast<double>(s) - static_cast<double>(t.speed_changes[i].first);
    if (d >= 0 && d < 3.0 * t.speed_changes[i].second) {
      add("<3turns_after_speed_change");
      break;
    }
  }
  return tags.empty() ? "plain" : tags;
}

void print_explanation(const glint::test::SynthTruth& t, const glint::test::Score& sc, int n) {
  std::map<std::string, int> by;
  for (const auto& w : sc.wrong_events) ++by[situation(t, w.sample)];
  std::printf("wrong periods by situation:");
  for (const auto& kv : by) std::printf(" %s=%d", kv.first.c_str(), kv.second);
  std::printf("\n");
  for (int i = 0; i < n && i < static_cast<int>(sc.wrong_events.size()); ++i) {
    const auto& w = sc.wrong_events[static_cast<size_t>(i)];
    std::printf("  sample %llu (t=%.3f s): value %.2f, ended %.2f, in progress %.2f  [%s]\n",
                static_cast<unsigned long long>(w.sample), static_cast<double>(w.sample) / t.sample_rate, w.value,
                w.ref_done, w.ref_prog, situation(t, w.sample).c_str());
  }
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"glint-score: score glint detect EVENTS.csv + SUMMARY.json against glint-synth truth"};
  std::string truth_path, events_path, summary_path, mode, json_out;
  int teeth = 0, explain = -1;
  double tol = 0.15, max_wrong = -1, min_cov = -1, max_dist = -1, max_lat = -1;
  app.add_option("--truth", truth_path, "truth JSON from glint-synth")->required();
  app.add_option("--events", events_path, "EVENTS.csv (sample,event,value)")->required();
  app.add_option("--summary", summary_path, "SUMMARY.json (distance_mm)")->required();
  app.add_option("--mode", mode, "wheel|tooth (default: SUMMARY.json's mode, else wheel)")
      ->check(CLI::IsMember({"wheel", "tooth"}));
  app.add_option("--teeth", teeth, "teeth per turn (default: SUMMARY.json's, else the truth's)");
  app.add_option("--tol", tol, "relative period tolerance (default 0.15)");
  app.add_option("--json", json_out, "also write the score as JSON");
  app.add_option("--explain", explain, "classify the wrong periods and list the first N");
  app.add_option("--max-wrong-rate", max_wrong, "fail (exit 3) if wrong/periods exceeds this");
  app.add_option("--min-coverage", min_cov, "fail (exit 3) if coverage is below this (0..1)");
  app.add_option("--max-dist-err", max_dist, "fail (exit 3) if |distance error| exceeds this (percent)");
  app.add_option("--max-latency", max_lat, "fail (exit 3) if a stall is missed or detected later than this (s)");
  CLI11_PARSE(app, argc, argv);

  glint::test::Score sc;
  glint::test::SynthTruth truth;
  try {
    truth = glint::tools::read_truth_json(truth_path);
    glint::test::PipelineOutput out;
    out.teeth = truth.teeth;
    bool has_mode = false;
    glint::tools::read_summary_json(summary_path, out, &has_mode);
    glint::tools::read_events_csv(events_path, out);
    if (mode == "tooth") out.mode = glint::test::ScoreMode::Tooth;
    if (mode == "wheel") out.mode = glint::test::ScoreMode::Wheel;
    if (teeth > 0) out.teeth = teeth;
    glint::test::ScoreOptions opt;
    opt.tol = tol;
    sc = glint::test::score(truth, out, opt);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "glint-score: error: %s\n", e.what());
    return 1;
  }
  std::printf("%s\n", sc.to_string().c_str());
  if (explain >= 0) print_explanation(truth, sc, explain);
  if (!json_out.empty()) {
    nlohmann::json j;
    j["mode"] = sc.mode == glint::test::ScoreMode::Tooth ? "tooth" : "wheel";
    j["period_events"] = sc.period_events;
    j["wrong"] = sc.wrong;
    j["wrong_short"] = sc.wrong_short;
    j["wrong_long"] = sc.wrong_long;
    j["wrong_rate"] = sc.wrong_rate;
    j["rejected"] = sc.rejected;
    j["rejected_correct"] = sc.rejected_correct;
    j["units_true"] = sc.units_true;
    j["units_scored"] = sc.units_scored;
    j["units_covered"] = sc.units_covered;
    j["coverage"] = sc.coverage;
    j["distance_true_mm"] = sc.distance_true_mm;
    j["distance_measured_mm"] = sc.distance_measured_mm;
    j["distance_error_pct"] = sc.distance_error_pct;
    j["stalls_true"] = sc.stalls_true;
    j["stalls_detected"] = sc.stalls_detected;
    j["stalls_missed"] = sc.stalls_missed;
    j["stalls_late"] = sc.stalls_late;
    j["false_stalls"] = sc.false_stalls;
    j["stall_repeats"] = sc.stall_repeats;
    j["stall_latency_mean_s"] = sc.stall_latency_mean_s;
    j["stall_latency_max_s"] = sc.stall_latency_max_s;
    j["stall_latency_s"] = sc.stall_latency_s;
    std::ofstream f(json_out);
    f << j.dump(2) << '\n';
    if (!f) {
      std::fprintf(stderr, "glint-score: error: cannot write %s\n", json_out.c_str());
      return 1;
    }
  }
  bool fail = false;
  if (max_wrong >= 0 && sc.wrong_rate > max_wrong) fail = true;
  if (min_cov >= 0 && sc.coverage < min_cov) fail = true;
  if (max_dist >= 0 && std::fabs(sc.distance_error_pct) > max_dist) fail = true;
  if (max_lat >= 0) {
    for (double l : sc.stall_latency_s)
      if (l < 0 || l > max_lat) fail = true;
  }
  return fail ? 3 : 0;
}
