// slcan: the Lawicel CAN232/CANUSB ASCII protocol that USB-serial CAN adapters speak (CANable, candleLight
// boards flashed with slcan firmware, USBtin, Lawicel), plus the CAN FD extension of the CANable 2.0
// firmware.
//
// Supported, both directions (a frame line ends with '\r'):
//   tIIILDD..           classic, 11-bit id (3 hex digits), DLC 0..8, DLC bytes as hex
//   TIIIIIIIILDD..      classic, 29-bit id (8 hex digits)
//   dIIILDD.. DIIIIIIIILDD..  CAN FD without bit-rate switch; DLC nibble 0..F = 0..8,12,16,20,24,32,48,64
//   bytes bIIILDD.. BIIIIIIIILDD..  CAN FD with bit-rate switch
// Received only (decoded and reported, never returned as data: the bridge does not use remote frames):
//   rIIIL RIIIIIIIIL    remote frames
// Replies the decoder recognises: '\r' ACK, '\a' (BELL) NACK, "z\r"/"Z\r" (Lawicel's "frame queued" reply to
// t/T), "Fxx\r" (status flags, Lawicel bits: 0 RX FIFO full, 1 TX FIFO full, 2 error warning, 3 data overrun,
// 5 error passive, 6 arbitration lost, 7 bus error), "V..\r"/"v..\r"/"N..\r" (version, serial: ignored text).
// With timestamps on (Z1), every received frame line carries 4 more hex digits: milliseconds 0..59999.
//
// Not supported: the CANable 2.0 "Z" Tx-event reports and "I"/"i" controller info replies of newer forks
// (they decode as kUnknownCommand lines and are skipped), "s"/"y" custom bit timing, ESI (slcan lines cannot
// carry it), the Linux slcan driver's "e" error lines, and the 32-bit microsecond timestamps of some forks
// (they decode as lines of the wrong length). The encoder never emits remote frames.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <span>

#include "airec/hal/can_frame.hpp"

namespace airec::host::bridge {

// 'T' + 8 id + DLC + 128 data + 4 timestamp = 142; a little more so that a slightly odd adapter is reported
// as such rather than as an overlong line.
inline constexpr std::size_t kSlcanMaxLineBytes = 160;

// 0..15 -> bytes, per ISO 11898-1 (classic frames use 0..8 only).
std::uint8_t slcan_dlc_to_length(std::uint8_t dlc);
// Bytes -> DLC, or -1 when no DLC has exactly that length.
int slcan_length_to_dlc(std::uint8_t length_bytes);

// Writes the transmit line for `frame`, with its '\r', into `out`; returns the bytes written, 0 when the
// frame is not valid (id out of range, a length the DLC cannot express, BRS without FD) or `out` is too
// small.
std::size_t encode_slcan_frame(const hal::CanFrame& frame, std::span<char> out);

enum class SlcanEventKind : std::uint8_t {
  kNone,
  kFrame,        // frame (+ timestamp_ms if has_timestamp)
  kRemoteFrame,  // frame.id / extended / length_bytes hold the request; no data
  kAck,          // '\r' alone: the last command succeeded
  kNack,         // '\a': the last command failed
  kTxQueued,     // "z\r" or "Z\r"
  kStatus,       // "Fxx\r": status_flags
  kInfo,         // "V..", "v..", "N..": version or serial number text (not kept)
  kBadLine,      // error says why; the decoder resynchronised at the '\r'
};

enum class SlcanLineError : std::uint8_t {
  kNone,
  kBadHex,          // a character that should be a hex digit is not
  kWrongLength,     // more or fewer data characters than the DLC says (and not a 4-digit timestamp)
  kBadDlc,          // DLC digit above 8 in a classic frame, or not hex
  kIdOutOfRange,    // 11-bit id above 7FF or 29-bit id above 1FFFFFFF
  kOverlongLine,    // more than kSlcanMaxLineBytes before '\r'
  kUnknownCommand,  // a first character that is not a frame or a known reply
};
const char* to_string(SlcanLineError e);

inline constexpr std::uint8_t kSlcanStatusRxFifoFull = 0x01;
inline constexpr std::uint8_t kSlcanStatusTxFifoFull = 0x02;
inline constexpr std::uint8_t kSlcanStatusErrorWarning = 0x04;
inline constexpr std::uint8_t kSlcanStatusDataOverrun = 0x08;
inline constexpr std::uint8_t kSlcanStatusErrorPassive = 0x20;
inline constexpr std::uint8_t kSlcanStatusArbitrationLost = 0x40;
inline constexpr std::uint8_t kSlcanStatusBusError = 0x80;

struct SlcanEvent {
  SlcanEventKind kind = SlcanEventKind::kNone;
  SlcanLineError error = SlcanLineError::kNone;
  hal::CanFrame frame{};
  bool has_timestamp = false;
  std::uint16_t timestamp_ms = 0;  // the adapter's free-running 0..59999 ms counter (Z1)
  std::uint8_t status_flags = 0;
};

// Streaming decoder: bytes in, in chunks split anywhere; one event at a time out. Fixed buffer, no
// allocation; any byte sequence is safe. A line longer than kSlcanMaxLineBytes is reported once
// (kOverlongLine) and its remaining bytes are skipped up to the next '\r'. A '\n' (some adapters send "\r\n")
// is ignored. A BELL ends whatever partial line came before it (adapters send it alone, in place of the
// '\r').
class SlcanDecoder {
 public:
  // True when `out` holds an event completed by this byte.
  bool push(std::uint8_t byte, SlcanEvent& out);
  void reset() {
    length_ = 0;
    overlong_ = false;
  }

 private:
  void decode_line(SlcanEvent& out) const;

  std::array<char, kSlcanMaxLineBytes> line_{};
  std::size_t length_ = 0;
  bool overlong_ = false;
};

}  // namespace airec::host::bridge
