// update_no_alloc_test.cpp — RcacLearner::update itself, past its first call, performs no heap allocation: this
// binary interposes malloc/calloc/realloc and counts the calls made while two more updates run (one with and one
// without the actor steps). Full SAC-AE sizes (84×84, batch 128, hidden 1024, RCAC with both agents). What it
// found: Eigen's own product expressions took 2.1 MB packing panels from the heap for the 39 200-wide Linear
// products (13 of them, before gemm.h kept the panels per thread); the NaN guard turned each check's name into a
// std::string (6 allocations in two updates from the encoder steps' names alone, before require_finite took a
// string_view and SacAgent made its names once).
#include <gtest/gtest.h>

#include <atomic>
#include <cstdlib>
#include <vector>

#include "common/config.h"
#include "common/nn/bf16.h"
#include "common/numpy_random.h"
#include "ipc/replay.h"
#include "learner/rcac_update.h"

extern "C" void* __libc_malloc(size_t);
extern "C" void* __libc_calloc(size_t, size_t);
extern "C" void* __libc_realloc(void*, size_t);
extern "C" void* __libc_memalign(size_t, size_t);

namespace {
std::atomic<bool> g_counting{false};
std::atomic<long> g_allocations{0};
void count() {
  if (g_counting.load(std::memory_order_relaxed)) g_allocations.fetch_add(1, std::memory_order_relaxed);
}
}  // namespace

#if !defined(__SANITIZE_ADDRESS__) && !defined(__SANITIZE_THREAD__)
extern "C" void* malloc(size_t n) {
  count();
  return __libc_malloc(n);
}
extern "C" void* calloc(size_t a, size_t b) {
  count();
  return __libc_calloc(a, b);
}
extern "C" void* realloc(void* p, size_t n) {
  count();
  return __libc_realloc(p, n);
}
extern "C" int posix_memalign(void** out, size_t align, size_t n) {
  count();
  *out = __libc_memalign(align, n);
  return *out ? 0 : 12;
}
extern "C" void* aligned_alloc(size_t align, size_t n) {
  count();
  return __libc_memalign(align, n);
}
#define RCAC_COUNTING 1
#endif

namespace rcac::learner {
namespace {

class NoAllocation : public ::testing::TestWithParam<std::string> {};

TEST_P(NoAllocation, RcacLearnerUpdateAllocatesNothingAfterItsFirstCall) {
#ifndef RCAC_COUNTING
  GTEST_SKIP() << "sanitizers own malloc in this build";
#else
  TrainConfig c;  // the paper's settings: 84×84×3 frames, stack 3, batch 128, hidden 1024
  c.mode = "rcac";
  c.precision = GetParam() == "fp32" ? "fp32" : "bf16";
  if (c.precision == "bf16" && !nn::bf16::missing_isa().empty()) GTEST_SKIP() << nn::bf16::missing_isa();
  // bf16: auto's kernels (the conv layers); bf16_all: every layer, the wide Linear ones on the bf16 GEMM too
  if (GetParam() == "bf16_all")
    c.bf16_kernel = std::string(nn::bf16::impl_name(nn::bf16::default_impl())) + "/direct/all";
  const int A = 2, B = static_cast<int>(c.batch_size);
  RcacLearner learner(c, 0, A);
  ipc::SampleBatch b;
  b.size = B;
  const size_t row = 3ull * c.frame_stack * c.image_size * c.image_size;
  NumpyRandomState r(4);
  b.obs.resize(row * B), b.next_obs.resize(row * B);
  for (auto& v : b.obs) v = static_cast<uint8_t>(r.random_sample() * 256);
  for (auto& v : b.next_obs) v = static_cast<uint8_t>(r.random_sample() * 256);
  for (int i = 0; i < B * A; ++i) b.action.push_back(static_cast<float>(r.uniform(-1, 1)));
  for (int i = 0; i < B; ++i) b.reward.push_back(static_cast<float>(r.random_sample()));
  learner.update(b);  // update 0 may size its workspaces
  g_allocations = 0;
  g_counting = true;
  const UpdateStats s1 = learner.update(b);
  const UpdateStats s2 = learner.update(b);
  g_counting = false;
  EXPECT_FALSE(s1.actor_updated);
  EXPECT_TRUE(s2.actor_updated);
  EXPECT_EQ(g_allocations.load(), 0) << "heap allocations inside RcacLearner::update";
  // The counter is live: an allocation while counting is seen.
  g_counting = true;
  void* p = std::malloc(64);
  g_counting = false;
  std::free(p);
  EXPECT_EQ(g_allocations.load(), 1);
#endif
}

INSTANTIATE_TEST_SUITE_P(Precision, NoAllocation, ::testing::Values("fp32", "bf16", "bf16_all"),
                         [](const auto& info) { return info.param; });

}  // namespace
}  // namespace rcac::learner
