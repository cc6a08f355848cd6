// modules.h — the building blocks the networks are made of, each registering its tensors in a network's arena
// and owning activation buffers sized once for a maximum batch:
//   ConvTrunk   x[B,C,H,W] → 4× (conv3×3 + ReLU), first stride 2     (SAC-AE's encoder convs)
//   FeatureHead h[B,D] → Linear(D→F) → LayerNorm → tanh              (encoder / actor heads)
//   Mlp         x[B,I] → Linear → ReLU → … → Linear                    (actor and Q trunks)
//   DeconvStack z[B,F] → Linear + ReLU → 3× (deconv + ReLU) → deconv s2 (SAC-AE's decoder)
// Forward keeps pointers to its inputs: they must stay unchanged until backward. Backward accumulates parameter
// gradients and overwrites input gradients (null = not needed).
#pragma once

#include <string>
#include <vector>

#include "common/nn/arena.h"
#include "common/nn/bf16.h"
#include "common/nn/conv2d.h"
#include "common/nn/conv_transpose2d.h"
#include "common/nn/linear.h"
#include "common/numpy_random.h"

namespace rcac::nn {

struct ImageShape {
  int channels, height, width;
  size_t size() const { return static_cast<size_t>(channels) * height * width; }
};

template <class T>
class ConvTrunk {
 public:
  ConvTrunk(Arena<T>& arena, const std::string& prefix, ImageShape in, int filters, int layers, int max_batch);
  void init(Arena<T>& arena, NumpyRandomState& rng);
  const T* forward(Arena<T>& arena, const T* x, int batch);       // returns [B, filters, h, w] (post-ReLU)
  // The same output without touching the activations kept for backward (own ping-pong buffers): for passes that
  // need no gradient, such as a′ ~ π(o′) between a forward and its backward.
  const T* forward_detached(Arena<T>& arena, const T* x, int batch);
  void backward(Arena<T>& arena, const T* dout, T* dx, int batch);  // dout is modified (ReLU backward in place)
  ImageShape out_shape() const { return shapes_.back(); }
  size_t out_size() const { return out_shape().size(); }
  const std::vector<ImageShape>& shapes() const { return shapes_; }  // input, then each layer's output
  const Conv2dShape conv_shape(int layer, int batch) const;
  int first_tensor() const { return w_.front(); }
  int last_tensor() const { return b_.back(); }
  Scratch<T>& scratch() { return scratch_; }
  // Inference between weight refreshes: packed kernels are reused until the next freeze_weights() (call it again
  // after every weight change) or thaw_weights(). Never leave it on while training.
  void freeze_weights() { scratch_.freeze(); }
  void thaw_weights() { scratch_.thaw(); }
  // The products of the convs (kBf16: bf16 operands, fp32 accumulation; float AVX-512 layers only).
  Precision precision = Precision::kFp32;

 private:
  std::vector<ImageShape> shapes_;
  std::vector<int> w_, b_;
  std::vector<std::vector<T>> act_;  // post-ReLU output of each layer
  std::vector<T> grad_;              // gradient w.r.t. an intermediate layer's output
  std::vector<T> detached_;          // two buffers of the largest layer output, for forward_detached
  const T* x_ = nullptr;
  int max_batch_;
  Scratch<T> scratch_;
};

template <class T>
class FeatureHead {
 public:
  FeatureHead(Arena<T>& arena, const std::string& prefix, int in, int features, int max_batch);
  void init(Arena<T>& arena, NumpyRandomState& rng);
  const T* forward(Arena<T>& arena, const T* x, int batch);  // [B, F] after tanh
  void backward(Arena<T>& arena, const T* dout, T* dx, int batch);
  // Inference between weight refreshes: batch-1 forward passes use a transposed copy of the weight matrix made
  // here and skip zero inputs (biases and LayerNorm are read live). Call again after every weight change — a
  // stale copy would mix old and new weights; thaw_weights() returns to the training path.
  void freeze_weights(const Arena<T>& arena);
  void thaw_weights() { frozen_ = false; }
  int features() const { return features_; }
  const T* pre_tanh() const { return ln_.data(); }
  // The Linear layer's products on bf16 operands, summed in float (float heads; the encoder's head in a bf16
  // learner whose layers are Bf16Layers::kAll).
  bool bf16 = false;
  const T* out() const { return out_.data(); }

 private:
  int in_, features_, max_batch_;
  int w_, b_, g_, beta_;
  std::vector<T> fc_, ln_, out_, mean_, rstd_, d1_, d2_;
  std::vector<T> wt_, partial_;  // frozen: transposed weights, per-thread partial sums
  bool frozen_ = false;
  const T* x_ = nullptr;
};

template <class T>
class Mlp {
 public:
  // sizes = {in, hidden..., out}; ReLU after every layer but the last.
  Mlp(Arena<T>& arena, const std::string& prefix, std::vector<int> sizes, int max_batch);
  void init(Arena<T>& arena, NumpyRandomState& rng);
  const T* forward(Arena<T>& arena, const T* x, int batch);
  void backward(Arena<T>& arena, const T* dout, T* dx, int batch);
  int in() const { return sizes_.front(); }
  int out() const { return sizes_.back(); }
  double flops_forward(int batch) const;
  // As FeatureHead::freeze_weights: batch-1 inference over transposed weights, skipping the zeros ReLU made.
  void freeze_weights(const Arena<T>& arena);
  void thaw_weights() { frozen_ = false; }

 private:
  std::vector<int> sizes_, w_, b_;
  std::vector<std::vector<T>> act_;
  std::vector<T> ga_, gb_;
  std::vector<std::vector<T>> wt_;
  std::vector<T> partial_;
  bool frozen_ = false;
  const T* x_ = nullptr;
};

template <class T>
class DeconvStack {
 public:
  // Mirrors a ConvTrunk: z[B,F] → [B, filters, h, w] of the trunk's output → … → [B, C, H, W] of its input.
  DeconvStack(Arena<T>& arena, const std::string& prefix, int features, const std::vector<ImageShape>& trunk_shapes,
              int max_batch);
  void init(Arena<T>& arena, NumpyRandomState& rng);
  const T* forward(Arena<T>& arena, const T* z, int batch);
  void backward(Arena<T>& arena, const T* dout, T* dz, int batch);
  ConvTranspose2dShape deconv_shape(int layer, int batch) const;
  bool fc_bf16() const;  // whether the Linear layer's products are bf16
  int layers() const { return static_cast<int>(shapes_.size()) - 1; }
  Precision precision = Precision::kFp32;  // of the deconvolutions' products, as ConvTrunk::precision
  // With kBf16: kConvs leaves the Linear layer and the strided last deconvolution in fp32, kAll rounds them too.
  Bf16Layers bf16_layers = Bf16Layers::kAll;

 private:
  int features_, max_batch_;
  std::vector<ImageShape> shapes_;  // [0] = the fc output reshaped, then each deconv's output
  std::vector<int> strides_, paddings_;
  int fc_w_, fc_b_;
  std::vector<int> w_, b_;
  std::vector<std::vector<T>> act_;
  std::vector<T> ga_, gb_;
  const T* z_ = nullptr;
  Scratch<T> scratch_;
};

}  // namespace rcac::nn
