// libFuzzer target: arbitrary bytes into the calibration blob decoder, twice per input: as given, and with
// the header repaired (magic, version, size and CRC written for the bytes as they are) so that libFuzzer
// reaches the content rules without having to guess a CRC-32. Invariants: no crash or sanitizer report; a
// refusal is a named status; an accepted blob re-encodes to the very same bytes, configures
// LeaderCore<float>, and its first tick at the neutral posture gives finite commands and Goal Currents within
// the servos' Current Limits. Built either with -fsanitize=fuzzer or with calibration_blob_fuzz_driver.cpp.
#include <array>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <span>

#include "airec/core/calibration_blob.hpp"
#include "airec/core/leader_core.hpp"
#include "fuzz_harness.hpp"

namespace {

using namespace airec::core;

// Larger than any blob, so that over-long inputs are tried too.
constexpr std::size_t kMaxInput = kCalibrationBlobMaxBytes + 64;

void check_accepted(std::span<const std::uint8_t> bytes, const CalibrationData& data) {
  FUZZ_CHECK(check_calibration_data(data) == BlobStatus::kOk);
  static std::array<std::uint8_t, kCalibrationBlobMaxBytes> again;
  const BlobEncodeResult encoded = encode_calibration_blob(data, again);
  FUZZ_CHECK(encoded.ok());
  FUZZ_CHECK(encoded.size_bytes == bytes.size());
  FUZZ_CHECK(std::memcmp(again.data(), bytes.data(), bytes.size()) == 0);

  static LeaderCoreConfig<float> config;
  config = LeaderCoreConfig<float>{};
  FUZZ_CHECK(make_leader_core_config(data, config) == BlobStatus::kOk);
  static LeaderCore<float> leader;
  FUZZ_CHECK(leader.configure(data.arm, config) == Status::kOk);
  leader.shc().set_enabled(true);
  LeaderCommand<float> command;
  const JointVec<float> dq = JointVec<float>::Zero();
  leader.step(data.shc.neutral_rad, dq, command);
  for (int i = 0; i < data.arm.joint_count; ++i) {
    const auto k = static_cast<std::size_t>(i);
    FUZZ_CHECK(std::isfinite(command.gravity_Nm[i]) && std::isfinite(command.shc.command_Nm[i]));
    const std::int16_t limit = config.actuators[k].current_limit_lsb;
    FUZZ_CHECK(command.goal_current_lsb[k] >= -limit && command.goal_current_lsb[k] <= limit);
  }
}

void run(std::span<const std::uint8_t> bytes) {
  static CalibrationData data;
  int joint = -7;
  const BlobStatus status = decode_calibration_blob(bytes, data, &joint);
  FUZZ_CHECK(to_string(status) != nullptr && std::strcmp(to_string(status), "unknown") != 0);
  FUZZ_CHECK(joint >= -1 && joint < kMaxJoints);
  FUZZ_CHECK(status != BlobStatus::kBufferTooSmall &&
             status != BlobStatus::kJointCountMismatch);  // encode only
  if (status == BlobStatus::kOk) check_accepted(bytes, data);
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size > kMaxInput) return 0;
  run(std::span<const std::uint8_t>(data, size));
  if (size < blob_layout::kHeaderBytes) return 0;
  static std::array<std::uint8_t, kMaxInput> repaired;
  std::memcpy(repaired.data(), data, size);
  for (std::size_t i = 0; i < kCalibrationBlobMagic.size(); ++i) repaired[i] = kCalibrationBlobMagic[i];
  repaired[blob_layout::kVersion] = static_cast<std::uint8_t>(kCalibrationBlobVersion);
  repaired[blob_layout::kVersion + 1] = 0;
  repaired[blob_layout::kHeaderReserved] = 0;
  repaired[blob_layout::kHeaderReserved + 1] = 0;
  for (std::size_t i = 0; i < 4; ++i)
    repaired[blob_layout::kTotalSize + i] = static_cast<std::uint8_t>(size >> (8 * i));
  const std::span<std::uint8_t> blob(repaired.data(), size);
  FUZZ_CHECK(reseal_calibration_blob(blob));
  run(blob);
  return 0;
}
