// determinism_test.cpp — the same inputs and thread count give bit-identical outputs and gradients, run after
// run, with 1 and 2 OpenMP threads (static splits, per-thread partial sums reduced in thread order).
#include <gtest/gtest.h>

#include <cstring>
#include <vector>

#include "common/nn/networks.h"
#include "common/nn/parallel.h"

namespace rcac::nn {
namespace {

std::vector<float> one_pass(int threads) {
  set_threads(threads);
  NetConfig c;
  c.image_size = 64;
  c.hidden = 128;
  c.action_dim = 2;
  c.max_batch = 5;
  Encoder<float> enc(c);
  Decoder<float> dec(c, enc.trunk.shapes());
  Critic<float> critic(c);
  NumpyRandomState rng(9);
  enc.init(rng), dec.init(rng), critic.init(rng);
  std::vector<float> x(c.image().size() * 5), a(10, 0.3f), dq(5, 1.0f), dz(5 * 50), drec(x.size());
  for (auto& v : x) v = static_cast<float>(rng.random_sample());
  std::vector<float> out;
  for (int rep = 0; rep < 2; ++rep) {
    enc.arena.zero_grad(), dec.arena.zero_grad(), critic.arena.zero_grad();
    const float* z = enc.forward(x.data(), 5);
    const float* rec = dec.forward(z, 5);
    for (size_t i = 0; i < x.size(); ++i) drec[i] = rec[i] - x[i];
    dec.backward(drec.data(), dz.data(), 5);
    critic.forward(z, a.data(), 5);
    std::vector<float> dz2(5 * 50);
    critic.backward(dq.data(), dq.data(), dz2.data(), nullptr, 5);
    for (size_t i = 0; i < dz.size(); ++i) dz[i] += dz2[i];
    enc.backward(dz.data(), 5);
  }
  for (auto* ar : {&enc.arena, &dec.arena, &critic.arena}) out.insert(out.end(), ar->grads().begin(), ar->grads().end());
  return out;
}

TEST(Determinism, SameInputsAndThreadsGiveBitIdenticalGradients) {
  const int saved = threads();
  for (int t : {1, 2}) {
    const auto a = one_pass(t), b = one_pass(t);
    ASSERT_EQ(a.size(), b.size());
    EXPECT_EQ(0, std::memcmp(a.data(), b.data(), a.size() * sizeof(float))) << t << " threads";
  }
  set_threads(saved);
}

}  // namespace
}  // namespace rcac::nn
