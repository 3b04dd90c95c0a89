// libFuzzer target, structure-aware: the input bytes do not become the file's bytes (fuzzing those would
// fuzz libhdf5's parser, not ours); they are read as a sequence of choices that describe an episode file,
// which is then built with HDF5's C API: which datasets exist, their dtypes, ranks, dims (declared up to
// 2^40 rows or pixels: HDF5 stores nothing for unwritten chunks, so a damaged or hostile file can declare
// them cheaply), chunking, contents (NaN, constant or decreasing timestamps), and the root attributes with
// wrong types, NaN or negative rates and counts, missing or duplicate joint names, cameras listed without
// images, /recorder/flushed_samples beyond the rows or of the wrong shape. Every choice's 0 (and every byte
// below 128) is the well-formed value, so the empty input is a valid episode and a mutation changes one
// thing. The project's own readers then run on the file: the checks of `airec dataset check`
// (check_episode_file), EpisodeFileReader (the layout it parses, a sample pool for it, read_sample and
// read_camera_image on the first rows), and parse_episode_index on a name from the input.
// Invariants: no crash, sanitizer report or escaped exception other than h5::Error; the reader's layout is
// one the recorder could allocate (bounded images and channel counts); a file check calls valid is one the
// reader opens with the same length. Built with -fsanitize=fuzzer or with episode_file_fuzz_driver.cpp.
#include <unistd.h>

#include <cmath>
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <limits>
#include <string>
#include <vector>

#include "fuzz_harness.hpp"
#include "recording/dataset_tools.hpp"
#include "recording/episode_file_reader.hpp"
#include "recording/episode_file_writer.hpp"
#include "recording/hdf5_support.hpp"
#include "recording/sample_pool.hpp"

namespace {

using namespace airec::host::recording;

// The builder never writes more than this per dataset (declared dims may be far larger: left unwritten).
constexpr std::uint64_t kMaxWrittenBytes = 256 * 1024;
// Rows the readers are asked for, per input.
constexpr std::int64_t kMaxRowsRead = 6;

// The input read as choices; past its end every choice is 0 (well-formed).
class Choices {
 public:
  Choices(const std::uint8_t* data, std::size_t size) : data_(data), size_(size) {}
  std::uint8_t byte() { return at_ < size_ ? data_[at_++] : 0; }
  // 0 for a byte below 128 (half of random bytes keep a field well-formed), else 1 .. n-1.
  std::size_t pick(std::size_t n) {
    const std::uint8_t b = byte();
    return b < 128 || n < 2 ? 0 : 1 + (b - 128) % (n - 1);
  }
  template <typename T, std::size_t N>
  T from(const T (&table)[N]) {
    return table[pick(N)];
  }
  std::uint64_t u64() {
    std::uint64_t v = 0;
    for (int i = 0; i < 8; ++i) v |= static_cast<std::uint64_t>(byte()) << (8 * i);
    return v;
  }

