// HAL-in-the-loop: what Soft Homing Control does, shown through the whole chain (core + Dynamixel codec on
// the leader loop, simulated servos on a byte-level bus, the MuJoCo arm, the simulated operator).
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>

#include "airec/dxl/control_table.hpp"
#include "airec/sim/can_bus.hpp"
#include "airec/sim/posture_metrics.hpp"
#include "app/host_link.hpp"
#include "sim/leader_session.hpp"

namespace airec::test {
namespace {

using HilRig = host::LeaderSession;
using HilOptions = host::LeaderSessionOptions;
using host::kWorkPosture_rad;

constexpr double kLsbTorque_Nm = 0.00269 * (4.1 / 2.3);  // one Goal Current LSB on an XM430-W350

std::array<double, 8> displaced() {
  std::array<double, 8> q = kWorkPosture_rad;
  const std::array<double, 8> offset = {0.35, -0.3, 0.5, 0.4, -0.6, 0.45, -0.5, 0.6};
  for (std::size_t i = 0; i < 8; ++i) q[i] += offset[i];
  return q;
}

double max_deviation_from_neutral(const std::array<double, 8>& q) {
  double worst = 0.0;
  for (std::size_t i = 0; i < 8; ++i) worst = std::max(worst, std::fabs(q[i] - kWorkPosture_rad[i]));
  return worst;
}

// The torque each servo really produced beyond the gravity feed-forward, from the servo's own Present
// Current. At a tick's end the servo's current reflects the Goal Current written one tick before, so it is
// compared with that tick's feed-forward; ticks while a switching ramp is in progress (start-up) are not
// compared, since the ramped feed-forward is not the full tau_g.
class HomingTorqueMonitor {
 public:
  explicit HomingTorqueMonitor(HilRig& rig) : rig_(rig) {}
  void on_tick() {
    const auto& cmd = rig_.app().last_command();
    if (have_previous_ && !previous_transitioning_) {
      for (int i = 0; i < HilRig::kJoints; ++i) {
        const auto k = static_cast<std::size_t>(i);
        const double applied = rig_.servo(k).present_current_lsb() * kLsbTorque_Nm;
        const double homing = std::fabs(applied - previous_ff_Nm_[k]);
        worst_Nm[k] = std::max(worst_Nm[k], homing);
        worst_over_limit_Nm = std::max(worst_over_limit_Nm, homing - static_cast<double>(rig_.limit_Nm(i)));
      }
      ++compared_ticks;
    }
    for (int i = 0; i < HilRig::kJoints; ++i)
      previous_ff_Nm_[static_cast<std::size_t>(i)] = static_cast<double>(cmd.gravity_Nm[i]);
    previous_transitioning_ = cmd.shc.transitioning;
    have_previous_ = true;
  }
  std::array<double, 8> worst_Nm{};
  double worst_over_limit_Nm = -1e9;
  int compared_ticks = 0;

