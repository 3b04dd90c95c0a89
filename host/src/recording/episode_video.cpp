#include "recording/episode_video.hpp"

#include <fcntl.h>
#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <charconv>
#include <cmath>
#include <cstring>
#include <optional>

#include "recording/episode_file_reader.hpp"

extern char** environ;

namespace airec::host::recording {

namespace {

using Kind = EpisodeVideoError::Kind;

[[noreturn]] void refuse(const std::string& message) {
  throw EpisodeVideoError(Kind::kInput, message);
}

std::string names_text(const std::vector<CameraLayout>& cameras) {
  std::string s;
  for (const auto& c : cameras) s += (s.empty() ? "" : ", ") + c.name;
  return s;
}

// ffmpeg parses -r as a rational or a decimal; the shortest decimal that reads back as the same double.
std::string rate_text(double fps) {
  char buf[64];
  const auto r = std::to_chars(buf, buf + sizeof buf, fps);
  return std::string(buf, r.ptr);
}

// The last `max_lines` non-empty lines of what ffmpeg wrote to its stderr (a file, so that a chatty ffmpeg
// never blocks on a full pipe while we block writing its stdin). Only the last 4 KiB are read.
std::string last_lines(int fd, int max_lines) {
  const off_t end = lseek(fd, 0, SEEK_END);
  if (end <= 0) return {};
  const off_t start = std::max<off_t>(0, end - 4096);
  std::string text(static_cast<std::size_t>(end - start), '\0');
  const ssize_t n = pread(fd, text.data(), text.size(), start);
  text.resize(n > 0 ? static_cast<std::size_t>(n) : 0);
  std::vector<std::string> lines;
  std::size_t from = 0;
  while (from < text.size()) {
    std::size_t to = text.find('\n', from);
    if (to == std::string::npos) to = text.size();
    if (to > from) lines.push_back(text.substr(from, to - from));
    from = to + 1;
  }
  if (start > 0 && !lines.empty()) lines.erase(lines.begin());  // cut in the middle
  std::string out;
  for (std::size_t i = lines.size() > static_cast<std::size_t>(max_lines) ? lines.size() - max_lines : 0;
       i < lines.size(); ++i)
    out += "\n  " + lines[i];
  return out;
}

// The ffmpeg child: its stdin a pipe we write frames into, its stdout /dev/null, its stderr an unlinked
// temporary file read back when it fails. SIGPIPE is ignored while it runs, so that an ffmpeg that dies
// early makes our write fail with EPIPE (and its own status gets reported) instead of killing airec.
class EncoderProcess {
 public:
  explicit EncoderProcess(const std::vector<std::string>& args) {
    struct sigaction ignore {};
    ignore.sa_handler = SIG_IGN;
    sigaction(SIGPIPE, &ignore, &previous_sigpipe_);

    std::string stderr_template = (std::filesystem::temp_directory_path() / "airec-ffmpeg-XXXXXX").string();
    stderr_fd_ = mkostemp(stderr_template.data(), O_CLOEXEC);
    if (stderr_fd_ < 0) fail_setup("cannot create a file for ffmpeg's messages");
    unlink(stderr_template.c_str());
    int fds[2];
    if (pipe2(fds, O_CLOEXEC) != 0) fail_setup("cannot create a pipe to ffmpeg");
    stdin_fd_ = fds[1];

    posix_spawn_file_actions_t actions;
    posix_spawn_file_actions_init(&actions);
    posix_spawn_file_actions_adddup2(&actions, fds[0], STDIN_FILENO);  // dup2 clears O_CLOEXEC
    posix_spawn_file_actions_addopen(&actions, STDOUT_FILENO, "/dev/null", O_WRONLY, 0);
    posix_spawn_file_actions_adddup2(&actions, stderr_fd_, STDERR_FILENO);
    // An ignored signal stays ignored across exec: give ffmpeg its default SIGPIPE back.
    posix_spawnattr_t attributes;
    posix_spawnattr_init(&attributes);
    sigset_t defaults;
    sigemptyset(&defaults);
    sigaddset(&defaults, SIGPIPE);
    posix_spawnattr_setsigdefault(&attributes, &defaults);
    posix_spawnattr_setflags(&attributes, POSIX_SPAWN_SETSIGDEF);

    std::vector<char*> argv;
    for (const auto& a : args) argv.push_back(const_cast<char*>(a.c_str()));
    argv.push_back(nullptr);
    const int error = posix_spawnp(&pid_, argv[0], &actions, &attributes, argv.data(), environ);
    posix_spawn_file_actions_destroy(&actions);
    posix_spawnattr_destroy(&attributes);
    close(fds[0]);
    if (error == ENOENT)
      fail_encoder("ffmpeg is not installed (no '" + args[0] +
                   "' on PATH): install the Debian package ffmpeg (scripts/install-deps.sh does)");
    if (error != 0) fail_encoder("cannot start ffmpeg: " + std::string(std::strerror(error)));
  }
  EncoderProcess(const EncoderProcess&) = delete;
  EncoderProcess& operator=(const EncoderProcess&) = delete;
  ~EncoderProcess() {
    if (pid_ > 0) {  // not finished (an exception): stop it, reap it
      close_stdin();
      kill(pid_, SIGTERM);
      wait_status();
    }
    release();
  }

