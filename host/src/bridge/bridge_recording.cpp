#include "bridge/bridge_recording.hpp"

#include <cmath>
#include <cstdio>
#include <iostream>
#include <sstream>
#include <stdexcept>

namespace airec::host::bridge {
namespace {

// The image sizes a recording may ask for: 16 px keeps a camera recognisable, 480 x 640 is the largest the
// robot's cameras give per eye (docs/cameras.md) and what the recorder's slots are sized for (2026-12-22).
constexpr int kMinImageSide_px = 16;
constexpr int kMaxImageHeight_px = 480;
constexpr int kMaxImageWidth_px = 640;
// An episode longer than an hour at 50 Hz is a forgotten key, not a demonstration.
constexpr std::int64_t kMaxEpisodeSteps = 180'000;

bool parse_pair(const std::string& text, int& a, int& b) {
  std::istringstream in(text);
  char x = 0;
  return static_cast<bool>(in >> a >> x >> b) && x == 'x' && in.peek() == std::char_traits<char>::eof();
}

}  // namespace

std::string parse_image_size(const std::string& text, int& height_px, int& width_px) {
  int h = 0, w = 0;
  if (!parse_pair(text, h, w) || h < kMinImageSide_px || w < kMinImageSide_px || h > kMaxImageHeight_px ||
      w > kMaxImageWidth_px)
    return "--image-size '" + text + "': HxW in pixels, 16x16 .. 480x640 (e.g. 240x320)";
  height_px = h;
  width_px = w;
  return {};
}

std::string parse_camera_spec(const std::string& text, CameraSpec& out) {
  const std::string usage = "--camera '" + text +
                            "': NAME=DEVICE[,WxH][,yuyv|mjpeg], NAME one of head, left_wrist, right_wrist "
                            "(e.g. head=/dev/video0,640x480,mjpeg)";
  const auto eq = text.find('=');
  if (eq == std::string::npos || eq == 0) return usage;
  CameraSpec spec;
  spec.name = text.substr(0, eq);
  bool known = false;
  for (const char* n : kRecordedCameraNames) known = known || spec.name == n;
  if (!known) return usage;
  std::vector<std::string> parts;
  std::stringstream rest(text.substr(eq + 1));
  for (std::string p; std::getline(rest, p, ',');) parts.push_back(p);
  if (parts.empty() || parts[0].empty()) return usage;
  spec.device = parts[0];
  bool have_size = false, have_format = false;
  for (std::size_t i = 1; i < parts.size(); ++i) {
    if (!have_format && (parts[i] == "yuyv" || parts[i] == "mjpeg")) {
      spec.format = parts[i] == "yuyv" ? camera::FormatChoice::kYuyv : camera::FormatChoice::kMjpeg;
      have_format = true;
    } else if (!have_size && !have_format && parse_pair(parts[i], spec.width_px, spec.height_px) &&
               spec.width_px >= kMinImageSide_px && spec.height_px >= kMinImageSide_px &&
               spec.width_px <= 8192 && spec.height_px <= 8192) {
      have_size = true;
    } else {
      return usage;
    }
  }
  out = spec;
  return {};
}

std::string recording_options_problem(const RecordingOptions& o, double pipeline_rate_Hz) {
  if (o.episode_steps < 0 || o.episode_steps > kMaxEpisodeSteps)
    return "--episode-steps " + std::to_string(o.episode_steps) +
           ": 0 (save whenever asked) or 1..180000 samples (ACT stacks a dataset's episodes: give them all "
           "one length)";
  const double periods = pipeline_rate_Hz / o.rate_Hz;
  if (!(o.rate_Hz > 0.0) || !(periods >= 1.0) || std::abs(periods - std::round(periods)) > 1e-6) {
    char text[200];
    std::snprintf(
        text, sizeof text,
        "--rate-hz %g: must divide the pipeline's %g Hz (period_s), so that every sample falls on a "
        "pipeline step: 50, 100, 25, ...",
        o.rate_Hz, pipeline_rate_Hz);
    return text;
  }
  if (o.record_episodes < 0 || o.record_episodes > 100000)
    return "--record-episodes " + std::to_string(o.record_episodes) +
           ": 0 (the keys start episodes) or 1..100000";
  if (o.record_episodes > 0 && o.episode_steps == 0)
    return "--record-episodes needs --episode-steps > 0: each episode ends when it has its samples";
  int h = 0, w = 0;
  if (std::string why = parse_image_size(o.image_size, h, w); !why.empty()) return why;
  std::vector<std::string> names;
  for (const std::string& text : o.cameras) {
    CameraSpec spec;
    if (std::string why = parse_camera_spec(text, spec); !why.empty()) return why;
    for (const std::string& n : names)
      if (n == spec.name) return "--camera " + spec.name + " given twice";
    names.push_back(spec.name);
  }
  return {};
}

BridgeRecording::BridgeRecording(const RecordingOptions& options, const BridgeConfig& config,
                                 std::uint64_t config_identity, std::uint64_t session_offset_ns)
    : options_(options) {
  int h = 0, w = 0;
  parse_image_size(options.image_size, h, w);
  layout_.joint_names = recording::robot_channel_names();
  layout_.leader_channel_count = kRecordedLeaderChannels;
  layout_.rate_Hz = options.rate_Hz;
  layout_.episode_steps = options.episode_steps;
  layout_.sim = config.follower == FollowerKind::kSim;  // ACT's flag: the follower was simulated
  layout_.attributes.task = options.task;
  char identity[17];
  std::snprintf(identity, sizeof identity, "%016llx", static_cast<unsigned long long>(config_identity));
  layout_.attributes.config_hash = identity;
  // The leaders' calibration lives in their blobs, which the bridge does not read (docs/calibration.md).
  layout_.attributes.calibration_id = "on the leaders (not reported over CAN)";

  // Cameras in the recorder's order (head, left_wrist, right_wrist), whatever the command line's order.
  std::vector<SamplerCamera> rings;
  for (const char* name : kRecordedCameraNames)
    for (const std::string& text : options.cameras) {
      CameraSpec spec;
      parse_camera_spec(text, spec);
      if (spec.name != name) continue;
      camera::CaptureOptions c;
      c.path = spec.device;
      c.request.width_px = spec.width_px;
      c.request.height_px = spec.height_px;
      c.request.format = spec.format;
      c.output_width_px = w;
      c.output_height_px = h;
      try {
        cameras_.push_back(std::make_unique<camera::CameraCapture>(c));
      } catch (const std::exception& e) {
        throw std::runtime_error("camera " + spec.name + " (" + spec.device + "): " + e.what());
      }
      // The bound is a frame period and a half, not the matcher's half period: sampling live, the frame
      // after the sample has not arrived yet (the newest frame is up to a period old, plus the time from
      // capture to the ring), so a half-period bound would black out about half the samples of a camera
      // running at its rate. Not yet measured on the robot's cameras (2026-12-22): the per-camera late count
      // in each episode's figures says how often it is exceeded.
      rings.push_back({&cameras_.back()->ring(), 3 * cameras_.back()->max_offset_ns()});
      layout_.cameras.push_back({spec.name, h, w});
    }
  if (const std::string why = layout_.problem(); !why.empty()) throw std::runtime_error("layout: " + why);
  recorder_ = std::make_unique<recording::EpisodeRecorder>(options.dir);
  sampler_ = std::make_unique<EpisodeSampler>(*recorder_, options.rate_Hz, session_offset_ns, rings);
}

BridgeRecording::~BridgeRecording() {
  for (auto& c : cameras_) c->stop();
}

void BridgeRecording::start_cameras() {
  for (auto& c : cameras_) c->start();
  std::cerr << "airec bridge: recording to " << options_.dir << " at " << options_.rate_Hz << " Hz, "
            << (options_.episode_steps > 0 ? std::to_string(options_.episode_steps) + " samples an episode"
                                           : std::string("episodes of any length"))
            << ", " << cameras_.size() << " camera(s); r = record (again), w = save, x = discard\n";
  if (cameras_.empty())
    std::cerr << "airec bridge: no --camera: the episodes hold no images, which ACT needs (airec dataset "
                 "check says so)\n";
}

void BridgeRecording::start_episode() {
  if (running_) discard_episode("re-recording");
  layout_.attributes.shc_enabled = sampler_->leaders_shc_enabled();
  try {
    const int index = recorder_->start_episode(layout_);
    sampler_->begin_episode(layout_);
    running_ = true;
    episode_start_ = std::chrono::steady_clock::now();
    next_status_ = episode_start_ + std::chrono::seconds(1);
    std::cerr << "airec bridge: recording episode " << index << "\n";
  } catch (const std::exception& e) {
    std::cerr << "airec bridge: cannot start an episode: " << e.what() << "\n";
  }
}

std::vector<std::pair<std::string, double>> BridgeRecording::episode_figures() const {
  const EpisodeSampleFigures f = sampler_->figures();
  std::vector<std::pair<std::string, double>> v = {
      {"late_samples", static_cast<double>(f.late_samples)},
      {"commands_sent", static_cast<double>(f.commands_sent)},
      {"clipped_commands", static_cast<double>(f.clipped_commands)},
      {"stale_holds", static_cast<double>(f.stale_holds)},
      {"estops", static_cast<double>(f.estops)},
      {"duration_s", static_cast<double>(f.last_sample_ns - f.first_sample_ns) * 1e-9},
  };
  for (std::size_t c = 0; c < layout_.cameras.size(); ++c) {
    v.emplace_back("camera_frames_late_" + layout_.cameras[c].name, static_cast<double>(f.frames_late[c]));
    v.emplace_back("camera_frames_missing_" + layout_.cameras[c].name,
                   static_cast<double>(f.frames_missing[c]));
    // The episode is marked when a camera was lost (unplugged): its images from then on are black.
    const bool lost = c < cameras_.size() && cameras_[c]->state() == camera::CaptureState::kLost;
    v.emplace_back("camera_lost_" + layout_.cameras[c].name, lost ? 1.0 : 0.0);
  }
  return v;
}

void BridgeRecording::save_episode(bool automatic) {
  if (!running_) return;
  if (options_.episode_steps > 0 && !recorder_->episode_has_all_samples()) {
    std::cerr << "airec bridge: episode " << recorder_->episode_index() << " has "
              << recorder_->counters().committed << " of " << options_.episode_steps
              << " samples: not saved (record on, or x to discard)\n";
    return;
  }
  sampler_->end_episode();
  const auto figures = episode_figures();
  const recording::RecorderCounters counters = recorder_->counters();
  const recording::SaveResult saved = recorder_->save_episode(figures);
  running_ = false;
  if (!saved.ok) {
    std::cerr << "airec bridge: saving episode " << recorder_->episode_index() << " failed: " << saved.message
              << "\n";
    return;
  }
  ++saved_;
  std::string line = "airec bridge: saved " + saved.path.string() + (automatic ? " (all samples in)" : "") +
                     ": " + std::to_string(counters.committed) + " samples";
  char text[64];
  for (const auto& [name, value] : figures) {
    std::snprintf(text, sizeof text, ", %s %g", name.c_str(), value);
    line += text;
  }
  std::snprintf(text, sizeof text, ", dropped_samples %lld", static_cast<long long>(counters.dropped));
  std::cerr << line << text << "\n";
}

void BridgeRecording::discard_episode(const char* why) {
  if (!running_) return;
  sampler_->end_episode();
  const int index = recorder_->episode_index();
  recorder_->discard_episode();
  running_ = false;
  std::cerr << "airec bridge: episode " << index << " discarded (" << why << ")\n";
}

void BridgeRecording::on_control_tick(std::chrono::steady_clock::time_point now) {
  if (requests_.discard.exchange(false)) discard_episode("x");
  if (requests_.record.exchange(false)) start_episode();
  if (requests_.save.exchange(false)) save_episode(false);
  if (running_ && recorder_->episode_has_all_samples()) save_episode(true);
  // A camera lost while recording is said once; the recording goes on without it (black images, counted).
  for (std::size_t c = 0; c < cameras_.size() && c < camera_lost_said_.size(); ++c)
    if (!camera_lost_said_[c] && cameras_[c]->state() == camera::CaptureState::kLost) {
      camera_lost_said_[c] = true;
      std::cerr << "airec bridge: camera " << layout_.cameras[c].name << " lost ("
                << cameras_[c]->lost_reason()
                << "): recording goes on without it; its images are black from here on\n";
    }
  // --record-episodes: the next one starts as soon as the last was saved.
  if (!running_ && saved_ < options_.record_episodes) start_episode();
  if (!running_ || now < next_status_) return;
  next_status_ += std::chrono::seconds(1);
  const EpisodeSampleFigures f = sampler_->figures();
  const recording::RecorderCounters c = recorder_->counters();
  const double elapsed_s = std::chrono::duration<double>(now - episode_start_).count();
  const double span_s = static_cast<double>(f.last_sample_ns - f.first_sample_ns) * 1e-9;
  char line[256];
  std::snprintf(line, sizeof line,
                "recording episode %d: %.1f s, %lld%s samples at %.1f/s, dropped %lld, late %lld, clipped "
                "commands %lld\n",
                recorder_->episode_index(), elapsed_s, static_cast<long long>(c.committed),
                options_.episode_steps > 0 ? ("/" + std::to_string(options_.episode_steps)).c_str() : "",
                span_s > 0 ? static_cast<double>(f.samples - 1) / span_s : 0.0,
                static_cast<long long>(c.dropped), static_cast<long long>(f.late_samples),
                static_cast<long long>(f.clipped_commands));
  std::cerr << line;
}

void BridgeRecording::finish() {
  if (running_ && recorder_->episode_has_all_samples()) save_episode(true);
  if (running_) {
    sampler_->end_episode();
    std::cerr << "airec bridge: episode " << recorder_->episode_index()
              << " was not saved: it stays as its .partial (airec dataset recover " << options_.dir
              << " keeps its flushed samples, --discard deletes it)\n";
    running_ = false;
  }
  for (auto& c : cameras_) c->stop();
}

}  // namespace airec::host::bridge
