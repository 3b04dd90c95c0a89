#include "bridge/slcan_codec.hpp"

namespace airec::host::bridge {

namespace {

constexpr char kHexUpper[] = "0123456789ABCDEF";
constexpr std::array<std::uint8_t, 16> kDlcToLength{0, 1, 2, 3, 4, 5, 6, 7, 8, 12, 16, 20, 24, 32, 48, 64};

int hex_value(char c) {
  if (c >= '0' && c <= '9') return c - '0';
  if (c >= 'A' && c <= 'F') return c - 'A' + 10;
  if (c >= 'a' && c <= 'f') return c - 'a' + 10;
  return -1;
}

// Parses `digits` hex characters at `p`; false on a non-hex character.
bool parse_hex(const char* p, std::size_t digits, std::uint32_t& out) {
  out = 0;
  for (std::size_t i = 0; i < digits; ++i) {
    const int v = hex_value(p[i]);
    if (v < 0) return false;
    out = out << 4 | static_cast<std::uint32_t>(v);
  }
  return true;
}

SlcanEvent bad(SlcanLineError e) {
  SlcanEvent ev;
  ev.kind = SlcanEventKind::kBadLine;
  ev.error = e;
  return ev;
}

}  // namespace

std::uint8_t slcan_dlc_to_length(std::uint8_t dlc) {
  return kDlcToLength[dlc & 0xF];
}

int slcan_length_to_dlc(std::uint8_t length_bytes) {
  for (std::size_t dlc = 0; dlc < kDlcToLength.size(); ++dlc)
    if (kDlcToLength[dlc] == length_bytes) return static_cast<int>(dlc);
  return -1;
}

const char* to_string(SlcanLineError e) {
  switch (e) {
    case SlcanLineError::kNone:
      return "no error";
    case SlcanLineError::kBadHex:
      return "bad hex digit";
    case SlcanLineError::kWrongLength:
      return "wrong number of data characters for the DLC";
    case SlcanLineError::kBadDlc:
      return "bad DLC";
    case SlcanLineError::kIdOutOfRange:
      return "CAN id out of range";
    case SlcanLineError::kOverlongLine:
      return "overlong line";
    case SlcanLineError::kUnknownCommand:
      return "unknown command";
  }
  return "?";
}

std::size_t encode_slcan_frame(const hal::CanFrame& frame, std::span<char> out) {
  if (frame.extended ? frame.id > 0x1FFFFFFF : frame.id > 0x7FF) return 0;
  if (!hal::is_valid_length(frame.fd, frame.length_bytes)) return 0;
  if (frame.bit_rate_switch && !frame.fd) return 0;
  const int dlc = slcan_length_to_dlc(frame.length_bytes);
  const std::size_t id_digits = frame.extended ? 8 : 3;
  const std::size_t size = 1 + id_digits + 1 + 2u * frame.length_bytes + 1;
  if (dlc < 0 || out.size() < size) return 0;
  char command = 't';
  if (frame.fd) command = frame.bit_rate_switch ? 'b' : 'd';
  if (frame.extended) command = static_cast<char>(command - 'a' + 'A');
  std::size_t n = 0;
  out[n++] = command;
  for (std::size_t d = id_digits; d-- > 0;) out[n++] = kHexUpper[(frame.id >> (4 * d)) & 0xF];
  out[n++] = kHexUpper[dlc];
  for (std::size_t i = 0; i < frame.length_bytes; ++i) {
    out[n++] = kHexUpper[frame.data[i] >> 4];
    out[n++] = kHexUpper[frame.data[i] & 0xF];
  }
  out[n++] = '\r';
  return n;
}

bool SlcanDecoder::push(std::uint8_t byte, SlcanEvent& out) {
  if (byte == '\a') {
    length_ = 0;
    overlong_ = false;
    out = SlcanEvent{};
    out.kind = SlcanEventKind::kNack;
    return true;
  }
  if (byte == '\r') {
    if (overlong_) {
      overlong_ = false;
      length_ = 0;
      return false;  // already reported when the line overflowed
    }
    decode_line(out);
    length_ = 0;
    return true;
  }
  if (byte == '\n' && length_ == 0) return false;
  if (overlong_) return false;
  if (length_ == line_.size()) {
    overlong_ = true;
    out = bad(SlcanLineError::kOverlongLine);
    return true;
  }
  line_[length_++] = static_cast<char>(byte);
  return false;
}

void SlcanDecoder::decode_line(SlcanEvent& out) const {
  out = SlcanEvent{};
  if (length_ == 0) {
    out.kind = SlcanEventKind::kAck;
    return;
  }
  const char* p = line_.data();
  const std::size_t n = length_;
  const char command = p[0];
  bool fd = false, brs = false, remote = false, extended = false;
  switch (command) {
    case 't':
      break;
    case 'T':
      extended = true;
      break;
    case 'r':
      remote = true;
      break;
    case 'R':
      remote = extended = true;
      break;
    case 'd':
      fd = true;
      break;
    case 'D':
      fd = extended = true;
      break;
    case 'b':
      fd = brs = true;
      break;
    case 'B':
      fd = brs = extended = true;
      break;
    case 'z':
    case 'Z':
      if (n != 1) {
        out = bad(SlcanLineError::kWrongLength);
        return;
      }
      out.kind = SlcanEventKind::kTxQueued;
      return;
    case 'F': {
      std::uint32_t flags = 0;
      if (n != 3) {
        out = bad(SlcanLineError::kWrongLength);
      } else if (!parse_hex(p + 1, 2, flags)) {
        out = bad(SlcanLineError::kBadHex);
      } else {
        out.kind = SlcanEventKind::kStatus;
        out.status_flags = static_cast<std::uint8_t>(flags);
      }
      return;
    }
    case 'V':
    case 'v':
    case 'N':
      out.kind = SlcanEventKind::kInfo;
      return;
    default:
      out = bad(SlcanLineError::kUnknownCommand);
      return;
  }

  const std::size_t id_digits = extended ? 8 : 3;
  if (n < 1 + id_digits + 1) {
    out = bad(SlcanLineError::kWrongLength);
    return;
  }
  std::uint32_t id = 0;
  if (!parse_hex(p + 1, id_digits, id)) {
    out = bad(SlcanLineError::kBadHex);
    return;
  }
  if (extended ? id > 0x1FFFFFFF : id > 0x7FF) {
    out = bad(SlcanLineError::kIdOutOfRange);
    return;
  }
  const int dlc = hex_value(p[1 + id_digits]);
  if (dlc < 0 || (!fd && dlc > 8)) {
    out = bad(SlcanLineError::kBadDlc);
    return;
  }
  hal::CanFrame& f = out.frame;
  f.id = id;
  f.extended = extended;
  f.fd = fd;
  f.bit_rate_switch = brs;
  f.length_bytes = slcan_dlc_to_length(static_cast<std::uint8_t>(dlc));
  const std::size_t data_start = 1 + id_digits + 1;
  const std::size_t data_chars = remote ? 0 : 2u * f.length_bytes;
  const std::size_t rest = n - data_start;
  if (rest != data_chars && rest != data_chars + 4) {
    out = bad(SlcanLineError::kWrongLength);
    return;
  }
  for (std::size_t i = 0; i < (remote ? 0u : f.length_bytes); ++i) {
    std::uint32_t byte = 0;
    if (!parse_hex(p + data_start + 2 * i, 2, byte)) {
      out = bad(SlcanLineError::kBadHex);
      return;
    }
    f.data[i] = static_cast<std::uint8_t>(byte);
  }
  if (rest == data_chars + 4) {
    std::uint32_t ms = 0;
    if (!parse_hex(p + data_start + data_chars, 4, ms)) {
      out = bad(SlcanLineError::kBadHex);
      return;
    }
    out.has_timestamp = true;
    out.timestamp_ms = static_cast<std::uint16_t>(ms);
  }
  out.kind = remote ? SlcanEventKind::kRemoteFrame : SlcanEventKind::kFrame;
}

}  // namespace airec::host::bridge
