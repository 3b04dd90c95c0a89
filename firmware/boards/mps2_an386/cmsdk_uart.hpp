// ARM CMSDK APB UART (ARM DDI 0479C, section 4.3), polled. The AN386 image has five; the firmware uses
// UART0 for the Dynamixel bus and UART1 for the host link.
//
// Hardware limits worth knowing: one byte of buffer per direction, no FIFO, 8N1 only, and BAUDDIV >= 16, so
// at the 25 MHz APB clock the fastest rate is 1.5625 Mbit/s. The real leader's 4 Mbit/s Dynamixel bus needs
// the STM32G474's USART; on this board the bus runs at 1 Mbit/s (QEMU ignores the rate anyway).
#pragma once

#include <cstddef>
#include <cstdint>

namespace airec::board::mps2_an386 {

// Register block (offsets from the UART's base address).
struct CmsdkUartRegisters {
  static constexpr std::uintptr_t kData = 0x000;       // RW [7:0]
  static constexpr std::uintptr_t kState = 0x004;      // RW [3:0], overrun bits write-1-to-clear
  static constexpr std::uintptr_t kCtrl = 0x008;       // RW [6:0]
  static constexpr std::uintptr_t kIntStatus = 0x00C;  // R: INTSTATUS, W: INTCLEAR (write 1 to clear)
  static constexpr std::uintptr_t kBaudDiv = 0x010;    // RW [19:0], >= 16
  static constexpr std::uintptr_t kPid4 = 0xFD0;       // PID4..PID7 at 0xFD0..0xFDC, PID0..3 at 0xFE0..0xFEC
  static constexpr std::uintptr_t kPid0 = 0xFE0;
  static constexpr std::uintptr_t kCid0 = 0xFF0;  // CID0..3 at 0xFF0..0xFFC

  static constexpr std::uint32_t kStateTxFull = 1u << 0;
  static constexpr std::uint32_t kStateRxFull = 1u << 1;
  static constexpr std::uint32_t kStateTxOverrun = 1u << 2;
  static constexpr std::uint32_t kStateRxOverrun = 1u << 3;

  static constexpr std::uint32_t kCtrlTxEnable = 1u << 0;
  static constexpr std::uint32_t kCtrlRxEnable = 1u << 1;
  static constexpr std::uint32_t kCtrlTxIntEnable = 1u << 2;
  static constexpr std::uint32_t kCtrlRxIntEnable = 1u << 3;
  static constexpr std::uint32_t kCtrlTxOverrunIntEnable = 1u << 4;
  static constexpr std::uint32_t kCtrlRxOverrunIntEnable = 1u << 5;
  static constexpr std::uint32_t kCtrlHighSpeedTest = 1u << 6;

  static constexpr std::uint32_t kIntTx = 1u << 0;
  static constexpr std::uint32_t kIntRx = 1u << 1;
  static constexpr std::uint32_t kIntTxOverrun = 1u << 2;
  static constexpr std::uint32_t kIntRxOverrun = 1u << 3;

  static constexpr std::uint32_t kMinBaudDiv = 16;
  // Peripheral ID: part number 0x821 (PID0 = 0x21, PID1[3:0] = 0x8), designer ARM (JEP106 0x3B), revision 1.
  static constexpr std::uint8_t kPeripheralId[8] = {0x04, 0x00, 0x00, 0x00, 0x21, 0xB8, 0x1B, 0x00};
  static constexpr std::uint8_t kComponentId[4] = {0x0D, 0xF0, 0x05, 0xB1};
};

enum class UartStatus : std::uint8_t {
  kOk = 0,
  kBaudTooHigh,  // BAUDDIV would be below 16
  kBaudTooLow,   // BAUDDIV would not fit 20 bits
  kTimeout,      // the transmitter stayed busy
  kNoData,
  kOverrun,  // a received byte was lost (RX overrun); cleared by the read that reports it
};

class CmsdkUart {
 public:
  explicit constexpr CmsdkUart(std::uintptr_t base) : base_(base) {}

  // Sets the rate and enables TX and RX, interrupts off. Polled from then on.
  UartStatus init(std::uint32_t baud, std::uint32_t apb_clock_hz);
  void disable();

  // Polled transmit: waits at most `spin_limit` status reads for the one-byte buffer to free up.
  UartStatus write_byte(std::uint8_t byte, std::uint32_t spin_limit = 100'000);
  UartStatus write(const std::uint8_t* bytes, std::size_t count, std::uint32_t spin_limit = 100'000);
  // Polled receive, non-blocking.
  UartStatus read_byte(std::uint8_t& byte);

  bool tx_busy() const;
  bool rx_ready() const;  // a received byte waits in the data register

  // Interrupt-driven use (UartCanPort): which of the RX / TX interrupts the UART raises. The CMSDK UART
  // latches an interrupt status bit only while its enable bit is set (a byte received, a byte moved out of
  // the TX buffer), and holds its interrupt line while the bit stays set: the handler clears it with
  // clear_interrupts(). Safe from ISR context (single register accesses).
  void set_interrupts(bool rx, bool tx);
  void clear_interrupts(std::uint32_t int_mask);
  std::uint32_t baud_divider() const;
  std::uintptr_t base() const { return base_; }

  // Register-access self-test without a loopback: reads the ID registers, checks that CTRL and BAUDDIV hold
  // what was written, that a transmitted byte drains and raises the TX interrupt status (interrupt not
  // enabled in the NVIC), that INTCLEAR clears it, and that nothing is received. Leaves the UART as init()
  // did at 115200 Bd. Sends one 0x55 byte, which a Dynamixel servo ignores (it is no FF FF FD header); the
  // host link's framing must tolerate it too. Returns the number of the first failed step (1-based), 0 if all
  // passed.
  int self_test(std::uint32_t apb_clock_hz);

 private:
  volatile std::uint32_t& reg(std::uintptr_t offset) const;

  std::uintptr_t base_;
};

}  // namespace airec::board::mps2_an386
