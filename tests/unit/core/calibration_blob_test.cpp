// The calibration blob: its CRC, layout and round trip (bit-exact), every rejection status from a crafted
// blob, and a blob built from the shipped URDF configuring the leader's core.
#include "airec/core/calibration_blob.hpp"

#include <gtest/gtest.h>

#include <bit>
#include <cmath>
#include <cstdio>
#include <functional>
#include <limits>
#include <random>
#include <string>
#include <vector>

#include "airec/core/leader_core.hpp"
#include "calibration/calibration_blob_io.hpp"
#include "test_arms.hpp"

namespace airec {
namespace {

using core::BlobStatus;
using core::CalibrationData;
namespace layout = core::blob_layout;
using Bytes = std::vector<std::uint8_t>;

const std::string kLeaderUrdf = std::string(AIREC_MODELS_DIR) + "/leader_arm.urdf";

CalibrationData leader_data() {
  host::CalibrationBlobOptions o;
  o.gravity_feedforward = true;
  o.created_serial = 0x0123456789ABCDEFull;
  const host::CalibrationBuildResult r = host::calibration_data_from_urdf(kLeaderUrdf, o);
  EXPECT_TRUE(r.ok) << r.error;
  return r.data;
}

Bytes encode(const CalibrationData& d) {
  BlobStatus status = BlobStatus::kOk;
  Bytes b = host::encode_calibration_blob_bytes(d, status);
  EXPECT_EQ(status, BlobStatus::kOk) << core::to_string(status);
  return b;
}

std::uint32_t get_u32(const Bytes& b, std::size_t at) {
  return static_cast<std::uint32_t>(b[at]) | (static_cast<std::uint32_t>(b[at + 1]) << 8) |
         (static_cast<std::uint32_t>(b[at + 2]) << 16) | (static_cast<std::uint32_t>(b[at + 3]) << 24);
}
void put_u32(Bytes& b, std::size_t at, std::uint32_t v) {
  for (int i = 0; i < 4; ++i) b[at + static_cast<std::size_t>(i)] = static_cast<std::uint8_t>(v >> (8 * i));
}
void put_u16(Bytes& b, std::size_t at, std::uint16_t v) {
  b[at] = static_cast<std::uint8_t>(v);
  b[at + 1] = static_cast<std::uint8_t>(v >> 8);
}
void put_f32(Bytes& b, std::size_t at, float v) {
  put_u32(b, at, std::bit_cast<std::uint32_t>(v));
}
float get_f32(const Bytes& b, std::size_t at) {
  return std::bit_cast<float>(get_u32(b, at));
}
std::size_t joint_at(int joint, std::size_t field) {
  return layout::kFirstJoint + layout::kJointBytes * static_cast<std::size_t>(joint) + field;
}

BlobStatus decode(const Bytes& b, int* joint = nullptr) {
  CalibrationData out;
  return core::decode_calibration_blob(b, out, joint);
}

// The leader's blob with one edit at the byte level, the CRC written afresh so that the edit reaches the
// content checks.
Bytes edited(const std::function<void(Bytes&)>& edit) {
  Bytes b = encode(leader_data());
  edit(b);
  EXPECT_TRUE(core::reseal_calibration_blob(b));
  return b;
}

void expect_same_bits(float a, float b, const char* what, int joint) {
  EXPECT_EQ(std::bit_cast<std::uint32_t>(a), std::bit_cast<std::uint32_t>(b))
      << what << " of joint " << joint;
}
void expect_same_bits(const core::Vec3<float>& a, const core::Vec3<float>& b, const char* what, int joint) {
  for (int k = 0; k < 3; ++k) expect_same_bits(a[k], b[k], what, joint);
}

void expect_same(const CalibrationData& a, const CalibrationData& b) {
  EXPECT_EQ(a.created_serial, b.created_serial);
  ASSERT_EQ(a.arm.joint_count, b.arm.joint_count);
  EXPECT_STREQ(a.arm.name.c_str(), b.arm.name.c_str());
  expect_same_bits(a.arm.gravity_m_s2, b.arm.gravity_m_s2, "gravity", -1);
  expect_same_bits(a.shc.limit_shift_alpha, b.shc.limit_shift_alpha, "alpha", -1);
  EXPECT_EQ(a.shc.gravity_feedforward, b.shc.gravity_feedforward);
  EXPECT_EQ(b.shc.joint_count, a.arm.joint_count);
  EXPECT_EQ(b.gravity.link_count, a.arm.joint_count);
  for (int i = 0; i < a.arm.joint_count; ++i) {
    const auto k = static_cast<std::size_t>(i);
    const auto& ja = a.arm.joints[k];
    const auto& jb = b.arm.joints[k];
    EXPECT_STREQ(ja.name.c_str(), jb.name.c_str());
    EXPECT_STREQ(ja.child_link.c_str(), jb.child_link.c_str());
    expect_same_bits(ja.origin_xyz_m, jb.origin_xyz_m, "origin", i);
    for (int r = 0; r < 3; ++r)
      for (int c = 0; c < 3; ++c)
        expect_same_bits(ja.origin_rotation(r, c), jb.origin_rotation(r, c), "rotation", i);
    expect_same_bits(ja.axis, jb.axis, "axis", i);
    expect_same_bits(ja.lower_rad, jb.lower_rad, "lower", i);
    expect_same_bits(ja.upper_rad, jb.upper_rad, "upper", i);
    expect_same_bits(ja.max_velocity_rad_s, jb.max_velocity_rad_s, "velocity", i);
    expect_same_bits(ja.max_effort_Nm, jb.max_effort_Nm, "effort", i);
    expect_same_bits(ja.link_mass_kg, jb.link_mass_kg, "mass", i);
    expect_same_bits(ja.link_com_m, jb.link_com_m, "com", i);
    expect_same_bits(a.gravity.links[k].mass_kg, b.gravity.links[k].mass_kg, "gravity mass", i);
    expect_same_bits(a.gravity.links[k].first_moment_kg_m, b.gravity.links[k].first_moment_kg_m, "moment", i);
    expect_same_bits(a.shc.neutral_rad[i], b.shc.neutral_rad[i], "neutral", i);
    expect_same_bits(a.shc.joints[k].kp_Nm_per_rad, b.shc.joints[k].kp_Nm_per_rad, "Kp", i);
    expect_same_bits(a.shc.joints[k].kd_Nm_s_per_rad, b.shc.joints[k].kd_Nm_s_per_rad, "Kd", i);
    expect_same_bits(a.shc.joints[k].limit_Nm, b.shc.joints[k].limit_Nm, "L", i);
    EXPECT_EQ(a.shc.joints[k].enabled, b.shc.joints[k].enabled);
    EXPECT_EQ(a.servos[k].id, b.servos[k].id);
    EXPECT_EQ(a.servos[k].model_number, b.servos[k].model_number);
    EXPECT_EQ(a.servos[k].angle_map.zero_ticks, b.servos[k].angle_map.zero_ticks);
    EXPECT_EQ(a.servos[k].angle_map.direction, b.servos[k].angle_map.direction);
    EXPECT_EQ(a.servos[k].angle_map.ticks_per_rev, b.servos[k].angle_map.ticks_per_rev);
    EXPECT_EQ(a.servos[k].current_limit_lsb, b.servos[k].current_limit_lsb);
  }
}

TEST(CalibrationBlob, Crc32IsIsoHdlc) {
  const std::string check = "123456789";
  EXPECT_EQ(
      core::crc32_iso_hdlc(std::span(reinterpret_cast<const std::uint8_t*>(check.data()), check.size())),
      0xCBF43926u);
  EXPECT_EQ(core::crc32_iso_hdlc({}), 0u);
}

TEST(CalibrationBlob, HeaderAndFieldsAtTheirOffsets) {
  const CalibrationData d = leader_data();
  const Bytes b = encode(d);
  ASSERT_EQ(b.size(), core::calibration_blob_size_bytes(8));
  EXPECT_EQ(b.size(), 1676u);
  EXPECT_EQ(std::string(b.begin(), b.begin() + 4), "AICB");
  EXPECT_EQ(b[layout::kVersion], 1);
  EXPECT_EQ(b[layout::kVersion + 1], 0);
  EXPECT_EQ(get_u32(b, layout::kTotalSize), b.size());
  EXPECT_EQ(get_u32(b, layout::kCrc), core::crc32_iso_hdlc(std::span(b).subspan(16)));
  EXPECT_EQ(get_u32(b, layout::kCreatedSerial), 0x89ABCDEFu);  // little-endian u64
  EXPECT_EQ(get_u32(b, layout::kCreatedSerial + 4), 0x01234567u);
  EXPECT_EQ(b[layout::kJointCount], 8);
  EXPECT_EQ(b[layout::kGravityFeedforward], 1);
  EXPECT_EQ(get_f32(b, layout::kGravity + 8), -9.81f);
  EXPECT_EQ(std::string(reinterpret_cast<const char*>(&b[layout::kArmName])), "airec_leader_arm");
  EXPECT_EQ(std::string(reinterpret_cast<const char*>(&b[joint_at(2, layout::kJointName)])), "joint3");
  EXPECT_EQ(get_f32(b, joint_at(3, layout::kUpper)), 0.1f);
  EXPECT_EQ(get_f32(b, joint_at(7, layout::kShcLimit)), d.shc.joints[7].limit_Nm);
  EXPECT_EQ(b[joint_at(4, layout::kServoId)], 5);
  EXPECT_EQ(b[joint_at(4, layout::kServoModel)] | (b[joint_at(4, layout::kServoModel) + 1] << 8), 1020);
}

TEST(CalibrationBlob, RoundTripIsBitExactAndCanonical) {
  CalibrationData d = leader_data();
  // Values whose bits a sloppy codec would lose: negative zero, a subnormal, the last float below a bound.
  d.arm.joints[0].link_com_m.x() = -0.0f;
  d.arm.joints[1].link_com_m.y() = 1e-40f;
  d.gravity.links[2].first_moment_kg_m.z() = std::nextafter(core::kBlobMaxFirstMoment_kg_m, 0.0f);
  d.shc.neutral_rad[3] = d.arm.joints[3].upper_rad;
  d.shc.joints[5].enabled = false;
  d.shc.limit_shift_alpha = 0.3f;
  d.servos[6] = {200, core::kXm540W150.model_number, {-1'048'575, -1, 4096}, 2047};
  d.shc.joints[6].limit_Nm = 0.365f;
  d.arm.name.assign("a_name_of_exactly_31_characters");
  const Bytes b = encode(d);
  CalibrationData back;
  ASSERT_EQ(core::decode_calibration_blob(b, back), BlobStatus::kOk);
  expect_same(d, back);
  EXPECT_EQ(encode(back), b) << "an accepted blob re-encodes to the same bytes";
}

TEST(CalibrationBlob, RoundTripOfRandomArms) {
  std::mt19937_64 rng(20261212);
  for (int n = 1; n <= 8; ++n) {
    test::RandomUrdfOptions o;
    o.joint_count = n;
    o.gripper_branch = n % 2 == 0;
    const host::UrdfLoadResult loaded = host::load_urdf_arm_string(test::random_urdf(rng, o));
    ASSERT_TRUE(loaded.ok) << loaded.error;
    host::CalibrationBlobOptions options;
    options.created_serial = static_cast<std::uint64_t>(n);
    options.first_servo_id = 10 * n;
    const host::CalibrationBuildResult built = host::calibration_data_from_arm(loaded.arm, options);
    ASSERT_TRUE(built.ok) << built.error;  // random rotations and axes pass the unit checks after rounding
    const Bytes b = encode(built.data);
    EXPECT_EQ(b.size(), core::calibration_blob_size_bytes(n));
    CalibrationData back;
    ASSERT_EQ(core::decode_calibration_blob(b, back), BlobStatus::kOk) << n << " joints";
    expect_same(built.data, back);
    EXPECT_EQ(encode(back), b);
  }
}

TEST(CalibrationBlob, HeaderRejections) {
  const Bytes valid = encode(leader_data());
  EXPECT_EQ(decode(Bytes{}), BlobStatus::kTooShort);
  EXPECT_EQ(decode(Bytes(valid.begin(), valid.begin() + 15)), BlobStatus::kTooShort);
  Bytes b = valid;
  b[0] = 'X';
  EXPECT_EQ(decode(b), BlobStatus::kBadMagic);
  b = valid;
  put_u16(b, layout::kVersion, 2);
  EXPECT_EQ(decode(b), BlobStatus::kUnsupportedVersion);
  b = valid;
  b.pop_back();  // truncated: the header says one byte more
  EXPECT_EQ(decode(b), BlobStatus::kSizeMismatch);
  b = valid;
  b.push_back(0);  // trailing byte
  EXPECT_EQ(decode(b), BlobStatus::kSizeMismatch);
  b = valid;
  put_u32(b, layout::kTotalSize, 0xFFFFFFFFu);
  EXPECT_EQ(decode(b), BlobStatus::kSizeMismatch);
  b = valid;
  b[joint_at(5, layout::kNeutral)] ^= 0x01;  // one bit of the payload
  EXPECT_EQ(decode(b), BlobStatus::kCrcMismatch);
  b = valid;
  put_u32(b, layout::kCrc, get_u32(valid, layout::kCrc) ^ 0x80000000u);
  EXPECT_EQ(decode(b), BlobStatus::kCrcMismatch);
  // A consistent blob of fewer joints cut from a longer one: its size field and CRC are right, but the joint
  // count still says 8.
  b = Bytes(valid.begin(), valid.begin() + static_cast<std::ptrdiff_t>(core::calibration_blob_size_bytes(7)));
  put_u32(b, layout::kTotalSize, static_cast<std::uint32_t>(b.size()));
  ASSERT_TRUE(core::reseal_calibration_blob(b));
  EXPECT_EQ(decode(b), BlobStatus::kSizeMismatch);
}

struct Rejection {
  const char* what;
  std::function<void(Bytes&)> edit;
  BlobStatus expected;
  int joint;  // expected offending joint; -2: not checked
};

TEST(CalibrationBlob, ContentRejections) {
  const float nan = std::numeric_limits<float>::quiet_NaN();
  const float inf = std::numeric_limits<float>::infinity();
  const std::vector<Rejection> cases = {
      {"joint count 0", [](Bytes& b) { b[layout::kJointCount] = 0; }, BlobStatus::kJointCountOutOfRange, -1},
      {"joint count 9", [](Bytes& b) { b[layout::kJointCount] = 9; }, BlobStatus::kJointCountOutOfRange, -1},
      {"NaN neutral", [&](Bytes& b) { put_f32(b, joint_at(4, layout::kNeutral), nan); },
       BlobStatus::kNotFinite, 4},
      {"Inf link mass", [&](Bytes& b) { put_f32(b, joint_at(0, layout::kLinkMass), inf); },
       BlobStatus::kNotFinite, 0},
      {"NaN gravity", [&](Bytes& b) { put_f32(b, layout::kGravity + 4, nan); }, BlobStatus::kNotFinite, -1},
      {"NaN Kd", [&](Bytes& b) { put_f32(b, joint_at(7, layout::kShcKd), -nan); }, BlobStatus::kNotFinite, 7},
      {"limits inverted",
       [](Bytes& b) {
         put_f32(b, joint_at(2, layout::kLower), 1.0f);
         put_f32(b, joint_at(2, layout::kUpper), -1.0f);
       },
       BlobStatus::kLimitsInverted, 2},
      {"neutral above the upper limit", [](Bytes& b) { put_f32(b, joint_at(3, layout::kNeutral), 0.2f); },
       BlobStatus::kNeutralOutsideLimits, 3},
      {"neutral below the lower limit", [](Bytes& b) { put_f32(b, joint_at(0, layout::kNeutral), -3.01f); },
       BlobStatus::kNeutralOutsideLimits, 0},
      {"negative Kp", [](Bytes& b) { put_f32(b, joint_at(1, layout::kShcKp), -1.0f); },
       BlobStatus::kShcParametersInvalid, 1},
      {"zero L", [](Bytes& b) { put_f32(b, joint_at(1, layout::kShcLimit), 0.0f); },
       BlobStatus::kShcParametersInvalid, 1},
      {"L above the servo's stall torque", [](Bytes& b) { put_f32(b, joint_at(6, layout::kShcLimit), 4.2f); },
       BlobStatus::kShcParametersInvalid, 6},
      {"L below one current LSB", [](Bytes& b) { put_f32(b, joint_at(6, layout::kShcLimit), 1e-4f); },
       BlobStatus::kShcParametersInvalid, 6},
      {"alpha 1.5", [](Bytes& b) { put_f32(b, layout::kLimitShiftAlpha, 1.5f); },
       BlobStatus::kShcParametersInvalid, -1},
      {"zero axis", [](Bytes& b) { put_f32(b, joint_at(0, layout::kAxis + 4), 0.0f); }, BlobStatus::kBadAxis,
       0},
      {"axis not unit", [](Bytes& b) { put_f32(b, joint_at(5, layout::kAxis + 8), 2.0f); },
       BlobStatus::kBadAxis, 5},
      {"rotation scaled", [](Bytes& b) { put_f32(b, joint_at(1, layout::kOriginRotation), 1.01f); },
       BlobStatus::kBadRotation, 1},
      {"rotation a reflection",
       [](Bytes& b) { put_f32(b, joint_at(1, layout::kOriginRotation + 32), -1.0f); },
       BlobStatus::kBadRotation, 1},
      {"negative link mass", [](Bytes& b) { put_f32(b, joint_at(3, layout::kLinkMass), -0.1f); },
       BlobStatus::kBadMass, 3},
      {"negative gravity parameter mass",
       [](Bytes& b) { put_f32(b, joint_at(3, layout::kGravityMass), -0.1f); }, BlobStatus::kBadMass, 3},
      {"origin 100 m away", [](Bytes& b) { put_f32(b, joint_at(2, layout::kOriginXyz), 100.0f); },
       BlobStatus::kValueOutOfRange, 2},
      {"zero velocity limit", [](Bytes& b) { put_f32(b, joint_at(2, layout::kMaxVelocity), 0.0f); },
       BlobStatus::kValueOutOfRange, 2},
      {"first moment huge", [](Bytes& b) { put_f32(b, joint_at(2, layout::kGravityFirstMoment), 1e6f); },
       BlobStatus::kValueOutOfRange, 2},
      {"gravity 1000 m/s^2", [](Bytes& b) { put_f32(b, layout::kGravity + 8, -1000.0f); },
       BlobStatus::kValueOutOfRange, -1},
      {"unknown servo model", [](Bytes& b) { put_u16(b, joint_at(4, layout::kServoModel), 1234); },
       BlobStatus::kUnknownServoModel, 4},
      {"duplicate servo ID", [](Bytes& b) { b[joint_at(6, layout::kServoId)] = 2; }, BlobStatus::kBadServo,
       6},
      {"servo ID 253", [](Bytes& b) { b[joint_at(0, layout::kServoId)] = 253; }, BlobStatus::kBadServo, 0},
      {"direction 0", [](Bytes& b) { b[joint_at(2, layout::kServoDirection)] = 0; }, BlobStatus::kBadServo,
       2},
      {"current limit 0", [](Bytes& b) { put_u16(b, joint_at(2, layout::kServoCurrentLimit), 0); },
       BlobStatus::kBadServo, 2},
      {"current limit above the model's",
       [](Bytes& b) { put_u16(b, joint_at(2, layout::kServoCurrentLimit), 1194); }, BlobStatus::kBadServo, 2},
      {"zero ticks beyond extended range",
       [](Bytes& b) { put_u32(b, joint_at(2, layout::kServoZeroTicks), 1u << 21); }, BlobStatus::kBadServo,
       2},
      {"control character in a name", [](Bytes& b) { b[joint_at(1, layout::kJointName + 2)] = '\n'; },
       BlobStatus::kBadName, 1},
      {"garbage after the terminator", [](Bytes& b) { b[layout::kArmName + 30] = 'x'; }, BlobStatus::kBadName,
       -1},
      {"unterminated name",
       [](Bytes& b) {
         for (std::size_t i = 0; i < 32; ++i) b[joint_at(0, layout::kChildLink + i)] = 'a';
       },
       BlobStatus::kBadName, 0},
      {"arm reserved bytes", [](Bytes& b) { b[layout::kArmReserved] = 1; }, BlobStatus::kNotCanonical, -2},
      {"joint reserved byte", [](Bytes& b) { b[joint_at(3, layout::kJointReserved)] = 1; },
       BlobStatus::kNotCanonical, 3},
      {"SHC enabled flag 2", [](Bytes& b) { b[joint_at(3, layout::kShcEnabled)] = 2; },
       BlobStatus::kNotCanonical, 3},
      {"feed-forward flag 0xFF", [](Bytes& b) { b[layout::kGravityFeedforward] = 0xFF; },
       BlobStatus::kNotCanonical, -2},
      {"header reserved bytes", [](Bytes& b) { b[layout::kHeaderReserved] = 1; }, BlobStatus::kNotCanonical,
       -2},
  };
  for (const Rejection& c : cases) {
    int joint = -3;
    EXPECT_EQ(decode(edited(c.edit), &joint), c.expected) << c.what;
    if (c.joint != -2) {
      EXPECT_EQ(joint, c.joint) << c.what;
    }
  }
}

TEST(CalibrationBlob, EncodeRefusesWhatDecodeRefuses) {
  CalibrationData d = leader_data();
  Bytes small(100);
  EXPECT_EQ(core::encode_calibration_blob(d, small).status, BlobStatus::kBufferTooSmall);
  d.shc.joint_count = 7;
  Bytes out(core::kCalibrationBlobMaxBytes);
  EXPECT_EQ(core::encode_calibration_blob(d, out).status, BlobStatus::kJointCountMismatch);
  d = leader_data();
  d.shc.neutral_rad[0] = 5.0f;
  int joint = -1;
  EXPECT_EQ(core::check_calibration_data(d, &joint), BlobStatus::kNeutralOutsideLimits);
  EXPECT_EQ(joint, 0);
  EXPECT_EQ(core::encode_calibration_blob(d, out).status, BlobStatus::kNeutralOutsideLimits);
  EXPECT_STREQ(core::to_string(BlobStatus::kCrcMismatch), "CRC mismatch (blob corrupted)");
}

TEST(CalibrationBlob, UrdfBuiltBlobConfiguresTheLeaderCore) {
  CalibrationData d;
  ASSERT_EQ(core::decode_calibration_blob(encode(leader_data()), d), BlobStatus::kOk);
  core::LeaderCoreConfig<float> config;
  ASSERT_EQ(core::make_leader_core_config(d, config), BlobStatus::kOk);
  EXPECT_EQ(config.actuators[0].model_number, 1020);
  EXPECT_EQ(config.actuators[0].current_limit_lsb, 1193);
  EXPECT_TRUE(config.shc.gravity_feedforward);
  EXPECT_NEAR(config.shc.joints[0].limit_Nm, 0.205f, 1e-6f);
  core::LeaderCore<float> leader;
  ASSERT_EQ(leader.configure(d.arm, config), core::Status::kOk);

  // The blob's gravity (its parameters, in float) against the URDF's in double at postures across the range.
  const host::UrdfLoadResult urdf = host::load_urdf_arm_file(kLeaderUrdf);
  ASSERT_TRUE(urdf.ok);
  core::GravityModel<double> reference;
  ASSERT_EQ(reference.configure(urdf.arm.model), core::Status::kOk);
  std::mt19937_64 rng(7);
  for (int n = 0; n < 100; ++n) {
    core::JointVec<double> q = core::JointVec<double>::Zero();
    for (int i = 0; i < 8; ++i) {
      const auto& j = urdf.arm.model.joints[static_cast<std::size_t>(i)];
      q[i] = std::uniform_real_distribution<double>(j.lower_rad, j.upper_rad)(rng);
    }
    core::JointVec<double> expected;
    core::JointVec<float> got;
    reference.torques_Nm(q, expected);
    leader.gravity().torques_Nm(q.cast<float>(), got);
    for (int i = 0; i < 8; ++i) EXPECT_NEAR(got[i], expected[i], 1e-5) << "joint " << i + 1;
  }
}

// Issue 9 item 8: one rule for L. The blob's verdict and LeaderCore::configure's (which the host link's
// LimitsUpdate and every configuration of the leader pass through) are shc_limit_allowed's, value for value,
// on both servo models, around both ends of the allowed range and beyond what the CAN field can carry.
TEST(CalibrationBlob, TheBlobAndTheCoreRefuseTheSameShcLimits) {
  const CalibrationData base = leader_data();
  core::LeaderCoreConfig<float> base_config;
  ASSERT_EQ(core::make_leader_core_config(base, base_config), BlobStatus::kOk);
  for (const core::ActuatorSpec* spec : {&core::kXm430W350, &core::kXm540W150}) {
    const float stall = spec->stall_torque_Nm;
    const float lo = core::kMinShcLimit_Nm;
    const std::vector<float> limits = {0.0f,  std::nextafter(lo, 0.0f),
                                       lo,    0.05f * stall,
                                       stall, std::nextafter(stall, 10.0f),
                                       4.2f,  6.5535f,
                                       -0.2f, std::numeric_limits<float>::quiet_NaN()};
    int accepted = 0;
    for (const float limit : limits) {
      CalibrationData d = base;
      d.servos[3].model_number = spec->model_number;
      d.servos[3].current_limit_lsb = static_cast<std::uint16_t>(spec->current_limit_lsb);
      d.shc.joints[3].limit_Nm = limit;
      const bool allowed = core::shc_limit_allowed(*spec, limit);
      accepted += allowed;
      int joint = -1;
      const BlobStatus blob = core::check_calibration_data(d, &joint);
      EXPECT_EQ(blob == BlobStatus::kOk, allowed)
          << spec->model_name << " L=" << limit << ": " << core::to_string(blob);
      if (!allowed) {
        EXPECT_TRUE(blob == BlobStatus::kShcParametersInvalid || blob == BlobStatus::kNotFinite) << limit;
        EXPECT_EQ(joint, 3);
      }
      core::LeaderCoreConfig<float> config = base_config;
      config.actuators[3] = *spec;
      config.shc.joints[3].limit_Nm = limit;
      core::LeaderCore<float> leader;
      EXPECT_EQ(leader.configure(base.arm, config) == core::Status::kOk, allowed)
          << spec->model_name << " L=" << limit;
    }
    // The lower bound, the paper's 5 % and the stall torque itself; on the XM540 (7.3 N.m) also 4.2 and the
    // largest LimitsUpdate value, 6.5535 N.m.
    EXPECT_EQ(accepted, spec == &core::kXm430W350 ? 3 : 5) << spec->model_name;
  }
}

TEST(CalibrationBlob, IdentifiedGravityParametersAreTheOnesUsed) {
  CalibrationData d = leader_data();
  for (int i = 0; i < 8; ++i) {  // as if the calibration had found every link twice as heavy
    d.gravity.links[static_cast<std::size_t>(i)].mass_kg *= 2.0f;
    d.gravity.links[static_cast<std::size_t>(i)].first_moment_kg_m *= 2.0f;
  }
  CalibrationData back;
  ASSERT_EQ(core::decode_calibration_blob(encode(d), back), BlobStatus::kOk);
  core::LeaderCoreConfig<float> config;
  ASSERT_EQ(core::make_leader_core_config(back, config), BlobStatus::kOk);
  core::LeaderCore<float> identified;
  ASSERT_EQ(identified.configure(back.arm, config), core::Status::kOk);
  config.gravity_parameters.link_count = 0;  // nominal: the arm's own masses
  core::LeaderCore<float> nominal;
  ASSERT_EQ(nominal.configure(back.arm, config), core::Status::kOk);
  core::JointVec<float> q = core::JointVec<float>::Zero();
  q[0] = 0.6f;
  q[1] = -0.4f;
  core::JointVec<float> tau_identified, tau_nominal;
  identified.gravity().torques_Nm(q, tau_identified);
  nominal.gravity().torques_Nm(q, tau_nominal);
  EXPECT_GT(std::fabs(tau_nominal[0]), 0.1f);
  EXPECT_NEAR(tau_identified[0], 2.0f * tau_nominal[0], 1e-5f);
}

TEST(CalibrationBlobIo, FilesRoundTripAndRefusalsAreNamed) {
  const CalibrationData d = leader_data();
  const std::string path = ::testing::TempDir() + "/calibration_blob_test.blob";
  std::string error;
  ASSERT_TRUE(host::write_calibration_blob_file(path, d, error)) << error;
  host::BlobFileResult r = host::read_calibration_blob_file(path);
  ASSERT_TRUE(r.read_ok) << r.error;
  ASSERT_EQ(r.status, BlobStatus::kOk) << r.error;
  expect_same(d, r.data);

  Bytes b = r.bytes;
  put_f32(b, joint_at(3, layout::kNeutral), 0.5f);
  ASSERT_TRUE(core::reseal_calibration_blob(b));
  {
    std::FILE* f = std::fopen(path.c_str(), "wb");
    ASSERT_NE(f, nullptr);
    std::fwrite(b.data(), 1, b.size(), f);
    std::fclose(f);
  }
  r = host::read_calibration_blob_file(path);
  EXPECT_TRUE(r.read_ok);
  EXPECT_EQ(r.status, BlobStatus::kNeutralOutsideLimits);
  EXPECT_NE(r.error.find("joint 4: neutral posture outside the joint limits"), std::string::npos) << r.error;
  EXPECT_FALSE(host::read_calibration_blob_file(path + ".missing").read_ok);
}

TEST(CalibrationBlobIo, BuilderRefusesWhatTheFirmwareWould) {
  host::CalibrationBlobOptions o;
  o.neutral_rad = {0, 0, 0};
  host::CalibrationBuildResult r = host::calibration_data_from_urdf(kLeaderUrdf, o);
  EXPECT_FALSE(r.ok);
  EXPECT_NE(r.error.find("has 3 value(s) but the arm has 8 joints"), std::string::npos) << r.error;
  o.neutral_rad = {0, 0, 0, 0.5, 0, 0, 0, 0};  // joint 4's upper limit is 0.1
  r = host::calibration_data_from_urdf(kLeaderUrdf, o);
  EXPECT_FALSE(r.ok);
  EXPECT_NE(r.error.find("joint 4 (joint4): neutral posture outside"), std::string::npos) << r.error;
  o.neutral_rad = {0.5, 0, 0, 0, 0, 0, 0, 0};
  r = host::calibration_data_from_urdf(kLeaderUrdf, o);
  ASSERT_TRUE(r.ok) << r.error;
  ASSERT_FALSE(r.notes.empty());
  EXPECT_NE(r.notes[0].find("not gravity neutral"), std::string::npos) << r.notes[0];
  o.servo_model_number = 9999;
  EXPECT_FALSE(host::calibration_data_from_urdf(kLeaderUrdf, o).ok);
}

TEST(CalibrationBlobIo, CppHeaderCarriesTheBytes) {
  const Bytes b = encode(leader_data());
  const std::string header = host::calibration_blob_cpp_header(b, "kTestBlob", "airec calib blob ...");
  EXPECT_NE(header.find("std::array<std::uint8_t, 1676> kTestBlob = {"), std::string::npos);
  EXPECT_NE(header.find("    0x41, 0x49, 0x43, 0x42, 0x01, 0x00, 0x00, 0x00,"), std::string::npos);
  EXPECT_NE(header.find("airec calib blob ..."), std::string::npos);
}

}  // namespace
}  // namespace airec
