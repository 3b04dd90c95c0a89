// `airec dataset video`'s work: an MP4 of an episode's cameras, so that a person can look at what was
// recorded. The cameras are tiled side by side in one frame (layout order), one video frame per sample, at
// the recording rate unless told otherwise. Encoding is ffmpeg's (libx264): the `ffmpeg` program (Debian
// package ffmpeg) runs as a child process and is fed raw RGB frames on its stdin, read from the episode one
// row at a time, so an episode of any length needs memory for one frame only.
#pragma once

#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <span>
#include <stdexcept>
#include <string>
#include <vector>

#include "recording/episode_layout.hpp"

namespace airec::host::recording {

// A refusal or failure of write_episode_video, its message ready for the user.
struct EpisodeVideoError : std::runtime_error {
  enum class Kind {
    kInput,   // the episode, the options or the output path: nothing was started
    kEncoder  // ffmpeg is missing or failed
  };
  EpisodeVideoError(Kind k, const std::string& message) : std::runtime_error(message), kind(k) {}
  Kind kind;
};

// Where each camera's image sits in the tiled frame: side by side from x = 0, top-aligned; the frame is as
// tall as the tallest camera. yuv420p (what players expect of H.264) halves the chroma resolution, so
// libx264 needs even sizes: an odd width or height gets one black column or row.
struct TiledFrame {
  struct Tile {
    std::size_t camera = 0;  // index into the episode's layout cameras
    int x_px = 0;
    int width_px = 0;
    int height_px = 0;
  };
  std::vector<Tile> tiles;
  int width_px = 0;   // even
  int height_px = 0;  // even

  std::size_t frame_bytes() const {
    return static_cast<std::size_t>(width_px) * static_cast<std::size_t>(height_px) * kImageChannels;
  }
  // Copies one camera's H x W x 3 image into its tile of `frame` (frame_bytes() long).
  void place(std::size_t tile, std::span<const std::uint8_t> image, std::span<std::uint8_t> frame) const;
};
// The tiles of `cameras` (indices into `all`, in that order). Throws EpisodeVideoError when empty.
TiledFrame tile_cameras(const std::vector<CameraLayout>& all, const std::vector<std::size_t>& cameras);

struct EpisodeVideoOptions {
  std::filesystem::path episode;     // episode_<i>.hdf5
  std::filesystem::path output;      // empty: the episode's path with .mp4 in place of .hdf5
  std::vector<std::string> cameras;  // empty: every camera, in layout order
  double fps = 0.0;                  // frames per second; 0: the episode's rate_Hz
  bool overwrite = false;            // replace an existing output (--force)
};

struct EpisodeVideoResult {
  std::filesystem::path output;
  std::int64_t frames = 0;
  int width_px = 0;
  int height_px = 0;
  double fps = 0.0;
  std::vector<std::string> cameras;
};

// The output a video of `episode` gets by default: episode_3.hdf5 -> episode_3.mp4, in the same folder.
std::filesystem::path default_video_path(const std::filesystem::path& episode);

// Writes the video. The MP4 appears only when ffmpeg succeeded (it is encoded under a temporary name and
// renamed), so a failed run leaves no half-written output. Throws EpisodeVideoError.
EpisodeVideoResult write_episode_video(const EpisodeVideoOptions& options);

}  // namespace airec::host::recording
