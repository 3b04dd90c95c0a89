// The leader controller's application: one control tick = sense (read every joint), control (the core's
// gravity + Soft Homing Control + Goal Current), actuate (write every Goal Current), with the tick's timing
// accounted from the board's clock and the watchdog kicked only when all three stages checked in.
//
// Written against hal/ concepts and JointBus only, so the same code runs on the emulated board, on the
// STM32G474, and in a host test with sim_hal. The board's main loop paces it (one tick() per SysTick).
//
// Readings are validated before the core sees them. A rejected joint reading (not finite, or outside what the
// joint can physically reach) is reported and replaced by that joint's last good position at zero velocity; a
// joint (or the bus) bad for more than max_consecutive_bad_ticks in a row latches the fault stop, in which
// every Goal Current is 0 (the servos go limp; the leader is a 1 kg handle the operator holds). The loop
// keeps running, reporting and kicking the watchdog in fault stop: the watchdog is for a loop that hangs.
//
// A dead servo bus (servo power off, a cable out) is a latched "no servos" state, not a watchdog reset loop:
// after max_consecutive_bad_ticks failed reads in a row the loop stops reading every tick, writes zero
// currents, keeps kicking (nothing hangs: the sense stage checks in having decided not to read), and retries
// one read every no_servos_retry_every_ticks. When a retry is answered, servos_answered_again() tells the
// board's main loop to set the servos up again (they lost their settings with their power) and configure().
#pragma once

#include <algorithm>
#include <cmath>
#include <cstdint>

#include "airec/core/leader_core.hpp"
#include "airec/core/loop_accounting.hpp"
#include "airec/hal/clock.hpp"
#include "airec/hal/watchdog.hpp"
#include "bench_markers.hpp"
#include "joint_bus.hpp"

namespace airec::firmware {

enum LoopStage : int { kStageSense = 0, kStageControl = 1, kStageActuate = 2, kLoopStageCount = 3 };

enum class AppState : std::uint8_t {
  kUnconfigured,
  kWaitingForReadings,  // configured; outputs 0 until one tick in which every joint read valid
  kRunning,
  kFaultStop,  // latched; outputs 0 until configure() is called again
  kSafeState,  // boot found no calibration to run on (boot.hpp): outputs 0 until configure() succeeds
};

enum class FaultStopReason : std::uint8_t { kNone, kJointReadingsBad, kBusReadsFailing };

struct AppSettings {
  std::uint32_t period_ns = 1'000'000;  // 1 kHz
  // A reading further than this beyond a joint's URDF limits cannot be a real posture (the stops are at the
  // limits, and 20 degrees past them is broken hardware or a corrupt value). 2026-12-12.
  float reach_margin_rad = 0.35f;
  // A velocity above this multiple of the servo's no-load speed cannot be real either (the operator can
  // backdrive a joint faster than the motor turns it, but not 4x). 2026-12-12.
  float velocity_bound_factor = 4.0f;
  // 10 ticks (10 ms) of bad data in a row: long enough to ride out a corrupt packet or two, short enough that
  // the arm cannot move far on a stale reading (at 2.5 rad/s, 0.025 rad).
  std::uint32_t max_consecutive_bad_ticks = 10;
  // No servos: one read attempt every 100 ms. Each attempt on a dead bus costs one reply timeout (~1 ms on
  // the STM32's 4 Mbit/s bus, an overrun the loop counts), so 10 Hz keeps the loop's timing nearly clean and
  // still notices returning servo power within a tenth of a second. 2026-12-12.
  std::uint32_t no_servos_retry_every_ticks = 100;
};

struct AppFaults {
  std::uint16_t rejected_joint_mask = 0;  // bit i: joint i had a rejected reading since clear_faults()
  std::uint32_t rejected_readings = 0;    // joint-ticks rejected
  std::uint32_t bus_read_errors = 0;
  std::uint32_t bus_write_errors = 0;
  std::uint32_t nonfinite_commands = 0;     // joint-ticks where the core's command was not finite (stays 0)
  std::uint32_t out_of_range_currents = 0;  // joint-ticks where a current exceeded its limit (stays 0)
  std::uint32_t no_servos_retries = 0;      // reads attempted in the no-servos state
  FaultStopReason stop_reason = FaultStopReason::kNone;
  int stop_joint = -1;  // for kJointReadingsBad: the first joint that exceeded the count
};

template <hal::MonotonicClock Clock, hal::Watchdog Watchdog, JointBus Bus>
class LeaderApp {
 public:
  LeaderApp(Clock& clock, Watchdog& watchdog, Bus& bus, const AppSettings& settings = AppSettings{})
      : clock_(clock), watchdog_(watchdog), bus_(bus), settings_(settings), accounting_(settings.period_ns) {}

