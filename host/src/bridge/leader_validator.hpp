// The bridge's validate stage: is this leader state fit to drive the follower? Sequence (duplicates,
// reordering, gaps counted), the leader's own state (running, no e-stop, no fault stop), every joint present
// and finite and within what the leader can physically reach, and the gripper trigger (link slot 8) within
// its range when the leader has one. A refused state is never mapped; the safety stage's staleness watchdog
// then holds the follower if refusals go on.
//
// Sequence: every state that is newer advances the sequence, refused or not (a 40 s leader e-stop is 40,000
// refused but newer frames; before 2026-12 they did not advance it and the next 25,536 healthy frames were
// refused as old, issue 9). A run of kResyncRun consecutive sequence numbers that all look old or duplicate
// (a leader that rebooted and restarted its count, or came back after more than half the sequence range) is
// taken as the leader's new count: the run's last frame is checked as a first frame.
#pragma once

#include <array>
#include <cstdint>

#include "airec/link/leader_link.hpp"

namespace airec::host::bridge {

enum class LeaderVerdict : std::uint8_t {
  kAccepted,
  kDuplicateOrOld,  // sequence not newer than the last accepted
  kLeaderNotRunning,
  kLeaderFault,   // e-stop latched or fault stop reported by the leader
  kJointMissing,  // a joint's value not available (NaN)
  kOutOfRange,    // a joint beyond the leader's reach
};
const char* to_string(LeaderVerdict v);

struct LeaderValidatorConfig {
  int joint_count = 8;
  // The leader sends its gripper trigger in slot link::kLinkJoints - 1 (docs/protocol.md); checked against
  // lower_rad/upper_rad there. false: a leader without a trigger servo (the slot is NaN), not checked.
  bool has_trigger = true;
  std::array<double, link::kLinkJoints> lower_rad{};  // leader joint limits with a margin
  std::array<double, link::kLinkJoints> upper_rad{};
};

struct LeaderValidatorCounters {
  std::uint64_t accepted = 0;
  std::uint64_t refused = 0;
  std::uint64_t missed_frames = 0;  // sequence gaps between newer frames (accepted or refused): lost frames
  std::uint64_t duplicates_or_old = 0;
  std::uint64_t resyncs = 0;  // runs of consecutive "old" sequences taken as the leader's new count
};

class LeaderValidator {
 public:
  // 8 frames (8 ms at 1 kHz) of a consecutive count: a reordered or duplicated frame is never part of such
  // a run, and a rebooted leader is back within a few ticks.
  static constexpr int kResyncRun = 8;

  explicit LeaderValidator(const LeaderValidatorConfig& config) : config_(config) {}
  LeaderVerdict check(const link::LeaderState& state);
  const LeaderValidatorCounters& counters() const { return counters_; }

 private:
  LeaderValidatorConfig config_;
  LeaderValidatorCounters counters_{};
  bool have_last_ = false;
  std::uint16_t last_sequence_ = 0;  // the newest sequence seen (accepted or refused for its content)
  int old_run_ = 0;                  // consecutive sequences in a row that looked old
  std::uint16_t old_run_last_ = 0;
};

}  // namespace airec::host::bridge
