// The calibration blob's codec and rules (format: calibration_blob.hpp, docs/calibration.md). Compiled into
// airec_core for the host and the Cortex-M4F alike: byte-at-a-time little-endian access, no heap, no
// exceptions, nothing larger than one joint on the stack.
#include "airec/core/calibration_blob.hpp"

#include <bit>
#include <cmath>

#include "airec/core/neutral_posture.hpp"

namespace airec::core {
namespace {

namespace L = blob_layout;

constexpr std::array<std::uint32_t, 256> make_crc32_table() {
  std::array<std::uint32_t, 256> table{};
  for (std::uint32_t byte = 0; byte < 256; ++byte) {
    std::uint32_t crc = byte;
    for (int bit = 0; bit < 8; ++bit) crc = (crc & 1u) != 0 ? (crc >> 1) ^ 0xEDB88320u : crc >> 1;
    table[byte] = crc;
  }
  return table;
}
// A const object with static storage: flash (.rodata) on the MCU, 1 KiB for one look-up per byte.
constexpr std::array<std::uint32_t, 256> kCrc32Table = make_crc32_table();

// --- little-endian access at explicit offsets
std::uint16_t read_u16(const std::uint8_t* p) {
  return static_cast<std::uint16_t>(p[0] | (p[1] << 8));
}
std::uint32_t read_u32(const std::uint8_t* p) {
  return static_cast<std::uint32_t>(p[0]) | (static_cast<std::uint32_t>(p[1]) << 8) |
         (static_cast<std::uint32_t>(p[2]) << 16) | (static_cast<std::uint32_t>(p[3]) << 24);
}
std::uint64_t read_u64(const std::uint8_t* p) {
  return static_cast<std::uint64_t>(read_u32(p)) | (static_cast<std::uint64_t>(read_u32(p + 4)) << 32);
}
float read_f32(const std::uint8_t* p) {
  return std::bit_cast<float>(read_u32(p));
}
Vec3<float> read_vec3(const std::uint8_t* p) {
  return Vec3<float>(read_f32(p), read_f32(p + 4), read_f32(p + 8));
}

void write_u16(std::uint8_t* p, std::uint16_t v) {
  p[0] = static_cast<std::uint8_t>(v);
  p[1] = static_cast<std::uint8_t>(v >> 8);
}
void write_u32(std::uint8_t* p, std::uint32_t v) {
  for (int i = 0; i < 4; ++i) p[i] = static_cast<std::uint8_t>(v >> (8 * i));
}
void write_u64(std::uint8_t* p, std::uint64_t v) {
  write_u32(p, static_cast<std::uint32_t>(v));
  write_u32(p + 4, static_cast<std::uint32_t>(v >> 32));
}
void write_f32(std::uint8_t* p, float v) {
  write_u32(p, std::bit_cast<std::uint32_t>(v));
}
void write_vec3(std::uint8_t* p, const Vec3<float>& v) {
  for (int k = 0; k < 3; ++k) write_f32(p + 4 * k, v[k]);
}

// Names: printable ASCII, then NUL up to the end of the field (so each name has one encoding).
constexpr std::size_t kNameBytes = kNameCapacity;

bool printable(char c) {
  return c >= 0x20 && c <= 0x7E;
}

bool name_is_valid(const FixedName& name) {
  for (std::size_t i = 0; i < kNameBytes; ++i) {
    if (name.chars[i] == '\0') return true;
    if (!printable(name.chars[i])) return false;
  }
  return false;  // no terminator
}

void write_name(std::uint8_t* p, const FixedName& name) {
  bool ended = false;
  for (std::size_t i = 0; i < kNameBytes; ++i) {
    ended = ended || name.chars[i] == '\0';
    p[i] = ended ? 0 : static_cast<std::uint8_t>(name.chars[i]);
  }
}

bool read_name(const std::uint8_t* p, FixedName& name) {
  bool ended = false;
  for (std::size_t i = 0; i < kNameBytes; ++i) {
    const char c = static_cast<char>(p[i]);
    if (ended && c != '\0') return false;  // garbage after the terminator
    if (!ended && c != '\0' && !printable(c)) return false;
    ended = ended || c == '\0';
    name.chars[i] = c;
  }
  return ended;
}

bool read_flag(const std::uint8_t* p, bool& flag) {
  flag = *p == 1;
  return *p <= 1;
}

// --- the content rules

bool all_finite(const CalibrationData& d, int& joint) {
  joint = -1;
  if (!d.arm.gravity_m_s2.allFinite() || !std::isfinite(d.shc.limit_shift_alpha)) return false;
  for (int i = 0; i < d.arm.joint_count; ++i) {
    const auto k = static_cast<std::size_t>(i);
    const JointSpec<float>& j = d.arm.joints[k];
    const LinkGravityParameters<float>& g = d.gravity.links[k];
    const ShcJointConfig<float>& s = d.shc.joints[k];
    joint = i;
    const bool finite =
        j.origin_xyz_m.allFinite() && j.origin_rotation.allFinite() && j.axis.allFinite() &&
        std::isfinite(j.lower_rad) && std::isfinite(j.upper_rad) && std::isfinite(j.max_velocity_rad_s) &&
        std::isfinite(j.max_effort_Nm) && std::isfinite(j.link_mass_kg) && j.link_com_m.allFinite() &&
        std::isfinite(g.mass_kg) && g.first_moment_kg_m.allFinite() && std::isfinite(d.shc.neutral_rad[i]) &&
        std::isfinite(s.kp_Nm_per_rad) && std::isfinite(s.kd_Nm_s_per_rad) && std::isfinite(s.limit_Nm);
    if (!finite) return false;
  }
  joint = -1;
  return true;
}

bool within(float value, float bound) {
  return value >= -bound && value <= bound;
}
bool within(const Vec3<float>& v, float bound) {
  return within(v.x(), bound) && within(v.y(), bound) && within(v.z(), bound);
}

// R^T R = I and det R = +1, within the tolerance: a proper rotation, not a reflection or garbage.
bool is_rotation(const Mat3<float>& r) {
  const Mat3<float> error = r.transpose() * r - Mat3<float>::Identity();
  return error.cwiseAbs().maxCoeff() <= kBlobUnitTolerance && r.determinant() > 0.0f;
}

BlobStatus from_arm_status(Status s) {
  switch (s) {
    case Status::kOk:
      return BlobStatus::kOk;
    case Status::kBadJointCount:
    case Status::kTooManyJoints:
      return BlobStatus::kJointCountOutOfRange;
    case Status::kBadAxis:
      return BlobStatus::kBadAxis;
    case Status::kBadMass:
      return BlobStatus::kBadMass;
    case Status::kBadLimits:
      return BlobStatus::kLimitsInverted;  // non-finite limits were refused before
    default:
      return BlobStatus::kNotFinite;
  }
}

// The blob's own bounds, on top of the core's check_arm_model.
BlobStatus check_joint_ranges(const CalibrationData& d, int i) {
  const auto k = static_cast<std::size_t>(i);
  const JointSpec<float>& j = d.arm.joints[k];
  if (std::fabs(j.axis.norm() - 1.0f) > kBlobUnitTolerance) return BlobStatus::kBadAxis;
  if (!is_rotation(j.origin_rotation)) return BlobStatus::kBadRotation;
  const LinkGravityParameters<float>& g = d.gravity.links[k];
  if (g.mass_kg < 0.0f) return BlobStatus::kBadMass;
  const bool in_range = within(j.origin_xyz_m, kBlobMaxLength_m) && within(j.link_com_m, kBlobMaxLength_m) &&
                        j.link_mass_kg <= kBlobMaxLinkMass_kg && g.mass_kg <= kBlobMaxLinkMass_kg &&
                        within(g.first_moment_kg_m, kBlobMaxFirstMoment_kg_m) &&
                        within(j.lower_rad, kBlobMaxJointAngle_rad) &&
                        within(j.upper_rad, kBlobMaxJointAngle_rad) && j.max_velocity_rad_s > 0.0f &&
                        j.max_velocity_rad_s <= kBlobMaxVelocity_rad_s && j.max_effort_Nm >= 0.0f &&
                        j.max_effort_Nm <= kBlobMaxEffort_Nm;
  return in_range ? BlobStatus::kOk : BlobStatus::kValueOutOfRange;
}

BlobStatus check_servo(const CalibrationData& d, int i) {
  const ServoCalibration& s = d.servos[static_cast<std::size_t>(i)];
  const ActuatorSpec* spec = find_actuator_spec(s.model_number);
  if (spec == nullptr) return BlobStatus::kUnknownServoModel;
  const bool valid = s.id <= kBlobMaxServoId && (s.angle_map.direction == 1 || s.angle_map.direction == -1) &&
                     s.angle_map.zero_ticks >= -kBlobMaxZeroTicks &&
                     s.angle_map.zero_ticks <= kBlobMaxZeroTicks &&
                     s.angle_map.ticks_per_rev == spec->ticks_per_rev && s.current_limit_lsb >= 1 &&
                     s.current_limit_lsb <= static_cast<std::uint16_t>(spec->current_limit_lsb);
  if (!valid) return BlobStatus::kBadServo;
  for (int other = 0; other < i; ++other) {
    if (d.servos[static_cast<std::size_t>(other)].id == s.id) return BlobStatus::kBadServo;
  }
  return BlobStatus::kOk;
}

// --- joint records

void write_joint(std::uint8_t* p, const CalibrationData& d, int i) {
  const auto k = static_cast<std::size_t>(i);
  const JointSpec<float>& j = d.arm.joints[k];
  write_name(p + L::kJointName, j.name);
  write_name(p + L::kChildLink, j.child_link);
  write_vec3(p + L::kOriginXyz, j.origin_xyz_m);
  for (int r = 0; r < 3; ++r) {
    for (int c = 0; c < 3; ++c)
      write_f32(p + L::kOriginRotation + 4 * static_cast<std::size_t>(3 * r + c), j.origin_rotation(r, c));
  }
  write_vec3(p + L::kAxis, j.axis);
  write_f32(p + L::kLower, j.lower_rad);
  write_f32(p + L::kUpper, j.upper_rad);
  write_f32(p + L::kMaxVelocity, j.max_velocity_rad_s);
  write_f32(p + L::kMaxEffort, j.max_effort_Nm);
  write_f32(p + L::kLinkMass, j.link_mass_kg);
  write_vec3(p + L::kLinkCom, j.link_com_m);
  write_f32(p + L::kGravityMass, d.gravity.links[k].mass_kg);
  write_vec3(p + L::kGravityFirstMoment, d.gravity.links[k].first_moment_kg_m);
  write_f32(p + L::kNeutral, d.shc.neutral_rad[i]);
  const ShcJointConfig<float>& s = d.shc.joints[k];
  write_f32(p + L::kShcKp, s.kp_Nm_per_rad);
  write_f32(p + L::kShcKd, s.kd_Nm_s_per_rad);
  write_f32(p + L::kShcLimit, s.limit_Nm);
  p[L::kShcEnabled] = s.enabled ? 1 : 0;
  const ServoCalibration& servo = d.servos[k];
  p[L::kServoId] = servo.id;
  write_u16(p + L::kServoModel, servo.model_number);
  write_u32(p + L::kServoZeroTicks, static_cast<std::uint32_t>(servo.angle_map.zero_ticks));
  p[L::kServoDirection] = static_cast<std::uint8_t>(servo.angle_map.direction);
  p[L::kJointReserved] = 0;
  write_u16(p + L::kServoCurrentLimit, servo.current_limit_lsb);
}

BlobStatus read_joint(const std::uint8_t* p, CalibrationData& d, int i) {
  const auto k = static_cast<std::size_t>(i);
  JointSpec<float>& j = d.arm.joints[k];
  j = JointSpec<float>{};
  if (!read_name(p + L::kJointName, j.name) || !read_name(p + L::kChildLink, j.child_link))
    return BlobStatus::kBadName;
  j.origin_xyz_m = read_vec3(p + L::kOriginXyz);
  for (int r = 0; r < 3; ++r) {
    for (int c = 0; c < 3; ++c)
      j.origin_rotation(r, c) = read_f32(p + L::kOriginRotation + 4 * static_cast<std::size_t>(3 * r + c));
  }
  j.axis = read_vec3(p + L::kAxis);
  j.lower_rad = read_f32(p + L::kLower);
  j.upper_rad = read_f32(p + L::kUpper);
  j.max_velocity_rad_s = read_f32(p + L::kMaxVelocity);
  j.max_effort_Nm = read_f32(p + L::kMaxEffort);
  j.link_mass_kg = read_f32(p + L::kLinkMass);
  j.link_com_m = read_vec3(p + L::kLinkCom);
  d.gravity.links[k].mass_kg = read_f32(p + L::kGravityMass);
  d.gravity.links[k].first_moment_kg_m = read_vec3(p + L::kGravityFirstMoment);
  d.shc.neutral_rad[i] = read_f32(p + L::kNeutral);
  ShcJointConfig<float>& s = d.shc.joints[k];
  s.kp_Nm_per_rad = read_f32(p + L::kShcKp);
  s.kd_Nm_s_per_rad = read_f32(p + L::kShcKd);
  s.limit_Nm = read_f32(p + L::kShcLimit);
  if (!read_flag(p + L::kShcEnabled, s.enabled) || p[L::kJointReserved] != 0)
    return BlobStatus::kNotCanonical;
  ServoCalibration& servo = d.servos[k];
  servo.id = p[L::kServoId];
  servo.model_number = read_u16(p + L::kServoModel);
  servo.angle_map.zero_ticks = static_cast<std::int32_t>(read_u32(p + L::kServoZeroTicks));
  servo.angle_map.direction = static_cast<std::int8_t>(p[L::kServoDirection]);
  const ActuatorSpec* spec = find_actuator_spec(servo.model_number);
  servo.angle_map.ticks_per_rev = spec != nullptr ? spec->ticks_per_rev : ServoAngleMap{}.ticks_per_rev;
  servo.current_limit_lsb = read_u16(p + L::kServoCurrentLimit);
  return BlobStatus::kOk;
}

}  // namespace

std::uint32_t crc32_iso_hdlc(std::span<const std::uint8_t> bytes) {
  std::uint32_t crc = 0xFFFFFFFFu;
  for (const std::uint8_t byte : bytes) crc = (crc >> 8) ^ kCrc32Table[(crc ^ byte) & 0xFFu];
  return crc ^ 0xFFFFFFFFu;
}

BlobStatus check_calibration_data(const CalibrationData& d, int* offending_joint) {
  int joint = -1;
  auto fail = [&](BlobStatus s) {
    if (offending_joint != nullptr) *offending_joint = joint;
    return s;
  };
  const int n = d.arm.joint_count;
  if (n < 1 || n > kMaxJoints) return fail(BlobStatus::kJointCountOutOfRange);
  if (d.shc.joint_count != n || d.gravity.link_count != n) return fail(BlobStatus::kJointCountMismatch);
  if (!all_finite(d, joint)) return fail(BlobStatus::kNotFinite);
  if (!name_is_valid(d.arm.name)) return fail(BlobStatus::kBadName);
  for (joint = 0; joint < n; ++joint) {
    const JointSpec<float>& j = d.arm.joints[static_cast<std::size_t>(joint)];
    if (!name_is_valid(j.name) || !name_is_valid(j.child_link)) return fail(BlobStatus::kBadName);
  }
  // The core's own rules first (what GravityModel::configure would refuse), then the blob's bounds.
  const BlobStatus arm = from_arm_status(check_arm_model(d.arm, &joint));
  if (arm != BlobStatus::kOk) return fail(arm);
  if (!within(d.arm.gravity_m_s2, kBlobMaxGravity_m_s2)) return fail(BlobStatus::kValueOutOfRange);
  for (joint = 0; joint < n; ++joint) {
    const BlobStatus s = check_joint_ranges(d, joint);
    if (s != BlobStatus::kOk) return fail(s);
  }
  if (check_neutral_within_limits(d.arm, d.shc.neutral_rad, 0.0f, joint) != Status::kOk)
    return fail(BlobStatus::kNeutralOutsideLimits);
  if (check_shc_config(d.shc, &joint) != Status::kOk) return fail(BlobStatus::kShcParametersInvalid);
  for (joint = 0; joint < n; ++joint) {
    const BlobStatus s = check_servo(d, joint);
    if (s != BlobStatus::kOk) return fail(s);
  }
  // SHC is a soft pull: its limit is bounded by what the joint's servo can give at all (shc_limit_allowed,
  // the rule LeaderCore::configure applies to every other source of L).
  for (joint = 0; joint < n; ++joint) {
    const auto k = static_cast<std::size_t>(joint);
    const ShcJointConfig<float>& s = d.shc.joints[k];
    if (!shc_limit_allowed(*find_actuator_spec(d.servos[k].model_number), s.limit_Nm) ||
        s.kp_Nm_per_rad > kBlobMaxKp_Nm_per_rad || s.kd_Nm_s_per_rad > kBlobMaxKd_Nm_s_per_rad)
      return fail(BlobStatus::kShcParametersInvalid);
  }
  joint = -1;
  return fail(BlobStatus::kOk);
}

BlobEncodeResult encode_calibration_blob(const CalibrationData& d, std::span<std::uint8_t> out) {
  BlobEncodeResult result;
  result.status = check_calibration_data(d);
  if (!result.ok()) return result;
  const std::size_t size = calibration_blob_size_bytes(d.arm.joint_count);
  if (out.size() < size) {
    result.status = BlobStatus::kBufferTooSmall;
    return result;
  }
  std::uint8_t* p = out.data();
  for (std::size_t i = 0; i < kCalibrationBlobMagic.size(); ++i) p[L::kMagic + i] = kCalibrationBlobMagic[i];
  write_u16(p + L::kVersion, kCalibrationBlobVersion);
  write_u16(p + L::kHeaderReserved, 0);
  write_u32(p + L::kTotalSize, static_cast<std::uint32_t>(size));
  write_u64(p + L::kCreatedSerial, d.created_serial);
  p[L::kJointCount] = static_cast<std::uint8_t>(d.arm.joint_count);
  p[L::kGravityFeedforward] = d.shc.gravity_feedforward ? 1 : 0;
  write_u16(p + L::kArmReserved, 0);
  write_vec3(p + L::kGravity, d.arm.gravity_m_s2);
  write_f32(p + L::kLimitShiftAlpha, d.shc.limit_shift_alpha);
  write_name(p + L::kArmName, d.arm.name);
  for (int i = 0; i < d.arm.joint_count; ++i)
    write_joint(p + L::kFirstJoint + L::kJointBytes * static_cast<std::size_t>(i), d, i);
  write_u32(p + L::kCrc, crc32_iso_hdlc(out.subspan(L::kHeaderBytes, size - L::kHeaderBytes)));
  result.size_bytes = size;
  return result;
}

BlobStatus decode_calibration_blob(std::span<const std::uint8_t> bytes, CalibrationData& out,
                                   int* offending_joint) {
  if (offending_joint != nullptr) *offending_joint = -1;
  // The header, field by field; the size before the CRC, which needs the size to be trusted.
  if (bytes.size() < L::kHeaderBytes) return BlobStatus::kTooShort;
  const std::uint8_t* p = bytes.data();
  for (std::size_t i = 0; i < kCalibrationBlobMagic.size(); ++i) {
    if (p[L::kMagic + i] != kCalibrationBlobMagic[i]) return BlobStatus::kBadMagic;
  }
  if (read_u16(p + L::kVersion) != kCalibrationBlobVersion) return BlobStatus::kUnsupportedVersion;
  if (read_u16(p + L::kHeaderReserved) != 0) return BlobStatus::kNotCanonical;
  if (read_u32(p + L::kTotalSize) != bytes.size()) return BlobStatus::kSizeMismatch;
  if (bytes.size() < L::kFirstJoint) return BlobStatus::kSizeMismatch;  // not even the arm section
  if (read_u32(p + L::kCrc) != crc32_iso_hdlc(bytes.subspan(L::kHeaderBytes)))
    return BlobStatus::kCrcMismatch;

  // Past the CRC: the bytes are what a generator wrote. Whether that generator wrote sense is checked next.
  const int n = p[L::kJointCount];
  if (n < 1 || n > kMaxJoints) return BlobStatus::kJointCountOutOfRange;
  if (bytes.size() != calibration_blob_size_bytes(n)) return BlobStatus::kSizeMismatch;
  if (read_u16(p + L::kArmReserved) != 0) return BlobStatus::kNotCanonical;

  out.created_serial = read_u64(p + L::kCreatedSerial);
  out.arm.joint_count = n;
  out.arm.gravity_m_s2 = read_vec3(p + L::kGravity);
  if (!read_name(p + L::kArmName, out.arm.name)) return BlobStatus::kBadName;
  out.shc = ShcConfig<float>{};
  out.shc.joint_count = n;
  if (!read_flag(p + L::kGravityFeedforward, out.shc.gravity_feedforward)) return BlobStatus::kNotCanonical;
  out.shc.limit_shift_alpha = read_f32(p + L::kLimitShiftAlpha);
  out.gravity = GravityParameters<float>{};
  out.gravity.link_count = n;
  for (int i = 0; i < kMaxJoints; ++i) {
    if (i >= n) {
      out.arm.joints[static_cast<std::size_t>(i)] = JointSpec<float>{};
      out.servos[static_cast<std::size_t>(i)] = ServoCalibration{};
      continue;
    }
    const BlobStatus s =
        read_joint(p + L::kFirstJoint + L::kJointBytes * static_cast<std::size_t>(i), out, i);
    if (s != BlobStatus::kOk) {
      if (offending_joint != nullptr) *offending_joint = i;
      return s;
    }
  }
  return check_calibration_data(out, offending_joint);
}

bool reseal_calibration_blob(std::span<std::uint8_t> bytes) {
  if (bytes.size() < L::kHeaderBytes) return false;
  const std::uint32_t size = read_u32(bytes.data() + L::kTotalSize);
  if (size < L::kHeaderBytes || size > bytes.size()) return false;
  write_u32(bytes.data() + L::kCrc, crc32_iso_hdlc(bytes.subspan(L::kHeaderBytes, size - L::kHeaderBytes)));
  return true;
}

BlobStatus make_leader_core_config(const CalibrationData& d, LeaderCoreConfig<float>& config) {
  config.shc = d.shc;
  config.gravity_parameters = d.gravity;
  config.actuators.fill(kXm430W350);
  for (int i = 0; i < d.arm.joint_count && i < kMaxJoints; ++i) {
    const auto k = static_cast<std::size_t>(i);
    const ActuatorSpec* spec = find_actuator_spec(d.servos[k].model_number);
    if (spec == nullptr) return BlobStatus::kUnknownServoModel;
    config.actuators[k] = *spec;
    config.actuators[k].current_limit_lsb = static_cast<std::int16_t>(d.servos[k].current_limit_lsb);
  }
  return BlobStatus::kOk;
}

}  // namespace airec::core
