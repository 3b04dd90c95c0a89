// The follower registry: every kind the configuration knows has a backend; an unknown kind is refused with
// a message naming the known ones (the parser's message too); a kind's factory makes its sinks.
#include "bridge/follower_registry.hpp"

#include <gtest/gtest.h>

#include <stdexcept>
#include <string>

#include "bridge/sim_follower.hpp"
#include "bridge_test_config.hpp"

namespace airec::host::bridge {
namespace {

TEST(FollowerRegistry, AnUnknownKindFailsNamingTheKnownOnes) {
  const BridgeConfig config = testing::test_bridge_config();
  EXPECT_EQ(find_follower_backend("canopen"), nullptr);
  try {
    make_follower_sinks("canopen", FollowerContext{config, "follower"});
    FAIL() << "an unknown follower kind was accepted";
  } catch (const std::invalid_argument& e) {
    EXPECT_EQ(std::string(e.what()),
              "\"canopen\" is not a follower kind; use \"can\", \"dynamixel\" or \"sim\"");
  }
  // The configuration's parser refuses it with the same words, at its key.
  try {
    parse_bridge_config("[follower]\nkind = \"canopen\"\n", "t.toml");
    FAIL() << "the parser accepted an unknown follower kind";
  } catch (const BridgeConfigError& e) {
    EXPECT_NE(std::string(e.what()).find(
                  "\"canopen\" is not a follower kind; use \"can\", \"dynamixel\" or \"sim\""),
              std::string::npos)
        << e.what();
  }
}

TEST(FollowerRegistry, EveryKindHasOneBackendAndTheSimulatedOneIsMadeFromTheConfig) {
  for (const auto& [kind, id] :
       {std::pair{"can", FollowerKind::kCan}, std::pair{"dynamixel", FollowerKind::kDynamixel},
        std::pair{"sim", FollowerKind::kSim}}) {
    const FollowerBackend* b = find_follower_backend(kind);
    ASSERT_NE(b, nullptr) << kind;
    EXPECT_EQ(b->id, id) << kind;
  }
  EXPECT_EQ(follower_backends().size(), 3u);
  BridgeConfig config = testing::test_bridge_config();
  config.follower = FollowerKind::kSim;
  const FollowerSinks sinks = make_follower_sinks(FollowerContext{config, "simfollower"});
  ASSERT_EQ(sinks.size(), 1u);
  EXPECT_EQ(sinks[0]->name(), "simfollower");
  EXPECT_NE(dynamic_cast<const SimFollowerSink*>(sinks[0].get()), nullptr);
  // A Dynamixel follower whose serial port does not exist fails with the port's error.
  config.follower = FollowerKind::kDynamixel;
  config.arms[0] = testing::dynamixel_follower_arm_config();
  config.arms[0].dynamixel.device = "/nonexistent/ttyUSB9";
  config.arms[1].enabled = false;
  EXPECT_THROW(make_follower_sinks(FollowerContext{config, "dynamixel"}), std::runtime_error);
}

}  // namespace
}  // namespace airec::host::bridge
