// EpisodeSampler: what `airec bridge --record` puts in each sample, driven here as the loop drives it (the
// pipeline stepped by timestamped frames, on_step after each wake), recorded by the real EpisodeRecorder and
// read back from the file. The cameras are FrameRings filled by the test in the capture thread's place.
#include "bridge/episode_sampler.hpp"

#include <gtest/gtest.h>

#include <chrono>
#include <cmath>
#include <filesystem>
#include <thread>

#include <unistd.h>

#include "bridge_test_config.hpp"
#include "bridge_test_frames.hpp"
#include "recording/episode_file_reader.hpp"

namespace airec::host::bridge {
namespace {

using testing::follower_frame;
using testing::leader_frame;

constexpr std::uint64_t kMs = 1'000'000;
// The session clock is CLOCK_MONOTONIC plus this (BridgeLoop::session_offset_ns); the rings stamp monotonic.
constexpr std::uint64_t kOffsetNs = 5'000 * kMs;
constexpr int kHeight = 24, kWidth = 32;

recording::EpisodeLayout bridge_layout(int cameras) {
  recording::EpisodeLayout l;
  l.joint_names = recording::robot_channel_names();
  l.leader_channel_count = kRecordedLeaderChannels;
  l.rate_Hz = 50.0;
  l.episode_steps = 0;
  for (int c = 0; c < cameras; ++c) l.cameras.push_back({c == 0 ? "head" : "left_wrist", kHeight, kWidth});
  return l;
}

void write_frame(camera::FrameRing& ring, std::uint64_t session_ns, std::uint32_t sequence,
                 std::uint8_t value) {
  auto image = ring.begin_write();
  ASSERT_FALSE(image.empty());
  std::fill(image.begin(), image.end(), value);
  ring.end_write(static_cast<std::int64_t>(session_ns - kOffsetNs), sequence);
}

class EpisodeSamplerTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = std::filesystem::temp_directory_path() /
           ("episode_sampler_test_" + std::to_string(::getpid()) + "_" +
            ::testing::UnitTest::GetInstance()->current_test_info()->name());
    std::filesystem::remove_all(dir_);
  }
  void TearDown() override { std::filesystem::remove_all(dir_); }

  // The loop's work for one millisecond at t: both followers report q_follower, both leaders q_leader, then
  // the sampler looks (as BridgeLoop::run calls it after the pipeline stepped to the wake's time).
  void step(BridgePipeline& p, EpisodeSampler& s, std::uint64_t t, double q_leader, double q_follower,
            bool follower_reports = true) {
    auto drain = [](const OutputFrame&, std::uint64_t) {};
    p.advance_to(t, drain);
    for (const link::Arm arm : {link::Arm::kLeft, link::Arm::kRight}) {
      if (!p.arm_enabled(arm)) continue;
      if (follower_reports) p.on_frame(Bus::kFollower, follower_frame(arm, q_follower), t);
      p.clear_outputs();
      p.on_frame(Bus::kLeader, leader_frame(arm, ++leader_sequence_, q_leader), t);
      p.clear_outputs();
    }
    s.on_step(t, p);
  }

  std::filesystem::path dir_;
  std::uint16_t leader_sequence_ = 0;
};

