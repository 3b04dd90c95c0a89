// Proof that the recorder's producer side never allocates: 5000 samples of the robot's layout (three
// cameras) are acquired, filled and committed, and as many offers are refused or dropped, on this thread
// while the writer thread writes them to HDF5; every operator new / malloc / calloc / realloc of this thread
// is counted (the writer thread's are not: it is not the real-time thread). Starting and saving the episode
// (which allocate: the pool, the file) are outside the count.
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <filesystem>
#include <thread>

#include "allocation_counter.hpp"
#include "recording/episode_recorder.hpp"
#include "recording_samples.hpp"

int main() {
  using namespace airec::host::recording;
  namespace fs = std::filesystem;
  if (!airec::test::allocation_counter_works()) {
    std::printf("FAIL: the allocation counter does not see allocations\n");
    return 1;
  }
  const fs::path dir = fs::temp_directory_path() / ("airec_recorder_alloc_" + std::to_string(::getpid()));
  fs::remove_all(dir);
  constexpr std::int64_t kSamples = 5000;
  int status = 0;
  {
    EpisodeRecorder rec(dir, RecorderOptions{.slot_count = 16, .flush_every_samples = 50});
    rec.start_episode(airec::test::robot_like_layout(kSamples, 48, 64));
    std::int64_t row = 0;
    const long allocations = airec::test::count_allocations_in([&] {
      while (!rec.episode_has_all_samples()) {
        if (RecordingSample* s = rec.try_acquire()) {
          airec::test::fill_sample(*s, row++);
          rec.commit(s);
        } else {
          std::this_thread::yield();  // a dropped sample: the producer goes on
        }
      }
      for (int i = 0; i < 1000; ++i) (void)rec.try_acquire();  // refused: the episode has all its samples
    });
    const RecorderCounters c = rec.counters();
    const SaveResult saved = rec.save_episode();
    std::printf("producer: %lld samples committed, %lld dropped, %lld refused: %ld allocations\n",
                static_cast<long long>(c.committed), static_cast<long long>(c.dropped),
                static_cast<long long>(c.refused), allocations);
    if (allocations != 0) status = 1;
    if (!saved.ok) {
      std::printf("FAIL: save: %s\n", saved.message.c_str());
      status = 1;
    }
    if (c.refused < 1000 || c.committed != kSamples) status = 1;
  }
  fs::remove_all(dir);
  std::printf(status == 0 ? "ok: the producer side allocates nothing\n" : "FAIL\n");
  return status;
}
