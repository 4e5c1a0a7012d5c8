// glint test support: deterministic signal-level synthesiser of ONE wheel's IR
// sensor trace, with ground truth. Host only (C++17, STL).
//
// Physics (paper §2-3, DESIGN.md "sim/" table):
//   * wheel angle theta (in turns) integrated per sample from the actual speed
//     omega (turns/sample); omega follows the commanded speed 1/P_cmd with a
//     first-order response (tau_speed_s, ~30 ms); while not driven it decays to
//     rest (tau_stop_s, ~50 ms); while blocked it is 0 (angle frozen).
//   * reflected intensity at sample n (8-bit counts):
//       offset(t) + ecc_pkpk*amp(t)*dip(theta) * shape(theta + ecc_phase)
//       + tooth_pkpk * a_k * tooth(teeth*theta + j(theta))
//       + white noise + spikes + bursts
//     shape() has pk-pk 1 (cosine / skewed / flat minima, optional 2nd and 3rd
//     harmonics), tooth() is a rounded triangle with pk-pk 1, a_k and j() are
//     fixed per-tooth amplitude and phase irregularities (hand-made plastic gear).
//   * then ADC: x4 for 10-bit, rounded to the nearest integer, clipped to the range.
//
// All levels in SynthParams are in 8-bit ADC counts; with adc_bits = 10 the
// intensity is multiplied by 4 before quantisation (same light, finer ADC).
//
// Determinism: every random process draws from its own std::mt19937_64 stream
// derived from (seed, stream id) with splitmix64; uniform and normal variates are
// produced by our own transforms (53-bit uniform, Marsaglia polar normal), never
// by std::*_distribution, so the same seed gives the same bytes on any compiler.
// Turning one feature on does not change the random draws of the others.
#pragma once

#include <cmath>
#include <cstdint>
#include <string>
#include <utility>
#include <vector>

namespace glint {
namespace test {

/// Shape of the low-frequency (one cycle per wheel turn) eccentricity signal.
enum class EccShape : uint8_t {
  Cosine = 0,      ///< -cos(2*pi*u) (+ optional harmonics)
  Skewed = 1,      ///< phase-warped cosine: rise and fall of different length (ecc_skew)
  FlatMinima = 2,  ///< flat minimum over flat_fraction of the turn, raised-cosine hump elsewhere
};

/// A time interval in seconds [start_s, end_s).
struct TimeInterval {
  double start_s;
  double end_s;
};

/// A sample interval [start, end) (end exclusive).
struct Interval {
  uint64_t start;
  uint64_t end;
};

struct SynthParams {
  // --- sampling, wheel geometry, ADC ---------------------------------------
  double sample_rate = 250000.0 / 210.0;  ///< Hz per wheel, paper eq. 5 (1190.476)
  double diameter_mm = 11.5;              ///< wheel diameter D (paper eq. 1-2)
  int teeth = 12;                         ///< gear teeth per wheel turn
  int adc_bits = 8;                       ///< 8 (0..255) or 10 (0..1023, levels x4)

  // --- speed -----------------------------------------------------------------
  double period = 130.0;            ///< commanded samples per wheel turn at start (P)
  double tau_speed_s = 0.030;       ///< first-order speed response to command changes / restarts
  double tau_stop_s = 0.050;        ///< deceleration time constant when not driven
  double speed_jitter = 0.003;      ///< relative speed wander (Ornstein-Uhlenbeck sigma)
  double speed_jitter_tau_s = 0.3;  ///< correlation time of the speed wander
  double friction_ripple = 0.01;    ///< relative speed modulation over one turn (glue residue, eccentric load)

  bool speed_steps = false;            ///< random steps among speed_set (never the same twice in a row)
  double speed_dwell_min_s = 2.0;      ///< dwell at each speed, uniform in [min,max]
  double speed_dwell_max_s = 6.0;
  std::vector<double> speed_set = {90, 98, 106, 114, 122, 130, 138, 146, 154, 160};  ///< calibrated P (paper §4)
  std::vector<std::pair<double, double>> speed_schedule;  ///< explicit (t_s, P) commands; overrides speed_steps

  double load_factor = 1.0;          ///< speed factor while loaded (0.65 = 35 % slower); 1 = no load steps
  double load_first_s = 4.0;         ///< time of the first load step
  double load_dwell_min_s = 5.0;     ///< loaded / unloaded dwell, uniform in [min,max];
  double load_dwell_max_s = 12.0;    ///<   load_dwell_max_s <= 0: the first step persists to the end

