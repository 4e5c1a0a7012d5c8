// selftest_main.cpp - bench_selftest.elf: the core's AVR inline-assembly
// arithmetic (compiler.hpp) checked on the target, in simavr, against the
// compiler's own (libgcc) division. firmware/bench-avr.sh runs it and fails
// on any mismatch.
//
//   div_u32_q16(n, d)   n / d for n < d << 16 (Odometer::distance())
//   div_q8(n, d, q, r)  n / d and n % d for n >> 8 < d < 2^15 (first rate)
//   mul16_shr8(a, b)    (a * b) >> 8, truncated to 16 bits (boxcar mean, boxcar length)
//
// Operands: edge cases (largest n for d, d = 1, d = 2^16 - 1 / 2^15 - 1)
// and pseudo-random ones (xorshift32, fixed seed). The counts go into the
// shared result record (bench_result.h), read by the harness:
//   distance = {div_u32_q16 failures, cases}   turns = {div_q8 failures, cases}
//   rejected_q4 = {mul16_shr8 failures, cases}
#include <avr/interrupt.h>
#include <avr/sleep.h>
#include <stdint.h>

#include <glint/compiler.hpp>

#include "bench_result.h"

extern "C" {
glint_bench_result glint_bench_result_record;
}

namespace {
uint32_t g_state = 0x2545F491UL;
uint32_t next() {
  g_state ^= g_state << 13;
  g_state ^= g_state >> 17;
  g_state ^= g_state << 5;
  return g_state;
}
}  // namespace

int main() {
  glint_bench_result& r = glint_bench_result_record;
  const uint16_t kCases = 2000;
  for (uint16_t i = 0; i < kCases; ++i) {
    // div_u32_q16: any d >= 1, n < d << 16.
    uint16_t d = uint16_t(next() >> (next() & 15));
    if (i < 8) d = i < 4 ? uint16_t(1u + i) : uint16_t(0xFFFFu - (i - 4u));
    if (!d) d = 1;
    const uint32_t lim = uint32_t(d) << 16;
    const uint32_t n = i < 16 ? uint32_t(lim - 1u - (i & 7u)) : uint32_t(next() % lim);
    if (glint::div_u32_q16(n, d) != uint16_t(n / d)) ++r.distance[0];
    ++r.distance[1];
    // div_q8: n >> 8 < d < 2^15.
    uint16_t d8 = uint16_t(next() >> (next() & 15)) & 0x7FFFu;
    if (i < 4) d8 = uint16_t(i < 2 ? 1u + i : 0x7FFFu - (i - 2u));
    if (!d8) d8 = 1;
    const uint32_t lim8 = uint32_t(d8) << 8;
    const uint16_t n8 = uint16_t(i < 8 ? (lim8 > 0xFFFFu ? 0xFFFFu - i : lim8 - 1u - (i & 3u))
                                       : (next() % (lim8 > 0x10000UL ? 0x10000UL : lim8)));
    uint8_t q8;
    uint16_t r8;
    glint::div_q8(n8, d8, q8, r8);
    if (q8 != n8 / d8 || r8 != n8 % d8) ++r.turns[0];
    ++r.turns[1];
    // mul16_shr8: any a, b.
    const uint16_t a = uint16_t(next()), b = i < 4 ? uint16_t(0xFFFFu - i) : uint16_t(next());
    if (glint::mul16_shr8(a, b) != uint16_t((uint32_t(a) * b) >> 8)) ++r.rejected_q4[0];
    ++r.rejected_q4[1];
  }
  r.magic = GLINT_BENCH_MAGIC;
  cli();
  set_sleep_mode(SLEEP_MODE_IDLE);
  sleep_enable();
  for (;;) sleep_cpu();
}
