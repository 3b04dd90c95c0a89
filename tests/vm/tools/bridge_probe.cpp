// Plays the leaders and the follower around a running `airec bridge` (or measures a plain relay such as cangw
// in --mirror mode) and prints one machine-readable line:
//   bridge_probe: label=.. mode=.. states=.. commands=.. lost=.. p50_us=.. p99_us=.. max_us=.. rate_fps=..
//                 violations=.. [scenario figures ...]
//
// Leader side: LeaderState frames (FD 64 B) for the configured arms at --rate per arm, alternating arms, on
// the leader interface: app_state running, a smooth trajectory around the middle of each joint's leader
// range, sequence +1, leader_time_us unique and increasing (it is the key that matches a command to its
// state); the bridge's TimeSyncRequests are answered. Follower side: FollowerState at 100 Hz (a fixed start
// pose offset from the leader's, or with --follower-pose echo the last command received: a follower that
// follows).
//
// Latency of a state = kernel receive timestamp of its command on the follower interface minus the kernel
// timestamp of the state seen by a listener on the leader interface (SO_TIMESTAMPNS, one clock): the probe's
// own scheduling does not enter it. In --mirror mode the "command" is the same LeaderState relayed unchanged
// to the output interface (cangw), matched by the same leader_time_us: the bridge and the kernel gateway are
// measured by the same code on the same traffic.
//
// Bridge mode also checks every command against the configuration (parse_bridge_config): targets within the
// follower limits, and between consecutive commands of an arm a move of at most max_velocity x period (plus
// one wire LSB of rounding). Exit 0 when lost <= --max-lost, no violation, no injected bad state got a
// command, and the probe's own sockets dropped nothing; 1 otherwise; 2 on bad arguments.
#include <sched.h>
#include <time.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <exception>
#include <memory>
#include <numbers>
#include <string>
#include <unordered_map>
#include <vector>

#include "airec/core/joint_map.hpp"
#include "airec/link/follower_link.hpp"
#include "airec/link/leader_link.hpp"
#include "bridge/bridge_config.hpp"
#include "bridge/can_poller.hpp"
#include "bridge/socketcan_channel.hpp"

namespace {

namespace link = airec::link;
namespace core = airec::core;
using airec::hal::CanFrame;
using airec::host::bridge::BridgeConfig;
using airec::host::bridge::CanPoller;
using airec::host::bridge::ReceivedCanFrame;
using airec::host::bridge::SocketCanChannel;
using airec::host::bridge::SocketCanOptions;

constexpr int kProbeReceiveBufferBytes = 8 << 20;             // the probe must never be the one that drops
constexpr std::int64_t kFollowerStatePeriod_ns = 10'000'000;  // 100 Hz, docs/protocol.md's recommendation
// One wire LSB (1e-4 rad) and a half: a command is rounded to the LSB, so two consecutive ones may differ by
// up to one LSB more than the filter moved.
constexpr double kWireTolerance_rad = 1.5e-4;

struct Options {
  std::string config_path;
  std::string leader_if;    // default: the config's leader_bus.interface
  std::string follower_if;  // default: the config's follower_bus.interface (mirror: the relay's output)
  bool mirror = false;
  double rate_hz = 1000;  // per arm
  double duration_ms = 2000;
  double lead_in_ms =
      100;  // FollowerState only, before the first leader state: the bridge must know the pose
  double drain_ms = 300;
  bool echo_pose = false;
  double pose_offset_rad = 0.1;  // start pose = the leader's mapped centre + this
  double amplitude_rad = 0.05;   // leader trajectory: centre + amplitude sin(2 pi f t + phase_j)
  double frequency_hz = 0.5;
  double gap_at_ms = -1, gap_ms = 0;  // no leader state in [gap_at, gap_at + gap)
  double bad_at_ms = -1;              // inject, per arm, a wrong-version state and a duplicate sequence
  long max_lost = 0;
  std::string label = "bridge";
  int fifo_priority = 0;  // > 0: SCHED_FIFO, so the probe keeps its schedule on a CPU the bridge fills
};

std::int64_t monotonic_ns() {
  timespec ts{};
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return static_cast<std::int64_t>(ts.tv_sec) * 1'000'000'000 + ts.tv_nsec;
}

struct StateRecord {
  std::uint64_t in_ns = 0;   // seen by the leader-side listener
  std::uint64_t out_ns = 0;  // its command (or relayed copy) seen on the output interface
  bool bad = false;          // injected to be refused: must never get a command
};

struct ArmProbe {
  link::Arm arm = link::Arm::kLeft;
  int joints = 0;
  int channels = 0;  // joints + the gripper
  core::JointMap<double> map{};
  std::array<double, link::kLinkJoints> leader_centre_rad{};
  std::array<double, link::kFollowerChannels> lower_rad{}, upper_rad{}, max_step_rad{};
  std::array<double, link::kFollowerChannels> start_pose_rad{};
  std::array<double, link::kFollowerChannels> last_mapped_rad{};  // the last sent state's mapped target
  std::array<double, link::kFollowerChannels> reported_pose_rad{};
  std::uint16_t sequence = 0;
  std::uint16_t follower_sequence = 0;

