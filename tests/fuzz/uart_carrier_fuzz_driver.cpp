// A main() for uart_carrier_fuzz.cpp without libFuzzer: streams of valid carrier records, mutated (flips,
// deletions, inserted zeros), plus noise. Arguments: [inputs (default 20000)] [seed].
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <vector>

#include "airec/link/uart_carrier.hpp"
#include "fuzz_harness.hpp"

int main(int argc, char** argv) {
  using namespace airec;
  const long inputs = airec::fuzz::input_count(argc, argv, 20000);
  airec::fuzz::Xorshift64 rng(airec::fuzz::seed_argument(argc, argv, 0x2545F4914F6CDD1Dull));
  for (long i = 0; i < inputs; ++i) {
    std::vector<std::uint8_t> stream;
    for (int k = 0; k < 4; ++k) {
      hal::CanFrame f;
      f.fd = rng.next_u64() % 2;
      f.length_bytes = f.fd ? 64 : static_cast<std::uint8_t>(rng.next_u64() % 9);
      f.id = static_cast<std::uint32_t>(rng.next_u64() % 0x800);
      for (std::size_t b = 0; b < f.length_bytes; ++b)
        f.data[b] = static_cast<std::uint8_t>(rng.next_u64() % 4 ? rng.next_u64() : 0);
      std::array<std::uint8_t, link::kCarrierFrameMaxBytes> buf{};
      const std::size_t n = link::encode_carrier_frame(f, buf);
      stream.insert(stream.end(), buf.begin(), buf.begin() + static_cast<long>(n));
    }
    for (int m = static_cast<int>(rng.next_u64() % 4); m > 0 && !stream.empty(); --m) {
      const std::size_t at = rng.next_u64() % stream.size();
      switch (rng.next_u64() % 3) {
        case 0:
          stream[at] ^= static_cast<std::uint8_t>(1u << (rng.next_u64() % 8));
          break;
        case 1:
          stream.erase(stream.begin() + static_cast<long>(at));
          break;
        default:
          stream.insert(stream.begin() + static_cast<long>(at), 0);
          break;
      }
    }
    LLVMFuzzerTestOneInput(stream.data(), stream.size());
  }
  std::printf("uart_carrier_fuzz: %ld inputs, all invariants held\n", inputs);
  return 0;
}
