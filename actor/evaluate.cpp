// evaluate.cpp — deterministic evaluation episodes. One PixelEnv (one renderer) reseeded per episode: a fresh
// Environment(seed) and reseed(seed) + reset() draw the same initial state (the tasks keep no other RNG).
#include "actor/evaluate.h"

namespace rcac {

PixelEnvOptions env_options(const TrainConfig& c) {
  PixelEnvOptions o;
  o.action_repeat = static_cast<int>(c.action_repeat);
  o.frame_stack = static_cast<int>(c.frame_stack);
  o.size = static_cast<int>(c.image_size);
  o.quality = parse_render_quality(c.render_quality);
  o.pixels = c.pixels();
  return o;
}

uint32_t eval_seed(const TrainConfig& c, int episode) {
  return static_cast<uint32_t>(c.seed + 1000 + episode);
}

Evaluator::Evaluator(const TrainConfig& c) : c_(c), env_(c.task, eval_seed(c, 0), env_options(c)) {
  action_f_.resize(env_.env().action_size()), action_.resize(action_f_.size());
}

std::vector<double> Evaluator::run(Policy& policy, const std::function<bool()>& stop, const FrameSink& on_frame) {
  std::vector<double> returns;
  for (int k = 0; k < c_.eval_episodes; ++k) {
    env_.env().random().reseed(eval_seed(c_, k));
    env_.reset();
    const bool record = on_frame && k == 0 && c_.pixels();
    if (record) on_frame(env_.frame());
    double ret = 0;
    for (;;) {
      if (stop && stop()) return returns;
      policy.act(action_f_.data(), env_.stacked().data(), env_.state().data(), false, nullptr);
      for (size_t i = 0; i < action_.size(); ++i) action_[i] = action_f_[i];
      const AgentStep s = env_.step(action_);
      ret += s.reward;
      if (record) on_frame(env_.frame());
      if (s.last) break;
    }
    returns.push_back(ret);
  }
  return returns;
}

}  // namespace rcac
