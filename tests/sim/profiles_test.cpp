// Physics defaults (sim/physics.toml) and robot profiles (sim/src/profiles.cpp).
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <map>
#include <set>
#include <string>

#include "glint/sim/optics.hpp"
#include "glint/sim/profiles.hpp"

namespace glint {
namespace sim {
namespace {

constexpr double kPi = 3.14159265358979323846;

// ---------------------------------------------------------------------------
// physics.toml

void read_text(const std::string& text) {
  auto tab = parse_toml(text, "physics-test.toml");
  ParamTable t(*tab, "physics-test.toml", "", ParamTable::Mode::Require);
  Physics p{};
  read_physics(t, p);
}

/// The text with `line` inserted right after the section header `section`.
std::string insert_after(std::string text, const std::string& section, const std::string& line) {
  const size_t at = text.find("\n" + section + "\n");
  EXPECT_NE(at, std::string::npos) << section;
  text.insert(at + section.size() + 2, line + "\n");
  return text;
}

TEST(PhysicsToml, EverySectionAndKeyIsPresentAndRead) {
  // Require mode: every field of every struct must be present; finish():
  // every key in the file must be read by someone. Parsing the embedded text
  // therefore proves both directions.
  const std::string text = physics_toml_text();
  EXPECT_NO_THROW(read_text(text));
  EXPECT_NO_THROW(physics_defaults());
  for (const char* s : {"motor", "motor_spread", "contact", "body", "imu", "optics", "optics_unmodified", "noise"}) {
    EXPECT_NE(text.find(std::string("\n[") + s + "]\n"), std::string::npos) << s;
  }
  // Every key of the optics and noise sections carries a comment (unit and
  // source) on its line.
  std::string section;
  std::map<std::string, int> keys;
  size_t pos = 0;
  while (pos < text.size()) {
    const size_t end = std::min(text.find('\n', pos), text.size());
    const std::string row = text.substr(pos, end - pos);
    pos = end + 1;
    if (!row.empty() && row[0] == '[') section = row.substr(1, row.find(']') - 1);
    if (section != "optics" && section != "optics_unmodified" && section != "noise") continue;
    const size_t eq = row.find(" = ");
    if (row.empty() || row[0] == '#' || row[0] == ' ' || row[0] == '[' || eq == std::string::npos) continue;
    ++keys[section];
    EXPECT_NE(row.find('#'), std::string::npos) << section << ": " << row << " has no comment";
  }
  EXPECT_EQ(keys["optics"], 20);  // every OpticsParams field but gear_seed (set by profiles)
  EXPECT_EQ(keys["optics_unmodified"], 20);
  EXPECT_EQ(keys["noise"], 8);
}

TEST(PhysicsToml, RejectsAnUnknownKeyNamingIt) {
  const std::string text = physics_toml_text();
  try {
    read_text(insert_after(text, "[optics]", "gap_mn = 0.8"));
    FAIL() << "an unknown key was accepted";
  } catch (const ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("optics.gap_mn"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("unknown key"), std::string::npos) << e.what();
  }
  try {
    read_text(insert_after(text, "[noise]", "comm_rate = 3"));
    FAIL() << "an unknown key was accepted";
  } catch (const ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("noise.comm_rate"), std::string::npos) << e.what();
  }
  // An unknown section is an unknown key of the root.
  try {
    read_text(text + "\n[optix]\ngap_mm = 1\n");
    FAIL() << "an unknown section was accepted";
  } catch (const ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("optix"), std::string::npos) << e.what();
  }
}

TEST(PhysicsToml, RejectsAMissingKeyAndAnOutOfRangeValue) {
  std::string text = physics_toml_text();
  // Drop [optics_unmodified] gap_mm: Require mode names it.
  const size_t sec = text.find("[optics_unmodified]");
  const size_t at = text.find("\ngap_mm", sec);
  ASSERT_NE(at, std::string::npos);
  std::string missing = text;
  missing.erase(at + 1, missing.find('\n', at + 1) - at);
  try {
    read_text(missing);
    FAIL() << "a missing key was accepted";
  } catch (const ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("optics_unmodified.gap_mm"), std::string::npos) << e.what();
  }
  // A negative white noise is outside [0, 1] V.
  std::string bad = text;
  const size_t w = bad.find("white_v = ");
  bad.replace(w, std::string("white_v = 0.009").size(), "white_v = -0.01");
  try {
    read_text(bad);
    FAIL() << "an out-of-range value was accepted";
  } catch (const ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("noise.white_v"), std::string::npos) << e.what();
  }
}

