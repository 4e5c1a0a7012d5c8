// host_reference.cpp - the expected result of the AVR bench: the same loop
// (bench_run.hpp), the same signal and parameters, the same core header, but
// compiled natively with g++ (C++17). firmware/bench-avr.sh builds and runs
// it and requires the image's record, read out of simavr, to print the same
// line. A pipeline that is broken on AVR (16-bit int, promotions, PROGMEM)
// or that the compiler optimised away cannot pass.
#define GLINT_BENCH_PIPELINE 1
#include "bench_run.hpp"

#include <cstdio>

namespace {
struct HostBoard {
  static uint8_t sample(uint16_t k) { return glint::bench::kSignal[k]; }
  static void probe_high() {}
  static void probe_low() {}
  static void materialize(uint8_t&, bool&) {}
  static void retire(uint8_t) {}
};
}  // namespace

int main() {
  glint_bench_result r{};
  glint::bench::run<HostBoard, glint::bench::PipelineOdometry>(r);
  r.magic = GLINT_BENCH_MAGIC;
  std::fprintf(stderr, "host: sizeof(glint::WheelChannel<glint::PaperRobotConfig>) = %zu B\n",
               sizeof(glint::WheelChannel<glint::PaperRobotConfig>));
  glint_bench_result_print(stdout, &r);
  return 0;
}
