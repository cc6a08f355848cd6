// sac_agent.cpp — SAC-AE's update_critic / update_actor_and_alpha / soft updates on features the caller computed.
// Order inside each step follows sac_ae.py. Never touches the encoder: critic_step only hands back ∂loss/∂z.
#include "learner/sac_agent.h"

#include <cmath>

#include "learner/sac_losses.h"

namespace rcac::learner {

LogAlpha::LogAlpha(double init_alpha, double lr, double beta1) : opt(1, {lr, beta1, 0.999, 1e-8, 0.0}) {
  value[0] = static_cast<float>(std::log(init_alpha));
}
double LogAlpha::alpha() const { return std::exp(static_cast<double>(value[0])); }
void LogAlpha::step(double d_log_alpha) {
  grad[0] = static_cast<float>(d_log_alpha);
  opt.step(std::span<float>(value, 1), std::span<const float>(grad, 1));
}

SacAgent::SacAgent(std::string agent_name, const nn::NetConfig& net, size_t actor_in, const SacConfig& c,
                   NumpyRandomState& init_rng)
    : q(net),
      q_target(net),
      pi(net, actor_in),
      q_opt(q.arena.size(), {c.critic_lr, c.critic_beta, 0.999, 1e-8, 0.0}),
      pi_opt(pi.arena.size(), {c.actor_lr, c.actor_beta, 0.999, 1e-8, 0.0}),
      log_alpha(c.init_alpha, c.alpha_lr, c.alpha_beta),
      target_entropy(-static_cast<double>(net.action_dim)),
      name(std::move(agent_name)),
      guard_names_{name + "_critic_loss", name + "_critic_grad", name + "_actor_loss", name + "_actor_grad",
                   name + "_alpha_loss"},
      gamma_(c.gamma) {
  q.init(init_rng);
  pi.init(init_rng);
  q_target.arena.copy_params_from(q.arena);
  const size_t B = static_cast<size_t>(net.max_batch);
  y_.resize(B), dq1_.resize(B), dq2_.resize(B), dlp_.resize(B), da_.resize(B * net.action_dim);
}

void SacAgent::targets(const float* actor_in_next, const float* z_target_next, const float* reward, const float* eps,
                       int B) {
  pi.forward(actor_in_next, eps, B);
  q_target.forward(z_target_next, pi.action(), B);
  critic_targets(y_.data(), reward, q_target.q1(), q_target.q2(), pi.log_pi(), alpha(), gamma_, B);
}

double SacAgent::critic_step(const float* z, const float* action, float* dz, int B) {
  const double loss = critic_backward(z, action, dz, B);
  critic_apply();
  return loss;
}

double SacAgent::critic_backward(const float* z, const float* action, float* dz, int B) {
  q.forward(z, action, B);
  const double loss = critic_loss(dq1_.data(), dq2_.data(), q.q1(), q.q2(), y_.data(), B);
  q_mean_ = mean_min_q(q.q1(), q.q2(), B);
  check_local(reducer_, guard_names_.critic_loss, loss);
  q.backward(dq1_.data(), dq2_.data(), dz, nullptr, B);
  check_local(reducer_, guard_names_.critic_grad, q.arena.grads());
  return loss;
}

void SacAgent::critic_apply(std::span<float> with, const char* with_name) {
  if (reducer_) {  // Q's gradient and the one reached through dz in one collective, both checked before any step
    reducer_->average({q.arena.grads(), with});
    check_reduced(reducer_, guard_names_.critic_grad, q.arena.grads());
    if (!with.empty()) check_reduced(reducer_, with_name, with);
  }
  q_opt.step(q.arena.params(), q.arena.grads());
  q.arena.zero_grad();
}

ActorStepLosses SacAgent::actor_step(const float* actor_in, const float* z, const float* eps, int B) {
  pi.forward(actor_in, eps, B);
  q.forward(z, pi.action(), B);
  ActorStepLosses out;
  const double a = alpha();
  out.actor = actor_loss(dq1_.data(), dq2_.data(), dlp_.data(), q.q1(), q.q2(), pi.log_pi(), a, B);
  check_local(reducer_, guard_names_.actor_loss, out.actor);
  q.backward(dq1_.data(), dq2_.data(), nullptr, da_.data(), B);
  pi.backward(da_.data(), dlp_.data(), B);
  check_local(reducer_, guard_names_.actor_grad, pi.arena.grads());
  double d_log_alpha = 0;
  out.alpha = alpha_loss(&d_log_alpha, pi.log_pi(), a, target_entropy, B);
  check_local(reducer_, guard_names_.alpha_loss, out.alpha);
  if (reducer_) {  // π's gradient and α's in one block (α's in the slot past π's: networks.h), one collective
    float* g_alpha = pi.arena.extra_grad(0);
    *g_alpha = static_cast<float>(d_log_alpha);
    reducer_->average({pi.arena.grads_and_extra()});
    check_reduced(reducer_, guard_names_.actor_grad, pi.arena.grads());
    check_reduced(reducer_, guard_names_.alpha_loss, std::span<const float>(g_alpha, 1));
    d_log_alpha = *g_alpha;
  }
  pi_opt.step(pi.arena.params(), pi.arena.grads());
  pi.arena.zero_grad();
  q.arena.zero_grad();  // the actor loss trains only the actor
  double s = 0;
  for (int i = 0; i < B; ++i) s -= pi.log_pi()[i];
  out.neg_log_pi = s / B;
  log_alpha.step(d_log_alpha);
  return out;
}

void SacAgent::soft_update_targets(double tau) {
  nn::soft_update<float>(q_target.arena.params(), q.arena.params(), tau);
}

}  // namespace rcac::learner
