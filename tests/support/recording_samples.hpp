// A test episode layout like the robot's (both arms' joints and grippers, torso, head; three cameras) and
// sample contents that are a pure function of the sample's row, so that a reader can check every value it
// reads back without having kept what was written (the crash test's child is killed; its parent checks).
#pragma once

#include <cstddef>
#include <cstdint>
#include <string>

#include "recording/episode_layout.hpp"
#include "recording/sample_pool.hpp"

namespace airec::test {

// 2 x (8 joints + gripper) + torso lift + head pan/tilt = 21 follower channels; 2 x 9 leader channels.
inline host::recording::EpisodeLayout robot_like_layout(std::int64_t episode_steps, int image_height_px = 24,
                                                        int image_width_px = 32) {
  host::recording::EpisodeLayout layout;
  for (const char* side : {"left", "right"}) {
    for (int j = 1; j <= 8; ++j)
      layout.joint_names.push_back(std::string(side) + "_joint" + std::to_string(j));
    layout.joint_names.push_back(std::string(side) + "_gripper");
  }
  for (const char* n : {"torso_lift", "head_pan", "head_tilt"}) layout.joint_names.push_back(n);
  for (const char* c : {"head", "left_wrist", "right_wrist"})
    layout.cameras.push_back({c, image_height_px, image_width_px});
  layout.leader_channel_count = 18;
  layout.episode_steps = episode_steps;
  layout.sim = true;
  layout.attributes.task = "pick the cube";
  layout.attributes.target_index = 2;
  layout.attributes.shc_enabled = true;
  layout.attributes.calibration_id = "leaders-2026-12-20";
  layout.attributes.config_hash = "sha256:0123abcd";
  layout.attributes.figures = {{"latency_p99_ms", 1.25}, {"tracking_rms_rad", 0.01}};
  return layout;
}

// The value of element `i` of array `which` (0 qpos .. 5 leader) at `row`: distinct everywhere, exact in
// double.
inline double sample_value(std::int64_t row, int which, std::size_t i) {
  return static_cast<double>(row) * 0.5 + static_cast<double>(which) * 1000.0 +
         static_cast<double>(i) * 0.03125;
}
inline std::uint8_t pixel_value(std::int64_t row, std::size_t camera, std::size_t byte) {
  return static_cast<std::uint8_t>((static_cast<std::size_t>(row) * 7 + camera * 31 + byte * 13 + byte / 97) &
                                   0xFF);
}
inline std::uint64_t sample_time_ns(std::int64_t row) {
  return 1'000'000'000ULL + static_cast<std::uint64_t>(row) * 20'000'000ULL;
}

// Fills a sample as row `row`. Allocation-free (the no-allocation proof calls it on the producer thread).
inline void fill_sample(host::recording::RecordingSample& s, std::int64_t row) {
  s.timestamp_ns = sample_time_ns(row);
  std::span<double>* arrays[] = {&s.qpos, &s.qvel, &s.effort, &s.action, &s.action_raw, &s.leader_qpos};
  for (int w = 0; w < 6; ++w)
    for (std::size_t i = 0; i < arrays[w]->size(); ++i) (*arrays[w])[i] = sample_value(row, w, i);
  for (std::size_t c = 0; c < s.images.size(); ++c)
    for (std::size_t b = 0; b < s.images[c].size(); ++b) s.images[c][b] = pixel_value(row, c, b);
}

// The first difference between `s` and row `row`, or an empty string.
inline std::string sample_mismatch(const host::recording::RecordingSample& s, std::int64_t row) {
  const std::string at = "row " + std::to_string(row) + ": ";
  if (s.timestamp_ns != sample_time_ns(row)) return at + "timestamp";
  const std::span<double> arrays[] = {s.qpos, s.qvel, s.effort, s.action, s.action_raw, s.leader_qpos};
  const char* names[] = {"qpos", "qvel", "effort", "action", "action_raw", "leader_qpos"};
  for (int w = 0; w < 6; ++w)
    for (std::size_t i = 0; i < arrays[w].size(); ++i)
      if (arrays[w][i] != sample_value(row, w, i)) return at + names[w] + "[" + std::to_string(i) + "]";
  for (std::size_t c = 0; c < s.images.size(); ++c)
    for (std::size_t b = 0; b < s.images[c].size(); ++b)
      if (s.images[c][b] != pixel_value(row, c, b))
        return at + "image " + std::to_string(c) + " byte " + std::to_string(b);
  return {};
}

}  // namespace airec::test
