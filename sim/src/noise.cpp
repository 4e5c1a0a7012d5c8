// Noise of one wheel's sensor channel (paper §2, Fig. 6, Fig. 8). See
// optics.hpp; values and sources in sim/physics.toml [noise].
//
// Per sample, always exactly one normal and one uniform are drawn from the
// wheel's noise stream, whatever the switches: turning one term on or off
// never shifts the draws of another. The communication schedule (messages of
// the main board's IR emitters) is one stream per robot (Stream::Comm, robot
// index), so both wheels see the same messages; which samples a message hits
// is drawn per wheel from its own stream.
#include <cmath>
#include <limits>

#include "glint/sim/optics.hpp"

namespace glint {
namespace sim {

void read_params(ParamTable& t, NoiseParams& p) {
  t.get("white_v", p.white_v, 0.0, 1.0);
  t.get("hbridge_v", p.hbridge_v, 0.0, 1.0);
  t.get("mcu_v", p.mcu_v, 0.0, 1.0);
  t.get("second_board_v", p.second_board_v, 0.0, 1.0);
  t.get("comm_rate_hz", p.comm_rate_hz, 0.0, 1000.0);
  t.get("comm_len_s", p.comm_len_s, 0.0, 10.0);
  t.get("comm_hit_prob", p.comm_hit_prob, 0.0, 1.0);
  t.get("comm_spike_v", p.comm_spike_v, 0.0, 3.3);
}

void SensorNoise::init(const NoiseParams& p, const Switches& s, uint64_t seed, uint64_t robot_index, int wheel) {
  p_ = p;
  s_ = s;
  white_ = Rng(seed, robot_index, wheel == 0 ? Stream::NoiseLeft : Stream::NoiseRight);
  comm_ = Rng(seed, robot_index, Stream::Comm);
  // Hit draws: a per-wheel stream distinct from the robot's schedule stream
  // (its seed argument differs, so it never equals any Rng(seed, r, Comm)).
  hit_ = Rng(seed ^ 0xA5A5C0FFEE5A5A5Bull, robot_index * 2u + uint64_t(wheel), Stream::Comm);
  double var = 0;
  if (s.white) var += p.white_v * p.white_v;
  if (s.mcu) var += p.mcu_v * p.mcu_v;
  if (s.second_board) var += p.second_board_v * p.second_board_v;
  sigma_ = std::sqrt(var);
  hb_ = s.hbridge ? p.hbridge_v : 0.0;
  sending_ = false;
  messages_ = 0;
  comm_end_s_ = -1;
  comm_start_s_ = comm_end_s_ - p.comm_len_s;
  comm_next_s_ = std::numeric_limits<double>::infinity();
  if (s.comm && p.comm_rate_hz > 0 && p.comm_len_s > 0) {
    // Messages do not overlap (one set of emitters): start-to-start mean is
    // 1 / comm_rate_hz, i.e. idle gaps exponential with mean 1/rate - len.
    comm_next_s_ = comm_.exponential(std::max(1.0 / p.comm_rate_hz - p.comm_len_s, 1e-6));
  }
}

}  // namespace sim
}  // namespace glint
