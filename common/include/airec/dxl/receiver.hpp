// Streaming receiver for Dynamixel Protocol 2.0: bytes in, one at a time, as the UART delivers them; whole,
// CRC-checked packets out. It frames both status and instruction packets (a simulated servo uses it too) and
// leaves decoding to packet.hpp. Fixed 1 KiB buffer, no allocation, no clock: the caller says how long the
// line has been quiet (on_idle), the receiver never asks.
//
// Resynchronisation: bytes are kept from the first byte of a candidate header until its packet is complete.
// When a candidate fails (bad ID, LEN out of range, unknown INST, CRC mismatch, or the line goes quiet
// mid-packet), only its first byte is thrown away and every byte after it is scanned again. So a false FF FF
// FD 00 in noise, even one whose LEN promises a long packet, never costs the good packet that follows: that
// packet is found in the re-scan.
//
// Use:
//   for each chunk the UART delivers:  rx.feed(chunk, handler);   // or the pull form below
//   when no byte came for a while:     rx.idle(quiet_us, handler);
// with handler(RxEvent event, const Receiver& rx) reading rx.packet() when event == RxEvent::kPacketReady.
// The pull form: e = push_byte(b); while (e != kNone) { handle(e); e = poll(); } for each byte, and
// while ((e = on_idle(quiet_us)) != kNone) handle(e); for a silence. A re-scan can yield several events for
// one byte; poll() hands out the rest. Worst-case work per byte is a re-scan of the buffer, so call it from
// the main loop (or a DMA-half-complete task), not byte by byte from the UART interrupt.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <span>

#include "airec/dxl/crc.hpp"
#include "airec/dxl/endian.hpp"
#include "airec/dxl/protocol.hpp"

namespace airec::dxl {

enum class RxEvent : std::uint8_t {
  kNone = 0,        // nothing yet: more bytes needed
  kPacketReady,     // packet() holds one whole packet with a good CRC
  kBadId,           // header followed by ID 0xFD or 0xFF
  kLengthTooShort,  // LEN below 3 (INST + CRC)
  kLengthTooLong,   // LEN would make the packet longer than kMaxPacketBytes
  kBadInstruction,  // INST is no instruction of Protocol 2.0
  kCrcMismatch,
  kTimeout,  // the line went quiet in the middle of a packet
};

constexpr const char* to_string(RxEvent event) {
  switch (event) {
    case RxEvent::kNone:
      return "none";
    case RxEvent::kPacketReady:
      return "packet ready";
    case RxEvent::kBadId:
      return "bad ID after header";
    case RxEvent::kLengthTooShort:
      return "length field too short";
    case RxEvent::kLengthTooLong:
      return "length field too long (overflow)";
    case RxEvent::kBadInstruction:
      return "unknown instruction byte";
    case RxEvent::kCrcMismatch:
      return "CRC mismatch";
    case RxEvent::kTimeout:
      return "timeout mid-packet";
  }
  return "unknown event";
}

// Where the receiver is within the packet it is assembling (the position of the next byte it will look at).
enum class RxState : std::uint8_t {
  kSeekingHeader,   // nothing held: waiting for FF
  kMatchingHeader,  // FF, FF FF or FF FF FD matched
  kExpectId,
  kExpectLength,  // LEN_L or LEN_H next
  kReadingBody,   // INST, parameters and CRC, counted by LEN
};

constexpr const char* to_string(RxState state) {
  switch (state) {
    case RxState::kSeekingHeader:
      return "seeking header";
    case RxState::kMatchingHeader:
      return "matching header";
    case RxState::kExpectId:
      return "expect ID";
    case RxState::kExpectLength:
      return "expect length";
    case RxState::kReadingBody:
      return "reading body";
  }
  return "unknown state";
}

// Counters since construction or reset(). The event counters are 32 bits and wrap only after more than a day
// of back-to-back minimum-size packets at 4 Mbps (~40,000 per second); take differences, which survive a
// wrap. Bytes would wrap in three hours, so they get 64 bits.
struct RxStats {
  std::uint32_t packets = 0;
  std::uint32_t crc_errors = 0;
  std::uint32_t length_errors = 0;    // LEN too short
  std::uint32_t overflow_errors = 0;  // LEN too long, or bytes pushed into a full buffer
  std::uint32_t timeouts = 0;
  std::uint32_t bad_ids = 0;
  std::uint32_t bad_instructions = 0;
  std::uint64_t discarded_bytes = 0;  // bytes that ended up in no packet: noise and failed candidates
};

// The e-manual's limit between two bytes of one packet (a servo drops a packet with a longer gap).
inline constexpr std::uint32_t kDefaultInterByteTimeout_us = 1500;

class Receiver {
 public:
  explicit Receiver(std::uint32_t inter_byte_timeout_us = kDefaultInterByteTimeout_us);

