// networks.cpp — composition of the modules into SAC-AE's networks; arenas are finalized in the constructors,
// and every buffer is sized there for max_batch.
#include "common/nn/networks.h"

#include <algorithm>
#include <cstring>

#include "common/nn/tanh_gaussian.h"

namespace rcac::nn {

template <class T>
void pixels_to_input(T* x, const uint8_t* obs, size_t n) {
  const T scale = T(1) / T(255);
  for (size_t i = 0; i < n; ++i) x[i] = static_cast<T>(obs[i]) * scale;
}

// ---------------------------------------------------------------- Encoder
template <class T>
Encoder<T>::Encoder(const NetConfig& c)
    : trunk(arena, "", c.image(), c.filters, c.conv_layers, c.max_batch),
      head(arena, "head.", static_cast<int>(trunk.out_size()), c.feature_dim, c.max_batch) {
  arena.finalize();
  trunk.precision = c.precision;
  head.bf16 = c.precision == Precision::kBf16 && c.bf16_layers == Bf16Layers::kAll;
  dconv_.resize(trunk.out_size() * c.max_batch);
}

template <class T>
void Encoder<T>::init(NumpyRandomState& rng) {
  trunk.init(arena, rng);
  head.init(arena, rng);
}

template <class T>
void Encoder<T>::backward(const T* dz, int batch) {
  head.backward(arena, dz, dconv_.data(), batch);
  trunk.backward(arena, dconv_.data(), nullptr, batch);
}

template <class T>
std::span<T> Encoder<T>::conv_params() {
  const auto& last = arena.info(trunk.last_tensor());
  return arena.params().subspan(0, last.offset + last.size);
}
template <class T>
std::span<const T> Encoder<T>::conv_params() const {
  const auto& last = arena.info(trunk.last_tensor());
  return arena.params().subspan(0, last.offset + last.size);
}

// ---------------------------------------------------------------- Actor
template <class T>
Actor<T>::Actor(const NetConfig& c, size_t conv_out_size)
    : head(c.actor_head ? std::make_unique<FeatureHead<T>>(arena, "head.", static_cast<int>(conv_out_size),
                                                           c.feature_dim, c.max_batch)
                        : nullptr),
      mlp(arena, "mlp.",
          {c.actor_head ? c.feature_dim : static_cast<int>(conv_out_size), c.hidden, c.hidden, 2 * c.action_dim},
          c.max_batch),
      A_(c.action_dim),
      log_std_min_(c.log_std_min),
      log_std_max_(c.log_std_max) {
  arena.add_extra_grads(1);  // the trainer's log α gradient, averaged with π's in one block (learner/sac_agent.cpp)
  arena.finalize();
  if (head) head->bf16 = c.precision == Precision::kBf16 && c.bf16_layers == Bf16Layers::kAll;
  const size_t n = static_cast<size_t>(c.max_batch) * A_;
  action_.resize(n), log_std_.resize(n), log_pi_.resize(c.max_batch), dout_.resize(2 * n);
  dh_.resize(static_cast<size_t>(c.max_batch) * c.feature_dim);
}

template <class T>
void Actor<T>::init(NumpyRandomState& rng) {
  if (head) head->init(arena, rng);
  mlp.init(arena, rng);
}

template <class T>
void Actor<T>::forward(const T* conv_out, const T* eps, int batch) {
  eps_ = eps;
  const T* h = head ? head->forward(arena, conv_out, batch) : conv_out;
  out_ = mlp.forward(arena, h, batch);
  tanh_gaussian_forward(action_.data(), log_pi_.data(), log_std_.data(), out_, eps,
                        {batch, A_, log_std_min_, log_std_max_});
}

template <class T>
void Actor<T>::backward(const T* d_action, const T* d_log_pi, int batch) {
  tanh_gaussian_backward(dout_.data(), d_action, d_log_pi, out_, eps_, action_.data(), log_std_.data(),
                         {batch, A_, log_std_min_, log_std_max_});
  mlp.backward(arena, dout_.data(), head ? dh_.data() : nullptr, batch);
  if (head) head->backward(arena, dh_.data(), nullptr, batch);  // detached: no gradient into the conv features
}

// ---------------------------------------------------------------- Critic
template <class T>
Critic<T>::Critic(const NetConfig& c)
    : head1(arena, "q1.", {c.feature_dim + c.action_dim, c.hidden, c.hidden, 1}, c.max_batch),
      head2(arena, "q2.", {c.feature_dim + c.action_dim, c.hidden, c.hidden, 1}, c.max_batch),
      F_(c.feature_dim),
      A_(c.action_dim) {
  arena.finalize();
  const size_t n = static_cast<size_t>(c.max_batch) * (F_ + A_);
  input_.resize(n), dx1_.resize(n), dx2_.resize(n), zeros_.assign(c.max_batch, T(0));
}

template <class T>
void Critic<T>::init(NumpyRandomState& rng) {
  head1.init(arena, rng);
  head2.init(arena, rng);
}

template <class T>
void Critic<T>::forward(const T* z, const T* action, int batch) {
  const int W = F_ + A_;
  for (int n = 0; n < batch; ++n) {  // input = [z | a]
    std::memcpy(input_.data() + static_cast<size_t>(n) * W, z + static_cast<size_t>(n) * F_, sizeof(T) * F_);
    std::memcpy(input_.data() + static_cast<size_t>(n) * W + F_, action + static_cast<size_t>(n) * A_,
                sizeof(T) * A_);
  }
  q1_ = head1.forward(arena, input_.data(), batch);
  q2_ = head2.forward(arena, input_.data(), batch);
}

template <class T>
void Critic<T>::backward(const T* dq1, const T* dq2, T* dz, T* daction, int batch) {
  const bool want_input = dz || daction;
  head1.backward(arena, dq1 ? dq1 : zeros_.data(), want_input ? dx1_.data() : nullptr, batch);
  head2.backward(arena, dq2 ? dq2 : zeros_.data(), want_input ? dx2_.data() : nullptr, batch);
  if (!want_input) return;
  const int W = F_ + A_;
  for (int n = 0; n < batch; ++n) {
    const T* a = dx1_.data() + static_cast<size_t>(n) * W;
    const T* b = dx2_.data() + static_cast<size_t>(n) * W;
    if (dz)
      for (int i = 0; i < F_; ++i) dz[static_cast<size_t>(n) * F_ + i] = a[i] + b[i];
    if (daction)
      for (int i = 0; i < A_; ++i) daction[static_cast<size_t>(n) * A_ + i] = a[F_ + i] + b[F_ + i];
  }
}

// ---------------------------------------------------------------- Decoder
template <class T>
Decoder<T>::Decoder(const NetConfig& c, const std::vector<ImageShape>& trunk_shapes)
    : stack(arena, "", c.feature_dim, trunk_shapes, c.max_batch) {
  arena.finalize();
  stack.precision = c.precision;
  stack.bf16_layers = c.bf16_layers;
}

template <class T>
void Decoder<T>::init(NumpyRandomState& rng) {
  stack.init(arena, rng);
}

template void pixels_to_input<float>(float*, const uint8_t*, size_t);
template void pixels_to_input<double>(double*, const uint8_t*, size_t);
template class Encoder<float>;
template class Encoder<double>;
template class Actor<float>;
template class Actor<double>;
template class Critic<float>;
template class Critic<double>;
template class Decoder<float>;
template class Decoder<double>;

}  // namespace rcac::nn
