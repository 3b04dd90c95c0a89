// A main() for calibration_blob_fuzz.cpp without libFuzzer: deterministic mutations of valid blobs (the
// shipped leader arm, and random arms of 1..8 joints) run through the target. Mutations: bit flips, byte and
// field overwrites (floats set to NaN, Inf, huge, negative, zero; counts, IDs, flags), truncation and
// extension, size and joint-count fields; half of the inputs get their CRC fixed up afterwards so that the
// content rules, not just the CRC, are what refuses them. Prints how often each status came out and fails if
// the mutations never reached the deep rules (a driver that only exercises the CRC check proves little).
// Arguments: [inputs (default 100000, about a second)] [seed (default 1)].
#include <array>
#include <bit>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <random>
#include <vector>

#include "../support/test_arms.hpp"
#include "airec/core/calibration_blob.hpp"
#include "calibration/calibration_blob_io.hpp"
#include "fuzz_harness.hpp"

namespace {

using airec::core::BlobStatus;
using Bytes = std::vector<std::uint8_t>;
namespace layout = airec::core::blob_layout;

using Xorshift = airec::fuzz::Xorshift64;

void put_u32(Bytes& b, std::size_t at, std::uint32_t v) {
  for (std::size_t i = 0; i < 4 && at + i < b.size(); ++i)
    b[at + i] = static_cast<std::uint8_t>(v >> (8 * i));
}

// Values that sit on the rules' edges.
float tricky_float(Xorshift& rng) {
  static constexpr std::array<float, 14> kValues = {0.0f,   -0.0f, 1.0f,     -1.0f, 1e-40f, 1e30f, -1e30f,
                                                    100.0f, 1e-3f, 9.99e-4f, 4.1f,  12.6f,  0.5f,  -3.0f};
  switch (rng.below(4)) {
    case 0:
      return std::bit_cast<float>(0x7FC00000u | rng.below(0x400000));  // NaN
    case 1:
      return rng.below(2) == 0 ? std::bit_cast<float>(0x7F800000u) : std::bit_cast<float>(0xFF800000u);
    default:
      return kValues[rng.below(kValues.size())];
  }
}

Bytes mutate(const Bytes& seed, Xorshift& rng) {
  Bytes b = seed;
  const int mutations = 1 + static_cast<int>(rng.below(3));
  for (int m = 0; m < mutations && !b.empty(); ++m) {
    const std::size_t at = rng.below(b.size());
    switch (rng.below(9)) {
      case 0:  // a bit flip
        b[at] = static_cast<std::uint8_t>(b[at] ^ (1u << rng.below(8)));
        break;
      case 1:  // a byte overwrite
        b[at] = static_cast<std::uint8_t>(rng.next());
        break;
      case 2:  // a float field (4-aligned from the start) set to an edge value
        put_u32(b, at & ~std::size_t{3}, std::bit_cast<std::uint32_t>(tricky_float(rng)));
        break;
      case 3:  // truncation
        b.resize(at);
        break;
      case 4:  // extension
        b.resize(b.size() + 1 + rng.below(300), static_cast<std::uint8_t>(rng.next()));
        break;
      case 5:  // the size field: a nearby or random value
        put_u32(b, layout::kTotalSize,
                rng.below(2) == 0 ? static_cast<std::uint32_t>(b.size() + rng.below(5) - 2) : rng.next());
        break;
      case 6:  // the joint count
        if (b.size() > layout::kJointCount) b[layout::kJointCount] = static_cast<std::uint8_t>(rng.below(11));
        break;
      case 7: {  // a joint's servo ID, model or flags
        const std::size_t joint = layout::kFirstJoint + layout::kJointBytes * rng.below(8);
        const std::size_t field = layout::kShcEnabled + rng.below(layout::kJointBytes - layout::kShcEnabled);
        if (joint + field < b.size())
          b[joint + field] = static_cast<std::uint8_t>(rng.below(4) == 0 ? rng.next() : rng.below(3));
        break;
      }
      default:  // the size consistent with a truncated joint list
        if (b.size() > layout::kFirstJoint + layout::kJointBytes) {
          b.resize(airec::core::calibration_blob_size_bytes(1 + static_cast<int>(rng.below(8))));
          put_u32(b, layout::kTotalSize, static_cast<std::uint32_t>(b.size()));
        }
    }
  }
  return b;
}

Bytes encode(const airec::core::CalibrationData& d) {
  BlobStatus status = BlobStatus::kOk;
  Bytes b = airec::host::encode_calibration_blob_bytes(d, status);
  if (status != BlobStatus::kOk) {
    std::fprintf(stderr, "FAIL: a seed blob does not encode: %s\n", airec::core::to_string(status));
    std::exit(1);
  }
  return b;
}

std::vector<Bytes> seed_blobs() {
  std::vector<Bytes> seeds;
  airec::host::CalibrationBlobOptions o;
  o.gravity_feedforward = true;
  const auto leader = airec::host::calibration_data_from_urdf(AIREC_MODELS_DIR "/leader_arm.urdf", o);
  if (!leader.ok) {
    std::fprintf(stderr, "FAIL: %s\n", leader.error.c_str());
    std::exit(1);
  }
  seeds.push_back(encode(leader.data));
  std::mt19937_64 rng(20261212);
  for (int n = 1; n <= 8; ++n) {
    airec::test::RandomUrdfOptions ro;
    ro.joint_count = n;
    const auto loaded = airec::host::load_urdf_arm_string(airec::test::random_urdf(rng, ro));
    airec::host::CalibrationBlobOptions options;
    options.limit_shift_alpha = n % 2 == 0 ? 1.0 : 0.0;
    options.created_serial = static_cast<std::uint64_t>(n);
    const auto built = airec::host::calibration_data_from_arm(loaded.arm, options);
    if (!loaded.ok || !built.ok) {
      std::fprintf(stderr, "FAIL: random arm of %d joints: %s%s\n", n, loaded.error.c_str(),
                   built.error.c_str());
      std::exit(1);
    }
    seeds.push_back(encode(built.data));
  }
  return seeds;
}

}  // namespace

