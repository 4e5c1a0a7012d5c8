// glint/sim/optics.hpp — what the IR reflective sensor (TCNC1000-like:
// emitter + phototransistor) sees of the motor–wheel gear, and the ADC.
//
// Geometry (paper §2, Fig. 1d, Fig. 12b): the sensor looks at the unpainted
// wheel gear under 60° declination. The reflected intensity falls with the
// sensor–surface distance; that distance is modulated by
//   * the 12 gear teeth (high frequency, 12 cycles per wheel turn),
//   * the wheel's eccentricity (< 0.1 mm; one cycle per turn),
//   * sideways wheel displacement events (change the peak amplitude),
// and the ground-gear modification (α = 2–4° grinding, Fig. 12b) raises the
// reflected amplitude. The phototransistor integrates the light during the
// emitter's on-time (timerMeasurement: exposure sets intensity), saturates,
// and the 10-bit ADC is read as 8 bits (ADLAR: the top 8 bits).
// Units: mm for geometry (names say so), volts at the ADC input, counts.
#pragma once

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <vector>

#include "exact_floor.hpp"
#include "param_table.hpp"
#include "rng.hpp"

namespace glint {
namespace sim {

struct OpticsParams {
  double declination_deg;     ///< sensor axis to gear surface (paper: 60°)
  double gap_mm;              ///< nominal sensor–gear-surface distance along the beam, mm
  double ecc_mm;              ///< wheel eccentricity (radial run-out amplitude), mm (< 0.1)
  double ecc_phase_rad;       ///< angle of the eccentricity's maximum, rad
  double flat_frac;           ///< moulding flats: the run-out profile is flat where |cos| > 1 - flat_frac
                              ///  (unmodified gears: flat / elongated extrema; 0 = none)
  double tooth_depth_mm;      ///< effective depth of the tooth relief seen by the sensor, mm
  double ground_alpha_deg;    ///< ground-gear modification angle (0 = unmodified; paper 2–4°)
  double lobe_sigma_deg;      ///< width (sigma) of the surface's scattering lobe around the mirror direction, deg
  double lobe_frac;           ///< fraction of the reflected light in that lobe (the rest is Lambertian)
  double gain_v;              ///< sensor output at the nominal gap, full exposure, for a surface
                              ///  whose lobe points at the sensor, V (sets the level)
  double dark_v;              ///< output with no reflection (ambient, leakage), V
  double sat_v;               ///< phototransistor saturation voltage, V
  double exposure_tau_s;      ///< phototransistor response time constant, s
  double adc_vref_v;          ///< ADC reference, V (AVcc 3.3 V or the Li-Po)
  // Hand-made gear irregularities (per tooth), relative.
  double tooth_amp_sigma;     ///< sigma of the per-tooth relief amplitude, relative
  double tooth_phase_sigma;   ///< sigma of the per-tooth angular position, fraction of a tooth pitch
  // Sideways wheel displacement events (§3.1), clocked by the wheel's turns.
  double disp_rate_per_turn;  ///< events per wheel turn (Poisson in turns)
  double disp_mm_max;         ///< axial displacement magnitude, uniform in [0, max], mm, random sign
  double disp_len_turns_min;  ///< event length, uniform in [min, max] wheel turns
  double disp_len_turns_max;
  /// Identity of this physical gear (not a physics.toml key: set by the
  /// robot profiles): the per-tooth irregularities are drawn from it, so a
  /// profile's gear is the same in every run. 0 = draw them from the run's
  /// (seed, robot, wheel).
  uint64_t gear_seed;
};

void read_params(ParamTable& t, OpticsParams& p);

/// The shape of one gear over a turn (GearOptics::kTable points), apart from
/// the amplitudes: the run-out's clamped cosine (times ecc_mm) and the
/// teeth's relief sum h (tooth_depth_mm x (h - 0.5)). It follows from
/// ecc_phase_rad, flat_frac, the tooth irregularities (gear_seed, or the
/// run's seed, robot and wheel) alone; GearOptics::init()'s costly part
/// (~2,000 cosines), computed once for many GearOptics of one gear (the
/// profile fit changes only ecc_mm, gap_mm and gain_v).
struct GearShape {
  std::vector<double> runout;  ///< clamped cos(angle - ecc_phase) / (1 - flat_frac), per table point
  std::vector<double> teeth;   ///< the teeth's relief sum h, per table point
};

/// One wheel's gear and sensor. Deterministic per (seed, robot, wheel).
///
/// Model (details and sources in sim/physics.toml):
///   x(angle)  = [run-out(angle) + teeth(angle)] / sin(declination)   (beam-distance change, mm;
///               a fixed table of kTable points per turn, linearly interpolated)
///             + displacement(turns) * cos(declination)
///   I         = R(90° - declination - alpha) * (gap / (gap + x))^2  (inverse square around the gap;
///               R: Lambertian + a lobe of width lobe_sigma around the mirror direction)
///   volts     = min(sat, dark + gain * (1 - exp(-exposure / tau)) * I)
class GearOptics {
 public:
  static constexpr int kTable = 1024;  ///< table points per wheel turn (85.3 per tooth)
  static constexpr int kTeeth = 12;    ///< paper eq. 1

