#include "experiment.hpp"

#include <unistd.h>

#include <glint/sim/experiments.hpp>
#include <glint/velocity_calibrator.hpp>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdarg>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <mutex>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "atomic_file.hpp"
#include "detect.hpp"

namespace glint::app {

namespace {

namespace fs = std::filesystem;
namespace gs = glint::sim;
using json = nlohmann::ordered_json;

std::string fmt(const char* f, ...) __attribute__((format(printf, 1, 2)));
std::string fmt(const char* f, ...) {
  char buf[512];
  va_list ap;
  va_start(ap, f);
  std::vsnprintf(buf, sizeof buf, f, ap);
  va_end(ap);
  return buf;
}

double r2(double x) { return std::round(x * 100.0) / 100.0; }

// A time column: seconds, or "n.s." (not settled within the watch).
std::string secs(bool ok, double t, int width) {
  return ok ? fmt("%*.2f", width, t) : fmt("%*s", width, "n.s.");
}

struct Stats {
  double mean = 0, sd = 0;
};
Stats stats(const std::vector<double>& v) {
  Stats s;
  gs::mean_stdev(v, s.mean, s.sd);
  return s;
}

void write_json(const std::string& path, const json& j) {
  AtomicFile f(path);
  f.write(j.dump(2));
  f.put('\n');
  f.commit();
}

// ---------------------------------------------------------------------------

json calibration(const gs::ExperimentOptions& eo, std::ostream& out) {
  const gs::CalibrationResult r = gs::run_calibration(eo);
  out << fmt("glint experiment calibration: Table 2 and the first experiment of paper §5 (%zu robots, seed %llu, "
             "speed %d: P = %d)\n",
             r.rows.size(), (unsigned long long)eo.seed, r.speed, r.target_period);
  out << "How to read: levels = 8-bit ADC counts, mean over 10 turns of each turn's max / min at P = 120 "
         "(measure_table2_levels), glint (paper Table 2).\n"
         "  ΔP=20: after Action::Calibrate the right wheel's duty is set so its period is 20 samples longer; "
         "ΔP0 = largest |P_L - P_R| seen in the first 3 s.\n"
         "  small: the record after 3 min warm driving, loaded into the same robot cold.\n"
         "  time = start of the first 3 s window with |P_L - P_R| <= 1 sample of the channels' averaged periods\n"
         "  (period_avg_q4()/16), from the start of the move; |P-T| = both wheels within 1 sample of the target; "
         "truth = the true\n  samples per turn of the last turns within 1; n.s. = not settled (watched 90 s / 60 s). "
         "stalls = moves the controller\n  ended as stalled (re-commanded; large/warm-up/small). cal ok = every speed "
         "settled (record flag kCalibrated).\n  warm-L/R-at-max = the warm record holds full PWM for that wheel (the calibrator hit its limit).\n\n";
  {
    // Column groups, then the columns (ASCII in the header: widths count bytes).
    const std::string lv_h = fmt(" %5s%-5s%5s%-5s%5s%-5s |", "max", "(p)", "min", "(p)", "pp", "(p)");
    const std::string run_h = fmt(" %5s%6s%7s%7s%6s |", "dP0", "time", "|P-T|", "truth", "paper");
    out << fmt("%-15s|%-32s|%-32s|%-11s|%-32s|%-32s|\n", "", " right wheel glint(paper)", " left wheel glint(paper)",
               " calibrate", " large dP = 20, s", " small dP (warm -> cold), s");
    out << fmt("%-15s|", " N  robot") << lv_h << lv_h << fmt(" %5s %-3s |", "s", "ok") << run_h << run_h
        << " stalls\n";
  }
  json rows = json::array();
  double lmin = 1e9, lmax = -1, smin = 1e9, smax = -1;
  int lmet = 0, smet = 0, lset = 0, sset = 0;
  for (const gs::CalibrationRow& c : r.rows) {
    const gs::Table2Row* p = c.table2_row > 0 ? &gs::kTable2[c.table2_row - 1] : nullptr;
    auto lv = [&](double g, int pv) {
      return p ? fmt("%5.1f(%3d)", g, pv) : fmt("%5.1f(  -)", g);
    };
    const int n = c.table2_row;
    std::string line = fmt("%2d  %-10s |", n, c.name.c_str());
    line += " " + lv(c.levels[1].max, p ? p->r_max : 0) + lv(c.levels[1].min, p ? p->r_min : 0) +
            lv(c.levels[1].pp, p ? p->r_pp : 0) + " |";
    line += " " + lv(c.levels[0].max, p ? p->l_max : 0) + lv(c.levels[0].min, p ? p->l_min : 0) +
            lv(c.levels[0].pp, p ? p->l_pp : 0) + " |";
    line += fmt(" %5.1f %-3s |", c.calibrate_s, c.calibrated ? "ok" : "no");
    auto run = [&](const gs::StraightRun& s, double paper) {
      return fmt(" %5.1f", s.dp_initial) + secs(s.settled, s.time_s, 6) + secs(s.abs_settled, s.abs_time_s, 7) +
             secs(s.true_settled, s.true_time_s, 7) + (p ? fmt(" %5.0f", paper) : std::string("     -")) + " |";
    };
    line += run(c.large, p ? p->large_dp_s : 0);
    line += run(c.small, p ? p->small_dp_s : 0);
    line += fmt(" %d/%d/%d", c.large.stalls, c.warm_stalls, c.small.stalls);
    // A warm record at full PWM: the calibrator ran into its limit during the warm-up.
    for (int w = 0; w < 2; ++w)
      if (c.warm_duty[w] >= glint::DefaultCalibratorConfig::kDutyMax) line += w ? " warm-R-at-max" : " warm-L-at-max";
    out << line << "\n";
    if (c.large.settled) {
      ++lset;
      lmin = std::min(lmin, c.large.time_s), lmax = std::max(lmax, c.large.time_s);
      if (c.large.time_s <= 10.0) ++lmet;
    }
    if (c.small.settled) {
      ++sset;
      smin = std::min(smin, c.small.time_s), smax = std::max(smax, c.small.time_s);
      if (c.small.time_s <= 3.0) ++smet;
    }
    auto jrun = [&](const gs::StraightRun& s) {
      return json{{"settled", s.settled},
                  {"time_s", s.settled ? json(r2(s.time_s)) : json(nullptr)},
                  {"dp_initial", r2(s.dp_initial)},
                  {"abs_settled", s.abs_settled},
                  {"abs_time_s", s.abs_settled ? json(r2(s.abs_time_s)) : json(nullptr)},
                  {"abs_initial", r2(s.abs_initial)},
                  {"true_settled", s.true_settled},
                  {"true_time_s", s.true_settled ? json(r2(s.true_time_s)) : json(nullptr)},
                  {"dp_final", r2(s.dp_final)},
                  {"p_left_final", r2(s.p_left_final)},
                  {"p_right_final", r2(s.p_right_final)},
                  {"run_s", r2(s.run_s)},
                  {"stalls", s.stalls}};
    };
    auto jlv = [&](const gs::Table2Levels& l) { return json{{"max", r2(l.max)}, {"min", r2(l.min)}, {"pp", r2(l.pp)}}; };
    json j{{"name", c.name}, {"robot_id", c.robot_id}, {"table2_row", c.table2_row},
           {"levels", {{"left", jlv(c.levels[0])}, {"right", jlv(c.levels[1])}}},
           {"calibrate_s", r2(c.calibrate_s)}, {"calibrated", c.calibrated},
           {"right_duty_q8_before", c.duty_before}, {"right_duty_q8_after", c.duty_after},
           {"large", jrun(c.large)}, {"small", jrun(c.small)},
           {"cold_duty_q8", {c.cold_duty[0], c.cold_duty[1]}}, {"warm_duty_q8", {c.warm_duty[0], c.warm_duty[1]}},
           {"warm_stalls", c.warm_stalls}};
    if (p)
      j["paper"] = {{"right", {{"max", p->r_max}, {"min", p->r_min}, {"pp", p->r_pp}}},
                    {"left", {{"max", p->l_max}, {"min", p->l_min}, {"pp", p->l_pp}}},
                    {"large_dp_s", p->large_dp_s}, {"small_dp_s", p->small_dp_s}};
    rows.push_back(j);
  }
  const int n = int(r.rows.size());
  out << "\n";
  out << fmt("ΔP = 20:   glint %s s, settled %d/%d, <= 10 s (target) %d/%d   | paper 24-62 s\n",
             lset ? fmt("%.1f-%.1f", lmin, lmax).c_str() : "-", lset, n, lmet, n);
  out << fmt("ΔP small:  glint %s s, settled %d/%d, <= 3 s (target) %d/%d    | paper 6-10 s\n",
             sset ? fmt("%.1f-%.1f", smin, smax).c_str() : "-", sset, n, smet, n);
  return json{{"experiment", "calibration"},
              {"seed", eo.seed},
              {"speed", r.speed},
              {"target_period", r.target_period},
              {"delta_p", gs::kDeltaP},
              {"warm_s", r.warm_s},
              {"criterion", "|P_left - P_right| <= 1 sample of period_avg_q4()/16 for 3 s; time = window start from the move's start"},
              {"paper", {{"large_dp_s", {24, 62}}, {"small_dp_s", {6, 10}}}},
              {"target", {{"large_dp_s", 10}, {"small_dp_s", 3}}},
              {"robots", rows}};
}

// ---------------------------------------------------------------------------

json move180(const gs::ExperimentOptions& eo, std::ostream& out) {
  const gs::MoveResult r = gs::run_move180(eo);
  const size_t trials = r.rows.empty() ? 0 : r.rows[0].trials.size();
  out << fmt("glint experiment move180: Table 3 (%zu robots x %zu attempts, seed %llu, speed %d: P = %d)\n",
             r.rows.size(), trials, (unsigned long long)eo.seed, r.speed, r.target_period);
  out << "How to read: Δh = distance along the start heading - 180 mm, Δv = sideways (> 0 left), from the true pose; "
         "mean ± stdev per robot, glint (paper).\n"
         "  odo-wheel = the odometer's goneDistance (mean of both wheels, incl. coast) vs the true wheel travel: the "
         "software's own error (target <= 1 %).\n"
         "  wheel-grnd = true wheel travel vs contact-point travel over the floor: slip (mechanics). stop = goneDistance "
         "- 180: where the controller\n  stopped by its own measure; coast = true wheel travel after both wheels were switched off. Flags: S = stalled attempts, T = timed out (10 s).\n\n";
  std::string head = " N  robot     |";
  for (size_t k = 0; k < std::min<size_t>(trials, 3); ++k) head += fmt("  att %zu: Δh    Δv  |", k + 1);
  head += "  Δh mean    sd  (paper)      |  Δv mean    sd  (paper)      | odo-wheel | wheel-grnd | stop mm | coast mm | flags\n";
  out << head;
  json rows = json::array();
  std::vector<double> all_h, all_v, all_odo, all_slip, all_travel_err;  // all_travel_err: |true wheel travel - target|, mm
  for (const gs::MoveRow& m : r.rows) {
    const gs::Table2Row* p = m.table2_row > 0 ? &gs::kTable2[m.table2_row - 1] : nullptr;
    // Table 3's per-robot mean / stdev (its columns; same row order as Table 2).
    static const double kT3[10][4] = {{1, 1.7, -2.6, 6.4},  {4, 8.5, 2.6, 15.3},  {2.6, 10.2, 12, 10.5},
                                      {5.6, 6.0, 4.3, 18.8}, {2, 8.5, 7.3, 21.9},  {2.3, 8.7, -3.3, 15.2},
                                      {-4.3, 17.2, -1.6, 20.2}, {1, 17.3, 18.3, 5.7}, {-7.3, 13.2, -15.6, 4.0},
                                      {-4.3, 19.1, -5.0, 21.7}};
    std::vector<double> h, v, odo, slip, stop, coast;
    int stalled = 0, timeout = 0;
    json jt = json::array();
    std::string line = fmt("%2d  %-9s |", m.table2_row, m.name.c_str());
    for (size_t k = 0; k < m.trials.size(); ++k) {
      const gs::MoveTrial& t = m.trials[k];
      if (k < 3) line += fmt("      %6.1f %5.1f |", t.dh_mm, t.dv_mm);
      h.push_back(t.dh_mm);
      v.push_back(t.dv_mm);
      odo.push_back(t.wheel_mm > 0 ? (t.odo_mm - t.wheel_mm) / t.wheel_mm * 100.0 : 0.0);
      slip.push_back(t.wheel_mm > 0 ? (t.wheel_mm - t.ground_mm) / t.wheel_mm * 100.0 : 0.0);
      stop.push_back(t.odo_mm - r.target_mm);
      coast.push_back(t.coast_mm);
      all_travel_err.push_back(std::fabs(t.wheel_mm - r.target_mm));
      stalled += t.stalled;
      timeout += t.timeout;
      jt.push_back({{"dh_mm", r2(t.dh_mm)}, {"dv_mm", r2(t.dv_mm)}, {"odo_mm", r2(t.odo_mm)},
                    {"wheel_mm", r2(t.wheel_mm)}, {"ground_mm", r2(t.ground_mm)},
                    {"heading_deg", r2(t.heading_deg)}, {"duration_s", r2(t.duration_s)},
                    {"coast_mm", r2(t.coast_mm)},
                    {"stalled", t.stalled}, {"timeout", t.timeout}});
    }
    all_h.insert(all_h.end(), h.begin(), h.end());
    all_v.insert(all_v.end(), v.begin(), v.end());
    all_odo.insert(all_odo.end(), odo.begin(), odo.end());
    all_slip.insert(all_slip.end(), slip.begin(), slip.end());
    const Stats sh = stats(h), sv = stats(v), so = stats(odo), ss = stats(slip), st = stats(stop), sc = stats(coast);
    const double* t3 = p ? kT3[m.table2_row - 1] : nullptr;
    line += fmt(" %8.1f %5.1f ", sh.mean, sh.sd) + (t3 ? fmt("(%5.1f %5.1f)", t3[0], t3[1]) : std::string("(    -     -)"));
    line += " |" + fmt(" %8.1f %5.1f ", sv.mean, sv.sd) +
            (t3 ? fmt("(%5.1f %5.1f)", t3[2], t3[3]) : std::string("(    -     -)"));
    line += fmt(" | %7.2f %% | %8.2f %% | %7.1f | %8.1f | %s%s", so.mean, ss.mean, st.mean, sc.mean,
                stalled ? fmt("S%d ", stalled).c_str() : "", timeout ? fmt("T%d", timeout).c_str() : "");
    out << line << (m.calibrated ? "" : " (cal not settled)") << "\n";
    rows.push_back({{"name", m.name}, {"robot_id", m.robot_id}, {"table2_row", m.table2_row},
                    {"calibrated", m.calibrated}, {"dh_mean", r2(sh.mean)}, {"dh_sd", r2(sh.sd)},
                    {"dv_mean", r2(sv.mean)}, {"dv_sd", r2(sv.sd)}, {"odo_err_pct", r2(so.mean)},
                    {"slip_pct", r2(ss.mean)}, {"stop_mm", r2(st.mean)}, {"coast_mm", r2(sc.mean)},
                    {"trials", jt}});
  }
  const Stats oh = stats(all_h), ov = stats(all_v), oo = stats(all_odo), os = stats(all_slip);
  double odo_max = 0;
  for (double x : all_odo) odo_max = std::max(odo_max, std::fabs(x));
  // Issue 4's stopping target: the true wheel travel within 1 % of the command.
  std::vector<double>& te = all_travel_err;  // (sorted in place: not used after this)
  std::sort(te.begin(), te.end());
  const double tol = 0.01 * r.target_mm;
  const size_t within = size_t(std::count_if(te.begin(), te.end(), [tol](double x) { return x <= tol; }));
  const double te_median = te.empty() ? 0.0 : te[te.size() / 2], te_max = te.empty() ? 0.0 : te.back();
  out << fmt("Overall (%zu attempts): Δh %.1f ± %.1f mm (paper 0.2 ± 10.9), Δv %.1f ± %.1f mm (paper 1.6 ± 15.8); "
             "odometer vs wheel %.2f %% mean, %.2f %% max |.| (target <= 1 %%); slip %.2f %%\n",
             all_h.size(), oh.mean, oh.sd, ov.mean, ov.sd, oo.mean, odo_max, os.mean);
  out << fmt("Stopping: true wheel travel within 1 %% (%.1f mm) of %.0f mm in %zu of %zu attempts (target: all), "
             "|error| median %.2f mm, max %.1f mm\n",
             tol, r.target_mm, within, te.size(), te_median, te_max);
  return json{{"experiment", "move180"},
              {"seed", eo.seed},
              {"speed", r.speed},
              {"target_period", r.target_period},
              {"target_mm", r.target_mm},
              {"overall", {{"dh_mean", r2(oh.mean)}, {"dh_sd", r2(oh.sd)}, {"dv_mean", r2(ov.mean)},
                           {"dv_sd", r2(ov.sd)}, {"odo_err_pct_mean", r2(oo.mean)},
                           {"odo_err_pct_max_abs", r2(odo_max)}, {"slip_pct_mean", r2(os.mean)},
                           {"travel_within_1pct", within}, {"travel_err_median_mm", r2(te_median)},
                           {"travel_err_max_mm", r2(te_max)}}},
              {"paper", {{"dh_mean", 0.2}, {"dh_sd", 10.9}, {"dv_mean", 1.6}, {"dv_sd", 15.8}}},
              {"robots", rows}};
}

// ---------------------------------------------------------------------------

json rotate90(const gs::ExperimentOptions& eo, std::ostream& out) {
  const gs::RotateResult r = gs::run_rotate90(eo);
  const size_t trials = r.rows.empty() ? 0 : r.rows[0].odo.size();
  out << fmt("glint experiment rotate90: 90° rotations (%zu robots x %zu, alternating left / right; seed %llu, "
             "speed %d: P = %d)\n",
             r.rows.size(), trials, (unsigned long long)eo.seed, r.speed, r.target_period);
  out << "How to read: error = (true turn - 90°) / 90° from the true pose heading; signed mean ± stdev, typical = "
         "mean |error|, max = largest |error|.\n"
         "  odometry = the rotation ends on the wheels alone (first rotation each way: their phase within the turn, "
         "then a learned switch-off time); gyro = it ends on the inertial heading "
         "(Action::Rotate, b = 1).\n"
         "  odo view = what goneDistance says was turned, minus the truth (mean, degrees); coast = true turn after both wheels were switched off. Paper: ~11 % typical, "
         "30 % max (odometry). Target: <= 5 % typical.\n"
         "  restart = odometry alone again, on the calibrated robot after "
      << fmt("%.0f", gs::kRestartRestS)
      << " s at rest and a restart of its motor board on the record it stored\n"
         "  (the rotations' switch-off times in it; motors cooler than when they were learned).\n"
         "  true arcs = odometry alone on another copy whose switch-off times learn from the true wheel arcs (the "
         "simulator's truth) instead of the phase, "
      << gs::kTruthLearnTrials
      << " rotations to learn first: the switch-off control's own error (a robot cannot do this).\n\n";
  out << " N  robot     | odometry: mean %    sd  typical   max | odo view ° | coast ° | gyro: mean %    sd  typical   max | "
         "coast ° | restart: typical   max | true arcs: typical   max | flags\n";
  json rows = json::array();
  auto trial_json = [&](const glint::sim::RotateTrial& t) {
    return json{{"command_deg", t.command_deg}, {"true_deg", r2(t.true_deg)}, {"odo_deg", r2(t.odo_deg)},
                {"coast_deg", r2(t.coast_deg)},
                {"gyro_deg", r2(t.gyro_deg)}, {"error_pct", r2(t.error_pct())}, {"stalled", t.stalled},
                {"timeout", t.timeout}};
  };
  // One set of rotations (odometry, gyro, restart, true arcs): its errors (%), each
  // trial's coast and odometer view signed with the turn (degrees), typical
  // (mean |error|) and largest |error|; over a robot and over all robots.
  struct Set {
    std::vector<double> err, coast, view;
    json trials = json::array();
    double typical = 0, max = 0;
    void add(const glint::sim::RotateTrial& t, json tj) {
      const double sign = t.command_deg > 0 ? 1 : -1;
      err.push_back(t.error_pct());
      coast.push_back(t.coast_deg * sign);
      view.push_back((t.odo_deg - t.true_deg) * sign);
      trials.push_back(std::move(tj));
    }
    void finish() {
      double sum = 0;
      for (double x : err) sum += std::fabs(x), max = std::max(max, std::fabs(x));
      typical = err.empty() ? 0.0 : sum / double(err.size());
    }
    json summary() const {
      const Stats st = stats(err);
      return json{{"mean_pct", r2(st.mean)}, {"sd_pct", r2(st.sd)}, {"typical_pct", r2(typical)}, {"max_pct", r2(max)}};
    }
  };
  Set all[4];  // odometry, gyro, restart, true arcs over all robots
  for (const gs::RotateRow& row : r.rows) {
    Set set[4];
    int st = 0, to = 0;
    const std::vector<glint::sim::RotateTrial>* trials[4] = {&row.odo, &row.gyro, &row.restart, &row.truth_learned};
    for (int k = 0; k < 4; ++k) {
      for (const auto& t : *trials[k]) {
        set[k].add(t, trial_json(t));
        all[k].err.push_back(t.error_pct());
        st += t.stalled, to += t.timeout;
      }
      set[k].finish();
    }
    const Stats so = stats(set[0].err), sg = stats(set[1].err), sv = stats(set[0].view), sco = stats(set[0].coast),
                scg = stats(set[1].coast);
    out << fmt("%2d  %-9s |         %7.1f %5.1f %8.1f %5.1f |   %8.1f | %7.1f |     %7.1f %5.1f %8.1f %5.1f | %7.1f |         %8.1f %5.1f |           %8.1f %5.1f | %s%s%s\n",
               row.table2_row, row.name.c_str(), so.mean, so.sd, set[0].typical, set[0].max, sv.mean, sco.mean, sg.mean,
               sg.sd, set[1].typical, set[1].max, scg.mean, set[2].typical, set[2].max, set[3].typical, set[3].max,
               st ? fmt("S%d ", st).c_str() : "", to ? fmt("T%d ", to).c_str() : "",
               row.calibrated ? "" : "(cal not settled)");
    json jo = set[0].summary(), jg = set[1].summary(), jr = set[2].summary(), jt = set[3].summary();
    jo["odo_view_minus_true_deg"] = r2(sv.mean);
    jo["trials"] = set[0].trials;
    jg["trials"] = set[1].trials;
    jr["trials"] = set[2].trials;
    jt["trials"] = set[3].trials;
    rows.push_back({{"name", row.name}, {"robot_id", row.robot_id}, {"table2_row", row.table2_row},
                    {"calibrated", row.calibrated}, {"odometry", jo}, {"gyro", jg}, {"restart", jr},
                    {"true_arcs", jt}});
  }
  for (Set& a : all) a.finish();
  const Stats so = stats(all[0].err), sg = stats(all[1].err), sr = stats(all[2].err), stt = stats(all[3].err);
  out << fmt("Overall: odometry %.1f ± %.1f %%, typical %.1f %%, max %.1f %% (paper ~11 %% typical, 30 %% max; "
             "target <= 5 %%) | gyro %.1f ± %.1f %%, typical %.1f %%, max %.1f %%\n",
             so.mean, so.sd, all[0].typical, all[0].max, sg.mean, sg.sd, all[1].typical, all[1].max);
  out << fmt("After a restart on the stored record (%.0f s at rest first): odometry %.1f ± %.1f %%, typical %.1f %%, "
             "max %.1f %%\n",
             gs::kRestartRestS, sr.mean, sr.sd, all[2].typical, all[2].max);
  out << fmt("Switch-off times learned from the true wheel arcs (simulator only, %d rotations to learn first): "
             "odometry %.1f ± %.1f %%, typical %.1f %%, max %.1f %%\n",
             gs::kTruthLearnTrials, stt.mean, stt.sd, all[3].typical, all[3].max);
  return json{{"experiment", "rotate90"},
              {"seed", eo.seed},
              {"speed", r.speed},
              {"target_period", r.target_period},
              {"overall", {{"odometry", all[0].summary()}, {"gyro", all[1].summary()}, {"restart", all[2].summary()},
                            {"true_arcs", all[3].summary()}}},
              {"restart_rest_s", gs::kRestartRestS},
              {"truth_learn_trials", gs::kTruthLearnTrials},
              {"paper", {{"typical_pct", 11}, {"max_pct", 30}}},
              {"target", {{"typical_pct", 5}}},
              {"robots", rows}};
}

// ---------------------------------------------------------------------------

// The gnuplot files of the drift experiment: <dir>/<stem>.dat (one block per
// robot: t_mid, open L, open R, closed L, closed R, then the truth of each,
// samples per turn; 0 = no period in the bin -> written as "?", missing) and
// <stem>.gp, which renders <stem>.png and <stem>.svg of the first robot.
bool drift_plot(const gs::DriftResult& r, const fs::path& dir, const std::string& stem, std::ostream& out,
                std::ostream& err) {
  std::error_code ec;
  fs::create_directories(dir, ec);
  if (ec) throw FileError(dir.string() + ": cannot create plot directory: " + ec.message());
  std::string dat = "# glint experiment drift: per 5 s bin, samples per wheel turn (P)\n"
                    "# t_mid_s open_left open_right closed_left closed_right open_left_true open_right_true "
                    "closed_left_true closed_right_true\n";
  auto v = [](double x) { return x > 0 ? fmt(" %.2f", x) : std::string(" ?"); };
  for (const gs::DriftRow& row : r.rows) {
    dat += "# robot " + row.name + "\n";
    for (const gs::DriftBin& b : row.bins)
      dat += fmt("%.1f", b.t0_s + r.bin_s / 2) + v(b.p_open[0]) + v(b.p_open[1]) + v(b.p_closed[0]) +
             v(b.p_closed[1]) + v(b.p_open_true[0]) + v(b.p_open_true[1]) + v(b.p_closed_true[0]) +
             v(b.p_closed_true[1]) + "\n";
    dat += "\n\n";
  }
  const std::string name0 = r.rows.empty() ? std::string("-") : r.rows[0].name;
  std::string gp;
  gp += "# glint experiment drift: Fig. 9 of the paper as glint measures it (robot " + name0 + ").\n";
  gp += "# Run in this directory: gnuplot " + stem + ".gp\n";
  gp += "set datafile missing '?'\nset key bottom right\nset grid\n";
  gp += "set xlabel 'time from cold (s)'\nset ylabel 'period P (samples per wheel turn)'\n";
  gp += fmt("set xrange [0:%g]\n", r.duration_s);
  gp += "do for [fmt in 'png svg'] {\n";
  gp += "  if (fmt eq 'png') { set terminal pngcairo size 1000,700 font ',10'; set output '" + stem + ".png' }\n";
  gp += "  if (fmt eq 'svg') { set terminal svg size 1000,700 font ',10'; set output '" + stem + ".svg' }\n";
  gp += "  set multiplot layout 2,1 title 'Robot " + name0 + fmt(": detected period P per 5 s, target %d'\n",
                                                                 r.target_period);
  gp += "  set title 'open loop (fixed PWM = the calibrated duties)'\n";
  gp += "  plot '" + stem + ".dat' index 0 using 1:2 with linespoints title 'left', "
        "'' index 0 using 1:3 with linespoints title 'right', "
        "'' index 0 using 1:6 with lines dt 2 title 'left (true)', "
        "'' index 0 using 1:7 with lines dt 2 title 'right (true)'\n";
  gp += "  set title 'auto-corrected (controller: a long move at the same speed)'\n";
  gp += "  plot '" + stem + ".dat' index 0 using 1:4 with linespoints title 'left', "
        "'' index 0 using 1:5 with linespoints title 'right', "
        "'' index 0 using 1:8 with lines dt 2 title 'left (true)', "
        "'' index 0 using 1:9 with lines dt 2 title 'right (true)'\n";
  gp += "  unset multiplot\n  set output\n}\n";
  {
    AtomicFile f((dir / (stem + ".dat")).string());
    f.write(dat);
    f.commit();
  }
  {
    AtomicFile f((dir / (stem + ".gp")).string());
    f.write(gp);
    f.commit();
  }
  const std::string cmd = "cd '" + dir.string() + "' && gnuplot '" + stem + ".gp'";
  const int rc = std::system(cmd.c_str());
  if (rc != 0) {
    err << "glint experiment drift: gnuplot failed (exit " << rc << "); " << (dir / (stem + ".dat")).string()
        << " and .gp are written\n";
    return false;
  }
  out << "Plot: " << (dir / (stem + ".png")).string() << ", " << (dir / (stem + ".svg")).string() << " (from "
      << stem << ".dat, " << stem << ".gp)\n";
  return true;
}

json drift(const gs::ExperimentOptions& eo, std::ostream& out, gs::DriftResult& r) {
  r = gs::run_drift(eo);
  out << fmt("glint experiment drift: Fig. 9 as numbers (%zu robots, %g s from cold, %g s bins; seed %llu, speed %d: "
             "P = %d)\n",
             r.rows.size(), r.duration_s, r.bin_s, (unsigned long long)eo.seed, r.speed, r.target_period);
  out << "How to read: P = mean accepted period of the pipeline in the bin (samples per wheel turn; truth in "
         "brackets). open = fixed PWM at the robot's\n"
         "  first calibrated duties (no auto-correction): P falls as the motors warm (paper: speed drifts 10-20 % "
         "in 2-3 min, left != right).\n"
         "  closed = the controller's long move at the same speed: P held at the target.\n\n";
  if (!r.rows.empty()) {
    const gs::DriftRow& row = r.rows[0];
    out << "Robot " << row.name << ":\n";
    out << "   t (s) | open: P_L   (true)   P_R   (true) | closed: P_L  (true)   P_R   (true)\n";
    for (const gs::DriftBin& b : row.bins)
      out << fmt("  %6.0f |     %6.1f (%6.1f) %6.1f (%6.1f) |      %6.1f (%6.1f) %6.1f (%6.1f)\n", b.t0_s, b.p_open[0],
                 b.p_open_true[0], b.p_open[1], b.p_open_true[1], b.p_closed[0], b.p_closed_true[0], b.p_closed[1],
                 b.p_closed_true[1]);
    out << "\n";
  }
  out << fmt("%-15s|%-28s|%-28s|%-24s|\n", "", " open loop: left wheel P", " open loop: right wheel P",
             " closed: max |P-T| >10s");
  out << fmt("%-15s|%-28s|%-28s|%-24s|%s\n", " N  robot", "  first ->   last   drift", "  first ->   last   drift",
             "       left  right", " moves stalls");
  json rows = json::array();
  for (const gs::DriftRow& row : r.rows) {
    std::string line = fmt("%2d  %-10s |", row.table2_row, row.name.c_str());
    double drift_pct[2] = {0, 0}, max_err[2] = {0, 0};
    for (int w = 0; w < 2; ++w) {
      const double a = row.bins.front().p_open[w], b = row.bins.back().p_open[w];
      drift_pct[w] = a > 0 && b > 0 ? (b - a) / a * 100.0 : 0.0;
      for (const gs::DriftBin& bin : row.bins)
        if (bin.t0_s >= 10.0 && bin.p_closed[w] > 0)
          max_err[w] = std::max(max_err[w], std::fabs(bin.p_closed[w] - r.target_period));
      line += fmt(" %6.1f -> %6.1f %6.1f %% |", a, b, drift_pct[w]);
    }
    line += fmt(" %10.1f %6.1f      | %5d %6d", max_err[0], max_err[1], row.closed_restarts + 1,
                row.closed_stalls);
    out << line << "\n";
    json bins = json::array();
    for (const gs::DriftBin& b : row.bins)
      bins.push_back({{"t0_s", b.t0_s},
                      {"open", {r2(b.p_open[0]), r2(b.p_open[1])}},
                      {"closed", {r2(b.p_closed[0]), r2(b.p_closed[1])}},
                      {"open_true", {r2(b.p_open_true[0]), r2(b.p_open_true[1])}},
                      {"closed_true", {r2(b.p_closed_true[0]), r2(b.p_closed_true[1])}}});
    rows.push_back({{"name", row.name}, {"robot_id", row.robot_id}, {"table2_row", row.table2_row},
                    {"open_duty_q8", {row.duty[0], row.duty[1]}},
                    {"open_drift_pct", {r2(drift_pct[0]), r2(drift_pct[1])}},
                    {"closed_max_err_after_10s", {r2(max_err[0]), r2(max_err[1])}},
                    {"closed_moves", row.closed_restarts + 1}, {"closed_stalls", row.closed_stalls},
                    {"bins", bins}});
  }
  return json{{"experiment", "drift"},       {"seed", eo.seed},          {"speed", r.speed},
              {"target_period", r.target_period}, {"duration_s", r.duration_s}, {"bin_s", r.bin_s},
              {"paper", "Fig. 9: P fluctuates, differs between the motors and drifts as they warm (10-20 % in 2-3 min)"},
              {"robots", rows}};
}

}  // namespace

int run_experiment(const ExperimentOptions& o, std::ostream& out, std::ostream& err) {
  static const char* kNames[] = {"calibration", "move180", "rotate90", "drift"};
  if (std::find_if(std::begin(kNames), std::end(kNames), [&](const char* n) { return o.name == n; }) ==
      std::end(kNames)) {
    err << "glint experiment: unknown experiment '" << o.name << "' (calibration, move180, rotate90, drift)\n";
    return kExitBadInput;
  }
  if (o.robots < 1 || o.robots > 100000 || o.trials < 0 || o.trials > 10000) {
    err << "glint experiment: --robots must be 1..100000 and --trials 0..10000\n";
    return kExitBadInput;
  }
  gs::ExperimentOptions eo;
  eo.robots = o.robots;
  eo.seed = o.seed;
  eo.trials = o.trials;
  eo.threads = o.threads;
  const auto t0 = std::chrono::steady_clock::now();
  std::mutex mu;
  if (isatty(2)) {
    eo.progress = [&](int done, int total) {
      std::lock_guard<std::mutex> lock(mu);
      const double el = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
      err << fmt("\r%s: robots %d/%d, %.1f s", o.name.c_str(), done, total, el) << (done == total ? "\n" : "")
          << std::flush;
    };
  }
  try {
    json j;
    if (o.name == "calibration") j = calibration(eo, out);
    if (o.name == "move180") j = move180(eo, out);
    if (o.name == "rotate90") j = rotate90(eo, out);
    if (o.name == "drift") {
      gs::DriftResult r;
      j = drift(eo, out, r);
      // --plot DIR (files drift.*), else beside --json (named after it), else ./glint-drift.
      fs::path dir = "glint-drift";
      std::string stem = "drift";
      if (!o.plot.empty()) {
        dir = o.plot;
      } else if (!o.json.empty()) {
        const fs::path jp(o.json);
        dir = jp.has_parent_path() ? jp.parent_path() : fs::path(".");
        stem = jp.stem().string();
      }
      if (!drift_plot(r, dir, stem, out, err)) {
        if (!o.json.empty()) write_json(o.json, j);
        return kExitIoError;
      }
    }
    const double el = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    j["wall_s"] = r2(el);
    if (!o.json.empty()) write_json(o.json, j);
    return kExitOk;
  } catch (const FileError& e) {
    err << "glint experiment: " << e.what() << "\n";
    return kExitIoError;
  }
}

}  // namespace glint::app
