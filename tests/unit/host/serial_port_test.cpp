// The termios serial port and `airec dxl scan/read/write` against a servo on the other end of a
// pseudo-terminal: a small responder built on the project's own codec (tests/support/pty_servo.hpp) answers
// Ping, Read and Write like an XM430 with ID 3. What SerialPort promises as a hal::ServoBus (deadlines,
// order, failure) is the ServoBus contract, run on the pty in tests/hal_contract/.
#include "dxl/serial_port.hpp"

#include <gtest/gtest.h>

#include <cstdio>
#include <string>

#include "pty_servo.hpp"

namespace airec::host {
namespace {

using testing::PtyServo;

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
