// The termios serial port and `airec dxl scan/read/write` against a servo on the other end of a
// pseudo-terminal: a small responder built on the project's own codec answers Ping, Read and Write like an
// XM430 with ID 3.
#include "dxl/serial_port.hpp"

#include <gtest/gtest.h>
#include <pty.h>
#include <unistd.h>

#include <array>
#include <atomic>
#include <cstdio>
#include <string>
#include <thread>
#include <vector>

#include "airec/dxl/packet.hpp"
#include "airec/dxl/receiver.hpp"

namespace airec::host {
namespace {

class PtyServo {
 public:
  PtyServo() {
    char name[128];
    if (openpty(&master_, &slave_, name, nullptr, nullptr) == 0) path_ = name;
    table_.fill(0);
    table_[0] = 1020 & 0xFF;  // Model Number
    table_[1] = 1020 >> 8;
    table_[6] = 52;  // firmware
    table_[132] = 0x00;
    table_[133] = 0x08;  // Present Position 2048
    thread_ = std::thread([this] { serve(); });
  }
  ~PtyServo() {
    stop_ = true;
    thread_.join();
    ::close(master_);
    ::close(slave_);
  }
  const std::string& path() const { return path_; }
  std::uint8_t table(int a) const { return table_[static_cast<std::size_t>(a)]; }
  int requests() const { return requests_; }

 private:
  void reply(std::span<const std::uint8_t> params, std::uint8_t error = 0) {
    std::array<std::uint8_t, 256> out{};
    const auto r = dxl::encode_status(kId, error, params, out);
    if (::write(master_, out.data(), r.size_bytes) < 0) perror("write");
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
        dxl::InstructionPacket inst;
        if (e != dxl::RxEvent::kPacketReady ||
            dxl::decode_instruction(rx.packet(), params, inst) != dxl::Result::kOk)
          continue;
        if (inst.id != kId) continue;  // other IDs: silence, as on a real bus
        ++requests_;
        const auto code = static_cast<dxl::Instruction>(inst.instruction);
        if (code == dxl::Instruction::kPing) {
          const std::array<std::uint8_t, 3> p{table_[0], table_[1], table_[6]};
          reply(p);
        } else if (code == dxl::Instruction::kRead && inst.params.size() == 4) {
          const int addr = inst.params[0] | (inst.params[1] << 8),
                    len = inst.params[2] | (inst.params[3] << 8);
          if (addr + len > static_cast<int>(table_.size())) {
            reply({}, static_cast<std::uint8_t>(dxl::ErrorNumber::kAccess));
          } else {
            reply(std::span(table_).subspan(static_cast<std::size_t>(addr), static_cast<std::size_t>(len)));
          }
        } else if (code == dxl::Instruction::kWrite && inst.params.size() >= 3) {
          const int addr = inst.params[0] | (inst.params[1] << 8);
          if (addr < 64) {  // EEPROM with torque on: refuse like the real servo
            reply({}, static_cast<std::uint8_t>(dxl::ErrorNumber::kAccess));
          } else {
            for (std::size_t i = 2; i < inst.params.size(); ++i)
              table_[static_cast<std::size_t>(addr) + i - 2] = inst.params[i];
            reply({});
          }
        }
      }
    }
  }
  static constexpr std::uint8_t kId = 3;
  int master_ = -1, slave_ = -1;
  std::string path_;
  std::array<std::uint8_t, 256> table_{};
  std::atomic<bool> stop_{false};
  std::atomic<int> requests_{0};
  std::thread thread_;
};

std::string run(const std::string& cmd, int& status) {
  std::string out;
  FILE* p = popen((cmd + " 2>&1").c_str(), "r");
  char buf[256];
  while (p && fgets(buf, sizeof buf, p)) out += buf;
  status = p ? WEXITSTATUS(pclose(p)) : -1;
  return out;
}

TEST(SerialPort, RejectsUnsupportedBaudAndMissingDevice) {
  SerialPort port;
  EXPECT_FALSE(port.open("/dev/null", 12345));
  EXPECT_NE(port.error().find("baud rate 12345"), std::string::npos);
  EXPECT_FALSE(port.open("/nonexistent/tty", 57600));
  EXPECT_NE(port.error().find("No such file"), std::string::npos);
}

TEST(SerialPort, ReceiveHonoursTheDeadline) {
  PtyServo servo;
  ASSERT_FALSE(servo.path().empty());
  SerialPort port;
  ASSERT_TRUE(port.open(servo.path(), 4000000)) << port.error();
  HostClock clock;
  std::array<std::uint8_t, 8> buf{};
  const std::uint64_t t0 = clock.now_ns();
  EXPECT_EQ(port.receive(buf, t0 + 20'000'000), 0u);  // nobody talks: nothing, after ~20 ms
  const std::uint64_t waited = clock.now_ns() - t0;
  EXPECT_GE(waited, 19'000'000u);
  EXPECT_LT(waited, 500'000'000u);
}

TEST(DxlSerialCommands, ScanReadWriteAgainstAServoOnAPty) {
  PtyServo servo;
  ASSERT_FALSE(servo.path().empty());
  // The stand-in servo is a thread of this (test) process reading the pty a byte at a time: on a loaded
  // machine it can answer later than the 5 ms a real servo is given by default (it failed 2 of 3 runs at load
  // 9.5 on 2026-12-17). Where a reply is expected the commands wait up to 2 s for it (a reply is taken the
  // moment it is complete, so this costs nothing when the servo is quick); the scan, where six IDs stay
  // silent, 250 ms each; the no-reply case keeps its 20 ms.
  const std::string airec = AIREC_BINARY;
  const std::string wait = " --timeout-ms 2000";
  int status = 0;
  std::string out =
      run(airec + " dxl scan --port " + servo.path() + " --baud 4000000 --from 0 --to 6 --timeout-ms 250",
          status);
  EXPECT_EQ(status, 0) << out;
  EXPECT_NE(out.find("id   3  model 1020 (XM430-W350)  firmware 52"), std::string::npos) << out;
  EXPECT_NE(out.find("1 servo(s)"), std::string::npos) << out;

  out = run(airec + " dxl read --port " + servo.path() + " --id 3 --addr 132 --len 4" + wait, status);
  EXPECT_EQ(status, 0) << out;
  EXPECT_NE(out.find("00 08 00 00"), std::string::npos) << out;

  out = run(airec + " dxl write --port " + servo.path() + " --id 3 --addr 102 --data '2B 00'" + wait, status);
  EXPECT_EQ(status, 0) << out;
  EXPECT_EQ(servo.table(102), 0x2B);

  out = run(airec + " dxl write --port " + servo.path() + " --id 3 --addr 11 --data 05" + wait, status);
  EXPECT_EQ(status, 1) << out;
  EXPECT_NE(out.find("EEPROM items need Torque Enable = 0"), std::string::npos) << out;

  out =
      run(airec + " dxl read --port " + servo.path() + " --id 9 --addr 132 --len 4 --timeout-ms 20", status);
  EXPECT_EQ(status, 1) << out;
  EXPECT_NE(out.find("no reply within 20 ms"), std::string::npos) << out;
}

}  // namespace
}  // namespace airec::host
