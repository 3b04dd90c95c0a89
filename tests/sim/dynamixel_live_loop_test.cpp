// `[follower] kind = "dynamixel"` live, as `airec bridge` runs it (issue 9, item 2): the real BridgeLoop
// thread on the real clock, the DynamixelFollower on the host's SerialPort and HostClock, and behind a
// pseudo- terminal sim_hal's simulated XM servos answering the bytes (a peer thread: what the bridge writes
// to the pty goes into a SimServoBus, the servos' answers come back). The simulated World runs on real time
// (the peer advances it to the elapsed monotonic time), so the servos' Bus Watchdog runs on real time too.
// Leader states come in through an in-memory CAN channel. The session: disengaged (no Goal Position written,
// D2), engage, follow, a local e-stop (the Goal Positions hold), stop() returns promptly, and once the bridge
// stops writing the servos' Bus Watchdog stops them.
#include <gtest/gtest.h>
#include <pty.h>
#include <sys/select.h>
#include <unistd.h>

#include <array>
#include <atomic>
#include <chrono>
#include <cmath>
#include <memory>
#include <thread>
#include <vector>

#include "airec/dxl/packet.hpp"
#include "airec/dxl/receiver.hpp"
#include "airec/sim/servo.hpp"
#include "airec/sim/servo_bus.hpp"
#include "airec/sim/world.hpp"
#include "bridge/bridge_loop.hpp"
#include "bridge/dynamixel_follower.hpp"
#include "bridge_test_config.hpp"
#include "can_bus_pair.hpp"
#include "dxl/serial_port.hpp"
#include "inertia_plant.hpp"

namespace airec::host::bridge {
namespace {

constexpr std::size_t kServos = 4;

// The servos behind the pty. Everything the test reads is published through atomics.
class PtyServoPeer {
 public:
  PtyServoPeer() {
    char name[128];
    if (openpty(&master_, &slave_, name, nullptr, nullptr) == 0) path_ = name;
    const double start[kServos] = {0.3, -0.3, 0.5, 0.2};
    for (std::size_t i = 0; i < kServos; ++i) {
      plant_.motors()[i].position_rad = start[i];
      sim::SimServoConfig sc;
      sc.id = static_cast<std::uint8_t>(i + 1);
      servos_.push_back(std::make_unique<sim::SimServo>(sc));
      EXPECT_TRUE(world_.attach(*servos_.back(), i));
      bus_.attach(*servos_.back());
    }
    publish();
    start_ns_ = monotonic_now_ns();
    thread_ = std::thread([this] { serve(); });
  }
  ~PtyServoPeer() {
    stop_ = true;
    thread_.join();
    ::close(master_);
    ::close(slave_);
  }
  const std::string& path() const { return path_; }

  std::atomic<std::int32_t> goal_ticks_id1{0};
  std::atomic<std::uint64_t> sync_writes{0};
  std::atomic<int> watchdogs_expired{0};
  std::atomic<int> torques_on{0};

