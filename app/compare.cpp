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
constexpr double kDistanceUnitsPerMm = 50.0;  // core distance unit: 1/50 mm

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
  uint64_t n = 0, first_n = 0, last_n = 0;
  uint32_t first_du = 0, last_du = 0;
  uint64_t periods = 0;
  bool seen = false;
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
        ++periods;
        const uint32_t du = det->channel().distance();
        if (periods == 2) first_n = n, first_du = du, seen = true;
        last_n = n, last_du = du;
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
  if (seen && last_n > first_n) {
    w.first_period_s = static_cast<double>(first_n) / o.rate_hz;
    w.last_period_s = static_cast<double>(last_n) / o.rate_hz;
    w.turning_speed_mm_s = (last_du - first_du) / kDistanceUnitsPerMm / (w.last_period_s - w.first_period_s);
  }
  return w;
}

const char* side(int w) { return w == 0 ? "left" : "right"; }

}  // namespace

CompareResult compare_traces(const CompareOptions& o) {
  if (!(o.base_mm > 0) || !std::isfinite(o.base_mm)) throw std::invalid_argument("--base must be a positive number of mm");
  CompareResult r;
  r.wheel[0] = run_wheel(o, o.left);
  r.wheel[1] = run_wheel(o, o.right);
  r.turning_speeds = r.wheel[0].turning_speed_mm_s > 0 && r.wheel[1].turning_speed_mm_s > 0;
  const double vl = r.turning_speeds ? r.wheel[0].turning_speed_mm_s : r.wheel[0].speed_mm_s;
  const double vr = r.turning_speeds ? r.wheel[1].turning_speed_mm_s : r.wheel[1].speed_mm_s;
  const double mean = 0.5 * (vl + vr);
  r.diff_pct = mean > 0 ? (vl - vr) / mean * 100.0 : 0.0;
  // The body turns at (v_r - v_l) / B (differential drive); its centre
  // drives a circle of radius B/2 (v_l + v_r) / |v_l - v_r|.
  r.turn_deg_s = (vr - vl) / o.base_mm * 180.0 / kPi;
  // Within the traces' resolution (goneDistance: one turn over the
  // shorter trace) the wheels went equally far: straight.
  const double step_mm = kPi * o.diameter_mm;
  const double dur = std::min(r.wheel[0].duration_s, r.wheel[1].duration_s);
  r.straight = std::fabs(vl - vr) * dur < step_mm;
  r.radius_mm = r.straight || vl == vr ? 0.0 : 0.5 * o.base_mm * (vl + vr) / std::fabs(vl - vr);
  return r;
}

void print_compare(const CompareOptions& o, const CompareResult& r, std::ostream& out) {
  char line[256];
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
  row("speed while turning", "%.1f", L.turning_speed_mm_s, R.turning_speed_mm_s,
      "mm/s (second to last period; 0: fewer than three)");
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
  if (r.straight) {
    std::snprintf(line, sizeof line,
                  "Verdict: straight within the traces' resolution (the wheels' distances differ by less than "
                  "one turn, %.1f mm). A robot that still curves has wheels of different diameters: a manual "
                  "correction (paper §4.1).\n",
                  kPi * o.diameter_mm);
    out << line;
    return;
  }
  if (!r.turning_speeds)
    out << "  note: a wheel has fewer than three periods: the verdict is on the mean speeds (spin-up included)\n";
  const int fast = r.diff_pct > 0 ? 0 : 1;
  std::snprintf(line, sizeof line,
                "Verdict: the %s wheel is %.1f %% faster; the robot curves to the %s (%s) at %.1f °/s, on a circle "
                "of %.0f mm radius.\n",
                side(fast), std::fabs(r.diff_pct), fast == 0 ? "right" : "left",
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
    k["turning_speed_mm_s"] = x.turning_speed_mm_s;
    k["first_period_s"] = x.first_period_s;
    k["last_period_s"] = x.last_period_s;
    if (x.stats.periods) k["mean_period"] = x.mean_period;
    else k["mean_period"] = nullptr;
    k["periods"] = x.stats.periods;
    k["rejected"] = x.stats.rejected;
    k["stalls"] = x.stats.stalls;
    j[side(w)] = k;
  }
  j["speeds"] = r.turning_speeds ? "turning" : "mean";
  j["left_faster_pct"] = r.diff_pct;
  j["straight"] = r.straight;
  j["turn_deg_s"] = r.turn_deg_s;
  if (r.straight) j["radius_mm"] = nullptr;
  else j["radius_mm"] = r.radius_mm;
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
