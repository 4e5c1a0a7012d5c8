// tests/support/record_v1.hpp — a calibration record in the version-1
// layout (48 bytes: bytes 0..45 as version 2 has them, version 1, the CRC of
// bytes 0..45 at 46; no rotation times), as the firmware stored it before
// the rotation times: what CalibrationRecord::decode() must still read.
#pragma once

#include <stdint.h>

#include "glint/calibration_record.hpp"

namespace glint_test {

/// `out` holds CalibrationRecord::kSize bytes; bytes 48.. are left as they are.
inline void encode_record_v1(const glint::CalibrationRecord& r, uint8_t* out) {
  uint8_t v2[glint::CalibrationRecord::kSize];
  r.encode(v2);
  for (int i = 0; i < 46; ++i) out[i] = v2[i];
  out[1] = 1;
  const uint16_t crc = glint::crc16_ccitt(out, 46);
  out[46] = uint8_t(crc);
  out[47] = uint8_t(crc >> 8);
}

}  // namespace glint_test
