// The LeaderState frame written in parts, for the leader's encode every tick (firmware/app/host_link.hpp):
// the header from a LeaderState, then each of the nine slots straight from the leader's readings, without
// the LeaderState's arrays in between. Before (2026-12-21), the host link clamped 18 readings into those
// arrays and encode() then read, tested and scaled them again: ~190 instructions a tick more on the M4.
// Together the parts write the bytes encode(arm, s, f) writes for the LeaderState holding the same values,
// header and all 64 data bytes (tests/unit/link/leader_link_test.cpp, LeaderStateParts.*).
#pragma once

#include <cmath>
#include <cstdint>

#include "airec/core/actuator.hpp"
#include "airec/hal/can_frame.hpp"
#include "airec/link/leader_link.hpp"
#include "airec/link/wire_fields.hpp"

namespace airec::link::leader_state_parts {

// The slots' byte offsets in the frame (leader_link.cpp's layout: positions, velocities, currents).
inline constexpr int kPositionsAt = 10;
inline constexpr int kVelocitiesAt = 28;
inline constexpr int kCurrentsAt = 46;

// Id, format, length and bytes 0-9 (version, flags, sequence, leader time, fault flags) from `state`; its
// slots are not read. Once all nine slots are put too, every byte of the frame has been written.
void encode_header(Arm arm, const LeaderState& state, hal::CanFrame& frame);

// Slot j as encode() writes it for these values: false where encode() would refuse the state
// (LinkStatus::kOutOfRange), with the slot then not fully written. NaN is "not available".
bool put(hal::CanFrame& frame, int j, float position_rad, float velocity_rad_s, std::int16_t current_lsb);

// Slot j with nothing available: what encode() writes for NaN, NaN, kNotAvailable.
inline void put_unavailable(hal::CanFrame& frame, int j) {
  constexpr auto kNa = static_cast<std::uint16_t>(kNotAvailable);
  wire::put_u16(frame, kPositionsAt + 2 * j, kNa);
  wire::put_u16(frame, kVelocitiesAt + 2 * j, kNa);
  wire::put_u16(frame, kCurrentsAt + 2 * j, kNa);
}

namespace detail {
// round(value / per_lsb) if |value| < bound, else kNotAvailable: what encode() writes for the value the host
// link sends, `|value| < bound ? value : NaN` (NaN and +-inf fail the test), with bound within the wire's
// range (the division and the rounding are encode()'s, leader_link.cpp's scale()).
inline std::uint16_t bounded_lsb(float value, float per_lsb, float bound) {
  if (!(std::fabs(value) < bound)) return static_cast<std::uint16_t>(kNotAvailable);
  return static_cast<std::uint16_t>(
      static_cast<std::int16_t>(core::detail::round_half_away_from_zero_to_int_below_2p23(value / per_lsb)));
}
}  // namespace detail

// Slot j from a joint's reading as the host link bounds it: a position (velocity) of magnitude
// kLeaderSentMaxPosition_rad (kLeaderSentMaxVelocity_rad_s) or more, NaN or infinite is "not available".
// Those bounds lie inside the wire's range, so a bounded value always fits.
inline void put_bounded(hal::CanFrame& frame, int j, float position_rad, float velocity_rad_s,
                        std::int16_t current_lsb) {
  static_assert(kLeaderSentMaxPosition_rad / kPositionPerLsb_rad < static_cast<float>(kI16MaxLsb) &&
                    kLeaderSentMaxVelocity_rad_s / kVelocityPerLsb_rad_s < static_cast<float>(kI16MaxLsb),
                "a bounded reading always fits the wire, so bounded_lsb needs no range test");
  wire::put_u16(frame, kPositionsAt + 2 * j,
                detail::bounded_lsb(position_rad, kPositionPerLsb_rad, kLeaderSentMaxPosition_rad));
  wire::put_u16(frame, kVelocitiesAt + 2 * j,
                detail::bounded_lsb(velocity_rad_s, kVelocityPerLsb_rad_s, kLeaderSentMaxVelocity_rad_s));
  wire::put_u16(frame, kCurrentsAt + 2 * j, static_cast<std::uint16_t>(current_lsb));
}

}  // namespace airec::link::leader_state_parts
