// Reads an episode file back: its layout, its rows, its figures. Used by `airec dataset` (check, info,
// recover) and the tests. Trusts nothing: a file that is not HDF5, or lacks a dataset, or has one of another
// shape, is an h5::Error naming the problem, never a crash.
#pragma once

#include <cstdint>
#include <filesystem>
#include <optional>
#include <span>
#include <string>
#include <utility>
#include <vector>

#include "recording/episode_layout.hpp"
#include "recording/hdf5_support.hpp"
#include "recording/sample_pool.hpp"

namespace airec::host::recording {

// What a dataset of a file is, as stored.
struct StoredDataset {
  bool exists = false;
  H5T_class_t type_class = H5T_NO_CLASS;
  std::size_t type_size_bytes = 0;
  bool type_signed = false;
  std::vector<std::uint64_t> dims;
  std::vector<std::uint64_t> chunk_dims;  // empty when not chunked

  // "float64", "uint8", "uint64", "int32", "string", ... as numpy would name it.
  std::string type_name() const;
  std::string shape_text() const;  // "(100, 20)"
};
StoredDataset inspect_dataset(hid_t file, const std::string& path);

// /recorder/flushed_samples: nullopt when the file has none; throws h5::Error when it is not one count (an
// integer dataset of one element, as the recorder writes it). Its value is not compared with the rows here.
std::optional<std::int64_t> read_flushed_samples(hid_t file);

class EpisodeFileReader {
 public:
  // Opens read-only; a file still marked as being written (an interrupted recording) is opened as a SWMR
  // reader. A file its writer left marked as open for a plain (non-SWMR) write, which no reader may open,
  // has that mark cleared first when `clear_write_marks` (as HDF5's h5clear -s does; recover only: it
  // modifies the file). Throws h5::Error when it is not an HDF5 file or its layout cannot be read.
  explicit EpisodeFileReader(const std::filesystem::path& path, bool clear_write_marks = false);

  const EpisodeLayout& layout() const { return layout_; }
  // Rows every dataset has (the smallest row count).
  std::int64_t rows() const { return rows_; }
  // /recorder/flushed_samples: rows known on disk; nullopt in a file without it.
  std::optional<std::int64_t> flushed_samples() const { return flushed_samples_; }
  // True when the file was still marked as being written (its writer did not close it).
  bool was_interrupted() const { return interrupted_; }
  // The figures of /figures (those given at start and those added at save).
  const std::vector<std::pair<std::string, double>>& figures() const { return figures_; }
  hid_t file() const { return file_.get(); }

  // Reads row `row` (< rows()) into `out`, whose spans must have the layout's sizes (a SamplePool slot for
  // this layout). Throws h5::Error.
  void read_sample(std::int64_t row, RecordingSample& out) const;
  // Reads only camera `camera`'s (layout index) image of row `row` into `out` (its image_bytes() long), for
  // a reader that wants the pictures and not the joints. Throws h5::Error.
  void read_camera_image(std::int64_t row, std::size_t camera, std::span<std::uint8_t> out) const;

 private:
  void read_row(const std::string& path, hid_t memory_type, std::int64_t row, void* out) const;

  std::filesystem::path path_;
  h5::Handle file_;
  EpisodeLayout layout_;
  std::int64_t rows_ = 0;
  std::optional<std::int64_t> flushed_samples_;
  bool interrupted_ = false;
  std::vector<std::pair<std::string, double>> figures_;
};

}  // namespace airec::host::recording