 private:
  HilRig& rig_;
  std::array<double, 8> previous_ff_Nm_{};
  bool previous_transitioning_ = true;
  bool have_previous_ = false;
};

TEST(ShcHil, ReleasedFromADisplacedPostureTheArmReturnsToNeutralWithinTheLimit) {
  HilOptions o;
  o.start_rad = displaced();
  HilRig rig(o);
  const double start_dev = max_deviation_from_neutral(rig.joint_positions_rad());
  HomingTorqueMonitor monitor(rig);
  double worst_commanded_over = -1e9;
  rig.set_on_tick([&] {
    monitor.on_tick();
    for (int i = 0; i < 8; ++i)
      worst_commanded_over = std::max(
          worst_commanded_over, std::fabs(static_cast<double>(rig.app().last_command().shc.homing_Nm[i])) -
                                    static_cast<double>(rig.limit_Nm(i)));
  });
  rig.run_ticks(4000);
  const double end_dev = max_deviation_from_neutral(rig.joint_positions_rad());
  std::printf("  released %.3f rad from neutral, after 4 s %.4f rad; peak |homing torque| per joint (N.m):",
              start_dev, end_dev);
  for (double w : monitor.worst_Nm) std::printf(" %.3f", w);
  std::printf("  (limit %.3f; %d ticks compared)\n", static_cast<double>(rig.limit_Nm(0)),
              monitor.compared_ticks);
  EXPECT_EQ(rig.app().state(), firmware::AppState::kRunning);
  EXPECT_LT(end_dev, 0.05);
  EXPECT_LT(end_dev, 0.1 * start_dev);
  EXPECT_LE(worst_commanded_over, 1e-6);  // the clamp in the core
  EXPECT_GT(monitor.compared_ticks, 3500);
  EXPECT_LE(monitor.worst_over_limit_Nm, 2 * kLsbTorque_Nm);  // what the servos really applied, to the LSB
}

TEST(ShcHil, WithoutShcTheArmStaysWhereItWasLeft) {
  HilOptions o;
  o.start_rad = displaced();
  o.shc_enabled = false;
  HilRig rig(o);
  const double start_dev = max_deviation_from_neutral(rig.joint_positions_rad());
  rig.run_ticks(2000);
  // Weightless (gravity feed-forward) and held by joint friction: no homing, so no return.
  EXPECT_GT(max_deviation_from_neutral(rig.joint_positions_rad()), 0.7 * start_dev);
}

sim::OperatorConfig operator_config(std::uint64_t seed) {
  sim::OperatorConfig c;
  c.noise_seed = 100 + seed;
  c.disturbance_seed = 200 + seed;
  c.weight_support_fraction = 0.0;  // the core's feed-forward carries the weight
  return c;
}

std::vector<sim::PathWaypoint> task() {
  return {{0.0, {0.0, 0.0, 0.0}},
          {1.5, {0.05, 0.0, 0.0}},
          {3.0, {0.05, 0.0, 0.04}},
          {4.5, {0.05, 0.05, 0.04}},
          {6.0, {0.0, 0.0, 0.0}}};
}

TEST(ShcHil, TheOperatorMeetsAtMostTheLimitPerJoint) {
  HilRig rig;
  rig.attach_operator(operator_config(0),
                      sim::TaskPath::relative_to(rig.plant().end_effector_position_m(), task()));
  HomingTorqueMonitor monitor(rig);
  int saturated_ticks = 0;
  rig.set_on_tick([&] {
    monitor.on_tick();
    saturated_ticks += rig.app().last_command().shc.saturated_mask != 0;
  });
  rig.run_ticks(6000);
  const auto effort = rig.hand()->effort();
  std::printf(
      "  operator: rms spring force %.2f N, rms tracking error %.1f mm; homing saturated in %d of 6000 ticks;"
      " peak |homing torque| (N.m):",
      effort.rms_spring_force_N, 1e3 * effort.rms_tracking_error_m, saturated_ticks);
  for (double w : monitor.worst_Nm) std::printf(" %.3f", w);
  std::printf("\n");
  EXPECT_GT(saturated_ticks, 100);  // the operator did push joints off neutral into the band's limit
  EXPECT_GT(monitor.compared_ticks, 5500);
  EXPECT_LE(monitor.worst_over_limit_Nm, 2 * kLsbTorque_Nm);
  EXPECT_LT(effort.rms_tracking_error_m, 0.02);  // and still moved the hand where they meant to
}

sim::JointTrajectory demonstrate(bool shc, std::uint64_t seed) {
  HilOptions o;
  o.shc_enabled = shc;
  HilRig rig(o);
  rig.attach_operator(operator_config(seed),
                      sim::TaskPath::relative_to(rig.plant().end_effector_position_m(), task()));
  sim::JointTrajectory trajectory(8);
  int tick = 0;
  rig.set_on_tick([&] {
    if (++tick % 10 == 0) {
      const auto q = rig.joint_positions_rad();
      trajectory.append(tick * 1e-3, q);
    }
  });
  rig.run_ticks(6000);
  return trajectory;
}

TEST(ShcHil, NullSpacePostureVarianceIsFarLowerWithShc) {
  constexpr int kRuns = 6;
  std::vector<sim::JointTrajectory> without, with;
  for (int r = 0; r < kRuns; ++r) {
    without.push_back(demonstrate(false, static_cast<std::uint64_t>(r)));
    with.push_back(demonstrate(true, static_cast<std::uint64_t>(r)));
  }
  const auto v_without = sim::across_run_joint_variance(without);
  const auto v_with = sim::across_run_joint_variance(with);
  double sum_without = 0.0, sum_with = 0.0;
  std::printf("  across-run joint variance, %d demonstrations each (rad^2), with / without SHC:\n", kRuns);
  for (std::size_t j = 0; j < 8; ++j) {
    sum_without += v_without.mean_variance_rad2[j];
    sum_with += v_with.mean_variance_rad2[j];
    std::printf("    q%zu  %.2e / %.2e  ratio %.3f\n", j + 1, v_with.mean_variance_rad2[j],
                v_without.mean_variance_rad2[j],
                v_with.mean_variance_rad2[j] / v_without.mean_variance_rad2[j]);
  }
  std::printf("    all  ratio %.3f\n", sum_with / sum_without);
  EXPECT_LT(sum_with, 0.3 * sum_without);
  for (std::size_t j = 0; j < 8; ++j)
    EXPECT_LT(v_with.mean_variance_rad2[j], v_without.mean_variance_rad2[j]) << "q" << j + 1;
}

TEST(ShcHil, ServoNativeFormBehavesLikeTheExplicitForm) {
  HilOptions explicit_form;
  explicit_form.start_rad = displaced();
  explicit_form.gravity_feedforward = false;  // mode 5 has no feed-forward: compare like with like
  HilOptions native = explicit_form;
  native.mode = dxl::xm::OperatingMode::kCurrentBasedPosition;
  native.shc_enabled = false;  // the servos home by themselves; the loop's own SHC term stays off
  // In mode 5 the loop must not write Goal Current (it is the servo's homing limit): read only.
  HilRig a(explicit_form), b(native);
  a.run_ticks(4000);
  for (int k = 0; k < 4000; ++k) {
    b.world().advance_by(1'000'000);
    firmware::JointReadings readings;
    b.joint_bus().read_joints(readings);
  }
  const auto qa = a.joint_positions_rad(), qb = b.joint_positions_rad();
  double worst = 0.0;
  std::printf("  after 4 s, explicit vs servo-native (rad):");
  for (std::size_t i = 0; i < 8; ++i) {
    std::printf(" %+.3f/%+.3f", qa[i] - kWorkPosture_rad[i], qb[i] - kWorkPosture_rad[i]);
    worst = std::max(worst, std::fabs(qa[i] - qb[i]));
  }
  std::printf("\n  largest difference %.4f rad (tolerance 0.1)\n", worst);
  // Both hold the arm near neutral against gravity only as far as L allows; the forms agree within 0.1 rad.
  EXPECT_LT(worst, 0.1);
  for (std::size_t i = 0; i < 8; ++i) {
    const double limit_lsb = static_cast<double>(b.core_config().shc.joints[i].limit_Nm) / kLsbTorque_Nm;
    EXPECT_LE(std::abs(b.servo(i).present_current_lsb()), limit_lsb + 1.0) << "servo " << i + 1;
  }
}

// --- Issue 9: the ways back to a non-zero output, and the limit L from the host link, on the real parts:
// LeaderApp over the Dynamixel codec on the simulated servos, its HostLink on the in-memory CAN bus, the host
// side played by the test with the protocol code the bridge uses.

using Link =
    firmware::HostLink<sim::CanBusPort, std::remove_reference_t<decltype(std::declval<HilRig&>().app())>>;

// Each tick, what every joint's servo holds in its Goal Current register: the bytes the loop's Sync Write
// put on the simulated bus, as the servo decoded them.
struct ShcLinkRig {
  HilRig session;
  sim::CanBus bus;
  sim::CanBusPort& leader_port = bus.add_port();
  sim::CanBusPort& host_port = bus.add_port(4096);
  Link link{leader_port, session.app(), firmware::HostLinkConfig{link::Arm::kLeft}};
  std::vector<std::array<std::int32_t, 8>> goal_currents_lsb;  // per tick, per joint
  std::vector<bool> transitioning;                             // per tick, the core's ramp flag