  // Takes one received byte and returns the first event it led to.
  RxEvent push_byte(std::uint8_t byte);
  // Takes bytes until one of them leads to an event (returned in `event`, kNone if none did) and returns how
  // many it took. The same events as push_byte() byte by byte, faster: the body of a packet is copied and
  // CRC'd in one tight loop instead of a state-machine step per byte (a 1 kHz loop receives ~150 bytes a
  // tick).
  std::size_t push_bytes(std::span<const std::uint8_t> bytes, RxEvent& event);
  // For a caller that already holds a packet's bytes where it expects one (dxl::ArmBus, nine Sync Read
  // replies back to back): if nothing is held and `bytes` is exactly one whole packet with a good CRC,
  // counts it as a packet and returns true, leaving the receiver as push_bytes(bytes) and then poll() would
  // (empty), without copying it; the caller reads the packet from `bytes`. Otherwise returns false and
  // changes nothing, and the caller pushes the bytes as usual.
  bool accept_whole_packet(std::span<const std::uint8_t> bytes);

  // The first bytes of a packet the caller expects again and again (header, ID, LEN, INST) with their CRC,
  // so that accept_whole_packet() compares them instead of checking and CRC'ing them: 8 of a 21-byte Sync
  // Read reply's 19 CRC'd bytes (2026-12-12). Made by make_prefix(), which refuses (valid false, never
  // matching) what the receiver would not frame.
  struct PacketPrefix {
    std::array<std::uint8_t, kInstructionIndex + 1> bytes{};
    std::array<std::uint32_t, 2> words_le{};  // the same bytes, compared as two words
    std::uint16_t crc = 0;
    std::size_t packet_size = 0;  // header to CRC, from LEN
    bool valid = false;
  };
  static PacketPrefix make_prefix(std::uint8_t id, std::uint16_t length_field, std::uint8_t instruction);
  // accept_whole_packet(bytes) for a packet that starts with prefix.bytes: the same outcome, cheaper.
  bool accept_whole_packet(std::span<const std::uint8_t> bytes, const PacketPrefix& prefix);
  // Continues re-scanning bytes already held (after a failure or a packet); kNone when all are processed.
  RxEvent poll();
  // Tells the receiver the line has been quiet for quiet_us since the last byte (the caller's clock, any
  // origin). At or above the inter-byte timeout a packet in progress is abandoned (kTimeout) and its bytes
  // re-scanned; none of the bytes held may then join a byte that comes later. Calling it again with a longer
  // time is harmless.
  RxEvent on_idle(std::uint32_t quiet_us);

  // The packet of the last kPacketReady: header to CRC, still stuffed, valid until the next call that is not
  // const.
  std::span<const std::uint8_t> packet() const;

  const RxStats& stats() const { return stats_; }
  RxState state() const;
  std::size_t buffered_bytes() const { return held_; }
  std::uint32_t inter_byte_timeout_us() const { return timeout_us_; }
  // Forgets every byte held; counters too if reset_stats.
  void reset(bool reset_stats = false);

  // Push form: every event, including those of re-scans, goes to on_event(RxEvent, const Receiver&).
  template <typename OnEvent>
  void feed(std::span<const std::uint8_t> bytes, OnEvent&& on_event) {
    while (!bytes.empty()) {
      RxEvent event = RxEvent::kNone;
      bytes = bytes.subspan(push_bytes(bytes, event));
      for (; event != RxEvent::kNone; event = poll()) on_event(event, *this);
    }
  }
  template <typename OnEvent>
  void idle(std::uint32_t quiet_us, OnEvent&& on_event) {
    // on_idle() again rather than poll(): events still pending from a re-scan come first, the timeout after
    // them.
    for (RxEvent event = on_idle(quiet_us); event != RxEvent::kNone; event = on_idle(quiet_us))
      on_event(event, *this);
  }

 private:
  static std::size_t whole_packet_size(std::span<const std::uint8_t> bytes);
  RxEvent process();
  RxEvent step();
  RxEvent fail(RxEvent event);
  void release_packet();
  void drop_candidate();
  void remove_front(std::size_t count);

