#include "calibration/gravity_calibration.hpp"

#include <toml++/toml.h>

#include <array>
#include <bit>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <set>
#include <sstream>
#include <stdexcept>

#include "airec/core/calibration_blob.hpp"
#include "bridge/bridge_config.hpp"
#include "bridge/toml_section.hpp"
#include "calibration/fnv1a.hpp"

namespace airec::host {
namespace {

using bridge::config_detail::KeySchema;
using bridge::config_detail::Section;
using bridge::config_detail::Shape;

constexpr const char* kAxisNames[3] = {"x", "y", "z"};
// Bounds on what a file may hold: the calibration blob's (calibration_blob.hpp), so that every file this
// reads also makes a blob; beyond them it is not an arm but a corrupted or mis-generated file. The torque
// terms share the blob's effort bound; a torque scale beyond 10x (or below 1/10) is a wrong torque constant,
// not a calibration (2026-12-22).
constexpr double kMaxLinkMass_kg = static_cast<double>(core::kBlobMaxLinkMass_kg);
constexpr double kMaxFirstMoment_kg_m = static_cast<double>(core::kBlobMaxFirstMoment_kg_m);
constexpr double kMaxTorque_Nm = static_cast<double>(core::kBlobMaxEffort_Nm);
constexpr double kMinTorqueScale = 0.1;
constexpr double kMaxTorqueScale = 10.0;
constexpr double kMaxAngle_rad = static_cast<double>(core::kBlobMaxJointAngle_rad);

// A TOML basic string (names come from URDFs and paths): quotes and backslashes escaped, control characters
// dropped.
std::string quoted(const std::string& text) {
  std::string out = "\"";
  for (const char ch : text) {
    if (ch == '"' || ch == '\\') out += '\\';
    if (static_cast<unsigned char>(ch) < 0x20 || ch == 0x7f) continue;
    out += ch;
  }
  return out + "\"";
}

// 12 significant digits (a round trip within 1e-12 relative, still readable), always a TOML float.
std::string number(double v) {
  if (std::isnan(v)) return "nan";
  if (std::isinf(v)) return v > 0 ? "inf" : "-inf";
  char text[40];
  std::snprintf(text, sizeof text, "%.12g", v);
  std::string s = text;
  if (s.find_first_of(".e") == std::string::npos) s += ".0";
  return s;
}

std::string number_list(const std::vector<double>& values) {
  std::string s = "[";
  for (std::size_t i = 0; i < values.size(); ++i) s += (i ? ", " : "") + number(values[i]);
  return s + "]";
}

std::string name_list(const std::vector<std::string>& names) {
  std::string s = "[";
  for (std::size_t i = 0; i < names.size(); ++i) s += (i ? ", " : "") + quoted(names[i]);
  return s + "]";
}

std::string link_parameter_name(const char* quantity, int link_index) {
  return std::string(quantity) + std::to_string(link_index + 1);
}

const IdentifiedParameter* find_parameter(const GravityFitReport& report, const std::string& name) {
  for (const auto& p : report.parameters)
    if (p.name == name) return &p;
  return nullptr;
}

// The report's uncertainties for link k, if the report has all four of its parameters.
// By name ("m3", "hx3", ...: link 3, counted from 1); failing that, a report of exactly 4 per link in
// theta's order (m, hx, hy, hz per link, GravityModel::regressor's columns) by position.
bool link_uncertainties(const GravityFitReport& report, int k, int link_count,
                        std::array<const IdentifiedParameter*, 4>& out) {
  const char* const quantities[4] = {"m", "hx", "hy", "hz"};
  bool by_name = true;
  for (int q = 0; q < 4 && by_name; ++q) {
    out[static_cast<std::size_t>(q)] = find_parameter(report, link_parameter_name(quantities[q], k));
    by_name = out[static_cast<std::size_t>(q)] != nullptr;
  }
  if (by_name) return true;
  if (report.parameters.size() != static_cast<std::size_t>(4 * link_count)) return false;
  for (int q = 0; q < 4; ++q)
    out[static_cast<std::size_t>(q)] = &report.parameters[static_cast<std::size_t>(4 * k + q)];
  return true;
}

// --- reading -------------------------------------------------------------------------------------------

const toml::array& array_of(const Section& s, std::string_view key) {
  const toml::node* n = s.node(key);
  if (n == nullptr) s.fail_missing(key);
  const toml::array* a = n->as_array();
  if (a == nullptr)
    s.fail(key, std::string("expected an array, found ") + bridge::config_detail::type_name(*n));
  return *a;
}

std::vector<double> numbers(const Section& s, std::string_view key, std::size_t expected_count,
                            const char* count_meaning) {
  const toml::array& a = array_of(s, key);
  if (a.size() != expected_count)
    s.fail(key, "has " + std::to_string(a.size()) + " value(s), expected " + std::to_string(expected_count) +
                    " (" + count_meaning + ")");
  std::vector<double> out;
  for (std::size_t i = 0; i < a.size(); ++i) {
    double v = 0.0;
    if (const auto* f = a[i].as_floating_point())
      v = f->get();
    else if (const auto* integer = a[i].as_integer())
      v = static_cast<double>(integer->get());
    else
      s.fail(key, "value " + std::to_string(i + 1) + " is " + bridge::config_detail::type_name(a[i]) +
                      ", expected a number");
    if (!std::isfinite(v)) s.fail(key, "value " + std::to_string(i + 1) + " must be finite");
    out.push_back(v);
  }
  return out;
}

std::vector<std::string> names(const Section& s, std::string_view key) {
  const toml::array& a = array_of(s, key);
  std::vector<std::string> out;
  for (std::size_t i = 0; i < a.size(); ++i) {
    const auto* text = a[i].as_string();
    if (text == nullptr)
      s.fail(key, "value " + std::to_string(i + 1) + " is " + bridge::config_detail::type_name(a[i]) +
                      ", expected a string");
    out.push_back(text->get());
  }
  return out;
}

std::vector<bool> flags(const Section& s, std::string_view key, std::size_t expected_count) {
  const toml::array& a = array_of(s, key);
  if (a.size() != expected_count)
    s.fail(key, "has " + std::to_string(a.size()) + " value(s), expected " + std::to_string(expected_count));
  std::vector<bool> out;
  for (std::size_t i = 0; i < a.size(); ++i) {
    const auto* b = a[i].as_boolean();
    if (b == nullptr) s.fail(key, "value " + std::to_string(i + 1) + " must be true or false");
    out.push_back(b->get());
  }
  return out;
}

std::string required_text(const Section& s, std::string_view key) {
  const auto v = s.text(key);
  if (!v) s.fail_missing(key);
  return *v;
}

double bounded(const Section& s, std::string_view key, double lower, double upper, const char* unit) {
  const double v = s.required_number(key);
  if (v < lower || v > upper)
    s.fail(key, "is " + number(v) + " " + unit + ", must be within [" + number(lower) + ", " + number(upper) +
                    "] " + unit);
  return v;
}

void check_each(const Section& s, std::string_view key, const std::vector<double>& values, double lower,
                double upper, const char* unit) {
  for (std::size_t i = 0; i < values.size(); ++i)
    if (values[i] < lower || values[i] > upper)
      s.fail(key, "value " + std::to_string(i + 1) + " is " + number(values[i]) + " " + unit +
                      ", must be within [" + number(lower) + ", " + number(upper) + "] " + unit);
}

bool is_hash(const std::string& text) {
  if (text.size() != 16) return false;
  for (const char c : text)
    if (!((c >= '0' && c <= '9') || (c >= 'a' && c <= 'f'))) return false;
  return true;
}

}  // namespace

std::string kinematics_hash(const UrdfArm& arm) {
  Fnv1a64 h;
  const auto mix_byte = [&h](std::uint8_t b) { h.byte(b); };
  const auto mix_text = [&](const char* text) {
    for (; *text != '\0'; ++text) mix_byte(static_cast<std::uint8_t>(*text));
    mix_byte(0);  // "ab"+"c" is not "a"+"bc"
  };
  // Bit patterns: the same URDF text gives the same doubles; any edit of a number changes the hash.
  const auto mix_number = [&](double v) {
    if (v == 0.0) v = 0.0;  // -0 and +0 are the same kinematics
    const auto bits = std::bit_cast<std::uint64_t>(v);
    h.word(bits);
  };
  const core::ArmModel<double>& m = arm.model;
  for (int i = 0; i < m.joint_count; ++i) {
    const auto& j = m.joints[static_cast<std::size_t>(i)];
    mix_text(j.name.c_str());
    for (int k = 0; k < 3; ++k) mix_number(j.origin_xyz_m[k]);
    for (int r = 0; r < 3; ++r)
      for (int c = 0; c < 3; ++c) mix_number(j.origin_rotation(r, c));
    for (int k = 0; k < 3; ++k) mix_number(j.axis[k]);
    mix_number(j.lower_rad);
    mix_number(j.upper_rad);
  }
  return h.hex();
}

std::string gravity_calibration_toml(const GravityCalibration& c) {
  const int n = static_cast<int>(c.joint_names.size());
  std::ostringstream out;
  out << "# An arm's identified gravity model, written by `airec calib fit` (`calib neutral` adds "
         "[neutral]).\n"
         "# docs/calibration.md, \"Gravity calibration file\". Per joint i, with the servo's measured "
         "torque:\n"
         "#   torque_scale * tau_measured = tau_g(q) + offset_Nm + direction * coulomb_Nm\n"
         "# tau_g from the links' masses and first moments (m * centre of mass, in the link's own frame).\n"
         "# Applied only to the URDF it names (robot, joints, kinematics_hash).\n";
  out << "format = \"" << kGravityCalibrationFormat << "\"\n";
  out << "\n[arm]\n";
  out << "robot = " << quoted(c.robot_name) << "  # the URDF's <robot name>\n";
  out << "joints = " << name_list(c.joint_names) << "  # the URDF chain, in order\n";
  out << "kinematics_hash = " << quoted(c.kinematics_hash)
      << "  # FNV-1a 64 of the chain's joint origins, axes and limits\n";
  out << "created_utc = " << quoted(c.created_utc) << "\n";
  out << "data_source = " << quoted(c.data_source) << "  # the samples fitted (name, content hash)\n";

  for (int k = 0; k < c.gravity.link_count; ++k) {
    const auto& link = c.gravity.links[static_cast<std::size_t>(k)];
    out << "\n[[link]]  # link " << k + 1 << ": what joint " << k + 1
        << " moves, everything fixed to it lumped in\n";
    out << "joint = " << quoted(k < n ? c.joint_names[static_cast<std::size_t>(k)] : std::string()) << "\n";
    out << "mass_kg = " << number(link.mass_kg) << "  # kg\n";
    out << "first_moment_kg_m = "
        << number_list({link.first_moment_kg_m.x(), link.first_moment_kg_m.y(), link.first_moment_kg_m.z()})
        << "  # kg.m, mass * centre of mass, in the joint's frame\n";
    std::array<const IdentifiedParameter*, 4> p{};
    if (link_uncertainties(c.report, k, c.gravity.link_count, p)) {
      out << "mass_std_kg = " << number(p[0]->std_dev) << "  # kg, one standard deviation\n";
      out << "first_moment_std_kg_m = " << number_list({p[1]->std_dev, p[2]->std_dev, p[3]->std_dev})
          << "  # kg.m\n";
      out << "identifiable = [" << (p[0]->identifiable ? "true" : "false");
      for (int q = 1; q < 4; ++q)
        out << ", " << (p[static_cast<std::size_t>(q)]->identifiable ? "true" : "false");
      out << "]  # m, hx, hy, hz: false = not seen by the data, the URDF prior's value\n";
    }
  }

  for (std::size_t i = 0; i < c.joints.size(); ++i) {
    const JointTorqueTerms& t = c.joints[i];
    out << "\n[[joint]]\n";
    out << "name = " << quoted(i < c.joint_names.size() ? c.joint_names[i] : std::string()) << "\n";
    out << "offset_Nm = " << number(t.offset_Nm) << "  # N.m, constant torque error\n";
    out << "coulomb_Nm = " << number(t.coulomb_Nm) << "  # N.m, static friction, >= 0\n";
    out << "torque_scale = " << number(t.torque_scale) << "  # true N.m per measured N.m, > 0\n";
    if (i < c.report.residual_rms_Nm.size())
      out << "residual_rms_Nm = " << number(c.report.residual_rms_Nm[i])
          << "  # N.m, the fit's residual on its data\n";
  }

  const GravityFitReport& r = c.report;
  out << "\n[report]\n";
  out << "sample_count = " << r.sample_count << "  # rows fitted (poses x directions)\n";
  out << "condition_number = " << number(r.condition_number)
      << "  # of the column-scaled stacked regressor's identifiable part\n";
  out << "identifiable_count = " << r.identifiable_count << "  # rank of the stacked regressor, of "
      << 4 * c.gravity.link_count << " parameters\n";
  out << "unidentifiable = [";
  for (std::size_t i = 0; i < r.unidentifiable_combinations.size(); ++i)
    out << "\n  " << quoted(r.unidentifiable_combinations[i]) << ",";
  out << (r.unidentifiable_combinations.empty() ? "" : "\n") << "]  # directions the data cannot see\n";

  if (c.neutral) {
    const NeutralPostureResult& p = *c.neutral;
    out << "\n# Written by `airec calib neutral`: the gravity-neutral posture nearest "
           "preferred_rad.\n[neutral]\n";
    out << "q_rad = " << number_list(p.q_rad) << "  # rad, per joint\n";
    out << "preferred_rad = " << number_list(p.preferred_rad) << "  # rad, what was asked for\n";
    out << "lambda = " << number(p.lambda) << "  # N.m^2/rad^2, the weight of |q - preferred|^2\n";
    out << "tau_g_Nm = " << number_list(p.tau_g_Nm) << "  # N.m, the calibrated tau_g at q_rad\n";
    out << "shc_limit_Nm = " << number_list(p.shc_limit_Nm) << "  # N.m, SHC's L per joint\n";
  }
  return out.str();
}

GravityCalibration parse_gravity_calibration(const std::string& toml_text, const std::string& source_name) {
  static constexpr KeySchema kArmKeys[] = {
      {"robot"}, {"joints"}, {"kinematics_hash"}, {"created_utc"}, {"data_source"}};
  static constexpr KeySchema kLinkKeys[] = {
      {"joint"},       {"mass_kg"}, {"first_moment_kg_m"}, {"mass_std_kg"}, {"first_moment_std_kg_m"},
      {"identifiable"}};
  static constexpr KeySchema kJointKeys[] = {
      {"name"}, {"offset_Nm"}, {"coulomb_Nm"}, {"torque_scale"}, {"residual_rms_Nm"}};
  static constexpr KeySchema kReportKeys[] = {
      {"sample_count"}, {"condition_number"}, {"identifiable_count"}, {"unidentifiable"}};
  static constexpr KeySchema kNeutralKeys[] = {
      {"q_rad"}, {"preferred_rad"}, {"lambda"}, {"tau_g_Nm"}, {"shc_limit_Nm"}};
  static constexpr KeySchema kTopKeys[] = {{"format"},
                                           {"arm", Shape::kTable, kArmKeys},
                                           {"link", Shape::kTableArray, kLinkKeys},
                                           {"joint", Shape::kTableArray, kJointKeys},
                                           {"report", Shape::kTable, kReportKeys},
                                           {"neutral", Shape::kTable, kNeutralKeys}};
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
    if (top.text("format", "") != kGravityCalibrationFormat)
      top.fail("format", std::string("must be \"") + kGravityCalibrationFormat +
                             "\" (a file written by `airec calib fit`)");
    GravityCalibration c;
    const Section arm = top.table("arm");
    if (!arm.present()) top.fail_missing("arm");
    c.robot_name = required_text(arm, "robot");
    if (c.robot_name.empty()) arm.fail("robot", "must name the URDF's robot");
    c.joint_names = names(arm, "joints");
    const std::size_t n = c.joint_names.size();
    if (n < 1 || n > static_cast<std::size_t>(core::kMaxJoints))
      arm.fail("joints", "must list 1.." + std::to_string(core::kMaxJoints) + " joints");
    std::set<std::string> seen;
    for (const auto& name : c.joint_names) {
      if (name.empty()) arm.fail("joints", "a joint name is empty");
      if (!seen.insert(name).second) arm.fail("joints", "\"" + name + "\" is listed twice");
    }
    c.kinematics_hash = required_text(arm, "kinematics_hash");
    if (!is_hash(c.kinematics_hash)) arm.fail("kinematics_hash", "must be 16 lower-case hex digits");
    c.created_utc = arm.text("created_utc", "");
    c.data_source = arm.text("data_source", "");

    const std::vector<Section> links = top.table_array("link");
    if (links.size() != n)
      top.fail("link", "has " + std::to_string(links.size()) +
                           " [[link]] table(s), expected one per joint (" + std::to_string(n) + ")");
    c.gravity.link_count = static_cast<int>(n);
    int links_with_uncertainties = 0;
    for (std::size_t k = 0; k < n; ++k) {
      const Section& s = links[k];
      const std::string joint = required_text(s, "joint");
      if (joint != c.joint_names[k])
        s.fail("joint", "is \"" + joint + "\", expected \"" + c.joint_names[k] + "\" (links in chain order)");
      auto& link = c.gravity.links[k];
      link.mass_kg = bounded(s, "mass_kg", 0.0, kMaxLinkMass_kg, "kg");
      const std::vector<double> h = numbers(s, "first_moment_kg_m", 3, "x, y, z");
      check_each(s, "first_moment_kg_m", h, -kMaxFirstMoment_kg_m, kMaxFirstMoment_kg_m, "kg.m");
      link.first_moment_kg_m = core::Vec3<double>(h[0], h[1], h[2]);
      const bool has_any = s.has("mass_std_kg") || s.has("first_moment_std_kg_m") || s.has("identifiable");
      if (!has_any) continue;
      ++links_with_uncertainties;
      const double mass_std = bounded(s, "mass_std_kg", 0.0, kMaxLinkMass_kg, "kg");
      const std::vector<double> h_std = numbers(s, "first_moment_std_kg_m", 3, "x, y, z");
      check_each(s, "first_moment_std_kg_m", h_std, 0.0, kMaxFirstMoment_kg_m, "kg.m");
      const std::vector<bool> seen_by_data = flags(s, "identifiable", 4);
      const int ki = static_cast<int>(k);
      c.report.parameters.push_back({link_parameter_name("m", ki), link.mass_kg, mass_std, seen_by_data[0]});
      for (int a = 0; a < 3; ++a)
        c.report.parameters.push_back({link_parameter_name((std::string("h") + kAxisNames[a]).c_str(), ki),
                                       h[static_cast<std::size_t>(a)], h_std[static_cast<std::size_t>(a)],
                                       seen_by_data[static_cast<std::size_t>(a + 1)]});
    }
    if (links_with_uncertainties != 0 && links_with_uncertainties != static_cast<int>(n))
      top.fail("link", "uncertainties (mass_std_kg, first_moment_std_kg_m, identifiable) are given for " +
                           std::to_string(links_with_uncertainties) + " of " + std::to_string(n) +
                           " links: all or none");

    const std::vector<Section> joints = top.table_array("joint");
    if (joints.size() != n)
      top.fail("joint", "has " + std::to_string(joints.size()) +
                            " [[joint]] table(s), expected one per joint (" + std::to_string(n) + ")");
    int joints_with_residual = 0;
    for (std::size_t i = 0; i < n; ++i) {
      const Section& s = joints[i];
      const std::string name = required_text(s, "name");
      if (name != c.joint_names[i])
        s.fail("name", "is \"" + name + "\", expected \"" + c.joint_names[i] + "\" (joints in chain order)");
      JointTorqueTerms t;
      t.offset_Nm = bounded(s, "offset_Nm", -kMaxTorque_Nm, kMaxTorque_Nm, "N.m");
      t.coulomb_Nm = bounded(s, "coulomb_Nm", 0.0, kMaxTorque_Nm, "N.m");
      t.torque_scale = bounded(s, "torque_scale", kMinTorqueScale, kMaxTorqueScale, "(N.m per N.m)");
      c.joints.push_back(t);
      if (s.has("residual_rms_Nm")) {
        ++joints_with_residual;
        c.report.residual_rms_Nm.push_back(bounded(s, "residual_rms_Nm", 0.0, kMaxTorque_Nm, "N.m"));
      }
    }
    if (joints_with_residual != 0 && joints_with_residual != static_cast<int>(n))
      top.fail("joint", "residual_rms_Nm is given for " + std::to_string(joints_with_residual) + " of " +
                            std::to_string(n) + " joints: all or none");

    const Section report = top.table("report");
    if (!report.present()) top.fail_missing("report");
    const std::int64_t samples = report.required_integer("sample_count");
    if (samples < 0 || samples > 100'000'000) report.fail("sample_count", "must be 0..100000000");
    c.report.sample_count = static_cast<int>(samples);
    c.report.condition_number = bounded(report, "condition_number", 0.0, 1e300, "");
    const std::int64_t rank = report.required_integer("identifiable_count");
    if (rank < 0 || rank > static_cast<std::int64_t>(4 * n))
      report.fail("identifiable_count", "must be 0.." + std::to_string(4 * n) + " (4 parameters per link)");
    c.report.identifiable_count = static_cast<int>(rank);
    c.report.unidentifiable_combinations =
        report.has("unidentifiable") ? names(report, "unidentifiable") : std::vector<std::string>{};

    const Section neutral = top.table("neutral");
    if (neutral.present()) {
      NeutralPostureResult p;
      p.q_rad = numbers(neutral, "q_rad", n, "one per joint");
      check_each(neutral, "q_rad", p.q_rad, -kMaxAngle_rad, kMaxAngle_rad, "rad");
      p.preferred_rad = numbers(neutral, "preferred_rad", n, "one per joint");
      check_each(neutral, "preferred_rad", p.preferred_rad, -kMaxAngle_rad, kMaxAngle_rad, "rad");
      p.lambda = bounded(neutral, "lambda", 0.0, 1e6, "N.m^2/rad^2");
      p.tau_g_Nm = numbers(neutral, "tau_g_Nm", n, "one per joint");
      check_each(neutral, "tau_g_Nm", p.tau_g_Nm, -kMaxTorque_Nm, kMaxTorque_Nm, "N.m");
      p.shc_limit_Nm = numbers(neutral, "shc_limit_Nm", n, "one per joint");
      check_each(neutral, "shc_limit_Nm", p.shc_limit_Nm, static_cast<double>(core::kMinShcLimit_Nm),
                 kMaxTorque_Nm, "N.m");
      c.neutral = p;
    }
    return c;
  } catch (const bridge::BridgeConfigError& e) {
    throw std::runtime_error(e.what());
  }
}

