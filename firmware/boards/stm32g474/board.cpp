#include "board.hpp"

namespace airec::board::stm32g474 {
namespace {

constinit Board g_board;

// Survives a reset: GCC's noinit attribute puts it in .noinit, which startup neither loads nor zeroes (the
// linker script's NOLOAD section). Plain words, no initialiser (noinit allows none); valid only with the
// magic.
constexpr std::uint32_t kFaultRecordMagic = 0xFA17'2EC0u;
struct StoredFaultRecord {
  std::uint32_t magic;
  std::uint32_t kind;
  std::uint32_t exception_number;
  std::uint32_t pc;
  std::uint32_t lr;
  std::uint32_t cfsr;
  std::uint32_t hfsr;
  std::uint32_t bfar;
};
__attribute__((noinit)) StoredFaultRecord g_stored_fault;

}  // namespace

Board& board() {
  return g_board;
}

BoardStatus board_init() {
  BoardStatus s;
  s.reset_cause = read_and_clear_reset_cause();
  s.clocks = start_clock_tree();
  if (!s.clocks.ok) return s;
  enable_peripheral_clocks();
  for (const AlternateFunctionPin& pin : {kDynamixelDataPin, kHostCanRxPin, kHostCanTxPin})
    configure_alternate_function(pin);
  s.pins_ok = alternate_function_matches(kDynamixelDataPin) && alternate_function_matches(kHostCanRxPin) &&
              alternate_function_matches(kHostCanTxPin);
  s.systick_ok = g_board.clock.start();
  s.dynamixel_ok = g_board.dynamixel.init();
  s.host_can_ok = g_board.host_can.init();
  return s;
}

FaultRecord take_fault_record() {
  FaultRecord r;
  const StoredFaultRecord& s = g_stored_fault;
  if (s.magic == kFaultRecordMagic && s.kind <= static_cast<std::uint32_t>(FaultKind::kUnexpectedException)) {
    r = {static_cast<FaultKind>(s.kind), s.exception_number, s.pc, s.lr, s.cfsr, s.hfsr, s.bfar};
  }
  g_stored_fault.magic = 0;
  return r;
}

// ISR context. The exception frame's words 5 and 6 are the interrupted code's LR and PC (ARMv7-M B1.5.6).
void ISR_record_fault_and_reset(FaultKind kind, const std::uint32_t* exception_frame) {
  std::uint32_t ipsr = 0;
  asm volatile("mrs %0, ipsr" : "=r"(ipsr));
  StoredFaultRecord& r = g_stored_fault;
  r.kind = static_cast<std::uint32_t>(kind);
  r.exception_number = ipsr & 0x1FFu;
  r.pc = exception_frame != nullptr ? exception_frame[6] : 0u;
  r.lr = exception_frame != nullptr ? exception_frame[5] : 0u;
  r.cfsr = reg32(cortex_m::kScbCfsr);
  r.hfsr = reg32(cortex_m::kScbHfsr);
  r.bfar = reg32(cortex_m::kScbBfar);
  r.magic = kFaultRecordMagic;
  board_reset();
}

void board_reset() {
  asm volatile("dsb" ::: "memory");
  reg32(cortex_m::kScbAircr) = cortex_m::kAircrVectKey | cortex_m::kAircrSysResetReq;
  asm volatile("dsb" ::: "memory");
  for (;;) {
  }
}

}  // namespace airec::board::stm32g474