 private:
  void publish() {
    goal_ticks_id1 = static_cast<std::int32_t>(servos_[0]->register_value(dxl::xm::kGoalPosition));
    int expired = 0, torque = 0;
    for (const auto& s : servos_) {
      expired += s->bus_watchdog_expired() ? 1 : 0;
      torque += s->torque_enabled() ? 1 : 0;
    }
    watchdogs_expired = expired;
    torques_on = torque;
  }
  // The World follows real time (never back: a transaction already moved it by its wire time), except the
  // time this thread itself was starved (a gap of more than 20 ms between its 1 ms polls, on a loaded
  // machine): that is not charged, or the bridge's packets waiting in the pty meanwhile would be taken late
  // and the Bus Watchdog would trip for a silence that was the peer's, not the bridge's.
  void catch_up() {
    const std::uint64_t now_ns = monotonic_now_ns();
    if (last_poll_ns_ != 0 && now_ns - last_poll_ns_ > kPeerStarved_ns)
      uncharged_ns_ += now_ns - last_poll_ns_ - 1'000'000;
    last_poll_ns_ = now_ns;
    const std::uint64_t elapsed_ns = now_ns - start_ns_ - uncharged_ns_;
    if (elapsed_ns > world_.now_ns()) world_.advance_to(elapsed_ns);
  }
  static constexpr std::uint64_t kPeerStarved_ns = 20'000'000;
  std::uint64_t last_poll_ns_ = 0;
  std::uint64_t uncharged_ns_ = 0;
  void serve() {
    std::array<std::uint8_t, 512> in{};
    while (!stop_) {
      fd_set set;
      FD_ZERO(&set);
      FD_SET(master_, &set);
      timeval tv{0, 1000};
      const int ready = select(master_ + 1, &set, nullptr, nullptr, &tv);
      catch_up();
      if (ready > 0) {
        const ssize_t n = ::read(master_, in.data(), in.size());
        for (ssize_t i = 0; i < n; ++i)
          for (auto e = request_rx_.push_byte(in[static_cast<std::size_t>(i)]); e != dxl::RxEvent::kNone;
               e = request_rx_.poll())
            if (e == dxl::RxEvent::kPacketReady) answer(request_rx_.packet());
      }
      publish();
    }
  }
  void answer(std::span<const std::uint8_t> packet) {
    if (packet.size() > 7 && packet[7] == static_cast<std::uint8_t>(dxl::Instruction::kSyncWrite))
      ++sync_writes;
    bus_.send(packet);
    const std::size_t pending = bus_.pending_bytes();
    if (pending == 0) return;
    if (answers_.size() < pending) answers_.resize(pending);
    bus_.receive(std::span<std::uint8_t>(answers_.data(), pending), UINT64_MAX);
    if (::write(master_, answers_.data(), pending) < 0) perror("pty write");
  }

