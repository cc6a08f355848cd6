// no_alloc_test.cpp — a steady-state training step (every network forward and backward, Adam, soft update)
// performs no heap allocation: this binary interposes malloc/calloc/realloc and counts the calls made while a
// second step runs. The first step may allocate (workspaces are sized on first use). Full SAC-AE sizes (84×84,
// batch 128, hidden 1024): Eigen's own product expressions would take 2.1 MB packing panels from the heap for the
// 39 200-wide Linear products (this test found 13 of them before gemm.h kept the panels per thread).
#include <gtest/gtest.h>

#include <atomic>
#include <cstdlib>
#include <vector>

#include "common/nn/adam.h"
#include "common/nn/networks.h"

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

namespace rcac::nn {
namespace {

TEST(NoAllocation, ASteadyStateUpdateAllocatesNothing) {
#ifndef RCAC_COUNTING
  GTEST_SKIP() << "sanitizers own malloc in this build";
#else
  NetConfig c;
  c.image_size = 84;
  c.hidden = 1024;
  c.action_dim = 2;
  c.max_batch = 128;
  const int B = 128;
  Encoder<float> enc(c), target(c);
  Decoder<float> dec(c, enc.trunk.shapes());
  Critic<float> q(c);
  Actor<float> pi(c, enc.conv_out_size());
  NumpyRandomState rng(1);
  enc.init(rng), dec.init(rng), q.init(rng), pi.init(rng);
  Adam<float> enc_opt(enc.arena.size(), {}), dec_opt(dec.arena.size(), {}), q_opt(q.arena.size(), {}),
      pi_opt(pi.arena.size(), {});
  std::vector<float> x(c.image().size() * B, 0.4f), drec(x.size()), dz(B * 50), eps(B * 2, 0.3f), a(B * 2, 0.1f),
      dq(B, 0.1f), da(B * 2), dlp(B, 0.01f);
  auto step = [&] {
    const float* z = enc.forward(x.data(), B);
    const float* rec = dec.forward(z, B);
    for (size_t i = 0; i < drec.size(); ++i) drec[i] = rec[i] - x[i];
    dec.backward(drec.data(), dz.data(), B);
    enc.backward(dz.data(), B);
    pi.forward(enc.forward_conv_detached(x.data(), B), eps.data(), B);
    q.forward(target.forward(x.data(), B), pi.action(), B);
    q.forward(enc.forward(x.data(), B), a.data(), B);
    q.backward(dq.data(), dq.data(), dz.data(), nullptr, B);
    enc.backward(dz.data(), B);
    pi.forward(enc.conv_out(), eps.data(), B);
    q.forward(enc.head_out(), pi.action(), B);
    q.backward(dq.data(), nullptr, nullptr, da.data(), B);
    pi.backward(da.data(), dlp.data(), B);
    enc_opt.step(enc.arena.params(), enc.arena.grads());
    dec_opt.step(dec.arena.params(), dec.arena.grads());
    q_opt.step(q.arena.params(), q.arena.grads());
    pi_opt.step(pi.arena.params(), pi.arena.grads());
    soft_update<float>(target.arena.params(), enc.arena.params(), 0.05);
    enc.arena.zero_grad(), dec.arena.zero_grad(), q.arena.zero_grad(), pi.arena.zero_grad();
  };
  step();
  g_allocations = 0;
  g_counting = true;
  step();
  g_counting = false;
  EXPECT_EQ(g_allocations.load(), 0) << "heap allocations during a steady-state step";
  // The counter is live: an allocation while counting is seen.
  g_counting = true;
  void* p = std::malloc(64);
  g_counting = false;
  std::free(p);
  EXPECT_EQ(g_allocations.load(), 1);
#endif
}

}  // namespace
}  // namespace rcac::nn
