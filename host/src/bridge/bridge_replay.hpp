// `airec bridge --replay`: a recorded session back through the pipeline. The log holds the pipeline's inputs
// (leader-bus frames, follower states) with the times the loop gave them, and its outputs (follower commands,
// raw-target records, leader-bus requests) with the times that produced them (bridge_loop.hpp says why this
// makes a replay exact). replay() feeds the inputs in log order and returns what the pipeline produced, in
// the recorder's form; compare_outputs() says whether that equals the log's outputs and where it first
// differs.
//
// A live log starts with a session record (on the raw interface, before the first frame): what a replay needs
// besides the inputs, i.e. how the session engaged (engage_on_start, from the configuration or --engage) and
// which configuration file it ran with. A replay takes engage_on_start from it, never from its own command
// line.
#pragma once

#include <array>
#include <cstdint>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "bridge/bridge_config.hpp"
#include "bridge/bridge_loop.hpp"
#include "bridge/candump_log.hpp"

namespace airec::host::bridge {

struct RecordedFrame {
  std::uint64_t time_ns = 0;
  int interface = kLogLeader;  // kLogLeader, kLogFollower, kLogRaw
  hal::CanFrame frame{};
  bool operator==(const RecordedFrame& o) const;
};

// The log's interface names for a configuration, indexed by kLogLeader/kLogFollower/kLogRaw: the leader
// bus's interface (an slcan device's file name), the follower bus's (or "dynamixel" / "simfollower"), "raw".
// What candump and python-can show as the channel; a replay maps the names back with the same config.
std::array<std::string, 3> log_interface_names(const BridgeConfig& config);

// Is this recorded frame one of the pipeline's inputs (rather than something it produced)?
bool is_pipeline_input(const RecordedFrame& r);

// Runs a fresh pipeline (from config) over the inputs among `log`; returns every output it produced.
std::vector<RecordedFrame> replay(const BridgeConfig& config, const std::vector<RecordedFrame>& log);

// The outputs among `log` (what the live run produced).
std::vector<RecordedFrame> recorded_outputs(const std::vector<RecordedFrame>& log);

// Empty if equal; otherwise what differs first ("output 1234: ...").
std::string compare_outputs(const std::vector<RecordedFrame>& expected,
                            const std::vector<RecordedFrame>& got);

// The session record's frame: id kSessionRecordId on the raw interface (never a bus), CAN FD, 16 bytes:
// "AIRC", format 1, flags (bit 0: engage_on_start), 2 zero bytes, the configuration's identity
// (little-endian).
inline constexpr std::uint32_t kSessionRecordId = 0x7F0;
struct SessionRecord {
  bool engage_on_start = false;
  std::uint64_t config_identity = 0;  // config_identity() of the configuration file's bytes
};
hal::CanFrame encode_session_record(const SessionRecord& s);
// False when `r` is not a session record (any other frame, or a format this build does not know).
bool decode_session_record(const RecordedFrame& r, SessionRecord& out);
// FNV-1a 64 of the file's bytes: equal for the same file, different (almost surely) after any edit.
std::uint64_t config_identity(std::string_view file_bytes);

// The loop's frames to a candump log (CandumpLogWriter::log never blocks: a full ring drops and counts).
// With a session record, it is written first, at the time of the first frame (so it shares the log's clock,
// whatever that is), and is then a plain candump line that every reader accepts.
class CandumpRecorder final : public FrameRecorder {
 public:
  explicit CandumpRecorder(CandumpLogWriter& writer, std::optional<SessionRecord> session = std::nullopt)
      : writer_(writer), session_pending_(session.has_value()) {
    if (session) session_frame_ = encode_session_record(*session);
  }
  void record(std::uint64_t time_ns, int interface, const hal::CanFrame& frame) override {
    if (session_pending_) {
      writer_.log(time_ns, kLogRaw, session_frame_);
      session_pending_ = false;
    }
    writer_.log(time_ns, interface, frame);
  }

 private:
  CandumpLogWriter& writer_;
  hal::CanFrame session_frame_{};
  bool session_pending_ = false;
};

// A recorder that keeps everything in memory (tests; the replay's own output).
class MemoryRecorder final : public FrameRecorder {
 public:
  explicit MemoryRecorder(std::size_t reserve = 0) { frames.reserve(reserve); }
  void record(std::uint64_t time_ns, int interface, const hal::CanFrame& frame) override {
    frames.push_back(RecordedFrame{time_ns, interface, frame});
  }
  std::vector<RecordedFrame> frames;
};

}  // namespace airec::host::bridge