  // (Re)starts the application on a model and configuration; clears faults, ramps and the fault stop.
  core::Status configure(const core::ArmModel<float>& model, const core::LeaderCoreConfig<float>& config) {
    state_ = AppState::kUnconfigured;
    const core::Status s = core_.configure(model, config);
    if (s != core::Status::kOk) return s;
    joint_count_ = model.joint_count;
    for (int i = 0; i < core::kMaxJoints; ++i) {
      const auto k = static_cast<std::size_t>(i);
      const bool used = i < joint_count_;
      reach_lower_rad_[i] = used ? model.joints[k].lower_rad - settings_.reach_margin_rad : 0.0f;
      reach_upper_rad_[i] = used ? model.joints[k].upper_rad + settings_.reach_margin_rad : 0.0f;
      velocity_bound_rad_s_[i] =
          used ? model.joints[k].max_velocity_rad_s * settings_.velocity_bound_factor : 0.0f;
      // Never negative (a negative limit would have no currents within it): control()'s one-comparison check
      // relies on it.
      current_limit_lsb_[k] =
          used ? std::max(config.actuators[k].current_limit_lsb, std::int16_t{0}) : std::int16_t{0};
      consecutive_bad_[k] = 0;
    }
    q_rad_.setZero();
    dq_rad_s_.setZero();
    currents_.fill(0);
    consecutive_bus_errors_ = 0;
    no_servos_ = false;
    servos_answered_ = false;
    ticks_since_retry_ = 0;
    faults_ = AppFaults{};
    state_ = AppState::kWaitingForReadings;
    return core::Status::kOk;
  }

  // configure() again on the configuration the core runs now: the host's limit and neutral updates and its
  // SHC switches (global, per joint, feed-forward: its last ShcCommand) are kept, not replaced by the blob's.
  // For the board's main loop when the servos come back after a dead bus. The output ramps in from zero.
  core::Status configure_again() {
    core::LeaderCoreConfig<float> next = core_.config();
    const core::SoftHomingController<float>& shc = core_.shc();
    next.shc.gravity_feedforward = shc.gravity_feedforward();
    for (int j = 0; j < joint_count_; ++j)
      next.shc.joints[static_cast<std::size_t>(j)].enabled =
          shc.config().joints[static_cast<std::size_t>(j)].enabled;
    // The model is the one the core holds (LeaderCore::configure copies it onto itself, as the host link's
    // updates do); the global SHC switch survives a reconfiguration of the core.
    return configure(core_.gravity().model(), next);
  }

  void set_shc_enabled(bool on) { core_.shc().set_enabled(on); }

  // Boot's safe state: nothing of any earlier configuration runs. Every Goal Current is 0 and no joint is
  // validated (there are no limits to validate against) until configure() succeeds; the loop keeps reading,
  // kicking the watchdog and reporting. Neither bad readings nor bus errors turn it into a fault stop.
  void enter_safe_state() {
    state_ = AppState::kSafeState;
    no_servos_ = false;
    servos_answered_ = false;
    consecutive_bus_errors_ = 0;
    joint_count_ = 0;
    currents_.fill(0);
  }

  // E-stop from the host link: while latched every Goal Current is 0 (the servos go limp, as in fault stop),
  // and only an explicit release clears it. The loop keeps reading and reporting.
  void set_estop(bool latched) { estop_latched_ = latched; }
  bool estop_latched() const { return estop_latched_; }
  const JointReadings& raw_readings() const { return raw_; }

