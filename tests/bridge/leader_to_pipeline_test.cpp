// The leader's firmware joined to the host's bridge, in one process, with nothing between them but CAN
// frames: the firmware's LeaderApp + DxlJointBus (host::LeaderSession: sim_hal's simulated XM430 servos
// answering real Dynamixel bytes on the MuJoCo leader arm, the ninth on its gripper trigger) and its HostLink
// publishing into an in-memory CAN bus; on the bus's other port the real host::bridge::BridgePipeline, built
// from the shipped example configuration (config/bridge.toml, read by the real parser), fed every frame at
// the virtual clock's time, its leader-bus outputs (time sync requests) put back on the bus for the leader to
// answer. A perfect follower reports back what was commanded.
//
// This is the test that would have caught issue 9 item 1: the firmware sent NaN in the trigger's slot, the
// bridge maps the gripper from it, and every state was dropped (mapped_invalid) though each part passed its
// own tests.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <fstream>
#include <map>
#include <span>
#include <string>
#include <vector>

#include "airec/link/follower_link.hpp"
#include "airec/link/leader_link.hpp"
#include "airec/sim/can_bus.hpp"
#include "airec/sim/mujoco_plant.hpp"
#include "app/host_link.hpp"
#include "bridge/bridge_config.hpp"
#include "bridge/bridge_pipeline.hpp"
#include "sim/leader_session.hpp"

namespace airec::test {
namespace {

using host::bridge::BridgePipeline;
using host::bridge::BridgeState;
using host::bridge::Bus;
using host::bridge::OutputFrame;

constexpr link::Arm kArm = link::Arm::kLeft;
constexpr auto kTrigger = static_cast<std::size_t>(link::kLinkJoints - 1);  // the LeaderState's last slot
constexpr int kFollowerChannels = 9;                                        // 8 joints, then the gripper

// The operator's hand on chosen joints: a stiff spring with damping toward a target angle per joint (the
// simulated operator of sim_hal moves the end effector and leaves the trigger alone, which is not what this
// test needs). Its stiffness overpowers SHC's homing (saturated at L = 0.2 N.m) by far.
class TestHand : public sim::HandForceSource {
 public:
  void set_target(int dof, double angle_rad) { targets_[dof] = angle_rad; }
  void before_step(const sim::MujocoArmPlant& plant, std::span<double> applied_torque_Nm) override {
    const auto q = plant.joint_positions_rad();
    const auto dq = plant.joint_velocities_rad_s();
    for (const auto& [dof, target] : targets_) {
      const auto k = static_cast<std::size_t>(dof);
      applied_torque_Nm[k] += kStiffness_Nm_per_rad * (target - q[k]) - kDamping_Nm_s_per_rad * dq[k];
    }
  }