  void init(const OpticsParams& p, uint64_t seed, uint64_t robot_index, int wheel);
  /// init() with the gear's shape given: shape(p, seed, robot_index, wheel)
  /// of these parameters or of any that differ from them in ecc_mm, gap_mm,
  /// gain_v, tooth_depth_mm and the optical and displacement keys only.
  void init(const OpticsParams& p, uint64_t seed, uint64_t robot_index, int wheel, const GearShape& shape);
  static GearShape shape(const OpticsParams& p, uint64_t seed, uint64_t robot_index, int wheel);
  /// Sensor voltage at the ADC input (before noise) at wheel angle `angle`
  /// (rad, unbounded), with the emitter on for `exposure_s`; `turns_driven`
  /// (true wheel turns so far, non-decreasing) clocks the displacement events.
  __attribute__((always_inline)) inline double volts(double angle, double exposure_s, double turns_driven);
  /// Noise-free 8-bit level for a wheel angle at the paper's exposure
  /// (140 µs), without displacement, unquantised (volts / vref * 256,
  /// clipped to 0..255.75): for profile checks (Table 2 max / min).
  double counts8(double angle) const;
  /// The relative reflectance R for declination and alpha (for tests/fits).
  static double reflectance(const OpticsParams& p);
  /// Current displacement (mm, signed; 0 outside an event), after the last volts().
  double displacement_mm() const { return disp_now_mm_; }
  const OpticsParams& params() const { return p_; }

 private:
  double static_volts(double x_mm, double expo) const;
  double table_x(double angle) const;
  void next_event(double from_turn);

  OpticsParams p_{};
  // (implementation state: the beam-distance table, displacement schedule)
  std::vector<float> x_tab_;          ///< beam-distance change per table point, mm (kTable + 1)
  double gain_r_ = 0;                 ///< gain_v * R(alpha)
  double dmin_mm_ = 0;                ///< 0.05 * gap_mm: the least sensor-surface distance
  double inv_sin_ = 1, disp_cos_ = 0;
  double expo_s_ = -1, expo_f_ = 0;   ///< cached exposure factor for expo_s_
  Rng disp_rng_;
  double disp_next_turn_ = 0, disp_end_turn_ = 0, disp_mm_ = 0, disp_len_ = 1;
  double disp_now_mm_ = 0;
};

/// The ATmega88 ADC: 10-bit conversion of `volts` against `vref`, clipped to
/// 0..1023, then read as 8 bits with ADLAR (the top 8 bits: floor(code / 4))
/// when `bits` is 8, or the full 10-bit code when `bits` is 10.
uint16_t adc_convert(double volts, double vref, int bits);

// --------------------------------------------------------------------------
// Noise at the sensor / ADC (paper §2, Fig. 6, Fig. 8).
struct NoiseParams {
  double white_v;             ///< white noise sigma at the ADC input, V
  double hbridge_v;           ///< interference amplitude when the H-bridges were driven in this cycle, V
  double mcu_v;               ///< microcontroller switching interference sigma, V (motor board)
  double second_board_v;      ///< extra interference sigma when the main board runs (Fig. 8b), V
  // IR communication emitters switching (each gate 20 mA): when a message is
  // sent during a sample, spikes; long messages give bursts.
  double comm_rate_hz;        ///< messages per second (a configurable schedule)
  double comm_len_s;          ///< length of one message, s
  double comm_hit_prob;       ///< probability a sample during a message is corrupted
  double comm_spike_v;        ///< spike magnitude, uniform in [0.5, 1] x this, random sign, V
};

void read_params(ParamTable& t, NoiseParams& p);

/// The noise of one wheel's sensor channel. Switches come from the scenario.
class SensorNoise {
 public:
  struct Switches {
    bool white = true, hbridge = true, mcu = true, comm = true, second_board = false;
  };
  void init(const NoiseParams& p, const Switches& s, uint64_t seed, uint64_t robot_index, int wheel);
  /// Noise voltage to add to the sample taken at time t_s; `driven` says
  /// whether the H-bridges drove this wheel's motor in the motion phase
  /// before the sample.
  __attribute__((always_inline)) inline double volts(double t_s, bool driven);
  /// Whether a communication message was being sent at the last volts() call.
  bool sending() const { return sending_; }
  /// Messages started so far (up to the last volts() call).
  uint64_t messages() const { return messages_; }

