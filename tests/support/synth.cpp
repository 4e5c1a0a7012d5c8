// glint test support: the signal synthesiser. See synth.hpp for the model.
#include "synth.hpp"

#include "glint/sim/rng.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <random>
#include <stdexcept>

namespace glint {
namespace test {

namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr double kTwoPi = 2.0 * kPi;

using glint::sim::splitmix64;

// Random stream: std::mt19937_64 (its output sequence is fixed by the standard)
// with the simulator's variates (sim/rng.hpp), so values are identical across
// standard libraries.
class Rng : public glint::sim::Variates<Rng> {
 public:
  Rng(uint64_t seed, uint64_t stream) : g_(splitmix64(seed ^ splitmix64(stream * 0x2545F4914F6CDD1Dull))) {}
  uint64_t next() { return g_(); }
  /// Integer uniform in [a, b] (inclusive); tiny modulo bias is irrelevant here.
  int uniform_int(int a, int b) { return a + static_cast<int>(g_() % static_cast<uint64_t>(b - a + 1)); }

 private:
  std::mt19937_64 g_;
};

enum Stream : uint64_t {
  kStreamGear = 1,
  kStreamJitter,
  kStreamSpeedSteps,
  kStreamLoad,
  kStreamInterruptions,
  kStreamDips,
  kStreamNoise,
  kStreamSpikes,
  kStreamBursts,
};

double frac(double x) { return x - std::floor(x); }

// Triangle ("ping-pong") bounded drift: x grows linearly, reflects at +-span.
double pingpong(double x, double span) {
  if (span <= 0) return x;
  const double m = std::fmod(std::fabs(x), 2.0 * span);
  const double v = m <= span ? m : 2.0 * span - m;
  return x < 0 ? -v : v;
}

// Eccentric shape as a normalised lookup table (pk-pk 1, centred on 0).
class ShapeTable {
 public:
  static constexpr int kN = 8192;
  explicit ShapeTable(const SynthParams& p) : t_(kN + 1) {
    double lo = 1e300, hi = -1e300;
    for (int i = 0; i < kN; ++i) {
      const double u = static_cast<double>(i) / kN;
      double r;
      switch (p.ecc_shape) {
        case EccShape::FlatMinima: {
          const double f = std::clamp(p.flat_fraction, 0.0, 0.9);
          r = u < f ? 0.0 : 0.5 - 0.5 * std::cos(kTwoPi * (u - f) / (1.0 - f));
          break;  // harmonics are not applied: they would un-flatten the minimum
        }
        case EccShape::Skewed: {
          const double sk = std::clamp(p.ecc_skew, -0.9, 0.9);
          const double w = u + sk * std::sin(kTwoPi * u) / kTwoPi;  // monotone warp
          r = -std::cos(kTwoPi * w) + harmonics(p, u);
          break;
        }
        case EccShape::Cosine:
        default:
          r = -std::cos(kTwoPi * u) + harmonics(p, u);
          break;
      }
      t_[i] = r;
      lo = std::min(lo, r);
      hi = std::max(hi, r);
    }
    const double mid = 0.5 * (lo + hi), span = hi - lo;
    for (int i = 0; i < kN; ++i) t_[i] = span > 0 ? (t_[i] - mid) / span : 0.0;
    t_[kN] = t_[0];
  }
  double operator()(double u) const {  // u in [0,1)
    const double x = u * kN;
    int i = static_cast<int>(x);
    if (i >= kN) i = kN - 1;
    const double f = x - i;
    return t_[i] + (t_[i + 1] - t_[i]) * f;
  }

