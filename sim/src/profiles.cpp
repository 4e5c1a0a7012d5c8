// Physics defaults (sim/physics.toml, embedded) and the robot profiles: the
// paper's 10 robots (Table 2) and random robots from the same spread.
//
// The paper robots' per-wheel optics are FITTED at construction (a small
// deterministic fit, fit_optics_levels(): a few hundred microseconds per
// wheel), not stored: the fit follows any physics override (a scenario that
// changes the noise or the gap still gets Table 2's levels), and there is no
// second data file to keep in step with physics.toml.
#include "glint/sim/profiles.hpp"

#include <algorithm>
#include <cmath>
#include <string>
#include <vector>

namespace glint {
namespace sim {

extern const char kPhysicsToml[];  // generated from sim/physics.toml (sim/embed.cmake)

namespace {
constexpr double kPi = 3.14159265358979323846;
/// Paper eq. 5: one sample per wheel every 2 x (70 + 35) ticks at 250 kHz.
constexpr double kCycleS = 105.0 / 250000.0;
constexpr double kExposureS = 35.0 / 250000.0;  ///< timerMeasurement, 140 µs
constexpr int kMeasureP = 120;                  ///< samples per turn while measuring Table 2
/// Paper §2: the run-out is "less than 0.1 mm"; the fit keeps a margin.
constexpr double kEccCapMm = 0.095;
/// The fit's own noise seed: a profile's optics do not depend on the run's seed.
constexpr uint64_t kFitSeed = 0x7AB1E2F17ull;
/// Random robots draw with index + this (never the paper robots' draws).
constexpr uint64_t kRandomIndexOffset = 1000000;

void realize(OpticsParams& o, double gap0, double m) {
  // m = ecc / gap: the relative run-out that sets the one-per-turn depth.
  o.gap_mm = gap0;
  o.ecc_mm = m * gap0;
  if (o.ecc_mm > kEccCapMm) {
    o.ecc_mm = kEccCapMm;
    o.gap_mm = kEccCapMm / m;  // a closer sensor sees the same run-out deeper
  }
}
}  // namespace

const Table2Row kTable2[10] = {
    {1, 54, 98, 74, 24, 86, 44, 42, 46, 6, true},   {2, 80, 97, 69, 28, 138, 94, 44, 34, 9, true},
    {3, 28, 130, 94, 36, 120, 79, 41, 50, 8, true}, {4, 18, 78, 51, 27, 177, 138, 39, 33, 7, true},
    {5, 71, 132, 102, 30, 128, 100, 28, 24, 8, true}, {6, 51, 88, 64, 24, 112, 82, 30, 32, 9, true},
    {7, 30, 85, 53, 32, 103, 75, 28, 49, 10, true}, {8, 64, 107, 76, 31, 146, 109, 37, 60, 10, false},
    {9, 78, 96, 75, 21, 82, 60, 22, 55, 8, false},  {10, 37, 105, 82, 23, 75, 53, 23, 62, 9, false},
};

namespace {
// One section of the physics table: read every field, reject unknown keys.
template <typename P>
void read_section(ParamTable& t, const char* name, P& p) {
  ParamTable s = t.sub(name);
  read_params(s, p);
  s.finish();
}
}  // namespace

void read_physics(ParamTable& t, Physics& p) {
  read_section(t, "motor", p.motor);
  read_section(t, "motor_spread", p.motor_spread);
  read_section(t, "contact", p.contact);
  read_section(t, "body", p.body);
  read_section(t, "imu", p.imu);
  read_section(t, "optics", p.optics);
  read_section(t, "optics_unmodified", p.optics_unmodified);
  read_section(t, "noise", p.noise);
  t.finish();
}

const char* physics_toml_text() { return kPhysicsToml; }

const Physics& physics_defaults() {
  // Parsed once (thread-safe static initialisation); immutable afterwards.
  static const Physics kDefaults = [] {
    const std::string file = "sim/physics.toml";
    auto tab = parse_toml(kPhysicsToml, file);
    ParamTable t(*tab, file, "", ParamTable::Mode::Require);
    Physics p{};
    read_physics(t, p);
    return p;
  }();
  return kDefaults;
}

namespace {
// measure_table2_levels()'s costly inputs, computed once for a fit's
// iterations: the gear's shape (the fit changes only gain_v, ecc_mm and
// gap_mm) and the noise voltage of every sample (it depends on the seed
// alone). The measurement from them is the same operations on the same
// values.
struct LevelProbe {
  GearShape shape;
  std::vector<double> noise;  ///< SensorNoise::volts() of sample k
};

LevelProbe make_probe(const OpticsParams& optics, const NoiseParams& noise, uint64_t seed, uint64_t robot_index,
                      int wheel, int turns, const GearShape* shape) {
  LevelProbe pr;
  pr.shape = shape ? *shape : GearOptics::shape(optics, seed, robot_index, wheel);
  SensorNoise n;
  n.init(noise, SensorNoise::Switches{}, seed, robot_index, wheel);
  const uint64_t samples = turns > 0 ? uint64_t(turns) * kMeasureP : 0;
  pr.noise.resize(samples);
  for (uint64_t k = 0; k < samples; ++k) {
    const double t = double(2 * k + uint64_t(wheel) + 1) * kCycleS;
    pr.noise[k] = n.volts(t, true);
  }
  return pr;
}

Table2Levels measure_levels(const OpticsParams& optics, const LevelProbe& pr, uint64_t seed, uint64_t robot_index,
                            int wheel, int turns) {
  OpticsParams q = optics;
  q.disp_rate_per_turn = 0;  // the undisturbed signal
  GearOptics g;
  g.init(q, seed, robot_index, wheel, pr.shape);
  Table2Levels L;
  if (turns <= 0) return L;
  double sum_max = 0, sum_min = 0;
  uint64_t k = 0;
  for (int turn = 0; turn < turns; ++turn) {
    int mx = -1, mn = 1 << 20;
    for (int i = 0; i < kMeasureP; ++i, ++k) {
      const double angle = 2.0 * kPi * double(k) / kMeasureP;
      const double v = g.volts(angle, kExposureS, double(k) / kMeasureP) + pr.noise[k];
      const int c = adc_convert(v, q.adc_vref_v, 8);
      mx = std::max(mx, c);
      mn = std::min(mn, c);
    }
    sum_max += mx;
    sum_min += mn;
  }
  L.max = sum_max / turns;
  L.min = sum_min / turns;
  L.pp = L.max - L.min;
  return L;
}
}  // namespace

Table2Levels measure_table2_levels(const OpticsParams& optics, const NoiseParams& noise, uint64_t seed,
                                   uint64_t robot_index, int wheel, int turns) {
  return measure_levels(optics, make_probe(optics, noise, seed, robot_index, wheel, turns, nullptr), seed,
                        robot_index, wheel, turns);
}

OpticsParams fit_optics_levels(const OpticsParams& base, const NoiseParams& noise, double tmax, double tmin,
                               uint64_t robot_index, int wheel, double tol, int seeds) {
  OpticsParams o = base;
  const double gap0 = base.gap_mm;
  const double c_per_v = 256.0 / base.adc_vref_v;
  const double dark = base.dark_v * c_per_v;
  const double t_mid = 0.5 * (tmax + tmin), t_pp = tmax - tmin;
  const double r_t = t_pp / std::max(1.0, t_mid - dark);

  // Initial guess, noise and teeth ignored: with the inverse-square law and a
  // relative beam-distance amplitude a = m / sin(decl), max/min =
  // ((1 + a) / (1 - a))^2.
  const double sin_d = std::sin(base.declination_deg * kPi / 180.0);
  const double rho = std::max(1.0001, (tmax - dark) / std::max(1.0, tmin - dark));
  const double s = std::sqrt(rho);
  double m = std::min(0.5, (s - 1.0) / (s + 1.0) * sin_d);
  const double a = m / sin_d;
  const double mean_i = 0.5 * (1.0 / ((1 + a) * (1 + a)) + 1.0 / ((1 - a) * (1 - a)));
  const double expo = 1.0 - std::exp(-kExposureS / base.exposure_tau_s);
  const double refl = GearOptics::reflectance(base);
  o.gain_v = (t_mid - dark) / c_per_v / (refl * expo * mean_i);
  realize(o, gap0, m);

  // The measurement's gear shape and noise per seed, once (the iterations
  // change only gain_v, ecc_mm and gap_mm; a gear_seed makes the shape the
  // same for every seed).
  std::vector<LevelProbe> probes;
  probes.reserve(size_t(std::max(0, seeds)));
  for (int k = 0; k < seeds; ++k) {
    const GearShape* same = k > 0 && o.gear_seed ? &probes[0].shape : nullptr;
    probes.push_back(make_probe(o, noise, kFitSeed + uint64_t(k), robot_index, wheel, 10, same));
  }
  OpticsParams best = o;
  double best_err = 1e300;
  double m_prev = -1, r_prev = 0;
  for (int it = 0; it < 40; ++it) {
    // The expected measurement: the mean over `seeds` noise realisations.
    Table2Levels L;
    for (int k = 0; k < seeds; ++k) {
      const Table2Levels l = measure_levels(o, probes[size_t(k)], kFitSeed + uint64_t(k), robot_index, wheel, 10);
      L.max += l.max / seeds;
      L.min += l.min / seeds;
    }
    L.pp = L.max - L.min;
    const double err = std::max(std::fabs(L.max - tmax), std::fabs(L.min - tmin));
    if (err < best_err) {
      best_err = err;
      best = o;
    }
    if (err < tol) break;
    const double mid = 0.5 * (L.max + L.min);
    const double r = L.pp / std::max(1.0, mid - dark);
    // Level: gain scales (level - dark) proportionally.
    o.gain_v *= (t_mid - dark) / std::max(1.0, mid - dark);
    // Depth: secant on the relative peak-to-peak r(m); a ratio step first.
    double m_new;
    if (m_prev >= 0 && std::fabs(r - r_prev) > 1e-4 && std::fabs(m - m_prev) > 1e-9) {
      m_new = m + (r_t - r) * (m - m_prev) / (r - r_prev);
    } else {
      m_new = m * r_t / std::max(1e-3, r);
    }
    m_new = std::max(0.5 * m, std::min(2.0 * m + 1e-3, m_new));
    m_new = std::max(0.0, std::min(0.5, m_new));
    m_prev = m;
    r_prev = r;
    m = m_new;
    realize(o, gap0, m);
  }
  best.disp_rate_per_turn = base.disp_rate_per_turn;
  return best;
}

namespace {
Drive::Params draw_drive(const Physics& phys, uint64_t seed, uint64_t draw_index) {
  Drive::Params d{};
  Rng robot(seed, draw_index, Stream::RobotDraw);
  const double warm = robot.uniform(phys.motor_spread.warm_gain_min, phys.motor_spread.warm_gain_max);
  Rng left(seed, draw_index, Stream::MotorLeft), right(seed, draw_index, Stream::MotorRight);
  d.motor[0] = draw_motor(phys.motor, phys.motor_spread, warm, left);
  d.motor[1] = draw_motor(phys.motor, phys.motor_spread, warm, right);
  d.contact = phys.contact;
  d.body = phys.body;
  d.imu = phys.imu;
  return d;
}
}  // namespace

std::vector<RobotProfile> paper_profiles(const Physics& phys, uint64_t seed) {
  std::vector<RobotProfile> out;
  out.reserve(10);
  for (int i = 0; i < 10; ++i) {
    const Table2Row& row = kTable2[i];
    RobotProfile rp;
    rp.name = "paper-" + std::to_string(row.robot_id);
    rp.id = row.robot_id;
    rp.modified_gear[0] = rp.modified_gear[1] = row.modified;
    rp.drive = draw_drive(phys, seed, uint64_t(i));
    rp.noise = phys.noise;
    rp.manual_correction = row.robot_id == 64 ? 3.0 : 0.0;  // paper Table 2 caption
    // The gears are the paper's: their run-out phase does not depend on the
    // run's seed (drawn from the fit seed).
    Rng g(kFitSeed, uint64_t(i), Stream::RobotDraw);
    for (int w = 0; w < 2; ++w) {
      OpticsParams base = row.modified ? phys.optics : phys.optics_unmodified;
      base.ecc_phase_rad = g.uniform(0.0, 2.0 * kPi);
      base.gear_seed = splitmix64(kFitSeed + 1000u * uint64_t(i) + uint64_t(w) + 1u);
      const double mx = w == 0 ? row.l_max : row.r_max;
      const double mn = w == 0 ? row.l_min : row.r_min;
      rp.optics[w] = fit_optics_levels(base, phys.noise, mx, mn, uint64_t(i), w, 0.25, 4);
    }
    out.push_back(rp);
  }
  return out;
}

RobotProfile random_profile(const Physics& phys, uint64_t seed, uint64_t index) {
  const uint64_t di = index + kRandomIndexOffset;
  RobotProfile rp;
  rp.name = "random-" + std::to_string(index);
  rp.id = int(index);
  rp.drive = draw_drive(phys, seed, di);
  rp.noise = phys.noise;
  rp.manual_correction = 0;
  Rng g(seed, di, Stream::Scenario);
  const bool modified = g.uniform() >= 0.3;  // Table 2: 3 of 10 unmodified
  rp.modified_gear[0] = rp.modified_gear[1] = modified;
  for (int w = 0; w < 2; ++w) {
    OpticsParams base = modified ? phys.optics : phys.optics_unmodified;
    base.ecc_phase_rad = g.uniform(0.0, 2.0 * kPi);
    base.gear_seed = splitmix64(g.next() | 1u);
    double pp, mn;
    do {  // Table 2's ranges: pp 21..44, min 44..138, max 75..177
      pp = g.uniform(21.0, 44.0);
      mn = g.uniform(44.0, 138.0);
    } while (mn + pp > 177.0 || mn + pp < 75.0);
    rp.optics[w] = fit_optics_levels(base, phys.noise, mn + pp, mn, di, w, 0.5, 1);
  }
  return rp;
}

}  // namespace sim
}  // namespace glint
