// One arm's servos as the leader loop uses them, once per tick: read every servo's Present Current, Velocity
// and Position in one transaction (Fast Sync Read, or Sync Read for servos without it), and write every Goal
// Current in one Sync Write. Written against hal::ServoBus and hal::MonotonicClock only, so the firmware's
// UART, the host's serial port and the simulated bus run the same code. Requests are encoded once at
// configure(); a tick allocates nothing.
//
// A reading is used only if its packet framed with a good CRC, came from the servo asked, carried no
// instruction error and had the right size; anything else marks that servo invalid for the tick (the loop
// then holds its last safe output). A servo that misses `vanish_after_ticks` ticks in a row is reported
// vanished.
//
// A Fast Sync Read has one reply for all servos, so one silent servo takes every reading with it. The
// servos after the first `required_servos` (the leader's gripper trigger) are not joints and must not stop
// the arm: after `check_after_failed_reads` Fast Sync Reads in a row with no reading, the next read asks the
// required servos alone. If they answer, one Sync Read of every servo (a probe: the joints answer in it as in
// any read) tells whether an extra servo is silent; if one is, the extra servos are dropped from the request
// (each read reports them invalid and in dropped_mask, so the caller sends NaN for them), and every
// `probe_every_ticks` reads a probe asks them again; when all of them answer, the full request comes back.
// If the required servos do not answer either, nothing is dropped: a silent joint stops the loop as before
// (docs/dynamixel.md "A silent servo under Fast Sync Read"). The normal tick pays one branch for this; the
// rest runs only on unusual reads.
#pragma once

#include <algorithm>
#include <array>
#include <bit>
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <span>

#include "airec/dxl/control_table.hpp"
#include "airec/dxl/crc.hpp"
#include "airec/dxl/endian.hpp"
#include "airec/dxl/packet.hpp"
#include "airec/dxl/receiver.hpp"
#include "airec/hal/clock.hpp"
#include "airec/hal/servo_bus.hpp"

namespace airec::dxl {

inline constexpr std::size_t kMaxArmServos = 12;

enum class ReadMode : std::uint8_t { kSyncRead, kFastSyncRead };

struct ServoFeedback {
  std::int16_t current_lsb = 0;   // 2.69 mA
  std::int32_t velocity_lsb = 0;  // 0.229 rpm
  std::int32_t position_ticks = 0;
  std::uint8_t servo_error = 0;  // the status ERR byte (bit 7: hardware alert)
  bool valid = false;
};

struct ArmFeedback {
  std::size_t servo_count = 0;
  std::array<ServoFeedback, kMaxArmServos> servos{};
  std::uint16_t invalid_mask = 0;   // bit i: servo i gave no usable reading this tick
  std::uint16_t alert_mask = 0;     // bit i: servo i reports a hardware error (overload, ...)
  std::uint16_t vanished_mask = 0;  // bit i: servo i missed vanish_after_ticks ticks in a row
  std::uint16_t dropped_mask = 0;   // bit i: servo i (an extra one) is left out of the reads as silent
  bool all_valid() const { return invalid_mask == 0; }
};

struct ArmBusStatistics {
  std::uint32_t reads = 0;
  std::uint32_t incomplete_reads = 0;  // a read in which at least one servo gave nothing usable
  std::uint32_t missing_replies = 0;   // servo-ticks without a usable reading
  std::uint32_t writes = 0;
  std::uint32_t send_failures = 0;
  std::uint32_t last_read_ns = 0;          // the last read transaction, request to last byte
  std::uint32_t required_only_checks = 0;  // Fast Sync Reads of the required servos alone, after failures
  std::uint32_t drops = 0;                 // times the extra servos were dropped from the Fast Sync Read
  std::uint32_t probes = 0;                // Sync Reads of every servo: after a good check, or while dropped
  std::uint32_t readmissions = 0;          // times a probe found them answering and they were asked again
};

struct ArmBusConfig {
  std::span<const std::uint8_t> ids;  // in joint order
  ReadMode read_mode = ReadMode::kFastSyncRead;
  // How long to wait, from the end of the request, for the last reply byte. 0: computed from the bus's baud
  // rate and the servos' Return Delay Time (return_delay_us) as the time the replies need plus a margin, so a
  // slow configuration makes the read slow (and the loop report overruns) instead of cutting replies off.
  std::uint32_t reply_timeout_ns = 0;
  std::uint32_t return_delay_us = 0;  // the servos' Return Delay Time register x 2 us
  std::uint32_t vanish_after_ticks = 5;
  // The first required_servos servos are the joints; the rest (the gripper trigger) may be dropped from a
  // Fast Sync Read when silent (above). 0: all are required, nothing is ever dropped.
  std::size_t required_servos = 0;
  // 2026-12-17: 3 failed reads before the check, so that isolated faults (noise) cost no check and no probe,
  // and a silent trigger costs the joints 3 ticks, far from LeaderApp's 10 in a row. Probing every 20 reads
  // brings a returned trigger back within 20 ms, and costs a Sync Read's longer wait once per 20.
  std::uint32_t check_after_failed_reads = 3;
  std::uint32_t probe_every_ticks = 20;
};

// Margin on top of the computed reply time: UART turnaround and a servo's processing time (2026-12-12: the
// e-manual gives no figure; 100 us covers the tens of microseconds seen on X-series servos and the sim).
inline constexpr std::uint32_t kReplyTimeoutMargin_ns = 100'000;

template <hal::ServoBus Bus, hal::MonotonicClock Clock>
class ArmBus {
 public:
  ArmBus(Bus& bus, Clock& clock) : bus_(bus), clock_(clock) {}

