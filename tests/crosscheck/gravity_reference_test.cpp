// The gravity model against two independent implementations, on the shipped 8-DoF models and on random
// chains:
//  - KDL (orocos): ChainDynParam::JntToGravity on pure chains, TreeIdSolver_RNE on trees (a gripper branch);
//  - MuJoCo: qfrc_bias at zero velocity, loading the URDF itself and the shipped MJCF.
// Double must agree to 1e-9 N.m; float to its precision.
#include <gtest/gtest.h>

#include <mujoco/mujoco.h>
#include <urdf_parser/urdf_parser.h>
#include <kdl/chaindynparam.hpp>
#include <kdl/tree.hpp>
#include <kdl/treeidsolver_recursive_newton_euler.hpp>

#include <cstdio>
#include <fstream>
#include <random>
#include <string>

#include "airec/core/gravity_model.hpp"
#include "test_arms.hpp"
#include "model/urdf_arm_loader.hpp"

namespace airec {
namespace {

constexpr double kTolerance_Nm = 1e-9;

std::string read_file(const std::string& path) {
  std::ifstream in(path);
  return std::string(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
}

KDL::Frame to_kdl(const urdf::Pose& p) {
  return KDL::Frame(KDL::Rotation::Quaternion(p.rotation.x, p.rotation.y, p.rotation.z, p.rotation.w),
                    KDL::Vector(p.position.x, p.position.y, p.position.z));
}

// A KDL tree from the urdfdom model, written here (kdl_parser would pull in ROS).
void add_children(KDL::Tree& tree, const urdf::LinkConstSharedPtr& link) {
  for (const auto& child : link->child_links) {
    const urdf::JointSharedPtr& j = child->parent_joint;
    const KDL::Frame f = to_kdl(j->parent_to_joint_origin_transform);
    const KDL::Vector axis(j->axis.x, j->axis.y, j->axis.z);
    KDL::Joint joint(j->name, KDL::Joint::None);
    if (j->type == urdf::Joint::REVOLUTE || j->type == urdf::Joint::CONTINUOUS)
      joint = KDL::Joint(j->name, f.p, f.M * axis, KDL::Joint::RotAxis);
    else if (j->type == urdf::Joint::PRISMATIC)
      joint = KDL::Joint(j->name, f.p, f.M * axis, KDL::Joint::TransAxis);
    KDL::RigidBodyInertia inertia = KDL::RigidBodyInertia::Zero();
    if (child->inertial) {
      const auto& in = *child->inertial;
      inertia = KDL::RigidBodyInertia(in.mass, to_kdl(in.origin).p,
                                      KDL::RotationalInertia(in.ixx, in.iyy, in.izz, in.ixy, in.ixz, in.iyz));
    }
    tree.addSegment(KDL::Segment(child->name, joint, f, inertia), link->name);
    add_children(tree, child);
  }
}

struct KdlReference {
  KDL::Tree tree;
  std::vector<int> arm_q_index;  // tree q index of joint1..jointN
  bool is_chain = false;
  KDL::Chain chain;

  explicit KdlReference(const std::string& xml, const host::UrdfArm& arm) {
    const urdf::ModelInterfaceSharedPtr model = urdf::parseURDF(xml);
    tree = KDL::Tree(model->getRoot()->name);
    add_children(tree, model->getRoot());
    for (const auto& name : arm.joint_names) {
      for (const auto& [seg_name, element] : tree.getSegments()) {
        if (GetTreeElementSegment(element).getJoint().getName() == name)
          arm_q_index.push_back(static_cast<int>(GetTreeElementQNr(element)));
      }
    }
    // A pure chain (no branch, no joint below the last arm joint) can use ChainDynParam, the API named for
    // this.
    is_chain = tree.getNrOfJoints() == arm.joint_names.size();
    if (is_chain) {
      std::string tip =
          arm.model.joints[static_cast<std::size_t>(arm.model.joint_count - 1)].child_link.c_str();
      for (auto it = tree.getSegment(tip); !GetTreeElementChildren(it->second).empty();) {
        it = GetTreeElementChildren(it->second).front();
        tip = it->first;
      }
      tree.getChain(model->getRoot()->name, tip, chain);
    }
  }

  core::JointVec<double> gravity(const core::JointVec<double>& q) {
    core::JointVec<double> tau = core::JointVec<double>::Zero();
    const KDL::Vector g(0, 0, -9.81);
    KDL::JntArray kq(tree.getNrOfJoints()), zero(tree.getNrOfJoints()), out(tree.getNrOfJoints());
    for (std::size_t i = 0; i < arm_q_index.size(); ++i)
      kq(static_cast<unsigned>(arm_q_index[i])) = q[static_cast<int>(i)];
    if (is_chain) {
      KDL::ChainDynParam dyn(chain, g);
      KDL::JntArray cq(chain.getNrOfJoints()), ct(chain.getNrOfJoints());
      for (unsigned i = 0; i < chain.getNrOfJoints(); ++i) cq(i) = q[static_cast<int>(i)];
      EXPECT_EQ(dyn.JntToGravity(cq, ct), 0);
      for (unsigned i = 0; i < chain.getNrOfJoints(); ++i) tau[static_cast<int>(i)] = ct(i);
      return tau;
    }
    KDL::TreeIdSolver_RNE rne(tree, g);
    KDL::WrenchMap no_wrench;
    EXPECT_EQ(rne.CartToJnt(kq, zero, zero, no_wrench, out), 0);
    for (std::size_t i = 0; i < arm_q_index.size(); ++i)
      tau[static_cast<int>(i)] = out(static_cast<unsigned>(arm_q_index[i]));
    return tau;
  }
};

struct MujocoReference {
  mjModel* model = nullptr;
  mjData* data = nullptr;
  std::vector<int> qpos_adr, dof_adr;

  MujocoReference(const std::string& path, const host::UrdfArm& arm) {
    char error[1000] = "";
    model = mj_loadXML(path.c_str(), nullptr, error, sizeof error);
    EXPECT_NE(model, nullptr) << path << ": " << error;
    if (!model) return;
    data = mj_makeData(model);
    for (const auto& name : arm.joint_names) {
      const int id = mj_name2id(model, mjOBJ_JOINT, name.c_str());
      EXPECT_GE(id, 0) << name << " missing in " << path;
      qpos_adr.push_back(id >= 0 ? model->jnt_qposadr[id] : 0);
      dof_adr.push_back(id >= 0 ? model->jnt_dofadr[id] : 0);
    }
  }
  ~MujocoReference() {
    if (data) mj_deleteData(data);
    if (model) mj_deleteModel(model);
  }
  core::JointVec<double> gravity(const core::JointVec<double>& q) {
    core::JointVec<double> tau = core::JointVec<double>::Zero();
    if (!model) return tau;
    mj_resetData(model, data);  // every other joint (the gripper) at 0, zero velocity
    for (std::size_t i = 0; i < qpos_adr.size(); ++i) data->qpos[qpos_adr[i]] = q[static_cast<int>(i)];
    mj_forward(model, data);
    for (std::size_t i = 0; i < dof_adr.size(); ++i) tau[static_cast<int>(i)] = data->qfrc_bias[dof_adr[i]];
    return tau;
  }
};

void expect_near(const core::JointVec<double>& ours, const core::JointVec<double>& ref, int n,
                 const char* what, int trial) {
  for (int i = 0; i < n; ++i)
    EXPECT_NEAR(ours[i], ref[i], kTolerance_Nm) << what << ", posture " << trial << ", joint " << i + 1;
}

void check_arm(const std::string& urdf_path, const std::string& mjcf_path, std::mt19937_64& rng,
               int postures) {
  const std::string xml = read_file(urdf_path);
  const host::UrdfLoadResult loaded = host::load_urdf_arm_string(xml, urdf_path);
  ASSERT_TRUE(loaded.ok) << loaded.error;
  core::GravityModel<double> ours;
  core::GravityModel<float> ours_f;
  ASSERT_EQ(ours.configure(loaded.arm.model), core::Status::kOk);
  ASSERT_EQ(ours_f.configure(loaded.arm.model.cast<float>()), core::Status::kOk);
  const int n = loaded.arm.model.joint_count;
  KdlReference kdl(xml, loaded.arm);
  ASSERT_EQ(static_cast<int>(kdl.arm_q_index.size()), n);
  MujocoReference mj_urdf(urdf_path, loaded.arm);
  std::unique_ptr<MujocoReference> mj_mjcf;
  if (!mjcf_path.empty()) mj_mjcf = std::make_unique<MujocoReference>(mjcf_path, loaded.arm);
  const double scale = ours.torque_bound_Nm().maxCoeff();
  for (int k = 0; k < postures; ++k) {
    const core::JointVec<double> q = test::random_posture(rng, loaded.arm.model);
    core::JointVec<double> tau;
    ours.torques_Nm(q, tau);
    expect_near(tau, kdl.gravity(q), n, kdl.is_chain ? "KDL ChainDynParam" : "KDL TreeIdSolver_RNE", k);
    expect_near(tau, mj_urdf.gravity(q), n, "MuJoCo (URDF)", k);
    if (mj_mjcf) expect_near(tau, mj_mjcf->gravity(q), n, "MuJoCo (MJCF)", k);
    core::JointVec<float> tau_f;
    ours_f.torques_Nm(q.cast<float>(), tau_f);
    for (int i = 0; i < n; ++i)
      EXPECT_NEAR(static_cast<double>(tau_f[i]), tau[i], 2e-6 * scale) << "float, joint " << i;
  }
}

TEST(GravityReference, ShippedLeaderArm) {
  std::mt19937_64 rng(100);
  check_arm(AIREC_MODELS_DIR "/leader_arm.urdf", AIREC_MODELS_DIR "/leader_arm.xml", rng, 200);
}

TEST(GravityReference, ShippedFollowerArm) {
  std::mt19937_64 rng(200);
  check_arm(AIREC_MODELS_DIR "/follower_arm.urdf", AIREC_MODELS_DIR "/follower_arm.xml", rng, 200);
}

TEST(GravityReference, RandomChainsAndTrees) {
  std::mt19937_64 rng(300);
  for (int trial = 0; trial < 24; ++trial) {
    test::RandomUrdfOptions o;
    o.joint_count = 1 + trial % 8;
    o.gripper_branch = trial % 2 == 1;  // even trials: pure chains (ChainDynParam); odd: trees (RNE)
    o.fixed_links = trial % 3 != 0;
    const std::string path = ::testing::TempDir() + "airec_random_arm_" + std::to_string(trial) + ".urdf";
    std::ofstream(path) << test::random_urdf(rng, o);
    SCOPED_TRACE("random arm " + std::to_string(trial));
    check_arm(path, "", rng, 20);
    std::remove(path.c_str());
  }
}

}  // namespace
}  // namespace airec
