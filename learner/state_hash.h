// state_hash.h — a 64-bit hash of a learner's state read in place, word by word, for the ranks' state check (every
// sync_check_every updates of a run over several ranks): four independent multiply–xorshift lanes over 8-byte words,
// each block's length mixed in, so a moved or resized block changes the hash. Not a checksum for files (checkpoints
// keep FNV-1a) and not cryptographic; never allocates and never copies the state.
#pragma once

#include <cstddef>
#include <cstdint>
#include <cstring>
#include <span>

namespace rcac::learner {

class StateHasher {
 public:
  void bytes(const void* data, size_t n) {
    const auto* p = static_cast<const unsigned char*>(data);
    size_t i = 0;
    for (; i + 32 <= n; i += 32) {
      uint64_t w[4];
      std::memcpy(w, p + i, 32);
      for (int k = 0; k < 4; ++k) lane_[k] = mix(lane_[k] ^ w[k]);
    }
    for (; i + 8 <= n; i += 8) {
      uint64_t w;
      std::memcpy(&w, p + i, 8);
      lane_[0] = mix(lane_[0] ^ w);
    }
    if (i < n) {
      uint64_t w = 0;
      std::memcpy(&w, p + i, n - i);
      lane_[1] = mix(lane_[1] ^ w);
    }
    lane_[2] = mix(lane_[2] ^ (static_cast<uint64_t>(n) + 0x9E3779B97F4A7C15ull));  // the block's length
  }
  template <class T, size_t E>
  void span(std::span<T, E> s) {
    bytes(s.data(), s.size_bytes());
  }
  template <class T>
  void pod(const T& v) {
    bytes(&v, sizeof v);
  }
  uint64_t value() const {
    uint64_t h = 0;
    for (uint64_t l : lane_) h = mix(h ^ l);
    return h;
  }

 private:
  static uint64_t mix(uint64_t x) {
    x *= 0xBF58476D1CE4E5B9ull;
    return x ^ (x >> 31);
  }
  uint64_t lane_[4] = {0x243F6A8885A308D3ull, 0x13198A2E03707344ull, 0xA4093822299F31D0ull, 0x082EFA98EC4E6C89ull};
};

}  // namespace rcac::learner
