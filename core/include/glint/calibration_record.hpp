// glint/calibration_record.hpp — every motor correction in one versioned,
// CRC-checked record with a defined byte layout, ready for EEPROM.
//
// Byte layout (little-endian, kSize = 56 bytes, version 2):
//   off size field
//    0   1   magic 0x67 ('g')
//    1   1   version (2)
//    2   1   flags (bit 0: calibrated — written by a finished calibration)
//    3   1   speed count (kSpeeds = 10)
//    4  40   duty per speed and wheel, uint16 each, speed-major:
//            [s][0] left, [s][1] right at offset 4 + 4 s + 2 w.
//            Unit: duty_q8 = PWM compare counts x 256 (8-bit timer PWM:
//            0..65535 <-> 0..255.996 counts; the firmware writes duty_q8 >> 8).
//   44   1   manual correction left, int8, samples per turn (added to the
//            wheel's target period; paper §4.1 "manual correction coefficient")
//   45   1   manual correction right, int8
//   46   8   rotation switch-off times, uint16 each, [2 w + f] at offset
//            46 + 2 (2 w + f) (w: 0 left, 1 right; f: 1 = that wheel turns
//            forward). Unit: 1/16 control tick of the motion controller
//            (it ticks once per pair of samples, 1190.476 Hz: 1/19048 s;
//            MotionConfig's TickHz = 1190), 0 = not learned. The time after the command at
//            which an in-place rotation on the wheels alone (90° at the
//            rotation duty) switches that wheel off, as the calibration's
//            closing rotations learned it (MotionController::rot_time_q4).
//   54   2   CRC-16/CCITT-FALSE (poly 0x1021, init 0xFFFF) of bytes 0..53
// A record whose magic, version, speed count or CRC is wrong is never used:
// decode() fills the defaults instead and says so (the flag kDefaulted).
// Version 1 (48 bytes: bytes 0..45 as above with version 1, its CRC of
// bytes 0..45 at 46) is still read: the duties and manual corrections,
// no rotation times (a robot calibrated by the firmware before them keeps
// its calibration; its rotations start on the wheels' phase). encode()
// writes version 2 only.
#pragma once

#include <stdint.h>

namespace glint {

/// The 10 calibrated speeds (paper §4): target periods P = 90 ... 160
/// samples per wheel turn, evenly spaced (90 + 70 i / 9, rounded). At
/// 1190.476 Hz and a 36.128 mm perimeter: 478 ... 269 mm/s.
struct SpeedTable {
  static constexpr uint8_t kSpeeds = 10;
  static uint8_t target_period(uint8_t speed) {
    return uint8_t(90u + (uint16_t(70u) * speed + 4u) / 9u);  // 90, 98, 106, 113, 121, 129, 137, 144, 152, 160
  }
};

/// CRC-16/CCITT-FALSE, bitwise (no table: 256 B of flash saved; the record is
/// checked once at start-up). Check value: "123456789" -> 0x29B1.
inline uint16_t crc16_ccitt(const uint8_t* p, uint8_t n, uint16_t crc = 0xFFFFu) {
  while (n--) {
    crc = uint16_t(crc ^ uint16_t(uint16_t(*p++) << 8));
    for (uint8_t i = 0; i < 8; ++i)
      crc = (crc & 0x8000u) ? uint16_t(uint16_t(crc << 1) ^ 0x1021u) : uint16_t(crc << 1);
  }
  return crc;
}

struct CalibrationRecord {
  static constexpr uint8_t kMagic = 0x67;
  static constexpr uint8_t kVersion = 2;
  static constexpr uint8_t kSpeeds = SpeedTable::kSpeeds;
  static constexpr uint8_t kSize = 56;
  static constexpr uint8_t kSizeV1 = 48;  ///< a version-1 record's bytes (decode() still reads it)
  static constexpr uint8_t kRotTimes = 4; ///< rotation switch-off times, [2 wheel + forward]
  enum Flags : uint8_t {
    kCalibrated = 1,  ///< stored by a finished calibration (else: defaults or partial)
    kDefaulted = 2,   ///< RAM only, never stored: decode() rejected the bytes and used defaults
  };

