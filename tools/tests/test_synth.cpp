// Physics tests of the synthesiser (tests/support/synth.*).
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <numeric>

#include "synth.hpp"

using namespace glint::test;

#ifndef GOLDEN_MIXED_FNV
#define GOLDEN_MIXED_FNV 5496081984227531672ull
#endif

namespace {

constexpr double kPi = 3.14159265358979323846;

std::vector<double> rev_durations(const SynthTrace& tr) {
  std::vector<double> d;
  for (size_t i = 1; i < tr.truth.rev_pos.size(); ++i) d.push_back(tr.truth.rev_pos[i] - tr.truth.rev_pos[i - 1]);
  return d;
}

double mean(const std::vector<double>& v) { return v.empty() ? 0 : std::accumulate(v.begin(), v.end(), 0.0) / v.size(); }

// Dominant period of the signal itself (autocorrelation peak over [lo, hi] lags).
double signal_period(const SynthTrace& tr, uint64_t s0, uint64_t s1, int lo, int hi) {
  std::vector<double> x(tr.adc.begin() + s0, tr.adc.begin() + s1);
  const double m = mean(x);
  for (double& v : x) v -= m;
  double best = -1e300;
  int best_lag = lo;
  for (int lag = lo; lag <= hi; ++lag) {
    double acc = 0;
    for (size_t i = 0; i + lag < x.size(); ++i) acc += x[i] * x[i + lag];
    acc /= static_cast<double>(x.size() - lag);
    if (acc > best) {
      best = acc;
      best_lag = lag;
    }
  }
  return best_lag;
}

}  // namespace

TEST(Synth, AllPresetsGenerate) {
  for (const auto& name : preset_names()) {
    const SynthTrace tr = generate(preset(name), 7, 30.0);
    ASSERT_EQ(tr.size(), static_cast<uint64_t>(std::llround(30.0 * 250000.0 / 210.0))) << name;
    ASSERT_EQ(tr.driven.size(), tr.size());
    EXPECT_GT(tr.revolutions(), 100u) << name;
    for (uint16_t v : tr.adc) ASSERT_LE(v, 255) << name;
  }
  EXPECT_THROW(preset("no_such_preset"), std::invalid_argument);
}

TEST(Synth, SeedDeterminism) {
  const SynthParams p = preset("mixed");
  const SynthTrace a = generate(p, 42, 60), b = generate(p, 42, 60), c = generate(p, 43, 60);
  EXPECT_EQ(a.adc, b.adc);
  EXPECT_EQ(a.driven, b.driven);
  EXPECT_EQ(a.truth.rev_pos, b.truth.rev_pos);
  EXPECT_NE(a.adc, c.adc);
  // a short trace is a prefix of a long one with the same seed, for every preset
  for (const auto& name : preset_names()) {
    const SynthTrace s = generate(preset(name), 5, 100), l = generate(preset(name), 5, 250);
    EXPECT_TRUE(std::equal(s.adc.begin(), s.adc.end(), l.adc.begin())) << name;
    EXPECT_TRUE(std::equal(s.driven.begin(), s.driven.end(), l.driven.begin())) << name;
    EXPECT_TRUE(std::equal(s.truth.rev_pos.begin(), s.truth.rev_pos.end(), l.truth.rev_pos.begin())) << name;
  }
}

TEST(Synth, GoldenBytes) {
  // Cross-compiler determinism guard: std::mt19937_64 output is fixed by the standard and
  // all transforms are our own; a change here means traces changed for everybody.
  const SynthTrace tr = generate(preset("mixed"), 1, 5.0);
  uint64_t h = 1469598103934665603ull;  // FNV-1a over the ADC bytes
  for (uint16_t v : tr.adc) {
    h = (h ^ (v & 0xFF)) * 1099511628211ull;
    h = (h ^ (v >> 8)) * 1099511628211ull;
  }
  RecordProperty("fnv", std::to_string(h));
  std::printf("golden fnv=%llu first=%u,%u,%u\n", static_cast<unsigned long long>(h), tr.adc[0], tr.adc[1], tr.adc[2]);
  // value recorded from g++ 12 / glibc; update deliberately when the model changes
  EXPECT_EQ(h, GOLDEN_MIXED_FNV);
}

