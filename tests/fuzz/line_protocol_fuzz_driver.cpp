// A main() for the text-line fuzz targets (slcan_decoder_fuzz, candump_line_fuzz) without libFuzzer: valid
// slcan lines and candump log lines of every kind, strung together and mutated (character changes towards
// hex digits and separators, insertions, deletions, truncation, duplicated ranges), plus noise, run through
// the target. Both targets get both dialects: each is the other's near-miss. Arguments: [inputs (default
// 200000)] [seed (default 1)].
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <string>
#include <vector>

#include "fuzz_harness.hpp"

namespace {

const char* const kSeeds[] = {
    "t12321122\r",
    "T1ABCDEF0111\r",
    "d7FF900112233445566778899AABB\r",
    "b7FF111\r",
    "B000000420\r",
    "D1FFFFFFFF00112233445566778899AABBCCDDEEFF00112233445566778899AABBCCDDEEFF00112233445566778899AABBCCDDEE"
    "FF"
    "00112233445566778899AABBCCDDEEFF\r",
    "r1233\r",
    "R1FFFFFFF0\r",
    "t1231AAEA5F\r",
    "\r",
    "\a",
    "z\r",
    "F24\r",
    "V1013\r",
    "(1436509052.249713) can0 123#11223344",
    "(0000000005.000001) can1 12345678#",
    "(1.000000) can0 7FF##1A0B1C2D3E4F5061728394A5B",
    "(1.5)   slcan0 0000ABCD#de.ad.be.ef R",
    "(0.000001) can0 123#R8",
    "(0.000001) can0 20000080#0000000000000000",
    "(0.000001) can0 123##5",
    "(1781000000.123456) slcan1 "
    "18DAF140##1070E151C232A31383F464D545B626970777E858C939AA1A8AFB6BDC4CBD2D9E0E7EEF5"
    "FC030A11181F262D343B424950575E656C737A81888F969DA4ABB2B9C0\n",
};
constexpr char kTricky[] = "0123456789ABCDEFabcdef#.()R \r\n\atTdDbBrRzZF_";

using Xorshift = airec::fuzz::Xorshift64;

char tricky(Xorshift& rng) {
  return rng.below(4) == 0 ? static_cast<char>(rng.below(256)) : kTricky[rng.below(sizeof kTricky - 1)];
}

}  // namespace

int main(int argc, char** argv) {
  const long inputs = airec::fuzz::input_count(argc, argv, 200000);
  Xorshift rng(airec::fuzz::seed_argument(argc, argv, 1));
  constexpr std::uint32_t kSeedCount = sizeof kSeeds / sizeof kSeeds[0];
  for (const char* s : kSeeds)
    LLVMFuzzerTestOneInput(reinterpret_cast<const std::uint8_t*>(s), std::string(s).size());
  for (long i = 0; i < inputs; ++i) {
    std::string in = kSeeds[rng.below(kSeedCount)];
    for (std::uint32_t more = rng.below(3); more > 0; --more) in += kSeeds[rng.below(kSeedCount)];
    const std::uint32_t mutations = rng.below(5);
    for (std::uint32_t m = 0; m < mutations && !in.empty(); ++m) {
      const std::size_t at = rng.below(static_cast<std::uint32_t>(in.size()));
      switch (rng.below(6)) {
        case 0:
          in[at] = tricky(rng);
          break;
        case 1:
          in.insert(at, 1, tricky(rng));
          break;
        case 2:
          in.erase(at, 1 + rng.below(4));
          break;
        case 3:
          in.resize(at);
          break;
        case 4:
          in.insert(at, in.substr(rng.below(static_cast<std::uint32_t>(in.size())), 1 + rng.below(40)));
          break;
        default:
          in.insert(at, std::string(rng.below(300), tricky(rng)));  // overlong lines
          break;
      }
    }
    if (rng.below(16) == 0)
      for (auto& c : in) c = static_cast<char>(rng.below(256));
    LLVMFuzzerTestOneInput(reinterpret_cast<const std::uint8_t*>(in.data()), in.size());
  }
  std::printf("line protocol fuzz driver: %ld inputs, all invariants held\n", inputs);
  return 0;
}
