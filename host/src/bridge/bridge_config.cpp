// The bridge's TOML configuration (docs/bridge.md, config/bridge.toml). Three passes: toml++ parses (syntax
// errors with file:line:column); every key is checked against the schema below (unknown keys, with a "did
// you mean"); then values are read, range-checked and cross-checked, each failure naming its key. Last, the
// filled configuration goes through the same configure() calls the pipeline makes, so that a file that
// loads is a file the bridge accepts.
#include "bridge/bridge_config.hpp"

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <numbers>
#include <sstream>

#include "airec/dxl/control_table.hpp"
#include "bridge/follower_registry.hpp"
#include "bridge/toml_section.hpp"
#include "calibration/joint_calibration.hpp"

namespace airec::host::bridge {

namespace {

using config_detail::KeySchema;
using config_detail::Section;
using config_detail::Shape;

// ---- Schema: every key each table may hold. Keep in step with docs/bridge.md and config/bridge.toml.
constexpr KeySchema kBusKeys[] = {
    {"backend"}, {"interface"}, {"fd"}, {"slcan_serial_baud"}, {"slcan_bitrate_kbit"},
};
constexpr KeySchema kFollowerKeys[] = {{"kind"}};
constexpr KeySchema kRealtimeKeys[] = {{"fifo_priority"}, {"cpu"}, {"lock_memory"}, {"busy_poll"}};
constexpr KeySchema kJointKeys[] = {
    {"name"},
    {"leader_lower_rad"},
    {"leader_upper_rad"},
    {"sign"},
    {"scale"},
    {"leader_offset_rad"},
    {"follower_offset_rad"},
    {"wrap"},
    {"lower_rad"},
    {"upper_rad"},
    {"max_velocity_rad_s"},
    {"max_acceleration_rad_s2"},
    {"current_limit_A"},
};
// The follower's gripper is prismatic (m) on the shipped arm, revolute (rad) on others: either family of
// keys, not both.
struct GripperUnitKeys {
  std::string_view follower_closed, follower_open, lower, upper, max_velocity, max_acceleration;
};
constexpr GripperUnitKeys kGripperMetreKeys{"follower_closed_m", "follower_open_m",  "lower_m",
                                            "upper_m",           "max_velocity_m_s", "max_acceleration_m_s2"};
constexpr GripperUnitKeys kGripperRadianKeys{"follower_closed_rad", "follower_open_rad",
                                             "lower_rad",           "upper_rad",
                                             "max_velocity_rad_s",  "max_acceleration_rad_s2"};
constexpr KeySchema kGripperKeys[] = {
    {"leader_has_trigger"},
    {"leader_closed_rad"},
    {"leader_open_rad"},
    {"leader_lower_rad"},
    {"leader_upper_rad"},
    {kGripperMetreKeys.follower_closed},
    {kGripperMetreKeys.follower_open},
    {kGripperMetreKeys.lower},
    {kGripperMetreKeys.upper},
    {kGripperMetreKeys.max_velocity},
    {kGripperMetreKeys.max_acceleration},
    {kGripperRadianKeys.follower_closed},
    {kGripperRadianKeys.follower_open},
    {kGripperRadianKeys.lower},
    {kGripperRadianKeys.upper},
    {kGripperRadianKeys.max_velocity},
    {kGripperRadianKeys.max_acceleration},
    {"current_limit_A"},
};
constexpr KeySchema kActuatorKeys[] = {{"name"},       {"joint"},        {"sign"},
                                       {"offset_rad"}, {"dynamixel_id"}, {"dynamixel_model"}};
constexpr KeySchema kSafetyKeys[] = {
    {"engage_speed_rad_s"}, {"engaged_tolerance_rad"}, {"stale_timeout_ms"}, {"follower_state_timeout_ms"}};
constexpr KeySchema kDynamixelKeys[] = {{"device"},           {"baud"},
                                        {"bus_watchdog_ms"},  {"position_p_gain"},
                                        {"position_i_gain"},  {"position_d_gain"},
                                        {"joint_calibration"}};
constexpr KeySchema kArmKeys[] = {
    {"enabled"},
    {"joint", Shape::kTableArray, kJointKeys},
    {"gripper", Shape::kTable, kGripperKeys},
    {"actuator", Shape::kTableArray, kActuatorKeys},
    {"safety", Shape::kTable, kSafetyKeys},
    {"dynamixel", Shape::kTable, kDynamixelKeys},
};
constexpr KeySchema kArmsKeys[] = {{"left", Shape::kTable, kArmKeys}, {"right", Shape::kTable, kArmKeys}};
constexpr KeySchema kTopKeys[] = {
    {"period_s"},
    {"engage_on_start"},
    {"leader_shc"},
    {"stats_period_s"},
    {"leader_bus", Shape::kTable, kBusKeys},
    {"follower", Shape::kTable, kFollowerKeys},
    {"follower_bus", Shape::kTable, kBusKeys},
    {"realtime", Shape::kTable, kRealtimeKeys},
    {"arm", Shape::kTable, kArmsKeys},
};

// ---- Limits chosen here (2026-03, with the numbers' reasons).
constexpr double kMaxPeriod_s = 0.1;  // below 10 Hz teleoperation is no longer usable; also bounds ramps
// 2026-12 (issue 9): the leader sends at 1 kHz; a tick under 0.5 ms only adds hold steps between its states
// (the hold starts 1.5 periods after a state) and, near 0, turns the pipeline into a busy loop.
constexpr double kMinPeriod_s = 0.0005;
// Follower state timeout (2026-12, issue 9). A follower reports: sim every period; a CAN follower every
// tick and at least at 10 Hz while disengaged (docs/protocol.md); the Dynamixel follower every 50 commands
// (DynamixelFollower's pose_read_every), which is every 75 periods when the leader is silent (hold steps
// at 1.5 periods). The timeout must cover two such intervals; the default is 250 ms or that, whichever is
// longer; above 10 s a dead follower controller would be driven blind for too long.
constexpr double kCanFollowerSlowestState_s = 0.1;
constexpr double kDynamixelStatePeriods = 75.0;
constexpr double kDefaultFollowerStateTimeout_ms = 250.0;
constexpr double kMaxFollowerStateTimeout_ms = 10'000.0;
// An actuator's mounting offset is at most half a turn from the servo's centre (any other mounting is the
// same one turn round); this also keeps offset + angle far inside the int32 tick range rad_to_ticks
// rounds to. The servo angle over the joint's range must stay within one turn around the centre
// ([-pi, pi] = ticks 0..4096): beyond it a servo back from a power cycle reads a turn off.
constexpr double kMaxActuatorOffset_rad = std::numbers::pi;
// The serial rates host/src/serial_port.cpp opens, all Dynamixel Baud Rate values (4.5 Mbit/s is a
// Dynamixel value the host's termios setup does not offer).
constexpr std::int64_t kDynamixelBauds[] = {9600, 57600, 115200, 1'000'000, 2'000'000, 3'000'000, 4'000'000};
constexpr std::int64_t kMaxDynamixelId = 252;      // 253 reserved, 254 broadcast (Protocol 2.0)
constexpr std::int64_t kBusWatchdogUnit_ms = 20;   // Bus Watchdog (addr 98) counts in 20 ms
constexpr std::int64_t kBusWatchdogMax_ms = 2540;  // 127 units
constexpr double kMaxStaleTimeout_ms = 1000.0;     // longer, and a dead leader drives the arm for seconds
constexpr std::int64_t kSlcanBitrates_kbit[] = {10, 20, 50, 100, 125, 250, 500, 800, 1000};  // S0..S8
constexpr std::int64_t kSerialBauds[] = {9600,    19200,   38400,   57600,   115200,  230400,
                                         460800,  500000,  576000,  921600,  1000000, 1152000,
                                         1500000, 2000000, 2500000, 3000000, 3500000, 4000000};
constexpr std::size_t kMaxInterfaceNameChars = 15;  // IFNAMSIZ - 1

std::string num(double v) {
  char buffer[32];
  std::snprintf(buffer, sizeof buffer, "%g", v);
  return buffer;
}

std::string period_why(double period_s) {
  return num(period_s) + " is outside [" + num(kMinPeriod_s) + ", " + num(kMaxPeriod_s) + "] s";
}

std::string current_limit_why(double limit_A) {
  return "must be >= 0 and <= " + num(link::kFollowerMaxCurrent_A) + " A (the follower wire's range), is " +
         num(limit_A);
}

std::string arm_key(std::size_t i) {
  return i == 0 ? "arm.left" : "arm.right";
}

template <typename T, std::size_t N>
std::string list(const T (&values)[N]) {
  std::string out;
  for (const auto v : values) out += (out.empty() ? "" : ", ") + std::to_string(v);
  return out;
}

template <typename T, std::size_t N>
bool one_of(const T (&values)[N], T v) {
  return std::find(std::begin(values), std::end(values), v) != std::end(values);
}

std::int64_t integer_in(const Section& s, std::string_view key, std::int64_t fallback, std::int64_t lo,
                        std::int64_t hi) {
  const std::int64_t v = s.integer(key, fallback);
  if (v < lo || v > hi)
    s.fail(key, std::to_string(v) + " is outside " + std::to_string(lo) + ".." + std::to_string(hi));
  return v;
}

double positive(const Section& s, std::string_view key, double v) {
  if (!(v > 0.0)) s.fail(key, "must be positive, is " + num(v));
  return v;
}

double sign_of(const Section& s, std::string_view key) {
  const double v = s.number(key, 1.0);
  if (v != 1.0 && v != -1.0) s.fail(key, "must be 1 or -1, is " + num(v));
  return v;
}

// ---- Buses, follower kind, real time.

CanBusConfig read_bus(const Section& s, CanBusConfig bus) {
  const std::string backend = s.text("backend", "socketcan");
  if (backend == "socketcan")
    bus.backend = CanBackend::kSocketCan;
  else if (backend == "slcan")
    bus.backend = CanBackend::kSlcan;
  else
    s.fail("backend", "\"" + backend + "\" is not a CAN backend; use \"socketcan\" or \"slcan\"");
  bus.interface = s.text("interface", bus.interface);
  if (bus.interface.empty()) s.fail("interface", "must not be empty");
  if (bus.backend == CanBackend::kSocketCan) {
    if (bus.interface.size() > kMaxInterfaceNameChars ||
        bus.interface.find_first_of("/ \t") != std::string::npos)
      s.fail("interface", "\"" + bus.interface +
                              "\" is not a network interface name (up to 15 characters, no '/' or space; "
                              "an slcan adapter's serial device needs backend = \"slcan\")");
  } else if (bus.interface.front() != '/') {
    s.fail("interface", "an slcan adapter is a serial device path such as /dev/airec-slcan0, not \"" +
                            bus.interface + "\"");
  }
  bus.fd = s.boolean("fd", bus.fd);
  // slcan with fd = true speaks the CANable 2.0 dialect (d/D/b/B frames, the data rate set with Y): what an
  // slcan leader bus needs, the leader's state being one CAN FD frame. Tested against an emulated adapter
  // (tests/bridge/fake_slcan_leaders.cpp), not yet on a real CANable 2.0.
  if (const auto baud = s.integer("slcan_serial_baud")) {
    if (!one_of(kSerialBauds, *baud))
      s.fail("slcan_serial_baud",
             std::to_string(*baud) + " is not a serial rate the host opens (" + list(kSerialBauds) + ")");
    bus.slcan_serial_baud = static_cast<int>(*baud);
  }
  if (const auto kbit = s.integer("slcan_bitrate_kbit")) {
    if (!one_of(kSlcanBitrates_kbit, *kbit))
      s.fail("slcan_bitrate_kbit",
             std::to_string(*kbit) + " is not an slcan bit rate (" + list(kSlcanBitrates_kbit) + ")");
    bus.slcan_bitrate_kbit = static_cast<int>(*kbit);
  }
  return bus;
}

FollowerKind read_follower_kind(const Section& s) {
  const std::string kind = s.text("kind", "sim");
  if (const FollowerBackend* b = find_follower_backend(kind)) return b->id;
  s.fail("kind", "\"" + kind + "\" is not a follower kind; use " + follower_kinds_list());
}

LeaderShc read_leader_shc(const Section& s) {
  const std::string v = s.text("leader_shc", "leave");
  for (const LeaderShc k : {LeaderShc::kLeave, LeaderShc::kOn, LeaderShc::kOff})
    if (v == to_string(k)) return k;
  s.fail("leader_shc", "\"" + v + "\" is not an SHC setting; use \"on\", \"off\" or \"leave\"");
}

RealtimeConfig read_realtime(const Section& s) {
  RealtimeConfig rt;
  rt.fifo_priority = static_cast<int>(integer_in(s, "fifo_priority", rt.fifo_priority, 0, 99));
  rt.cpu = static_cast<int>(integer_in(s, "cpu", rt.cpu, -1, 1023));  // CPU_SETSIZE
  rt.lock_memory = s.boolean("lock_memory", rt.lock_memory);
  rt.busy_poll = s.boolean("busy_poll", rt.busy_poll);
  return rt;
}

// ---- One arm.

struct ArmContext {
  FollowerKind follower;
  double period_s;
  std::string source_name;  // the configuration file: a relative joint_calibration is beside it
  bool read_joint_calibrations = true;
};

void read_joint(const Section& s, int j, ArmBridgeConfig& arm) {
  const auto k = static_cast<std::size_t>(j);
  (void)s.text("name");  // documentation only, but it must be a string
  auto& leader_lower = arm.leader.lower_rad[k];
  auto& leader_upper = arm.leader.upper_rad[k];
  leader_lower = s.required_number("leader_lower_rad");
  leader_upper = s.required_number("leader_upper_rad");
  if (!(leader_lower < leader_upper))
    s.fail("leader_upper_rad", "must be above leader_lower_rad (" + num(leader_lower) + ")");

  auto& map = arm.mapping.joints[k];
  map.sign = sign_of(s, "sign");
  map.scale = positive(s, "scale", s.number("scale", 1.0));
  map.leader_offset_rad = s.number("leader_offset_rad", 0.0);
  map.follower_offset_rad = s.number("follower_offset_rad", 0.0);
  map.wrap = s.boolean("wrap", true);
  // wrap folds the reading into (-pi, pi] around the offset: a leader range reaching further than pi from
  // the offset would map its far end onto the other side of the follower's range.
  if (map.wrap && (leader_upper - map.leader_offset_rad > std::numbers::pi ||
                   map.leader_offset_rad - leader_lower > std::numbers::pi))
    s.fail(s.has("leader_offset_rad") ? "leader_offset_rad" : "wrap",
           "with wrap = true the leader range [" + num(leader_lower) + ", " + num(leader_upper) +
               "] must lie within +-pi of leader_offset_rad (" + num(map.leader_offset_rad) +
               "); centre the offset in the range or set wrap = false");

  auto& limits = arm.safety.joints[k];
  limits.lower_rad = s.required_number("lower_rad");
  limits.upper_rad = s.required_number("upper_rad");
  if (!(limits.lower_rad < limits.upper_rad))
    s.fail("upper_rad", "must be above lower_rad (" + num(limits.lower_rad) + ")");
  map.follower_lower_rad = limits.lower_rad;  // the mapping clamps to the same limits the safety stage keeps
  map.follower_upper_rad = limits.upper_rad;
  limits.max_velocity_rad_s =
      positive(s, "max_velocity_rad_s", s.number("max_velocity_rad_s", limits.max_velocity_rad_s));
  limits.max_acceleration_rad_s2 = positive(
      s, "max_acceleration_rad_s2", s.number("max_acceleration_rad_s2", limits.max_acceleration_rad_s2));
  arm.current_limit_A[k] = s.required_number("current_limit_A");
  if (!current_limit_in_range(arm.current_limit_A[k]))
    s.fail("current_limit_A", current_limit_why(arm.current_limit_A[k]));
}

// The gripper's follower-side keys carry the gripper's own unit; returns the family in use.
const GripperUnitKeys& gripper_units(const Section& s) {
  const auto uses = [&s](const GripperUnitKeys& u) -> std::string_view {
    for (const auto key :
         {u.follower_closed, u.follower_open, u.lower, u.upper, u.max_velocity, u.max_acceleration})
      if (s.has(key)) return key;
    return {};
  };
  const auto metre = uses(kGripperMetreKeys);
  const auto radian = uses(kGripperRadianKeys);
  if (!metre.empty() && !radian.empty())
    s.fail(radian, "mixes units with " + std::string(metre) +
                       "; a gripper's follower side is in metres (_m keys) or radians (_rad keys), not both");
  if (metre.empty() && radian.empty())
    s.fail(kGripperMetreKeys.follower_closed,
           "required key is missing (or follower_closed_rad etc. for a revolute gripper)");
  return metre.empty() ? kGripperRadianKeys : kGripperMetreKeys;
}

void read_gripper(const Section& s, ArmBridgeConfig& arm) {
  const int n = arm.mapping.joint_count;
  const auto channel = static_cast<std::size_t>(n);  // the follower's gripper channel comes after its joints
  auto& g = arm.mapping.gripper;
  constexpr auto kTrigger = static_cast<std::size_t>(link::kLinkJoints - 1);  // the link's gripper slot
  // D4: a leader with a trigger servo sends its position in the gripper slot, checked against the range
  // below; one without sends NaN there, and the follower's gripper then holds its own pose (docs/bridge.md).
  arm.leader.has_trigger = s.boolean("leader_has_trigger", true);
  if (!arm.leader.has_trigger) {
    for (const auto key : {"leader_closed_rad", "leader_open_rad", "leader_lower_rad", "leader_upper_rad"})
      if (s.has(key))
        s.fail(key, "leader_has_trigger = false: there is no trigger to map or check; remove this key");
    g.leader_closed = 0.0;  // unused (the gripper holds), but the map needs a valid range
    g.leader_open = 1.0;
    arm.leader.lower_rad[kTrigger] = 0.0;
    arm.leader.upper_rad[kTrigger] = 1.0;
  } else {
    g.leader_closed = s.required_number("leader_closed_rad");
    g.leader_open = s.required_number("leader_open_rad");
    if (g.leader_closed == g.leader_open) s.fail("leader_open_rad", "must differ from leader_closed_rad");
    arm.leader.lower_rad[kTrigger] = s.number("leader_lower_rad", std::min(g.leader_closed, g.leader_open));
    arm.leader.upper_rad[kTrigger] = s.number("leader_upper_rad", std::max(g.leader_closed, g.leader_open));
    if (!(arm.leader.lower_rad[kTrigger] < arm.leader.upper_rad[kTrigger]))
      s.fail("leader_upper_rad",
             "must be above leader_lower_rad (" + num(arm.leader.lower_rad[kTrigger]) + ")");
  }

  const auto& u = gripper_units(s);
  g.follower_closed = s.required_number(u.follower_closed);
  g.follower_open = s.required_number(u.follower_open);
  if (g.follower_closed == g.follower_open)
    s.fail(u.follower_open, "must differ from " + std::string(u.follower_closed));
  auto& limits = arm.safety.joints[channel];
  limits.lower_rad = s.number(u.lower, std::min(g.follower_closed, g.follower_open));
  limits.upper_rad = s.number(u.upper, std::max(g.follower_closed, g.follower_open));
  if (!(limits.lower_rad < limits.upper_rad))
    s.fail(u.upper, "must be above " + std::string(u.lower) + " (" + num(limits.lower_rad) + ")");
  for (const auto key : {u.follower_closed, u.follower_open}) {
    const double v = *s.number(key);
    if (v < limits.lower_rad || v > limits.upper_rad)
      s.fail(key, num(v) + " is outside the gripper's limits [" + num(limits.lower_rad) + ", " +
                      num(limits.upper_rad) + "]: the safety stage would never let it get there");
  }
  limits.max_velocity_rad_s = positive(s, u.max_velocity, s.required_number(u.max_velocity));
  limits.max_acceleration_rad_s2 = positive(s, u.max_acceleration, s.required_number(u.max_acceleration));
  arm.current_limit_A[channel] = s.required_number("current_limit_A");
  if (!current_limit_in_range(arm.current_limit_A[channel]))
    s.fail("current_limit_A", current_limit_why(arm.current_limit_A[channel]));
}

void read_actuators(const Section& arm_section, const ArmContext& ctx, ArmBridgeConfig& arm) {
  const auto actuators = arm_section.table_array("actuator");
  const int n = arm.mapping.joint_count;
  if (actuators.size() > static_cast<std::size_t>(core::kMaxActuators))
    arm_section.fail("actuator", std::to_string(actuators.size()) + " actuators; at most " +
                                     std::to_string(core::kMaxActuators));
  // With an ID on some actuators but not others, a later switch to kind = "dynamixel" would fail: all or
  // none.
  std::size_t with_id = 0;
  for (const auto& s : actuators) with_id += s.has("dynamixel_id") ? 1 : 0;
  if (with_id != 0 && with_id != actuators.size())
    for (const auto& s : actuators)
      if (!s.has("dynamixel_id")) s.fail_missing("dynamixel_id");
  std::array<int, core::kMaxJoints + 1> drivers{};  // actuators per joint, the gripper last
  for (std::size_t a = 0; a < actuators.size(); ++a) {
    const Section& s = actuators[a];
    arm.dynamixel.names[a] = s.text("name", "actuator" + std::to_string(a));
    if (const auto model = s.text("dynamixel_model")) {
      if (*model == "XM430-W350")
        arm.dynamixel.models[a] = dxl::xm::kModelXm430W350;
      else if (*model == "XM540-W150")
        arm.dynamixel.models[a] = dxl::xm::kModelXm540W150;
      else
        s.fail("dynamixel_model", "\"" + *model + "\": \"XM430-W350\" or \"XM540-W150\"");
    }
    auto& entry = arm.mapping.actuators[a];
    const toml::node* joint = s.node("joint");
    if (joint == nullptr) s.fail_missing("joint");
    if (const auto* name = joint->as_string()) {
      if (name->get() != "gripper")
        s.fail("joint",
               "\"" + name->get() + "\": a joint index 0.." + std::to_string(n - 1) + " or \"gripper\"");
      entry.joint = core::kGripperJoint;
      ++drivers[static_cast<std::size_t>(n)];
    } else if (const auto* index = joint->as_integer()) {
      if (index->get() < 0 || index->get() >= n)
        s.fail("joint", std::to_string(index->get()) + ": the arm has joints 0.." + std::to_string(n - 1) +
                            " (its [[joint]] tables, in order) and \"gripper\"");
      entry.joint = static_cast<int>(index->get());
      ++drivers[static_cast<std::size_t>(entry.joint)];
    } else {
      s.fail("joint",
             std::string("expected a joint index or \"gripper\", found ") + config_detail::type_name(*joint));
    }
    entry.sign = sign_of(s, "sign");
    entry.offset_rad = s.number("offset_rad", 0.0);
    if (std::fabs(entry.offset_rad) > kMaxActuatorOffset_rad)
      s.fail("offset_rad", num(entry.offset_rad) +
                               " is more than half a turn (pi) from the servo's centre; the same mounting is "
                               "one turn round, within [-pi, pi]");
    {
      // The servo angle sign * q + offset over the channel's limits must stay within one turn.
      const int channel = entry.joint == core::kGripperJoint ? n : entry.joint;
      const auto& l = arm.safety.joints[static_cast<std::size_t>(channel)];
      const double lo = entry.sign * l.lower_rad + entry.offset_rad;
      const double hi = entry.sign * l.upper_rad + entry.offset_rad;
      if (std::min(lo, hi) < -std::numbers::pi || std::max(lo, hi) > std::numbers::pi)
        s.fail("offset_rad",
               "the servo angle sign * q + offset_rad spans [" + num(std::min(lo, hi)) + ", " +
                   num(std::max(lo, hi)) + "] rad over " +
                   (channel == n ? std::string("the gripper's") : "joint " + std::to_string(channel) + "'s") +
                   " limits: more than one turn around the servo's centre ([-pi, pi])");
      // Tandem partners (two servos on one joint) are mounted at most half a turn apart: seen from the
      // joint (sign * angle), the two servos differ by sign_a * offset_a - sign_b * offset_b whatever q.
      for (std::size_t b2 = 0; b2 < a; ++b2) {
        const auto& partner = arm.mapping.actuators[b2];
        if (partner.joint != entry.joint) continue;
        const double apart = entry.sign * entry.offset_rad - partner.sign * partner.offset_rad;
        if (std::fabs(apart) > std::numbers::pi)
          s.fail("offset_rad",
                 "tandem partner of actuator[" + std::to_string(b2) + "] on " +
                     (channel == n ? std::string("the gripper") : "joint " + std::to_string(channel)) +
                     " but " + num(std::fabs(apart)) +
                     " rad apart (sign * offset_rad): more than half a turn");
      }
    }
    const auto id = s.integer("dynamixel_id");
    if (id) {
      if (*id < 0 || *id > kMaxDynamixelId)
        s.fail("dynamixel_id",
               std::to_string(*id) + " is outside 0..252 (253 is reserved, 254 is broadcast)");
      for (std::size_t b = 0; b < a; ++b)
        if (arm.dynamixel.ids[b] == *id)
          s.fail("dynamixel_id",
                 std::to_string(*id) + " is already actuator[" + std::to_string(b) + "]'s ID");
      arm.dynamixel.ids[a] = static_cast<std::uint8_t>(*id);
    } else if (ctx.follower == FollowerKind::kDynamixel) {
      s.fail_missing("dynamixel_id");
    }
  }
  arm.mapping.actuator_count = static_cast<int>(actuators.size());
  arm.dynamixel.ids_given = !actuators.empty() && with_id == actuators.size();
  arm.dynamixel.actuator_count = arm.mapping.actuator_count;
  if (ctx.follower == FollowerKind::kDynamixel && actuators.empty())
    arm_section.fail("actuator", "a Dynamixel follower needs one [[" + arm_section.key_path("actuator") +
                                     "]] table per servo");
  if (actuators.empty()) return;
  // A listed set of actuators that leaves a joint undriven is a missing table, not a design.
  for (int j = 0; j <= n; ++j)
    if (drivers[static_cast<std::size_t>(j)] == 0)
      arm_section.fail("actuator", "no actuator drives " +
                                       (j == n ? std::string("the gripper") : "joint " + std::to_string(j)));
}

void read_safety(const Section& s, const ArmContext& ctx, ArmBridgeConfig& arm) {
  auto& c = arm.safety;
  c.period_s = ctx.period_s;
  c.engage_speed_rad_s =
      positive(s, "engage_speed_rad_s", s.number("engage_speed_rad_s", c.engage_speed_rad_s));
  c.engaged_tolerance_rad =
      positive(s, "engaged_tolerance_rad", s.number("engaged_tolerance_rad", c.engaged_tolerance_rad));
  if (c.engaged_tolerance_rad > kMaxEngagedTolerance_rad)
    s.fail("engaged_tolerance_rad", num(c.engaged_tolerance_rad) + " is above " +
                                        num(kMaxEngagedTolerance_rad) +
                                        " rad: the rest of the way would be closed at full speed, skipping "
                                        "the bumpless ramp");
  const double stale_ms = s.number("stale_timeout_ms", static_cast<double>(c.stale_timeout_ns) * 1e-6);
  positive(s, "stale_timeout_ms", stale_ms);
  if (stale_ms < 2e3 * ctx.period_s)
    s.fail("stale_timeout_ms", num(stale_ms) + " ms is under two periods (" + num(2e3 * ctx.period_s) +
                                   " ms): one late frame would already hold the arm");
  if (stale_ms > kMaxStaleTimeout_ms)
    s.fail("stale_timeout_ms", num(stale_ms) + " ms is above " + num(kMaxStaleTimeout_ms) +
                                   " ms: the arm would follow a dead leader's last target that long");
  c.stale_timeout_ns = static_cast<std::uint64_t>(std::llround(stale_ms * 1e6));

  const double slowest_state_s =
      ctx.follower == FollowerKind::kDynamixel ? kDynamixelStatePeriods * ctx.period_s
      : ctx.follower == FollowerKind::kCan     ? std::max(ctx.period_s, kCanFollowerSlowestState_s)
                                               : ctx.period_s;
  const double min_follower_ms = 2e3 * slowest_state_s;
  const double follower_ms =
      s.number("follower_state_timeout_ms", std::max(kDefaultFollowerStateTimeout_ms, min_follower_ms));
  positive(s, "follower_state_timeout_ms", follower_ms);
  const char* kind = ctx.follower == FollowerKind::kDynamixel ? "a Dynamixel follower reports every 50 "
                                                                "commands, 75 periods with the leader silent"
                     : ctx.follower == FollowerKind::kCan
                         ? "a CAN follower may report at 10 Hz while disengaged"
                         : "the simulated follower reports every period";
  if (follower_ms < min_follower_ms)
    s.fail("follower_state_timeout_ms",
           num(follower_ms) + " ms is under two of the follower's report intervals (" + num(min_follower_ms) +
               " ms; " + kind + "): a healthy follower would be taken for silent");
  if (follower_ms > kMaxFollowerStateTimeout_ms)
    s.fail("follower_state_timeout_ms",
           num(follower_ms) + " ms is above " + num(kMaxFollowerStateTimeout_ms) +
               " ms: a dead follower controller would be driven blind that long" +
               (min_follower_ms > kMaxFollowerStateTimeout_ms
                    ? std::string(" (and ") + kind + ": shorten period_s)"
                    : std::string()));
  arm.follower_state_timeout_ns = static_cast<std::uint64_t>(std::llround(follower_ms * 1e6));
}

void check_engage_speed(const Section& arm_section, const Section& gripper_section, const Section& safety,
                        const ArmBridgeConfig& arm) {
  const double speed = arm.safety.engage_speed_rad_s;
  // The rule is validate()'s (first_channel_slower_than_engage); this report names the gripper's key in the
  // unit the file uses, with its line.
  const int j = first_channel_slower_than_engage(arm);
  if (j >= 0) {
    const double max = arm.safety.joints[static_cast<std::size_t>(j)].max_velocity_rad_s;
    const bool gripper = j == arm.mapping.joint_count;
    const std::string which =
        gripper ? gripper_section.key_path(gripper_units(gripper_section).max_velocity)
                : arm_section.key_path("joint") + "[" + std::to_string(j) + "].max_velocity_rad_s";
    safety.fail("engage_speed_rad_s", num(speed) + " is above " + which + " (" + num(max) +
                                          "); the bumpless ramp must be slower than " + "every channel" +
                                          (gripper ? ", the gripper's too (in its own unit)" : ""));
  }
}

// The arm's joint calibration file: each actuator's map is the servo's measured one (joint angle <-> ticks)
// composed with the actuator's sign and offset (actuator angle = sign * joint + offset), so the pipeline and
// DynamixelFollower keep working in actuator angles.
void read_joint_calibration(const Section& s, const ArmContext& ctx, const std::string& path,
                            ArmBridgeConfig& arm) {
  auto& d = arm.dynamixel;
  std::string resolved = path;
  if (!path.empty() && path.front() != '/') {
    const std::size_t slash = ctx.source_name.rfind('/');
    if (slash != std::string::npos) resolved = ctx.source_name.substr(0, slash + 1) + path;
  }
  d.joint_calibration_path = resolved;
  if (!ctx.read_joint_calibrations) return;
  JointCalibration calibration;
  try {
    calibration = load_joint_calibration(resolved);
  } catch (const std::exception& e) {
    s.fail("joint_calibration", e.what());
  }
  const std::string side = arm.arm == link::Arm::kLeft ? "left" : "right";
  if (calibration.side != "follower" || calibration.arm != side)
    s.fail("joint_calibration", resolved + " is the " + calibration.side + " " + calibration.arm +
                                    " arm's calibration, not this follower arm's (" + side + ")");
  if (d.actuator_count != arm.mapping.actuator_count || d.actuator_count == 0)
    s.fail("joint_calibration", "needs every actuator's dynamixel_id (the file is per servo ID)");
  for (int a = 0; a < d.actuator_count; ++a) {
    const auto k = static_cast<std::size_t>(a);
    const ServoCalibration* servo = calibration.find_id(d.ids[k]);
    const auto& act = arm.mapping.actuators[k];
    const int joint = act.joint == core::kGripperJoint ? kCalibrationGripper : act.joint;
    if (servo == nullptr || servo->joint != joint)
      s.fail("joint_calibration",
             resolved + " has no servo with ID " + std::to_string(d.ids[k]) + " on " +
                 (joint < 0 ? std::string("the gripper") : "joint " + std::to_string(joint)) +
                 ": calibrate this arm again (`airec calib joints`)");
    const double sign = act.sign < 0 ? -1.0 : 1.0;
    core::ServoAngleMap m = servo->map;
    m.direction = static_cast<std::int8_t>(servo->map.direction * static_cast<int>(sign));
    m.zero_ticks = servo->map.zero_ticks -
                   static_cast<std::int32_t>(std::lround(static_cast<double>(servo->map.direction) * sign *
                                                         act.offset_rad * 4096.0 / (2.0 * std::numbers::pi)));
    d.servo_maps[k] = m;
  }
  d.joint_calibration_path = resolved;
  d.joint_calibration_hash = calibration.content_hash();
  d.self_test_passed = calibration.self_test && calibration.self_test->passed &&
                       calibration.self_test->calibration_hash == d.joint_calibration_hash;
}

void read_dynamixel(const Section& s, const ArmContext& ctx, ArmBridgeConfig& arm) {
  auto& d = arm.dynamixel;
  d.device = s.text("device", d.device);
  if (d.device.empty() || d.device.front() != '/')
    s.fail("device", "\"" + d.device + "\" is not a serial device path (e.g. /dev/airec-dxl-<serial>)");
  const std::int64_t baud = s.integer("baud", d.baud);
  if (!one_of(kDynamixelBauds, baud))
    s.fail("baud",
           std::to_string(baud) + " is not a Dynamixel rate the host opens (" + list(kDynamixelBauds) + ")");
  d.baud = static_cast<int>(baud);
  const std::int64_t watchdog = s.integer("bus_watchdog_ms", d.bus_watchdog_ms);
  if (watchdog < kBusWatchdogUnit_ms || watchdog > kBusWatchdogMax_ms || watchdog % kBusWatchdogUnit_ms != 0)
    s.fail("bus_watchdog_ms",
           std::to_string(watchdog) +
               " is not a multiple of 20 in 20..2540 (the servo's Bus Watchdog counts in 20 ms)");
  if (static_cast<double>(watchdog) < 2e3 * ctx.period_s)
    s.fail("bus_watchdog_ms", std::to_string(watchdog) + " ms is under two periods (" +
                                  num(2e3 * ctx.period_s) + " ms): the servos would stop between ticks");
  d.bus_watchdog_ms = static_cast<int>(watchdog);
  for (auto [key, gain] :
       {std::pair{"position_p_gain", &d.position_p_gain}, std::pair{"position_i_gain", &d.position_i_gain},
        std::pair{"position_d_gain", &d.position_d_gain}}) {
    const std::int64_t g = s.integer(key, *gain);
    if (g != -1 && (g < 0 || g > 16383))
      s.fail(key, std::to_string(g) + " is not a gain register value 0..16383 (or -1: the servo's default)");
    *gain = static_cast<int>(g);
  }
  if (const auto path = s.text("joint_calibration")) read_joint_calibration(s, ctx, *path, arm);
}

// The runtime's own checks, run on what was filled. The checks above are meant to catch everything first,
// with a better message; if one of these still refuses, it is named at the arm.
void check_as_runtime(const Section& arm_section, const ArmBridgeConfig& arm) {
  core::JointMap<double> map;
  const core::Status status = map.configure(arm.mapping);
  if (status != core::Status::kOk)
    arm_section.fail("joint",
                     std::string("the joint map refuses this arm (") + core::to_string(status) + ")");
  SafetyFilter filter;
  if (!filter.configure(arm.safety))
    arm_section.fail("safety", "the safety filter refuses this arm's limits");
}

ArmBridgeConfig read_arm(const Section& s, link::Arm side, const ArmContext& ctx) {
  ArmBridgeConfig arm;
  arm.arm = side;
  arm.enabled = s.boolean("enabled", false);
  const auto joints = s.table_array("joint");
  // A disabled arm left as a stub (enabled = false, nothing else) is not checked; one with joints is, so that
  // switching it on later does not reveal old mistakes.
  if (!arm.enabled && joints.empty()) return arm;
  if (joints.empty())
    s.fail("joint", "an enabled arm needs one [[" + s.key_path("joint") + "]] table per joint");
  if (joints.size() > static_cast<std::size_t>(core::kMaxJoints))
    s.fail("joint",
           std::to_string(joints.size()) + " joints; the leader has " + std::to_string(core::kMaxJoints));
  const int n = static_cast<int>(joints.size());
  arm.mapping.joint_count = n;
  arm.leader.joint_count = n;
  arm.safety.joint_count = n + 1;
  for (int j = 0; j < n; ++j) read_joint(joints[static_cast<std::size_t>(j)], j, arm);
  const Section gripper = s.table("gripper");
  if (!gripper.present())
    s.fail("gripper", "missing; every arm has a gripper channel ([" + gripper.path() + "])");
  read_gripper(gripper, arm);
  read_actuators(s, ctx, arm);
  const Section safety = s.table("safety");
  read_safety(safety, ctx, arm);
  check_engage_speed(s, gripper, safety, arm);
  read_dynamixel(s.table("dynamixel"), ctx, arm);
  check_as_runtime(s, arm);
  return arm;
}

}  // namespace

const char* to_string(LeaderShc s) {
  switch (s) {
    case LeaderShc::kLeave:
      return "leave";
    case LeaderShc::kOn:
      return "on";
    case LeaderShc::kOff:
      return "off";
  }
  return "leave";
}

bool period_in_range(double period_s) {
  return period_s >= kMinPeriod_s && period_s <= kMaxPeriod_s;
}

bool current_limit_in_range(double limit_A) {
  return limit_A >= 0.0 && limit_A <= link::kFollowerMaxCurrent_A;
}

bool within_follower_wire_range(double position_rad) {
  return std::fabs(position_rad) <= link::kFollowerMaxPosition_rad;
}

int first_channel_slower_than_engage(const ArmBridgeConfig& arm) {
  return first_channel_slower_than_engage(arm.safety);  // the rule is the safety stage's (safety_filter.hpp)
}

void validate(const BridgeConfig& config) {
  if (!period_in_range(config.period_s)) throw BridgeConfigError("period_s", period_why(config.period_s));
  for (std::size_t i = 0; i < config.arms.size(); ++i) {
    const ArmBridgeConfig& arm = config.arms[i];
    if (!arm.enabled) continue;
    // Channels 0..n-1 are the joints, n the gripper (named as in the file).
    const auto channel_key = [&](int j) {
      return j == arm.mapping.joint_count ? arm_key(i) + ".gripper"
                                          : arm_key(i) + ".joint[" + std::to_string(j) + "]";
    };
    // (A hand-built config with more channels than the follower wire carries is refused by the pipeline's
    // channel count check.)
    const int channels = std::clamp(arm.safety.joint_count, 0, static_cast<int>(arm.current_limit_A.size()));
    for (int j = 0; j < channels; ++j) {
      const JointSafetyLimits& l = arm.safety.joints[static_cast<std::size_t>(j)];
      if (!within_follower_wire_range(l.lower_rad) || !within_follower_wire_range(l.upper_rad))
        throw BridgeConfigError(channel_key(j), "follower limits [" + num(l.lower_rad) + ", " +
                                                    num(l.upper_rad) + "] beyond the wire's +-" +
                                                    num(link::kFollowerMaxPosition_rad) + " rad");
      const double amps = arm.current_limit_A[static_cast<std::size_t>(j)];
      if (!current_limit_in_range(amps))
        throw BridgeConfigError(channel_key(j) + ".current_limit_A", current_limit_why(amps));
    }
    const int slower = first_channel_slower_than_engage(arm);
    if (slower >= 0)
      throw BridgeConfigError(
          arm_key(i) + ".safety.engage_speed_rad_s",
          num(arm.safety.engage_speed_rad_s) + " is above " + channel_key(slower) + "'s max velocity (" +
              num(arm.safety.joints[static_cast<std::size_t>(slower)].max_velocity_rad_s) +
              "); the bumpless ramp must be slower than every channel");
    if (arm.leader_limits)
      for (std::size_t j = 0; j < arm.leader_limits->limit_Nm.size(); ++j) {
        const float l = arm.leader_limits->limit_Nm[j];
        if (!(l >= 0.0f && l <= link::kMaxLimit_Nm))
          throw BridgeConfigError(arm_key(i) + ".leader_limits[" + std::to_string(j) + "]",
                                  "SHC limit " + num(static_cast<double>(l)) +
                                      " N.m beyond the LimitsUpdate's 0.." +
                                      num(static_cast<double>(link::kMaxLimit_Nm)) + " N.m");
      }
  }
}

BridgeConfig parse_bridge_config(const std::string& toml_text, const std::string& source_name,
                                 bool read_joint_calibrations) {
  toml::table root;
  try {
    root = toml::parse(toml_text, source_name);
  } catch (const toml::parse_error& e) {
    const auto& where = e.source().begin;
    std::string location = source_name;
    if (where.line != 0) location += ":" + std::to_string(where.line) + ":" + std::to_string(where.column);
    throw BridgeConfigError("", "TOML syntax error: " + std::string(e.description()), location);
  }
  config_detail::check_keys(root, kTopKeys, "", source_name);
  const Section top(&root, "", source_name);

  BridgeConfig c;
  c.period_s = top.number("period_s", c.period_s);
  // Checked here too, before the checks that depend on the period (stale timeout, watchdog), with its line.
  if (!period_in_range(c.period_s)) top.fail("period_s", period_why(c.period_s));
  c.engage_on_start = top.boolean("engage_on_start", c.engage_on_start);
  c.leader_shc = read_leader_shc(top);
  c.stats_period_s = top.number("stats_period_s", c.stats_period_s);
  if (!(c.stats_period_s >= c.period_s && c.stats_period_s <= 3600.0))
    top.fail("stats_period_s", num(c.stats_period_s) + " is outside [period_s, 3600] s");
  const Section leader_bus = top.table("leader_bus");
  c.leader_bus = read_bus(leader_bus, c.leader_bus);
  // The leader's state is one CAN FD frame per arm and tick; the classic-CAN fallback (ClassicState A/B/C,
  // docs/protocol.md) is not decoded by the bridge (issue 9: removed rather than wired).
  if (!c.leader_bus.fd)
    leader_bus.fail(leader_bus.has("fd") ? "fd" : "backend",
                    "the leader bus must be CAN FD: the bridge does not decode the classic-CAN fallback "
                    "(configure the leader for CAN FD, and the adapter too: fd = true)");
  c.follower = read_follower_kind(top.table("follower"));
  const Section follower_bus = top.table("follower_bus");
  c.follower_bus = read_bus(follower_bus, c.follower_bus);
  if (c.follower == FollowerKind::kCan && c.follower_bus.interface == c.leader_bus.interface)
    follower_bus.fail("interface",
                      "\"" + c.follower_bus.interface +
                          "\" is the leader bus too; the follower has its own bus (docs/protocol.md)");
  c.realtime = read_realtime(top.table("realtime"));

  const Section arms = top.table("arm");
  const ArmContext ctx{c.follower, c.period_s, source_name, read_joint_calibrations};
  c.arms[0] = read_arm(arms.table("left"), link::Arm::kLeft, ctx);
  c.arms[1] = read_arm(arms.table("right"), link::Arm::kRight, ctx);
  if (!c.arms[0].enabled && !c.arms[1].enabled)
    top.fail("arm", "no arm is enabled; set arm.left.enabled = true and/or arm.right.enabled = true");
  if (c.follower == FollowerKind::kDynamixel && c.arms[0].enabled && c.arms[1].enabled &&
      c.arms[0].dynamixel.device == c.arms[1].dynamixel.device)
    arms.table("right")
        .table("dynamixel")
        .fail("device",
              "\"" + c.arms[1].dynamixel.device + "\" is the left arm's bus too; each arm has its own");
  // Every rule the pipeline relies on, whichever the parser already reported (the file as location: the
  // rules span fields, and the wire ranges of the limits are only checked here).
  try {
    validate(c);
  } catch (const BridgeConfigError& e) {
    throw BridgeConfigError(e.key(), e.why(), source_name);
  }
  return c;
}

BridgeConfig load_bridge_config(const std::string& path, bool read_joint_calibrations) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw BridgeConfigError("", std::string("cannot open: ") + std::strerror(errno), path);
  std::ostringstream text;
  text << in.rdbuf();
  if (in.bad()) throw BridgeConfigError("", std::string("cannot read: ") + std::strerror(errno), path);
  return parse_bridge_config(text.str(), path, read_joint_calibrations);
}

}  // namespace airec::host::bridge
