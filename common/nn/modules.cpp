// modules.cpp — ConvTrunk, FeatureHead, Mlp and DeconvStack (see modules.h). All buffers are sized in the
// constructors; forward/backward never allocate.
#include "common/nn/modules.h"

#include <algorithm>
#include <stdexcept>

#include "common/nn/activations.h"
#include "common/nn/init.h"
#include "common/nn/layer_norm.h"
#include "common/nn/parallel.h"

namespace rcac::nn {

namespace {
void check_batch(int batch, int max_batch, const char* who) {
  if (batch < 1 || batch > max_batch)
    throw std::invalid_argument(std::string(who) + ": batch " + std::to_string(batch) + " outside 1.." +
                                std::to_string(max_batch));
}
template <class T>
void init_linear(Arena<T>& a, int w, int b, NumpyRandomState& rng) {
  const auto& s = a.info(w).shape;
  orthogonal_init(a.param(w), s[0], s[1], 1.0, rng);
  std::fill(a.param(b), a.param(b) + a.info(b).size, T(0));
}
}  // namespace

// ---------------------------------------------------------------- ConvTrunk
template <class T>
ConvTrunk<T>::ConvTrunk(Arena<T>& arena, const std::string& prefix, ImageShape in, int filters, int layers,
                        int max_batch)
    : max_batch_(max_batch) {
  shapes_.push_back(in);
  size_t biggest = 0;
  for (int i = 0; i < layers; ++i) {
    const ImageShape& p = shapes_.back();
    const int s = i == 0 ? 2 : 1;
    const ImageShape o{filters, (p.height - 3) / s + 1, (p.width - 3) / s + 1};
    if (p.height < 3 || p.width < 3 || o.height < 1 || o.width < 1)
      throw std::invalid_argument("image " + std::to_string(in.height) + "x" + std::to_string(in.width) +
                                  " is too small for " + std::to_string(layers) + " conv layers");
    w_.push_back(arena.add(prefix + "conv" + std::to_string(i) + ".w", {filters, p.channels, 3, 3}));
    b_.push_back(arena.add(prefix + "conv" + std::to_string(i) + ".b", {filters}));
    shapes_.push_back(o);
    act_.emplace_back(o.size() * max_batch);
    biggest = std::max(biggest, o.size());
  }
  grad_.resize(2 * biggest * max_batch);
  detached_.resize(2 * biggest * max_batch);
}

template <class T>
const T* ConvTrunk<T>::forward_detached(Arena<T>& a, const T* x, int batch) {
  check_batch(batch, max_batch_, "ConvTrunk");
  T* bufs[2] = {detached_.data(), detached_.data() + detached_.size() / 2};
  const T* in = x;
  for (size_t i = 0; i < w_.size(); ++i) {
    T* out = bufs[i % 2];
    conv2d_forward(out, in, a.param(w_[i]), a.param(b_[i]), conv_shape(static_cast<int>(i), batch), scratch_);
    in = out;
  }
  return in;
}

template <class T>
const Conv2dShape ConvTrunk<T>::conv_shape(int i, int batch) const {
  Conv2dShape s{batch, shapes_[i].channels, shapes_[i].height, shapes_[i].width, shapes_[i + 1].channels,
                i == 0 ? 2 : 1, /*relu=*/true};  // every trunk conv is followed by a ReLU, applied as it is stored
  s.bf16 = precision == Precision::kBf16;
  return s;
}

template <class T>
void ConvTrunk<T>::init(Arena<T>& a, NumpyRandomState& rng) {
  for (size_t i = 0; i < w_.size(); ++i) {
    delta_orthogonal_init(a.param(w_[i]), shapes_[i + 1].channels, shapes_[i].channels, kReluGain, rng);
    std::fill(a.param(b_[i]), a.param(b_[i]) + a.info(b_[i]).size, T(0));
  }
}

template <class T>
const T* ConvTrunk<T>::forward(Arena<T>& a, const T* x, int batch) {
  check_batch(batch, max_batch_, "ConvTrunk");
  x_ = x;
  const T* in = x;
  for (size_t i = 0; i < w_.size(); ++i) {
    conv2d_forward(act_[i].data(), in, a.param(w_[i]), a.param(b_[i]), conv_shape(static_cast<int>(i), batch),
                   scratch_);
    in = act_[i].data();
  }
  return in;
}

template <class T>
void ConvTrunk<T>::backward(Arena<T>& a, const T* dout, T* dx, int batch) {
  T* g = grad_.data();
  T* h = grad_.data() + grad_.size() / 2;
  const int L = static_cast<int>(w_.size());
  relu_backward(g, dout, act_[L - 1].data(), shapes_[L].size() * batch);
  for (int i = L - 1; i >= 0; --i) {
    const T* in = i == 0 ? x_ : act_[i - 1].data();
    T* din = i == 0 ? dx : h;
    Conv2dShape s = conv_shape(i, batch);
    s.input_relu = i > 0;  // the previous layer's ReLU backward, fused into this layer's input gradient
    conv2d_backward(din, a.grad(w_[i]), a.grad(b_[i]), g, in, a.param(w_[i]), s, scratch_);
    if (i > 0) std::swap(g, h);
  }
}

// ---------------------------------------------------------------- FeatureHead
template <class T>
FeatureHead<T>::FeatureHead(Arena<T>& arena, const std::string& prefix, int in, int features, int max_batch)
    : in_(in), features_(features), max_batch_(max_batch) {
  w_ = arena.add(prefix + "fc.w", {features, in});
  b_ = arena.add(prefix + "fc.b", {features});
  g_ = arena.add(prefix + "ln.g", {features});
  beta_ = arena.add(prefix + "ln.b", {features});
  const size_t n = static_cast<size_t>(features) * max_batch;
  fc_.resize(n), ln_.resize(n), out_.resize(n), d1_.resize(n), d2_.resize(n);
  mean_.resize(max_batch), rstd_.resize(max_batch);
}

template <class T>
void FeatureHead<T>::init(Arena<T>& a, NumpyRandomState& rng) {
  init_linear(a, w_, b_, rng);
  std::fill(a.param(g_), a.param(g_) + features_, T(1));
  std::fill(a.param(beta_), a.param(beta_) + features_, T(0));
}

namespace {
// wt [I×O] ← w [O×I]
template <class T>
void transpose_into(std::vector<T>& wt, const T* w, int O, int I) {
  wt.resize(static_cast<size_t>(O) * I);
  for (int o = 0; o < O; ++o)
    for (int i = 0; i < I; ++i) wt[static_cast<size_t>(i) * O + o] = w[static_cast<size_t>(o) * I + i];
}
}  // namespace

template <class T>
void FeatureHead<T>::freeze_weights(const Arena<T>& a) {
  transpose_into(wt_, a.param(w_), features_, in_);
  partial_.assign(static_cast<size_t>(threads()) * sparse_stride(features_), T(0));
  frozen_ = true;
}

template <class T>
const T* FeatureHead<T>::forward(Arena<T>& a, const T* x, int batch) {
  check_batch(batch, max_batch_, "FeatureHead");
  x_ = x;
  if (frozen_ && batch == 1 && static_cast<size_t>(threads()) * sparse_stride(features_) <= partial_.size())
    linear_forward_sparse_t(fc_.data(), x, wt_.data(), a.param(b_), in_, features_, partial_.data());
  else
    linear_forward(fc_.data(), x, a.param(w_), a.param(b_), {batch, in_, features_, bf16});
  layer_norm_forward(ln_.data(), mean_.data(), rstd_.data(), fc_.data(), a.param(g_), a.param(beta_), batch,
                     features_);
  tanh_forward(out_.data(), ln_.data(), static_cast<size_t>(batch) * features_);
  return out_.data();
}

template <class T>
void FeatureHead<T>::backward(Arena<T>& a, const T* dout, T* dx, int batch) {
  tanh_backward(d1_.data(), dout, out_.data(), static_cast<size_t>(batch) * features_);
  layer_norm_backward(d2_.data(), a.grad(g_), a.grad(beta_), d1_.data(), fc_.data(), mean_.data(), rstd_.data(),
                      a.param(g_), batch, features_);
  linear_backward(dx, a.grad(w_), a.grad(b_), d2_.data(), x_, a.param(w_), {batch, in_, features_, bf16});
}

// ---------------------------------------------------------------- Mlp
template <class T>
Mlp<T>::Mlp(Arena<T>& arena, const std::string& prefix, std::vector<int> sizes, int max_batch)
    : sizes_(std::move(sizes)) {
  int widest = 0;
  for (size_t i = 0; i + 1 < sizes_.size(); ++i) {
    w_.push_back(arena.add(prefix + "fc" + std::to_string(i) + ".w", {sizes_[i + 1], sizes_[i]}));
    b_.push_back(arena.add(prefix + "fc" + std::to_string(i) + ".b", {sizes_[i + 1]}));
    act_.emplace_back(static_cast<size_t>(sizes_[i + 1]) * max_batch);
    widest = std::max(widest, sizes_[i + 1]);
  }
  ga_.resize(static_cast<size_t>(widest) * max_batch);
  gb_.resize(static_cast<size_t>(widest) * max_batch);
}

template <class T>
void Mlp<T>::init(Arena<T>& a, NumpyRandomState& rng) {
  for (size_t i = 0; i < w_.size(); ++i) init_linear(a, w_[i], b_[i], rng);
}

template <class T>
double Mlp<T>::flops_forward(int batch) const {
  double f = 0;
  for (size_t i = 0; i + 1 < sizes_.size(); ++i) f += 2.0 * batch * sizes_[i] * sizes_[i + 1];
  return f;
}

template <class T>
void Mlp<T>::freeze_weights(const Arena<T>& a) {
  wt_.resize(w_.size());
  int widest = 0;
  for (size_t i = 0; i < w_.size(); ++i) {
    transpose_into(wt_[i], a.param(w_[i]), sizes_[i + 1], sizes_[i]);
    widest = std::max(widest, sizes_[i + 1]);
  }
  partial_.assign(static_cast<size_t>(threads()) * sparse_stride(widest), T(0));
  frozen_ = true;
}

template <class T>
const T* Mlp<T>::forward(Arena<T>& a, const T* x, int batch) {
  x_ = x;
  const T* in = x;
  const size_t L = w_.size();
  const bool sparse = frozen_ && batch == 1 &&
                      static_cast<size_t>(threads()) *
                              sparse_stride(*std::max_element(sizes_.begin() + 1, sizes_.end())) <=
                          partial_.size();
  for (size_t i = 0; i < L; ++i) {
    if (sparse)
      linear_forward_sparse_t(act_[i].data(), in, wt_[i].data(), a.param(b_[i]), sizes_[i], sizes_[i + 1],
                              partial_.data());
    else
      linear_forward(act_[i].data(), in, a.param(w_[i]), a.param(b_[i]), {batch, sizes_[i], sizes_[i + 1]});
    if (i + 1 < L) relu_forward(act_[i].data(), act_[i].data(), static_cast<size_t>(batch) * sizes_[i + 1]);
    in = act_[i].data();
  }
  return in;
}

template <class T>
void Mlp<T>::backward(Arena<T>& a, const T* dout, T* dx, int batch) {
  const int L = static_cast<int>(w_.size());
  const T* g = dout;
  T* bufs[2] = {ga_.data(), gb_.data()};
  int next = 0;
  for (int i = L - 1; i >= 0; --i) {
    const T* in = i == 0 ? x_ : act_[i - 1].data();
    T* din = i == 0 ? dx : bufs[next];
    linear_backward(din, a.grad(w_[i]), a.grad(b_[i]), g, in, a.param(w_[i]), {batch, sizes_[i], sizes_[i + 1]});
    if (i > 0) {
      relu_backward(din, din, act_[i - 1].data(), static_cast<size_t>(batch) * sizes_[i]);
      g = din;
      next ^= 1;
    }
  }
}

// ---------------------------------------------------------------- DeconvStack
template <class T>
DeconvStack<T>::DeconvStack(Arena<T>& arena, const std::string& prefix, int features,
                            const std::vector<ImageShape>& trunk, int max_batch)
    : features_(features), max_batch_(max_batch) {
  const int L = static_cast<int>(trunk.size()) - 1;
  shapes_.push_back(trunk[L]);
  fc_w_ = arena.add(prefix + "fc.w", {static_cast<int>(trunk[L].size()), features});
  fc_b_ = arena.add(prefix + "fc.b", {static_cast<int>(trunk[L].size())});
  act_.emplace_back(trunk[L].size() * max_batch);
  size_t biggest = trunk[L].size();
  for (int j = 0; j < L; ++j) {
    const ImageShape& from = trunk[L - j];
    const ImageShape& to = trunk[L - 1 - j];
    const int s = (L - 1 - j) == 0 ? 2 : 1;
    const int pad = to.height - ((from.height - 1) * s + 3);
    const int pad_w = to.width - ((from.width - 1) * s + 3);
    if (pad < 0 || pad >= s || pad_w != pad)
      throw std::invalid_argument("decoder cannot mirror the encoder for this image size");
    w_.push_back(arena.add(prefix + "deconv" + std::to_string(j) + ".w", {from.channels, to.channels, 3, 3}));
    b_.push_back(arena.add(prefix + "deconv" + std::to_string(j) + ".b", {to.channels}));
    strides_.push_back(s);
    paddings_.push_back(pad);
    shapes_.push_back(to);
    act_.emplace_back(to.size() * max_batch);
    biggest = std::max(biggest, to.size());
  }
  ga_.resize(biggest * max_batch);
  gb_.resize(biggest * max_batch);
}

template <class T>
ConvTranspose2dShape DeconvStack<T>::deconv_shape(int j, int batch) const {
  ConvTranspose2dShape s{batch, shapes_[j].channels, shapes_[j].height, shapes_[j].width, shapes_[j + 1].channels,
                         strides_[j], paddings_[j]};
  s.bf16 = precision == Precision::kBf16 && (s.stride == 1 || bf16_layers == Bf16Layers::kAll);
  return s;
}

template <class T>
bool DeconvStack<T>::fc_bf16() const {
  return precision == Precision::kBf16 && bf16_layers == Bf16Layers::kAll;
}

template <class T>
void DeconvStack<T>::init(Arena<T>& a, NumpyRandomState& rng) {
  init_linear(a, fc_w_, fc_b_, rng);
  for (size_t j = 0; j < w_.size(); ++j) {
    delta_orthogonal_init(a.param(w_[j]), shapes_[j].channels, shapes_[j + 1].channels, kReluGain, rng);
    std::fill(a.param(b_[j]), a.param(b_[j]) + a.info(b_[j]).size, T(0));
  }
}

template <class T>
const T* DeconvStack<T>::forward(Arena<T>& a, const T* z, int batch) {
  check_batch(batch, max_batch_, "DeconvStack");
  z_ = z;
  const int n0 = static_cast<int>(shapes_[0].size());
  linear_forward(act_[0].data(), z, a.param(fc_w_), a.param(fc_b_), {batch, features_, n0, fc_bf16()});
  relu_forward(act_[0].data(), act_[0].data(), static_cast<size_t>(n0) * batch);
  const int L = layers();
  for (int j = 0; j < L; ++j) {
    ConvTranspose2dShape s = deconv_shape(j, batch);
    s.relu = j + 1 < L;  // ReLU after every deconv but the last, fused into the store
    conv_transpose2d_forward(act_[j + 1].data(), act_[j].data(), a.param(w_[j]), a.param(b_[j]), s, scratch_);
  }
  return act_[L].data();
}

template <class T>
void DeconvStack<T>::backward(Arena<T>& a, const T* dout, T* dz, int batch) {
  const int L = layers();
  const T* g = dout;
  T* bufs[2] = {ga_.data(), gb_.data()};
  int next = 0;
  for (int j = L - 1; j >= 0; --j) {
    T* din = bufs[next];
    ConvTranspose2dShape s = deconv_shape(j, batch);
    s.input_relu = true;  // every deconv's input came out of a ReLU: its backward is fused into din
    conv_transpose2d_backward(din, a.grad(w_[j]), a.grad(b_[j]), g, act_[j].data(), a.param(w_[j]), s, scratch_);
    g = din;
    next ^= 1;
  }
  const int n0 = static_cast<int>(shapes_[0].size());
  linear_backward(dz, a.grad(fc_w_), a.grad(fc_b_), g, z_, a.param(fc_w_), {batch, features_, n0, fc_bf16()});
}

template class ConvTrunk<float>;
template class ConvTrunk<double>;
template class FeatureHead<float>;
template class FeatureHead<double>;
template class Mlp<float>;
template class Mlp<double>;
template class DeconvStack<float>;
template class DeconvStack<double>;

}  // namespace rcac::nn
