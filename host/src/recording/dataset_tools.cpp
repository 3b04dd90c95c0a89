#include "recording/dataset_tools.hpp"

#include <algorithm>

#include "recording/episode_file_reader.hpp"
#include "recording/episode_file_writer.hpp"
#include "recording/hdf5_support.hpp"

namespace airec::host::recording {

namespace {

// Checks a T x D float64 dataset (ACT reads qpos, qvel, effort and action as float arrays).
void check_matrix(hid_t f, const std::string& path, EpisodeCheck& c, std::vector<std::string>& p,
                  std::int64_t want_columns) {
  const StoredDataset d = inspect_dataset(f, path);
  if (!d.exists) {
    p.push_back(path + " is missing");
    return;
  }
  if (d.type_name() != "float64") p.push_back(path + " is " + d.type_name() + ", not float64");
  if (d.dims.size() != 2) {
    p.push_back(path + " has shape " + d.shape_text() + ", not T x D");
    return;
  }
  const auto rows = static_cast<std::int64_t>(d.dims[0]);
  const auto cols = static_cast<std::int64_t>(d.dims[1]);
  if (c.rows >= 0 && rows != c.rows)
    p.push_back(path + " has " + std::to_string(rows) + " rows, qpos " + std::to_string(c.rows));
  if (want_columns >= 0 && cols != want_columns)
    p.push_back(path + " has shape " + d.shape_text() + ": " + std::to_string(want_columns) +
                " columns expected");
}

// /timestamps_ns strictly increasing, read in blocks: the row count is the file's word (a damaged file may
// declare 2^40 rows it never stored), so it must not size one allocation. A block of unwritten rows reads as
// the fill value, not increasing, which ends the scan there.
void check_increasing_timestamps(hid_t f, std::uint64_t rows, std::vector<std::string>& p) {
  constexpr std::uint64_t kBlockRows = 64 * 1024;
  h5::Handle ds(H5Dopen2(f, kTimestampsPath, H5P_DEFAULT));
  h5::Handle space(ds.valid() ? H5Dget_space(ds.get()) : H5I_INVALID_HID);
  std::vector<std::uint64_t> times(static_cast<std::size_t>(std::min(rows, kBlockRows)));
  std::uint64_t previous = 0;
  for (std::uint64_t start = 0; start < rows; start += kBlockRows) {
    const hsize_t offset = start, count = std::min(kBlockRows, rows - start);
    h5::Handle memory(H5Screate_simple(1, &count, nullptr));
    if (!space.valid() || !memory.valid() ||
        H5Sselect_hyperslab(space.get(), H5S_SELECT_SET, &offset, nullptr, &count, nullptr) < 0 ||
        H5Dread(ds.get(), H5T_NATIVE_UINT64, memory.get(), space.get(), H5P_DEFAULT, times.data()) < 0) {
      p.push_back(std::string(kTimestampsPath) + " cannot be read");
      return;
    }
    for (std::uint64_t i = 0; i < count; ++i) {
      if (start + i > 0 && times[i] <= previous) {
        p.push_back(std::string(kTimestampsPath) + " is not increasing at row " + std::to_string(start + i));
        return;
      }
      previous = times[i];
    }
  }
}

void check_contents(hid_t f, EpisodeCheck& c) {
  std::vector<std::string>& p = c.problems;
  if (!h5::read_bool_attribute(f, "sim"))
    p.push_back("root attribute 'sim' (bool) is missing");
  else
    c.sim = h5::read_bool_attribute(f, "sim");
  const bool ours = h5::read_int_attribute(f, "airec_dataset_format").has_value();
  if (auto names = h5::read_string_array_attribute(f, "joint_names")) {
    c.joint_names = *names;
    if (c.joint_names.size() > static_cast<std::size_t>(kMaxChannelCount))
      p.push_back(std::to_string(c.joint_names.size()) + " joint names, more than " +
                  std::to_string(kMaxChannelCount));
  } else if (ours)
    p.push_back("root attribute 'joint_names' is missing");
  c.rate_Hz = h5::read_double_attribute(f, "rate_Hz").value_or(0.0);

  const StoredDataset qpos = inspect_dataset(f, kQposPath);
  if (qpos.exists && qpos.dims.size() == 2) {
    c.rows = static_cast<std::int64_t>(qpos.dims[0]);
    c.channels = static_cast<std::int64_t>(qpos.dims[1]);
  }
  const std::int64_t d = c.channels;
  check_matrix(f, kQposPath, c, p,
               c.joint_names.empty() ? -1 : static_cast<std::int64_t>(c.joint_names.size()));
  check_matrix(f, kQvelPath, c, p, d);
  check_matrix(f, kEffortPath, c, p, d);
  check_matrix(f, kActionPath, c, p, d);
  if (ours) {
    check_matrix(f, kActionRawPath, c, p, d);
    if (const StoredDataset leader = inspect_dataset(f, kLeaderQposPath); leader.exists) {
      check_matrix(f, kLeaderQposPath, c, p, -1);
      if (leader.dims.size() == 2 && leader.dims[1] > static_cast<std::uint64_t>(kMaxChannelCount))
        p.push_back(std::string(kLeaderQposPath) + " has " + std::to_string(leader.dims[1]) +
                    " columns, more than " + std::to_string(kMaxChannelCount));
    }
    const StoredDataset t = inspect_dataset(f, kTimestampsPath);
    if (!t.exists) {
      p.push_back(std::string(kTimestampsPath) + " is missing");
    } else if (t.type_name() != "uint64" || t.dims.size() != 1) {
      p.push_back(std::string(kTimestampsPath) + " is " + t.type_name() + " " + t.shape_text() +
                  ", not uint64 (T,)");
    } else if (c.rows >= 0 && static_cast<std::int64_t>(t.dims[0]) != c.rows) {
      p.push_back(std::string(kTimestampsPath) + " has " + std::to_string(t.dims[0]) + " rows, qpos " +
                  std::to_string(c.rows));
    } else if (t.dims[0] > 1) {
      check_increasing_timestamps(f, t.dims[0], p);
    }
    const std::int64_t steps = h5::read_int_attribute(f, "episode_steps").value_or(0);
    if (steps > 0 && c.rows >= 0 && c.rows != steps)
      p.push_back("has " + std::to_string(c.rows) + " samples, its episode_steps is " +
                  std::to_string(steps));
  }

  if (!h5::exists(f, kImagesGroup)) {
    p.push_back(std::string(kImagesGroup) + " is missing (ACT reads at least one camera)");
    return;
  }
  h5::Handle images(H5Gopen2(f, kImagesGroup, H5P_DEFAULT));
  if (!images.valid()) {
    p.push_back(std::string(kImagesGroup) + " is not a group");
    return;
  }
  const std::vector<std::string> names = h5::member_names(images.get());
  if (names.empty()) p.push_back(std::string(kImagesGroup) + " holds no camera");
  for (const auto& name : names) {
    const std::string path = std::string(kImagesGroup) + "/" + name;
    const StoredDataset img = inspect_dataset(f, path);
    if (!img.exists) {
      p.push_back(path + " is not a dataset");
      continue;
    }
    if (img.type_name() != "uint8" || img.dims.size() != 4 || img.dims[3] != kImageChannels) {
      p.push_back(path + " is " + img.type_name() + " " + img.shape_text() + ", not uint8 T x H x W x 3");
      continue;
    }
    if (img.dims[1] < 1 || img.dims[1] > kMaxImageSide_px || img.dims[2] < 1 ||
        img.dims[2] > kMaxImageSide_px) {
      p.push_back(path + " has images of " + std::to_string(img.dims[1]) + " x " +
                  std::to_string(img.dims[2]) + " px, outside 1.." + std::to_string(kMaxImageSide_px) +
                  " each");
      continue;
    }
    if (c.rows >= 0 && static_cast<std::int64_t>(img.dims[0]) != c.rows)
      p.push_back(path + " has " + std::to_string(img.dims[0]) + " images, qpos " + std::to_string(c.rows) +
                  " rows");
    c.cameras.push_back({name, static_cast<int>(img.dims[1]), static_cast<int>(img.dims[2])});
  }
  if (auto listed = h5::read_string_array_attribute(f, "camera_names")) {
    std::vector<std::string> a = *listed, b = names;
    std::sort(a.begin(), a.end());
    if (a != b)
      p.push_back("root attribute camera_names does not list the cameras of " + std::string(kImagesGroup));
  }
  if (c.rows == 0) p.push_back("holds no sample");
}

}  // namespace

EpisodeCheck check_episode_file(const std::filesystem::path& path) {
  h5::silence_library_errors();
  EpisodeCheck c;
  c.path = path;
  std::error_code ec;
  c.size_bytes = std::filesystem::file_size(path, ec);
  const std::string where = path.string();
  if (!std::filesystem::is_regular_file(path, ec)) {
    c.problems.push_back("no such file");
    return c;
  }
  if (H5Fis_hdf5(where.c_str()) <= 0) {
    c.problems.push_back("not an HDF5 file");
    return c;
  }
  h5::Handle f(H5Fopen(where.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT));
  if (!f.valid()) {
    f = h5::Handle(H5Fopen(where.c_str(), H5F_ACC_RDONLY | H5F_ACC_SWMR_READ, H5P_DEFAULT));
    c.interrupted = f.valid();
  }
  if (!f.valid()) {
    c.problems.push_back("cannot be opened as HDF5 (damaged, or marked open by a killed writer)");
    return c;
  }
  c.readable = true;
  try {
    check_contents(f.get(), c);
  } catch (const std::exception& e) {
    c.problems.push_back(e.what());
  }
  try {
    c.flushed_samples = read_flushed_samples(f.get());
  } catch (const h5::Error& e) {
    c.problems.push_back(e.what());
  }
  // The writer records the count after the rows are on disk: more than the rows is a damaged file.
  if (c.flushed_samples && c.rows >= 0 && *c.flushed_samples > c.rows)
    c.problems.push_back(std::string(kFlushedSamplesPath) + " is " + std::to_string(*c.flushed_samples) +
                         ", beyond the " + std::to_string(c.rows) + " rows");
  return c;
}

DatasetCheck check_dataset(const std::filesystem::path& dir) {
  DatasetCheck result;
  const DatasetListing listing = list_dataset(dir);
  auto name = [](const std::filesystem::path& p) { return p.filename().string(); };
  if (listing.episodes.empty()) result.problems.push_back(dir.string() + ": no episode_<i>.hdf5 file");
  for (std::size_t k = 0; k < listing.episodes.size(); ++k) {
    const auto& [index, path] = listing.episodes[k];
    if (index != static_cast<int>(k)) {
      result.problems.push_back("indices are not consecutive from 0: episode_" + std::to_string(k) +
                                ".hdf5 is missing (next is " + name(path) + ")");
      break;
    }
  }
  for (const auto& [index, path] : listing.episodes) {
    EpisodeCheck c = check_episode_file(path);
    if (c.interrupted) c.problems.push_back("still marked as being written by a recorder");
    for (const auto& p : c.problems) result.problems.push_back(name(path) + ": " + p);
    result.episodes.push_back(std::move(c));
  }
  for (const auto& [index, path] : listing.partials) {
    EpisodeCheck c = check_episode_file(path);
    std::string what = name(path) + ": an interrupted episode";
    if (c.flushed_samples) what += " (" + std::to_string(*c.flushed_samples) + " samples flushed)";
    result.problems.push_back(what + "; run 'airec dataset recover' to keep them, or with --discard");
    result.partials.push_back(std::move(c));
  }
  // Across episodes: ACT stacks them into one tensor.
  const EpisodeCheck* first = nullptr;
  for (const auto& c : result.episodes) {
    if (!c.readable || c.rows < 0) continue;
    if (!first) {
      first = &c;
      continue;
    }
    const std::string n = name(c.path), f = name(first->path);
    if (c.rows != first->rows)
      result.problems.push_back(n + ": " + std::to_string(c.rows) + " samples, " + f + " " +
                                std::to_string(first->rows) + " (ACT needs equal lengths)");
    if (c.channels != first->channels)
      result.problems.push_back(n + ": " + std::to_string(c.channels) + " channels, " + f + " " +
                                std::to_string(first->channels));
    else if (c.joint_names != first->joint_names)
      result.problems.push_back(n + ": joint names differ from " + f + "'s");
    if (c.cameras != first->cameras)
      result.problems.push_back(n + ": cameras or image sizes differ from " + f + "'s");
    if (c.sim != first->sim) result.problems.push_back(n + ": root attribute sim differs from " + f + "'s");
    if (c.rate_Hz != first->rate_Hz) result.problems.push_back(n + ": rate_Hz differs from " + f + "'s");
  }
  return result;
}

std::vector<RecoveryOutcome> recover_dataset(const std::filesystem::path& dir, bool discard) {
  std::vector<RecoveryOutcome> outcomes;
  const DatasetListing listing = list_dataset(dir);
  // Leftovers of a recorder killed while creating a file, or of a recover killed while writing one: no
  // sample is only there.
  for (const auto& other : listing.others) {
    std::string n = other.filename().string();
    bool stripped = false, partial = false;
    for (bool again = true; again;) {
      again = false;
      for (const std::string_view suffix :
           {std::string_view(kCreatingSuffix), std::string_view(".recovering")}) {
        if (n.size() > suffix.size() && n.ends_with(suffix)) {
          n.resize(n.size() - suffix.size());
          stripped = again = true;
        }
      }
    }
    std::error_code ec;
    if (stripped && parse_episode_index(n, partial)) std::filesystem::remove(other, ec);
  }
  for (const auto& [index, partial] : listing.partials) {
    RecoveryOutcome o;
    o.partial = partial;
    std::error_code ec;
    if (discard) {
      o.discarded = std::filesystem::remove(partial, ec);
      if (ec) o.error = ec.message();
      outcomes.push_back(o);
      continue;
    }
    std::filesystem::path scratch;
    try {
      EpisodeFileReader reader(partial, /*clear_write_marks=*/true);
      const EpisodeLayout& layout = reader.layout();
      o.episode_steps = layout.episode_steps;
      // Rows past the last flush may be partly written: keep only what the writer vouched for.
      o.kept_samples = std::min(reader.rows(), reader.flushed_samples().value_or(reader.rows()));
      if (o.kept_samples == 0) {
        std::filesystem::remove(partial);
        o.discarded = true;
        outcomes.push_back(o);
        continue;
      }
      const int target = next_complete_index(list_dataset(dir));
      scratch = dir / (episode_file_name(target) + ".recovering");
      std::filesystem::remove(scratch, ec);  // left by an earlier recover that was itself interrupted
      SamplePool buffer(layout, 1);
      RecordingSample* row = buffer.try_acquire();
      {
        EpisodeFileWriter writer(scratch, layout);
        for (std::int64_t i = 0; i < o.kept_samples; ++i) {
          reader.read_sample(i, *row);
          writer.append(*row);
        }
        writer.finish(
            {{"recovered_from_partial", 1.0}, {"recovered_samples", static_cast<double>(o.kept_samples)}});
      }
      const std::filesystem::path kept = dir / episode_file_name(target);
      if (std::filesystem::exists(kept)) throw std::runtime_error(kept.string() + " exists already");
      std::filesystem::rename(scratch, kept);
      std::filesystem::remove(partial);
      o.kept = kept;
    } catch (const std::exception& e) {
      o.error = e.what();
      if (!scratch.empty()) std::filesystem::remove(scratch, ec);
    }
    outcomes.push_back(o);
  }
  return outcomes;
}

}  // namespace airec::host::recording