  // The trajectory, encoded before the run (the arm's k-th slot): under TCG the floating point of computing
  // it live would take the CPU the bridge needs. Sequence and leader time are patched in when sent.
  std::vector<CanFrame> frames;
  std::vector<std::array<double, link::kFollowerChannels>> frames_mapped_rad;
  std::size_t next_frame = 0;
  std::vector<StateRecord> states;
  std::unordered_map<std::uint32_t, std::uint32_t> index_of_time;  // leader_time_us -> states index

  // Commands as received.
  bool have_command = false;
  link::FollowerCommand last{};
  std::uint64_t all_commands = 0, hold_commands = 0, duplicated = 0, unmatched = 0, violations = 0;
  std::uint64_t sequence_gaps = 0;
  std::string transitions;
  bool ramp_seen = false;
  double ramp_start_offset_rad = -1;  // first engaging command vs the pose the follower last reported
  std::array<double, link::kFollowerChannels> hold_anchor_rad{};
  double hold_motion_rad = 0, estop_motion_rad = 0;  // largest move while in stale hold / e-stop
};

bool parse(int argc, char** argv, Options& o) {
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    const bool v = i + 1 < argc;
    auto number = [&] { return std::strtod(argv[++i], nullptr); };
    if (a == "--config" && v)
      o.config_path = argv[++i];
    else if (a == "--leader" && v)
      o.leader_if = argv[++i];
    else if (a == "--follower" && v)
      o.follower_if = argv[++i];
    else if (a == "--mirror")
      o.mirror = true;
    else if (a == "--rate" && v)
      o.rate_hz = number();
    else if (a == "--duration-ms" && v)
      o.duration_ms = number();
    else if (a == "--lead-in-ms" && v)
      o.lead_in_ms = number();
    else if (a == "--drain-ms" && v)
      o.drain_ms = number();
    else if (a == "--follower-pose" && v) {
      const std::string p = argv[++i];
      if (p != "start" && p != "echo") return false;
      o.echo_pose = p == "echo";
    } else if (a == "--pose-offset" && v)
      o.pose_offset_rad = number();
    else if (a == "--amplitude" && v)
      o.amplitude_rad = number();
    else if (a == "--gap-at-ms" && v)
      o.gap_at_ms = number();
    else if (a == "--gap-ms" && v)
      o.gap_ms = number();
    else if (a == "--bad-at-ms" && v)
      o.bad_at_ms = number();
    else if (a == "--max-lost" && v)
      o.max_lost = std::strtol(argv[++i], nullptr, 10);
    else if (a == "--label" && v)
      o.label = argv[++i];
    else if (a == "--fifo" && v)
      o.fifo_priority = static_cast<int>(std::strtol(argv[++i], nullptr, 10));
    else
      return false;
  }
  return !o.config_path.empty() && o.rate_hz > 0 && o.duration_ms > 0;
}

