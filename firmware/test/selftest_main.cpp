// The self-checking firmware image for the emulated board: the leader application's real loop (SysTick-paced,
// LoopAccounting from the board clock, StageWatchdog kicking the board watchdog) driving the in-image plant
// instead of the Dynamixel bus, plus checks of the board's drivers. Prints one PASS/FAIL line per check and
// "AIREC FIRMWARE SELFTEST PASS" at the end; main's return value is QEMU's exit status.
//
// Behaviour checked (tests/firmware runs this under qemu-system-arm -M mps2-an386):
//   boot  the image's calibration blob (leader_calibration_blob.hpp) boots the application to running; a
//      copy with one byte flipped, and one with a neutral posture outside the limits and its CRC fixed, boot
//      to the safe state with their fault codes and zero Goal Currents; the valid blob then boots again;
//   A  released from a displaced posture with SHC on, every joint moves to its neutral posture, and the SHC
//      torque never leaves [-L_i, +L_i];
//   B  with SHC off (gravity compensation only) the arm stays where it was released;
//   C  injected faults (NaN / Inf / impossible readings, bus timeouts, failed writes, a joint that stays bad)
//      are reported and never give a non-finite or over-limit Goal Current; the watchdog is kicked only when
//      every stage checked in.
#include <array>
#include <bit>
#include <cmath>
#include <cstdint>
#include <limits>

#include "airec/core/calibration_blob.hpp"
#include "airec/core/leader_core.hpp"
#include "app/boot.hpp"
#include "app/leader_app.hpp"
#include "board.hpp"
#include "checks.hpp"
#include "in_image_plant.hpp"
#include "leader_arm_table.hpp"  // only the host-computed reference posture and torques
#include "leader_calibration_blob.hpp"
#include "semihosting.hpp"

