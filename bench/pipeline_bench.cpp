// Google Benchmark of glint::WheelChannel<>::update: samples per second on a
// pre-generated 1 M-sample synthetic trace (tests/support/synth, "mixed" preset:
// spikes, bursts, dips, drift, load and speed steps, warming, stalls, motor off).
// Target (DESIGN.md / bench brief): >= 100 M samples/s per core on the host.
#include <benchmark/benchmark.h>

#include <cstdint>
#include <cstdio>
#include <string>
#include <glint/wheel_channel.hpp>
#include <vector>

#include "run_channel.hpp"
#include "score.hpp"
#include "synth.hpp"

namespace {

constexpr uint64_t kSamples = 1000000;

struct Trace {
  std::vector<uint16_t> adc;
  std::vector<uint8_t> driven;
  uint64_t revolutions;
};

const Trace& trace(const char* preset_name) {
  static std::vector<std::pair<std::string, Trace>> cache;
  for (auto& e : cache)
    if (e.first == preset_name) return e.second;
  glint::test::SynthTrace tr = glint::test::generate_samples(glint::test::preset(preset_name), 1, kSamples);
  cache.emplace_back(preset_name, Trace{std::move(tr.adc), std::move(tr.driven), tr.truth.rev_pos.size()});
  return cache.back().second;
}

template <typename Cfg>
void run(benchmark::State& state, const char* preset_name, glint::Mode mode) {
  const Trace& tr = trace(preset_name);
  static glint::ChannelParams params;  // the channel keeps a pointer to it
  params = glint::default_params(mode, 8);
  glint::WheelChannel<Cfg> ch;
  const uint16_t* adc = tr.adc.data();
  const uint8_t* drv = tr.driven.data();
  const size_t n = tr.adc.size();
  uint64_t periods = 0;
  for (auto _ : state) {
    ch.init(params);
    uint32_t ev_or = 0, nper = 0;
    for (size_t i = 0; i < n; ++i) {
      const uint8_t ev = ch.update(adc[i], drv[i] != 0);
      ev_or |= ev;
      nper += ev & glint::event::kPeriod;
    }
    benchmark::DoNotOptimize(ev_or);
    uint32_t d = ch.distance();
    benchmark::DoNotOptimize(d);
    periods = nper;
  }
  state.SetItemsProcessed(static_cast<int64_t>(state.iterations()) * static_cast<int64_t>(n));
  state.SetBytesProcessed(static_cast<int64_t>(state.iterations()) * static_cast<int64_t>(n * sizeof(uint16_t)));
  state.counters["periods"] = static_cast<double>(periods);
  state.counters["true_units"] = static_cast<double>(mode == glint::Mode::Tooth ? tr.revolutions * 12 : tr.revolutions);
}

void BM_WheelChannelUpdate_Mixed(benchmark::State& s) { run<glint::DefaultChannelConfig>(s, "mixed", glint::Mode::Wheel); }
void BM_WheelChannelUpdate_Clean(benchmark::State& s) { run<glint::DefaultChannelConfig>(s, "clean", glint::Mode::Wheel); }
void BM_ToothChannelUpdate_Mixed(benchmark::State& s) { run<glint::ToothChannelConfig>(s, "mixed", glint::Mode::Tooth); }
// the firmware's configuration: parameters at compile time
void BM_PaperRobotChannelUpdate_Mixed(benchmark::State& s) { run<glint::PaperRobotConfig>(s, "mixed", glint::Mode::Wheel); }

}  // namespace

BENCHMARK(BM_WheelChannelUpdate_Mixed)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_WheelChannelUpdate_Clean)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_ToothChannelUpdate_Mixed)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_PaperRobotChannelUpdate_Mixed)->Unit(benchmark::kMillisecond);

// Before timing: what the pipeline makes of the benchmark traces (glint::test::score).
int main(int argc, char** argv) {
  static const glint::ChannelParams wheel = glint::default_params(glint::Mode::Wheel, 8);
  static const glint::ChannelParams tooth = glint::default_params(glint::Mode::Tooth, 8);
  for (const char* name : {"mixed", "clean"}) {
    const glint::test::SynthTrace tr = glint::test::generate_samples(glint::test::preset(name), 1, kSamples);
    std::printf("quality on the 1 M-sample '%s' trace: %s\n", name,
                glint::test::score(tr.truth, glint::test::run_channel(tr, wheel)).to_string().c_str());
    if (std::string(name) == "mixed")
      std::printf("quality on the 1 M-sample '%s' trace: %s\n", name,
                  glint::test::score(tr.truth, glint::test::run_channel<glint::ToothChannelConfig>(tr, tooth))
                      .to_string()
                      .c_str());
  }
  std::fflush(stdout);
  benchmark::Initialize(&argc, argv);
  if (benchmark::ReportUnrecognizedArguments(argc, argv)) return 1;
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  return 0;
}
