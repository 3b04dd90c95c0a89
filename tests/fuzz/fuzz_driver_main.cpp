// A main() for the Dynamixel fuzz targets when libFuzzer is not there (gcc, or a plain bounded CI test): runs
// the target's LLVMFuzzerTestOneInput over a fixed number of deterministic inputs. Inputs are not just noise:
// they are valid packets of every kind this codec encodes (instructions, stuffed status packets, Fast
// Sync/Bulk Read replies, the e-manual's examples), strung together with noise and then mutated — bit flips,
// byte changes, insertions, deletions, truncation, duplicated ranges, stray headers — so that the deep paths
// are reached without coverage feedback. Link with exactly one target:
//   g++ -std=c++20 -Icommon/include common/src/dxl/*.cpp tests/fuzz/dxl_receiver_fuzz.cpp
//       tests/fuzz/fuzz_driver_main.cpp -o dxl_receiver_fuzz_driver && ./dxl_receiver_fuzz_driver 20000 1
// Arguments: [inputs (default 100000, about a second)] [seed (default 1)]. Any further arguments are files
// run as inputs first (e.g. crash files libFuzzer wrote), so a finding can be replayed under gcc.
#include <algorithm>
#include <array>
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <iterator>
#include <vector>

#include "airec/dxl/packet.hpp"
#include "fuzz_harness.hpp"

