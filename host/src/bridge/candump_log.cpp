#include "bridge/candump_log.hpp"

#include <fcntl.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <chrono>
#include <cstring>
#include <stdexcept>

namespace airec::host::bridge {

namespace {

constexpr std::uint64_t kNsPerSecond = 1'000'000'000ull;
constexpr char kHexUpper[] = "0123456789ABCDEF";

int hex_value(char c) {
  if (c >= '0' && c <= '9') return c - '0';
  if (c >= 'A' && c <= 'F') return c - 'A' + 10;
  if (c >= 'a' && c <= 'f') return c - 'a' + 10;
  return -1;
}

bool is_blank(char c) {
  return c == ' ' || c == '\t';
}

// Appends to a fixed buffer; remembers overflow instead of checking every call.
class LineBuilder {
 public:
  explicit LineBuilder(std::span<char> out) : out_(out) {}
  void put(char c) {
    if (size_ < out_.size()) {
      out_[size_++] = c;
    } else {
      overflow_ = true;
    }
  }
  void put(std::string_view s) {
    for (char c : s) put(c);
  }
  void put_hex(std::uint32_t value, int digits) {
    for (int d = digits - 1; d >= 0; --d) put(kHexUpper[(value >> (4 * d)) & 0xF]);
  }
  void put_decimal(std::uint64_t value, int min_digits) {
    char digits[20];
    int n = 0;
    do {
      digits[n++] = static_cast<char>('0' + value % 10);
      value /= 10;
    } while (value != 0);
    for (int pad = n; pad < min_digits; ++pad) put('0');
    while (n > 0) put(digits[--n]);
  }
  std::size_t finish() const { return overflow_ ? 0 : size_; }

 private:
  std::span<char> out_;
  std::size_t size_ = 0;
  bool overflow_ = false;
};

bool valid_interface_name(std::string_view name) {
  if (name.empty() || name.size() > kCandumpMaxInterfaceChars) return false;
  for (char c : name)
    if (c == '#' || c == '(' || static_cast<unsigned char>(c) <= ' ' || static_cast<unsigned char>(c) >= 0x7F)
      return false;
  return true;
}

// The parser's cursor over one line; errors carry the 1-based column.
class Cursor {
 public:
  explicit Cursor(std::string_view s) : s_(s) {}
  bool at_end() const { return pos_ >= s_.size(); }
  char peek() const { return at_end() ? '\0' : s_[pos_]; }
  char take() { return at_end() ? '\0' : s_[pos_++]; }
  std::size_t pos() const { return pos_; }
  CandumpParseResult fail(const char* message) const { return {false, pos_ + 1, message}; }
  CandumpParseResult fail_at(std::size_t pos, const char* message) const { return {false, pos + 1, message}; }

