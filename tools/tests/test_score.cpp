// Tests of the scorer (tests/support/score.*) with oracle and deliberately broken pipelines.
#include <gtest/gtest.h>

#include <cmath>

#include "score.hpp"
#include "synth.hpp"

using namespace glint::test;

namespace {

// An oracle: at the first sample after each boundary, report the unit that just ended.
PipelineOutput oracle(const SynthTruth& t, ScoreMode mode = ScoreMode::Wheel, uint64_t delay = 0) {
  PipelineOutput o;
  o.mode = mode;
  o.teeth = t.teeth;
  const auto& c = mode == ScoreMode::Tooth ? t.tooth_pos : t.rev_pos;
  for (size_t k = 1; k < c.size(); ++k) {
    const uint64_t s = static_cast<uint64_t>(std::ceil(c[k])) + delay;
    if (s < t.samples) o.periods.push_back({s, c[k] - c[k - 1]});
  }
  for (const Interval& iv : t.stalls) {
    o.stall_starts.push_back(iv.start + 60);
    o.stall_ends.push_back(iv.end + 60);
  }
  o.distance_mm = t.distance_mm;
  return o;
}

}  // namespace

TEST(Score, OracleIsPerfect) {
  const SynthTrace tr = generate(preset("mixed"), 3, 300);
  ASSERT_FALSE(tr.truth.stalls.empty());
  const Score s = score(tr.truth, oracle(tr.truth));
  EXPECT_EQ(s.wrong, 0u);
  EXPECT_EQ(s.period_events, tr.truth.rev_pos.size() - 1);
  EXPECT_DOUBLE_EQ(s.coverage, 1.0);
  EXPECT_GT(s.units_scored, 0.8 * tr.truth.rev_pos.size());
  EXPECT_LT(s.units_scored, tr.truth.rev_pos.size());
  EXPECT_DOUBLE_EQ(s.distance_error_pct, 0.0);
  EXPECT_EQ(s.stalls_detected, s.stalls_true);
  EXPECT_EQ(s.stalls_missed, 0u);
  EXPECT_EQ(s.false_stalls, 0u);
  EXPECT_NEAR(s.stall_latency_max_s, 60 / 1190.476, 1e-6);
  EXPECT_NE(s.to_string().find("wrong=0"), std::string::npos);
}

TEST(Score, OneTurnLagIsNotWrongTwoTurnsIs) {
  SynthParams p = preset("clean");
  p.speed_schedule = {{5, 90}, {10, 160}, {15, 90}};
  const SynthTrace tr = generate(p, 1, 20);
  const auto& c = tr.truth.rev_pos;
  PipelineOutput lag1, lag2;
  for (size_t k = 3; k < c.size(); ++k) {
    const uint64_t s = static_cast<uint64_t>(std::ceil(c[k]));
    lag1.periods.push_back({s, c[k - 1] - c[k - 2]});  // the turn before the one that just ended
    lag2.periods.push_back({s, c[k - 2] - c[k - 3]});
  }
  const Score s1 = score(tr.truth, lag1), s2 = score(tr.truth, lag2);
  // s = ceil(c[k]) sees c[k] as last boundary: "done" = c[k]-c[k-1]; lag1 reports c[k-1]-c[k-2]:
  // that is two units behind the in-progress one -> wrong only around speed steps (> 15 %)
  EXPECT_GT(s1.wrong, 0u);
  EXPECT_LE(s1.wrong, 3u * 2);
  EXPECT_GT(s2.wrong, s1.wrong);
  // reporting the just-ended turn at a sample just BEFORE the boundary (it is still "in progress")
  PipelineOutput early;
  for (size_t k = 2; k < c.size(); ++k)
    early.periods.push_back({static_cast<uint64_t>(std::floor(c[k])), c[k] - c[k - 1]});
  EXPECT_EQ(score(tr.truth, early).wrong, 0u);
}

TEST(Score, StraddlingWindowAccepted) {
  SynthParams p = preset("clean");
  p.speed_schedule = {{5, 90}};
  const SynthTrace tr = generate(p, 1, 10);
  const auto& c = tr.truth.rev_pos;
  size_t k = 0;
  while (c[k] < 5 * p.sample_rate) ++k;  // unit k spans the step
  PipelineOutput o;
  // value between the unit before and after (a min-to-min window across the step)
  const double before = c[k - 1] - c[k - 2], after = c[k + 1] - c[k];
  o.periods.push_back({static_cast<uint64_t>(std::ceil(c[k])) + 1, 0.5 * (before + after)});
  Score s = score(tr.truth, o);
  EXPECT_EQ(s.wrong, 0u);
  ScoreOptions strict;
  strict.accept_between = false;
  s = score(tr.truth, o, strict);
  EXPECT_LE(s.wrong, 1u);
}