namespace {

namespace mps2 = airec::board::mps2_an386;
namespace sh = airec::board::semihosting;
namespace core = airec::core;
namespace fw = airec::firmware;
using fw::test::InImagePlant;
using App = fw::LeaderApp<mps2::SysTickClock, mps2::SoftwareWatchdog, InImagePlant>;

// 50 ms: many ticks of slack for the pauses between scenarios, short against what the arm can do unattended.
constexpr std::uint32_t kWatchdogTimeoutTicks = 50;
// How long the operator holds the arm before releasing it (the SHC and feed-forward ramps finish well
// inside).
constexpr int kHoldTicks = 200;
// After release: 3 s of arm motion.
constexpr int kReleaseTicks = 3000;
// A: within this of neutral at the end. Coulomb friction (0.08 N.m) against Kp = L / 0.1 rad stops a joint up
// to 0.08 / 2.05 = 0.039 rad short, plus the 5 % gravity model error.
constexpr float kHomedTolerance_rad = 0.06f;
// B: moved at most this much from where it was released.
constexpr float kStayTolerance_rad = 0.02f;

// The arm and the core configuration, as booted from the calibration blob.
fw::BootCalibration g_calibration;
const core::ArmModel<float>& g_arm = g_calibration.data.arm;
const core::LeaderCoreConfig<float>& g_config = g_calibration.config;
// RAM copy of the blob for the corruption checks (the original stays in flash).
std::array<std::uint8_t, fw::kLeaderCalibrationBlob.size()> g_blob_copy;
InImagePlant g_plant;
App g_app{mps2::board().clock, mps2::board().watchdog, g_plant};
fw::test::Checks g_checks;

core::JointVec<float> displaced_posture() {
  core::JointVec<float> q;
  // Well inside every joint's limits, 0.2 to 0.8 rad from neutral (the reference posture of the gravity
  // check).
  for (int i = 0; i < fw::kLeaderJointCount; ++i)
    q[i] = fw::kReferencePosture_rad[static_cast<std::size_t>(i)];
  return q;
}

float shc_limit_Nm(int joint) {
  return g_config.shc.joints[static_cast<std::size_t>(joint)].limit_Nm;
}

void print_joint_values(const char* label, const core::JointVec<float>& v, int decimals) {
  sh::write0(label);
  for (int i = 0; i < fw::kLeaderJointCount; ++i) {
    sh::write0(i == 0 ? " " : ", ");
    sh::write_fixed(v[i], decimals);
  }
  sh::write0("\n");
}

void print_loop_statistics(const char* scenario) {
  const core::LoopStatistics& s = g_app.loop_statistics();
  sh::write0("INFO loop ");
  sh::write0(scenario);
  sh::write0(": ticks=");
  sh::write_uint(s.ticks);
  sh::write0(" overruns=");
  sh::write_uint(s.overruns);
  sh::write0(" missed=");
  sh::write_uint(s.missed_deadlines);
  sh::write0(" max_tick_ns=");
  sh::write_uint(s.max_tick_ns);
  sh::write0(" mean_tick_ns=");
  sh::write_uint(s.mean_tick_ns());
  sh::write0(" max_jitter_ns=");
  sh::write_uint(s.max_jitter_ns);
  sh::write0("\n");
}

// What every tick of every scenario must satisfy: the written currents within the servo's Current Limit and
// the core's outputs finite.
struct TickInvariants {
  int violations = 0;
  void check() {
    const core::LeaderCommand<float>& c = g_app.last_command();
    const fw::GoalCurrents& currents = g_app.last_currents();
    for (int i = 0; i < fw::kLeaderJointCount; ++i) {
      const auto k = static_cast<std::size_t>(i);
      const std::int16_t limit = g_config.actuators[k].current_limit_lsb;
      if (currents[k] > limit || currents[k] < -limit) ++violations;
      if (!std::isfinite(c.shc.command_Nm[i]) || !std::isfinite(c.shc.homing_Nm[i])) ++violations;
    }
  }
};

// Runs `ticks` SysTick-paced control ticks, calling per_tick() after each.
template <typename PerTick>
void run_ticks(int ticks, PerTick&& per_tick) {
  for (int t = 0; t < ticks; ++t) {
    mps2::board().clock.wait_for_next_tick();
    g_app.tick();
    per_tick();
  }
}

void run_ticks(int ticks) {
  run_ticks(ticks, [] {});
}

// Configures the application afresh, puts the plant at q0 held by the "operator", and ticks until the SHC and
// feed-forward ramps are done.
bool start_scenario(bool shc_on, const core::JointVec<float>& q0) {
  if (g_app.configure(g_arm, g_config) != core::Status::kOk) return false;
  g_app.set_shc_enabled(shc_on);
  g_plant.reset(q0);
  g_plant.set_held(true);
  g_app.restart_loop_accounting();
  run_ticks(kHoldTicks);
  return g_app.state() == fw::AppState::kRunning && !g_app.last_command().shc.transitioning;
}

void check_board() {
  mps2::Board& b = mps2::board();
  g_checks.check(b.dynamixel_uart.self_test(mps2::kApbClockHz) == 0,
                 "board: UART0 (Dynamixel) register self-test");
  g_checks.check(b.host_uart.self_test(mps2::kApbClockHz) == 0,
                 "board: UART1 (host link) register self-test");
  // Back to the rates the firmware uses.
  g_checks.check(b.dynamixel_uart.init(mps2::kDynamixelBaud, mps2::kApbClockHz) == mps2::UartStatus::kOk &&
                     b.dynamixel_uart.baud_divider() == 25u,
                 "board: UART0 at 1 Mbit/s (BAUDDIV 25)");

  // SysTick: each wait_for_next_tick() ends at a tick interrupt, each interrupt adds one to the count, and
  // the clock never goes backwards. "Ten waits, ten ticks" holds on instruction time only (silicon, QEMU with
  // -icount): QEMU without -icount runs the SysTick on the host's clock, and a QEMU preempted by a loaded
  // host delivers the periods it missed late, back to back, so one wait can see two interrupts (the ISR of
  // the second tail-chains onto the first). That made this check fail under load (issue 9 item 17: "11 ticks
  // counted, 0 between waits", 2026-12-17). So the image checks what holds on any clock -- every wait ends
  // at a tick, none early -- and reports the counts; tests/firmware/build_and_run.sh, on -icount time,
  // requires exactly one tick per wait and none between waits. The count before each wait is read with
  // interrupts masked, so no tick can land between it and the wait's own read (the wait's WFI wakes on the
  // masked interrupt, and the wait unmasks it).
  const std::uint32_t t0 = b.clock.ticks();
  const std::uint64_t ns0 = b.clock.now_ns();
  std::uint64_t previous = ns0;
  bool monotonic = true;
  bool each_wait_ended_at_a_tick = true;
  std::uint32_t between_waits = 0;
  std::uint32_t largest_step = 0;
  std::uint32_t last = t0;
  for (int i = 0; i < 10; ++i) {
    asm volatile("cpsid i" ::: "memory");
    const std::uint32_t before = b.clock.ticks();
    between_waits += before - last;
    last = b.clock.wait_for_next_tick();  // unmasks
    const std::uint32_t step = last - before;
    each_wait_ended_at_a_tick = each_wait_ended_at_a_tick && step >= 1u;
    largest_step = step > largest_step ? step : largest_step;
    for (int r = 0; r < 50; ++r) {
      const std::uint64_t now = b.clock.now_ns();
      monotonic = monotonic && now >= previous;
      previous = now;
    }
  }
  const std::uint32_t end = b.clock.ticks();
  const std::uint64_t elapsed = b.clock.now_ns() - ns0;
  between_waits += end - last;
  sh::write0("INFO SysTick: 10 waits, ");
  sh::write_uint(end - t0);
  sh::write0(" ticks counted, ");
  sh::write_uint(between_waits);
  sh::write0(" between waits, at most ");
  sh::write_uint(largest_step);
  sh::write0(" in one wait\n");
  g_checks.check(each_wait_ended_at_a_tick && end - t0 >= 10u, "board: SysTick interrupt counts ticks");
  g_checks.check(monotonic && elapsed >= 9'000'000u, "board: now_ns() monotonic and advancing 1 ms per tick");

  // Watchdog logic on a private instance (the board's one is armed for the loop below and must not expire).
  mps2::SoftwareWatchdog w;
  bool ok = !w.ISR_tick();  // unarmed: never expires
  w.start(3);
  ok = ok && !w.ISR_tick() && !w.ISR_tick();
  w.kick();
  ok = ok && !w.ISR_tick() && !w.ISR_tick() && !w.expired();
  ok = ok && w.ISR_tick() && w.expired() && !w.ISR_tick();  // expires on the third tick after the kick, once
  g_checks.check(ok, "board: software watchdog expires 3 ticks after the last kick, not before");
}

// Ticks a few times at rest and reports whether every Goal Current written was 0.
bool outputs_stay_zero(int ticks) {
  bool zero = true;
  for (int t = 0; t < ticks; ++t) {
    g_app.tick();
    for (const std::int16_t c : g_app.last_currents()) zero = zero && c == 0;
    zero = zero && g_plant.motor_torque_Nm().isZero(0.0f);
  }
  return zero;
}

bool boot_refused_with(const fw::BootDecision& d, core::BlobStatus status) {
  return !d.running() && d.fault == fw::BootFault::kCalibrationRejected &&
         d.fault_detail == static_cast<std::uint8_t>(status) && g_app.state() == fw::AppState::kSafeState;
}

void check_boot() {
  fw::BootDecision d = fw::boot(fw::kLeaderCalibrationBlob, g_calibration, g_app);
  g_checks.check(
      d.running() && d.fault == fw::BootFault::kNone && g_app.state() == fw::AppState::kWaitingForReadings,
      "boot: the image's calibration blob is accepted and configures the application",
      core::to_string(static_cast<core::BlobStatus>(d.fault_detail)));
  sh::write0("INFO calibration blob: ");
  sh::write_uint(fw::kLeaderCalibrationBlob.size());
  sh::write0(" bytes, serial ");
  sh::write_uint(d.calibration_serial);
  sh::write0(", ");
  sh::write_int(g_arm.joint_count);
  sh::write0(" joints\n");
  const core::Status ps = g_plant.configure(g_arm, core::kXm430W350, fw::test::PlantSettings{});
  g_checks.check(ps == core::Status::kOk, "model: in-image plant configured");
  g_plant.reset(core::JointVec<float>::Zero());
  g_plant.set_held(true);
  g_app.tick();
  g_checks.check(g_app.state() == fw::AppState::kRunning,
                 "boot: a valid blob boots to running (first valid readings)");

  // One byte flipped in RAM: the CRC catches it, the application goes to the safe state and drives nothing.
  g_blob_copy = fw::kLeaderCalibrationBlob;
  namespace layout = core::blob_layout;
  const std::size_t neutral4 = layout::kFirstJoint + 3 * layout::kJointBytes + layout::kNeutral;
  g_blob_copy[neutral4 + 3] ^= 0x01u;
  d = fw::boot(g_blob_copy, g_calibration, g_app);
  g_checks.check(boot_refused_with(d, core::BlobStatus::kCrcMismatch),
                 "boot: a blob with one byte flipped boots to the safe state, fault CRC mismatch",
                 core::to_string(static_cast<core::BlobStatus>(d.fault_detail)));
  g_checks.check(outputs_stay_zero(20), "boot: in the safe state every Goal Current is 0 (no SHC torque)");
  // The same edit made consistently (CRC fixed): the content rules, on the MCU, still refuse it.
  g_blob_copy = fw::kLeaderCalibrationBlob;
  const auto bits = std::bit_cast<std::uint32_t>(0.5f);  // joint 4's upper limit is 0.1 rad
  for (std::size_t b = 0; b < 4; ++b) g_blob_copy[neutral4 + b] = static_cast<std::uint8_t>(bits >> (8 * b));
  const bool resealed = core::reseal_calibration_blob(g_blob_copy);
  d = fw::boot(g_blob_copy, g_calibration, g_app);
  const bool refused = boot_refused_with(d, core::BlobStatus::kNeutralOutsideLimits);
  g_checks.check(resealed && refused && d.fault_joint == 3,
                 "boot: a resealed blob with joint 4's neutral outside its limits boots to the safe state, "
                 "naming joint 4",
                 core::to_string(static_cast<core::BlobStatus>(d.fault_detail)));
  g_checks.check(outputs_stay_zero(20), "boot: after a content refusal too, every Goal Current is 0");

  // Recovery: the valid blob boots again (what the scenarios below run on).
  d = fw::boot(fw::kLeaderCalibrationBlob, g_calibration, g_app);
  g_app.tick();
  g_checks.check(d.running() && g_app.state() == fw::AppState::kRunning,
                 "boot: the valid blob boots again after a refusal");
}

void check_model() {
  core::JointVec<float> q = core::JointVec<float>::Zero();
  for (int i = 0; i < fw::kLeaderJointCount; ++i)
    q[i] = fw::kReferencePosture_rad[static_cast<std::size_t>(i)];
  core::JointVec<float> tau;
  g_app.leader_core().gravity().torques_Nm(q, tau);
  float worst = 0.0f;
  for (int i = 0; i < fw::kLeaderJointCount; ++i) {
    worst = std::fmax(worst, std::fabs(tau[i] - fw::kReferenceGravity_Nm[static_cast<std::size_t>(i)]));
  }
  sh::write0("INFO float gravity vs host double reference: max error ");
  sh::write_fixed(worst * 1e6f, 3);
  sh::write0(" uN.m\n");
  g_checks.check(worst <= 1e-5f, "model: float gravity matches the host's double reference within 1e-5 N.m");
  print_joint_values("INFO plant inertia [kg.m2]:", g_plant.inertia_kg_m2(), 4);
}

void scenario_a_homing() {
  const core::JointVec<float> q0 = displaced_posture();
  g_checks.check(start_scenario(true, q0), "A: SHC on, ramps finished while held");
  g_plant.set_held(false);
  TickInvariants invariants;
  core::JointVec<float> max_abs_homing = core::JointVec<float>::Zero();
  bool within_band = true;
  std::uint16_t saturated_seen = 0;
  run_ticks(kReleaseTicks, [&] {
    invariants.check();
    const core::ShcOutput<float>& shc = g_app.last_command().shc;
    saturated_seen = static_cast<std::uint16_t>(saturated_seen | shc.saturated_mask);
    for (int i = 0; i < fw::kLeaderJointCount; ++i) {
      const float u = std::fabs(shc.homing_Nm[i]);
      max_abs_homing[i] = std::fmax(max_abs_homing[i], u);
      // The band is [-L, +L] (alpha = 0); a relative 1e-6 allows for the float rounding of L itself.
      within_band = within_band && u <= shc_limit_Nm(i) * (1.0f + 1e-6f);
    }
  });
  const core::JointVec<float>& q = g_plant.position_rad();
  bool homed = true;
  for (int i = 0; i < fw::kLeaderJointCount; ++i) {
    const float error = std::fabs(q[i] - g_config.shc.neutral_rad[i]);
    homed = homed && error <= kHomedTolerance_rad &&
            error < 0.2f * std::fabs(q0[i] - g_config.shc.neutral_rad[i]);
  }
  print_joint_values("INFO A released at [rad]:", q0, 3);
  print_joint_values("INFO A after 3 s   [rad]:", q, 3);
  print_joint_values("INFO A max |SHC torque| [N.m]:", max_abs_homing, 4);
  sh::write0("INFO A limit L = ");
  sh::write_fixed(shc_limit_Nm(0), 4);
  sh::write0(" N.m per joint (5 % of 4.1 N.m)\n");
  g_checks.check(homed, "A: every joint moved to neutral (within 0.06 rad and 20 % of its displacement)");
  g_checks.check(within_band, "A: |SHC torque| <= L on every joint, every tick");
  g_checks.check(saturated_seen == 0xFFu,
                 "A: every joint's homing torque saturated at L on the way (constant-torque homing)");
  g_checks.check(invariants.violations == 0, "A: currents finite and within the Current Limit every tick");
  print_loop_statistics("A");
}

void scenario_b_no_homing() {
  const core::JointVec<float> q0 = displaced_posture();
  g_checks.check(start_scenario(false, q0), "B: SHC off, feed-forward ramp finished while held");
  g_plant.set_held(false);
  TickInvariants invariants;
  float max_abs_homing_command = 0.0f;
  run_ticks(kReleaseTicks, [&] {
    invariants.check();
    const core::LeaderCommand<float>& c = g_app.last_command();
    for (int i = 0; i < fw::kLeaderJointCount; ++i) {
      max_abs_homing_command =
          std::fmax(max_abs_homing_command, std::fabs(c.shc.command_Nm[i] - c.gravity_Nm[i]));
    }
  });
  const core::JointVec<float>& q = g_plant.position_rad();
  float max_drift = 0.0f;
  for (int i = 0; i < fw::kLeaderJointCount; ++i) max_drift = std::fmax(max_drift, std::fabs(q[i] - q0[i]));
  print_joint_values("INFO B after 3 s   [rad]:", q, 3);
  sh::write0("INFO B max drift ");
  sh::write_fixed(max_drift, 4);
  sh::write0(" rad, max |command - gravity| ");
  sh::write_fixed(max_abs_homing_command, 6);
  sh::write0(" N.m\n");
  g_checks.check(max_drift <= kStayTolerance_rad, "B: with SHC off the arm stays where released (no homing)");
  g_checks.check(max_abs_homing_command <= 1e-6f,
                 "B: with SHC off the command is the gravity feed-forward alone");
  g_checks.check(invariants.violations == 0, "B: currents finite and within the Current Limit every tick");
  print_loop_statistics("B");
}

// The core on its own, without the application's validation: NaN and Inf inputs still give finite currents
// within the limit. Its own function so that its locals are not on the stack of the scenario's deeper calls.
__attribute__((noinline)) void check_core_alone_on_bad_readings(const core::JointVec<float>& q0) {
  const float nan = std::numeric_limits<float>::quiet_NaN();
  const float inf = std::numeric_limits<float>::infinity();
  core::LeaderCore<float>& leader = g_app.leader_core();
  bool core_safe = true;
  for (int joint = 0; joint < fw::kLeaderJointCount; ++joint) {
    for (int kind = 0; kind < 3; ++kind) {
      core::JointVec<float> q = q0;
      core::JointVec<float> dq = core::JointVec<float>::Zero();
      if (kind == 0) q[joint] = nan;
      if (kind == 1) q[joint] = inf;
      if (kind == 2) dq[joint] = nan;
      core::LeaderCommand<float> out;
      leader.step(q, dq, out);
      for (int i = 0; i < fw::kLeaderJointCount; ++i) {
        const auto k = static_cast<std::size_t>(i);
        const std::int16_t limit = g_config.actuators[k].current_limit_lsb;
        core_safe = core_safe && std::isfinite(out.shc.command_Nm[i]) && out.goal_current_lsb[k] <= limit &&
                    out.goal_current_lsb[k] >= -limit;
      }
    }
  }
  g_checks.check(core_safe, "C: the core alone turns NaN/Inf readings into finite, in-limit currents");
}

void scenario_c_faults() {
  const core::JointVec<float> q0 = displaced_posture();
  g_checks.check(start_scenario(true, q0), "C: SHC on, ramps finished while held");
  g_plant.set_held(false);
  TickInvariants invariants;
  auto each_tick = [&] { invariants.check(); };
  run_ticks(300, each_tick);
  const float nan = std::numeric_limits<float>::quiet_NaN();
  const float inf = std::numeric_limits<float>::infinity();

  g_plant.inject_position(3, nan, 1);
  run_ticks(1, each_tick);
  const fw::AppFaults& f = g_app.faults();
  g_checks.check(f.rejected_joint_mask == (1u << 3) && f.rejected_readings == 1 &&
                     g_app.state() == fw::AppState::kRunning,
                 "C: a NaN position on joint 4 is reported (mask, count), the loop keeps running");
  g_checks.check(std::isfinite(g_app.used_position_rad()[3]),
                 "C: the core got joint 4's last good position instead");
  run_ticks(20, each_tick);

  g_app.clear_faults();
  g_plant.inject_velocity(1, inf, 3);
  run_ticks(3, each_tick);
  g_checks.check(f.rejected_joint_mask == (1u << 1) && f.rejected_readings == 3,
                 "C: an infinite velocity on joint 2 for 3 ticks is reported");
  g_plant.inject_position(6, 1.0e6f, 1);
  run_ticks(1, each_tick);
  g_checks.check((f.rejected_joint_mask & (1u << 6)) != 0u,
                 "C: an impossible position (1e6 rad) on joint 7 is reported");
  run_ticks(20, each_tick);

  const std::uint32_t withheld0 = g_app.stage_watchdog().withheld_kicks();
  g_plant.fail_reads(3);
  run_ticks(3, each_tick);
  g_checks.check(f.bus_read_errors == 3 && g_app.stage_watchdog().withheld_kicks() - withheld0 == 3 &&
                     g_app.stage_watchdog().last_missing_mask() == (1u << fw::kStageSense),
                 "C: 3 bus read timeouts are reported and withhold 3 watchdog kicks (sense missing)");
  g_plant.fail_writes(2);
  run_ticks(2, each_tick);
  g_checks.check(f.bus_write_errors == 2 && g_app.stage_watchdog().withheld_kicks() - withheld0 == 5 &&
                     g_app.stage_watchdog().last_missing_mask() == (1u << fw::kStageActuate),
                 "C: 2 failed writes are reported and withhold 2 more kicks (actuate missing)");
  const std::uint32_t kicks0 = g_app.stage_watchdog().kicks();
  run_ticks(10, each_tick);
  g_checks.check(g_app.stage_watchdog().kicks() - kicks0 == 10 && !mps2::board().watchdog.expired() &&
                     g_app.state() == fw::AppState::kRunning,
                 "C: kicks resume once every stage checks in again; the watchdog never expired");

  // A joint that stays bad: fault stop after 10 consecutive bad ticks, all currents 0 from then on.
  g_plant.inject_position(5, nan, 30);
  int ticks_to_stop = -1;
  bool zero_after_stop = true;
  for (int t = 0; t < 30; ++t) {
    run_ticks(1, each_tick);
    if (g_app.state() == fw::AppState::kFaultStop) {
      if (ticks_to_stop < 0) ticks_to_stop = t + 1;
      for (const std::int16_t c : g_app.last_currents()) zero_after_stop = zero_after_stop && c == 0;
    }
  }
  sh::write0("INFO C fault stop after ");
  sh::write_int(ticks_to_stop);
  sh::write0(" consecutive bad readings of joint 6\n");
  g_checks.check(
      ticks_to_stop == 11 && f.stop_reason == fw::FaultStopReason::kJointReadingsBad && f.stop_joint == 5,
      "C: a joint bad for more than 10 ticks latches the fault stop, naming the joint");
  g_checks.check(zero_after_stop, "C: in fault stop every Goal Current is 0");
  const std::uint32_t kicks1 = g_app.stage_watchdog().kicks();
  run_ticks(20, each_tick);
  g_checks.check(g_app.state() == fw::AppState::kFaultStop && g_app.stage_watchdog().kicks() - kicks1 == 20,
                 "C: the fault stop is latched (healthy readings do not clear it); the loop still kicks");
  g_checks.check(f.nonfinite_commands == 0 && f.out_of_range_currents == 0 && invariants.violations == 0,
                 "C: no non-finite command and no over-limit current in any tick");

  check_core_alone_on_bad_readings(q0);
  print_loop_statistics("C");
}

}  // namespace

