// The tiling of `airec dataset video` (the ffmpeg side is tests/recording/dataset_video_test.sh): cameras
// side by side in the order asked, top-aligned, the frame padded to even sizes with black.
#include <gtest/gtest.h>

#include <cstdint>
#include <vector>

#include "recording/episode_video.hpp"

namespace {

using namespace airec::host::recording;

TEST(TiledFrame, CamerasSitSideBySideInTheOrderAskedAndTheFrameIsEven) {
  const std::vector<CameraLayout> cameras = {{"head", 5, 3}, {"left_wrist", 2, 4}, {"right_wrist", 4, 2}};
  const TiledFrame frame = tile_cameras(cameras, {2, 0, 1});
  ASSERT_EQ(frame.tiles.size(), 3u);
  EXPECT_EQ(frame.tiles[0].camera, 2u);
  EXPECT_EQ(frame.tiles[0].x_px, 0);
  EXPECT_EQ(frame.tiles[1].x_px, 2);  // after right_wrist's 2 px
  EXPECT_EQ(frame.tiles[2].x_px, 5);  // after head's 3 px
  EXPECT_EQ(frame.width_px, 10);      // 2 + 3 + 4 = 9, padded
  EXPECT_EQ(frame.height_px, 6);      // the tallest, 5, padded
  EXPECT_EQ(frame.frame_bytes(), 10u * 6u * 3u);
}

TEST(TiledFrame, PlaceCopiesEachImageIntoItsTileAndLeavesThePaddingBlack) {
  const std::vector<CameraLayout> cameras = {{"head", 3, 2}, {"left_wrist", 1, 1}};
  const TiledFrame frame = tile_cameras(cameras, {0, 1});
  ASSERT_EQ(frame.width_px, 4);  // 3 padded
  ASSERT_EQ(frame.height_px, 4);
  std::vector<std::uint8_t> pixels(frame.frame_bytes(), 0);
  std::vector<std::uint8_t> head(cameras[0].image_bytes()), wrist(cameras[1].image_bytes());
  for (std::size_t i = 0; i < head.size(); ++i) head[i] = static_cast<std::uint8_t>(1 + i);
  for (std::size_t i = 0; i < wrist.size(); ++i) wrist[i] = static_cast<std::uint8_t>(200 + i);
  frame.place(0, head, pixels);
  frame.place(1, wrist, pixels);
  const auto at = [&](int y, int x, int c) { return pixels[(static_cast<std::size_t>(y) * 4 + x) * 3 + c]; };
  for (int y = 0; y < 4; ++y) {
    for (int x = 0; x < 4; ++x) {
      for (int c = 0; c < 3; ++c) {
        std::uint8_t want = 0;  // padding: below the wrist image, the fourth column and the fourth row
        if (x < 2 && y < 3) want = head[(static_cast<std::size_t>(y) * 2 + x) * 3 + c];
        if (x == 2 && y == 0) want = wrist[static_cast<std::size_t>(c)];
        EXPECT_EQ(at(y, x, c), want) << "y " << y << " x " << x << " channel " << c;
      }
    }
  }
}

TEST(TiledFrame, NoCameraIsRefused) {
  EXPECT_THROW(tile_cameras({{"head", 2, 2}}, {}), EpisodeVideoError);
}

TEST(EpisodeVideo, TheDefaultOutputIsTheEpisodeWithMp4ForHdf5) {
  EXPECT_EQ(default_video_path("data/episode_3.hdf5"), "data/episode_3.mp4");
  EXPECT_EQ(default_video_path("odd_name"), "odd_name.mp4");
}

}  // namespace
