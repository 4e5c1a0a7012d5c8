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
#define GLINT_LIKELY(x) __builtin_expect(!!(x), 1)
#define GLINT_UNLIKELY(x) __builtin_expect(!!(x), 0)
#else
#define GLINT_ALWAYS_INLINE inline
#define GLINT_NOINLINE
#define GLINT_LIKELY(x) (x)
#define GLINT_UNLIKELY(x) (x)
#endif

#if defined(__AVR__)
// 8-bit target: `int` is 16 bits. core/ never relies on int being 32 bits;
// every intermediate that can exceed 16 bits is typed explicitly (see fixed.hpp).
#define GLINT_TARGET_AVR 1
#else
#define GLINT_TARGET_AVR 0
#endif

namespace glint {
// Both compilers support static_assert with a message (C++11).
static_assert(sizeof(uint8_t) == 1 && sizeof(uint16_t) == 2 && sizeof(uint32_t) == 4,
              "glint needs exact-width integer types");
}  // namespace glint
