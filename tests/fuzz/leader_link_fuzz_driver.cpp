// A main() for leader_link_fuzz.cpp without libFuzzer: valid frames of every message, mutated (byte changes,
// length and flag changes), plus pure noise, run through the target. Arguments: [inputs (default 200000)]
// [seed].
#include <cstdint>
#include <cstdio>
#include <vector>

#include "airec/link/leader_link.hpp"
#include "fuzz_harness.hpp"

int main(int argc, char** argv) {
  using namespace airec;
  using namespace airec::link;
  // Seeds: valid frames, laid out as the target reads its input (id selector, flags, length, data).
  std::vector<hal::CanFrame> seeds(5);
  LeaderState s;
  s.app_state = LeaderAppState::kRunning;
  encode(Arm::kLeft, s, seeds[0]);
  encode(Arm::kRight, ShcCommand{true, 1, 0xFF}, seeds[1]);
  encode(Arm::kLeft, LimitsUpdate{}, seeds[2]);
  encode(Arm::kLeft, NeutralUpdate{}, seeds[3]);
  encode(Estop{true, 1}, seeds[4]);
  const std::uint8_t selector[] = {1, 13, 6, 7, 0};  // index into the target's id table
  return fuzz::can_frame_driver_main(argc, argv, "leader_link_fuzz", seeds, selector, 88172645463325252ull);
}
