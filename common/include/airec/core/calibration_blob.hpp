// The calibration blob: the versioned, CRC-checked binary the leader firmware loads at boot. It carries
// everything the leader controller is configured from: the arm (ArmModel<float>), gravity, the identified
// gravity parameters, the neutral posture, the SHC settings and, per joint, its servo (ID, model, angle map,
// Current Limit). The host writes it (host/src/calibration_blob_io: from a URDF today, from the calibration
// tool later); the MCU decodes it and refuses anything it cannot run on safely. Format and rules:
// docs/calibration.md.
//
// Byte layout, not struct layout: every field is written at an explicit offset, little-endian, floats as
// IEEE-754 binary32 bit patterns, so neither padding nor the host's endianness can change a blob. The
// encoding is canonical (reserved bytes zero, flags 0 or 1, names NUL-padded): an accepted blob re-encodes to
// the very same bytes, which the fuzz target checks.
//
// No heap, no exceptions, fixed sizes: the same code runs on the host and on the Cortex-M4F.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <numbers>
#include <span>

#include "airec/core/actuator.hpp"
#include "airec/core/arm_model.hpp"
#include "airec/core/gravity_model.hpp"
#include "airec/core/leader_core.hpp"
#include "airec/core/soft_homing.hpp"

namespace airec::core {

// "AICB": AIrec Calibration Blob.
inline constexpr std::array<std::uint8_t, 4> kCalibrationBlobMagic = {0x41, 0x49, 0x43, 0x42};
// Bumped on any change of layout or meaning; a decoder accepts only the versions it knows.
inline constexpr std::uint16_t kCalibrationBlobVersion = 1;

// Offsets in bytes from the start of the blob (header and arm section) or of one joint record.
namespace blob_layout {
// Header: not covered by the CRC, each field checked on its own.
inline constexpr std::size_t kMagic = 0;           // 4 bytes, kCalibrationBlobMagic
inline constexpr std::size_t kVersion = 4;         // u16
inline constexpr std::size_t kHeaderReserved = 6;  // u16, 0
inline constexpr std::size_t kTotalSize = 8;       // u32, bytes of the whole blob, header included
inline constexpr std::size_t kCrc = 12;            // u32, CRC-32/ISO-HDLC of bytes [kHeaderBytes, total size)
inline constexpr std::size_t kHeaderBytes = 16;
// Arm section.
inline constexpr std::size_t kCreatedSerial = 16;       // u64, written by the host, opaque to the MCU
inline constexpr std::size_t kJointCount = 24;          // u8, 1..kMaxJoints
inline constexpr std::size_t kGravityFeedforward = 25;  // u8, 0 or 1
inline constexpr std::size_t kArmReserved = 26;         // u16, 0
inline constexpr std::size_t kGravity = 28;             // 3 x f32, m/s^2, in the arm's base frame
inline constexpr std::size_t kLimitShiftAlpha = 40;     // f32, SHC alpha, 0..1
inline constexpr std::size_t kArmName = 44;             // char[32], NUL-padded
inline constexpr std::size_t kFirstJoint = 76;          // joint records follow, joint_count of them
// One joint record: the joint, its link, its gravity parameters, its neutral angle, SHC and its servo.
inline constexpr std::size_t kJointName = 0;             // char[32]
inline constexpr std::size_t kChildLink = 32;            // char[32]
inline constexpr std::size_t kOriginXyz = 64;            // 3 x f32, m, in the previous link's frame
inline constexpr std::size_t kOriginRotation = 76;       // 9 x f32, row-major rotation matrix
inline constexpr std::size_t kAxis = 112;                // 3 x f32, unit, in the joint frame
inline constexpr std::size_t kLower = 124;               // f32, rad
inline constexpr std::size_t kUpper = 128;               // f32, rad
inline constexpr std::size_t kMaxVelocity = 132;         // f32, rad/s
inline constexpr std::size_t kMaxEffort = 136;           // f32, N.m
inline constexpr std::size_t kLinkMass = 140;            // f32, kg (nominal, from the URDF)
inline constexpr std::size_t kLinkCom = 144;             // 3 x f32, m, in the joint frame
inline constexpr std::size_t kGravityMass = 156;         // f32, kg (the gravity model's parameter)
inline constexpr std::size_t kGravityFirstMoment = 160;  // 3 x f32, kg.m, m*c in the link frame
inline constexpr std::size_t kNeutral = 172;             // f32, rad
inline constexpr std::size_t kShcKp = 176;               // f32, N.m/rad
inline constexpr std::size_t kShcKd = 180;               // f32, N.m.s/rad
inline constexpr std::size_t kShcLimit = 184;            // f32, N.m (L)
inline constexpr std::size_t kShcEnabled = 188;          // u8, 0 or 1
inline constexpr std::size_t kServoId = 189;             // u8, Dynamixel ID 0..252
inline constexpr std::size_t kServoModel = 190;          // u16, Model Number register
inline constexpr std::size_t kServoZeroTicks = 192;      // i32, ticks at angle 0
inline constexpr std::size_t kServoDirection = 196;      // i8, +1 or -1
inline constexpr std::size_t kJointReserved = 197;       // u8, 0
inline constexpr std::size_t kServoCurrentLimit = 198;   // u16, Current Limit register, LSB
inline constexpr std::size_t kJointBytes = 200;
}  // namespace blob_layout

constexpr std::size_t calibration_blob_size_bytes(int joint_count) {
  return blob_layout::kFirstJoint + blob_layout::kJointBytes * static_cast<std::size_t>(joint_count);
}
inline constexpr std::size_t kCalibrationBlobMaxBytes = calibration_blob_size_bytes(kMaxJoints);

// What a blob may hold beyond what the core itself refuses: a value outside these is not a real leader arm
// but corrupted or mis-generated data, and bounding it keeps every derived quantity (tau_g, its bound, the
// SHC ramps) finite in float. Generous against AIREC-Basic (links < 0.1 m and 0.2 kg, XM servos), 2026-12-12.
inline constexpr float kBlobMaxLength_m = 10.0f;  // |origin|, |centre of mass| per component
inline constexpr float kBlobMaxLinkMass_kg = 100.0f;
inline constexpr float kBlobMaxFirstMoment_kg_m = 1000.0f;  // max mass x max length
inline constexpr float kBlobMaxGravity_m_s2 = 100.0f;       // per component (Earth is 9.81)
inline constexpr float kBlobMaxJointAngle_rad = 4.0f * std::numbers::pi_v<float>;  // two turns each way
inline constexpr float kBlobMaxVelocity_rad_s = 100.0f;
inline constexpr float kBlobMaxEffort_Nm = 1000.0f;
inline constexpr float kBlobMaxKp_Nm_per_rad = 1000.0f;
inline constexpr float kBlobMaxKd_Nm_s_per_rad = 100.0f;
// L: shc_limit_allowed (soft_homing.hpp), the same function the host link's LimitsUpdate passes through.
// Axis norm and rotation orthonormality: float rounding of a double URDF is ~1e-7; 1e-3 is not a rotation.
inline constexpr float kBlobUnitTolerance = 1.0e-3f;
inline constexpr std::uint8_t kBlobMaxServoId = 252;  // Dynamixel: 253 and 255 collide with the header
// Dynamixel extended position mode spans -256..256 turns of 4096 ticks.
inline constexpr std::int32_t kBlobMaxZeroTicks = 1'048'575;

// Why a blob was refused. The numbers are wire values (the boot fault's detail, carried to the host): append,
// never renumber.
enum class BlobStatus : std::uint8_t {
  kOk = 0,
  kTooShort = 1,               // fewer bytes than a header
  kBadMagic = 2,               // not a calibration blob
  kUnsupportedVersion = 3,     // a format version this decoder does not know
  kSizeMismatch = 4,           // header size != bytes given, or != the size its joint count implies
  kCrcMismatch = 5,            // the payload is not what was written
  kJointCountOutOfRange = 6,   // not 1..kMaxJoints
  kNotFinite = 7,              // a NaN or infinite value
  kLimitsInverted = 8,         // a joint's lower limit above its upper
  kNeutralOutsideLimits = 9,   // the neutral posture outside a joint's limits
  kShcParametersInvalid = 10,  // alpha outside 0..1, negative gains, L not in [min, stall torque]
  kBadAxis = 11,               // joint axis zero or not unit
  kBadRotation = 12,           // joint origin rotation not a proper rotation
  kBadMass = 13,               // a negative mass (link or gravity parameter)
  kValueOutOfRange = 14,       // beyond the kBlobMax* bounds above
  kUnknownServoModel = 15,     // a Model Number without an ActuatorSpec
  kBadServo = 16,              // ID, direction, zero ticks or Current Limit invalid, or a duplicate ID
  kBadName = 17,               // a name not printable ASCII, unterminated or not NUL-padded
  kNotCanonical = 18,          // a reserved byte not 0 or a flag not 0/1
  kJointCountMismatch = 19,    // (encode) SHC or gravity parameter count != the arm's joint count
  kBufferTooSmall = 20,        // (encode) the output span cannot hold the blob
};

constexpr const char* to_string(BlobStatus s) {
  switch (s) {
    case BlobStatus::kOk:
      return "ok";
    case BlobStatus::kTooShort:
      return "blob shorter than its header";
    case BlobStatus::kBadMagic:
      return "not a calibration blob (bad magic)";
    case BlobStatus::kUnsupportedVersion:
      return "unsupported calibration blob version";
    case BlobStatus::kSizeMismatch:
      return "blob size does not match its header or joint count";
    case BlobStatus::kCrcMismatch:
      return "CRC mismatch (blob corrupted)";
    case BlobStatus::kJointCountOutOfRange:
      return "joint count out of range";
    case BlobStatus::kNotFinite:
      return "a value is not finite";
    case BlobStatus::kLimitsInverted:
      return "joint limits inverted";
    case BlobStatus::kNeutralOutsideLimits:
      return "neutral posture outside the joint limits";
    case BlobStatus::kShcParametersInvalid:
      return "SHC parameters invalid";
    case BlobStatus::kBadAxis:
      return "joint axis zero or not unit";
    case BlobStatus::kBadRotation:
      return "joint origin rotation is not a rotation";
    case BlobStatus::kBadMass:
      return "negative mass";
    case BlobStatus::kValueOutOfRange:
      return "value outside the plausible range";
    case BlobStatus::kUnknownServoModel:
      return "unknown servo model number";
    case BlobStatus::kBadServo:
      return "servo ID, direction, zero position or current limit invalid";
    case BlobStatus::kBadName:
      return "name not printable, unterminated or not NUL-padded";
    case BlobStatus::kNotCanonical:
      return "reserved byte not zero or flag not 0/1";
    case BlobStatus::kJointCountMismatch:
      return "SHC or gravity parameter count differs from the joint count";
    case BlobStatus::kBufferTooSmall:
      return "output buffer too small for the blob";
  }
  return "unknown";
}

// The servo driving one joint.
struct ServoCalibration {
  std::uint8_t id = 1;
  std::uint16_t model_number = kXm430W350.model_number;
  ServoAngleMap angle_map{};  // ticks_per_rev is the model's, not stored
  std::uint16_t current_limit_lsb = static_cast<std::uint16_t>(kXm430W350.current_limit_lsb);
};

// What a blob holds, decoded. Entries at and above arm.joint_count are unused. shc.control_period_s and
// min_ramp_time_s are not in the blob (the firmware's loop owns them); decoding leaves their defaults.
struct CalibrationData {
  std::uint64_t created_serial = 0;  // host-side creation time or serial; the MCU only reports it
  ArmModel<float> arm{};
  GravityParameters<float> gravity{};  // identified (or, until the calibration tool runs, nominal) parameters
  ShcConfig<float> shc{};              // per joint Kp, Kd, L, enabled; neutral posture; alpha; feed-forward
  std::array<ServoCalibration, kMaxJoints> servos{};
};

struct BlobEncodeResult {
  BlobStatus status = BlobStatus::kOk;
  std::size_t size_bytes = 0;
  bool ok() const { return status == BlobStatus::kOk; }
};

// CRC-32/ISO-HDLC (the zlib/PNG/Ethernet CRC): polynomial 0x04C11DB7 reflected, initial value and final XOR
// 0xFFFFFFFF; check value of "123456789" = 0xCBF43926.
std::uint32_t crc32_iso_hdlc(std::span<const std::uint8_t> bytes);

// Every rule a blob's content must satisfy (the same for encode and decode, so the host never writes a blob
// the MCU refuses). offending_joint, if given, is the first joint at fault (-1: the arm as a whole).
BlobStatus check_calibration_data(const CalibrationData& data, int* offending_joint = nullptr);

// Writes the blob into out (at most kCalibrationBlobMaxBytes). Refuses data that check_calibration_data
// refuses.
BlobEncodeResult encode_calibration_blob(const CalibrationData& data, std::span<std::uint8_t> out);

// Decodes exactly one blob (bytes.size() must equal its total size). On anything but kOk, out is partly
// written and must not be used.
BlobStatus decode_calibration_blob(std::span<const std::uint8_t> bytes, CalibrationData& out,
                                   int* offending_joint = nullptr);

// Recomputes the CRC field of an edited blob (tools and tests). False if the bytes cannot hold the header or
// the size field exceeds them.
bool reseal_calibration_blob(std::span<std::uint8_t> bytes);

// The LeaderCore configuration a checked blob describes: its SHC settings, identified gravity parameters and,
// per joint, the servo model's ActuatorSpec with the blob's Current Limit. kUnknownServoModel if a model has
// no spec (only possible for data that did not pass check_calibration_data).
BlobStatus make_leader_core_config(const CalibrationData& data, LeaderCoreConfig<float>& config);

}  // namespace airec::core