  double warm_gain = 0.0;            ///< motor warming: speed x (1 + gain*(1-exp(-t/tau))), paper: 0.10-0.20
  double warm_tau_s = 50.0;          ///< warming time constant (done in ~2-3 minutes)

  // --- interruptions: blocked wheel and not-driven motor -----------------------
  double events_start_s = 3.0;       ///< no random blocked / not-driven event before this time
  double interruption_gap_min_s = 3.0;  ///< minimum driven, free-running time between two random events
  double blocked_per_min = 0.0;      ///< random blocked intervals (wheel frozen while driven) per minute
  double blocked_min_s = 0.5;
  double blocked_max_s = 2.0;
  double not_driven_per_min = 0.0;   ///< random not-driven intervals (driven = 0, wheel coasts to rest)
  double not_driven_min_s = 0.5;
  double not_driven_max_s = 3.0;
  std::vector<TimeInterval> blocked_intervals;     ///< explicit blocked intervals (added to random ones)
  std::vector<TimeInterval> not_driven_intervals;  ///< explicit not-driven intervals

  // --- optics ------------------------------------------------------------------
  double offset = 90.0;              ///< mean intensity (middle of the eccentric swing), counts
  double ecc_pkpk = 30.0;            ///< eccentric component peak-to-peak, counts
  double tooth_pkpk = 6.0;           ///< tooth component peak-to-peak, counts
  EccShape ecc_shape = EccShape::Cosine;
  double ecc_skew = 0.5;             ///< Skewed: phase warp in (-0.9, 0.9)
  double flat_fraction = 0.35;       ///< FlatMinima: fraction of the turn at the flat minimum
  double ecc_h2 = 0.10;              ///< 2nd harmonic, relative to the fundamental
  double ecc_h2_phase = 0.7;         ///< radians
  double ecc_h3 = 0.0;               ///< 3rd harmonic, relative
  double ecc_h3_phase = 0.0;
  double ecc_phase = -1.0;           ///< eccentric phase in turns; < 0: drawn from the seed
  double tooth_rounding = 0.5;       ///< 0 = sharp triangle, 1 = cosine
  double tooth_jitter = 0.03;        ///< per-tooth phase irregularity, sigma in tooth pitches
  double tooth_amp_var = 0.10;       ///< per-tooth amplitude irregularity, relative sigma

  double offset_drift_per_min = 0.0;  ///< counts per minute (+30: paper-like warming of the IR LED)
  double offset_drift_span = 60.0;    ///< drift reverses after this many counts (ping-pong); <= 0: unbounded
  double amp_drift_per_min = 0.0;     ///< relative eccentric+tooth amplitude change per minute (-0.1 = -10 %/min)
  double amp_drift_span = 0.5;        ///< |relative change| limit, ping-pong

  // sideways wheel displacement (paper §3.1): events of 2-10 turns
  double dips_per_min = 0.0;
  double dip_turns_min = 2.0;
  double dip_turns_max = 10.0;
  double dip_amp_min = 0.3;          ///< eccentric amplitude factor during a dip, uniform in [min,max]
  double dip_amp_max = 0.6;
  double dip_flatten_prob = 0.5;     ///< probability that a dip (also) flattens the max peaks
  double dip_flatten_level = 0.1;    ///< flattened top at this shape level (shape spans -0.5..0.5)

