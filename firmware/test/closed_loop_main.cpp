// The closed-loop image for the emulated board: the leader firmware's real Dynamixel path on real bytes.
// UART0 (the Dynamixel bus) is a QEMU chardev connected to tests/firmware/tools/sim_servo_peer, which plays
// nine simulated XM430-W350 servos (sim_hal) on the MuJoCo leader arm. The image runs the leader's one boot
// and run sequence, LeaderMain<Mps2LeaderBoard> (firmware/app/leader_main.hpp), the STM32G474's:
//   1. boots from the image's calibration blob (leader_calibration_blob.hpp, the self-test's) and brings the
//      servos up over the bus with dxl::ServoConfigurator (ping + model check, torque off, Return Delay 0,
//      current mode, Bus Watchdog, torque on), IDs 1..9 from the blob: eight joints and the gripper trigger;
//   2. runs LeaderApp over DxlJointBus<UartServoBus> with SHC on for kLoopTicks SysTick-paced ticks: one Sync
//      Read of Present Current/Velocity/Position and one Sync Write of Goal Current per tick;
//   2b. runs the host link after every tick (HostLink over UartCanPort: the CAN frames of docs/protocol.md in
//      the COBS carrier on UART1, a second QEMU chardev): publishes LeaderState every tick, applies the
//      host's commands (SHC on/off, e-stop, time sync). The peer plays the host too and checks the frames;
//   3. reports over semihosting: loop timing, bus statistics (missing replies, CRC errors), the joints'
//      deviation from neutral as the firmware read them, one PASS/FAIL line per check, and the marker
//      "AIREC CLOSED LOOP PASS" (or FAIL). main's return value is QEMU's exit status.
//
// The peer decides what the arm does (where it starts, when it is released, which replies it corrupts) and
// checks that from the plant; this image checks what the firmware itself can know. Timing: the peer advances
// physics by 1 ms per Sync Read, whatever QEMU's clock says, so the loop's behaviour does not depend on how
// fast the host runs; QEMU's clock only decides whether a reply is in time, hence the generous reply timeout
// below. The loop's timing figures measure the code path (QEMU time is instructions), not the bus, whose
// timing the HAL-in-the-loop tests cover. See docs/firmware.md, "Closed loop in QEMU".
#include <array>
#include <cmath>
#include <cstdint>
#include <span>

#include "airec/core/leader_core.hpp"
#include "airec/dxl/servo_setup.hpp"
#include "app/leader_main.hpp"
#include "board.hpp"
#include "checks.hpp"
#include "leader_arm_table.hpp"
#include "leader_calibration_blob.hpp"
#include "semihosting.hpp"
#include "uart_can_port.hpp"
#include "uart_servo_bus.hpp"

namespace {

namespace mps2 = airec::board::mps2_an386;
namespace sh = airec::board::semihosting;
namespace core = airec::core;
namespace dxl = airec::dxl;
namespace fw = airec::firmware;
namespace link = airec::link;

constexpr std::size_t kServoCount = 9;  // joints 1..8 (the blob's IDs 1..8), then the gripper trigger (9)

#ifndef AIREC_CLOSED_LOOP_TICKS
#define AIREC_CLOSED_LOOP_TICKS 3000
#endif
constexpr int kLoopTicks = AIREC_CLOSED_LOOP_TICKS;
// 0 builds the negative control (gravity feed-forward only): the released arm then stays where it was left
// and the peer's homing check fails (docs/firmware.md).
#ifndef AIREC_CLOSED_LOOP_SHC
#define AIREC_CLOSED_LOOP_SHC 1
#endif
constexpr bool kShcOn = AIREC_CLOSED_LOOP_SHC != 0;

// How long a request waits for its replies, in QEMU time. On a real bus ~2 ms covers the Sync Read of nine
// servos at 1 Mbit/s (what ArmBus computes from the baud rate). Under QEMU the bytes come from a host process
// through a socket, one emulator main-loop round trip per byte, and with -icount the guest's clock runs on
// with every instruction it polls with. At -icount shift=0 (closed_loop.sh) a read took 0.03-2.6 ms of QEMU
// time, 99 % of them under 1 ms (2026-12-12, 3000 ticks), and a host stall while the guest polls costs ~0.08
// ms of QEMU time per host ms. 10 ms is ~4x the slowest intact read seen. The price: a reply that never
// completes (a corrupted one) holds the loop the whole 10 ms (~0.13 s of host time), so the test corrupts
// few.
constexpr std::uint32_t kReplyTimeout_ns = 10'000'000;
// The watchdog must outlast the slowest tick, a read that waits its whole reply timeout (10 ticks).
constexpr std::uint32_t kWatchdogTimeoutTicks = 100;
// 100 ms: if the loop dies, each servo drops its Goal Current on its own (Bus Watchdog expiry).
constexpr std::uint8_t kBusWatchdog_20ms = 5;
// The peer releases the arm displaced by up to 0.8 rad; SHC must bring it back. Coulomb friction (0.08 N.m)
// against Kp = L / 0.1 rad stops a joint up to 0.039 rad short: as in the self-test, 0.06 rad.
constexpr float kHomedTolerance_rad = 0.06f;
// Print the deviation from neutral every this many ticks (the homing curve, for docs/firmware.md).
constexpr int kReportEveryTicks = 500;

mps2::UartServoBus g_bus{mps2::board().dynamixel_uart, mps2::board().clock, mps2::kDynamixelBaud};

// The emulated board as LeaderMain sees it (fw::LeaderBoard). Its own numbers: the reply timeouts above, one
// setup round (a servo the peer does not bring up fails the run, below), SHC as built.
struct Mps2LeaderBoard {
  using Clock = mps2::SysTickClock;
  using Watchdog = mps2::SoftwareWatchdog;
  using ServoBus = mps2::UartServoBus;
  using HostCan = mps2::UartCanPort;

