// policy.h — the acting side of the networks: the encoder's convs and the task and curious actor heads, loaded
// from one flat block of actor-side parameters (what the learner publishes on the weight board). Layout of the
// block, in order: the encoder's conv tensors (a prefix of its arena), the task actor's arena, the curious actor's
// arena (rcac mode only). State mode: the task actor's arena alone. Never trains: weights are frozen after load().
#pragma once

#include <cstdint>
#include <memory>
#include <span>
#include <vector>

#include "common/config.h"
#include "common/nn/networks.h"

namespace rcac {

// The networks' shapes for a config. obs_dim: the state size (state mode; ignored for pixels).
nn::NetConfig net_config(const TrainConfig& c, int action_dim, int max_batch);
// Critic features: feature_dim for pixels, the state size for state SAC.
int critic_features(const TrainConfig& c, int obs_dim);

// Copies the actor-side parameters into `out` (policy_floats(...) of them). cure may be null (not rcac).
void pack_policy(std::span<float> out, const nn::Encoder<float>* enc, const nn::Actor<float>& task,
                 const nn::Actor<float>* cure);

class Policy {
 public:
  Policy(const TrainConfig& c, int obs_dim, int action_dim);
  size_t floats() const { return floats_; }
  // Replaces every weight (a block laid out as pack_policy writes it) and freezes for batch-1 inference.
  void load(std::span<const float> weights);
  // One observation → action (action_dim floats). pixels: stacked frames (3K×H×W); state: obs_dim doubles.
  // eps: action_dim standard normal draws (sample), or null for tanh(μ).
  void act(float* action, const uint8_t* pixels, const double* state, bool curious, const float* eps);
  bool has_curious() const { return cure_ != nullptr; }

 private:
  bool pixels_;
  int obs_dim_, action_dim_;
  std::unique_ptr<nn::Encoder<float>> enc_;
  std::unique_ptr<nn::Actor<float>> task_, cure_;
  std::vector<float> x_;
  size_t floats_ = 0;
};

}  // namespace rcac