TEST_F(EpisodeSamplerTest, SamplesEveryPeriodWithTheBridgesStatesInTheRecordersChannelOrder) {
  BridgeConfig config = testing::test_bridge_config();
  config.arms[1].enabled = false;  // the right arm's columns must be NaN
  config.engage_on_start = true;
  BridgePipeline pipeline(config);
  recording::EpisodeRecorder recorder(dir_);
  camera::FrameRing head(3, kWidth, kHeight);
  camera::FrameRing wrist(3, kWidth, kHeight);  // never written: a camera with no frame at all
  EpisodeSampler sampler(recorder, 50.0, kOffsetNs, {{&head, 5 * kMs}, {&wrist, 5 * kMs}});
  const recording::EpisodeLayout layout = bridge_layout(2);

  const std::uint64_t t0 = kOffsetNs + 1000 * kMs;
  // Before an episode: nothing is taken.
  for (int k = 0; k < 50; ++k) step(pipeline, sampler, t0 + k * kMs, 0.1, 0.1);
  recorder.start_episode(layout);
  sampler.begin_episode(layout);
  // 100 ms of follower ramp from 0.1 rad at 1 rad/s (so qvel is known: 1 rad/s), the head camera at 100 Hz
  // with its frames 2 ms before each sample grid point, value = frame number; none after 60 ms (late).
  const std::uint64_t start = t0 + 50 * kMs;
  for (int k = 0; k <= 100; ++k) {
    const std::uint64_t t = start + k * kMs;
    if (k % 10 == 8 && k < 60)
      write_frame(head, t, static_cast<std::uint32_t>(k), static_cast<std::uint8_t>(k));
    step(pipeline, sampler, t, 0.1 + 0.001 * k, 0.1 + 0.001 * k);
  }
  const EpisodeSampleFigures figures = sampler.figures();
  sampler.end_episode();
  ASSERT_TRUE(recorder.save_episode({}).ok);

  // Samples at 0, 20, ..., 100 ms: six.
  EXPECT_EQ(figures.samples, 6);
  EXPECT_EQ(figures.late_samples, 0);
  EXPECT_EQ(figures.frames_missing[1], 6);  // the wrist ring never had a frame
  EXPECT_EQ(figures.frames_missing[0], 1);  // the first sample came before the head's first frame
  EXPECT_EQ(figures.frames_late[0], 2);     // 80 and 100 ms: the newest frame is 28 / 48 ms old
  EXPECT_GT(figures.commands_sent, 0);

  recording::EpisodeFileReader reader(dir_ / "episode_0.hdf5");
  ASSERT_EQ(reader.rows(), 6);
  recording::SamplePool pool(layout, 1);
  recording::RecordingSample* s = pool.try_acquire();
  for (std::int64_t row = 0; row < 6; ++row) {
    SCOPED_TRACE(row);
    reader.read_sample(row, *s);
    const double q = 0.1 + 0.001 * 20.0 * static_cast<double>(row);
    EXPECT_EQ(s->timestamp_ns, start + static_cast<std::uint64_t>(row) * 20 * kMs);
    for (int j = 0; j < 8; ++j) {
      EXPECT_NEAR(s->qpos[static_cast<std::size_t>(j)], q, 1e-4) << j;  // the wire's 1e-4 rad
      EXPECT_NEAR(s->leader_qpos[static_cast<std::size_t>(j)], q, 1e-4) << j;
      EXPECT_TRUE(std::isfinite(s->action[static_cast<std::size_t>(j)])) << j;
      EXPECT_TRUE(std::isfinite(s->action_raw[static_cast<std::size_t>(j)])) << j;
      if (row == 0)
        EXPECT_TRUE(std::isnan(s->qvel[static_cast<std::size_t>(j)]));  // no earlier state in this episode
      else
        EXPECT_NEAR(s->qvel[static_cast<std::size_t>(j)], 1.0, 0.02) << j;
    }
    EXPECT_NEAR(s->qpos[8], 0.4, 1e-4);         // the left gripper in column 9
    EXPECT_NEAR(s->leader_qpos[8], 0.5, 1e-6);  // the left trigger
    for (std::size_t c = 9; c < 21; ++c) {      // the right arm (disabled), torso, head
      EXPECT_TRUE(std::isnan(s->qpos[c])) << c;
      EXPECT_TRUE(std::isnan(s->action[c])) << c;
    }
    for (std::size_t c = 9; c < 18; ++c) EXPECT_TRUE(std::isnan(s->leader_qpos[c])) << c;
    for (double e : s->effort) EXPECT_TRUE(std::isnan(e));
    // The head: the frame 2 ms before each sample, black where there was none near enough.
    const std::uint8_t want_head = row == 0 || row >= 4 ? 0 : static_cast<std::uint8_t>(20 * row - 2);
    EXPECT_EQ(s->images[0][0], want_head);
    EXPECT_EQ(s->images[0][s->images[0].size() - 1], want_head);
    EXPECT_EQ(s->images[1][0], 0);
  }
}