  uint8_t flags;
  uint16_t duty_q8[kSpeeds][2];  ///< duty per speed and wheel, PWM counts x 256
  int8_t manual[2];              ///< manual correction per wheel, samples per turn
  /// Learned switch-off time of an in-place rotation per wheel and
  /// direction, [2 w + forward], 1/16 control tick (at most 3 s: the
  /// controller clamps at 3 x 16 x TickHz = 57120); 0 = not learned.
  uint16_t rot_t_q4[kRotTimes];

  /// Defaults: the nominal feed-forward duty for each speed on both wheels
  /// (duty = k / P: a DC motor's speed is nearly proportional to its mean
  /// voltage above the friction offset; `k_q8` = duty_q8 x P at the nominal
  /// motor, `offset_q8` = the friction offset in duty_q8), no manual correction.
  void set_defaults(uint32_t k_q8, uint16_t offset_q8) {
    flags = 0;
    for (uint8_t s = 0; s < kSpeeds; ++s) {
      const uint32_t d = k_q8 / SpeedTable::target_period(s) + offset_q8;  // < 2^16: clamped below
      duty_q8[s][0] = duty_q8[s][1] = d > 0xFFFFu ? uint16_t(0xFFFFu) : uint16_t(d);
    }
    manual[0] = manual[1] = 0;
    for (uint8_t i = 0; i < kRotTimes; ++i) rot_t_q4[i] = 0;
  }

  /// Serialise into kSize bytes (the layout above).
  void encode(uint8_t* out) const {
    out[0] = kMagic;
    out[1] = kVersion;
    out[2] = uint8_t(flags & kCalibrated);
    out[3] = kSpeeds;
    uint8_t* p = out + 4;
    for (uint8_t s = 0; s < kSpeeds; ++s)
      for (uint8_t w = 0; w < 2; ++w) p = put16(p, duty_q8[s][w]);
    *p++ = uint8_t(manual[0]);
    *p++ = uint8_t(manual[1]);
    for (uint8_t i = 0; i < kRotTimes; ++i) p = put16(p, rot_t_q4[i]);
    put16(p, crc16_ccitt(out, kSize - 2));
  }

  /// Parse a record from kSize bytes (always that many: the EEPROM's
  /// record area): version 2, or a version-1 record in its first kSizeV1
  /// bytes (the rest is then not used; a damaged version byte makes the
  /// CRC's place bytes 54..55). On any mismatch
  /// (magic, version, speed count, CRC) the record becomes the defaults
  /// with kDefaulted set, and false is returned: a damaged EEPROM never
  /// drives the motors.
  bool decode(const uint8_t* in, uint32_t k_q8, uint16_t offset_q8) {
    const uint8_t n = in[1] == 1 ? kSizeV1 : kSize;  // the CRC's place follows the version
    if (in[0] != kMagic || (in[1] != kVersion && in[1] != 1) || in[3] != kSpeeds || (in[2] & ~kCalibrated) ||
        crc16_ccitt(in, uint8_t(n - 2)) != get16(in + n - 2)) {
      set_defaults(k_q8, offset_q8);
      flags = kDefaulted;
      return false;
    }
    flags = in[2];
    const uint8_t* p = in + 4;
    for (uint8_t s = 0; s < kSpeeds; ++s)
      for (uint8_t w = 0; w < 2; ++w, p += 2) duty_q8[s][w] = get16(p);
    manual[0] = int8_t(p[0]);
    manual[1] = int8_t(p[1]);
    p += 2;
    for (uint8_t i = 0; i < kRotTimes; ++i, p += 2) rot_t_q4[i] = n == kSize ? get16(p) : uint16_t(0);
    return true;
  }

 private:
  /// A uint16 little-endian at p; put16 returns the byte after it.
  static uint8_t* put16(uint8_t* p, uint16_t v) {
    p[0] = uint8_t(v);
    p[1] = uint8_t(v >> 8);
    return p + 2;
  }
  static uint16_t get16(const uint8_t* p) { return uint16_t(p[0] | uint16_t(p[1]) << 8); }
};

}  // namespace glint