TEST(PhysicsToml, OverrideModeChangesOnlyWhatIsGiven) {
  Physics p = physics_defaults();
  auto tab = parse_toml("[noise]\ncomm_rate_hz = 9.5\n[optics]\ngap_mm = 1.1\n", "scenario.toml");
  ParamTable t(*tab, "scenario.toml", "physics", ParamTable::Mode::Override);
  read_physics(t, p);
  EXPECT_EQ(p.noise.comm_rate_hz, 9.5);
  EXPECT_EQ(p.optics.gap_mm, 1.1);
  EXPECT_EQ(p.noise.white_v, physics_defaults().noise.white_v);
  EXPECT_EQ(p.optics_unmodified.gap_mm, physics_defaults().optics_unmodified.gap_mm);
}

// ---------------------------------------------------------------------------
// Table 2

/// The Table 2 measurement, written out here on its own (not calling
/// measure_table2_levels): the wheel turns at P = 120 samples per turn (the
/// middle of the calibrated P = 90..160: 1190.476 / 120 = 9.92 turns/s, 358
/// mm/s); sample k of wheel w is taken at t = (2k + w + 1) x 420 µs (wheels
/// alternate, eq. 5) after a 140 µs exposure, angle 2 pi k / 120, motor
/// driven; noise on with the default switches (white, H-bridge, MCU, IR
/// communication at 4 msg/s); displacement events off (Table 2 describes the
/// undisturbed signal). 8-bit ADC (ADLAR). Each turn's max and min of the
/// 120 samples; Table 2's max / min: their means over 10 turns.
Table2Levels measure(const OpticsParams& o, const NoiseParams& np, uint64_t seed, uint64_t robot, int wheel) {
  OpticsParams q = o;
  q.disp_rate_per_turn = 0;
  GearOptics g;
  g.init(q, seed, robot, wheel);
  SensorNoise n;
  n.init(np, SensorNoise::Switches{}, seed, robot, wheel);
  double smax = 0, smin = 0;
  for (int turn = 0; turn < 10; ++turn) {
    int mx = 0, mn = 1023;
    for (int i = 0; i < 120; ++i) {
      const int k = turn * 120 + i;
      const double t = (2.0 * k + wheel + 1) * 420e-6;
      const double v = g.volts(2 * kPi * k / 120.0, 140e-6, k / 120.0) + n.volts(t, true);
      const int c = adc_convert(v, q.adc_vref_v, 8);
      mx = std::max(mx, c);
      mn = std::min(mn, c);
    }
    smax += mx;
    smin += mn;
  }
  Table2Levels L;
  L.max = smax / 10;
  L.min = smin / 10;
  L.pp = L.max - L.min;
  return L;
}