TEST(Synth, SamplesPerTurnMatchesP) {
  for (double P : {70.0, 90.0, 130.0, 160.0, 170.0}) {
    SynthParams p = preset("clean");
    p.period = P;
    const SynthTrace tr = generate(p, 3, 60);
    const auto d = rev_durations(tr);
    EXPECT_NEAR(mean(d), P, 0.01 * P) << P;
    // no single revolution far from P (jitter 0.3 %, friction ripple averages over a turn)
    for (double x : d) ASSERT_NEAR(x, P, 0.05 * P);
    // the SIGNAL repeats every P samples, not only the truth
    EXPECT_NEAR(signal_period(tr, 0, 20000, 50, 220), P, 0.02 * P + 1) << P;
  }
}

TEST(Synth, RevolutionTruthMatchesIntegratedAngle) {
  const SynthTrace tr = generate(preset("mixed"), 11, 120);
  const auto& rp = tr.truth.rev_pos;
  ASSERT_GT(rp.size(), 500u);
  double k = std::floor(tr.theta[0]) + 1;
  for (double x : rp) {
    const uint64_t i = static_cast<uint64_t>(std::floor(x));
    ASSERT_LT(i + 1, tr.size());
    ASSERT_LT(tr.theta[i], k);
    ASSERT_GE(tr.theta[i + 1], k);
    const double interp = tr.theta[i] + (tr.theta[i + 1] - tr.theta[i]) * (x - i);
    ASSERT_NEAR(interp, k, 1e-9);
    k += 1;
  }
  EXPECT_EQ(static_cast<double>(rp.size()), std::floor(tr.theta.back()) - std::floor(tr.theta[0]));
  // per-sample period is consistent with the angle increments
  for (uint64_t i = 1; i < tr.size(); ++i) {
    const double dth = tr.theta[i] - tr.theta[i - 1];
    if (std::isinf(tr.period[i])) {
      ASSERT_EQ(dth, 0.0);
    } else {
      ASSERT_NEAR(dth * tr.period[i], 1.0, 1e-6);
    }
  }
  // tooth truth: exactly teeth crossings per revolution
  EXPECT_NEAR(static_cast<double>(tr.truth.tooth_pos.size()), 12.0 * (tr.theta.back() - tr.theta[0]), 12.0);
  // distance
  EXPECT_NEAR(tr.truth.distance_mm, (tr.theta.back() - tr.theta[0]) * kPi * 11.5, 1e-9);
  EXPECT_NEAR(tr.distance_mm(0, 1000) + tr.distance_mm(1000, tr.size() - 1), tr.truth.distance_mm, 1e-6);
}

TEST(Synth, SpeedResponseTimeConstant) {
  SynthParams p = preset("clean");
  p.speed_jitter = 0;
  p.friction_ripple = 0;
  p.speed_schedule = {{5.0, 90.0}};
  const SynthTrace tr = generate(p, 1, 8);
  const uint64_t s = static_cast<uint64_t>(std::llround(5.0 * p.sample_rate));
  const double tau_samples = 0.030 * p.sample_rate;  // 35.7
  const double w0 = 1 / 130.0, w1 = 1 / 90.0;
  const double w = 1.0 / tr.period[s + static_cast<uint64_t>(std::llround(tau_samples)) + 1];
  EXPECT_NEAR((w - w0) / (w1 - w0), 1 - std::exp(-1.0), 0.03);
  EXPECT_NEAR(tr.period[s + 1000], 90.0, 0.1);
}

TEST(Synth, DefaultLevelsLikeTable2) {
  const SynthTrace tr = generate(preset("clean"), 2, 30);
  const Levels L = measure_levels(tr, 0, tr.size());
  ASSERT_GT(L.revolutions, 200);
  // paper Table 2: max 75-177, min 44-138, peak-to-peak 21-44 counts
  EXPECT_GE(L.max, 75);
  EXPECT_LE(L.max, 177);
  EXPECT_GE(L.min, 44);
  EXPECT_LE(L.min, 138);
  EXPECT_GE(L.pkpk, 21);
  EXPECT_LE(L.pkpk, 44);
  // eccentric 30 + tooth 6 + a little noise
  EXPECT_NEAR(L.pkpk, 36 + 4, 5);
  EXPECT_NEAR(0.5 * (L.max + L.min), 90, 3);
}

