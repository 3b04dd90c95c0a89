// The CRC of Dynamixel Protocol 2.0: CRC-16 with polynomial 0x8005, initial value 0, not reflected, no final
// XOR (catalogue name CRC-16/BUYPASS, check value of "123456789" = 0xFEE8). Not CRC-16/ARC, although some
// texts call it "IBM": ARC is the reflected variant and gives 0xBB3D. Computed over the packet from the
// header to the last parameter, after byte stuffing; sent low byte first.
#pragma once

#include <array>
#include <bit>
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <span>

namespace airec::dxl {

inline constexpr std::uint16_t kCrcPolynomial = 0x8005;

namespace detail {
constexpr std::array<std::uint16_t, 256> make_crc_table() {
  std::array<std::uint16_t, 256> table{};
  for (std::size_t byte = 0; byte < table.size(); ++byte) {
    auto crc = static_cast<std::uint16_t>(byte << 8);
    for (int bit = 0; bit < 8; ++bit) {
      crc = (crc & 0x8000u) != 0 ? static_cast<std::uint16_t>((crc << 1) ^ kCrcPolynomial)
                                 : static_cast<std::uint16_t>(crc << 1);
    }
    table[byte] = crc;
  }
  return table;
}
}  // namespace detail

// Built at compile time: a const object with static storage, so the linker puts it in flash on the MCU
// (.rodata), 512 bytes that buy one table look-up per byte instead of eight shifts.
inline constexpr std::array<std::uint16_t, 256> kCrcTable = detail::make_crc_table();

constexpr std::uint16_t crc16_update(std::uint16_t crc, std::uint8_t byte) {
  const auto index = static_cast<std::uint8_t>((crc >> 8) ^ byte);
  return static_cast<std::uint16_t>((crc << 8) ^ kCrcTable[index]);
}

namespace detail {
// kCrcTable2[a]: the CRC update of a byte a followed by a zero byte. With it, two bytes b0 b1 are one step,
// crc' = kCrcTable2[x >> 8] ^ kCrcTable[x & 0xFF] for x = crc ^ (b0 << 8 | b1), because the update is linear
// (slicing-by-2). Another 512 bytes of flash for 5.5 instead of 8 instructions a byte on the M4
// (2026-12-12; tests/unit/dxl/crc_test.cpp checks it against the bit-by-bit definition).
constexpr std::array<std::uint16_t, 256> make_crc_table2() {
  std::array<std::uint16_t, 256> table{};
  for (std::size_t a = 0; a < table.size(); ++a) {
    const std::uint16_t t = kCrcTable[a];
    table[a] = static_cast<std::uint16_t>((t << 8) ^ kCrcTable[t >> 8]);
  }
  return table;
}
}  // namespace detail
inline constexpr std::array<std::uint16_t, 256> kCrcTable2 = detail::make_crc_table2();

// Two bytes, b0 first: the same as crc16_update(crc16_update(crc, b0), b1).
constexpr std::uint16_t crc16_update2(std::uint16_t crc, std::uint8_t b0, std::uint8_t b1) {
  const auto x = static_cast<std::uint16_t>(crc ^ ((b0 << 8) | b1));
  return static_cast<std::uint16_t>(kCrcTable2[x >> 8] ^ kCrcTable[x & 0xFFu]);
}

namespace detail {
// The update of a table's byte followed by one more zero byte: kCrcTable -> kCrcTable2 -> kCrcTable3 -> ...
constexpr std::array<std::uint16_t, 256> one_more_zero_byte(const std::array<std::uint16_t, 256>& from) {
  std::array<std::uint16_t, 256> table{};
  for (std::size_t a = 0; a < table.size(); ++a) {
    const std::uint16_t t = from[a];
    table[a] = static_cast<std::uint16_t>((t << 8) ^ kCrcTable[t >> 8]);
  }
  return table;
}
}  // namespace detail
// kCrcTable3[a] .. kCrcTable8[a]: a followed by two .. seven zero bytes. Eight bytes b0..b7 are then one
// step (slicing-by-8): with x = crc ^ (b0 << 8 | b1), crc' = kCrcTable8[x >> 8] ^ kCrcTable7[x & 0xFF] ^
// kCrcTable6[b2] ^ ... ^ kCrcTable[b7]. The 124 CRC'd bytes of the leader's Fast Sync Read reply and the 27
// of its Goal Current write are worth the 3 KiB of flash over one table: 2026-12-17, ~3.9 instructions a byte
// on the M4 against 5.75 for slicing-by-4 inlined where it spilled its table addresses (tests/unit/dxl/
// crc_test.cpp checks every table and the span path against the bit-by-bit definition).
inline constexpr std::array<std::uint16_t, 256> kCrcTable3 = detail::one_more_zero_byte(kCrcTable2);
inline constexpr std::array<std::uint16_t, 256> kCrcTable4 = detail::one_more_zero_byte(kCrcTable3);
inline constexpr std::array<std::uint16_t, 256> kCrcTable5 = detail::one_more_zero_byte(kCrcTable4);
inline constexpr std::array<std::uint16_t, 256> kCrcTable6 = detail::one_more_zero_byte(kCrcTable5);
inline constexpr std::array<std::uint16_t, 256> kCrcTable7 = detail::one_more_zero_byte(kCrcTable6);
inline constexpr std::array<std::uint16_t, 256> kCrcTable8 = detail::one_more_zero_byte(kCrcTable7);

namespace detail {
// The first four bytes at p as a big-endian word (b0 in the top byte), in one load on a little-endian
// machine (the M4 allows unaligned word loads).
inline std::uint32_t load_u32_be(const std::uint8_t* p) {
  std::uint32_t w = 0;
  std::memcpy(&w, p, sizeof w);
  if constexpr (std::endian::native == std::endian::little) w = __builtin_bswap32(w);
  return w;
}

// The run-time path of crc16_update over a span. Out of line: inlined into the Dynamixel receive path, the
// loop had too few registers left for its table addresses and reloaded them from the stack every step.
[[gnu::noinline]] inline std::uint16_t crc16_update_sliced(std::uint16_t crc, const std::uint8_t* p,
                                                           std::size_t size) {
  // 32 bits inside the loops: the tables' entries are 16-bit, so no truncation is needed per step.
  std::uint32_t c = crc;
  for (const std::uint8_t* end = p + (size & ~std::size_t{7}); p != end; p += 8) {
    const std::uint32_t x = load_u32_be(p) ^ (c << 16);
    c = std::uint32_t{kCrcTable8[x >> 24]} ^ kCrcTable7[(x >> 16) & 0xFFu] ^ kCrcTable6[(x >> 8) & 0xFFu] ^
        kCrcTable5[x & 0xFFu] ^ kCrcTable4[p[4]] ^ kCrcTable3[p[5]] ^ kCrcTable2[p[6]] ^ kCrcTable[p[7]];
  }
  if ((size & 4u) != 0) {
    const std::uint32_t x = load_u32_be(p) ^ (c << 16);
    c = std::uint32_t{kCrcTable4[x >> 24]} ^ kCrcTable3[(x >> 16) & 0xFFu] ^ kCrcTable2[(x >> 8) & 0xFFu] ^
        kCrcTable[x & 0xFFu];
    p += 4;
  }
  if ((size & 2u) != 0) {
    const std::uint32_t x = c ^ ((std::uint32_t{p[0]} << 8) | p[1]);
    c = std::uint32_t{kCrcTable2[(x >> 8) & 0xFFu]} ^ kCrcTable[x & 0xFFu];
    p += 2;
  }
  auto result = static_cast<std::uint16_t>(c);
  if ((size & 1u) != 0) result = crc16_update(result, *p);
  return result;
}
}  // namespace detail

// Continues a CRC over more bytes; start from 0. Feeding a packet in pieces gives the same CRC as in one go,
// which is how the receiver checks a packet byte by byte and how the Fast Sync Read reply's running CRCs are
// formed.
constexpr std::uint16_t crc16_update(std::uint16_t crc, std::span<const std::uint8_t> bytes) {
  if (std::is_constant_evaluated()) {
    for (const std::uint8_t b : bytes) crc = crc16_update(crc, b);
    return crc;
  }
  return detail::crc16_update_sliced(crc, bytes.data(), bytes.size());
}

constexpr std::uint16_t crc16(std::span<const std::uint8_t> bytes) {
  return crc16_update(0, bytes);
}

}  // namespace airec::dxl