TEST(PaperProfile, ReproducesTable2Levels) {
  // Paper Table 2: per robot and wheel the max / min / pk-pk of the ADC
  // signal, averaged over 10 wheel rotations. The profile fits each wheel's
  // gain and run-out; every robot must come out within +-3 counts of its row,
  // for the run's seed (not the fit's: different noise) and two seeds.
  const Physics& phys = physics_defaults();
  double worst = 0;
  for (uint64_t seed : {1ull, 2ull, 77ull}) {
    const std::vector<RobotProfile> robots = paper_profiles(phys, seed);
    ASSERT_EQ(robots.size(), 10u);
    if (seed == 1) std::printf(" N  ID  gear  | R max  min   pp (paper)      | L max  min   pp (paper)\n");
    for (int i = 0; i < 10; ++i) {
      const Table2Row& row = kTable2[i];
      const Table2Levels l = measure(robots[i].optics[0], robots[i].noise, seed, uint64_t(i), 0);
      const Table2Levels r = measure(robots[i].optics[1], robots[i].noise, seed, uint64_t(i), 1);
      if (seed == 1) {
        std::printf("%2d %3d %-5s | %5.1f %5.1f %5.1f (%3d %3d %2d) | %5.1f %5.1f %5.1f (%3d %3d %2d)\n", row.n,
                    row.robot_id, row.modified ? "mod" : "unmod", r.max, r.min, r.pp, row.r_max, row.r_min,
                    row.r_pp, l.max, l.min, l.pp, row.l_max, row.l_min, row.l_pp);
      }
      const double d[6] = {r.max - row.r_max, r.min - row.r_min, r.pp - row.r_pp,
                           l.max - row.l_max, l.min - row.l_min, l.pp - row.l_pp};
      for (double x : d) worst = std::max(worst, std::fabs(x));
      EXPECT_NEAR(r.max, row.r_max, 3.0) << "robot " << row.robot_id << " seed " << seed;
      EXPECT_NEAR(r.min, row.r_min, 3.0) << "robot " << row.robot_id << " seed " << seed;
      EXPECT_NEAR(r.pp, row.r_pp, 3.0) << "robot " << row.robot_id << " seed " << seed;
      EXPECT_NEAR(l.max, row.l_max, 3.0) << "robot " << row.robot_id << " seed " << seed;
      EXPECT_NEAR(l.min, row.l_min, 3.0) << "robot " << row.robot_id << " seed " << seed;
      EXPECT_NEAR(l.pp, row.l_pp, 3.0) << "robot " << row.robot_id << " seed " << seed;
      // The library's own measurement agrees with this one exactly.
      const Table2Levels lib = measure_table2_levels(robots[i].optics[1], robots[i].noise, seed, uint64_t(i), 1);
      EXPECT_DOUBLE_EQ(lib.max, r.max);
      EXPECT_DOUBLE_EQ(lib.min, r.min);
    }
  }
  std::printf("worst deviation from Table 2 over seeds 1, 2, 77: %.1f counts\n", worst);
}

TEST(PaperProfile, RobotsGearsAndMotorsAsThePaperSays) {
  const Physics& phys = physics_defaults();
  const std::vector<RobotProfile> robots = paper_profiles(phys, 5);
  for (int i = 0; i < 10; ++i) {
    const RobotProfile& rp = robots[i];
    const Table2Row& row = kTable2[i];
    EXPECT_EQ(rp.id, row.robot_id);
    EXPECT_EQ(rp.name, "paper-" + std::to_string(row.robot_id));
    // Rows 8-10 (robots 64, 78, 37) have unmodified gears (paper §5).
    const bool unmod = row.robot_id == 64 || row.robot_id == 78 || row.robot_id == 37;
    EXPECT_EQ(rp.modified_gear[0], !unmod);
    EXPECT_EQ(rp.modified_gear[1], !unmod);
    EXPECT_EQ(row.modified, !unmod);
    // Robot 64 has a manual correction coefficient of 3 (Table 2 caption).
    EXPECT_EQ(rp.manual_correction, row.robot_id == 64 ? 3.0 : 0.0);
    for (int w = 0; w < 2; ++w) {
      const OpticsParams& o = rp.optics[w];
      EXPECT_EQ(o.ground_alpha_deg, unmod ? 0.0 : 3.0);
      EXPECT_EQ(o.flat_frac > 0, unmod);
      EXPECT_LT(o.ecc_mm, 0.1);  // paper §2: run-out less than 0.1 mm
      EXPECT_GT(o.ecc_mm, 0.0);
      EXPECT_LT(o.gain_v * GearOptics::reflectance(o), o.sat_v * 2.0);
    }
    // One warm gain per robot (both motors warm alike), within 10-20 % (§4).
    EXPECT_EQ(rp.drive.motor[0].warm_gain, rp.drive.motor[1].warm_gain);
    EXPECT_GE(rp.drive.motor[0].warm_gain, phys.motor_spread.warm_gain_min);
    EXPECT_LE(rp.drive.motor[0].warm_gain, phys.motor_spread.warm_gain_max);
    // Hand assembly: left and right motors differ.
    EXPECT_NE(rp.drive.motor[0].k_vs, rp.drive.motor[1].k_vs);
    EXPECT_EQ(rp.drive.body.wheel_diameter_m, phys.body.wheel_diameter_m);
  }
  // The motors come from the run's seed; the gears (fitted optics) do not.
  const std::vector<RobotProfile> other = paper_profiles(phys, 6);
  EXPECT_NE(other[0].drive.motor[0].k_vs, robots[0].drive.motor[0].k_vs);
  EXPECT_EQ(other[0].optics[0].gain_v, robots[0].optics[0].gain_v);
  // Same seed, same profile.
  const std::vector<RobotProfile> again = paper_profiles(phys, 5);
  EXPECT_EQ(again[3].drive.motor[1].k_vs, robots[3].drive.motor[1].k_vs);
  EXPECT_EQ(again[3].optics[1].ecc_mm, robots[3].optics[1].ecc_mm);
}

