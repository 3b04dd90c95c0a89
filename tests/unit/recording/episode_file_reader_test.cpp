// Damaged episode files the readers must refuse by name, with no allocation sized by what the file declares:
// the cases episode_file_fuzz (tests/fuzz) found. Each starts from a valid episode written by
// EpisodeFileWriter and replaces one dataset, as a damaged file or another writer would have it. HDF5 stores
// nothing for an unwritten chunk, so a dataset can declare 2^40 rows or pixels in a file of a few KB.
#include <gtest/gtest.h>
#include <unistd.h>

#include <algorithm>
#include <filesystem>
#include <string>
#include <vector>

#include "recording/dataset_tools.hpp"
#include "recording/episode_file_reader.hpp"
#include "recording/episode_file_writer.hpp"
#include "recording_samples.hpp"

namespace {

using namespace airec::host::recording;
namespace fs = std::filesystem;

constexpr hsize_t kHugeDim = hsize_t{1} << 40;
constexpr std::int64_t kRows = 4;

class DamagedEpisodeTest : public ::testing::Test {
 protected:
  void SetUp() override {
    h5::silence_library_errors();
    dir_ = fs::temp_directory_path() / ("airec_damaged_episode_test_" + std::to_string(::getpid()) + "_" +
                                        ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::remove_all(dir_);
    fs::create_directories(dir_);
    path_ = dir_ / "episode_0.hdf5";
    const EpisodeLayout layout = airec::test::robot_like_layout(kRows, 6, 8);
    SamplePool pool(layout, 1);
    RecordingSample* s = pool.try_acquire();
    EpisodeFileWriter writer(path_, layout);
    for (std::int64_t row = 0; row < kRows; ++row) {
      airec::test::fill_sample(*s, row);
      writer.append(*s);
    }
    writer.finish({});
  }
  void TearDown() override { fs::remove_all(dir_); }

  // Replaces dataset `name` with an unwritten, chunked one of type `type` and shape `dims` (or a written
  // one of `values` when given).
  void replace(const std::string& name, hid_t type, const std::vector<hsize_t>& dims,
               const std::vector<std::uint64_t>& values = {}) {
    h5::Handle f(H5Fopen(path_.c_str(), H5F_ACC_RDWR, H5P_DEFAULT));
    ASSERT_TRUE(f.valid());
    ASSERT_GE(H5Ldelete(f.get(), name.c_str(), H5P_DEFAULT), 0);
    const std::vector<hsize_t> max(dims.size(), H5S_UNLIMITED);
    h5::Handle space(H5Screate_simple(static_cast<int>(dims.size()), dims.data(), max.data()));
    h5::Handle dcpl(H5Pcreate(H5P_DATASET_CREATE));
    std::vector<hsize_t> chunk(dims.size(), 1);
    H5Pset_chunk(dcpl.get(), static_cast<int>(chunk.size()), chunk.data());
    h5::Handle ds(H5Dcreate2(f.get(), name.c_str(), type, space.get(), H5P_DEFAULT, dcpl.get(), H5P_DEFAULT));
    ASSERT_TRUE(ds.valid());
    if (!values.empty()) {
      ASSERT_GE(H5Dwrite(ds.get(), H5T_NATIVE_UINT64, H5S_ALL, H5S_ALL, H5P_DEFAULT, values.data()), 0);
    }
  }

  static bool has_problem(const EpisodeCheck& c, const std::string& words) {
    return std::any_of(c.problems.begin(), c.problems.end(),
                       [&](const std::string& p) { return p.find(words) != std::string::npos; });
  }
  static std::string reader_error(const fs::path& path) {
    try {
      EpisodeFileReader reader(path);
    } catch (const h5::Error& e) {
      return e.what();
    }
    return {};
  }

  fs::path dir_, path_;
};

TEST_F(DamagedEpisodeTest, TheValidEpisodeReadsBack) {
  EXPECT_TRUE(check_episode_file(path_).problems.empty());
  EpisodeFileReader reader(path_);
  EXPECT_EQ(reader.rows(), kRows);
  EXPECT_EQ(reader.flushed_samples(), kRows);
}

// Was: the reader took the declared image size into its layout and a sample pool for it allocated H x W x 3
// bytes (here 2^31 x 8 x 3) from a file of a few KB.
TEST_F(DamagedEpisodeTest, ImagesDeclaredHugeAreRefusedBeforeAnyAllocation) {
  replace("/observations/images/head", H5T_STD_U8LE, {kRows, hsize_t{1} << 31, 8, 3});
  const std::string error = reader_error(path_);
  EXPECT_NE(error.find("camera head has images of 2147483648 x 8 px, outside 1..4096"), std::string::npos)
      << error;
  EXPECT_TRUE(
      has_problem(check_episode_file(path_), "/observations/images/head has images of 2147483648 x 8 px"));
}

// Was: the leaders' column count became the layout's leader_channel_count (an int) and sized the pool.
TEST_F(DamagedEpisodeTest, LeaderColumnsDeclaredHugeAreRefused) {
  replace(kLeaderQposPath, H5T_IEEE_F64LE, {kRows, kHugeDim});
  EXPECT_NE(reader_error(path_).find("/leader/qpos has 1099511627776 columns, more than 4096"),
            std::string::npos);
  EXPECT_TRUE(has_problem(check_episode_file(path_), "/leader/qpos has 1099511627776 columns"));
}

// Was: H5Dread of every element into one uint64_t: five elements wrote 32 bytes past it on the stack.
TEST_F(DamagedEpisodeTest, FlushedSamplesOfManyElementsIsNamedNotReadPastItsValue) {
  replace(kFlushedSamplesPath, H5T_STD_U64LE, {5}, {1, 2, 3, 4, 5});
  const std::string error = reader_error(path_);
  EXPECT_NE(error.find("/recorder/flushed_samples is uint64 (5,), not one uint64 count"), std::string::npos)
      << error;
  EXPECT_TRUE(has_problem(check_episode_file(path_), "/recorder/flushed_samples is uint64 (5,)"));
}

TEST_F(DamagedEpisodeTest, FlushedSamplesBeyondTheRowsIsAProblemAndRecoverKeepsOnlyTheRows) {
  replace(kFlushedSamplesPath, H5T_STD_U64LE, {1}, {kRows + 100});
  EXPECT_TRUE(has_problem(check_episode_file(path_), "/recorder/flushed_samples is 104, beyond the 4 rows"));
  fs::rename(path_, dir_ / "episode_0.hdf5.partial");
  const auto outcomes = recover_dataset(dir_, false);
  ASSERT_EQ(outcomes.size(), 1u);
  EXPECT_EQ(outcomes[0].error, "");
  EXPECT_EQ(outcomes[0].kept_samples, kRows);
}

// Was: one std::vector of every declared row (2^40 x 8 bytes): std::bad_alloc, or the sanitizers' abort.
TEST_F(DamagedEpisodeTest, TimestampsDeclaringHugeRowsAreScannedInBlocks) {
  for (const char* p : {kQposPath, kQvelPath, kEffortPath, kActionPath, kActionRawPath})
    replace(p, H5T_IEEE_F64LE, {kHugeDim, 21});
  replace(kTimestampsPath, H5T_STD_U64LE, {kHugeDim});
  const EpisodeCheck c = check_episode_file(path_);
  EXPECT_TRUE(has_problem(c, "/timestamps_ns is not increasing at row 1"))
      << ::testing::PrintToString(c.problems);
  EXPECT_FALSE(has_problem(c, "alloc"));
}

}  // namespace
