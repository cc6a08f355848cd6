// replay.cpp — lane writing and sampling. Memory orders: the writer's seq stores are relaxed (odd) + claim fence
// (release + sfence: the frame is streamed) before the data and release (even) after it; committed is a release
// store. The sampler loads committed and seq with acquire, the data relaxed (shm_load), then an acquire fence
// before re-reading every seq it relied on.
#include "ipc/replay.h"

#include <unistd.h>

#include <algorithm>
#include <cstddef>
#include <cstring>
#include <sstream>
#include <stdexcept>
#include <vector>

namespace rcac::ipc {

namespace {
uint64_t slots_per_lane(const ReplayConfig& c) { return c.capacity / std::max<uint32_t>(c.lanes, 1); }
uint64_t frame_bytes(const ReplayConfig& c) {
  return c.state_dim ? 4ull * c.state_dim : 3ull * c.height * c.width;
}
uint64_t data_bytes(const ReplayConfig& c) { return frame_bytes(c) + 4ull * c.positions; }
}  // namespace

SegmentSpec Replay::spec(const ReplayConfig& c) {
  SegmentSpec s;
  s.run_id = c.run_id;
  s.kind = SegmentKind::kReplay;
  s.layout_version = kReplayLayoutVersion;
  s.config_hash = c.config_hash;
  s.record_sizes = {replay_slot_bytes(data_bytes(c)), frame_bytes(c), sizeof(SlotMeta) + 4ull * c.positions,
                    sizeof(LaneHeader), c.lanes, slots_per_lane(c)};
  s.payload_bytes = replay_payload_bytes(c.lanes, slots_per_lane(c), data_bytes(c));
  return s;
}

uint64_t Replay::bytes_for(const ReplayConfig& c) { return sizeof(SegmentHeader) + spec(c).payload_bytes; }

Replay::Replay(Segment seg) : seg_(std::move(seg)) {
  char* p = static_cast<char*>(seg_.payload());
  header_ = reinterpret_cast<ReplayHeader*>(p);
  lanes_ = reinterpret_cast<LaneHeader*>(p + sizeof(ReplayHeader));
  slots_ = p + header_->lane_offset;
}

Replay Replay::create(const ReplayConfig& c) {
  if (c.lanes < 1 || c.lanes > 256) throw SegmentError(SegmentError::Code::kSize, "replay lanes must be 1..256");
  if (c.state_dim && c.positions)
    throw SegmentError(SegmentError::Code::kSize, "a state replay keeps no positions besides its state vectors");
  if (c.positions > 64) throw SegmentError(SegmentError::Code::kSize, "replay positions must be 0..64");
  if (c.action_dim < 1 || c.action_dim > kMaxActionDim)
    throw SegmentError(SegmentError::Code::kSize, "action_dim must be 1.." + std::to_string(kMaxActionDim));
  if (slots_per_lane(c) < c.frame_stack + 2)
    throw SegmentError(SegmentError::Code::kSize, "replay capacity too small for " + std::to_string(c.lanes) + " lanes");
  Segment seg = Segment::create(spec(c));
  auto* h = static_cast<ReplayHeader*>(seg.payload());
  h->lanes = c.lanes;
  h->frame_stack = c.frame_stack;
  h->slots_per_lane = slots_per_lane(c);
  h->frame_bytes = frame_bytes(c);
  h->positions = c.state_dim ? 0 : c.positions;
  h->slot_bytes = replay_slot_bytes(data_bytes(c));
  h->height = c.height, h->width = c.width, h->action_dim = c.action_dim, h->state_dim = c.state_dim;
  h->lane_offset = sizeof(ReplayHeader) + c.lanes * sizeof(LaneHeader);
  h->flags = c.checksums ? kReplayChecksums : 0;
  seg.mark_ready();
  return Replay(std::move(seg));
}

Replay Replay::attach(const ReplayConfig& c, Access access) { return Replay(Segment::attach(spec(c), access)); }

Replay Replay::attach_any(const std::string& run_id, uint64_t config_hash, Access access) {
  Segment probe = Segment::open_any(run_id, SegmentKind::kReplay, Access::kReadOnly);
  if (probe.header().layout_version != kReplayLayoutVersion)  // the header below is only read in our layout
    return Replay::attach({run_id, config_hash ? config_hash : probe.header().config_hash}, access);
  const auto* h = static_cast<const ReplayHeader*>(probe.payload());
  ReplayConfig rc;
  rc.run_id = run_id;
  rc.config_hash = config_hash ? config_hash : probe.header().config_hash;
  rc.lanes = h->lanes;
  rc.capacity = h->slots_per_lane * h->lanes;
  rc.height = h->height, rc.width = h->width;
  rc.frame_stack = h->frame_stack;
  rc.action_dim = h->action_dim;
  rc.state_dim = h->state_dim;
  rc.checksums = h->flags & kReplayChecksums;
  rc.positions = h->positions;
  return attach(rc, access);
}

size_t Replay::content_bytes() const {
  return replay_payload_bytes(header_->lanes, header_->slots_per_lane, header_->frame_bytes + 4ull * header_->positions);
}

namespace {
// Slots of a lane that have ever been written: a ring fills from position 0 until it wraps, so the first
// min(committed + 1, slots) positions (+1: a slot claimed past `committed` when the copy was taken).
uint64_t used_slots(const LaneHeader& h, uint64_t slots_per_lane) {
  return std::min<uint64_t>(h.committed.load(std::memory_order_relaxed) + 1, slots_per_lane);
}
}  // namespace

void Replay::copy_out(std::string& out) const {
  const uint64_t sb = header_->slot_bytes, spl = header_->slots_per_lane;
  const char* payload = static_cast<const char*>(seg_.payload());
  // The headers first (each lane's `committed` before any of its slots: a slot copied later can only be newer,
  // which the sampler's sequence check rejects for the indices the copy's `committed` makes candidates).
  std::string head(header_->lane_offset, '\0');
  shm_load(head.data(), payload, header_->lane_offset);
  std::atomic_thread_fence(std::memory_order_acquire);
  const auto* lanes = reinterpret_cast<const LaneHeader*>(head.data() + sizeof(ReplayHeader));
  uint64_t total = 0;
  for (uint32_t l = 0; l < header_->lanes; ++l) total += used_slots(lanes[l], spl);
  out.resize(header_->lane_offset + total * sb);
  std::memcpy(out.data(), head.data(), head.size());
  // Then each lane's written slots, one by one as a sequence-word reader: a slot being written or rewritten while
  // it was copied is tried again, and if it never holds still it goes into the copy as never written (sequence
  // word 0, never sampled).
  char* dst = out.data() + header_->lane_offset;
  for (uint32_t l = 0; l < header_->lanes; ++l)
    for (uint64_t j = 0; j < used_slots(lanes[l], spl); ++j, dst += sb) {
      const auto* src = reinterpret_cast<const SlotMeta*>(slots_ + (l * spl + j) * sb);
      bool whole = false;
      for (int attempt = 0; attempt < 64 && !whole; ++attempt) {
        const uint64_t s1 = src->seq.load(std::memory_order_acquire);
        if (s1 & 1) continue;
        shm_load(dst, src, sb);
        std::atomic_thread_fence(std::memory_order_acquire);
        whole = src->seq.load(std::memory_order_relaxed) == s1;
        if (whole) std::memcpy(dst, &s1, 8);  // the word the bytes were checked against
      }
      if (!whole) std::memset(dst, 0, 8);
    }
  for (uint32_t l = 0; l < header_->lanes; ++l) {  // a process id is not content: the copy is the same every run
    const size_t at = sizeof(ReplayHeader) + l * sizeof(LaneHeader) + offsetof(LaneHeader, writer_pid);
    std::memset(out.data() + at, 0, sizeof(int64_t));
  }
}

void Replay::copy_in(const std::string& in) {
  ReplayHeader theirs;
  if (in.size() < header_->lane_offset)
    throw std::invalid_argument("replay content of " + std::to_string(in.size()) + " bytes: too short for its headers");
  std::memcpy(&theirs, in.data(), sizeof theirs);
  if (std::memcmp(&theirs, header_, sizeof theirs) != 0)
    throw std::invalid_argument("replay content has another layout (lanes, slots, frame size or action size)");
  const uint64_t sb = header_->slot_bytes, spl = header_->slots_per_lane;
  std::vector<LaneHeader> lanes(header_->lanes);
  std::memcpy(static_cast<void*>(lanes.data()), in.data() + sizeof(ReplayHeader), lanes.size() * sizeof(LaneHeader));
  uint64_t total = 0;
  for (const auto& h : lanes) total += used_slots(h, spl);
  // Each lane's written slots (what copy_out writes), or every slot (a copy made before copy_out was compact).
  const bool compact = in.size() == header_->lane_offset + total * sb;
  if (!compact && in.size() != content_bytes())
    throw std::invalid_argument("replay content of " + std::to_string(in.size()) + " bytes, this replay holds " +
                                std::to_string(header_->lane_offset + total * sb) + " (or " +
                                std::to_string(content_bytes()) + " in full)");
  char* payload = static_cast<char*>(seg_.payload());
  shm_store(payload, in.data(), header_->lane_offset);
  if (!compact) {
    shm_store(payload + header_->lane_offset, in.data() + header_->lane_offset, in.size() - header_->lane_offset);
    return;
  }
  const char* src = in.data() + header_->lane_offset;
  static const std::vector<char> zeros(1 << 16, 0);
  for (uint32_t l = 0; l < header_->lanes; ++l) {
    const uint64_t n = used_slots(lanes[l], spl);
    char* lane = slots_ + l * spl * sb;
    shm_store(lane, src, n * sb);
    src += n * sb;
    for (uint64_t at = n * sb; at < spl * sb; at += zeros.size())  // the rest of the lane: never written
      shm_store(lane + at, zeros.data(), std::min<uint64_t>(zeros.size(), spl * sb - at));
  }
}

// ---------------------------------------------------------------- LaneWriter
LaneWriter::LaneWriter(Replay& replay, uint32_t lane) : replay_(replay), lane_(lane) {
  LaneHeader& h = replay_.lane(lane_);
  next_ = h.committed.load(std::memory_order_acquire);
  const uint64_t seq = replay_.slot(lane_, next_)->seq.load(std::memory_order_acquire);
  if (seq == 2 * next_ + 1) h.torn_restarts.fetch_add(1, std::memory_order_relaxed);  // a predecessor died mid-slot
  if (next_ > 0) {  // continue the lane's episode numbering (a restarted writer's episodes stay distinct)
    SlotMeta last{};
    shm_load_after_seq(last, replay_.slot(lane_, next_ - 1));
    episode_ = last.episode;
  }
  h.writer_pid.store(::getpid(), std::memory_order_relaxed);
}

bool LaneWriter::continue_episode() {
  if (next_ == 0) return false;
  SlotMeta last{};
  shm_load_after_seq(last, replay_.slot(lane_, next_ - 1));
  episode_ = last.episode;
  step_ = last.step;
  started_ = true;
  return true;
}

bool LaneWriter::append(const uint8_t* frame, const float* action, float reward, bool first, const float* positions,
                        ActionSource source) {
  if (!started_ && !first) return false;  // a lane's history resumes only at an episode boundary
  started_ = true;
  if (first) {
    ++episode_;
    step_ = 0;
  } else {
    ++step_;
  }
  const ReplayHeader& rh = replay_.header();
  SlotMeta* s = replay_.slot(lane_, next_);
  // Claim: odd sequence word, then a fence so that no data store — the frame's streaming stores included — is
  // seen before it.
  s->seq.store(2 * next_ + 1, std::memory_order_relaxed);
  shm_claim_fence();
  SlotMeta tmp{};
  tmp.episode = episode_;
  tmp.step = step_;
  tmp.flags = (first ? kFirstOfEpisode : 0) | (first ? 0u : static_cast<uint32_t>(source) << kSourceShift);
  tmp.reward = first ? 0.0f : reward;
  if (!first) std::memcpy(tmp.action, action, sizeof(float) * rh.action_dim);
  if (rh.flags & kReplayChecksums)
    tmp.checksum = slot_checksum(reinterpret_cast<const unsigned char*>(&tmp) + 8, frame, rh.frame_bytes);
  shm_store(reinterpret_cast<char*>(s) + 8, reinterpret_cast<const char*>(&tmp) + 8, kMetaBody);
  const size_t whole = rh.frame_bytes / 8 * 8;
  shm_stream_store(Replay::frame_of(s), frame, whole);
  // A frame whose size is not a multiple of 8: its tail through a padded word.
  shm_store_bytes(Replay::frame_of(s) + whole, frame + whole, rh.frame_bytes - whole);
  if (rh.positions) {
    static thread_local std::vector<float> zeros;
    if (!positions) zeros.assign(rh.positions, 0.0f), positions = zeros.data();
    shm_store_bytes(Replay::frame_of(s) + rh.frame_bytes, reinterpret_cast<const uint8_t*>(positions),
                    4ull * rh.positions);
  }
  // Commit.
  s->seq.store(2 * next_ + 2, std::memory_order_release);
  ++next_;
  LaneHeader& h = replay_.lane(lane_);
  h.committed.store(next_, std::memory_order_release);
  if (first) h.episodes.fetch_add(1, std::memory_order_relaxed);
  return true;
}

// ---------------------------------------------------------------- ReplaySampler
ReplaySampler::ReplaySampler(const Replay& replay, uint64_t seed)
    : replay_(replay), rng_(seed), committed_(replay.header().lanes), lo_(replay.header().lanes) {}

uint64_t ReplaySampler::candidates() const {
  const ReplayHeader& h = replay_.header();
  uint64_t total = 0;
  for (uint32_t l = 0; l < h.lanes; ++l) {
    const uint64_t c = replay_.committed(l);
    const uint64_t lo = c + 1 > h.slots_per_lane ? c + 1 - h.slots_per_lane : 0;
    if (c > lo + h.frame_stack) total += c - lo - h.frame_stack;
  }
  return total;
}

void ReplaySampler::prepare(SampleBatch& out, int batch) const {
  const ReplayHeader& h = replay_.header();
  const size_t stacked = static_cast<size_t>(h.frame_stack) * h.frame_bytes;
  out.size = batch;
  out.obs.resize(stacked * batch), out.next_obs.resize(stacked * batch);
  out.action.resize(static_cast<size_t>(batch) * h.action_dim), out.reward.resize(batch);
  out.lane.resize(batch), out.index.resize(batch), out.step.resize(batch), out.source.resize(batch);
  out.obs_source.resize(batch);
}

std::string ReplaySampler::rng_state() const {
  std::ostringstream o;
  o << rng_;
  return o.str();
}

void ReplaySampler::set_rng_state(const std::string& s) {
  std::istringstream in(s);
  std::mt19937_64 r;
  in >> r;
  if (!in) throw std::invalid_argument("bad replay sampler RNG state");
  rng_ = r;
}

bool ReplaySampler::sample(SampleBatch& out, int batch) {
  prepare(out, batch);
  for (int i = 0; i < batch; ++i) {
    int attempts = 0;
    while (!sample_one(out, i)) {
      if (++attempts > 10000) return false;  // nothing valid (empty, or only first-of-episode slots)
    }
  }
  return true;
}

bool ReplaySampler::sample_one(SampleBatch& out, int i) {
  const ReplayHeader& h = replay_.header();
  const uint32_t S = h.frame_stack;
  uint64_t total = 0;
  for (uint32_t l = 0; l < h.lanes; ++l) {
    committed_[l] = replay_.committed(l);
    lo_[l] = committed_[l] + 1 > h.slots_per_lane ? committed_[l] + 1 - h.slots_per_lane : 0;
    if (committed_[l] > lo_[l] + S) total += committed_[l] - lo_[l] - S;
  }
  if (total == 0) return false;
  uint64_t r = std::uniform_int_distribution<uint64_t>(0, total - 1)(rng_);
  uint32_t l = 0;
  for (;; ++l) {
    const uint64_t n = committed_[l] > lo_[l] + S ? committed_[l] - lo_[l] - S : 0;
    if (r < n) break;
    r -= n;
  }
  return read(l, lo_[l] + S + r, out, i);  // o′'s newest frame; o's newest is k − 1
}

bool ReplaySampler::read(uint32_t l, uint64_t k, SampleBatch& out, int i) {
  const ReplayHeader& h = replay_.header();
  const uint32_t S = h.frame_stack;
  if (k < S || k >= replay_.committed(l)) return false;
  SlotMeta* sk = replay_.slot(l, k);
  if (sk->seq.load(std::memory_order_acquire) != 2 * k + 2) {
    ++retries_;
    return false;
  }
  SlotMeta meta{};
  shm_load_after_seq(meta, sk);
  const int64_t step = meta.step;
  if (step <= 0 || step > (1 << 30)) {  // a first-of-episode slot (or a torn read, caught below): draw again
    std::atomic_thread_fence(std::memory_order_acquire);
    if (sk->seq.load(std::memory_order_relaxed) != 2 * k + 2) ++retries_;
    return false;
  }
  const size_t fb = h.frame_bytes, stacked = static_cast<size_t>(S) * fb;
  uint8_t* o = out.obs.data() + i * stacked;
  uint8_t* o2 = out.next_obs.data() + i * stacked;
  used_.clear();
  const bool check = replay_.header().flags & kReplayChecksums;
  auto load_meta = [&](uint64_t idx) {  // the metadata of every slot a checksum covers
    alignas(8) std::array<unsigned char, kMetaBody> b;
    shm_load(b.data(), reinterpret_cast<char*>(replay_.slot(l, idx)) + 8, kMetaBody);
    used_meta_.push_back(b);
  };
  if (check) used_meta_.clear();
  for (uint32_t p = 0; p < S; ++p) {
    const uint64_t back = S - 1 - p;
    const uint64_t next_idx = k - std::min<uint64_t>(back, step);        // frames before the episode repeat its first
    const uint64_t obs_idx = k - 1 - std::min<uint64_t>(back, step - 1);
    shm_load_bytes(o2 + p * fb, Replay::frame_of(replay_.slot(l, next_idx)), fb);
    shm_load_bytes(o + p * fb, Replay::frame_of(replay_.slot(l, obs_idx)), fb);
    used_.push_back(next_idx);
    used_.push_back(obs_idx);
    if (check) load_meta(next_idx), load_meta(obs_idx);
  }
  // Who led to o: the source of o's newest slot (k − 1, validated with the others below); its first step: a reset.
  SlotMeta prev{};
  shm_load_after_seq(prev, replay_.slot(l, k - 1));
  std::atomic_thread_fence(std::memory_order_acquire);
  used_.push_back(k);
  for (uint64_t idx : used_)
    if (replay_.slot(l, idx)->seq.load(std::memory_order_relaxed) != 2 * idx + 2) {
      ++retries_;
      return false;  // overwritten while we copied: resample
    }
  if (check)
    for (uint32_t p = 0; p < S; ++p)
      if (slot_checksum(used_meta_[2 * p].data(), o2 + p * fb, fb) != stored_checksum(used_meta_[2 * p].data()) ||
          slot_checksum(used_meta_[2 * p + 1].data(), o + p * fb, fb) != stored_checksum(used_meta_[2 * p + 1].data())) {
        ++checksum_failures_;
        return false;
      }
  std::memcpy(out.action.data() + static_cast<size_t>(i) * h.action_dim, meta.action, sizeof(float) * h.action_dim);
  out.reward[i] = meta.reward;
  out.lane[i] = l;
  out.index[i] = k;
  out.step[i] = static_cast<int32_t>(step);
  out.source[i] = static_cast<ActionSource>((meta.flags & kSourceMask) >> kSourceShift);
  out.obs_source[i] = step == 1 ? ActionSource::kReset
                                : static_cast<ActionSource>((prev.flags & kSourceMask) >> kSourceShift);
  return true;
}

}  // namespace rcac::ipc
