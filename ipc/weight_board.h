// weight_board.h — the weights segment: a few versioned buffers of the actor-side parameters. The learner
// (one publisher) writes the buffer after the newest under a seqlock and then publishes (version, buffer); it
// never waits for readers. A reader copies the newest buffer and keeps it only if the buffer's sequence word did
// not move during the copy; otherwise it retries a few times and then keeps its last good copy.
#pragma once

#include <atomic>
#include <cstdint>
#include <span>
#include <string>
#include <vector>

#include "ipc/segment.h"

namespace rcac::ipc {

inline constexpr uint32_t kWeightsLayoutVersion = 2;  // 2: each buffer carries the stamp of its weights

struct alignas(64) BoardHeader {
  uint64_t floats;
  uint32_t buffers;
  uint32_t keep_first;  // 1: buffer 0 keeps the first publication for good (later ones cycle over the others)
  uint64_t buffer_stride;  // bytes from one buffer's header to the next
  char pad1[40];
  std::atomic<uint64_t> latest;  // (version << 8) | buffer index; 0 = nothing published
  char pad2[56];
};
static_assert(sizeof(BoardHeader) == 128);

struct alignas(64) BufferHeader {
  std::atomic<uint64_t> seq;  // odd while being written
  std::atomic<uint64_t> version;
  std::atomic<uint64_t> stamp_agent_steps, stamp_updates;  // WeightStamp, under the same sequence word
  char pad[32];
};
static_assert(sizeof(BufferHeader) == 64);
static_assert(std::atomic<uint64_t>::is_always_lock_free);

// When the published weights were made: the run's agent steps (all ranks) at the update that produced them, and the
// updates they include. An evaluation of these weights belongs at these env steps, not at the moment it ran.
struct WeightStamp {
  uint64_t agent_steps = 0, updates = 0;
};

// A run's weights board (rcac-launch makes it, the learner and the actors attach): buffer 0 keeps the first
// publication, three cycle.
inline constexpr uint32_t kRunWeightBuffers = 4;

struct BoardConfig {
  std::string run_id;
  uint64_t config_hash = 0;
  uint64_t floats = 0;
  uint32_t buffers = 3;
  SegmentKind kind = SegmentKind::kWeights;  // kGallery: the learner's reconstructions (ipc/gallery.h)
  // Buffer 0 keeps the first publication (a run's starting weights) readable for the whole run (read_first); the
  // later ones cycle over the other buffers (at least 3 in all).
  bool keep_first = false;
};

class WeightBoard {
 public:
  static WeightBoard create(const BoardConfig& c);
  static WeightBoard attach(const BoardConfig& c, Access access);
  // For inspectors: the sizes come from the segment itself (everything else is verified as usual).
  static WeightBoard attach_any(const std::string& run_id, SegmentKind kind, Access access);
  static SegmentSpec spec(const BoardConfig& c);
  WeightBoard(WeightBoard&& o) noexcept : seg_(std::move(o.seg_)), header_(o.header_), torn_(o.torn_.load()) {}

  // Publisher: copies `params` (floats() of them) into the next buffer and publishes `version` (> 0, increasing)
  // with its stamp.
  void publish(std::span<const float> params, uint64_t version, WeightStamp stamp = {});
  // Reader: if a version newer than `have` is published, copies it into `out` and returns its version; returns
  // `have` when nothing newer is there or every attempt was torn, in which case `out` holds garbage: use
  // WeightSnapshot, which copies into scratch and keeps the last good copy.
  // `stamp` (optional) receives the copied version's stamp.
  uint64_t read(std::span<float> out, uint64_t have, int attempts = 4, WeightStamp* stamp = nullptr) const;
  // The first publication, where the board keeps it (BoardConfig::keep_first): its version (0: none, or torn
  // `attempts` times) into `out` and `stamp`.
  uint64_t read_first(std::span<float> out, WeightStamp* stamp = nullptr, int attempts = 4) const;
  uint64_t latest_version() const { return header_->latest.load(std::memory_order_acquire) >> 8; }
  uint64_t floats() const { return header_->floats; }
  uint64_t torn_reads() const { return torn_.load(std::memory_order_relaxed); }
  Segment& segment() { return seg_; }

 private:
  explicit WeightBoard(Segment seg);
  BufferHeader* buffer(uint32_t b) const {
    return reinterpret_cast<BufferHeader*>(reinterpret_cast<char*>(header_) + sizeof(BoardHeader) +
                                           b * header_->buffer_stride);
  }
  uint64_t copy_buffer(const BufferHeader* buf, std::span<float> out, WeightStamp* stamp) const;
  Segment seg_;
  BoardHeader* header_;
  mutable std::atomic<uint64_t> torn_{0};
};

// An actor's local copy: refresh() replaces it only with a complete newer version.
class WeightSnapshot {
 public:
  explicit WeightSnapshot(const WeightBoard& board);
  bool refresh();  // true if a newer complete version was copied
  bool take_first();  // replaces the copy with the board's kept first publication (read_first); false: none
  std::span<const float> weights() const { return good_; }
  uint64_t version() const { return version_; }
  WeightStamp stamp() const { return stamp_; }  // of the copy held (zeros before the first)

 private:
  const WeightBoard& board_;
  std::vector<float> good_, scratch_;
  uint64_t version_ = 0;
  WeightStamp stamp_;
};

}  // namespace rcac::ipc
