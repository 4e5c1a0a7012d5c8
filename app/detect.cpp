#include "detect.hpp"

#include <charconv>
#include <cmath>
#include <cstdio>
#include <exception>
#include <limits>
#include <memory>

#include "atomic_file.hpp"
#include "csv_reader.hpp"

namespace glint::app {

namespace {

constexpr uint32_t kMaxPeriodSamples = glint::kMaxPeriodLimit;  // the core's limit (params.hpp)

const char* mode_name(glint::Mode m) { return m == glint::Mode::Tooth ? "tooth" : "wheel"; }

char* put_u64(char* out, uint64_t v) {
  return std::to_chars(out, out + 20, v).ptr;
}

}  // namespace

glint::ChannelParams channel_params_for(const DetectOptions& o) {
  if (!(o.rate_hz > 0) || !std::isfinite(o.rate_hz))
    throw std::invalid_argument("--rate must be a positive number of Hz");
  // The core needs one period's distance step below 2^24 du/256 (params.hpp):
  // perimeter < 1.31 m, so D <= 400 mm.
  if (!(o.diameter_mm >= 0.001) || !(o.diameter_mm <= 400.0))
    throw std::invalid_argument("--diameter must be in 0.001..400 mm");
  if (o.teeth < 1 || o.teeth > 255) throw std::invalid_argument("--teeth must be in 1..255");
  if (o.adc_bits != 8 && o.adc_bits != 10) throw std::invalid_argument("--adc-bits must be 8 or 10");

  const double scale = o.rate_hz / kPaperRateHz;
  const double div = o.mode == glint::Mode::Tooth ? static_cast<double>(o.teeth) : 1.0;
  constexpr double kEps = 1e-9;  // 400.0000000001 must not round up to 401
  // 50 samples per turn at 1190 Hz is 860 mm/s for the paper wheel, above any
  // speed the paper reports (614 mm/s at P = 70); the core's 32-bit odometer
  // cannot wrap within a day at that speed (params.hpp, ChannelParams).
  const double lo = std::max(2.0, std::floor(50.0 * scale / div + kEps));
  const double hi = std::ceil(400.0 * scale / div - kEps);
  if (hi > kMaxPeriodSamples)
    throw std::invalid_argument("--rate " + std::to_string(o.rate_hz) +
                                ": the longest plausible period would be " +
                                std::to_string(static_cast<long long>(hi)) +
                                " samples, the core supports at most " +
                                std::to_string(kMaxPeriodSamples));
  if (!(hi > lo))
    throw std::invalid_argument("--rate/--teeth leave no plausible period range (" +
                                std::to_string(static_cast<long long>(lo)) + ".." +
                                std::to_string(static_cast<long long>(hi)) + " samples)");

  const auto diameter_um = static_cast<uint32_t>(std::lround(o.diameter_mm * 1000.0));
  return glint::make_channel_params(o.mode, static_cast<uint8_t>(o.adc_bits),
                                    static_cast<uint8_t>(o.teeth),
                                    glint::perimeter_q8_from_diameter_um(diameter_um),
                                    static_cast<uint16_t>(lo), static_cast<uint16_t>(hi));
}

double revolutions(const DetectOptions& o, const DetectStats& s) {
  return o.mode == glint::Mode::Tooth ? static_cast<double>(s.turns) / o.teeth
                                      : static_cast<double>(s.turns);
}

nlohmann::ordered_json summary_json(const DetectOptions& o, const glint::ChannelParams& p,
                                    const DetectStats& s) {
  nlohmann::ordered_json j;
  const double distance_mm = s.distance / kDistanceUnitsPerMm;
  j["samples"] = s.samples;
  if (o.mode == glint::Mode::Tooth)
    j["revolutions"] = revolutions(o, s);
  else
    j["revolutions"] = s.turns;
  j["distance_mm"] = distance_mm;
  if (s.periods)
    j["mean_period"] = static_cast<double>(s.period_sum_q4) / 16.0 / static_cast<double>(s.periods);
  else
    j["mean_period"] = nullptr;
  j["stalls"] = s.stalls;
  j["mode"] = mode_name(o.mode);
  j["rate_hz"] = o.rate_hz;
  j["diameter_mm"] = o.diameter_mm;
  j["teeth"] = o.teeth;
  j["adc_bits"] = o.adc_bits;
  j["periods"] = s.periods;
  j["rejected"] = s.rejected;
  j["mean_speed_mm_s"] =
      s.samples ? distance_mm / (static_cast<double>(s.samples) / o.rate_hz) : 0.0;
  j["stalled_at_end"] = s.stalled_at_end;
  j["stall_samples"] = s.stall_samples;
  j["min_period"] = p.min_period;
  j["max_period"] = p.max_period;
  return j;
}

char* format_q4(char* out, uint32_t q4) {
  out = put_u64(out, q4 >> 4);
  unsigned frac = (q4 & 15u) * 625u;  // 1/16 = 0.0625: exact in 4 decimals
  if (frac) {
    *out++ = '.';
    char d[4];
    for (int i = 3; i >= 0; --i) {
      d[i] = static_cast<char>('0' + frac % 10);
      frac /= 10;
    }
    int n = 4;
    while (d[n - 1] == '0') --n;
    for (int i = 0; i < n; ++i) *out++ = d[i];
  }
  return out;
}

namespace {

// One EVENTS.csv row.
inline void put_event(AtomicFile& f, uint64_t sample, const char* name, std::size_t name_len,
                      const uint16_t* q4) {
  char line[64];
  char* p = put_u64(line, sample);
  *p++ = ',';
  for (std::size_t i = 0; i < name_len; ++i) *p++ = name[i];
  *p++ = ',';
  if (q4)
    p = format_q4(p, *q4);
  else
    *p++ = '0';
  *p++ = '\n';
  f.write(line, static_cast<std::size_t>(p - line));
}

#define GLINT_EVENT(f, n, name, q4) put_event(f, n, name, sizeof(name) - 1, q4)

template <typename Det>
int detect(const DetectOptions& o, std::ostream& err) {
  std::unique_ptr<Det> det;
  try {
    det = std::make_unique<Det>(o);
  } catch (const std::invalid_argument& e) {
    err << "glint detect: " << e.what() << '\n';
    return kExitBadInput;
  }

  try {
    // The trace is opened first: a missing or headerless trace creates nothing.
    // Parsing runs on a second thread, the pipeline on this one.
    ThreadedTraceReader reader(o.trace, o.adc_bits);
    AtomicFile events(o.events);
    AtomicFile summary(o.summary);
    events.write("sample,event,value\n");

    uint64_t n = 0;
    const auto& ch = det->channel();
    for (;;) {
      const TraceSample* batch = nullptr;
      const std::size_t got = reader.next_chunk(batch);
      if (got == 0) break;
      for (std::size_t i = 0; i < got; ++i, ++n) {
        const uint8_t ev = det->feed(batch[i].adc, batch[i].driven);
        if (!ev) continue;
        if (ev & glint::event::kRejected) {
          const uint16_t v = ch.rejected_q4();
          GLINT_EVENT(events, n, "rejected", &v);
        }
        if (ev & glint::event::kPeriod) {
          const uint16_t v = ch.period_q4();
          GLINT_EVENT(events, n, "period", &v);
        }
        if (ev & glint::event::kStallStart) GLINT_EVENT(events, n, "stall_start", nullptr);
        if (ev & glint::event::kStallEnd) GLINT_EVENT(events, n, "stall_end", nullptr);
      }
    }
    if (n == 0)
      throw CsvError(o.trace, reader.line(), "no data rows after the header");

    const DetectStats s = det->stats();
    summary.write(summary_json(o, det->params(), s).dump(2));
    summary.put('\n');

    events.commit();
    try {
      summary.commit();
    } catch (...) {
      std::remove(o.events.c_str());  // no partial output: both or neither
      throw;
    }
  } catch (const CsvError& e) {
    err << "glint detect: " << e.what() << '\n';
    return kExitBadInput;
  } catch (const FileError& e) {
    err << "glint detect: " << e.what() << '\n';
    return kExitIoError;
  }
  return kExitOk;
}

#undef GLINT_EVENT

}  // namespace

int run_detect(const DetectOptions& o, std::ostream& err) {
  if (o.events == o.summary) {
    err << "glint detect: --events and --summary name the same file '" << o.events << "'\n";
    return kExitBadInput;
  }
  try {
    if (o.mode == glint::Mode::Tooth) return detect<ToothDetector>(o, err);
    return detect<WheelDetector>(o, err);
  } catch (const std::exception& e) {
    err << "glint detect: " << e.what() << '\n';
    return kExitIoError;
  }
}

}  // namespace glint::app
