// sac_agent.h — one SAC agent (docs/design.md §1 steps 2–3 and 6): twin Q critic + target, tanh-Gaussian actor and
// a learned temperature, with their Adam states. Inputs are features already computed by the caller (the
// encoder's z and conv output for pixels, the state vector for state SAC), so the task agent, the curious agent
// and state SAC all run this code. Critic steps hand back ∂loss/∂z for the shared encoder; the agent never owns
// or steps the encoder.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "common/nn/adam.h"
#include "common/nn/networks.h"
#include "common/numpy_random.h"
#include "learner/finite_guard.h"
#include "learner/gradient_reducer.h"

namespace rcac::learner {

struct SacConfig {
  double gamma = 0.99, init_alpha = 0.1, alpha_lr = 1e-4, alpha_beta = 0.5;
  double actor_lr = 1e-3, actor_beta = 0.9, critic_lr = 1e-3, critic_beta = 0.9;
};

// log α as a float32 parameter with its own Adam, as sac_ae.py's log_alpha.
class LogAlpha {
 public:
  LogAlpha(double init_alpha, double lr, double beta1);
  double alpha() const;
  void step(double d_log_alpha);
  float value[1];
  float grad[1] = {0.0f};
  nn::Adam<float> opt;
};

struct ActorStepLosses {
  // neg_log_pi: −mean log π(a|s) of the batch's sampled actions — a one-sample estimate of the tanh-squashed
  // policy's entropy, not the pre-tanh Gaussian's closed-form entropy that sac_ae.py logs as "entropy".
  double actor = 0, alpha = 0, neg_log_pi = 0;
};

class SacAgent {
 public:
  // net.feature_dim is the critic's feature input; actor_in the actor's input width.
  // name prefixes the loss names in errors ("task", "cure").
  SacAgent(std::string name, const nn::NetConfig& net, size_t actor_in, const SacConfig& c,
           NumpyRandomState& init_rng);

  // y = r + γ·(min Q̄(z_target_next, a′) − α·log π(a′)), a′ ~ π(actor_in_next) with noise eps (B×A).
  void targets(const float* actor_in_next, const float* z_target_next, const float* reward, const float* eps, int B);
  // Loss of Q(z, a) against y; steps the Q heads; writes ∂loss/∂z into dz (B×F) unless null. Returns the loss.
  // Throws NonFiniteError (before any optimiser step of this call) on a NaN/Inf loss or gradient.
  double critic_step(const float* z, const float* action, float* dz, int B);
  // critic_step in two halves, so that a gradient reached through dz (the encoder's) joins Q's collective:
  // critic_backward computes the loss and every gradient (checked locally), critic_apply averages Q's gradient
  // over the ranks together with `with` in one collective, checks both (`with_name` names the second) and steps
  // the Q heads — the caller steps what `with` belongs to. critic_step(…) is critic_backward(…) + critic_apply().
  double critic_backward(const float* z, const float* action, float* dz, int B);
  void critic_apply(std::span<float> with = {}, const char* with_name = "");
  // Actor and α step on π(actor_in) and Q(z, ·) with both inputs detached. Throws NonFiniteError likewise.
  ActorStepLosses actor_step(const float* actor_in, const float* z, const float* eps, int B);
  void soft_update_targets(double tau);

  double alpha() const { return log_alpha.alpha(); }
  // Data-parallel runs: every step averages its gradients over the ranks through this (null: one rank).
  void set_reducer(GradientReducer* r) { reducer_ = r; }
  double last_q_mean() const { return q_mean_; }
  const float* y() const { return y_.data(); }

  nn::Critic<float> q, q_target;
  nn::Actor<float> pi;
  nn::Adam<float> q_opt, pi_opt;
  LogAlpha log_alpha;
  double target_entropy;
  std::string name;

 private:
  // What the NaN guard calls each check ("task_critic_loss", …), made once: a step never allocates.
  struct GuardNames {
    std::string critic_loss, critic_grad, actor_loss, actor_grad, alpha_loss;
  } guard_names_;
  double gamma_;
  double q_mean_ = 0;
  GradientReducer* reducer_ = nullptr;
  std::vector<float> y_, dq1_, dq2_, dlp_, da_;
};

}  // namespace rcac::learner
