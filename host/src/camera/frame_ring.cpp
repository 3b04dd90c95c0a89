#include "camera/frame_ring.hpp"

#include <algorithm>
#include <array>
#include <cstring>
#include <limits>

namespace airec::host::camera {

FrameMatch match_nearest_frame(std::span<const FrameStamp> stamps, std::int64_t sample_ns,
                               std::int64_t max_offset_ns) {
  FrameMatch best;
  bool found = false;
  std::uint64_t best_distance = std::numeric_limits<std::uint64_t>::max();
  for (std::size_t i = 0; i < stamps.size(); ++i) {
    if (!stamps[i].valid) continue;
    const std::int64_t offset = stamps[i].timestamp_ns - sample_ns;
    const std::uint64_t distance =
        offset < 0 ? static_cast<std::uint64_t>(-(offset + 1)) + 1 : static_cast<std::uint64_t>(offset);
    // Strictly nearer wins; at equal distance the earlier frame (the tie's negative offset) wins.
    if (!found || distance < best_distance ||
        (distance == best_distance && stamps[i].timestamp_ns < best.timestamp_ns)) {
      found = true;
      best_distance = distance;
      best.index = i;
      best.offset_ns = offset;
      best.sequence = stamps[i].sequence;
      best.timestamp_ns = stamps[i].timestamp_ns;
    }
  }
  if (!found) return FrameMatch{};
  best.status = max_offset_ns >= 0 && best_distance <= static_cast<std::uint64_t>(max_offset_ns)
                    ? MatchStatus::kMatched
                    : MatchStatus::kTooFar;
  return best;
}

FrameRing::FrameRing(std::size_t slot_count, int width_px, int height_px)
    : width_px_(width_px),
      height_px_(height_px),
      frame_bytes_(static_cast<std::size_t>(width_px > 0 ? width_px : 0) *
                   static_cast<std::size_t>(height_px > 0 ? height_px : 0) * 3) {
  slot_count = std::clamp<std::size_t>(slot_count, 3, kMaxSlots);
  for (std::size_t i = 0; i < slot_count; ++i) {
    auto slot = std::make_unique<Slot>();
    slot->image.assign(frame_bytes_, 0);
    slots_.push_back(std::move(slot));
  }
}

std::span<std::uint8_t> FrameRing::begin_write() {
  // Empty slots first, then the oldest frame.
  std::array<Slot*, kMaxSlots> order{};
  std::size_t n = 0;
  for (auto& s : slots_) order[n++] = s.get();
  std::sort(order.begin(), order.begin() + static_cast<std::ptrdiff_t>(n), [](const Slot* a, const Slot* b) {
    const bool av = a->valid.load(std::memory_order_relaxed), bv = b->valid.load(std::memory_order_relaxed);
    if (av != bv) return !av;
    return a->written.load(std::memory_order_relaxed) < b->written.load(std::memory_order_relaxed);
  });
  for (std::size_t i = 0; i < n; ++i) {
    if (!order[i]->lock.try_lock()) continue;
    order[i]->valid.store(false, std::memory_order_release);
    writing_ = order[i];
    return writing_->image;
  }
  return {};
}

void FrameRing::end_write(std::int64_t timestamp_ns, std::uint32_t sequence) {
  if (writing_ == nullptr) return;
  writing_->timestamp_ns.store(timestamp_ns, std::memory_order_relaxed);
  writing_->sequence.store(sequence, std::memory_order_relaxed);
  writing_->written.store(++writes_, std::memory_order_relaxed);
  writing_->valid.store(true, std::memory_order_release);
  writing_->lock.unlock();
  writing_ = nullptr;
}

void FrameRing::stamps(std::span<FrameStamp> out) const {
  for (std::size_t i = 0; i < out.size() && i < slots_.size(); ++i) {
    const Slot& s = *slots_[i];
    FrameStamp st;
    st.valid = s.valid.load(std::memory_order_acquire);
    st.timestamp_ns = s.timestamp_ns.load(std::memory_order_relaxed);
    st.sequence = s.sequence.load(std::memory_order_relaxed);
    // A slot rewritten during these loads is caught by copy_frame's check under the lock.
    out[i] = st;
  }
}

bool FrameRing::copy_frame(std::size_t index, std::uint32_t sequence, std::span<std::uint8_t> rgb_out) const {
  if (index >= slots_.size() || rgb_out.size() < frame_bytes_) return false;
  const Slot& s = *slots_[index];
  if (!s.lock.try_lock()) return false;
  const bool same =
      s.valid.load(std::memory_order_acquire) && s.sequence.load(std::memory_order_relaxed) == sequence;
  if (same) std::memcpy(rgb_out.data(), s.image.data(), frame_bytes_);
  s.lock.unlock();
  return same;
}

FrameMatch FrameRing::copy_nearest(std::int64_t sample_ns, std::int64_t max_offset_ns,
                                   std::span<std::uint8_t> rgb_out) const {
  std::array<FrameStamp, kMaxSlots> snapshot{};
  const std::span<FrameStamp> view(snapshot.data(), slots_.size());
  for (int attempt = 0; attempt < 2; ++attempt) {
    stamps(view);
    const FrameMatch m = match_nearest_frame(view, sample_ns, max_offset_ns);
    if (m.status != MatchStatus::kMatched) return m;
    if (copy_frame(m.index, m.sequence, rgb_out)) return m;
  }
  return FrameMatch{};
}

FrameMatch FrameRing::copy_latest(std::span<std::uint8_t> rgb_out) const {
  std::array<FrameStamp, kMaxSlots> snapshot{};
  const std::span<FrameStamp> view(snapshot.data(), slots_.size());
  for (int attempt = 0; attempt < 2; ++attempt) {
    stamps(view);
    FrameMatch m = match_nearest_frame(view, std::numeric_limits<std::int64_t>::max(),
                                       std::numeric_limits<std::int64_t>::max());
    if (m.status == MatchStatus::kNoFrame) return m;
    if (copy_frame(m.index, m.sequence, rgb_out)) {
      m.status = MatchStatus::kMatched;
      m.offset_ns = 0;
      return m;
    }
  }
  return FrameMatch{};
}

}  // namespace airec::host::camera