TEST(Synth, WeakAmplitude) {
  const SynthTrace tr = generate(preset("weak"), 2, 30);
  const Levels L = measure_levels(tr, 0, tr.size());
  EXPECT_NEAR(L.pkpk, 20 + 5 + 4, 4);
}

TEST(Synth, BlockedWheelIsFrozenAndQuiet) {
  const SynthTrace tr = generate(preset("blocked"), 5, 120);
  ASSERT_GE(tr.truth.stalls.size(), 5u);
  for (const Interval& iv : tr.truth.stalls) {
    ASSERT_LT(iv.start, iv.end);
    const auto mm = std::minmax_element(tr.adc.begin() + iv.start, tr.adc.begin() + iv.end);
    EXPECT_LT(*mm.second - *mm.first, 15) << "stall at " << iv.start;  // paper §3.2
    for (uint64_t i = iv.start + 1; i < iv.end; ++i) {
      ASSERT_EQ(tr.theta[i], tr.theta[iv.start]);
      ASSERT_EQ(tr.driven[i], 1);
    }
    EXPECT_TRUE(std::isinf(tr.period[iv.start + 1]));
    // no revolution completes inside a stall; the wheel turns again afterwards
    for (double x : tr.truth.rev_pos) ASSERT_FALSE(x > iv.start + 1 && x < iv.end - 1);
    if (iv.end + 2000 < tr.size()) {
      EXPECT_GT(tr.theta[iv.end + 2000] - tr.theta[iv.end], 10.0);
    }
  }
  EXPECT_TRUE(tr.truth.not_driven.empty());
}

TEST(Synth, BlockedUnderMixedNoiseStillLowPkPkWithoutOutliers) {
  const SynthTrace tr = generate(preset("mixed"), 9, 600);
  ASSERT_GE(tr.truth.stalls.size(), 3u);
  for (const Interval& iv : tr.truth.stalls) {
    // spikes and bursts are there (honest), but outside bursts and the 1 % extremes
    // (spikes: 0.4 % of samples) the frozen signal stays within 15 counts
    std::vector<uint16_t> x;
    for (uint64_t i = iv.start; i < iv.end; ++i) {
      bool in_burst = false;
      for (const Interval& b : tr.truth.bursts) in_burst = in_burst || (i >= b.start && i < b.end);
      if (!in_burst) x.push_back(tr.adc[i]);
    }
    std::sort(x.begin(), x.end());
    const size_t q = x.size() / 100;
    EXPECT_LT(x[x.size() - 1 - q] - x[q], 15);
  }
}

TEST(Synth, NotDrivenCoastsToRest) {
  const SynthTrace tr = generate(preset("not_driven"), 4, 120);
  ASSERT_GE(tr.truth.not_driven.size(), 5u);
  EXPECT_TRUE(tr.truth.stalls.empty());
  for (const Interval& iv : tr.truth.not_driven) {
    for (uint64_t i = iv.start; i < iv.end; ++i) ASSERT_EQ(tr.driven[i], 0);
    if (iv.start > 0) {
      EXPECT_EQ(tr.driven[iv.start - 1], 1);
    }
    // coasting distance ~ omega * tau_stop: 1/130 turn/sample * 59.5 samples = 0.46 turn
    const double coast = tr.theta[iv.end - 1] - tr.theta[iv.start];
    EXPECT_GT(coast, 0.3);
    EXPECT_LT(coast, 0.7);
    if (iv.end - iv.start > 1200) {
      EXPECT_TRUE(std::isinf(tr.period[iv.start + 1100]));
    }
  }
}

