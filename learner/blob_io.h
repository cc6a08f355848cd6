// blob_io.h — named binary blobs (the content of a checkpoint) and typed put/get helpers for arenas, Adam
// states, RNG states and plain values. get_* throws std::runtime_error naming the blob that is missing or whose
// size or layout is wrong; it never leaves a half-loaded object behind a successful return.
#pragma once

#include <cstring>
#include <map>
#include <span>
#include <sstream>
#include <stdexcept>
#include <string>
#include <type_traits>

#include "common/nn/adam.h"
#include "common/nn/arena.h"
#include "common/nn/serialize.h"
#include "common/numpy_random.h"

namespace rcac::learner {

using Blobs = std::map<std::string, std::string>;

inline const std::string& get_blob(const Blobs& b, const std::string& name) {
  const auto it = b.find(name);
  if (it == b.end()) throw std::runtime_error("checkpoint has no '" + name + "'");
  return it->second;
}

template <class T>
void put_pod(Blobs& b, const std::string& name, const T& v) {
  static_assert(std::is_trivially_copyable_v<T>);
  b[name] = std::string(reinterpret_cast<const char*>(&v), sizeof(T));
}
template <class T>
T get_pod(const Blobs& b, const std::string& name) {
  const std::string& s = get_blob(b, name);
  if (s.size() != sizeof(T)) throw std::runtime_error("checkpoint entry '" + name + "' has the wrong size");
  T v;
  std::memcpy(&v, s.data(), sizeof(T));
  return v;
}

inline void put_floats(Blobs& b, const std::string& name, std::span<const float> v) {
  b[name] = std::string(reinterpret_cast<const char*>(v.data()), v.size_bytes());
}
inline void get_floats(const Blobs& b, const std::string& name, std::span<float> out) {
  const std::string& s = get_blob(b, name);
  if (s.size() != out.size_bytes())
    throw std::runtime_error("checkpoint entry '" + name + "' holds " + std::to_string(s.size() / 4) +
                             " floats, expected " + std::to_string(out.size()));
  std::memcpy(out.data(), s.data(), s.size());
}

inline void put_arena(Blobs& b, const std::string& name, const nn::Arena<float>& a) {
  std::ostringstream o;
  nn::write_arena(o, a);
  b[name] = o.str();
}
inline void get_arena(const Blobs& b, const std::string& name, nn::Arena<float>& a) {
  std::istringstream in(get_blob(b, name));
  try {
    nn::read_arena(in, a);
  } catch (const nn::ArenaFormatError& e) {
    throw std::runtime_error("checkpoint entry '" + name + "': " + e.what());
  }
}

inline void put_adam(Blobs& b, const std::string& name, const nn::Adam<float>& a) {
  put_floats(b, name + ".m", a.m());
  put_floats(b, name + ".v", a.v());
  put_pod(b, name + ".t", a.steps());
}
inline void get_adam(const Blobs& b, const std::string& name, nn::Adam<float>& a) {
  get_floats(b, name + ".m", a.m());
  get_floats(b, name + ".v", a.v());
  a.set_steps(get_pod<int64_t>(b, name + ".t"));
}

inline void put_rng(Blobs& b, const std::string& name, const NumpyRandomState& r) { put_pod(b, name, r.state()); }
inline void get_rng(const Blobs& b, const std::string& name, NumpyRandomState& r) {
  r.set_state(get_pod<NumpyRandomState::State>(b, name));
}

}  // namespace rcac::learner
