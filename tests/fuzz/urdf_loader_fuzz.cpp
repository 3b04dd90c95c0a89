// Fuzz target: arbitrary bytes as a URDF. The loader must either refuse them with a message or produce an arm
// model the core accepts (1..8 joints, unit axes, finite values, ordered limits) - never crash, hang or
// throw.
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <string>

#include "airec/core/gravity_model.hpp"
#include "fuzz_harness.hpp"
#include "model/urdf_arm_loader.hpp"

using airec::fuzz::require;

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size > 64 * 1024) return 0;
  const std::string xml(reinterpret_cast<const char*>(data), size);
  const airec::host::UrdfLoadResult r = airec::host::load_urdf_arm_string(xml, "fuzz.urdf");
  if (!r.ok) {
    require(!r.error.empty(), "a refusal says why");
    return 0;
  }
  const auto& m = r.arm.model;
  require(m.joint_count >= 1 && m.joint_count <= airec::core::kMaxJoints, "joint count in range");
  airec::core::GravityModel<double> g;
  require(g.configure(m) == airec::core::Status::kOk, "the core accepts what the loader accepted");
  airec::core::JointVec<double> q = airec::core::JointVec<double>::Zero(), tau;
  for (int i = 0; i < m.joint_count; ++i) {
    const auto& j = m.joints[static_cast<std::size_t>(i)];
    require(std::fabs(j.axis.norm() - 1.0) < 1e-9, "unit axis");
    q[i] = 0.5 * (j.lower_rad + j.upper_rad);
  }
  g.torques_Nm(q, tau);
  return 0;
}
