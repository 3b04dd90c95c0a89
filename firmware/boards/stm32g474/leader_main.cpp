// The leader controller's firmware on the STM32G474: the application's real shape on the real board.
//
//   boot   board_init (170 MHz, SysTick, USART1 + DMA, FDCAN1); the arm side from the PA0 strap; the
//          calibration blob from its flash page (0x08010000, stm32g474.ld) through boot(): the arm, the
//          controller settings, and each joint's servo ID, model and angle map. Every servo is then brought
//          up over the bus with dxl::ServoConfigurator (ping + model check, torque off, Return Delay 0,
//          current mode, Bus Watchdog 100 ms, torque on). A refused blob is the safe state: Torque Enable 0
//          to every servo that answers, Goal Current 0 from the loop, the boot fault reported on the host
//          link;
//   loop   once per SysTick (1 kHz): LeaderApp::tick() over DxlJointBus<Usart1HalfDuplex> (one Sync Read of
//          Present Current/Velocity/Position and one Sync Write of Goal Current), which kicks the IWDG only
//          if sense, control and actuate all checked in; then the host link (firmware/app/host_link.hpp) on
//          FDCAN1: the host's commands applied, the leader state published. A dead servo bus is LeaderApp's
//          no-servos state (reported, the link alive, a read retried every 100 ms); when the servos answer
//          again they are set up again and the loop configured again.
//
// NOT RUN ON SILICON (2026-12-12). Built, linked, sized and stack-checked by
// tests/firmware/check_stm32g474.sh.
//
#include <algorithm>
#include <array>
#include <cstdint>
#include <span>

#include "airec/core/calibration_blob.hpp"
#include "airec/core/leader_core.hpp"
#include "airec/dxl/servo_setup.hpp"
#include "board.hpp"
#include "boot.hpp"
#include "dxl_joint_bus.hpp"
#include "host_link.hpp"
#include "leader_app.hpp"
#include "leader_arm_table.hpp"
#include "servo_torque_off.hpp"

extern "C" {
// The calibration page (stm32g474.ld).
extern const std::uint8_t __calibration_start__[];
extern const std::uint8_t __calibration_end__[];
}

