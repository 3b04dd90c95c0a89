#include "bridge/socketcan_channel.hpp"

#include <fcntl.h>
#include <linux/can/raw.h>
#include <net/if.h>
#include <net/if_arp.h>
#include <sys/ioctl.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstring>
#include <stdexcept>

namespace airec::host::bridge {

namespace {

constexpr std::uint32_t kStandardIdMax = CAN_SFF_MASK;  // 0x7FF
constexpr std::uint32_t kExtendedIdMax = CAN_EFF_MASK;  // 0x1FFFFFFF

bool valid_id(const hal::CanFrame& f) {
  return f.id <= (f.extended ? kExtendedIdMax : kStandardIdMax);
}

canid_t to_can_id(const hal::CanFrame& f) {
  return f.extended ? (f.id | CAN_EFF_FLAG) : f.id;
}

// False for what hal::CanFrame cannot represent: error frames and remote frames.
bool decode_id(canid_t can_id, hal::CanFrame& out) {
  if ((can_id & (CAN_ERR_FLAG | CAN_RTR_FLAG)) != 0) return false;
  out.extended = (can_id & CAN_EFF_FLAG) != 0;
  out.id = can_id & (out.extended ? CAN_EFF_MASK : CAN_SFF_MASK);
  return true;
}

// A kernel stamp older than this (on the wall clock) is not trusted: the socket buffer holds ~100 ms of both
// arms' states, so an older one means the wall clock stepped forward while the frame waited.
constexpr std::uint64_t kMaxStampAge_ns = 2'000'000'000;
// How long (in kernel stamps) the wall - monotonic offset is used before it is read again: a wall-clock step
// shows in the stamps within this, and the loop bounds every input's time to its wake anyway.
constexpr std::uint64_t kStampOffsetRefresh_ns = 100'000'000;

// The help line every "interface is missing / misconfigured" message ends with.
std::string setup_hint(const std::string& ifname) {
  return "bring a CAN FD adapter up with `ip link set " + ifname +
         " up type can bitrate 1000000 dbitrate 5000000 fd on`, or create a virtual bus with `ip link add "
         "dev " +
         ifname + " type vcan && ip link set " + ifname + " mtu 72 up`";
}

[[noreturn]] void fail(const std::string& ifname, const std::string& what, int error,
                       const std::string& hint) {
  std::string message = "CAN interface " + ifname + ": " + what;
  if (error != 0) message += ": " + std::string(std::strerror(error));
  if (!hint.empty()) message += " (" + hint + ")";
  throw std::runtime_error(message);
}

// Closes the socket if open() throws before the channel owns it.
struct SocketGuard {
  int fd;
  ~SocketGuard() {
    if (fd >= 0) ::close(fd);
  }
};

template <typename T>
void set_option(int fd, int level, int name, const T& value, const std::string& ifname, const char* what) {
  if (::setsockopt(fd, level, name, &value, sizeof(value)) != 0) fail(ifname, what, errno, "");
}

}  // namespace

std::size_t encode_socketcan_frame(const hal::CanFrame& in, canfd_frame& out) {
  if (!valid_id(in) || !hal::is_valid_length(in.fd, in.length_bytes)) return 0;
  if (in.bit_rate_switch && !in.fd) return 0;
  // Reserved bytes must be zero: for a classic frame they are can_frame's __pad/__res0/len8_dlc, which the
  // kernel reads (len8_dlc != 0 would mean a DLC 9..15 frame).
  out.can_id = to_can_id(in);
  out.len = in.length_bytes;
  out.flags = in.fd ? static_cast<std::uint8_t>(in.bit_rate_switch ? CANFD_BRS : 0) : 0;
  out.__res0 = 0;
  out.__res1 = 0;
  std::memcpy(out.data, in.data.data(), in.length_bytes);
  std::memset(out.data + in.length_bytes, 0, sizeof(out.data) - in.length_bytes);
  return in.fd ? CANFD_MTU : CAN_MTU;
}

bool encode_socketcan_frame(const hal::CanFrame& in, can_frame& out) {
  if (in.fd) return false;
  canfd_frame wide{};
  if (encode_socketcan_frame(in, wide) != CAN_MTU) return false;
  static_assert(sizeof(can_frame) == CAN_MTU && CAN_MTU <= sizeof(canfd_frame));
  std::memcpy(&out, &wide, sizeof(out));  // the first CAN_MTU bytes of both structs have the same layout
  return true;
}

bool decode_socketcan_frame(const canfd_frame& in, std::size_t size_bytes, hal::CanFrame& out) {
  hal::CanFrame decoded{};
  if (size_bytes == CAN_MTU) {
    decoded.fd = false;
  } else if (size_bytes == CANFD_MTU) {
    decoded.fd = true;
    decoded.bit_rate_switch = (in.flags & CANFD_BRS) != 0;
  } else {
    return false;
  }
  if (!decode_id(in.can_id, decoded)) return false;
  if (!hal::is_valid_length(decoded.fd, in.len)) return false;
  decoded.length_bytes = in.len;
  std::memcpy(decoded.data.data(), in.data, in.len);
  out = decoded;
  return true;
}

bool decode_socketcan_frame(const can_frame& in, hal::CanFrame& out) {
  canfd_frame wide{};
  std::memcpy(&wide, &in, sizeof(in));
  return decode_socketcan_frame(wide, CAN_MTU, out);
}

can_filter to_can_filter(const CanReceiveFilter& filter) {
  can_filter f{};
  const std::uint32_t id_mask = filter.extended ? CAN_EFF_MASK : CAN_SFF_MASK;
  f.can_id = (filter.id & id_mask) | (filter.extended ? CAN_EFF_FLAG : 0);
  // EFF in the mask: the frame's format must match the filter's; RTR in the mask with RTR clear in the id:
  // remote frames never pass.
  f.can_mask = (filter.mask & id_mask) | CAN_EFF_FLAG | CAN_RTR_FLAG;
  return f;
}

void apply_error_frame(const can_frame& error_frame, CanBusState& state, CanChannelCounters& counters) {
  const canid_t error_class = error_frame.can_id;
  ++counters.error_frames;
  if ((error_class & CAN_ERR_CRTL) != 0) {
    const std::uint8_t controller = error_frame.data[1];
    if ((controller & CAN_ERR_CRTL_RX_OVERFLOW) != 0) ++counters.rx_dropped;
    // A bus-off controller reports no warning/passive levels; it leaves bus-off only by a restart.
    if (state != CanBusState::kBusOff) {
      if ((controller & (CAN_ERR_CRTL_RX_PASSIVE | CAN_ERR_CRTL_TX_PASSIVE)) != 0) {
        state = CanBusState::kErrorPassive;
      } else if ((controller & (CAN_ERR_CRTL_RX_WARNING | CAN_ERR_CRTL_TX_WARNING)) != 0) {
        state = CanBusState::kErrorWarning;
      }
    }
    if ((controller & CAN_ERR_CRTL_ACTIVE) != 0) state = CanBusState::kErrorActive;
  }
  if ((error_class & CAN_ERR_BUSOFF) != 0) {
    state = CanBusState::kBusOff;
    ++counters.bus_off_events;
  }
  if ((error_class & CAN_ERR_RESTARTED) != 0) {
    state = CanBusState::kErrorActive;
    ++counters.restarts;
  }
}

std::unique_ptr<SocketCanChannel> SocketCanChannel::open(const std::string& ifname,
                                                         const SocketCanOptions& options) {
  if (ifname.empty() || ifname.size() >= IFNAMSIZ) {
    fail(ifname, "not a valid interface name (1 to " + std::to_string(IFNAMSIZ - 1) + " characters)", 0, "");
  }
  SocketGuard guard{::socket(PF_CAN, SOCK_RAW | SOCK_NONBLOCK | SOCK_CLOEXEC, CAN_RAW)};
  if (guard.fd < 0) {
    const int error = errno;
    if (error == EAFNOSUPPORT) {
      fail(ifname, "cannot open a CAN socket", error,
           "this kernel has no CAN support (AF_CAN): use a kernel with CONFIG_CAN, e.g. the VM tests' "
           "(docs/vm-tests.md), or load it with `modprobe can`");
    }
    if (error == EPROTONOSUPPORT) {
      fail(ifname, "cannot open a CAN_RAW socket", error,
           "the can-raw module is not loaded: `modprobe can-raw`");
    }
    fail(ifname, "cannot open a CAN socket", error, "");
  }
  const int fd = guard.fd;

  ifreq request{};
  std::memcpy(request.ifr_name, ifname.c_str(), ifname.size() + 1);
  if (::ioctl(fd, SIOCGIFINDEX, &request) != 0) {
    const int error = errno;
    fail(ifname, "no such interface", error, error == ENODEV ? setup_hint(ifname) : "");
  }
  const int ifindex = request.ifr_ifindex;

  if (::ioctl(fd, SIOCGIFHWADDR, &request) != 0) fail(ifname, "cannot read the interface type", errno, "");
  if (request.ifr_hwaddr.sa_family != ARPHRD_CAN) {
    fail(ifname, "is not a CAN interface", 0, "`ip -details link show " + ifname + "` shows its type");
  }
  if (::ioctl(fd, SIOCGIFFLAGS, &request) != 0) fail(ifname, "cannot read the interface flags", errno, "");
  if ((request.ifr_flags & IFF_UP) == 0) {
    fail(ifname, "the interface is down", 0,
         "`ip link set " + ifname +
             " up type can bitrate 1000000 dbitrate 5000000 fd on` (for vcan: `ip link set " + ifname +
             " up`)");
  }
  if (options.fd) {
    if (::ioctl(fd, SIOCGIFMTU, &request) != 0) fail(ifname, "cannot read the interface MTU", errno, "");
    if (request.ifr_mtu != static_cast<int>(CANFD_MTU)) {
      fail(ifname,
           "CAN FD requested but the interface carries classic CAN only (MTU " +
               std::to_string(request.ifr_mtu) + ", CAN FD needs " + std::to_string(CANFD_MTU) + ")",
           0,
           "`ip link set " + ifname + " down && ip link set " + ifname +
               " up type can bitrate 1000000 dbitrate 5000000 fd on`; for vcan `ip link set " + ifname +
               " mtu 72`; or open it without FD");
    }
    set_option(fd, SOL_CAN_RAW, CAN_RAW_FD_FRAMES, int{1}, ifname, "cannot enable CAN FD frames");
  }

  if (!options.filters.empty()) {
    if (options.filters.size() > CAN_RAW_FILTER_MAX) {
      fail(ifname,
           std::to_string(options.filters.size()) + " receive filters, the kernel takes at most " +
               std::to_string(CAN_RAW_FILTER_MAX),
           0, "");
    }
    std::vector<can_filter> filters;
    filters.reserve(options.filters.size());
    for (const CanReceiveFilter& f : options.filters) filters.push_back(to_can_filter(f));
    if (::setsockopt(fd, SOL_CAN_RAW, CAN_RAW_FILTER, filters.data(),
                     static_cast<socklen_t>(filters.size() * sizeof(can_filter))) != 0) {
      fail(ifname, "cannot set the receive filters", errno, "");
    }
  }
  const can_err_mask_t error_mask = options.error_mask & CAN_ERR_MASK;
  set_option(fd, SOL_CAN_RAW, CAN_RAW_ERR_FILTER, error_mask, ifname, "cannot set the error mask");
  set_option(fd, SOL_CAN_RAW, CAN_RAW_RECV_OWN_MSGS, int{options.receive_own_messages ? 1 : 0}, ifname,
             "cannot set CAN_RAW_RECV_OWN_MSGS");
  if (options.receive_buffer_bytes > 0) {
    // SO_RCVBUFFORCE passes net.core.rmem_max (needs CAP_NET_ADMIN); without the capability fall back to the
    // capped SO_RCVBUF rather than refuse to run.
    if (::setsockopt(fd, SOL_SOCKET, SO_RCVBUFFORCE, &options.receive_buffer_bytes,
                     sizeof(options.receive_buffer_bytes)) != 0) {
      set_option(fd, SOL_SOCKET, SO_RCVBUF, options.receive_buffer_bytes, ifname,
                 "cannot set the receive buffer size");
    }
  }
  if (options.kernel_timestamps) {
    set_option(fd, SOL_SOCKET, SO_TIMESTAMPNS, int{1}, ifname, "cannot enable kernel receive timestamps");
  }
  set_option(fd, SOL_SOCKET, SO_RXQ_OVFL, int{1}, ifname, "cannot enable the receive-overflow counter");

  sockaddr_can address{};
  address.can_family = AF_CAN;
  address.can_ifindex = ifindex;
  if (::bind(fd, reinterpret_cast<const sockaddr*>(&address), sizeof(address)) != 0) {
    fail(ifname, "cannot bind the CAN socket", errno, "");
  }

  guard.fd = -1;  // the channel owns it now
  return std::unique_ptr<SocketCanChannel>(
      new SocketCanChannel(ifname, fd, options.fd, options.kernel_timestamps));
}

SocketCanChannel::SocketCanChannel(std::string name, int socket_fd, bool fd_enabled, bool kernel_timestamps)
    : name_(std::move(name)),
      socket_fd_(socket_fd),
      fd_enabled_(fd_enabled),
      kernel_timestamps_(kernel_timestamps) {}

SocketCanChannel::~SocketCanChannel() {
  close();
}

void SocketCanChannel::close() {
  if (socket_fd_ < 0) return;
  ::close(socket_fd_);
  socket_fd_ = -1;
  bus_state_ = CanBusState::kStopped;
}

bool SocketCanChannel::send(const hal::CanFrame& frame) {
  const std::size_t size_bytes = encode_socketcan_frame(frame, tx_frame_);
  // An FD frame on a classic socket would be refused by the kernel (EINVAL); refuse it here, counted the
  // same.
  if (size_bytes == 0 || (size_bytes == CANFD_MTU && !fd_enabled_) || socket_fd_ < 0) {
    ++counters_.tx_dropped;
    return false;
  }
  for (;;) {
    const ssize_t sent = ::send(socket_fd_, &tx_frame_, size_bytes, MSG_DONTWAIT);
    if (sent == static_cast<ssize_t>(size_bytes)) {
      ++counters_.tx_frames;
      if (bus_state_ == CanBusState::kStopped) bus_state_ = CanBusState::kErrorActive;
      return true;
    }
    if (sent < 0 && errno == EINTR) continue;
    // EAGAIN/ENOBUFS: the interface's TX queue is full (the bus is saturated or the controller is bus-off);
    // ENETDOWN: the interface went down. Either way the frame is dropped, never queued for later: the next
    // tick carries fresher data.
    if (sent < 0 && errno == ENETDOWN) bus_state_ = CanBusState::kStopped;
    ++counters_.tx_dropped;
    return false;
  }
}

bool SocketCanChannel::receive(ReceivedCanFrame& out) {
  if (socket_fd_ < 0) return false;
  for (;;) {
    iovec io{&rx_frame_, sizeof(rx_frame_)};
    msghdr message{};
    message.msg_iov = &io;
    message.msg_iovlen = 1;
    message.msg_control = rx_control_;
    message.msg_controllen = sizeof(rx_control_);
    const ssize_t received = ::recvmsg(socket_fd_, &message, MSG_DONTWAIT);
    if (received < 0) {
      if (errno == EINTR) continue;
      // ENETDOWN is reported once when the interface goes down; EAGAIN: nothing waiting.
      if (errno == ENETDOWN) bus_state_ = CanBusState::kStopped;
      return false;
    }

    std::uint64_t rx_time_ns = 0;
    for (cmsghdr* c = CMSG_FIRSTHDR(&message); c != nullptr; c = CMSG_NXTHDR(&message, c)) {
      if (c->cmsg_level != SOL_SOCKET) continue;
      if (c->cmsg_type == SCM_TIMESTAMPNS) {
        timespec ts{};
        std::memcpy(&ts, CMSG_DATA(c), sizeof(ts));
        rx_time_ns =
            static_cast<std::uint64_t>(ts.tv_sec) * 1'000'000'000ull + static_cast<std::uint64_t>(ts.tv_nsec);
      } else if (c->cmsg_type == SO_RXQ_OVFL) {
        std::uint32_t socket_drops = 0;
        std::memcpy(&socket_drops, CMSG_DATA(c), sizeof(socket_drops));
        counters_.rx_dropped += socket_drops - last_socket_drops_;  // unsigned: wraps correctly
        last_socket_drops_ = socket_drops;
      }
    }

    const auto size_bytes = static_cast<std::size_t>(received);
    if ((rx_frame_.can_id & CAN_ERR_FLAG) != 0 && size_bytes == CAN_MTU) {
      can_frame error_frame{};
      std::memcpy(&error_frame, &rx_frame_, sizeof(error_frame));
      apply_error_frame(error_frame, bus_state_, counters_);
      continue;
    }
    if (!decode_socketcan_frame(rx_frame_, size_bytes, out.frame)) {
      ++counters_.malformed;  // a truncated read, an RTR frame or a length CAN cannot carry
      continue;
    }
    // SO_TIMESTAMPNS is CLOCK_REALTIME: onto the monotonic clock (D1), with the pair of clocks read now when
    // the cached offset is old or the stamps stepped (header: why not per frame).
    if (!kernel_timestamps_ || rx_time_ns == 0) {
      out.rx_time_ns = monotonic_now_ns();
    } else if (have_stamp_offset_ && rx_time_ns >= stamp_offset_at_ns_ &&
               rx_time_ns - stamp_offset_at_ns_ <= kStampOffsetRefresh_ns &&
               rx_time_ns > wall_minus_monotonic_ns_) {
      out.rx_time_ns = rx_time_ns - wall_minus_monotonic_ns_;
    } else {
      const std::uint64_t monotonic_ns = monotonic_now_ns();
      const std::uint64_t wall_ns = wall_now_ns();
      out.rx_time_ns = realtime_stamp_to_monotonic(rx_time_ns, wall_ns, monotonic_ns, kMaxStampAge_ns);
      have_stamp_offset_ = wall_ns > monotonic_ns;
      wall_minus_monotonic_ns_ = wall_ns - monotonic_ns;
      stamp_offset_at_ns_ = rx_time_ns;
    }
    ++counters_.rx_frames;
    if (bus_state_ == CanBusState::kStopped) bus_state_ = CanBusState::kErrorActive;
    return true;
  }
}

}  // namespace airec::host::bridge
