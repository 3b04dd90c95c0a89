// The leaders' SHC limits from a gravity calibration (`airec bridge --calib`, docs/bridge.md): a LimitsUpdate
// to an arm's leader when it first reports, once, decoded as the leader's HostLink decodes it; none for an
// arm without limits; limits beyond the wire's range refused by the configuration's rules.
#include <gtest/gtest.h>

#include <vector>

#include "bridge/bridge_pipeline.hpp"
#include "bridge_test_config.hpp"

namespace airec::host::bridge {
namespace {

using link::Arm;
constexpr std::uint64_t kMs = 1'000'000;

hal::CanFrame leader_state(Arm arm, std::uint16_t seq) {
  link::LeaderState s;
  s.sequence = seq;
  s.app_state = link::LeaderAppState::kRunning;
  s.shc_enabled = true;
  s.position_rad.fill(0.2f);
  s.position_rad[8] = 0.5f;
  hal::CanFrame f;
  EXPECT_EQ(link::encode(arm, s, f), link::LinkStatus::kOk);
  return f;
}

struct SentLimits {
  Arm arm;
  link::LimitsUpdate limits;
};

std::vector<SentLimits> feed(BridgePipeline& p, const hal::CanFrame& f, std::uint64_t t) {
  std::vector<OutputFrame> out;
  p.advance_to(t, [&](const OutputFrame& o, std::uint64_t) { out.push_back(o); });
  p.on_frame(Bus::kLeader, f, t);
  for (const OutputFrame& o : p.outputs()) out.push_back(o);
  p.clear_outputs();
  std::vector<SentLimits> sent;
  for (const OutputFrame& o : out) {
    if (o.bus != Bus::kLeader) continue;
    for (const Arm arm : {Arm::kLeft, Arm::kRight}) {
      link::LimitsUpdate l;
      if (link::decode(arm, o.frame, l) == link::LinkStatus::kOk) sent.push_back({arm, l});
    }
  }
  return sent;
}

TEST(BridgePipelineLimits, TheCalibrationsLimitsGoToTheirLeaderOnceWhenItFirstReports) {
  BridgeConfig config = testing::test_bridge_config();
  link::LimitsUpdate limits{};
  for (std::size_t j = 0; j < limits.limit_Nm.size(); ++j)
    limits.limit_Nm[j] = 0.205f + 0.01f * static_cast<float>(j);
  config.arms[1].leader_limits = limits;  // the right leader only
  BridgePipeline p(config);
  std::uint64_t t = 0;
  EXPECT_TRUE(feed(p, leader_state(Arm::kLeft, 1), t += kMs).empty());
  const auto first = feed(p, leader_state(Arm::kRight, 1), t += kMs);
  ASSERT_EQ(first.size(), 1u);
  EXPECT_EQ(first[0].arm, Arm::kRight);
  for (std::size_t j = 0; j < limits.limit_Nm.size(); ++j)
    EXPECT_NEAR(first[0].limits.limit_Nm[j], limits.limit_Nm[j], link::kLimitPerLsb_Nm) << j;
  for (std::uint16_t i = 2; i <= 10; ++i) {
    EXPECT_TRUE(feed(p, leader_state(Arm::kRight, i), t += kMs).empty());
    EXPECT_TRUE(feed(p, leader_state(Arm::kLeft, i), t).empty());
  }
  EXPECT_EQ(p.stats().arms[1].limits_updates, 1u);
  EXPECT_EQ(p.stats().arms[0].limits_updates, 0u);
}

TEST(BridgePipelineLimits, LimitsBeyondTheWiresRangeAreRefused) {
  BridgeConfig config = testing::test_bridge_config();
  link::LimitsUpdate limits{};
  limits.limit_Nm.fill(0.2f);
  limits.limit_Nm[3] = 7.3f;  // an XM540's stall torque: beyond the LimitsUpdate's 6.5535 N.m
  config.arms[0].leader_limits = limits;
  try {
    BridgePipeline p(config);
    FAIL() << "accepted";
  } catch (const BridgeConfigError& e) {
    EXPECT_EQ(e.key(), "arm.left.leader_limits[3]");
  }
}

}  // namespace
}  // namespace airec::host::bridge