 private:
  static constexpr double kStiffness_Nm_per_rad = 3.0;
  static constexpr double kDamping_Nm_s_per_rad = 0.05;
  std::map<int, double> targets_;
};

using Link =
    firmware::HostLink<sim::CanBusPort,
                       std::remove_reference_t<decltype(std::declval<host::LeaderSession&>().app())>>;

host::bridge::BridgeConfig shipped_config() {
  return host::bridge::load_bridge_config(AIREC_SOURCE_DIR "/config/bridge.toml");
}

// config/bridge.toml with the left arm's leader configured without a trigger: `leader_has_trigger = false`
// and the four leader_* trigger keys removed from [arm.left.gripper], as the example's comment says.
host::bridge::BridgeConfig shipped_config_without_left_trigger() {
  std::ifstream in(AIREC_SOURCE_DIR "/config/bridge.toml");
  std::string text, line, section;
  int changed = 0;
  while (std::getline(in, line)) {
    if (line.starts_with("[")) section = line;
    if (section == "[arm.left.gripper]") {
      if (line.starts_with("leader_has_trigger = true")) {
        line = "leader_has_trigger = false";
        ++changed;
      } else if (line.starts_with("leader_closed_rad") || line.starts_with("leader_open_rad") ||
                 line.starts_with("leader_lower_rad") || line.starts_with("leader_upper_rad")) {
        ++changed;
        continue;
      }
    }
    text += line + "\n";
  }
  EXPECT_EQ(changed, 5) << "config/bridge.toml's [arm.left.gripper] changed shape";
  return host::bridge::parse_bridge_config(text, "bridge.toml without the left trigger");
}

struct JoinedRig {
  host::bridge::BridgeConfig config;
  host::LeaderSession session;
  sim::CanBus bus;
  sim::CanBusPort& leader_port = bus.add_port();
  sim::CanBusPort& bridge_port = bus.add_port(4096);
  Link link{leader_port, session.app(), firmware::HostLinkConfig{kArm}};
  BridgePipeline pipeline{config};
  TestHand hand;
  std::vector<link::LeaderState> states;  // every LeaderState the bridge was given, as sent
  std::vector<link::FollowerCommand> commands;
  bool follower_reports = false;  // the follower answers each command with its pose
  int follower_dof_trigger = -1;

  explicit JoinedRig(const host::LeaderSessionOptions& options = {},
                     host::bridge::BridgeConfig bridge_config = shipped_config())
      : config(std::move(bridge_config)), session(options) {
    session.plant().set_operator(&hand);
    follower_dof_trigger = session.plant().dof_of_joint("gripper_trigger");
    session.set_on_tick([this] { exchange(); });
  }

  const host::bridge::ArmBridgeConfig& arm_config() const { return config.arms[0]; }

  // The configured map, as docs/bridge.md states it, for the test's own expectations.
  double mapped_joint(int j, double leader_rad) const {
    const auto& e = arm_config().mapping.joints[static_cast<std::size_t>(j)];
    return e.sign * (leader_rad - e.leader_offset_rad) * e.scale + e.follower_offset_rad;
  }
  double mapped_gripper(double trigger_rad) const {
    const auto& g = arm_config().mapping.gripper;
    const double t =
        std::clamp((trigger_rad - g.leader_closed) / (g.leader_open - g.leader_closed), 0.0, 1.0);
    return g.follower_closed + t * (g.follower_open - g.follower_closed);
  }

  void to_pipeline(Bus from, const hal::CanFrame& f, std::uint64_t t_ns) {
    pipeline.advance_to(t_ns, [this](const OutputFrame& o, std::uint64_t) { take(o); });
    pipeline.on_frame(from, f, t_ns);
    for (const OutputFrame& o : pipeline.outputs()) take(o);
    pipeline.clear_outputs();
  }

  void take(const OutputFrame& o) {
    if (o.bus == Bus::kLeader) {
      ASSERT_TRUE(bridge_port.send(o.frame));  // time sync requests: the leader answers them next tick
    } else if (o.bus == Bus::kFollower) {
      link::FollowerCommand c;
      ASSERT_EQ(link::decode(kArm, o.frame, c), link::LinkStatus::kOk);
      commands.push_back(c);
    }
  }

  // After each leader tick: the leader's frames go to the bridge, then the follower's report of its pose.
  void exchange() {
    const std::uint64_t t_ns = session.world().now_ns();
    link.after_tick(t_ns);
    hal::ReceivedCanFrame rx;
    while (bridge_port.receive(rx)) {
      const hal::CanFrame& f = rx.frame;
      link::LeaderState s;
      if (link::decode(kArm, f, s) == link::LinkStatus::kOk) states.push_back(s);
      to_pipeline(Bus::kLeader, f, t_ns);
    }
    if (follower_reports && !commands.empty()) report_follower(commands.back().target_rad, t_ns);
  }