  Clock& clock() { return mps2::board().clock; }
  Watchdog& watchdog() { return mps2::board().watchdog; }
  ServoBus& servo_bus() { return g_bus; }
  HostCan& host_can() { return mps2::host_link_port(); }
  std::span<const std::uint8_t> calibration_blob() { return fw::kLeaderCalibrationBlob; }
  link::Arm arm_side() { return link::Arm::kLeft; }
  fw::LeaderBootSettings boot_settings() {
    fw::LeaderBootSettings s;
    s.setup_reply_timeout_ns = kReplyTimeout_ns;
    s.torque_off_reply_timeout_ns = kReplyTimeout_ns;
    s.read_reply_timeout_ns = kReplyTimeout_ns;
    s.setup_rounds = 1;
    s.bus_watchdog_20ms = kBusWatchdog_20ms;
    s.shc_on_at_boot = kShcOn;
    return s;
  }
  void start_watchdog() { mps2::board().watchdog.start(kWatchdogTimeoutTicks); }
  void begin_loop() { mps2::host_link_port().start(); }
  bool host_link_ready() { return true; }
  void wait_for_next_tick() { mps2::board().clock.wait_for_next_tick(); }
};
static_assert(fw::LeaderBoard<Mps2LeaderBoard>);

Mps2LeaderBoard g_board;
fw::LeaderMain<Mps2LeaderBoard> g_leader{g_board};
auto& g_app = g_leader.app();
auto& g_joint_bus = g_leader.joint_bus();
auto& g_host_link = g_leader.host_link();
const core::LeaderCoreConfig<float>& g_config = g_leader.calibration().config;
fw::test::Checks g_checks;

void print_kv(const char* key, std::uint64_t value) {
  sh::write0(" ");
  sh::write0(key);
  sh::write0("=");
  sh::write_uint(value);
}

float max_deviation_from_neutral_rad() {
  float worst = 0.0f;
  for (int i = 0; i < fw::kLeaderJointCount; ++i)
    worst = std::fmax(worst, std::fabs(g_app.used_position_rad()[i] - g_config.shc.neutral_rad[i]));
  return worst;
}

// The servos that did not come up, as the setup's one round left them.
void report_setup_failures() {
  const std::span<const std::uint8_t> ids = g_leader.servo_ids();
  for (std::size_t i = 0; i < ids.size(); ++i) {
    if ((g_leader.boot_report().servos_not_set_up & (1u << i)) == 0) continue;
    const dxl::SetupResult& r = g_leader.setup_result(i);
    sh::write0("INFO servo ");
    sh::write_uint(ids[i]);
    sh::write0(" setup failed at ");
    sh::write0(dxl::to_string(r.failed_step));
    sh::write0(r.no_reply ? " (no reply)" : " (error reply ");
    if (!r.no_reply) {
      sh::write_hex(r.servo_error);
      sh::write0(")");
    }
    sh::write0("\n");
  }
}

// What the loop did, tick by tick, beyond what LeaderApp and ArmBus count themselves.
struct RunRecord {
  int ticks = 0;
  int invariant_violations = 0;  // a current over its limit or a non-finite command in some tick
  float first_deviation_rad = -1.0f;
  float max_deviation_rad = 0.0f;
  std::uint32_t min_read_ns = UINT32_MAX;  // read transactions, request to last byte, in QEMU time
  std::uint32_t max_read_ns = 0;
  std::array<std::uint32_t, 5> read_histogram{};  // < 0.1, < 0.3, < 1, < 3 ms, longer
  std::uint32_t trigger_read = 0;                 // ticks the trigger's reading was valid and sent
  std::uint32_t clock_steps_back = 0;             // a board clock reading below the one before it
  std::uint64_t worst_step_back_ns = 0;
  std::uint64_t last_clock_ns = 0;

