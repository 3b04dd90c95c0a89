// sim_servo_peer: plays the leader arm's nine servos for the firmware running in QEMU. QEMU's UART0 is a
// chardev socket connected here; every byte the firmware sends goes into sim_hal's SimServoBus (nine
// simulated XM430-W350, IDs 1..9, on the MuJoCo leader arm), and every byte the servos answer goes back. The
// bytes are the real Protocol 2.0 packets of the firmware's own codec, both ways.
//
// Time. QEMU's clock and the simulation's virtual clock are different clocks, and the host decides how fast
// either runs, so the peer couples them by the protocol instead of by time:
//   - within a transaction the World advances by the wire time of what is heard and answered (SimServoBus
//     charges it, at the real leader's 4 Mbit/s);
//   - each Sync Read or Fast Sync Read starts a new control tick: before answering it, the World advances to
//     t0 + k x 1 ms (k = the tick's index, t0 = where the servo set-up ended).
// So physics moves exactly 1 ms per control tick however fast QEMU or the host runs, and a run is the same
// every time as long as every reply reaches the firmware before its deadline in QEMU time (see
// docs/firmware.md, "Closed loop in QEMU").
//
// What the peer does to the arm and checks on it, from the plant (not from what the firmware reports):
//   - holds the arm at a displaced posture for the first --hold-ticks ticks (an operator's hand: the posture
//     is re-set before every tick), then lets go; SHC must bring it back to the firmware's neutral posture;
//     meanwhile the hand squeezes the gripper trigger from 0 to 0.3 rad, so that its slot in the LeaderState
//     (host_link_checker.hpp) is compared with a moving trigger;
//   - from --check-from-tick on (after the core's switching ramps), every Goal Current written is within the
//     SHC band: |torque - gravity torque| <= L + 2 current LSB per joint;
//   - corrupts every --corrupt-every'th read reply (one byte, via SimServoBus's fault injection, so the
//     firmware's CRC check must catch it) and reports how many it corrupted;
//   - counts Sync Reads and Sync Writes against --expect-ticks;
//   - with --host-socket, plays the host on the firmware's UART1 too (host_link_checker.hpp): decodes every
//     LeaderState and checks it against the plant, sends SHC off/on, an e-stop latch and reset, and time-sync
//     requests; the Goal Currents written in an e-stop tick must then all be 0, and such ticks are exempt
//     from the SHC band.
// Prints "PEER ..." summary lines and "SIM SERVO PEER PASS" or "SIM SERVO PEER FAIL"; exit 0 only on PASS.
//
//   sim_servo_peer --socket PATH [--expect-ticks N] [--hold-ticks N] [--corrupt-every N] [--check-from-tick
//   N]
//                  [--accept-timeout-s S] [--idle-timeout-s S] [--host-socket PATH]
#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

#include "airec/dxl/packet.hpp"
#include "airec/dxl/receiver.hpp"
#include "airec/sim/mujoco_plant.hpp"
#include "airec/sim/servo.hpp"
#include "airec/sim/servo_bus.hpp"
#include "airec/sim/world.hpp"
#include "host_link_checker.hpp"
#include "leader_arm_table.hpp"
#include "unix_socket.hpp"

