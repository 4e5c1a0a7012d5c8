// glint/sim/rng.hpp — deterministic random streams for the simulator.
//
// Every random process (one per robot part: motor draw, optics draw, noise,
// spikes, communication schedule, ...) owns its own Rng, derived from
// (seed, robot index, stream id) with splitmix64. The generator is
// xoshiro256** and the variates are our own transforms (53-bit uniform,
// Marsaglia polar normal), never std::*_distribution, so the same seed gives
// the same bytes with any compiler and standard library. Turning one feature
// on never changes the draws of another (separate streams).
#pragma once

#include <cmath>
#include <cstdint>

namespace glint {
namespace sim {

inline uint64_t splitmix64(uint64_t x) {
  x += 0x9E3779B97F4A7C15ull;
  x = (x ^ (x >> 30)) * 0xBF58476D1CE4E5B9ull;
  x = (x ^ (x >> 27)) * 0x94D049BB133111EBull;
  return x ^ (x >> 31);
}

/// Stream ids: one per random process. Append only (ids are part of the
/// byte-for-byte reproducibility of old seeds).
enum class Stream : uint64_t {
  RobotDraw = 1,    ///< per-robot parameter draw (random profiles)
  MotorLeft,        ///< per-wheel motor variation
  MotorRight,
  OpticsLeft,       ///< per-wheel gear/optics variation (tooth irregularities, ...)
  OpticsRight,
  NoiseLeft,        ///< white noise, H-bridge / MCU interference
  NoiseRight,
  Comm,             ///< IR communication schedule (spikes and bursts)
  Displacement,     ///< sideways wheel displacement events
  Contact,          ///< slip draws
  Imu,              ///< inertial reference noise and bias
  Scenario,         ///< scenario-level draws (random robots, start poses)
};

/// The variates, on any 64-bit generator D with `uint64_t next()` (CRTP):
/// one implementation for the simulator's Rng and the test synthesiser's.
template <typename D>
class Variates {
 public:
  /// Uniform in [0, 1), 53 bits.
  double uniform() { return double(self().next() >> 11) * (1.0 / 9007199254740992.0); }
  double uniform(double lo, double hi) { return lo + (hi - lo) * uniform(); }
  /// Standard normal (Marsaglia polar; the spare is kept).
  double normal() {
    if (have_spare_) {
      have_spare_ = false;
      return spare_;
    }
    double u, v, s;
    do {
      u = 2.0 * uniform() - 1.0;
      v = 2.0 * uniform() - 1.0;
      s = u * u + v * v;
    } while (s >= 1.0 || s == 0.0);
    const double m = std::sqrt(-2.0 * std::log(s) / s);
    spare_ = v * m;
    have_spare_ = true;
    return u * m;
  }
  double normal(double mean, double sigma) { return mean + sigma * normal(); }
  /// Exponential with the given mean (for Poisson event schedules).
  double exponential(double mean) { return -mean * std::log(1.0 - uniform()); }
  bool bernoulli(double p) { return uniform() < p; }

 private:
  D& self() { return static_cast<D&>(*this); }
  double spare_ = 0.0;
  bool have_spare_ = false;
};

class Rng : public Variates<Rng> {
 public:
  Rng() : Rng(0, 0, Stream::RobotDraw) {}
  Rng(uint64_t seed, uint64_t robot, Stream stream) {
    uint64_t x = splitmix64(seed) ^ splitmix64(robot * 0x2545F4914F6CDD1Dull + 0x1234567ull) ^
                 splitmix64(static_cast<uint64_t>(stream) * 0x9E3779B97F4A7C15ull);
    for (auto& w : s_) w = x = splitmix64(x);
  }
  uint64_t next() {
    const uint64_t r = rotl(s_[1] * 5, 7) * 9;
    const uint64_t t = s_[1] << 17;
    s_[2] ^= s_[0];
    s_[3] ^= s_[1];
    s_[1] ^= s_[2];
    s_[0] ^= s_[3];
    s_[2] ^= t;
    s_[3] = rotl(s_[3], 45);
    return r;
  }
  /// Integer uniform in [lo, hi] (inclusive; hi - lo < 2^32).
  int64_t uniform_int(int64_t lo, int64_t hi) {
    const uint64_t n = uint64_t(hi - lo) + 1u;
    return lo + int64_t(((next() >> 32) * n) >> 32);
  }

 private:
  static uint64_t rotl(uint64_t x, int k) { return (x << k) | (x >> (64 - k)); }
  uint64_t s_[4];
};

}  // namespace sim
}  // namespace glint
