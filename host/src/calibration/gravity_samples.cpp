#include "calibration/gravity_samples.hpp"

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <map>
#include <sstream>

namespace airec::host {
namespace {

[[noreturn]] void fail(const std::string& source, int line, int column, const std::string& reason) {
  std::string where = source + ":" + std::to_string(line);
  if (column > 0) where += ":" + std::to_string(column);
  throw GravitySampleError(where + ": " + reason);
}

std::vector<std::string> split_fields(const std::string& line) {
  std::vector<std::string> fields;
  std::string field;
  std::stringstream ss(line);
  while (std::getline(ss, field, ',')) {
    const auto first = field.find_first_not_of(" \t");
    const auto last = field.find_last_not_of(" \t");
    fields.push_back(first == std::string::npos ? "" : field.substr(first, last - first + 1));
  }
  if (!line.empty() && line.back() == ',') fields.emplace_back();
  return fields;
}

// A finite number filling the whole field, or nothing.
bool parse_double(const std::string& text, double& value) {
  if (text.empty()) return false;
  char* end = nullptr;
  value = std::strtod(text.c_str(), &end);
  return end != nullptr && *end == '\0' && std::isfinite(value);
}

enum class ColumnKind { kPose, kDirection, kAngle, kTorque, kCurrent, kTemperature };

struct Column {
  ColumnKind kind;
  std::size_t joint = 0;
};

std::string fmt9(double v) {
  char buf[40];
  std::snprintf(buf, sizeof buf, "%.9g", v);
  return buf;
}

}  // namespace

GravitySampleSet parse_gravity_samples(const std::string& csv_text, const std::string& source,
                                       const GravitySampleReadOptions& options) {
  GravitySampleSet set;
  std::vector<Column> columns;
  std::stringstream in(csv_text);
  std::string line;
  int line_number = 0;
  bool have_header = false;
  bool have_temperature = false;
  std::map<std::pair<int, int>, int> seen;  // (pose, direction) -> line

  while (std::getline(in, line)) {
    ++line_number;
    if (!line.empty() && line.back() == '\r') line.pop_back();
    if (line.find('\0') != std::string::npos) fail(source, line_number, 0, "a NUL byte: not a text CSV file");
    if (line.find_first_not_of(" \t") == std::string::npos) continue;
    if (line[0] == '#') {
      set.comments.push_back(line.substr(1));
      continue;
    }
    const std::vector<std::string> fields = split_fields(line);
    if (!have_header) {
      have_header = true;
      std::vector<std::string> names = options.expected_joints;
      const bool names_from_file = names.empty();
      if (names_from_file) {
        for (const std::string& f : fields)
          if (f.rfind("q_", 0) == 0 && f.size() > 2) names.push_back(f.substr(2));
        if (names.empty()) fail(source, line_number, 0, "the header has no q_<joint> column");
      }
      std::map<std::string, int> column_of;  // name -> 1-based column
      std::vector<bool> has_q(names.size()), has_tau(names.size()), has_current(names.size()),
          has_temp(names.size());
      auto joint_index = [&](const std::string& joint) -> int {
        for (std::size_t j = 0; j < names.size(); ++j)
          if (names[j] == joint) return static_cast<int>(j);
        return -1;
      };
      for (std::size_t c = 0; c < fields.size(); ++c) {
        const std::string& f = fields[c];
        const int col = static_cast<int>(c + 1);
        if (f.empty()) fail(source, line_number, col, "empty column name in the header");
        if (!column_of.emplace(f, col).second)
          fail(source, line_number, col,
               "column '" + f + "' appears twice (first at column " + std::to_string(column_of[f]) + ")");
        if (f == "pose") {
          columns.push_back({ColumnKind::kPose});
          continue;
        }
        if (f == "direction") {
          columns.push_back({ColumnKind::kDirection});
          continue;
        }
        struct Prefix {
          const char* text;
          ColumnKind kind;
          std::vector<bool>* seen;
        };
        const Prefix prefixes[] = {{"q_", ColumnKind::kAngle, &has_q},
                                   {"tau_", ColumnKind::kTorque, &has_tau},
                                   {"current_", ColumnKind::kCurrent, &has_current},
                                   {"temperature_", ColumnKind::kTemperature, &has_temp}};
        bool matched = false;
        for (const Prefix& p : prefixes) {
          const std::string prefix = p.text;
          if (f.rfind(prefix, 0) != 0) continue;
          const int j = joint_index(f.substr(prefix.size()));
          if (j < 0)
            fail(
                source, line_number, col, "column '" + f + "' names no joint of the arm (joints: " + [&] {
                  std::string all;
                  for (const auto& n : names) all += (all.empty() ? "" : ", ") + n;
                  return all;
                }() + ")");
          if (p.kind == ColumnKind::kCurrent && options.torque_constant_Nm_per_A.empty())
            fail(source, line_number, col,
                 "column '" + f +
                     "' is a current in A: give each joint's torque constant (--torque-constant-Nm-per-A) or "
                     "write tau_<joint> in N.m");
          (*p.seen)[static_cast<std::size_t>(j)] = true;
          columns.push_back({p.kind, static_cast<std::size_t>(j)});
          matched = true;
          break;
        }
        if (!matched)
          fail(source, line_number, col,
               "unknown column '" + f +
                   "' (expected pose, direction, q_<joint>, tau_<joint>, current_<joint>, "
                   "temperature_<joint>)");
      }
      if (column_of.count("pose") == 0) fail(source, line_number, 0, "the header has no 'pose' column");
      if (column_of.count("direction") == 0)
        fail(source, line_number, 0, "the header has no 'direction' column");
      if (!options.torque_constant_Nm_per_A.empty() &&
          options.torque_constant_Nm_per_A.size() != names.size())
        fail(source, line_number, 0,
             std::to_string(options.torque_constant_Nm_per_A.size()) + " torque constants for " +
                 std::to_string(names.size()) + " joints");
      for (std::size_t j = 0; j < names.size(); ++j) {
        if (!has_q[j]) fail(source, line_number, 0, "the header has no column q_" + names[j]);
        if (has_tau[j] && has_current[j])
          fail(source, line_number, 0, "both tau_" + names[j] + " and current_" + names[j] + ": give one");
        if (!has_tau[j] && !has_current[j])
          fail(source, line_number, 0,
               "the header has no column tau_" + names[j] + " (or current_" + names[j] + ")");
        if (has_temp[j]) have_temperature = true;
      }
      if (have_temperature)
        for (std::size_t j = 0; j < names.size(); ++j)
          if (!has_temp[j])
            fail(source, line_number, 0,
                 "temperature columns for some joints but not temperature_" + names[j]);
      set.joint_names = names;
      continue;
    }
    if (fields.size() != columns.size())
      fail(source, line_number, static_cast<int>(std::min(fields.size(), columns.size()) + 1),
           std::to_string(fields.size()) + " fields, the header has " + std::to_string(columns.size()));
    GravitySample s;
    const std::size_t n = set.joint_names.size();
    s.q_rad.assign(n, 0.0);
    s.tau_Nm.assign(n, 0.0);
    if (have_temperature) s.temperature_degC.assign(n, 0.0);
    for (std::size_t c = 0; c < fields.size(); ++c) {
      const int col = static_cast<int>(c + 1);
      double v = 0.0;
      if (!parse_double(fields[c], v))
        fail(source, line_number, col, "'" + fields[c] + "' is not a finite number");
      const Column& k = columns[c];
      switch (k.kind) {
        case ColumnKind::kPose:
          if (v < 0 || v > 1e9 || v != std::floor(v))
            fail(source, line_number, col, "pose '" + fields[c] + "' is not a whole number >= 0");
          s.pose = static_cast<int>(v);
          break;
        case ColumnKind::kDirection:
          if (v != 1.0 && v != -1.0)
            fail(source, line_number, col, "direction '" + fields[c] + "' is not +1 or -1");
          s.direction = static_cast<int>(v);
          break;
        case ColumnKind::kAngle:
          if (std::fabs(v) > 4.0 * M_PI)
            fail(source, line_number, col, "angle " + fields[c] + " rad is beyond two turns: not rad?");
          s.q_rad[k.joint] = v;
          break;
        case ColumnKind::kTorque:
          if (std::fabs(v) > 1000.0)
            fail(source, line_number, col, "torque " + fields[c] + " N.m is implausible");
          s.tau_Nm[k.joint] = v;
          break;
        case ColumnKind::kCurrent:
          if (std::fabs(v) > 100.0)
            fail(source, line_number, col, "current " + fields[c] + " A is implausible");
          s.tau_Nm[k.joint] = v * options.torque_constant_Nm_per_A[k.joint];
          break;
        case ColumnKind::kTemperature:
          if (v < -40.0 || v > 200.0)
            fail(source, line_number, col, "temperature " + fields[c] + " degC is implausible");
          s.temperature_degC[k.joint] = v;
          break;
      }
    }
    const auto key = std::make_pair(s.pose, s.direction);
    const auto [it, inserted] = seen.emplace(key, line_number);
    if (!inserted)
      fail(source, line_number, 1,
           "pose " + std::to_string(s.pose) + " direction " + std::to_string(s.direction) +
               " again (first on line " + std::to_string(it->second) + ")");
    set.samples.push_back(std::move(s));
  }
  if (!have_header)
    fail(source, line_number, 0, "no header line (pose,direction,q_<joint>...,tau_<joint>...)");
  return set;
}

GravitySampleSet load_gravity_samples(const std::string& path, const GravitySampleReadOptions& options) {
  std::ifstream f(path, std::ios::binary);
  if (!f) throw GravitySampleError(path + ": cannot open");
  std::stringstream ss;
  ss << f.rdbuf();
  return parse_gravity_samples(ss.str(), path, options);
}

namespace {

std::string header_line(const GravitySampleSet& set, bool with_temperature) {
  std::string h = "pose,direction";
  for (const auto& n : set.joint_names) h += ",q_" + n;
  for (const auto& n : set.joint_names) h += ",tau_" + n;
  if (with_temperature)
    for (const auto& n : set.joint_names) h += ",temperature_" + n;
  return h + "\n";
}

std::string row_line(const GravitySample& s, bool with_temperature) {
  std::string r = std::to_string(s.pose) + "," + std::to_string(s.direction);
  for (double v : s.q_rad) r += "," + fmt9(v);
  for (double v : s.tau_Nm) r += "," + fmt9(v);
  if (with_temperature)
    for (double v : s.temperature_degC) r += "," + fmt9(v);
  return r + "\n";
}

}  // namespace

std::string gravity_samples_csv(const GravitySampleSet& set) {
  bool with_temperature = false;
  for (const auto& s : set.samples)
    if (!s.temperature_degC.empty()) with_temperature = true;
  std::string out;
  for (const auto& c : set.comments) out += "#" + c + "\n";
  out += header_line(set, with_temperature);
  for (const auto& s : set.samples) {
    GravitySample row = s;
    if (with_temperature && row.temperature_degC.empty())
      row.temperature_degC.assign(set.joint_names.size(), 0.0);
    out += row_line(row, with_temperature);
  }
  return out;
}

void append_gravity_sample(const std::string& path, const GravitySampleSet& header_source,
                           const GravitySample& sample) {
  bool empty = true;
  {
    std::ifstream probe(path, std::ios::binary | std::ios::ate);
    if (probe && probe.tellg() > 0) empty = false;
  }
  std::ofstream f(path, std::ios::binary | std::ios::app);
  if (!f) throw GravitySampleError(path + ": cannot open for appending");
  const bool with_temperature = !sample.temperature_degC.empty();
  if (empty) {
    for (const auto& c : header_source.comments) f << "#" << c << "\n";
    f << header_line(header_source, with_temperature);
  }
  f << row_line(sample, with_temperature);
  f.flush();
  if (!f) throw GravitySampleError(path + ": write failed");
}

void save_gravity_samples(const GravitySampleSet& set, const std::string& path) {
  const std::string tmp = path + ".tmp";
  {
    std::ofstream f(tmp, std::ios::binary | std::ios::trunc);
    if (!f) throw GravitySampleError(tmp + ": cannot open for writing");
    f << gravity_samples_csv(set);
    if (!f.flush()) throw GravitySampleError(tmp + ": write failed");
  }
  if (std::rename(tmp.c_str(), path.c_str()) != 0) throw GravitySampleError(path + ": cannot rename " + tmp);
}

}  // namespace airec::host
