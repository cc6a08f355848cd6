// tiny_learner.h — the learner tests' tiny shapes: a config whose networks run in milliseconds (16×16 frames,
// 16 → 7 → 5 → 3 → 1, 4 filters, feature 4, hidden 16, batch 4) and a random batch for it. Test code only.
#pragma once

#include <cstring>
#include <string>

#include "common/config.h"
#include "common/numpy_random.h"
#include "ipc/replay.h"

namespace rcac::learner::test_shapes {

inline TrainConfig tiny(const std::string& mode) {
  TrainConfig c;
  c.mode = mode;
  c.seed = 3;
  c.image_size = 16;  // 16 → 7 → 5 → 3 → 1
  c.frame_stack = 3;
  c.num_filters = 4;
  c.feature_dim = 4;
  c.hidden_dim = 16;
  c.batch_size = 4;
  c.replay_capacity = 100;
  return c;
}

inline ipc::SampleBatch batch_for(const TrainConfig& c, int obs_dim, int A, uint32_t seed) {
  NumpyRandomState r(seed);
  ipc::SampleBatch b;
  const int B = static_cast<int>(c.batch_size);
  b.size = B;
  const size_t row = c.pixels() ? 3 * c.frame_stack * c.image_size * c.image_size : 4 * obs_dim;
  b.obs.resize(row * B), b.next_obs.resize(row * B);
  if (c.pixels()) {
    for (auto& v : b.obs) v = static_cast<uint8_t>(r.random_sample() * 256);
    for (auto& v : b.next_obs) v = static_cast<uint8_t>(r.random_sample() * 256);
  } else {
    for (size_t i = 0; i < row * B / 4; ++i) {
      const float f = static_cast<float>(r.randn()), g = static_cast<float>(r.randn());
      std::memcpy(b.obs.data() + 4 * i, &f, 4);
      std::memcpy(b.next_obs.data() + 4 * i, &g, 4);
    }
  }
  for (int i = 0; i < B * A; ++i) b.action.push_back(static_cast<float>(r.uniform(-1, 1)));
  for (int i = 0; i < B; ++i) b.reward.push_back(static_cast<float>(r.random_sample()));
  return b;
}

}  // namespace rcac::learner::test_shapes

