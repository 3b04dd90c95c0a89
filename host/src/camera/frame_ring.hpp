// The latest frames of one camera, with their capture times, and the matcher that pairs a joint sample with
// the frame nearest to it in time (docs/cameras.md, "Matching").
//
// One writer (the camera's capture thread) and any number of readers (the recorder's producer, a real-time
// thread). Neither ever waits for the other: each slot has a mutex that both sides only try_lock. The writer
// fills the oldest slot it can lock (a reader holds at most one slot, so with 3 or more slots it always finds
// one); a reader that finds its slot locked is being overtaken by the writer and reports the frame as gone.
// Because nobody blocks on a slot's mutex, unlocking never has a waiter to wake: no system call either side.
//
// Memory: every slot's image is allocated by the constructor; nothing allocates afterwards.
#pragma once

#include <atomic>
#include <cstddef>
#include <cstdint>
#include <memory>
#include <mutex>
#include <span>
#include <vector>

namespace airec::host::camera {

// When a frame was captured (CLOCK_MONOTONIC, ns, the bridge samples' clock) and the driver's frame counter.
struct FrameStamp {
  std::int64_t timestamp_ns = 0;
  std::uint32_t sequence = 0;
  bool valid = false;  // false: the slot holds no frame (yet, or it is being rewritten)
};

enum class MatchStatus {
  kMatched,  // a frame within max_offset_ns of the sample
  kNoFrame,  // no frame at all
  kTooFar,   // the nearest frame is more than max_offset_ns away: late or missing for this sample
};

struct FrameMatch {
  MatchStatus status = MatchStatus::kNoFrame;
  std::size_t index = 0;       // into the stamps given to match_nearest_frame (the ring's slot)
  std::int64_t offset_ns = 0;  // frame time − sample time: negative for a frame before the sample
  std::uint32_t sequence = 0;  // of the nearest frame (also when kTooFar)
  std::int64_t timestamp_ns = 0;
};

// The valid stamp nearest to `sample_ns`; a tie (one frame as far before as another after) goes to the
// earlier frame: what the camera saw before the joints were read is what the robot acted on. kTooFar when
// even the nearest is more than `max_offset_ns` away (then index and offset name it, for the counters). Pure.
FrameMatch match_nearest_frame(std::span<const FrameStamp> stamps, std::int64_t sample_ns,
                               std::int64_t max_offset_ns);

class FrameRing {
 public:
  // `slot_count` ≥ 3 (see above; fewer is raised to 3); each slot holds width × height × 3 bytes of RGB24.
  FrameRing(std::size_t slot_count, int width_px, int height_px);

  int width_px() const { return width_px_; }
  int height_px() const { return height_px_; }
  std::size_t frame_bytes() const { return frame_bytes_; }
  std::size_t slot_count() const { return slots_.size(); }

  // Writer (one thread). begin_write locks the slot of the oldest frame it can lock and marks it empty;
  // returns its image to fill, or an empty span if every slot is held by a reader (cannot happen with ≥ 3
  // slots and one reader; then the frame is dropped by the caller). end_write publishes the frame.
  std::span<std::uint8_t> begin_write();
  void end_write(std::int64_t timestamp_ns, std::uint32_t sequence);

  // Readers. The current stamps (slot order), as a snapshot: a slot may change right after.
  void stamps(std::span<FrameStamp> out) const;
  // Copies slot `index`'s image into `rgb_out` if it still holds frame `sequence`; false otherwise (being
  // rewritten or already replaced: the frame is gone). `rgb_out` must hold frame_bytes().
  bool copy_frame(std::size_t index, std::uint32_t sequence, std::span<std::uint8_t> rgb_out) const;
  // The frame nearest to `sample_ns`, copied into `rgb_out` when matched. A frame overtaken between the match
  // and the copy is retried once with the stamps as they are then, else reported as kNoFrame.
  FrameMatch copy_nearest(std::int64_t sample_ns, std::int64_t max_offset_ns,
                          std::span<std::uint8_t> rgb_out) const;
  // The newest frame, copied; kNoFrame if there is none (offset_ns is 0, the stamp says when).
  FrameMatch copy_latest(std::span<std::uint8_t> rgb_out) const;

 private:
  struct Slot {
    mutable std::mutex lock;
    std::atomic<std::int64_t> timestamp_ns{0};
    std::atomic<std::uint32_t> sequence{0};
    std::atomic<bool> valid{false};
    std::atomic<std::uint64_t> written{0};  // the writer's count when it was filled: oldest = smallest
    std::vector<std::uint8_t> image;
  };
  static constexpr std::size_t kMaxSlots = 16;  // the readers' stamp snapshots live on their stack

  int width_px_;
  int height_px_;
  std::size_t frame_bytes_;
  std::vector<std::unique_ptr<Slot>> slots_;
  Slot* writing_ = nullptr;
  std::uint64_t writes_ = 0;
};

}  // namespace airec::host::camera
