#include "cli/bridge_command.hpp"

#include <atomic>
#include <chrono>
#include <cstdio>
#include <ctime>
#include <fstream>
#include <iostream>
#include <memory>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include "bridge/any_can_port.hpp"
#include "bridge/bridge_config.hpp"
#include "bridge/bridge_loop.hpp"
#include "bridge/bridge_pipeline.hpp"
#include "bridge/bridge_recording.hpp"
#include "bridge/bridge_replay.hpp"
#include "bridge/can_bus_open.hpp"
#include "bridge/candump_log.hpp"
#include "bridge/follower_registry.hpp"
#include "bridge/loop_thread.hpp"
#include "bridge/operator_input.hpp"
#include "bridge/session_report.hpp"
#include "calibration/gravity_calibration.hpp"
#include "calibration/leader_calibrations.hpp"

namespace airec::host {
namespace {

using namespace airec::host::bridge;

struct BridgeOptions {
  std::string config_path;
  std::string log_path;
  std::string replay_path;
  std::string replay_output_path;
  double duration_s = 0.0;
  bool engage = false;
  bool keyboard = true;
  RecordingOptions recording;            // --record and its options
  std::vector<std::string> calib_paths;  // leaders' gravity calibrations: their SHC limits to the leaders
};

// Each --calib file's [neutral] SHC limits into the configuration of the arm whose leader URDF it was made
// for (docs/bridge.md, "Gravity calibration"). Throws std::runtime_error naming the file and why.
void apply_leader_calibrations(const std::vector<std::string>& paths, BridgeConfig& config) {
  const auto calibrations = assign_leader_calibrations(paths);
  for (std::size_t a = 0; a < calibrations.size(); ++a) {
    if (!calibrations[a]) continue;
    const GravityCalibration& c = *calibrations[a];
    const char* side = a == 0 ? "left" : "right";
    if (!config.arms[a].enabled)
      throw std::runtime_error(std::string("a calibration of the ") + side + " leader (" + c.data_source +
                               ") was given, but arm." + side + " is not enabled in the configuration");
    if (!c.neutral)
      throw std::runtime_error(std::string("the ") + side +
                               " leader's calibration has no [neutral] (its SHC limits): run `airec calib "
                               "neutral` on it first");
    link::LimitsUpdate limits{};
    if (c.neutral->shc_limit_Nm.size() > limits.limit_Nm.size())
      throw std::runtime_error(std::string("the ") + side +
                               " leader's calibration has more joints than the link carries");
    for (std::size_t j = 0; j < c.neutral->shc_limit_Nm.size(); ++j)
      limits.limit_Nm[j] = static_cast<float>(c.neutral->shc_limit_Nm[j]);
    config.arms[a].leader_limits = limits;
  }
}

// What run_bridge knows about the configuration beyond its values: its file's identity (for the session
// record).
struct LoadedConfig {
  BridgeConfig config;
  std::uint64_t identity = 0;
};

int run_replay(const LoadedConfig& loaded, const BridgeOptions& o) {
  BridgeConfig config = loaded.config;
  const auto names = log_interface_names(config);
  std::vector<RecordedFrame> log;
  std::optional<SessionRecord> session;
  try {
    CandumpLogReader reader(o.replay_path);
    CandumpRecord r;
    while (reader.next(r)) {
      int interface = -1;
      for (int i = 0; i < 3; ++i)
        if (r.interface_name() == names[static_cast<std::size_t>(i)]) interface = i;
      if (interface < 0) {
        std::cerr << "airec bridge: " << o.replay_path << ":" << reader.line_number() << ": interface '"
                  << r.interface_name() << "' is none of this configuration's (" << names[0] << ", "
                  << names[1] << ", " << names[2] << "): was the log written with another config?\n";
        return 2;
      }
      if (r.kind != CandumpFrameKind::kData) continue;  // error frames are bus events, not pipeline inputs
      const RecordedFrame frame{r.time_ns, interface, r.frame};
      if (SessionRecord s; decode_session_record(frame, s)) {  // neither an input nor an output
        if (!session) session = s;
        continue;
      }
      log.push_back(frame);
    }
  } catch (const std::exception& e) {
    std::cerr << "airec bridge: " << e.what() << "\n";
    return 2;
  }
  // How the session engaged is the log's to say: the recorded engage_on_start (config or --engage) is
  // replayed, so a replay needs nothing on its command line beyond the configuration.
  if (session) {
    if (o.engage && !session->engage_on_start)
      std::cerr << "airec bridge: --engage ignored: the log records a session without engage_on_start\n";
    config.engage_on_start = session->engage_on_start;
    if (session->config_identity != loaded.identity) {
      char ids[64];
      std::snprintf(ids, sizeof ids, "%016llx, this file %016llx",
                    static_cast<unsigned long long>(session->config_identity),
                    static_cast<unsigned long long>(loaded.identity));
      std::cerr << "airec bridge: warning: " << o.replay_path
                << " was recorded with another configuration file (" << ids << "): its outputs may differ\n";
    }
  } else {
    if (o.engage) config.engage_on_start = true;
    std::cerr << "airec bridge: " << o.replay_path
              << " has no session record (written by an older airec): engage_on_start is taken from the "
                 "configuration"
              << (o.engage ? " and --engage" : "") << "\n";
  }
  const auto recorded = recorded_outputs(log);
  const auto replayed = replay(config, log);
  if (!o.replay_output_path.empty()) {
    CandumpLogWriter out(o.replay_output_path, {names[0], names[1], names[2]}, replayed.size() + 16);
    for (const RecordedFrame& r : replayed) out.log(r.time_ns, r.interface, r.frame);
    out.close();
  }
  const std::string diff = compare_outputs(recorded, replayed);
  std::printf("replay: %zu inputs, %zu outputs recorded, %zu replayed: %s\n", log.size() - recorded.size(),
              recorded.size(), replayed.size(), diff.empty() ? "identical" : diff.c_str());
  return diff.empty() ? 0 : 1;
}

// A live session: the units it is made of, composed. Each says on stderr what went wrong; exit status 1 for
// a failure at run time (a bus or servo that cannot be opened, a log that lost frames).
int run_live(const LoadedConfig& loaded, const BridgeOptions& o) {
  // --engage is engage_on_start and nothing else: one mechanism, which the session record carries into the
  // log (a BridgeControl sent as well could come before the follower's pose is known and be refused, which a
  // replay without --engage would then not reproduce).
  BridgeConfig config = loaded.config;
  if (o.engage) config.engage_on_start = true;
  BridgePipeline pipeline(config);  // the config was checked; a BridgeConfigError here is still exit 2
  const auto names = log_interface_names(config);
  OpenedCanBus leader;
  FollowerSinks followers;
  std::optional<SessionLog> log;
  try {
    leader = open_can(config.leader_bus, names[0], leader_bus_filters(config));
    followers = make_follower_sinks(FollowerContext{config, names[1]});
    if (!o.log_path.empty())
      log.emplace(o.log_path, names, SessionRecord{config.engage_on_start, loaded.identity});
  } catch (const std::exception& e) {
    std::cerr << "airec bridge: " << e.what() << "\n";
    return 1;
  }

  const OperatorSignals signals;  // before any thread starts: only signals.wait() takes them
  std::vector<FollowerSink*> sinks;
  for (const auto& f : followers) sinks.push_back(f.get());
  BridgeLoop loop(pipeline, leader.port(), sinks, log ? log->recorder() : nullptr, config.period_s,
                  config.realtime.busy_poll);
  // --record: cameras, recorder and sampler before the loop thread starts (it holds the sampler), and
  // destroyed after it stopped.
  std::optional<BridgeRecording> recording;
  if (!o.recording.dir.empty()) {
    try {
      recording.emplace(o.recording, config, loaded.identity, loop.session_offset_ns());
      recording->start_cameras();
    } catch (const std::exception& e) {
      std::cerr << "airec bridge: --record: " << e.what() << "\n";
      return 1;
    }
    loop.set_step_observer(recording->observer());
    if (!o.keyboard && o.recording.record_episodes == 0)
      std::cerr << "airec bridge: warning: --record with --no-keyboard: episodes are started and saved with "
                   "the keys r and w, so none will be recorded\n";
  }
  // Two flags: `quit` is the operator's (q, SIGINT, SIGTERM, --duration), the loop thread's stop its own. The
  // loop runs on until the exit report has been taken from it: a loop already stopped answers no report.
  LoopThread rt(loop, config.realtime);
  std::atomic<bool> quit{false};
  OperatorKeys keys(loop, quit, o.keyboard, recording ? &recording->requests() : nullptr);
  std::cerr << "airec bridge: running (" << names[0] << " -> " << names[1]
            << "); SIGUSR2 = e-stop, SIGUSR1 = "
            << "report now, SIGINT/SIGTERM = stop\n";

  SessionReporter reporter(loop, config, names, sinks.size());
  const auto start = std::chrono::steady_clock::now();
  while (!quit.load()) {
    switch (signals.wait(100'000'000)) {
      case OperatorSignals::Event::kStop:
        quit = true;
        break;
      case OperatorSignals::Event::kEstop:
        loop.request_estop();
        std::cerr << "airec bridge: SIGUSR2: E-STOP requested\n";
        break;
      case OperatorSignals::Event::kReport:
        reporter.report();
        break;
      case OperatorSignals::Event::kNone:
        break;
    }
    const auto now = std::chrono::steady_clock::now();
    reporter.on_time(now);
    if (recording) recording->on_control_tick(now);
    if (o.duration_s > 0 && now - start >= std::chrono::duration<double>(o.duration_s)) quit = true;
  }
  reporter.report();  // the exit report, while the loop still answers
  rt.stop();
  keys.join();
  if (recording) recording->finish();
  return log && !log->close_and_report() ? 1 : 0;
}

// The recording options that need --record, given without it: named (exit 2), since a session the
// operator meant to record should not run unrecorded.
std::string recording_without_record(const CLI::App& cmd) {
  for (const char* name :
       {"--episode-steps", "--rate-hz", "--task", "--camera", "--image-size", "--record-episodes"})
    if (cmd.count(name) > 0) return std::string(name) + " is a recording option: give --record DIR too";
  return {};
}

int run_bridge(const BridgeOptions& o) {
  LoadedConfig loaded;
  BridgeConfig& config = loaded.config;
  try {
    config = load_bridge_config(o.config_path);
    try {
      apply_leader_calibrations(o.calib_paths, config);
    } catch (const std::runtime_error& e) {
      std::cerr << "airec bridge: " << e.what() << "\n";
      return 2;
    }
    std::ifstream file(o.config_path, std::ios::binary);
    const std::string bytes((std::istreambuf_iterator<char>(file)), std::istreambuf_iterator<char>());
    loaded.identity = config_identity(bytes);
    if (config.follower == FollowerKind::kCan && !config.follower_bus.fd)
      throw BridgeConfigError("follower_bus.fd",
                              "the follower command frame is CAN FD (48 bytes): set fd = true");
    BridgeConfig engaged = config;  // what a live run with --engage builds: checked here too
    engaged.engage_on_start = engaged.engage_on_start || o.engage;
    BridgePipeline check(engaged);
  } catch (const BridgeConfigError& e) {
    // what() is "file:line: key: why" when the parser knows where; the file alone otherwise.
    std::cerr << "airec bridge: " << (e.location().empty() ? o.config_path + ": " : "") << e.what() << "\n";
    return 2;
  } catch (const std::exception& e) {
    std::cerr << "airec bridge: " << o.config_path << ": " << e.what() << "\n";
    return 2;
  }
  // A joint calibration the self-test has not passed for (a new one, or one changed since): driving the arm
  // could move a joint the wrong way or a turn off. Replays command nothing and are not held back.
  for (const ArmBridgeConfig& arm : config.arms) {
    const DynamixelFollowerConfig& d = arm.dynamixel;
    if (o.replay_path.empty() && arm.enabled && config.follower == FollowerKind::kDynamixel &&
        !d.joint_calibration_path.empty() && !d.self_test_passed) {
      const char* side = arm.arm == link::Arm::kLeft ? "left" : "right";
      std::cerr << "airec bridge: arm " << side << ": " << d.joint_calibration_path
                << " has not passed the self-test for its values (calibration " << d.joint_calibration_hash
                << "): run `airec calib check --arm " << side << " --config " << o.config_path
                << " ...` with the leader and the follower in the same posture first (docs/bringup.md)\n";
      return 2;
    }
  }
  if (!o.recording.dir.empty()) {
    const std::string why = recording_options_problem(o.recording, 1.0 / config.period_s);
    if (!why.empty()) {
      std::cerr << "airec bridge: " << why << "\n";
      return 2;
    }
  }
  return o.replay_path.empty() ? run_live(loaded, o) : run_replay(loaded, o);
}

}  // namespace

void add_bridge_command(CLI::App& app, int& exit_code) {
  auto o = std::make_shared<BridgeOptions>();
  CLI::App* cmd = app.add_subcommand(
      "bridge",
      "Relay the leader arms to the follower: receive -> decode -> validate -> map -> safety -> send, at "
      "the\n"
      "leader's rate on a real-time thread. Safety is always on: follower limits, velocity and acceleration\n"
      "limits, a bumpless engage from the follower's own pose, a 20 ms staleness hold, a latched e-stop\n"
      "(CAN id 0x001, the e key, SIGUSR2) that only a reset clears. The follower does not move until "
      "engaged\n"
      "(g key, a BridgeControl frame on id 0x002, --engage or engage_on_start). docs/bridge.md explains it "
      "all;\n"
      "config/bridge.toml is a commented example.\n\n"
      "Examples:\n"
      "  airec bridge --config /etc/airec/bridge.toml --log session.log\n"
      "  airec bridge --config bridge.toml --replay session.log      # same outputs as recorded? exit 0 if "
      "so");
  cmd->add_option("--config", o->config_path,
                  "TOML configuration (bad key or value: message naming it, exit 2)")
      ->required()
      ->check(CLI::ExistingFile);
  cmd->add_option(
      "--log", o->log_path,
      "write both buses (and the raw targets) to this candump log (candump, canplayer, python-can "
      "read it). An existing file is never overwritten: the session then goes to FILE-<UTC time>.EXT, named "
      "on stderr (default: no log)");
  cmd->add_option(
         "--replay", o->replay_path,
         "feed this log back through the pipeline instead of running live; exit 0 if the outputs are "
         "identical to the recorded ones, 1 with the first difference otherwise")
      ->check(CLI::ExistingFile)
      ->excludes("--log");
  cmd->add_option("--output", o->replay_output_path,
                  "with --replay: write the replayed outputs as a candump log (default: compared only)")
      ->needs("--replay");
  cmd->add_option("--duration", o->duration_s,
                  "stop after this many seconds, 0..1e7 (default 0: until SIGINT, SIGTERM or q)")
      ->check(CLI::Range(0.0, 1e7).description(""));
  cmd->add_flag(
      "--engage", o->engage,
      "engage each arm as soon as its leader and follower are valid (engage_on_start = true; the log "
      "records it, so a replay needs no --engage)");
  cmd->add_flag_callback(
      "--no-keyboard", [o] { o->keyboard = false; }, "do not read keys from the terminal");
  RecordingOptions& r = o->recording;
  cmd->add_option(
         "--record", r.dir,
         "record ACT/ALOHA episodes into this dataset folder (created if missing; docs/bridge.md, "
         "\"Recording\"): r starts an episode (again: the running one is discarded), w saves it, x "
         "discards it; the e-stop reset is then R. The follower's pose, the commands, the leaders and the "
         "cameras are sampled on the real-time thread at --rate-hz (default: no recording)")
      ->excludes("--replay");
  cmd->add_option(
      "--episode-steps", r.episode_steps,
      "samples per episode (default 500: 10 s at 50 Hz); the episode is saved as soon as they are in. ACT "
      "stacks a dataset's episodes: keep one length per dataset. 0: no fixed length, saved on w");
  cmd->add_option("--record-episodes", r.record_episodes,
                  "record this many episodes back to back from the start, each saved when it has its "
                  "--episode-steps samples, without keys (a session under systemd); 0 (default): the keys "
                  "start them");
  cmd->add_option("--rate-hz", r.rate_Hz,
                  "recording rate, Hz (default 50, ACT's 0.02 s); must divide the pipeline's rate "
                  "(1 / period_s: 50, 100, 25... of 1 kHz)");
  cmd->add_option("--task", r.task,
                  "what the operator is asked to do, stored in each episode (default: empty)");
  cmd->add_option(
      "--camera", r.cameras,
      "NAME=DEVICE[,WxH][,yuyv|mjpeg], repeatable: record camera NAME (head, left_wrist or right_wrist) "
      "from a V4L2 device, asking it for WxH (default 640x480) in that format (default: YUYV if offered). "
      "A sample without a frame within half a frame period gets a black image, counted per camera. "
      "Example: --camera head=/dev/v4l/by-id/usb-ZED-video-index0,1344x376,yuyv");
  cmd->add_option("--image-size", r.image_size,
                  "recorded image size, HxW pixels (default 240x320, at most 480x640): every camera's frame "
                  "is resized to it");
  cmd->add_option("--calib", o->calib_paths,
                  "a leader's gravity calibration file with a [neutral] (`airec calib neutral`; one per "
                  "leader, matched to models/leader_arm*.urdf, refused if it fits neither): its SHC limits "
                  "are sent to that leader in a LimitsUpdate when it first reports (default: none, the "
                  "leaders keep their blob's)");
  cmd->footer(
      "Recording (--record DIR): press r to start an episode, w to save it (automatic after "
      "--episode-steps samples), x to discard it. Then `airec dataset check DIR`.\n"
      "  airec bridge --config bridge.toml --engage --record data/pick --task 'pick the cup' \\\n"
      "      --camera head=/dev/video0 --camera left_wrist=/dev/video2,640x480,mjpeg");
  cmd->callback([o, cmd, &exit_code] {
    if (const std::string why = recording_without_record(*cmd); o->recording.dir.empty() && !why.empty()) {
      std::cerr << "airec bridge: " << why << "\n";
      exit_code = 2;
      return;
    }
    exit_code = run_bridge(*o);
  });
}

}  // namespace airec::host
