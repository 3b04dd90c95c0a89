#include "cmsdk_uart.hpp"

namespace airec::board::mps2_an386 {

using R = CmsdkUartRegisters;

volatile std::uint32_t& CmsdkUart::reg(std::uintptr_t offset) const {
  return *reinterpret_cast<volatile std::uint32_t*>(base_ + offset);
}

UartStatus CmsdkUart::init(std::uint32_t baud, std::uint32_t apb_clock_hz) {
  if (baud == 0) return UartStatus::kBaudTooLow;
  const std::uint32_t divider = (apb_clock_hz + baud / 2u) / baud;
  if (divider < R::kMinBaudDiv) return UartStatus::kBaudTooHigh;
  if (divider > 0xF'FFFFu) return UartStatus::kBaudTooLow;
  reg(R::kCtrl) = 0;
  reg(R::kBaudDiv) = divider;
  reg(R::kState) = R::kStateTxOverrun | R::kStateRxOverrun;
  reg(R::kIntStatus) = R::kIntTx | R::kIntRx | R::kIntTxOverrun | R::kIntRxOverrun;
  reg(R::kCtrl) = R::kCtrlTxEnable | R::kCtrlRxEnable;
  return UartStatus::kOk;
}

void CmsdkUart::disable() {
  reg(R::kCtrl) = 0;
}

bool CmsdkUart::tx_busy() const {
  return (reg(R::kState) & R::kStateTxFull) != 0u;
}

bool CmsdkUart::rx_ready() const {
  return (reg(R::kState) & R::kStateRxFull) != 0u;
}

void CmsdkUart::set_interrupts(bool rx, bool tx) {
  const std::uint32_t keep = reg(R::kCtrl) & ~(R::kCtrlRxIntEnable | R::kCtrlTxIntEnable);
  reg(R::kCtrl) = keep | (rx ? R::kCtrlRxIntEnable : 0u) | (tx ? R::kCtrlTxIntEnable : 0u);
}

void CmsdkUart::clear_interrupts(std::uint32_t int_mask) {
  reg(R::kIntStatus) = int_mask;
}

std::uint32_t CmsdkUart::baud_divider() const {
  return reg(R::kBaudDiv) & 0xF'FFFFu;
}

UartStatus CmsdkUart::write_byte(std::uint8_t byte, std::uint32_t spin_limit) {
  for (std::uint32_t i = 0; tx_busy(); ++i) {
    if (i >= spin_limit) return UartStatus::kTimeout;
  }
  reg(R::kData) = byte;
  return UartStatus::kOk;
}

UartStatus CmsdkUart::write(const std::uint8_t* bytes, std::size_t count, std::uint32_t spin_limit) {
  for (std::size_t i = 0; i < count; ++i) {
    const UartStatus s = write_byte(bytes[i], spin_limit);
    if (s != UartStatus::kOk) return s;
  }
  return UartStatus::kOk;
}

UartStatus CmsdkUart::read_byte(std::uint8_t& byte) {
  const std::uint32_t state = reg(R::kState);
  if ((state & R::kStateRxOverrun) != 0u) {
    reg(R::kState) = R::kStateRxOverrun;
    return UartStatus::kOverrun;
  }
  if ((state & R::kStateRxFull) == 0u) return UartStatus::kNoData;
  byte = static_cast<std::uint8_t>(reg(R::kData) & 0xFFu);
  return UartStatus::kOk;
}

int CmsdkUart::self_test(std::uint32_t apb_clock_hz) {
  // 1-2: identification registers.
  for (int i = 0; i < 8; ++i) {
    const std::uintptr_t offset = (i < 4 ? R::kPid4 : R::kPid0) + 4u * static_cast<std::uintptr_t>(i % 4);
    if ((reg(offset) & 0xFFu) != R::kPeripheralId[i]) return 1;
  }
  for (int i = 0; i < 4; ++i) {
    if ((reg(R::kCid0 + 4u * static_cast<std::uintptr_t>(i)) & 0xFFu) != R::kComponentId[i]) return 2;
  }
  // 3: BAUDDIV and CTRL hold what is written (the high-speed test bit is writable too but left alone).
  reg(R::kCtrl) = 0;
  reg(R::kBaudDiv) = 217;
  if (baud_divider() != 217u) return 3;
  // 4: a too-fast rate is refused before touching the hardware.
  if (init(apb_clock_hz / 8u, apb_clock_hz) != UartStatus::kBaudTooHigh) return 4;
  if (init(115'200, apb_clock_hz) != UartStatus::kOk || baud_divider() != 217u) return 5;
  reg(R::kCtrl) = R::kCtrlTxEnable | R::kCtrlRxEnable | R::kCtrlTxIntEnable;
  if ((reg(R::kCtrl) & 0x7Fu) != (R::kCtrlTxEnable | R::kCtrlRxEnable | R::kCtrlTxIntEnable)) return 6;
  // 7-8: a byte drains from the TX buffer and raises the TX interrupt status; INTCLEAR clears it.
  reg(R::kIntStatus) = R::kIntTx;
  if (write_byte(0x55) != UartStatus::kOk) return 7;
  std::uint32_t spins = 0;
  while (tx_busy() && spins < 100'000u) ++spins;
  if (tx_busy() || (reg(R::kIntStatus) & R::kIntTx) == 0u) return 8;
  reg(R::kIntStatus) = R::kIntTx;
  if ((reg(R::kIntStatus) & R::kIntTx) != 0u) return 9;
  // 10: nothing arrives on an unconnected line, and no overrun is flagged.
  std::uint8_t byte = 0;
  if (read_byte(byte) != UartStatus::kNoData) return 10;
  if ((reg(R::kState) & (R::kStateTxOverrun | R::kStateRxOverrun)) != 0u) return 11;
  reg(R::kCtrl) = R::kCtrlTxEnable | R::kCtrlRxEnable;
  return 0;
}

}  // namespace airec::board::mps2_an386
