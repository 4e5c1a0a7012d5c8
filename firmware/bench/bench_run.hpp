// bench_run.hpp - the bench loop, shared verbatim by the AVR images
// (bench_main.cpp) and the host reference (host_reference.cpp), so both feed
// the core the same samples in the same order with the same parameters.
//
// Board     supplies the samples and the timing probe (debug pin on AVR,
//           nothing on the host).
// Odometry  owns the channels: PipelineOdometry (two glint::WheelChannel<>)
//           or, in the baseline image, NullOdometry (no channels, no code).
//
// Order per sample index i, like the real measurement ISR that serves the
// wheels in turn: left wheel gets kSignal[i], right wheel gets the same
// recording played backwards, kSignal[kSamples-1-i] (so its speed steps, stall
// and rest fall at other times), each in its own probe window.
#pragma once
#include <stdint.h>

#include "bench_result.h"
#include "bench_signal.hpp"

#if GLINT_BENCH_PIPELINE
#include <glint/wheel_channel.hpp>
#endif

namespace glint {
namespace bench {

// Event bit k of update()'s return value is counted in events[wheel][k]
// (bit order = GLINT_BENCH_EV_*, checked against glint::event below).
inline void count_events(glint_bench_result& r, uint8_t wheel, uint8_t ev) {
  for (uint8_t k = 0; k < GLINT_BENCH_EV_KINDS; ++k)
    if (ev & (1u << k)) ++r.events[wheel][k];
}

// One timed call. Board::materialize/retire are empty asm statements that pin
// the arguments before the rising edge and the result before the falling
// edge, so the compiler cannot move the sample fetch or the event counting
// into the window, nor the pipeline's work out of it. What stays inside is
// what a real caller pays too: argument set-up, the call, update(), the ret.
template <class Board, class Odometry, uint8_t W>
inline void step(glint_bench_result& r, uint16_t k) {
  uint8_t adc = Board::sample(k);
  bool driven = driven_at(k);
  Board::materialize(adc, driven);
  Board::probe_high();  // ---- window: cycles from here ...
  const uint8_t ev = Odometry::template update<W>(adc, driven);
  Board::retire(ev);
  Board::probe_low();   // ---- ... to here
  count_events(r, W, ev);
  ++r.calls;
}

template <class Board, class Odometry>
void run(glint_bench_result& r) {
  Odometry::initialize();
  for (uint16_t i = 0; i < kSamples; ++i) {
    step<Board, Odometry, 0>(r, i);
    step<Board, Odometry, 1>(r, static_cast<uint16_t>(kSamples - 1u - i));
  }
  Odometry::collect(r);
  r.samples = kSamples;
}

#if GLINT_BENCH_PIPELINE
static_assert(glint::event::kPeriod == 1u << GLINT_BENCH_EV_PERIOD &&
                  glint::event::kRejected == 1u << GLINT_BENCH_EV_REJECTED &&
                  glint::event::kStallStart == 1u << GLINT_BENCH_EV_STALL_START &&
                  glint::event::kStallEnd == 1u << GLINT_BENCH_EV_STALL_END,
              "event bit order");

// The two-wheel odometry as the robot firmware holds it: a static class (no
// object, no heap, no virtual) owning one channel per wheel in .bss. A
// template only so the static members can be defined in this header (C++14
// has no inline variables).
template <typename Channel = glint::WheelChannel<glint::PaperRobotConfig>>
class PipelineOdometryT {
 public:
  static void initialize() {
    // PaperRobotConfig holds its parameters at compile time (no RAM): the
    // argument only documents them and is ignored.
    left_.init(glint::default_params(glint::Mode::Wheel, 8));
    right_.init(glint::default_params(glint::Mode::Wheel, 8));
  }
  template <uint8_t W>
  static uint8_t update(uint8_t adc, bool driven) {
    return (W == 0 ? left_ : right_).update(adc, driven);
  }
  // The result read-out (what the firmware's status command will read too).
  // The baseline image has the same loop and stores (NullOdometry::collect
  // in bench_main.cpp), so only the accessors' code counts in the flash
  // difference; bench-avr.sh reports both sizes.
  static void __attribute__((noinline)) collect(glint_bench_result& r) {
    for (uint8_t w = 0; w < 2; ++w) {
      const Channel& c = w ? right_ : left_;
      r.distance[w] = c.distance();
      r.turns[w] = 0;  // turns() is a host-side derived count (64-bit division): not read on the MCU
      r.period_q4[w] = c.period_q4();
      r.period_avg_q4[w] = c.period_avg_q4();
      r.rejected_q4[w] = c.rejected_q4();
      r.stalled[w] = c.stalled() ? 1 : 0;
    }
  }

 private:
  static Channel left_, right_;
};
template <typename Channel>
Channel PipelineOdometryT<Channel>::left_;
template <typename Channel>
Channel PipelineOdometryT<Channel>::right_;
using PipelineOdometry = PipelineOdometryT<>;
#endif

}  // namespace bench
}  // namespace glint
