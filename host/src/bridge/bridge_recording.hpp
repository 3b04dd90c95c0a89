// `airec bridge --record DIR` (docs/bridge.md, "Recording"): the options, their checks, and the control side
// of a recording session — the cameras' capture threads, the recorder (episode files, its writer thread) and
// the sampler the loop feeds (bridge/episode_sampler.hpp). Episodes are started, saved and discarded here, on
// the thread that calls on_control_tick (run_live's main thread), never on the loop thread; the operator's
// keys only raise EpisodeRequests, which on_control_tick then carries out.
#pragma once

#include <array>
#include <atomic>
#include <chrono>
#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "bridge/bridge_config.hpp"
#include "bridge/episode_sampler.hpp"
#include "camera/camera_capture.hpp"
#include "recording/episode_recorder.hpp"

namespace airec::host::bridge {

// The cameras the recorder knows (docs/dataset.md), in the order their datasets are laid out.
inline constexpr const char* kRecordedCameraNames[3] = {"head", "left_wrist", "right_wrist"};

struct RecordingOptions {
  std::string dir;                   // --record; empty: no recording
  std::int64_t episode_steps = 500;  // --episode-steps: 10 s at 50 Hz; 0: no fixed length
  double rate_Hz = recording::kDefaultRecordingRate_Hz;
  std::string task;
  std::vector<std::string> cameras;    // --camera NAME=DEVICE[,WxH][,yuyv|mjpeg]
  std::string image_size = "240x320";  // --image-size HxW
  // --record-episodes N: record N episodes back to back from the start, each saved when it has its
  // --episode-steps samples, without keys (a session under systemd, a test). 0: the keys start them.
  int record_episodes = 0;
};

// One --camera: which dataset, which device, what to ask the driver for.
struct CameraSpec {
  std::string name;
  std::string device;
  int width_px = 640;  // asked of the driver; the recording's size is --image-size
  int height_px = 480;
  camera::FormatChoice format = camera::FormatChoice::kAny;
};

// The parsers and the check: an empty string when fine, else the message for the operator (exit 2).
std::string parse_camera_spec(const std::string& text, CameraSpec& out);
std::string parse_image_size(const std::string& text, int& height_px, int& width_px);
// Everything about the options that can be judged before anything is opened; pipeline_rate_Hz is 1 /
// period_s of the configuration.
std::string recording_options_problem(const RecordingOptions& o, double pipeline_rate_Hz);

// What the operator's keys ask of the recording (set from the key thread, taken by on_control_tick).
struct EpisodeRequests {
  std::atomic<bool> record{false};   // r: start an episode (one running: discard it and start again)
  std::atomic<bool> save{false};     // w
  std::atomic<bool> discard{false};  // x
};

class BridgeRecording {
 public:
  // Opens the cameras and the dataset folder (throws std::runtime_error / filesystem_error: exit 1). The
  // options must have passed recording_options_problem.
  BridgeRecording(const RecordingOptions& options, const BridgeConfig& config, std::uint64_t config_identity,
                  std::uint64_t session_offset_ns);
  ~BridgeRecording();

  StepObserver* observer() { return sampler_.get(); }
  EpisodeRequests& requests() { return requests_; }
  // Starts the capture threads (throws std::runtime_error if a driver refuses to stream).
  void start_cameras();
  // The control thread, every ~100 ms: carries out the key requests, saves an episode that has all its
  // samples, prints the status line once a second while recording.
  void on_control_tick(std::chrono::steady_clock::time_point now);
  // At exit: an episode with all its samples is saved; one short of them stays as its .partial (said, with
  // `airec dataset recover`). Then the cameras stop.
  void finish();
  // Episodes saved so far.
  int saved_episodes() const { return saved_; }

 private:
  void start_episode();
  void save_episode(bool automatic);
  void discard_episode(const char* why);
  std::vector<std::pair<std::string, double>> episode_figures() const;

  RecordingOptions options_;
  recording::EpisodeLayout layout_;
  std::vector<std::unique_ptr<camera::CameraCapture>> cameras_;
  std::unique_ptr<recording::EpisodeRecorder> recorder_;
  std::unique_ptr<EpisodeSampler> sampler_;
  EpisodeRequests requests_;
  bool running_ = false;
  int saved_ = 0;
  std::array<bool, 3> camera_lost_said_{};
  std::chrono::steady_clock::time_point episode_start_{};
  std::chrono::steady_clock::time_point next_status_{};
};

}  // namespace airec::host::bridge