TEST(Synth, SpikeRateMatches) {
  const SynthParams p = preset("spikes");
  const SynthTrace tr = generate(p, 8, 60);
  const double n = static_cast<double>(tr.size());
  const double expected = 0.01 * n, sigma = std::sqrt(n * 0.01 * 0.99);
  EXPECT_NEAR(static_cast<double>(tr.truth.spikes), expected, 4 * sigma);
  // and they are in the signal: isolated jumps > 10 counts from the neighbours' mean
  uint64_t seen = 0;
  auto isolated = [](const SynthTrace& t, uint64_t i) {
    const int a = t.adc[i] - t.adc[i - 1], b = t.adc[i] - t.adc[i + 1];
    return (a > 10 && b > 10) || (a < -10 && b < -10);
  };
  for (uint64_t i = 1; i + 1 < tr.size(); ++i) seen += isolated(tr, i);
  EXPECT_NEAR(static_cast<double>(seen), static_cast<double>(tr.truth.spikes), 0.08 * tr.truth.spikes);
  // clean has none
  const SynthTrace c = generate(preset("clean"), 8, 60);
  uint64_t seen_clean = 0;
  for (uint64_t i = 1; i + 1 < c.size(); ++i) seen_clean += isolated(c, i);
  EXPECT_EQ(seen_clean, 0u);
}

TEST(Synth, BurstsLengthAndAmplitude) {
  const SynthTrace tr = generate(preset("bursts"), 3, 60);
  ASSERT_GT(tr.truth.bursts.size(), 60u);  // ~1/s Poisson + 0.3 * 4/s schedule
  EXPECT_LT(tr.truth.bursts.size(), 200u);
  for (const Interval& b : tr.truth.bursts) {
    ASSERT_GE(b.end - b.start, 3u);
    ASSERT_LE(b.end - b.start, 20u);
  }
}

TEST(Synth, LoadStepSlowsBy35PercentAndPersists) {
  SynthParams p = preset("load_step");
  p.load_dwell_max_s = 0;  // one step at 4 s that persists
  const SynthTrace tr = generate(p, 6, 20);
  std::vector<double> before, after;
  for (size_t i = 1; i < tr.truth.rev_pos.size(); ++i) {
    const double t = tr.truth.rev_pos[i] / p.sample_rate, d = tr.truth.rev_pos[i] - tr.truth.rev_pos[i - 1];
    if (t < 3.9) before.push_back(d);
    if (t > 5) after.push_back(d);
  }
  EXPECT_NEAR(mean(before), 130, 1.5);
  EXPECT_NEAR(mean(after), 130 / 0.65, 2.5);
}

TEST(Synth, SpeedStepsVisitCalibratedSpeeds) {
  const SynthTrace tr = generate(preset("speed_steps"), 10, 120);
  const std::vector<double> set = {90, 98, 106, 114, 122, 130, 138, 146, 154, 160};
  const auto d = rev_durations(tr);
  int near = 0;
  std::vector<int> hits(set.size(), 0);
  for (double x : d) {
    for (size_t k = 0; k < set.size(); ++k)
      if (std::fabs(x - set[k]) < 0.03 * set[k]) {
        ++near;
        ++hits[k];
        break;
      }
  }
  EXPECT_GT(near, static_cast<int>(0.9 * d.size()));
  EXPECT_GE(std::count_if(hits.begin(), hits.end(), [](int h) { return h > 0; }), 6);
}

TEST(Synth, WarmingSpeedsUp) {
  const SynthTrace tr = generate(preset("warming"), 12, 180);
  const auto& rp = tr.truth.rev_pos;
  std::vector<double> first, last;
  for (size_t i = 1; i < rp.size(); ++i) {
    const double t = rp[i] / 1190.476;
    if (t < 5) first.push_back(rp[i] - rp[i - 1]);
    if (t > 170) last.push_back(rp[i] - rp[i - 1]);
  }
  const double expect_last = 130.0 / (1 + 0.15 * (1 - std::exp(-175.0 / 50.0)));
  EXPECT_NEAR(mean(first), 130.0 / (1 + 0.15 * (1 - std::exp(-2.5 / 50.0))), 1.5);
  EXPECT_NEAR(mean(last), expect_last, 1.5);
  EXPECT_LT(mean(last), 0.9 * mean(first));  // 10-20 % faster
}

TEST(Synth, HighOffsetClips) {
  const SynthTrace tr = generate(preset("high_offset"), 1, 10);
  const auto mx = *std::max_element(tr.adc.begin(), tr.adc.end());
  EXPECT_EQ(mx, 255);
  const auto clipped = std::count(tr.adc.begin(), tr.adc.end(), 255);
  EXPECT_GT(clipped, static_cast<long>(tr.size() / 100));
}