  // buf_[0, scanned_) is the candidate packet so far, starting at a header byte; buf_[scanned_, held_) are
  // bytes held but not yet looked at (the tail of a failed candidate being re-scanned). buf_[0, stale_end_)
  // arrived before the last timeout and may not be joined to later bytes.
  std::array<std::uint8_t, kMaxPacketBytes> buf_{};
  std::size_t held_ = 0;
  std::size_t scanned_ = 0;
  std::size_t stale_end_ = 0;
  std::size_t expected_size_ = 0;  // header to CRC, known once LEN is in; 0 before
  std::size_t packet_size_ = 0;    // of the packet handed out, still at the front of buf_
  bool packet_pending_ = false;
  std::uint16_t crc_ = 0;  // running CRC of buf_[0, scanned_) up to the CRC field
  std::uint32_t timeout_us_;
  RxStats stats_{};
};

// The size of the packet at the front of `bytes` if all of it is there and its header, ID, LEN and INST pass
// step()'s checks; 0 otherwise.
inline std::size_t Receiver::whole_packet_size(std::span<const std::uint8_t> bytes) {
  if (bytes.size() < kPreambleBytes + kMinInstructionLength) return 0;
  const std::uint8_t* p = bytes.data();
  static_assert(kHeaderBytes == 4);
  if (p[0] != kHeader[0] || p[1] != kHeader[1] || p[2] != kHeader[2] || p[3] != kHeader[3]) return 0;
  if (!is_packet_id(p[kIdIndex])) return 0;
  const auto length = static_cast<std::uint16_t>(p[kLengthLowIndex] | (p[kLengthHighIndex] << 8));
  if (length < kMinInstructionLength || length > kMaxLengthField) return 0;
  const std::size_t size = kPreambleBytes + length;
  if (size > bytes.size() || !is_known_instruction(p[kInstructionIndex])) return 0;
  return size;
}

// In the header so that a caller's own checks of the same bytes (ArmBus) and these fold together.
inline bool Receiver::accept_whole_packet(std::span<const std::uint8_t> bytes) {
  if (held_ != 0 || packet_pending_ || stale_end_ != 0) return false;
  const std::size_t size = whole_packet_size(bytes);
  if (size == 0 || size != bytes.size()) return false;
  const std::uint16_t crc = crc16(bytes.first(size - kCrcBytes));
  if (crc != static_cast<std::uint16_t>(bytes[size - 2] | (bytes[size - 1] << 8))) return false;
  ++stats_.packets;
  return true;
}

inline Receiver::PacketPrefix Receiver::make_prefix(std::uint8_t id, std::uint16_t length_field,
                                                    std::uint8_t instruction) {
  PacketPrefix prefix;
  for (std::size_t i = 0; i < kHeaderBytes; ++i) prefix.bytes[i] = kHeader[i];
  prefix.bytes[kIdIndex] = id;
  prefix.bytes[kLengthLowIndex] = static_cast<std::uint8_t>(length_field);
  prefix.bytes[kLengthHighIndex] = static_cast<std::uint8_t>(length_field >> 8);
  prefix.bytes[kInstructionIndex] = instruction;
  prefix.packet_size = kPreambleBytes + length_field;
  // Exactly the packets whole_packet_size() frames; the packet must also have bytes after INST to CRC.
  prefix.valid = is_packet_id(id) && length_field >= kMinInstructionLength &&
                 length_field <= kMaxLengthField && is_known_instruction(instruction) &&
                 prefix.packet_size > prefix.bytes.size() + kCrcBytes;
  prefix.crc = crc16(prefix.bytes);
  static_assert(kInstructionIndex + 1 == 8);
  prefix.words_le = {load_u32_le(std::span<const std::uint8_t, 4>(prefix.bytes.data(), 4)),
                     load_u32_le(std::span<const std::uint8_t, 4>(prefix.bytes.data() + 4, 4))};
  return prefix;
}

inline bool Receiver::accept_whole_packet(std::span<const std::uint8_t> bytes, const PacketPrefix& prefix) {
  if (!prefix.valid || held_ != 0 || packet_pending_ || stale_end_ != 0 || bytes.size() != prefix.packet_size)
    return false;
  if (load_u32_le(bytes.subspan<0, 4>()) != prefix.words_le[0] ||
      load_u32_le(bytes.subspan<4, 4>()) != prefix.words_le[1])
    return false;
  const std::size_t size = prefix.packet_size;
  const std::uint16_t crc =
      crc16_update(prefix.crc, bytes.subspan(prefix.bytes.size(), size - kCrcBytes - prefix.bytes.size()));
  if (crc != static_cast<std::uint16_t>(bytes[size - 2] | (bytes[size - 1] << 8))) return false;
  ++stats_.packets;
  return true;
}

}  // namespace airec::dxl
