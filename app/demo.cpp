#include "demo.hpp"

#include <cmath>
#include <cstdint>
#include <cstdio>
#include <exception>
#include <string>

#include "detect.hpp"

namespace glint::app {

namespace {

// The example signal: a deterministic synthetic wheel at constant speed.
// (A placeholder for the simulated experiments of sim/.)
struct DemoSignal {
  double rate_hz = kPaperRateHz;
  double seconds = 60.0;
  double period = 130.0;       // samples per wheel turn (about 331 mm/s)
  double offset = 90.0;        // ADC counts
  double eccentric_pp = 30.0;  // wheel eccentricity, peak-to-peak counts, once per turn
  double tooth_pp = 6.0;       // gear teeth, peak-to-peak counts, `teeth` times per turn
  unsigned teeth = 12;
  double diameter_mm = 11.5;

  uint64_t samples() const { return static_cast<uint64_t>(std::llround(seconds * rate_hz)); }
};

constexpr double kPi = 3.14159265358979323846;

// Deterministic noise in {-1, 0, +1} counts (a 32-bit LCG, Numerical Recipes).
struct Noise {
  uint32_t state = 12345u;
  int next() {
    state = state * 1664525u + 1013904223u;
    return static_cast<int>((state >> 16) % 3u) - 1;  // high bits; bias < 1e-4
  }
};

uint16_t sample_at(const DemoSignal& sig, uint64_t n, Noise& noise) {
  const double phase = 2.0 * kPi * static_cast<double>(n) / sig.period;
  const double v = sig.offset + 0.5 * sig.eccentric_pp * std::sin(phase) +
                   0.5 * sig.tooth_pp * std::sin(sig.teeth * phase) + noise.next();
  const long r = std::lround(v);
  return static_cast<uint16_t>(r < 0 ? 0 : r > 255 ? 255 : r);
}

std::string pct(double measured, double truth) {
  char b[32];
  std::snprintf(b, sizeof b, "%+.2f %%", 100.0 * (measured - truth) / truth);
  return b;
}

}  // namespace

int run_demo(std::ostream& out, std::ostream& err) {
  try {
    const DemoSignal sig;
    DetectOptions o;
    o.rate_hz = sig.rate_hz;
    o.diameter_mm = sig.diameter_mm;
    o.teeth = sig.teeth;
    o.mode = glint::Mode::Wheel;
    o.adc_bits = 8;
    WheelDetector det(o);
    Noise noise;
    const uint64_t n = sig.samples();
    for (uint64_t i = 0; i < n; ++i) det.feed(sample_at(sig, i, noise), true);
    const DetectStats s = det.stats();

    const double true_rev = static_cast<double>(n) / sig.period;
    const double true_mm = true_rev * kPi * sig.diameter_mm;
    const double rev = revolutions(o, s);
    const double mm = s.distance / 50.0;
    const double mean_p = s.periods ? s.period_sum_q4 / 16.0 / static_cast<double>(s.periods) : 0.0;

    char line[160];
    auto row = [&](const char* fmt, auto... args) {
      std::snprintf(line, sizeof line, fmt, args...);
      out << line;
    };
    row("glint demo: built-in synthetic wheel signal, %.0f s at %.3f Hz (%llu samples)\n",
        sig.seconds, sig.rate_hz, static_cast<unsigned long long>(n));
    row("  offset %.0f counts, eccentricity %.0f counts pk-pk at P = %.0f samples/turn,\n",
        sig.offset, sig.eccentric_pp, sig.period);
    row("  %u teeth of %.0f counts pk-pk, deterministic noise of +-1 count; D = %.1f mm\n\n",
        sig.teeth, sig.tooth_pp, sig.diameter_mm);
    row("  %-22s %12s %12s %10s\n", "", "measured", "true", "error");
    row("  %-22s %12llu %12llu\n", "samples", static_cast<unsigned long long>(s.samples),
        static_cast<unsigned long long>(n));
    row("  %-22s %12.2f %12.2f %10s\n", "revolutions", rev, true_rev, pct(rev, true_rev).c_str());
    row("  %-22s %12.1f %12.1f %10s\n", "distance (mm)", mm, true_mm, pct(mm, true_mm).c_str());
    if (s.periods)
      row("  %-22s %12.2f %12.2f %10s\n", "mean period (samples)", mean_p, sig.period,
          pct(mean_p, sig.period).c_str());
    else
      row("  %-22s %12s %12.2f\n", "mean period (samples)", "none", sig.period);
    row("  %-22s %12llu %12d\n", "stalls", static_cast<unsigned long long>(s.stalls), 0);
    row("  %-22s %12llu\n", "rejected periods", static_cast<unsigned long long>(s.rejected));
    return kExitOk;
  } catch (const std::exception& e) {
    err << "glint demo: " << e.what() << '\n';
    return kExitIoError;
  }
}

}  // namespace glint::app
