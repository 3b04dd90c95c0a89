// The Dynamixel fuzz targets' (dxl_receiver_fuzz, dxl_status_fuzz) shared invariant: a packet the decoder
// accepted re-encodes and decodes back to the same content. Re-stuffing a sender's unstuffed FF FF FD can
// only make the packet longer than the maximum, nothing else, so kPacketTooLong is the one refusal allowed.
#pragma once

#include <array>
#include <span>

#include "airec/dxl/packet.hpp"
#include "fuzz_harness.hpp"

namespace airec::fuzz {

inline void check_status_reencodes(const dxl::StatusPacket& status) {
  using namespace airec::dxl;
  std::array<std::uint8_t, kMaxPacketBytes> again{};
  const EncodeResult encoded = encode_status(status.id, status.error, status.params, again);
  FUZZ_CHECK(encoded.ok() || encoded.result == Result::kPacketTooLong);
  if (!encoded.ok()) return;
  std::array<std::uint8_t, kMaxPacketBytes> params_again{};
  StatusPacket status_again;
  FUZZ_CHECK(decode_status(std::span(again).first(encoded.size_bytes), params_again, status_again) ==
             Result::kOk);
  FUZZ_CHECK(status_again.id == status.id && status_again.error == status.error);
  FUZZ_CHECK(same_bytes(status_again.params, status.params));
}

inline void check_instruction_reencodes(const dxl::InstructionPacket& instruction) {
  using namespace airec::dxl;
  std::array<std::uint8_t, kMaxPacketBytes> again{};
  const EncodeResult encoded =
      encode_instruction(instruction.id, instruction.instruction, instruction.params, again);
  FUZZ_CHECK(encoded.ok() || encoded.result == Result::kPacketTooLong);
  if (!encoded.ok()) return;
  std::array<std::uint8_t, kMaxPacketBytes> params_again{};
  InstructionPacket instruction_again;
  FUZZ_CHECK(decode_instruction(std::span(again).first(encoded.size_bytes), params_again,
                                instruction_again) == Result::kOk);
  FUZZ_CHECK(instruction_again.id == instruction.id &&
             instruction_again.instruction == instruction.instruction);
  FUZZ_CHECK(same_bytes(instruction_again.params, instruction.params));
}

}  // namespace airec::fuzz