  // False when ffmpeg no longer reads (it exited): finish() tells why.
  bool write_all(std::span<const std::uint8_t> bytes) {
    while (!bytes.empty()) {
      const ssize_t n = write(stdin_fd_, bytes.data(), bytes.size());
      if (n < 0 && errno == EINTR) continue;
      if (n <= 0) return false;
      bytes = bytes.subspan(static_cast<std::size_t>(n));
    }
    return true;
  }

  // Ends the input, waits for ffmpeg; throws EpisodeVideoError with its status and last messages unless it
  // exited with status 0.
  void finish() {
    close_stdin();
    const int status = wait_status();
    pid_ = 0;
    if (WIFEXITED(status) && WEXITSTATUS(status) == 0) return;
    const std::string how = WIFEXITED(status)     ? "exit status " + std::to_string(WEXITSTATUS(status))
                            : WIFSIGNALED(status) ? "killed by signal " + std::to_string(WTERMSIG(status))
                                                  : "status " + std::to_string(status);
    const std::string messages = last_lines(stderr_fd_, 6);
    fail_encoder("ffmpeg failed (" + how + ")" + (messages.empty() ? ", saying nothing" : ":" + messages));
  }

 private:
  [[noreturn]] void fail_setup(const std::string& what) {
    const std::string message = what + ": " + std::strerror(errno);
    release();
    throw EpisodeVideoError(Kind::kEncoder, message);
  }
  [[noreturn]] void fail_encoder(const std::string& message) {
    pid_ = 0;
    release();
    throw EpisodeVideoError(Kind::kEncoder, message);
  }
  void close_stdin() {
    if (stdin_fd_ >= 0) close(stdin_fd_);
    stdin_fd_ = -1;
  }
  int wait_status() {
    int status = 0;
    while (waitpid(pid_, &status, 0) < 0 && errno == EINTR) {
    }
    return status;
  }
  void release() {
    close_stdin();
    if (stderr_fd_ >= 0) close(stderr_fd_);
    stderr_fd_ = -1;
    if (!restored_) sigaction(SIGPIPE, &previous_sigpipe_, nullptr);
    restored_ = true;
  }

