// `airec calib capture` (docs/calibration.md, "Capturing gravity samples"): the pose set from the URDF
// (calibration/gravity_pose_set.hpp), the arm driven through it over a real adapter or the simulated servos
// (calibration/gravity_capture.hpp), each row appended to the CSV as it is measured. The file is the resume
// point: rerun the same command and the rows already in it are skipped; a file from another pose set is
// refused. SIGINT: no new move, the arm holds where it is (torque on), the rows measured are on disk; a
// second SIGINT during the rest move (--rest) stops that too.
#include "cli/calib_capture_command.hpp"
#include "cli/calib_neutral_command.hpp"

#include <unistd.h>

#include <atomic>
#include <chrono>
#include <cmath>
#include <csignal>
#include <cstdio>
#include <fstream>
#include <iostream>
#include <memory>
#include <set>
#include <sstream>
#include <string>
#include <vector>

#include "calibration/gravity_capture.hpp"
#include "calibration/gravity_pose_set.hpp"
#include "calibration/gravity_samples.hpp"
#include "calibration/joint_calibration.hpp"
#include "dxl/serial_port.hpp"
#include "model/urdf_arm_loader.hpp"
#include "sim/servo_chain.hpp"
#include "sim/servo_chain_transport.hpp"

namespace airec::host {
namespace {

constexpr int kRuntimeFailure = 1;
constexpr int kBadInput = 2;

struct CaptureOptions {
  std::string urdf_path;
  std::string out_path;
  int poses = 200;
  std::uint64_t seed = 1;
  double margin_rad = 0.15;
  std::string port;
  std::uint32_t baud = 4'000'000;
  std::string sim;  // "leader" or "follower"
  std::uint64_t perturb_seed = 1;
  double current_noise_lsb = 2.0;
  std::string joints_path;
  double speed_rad_s = 0.5;
  double approach_speed_rad_s = 0.1;
  double delta_rad = 0.1;
  double window_s = 0.5;
  double settle_timeout_s = 10.0;
  int max_rows = -1;
  std::string rest_text;
  bool torque_off = false;
};

// The first SIGINT stops the capture; a second one stops the rest move too. Lock-free atomics only: what a
// signal handler may touch.
std::atomic<bool> g_stop{false};
std::atomic<bool> g_abort{false};
static_assert(std::atomic<bool>::is_always_lock_free);

extern "C" void on_sigint(int) {
  if (g_stop.load()) g_abort.store(true);
  g_stop.store(true);
}

int fail(const std::string& message, int status) {
  std::cerr << "airec calib capture: " << message << "\n";
  return status;
}

std::string fixed(double v, int digits) {
  std::ostringstream s;
  s.precision(digits);
  s << std::fixed << v;
  return s.str();
}

std::string duration_text(double s) {
  const auto total = static_cast<long>(s + 0.5);
  char text[32];
  if (total >= 3600)
    std::snprintf(text, sizeof text, "%ldh%02ldm", total / 3600, total / 60 % 60);
  else
    std::snprintf(text, sizeof text, "%ldm%02lds", total / 60, total % 60);
  return text;
}

// One line updated in place on a terminal; plain lines otherwise (a log file, a test).
class ProgressBar {
 public:
  ProgressBar() : tty_(isatty(STDERR_FILENO) == 1), start_(std::chrono::steady_clock::now()) {}
  void show(const CaptureProgress& p, const GravitySample& last) {
    const double elapsed = std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count();
    const double eta = elapsed / p.rows_this_run * (p.rows_total - p.rows_done);
    if (tty_) {
      constexpr int kWidth = 30;
      const int filled = p.rows_total == 0 ? kWidth : kWidth * p.rows_done / p.rows_total;
      std::cerr << "\r[" << std::string(static_cast<std::size_t>(filled), '#')
                << std::string(static_cast<std::size_t>(kWidth - filled), '.') << "] " << p.rows_done << "/"
                << p.rows_total << " rows, ETA " << duration_text(eta) << "   " << std::flush;
      shown_ = true;
    } else {
      std::cerr << "row " << p.rows_done << "/" << p.rows_total << ": pose " << last.pose << " direction "
                << (last.direction > 0 ? "+1" : "-1") << ", ETA " << duration_text(eta) << "\n";
    }
  }
  void end_line() {
    if (shown_) std::cerr << "\n";
    shown_ = false;
  }

