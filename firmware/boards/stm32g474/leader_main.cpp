// The leader controller's firmware on the STM32G474: the application's real shape on the real board.
//
//   boot   board_init (170 MHz, SysTick, USART1 + DMA, FDCAN1); then LeaderMain<G474LeaderBoard>
//          (firmware/app/leader_main.hpp), the boot and run sequence every board runs: the arm side from
//          the PA0 strap; the calibration blob from its flash page (0x08010000, stm32g474.ld) through boot():
//          the arm, the controller settings, and each joint's servo ID, model and angle map. Every servo is
//          then brought up over the bus with dxl::ServoConfigurator (ping + model check, torque off, Return
//          Delay 0, current mode, Bus Watchdog 100 ms, torque on). A refused blob is the safe state: Torque
//          Enable 0 to every servo that answers, Goal Current 0 from the loop, the boot fault reported on the
//          host link;
//   loop   once per SysTick (1 kHz): LeaderApp::tick() over DxlJointBus<Usart1HalfDuplex> (one Sync Read of
//          Present Current/Velocity/Position and one Sync Write of Goal Current), which kicks the IWDG only
//          if sense, control and actuate all checked in; then the host link (firmware/app/host_link.hpp) on
//          FDCAN1: the host's commands applied, the leader state published. A dead servo bus is LeaderApp's
//          no-servos state (reported, the link alive, a read retried every 100 ms); when the servos answer
//          again they are set up again and the loop configured again.
//
// What is this board's own is here: which peripheral is which, the strap, where the blob lives, FDCAN1's
// bus-off recovery, and what happens when the loop cannot run (no torque, no watchdog kick: the IWDG resets).
//
// NOT RUN ON SILICON (2026-12-12). Built, linked, sized and stack-checked by
// tests/firmware/check_stm32g474.sh.
//
#include <algorithm>
#include <cstdint>
#include <span>

#include "airec/core/calibration_blob.hpp"
#include "airec/link/leader_link.hpp"
#include "app/leader_main.hpp"
#include "board.hpp"

extern "C" {
// The calibration page (stm32g474.ld).
extern const std::uint8_t __calibration_start__[];
extern const std::uint8_t __calibration_end__[];
}

namespace {

namespace g474 = airec::board::stm32g474;
namespace core = airec::core;
namespace fw = airec::firmware;
namespace link = airec::link;

static_assert(core::kCalibrationBlobMaxBytes <= 4096, "the blob must fit its 4 KiB page (stm32g474.ld)");

// The arm side from the PA0 strap (board.hpp): open = left, tied to GND = right. Three reads after the
// pull-up has settled (~1 us against the pin's few pF; we wait ~10 us) must agree, else left, the default.
link::Arm read_arm_side_strap() {
  g474::configure_input(g474::kArmSideStrapPort, g474::kArmSideStrapPin, g474::Pull::kUp);
  const std::uint64_t until_ns = g474::board().clock.now_ns() + 10'000;
  while (g474::board().clock.now_ns() < until_ns) {
  }
  int low = 0;
  for (int i = 0; i < 3; ++i)
    low += g474::input_is_high(g474::kArmSideStrapPort, g474::kArmSideStrapPin) ? 0 : 1;
  return low == 3 ? link::Arm::kRight : link::Arm::kLeft;
}

// The blob in its flash page: as many bytes as its header says, bounded by the page and the largest blob.
// Erased flash (all 0xFF) says 4 GiB: the bound is passed, and the decoder refuses it (magic, size).
std::span<const std::uint8_t> calibration_in_flash() {
  const auto page = static_cast<std::size_t>(__calibration_end__ - __calibration_start__);
  const std::size_t bound = std::min(page, core::kCalibrationBlobMaxBytes);
  const std::uint8_t* p = __calibration_start__;
  const std::uint32_t total = static_cast<std::uint32_t>(p[8]) | (static_cast<std::uint32_t>(p[9]) << 8) |
                              (static_cast<std::uint32_t>(p[10]) << 16) |
                              (static_cast<std::uint32_t>(p[11]) << 24);
  return std::span<const std::uint8_t>(p, std::min<std::size_t>(total, bound));
}

// The G474 as LeaderMain sees it (fw::LeaderBoard): the defaults of LeaderBootSettings are this board's.
struct G474LeaderBoard {
  using Clock = g474::SysTickClock;
  using Watchdog = g474::Iwdg;
  using ServoBus = g474::Usart1HalfDuplex;
  using HostCan = g474::Fdcan1;

  bool host_can_ok = false;  // board_init's verdict: without FDCAN1 the loop runs without the host link

  Clock& clock() { return g474::board().clock; }
  Watchdog& watchdog() { return g474::board().watchdog; }
  ServoBus& servo_bus() { return g474::board().dynamixel; }
  HostCan& host_can() { return g474::board().host_can; }
  std::span<const std::uint8_t> calibration_blob() { return calibration_in_flash(); }
  link::Arm arm_side() { return read_arm_side_strap(); }
  fw::LeaderBootSettings boot_settings() { return {}; }
  void start_watchdog() { g474::board().watchdog.start(g474::Iwdg::kDefaultTimeoutMs); }
  void begin_loop() {}  // FDCAN1 runs from board_init
  // Bounded: RX FIFO 0 holds 3 frames, and a new one takes at least ~50 us of bus time to arrive.
  bool host_link_ready() {
    if (!host_can_ok) return false;
    if (g474::board().host_can.bus_off()) g474::board().host_can.recover_from_bus_off();
    return true;
  }
  void wait_for_next_tick() { g474::board().clock.wait_for_next_tick(); }
};
static_assert(fw::LeaderBoard<G474LeaderBoard>);

G474LeaderBoard g_board;
fw::LeaderMain<G474LeaderBoard> g_leader{g_board};

// What the board found at reset, for a debugger to read (the host link's protocol has no boot-report message
// yet); the leader's own report is g_leader.boot_report().
struct BoardReport {
  g474::BoardStatus board;
  g474::FaultRecord last_fault;
};
BoardReport g_boot;

// No torque on any servo and no watchdog kick: the servos stay as they are (limp after their own power-up; a
// running servo's Bus Watchdog stops it within 100 ms of the last Sync Write), and a started IWDG resets.
[[noreturn]] void stay_safe() {
  for (;;) asm volatile("wfi");
}

}  // namespace

int main() {
  g_boot.last_fault = g474::take_fault_record();
  g_boot.board = g474::board_init();
  if (!g_boot.board.loop_can_run()) stay_safe();
  g_board.host_can_ok = g_boot.board.host_can_ok;
  if (!g_leader.start()) stay_safe();
  g_leader.run();  // returns only when the servos came back and the loop could not be configured again
  stay_safe();
}
