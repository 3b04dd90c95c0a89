// libFuzzer target: arbitrary bytes into the Dynamixel packet decoders — parse_frame, decode_status,
// decode_instruction, the Fast Sync / Fast Bulk Read reply decoders — and through stuff/unstuff. Invariants:
// no crash or sanitizer report; on success every decoded span lies inside the buffer it claims and is no
// longer than the packet allows; a decoded packet re-encodes to one that decodes the same; unstuff(stuff(x))
// == x and a stuffed stream never contains a header.
//
// Input: byte 0 is a mode; the rest is the packet. Mode bit 0 rewrites LEN to fit the bytes given and bit 1
// the CRC (after the header is forced to FF FF FD 00 by bit 2), so that the fuzzer gets past the CRC check
// and into the code behind it; bits 3-7 size the caller's params buffer and choose the fast-reply layout
// tried.
#include <algorithm>
#include <array>
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <span>

#include "airec/dxl/crc.hpp"
#include "airec/dxl/packet.hpp"
#include "dxl_round_trip.hpp"
#include "fuzz_harness.hpp"

namespace {

using namespace airec::dxl;

constexpr std::size_t kMaxInput = 2 * kMaxPacketBytes;

using airec::fuzz::same_bytes;

bool inside(std::span<const std::uint8_t> part, std::span<const std::uint8_t> whole) {
  if (part.empty()) return true;
  return part.data() >= whole.data() && part.data() + part.size() <= whole.data() + whole.size();
}

void check_status(std::span<const std::uint8_t> packet, std::size_t small_buffer) {
  std::array<std::uint8_t, kMaxPacketBytes> params{};
  StatusPacket status;
  const Result result = decode_status(packet, params, status);
  if (result != Result::kOk) {
    FUZZ_CHECK(result != Result::kBufferTooSmall);  // a full-size buffer always suffices
    return;
  }
  FUZZ_CHECK(inside(status.params, params));
  FUZZ_CHECK(status.params.size() + kPreambleBytes + kMinStatusLength <= packet.size());

  // The same with a small buffer: either it fits and gives the same result, or it says the buffer is too
  // small.
  std::array<std::uint8_t, kMaxPacketBytes> small{};
  StatusPacket status_small;
  const Result small_result = decode_status(packet, std::span(small).first(small_buffer), status_small);
  if (status.params.size() <= small_buffer) {
    FUZZ_CHECK(small_result == Result::kOk && same_bytes(status_small.params, status.params));
  } else {
    FUZZ_CHECK(small_result == Result::kBufferTooSmall);
  }

  if (status.id == kBroadcastId) return;
  airec::fuzz::check_status_reencodes(status);
}

void check_instruction(std::span<const std::uint8_t> packet) {
  std::array<std::uint8_t, kMaxPacketBytes> params{};
  InstructionPacket instruction;
  if (decode_instruction(packet, params, instruction) != Result::kOk) return;
  FUZZ_CHECK(inside(instruction.params, params));
  FUZZ_CHECK(instruction.params.size() + kPreambleBytes + kMinInstructionLength <= packet.size());
  airec::fuzz::check_instruction_reencodes(instruction);
}

void check_entries(std::span<const std::uint8_t> packet, std::span<const FastReadEntry> entries,
                   std::span<const std::uint16_t> lengths) {
  std::size_t body = 0;
  for (std::size_t i = 0; i < entries.size(); ++i) {
    FUZZ_CHECK(inside(entries[i].data, packet));
    FUZZ_CHECK(entries[i].data.size() == lengths[i]);
    body += 2 + lengths[i] + kCrcBytes;
  }
  FUZZ_CHECK(kPreambleBytes + 1 + body == packet.size());  // ERR, ID, data, CRC per servo: the whole packet
}

void check_fast_replies(std::span<const std::uint8_t> packet, std::uint8_t mode) {
  // Fast Sync Read: a servo count and data length chosen by the mode, IDs taken from where the reply has
  // them.
  const std::size_t servos = 1 + (mode >> 5);
  const std::size_t per_servo =
      packet.size() > kPreambleBytes + 1 ? (packet.size() - kPreambleBytes - 1) / servos : 0;
  const auto data_length = static_cast<std::uint16_t>(per_servo > 4 ? per_servo - 4 : 1 + (mode & 0x07));
  std::array<std::uint8_t, 8> ids{};
  std::array<std::uint16_t, 8> lengths{};
  for (std::size_t i = 0; i < servos; ++i) {
    const std::size_t at = kInstructionIndex + 2 + i * (data_length + 4u);
    ids[i] = at < packet.size() ? packet[at] : std::uint8_t{1};
    lengths[i] = data_length;
  }
  std::array<FastReadEntry, 8> entries{};
  if (decode_fast_sync_read_reply(packet, std::span(ids).first(servos), data_length, entries) ==
      Result::kOk) {
    check_entries(packet, std::span(entries).first(servos), std::span(lengths).first(servos));
  }

  // Fast Bulk Read: lengths read from the packet's own bytes, so they vary with the input.
  std::array<BulkReadEntry, 8> request{};
  std::size_t at = kInstructionIndex + 1;
  for (std::size_t i = 0; i < servos; ++i) {
    const std::uint8_t length =
        at + 2 < packet.size() ? static_cast<std::uint8_t>(1 + packet[at + 2] % 16) : std::uint8_t{1};
    request[i] = BulkReadEntry{at + 1 < packet.size() ? packet[at + 1] : std::uint8_t{0}, 0, length};
    lengths[i] = length;
    at += 2u + length + kCrcBytes;
  }
  if (decode_fast_bulk_read_reply(packet, std::span(request).first(servos), entries) == Result::kOk) {
    check_entries(packet, std::span(entries).first(servos), std::span(lengths).first(servos));
  }
}

void check_stuffing(std::span<const std::uint8_t> raw) {
  std::array<std::uint8_t, kMaxInput * 2> stuffed{};
  std::size_t stuffed_bytes = 0;
  FUZZ_CHECK(stuff(raw, stuffed, stuffed_bytes) == Result::kOk);
  FUZZ_CHECK(stuffed_bytes == stuffed_size(raw));
  for (std::size_t i = 0; i + 3 < stuffed_bytes; ++i) {
    const bool pattern = stuffed[i] == 0xFF && stuffed[i + 1] == 0xFF && stuffed[i + 2] == 0xFD;
    FUZZ_CHECK(!pattern || stuffed[i + 3] == 0xFD);
  }
  std::array<std::uint8_t, kMaxInput * 2> back{};
  std::size_t back_bytes = 0;
  FUZZ_CHECK(unstuff(std::span(stuffed).first(stuffed_bytes), back, back_bytes) == Result::kOk);
  FUZZ_CHECK(same_bytes(std::span(back).first(back_bytes), raw));
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size == 0 || size > kMaxInput + 1) return 0;
  const std::uint8_t mode = data[0];
  std::array<std::uint8_t, kMaxInput> packet_bytes{};
  const std::size_t packet_size = size - 1;
  std::copy(data + 1, data + size, packet_bytes.begin());
  const std::span<std::uint8_t> packet(packet_bytes.data(), packet_size);

