// libFuzzer target: arbitrary bytes into the Dynamixel streaming receiver, with pauses of the line at places
// the input chooses. Invariants: no crash or sanitizer report; every packet handed out is 10..kMaxPacketBytes
// bytes with a valid frame and CRC and decodes (status or instruction) to something that re-encodes and
// decodes back to the same content; the counters never go down; every byte pushed ends up in a packet,
// discarded or still held; and a silence longer than the timeout leaves nothing held.
//
// Input: byte 0 chooses how often the line pauses (low nibble, in 256ths per byte) and seeds where (high
// nibble); the rest is the byte stream. Built either with -fsanitize=fuzzer or with fuzz_driver_main.cpp.
#include <algorithm>
#include <array>
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <span>

#include "airec/dxl/crc.hpp"
#include "airec/dxl/packet.hpp"
#include "airec/dxl/receiver.hpp"
#include "dxl_round_trip.hpp"
#include "fuzz_harness.hpp"

namespace {

using namespace airec::dxl;

constexpr std::size_t kMaxInput = 8192;

using airec::fuzz::same_bytes;

void check_status_round_trip(std::span<const std::uint8_t> packet) {
  std::array<std::uint8_t, kMaxPacketBytes> params{};
  StatusPacket status;
  const Result decoded = decode_status(packet, params, status);
  FUZZ_CHECK(decoded == Result::kOk || decoded == Result::kLengthTooShort);  // LEN 3 frames carry no ERR byte
  if (decoded != Result::kOk) return;
  FUZZ_CHECK(status.params.size() + 4 + kPreambleBytes <= packet.size());
  if (status.id == kBroadcastId) return;  // fast reply: checked by check_fast_reply
  airec::fuzz::check_status_reencodes(status);
}

void check_fast_reply(std::span<const std::uint8_t> packet) {
  // Try every servo count that divides the reply evenly; the IDs are whatever the reply says, so the decode
  // must succeed, and when every servo CRC holds, re-encoding must give the very same bytes.
  const std::size_t length = packet.size() - kPreambleBytes;
  for (std::size_t servos = 1; servos <= 8; ++servos) {
    if ((length - 1) % servos != 0) continue;
    const std::size_t per_servo = (length - 1) / servos;
    if (per_servo <= 4) continue;
    const auto data_length = static_cast<std::uint16_t>(per_servo - 4);
    std::array<std::uint8_t, 8> ids{};
    for (std::size_t i = 0; i < servos; ++i) ids[i] = packet[kInstructionIndex + 2 + i * per_servo];
    std::array<FastReadEntry, 8> entries{};
    FUZZ_CHECK(decode_fast_sync_read_reply(packet, std::span(ids).first(servos), data_length, entries) ==
               Result::kOk);
    bool all_crcs_ok = true;
    bool all_ids_valid = true;
    std::array<FastReadSegment, 8> segments{};
    for (std::size_t i = 0; i < servos; ++i) {
      FUZZ_CHECK(entries[i].data.size() == data_length);
      FUZZ_CHECK(entries[i].data.data() >= packet.data() &&
                 entries[i].data.data() + entries[i].data.size() <= packet.data() + packet.size());
      all_crcs_ok = all_crcs_ok && entries[i].segment_crc_ok;
      all_ids_valid = all_ids_valid && is_servo_id(entries[i].id);
      segments[i] = FastReadSegment{entries[i].id, entries[i].error, entries[i].data};
    }
    if (all_crcs_ok && all_ids_valid) {
      std::array<std::uint8_t, kMaxPacketBytes> again{};
      const EncodeResult encoded = encode_fast_read_reply(std::span(segments).first(servos), again);
      FUZZ_CHECK(encoded.ok());
      FUZZ_CHECK(same_bytes(std::span(again).first(encoded.size_bytes), packet));
    }
  }
}

void check_instruction_round_trip(std::span<const std::uint8_t> packet, std::uint8_t instruction) {
  std::array<std::uint8_t, kMaxPacketBytes> params{};
  InstructionPacket decoded;
  FUZZ_CHECK(decode_instruction(packet, params, decoded) == Result::kOk);
  FUZZ_CHECK(decoded.instruction == instruction);
  airec::fuzz::check_instruction_reencodes(decoded);
}

struct Harness {
  Receiver rx;
  std::size_t pushed = 0;
  std::size_t packet_bytes = 0;
  std::uint32_t packets_seen = 0;
  RxStats last{};