  // --- noise ---------------------------------------------------------------------
  double noise_sigma = 1.0;          ///< white Gaussian noise, counts
  double spike_prob = 0.0;           ///< probability per sample of a single-sample spike
  double spike_amp_min = 15.0;       ///< spike magnitude uniform in [min,max], random sign
  double spike_amp_max = 60.0;
  double spike_positive = 0.5;       ///< fraction of spikes that are positive
  double bursts_per_s = 0.0;         ///< Poisson bursts (IR emitters, H-bridges)
  double burst_schedule_period_s = 0.0;  ///< > 0: bursts tied to a periodic communication schedule
  double burst_schedule_prob = 0.5;  ///< probability that a schedule slot carries a burst
  double burst_schedule_jitter_s = 0.002;  ///< uniform +- jitter of a scheduled burst start
  int burst_len_min = 3;             ///< consecutive corrupted samples, uniform in [min,max]
  int burst_len_max = 20;
  double burst_amp_min = 10.0;       ///< burst offset magnitude uniform in [min,max], random sign
  double burst_amp_max = 80.0;
  double burst_noise_sigma = 6.0;    ///< extra white noise inside a burst
};

/// Named presets (8-bit): clean, spikes, weak, flat_minima, skewed, offset_drift,
/// amp_drift, load_step, speed_steps, warming, blocked, not_driven,
/// strong_teeth, high_offset, bursts, dips, mixed. Throws std::invalid_argument
/// for an unknown name.
SynthParams preset(const std::string& name);
/// All preset names, in a stable order.
const std::vector<std::string>& preset_names();

/// Set a scalar field by name ("noise_sigma", "ecc_shape" = 0/1/2, "speed_steps" = 0/1, ...).
/// Returns false for an unknown name. Vector fields are not settable this way.
bool set_param(SynthParams& p, const std::string& name, double value);
/// All scalar fields and their values, in declaration order (for logs / truth JSON).
std::vector<std::pair<std::string, double>> param_values(const SynthParams& p);

/// Ground truth that the scorer needs (also what glint-synth writes as JSON).
struct SynthTruth {
  double sample_rate = 0;
  uint64_t samples = 0;
  double diameter_mm = 0;
  int teeth = 12;
  int adc_bits = 8;
  /// Fractional sample position x at which theta crossed the integer turn k
  /// (k = floor(theta0)+1, +2, ...), linearly interpolated between samples:
  /// theta(floor(x)) < k <= theta(floor(x)+1). The first sample that "sees" the
  /// completed turn is ceil(x). Strictly increasing.
  std::vector<double> rev_pos;
  /// First sample index that sees revolution k completed (ceil of rev_pos[k]).
  uint64_t rev_sample(size_t k) const { return static_cast<uint64_t>(std::ceil(rev_pos[k])); }
  /// Same for each 1/teeth of a turn (tooth-mode truth).
  std::vector<double> tooth_pos;
  std::vector<Interval> stalls;      ///< driven && blocked runs of samples
  std::vector<Interval> not_driven;  ///< driven == 0 runs of samples
  std::vector<Interval> blocked;     ///< all blocked runs (angle frozen), driven or not
  std::vector<Interval> dips;        ///< sideways-displacement dips (information only)
  std::vector<Interval> bursts;      ///< corrupted-sample bursts (information only)
  /// Changes of the commanded speed (information only): (sample, commanded
  /// period P_cmd / load factor, samples per turn, before warming and jitter).
  std::vector<std::pair<uint64_t, double>> speed_changes;
  uint64_t spikes = 0;               ///< number of spikes injected
  double theta0 = 0;                 ///< angle at sample 0, turns
  double turns = 0;                  ///< theta(last sample) - theta(0)
  double distance_mm = 0;            ///< turns * pi * D: true wheel travel over the trace
};

struct SynthTrace {
  std::vector<uint16_t> adc;   ///< ADC samples
  std::vector<uint8_t> driven; ///< 1 while the motor is driven
  SynthTruth truth;
  std::vector<double> theta;   ///< wheel angle in turns at each sample
  std::vector<float> period;   ///< true instantaneous period (samples per turn) at each sample; +inf when still

  uint64_t size() const { return adc.size(); }
  /// True instantaneous period at sample n (samples per wheel turn), +inf if the wheel is still.
  double true_period(uint64_t n) const { return period[n]; }
  /// True distance travelled from sample s0 to sample s1 (s0 <= s1 < size()), mm.
  double distance_mm(uint64_t s0, uint64_t s1) const;
  /// Completed revolutions (crossings of integer turns) in the trace.
  uint64_t revolutions() const { return truth.rev_pos.size(); }
};

/// Generate `seconds` of one wheel's trace. Deterministic in (params, seed, seconds);
/// with the same params and seed a shorter trace is a prefix of a longer one
/// (ADC, driven and truth up to its end).
SynthTrace generate(const SynthParams& p, uint64_t seed, double seconds);
/// Same, by sample count.
SynthTrace generate_samples(const SynthParams& p, uint64_t seed, uint64_t samples);

/// Table-2-style levels of a trace segment: mean of per-revolution max and min
/// (over whole revolutions in [s0, s1)), like the paper's "averaged for 10 rotations".
struct Levels {
  double max = 0, min = 0, pkpk = 0;
  int revolutions = 0;
};
Levels measure_levels(const SynthTrace& tr, uint64_t s0, uint64_t s1);

}  // namespace test
}  // namespace glint
