#include "bridge/leader_validator.hpp"

#include <gtest/gtest.h>

#include <cmath>

namespace airec::host::bridge {
namespace {

LeaderValidatorConfig config() {
  LeaderValidatorConfig c;
  c.joint_count = 8;
  c.lower_rad.fill(-2.0);
  c.upper_rad.fill(2.0);
  c.has_trigger = false;  // the trigger slot is NaN in these states
  return c;
}

link::LeaderState state(std::uint16_t seq) {
  link::LeaderState s;
  s.sequence = seq;
  s.app_state = link::LeaderAppState::kRunning;
  s.position_rad.fill(0.1f);
  s.position_rad[8] = std::nanf("");  // the trigger is not a joint here
  return s;
}

TEST(LeaderValidator, AcceptsAndCountsGapsAcrossTheWrap) {
  LeaderValidator v(config());
  EXPECT_EQ(v.check(state(65530)), LeaderVerdict::kAccepted);
  EXPECT_EQ(v.check(state(65533)), LeaderVerdict::kAccepted);  // 2 missed
  EXPECT_EQ(v.check(state(2)), LeaderVerdict::kAccepted);      // wrapped: 65534, 65535, 0, 1 missed
  EXPECT_EQ(v.counters().missed_frames, 6u);
  EXPECT_EQ(v.check(state(2)), LeaderVerdict::kDuplicateOrOld);
  EXPECT_EQ(v.check(state(65535)), LeaderVerdict::kDuplicateOrOld);  // older, reordered
  EXPECT_EQ(v.counters().duplicates_or_old, 2u);
}

TEST(LeaderValidator, RefusesWhatMustNotDriveTheFollower) {
  LeaderValidator v(config());
  auto s = state(1);
  s.position_rad[3] = std::nanf("");
  EXPECT_EQ(v.check(s), LeaderVerdict::kJointMissing);
  s = state(2);
  s.position_rad[7] = 2.5f;
  EXPECT_EQ(v.check(s), LeaderVerdict::kOutOfRange);
  s = state(3);
  s.app_state = link::LeaderAppState::kWaitingForReadings;
  EXPECT_EQ(v.check(s), LeaderVerdict::kLeaderNotRunning);
  s = state(4);
  s.fault_flags = link::kFaultEstopLatched;
  EXPECT_EQ(v.check(s), LeaderVerdict::kLeaderFault);
  EXPECT_EQ(v.counters().refused, 4u);
  EXPECT_EQ(v.check(state(5)), LeaderVerdict::kAccepted);
}

TEST(LeaderValidator, ChecksTheTriggerWhenTheLeaderHasOne) {
  LeaderValidatorConfig c = config();
  c.has_trigger = true;
  c.lower_rad[8] = -0.05;  // the shipped trigger's range (config/bridge.toml)
  c.upper_rad[8] = 0.65;
  LeaderValidator v(c);
  auto s = state(1);
  s.position_rad[8] = 3.0f;  // issue 9: 3.0 rad was accepted against [-0.05, 0.65]
  EXPECT_EQ(v.check(s), LeaderVerdict::kOutOfRange);
  s = state(2);
  s.position_rad[8] = std::nanf("");  // a leader configured with a trigger that sends none
  EXPECT_EQ(v.check(s), LeaderVerdict::kJointMissing);
  s = state(3);
  s.position_rad[8] = 0.3f;
  EXPECT_EQ(v.check(s), LeaderVerdict::kAccepted);
  // Without a trigger the slot is not looked at (D4: the leader sends NaN there).
  c.has_trigger = false;
  LeaderValidator without(c);
  EXPECT_EQ(without.check(state(1)), LeaderVerdict::kAccepted);
}

// Issue 9: a 40 s leader e-stop is 40,000 refused frames; they must advance the sequence, or the next
// 25,536 healthy frames (until the count came round) were refused as old.
TEST(LeaderValidator, ALongEstopDoesNotLockOutTheFramesAfterIt) {
  LeaderValidator v(config());
  std::uint16_t seq = 100;
  for (int i = 0; i < 100; ++i) ASSERT_EQ(v.check(state(++seq)), LeaderVerdict::kAccepted);
  for (int i = 0; i < 40'000; ++i) {
    auto s = state(++seq);
    s.fault_flags = link::kFaultEstopLatched;
    ASSERT_EQ(v.check(s), LeaderVerdict::kLeaderFault) << i;
  }
  for (int i = 0; i < 1000; ++i) ASSERT_EQ(v.check(state(++seq)), LeaderVerdict::kAccepted) << "frame " << i;
  EXPECT_EQ(v.counters().duplicates_or_old, 0u);
  EXPECT_EQ(v.counters().missed_frames, 0u);
}

// A leader that reboots restarts its count: after kResyncRun consecutive frames the new count is taken, a
// single reordered or duplicated frame never is.
TEST(LeaderValidator, ResynchronisesOnARunOfConsecutiveFramesAfterALeaderReboot) {
  LeaderValidator v(config());
  for (std::uint16_t seq = 30'000; seq < 30'100; ++seq)
    ASSERT_EQ(v.check(state(seq)), LeaderVerdict::kAccepted);
  EXPECT_EQ(v.check(state(29'990)), LeaderVerdict::kDuplicateOrOld);  // reordered: refused
  EXPECT_EQ(v.check(state(30'099)), LeaderVerdict::kDuplicateOrOld);  // duplicate: refused
  EXPECT_EQ(v.check(state(30'100)), LeaderVerdict::kAccepted);
  // The reboot: the count starts again at 0.
  for (int i = 0; i < LeaderValidator::kResyncRun - 1; ++i)
    EXPECT_EQ(v.check(state(static_cast<std::uint16_t>(i))), LeaderVerdict::kDuplicateOrOld) << i;
  EXPECT_EQ(v.check(state(LeaderValidator::kResyncRun - 1)), LeaderVerdict::kAccepted);
  for (int i = LeaderValidator::kResyncRun; i < 1000; ++i)
    ASSERT_EQ(v.check(state(static_cast<std::uint16_t>(i))), LeaderVerdict::kAccepted) << i;
  EXPECT_EQ(v.counters().resyncs, 1u);
  // Duplicates in a row are not a run: never resynchronised on.
  for (int i = 0; i < 50; ++i) EXPECT_EQ(v.check(state(999)), LeaderVerdict::kDuplicateOrOld);
  EXPECT_EQ(v.counters().resyncs, 1u);
}

}  // namespace
}  // namespace airec::host::bridge