 private:
  static double harmonics(const SynthParams& p, double u) {
    return p.ecc_h2 * std::cos(2.0 * kTwoPi * u + p.ecc_h2_phase) + p.ecc_h3 * std::cos(3.0 * kTwoPi * u + p.ecc_h3_phase);
  }
  std::vector<double> t_;
};

// Rounded triangle, pk-pk 1, minimum at phase 0, maximum at phase 0.5.
double tooth_wave(double phase, double rounding) {
  const double f = frac(phase);
  const double tri = 1.0 - 4.0 * std::fabs(f - 0.5);  // -1 at 0, +1 at 0.5
  const double c = -std::cos(kTwoPi * f);
  return 0.5 * ((1.0 - rounding) * tri + rounding * c);
}

struct Step {  // piecewise-constant schedule entry
  uint64_t sample;
  double value;
};

struct DipSpec {
  uint64_t start;
  double turns;
  double amp;
  bool flatten;
};

struct BurstSpec {
  uint64_t start;
  int len;
  double amp;
};

uint64_t to_sample(double t_s, double fs) {
  if (t_s <= 0) return 0;
  return static_cast<uint64_t>(std::llround(t_s * fs));
}

// Runs of samples where pred(i) holds.
template <typename Pred>
std::vector<Interval> runs(uint64_t n, Pred pred) {
  std::vector<Interval> out;
  uint64_t i = 0;
  while (i < n) {
    if (!pred(i)) {
      ++i;
      continue;
    }
    uint64_t j = i;
    while (j < n && pred(j)) ++j;
    out.push_back({i, j});
    i = j;
  }
  return out;
}

}  // namespace

// ----------------------------------------------------------------------------
// presets

const std::vector<std::string>& preset_names() {
  static const std::vector<std::string> names = {
      "clean", "spikes", "weak", "flat_minima", "skewed", "offset_drift", "amp_drift", "load_step", "speed_steps",
      "warming", "blocked", "not_driven", "strong_teeth", "high_offset", "bursts", "dips", "mixed"};
  return names;
}

SynthParams preset(const std::string& name) {
  SynthParams p;  // "clean": offset 90, ecc pk-pk 30, tooth 6, noise 1.0, P = 130
  if (name == "clean") return p;
  if (name == "spikes") {  // single-sample spikes, +-(20..60) counts at 1 % of samples
    p.spike_prob = 0.01;
    p.spike_amp_min = 20;
    p.spike_amp_max = 60;
    return p;
  }
  if (name == "weak") {  // eccentric pk-pk 20 (paper §5: < 20 is unreliable)
    p.ecc_pkpk = 20;
    p.tooth_pkpk = 5;
    return p;
  }
  if (name == "flat_minima") {  // paper §4.1: extremely elongated Min peaks
    p.ecc_shape = EccShape::FlatMinima;
    p.flat_fraction = 0.35;
    return p;
  }
  if (name == "skewed") {
    p.ecc_shape = EccShape::Skewed;
    p.ecc_skew = 0.6;
    p.ecc_h2 = 0.15;
    return p;
  }
  if (name == "offset_drift") {  // +30 counts per minute (bounded to a 60-count swing)
    p.offset_drift_per_min = 30;
    p.offset_drift_span = 60;
    return p;
  }
  if (name == "amp_drift") {  // amplitude shrinks 20 %/min down to 50 %, then grows back
    p.amp_drift_per_min = -0.2;
    p.amp_drift_span = 0.5;
    return p;
  }
  if (name == "load_step") {  // pushing an object: speed -35 %, persists 6-15 s, then released
    p.load_factor = 0.65;
    p.load_first_s = 4.0;
    p.load_dwell_min_s = 6.0;
    p.load_dwell_max_s = 15.0;
    return p;
  }
  if (name == "speed_steps") {  // any sequence of the 10 calibrated speeds
    p.speed_steps = true;
    p.speed_dwell_min_s = 2.0;
    p.speed_dwell_max_s = 6.0;
    return p;
  }
  if (name == "warming") {  // +15 % speed, mostly within 2-3 minutes
    p.warm_gain = 0.15;
    p.warm_tau_s = 50.0;
    return p;
  }
  if (name == "blocked") {  // wheel blocked while driven, 0.5-2 s, about 6 per minute
    p.blocked_per_min = 6;
    p.blocked_min_s = 0.5;
    p.blocked_max_s = 2.0;
    return p;
  }
  if (name == "not_driven") {  // motor off 0.5-3 s, about 6 per minute
    p.not_driven_per_min = 6;
    p.not_driven_min_s = 0.5;
    p.not_driven_max_s = 3.0;
    return p;
  }
  if (name == "strong_teeth") {  // tooth component stronger than the eccentric one
    p.offset = 100;
    p.tooth_pkpk = 36;
    p.ecc_pkpk = 30;
    return p;
  }
  if (name == "high_offset") {  // near the top of the 8-bit range: maxima clip at 255
    p.offset = 240;
    return p;
  }
  if (name == "bursts") {  // 3-20-sample bursts, +-(10..80), Poisson 1/s + 4 Hz comm schedule
    p.bursts_per_s = 1.0;
    p.burst_schedule_period_s = 0.25;
    p.burst_schedule_prob = 0.3;
    return p;
  }
  if (name == "dips") {  // sideways displacement: 2-10 turns at 30-60 % amplitude, half also flatten maxima
    p.dips_per_min = 6;
    return p;
  }
  if (name == "mixed") {
    p.noise_sigma = 1.2;
    p.tooth_pkpk = 8;
    p.ecc_shape = EccShape::Skewed;
    p.ecc_skew = 0.3;
    p.spike_prob = 0.004;
    p.spike_amp_min = 15;
    p.spike_amp_max = 60;
    p.bursts_per_s = 0.3;
    p.burst_schedule_period_s = 0.5;
    p.burst_schedule_prob = 0.3;
    p.dips_per_min = 2;
    p.offset_drift_per_min = 10;
    p.offset_drift_span = 40;
    p.amp_drift_per_min = -0.05;
    p.amp_drift_span = 0.2;
    p.load_factor = 0.7;
    p.load_first_s = 20;
    p.load_dwell_min_s = 8;
    p.load_dwell_max_s = 20;
    p.speed_steps = true;
    p.speed_dwell_min_s = 4;
    p.speed_dwell_max_s = 12;
    p.warm_gain = 0.12;
    p.blocked_per_min = 1;
    p.not_driven_per_min = 1;
    return p;
  }
  throw std::invalid_argument("unknown synth preset '" + name + "'");
}

// ----------------------------------------------------------------------------
// parameters by name

namespace {
struct Field {
  const char* name;
  double SynthParams::*d;
  int SynthParams::*i;
  bool SynthParams::*b;
  bool is_shape;
};
const std::vector<Field>& fields() {
  using P = SynthParams;
  static const std::vector<Field> f = {
      {"sample_rate", &P::sample_rate, nullptr, nullptr, false},
      {"diameter_mm", &P::diameter_mm, nullptr, nullptr, false},
      {"teeth", nullptr, &P::teeth, nullptr, false},
      {"adc_bits", nullptr, &P::adc_bits, nullptr, false},
      {"period", &P::period, nullptr, nullptr, false},
      {"tau_speed_s", &P::tau_speed_s, nullptr, nullptr, false},
      {"tau_stop_s", &P::tau_stop_s, nullptr, nullptr, false},
      {"speed_jitter", &P::speed_jitter, nullptr, nullptr, false},
      {"speed_jitter_tau_s", &P::speed_jitter_tau_s, nullptr, nullptr, false},
      {"friction_ripple", &P::friction_ripple, nullptr, nullptr, false},
      {"speed_steps", nullptr, nullptr, &P::speed_steps, false},
      {"speed_dwell_min_s", &P::speed_dwell_min_s, nullptr, nullptr, false},
      {"speed_dwell_max_s", &P::speed_dwell_max_s, nullptr, nullptr, false},
      {"load_factor", &P::load_factor, nullptr, nullptr, false},
      {"load_first_s", &P::load_first_s, nullptr, nullptr, false},
      {"load_dwell_min_s", &P::load_dwell_min_s, nullptr, nullptr, false},
      {"load_dwell_max_s", &P::load_dwell_max_s, nullptr, nullptr, false},
      {"warm_gain", &P::warm_gain, nullptr, nullptr, false},
      {"warm_tau_s", &P::warm_tau_s, nullptr, nullptr, false},
      {"events_start_s", &P::events_start_s, nullptr, nullptr, false},
      {"interruption_gap_min_s", &P::interruption_gap_min_s, nullptr, nullptr, false},
      {"blocked_per_min", &P::blocked_per_min, nullptr, nullptr, false},
      {"blocked_min_s", &P::blocked_min_s, nullptr, nullptr, false},
      {"blocked_max_s", &P::blocked_max_s, nullptr, nullptr, false},
      {"not_driven_per_min", &P::not_driven_per_min, nullptr, nullptr, false},
      {"not_driven_min_s", &P::not_driven_min_s, nullptr, nullptr, false},
      {"not_driven_max_s", &P::not_driven_max_s, nullptr, nullptr, false},
      {"offset", &P::offset, nullptr, nullptr, false},
      {"ecc_pkpk", &P::ecc_pkpk, nullptr, nullptr, false},
      {"tooth_pkpk", &P::tooth_pkpk, nullptr, nullptr, false},
      {"ecc_shape", nullptr, nullptr, nullptr, true},
      {"ecc_skew", &P::ecc_skew, nullptr, nullptr, false},
      {"flat_fraction", &P::flat_fraction, nullptr, nullptr, false},
      {"ecc_h2", &P::ecc_h2, nullptr, nullptr, false},
      {"ecc_h2_phase", &P::ecc_h2_phase, nullptr, nullptr, false},
      {"ecc_h3", &P::ecc_h3, nullptr, nullptr, false},
      {"ecc_h3_phase", &P::ecc_h3_phase, nullptr, nullptr, false},
      {"ecc_phase", &P::ecc_phase, nullptr, nullptr, false},
      {"tooth_rounding", &P::tooth_rounding, nullptr, nullptr, false},
      {"tooth_jitter", &P::tooth_jitter, nullptr, nullptr, false},
      {"tooth_amp_var", &P::tooth_amp_var, nullptr, nullptr, false},
      {"offset_drift_per_min", &P::offset_drift_per_min, nullptr, nullptr, false},
      {"offset_drift_span", &P::offset_drift_span, nullptr, nullptr, false},
      {"amp_drift_per_min", &P::amp_drift_per_min, nullptr, nullptr, false},
      {"amp_drift_span", &P::amp_drift_span, nullptr, nullptr, false},
      {"dips_per_min", &P::dips_per_min, nullptr, nullptr, false},
      {"dip_turns_min", &P::dip_turns_min, nullptr, nullptr, false},
      {"dip_turns_max", &P::dip_turns_max, nullptr, nullptr, false},
      {"dip_amp_min", &P::dip_amp_min, nullptr, nullptr, false},
      {"dip_amp_max", &P::dip_amp_max, nullptr, nullptr, false},
      {"dip_flatten_prob", &P::dip_flatten_prob, nullptr, nullptr, false},
      {"dip_flatten_level", &P::dip_flatten_level, nullptr, nullptr, false},
      {"noise_sigma", &P::noise_sigma, nullptr, nullptr, false},
      {"spike_prob", &P::spike_prob, nullptr, nullptr, false},
      {"spike_amp_min", &P::spike_amp_min, nullptr, nullptr, false},
      {"spike_amp_max", &P::spike_amp_max, nullptr, nullptr, false},
      {"spike_positive", &P::spike_positive, nullptr, nullptr, false},
      {"bursts_per_s", &P::bursts_per_s, nullptr, nullptr, false},
      {"burst_schedule_period_s", &P::burst_schedule_period_s, nullptr, nullptr, false},
      {"burst_schedule_prob", &P::burst_schedule_prob, nullptr, nullptr, false},
      {"burst_schedule_jitter_s", &P::burst_schedule_jitter_s, nullptr, nullptr, false},
      {"burst_len_min", nullptr, &P::burst_len_min, nullptr, false},
      {"burst_len_max", nullptr, &P::burst_len_max, nullptr, false},
      {"burst_amp_min", &P::burst_amp_min, nullptr, nullptr, false},
      {"burst_amp_max", &P::burst_amp_max, nullptr, nullptr, false},
      {"burst_noise_sigma", &P::burst_noise_sigma, nullptr, nullptr, false},
  };
  return f;
}
}  // namespace

bool set_param(SynthParams& p, const std::string& name, double value) {
  for (const Field& f : fields()) {
    if (name != f.name) continue;
    if (f.d) p.*(f.d) = value;
    if (f.i) p.*(f.i) = static_cast<int>(std::lround(value));
    if (f.b) p.*(f.b) = value != 0.0;
    if (f.is_shape) {
      const long v = std::lround(value);
      if (v < 0 || v > 2) return false;
      p.ecc_shape = static_cast<EccShape>(v);
    }
    return true;
  }
  return false;
}

std::vector<std::pair<std::string, double>> param_values(const SynthParams& p) {
  std::vector<std::pair<std::string, double>> out;
  for (const Field& f : fields()) {
    double v = 0;
    if (f.d) v = p.*(f.d);
    if (f.i) v = p.*(f.i);
    if (f.b) v = (p.*(f.b)) ? 1.0 : 0.0;
    if (f.is_shape) v = static_cast<double>(static_cast<int>(p.ecc_shape));
    out.emplace_back(f.name, v);
  }
  return out;
}

// ----------------------------------------------------------------------------
// generator

SynthTrace generate(const SynthParams& p, uint64_t seed, double seconds) {
  const double n = std::max(0.0, std::floor(seconds * p.sample_rate + 0.5));
  return generate_samples(p, seed, static_cast<uint64_t>(n));
}

SynthTrace generate_samples(const SynthParams& p, uint64_t seed, uint64_t N) {
  if (!(p.sample_rate > 0) || !(p.period > 1) || p.teeth < 1 || (p.adc_bits != 8 && p.adc_bits != 10))
    throw std::invalid_argument("synth: bad sample_rate, period, teeth or adc_bits");
  const double fs = p.sample_rate;
  const double T = static_cast<double>(N) / fs;

  // ---------------- schedules, drawn up front (each from its own stream) -------
  // commanded period P(t)
  std::vector<Step> cmd = {{0, p.period}};
  if (!p.speed_schedule.empty()) {
    auto sched = p.speed_schedule;
    std::sort(sched.begin(), sched.end());
    for (const auto& e : sched) cmd.push_back({to_sample(e.first, fs), e.second});
  } else if (p.speed_steps && !p.speed_set.empty()) {
    Rng r(seed, kStreamSpeedSteps);
    double t = r.uniform(p.speed_dwell_min_s, p.speed_dwell_max_s);
    double cur = p.period;
    while (t < T) {
      double next = cur;
      for (int tries = 0; tries < 100 && next == cur; ++tries)
        next = p.speed_set[static_cast<size_t>(r.uniform_int(0, static_cast<int>(p.speed_set.size()) - 1))];
      cur = next;
      cmd.push_back({to_sample(t, fs), cur});
      t += r.uniform(p.speed_dwell_min_s, p.speed_dwell_max_s);
    }
  }
  for (const Step& s : cmd)
    if (!(s.value > 1)) throw std::invalid_argument("synth: commanded period must be > 1 sample");

  // load factor L(t)
  std::vector<Step> load = {{0, 1.0}};
  if (p.load_factor != 1.0) {
    Rng r(seed, kStreamLoad);
    double t = p.load_first_s;
    bool loaded = true;
    while (t < T) {
      load.push_back({to_sample(t, fs), loaded ? p.load_factor : 1.0});
      if (p.load_dwell_max_s <= 0) break;
      t += r.uniform(p.load_dwell_min_s, p.load_dwell_max_s);
      loaded = !loaded;
    }
  }

  // interruption state per sample: bit0 blocked, bit1 not driven
  std::vector<uint8_t> state(N, 0);
  auto mark = [&](double a_s, double b_s, uint8_t bit) {
    const uint64_t a = std::min<uint64_t>(to_sample(a_s, fs), N), b = std::min<uint64_t>(to_sample(b_s, fs), N);
    for (uint64_t i = a; i < b; ++i) state[i] |= bit;
  };
  {
    Rng r(seed, kStreamInterruptions);
    const double rate = p.blocked_per_min + p.not_driven_per_min;  // per minute
    if (rate > 0) {
      const double mean_gap = 60.0 / rate;
      double t = p.events_start_s + r.exponential(mean_gap);
      while (t < T) {
        const bool blocked = r.uniform() * rate < p.blocked_per_min;
        const double d = blocked ? r.uniform(p.blocked_min_s, p.blocked_max_s)
                                 : r.uniform(p.not_driven_min_s, p.not_driven_max_s);
        mark(t, t + d, blocked ? 1 : 2);
        t += d + p.interruption_gap_min_s + r.exponential(mean_gap);
      }
    }
    for (const TimeInterval& iv : p.blocked_intervals) mark(iv.start_s, iv.end_s, 1);
    for (const TimeInterval& iv : p.not_driven_intervals) mark(iv.start_s, iv.end_s, 2);
  }

  // sideways-displacement dips (start times; length in turns)
  std::vector<DipSpec> dips;
  if (p.dips_per_min > 0) {
    Rng r(seed, kStreamDips);
    double t = r.exponential(60.0 / p.dips_per_min);
    while (t < T) {
      DipSpec d;
      d.start = to_sample(t, fs);
      d.turns = r.uniform(p.dip_turns_min, p.dip_turns_max);
      d.flatten = r.uniform() < p.dip_flatten_prob;
      // amplitude drops unless the dip only flattens (then with probability 1/2)
      const bool amp = !d.flatten || r.uniform() < 0.5;
      d.amp = amp ? r.uniform(p.dip_amp_min, p.dip_amp_max) : 1.0;
      dips.push_back(d);
      t += r.exponential(60.0 / p.dips_per_min);
    }
  }

  // bursts: Poisson plus periodic communication schedule
  std::vector<BurstSpec> bursts;
  {
    // Poisson bursts and schedule slots draw from two streams, so that a longer
    // trace extends a shorter one (same seed: the shorter is a prefix).
    Rng rp(seed, kStreamBursts), rs(seed, kStreamBursts + 200);
    auto make = [&](Rng& r, double t) {
      BurstSpec b;
      b.start = to_sample(t, fs);
      b.len = r.uniform_int(std::max(1, p.burst_len_min), std::max(std::max(1, p.burst_len_min), p.burst_len_max));
      const double m = r.uniform(p.burst_amp_min, p.burst_amp_max);
      b.amp = r.uniform() < 0.5 ? -m : m;
      bursts.push_back(b);
    };
    if (p.bursts_per_s > 0) {
      double t = rp.exponential(1.0 / p.bursts_per_s);
      while (t < T) {
        make(rp, t);
        t += rp.exponential(1.0 / p.bursts_per_s);
      }
    }
    if (p.burst_schedule_period_s > 0) {
      for (double k = 1;; k += 1) {
        const double t = k * p.burst_schedule_period_s + rs.uniform(-1.0, 1.0) * p.burst_schedule_jitter_s;
        if (t >= T) break;
        if (rs.uniform() < p.burst_schedule_prob) make(rs, t);
      }
    }
    std::sort(bursts.begin(), bursts.end(), [](const BurstSpec& a, const BurstSpec& b) { return a.start < b.start; });
  }

  // gear irregularities and phases
  Rng gear(seed, kStreamGear);
  const double theta0 = gear.uniform();
  const double ecc_phase = p.ecc_phase >= 0 ? p.ecc_phase : gear.uniform();
  const double fric_phase = gear.uniform();
  const int teeth = p.teeth;
  std::vector<double> tj(teeth + 1), ta(teeth + 1);
  for (int k = 0; k < teeth; ++k) {
    tj[k] = p.tooth_jitter * gear.normal();
    ta[k] = std::max(0.2, 1.0 + p.tooth_amp_var * gear.normal());
  }
  tj[teeth] = tj[0];
  ta[teeth] = ta[0];
  const ShapeTable shape(p);

  Rng jit(seed, kStreamJitter), noise(seed, kStreamNoise), spk(seed, kStreamSpikes), brs(seed, kStreamBursts + 100);

  // ---------------- per-sample simulation --------------------------------------
  SynthTrace tr;
  tr.adc.resize(N);
  tr.driven.resize(N);
  tr.theta.resize(N);
  tr.period.resize(N);
  SynthTruth& tu = tr.truth;
  tu.sample_rate = fs;
  tu.samples = N;
  tu.diameter_mm = p.diameter_mm;
  tu.teeth = teeth;
  tu.adc_bits = p.adc_bits;
  tu.theta0 = theta0;
  tu.rev_pos.reserve(static_cast<size_t>(N / 60 + 2));
  tu.tooth_pos.reserve(static_cast<size_t>(N * teeth / 60 + 2));

  const double dt = 1.0 / fs;
  const double a_speed = 1.0 - std::exp(-dt / p.tau_speed_s);
  const double a_stop = 1.0 - std::exp(-dt / p.tau_stop_s);
  const double ou_a = p.speed_jitter_tau_s > 0 ? std::exp(-dt / p.speed_jitter_tau_s) : 0.0;
  const double ou_b = p.speed_jitter * std::sqrt(1.0 - ou_a * ou_a);
  const double scale = p.adc_bits == 10 ? 4.0 : 1.0;
  const double vmax = p.adc_bits == 10 ? 1023.0 : 255.0;
  constexpr double kRestOmega = 1e-4;  // static friction: below this (P > 10000) a coasting wheel stops

  size_t ci = 0, li = 0, di = 0, bi = 0;
  double theta = theta0;
  double ou = p.speed_jitter * jit.normal();
  auto warm = [&](double t) { return 1.0 + p.warm_gain * (1.0 - std::exp(-t / p.warm_tau_s)); };
  double omega = (state.empty() || !(state[0] & 3)) ? warm(0) / p.period : 0.0;

  // active dip
  bool dip_on = false;
  double dip_theta0 = 0, dip_turns = 0, dip_amp = 1;
  bool dip_flat = false;
  uint64_t dip_start = 0;
  // active bursts (overlapping bursts add)
  std::vector<std::pair<uint64_t, double>> active;  // (end sample, amplitude)

  for (uint64_t i = 0; i < N; ++i) {
    const double t = static_cast<double>(i) * dt;
    {
      const size_t ci0 = ci, li0 = li;
      while (ci + 1 < cmd.size() && cmd[ci + 1].sample <= i) ++ci;
      while (li + 1 < load.size() && load[li + 1].sample <= i) ++li;
      if (i == 0 || ci != ci0 || li != li0) tu.speed_changes.emplace_back(i, cmd[ci].value / load[li].value);
    }
    const bool blocked = state[i] & 1;
    const bool driven = !(state[i] & 2);

    tr.theta[i] = theta;
    tr.period[i] = omega > 0 ? static_cast<float>(1.0 / omega) : std::numeric_limits<float>::infinity();
    tr.driven[i] = driven ? 1 : 0;

    // --- dips (by angle) ---
    if (!dip_on && di < dips.size() && dips[di].start <= i) {
      dip_on = true;
      dip_theta0 = theta;
      dip_turns = dips[di].turns;
      dip_amp = dips[di].amp;
      dip_flat = dips[di].flatten;
      dip_start = i;
      ++di;
      while (di < dips.size() && dips[di].start <= i) ++di;  // overlapping starts are dropped
    }
    double env = 0;
    if (dip_on) {
      const double x = theta - dip_theta0;
      const double r = std::min(0.5, 0.5 * dip_turns);
      if (x >= dip_turns) {
        dip_on = false;
        tu.dips.push_back({dip_start, i});
      } else if (x < r) {
        env = 0.5 - 0.5 * std::cos(kPi * x / r);
      } else if (x > dip_turns - r) {
        env = 0.5 - 0.5 * std::cos(kPi * (dip_turns - x) / r);
      } else {
        env = 1;
      }
    }

    // --- optics ---
    const double ampf = 1.0 + pingpong(p.amp_drift_per_min * t / 60.0, p.amp_drift_span);
    const double off = p.offset + pingpong(p.offset_drift_per_min * t / 60.0, p.offset_drift_span);
    double s = shape(frac(theta + ecc_phase));
    if (dip_on && dip_flat) s = s + env * (std::min(s, p.dip_flatten_level) - s);
    const double ecc = p.ecc_pkpk * ampf * (1.0 - env * (1.0 - dip_amp)) * s;
    const double phi = teeth * theta;
    const double kf = std::floor(phi);
    const double f = phi - kf;
    const int k = static_cast<int>(static_cast<int64_t>(kf) % teeth);
    const double w = f * f * (3.0 - 2.0 * f);
    const double j = tj[k] + (tj[k + 1] - tj[k]) * w;
    const double a = ta[k] + (ta[k + 1] - ta[k]) * w;
    const double tooth = p.tooth_pkpk * ampf * a * tooth_wave(phi + j, p.tooth_rounding);
    double v = off + ecc + tooth + p.noise_sigma * noise.normal();

    // spikes: single samples
    if (p.spike_prob > 0) {
      const double u = spk.uniform();
      if (u < p.spike_prob) {
        const double m = spk.uniform(p.spike_amp_min, p.spike_amp_max);
        v += spk.uniform() < p.spike_positive ? m : -m;
        ++tu.spikes;
      }
    }
    // bursts
    while (bi < bursts.size() && bursts[bi].start <= i) {
      active.emplace_back(bursts[bi].start + static_cast<uint64_t>(bursts[bi].len), bursts[bi].amp);
      tu.bursts.push_back({bursts[bi].start, std::min<uint64_t>(N, bursts[bi].start + bursts[bi].len)});
      ++bi;
    }
    if (!active.empty()) {
      for (size_t q = 0; q < active.size();) {
        if (active[q].first <= i) {
          active[q] = active.back();
          active.pop_back();
        } else {
          v += active[q].second + p.burst_noise_sigma * brs.normal();
          ++q;
        }
      }
    }
    // ADC
    v = std::floor(v * scale + 0.5);
    tr.adc[i] = static_cast<uint16_t>(std::clamp(v, 0.0, vmax));

    // --- mechanics: advance to the next sample ---
    ou = ou_a * ou + ou_b * jit.normal();
    if (blocked) {
      omega = 0;
    } else if (driven) {
      const double target = warm(t) * load[li].value / cmd[ci].value * (1.0 + ou) *
                            (1.0 + p.friction_ripple * std::cos(kTwoPi * (theta + fric_phase)));
      omega += (target - omega) * a_speed;
    } else {
      omega -= omega * a_stop;
      if (omega < kRestOmega) omega = 0;
    }
    if (omega < 0) omega = 0;
    const double th1 = theta + omega;
    // crossings of integer turns and of tooth pitches between sample i and i+1
    if (omega > 0) {
      for (double kk = std::floor(theta) + 1; kk <= th1; kk += 1) tu.rev_pos.push_back(i + (kk - theta) / omega);
      const double p0 = theta * teeth, p1 = th1 * teeth;
      for (double kk = std::floor(p0) + 1; kk <= p1; kk += 1) tu.tooth_pos.push_back(i + (kk - p0) / (p1 - p0));
    }
    theta = th1;
  }
  if (dip_on) tu.dips.push_back({dip_start, N});
  // crossings after the last sample are outside the trace
  while (!tu.rev_pos.empty() && tu.rev_pos.back() > static_cast<double>(N - 1)) tu.rev_pos.pop_back();
  while (!tu.tooth_pos.empty() && tu.tooth_pos.back() > static_cast<double>(N - 1)) tu.tooth_pos.pop_back();

  tu.stalls = runs(N, [&](uint64_t q) { return (state[q] & 3) == 1; });
  tu.not_driven = runs(N, [&](uint64_t q) { return (state[q] & 2) != 0; });
  tu.blocked = runs(N, [&](uint64_t q) { return (state[q] & 1) != 0; });
  tu.turns = N ? tr.theta[N - 1] - tr.theta[0] : 0.0;
  tu.distance_mm = tu.turns * kPi * p.diameter_mm;
  return tr;
}

double SynthTrace::distance_mm(uint64_t s0, uint64_t s1) const {
  return (theta[s1] - theta[s0]) * kPi * truth.diameter_mm;
}

Levels measure_levels(const SynthTrace& tr, uint64_t s0, uint64_t s1) {
  Levels L;
  const auto& rp = tr.truth.rev_pos;
  double smax = 0, smin = 0;
  for (size_t r = 1; r < rp.size(); ++r) {
    const uint64_t a = static_cast<uint64_t>(std::ceil(rp[r - 1])), b = static_cast<uint64_t>(std::ceil(rp[r]));
    if (a < s0 || b > s1 || b <= a) continue;
    const auto mm = std::minmax_element(tr.adc.begin() + static_cast<std::ptrdiff_t>(a),
                                        tr.adc.begin() + static_cast<std::ptrdiff_t>(b));
    smax += *mm.second;
    smin += *mm.first;
    ++L.revolutions;
  }
  if (L.revolutions) {
    L.max = smax / L.revolutions;
    L.min = smin / L.revolutions;
    L.pkpk = L.max - L.min;
  }
  return L;
}

}  // namespace test
}  // namespace glint
