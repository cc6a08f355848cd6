// shm_copy.h — copies into and out of shared memory that another process may be writing at the same time, as
// relaxed 8-byte atomic accesses (std::atomic_ref), so seqlock readers are data-race free (and ThreadSanitizer
// clean); they compile to plain moves. Callers order them with the sequence word's acquire/release. Sizes are
// multiples of 8 and both sides 8-byte aligned (the layouts guarantee it). Never use for private memory.
#pragma once

#include <atomic>
#include <cstddef>
#include <cstdint>
#include <cstring>

#if defined(__AVX512F__)
#include <immintrin.h>
#endif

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

// Large copies into shared memory that no one will read soon (replay frames): non-temporal stores skip the
// read-for-ownership of every destination line, then an sfence orders them before the caller's release store.
// dst must be 64-byte aligned. Under ThreadSanitizer it falls back to shm_store, which TSan understands.
#if defined(__SANITIZE_THREAD__)
#define RCAC_SHM_STREAM 0
#elif defined(__has_feature)
#if __has_feature(thread_sanitizer)
#define RCAC_SHM_STREAM 0
#endif
#endif
#ifndef RCAC_SHM_STREAM
#define RCAC_SHM_STREAM 1
#endif

inline void shm_stream_store(void* dst, const void* src, size_t bytes) {
#if RCAC_SHM_STREAM && defined(__AVX512F__)
  auto* d = static_cast<char*>(dst);
  const auto* s = static_cast<const char*>(src);
  size_t i = 0;
  for (; i + 64 <= bytes; i += 64)
    _mm512_stream_si512(reinterpret_cast<__m512i*>(d + i), _mm512_loadu_si512(s + i));
  _mm_sfence();
  shm_store(d + i, s + i, (bytes - i) / 8 * 8);
#else
  shm_store(dst, src, bytes / 8 * 8);
#endif
}

inline constexpr size_t round_up8(size_t n) { return (n + 7) / 8 * 8; }
inline constexpr size_t round_up64(size_t n) { return (n + 63) / 64 * 64; }

}  // namespace rcac::ipc