  void on_event(RxEvent event) {
    if (event == RxEvent::kPacketReady) {
      const std::span<const std::uint8_t> packet = rx.packet();
      FUZZ_CHECK(packet.size() >= kPreambleBytes + kMinInstructionLength && packet.size() <= kMaxPacketBytes);
      Frame frame;
      FUZZ_CHECK(parse_frame(packet, frame) == Result::kOk);
      FUZZ_CHECK(is_known_instruction(frame.instruction));
      if (frame.instruction == static_cast<std::uint8_t>(Instruction::kStatus)) {
        check_status_round_trip(packet);
        if (frame.id == kBroadcastId && packet.size() > kPreambleBytes + 1) check_fast_reply(packet);
      } else {
        check_instruction_round_trip(packet, frame.instruction);
      }
      ++packets_seen;
      packet_bytes += packet.size();
    } else {
      FUZZ_CHECK(rx.packet().empty());
    }
    check_counters();
  }

  void check_counters() {
    const RxStats& now = rx.stats();
    FUZZ_CHECK(now.packets == packets_seen);
    FUZZ_CHECK(now.crc_errors >= last.crc_errors && now.length_errors >= last.length_errors &&
               now.overflow_errors >= last.overflow_errors && now.timeouts >= last.timeouts &&
               now.bad_ids >= last.bad_ids && now.bad_instructions >= last.bad_instructions &&
               now.discarded_bytes >= last.discarded_bytes);
    last = now;
    FUZZ_CHECK(rx.buffered_bytes() <= kMaxPacketBytes);
    // The packet being handed out is still held by the receiver and already counted in packet_bytes.
    FUZZ_CHECK(pushed == packet_bytes + now.discarded_bytes + rx.buffered_bytes() - rx.packet().size());
  }
};

// With control bit 4 set, every framed packet in the stream (header, LEN that fits) gets its correct CRC
// written in, so that libFuzzer reaches the accepted-packet path from an empty corpus instead of guessing
// CRCs.
void write_crcs(std::span<std::uint8_t> stream) {
  std::size_t i = 0;
  while (i + kPreambleBytes <= stream.size()) {
    const bool header = stream[i] == kHeader[0] && stream[i + 1] == kHeader[1] &&
                        stream[i + 2] == kHeader[2] && stream[i + 3] == kHeader[3];
    const std::size_t length =
        static_cast<std::size_t>(stream[i + kLengthLowIndex] | (stream[i + kLengthHighIndex] << 8));
    if (!header || length < kMinInstructionLength || i + kPreambleBytes + length > stream.size()) {
      ++i;
      continue;
    }
    const std::size_t end = i + kPreambleBytes + length;
    const std::uint16_t crc = crc16(stream.subspan(i, end - kCrcBytes - i));
    stream[end - 2] = static_cast<std::uint8_t>(crc & 0xFF);
    stream[end - 1] = static_cast<std::uint8_t>(crc >> 8);
    i = end;
  }
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size == 0 || size > kMaxInput) return 0;
  const std::uint8_t control = data[0];
  const std::uint32_t pause_per_256 = control & 0x0Fu;  // chance per byte of a pause, in 256ths
  std::uint32_t where =
      0x9E3779B9u ^ (static_cast<std::uint32_t>(control) << 8) ^ static_cast<std::uint32_t>(size);
  static std::array<std::uint8_t, kMaxInput> stream_bytes;
  const std::span<std::uint8_t> stream(stream_bytes.data(), size - 1);
  std::copy(data + 1, data + size, stream.begin());
  if ((control & 0x10u) != 0) write_crcs(stream);

  Harness harness;
  auto on_event = [&harness](RxEvent event, const Receiver&) { harness.on_event(event); };
  for (const std::uint8_t byte : stream) {
    ++harness.pushed;  // before feeding: the checks in on_event count this byte as pushed
    harness.rx.feed(std::span<const std::uint8_t>(&byte, 1), on_event);
    harness.check_counters();
    where ^= where << 13;
    where ^= where >> 17;
    where ^= where << 5;
    if (where % 256 < pause_per_256) {
      // Most pauses are shorter than the timeout (they must change nothing); one in four reaches it.
      const std::uint32_t timeout = harness.rx.inter_byte_timeout_us();
      harness.rx.idle((where & 0x300u) == 0 ? timeout : timeout / 2, on_event);
      harness.check_counters();
    }
  }
  harness.rx.idle(harness.rx.inter_byte_timeout_us(), on_event);
  harness.check_counters();
  FUZZ_CHECK(harness.rx.buffered_bytes() == 0);
  FUZZ_CHECK(harness.rx.state() == RxState::kSeekingHeader);
  return 0;
}