 private:
  const std::uint8_t* data_;
  std::size_t size_;
  std::size_t at_ = 0;
};

constexpr std::uint64_t kHuge = std::uint64_t{1} << 40;

// The dtypes a dataset may be given; index 0 means "its own".
hid_t stored_type(std::size_t choice, hid_t own) {
  switch (choice) {
    case 1:
      return H5T_IEEE_F32LE;
    case 2:
      return H5T_STD_U8LE;
    case 3:
      return H5T_STD_U64LE;
    case 4:
      return H5T_STD_I32LE;
    case 5:
      return H5T_STD_I64BE;
    case 6:
      return H5T_IEEE_F64BE;
    default:
      return own;
  }
}

// Fills a dataset's bytes (element_bytes each, row_elements per row) as the input chooses.
using FillFunction = void (*)(std::vector<std::uint8_t>& bytes, std::size_t element_bytes, hid_t type,
                              std::uint64_t row_elements, Choices& in);

void fill_values(std::vector<std::uint8_t>& bytes, std::size_t element_bytes, hid_t type,
                 std::uint64_t row_elements, Choices& in) {
  const std::size_t mode = in.pick(5);
  const std::size_t n = bytes.size() / element_bytes;
  const bool is_float = H5Tget_class(type) == H5T_FLOAT;
  const std::size_t corrupt_at = in.byte() % (n ? n : 1);
  for (std::size_t i = 0; i < n; ++i) {
    const std::uint64_t row = row_elements ? i / row_elements : i;
    double v =
        1e9 + static_cast<double>(row) * 2e7 + static_cast<double>(i % (row_elements ? row_elements : 1));
    if (mode == 1) v = 0;  // constant: timestamps not increasing
    if (mode == 2 && i >= corrupt_at) v = 1e9 - static_cast<double>(i);  // decreasing from a row on
    if (mode == 3) v = std::numeric_limits<double>::quiet_NaN();
    if (mode == 4) v = static_cast<double>(in.byte()) - 128.0;
    std::uint8_t* p = bytes.data() + i * element_bytes;
    if (is_float) {
      const float f = static_cast<float>(v);
      if (element_bytes == 8) std::memcpy(p, &v, 8);
      if (element_bytes == 4) std::memcpy(p, &f, 4);
    } else {
      const auto u = std::isfinite(v) && v >= 0 ? static_cast<std::uint64_t>(v) : std::uint64_t{0};
      std::memcpy(p, &u, element_bytes < 8 ? element_bytes : 8);
    }
  }
}

void fill_pixels(std::vector<std::uint8_t>& bytes, std::size_t, hid_t, std::uint64_t row_elements,
                 Choices& in) {
  const std::uint8_t salt = in.byte();
  for (std::size_t i = 0; i < bytes.size(); ++i)
    bytes[i] = static_cast<std::uint8_t>((row_elements ? i / row_elements : 0) * 7 + i * 13 + salt);
}

// Builds one dataset at `path` of nominal shape `dims` and type `own`, as the input chooses: absent, a
// group in its place, another dtype, another rank, other row or column counts, chunked or contiguous, its
// contents written (when small) as `fill` makes them or left to HDF5's fill value.
void build_dataset(hid_t file, const std::string& path, hid_t own, std::vector<std::uint64_t> dims,
                   FillFunction fill, Choices& in) {
  h5::Handle lcpl(H5Pcreate(H5P_LINK_CREATE));
  H5Pset_create_intermediate_group(lcpl.get(), 1);
  switch (in.pick(10)) {
    case 1:
      return;  // absent
    case 2:
      H5Gclose(H5Gcreate2(file, path.c_str(), lcpl.get(), H5P_DEFAULT, H5P_DEFAULT));  // a group instead
      return;
    case 3:
      if (!dims.empty()) dims.pop_back();  // one dimension short
      break;
    case 4:
      dims.push_back(2);  // one too many
      break;
    case 5:
      dims.clear();  // a scalar
      break;
    default:
      break;
  }
  const hid_t type = stored_type(in.pick(7) == 0 ? 0 : 1 + in.byte() % 6, own);
  if (!dims.empty()) {
    const std::uint64_t other_rows[] = {dims[0], dims[0] + 1, dims[0] ? dims[0] - 1 : 0, 0, kHuge};
    dims[0] = in.from(other_rows);
  }
  if (dims.size() > 1 && in.pick(4) == 1) dims[1 + in.byte() % (dims.size() - 1)] = in.byte() % 2 ? 0 : kHuge;
  const int rank = static_cast<int>(dims.size());
  std::vector<hsize_t> extent(dims.begin(), dims.end()), max_extent(dims.size(), H5S_UNLIMITED),
      chunk(dims.size());
  const bool chunked = rank > 0 && in.pick(3) == 0;  // the recorder's datasets are chunked, extendible
  for (std::size_t i = 0; i < chunk.size(); ++i)
    chunk[i] = i == 0 ? 1 + in.byte() % 4 : std::min<hsize_t>(std::max<hsize_t>(dims[i], 1), 64);
  h5::Handle space(rank == 0 ? H5Screate(H5S_SCALAR)
                             : H5Screate_simple(rank, extent.data(), chunked ? max_extent.data() : nullptr));
  h5::Handle dcpl(H5Pcreate(H5P_DATASET_CREATE));
  if (chunked) H5Pset_chunk(dcpl.get(), rank, chunk.data());
  h5::Handle ds(H5Dcreate2(file, path.c_str(), type, space.get(), lcpl.get(), dcpl.get(), H5P_DEFAULT));
  if (!ds.valid() || in.pick(6) == 1) return;  // refused by HDF5 (too large contiguous), or left unwritten
  std::uint64_t elements = 1;
  for (const auto d : dims)
    elements = d != 0 && elements > kMaxWrittenBytes / d ? kMaxWrittenBytes + 1 : elements * d;
  const std::size_t element_bytes = H5Tget_size(type);
  if (elements == 0 || elements * element_bytes > kMaxWrittenBytes) return;
  std::vector<std::uint8_t> bytes(elements * element_bytes);
  const std::uint64_t row_elements = dims.empty() ? 1 : elements / std::max<std::uint64_t>(dims[0], 1);
  fill(bytes, element_bytes, type, row_elements, in);
  H5Dwrite(ds.get(), type, H5S_ALL, H5S_ALL, H5P_DEFAULT, bytes.data());
}

// A root (or group) attribute of one of several types, `good` being the well-formed writer.
template <typename Good>
void build_attribute(hid_t object, const std::string& name, Choices& in, Good good) {
  switch (in.pick(8)) {
    case 1:
      return;  // missing
    case 2:
      h5::write_string_attribute(object, name, "fifty");
      return;
    case 3:
      h5::write_int_attribute(object, name, -1);
      return;
    case 4:
      h5::write_double_attribute(object, name, std::numeric_limits<double>::quiet_NaN());
      return;
    case 5:
      h5::write_int_attribute(object, name, std::numeric_limits<std::int64_t>::min());
      return;
    case 6:
      h5::write_double_attribute(object, name, -std::numeric_limits<double>::infinity());
      return;
    case 7: {
      const std::vector<std::string> two = {"a", "b"};
      h5::write_string_array_attribute(object, name, two);
      return;
    }
    default:
      good();
  }
}

void write_fixed_strings(hid_t object, const std::string& name, const std::vector<std::string>& values) {
  h5::Handle type(H5Tcopy(H5T_C_S1));
  H5Tset_size(type.get(), 8);
  std::vector<char> bytes(values.size() * 8, '\0');
  for (std::size_t i = 0; i < values.size(); ++i) std::strncpy(bytes.data() + i * 8, values[i].c_str(), 8);
  const hsize_t n = values.size();
  h5::Handle space(H5Screate_simple(1, &n, nullptr));
  h5::Handle a(H5Acreate2(object, name.c_str(), type.get(), space.get(), H5P_DEFAULT, H5P_DEFAULT));
  H5Awrite(a.get(), type.get(), bytes.data());
}

// The episode file the input describes, written to `path`.
void build_episode(const std::string& path, Choices& in) {
  h5::Handle fapl(H5Pcreate(H5P_FILE_ACCESS));
  // Built in memory, written out once at close (HDF5 core driver): many small writes to disk are slower.
  H5Pset_fapl_core(fapl.get(), 64 * 1024, 1);
  H5Pset_libver_bounds(fapl.get(), in.pick(2) == 0 ? H5F_LIBVER_V110 : H5F_LIBVER_EARLIEST, H5F_LIBVER_V110);
  h5::Handle file(H5Fcreate(path.c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, fapl.get()));
  if (!file.valid()) return;
  const hid_t f = file.get();

  const std::uint64_t rows = in.from<std::uint64_t>({5, 1, 0, 3, 40});
  const std::size_t channels = in.from({3ul, 1ul, 0ul, 21ul});
  const std::uint64_t leader = in.from<std::uint64_t>({2, 0, 1, kHuge});
  struct Camera {
    std::string name;
    std::uint64_t height_px, width_px;
  };
  std::vector<Camera> cameras;
  const std::size_t camera_count = in.from({1ul, 0ul, 2ul, 3ul});
  const char* const camera_names[] = {"head", "left_wrist", "right_wrist", "", "a/b", "head"};
  for (std::size_t c = 0; c < camera_count; ++c) {
    const std::size_t name = in.pick(3) == 0 ? c : in.byte() % std::size(camera_names);
    cameras.push_back({camera_names[name], in.from<std::uint64_t>({6, 1, 7, 4097, kHuge, 0}),
                       in.from<std::uint64_t>({8, 2, 5, 4097, std::uint64_t{1} << 31, 0})});
  }

  std::vector<std::string> joints;
  for (std::size_t j = 0; j < channels; ++j) joints.push_back("joint" + std::to_string(j));
  const std::size_t joint_form = in.pick(8);
  if (joint_form == 1) h5::write_string_array_attribute(f, "joint_names", joints);
  if (joint_form == 2 && !joints.empty()) joints[joints.size() - 1] = joints[0];  // a duplicate
  if (joint_form == 3 && !joints.empty()) joints[0].clear();                      // an empty name
  if (joint_form == 4) joints.push_back("one_too_many");
  if (joint_form == 5) write_fixed_strings(f, "joint_names", joints);
  if (joint_form == 6) h5::write_int_attribute(f, "joint_names", 3);
  if (joint_form == 7) h5::write_string_attribute(f, "joint_names", "joint0");
  if (joint_form == 0 || (joint_form >= 2 && joint_form <= 4))
    h5::write_string_array_attribute(f, "joint_names", joints);

  build_attribute(f, "sim", in, [&] { h5::write_bool_attribute(f, "sim", true); });
  build_attribute(f, "rate_Hz", in, [&] {
    h5::write_double_attribute(f, "rate_Hz", in.from({50.0, 1e-300, 1e308}));
  });
  build_attribute(f, "episode_steps", in, [&] {
    h5::write_int_attribute(
        f, "episode_steps",
        in.from({static_cast<std::int64_t>(rows), std::int64_t{0}, static_cast<std::int64_t>(rows) + 1}));
  });
  build_attribute(f, "airec_dataset_format", in,
                  [&] { h5::write_int_attribute(f, "airec_dataset_format", 1); });
  build_attribute(f, "task", in, [&] { h5::write_string_attribute(f, "task", "pick the cube"); });
  build_attribute(f, "target_index", in, [&] { h5::write_int_attribute(f, "target_index", 2); });
  build_attribute(f, "shc_enabled", in, [&] { h5::write_bool_attribute(f, "shc_enabled", true); });
  std::vector<std::string> listed;
  for (const auto& c : cameras) listed.push_back(c.name);
  const std::size_t listing = in.pick(5);
  if (listing == 1 && !listed.empty()) listed.pop_back();  // a camera with images but not listed
  if (listing == 2) listed.push_back("front");             // listed without images
  if (listing == 3) listed.clear();
  if (listing != 4) h5::write_string_array_attribute(f, "camera_names", listed);

  const std::uint64_t d = channels;
  for (const char* p : {kQposPath, kQvelPath, kEffortPath, kActionPath, kActionRawPath})
    build_dataset(f, p, H5T_IEEE_F64LE, {rows, d}, fill_values, in);
  if (leader > 0) build_dataset(f, kLeaderQposPath, H5T_IEEE_F64LE, {rows, leader}, fill_values, in);
  build_dataset(f, kTimestampsPath, H5T_STD_U64LE, {rows}, fill_values, in);
  for (const auto& c : cameras) {
    if (c.name.empty() || c.name.find('/') != std::string::npos) continue;
    build_dataset(f, std::string(kImagesGroup) + "/" + c.name, H5T_STD_U8LE,
                  {rows, c.height_px, c.width_px, 3}, fill_pixels, in);
  }

  // /recorder/flushed_samples: (1,) uint64 = rows, or beyond them, or of the wrong shape or type.
  const std::size_t flushed_form = in.pick(6);
  if (flushed_form != 1) {
    const std::uint64_t count = in.from({rows, rows + 5, std::uint64_t{0}, kHuge, ~std::uint64_t{0}});
    const hsize_t shapes[][1] = {{1}, {1}, {5}, {0}, {1}, {3}};
    h5::Handle lcpl(H5Pcreate(H5P_LINK_CREATE));
    H5Pset_create_intermediate_group(lcpl.get(), 1);
    const hsize_t* shape = shapes[flushed_form];
    h5::Handle space(flushed_form == 4 ? H5Screate(H5S_SCALAR) : H5Screate_simple(1, shape, nullptr));
    const hid_t type = flushed_form == 5 ? H5T_STD_I8LE : H5T_STD_U64LE;
    h5::Handle ds(
        H5Dcreate2(f, kFlushedSamplesPath, type, space.get(), lcpl.get(), H5P_DEFAULT, H5P_DEFAULT));
    const std::uint64_t values[5] = {count, count, count, count, count};
    if (ds.valid() && shape[0] > 0)
      H5Dwrite(ds.get(), H5T_NATIVE_UINT64, H5S_ALL, H5S_ALL, H5P_DEFAULT, values);
  }
  if (in.pick(3) == 0) {
    h5::Handle g(H5Gcreate2(f, kFiguresGroup, H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT));
    build_attribute(g.get(), "dropped_samples", in,
                    [&] { h5::write_double_attribute(g.get(), "dropped_samples", 0); });
  }
}

// Runs the readers on the file; aborts on a broken invariant.
void read_episode(const std::string& path) {
  EpisodeCheck check;
  try {
    check = check_episode_file(path);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "check_episode_file threw: %s\n", e.what());
    airec::fuzz::require(false, "check_episode_file reports problems, it never throws");
  }
  for (const auto& p : check.problems) FUZZ_CHECK(!p.empty());
  // A file `check` calls valid and marks as this recorder's must open in the reader, with the same length.
  bool ours = false;
  if (check.readable && check.problems.empty()) {
    h5::Handle f(H5Fopen(path.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT));
    ours = f.valid() && h5::read_int_attribute(f.get(), "airec_dataset_format").has_value();
  }