 private:
  NoiseParams p_{};
  Switches s_{};
  Rng white_, comm_, hit_;
  double comm_next_s_ = 0, comm_end_s_ = -1;
  double comm_start_s_ = -1;          ///< comm_end_s_ - comm_len_s (as the test of a sample computes it)
  double sigma_ = 0;                  ///< combined sigma of the normal terms (switches applied)
  double hb_ = 0;                     ///< H-bridge interference amplitude (0 if switched off)
  bool sending_ = false;
  uint64_t messages_ = 0;
};

// --------------------------------------------------------------------------
// The per-sample functions, inline (the robot calls them once per sample).

inline double GearOptics::table_x(double angle) const {
  const double u = angle * (kTable / (2.0 * 3.14159265358979323846));
  const double f = exact_floor(u);
  const int64_t i = int64_t(f);
  const int j = int(i & (kTable - 1));
  const double a = x_tab_[j];
  return a + (u - f) * (double(x_tab_[j + 1]) - a);
}

inline double GearOptics::static_volts(double x_mm, double expo) const {
  double d = p_.gap_mm + x_mm;
  if (d < dmin_mm_) d = dmin_mm_;  // the surface cannot touch the sensor
  const double g = p_.gap_mm / d;
  const double v = p_.dark_v + gain_r_ * expo * g * g;
  return v < p_.sat_v ? v : p_.sat_v;
}

inline double GearOptics::volts(double angle, double exposure_s, double turns_driven) {
  if (exposure_s != expo_s_) {
    expo_s_ = exposure_s;
    expo_f_ = exposure_s > 0 ? 1.0 - std::exp(-exposure_s / p_.exposure_tau_s) : 0.0;
  }
  double x = table_x(angle);
  disp_now_mm_ = 0;
  if (turns_driven >= disp_next_turn_) {
    while (turns_driven >= disp_end_turn_) next_event(disp_end_turn_);
    if (turns_driven >= disp_next_turn_) {
      // Smooth bump 16 u^2 (1-u)^2: 0 at both ends, 1 in the middle.
      const double u = (turns_driven - disp_next_turn_) / disp_len_;
      const double w = 4.0 * u * (1.0 - u);
      disp_now_mm_ = disp_mm_ * w * w;
      x += disp_now_mm_ * disp_cos_;
    }
  }
  return static_volts(x, expo_f_);
}

inline uint16_t adc_convert(double volts, double vref, int bits) {
  // ATmega88 datasheet: ADC = Vin * 1024 / Vref, 0..1023; with ADLAR the
  // result is left-adjusted and ADCH holds the top 8 bits (code >> 2).
  double c = volts / vref * 1024.0;
  if (!(c > 0.0)) c = 0.0;  // also NaN
  int code = c >= 1023.0 ? 1023 : int(c);
  return bits == 8 ? uint16_t(code >> 2) : uint16_t(code);
}

inline double SensorNoise::volts(double t_s, bool driven) {
  const double n = white_.normal();
  const double u = white_.uniform();
  // H-bridge: the bridges switched the motor off just before the measurement
  // phase; the ringing of that edge is still there at the sample, with a
  // random phase relative to it: uniform in [-hbridge_v, hbridge_v].
  double v = sigma_ * n + (driven ? hb_ * (2.0 * u - 1.0) : 0.0);
  // Between messages (the common case): no new one, none being sent (the
  // test below: t_s >= comm_end_s_), nothing drawn.
  if (__builtin_expect(t_s < comm_next_s_ && t_s >= comm_end_s_, 1)) {
    sending_ = false;
    return v;
  }
  if (t_s >= comm_next_s_) {
    while (t_s >= comm_next_s_) {
      ++messages_;
      comm_end_s_ = comm_next_s_ + p_.comm_len_s;
      comm_start_s_ = comm_end_s_ - p_.comm_len_s;
      comm_next_s_ = comm_end_s_ + comm_.exponential(std::max(1.0 / p_.comm_rate_hz - p_.comm_len_s, 1e-6));
    }
  }
  sending_ = t_s < comm_end_s_ && t_s >= comm_start_s_;
  if (sending_ && hit_.uniform() < p_.comm_hit_prob) {
    // A 20 mA gate switching during the conversion: a spike of either sign.
    const double m = p_.comm_spike_v * hit_.uniform(0.5, 1.0);
    v += hit_.bernoulli(0.5) ? m : -m;
  }
  return v;
}

}  // namespace sim
}  // namespace glint
