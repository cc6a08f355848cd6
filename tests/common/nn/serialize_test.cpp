// serialize_test.cpp — an arena's file round-trips bit for bit, and a file of another layout, version or a
// corrupted byte is refused with a message saying what differs.
#include <gtest/gtest.h>

#include <cstring>
#include <sstream>

#include "common/nn/networks.h"
#include "common/nn/serialize.h"

namespace rcac::nn {
namespace {

NetConfig small(int action) {
  NetConfig c;
  c.image_size = 64;
  c.action_dim = action;
  c.hidden = 64;
  c.max_batch = 1;
  return c;
}

std::string refusal(const std::string& bytes, Arena<float>& into) {
  std::istringstream in(bytes);
  try {
    read_arena(in, into);
  } catch (const ArenaFormatError& e) {
    return e.what();
  }
  return "";
}

TEST(Serialize, RoundTripsAnArenaBitForBit) {
  Critic<float> a(small(2)), b(small(2));
  NumpyRandomState rng(3);
  a.init(rng);
  std::stringstream buf;
  write_arena(buf, a.arena);
  read_arena(buf, b.arena);
  ASSERT_EQ(a.arena.size(), b.arena.size());
  EXPECT_EQ(0, std::memcmp(a.arena.params().data(), b.arena.params().data(), a.arena.params().size_bytes()));
}

TEST(Serialize, RefusesAnotherLayoutNamingTheTensorAndShapes) {
  Critic<float> two(small(2)), three(small(3));
  std::stringstream buf;
  write_arena(buf, two.arena);
  const std::string msg = refusal(buf.str(), three.arena);
  EXPECT_NE(msg.find("'q1.fc0.w' has shape [64,52] in the file, [64,53] in the network"), std::string::npos) << msg;
  Actor<float> actor(small(2), 32 * 25 * 25);
  EXPECT_NE(refusal(buf.str(), actor.arena).find("tensors"), std::string::npos);
}

TEST(Serialize, RefusesACorruptedByteTheWrongMagicAndAnotherVersion) {
  Critic<float> a(small(2));
  NumpyRandomState rng(4);
  a.init(rng);
  std::stringstream buf;
  write_arena(buf, a.arena);
  std::string bytes = buf.str();
  std::string corrupt = bytes;
  corrupt[corrupt.size() / 2] ^= 0x10;
  EXPECT_NE(refusal(corrupt, a.arena).find("checksum"), std::string::npos);
  std::string magic = bytes;
  magic[0] = 'X';
  EXPECT_NE(refusal(magic, a.arena).find("magic"), std::string::npos);
  std::string version = bytes;
  version[8] = 9;
  EXPECT_NE(refusal(version, a.arena).find("format version 9"), std::string::npos);
  EXPECT_NE(refusal(bytes.substr(0, bytes.size() - 20), a.arena).find("truncated"), std::string::npos);
  // A refused file leaves the arena as it was.
  Critic<float> before(small(2));
  before.arena.copy_params_from(a.arena);
  refusal(corrupt, a.arena);
  EXPECT_EQ(0, std::memcmp(a.arena.params().data(), before.arena.params().data(), a.arena.params().size_bytes()));
}

}  // namespace
}  // namespace rcac::nn