  void report_follower(const std::array<double, link::kFollowerChannels>& pose_rad, std::uint64_t t_ns) {
    link::FollowerState s;
    s.sequence = follower_sequence++;
    s.torque_on = true;
    s.channel_count = kFollowerChannels;
    s.position_rad = pose_rad;
    hal::CanFrame f;
    ASSERT_EQ(link::encode(kArm, s, f), link::LinkStatus::kOk);
    to_pipeline(Bus::kFollower, f, t_ns);
  }

  // The follower first reports where the last leader state maps to (it was put there by hand), then follows.
  // gripper_rad: where the follower's gripper is, if not where the leader's trigger maps to (a leader
  // without a trigger).
  void follower_at_leader_pose(double gripper_rad = std::nan("")) {
    ASSERT_FALSE(states.empty());
    std::array<double, link::kFollowerChannels> pose{};
    for (int j = 0; j < kFollowerChannels - 1; ++j)
      pose[static_cast<std::size_t>(j)] =
          mapped_joint(j, static_cast<double>(states.back().position_rad[static_cast<std::size_t>(j)]));
    pose[kFollowerChannels - 1] =
        std::isnan(gripper_rad) ? mapped_gripper(static_cast<double>(states.back().position_rad[kTrigger]))
                                : gripper_rad;
    report_follower(pose, session.world().now_ns());
    follower_reports = true;
  }

  void engage() {
    hal::CanFrame f;
    ASSERT_EQ(link::encode(link::BridgeControl{link::BridgeControlCommand::kEngage, 0b01}, f),
              link::LinkStatus::kOk);
    to_pipeline(Bus::kLeader, f, session.world().now_ns());
  }

  // Moves the hand's target for a joint linearly over `ticks`, a slow operator's motion (well under the
  // follower's velocity limits, so the command is not clipped by them).
  void move(int dof, double from_rad, double to_rad, int ticks) {
    for (int k = 1; k <= ticks; ++k) {
      hand.set_target(dof, from_rad + (to_rad - from_rad) * k / ticks);
      session.run_ticks(1);
    }
  }