TEST(Score, DoubleAndHalfPeriodsAreWrong) {
  const SynthTrace tr = generate(preset("clean"), 2, 30);
  PipelineOutput o = oracle(tr.truth);
  uint64_t dbl = 0, half = 0;
  for (size_t i = 10; i < o.periods.size(); i += 10, ++dbl) o.periods[i].value *= 2;
  for (size_t i = 15; i < o.periods.size(); i += 20, ++half) o.periods[i].value *= 0.5;
  const Score s = score(tr.truth, o);
  EXPECT_EQ(s.wrong_long, dbl);
  EXPECT_EQ(s.wrong_short, half);
  EXPECT_EQ(s.wrong, dbl + half);
  ASSERT_EQ(s.wrong_events.size(), s.wrong);
  EXPECT_EQ(s.wrong_events[0].sample, o.periods[10].sample);
  EXPECT_NEAR(s.wrong_events[0].value, 2 * s.wrong_events[0].ref_done, 1e-9);
  EXPECT_NEAR(s.wrong_rate, static_cast<double>(dbl + half) / o.periods.size(), 1e-12);
  // the wrong events do not cover their units; every other unit still is covered
  EXPECT_LT(s.coverage, 1.0);
  EXPECT_GT(s.coverage, 0.8);
  // 14 % off is still right, 16 % off is wrong
  PipelineOutput a = oracle(tr.truth), b = oracle(tr.truth);
  for (auto& e : a.periods) e.value *= 1.14;
  for (auto& e : b.periods) e.value *= 1.16;
  EXPECT_EQ(score(tr.truth, a).wrong, 0u);
  EXPECT_GT(score(tr.truth, b).wrong, 0.95 * b.periods.size());
}

TEST(Score, RejectedCorrectCounted) {
  const SynthTrace tr = generate(preset("clean"), 2, 10);
  PipelineOutput o = oracle(tr.truth);
  o.rejected = {o.periods[5], {o.periods[6].sample, o.periods[6].value * 2}};
  const Score s = score(tr.truth, o);
  EXPECT_EQ(s.rejected, 2u);
  EXPECT_EQ(s.rejected_correct, 1u);
}

TEST(Score, CoverageExcludesStartEndAndGaps) {
  SynthParams p = preset("clean");
  p.blocked_intervals = {{5.0, 6.0}};
  p.not_driven_intervals = {{10.0, 11.0}};
  const SynthTrace tr = generate(p, 2, 15);
  ASSERT_EQ(tr.truth.stalls.size(), 1u);
  ASSERT_EQ(tr.truth.not_driven.size(), 1u);
  // a pipeline that produces nothing for 3 turns after each gap and at the very start
  PipelineOutput o = oracle(tr.truth);
  PipelineOutput thin;
  thin.distance_mm = o.distance_mm;
  const auto& c = tr.truth.rev_pos;
  auto after_gap = [&](uint64_t s) {
    for (const Interval& iv : {tr.truth.stalls[0], tr.truth.not_driven[0]}) {
      // boundaries after the gap end: the unit in progress at iv.end plus 2 settle units
      size_t k = 0;
      while (k < c.size() && c[k] < iv.end) ++k;
      if (k + 2 < c.size() && s >= iv.start && s < c[k + 2]) return true;
    }
    return false;
  };
  for (const auto& e : o.periods)
    if (e.sample > c[2] && !after_gap(e.sample)) thin.periods.push_back(e);
  const Score s = score(tr.truth, thin);
  EXPECT_DOUBLE_EQ(s.coverage, 1.0);
  // but one more missing unit is noticed
  thin.periods.erase(thin.periods.begin() + thin.periods.size() / 2);
  EXPECT_LT(score(tr.truth, thin).coverage, 1.0);
}

