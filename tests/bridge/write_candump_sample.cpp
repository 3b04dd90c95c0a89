// Writes a candump log through CandumpLogWriter (the bridge's real path) with one frame of every kind the
// bridge can log — classic, extended, CAN FD with and without BRS (every FD length), ESI, remote, error —
// and, beside it, the expectation file the independent readers are checked against: one frame a line,
//   channel time_us id extended fd brs esi remote error dlc data_hex
// (flags 0/1, id and data in hex, data "-" when empty). Usage: write_candump_sample LOG EXPECTATIONS
#include <cstdint>
#include <cstdio>
#include <fstream>
#include <string>
#include <vector>

#include "bridge/candump_log.hpp"

namespace {

using airec::hal::CanFrame;
using airec::host::bridge::CandumpFrameKind;
using airec::host::bridge::CandumpLogWriter;

struct Sample {
  int interface_index;
  std::uint64_t time_ns;
  CandumpFrameKind kind;
  CanFrame frame;
};

CanFrame make(std::uint32_t id, bool extended, bool fd, bool brs, std::uint8_t len, std::uint8_t seed) {
  CanFrame f;
  f.id = id;
  f.extended = extended;
  f.fd = fd;
  f.bit_rate_switch = brs;
  f.length_bytes = len;
  for (std::size_t i = 0; i < len; ++i) f.data[i] = static_cast<std::uint8_t>(seed * 31 + i * 7);
  return f;
}

}  // namespace

int main(int argc, char** argv) {
  if (argc != 3) {
    std::fprintf(stderr, "usage: %s LOG EXPECTATIONS\n", argv[0]);
    return 2;
  }
  const std::vector<std::string> names{"can0", "slcan1"};
  std::vector<Sample> samples;
  // A µs-resolution wall-clock time in 2026 with sub-µs noise the log must truncate.
  std::uint64_t t = 1'781'000'000'123'456'789ull;
  auto add = [&](int iface, CandumpFrameKind kind, CanFrame f) {
    samples.push_back({iface, t, kind, f});
    t += 1'234'567;  // 1.234567 ms
  };
  std::uint8_t seed = 1;
  add(0, CandumpFrameKind::kData, make(0x123, false, false, false, 4, seed++));
  add(1, CandumpFrameKind::kData, make(0x000, false, false, false, 0, seed++));
  add(0, CandumpFrameKind::kData, make(0x7FF, false, false, false, 8, seed++));
  add(1, CandumpFrameKind::kData, make(0x1ABCDEF5, true, false, false, 8, seed++));
  add(0, CandumpFrameKind::kData, make(0x00000042, true, false, false, 2, seed++));  // extended, small id
  for (std::uint8_t len : {0, 1, 8, 12, 16, 20, 24, 32, 48, 64}) {
    add(0, CandumpFrameKind::kData, make(0x200u + len, false, true, false, len, seed++));
    add(1, CandumpFrameKind::kData, make(0x18DAF100u + len, true, true, true, len, seed++));
  }
  add(0, CandumpFrameKind::kRemote, make(0x321, false, false, false, 0, 0));
  add(1, CandumpFrameKind::kRemote, make(0x1F000001, true, false, false, 6, 0));
  CanFrame bus_error = make(0x080, false, false, false, 8, 0);  // CAN_ERR_BUSERROR class, 8 zero bytes
  bus_error.data.fill(0);
  add(0, CandumpFrameKind::kError, bus_error);

  {
    CandumpLogWriter writer(argv[1], names, 64);
    for (const auto& s : samples)
      if (!writer.log(s.time_ns, s.interface_index, s.frame, s.kind)) {
        std::fprintf(stderr, "ring refused a frame\n");
        return 1;
      }
    writer.close();
    if (writer.write_failures() != 0) {
      std::fprintf(stderr, "%s\n", writer.write_error().c_str());
      return 1;
    }
  }
  std::ofstream exp(argv[2]);
  for (const auto& s : samples) {
    const CanFrame& f = s.frame;
    char head[160];
    std::snprintf(head, sizeof head, "%s %llu %X %d %d %d %d %d %d %u ", names[s.interface_index].c_str(),
                  static_cast<unsigned long long>(s.time_ns / 1000), f.id,
                  s.kind == CandumpFrameKind::kError ? 0 : f.extended, f.fd, f.bit_rate_switch, 0,
                  s.kind == CandumpFrameKind::kRemote, s.kind == CandumpFrameKind::kError, f.length_bytes);
    exp << head;
    if (s.kind == CandumpFrameKind::kRemote || f.length_bytes == 0) {
      exp << "-";
    } else {
      for (std::size_t i = 0; i < f.length_bytes; ++i) {
        char hex[3];
        std::snprintf(hex, sizeof hex, "%02X", f.data[i]);
        exp << hex;
      }
    }
    exp << "\n";
  }
  std::printf("wrote %zu frames to %s\n", samples.size(), argv[1]);
  return exp ? 0 : 1;
}
