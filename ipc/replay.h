// replay.h — the replay segment: per-actor single-writer lanes (LaneWriter) and the learner's sampler
// (ReplaySampler). Pipeline: actor renders → LaneWriter::append (claim: seq odd → write → commit: seq even,
// committed+1) → ReplaySampler picks a valid transition uniformly over all lanes → copies o, a, r, o′ out →
// re-checks the sequence words → resamples what was overwritten meanwhile. No locks; hot paths never throw.
#pragma once

#include <array>
#include <cstdint>
#include <random>
#include <string>
#include <vector>

#include "common/action_source.h"
#include "ipc/replay_layout.h"
#include "ipc/segment.h"

namespace rcac::ipc {

struct ReplayConfig {
  std::string run_id;
  uint64_t config_hash = 0;
  uint32_t lanes = 1;
  uint64_t capacity = 80000;  // transitions over all lanes; each lane holds capacity / lanes slots
  uint32_t height = 84, width = 84;
  uint32_t frame_stack = 3;
  uint32_t action_dim = 1;
  // > 0: each slot holds a state vector of this many floats instead of a frame (state-based SAC); use
  // frame_stack 1. The sampler's obs/next_obs rows are then the vectors' bytes.
  uint32_t state_dim = 0;
  bool checksums = false;  // every slot carries slot_checksum(); the sampler verifies each one it copies
  // > 0 (pixel runs): each slot also keeps this many floats of the physics positions (qpos) after its frame, read
  // by the coverage diagnostics, never by the sampler.
  uint32_t positions = 0;
};

class Replay {
 public:
  static Replay create(const ReplayConfig& c);                 // throws SegmentError
  static Replay attach(const ReplayConfig& c, Access access);  // throws SegmentError
  // Attaches with the sizes taken from the segment's own header (processes that do not know the task's action
  // or state size, inspectors); config_hash 0 accepts any run configuration. Everything else is verified.
  static Replay attach_any(const std::string& run_id, uint64_t config_hash, Access access);
  static SegmentSpec spec(const ReplayConfig& c);
  static uint64_t bytes_for(const ReplayConfig& c);  // whole segment, header included

  const ReplayHeader& header() const { return *header_; }
  LaneHeader& lane(uint32_t l) { return lanes_[l]; }
  const LaneHeader& lane(uint32_t l) const { return lanes_[l]; }
  SlotMeta* slot(uint32_t l, uint64_t index) const {
    return reinterpret_cast<SlotMeta*>(slots_ + (l * header_->slots_per_lane + index % header_->slots_per_lane) *
                                                    header_->slot_bytes);
  }
  static uint8_t* frame_of(SlotMeta* s) { return reinterpret_cast<uint8_t*>(s) + sizeof(SlotMeta); }
  uint8_t* positions_of(SlotMeta* s) const { return frame_of(s) + header_->frame_bytes; }
  // The replay's content for checkpoints: the header, the lane headers and each lane's written slots (a lane
  // fills from its first slot, so a replay 1 % full copies 1 % of its slots; content_bytes() is the size of a full
  // one). copy_out may run while writers write: it copies slot by slot as a sequence-word reader, and a slot that
  // is mid-write goes into the copy as never written, so a restored copy samples only whole transitions (with no
  // writer running the copy is exact). Writer pids are cleared in the copy. copy_in replaces the content of a
  // segment of the same layout (zero where the copy holds no slot) while no writer runs; it also takes a full
  // copy of every slot. Throws std::invalid_argument for another layout or size.
  size_t content_bytes() const;
  void copy_out(std::string& out) const;
  void copy_in(const std::string& in);
  uint64_t committed(uint32_t l) const { return lanes_[l].committed.load(std::memory_order_acquire); }
  Segment& segment() { return seg_; }

 private:
  explicit Replay(Segment seg);
  Segment seg_;
  ReplayHeader* header_;
  LaneHeader* lanes_;
  char* slots_;
};

class LaneWriter {
 public:
  // Continues after the lane's last committed slot (a restarted actor keeps every committed transition).
  LaneWriter(Replay& replay, uint32_t lane);
  // frame: 3·H·W bytes; action: action_dim floats (ignored when first); positions: the replay's `positions`
  // floats (null: zeros); source: who chose the action. The first append of a writer must be the first frame of
  // an episode. Returns false (writing nothing) on a misuse, never throws.
  bool append(const uint8_t* frame, const float* action, float reward, bool first, const float* positions = nullptr,
              ActionSource source = ActionSource::kRandom);
  // Continues the episode of the lane's last committed slot instead (a run resumed mid-episode with its replay
  // restored): the next append may be a step of that episode, numbered after it. False, changing nothing, when
  // the lane holds no slot.
  bool continue_episode();
  uint64_t next_index() const { return next_; }
  uint32_t lane() const { return lane_; }

 private:
  Replay& replay_;
  uint32_t lane_;
  uint64_t next_;
  int64_t episode_ = -1;
  int32_t step_ = 0;
  bool started_ = false;
};

// The learner's batch layout: obs/next_obs [B][3·stack][H][W] uint8, action [B][A], reward [B].
struct SampleBatch {
  int size = 0;
  std::vector<uint8_t> obs, next_obs;
  std::vector<float> action, reward;
  std::vector<uint32_t> lane;   // where each sample came from (tests, inspection)
  std::vector<uint64_t> index;  // the global slot index of o′'s newest frame
  std::vector<int32_t> step;    // o′'s step in its episode (≥ 1)
  std::vector<ActionSource> source;  // who chose the action a
  // Who chose the action that led to o (the source kept in o's newest slot, k − 1); kReset where o is its
  // episode's first state. The diagnostics book J(o) under it.
  std::vector<ActionSource> obs_source;
};

class ReplaySampler {
 public:
  ReplaySampler(const Replay& replay, uint64_t seed);
  // Valid transitions now: committed slots whose transition's frames are all still in the ring, minus none for
  // first-of-episode slots (those are rejected when drawn, which keeps the draw uniform over the rest).
  uint64_t candidates() const;
  // Fills `out` with `batch` transitions; false if the replay holds no transition yet.
  bool sample(SampleBatch& out, int batch);
  // Reads the transition whose o′ ends at global index k of lane l into row i of out (sized by a previous
  // sample() or prepare()); false if it is not a valid transition or was overwritten while being copied.
  bool read(uint32_t l, uint64_t k, SampleBatch& out, int i);
  void prepare(SampleBatch& out, int batch) const;
  uint64_t overwritten_retries() const { return retries_; }
  // Samples whose sequence words were intact but whose checksum was not (checksummed replays only): a torn read
  // that the sequence protocol missed. Such a sample is drawn again, never returned; the count must stay 0.
  uint64_t checksum_failures() const { return checksum_failures_; }
  // The sampling generator's state as text (checkpoints); set_rng_state throws std::invalid_argument if bad.
  std::string rng_state() const;
  void set_rng_state(const std::string& s);

 private:
  bool sample_one(SampleBatch& out, int i);
  const Replay& replay_;
  std::mt19937_64 rng_;
  std::vector<uint64_t> committed_, lo_;
  uint64_t retries_ = 0, checksum_failures_ = 0;
  std::vector<uint64_t> used_;
  std::vector<std::array<unsigned char, kMetaBody>> used_meta_;
};

}  // namespace rcac::ipc
