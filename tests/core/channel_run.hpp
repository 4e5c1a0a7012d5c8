// tests/core/channel_run.hpp — feed a synthetic trace through a WheelChannel
// and collect what the firmware would have seen, in the scorer's terms.
//
// Units: the channel reports periods in q4 (1/16 sample) and distance in du
// (1/50 mm); the scorer wants samples per unit (turn, or tooth in tooth mode)
// and millimetres.
#pragma once

#include <cstdint>
#include <cstdlib>
#include <string>
#include <vector>

#include "glint/params.hpp"
#include "glint/wheel_channel.hpp"
#include "score.hpp"
#include "synth.hpp"

namespace glint {
namespace coretest {

/// du per millimetre: 1 du = 20 um (params.hpp kDistanceUnitUm).
constexpr double kDuPerMm = 1000.0 / kDistanceUnitUm;

/// Everything one run produced, beside the scorer's view.
struct Run {
  test::PipelineOutput out;
  uint32_t distance_du = 0;
  uint32_t turns = 0;
  bool monotone = true;  ///< distance() never decreased between two samples
  uint64_t periods_outside = 0;  ///< kPeriod events outside [min_period, max_period]
};

/// Feed `tr` sample by sample. `params` must match Cfg::kMode and the trace's adc_bits.
template <typename Cfg>
Run run_channel(const test::SynthTrace& tr, const ChannelParams& params) {
  Run r;
  WheelChannel<Cfg> ch;
  ch.init(params);
  r.out.mode = Cfg::kMode == Mode::Tooth ? test::ScoreMode::Tooth : test::ScoreMode::Wheel;
  r.out.teeth = params.teeth;
  uint32_t last = 0;
  const uint16_t lo = uint16_t(params.min_period << 4), hi = uint16_t(params.max_period << 4);
  for (uint64_t n = 0; n < tr.size(); ++n) {
    const uint8_t ev = ch.update(tr.adc[n], tr.driven[n] != 0);
    if (ev & event::kPeriod) {
      const uint16_t q4 = ch.period_q4();
      if (q4 < lo || q4 > hi) ++r.periods_outside;
      r.out.periods.push_back({n, q4 / 16.0});
    }
    if (ev & event::kRejected) r.out.rejected.push_back({n, ch.rejected_q4() / 16.0});
    if (ev & event::kStallStart) r.out.stall_starts.push_back(n);
    if (ev & event::kStallEnd) r.out.stall_ends.push_back(n);
    const uint32_t d = ch.distance();
    if (d < last) r.monotone = false;
    last = d;
  }
  r.distance_du = ch.distance();
  r.turns = ch.turns();
  r.out.distance_mm = r.distance_du / kDuPerMm;
  return r;
}

/// Seconds of synthetic signal per behaviour run: 60 s by default (the
/// issue's 3 seeds x 60 s); GLINT_TEST_SECONDS overrides it (e.g. a short
/// smoke run under the sanitizers).
inline double trace_seconds() {
  const char* s = std::getenv("GLINT_TEST_SECONDS");
  if (s && *s) {
    const double v = std::atof(s);
    if (v >= 5.0) return v;
  }
  return 60.0;
}

/// GLINT_RUN_KNOWN_GAPS=1 runs the tests marked as known gaps instead of
/// skipping them (to see where the pipeline stands today).
inline bool run_known_gaps() {
  const char* s = std::getenv("GLINT_RUN_KNOWN_GAPS");
  return s && *s && *s != '0';
}

}  // namespace coretest
}  // namespace glint

/// First statement of a test whose target the pipeline misses today: skips
/// it with the numbers measured (unless GLINT_RUN_KNOWN_GAPS=1).
#define GLINT_KNOWN_GAP(msg)                     \
  if (!::glint::coretest::run_known_gaps()) {    \
    GTEST_SKIP() << "known gap: " << msg;        \
  }