  // The bus stopped answering (latched until configure() or enter_safe_state()): see the header comment.
  bool no_servos() const { return no_servos_; }
  // In the no-servos state, a retry read was answered: set the servos up again, then configure().
  bool servos_answered_again() const { return servos_answered_; }

  // One control tick. Call once per period, from thread mode.
  void tick() {
    accounting_.tick_started(clock_.now_ns());
    sense();
    control();
    actuate();
    stages_.kick_if_all_checked_in(watchdog_);
    tick_finished_ns_ = clock_.now_ns();
    accounting_.tick_finished(tick_finished_ns_);
  }
  // The clock's reading at the end of the last tick() (outputs written): the host link stamps the tick's
  // state with it rather than reading the clock again right after (a clock read is ~30 instructions of the
  // tick on the M4; 2026-12-21).
  std::uint64_t tick_finished_ns() const { return tick_finished_ns_; }

  // Starts the timing statistics afresh (after a pause in ticking, which would otherwise count as missed
  // deadlines).
  void restart_loop_accounting() { accounting_ = core::LoopAccounting(settings_.period_ns); }

  AppState state() const { return state_; }
  const AppFaults& faults() const { return faults_; }
  void clear_faults() {
    const FaultStopReason reason = faults_.stop_reason;
    const int joint = faults_.stop_joint;
    faults_ = AppFaults{};
    faults_.stop_reason = reason;  // the latch stays until configure()
    faults_.stop_joint = joint;
  }
  const core::LoopStatistics& loop_statistics() const { return accounting_.statistics(); }
  const core::StageWatchdog<kLoopStageCount>& stage_watchdog() const { return stages_; }
  const core::LeaderCommand<float>& last_command() const { return command_; }
  const GoalCurrents& last_currents() const { return currents_; }
  const core::JointVec<float>& used_position_rad() const { return q_rad_; }
  core::LeaderCore<float>& leader_core() { return core_; }
  int joint_count() const { return joint_count_; }

 private:
  void sense() {
    if (no_servos_) return sense_without_servos();
    const BusStatus read = bus_.read_joints(raw_);
    if (read != BusStatus::kOk) {
      ++faults_.bus_read_errors;
      // Hold every joint at its last good position, at rest.
      dq_rad_s_.setZero();
      if (++consecutive_bus_errors_ > settings_.max_consecutive_bad_ticks) {
        fault_stop(FaultStopReason::kBusReadsFailing, -1);  // not in the safe state, which stays what it is
        no_servos_ = true;
        ticks_since_retry_ = 0;
      }
      return;
    }
    consecutive_bus_errors_ = 0;
    stages_.check_in(kStageSense);
    bool all_valid = true;
    for (int i = 0; i < joint_count_; ++i) {
      const auto k = static_cast<std::size_t>(i);
      const float q = raw_.position_rad[i];
      const float dq = raw_.velocity_rad_s[i];
      // Written so that NaN fails every comparison and is rejected.
      const bool valid =
          q >= reach_lower_rad_[i] && q <= reach_upper_rad_[i] && std::fabs(dq) <= velocity_bound_rad_s_[i];
      if (!valid) [[unlikely]] {
        all_valid = false;
        reject_reading(i);
        continue;
      }
      q_rad_[i] = q;
      dq_rad_s_[i] = dq;
      consecutive_bad_[k] = 0;
    }
    if (state_ == AppState::kWaitingForReadings && all_valid) state_ = AppState::kRunning;
  }

  // Out of line: inlined, GCC computed parts of it in every joint's common path (2026-12-21).
  [[gnu::noinline]] void reject_reading(int i) {
    dq_rad_s_[i] = 0.0f;  // q_rad_[i] keeps the last good position
    ++faults_.rejected_readings;
    faults_.rejected_joint_mask = static_cast<std::uint16_t>(faults_.rejected_joint_mask | (1u << i));
    if (++consecutive_bad_[static_cast<std::size_t>(i)] > settings_.max_consecutive_bad_ticks)
      fault_stop(FaultStopReason::kJointReadingsBad, i);
  }

