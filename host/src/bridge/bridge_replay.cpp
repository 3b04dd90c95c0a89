#include "bridge/bridge_replay.hpp"

#include <cstdio>
#include <cstring>

#include "airec/link/follower_link.hpp"
#include "airec/link/leader_link.hpp"

namespace airec::host::bridge {

bool RecordedFrame::operator==(const RecordedFrame& o) const {
  return time_ns == o.time_ns && interface == o.interface && frame.id == o.frame.id &&
         frame.extended == o.frame.extended && frame.fd == o.frame.fd &&
         frame.bit_rate_switch == o.frame.bit_rate_switch && frame.length_bytes == o.frame.length_bytes &&
         std::memcmp(frame.data.data(), o.frame.data.data(), frame.length_bytes) == 0;
}

namespace {
constexpr std::uint8_t kSessionMagic[4] = {'A', 'I', 'R', 'C'};
constexpr std::uint8_t kSessionFormat = 1;
constexpr std::uint8_t kSessionEngageOnStart = 0x01;
constexpr std::uint8_t kSessionRecordBytes = 16;
}  // namespace

hal::CanFrame encode_session_record(const SessionRecord& s) {
  hal::CanFrame f;
  f.id = kSessionRecordId;
  f.fd = true;
  f.length_bytes = kSessionRecordBytes;
  std::memcpy(f.data.data(), kSessionMagic, sizeof kSessionMagic);
  f.data[4] = kSessionFormat;
  f.data[5] = s.engage_on_start ? kSessionEngageOnStart : 0;
  for (int i = 0; i < 8; ++i)
    f.data[8 + static_cast<std::size_t>(i)] = static_cast<std::uint8_t>(s.config_identity >> (8 * i));
  return f;
}

bool decode_session_record(const RecordedFrame& r, SessionRecord& out) {
  const hal::CanFrame& f = r.frame;
  if (r.interface != kLogRaw || f.extended || f.id != kSessionRecordId || !f.fd ||
      f.length_bytes != kSessionRecordBytes ||
      std::memcmp(f.data.data(), kSessionMagic, sizeof kSessionMagic) != 0 || f.data[4] != kSessionFormat)
    return false;
  out.engage_on_start = (f.data[5] & kSessionEngageOnStart) != 0;
  out.config_identity = 0;
  for (int i = 7; i >= 0; --i)
    out.config_identity = out.config_identity << 8 | f.data[8 + static_cast<std::size_t>(i)];
  return true;
}

std::uint64_t config_identity(std::string_view file_bytes) {
  std::uint64_t h = 0xcbf29ce484222325ull;  // FNV-1a 64: offset basis, prime
  for (const char c : file_bytes) {
    h ^= static_cast<std::uint8_t>(c);
    h *= 0x100000001b3ull;
  }
  return h;
}

std::array<std::string, 3> log_interface_names(const BridgeConfig& c) {
  auto bus_name = [](const CanBusConfig& b) {
    if (b.backend == CanBackend::kSocketCan) return b.interface;
    const auto slash = b.interface.find_last_of('/');  // /dev/ttyACM0 -> ttyACM0
    const std::string name = slash == std::string::npos ? b.interface : b.interface.substr(slash + 1);
    return name.substr(0, 15);  // candump's limit (IFNAMSIZ - 1)
  };
  std::string follower = c.follower == FollowerKind::kCan         ? bus_name(c.follower_bus)
                         : c.follower == FollowerKind::kDynamixel ? std::string("dynamixel")
                                                                  : std::string("simfollower");
  return {bus_name(c.leader_bus), follower, "raw"};
}

bool is_pipeline_input(const RecordedFrame& r) {
  if (r.interface == kLogRaw) return false;
  const auto& f = r.frame;
  if (r.interface == kLogFollower) {
    for (const link::Arm arm : {link::Arm::kLeft, link::Arm::kRight})
      if (!f.extended && f.id == link::follower_frame_id(arm, link::FollowerMessage::kState)) return true;
    return false;  // commands and forwarded e-stops: the bridge's own
  }
  // Leader bus: everything is an input except what the bridge sends to the leaders.
  for (const link::Arm arm : {link::Arm::kLeft, link::Arm::kRight})
    for (const link::Message m : {link::Message::kShcCommand, link::Message::kLimitsUpdate,
                                  link::Message::kNeutralUpdate, link::Message::kTimeSyncRequest})
      if (!f.extended && f.id == link::frame_id(arm, m)) return false;
  return true;
}

std::vector<RecordedFrame> recorded_outputs(const std::vector<RecordedFrame>& log) {
  std::vector<RecordedFrame> out;
  for (const RecordedFrame& r : log)
    if (!is_pipeline_input(r)) out.push_back(r);
  return out;
}

std::vector<RecordedFrame> replay(const BridgeConfig& config, const std::vector<RecordedFrame>& log) {
  BridgePipeline pipeline(config);
  MemoryRecorder out(log.size());
  auto sink = [&](const OutputFrame& o, std::uint64_t d) {
    out.record(d,
               o.bus == Bus::kLeader     ? kLogLeader
               : o.bus == Bus::kFollower ? kLogFollower
                                         : kLogRaw,
               o.frame);
  };
  std::uint64_t last_time_ns = 0;
  for (const RecordedFrame& r : log) {
    last_time_ns = std::max(last_time_ns, r.time_ns);
    // Where the live loop jumped over missed deadlines (a stall): take the deadlines it did walk before the
    // first one it skipped, then jump at the same time (advance_to).
    if (r.interface == kLogRaw && is_time_jump_record(r.frame)) {
      const std::uint64_t skipped_ns = time_jump_skipped_ns(r.frame);
      if (skipped_ns > 0 && skipped_ns <= r.time_ns) pipeline.advance_to(r.time_ns - skipped_ns - 1, sink);
      pipeline.advance_to(r.time_ns, sink, 0);
    }
    if (!is_pipeline_input(r)) continue;
    pipeline.advance_to(r.time_ns, sink);
    pipeline.on_frame(r.interface == kLogLeader ? Bus::kLeader : Bus::kFollower, r.frame, r.time_ns);
    for (const OutputFrame& o : pipeline.outputs()) sink(o, r.time_ns);
    pipeline.clear_outputs();
  }
  // The outputs after the last input (hold steps, time sync) up to the end of the recording.
  pipeline.advance_to(last_time_ns, sink);
  return std::move(out.frames);
}

std::string compare_outputs(const std::vector<RecordedFrame>& expected,
                            const std::vector<RecordedFrame>& got) {
  auto describe = [](const RecordedFrame& r) {
    char text[96];
    std::snprintf(text, sizeof text, "id 0x%03X on %s at %llu.%06llu s", static_cast<unsigned>(r.frame.id),
                  r.interface == kLogLeader     ? "the leader bus"
                  : r.interface == kLogFollower ? "the follower bus"
                                                : "raw",
                  static_cast<unsigned long long>(r.time_ns / 1'000'000'000),
                  static_cast<unsigned long long>(r.time_ns / 1000 % 1'000'000));
    return std::string(text);
  };
  const std::size_t n = std::min(expected.size(), got.size());
  for (std::size_t i = 0; i < n; ++i) {
    const RecordedFrame& e = expected[i];
    const RecordedFrame& g = got[i];
    if (e == g) continue;
    std::string what =
        "output " + std::to_string(i) + ": recorded " + describe(e) + ", replayed " + describe(g);
    if (e.frame.id == g.frame.id && e.interface == g.interface && e.time_ns == g.time_ns) {
      std::size_t byte = 0;
      while (byte < e.frame.length_bytes && byte < g.frame.length_bytes &&
             e.frame.data[byte] == g.frame.data[byte])
        ++byte;
      what += ": data differ from byte " + std::to_string(byte);
    }
    return what;
  }
  if (expected.size() != got.size())
    return "recorded " + std::to_string(expected.size()) + " outputs, replay produced " +
           std::to_string(got.size());
  return {};
}

}  // namespace airec::host::bridge
