// serialize.h — an arena's parameters to and from a stream: header (magic "RCACNN\0\1", format version, scalar
// size, the tensor table with names and shapes), the raw block, and an FNV-1a checksum. Reading into an arena of
// another layout is refused with a message naming what differs. Never reads partially into the arena:
// the data is verified before it is copied in.
#pragma once

#include <iosfwd>
#include <stdexcept>
#include <string>

#include "common/nn/arena.h"

namespace rcac::nn {

inline constexpr uint32_t kArenaFormatVersion = 1;

struct ArenaFormatError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

template <class T>
void write_arena(std::ostream& out, const Arena<T>& arena);
template <class T>
void read_arena(std::istream& in, Arena<T>& arena);  // throws ArenaFormatError

uint64_t fnv1a(const void* data, size_t bytes, uint64_t h = 1469598103934665603ULL);

}  // namespace rcac::nn
