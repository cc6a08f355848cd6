// arena.h — all parameters of one network in one contiguous, 64-byte-aligned block, with a matching gradient
// block and a table of named tensors (shape, offset). Publishing, checkpointing, soft updates and optimiser steps
// are each one pass over one block. Tensors are offsets into the block, never separately allocated.
// Must never grow after finalize(): pointers handed out stay valid for the arena's life.
#pragma once

#include <cstddef>
#include <memory>
#include <span>
#include <stdexcept>
#include <string>
#include <vector>

namespace rcac::nn {

struct TensorInfo {
  std::string name;
  std::vector<int> shape;
  size_t offset = 0;  // in elements, from the start of the block
  size_t size = 0;    // product of shape
};

template <class T>
class Arena {
 public:
  Arena() = default;
  Arena(const Arena&) = delete;
  Arena& operator=(const Arena&) = delete;
  Arena(Arena&&) = default;
  Arena& operator=(Arena&&) = default;

  // Declares a tensor; returns its index. Only before finalize().
  int add(std::string name, std::vector<int> shape);
  // Allocates the parameter and gradient blocks (zeroed). Each tensor starts on a 64-byte boundary.
  void finalize();

  bool finalized() const { return params_ != nullptr; }
  size_t size() const { return total_; }
  const std::vector<TensorInfo>& tensors() const { return table_; }
  const TensorInfo& info(int i) const { return table_[i]; }

  T* param(int i) { return params_.get() + table_[i].offset; }
  const T* param(int i) const { return params_.get() + table_[i].offset; }
  T* grad(int i) { return grads_.get() + table_[i].offset; }
  const T* grad(int i) const { return grads_.get() + table_[i].offset; }
  std::span<T> params() { return {params_.get(), total_}; }
  std::span<const T> params() const { return {params_.get(), total_}; }
  std::span<T> grads() { return {grads_.get(), total_}; }
  std::span<const T> grads() const { return {grads_.get(), total_}; }
  // n gradient slots past the parameters' (only before finalize()): a caller's own scalars that travel with this
  // arena's gradient in one block — one collective, no copy (grads_and_extra()). zero_grad() zeroes them too.
  void add_extra_grads(size_t n);
  T* extra_grad(size_t i) { return grads_.get() + total_ + i; }
  std::span<T> grads_and_extra() { return {grads_.get(), total_ + extra_}; }

  void zero_grad();
  // Copies parameters (same layout required); converts between float and double for the gradient checks.
  template <class U>
  void copy_params_from(const Arena<U>& other);
  bool same_layout(const Arena& other, std::string* why = nullptr) const;

 private:
  struct Free {
    void operator()(T* p) const { ::operator delete[](p, std::align_val_t(64)); }
  };
  std::vector<TensorInfo> table_;
  size_t total_ = 0, extra_ = 0;
  std::unique_ptr<T[], Free> params_, grads_;
};

}  // namespace rcac::nn
