// replay_layout.h — the replay segment's layout: a ReplayHeader, one LaneHeader per actor, then each lane's ring
// of slots. A slot is a SlotMeta (sequence word, episode, step, reward, action) followed by one frame
// (3×H×W uint8, the frame rendered after the step) or, for state-based runs, the state vector (floats); pixel
// runs then keep the physics positions (qpos, `positions` floats) after the frame, for the coverage diagnostics.
// Offsets, never pointers. The layout is a contract: change it and bump kReplayLayoutVersion.
#pragma once

#include <atomic>
#include <cstddef>
#include <cstdint>

#include "ipc/shm_copy.h"

namespace rcac::ipc {

inline constexpr uint32_t kReplayLayoutVersion = 4;
inline constexpr int kMaxActionDim = 8;

struct ReplayHeader {
  uint32_t lanes;
  uint32_t frame_stack;
  uint64_t slots_per_lane;
  uint64_t frame_bytes;  // 3·H·W, or 4·state_dim
  uint64_t slot_bytes;   // sizeof(SlotMeta) + frame_bytes + 4·positions rounded to 64
  uint32_t height, width, action_dim, state_dim;
  uint64_t lane_offset;  // from the payload start to lane 0's slots
  uint32_t flags;        // kReplayChecksums
  uint32_t positions;    // floats of qpos kept after each frame (pixel runs; 0 = none)
};
static_assert(sizeof(ReplayHeader) == 64);

// Written by the lane's single writer; the committed count on its own cache line.
struct alignas(64) LaneHeader {
  std::atomic<uint64_t> committed;  // slots fully written: indices [0, committed) have been committed
  char pad0[56];
  std::atomic<int64_t> writer_pid;
  std::atomic<uint64_t> episodes;
  std::atomic<uint64_t> torn_restarts;  // writers that found the lane mid-slot (a crashed predecessor)
  char pad1[40];
};
static_assert(sizeof(LaneHeader) == 128);
static_assert(offsetof(LaneHeader, writer_pid) == 64, "the writer's hot counter has its own cache line");

struct alignas(64) SlotMeta {
  std::atomic<uint64_t> seq;  // 2i+1 while index i is being written into this slot, 2i+2 once committed
  int64_t episode;            // writer-local episode number
  int32_t step;               // 0 for the frame after a reset (first of episode), then 1, 2, …
  uint32_t flags;             // bit 0: first of episode; bits 1–2: the ActionSource of the action (0 random)
  float reward;               // summed over the action repeat (0 for a first slot)
  float action[kMaxActionDim];
  uint32_t checksum;  // slot_checksum() of this slot when the replay has kReplayChecksums, else 0
};
static_assert(sizeof(SlotMeta) == 64);
static_assert(offsetof(SlotMeta, episode) == 8);
static_assert(std::atomic<uint64_t>::is_always_lock_free);
static_assert(std::atomic<int64_t>::is_always_lock_free);

inline constexpr uint32_t kFirstOfEpisode = 1;
inline constexpr uint32_t kSourceShift = 1, kSourceMask = 3u << kSourceShift;
inline constexpr uint32_t kReplayChecksums = 1;  // ReplayHeader::flags: every slot carries a checksum

// A 32-bit checksum of a slot: its metadata body (the kMetaBody bytes after the sequence word, up to the checksum
// field) and then its frame (the positions after it are diagnostics and not covered). For tests and debugging runs (replay_checksums: true), which prove that no torn slot
// is ever handed to the learner.
inline constexpr size_t kChecksumAt = offsetof(SlotMeta, checksum) - 8;  // within the body
inline uint32_t slot_checksum(const unsigned char* body, const uint8_t* frame, uint64_t frame_bytes) {
  uint64_t h = 0x9E3779B97F4A7C15ull;
  auto mix = [&](uint64_t w) {
    h ^= w;
    h *= 0xFF51AFD7ED558CCDull;
    h ^= h >> 32;
  };
  auto words = [&](const unsigned char* p, uint64_t n) {
    uint64_t i = 0;
    for (; i + 8 <= n; i += 8) {
      uint64_t w;
      __builtin_memcpy(&w, p + i, 8);
      mix(w);
    }
    uint64_t tail = 0;
    if (i < n) __builtin_memcpy(&tail, p + i, n - i);
    mix(tail ^ n);
  };
  words(body, kChecksumAt);
  words(frame, frame_bytes);
  return static_cast<uint32_t>(h ^ (h >> 29));
}
inline uint32_t stored_checksum(const unsigned char* body) {
  uint32_t v;
  __builtin_memcpy(&v, body + kChecksumAt, 4);
  return v;
}

// The part of SlotMeta after the sequence word, copied with shm_store / shm_load.
inline constexpr size_t kMetaBody = sizeof(SlotMeta) - 8;

// data_bytes: the frame (or state vector) and the positions after it.
inline constexpr uint64_t replay_slot_bytes(uint64_t data_bytes) { return round_up64(sizeof(SlotMeta) + data_bytes); }

inline uint64_t replay_payload_bytes(uint32_t lanes, uint64_t slots_per_lane, uint64_t data_bytes) {
  return sizeof(ReplayHeader) + lanes * sizeof(LaneHeader) + lanes * slots_per_lane * replay_slot_bytes(data_bytes);
}

}  // namespace rcac::ipc
