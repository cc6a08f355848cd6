// rcac_update.h — one learner update of docs/design.md §1 in the three modes of one binary:
//   rcac   : RAE → task critic → task actor+α (every 2nd) → curious critic on r_cure → curious actor+α_cure
//            (every 2nd) → soft targets (every 2nd)
//   sac_ae : the same without the curious agent (the paper's baseline)
//   state  : SAC on state vectors with the same SacAgent code, no encoder, no decoder
// One encoder is shared by both critics and the RAE (each with its own Adam state on φ); actor heads read the
// detached conv output. Owns every network, optimiser and the noise RNG; never touches shared memory or files.
#pragma once

#include <cstdint>
#include <map>
#include <memory>
#include <span>
#include <string>
#include <vector>

#include "common/config.h"
#include "common/nn/adam.h"
#include "common/nn/networks.h"
#include "common/numpy_random.h"
#include "ipc/replay.h"
#include "learner/blob_io.h"
#include "learner/gradient_reducer.h"
#include "learner/sac_agent.h"

namespace rcac::learner {

struct UpdateStats {
  int64_t update = 0;  // index of this update (0-based)
  bool actor_updated = false, targets_updated = false;
  char pad_[6] = {};  // explicit and zero: checkpoints store this struct's bytes (no indeterminate padding)
  double critic_loss = 0, actor_loss = 0, alpha_loss = 0, alpha = 0, neg_log_pi = 0;  // −mean log π
  double rae_loss = 0;
  double cure_critic_loss = 0, cure_actor_loss = 0, cure_alpha_loss = 0, alpha_cure = 0;
  double rcure_mean = 0, rcure_max = 0;  // of the reward the curious critic saw (after scale / normalisation)
  double q_mean = 0;
  double update_ms = 0;
};
static_assert(sizeof(UpdateStats) == 8 + 8 + 14 * 8, "UpdateStats must have no implicit padding (checkpointed)");

// r_cure (cure_reward_scale · J(o), before any normalisation) of one batch's transitions, summed by who chose the
// action that led to o (ActionSource: random warm-up, π_task, π_cure, or kReset for an episode's first state:
// SampleBatch::obs_source). Pixel modes, sac_ae included; zeros in state mode. sum_new / n_new: the same with J over
// o's newest frame alone (the frame that action produced; the older frames of the stack came from earlier actions,
// drawn by coins of their own). n_new equals n except in a window resumed from a checkpoint written before sum_new
// existed (its newest-frame means then count only the updates after the resume).
struct RcureBySource {
  double sum[kActionSources] = {0, 0, 0, 0};
  int64_t n[kActionSources] = {0, 0, 0, 0};
  double sum_new[kActionSources] = {0, 0, 0, 0};
  int64_t n_new[kActionSources] = {0, 0, 0, 0};
  double mean(ActionSource s) const {
    const int i = static_cast<int>(s);
    return n[i] ? sum[i] / static_cast<double>(n[i]) : 0.0;
  }
  double mean_newest(ActionSource s) const {
    const int i = static_cast<int>(s);
    return n_new[i] ? sum_new[i] / static_cast<double>(n_new[i]) : 0.0;
  }
  int64_t count(ActionSource s) const { return n[static_cast<int>(s)]; }
  void add(const RcureBySource& o) {
    for (int i = 0; i < kActionSources; ++i)
      sum[i] += o.sum[i], n[i] += o.n[i], sum_new[i] += o.sum_new[i], n_new[i] += o.n_new[i];
  }
};
// Checkpointed as bytes (rcac-train's "loop.rcure_window.v3"; v2 was its first 64 bytes, the whole-stack split
// alone, read back into them; v1 was the 48-byte block of three classes booked by the action taken at o, which is
// not read back).
static_assert(sizeof(RcureBySource) == 128, "RcureBySource is checkpointed as bytes");
inline constexpr size_t kRcureBySourceV2Bytes = 64;  // sum and n: the layout of "loop.rcure_window.v2"

class RcacLearner {
 public:
  // obs_dim: the state size (state mode); action_dim: the task's. dp: this learner's rank in a data-parallel run
  // (its batches are then batch_size / ranks rows: a batch_size not divisible by ranks throws
  // std::invalid_argument); the update is then the single learner's update on the union of the ranks' batches.
  RcacLearner(const TrainConfig& c, int obs_dim, int action_dim, DataParallel dp = {});
  ~RcacLearner();

