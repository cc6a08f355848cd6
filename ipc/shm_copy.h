// shm_copy.h — copies into and out of shared memory that another process may be writing at the same time, as
// relaxed 8-byte atomic accesses (std::atomic_ref), so seqlock readers are data-race free (and ThreadSanitizer
// clean); they compile to plain moves. Callers order them with the sequence word's acquire/release. Sizes are
// multiples of 8 and both sides 8-byte aligned (the layouts guarantee it). Never use for private memory.
#pragma once

#include <atomic>
#include <cstddef>
#include <cstdint>
#include <cstring>

namespace rcac::ipc {

inline void shm_store(void* dst, const void* src, size_t bytes) {
  auto* d = static_cast<uint64_t*>(dst);
  const auto* s = static_cast<const unsigned char*>(src);
  for (size_t i = 0; i < bytes / 8; ++i) {
    uint64_t v;
    std::memcpy(&v, s + 8 * i, 8);
    std::atomic_ref<uint64_t>(d[i]).store(v, std::memory_order_relaxed);
  }
}

inline void shm_load(void* dst, const void* src, size_t bytes) {
  auto* s = static_cast<uint64_t*>(const_cast<void*>(src));
  auto* d = static_cast<unsigned char*>(dst);
  for (size_t i = 0; i < bytes / 8; ++i) {
    const uint64_t v = std::atomic_ref<uint64_t>(s[i]).load(std::memory_order_relaxed);
    std::memcpy(d + 8 * i, &v, 8);
  }
}

inline constexpr size_t round_up8(size_t n) { return (n + 7) / 8 * 8; }
inline constexpr size_t round_up64(size_t n) { return (n + 63) / 64 * 64; }

}  // namespace rcac::ipc