void usage() {
  std::fprintf(
      stderr,
      "usage: bridge_probe --config BRIDGE.toml [--leader IF] [--follower IF] [--mirror] [--rate HZ] "
      "[--duration-ms MS] [--lead-in-ms MS] [--drain-ms MS] [--follower-pose start|echo] "
      "[--pose-offset RAD] [--amplitude RAD] [--gap-at-ms MS --gap-ms MS] [--bad-at-ms MS] "
      "[--max-lost N] [--label NAME] [--fifo PRIORITY]\n");
}

void setup_arm(ArmProbe& p, const airec::host::bridge::ArmBridgeConfig& c, const BridgeConfig& config,
               const Options& o) {
  p.arm = c.arm;
  p.joints = c.mapping.joint_count;
  p.channels = p.joints + 1;
  if (p.map.configure(c.mapping) != core::Status::kOk)
    throw std::runtime_error("the joint mapping is invalid");
  for (int j = 0; j < p.joints; ++j) {
    const auto k = static_cast<std::size_t>(j);
    p.leader_centre_rad[k] = 0.5 * (c.leader.lower_rad[k] + c.leader.upper_rad[k]);
  }
  // The trigger in the middle of its travel, so the ramp has somewhere to go on the gripper too.
  const auto& g = c.mapping.gripper;
  p.leader_centre_rad[link::kLinkJoints - 1] = 0.5 * (g.leader_closed + g.leader_open);
  core::JointVec<double> leader = core::JointVec<double>::Zero();
  for (int j = 0; j < p.joints; ++j) leader[j] = p.leader_centre_rad[static_cast<std::size_t>(j)];
  core::FollowerTargets<double> mapped;
  p.map.map(leader, p.leader_centre_rad[link::kLinkJoints - 1], mapped);
  for (int j = 0; j < p.channels; ++j) {
    const auto k = static_cast<std::size_t>(j);
    const auto& l = c.safety.joints[k];
    p.lower_rad[k] = l.lower_rad;
    p.upper_rad[k] = l.upper_rad;
    p.max_step_rad[k] = l.max_velocity_rad_s * config.period_s + kWireTolerance_rad;
    const double centre = j < p.joints ? mapped.joint_rad[j] : mapped.gripper;
    double start = centre + o.pose_offset_rad;
    if (start > l.upper_rad) start = centre - o.pose_offset_rad;
    p.start_pose_rad[k] = std::clamp(start, l.lower_rad, l.upper_rad);
    p.reported_pose_rad[k] = p.start_pose_rad[k];
  }
}

link::LeaderState leader_state(ArmProbe& p, const Options& o, double t_s, std::uint32_t leader_time_us,
                               std::array<double, link::kFollowerChannels>& mapped_rad) {
  link::LeaderState s;
  s.sequence = ++p.sequence;
  s.leader_time_us = leader_time_us;
  s.app_state = link::LeaderAppState::kRunning;
  const double w = 2 * std::numbers::pi * o.frequency_hz;
  for (int j = 0; j < link::kLinkJoints; ++j) {
    const auto k = static_cast<std::size_t>(j);
    // The trigger moves a fifth as much: the gripper's map multiplies it (0.6 rad -> 1.6 rad here) and the
    // ramp must be able to catch up with it.
    const double amplitude = j == link::kLinkJoints - 1 ? 0.2 * o.amplitude_rad : o.amplitude_rad;
    const bool used = j < p.joints || j == link::kLinkJoints - 1;
    s.position_rad[k] =
        used ? static_cast<float>(p.leader_centre_rad[k] + amplitude * std::sin(w * t_s + 0.7 * j)) : 0.0f;
    s.velocity_rad_s[k] = used ? static_cast<float>(amplitude * w * std::cos(w * t_s + 0.7 * j)) : 0.0f;
    s.current_lsb[k] = 0;
  }
  core::JointVec<double> leader = core::JointVec<double>::Zero();
  for (int j = 0; j < p.joints; ++j)
    leader[j] = static_cast<double>(s.position_rad[static_cast<std::size_t>(j)]);
  core::FollowerTargets<double> mapped;
  p.map.map(leader, static_cast<double>(s.position_rad[link::kLinkJoints - 1]), mapped);
  for (int j = 0; j < p.joints; ++j) mapped_rad[static_cast<std::size_t>(j)] = mapped.joint_rad[j];
  mapped_rad[static_cast<std::size_t>(p.joints)] = mapped.gripper;
  return s;
}

