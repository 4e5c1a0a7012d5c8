// Gear optics, ADC and sensor noise (sim/src/optics.cpp, noise.cpp).
//
// Units: 1 count (8-bit, ADLAR) = vref / 256 = 3.3 / 256 = 12.89 mV.
// The paper's timing: one sample per wheel every 2 x (70 + 35) ticks at
// 250 kHz = 840 µs (1190.476 Hz, eq. 5); exposure 35 ticks = 140 µs.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <complex>
#include <vector>

#include "glint/sim/optics.hpp"
#include "glint/sim/profiles.hpp"

namespace glint {
namespace sim {
namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr double kExpo = 140e-6;
constexpr double kSampleS = 840e-6;

OpticsParams modified() { return physics_defaults().optics; }
OpticsParams unmodified() { return physics_defaults().optics_unmodified; }

/// Noise-free 8-bit level over one turn, n points.
std::vector<double> one_turn(const OpticsParams& p, int n, uint64_t seed = 1) {
  GearOptics g;
  g.init(p, seed, 0, 0);
  std::vector<double> v(n);
  for (int i = 0; i < n; ++i) v[i] = g.counts8(2 * kPi * i / n);
  return v;
}

double harmonic(const std::vector<double>& v, int k) {
  std::complex<double> s = 0;
  const int n = int(v.size());
  for (int i = 0; i < n; ++i) s += v[i] * std::polar(1.0, -2 * kPi * k * i / n);
  return 2.0 * std::abs(s) / n;  // amplitude of that harmonic, counts
}

double pp(const std::vector<double>& v) {
  return *std::max_element(v.begin(), v.end()) - *std::min_element(v.begin(), v.end());
}

// ---------------------------------------------------------------------------
// ADC

TEST(Adc, AdlarIsTheTopEightBitsOfTheTenBitCode) {
  // ATmega88: code = floor(V / Vref * 1024), 0..1023; ADLAR puts the top 8
  // bits in ADCH: floor(code / 4). Each 10-bit code's centre voltage.
  const double vref = 3.3;
  for (int c = 0; c < 1024; ++c) {
    const double v = (c + 0.5) / 1024.0 * vref;
    ASSERT_EQ(adc_convert(v, vref, 10), c);
    ASSERT_EQ(adc_convert(v, vref, 8), c / 4) << "code " << c;
  }
  // 1.0 V: 1.0 / 3.3 * 1024 = 310.3 -> code 310 -> 8-bit 77 (310 / 4 = 77.5).
  EXPECT_EQ(adc_convert(1.0, vref, 10), 310);
  EXPECT_EQ(adc_convert(1.0, vref, 8), 77);
}

TEST(Adc, ClipsAtZeroAndFullScale) {
  const double vref = 3.3;
  EXPECT_EQ(adc_convert(-0.2, vref, 8), 0);
  EXPECT_EQ(adc_convert(-0.2, vref, 10), 0);
  EXPECT_EQ(adc_convert(std::nan(""), vref, 8), 0);
  // Vref and above: 1023 (10-bit), 255 (8-bit).
  EXPECT_EQ(adc_convert(3.3, vref, 10), 1023);
  EXPECT_EQ(adc_convert(5.0, vref, 10), 1023);
  EXPECT_EQ(adc_convert(5.0, vref, 8), 255);
  // Just below: 1023.9 -> 1023; 4 * 255 = 1020 is the first code of 255.
  EXPECT_EQ(adc_convert(1020.0 / 1024 * vref + 1e-9, vref, 8), 255);
  EXPECT_EQ(adc_convert(1019.5 / 1024 * vref, vref, 8), 254);
}

// ---------------------------------------------------------------------------
// Optics

TEST(GearOptics, InverseSquareLawAroundTheGap) {
  // No teeth, no flats: the run-out alone. At its maximum (angle =
  // ecc_phase) the surface is ecc closer; along the 60° beam that is
  // ecc / sin 60° = 0.05 / 0.866 = 0.0577 mm: intensity (0.8 / 0.7423)^2 =
  // 1.1615 x the level at the gap; at the minimum (0.8 / 0.8577)^2 = 0.8700.
  OpticsParams p = modified();
  p.tooth_depth_mm = 0;
  p.flat_frac = 0;
  p.gap_mm = 0.8;
  p.ecc_mm = 0.05;
  p.ecc_phase_rad = 1.0;
  GearOptics g;
  g.init(p, 1, 0, 0);
  const double expo = 1 - std::exp(-kExpo / p.exposure_tau_s);  // 1 - e^-1.4 = 0.753
  const double lin = p.gain_v * GearOptics::reflectance(p) * expo;
  const double d = 0.05 / std::sin(60 * kPi / 180);
  EXPECT_NEAR(g.volts(1.0, kExpo, 0), p.dark_v + lin * std::pow(0.8 / (0.8 - d), 2), 1e-4);
  EXPECT_NEAR(g.volts(1.0 + kPi, kExpo, 0), p.dark_v + lin * std::pow(0.8 / (0.8 + d), 2), 1e-4);
  EXPECT_NEAR(std::pow(0.8 / (0.8 - d), 2), 1.1615, 1e-3);
  // A quarter turn off the maximum: at the gap.
  EXPECT_NEAR(g.volts(1.0 + kPi / 2, kExpo, 0), p.dark_v + lin, 1e-4);
  // counts8 is the same at 140 µs: volts / 3.3 * 256.
  EXPECT_NEAR(g.counts8(1.0), g.volts(1.0, kExpo, 0) / 3.3 * 256, 1e-6);
}

TEST(GearOptics, ExposureSetsIntensityAndThePhototransistorSaturates) {
  // tau = 100 µs: 35 ticks (140 µs) give 1 - e^-1.4 = 0.753 of full
  // exposure, 70 ticks (280 µs) 1 - e^-2.8 = 0.939: 1.247 x more light
  // (paper Fig. 3: timerMeasurement regulates the intensity).
  OpticsParams p = modified();
  GearOptics g;
  g.init(p, 1, 0, 0);
  const double a = g.volts(0.3, 140e-6, 0) - p.dark_v;
  const double b = g.volts(0.3, 280e-6, 0) - p.dark_v;
  EXPECT_NEAR(b / a, (1 - std::exp(-2.8)) / (1 - std::exp(-1.4)), 1e-6);
  EXPECT_NEAR(b / a, 1.247, 1e-3);
  // Saturation: 5x the gain would be ~6 V; the output stops at sat_v = 3.1 V
  // (8-bit 240: 3.1 / 3.3 * 256 = 240.5).
  p.gain_v *= 5;
  g.init(p, 1, 0, 0);
  EXPECT_DOUBLE_EQ(g.volts(0.3, 140e-6, 0), p.sat_v);
  EXPECT_EQ(adc_convert(g.volts(0.3, 140e-6, 0), p.adc_vref_v, 8), 240);
}

TEST(GearOptics, OneTurnShowsOneEccentricityCycleAndTwelveToothCycles) {
  // Paper §2, Fig. 2: the low-frequency component is one cycle per turn (the
  // run-out), the high-frequency one 12 per turn (the teeth). Nominal
  // modified gear: run-out 0.05 mm gives ~29 counts peak-to-peak on a
  // ~100-count level (harmonic 1 amplitude ~14 counts); the 0.015 mm
  // effective tooth relief ~4 counts (harmonic 12 amplitude ~2).
  const std::vector<double> v = one_turn(modified(), 1200);
  const double h1 = harmonic(v, 1), h12 = harmonic(v, 12);
  double other = 0;  // the largest harmonic 3..60 other than 12 (and 24, 36: tooth shape)
  for (int k = 3; k <= 60; ++k)
    if (k % 12) other = std::max(other, harmonic(v, k));
  std::printf("harmonic 1: %.2f counts, 12: %.2f, largest other (3..60): %.2f, pp %.1f\n", h1, h12, other,
              pp(v));
  EXPECT_GT(h1, 3 * h12);      // the run-out dominates (Table 2: pk-pk 21-44)
  EXPECT_GT(h12, 0.5);         // the teeth are visible
  EXPECT_GT(h12, 4 * other);   // and exactly 12 per turn (irregular teeth leak a little)
  // Counting: remove harmonics 0..6 (the run-out and its inverse-square
  // distortion); the rest crosses zero twice per tooth: 24 times.
  std::vector<double> r = v;
  for (int k = 0; k <= 6; ++k) {
    std::complex<double> s = 0;
    for (size_t i = 0; i < v.size(); ++i) s += v[i] * std::polar(1.0, -2 * kPi * k * double(i) / v.size());
    s /= double(v.size());
    for (size_t i = 0; i < v.size(); ++i)
      r[i] -= (k ? 2.0 : 1.0) * std::real(s * std::polar(1.0, 2 * kPi * k * double(i) / v.size()));
  }
  int crossings = 0;
  for (size_t i = 0; i < r.size(); ++i) crossings += (r[i] >= 0) != (r[(i + 1) % r.size()] >= 0);
  EXPECT_EQ(crossings, 24);
  // And the run-out alone (a low-pass: harmonics 1..6) crosses its mean twice.
  std::vector<double> lp(v.size());
  double mean = 0;
  for (size_t i = 0; i < v.size(); ++i) mean += (lp[i] = v[i] - r[i]) / v.size();
  int ecc_cross = 0;
  for (size_t i = 0; i < v.size(); ++i) ecc_cross += (lp[i] >= mean) != (lp[(i + 1) % v.size()] >= mean);
  EXPECT_EQ(ecc_cross, 2);
}

TEST(GearOptics, GroundGearRaisesTheAmplitudeForTheSameGeometry) {
  // Same gear, same gap, same run-out; only the ground facet differs. The
  // beam meets the surface normal at 90° - 60° - alpha: 30° unmodified, 27°
  // ground (alpha 3°). R = 0.4 cos i + 0.6 exp(-i^2 / (2 * 15°^2)):
  // R(30°) = 0.346 + 0.081 = 0.427, R(27°) = 0.356 + 0.119 = 0.475: the
  // amplitude rises by 0.475 / 0.427 = 1.11.
  OpticsParams a = modified();
  a.flat_frac = 0;
  OpticsParams u = a;
  u.ground_alpha_deg = 0;
  EXPECT_NEAR(GearOptics::reflectance(u), 0.427, 0.002);
  EXPECT_NEAR(GearOptics::reflectance(a), 0.475, 0.002);
  const double pa = pp(one_turn(a, 1200)), pu = pp(one_turn(u, 1200));
  std::printf("pk-pk ground (alpha 3) %.2f, unmodified %.2f counts\n", pa, pu);
  EXPECT_GT(pa, pu * 1.08);
  EXPECT_NEAR(pa / pu, 0.475 / 0.427, 0.02);  // dark_v adds a constant, cancels in pk-pk
  // alpha 4° raises it further: R(26°) = 0.493.
  OpticsParams b = a;
  b.ground_alpha_deg = 4;
  EXPECT_GT(pp(one_turn(b, 1200)), pa);
}

TEST(GearOptics, UnmodifiedGearHasFlatElongatedExtrema) {
  // Paper §4.1/§5: unmodified gears have flat regions: elongated max/min.
  // Share of the turn within 10 % of the pk-pk of the maximum. Run-out alone
  // (teeth removed): beam amplitude a = 0.05 / sin 60° / 0.8 = 0.0722, I =
  // 1 / (1 - a c)^2: Imax = 1.1617, Imin = 0.8699, the 10 % line 1.1325 is
  // reached at 1 - a c = 0.9397, c = 0.835: +-33.4° = 18.6 % of the turn.
  // With the moulding flats (flat where |cos| > 0.65, c = cos / 0.65):
  // cos > 0.835 * 0.65 = 0.543, +-57.1° = 31.7 %.
  OpticsParams m = modified(), u = unmodified();
  m.tooth_depth_mm = u.tooth_depth_mm = 0;
  auto share_top = [](const std::vector<double>& v) {
    const double mx = *std::max_element(v.begin(), v.end());
    const double lim = mx - 0.1 * pp(v);
    return double(std::count_if(v.begin(), v.end(), [&](double x) { return x >= lim; })) / v.size();
  };
  const double sm = share_top(one_turn(m, 3600)), su = share_top(one_turn(u, 3600));
  std::printf("share of the turn near the max: modified %.3f, unmodified %.3f\n", sm, su);
  EXPECT_NEAR(sm, 0.186, 0.005);
  EXPECT_NEAR(su, 0.317, 0.005);
}

TEST(GearOptics, SidewaysDisplacementEventsChangeThePeakAmplitude) {
  // Paper §3.1: sideways wheel displacement changes the peaks' amplitude.
  // An axial shift s moves the surface along the 60° beam by s cos 60° =
  // s / 2; 0.1 mm -> 0.05 mm of 0.8: the level drops (or rises) by up to
  // (0.8 / 0.85)^2 = 0.886, ~11 counts on a 100-count max. Events here: 0.05
  // per turn, 2..8 turns long, over 400 turns: ~20 events, ~100 turns inside.
  OpticsParams p = modified();
  p.disp_rate_per_turn = 0.05;
  GearOptics g;
  g.init(p, 3, 0, 1);
  const int P = 120;
  std::vector<double> turn_max;
  int events = 0, turns_in_event = 0;
  bool prev_in = false;
  for (int turn = 0; turn < 400; ++turn) {
    double mx = 0;
    bool any = false;
    for (int i = 0; i < P; ++i) {
      const double k = turn * P + i;
      mx = std::max(mx, g.volts(2 * kPi * k / P, kExpo, k / P));
      const bool in = g.displacement_mm() != 0;
      events += in && !prev_in;
      prev_in = in;
      any |= in;
    }
    turns_in_event += any;
    turn_max.push_back(mx / p.adc_vref_v * 256);
  }
  const double lo = *std::min_element(turn_max.begin(), turn_max.end());
  const double hi = *std::max_element(turn_max.begin(), turn_max.end());
  std::printf("displacement: %d events, %d turns touched, per-turn max %.1f..%.1f counts\n", events,
              turns_in_event, lo, hi);
  EXPECT_GE(events, 8);   // Poisson mean 400 / (20 + 5 mean length) ~ 16
  EXPECT_LE(events, 35);
  EXPECT_GT(hi - lo, 3.0);  // the peak amplitude moves by several counts
  // Without events every turn's max is the same (noise-free, same angles).
  p.disp_rate_per_turn = 0;
  g.init(p, 3, 0, 1);
  double a = -1, b = 1e9;
  for (int k = 0; k < 40 * P; ++k) {
    const double c = g.volts(2 * kPi * k / P, kExpo, double(k) / P) / p.adc_vref_v * 256;
    if (k % P == 0 && k) a = std::max(a, c), b = std::min(b, c);
  }
  EXPECT_LT(a - b, 1e-6);
}

TEST(GearOptics, DeterministicPerSeedRobotAndWheel) {
  // The per-tooth irregularities (20 % relief, 4 % of a pitch) come from
  // (seed, robot, wheel): the same triple gives the same volts, another seed
  // another gear.
  const OpticsParams p = modified();
  auto run = [&](uint64_t seed, uint64_t robot, int wheel) {
    GearOptics g;
    g.init(p, seed, robot, wheel);
    std::vector<double> v;
    for (int k = 0; k < 600; ++k) v.push_back(g.volts(0.05 * k, kExpo, k / 120.0));
    return v;
  };
  EXPECT_EQ(run(5, 2, 0), run(5, 2, 0));
  EXPECT_NE(run(5, 2, 0), run(6, 2, 0));
  EXPECT_NE(run(5, 2, 0), run(5, 3, 0));
  EXPECT_NE(run(5, 2, 0), run(5, 2, 1));
  // A profile's gear_seed fixes the gear whatever the run's seed.
  OpticsParams q = p;
  q.gear_seed = 1234;
  GearOptics a, b;
  a.init(q, 5, 2, 0);
  b.init(q, 6, 2, 0);
  for (int k = 0; k < 600; ++k) ASSERT_EQ(a.volts(0.05 * k, kExpo, 0), b.volts(0.05 * k, kExpo, 0));
}

// ---------------------------------------------------------------------------
// Noise

std::vector<int> blocked_counts(bool main_board, uint64_t seed) {
  // A blocked wheel (paper Fig. 8): the gear stands still at one angle, the
  // motor is still driven (H-bridge residue each cycle), 2 s of samples.
  // Fig. 8a: only the motor board runs (no main board, so no IR messages);
  // Fig. 8b: both boards (second-board interference and IR communication).
  const OpticsParams p = modified();
  GearOptics g;
  g.init(p, seed, 0, 0);
  SensorNoise n;
  SensorNoise::Switches s;
  s.second_board = main_board;
  s.comm = main_board;
  n.init(physics_defaults().noise, s, seed, 0, 0);
  std::vector<int> c;
  for (int k = 0; k < 2381; ++k) {
    c.push_back(adc_convert(g.volts(0.7, kExpo, 0) + n.volts(k * kSampleS, true), p.adc_vref_v, 8));
  }
  return c;
}

TEST(SensorNoise, BlockedWheelSignalStaysBelowFifteenCounts) {
  // Paper §3.2, Fig. 8: a blocked wheel gives only noise, peak-to-peak below
  // 15 counts; (b) with the main board running (more noise) too. Budget:
  // white 9 mV + MCU 4 mV (sigma 9.8 mV = 0.76 count), H-bridge +-8 mV: over
  // 2381 samples ~+-3 sigma -> ~6 counts; with the second board (+8 mV
  // sigma: 12.7 mV) and the IR-communication spikes (2.1..4.3 counts on top
  // of the noise) ~10 counts (at most 13 over 100 seeds).
  for (uint64_t seed = 1; seed <= 5; ++seed) {
    const auto a = blocked_counts(false, seed), b = blocked_counts(true, seed);
    const int pa = *std::max_element(a.begin(), a.end()) - *std::min_element(a.begin(), a.end());
    const int pb = *std::max_element(b.begin(), b.end()) - *std::min_element(b.begin(), b.end());
    std::printf("seed %d blocked pk-pk: motor board %d, both boards %d counts\n", int(seed), pa, pb);
    EXPECT_LT(pa, 15);
    EXPECT_LT(pb, 15);
    EXPECT_GE(pb, pa);
    EXPECT_GE(pa, 4);  // it is noisy: not a flat line
  }
}

TEST(SensorNoise, HBridgeResidueOnlyWhenDriven) {
  NoiseParams p = physics_defaults().noise;
  SensorNoise::Switches s;
  s.white = s.mcu = s.comm = s.second_board = false;
  SensorNoise n;
  n.init(p, s, 1, 0, 0);
  double mx = 0;
  int nonzero = 0;
  for (int k = 0; k < 5000; ++k) {
    EXPECT_EQ(n.volts(k * kSampleS, false), 0.0);
    const double v = n.volts(k * kSampleS, true);
    mx = std::max(mx, std::fabs(v));
    nonzero += v != 0;
  }
  EXPECT_LE(mx, p.hbridge_v);
  EXPECT_GT(mx, 0.9 * p.hbridge_v);  // uniform in +-8 mV: 5000 draws reach 90 %
  EXPECT_GT(nonzero, 4990);
}

struct CommRun {
  uint64_t messages = 0;
  int spikes = 0;
  int outside = 0;  // nonzero noise outside a message (must be 0)
};

CommRun comm_run(double rate_hz, double seconds, uint64_t seed) {
  NoiseParams p = physics_defaults().noise;
  p.comm_rate_hz = rate_hz;
  SensorNoise::Switches s;
  s.white = s.mcu = s.hbridge = s.second_board = false;  // only the IR communication
  SensorNoise n;
  n.init(p, s, seed, 0, 0);
  CommRun r;
  const int samples = int(seconds / kSampleS);
  for (int k = 0; k < samples; ++k) {
    const double v = n.volts(k * kSampleS, true);
    if (v != 0) {
      ++r.spikes;
      if (!n.sending()) ++r.outside;
      // Spike magnitude in [0.5, 1] x 55 mV.
      EXPECT_GE(std::fabs(v), 0.5 * p.comm_spike_v - 1e-12);
      EXPECT_LE(std::fabs(v), p.comm_spike_v + 1e-12);
    }
  }
  r.messages = n.messages();
  return r;
}

TEST(SensorNoise, CommunicationSpikesOnlyDuringMessagesAtTheScheduledRate) {
  // Paper §2: the IR emitters switching (20 mA per gate) spike the signal.
  // Messages of 12 ms start on average every 1 / comm_rate_hz; a sample
  // during a message is hit with probability 0.25. 12 ms = 14.3 samples at
  // 840 µs: ~3.6 spikes per message. Over 200 s at 2 Hz: ~400 messages
  // (sigma ~20 for Poisson starts), ~1430 spikes; at 8 Hz four times that.
  const CommRun a = comm_run(2.0, 200.0, 11), b = comm_run(8.0, 200.0, 11);
  std::printf("comm 2 Hz: %d messages, %d spikes; 8 Hz: %d messages, %d spikes\n", int(a.messages), a.spikes,
              int(b.messages), b.spikes);
  EXPECT_EQ(a.outside, 0);
  EXPECT_EQ(b.outside, 0);
  EXPECT_NEAR(double(a.messages), 400, 80);
  EXPECT_NEAR(double(b.messages), 1600, 160);
  EXPECT_NEAR(double(a.spikes) / a.messages, 14.3 * 0.25, 0.6);
  EXPECT_NEAR(double(b.spikes) / a.spikes, 4.0, 0.6);
  // No messages scheduled: no spikes at all.
  const CommRun z = comm_run(0.0, 20.0, 11);
  EXPECT_EQ(z.spikes, 0);
  EXPECT_EQ(z.messages, 0u);
}

TEST(SensorNoise, DeterministicAndSwitchesDoNotShiftOtherDraws) {
  const NoiseParams p = physics_defaults().noise;
  auto run = [&](uint64_t seed, SensorNoise::Switches s) {
    SensorNoise n;
    n.init(p, s, seed, 4, 1);
    std::vector<double> v;
    for (int k = 0; k < 3000; ++k) v.push_back(n.volts(k * kSampleS, k % 3 != 0));
    return v;
  };
  SensorNoise::Switches all;
  EXPECT_EQ(run(9, all), run(9, all));
  EXPECT_NE(run(9, all), run(10, all));
  // White noise alone, with and without the communication: the white draws
  // are the same samples (separate streams), the difference is spikes only.
  SensorNoise::Switches w;
  w.hbridge = w.mcu = w.comm = w.second_board = false;
  SensorNoise::Switches wc = w;
  wc.comm = true;
  const auto x = run(9, w), y = run(9, wc);
  int differ = 0;
  for (size_t i = 0; i < x.size(); ++i) {
    const double d = std::fabs(y[i] - x[i]);
    if (d > 1e-12) {
      ++differ;
      EXPECT_GE(d, 0.5 * p.comm_spike_v - 1e-9);
    }
  }
  EXPECT_GT(differ, 0);
  EXPECT_LT(differ, 300);  // 2.5 s at 4 msg/s x 3.6 spikes: ~36
}

}  // namespace
}  // namespace sim
}  // namespace glint