 private:
  std::string_view s_;
  std::size_t pos_ = 0;
};

// Data bytes as lib.c reads them: pairs of hex digits, '.' allowed between bytes.
CandumpParseResult parse_data(Cursor& c, std::size_t max_bytes, hal::CanFrame& frame) {
  std::size_t count = 0;
  while (!c.at_end() && !is_blank(c.peek()) && c.peek() != '_') {
    if (c.peek() == '.') {
      c.take();
      continue;
    }
    const std::size_t start = c.pos();
    const int hi = hex_value(c.take());
    if (hi < 0) return c.fail_at(start, "bad hex digit in the data");
    if (c.at_end() || is_blank(c.peek()) || c.peek() == '_')
      return c.fail_at(start, "odd number of hex digits in the data");
    const int lo = hex_value(c.take());
    if (lo < 0) return c.fail_at(start + 1, "bad hex digit in the data");
    if (count == max_bytes)
      return c.fail_at(start, max_bytes == hal::kCanFdMaxBytes ? "more than 64 data bytes in a CAN FD frame"
                                                               : "more than 8 data bytes in a classic frame");
    frame.data[count++] = static_cast<std::uint8_t>(hi << 4 | lo);
  }
  frame.length_bytes = static_cast<std::uint8_t>(count);
  return {};
}

}  // namespace

bool CandumpRecord::set_interface_name(std::string_view name) {
  if (!valid_interface_name(name)) return false;
  interface_chars.fill('\0');
  std::memcpy(interface_chars.data(), name.data(), name.size());
  interface_length = static_cast<std::uint8_t>(name.size());
  return true;
}

CandumpParseResult parse_candump_line(std::string_view line, CandumpRecord& out) {
  if (!line.empty() && line.back() == '\n') line.remove_suffix(1);
  if (!line.empty() && line.back() == '\r') line.remove_suffix(1);
  Cursor c(line);
  out = CandumpRecord{};

  // (seconds.fraction)
  if (c.take() != '(') return c.fail_at(0, "expected '(' opening the timestamp");
  std::uint64_t seconds = 0;
  std::size_t digits = 0;
  // The largest whole second whose nanoseconds, plus a fraction, still fit in 64 bits.
  constexpr std::uint64_t kMaxSeconds = UINT64_MAX / kNsPerSecond - 1;
  while (c.peek() >= '0' && c.peek() <= '9') {
    seconds = seconds * 10 + static_cast<std::uint64_t>(c.peek() - '0');
    if (seconds > kMaxSeconds) return c.fail("timestamp out of range");
    c.take();
    ++digits;
  }
  if (digits == 0) return c.fail("expected the timestamp's seconds");
  if (c.take() != '.') return c.fail_at(c.pos() - (c.at_end() ? 0 : 1), "expected '.' in the timestamp");
  std::uint64_t fraction_ns = 0;
  std::uint64_t scale = kNsPerSecond;
  digits = 0;
  while (c.peek() >= '0' && c.peek() <= '9') {
    if (++digits > 9) return c.fail("more than 9 digits of fractional seconds");
    scale /= 10;
    fraction_ns += static_cast<std::uint64_t>(c.take() - '0') * scale;
  }
  if (digits == 0) return c.fail("expected the timestamp's fractional seconds");
  if (c.peek() != ')') return c.fail("expected ')' closing the timestamp");
  c.take();
  out.time_ns = seconds * kNsPerSecond + fraction_ns;

  // interface (candump right-aligns it, so any number of blanks)
  if (!is_blank(c.peek())) return c.fail("expected a space after the timestamp");
  while (is_blank(c.peek())) c.take();
  const std::size_t name_start = c.pos();
  while (!c.at_end() && !is_blank(c.peek())) c.take();
  const std::string_view name = line.substr(name_start, c.pos() - name_start);
  if (name.empty()) return c.fail("expected the interface name");
  if (name.size() > kCandumpMaxInterfaceChars)
    return c.fail_at(name_start, "interface name longer than 15 characters");
  if (!out.set_interface_name(name)) return c.fail_at(name_start, "bad character in the interface name");
  while (is_blank(c.peek())) c.take();
  if (c.at_end()) return c.fail("expected the frame after the interface name");

  // identifier: 3 hex digits standard, 8 extended (or an error frame with CAN_ERR_FLAG)
  const std::size_t id_start = c.pos();
  std::uint32_t id = 0;
  while (!c.at_end() && c.peek() != '#') {
    const int v = hex_value(c.peek());
    if (v < 0) return c.fail("bad hex digit in the CAN id");
    if (c.pos() - id_start == 8)
      return c.fail_at(id_start, "CAN id must be 3 (standard) or 8 (extended) hex digits");
    id = id << 4 | static_cast<std::uint32_t>(v);
    c.take();
  }
  const std::size_t id_digits = c.pos() - id_start;
  if (c.at_end()) return c.fail("expected '#' after the CAN id");
  if (id_digits != 3 && id_digits != 8)
    return c.fail_at(id_start, "CAN id must be 3 (standard) or 8 (extended) hex digits");
  c.take();  // '#'
  hal::CanFrame& f = out.frame;
  if (id_digits == 3) {
    if (id > 0x7FF) return c.fail_at(id_start, "standard CAN id above 7FF");
    f.id = id;
  } else if (id & kCanErrorFlag) {
    if (id & ~(kCanErrorFlag | kCanErrorMask))
      return c.fail_at(id_start, "error frame id with bits other than CAN_ERR_FLAG and the error class");
    out.kind = CandumpFrameKind::kError;
    f.id = id & kCanErrorMask;
    f.extended = true;
  } else {
    if (id > 0x1FFFFFFF) return c.fail_at(id_start, "extended CAN id above 1FFFFFFF");
    f.id = id;
    f.extended = true;
  }

  // payload
  if (c.peek() == '#') {
    if (out.kind == CandumpFrameKind::kError) return c.fail("an error frame cannot be CAN FD");
    c.take();
    const int flags = hex_value(c.peek());
    if (flags < 0) return c.fail("expected the CAN FD flags nibble after '##'");
    c.take();
    f.fd = true;
    f.bit_rate_switch = (flags & kCanFdFlagBrs) != 0;
    out.error_state_indicator = (flags & kCanFdFlagEsi) != 0;
    const std::size_t data_start = c.pos();
    if (auto r = parse_data(c, hal::kCanFdMaxBytes, f); !r) return r;
    if (!hal::is_valid_length(true, f.length_bytes))
      return c.fail_at(data_start, "CAN FD carries 0..8, 12, 16, 20, 24, 32, 48 or 64 bytes, not this many");
  } else if (c.peek() == 'R' || c.peek() == 'r') {
    if (out.kind == CandumpFrameKind::kError) return c.fail("an error frame cannot be a remote frame");
    c.take();
    out.kind = CandumpFrameKind::kRemote;
    if (!c.at_end() && !is_blank(c.peek())) {
      const int dlc = hex_value(c.peek());
      if (dlc < 0 || dlc > 8) return c.fail("remote frame DLC must be 0 to 8");
      c.take();
      f.length_bytes = static_cast<std::uint8_t>(dlc);
    }
  } else {
    if (c.peek() == '_') return c.fail("classic frames with a DLC above 8 are not supported");
    if (auto r = parse_data(c, hal::kCanClassicMaxBytes, f); !r) return r;
    if (c.peek() == '_') return c.fail("classic frames with a DLC above 8 are not supported");
  }

  // candump -x appends " R" (received) or " T" (sent); then only blanks
  while (is_blank(c.peek())) c.take();
  if (c.peek() == 'R' || c.peek() == 'T') {
    c.take();
    while (is_blank(c.peek())) c.take();
  }
  if (!c.at_end()) return c.fail("unexpected characters after the frame");
  return {};
}

std::size_t format_candump_line(const CandumpRecord& record, std::span<char> out,
                                std::size_t interface_width) {
  const hal::CanFrame& f = record.frame;
  const std::string_view name = record.interface_name();
  if (!valid_interface_name(name)) return 0;
  LineBuilder b(out);
  b.put('(');
  b.put_decimal(record.time_ns / kNsPerSecond, 10);
  b.put('.');
  b.put_decimal((record.time_ns % kNsPerSecond) / 1000, 6);
  b.put(") ");
  for (std::size_t pad = name.size(); pad < interface_width; ++pad) b.put(' ');
  b.put(name);
  b.put(' ');
  switch (record.kind) {
    case CandumpFrameKind::kError:
      if (f.id > kCanErrorMask || f.fd || f.length_bytes > hal::kCanClassicMaxBytes) return 0;
      b.put_hex(kCanErrorFlag | f.id, 8);
      b.put('#');
      break;
    case CandumpFrameKind::kRemote:
    case CandumpFrameKind::kData:
      if (f.extended ? f.id > 0x1FFFFFFF : f.id > 0x7FF) return 0;
      b.put_hex(f.id, f.extended ? 8 : 3);
      b.put('#');
      break;
  }
  if (record.kind == CandumpFrameKind::kRemote) {
    if (f.fd || f.length_bytes > hal::kCanClassicMaxBytes) return 0;
    b.put('R');
    if (f.length_bytes != 0) b.put(kHexUpper[f.length_bytes]);  // lib.c prints a non-zero DLC only
  } else {
    if (!hal::is_valid_length(f.fd, f.length_bytes)) return 0;
    if (f.fd) {
      b.put('#');
      b.put(kHexUpper[(f.bit_rate_switch ? kCanFdFlagBrs : 0) |
                      (record.error_state_indicator ? kCanFdFlagEsi : 0)]);
    } else if (f.bit_rate_switch) {
      return 0;  // BRS exists only in CAN FD
    }
    for (std::size_t i = 0; i < f.length_bytes; ++i) b.put_hex(f.data[i], 2);
  }
  b.put('\n');
  return b.finish();
}

std::size_t format_candump_line(std::uint64_t time_ns, std::string_view interface_name,
                                const hal::CanFrame& frame, std::span<char> out,
                                std::size_t interface_width) {
  CandumpRecord r;
  r.time_ns = time_ns;
  r.frame = frame;
  if (!r.set_interface_name(interface_name)) return 0;
  return format_candump_line(r, out, interface_width);
}

// ---- reader

CandumpLogReader::CandumpLogReader(const std::string& path) : path_(path), in_(path) {
  if (!in_) throw std::runtime_error(path + ": cannot open candump log (" + std::strerror(errno) + ")");
}

bool CandumpLogReader::next(CandumpRecord& out) {
  while (std::getline(in_, line_)) {
    ++line_number_;
    std::string_view view(line_);
    while (!view.empty() && (is_blank(view.back()) || view.back() == '\r')) view.remove_suffix(1);
    if (view.empty()) continue;
    const CandumpParseResult r = parse_candump_line(view, out);
    if (!r) {
      constexpr std::size_t kQuoteChars = 120;  // a corrupt multi-megabyte "line" must not fill the terminal
      throw std::runtime_error(path_ + ":" + std::to_string(line_number_) + ":" + std::to_string(r.column) +
                               ": " + r.message + ": \"" + std::string(view.substr(0, kQuoteChars)) +
                               (view.size() > kQuoteChars ? "...\"" : "\""));
    }
    return true;
  }
  if (in_.bad()) throw std::runtime_error(path_ + ": read error after line " + std::to_string(line_number_));
  return false;
}

// ---- writer

CandumpLogWriter::CandumpLogWriter(const std::string& path, std::vector<std::string> interface_names,
                                   std::size_t ring_capacity_records, LogFileMode mode)
    : path_(path), interface_names_(std::move(interface_names)) {
  if (interface_names_.empty() || interface_names_.size() > 256)
    throw std::runtime_error(path + ": a candump log needs 1 to 256 interface names");
  for (const auto& name : interface_names_) {
    if (!valid_interface_name(name))
      throw std::runtime_error(path + ": \"" + name +
                               "\" is not an interface name (1 to 15 printable characters, no space or '#')");
    interface_width_ = std::max(interface_width_, name.size());
  }
  if (ring_capacity_records == 0)
    throw std::runtime_error(path + ": the log ring needs a capacity of at least 1");
  ring_.resize(ring_capacity_records);
  if (mode == LogFileMode::kCreateNew) {
    // O_EXCL: the check and the creation are one step, so two bridges cannot both take the same name.
    const int fd = ::open(path.c_str(), O_WRONLY | O_CREAT | O_EXCL | O_CLOEXEC, 0666);
    if (fd < 0 && errno == EEXIST) throw CandumpLogExists(path + ": exists; not overwritten");
    if (fd >= 0 && !(file_ = ::fdopen(fd, "w"))) ::close(fd);
  } else {
    file_ = std::fopen(path.c_str(), "w");
  }
  if (!file_) throw std::runtime_error(path + ": cannot create candump log (" + std::strerror(errno) + ")");
  thread_ = std::thread([this] { run(); });
}

CandumpLogWriter::~CandumpLogWriter() {
  close();
}

bool CandumpLogWriter::log(std::uint64_t time_ns, int interface_index, const hal::CanFrame& frame,
                           CandumpFrameKind kind) {
  if (stopping_.load(std::memory_order_relaxed) || interface_index < 0 ||
      static_cast<std::size_t>(interface_index) >= interface_names_.size()) {
    dropped_.fetch_add(1, std::memory_order_relaxed);
    return false;
  }
  const std::uint64_t head = head_.load(std::memory_order_relaxed);
  if (head - tail_.load(std::memory_order_acquire) >= ring_.size()) {
    dropped_.fetch_add(1, std::memory_order_relaxed);
    return false;
  }
  ring_[head % ring_.size()] = Entry{time_ns, static_cast<std::uint8_t>(interface_index), kind, frame};
  head_.store(head + 1, std::memory_order_release);
  return true;
}

bool CandumpLogWriter::drain() {
  std::uint64_t tail = tail_.load(std::memory_order_relaxed);
  const std::uint64_t head = head_.load(std::memory_order_acquire);
  if (tail == head) return false;
  std::array<char, kCandumpMaxLineBytes> line{};
  for (; tail != head; ++tail) {
    const Entry& e = ring_[tail % ring_.size()];
    CandumpRecord r;
    r.time_ns = e.time_ns;
    r.kind = e.kind;
    r.frame = e.frame;
    r.set_interface_name(interface_names_[e.interface_index]);
    const std::size_t n = format_candump_line(r, line, interface_width_);
    tail_.store(tail + 1, std::memory_order_release);  // the slot is copied out: the producer may reuse it
    if (n == 0) {
      if (write_failures_.fetch_add(1, std::memory_order_relaxed) == 0) {
        char id[16];
        std::snprintf(id, sizeof id, "%X", r.frame.id);
        write_error_ = std::string("a frame that CAN cannot carry was logged (id 0x") + id + ", " +
                       std::to_string(r.frame.length_bytes) + " bytes)";
      }
      continue;
    }
    if (std::fwrite(line.data(), 1, n, file_) != n) {
      if (write_failures_.fetch_add(1, std::memory_order_relaxed) == 0)
        write_error_ = path_ + ": write failed (" + std::strerror(errno) + ")";
      continue;
    }
    written_.fetch_add(1, std::memory_order_relaxed);
  }
  std::fflush(file_);  // a crash of the bridge loses at most one drain period
  return true;
}

void CandumpLogWriter::run() {
  // Polling keeps log() free of system calls (a condition variable would need notify from the RT thread).
  while (!stopping_.load()) {
    if (!drain()) std::this_thread::sleep_for(std::chrono::milliseconds(1));
  }
  drain();  // whatever was logged before close()
}

void CandumpLogWriter::close() {
  if (closed_) return;
  closed_ = true;
  stopping_.store(true);
  if (thread_.joinable()) thread_.join();
  if (file_ && std::fclose(file_) != 0 && write_error_.empty()) {
    write_failures_.fetch_add(1, std::memory_order_relaxed);
    write_error_ = path_ + ": closing failed (" + std::strerror(errno) + ")";
  }
  file_ = nullptr;
}

std::string timestamped_log_path(const std::string& path, std::time_t utc_s, int n) {
  std::tm tm{};
  gmtime_r(&utc_s, &tm);
  char stamp[32];
  std::strftime(stamp, sizeof stamp, "-%Y%m%dT%H%M%SZ", &tm);
  std::string suffix = stamp;
  if (n > 1) suffix += "-" + std::to_string(n);
  // The extension is the last '.' of the file name (not of a directory), and not a leading one (.log).
  const std::size_t slash = path.find_last_of('/');
  const std::size_t name_start = slash == std::string::npos ? 0 : slash + 1;
  const std::size_t dot = path.find_last_of('.');
  if (dot == std::string::npos || dot <= name_start) return path + suffix;
  return path.substr(0, dot) + suffix + path.substr(dot);
}

std::unique_ptr<CandumpLogWriter> create_session_log(const std::string& path,
                                                     std::vector<std::string> interface_names,
                                                     std::time_t now_utc_s, std::string& chosen_path) {
  constexpr int kMaxSameSecond =
      100;  // far more restarts in one second than systemd allows (StartLimitBurst)
  for (int n = 0; n <= kMaxSameSecond; ++n) {
    chosen_path = n == 0 ? path : timestamped_log_path(path, now_utc_s, n);
    try {
      return std::make_unique<CandumpLogWriter>(chosen_path, interface_names, kCandumpDefaultRingRecords,
                                                LogFileMode::kCreateNew);
    } catch (const CandumpLogExists&) {
    }
  }
  throw std::runtime_error(path + ": it and " + std::to_string(kMaxSameSecond) +
                           " timestamped names next to it exist; not overwriting any");
}

}  // namespace airec::host::bridge
