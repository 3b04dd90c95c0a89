// Fuzz target: arbitrary bytes as one candump log line. Invariants: no crash; a line the parser accepts
// formats to a line that parses to the same record (time at the file's µs resolution), and the formatted
// line never exceeds kCandumpMaxLineBytes.
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string_view>

#include "bridge/candump_log.hpp"
#include "fuzz_harness.hpp"

using namespace airec;
using namespace airec::host::bridge;

using airec::fuzz::require;

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string_view line(reinterpret_cast<const char*>(data), size);
  CandumpRecord r;
  const CandumpParseResult res = parse_candump_line(line, r);
  if (!res) {
    require(res.column >= 1 && res.column <= size + 1, "error column inside the line");
    require(res.message != nullptr && res.message[0] != '\0', "an error says what");
    return 0;
  }
  std::array<char, kCandumpMaxLineBytes> out{};
  const std::size_t n = format_candump_line(r, out);
  require(n > 0 && n <= out.size(), "an accepted record formats");
  CandumpRecord again;
  require(static_cast<bool>(parse_candump_line(std::string_view(out.data(), n), again)),
          "formatted line parses");
  const hal::CanFrame& a = r.frame;
  const hal::CanFrame& b = again.frame;
  require(again.time_ns == r.time_ns / 1000 * 1000, "time survives at µs");
  require(again.kind == r.kind && again.interface_name() == r.interface_name(), "kind and interface survive");
  require(again.error_state_indicator == r.error_state_indicator, "ESI survives");
  require(a.id == b.id && a.extended == b.extended && a.fd == b.fd &&
              a.bit_rate_switch == b.bit_rate_switch && a.length_bytes == b.length_bytes,
          "frame header survives");
  require(
      r.kind == CandumpFrameKind::kRemote || std::memcmp(a.data.data(), b.data.data(), a.length_bytes) == 0,
      "data survives");
  return 0;
}
