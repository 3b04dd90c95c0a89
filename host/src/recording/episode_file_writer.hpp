// One episode as an HDF5 file in the ACT/ALOHA layout (docs/dataset.md), written sample by sample.
//
// Crash safety: the file is created with the latest file format and switched to HDF5's single-writer /
// multiple-reader mode (H5Fstart_swmr_write, HDF5 >= 1.10), in which the library orders its metadata writes
// so that the file on disk is a readable HDF5 file at every moment, also after the writer is killed. flush()
// writes every sample appended so far and then records their count in /recorder/flushed_samples: a reader
// of an interrupted file trusts that many rows (later rows may be partly written). finish() leaves SWMR mode,
// adds the closing attributes, and the caller renames the file into place.
#pragma once

#include <cstdint>
#include <filesystem>
#include <string>
#include <utility>
#include <vector>

#include "recording/episode_layout.hpp"
#include "recording/hdf5_support.hpp"
#include "recording/sample_pool.hpp"

namespace airec::host::recording {

// The dataset paths, shared with the reader and `airec dataset check`.
inline constexpr const char* kQposPath = "/observations/qpos";
inline constexpr const char* kQvelPath = "/observations/qvel";
inline constexpr const char* kEffortPath = "/observations/effort";
inline constexpr const char* kImagesGroup = "/observations/images";
inline constexpr const char* kActionPath = "/action";
inline constexpr const char* kActionRawPath = "/action_raw";
inline constexpr const char* kLeaderQposPath = "/leader/qpos";
inline constexpr const char* kTimestampsPath = "/timestamps_ns";
inline constexpr const char* kFlushedSamplesPath = "/recorder/flushed_samples";
inline constexpr const char* kFiguresGroup = "/figures";
// Bumped when the layout changes in a way a reader must know.
inline constexpr std::int64_t kDatasetFormatVersion = 1;
inline constexpr const char* kCreatingSuffix = ".creating";

class EpisodeFileWriter {
 public:
  // Creates `path` (which must not exist), every dataset with zero rows and the root attributes, then
  // enters SWMR write mode. Until it is in SWMR mode the file is <path>.creating (a kill before that leaves
  // no unreadable file under the episode's name, only a leftover that `recover` deletes); the rename is
  // the constructor's last step. Throws h5::Error naming what failed.
  EpisodeFileWriter(const std::filesystem::path& path, const EpisodeLayout& layout);
  ~EpisodeFileWriter() = default;  // closes the file as it is (an unfinished episode stays readable)
  EpisodeFileWriter(const EpisodeFileWriter&) = delete;
  EpisodeFileWriter& operator=(const EpisodeFileWriter&) = delete;

  // Appends one row to every dataset. The sample's spans must have the layout's sizes. Throws h5::Error.
  void append(const RecordingSample& sample);
  // Everything appended is written; then /recorder/flushed_samples says so. Throws h5::Error.
  void flush();
  // flush(), close, reopen outside SWMR mode, add `closing_figures` to /figures, close. Throws h5::Error.
  void finish(const std::vector<std::pair<std::string, double>>& closing_figures);

  std::int64_t samples_appended() const { return rows_; }
  std::int64_t samples_flushed() const { return flushed_rows_; }
  const std::filesystem::path& path() const { return path_; }

 private:
  struct Column {
    h5::Handle dataset;
    hid_t memory_type;
    std::vector<hsize_t> row_dims;  // the dims of one row (empty: a scalar per row)
  };
  Column& add_column(hid_t parent, const std::string& name, hid_t file_type, hid_t memory_type,
                     std::vector<hsize_t> row_dims, hsize_t rows_per_chunk, const std::string& unit);
  void write_row(Column& column, const void* data);

  std::filesystem::path path_;
  EpisodeLayout layout_;
  h5::Handle file_;
  std::vector<Column> columns_;  // qpos, qvel, effort, action, action_raw, timestamps, [leader], images...
  h5::Handle flushed_samples_;
  std::int64_t rows_ = 0;
  std::int64_t flushed_rows_ = 0;
};

}  // namespace airec::host::recording
