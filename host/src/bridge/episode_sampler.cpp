#include "bridge/episode_sampler.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>
#include <thread>

namespace airec::host::bridge {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr std::array<link::Arm, 2> kArms = {link::Arm::kLeft, link::Arm::kRight};

// One arm's channels (count: joints then the gripper) into its 9 recorded columns: the joints first, the
// gripper always in the last column, so an arm with fewer than 8 joints keeps the gripper where ACT expects
// it; columns without a channel are NaN.
template <typename Value>
void place_arm_channels(std::span<double> out, int count, Value&& value) {
  std::fill(out.begin(), out.end(), kNaN);
  if (count <= 0) return;
  const int joints = std::min(count - 1, kRecordedArmChannels - 1);
  for (int j = 0; j < joints; ++j) out[static_cast<std::size_t>(j)] = value(j);
  out[kRecordedArmChannels - 1] = value(count - 1);
}

}  // namespace

EpisodeSampler::EpisodeSampler(recording::EpisodeRecorder& recorder, double rate_Hz,
                               std::uint64_t session_offset_ns, std::vector<SamplerCamera> cameras)
    : recorder_(recorder),
      period_ns_(static_cast<std::uint64_t>(std::llround(1e9 / rate_Hz))),
      session_offset_ns_(session_offset_ns),
      cameras_(std::move(cameras)) {
  if (!(rate_Hz > 0.0)) throw std::invalid_argument("EpisodeSampler: the rate must be positive");
  if (cameras_.size() > EpisodeSampleFigures::kMaxCameras)
    throw std::invalid_argument("EpisodeSampler: at most 3 cameras");
  for (const SamplerCamera& c : cameras_)
    if (c.ring == nullptr) throw std::invalid_argument("EpisodeSampler: a camera without a ring");
}

void EpisodeSampler::begin_episode(const recording::EpisodeLayout& layout) {
  if (layout.cameras.size() != cameras_.size())
    throw std::invalid_argument("EpisodeSampler: the layout has " + std::to_string(layout.cameras.size()) +
                                " cameras, the sampler " + std::to_string(cameras_.size()));
  for (std::size_t c = 0; c < cameras_.size(); ++c)
    if (cameras_[c].ring->frame_bytes() != layout.cameras[c].image_bytes())
      throw std::invalid_argument("EpisodeSampler: camera " + layout.cameras[c].name +
                                  ": its frames are not the layout's image size");
  if (layout.channel_count() != kRecordedChannels || layout.leader_channel_count != kRecordedLeaderChannels)
    throw std::invalid_argument("EpisodeSampler: the layout is not the bridge's 21 + 18 channels");
  generation_.fetch_add(1);
  active_.store(true);
}

void EpisodeSampler::end_episode() {
  active_.store(false);
  // The loop announces a sample (in_step_) before it looks at active_ again: once both are seen false here,
  // no sample of this episode is being filled or will be.
  while (in_step_.load()) std::this_thread::sleep_for(std::chrono::microseconds(50));
}

EpisodeSampleFigures EpisodeSampler::figures() const {
  EpisodeSampleFigures f;
  f.samples = samples_.load();
  f.late_samples = late_samples_.load();
  for (std::size_t c = 0; c < f.frames_late.size(); ++c) {
    f.frames_late[c] = frames_late_[c].load();
    f.frames_missing[c] = frames_missing_[c].load();
  }
  f.commands_sent = commands_sent_.load();
  f.clipped_commands = clipped_commands_.load();
  f.stale_holds = stale_holds_.load();
  f.estops = estops_.load();
  f.first_sample_ns = first_sample_ns_.load();
  f.last_sample_ns = last_sample_ns_.load();
  return f;
}

EpisodeSampler::Totals EpisodeSampler::pipeline_totals(const BridgePipeline& pipeline) {
  Totals t;
  for (const link::Arm arm : kArms) {
    if (!pipeline.arm_enabled(arm)) continue;
    const ArmPipelineStats& s = pipeline.stats().arms[static_cast<std::size_t>(arm)];
    t.commands_sent += s.commands_sent;
    t.clipped_commands += s.clipped_commands;
    t.stale_holds += pipeline.safety_counters(arm).stale_events;
  }
  t.estops = pipeline.stats().estops;
  return t;
}

