// The leaders of a bridge configuration behind a fake slcan adapter on a pseudo-terminal, so that the real
// `airec bridge` binary runs live without CAN in the kernel: it creates the pty, links the configuration's
// leader_bus.interface to it, answers the Lawicel start sequence like a CANable (ACK to commands, NACK to an
// empty line), and while the bridge has the adapter open ('O' until 'C') sends every enabled arm's
// LeaderState at the configuration's rate (CAN FD 'b' lines) and answers its time sync requests. It serves
// one bridge after another (each open starts a new session) until SIGTERM or SECONDS have passed.
// tests/bridge/bridge_session_cli_test.sh drives it. Usage: fake_slcan_leaders CONFIG.toml SECONDS
#include <fcntl.h>
#include <poll.h>
#include <pty.h>
#include <termios.h>
#include <unistd.h>

#include <array>
#include <atomic>
#include <chrono>
#include <cmath>
#include <csignal>
#include <cstdio>
#include <cstdlib>
#include <exception>
#include <string>

#include "airec/link/leader_link.hpp"
#include "bridge/bridge_config.hpp"
#include "bridge/slcan_codec.hpp"

using namespace airec;
using namespace airec::host::bridge;

namespace {

std::atomic<bool> g_stop{false};

std::uint32_t monotonic_us() {
  timespec ts{};
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return static_cast<std::uint32_t>(static_cast<std::uint64_t>(ts.tv_sec) * 1'000'000u +
                                    static_cast<std::uint64_t>(ts.tv_nsec) / 1000u);
}

// Writes all of it (the pty is blocking: a bridge that reads slowly slows the leaders, as a full bus would).
void write_all(int fd, const char* data, std::size_t size) {
  while (size > 0) {
    const ssize_t n = ::write(fd, data, size);
    if (n <= 0) return;  // nobody at the other end any more
    data += n;
    size -= static_cast<std::size_t>(n);
  }
}

void send_frame(int fd, const hal::CanFrame& f) {
  std::array<char, kSlcanMaxLineBytes> line{};
  const std::size_t n = encode_slcan_frame(f, line);
  if (n > 0) write_all(fd, line.data(), n);
}

}  // namespace

int main(int argc, char** argv) {
  if (argc != 3) {
    std::fprintf(stderr, "usage: %s CONFIG.toml SECONDS\n", argv[0]);
    return 2;
  }
  std::signal(SIGTERM, [](int) { g_stop = true; });
  std::signal(SIGINT, [](int) { g_stop = true; });
  try {
    const BridgeConfig config = load_bridge_config(argv[1]);
    const std::string link_path = config.leader_bus.interface;
    int master = -1, slave = -1;
    char slave_name[128];
    termios raw{};
    cfmakeraw(&raw);
    if (openpty(&master, &slave, slave_name, &raw, nullptr) != 0) throw std::runtime_error("openpty failed");
    ::unlink(link_path.c_str());
    if (::symlink(slave_name, link_path.c_str()) != 0)
      throw std::runtime_error("cannot link " + link_path + " to " + slave_name);
    std::printf("fake_slcan_leaders: %s -> %s\n", link_path.c_str(), slave_name);
    std::fflush(stdout);

    const auto period = std::chrono::duration<double>(config.period_s);
    const auto end = std::chrono::steady_clock::now() + std::chrono::duration<double>(std::atof(argv[2]));
    auto next_tick = std::chrono::steady_clock::now();
    bool open = false;
    int tick = 0;
    int sessions = 0;
    std::string line;
    SlcanDecoder decoder;
    while (!g_stop && std::chrono::steady_clock::now() < end) {
      // Until the next tick: whatever the bridge sends (commands, time sync requests, forwarded e-stops).
      const auto now = std::chrono::steady_clock::now();
      const auto wait_ms =
          open ? std::max<long>(
                     0, std::chrono::duration_cast<std::chrono::milliseconds>(next_tick - now).count())
               : 10L;
      pollfd p{master, POLLIN, 0};
      if (::poll(&p, 1, static_cast<int>(wait_ms)) > 0) {
        char buf[4096];
        const ssize_t n = ::read(master, buf, sizeof buf);
        for (ssize_t i = 0; i < n; ++i) {
          if (buf[i] != '\r') {
            line += buf[i];
            continue;
          }
          const char first = line.empty() ? '\0' : line[0];
          if (first == 't' || first == 'T' || first == 'd' || first == 'D' || first == 'b' || first == 'B') {
            SlcanEvent e;
            for (char c : line + "\r")
              if (decoder.push(static_cast<std::uint8_t>(c), e) && e.kind == SlcanEventKind::kFrame)
                for (const link::Arm arm : {link::Arm::kLeft, link::Arm::kRight}) {
                  link::TimeSyncRequest req;
                  hal::CanFrame reply;
                  if (link::decode(arm, e.frame, req) == link::LinkStatus::kOk &&
                      link::encode(arm, link::TimeSyncReply{req.host_time_us, monotonic_us()}, reply) ==
                          link::LinkStatus::kOk)
                    send_frame(master, reply);
                }
          } else if (line.empty()) {
            write_all(master, "\a", 1);  // a CANable NACKs an empty line
          } else {
            write_all(master, "\r", 1);
            if (line == "O") {
              open = true;
              ++sessions;
              tick = 0;
              next_tick = std::chrono::steady_clock::now();
            }
            if (line == "C") open = false;
          }
          line.clear();
        }
      }
      if (!open || std::chrono::steady_clock::now() < next_tick) continue;
      next_tick += std::chrono::duration_cast<std::chrono::steady_clock::duration>(period);
      ++tick;
      hal::CanFrame f;
      for (const ArmBridgeConfig& arm : config.arms) {
        if (!arm.enabled) continue;
        link::LeaderState s;
        s.sequence = static_cast<std::uint16_t>(tick);
        s.leader_time_us = monotonic_us();
        s.app_state = link::LeaderAppState::kRunning;
        for (int j = 0; j < arm.leader.joint_count; ++j) {
          const auto k = static_cast<std::size_t>(j);
          const double mid = 0.5 * (arm.leader.lower_rad[k] + arm.leader.upper_rad[k]);
          s.position_rad[k] = static_cast<float>(mid + 0.1 * std::sin(0.002 * tick + j));
        }
        const auto& g = arm.mapping.gripper;
        s.position_rad[link::kLinkJoints - 1] = static_cast<float>(0.5 * (g.leader_closed + g.leader_open));
        if (link::encode(arm.arm, s, f) != link::LinkStatus::kOk)
          throw std::runtime_error("state out of range");
        send_frame(master, f);
      }
    }
    std::printf("fake_slcan_leaders: %d sessions served\n", sessions);
    ::unlink(link_path.c_str());
    ::close(slave);
    ::close(master);
    return 0;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "fake_slcan_leaders: %s\n", e.what());
    return 1;
  }
}
