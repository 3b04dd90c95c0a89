// A main() for follower_link_fuzz.cpp without libFuzzer: valid frames of every follower-link message, mutated
// (byte, length and flag changes), plus pure noise. Arguments: [inputs (default 200000)].
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <vector>

#include "airec/link/follower_link.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size);

int main(int argc, char** argv) {
  using namespace airec;
  using namespace airec::link;
  const long inputs = argc > 1 ? std::strtol(argv[1], nullptr, 10) : 200000;
  std::uint64_t x = 0x9E3779B97F4A7C15ull;
  auto next = [&x] {
    x ^= x << 13;
    x ^= x >> 7;
    x ^= x << 17;
    return x;
  };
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
  for (long i = 0; i < inputs; ++i) {
    const std::size_t k = static_cast<std::size_t>(i) % seeds.size();
    std::vector<std::uint8_t> in(3 + 64);
    in[0] = selector[k];
    in[1] = seeds[k].fd ? 1 : 0;
    in[2] = seeds[k].length_bytes;
    for (std::size_t b = 0; b < 64; ++b) in[3 + b] = seeds[k].data[b];
    const int mutations = static_cast<int>(next() % 4);
    for (int m = 0; m < mutations; ++m) in[next() % in.size()] = static_cast<std::uint8_t>(next());
    if (next() % 8 == 0)
      for (auto& b : in) b = static_cast<std::uint8_t>(next());
    LLVMFuzzerTestOneInput(in.data(), in.size());
  }
  std::printf("follower_link_fuzz: %ld inputs, all invariants held\n", inputs);
  return 0;
}