  try {
    const EpisodeFileReader reader(path);
    const EpisodeLayout& layout = reader.layout();
    FUZZ_CHECK(reader.rows() >= 0);
    FUZZ_CHECK(layout.leader_channel_count >= 0 && layout.leader_channel_count <= kMaxChannelCount);
    FUZZ_CHECK(layout.channel_count() <= kMaxChannelCount);
    for (const auto& c : layout.cameras) {
      FUZZ_CHECK(c.height_px >= 1 && c.height_px <= kMaxImageSide_px);
      FUZZ_CHECK(c.width_px >= 1 && c.width_px <= kMaxImageSide_px);
    }
    if (ours) FUZZ_CHECK(reader.rows() == check.rows);
    (void)layout.problem();
    SamplePool pool(layout, 1);
    RecordingSample* sample = pool.try_acquire();
    FUZZ_CHECK(sample != nullptr);
    for (std::int64_t row = 0; row < reader.rows() && row < kMaxRowsRead; ++row) {
      try {
        reader.read_sample(row, *sample);
      } catch (const h5::Error& e) {
        FUZZ_CHECK(std::strlen(e.what()) > 0);
      }
      for (std::size_t c = 0; c < layout.cameras.size(); ++c) {
        try {
          reader.read_camera_image(row, c, sample->images[c]);
        } catch (const h5::Error& e) {
          FUZZ_CHECK(std::strlen(e.what()) > 0);
        }
      }
    }
  } catch (const h5::Error& e) {
    FUZZ_CHECK(std::strlen(e.what()) > 0);
    if (ours) std::fprintf(stderr, "valid by check, refused by the reader: %s\n", e.what());
    airec::fuzz::require(!ours, "a file check calls valid opens in the reader");
  } catch (const std::exception& e) {
    std::fprintf(stderr, "the reader threw: %s\n", e.what());
    airec::fuzz::require(false, "the reader throws h5::Error only");
  }
}