  if ((mode & 0x04) != 0 && packet_size >= kHeaderBytes)
    std::copy(kHeader.begin(), kHeader.end(), packet.begin());
  if ((mode & 0x01) != 0 && packet_size >= kPreambleBytes) {
    const std::size_t length = packet_size - kPreambleBytes;
    packet[kLengthLowIndex] = static_cast<std::uint8_t>(length & 0xFF);
    packet[kLengthHighIndex] = static_cast<std::uint8_t>((length >> 8) & 0xFF);
  }
  if ((mode & 0x02) != 0 && packet_size >= kPreambleBytes + kCrcBytes) {
    const std::uint16_t crc = crc16(packet.first(packet_size - kCrcBytes));
    packet[packet_size - 2] = static_cast<std::uint8_t>(crc & 0xFF);
    packet[packet_size - 1] = static_cast<std::uint8_t>(crc >> 8);
  }

  Frame frame;
  const Result framing = parse_frame(packet, frame);
  if (framing == Result::kOk) {
    FUZZ_CHECK(packet_size >= kPreambleBytes + kMinInstructionLength && packet_size <= kMaxPacketBytes);
    FUZZ_CHECK(inside(frame.body, packet));
    FUZZ_CHECK(frame.body.size() + kPreambleBytes + kMinInstructionLength == packet_size);
  }
  check_status(packet, static_cast<std::size_t>(mode >> 3) * 4);
  check_instruction(packet);
  check_fast_replies(packet, mode);
  check_stuffing(packet);
  return 0;
}
