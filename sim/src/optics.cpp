// Gear optics (IR reflective sensor looking at the motor–wheel gear) and the
// ATmega88 ADC. See optics.hpp for the model and sim/physics.toml for every
// value and its source.
#include "glint/sim/optics.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

namespace glint {
namespace sim {

namespace {
constexpr double kPi = 3.14159265358979323846;
constexpr double kDeg = kPi / 180.0;
/// The paper's exposure: timerMeasurement = 35 ticks at 250 kHz (§2, Fig. 3).
constexpr double kPaperExposureS = 35.0 / 250000.0;
}  // namespace

void read_params(ParamTable& t, OpticsParams& p) {
  t.get("declination_deg", p.declination_deg, 10.0, 90.0);
  t.get("gap_mm", p.gap_mm, 0.05, 10.0);
  t.get("ecc_mm", p.ecc_mm, 0.0, 0.5);
  t.get("ecc_phase_rad", p.ecc_phase_rad, -100.0, 100.0);
  t.get("flat_frac", p.flat_frac, 0.0, 0.9);
  t.get("tooth_depth_mm", p.tooth_depth_mm, 0.0, 0.5);
  t.get("ground_alpha_deg", p.ground_alpha_deg, 0.0, 20.0);
  t.get("lobe_sigma_deg", p.lobe_sigma_deg, 0.5, 90.0);
  t.get("lobe_frac", p.lobe_frac, 0.0, 1.0);
  t.get("gain_v", p.gain_v, 0.0, 50.0);
  t.get("dark_v", p.dark_v, 0.0, 5.0);
  t.get("sat_v", p.sat_v, 0.1, 10.0);
  t.get("exposure_tau_s", p.exposure_tau_s, 1e-7, 1e-2);
  t.get("adc_vref_v", p.adc_vref_v, 0.5, 10.0);
  t.get("tooth_amp_sigma", p.tooth_amp_sigma, 0.0, 1.0);
  t.get("tooth_phase_sigma", p.tooth_phase_sigma, 0.0, 0.25);
  t.get("disp_rate_per_turn", p.disp_rate_per_turn, 0.0, 10.0);
  t.get("disp_mm_max", p.disp_mm_max, 0.0, 1.0);
  t.get("disp_len_turns_min", p.disp_len_turns_min, 0.01, 1000.0);
  t.get("disp_len_turns_max", p.disp_len_turns_max, 0.01, 1000.0);
  if (p.disp_len_turns_max < p.disp_len_turns_min) {
    t.fail("disp_len_turns_max", "must be >= disp_len_turns_min");
  }
}

double GearOptics::reflectance(const OpticsParams& p) {
  // Angle between the surface normal (tilted by the ground facet alpha towards
  // the sensor) and the sensor axis: 90° - declination - alpha (30° for the
  // paper's 60° and an unmodified gear). Lambertian part cos(i) plus a
  // scattering lobe around the mirror direction.
  const double i = (90.0 - p.declination_deg - p.ground_alpha_deg) * kDeg;
  const double s = p.lobe_sigma_deg * kDeg;
  return (1.0 - p.lobe_frac) * std::cos(i) + p.lobe_frac * std::exp(-i * i / (2.0 * s * s));
}

GearShape GearOptics::shape(const OpticsParams& p, uint64_t seed, uint64_t robot_index, int wheel) {
  const Stream st = wheel == 0 ? Stream::OpticsLeft : Stream::OpticsRight;
  Rng r = p.gear_seed ? Rng(p.gear_seed, 0, st) : Rng(seed, robot_index, st);
  double tooth_amp[kTeeth], tooth_phase[kTeeth];
  for (int k = 0; k < kTeeth; ++k) {
    tooth_amp[k] = std::max(0.0, 1.0 + p.tooth_amp_sigma * r.normal());
    tooth_phase[k] = std::max(-0.4, std::min(0.4, p.tooth_phase_sigma * r.normal()));
  }
  GearShape g;
  g.runout.resize(kTable);
  g.teeth.resize(kTable);
  const double knee = 1.0 - p.flat_frac;
  for (int j = 0; j < kTable; ++j) {
    const double th = 2.0 * kPi * j / kTable;
    // Run-out towards the sensor: ecc * cos, flattened (moulding flats) where
    // |cos| > 1 - flat_frac.
    double c = std::cos(th - p.ecc_phase_rad) / knee;
    g.runout[j] = std::max(-1.0, std::min(1.0, c));
    // Teeth: one raised-cosine bump per tooth (width one pitch), centred at
    // the tooth's (irregular) position, scaled by its (irregular) relief.
    const double u = th / (2.0 * kPi) * kTeeth;  // in tooth pitches, 0..12
    const int k_u = int(exact_floor(u));          // (std::floor's value, once for the three teeth)
    double h = 0.0;
    for (int dk = -1; dk <= 1; ++dk) {
      const int k0 = k_u + dk;                              // -1 .. kTeeth
      const int k = k0 < 0 ? k0 + kTeeth : (k0 >= kTeeth ? k0 - kTeeth : k0);  // k0 mod kTeeth
      const double centre = k0 + 0.5 + tooth_phase[k];
      const double v = u - centre;
      if (std::fabs(v) < 0.5) h += tooth_amp[k] * 0.5 * (1.0 + std::cos(2.0 * kPi * v));
    }
    g.teeth[j] = h;
  }
  return g;
}

void GearOptics::init(const OpticsParams& p, uint64_t seed, uint64_t robot_index, int wheel) {
  init(p, seed, robot_index, wheel, shape(p, seed, robot_index, wheel));
}

void GearOptics::init(const OpticsParams& p, uint64_t seed, uint64_t robot_index, int wheel, const GearShape& g) {
  p_ = p;
  const double sin_d = std::sin(p.declination_deg * kDeg);
  inv_sin_ = 1.0 / sin_d;
  disp_cos_ = std::cos(p.declination_deg * kDeg);
  gain_r_ = p.gain_v * reflectance(p);
  dmin_mm_ = 0.05 * p.gap_mm;

  // Static beam-distance change over one turn (x > 0: farther, darker).
  x_tab_.assign(kTable + 1, 0.0f);
  for (int j = 0; j < kTable; ++j) {
    const double runout = p.ecc_mm * g.runout[j];
    const double tooth = p.tooth_depth_mm * (g.teeth[j] - 0.5);  // tips towards the sensor
    x_tab_[j] = float(-(runout + tooth) * inv_sin_);
  }
  x_tab_[kTable] = x_tab_[0];

  expo_s_ = -1;
  expo_f_ = 0;
  disp_rng_ = Rng(seed, robot_index * 2u + uint64_t(wheel), Stream::Displacement);
  disp_mm_ = 0;
  disp_now_mm_ = 0;
  disp_end_turn_ = 0;
  disp_len_ = 1;
  next_event(0.0);
}

void GearOptics::next_event(double from_turn) {
  if (p_.disp_rate_per_turn <= 0.0) {
    disp_next_turn_ = disp_end_turn_ = std::numeric_limits<double>::infinity();
    return;
  }
  disp_next_turn_ = from_turn + disp_rng_.exponential(1.0 / p_.disp_rate_per_turn);
  disp_len_ = disp_rng_.uniform(p_.disp_len_turns_min, p_.disp_len_turns_max);
  disp_end_turn_ = disp_next_turn_ + disp_len_;
  disp_mm_ = disp_rng_.uniform(0.0, p_.disp_mm_max) * (disp_rng_.bernoulli(0.5) ? 1.0 : -1.0);
}

double GearOptics::counts8(double angle) const {
  const double expo = 1.0 - std::exp(-kPaperExposureS / p_.exposure_tau_s);
  const double c = static_volts(table_x(angle), expo) / p_.adc_vref_v * 256.0;
  return std::max(0.0, std::min(1023.0 / 4.0, c));
}

}  // namespace sim
}  // namespace glint
