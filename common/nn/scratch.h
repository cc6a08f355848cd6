// scratch.h — per-thread work buffers sized on first use and then reused, so a steady-state update allocates
// nothing. Each thread touches only its own buffers. Must be prepared (prepare()) outside parallel regions.
#pragma once

#include <array>
#include <cstddef>
#include <vector>

#include "common/nn/parallel.h"

namespace rcac::nn {

template <class T>
class Scratch {
 public:
  static constexpr int kSlots = 8;
  // Makes room for `threads` threads (call outside a parallel region).
  void prepare(int threads) {
    if (static_cast<int>(buf_.size()) < threads) buf_.resize(threads);
  }
  // Thread t's buffer `slot` with at least n elements (grows only the first time a size is seen).
  T* get(int t, int slot, size_t n) {
    auto& v = buf_[t][slot];
    if (v.size() < n) v.resize(n);
    return v.data();
  }
  // Frozen weights (inference between weight refreshes): packed kernels are kept per (weights, layout) until
  // freeze() is called again or thaw(). Training leaves this off: its weights change after every step.
  void freeze() { frozen_ = true, packed_.clear(); }
  void thaw() { frozen_ = false, packed_.clear(); }
  bool frozen() const { return frozen_; }
  // The cached packed copy of w in a given layout (null when not frozen, or not packed yet). layout: the
  // caller's code for the packing (which kernel, transposed or not).
  T* cached(const void* w, int layout) {
    for (auto& e : packed_)
      if (e.key == w && e.layout == layout) return e.data.data();
    return nullptr;
  }
  T* cache(const void* w, int layout, size_t n) {
    packed_.push_back({w, layout, std::vector<T>(n)});
    return packed_.back().data.data();
  }

  size_t bytes() const {
    size_t b = 0;
    for (const auto& t : buf_)
      for (const auto& v : t) b += v.capacity() * sizeof(T);
    return b;
  }

 private:
  std::vector<std::array<std::vector<T>, kSlots>> buf_;
  struct Packed {
    const void* key;
    int layout;
    std::vector<T> data;
  };
  std::vector<Packed> packed_;
  bool frozen_ = false;
};

}  // namespace rcac::nn
