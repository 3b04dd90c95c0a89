// Dynamixel Protocol 2.0 packets: encoders for every instruction we send, decoders for the status packets the
// servos return (including the single combined reply to Fast Sync Read / Fast Bulk Read), and the byte
// stuffing both need. Callers own every buffer: encoders write into a std::span<std::uint8_t>, decoders read
// a std::span<const std::uint8_t> holding exactly one packet (as Receiver::packet() yields it). Nothing
// allocates or throws; every call returns a Result, and no input, however malformed, makes a decoder read or
// write out of bounds.
//
// Byte stuffing (e-manual, "Packet Process"): from INST to the last parameter, every FF FF FD gets an extra
// FD, so that a header never appears inside a packet. LEN counts the stuffed bytes; the CRC is over the
// stuffed packet. The Fast Sync/Bulk Read reply is the exception: the e-manual says it is not stuffed, so its
// decoders do not unstuff.
#pragma once

#include <cstddef>
#include <cstdint>
#include <span>

#include "airec/dxl/protocol.hpp"

namespace airec::dxl {

namespace detail {
// Tracks FF FF FD through the unstuffed byte stream. Stuffing and unstuffing share it, which is what makes
// them inverses: both see the pattern at the same places because both restart after it (FD cannot begin FF
// FF).
class StuffingPattern {
 public:
  // Feeds one unstuffed byte; true when it completed FF FF FD, i.e. a stuffing FD follows on the wire.
  constexpr bool completes_pattern(std::uint8_t byte) {
    if (byte == 0xFF) {
      ff_run_ = ff_run_ >= 2 ? std::uint8_t{2} : static_cast<std::uint8_t>(ff_run_ + 1);
      return false;
    }
    const bool complete = byte == 0xFD && ff_run_ == 2;
    ff_run_ = 0;
    return complete;
  }

 private:
  std::uint8_t ff_run_ = 0;
};
}  // namespace detail

struct EncodeResult {
  Result result = Result::kOk;
  std::size_t size_bytes = 0;  // bytes written at the front of the output buffer; 0 unless ok()

  constexpr bool ok() const { return result == Result::kOk; }
};

// Writes one packet straight into the caller's buffer, stuffing parameters as they come, so that multi-part
// parameter lists (Sync Write, Bulk Read, ...) need no scratch copy. The first failure sticks: later puts are
// ignored and finish() reports it. Use the encode_* functions unless building an instruction they do not
// cover.
class PacketWriter {
 public:
  PacketWriter(std::span<std::uint8_t> out, std::uint8_t id, std::uint8_t instruction);

  void put_u8(std::uint8_t value);
  void put_u16(std::uint16_t value);
  void put_u32(std::uint32_t value);
  void put_bytes(std::span<const std::uint8_t> bytes);

  // Fills in LEN and the CRC. The packet is out.first(size_bytes).
  EncodeResult finish();

 private:
  void emit(std::uint8_t byte);