  Result configure(const ArmBusConfig& config) {
    // A configuration that fails part-way must not leave the fast paths laid out for the previous one.
    write_template_size_ = 0;
    reply_prefixes_.fill(Receiver::PacketPrefix{});
    fast_reply_prefix_ = Receiver::PacketPrefix{};
    asked_ = 0;
    read_request_size_ = 0;
    extra_mask_ = 0;
    if (config.ids.empty() || config.ids.size() > kMaxArmServos) return Result::kBadArgument;
    count_ = config.ids.size();
    for (std::size_t i = 0; i < count_; ++i) ids_[i] = config.ids[i];
    vanish_after_ = config.vanish_after_ticks;
    fallback_ = Fallback::kOff;
    fallback_enabled_ = false;
    dropped_mask_ = 0;
    failed_reads_ = 0;
    const std::size_t required = config.required_servos == 0 ? count_ : config.required_servos;
    if (required > count_) return Result::kBadArgument;
    Result r =
        make_plan(config.read_mode, count_, config.reply_timeout_ns, config.return_delay_us, plan_all_);
    if (r != Result::kOk) return r;
    if (config.read_mode == ReadMode::kFastSyncRead && required < count_) {
      // The probe is a Sync Read of every servo: given at least the time its replies need, whatever
      // reply_timeout_ns says for the Fast Sync Read.
      r = make_plan(ReadMode::kFastSyncRead, required, config.reply_timeout_ns, config.return_delay_us,
                    plan_required_);
      if (r != Result::kOk) return r;
      r = make_plan(ReadMode::kSyncRead, count_, 0, config.return_delay_us, plan_probe_);
      if (r != Result::kOk) return r;
      plan_probe_.timeout_ns = std::max(plan_probe_.timeout_ns, config.reply_timeout_ns);
      for (std::size_t i = required; i < count_; ++i)
        extra_mask_ = static_cast<std::uint16_t>(extra_mask_ | (1u << i));
      check_after_ = config.check_after_failed_reads == 0 ? 1 : config.check_after_failed_reads;
      probe_every_ = config.probe_every_ticks == 0 ? 1 : config.probe_every_ticks;
      fallback_enabled_ = true;
    }
    use_plan(plan_all_);
    misses_.fill(0);
    for (std::size_t i = 0; i < count_; ++i)
      reply_prefixes_[i] =
          Receiver::make_prefix(ids_[i], static_cast<std::uint16_t>(kSyncReplyBytes - kPreambleBytes),
                                static_cast<std::uint8_t>(Instruction::kStatus));
    prepare_goal_current_write();
    return Result::kOk;
  }

  std::size_t expected_reply_bytes() const { return expected_reply_bytes_; }
  std::uint32_t reply_timeout_ns() const { return timeout_ns_; }
  const ArmBusStatistics& statistics() const { return stats_; }
  // The servos left out of the Fast Sync Read as silent (bit i: servo i); 0 in normal running.
  std::uint16_t dropped_mask() const { return dropped_mask_; }
  const RxStats& receiver_statistics() const { return rx_.stats(); }

