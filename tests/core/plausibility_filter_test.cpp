// PlausibilityFilter (paper §3.1, Fig. 7) and AveragingFilter (§4) with
// hand-made raw periods. Periods are q4 (1/16 sample): P = 130 samples per
// turn (9.16 turns/s, 330.9 mm/s at 1190.476 Hz) is 2080. The plausible range
// is the default wheel range, 50..400 samples = 800..6400 q4.
#include <gtest/gtest.h>

#include <cstdint>

#include "glint/params.hpp"
#include "glint/plausibility_filter.hpp"

namespace glint {
namespace {

typedef DefaultChannelConfig Cfg;
typedef PlausibilityFilter<Cfg> Filt;

constexpr uint16_t kMin = 50 * 16, kMax = 400 * 16;
constexpr uint16_t kP130 = 130 * 16;  // 2080

struct Fed {
  uint8_t r;   // feed() result bits
  uint16_t p;  // the period the bits refer to
  int turns() const { return r & Filt::kTurnsMask; }
  bool accepted() const { return (r & Filt::kAccepted) != 0; }
  bool rejected() const { return (r & Filt::kRejected) != 0; }
  bool adopted() const { return (r & Filt::kAdopted) != 0; }
};

Fed feed(Filt& f, uint16_t p, bool interrupted = false) {
  Fed out;
  out.p = p;
  out.r = f.feed(out.p, interrupted, kMin, kMax);
  return out;
}

/// A filter locked at P = 130 (two consistent periods adopt the level).
Filt locked_at(uint16_t level = kP130) {
  Filt f;
  f.init();
  feed(f, level);
  const Fed a = feed(f, level);
  EXPECT_TRUE(a.accepted() && a.adopted());
  EXPECT_EQ(f.ref, level);
  return f;
}

// Start-up: no level yet. The first period is only a candidate (rejected,
// but its turn is credited: a confirmed fall-to-fall interval is one turn);
// the second, consistent with it within 1/8, adopts the level. Both turns
// are credited: no distance is lost while locking.
TEST(PlausibilityFilter, TwoConsistentPeriodsLock) {
  Filt f;
  f.init();
  const Fed a = feed(f, kP130);
  EXPECT_EQ(a.turns(), 1);
  EXPECT_TRUE(a.rejected());
  EXPECT_FALSE(a.accepted());
  const Fed b = feed(f, kP130 + 100);  // 136.25: within 1/8 of 130
  EXPECT_EQ(b.turns(), 1);
  EXPECT_TRUE(b.accepted());
  EXPECT_TRUE(b.adopted());
  EXPECT_EQ(f.ref, (kP130 + kP130 + 100) / 2);
}

// Accept within 3/16 (18.75 % = ref/8 + ref/16, kAcceptShift = 3,
// kAcceptShift2 = 4) of the level: at P = 130, 260 + 130 = 390 q4 = 24.4
// samples, so 105.6 .. 154.4 samples are one turn at a plausible new speed
// (the first turn after a speed or load step); one q4 further is not. An
// accepted period moves the level half way.
TEST(PlausibilityFilter, AcceptsWithinThreeSixteenths) {
  for (uint16_t p : {uint16_t(kP130 - 390), uint16_t(kP130 + 390), kP130}) {
    Filt f = locked_at();
    const Fed r = feed(f, p);
    EXPECT_TRUE(r.accepted()) << p;
    EXPECT_FALSE(r.rejected()) << p;
    EXPECT_EQ(r.turns(), 1) << p;
    EXPECT_EQ(r.p, p);
    EXPECT_EQ(f.ref, kP130 + (int(p) - int(kP130)) / 2) << p;
  }
  for (uint16_t p : {uint16_t(kP130 - 391), uint16_t(kP130 + 391)}) {
    Filt f = locked_at();
    const Fed r = feed(f, p);
    EXPECT_FALSE(r.accepted()) << p;
    EXPECT_TRUE(r.rejected()) << p;
    EXPECT_EQ(r.turns(), 1) << p;  // still one turn of distance
    EXPECT_EQ(f.ref, kP130) << p;  // the level stays
  }
}

// A lost crossing (sideways displacement weakens a peak, §3.1) gives a
// double period: 260 samples at P = 130. The paper drops it and loses a turn
// (36.128 mm); glint credits 2 turns at the level, which stays. Tolerance
// k*ref/16: 2 x 130 +- 16.25 samples.
TEST(PlausibilityFilter, DoublePeriodCreditsTwoTurns) {
  for (int d : {0, -260, 260}) {
    Filt f = locked_at();
    const Fed r = feed(f, uint16_t(2 * kP130 + d));
    EXPECT_EQ(r.turns(), 2) << d;
    EXPECT_TRUE(r.accepted()) << d;
    EXPECT_EQ(r.p, kP130) << d;  // the event reports the level, not 260
    EXPECT_EQ(f.ref, kP130) << d;
  }
}

// Two lost crossings in a row: 390 samples = 3 turns (tolerance 3 x 130/16
// = 24.4 samples).
TEST(PlausibilityFilter, TriplePeriodCreditsThreeTurns) {
  Filt f = locked_at();
  const Fed r = feed(f, uint16_t(3 * kP130 + 300));
  EXPECT_EQ(r.turns(), 3);
  EXPECT_TRUE(r.accepted());
  EXPECT_EQ(r.p, kP130);
  EXPECT_EQ(f.ref, kP130);
}

// A dip of sideways displacement lasts 2-10 turns (§3.1): k - 1 crossings in
// a row may be lost, and the filter bridges up to kMaxMultiple = 6 turns
// (6 x 130 = 780 samples, 0.66 s). Each k-fold period credits k turns.
TEST(PlausibilityFilter, MultiplesUpToKMaxMultipleCreditKTurns) {
  for (int k = 2; k <= Cfg::kMaxMultiple; ++k) {
    Filt f = locked_at();
    const Fed r = feed(f, uint16_t(k * kP130));
    EXPECT_EQ(r.turns(), k) << k << "-fold period (" << k * 130 << " samples)";
    EXPECT_TRUE(r.accepted()) << k;
    EXPECT_EQ(f.ref, kP130) << k;
  }
}

// Spurious crossings split a turn into fragments (< ref/2 each: the speed
// cannot double within a turn). At P = 130: 43.75 + 86.25 samples. The first
// is held (no credit), the second completes the turn: one turn of 130.
TEST(PlausibilityFilter, FragmentsMerge) {
  Filt f = locked_at();
  const Fed a = feed(f, 700);  // 43.75 samples < 65
  EXPECT_EQ(a.turns(), 0);
  EXPECT_FALSE(a.accepted());
  const Fed b = feed(f, 1380);  // 86.25 samples >= 65: the rest of the turn
  EXPECT_EQ(b.turns(), 1);
  EXPECT_TRUE(b.accepted());
  EXPECT_EQ(b.p, 2080);
  // Two short fragments, 62.5 + 62.5 = 125 samples (>= 7/8 of 130): a turn.
  Filt g = locked_at();
  EXPECT_EQ(feed(g, 1000).turns(), 0);
  const Fed c = feed(g, 1000);
  EXPECT_EQ(c.turns(), 1);
  EXPECT_TRUE(c.accepted());
  EXPECT_EQ(c.p, 2000);
}

// A load step (the robot starts pushing an object, Fig. 7): 35 % slower,
// P = 130 / 0.65 = 200 samples (3200 q4). 200/130 = 1.54 is neither within
// 1/8 nor a multiple. The first 200 is rejected (1 turn credited), the
// second consistent one adopts the new level. Back at 130 after the
// release: the same again.
TEST(PlausibilityFilter, TwoConsistentNewLevelPeriodsAreAdopted) {
  Filt f = locked_at();
  const Fed a = feed(f, 3200);
  EXPECT_TRUE(a.rejected());
  EXPECT_EQ(a.turns(), 1);
  EXPECT_EQ(f.ref, kP130);
  const Fed b = feed(f, 3250);  // 203 samples, within 3/16 of 200
  EXPECT_TRUE(b.accepted());
  EXPECT_TRUE(b.adopted());
  EXPECT_EQ(b.turns(), 1);
  EXPECT_EQ(f.ref, (3200 + 3250) / 2);
  feed(f, kP130);
  const Fed c = feed(f, kP130);
  EXPECT_TRUE(c.adopted());
  EXPECT_EQ(f.ref, kP130);
}

// ... but one isolated wrong period does not move the level, and two
// inconsistent ones (200 then 160 samples: 20 % apart, more than 3/16; 160
// is also more than 3/16 from the level 130) do not adopt either.
TEST(PlausibilityFilter, IsolatedOrInconsistentPeriodsDoNotAdopt) {
  Filt f = locked_at();
  feed(f, 3200);
  EXPECT_TRUE(feed(f, kP130).accepted());
  EXPECT_EQ(f.ref, kP130);
  feed(f, 3200);
  const Fed b = feed(f, 160 * 16);
  EXPECT_FALSE(b.accepted());
  EXPECT_EQ(f.ref, kP130);
}

// Lost crossings come in dips of 2-10 turns (sideways displacement, §3.1),
// so doubles come in short runs. If every period is a double for 30 turns
// in a row, the level is wrong (a half-turn level adopted from two spurious
// half periods, e.g. during a speed step), not the crossings: at P = 128
// with a level of 63.1 samples, 30 true turns would be credited as 60
// (+36 mm each, +100 % distance). The filter must re-acquire the level after
// at most one dip's worth (10 turns, 5 doubles): at most 10 extra turns
// credited, and the level ends near 128. (At core 284f47b all 30 were
// credited as doubles, 60 turns, and the level stayed at 63.1.)
TEST(PlausibilityFilter, PersistentDoublesAreANewLevel) {
  Filt f = locked_at(1010);  // 63.1 samples
  int turns = 0;
  for (int i = 0; i < 30; ++i) turns += feed(f, 2048).turns();
  EXPECT_LE(turns, 30 + 10);
  EXPECT_NEAR(f.ref, 2048, 2048 / 8);
}

// A stall or a stop inside the period: the interval is one turn of no
// meaningful duration. One turn is credited, nothing is accepted, and a
// pending fragment is dropped (its time belongs to before the stop).
TEST(PlausibilityFilter, InterruptedCreditsOneTurn) {
  Filt f = locked_at();
  for (uint16_t p : {uint16_t(700), kP130, uint16_t(2 * kP130), uint16_t(5000)}) {
    Filt g = f;
    const Fed r = feed(g, p, true);
    EXPECT_EQ(r.turns(), 1) << p;
    EXPECT_TRUE(r.rejected()) << p;
    EXPECT_FALSE(r.accepted()) << p;
  }
  feed(f, 700);  // a fragment pending ...
  feed(f, kP130, true);
  EXPECT_EQ(f.frag, 0);  // ... dropped by the interruption
}

// Accepted periods are always inside [min_period, max_period]: a level of
// 420 samples (longer than max_period = 400: slower than 102 mm/s) is never
// accepted, however consistent, and neither is 45 samples (faster than
// 860 mm/s). Every period still credits its turn.
TEST(PlausibilityFilter, LevelsOutsideTheRangeAreNeverAccepted) {
  {  // 420 samples, longer than max_period (400): one turn each, never accepted
    Filt f;
    f.init();
    for (int i = 0; i < 6; ++i) {
      const Fed r = feed(f, 420 * 16);
      EXPECT_FALSE(r.accepted()) << " #" << i;
      EXPECT_EQ(r.turns(), 1) << " #" << i;
    }
    EXPECT_EQ(f.ref, 0);
  }
  {  // 45 samples, shorter than min_period (50, i.e. 860 mm/s, faster than the
     // robot drives): fragments, never a turn alone; each pair is one turn of
     // 90 samples, which is in range.
    Filt f;
    f.init();
    for (int i = 0; i < 6; ++i) {
      const Fed r = feed(f, 45 * 16);
      EXPECT_EQ(r.turns(), i % 2 ? 1 : 0) << " #" << i;
      EXPECT_TRUE(!r.accepted() || r.p == 90 * 16) << " #" << i;
    }
    EXPECT_TRUE(f.ref == 0 || (f.ref >= kMin && f.ref <= kMax)) << f.ref;
  }
  // From a level near the top (390 samples), periods just past it (420,
  // within 1/8) are not accepted, and the level stays in range.
  Filt g = locked_at(390 * 16);
  for (int i = 0; i < 6; ++i) {
    const Fed r = feed(g, 420 * 16);
    EXPECT_FALSE(r.accepted() && r.p > kMax) << i;
    EXPECT_LE(g.ref, kMax) << i;
  }
}

// Averaging filter, depth 2^3 = 8 periods: after a step from 130 to 200
// samples the exponential average has covered 1 - (7/8)^n of the step:
// 8 periods later 200 - 70 x 0.344 = 175.9 samples, 24 later 196.7.
// restart() (on an adopted level) jumps to the new level at once.
TEST(AveragingFilter, DepthEightExponential) {
  AveragingFilter<Cfg> a;
  a.avg = 0;
  a.add(kP130);
  EXPECT_EQ(a.value_q4(), kP130);
  for (int i = 0; i < 8; ++i) a.add(3200);
  EXPECT_NEAR(a.value_q4() / 16.0, 175.9, 0.5);
  for (int i = 0; i < 16; ++i) a.add(3200);
  EXPECT_NEAR(a.value_q4() / 16.0, 196.7, 0.5);
  a.restart(kP130);
  EXPECT_EQ(a.value_q4(), kP130);
  // Never above the largest input: 1000 periods of max_period.
  for (int i = 0; i < 1000; ++i) a.add(kMax);
  EXPECT_LE(a.value_q4(), kMax);
}

}  // namespace
}  // namespace glint