TEST_F(EpisodeSamplerTest, ALateWakeTakesOneSampleAndCountsTheMissedOnes) {
  BridgeConfig config = testing::test_bridge_config();
  BridgePipeline pipeline(config);
  recording::EpisodeRecorder recorder(dir_);
  EpisodeSampler sampler(recorder, 50.0, kOffsetNs, {});
  const recording::EpisodeLayout layout = bridge_layout(0);
  recorder.start_episode(layout);
  sampler.begin_episode(layout);
  const std::uint64_t t0 = kOffsetNs + 1000 * kMs;
  step(pipeline, sampler, t0, 0.0, 0.0);             // sample 1 at t0
  step(pipeline, sampler, t0 + 20 * kMs, 0.0, 0.0);  // sample 2
  step(pipeline, sampler, t0 + 85 * kMs, 0.0, 0.0);  // 40 and 60 missed, one sample at 85
  step(pipeline, sampler, t0 + 99 * kMs, 0.0, 0.0);  // not yet: the grid's next point is 100
  step(pipeline, sampler, t0 + 100 * kMs, 0.0, 0.0);
  const EpisodeSampleFigures f = sampler.figures();
  EXPECT_EQ(f.samples, 4);
  EXPECT_EQ(f.late_samples, 2);
  EXPECT_EQ(f.last_sample_ns - f.first_sample_ns, 100 * kMs);
  sampler.end_episode();
  // After end_episode nothing more is taken.
  step(pipeline, sampler, t0 + 200 * kMs, 0.0, 0.0);
  EXPECT_EQ(recorder.counters().committed, 4);
  // A new episode starts its figures and its grid afresh.
  recorder.discard_episode();
  recorder.start_episode(layout);
  sampler.begin_episode(layout);
  step(pipeline, sampler, t0 + 203 * kMs, 0.0, 0.0);
  EXPECT_EQ(sampler.figures().samples, 1);
  EXPECT_EQ(sampler.figures().late_samples, 0);
  EXPECT_EQ(sampler.figures().first_sample_ns, t0 + 203 * kMs);
  sampler.end_episode();
  recorder.discard_episode();
}

TEST_F(EpisodeSamplerTest, AFollowerSlowerThanTheRecordingRateRepeatsItsLastVelocity) {
  BridgeConfig config = testing::test_bridge_config();
  BridgePipeline pipeline(config);
  recording::EpisodeRecorder recorder(dir_);
  EpisodeSampler sampler(recorder, 50.0, kOffsetNs, {});
  const recording::EpisodeLayout layout = bridge_layout(0);
  recorder.start_episode(layout);
  sampler.begin_episode(layout);
  // FollowerStates at 10 Hz (the protocol's least), moving at 0.5 rad/s; samples at 50 Hz.
  const std::uint64_t t0 = kOffsetNs + 1000 * kMs;
  for (int k = 0; k <= 300; ++k) step(pipeline, sampler, t0 + k * kMs, 0.0, 0.0005 * k, k % 100 == 0);
  sampler.end_episode();
  ASSERT_TRUE(recorder.save_episode({}).ok);
  recording::EpisodeFileReader reader(dir_ / "episode_0.hdf5");
  ASSERT_EQ(reader.rows(), 16);
  recording::SamplePool pool(layout, 1);
  recording::RecordingSample* s = pool.try_acquire();
  for (std::int64_t row = 0; row < 16; ++row) {
    SCOPED_TRACE(row);
    reader.read_sample(row, *s);
    // The state of the last 100 ms boundary: held between states, as the follower last said.
    EXPECT_NEAR(s->qpos[0], 0.05 * static_cast<double>(row / 5), 1e-4);
    if (row < 5)
      EXPECT_TRUE(std::isnan(s->qvel[0]));  // one state so far: no difference yet
    else
      EXPECT_NEAR(s->qvel[0], 0.5, 2e-3);  // the last difference, repeated until the next state
  }
}

TEST_F(EpisodeSamplerTest, RefusesALayoutThatIsNotTheBridges) {
  recording::EpisodeRecorder recorder(dir_);
  camera::FrameRing head(3, kWidth, kHeight);
  EpisodeSampler sampler(recorder, 50.0, kOffsetNs, {{&head, 5 * kMs}});
  EXPECT_THROW(sampler.begin_episode(bridge_layout(0)), std::invalid_argument);  // camera count
  recording::EpisodeLayout small = bridge_layout(1);
  small.cameras[0].height_px = 16;
  EXPECT_THROW(sampler.begin_episode(small), std::invalid_argument);  // image size
  recording::EpisodeLayout channels = bridge_layout(1);
  channels.joint_names.pop_back();
  EXPECT_THROW(sampler.begin_episode(channels), std::invalid_argument);
  EXPECT_THROW(EpisodeSampler(recorder, 50.0, 0, {{nullptr, 0}}), std::invalid_argument);
}

}  // namespace
}  // namespace airec::host::bridge