  sim::testing::InertiaPlant plant_{kServos, 0.002, 0.05};
  sim::World world_{plant_};
  sim::SimServoBus bus_{world_};
  std::vector<std::unique_ptr<sim::SimServo>> servos_;
  dxl::Receiver request_rx_{};
  std::vector<std::uint8_t> answers_;
  int master_ = -1, slave_ = -1;
  std::string path_;
  std::uint64_t start_ns_ = 0;
  std::atomic<bool> stop_{false};
  std::thread thread_;
};

std::int32_t ticks(double rad) {
  return core::rad_to_ticks(kFollowerServoAngles, rad);
}

TEST(DynamixelLiveLoop, EngagesFollowsEstopHoldsStopsPromptlyAndTheWatchdogStopsTheServos) {
  PtyServoPeer peer;
  ASSERT_FALSE(peer.path().empty());
  BridgeConfig config = testing::test_bridge_config();
  config.follower = FollowerKind::kDynamixel;
  config.arms[0] = testing::dynamixel_follower_arm_config();
  config.arms[1].enabled = false;
  BridgePipeline pipeline(config);

  SerialPort port;
  ASSERT_TRUE(port.open(peer.path(), 4000000)) << port.error();
  HostClock clock;
  // A 50 ms reply timeout instead of 5 ms: the peer is a thread of this process on a loaded machine.
  DynamixelFollower<SerialPort, HostClock> follower(port, clock, link::Arm::kLeft, config.arms[0],
                                                    "dynamixel", 50, 50'000'000);
  try {
    follower.open();
  } catch (const std::exception& e) {
    FAIL() << e.what();
  }
  const std::int32_t goal_at_bring_up = peer.goal_ticks_id1.load();
  EXPECT_NEAR(goal_at_bring_up, ticks(0.3), 3);  // Goal := Present at bring-up
  EXPECT_EQ(peer.torques_on.load(), 4);

  testing::CanBusPair leader_link("can0", "leader-sim");
  FollowerSink* followers[] = {&follower};
  BridgeLoop loop(pipeline, leader_link.a(), followers, nullptr, config.period_s);
  std::atomic<bool> stop{false};
  std::thread bridge([&] { loop.run(stop); });

  // The leader: joint 0 at 0.32 for 0.3 s, then to 0.42 at 0.125 rad/s (below the engage ramp's 0.3 rad/s);
  // joint 1 at 0.42 (the follower's 0.4 plus the bumpless ramp's work), the trigger at a quarter (gripper
  // 0.2).
  auto joint0 = [](int tick) { return 0.32 + 0.125e-3 * std::clamp(tick - 300, 0, 800); };
  auto& leaders = leader_link.b();
  const auto start = std::chrono::steady_clock::now();
  std::int32_t goal_before_engage = 0, goal_at_estop = 0, goal_held = 0;
  std::uint64_t writes_before_engage = 0;
  for (int tick = 0; tick < 1900; ++tick) {
    std::this_thread::sleep_until(start + std::chrono::microseconds(1000 * tick));
    link::LeaderState s;
    s.sequence = static_cast<std::uint16_t>(tick + 1);
    s.leader_time_us = static_cast<std::uint32_t>(loop.now_ns() / 1000);
    s.app_state = link::LeaderAppState::kRunning;
    s.position_rad.fill(0.0f);
    s.position_rad[0] = static_cast<float>(joint0(tick));
    s.position_rad[1] = 0.42f;
    s.position_rad[8] = 0.25f;
    hal::CanFrame f;
    ASSERT_EQ(link::encode(link::Arm::kLeft, s, f), link::LinkStatus::kOk);
    ASSERT_TRUE(leaders.send(f));
    ReceivedCanFrame rx;
    while (leaders.receive(rx)) {
    }  // time sync requests: this leader does not answer them
    if (tick == 200) {
      // 0.2 s disengaged: commands went out, but not one Goal Position (D2), and the servos hold.
      writes_before_engage = peer.sync_writes.load();
      goal_before_engage = peer.goal_ticks_id1.load();
      loop.request_engage();
    }
    if (tick == 1500) {
      goal_at_estop = peer.goal_ticks_id1.load();
      loop.request_estop();
    }
    if (tick == 1850) goal_held = peer.goal_ticks_id1.load();
  }
  const std::int32_t goal_at_end = peer.goal_ticks_id1.load();
  const auto stop_asked = std::chrono::steady_clock::now();
  stop = true;
  bridge.join();
  const auto stop_took = std::chrono::steady_clock::now() - stop_asked;

  EXPECT_EQ(writes_before_engage, 0u);
  EXPECT_EQ(goal_before_engage, goal_at_bring_up);
  EXPECT_GT(follower.dxl_counters().disengaged_commands, 100u);
  // Engaged, it followed: by 1.5 s the leader was at 0.42 (since 1.1 s: time for the ramp to finish even if
  // this machine's load caused a staleness hold), and the Goal Position with it.
  EXPECT_GT(peer.sync_writes.load(), 300u);
  EXPECT_NEAR(goal_at_estop, ticks(0.42), ticks(0.42) - ticks(0.40));
  // The e-stop: the goal comes to rest within the deceleration (< 20 ms) and then holds, whatever the leader.
  EXPECT_EQ(goal_held, goal_at_end);
  // Near where it was when the e-stop was asked: the loop takes the request at its next wake, and on this
  // loaded machine the peer's published goal can be tens of ms old (0.03 rad at the ramp's 0.3 rad/s).
  EXPECT_NEAR(goal_held, goal_at_estop, ticks(0.43) - ticks(0.40));
  EXPECT_EQ(pipeline.stats().arms[0].state, BridgeState::kEstop);
  // The follower's reports were healthy all along (D3): torque on, no fault.
  EXPECT_EQ(follower.dxl_counters().health_faults, 0u)
      << follower.dxl_counters().pose_reads << " reads, " << follower.dxl_counters().incomplete_pose_reads
      << " incomplete, " << follower.dxl_counters().incomplete_health_reads << " health reads incomplete";
  EXPECT_GT(pipeline.stats().arms[0].follower_states, 10u);
  // stop() is seen within the loop's 10 ms wake bound; 500 ms covers a pose read in progress (two 50 ms
  // reply timeouts at worst) on a loaded machine.
  EXPECT_LT(std::chrono::duration_cast<std::chrono::milliseconds>(stop_took).count(), 500);

  // The bridge no longer writes: within the 100 ms Bus Watchdog (+ margin for the peer thread) every servo
  // stops on its own, torque still on.
  const auto quiet = std::chrono::steady_clock::now();
  while (peer.watchdogs_expired.load() < 4 &&
         std::chrono::steady_clock::now() - quiet < std::chrono::seconds(1))
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  EXPECT_EQ(peer.watchdogs_expired.load(), 4);
  EXPECT_LT(
      std::chrono::duration_cast<std::chrono::milliseconds>(std::chrono::steady_clock::now() - quiet).count(),
      400);
}

}  // namespace
}  // namespace airec::host::bridge
