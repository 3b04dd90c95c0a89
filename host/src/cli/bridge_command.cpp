#include "cli/bridge_command.hpp"

#include <signal.h>
#include <termios.h>
#include <unistd.h>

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
#include "bridge/bridge_replay.hpp"
#include "bridge/candump_log.hpp"
#include "bridge/dynamixel_follower.hpp"
#include "bridge/sim_follower.hpp"
#include "bridge/slcan_channel.hpp"
#include "bridge/socketcan_channel.hpp"
#include "dxl/serial_port.hpp"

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
};

// What run_bridge knows about the configuration beyond its values: its file's identity (for the session
// record).
struct LoadedConfig {
  BridgeConfig config;
  std::uint64_t identity = 0;
};

// Kernel receive filters: only the identifiers the pipeline takes reach the socket (the other nodes' traffic
// on a shared bus costs the real-time thread nothing).
std::vector<CanReceiveFilter> leader_bus_filters(const BridgeConfig& c) {
  std::vector<CanReceiveFilter> f{{link::kEstopId, 0x7FF, false}, {link::kBridgeControlId, 0x7FF, false}};
  for (const ArmBridgeConfig& arm : c.arms)
    if (arm.enabled)  // the arm's 64 identifiers: base + 0x00 .. base + 0x3F
      f.push_back({link::kArmBaseId[static_cast<int>(arm.arm)], 0x7C0, false});
  return f;
}
std::vector<CanReceiveFilter> follower_bus_filters(const BridgeConfig& c) {
  std::vector<CanReceiveFilter> f;
  for (const ArmBridgeConfig& arm : c.arms)
    if (arm.enabled)
      f.push_back({link::follower_frame_id(arm.arm, link::FollowerMessage::kState), 0x7FF, false});
  return f;
}

// One opened CAN bus of either backend; the loop sees it through AnyCanPort.
struct OpenedCanBus {
  std::unique_ptr<SocketCanChannel> socketcan;
  std::unique_ptr<SlcanChannel> slcan;
  AnyCanPort port() const { return socketcan ? AnyCanPort(*socketcan) : AnyCanPort(*slcan); }
};

OpenedCanBus open_can(const CanBusConfig& b, const std::string& log_name,
                      std::vector<CanReceiveFilter> filters) {
  OpenedCanBus opened;
  if (b.backend == CanBackend::kSocketCan) {
    SocketCanOptions o;
    o.fd = b.fd;
    o.filters = std::move(filters);
    // Room for ~100 ms of both arms' states at full rate should the thread ever stall, instead of the
    // kernel's default (a few dozen FD frames).
    o.receive_buffer_bytes = 1 << 20;
    opened.socketcan = SocketCanChannel::open(b.interface, o);
    return opened;
  }
  SlcanOptions o;
  o.name = log_name;
  o.serial_baud = static_cast<std::uint32_t>(b.slcan_serial_baud);
  o.bitrate_kbit = static_cast<std::uint32_t>(b.slcan_bitrate_kbit);
  o.fd = b.fd;
  opened.slcan = std::make_unique<SlcanChannel>(b.interface, o);
  return opened;
}

// Keys on a terminal, without Enter: the operator's e-stop and engage. Restores the terminal on exit.
class Keyboard {
 public:
  Keyboard() {
    if (!isatty(STDIN_FILENO) || tcgetattr(STDIN_FILENO, &saved_) != 0) return;
    termios raw = saved_;
    raw.c_lflag &= static_cast<tcflag_t>(~(ICANON | ECHO));
    raw.c_cc[VMIN] = 0;
    raw.c_cc[VTIME] = 1;  // reads return every 100 ms so the thread sees stop
    active_ = tcsetattr(STDIN_FILENO, TCSANOW, &raw) == 0;
  }
  ~Keyboard() {
    if (active_) tcsetattr(STDIN_FILENO, TCSANOW, &saved_);
  }
  bool active() const { return active_; }
  // The next key, or 0 after 100 ms without one.
  char key() const {
    char c = 0;
    return ::read(STDIN_FILENO, &c, 1) == 1 ? c : 0;
  }

