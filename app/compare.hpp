// `glint compare LEFT.csv RIGHT.csv`: both wheels' recorded traces through
// the core pipeline (wheel mode, as `glint detect`), side by side, and what
// their difference does to the robot: which way and how fast it curves.
// For the student with a new robot that slews: record each wheel's trace
// (the same columns `glint detect` reads), run this, read the verdict.
// Formats: README.md, "glint compare".
#pragma once

#include <cstdint>
#include <ostream>
#include <string>
#include <utility>
#include <vector>

#include <nlohmann/json.hpp>

#include "detect.hpp"

namespace glint::app {

struct CompareOptions {
  std::string left, right;  // input traces (TRACE.csv format)
  std::string json;         // optional output JSON ("" = none)
  double rate_hz = kPaperRateHz;
  double diameter_mm = 11.5;
  unsigned adc_bits = 8;
  double base_mm = 27.0;    // distance between the wheels' contact points
};

// One wheel's trace, as the pipeline saw it.
struct WheelReport {
  DetectStats stats;
  double duration_s = 0;     // samples / rate
  double distance_mm = 0;    // goneDistance at the end
  double speed_mm_s = 0;     // distance / duration
  // Speed over whole turns while both wheels turn: goneDistance between this
  // wheel's first and last period events inside the span both wheels have
  // period events in (from the later wheel's second to the earlier wheel's
  // last), over the time between them; 0 when there is no such span of at
  // least 1 s with two events of each wheel. Without the spin-up from rest
  // and the first period's credit of the turns before it (README, "The first
  // move after a power-up"), and without a wheel that stopped or started
  // alone: what the verdict uses when it has it.
  double turning_speed_mm_s = 0;
  double first_period_s = 0, last_period_s = 0;  // times of those two events (0: none)
  std::vector<std::pair<uint64_t, uint32_t>> marks;  // (sample, goneDistance du) at each period event from the second
  double mean_period = 0;    // mean of the period events, samples per turn (0: none)
  uint64_t driven = 0;       // samples with driven = 1
  unsigned adc_min = 0, adc_max = 0;  // raw sample range, ADC counts of the trace
  double amplitude = 0;      // the detector's learned peak-to-peak at the end, 8-bit counts (0: not learned)
};

struct CompareResult {
  enum Verdict { kCurves, kStraight, kNone };
  WheelReport wheel[2];      // 0 left, 1 right
  Verdict verdict = kNone;   // kNone: a wheel has no period (not turning, or a signal the detector cannot follow)
  bool turning_speeds = false;  // on turning_speed_mm_s (both wheels turning, common span), else on speed_mm_s
  double span_s = 0;         // the time the verdict's speeds cover
  double left_faster_pct = 0;  // (v_left / v_right - 1) x 100 (< 0: the left wheel is slower)
  double turn_deg_s = 0;     // the body's mean yaw rate, (v_right - v_left) / base, deg/s (> 0: to the left)
  double radius_mm = 0;      // radius of the circle the body's centre drives (kCurves only)
};

// Runs both traces (throws CsvError / FileError / std::invalid_argument like
// `glint detect`'s parts) and computes the verdict.
CompareResult compare_traces(const CompareOptions& o);

// The report as printed, and as JSON.
void print_compare(const CompareOptions& o, const CompareResult& r, std::ostream& out);
nlohmann::ordered_json compare_json(const CompareOptions& o, const CompareResult& r);

// Runs `glint compare`: the report on `out`, one line on `err` on failure.
// Returns kExitOk, kExitBadInput (bad options, a bad or missing trace) or
// kExitIoError (the JSON could not be written; nothing is left behind).
int run_compare(const CompareOptions& o, std::ostream& out, std::ostream& err);

}  // namespace glint::app
