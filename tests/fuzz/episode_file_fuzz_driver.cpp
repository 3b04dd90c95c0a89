// A main() for episode_file_fuzz.cpp without libFuzzer. The target reads its input as choices whose 0 is the
// well-formed value, so the all-zero input describes a valid episode: input i is that input with one to four
// choices changed (one or a few things wrong with the file, as damage or a foreign writer makes them), one in
// eight pure noise (everything wrong at once), plus the valid episode itself first. Arguments: [inputs
// (default 2000)] [seed].
#include <cstdint>
#include <cstdio>
#include <vector>

#include "fuzz_harness.hpp"

int main(int argc, char** argv) {
  const long inputs = airec::fuzz::input_count(argc, argv, 2000);
  airec::fuzz::Xorshift64 rng(airec::fuzz::seed_argument(argc, argv, 20261222));
  // Longer than the target reads (about 120 choices): the rest is never used.
  constexpr std::size_t kInputBytes = 192;
  for (long i = 0; i < inputs; ++i) {
    std::vector<std::uint8_t> in(kInputBytes, 0);
    if (i > 0) {
      const int mutations = 1 + static_cast<int>(rng.next_u64() % 4);
      for (int m = 0; m < mutations; ++m) in[rng.next_u64() % in.size()] = rng.byte();
      if (rng.next_u64() % 8 == 0)
        for (auto& b : in) b = rng.byte();
    }
    LLVMFuzzerTestOneInput(in.data(), in.size());
  }
  std::printf("episode_file_fuzz: %ld inputs, all invariants held\n", inputs);
  return 0;
}
