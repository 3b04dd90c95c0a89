// Dynamixel servos on the far end of a pseudo-terminal, for the tests of the host's termios SerialPort: a
// thread frames what the port sends with the project's dxl::Receiver and answers Ping (unicast and
// broadcast, in ID order), Read and Write with the project's encoder, like XM430s, one control table each.
// Knobs for the ServoBus contract (tests/hal_contract/): hold the replies back until released (an answer
// that comes after the host's deadline), echo every request (an adapter that hears its own transmission),
// hang up (an unplugged adapter).
#pragma once

#include <pty.h>
#include <sys/ioctl.h>
#include <sys/select.h>
#include <unistd.h>

#include <array>
#include <atomic>
#include <cstdint>
#include <cstdio>
#include <mutex>
#include <span>
#include <string>
#include <thread>
#include <vector>

#include "airec/dxl/packet.hpp"
#include "airec/dxl/receiver.hpp"

namespace airec::host::testing {

struct PtyServoConfig {
  std::vector<std::uint8_t> ids{3};
  std::uint16_t model_number = 1020;  // XM430-W350
  std::uint8_t firmware_version = 52;
};

class PtyServo {
 public:
  explicit PtyServo(const PtyServoConfig& config = {}) {
    char name[128];
    if (openpty(&master_, &slave_, name, nullptr, nullptr) == 0) path_ = name;
    for (const std::uint8_t id : config.ids) {
      Servo s;
      s.id = id;
      s.table[0] = static_cast<std::uint8_t>(config.model_number & 0xFF);  // Model Number
      s.table[1] = static_cast<std::uint8_t>(config.model_number >> 8);
      s.table[6] = config.firmware_version;
      s.table[7] = id;
      s.table[132] = 0x00;
      s.table[133] = 0x08;  // Present Position 2048
      servos_.push_back(s);
    }
    thread_ = std::thread([this] { serve(); });
  }
  ~PtyServo() {
    stop();
    if (master_ >= 0) ::close(master_);
    ::close(slave_);
  }
  PtyServo(const PtyServo&) = delete;
  PtyServo& operator=(const PtyServo&) = delete;

  const std::string& path() const { return path_; }
  // Control table byte `a` of the first servo.
  std::uint8_t table(int a) const {
    const std::lock_guard lock(mutex_);
    return servos_.front().table[static_cast<std::size_t>(a)];
  }
  int requests() const { return requests_; }

  // From now on answers (and echoes) are kept back; release_replies() writes them in one piece.
  void hold_replies() {
    const std::lock_guard lock(mutex_);
    holding_ = true;
  }
  void release_replies() {
    const std::lock_guard lock(mutex_);
    holding_ = false;
    write_out(held_);
    held_.clear();
  }
  // Every framed request is written back before its answer, byte for byte.
  void set_echo(bool on) {
    const std::lock_guard lock(mutex_);
    echo_ = on;
  }
  // The adapter is unplugged: the master side closes, the port's writes fail from then on.
  void hang_up() {
    stop();
    ::close(master_);
    master_ = -1;
  }
  // Bytes the peer wrote that the port's side can read now (its input queue, FIONREAD on the slave).
  std::size_t bytes_readable_at_port() const {
    int n = 0;
    if (::ioctl(slave_, FIONREAD, &n) != 0) return 0;
    return static_cast<std::size_t>(n);
  }

 private:
  struct Servo {
    std::uint8_t id = 0;
    std::array<std::uint8_t, 256> table{};
  };

  void stop() {
    stop_ = true;
    if (thread_.joinable()) thread_.join();
  }
  // Called with mutex_ held.
  void write_out(std::span<const std::uint8_t> bytes) {
    if (bytes.empty()) return;
    if (::write(master_, bytes.data(), bytes.size()) < 0) perror("write");
  }
  void emit(std::span<const std::uint8_t> bytes) {
    const std::lock_guard lock(mutex_);
    if (holding_) {
      held_.insert(held_.end(), bytes.begin(), bytes.end());
    } else {
      write_out(bytes);
    }
  }
  void reply(const Servo& s, std::span<const std::uint8_t> params, std::uint8_t error = 0) {
    std::array<std::uint8_t, dxl::kMaxPacketBytes> out{};
    const auto r = dxl::encode_status(s.id, error, params, out);
    emit(std::span<const std::uint8_t>(out.data(), r.size_bytes));
  }
  void answer(Servo& s, const dxl::InstructionPacket& inst) {
    const auto code = static_cast<dxl::Instruction>(inst.instruction);
    if (code == dxl::Instruction::kPing) {
      const std::array<std::uint8_t, 3> p{s.table[0], s.table[1], s.table[6]};
      reply(s, p);
    } else if (code == dxl::Instruction::kRead && inst.params.size() == 4) {
      const int addr = inst.params[0] | (inst.params[1] << 8), len = inst.params[2] | (inst.params[3] << 8);
      if (addr + len > static_cast<int>(s.table.size())) {
        reply(s, {}, static_cast<std::uint8_t>(dxl::ErrorNumber::kAccess));
      } else {
        reply(s, std::span(s.table).subspan(static_cast<std::size_t>(addr), static_cast<std::size_t>(len)));
      }
    } else if (code == dxl::Instruction::kWrite && inst.params.size() >= 3) {
      const int addr = inst.params[0] | (inst.params[1] << 8);
      if (addr < 64) {  // EEPROM with torque on: refuse like the real servo
        reply(s, {}, static_cast<std::uint8_t>(dxl::ErrorNumber::kAccess));
      } else {
        {
          const std::lock_guard lock(mutex_);
          for (std::size_t i = 2; i < inst.params.size(); ++i)
            s.table[static_cast<std::size_t>(addr) + i - 2] = inst.params[i];
        }
        reply(s, {});
      }
    }
  }
  void serve() {
    dxl::Receiver rx;
    std::array<std::uint8_t, dxl::kMaxPacketBytes> params{};
    while (!stop_) {
      std::uint8_t b;
      fd_set set;
      FD_ZERO(&set);
      FD_SET(master_, &set);
      timeval tv{0, 10000};
      if (select(master_ + 1, &set, nullptr, nullptr, &tv) <= 0) continue;
      if (::read(master_, &b, 1) != 1) continue;
      for (auto e = rx.push_byte(b); e != dxl::RxEvent::kNone; e = rx.poll()) {
        if (e != dxl::RxEvent::kPacketReady) continue;
        bool echo = false;
        {
          const std::lock_guard lock(mutex_);
          echo = echo_;
        }
        if (echo) emit(rx.packet());
        dxl::InstructionPacket inst;
        if (dxl::decode_instruction(rx.packet(), params, inst) != dxl::Result::kOk) continue;
        bool heard = false;
        // Broadcast Ping: every servo, in ID order (as configured); other IDs: silence, as on a real bus.
        for (Servo& s : servos_) {
          const bool broadcast_ping = inst.id == dxl::kBroadcastId &&
                                      inst.instruction == static_cast<std::uint8_t>(dxl::Instruction::kPing);
          if (inst.id != s.id && !broadcast_ping) continue;
          heard = true;
          answer(s, inst);
        }
        if (heard) ++requests_;
      }
    }
  }

  int master_ = -1, slave_ = -1;
  std::string path_;
  std::vector<Servo> servos_;
  mutable std::mutex mutex_;
  bool holding_ = false;
  bool echo_ = false;
  std::vector<std::uint8_t> held_;
  std::atomic<bool> stop_{false};
  std::atomic<int> requests_{0};
  std::thread thread_;
};

}  // namespace airec::host::testing
