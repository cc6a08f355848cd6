// networks.h — SAC-AE's networks (docs/design.md §1), each owning one arena:
//   Encoder  o/255 [B,3K,H,W] → ConvTrunk → FeatureHead(50) = z       (shared by both critics and the RAE)
//   Actor    detached conv output → own FeatureHead(50) → MLP 50→1024→1024→2|A| → tanh-Gaussian
//            (or, without a head, state → MLP → tanh-Gaussian for state-based SAC)
//   Critic   two Q heads, MLP (50+|A|)→1024→1024→1 on z and a
//   Decoder  z → Linear + ReLU → 3× deconv + ReLU → deconv s2 → [B,3K,H,W]
// The Encoder's conv tensors come first in its arena, so the actor-side conv weights are one contiguous prefix.
#pragma once

#include <cstdint>
#include <memory>
#include <span>
#include <vector>

#include "common/nn/arena.h"
#include "common/nn/modules.h"
#include "common/numpy_random.h"

namespace rcac::nn {

struct NetConfig {
  int frame_stack = 3;
  int image_size = 84;
  int filters = 32;
  int conv_layers = 4;
  int feature_dim = 50;
  int hidden = 1024;
  int action_dim = 1;
  int max_batch = 128;
  double log_std_min = -10.0, log_std_max = 2.0;
  // false: the actor's MLP reads its input directly (state-based SAC: no feature head, no encoder).
  bool actor_head = true;
  // The conv and deconv products (the learner's `precision`); parameters, gradients and the rest stay fp32.
  Precision precision = Precision::kFp32;
  Bf16Layers bf16_layers = Bf16Layers::kAll;  // with kBf16: which layers (bf16.h)
  ImageShape image() const { return {3 * frame_stack, image_size, image_size}; }
};

// x = obs / 255 (the encoder's input scaling).
template <class T>
void pixels_to_input(T* x, const uint8_t* obs, size_t n);

template <class T>
class Encoder {
 public:
  explicit Encoder(const NetConfig& c);
  void init(NumpyRandomState& rng);
  const T* forward_conv(const T* x, int batch) { return conv_out_ = trunk.forward(arena, x, batch); }
  // Conv features without disturbing the state a later backward() needs (no gradient flows from these).
  const T* forward_conv_detached(const T* x, int batch) { return trunk.forward_detached(arena, x, batch); }
  const T* forward_head(int batch) { return head.forward(arena, conv_out_, batch); }
  const T* forward(const T* x, int batch) {
    forward_conv(x, batch);
    return forward_head(batch);
  }
  void backward(const T* dz, int batch);  // through head and convs (no input gradient)
  std::span<T> conv_params();             // the conv tensors: a prefix of the arena
  std::span<const T> conv_params() const;
  const T* conv_out() const { return conv_out_; }  // of the last forward_conv() / forward(); null before
  const T* head_out() const { return head.out(); }  // z of the last forward()
  size_t conv_out_size() const { return trunk.out_size(); }

  Arena<T> arena;
  ConvTrunk<T> trunk;
  FeatureHead<T> head;

 private:
  const T* conv_out_ = nullptr;
  std::vector<T> dconv_;
};

template <class T>
class Actor {
 public:
  Actor(const NetConfig& c, size_t conv_out_size);
  void init(NumpyRandomState& rng);
  // conv_size: the input width (the encoder's conv output, or the state size without a head).
  // eps [B×A] standard normal noise, or null for the deterministic action tanh(μ).
  void forward(const T* conv_out, const T* eps, int batch);
  // Parameter gradients only: the conv features are detached.
  void backward(const T* d_action, const T* d_log_pi, int batch);
  // An actor process between weight refreshes (batch-1 inference): see FeatureHead::freeze_weights. Call again
  // after every weight change; never while training.
  void freeze_weights() {
    if (head) head->freeze_weights(arena);
    mlp.freeze_weights(arena);
  }
  void thaw_weights() {
    if (head) head->thaw_weights();
    mlp.thaw_weights();
  }
  const T* action() const { return action_.data(); }
  const T* log_pi() const { return log_pi_.data(); }
  const T* mlp_out() const { return out_; }

  Arena<T> arena;  // with one extra gradient slot (extra_grad(0)): the trainer's log α gradient
  std::unique_ptr<FeatureHead<T>> head;  // null without a head
  Mlp<T> mlp;

 private:
  int A_;
  double log_std_min_, log_std_max_;
  const T* out_ = nullptr;
  const T* eps_ = nullptr;
  std::vector<T> action_, log_pi_, log_std_, dout_, dh_;
};

template <class T>
class Critic {
 public:
  explicit Critic(const NetConfig& c);
  void init(NumpyRandomState& rng);
  void forward(const T* z, const T* action, int batch);
  // dq1, dq2: [B] (either may be null); dz [B×F] and daction [B×A] are overwritten (null = not needed).
  void backward(const T* dq1, const T* dq2, T* dz, T* daction, int batch);
  const T* q1() const { return q1_; }
  const T* q2() const { return q2_; }

  Arena<T> arena;
  Mlp<T> head1, head2;

 private:
  int F_, A_;
  const T* q1_ = nullptr;
  const T* q2_ = nullptr;
  std::vector<T> input_, dx1_, dx2_, zeros_;
};

template <class T>
class Decoder {
 public:
  Decoder(const NetConfig& c, const std::vector<ImageShape>& trunk_shapes);
  void init(NumpyRandomState& rng);
  const T* forward(const T* z, int batch) { return stack.forward(arena, z, batch); }
  void backward(const T* drecon, T* dz, int batch) { stack.backward(arena, drecon, dz, batch); }

  Arena<T> arena;
  DeconvStack<T> stack;
};

}  // namespace rcac::nn
