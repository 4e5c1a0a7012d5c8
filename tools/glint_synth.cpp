// glint-synth: write a synthetic one-wheel IR trace (CSV) and its ground truth (JSON).
//   glint-synth --preset mixed --seed 1 --seconds 60 --out trace.csv --truth truth.json
//   glint-synth --preset clean --samples 10000000 --set noise_sigma=2 --set period=98 --out t.csv
//   glint-synth --list            (presets)        glint-synth --params  (knobs and their values)
#include <CLI/CLI.hpp>
#include <cstdio>
#include <iostream>
#include <stdexcept>
#include <string>
#include <vector>

#include "synth.hpp"
#include "trace_io.hpp"

int main(int argc, char** argv) {
  CLI::App app{"glint-synth: deterministic synthetic IR wheel-sensor trace with ground truth"};
  std::string preset = "clean", out, truth;
  uint64_t seed = 1, samples = 0;
  double seconds = 60.0;
  std::vector<std::string> sets;
  bool list = false, show_params = false, quiet = false;
  int adc_bits = 0;
  app.add_option("--preset,-p", preset, "preset name (see --list)");
  app.add_option("--seed,-s", seed, "random seed");
  auto* sec = app.add_option("--seconds", seconds, "duration in seconds (default 60)");
  app.add_option("--samples,-n", samples, "duration in samples (overrides --seconds)")->excludes(sec);
  app.add_option("--out,-o", out, "trace CSV to write (sample,t,adc,driven)");
  app.add_option("--truth,-t", truth, "truth JSON to write");
  app.add_option("--set", sets, "override a parameter: NAME=VALUE (repeatable; see --params)");
  app.add_option("--adc-bits", adc_bits, "8 or 10 (shortcut for --set adc_bits=...)");
  app.add_flag("--list", list, "list presets and exit");
  app.add_flag("--params", show_params, "print the parameters of the preset (after --set) and exit");
  app.add_flag("--quiet,-q", quiet, "no summary on stderr");
  CLI11_PARSE(app, argc, argv);

  if (list) {
    for (const auto& n : glint::test::preset_names()) std::cout << n << '\n';
    return 0;
  }
  try {
    glint::test::SynthParams p = glint::test::preset(preset);
    for (const std::string& kv : sets) {
      const auto eq = kv.find('=');
      if (eq == std::string::npos) throw std::invalid_argument("--set expects NAME=VALUE, got '" + kv + "'");
      const std::string name = kv.substr(0, eq);
      double v = 0;
      try {
        size_t used = 0;
        v = std::stod(kv.substr(eq + 1), &used);
        if (used != kv.size() - eq - 1) throw std::invalid_argument("");
      } catch (const std::exception&) {
        throw std::invalid_argument("--set " + name + ": not a number: '" + kv.substr(eq + 1) + "'");
      }
      if (!glint::test::set_param(p, name, v)) throw std::invalid_argument("--set: unknown parameter '" + name + "'");
    }
    if (adc_bits) p.adc_bits = adc_bits;
    if (show_params) {
      for (const auto& kv : glint::test::param_values(p)) std::cout << kv.first << '=' << kv.second << '\n';
      return 0;
    }
    if (out.empty() && truth.empty()) throw std::invalid_argument("nothing to do: give --out and/or --truth");
    const glint::test::SynthTrace tr =
        samples ? glint::test::generate_samples(p, seed, samples) : glint::test::generate(p, seed, seconds);
    if (!out.empty()) glint::tools::write_trace_csv(out, tr);
    if (!truth.empty()) {
      glint::tools::TruthMeta meta;
      meta.preset = preset;
      meta.seed = seed;
      meta.params = glint::test::param_values(p);
      glint::tools::write_truth_json(truth, tr.truth, meta);
    }
    if (!quiet)
      std::fprintf(stderr, "glint-synth: preset=%s seed=%llu samples=%llu revolutions=%zu distance=%.1f mm stalls=%zu\n",
                   preset.c_str(), static_cast<unsigned long long>(seed), static_cast<unsigned long long>(tr.size()),
                   tr.truth.rev_pos.size(), tr.truth.distance_mm, tr.truth.stalls.size());
  } catch (const std::exception& e) {
    std::fprintf(stderr, "glint-synth: error: %s\n", e.what());
    return 1;
  }
  return 0;
}
