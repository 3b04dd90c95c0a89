// The bridge's configuration: what `airec bridge --config FILE` reads (TOML, docs/bridge.md and the
// line-by-line example config/bridge.toml). Plain values with safe defaults; load_bridge_config()
// (bridge_config.cpp) fills them from a file and refuses anything it does not understand, naming the key.
#pragma once

#include <array>
#include <cstdint>
#include <optional>
#include <stdexcept>
#include <string>
#include <utility>

#include "airec/core/actuator.hpp"
#include "airec/core/joint_map.hpp"
#include "airec/link/follower_link.hpp"
#include "airec/link/leader_link.hpp"
#include "bridge/leader_validator.hpp"
#include "bridge/safety_filter.hpp"

namespace airec::host::bridge {

enum class CanBackend : std::uint8_t { kSocketCan, kSlcan };

struct CanBusConfig {
  CanBackend backend = CanBackend::kSocketCan;
  std::string interface = "can0";  // SocketCAN interface name, or the slcan adapter's serial device
  bool fd = true;  // CAN FD frames; false: classic CAN only (slcan). The leader bus must be CAN FD.
  int slcan_serial_baud = 115200;  // slcan only: the adapter's serial rate (USB CDC adapters ignore it)
  int slcan_bitrate_kbit = 1000;   // slcan only: the CAN bit rate the adapter is opened with (S command)
};

enum class FollowerKind : std::uint8_t { kCan, kDynamixel, kSim };

struct DynamixelFollowerConfig {
  std::string device = "/dev/ttyUSB0";
  int baud = 4'000'000;
  int actuator_count = 0;
  std::array<std::uint8_t, core::kMaxActuators> ids{};  // Dynamixel ID of actuator a (mapping.actuators[a])
  bool ids_given = false;  // the actuator tables give dynamixel_id (all of them: it is all or none)
  // The actuator tables' name (documentation, and what `airec dxl setup` calls the servo) and the
  // dynamixel_model they name: its Model Number (XM430-W350 1020, XM540-W150 1130), 0 if not given.
  // `airec dxl setup` refuses a servo of another model.
  std::array<std::string, core::kMaxActuators> names{};
  std::array<std::uint16_t, core::kMaxActuators> models{};
  int bus_watchdog_ms = 100;  // Bus Watchdog (addr 98) the servos are set to: they stop if the bridge dies
  // Position P/I/D Gain (84, 82, 80) written to every servo of the arm at bring-up, after the mode (which
  // resets them to the mode's defaults: 800, 0, 0). -1: leave the defaults. 0..16383.
  int position_p_gain = -1;
  int position_i_gain = -1;
  int position_d_gain = -1;
  // Each actuator's ticks <-> actuator angle (the angle the mapping gives it: sign * joint + offset):
  // 0 rad at tick 2048, +1, unless a joint calibration file (`airec calib joints`) is named, whose measured
  // zero and direction per servo are composed with the actuator's sign and offset here. Turns are resolved
  // at bring-up (core::resolve_turn).
  std::array<core::ServoAngleMap, core::kMaxActuators> servo_maps{};
  std::string joint_calibration_path;  // empty: none
  std::string joint_calibration_hash;
  // The file's self-test (`airec calib check`) passed for exactly these values. The bridge refuses to drive
  // a calibrated arm without it.
  bool self_test_passed = false;
};

struct ArmBridgeConfig {
  bool enabled = false;
  link::Arm arm = link::Arm::kLeft;
  LeaderValidatorConfig leader{};          // leader joint ranges (with a margin)
  core::JointMapConfig<double> mapping{};  // leader -> follower joints, gripper, actuators
  SafetyConfig safety{};                   // follower channels: joints 0..n-1, then the gripper
  std::array<double, core::kMaxJoints + 1> current_limit_A{};  // sent in follower CAN frames, per channel
  DynamixelFollowerConfig dynamixel{};
  // No newer FollowerState for this long: the follower is silent; engage is refused and a moving arm is
  // disengaged ([arm.*.safety] follower_state_timeout_ms; default and bounds in bridge_config.cpp).
  std::uint64_t follower_state_timeout_ns = 250'000'000;
  // SHC limits L per joint sent to this arm's leader in a LimitsUpdate when it first reports, after the
  // start's ShcCommand: a gravity calibration's [neutral] shc_limit_Nm (`airec bridge --calib`, not a TOML
  // key; docs/bridge.md). Empty: the leader keeps the limits it booted with.
  std::optional<link::LimitsUpdate> leader_limits;
};

struct RealtimeConfig {
  int fifo_priority = 80;   // SCHED_FIFO priority of the pipeline thread; 0: ordinary scheduling
  int cpu = -1;             // pin the pipeline thread to this CPU; -1: no pinning
  bool lock_memory = true;  // mlockall(MCL_CURRENT | MCL_FUTURE)
  // Spin on the channels instead of sleeping between frames: removes the wake-up latency (tens of us on a
  // loaded machine) at the price of one CPU at 100 %. For a core reserved for the bridge (isolcpus + cpu).
  bool busy_poll = false;
};

// What the bridge tells the leaders about SHC when each first reports (top-level key leader_shc): a
// ShcCommand turning it on or off, or nothing (the leaders keep what they boot with).
enum class LeaderShc : std::uint8_t { kLeave, kOn, kOff };
const char* to_string(LeaderShc s);

struct BridgeConfig {
  double period_s = 0.001;  // the pipeline's tick (the leader sends at this rate)
  CanBusConfig leader_bus{};
  FollowerKind follower = FollowerKind::kSim;  // safe default: nothing moves until a real output is chosen
  CanBusConfig follower_bus{.interface = "can1"};
  std::array<ArmBridgeConfig, 2> arms{};  // [0] left, [1] right
  RealtimeConfig realtime{};
  double stats_period_s = 1.0;
  bool engage_on_start = false;  // true: start the bumpless ramp as soon as the leader is valid
  LeaderShc leader_shc = LeaderShc::kLeave;
};

// A configuration file that cannot be used: which key (dotted path, e.g. "arm.left.joint[3].upper_rad"),
// why, and where ("bridge.toml:42", or "bridge.toml:3:7" for a TOML syntax error; empty if toml++ gave no
// position). what() reads "bridge.toml:42: arm.left.joint[3].upper_rad: why". `airec bridge` prints it and
// exits 2.
class BridgeConfigError : public std::runtime_error {
 public:
  BridgeConfigError(std::string key, const std::string& why, std::string location = {})
      : std::runtime_error(message(key, why, location)),
        key_(std::move(key)),
        why_(why),
        location_(std::move(location)) {}
  const std::string& key() const { return key_; }
  const std::string& why() const { return why_; }
  const std::string& location() const { return location_; }

