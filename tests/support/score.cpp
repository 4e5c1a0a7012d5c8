// glint test support: the scorer. Definitions in score.hpp.
#include "score.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>

namespace glint {
namespace test {

namespace {

struct Judge {
  const std::vector<double>& c;     // unit boundaries
  const std::vector<uint8_t>& bad;  // per unit k (between c[k-1] and c[k]; index k >= 1): overlaps a gap
  double tol;
  bool between;

  // 0 = correct, -1 = wrong short, +1 = wrong long
  int judge(uint64_t s, double v, double* done = nullptr, double* prog = nullptr) const {
    // k = number of boundaries <= s; last boundary index k-1
    const size_t k = static_cast<size_t>(std::upper_bound(c.begin(), c.end(), static_cast<double>(s)) - c.begin());
    double refs[2];
    int nref = 0;
    bool gap = false;
    if (done) *done = 0;
    if (prog) *prog = 0;
    if (k >= 2) {  // unit that ended at c[k-1]
      refs[nref++] = c[k - 1] - c[k - 2];
      gap = gap || bad[k - 1];
      if (done) *done = refs[nref - 1];
    }
    if (k >= 1 && k < c.size()) {  // unit in progress, ends at c[k]
      refs[nref++] = c[k] - c[k - 1];
      gap = gap || bad[k];
      if (prog) *prog = refs[nref - 1];
    }
    if (nref == 0) return v < 0 ? -1 : 1;
    double nearest = refs[0], best = 1e300;
    for (int i = 0; i < nref; ++i) {
      const double e = std::fabs(v - refs[i]) / refs[i];
      if (e <= tol) return 0;
      if (e < best) {
        best = e;
        nearest = refs[i];
      }
    }
    if (between && nref == 2 && !gap) {
      const double lo = std::min(refs[0], refs[1]), hi = std::max(refs[0], refs[1]);
      if (v >= lo * (1.0 - tol) && v <= hi * (1.0 + tol)) return 0;
    }
    return v < nearest ? -1 : 1;
  }
};

}  // namespace

Score score(const SynthTruth& truth, const PipelineOutput& out, const ScoreOptions& opt) {
  Score sc;
  sc.mode = out.mode;
  const bool tooth = out.mode == ScoreMode::Tooth;
  const int per_rev = tooth ? std::max(1, out.teeth) : 1;
  const std::vector<double>& c = tooth ? truth.tooth_pos : truth.rev_pos;
  const double fs = truth.sample_rate;
  sc.units_true = c.size();

  std::vector<Interval> gaps = truth.stalls;
  gaps.insert(gaps.end(), truth.not_driven.begin(), truth.not_driven.end());
  // blocked-but-not-driven samples are inside not_driven already
  std::sort(gaps.begin(), gaps.end(), [](const Interval& a, const Interval& b) { return a.start < b.start; });

  // unit k (1..c.size()-1) spans [c[k-1], c[k]); mark units overlapping a gap
  std::vector<uint8_t> bad(c.size(), 0);
  {
    size_t g = 0;
    for (size_t k = 1; k < c.size(); ++k) {
      while (g < gaps.size() && static_cast<double>(gaps[g].end) <= c[k - 1]) ++g;
      for (size_t h = g; h < gaps.size() && static_cast<double>(gaps[h].start) < c[k]; ++h)
        if (c[k - 1] < static_cast<double>(gaps[h].end)) {
          bad[k] = 1;
          break;
        }
    }
    if (!c.empty()) bad[0] = 1;  // the partial unit before the first boundary
  }
  const Judge J{c, bad, opt.tol, opt.accept_between};

  // period events
  std::vector<uint8_t> covered(c.size() + 1, 0);
  for (const PeriodEvent& e : out.periods) {
    ++sc.period_events;
    double done = 0, prog = 0;
    const int r = J.judge(e.sample, e.value, &done, &prog);
    if (r != 0) {
      ++sc.wrong;
      sc.wrong_events.push_back({e.sample, e.value, done, prog});
      if (r < 0) ++sc.wrong_short; else ++sc.wrong_long;
      continue;
    }
    // unit containing s: c[k-1] <= s < c[k]. The event covers the earlier
    // uncovered one of unit k-1 (the one it most likely measured) and unit k.
    const size_t k = static_cast<size_t>(std::upper_bound(c.begin(), c.end(), static_cast<double>(e.sample)) - c.begin());
    if (k >= 2 && !covered[k - 1]) {
      covered[k - 1] = 1;
    } else if (k >= 1 && k < c.size() && !covered[k]) {
      covered[k] = 1;
    }
  }
  sc.wrong_rate = sc.period_events ? static_cast<double>(sc.wrong) / static_cast<double>(sc.period_events) : 0.0;
  for (const PeriodEvent& e : out.rejected) {
    ++sc.rejected;
    if (J.judge(e.sample, e.value) == 0) ++sc.rejected_correct;
  }

  // coverage
  {
    const size_t first = static_cast<size_t>(opt.skip_first) * per_rev;
    const size_t last = static_cast<size_t>(opt.skip_last) * per_rev;
    const size_t settle = static_cast<size_t>(opt.settle_after_gap) * per_rev;
    size_t since_gap = settle;  // units since the last bad unit
    for (size_t k = 1; k < c.size(); ++k) {
      if (bad[k]) {
        since_gap = 0;
        continue;
      }
      const bool in_settle = since_gap < settle;
      ++since_gap;
      if (k <= first || k + last >= c.size() || in_settle) continue;
      ++sc.units_scored;
      if (covered[k]) ++sc.units_covered;
    }
    sc.coverage = sc.units_scored ? static_cast<double>(sc.units_covered) / static_cast<double>(sc.units_scored) : 1.0;
  }

  // distance
  sc.distance_true_mm = truth.distance_mm;
  sc.distance_measured_mm = out.distance_mm;
  sc.distance_error_pct = truth.distance_mm > 0 ? 100.0 * (out.distance_mm - truth.distance_mm) / truth.distance_mm : 0.0;

  // stalls
  sc.stalls_true = truth.stalls.size();
  sc.stall_latency_s.assign(truth.stalls.size(), -1.0);
  const double early = opt.stall_early_s * fs, late = opt.stall_late_s * fs;
  double lat_sum = 0;
  for (uint64_t s : out.stall_starts) {
    const double x = static_cast<double>(s);
    bool matched = false;
    for (size_t i = 0; i < truth.stalls.size(); ++i) {
      const Interval& iv = truth.stalls[i];
      if (x >= static_cast<double>(iv.start) - early && x < static_cast<double>(iv.end) + late) {
        matched = true;
        if (sc.stall_latency_s[i] < 0) {
          const double lat = std::max(0.0, (x - static_cast<double>(iv.start)) / fs);
          sc.stall_latency_s[i] = lat;
          ++sc.stalls_detected;
          lat_sum += lat;
          sc.stall_latency_max_s = std::max(sc.stall_latency_max_s, lat);
          if (lat > opt.stall_target_s) ++sc.stalls_late;
        } else {
          ++sc.stall_repeats;
        }
        break;
      }
    }
    if (!matched) ++sc.false_stalls;
  }
  sc.stalls_missed = sc.stalls_true - sc.stalls_detected;
  sc.stall_latency_mean_s = sc.stalls_detected ? lat_sum / static_cast<double>(sc.stalls_detected) : 0.0;
  return sc;
}

std::string Score::to_string() const {
  char buf[512];
  std::snprintf(buf, sizeof buf,
                "%s: periods=%llu wrong=%llu (%llu short, %llu long; 1 in %s) coverage=%.2f%% (%llu/%llu) "
                "dist_err=%+.3f%% (%.1f/%.1f mm) rejected=%llu (%llu ok) stalls=%llu/%llu lat_mean=%.3fs "
                "lat_max=%.3fs late=%llu missed=%llu false=%llu repeats=%llu",
                mode == ScoreMode::Tooth ? "tooth" : "wheel", static_cast<unsigned long long>(period_events),
                static_cast<unsigned long long>(wrong), static_cast<unsigned long long>(wrong_short),
                static_cast<unsigned long long>(wrong_long),
                wrong ? std::to_string(period_events / wrong).c_str() : "inf", 100.0 * coverage,
                static_cast<unsigned long long>(units_covered), static_cast<unsigned long long>(units_scored),
                distance_error_pct, distance_measured_mm, distance_true_mm, static_cast<unsigned long long>(rejected),
                static_cast<unsigned long long>(rejected_correct), static_cast<unsigned long long>(stalls_detected),
                static_cast<unsigned long long>(stalls_true), stall_latency_mean_s, stall_latency_max_s,
                static_cast<unsigned long long>(stalls_late), static_cast<unsigned long long>(stalls_missed),
                static_cast<unsigned long long>(false_stalls), static_cast<unsigned long long>(stall_repeats));
  return buf;
}

}  // namespace test
}  // namespace glint