  // One update on a batch (obs/next_obs: stacked uint8 frames, or obs_dim floats per row in state mode).
  // Throws NonFiniteError naming the loss or gradient, before it reaches the weights of that step.
  UpdateStats update(const ipc::SampleBatch& b);
  int64_t updates() const { return updates_; }
  int local_batch() const { return local_batch_; }  // the rows update() takes: batch_size / ranks
  // A hash of everything save() writes (networks, optimiser moments, α's, noise RNG, counters; not r_cure's
  // running std, which each rank keeps over its own samples), read in place (learner/state_hash.h): equal on every
  // rank of a data-parallel run, or the ranks have diverged.
  uint64_t state_hash() const;

  size_t policy_floats() const;
  void write_policy(std::span<float> out) const;  // the actor-side block of common/policy.h

  // r_cure of the last batch (pixels; before scaling), the same over each o's newest frame alone, and the decoder's
  // output for its first samples.
  std::span<const float> last_rae_objective() const { return J_; }
  std::span<const float> last_rae_objective_newest() const { return J_newest_; }
  const float* last_reconstruction() const { return rec_; }
  const RcureBySource& last_rcure_by_source() const { return by_source_; }
  // The RAE's mean objective J (the quantity r_cure scales) on n observations laid out as a batch's obs
  // ([n][3·stack][H][W] uint8), with a fixed dither; changes no weight, optimiser or RNG (pixel modes only).
  double probe_objective(const uint8_t* obs, int n);

  void save(Blobs& out) const;
  void load(const Blobs& in);  // throws std::runtime_error naming the blob that is missing or wrong

  const TrainConfig& config() const { return c_; }
  // Read access for inspection and tests (null where the mode has no such network).
  const SacAgent& task() const { return *task_; }
  const SacAgent* cure() const { return cure_.get(); }
  const nn::Encoder<float>* encoder() const { return enc_.get(); }
  const nn::Encoder<float>* target_encoder() const { return enc_target_.get(); }
  const nn::Decoder<float>* decoder() const { return dec_.get(); }
  // The conv/deconv products of every later update (the config's `precision` until changed; benchmarks switch it).
  void set_precision(nn::Precision p, nn::Bf16Layers layers = nn::auto_bf16_layers());

 private:
  void rae_step(const ipc::SampleBatch& b, UpdateStats& s);
  void pixel_update(const ipc::SampleBatch& b, UpdateStats& s);
  void state_update(const ipc::SampleBatch& b, UpdateStats& s);
  // φ's gradient from dz_ and its local NaN guard (`what` names it); its collective is the caller's, shared with
  // the gradient that reached dz_ (the decoder's in the RAE step, the Q heads' in a critic step).
  void encoder_backward(const char* what, int B);
  // Adam step on φ with opt once its gradient is averaged and checked, and the gradient zeroed.
  void encoder_apply(nn::Adam<float>& opt);
  // z = g_φ(o) of this batch's o, the encoder's activations kept for its backward; runs the encoder only when φ
  // changed since it last ran on this o (an actor step leaves φ alone, so the critic after it reuses that run).
  const float* encode_obs(int B);
  // Steps 2 and 4: targets from (reward, ḡ(o′), a′ ~ π(o′)), the critic step on g_φ(o), then φ by encoder_opt
  // (null: φ stays as it is, the critic's gradient stops at z).
  double critic_update(SacAgent& agent, const float* reward, const float* z_target_next, const ipc::SampleBatch& b,
                       nn::Adam<float>* encoder_opt, const char* what);
  // Steps 3 and 5: actor and α on the detached conv output and z = g_φ(o).
  ActorStepLosses actor_update(SacAgent& agent, int B);
  void fill_noise(std::vector<float>& eps, int B);
  void curious_reward(int B, UpdateStats& s);

  TrainConfig c_;
  int obs_dim_, A_;
  DataParallel dp_;
  int local_batch_;
  int64_t updates_ = 0;
  int64_t encoder_steps_ = 0, obs_encoded_at_ = -1;  // φ's optimiser steps; the count when o was last encoded
  NumpyRandomState noise_;
  // pixel modes
  std::unique_ptr<nn::Encoder<float>> enc_, enc_target_;
  std::unique_ptr<nn::Decoder<float>> dec_;
  std::unique_ptr<nn::Adam<float>> enc_rae_opt_, dec_opt_, enc_task_opt_, enc_cure_opt_;
  // agents
  std::unique_ptr<SacAgent> task_, cure_;
  // buffers
  std::vector<float> x_, x_next_, target_, drec_, dz_, dz2_, J_, J_newest_, r_cure_, eps_, reward_, state_, state_next_;
  const float* rec_ = nullptr;
  RcureBySource by_source_;
  // running normalisation of r_cure (Welford), used only with cure_reward_normalize
  double rc_count_ = 0, rc_mean_ = 0, rc_m2_ = 0;
};

}  // namespace rcac::learner
