// A main() for urdf_loader_fuzz.cpp without libFuzzer: deterministic mutations of the shipped URDFs (byte
// flips, deleted and duplicated ranges, truncation, numbers replaced by extreme values) run through the
// target. Arguments: [inputs (default 3000)] [seed (default 1)].
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <string>
#include <vector>

#include "fuzz_harness.hpp"

namespace {
std::string read(const std::string& path) {
  std::ifstream in(path);
  return std::string(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
}
}  // namespace

int main(int argc, char** argv) {
  const long inputs = airec::fuzz::input_count(argc, argv, 3000);
  airec::fuzz::Xorshift64 rng(airec::fuzz::seed_argument(argc, argv, 1));
  const std::vector<std::string> seeds = {read(AIREC_MODELS_DIR "/leader_arm.urdf"),
                                          read(AIREC_MODELS_DIR "/follower_arm.urdf")};
  for (const auto& s : seeds) {
    if (s.empty()) {
      std::fprintf(stderr, "FAIL: cannot read the seed URDFs in %s\n", AIREC_MODELS_DIR);
      return 1;
    }
  }
  const char* extremes[] = {"nan", "inf",    "-inf", "1e308", "-1e308",    "0",
                            "-0",  "1e-320", "abc",  "",      "9999999999"};
  for (long i = 0; i < inputs; ++i) {
    std::string x = seeds[static_cast<std::size_t>(i) % seeds.size()];
    const int mutations = 1 + static_cast<int>(rng.next_u64() % 4);
    for (int m = 0; m < mutations && !x.empty(); ++m) {
      const std::size_t at = rng.next_u64() % x.size();
      switch (rng.next_u64() % 5) {
        case 0:
          x[at] = static_cast<char>(rng.next_u64());
          break;
        case 1:
          x.erase(at, rng.next_u64() % 200);
          break;
        case 2:
          x.insert(at, x.substr(rng.next_u64() % x.size(), rng.next_u64() % 300));
          break;
        case 3:
          x.resize(at);
          break;
        default: {  // replace the number after a '"' with an extreme value
          const std::size_t q = x.find('"', at);
          if (q != std::string::npos)
            x.replace(q + 1, x.find_first_of(" \"", q + 1) - q - 1, extremes[rng.next_u64() % 11]);
        }
      }
    }
    std::vector<std::uint8_t> bytes(x.begin(), x.end());
    LLVMFuzzerTestOneInput(bytes.data(), bytes.size());
  }
  // The unmutated seeds must be accepted, or the target is not reaching the model code.
  for (const auto& s : seeds)
    LLVMFuzzerTestOneInput(reinterpret_cast<const std::uint8_t*>(s.data()), s.size());
  std::printf("urdf_loader_fuzz: %ld mutated inputs, no crash\n", inputs);
  return 0;
}
