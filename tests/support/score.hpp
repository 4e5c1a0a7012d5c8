// glint test support: scores a pipeline's outputs against synthesiser truth.
// Host only (C++17, STL).
//
// Definitions (all in the selected mode: "unit" = one wheel revolution in wheel
// mode, one tooth pitch (1/teeth turn) in tooth mode; unit boundaries are the
// truth crossings rev_pos / tooth_pos, fractional sample positions):
//
//  * A period event at sample s (the sample whose update() returned it) has
//    value v in samples per unit. Let c_k be the last boundary with c_k <= s.
//    Reference periods: d_done = c_k - c_{k-1} (the unit that ENDED closest
//    before s) and d_prog = c_{k+1} - c_k (the unit in progress at s; known in
//    hindsight). The event is CORRECT if |v - d|/d <= tol (0.15) for d_done or
//    d_prog; with accept_between (default on) also if v lies between them
//    (widened by tol), provided neither unit overlaps a stall or a not-driven
//    interval: a one-unit window that straddles a speed step legitimately has a
//    length between the two. Otherwise it is WRONG (short if v < the nearest
//    reference, long otherwise). An event before two boundaries exist has no
//    reference and counts as wrong. So a lag of one unit is not counted wrong,
//    a lag of two units (or an averaging filter still settling after a step of
//    more than tol) is.
//  * Coverage: among "scorable" units - not overlapping a true stall or
//    not-driven interval, not among the first skip_first or last skip_last
//    units of the trace, not among the first settle_after_gap units after a stall
//    or not-driven interval ends - the fraction that are covered by a correct
//    period event. Correct events are matched one-to-one, in sample order: an
//    event at s (c_{k-1} <= s < c_k: it falls in unit k) covers unit k-1 if
//    that is still uncovered (it reports the unit that just ended), else
//    unit k. So one event per turn covers every turn whatever the phase of
//    the detected peak relative to the angle origin, one event every two
//    turns covers half of them, and a lag of one unit is not penalised.
//    skip_first / skip_last /
//    settle_after_gap are given in REVOLUTIONS and multiplied by teeth in tooth
//    mode.
//  * Distance error % = 100 * (measured - true) / true (true: theta travel of the
//    whole trace * pi * D).
//  * Stalls: a stall_start at sample s MATCHES the true stall [a, b) if
//    a - stall_early_s*fs <= s < b + stall_late_s*fs (defaults 0.05 s, 0.3 s).
//    For each true stall, latency = (first matching stall_start - a)/fs, clamped
//    at 0; no match = missed; latency > stall_target_s (0.3 s) = late.
//    A stall_start that matches no true stall is a false stall; further
//    stall_starts matching an already detected stall are "repeats" (chatter).
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "synth.hpp"

namespace glint {
namespace test {

enum class ScoreMode : uint8_t { Wheel = 0, Tooth = 1 };

struct PeriodEvent {
  uint64_t sample;
  double value;  ///< samples per unit (per turn in wheel mode, per tooth in tooth mode)
};

/// What a pipeline run produced (e.g. parsed from `glint detect` EVENTS.csv + SUMMARY.json,
/// or collected from WheelChannel::update()).
struct PipelineOutput {
  std::vector<PeriodEvent> periods;   ///< accepted period events, in sample order
  std::vector<PeriodEvent> rejected;  ///< rejected raw periods (optional)
  std::vector<uint64_t> stall_starts;
  std::vector<uint64_t> stall_ends;
  double distance_mm = 0;             ///< final odometer reading
  ScoreMode mode = ScoreMode::Wheel;
  int teeth = 12;
};

struct ScoreOptions {
  double tol = 0.15;            ///< relative period tolerance
  bool accept_between = true;   ///< accept values between the done and in-progress references
  int skip_first = 2;           ///< revolutions excluded from coverage at the trace start
  int skip_last = 1;            ///< ... at the trace end
  int settle_after_gap = 2;     ///< ... after each stall / not-driven interval
  double stall_early_s = 0.05;  ///< a stall_start may precede the true stall by this much
  double stall_late_s = 0.3;    ///< ... and follow its end by this much
  double stall_target_s = 0.3;  ///< latency above this counts as late
};

/// A wrong period event and the references it was judged against.
struct WrongEvent {
  uint64_t sample;
  double value;
  double ref_done;  ///< samples of the unit that ended last (0 = none)
  double ref_prog;  ///< samples of the unit in progress (0 = none)
};

struct Score {
  ScoreMode mode = ScoreMode::Wheel;
  uint64_t period_events = 0;
  uint64_t wrong = 0;        ///< wrong period events (see header comment)
  uint64_t wrong_short = 0;
  uint64_t wrong_long = 0;
  double wrong_rate = 0;     ///< wrong / period_events (0 if none)
  uint64_t rejected = 0;         ///< rejected events
  uint64_t rejected_correct = 0; ///< rejected events whose value was actually correct
  uint64_t units_true = 0;       ///< true boundaries (revolutions or teeth) in the trace
  uint64_t units_scored = 0;     ///< scorable units
  uint64_t units_covered = 0;
  double coverage = 0;           ///< units_covered / units_scored (1 if none scorable)
  double distance_true_mm = 0;
  double distance_measured_mm = 0;
  double distance_error_pct = 0;
  uint64_t stalls_true = 0;
  uint64_t stalls_detected = 0;
  uint64_t stalls_missed = 0;
  uint64_t stalls_late = 0;
  uint64_t false_stalls = 0;
  uint64_t stall_repeats = 0;
  double stall_latency_mean_s = 0;  ///< over detected stalls
  double stall_latency_max_s = 0;
  std::vector<double> stall_latency_s;  ///< per true stall; < 0 = missed
  std::vector<WrongEvent> wrong_events;  ///< every wrong period event, in order

  /// One readable line, e.g.
  /// "wheel: periods=912 wrong=0 (0/912) coverage=99.6% dist_err=+0.12% rejected=3(0 ok) stalls=4/4 lat_max=0.118s late=0 false=0"
  std::string to_string() const;
};

Score score(const SynthTruth& truth, const PipelineOutput& out, const ScoreOptions& opt = ScoreOptions());

}  // namespace test
}  // namespace glint
