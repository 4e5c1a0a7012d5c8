#include "trace_io.hpp"

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <memory>
#include <nlohmann/json.hpp>
#include <sstream>
#include <stdexcept>

namespace glint {
namespace tools {

using nlohmann::json;

namespace {

// Appends the decimal digits of v to p, returns the new end.
char* put_u64(char* p, uint64_t v) {
  char tmp[24];
  int n = 0;
  do {
    tmp[n++] = static_cast<char>('0' + v % 10);
    v /= 10;
  } while (v);
  while (n) *p++ = tmp[--n];
  return p;
}

double round3(double x) { return std::round(x * 1000.0) / 1000.0; }

json intervals(const std::vector<test::Interval>& v) {
  json a = json::array();
  for (const auto& iv : v) a.push_back({iv.start, iv.end});
  return a;
}

std::vector<test::Interval> read_intervals(const json& j, const char* key) {
  std::vector<test::Interval> out;
  if (!j.contains(key)) return out;
  for (const auto& e : j.at(key)) out.push_back({e.at(0).get<uint64_t>(), e.at(1).get<uint64_t>()});
  return out;
}

json read_json_file(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw std::runtime_error(path + ": cannot open");
  try {
    return json::parse(in);
  } catch (const std::exception& e) {
    throw std::runtime_error(path + ": " + e.what());
  }
}

}  // namespace

void write_trace_csv(const std::string& path, const test::SynthTrace& tr) {
  std::unique_ptr<FILE, int (*)(FILE*)> f(std::fopen(path.c_str(), "wb"), &std::fclose);
  if (!f) throw std::runtime_error(path + ": cannot create");
  static const char header[] = "sample,t,adc,driven\n";
  std::fwrite(header, 1, sizeof header - 1, f.get());
  std::vector<char> buf(1 << 20);
  char* p = buf.data();
  char* const lim = buf.data() + buf.size() - 64;
  const double fs = tr.truth.sample_rate;
  for (uint64_t i = 0; i < tr.size(); ++i) {
    p = put_u64(p, i);
    *p++ = ',';
    const uint64_t us = static_cast<uint64_t>(std::llround(static_cast<double>(i) * 1e6 / fs));
    p = put_u64(p, us / 1000000);
    *p++ = '.';
    uint64_t fr = us % 1000000;
    for (uint64_t d = 100000; d; d /= 10) {
      *p++ = static_cast<char>('0' + fr / d);
      fr %= d;
    }
    *p++ = ',';
    p = put_u64(p, tr.adc[i]);
    *p++ = ',';
    *p++ = tr.driven[i] ? '1' : '0';
    *p++ = '\n';
    if (p >= lim) {
      std::fwrite(buf.data(), 1, static_cast<size_t>(p - buf.data()), f.get());
      p = buf.data();
    }
  }
  std::fwrite(buf.data(), 1, static_cast<size_t>(p - buf.data()), f.get());
  if (std::ferror(f.get())) throw std::runtime_error(path + ": write error");
}

void write_truth_json(const std::string& path, const test::SynthTruth& t, const TruthMeta& meta) {
  json j;
  j["format"] = "glint-synth-truth/1";
  j["preset"] = meta.preset;
  j["seed"] = meta.seed;
  j["sample_rate"] = t.sample_rate;
  j["samples"] = t.samples;
  j["diameter_mm"] = t.diameter_mm;
  j["teeth"] = t.teeth;
  j["adc_bits"] = t.adc_bits;
  j["theta0"] = t.theta0;
  j["turns"] = t.turns;
  j["distance_mm"] = t.distance_mm;
  j["revolutions"] = t.rev_pos.size();
  j["spikes"] = t.spikes;
  j["stalls"] = intervals(t.stalls);
  j["not_driven"] = intervals(t.not_driven);
  j["blocked"] = intervals(t.blocked);
  j["dips"] = intervals(t.dips);
  j["bursts"] = intervals(t.bursts);
  json sc = json::array();
  for (const auto& c : t.speed_changes) sc.push_back({c.first, round3(c.second)});
  j["speed_changes"] = std::move(sc);
  json params = json::object();
  for (const auto& kv : meta.params) params[kv.first] = kv.second;
  j["params"] = params;
  json rp = json::array(), tp = json::array();
  for (double x : t.rev_pos) rp.push_back(round3(x));
  for (double x : t.tooth_pos) tp.push_back(round3(x));
  j["rev_pos"] = std::move(rp);
  j["tooth_pos"] = std::move(tp);
  std::ofstream out(path);
  if (!out) throw std::runtime_error(path + ": cannot create");
  out << j.dump() << '\n';
  if (!out) throw std::runtime_error(path + ": write error");
}

test::SynthTruth read_truth_json(const std::string& path) {
  const json j = read_json_file(path);
  test::SynthTruth t;
  try {
    t.sample_rate = j.at("sample_rate").get<double>();
    t.samples = j.at("samples").get<uint64_t>();
    t.diameter_mm = j.at("diameter_mm").get<double>();
    t.teeth = j.at("teeth").get<int>();
    t.adc_bits = j.value("adc_bits", 8);
    t.theta0 = j.value("theta0", 0.0);
    t.turns = j.value("turns", 0.0);
    t.distance_mm = j.at("distance_mm").get<double>();
    t.spikes = j.value("spikes", uint64_t{0});
    t.rev_pos = j.at("rev_pos").get<std::vector<double>>();
    if (j.contains("tooth_pos")) t.tooth_pos = j.at("tooth_pos").get<std::vector<double>>();
    t.stalls = read_intervals(j, "stalls");
    t.not_driven = read_intervals(j, "not_driven");
    t.blocked = read_intervals(j, "blocked");
    t.dips = read_intervals(j, "dips");
    t.bursts = read_intervals(j, "bursts");
    if (j.contains("speed_changes"))
      for (const auto& e : j.at("speed_changes")) t.speed_changes.emplace_back(e.at(0).get<uint64_t>(), e.at(1).get<double>());
  } catch (const json::exception& e) {
    throw std::runtime_error(path + ": not a glint-synth truth file: " + e.what());
  }
  return t;
}

void read_events_csv(const std::string& path, test::PipelineOutput& out) {
  std::ifstream in(path);
  if (!in) throw std::runtime_error(path + ": cannot open");
  std::string line;
  int col_sample = -1, col_event = -1, col_value = -1, ncol = 0;
  uint64_t lineno = 0;
  auto fail = [&](const std::string& m) { throw std::runtime_error(path + ":" + std::to_string(lineno) + ": " + m); };
  auto split = [](const std::string& s) {
    std::vector<std::string> v;
    std::string cur;
    for (char ch : s) {
      if (ch == ',') {
        v.push_back(cur);
        cur.clear();
      } else if (ch != '\r' && ch != ' ' && ch != '\t') {
        cur.push_back(ch);
      }
    }
    v.push_back(cur);
    return v;
  };
  bool have_header = false;
  while (std::getline(in, line)) {
    ++lineno;
    if (line.empty() || line[0] == '#' || line == "\r") continue;
    const auto f = split(line);
    if (!have_header) {
      for (int i = 0; i < static_cast<int>(f.size()); ++i) {
        if (f[i] == "sample") col_sample = i;
        if (f[i] == "event") col_event = i;
        if (f[i] == "value") col_value = i;
      }
      if (col_sample < 0 || col_event < 0) fail("header must name the columns sample,event,value");
      ncol = static_cast<int>(f.size());
      have_header = true;
      continue;
    }
    if (static_cast<int>(f.size()) < ncol) fail("expected " + std::to_string(ncol) + " fields");
    char* end = nullptr;
    const double sd = std::strtod(f[col_sample].c_str(), &end);
    if (f[col_sample].empty() || *end || sd < 0) fail("bad sample '" + f[col_sample] + "'");
    const uint64_t s = static_cast<uint64_t>(sd);
    double v = 0;
    if (col_value >= 0 && !f[col_value].empty()) {
      v = std::strtod(f[col_value].c_str(), &end);
      if (*end) fail("bad value '" + f[col_value] + "'");
    }
    const std::string& ev = f[col_event];
    if (ev == "period") out.periods.push_back({s, v});
    else if (ev == "rejected") out.rejected.push_back({s, v});
    else if (ev == "stall_start") out.stall_starts.push_back(s);
    else if (ev == "stall_end") out.stall_ends.push_back(s);
    // unknown event kinds are ignored (forward compatible)
  }
  if (!have_header) throw std::runtime_error(path + ": empty events file (no header)");
}

void read_summary_json(const std::string& path, test::PipelineOutput& out, bool* has_mode) {
  const json j = read_json_file(path);
  if (!j.contains("distance_mm") || !j.at("distance_mm").is_number())
    throw std::runtime_error(path + ": no numeric distance_mm");
  out.distance_mm = j.at("distance_mm").get<double>();
  bool hm = false;
  if (j.contains("mode") && j.at("mode").is_string()) {
    const std::string m = j.at("mode").get<std::string>();
    if (m == "tooth") out.mode = test::ScoreMode::Tooth, hm = true;
    if (m == "wheel") out.mode = test::ScoreMode::Wheel, hm = true;
  }
  if (j.contains("teeth") && j.at("teeth").is_number_integer()) out.teeth = j.at("teeth").get<int>();
  if (has_mode) *has_mode = hm;
}

}  // namespace tools
}  // namespace glint