  // One read transaction. Fills `out`; returns true if every servo gave a usable reading.
  bool read_feedback(ArmFeedback& out) {
    out.servo_count = count_;
    out.invalid_mask = 0;
    out.alert_mask = 0;
    out.dropped_mask = dropped_mask_;
    for (ServoFeedback& s : std::span<ServoFeedback>(out.servos.data(), count_)) s.valid = false;
    ++stats_.reads;
    rx_.reset();
    next_reply_ = 0;
    std::size_t answered = 0;
    const std::uint64_t start = clock_.now_ns();
    if (!bus_.send(std::span<const std::uint8_t>(read_request_.data(), read_request_size_))) {
      ++stats_.send_failures;
    } else {
      // From the end of the request on the wire (start + its wire time), without a clock read after send()
      // (~50 instructions on the M4, 2026-12-12). The replies cannot start earlier, so a send() that returns
      // before its bytes are out (DMA, QEMU's UART) no longer shortens the wait; one that blocks past the
      // wire time shortens it by its overhead, microseconds against kReplyTimeoutMargin_ns.
      const std::uint64_t deadline = start + request_wire_ns_ + timeout_ns_;
      std::size_t want =
          expected_reply_bytes_ < rx_buffer_.size() ? expected_reply_bytes_ : rx_buffer_.size();
      while (answered < asked_) {
        const std::size_t n = bus_.receive(std::span<std::uint8_t>(rx_buffer_.data(), want), deadline);
        // Replies are taken in place while they come as expected (a Sync Read's nine, a Fast Sync Read's
        // one). Anything else goes through the receiver up to its next event, as feed() would push it, and
        // then in place is tried again, so that the replies after an odd one are not all decoded the slow
        // way.
        for (std::size_t at = 0; at < n;) {
          at += mode_ == ReadMode::kSyncRead ? take_replies_in_place(at, n, out, answered)
                                             : take_fast_reply_in_place(at, n, out, answered);
          if (at == n) break;
          RxEvent e = RxEvent::kNone;
          at += rx_.push_bytes(std::span<const std::uint8_t>(rx_buffer_.data() + at, n - at), e);
          for (; e != RxEvent::kNone; e = rx_.poll()) answered += on_event(e, rx_, out);
        }
        if (n < want) break;  // the deadline passed
        want = 1;             // stuffing made a packet longer than expected: take the rest byte by byte
      }
    }
    stats_.last_read_ns = static_cast<std::uint32_t>(clock_.now_ns() - start);
    // One pass for the three masks (two loops over the servos were ~40 instructions more on the M4).
    out.vanished_mask = 0;
    if (answered == count_) [[likely]] {
      // Every servo gave a reading (store() counts each servo once): nothing is invalid, missed or
      // vanished, so the pass only clears the miss counts and collects the alerts. 2026-12-17: ~70
      // instructions a tick less on the M4 than the general pass below.
      std::uint32_t alerts = 0;
      for (std::size_t i = 0; i < count_; ++i) {
        misses_[i] = 0;
        alerts |= static_cast<std::uint32_t>(hardware_alert(out.servos[i].servo_error)) << i;
      }
      out.alert_mask = static_cast<std::uint16_t>(alerts);
      if (vanish_after_ == 0) out.vanished_mask = static_cast<std::uint16_t>((1u << count_) - 1u);
    } else {
      for (std::size_t i = 0; i < count_; ++i) {
        const auto bit = static_cast<std::uint16_t>(1u << i);
        if (out.servos[i].valid) {
          misses_[i] = 0;
          if (hardware_alert(out.servos[i].servo_error))
            out.alert_mask = static_cast<std::uint16_t>(out.alert_mask | bit);
        } else {
          out.invalid_mask = static_cast<std::uint16_t>(out.invalid_mask | bit);
          ++stats_.missing_replies;
          ++misses_[i];
        }
        if (misses_[i] >= vanish_after_)
          out.vanished_mask = static_cast<std::uint16_t>(out.vanished_mask | bit);
      }
      if (out.invalid_mask != 0) ++stats_.incomplete_reads;
    }
    // The one branch the normal tick pays for finding a silent extra servo: a read with no reading at all,
    // or a read while the fallback is counting, checking, dropped or probing.
    if (answered == 0 || fallback_ != Fallback::kOff) [[unlikely]]
      after_unusual_read(answered, out);
    return out.invalid_mask == 0;
  }

  // One Sync Write of Goal Current (2.69 mA LSB) to every servo, in joint order. No reply comes back.
  bool write_goal_currents(std::span<const std::int16_t> currents_lsb) {
    if (currents_lsb.size() != count_) return false;
    return write_currents_then_zero(currents_lsb);
  }
  // The same Sync Write with the first currents_lsb.size() servos' currents and 0 for the servos after them
  // (the gripper trigger after the joints): the bytes write_goal_currents() sends for those currents padded
  // with zeros, without the caller's padded copy (~30 instructions a tick on the M4, 2026-12-21).
  bool write_goal_currents_then_zero(std::span<const std::int16_t> first_currents_lsb) {
    if (first_currents_lsb.size() > count_) return false;
    return write_currents_then_zero(first_currents_lsb);
  }

