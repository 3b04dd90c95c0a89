// Encoders and decoders of Dynamixel Protocol 2.0 packets. See packet.hpp for the contract; the comments here
// say why the code is shaped as it is.
#include "airec/dxl/packet.hpp"

#include <algorithm>
#include <array>

#include "airec/dxl/crc.hpp"
#include "airec/dxl/endian.hpp"

namespace airec::dxl {
namespace {

// Removes stuffing one byte at a time.
class Unstuffer {
 public:
  // False for the FD a sender stuffed after FF FF FD: the caller drops it.
  constexpr bool keep(std::uint8_t byte) {
    if (expect_stuffing_) {
      expect_stuffing_ = false;
      if (byte == 0xFD) return false;
    }
    expect_stuffing_ = pattern_.completes_pattern(byte);
    return true;
  }

 private:
  detail::StuffingPattern pattern_;
  bool expect_stuffing_ = false;
};

// IDs seen so far, to refuse a repeated ID in a multi-servo instruction. 32 bytes on the stack.
class IdSet {
 public:
  // False if the ID is not a single servo's or was already added.
  constexpr bool add(std::uint8_t id) {
    if (!is_servo_id(id)) return false;
    const auto word = static_cast<std::size_t>(id >> 5);
    const auto bit = static_cast<std::uint32_t>(1u << (id & 31u));
    if ((words_[word] & bit) != 0) return false;
    words_[word] |= bit;
    return true;
  }

