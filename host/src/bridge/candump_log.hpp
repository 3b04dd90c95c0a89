// The candump log format, as `candump -l` / `candump -L` write it and canplayer, log2asc and python-can's
// CanutilsLogReader read it. One frame a line:
//
//   (1436509052.249713) can0 123#11223344            classic, 11-bit id as 3 hex digits
//   (1436509052.249713) can0 12345678#DEADBEEF       29-bit id as 8 hex digits
//   (1436509052.249713) can0 123##1AABBCCDDEEFF0011  CAN FD: '##', one flags nibble (1 = BRS, 2 = ESI), data
//   (1436509052.249713) can0 123#R                   remote frame (an optional digit after R: its DLC)
//   (1436509052.249713) can0 20000004#0004000000000000  error frame: CAN_ERR_FLAG | error class, 8 data bytes
//
// Semantics follow can-utils' lib.c (sprint_canframe / parse_canframe): seconds zero-padded to 10 digits,
// microseconds to 6; upper-case hex; the interface name right-aligned to the longest name of the log
// (candump's
// "%*s"); data bytes may be separated by '.' when read; candump -x's trailing " R"/" T" is accepted and
// ignored. Not supported: classic frames with a DLC above 8 (lib.c's "_" suffix), lines longer than
// kCandumpMaxLineBytes.
//
// Formatting and parsing are allocation-free (the fuzz target and the bridge's writer thread rely on it). The
// reader and the writer do file I/O and are for set-up, replay and the logging thread, never the RT loop
// itself: the loop only calls CandumpLogWriter::log(), which copies the frame into a preallocated ring.
#pragma once

#include <array>
#include <atomic>
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <ctime>
#include <fstream>
#include <memory>
#include <span>
#include <stdexcept>
#include <string>
#include <string_view>
#include <thread>
#include <vector>

#include "airec/hal/can_frame.hpp"

namespace airec::host::bridge {

inline constexpr std::uint32_t kCanErrorFlag = 0x20000000;    // CAN_ERR_FLAG of linux/can.h
inline constexpr std::uint32_t kCanErrorMask = 0x1FFFFFFF;    // CAN_ERR_MASK: the error class bits
inline constexpr std::uint8_t kCanFdFlagBrs = 0x01;           // CANFD_BRS
inline constexpr std::uint8_t kCanFdFlagEsi = 0x02;           // CANFD_ESI
inline constexpr std::size_t kCandumpMaxInterfaceChars = 15;  // IFNAMSIZ - 1
// "(" 20 digits "." 6 ") " name " " 8-digit id "##" flag 128 hex digits, " R", "\n", with room to spare.
inline constexpr std::size_t kCandumpMaxLineBytes = 256;
// The writer's ring: 16384 records are ~2.7 s of both arms at 1 kHz (state, command, raw target each).
inline constexpr std::size_t kCandumpDefaultRingRecords = 16384;

enum class CandumpFrameKind : std::uint8_t {
  kData,    // frame holds id, extended, fd, bit_rate_switch, length_bytes, data
  kRemote,  // frame holds id, extended and the requested DLC in length_bytes (0..8); no data
  kError,   // frame.id holds the error class bits (without CAN_ERR_FLAG), data its 8 bytes; extended is true
};

struct CandumpRecord {
  std::uint64_t time_ns = 0;  // CLOCK_REALTIME; the file keeps microseconds
  CandumpFrameKind kind = CandumpFrameKind::kData;
  bool error_state_indicator = false;  // CAN FD ESI flag (the sender was error-passive)
  hal::CanFrame frame{};

  std::string_view interface_name() const { return {interface_chars.data(), interface_length}; }
  // False (and unchanged) when the name is empty, longer than 15 characters or holds a space or '#'.
  bool set_interface_name(std::string_view name);

  std::array<char, kCandumpMaxInterfaceChars + 1> interface_chars{};
  std::uint8_t interface_length = 0;
};

// Why a line is not a candump record: a static message and the 1-based column where the problem starts.
struct CandumpParseResult {
  bool ok = true;
  std::size_t column = 0;
  const char* message = "";
  explicit operator bool() const { return ok; }
};

// Parses one line (a trailing "\n" or "\r\n" is allowed). Never allocates; `out` is unspecified on failure.
CandumpParseResult parse_candump_line(std::string_view line, CandumpRecord& out);

// Writes the line for `record`, with its "\n", into `out`; returns the bytes written, 0 if the record is not
// representable (id out of range, a length CAN cannot carry, bad interface) or `out` is too small.
// `interface_width` right-aligns the name as candump does for logs of several interfaces (0: no padding).
std::size_t format_candump_line(const CandumpRecord& record, std::span<char> out,
                                std::size_t interface_width = 0);
// Same for a data frame on `interface_name`.
std::size_t format_candump_line(std::uint64_t time_ns, std::string_view interface_name,
                                const hal::CanFrame& frame, std::span<char> out,
                                std::size_t interface_width = 0);

// Reads a candump log record by record; blank lines are skipped. A bad line throws std::runtime_error naming
// "file:line:column: what" and quoting the line.
class CandumpLogReader {
 public:
  explicit CandumpLogReader(const std::string& path);  // throws std::runtime_error if it cannot be opened
  bool next(CandumpRecord& out);                       // false at the end of the file
  std::size_t line_number() const { return line_number_; }

