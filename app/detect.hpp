// `glint detect`: run one wheel's recorded ADC trace through the core
// pipeline (glint::WheelChannel) and write what the firmware would have seen.
// Contract: DESIGN.md, "app/: the glint command"; formats: README.md.
#pragma once

#include <glint/wheel_channel.hpp>

#include <cstdint>
#include <ostream>
#include <stdexcept>
#include <string>

#include <nlohmann/json.hpp>

namespace glint::app {

// The paper's sampling rate per wheel, 250000 / (2 * (70 + 35)) Hz (eq. 5).
// The default plausible-period limits below are stated at this rate.
constexpr double kPaperRateHz = 1190.476;

struct DetectOptions {
  std::string trace;    // input TRACE.csv
  std::string events;   // output EVENTS.csv
  std::string summary;  // output SUMMARY.json
  double rate_hz = kPaperRateHz;
  double diameter_mm = 11.5;
  unsigned teeth = 12;
  glint::Mode mode = glint::Mode::Wheel;
  unsigned adc_bits = 8;
};

// The core's distance unit (goneDistance): 1/50 mm = 20 um.
constexpr double kDistanceUnitsPerMm = 50.0;

// Exit codes of run_detect (and of `glint detect`).
constexpr int kExitOk = 0;
constexpr int kExitIoError = 1;    // an output file could not be written
constexpr int kExitBadInput = 2;   // bad options or a bad trace file

// Channel parameters for the options (built with glint::make_channel_params):
//  - perimeter pi*D in distance units (1/50 mm) x 256, diameter rounded to 1 um;
//  - plausible periods, in samples of the selected mode: wheel 50..400,
//    tooth max(2, 50/teeth)..ceil(400/teeth), both at kPaperRateHz and
//    scaled by rate_hz / kPaperRateHz.
// Throws std::invalid_argument for options outside what the core supports.
glint::ChannelParams channel_params_for(const DetectOptions& o);

// Counts kept beside the channel while a trace is processed.
struct DetectStats {
  uint64_t samples = 0;
  uint64_t periods = 0;        // `period` events
  uint64_t period_sum_q4 = 0;  // sum of the emitted period values, 1/16 samples
  uint64_t rejected = 0;       // `rejected` events
  uint64_t stalls = 0;         // `stall_start` events
  uint64_t stall_samples = 0;  // samples during which the channel reported a stall
  bool stalled_at_end = false;
  uint32_t turns = 0;          // channel.turns() at the end
  uint32_t distance = 0;       // channel.distance() at the end, 1/50 mm
};

// The per-wheel pipeline of `glint detect` (and `glint demo`): one channel
// plus the statistics of the summary. The core fixes the mode at compile
// time (Cfg::kMode): WheelDetector for --mode wheel, ToothDetector for tooth.
template <typename Cfg>
class BasicDetector {
 public:
  // Throws std::invalid_argument if o is outside what the core supports, or
  // if o.mode is not Cfg::kMode.
  explicit BasicDetector(const DetectOptions& o) : params_(channel_params_for(o)) {
    if (o.mode != Cfg::kMode) throw std::invalid_argument("detector built for the other --mode");
    ch_.init(params_);
  }
  BasicDetector(const BasicDetector&) = delete;
  BasicDetector& operator=(const BasicDetector&) = delete;

  // One ADC sample; returns the channel's event bits (glint::event::k*).
  uint8_t feed(uint16_t adc, bool driven) {
    const uint8_t ev = ch_.update(adc, driven);
    ++stats_.samples;
    if (ev & glint::event::kPeriod) {
      ++stats_.periods;
      stats_.period_sum_q4 += ch_.period_q4();
    }
    if (ev & glint::event::kRejected) ++stats_.rejected;
    if (ev & glint::event::kStallStart) ++stats_.stalls;
    if (ch_.stalled()) ++stats_.stall_samples;
    return ev;
  }
  const glint::WheelChannel<Cfg>& channel() const { return ch_; }
  const glint::ChannelParams& params() const { return params_; }
  DetectStats stats() const {
    DetectStats s = stats_;
    s.stalled_at_end = ch_.stalled();
    s.turns = ch_.turns();
    s.distance = ch_.distance();
    return s;
  }

 private:
  glint::ChannelParams params_;
  glint::WheelChannel<Cfg> ch_;
  DetectStats stats_;
};

using WheelDetector = BasicDetector<glint::DefaultChannelConfig>;
using ToothDetector = BasicDetector<glint::ToothChannelConfig>;

// Wheel turns: turns() in wheel mode, turns()/teeth in tooth mode.
double revolutions(const DetectOptions& o, const DetectStats& s);

// The SUMMARY.json document.
nlohmann::ordered_json summary_json(const DetectOptions& o, const glint::ChannelParams& p,
                                    const DetectStats& s);

// Appends "<int>[.<frac>]" for a Q12.4 value (1/16 units): up to 4 decimals,
// trailing zeros trimmed. Returns the end of the written text; `out` needs
// 10 bytes.
char* format_q4(char* out, uint32_t q4);

// Runs `glint detect`. Writes one line to `err` on failure. Returns an exit
// code (kExit*). On failure neither output file exists afterwards (nor any
// temporary file).
int run_detect(const DetectOptions& o, std::ostream& err);

}  // namespace glint::app
