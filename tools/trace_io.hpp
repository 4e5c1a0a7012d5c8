// glint tools: file formats shared by glint-synth, glint-score and the bench.
//   trace CSV   : header "sample,t,adc,driven", one row per sample (t in s, 6 decimals)
//   truth JSON  : {"format":"glint-synth-truth/1", sample_rate, samples, diameter_mm, teeth,
//                  adc_bits, theta0, turns, distance_mm, revolutions, spikes,
//                  rev_pos:[...], tooth_pos:[...] (fractional sample positions, 3 decimals),
//                  stalls/not_driven/blocked/dips/bursts:[[start,end),...] (samples),
//                  speed_changes:[[sample, P_cmd/load],...],
//                  preset, seed, params:{name:value}}
//   EVENTS.csv  : as `glint detect` writes it: header "sample,event,value",
//                  events period / rejected / stall_start / stall_end
//   SUMMARY.json: as `glint detect` writes it; distance_mm is read (and mode/teeth if present)
#pragma once

#include <cstdint>
#include <string>
#include <utility>
#include <vector>

#include "score.hpp"
#include "synth.hpp"

namespace glint {
namespace tools {

/// Writes the trace CSV. Throws std::runtime_error on I/O failure.
void write_trace_csv(const std::string& path, const test::SynthTrace& tr);

struct TruthMeta {
  std::string preset;
  uint64_t seed = 0;
  std::vector<std::pair<std::string, double>> params;
};
void write_truth_json(const std::string& path, const test::SynthTruth& truth, const TruthMeta& meta);
test::SynthTruth read_truth_json(const std::string& path);

/// Reads EVENTS.csv into out.periods / rejected / stall_starts / stall_ends.
/// Throws std::runtime_error with "path:line: message" on malformed input.
void read_events_csv(const std::string& path, test::PipelineOutput& out);
/// Reads SUMMARY.json: distance_mm (required); mode ("wheel"/"tooth") and teeth if present
/// (otherwise out.mode / out.teeth are left untouched). *has_mode tells whether mode was there.
void read_summary_json(const std::string& path, test::PipelineOutput& out, bool* has_mode);

}  // namespace tools
}  // namespace glint