namespace {

namespace g474 = airec::board::stm32g474;
namespace core = airec::core;
namespace dxl = airec::dxl;
namespace fw = airec::firmware;
namespace link = airec::link;

using JointBus = fw::DxlJointBus<g474::Usart1HalfDuplex, g474::SysTickClock>;
using App = fw::LeaderApp<g474::SysTickClock, g474::Iwdg, JointBus>;
using HostLink = fw::HostLink<g474::Fdcan1, App>;

static_assert(core::kCalibrationBlobMaxBytes <= 4096, "the blob must fit its 4 KiB page (stm32g474.ld)");

// The gripper trigger's servo is not in the blob (format v1, docs/calibration.md): ID 9, after the joints,
// its model and angle map from leader_arm_table.hpp.
constexpr std::uint8_t kGripperServoId = fw::kLeaderTrigger.servo_id;
// In the safe state the blob's IDs are not trusted: torque off is confirmed from the factory layout's IDs
// (after a broadcast that reaches every servo whatever its ID).
constexpr std::array<std::uint8_t, 9> kDefaultServoIds = {1, 2, 3, 4, 5, 6, 7, 8, 9};
constexpr std::uint32_t kTorqueOffReplyTimeout_ns = 3'000'000;  // covers the factory Return Delay (500 us)
// 100 ms: if the loop dies (or the IWDG resets the MCU), each servo drops its Goal Current on its own.
constexpr std::uint8_t kBusWatchdog_20ms = 5;
// A servo that does not come up is retried this many rounds; then the loop runs anyway, reads NaN for it and
// latches the fault stop (every Goal Current 0) after 10 ticks, which the host sees.
constexpr int kServoSetupRounds = 3;

fw::BootCalibration g_calibration;
fw::BootDecision g_boot_decision;
std::array<std::uint8_t, dxl::kMaxArmServos> g_servo_ids{};
std::size_t g_servo_count = 0;
bool g_has_trigger = false;  // the trigger's servo is on the list, after the joints
JointBus g_joint_bus{g474::board().dynamixel, g474::board().clock};
App g_app{g474::board().clock, g474::board().watchdog, g_joint_bus};
HostLink g_host_link{g474::board().host_can, g_app};

// What the boot found, for a debugger to read (the host link's protocol has no boot-report message yet).
struct BootReport {
  g474::BoardStatus board;
  g474::FaultRecord last_fault;
  link::Arm arm = link::Arm::kLeft;
  std::uint16_t servos_not_set_up = 0;     // bit i: servo i failed every setup round
  std::uint16_t torque_off_confirmed = 0;  // safe state: bit i, kDefaultServoIds[i] confirmed torque off
  std::uint32_t servo_setups = 0;          // 1 at boot, +1 each time the servos came back
};
BootReport g_boot;

// No torque on any servo and no watchdog: the servos stay as they are (limp after their own power-up; a
// running servo's Bus Watchdog stops it within 100 ms of the last Sync Write).
[[noreturn]] void stay_safe() {
  for (;;) asm volatile("wfi");
}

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

// The servo list of the joint bus: each joint's servo from the blob, then the gripper trigger (unless the
// blob gave a joint its ID). In the safe state, the default IDs.
void choose_servo_ids() {
  g_servo_count = 0;
  g_has_trigger = false;
  if (!g_boot_decision.running()) {
    for (const std::uint8_t id : kDefaultServoIds) g_servo_ids[g_servo_count++] = id;
    return;
  }
  bool gripper_free = true;
  for (int j = 0; j < g_calibration.data.arm.joint_count; ++j) {
    const std::uint8_t id = g_calibration.data.servos[static_cast<std::size_t>(j)].id;
    g_servo_ids[g_servo_count++] = id;
    gripper_free = gripper_free && id != kGripperServoId;
  }
  if (gripper_free) g_servo_ids[g_servo_count++] = kGripperServoId;
  g_has_trigger = gripper_free;
}

// Brings every servo into the loop's state over the bus; each step is confirmed by the servo's reply. The
// IWDG is kicked after each servo: the set-up makes progress servo by servo (at most 3 rounds x 9 servos x
// one reply timeout each), and it also runs from the loop when the servos come back.
// noinline: the configurator (and its receiver) lives on the stack only here, not under the loop.
__attribute__((noinline)) std::uint16_t set_up_servos() {
  dxl::ServoConfigurator<g474::Usart1HalfDuplex, g474::SysTickClock> setup(g474::board().dynamixel,
                                                                           g474::board().clock);
  std::uint16_t pending = static_cast<std::uint16_t>((1u << g_servo_count) - 1u);
  for (int round = 0; round < kServoSetupRounds && pending != 0; ++round) {
    for (std::size_t i = 0; i < g_servo_count; ++i) {
      const auto bit = static_cast<std::uint16_t>(1u << i);
      if ((pending & bit) == 0) continue;
      dxl::ServoSetup s;
      s.id = g_servo_ids[i];
      const bool joint = static_cast<int>(i) < g_calibration.data.arm.joint_count;
      s.expected_model = joint ? g_calibration.data.servos[i].model_number : fw::kLeaderTrigger.model_number;
      s.return_delay_2us = 0;
      s.mode = dxl::xm::OperatingMode::kCurrent;
      s.bus_watchdog_20ms = kBusWatchdog_20ms;
      if (setup.configure(s).ok) pending = static_cast<std::uint16_t>(pending & ~bit);
      g474::board().watchdog.kick();
    }
  }
  ++g_boot.servo_setups;
  return pending;
}

// The joint bus on the chosen IDs and the blob's angle maps.
bool configure_joint_bus() {
  fw::DxlJointBusConfig jb;
  const bool running = g_boot_decision.running();
  jb.joint_count = running ? g_calibration.data.arm.joint_count : 8;
  jb.ids = std::span<const std::uint8_t>(g_servo_ids.data(), g_servo_count);
  for (int j = 0; running && j < jb.joint_count; ++j)
    jb.angle_maps[static_cast<std::size_t>(j)] =
        g_calibration.data.servos[static_cast<std::size_t>(j)].angle_map;
  // The XM430/XM540 answer Fast Sync Read (firmware 45+): one combined reply, 134 bytes for nine servos
  // instead of 189, one servo latency and ~700 fewer instructions a tick. The price: a corrupted reply
  // loses all nine joints for that tick, not one (docs/dynamixel.md). kSyncRead stays selectable.
  jb.read_mode = dxl::ReadMode::kFastSyncRead;
  jb.return_delay_us = 0;  // reply timeout computed by ArmBus from 4 Mbit/s
  // The trigger (only when booted: in the safe state no calibration says what the servos are), sent in the
  // LeaderState's last slot, bounded as the app bounds a joint.
  jb.has_trigger = running && g_has_trigger;
  if (jb.has_trigger) {
    jb.angle_maps[static_cast<std::size_t>(jb.joint_count)] = fw::kLeaderTrigger.angle_map;
    jb.trigger_bounds = fw::leader_trigger_bounds(fw::AppSettings{}.reach_margin_rad,
                                                  fw::AppSettings{}.velocity_bound_factor);
  }
  return g_joint_bus.configure(jb) == dxl::Result::kOk;
}

// At boot: the joint bus, then (when booted) the application on the blob, SHC on (until the host says
// otherwise).
bool configure_loop() {
  if (!configure_joint_bus()) return false;
  if (!g_boot_decision.running()) return true;  // the safe state: read (for the host), never drive
  if (g_app.configure(g_calibration.data.arm, g_calibration.config) != core::Status::kOk) return false;
  g_app.set_shc_enabled(true);
  return true;
}

// Once per tick, after the control tick. Bounded: RX FIFO 0 holds 3 frames, and a new one takes at least
// ~50 us of bus time to arrive.
void host_link_tick() {
  if (!g_boot.board.host_can_ok) return;
  g474::Fdcan1& can = g474::board().host_can;
  if (can.bus_off()) can.recover_from_bus_off();
  g_host_link.after_tick(g474::board().clock.now_ns());
}

// One period's work. noinline: the stack analysis reports this path on its own (the loop's figure, apart from
// the deeper boot-time configuration).
__attribute__((noinline)) void control_period() {
  g_app.tick();
  host_link_tick();
}

// The servos came back after a dead bus (LeaderApp's no-servos state): their power was off, so they lost
// their settings. Set them up again and start the loop afresh (configure_again() clears the latch) on what it
// ran before: the host's last ShcCommand (SHC on or off, joint enables, feed-forward) and its limit and
// neutral updates stand; the blob's defaults do not come back. The output ramps in from zero.
__attribute__((noinline)) void servos_came_back() {
  g_boot.servos_not_set_up = set_up_servos();
  if (!configure_joint_bus() || g_app.configure_again() != core::Status::kOk) stay_safe();
  g_app.restart_loop_accounting();
}

}  // namespace

int main() {
  g_boot.last_fault = g474::take_fault_record();
  g_boot.board = g474::board_init();
  if (!g_boot.board.loop_can_run()) stay_safe();
  g_boot.arm = read_arm_side_strap();
  g_host_link.set_arm(g_boot.arm);
  g_boot_decision = fw::boot(calibration_in_flash(), g_calibration, g_app);
  g_host_link.set_boot_report(g_boot_decision);
  choose_servo_ids();
  if (!configure_loop()) stay_safe();
  // The IWDG runs from here on (set_up_servos() kicks it servo by servo).
  g474::board().watchdog.start(g474::Iwdg::kDefaultTimeoutMs);
  if (g_boot_decision.running()) {
    g_boot.servos_not_set_up = set_up_servos();
  } else {
    g_boot.torque_off_confirmed = fw::torque_off_servos(g474::board().dynamixel, g474::board().clock,
                                                        kDefaultServoIds, kTorqueOffReplyTimeout_ns);
    g474::board().watchdog.kick();
  }
  g_app.restart_loop_accounting();
  for (;;) {
    g474::board().clock.wait_for_next_tick();
    control_period();
    if (g_boot_decision.running() && g_app.servos_answered_again()) servos_came_back();
  }
}