namespace airec::test {
namespace {

constexpr std::size_t kServos = 9;           // joints 1..8, then the gripper trigger
constexpr double kTriggerSqueeze_rad = 0.3;  // where the hand leaves the trigger (its travel is 0..0.6 rad)
constexpr int kJoints = firmware::kLeaderJointCount;
constexpr std::uint64_t kTickPeriod_ns = 1'000'000;

struct PeerOptions {
  std::string socket_path;
  std::string host_socket_path;  // empty: no host link
  int expect_ticks = -1;         // -1: do not check the count
  int hold_ticks = 200;
  std::uint32_t corrupt_every = 0;  // 0: no corruption
  // The core's switching ramps last >= 50 ticks (min_ramp_time_s); the band holds once they are done.
  int check_from_tick = 100;
  int accept_timeout_s = 30;
  int idle_timeout_s = 20;
  // Where the operator holds the arm: the self-test's displaced posture, 0.2 to 0.8 rad from neutral, inside
  // every joint's limits.
  std::array<double, kJoints> start_rad = {0.6, -0.4, 0.3, -0.8, 0.5, 0.4, -0.3, 0.2};
  // As the firmware's own check: Coulomb friction (0.08 N.m in the MJCF) against Kp = L / 0.1 rad stops a
  // joint up to 0.039 rad short of neutral.
  double homed_tolerance_rad = 0.06;
  bool host_link = false;  // set when --host-socket is given
};

[[noreturn]] void usage(const char* why) {
  std::fprintf(
      stderr,
      "sim_servo_peer: %s\nusage: sim_servo_peer --socket PATH [--expect-ticks N] [--hold-ticks N]\n"
      "         [--corrupt-every N] [--check-from-tick N] [--accept-timeout-s S] [--idle-timeout-s S]\n"
      "         [--host-socket PATH]\n",
      why);
  std::exit(2);
}

PeerOptions parse_options(int argc, char** argv) {
  PeerOptions o;
  for (int i = 1; i < argc; ++i) {
    const std::string arg = argv[i];
    if (i + 1 >= argc) usage(("missing value after " + arg).c_str());
    const std::string value = argv[++i];
    char* end = nullptr;
    const long number = std::strtol(value.c_str(), &end, 10);
    const bool numeric = end != value.c_str() && *end == '\0' && number >= 0;
    if (arg == "--socket" || arg == "--host-socket") {
      (arg == "--socket" ? o.socket_path : o.host_socket_path) = value;
      continue;
    }
    if (!numeric) usage(("not a non-negative number: " + arg + " " + value).c_str());
    if (arg == "--expect-ticks")
      o.expect_ticks = static_cast<int>(number);
    else if (arg == "--hold-ticks")
      o.hold_ticks = static_cast<int>(number);
    else if (arg == "--corrupt-every")
      o.corrupt_every = static_cast<std::uint32_t>(number);
    else if (arg == "--check-from-tick")
      o.check_from_tick = static_cast<int>(number);
    else if (arg == "--accept-timeout-s")
      o.accept_timeout_s = static_cast<int>(number);
    else if (arg == "--idle-timeout-s")
      o.idle_timeout_s = static_cast<int>(number);
    else
      usage(("unknown option " + arg).c_str());
  }
  if (o.socket_path.empty()) usage("--socket is required");
  o.host_link = !o.host_socket_path.empty();
  return o;
}

// The servos and the arm, and what was seen of the firmware's traffic.
class ServoPeer {
 public:
  explicit ServoPeer(const PeerOptions& options)
      : options_(options), world_(plant_), bus_(world_, {}), host_(HostScript{}) {
    firmware::fill_leader_core_config(firmware_config_);
    for (std::size_t i = 0; i < kServos; ++i) {
      sim::SimServoConfig c;
      c.id = static_cast<std::uint8_t>(i + 1);
      servos_[i] = std::make_unique<sim::SimServo>(c);  // factory Return Delay (500 us) until set up
      if (!world_.attach(*servos_[i], i)) throw std::runtime_error("cannot attach servo");
      bus_.attach(*servos_[i]);
    }
    hold_posture();
  }

  // Bytes from the firmware, in arrival order; answers for the firmware are appended to `answers`.
  void hear(std::span<const std::uint8_t> bytes, std::vector<std::uint8_t>& answers) {
    request_rx_.feed(bytes, [&](dxl::RxEvent e, const dxl::Receiver& r) {
      if (e == dxl::RxEvent::kPacketReady) on_request(r.packet(), answers);
    });
  }

  // Bytes from the firmware's host link (UART1); the host's frames are appended to `answers`.
  void hear_host(std::span<const std::uint8_t> bytes, std::vector<std::uint8_t>& answers) {
    host_.hear(bytes, answers);
  }

