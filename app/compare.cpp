#include "compare.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <memory>
#include <stdexcept>

#include "atomic_file.hpp"
#include "csv_reader.hpp"

namespace glint::app {

namespace {

constexpr double kPi = 3.14159265358979323846;

DetectOptions detect_options(const CompareOptions& o, const std::string& trace) {
  DetectOptions d;
  d.trace = trace;
  d.rate_hz = o.rate_hz;
  d.diameter_mm = o.diameter_mm;
  d.adc_bits = o.adc_bits;
  d.mode = glint::Mode::Wheel;
  return d;
}

WheelReport run_wheel(const CompareOptions& o, const std::string& trace) {
  const DetectOptions d = detect_options(o, trace);
  auto det = std::make_unique<WheelDetector>(d);  // (throws std::invalid_argument on bad options)
  ThreadedTraceReader reader(trace, o.adc_bits);
  WheelReport w;
  w.adc_min = ~0u;
  uint64_t n = 0, periods = 0;
  for (;;) {
    const TraceSample* batch = nullptr;
    const std::size_t got = reader.next_chunk(batch);
    if (got == 0) break;
    for (std::size_t i = 0; i < got; ++i, ++n) {
      if (det->feed(batch[i].adc, batch[i].driven) & glint::event::kPeriod) {
        // Read at period events only, every one before its own credit (the
        // decimated channel credits a few samples after the event), so the
        // difference of two is whole turns. From the second: the first
        // period's credit holds the turns before it, at its rate.
        if (++periods >= 2) w.marks.emplace_back(n, det->channel().distance());
      }
      w.driven += batch[i].driven ? 1u : 0u;
      w.adc_min = std::min<unsigned>(w.adc_min, batch[i].adc);
      w.adc_max = std::max<unsigned>(w.adc_max, batch[i].adc);
    }
  }
  w.stats = det->stats();
  if (w.stats.samples == 0) throw CsvError(trace, reader.line(), "no data rows after the header");
  w.duration_s = static_cast<double>(w.stats.samples) / o.rate_hz;
  w.distance_mm = w.stats.distance / kDistanceUnitsPerMm;
  w.speed_mm_s = w.distance_mm / w.duration_s;
  if (w.stats.periods)
    w.mean_period = static_cast<double>(w.stats.period_sum_q4) / 16.0 / static_cast<double>(w.stats.periods);
  w.amplitude = det->channel().amplitude16() / 16.0;
  return w;
}

// Wheel w's speed over its period events inside [a, b] (samples): sets
// turning_speed_mm_s and the two events' times; false with fewer than two.
bool span_speed(WheelReport& w, uint64_t a, uint64_t b, double rate_hz) {
  const std::pair<uint64_t, uint32_t>* first = nullptr;
  const std::pair<uint64_t, uint32_t>* last = nullptr;
  for (const auto& m : w.marks) {
    if (m.first < a || m.first > b) continue;
    if (!first) first = &m;
    last = &m;
  }
  if (!first || last->first <= first->first) return false;
  w.first_period_s = static_cast<double>(first->first) / rate_hz;
  w.last_period_s = static_cast<double>(last->first) / rate_hz;
  // (uint32_t difference: goneDistance wraps after 85.9 km.)
  w.turning_speed_mm_s = static_cast<double>(last->second - first->second) / kDistanceUnitsPerMm /
                         (w.last_period_s - w.first_period_s);
  return true;
}

const char* side(int w) { return w == 0 ? "left" : "right"; }

}  // namespace

CompareResult compare_traces(const CompareOptions& o) {
  if (!(o.base_mm > 0) || !std::isfinite(o.base_mm)) throw std::invalid_argument("--base must be a positive number of mm");
  CompareResult r;
  r.wheel[0] = run_wheel(o, o.left);
  r.wheel[1] = run_wheel(o, o.right);
  WheelReport &L = r.wheel[0], &R = r.wheel[1];
  if (L.stats.periods == 0 || R.stats.periods == 0) return r;  // kNone
  // The span both wheels turn in: their period events from the later
  // wheel's first mark to the earlier wheel's last (sample k of one trace
  // is taken with sample k of the other: the phase scheme alternates them).
  if (!L.marks.empty() && !R.marks.empty()) {
    const uint64_t a = std::max(L.marks.front().first, R.marks.front().first);
    const uint64_t b = std::min(L.marks.back().first, R.marks.back().first);
    if (b > a && static_cast<double>(b - a) >= 1.0 * o.rate_hz && span_speed(L, a, b, o.rate_hz) &&
        span_speed(R, a, b, o.rate_hz)) {
      r.turning_speeds = true;
      r.span_s = static_cast<double>(b - a) / o.rate_hz;
    } else {
      L.turning_speed_mm_s = R.turning_speed_mm_s = 0;
      L.first_period_s = L.last_period_s = R.first_period_s = R.last_period_s = 0;
    }
  }
  if (!r.turning_speeds) r.span_s = std::min(L.duration_s, R.duration_s);
  const double vl = r.turning_speeds ? L.turning_speed_mm_s : L.speed_mm_s;
  const double vr = r.turning_speeds ? R.turning_speed_mm_s : R.speed_mm_s;
  r.left_faster_pct = vr > 0 ? (vl / vr - 1.0) * 100.0 : 0.0;
  // The body turns at (v_r - v_l) / B (differential drive); its centre
  // drives a circle of radius B/2 (v_l + v_r) / |v_l - v_r|.
  r.turn_deg_s = (vr - vl) / o.base_mm * 180.0 / kPi;
  // Within the traces' resolution (goneDistance counts whole turns: less
  // than one turn of difference over the span) the wheels went equally far.
  const double step_mm = kPi * o.diameter_mm;
  if (std::fabs(vl - vr) * r.span_s < step_mm) {
    r.verdict = CompareResult::kStraight;
  } else {
    r.verdict = CompareResult::kCurves;
    r.radius_mm = 0.5 * o.base_mm * (vl + vr) / std::fabs(vl - vr);
  }
  return r;
}

void print_compare(const CompareOptions& o, const CompareResult& r, std::ostream& out) {
  char line[512];
  std::snprintf(line, sizeof line,
                "glint compare: %s (left) vs %s (right); wheel mode, %.3f Hz, wheel %.2f mm, base %.1f mm\n",
                o.left.c_str(), o.right.c_str(), o.rate_hz, o.diameter_mm, o.base_mm);
  out << line;
  auto row = [&](const char* name, const char* fmt, double a, double b, const char* unit) {
    char fa[32], fb[32];
    std::snprintf(fa, sizeof fa, fmt, a);
    std::snprintf(fb, sizeof fb, fmt, b);
    if (*unit) std::snprintf(line, sizeof line, "  %-22s %12s %12s  %s\n", name, fa, fb, unit);
    else std::snprintf(line, sizeof line, "  %-22s %12s %12s\n", name, fa, fb);
    out << line;
  };
  const WheelReport &L = r.wheel[0], &R = r.wheel[1];
  std::snprintf(line, sizeof line, "  %-22s %12s %12s\n", "", "left", "right");
  out << line;
  row("samples", "%.0f", double(L.stats.samples), double(R.stats.samples), "");
  row("duration", "%.2f", L.duration_s, R.duration_s, "s");
  row("driven", "%.1f", 100.0 * L.driven / L.stats.samples, 100.0 * R.driven / R.stats.samples, "% of samples");
  row("signal min", "%.0f", L.adc_min, R.adc_min, "ADC counts");
  row("signal max", "%.0f", L.adc_max, R.adc_max, "ADC counts");
  row("learned peak-to-peak", "%.1f", L.amplitude, R.amplitude, "8-bit counts (conditioned; 0 = never learned)");
  row("turns", "%.0f", double(L.stats.turns), double(R.stats.turns), "");
  row("distance", "%.1f", L.distance_mm, R.distance_mm, "mm (goneDistance)");
  row("mean speed", "%.1f", L.speed_mm_s, R.speed_mm_s, "mm/s (distance / duration)");
  row("speed while both turn", "%.1f", L.turning_speed_mm_s, R.turning_speed_mm_s,
      "mm/s (whole turns in the span both wheels turn in; 0: none)");
  row("mean period", "%.2f", L.mean_period, R.mean_period, "samples per turn (0: no period)");
  row("periods", "%.0f", double(L.stats.periods), double(R.stats.periods), "");
  row("rejected", "%.0f", double(L.stats.rejected), double(R.stats.rejected), "periods the filter refused");
  row("stalls", "%.0f", double(L.stats.stalls), double(R.stats.stalls), "driven, not turning");
  if (std::fabs(L.duration_s - R.duration_s) > 0.01 * std::max(L.duration_s, R.duration_s))
    out << "  note: the traces differ in length; the speeds compare per second\n";
  for (int w = 0; w < 2; ++w) {
    const WheelReport& x = r.wheel[w];
    if (x.stats.stalls)
      out << "  note: the " << side(w) << " wheel stalled " << x.stats.stalls
          << " time(s): a blocked wheel turns the robot towards it\n";
    if (x.stats.periods == 0)
      out << "  note: no period on the " << side(w)
          << " wheel: not turning, or a signal the detector cannot follow (see 'learned peak-to-peak')\n";
  }
  if (r.verdict == CompareResult::kNone) {
    out << "No verdict: a wheel never completed a turn in its trace.\n";
    return;
  }
  if (r.turning_speeds) {
    std::snprintf(line, sizeof line, "  both wheels turn from %.2f to %.2f s: the verdict is on that span\n",
                  std::max(L.first_period_s, R.first_period_s), std::min(L.last_period_s, R.last_period_s));
    out << line;
  } else {
    out << "  note: no span of 1 s in which both wheels turn: the verdict is on the mean speeds over the traces "
           "(spin-up and stops included)\n";
  }
  if (r.verdict == CompareResult::kStraight) {
    std::snprintf(line, sizeof line,
                  "Verdict: straight within the traces' resolution (over %.1f s the wheels' distances differ by "
                  "less than one turn, %.1f mm). A robot that still curves has wheels of different diameters, "
                  "which the traces cannot show: a manual correction (paper §4.1).\n",
                  r.span_s, kPi * o.diameter_mm);
    out << line;
    return;
  }
  const int fast = r.turn_deg_s < 0 ? 0 : 1;  // the left wheel faster: clockwise
  const double vf = r.turning_speeds ? r.wheel[fast].turning_speed_mm_s : r.wheel[fast].speed_mm_s;
  const double vs = r.turning_speeds ? r.wheel[1 - fast].turning_speed_mm_s : r.wheel[1 - fast].speed_mm_s;
  std::snprintf(line, sizeof line,
                "Verdict: the %s wheel is %.1f %% faster than the %s; the robot curves to the %s (%s) at %.1f °/s, "
                "on a circle of %.0f mm radius.\n",
                side(fast), vs > 0 ? (vf / vs - 1.0) * 100.0 : 0.0, side(1 - fast), fast == 0 ? "right" : "left",
                fast == 0 ? "clockwise" : "counter-clockwise", std::fabs(r.turn_deg_s), r.radius_mm);
  out << line;
  out << "  Driven open loop (the same PWM on both), this is the motors' and gears' difference that calibrate() "
         "removes (paper §4); recorded after a calibration, compare the mean periods with the speed's target.\n";
}

nlohmann::ordered_json compare_json(const CompareOptions& o, const CompareResult& r) {
  nlohmann::ordered_json j;
  j["left_trace"] = o.left;
  j["right_trace"] = o.right;
  j["rate_hz"] = o.rate_hz;
  j["diameter_mm"] = o.diameter_mm;
  j["adc_bits"] = o.adc_bits;
  j["base_mm"] = o.base_mm;
  for (int w = 0; w < 2; ++w) {
    const WheelReport& x = r.wheel[w];
    nlohmann::ordered_json k;
    k["samples"] = x.stats.samples;
    k["duration_s"] = x.duration_s;
    k["driven_samples"] = x.driven;
    k["adc_min"] = x.adc_min;
    k["adc_max"] = x.adc_max;
    k["learned_pp_counts"] = x.amplitude;
    k["turns"] = x.stats.turns;
    k["distance_mm"] = x.distance_mm;
    k["mean_speed_mm_s"] = x.speed_mm_s;
    k["both_turning_speed_mm_s"] = x.turning_speed_mm_s;
    k["first_period_s"] = x.first_period_s;
    k["last_period_s"] = x.last_period_s;
    if (x.stats.periods) k["mean_period"] = x.mean_period;
    else k["mean_period"] = nullptr;
    k["periods"] = x.stats.periods;
    k["rejected"] = x.stats.rejected;
    k["stalls"] = x.stats.stalls;
    j[side(w)] = k;
  }
  j["verdict"] = r.verdict == CompareResult::kCurves     ? "curves"
                 : r.verdict == CompareResult::kStraight ? "straight"
                                                         : "none";
  if (r.verdict == CompareResult::kNone) return j;
  j["speeds"] = r.turning_speeds ? "both_turning" : "mean";
  j["span_s"] = r.span_s;
  j["left_faster_pct"] = r.left_faster_pct;
  j["turn_deg_s"] = r.turn_deg_s;
  if (r.verdict == CompareResult::kCurves) j["radius_mm"] = r.radius_mm;
  else j["radius_mm"] = nullptr;
  return j;
}

int run_compare(const CompareOptions& o, std::ostream& out, std::ostream& err) {
  try {
    const CompareResult r = compare_traces(o);
    if (!o.json.empty()) {
      AtomicFile f(o.json);
      f.write(compare_json(o, r).dump(2));
      f.put('\n');
      f.commit();
    }
    print_compare(o, r, out);
  } catch (const CsvError& e) {
    err << "glint compare: " << e.what() << '\n';
    return kExitBadInput;
  } catch (const std::invalid_argument& e) {
    err << "glint compare: " << e.what() << '\n';
    return kExitBadInput;
  } catch (const FileError& e) {
    err << "glint compare: " << e.what() << '\n';
    return kExitIoError;
  } catch (const std::exception& e) {
    err << "glint compare: " << e.what() << '\n';
    return kExitIoError;
  }
  return kExitOk;
}

}  // namespace glint::app