  void watch_clock() {
    const std::uint64_t now = mps2::board().clock.now_ns();
    if (now < last_clock_ns) {
      ++clock_steps_back;
      if (last_clock_ns - now > worst_step_back_ns) worst_step_back_ns = last_clock_ns - now;
    }
    last_clock_ns = now;
  }

  void after_tick(int t) {
    ++ticks;
    const std::uint32_t read_ns = g_joint_bus.arm_bus().statistics().last_read_ns;
    min_read_ns = read_ns < min_read_ns ? read_ns : min_read_ns;
    max_read_ns = read_ns > max_read_ns ? read_ns : max_read_ns;
    constexpr std::array<std::uint32_t, 4> kEdges_ns = {100'000, 300'000, 1'000'000, 3'000'000};
    std::size_t bucket = 0;
    while (bucket < kEdges_ns.size() && read_ns >= kEdges_ns[bucket]) ++bucket;
    ++read_histogram[bucket];
    if (g_app.raw_readings().trigger == fw::TriggerReading::kOk) ++trigger_read;
    const fw::GoalCurrents& currents = g_app.last_currents();
    for (int i = 0; i < fw::kLeaderJointCount; ++i) {
      const auto k = static_cast<std::size_t>(i);
      const std::int16_t limit = g_config.actuators[k].current_limit_lsb;
      if (currents[k] > limit || currents[k] < -limit ||
          !std::isfinite(g_app.last_command().shc.command_Nm[i]))
        ++invariant_violations;
    }
    if (g_app.state() != fw::AppState::kRunning) return;
    const float dev = max_deviation_from_neutral_rad();
    if (first_deviation_rad < 0.0f) first_deviation_rad = dev;
    max_deviation_rad = std::fmax(max_deviation_rad, dev);
    if ((t + 1) % kReportEveryTicks == 0) {
      sh::write0("INFO tick ");
      sh::write_uint(static_cast<std::uint64_t>(t + 1));
      sh::write0(" max |q - neutral| = ");
      sh::write_fixed(dev, 4);
      sh::write0(" rad\n");
    }
  }
};

RunRecord run_loop() {
  RunRecord rec;
  rec.last_clock_ns = mps2::board().clock.now_ns();
  for (int t = 0; t < kLoopTicks; ++t) {
    g_board.wait_for_next_tick();
    rec.watch_clock();  // right after the tick interrupt: where a misread SysTick count shows
    const bool can_go_on = g_leader.run_period();
    rec.watch_clock();
    rec.after_tick(t);
    if (!can_go_on) {
      sh::write0("INFO the servos came back but the loop could not be configured again\n");
      break;
    }
    // A latched fault stop (the peer went away, or the bus kept failing) ends the run: it cannot pass any
    // more, and every tick would now wait out its reply timeout.
    if (g_app.state() == fw::AppState::kFaultStop) {
      sh::write0("INFO fault stop latched at tick ");
      sh::write_uint(static_cast<std::uint64_t>(t + 1));
      sh::write0(g_app.faults().stop_reason == fw::FaultStopReason::kBusReadsFailing
                     ? " (bus reads failing)\n"
                     : " (joint readings bad)\n");
      break;
    }
  }
  return rec;
}

// Lets the host link's last frames leave before the emulator exits (bounded: 10 ms of board time).
void drain_host_link() {
  const std::uint64_t deadline_ns = mps2::board().clock.now_ns() + 10'000'000u;
  while (mps2::host_link_port().tx_ring_bytes_used() != 0 && mps2::board().clock.now_ns() < deadline_ns) {
  }
}

void report(const RunRecord& rec) {
  const core::LoopStatistics& loop = g_app.loop_statistics();
  const dxl::ArmBusStatistics& arm = g_joint_bus.arm_bus().statistics();
  const dxl::RxStats& rx = g_joint_bus.arm_bus().receiver_statistics();
  const mps2::UartServoBusStats& uart = g_bus.stats();
  const fw::AppFaults& f = g_app.faults();
  sh::write0("INFO loop:");
  print_kv("ticks", loop.ticks);
  print_kv("overruns", loop.overruns);
  print_kv("missed", loop.missed_deadlines);
  print_kv("max_tick_ns", loop.max_tick_ns);
  print_kv("mean_tick_ns", loop.mean_tick_ns());
  sh::write0("\nINFO bus:");
  print_kv("reads", arm.reads);
  print_kv("writes", arm.writes);
  print_kv("incomplete_reads", arm.incomplete_reads);
  print_kv("missing_replies", arm.missing_replies);
  print_kv("crc_errors", rx.crc_errors);
  print_kv("packets", rx.packets);
  print_kv("discarded_bytes", rx.discarded_bytes);
  print_kv("send_failures", arm.send_failures);
  print_kv("min_read_ns", rec.min_read_ns);
  print_kv("max_read_ns", rec.max_read_ns);
  sh::write0("\nINFO reads by QEMU time: <0.1ms=");
  sh::write_uint(rec.read_histogram[0]);
  sh::write0(" <0.3ms=");
  sh::write_uint(rec.read_histogram[1]);
  sh::write0(" <1ms=");
  sh::write_uint(rec.read_histogram[2]);
  sh::write0(" <3ms=");
  sh::write_uint(rec.read_histogram[3]);
  sh::write0(" >=3ms=");
  sh::write_uint(rec.read_histogram[4]);
  sh::write0("\nINFO clock:");
  print_kv("steps_back", rec.clock_steps_back);
  print_kv("worst_step_back_ns", rec.worst_step_back_ns);
  sh::write0("\nINFO uart:");
  print_kv("bytes_sent", uart.bytes_sent);
  print_kv("bytes_received", uart.bytes_received);
  print_kv("short_receives", uart.short_receives);
  print_kv("rx_overruns", uart.rx_overruns);
  print_kv("stale_bytes_dropped", uart.stale_bytes_dropped);
  sh::write0("\nINFO app:");
  print_kv("rejected_readings", f.rejected_readings);
  print_kv("rejected_joint_mask", f.rejected_joint_mask);
  print_kv("bus_read_errors", f.bus_read_errors);
  print_kv("bus_write_errors", f.bus_write_errors);
  print_kv("watchdog_kicks", mps2::board().watchdog.kicks());
  print_kv("withheld_kicks", g_app.stage_watchdog().withheld_kicks());
  const fw::HostLinkStatistics& hl = g_host_link.statistics();
  const mps2::UartCanPortStats& port = mps2::host_link_port().stats();
  const link::CarrierStats& carrier = mps2::host_link_port().carrier_stats();
  sh::write0("\nINFO host link:");
  print_kv("states_sent", hl.states_sent);
  print_kv("frames_received", hl.frames_received);
  print_kv("frames_ignored", hl.frames_ignored);
  print_kv("frames_rejected", hl.frames_rejected);
  print_kv("commands_refused", hl.commands_refused);
  print_kv("send_failures", hl.send_failures);
  print_kv("trigger_read", rec.trigger_read);
  print_kv("trigger_rejected", hl.trigger_readings_rejected);
  print_kv("estop_latched", g_app.estop_latched() ? 1u : 0u);
  print_kv("shc_enabled", g_app.leader_core().shc().enabled() ? 1u : 0u);
  sh::write0("\nINFO host uart1:");
  print_kv("frames_sent", port.frames_sent);
  print_kv("frames_refused", port.frames_refused);
  print_kv("bytes_sent", port.bytes_sent);
  print_kv("bytes_received", port.bytes_received);
  print_kv("rx_ring_drops", port.rx_ring_drops);
  print_kv("rx_overruns", port.rx_overruns);
  print_kv("carrier_bad", carrier.bad_cobs + carrier.bad_crc + carrier.bad_length + carrier.overflows);
  sh::write0("\nINFO deviation from neutral: first ");
  sh::write_fixed(rec.first_deviation_rad, 4);
  sh::write0(" rad, max ");
  sh::write_fixed(rec.max_deviation_rad, 4);
  sh::write0(" rad, final ");
  sh::write_fixed(max_deviation_from_neutral_rad(), 4);
  sh::write0(" rad\nINFO final q [rad]:");
  for (int i = 0; i < fw::kLeaderJointCount; ++i) {
    sh::write0(i == 0 ? " " : ", ");
    sh::write_fixed(g_app.used_position_rad()[i], 4);
  }
  sh::write0("\nINFO stack high-water ");
  sh::write_uint(mps2::stack_high_water_bytes());
  sh::write0(" of ");
  sh::write_uint(mps2::stack_reserved_bytes());
  sh::write0(" bytes\n");
}

}  // namespace