TEST(Score, StallMatching) {
  SynthParams p = preset("clean");
  p.blocked_intervals = {{5.0, 6.0}, {10.0, 10.5}, {15.0, 17.0}};
  const SynthTrace tr = generate(p, 2, 20);
  ASSERT_EQ(tr.truth.stalls.size(), 3u);
  const double fs = tr.truth.sample_rate;
  const auto& st = tr.truth.stalls;
  PipelineOutput o = oracle(tr.truth);
  o.stall_starts = {
      st[0].start + static_cast<uint64_t>(0.1 * fs),   // 0.1 s latency
      st[0].start + static_cast<uint64_t>(0.5 * fs),   // repeat (chatter) inside stall 0
      st[1].end + static_cast<uint64_t>(0.2 * fs),     // 0.7 s after start: matched but late
      st[2].start - static_cast<uint64_t>(0.2 * fs),   // too early: false; stall 2 missed
      static_cast<uint64_t>(2.0 * fs),                 // plain false alarm
  };
  const Score s = score(tr.truth, o);
  EXPECT_EQ(s.stalls_true, 3u);
  EXPECT_EQ(s.stalls_detected, 2u);
  EXPECT_EQ(s.stalls_missed, 1u);
  EXPECT_EQ(s.stalls_late, 1u);
  EXPECT_EQ(s.stall_repeats, 1u);
  EXPECT_EQ(s.false_stalls, 2u);
  EXPECT_NEAR(s.stall_latency_s[0], 0.1, 2 / fs);
  EXPECT_NEAR(s.stall_latency_s[1], 0.7, 2 / fs);
  EXPECT_LT(s.stall_latency_s[2], 0);
  EXPECT_NEAR(s.stall_latency_max_s, 0.7, 2 / fs);
  // 0.04 s early is accepted (latency 0)
  o.stall_starts = {st[0].start - static_cast<uint64_t>(0.04 * fs)};
  EXPECT_EQ(score(tr.truth, o).stalls_detected, 1u);
  EXPECT_EQ(score(tr.truth, o).stall_latency_s[0], 0.0);
}

TEST(Score, DistanceError) {
  const SynthTrace tr = generate(preset("clean"), 2, 10);
  PipelineOutput o = oracle(tr.truth);
  o.distance_mm = tr.truth.distance_mm * 1.01;
  EXPECT_NEAR(score(tr.truth, o).distance_error_pct, 1.0, 1e-9);
  o.distance_mm = tr.truth.distance_mm * 0.98;
  EXPECT_NEAR(score(tr.truth, o).distance_error_pct, -2.0, 1e-9);
}

TEST(Score, ToothMode) {
  const SynthTrace tr = generate(preset("mixed"), 5, 60);
  PipelineOutput o = oracle(tr.truth, ScoreMode::Tooth);
  Score s = score(tr.truth, o);
  EXPECT_EQ(s.mode, ScoreMode::Tooth);
  EXPECT_EQ(s.wrong, 0u);
  EXPECT_DOUBLE_EQ(s.coverage, 1.0);
  EXPECT_GT(s.units_true, 11 * tr.truth.rev_pos.size());
  // wheel-mode periods scored as tooth mode are all wrong
  PipelineOutput w = oracle(tr.truth);
  w.mode = ScoreMode::Tooth;
  s = score(tr.truth, w);
  EXPECT_EQ(s.wrong, s.period_events);
  EXPECT_NE(s.to_string().find("tooth:"), std::string::npos);
}

TEST(Score, CoverageIndependentOfPeakPhase) {
  const SynthTrace tr = generate(preset("clean"), 4, 60);
  const auto& c = tr.truth.rev_pos;
  // one event per turn, jittering +-3 samples around the turn boundary
  PipelineOutput o, half;
  uint64_t lcg = 12345;
  for (size_t k = 1; k < c.size(); ++k) {
    lcg = lcg * 6364136223846793005ull + 1442695040888963407ull;
    const int jit = static_cast<int>((lcg >> 33) % 7) - 3;
    const uint64_t s = static_cast<uint64_t>(std::llround(c[k])) + jit;
    o.periods.push_back({s, c[k] - c[k - 1]});
    if (k % 2 == 0) half.periods.push_back({s, c[k] - c[k - 1]});
  }
  const Score s = score(tr.truth, o);
  EXPECT_EQ(s.wrong, 0u);
  EXPECT_GT(s.coverage, 0.995);
  EXPECT_NEAR(score(tr.truth, half).coverage, 0.5, 0.01);
}
