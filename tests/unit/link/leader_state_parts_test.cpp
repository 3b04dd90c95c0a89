// The LeaderState frame written in parts (link/leader_state_parts.hpp, the leader's host link every tick)
// against what it replaced there: each joint's reading clamped as HostLink::clamp_nan did
// (|v| < bound ? v : NaN) into a LeaderState, then link::encode(). Header, format and all 64 data bytes.
#include "airec/link/leader_state_parts.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <random>
#include <vector>

#include "airec/link/leader_link.hpp"

namespace airec::link {
namespace {

namespace parts = leader_state_parts;

float clamp_nan(float v, float bound) {
  return std::fabs(v) < bound ? v : std::nanf("");
}

struct Readings {
  int joints = 8;
  std::array<float, kLinkJoints> position_rad{};
  std::array<float, kLinkJoints> velocity_rad_s{};
  std::array<std::int16_t, kLinkJoints> current_lsb{};
  bool trigger = true;  // slot 8: passed as it is (put), or not available
};

LeaderState header(std::mt19937& rng) {
  LeaderState s;
  s.sequence = static_cast<std::uint16_t>(rng());
  s.leader_time_us = static_cast<std::uint32_t>(rng());
  s.shc_enabled = (rng() & 1u) != 0;
  s.shc_transitioning = (rng() & 2u) != 0;
  s.gravity_feedforward = (rng() & 4u) != 0;
  s.servo_native = (rng() & 8u) != 0;
  s.app_state = static_cast<LeaderAppState>(rng() % 5u);
  s.fault_flags = static_cast<std::uint16_t>(rng());
  return s;
}

// The old path: the slots filled as HostLink::publish filled them, then encode().
LinkStatus encode_old(Arm arm, LeaderState s, const Readings& r, hal::CanFrame& f) {
  for (int j = 0; j < kLinkJoints - 1; ++j) {
    const auto k = static_cast<std::size_t>(j);
    const bool joint = j < r.joints;
    s.position_rad[k] = joint ? clamp_nan(r.position_rad[k], kLeaderSentMaxPosition_rad) : std::nanf("");
    s.velocity_rad_s[k] =
        joint ? clamp_nan(r.velocity_rad_s[k], kLeaderSentMaxVelocity_rad_s) : std::nanf("");
    s.current_lsb[k] = joint ? r.current_lsb[k] : kNotAvailable;
  }
  constexpr std::size_t kT = kLinkJoints - 1;
  s.position_rad[kT] = r.trigger ? r.position_rad[kT] : std::nanf("");
  s.velocity_rad_s[kT] = r.trigger ? r.velocity_rad_s[kT] : std::nanf("");
  s.current_lsb[kT] = r.trigger ? r.current_lsb[kT] : kNotAvailable;
  return encode(arm, s, f);
}

// The new path, as HostLink::publish now writes the frame.
bool encode_new(Arm arm, const LeaderState& s, const Readings& r, hal::CanFrame& f) {
  parts::encode_header(arm, s, f);
  for (int j = 0; j < kLinkJoints - 1; ++j) {
    const auto k = static_cast<std::size_t>(j);
    if (j < r.joints)
      parts::put_bounded(f, j, r.position_rad[k], r.velocity_rad_s[k], r.current_lsb[k]);
    else
      parts::put_unavailable(f, j);
  }
  constexpr int kT = kLinkJoints - 1;
  if (!r.trigger) {
    parts::put_unavailable(f, kT);
    return true;
  }
  return parts::put(f, kT, r.position_rad[kT], r.velocity_rad_s[kT], r.current_lsb[kT]);
}

// Compares both on a frame full of other bytes for the new path (it must write every byte).
::testing::AssertionResult same_frame(Arm arm, const LeaderState& s, const Readings& r) {
  hal::CanFrame want, got;
  got.id = 0x7FF;
  got.extended = true;
  got.fd = false;
  got.bit_rate_switch = false;
  got.length_bytes = 3;
  got.data.fill(0xA5);
  const LinkStatus st = encode_old(arm, s, r, want);
  const bool ok = encode_new(arm, s, r, got);
  if (ok != (st == LinkStatus::kOk))
    return ::testing::AssertionFailure() << "status " << ok << " vs " << to_string(st);
  if (!ok) return ::testing::AssertionSuccess();  // refused by both; the frame is not sent
  if (got.id != want.id || got.extended != want.extended || got.fd != want.fd ||
      got.bit_rate_switch != want.bit_rate_switch || got.length_bytes != want.length_bytes)
    return ::testing::AssertionFailure() << "header differs";
  for (std::size_t i = 0; i < want.data.size(); ++i)
    if (got.data[i] != want.data[i])
      return ::testing::AssertionFailure()
             << "byte " << i << ": " << int{got.data[i]} << " vs " << int{want.data[i]};
  return ::testing::AssertionSuccess();
}

// The values where the old path changes its mind: the host link's bounds, the wire's range, the roundings,
// zeros, non-finite values.
std::vector<float> edges(float bound, float per_lsb) {
  const float inf = std::numeric_limits<float>::infinity();
  const float range = 32767.5f * per_lsb;
  std::vector<float> v = {0.0f,
                          -0.0f,
                          std::nanf(""),
                          -std::nanf(""),
                          inf,
                          -inf,
                          1e30f,
                          -1e30f,
                          std::numeric_limits<float>::denorm_min(),
                          0.5f * per_lsb,
                          -0.5f * per_lsb};
  for (const float x : {bound, range, 32767.0f * per_lsb, 32768.0f * per_lsb})
    for (const float s : {x, -x}) {
      v.push_back(s);
      v.push_back(std::nextafter(s, 1e9f));
      v.push_back(std::nextafter(s, -1e9f));
    }
  return v;
}

TEST(LeaderStateParts, EveryHalfLsbAndNeighbourEqualsClampThenEncode) {
  std::mt19937 rng(1);
  const LeaderState s = header(rng);
  Readings r;
  for (int j = 0; j < kLinkJoints; ++j) {
    const auto k = static_cast<std::size_t>(j);
    r.position_rad[k] = 0.1f * static_cast<float>(j) - 0.4f;
    r.velocity_rad_s[k] = 0.3f - 0.05f * static_cast<float>(j);
    r.current_lsb[k] = static_cast<std::int16_t>(7 * j - 20);
  }
  int checked = 0;
  // Every LSB from one bound to the other and beyond, its half and their float neighbours: joint 3's
  // position, joint 6's velocity, and the trigger's (through put(), which refuses beyond the wire's range).
  for (int k = -32770; k <= 32770; ++k) {
    for (const float per_lsb : {kPositionPerLsb_rad, kVelocityPerLsb_rad_s}) {
      const float half = (static_cast<float>(k) + 0.5f) * per_lsb;
      const float on = static_cast<float>(k) * per_lsb;
      for (const float v : {half, std::nextafter(half, 1e9f), std::nextafter(half, -1e9f), on,
                            std::nextafter(on, 1e9f), std::nextafter(on, -1e9f)}) {
        Readings t = r;
        if (per_lsb == kPositionPerLsb_rad) {
          t.position_rad[3] = v;
          t.position_rad[8] = v;
        } else {
          t.velocity_rad_s[6] = v;
          t.velocity_rad_s[8] = v;
        }
        ASSERT_TRUE(same_frame(Arm::kLeft, s, t)) << per_lsb << " " << v;
        ++checked;
      }
    }
  }
  EXPECT_GT(checked, 780'000);
}

TEST(LeaderStateParts, RandomReadingsJointCountsAndTriggerEqualClampThenEncode) {
  std::mt19937 rng(2);
  const std::vector<float> p_edges = edges(kLeaderSentMaxPosition_rad, kPositionPerLsb_rad);
  const std::vector<float> v_edges = edges(kLeaderSentMaxVelocity_rad_s, kVelocityPerLsb_rad_s);
  std::uniform_real_distribution<float> p_dist(-3.4f, 3.4f), v_dist(-34.0f, 34.0f);
  const auto pick = [&](const std::vector<float>& e, std::uniform_real_distribution<float>& d) {
    return rng() % 4 == 0 ? e[rng() % e.size()] : d(rng);
  };
  int refused = 0;
  for (int i = 0; i < 200'000; ++i) {
    const LeaderState s = header(rng);
    Readings r;
    r.joints = static_cast<int>(rng() % (kLinkJoints));  // 0..8 joints
    r.trigger = rng() % 5 != 0;
    for (std::size_t k = 0; k < kLinkJoints; ++k) {
      r.position_rad[k] = pick(p_edges, p_dist);
      r.velocity_rad_s[k] = pick(v_edges, v_dist);
      r.current_lsb[k] = static_cast<std::int16_t>(rng());
    }
    const Arm arm = rng() % 2 == 0 ? Arm::kLeft : Arm::kRight;
    hal::CanFrame f;
    if (encode_old(arm, s, r, f) != LinkStatus::kOk) ++refused;
    ASSERT_TRUE(same_frame(arm, s, r)) << "case " << i;
  }
  // Both kinds ran: frames sent, and trigger readings beyond the wire's range refused by both paths.
  EXPECT_GT(refused, 1'000);
  EXPECT_LT(refused, 100'000);
}

}  // namespace
}  // namespace airec::link