TEST(Synth, TenBitScalesLevels) {
  SynthParams p = preset("clean");
  p.adc_bits = 10;
  const SynthTrace tr = generate(p, 2, 20);
  const Levels L = measure_levels(tr, 0, tr.size());
  EXPECT_NEAR(0.5 * (L.max + L.min), 4 * 90, 12);
  EXPECT_NEAR(L.pkpk, 4 * 40, 20);
  SynthParams h = preset("high_offset");
  h.adc_bits = 10;
  const SynthTrace th = generate(h, 2, 5);
  EXPECT_EQ(*std::max_element(th.adc.begin(), th.adc.end()), 1023);
}

TEST(Synth, StrongTeeth) {
  const SynthTrace tr = generate(preset("strong_teeth"), 2, 20);
  const Levels L = measure_levels(tr, 0, tr.size());
  EXPECT_GT(L.pkpk, 55);
  // tooth-rate autocorrelation is strong: lag P/12 (~10.8) comparable to lag P
  EXPECT_NEAR(signal_period(tr, 0, 20000, 5, 16), 130.0 / 12, 1.5);
}

TEST(Synth, FlatMinimaFraction) {
  SynthParams p = preset("flat_minima");
  p.noise_sigma = 0;
  p.tooth_pkpk = 0;
  p.speed_jitter = 0;
  p.friction_ripple = 0;
  const SynthTrace tr = generate(p, 3, 20);
  const auto mn = *std::min_element(tr.adc.begin(), tr.adc.end());
  const auto at_min = std::count(tr.adc.begin(), tr.adc.end(), mn);
  const double f = static_cast<double>(at_min) / tr.size();
  EXPECT_GT(f, 0.33);
  EXPECT_LT(f, 0.45);
}

TEST(Synth, DipsReduceAmplitude) {
  const SynthTrace tr = generate(preset("dips"), 4, 180);
  ASSERT_GE(tr.truth.dips.size(), 8u);
  // per-revolution pk-pk
  const auto& rp = tr.truth.rev_pos;
  std::vector<double> inside_min, outside;
  for (const Interval& d : tr.truth.dips) {
    double m = 1e9;
    for (size_t r = 1; r < rp.size(); ++r) {
      const uint64_t a = static_cast<uint64_t>(std::ceil(rp[r - 1])), b = static_cast<uint64_t>(std::ceil(rp[r]));
      if (a < d.start || b > d.end) continue;
      const auto mm = std::minmax_element(tr.adc.begin() + a, tr.adc.begin() + b);
      m = std::min(m, static_cast<double>(*mm.second - *mm.first));
    }
    if (m < 1e9) inside_min.push_back(m);
  }
  const Levels L = measure_levels(tr, 0, tr.truth.dips.front().start);
  ASSERT_GE(inside_min.size(), 5u);
  for (double m : inside_min) EXPECT_LT(m, 0.85 * L.pkpk);
}

TEST(Synth, OffsetDrift) {
  const SynthTrace tr = generate(preset("offset_drift"), 4, 61);
  const Levels a = measure_levels(tr, 0, 6000), b = measure_levels(tr, tr.size() - 6000, tr.size());
  EXPECT_NEAR(0.5 * (b.max + b.min) - 0.5 * (a.max + a.min), 30 * (61 - 5.0) / 60, 3);
}

TEST(Synth, SetParamAndValues) {
  SynthParams p;
  EXPECT_TRUE(set_param(p, "noise_sigma", 2.5));
  EXPECT_EQ(p.noise_sigma, 2.5);
  EXPECT_TRUE(set_param(p, "ecc_shape", 2));
  EXPECT_EQ(p.ecc_shape, EccShape::FlatMinima);
  EXPECT_TRUE(set_param(p, "speed_steps", 1));
  EXPECT_TRUE(p.speed_steps);
  EXPECT_FALSE(set_param(p, "nope", 1));
  bool found = false;
  for (const auto& kv : param_values(p))
    if (kv.first == "noise_sigma") found = kv.second == 2.5;
  EXPECT_TRUE(found);
}