  // The summary and the verdict, once the firmware has gone (QEMU exited).
  bool report(double wall_s) const {
    std::vector<std::string> failures;
    // The SHC band, over the ticks after the ramps that did not run under the host's e-stop; in those every
    // Goal Current must be 0 instead.
    double worst_homing_Nm = 0.0, worst_over_limit_Nm = -1e9;
    int checked_ticks = 0, estop_ticks = 0, estop_nonzero_ticks = 0;
    for (int k = 0; k < static_cast<int>(tick_over_limit_Nm_.size()); ++k) {
      const auto i = static_cast<std::size_t>(k);
      if (options_.host_link && host_.latched_after_tick(k - 1)) {
        ++estop_ticks;
        if (tick_max_abs_current_lsb_[i] != 0) ++estop_nonzero_ticks;
        continue;
      }
      if (k < options_.check_from_tick) continue;
      ++checked_ticks;
      worst_homing_Nm = std::max(worst_homing_Nm, tick_homing_Nm_[i]);
      worst_over_limit_Nm = std::max(worst_over_limit_Nm, tick_over_limit_Nm_[i]);
    }
    const sim::FaultCounters faults = bus_.total_fault_counters();
    std::printf("PEER traffic: requests=%u set-up=%u sync_reads=%d sync_writes=%d other=%u undecodable=%u\n",
                requests_, setup_requests_, sync_reads_, sync_writes_, other_requests_,
                undecodable_requests_);
    std::printf("PEER time: sim %.3f s in %d ticks (late tick starts %d), host %.2f s\n",
                static_cast<double>(world_.now_ns()) * 1e-9, sync_reads_, late_tick_starts_, wall_s);
    std::printf("PEER faults: corrupted=%u of %u read replies (every %u), dropped=%u late=%u\n",
                faults.corrupted, read_replies_, options_.corrupt_every, faults.dropped, faults.late);
    std::printf(
        "PEER homing: released at tick %d, max |q - neutral| %.4f rad; at the end %.4f rad (tolerance "
        "%.3f)\n",
        release_tick_, released_deviation_rad_, deviation_from_neutral_rad(), options_.homed_tolerance_rad);
    std::printf("PEER final q [rad]:");
    for (int i = 0; i < kJoints; ++i) std::printf(" %.4f", joint_rad(i));
    std::printf(
        "\nPEER goal currents: %d ticks checked, worst |torque - gravity| %.4f N.m against L %.4f N.m "
        "(over L by %.4f, tolerance %.4f)\n",
        checked_ticks, worst_homing_Nm, limit_Nm(0), worst_over_limit_Nm, current_tolerance_Nm());
    if (options_.host_link) {
      std::printf("PEER e-stop on the bus: %d ticks latched, %d of them with a Goal Current not 0\n",
                  estop_ticks, estop_nonzero_ticks);
      host_.report(options_.expect_ticks, failures);
      if (estop_ticks == 0 || estop_nonzero_ticks != 0)
        failures.push_back("the Goal Currents written under the e-stop were not all 0");
    }

    if (options_.expect_ticks >= 0 &&
        (sync_reads_ != options_.expect_ticks || sync_writes_ != options_.expect_ticks))
      failures.push_back("expected " + std::to_string(options_.expect_ticks) + " Sync Reads and Sync Writes");
    if (setup_requests_ == 0) failures.push_back("no servo set-up traffic");
    if (undecodable_requests_ != 0) failures.push_back("undecodable instruction packets");
    if (late_tick_starts_ != 0) failures.push_back("a tick's traffic took more than 1 ms of sim time");
    if (release_tick_ < 0) failures.push_back("the arm was never released (too few ticks)");
    if (release_tick_ >= 0 && !(deviation_from_neutral_rad() <= options_.homed_tolerance_rad &&
                                deviation_from_neutral_rad() < 0.2 * released_deviation_rad_))
      failures.push_back("the arm did not return to neutral (within tolerance and 20 % of its displacement)");
    if (checked_ticks == 0) failures.push_back("no Goal Current was checked");
    if (worst_over_limit_Nm > current_tolerance_Nm()) failures.push_back("a Goal Current left the SHC band");
    if (options_.corrupt_every != 0 && faults.corrupted == 0) failures.push_back("no reply was corrupted");
    for (const std::string& f : failures) std::printf("PEER FAIL: %s\n", f.c_str());
    std::printf(failures.empty() ? "SIM SERVO PEER PASS\n" : "SIM SERVO PEER FAIL\n");
    return failures.empty();
  }

