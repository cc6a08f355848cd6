// replay_layout.h — the replay segment's layout: a ReplayHeader, one LaneHeader per actor, then each lane's ring
// of slots. A slot is a SlotMeta (sequence word, episode, step, reward, action) followed by one frame
// (3×H×W uint8, the frame rendered after the step) or, for state-based runs, the state vector (floats). Offsets, never pointers. The layout is a contract:
// change it and bump kReplayLayoutVersion.
#pragma once

#include <atomic>
#include <cstddef>
#include <cstdint>

#include "ipc/shm_copy.h"

namespace rcac::ipc {

inline constexpr uint32_t kReplayLayoutVersion = 2;
inline constexpr int kMaxActionDim = 8;

struct ReplayHeader {
  uint32_t lanes;
  uint32_t frame_stack;
  uint64_t slots_per_lane;
  uint64_t frame_bytes;  // 3·H·W, or 4·state_dim
  uint64_t slot_bytes;   // sizeof(SlotMeta) + frame_bytes rounded to 64
  uint32_t height, width, action_dim, state_dim;
  uint64_t lane_offset;  // from the payload start to lane 0's slots
  uint64_t pad1;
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
  uint32_t flags;             // bit 0: first of episode
  float reward;               // summed over the action repeat (0 for a first slot)
  float action[kMaxActionDim];
  uint32_t pad;
};
static_assert(sizeof(SlotMeta) == 64);
static_assert(offsetof(SlotMeta, episode) == 8);
static_assert(std::atomic<uint64_t>::is_always_lock_free);
static_assert(std::atomic<int64_t>::is_always_lock_free);

inline constexpr uint32_t kFirstOfEpisode = 1;

// The part of SlotMeta after the sequence word, copied with shm_store / shm_load.
inline constexpr size_t kMetaBody = sizeof(SlotMeta) - 8;

inline constexpr uint64_t replay_slot_bytes(uint64_t frame_bytes) { return round_up64(sizeof(SlotMeta) + frame_bytes); }

inline uint64_t replay_payload_bytes(uint32_t lanes, uint64_t slots_per_lane, uint64_t frame_bytes) {
  return sizeof(ReplayHeader) + lanes * sizeof(LaneHeader) + lanes * slots_per_lane * replay_slot_bytes(frame_bytes);
}

}  // namespace rcac::ipc
