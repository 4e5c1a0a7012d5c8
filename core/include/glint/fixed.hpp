// glint/fixed.hpp — fixed-point helpers: wide intermediates and saturation.
//
// In the style of modm's WideType: every product or sum that can exceed its
// operands' width is computed in `Wide<T>::type`, which is named, not implied
// by C's integer promotions (on AVR `int` is 16 bits, on the host 32).
#pragma once

#include "compiler.hpp"

namespace glint {

template <typename T> struct Wide;
template <> struct Wide<uint8_t> { typedef uint16_t type; };
template <> struct Wide<int8_t> { typedef int16_t type; };
template <> struct Wide<uint16_t> { typedef uint32_t type; };
template <> struct Wide<int16_t> { typedef int32_t type; };
template <typename T> using wide_t = typename Wide<T>::type;

template <typename T> GLINT_ALWAYS_INLINE T min_of(T a, T b) { return b < a ? b : a; }
template <typename T> GLINT_ALWAYS_INLINE T max_of(T a, T b) { return a < b ? b : a; }
template <typename T> GLINT_ALWAYS_INLINE T clamp_to(T v, T lo, T hi) {
  return v < lo ? lo : (hi < v ? hi : v);
}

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