 private:
  void on_request(std::span<const std::uint8_t> packet, std::vector<std::uint8_t>& answers) {
    ++requests_;
    dxl::InstructionPacket instruction;
    if (dxl::decode_instruction(packet, params_, instruction) != dxl::Result::kOk) {
      ++undecodable_requests_;
      return;
    }
    const auto inst = static_cast<dxl::Instruction>(instruction.instruction);
    const bool read = inst == dxl::Instruction::kSyncRead || inst == dxl::Instruction::kFastSyncRead;
    if (read) start_tick(instruction);
    if (inst == dxl::Instruction::kSyncWrite)
      ++sync_writes_;
    else if (!read && sync_reads_ == 0)
      ++setup_requests_;
    else if (!read)
      ++other_requests_;

    bus_.send(packet);
    if (read) clear_injected_faults();
    const std::size_t pending = bus_.pending_bytes();
    if (pending > 0) {
      const std::size_t start = answers.size();
      answers.resize(start + pending);
      // The whole answer: the World moves to the arrival of its last byte.
      bus_.receive(std::span<std::uint8_t>(answers.data() + start, pending), UINT64_MAX);
    }
    if (inst == dxl::Instruction::kSyncWrite) check_goal_currents();
  }

  // A read request opens control tick k: the World moves to t0 + k ms first, so physics advances 1 ms per
  // tick whatever QEMU's clock did meanwhile. The operator's hand holds the arm until hold_ticks.
  void start_tick(const dxl::InstructionPacket& request) {
    if (sync_reads_ == 0) t0_ns_ = world_.now_ns();
    const std::uint64_t tick_start_ns = t0_ns_ + static_cast<std::uint64_t>(sync_reads_) * kTickPeriod_ns;
    if (world_.now_ns() > tick_start_ns) ++late_tick_starts_;
    if (sync_reads_ < options_.hold_ticks) hold_posture();
    world_.advance_to(tick_start_ns);
    std::array<double, HostLinkChecker::kJoints> q{};
    for (int i = 0; i < kJoints; ++i) q[static_cast<std::size_t>(i)] = joint_rad(i);
    host_.record_plant(
        sync_reads_, q,
        plant_.joint_positions_rad()[static_cast<std::size_t>(plant_.dof_of_joint("gripper_trigger"))]);
    if (sync_reads_ == options_.hold_ticks) {
      release_tick_ = sync_reads_;
      released_deviation_rad_ = deviation_from_neutral_rad();
    }
    ++sync_reads_;
    inject_faults(request);
  }

  // Corrupts one byte of every corrupt_every'th read reply (counted over all servos' replies to read
  // requests): the servo's answer is scheduled by send(), so its fault knob is set just for that send.
  void inject_faults(const dxl::InstructionPacket& request) {
    // Sync Read / Fast Sync Read parameters: address (2), length (2), then the listed IDs.
    if (request.params.size() < 4) return;
    for (std::size_t k = 4; k < request.params.size(); ++k) {
      ++read_replies_;
      const std::uint8_t id = request.params[k];
      if (options_.corrupt_every == 0 || read_replies_ % options_.corrupt_every != 0 || id < 1 ||
          id > kServos)
        continue;
      sim::FaultConfig f;
      f.corrupt_probability = 1.0;
      bus_.set_faults(id - 1u, f);
      faulted_[id - 1u] = true;
    }
  }
  void clear_injected_faults() {
    for (std::size_t i = 0; i < kServos; ++i) {
      if (faulted_[i]) bus_.set_faults(i, {});
      faulted_[i] = false;
    }
  }

