// `airec bridge --replay`: a recorded session back through the pipeline. The log holds the pipeline's inputs
// (leader-bus frames, follower states) with the times the loop gave them, and its outputs (follower commands,
// raw-target records, leader-bus requests) with the times that produced them (bridge_loop.hpp says why this
// makes a replay exact). replay() feeds the inputs in log order and returns what the pipeline produced, in
// the recorder's form; compare_outputs() says whether that equals the log's outputs and where it first
// differs.
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "bridge/bridge_config.hpp"
#include "bridge/bridge_loop.hpp"

namespace airec::host::bridge {

struct RecordedFrame {
  std::uint64_t time_ns = 0;
  int interface = kLogLeader;  // kLogLeader, kLogFollower, kLogRaw
  hal::CanFrame frame{};
  bool operator==(const RecordedFrame& o) const;
};

// Is this recorded frame one of the pipeline's inputs (rather than something it produced)?
bool is_pipeline_input(const RecordedFrame& r);

// Runs a fresh pipeline (from config) over the inputs among `log`; returns every output it produced.
std::vector<RecordedFrame> replay(const BridgeConfig& config, const std::vector<RecordedFrame>& log);

// The outputs among `log` (what the live run produced).
std::vector<RecordedFrame> recorded_outputs(const std::vector<RecordedFrame>& log);

// Empty if equal; otherwise what differs first ("output 1234: ...").
std::string compare_outputs(const std::vector<RecordedFrame>& expected,
                            const std::vector<RecordedFrame>& got);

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
