// A main() for follower_link_fuzz.cpp without libFuzzer: valid frames of every follower-link message, mutated
// (byte, length and flag changes), plus pure noise. Arguments: [inputs (default 200000)] [seed].
#include <cstdint>
#include <cstdio>
#include <vector>

#include "airec/link/follower_link.hpp"
#include "fuzz_harness.hpp"

int main(int argc, char** argv) {
  using namespace airec;
  using namespace airec::link;
  std::vector<hal::CanFrame> seeds(4);
  FollowerCommand c;
  c.channel_count = 9;
  c.target_rad.fill(0.5);
  c.current_limit_A.fill(1.0);
  encode(Arm::kLeft, c, seeds[0]);
  FollowerState s;
  s.channel_count = 9;
  encode(Arm::kRight, s, seeds[1]);
  encode(BridgeControl{BridgeControlCommand::kEngage, 1}, seeds[2]);
  RawTargetRecord r;
  r.channel_count = 9;
  encode(Arm::kRight, r, seeds[3]);
  const std::uint8_t selector[] = {1, 5, 0, 6};  // index into the target's id table
  return fuzz::can_frame_driver_main(argc, argv, "follower_link_fuzz", seeds, selector,
                                     0x9E3779B97F4A7C15ull);
}
