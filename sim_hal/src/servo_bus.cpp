#include "airec/sim/servo_bus.hpp"

#include <algorithm>
#include <limits>

#include "airec/dxl/endian.hpp"
#include "airec/dxl/packet.hpp"
#include "splitmix64.hpp"

namespace airec::sim {

namespace {

constexpr std::uint64_t kBitsPerByte = 10;  // 8N1: start + 8 data + stop
constexpr std::uint64_t kNsPerSecond = 1'000'000'000;
// Status packet bytes before ERR (header, ID, LEN, INST): a corrupted byte is picked after them, so the host
// sees a CRC mismatch rather than a lost header (both are detected; one kind keeps the counters comparable).
constexpr std::size_t kStatusHeaderBytes = 8;
constexpr std::size_t kScheduleCapacity = 8192;
constexpr std::size_t kMaxListedServos = 256;

struct SequencedAnswer {
  std::size_t line;
  const ServoAnswer* answer;
};

}  // namespace

SimServoBus::SimServoBus(World& world, const SimServoBusConfig& config) : world_(world), config_(config) {
  schedule_.reserve(kScheduleCapacity);
  garbled_scratch_.reserve(kScheduleCapacity);
  fast_read_slots_.reserve(kMaxListedServos);
}

std::size_t SimServoBus::attach(SimServo& servo, const FaultConfig& faults) {
  const std::size_t index = lines_.size();
  // Each servo its own stream, so adding a servo or a knob elsewhere does not change this one's faults.
  const std::uint64_t stream = config_.fault_seed ^ (0xD1B54A32D192ED03ull * (index + 1));
  lines_.push_back(Line{&servo, faults, FaultCounters{}, stream, world_.now_ns(), false});
  return index;
}

void SimServoBus::set_faults(std::size_t servo_index, const FaultConfig& faults) {
  lines_.at(servo_index).faults = faults;
}

FaultCounters SimServoBus::total_fault_counters() const {
  FaultCounters total;
  for (const Line& line : lines_) {
    total.answers += line.counters.answers;
    total.dropped += line.counters.dropped;
    total.corrupted += line.counters.corrupted;
    total.late += line.counters.late;
    total.duplicated += line.counters.duplicated;
    total.unheard_vanished += line.counters.unheard_vanished;
    total.unheard_baud_mismatch += line.counters.unheard_baud_mismatch;
    total.stalled_in_sequence += line.counters.stalled_in_sequence;
  }
  return total;
}

std::uint64_t SimServoBus::wire_time_ns(std::size_t bytes) const {
  if (config_.baud_rate_bps == 0) return 0;
  const std::uint64_t bit_ns = static_cast<std::uint64_t>(bytes) * kBitsPerByte * kNsPerSecond;
  return (bit_ns + config_.baud_rate_bps - 1) / config_.baud_rate_bps;
}

// Always six draws per answer, whatever the knobs: the stream position then depends only on how many answers
// the servo gave, so turning one fault on does not reshuffle the others.
SimServoBus::FaultDraw SimServoBus::draw_faults(Line& line) {
  FaultDraw d;
  const FaultConfig& f = line.faults;
  d.drop = unit_interval(splitmix64(line.rng_state)) < f.drop_probability;
  d.corrupt = unit_interval(splitmix64(line.rng_state)) < f.corrupt_probability;
  d.late = unit_interval(splitmix64(line.rng_state)) < f.late_probability;
  d.duplicate = unit_interval(splitmix64(line.rng_state)) < f.duplicate_probability;
  d.corrupt_pick = splitmix64(line.rng_state);
  d.corrupt_mask = static_cast<std::uint8_t>(1u + splitmix64(line.rng_state) % 255u);  // never 0
  return d;
}

void SimServoBus::push_byte(std::uint64_t arrival_ns, std::uint8_t value, std::uint32_t talker) {
  schedule_.push_back(ScheduledByte{arrival_ns, value, talker});
}

std::uint64_t SimServoBus::emit(Line& line, std::span<const std::uint8_t> bytes, std::size_t corruptible_from,
                                std::uint64_t start_ns) {
  ++line.counters.answers;
  const FaultDraw d = draw_faults(line);
  const bool drop = d.drop;
  const bool corrupt = !drop && d.corrupt && bytes.size() > corruptible_from;
  const bool late = !drop && d.late;
  const bool duplicate = !drop && d.duplicate;
  line.counters.dropped += drop ? 1 : 0;
  line.counters.corrupted += corrupt ? 1 : 0;
  line.counters.late += late ? 1 : 0;
  line.counters.duplicated += duplicate ? 1 : 0;
  if (late) start_ns += line.faults.late_extra_ns;
  const std::size_t corrupt_index =
      corrupt
          ? corruptible_from + static_cast<std::size_t>(d.corrupt_pick % (bytes.size() - corruptible_from))
          : 0;

  const std::uint32_t talker = next_talker_++;
  std::uint64_t t = start_ns;
  for (int copy = 0; copy < (duplicate ? 2 : 1); ++copy) {
    for (std::size_t i = 0; i < bytes.size(); ++i) {
      std::uint8_t value = bytes[i];
      if (corrupt && copy == 0 && i == corrupt_index) value ^= d.corrupt_mask;
      // A dropped answer still occupies the line (the servo sent it); only the host never gets it.
      if (!drop) push_byte(t + byte_end_offset_ns(i), value, talker);
    }
    t += wire_time_ns(bytes.size());
  }
  if (wire_log_ != nullptr) {
    // Logged as put on the line (what the host gets, faults included), in the order the servos talk.
    const std::size_t pushed = drop ? 0 : bytes.size() * (duplicate ? 2u : 1u);
    for (std::size_t j = schedule_.size() - pushed; j < schedule_.size(); ++j)
      wire_log_->push_back(WireEvent{schedule_[j].arrival_ns, false, schedule_[j].value});
  }
  if (line.faults.vanish_after_answers > 0 && line.counters.answers >= line.faults.vanish_after_answers)
    line.vanished = true;
  return t;
}

void SimServoBus::note_request(std::span<const std::uint8_t> tx) {
  fast_read_slots_.clear();
  request_receiver_.reset(true);
  request_receiver_.feed(tx, [this](dxl::RxEvent event, const dxl::Receiver& rx) {
    if (event != dxl::RxEvent::kPacketReady) return;
    dxl::InstructionPacket packet;
    if (dxl::decode_instruction(rx.packet(), request_params_, packet) != dxl::Result::kOk) return;
    const std::span<const std::uint8_t> p = packet.params;
    if (packet.instruction == static_cast<std::uint8_t>(dxl::Instruction::kFastSyncRead) && p.size() >= 5) {
      fast_read_slots_.clear();
      const std::uint16_t length = dxl::load_u16_le(p.subspan(2).first<2>());
      for (std::size_t i = 4; i < p.size(); ++i) fast_read_slots_.push_back(FastReadSlot{p[i], length});
    } else if (packet.instruction == static_cast<std::uint8_t>(dxl::Instruction::kFastBulkRead) &&
               !p.empty() && p.size() % 5 == 0) {
      fast_read_slots_.clear();
      for (std::size_t i = 0; i < p.size(); i += 5)
        fast_read_slots_.push_back(FastReadSlot{p[i], dxl::load_u16_le(p.subspan(i + 3).first<2>())});
    }
  });
  request_receiver_.reset(true);
}

bool SimServoBus::send(std::span<const std::uint8_t> tx) {
  if (config_.baud_rate_bps == 0) return false;
  if (tx.empty()) return true;
  const std::uint64_t t_start = world_.now_ns();
  const std::uint64_t t_end = t_start + wire_time_ns(tx.size());

  // Half duplex. Answers already under way (a servo that heard the last request sends regardless) stay on
  // the line; any byte of theirs that overlaps our request garbles both: the servos hear noise and the host
  // gets the damaged byte.
  const std::uint64_t byte_ns = wire_time_ns(1);
  bool collided = false;
  for (std::size_t j = read_index_; j < schedule_.size(); ++j) {
    ScheduledByte& b = schedule_[j];
    if (b.arrival_ns > t_start && b.arrival_ns - byte_ns < t_end) {
      b.value = static_cast<std::uint8_t>(b.value ^ 0xFFu);
      collided = true;
      ++stats_.bytes_garbled_by_collision;
    }
  }
  if (collided) ++stats_.collisions;
  // Bytes the host has received already are forgotten; the schedule only grows by what is pending.
  schedule_.erase(schedule_.begin(), schedule_.begin() + static_cast<std::ptrdiff_t>(read_index_));
  read_index_ = 0;

  if (wire_log_ != nullptr) {
    for (std::size_t i = 0; i < tx.size(); ++i)
      wire_log_->push_back(WireEvent{t_start + byte_end_offset_ns(i), true, tx[i]});
  }
  ++stats_.requests;
  stats_.bytes_sent += tx.size();
  world_.advance_to(t_end);

  for (Line& line : lines_) line.servo->clear_answers();
  if (collided) return true;
  note_request(tx);
  for (Line& line : lines_) {
    if (line.vanished || line.faults.vanished) {
      ++line.counters.unheard_vanished;
      continue;
    }
    // A servo at another speed samples garbage and frames nothing; modelled as hearing nothing at all.
    if (line.servo->baud_rate_bps() != config_.baud_rate_bps) {
      ++line.counters.unheard_baud_mismatch;
      continue;
    }
    const std::uint64_t quiet_ns = t_start > line.last_heard_ns ? t_start - line.last_heard_ns : 0;
    const auto quiet_us = static_cast<std::uint32_t>(
        std::min<std::uint64_t>(quiet_ns / 1000u, std::numeric_limits<std::uint32_t>::max()));
    line.servo->hear(tx, quiet_us, t_end);
    line.last_heard_ns = t_end;
  }
  schedule_answers(t_end);
  return true;
}

void SimServoBus::schedule_answers(std::uint64_t request_end_ns) {
  std::array<SequencedAnswer, kMaxListedServos> in_list{};
  std::array<SequencedAnswer, kMaxListedServos> in_id{};
  std::size_t list_count = 0;
  std::size_t id_count = 0;
  bool any_fast = false;

  for (std::size_t i = 0; i < lines_.size(); ++i) {
    Line& line = lines_[i];
    for (const ServoAnswer& answer : line.servo->answers()) {
      if (answer.fast_read_segment) {
        any_fast = true;
      } else if (answer.timing == AnswerTiming::kAfterRequest) {
        emit(line, answer.view(), kStatusHeaderBytes, request_end_ns + line.servo->return_delay_ns());
      } else if (answer.timing == AnswerTiming::kInListOrder && list_count < in_list.size()) {
        in_list[list_count++] = SequencedAnswer{i, &answer};
      } else if (answer.timing == AnswerTiming::kInIdOrder && id_count < in_id.size()) {
        in_id[id_count++] = SequencedAnswer{i, &answer};
      }
    }
  }

  const auto by_position = [](const SequencedAnswer& a, const SequencedAnswer& b) {
    return a.answer->sequence_position < b.answer->sequence_position;
  };
  // Sync/Bulk Read: each servo after the reply of the one listed before it.
  std::sort(in_list.begin(), in_list.begin() + static_cast<std::ptrdiff_t>(list_count), by_position);
  std::uint64_t previous_end_ns = request_end_ns;
  std::uint16_t expected_position = 0;
  bool stalled = false;
  for (std::size_t k = 0; k < list_count; ++k) {
    Line& line = lines_[in_list[k].line];
    const ServoAnswer& answer = *in_list[k].answer;
    if (config_.silent_servo == SilentServoPolicy::kStopAtSilentServo &&
        answer.sequence_position != expected_position)
      stalled = true;
    if (stalled) {
      ++line.counters.stalled_in_sequence;
      continue;
    }
    previous_end_ns =
        emit(line, answer.view(), kStatusHeaderBytes, previous_end_ns + line.servo->return_delay_ns());
    expected_position = static_cast<std::uint16_t>(answer.sequence_position + 1);
  }
  // Broadcast Ping: in ID order, each after the previous reply; absent IDs are simply not there.
  std::sort(in_id.begin(), in_id.begin() + static_cast<std::ptrdiff_t>(id_count), by_position);
  previous_end_ns = request_end_ns;
  for (std::size_t k = 0; k < id_count; ++k) {
    Line& line = lines_[in_id[k].line];
    previous_end_ns = emit(line, in_id[k].answer->view(), kStatusHeaderBytes,
                           previous_end_ns + line.servo->return_delay_ns());
  }
  if (any_fast) schedule_fast_read(request_end_ns);

  // Answers of an earlier request may still be pending: merge by arrival time.
  std::stable_sort(
      schedule_.begin() + static_cast<std::ptrdiff_t>(read_index_), schedule_.end(),
      [](const ScheduledByte& a, const ScheduledByte& b) { return a.arrival_ns < b.arrival_ns; });
  // Two talkers at once: bytes closer than one byte time (the floor, as rounding spaces them by it or 1 ns
  // more).
  const std::uint64_t min_spacing_ns = kBitsPerByte * kNsPerSecond / config_.baud_rate_bps;
  for (std::size_t j = read_index_ + 1; j < schedule_.size(); ++j) {
    if (schedule_[j].arrival_ns - schedule_[j - 1].arrival_ns < min_spacing_ns) ++stats_.overlapping_bytes;
  }
  garble_overlapping_answers();
}

// Half duplex: two servos driving the line at once (two with one ID, a late answer running into the next)
// garble each other. Their UART clocks and Return Delays never line up to the bit, so what the host samples
// is noise even when both send the same bytes: every byte that overlaps a byte of another answer is
// delivered as 0x00 (the line pulled low by the driver that sends a 0 bit wins), which can never form the
// FF FF FD header nor pass a CRC. Bytes outside the overlap arrive as sent, so the host's receiver sees a
// packet cut short or a CRC error, never a valid status packet from either; the next request is unaffected.
void SimServoBus::garble_overlapping_answers() {
  const std::uint64_t min_spacing_ns = kBitsPerByte * kNsPerSecond / config_.baud_rate_bps;
  std::vector<bool>& garbled = garbled_scratch_;
  garbled.assign(schedule_.size(), false);
  for (std::size_t j = read_index_; j < schedule_.size(); ++j) {
    for (std::size_t k = j + 1;
         k < schedule_.size() && schedule_[k].arrival_ns - schedule_[j].arrival_ns < min_spacing_ns; ++k) {
      if (schedule_[k].talker == schedule_[j].talker) continue;
      garbled[j] = true;
      garbled[k] = true;
    }
  }
  for (std::size_t j = read_index_; j < schedule_.size(); ++j) {
    if (!garbled[j]) continue;
    schedule_[j].value = 0x00;
    ++stats_.bytes_garbled_by_overlap;
  }
}

// The combined reply: the first listed servo sends the header (with a LEN covering every listed servo) and
// its part after its Return Delay Time; each next servo appends its part as the previous one ends. A silent
// servo ends the packet there: the host gets a packet shorter than its LEN.
void SimServoBus::schedule_fast_read(std::uint64_t request_end_ns) {
  std::array<SequencedAnswer, kMaxListedServos> by_slot{};
  std::array<bool, kMaxListedServos> present{};
  std::size_t slot_count = fast_read_slots_.size();
  for (std::size_t i = 0; i < lines_.size(); ++i) {
    for (const ServoAnswer& answer : lines_[i].servo->answers()) {
      if (!answer.fast_read_segment || answer.sequence_position >= by_slot.size()) continue;
      by_slot[answer.sequence_position] = SequencedAnswer{i, &answer};
      present[answer.sequence_position] = true;
      // Without a readable request (several packets in one send), the list is what answered.
      if (fast_read_slots_.empty())
        slot_count = std::max<std::size_t>(slot_count, answer.sequence_position + 1u);
    }
  }
  if (slot_count == 0 || slot_count > kMaxListedServos) return;

  static constexpr std::array<std::uint8_t, dxl::kMaxPacketBytes> kZeros{};
  std::array<dxl::FastReadSegment, kMaxListedServos> segments{};
  for (std::size_t k = 0; k < slot_count; ++k) {
    if (present[k]) {
      segments[k] =
          dxl::FastReadSegment{by_slot[k].answer->id, by_slot[k].answer->error, by_slot[k].answer->view()};
    } else if (!fast_read_slots_.empty()) {
      // Placeholder so the parts before the silent servo carry the CRCs the full LEN gives them; never sent.
      const FastReadSlot& slot = fast_read_slots_[k];
      segments[k] =
          dxl::FastReadSegment{slot.id, 0, std::span<const std::uint8_t>(kZeros.data(), slot.length_bytes)};
    } else {
      slot_count = k;
      break;
    }
  }
  if (slot_count == 0) return;
  const dxl::EncodeResult encoded = dxl::encode_fast_read_reply(
      std::span<const dxl::FastReadSegment>(segments.data(), slot_count), fast_reply_);
  if (!encoded.ok()) return;

  std::uint64_t t = request_end_ns;
  std::size_t begin = 0;
  bool stalled = false;
  for (std::size_t k = 0; k < slot_count; ++k) {
    const std::size_t end = (k == 0 ? kStatusHeaderBytes : begin) + 4u + segments[k].data.size();
    if (!present[k]) stalled = true;
    if (stalled) {
      if (present[k]) ++lines_[by_slot[k].line].counters.stalled_in_sequence;
    } else {
      Line& line = lines_[by_slot[k].line];
      if (k == 0) t += line.servo->return_delay_ns();
      const std::span<const std::uint8_t> part(fast_reply_.data() + begin, end - begin);
      t = emit(line, part, k == 0 ? kStatusHeaderBytes : 0, t);
    }
    begin = end;
  }
}

void SimServoBus::flush_input() {
  const std::uint64_t now_ns = world_.now_ns();
  while (read_index_ < schedule_.size() && schedule_[read_index_].arrival_ns <= now_ns) ++read_index_;
}

std::size_t SimServoBus::arrived_bytes() const {
  const std::uint64_t now_ns = world_.now_ns();
  std::size_t i = read_index_;
  while (i < schedule_.size() && schedule_[i].arrival_ns <= now_ns) ++i;
  return i - read_index_;
}

std::size_t SimServoBus::receive(std::span<std::uint8_t> rx, std::uint64_t deadline_ns) {
  const std::uint64_t now_ns = world_.now_ns();
  // Bytes that arrived before the call waited in the UART: they come even when the deadline has passed (a
  // UART or a serial port reads what it holds before it looks at the clock; the ServoBus contract).
  const std::uint64_t take_until_ns = std::max(now_ns, deadline_ns);
  std::size_t n = 0;
  std::uint64_t last_arrival_ns = now_ns;
  while (n < rx.size() && read_index_ < schedule_.size() &&
         schedule_[read_index_].arrival_ns <= take_until_ns) {
    rx[n++] = schedule_[read_index_].value;
    last_arrival_ns = std::max(last_arrival_ns, schedule_[read_index_].arrival_ns);
    ++read_index_;
  }
  stats_.bytes_delivered += n;
  // Filled: time is that of the last byte's arrival. Short: we waited for the whole deadline.
  world_.advance_to(n == rx.size() ? last_arrival_ns : std::max(now_ns, deadline_ns));
  return n;
}

}  // namespace airec::sim
