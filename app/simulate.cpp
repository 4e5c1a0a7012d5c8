#include "simulate.hpp"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <glint/sim/scenario.hpp>
#include <glint/sim/world.hpp>

#include <cerrno>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <iomanip>
#include <sstream>
#include <vector>

#include <nlohmann/json.hpp>

#include "atomic_file.hpp"
#include "detect.hpp"

namespace glint::app {

namespace {

namespace fs = std::filesystem;
using glint::sim::Robot;
using glint::sim::WheelRecord;
using json = nlohmann::ordered_json;

constexpr const char* kWheelName[2] = {"left", "right"};
constexpr double kPi = 3.14159265358979323846;
// Records are written out every this many simulated seconds, so memory does
// not grow with the duration (about 3 bytes per sample are buffered).
constexpr double kDrainIntervalS = 5.0;

// x rounded to `scale` (a power of ten) parts: round(x * scale) / scale is the
// double nearest the decimal, which the JSON writer prints in its short form.
double round_to(double x, double scale) { return std::round(x * scale) / scale; }

char* put_u64(char* p, uint64_t v) {
  char d[20];
  int n = 0;
  do {
    d[n++] = char('0' + v % 10);
    v /= 10;
  } while (v);
  while (n) *p++ = d[--n];
  return p;
}

// Appends to one file of the (temporary) output directory: opened, written
// and closed at every drain, so a thousand robots never hold 4000 descriptors.
void append_file(const std::string& path, const std::string& data) {
  const int fd = ::open(path.c_str(), O_WRONLY | O_CREAT | O_APPEND | O_CLOEXEC, 0666);
  if (fd < 0) throw FileError(path + ": cannot write output file: " + std::strerror(errno));
  const char* p = data.data();
  size_t n = data.size();
  while (n > 0) {
    const ssize_t w = ::write(fd, p, n);
    if (w < 0) {
      if (errno == EINTR) continue;
      const std::string e = std::strerror(errno);
      ::close(fd);
      throw FileError(path + ": write error: " + e);
    }
    p += w;
    n -= size_t(w);
  }
  if (::close(fd) != 0) throw FileError(path + ": write error: " + std::strerror(errno));
}

struct WheelOut {
  std::string trace, events;  // paths
  uint64_t stall_starts = 0, periods = 0, rejected = 0;
};

struct RobotOut {
  std::string dir;
  WheelOut wheel[2];
};

// The sample times are whole microseconds at the paper's timing (one cycle is
// 105 ticks of 4 us = 420 us): written exactly, as integers.
struct TimeFormat {
  uint64_t cycle_us = 0;  // 0: not whole microseconds, use %.6f
  TimeFormat() {
    const double us = Robot::cycle_s() * 1e6;
    if (std::fabs(us - std::round(us)) < 1e-6) cycle_us = uint64_t(std::llround(us));
  }
  char* put(char* p, uint64_t i, int w) const {
    if (!cycle_us) return p + std::snprintf(p, 32, "%.6f", glint::sim::sample_time_s(i, w));
    const uint64_t t = (2 * i + uint64_t(w) + 1) * cycle_us;
    p = put_u64(p, t / 1000000);
    *p++ = '.';
    uint64_t f = t % 1000000;
    for (int k = 5; k >= 0; --k) {
      p[k] = char('0' + f % 10);
      f /= 10;
    }
    return p + 6;
  }
};

// Writes out what the robot recorded since the last drain and clears it.
void drain(Robot& robot, RobotOut& ro, const TimeFormat& tf, std::string& buf) {
  for (int w = 0; w < 2; ++w) {
    WheelRecord& rec = robot.record(w);
    WheelOut& wo = ro.wheel[w];
    if (!rec.adc.empty()) {
      buf.clear();
      uint64_t i = rec.samples - rec.adc.size();  // index of rec.adc[0]
      char line[96];
      for (size_t k = 0; k < rec.adc.size(); ++k, ++i) {
        char* p = put_u64(line, i);
        *p++ = ',';
        p = tf.put(p, i, w);
        *p++ = ',';
        p = put_u64(p, rec.adc[k]);
        *p++ = ',';
        *p++ = k < rec.driven.size() && rec.driven[k] ? '1' : '0';
        *p++ = '\n';
        buf.append(line, size_t(p - line));
      }
      append_file(wo.trace, buf);
      rec.adc.clear();
      rec.driven.clear();
    }
    if (!rec.events.empty()) {
      buf.clear();
      char line[64];
      for (const glint::sim::PipelineEvent& e : rec.events) {
        char* p = put_u64(line, e.sample);
        *p++ = ',';
        const char* name = "period";
        bool has_value = true;
        switch (e.kind) {
          case glint::event::kPeriod: name = "period"; ++wo.periods; break;
          case glint::event::kRejected: name = "rejected"; ++wo.rejected; break;
          case glint::event::kStallStart: name = "stall_start"; has_value = false; ++wo.stall_starts; break;
          case glint::event::kStallEnd: name = "stall_end"; has_value = false; break;
          default: name = "unknown"; has_value = false; break;
        }
        const size_t len = std::strlen(name);
        std::memcpy(p, name, len);
        p += len;
        *p++ = ',';
        if (has_value) {
          p = format_q4(p, uint32_t(std::lround(e.value * 16.0)));
        } else {
          *p++ = '0';
        }
        *p++ = '\n';
        buf.append(line, size_t(p - line));
      }
      append_file(wo.events, buf);
      rec.events.clear();
    }
  }
}

json or_null(double x, bool ok) { return ok ? json(x) : json(nullptr); }

json truth_json(const glint::sim::Scenario& sc, size_t k, const Robot& r) {
  const glint::sim::ScenarioRobot& sr = sc.robots[k];
  json j;
  j["robot"] = sr.name;
  j["index"] = k;
  j["profile"] = {{"name", sr.profile.name},
                  {"id", sr.profile.id},
                  {"modified_gear", {sr.profile.modified_gear[0], sr.profile.modified_gear[1]}}};
  j["sample_rate_hz"] = Robot::sample_rate_hz();
  j["duration_s"] = r.time_s();
  json wheels;
  for (int w = 0; w < 2; ++w) {
    const WheelRecord& rec = r.record(w);
    json jw;
    jw["samples"] = rec.samples;
    jw["revolutions"] = rec.revolutions.size();
    jw["true_travel_mm"] = r.true_travel_mm(w);
    jw["ground_travel_mm"] = r.drive().ground_travel(w) * 1000.0;
    json stalls = json::array();
    bool open = false;
    for (const WheelRecord::Interval& iv : rec.stalls) {
      const bool o = iv.end == UINT64_MAX;
      open = open || o;
      stalls.push_back({iv.start, o ? rec.samples : iv.end});
    }
    jw["stall_intervals"] = stalls;
    jw["stall_open_at_end"] = open;
    jw["revolution_samples"] = rec.revolutions;
    wheels[kWheelName[w]] = jw;
  }
  j["wheels"] = wheels;
  json rows = json::array();
  for (const glint::sim::TruthPose& p : r.poses()) {
    rows.push_back({round_to(p.t_s, 1e6), round_to(p.pose.x * 1000, 1e3), round_to(p.pose.y * 1000, 1e3),
                    round_to(p.pose.theta * 180 / kPi, 1e4), round_to(p.gyro_heading * 180 / kPi, 1e4)});
  }
  j["pose"] = {{"columns", {"t_s", "x_mm", "y_mm", "heading_deg", "gyro_heading_deg"}}, {"rows", rows}};
  return j;
}

struct Totals {
  uint64_t samples = 0, rev_true = 0, rev_pipe = 0, stalls_true = 0, stalls_det = 0, wheels = 0;
  double dist_true = 0, dist_odo = 0, sum_abs_err = 0, max_abs_err = 0;
  uint64_t err_wheels = 0;
};

json robot_summary(const glint::sim::Scenario& sc, size_t k, const Robot& r, const RobotOut& ro, Totals& t) {
  json j;
  j["name"] = sc.robots[k].name;
  j["profile"] = sc.robots[k].profile.name;
  json wheels;
  for (int w = 0; w < 2; ++w) {
    const WheelRecord& rec = r.record(w);
    const WheelOut& wo = ro.wheel[w];
    const double dt = r.true_travel_mm(w), dodo = r.odometer_mm(w);
    const bool has_err = dt > 1.0;  // below 1 mm travelled a percentage says nothing
    const double err = has_err ? (dodo - dt) / dt * 100.0 : 0.0;
    json jw;
    jw["samples"] = rec.samples;
    jw["revolutions_true"] = rec.revolutions.size();
    jw["revolutions_pipeline"] = r.channel(w).turns();
    jw["distance_true_mm"] = dt;
    jw["distance_odometer_mm"] = dodo;
    jw["distance_error_pct"] = or_null(err, has_err);
    jw["stalls_true"] = rec.stalls.size();
    jw["stalls_detected"] = wo.stall_starts;
    jw["periods"] = wo.periods;
    jw["rejected"] = wo.rejected;
    const bool any = rec.samples > 0 && rec.amp_max >= rec.amp_min;
    jw["signal_min"] = or_null(rec.amp_min, any);
    jw["signal_max"] = or_null(rec.amp_max, any);
    jw["signal_pp"] = or_null(rec.amp_max - rec.amp_min, any);
    wheels[kWheelName[w]] = jw;
    ++t.wheels;
    t.samples += rec.samples;
    t.rev_true += rec.revolutions.size();
    t.rev_pipe += r.channel(w).turns();
    t.stalls_true += rec.stalls.size();
    t.stalls_det += wo.stall_starts;
    t.dist_true += dt;
    t.dist_odo += dodo;
    if (has_err) {
      ++t.err_wheels;
      t.sum_abs_err += std::fabs(err);
      t.max_abs_err = std::max(t.max_abs_err, std::fabs(err));
    }
  }
  j["wheels"] = wheels;
  const glint::sim::Pose& p = r.drive().pose();
  j["pose_end"] = {{"x_mm", p.x * 1000}, {"y_mm", p.y * 1000}, {"heading_deg", p.theta * 180 / kPi}};
  j["energy_j"] = r.drive().energy_j();
  return j;
}

// A hidden directory beside the output, removed unless released.
class TempDir {
 public:
  explicit TempDir(const fs::path& target) {
    std::string templ = (target.parent_path() / ("." + target.filename().string() + ".tmp-XXXXXX")).string();
    if (!::mkdtemp(templ.data()))
      throw FileError(target.string() + ": cannot create a directory beside it: " + std::strerror(errno));
    path_ = templ;
  }
  ~TempDir() {
    if (!path_.empty()) {
      std::error_code ec;
      fs::remove_all(path_, ec);
    }
  }
  const fs::path& path() const { return path_; }
  void release() { path_.clear(); }