TEST(RandomProfile, LevelsSpreadLikeTable2) {
  // Table 2's ranges over the 10 robots: max 75-177, min 44-138, pk-pk
  // 21-44 counts; 3 of 10 unmodified. 60 random robots (120 wheels): every
  // wheel inside the ranges (+-3 counts, as the paper robots), the spread
  // covers most of them, and the unmodified share is 30 % (binomial sigma
  // for 60: 5.9 %, allow 10-50 %).
  const Physics& phys = physics_defaults();
  int unmod = 0;
  double lo_max = 1e9, hi_max = 0, lo_pp = 1e9, hi_pp = 0;
  for (uint64_t i = 0; i < 60; ++i) {
    const RobotProfile rp = random_profile(phys, 3, i);
    EXPECT_EQ(rp.name, "random-" + std::to_string(i));
    unmod += !rp.modified_gear[0];
    for (int w = 0; w < 2; ++w) {
      const Table2Levels L = measure(rp.optics[w], rp.noise, 3, i, w);
      EXPECT_GE(L.max, 75 - 3.0);
      EXPECT_LE(L.max, 177 + 3.0);
      EXPECT_GE(L.min, 44 - 3.0);
      EXPECT_LE(L.min, 138 + 3.0);
      EXPECT_GE(L.pp, 21 - 3.0);
      EXPECT_LE(L.pp, 44 + 3.0);
      EXPECT_LT(rp.optics[w].ecc_mm, 0.1);
      lo_max = std::min(lo_max, L.max), hi_max = std::max(hi_max, L.max);
      lo_pp = std::min(lo_pp, L.pp), hi_pp = std::max(hi_pp, L.pp);
    }
  }
  std::printf("60 random robots: max %.0f..%.0f, pk-pk %.0f..%.0f counts, %d unmodified\n", lo_max, hi_max, lo_pp,
              hi_pp, unmod);
  EXPECT_GE(unmod, 6);
  EXPECT_LE(unmod, 30);
  EXPECT_LT(lo_max, 95);
  EXPECT_GT(hi_max, 150);
  EXPECT_LT(lo_pp, 25);
  EXPECT_GT(hi_pp, 40);
  // Deterministic per (seed, index); other indices and seeds differ.
  const RobotProfile a = random_profile(phys, 3, 7), b = random_profile(phys, 3, 7);
  EXPECT_EQ(a.optics[0].gain_v, b.optics[0].gain_v);
  EXPECT_EQ(a.drive.motor[1].k_vs, b.drive.motor[1].k_vs);
  EXPECT_NE(random_profile(phys, 3, 8).optics[0].gain_v, a.optics[0].gain_v);
  EXPECT_NE(random_profile(phys, 4, 7).optics[0].gain_v, a.optics[0].gain_v);
  // Random robot 0 is not paper robot 0 with another name.
  EXPECT_NE(random_profile(phys, 3, 0).drive.motor[0].k_vs, paper_profiles(phys, 3)[0].drive.motor[0].k_vs);
}

}  // namespace
}  // namespace sim
}  // namespace glint
