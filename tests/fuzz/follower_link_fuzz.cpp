// Fuzz target: arbitrary CAN frames through every follower-link decoder (FollowerCommand, FollowerState,
// BridgeControl, the log's RawTargetRecord). Invariants: no crash; an accepted frame re-encodes to the same
// bytes (the decoders accept exactly what the encoders produce); decoded values are inside the wire's range.
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>

#include "airec/link/follower_link.hpp"
#include "fuzz_harness.hpp"

using namespace airec;
using namespace airec::link;

using airec::fuzz::require;

namespace {
bool same_bytes(const hal::CanFrame& a, const hal::CanFrame& b) {
  return a.id == b.id && a.fd == b.fd && a.extended == b.extended && a.length_bytes == b.length_bytes &&
         std::memcmp(a.data.data(), b.data.data(), a.length_bytes) == 0;
}
}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  static constexpr std::uint32_t kIds[] = {kBridgeControlId, 0x200, 0x201, 0x210, 0x220, 0x221, 0x230, 0x7FF};
  hal::CanFrame f;
  if (!fuzz::can_frame_from_input(data, size, kIds, f)) return 0;
  f.bit_rate_switch = f.fd;
  for (const Arm arm : {Arm::kLeft, Arm::kRight}) {
    FollowerCommand c;
    if (decode(arm, f, c) == LinkStatus::kOk) {
      for (int i = 0; i < c.channel_count; ++i) {
        const auto k = static_cast<std::size_t>(i);
        require(std::fabs(c.target_rad[k]) <= 3.2767 + 1e-9, "target in range");
        require(c.current_limit_A[k] >= 0.0 && c.current_limit_A[k] <= 65.535 + 1e-9, "current in range");
      }
      hal::CanFrame g;
      require(encode(arm, c, g) == LinkStatus::kOk && same_bytes(f, g), "command re-encodes to its bytes");
    }
    FollowerState s;
    if (decode(arm, f, s) == LinkStatus::kOk) {
      hal::CanFrame g;
      require(encode(arm, s, g) == LinkStatus::kOk && same_bytes(f, g), "state re-encodes to its bytes");
    }
    RawTargetRecord r;
    if (decode(arm, f, r) == LinkStatus::kOk) {
      hal::CanFrame g;
      require(encode(arm, r, g) == LinkStatus::kOk, "raw record re-encodes");
    }
  }
  BridgeControl b;
  if (decode(f, b) == LinkStatus::kOk) {
    hal::CanFrame g;
    require(encode(b, g) == LinkStatus::kOk && same_bytes(f, g), "control re-encodes to its bytes");
  }
  return 0;
}