 private:
  std::string path_;
  std::ifstream in_;
  std::string line_;
  std::size_t line_number_ = 0;
};

// How a CandumpLogWriter opens its file.
enum class LogFileMode : std::uint8_t {
  kReplace,    // create, or truncate an existing file (the replay's --output: a product of the command)
  kCreateNew,  // create; an existing file is never touched (CandumpLogExists is thrown instead)
};
struct CandumpLogExists : std::runtime_error {
  using std::runtime_error::runtime_error;
};

// Records frames from the bridge's real-time thread to a candump log without blocking it: log() copies the
// frame into a preallocated single-producer single-consumer ring (one producer thread only) and returns; a
// writer thread formats and writes. When the ring is full the frame is dropped and counted, never waited for.
class CandumpLogWriter {
 public:
  // Creates `path` (see LogFileMode); throws std::runtime_error naming it if that fails or a name is
  // unusable.
  CandumpLogWriter(const std::string& path, std::vector<std::string> interface_names,
                   std::size_t ring_capacity_records = kCandumpDefaultRingRecords,
                   LogFileMode mode = LogFileMode::kReplace);
  ~CandumpLogWriter();  // close()
  CandumpLogWriter(const CandumpLogWriter&) = delete;
  CandumpLogWriter& operator=(const CandumpLogWriter&) = delete;

  // Real-time safe: no allocation, no lock, no system call. False (and counted in dropped()) when the ring is
  // full, the writer is closed, or interface_index names no interface.
  bool log(std::uint64_t time_ns, int interface_index, const hal::CanFrame& frame,
           CandumpFrameKind kind = CandumpFrameKind::kData);

  // Writes everything still in the ring, flushes and closes the file. Idempotent. Not concurrent with log().
  void close();

  std::uint64_t dropped() const { return dropped_.load(std::memory_order_relaxed); }
  std::uint64_t written() const { return written_.load(std::memory_order_relaxed); }
  // Records that could not be formatted or written (disk full...); the first error's text is in write_error()
  // after close().
  std::uint64_t write_failures() const { return write_failures_.load(std::memory_order_relaxed); }
  const std::string& write_error() const { return write_error_; }

 private:
  struct Entry {
    std::uint64_t time_ns;
    std::uint8_t interface_index;
    CandumpFrameKind kind;
    hal::CanFrame frame;
  };
  void run();
  bool drain();  // true if it wrote anything

  std::string path_;
  std::vector<std::string> interface_names_;
  std::size_t interface_width_ = 0;
  std::vector<Entry> ring_;
  // Monotonic counts; slot = count % ring_.size(). The producer owns head_, the writer thread tail_.
  alignas(64) std::atomic<std::uint64_t> head_{0};
  alignas(64) std::atomic<std::uint64_t> tail_{0};
  alignas(64) std::atomic<std::uint64_t> dropped_{0};
  std::atomic<std::uint64_t> written_{0};
  std::atomic<std::uint64_t> write_failures_{0};
  std::atomic<bool> stopping_{false};
  bool closed_ = false;
  std::FILE* file_ = nullptr;
  std::string write_error_;
  std::thread thread_;
};

// `path` with a UTC time (and a count from n = 2 on) before its extension: session.log at 2026-12-17
// 05:40:12 UTC -> session-20261217T054012Z.log; n = 2 -> session-20261217T054012Z-2.log.
std::string timestamped_log_path(const std::string& path, std::time_t utc_s, int n = 1);

// The log of a live session (`airec bridge --log PATH`), which never overwrites an earlier session: PATH
// itself if it does not exist, else timestamped_log_path(PATH, now_utc_s, n) for the first n that does not
// (a service restarted twice within a second gets -2). The path taken is in chosen_path. Throws
// std::runtime_error if no file can be created.
std::unique_ptr<CandumpLogWriter> create_session_log(const std::string& path,
                                                     std::vector<std::string> interface_names,
                                                     std::time_t now_utc_s, std::string& chosen_path);

}  // namespace airec::host::bridge