double percentile_us(const std::vector<std::int64_t>& sorted_ns, double q) {
  if (sorted_ns.empty()) return -1;
  const auto i = static_cast<std::size_t>(q * static_cast<double>(sorted_ns.size() - 1) + 0.5);
  return static_cast<double>(sorted_ns[std::min(i, sorted_ns.size() - 1)]) / 1000.0;
}

// One FollowerCommand as the follower received it: match, then hold it against the configuration.
void on_command(ArmProbe& p, const link::FollowerCommand& c, std::uint64_t rx_ns) {
  ++p.all_commands;
  if (c.leader_time_us == 0) {
    ++p.hold_commands;
  } else if (auto it = p.index_of_time.find(c.leader_time_us); it == p.index_of_time.end()) {
    ++p.unmatched;
  } else if (p.states[it->second].out_ns != 0) {
    ++p.duplicated;
  } else {
    p.states[it->second].out_ns = rx_ns;
  }
  const auto state = static_cast<int>(c.state);
  if (c.channel_count != p.channels) ++p.violations;
  bool entering_hold = false;
  if (!p.have_command || c.state != p.last.state) {
    if (!p.transitions.empty()) p.transitions += '>';
    p.transitions += static_cast<char>('0' + state);
    entering_hold = true;
  }
  if (c.state == link::FollowerCommandState::kEngaging && !p.ramp_seen) {
    p.ramp_seen = true;
    p.ramp_start_offset_rad = 0;
    for (int j = 0; j < p.channels; ++j) {
      const auto k = static_cast<std::size_t>(j);
      p.ramp_start_offset_rad =
          std::max(p.ramp_start_offset_rad, std::fabs(c.target_rad[k] - p.reported_pose_rad[k]));
    }
  }
  const bool holding =
      c.state == link::FollowerCommandState::kStaleHold || c.state == link::FollowerCommandState::kEstop;
  for (int j = 0; j < std::min(p.channels, c.channel_count); ++j) {
    const auto k = static_cast<std::size_t>(j);
    const double t = c.target_rad[k];
    bool bad = t < p.lower_rad[k] - kWireTolerance_rad || t > p.upper_rad[k] + kWireTolerance_rad;
    // The slew bound holds for the commands a follower moves on (docs/protocol.md: states 1-3; it holds on 0
    // and 4, whose targets are the follower's own pose).
    const bool moves = c.state == link::FollowerCommandState::kEngaging ||
                       c.state == link::FollowerCommandState::kEngaged ||
                       c.state == link::FollowerCommandState::kStaleHold;
    if (moves && p.have_command && std::fabs(t - p.last.target_rad[k]) > p.max_step_rad[k]) bad = true;
    if (bad) ++p.violations;
    if (holding) {
      if (entering_hold) p.hold_anchor_rad[k] = t;
      double& motion = c.state == link::FollowerCommandState::kEstop ? p.estop_motion_rad : p.hold_motion_rad;
      motion = std::max(motion, std::fabs(t - p.hold_anchor_rad[k]));
    }
  }
  if (p.have_command && c.sequence != static_cast<std::uint16_t>(p.last.sequence + 1)) ++p.sequence_gaps;
  p.last = c;
  p.have_command = true;
}