  // The loop is alive and has decided not to read: that is a check-in. The watchdog still catches a loop
  // that hangs, which this one does not.
  void sense_without_servos() {
    dq_rad_s_.setZero();
    stages_.check_in(kStageSense);
    if (servos_answered_ || ++ticks_since_retry_ < settings_.no_servos_retry_every_ticks) return;
    ticks_since_retry_ = 0;
    ++faults_.no_servos_retries;
    if (bus_.read_joints(raw_) == BusStatus::kOk)
      servos_answered_ = true;
    else
      ++faults_.bus_read_errors;
  }

  void control() {
    if (state_ == AppState::kRunning && !estop_latched_) {
      bench_tick_begin();
      core_.step(q_rad_, dq_rad_s_, command_);
      bench_tick_end();
      for (int i = 0; i < joint_count_; ++i) {
        const auto k = static_cast<std::size_t>(i);
        if (!std::isfinite(command_.shc.command_Nm[i])) ++faults_.nonfinite_commands;
        std::int16_t current = command_.goal_current_lsb[k];
        const std::int16_t limit = current_limit_lsb_[k];
        // current outside [-limit, limit] (limit >= 0, see configure()) in one unsigned comparison instead
        // of two, in the check every tick pays for.
        if (static_cast<std::uint32_t>(current + limit) > static_cast<std::uint32_t>(2 * limit)) [[unlikely]]
          current = clamp_current(current, limit);
        currents_[k] = current;
      }
    } else {
      currents_.fill(0);
      // Held at zero: the way back (e-stop release, readings valid after configure()) ramps in from zero
      // like a switch-on, never stepping a joint's command by more than L (docs/shc.md).
      core_.shc().restart_ramps_from_zero();
    }
    stages_.check_in(kStageControl);
  }

  // Out of line, like reject_reading().
  [[gnu::noinline]] std::int16_t clamp_current(std::int16_t current, std::int16_t limit) {
    ++faults_.out_of_range_currents;
    return std::clamp(current, static_cast<std::int16_t>(-limit), limit);
  }

  void actuate() {
    if (bus_.write_goal_currents(currents_) == BusStatus::kOk) {
      stages_.check_in(kStageActuate);
    } else {
      ++faults_.bus_write_errors;
    }
  }

  void fault_stop(FaultStopReason reason, int joint) {
    if (state_ == AppState::kFaultStop || state_ == AppState::kSafeState) return;
    state_ = AppState::kFaultStop;
    faults_.stop_reason = reason;
    faults_.stop_joint = joint;
  }

  Clock& clock_;
  Watchdog& watchdog_;
  Bus& bus_;
  AppSettings settings_;
  core::LoopAccounting accounting_;
  core::StageWatchdog<kLoopStageCount> stages_{};
  core::LeaderCore<float> core_{};
  core::LeaderCommand<float> command_{};
  AppState state_ = AppState::kUnconfigured;
  AppFaults faults_{};
  int joint_count_ = 0;
  JointReadings raw_{};
  core::JointVec<float> q_rad_ = core::JointVec<float>::Zero();
  core::JointVec<float> dq_rad_s_ = core::JointVec<float>::Zero();
  core::JointVec<float> reach_lower_rad_ = core::JointVec<float>::Zero();
  core::JointVec<float> reach_upper_rad_ = core::JointVec<float>::Zero();
  core::JointVec<float> velocity_bound_rad_s_ = core::JointVec<float>::Zero();
  std::array<std::int16_t, core::kMaxJoints> current_limit_lsb_{};
  std::array<std::uint32_t, core::kMaxJoints> consecutive_bad_{};
  std::uint32_t consecutive_bus_errors_ = 0;
  bool no_servos_ = false;
  bool servos_answered_ = false;
  std::uint32_t ticks_since_retry_ = 0;
  GoalCurrents currents_{};
  bool estop_latched_ = false;
  std::uint64_t tick_finished_ns_ = 0;
};

}  // namespace airec::firmware