int main() {
  sh::write0("airec leader firmware, closed loop over UART0, board mps2-an386 (Cortex-M4F)\n");
  if (!mps2::board_init()) {
    sh::write0("FAIL board_init\nAIREC CLOSED LOOP FAIL\n");
    return 1;
  }
  const bool started = g_leader.start();
  report_setup_failures();
  const bool servos_ok = g_checks.check(
      started && g_leader.servo_ids().size() == kServoCount && g_leader.boot_report().servos_not_set_up == 0,
      "setup: 9 servos configured over UART0 (ping, model, "
      "return delay 0, current mode, bus watchdog, torque on)");
  const bool loop_ok = g_checks.check(
      started && g_leader.boot_decision().running(),
      "setup: booted from the image's calibration blob; joint bus (Fast Sync Read, 9 servos) and leader app "
      "configured");
  if (!servos_ok || !loop_ok) {
    sh::write0("AIREC CLOSED LOOP FAIL\n");
    return 1;
  }
  const RunRecord rec = run_loop();
  drain_host_link();
  report(rec);

  const dxl::ArmBusStatistics& arm = g_joint_bus.arm_bus().statistics();
  const fw::AppFaults& f = g_app.faults();
  g_checks.check(rec.ticks == kLoopTicks && arm.reads == static_cast<std::uint32_t>(kLoopTicks) &&
                     arm.writes == static_cast<std::uint32_t>(kLoopTicks),
                 "loop: every tick read and wrote the bus once");
  g_checks.check(g_app.state() == fw::AppState::kRunning, "loop: still running at the end (no fault stop)");
  g_checks.check(arm.send_failures == 0 && f.bus_write_errors == 0, "loop: no failed transmission");
  g_checks.check(rec.invariant_violations == 0 && f.nonfinite_commands == 0 && f.out_of_range_currents == 0,
                 "loop: every command finite and every current within its Current Limit");
  g_checks.check(max_deviation_from_neutral_rad() <= kHomedTolerance_rad,
                 "loop: with SHC on every joint ends within 0.06 rad of neutral (as read over the bus)");
  const fw::HostLinkStatistics& hl = g_host_link.statistics();
  const mps2::UartCanPortStats& port = mps2::host_link_port().stats();
  const link::CarrierStats& carrier = mps2::host_link_port().carrier_stats();
  g_checks.check(hl.states_sent == static_cast<std::uint32_t>(rec.ticks) && hl.send_failures == 0 &&
                     port.frames_refused == 0,
                 "host link: a LeaderState queued on UART1 every tick, no frame refused");
  g_checks.check(hl.frames_received > 0 && hl.frames_rejected == 0 &&
                     carrier.bad_cobs + carrier.bad_crc + carrier.bad_length + carrier.overflows == 0 &&
                     port.rx_ring_drops == 0 && port.rx_overruns == 0,
                 "host link: the host's frames arrived intact over UART1 and decoded");
  // The trigger is lost only with a corrupted reply (Fast Sync Read: one reply for all nine servos), so at
  // most the ticks the bus itself counted as incomplete; never refused for its value.
  g_checks.check(rec.trigger_read + arm.incomplete_reads >= static_cast<std::uint32_t>(rec.ticks) &&
                     rec.trigger_read > 0 && hl.trigger_readings_rejected <= arm.incomplete_reads,
                 "host link: the gripper trigger read and sent every tick its reply arrived");
  g_checks.check(!g_app.estop_latched() && g_app.leader_core().shc().enabled(),
                 "host link: at the end the e-stop is released and SHC is on (the host's last commands)");
  g_checks.check(rec.clock_steps_back == 0, "board: the SysTick clock never stepped back over the run");
  g_checks.check(mps2::stack_high_water_bytes() < mps2::stack_reserved_bytes(),
                 "stack: never reached the end of its reserve");

  sh::write_uint(static_cast<std::uint64_t>(g_checks.total() - g_checks.failed()));
  sh::write0(" of ");
  sh::write_uint(static_cast<std::uint64_t>(g_checks.total()));
  sh::write0(" checks passed\n");
  const bool pass = g_checks.failed() == 0;
  sh::write0(pass ? "AIREC CLOSED LOOP PASS\n" : "AIREC CLOSED LOOP FAIL\n");
  return pass ? 0 : 1;
}
