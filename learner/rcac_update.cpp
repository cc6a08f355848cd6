// rcac_update.cpp — the update schedule of docs/design.md §1 over SacAgent, the shared encoder and the decoder.
// Where docs/design.md is silent this follows sac_ae.py and says so. Never reorders the steps: r_cure comes from the
// RAE step of the same batch, and the curious critic sees the encoder after the task critic's step. Each step
// takes its inputs by name; g_φ(o) is recomputed whenever φ changed (encode_obs), never taken from a buffer an
// earlier step happened to leave.
#include "learner/rcac_update.h"

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <cstring>
#include <limits>
#include <stdexcept>

#include "common/nn/kernel_choice.h"
#include "common/policy.h"
#include "learner/finite_guard.h"
#include "learner/rae_loss.h"
#include "learner/state_hash.h"
#include "learner/test_faults.h"

namespace rcac::learner {

namespace {
SacConfig sac_config(const TrainConfig& c) {
  SacConfig s;
  s.gamma = c.discount;
  s.init_alpha = c.init_temperature;
  s.alpha_lr = c.alpha_lr, s.alpha_beta = c.alpha_beta;
  s.actor_lr = c.actor_lr, s.actor_beta = c.actor_beta;
  s.critic_lr = c.critic_lr, s.critic_beta = c.critic_beta;
  return s;
}
}  // namespace

void RcacLearner::set_precision(nn::Precision p, nn::Bf16Layers layers) {
  for (nn::Encoder<float>* e : {enc_.get(), enc_target_.get()})
    if (e) e->trunk.precision = p, e->head.bf16 = p == nn::Precision::kBf16 && layers == nn::Bf16Layers::kAll;
  if (dec_) dec_->stack.precision = p, dec_->stack.bf16_layers = layers;
  for (SacAgent* s : {task_.get(), cure_.get()})
    if (s && s->pi.head) s->pi.head->bf16 = p == nn::Precision::kBf16 && layers == nn::Bf16Layers::kAll;
}

namespace {
int local_batch_of(const TrainConfig& c, const DataParallel& dp) {
  if (dp.ranks < 1 || dp.rank < 0 || dp.rank >= dp.ranks)
    throw std::invalid_argument("rank " + std::to_string(dp.rank) + " of " + std::to_string(dp.ranks));
  if (dp.ranks > 1 && !dp.reducer) throw std::invalid_argument("a data-parallel learner needs a gradient reducer");
  if (c.batch_size % dp.ranks != 0)
    throw std::invalid_argument("batch_size " + std::to_string(c.batch_size) + " does not split over " +
                                std::to_string(dp.ranks) + " ranks: use a multiple of " + std::to_string(dp.ranks));
  return static_cast<int>(c.batch_size / dp.ranks);
}
}  // namespace

RcacLearner::RcacLearner(const TrainConfig& c, int obs_dim, int action_dim, DataParallel dp)
    : c_(c), obs_dim_(obs_dim), A_(action_dim), dp_(dp), local_batch_(local_batch_of(c, dp)),
      noise_(static_cast<uint32_t>(c.seed) ^ 0x5AC5AC5Au) {
  NumpyRandomState init_rng(static_cast<uint32_t>(c.seed));
  const int B = local_batch_;
  nn::NetConfig n = net_config(c, action_dim, B);
  // The learner's conv/deconv products follow `precision` (validated with the CPU's flags); the actors' batch-1
  // inference (common/policy.cpp) stays fp32.
  if (!nn::parse_precision(c.precision, &n.precision)) throw std::invalid_argument("precision: " + c.precision);
  // The kernels the config names (config.yaml names those that ran the run; "auto" is this machine's default).
  const nn::KernelChoice kernels = nn::choose_kernels(c.conv_kernel, c.bf16_kernel, n.precision);
  nn::use_kernels(kernels);
  n.bf16_layers = kernels.layers;
  if (c.pixels()) {
    enc_ = std::make_unique<nn::Encoder<float>>(n);
    enc_target_ = std::make_unique<nn::Encoder<float>>(n);
    dec_ = std::make_unique<nn::Decoder<float>>(n, enc_->trunk.shapes());
    enc_->init(init_rng);
    dec_->init(init_rng);
    enc_target_->arena.copy_params_from(enc_->arena);
    const size_t ne = enc_->arena.size();
    // sac_ae.py: encoder_optimizer = Adam(lr=encoder_lr); decoder_optimizer = Adam(lr, weight_decay=λ_θ);
    // critic_optimizer = Adam(critic params incl. the encoder, lr, betas=(critic_beta, 0.999)). The curious
    // critic's optimizer holds φ too, with its own moments (one optimizer per critic, as two Critic modules).
    enc_rae_opt_ = std::make_unique<nn::Adam<float>>(ne, nn::AdamConfig{c.encoder_lr, 0.9, 0.999, 1e-8, 0.0});
    dec_opt_ = std::make_unique<nn::Adam<float>>(
        dec_->arena.size(), nn::AdamConfig{c.decoder_lr, 0.9, 0.999, 1e-8, c.decoder_weight_lambda});
    enc_task_opt_ = std::make_unique<nn::Adam<float>>(ne, nn::AdamConfig{c.critic_lr, c.critic_beta, 0.999, 1e-8, 0});
    if (c.curious())
      enc_cure_opt_ = std::make_unique<nn::Adam<float>>(ne, nn::AdamConfig{c.critic_lr, c.critic_beta, 0.999, 1e-8, 0});
    task_ = std::make_unique<SacAgent>("task", n, enc_->conv_out_size(), sac_config(c), init_rng);
    if (c.curious()) cure_ = std::make_unique<SacAgent>("cure", n, enc_->conv_out_size(), sac_config(c), init_rng);
    const size_t P = n.image().size() * B;
    x_.resize(P), x_next_.resize(P), target_.resize(P), drec_.resize(P);
    dz_.resize(static_cast<size_t>(B) * n.feature_dim), dz2_.resize(dz_.size());
  } else {
    n.feature_dim = obs_dim;  // the critic's features are the state itself
    task_ = std::make_unique<SacAgent>("task", n, static_cast<size_t>(obs_dim), sac_config(c), init_rng);
    state_.resize(static_cast<size_t>(B) * obs_dim), state_next_.resize(state_.size());
  }
  J_.resize(B), J_newest_.resize(B), r_cure_.resize(B), reward_.resize(B), eps_.resize(static_cast<size_t>(B) * A_);
  task_->set_reducer(dp.reducer);
  if (cure_) cure_->set_reducer(dp.reducer);
}

// Everything save() writes but r_cure's running std (per rank, by design), in place: see state_hash.h.
uint64_t RcacLearner::state_hash() const {
  StateHasher h;
  h.pod(updates_);
  h.pod(noise_.state());
  auto adam = [&](const nn::Adam<float>& a) {
    h.span(a.m()), h.span(a.v());
    h.pod(a.steps());
  };
  auto agent = [&](const SacAgent& a) {
    h.span(a.q.arena.params()), h.span(a.q_target.arena.params()), h.span(a.pi.arena.params());
    adam(a.q_opt), adam(a.pi_opt);
    h.pod(a.log_alpha.value[0]);
    adam(a.log_alpha.opt);
  };
  agent(*task_);
  if (cure_) agent(*cure_);
  if (enc_) {
    h.span(enc_->arena.params()), h.span(enc_target_->arena.params()), h.span(dec_->arena.params());
    adam(*enc_rae_opt_), adam(*dec_opt_), adam(*enc_task_opt_);
    if (enc_cure_opt_) adam(*enc_cure_opt_);
  }
  return h.value();
}

RcacLearner::~RcacLearner() = default;

void RcacLearner::fill_noise(std::vector<float>& eps, int B) {
  // Every rank draws the global batch's noise and keeps its own rows, so N ranks draw what one learner would.
  const int first = dp_.rank * B * A_, end = first + B * A_, all = dp_.ranks * B * A_;
  for (int i = 0; i < all; ++i) {
    const double v = noise_.randn();
    if (i >= first && i < end) eps[i - first] = static_cast<float>(v);
  }
}

void RcacLearner::encoder_backward(const char* what, int B) {
  enc_->backward(dz_.data(), B);
  check_local(dp_.reducer, what, enc_->arena.grads());
}

void RcacLearner::encoder_apply(nn::Adam<float>& opt) {
  opt.step(enc_->arena.params(), enc_->arena.grads());
  enc_->arena.zero_grad();
  ++encoder_steps_;
}

UpdateStats RcacLearner::update(const ipc::SampleBatch& b) {
  const auto t0 = std::chrono::steady_clock::now();
  UpdateStats s;
  s.update = updates_;
  if (b.size != local_batch_)
    throw std::invalid_argument("batch of " + std::to_string(b.size) + ", the learner takes " +
                                std::to_string(local_batch_) + " (batch_size " + std::to_string(c_.batch_size) +
                                " over " + std::to_string(dp_.ranks) + " rank(s))");
  // A non-finite reward is bad data, not a bad step: refused before any network or optimiser moves.
  std::copy(b.reward.begin(), b.reward.begin() + b.size, reward_.begin());
  if (test_faults::nan_reward_now(dp_.rank, updates_)) reward_[0] = std::numeric_limits<float>::quiet_NaN();
  check_local(dp_.reducer, "reward", std::span<const float>(reward_.data(), static_cast<size_t>(b.size)));
  // sac_ae.py tests `step % actor_update_freq` on the env step; we count updates, so the pre-training burst also
  // alternates (docs/design.md §1: "every 2nd update").
  s.actor_updated = updates_ % c_.actor_update_every == 0;
  s.targets_updated = updates_ % c_.critic_target_update_every == 0;
  if (c_.pixels())
    pixel_update(b, s);
  else
    state_update(b, s);
  s.alpha = task_->alpha();
  if (cure_) s.alpha_cure = cure_->alpha();
  // Every rank-local failure must have reached a mean by now (each check precedes a collective of this update).
  if (dp_.reducer && dp_.reducer->take_poison())
    throw NonFiniteError(dp_.reducer->first_local_failure(), "found after this update's last collective");
  ++updates_;
  s.update_ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
  return s;
}

void RcacLearner::state_update(const ipc::SampleBatch& b, UpdateStats& s) {
  const int B = b.size;
  std::memcpy(state_.data(), b.obs.data(), state_.size() * sizeof(float));
  std::memcpy(state_next_.data(), b.next_obs.data(), state_next_.size() * sizeof(float));
  fill_noise(eps_, B);
  task_->targets(state_next_.data(), state_next_.data(), reward_.data(), eps_.data(), B);
  s.critic_loss = task_->critic_step(state_.data(), b.action.data(), nullptr, B);
  s.q_mean = task_->last_q_mean();
  if (s.actor_updated) {
    fill_noise(eps_, B);
    const ActorStepLosses l = task_->actor_step(state_.data(), state_.data(), eps_.data(), B);
    s.actor_loss = l.actor, s.alpha_loss = l.alpha, s.neg_log_pi = l.neg_log_pi;
  }
  if (s.targets_updated) task_->soft_update_targets(c_.critic_tau);
}

void RcacLearner::rae_step(const ipc::SampleBatch& b, UpdateStats& s) {
  const int B = b.size;
  const size_t P = x_.size() / static_cast<size_t>(local_batch_);
  const int F = static_cast<int>(c_.feature_dim);
  const float* z = encode_obs(B);
  rec_ = dec_->forward(z, B);
  // The dither of the global batch's pixels: this rank's rows start at pixel rank·B·P.
  rae_target(target_.data(), b.obs.data(), P * B, static_cast<int>(c_.rae_bits), static_cast<uint64_t>(c_.seed),
             static_cast<uint64_t>(updates_), static_cast<size_t>(dp_.rank) * B * P);
  // J over o's newest frame alone (the stack's last 3·H·W pixels) as well: a measurement, J and the gradients unchanged.
  const size_t newest_from = P - P / static_cast<size_t>(c_.frame_stack);
  s.rae_loss = rae_loss(J_.data(), drec_.data(), dz_.data(), rec_, target_.data(), z, B, P, F,
                        c_.decoder_latent_lambda, J_newest_.data(), newest_from);
  check_local(dp_.reducer, "rae_loss", s.rae_loss);
  dec_->backward(drec_.data(), dz2_.data(), B);
  for (size_t i = 0; i < dz_.size(); ++i) dz_[i] += dz2_[i];
  check_local(dp_.reducer, "decoder_grad", dec_->arena.grads());
  encoder_backward("encoder_grad_rae", B);
  if (dp_.reducer) {  // φ's gradient and the decoder's in one collective
    dp_.reducer->average({enc_->arena.grads(), dec_->arena.grads()});
    check_reduced(dp_.reducer, "encoder_grad_rae", enc_->arena.grads());
    check_reduced(dp_.reducer, "decoder_grad", dec_->arena.grads());
  }
  encoder_apply(*enc_rae_opt_);
  dec_opt_->step(dec_->arena.params(), dec_->arena.grads());
  dec_->arena.zero_grad();
}

double RcacLearner::probe_objective(const uint8_t* obs, int n) {
  if (!c_.pixels()) throw std::logic_error("probe_objective needs a pixel mode");
  const int B = local_batch_;
  const size_t P = x_.size() / static_cast<size_t>(B);
  const int F = static_cast<int>(c_.feature_dim);
  std::vector<uint8_t> chunk(n % B ? P * B : 0);  // only for a short last chunk
  double sum = 0;
  for (int at = 0; at < n; at += B) {
    const int m = std::min(B, n - at);
    // The networks run at the batch size their workspaces have: a short last chunk is padded with its first row.
    const uint8_t* rows = obs + at * P;
    if (m < B) {
      std::memcpy(chunk.data(), rows, P * m);
      for (int i = m; i < B; ++i) std::memcpy(chunk.data() + i * P, rows, P);
      rows = chunk.data();
    }
    nn::pixels_to_input(x_.data(), rows, x_.size());
    const float* z = enc_->forward(x_.data(), B);
    const float* rec = dec_->forward(z, B);
    rae_target(target_.data(), rows, P * B, static_cast<int>(c_.rae_bits), static_cast<uint64_t>(c_.seed),
               ~0ull);  // one fixed dither for every probe
    rae_loss(J_.data(), drec_.data(), dz_.data(), rec, target_.data(), z, B, P, F, c_.decoder_latent_lambda);
    for (int i = 0; i < m; ++i) sum += J_[i];
  }
  obs_encoded_at_ = -1;  // x_ holds the probe now, not the batch's o
  rec_ = nullptr;
  return n > 0 ? sum / n : 0.0;
}

void RcacLearner::curious_reward(int B, UpdateStats& s) {
  // r_cure,i = J_i (detached), optionally scaled and divided by a running std (both off in the paper).
  double mx = -1e300, sum = 0;
  if (c_.cure_reward_normalize)
    for (int i = 0; i < B; ++i) {  // Welford over every J seen
      rc_count_ += 1;
      const double d = J_[i] - rc_mean_;
      rc_mean_ += d / rc_count_;
      rc_m2_ += d * (J_[i] - rc_mean_);
    }
  const double sd = rc_count_ > 1 ? std::sqrt(rc_m2_ / (rc_count_ - 1)) : 1.0;
  for (int i = 0; i < B; ++i) {
    double r = c_.cure_reward_scale * J_[i];
    if (c_.cure_reward_normalize) r /= sd + 1e-8;
    r_cure_[i] = static_cast<float>(r);
    sum += r, mx = std::max(mx, r);
  }
  s.rcure_mean = sum / B, s.rcure_max = mx;
}

const float* RcacLearner::encode_obs(int B) {
  if (obs_encoded_at_ != encoder_steps_) {
    enc_->forward(x_.data(), B);
    obs_encoded_at_ = encoder_steps_;
  }
  return enc_->head_out();
}

double RcacLearner::critic_update(SacAgent& agent, const float* reward, const float* z_target_next,
                                  const ipc::SampleBatch& b, nn::Adam<float>* encoder_opt, const char* what) {
  const int B = b.size;
  // a′ from the current conv features (tied weights, detached), Q̄ on the target encoder's ḡ(o′).
  fill_noise(eps_, B);
  agent.targets(enc_->forward_conv_detached(x_next_.data(), B), z_target_next, reward, eps_.data(), B);
  const double loss = agent.critic_backward(encode_obs(B), b.action.data(), dz_.data(), B);
  if (!encoder_opt) {  // the critic's gradient stops at z
    agent.critic_apply();
    return loss;
  }
  // φ's gradient (through dz) joins the Q heads' collective: one per critic step, both checked before either steps.
  encoder_backward(what, B);
  agent.critic_apply(enc_->arena.grads(), what);
  encoder_apply(*encoder_opt);
  return loss;
}

ActorStepLosses RcacLearner::actor_update(SacAgent& agent, int B) {
  // The encoder detached: its conv output is the actor's input, z the critic's.
  const float* z = encode_obs(B);
  fill_noise(eps_, B);
  return agent.actor_step(enc_->conv_out(), z, eps_.data(), B);
}

void RcacLearner::pixel_update(const ipc::SampleBatch& b, UpdateStats& s) {
  const int B = b.size;
  nn::pixels_to_input(x_.data(), b.obs.data(), x_.size());
  nn::pixels_to_input(x_next_.data(), b.next_obs.data(), x_next_.size());
  obs_encoded_at_ = -1;  // a new o
  // 1. RAE (the paper's order: first, so that r_cure is this batch's objective under the pre-update encoder).
  rae_step(b, s);
  by_source_ = {};
  for (int i = 0; i < B; ++i) {
    // J(o) under who led to o: the source of the action taken at o is a fresh coin independent of o (it could
    // never show that π_cure's states are reconstructed worse).
    const int k = b.obs_source.size() == static_cast<size_t>(B) ? static_cast<int>(b.obs_source[i]) : 0;
    by_source_.sum[k] += c_.cure_reward_scale * J_[i], ++by_source_.n[k];
    by_source_.sum_new[k] += c_.cure_reward_scale * J_newest_[i], ++by_source_.n_new[k];
  }
  if (cure_) curious_reward(B, s);
  const float* z_target_next = enc_target_->forward(x_next_.data(), B);  // ḡ(o′): both critics' targets
  // 2. Task critic on the task reward; its gradient reaches φ.
  s.critic_loss =
      critic_update(*task_, reward_.data(), z_target_next, b, enc_task_opt_.get(), "encoder_grad_task_critic");
  s.q_mean = task_->last_q_mean();
  // 3. Task actor + α.
  if (s.actor_updated) {
    const ActorStepLosses l = actor_update(*task_, B);
    s.actor_loss = l.actor, s.alpha_loss = l.alpha, s.neg_log_pi = l.neg_log_pi;
  }
  if (cure_) {
    // 4. Curious critic on r_cure, on the encoder as step 2 left it; its gradient reaches φ too, unless
    // cure_critic_encoder_grad is off (a run that separates the curious critic's pull on φ from π_cure's data).
    nn::Adam<float>* to_phi = c_.cure_critic_encoder_grad ? enc_cure_opt_.get() : nullptr;
    s.cure_critic_loss = critic_update(*cure_, r_cure_.data(), z_target_next, b, to_phi, "encoder_grad_cure_critic");
    // 5. Curious actor + α_cure.
    if (s.actor_updated) {
      const ActorStepLosses l = actor_update(*cure_, B);
      s.cure_actor_loss = l.actor, s.cure_alpha_loss = l.alpha;
    }
  }
  // 6. Targets.
  if (s.targets_updated) {
    task_->soft_update_targets(c_.critic_tau);
    if (cure_) cure_->soft_update_targets(c_.critic_tau);
    nn::soft_update<float>(enc_target_->arena.params(), enc_->arena.params(), c_.encoder_tau);
  }
}

size_t RcacLearner::policy_floats() const {
  return (enc_ ? enc_->conv_params().size() : 0) + task_->pi.arena.size() + (cure_ ? cure_->pi.arena.size() : 0);
}

void RcacLearner::write_policy(std::span<float> out) const {
  pack_policy(out, enc_.get(), task_->pi, cure_ ? &cure_->pi : nullptr);
}

namespace {
void save_agent(Blobs& b, const std::string& p, const SacAgent& a) {
  put_arena(b, p + ".q", a.q.arena);
  put_arena(b, p + ".q_target", a.q_target.arena);
  put_arena(b, p + ".pi", a.pi.arena);
  put_adam(b, p + ".q_opt", a.q_opt);
  put_adam(b, p + ".pi_opt", a.pi_opt);
  put_floats(b, p + ".log_alpha", std::span<const float>(a.log_alpha.value, 1));
  put_adam(b, p + ".log_alpha_opt", a.log_alpha.opt);
}
void load_agent(const Blobs& b, const std::string& p, SacAgent& a) {
  get_arena(b, p + ".q", a.q.arena);
  get_arena(b, p + ".q_target", a.q_target.arena);
  get_arena(b, p + ".pi", a.pi.arena);
  get_adam(b, p + ".q_opt", a.q_opt);
  get_adam(b, p + ".pi_opt", a.pi_opt);
  get_floats(b, p + ".log_alpha", std::span<float>(a.log_alpha.value, 1));
  get_adam(b, p + ".log_alpha_opt", a.log_alpha.opt);
}
}  // namespace

void RcacLearner::save(Blobs& b) const {
  put_pod(b, "learner.updates", updates_);
  put_rng(b, "learner.noise_rng", noise_);
  put_pod(b, "learner.rcure_norm", std::array<double, 3>{rc_count_, rc_mean_, rc_m2_});
  save_agent(b, "task", *task_);
  if (cure_) save_agent(b, "cure", *cure_);
  if (enc_) {
    put_arena(b, "encoder", enc_->arena);
    put_arena(b, "encoder_target", enc_target_->arena);
    put_arena(b, "decoder", dec_->arena);
    put_adam(b, "encoder_rae_opt", *enc_rae_opt_);
    put_adam(b, "decoder_opt", *dec_opt_);
    put_adam(b, "encoder_task_opt", *enc_task_opt_);
    if (enc_cure_opt_) put_adam(b, "encoder_cure_opt", *enc_cure_opt_);
  }
}

void RcacLearner::load(const Blobs& b) {
  const int64_t updates = get_pod<int64_t>(b, "learner.updates");
  get_rng(b, "learner.noise_rng", noise_);
  const auto norm = get_pod<std::array<double, 3>>(b, "learner.rcure_norm");
  load_agent(b, "task", *task_);
  if (cure_) load_agent(b, "cure", *cure_);
  if (enc_) {
    get_arena(b, "encoder", enc_->arena);
    get_arena(b, "encoder_target", enc_target_->arena);
    get_arena(b, "decoder", dec_->arena);
    get_adam(b, "encoder_rae_opt", *enc_rae_opt_);
    get_adam(b, "decoder_opt", *dec_opt_);
    get_adam(b, "encoder_task_opt", *enc_task_opt_);
    if (enc_cure_opt_) get_adam(b, "encoder_cure_opt", *enc_cure_opt_);
  }
  updates_ = updates;
  rc_count_ = norm[0], rc_mean_ = norm[1], rc_m2_ = norm[2];
}

}  // namespace rcac::learner
