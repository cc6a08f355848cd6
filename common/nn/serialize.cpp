// serialize.cpp — little-endian binary format of serialize.h (this project runs on x86-64 only).
#include "common/nn/serialize.h"

#include <cstring>
#include <istream>
#include <ostream>
#include <sstream>
#include <vector>

namespace rcac::nn {

namespace {
constexpr char kMagic[8] = {'R', 'C', 'A', 'C', 'N', 'N', '\0', '\1'};

template <class V>
void put(std::ostream& out, V v) {
  out.write(reinterpret_cast<const char*>(&v), sizeof(V));
}
template <class V>
V get(std::istream& in, const char* what) {
  V v{};
  if (!in.read(reinterpret_cast<char*>(&v), sizeof(V))) throw ArenaFormatError(std::string("truncated at ") + what);
  return v;
}
std::string shape_str(const std::vector<int>& s) {
  std::ostringstream o;
  o << "[";
  for (size_t i = 0; i < s.size(); ++i) o << (i ? "," : "") << s[i];
  return o.str() + "]";
}
}  // namespace

uint64_t fnv1a(const void* data, size_t bytes, uint64_t h) {
  const auto* p = static_cast<const unsigned char*>(data);
  for (size_t i = 0; i < bytes; ++i) h = (h ^ p[i]) * 1099511628211ULL;
  return h;
}

template <class T>
void write_arena(std::ostream& out, const Arena<T>& arena) {
  out.write(kMagic, sizeof(kMagic));
  put<uint32_t>(out, kArenaFormatVersion);
  put<uint32_t>(out, sizeof(T));
  put<uint32_t>(out, static_cast<uint32_t>(arena.tensors().size()));
  for (const auto& t : arena.tensors()) {
    put<uint32_t>(out, static_cast<uint32_t>(t.name.size()));
    out.write(t.name.data(), static_cast<std::streamsize>(t.name.size()));
    put<uint32_t>(out, static_cast<uint32_t>(t.shape.size()));
    for (int d : t.shape) put<int32_t>(out, d);
  }
  const auto p = arena.params();
  put<uint64_t>(out, p.size());
  out.write(reinterpret_cast<const char*>(p.data()), static_cast<std::streamsize>(p.size_bytes()));
  put<uint64_t>(out, fnv1a(p.data(), p.size_bytes()));
  if (!out) throw ArenaFormatError("write failed");
}

template <class T>
void read_arena(std::istream& in, Arena<T>& arena) {
  char magic[8];
  if (!in.read(magic, 8) || std::memcmp(magic, kMagic, 8) != 0) throw ArenaFormatError("not an rcac network file (bad magic)");
  const auto version = get<uint32_t>(in, "version");
  if (version != kArenaFormatVersion)
    throw ArenaFormatError("format version " + std::to_string(version) + ", this build reads version " +
                           std::to_string(kArenaFormatVersion));
  const auto scalar = get<uint32_t>(in, "scalar size");
  if (scalar != sizeof(T))
    throw ArenaFormatError("file holds " + std::to_string(scalar) + "-byte scalars, network has " +
                           std::to_string(sizeof(T)) + "-byte");
  const auto n = get<uint32_t>(in, "tensor count");
  if (n != arena.tensors().size())
    throw ArenaFormatError("file has " + std::to_string(n) + " tensors, network has " +
                           std::to_string(arena.tensors().size()));
  for (uint32_t i = 0; i < n; ++i) {
    const auto& want = arena.tensors()[i];
    const auto len = get<uint32_t>(in, "tensor name");
    if (len > 4096) throw ArenaFormatError("corrupt tensor name length");
    std::string name(len, '\0');
    if (!in.read(name.data(), len)) throw ArenaFormatError("truncated tensor name");
    const auto rank = get<uint32_t>(in, "rank");
    if (rank > 8) throw ArenaFormatError("corrupt rank for tensor '" + name + "'");
    std::vector<int> shape(rank);
    for (auto& d : shape) d = get<int32_t>(in, "shape");
    if (name != want.name)
      throw ArenaFormatError("tensor " + std::to_string(i) + " is '" + name + "' in the file, '" + want.name +
                             "' in the network");
    if (shape != want.shape)
      throw ArenaFormatError("tensor '" + name + "' has shape " + shape_str(shape) + " in the file, " +
                             shape_str(want.shape) + " in the network");
  }
  const auto count = get<uint64_t>(in, "data size");
  if (count != arena.size()) throw ArenaFormatError("data block size differs");
  std::vector<T> data(count);
  if (!in.read(reinterpret_cast<char*>(data.data()), static_cast<std::streamsize>(count * sizeof(T))))
    throw ArenaFormatError("truncated data block");
  const auto sum = get<uint64_t>(in, "checksum");
  if (sum != fnv1a(data.data(), count * sizeof(T))) throw ArenaFormatError("checksum mismatch: the data is corrupt");
  std::memcpy(arena.params().data(), data.data(), count * sizeof(T));
}

template void write_arena<float>(std::ostream&, const Arena<float>&);
template void write_arena<double>(std::ostream&, const Arena<double>&);
template void read_arena<float>(std::istream&, Arena<float>&);
template void read_arena<double>(std::istream&, Arena<double>&);

}  // namespace rcac::nn
