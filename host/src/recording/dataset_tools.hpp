// `airec dataset`'s work, apart from its printing: validate a dataset folder against the layout ACT's loader
// reads (docs/dataset.md), and recover or discard interrupted episodes.
#pragma once

#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "recording/episode_layout.hpp"

namespace airec::host::recording {

// One episode file as stored, checked on its own.
struct EpisodeCheck {
  std::filesystem::path path;
  std::vector<std::string> problems;  // empty: the file has the layout
  bool readable = false;              // opened as HDF5
  bool interrupted = false;           // still marked as being written (a killed writer)
  std::int64_t rows = -1;             // T, when qpos could be read
  std::int64_t channels = -1;         // D
  std::optional<std::int64_t> flushed_samples;
  std::optional<bool> sim;
  std::vector<std::string> joint_names;
  std::vector<CameraLayout> cameras;  // from /observations/images
  double rate_Hz = 0.0;
  std::uintmax_t size_bytes = 0;
};
EpisodeCheck check_episode_file(const std::filesystem::path& path);

struct DatasetCheck {
  std::vector<EpisodeCheck> episodes;  // complete episodes, by index
  std::vector<EpisodeCheck> partials;  // interrupted ones
  std::vector<std::string> problems;   // every problem, each naming its file
  bool valid() const { return problems.empty(); }
};
// Throws std::filesystem::filesystem_error if `dir` cannot be listed.
DatasetCheck check_dataset(const std::filesystem::path& dir);

struct RecoveryOutcome {
  std::filesystem::path partial;
  std::filesystem::path kept;  // the new episode_<i>.hdf5, empty when discarded or failed
  std::int64_t kept_samples = 0;
  std::int64_t episode_steps = 0;  // what the episode was to have
  bool discarded = false;
  std::string error;  // non-empty: this partial is untouched
};
// For each episode_<i>.hdf5.partial of `dir`, in index order: with `discard`, delete it; else copy the
// samples its writer vouched for (/recorder/flushed_samples) into episode_<j>.hdf5, j the first index with no
// complete episode, and delete the partial (one with nothing flushed is deleted). Throws
// std::filesystem::filesystem_error if `dir` cannot be listed.
std::vector<RecoveryOutcome> recover_dataset(const std::filesystem::path& dir, bool discard);

}  // namespace airec::host::recording
