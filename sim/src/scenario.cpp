// Scenario files (see scenario.hpp for the format).
#include "glint/sim/scenario.hpp"

#include <toml++/toml.h>

#include <algorithm>
#include <cmath>
#include <set>
#include <sstream>

namespace glint {
namespace sim {

namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr double kDeg = kPi / 180.0;

std::string file_stem(const std::string& path) {
  std::string s = path;
  const auto slash = s.find_last_of('/');
  if (slash != std::string::npos) s = s.substr(slash + 1);
  if (s.size() > 5 && s.compare(s.size() - 5, 5, ".toml") == 0) s.resize(s.size() - 5);
  return s.empty() ? "scenario" : s;
}

bool valid_name(const std::string& s) {
  if (s.empty() || s.size() > 100 || s[0] == '.') return false;
  for (char c : s) {
    const bool ok = (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9') ||
                    c == '-' || c == '_' || c == '.';
    if (!ok) return false;
  }
  return true;
}

// "left" -> {0}, "right" -> {1}, "both" -> {0, 1}.
std::vector<int> wheels_of(ParamTable& t, const char* key, const std::string& v) {
  if (v == "left") return {0};
  if (v == "right") return {1};
  if (v == "both") return {0, 1};
  t.fail(key, "expected \"left\", \"right\" or \"both\", got \"" + v + "\"");
}

// One [[command]] / [[robot.command]] table -> actions (block "both" is two).
void read_command(ParamTable& c, double duration_s, std::vector<Action>& out) {
  double at = 0;
  if (!c.get("at_s", at)) c.fail("at_s", "missing (required): the command's time, s");
  if (at < 0 || at > duration_s) {
    std::ostringstream s;
    s << "at_s = " << at << " is outside the scenario's 0 .. duration_s = " << duration_s << " s";
    c.fail("at_s", s.str());
  }
  static const char* const kKinds[] = {"pwm",     "speed_mm_s", "stop",      "block",     "unblock", "load_n",
                                       "move_mm", "rotate_deg", "set_speed", "calibrate", "halt",    "restart"};
  const char* kind = nullptr;
  for (const char* k : kKinds) {
    if (!c.has(k)) continue;
    if (kind)
      c.fail(nullptr, std::string("a command has exactly one action (pwm, speed_mm_s, stop, block, unblock, load_n, move_mm, rotate_deg, set_speed, calibrate, halt, restart); this one has '") +
                          kind + "' and '" + k + "'");
    kind = k;
  }
  if (!kind)
    c.fail(nullptr,
           "a command needs one of pwm, speed_mm_s, stop, block, unblock, load_n, move_mm, rotate_deg, set_speed, "
           "calibrate, halt, restart");
  if (c.has("use_gyro") && std::string(kind) != "rotate_deg") c.fail("use_gyro", "only with rotate_deg");
  const std::string k = kind;
  std::vector<double> lr;
  if (k == "pwm" || k == "speed_mm_s") {
    c.get(kind, lr, 2, 2);
    const double lim = k == "pwm" ? 1.0 : 2000.0;
    for (double x : lr) {
      if (std::fabs(x) > lim) {
        std::ostringstream s;
        s << "value " << x << " outside [" << -lim << ", " << lim << "]";
        c.fail(kind, s.str());
      }
    }
    out.push_back(Action{at, k == "pwm" ? Action::Pwm : Action::Speed, lr[0], lr[1]});
  } else if (k == "stop" || k == "calibrate" || k == "halt" || k == "restart") {
    bool b = false;
    c.get(kind, b);
    if (!b) c.fail(kind, "only '" + k + " = true' is meaningful");
    out.push_back(Action{at,
                         k == "stop" ? Action::Stop : k == "halt" ? Action::Halt : k == "restart" ? Action::Restart : Action::Calibrate,
                         0, 0});
  } else if (k == "move_mm") {
    double mm = 0;
    c.get(kind, mm, -1e6, 1e6);
    out.push_back(Action{at, Action::Move, mm, 0});
  } else if (k == "rotate_deg") {
    double deg = 0;
    bool gyro = false;
    c.get(kind, deg, -36000.0, 36000.0);
    c.get("use_gyro", gyro);
    out.push_back(Action{at, Action::Rotate, deg, gyro ? 1.0 : 0.0});
  } else if (k == "set_speed") {
    int idx = 0;
    c.get(kind, idx, 0, 9);
    out.push_back(Action{at, Action::SetSpeed, double(idx), 0});
  } else if (k == "block" || k == "unblock") {
    std::string v;
    c.get(kind, v);
    for (int w : wheels_of(c, kind, v)) out.push_back(Action{at, k == "block" ? Action::Block : Action::Unblock, double(w), 0});
  } else {
    double f = 0;
    c.get(kind, f, 0.0, 10.0);
    out.push_back(Action{at, Action::Load, f, 0});
  }
  c.finish();
}

struct Entry {
  enum Kind { PaperRow, Random } kind;
  int row = 0;                  // PaperRow: 0..9
};

// Parses a profile string into entries (one per robot of count 1).
std::vector<Entry> parse_profile(ParamTable& r, const std::string& p) {
  std::vector<Entry> out;
  if (p == "random") {
    out.push_back(Entry{Entry::Random, 0});
    return out;
  }
  std::ostringstream ids;
  for (int i = 0; i < 10; ++i) ids << (i ? ", " : "") << kTable2[i].robot_id;
  const std::string help = "expected \"paper:<ID>\" (IDs " + ids.str() +
                           "), \"paper:row<1..10>\", \"paper:all\" or \"random\", got \"" + p + "\"";
  if (p.compare(0, 6, "paper:") != 0) r.fail("profile", "unknown profile: " + help);
  const std::string arg = p.substr(6);
  if (arg == "all") {
    for (int i = 0; i < 10; ++i) out.push_back(Entry{Entry::PaperRow, i});
    return out;
  }
  const bool by_row = arg.compare(0, 3, "row") == 0;
  const std::string num = by_row ? arg.substr(3) : arg;
  if (num.empty() || num.size() > 6 || num.find_first_not_of("0123456789") != std::string::npos)
    r.fail("profile", "unknown profile: " + help);
  const int v = std::stoi(num);
  if (by_row) {
    if (v < 1 || v > 10) r.fail("profile", "no Table 2 row " + num + ": " + help);
    out.push_back(Entry{Entry::PaperRow, v - 1});
    return out;
  }
  for (int i = 0; i < 10; ++i) {
    if (kTable2[i].robot_id == v) {
      out.push_back(Entry{Entry::PaperRow, i});
      return out;
    }
  }
  r.fail("profile", "no paper robot with ID " + num + ": " + help);
}

// Where a robot of radius r may stand: inside the walls, off the objects.
bool free_spot(const Scenario& s, double x, double y, double r, const std::vector<Pose>& taken,
               double taken_r) {
  if (x - r < 0 || y - r < 0 || x + r > s.arena.width_m || y + r > s.arena.height_m) return false;
  for (const Object& o : s.arena.objects) {
    if (std::hypot(o.x - x, o.y - y) < o.radius_m + r + 0.005) return false;
  }
  for (const Pose& p : taken) {
    if (std::hypot(p.x - x, p.y - y) < r + taken_r + 0.005) return false;
  }
  return true;
}

}  // namespace

Scenario parse_scenario(const std::string& text, const std::string& file, std::optional<uint64_t> seed) {
  const std::shared_ptr<toml::table> doc = parse_toml(text, file);
  ParamTable root(*doc, file, "", ParamTable::Mode::Override);
  Scenario s;
  s.file = file;
  s.name = file_stem(file);
  root.get("name", s.name);
  if (!root.get("duration_s", s.duration_s))
    root.fail("duration_s", "missing (required): the simulated time, s");
  if (!(s.duration_s > 0)) {
    std::ostringstream m;
    m << "the duration must be > 0 s, got " << s.duration_s;
    root.fail("duration_s", m.str());
  }
  if (s.duration_s > 1e6) root.fail("duration_s", "at most 1e6 s (11.6 days of simulated time)");
  root.get("seed", s.seed);
  if (seed) s.seed = *seed;

  {
    ParamTable t = root.sub("sample");
    int bits = 8;
    if (t.get("adc_bits", bits) && bits != 8 && bits != 10) t.fail("adc_bits", "expected 8 or 10");
    s.options.adc_bits = bits;
    s.options.record_trace = true;
    t.get("record_trace", s.options.record_trace);
    t.get("pose_interval_s", s.options.pose_interval_s, 0.0, 3600.0);
    t.finish();
  }
  {
    ParamTable t = root.sub("noise");
    SensorNoise::Switches& n = s.options.noise;
    t.get("white", n.white);
    t.get("hbridge", n.hbridge);
    t.get("mcu", n.mcu);
    t.get("comm", n.comm);
    t.get("second_board", n.second_board);
    t.get("comm_rate_hz", s.comm_rate_hz, 0.0, 1000.0);
    t.get("comm_len_s", s.comm_len_s, 0.0, 10.0);
    t.finish();
  }
  std::string placement = "packed";
  {
    ParamTable t = root.sub("arena");
    double w = s.arena.width_m * 1000, h = s.arena.height_m * 1000;
    t.get("width_mm", w, 50.0, 1e6);
    t.get("height_mm", h, 50.0, 1e6);
    s.arena.width_m = w / 1000;
    s.arena.height_m = h / 1000;
    t.get("walls", s.arena.walls);
    if (t.get("placement", placement) && placement != "packed" && placement != "spread")
      t.fail("placement", "expected \"packed\" or \"spread\", got \"" + placement + "\"");
    for (ParamTable& o : t.array("object")) {
      Object ob{};
      double x = 0, y = 0, r = 0, m = 0, mu = 0;
      const char* const req[] = {"x_mm", "y_mm", "radius_mm", "mass_g", "floor_mu"};
      for (const char* k : req)
        if (!o.has(k)) o.fail(k, "missing (required)");
      o.get("radius_mm", r, 1.0, 1e5);
      o.get("x_mm", x, r, w - r);
      o.get("y_mm", y, r, h - r);
      o.get("mass_g", m, 0.1, 1e6);
      o.get("floor_mu", mu, 0.0, 2.0);
      ob.x = x / 1000;
      ob.y = y / 1000;
      ob.radius_m = r / 1000;
      ob.mass_kg = m / 1000;
      ob.floor_mu = mu;
      o.finish();
      s.arena.objects.push_back(ob);
    }
    t.finish();
  }

  s.physics = physics_defaults();
  {
    ParamTable t = root.sub("physics");
    read_physics(t, s.physics);
    t.finish();
  }
  if (s.comm_rate_hz >= 0) s.physics.noise.comm_rate_hz = s.comm_rate_hz;
  if (s.comm_len_s >= 0) s.physics.noise.comm_len_s = s.comm_len_s;

  std::vector<Action> shared;
  for (ParamTable& c : root.array("command")) read_command(c, s.duration_s, shared);

  std::vector<ParamTable> robots = root.array("robot");
  if (robots.empty()) root.fail("robot", "no robots: add at least one [[robot]] with a profile");

  std::vector<RobotProfile> paper_default;  // paper_profiles(s.physics, seed), drawn on first use
  std::vector<bool> explicit_pose;
  std::set<std::string> names;
  uint64_t random_index = 0;
  for (ParamTable& r : robots) {
    std::string profile;
    if (!r.get("profile", profile)) r.fail("profile", "missing (required): \"paper:<ID>\", \"paper:row<N>\", \"paper:all\" or \"random\"");
    std::vector<Entry> entries = parse_profile(r, profile);
    int count = 1;
    r.get("count", count, 1, 100000);
    std::string user_name;
    if (r.get("name", user_name) && !valid_name(user_name))
      r.fail("name", "a name is 1..100 of [A-Za-z0-9._-], not starting with '.'");
    const size_t n_robots = entries.size() * size_t(count);

    Pose start;
    const bool has_x = r.has("x_mm"), has_y = r.has("y_mm");
    if (has_x != has_y) r.fail(has_x ? "x_mm" : "y_mm", "give x_mm and y_mm together (or neither: automatic placement)");
    double hd = 0;
    r.get("heading_deg", hd, -360.0, 360.0);
    bool random_heading = false;
    r.get("random_heading", random_heading);
    if (random_heading && r.has("heading_deg")) r.fail("random_heading", "give heading_deg or random_heading, not both");
    start.theta = hd * kDeg;
    if (has_x) {
      if (n_robots != 1) r.fail("x_mm", "a start position needs an entry that makes one robot (use automatic placement)");
      double x = 0, y = 0;
      const double rad = s.physics.body.radius_m * 1000;
      r.get("x_mm", x, 0.0, s.arena.width_m * 1000);
      r.get("y_mm", y, 0.0, s.arena.height_m * 1000);
      if (s.arena.walls && (x < rad || y < rad || x > s.arena.width_m * 1000 - rad || y > s.arena.height_m * 1000 - rad)) {
        std::ostringstream m;
        m << "the robot (radius " << rad << " mm) does not fit inside the walls at (" << x << ", " << y << ") mm";
        r.fail("x_mm", m.str());
      }
      start.x = x / 1000;
      start.y = y / 1000;
    }

    Physics phys = s.physics;
    const bool own_physics = r.has("physics");
    {
      ParamTable t = r.sub("physics");
      if (own_physics) read_physics(t, phys);
      t.finish();
    }
    std::vector<Action> own;
    for (ParamTable& c : r.array("command")) read_command(c, s.duration_s, own);
    r.finish();

    std::vector<Action> timeline = shared;
    timeline.insert(timeline.end(), own.begin(), own.end());
    std::stable_sort(timeline.begin(), timeline.end(), [](const Action& a, const Action& b) { return a.t_s < b.t_s; });

    std::vector<RobotProfile> paper_own;
    size_t in_entry = 0;  // robots made by this entry so far
    for (int k = 0; k < count; ++k) {
      for (const Entry& e : entries) {
        ScenarioRobot sr;
        if (e.kind == Entry::Random) {
          sr.profile = random_profile(phys, s.seed, random_index++);
        } else if (own_physics) {
          if (paper_own.empty()) paper_own = paper_profiles(phys, s.seed);
          sr.profile = paper_own.at(size_t(e.row));
        } else {
          if (paper_default.empty()) paper_default = paper_profiles(s.physics, s.seed);
          sr.profile = paper_default.at(size_t(e.row));
        }
        std::string base = user_name.empty() ? sr.profile.name : user_name;
        if (!user_name.empty() && n_robots > 1) base += "-" + std::to_string(in_entry);
        ++in_entry;
        std::string nm = base;
        for (int j = 2; names.count(nm); ++j) nm = base + "-" + std::to_string(j);
        names.insert(nm);
        sr.name = nm;
        sr.start = start;
        if (random_heading) {
          Rng rng(s.seed, s.robots.size(), Stream::Scenario);
          sr.start.theta = rng.uniform(-kPi, kPi);
        }
        sr.timeline = timeline;
        s.robots.push_back(std::move(sr));
        explicit_pose.push_back(has_x);
      }
    }
  }
  root.finish();

  // Automatic placement on a grid, robots in scenario order, skipping spots on
  // an object or an explicitly placed robot. "packed": pitch = robot diameter
  // + 20 mm, row by row from the (0, 0) corner; "spread": the arena cut into
  // about square cells, one robot in the middle of each (more rows if
  // objects take cells).
  double rmax = 0;
  std::vector<Pose> taken;
  size_t n_auto = 0;
  for (size_t i = 0; i < s.robots.size(); ++i) {
    rmax = std::max(rmax, s.robots[i].profile.drive.body.radius_m);
    if (explicit_pose[i]) taken.push_back(s.robots[i].start);
    else ++n_auto;
  }
  if (n_auto == 0) return s;
  const double pitch = 2 * rmax + 0.020;
  const double W = s.arena.width_m, H = s.arena.height_m;
  const int max_cols = int(std::floor(W / pitch + 1e-9)), max_rows = int(std::floor(H / pitch + 1e-9));
  std::vector<Pose> spots;
  auto try_grid = [&](int cols, int rows, double cw, double ch) {
    spots.clear();
    for (int r = 0; r < rows && spots.size() < n_auto; ++r) {
      for (int c = 0; c < cols && spots.size() < n_auto; ++c) {
        Pose p;
        p.x = (c + 0.5) * cw;
        p.y = (r + 0.5) * ch;
        if (free_spot(s, p.x, p.y, rmax, taken, rmax)) spots.push_back(p);
      }
    }
    return spots.size() == n_auto;
  };
  bool placed = false;
  if (max_cols >= 1 && max_rows >= 1) {
    if (placement == "packed") {
      placed = try_grid(max_cols, max_rows, pitch, pitch);
    } else {
      const int cols0 = std::max(1, std::min(max_cols, int(std::ceil(std::sqrt(double(n_auto) * W / H)))));
      for (int cols = cols0; cols <= max_cols && !placed; ++cols) {
        for (int rows = std::max(1, int((n_auto + size_t(cols) - 1) / size_t(cols))); rows <= max_rows && !placed; ++rows)
          placed = try_grid(cols, rows, W / cols, H / rows);
      }
    }
  }
  if (!placed) {
    std::ostringstream m;
    m << "the arena (" << W * 1000 << " x " << H * 1000 << " mm) has no room for " << n_auto
      << " robots placed automatically (" << pitch * 1000 << " mm apart, off the objects); make it larger";
    root.fail(root.has("arena") ? "arena" : nullptr, m.str());
  }
  size_t j = 0;
  for (size_t i = 0; i < s.robots.size(); ++i) {
    if (explicit_pose[i]) continue;
    s.robots[i].start.x = spots[j].x;
    s.robots[i].start.y = spots[j].y;
    ++j;
  }
  return s;
}

Scenario load_scenario(const std::string& path, std::optional<uint64_t> seed) {
  return parse_scenario(read_text_file(path), path, seed);
}

}  // namespace sim
}  // namespace glint
