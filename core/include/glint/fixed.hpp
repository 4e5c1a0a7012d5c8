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

/// x >> N for uint16_t, unrolled (2 cycles a bit on AVR).
template <uint8_t N> struct ShrU16 {
  static GLINT_ALWAYS_INLINE uint16_t of(uint16_t x) { return ShrU16<N - 1>::of(shr1_u16(x)); }
};
template <> struct ShrU16<0> {
  static GLINT_ALWAYS_INLINE uint16_t of(uint16_t x) { return x; }
};
template <uint8_t N> GLINT_ALWAYS_INLINE uint16_t shr_u16(uint16_t x) { return ShrU16<N>::of(x); }

/// x << N (uint16_t) and x >> N (int16_t, arithmetic), unrolled likewise.
template <uint8_t N> struct ShlU16 {
  static GLINT_ALWAYS_INLINE uint16_t of(uint16_t x) { return ShlU16<N - 1>::of(shl1_u16(x)); }
};
template <> struct ShlU16<0> {
  static GLINT_ALWAYS_INLINE uint16_t of(uint16_t x) { return x; }
};
template <uint8_t N> GLINT_ALWAYS_INLINE uint16_t shl_u16(uint16_t x) { return ShlU16<N>::of(x); }
template <uint8_t N> struct SarI16 {
  static GLINT_ALWAYS_INLINE int16_t of(int16_t x) { return SarI16<N - 1>::of(sar1_i16(x)); }
};
template <> struct SarI16<0> {
  static GLINT_ALWAYS_INLINE int16_t of(int16_t x) { return x; }
};
template <uint8_t N> GLINT_ALWAYS_INLINE int16_t sar_i16(int16_t x) { return SarI16<N>::of(x); }

/// |a - b| for unsigned values, without wrap-around.
template <typename T> GLINT_ALWAYS_INLINE T abs_diff(T a, T b) { return a < b ? T(b - a) : T(a - b); }

/// 4-bit fraction num/den for 0 <= num < den (both < 2^15): returns floor(16*num/den),
/// 0..15, by restoring division — four shift/compare steps, no divide instruction.
GLINT_ALWAYS_INLINE uint8_t frac4(uint16_t num, uint16_t den) {
  uint8_t q = 0;
  // Unrolled (four steps).
  num = shl1_u16(num);
  if (num >= den) { num = uint16_t(num - den); q = 8; }
  num = shl1_u16(num);
  if (num >= den) { num = uint16_t(num - den); q = uint8_t(q | 4u); }
  num = shl1_u16(num);
  if (num >= den) { num = uint16_t(num - den); q = uint8_t(q | 2u); }
  num = shl1_u16(num);
  if (num >= den) q = uint8_t(q | 1u);
  return q;
}

/// Zero `n` bytes at `p` (state structs are plain integers and arrays:
/// all-zero bytes are their zero value). Freestanding: no <string.h>.
inline void zero_bytes(void* p, uint8_t n) {
  uint8_t* b = static_cast<uint8_t*>(p);
  while (n--) *b++ = 0;
}

}  // namespace glint
