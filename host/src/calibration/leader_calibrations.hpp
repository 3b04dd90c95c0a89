// Gravity calibration files given to a command that runs both leaders (`airec sim teleop --calib`, `airec
// bridge --calib`): each goes to the leader whose URDF it was made for, the left (models/leader_arm.urdf) or
// the right (models/leader_arm_right.urdf), by check_matches_arm; a file that fits neither, or two for the
// same leader, is refused.
#pragma once

#include <array>
#include <optional>
#include <string>
#include <vector>

#include "calibration/gravity_calibration.hpp"

namespace airec::host {

// The leaders' URDFs, [0] left, [1] right.
std::array<std::string, 2> leader_urdf_paths();

// Throws std::runtime_error naming the file and why.
std::array<std::optional<GravityCalibration>, 2> assign_leader_calibrations(
    const std::vector<std::string>& paths);

}  // namespace airec::host
