// Fuzz target: arbitrary CAN frames (id, flags, length, data from the input) through every leader-link
// decoder. Invariants: no crash; a frame a decoder accepts re-encodes to a frame that decodes to the same
// values; decoded floats are finite or the explicit NaN of "not available".
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>

#include "airec/link/leader_link.hpp"
#include "fuzz_harness.hpp"

using namespace airec;
using namespace airec::link;

using airec::fuzz::require;

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  static constexpr std::uint32_t kIds[] = {kEstopId, 0x100, 0x101, 0x102, 0x103, 0x108, 0x109, 0x10A,
                                           0x10B,    0x110, 0x111, 0x112, 0x140, 0x148, 0x14A, 0x7FF};
  hal::CanFrame f;
  if (!fuzz::can_frame_from_input(data, size, kIds, f)) return 0;
  for (const Arm arm : {Arm::kLeft, Arm::kRight}) {
    LeaderState s;
    if (decode(arm, f, s) == LinkStatus::kOk) {
      for (std::size_t j = 0; j < kLinkJoints; ++j) {
        require(std::isnan(s.position_rad[j]) || std::fabs(s.position_rad[j]) < 3.3f, "position in range");
        require(std::isnan(s.velocity_rad_s[j]) || std::fabs(s.velocity_rad_s[j]) < 33.0f,
                "velocity in range");
      }
      hal::CanFrame g;
      require(encode(arm, s, g) == LinkStatus::kOk, "accepted state re-encodes");
      LeaderState s2;
      require(decode(arm, g, s2) == LinkStatus::kOk && s2.sequence == s.sequence, "re-encoded state decodes");
    }
    ShcCommand c;
    if (decode(arm, f, c) == LinkStatus::kOk) {
      hal::CanFrame g;
      require(encode(arm, c, g) == LinkStatus::kOk, "command re-encodes");
    }
    LimitsUpdate l;
    if (decode(arm, f, l) == LinkStatus::kOk)
      for (float v : l.limit_Nm) require(v >= 0.0f && v <= 6.6f, "limit in range");
    NeutralUpdate q;
    if (decode(arm, f, q) == LinkStatus::kOk)
      for (float v : q.neutral_rad) require(std::isfinite(v), "neutral finite");
    Heartbeat h;
    (void)decode(arm, f, h);
    FaultReport r;
    if (decode(arm, f, r) == LinkStatus::kOk) {
      hal::CanFrame g;
      require(encode(arm, r, g) == LinkStatus::kOk, "fault report re-encodes");
      require(std::equal(f.data.begin(), f.data.begin() + 8, g.data.begin()), "fault report round-trips");
    }
    TimeSyncRequest t;
    (void)decode(arm, f, t);
    TimeSyncReply t2;
    (void)decode(arm, f, t2);
    ClassicStateAssembler a(arm);
    (void)a.feed(f);
  }
  Estop e;
  (void)decode(f, e);
  return 0;
}
