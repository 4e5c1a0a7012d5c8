// Conditioner: median of 3, range/slew gate, tooth-matched boxcar — with
// hand-made inputs. Output y16 is in 1/16 count, so a steady 100 counts
// reads 1600.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <vector>

#include "glint/conditioner.hpp"
#include "glint/params.hpp"

namespace glint {
namespace {

typedef DefaultChannelConfig Cfg;
typedef Conditioner<Cfg> Cond;

/// A conditioner that has seen `n` samples of `level` (gate open): the median,
/// the gate's last good sample and the ring all hold `level`. 64 samples are
/// enough whatever the start: the first jump from the zeroed state is held
/// by the slew gate for at most kGateMaxRun (24) samples, then 16 fill the ring.
Cond settled(uint8_t level, uint8_t len = 8, int n = 64) {
  Cond c;
  c.init();
  c.set_len(len);
  for (int i = 0; i < n; ++i) c.push(level);
  return c;
}

/// Brute-force sum of the last `len` ring entries.
uint16_t ring_sum(const Cond& c) {
  uint16_t s = 0;
  for (uint8_t i = 1; i <= c.len; ++i) s = uint16_t(s + c.ring[uint8_t(c.idx - i) & (Cfg::kRing - 1)]);
  return s;
}

// A steady signal reads exactly its level: L = 8, gain round(256/8) = 32,
// sum 8 x 100 = 800, y16 = 800 x 32 x 16 / 256 = 1600.
TEST(Conditioner, SteadyLevelReadsExactly) {
  const Cond c = settled(100);
  EXPECT_EQ(c.mean16(), 1600);
  EXPECT_EQ(c.sum, 800);
}

// One-sample spikes (IR emitter switching, paper §2: 20 mA gates) of +60 and
// -60 counts on a steady 100: the median of (100, 100, 160) is 100, so not
// a trace of either spike reaches the boxcar — the output stays 1600 on
// every sample. (Two spikes one sample apart, (160, 100, 160), have median
// 160: those are the gate's job, below.)
TEST(Conditioner, MedianRemovesSingleSpike) {
  Cond c = settled(100);
  const uint8_t input[] = {100, 160, 100, 100, 100, 40, 100, 100, 160, 100, 100, 40, 100, 100, 100};
  for (uint8_t x : input) {
    c.push(x);
    EXPECT_EQ(c.mean16(), 1600) << "input " << int(x);
  }
}

// A step is not a spike: 100 -> 110 (10 counts, within the slew limit of
// kSlew = 14 per sample) passes the median one sample late, and the boxcar
// of 8 reaches 110 x 16 = 1760 eight samples after that.
TEST(Conditioner, MedianKeepsSteps) {
  Cond c = settled(100);
  for (int i = 0; i < 8; ++i) c.push(110);
  EXPECT_LT(c.mean16(), 1760);  // the median's one-sample delay: 7 of 8 are new
  c.push(110);
  EXPECT_EQ(c.mean16(), 1760);
}

// A burst (H-bridge or emitter noise: 3-20 corrupted samples, paper Fig. 6)
// of +60 counts for 10 samples on a steady 100. The median lets a 10-sample
// burst through (from its second sample on); the slew gate (a jump of 60 >
// kSlew = 14 counts in one sample) holds the last good sample, 100: the
// output stays 1600 through and after the burst.
TEST(Conditioner, SlewGateHoldsTenSampleBurst) {
  Cond c = settled(100);
  for (int i = 0; i < 10; ++i) {
    c.push(160);
    EXPECT_EQ(c.mean16(), 1600) << "burst sample " << i;
  }
  for (int i = 0; i < 20; ++i) {
    c.push(100);
    EXPECT_EQ(c.mean16(), 1600) << "after the burst, sample " << i;
  }
}

// No envelope gate: a burst that ramps in by 10 counts a sample (inside the
// slew limit) passes. An envelope gate on top of the slew gate was measured
// to change nothing on the synthetic presets (bursts of 3-20 samples start
// with a jump) and cost RAM and cycles on the MCU, so it was removed; this
// test pins that behaviour down so a change to it is deliberate.
TEST(Conditioner, RampedBurstPassesWithoutEnvelopeGate) {
  Cond c = settled(100);
  const uint8_t ramp[] = {110, 120, 130, 140, 150, 160, 160, 160, 160, 160};
  for (uint8_t x : ramp) c.push(x);
  EXPECT_GT(c.mean16(), 140 * 16);
}

// A real level change is not a burst: a jump of +30 counts that persists
// (the robot drives onto a brighter floor, the IR LED warms) is held for
// kGateMaxRun = 24 samples (20 ms), then accepted; 24 + 1 (median) + 8
// (boxcar) samples later the output is 130 x 16 = 2080.
TEST(Conditioner, GateGivesWayToPersistentLevelChange) {
  Cond c = settled(100);
  for (int i = 0; i < Cfg::kGateMaxRun; ++i) {
    c.push(130);
    EXPECT_EQ(c.mean16(), 1600) << "held sample " << i;
  }
  for (int i = 0; i < 1 + 8 + 2; ++i) c.push(130);
  EXPECT_EQ(c.mean16(), 2080);
}

/// Tooth ripple of period L samples, amplitude 4 counts (pk-pk 8, slope below
/// the slew limit) on 100 counts.
uint8_t ripple(int n, int period) {
  return uint8_t(100 + std::lround(4.0 * std::sin(6.283185307179586 * n / period)));
}

// Wheel mode: the boxcar length L follows one tooth period (P/12: at P = 130
// samples per turn a tooth is 10.83 samples, L = 11), so the 12-per-turn
// tooth ripple is nulled and the once-per-turn eccentricity kept. For every
// L in 2..16 a ripple of period exactly L gives a constant output: the median
// keeps the input L-periodic, and a sum over any L consecutive samples of an
// L-periodic sequence is the same. The constant is the level within the
// boxcar gain error (round(256/L)/256 differs from 1/L by < 2 %) plus the
// median's bias on a sampled sine (< 1 count).
TEST(Conditioner, BoxcarOfLengthLNullsRippleOfPeriodL) {
  for (int L = Cfg::kMinBoxcar; L <= Cfg::kRing; ++L) {
    Cond c = settled(100, uint8_t(L));
    ASSERT_EQ(c.len, L);
    for (int n = 0; n < 4 * L; ++n) c.push(ripple(n, L));  // settle
    int lo = 1 << 15, hi = -(1 << 15);
    for (int n = 4 * L; n < 8 * L; ++n) {
      c.push(ripple(n, L));
      lo = std::min<int>(lo, c.mean16());
      hi = std::max<int>(hi, c.mean16());
    }
    EXPECT_EQ(hi - lo, 0) << "L = " << L;
    EXPECT_NEAR(lo, 1600, 0.02 * 1600 + 16) << "L = " << L;
  }
}

// ... and the match matters: a boxcar of 8 on the ripple of a tooth period of
// 11 (P = 132) passes |sin(8 pi/11) / (8 sin(pi/11))| = 0.34 of it: 2.7 of
// the 8 counts pk-pk, far from null (> 1 count = 16 y16).
TEST(Conditioner, MismatchedBoxcarLeavesRipple) {
  Cond c = settled(100, 8);
  for (int n = 0; n < 44; ++n) c.push(ripple(n, 11));
  int lo = 1 << 15, hi = -(1 << 15);
  for (int n = 44; n < 88; ++n) {
    c.push(ripple(n, 11));
    lo = std::min<int>(lo, c.mean16());
    hi = std::max<int>(hi, c.mean16());
  }
  EXPECT_GT(hi - lo, 16);
}

// set_len() re-sums the window: growing adds the older ring entries that
// enter it, shrinking removes the ones that leave. After any sequence of
// lengths (clamped to kMinBoxcar..kRing = 2..16) and pushes, `sum` is
// exactly the sum of the last `len` ring entries, and the mean is that sum
// / len within the gain error (< 2 %).
TEST(Conditioner, SetLenResumsCorrectly) {
  Cond c = settled(100);
  uint32_t x = 12345;
  const int lens[] = {11, 16, 2, 7, 0, 1, 17, 255, 9, 13, 3, 16, 8, 12, 5};
  for (int round = 0; round < 40; ++round) {
    for (int i = 0; i < 5 + round % 7; ++i) {
      x = x * 1103515245u + 12345u;
      c.push(uint8_t(94 + (x >> 16) % 13));  // 94..106: every jump within the slew limit
      ASSERT_EQ(c.sum, ring_sum(c)) << "round " << round;
    }
    const int want = lens[round % 15];
    c.set_len(uint8_t(want));
    const int clamped = want < Cfg::kMinBoxcar ? Cfg::kMinBoxcar : (want > Cfg::kRing ? Cfg::kRing : want);
    ASSERT_EQ(c.len, clamped) << "set_len(" << want << ")";
    ASSERT_EQ(c.sum, ring_sum(c)) << "set_len(" << want << ")";
    const double mean16 = 16.0 * c.sum / c.len;
    EXPECT_NEAR(c.mean16(), mean16, 0.02 * mean16 + 1) << "len " << int(c.len);
  }
}

// Tooth mode output: centre of the window minus its mean. On a steady level
// it is 0; on a ripple of period L it keeps the ripple (the boxcar mean is
// the level) — pk-pk at least 4 of the 8 counts for L = 11.
TEST(Conditioner, DetailKeepsToothRipple) {
  Cond c = settled(100, 11);
  EXPECT_NEAR(c.detail16(), 0, 16 * 0.02 * 100 + 1);
  int lo = 1 << 15, hi = -(1 << 15);
  for (int n = 0; n < 88; ++n) {
    c.push(ripple(n, 11));
    if (n < 44) continue;
    lo = std::min<int>(lo, c.detail16());
    hi = std::max<int>(hi, c.detail16());
  }
  EXPECT_GE(hi - lo, 4 * 16);
}

}  // namespace
}  // namespace glint
