// weight_board.cpp — seqlock publish/read over the board's buffers (memory orders as in replay.cpp).
#include "ipc/weight_board.h"

#include <stdexcept>

#include "ipc/shm_copy.h"

namespace rcac::ipc {

SegmentSpec WeightBoard::spec(const BoardConfig& c) {
  SegmentSpec s;
  s.run_id = c.run_id;
  s.kind = c.kind;
  s.layout_version = kWeightsLayoutVersion;
  s.config_hash = c.config_hash;
  const uint64_t stride = round_up64(sizeof(BufferHeader) + c.floats * sizeof(float));
  s.record_sizes = {c.floats, c.buffers, stride, sizeof(BoardHeader), sizeof(BufferHeader), 0};
  s.payload_bytes = sizeof(BoardHeader) + c.buffers * stride;
  return s;
}

WeightBoard::WeightBoard(Segment seg) : seg_(std::move(seg)), header_(static_cast<BoardHeader*>(seg_.payload())) {}

WeightBoard WeightBoard::create(const BoardConfig& c) {
  if (c.buffers < 2 || c.buffers > 255) throw SegmentError(SegmentError::Code::kSize, "weight buffers must be 2..255");
  if (c.keep_first && c.buffers < 3)
    throw SegmentError(SegmentError::Code::kSize, "a board that keeps its first publication needs 3 buffers or more");
  if (c.floats == 0) throw SegmentError(SegmentError::Code::kSize, "weight board needs a non-zero size");
  Segment seg = Segment::create(spec(c));
  auto* h = static_cast<BoardHeader*>(seg.payload());
  h->floats = c.floats;
  h->buffers = c.buffers;
  h->buffer_stride = spec(c).record_sizes[2];
  h->keep_first = c.keep_first ? 1 : 0;
  seg.mark_ready();
  return WeightBoard(std::move(seg));
}

WeightBoard WeightBoard::attach(const BoardConfig& c, Access access) {
  return WeightBoard(Segment::attach(spec(c), access));
}

WeightBoard WeightBoard::attach_any(const std::string& run_id, SegmentKind kind, Access access) {
  Segment probe = Segment::open_any(run_id, kind, Access::kReadOnly);
  BoardConfig c;
  c.run_id = run_id;
  c.kind = kind;
  c.config_hash = probe.header().config_hash;
  c.floats = probe.header().record_sizes[0];
  c.buffers = static_cast<uint32_t>(probe.header().record_sizes[1]);
  return attach(c, access);
}

void WeightBoard::publish(std::span<const float> params, uint64_t version, WeightStamp stamp) {
  if (params.size() != header_->floats) throw std::invalid_argument("WeightBoard::publish: wrong parameter count");
  const uint64_t latest = header_->latest.load(std::memory_order_relaxed);
  // The next buffer after the newest; with keep_first, buffer 0 holds the first publication and the rest cycle
  // over 1 .. buffers − 1.
  const uint32_t at = static_cast<uint32_t>(latest & 0xff);
  const uint32_t b = latest == 0            ? 0
                     : header_->keep_first ? 1 + at % (header_->buffers - 1)
                                           : (at + 1) % header_->buffers;
  BufferHeader* buf = buffer(b);
  // A publisher killed mid-write leaves this word odd: round up to even first, so odd always means "being written".
  const uint64_t seq = (buf->seq.load(std::memory_order_relaxed) + 1) & ~uint64_t{1};
  buf->seq.store(seq + 1, std::memory_order_relaxed);  // odd: being written
  std::atomic_thread_fence(std::memory_order_release);
  buf->version.store(version, std::memory_order_relaxed);
  buf->stamp_agent_steps.store(stamp.agent_steps, std::memory_order_relaxed);
  buf->stamp_updates.store(stamp.updates, std::memory_order_relaxed);
  shm_store_bytes(buf + 1, params.data(), params.size_bytes());
  buf->seq.store(seq + 2, std::memory_order_release);  // even: complete
  header_->latest.store((version << 8) | b, std::memory_order_release);
}

// One copy of a buffer under its sequence word: the version copied (its stamp into `stamp`), or 0 when the buffer
// was being written or changed during the copy (counted as torn).
uint64_t WeightBoard::copy_buffer(const BufferHeader* buf, std::span<float> out, WeightStamp* stamp) const {
  const uint64_t s1 = buf->seq.load(std::memory_order_acquire);
  if (s1 & 1) {
    torn_.fetch_add(1, std::memory_order_relaxed);
    return 0;
  }
  const uint64_t v = buf->version.load(std::memory_order_relaxed);
  const WeightStamp st{buf->stamp_agent_steps.load(std::memory_order_relaxed),
                       buf->stamp_updates.load(std::memory_order_relaxed)};
  shm_load_bytes(out.data(), buf + 1, out.size_bytes());
  std::atomic_thread_fence(std::memory_order_acquire);
  if (buf->seq.load(std::memory_order_relaxed) != s1) {
    torn_.fetch_add(1, std::memory_order_relaxed);
    return 0;
  }
  if (stamp) *stamp = st;
  return v;
}

uint64_t WeightBoard::read_first(std::span<float> out, WeightStamp* stamp, int attempts) const {
  if (out.size() != header_->floats) throw std::invalid_argument("WeightBoard::read_first: wrong parameter count");
  if (!header_->keep_first) return 0;
  for (int a = 0; a < attempts; ++a) {
    if (buffer(0)->seq.load(std::memory_order_acquire) == 0) return 0;  // nothing published yet
    if (const uint64_t v = copy_buffer(buffer(0), out, stamp)) return v;
  }
  return 0;
}

uint64_t WeightBoard::read(std::span<float> out, uint64_t have, int attempts, WeightStamp* stamp) const {
  if (out.size() != header_->floats) throw std::invalid_argument("WeightBoard::read: wrong parameter count");
  for (int a = 0; a < attempts; ++a) {
    const uint64_t latest = header_->latest.load(std::memory_order_acquire);
    const uint64_t version = latest >> 8;
    if (version == 0 || version <= have) return have;
    // A complete copy is one version: `version`, the one `latest` named, or a newer one the publisher put into the
    // same buffer since (it laps the buffers while a reader is slow). Both are good; an older one is not.
    WeightStamp st;
    const uint64_t v = copy_buffer(buffer(static_cast<uint32_t>(latest & 0xff)), out, &st);
    if (v >= version) {
      if (stamp) *stamp = st;
      return v;
    }
    if (v != 0) torn_.fetch_add(1, std::memory_order_relaxed);
  }
  return have;
}

}  // namespace rcac::ipc

namespace rcac::ipc {

WeightSnapshot::WeightSnapshot(const WeightBoard& board)
    : board_(board), good_(board.floats(), 0.0f), scratch_(board.floats(), 0.0f) {}

bool WeightSnapshot::refresh() {
  WeightStamp st;
  const uint64_t got = board_.read(scratch_, version_, 4, &st);
  if (got == version_) return false;
  good_.swap(scratch_);
  version_ = got, stamp_ = st;
  return true;
}

bool WeightSnapshot::take_first() {
  WeightStamp st;
  const uint64_t got = board_.read_first(scratch_, &st);
  if (got == 0) return false;
  good_.swap(scratch_);
  version_ = got, stamp_ = st;
  return true;
}

}  // namespace rcac::ipc
