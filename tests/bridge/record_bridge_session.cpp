// Records a bridge session without CAN hardware: the real BridgeLoop on its own thread, the leaders played
// by this program through an in-memory CAN link (states of every enabled arm at the config's rate, answers to
// time sync, an engage, an e-stop and its reset, one garbled frame), the simulated follower — the config must
// say follower kind "sim" — and the log written by CandumpLogWriter exactly as `airec bridge --log` writes
// it. tests/bridge/bridge_replay_cli_test.sh then replays the log with the airec binary. Usage:
// record_bridge_session CONFIG.toml OUT.log SECONDS
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <exception>
#include <fstream>
#include <iterator>
#include <string>
#include <thread>

#include "bridge/bridge_config.hpp"
#include "bridge/bridge_loop.hpp"
#include "bridge/bridge_replay.hpp"
#include "bridge/candump_log.hpp"
#include "bridge/sim_follower.hpp"
#include "can_bus_pair.hpp"

using namespace airec;
using namespace airec::host::bridge;

int main(int argc, char** argv) {
  if (argc != 4) {
    std::fprintf(stderr, "usage: %s CONFIG.toml OUT.log SECONDS\n", argv[0]);
    return 2;
  }
  try {
    const BridgeConfig config = load_bridge_config(argv[1]);
    if (config.follower != FollowerKind::kSim) {
      std::fprintf(stderr, "record_bridge_session: the config's follower kind must be \"sim\"\n");
      return 2;
    }
    const double seconds = std::atof(argv[3]);
    const auto names = log_interface_names(config);
    BridgePipeline pipeline(config);
    testing::CanBusPair link(names[0], "leaders");
    SimFollowerSink follower(sim_follower_config_for(config), monotonic_now_ns, names[1]);
    CandumpLogWriter writer(argv[2], {names[0], names[1], names[2]});
    std::ifstream file(argv[1], std::ios::binary);
    const std::string bytes((std::istreambuf_iterator<char>(file)), std::istreambuf_iterator<char>());
    // The session record, as `airec bridge --log` writes it.
    CandumpRecorder recorder(writer, SessionRecord{config.engage_on_start, config_identity(bytes)});
    FollowerSink* followers[] = {&follower};
    BridgeLoop loop(pipeline, link.a(), followers, &recorder, config.period_s);
    std::atomic<bool> stop{false};
    std::thread bridge([&] { loop.run(stop); });

    auto send = [&](const hal::CanFrame& f) {
      testing::CanBusPair::send_without_loss(link.b(), link.a(), f);
    };
    const int ticks = static_cast<int>(seconds / config.period_s);
    const auto start = std::chrono::steady_clock::now();
    for (int tick = 0; tick < ticks; ++tick) {
      std::this_thread::sleep_until(start + std::chrono::duration<double>(tick * config.period_s));
      const auto host_us = static_cast<std::uint32_t>(loop.now_ns() / 1000);
      hal::CanFrame f;
      for (std::size_t k = 0; k < 2; ++k) {
        const ArmBridgeConfig& arm = config.arms[k];
        if (!arm.enabled) continue;
        link::LeaderState s;
        s.sequence = static_cast<std::uint16_t>(tick + 1);
        s.leader_time_us = host_us + 1'000'000;  // the leader's clock is 1 s ahead
        s.app_state = link::LeaderAppState::kRunning;
        for (int j = 0; j < arm.leader.joint_count; ++j) {
          const auto i = static_cast<std::size_t>(j);
          const double mid = 0.5 * (arm.leader.lower_rad[i] + arm.leader.upper_rad[i]);
          s.position_rad[i] = static_cast<float>(mid + 0.1 * std::sin(0.002 * tick + j));
        }
        const auto& g = arm.mapping.gripper;
        s.position_rad[8] = static_cast<float>(0.5 * (g.leader_closed + g.leader_open));
        if (link::encode(arm.arm, s, f) != link::LinkStatus::kOk)
          throw std::runtime_error("state out of range");
        if (tick == ticks / 2) f.data[0] = 0x7F;  // one frame of an unknown protocol version: refused, logged
        send(f);
      }
      ReceivedCanFrame rx;
      while (link.b().receive(rx))
        for (const link::Arm arm : {link::Arm::kLeft, link::Arm::kRight}) {
          link::TimeSyncRequest req;
          hal::CanFrame reply;
          if (link::decode(arm, rx.frame, req) == link::LinkStatus::kOk &&
              link::encode(arm, link::TimeSyncReply{req.host_time_us, host_us + 1'000'000}, reply) ==
                  link::LinkStatus::kOk)
            send(reply);
        }
      // An operator's pedal on the leader bus: engage, later an e-stop, its reset and a new engage.
      if (tick == ticks / 10 || tick == 8 * ticks / 10) {
        link::encode(link::BridgeControl{link::BridgeControlCommand::kEngage, 0b11}, f);
        send(f);
      }
      if (tick == 6 * ticks / 10 || tick == 7 * ticks / 10) {
        link::encode(link::Estop{tick == 6 * ticks / 10, static_cast<std::uint16_t>(tick)}, f);
        send(f);
      }
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
    stop = true;
    bridge.join();
    writer.close();
    const auto& s = pipeline.stats();
    std::printf(
        "record_bridge_session: %llu frames logged (%llu dropped); commands left %llu right %llu; "
        "e-stops %llu\n",
        static_cast<unsigned long long>(writer.written()), static_cast<unsigned long long>(writer.dropped()),
        static_cast<unsigned long long>(s.arms[0].commands_sent),
        static_cast<unsigned long long>(s.arms[1].commands_sent), static_cast<unsigned long long>(s.estops));
    return writer.dropped() == 0 && writer.write_failures() == 0 ? 0 : 1;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "record_bridge_session: %s\n", e.what());
    return 1;
  }
}
