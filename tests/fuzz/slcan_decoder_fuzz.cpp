// Fuzz target: arbitrary bytes through the slcan streaming decoder, then the first bytes reinterpreted as a
// frame through the encoder. Invariants: no crash; every frame the decoder yields is a valid CAN frame that
// re-encodes to a line decoding to the same frame; every frame the encoder accepts decodes back to itself.
#include <algorithm>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>

#include "bridge/slcan_codec.hpp"
#include "fuzz_harness.hpp"

using namespace airec;
using namespace airec::host::bridge;

using airec::fuzz::require;

namespace {

bool same(const hal::CanFrame& a, const hal::CanFrame& b) {
  return a.id == b.id && a.extended == b.extended && a.fd == b.fd && a.bit_rate_switch == b.bit_rate_switch &&
         a.length_bytes == b.length_bytes && std::memcmp(a.data.data(), b.data.data(), a.length_bytes) == 0;
}

// Encodes `f` and decodes the line: must give `f` back.
void round_trip(const hal::CanFrame& f) {
  std::array<char, kSlcanMaxLineBytes> line{};
  const std::size_t n = encode_slcan_frame(f, line);
  require(n > 0, "a valid frame encodes");
  SlcanDecoder d;
  SlcanEvent e;
  int events = 0;
  for (std::size_t i = 0; i < n; ++i)
    if (d.push(static_cast<std::uint8_t>(line[i]), e)) ++events;
  require(events == 1 && e.kind == SlcanEventKind::kFrame, "an encoded line decodes to one frame");
  require(same(e.frame, f), "the decoded frame equals the encoded one");
}
}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  SlcanDecoder decoder;
  SlcanEvent e;
  for (std::size_t i = 0; i < size; ++i) {
    if (!decoder.push(data[i], e)) continue;
    if (e.kind == SlcanEventKind::kFrame) {
      require(e.frame.extended ? e.frame.id <= 0x1FFFFFFF : e.frame.id <= 0x7FF, "decoded id in range");
      require(hal::is_valid_length(e.frame.fd, e.frame.length_bytes), "decoded length valid");
      require(!e.frame.bit_rate_switch || e.frame.fd, "BRS only with FD");
      round_trip(e.frame);
    }
    require(e.kind != SlcanEventKind::kBadLine || e.error != SlcanLineError::kNone, "a bad line says why");
  }
  if (size >= 6) {  // the input as a frame: flags, id, length, data
    hal::CanFrame f;
    f.extended = data[0] & 1;
    f.fd = data[0] & 2;
    f.bit_rate_switch = f.fd && (data[0] & 4);
    std::uint32_t id = 0;
    std::memcpy(&id, data + 1, 4);
    f.id = id & (f.extended ? 0x1FFFFFFFu : 0x7FFu);
    f.length_bytes = slcan_dlc_to_length(f.fd ? data[5] & 0xF : data[5] % 9);
    const std::size_t n = std::min<std::size_t>(size - 6, f.length_bytes);
    std::memcpy(f.data.data(), data + 6, n);
    round_trip(f);
  }
  return 0;
}
