// Fuzz target: arbitrary bytes as a gravity samples CSV (`airec calib capture` writes it;
// docs/calibration.md, "Gravity samples, CSV"). Invariants: nothing but GravitySampleError escapes the reader
// (anything else reaches std::terminate or the require below and fails the run), and its message is
// "file:line[:column]: reason"; a file that reads has, per row, one finite q and tau per joint and a
// direction of +-1, and written back reads to the same CSV.
#include <cmath>
#include <cstdint>
#include <string>

#include "calibration/gravity_samples.hpp"
#include "fuzz_harness.hpp"

using airec::fuzz::require;

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  try {
    const airec::host::GravitySampleSet set = airec::host::parse_gravity_samples(text, "fuzz.csv");
    const std::size_t n = set.joint_names.size();
    for (const auto& s : set.samples) {
      require(s.direction == 1 || s.direction == -1, "a direction of +-1");
      require(s.pose >= 0, "a pose index >= 0");
      require(s.q_rad.size() == n && s.tau_Nm.size() == n, "one q and tau per joint");
      for (std::size_t i = 0; i < n; ++i)
        require(std::isfinite(s.q_rad[i]) && std::isfinite(s.tau_Nm[i]), "finite values");
    }
    const std::string written = airec::host::gravity_samples_csv(set);
    const airec::host::GravitySampleSet again = airec::host::parse_gravity_samples(written, "again.csv");
    require(airec::host::gravity_samples_csv(again) == written, "written and read back, the same CSV");
  } catch (const airec::host::GravitySampleError& e) {
    require(std::string(e.what()).rfind("fuzz.csv:", 0) == 0, "an error starts with file:line");
  }
  return 0;
}
