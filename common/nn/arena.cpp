// arena.cpp — the Arena's bookkeeping, instantiated for float (training) and double (gradient checks).
#include "common/nn/arena.h"

#include <algorithm>
#include <cstring>
#include <new>

namespace rcac::nn {

template <class T>
int Arena<T>::add(std::string name, std::vector<int> shape) {
  if (finalized()) throw std::logic_error("Arena::add after finalize: " + name);
  size_t n = 1;
  for (int d : shape) {
    if (d <= 0) throw std::invalid_argument("tensor " + name + " has a non-positive dimension");
    n *= static_cast<size_t>(d);
  }
  constexpr size_t kAlign = 64 / sizeof(T);
  total_ = (total_ + kAlign - 1) / kAlign * kAlign;
  table_.push_back({std::move(name), std::move(shape), total_, n});
  total_ += n;
  return static_cast<int>(table_.size()) - 1;
}

template <class T>
void Arena<T>::add_extra_grads(size_t n) {
  if (finalized()) throw std::logic_error("Arena::add_extra_grads after finalize");
  extra_ += n;
}

template <class T>
void Arena<T>::finalize() {
  if (finalized()) return;
  const size_t n = std::max<size_t>(total_, 1), ng = std::max<size_t>(total_ + extra_, 1);
  params_.reset(static_cast<T*>(::operator new[](n * sizeof(T), std::align_val_t(64))));
  grads_.reset(static_cast<T*>(::operator new[](ng * sizeof(T), std::align_val_t(64))));
  std::memset(params_.get(), 0, n * sizeof(T));
  std::memset(grads_.get(), 0, ng * sizeof(T));
}

template <class T>
void Arena<T>::zero_grad() {
  std::memset(grads_.get(), 0, (total_ + extra_) * sizeof(T));
}

template <class T>
bool Arena<T>::same_layout(const Arena& other, std::string* why) const {
  auto fail = [&](const std::string& w) {
    if (why) *why = w;
    return false;
  };
  if (table_.size() != other.table_.size())
    return fail(std::to_string(table_.size()) + " tensors vs " + std::to_string(other.table_.size()));
  for (size_t i = 0; i < table_.size(); ++i) {
    if (table_[i].name != other.table_[i].name)
      return fail("tensor " + std::to_string(i) + " is '" + table_[i].name + "' vs '" + other.table_[i].name + "'");
    if (table_[i].shape != other.table_[i].shape) return fail("tensor '" + table_[i].name + "' has another shape");
  }
  return true;
}

template <class T>
template <class U>
void Arena<T>::copy_params_from(const Arena<U>& other) {
  if (other.tensors().size() != table_.size()) throw std::invalid_argument("copy_params_from: layouts differ");
  for (size_t i = 0; i < table_.size(); ++i) {
    if (other.tensors()[i].shape != table_[i].shape) throw std::invalid_argument("copy_params_from: shapes differ");
    const U* src = other.param(static_cast<int>(i));
    T* dst = param(static_cast<int>(i));
    for (size_t k = 0; k < table_[i].size; ++k) dst[k] = static_cast<T>(src[k]);
  }
}

template class Arena<float>;
template class Arena<double>;
template void Arena<float>::copy_params_from(const Arena<float>&);
template void Arena<float>::copy_params_from(const Arena<double>&);
template void Arena<double>::copy_params_from(const Arena<float>&);
template void Arena<double>::copy_params_from(const Arena<double>&);

}  // namespace rcac::nn
