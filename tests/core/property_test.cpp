// Property tests (rapidcheck): whatever the ADC delivers — noise, garbage,
// steps, a sinusoid of any speed with bursts on top, any driven pattern — the
// channel keeps its contract (core/include/glint/*.hpp promise each one):
//   P1  a kPeriod event carries period_q4() in [min_period*16, max_period*16]
//       (params.hpp: "Nothing outside is ever reported"; wheel mode 50..400
//       samples per turn, i.e. 860 .. 108 mm/s at 36.128 mm per turn and
//       1190.476 Hz; tooth mode 4..34 samples per tooth);
//   P2  distance() never decreases from one sample to the next
//       (wheel_channel.hpp: "goneDistance ... Monotone");
//   P4  stall events alternate (start, end, start, ...), stalled() agrees,
//       and a stall never starts while the motor is not driven (a stall is
//       "driven but not turning", DESIGN.md §3.2).
// and, tested separately so that a failure of one does not hide the other:
//   P3  its state stays bounded: period_q4() is 0 or inside the same range,
//       period_avg_q4() <= max_period*16 + kAvgSlackQ4, boxcar_len() in 2..16.
//
// kAvgSlackQ4 = 1 (1/16 sample): the average is an exponential filter of
// accepted periods, each <= max_period*16; acc - (acc >> 3) + p with
// acc <= 8*max keeps acc <= 8*max, so the average cannot exceed max at all —
// the one q4 of slack only allows a future rounding (acc + 4) >> 3.
//
// Streams are generated from small specs (lengths, levels, seeds), so that
// rapidcheck shrinks a counterexample in seconds, not minutes; one family
// (RawVector) is a plain vector of samples, <= 1200 long, for element-wise
// minimal counterexamples. Streams are <= 20000 samples (16.8 s), one
// family 70000 to pass the 16-bit sample clock's wrap at 65536, so the suite
// stays fast under ASan+UBSan. RC_PARAMS="max_success=1000" runs more cases.
#include <gtest/gtest.h>
#include <rapidcheck.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <ostream>
#include <vector>

#include "channel_run.hpp"

