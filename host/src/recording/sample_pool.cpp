#include "recording/sample_pool.hpp"

#include <bit>
#include <cstring>
#include <stdexcept>

namespace airec::host::recording {

SamplePool::SamplePool(const EpisodeLayout& layout, std::size_t slot_count) {
  if (slot_count == 0) throw std::invalid_argument("a sample pool needs at least one slot");
  const std::size_t d = layout.joint_names.size();
  const std::size_t leader = static_cast<std::size_t>(layout.leader_channel_count);
  const std::size_t doubles_per_slot = 5 * d + leader;
  std::size_t image_bytes_per_slot = 0;
  for (const auto& c : layout.cameras) image_bytes_per_slot += c.image_bytes();

  slots_.resize(slot_count);
  doubles_.assign(slot_count * doubles_per_slot, 0.0);
  image_bytes_total_ = slot_count * image_bytes_per_slot;
  image_storage_ = std::make_unique<std::uint8_t[]>(image_bytes_total_ ? image_bytes_total_ : 1);
  // Touch every page now, so the first episode's samples do not page-fault on the producer's thread.
  std::memset(image_storage_.get(), 0, image_bytes_total_);
  image_spans_.resize(slot_count * layout.cameras.size());

  for (std::size_t s = 0; s < slot_count; ++s) {
    double* p = doubles_.data() + s * doubles_per_slot;
    RecordingSample& slot = slots_[s];
    slot.qpos = {p, d};
    slot.qvel = {p + d, d};
    slot.effort = {p + 2 * d, d};
    slot.action = {p + 3 * d, d};
    slot.action_raw = {p + 4 * d, d};
    slot.leader_qpos = {p + 5 * d, leader};
    std::uint8_t* image = image_storage_.get() + s * image_bytes_per_slot;
    for (std::size_t c = 0; c < layout.cameras.size(); ++c) {
      image_spans_[s * layout.cameras.size() + c] = {image, layout.cameras[c].image_bytes()};
      image += layout.cameras[c].image_bytes();
    }
    slot.images = {image_spans_.data() + s * layout.cameras.size(), layout.cameras.size()};
  }

  // Capacity of each ring: every slot fits, so commit and release never find their ring full.
  const std::size_t ring = std::bit_ceil(slot_count);
  ring_mask_ = ring - 1;
  free_ring_.assign(ring, 0);
  committed_ring_.assign(ring, 0);
  for (std::size_t s = 0; s < slot_count; ++s) free_ring_[s] = static_cast<std::uint32_t>(s);
  free_head_.store(slot_count);
}

}  // namespace airec::host::recording