 private:
  fs::path path_;
};

// Moves the finished temporary directory to `target`, replacing a previous
// output there (moved aside first and removed after; restored on failure).
void commit_dir(TempDir& tmp, const fs::path& target, bool replace) {
  std::string old;
  if (replace) {
    old = (target.parent_path() / ("." + target.filename().string() + ".old-XXXXXX")).string();
    if (!::mkdtemp(old.data())) throw FileError(target.string() + ": cannot replace: " + std::strerror(errno));
    if (std::rename(target.c_str(), old.c_str()) != 0) {
      const std::string e = std::strerror(errno);
      ::rmdir(old.c_str());
      throw FileError(target.string() + ": cannot replace: " + e);
    }
  }
  if (std::rename(tmp.path().c_str(), target.c_str()) != 0) {
    const std::string e = std::strerror(errno);
    if (replace) std::rename(old.c_str(), target.c_str());
    throw FileError(target.string() + ": cannot write output directory: " + e);
  }
  tmp.release();
  if (replace) {
    std::error_code ec;
    fs::remove_all(old, ec);
  }
}

void write_whole(const std::string& path, const std::string& text) {
  AtomicFile f(path);
  f.write(text);
  f.commit();
}

}  // namespace

int run_simulate(const SimulateOptions& o, std::ostream& out, std::ostream& err) {
  const char* const me = "glint simulate: ";
  // 1. The scenario: any problem is one line and exit 2, before anything is created.
  glint::sim::Scenario sc;
  std::string text;
  try {
    text = glint::sim::read_text_file(o.scenario);
    sc = glint::sim::parse_scenario(text, o.scenario, o.seed);
  } catch (const glint::sim::ConfigError& e) {
    err << me << e.what() << '\n';
    return kExitBadInput;
  }
  if (o.threads < 0) {
    err << me << "--threads must be >= 0 (0 = all cores)\n";
    return kExitBadInput;
  }

  // 2. The output directory: created fresh, or replacing an earlier output.
  if (o.out.empty()) {
    err << me << "--out needs a directory name\n";
    return kExitBadInput;
  }
  fs::path target = fs::absolute(fs::path(o.out)).lexically_normal();
  if (target.filename().empty()) target = target.parent_path();
  std::error_code ec;
  const fs::file_status st = fs::status(target, ec);
  const bool exists = fs::exists(st);
  if (exists && !fs::is_directory(st)) {
    err << me << "--out " << o.out << ": exists and is not a directory\n";
    return kExitBadInput;
  }
  if (exists && !fs::is_empty(target, ec) && !fs::exists(target / "summary.json")) {
    err << me << "--out " << o.out
        << ": is not empty and holds no glint simulate output (summary.json); refusing to replace it\n";
    return kExitBadInput;
  }

  const auto t0 = std::chrono::steady_clock::now();
  double robot_seconds = 0;
  try {
    fs::create_directories(target.parent_path(), ec);
    if (ec) throw FileError(target.parent_path().string() + ": cannot create: " + ec.message());
    TempDir tmp(target);

    // 3. Simulate, writing the records out as they come.
    glint::sim::WorldOptions wo;
    wo.threads = o.threads;
    glint::sim::World world(sc, wo);
    std::vector<RobotOut> outs(world.size());
    for (size_t k = 0; k < world.size(); ++k) {
      RobotOut& ro = outs[k];
      ro.dir = (tmp.path() / sc.robots[k].name).string();
      if (!fs::create_directory(ro.dir, ec) || ec)
        throw FileError(ro.dir + ": cannot create: " + ec.message());
      for (int w = 0; w < 2; ++w) {
        ro.wheel[w].trace = ro.dir + "/" + kWheelName[w] + ".trace.csv";
        ro.wheel[w].events = ro.dir + "/" + kWheelName[w] + ".events.csv";
        if (sc.options.record_trace) append_file(ro.wheel[w].trace, "sample,t,adc,driven\n");
        append_file(ro.wheel[w].events, "sample,event,value\n");
      }
    }
    const TimeFormat tf;
    std::string buf;
    double next_drain = kDrainIntervalS, next_report = 0;
    auto drain_all = [&] {
      for (size_t k = 0; k < world.size(); ++k) drain(world.robot(k), outs[k], tf, buf);
    };
    world.run([&](double t) {
      if (t + 1e-9 >= next_drain) {
        drain_all();
        next_drain += kDrainIntervalS;
      }
      if (o.progress && t + 1e-9 >= next_report) {
        err << me << sc.name << ": t = " << std::fixed << std::setprecision(1) << t << " / "
            << sc.duration_s << " s\n";
        next_report += std::max(1.0, sc.duration_s / 10);
      }
    });
    drain_all();
    robot_seconds = world.time_s() * double(world.size());

    // 4. Truth and summary.
    Totals tot;
    json robots = json::array();
    for (size_t k = 0; k < world.size(); ++k) {
      write_whole(outs[k].dir + "/truth.json", truth_json(sc, k, world.robot(k)).dump(1) + "\n");
      robots.push_back(robot_summary(sc, k, world.robot(k), outs[k], tot));
    }
    json s;
    s["scenario"] = sc.name;
    s["seed"] = sc.seed;
    s["duration_s"] = world.time_s();
    s["robots"] = world.size();
    s["sample_rate_hz"] = Robot::sample_rate_hz();
    s["adc_bits"] = sc.options.adc_bits;
    s["trace"] = sc.options.record_trace;
    json overall;
    overall["robot_seconds"] = robot_seconds;
    overall["wheels"] = tot.wheels;
    overall["samples"] = tot.samples;
    overall["revolutions_true"] = tot.rev_true;
    overall["revolutions_pipeline"] = tot.rev_pipe;
    overall["distance_true_mm"] = tot.dist_true;
    overall["distance_odometer_mm"] = tot.dist_odo;
    overall["distance_error_pct"] =
        or_null((tot.dist_odo - tot.dist_true) / tot.dist_true * 100.0, tot.dist_true > 1.0);
    overall["mean_abs_distance_error_pct"] =
        or_null(tot.sum_abs_err / double(tot.err_wheels), tot.err_wheels > 0);
    overall["max_abs_distance_error_pct"] = or_null(tot.max_abs_err, tot.err_wheels > 0);
    overall["stalls_true"] = tot.stalls_true;
    overall["stalls_detected"] = tot.stalls_det;
    s["overall"] = overall;
    json objects = json::array();
    for (size_t i = 0; i < world.arena().objects.size(); ++i) {
      const glint::sim::Object& ob = world.arena().objects[i];
      objects.push_back({{"x_mm", ob.x * 1000}, {"y_mm", ob.y * 1000}, {"moved_mm", world.object_moved_m()[i] * 1000}});
    }
    s["objects"] = objects;
    s["robot"] = robots;
    write_whole((tmp.path() / "scenario.toml").string(), text);
    write_whole((tmp.path() / "summary.json").string(), s.dump(2) + "\n");

    // 5. In place, all at once.
    commit_dir(tmp, target, exists);
  } catch (const FileError& e) {
    err << me << e.what() << '\n';
    return kExitIoError;
  } catch (const fs::filesystem_error& e) {
    err << me << e.what() << '\n';
    return kExitIoError;
  } catch (const glint::sim::ConfigError& e) {  // e.g. a broken embedded physics.toml
    err << me << e.what() << '\n';
    return kExitBadInput;
  } catch (const std::exception& e) {
    err << me << e.what() << '\n';
    return kExitIoError;
  }
  const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  out << me << sc.name << ": " << sc.robots.size() << " robot" << (sc.robots.size() == 1 ? "" : "s") << " x "
      << sc.duration_s << " s simulated in " << std::fixed << std::setprecision(2) << wall << " s ("
      << std::setprecision(0) << robot_seconds / std::max(wall, 1e-9) << " robot-s/s); wrote " << o.out << '\n';
  return kExitOk;
}

}  // namespace glint::app
