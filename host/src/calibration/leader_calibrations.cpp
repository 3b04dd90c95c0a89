#include "calibration/leader_calibrations.hpp"

#include <stdexcept>

#include "model/urdf_arm_loader.hpp"

namespace airec::host {

std::array<std::string, 2> leader_urdf_paths() {
  return {std::string(AIREC_MODELS_DIR) + "/leader_arm.urdf",
          std::string(AIREC_MODELS_DIR) + "/leader_arm_right.urdf"};
}

std::array<std::optional<GravityCalibration>, 2> assign_leader_calibrations(
    const std::vector<std::string>& paths) {
  std::array<std::optional<GravityCalibration>, 2> out{};
  if (paths.empty()) return out;
  const std::array<std::string, 2> urdfs = leader_urdf_paths();
  std::array<UrdfArm, 2> arms;
  for (std::size_t a = 0; a < 2; ++a) {
    UrdfLoadResult r = load_urdf_arm_file(urdfs[a]);
    if (!r.ok) throw std::runtime_error(r.error);
    arms[a] = std::move(r.arm);
  }
  std::array<std::string, 2> from{};
  for (const std::string& path : paths) {
    GravityCalibration c = load_gravity_calibration(path);
    std::string why;
    bool placed = false;
    for (std::size_t a = 0; a < 2 && !placed; ++a) {
      try {
        check_matches_arm(c, arms[a], path);
      } catch (const std::exception& e) {
        if (a == 0) why = e.what();
        continue;
      }
      if (out[a])
        throw std::runtime_error(path + " and " + from[a] + " are both for the " +
                                 (a == 0 ? "left" : "right") + " leader");
      out[a] = std::move(c);
      from[a] = path;
      placed = true;
    }
    if (!placed)
      throw std::runtime_error(why + "; it fits neither leader (" + urdfs[0] + ", " + urdfs[1] + ")");
  }
  return out;
}

}  // namespace airec::host