namespace {

using namespace airec::dxl;
using Bytes = std::vector<std::uint8_t>;

constexpr std::size_t kMaxInputBytes = 4096;

using Xorshift = airec::fuzz::Xorshift64;

// Bytes that make stuffing, false headers and near misses likely.
std::uint8_t tricky_byte(Xorshift& rng) {
  static constexpr std::array<std::uint8_t, 6> kTricky{0xFF, 0xFF, 0xFD, 0x00, 0x55, 0xFE};
  return rng.below(3) == 0 ? rng.byte() : kTricky[rng.below(kTricky.size())];
}

Bytes random_data(Xorshift& rng, std::size_t max_size) {
  Bytes data(1 + rng.below(static_cast<std::uint32_t>(max_size)));
  for (auto& byte : data) byte = tricky_byte(rng);
  return data;
}

std::uint8_t servo_id(Xorshift& rng) {
  return static_cast<std::uint8_t>(rng.below(kMaxServoId + 1));
}

// Distinct IDs, as the multi-servo encoders require.
Bytes distinct_ids(Xorshift& rng, std::size_t count) {
  Bytes ids;
  std::uint8_t next = static_cast<std::uint8_t>(rng.below(100));
  for (std::size_t i = 0; i < count; ++i) {
    ids.push_back(next);
    next = static_cast<std::uint8_t>(next + 1 + rng.below(10));
  }
  return ids;
}

Bytes encoded(EncodeResult result, const std::array<std::uint8_t, kMaxPacketBytes>& out) {
  if (!result.ok()) return {};
  return Bytes(out.begin(), out.begin() + static_cast<std::ptrdiff_t>(result.size_bytes));
}

// One valid packet of a randomly chosen kind.
Bytes valid_packet(Xorshift& rng) {
  std::array<std::uint8_t, kMaxPacketBytes> out{};
  const auto address = static_cast<std::uint16_t>(rng.below(3) == 0 ? 0xFFFF : rng.below(700));
  const std::size_t servos = 1 + rng.below(8);
  switch (rng.below(14)) {
    case 0:
      return encoded(encode_ping(servo_id(rng), out), out);
    case 1:
      return encoded(encode_read(servo_id(rng), address, static_cast<std::uint16_t>(1 + rng.below(64)), out),
                     out);
    case 2: {
      const Bytes data = random_data(rng, 64);
      return encoded(encode_write(servo_id(rng), address, data, out), out);
    }
    case 3: {
      const Bytes data = random_data(rng, 16);
      return encoded(encode_reg_write(servo_id(rng), address, data, out), out);
    }
    case 4:
      return encoded(encode_action(servo_id(rng), out), out);
    case 5:
      return encoded(encode_clear_multi_turn(servo_id(rng), out), out);
    case 6: {
      const Bytes ids = distinct_ids(rng, servos);
      const auto length = static_cast<std::uint16_t>(1 + rng.below(16));
      return rng.below(2) == 0 ? encoded(encode_sync_read(address, length, ids, out), out)
                               : encoded(encode_fast_sync_read(address, length, ids, out), out);
    }
    case 7: {
      const Bytes ids = distinct_ids(rng, servos);
      const auto length = static_cast<std::uint16_t>(1 + rng.below(8));
      std::vector<Bytes> data(servos);
      std::vector<SyncWriteEntry> entries;
      for (std::size_t i = 0; i < servos; ++i) {
        data[i].resize(length);
        for (auto& byte : data[i]) byte = tricky_byte(rng);
        entries.push_back(SyncWriteEntry{ids[i], data[i]});
      }
      return encoded(encode_sync_write(address, length, entries, out), out);
    }
    case 8: {
      const Bytes ids = distinct_ids(rng, servos);
      std::vector<BulkReadEntry> entries;
      for (const std::uint8_t id : ids) {
        entries.push_back(BulkReadEntry{id, static_cast<std::uint16_t>(rng.below(700)),
                                        static_cast<std::uint16_t>(1 + rng.below(16))});
      }
      return rng.below(2) == 0 ? encoded(encode_bulk_read(entries, out), out)
                               : encoded(encode_fast_bulk_read(entries, out), out);
    }
    case 9: {
      const Bytes ids = distinct_ids(rng, servos);
      std::vector<Bytes> data(servos);
      std::vector<BulkWriteEntry> entries;
      for (std::size_t i = 0; i < servos; ++i) {
        data[i] = random_data(rng, 8);
        entries.push_back(BulkWriteEntry{ids[i], static_cast<std::uint16_t>(rng.below(700)), data[i]});
      }
      return encoded(encode_bulk_write(entries, out), out);
    }
    case 10:
    case 11: {
      const Bytes params = rng.below(4) == 0 ? Bytes{} : random_data(rng, 48);
      return encoded(encode_status(servo_id(rng), rng.below(4) == 0 ? rng.byte() : 0, params, out), out);
    }
    case 12: {
      const Bytes ids = distinct_ids(rng, servos);
      const std::size_t length = 1 + rng.below(12);
      const bool bulk = rng.below(2) == 0;  // Fast Bulk Read: each servo its own length
      std::vector<Bytes> data(servos);
      std::vector<FastReadSegment> segments;
      for (std::size_t i = 0; i < servos; ++i) {
        data[i].resize(bulk ? 1 + rng.below(12) : length);
        for (auto& byte : data[i]) byte = tricky_byte(rng);
        segments.push_back(
            FastReadSegment{ids[i], rng.below(5) == 0 ? rng.byte() : std::uint8_t{0}, data[i]});
      }
      return encoded(encode_fast_read_reply(segments, out), out);
    }
    default: {
      // e-manual examples: Fast Sync Read reply and Read status (emanual.robotis.com/docs/en/dxl/protocol2/).
      static const Bytes kFastSyncReadReply{0xFF, 0xFF, 0xFD, 0x00, 0xFE, 0x19, 0x00, 0x55, 0x00, 0x03, 0xA6,
                                            0x00, 0x00, 0x00, 0x84, 0x08, 0x00, 0x07, 0x1F, 0x08, 0x00, 0x00,
                                            0x16, 0xCA, 0x00, 0x04, 0xFF, 0x03, 0x00, 0x00, 0xD1, 0x9E};
      static const Bytes kReadStatus{0xFF, 0xFF, 0xFD, 0x00, 0x01, 0x08, 0x00, 0x55,
                                     0x00, 0xA6, 0x00, 0x00, 0x00, 0x8C, 0xC0};
      return rng.below(2) == 0 ? kFastSyncReadReply : kReadStatus;
    }
  }
}

void mutate(Xorshift& rng, Bytes& bytes) {
  if (bytes.empty()) bytes.push_back(rng.byte());
  const auto at = [&rng, &bytes]() {
    return static_cast<std::ptrdiff_t>(rng.below(static_cast<std::uint32_t>(bytes.size())));
  };
  switch (rng.below(8)) {
    case 0:
      bytes[static_cast<std::size_t>(at())] ^= static_cast<std::uint8_t>(1u << rng.below(8));
      break;
    case 1:
      bytes[static_cast<std::size_t>(at())] = tricky_byte(rng);
      break;
    case 2:
      bytes.insert(bytes.begin() + at(), tricky_byte(rng));
      break;
    case 3:
      bytes.erase(bytes.begin() + at());
      break;
    case 4:
      bytes.resize(static_cast<std::size_t>(at()));
      break;  // truncate
    case 5: {
      const std::ptrdiff_t from = at();
      const std::ptrdiff_t length =
          std::min<std::ptrdiff_t>(1 + rng.below(16), static_cast<std::ptrdiff_t>(bytes.size()) - from);
      const Bytes copy(bytes.begin() + from, bytes.begin() + from + length);
      bytes.insert(bytes.begin() + at(), copy.begin(), copy.end());
      break;
    }
    case 6: {
      // A stray header, optionally with a plausible ID, LEN and INST after it.
      Bytes header{0xFF, 0xFF, 0xFD, 0x00};
      if (rng.below(2) == 0) {
        header.insert(header.end(),
                      {servo_id(rng), rng.byte(), static_cast<std::uint8_t>(rng.below(2)), 0x55});
      }
      bytes.insert(bytes.begin() + at(), header.begin(), header.end());
      break;
    }
    default: {
      // Rewrite a LEN field: the commonest way for a packet to lie about itself.
      if (bytes.size() > 6) {
        bytes[5] = rng.byte();
        bytes[6] = static_cast<std::uint8_t>(rng.below(5));
      }
      break;
    }
  }
}

Bytes make_input(Xorshift& rng) {
  // Byte 0 is the control byte of both targets; half the time its low nibble is 0 (receiver: no pauses;
  // status decoder: no rewriting of LEN and CRC), so that the packets as sent are exercised as often as the
  // variations.
  Bytes input{static_cast<std::uint8_t>(rng.byte() & (rng.below(2) == 0 ? 0xF0u : 0xFFu))};
  const std::size_t parts = 1 + rng.below(rng.below(4) == 0 ? 12 : 2);
  for (std::size_t part = 0; part < parts; ++part) {
    const std::size_t noise = rng.below(3) == 0 ? rng.below(16) : 0;
    for (std::size_t i = 0; i < noise; ++i) input.push_back(tricky_byte(rng));
    Bytes packet = valid_packet(rng);
    const std::size_t mutations = rng.below(3) == 0 ? 0 : 1 + rng.below(3);
    for (std::size_t i = 0; i < mutations; ++i) mutate(rng, packet);
    input.insert(input.end(), packet.begin(), packet.end());
    if (input.size() > kMaxInputBytes) break;
  }
  if (input.size() > kMaxInputBytes) input.resize(kMaxInputBytes);
  return input;
}

}  // namespace

int main(int argc, char** argv) {
  const long inputs = airec::fuzz::input_count(argc, argv, 100000);
  const unsigned long long seed = airec::fuzz::seed_argument(argc, argv, 1);
  for (int i = 3; i < argc; ++i) {
    std::ifstream file(argv[i], std::ios::binary);
    const Bytes bytes((std::istreambuf_iterator<char>(file)), std::istreambuf_iterator<char>());
    LLVMFuzzerTestOneInput(bytes.data(), bytes.size());
    std::printf("ran %s (%zu bytes)\n", argv[i], bytes.size());
  }
  Xorshift rng(seed);
  std::size_t total_bytes = 0;
  for (long i = 0; i < inputs; ++i) {
    const Bytes input = make_input(rng);
    total_bytes += input.size();
    LLVMFuzzerTestOneInput(input.data(), input.size());
  }
  std::printf("fuzz driver: %ld inputs (%zu bytes) from seed %llu, all invariants held\n", inputs,
              total_bytes, seed);
  return 0;
}
