// glint/sim/exact_floor.hpp — std::floor without the libm call (x86-64's
// baseline SSE2 has no rounding instruction, so std::floor is a call).
// Exactly std::floor for every double: truncation through int64 below 2^52,
// where the sign of zero and integral values are kept; larger magnitudes,
// infinities and NaN are already integral (or NaN) and go to std::floor.
#pragma once

#include <cmath>
#include <cstdint>

namespace glint {
namespace sim {

inline double exact_floor(double x) {
  if (!(std::fabs(x) < 4503599627370496.0)) return std::floor(x);  // |x| >= 2^52, inf, NaN
  const double t = double(int64_t(x));                             // toward zero
  if (t == x) return x;                                            // integral (keeps -0.0)
  return t > x ? t - 1.0 : t;
}

}  // namespace sim
}  // namespace glint
