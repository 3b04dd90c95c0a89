// The streaming receiver's state machine. The state is implicit in how many bytes of the candidate packet
// have been scanned (position 0-3 header, 4 ID, 5-6 LEN, 7 on body), which keeps a re-scan after a failure
// the same code path as fresh input: failing a candidate only moves bytes, it never needs a second parser.
#include "airec/dxl/receiver.hpp"

#include <algorithm>

#include "airec/dxl/crc.hpp"

namespace airec::dxl {

Receiver::Receiver(std::uint32_t inter_byte_timeout_us) : timeout_us_(inter_byte_timeout_us) {}

RxEvent Receiver::push_byte(std::uint8_t byte) {
  release_packet();
  if (held_ == buf_.size()) {
    // Not reachable as the receiver stands: a call that returns kNone leaves one incomplete candidate,
    // shorter than its LEN allows (so below the maximum), and every event removes at least one byte. Kept as
    // a guard, counted so that a future change breaking this shows up: give up the oldest candidate rather
    // than the new byte.
    ++stats_.overflow_errors;
    drop_candidate();
  }
  buf_[held_++] = byte;
  return process();
}

std::size_t Receiver::push_bytes(std::span<const std::uint8_t> bytes, RxEvent& event) {
  event = RxEvent::kNone;
  std::size_t taken = 0;
  while (taken < bytes.size()) {
    // Fastest path: nothing held and a whole packet at the front of the bytes. Checked exactly as step()
    // would check it byte by byte (header, ID, LEN, INST, CRC), then taken in one piece, so the outcome is
    // the same kPacketReady with the same bytes in buf_. Anything else (a partial packet, a CRC mismatch,
    // noise) goes the byte-by-byte way below, which also does the re-scan a failure needs. At nine status
    // replies a tick this halves the receiver's instructions (2026-12-12).
    if (held_ == 0 && !packet_pending_ && stale_end_ == 0) {
      const std::span<const std::uint8_t> rest = bytes.subspan(taken);
      const std::size_t size = whole_packet_size(rest);
      if (size != 0) {
        // Copied while the CRC runs: one pass over the bytes (a failed candidate's copy is harmless, held_
        // stays 0).
        std::uint16_t crc = 0;
        const std::uint8_t* src = rest.data();
        std::uint8_t* dst = buf_.data();
        const std::uint8_t* const end = src + (size - kCrcBytes);
        for (; end - src >= 2; src += 2, dst += 2) {  // two bytes a step (crc.hpp, slicing-by-2)
          const std::uint8_t b0 = src[0], b1 = src[1];
          dst[0] = b0;
          dst[1] = b1;
          crc = crc16_update2(crc, b0, b1);
        }
        if (src != end) {
          *dst = *src;
          crc = crc16_update(crc, *src);
        }
        buf_[size - 2] = rest[size - 2];
        buf_[size - 1] = rest[size - 1];
        if (crc == static_cast<std::uint16_t>(rest[size - 2] | (rest[size - 1] << 8))) {
          held_ = scanned_ = expected_size_ = packet_size_ = size;
          crc_ = crc;
          packet_pending_ = true;
          ++stats_.packets;
          event = RxEvent::kPacketReady;
          return taken + size;
        }
      }
    }
    // Fast path: inside a candidate's body, every byte up to the CRC field only extends the CRC (see step()).
    // It applies when nothing is left to re-scan, no packet is being handed out and no gap is pending.
    const bool in_body =
        !packet_pending_ && stale_end_ == 0 && scanned_ == held_ && scanned_ > kInstructionIndex;
    if (in_body && scanned_ + kCrcBytes < expected_size_) {
      const std::size_t crc_end = expected_size_ - kCrcBytes;  // positions below this are CRC'd
      const std::size_t n = std::min(crc_end - scanned_, bytes.size() - taken);
      std::uint16_t crc = crc_;
      for (std::size_t i = 0; i < n; ++i) {
        const std::uint8_t b = bytes[taken + i];
        buf_[held_ + i] = b;
        crc = crc16_update(crc, b);
      }
      crc_ = crc;
      held_ += n;
      scanned_ += n;
      taken += n;
      continue;
    }
    event = push_byte(bytes[taken++]);
    if (event != RxEvent::kNone) return taken;
  }
  return taken;
}

RxEvent Receiver::poll() {
  release_packet();
  return process();
}

RxEvent Receiver::on_idle(std::uint32_t quiet_us) {
  release_packet();
  const RxEvent pending = process();
  if (pending != RxEvent::kNone) return pending;
  if (quiet_us < timeout_us_ || held_ == 0) return RxEvent::kNone;
  // Everything held has been scanned and forms one incomplete candidate. Mark it all stale: process() will
  // then fail the candidate, re-scan what follows its first byte (a good packet may sit behind a false
  // header) and fail every further candidate that would need bytes from after the gap.
  const bool mid_packet = scanned_ >= kHeaderBytes;
  stale_end_ = held_;
  if (mid_packet) {
    ++stats_.timeouts;
    return RxEvent::kTimeout;
  }
  return process();  // a partial header (FF, FF FF, FF FF FD) followed by silence is noise, not a timeout
}

std::span<const std::uint8_t> Receiver::packet() const {
  if (!packet_pending_) return {};
  return std::span<const std::uint8_t>(buf_.data(), packet_size_);
}

RxState Receiver::state() const {
  if (scanned_ == 0) return RxState::kSeekingHeader;
  if (scanned_ < kHeaderBytes) return RxState::kMatchingHeader;
  if (scanned_ == kIdIndex) return RxState::kExpectId;
  if (scanned_ <= kLengthHighIndex) return RxState::kExpectLength;
  return RxState::kReadingBody;
}

void Receiver::reset(bool reset_stats) {
  // A packet still being handed out was counted as a packet, not as discarded.
  stats_.discarded_bytes += packet_pending_ ? held_ - packet_size_ : held_;
  held_ = 0;
  scanned_ = 0;
  stale_end_ = 0;
  expected_size_ = 0;
  packet_size_ = 0;
  packet_pending_ = false;
  crc_ = 0;
  if (reset_stats) stats_ = RxStats{};
}

RxEvent Receiver::process() {
  while (true) {
    if (stale_end_ != 0 && scanned_ == stale_end_) {
      // The candidate holds every stale byte and is still incomplete: its next byte would come after the gap.
      drop_candidate();
      continue;
    }
    if (scanned_ == held_) {
      return RxEvent::kNone;
    }
    const RxEvent event = step();
    if (event != RxEvent::kNone) return event;
  }
}

RxEvent Receiver::step() {
  const std::size_t position = scanned_;
  const std::uint8_t byte = buf_[position];
  if (position < kHeaderBytes) {
    if (byte != kHeader[position]) {
      drop_candidate();  // noise: not an error, only counted as discarded bytes
      return RxEvent::kNone;
    }
  } else if (position == kIdIndex) {
    if (!is_packet_id(byte)) return fail(RxEvent::kBadId);
  } else if (position == kLengthHighIndex) {
    const auto length = static_cast<std::uint16_t>(buf_[kLengthLowIndex] | (byte << 8));
    if (length < kMinInstructionLength) return fail(RxEvent::kLengthTooShort);
    // Checked against the maximum before a single body byte is stored: a corrupt LEN cannot overrun the
    // buffer, and a false header claiming 64 KiB is given up at once instead of holding the line's bytes
    // hostage.
    if (length > kMaxLengthField) return fail(RxEvent::kLengthTooLong);
    expected_size_ = kPreambleBytes + length;
  } else if (position == kInstructionIndex) {
    if (!is_known_instruction(byte)) return fail(RxEvent::kBadInstruction);
  }

  // The CRC covers everything before the CRC field; LEN >= 3 puts that field at position 8 or later.
  if (position <= kInstructionIndex || position + kCrcBytes < expected_size_) crc_ = crc16_update(crc_, byte);
  scanned_ = position + 1;

  if (position > kLengthHighIndex && scanned_ == expected_size_) {
    const auto received_crc =
        static_cast<std::uint16_t>(buf_[expected_size_ - 2] | (buf_[expected_size_ - 1] << 8));
    if (received_crc != crc_) return fail(RxEvent::kCrcMismatch);
    packet_size_ = expected_size_;
    packet_pending_ = true;
    ++stats_.packets;
    return RxEvent::kPacketReady;
  }
  return RxEvent::kNone;
}

RxEvent Receiver::fail(RxEvent event) {
  switch (event) {
    case RxEvent::kBadId:
      ++stats_.bad_ids;
      break;
    case RxEvent::kLengthTooShort:
      ++stats_.length_errors;
      break;
    case RxEvent::kLengthTooLong:
      ++stats_.overflow_errors;
      break;
    case RxEvent::kBadInstruction:
      ++stats_.bad_instructions;
      break;
    case RxEvent::kCrcMismatch:
      ++stats_.crc_errors;
      break;
    case RxEvent::kNone:
    case RxEvent::kPacketReady:
    case RxEvent::kTimeout:
      break;
  }
  drop_candidate();
  return event;
}

void Receiver::release_packet() {
  if (!packet_pending_) return;
  packet_pending_ = false;
  remove_front(packet_size_);
}

void Receiver::drop_candidate() {
  // The candidate's first byte cannot start a packet; nor can anything before the next FF. Whatever follows
  // is re-scanned from its start.
  std::size_t count = 1;
  while (count < held_ && buf_[count] != kHeader[0]) ++count;
  count = std::min(count, held_);  // held_ is 0 only if nothing is held
  stats_.discarded_bytes += count;
  remove_front(count);
}

void Receiver::remove_front(std::size_t count) {
  if (count == 0) return;
  if (count < held_)  // a whole packet handed out usually leaves nothing behind it to move
    std::copy(buf_.begin() + static_cast<std::ptrdiff_t>(count),
              buf_.begin() + static_cast<std::ptrdiff_t>(held_), buf_.begin());
  held_ -= count;
  stale_end_ = stale_end_ > count ? stale_end_ - count : 0;
  scanned_ = 0;
  expected_size_ = 0;
  crc_ = 0;
}

}  // namespace airec::dxl