void EpisodeSampler::on_step(std::uint64_t session_ns, const BridgePipeline& pipeline) {
  bool shc = false, any = false;
  for (const link::Arm arm : kArms) {
    if (!pipeline.arm_enabled(arm)) continue;
    const ArmPipelineStats& a = pipeline.stats().arms[static_cast<std::size_t>(arm)];
    shc = (any ? shc : true) && a.leader_state_known && a.leader_shc_enabled;
    any = true;
  }
  leaders_shc_enabled_.store(any && shc, std::memory_order_relaxed);
  if (!active_.load(std::memory_order_relaxed)) return;
  in_step_.store(true);
  if (!active_.load()) {
    in_step_.store(false);
    return;
  }
  const std::uint32_t generation = generation_.load();
  if (generation != seen_generation_) {
    // A new episode: its first sample now, its figures from zero.
    seen_generation_ = generation;
    next_sample_ns_ = session_ns;
    have_baseline_ = false;
    have_previous_state_ = {false, false};
    have_velocity_ = {false, false};
    samples_ = 0;
    late_samples_ = 0;
    commands_sent_ = clipped_commands_ = stale_holds_ = estops_ = 0;
    for (std::size_t c = 0; c < frames_late_.size(); ++c) frames_late_[c] = frames_missing_[c] = 0;
    first_sample_ns_ = last_sample_ns_ = 0;
  }
  if (session_ns < next_sample_ns_) {
    in_step_.store(false);
    return;
  }
  // The sample grid stays on multiples of the period from the episode's first sample; a wake a whole period
  // late (a stall) takes one sample now and counts the ones it missed, rather than a burst of equal ones.
  next_sample_ns_ += period_ns_;
  if (next_sample_ns_ <= session_ns) {
    const std::uint64_t missed = (session_ns - next_sample_ns_) / period_ns_ + 1;
    late_samples_.fetch_add(static_cast<std::int64_t>(missed), std::memory_order_relaxed);
    next_sample_ns_ += missed * period_ns_;
  }
  recording::RecordingSample* s = recorder_.try_acquire();
  if (s != nullptr) {  // nullptr: dropped (the recorder counts it) or the episode has all its samples
    fill(*s, session_ns, pipeline);
    const Totals now = pipeline_totals(pipeline);
    if (!have_baseline_) {
      baseline_ = now;
      have_baseline_ = true;
      first_sample_ns_.store(session_ns, std::memory_order_relaxed);
    }
    commands_sent_.store(static_cast<std::int64_t>(now.commands_sent - baseline_.commands_sent));
    clipped_commands_.store(static_cast<std::int64_t>(now.clipped_commands - baseline_.clipped_commands));
    stale_holds_.store(static_cast<std::int64_t>(now.stale_holds - baseline_.stale_holds));
    estops_.store(static_cast<std::int64_t>(now.estops - baseline_.estops));
    last_sample_ns_.store(session_ns, std::memory_order_relaxed);
    samples_.fetch_add(1);
    recorder_.commit(s);
  }
  in_step_.store(false);
}

void EpisodeSampler::fill(recording::RecordingSample& s, std::uint64_t session_ns,
                          const BridgePipeline& pipeline) {
  s.timestamp_ns = session_ns;
  std::fill(s.qpos.begin(), s.qpos.end(), kNaN);
  std::fill(s.qvel.begin(), s.qvel.end(), kNaN);
  std::fill(s.effort.begin(), s.effort.end(), kNaN);  // no current in the FollowerState yet
  std::fill(s.action.begin(), s.action.end(), kNaN);
  std::fill(s.action_raw.begin(), s.action_raw.end(), kNaN);
  std::fill(s.leader_qpos.begin(), s.leader_qpos.end(), kNaN);
  for (const link::Arm arm : kArms) {
    const auto a = static_cast<std::size_t>(arm);
    if (!pipeline.arm_enabled(arm)) continue;
    const std::size_t base = a * kRecordedArmChannels;
    auto columns = [&](std::span<double> all) { return all.subspan(base, kRecordedArmChannels); };

    std::uint64_t state_ns = 0;
    if (const link::FollowerState* f = pipeline.last_follower_state(arm, state_ns)) {
      place_arm_channels(columns(s.qpos), f->channel_count,
                         [&](int k) { return f->position_rad[static_cast<std::size_t>(k)]; });
      if (have_previous_state_[a] && state_ns > previous_state_ns_[a]) {
        const double dt_s = static_cast<double>(state_ns - previous_state_ns_[a]) * 1e-9;
        for (std::size_t i = 0; i < link::kFollowerChannels; ++i)
          velocity_rad_s_[a][i] = (f->position_rad[i] - previous_position_rad_[a][i]) / dt_s;
        have_velocity_[a] = true;
      }
      // No newer state since the previous sample (a follower reporting slower than the recording rate): the
      // last difference again, as qpos repeats the last state.
      if (have_velocity_[a])
        place_arm_channels(columns(s.qvel), f->channel_count,
                           [&](int k) { return velocity_rad_s_[a][static_cast<std::size_t>(k)]; });
      if (!have_previous_state_[a] || state_ns > previous_state_ns_[a]) {
        have_previous_state_[a] = true;
        previous_state_ns_[a] = state_ns;
        previous_position_rad_[a] = f->position_rad;
      }
    }
    const link::FollowerCommand& command = pipeline.last_command(arm);
    place_arm_channels(columns(s.action), command.channel_count,
                       [&](int k) { return command.target_rad[static_cast<std::size_t>(k)]; });
    if (const link::RawTargetRecord* raw = pipeline.last_raw_targets(arm))
      place_arm_channels(columns(s.action_raw), raw->channel_count, [&](int k) {
        return static_cast<double>(raw->raw_rad[static_cast<std::size_t>(k)]);
      });
    if (const link::LeaderState* l = pipeline.last_leader_state(arm))
      for (std::size_t j = 0; j < link::kLinkJoints; ++j)
        s.leader_qpos[a * link::kLinkJoints + j] = static_cast<double>(l->position_rad[j]);
  }
  const auto camera_ns = static_cast<std::int64_t>(session_ns - session_offset_ns_);
  for (std::size_t c = 0; c < cameras_.size(); ++c) {
    const camera::FrameMatch m =
        cameras_[c].ring->copy_nearest(camera_ns, cameras_[c].max_offset_ns, s.images[c]);
    if (m.status == camera::MatchStatus::kMatched) continue;
    // A late or lost camera: a black image keeps the episode's rows aligned; the count says how many.
    std::fill(s.images[c].begin(), s.images[c].end(), std::uint8_t{0});
    (m.status == camera::MatchStatus::kTooFar ? frames_late_[c] : frames_missing_[c])
        .fetch_add(1, std::memory_order_relaxed);
  }
}

}  // namespace airec::host::bridge
