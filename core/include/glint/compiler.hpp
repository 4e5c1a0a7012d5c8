// glint/compiler.hpp — the one place for compiler and target differences.
//
// core/ is built by host g++ (C++17) and by avr-g++ 5.4 (-std=c++14 -Os).
// Everything target-specific that core/ needs is spelled here, so no other
// header carries an #ifdef for the compiler or the MCU.
#pragma once

#include <stdint.h>

#if defined(__GNUC__)
#define GLINT_ALWAYS_INLINE inline __attribute__((always_inline))
#define GLINT_NOINLINE __attribute__((noinline))
#define GLINT_UNLIKELY(x) __builtin_expect(!!(x), 0)
#else
#define GLINT_ALWAYS_INLINE inline
#define GLINT_NOINLINE
#define GLINT_UNLIKELY(x) (x)
#endif

#if defined(__AVR__)
// 8-bit target: `int` is 16 bits. core/ never relies on int being 32 bits;
// every intermediate that can exceed 16 bits is cast explicitly where it is formed.
#define GLINT_TARGET_AVR 1
#else
#define GLINT_TARGET_AVR 0
#endif

namespace glint {

/// (a * b) >> 8, truncated to 16 bits: the middle bytes of the 32-bit
/// product. Exact for every a, b (the bits above 2^24 are dropped, as the
/// uint16_t cast drops them on the host). avr-gcc 5.4 calls a 16x16->32
/// library routine for this; the AVR version is four MULs inline.
#if GLINT_TARGET_AVR
GLINT_ALWAYS_INLINE uint16_t mul16_shr8(uint16_t a, uint16_t b) {
  uint16_t r;
  __asm__(
      "mul %A1, %A2\n\t"
      "mov %A0, r1\n\t"
      "clr %B0\n\t"
      "mul %B1, %A2\n\t"
      "add %A0, r0\n\t"
      "adc %B0, r1\n\t"
      "mul %A1, %B2\n\t"
      "add %A0, r0\n\t"
      "adc %B0, r1\n\t"
      "mul %B1, %B2\n\t"
      "add %B0, r0\n\t"
      "clr r1"
      : "=&r"(r)
      : "r"(a), "r"(b)
      : "r0");
  return r;
}
#else
inline uint16_t mul16_shr8(uint16_t a, uint16_t b) { return uint16_t((uint32_t(a) * b) >> 8); }
#endif

/// x >> 1. On AVR one LSR/ROR pair that the compiler cannot merge into a
/// shift loop (avr-gcc -Os loops for shifts by 3 or more: 5 cycles a bit).
#if GLINT_TARGET_AVR
GLINT_ALWAYS_INLINE uint16_t shr1_u16(uint16_t x) {
  __asm__("lsr %B0\n\tror %A0" : "+r"(x));
  return x;
}
#else
inline uint16_t shr1_u16(uint16_t x) { return uint16_t(x >> 1); }
#endif

/// x << 1 and (signed, arithmetic) x >> 1, likewise.
#if GLINT_TARGET_AVR
GLINT_ALWAYS_INLINE uint16_t shl1_u16(uint16_t x) {
  __asm__("lsl %A0\n\trol %B0" : "+r"(x));
  return x;
}
GLINT_ALWAYS_INLINE int16_t sar1_i16(int16_t x) {
  __asm__("asr %B0\n\tror %A0" : "+r"(x));
  return x;
}
#else
inline uint16_t shl1_u16(uint16_t x) { return uint16_t(x << 1); }
inline int16_t sar1_i16(int16_t x) { return int16_t(x >> 1); }  // arithmetic (g++, avr-g++)
#endif

/// q = n / d, r = n % d when the quotient fits 8 bits: n >> 8 < d < 2^15.
/// The AVR version is an 8-step restoring division (the quotient bits shift
/// into the low byte as it shifts out), ~87 cycles; both are exact.
#if GLINT_TARGET_AVR
// One restoring step: shift the next dividend bit into rem, subtract d if
// it fits and set the quotient bit (lo collects the quotient as the dividend
// shifts out). Local label 2 is reused by both steps of the loop body.
#define GLINT_DIV_STEP                   \
  "lsl %[lo]\n\t"                        \
  "rol %A[rem]\n\t"                      \
  "rol %B[rem]\n\t"                      \
  "cp %A[rem], %A[d]\n\t"                \
  "cpc %B[rem], %B[d]\n\t"               \
  "brlo 2f\n\t"                          \
  "sub %A[rem], %A[d]\n\t"               \
  "sbc %B[rem], %B[d]\n\t"               \
  "inc %[lo]\n"                           \
  "2:\n\t"
// Eight steps as four loop passes of two (20 words, ~87 cycles; unrolled
// it was 72 words and ~75 cycles, fully rolled 11 words but ~100 cycles,
// which took the first rate's sample over the 480-cycle budget).
GLINT_ALWAYS_INLINE void div_q8(uint16_t n, uint16_t d, uint8_t& q, uint16_t& r) {
  uint8_t lo = uint8_t(n), cnt = 4;
  uint16_t rem = uint16_t(n >> 8);
  __asm__(
      "1:\n\t"
      GLINT_DIV_STEP GLINT_DIV_STEP
      "dec %[cnt]\n\t"
      "brne 1b"
      : [lo] "+r"(lo), [rem] "+r"(rem), [cnt] "+d"(cnt)
      : [d] "r"(d));
  q = lo;
  r = rem;
}
#undef GLINT_DIV_STEP
#else
inline void div_q8(uint16_t n, uint16_t d, uint8_t& q, uint16_t& r) {
  q = uint8_t(n / d);
  r = uint16_t(n % d);
}
#endif

/// n / d when the quotient fits 16 bits (n < d << 16, d >= 1): exact. The
/// AVR version is a 16-step restoring division (the quotient bits shift into
/// the low word as the dividend shifts out): 13 words and ~190 cycles,
/// against libgcc's 32/32 __udivmodsi4 (34 words, ~600 cycles).
#if GLINT_TARGET_AVR
inline uint16_t div_u32_q16(uint32_t n, uint16_t d) {
  uint16_t lo = uint16_t(n), rem = uint16_t(n >> 16);
  uint8_t cnt = 16;
  __asm__(
      "1:\n\t"
      "lsl %A[lo]\n\t"
      "rol %B[lo]\n\t"
      "rol %A[rem]\n\t"
      "rol %B[rem]\n\t"
      "brcs 2f\n\t"  // rem reached 2^16 > d: subtract
      "cp %A[rem], %A[d]\n\t"
      "cpc %B[rem], %B[d]\n\t"
      "brlo 3f\n"
      "2:\n\t"
      "sub %A[rem], %A[d]\n\t"
      "sbc %B[rem], %B[d]\n\t"
      "inc %A[lo]\n"
      "3:\n\t"
      "dec %[cnt]\n\t"
      "brne 1b"
      : [lo] "+r"(lo), [rem] "+r"(rem), [cnt] "+d"(cnt)
      : [d] "r"(d));
  return lo;
}
#else
inline uint16_t div_u32_q16(uint32_t n, uint16_t d) { return uint16_t(n / d); }
#endif

/// Constant tables: in flash on AVR (read with LPM; .data would copy them
/// into RAM at start-up), plain const arrays on the host.
///   GLINT_FLASH_TABLE static constexpr uint8_t kTab[N] = {...};  v = flash_u8(&kTab[i]);
#if GLINT_TARGET_AVR
#define GLINT_FLASH_TABLE __attribute__((progmem))
GLINT_ALWAYS_INLINE uint8_t flash_u8(const uint8_t* p) {
  uint8_t v;
  __asm__("lpm %0, Z" : "=r"(v) : "z"(p));
  return v;
}
#else
#define GLINT_FLASH_TABLE
inline uint8_t flash_u8(const uint8_t* p) { return *p; }
#endif

// Both compilers support static_assert with a message (C++11).
static_assert(sizeof(uint8_t) == 1 && sizeof(uint16_t) == 2 && sizeof(uint32_t) == 4,
              "glint needs exact-width integer types");
}  // namespace glint