 private:
  bool write_currents_then_zero(std::span<const std::int16_t> currents_lsb) {
    std::size_t size = write_template_size_;
    if (size != 0) {
      // The packet encoded at configure() with only the currents and the CRC left to fill in: the bytes
      // encode_sync_write() would give (tests/unit/dxl/arm_bus_test.cpp checks it on random currents), at a
      // sixth of its instructions (2026-12-12). No current can need stuffing: FF FF FD would need two data
      // bytes of FF followed by an FD, and what follows a current is a servo ID (0-252) or the CRC.
      // The count in a local (the byte stores may alias the member, which was reloaded per servo) and each
      // current stored whole on a little-endian machine (one unaligned strh on the M4, not two strb).
      std::uint8_t* p = write_buffer_.data() + kFirstGoalCurrentIndex;
      const std::size_t given = currents_lsb.size();
      const std::size_t count = count_;
      const auto store = [](std::uint8_t* at, std::uint16_t c) {
        if constexpr (std::endian::native == std::endian::little) {
          std::memcpy(at, &c, sizeof c);
        } else {
          at[0] = static_cast<std::uint8_t>(c);
          at[1] = static_cast<std::uint8_t>(c >> 8);
        }
      };
      std::size_t i = 0;
      for (; i < given; ++i, p += kGoalCurrentStride) store(p, static_cast<std::uint16_t>(currents_lsb[i]));
      for (; i < count; ++i, p += kGoalCurrentStride) store(p, 0);
      const std::uint16_t crc = crc16_update(
          write_crc_prefix_, std::span<const std::uint8_t>(write_buffer_.data() + kFirstGoalCurrentIndex,
                                                           size - kCrcBytes - kFirstGoalCurrentIndex));
      write_buffer_[size - 2] = static_cast<std::uint8_t>(crc);
      write_buffer_[size - 1] = static_cast<std::uint8_t>(crc >> 8);
    } else {
      const EncodeResult r = encode_goal_currents(currents_lsb);
      if (!r.ok()) return false;
      size = r.size_bytes;
    }
    ++stats_.writes;
    if (!bus_.send(std::span<const std::uint8_t>(write_buffer_.data(), size))) {
      ++stats_.send_failures;
      return false;
    }
    return true;
  }

  // One way to read: the request for the first `servo_count` servos, encoded once, and what its reply takes.
  struct ReadPlan {
    ReadMode mode = ReadMode::kFastSyncRead;
    std::size_t servo_count = 0;
    std::array<std::uint8_t, 64> request{};
    std::size_t request_size = 0;
    std::uint32_t request_wire_ns = 0;
    std::size_t expected_reply_bytes = 0;
    std::uint32_t timeout_ns = 0;
    Receiver::PacketPrefix fast_reply_prefix{};
  };

  // Where the search for a silent extra servo stands (Fast Sync Read with extra servos only).
  enum class Fallback : std::uint8_t {
    kOff,       // every servo asked, the last read had readings
    kFailing,   // every servo asked, failed_reads_ reads in a row without a reading
    kChecking,  // this read asked the required servos alone
    kDropped,   // the extra servos are left out
    kProbing,   // this read is the Sync Read of every servo: after a good check, or while dropped
  };

