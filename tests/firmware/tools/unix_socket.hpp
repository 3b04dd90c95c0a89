// The one OS-specific part of the servo peer: a listening Unix-domain stream socket that QEMU's chardev
// connects to, with a timeout on every wait so that a test can never hang on it. POSIX only.
#pragma once

#include <poll.h>
#include <sys/socket.h>
#include <sys/un.h>
#include <unistd.h>

#include <cerrno>
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <span>
#include <stdexcept>
#include <string>

namespace airec::test {

class UnixSocketServer {
 public:
  // Binds and listens at path (an existing socket file there is replaced). Throws std::runtime_error.
  explicit UnixSocketServer(const std::string& path) : path_(path) {
    sockaddr_un addr{};
    if (path.size() >= sizeof addr.sun_path) throw std::runtime_error("socket path too long: " + path);
    addr.sun_family = AF_UNIX;
    std::memcpy(addr.sun_path, path.c_str(), path.size() + 1);
    listen_fd_ = ::socket(AF_UNIX, SOCK_STREAM | SOCK_CLOEXEC, 0);
    if (listen_fd_ < 0) fail("socket");
    ::unlink(path.c_str());
    if (::bind(listen_fd_, reinterpret_cast<const sockaddr*>(&addr), sizeof addr) != 0) fail("bind " + path);
    if (::listen(listen_fd_, 1) != 0) fail("listen");
  }
  ~UnixSocketServer() {
    if (conn_fd_ >= 0) ::close(conn_fd_);
    if (listen_fd_ >= 0) ::close(listen_fd_);
    ::unlink(path_.c_str());
  }
  UnixSocketServer(const UnixSocketServer&) = delete;
  UnixSocketServer& operator=(const UnixSocketServer&) = delete;

  // Waits for the one client. False on timeout.
  bool accept_client(int timeout_ms) {
    if (!wait_readable(listen_fd_, timeout_ms)) return false;
    conn_fd_ = ::accept4(listen_fd_, nullptr, nullptr, SOCK_CLOEXEC);
    if (conn_fd_ < 0) fail("accept");
    return true;
  }

  // The accepted connection, for a caller that polls several sockets at once (-1 before accept_client()).
  int connection_fd() const { return conn_fd_; }

  enum class ReadStatus { kData, kTimeout, kClosed };
  // Waits up to timeout_ms for bytes; on kData, `count` of them are in `buffer`.
  ReadStatus read_some(std::span<std::uint8_t> buffer, std::size_t& count, int timeout_ms) {
    count = 0;
    if (!wait_readable(conn_fd_, timeout_ms)) return ReadStatus::kTimeout;
    for (;;) {
      const ssize_t n = ::read(conn_fd_, buffer.data(), buffer.size());
      if (n > 0) {
        count = static_cast<std::size_t>(n);
        return ReadStatus::kData;
      }
      if (n == 0) return ReadStatus::kClosed;
      if (errno == EINTR) continue;
      if (errno == ECONNRESET) return ReadStatus::kClosed;
      fail("read");
    }
  }

  // Writes every byte (the socket is blocking; QEMU reads it as its UART takes the bytes). False if the
  // client has gone.
  bool write_all(std::span<const std::uint8_t> bytes) {
    while (!bytes.empty()) {
      const ssize_t n = ::send(conn_fd_, bytes.data(), bytes.size(), MSG_NOSIGNAL);
      if (n < 0) {
        if (errno == EINTR) continue;
        if (errno == EPIPE || errno == ECONNRESET) return false;
        fail("write");
      }
      bytes = bytes.subspan(static_cast<std::size_t>(n));
    }
    return true;
  }

 private:
  static bool wait_readable(int fd, int timeout_ms) {
    pollfd p{fd, POLLIN, 0};
    for (;;) {
      const int r = ::poll(&p, 1, timeout_ms);
      if (r > 0) return true;  // readable, or hung up (the read then reports it)
      if (r == 0) return false;
      if (errno != EINTR) fail("poll");
    }
  }
  [[noreturn]] static void fail(const std::string& what) {
    throw std::runtime_error(what + ": " + std::strerror(errno));
  }

  std::string path_;
  int listen_fd_ = -1;
  int conn_fd_ = -1;
};

}  // namespace airec::test
