// policy.cpp — packing and loading the actor-side parameter block, and batch-1 acting. The block's layout is
// defined here and nowhere else (pack_policy and Policy::load are its only writer and reader).
#include "common/policy.h"

#include <algorithm>
#include <cstring>
#include <stdexcept>

#include "common/nn/kernel_choice.h"

namespace rcac {

nn::NetConfig net_config(const TrainConfig& c, int action_dim, int max_batch) {
  nn::NetConfig n;
  n.frame_stack = static_cast<int>(c.frame_stack);
  n.image_size = static_cast<int>(c.image_size);
  n.filters = static_cast<int>(c.num_filters);
  n.conv_layers = static_cast<int>(c.num_conv_layers);
  n.feature_dim = static_cast<int>(c.feature_dim);
  n.hidden = static_cast<int>(c.hidden_dim);
  n.action_dim = action_dim;
  n.max_batch = max_batch;
  n.log_std_min = c.actor_log_std_min;
  n.log_std_max = c.actor_log_std_max;
  n.actor_head = c.pixels();
  return n;
}

int critic_features(const TrainConfig& c, int obs_dim) { return c.pixels() ? static_cast<int>(c.feature_dim) : obs_dim; }

namespace {
size_t put(std::span<float> out, size_t at, std::span<const float> src) {
  if (at + src.size() > out.size()) throw std::invalid_argument("pack_policy: output block too small");
  std::memcpy(out.data() + at, src.data(), src.size() * sizeof(float));
  return at + src.size();
}
size_t take(std::span<float> dst, size_t at, std::span<const float> in) {
  if (at + dst.size() > in.size()) throw std::invalid_argument("Policy::load: weight block too small");
  std::memcpy(dst.data(), in.data() + at, dst.size() * sizeof(float));
  return at + dst.size();
}
}  // namespace

void pack_policy(std::span<float> out, const nn::Encoder<float>* enc, const nn::Actor<float>& task,
                 const nn::Actor<float>* cure) {
  size_t at = 0;
  if (enc) at = put(out, at, enc->conv_params());
  at = put(out, at, task.arena.params());
  if (cure) at = put(out, at, cure->arena.params());
  if (at != out.size()) throw std::invalid_argument("pack_policy: output block has the wrong size");
}

Policy::Policy(const TrainConfig& c, int obs_dim, int action_dim)
    : pixels_(c.pixels()), obs_dim_(obs_dim), action_dim_(action_dim) {
  const nn::NetConfig n = net_config(c, action_dim, 1);
  // Acting is fp32 in every run, on the config's fp32 conv kernel (process-wide, as the learner sets it too).
  nn::use_kernels(nn::choose_kernels(c.conv_kernel, "none", nn::Precision::kFp32));
  if (pixels_) {
    enc_ = std::make_unique<nn::Encoder<float>>(n);
    task_ = std::make_unique<nn::Actor<float>>(n, enc_->conv_out_size());
    if (c.curious()) cure_ = std::make_unique<nn::Actor<float>>(n, enc_->conv_out_size());
    floats_ = enc_->conv_params().size();
    x_.resize(n.image().size());
  } else {
    task_ = std::make_unique<nn::Actor<float>>(n, static_cast<size_t>(obs_dim));
    x_.resize(obs_dim);
  }
  floats_ += task_->arena.size() + (cure_ ? cure_->arena.size() : 0);
}

void Policy::load(std::span<const float> w) {
  if (w.size() != floats_)
    throw std::invalid_argument("Policy::load: " + std::to_string(w.size()) + " floats, expected " +
                                std::to_string(floats_));
  size_t at = 0;
  if (enc_) at = take(enc_->conv_params(), at, w);
  at = take(task_->arena.params(), at, w);
  if (cure_) at = take(cure_->arena.params(), at, w);
  if (enc_) enc_->trunk.freeze_weights();
  task_->freeze_weights();
  if (cure_) cure_->freeze_weights();
}

void Policy::act(float* action, const uint8_t* pixels, const double* state, bool curious, const float* eps) {
  nn::Actor<float>& pi = (curious && cure_) ? *cure_ : *task_;
  const float* in;
  if (pixels_) {
    nn::pixels_to_input(x_.data(), pixels, x_.size());
    in = enc_->forward_conv(x_.data(), 1);
  } else {
    for (int i = 0; i < obs_dim_; ++i) x_[i] = static_cast<float>(state[i]);
    in = x_.data();
  }
  pi.forward(in, eps, 1);
  std::copy(pi.action(), pi.action() + action_dim_, action);
}

}  // namespace rcac