  Result make_plan(ReadMode mode, std::size_t n, std::uint32_t reply_timeout_ns,
                   std::uint32_t return_delay_us, ReadPlan& plan) {
    const auto ids = std::span<const std::uint8_t>(ids_.data(), n);
    const EncodeResult r =
        mode == ReadMode::kFastSyncRead
            ? encode_fast_sync_read(xm::kPresentFeedbackBlock.address, xm::kPresentFeedbackBlock.size_bytes,
                                    ids, plan.request)
            : encode_sync_read(xm::kPresentFeedbackBlock.address, xm::kPresentFeedbackBlock.size_bytes, ids,
                               plan.request);
    if (!r.ok()) return r.result;
    plan.mode = mode;
    plan.servo_count = n;
    plan.request_size = r.size_bytes;
    plan.request_wire_ns =
        static_cast<std::uint32_t>(plan.request_size * 10ull * 1'000'000'000ull / bus_.baud_rate());
    // Unstuffed reply sizes; stuffing can only add bytes, which read_feedback() then waits for.
    const std::size_t data = xm::kPresentFeedbackBlock.size_bytes;
    plan.expected_reply_bytes = mode == ReadMode::kFastSyncRead
                                    ? kPreambleBytes + 1 + n * (1 + 1 + data + kCrcBytes)
                                    : n * (kPreambleBytes + 1 + 1 + data + kCrcBytes);
    plan.timeout_ns = reply_timeout_ns;
    if (plan.timeout_ns == 0) {
      // 10 bits per byte on the wire; every servo of a Sync Read waits its Return Delay after the one before
      // (a Fast Sync Read's first servo only, but the bound stays safe).
      const std::uint64_t wire_ns = plan.expected_reply_bytes * 10ull * 1'000'000'000ull / bus_.baud_rate();
      const std::uint64_t delays_ns = (mode == ReadMode::kFastSyncRead ? 1 : n) * return_delay_us * 1000ull;
      plan.timeout_ns = static_cast<std::uint32_t>(wire_ns + delays_ns + kReplyTimeoutMargin_ns);
    }
    plan.fast_reply_prefix =
        mode == ReadMode::kFastSyncRead
            ? Receiver::make_prefix(kBroadcastId,
                                    static_cast<std::uint16_t>(plan.expected_reply_bytes - kPreambleBytes),
                                    static_cast<std::uint8_t>(Instruction::kStatus))
            : Receiver::PacketPrefix{};
    return Result::kOk;
  }

  // The plan's fields into the ones read_feedback() reads, so that the normal tick reads them as before.
  void use_plan(const ReadPlan& plan) {
    mode_ = plan.mode;
    asked_ = plan.servo_count;
    read_request_ = plan.request;
    read_request_size_ = plan.request_size;
    request_wire_ns_ = plan.request_wire_ns;
    expected_reply_bytes_ = plan.expected_reply_bytes;
    timeout_ns_ = plan.timeout_ns;
    fast_reply_prefix_ = plan.fast_reply_prefix;
  }

  // After a read without any reading, or while the fallback runs: decides the next read's plan.
  void after_unusual_read(std::size_t answered, ArmFeedback& out) {
    if (!fallback_enabled_) return;
    switch (fallback_) {
      case Fallback::kOff:
      case Fallback::kFailing:
        if (answered != 0) {
          fallback_ = Fallback::kOff;
          failed_reads_ = 0;
        } else if (++failed_reads_ >= check_after_) {
          ++stats_.required_only_checks;
          use_plan(plan_required_);
          fallback_ = Fallback::kChecking;
        } else {
          fallback_ = Fallback::kFailing;
        }
        return;
      case Fallback::kChecking:
        if (answered != 0) {
          // The required servos' reply came back without the extra servos: one of them may have silenced
          // the combined reply, or three faults in a row were noise. A Sync Read of every servo tells which
          // (and gives the joints as any read does); only an extra servo seen silent there is dropped.
          ++stats_.probes;
          use_plan(plan_probe_);
          fallback_ = Fallback::kProbing;
        } else {
          // Not an extra servo (a joint, or the bus): back to every servo, counting again, so that a silent
          // joint fails every read and stops the loop as it would without this.
          use_plan(plan_all_);
          failed_reads_ = 0;
          fallback_ = Fallback::kFailing;
        }
        return;
      case Fallback::kDropped:
        // Probe only after a read with readings, so that probes never interrupt a joint's run of failures.
        if (ticks_to_probe_ > 0) --ticks_to_probe_;
        if (ticks_to_probe_ == 0 && answered != 0) {
          ++stats_.probes;
          use_plan(plan_probe_);
          fallback_ = Fallback::kProbing;
        }
        return;
      case Fallback::kProbing: {
        bool all_extra_answered = true;
        for (std::size_t i = plan_required_.servo_count; i < count_; ++i)
          all_extra_answered = all_extra_answered && out.servos[i].valid;
        if (all_extra_answered) {
          if (dropped_mask_ != 0) ++stats_.readmissions;
          dropped_mask_ = 0;
          out.dropped_mask = 0;
          use_plan(plan_all_);
          failed_reads_ = 0;
          fallback_ = Fallback::kOff;
        } else {
          // Reported from this read on.
          if (dropped_mask_ == 0) ++stats_.drops;
          dropped_mask_ = extra_mask_;
          out.dropped_mask = dropped_mask_;
          use_plan(plan_required_);
          fallback_ = Fallback::kDropped;
          ticks_to_probe_ = probe_every_;
        }
        return;
      }
    }
  }

  // Sync Write parameters: address (2), length (2), then per servo ID (1) and Goal Current (2).
  // One Sync Read status reply of the feedback block, unstuffed: preamble, INST, ERR, data, CRC.
  static constexpr std::size_t kSyncReplyBytes =
      kPreambleBytes + 1 + 1 + xm::kPresentFeedbackBlock.size_bytes + kCrcBytes;
  static constexpr std::size_t kGoalCurrentStride = 1 + xm::kGoalCurrent.size_bytes;
  static constexpr std::size_t kFirstGoalCurrentIndex = kInstructionIndex + 1 + 4 + 1;

  EncodeResult encode_goal_currents(std::span<const std::int16_t> currents_lsb) {
    std::array<std::array<std::uint8_t, 2>, kMaxArmServos> data{};
    std::array<SyncWriteEntry, kMaxArmServos> entries{};
    for (std::size_t i = 0; i < count_; ++i) {  // the servos past currents_lsb keep data's zeros
      if (i < currents_lsb.size()) store_u16_le(data[i], static_cast<std::uint16_t>(currents_lsb[i]));
      entries[i] = {ids_[i], data[i]};
    }
    return encode_sync_write(xm::kGoalCurrent.address, xm::kGoalCurrent.size_bytes,
                             std::span<const SyncWriteEntry>(entries.data(), count_), write_buffer_);
  }

  // The Goal Current Sync Write with zero currents, and the CRC of everything before the first current.
  // Left unused (write_template_size_ 0, every write encoded in full) unless the packet came out unstuffed
  // at exactly the layout write_goal_currents() patches.
  void prepare_goal_current_write() {
    write_template_size_ = 0;
    const std::array<std::int16_t, kMaxArmServos> zero{};
    const EncodeResult r = encode_goal_currents(std::span<const std::int16_t>(zero.data(), count_));
    if (!r.ok() || r.size_bytes != kFirstGoalCurrentIndex - 1 + count_ * kGoalCurrentStride + kCrcBytes)
      return;
    write_crc_prefix_ = crc16(std::span<const std::uint8_t>(write_buffer_.data(), kFirstGoalCurrentIndex));
    write_template_size_ = r.size_bytes;
  }

  // The common case of a Sync Read, read where it was received: the replies back to back, each unstuffed at
  // exactly the block's size, from the servos in the order asked, without an error. Each is checked as the
  // receiver and on_event() would check it (Receiver::accept_whole_packet frames it and counts it) and
  // stored as on_event() would store it. At the first reply that is anything else, the rest of the bytes
  // goes through the receiver as usual, which is then in the state it would have been in anyway (empty
  // after whole packets). Returns the bytes taken. At nine replies a tick this saves ~1,700 instructions
  // over the receiver's path (2026-12-12).
  std::size_t take_replies_in_place(std::size_t at, std::size_t n, ArmFeedback& out, std::size_t& answered) {
    constexpr std::size_t kErrIndex = kInstructionIndex + 1;
    constexpr std::size_t kDataBytes = xm::kPresentFeedbackBlock.size_bytes;
    constexpr std::size_t kReplyBytes = kSyncReplyBytes;
    std::size_t taken = 0;
    while (n - at - taken >= kReplyBytes && answered < asked_) {
      const std::uint8_t* p = rx_buffer_.data() + at + taken;
      const std::size_t i = next_reply_;
      // Header, ID (the servo asked next), LEN and INST are compared with reply_prefixes_[i] below.
      if (out.servos[i].valid || error_number(p[kErrIndex]) != ErrorNumber::kNone) break;
      // Nothing stuffed: a stuffed FD follows FF FF FD among the parameters (ERR on, positions 8-18), so
      // without that pattern the fields sit at fixed offsets. Most replies hold no FD at all.
      if (has_fd_after_err(p) && has_stuffing_pattern(p)) break;
      if (!rx_.accept_whole_packet(std::span<const std::uint8_t>(p, kReplyBytes), reply_prefixes_[i])) break;
      answered += store(i, p[kErrIndex], std::span<const std::uint8_t>(p + kErrIndex + 1, kDataBytes), out);
      next_reply_ = i + 1 == asked_ ? 0 : i + 1;
      taken += kReplyBytes;
    }
    return taken;
  }

  // The common case of a Fast Sync Read, read where it was received: the combined reply of exactly the
  // expected size at `at`, framed and CRC-checked by Receiver::accept_whole_packet against the prefix made at
  // configure() (FF FF FD 00, ID FE, LEN, INST 55), so it is counted as the receiver would count it. Then it
  // is decoded as on_event() decodes it through decode_fast_sync_read_reply(), without framing it again and
  // without that function's second pass over every byte for the servos' running CRCs, which on_event() does
  // not use (the packet CRC covers the same bytes). Anything else (short, longer, another header, a bad CRC)
  // takes no bytes and goes through the receiver. Returns the bytes taken.
  std::size_t take_fast_reply_in_place(std::size_t at, std::size_t n, ArmFeedback& out,
                                       std::size_t& answered) {
    const std::size_t size = fast_reply_prefix_.packet_size;
    if (n - at < size) return 0;
    const std::uint8_t* p = rx_buffer_.data() + at;
    if (!rx_.accept_whole_packet(std::span<const std::uint8_t>(p, size), fast_reply_prefix_)) return 0;
    answered += store_fast_reply(p, out);
    return size;
  }

  // The servos' parts of a whole, CRC-checked Fast Sync Read reply of the expected size, in request order:
  // ERR, ID, data, then the running CRC (none after the last: the packet CRC). Any ID out of place rejects
  // the whole reply, as decode_fast_sync_read_reply() does; an error in one part rejects that servo only.
  // Returns the number of servos newly answered.
  std::size_t store_fast_reply(const std::uint8_t* p, ArmFeedback& out) {
    constexpr std::size_t kDataBytes = xm::kPresentFeedbackBlock.size_bytes;
    constexpr std::size_t kStride = 2 + kDataBytes + kCrcBytes;
    const std::uint8_t* part = p + kInstructionIndex + 1;
    for (std::size_t i = 0; i < asked_; ++i)
      if (part[i * kStride + 1] != ids_[i]) return 0;
    std::size_t n = 0;
    for (std::size_t i = 0; i < asked_; ++i, part += kStride)
      n += store(i, part[0], std::span<const std::uint8_t>(part + 2, kDataBytes), out);
    return n;
  }

  // Whether FF FF FD starts at one of positions 8-15 of a feedback reply (so that a stuffed FD could follow
  // it at 11-18).
  static bool has_stuffing_pattern(const std::uint8_t* p) {
    for (std::size_t k = kInstructionIndex + 1; k + 3 < kSyncReplyBytes - kCrcBytes + 1; ++k)
      if (p[k] == 0xFF && p[k + 1] == 0xFF && p[k + 2] == 0xFD) return true;
    return false;
  }

  // Whether ERR or the 10 data bytes of a feedback reply (positions 8-18) hold an FD: three 32-bit words
  // XORed with FD FD FD FD, each tested for a zero byte ((x - 0x01..) & ~x & 0x80..: nonzero exactly when
  // some byte of x is zero), the CRC's byte at position 19 forced nonzero.
  static bool has_fd_after_err(const std::uint8_t* p) {
    constexpr std::size_t kErrIndex = kInstructionIndex + 1;
    static_assert(kErrIndex + 1 + xm::kPresentFeedbackBlock.size_bytes == 19);
    constexpr std::uint32_t kFd = 0xFDFDFDFDu;
    constexpr std::uint32_t kCrcByte = 0xFF000000u;  // position 19, the top byte of the third word
    auto word = [p](std::size_t at) { return load_u32_le(std::span<const std::uint8_t, 4>(p + at, 4)); };
    auto zero_byte = [](std::uint32_t x) { return ((x - 0x01010101u) & ~x & 0x80808080u) != 0; };
    return zero_byte(word(kErrIndex) ^ kFd) || zero_byte(word(kErrIndex + 4) ^ kFd) ||
           zero_byte((word(kErrIndex + 8) ^ kFd) | kCrcByte);
  }

  // Returns the number of servos this event newly answered for.
  std::size_t on_event(RxEvent e, const Receiver& r, ArmFeedback& out) {
    if (e != RxEvent::kPacketReady) return 0;
    const std::size_t data_bytes = xm::kPresentFeedbackBlock.size_bytes;
    if (mode_ == ReadMode::kFastSyncRead) {
      std::array<FastReadEntry, kMaxArmServos> entries{};
      const Result res = decode_fast_sync_read_reply(
          r.packet(), std::span<const std::uint8_t>(ids_.data(), asked_),
          static_cast<std::uint16_t>(data_bytes), std::span<FastReadEntry>(entries.data(), asked_));
      if (res != Result::kOk) return 0;
      std::size_t n = 0;
      for (std::size_t i = 0; i < asked_; ++i) n += store(i, entries[i].error, entries[i].data, out);
      return n;
    }
    // The common case, read in place: a reply of exactly the block's size with no FD in its body, so nothing
    // in it was stuffed. The receiver has checked its header, ID, LEN and CRC; the fields sit at fixed
    // offsets. Anything else (stuffing, an error reply with no data, another length) is decoded in full
    // below. At nine replies a tick this saves ~2000 instructions (2026-12-12).
    const std::span<const std::uint8_t> p = r.packet();
    constexpr std::size_t kErrIndex = kInstructionIndex + 1;
    if (p.size() == kErrIndex + 1 + data_bytes + kCrcBytes &&
        p[kInstructionIndex] == static_cast<std::uint8_t>(Instruction::kStatus) &&
        p[kIdIndex] != kBroadcastId &&
        std::find(p.begin() + kErrIndex, p.end() - kCrcBytes, 0xFD) == p.end() - kCrcBytes) {
      return store_reply(p[kIdIndex], p[kErrIndex], p.subspan(kErrIndex + 1, data_bytes), out);
    }
    StatusPacket status;
    // The receiver checked this packet's CRC as it arrived.
    if (decode_status(p, params_, status, CrcCheck::kAlreadyVerified) != Result::kOk) return 0;
    return store_reply(status.id, status.error, status.params, out);
  }

  // The status of servo `id` into its slot.
  std::size_t store_reply(std::uint8_t id, std::uint8_t error, std::span<const std::uint8_t> data,
                          ArmFeedback& out) {
    // The servos answer in the order of the request: look where the last answer's successor is first.
    for (std::size_t k = 0, i = next_reply_; k < asked_; ++k, i = i + 1 == asked_ ? 0 : i + 1) {
      if (ids_[i] == id && !out.servos[i].valid) {
        next_reply_ = i + 1 == asked_ ? 0 : i + 1;
        return store(i, error, data, out);
      }
    }
    return 0;  // a servo we did not ask, or an answer twice (a duplicated reply is ignored)
  }

  std::size_t store(std::size_t i, std::uint8_t error, std::span<const std::uint8_t> data, ArmFeedback& out) {
    if (data.size() != xm::kPresentFeedbackBlock.size_bytes || error_number(error) != ErrorNumber::kNone)
      return 0;
    if (out.servos[i].valid) return 0;
    // Present Current (2), Velocity (4), Position (4): the size was checked above.
    const std::uint32_t c = load_u16_le(data.subspan<0, 2>());
    const std::uint32_t v = load_u32_le(data.subspan<2, 4>());
    const std::uint32_t p = load_u32_le(data.subspan<6, 4>());
    ServoFeedback& s = out.servos[i];
    s.current_lsb = static_cast<std::int16_t>(sign_extend(c, 2));
    s.velocity_lsb = sign_extend(v, 4);
    s.position_ticks = sign_extend(p, 4);
    s.servo_error = error;
    s.valid = true;
    return 1;
  }

  Bus& bus_;
  Clock& clock_;
  std::array<std::uint8_t, kMaxArmServos> ids_{};
  std::size_t count_ = 0;
  std::size_t asked_ = 0;                    // the servos this read asks: the first asked_ of ids_
  std::size_t next_reply_ = 0;               // where on_event() looks first for the servo that answered
  ReadMode mode_ = ReadMode::kFastSyncRead;  // this read's (a probe is a Sync Read)
  std::uint32_t timeout_ns_ = 0;
  std::uint32_t vanish_after_ = 5;
  std::array<std::uint8_t, 64> read_request_{};
  std::size_t read_request_size_ = 0;
  std::uint32_t request_wire_ns_ = 0;  // the read request's time on the wire, 10 bits a byte
  std::size_t expected_reply_bytes_ = 0;
  std::array<std::uint8_t, 256> rx_buffer_{};  // a 12-servo Sync Read reply is 252 bytes unstuffed
  std::array<std::uint8_t, 64> params_{};
  std::array<std::uint8_t, 128> write_buffer_{};
  std::size_t write_template_size_ = 0;  // 0: no template, encode each write in full
  std::uint16_t write_crc_prefix_ = 0;
  std::array<std::uint32_t, kMaxArmServos> misses_{};
  std::array<Receiver::PacketPrefix, kMaxArmServos> reply_prefixes_{};  // servo i's Sync Read reply
  Receiver::PacketPrefix fast_reply_prefix_{};  // the combined Fast Sync Read reply (Fast Sync Read only)
  Receiver rx_{};
  ArmBusStatistics stats_{};
  // The search for a silent extra servo (kept after the fields the normal tick reads).
  Fallback fallback_ = Fallback::kOff;
  bool fallback_enabled_ = false;
  std::uint16_t extra_mask_ = 0;    // the servos after the required ones
  std::uint16_t dropped_mask_ = 0;  // extra_mask_ while they are dropped
  std::uint32_t failed_reads_ = 0;
  std::uint32_t check_after_ = 3;
  std::uint32_t probe_every_ = 20;
  std::uint32_t ticks_to_probe_ = 0;
  ReadPlan plan_all_{};
  ReadPlan plan_required_{};
  ReadPlan plan_probe_{};
};

}  // namespace airec::dxl
