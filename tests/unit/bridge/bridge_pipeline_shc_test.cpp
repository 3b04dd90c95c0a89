// SHC from the bridge to the leaders (docs/bridge.md, "SHC"): the configured leader_shc when each leader
// first reports, BridgeControl SHC on/off at any time, each as a ShcCommand frame on the leader bus that the
// leader's decoder (link::decode, the one the firmware's HostLink calls) takes; and the leader's own report
// of SHC in the stats.
#include <gtest/gtest.h>

#include <vector>

#include "bridge/bridge_pipeline.hpp"
#include "bridge_test_config.hpp"
#include "bridge_test_frames.hpp"

namespace airec::host::bridge {
namespace {

using link::Arm;
using testing::control_frame;
constexpr std::uint64_t kMs = 1'000'000;

struct SentShc {
  Arm arm;
  link::ShcCommand command;
};

// A LeaderState as a leader with SHC on or off sends it.
hal::CanFrame leader_state(Arm arm, std::uint16_t seq, bool shc_on, bool ramping = false) {
  link::LeaderState s;
  s.sequence = seq;
  s.app_state = link::LeaderAppState::kRunning;
  s.shc_enabled = shc_on;
  s.shc_transitioning = ramping;
  s.position_rad.fill(0.2f);
  s.position_rad[8] = 0.5f;
  hal::CanFrame f;
  EXPECT_EQ(link::encode(arm, s, f), link::LinkStatus::kOk);
  return f;
}

// The ShcCommand frames among the pipeline's leader-bus outputs, decoded as a leader decodes them; every
// leader-bus output is either one of those or a time sync request.
std::vector<SentShc> feed(BridgePipeline& p, const hal::CanFrame& f, std::uint64_t t) {
  std::vector<OutputFrame> out;
  p.advance_to(t, [&](const OutputFrame& o, std::uint64_t) { out.push_back(o); });
  p.on_frame(Bus::kLeader, f, t);
  for (const OutputFrame& o : p.outputs()) out.push_back(o);
  p.clear_outputs();
  std::vector<SentShc> shc;
  for (const OutputFrame& o : out) {
    if (o.bus != Bus::kLeader) continue;
    bool known = false;
    for (const Arm arm : {Arm::kLeft, Arm::kRight}) {
      link::ShcCommand c;
      if (link::decode(arm, o.frame, c) == link::LinkStatus::kOk) {
        shc.push_back({arm, c});
        known = true;
      }
      link::TimeSyncRequest r;
      known = known || link::decode(arm, o.frame, r) == link::LinkStatus::kOk;
    }
    EXPECT_TRUE(known) << "leader-bus output with id " << o.frame.id;
  }
  return shc;
}

TEST(BridgePipelineShc, LeaveSendsNothingAndTheLeadersReportIsKept) {
  BridgeConfig config = testing::test_bridge_config();
  ASSERT_EQ(config.leader_shc, LeaderShc::kLeave);  // the default
  BridgePipeline p(config);
  std::uint64_t t = 0;
  for (std::uint16_t i = 1; i <= 20; ++i) {
    EXPECT_TRUE(feed(p, leader_state(Arm::kLeft, i, true, i < 10), t += kMs).empty());
    EXPECT_TRUE(feed(p, leader_state(Arm::kRight, i, false), t).empty());
  }
  const auto& left = p.stats().arms[0];
  const auto& right = p.stats().arms[1];
  EXPECT_TRUE(left.leader_state_known);
  EXPECT_TRUE(left.leader_shc_enabled);
  EXPECT_FALSE(left.leader_shc_transitioning);  // the last state's, no longer ramping
  EXPECT_FALSE(right.leader_shc_enabled);
  EXPECT_FALSE(left.shc_requested);
  EXPECT_EQ(left.shc_commands + right.shc_commands, 0u);
}

TEST(BridgePipelineShc, TheConfiguredSettingGoesToEachLeaderOnceWhenItFirstReports) {
  BridgeConfig config = testing::test_bridge_config();
  config.leader_shc = LeaderShc::kOff;
  BridgePipeline p(config);
  std::uint64_t t = 0;
  const auto first = feed(p, leader_state(Arm::kLeft, 1, true), t += kMs);
  ASSERT_EQ(first.size(), 1u);
  EXPECT_EQ(first[0].arm, Arm::kLeft);
  EXPECT_FALSE(first[0].command.enable);
  EXPECT_EQ(first[0].command.gravity_feedforward, 0xFF);  // unchanged
  EXPECT_EQ(first[0].command.joint_enable_mask, 0xFFFF);
  for (std::uint16_t i = 2; i <= 10; ++i)
    EXPECT_TRUE(feed(p, leader_state(Arm::kLeft, i, true), t += kMs).empty());
  // The right leader appears later: it gets its own.
  const auto right = feed(p, leader_state(Arm::kRight, 1, true), t += kMs);
  ASSERT_EQ(right.size(), 1u);
  EXPECT_EQ(right[0].arm, Arm::kRight);
  EXPECT_FALSE(right[0].command.enable);
  // The leaders' report follows what they say, not what was asked.
  EXPECT_TRUE(p.stats().arms[0].leader_shc_enabled);
  EXPECT_TRUE(p.stats().arms[0].shc_requested);
  EXPECT_FALSE(p.stats().arms[0].shc_requested_on);
  EXPECT_TRUE(feed(p, leader_state(Arm::kLeft, 11, false, true), t += kMs).empty());
  EXPECT_FALSE(p.stats().arms[0].leader_shc_enabled);
  EXPECT_TRUE(p.stats().arms[0].leader_shc_transitioning);
  EXPECT_EQ(p.stats().arms[0].shc_commands, 1u);
  EXPECT_EQ(p.stats().arms[1].shc_commands, 1u);
}

TEST(BridgePipelineShc, BridgeControlSwitchesTheLeadersOfItsMask) {
  BridgeConfig config = testing::test_bridge_config();
  config.leader_shc = LeaderShc::kOn;
  BridgePipeline p(config);
  std::uint64_t t = 0;
  ASSERT_EQ(feed(p, leader_state(Arm::kLeft, 1, false), t += kMs).size(), 1u);
  ASSERT_EQ(feed(p, leader_state(Arm::kRight, 1, false), t).size(), 1u);
  const auto off_right = feed(p, control_frame(link::BridgeControlCommand::kShcOff, 0b10), t += kMs);
  ASSERT_EQ(off_right.size(), 1u);
  EXPECT_EQ(off_right[0].arm, Arm::kRight);
  EXPECT_FALSE(off_right[0].command.enable);
  const auto on_both = feed(p, control_frame(link::BridgeControlCommand::kShcOn), t += kMs);
  ASSERT_EQ(on_both.size(), 2u);
  EXPECT_EQ(on_both[0].arm, Arm::kLeft);
  EXPECT_EQ(on_both[1].arm, Arm::kRight);
  EXPECT_TRUE(on_both[0].command.enable && on_both[1].command.enable);
  EXPECT_EQ(p.stats().arms[1].shc_commands, 3u);
  EXPECT_TRUE(p.stats().arms[1].shc_requested_on);
  // SHC switches never engage or disengage anything.
  EXPECT_EQ(p.stats().arms[0].engage_refused, 0u);
  EXPECT_EQ(p.safety_state(Arm::kLeft), BridgeState::kDisengaged);
}

TEST(BridgePipelineShc, AnOperatorsChoiceBeforeTheLeaderReportsIsNotOverriddenByTheConfig) {
  BridgeConfig config = testing::test_bridge_config();
  config.arms[1].enabled = false;
  config.leader_shc = LeaderShc::kOn;
  BridgePipeline p(config);
  std::uint64_t t = kMs;
  const auto off = feed(p, control_frame(link::BridgeControlCommand::kShcOff), t);
  ASSERT_EQ(off.size(), 1u);  // the disabled right arm gets nothing
  EXPECT_FALSE(off[0].command.enable);
  EXPECT_TRUE(feed(p, leader_state(Arm::kLeft, 1, true), t += kMs).empty());
  EXPECT_FALSE(p.stats().arms[0].shc_requested_on);
}

}  // namespace
}  // namespace airec::host::bridge
