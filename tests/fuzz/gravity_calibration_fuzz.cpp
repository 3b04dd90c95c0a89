// Fuzz target: arbitrary bytes as a gravity calibration file (`airec calib fit` writes it;
// docs/calibration.md, "Gravity calibration file"). Invariants: nothing but std::runtime_error escapes the
// parser (anything else reaches std::terminate and fails the run), every error names the file; a file that
// parses has one link and one joint per joint name, finite non-negative masses, positive torque scales,
// non-negative Coulomb terms, and writes back to a file that parses to the same text.
#include <cmath>
#include <cstdint>
#include <stdexcept>
#include <string>

#include "calibration/gravity_calibration.hpp"
#include "fuzz_harness.hpp"

using airec::fuzz::require;

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  try {
    const airec::host::GravityCalibration c = airec::host::parse_gravity_calibration(text, "fuzz.toml");
    const std::size_t n = c.joint_names.size();
    require(n >= 1 && n <= static_cast<std::size_t>(airec::core::kMaxJoints), "1..kMaxJoints joints");
    require(c.gravity.link_count == static_cast<int>(n) && c.joints.size() == n, "one link and joint each");
    for (int k = 0; k < c.gravity.link_count; ++k) {
      const auto& link = c.gravity.links[static_cast<std::size_t>(k)];
      require(std::isfinite(link.mass_kg) && link.mass_kg >= 0.0, "a finite, non-negative mass");
      require(link.first_moment_kg_m.allFinite(), "a finite first moment");
    }
    for (const auto& t : c.joints)
      require(t.torque_scale > 0.0 && t.coulomb_Nm >= 0.0 && std::isfinite(t.offset_Nm), "torque terms");
    if (c.neutral) require(c.neutral->q_rad.size() == n && c.neutral->shc_limit_Nm.size() == n, "neutral");
    const std::string written = airec::host::gravity_calibration_toml(c);
    const airec::host::GravityCalibration again =
        airec::host::parse_gravity_calibration(written, "again.toml");
    require(airec::host::gravity_calibration_toml(again) == written, "written and read back, the same file");
  } catch (const std::runtime_error& e) {
    require(std::string(e.what()).find("toml") != std::string::npos, "an error names the file");
  }
  return 0;
}
