// Frames for the pipeline's tests: a leader state, a follower state (its sequence advancing per arm, as a
// real follower's does), a BridgeControl and an Estop, each encoded by the real link encoders.
#pragma once

#include <gtest/gtest.h>

#include <array>
#include <cstdint>

#include "airec/hal/can_frame.hpp"
#include "airec/link/follower_link.hpp"
#include "airec/link/leader_link.hpp"

namespace airec::host::bridge::testing {

inline hal::CanFrame leader_frame(link::Arm arm, std::uint16_t seq, double q, std::uint32_t leader_us = 0,
                                  std::uint16_t fault_flags = 0) {
  link::LeaderState s;
  s.sequence = seq;
  s.leader_time_us = leader_us;
  s.app_state = link::LeaderAppState::kRunning;
  s.fault_flags = fault_flags;
  s.position_rad.fill(static_cast<float>(q));
  s.position_rad[8] = 0.5f;  // gripper trigger half way
  hal::CanFrame f;
  EXPECT_EQ(link::encode(arm, s, f), link::LinkStatus::kOk);
  return f;
}

// Each follower state is newer than the last of its arm: the pipeline ignores one whose sequence does not
// advance.
inline std::array<std::uint16_t, 2> g_follower_sequence{};

inline hal::CanFrame follower_frame(link::Arm arm, double q, bool torque_on = true, bool fault = false) {
  link::FollowerState s;
  s.sequence = ++g_follower_sequence[static_cast<std::size_t>(arm)];
  s.channel_count = 9;
  s.torque_on = torque_on;
  s.fault = fault;
  s.position_rad.fill(q);
  s.position_rad[8] = 0.4;  // the gripper where a half-way trigger maps it
  hal::CanFrame f;
  EXPECT_EQ(link::encode(arm, s, f), link::LinkStatus::kOk);
  return f;
}

inline hal::CanFrame control_frame(link::BridgeControlCommand c, std::uint8_t mask = 0b11) {
  hal::CanFrame f;
  EXPECT_EQ(link::encode(link::BridgeControl{c, mask}, f), link::LinkStatus::kOk);
  return f;
}

inline hal::CanFrame estop_frame(bool latch) {
  hal::CanFrame f;
  EXPECT_EQ(link::encode(link::Estop{latch, 1}, f), link::LinkStatus::kOk);
  return f;
}

}  // namespace airec::host::bridge::testing