 private:
  termios saved_{};
  bool active_ = false;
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

int run_live(const LoadedConfig& loaded, const BridgeOptions& o) {
  // --engage is engage_on_start and nothing else: one mechanism, which the session record carries into the
  // log (a BridgeControl sent as well could come before the follower's pose is known and be refused, which a
  // replay without --engage would then not reproduce).
  BridgeConfig config = loaded.config;
  if (o.engage) config.engage_on_start = true;
  BridgePipeline pipeline(config);  // the config was checked; a BridgeConfigError here is still exit 2
  const auto names = log_interface_names(config);
  OpenedCanBus leader;
  OpenedCanBus follower_can;
  std::unique_ptr<SimFollowerChannel> follower_sim;
  std::vector<std::unique_ptr<SerialPort>> serial_ports;
  HostClock clock;
  std::vector<std::unique_ptr<DynamixelFollower<SerialPort, HostClock>>> follower_dxl;
  std::vector<AnyCanPort> followers;
  try {
    leader = open_can(config.leader_bus, names[0], leader_bus_filters(config));
    switch (config.follower) {
      case FollowerKind::kCan:
        follower_can = open_can(config.follower_bus, names[1], follower_bus_filters(config));
        followers.push_back(follower_can.port());
        break;
      case FollowerKind::kSim:
        follower_sim =
            std::make_unique<SimFollowerChannel>(sim_follower_config_for(config), monotonic_now_ns, names[1]);
        followers.push_back(*follower_sim);
        break;
      case FollowerKind::kDynamixel:
        for (std::size_t k = 0; k < 2; ++k) {
          const ArmBridgeConfig& arm = config.arms[k];
          if (!arm.enabled) continue;
          auto port = std::make_unique<SerialPort>();
          if (!port->open(arm.dynamixel.device, static_cast<std::uint32_t>(arm.dynamixel.baud)))
            throw std::runtime_error(port->error());
          auto dxl = std::make_unique<DynamixelFollower<SerialPort, HostClock>>(*port, clock, arm.arm, arm,
                                                                                names[1]);
          dxl->open();
          followers.push_back(*dxl);
          serial_ports.push_back(std::move(port));
          follower_dxl.push_back(std::move(dxl));
        }
        break;
    }
  } catch (const std::exception& e) {
    std::cerr << "airec bridge: " << e.what() << "\n";
    return 1;
  }

  std::unique_ptr<CandumpLogWriter> log_writer;
  std::unique_ptr<CandumpRecorder> recorder;
  std::string log_path;
  if (!o.log_path.empty()) {
    try {
      // Never over an earlier session (a service with a fixed --log path restarts onto the same name).
      log_writer = create_session_log(o.log_path, std::vector<std::string>(names.begin(), names.end()),
                                      std::time(nullptr), log_path);
    } catch (const std::exception& e) {
      std::cerr << "airec bridge: " << e.what() << "\n";
      return 1;
    }
    if (log_path != o.log_path)
      std::cerr << "airec bridge: " << o.log_path
                << " exists (an earlier session, kept): this session's log is " << log_path << "\n";
    recorder = std::make_unique<CandumpRecorder>(*log_writer,
                                                 SessionRecord{config.engage_on_start, loaded.identity});
  }

  // Signals are taken by this thread only (sigtimedwait below): every other thread blocks them.
  sigset_t signals;
  sigemptyset(&signals);
  for (int s : {SIGINT, SIGTERM, SIGUSR1, SIGUSR2}) sigaddset(&signals, s);
  pthread_sigmask(SIG_BLOCK, &signals, nullptr);

  BridgeLoop loop(pipeline, leader.port(), followers, recorder.get(), config.period_s,
                  config.realtime.busy_poll);
  // Two flags: `quit` is the operator's (q, SIGINT, SIGTERM, --duration), `stop` the loop's. The loop runs on
  // until the exit report has been taken from it: a loop already stopped answers no report.
  std::atomic<bool> quit{false};
  std::atomic<bool> stop{false};
  std::thread rt([&] {
    for (const std::string& w : make_thread_realtime(config.realtime.fifo_priority, config.realtime.cpu,
                                                     config.realtime.lock_memory))
      std::cerr << "airec bridge: warning: " << w << "\n";
    loop.run(stop);
  });

  std::optional<Keyboard> keyboard;
  std::thread keys;
  if (o.keyboard) {
    keyboard.emplace();
    if (keyboard->active()) {
      std::cerr << "airec bridge: keys: e or space = E-STOP, r = reset e-stop, g = engage, d = disengage, q "
                   "= quit\n";
      keys = std::thread([&] {
        while (!quit.load()) {
          switch (keyboard->key()) {
            case 'e':
            case ' ':
              loop.request_estop();
              break;
            case 'r':
              loop.request_estop_reset();
              break;
            case 'g':
              loop.request_engage();
              break;
            case 'd':
              loop.request_disengage();
              break;
            case 'q':
              quit = true;
              break;
            default:
              break;
          }
        }
      });
    }
  }
  std::cerr << "airec bridge: running (" << names[0] << " -> " << names[1]
            << "); SIGUSR2 = e-stop, SIGUSR1 = "
            << "report now, SIGINT/SIGTERM = stop\n";

  const std::array<bool, 2> arms_enabled{config.arms[0].enabled, config.arms[1].enabled};
  const std::array<std::string, 2> follower_names{names[1],
                                                  follower_dxl.size() > 1 ? names[1] : std::string()};
  const auto start = std::chrono::steady_clock::now();
  auto next_report = start + std::chrono::duration<double>(config.stats_period_s);
  auto report = [&] {
    LoopReport r;
    // A generous wait: under emulation (the VM tests) the loop may take a while to answer.
    if (loop.take_report(r, 1000))
      std::cerr << format_report(r, arms_enabled, names[0], follower_names);
    else
      std::cerr << "airec bridge: the loop did not answer the report request within 1 s\n";
  };
  while (!quit.load()) {
    const timespec wait{0, 100'000'000};
    const int sig = sigtimedwait(&signals, nullptr, &wait);
    if (sig == SIGINT || sig == SIGTERM) quit = true;
    if (sig == SIGUSR2) loop.request_estop();
    if (sig == SIGUSR1) report();
    const auto now = std::chrono::steady_clock::now();
    if (config.stats_period_s > 0 && now >= next_report) {
      report();
      next_report += std::chrono::duration<double>(config.stats_period_s);
    }
    if (o.duration_s > 0 && now - start >= std::chrono::duration<double>(o.duration_s)) quit = true;
  }
  report();  // the exit report, while the loop still answers
  stop = true;
  rt.join();
  if (keys.joinable()) keys.join();
  if (log_writer) {
    log_writer->close();
    std::cerr << "airec bridge: log " << log_path << ": " << log_writer->written() << " frames written, "
              << log_writer->dropped() << " dropped";
    if (log_writer->write_failures()) std::cerr << ", write errors: " << log_writer->write_error();
    std::cerr << "\n";
    if (log_writer->dropped() || log_writer->write_failures()) return 1;
  }
  return 0;
}

int run_bridge(const BridgeOptions& o) {
  LoadedConfig loaded;
  BridgeConfig& config = loaded.config;
  try {
    config = load_bridge_config(o.config_path);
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
      "on stderr");
  cmd->add_option(
         "--replay", o->replay_path,
         "feed this log back through the pipeline instead of running live; exit 0 if the outputs are "
         "identical to the recorded ones, 1 with the first difference otherwise")
      ->check(CLI::ExistingFile)
      ->excludes("--log");
  cmd->add_option("--output", o->replay_output_path,
                  "with --replay: write the replayed outputs as a candump log");
  cmd->add_option("--duration", o->duration_s, "stop after this many seconds (0: until SIGINT, SIGTERM or q)")
      ->check(CLI::Range(0.0, 1e7));
  cmd->add_flag(
      "--engage", o->engage,
      "engage each arm as soon as its leader and follower are valid (engage_on_start = true; the log "
      "records it, so a replay needs no --engage)");
  cmd->add_flag("!--no-keyboard", o->keyboard, "do not read keys from the terminal");
  cmd->callback([o, &exit_code] { exit_code = run_bridge(*o); });
}

}  // namespace airec::host
