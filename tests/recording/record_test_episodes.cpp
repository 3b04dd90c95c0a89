// Records test episodes into a dataset folder through the real recorder, with contents that are a function of
// the row (tests/support/recording_samples.hpp), so that whoever reads the folder afterwards can check every
// value. The crash test kills it with SIGKILL at random moments; the CLI test uses its episodes as input.
//   record_test_episodes DIR EPISODES STEPS [PERIOD_US] [FLUSH_EVERY] [IMAGE_H IMAGE_W]
// PERIOD_US paces the producer (0: as fast as slots come free). It prints "episode <i> saved" per episode.
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <string>
#include <thread>

#include "recording/episode_recorder.hpp"
#include "recording_samples.hpp"

int main(int argc, char** argv) {
  using namespace airec::host::recording;
  if (argc < 4) {
    std::fprintf(stderr, "usage: %s DIR EPISODES STEPS [PERIOD_US] [FLUSH_EVERY] [IMAGE_H IMAGE_W]\n",
                 argv[0]);
    return 2;
  }
  const int episodes = std::atoi(argv[2]);
  const long steps = std::atol(argv[3]);
  const long period_us = argc > 4 ? std::atol(argv[4]) : 0;
  const long flush_every = argc > 5 ? std::atol(argv[5]) : 0;
  const int height = argc > 7 ? std::atoi(argv[6]) : 24;
  const int width = argc > 7 ? std::atoi(argv[7]) : 32;
  try {
    EpisodeRecorder rec(argv[1], RecorderOptions{.slot_count = 8, .flush_every_samples = flush_every});
    for (int e = 0; e < episodes; ++e) {
      const int index = rec.start_episode(airec::test::robot_like_layout(steps, height, width));
      std::int64_t row = 0;
      while (!rec.episode_has_all_samples()) {
        if (RecordingSample* s = rec.try_acquire()) {
          airec::test::fill_sample(*s, row++);
          rec.commit(s);
          if (period_us > 0) std::this_thread::sleep_for(std::chrono::microseconds(period_us));
        } else {
          std::this_thread::sleep_for(std::chrono::microseconds(100));
        }
      }
      const SaveResult saved = rec.save_episode({{"test_episode", static_cast<double>(e)}});
      if (!saved.ok) {
        std::fprintf(stderr, "save: %s\n", saved.message.c_str());
        return 1;
      }
      std::printf("episode %d saved\n", index);
      std::fflush(stdout);
    }
  } catch (const std::exception& e) {
    std::fprintf(stderr, "record_test_episodes: %s\n", e.what());
    return 1;
  }
  return 0;
}