  std::uint16_t follower_sequence = 0;
};

double plant_angle(host::LeaderSession& session, const std::string& joint) {
  return session.plant().joint_positions_rad()[static_cast<std::size_t>(session.plant().dof_of_joint(joint))];
}

TEST(LeaderToPipeline, EveryStateIsAcceptedAndTheJointsAndTheTriggerDriveTheFollower) {
  JoinedRig rig;
  ASSERT_TRUE(rig.pipeline.arm_enabled(kArm));
  ASSERT_EQ(rig.arm_config().mapping.joint_count, 8);
  const int joint5 = rig.session.plant().dof_of_joint("joint5");
  // The operator holds the arm where it is, trigger released.
  rig.hand.set_target(joint5, plant_angle(rig.session, "joint5"));
  rig.hand.set_target(rig.follower_dof_trigger, 0.0);
  rig.session.run_ticks(100);  // the leader's first tick waits for readings; its state is then refused

  rig.follower_at_leader_pose();
  rig.engage();
  rig.session.run_ticks(200);
  ASSERT_FALSE(rig.commands.empty());
  EXPECT_EQ(rig.pipeline.stats().arms[0].state, BridgeState::kEngaged);

  // The operator turns the forearm (joint5) by 0.3 rad over 1 s, and squeezes the trigger to 0.45 rad over
  // the next second; then holds for half a second.
  const double joint5_start_rad = plant_angle(rig.session, "joint5");
  const double gripper_start_rad = rig.commands.back().target_rad[kFollowerChannels - 1];
  const double joint5_command_start_rad = rig.commands.back().target_rad[4];
  rig.move(joint5, joint5_start_rad, joint5_start_rad + 0.3, 1000);
  rig.move(rig.follower_dof_trigger, 0.0, 0.45, 1000);
  rig.session.run_ticks(500);

  // Every LeaderState the firmware published was accepted and mapped: nothing refused, nothing dropped.
  const auto& counters = rig.pipeline.validator_counters(kArm);
  const auto& arm = rig.pipeline.stats().arms[0];
  const std::size_t running_states =
      static_cast<std::size_t>(std::count_if(rig.states.begin(), rig.states.end(), [](const auto& s) {
        return s.app_state == link::LeaderAppState::kRunning;
      }));
  EXPECT_GE(running_states, rig.states.size() - 1);  // the first tick's state may still wait for readings
  EXPECT_EQ(counters.accepted, running_states);
  EXPECT_EQ(counters.refused, rig.states.size() - running_states);
  EXPECT_EQ(counters.missed_frames, 0u);
  EXPECT_EQ(arm.leader_decode_errors, 0u);
  EXPECT_EQ(arm.mapped_invalid, 0u);
  EXPECT_EQ(arm.engage_refused, 0u);
  EXPECT_EQ(arm.state, BridgeState::kEngaged);
  EXPECT_EQ(arm.last_leader_faults & link::kFaultJointReadingRejected, 0);
  EXPECT_TRUE(arm.clock_offset_known);  // the time sync went through the leader and back
  for (const auto& s : rig.states) ASSERT_TRUE(std::isfinite(s.position_rad[kTrigger])) << s.sequence;

  // The last command follows the last state through the configured map: joint5 (channel 4) where the leader
  // turned it, and the gripper (channel 8) closed as far as the trigger was squeezed. Tolerance 2 mrad: after
  // 0.5 s of hold the safety stage's slew has long caught up (both channels move at most 1.2 rad/s against
  // limits of 3 rad/s), so what is left is the wire's resolution (1e-4 rad each way) and the hand's residual
  // motion within one tick.
  const link::FollowerCommand& last = rig.commands.back();
  const link::LeaderState& leader = rig.states.back();
  EXPECT_EQ(last.state, link::FollowerCommandState::kEngaged);
  EXPECT_EQ(last.channel_count, kFollowerChannels);
  EXPECT_NEAR(last.target_rad[4], rig.mapped_joint(4, static_cast<double>(leader.position_rad[4])), 2e-3);
  EXPECT_NEAR(last.target_rad[kFollowerChannels - 1],
              rig.mapped_gripper(static_cast<double>(leader.position_rad[kTrigger])), 2e-3);

  // The leader really moved, and the follower's channels moved with it the right way: joint5 by most of the
  // hand's 0.3 rad (SHC's homing pulls back at most L against the hand's spring: 0.2 N.m / 3 N.m/rad = 0.07
  // rad), the trigger most of the way to 0.45 rad (its friction, 0.08 N.m, costs 0.03 rad), the gripper
  // toward closed (follower_closed_rad 1.6 at leader_closed_rad 0.6: 0.45 rad maps to 1.2 rad).
  const double joint5_moved_rad = plant_angle(rig.session, "joint5") - joint5_start_rad;
  EXPECT_GT(joint5_moved_rad, 0.2);
  EXPECT_GT(last.target_rad[4] - joint5_command_start_rad, 0.2);
  EXPECT_NEAR(last.target_rad[4] - joint5_command_start_rad, joint5_moved_rad, 5e-3);
  EXPECT_GT(plant_angle(rig.session, "gripper_trigger"), 0.38);
  EXPECT_GT(last.target_rad[kFollowerChannels - 1] - gripper_start_rad, 0.9);
  EXPECT_LT(last.target_rad[kFollowerChannels - 1], rig.arm_config().mapping.gripper.follower_closed + 1e-9);
}

// SHC from the bridge to the real leader firmware: the bridge's configured leader_shc = "off" reaches the
// leader (booted with SHC on) as a ShcCommand through the CAN bus, and the leader's next states report SHC
// off; the operator's SHC on (a BridgeControl, as the `s` key makes it) turns it back on, and the leader
// reports that too.
TEST(LeaderToPipeline, TheBridgesShcCommandSwitchesTheLeaderAndItsStatesReportIt) {
  host::LeaderSessionOptions o;
  o.shc_enabled = true;
  host::bridge::BridgeConfig config = shipped_config();
  config.leader_shc = host::bridge::LeaderShc::kOff;
  JoinedRig rig(o, config);
  rig.session.run_ticks(50);
  ASSERT_GE(rig.states.size(), 10u);
  EXPECT_TRUE(rig.states.front().shc_enabled);  // as the leader booted
  const auto& arm = rig.pipeline.stats().arms[0];
  EXPECT_EQ(arm.shc_commands, 1u);  // once, when the leader first reported
  // The command went out after the first state; the leader applies it within two of its ticks.
  std::size_t first_off = rig.states.size();
  for (std::size_t i = 0; i < rig.states.size(); ++i)
    if (!rig.states[i].shc_enabled) {
      first_off = i;
      break;
    }
  EXPECT_LE(first_off, 3u);
  for (std::size_t i = first_off; i < rig.states.size(); ++i) ASSERT_FALSE(rig.states[i].shc_enabled) << i;
  EXPECT_FALSE(arm.leader_shc_enabled);  // the bridge's view of the leader's report
  EXPECT_EQ(rig.session.app().leader_core().shc().enabled(), false);

  hal::CanFrame on;
  ASSERT_EQ(link::encode(link::BridgeControl{link::BridgeControlCommand::kShcOn, 0b01}, on),
            link::LinkStatus::kOk);
  rig.to_pipeline(Bus::kLeader, on, rig.session.world().now_ns());
  const std::size_t before = rig.states.size();
  rig.session.run_ticks(5);
  ASSERT_GT(rig.states.size(), before);
  EXPECT_TRUE(rig.states.back().shc_enabled);
  EXPECT_TRUE(arm.leader_shc_enabled);
  EXPECT_EQ(arm.shc_commands, 2u);
  EXPECT_EQ(rig.pipeline.stats().arms[0].engage_refused, 0u);  // an SHC switch is no engage
}

// The trigger's servo stops answering mid-session: the firmware sends NaN in its slot and flags it, its
// joints run on (every joint in every state), and once the servo answers again every state is mapped again.
// What the bridge does with the states without a trigger reading is the bridge's (docs/bridge.md), not
// asserted here. Under Sync Read the trigger's reply is its own; under Fast Sync Read (the firmware's
// default) it is part of the one combined reply, and ArmBus drops the silent trigger from the request after 3
// lost reads (the joints held meanwhile, at their last good positions) and probes it every 20 reads.
void a_trigger_that_stops_answering(dxl::ReadMode mode) {
  host::LeaderSessionOptions o;
  o.read_mode = mode;
  JoinedRig rig(o);
  rig.hand.set_target(rig.follower_dof_trigger, 0.2);
  rig.session.run_ticks(100);
  rig.follower_at_leader_pose();
  rig.engage();
  rig.session.run_ticks(100);
  ASSERT_EQ(rig.pipeline.stats().arms[0].mapped_invalid, 0u);
  const std::size_t before = rig.states.size();
  sim::FaultConfig gone;
  gone.vanished = true;
  rig.session.bus().set_faults(kTrigger, gone);
  rig.session.run_ticks(50);  // five times the joints' limit of bad ticks in a row (AppSettings)
  // Under Fast Sync Read the reads lost before the drop send no joint (NaN: there was no reading), the first
  // states after the fault only; every other state has every joint.
  const std::size_t lost_reads_allowed = mode == dxl::ReadMode::kSyncRead ? 0 : 3;
  std::size_t states_without_joints = 0;
  for (std::size_t i = before; i < rig.states.size(); ++i) {
    const link::LeaderState& s = rig.states[i];
    if (i > before) {
      ASSERT_TRUE(std::isnan(s.position_rad[kTrigger])) << s.sequence;
    }
    ASSERT_EQ(s.app_state, link::LeaderAppState::kRunning) << s.sequence;
    bool every_joint = true;
    for (std::size_t j = 0; j < 8; ++j) every_joint = every_joint && std::isfinite(s.position_rad[j]);
    if (!every_joint) {
      ++states_without_joints;
      ASSERT_LT(i, before + lost_reads_allowed) << s.sequence;
      continue;
    }
    if (i > before) {
      ASSERT_TRUE(s.fault_flags & link::kFaultJointReadingRejected) << s.sequence;
    }
  }
  EXPECT_EQ(states_without_joints, lost_reads_allowed);
  if (mode == dxl::ReadMode::kFastSyncRead) {
    EXPECT_EQ(rig.session.joint_bus().arm_bus().statistics().drops, 1u);
    EXPECT_EQ(rig.session.app().faults().bus_read_errors, 3u);  // the reads lost before the drop
  }
  rig.session.bus().set_faults(kTrigger, {});
  // The tick that was being read when it came back; under Fast Sync Read also the probe period (20 reads).
  rig.session.run_ticks(mode == dxl::ReadMode::kSyncRead ? 2 : 22);
  const std::uint64_t accepted = rig.pipeline.validator_counters(kArm).accepted;
  const std::uint64_t invalid = rig.pipeline.stats().arms[0].mapped_invalid;
  rig.session.run_ticks(1000);
  EXPECT_EQ(rig.pipeline.validator_counters(kArm).accepted, accepted + 1000);
  EXPECT_EQ(rig.pipeline.stats().arms[0].mapped_invalid, invalid);
  EXPECT_TRUE(std::isfinite(rig.states.back().position_rad[kTrigger]));
  EXPECT_EQ(rig.states.back().app_state, link::LeaderAppState::kRunning);
  EXPECT_EQ(rig.session.app().faults().rejected_joint_mask, 0u);  // no joint's reading was ever refused
  // Engaged again (if the bridge held meanwhile, through its ramp: 0.3 rad/s, and the trigger moved at most
  // the hand's friction band, 0.03 rad, so 1 s is plenty), the gripper following the trigger.
  EXPECT_EQ(rig.pipeline.stats().arms[0].state, BridgeState::kEngaged);
  EXPECT_NEAR(rig.commands.back().target_rad[kFollowerChannels - 1],
              rig.mapped_gripper(static_cast<double>(rig.states.back().position_rad[kTrigger])), 2e-3);
}

TEST(LeaderToPipeline, ATriggerThatStopsAnsweringIsFlaggedTheJointsRunOnAndItsReturnIsMappedAgain) {
  a_trigger_that_stops_answering(dxl::ReadMode::kSyncRead);
}

TEST(LeaderToPipeline, ATriggerThatStopsAnsweringUnderFastSyncReadIsDroppedTheJointsRunOnAndItComesBack) {
  a_trigger_that_stops_answering(dxl::ReadMode::kFastSyncRead);
}

// A leader without a trigger servo (has_trigger false: NaN in slot 8) and the bridge configured so
// (leader_has_trigger = false for its arm): every state accepted, the joints mapped, and the follower's
// gripper held where the follower reported it at engage (docs/bridge.md), whatever the leader does.
TEST(LeaderToPipeline, ALeaderWithoutATriggerIsMappedWhenTheBridgeIsConfiguredSoAndTheGripperHolds) {
  host::LeaderSessionOptions o;
  o.has_trigger = false;
  JoinedRig rig(o, shipped_config_without_left_trigger());
  ASSERT_FALSE(rig.arm_config().leader.has_trigger);
  const int joint5 = rig.session.plant().dof_of_joint("joint5");
  rig.hand.set_target(joint5, plant_angle(rig.session, "joint5"));
  rig.hand.set_target(rig.follower_dof_trigger, 0.0);
  rig.session.run_ticks(100);
  // The follower's gripper somewhere neither open nor closed, so that holding it is told from mapping it.
  constexpr double kFollowerGripper_rad = 0.7;
  rig.follower_at_leader_pose(kFollowerGripper_rad);
  rig.engage();
  rig.session.run_ticks(200);
  EXPECT_EQ(rig.pipeline.stats().arms[0].state, BridgeState::kEngaged);
  const double joint5_start_rad = plant_angle(rig.session, "joint5");
  const double joint5_command_start_rad = rig.commands.back().target_rad[4];
  const std::size_t first_command = rig.commands.size();
  rig.move(joint5, joint5_start_rad, joint5_start_rad + 0.3, 1000);
  // The unread trigger servo is squeezed too: it must make no difference.
  rig.move(rig.follower_dof_trigger, 0.0, 0.45, 500);
  rig.session.run_ticks(500);

  const auto& counters = rig.pipeline.validator_counters(kArm);
  const auto& arm = rig.pipeline.stats().arms[0];
  const std::size_t running_states =
      static_cast<std::size_t>(std::count_if(rig.states.begin(), rig.states.end(), [](const auto& s) {
        return s.app_state == link::LeaderAppState::kRunning;
      }));
  EXPECT_GE(running_states, rig.states.size() - 1);
  EXPECT_EQ(counters.accepted, running_states);
  EXPECT_EQ(counters.refused, rig.states.size() - running_states);
  EXPECT_EQ(arm.mapped_invalid, 0u);
  EXPECT_EQ(arm.engage_refused, 0u);
  EXPECT_EQ(arm.state, BridgeState::kEngaged);
  for (const auto& s : rig.states) ASSERT_TRUE(std::isnan(s.position_rad[kTrigger])) << s.sequence;
  // The joints follow the leader through the map (tolerance as in the test with a trigger).
  const link::FollowerCommand& last = rig.commands.back();
  EXPECT_EQ(last.state, link::FollowerCommandState::kEngaged);
  EXPECT_NEAR(last.target_rad[4], rig.mapped_joint(4, static_cast<double>(rig.states.back().position_rad[4])),
              2e-3);
  EXPECT_GT(last.target_rad[4] - joint5_command_start_rad, 0.2);
  // The gripper held its own pose in every command, through the joint's motion and the trigger's.
  ASSERT_LT(first_command, rig.commands.size());
  for (std::size_t i = 0; i < rig.commands.size(); ++i)
    ASSERT_NEAR(rig.commands[i].target_rad[kFollowerChannels - 1], kFollowerGripper_rad, 1e-4) << i;
}

// The negative: the same leader without a trigger and the bridge left at the shipped leader_has_trigger =
// true. Its NaN in slot 8 fails the trigger's check, so every state is dropped and the arm never engages:
// the configuration is what makes the test above work.
TEST(LeaderToPipeline, ALeaderWithoutATriggerIsDroppedWhenTheBridgeExpectsOne) {
  host::LeaderSessionOptions o;
  o.has_trigger = false;
  JoinedRig rig(o);
  ASSERT_TRUE(rig.arm_config().leader.has_trigger);
  rig.session.run_ticks(100);
  rig.follower_at_leader_pose(0.7);
  rig.engage();
  rig.session.run_ticks(500);
  const auto& counters = rig.pipeline.validator_counters(kArm);
  const auto& arm = rig.pipeline.stats().arms[0];
  ASSERT_GT(rig.states.size(), 500u);
  // Every state refused by the validator or, if accepted, not mapped: none reaches the follower.
  EXPECT_EQ(counters.refused + arm.mapped_invalid, rig.states.size());
  EXPECT_NE(arm.state, BridgeState::kEngaged);
  for (const auto& c : rig.commands) ASSERT_NE(c.state, link::FollowerCommandState::kEngaged);
}

}  // namespace
}  // namespace airec::test