// A file name from the input: parse_episode_index must round-trip whatever it accepts.
void check_file_name(Choices& in) {
  const char alphabet[] = "episode_0123456789.hdf5partial/ -";
  std::string name;
  const std::size_t length = in.byte() % 32;
  for (std::size_t i = 0; i < length; ++i) name += alphabet[in.byte() % (sizeof alphabet - 1)];
  if (in.pick(2) == 0)
    name = "episode_" + std::to_string(in.byte()) + (in.byte() % 2 ? ".hdf5" : ".hdf5.partial");
  bool partial = false;
  if (const auto index = parse_episode_index(name, partial)) {
    FUZZ_CHECK(*index >= 0);
    FUZZ_CHECK((partial ? partial_episode_file_name(*index) : episode_file_name(*index)) == name);
  }
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  static const std::string path = (std::filesystem::temp_directory_path() /
                                   ("airec_episode_file_fuzz_" + std::to_string(getpid()) + ".hdf5"))
                                      .string();
  h5::silence_library_errors();
  Choices in(data, size);
  try {
    build_episode(path, in);
  } catch (const h5::Error&) {
    // The builder's own writes refused by HDF5 (an attribute it cannot make): read what was made.
  }
  read_episode(path);
  check_file_name(in);
  std::error_code ec;
  std::filesystem::remove(path, ec);
  return 0;
}