  explicit ShcLinkRig(const HilOptions& o = {}) : session(o) {
    session.set_on_tick([this] {
      link.after_tick(session.world().now_ns());
      hal::ReceivedCanFrame rx;
      while (host_port.receive(rx)) {
      }
      std::array<std::int32_t, 8> g{};
      for (std::size_t i = 0; i < 8; ++i) g[i] = session.servo(i).register_signed(dxl::xm::kGoalCurrent);
      goal_currents_lsb.push_back(g);
      transitioning.push_back(session.app().last_command().shc.transitioning);
    });
  }
  template <typename Message>
  void send(const Message& m) {
    hal::CanFrame f;
    ASSERT_EQ(link::encode(link::Arm::kLeft, m, f), link::LinkStatus::kOk);
    ASSERT_TRUE(host_port.send(f));
  }
  void send_estop(bool latch) {
    hal::CanFrame f;
    link::encode(link::Estop{latch, 1}, f);
    ASSERT_TRUE(host_port.send(f));
  }
  // L_i in Goal Current LSB (the servo's current units): the size of the largest step the rule allows.
  double limit_lsb(int joint) const { return static_cast<double>(session.limit_Nm(joint)) / kLsbTorque_Nm; }
};

// The rule (docs/shc.md, "Switching without a jolt"): no transition steps a joint's command, the whole of it
// (beta*u + gamma*tau_g(q), the gravity feed-forward included), by more than L_i in one tick. On the bus, in
// Goal Current units: |I_i[k] - I_i[k-1]| <= L_i / (Kt * 2.69 mA) + 1 LSB, the 1 LSB being the rounding of
// the two commands to whole LSB (each within 0.5). What else changes the command from one tick to the next
// (the arm's own motion through u and tau_g(q)) stays far below an LSB a tick here: the arm is at rest or
// creeping when the ramps run. Returns the worst step over the ticks [from, to), per joint, in LSB.
std::array<double, 8> worst_steps_lsb(const ShcLinkRig& rig, std::size_t from, std::size_t to) {
  std::array<double, 8> worst{};
  for (std::size_t k = std::max<std::size_t>(from, 1); k < to && k < rig.goal_currents_lsb.size(); ++k)
    for (std::size_t i = 0; i < 8; ++i)
      worst[i] = std::max(worst[i], std::fabs(static_cast<double>(rig.goal_currents_lsb[k][i] -
                                                                  rig.goal_currents_lsb[k - 1][i])));
  return worst;
}

void expect_steps_within_the_limit(const ShcLinkRig& rig, std::size_t from, std::size_t to,
                                   const char* what) {
  const auto worst = worst_steps_lsb(rig, from, to);
  std::printf("  %s: worst Goal Current step per joint (LSB, limit L + 1 = %.1f):", what,
              rig.limit_lsb(0) + 1);
  for (double w : worst) std::printf(" %.0f", w);
  std::printf("\n");
  for (int i = 0; i < 8; ++i)
    EXPECT_LE(worst[static_cast<std::size_t>(i)], rig.limit_lsb(i) + 1.0) << what << ", joint " << i + 1;
}

// The feed-forward carries the arm's weight: at the working posture, tau_g on the shoulder and elbow is
// several times L, so an output that came back in one tick would step by more than L there.
TEST(ShcHil, EstopReleaseRampsTheGoalCurrentsOnTheBus) {
  ShcLinkRig rig;
  rig.session.run_ticks(1000);  // SHC and the feed-forward ramped in and settled
  ASSERT_EQ(rig.session.app().state(), firmware::AppState::kRunning);
  rig.send_estop(true);
  rig.session.run_ticks(300);  // limp: the arm sinks and comes to rest against friction and its stops
  ASSERT_TRUE(rig.session.app().estop_latched());
  for (std::size_t i = 0; i < 8; ++i) ASSERT_EQ(rig.goal_currents_lsb.back()[i], 0) << "joint " << i + 1;
  const std::size_t released_at = rig.goal_currents_lsb.size();
  rig.send_estop(false);
  rig.session.run_ticks(1000);
  ASSERT_FALSE(rig.session.app().estop_latched());
  expect_steps_within_the_limit(rig, released_at - 1, rig.goal_currents_lsb.size(), "e-stop release");
  // It did come back (the test is not passing on zeros): a ramp ran, and the feed-forward and homing carry
  // the arm again with currents well beyond one step's worth on the shoulder.
  // The release frame is applied after tick released_at (the host link runs after the control tick); the
  // next tick is the first with output again, and a ramp.
  EXPECT_TRUE(rig.transitioning[released_at + 1]);
  EXPECT_FALSE(rig.transitioning.back());
  int largest = 0;
  for (std::size_t i = 0; i < 8; ++i) largest = std::max(largest, std::abs(rig.goal_currents_lsb.back()[i]));
  EXPECT_GT(largest, rig.limit_lsb(0) + 1.0);
}

// Fault-stop recovery, as on the STM32 board when its servos come back after a dead bus: every servo off the
// bus, LeaderApp latches its no-servos fault stop (Goal Current 0, a read retried every 100 ms); the servos
// return, the retry is answered, and the board configures the loop again on what it ran
// (LeaderApp::configure_again). From the zero output on, the way back ramps. And the host's last ShcCommand
// stands: SHC switched off by the host stays off through the same recovery.
void lose_and_regain_the_servos(ShcLinkRig& rig) {
  sim::FaultConfig gone;
  gone.vanished = true;
  for (std::size_t i = 0; i < HilRig::kServos; ++i) rig.session.bus().set_faults(i, gone);
  rig.session.run_ticks(300);
  ASSERT_TRUE(rig.session.app().no_servos());
  ASSERT_EQ(rig.session.app().state(), firmware::AppState::kFaultStop);
  for (std::size_t i = 0; i < HilRig::kServos; ++i) rig.session.bus().set_faults(i, sim::FaultConfig{});
  for (int t = 0; t < 200 && !rig.session.app().servos_answered_again(); ++t) rig.session.run_ticks(1);
  ASSERT_TRUE(rig.session.app().servos_answered_again());
  rig.session.run_ticks(1);  // one more Sync Write of zeros, now heard by every servo
  for (std::size_t i = 0; i < 8; ++i) ASSERT_EQ(rig.goal_currents_lsb.back()[i], 0) << "joint " << i + 1;
  ASSERT_EQ(rig.session.app().configure_again(), core::Status::kOk);
}

TEST(ShcHil, FaultStopRecoveryRampsTheGoalCurrentsOnTheBusAndKeepsTheHostsShcCommand) {
  ShcLinkRig rig;
  rig.session.run_ticks(1000);
  ASSERT_NO_FATAL_FAILURE(lose_and_regain_the_servos(rig));
  const std::size_t from_zero = rig.goal_currents_lsb.size() - 1;
  rig.session.run_ticks(1000);
  EXPECT_EQ(rig.session.app().state(), firmware::AppState::kRunning);
  EXPECT_TRUE(rig.session.app().leader_core().shc().enabled());
  expect_steps_within_the_limit(rig, from_zero, rig.goal_currents_lsb.size(), "fault-stop recovery");
  EXPECT_TRUE(rig.transitioning[from_zero + 1]);
  EXPECT_FALSE(rig.transitioning.back());
  int largest = 0;
  for (std::size_t i = 0; i < 8; ++i) largest = std::max(largest, std::abs(rig.goal_currents_lsb.back()[i]));
  EXPECT_GT(largest, rig.limit_lsb(0) + 1.0);

  // The host turns SHC off, one joint's homing and the feed-forward with it; the servos go and come back.
  rig.send(link::ShcCommand{false, 0, static_cast<std::uint16_t>(0xFFFF & ~(1u << 2))});
  rig.session.run_ticks(500);
  ASSERT_FALSE(rig.session.app().last_command().shc.transitioning);
  ASSERT_NO_FATAL_FAILURE(lose_and_regain_the_servos(rig));
  const std::size_t again_at = rig.goal_currents_lsb.size();
  rig.session.run_ticks(500);
  EXPECT_EQ(rig.session.app().state(), firmware::AppState::kRunning);
  const auto& shc = rig.session.app().leader_core().shc();
  EXPECT_FALSE(shc.enabled());
  EXPECT_FALSE(shc.gravity_feedforward());
  EXPECT_FALSE(shc.config().joints[2].enabled);
  EXPECT_TRUE(shc.config().joints[3].enabled);
  for (std::size_t k = again_at; k < rig.goal_currents_lsb.size(); ++k)
    for (std::size_t i = 0; i < 8; ++i) ASSERT_EQ(rig.goal_currents_lsb[k][i], 0) << "tick " << k;
}

// Item 8: L from the host link passes the blob's rule (shc_limit_allowed: at most the servo's stall torque),
// not only L > 0. The CAN field carries up to 6.5535 N.m.
TEST(ShcHil, ALimitsUpdateAboveTheServosStallTorqueIsRefusedAndTheLimitKept) {
  ShcLinkRig rig;
  rig.session.run_ticks(300);
  rig.send(link::ShcCommand{false, 0xFF, 0xFFFF});  // limit updates apply only with SHC off and settled
  rig.session.run_ticks(300);
  ASSERT_FALSE(rig.session.app().last_command().shc.transitioning);
  const auto& core = rig.session.app().leader_core();
  const float before_Nm = core.config().shc.joints[4].limit_Nm;
  link::LimitsUpdate u;
  for (std::size_t j = 0; j < 8; ++j) u.limit_Nm[j] = core.config().shc.joints[j].limit_Nm;
  u.limit_Nm[4] = 5.0f;  // XM430-W350: stall torque 4.1 N.m
  rig.send(u);
  rig.session.run_ticks(2);
  EXPECT_EQ(rig.link.statistics().commands_refused, 1u);
  EXPECT_EQ(core.config().shc.joints[4].limit_Nm, before_Nm);
  EXPECT_FLOAT_EQ(rig.session.app().leader_core().shc().upper_limit_Nm(4), before_Nm);
  // At the cap itself the update is taken: the rule is the cap, not a refusal of every change.
  u.limit_Nm[4] = 4.1f;
  rig.send(u);
  rig.session.run_ticks(2);
  EXPECT_EQ(rig.link.statistics().commands_refused, 1u);
  EXPECT_NEAR(core.config().shc.joints[4].limit_Nm, 4.1f, 1e-4f);
  EXPECT_FALSE(core::shc_limit_allowed(core::kXm430W350, 5.0f));
  EXPECT_TRUE(core::shc_limit_allowed(core::kXm430W350, u.limit_Nm[4]));
}

}  // namespace
}  // namespace airec::test
