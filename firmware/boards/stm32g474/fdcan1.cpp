#include "fdcan1.hpp"

#include "clock_tree.hpp"
#include "memory_map.hpp"

namespace airec::board::stm32g474 {
namespace {

// FDCAN registers (RM0440 §44.4), offsets from FDCAN1's base.
constexpr std::uintptr_t kDbtp = kFdcan1Base + 0x0C;
constexpr std::uintptr_t kCccr = kFdcan1Base + 0x18;
constexpr std::uintptr_t kNbtp = kFdcan1Base + 0x1C;
constexpr std::uintptr_t kPsr = kFdcan1Base + 0x44;
constexpr std::uintptr_t kTdcr = kFdcan1Base + 0x48;
constexpr std::uintptr_t kIr = kFdcan1Base + 0x50;
constexpr std::uintptr_t kIe = kFdcan1Base + 0x54;
constexpr std::uintptr_t kIle = kFdcan1Base + 0x5C;
constexpr std::uintptr_t kRxgfc = kFdcan1Base + 0x80;
constexpr std::uintptr_t kRxf0s = kFdcan1Base + 0x90;
constexpr std::uintptr_t kRxf0a = kFdcan1Base + 0x94;
constexpr std::uintptr_t kTxbc = kFdcan1Base + 0xC0;
constexpr std::uintptr_t kTxfqs = kFdcan1Base + 0xC4;
constexpr std::uintptr_t kTxbar = kFdcan1Base + 0xCC;
constexpr std::uintptr_t kCkdiv = kFdcanConfigBase + 0x00;  // PDIV[3:0]: 0 = kernel clock / 1

// CCCR: INIT 0, CCE 1 (configuration change enable, only with INIT), FDOE 8 (FD frames), BRSE 9 (bit rate
// switching). DAR (6) = 0: automatic retransmission; NISO (15) = 0: ISO 11898-1:2015 CAN FD; TEST, MON = 0.
constexpr std::uint32_t kCccrInit = 1u << 0;
constexpr std::uint32_t kCccrCce = 1u << 1;
constexpr std::uint32_t kCccrFdoe = 1u << 8;
constexpr std::uint32_t kCccrBrse = 1u << 9;
// PSR: BO 7 (bus off).
constexpr std::uint32_t kPsrBusOff = 1u << 7;
// IR: RF0L 2 (RX FIFO 0 message lost), write 1 to clear; bits 23:0 are the interrupt flags.
constexpr std::uint32_t kIrRf0l = 1u << 2;
constexpr std::uint32_t kIrAll = 0x00FF'FFFFu;
// RXGFC: RRFE 0 / RRFS 1 (reject remote frames, extended / standard), ANFE[3:2] / ANFS[5:4] (non-matching
// extended / standard frames: 00 into RX FIFO 0, 10 reject); LSS[20:16] = LSE[27:24] = 0: no filter elements.
constexpr std::uint32_t kRxgfcValue = (1u << 0) | (1u << 1) | (0x2u << 2) | (0x0u << 4);
// RXF0S: F0FL[3:0] fill level, F0GI[9:8] get index, RF0L 25. RXF0A: F0AI[2:0].
// TXFQS: TFQPI[17:16] put index, TFQF 21 (full). TXBAR: AR[2:0], one bit per TX buffer.
constexpr std::uint32_t kTxfqsFull = 1u << 21;
constexpr std::uint32_t kRxf0sLost = 1u << 25;

// Bit timing; register fields hold value - 1 (RM0440 §44.4, FDCAN_NBTP / FDCAN_DBTP).
constexpr std::uint32_t kNominalPrescaler = 1, kNtseg1 = 135, kNtseg2 = 34, kNsjw = 34;
constexpr std::uint32_t kDataPrescaler = 1, kDtseg1 = 26, kDtseg2 = 7, kDsjw = 7;
static_assert(kFdcanKernelHz / kNominalPrescaler / (1 + kNtseg1 + kNtseg2) == Fdcan1::kNominalBitRate &&
                  kFdcanKernelHz % (kNominalPrescaler * (1 + kNtseg1 + kNtseg2)) == 0,
              "nominal bit time must be exact");
static_assert(kFdcanKernelHz / kDataPrescaler / (1 + kDtseg1 + kDtseg2) == Fdcan1::kDataBitRate &&
                  kFdcanKernelHz % (kDataPrescaler * (1 + kDtseg1 + kDtseg2)) == 0,
              "data bit time must be exact");
static_assert(kNtseg1 <= 256 && kNtseg2 <= 128 && kNsjw <= 128 && kNsjw <= kNtseg2, "NBTP field ranges");
static_assert(kDtseg1 <= 32 && kDtseg2 <= 16 && kDsjw <= 16 && kDsjw <= kDtseg2, "DBTP field ranges");
constexpr std::uint32_t kNbtpValue =
    ((kNsjw - 1) << 25) | ((kNominalPrescaler - 1) << 16) | ((kNtseg1 - 1) << 8) | (kNtseg2 - 1);
constexpr std::uint32_t kDbtpTdc = 1u << 23;  // transmitter delay compensation: needed at 5 Mbit/s
constexpr std::uint32_t kDbtpValue =
    kDbtpTdc | ((kDataPrescaler - 1) << 16) | ((kDtseg1 - 1) << 8) | ((kDtseg2 - 1) << 4) | (kDsjw - 1);
// TDCR: TDCO[14:8], the secondary sample point's offset from the measured transmitter delay, in kernel
// clocks: the data phase's sample point, (1 + DTSEG1) x prescaler = 27. TDCF[6:0] = 0: no filter window.
constexpr std::uint32_t kTdco = (1 + kDtseg1) * kDataPrescaler;
static_assert(kTdco <= 127, "TDCO is 7 bits");
constexpr std::uint32_t kTdcrValue = kTdco << 8;

// Message RAM of FDCAN1 (RM0440 §44.3): byte offsets of each section, 18-word RX/TX elements.
constexpr std::uintptr_t kRamStandardFilters = 0x000;  // 28 x 1 word
constexpr std::uintptr_t kRamExtendedFilters = 0x070;  // 8 x 2 words
constexpr std::uintptr_t kRamRxFifo0 = 0x0B0;          // 3 x 18 words
constexpr std::uintptr_t kRamRxFifo1 = 0x188;
constexpr std::uintptr_t kRamTxEventFifo = 0x260;  // 3 x 2 words
constexpr std::uintptr_t kRamTxBuffers = 0x278;    // 3 x 18 words
constexpr std::uintptr_t kRamBytes = 0x350;
constexpr std::uintptr_t kElementBytes = 18 * 4;
static_assert(kRamExtendedFilters == kRamStandardFilters + 28 * 4 &&
                  kRamRxFifo0 == kRamExtendedFilters + 8 * 8 &&
                  kRamRxFifo1 == kRamRxFifo0 + 3 * kElementBytes &&
                  kRamTxEventFifo == kRamRxFifo1 + 3 * kElementBytes &&
                  kRamTxBuffers == kRamTxEventFifo + 3 * 8 && kRamBytes == kRamTxBuffers + 3 * kElementBytes,
              "the fixed message RAM layout of RM0440 §44.3");

// Element header words. Word 0 (RX and TX): ID[28:0] (an 11-bit identifier in ID[28:18]), RTR 29, XTD 30,
// ESI 31. Word 1: DLC[19:16], BRS 20, FDF 21; TX also EFC 23 (0: no TX event) and MM[31:24]; RX also
// RXTS[15:0], FIDX[30:24], ANMF 31.
constexpr std::uint32_t kE0Extended = 1u << 30;
constexpr std::uint32_t kE1BitRateSwitch = 1u << 20;
constexpr std::uint32_t kE1FdFormat = 1u << 21;

constexpr std::uint32_t kSpinLimit = 100'000;  // INIT hand-over between clock domains: a few kernel cycles

bool wait_cccr_init(bool set) {
  for (std::uint32_t i = 0; i < kSpinLimit; ++i) {
    if (((reg32(kCccr) & kCccrInit) != 0u) == set) return true;
  }
  return false;
}

volatile std::uint32_t& ram_word(std::uintptr_t byte_offset) {
  return reg32(kSramCanBase + byte_offset);
}

}  // namespace

std::uint8_t can_dlc_to_length(std::uint8_t dlc) {
  constexpr std::uint8_t kLengths[16] = {0, 1, 2, 3, 4, 5, 6, 7, 8, 12, 16, 20, 24, 32, 48, 64};
  return kLengths[dlc & 0xFu];
}

std::uint8_t can_length_to_dlc(std::uint8_t length_bytes) {
  for (std::uint8_t dlc = 0; dlc < 16; ++dlc) {
    if (can_dlc_to_length(dlc) == length_bytes) return dlc;
  }
  return 0xFF;
}

bool Fdcan1::init() {
  // RM0440 §44.3 (software initialisation): INIT, then CCE, then the configuration, then INIT cleared.
  reg32(kCccr) |= kCccrInit;
  if (!wait_cccr_init(true)) return false;
  reg32(kCccr) |= kCccrCce;
  reg32(kCkdiv) = 0;
  reg32(kCccr) = kCccrInit | kCccrCce | kCccrFdoe | kCccrBrse;
  reg32(kNbtp) = kNbtpValue;
  reg32(kDbtp) = kDbtpValue;
  reg32(kTdcr) = kTdcrValue;
  reg32(kRxgfc) = kRxgfcValue;
  reg32(kTxbc) = 0;  // TFQM = 0: TX FIFO
  reg32(kIe) = 0;    // polled
  reg32(kIle) = 0;
  reg32(kIr) = kIrAll;
  for (std::uintptr_t offset = 0; offset < kRamBytes; offset += 4) ram_word(offset) = 0;
  const bool configured = reg32(kNbtp) == kNbtpValue && reg32(kDbtp) == kDbtpValue;
  reg32(kCccr) &= ~kCccrInit;  // CCE clears with it; the controller joins after 11 recessive bits
  return wait_cccr_init(false) && configured;
}

bool Fdcan1::bus_off() const {
  return (reg32(kPsr) & kPsrBusOff) != 0u;
}

void Fdcan1::recover_from_bus_off() {
  // Bus-off sets INIT; once INIT is cleared, BO stays set until the recovery sequence has run.
  if (!bus_off() || (reg32(kCccr) & kCccrInit) == 0u) return;
  ++stats_.bus_off_events;
  reg32(kCccr) &= ~kCccrInit;
}

CanSendStatus Fdcan1::try_send(const hal::CanFrame& frame) {
  const std::uint8_t dlc = can_length_to_dlc(frame.length_bytes);
  const std::uint32_t max_id = frame.extended ? 0x1FFF'FFFFu : 0x7FFu;
  if (!hal::is_valid_length(frame.fd, frame.length_bytes) || dlc == 0xFF || frame.id > max_id ||
      (frame.bit_rate_switch && !frame.fd)) {
    ++stats_.bad_frames;
    return CanSendStatus::kBadFrame;
  }
  if (bus_off()) {
    ++stats_.sends_while_bus_off;
    return CanSendStatus::kBusOff;
  }
  const std::uint32_t txfqs = reg32(kTxfqs);
  if ((txfqs & kTxfqsFull) != 0u) {
    ++stats_.tx_fifo_full;
    return CanSendStatus::kTxFifoFull;
  }
  const std::uint32_t put = (txfqs >> 16) & 0x3u;
  const std::uintptr_t element = kRamTxBuffers + put * kElementBytes;
  ram_word(element) = frame.extended ? (kE0Extended | frame.id) : (frame.id << 18);
  ram_word(element + 4) = (static_cast<std::uint32_t>(dlc) << 16) | (frame.fd ? kE1FdFormat : 0u) |
                          (frame.bit_rate_switch ? kE1BitRateSwitch : 0u);
  for (std::uint32_t i = 0; i < frame.length_bytes; i += 4) {
    std::uint32_t word = 0;
    for (std::uint32_t b = 0; b < 4 && i + b < frame.length_bytes; ++b)
      word |= static_cast<std::uint32_t>(frame.data[i + b]) << (8 * b);
    ram_word(element + 8 + i) = word;
  }
  reg32(kTxbar) = 1u << put;
  ++stats_.frames_sent;
  return CanSendStatus::kOk;
}

bool Fdcan1::receive(hal::ReceivedCanFrame& out) {
  hal::CanFrame& frame = out.frame;
  const std::uint32_t status = reg32(kRxf0s);
  if ((status & kRxf0sLost) != 0u) {
    ++stats_.rx_fifo_lost;
    reg32(kIr) = kIrRf0l;
  }
  if ((status & 0xFu) == 0u) return false;
  const std::uint32_t get = (status >> 8) & 0x3u;
  const std::uintptr_t element = kRamRxFifo0 + get * kElementBytes;
  const std::uint32_t w0 = ram_word(element);
  const std::uint32_t w1 = ram_word(element + 4);
  frame.extended = (w0 & kE0Extended) != 0u;
  frame.id = frame.extended ? (w0 & 0x1FFF'FFFFu) : ((w0 >> 18) & 0x7FFu);
  frame.fd = (w1 & kE1FdFormat) != 0u;
  frame.bit_rate_switch = (w1 & kE1BitRateSwitch) != 0u;
  const auto dlc = static_cast<std::uint8_t>((w1 >> 16) & 0xFu);
  // A classic frame with DLC 9..15 still carries 8 bytes.
  frame.length_bytes = frame.fd ? can_dlc_to_length(dlc) : (dlc > 8 ? std::uint8_t{8} : dlc);
  for (std::uint32_t i = 0; i < frame.length_bytes; i += 4) {
    const std::uint32_t word = ram_word(element + 8 + i);
    for (std::uint32_t b = 0; b < 4 && i + b < frame.length_bytes; ++b)
      frame.data[i + b] = static_cast<std::uint8_t>(word >> (8 * b));
  }
  reg32(kRxf0a) = get;
  out.rx_time_ns = clock_.now_ns();
  ++stats_.frames_received;
  return true;
}

}  // namespace airec::board::stm32g474