GravityCalibration load_gravity_calibration(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw std::runtime_error(path + ": cannot open the gravity calibration file");
  std::stringstream text;
  text << in.rdbuf();
  return parse_gravity_calibration(text.str(), path);
}

void save_gravity_calibration(const GravityCalibration& calibration, const std::string& path) {
  const std::string text = gravity_calibration_toml(calibration);
  // What is written must read back: a calibration that would be refused is not written at all.
  parse_gravity_calibration(text, path);
  const std::string temporary = path + ".tmp";
  {
    std::ofstream out(temporary, std::ios::binary | std::ios::trunc);
    out << text;
    out.close();
    if (!out) throw std::runtime_error(temporary + ": cannot write");
  }
  if (std::rename(temporary.c_str(), path.c_str()) != 0) throw std::runtime_error(path + ": cannot write");
}

void check_matches_arm(const GravityCalibration& calibration, const UrdfArm& arm, const std::string& source) {
  const std::string refused = source + ": this calibration is for ";
  if (calibration.robot_name != arm.robot_name)
    throw std::runtime_error(refused + "robot \"" + calibration.robot_name + "\", the URDF is robot \"" +
                             arm.robot_name + "\"");
  if (calibration.joint_names != arm.joint_names) {
    std::string have, want;
    for (const auto& j : calibration.joint_names) have += (have.empty() ? "" : ",") + j;
    for (const auto& j : arm.joint_names) want += (want.empty() ? "" : ",") + j;
    throw std::runtime_error(refused + "joints " + have + ", the URDF's chain is " + want);
  }
  const std::string hash = kinematics_hash(arm);
  if (calibration.kinematics_hash != hash)
    throw std::runtime_error(refused + "kinematics " + calibration.kinematics_hash + ", the URDF's are " +
                             hash +
                             " (its joint origins, axes or limits were edited since the fit: fit again)");
  if (calibration.gravity.link_count != arm.model.joint_count ||
      calibration.joints.size() != static_cast<std::size_t>(arm.model.joint_count))
    throw std::runtime_error(source + ": the calibration's link or joint count does not match the URDF's");
}

core::GravityModel<double> calibrated_gravity_model(const UrdfArm& arm,
                                                    const GravityCalibration& calibration) {
  core::GravityModel<double> model;
  core::Status s = model.configure(arm.model);
  if (s != core::Status::kOk) throw std::runtime_error(std::string("the arm model: ") + core::to_string(s));
  s = model.set_parameters(calibration.gravity);
  if (s != core::Status::kOk)
    throw std::runtime_error(std::string("the calibrated gravity parameters: ") + core::to_string(s));
  return model;
}

}  // namespace airec::host