  std::span<std::uint8_t> out_;
  std::size_t size_ = 0;
  detail::StuffingPattern pattern_;
  Result error_ = Result::kOk;
};

// Generic encoders: any INST with the given (unstuffed) parameters, and a status packet (what a simulated
// servo sends). The ID must be 0-252 or broadcast.
EncodeResult encode_instruction(std::uint8_t id, std::uint8_t instruction,
                                std::span<const std::uint8_t> params, std::span<std::uint8_t> out);
EncodeResult encode_status(std::uint8_t id, std::uint8_t error, std::span<const std::uint8_t> params,
                           std::span<std::uint8_t> out);

// Single-servo instructions. Read needs a single servo (no status comes back from broadcast); the others
// accept the broadcast ID too.
EncodeResult encode_ping(std::uint8_t id, std::span<std::uint8_t> out);
EncodeResult encode_read(std::uint8_t id, std::uint16_t address, std::uint16_t length_bytes,
                         std::span<std::uint8_t> out);
EncodeResult encode_write(std::uint8_t id, std::uint16_t address, std::span<const std::uint8_t> data,
                          std::span<std::uint8_t> out);
EncodeResult encode_reg_write(std::uint8_t id, std::uint16_t address, std::span<const std::uint8_t> data,
                              std::span<std::uint8_t> out);
EncodeResult encode_action(std::uint8_t id, std::span<std::uint8_t> out);
EncodeResult encode_reboot(std::uint8_t id, std::span<std::uint8_t> out);
// Refuses FactoryReset::kAll to the broadcast ID: firmware 42 and later ignores it, and older firmware would
// reset every servo on the bus to ID 1 — an arm that then cannot be addressed.
EncodeResult encode_factory_reset(std::uint8_t id, FactoryReset option, std::span<std::uint8_t> out);
// Clear (0x10) with option 0x01: resets Present Position to within one turn (the multi-turn count). The servo
// answers Result Fail while it moves.
EncodeResult encode_clear_multi_turn(std::uint8_t id, std::span<std::uint8_t> out);

// Multi-servo instructions, always sent to the broadcast ID. Every ID must be 0-252 and appear once: the
// e-manual forbids repeats for the bulk instructions, and a repeated ID in a sync read would make two servos'
// replies ambiguous.
struct SyncWriteEntry {
  std::uint8_t id = 0;
  std::span<const std::uint8_t> data;  // exactly length_bytes long
};
struct BulkReadEntry {
  std::uint8_t id = 0;
  std::uint16_t address = 0;
  std::uint16_t length_bytes = 0;
};
struct BulkWriteEntry {
  std::uint8_t id = 0;
  std::uint16_t address = 0;
  std::span<const std::uint8_t> data;
};

EncodeResult encode_sync_read(std::uint16_t address, std::uint16_t length_bytes,
                              std::span<const std::uint8_t> ids, std::span<std::uint8_t> out);
EncodeResult encode_fast_sync_read(std::uint16_t address, std::uint16_t length_bytes,
                                   std::span<const std::uint8_t> ids, std::span<std::uint8_t> out);
EncodeResult encode_sync_write(std::uint16_t address, std::uint16_t length_bytes,
                               std::span<const SyncWriteEntry> entries, std::span<std::uint8_t> out);
EncodeResult encode_bulk_read(std::span<const BulkReadEntry> entries, std::span<std::uint8_t> out);
EncodeResult encode_fast_bulk_read(std::span<const BulkReadEntry> entries, std::span<std::uint8_t> out);
EncodeResult encode_bulk_write(std::span<const BulkWriteEntry> entries, std::span<std::uint8_t> out);

// The combined reply to Fast Sync/Bulk Read, as the servos build it between them (for the simulated bus and
// for tests): from ID 0xFE, INST 0x55, then per servo ERR, ID, data and a CRC — the CRC of the packet so far,
// header included — except that the last servo's CRC is the packet's own. Not stuffed.
struct FastReadSegment {
  std::uint8_t id = 0;
  std::uint8_t error = 0;
  std::span<const std::uint8_t> data;
};
EncodeResult encode_fast_read_reply(std::span<const FastReadSegment> segments, std::span<std::uint8_t> out);

// Byte stuffing of the region from INST to the last parameter, on its own (the encoders already stuff).
// `size_bytes` is set to the bytes written on success.
std::size_t stuffed_size(std::span<const std::uint8_t> raw);
Result stuff(std::span<const std::uint8_t> raw, std::span<std::uint8_t> out, std::size_t& size_bytes);
// Drops the FD after each FF FF FD. An FF FF FD not followed by FD (no sender should produce one) is kept as
// is.
Result unstuff(std::span<const std::uint8_t> stuffed, std::span<std::uint8_t> out, std::size_t& size_bytes);

// The framing every packet shares, checked: header, ID, LEN (against the minimum, the maximum and the bytes
// given) and CRC. `body` is what lies between INST and the CRC, still stuffed.
struct Frame {
  std::uint8_t id = 0;
  std::uint8_t instruction = 0;
  std::span<const std::uint8_t> body;
};
// kAlreadyVerified: the packet is one a Receiver handed out (RxEvent::kPacketReady), which computed its CRC
// as the bytes came in and compared it. The framing is checked as always; the CRC is not computed twice (at
// nine status replies per tick that second pass was ~1900 of the firmware's instructions, 2026-12-12).
enum class CrcCheck : std::uint8_t { kVerify, kAlreadyVerified };
Result parse_frame(std::span<const std::uint8_t> packet, Frame& frame, CrcCheck crc = CrcCheck::kVerify);

struct StatusPacket {
  std::uint8_t id = 0;
  std::uint8_t error = 0;                // ERR byte: see hardware_alert() and error_number()
  std::span<const std::uint8_t> params;  // unstuffed, inside the caller's params_buffer
};
// Decodes one status packet. params_buffer must hold the parameters (LEN - 4 bytes always suffice). A status
// from ID 0xFE is a Fast Sync/Bulk Read reply: its bytes are copied as sent (they never were stuffed); use
// decode_fast_*_read_reply to split it per servo.
Result decode_status(std::span<const std::uint8_t> packet, std::span<std::uint8_t> params_buffer,
                     StatusPacket& status, CrcCheck crc = CrcCheck::kVerify);

struct InstructionPacket {
  std::uint8_t id = 0;
  std::uint8_t instruction = 0;
  std::span<const std::uint8_t> params;  // unstuffed, inside the caller's params_buffer
};
// Decodes one instruction packet (what a simulated servo receives). INST must be a known instruction, not
// status.
Result decode_instruction(std::span<const std::uint8_t> packet, std::span<std::uint8_t> params_buffer,
                          InstructionPacket& instruction);

// One servo's part of a Fast Sync/Bulk Read reply.
struct FastReadEntry {
  std::uint8_t id = 0;
  std::uint8_t error = 0;
  std::span<const std::uint8_t> data;  // inside the packet (nothing to unstuff, so no copy)
  // The running CRC the servo appended matched. The packet CRC already covers these bytes, so a false here
  // with a good packet CRC means a servo computed its CRC wrongly, not that the data was corrupted on the
  // wire.
  bool segment_crc_ok = false;
};

// Splits a Fast Sync Read reply into entries[0 .. ids.size()), checking that it comes from 0xFE, that its
// size is that of ids.size() servos of data_length bytes each, and that the servos answered in the order of
// `ids` (the order of the request). A servo without Fast Sync Read support answers with an ordinary status
// from its own ID: that gives kUnexpectedId.
Result decode_fast_sync_read_reply(std::span<const std::uint8_t> packet, std::span<const std::uint8_t> ids,
                                   std::uint16_t data_length, std::span<FastReadEntry> entries);
// The same for Fast Bulk Read, where each servo returns the length asked of it in `request`.
Result decode_fast_bulk_read_reply(std::span<const std::uint8_t> packet,
                                   std::span<const BulkReadEntry> request, std::span<FastReadEntry> entries);

}  // namespace airec::dxl