namespace glint {
namespace {

constexpr uint16_t kAvgSlackQ4 = 1;

/// RC_ASSERT, but the expression is only decomposed (for the message) when
/// it fails: check_stream() asserts ~10 things per sample, millions of times.
#define GLINT_RC_ASSERT(cond) \
  do {                        \
    if (!(cond)) {            \
      RC_ASSERT(cond);        \
    }                         \
  } while (0)

/// Which properties check_stream() asserts.
enum Props : unsigned {
  kContract = 1,  ///< P1, P2, P4: what the caller sees (events, distance, stalls)
  kState = 2,     ///< P3: bounded state
};

/// Run one stream through a channel and RC_ASSERT the selected properties
/// at every sample. `driven` may be shorter than `adc` (then it repeats;
/// empty: always driven).
template <typename Cfg>
void check_stream(const std::vector<uint16_t>& adc, const std::vector<uint8_t>& driven, const ChannelParams& params,
                  unsigned what) {
  WheelChannel<Cfg> ch;
  ch.init(params);
  const uint16_t lo = uint16_t(params.min_period * 16u), hi = uint16_t(params.max_period * 16u);
  uint32_t last = 0;
  bool stalled = false;
  for (size_t n = 0; n < adc.size(); ++n) {
    const bool d = driven.empty() ? true : driven[n % driven.size()] != 0;
    const uint8_t ev = ch.update(adc[n], d);
    if (what & kState) {  // P3
      const uint16_t p = ch.period_q4();
      GLINT_RC_ASSERT(p <= hi);
      GLINT_RC_ASSERT(p == 0 || p >= lo);
      GLINT_RC_ASSERT(ch.period_avg_q4() <= uint16_t(hi + kAvgSlackQ4));
      GLINT_RC_ASSERT(ch.boxcar_len() >= 2);
      GLINT_RC_ASSERT(ch.boxcar_len() <= 16);
    }
    if (!(what & kContract)) continue;
    if (ev & event::kPeriod) {  // P1
      const uint16_t p = ch.period_q4();
      GLINT_RC_ASSERT(p >= lo);
      GLINT_RC_ASSERT(p <= hi);
    }
    const uint32_t dist = ch.distance();  // P2
    GLINT_RC_ASSERT(dist >= last);
    last = dist;
    if (ev & event::kStallStart) {  // P4
      GLINT_RC_ASSERT(!stalled);
      GLINT_RC_ASSERT(d);
      stalled = true;
    }
    if (ev & event::kStallEnd) {
      GLINT_RC_ASSERT(stalled);
      stalled = false;
    }
    GLINT_RC_ASSERT(ch.stalled() == stalled);
  }
}

const ChannelParams& wheel8() {
  static const ChannelParams p = default_params(Mode::Wheel, 8);
  return p;
}
const ChannelParams& wheel10() {
  static const ChannelParams p = default_params(Mode::Wheel, 10);
  return p;
}
const ChannelParams& tooth8() {
  static const ChannelParams p = default_params(Mode::Tooth, 8);
  return p;
}

/// xorshift32: the deterministic expansion of a spec's seed.
struct XorShift {
  uint32_t x;
  explicit XorShift(uint32_t s) : x(s ? s : 0x9E3779B9u) {}
  uint32_t operator()() {
    x ^= x << 13;
    x ^= x >> 17;
    x ^= x << 5;
    return x;
  }
};

// --- driven patterns -----------------------------------------------------------

/// How the motor is driven: always; in runs of on/off (each 1..3000 samples,
/// up to 2.5 s); or per sample at random (seeded, with `density`/256 driven).
struct DrivenSpec {
  int kind = 0;  // 0 always, 1 runs, 2 per-sample random
  std::vector<std::pair<bool, int>> runs;
  uint32_t seed = 0;
  int density = 128;
};

void showValue(const DrivenSpec& s, std::ostream& os) {
  os << "DrivenSpec{kind=" << s.kind << ", seed=" << s.seed << ", density=" << s.density << ", runs=[";
  for (const auto& r : s.runs) os << "(" << r.first << "," << r.second << ")";
  os << "]}";
}

rc::Gen<DrivenSpec> driven_spec() {
  return rc::gen::build<DrivenSpec>(
      rc::gen::set(&DrivenSpec::kind, rc::gen::inRange(0, 3)),
      rc::gen::set(&DrivenSpec::runs, rc::gen::container<std::vector<std::pair<bool, int>>>(
                                          rc::gen::pair(rc::gen::arbitrary<bool>(), rc::gen::inRange(1, 3001)))),
      rc::gen::set(&DrivenSpec::seed, rc::gen::arbitrary<uint32_t>()),
      rc::gen::set(&DrivenSpec::density, rc::gen::inRange(0, 257)));
}

std::vector<uint8_t> render(const DrivenSpec& s, size_t len) {
  std::vector<uint8_t> v;
  if (s.kind == 1) {
    for (const auto& r : s.runs) v.insert(v.end(), static_cast<size_t>(r.second), r.first ? 1 : 0);
  } else if (s.kind == 2) {
    XorShift rnd(s.seed);
    v.resize(len);
    for (auto& b : v) b = (rnd() & 255u) < unsigned(s.density) ? 1 : 0;
  }
  return v;
}

// --- stream families -------------------------------------------------------------

/// Uniform noise: `len` samples uniform in 0..max_value from `seed`.
struct NoiseSpec {
  int len;
  uint32_t seed;
};
void showValue(const NoiseSpec& s, std::ostream& os) { os << "NoiseSpec{len=" << s.len << ", seed=" << s.seed << "}"; }
rc::Gen<NoiseSpec> noise_spec(int max_len) {
  return rc::gen::build<NoiseSpec>(rc::gen::set(&NoiseSpec::len, rc::gen::inRange(1, max_len + 1)),
                                   rc::gen::set(&NoiseSpec::seed, rc::gen::arbitrary<uint32_t>()));
}
std::vector<uint16_t> render(const NoiseSpec& s, uint32_t max_value) {
  XorShift rnd(s.seed);
  std::vector<uint16_t> v(static_cast<size_t>(s.len));
  for (auto& x : v) x = uint16_t(rnd() % (max_value + 1));
  return v;
}

/// A raw vector of samples 0..max_value, up to 1200 long (shrinks element-wise).
rc::Gen<std::vector<uint16_t>> raw_vector(int max_value) {
  return rc::gen::mapcat(rc::gen::inRange(1, 1201), [max_value](int n) {
    return rc::gen::container<std::vector<uint16_t>>(
        static_cast<size_t>(n), rc::gen::map(rc::gen::inRange(0, max_value + 1), [](int v) { return uint16_t(v); }));
  });
}

/// Piecewise constant: levels 0..255 (x4 for 10 bits), each held 1..600 samples.
rc::Gen<std::vector<std::pair<uint8_t, int>>> steps_spec() {
  return rc::gen::container<std::vector<std::pair<uint8_t, int>>>(
      rc::gen::pair(rc::gen::arbitrary<uint8_t>(), rc::gen::inRange(1, 601)));
}
std::vector<uint16_t> render(const std::vector<std::pair<uint8_t, int>>& segs, int scale) {
  std::vector<uint16_t> v;
  for (const auto& s : segs) v.insert(v.end(), static_cast<size_t>(s.second), uint16_t(s.first * scale));
  return v;
}

/// A wheel-like signal: a sinusoid of `period` samples (changing at random
/// times, also far outside 50..400: 4 .. 1200 samples), random amplitude and
/// offset in counts (clipped to the ADC range), +-1 count of noise, and
/// garbage stretches (uniform random samples) on top.
struct SineSpec {
  int len;
  int offset, amp;                          // counts
  std::vector<std::pair<int, int>> periods;  // (at sample, period in 1/4 samples)
  std::vector<std::pair<int, int>> garbage;  // (at sample, length)
  uint32_t seed;
};

void showValue(const SineSpec& s, std::ostream& os) {
  os << "SineSpec{len=" << s.len << ", offset=" << s.offset << ", amp=" << s.amp << ", seed=" << s.seed
     << ", periods(at, P*4)=[";
  for (const auto& p : s.periods) os << "(" << p.first << "," << p.second << ")";
  os << "], garbage(at, len)=[";
  for (const auto& g : s.garbage) os << "(" << g.first << "," << g.second << ")";
  os << "]}";
}

rc::Gen<SineSpec> sine_spec(int max_len) {
  return rc::gen::build<SineSpec>(
      rc::gen::set(&SineSpec::len, rc::gen::inRange(1, max_len + 1)),
      rc::gen::set(&SineSpec::offset, rc::gen::inRange(0, 256)),
      rc::gen::set(&SineSpec::amp, rc::gen::inRange(0, 128)),
      rc::gen::set(&SineSpec::periods, rc::gen::container<std::vector<std::pair<int, int>>>(
                                           rc::gen::pair(rc::gen::inRange(0, max_len), rc::gen::inRange(16, 4801)))),
      rc::gen::set(&SineSpec::garbage, rc::gen::container<std::vector<std::pair<int, int>>>(
                                           rc::gen::pair(rc::gen::inRange(0, max_len), rc::gen::inRange(1, 201)))),
      rc::gen::set(&SineSpec::seed, rc::gen::arbitrary<uint32_t>()));
}

std::vector<uint16_t> render(const SineSpec& s, int adc_max) {
  std::vector<uint16_t> adc(static_cast<size_t>(s.len));
  std::vector<std::pair<int, int>> ps = s.periods;
  std::sort(ps.begin(), ps.end());
  std::vector<uint8_t> garbage(static_cast<size_t>(s.len), 0);
  for (const auto& g : s.garbage)
    for (int i = g.first; i < g.first + g.second && i < s.len; ++i) garbage[static_cast<size_t>(i)] = 1;
  XorShift rnd(s.seed);
  double phase = 0, period = 130;  // samples per cycle until the first entry
  size_t pi = 0;
  const double scale = adc_max / 255.0;
  for (int n = 0; n < s.len; ++n) {
    while (pi < ps.size() && ps[pi].first <= n) period = ps[pi++].second / 4.0;
    phase += 1.0 / period;
    double v = s.offset + 0.5 * s.amp * std::sin(6.283185307179586 * phase) + double(rnd() % 3) - 1.0;
    if (garbage[static_cast<size_t>(n)]) v = double(rnd() % 256);
    v = std::floor(v * scale + 0.5);
    adc[static_cast<size_t>(n)] = uint16_t(v < 0 ? 0 : (v > adc_max ? adc_max : v));
  }
  return adc;
}

// --- the properties, one per stream family -------------------------------------------

// Arbitrary 8-bit noise (uniform 0..255, up to 20000 samples = 16.8 s), any
// driven pattern: the envelope is the whole range and crossings come at random.
bool prop_noise8(unsigned what) {
  return rc::check("8-bit uniform noise", [what] {
    const NoiseSpec s = *noise_spec(20000);
    check_stream<DefaultChannelConfig>(render(s, 255), render(*driven_spec(), size_t(s.len)), wheel8(), what);
  });
}

// 10-bit noise (0..1023, params with adc_bits = 10).
bool prop_noise10(unsigned what) {
  return rc::check("10-bit uniform noise", [what] {
    const NoiseSpec s = *noise_spec(20000);
    check_stream<DefaultChannelConfig>(render(s, 1023), render(*driven_spec(), size_t(s.len)), wheel10(), what);
  });
}

// A raw vector of 8-bit samples (<= 1200, always driven): rapidcheck shrinks
// it sample by sample to a minimal counterexample.
bool prop_raw8(unsigned what) {
  return rc::check("raw 8-bit vector", [what] {
    check_stream<DefaultChannelConfig>(*raw_vector(255), {}, wheel8(), what);
  });
}

// The same at 10 bits (0..1023).
bool prop_raw10(unsigned what) {
  return rc::check("raw 10-bit vector", [what] {
    check_stream<DefaultChannelConfig>(*raw_vector(1023), {}, wheel10(), what);
  });
}

// Values beyond the ADC range (a bad driver, a 12-bit ADC): update() takes
// uint16_t, so feed 0..65535 to both 8- and 10-bit params: they saturate.
bool prop_out_of_range(unsigned what) {
  return rc::check("out-of-range input", [what] {
    const NoiseSpec s = *noise_spec(6000);
    const std::vector<uint16_t> adc = render(s, 65535);
    check_stream<DefaultChannelConfig>(adc, {}, wheel8(), what);
    check_stream<DefaultChannelConfig>(adc, {}, wheel10(), what);
  });
}

// Piecewise-constant streams: up to ~100 levels (0..255), each held 1..600
// samples (0.5 s): steps of any size, level changes that outlast the range
// gate (24 samples), long flat stretches (a stopped wheel), any driven pattern.
bool prop_steps8(unsigned what) {
  return rc::check("piecewise constant, 8-bit", [what] {
    const std::vector<uint16_t> adc = render(*steps_spec(), 1);
    check_stream<DefaultChannelConfig>(adc, render(*driven_spec(), adc.size()), wheel8(), what);
  });
}

bool prop_steps10(unsigned what) {
  return rc::check("piecewise constant, 10-bit", [what] {
    const std::vector<uint16_t> adc = render(*steps_spec(), 4);
    check_stream<DefaultChannelConfig>(adc, render(*driven_spec(), adc.size()), wheel10(), what);
  });
}

// Sinusoid plus garbage, 8-bit, wheel mode: periods of 4 .. 1200 samples,
// from 12x faster than min_period = 50 to 3x slower than max_period = 400
// (10.7 m/s .. 36 mm/s if it were a wheel), any driven pattern.
bool prop_sine8(unsigned what) {
  return rc::check("sinusoid plus garbage, 8-bit", [what] {
    const SineSpec s = *sine_spec(20000);
    check_stream<DefaultChannelConfig>(render(s, 255), render(*driven_spec(), size_t(s.len)), wheel8(), what);
  });
}

bool prop_sine10(unsigned what) {
  return rc::check("sinusoid plus garbage, 10-bit", [what] {
    const SineSpec s = *sine_spec(20000);
    check_stream<DefaultChannelConfig>(render(s, 1023), render(*driven_spec(), size_t(s.len)), wheel10(), what);
  });
}

// Tooth mode on the same streams (its range is 4..34 samples per tooth).
bool prop_sine_tooth(unsigned what) {
  return rc::check("sinusoid plus garbage, tooth mode", [what] {
    const SineSpec s = *sine_spec(20000);
    check_stream<ToothChannelConfig>(render(s, 255), render(*driven_spec(), size_t(s.len)), tooth8(), what);
  });
}

// Past the 16-bit sample clock: 70000 samples (58.8 s) of a wheel-like
// signal starting at an in-range speed (60..380 samples per turn, amplitude
// >= 20 counts, not clipped), with the spec's later speed changes, garbage
// and driven pattern: the clock and every q4 time stamp wrap once at 65536.
bool prop_long(unsigned what) {
  return rc::check("70000 samples across the clock wrap", [what] {
    SineSpec s = *sine_spec(70000);
    s.len = 70000;
    s.amp = *rc::gen::inRange(20, 128);
    s.offset = *rc::gen::inRange(s.amp / 2, 256 - s.amp / 2);
    s.periods.push_back({0, *rc::gen::inRange(4 * 60, 4 * 380)});
    check_stream<DefaultChannelConfig>(render(s, 255), render(*driven_spec(), size_t(s.len)), wheel8(), what);
  });
}

// --- the tests: every family against the contract (P1, P2, P4) and,
// separately, against the state bounds (P3) -----------------------------------------

TEST(Property, Noise8BitContract) { EXPECT_TRUE(prop_noise8(kContract)); }
TEST(Property, Noise10BitContract) { EXPECT_TRUE(prop_noise10(kContract)); }
TEST(Property, RawVector8BitContract) { EXPECT_TRUE(prop_raw8(kContract)); }
TEST(Property, RawVector10BitContract) { EXPECT_TRUE(prop_raw10(kContract)); }
TEST(Property, OutOfRangeInputContract) { EXPECT_TRUE(prop_out_of_range(kContract)); }
TEST(Property, PiecewiseConstant8BitContract) { EXPECT_TRUE(prop_steps8(kContract)); }
TEST(Property, PiecewiseConstant10BitContract) { EXPECT_TRUE(prop_steps10(kContract)); }
TEST(Property, SinusoidPlusGarbage8BitContract) { EXPECT_TRUE(prop_sine8(kContract)); }
TEST(Property, SinusoidPlusGarbage10BitContract) { EXPECT_TRUE(prop_sine10(kContract)); }
TEST(Property, SinusoidPlusGarbageToothModeContract) { EXPECT_TRUE(prop_sine_tooth(kContract)); }

// The 70000-sample family checks both at once (it is the slow one: 7 M
// samples per 100 cases, ~10 s under ASan+UBSan).
TEST(Property, LongStreamPastClockWrap) { EXPECT_TRUE(prop_long(kContract | kState)); }

TEST(PropertyState, Noise8Bit) { EXPECT_TRUE(prop_noise8(kState)); }
TEST(PropertyState, Noise10Bit) { EXPECT_TRUE(prop_noise10(kState)); }
TEST(PropertyState, RawVector8Bit) { EXPECT_TRUE(prop_raw8(kState)); }
TEST(PropertyState, RawVector10Bit) { EXPECT_TRUE(prop_raw10(kState)); }
TEST(PropertyState, OutOfRangeInput) { EXPECT_TRUE(prop_out_of_range(kState)); }
TEST(PropertyState, PiecewiseConstant8Bit) { EXPECT_TRUE(prop_steps8(kState)); }
TEST(PropertyState, PiecewiseConstant10Bit) { EXPECT_TRUE(prop_steps10(kState)); }
TEST(PropertyState, SinusoidPlusGarbage8Bit) { EXPECT_TRUE(prop_sine8(kState)); }
TEST(PropertyState, SinusoidPlusGarbage10Bit) { EXPECT_TRUE(prop_sine10(kState)); }
TEST(PropertyState, SinusoidPlusGarbageToothMode) { EXPECT_TRUE(prop_sine_tooth(kState)); }

}  // namespace
}  // namespace glint
