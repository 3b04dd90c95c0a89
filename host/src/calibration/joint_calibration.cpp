#include "calibration/joint_calibration.hpp"

#include <toml++/toml.h>

#include <cmath>
#include <cstdio>
#include <ctime>
#include <fstream>
#include <numbers>
#include <sstream>
#include <stdexcept>

#include "airec/core/calibration_blob.hpp"
#include "bridge/bridge_config.hpp"
#include "bridge/toml_section.hpp"
#include "calibration/fnv1a.hpp"

namespace airec::host {
namespace {

constexpr double kRadPerTick = 2.0 * std::numbers::pi / 4096.0;
constexpr double kDegPerRad = 180.0 / std::numbers::pi;
constexpr const char* kFormat = "airec-joint-calibration-1";
// The steps a joint is asked to make, largest first; each must fit within the range with this margin
// (a jig rarely sits at a hard stop).
constexpr double kStepMargin_rad = 0.02;

std::string degrees(double rad) {
  char text[32];
  std::snprintf(text, sizeof text, "%+.1f deg", rad * kDegPerRad);
  return text;
}

std::string joint_label(const CalibrationJoint& j) {
  return j.joint == kCalibrationGripper ? "the gripper"
                                        : "joint " + std::to_string(j.joint + 1) + " (" + j.name + ")";
}

// A TOML basic string: names come from configuration files, so quotes and backslashes are escaped.
std::string quoted(const std::string& text) {
  std::string out = "\"";
  for (const char ch : text) {
    if (ch == '"' || ch == '\\') out += '\\';
    if (static_cast<unsigned char>(ch) < 0x20) continue;  // no control characters in a name
    out += ch;
  }
  return out + "\"";
}

}  // namespace

std::int32_t step_ticks(std::int32_t from_ticks, std::int32_t to_ticks) {
  const std::int64_t d = static_cast<std::int64_t>(to_ticks) - from_ticks;
  // Into [-2048, 2048): servos in Position mode (3, the factory's) count within one turn, so a step across
  // tick 0 would otherwise read a turn too far.
  std::int64_t r = ((d + 2048) % 4096 + 4096) % 4096 - 2048;
  return static_cast<std::int32_t>(r);
}

int turn_of(std::int32_t ticks) {
  return static_cast<int>(ticks >= 0 ? ticks / 4096 : -((-static_cast<std::int64_t>(ticks) + 4095) / 4096));
}

double choose_step_rad(double lower_rad, double upper_rad, double reference_rad) {
  for (const double step : {std::numbers::pi / 2, std::numbers::pi / 4, std::numbers::pi / 6}) {
    if (reference_rad + step <= upper_rad - kStepMargin_rad) return step;
    if (reference_rad - step >= lower_rad + kStepMargin_rad) return -step;
  }
  return 0.0;
}

const ServoCalibration* JointCalibration::find_id(std::uint8_t id) const {
  for (const auto& s : servos)
    if (s.id == id) return &s;
  return nullptr;
}

std::string JointCalibration::content_hash() const {
  Fnv1a64 h;
  const auto mix = [&h](std::int64_t v) { h.word(static_cast<std::uint64_t>(v)); };
  for (const auto& s : servos) {
    mix(s.id);
    mix(s.joint);
    mix(s.map.zero_ticks);
    mix(s.map.direction);
  }
  return h.hex();
}

std::string check_step(const CalibrationPlan& plan, std::size_t joint_index,
                       const std::vector<std::int32_t>& reference_ticks,
                       const std::vector<std::int32_t>& moved_ticks, const StepTolerances& tolerances,
                       bool accept_reversed) {
  const CalibrationJoint& j = plan.joints.at(joint_index);
  if (reference_ticks.size() != plan.servos.size() || moved_ticks.size() != plan.servos.size())
    return "internal: readings do not match the plan's servos";
  std::string problems;
  for (std::size_t k = 0; k < plan.servos.size(); ++k) {
    const CalibrationServo& s = plan.servos[k];
    const double moved_rad =
        static_cast<double>(step_ticks(reference_ticks[k], moved_ticks[k])) * kRadPerTick;
    if (s.joint != j.joint) {
      if (std::fabs(moved_rad) > tolerances.still_rad)
        problems += "  servo ID " + std::to_string(s.id) + " (" + s.name + ", another joint) moved " +
                    degrees(moved_rad) + ": move only " + joint_label(j) +
                    ", keep the others in the reference posture\n";
      continue;
    }
    if (std::fabs(std::fabs(moved_rad) - std::fabs(j.step_rad)) > tolerances.step_error_rad) {
      problems += "  servo ID " + std::to_string(s.id) + " (" + s.name + ") turned " + degrees(moved_rad) +
                  ", the step asked is " + degrees(j.step_rad) +
                  (std::fabs(moved_rad) < tolerances.still_rad
                       ? ": it did not move (wrong joint moved, or this servo is not on it)\n"
                       : ": use the jig or the marks to move exactly that far\n");
      continue;
    }
    const int measured = (moved_rad > 0) == (j.step_rad > 0) ? 1 : -1;
    if (measured != s.expected_direction && !accept_reversed)
      problems +=
          "  servo ID " + std::to_string(s.id) + " (" + s.name + ") counts " +
          (moved_rad > 0 ? "up" : "down") + " for a " + degrees(j.step_rad) + " step: its direction is " +
          std::to_string(measured) + ", the configuration says " + std::to_string(s.expected_direction) +
          ". Either the joint was moved the wrong way (positive is counter-clockwise looking at the "
          "joint along its URDF axis, from the axis' tip) — repeat the step — or the servo is mounted "
          "reversed: then answer 'r' to record it reversed (or pass --accept-reversed " +
          j.name + ")\n";
  }
  return problems;
}

JointCalibration infer_calibration(const CalibrationPlan& plan,
                                   const std::vector<std::int32_t>& reference_ticks,
                                   const std::vector<std::vector<std::int32_t>>& moved_ticks) {
  JointCalibration c;
  c.arm = plan.arm;
  c.side = plan.side;
  c.created_utc = utc_now_iso8601();
  for (std::size_t k = 0; k < plan.servos.size(); ++k) {
    const CalibrationServo& s = plan.servos[k];
    std::size_t ji = 0;
    while (ji < plan.joints.size() && plan.joints[ji].joint != s.joint) ++ji;
    if (ji == plan.joints.size()) throw std::logic_error("servo " + s.name + " drives no joint of the plan");
    const CalibrationJoint& j = plan.joints[ji];
    const std::int32_t step = step_ticks(reference_ticks.at(k), moved_ticks.at(ji).at(k));
    ServoCalibration out;
    out.name = s.name;
    out.id = s.id;
    out.joint = s.joint;
    out.measured_step_ticks = step;
    out.map.direction = static_cast<std::int8_t>((step > 0) == (j.step_rad > 0) ? 1 : -1);
    // Zero is where the joint would read 0 rad, in the turn of the reference reading.
    out.map.zero_ticks =
        reference_ticks[k] -
        static_cast<std::int32_t>(std::lround(out.map.direction * j.reference_rad / kRadPerTick));
    c.servos.push_back(out);
  }
  return c;
}

double calibrated_angle_rad(const ServoCalibration& servo, std::int32_t present_ticks, double reference_rad) {
  return core::ticks_to_rad<double>(core::resolve_turn(servo.map, present_ticks, reference_rad),
                                    present_ticks);
}

std::string utc_now_iso8601() {
  const std::time_t now = std::time(nullptr);
  std::tm utc{};
  gmtime_r(&now, &utc);
  char text[32];
  std::strftime(text, sizeof text, "%Y-%m-%dT%H:%M:%SZ", &utc);
  return text;
}

std::string joint_calibration_toml(const JointCalibration& c) {
  std::ostringstream out;
  out << "# Joint zero and direction of one arm's servos, written by `airec calib joints` "
         "(docs/bringup.md).\n"
         "# angle_rad = direction * (Present Position - zero_ticks) * 2pi / 4096, with zero_ticks moved by\n"
         "# whole turns at bring-up so that the joint reads within half a turn of the middle of its range\n"
         "# (multi-turn servos come back from a power cycle within one turn). Edit nothing by hand: the\n"
         "# self-test below vouches for these exact values (calibration_hash).\n";
  out << "format = \"" << kFormat << "\"\n";
  out << "arm = " << quoted(c.arm) << "\n";
  out << "side = " << quoted(c.side) << "\n";
  out << "created_utc = " << quoted(c.created_utc) << "\n";
  out << "calibration_hash = \"" << c.content_hash() << "\"\n";
  for (const ServoCalibration& s : c.servos) {
    out << "\n[[servo]]\n";
    out << "name = " << quoted(s.name) << "\n";
    out << "id = " << static_cast<int>(s.id) << "\n";
    if (s.joint == kCalibrationGripper)
      out << "joint = \"gripper\"\n";
    else
      out << "joint = " << s.joint << "  # index, 0 = joint1\n";
    out << "zero_ticks = " << s.map.zero_ticks << "  # turn " << turn_of(s.map.zero_ticks)
        << " of the servo's count at calibration\n";
    out << "direction = " << static_cast<int>(s.map.direction) << "\n";
    out << "measured_step_ticks = " << s.measured_step_ticks << "  # what the step read, for the record\n";
  }
  if (c.self_test) {
    const SelfTestRecord& t = *c.self_test;
    char number[64];
    out << "\n# Written by `airec calib check`: the leader and this arm in the same posture.\n[self_test]\n";
    out << "passed = " << (t.passed ? "true" : "false") << "\n";
    out << "calibration_hash = " << quoted(t.calibration_hash) << "\n";
    out << "leader_hash = " << quoted(t.leader_hash) << "\n";
    std::snprintf(number, sizeof number, "%.6f", t.max_error_rad);
    out << "max_error_rad = " << number << "\n";
    std::snprintf(number, sizeof number, "%.6f", t.tolerance_rad);
    out << "tolerance_rad = " << number << "\n";
    out << "date_utc = " << quoted(t.date_utc) << "\n";
  }
  return out.str();
}

JointCalibration parse_joint_calibration(const std::string& toml_text, const std::string& source_name) {
  using bridge::config_detail::KeySchema;
  using bridge::config_detail::Section;
  using bridge::config_detail::Shape;
  static constexpr KeySchema kServoKeys[] = {{"name"},       {"id"},        {"joint"},
                                             {"zero_ticks"}, {"direction"}, {"measured_step_ticks"}};
  static constexpr KeySchema kSelfTestKeys[] = {{"passed"},        {"calibration_hash"}, {"leader_hash"},
                                                {"max_error_rad"}, {"tolerance_rad"},    {"date_utc"}};
  static constexpr KeySchema kTopKeys[] = {{"format"},
                                           {"arm"},
                                           {"side"},
                                           {"created_utc"},
                                           {"calibration_hash"},
                                           {"servo", Shape::kTableArray, kServoKeys},
                                           {"self_test", Shape::kTable, kSelfTestKeys}};
  try {
    toml::table root;
    try {
      root = toml::parse(toml_text, source_name);
    } catch (const toml::parse_error& e) {
      throw std::runtime_error(source_name + ":" + std::to_string(e.source().begin.line) + ": " +
                               std::string(e.description()));
    }
    bridge::config_detail::check_keys(root, kTopKeys, "", source_name);
    const Section top(&root, "", source_name);
    if (top.text("format", "") != kFormat)
      top.fail("format", std::string("must be \"") + kFormat + "\" (a file written by `airec calib joints`)");
    JointCalibration c;
    c.arm = top.text("arm", "");
    if (c.arm != "left" && c.arm != "right") top.fail("arm", "must be \"left\" or \"right\"");
    c.side = top.text("side", "");
    if (c.side != "leader" && c.side != "follower") top.fail("side", "must be \"leader\" or \"follower\"");
    c.created_utc = top.text("created_utc", "");
    const std::vector<Section> servos = top.table_array("servo");
    if (servos.empty()) top.fail_missing("servo");
    for (const Section& s : servos) {
      ServoCalibration out;
      out.name = s.text("name", "");
      const std::int64_t id = s.required_integer("id");
      if (id < 0 || id > 252) s.fail("id", "must be a Dynamixel ID, 0..252");
      out.id = static_cast<std::uint8_t>(id);
      if (c.find_id(out.id) != nullptr) s.fail("id", "ID " + std::to_string(id) + " is listed twice");
      const toml::node* joint = s.node("joint");
      if (joint == nullptr) s.fail_missing("joint");
      if (const auto* name = joint->as_string(); name != nullptr && name->get() == "gripper") {
        out.joint = kCalibrationGripper;
      } else {
        const std::int64_t index = s.required_integer("joint");
        if (index < 0 || index >= core::kMaxJoints)
          s.fail("joint",
                 "must be a joint index 0.." + std::to_string(core::kMaxJoints - 1) + " or \"gripper\"");
        out.joint = static_cast<int>(index);
      }
      const std::int64_t zero = s.required_integer("zero_ticks");
      // The blob's bound (the span of extended position mode), so that every file `calib blob --joints`
      // takes also fits a blob.
      if (zero < -core::kBlobMaxZeroTicks || zero > core::kBlobMaxZeroTicks)
        s.fail("zero_ticks", "must be within +-" + std::to_string(core::kBlobMaxZeroTicks) + " ticks");
      out.map.zero_ticks = static_cast<std::int32_t>(zero);
      const std::int64_t direction = s.required_integer("direction");
      if (direction != 1 && direction != -1) s.fail("direction", "must be 1 or -1");
      out.map.direction = static_cast<std::int8_t>(direction);
      const std::int64_t step = s.integer("measured_step_ticks", 0);
      if (step < INT32_MIN || step > INT32_MAX) s.fail("measured_step_ticks", "out of range");
      out.measured_step_ticks = static_cast<std::int32_t>(step);
      c.servos.push_back(out);
    }
    if (top.has("calibration_hash") && top.text("calibration_hash", "") != c.content_hash())
      top.fail("calibration_hash",
               "does not match the servos' values (edited by hand?): run `airec calib joints` again");
    const Section t = top.table("self_test");
    if (t.present()) {
      SelfTestRecord r;
      r.passed = t.boolean("passed", false);
      r.calibration_hash = t.text("calibration_hash", "");
      r.leader_hash = t.text("leader_hash", "");
      r.max_error_rad = t.number("max_error_rad", 0.0);
      r.tolerance_rad = t.number("tolerance_rad", 0.0);
      r.date_utc = t.text("date_utc", "");
      c.self_test = r;
    }
    return c;
  } catch (const bridge::BridgeConfigError& e) {
    throw std::runtime_error(e.what());
  }
}

JointCalibration load_joint_calibration(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw std::runtime_error(path + ": cannot open the joint calibration file");
  std::stringstream text;
  text << in.rdbuf();
  return parse_joint_calibration(text.str(), path);
}

void save_joint_calibration(const JointCalibration& calibration, const std::string& path) {
  const std::string temporary = path + ".tmp";
  {
    std::ofstream out(temporary, std::ios::binary | std::ios::trunc);
    out << joint_calibration_toml(calibration);
    out.close();
    if (!out) throw std::runtime_error(temporary + ": cannot write");
  }
  if (std::rename(temporary.c_str(), path.c_str()) != 0) throw std::runtime_error(path + ": cannot write");
}

}  // namespace airec::host