 private:
  bool tty_;
  bool shown_ = false;
  std::chrono::steady_clock::time_point start_;
};

// The rows of an existing --out, after checking that it was made with this pose set; throws CaptureError.
std::set<std::pair<int, int>> rows_already_captured(const CaptureOptions& o,
                                                    const std::vector<std::string>& joints,
                                                    const std::vector<std::string>& provenance) {
  std::set<std::pair<int, int>> done;
  {
    std::ifstream probe(o.out_path, std::ios::binary | std::ios::ate);
    if (!probe || probe.tellg() <= 0) return done;
  }
  GravitySampleReadOptions read;
  read.expected_joints = joints;
  GravitySampleSet existing;
  try {
    existing = load_gravity_samples(o.out_path, read);
  } catch (const std::exception& e) {
    throw CaptureError(std::string(e.what()) + " (a capture cannot resume from it: give another --out)",
                       kBadInput);
  }
  // The lines that decide which rows the file's pose and direction indices mean.
  for (const std::string key : {" pose_set:", " delta_rad:"}) {
    std::string mine, theirs;
    for (const auto& c : provenance)
      if (c.rfind(key, 0) == 0) mine = c;
    for (const auto& c : existing.comments)
      if (c.rfind(key, 0) == 0) theirs = c;
    if (mine != theirs)
      throw CaptureError(o.out_path + " was captured with another pose set (its '#" + theirs +
                             "', this command's '#" + mine +
                             "'): rerun the command that made it to resume, or give another --out",
                         kBadInput);
  }
  for (const GravitySample& s : existing.samples) {
    if (s.pose >= o.poses)
      throw CaptureError(
          o.out_path + ": pose " + std::to_string(s.pose) + " is not in a set of " + std::to_string(o.poses),
          kBadInput);
    done.insert({s.pose, s.direction});
  }
  return done;
}

int run_capture(const CaptureOptions& o) {
  if (o.port.empty() == o.sim.empty())
    return fail("give --port DEV (a real adapter) or --sim leader|follower", kBadInput);
  if (!o.sim.empty() && o.sim != "leader" && o.sim != "follower")
    return fail("--sim is leader or follower, not '" + o.sim + "'", kBadInput);
  if (!o.port.empty() && o.joints_path.empty())
    return fail("--port needs --joints FILE (the arm's joint calibration, `airec calib joints`)", kBadInput);
  if (o.poses < 1 || !(o.speed_rad_s > 0.0) || !(o.approach_speed_rad_s > 0.0) || !(o.window_s > 0.0) ||
      !(o.delta_rad >= 0.0) || !(o.current_noise_lsb >= 0.0) || !(o.settle_timeout_s > 0.0))
    return fail(
        "--poses >= 1; --speed-rad-s, --approach-speed-rad-s, --window-s, --settle-timeout-s > 0; "
        "--delta-rad, --current-noise-lsb >= 0",
        kBadInput);

  const UrdfLoadResult urdf = load_urdf_arm_file(o.urdf_path);
  if (!urdf.ok) return fail(urdf.error, kBadInput);
  const core::ArmModel<double>& model = urdf.arm.model;
  CaptureArm arm;
  arm.joint_names = urdf.arm.joint_names;
  for (int j = 0; j < model.joint_count; ++j) {
    arm.lower_rad.push_back(model.joints[static_cast<std::size_t>(j)].lower_rad);
    arm.upper_rad.push_back(model.joints[static_cast<std::size_t>(j)].upper_rad);
  }
  std::vector<double> rest;
  if (!o.rest_text.empty()) {
    std::string list_error;
    if (!parse_angle_list(o.rest_text, "--rest", rest, list_error) || rest.size() != arm.joint_names.size())
      return fail(
          "--rest needs " + std::to_string(arm.joint_names.size()) + " angles in rad, comma-separated",
          kBadInput);
    for (std::size_t j = 0; j < rest.size(); ++j)
      if (rest[j] < arm.lower_rad[j] || rest[j] > arm.upper_rad[j])
        return fail("--rest: " + arm.joint_names[j] + " = " + fixed(rest[j], 3) +
                        " rad is outside its limits [" + fixed(arm.lower_rad[j], 3) + ", " +
                        fixed(arm.upper_rad[j], 3) + "]",
                    kBadInput);
  }

  PoseSetOptions pose_options;
  pose_options.pose_count = o.poses;
  pose_options.seed = o.seed;
  pose_options.margin_rad = o.margin_rad;
  pose_options.approach_delta_rad = o.delta_rad;
  PoseSet poses;
  try {
    poses = choose_gravity_poses(model, pose_options);
  } catch (const std::exception& e) {
    return fail(std::string("pose set: ") + e.what(), kBadInput);
  }
  std::printf(
      "pose set: %d poses from %d collision-free candidates, condition number %.1f (%d identifiable "
      "combinations of %d scaled columns), fingerprint %s\n",
      o.poses, poses.candidates, poses.quality.condition_number, poses.quality.rank, poses.quality.columns,
      poses.fingerprint.c_str());
  std::fflush(stdout);

  // The transport and the servo layout.
  std::unique_ptr<ServoChain> chain;
  std::unique_ptr<ServoTransport> transport;
  try {
    if (!o.sim.empty()) {
      ServoChainOptions c;
      c.arm = o.sim == "leader" ? ServoChainArm::kLeader : ServoChainArm::kFollower;
      c.baud_bps = o.baud;
      c.mass_perturbation.seed = o.perturb_seed;
      c.current_noise_std_lsb = o.current_noise_lsb;
      chain = std::make_unique<ServoChain>(c);
      transport = std::make_unique<ServoChainTransport>(
          *chain, "sim " + o.sim + " (perturb-seed " + std::to_string(o.perturb_seed) + ", current noise " +
                      fixed(o.current_noise_lsb, 2) + " LSB, virtual time)");
      arm.servos = sim_capture_servos(o.sim == "follower");
    } else {
      auto serial = std::make_unique<SerialServoTransport>();
      std::string error;
      if (!serial->open(o.port, o.baud, error)) return fail(error, kRuntimeFailure);
      // Each read waits for the adapter's latency timer: a 16 ms one makes the capture slow, not wrong.
      if (const std::string warning = usb_latency_warning(o.port); !warning.empty())
        std::cerr << "warning: " << warning << "\n";
      transport = std::move(serial);
    }
    if (!o.joints_path.empty())
      arm.servos = capture_servos_from_calibration(load_joint_calibration(o.joints_path), model.joint_count);
  } catch (const CaptureError& e) {
    return fail(e.what(), e.exit_status());
  } catch (const std::exception& e) {
    return fail(e.what(), kBadInput);
  }

  GravitySampleSet header;
  header.joint_names = arm.joint_names;
  header.comments = {" airec calib capture",
                     " urdf: " + o.urdf_path,
                     " pose_set: seed " + std::to_string(o.seed) + ", poses " + std::to_string(o.poses) +
                         ", margin_rad " + fixed(o.margin_rad, 4) + ", fingerprint " + poses.fingerprint,
                     " delta_rad: " + fixed(o.delta_rad, 4),
                     " window_s: " + fixed(o.window_s, 3) + ", speed_rad_s " + fixed(o.speed_rad_s, 3),
                     " transport: " + transport->description()};

  std::set<std::pair<int, int>> done;
  try {
    done = rows_already_captured(o, arm.joint_names, header.comments);
  } catch (const CaptureError& e) {
    return fail(e.what(), e.exit_status());
  }
  const int total = 2 * o.poses;
  if (static_cast<int>(done.size()) >= total) {
    std::printf("%s already holds all %d rows: nothing to do\n", o.out_path.c_str(), total);
    return 0;
  }
  if (!done.empty())
    std::printf("resuming: %zu of %d rows already in %s\n", done.size(), total, o.out_path.c_str());

  CaptureSettings settings;
  settings.delta_rad = o.delta_rad;
  settings.speed_rad_s = o.speed_rad_s;
  settings.approach_speed_rad_s = o.approach_speed_rad_s;
  settings.window_s = o.window_s;
  settings.settle_timeout_s = o.settle_timeout_s;
  settings.max_rows = o.max_rows;

  struct sigaction action {};
  action.sa_handler = on_sigint;
  sigemptyset(&action.sa_mask);
  sigaction(SIGINT, &action, nullptr);

  ProgressBar bar;
  GravitySample last_row;
  int status = 0;
  bool stopped = false;
  std::unique_ptr<GravityCapture> capture;
  try {
    capture = std::make_unique<GravityCapture>(*transport, arm, settings);
    capture->bring_up();
    const std::uint64_t start_ns = transport->now_ns();
    const CaptureOutcome outcome = capture->run(
        poses.q_rad, done,
        [&](const GravitySample& s) {
          last_row = s;
          try {
            append_gravity_sample(o.out_path, header, s);
          } catch (const std::exception& e) {
            throw CaptureError(e.what(), kRuntimeFailure);
          }
        },
        [&](const CaptureProgress& p) {
          bar.show(p, last_row);  // run() calls on_row just before
        },
        &g_stop);
    bar.end_line();
    stopped = outcome.stopped;
    const int in_file = static_cast<int>(done.size()) + outcome.rows_measured;
    const double arm_time_s = static_cast<double>(transport->now_ns() - start_ns) * 1e-9;
    if (stopped) {
      std::printf(
          "stopped after %d new rows (%d of %d in %s). The arm holds its posture, torque on. To resume, "
          "run the same command again.\n",
          outcome.rows_measured, in_file, total, o.out_path.c_str());
    } else {
      std::printf("captured %d rows (%d of %d in %s) in %s of the arm's time\n", outcome.rows_measured,
                  in_file, total, o.out_path.c_str(), duration_text(arm_time_s).c_str());
    }
  } catch (const CaptureError& e) {
    bar.end_line();
    status = fail(e.what(), e.exit_status());
    if (capture != nullptr && capture->brought_up())
      std::cerr << "the servos that still answer hold their last goal, torque on; rows measured are in "
                << o.out_path << " (rerun the same command to resume)\n";
  }
  // Afterwards, in every case but a bring-up that never got the servos: the rest move, then torque off,
  // only when asked (a leader arm falls without torque).
  if (capture != nullptr && status == 0) {
    try {
      if (!rest.empty()) {
        std::printf("moving to the rest posture (Ctrl-C again to stop there)\n");
        capture->move_to(rest, &g_abort);
      }
      if (o.torque_off) {
        capture->torque_off();
        std::printf("torque off\n");
      } else {
        std::printf(
            "torque stays on: the servos hold (--torque-off releases them; a leader arm then falls)\n");
      }
    } catch (const CaptureError& e) {
      status = fail(e.what(), e.exit_status());
    }
  }
  std::fflush(stdout);
  return status;
}

}  // namespace

void add_calib_capture_command(CLI::App& calib, int& exit_code) {
  auto o = std::make_shared<CaptureOptions>();
  CLI::App* c = calib.add_subcommand(
      "capture",
      "Drive an arm through a pose set chosen to identify its gravity terms and record, per pose and "
      "direction\n"
      "of approach, the joint angles and holding torques (docs/calibration.md, \"Capturing gravity "
      "samples\").\n"
      "Rows are appended to --out as they are measured; rerun the same command to resume. Ctrl-C stops "
      "safely:\n"
      "the arm holds where it is, torque on.\n"
      "Examples:\n"
      "  airec calib capture --urdf models/leader_arm.urdf --port /dev/ttyUSB0 --joints leader_left.toml "
      "--out g.csv\n"
      "  airec calib capture --urdf models/leader_arm.urdf --sim leader --perturb-seed 3 --poses 12 --out "
      "g.csv");
  c->add_option("--urdf", o->urdf_path, "URDF of the arm (its joints, limits and nominal masses)")
      ->required();
  c->add_option("--out", o->out_path, "The gravity samples CSV (appended to; resumed from if it exists)")
      ->required();
  c->add_option("--poses", o->poses, "Poses in the set, each measured from both directions (default 200)");
  c->add_option("--seed", o->seed, "Seed of the pose set's random candidates (default 1)");
  c->add_option("--margin-rad", o->margin_rad, "Poses stay this far inside every joint limit (default 0.15)");
  c->add_option(
      "--port", o->port,
      "Serial device of a real Dynamixel adapter (U2D2); real time (default: none, give it or --sim)");
  c->add_option("--baud", o->baud, "Bus rate in bit/s (default 4000000)");
  c->add_option(
      "--sim", o->sim,
      "leader or follower: the simulated arm (MuJoCo and simulated servos) in virtual time, instead of "
      "--port (default: none)");
  c->add_option(
      "--perturb-seed", o->perturb_seed,
      "--sim: the simulated arm as built, every body's mass and centre of mass off the model's by up "
      "to 30 % by this seed (0: as drawn; default 1)");
  c->add_option(
      "--current-noise-lsb", o->current_noise_lsb,
      "--sim: standard deviation of the Present Current reading's noise, in LSB of 2.69 mA (default 2)");
  c->add_option("--joints", o->joints_path,
                "Joint calibration (`airec calib joints`): which servo drives which joint, zero, direction "
                "(required with --port; --sim defaults to the simulated arm's own layout)");
  c->add_option("--speed-rad-s", o->speed_rad_s, "Largest joint speed of a move (default 0.5)");
  c->add_option("--approach-speed-rad-s", o->approach_speed_rad_s,
                "Speed of the last stretch, via point to pose: slow enough not to overshoot (default 0.1)");
  c->add_option(
      "--delta-rad", o->delta_rad,
      "Approach: via q - delta (from below) and q + delta (from above) on every joint (default 0.1)");
  c->add_option("--window-s", o->window_s, "Present Current averaged over this at rest (default 0.5)");
  c->add_option("--settle-timeout-s", o->settle_timeout_s,
                "A joint not still within this after a move is an error (default 10)");
  c->add_option("--max-rows", o->max_rows,
                "Stop after this many new rows, as Ctrl-C would (default: no limit)");
  c->add_option(
      "--rest", o->rest_text,
      "After the capture (or a stop): move to this posture, rad per joint, comma-separated (default: "
      "stay)");
  c->add_flag("--torque-off", o->torque_off,
              "After the capture and the rest move: torque off (a leader arm falls: support it)");
  c->callback([o, &exit_code] { exit_code = run_capture(*o); });
}

}  // namespace airec::host
