// `airec bridge --replay`: a recorded session back through the pipeline. The log holds the pipeline's inputs
// (leader-bus frames, follower states) with the times the loop gave them, and its outputs (follower commands,
// raw-target records, leader-bus requests) with the times that produced them (bridge_loop.hpp says why this
// makes a replay exact). replay() feeds the inputs in log order and returns what the pipeline produced, in
// the recorder's form; compare_outputs() says whether that equals the log's outputs and where it first
// differs.
#pragma once

#include <array>
#include <cstdint>
#include <optional>
#include <string>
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

// The loop's frames to a candump log (CandumpLogWriter::log never blocks: a full ring drops and counts).
class CandumpRecorder final : public FrameRecorder {
 public:
  explicit CandumpRecorder(CandumpLogWriter& writer) : writer_(writer) {}
  void record(std::uint64_t time_ns, int interface, const hal::CanFrame& frame) override {
    writer_.log(time_ns, interface, frame);
  }

 private:
  CandumpLogWriter& writer_;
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
