// CRC-16 of Dynamixel Protocol 2.0 (CRC-16/BUYPASS): catalogue check value, table, incremental use, and the
// CRC of packets printed in the ROBOTIS e-manual.
#include "airec/dxl/crc.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cstdint>
#include <random>
#include <span>
#include <vector>

namespace airec::dxl {
namespace {

// Bit-by-bit reference, written from the definition (poly 0x8005, init 0, MSB first, no reflection, no final
// XOR).
std::uint16_t reference_crc(std::span<const std::uint8_t> bytes) {
  std::uint16_t crc = 0;
  for (const std::uint8_t byte : bytes) {
    crc = static_cast<std::uint16_t>(crc ^ (byte << 8));
    for (int bit = 0; bit < 8; ++bit) {
      crc = (crc & 0x8000u) != 0 ? static_cast<std::uint16_t>((crc << 1) ^ 0x8005)
                                 : static_cast<std::uint16_t>(crc << 1);
    }
  }
  return crc;
}

TEST(DxlCrc, CatalogueCheckValueOf123456789) {
  constexpr std::array<std::uint8_t, 9> kCheck{'1', '2', '3', '4', '5', '6', '7', '8', '9'};
  EXPECT_EQ(crc16(kCheck), 0xFEE8);
  static_assert(crc16(std::span<const std::uint8_t>(kCheck)) == 0xFEE8, "CRC must be usable at compile time");
}

TEST(DxlCrc, IsNotCrc16Arc) {
  // CRC-16/ARC (reflected) gives 0xBB3D for the same input; the e-manual's "IBM" wording invites that
  // mistake.
  constexpr std::array<std::uint8_t, 9> kCheck{'1', '2', '3', '4', '5', '6', '7', '8', '9'};
  EXPECT_NE(crc16(kCheck), 0xBB3D);
}

TEST(DxlCrc, TableMatchesBitwiseDefinition) {
  EXPECT_EQ(kCrcTable[0], 0x0000);
  EXPECT_EQ(kCrcTable[1], 0x8005);
  EXPECT_EQ(kCrcTable[2], 0x800F);
  EXPECT_EQ(kCrcTable[255], 0x0202);
  for (unsigned byte = 0; byte < 256; ++byte) {
    const std::array<std::uint8_t, 1> one{static_cast<std::uint8_t>(byte)};
    EXPECT_EQ(crc16(one), reference_crc(one)) << byte;
  }
}

// The two-bytes-a-step path of crc16_update (kCrcTable2) against the bit-by-bit definition: every pair of
// bytes from every CRC state is too many (2^32), so every pair from 64 random states, and random data of
// every length 0-300 (odd lengths end on the one-byte step), fed whole and in random pieces.
TEST(DxlCrc, TwoBytesAStepMatchesBitwiseDefinition) {
  std::mt19937 rng(20261212);
  for (int state = 0; state < 64; ++state) {
    const auto crc = static_cast<std::uint16_t>(rng());
    for (unsigned pair = 0; pair < 65536; ++pair) {
      const auto b0 = static_cast<std::uint8_t>(pair >> 8), b1 = static_cast<std::uint8_t>(pair);
      ASSERT_EQ(crc16_update2(crc, b0, b1), crc16_update(crc16_update(crc, b0), b1));
    }
  }
  std::vector<std::uint8_t> data(300);
  for (std::size_t n = 0; n <= data.size(); ++n) {
    for (auto& b : data) b = static_cast<std::uint8_t>(rng());
    const auto bytes = std::span<const std::uint8_t>(data.data(), n);
    const std::uint16_t want = reference_crc(bytes);
    ASSERT_EQ(crc16(bytes), want) << n;
    std::uint16_t crc = 0;
    for (std::size_t at = 0; at < n;) {
      const std::size_t piece = std::min<std::size_t>(n - at, 1 + rng() % 7);
      crc = crc16_update(crc, bytes.subspan(at, piece));
      at += piece;
    }
    ASSERT_EQ(crc, want) << n;
  }
}

// The four-bytes-a-step path of crc16_update (kCrcTable3, kCrcTable4): each table against its definition
// (the byte then two or three zero bytes, bit by bit), four bytes from random states against four single
// steps, and the lengths 0-300 of the test above, which end on every mix of the 4-, 2- and 1-byte steps.
TEST(DxlCrc, FourBytesAStepMatchesBitwiseDefinition) {
  for (unsigned a = 0; a < 256; ++a) {
    const std::array<std::uint8_t, 3> two{static_cast<std::uint8_t>(a), 0, 0};
    const std::array<std::uint8_t, 4> three{static_cast<std::uint8_t>(a), 0, 0, 0};
    ASSERT_EQ(kCrcTable3[a], reference_crc(two)) << a;
    ASSERT_EQ(kCrcTable4[a], reference_crc(three)) << a;
  }
  std::mt19937 rng(4);
  for (int trial = 0; trial < 1'000'000; ++trial) {
    const auto crc = static_cast<std::uint16_t>(rng());
    const std::uint32_t w = rng();
    const std::array<std::uint8_t, 4> b{static_cast<std::uint8_t>(w), static_cast<std::uint8_t>(w >> 8),
                                        static_cast<std::uint8_t>(w >> 16),
                                        static_cast<std::uint8_t>(w >> 24)};
    std::uint16_t want = crc;
    for (const std::uint8_t x : b) want = crc16_update(want, x);
    ASSERT_EQ(crc16_update(crc, b), want) << trial;
  }
}

// The eight-bytes-a-step path (kCrcTable5 .. kCrcTable8, 2026-12-17): each table against its definition (the
// byte then four to seven zero bytes, bit by bit), and eight bytes from random states, at every alignment of
// the buffer (the word load is unaligned on the M4), against eight single steps.
TEST(DxlCrc, EightBytesAStepMatchesBitwiseDefinition) {
  const std::array<const std::array<std::uint16_t, 256>*, 4> tables{&kCrcTable5, &kCrcTable6, &kCrcTable7,
                                                                    &kCrcTable8};
  for (unsigned a = 0; a < 256; ++a) {
    for (std::size_t t = 0; t < tables.size(); ++t) {
      std::array<std::uint8_t, 8> bytes{};
      bytes[0] = static_cast<std::uint8_t>(a);
      ASSERT_EQ((*tables[t])[a], reference_crc(std::span<const std::uint8_t>(bytes.data(), t + 5)))
          << a << " table " << t + 5;
    }
  }
  std::mt19937 rng(8);
  std::array<std::uint8_t, 16> buffer{};
  for (int trial = 0; trial < 200'000; ++trial) {
    const auto crc = static_cast<std::uint16_t>(rng());
    const std::size_t at = static_cast<std::size_t>(trial) % 8;
    for (std::size_t i = 0; i < 8; ++i) buffer[at + i] = static_cast<std::uint8_t>(rng());
    const std::span<const std::uint8_t> b(buffer.data() + at, 8);
    std::uint16_t want = crc;
    for (const std::uint8_t x : b) want = crc16_update(want, x);
    ASSERT_EQ(crc16_update(crc, b), want) << trial;
  }
}

TEST(DxlCrc, EmptyInputIsInitialValue) {
  EXPECT_EQ(crc16(std::span<const std::uint8_t>()), 0);
}

TEST(DxlCrc, IncrementalEqualsOneShotAtEverySplit) {
  std::array<std::uint8_t, 64> data{};
  std::uint32_t state = 0x1234567u;
  for (auto& byte : data) {
    state ^= state << 13;
    state ^= state >> 17;
    state ^= state << 5;
    byte = static_cast<std::uint8_t>(state);
  }
  const std::uint16_t whole = crc16(data);
  EXPECT_EQ(whole, reference_crc(data));
  for (std::size_t split = 0; split <= data.size(); ++split) {
    const std::span<const std::uint8_t> all(data);
    EXPECT_EQ(crc16_update(crc16(all.first(split)), all.subspan(split)), whole) << split;
  }
}

TEST(DxlCrc, EmanualPingInstructionPacket) {
  // e-manual Protocol 2.0, "Ping (0x01)", Example 1: FF FF FD 00 01 03 00 01 | 19 4E (CRC sent low byte
  // first).
  constexpr std::array<std::uint8_t, 8> kPingWithoutCrc{0xFF, 0xFF, 0xFD, 0x00, 0x01, 0x03, 0x00, 0x01};
  EXPECT_EQ(crc16(kPingWithoutCrc), 0x4E19);
}

TEST(DxlCrc, EmanualFastSyncReadReplyRunningCrcs) {
  // e-manual Protocol 2.0, "Fast Sync Read (0x8A)", Example: each servo's CRC is the CRC of the reply so far.
  constexpr std::array<std::uint8_t, 28> kReply{0xFF, 0xFF, 0xFD, 0x00, 0xFE, 0x19, 0x00, 0x55, 0x00, 0x03,
                                                0xA6, 0x00, 0x00, 0x00, 0x84, 0x08, 0x00, 0x07, 0x1F, 0x08,
                                                0x00, 0x00, 0x16, 0xCA, 0x00, 0x04, 0xFF, 0x03};
  const std::span<const std::uint8_t> reply(kReply);
  EXPECT_EQ(crc16(reply.first(14)), 0x0884);  // after ID 3's data
  EXPECT_EQ(crc16(reply.first(22)), 0xCA16);  // after ID 7's data
}

}  // namespace
}  // namespace airec::dxl
