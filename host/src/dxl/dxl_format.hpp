// Turning Dynamixel packets into text and back for `airec dxl`: hex parsing, and a field-by-field description
// of any instruction or status packet (text or JSON). Host-only; the codec itself is common/ (airec/dxl).
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

namespace airec::host {

// Parses hex bytes: "FF FF FD 00", "FFFFFD00", "0xFF,0xFF" and any mix of separators. nullopt with `error`
// set (naming the offending token) if a token is not hex or has an odd number of digits.
std::optional<std::vector<std::uint8_t>> parse_hex_bytes(const std::vector<std::string>& tokens,
                                                         std::string& error);

std::string to_hex(const std::vector<std::uint8_t>& bytes);

struct PacketDescription {
  bool ok = false;
  std::string error;  // why the packet is invalid (header, length, CRC, ...), when !ok
  std::string text;   // human-readable, one field per line
  std::string json;
};

// fast_read_data_length: for a Fast Sync Read reply (status from 0xFE), the bytes each servo returned; 0 to
// print the reply's parameters undivided.
PacketDescription describe_packet(const std::vector<std::uint8_t>& packet, int fast_read_data_length = 0);

}  // namespace airec::host