int main(int argc, char** argv) {
  const long inputs = airec::fuzz::input_count(argc, argv, 100000);
  Xorshift rng(airec::fuzz::seed_argument(argc, argv, 1));
  const std::vector<Bytes> seeds = seed_blobs();
  std::array<long, 32> histogram{};
  for (long i = 0; i < inputs; ++i) {
    Bytes b = mutate(seeds[static_cast<std::size_t>(i) % seeds.size()], rng);
    if (i % 2 == 0) airec::core::reseal_calibration_blob(b);
    airec::core::CalibrationData data;
    const BlobStatus status = airec::core::decode_calibration_blob(b, data);
    ++histogram[static_cast<std::size_t>(status) % histogram.size()];
    LLVMFuzzerTestOneInput(b.data(), b.size());
  }
  // The unmutated seeds are accepted, or the target is not reaching the accepting path.
  for (const Bytes& s : seeds) {
    airec::core::CalibrationData data;
    if (airec::core::decode_calibration_blob(s, data) != BlobStatus::kOk) {
      std::fprintf(stderr, "FAIL: a seed blob is refused\n");
      return 1;
    }
    LLVMFuzzerTestOneInput(s.data(), s.size());
  }
  std::printf("calibration_blob_fuzz: %ld mutated inputs, no crash; statuses:\n", inputs);
  int deep_statuses = 0;
  for (std::size_t s = 0; s <= static_cast<std::size_t>(BlobStatus::kBufferTooSmall); ++s) {
    if (histogram[s] == 0) continue;
    std::printf("  %6ld  %s\n", histogram[s], airec::core::to_string(static_cast<BlobStatus>(s)));
    if (s >= static_cast<std::size_t>(BlobStatus::kJointCountOutOfRange)) ++deep_statuses;
  }
  // Past the CRC, the mutations above reach most of the content rules; fewer than 8 distinct ones means the
  // driver lost its way (e.g. a layout change that the edits no longer hit).
  if (deep_statuses < 8) {
    std::fprintf(stderr, "FAIL: only %d content-rule statuses reached\n", deep_statuses);
    return 1;
  }
  return 0;
}
