#include "bridge/leader_validator.hpp"

#include <cmath>

namespace airec::host::bridge {

const char* to_string(LeaderVerdict v) {
  switch (v) {
    case LeaderVerdict::kAccepted:
      return "accepted";
    case LeaderVerdict::kDuplicateOrOld:
      return "duplicate or out-of-order frame";
    case LeaderVerdict::kLeaderNotRunning:
      return "leader not running";
    case LeaderVerdict::kLeaderFault:
      return "leader reports e-stop or fault stop";
    case LeaderVerdict::kJointMissing:
      return "joint or trigger reading missing";
    case LeaderVerdict::kOutOfRange:
      return "joint or trigger beyond the leader's reach";
  }
  return "unknown";
}

LeaderVerdict LeaderValidator::check(const link::LeaderState& s) {
  auto refuse = [this](LeaderVerdict v) {
    ++counters_.refused;
    return v;
  };
  if (have_last_) {
    // Sequence numbers wrap at 2^16: newer means less than half the range ahead.
    const auto ahead = static_cast<std::int16_t>(static_cast<std::uint16_t>(s.sequence - last_sequence_));
    if (ahead <= 0) {
      old_run_ =
          old_run_ > 0 && s.sequence == static_cast<std::uint16_t>(old_run_last_ + 1u) ? old_run_ + 1 : 1;
      old_run_last_ = s.sequence;
      if (old_run_ < kResyncRun) {
        ++counters_.duplicates_or_old;
        return refuse(LeaderVerdict::kDuplicateOrOld);
      }
      ++counters_.resyncs;  // the leader's new count: this frame is its first
      have_last_ = false;
    }
  }
  old_run_ = 0;
  if (have_last_) counters_.missed_frames += static_cast<std::uint16_t>(s.sequence - last_sequence_) - 1u;
  have_last_ = true;
  last_sequence_ = s.sequence;
  if (s.fault_flags & (link::kFaultEstopLatched | link::kFaultStop))
    return refuse(LeaderVerdict::kLeaderFault);
  if (s.app_state != link::LeaderAppState::kRunning) return refuse(LeaderVerdict::kLeaderNotRunning);
  const int checked = config_.joint_count + (config_.has_trigger ? 1 : 0);
  for (int i = 0; i < checked; ++i) {
    // Joints 0..n-1, then the trigger in its own slot.
    const auto k = static_cast<std::size_t>(i < config_.joint_count ? i : link::kLinkJoints - 1);
    const double q = static_cast<double>(s.position_rad[k]);
    if (!std::isfinite(q)) return refuse(LeaderVerdict::kJointMissing);
    if (q < config_.lower_rad[k] || q > config_.upper_rad[k]) return refuse(LeaderVerdict::kOutOfRange);
  }
  ++counters_.accepted;
  return LeaderVerdict::kAccepted;
}

}  // namespace airec::host::bridge
