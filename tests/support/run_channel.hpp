// glint test support: run a core WheelChannel over a synthetic trace and collect
// what it reports, ready for score(). Header-only; needs glint::core.
//
//   static const glint::ChannelParams params = glint::default_params();  // must outlive the channel
//   const auto tr = glint::test::generate(glint::test::preset("spikes"), 1, 120);
//   const auto out = glint::test::run_channel(tr, params);
//   const auto sc = glint::test::score(tr.truth, out);
//   EXPECT_LE(sc.wrong_rate, 1.0 / 2000) << sc.to_string();
//
// Events are recorded exactly as `glint detect` writes them: sample = index of the
// update() call that returned the event; period value = period_q4()/16 after it,
// rejected value = rejected_q4()/16; distance = distance() du * 20 um.
#pragma once

#include <glint/wheel_channel.hpp>

#include "score.hpp"
#include "synth.hpp"

namespace glint {
namespace test {

template <typename Cfg = DefaultChannelConfig>
PipelineOutput run_channel(const SynthTrace& tr, const ChannelParams& params, WheelChannel<Cfg>* channel = nullptr) {
  WheelChannel<Cfg> local;
  WheelChannel<Cfg>& ch = channel ? *channel : local;
  ch.init(params);
  PipelineOutput o;
  o.mode = Cfg::kMode == Mode::Tooth ? ScoreMode::Tooth : ScoreMode::Wheel;
  o.teeth = params.teeth;
  const uint64_t n = tr.size();
  for (uint64_t i = 0; i < n; ++i) {
    const uint8_t ev = ch.update(tr.adc[i], tr.driven[i] != 0);
    if (!ev) continue;
    if (ev & event::kRejected) o.rejected.push_back({i, ch.rejected_q4() / 16.0});
    if (ev & event::kPeriod) o.periods.push_back({i, ch.period_q4() / 16.0});
    if (ev & event::kStallStart) o.stall_starts.push_back(i);
    if (ev & event::kStallEnd) o.stall_ends.push_back(i);
  }
  o.distance_mm = static_cast<double>(ch.distance()) * (kDistanceUnitUm / 1000.0);
  return o;
}

}  // namespace test
}  // namespace glint