  // The firmware's command against the band it must stay in: Goal Current as torque, minus the gravity
  // torque at the arm's posture (the firmware's feed-forward, from its own copy of the model), at most L.
  void check_goal_currents() {
    if (sync_reads_ == 0) return;  // set-up traffic
    const std::vector<double> gravity_Nm = plant_.port_gravity_torque_Nm();
    double homing = 0.0, over = -1e9;
    int max_abs_lsb = 0;
    for (int i = 0; i < kJoints; ++i) {
      const auto k = static_cast<std::size_t>(i);
      const auto lsb = servos_[k]->register_signed(dxl::xm::kGoalCurrent);
      const double torque_Nm = core::goal_current_lsb_to_torque_Nm<double>(core::kXm430W350, lsb);
      const double homing_Nm = std::fabs(torque_Nm - gravity_Nm[k]);
      homing = std::max(homing, homing_Nm);
      over = std::max(over, homing_Nm - limit_Nm(i));
      max_abs_lsb = std::max(max_abs_lsb, static_cast<int>(lsb < 0 ? -lsb : lsb));
    }
    // Tick k = sync_reads_ - 1 (the write follows its read); judged in report(), once the host link has said
    // which ticks ran under the e-stop.
    const auto tick = static_cast<std::size_t>(sync_reads_ - 1);
    if (tick_homing_Nm_.size() <= tick) {
      tick_homing_Nm_.resize(tick + 1, 0.0);
      tick_over_limit_Nm_.resize(tick + 1, -1e9);
      tick_max_abs_current_lsb_.resize(tick + 1, 0);
    }
    tick_homing_Nm_[tick] = homing;
    tick_over_limit_Nm_[tick] = over;
    tick_max_abs_current_lsb_[tick] = max_abs_lsb;
  }

  void hold_posture() {
    std::vector<sim::JointAngle> posture;
    for (int i = 0; i < kJoints; ++i)
      posture.push_back({"joint" + std::to_string(i + 1), options_.start_rad[static_cast<std::size_t>(i)]});
    // The trigger (unpowered: its Goal Current is 0) squeezed linearly over the hold; it stays about where it
    // is left (its friction, 0.08 N.m, is 30 times its gravity torque).
    const double squeeze =
        options_.hold_ticks > 0 ? static_cast<double>(sync_reads_) / options_.hold_ticks : 0.0;
    posture.push_back({"gripper_trigger", kTriggerSqueeze_rad * std::min(squeeze, 1.0)});
    plant_.set_posture(posture);
  }

  double joint_rad(int i) const {
    return plant_.joint_positions_rad()[static_cast<std::size_t>(
        plant_.dof_of_joint("joint" + std::to_string(i + 1)))];
  }
  double deviation_from_neutral_rad() const {
    double worst = 0.0;
    for (int i = 0; i < kJoints; ++i)
      worst =
          std::max(worst, std::fabs(joint_rad(i) - static_cast<double>(firmware_config_.shc.neutral_rad[i])));
    return worst;
  }
  double limit_Nm(int joint) const {
    return static_cast<double>(firmware_config_.shc.joints[static_cast<std::size_t>(joint)].limit_Nm);
  }
  // Two Goal Current LSB, as the HAL-in-the-loop tests allow: the rounding to an LSB, and the gravity
  // torque of the firmware's float model at the posture it read (one tick and one encoder tick old) against
  // MuJoCo's at the posture now.
  static double current_tolerance_Nm() {
    return 2.0 * core::goal_current_lsb_to_torque_Nm<double>(core::kXm430W350, 1);
  }

