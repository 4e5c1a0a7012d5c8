// glint/fixed.hpp — small integer helpers shared by the pipeline.
//
// Every product or sum in core/ that can exceed its operands' width is cast
// to the wider type explicitly where it is formed (on AVR `int` is 16 bits,
// on the host 32), with the bound stated beside it.
#pragma once

#include "compiler.hpp"

namespace glint {

template <typename T> GLINT_ALWAYS_INLINE T min_of(T a, T b) { return b < a ? b : a; }
template <typename T> GLINT_ALWAYS_INLINE T max_of(T a, T b) { return a < b ? b : a; }

/// |a - b| for unsigned values, without wrap-around.
template <typename T> GLINT_ALWAYS_INLINE T abs_diff(T a, T b) { return a < b ? T(b - a) : T(a - b); }

/// 4-bit fraction num/den for 0 <= num < den (both < 2^15): returns floor(16*num/den),
/// 0..15, by restoring division — four shift/compare steps, no divide instruction.
GLINT_ALWAYS_INLINE uint8_t frac4(uint16_t num, uint16_t den) {
  uint8_t q = 0;
  for (uint8_t i = 0; i < 4; ++i) {
    num = uint16_t(num << 1);
    q = uint8_t(q << 1);
    if (num >= den) {
      num = uint16_t(num - den);
      q = uint8_t(q | 1u);
    }
  }
  return q;
}

/// Zero `n` bytes at `p` (state structs are plain integers and arrays:
/// all-zero bytes are their zero value). Freestanding: no <string.h>.
inline void zero_bytes(void* p, uint8_t n) {
  uint8_t* b = static_cast<uint8_t*>(p);
  while (n--) *b++ = 0;
}

}  // namespace glint