 private:
  std::array<std::uint32_t, 8> words_{};
};

std::uint16_t packet_length_field(std::span<const std::uint8_t> packet) {
  return load_u16_le(packet.subspan<kLengthLowIndex, 2>());
}

EncodeResult failure(Result result) {
  return EncodeResult{result, 0};
}

// Sync Read and Fast Sync Read share their parameters: address, length, then one ID per servo.
EncodeResult encode_sync_read_like(Instruction instruction, std::uint16_t address, std::uint16_t length_bytes,
                                   std::span<const std::uint8_t> ids, std::span<std::uint8_t> out) {
  if (ids.empty() || length_bytes == 0) return failure(Result::kBadArgument);
  IdSet seen;
  for (const std::uint8_t id : ids) {
    if (!is_servo_id(id)) return failure(Result::kBadId);
    if (!seen.add(id)) return failure(Result::kBadArgument);
  }
  PacketWriter writer(out, kBroadcastId, static_cast<std::uint8_t>(instruction));
  writer.put_u16(address);
  writer.put_u16(length_bytes);
  writer.put_bytes(ids);
  return writer.finish();
}

EncodeResult encode_bulk_read_like(Instruction instruction, std::span<const BulkReadEntry> entries,
                                   std::span<std::uint8_t> out) {
  if (entries.empty()) return failure(Result::kBadArgument);
  IdSet seen;
  for (const BulkReadEntry& entry : entries) {
    if (!is_servo_id(entry.id)) return failure(Result::kBadId);
    if (!seen.add(entry.id) || entry.length_bytes == 0) return failure(Result::kBadArgument);
  }
  PacketWriter writer(out, kBroadcastId, static_cast<std::uint8_t>(instruction));
  for (const BulkReadEntry& entry : entries) {
    writer.put_u8(entry.id);
    writer.put_u16(entry.address);
    writer.put_u16(entry.length_bytes);
  }
  return writer.finish();
}

EncodeResult encode_write_like(Instruction instruction, std::uint8_t id, std::uint16_t address,
                               std::span<const std::uint8_t> data, std::span<std::uint8_t> out) {
  if (!is_packet_id(id)) return failure(Result::kBadId);
  if (data.empty()) return failure(Result::kBadArgument);
  PacketWriter writer(out, id, static_cast<std::uint8_t>(instruction));
  writer.put_u16(address);
  writer.put_bytes(data);
  return writer.finish();
}

EncodeResult encode_no_params(Instruction instruction, std::uint8_t id, std::span<std::uint8_t> out) {
  if (!is_packet_id(id)) return failure(Result::kBadId);
  PacketWriter writer(out, id, static_cast<std::uint8_t>(instruction));
  return writer.finish();
}

// Both fast replies: `count` servos, the i-th with ID id_of(i) and length_of(i) data bytes. Walks the packet
// once, carrying the running CRC forward so each servo's appended CRC is checked without rescanning from the
// header.
template <typename IdOf, typename LengthOf>
Result decode_fast_reply(std::span<const std::uint8_t> packet, std::size_t count, IdOf id_of,
                         LengthOf length_of, std::span<FastReadEntry> entries) {
  if (count == 0) return Result::kBadArgument;
  if (entries.size() < count) return Result::kBufferTooSmall;
  Frame frame;
  const Result framing = parse_frame(packet, frame);
  if (framing != Result::kOk) return framing;
  if (frame.instruction != static_cast<std::uint8_t>(Instruction::kStatus)) return Result::kNotStatus;
  if (frame.id != kBroadcastId) return Result::kUnexpectedId;

  // Between INST and the packet CRC: per servo ERR + ID + data, and a CRC after every servo but the last.
  std::size_t expected_body = 0;
  for (std::size_t i = 0; i < count; ++i) {
    const std::size_t length = length_of(i);
    if (length == 0) return Result::kBadArgument;
    expected_body += 2 + length + (i + 1 < count ? kCrcBytes : 0);
    if (expected_body > kMaxPacketBytes) return Result::kReplyLayout;  // cannot match; also bounds the sum
  }
  if (frame.body.size() != expected_body) return Result::kReplyLayout;

  std::size_t offset = kInstructionIndex + 1;
  std::uint16_t running_crc = 0;
  std::size_t crc_done = 0;  // packet bytes already folded into running_crc
  for (std::size_t i = 0; i < count; ++i) {
    const std::size_t length = length_of(i);
    FastReadEntry& entry = entries[i];
    entry.error = packet[offset];
    entry.id = packet[offset + 1];
    entry.data = packet.subspan(offset + 2, length);
    offset += 2 + length;
    if (i + 1 < count) {
      running_crc = crc16_update(running_crc, packet.subspan(crc_done, offset - crc_done));
      crc_done = offset;
      entry.segment_crc_ok = running_crc == load_u16_le(packet.subspan(offset).first<2>());
      offset += kCrcBytes;
    } else {
      entry.segment_crc_ok = true;  // the packet CRC, already checked by parse_frame
    }
    if (entry.id != id_of(i)) return Result::kUnexpectedId;
  }
  return Result::kOk;
}

}  // namespace

PacketWriter::PacketWriter(std::span<std::uint8_t> out, std::uint8_t id, std::uint8_t instruction)
    : out_(out) {
  if (out_.size() < kPreambleBytes + kMinInstructionLength) {
    error_ = Result::kBufferTooSmall;
    return;
  }
  std::copy(kHeader.begin(), kHeader.end(), out_.begin());
  out_[kIdIndex] = id;
  out_[kLengthLowIndex] = 0;  // filled in by finish()
  out_[kLengthHighIndex] = 0;
  size_ = kPreambleBytes;
  put_u8(instruction);  // INST is the first byte of the stuffed region
}

void PacketWriter::emit(std::uint8_t byte) {
  if (error_ != Result::kOk) return;
  // Always leave room for the CRC, so finish() cannot fail for want of two bytes.
  if (size_ + 1 + kCrcBytes > kMaxPacketBytes) {
    error_ = Result::kPacketTooLong;
    return;
  }
  if (size_ + 1 + kCrcBytes > out_.size()) {
    error_ = Result::kBufferTooSmall;
    return;
  }
  out_[size_++] = byte;
}

void PacketWriter::put_u8(std::uint8_t value) {
  emit(value);
  if (pattern_.completes_pattern(value)) emit(0xFD);
}

void PacketWriter::put_u16(std::uint16_t value) {
  put_u8(static_cast<std::uint8_t>(value & 0xFFu));
  put_u8(static_cast<std::uint8_t>(value >> 8));
}

void PacketWriter::put_u32(std::uint32_t value) {
  put_u16(static_cast<std::uint16_t>(value & 0xFFFFu));
  put_u16(static_cast<std::uint16_t>(value >> 16));
}

void PacketWriter::put_bytes(std::span<const std::uint8_t> bytes) {
  for (const std::uint8_t byte : bytes) put_u8(byte);
}

EncodeResult PacketWriter::finish() {
  if (error_ != Result::kOk) return failure(error_);
  const auto length = static_cast<std::uint16_t>(size_ - kPreambleBytes + kCrcBytes);
  store_u16_le(out_.subspan<kLengthLowIndex, 2>(), length);
  const std::uint16_t crc = crc16(out_.first(size_));
  store_u16_le(out_.subspan(size_).first<2>(), crc);
  size_ += kCrcBytes;
  return EncodeResult{Result::kOk, size_};
}

EncodeResult encode_instruction(std::uint8_t id, std::uint8_t instruction,
                                std::span<const std::uint8_t> params, std::span<std::uint8_t> out) {
  if (!is_packet_id(id)) return failure(Result::kBadId);
  PacketWriter writer(out, id, instruction);
  writer.put_bytes(params);
  return writer.finish();
}

EncodeResult encode_status(std::uint8_t id, std::uint8_t error, std::span<const std::uint8_t> params,
                           std::span<std::uint8_t> out) {
  // A stuffed status from 0xFE would be misread: replies from 0xFE are the unstuffed fast read replies.
  if (!is_servo_id(id)) return failure(Result::kBadId);
  PacketWriter writer(out, id, static_cast<std::uint8_t>(Instruction::kStatus));
  writer.put_u8(error);
  writer.put_bytes(params);
  return writer.finish();
}

EncodeResult encode_ping(std::uint8_t id, std::span<std::uint8_t> out) {
  return encode_no_params(Instruction::kPing, id, out);
}

EncodeResult encode_read(std::uint8_t id, std::uint16_t address, std::uint16_t length_bytes,
                         std::span<std::uint8_t> out) {
  if (!is_servo_id(id)) return failure(Result::kBadId);
  if (length_bytes == 0) return failure(Result::kBadArgument);
  PacketWriter writer(out, id, static_cast<std::uint8_t>(Instruction::kRead));
  writer.put_u16(address);
  writer.put_u16(length_bytes);
  return writer.finish();
}

EncodeResult encode_write(std::uint8_t id, std::uint16_t address, std::span<const std::uint8_t> data,
                          std::span<std::uint8_t> out) {
  return encode_write_like(Instruction::kWrite, id, address, data, out);
}

EncodeResult encode_reg_write(std::uint8_t id, std::uint16_t address, std::span<const std::uint8_t> data,
                              std::span<std::uint8_t> out) {
  return encode_write_like(Instruction::kRegWrite, id, address, data, out);
}

EncodeResult encode_action(std::uint8_t id, std::span<std::uint8_t> out) {
  return encode_no_params(Instruction::kAction, id, out);
}

EncodeResult encode_reboot(std::uint8_t id, std::span<std::uint8_t> out) {
  return encode_no_params(Instruction::kReboot, id, out);
}

EncodeResult encode_factory_reset(std::uint8_t id, FactoryReset option, std::span<std::uint8_t> out) {
  if (!is_packet_id(id)) return failure(Result::kBadId);
  if (option != FactoryReset::kAll && option != FactoryReset::kAllExceptId &&
      option != FactoryReset::kAllExceptIdAndBaudRate) {
    return failure(Result::kBadArgument);
  }
  if (id == kBroadcastId && option == FactoryReset::kAll) return failure(Result::kBadArgument);
  PacketWriter writer(out, id, static_cast<std::uint8_t>(Instruction::kFactoryReset));
  writer.put_u8(static_cast<std::uint8_t>(option));
  return writer.finish();
}

EncodeResult encode_clear_multi_turn(std::uint8_t id, std::span<std::uint8_t> out) {
  // Option 0x01 and the fixed key 44 58 4C 22 ("DXL\"") that guards it against a stray packet.
  static constexpr std::array<std::uint8_t, 5> kClearMultiTurnParams{0x01, 0x44, 0x58, 0x4C, 0x22};
  if (!is_packet_id(id)) return failure(Result::kBadId);
  PacketWriter writer(out, id, static_cast<std::uint8_t>(Instruction::kClear));
  writer.put_bytes(kClearMultiTurnParams);
  return writer.finish();
}

EncodeResult encode_sync_read(std::uint16_t address, std::uint16_t length_bytes,
                              std::span<const std::uint8_t> ids, std::span<std::uint8_t> out) {
  return encode_sync_read_like(Instruction::kSyncRead, address, length_bytes, ids, out);
}

EncodeResult encode_fast_sync_read(std::uint16_t address, std::uint16_t length_bytes,
                                   std::span<const std::uint8_t> ids, std::span<std::uint8_t> out) {
  return encode_sync_read_like(Instruction::kFastSyncRead, address, length_bytes, ids, out);
}

EncodeResult encode_sync_write(std::uint16_t address, std::uint16_t length_bytes,
                               std::span<const SyncWriteEntry> entries, std::span<std::uint8_t> out) {
  if (entries.empty() || length_bytes == 0) return failure(Result::kBadArgument);
  IdSet seen;
  for (const SyncWriteEntry& entry : entries) {
    if (!is_servo_id(entry.id)) return failure(Result::kBadId);
    if (!seen.add(entry.id) || entry.data.size() != length_bytes) return failure(Result::kBadArgument);
  }
  PacketWriter writer(out, kBroadcastId, static_cast<std::uint8_t>(Instruction::kSyncWrite));
  writer.put_u16(address);
  writer.put_u16(length_bytes);
  for (const SyncWriteEntry& entry : entries) {
    writer.put_u8(entry.id);
    writer.put_bytes(entry.data);
  }
  return writer.finish();
}

EncodeResult encode_bulk_read(std::span<const BulkReadEntry> entries, std::span<std::uint8_t> out) {
  return encode_bulk_read_like(Instruction::kBulkRead, entries, out);
}

EncodeResult encode_fast_bulk_read(std::span<const BulkReadEntry> entries, std::span<std::uint8_t> out) {
  return encode_bulk_read_like(Instruction::kFastBulkRead, entries, out);
}

EncodeResult encode_bulk_write(std::span<const BulkWriteEntry> entries, std::span<std::uint8_t> out) {
  if (entries.empty()) return failure(Result::kBadArgument);
  IdSet seen;
  for (const BulkWriteEntry& entry : entries) {
    if (!is_servo_id(entry.id)) return failure(Result::kBadId);
    if (!seen.add(entry.id) || entry.data.empty() || entry.data.size() > kMaxLengthField) {
      return failure(Result::kBadArgument);
    }
  }
  PacketWriter writer(out, kBroadcastId, static_cast<std::uint8_t>(Instruction::kBulkWrite));
  for (const BulkWriteEntry& entry : entries) {
    writer.put_u8(entry.id);
    writer.put_u16(entry.address);
    writer.put_u16(static_cast<std::uint16_t>(entry.data.size()));
    writer.put_bytes(entry.data);
  }
  return writer.finish();
}

EncodeResult encode_fast_read_reply(std::span<const FastReadSegment> segments, std::span<std::uint8_t> out) {
  if (segments.empty()) return failure(Result::kBadArgument);
  std::size_t length = 1;  // INST
  for (const FastReadSegment& segment : segments) {
    if (!is_servo_id(segment.id)) return failure(Result::kBadId);
    if (segment.data.empty()) return failure(Result::kBadArgument);
    length += 2 + segment.data.size() + kCrcBytes;
    if (kPreambleBytes + length > kMaxPacketBytes) return failure(Result::kPacketTooLong);
  }
  const std::size_t total = kPreambleBytes + length;
  if (out.size() < total) return failure(Result::kBufferTooSmall);

  std::copy(kHeader.begin(), kHeader.end(), out.begin());
  out[kIdIndex] = kBroadcastId;
  store_u16_le(out.subspan<kLengthLowIndex, 2>(), static_cast<std::uint16_t>(length));
  out[kInstructionIndex] = static_cast<std::uint8_t>(Instruction::kStatus);
  std::size_t size = kInstructionIndex + 1;
  for (const FastReadSegment& segment : segments) {
    out[size++] = segment.error;
    out[size++] = segment.id;
    std::copy(segment.data.begin(), segment.data.end(), out.begin() + static_cast<std::ptrdiff_t>(size));
    size += segment.data.size();
    // Each servo's CRC covers the whole packet so far; the last one is therefore the packet CRC.
    store_u16_le(out.subspan(size).first<2>(), crc16(out.first(size)));
    size += kCrcBytes;
  }
  return EncodeResult{Result::kOk, size};
}

std::size_t stuffed_size(std::span<const std::uint8_t> raw) {
  detail::StuffingPattern pattern;
  std::size_t size = raw.size();
  for (const std::uint8_t byte : raw) {
    if (pattern.completes_pattern(byte)) ++size;
  }
  return size;
}

Result stuff(std::span<const std::uint8_t> raw, std::span<std::uint8_t> out, std::size_t& size_bytes) {
  detail::StuffingPattern pattern;
  std::size_t size = 0;
  for (const std::uint8_t byte : raw) {
    if (size == out.size()) return Result::kBufferTooSmall;
    out[size++] = byte;
    if (pattern.completes_pattern(byte)) {
      if (size == out.size()) return Result::kBufferTooSmall;
      out[size++] = 0xFD;
    }
  }
  size_bytes = size;
  return Result::kOk;
}

Result unstuff(std::span<const std::uint8_t> stuffed, std::span<std::uint8_t> out, std::size_t& size_bytes) {
  Unstuffer unstuffer;
  std::size_t size = 0;
  for (const std::uint8_t byte : stuffed) {
    if (!unstuffer.keep(byte)) continue;
    if (size == out.size()) return Result::kBufferTooSmall;
    out[size++] = byte;
  }
  size_bytes = size;
  return Result::kOk;
}

Result parse_frame(std::span<const std::uint8_t> packet, Frame& frame, CrcCheck crc) {
  // Header first, on as many bytes as there are, so a foreign packet is called that rather than "truncated".
  const std::size_t header_bytes = std::min(packet.size(), kHeaderBytes);
  for (std::size_t i = 0; i < header_bytes; ++i) {
    if (packet[i] != kHeader[i]) return Result::kBadHeader;
  }
  if (packet.size() < kPreambleBytes) return Result::kTruncated;
  if (!is_packet_id(packet[kIdIndex])) return Result::kBadId;
  const std::uint16_t length = packet_length_field(packet);
  if (length < kMinInstructionLength) return Result::kLengthTooShort;
  if (length > kMaxLengthField) return Result::kLengthTooLong;
  const std::size_t total = kPreambleBytes + length;
  if (packet.size() < total) return Result::kTruncated;
  if (packet.size() > total) return Result::kLengthMismatch;
  const std::uint16_t received_crc = load_u16_le(packet.subspan(total - kCrcBytes).first<2>());
  if (crc == CrcCheck::kVerify && crc16(packet.first(total - kCrcBytes)) != received_crc)
    return Result::kCrcMismatch;
  frame.id = packet[kIdIndex];
  frame.instruction = packet[kInstructionIndex];
  frame.body = packet.subspan(kInstructionIndex + 1, length - kMinInstructionLength);
  return Result::kOk;
}

Result decode_status(std::span<const std::uint8_t> packet, std::span<std::uint8_t> params_buffer,
                     StatusPacket& status, CrcCheck crc) {
  Frame frame;
  const Result framing = parse_frame(packet, frame, crc);
  if (framing != Result::kOk) return framing;
  if (frame.instruction != static_cast<std::uint8_t>(Instruction::kStatus)) return Result::kNotStatus;
  if (frame.body.empty()) return Result::kLengthTooShort;  // LEN 3: no room for the ERR byte

  std::size_t params_size = 0;
  const std::span<const std::uint8_t> raw = frame.body.subspan(1);
  // Only an FD can be a stuffed byte: a body without one (nearly every status reply) is copied as it is.
  const bool may_be_stuffed = std::find(frame.body.begin(), frame.body.end(), 0xFD) != frame.body.end();
  if (frame.id == kBroadcastId || (!may_be_stuffed && raw.size() <= params_buffer.size())) {
    if (raw.size() > params_buffer.size()) return Result::kBufferTooSmall;
    std::copy(raw.begin(), raw.end(), params_buffer.begin());
    params_size = raw.size();
  } else {
    // ERR is inside the stuffed region, so it goes through the same unstuffer as the parameters after it.
    Unstuffer unstuffer;
    (void)unstuffer.keep(frame.body[0]);
    for (const std::uint8_t byte : frame.body.subspan(1)) {
      if (!unstuffer.keep(byte)) continue;
      if (params_size == params_buffer.size()) return Result::kBufferTooSmall;
      params_buffer[params_size++] = byte;
    }
  }
  status.id = frame.id;
  status.error = frame.body[0];
  status.params = std::span<const std::uint8_t>(params_buffer.data(), params_size);
  return Result::kOk;
}

Result decode_instruction(std::span<const std::uint8_t> packet, std::span<std::uint8_t> params_buffer,
                          InstructionPacket& instruction) {
  Frame frame;
  const Result framing = parse_frame(packet, frame);
  if (framing != Result::kOk) return framing;
  if (!is_known_instruction(frame.instruction) ||
      frame.instruction == static_cast<std::uint8_t>(Instruction::kStatus)) {
    return Result::kNotInstruction;
  }
  std::size_t params_size = 0;
  const Result unstuffing = unstuff(frame.body, params_buffer, params_size);
  if (unstuffing != Result::kOk) return unstuffing;
  instruction.id = frame.id;
  instruction.instruction = frame.instruction;
  instruction.params = std::span<const std::uint8_t>(params_buffer.data(), params_size);
  return Result::kOk;
}

Result decode_fast_sync_read_reply(std::span<const std::uint8_t> packet, std::span<const std::uint8_t> ids,
                                   std::uint16_t data_length, std::span<FastReadEntry> entries) {
  if (data_length == 0) return Result::kBadArgument;
  return decode_fast_reply(
      packet, ids.size(), [ids](std::size_t i) { return ids[i]; },
      [data_length](std::size_t) { return static_cast<std::size_t>(data_length); }, entries);
}

Result decode_fast_bulk_read_reply(std::span<const std::uint8_t> packet,
                                   std::span<const BulkReadEntry> request, std::span<FastReadEntry> entries) {
  return decode_fast_reply(
      packet, request.size(), [request](std::size_t i) { return request[i].id; },
      [request](std::size_t i) { return static_cast<std::size_t>(request[i].length_bytes); }, entries);
}

}  // namespace airec::dxl
