// The motor's parameters and the per-wheel hand-assembly draw (see drive.hpp;
// the dynamics are integrated in drive.cpp together with the contact and the
// body, because a gripping wheel and the body are one mechanical system).
#include <algorithm>
#include <cmath>

#include "glint/sim/drive.hpp"

namespace glint {
namespace sim {

void read_params(ParamTable& t, MotorParams& p) {
  t.get("supply_v", p.supply_v, 0.5, 12.0);
  t.get("supply_r_ohm", p.supply_r_ohm, 0.0, 1e3);
  t.get("r_ohm", p.r_ohm, 1e-3, 1e4);
  t.get("l_h", p.l_h, 1e-7, 1.0);
  t.get("k_vs", p.k_vs, 1e-5, 1.0);
  t.get("j_kgm2", p.j_kgm2, 1e-12, 1e-3);
  t.get("coulomb_nm", p.coulomb_nm, 0.0, 1.0);
  t.get("viscous_nms", p.viscous_nms, 0.0, 1.0);
  t.get("static_factor", p.static_factor, 1.0, 10.0);
  t.get("warm_gain", p.warm_gain, 0.0, 1.0);
  t.get("warm_tau_s", p.warm_tau_s, 1e-3, 1e6);
  t.get("cool_tau_s", p.cool_tau_s, 1e-3, 1e6);
  t.get("glue_nm", p.glue_nm, 0.0, 1.0);
  t.get("glue_arc_rad", p.glue_arc_rad, 0.0, 2.0 * M_PI);
  t.get("glue_angle_rad", p.glue_angle_rad, -2.0 * M_PI, 2.0 * M_PI);
  t.get("glue_fade_s", p.glue_fade_s, 1e-3, 1e7);
  t.finish();
}

void read_params(ParamTable& t, MotorSpread& p) {
  t.get("k_rel", p.k_rel, 0.0, 0.5);
  t.get("r_rel", p.r_rel, 0.0, 0.5);
  t.get("friction_rel", p.friction_rel, 0.0, 1.0);
  t.get("warm_gain_min", p.warm_gain_min, 0.0, 1.0);
  t.get("warm_gain_max", p.warm_gain_max, 0.0, 1.0);
  t.get("glue_prob", p.glue_prob, 0.0, 1.0);
  t.get("glue_nm_max", p.glue_nm_max, 0.0, 1.0);
  if (p.warm_gain_max < p.warm_gain_min) t.fail("warm_gain_max", "must be >= warm_gain_min");
  t.finish();
}

namespace {
// A relative spread as a factor 1 + sigma * N(0, 1), kept positive (a
// 4-sigma draw of a large sigma must not make a resistance negative).
double factor(Rng& rng, double sigma) { return std::max(0.25, 1.0 + sigma * rng.normal()); }
}  // namespace

MotorParams draw_motor(const MotorParams& nominal, const MotorSpread& spread, double warm_gain, Rng& rng) {
  MotorParams m = nominal;
  // Fixed draw order (part of the seed's reproducibility): k, R, Coulomb,
  // viscous, glue presence, glue amplitude, glue position.
  m.k_vs = nominal.k_vs * factor(rng, spread.k_rel);
  m.r_ohm = nominal.r_ohm * factor(rng, spread.r_rel);
  m.coulomb_nm = nominal.coulomb_nm * factor(rng, spread.friction_rel);
  m.viscous_nms = nominal.viscous_nms * factor(rng, spread.friction_rel);
  const bool glue = rng.bernoulli(spread.glue_prob);
  const double g = rng.uniform(0.0, spread.glue_nm_max);
  const double where = rng.uniform(0.0, 2.0 * M_PI);
  m.glue_nm = glue ? g : 0.0;
  m.glue_angle_rad = where;
  m.warm_gain = warm_gain;
  return m;
}

}  // namespace sim
}  // namespace glint
