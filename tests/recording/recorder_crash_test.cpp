// The crash test: record_test_episodes (the real recorder) is killed with SIGKILL at 20 moments drawn from a
// seeded generator, into one dataset folder that grows across the kills. After each kill:
//   - every complete episode_<i>.hdf5 reads back whole, every value as written (samples are a function of
//     their row, tests/support/recording_samples.hpp), including the ones recovered after earlier kills;
//   - an interrupted episode is reported by check_dataset (what `airec dataset check` prints) as a .partial
//     naming its flushed samples;
//   - recover_dataset (`airec dataset recover`) keeps exactly the flushed samples, readable and equal to
//     what was written, under the next index; afterwards no .partial is left.
// Usage: recorder_crash_test RECORD_TEST_EPISODES [SEED]
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <filesystem>
#include <map>
#include <random>
#include <string>
#include <thread>

#include "recording/dataset_tools.hpp"
#include "recording/episode_file_reader.hpp"
#include "recording_samples.hpp"

namespace {

using namespace airec::host::recording;
namespace fs = std::filesystem;

constexpr std::int64_t kSteps = 40;  // about 45 ms of recording an episode, then its save
int g_failures = 0;

void fail(const std::string& what) {
  std::printf("FAIL %s\n", what.c_str());
  ++g_failures;
}

// Every row of `path` as written; returns its row count (-1 if unreadable).
std::int64_t verify_episode(const fs::path& path) {
  try {
    EpisodeFileReader reader(path);
    SamplePool buffer(reader.layout(), 1);
    RecordingSample* s = buffer.try_acquire();
    for (std::int64_t row = 0; row < reader.rows(); ++row) {
      reader.read_sample(row, *s);
      if (const std::string m = airec::test::sample_mismatch(*s, row); !m.empty()) {
        fail(path.filename().string() + ": " + m);
        return -1;
      }
    }
    return reader.rows();
  } catch (const std::exception& e) {
    fail(path.filename().string() + ": " + e.what());
    return -1;
  }
}

pid_t start_recorder(const char* program, const fs::path& dir) {
  const pid_t pid = ::fork();
  if (pid == 0) {
    if (FILE* null = std::fopen("/dev/null", "w"))
      ::dup2(::fileno(null), STDOUT_FILENO);  // its "saved" lines
    // Many episodes of kSteps samples at ~1 kHz, flushed every 10 samples; killed long before the end.
    ::execl(program, program, dir.c_str(), "1000", std::to_string(kSteps).c_str(), "1000", "10",
            static_cast<char*>(nullptr));
    std::_Exit(127);
  }
  return pid;
}

}  // namespace

int main(int argc, char** argv) {
  if (argc < 2) {
    std::fprintf(stderr, "usage: %s RECORD_TEST_EPISODES [SEED]\n", argv[0]);
    return 2;
  }
  const unsigned seed = argc > 2 ? static_cast<unsigned>(std::stoul(argv[2])) : 20261221u;
  std::mt19937 random(seed);
  // 20..400 ms: from inside the first episode's creation to the middle of the eighth or so.
  std::uniform_int_distribution<int> kill_after_us(20'000, 400'000);
  const fs::path dir = fs::temp_directory_path() / ("airec_crash_test_" + std::to_string(::getpid()));
  fs::remove_all(dir);
  fs::create_directories(dir);

  std::map<int, std::int64_t> expected_rows;  // complete episodes so far: index -> rows
  int with_partial = 0, recovered_samples = 0;
  for (int kill_no = 1; kill_no <= 20; ++kill_no) {
    const int delay_us = kill_after_us(random);
    const pid_t pid = start_recorder(argv[1], dir);
    std::this_thread::sleep_for(std::chrono::microseconds(delay_us));
    ::kill(pid, SIGKILL);
    int status = 0;
    ::waitpid(pid, &status, 0);
    const std::string trial =
        "kill " + std::to_string(kill_no) + " after " + std::to_string(delay_us / 1000) + " ms";

    const DatasetCheck check = check_dataset(dir);
    // Complete episodes: the earlier ones untouched, the new ones whole.
    for (const auto& e : check.episodes) {
      const int index = std::stoi(e.path.stem().string().substr(8));
      const std::int64_t rows = verify_episode(e.path);
      const auto known = expected_rows.find(index);
      if (known != expected_rows.end() && known->second != rows)
        fail(trial + ": " + e.path.filename().string() + " had " + std::to_string(known->second) +
             " rows, now " + std::to_string(rows));
      if (known == expected_rows.end()) {
        if (rows != kSteps)
          fail(trial + ": new " + e.path.filename().string() + " has " + std::to_string(rows) + " rows");
        expected_rows[index] = rows;
      }
    }
    if (check.partials.size() > 1) fail(trial + ": more than one .partial");
    std::int64_t flushed = 0;
    for (const auto& p : check.partials) {
      ++with_partial;
      bool named = false;
      for (const auto& problem : check.problems)
        named |= problem.find(p.path.filename().string() + ": an interrupted episode") == 0;
      if (!named) fail(trial + ": check does not report " + p.path.filename().string());
      // Unreadable only when killed during save's closing reopen; recover clears that mark.
      flushed = p.flushed_samples.value_or(-1);
    }

    const std::vector<RecoveryOutcome> outcomes = recover_dataset(dir, /*discard=*/false);
    for (const auto& o : outcomes) {
      if (!o.error.empty()) {
        fail(trial + ": recover: " + o.error);
        continue;
      }
      if (flushed >= 0 && o.kept_samples != flushed)
        fail(trial + ": recover kept " + std::to_string(o.kept_samples) + " samples, check reported " +
             std::to_string(flushed) + " flushed");
      if (o.kept_samples % 10 != 0 && o.kept_samples != kSteps)
        fail(trial + ": recover kept " + std::to_string(o.kept_samples) + " samples, not a flush boundary");
      if (o.kept.empty()) continue;  // nothing was flushed: discarded
      const std::int64_t rows = verify_episode(o.kept);
      if (rows != o.kept_samples)
        fail(trial + ": the recovered episode reads " + std::to_string(rows) + " rows");
      expected_rows[std::stoi(o.kept.stem().string().substr(8))] = rows;
      recovered_samples += static_cast<int>(rows);
    }
    const DatasetCheck after = check_dataset(dir);
    if (!after.partials.empty()) fail(trial + ": a .partial is left after recover");
    if (after.episodes.size() != expected_rows.size()) fail(trial + ": episode count changed after recover");
    std::printf("%s: %zu complete episode(s), %s\n", trial.c_str(), check.episodes.size(),
                outcomes.empty() ? "no partial"
                : outcomes.front().kept.empty()
                    ? "partial with nothing flushed, discarded"
                    : ("partial recovered with " + std::to_string(outcomes.front().kept_samples) + " samples")
                          .c_str());
  }
  // The folder is what a user would train on: consecutive indices and every episode as written.
  const DatasetCheck final_check = check_dataset(dir);
  for (const auto& p : final_check.problems)
    if (p.find("consecutive") != std::string::npos) fail("final: " + p);
  std::printf(
      "seed %u: 20 kills, %d with an interrupted episode, %d samples recovered, %zu episodes, %d "
      "failure(s)\n",
      seed, with_partial, recovered_samples, expected_rows.size(), g_failures);
  fs::remove_all(dir);
  return g_failures == 0 ? 0 : 1;
}