  pid_t pid_ = 0;
  int stdin_fd_ = -1;
  int stderr_fd_ = -1;
  struct sigaction previous_sigpipe_ {};
  bool restored_ = false;
};

// The layout indices of the cameras asked for (every camera when none is named).
std::vector<std::size_t> chosen_cameras(const std::vector<CameraLayout>& all,
                                        const std::vector<std::string>& names, const std::string& where) {
  std::vector<std::size_t> chosen;
  if (names.empty()) {
    for (std::size_t i = 0; i < all.size(); ++i) chosen.push_back(i);
    return chosen;
  }
  for (const auto& name : names) {
    const auto it =
        std::find_if(all.begin(), all.end(), [&](const CameraLayout& c) { return c.name == name; });
    if (it == all.end()) refuse(where + " has no camera '" + name + "'; its cameras: " + names_text(all));
    const auto index = static_cast<std::size_t>(it - all.begin());
    if (std::find(chosen.begin(), chosen.end(), index) != chosen.end())
      refuse("camera '" + name + "' is given twice");
    chosen.push_back(index);
  }
  return chosen;
}

}  // namespace

void TiledFrame::place(std::size_t tile, std::span<const std::uint8_t> image,
                       std::span<std::uint8_t> frame) const {
  const Tile& t = tiles.at(tile);
  const auto row_bytes = static_cast<std::size_t>(t.width_px) * kImageChannels;
  const auto frame_row_bytes = static_cast<std::size_t>(width_px) * kImageChannels;
  const auto x_bytes = static_cast<std::size_t>(t.x_px) * kImageChannels;
  for (int y = 0; y < t.height_px; ++y) {
    const auto yy = static_cast<std::size_t>(y);
    std::memcpy(frame.data() + yy * frame_row_bytes + x_bytes, image.data() + yy * row_bytes, row_bytes);
  }
}

TiledFrame tile_cameras(const std::vector<CameraLayout>& all, const std::vector<std::size_t>& cameras) {
  if (cameras.empty()) refuse("no camera to show");
  TiledFrame frame;
  int x_px = 0;
  for (const std::size_t c : cameras) {
    const CameraLayout& camera = all.at(c);
    frame.tiles.push_back({c, x_px, camera.width_px, camera.height_px});
    x_px += camera.width_px;
    frame.height_px = std::max(frame.height_px, camera.height_px);
  }
  frame.width_px = x_px + x_px % 2;
  frame.height_px += frame.height_px % 2;
  return frame;
}

std::filesystem::path default_video_path(const std::filesystem::path& episode) {
  std::filesystem::path out = episode;
  if (out.extension() == ".hdf5") return out.replace_extension(".mp4");
  return out += ".mp4";
}

EpisodeVideoResult write_episode_video(const EpisodeVideoOptions& options) {
  namespace fs = std::filesystem;
  const std::string where = options.episode.string();
  // A .partial's rows after its last flush may be half written; recover keeps exactly the flushed ones.
  if (options.episode.filename().string().find(kPartialSuffix) != std::string::npos)
    refuse(where + " is an interrupted recording (.partial): run 'airec dataset recover " +
           options.episode.parent_path().string() + "' first, then make the video of the episode it keeps");
  std::optional<EpisodeFileReader> reader;
  try {
    reader.emplace(options.episode);
  } catch (const h5::Error& e) {
    refuse(std::string(e.what()) + " (not an episode file)");
  }
  if (reader->was_interrupted())
    refuse(where +
           " is still marked as being written (an interrupted recording): run 'airec dataset recover' "
           "on its folder first");
  const EpisodeLayout& layout = reader->layout();
  if (layout.cameras.empty())
    refuse(where + " has no camera (its camera_names is empty): there is no picture to make a video of");
  if (reader->rows() == 0) refuse(where + " holds no sample");

  double fps = options.fps;
  if (fps == 0.0) {
    fps = layout.rate_Hz;
    if (!(fps > 0.0) || !std::isfinite(fps))
      refuse(where + " has no usable recording rate (rate_Hz " + rate_text(fps) + "): give --fps");
  } else if (!(fps > 0.0) || !std::isfinite(fps)) {
    refuse("--fps must be a positive number of frames per second, not " + rate_text(fps));
  }
  // 1000 fps is far above any camera (ALOHA records at 50 Hz); ffmpeg's H.264 levels do not go higher.
  if (fps > 1000.0) refuse("--fps " + rate_text(fps) + " is above 1000");

  const std::vector<std::size_t> cameras = chosen_cameras(layout.cameras, options.cameras, where);
  const TiledFrame frame = tile_cameras(layout.cameras, cameras);

  const fs::path output = options.output.empty() ? default_video_path(options.episode) : options.output;
  std::error_code ec;
  if (fs::exists(output, ec) && fs::equivalent(output, options.episode, ec))
    refuse(output.string() + " is the episode itself");
  if (fs::exists(output, ec) && !options.overwrite)
    refuse(output.string() + " exists already (--force replaces it)");
  if (fs::is_directory(output, ec)) refuse(output.string() + " is a folder");
  const fs::path folder = output.has_parent_path() ? output.parent_path() : fs::path(".");
  if (!fs::is_directory(folder, ec)) refuse("folder " + folder.string() + " does not exist");
  // Encoded under a name of its own, renamed when ffmpeg succeeded: never a truncated MP4 under the name.
  const fs::path encoding = folder / ("." + output.filename().string() + ".encoding");

  const std::vector<std::string> args = {
      "ffmpeg",    "-hide_banner",
      "-loglevel", "error",
      "-f",        "rawvideo",
      "-pix_fmt",  "rgb24",
      "-s",        std::to_string(frame.width_px) + "x" + std::to_string(frame.height_px),
      "-r",        rate_text(fps),
      "-i",        "-",
      "-c:v",      "libx264",
      "-pix_fmt",  "yuv420p",
      "-f",        "mp4",
      "-y",        encoding.string()};

  std::vector<std::uint8_t> pixels(frame.frame_bytes(), 0);  // the padding stays black
  std::vector<std::vector<std::uint8_t>> images;
  for (const auto& t : frame.tiles) images.emplace_back(layout.cameras[t.camera].image_bytes());
  try {
    EncoderProcess ffmpeg(args);
    bool accepted = true;
    for (std::int64_t row = 0; row < reader->rows() && accepted; ++row) {
      for (std::size_t t = 0; t < frame.tiles.size(); ++t) {
        try {
          reader->read_camera_image(row, frame.tiles[t].camera, images[t]);
        } catch (const h5::Error& e) {
          refuse(where + ": " + e.what());
        }
        frame.place(t, images[t], pixels);
      }
      accepted = ffmpeg.write_all(pixels);
    }
    ffmpeg.finish();  // throws when ffmpeg failed, also when it stopped reading early
    if (!accepted)
      throw EpisodeVideoError(Kind::kEncoder, "ffmpeg stopped reading frames but reported success");
    if (fs::exists(output, ec) && !options.overwrite)
      refuse(output.string() + " appeared while encoding; not replaced (--force replaces it)");
    fs::rename(encoding, output);
  } catch (...) {
    fs::remove(encoding, ec);
    throw;
  }

  EpisodeVideoResult result;
  result.output = output;
  result.frames = reader->rows();
  result.width_px = frame.width_px;
  result.height_px = frame.height_px;
  result.fps = fps;
  for (const auto& t : frame.tiles) result.cameras.push_back(layout.cameras[t.camera].name);
  return result;
}

}  // namespace airec::host::recording