  PeerOptions options_;
  core::LeaderCoreConfig<float> firmware_config_{};
  sim::MujocoArmPlant plant_;
  sim::World world_;
  sim::SimServoBus bus_;
  std::array<std::unique_ptr<sim::SimServo>, kServos> servos_{};
  std::array<bool, kServos> faulted_{};
  dxl::Receiver request_rx_{};
  std::array<std::uint8_t, dxl::kMaxPacketBytes> params_{};

  std::uint32_t requests_ = 0;
  std::uint32_t setup_requests_ = 0;
  std::uint32_t other_requests_ = 0;
  std::uint32_t undecodable_requests_ = 0;
  std::uint32_t read_replies_ = 0;
  int sync_reads_ = 0;
  int sync_writes_ = 0;
  int late_tick_starts_ = 0;
  std::uint64_t t0_ns_ = 0;
  int release_tick_ = -1;
  double released_deviation_rad_ = 0.0;
  std::vector<double> tick_homing_Nm_;
  std::vector<double> tick_over_limit_Nm_;
  std::vector<int> tick_max_abs_current_lsb_;
  HostLinkChecker host_;
};

int run(const PeerOptions& options) {
  ServoPeer peer(options);
  UnixSocketServer server(options.socket_path);
  std::unique_ptr<UnixSocketServer> host;
  if (options.host_link) host = std::make_unique<UnixSocketServer>(options.host_socket_path);
  std::printf("PEER listening on %s%s%s\n", options.socket_path.c_str(), options.host_link ? " and " : "",
              options.host_socket_path.c_str());
  std::fflush(stdout);
  // QEMU connects its chardevs in the order of its command line: UART0's first, then UART1's.
  if (!server.accept_client(options.accept_timeout_s * 1000) ||
      (host && !host->accept_client(options.accept_timeout_s * 1000))) {
    std::printf("PEER FAIL: nobody connected within %d s\nSIM SERVO PEER FAIL\n", options.accept_timeout_s);
    return 1;
  }
  const auto t_start = std::chrono::steady_clock::now();
  std::array<std::uint8_t, 4096> buffer{};
  std::vector<std::uint8_t> answers;
  answers.reserve(4096);
  bool servo_open = true, host_open = host != nullptr;
  while (servo_open || host_open) {
    std::array<pollfd, 2> fds{};
    fds[0] = {servo_open ? server.connection_fd() : -1, POLLIN, 0};
    fds[1] = {host_open ? host->connection_fd() : -1, POLLIN, 0};
    const int r = ::poll(fds.data(), fds.size(), options.idle_timeout_s * 1000);
    if (r < 0 && errno == EINTR) continue;
    if (r <= 0) {
      std::printf("PEER FAIL: the firmware sent nothing for %d s\nSIM SERVO PEER FAIL\n",
                  options.idle_timeout_s);
      return 1;
    }
    for (int side = 0; side < 2; ++side) {
      if (fds[static_cast<std::size_t>(side)].revents == 0) continue;
      UnixSocketServer& s = side == 0 ? server : *host;
      std::size_t n = 0;
      if (s.read_some(buffer, n, 0) != UnixSocketServer::ReadStatus::kData) {
        (side == 0 ? servo_open : host_open) = false;
        continue;
      }
      answers.clear();
      const std::span<const std::uint8_t> bytes(buffer.data(), n);
      if (side == 0)
        peer.hear(bytes, answers);
      else
        peer.hear_host(bytes, answers);
      if (!answers.empty() && !s.write_all(answers)) (side == 0 ? servo_open : host_open) = false;
    }
  }
  const double wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t_start).count();
  return peer.report(wall_s) ? 0 : 1;
}

}  // namespace
}  // namespace airec::test

int main(int argc, char** argv) {
  const airec::test::PeerOptions options = airec::test::parse_options(argc, argv);
  try {
    return airec::test::run(options);
  } catch (const std::exception& e) {
    std::printf("PEER FAIL: %s\nSIM SERVO PEER FAIL\n", e.what());
    return 1;
  }
}