int main() {
  sh::write0("airec leader firmware self-test, board mps2-an386 (Cortex-M4F)\n");
  if (!mps2::board_init()) {
    sh::write0("FAIL board_init\nAIREC FIRMWARE SELFTEST FAIL\n");
    return 1;
  }
  check_board();
  check_boot();
  check_model();
  mps2::board().watchdog.start(kWatchdogTimeoutTicks);
  scenario_a_homing();
  scenario_b_no_homing();
  scenario_c_faults();

  sh::write0("INFO watchdog kicks ");
  sh::write_uint(mps2::board().watchdog.kicks());
  sh::write0(", stack high-water ");
  sh::write_uint(mps2::stack_high_water_bytes());
  sh::write0(" of ");
  sh::write_uint(mps2::stack_reserved_bytes());
  sh::write0(" bytes\n");
  g_checks.check(mps2::stack_high_water_bytes() < mps2::stack_reserved_bytes(),
                 "stack: never reached the end of its reserve");

  sh::write_uint(static_cast<std::uint64_t>(g_checks.total() - g_checks.failed()));
  sh::write0(" of ");
  sh::write_uint(static_cast<std::uint64_t>(g_checks.total()));
  sh::write0(" checks passed\n");
  const bool pass = g_checks.failed() == 0;
  sh::write0(pass ? "AIREC FIRMWARE SELFTEST PASS\n" : "AIREC FIRMWARE SELFTEST FAIL\n");
  return pass ? 0 : 1;
}