int run(const Options& o) {
  const BridgeConfig config = airec::host::bridge::load_bridge_config(o.config_path);
  const std::string leader_if = o.leader_if.empty() ? config.leader_bus.interface : o.leader_if;
  const std::string follower_if = o.follower_if.empty() ? config.follower_bus.interface : o.follower_if;
  std::vector<ArmProbe> arms;
  for (const auto& c : config.arms)
    if (c.enabled) setup_arm(arms.emplace_back(), c, config, o);
  if (arms.empty()) throw std::runtime_error("no arm is enabled in " + o.config_path);

  SocketCanOptions tx;
  tx.error_mask = 0;
  tx.filters = {{0x7FF, 0x7FF, false}};  // senders read (almost) nothing: their queues must not fill up
  SocketCanOptions rx;
  rx.error_mask = 0;
  rx.receive_buffer_bytes = kProbeReceiveBufferBytes;
  rx.filters = {
      {0x100, 0x780, false}};  // both arms' leader blocks: states and the bridge's time sync requests
  auto leader_tx = SocketCanChannel::open(leader_if, tx);
  auto leader_rx = SocketCanChannel::open(leader_if, rx);
  std::unique_ptr<SocketCanChannel> follower_tx;
  if (!o.mirror) follower_tx = SocketCanChannel::open(follower_if, tx);
  if (!o.mirror) rx.filters = {{0x200, 0x7C0, false}, {link::kEstopId, 0x7FF, false}};
  auto output_rx = SocketCanChannel::open(follower_if, rx);
  if (o.fifo_priority > 0) {
    sched_param param{};
    param.sched_priority = o.fifo_priority;
    if (sched_setscheduler(0, SCHED_FIFO, &param) != 0)
      throw std::runtime_error("SCHED_FIFO " + std::to_string(o.fifo_priority) + " refused (run as root)");
  }
  CanPoller poller;
  poller.add(*leader_rx);
  poller.add(*output_rx);

  const std::size_t expected = static_cast<std::size_t>(o.rate_hz * o.duration_ms / 1000.0) + 16;
  const double slot_s = 1.0 / (o.rate_hz * static_cast<double>(arms.size()));
  for (std::size_t a = 0; a < arms.size(); ++a) {
    ArmProbe& p = arms[a];
    p.states.reserve(expected);
    p.index_of_time.reserve(expected * 2);
    p.frames.resize(expected);
    p.frames_mapped_rad.resize(expected);
    for (std::size_t k = 0; k < expected; ++k) {
      const double t_s = static_cast<double>(k * arms.size() + a) * slot_s;
      const link::LeaderState s = leader_state(p, o, t_s, 1, p.frames_mapped_rad[k]);
      if (link::encode(p.arm, s, p.frames[k]) != link::LinkStatus::kOk)
        throw std::runtime_error("LeaderState does not encode");
    }
    p.sequence = 0;
  }

  std::uint64_t estop_frames_out = 0, foreign = 0, time_sync_replies = 0, send_refusals = 0;
  ReceivedCanFrame r;
  const auto drain = [&] {
    while (leader_rx->receive(r)) {
      if (r.frame.extended) continue;
      for (ArmProbe& p : arms) {
        if (r.frame.id == link::frame_id(p.arm, link::Message::kLeaderState)) {
          // Decoding would refuse the injected wrong-version state; its time is at the same offset anyway.
          const std::uint32_t t = static_cast<std::uint32_t>(r.frame.data[4]) | (r.frame.data[5] << 8) |
                                  (r.frame.data[6] << 16) |
                                  (static_cast<std::uint32_t>(r.frame.data[7]) << 24);
          if (auto it = p.index_of_time.find(t); it != p.index_of_time.end())
            p.states[it->second].in_ns = r.rx_time_ns;
        } else if (r.frame.id == link::frame_id(p.arm, link::Message::kTimeSyncRequest)) {
          link::TimeSyncRequest req;
          CanFrame reply;
          if (link::decode(p.arm, r.frame, req) != link::LinkStatus::kOk) continue;
          const link::TimeSyncReply rep{req.host_time_us, static_cast<std::uint32_t>(monotonic_ns() / 1000)};
          if (link::encode(p.arm, rep, reply) == link::LinkStatus::kOk && leader_tx->send(reply))
            ++time_sync_replies;
        }
      }
    }
    while (output_rx->receive(r)) {
      if (r.frame.extended) continue;
      if (r.frame.id == link::kEstopId) {
        ++estop_frames_out;
        continue;
      }
      bool ours = false;
      for (ArmProbe& p : arms) {
        if (o.mirror && r.frame.id == link::frame_id(p.arm, link::Message::kLeaderState)) {
          ours = true;
          link::LeaderState s;
          if (link::decode(p.arm, r.frame, s) != link::LinkStatus::kOk) continue;
          auto it = p.index_of_time.find(s.leader_time_us);
          if (it == p.index_of_time.end())
            ++p.unmatched;
          else if (p.states[it->second].out_ns != 0)
            ++p.duplicated;
          else
            p.states[it->second].out_ns = r.rx_time_ns;
        } else if (!o.mirror &&
                   r.frame.id == link::follower_frame_id(p.arm, link::FollowerMessage::kCommand)) {
          ours = true;
          link::FollowerCommand c;
          if (link::decode(p.arm, r.frame, c) == link::LinkStatus::kOk)
            on_command(p, c, r.rx_time_ns);
          else
            ++p.violations;  // the bridge sent a command its own protocol refuses
        } else if (r.frame.id == link::follower_frame_id(p.arm, link::FollowerMessage::kState)) {
          ours = true;  // our own FollowerState, looped back by the kernel
        }
      }
      if (!ours) ++foreign;
    }
  };

  std::uint32_t last_leader_time_us = 0;
  auto next_leader_time = [&] {
    last_leader_time_us =
        std::max<std::uint32_t>(last_leader_time_us + 1, static_cast<std::uint32_t>(monotonic_ns() / 1000));
    if (last_leader_time_us == 0) last_leader_time_us = 1;  // 0 means "no state" in a command
    return last_leader_time_us;
  };
  auto send_follower_states = [&] {
    for (ArmProbe& p : arms) {
      link::FollowerState s;
      s.sequence = ++p.follower_sequence;
      s.torque_on = true;
      s.channel_count = p.channels;
      for (int j = 0; j < p.channels; ++j) {
        const auto k = static_cast<std::size_t>(j);
        if (o.echo_pose && p.have_command) p.reported_pose_rad[k] = p.last.target_rad[k];
        s.position_rad[k] = p.reported_pose_rad[k];
      }
      CanFrame f;
      if (link::encode(p.arm, s, f) != link::LinkStatus::kOk)
        throw std::runtime_error("FollowerState does not encode");
      if (!follower_tx->send(f)) ++send_refusals;
    }
  };
  // Injected states the bridge must refuse: a wrong version byte and a repeat of the last sequence number.
  std::uint64_t bad_sent = 0;
  auto send_bad = [&](ArmProbe& p, double t_s) {
    for (int kind = 0; kind < 2; ++kind) {
      const std::uint32_t t = next_leader_time();
      std::array<double, link::kFollowerChannels> unused{};
      link::LeaderState s = leader_state(p, o, t_s, t, unused);
      if (kind == 1) s.sequence = --p.sequence;  // the sequence of the state before: a duplicate
      CanFrame f;
      if (link::encode(p.arm, s, f) != link::LinkStatus::kOk)
        throw std::runtime_error("LeaderState does not encode");
      if (kind == 0) {
        f.data[0] = link::kProtocolVersion + 1;
        --p.sequence;  // the wrong-version state is no state: the next good one takes its number
      }
      p.index_of_time[t] = static_cast<std::uint32_t>(p.states.size());
      p.states.push_back(StateRecord{0, 0, true});
      while (!leader_tx->send(f)) ++send_refusals;
      ++bad_sent;
    }
  };

  const std::int64_t period_ns =
      static_cast<std::int64_t>(1e9 / (o.rate_hz * static_cast<double>(arms.size())));
  const std::int64_t start_ns = monotonic_ns();
  const std::int64_t states_start_ns = start_ns + static_cast<std::int64_t>(o.lead_in_ms * 1e6);
  const std::int64_t states_end_ns = states_start_ns + static_cast<std::int64_t>(o.duration_ms * 1e6);
  const std::int64_t gap_from_ns =
      o.gap_at_ms >= 0 ? states_start_ns + static_cast<std::int64_t>(o.gap_at_ms * 1e6) : -1;
  const std::int64_t gap_to_ns = gap_from_ns + static_cast<std::int64_t>(o.gap_ms * 1e6);
  const std::int64_t bad_at_ns =
      o.bad_at_ms >= 0 ? states_start_ns + static_cast<std::int64_t>(o.bad_at_ms * 1e6) : -1;
  bool bad_done = bad_at_ns < 0;
  std::int64_t next_state_ns = states_start_ns, next_follower_ns = start_ns;
  std::int64_t first_send_ns = 0, last_send_ns = 0;
  std::int64_t max_lag_ns = 0;  // how late the probe sent a state after its slot (it is starved: a burst)
  std::uint64_t slot = 0, sent = 0;
  auto all_matched = [&] {
    for (const ArmProbe& p : arms)
      for (const StateRecord& s : p.states)
        if (!s.bad && s.out_ns == 0) return false;
    return true;
  };
  const std::int64_t drain_until_ns = states_end_ns + static_cast<std::int64_t>(o.drain_ms * 1e6);
  for (;;) {
    const std::int64_t now = monotonic_ns();
    if (now >= states_end_ns && (now >= drain_until_ns || all_matched())) break;
    if (!o.mirror && now >= next_follower_ns) {
      send_follower_states();
      next_follower_ns += kFollowerStatePeriod_ns;
    }
    if (now < states_end_ns && now >= next_state_ns) {
      ArmProbe& p = arms[slot % arms.size()];
      const double t_s = static_cast<double>(next_state_ns - states_start_ns) * 1e-9;
      if (!bad_done && next_state_ns >= bad_at_ns) {
        for (ArmProbe& q : arms) send_bad(q, t_s);
        bad_done = true;
      }
      if (now >= gap_from_ns && now < gap_to_ns) {
        ++slot;  // the leader is silent (wall clock): no frame, the trajectory's clock runs on
        ++p.next_frame;
        next_state_ns += period_ns;
      } else {
        const std::uint32_t t = next_leader_time();
        CanFrame f = p.frames[std::min(p.next_frame, p.frames.size() - 1)];
        p.last_mapped_rad = p.frames_mapped_rad[std::min(p.next_frame, p.frames.size() - 1)];
        ++p.next_frame;
        const std::uint16_t seq = ++p.sequence;
        f.data[2] = static_cast<std::uint8_t>(seq);
        f.data[3] = static_cast<std::uint8_t>(seq >> 8);
        for (int b = 0; b < 4; ++b)
          f.data[static_cast<std::size_t>(4 + b)] = static_cast<std::uint8_t>(t >> (8 * b));
        p.index_of_time[t] = static_cast<std::uint32_t>(p.states.size());
        p.states.push_back(StateRecord{});
        max_lag_ns = std::max(max_lag_ns, now - next_state_ns);
        while (!leader_tx->send(f)) {  // the interface's queue is full: let it drain, the same frame again
          ++send_refusals;
          drain();
        }
        if (first_send_ns == 0) first_send_ns = now;
        last_send_ns = now;
        ++sent;
        ++slot;
        next_state_ns += period_ns;
      }
    }
    drain();
    const std::int64_t wake = std::min(now < states_end_ns ? next_state_ns : drain_until_ns,
                                       o.mirror ? drain_until_ns : next_follower_ns);
    const std::int64_t wait_ns = wake - monotonic_ns();
    if (wait_ns > 0) poller.wait(wait_ns);
  }
  drain();

  std::vector<std::int64_t> latency_ns;
  std::uint64_t commands = 0, lost = 0, unseen_input = 0, bad_commanded = 0;
  std::uint64_t all = 0, holds = 0, duplicated = 0, unmatched = 0, violations = 0, gaps = 0;
  double ramp_offset = -1, final_error = 0, hold_motion = 0, estop_motion = 0;
  std::string transitions;
  for (const ArmProbe& p : arms) {
    for (const StateRecord& s : p.states) {
      if (s.bad) {
        if (s.out_ns != 0) ++bad_commanded;
        continue;
      }
      if (s.out_ns == 0) {
        ++lost;
        continue;
      }
      ++commands;
      if (s.in_ns == 0)
        ++unseen_input;
      else
        latency_ns.push_back(static_cast<std::int64_t>(s.out_ns - s.in_ns));
    }
    all += p.all_commands;
    holds += p.hold_commands;
    duplicated += p.duplicated;
    unmatched += p.unmatched;
    violations += p.violations;
    gaps += p.sequence_gaps;
    ramp_offset = std::max(ramp_offset, p.ramp_start_offset_rad);
    hold_motion = std::max(hold_motion, p.hold_motion_rad);
    estop_motion = std::max(estop_motion, p.estop_motion_rad);
    for (int j = 0; p.have_command && j < p.channels; ++j) {
      const auto k = static_cast<std::size_t>(j);
      final_error = std::max(final_error, std::fabs(p.last.target_rad[k] - p.last_mapped_rad[k]));
    }
    if (!transitions.empty()) transitions += ',';
    transitions += (p.arm == link::Arm::kLeft ? "L:" : "R:") +
                   (p.transitions.empty() ? std::string("-") : p.transitions);
  }
  std::sort(latency_ns.begin(), latency_ns.end());
  const double span_s = static_cast<double>(last_send_ns - first_send_ns) * 1e-9;
  const double rate_fps = span_s > 0 ? static_cast<double>(sent - 1) / span_s : 0;
  const std::uint64_t probe_drops = leader_rx->counters().rx_dropped + output_rx->counters().rx_dropped;

  std::printf(
      "bridge_probe: label=%s mode=%s arms=%zu states=%llu commands=%llu lost=%llu p50_us=%.1f p99_us=%.1f "
      "max_us=%.1f rate_fps=%.0f violations=%llu all_commands=%llu hold_commands=%llu duplicated=%llu "
      "unmatched=%llu seq_gaps=%llu transitions=%s ramp_start_offset_rad=%.4f final_error_rad=%.4f "
      "hold_motion_rad=%.4f estop_motion_rad=%.4f estop_frames_out=%llu bad_sent=%llu bad_commanded=%llu "
      "time_sync_replies=%llu unseen_input=%llu foreign=%llu probe_drops=%llu send_refusals=%llu "
      "max_send_lag_us=%.0f\n",
      o.label.c_str(), o.mirror ? "mirror" : "bridge", arms.size(), static_cast<unsigned long long>(sent),
      static_cast<unsigned long long>(commands), static_cast<unsigned long long>(lost),
      percentile_us(latency_ns, 0.5), percentile_us(latency_ns, 0.99),
      latency_ns.empty() ? -1.0 : static_cast<double>(latency_ns.back()) / 1000.0, rate_fps,
      static_cast<unsigned long long>(violations), static_cast<unsigned long long>(all),
      static_cast<unsigned long long>(holds), static_cast<unsigned long long>(duplicated),
      static_cast<unsigned long long>(unmatched), static_cast<unsigned long long>(gaps), transitions.c_str(),
      ramp_offset, final_error, hold_motion, estop_motion, static_cast<unsigned long long>(estop_frames_out),
      static_cast<unsigned long long>(bad_sent), static_cast<unsigned long long>(bad_commanded),
      static_cast<unsigned long long>(time_sync_replies), static_cast<unsigned long long>(unseen_input),
      static_cast<unsigned long long>(foreign), static_cast<unsigned long long>(probe_drops),
      static_cast<unsigned long long>(send_refusals), static_cast<double>(max_lag_ns) / 1000.0);
  std::fflush(stdout);

  bool ok = true;
  auto complain = [&](const std::string& why) {
    std::fprintf(stderr, "bridge_probe: %s: %s\n", o.label.c_str(), why.c_str());
    ok = false;
  };
  if (o.max_lost >= 0 && lost > static_cast<std::uint64_t>(o.max_lost))
    complain(std::to_string(lost) + " states never got a command (at most " + std::to_string(o.max_lost) +
             " allowed)");
  if (violations) complain(std::to_string(violations) + " commands outside the configuration's limits");
  if (bad_commanded) complain(std::to_string(bad_commanded) + " injected bad states were commanded");
  if (probe_drops)
    complain("the probe's own sockets dropped " + std::to_string(probe_drops) + " frames: figures invalid");
  if (latency_ns.empty()) complain("no state made it through");
  return ok ? 0 : 1;
}

}  // namespace

int main(int argc, char** argv) {
  Options options;
  if (!parse(argc, argv, options)) {
    usage();
    return 2;
  }
  try {
    return run(options);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "bridge_probe: %s\n", e.what());
    return 1;
  }
}
