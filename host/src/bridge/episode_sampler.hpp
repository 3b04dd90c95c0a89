// `airec bridge --record`: the bridge's samples for the demonstration recorder (docs/bridge.md, "Recording";
// docs/dataset.md, "The bridge's sources"). The loop calls on_step at every wake (StepObserver); every
// 1 / rate_Hz of the loop's clock, while an episode runs, the sampler takes a recorder slot and fills it from
// what the pipeline last took and sent, and from the cameras' rings:
//
//   qpos        the last accepted FollowerState of each arm (channels of a disabled or silent arm: NaN)
//   qvel        finite difference of the FollowerStates taken at this sample and at the previous one that
//               had a newer state, over their receive times (NaN until an episode has two states; repeated
//               while no newer state comes, as qpos is); at 50 Hz the 1e-4 rad wire resolution then weighs
//               0.005 rad/s, not the 0.1 rad/s of successive 1 kHz states
//   effort      NaN: the FollowerState carries no current yet
//   action      the last FollowerCommand's targets (after the safety stage)
//   action_raw  the raw targets of that command (the log's RawTargetRecord)
//   leader qpos the last decoded LeaderState's 9 positions per leader (joints, trigger)
//   images      the frame of each camera nearest to the sample (FrameRing::copy_nearest); none within the
//               camera's bound: black, counted as late (a frame, too far) or missing (no frame at all)
//
// Channel order is the recorder's (episode_layout.hpp): left joints 1..8, left gripper, right joints 1..8,
// right gripper, torso lift, head pan, head tilt; the last three are NaN (the bridge does not drive them).
//
// Threads: on_step on the loop thread (no lock, no allocation, no system call: the recorder's try_acquire/
// commit and the rings' copy_nearest are all of that kind); begin_episode/end_episode/figures on the control
// thread, which also starts, saves and discards the recorder's episodes.
#pragma once

#include <array>
#include <atomic>
#include <cstdint>
#include <span>
#include <vector>

#include "bridge/bridge_loop.hpp"
#include "bridge/bridge_pipeline.hpp"
#include "camera/frame_ring.hpp"
#include "recording/episode_layout.hpp"
#include "recording/episode_recorder.hpp"

namespace airec::host::bridge {

// The recorder's follower channels (21) and leader channels (2 x 9), in dataset column order.
inline constexpr int kRecordedArmChannels = 9;  // 8 joints, then the gripper
inline constexpr int kRecordedChannels = 2 * kRecordedArmChannels + 3;
inline constexpr int kRecordedLeaderChannels = 2 * link::kLinkJoints;

// One camera as the sampler reads it: the ring of its capture thread and the matcher's bound.
struct SamplerCamera {
  const camera::FrameRing* ring = nullptr;
  std::int64_t max_offset_ns = 0;
};

// An episode's figures as of its last committed sample (pipeline counts are the increase since the
// episode's first sample).
struct EpisodeSampleFigures {
  static constexpr std::size_t kMaxCameras = 3;
  std::int64_t samples = 0;       // committed by the sampler
  std::int64_t late_samples = 0;  // sample times the loop woke a whole sample period late for
  std::array<std::int64_t, kMaxCameras> frames_late{};     // per camera: nearest frame beyond the bound
  std::array<std::int64_t, kMaxCameras> frames_missing{};  // per camera: no frame at all
  std::int64_t commands_sent = 0;
  std::int64_t clipped_commands = 0;
  std::int64_t stale_holds = 0;
  std::int64_t estops = 0;
  std::uint64_t first_sample_ns = 0;
  std::uint64_t last_sample_ns = 0;
};

class EpisodeSampler final : public StepObserver {
 public:
  // rate_Hz > 0; session_offset_ns: BridgeLoop::session_offset_ns() (the cameras stamp CLOCK_MONOTONIC).
  // Throws std::invalid_argument when there are more cameras than kMaxCameras or one has no ring.
  EpisodeSampler(recording::EpisodeRecorder& recorder, double rate_Hz, std::uint64_t session_offset_ns,
                 std::vector<SamplerCamera> cameras);

  // Control thread, after recorder.start_episode(layout): samples from the loop's next wake on, figures
  // restarted. Throws std::invalid_argument if the layout's cameras do not match the rings.
  void begin_episode(const recording::EpisodeLayout& layout);
  // Control thread, before save_episode/discard_episode: no sample is taken after it returns (it waits for a
  // sample being filled, a few microseconds).
  void end_episode();
  bool episode_active() const { return active_.load(); }
  // SHC on every enabled arm's leader, as their last LeaderStates report (the episode's shc_enabled).
  bool leaders_shc_enabled() const { return leaders_shc_enabled_.load(std::memory_order_relaxed); }
  EpisodeSampleFigures figures() const;

  // Loop thread.
  void on_step(std::uint64_t session_ns, const BridgePipeline& pipeline) override;

 private:
  struct Totals {
    std::uint64_t commands_sent = 0, clipped_commands = 0, stale_holds = 0, estops = 0;
  };
  static Totals pipeline_totals(const BridgePipeline& pipeline);
  void fill(recording::RecordingSample& s, std::uint64_t session_ns, const BridgePipeline& pipeline);

  recording::EpisodeRecorder& recorder_;
  std::uint64_t period_ns_;
  std::uint64_t session_offset_ns_;
  std::vector<SamplerCamera> cameras_;

  std::atomic<bool> active_{false};
  std::atomic<bool> leaders_shc_enabled_{false};
  std::atomic<bool> in_step_{false};
  std::atomic<std::uint32_t> generation_{0};  // +1 per begin_episode

  // Loop thread only.
  std::uint32_t seen_generation_ = 0;
  std::uint64_t next_sample_ns_ = 0;
  Totals baseline_{};
  bool have_baseline_ = false;
  std::array<bool, 2> have_previous_state_{};
  std::array<std::array<double, link::kFollowerChannels>, 2> previous_position_rad_{};
  std::array<std::uint64_t, 2> previous_state_ns_{};
  std::array<bool, 2> have_velocity_{};
  std::array<std::array<double, link::kFollowerChannels>, 2> velocity_rad_s_{};

  // Written by the loop thread, read by any.
  std::atomic<std::int64_t> samples_{0}, late_samples_{0}, commands_sent_{0}, clipped_commands_{0},
      stale_holds_{0}, estops_{0};
  std::array<std::atomic<std::int64_t>, EpisodeSampleFigures::kMaxCameras> frames_late_{}, frames_missing_{};
  std::atomic<std::uint64_t> first_sample_ns_{0}, last_sample_ns_{0};
};

}  // namespace airec::host::bridge