 private:
  static std::string message(const std::string& key, const std::string& why, const std::string& location) {
    std::string m = location.empty() ? std::string() : location + ": ";
    if (!key.empty()) m += key + ": ";
    return m + why;
  }
  std::string key_;
  std::string why_;
  std::string location_;
};

// Every rule of the bridge configuration that the pipeline relies on and that spans fields or the wire:
// the period's range, each enabled arm's follower limits within the FollowerCommand's target range
// (link::kFollowerMaxPosition_rad), its current limits within [0, link::kFollowerMaxCurrent_A], and its
// engage speed at or below every channel's max velocity. Throws BridgeConfigError naming the key (dotted
// path, no location). The one owner of these rules: parse_bridge_config calls it on what it read (its own
// earlier, line-located reports use the same predicates, below), and BridgePipeline's constructor calls it
// on the config it is given, so that a hand-built config is held to the same rules.
void validate(const BridgeConfig& config);

// The rules' predicates, shared by validate() and the parser's located reports.
bool period_in_range(double period_s);
bool current_limit_in_range(double limit_A);
bool within_follower_wire_range(double position_rad);
// The first channel of the arm whose max velocity is below the engage speed; -1 if there is none.
int first_channel_slower_than_engage(const ArmBridgeConfig& arm);

// Parses TOML text (source_name for messages); throws BridgeConfigError. Unknown keys are errors.
// read_joint_calibrations = false: each arm's joint_calibration is taken as a path only (servo_maps stay the
// defaults): what `airec calib joints` needs before the file exists.
BridgeConfig parse_bridge_config(const std::string& toml_text, const std::string& source_name,
                                 bool read_joint_calibrations = true);
BridgeConfig load_bridge_config(const std::string& path, bool read_joint_calibrations = true);

}  // namespace airec::host::bridge
