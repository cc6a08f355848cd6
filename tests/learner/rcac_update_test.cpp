// rcac_update_test.cpp — the update's pieces on tiny shapes: the every-2nd schedule, soft target updates, r_cure
// as the per-sample RAE objective of the batch under the pre-update networks, the NaN guard (what a bad reward and a
// bad loss leave untouched, blob by blob), state SAC, the policy block's size worked by hand, and a save/load
// round trip that continues bit-identically.
#include "learner/rcac_update.h"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <set>
#include <vector>

#include "common/nn/bf16.h"
#include "common/nn/networks.h"
#include "learner/rae_loss.h"
#include "tests/learner/tiny_learner.h"

namespace rcac::learner {
namespace {

using test_shapes::batch_for;
using test_shapes::tiny;

std::vector<float> copy(std::span<const float> s) { return {s.begin(), s.end()}; }

TEST(RcacUpdate, ActorsAlphasAndTargetsMoveOnlyOnEveryOtherUpdate) {
  const TrainConfig c = tiny("rcac");
  RcacLearner L(c, 0, 2);
  const auto b = batch_for(c, 0, 2, 1);
  const auto qt0 = copy(L.task().q_target.arena.params());
  const auto et0 = copy(L.target_encoder()->arena.params());
  const UpdateStats s0 = L.update(b);
  EXPECT_TRUE(s0.actor_updated && s0.targets_updated);
  // Soft updates after update 0: target ← τ·online + (1 − τ)·target.
  const auto q = L.task().q.arena.params();
  const auto qt = L.task().q_target.arena.params();
  for (size_t i = 0; i < q.size(); i += 7) EXPECT_NEAR(qt[i], 0.01f * q[i] + 0.99f * qt0[i], 1e-6) << i;
  const auto e = L.encoder()->arena.params();
  const auto et = L.target_encoder()->arena.params();
  for (size_t i = 0; i < e.size(); i += 7) EXPECT_NEAR(et[i], 0.05f * e[i] + 0.95f * et0[i], 1e-6) << i;

  const auto pi = copy(L.task().pi.arena.params()), cpi = copy(L.cure()->pi.arena.params());
  const auto qt1 = copy(L.task().q_target.arena.params()), q1 = copy(L.task().q.arena.params());
  const double alpha = L.task().alpha(), alpha_cure = L.cure()->alpha();
  const UpdateStats s1 = L.update(b);
  EXPECT_FALSE(s1.actor_updated || s1.targets_updated);
  EXPECT_EQ(copy(L.task().pi.arena.params()), pi);
  EXPECT_EQ(copy(L.cure()->pi.arena.params()), cpi);
  EXPECT_EQ(copy(L.task().q_target.arena.params()), qt1);
  EXPECT_NE(copy(L.task().q.arena.params()), q1);  // the critic trains every update
  EXPECT_EQ(L.task().alpha(), alpha);
  EXPECT_EQ(L.cure()->alpha(), alpha_cure);
  const UpdateStats s2 = L.update(b);
  EXPECT_TRUE(s2.actor_updated && s2.targets_updated);
  EXPECT_NE(copy(L.task().pi.arena.params()), pi);
  EXPECT_NE(L.task().alpha(), alpha);
}

// The actors read the encoder's conv output detached: an actor step must neither move φ nor leave gradients in
// it for a later step. In sac_ae mode update 1 ends with the task actor's step when actor_update_every is 1 and
// without it when it is 2 (update 0 is the same for both); nothing after it draws noise or touches φ, so φ must
// come out bit-identical, and the encoder's gradient buffer empty.
TEST(RcacUpdate, TheActorStepLeavesTheEncoderAlone) {
  TrainConfig with = tiny("sac_ae"), without = tiny("sac_ae");
  with.actor_update_every = 1, without.actor_update_every = 2;
  RcacLearner a(with, 0, 2), b(without, 0, 2);
  const auto b0 = batch_for(with, 0, 2, 21), b1 = batch_for(with, 0, 2, 22);
  a.update(b0), b.update(b0);
  const auto pi_before = copy(a.task().pi.arena.params());
  EXPECT_TRUE(a.update(b1).actor_updated);
  EXPECT_FALSE(b.update(b1).actor_updated);
  EXPECT_NE(copy(a.task().pi.arena.params()), pi_before) << "the actor step ran";
  EXPECT_EQ(copy(a.encoder()->arena.params()), copy(b.encoder()->arena.params()));
  for (float g : a.encoder()->arena.grads()) ASSERT_EQ(g, 0.0f) << "gradient left in φ by the actor step";
}

TEST(RcacUpdate, CuriousRewardIsThePerSampleRaeObjectiveBeforeTheUpdate) {
  const TrainConfig c = tiny("rcac");
  RcacLearner L(c, 0, 2);
  const auto b = batch_for(c, 0, 2, 2);
  L.update(b);  // move away from the initial weights
  // The RAE objective of the next batch, computed here from copies of the networks as they are now.
  nn::NetConfig n;
  n.frame_stack = 3, n.image_size = 16, n.filters = 4, n.feature_dim = 4, n.hidden = 16, n.action_dim = 2;
  n.max_batch = 4;
  nn::Encoder<float> enc(n);
  nn::Decoder<float> dec(n, enc.trunk.shapes());
  enc.arena.copy_params_from(L.encoder()->arena);
  dec.arena.copy_params_from(L.decoder()->arena);
  const auto b2 = batch_for(c, 0, 2, 3);
  std::vector<float> x(b2.obs.size()), target(x.size()), drec(x.size()), dz(16), J(4);
  nn::pixels_to_input(x.data(), b2.obs.data(), x.size());
  const float* z = enc.forward(x.data(), 4);
  const float* rec = dec.forward(z, 4);
  rae_target(target.data(), b2.obs.data(), x.size(), 5, 3, /*update=*/1);
  rae_loss(J.data(), drec.data(), dz.data(), rec, target.data(), z, 4, x.size() / 4, 4, c.decoder_latent_lambda);
  const UpdateStats s = L.update(b2);
  const auto got = L.last_rae_objective();
  double mx = 0, sum = 0;
  for (int i = 0; i < 4; ++i) {
    EXPECT_NEAR(got[i], J[i], 1e-6 * std::abs(J[i])) << i;
    sum += J[i], mx = std::max<double>(mx, J[i]);
  }
  EXPECT_NEAR(s.rcure_mean, sum / 4, 1e-6);
  EXPECT_NEAR(s.rcure_max, mx, 1e-6);
}

TEST(RcacUpdate, CuriousCriticTargetsDifferFromUnrewardedOnesByExactlyTheScaledObjective) {
  TrainConfig c = tiny("rcac");
  c.cure_reward_scale = 0;
  RcacLearner zero(c, 0, 2);
  c.cure_reward_scale = 2.5;
  RcacLearner scaled(c, 0, 2);
  const auto b = batch_for(c, 0, 2, 4);
  zero.update(b), scaled.update(b);
  for (int i = 0; i < 4; ++i)
    EXPECT_NEAR(scaled.cure()->y()[i] - zero.cure()->y()[i], 2.5 * scaled.last_rae_objective()[i], 1e-5) << i;
}

// cure_critic_encoder_grad: false stops the curious critic's gradient at z. The RAE, the task critic and the task
// actor come before the curious agent in update 0 and draw the same noise in both modes (the networks are built
// in the same order from the same seed), so φ after it must be bit-identical to sac_ae's; with the gradient on
// it must not be.
TEST(RcacUpdate, ADetachedCuriousCriticLeavesTheEncoderAsSacAeDoes) {
  const TrainConfig base = tiny("sac_ae");
  TrainConfig on = tiny("rcac"), off = tiny("rcac");
  off.cure_critic_encoder_grad = false;
  RcacLearner sac_ae(base, 0, 2), with(on, 0, 2), without(off, 0, 2);
  const auto b = batch_for(on, 0, 2, 23);
  sac_ae.update(b), with.update(b);
  const UpdateStats s = without.update(b);
  EXPECT_GT(s.cure_critic_loss, 0) << "the curious critic still trains";
  EXPECT_EQ(copy(without.encoder()->arena.params()), copy(sac_ae.encoder()->arena.params()));
  EXPECT_NE(copy(with.encoder()->arena.params()), copy(sac_ae.encoder()->arena.params()));
  for (float g : without.encoder()->arena.grads()) ASSERT_EQ(g, 0.0f) << "gradient left in φ";
}

TEST(RcacUpdate, SacAeModeHasNoCuriousAgent) {
  const TrainConfig c = tiny("sac_ae");
  RcacLearner L(c, 0, 2);
  EXPECT_EQ(L.cure(), nullptr);
  const UpdateStats s = L.update(batch_for(c, 0, 2, 5));
  EXPECT_GT(s.rae_loss, 0);
  EXPECT_EQ(s.cure_critic_loss, 0);
  // Worked by hand for tiny(): 16×16 frames (16 → 7 → 5 → 3 → 1), 4 filters, feature 4, hidden 16, |A| = 2. Every
  // tensor of an arena starts on a 64-byte boundary (16 floats), so a tensor followed by another takes its size
  // rounded up to 16; the last tensor of a block ends the block.
  //   conv: W1 9·4·3·3 = 324 → 336, b1 4 → 16, then twice W 4·4·3·3 = 144 and b 4 → 16, then W4 144, b4 4 = 820
  //   actor head: W 4·4 = 16, b 4 → 16, LayerNorm γ 4 → 16, β 4 → 16                                  =  64
  //   actor MLP: W 4·16 = 64, b 16, W 16·16 = 256, b 16, W 16·2·2 = 64, b 4                            = 420
  const size_t conv = 336 + 16 + 2 * (144 + 16) + 144 + 4, actor = 16 + 16 + 16 + 16 + 64 + 16 + 256 + 16 + 64 + 4;
  EXPECT_EQ(L.policy_floats(), conv + actor);
  RcacLearner rcac(tiny("rcac"), 0, 2);
  EXPECT_EQ(rcac.policy_floats(), conv + 2 * actor) << "conv weights once, both actor heads";
}

TEST(RcacUpdate, StateModeTrainsSacOnTheStateVector) {
  const TrainConfig c = tiny("state");
  RcacLearner L(c, 5, 1);
  EXPECT_EQ(L.encoder(), nullptr);
  EXPECT_EQ(L.policy_floats(), L.task().pi.arena.size());
  const auto q0 = copy(L.task().q.arena.params());
  const UpdateStats s = L.update(batch_for(c, 5, 1, 6));
  EXPECT_TRUE(std::isfinite(s.critic_loss));
  EXPECT_GT(s.critic_loss, 0);
  EXPECT_NE(copy(L.task().q.arena.params()), q0);
}

Blobs saved(const RcacLearner& L) {
  Blobs b;
  L.save(b);
  return b;
}

// The names of the blobs (networks, optimiser states, RNGs, counters) that differ between two saves.
std::set<std::string> changed(const Blobs& before, const Blobs& after) {
  std::set<std::string> out;
  for (const auto& [k, v] : before)
    if (!after.count(k) || after.at(k) != v) out.insert(k);
  return out;
}

// The name of the NaN guard that stopped L.update(b), or "no error" when it went through.
std::string guard_that_fired(RcacLearner& L, const ipc::SampleBatch& b) {
  try {
    L.update(b);
  } catch (const NonFiniteError& e) {
    return e.name;
  }
  return "no error";
}

// A NaN reward is bad data: refused before anything moves — no network, optimiser state, RNG or counter.
TEST(RcacUpdate, ANonFiniteRewardIsRefusedBeforeAnyWeightMoves) {
  for (const std::string mode : {"rcac", "sac_ae", "state"}) {
    const TrainConfig c = tiny(mode);
    RcacLearner L(c, 5, 1);
    auto b = batch_for(c, 5, 1, 7);
    b.reward[2] = std::nanf("");
    const Blobs before = saved(L);
    EXPECT_EQ(guard_that_fired(L, b), "reward") << mode;
    EXPECT_EQ(changed(before, saved(L)), std::set<std::string>{}) << mode;
  }
}

// A non-finite critic loss (here from poisoned target Q heads) stops the update before the critic's optimiser
// steps: the Q heads, their Adam state, φ's task-critic Adam state, the actors, α and every target are as before.
// In pixel modes the RAE step (step 1, before the critic) has been applied — encoder, decoder and their Adam
// states moved — and nothing else; a run stops there (exit 3) and never checkpoints that state.
TEST(RcacUpdate, ANonFiniteCriticLossStopsTheUpdateBeforeTheCriticsStep) {
  for (const std::string mode : {"rcac", "state"}) {
    const TrainConfig c = tiny(mode);
    RcacLearner L(c, 5, 1);
    const auto b = batch_for(c, 5, 1, 8);
    const auto target = const_cast<SacAgent&>(L.task()).q_target.arena.params();  // a test's poison, nothing else
    for (auto& w : target) w = std::numeric_limits<float>::infinity();
    const Blobs before = saved(L);
    EXPECT_EQ(guard_that_fired(L, b), "task_critic_loss") << mode;
    std::set<std::string> expected = {"learner.noise_rng"};  // a′ was drawn before the loss
    if (mode != "state")
      expected.insert({"encoder", "decoder", "encoder_rae_opt.m", "encoder_rae_opt.v", "encoder_rae_opt.t",
                       "decoder_opt.m", "decoder_opt.v", "decoder_opt.t"});
    EXPECT_EQ(changed(before, saved(L)), expected) << mode;
  }
}

TEST(RcacUpdate, SaveAndLoadContinueBitIdentically) {
  for (const std::string mode : {"rcac", "state"}) {
    const TrainConfig c = tiny(mode);
    RcacLearner a(c, 5, 2);
    for (uint32_t k = 0; k < 3; ++k) a.update(batch_for(c, 5, 2, 10 + k));
    Blobs saved;
    a.save(saved);
    RcacLearner b(c, 5, 2);
    b.load(saved);
    EXPECT_EQ(b.updates(), 3);
    for (uint32_t k = 3; k < 6; ++k) {
      const auto batch = batch_for(c, 5, 2, 10 + k);
      const UpdateStats sa = a.update(batch), sb = b.update(batch);
      EXPECT_EQ(sa.critic_loss, sb.critic_loss) << mode << " update " << k;
    }
    Blobs ea, eb;
    a.save(ea), b.save(eb);
    EXPECT_TRUE(ea == eb) << mode;
  }
}

TEST(RcacUpdate, LoadingAnotherArchitectureIsRefusedNamingTheEntry) {
  TrainConfig c = tiny("rcac");
  RcacLearner a(c, 0, 2);
  Blobs saved;
  a.save(saved);
  c.hidden_dim = 8;
  RcacLearner b(c, 0, 2);
  try {
    b.load(saved);
    FAIL();
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("task.q"), std::string::npos) << e.what();
  }
}

// precision: bf16 against fp32 on one whole update (the even one: RAE, both critics, both actors and α's) from the
// same state and batch, on shapes where the bf16 kernels run their real blocks (32 filters): every loss within 2 %
// and every parameter tensor's step (after − before) pointing the way the fp32 step does (cosine ≥ 0.99).
// Run for both layer settings: the default (…/direct/convs) and every layer in bf16 (…/direct/all). The Winograd variant
// fails it (lowest step cosine 0.960, cure.pi.mlp.fc0.b, on the AMD EPYC), which is why configs refuse it.
class Bf16Update : public ::testing::TestWithParam<std::string> {};
TEST_P(Bf16Update, ABf16UpdateStepsAsTheFp32UpdateDoes) {
  if (!nn::bf16::missing_isa().empty()) GTEST_SKIP() << "precision: bf16 needs " << nn::bf16::missing_isa();
  TrainConfig c = tiny("rcac");
  c.image_size = 36, c.num_filters = 32, c.feature_dim = 50, c.hidden_dim = 64, c.batch_size = 32;
  const auto b0 = batch_for(c, 0, 2, 41), b1 = batch_for(c, 0, 2, 42);
  TrainConfig cb = c;
  cb.precision = "bf16";
  cb.bf16_kernel = std::string(nn::bf16::impl_name(nn::bf16::default_impl())) + "/" + GetParam();
  RcacLearner f(c, 0, 2), h(cb, 0, 2);
  f.update(b0), f.update(b1);  // two fp32 updates (actors and α's moved once), so that the next steps everything
  Blobs start;
  f.save(start);
  h.load(start);  // the same state in both
  auto tensors = [](const RcacLearner& L) {
    std::vector<std::pair<std::string, std::vector<float>>> t;
    auto add = [&](const std::string& net, const nn::Arena<float>& a) {
      for (const auto& info : a.tensors())
        t.push_back({net + "." + info.name, {a.param(0) + info.offset, a.param(0) + info.offset + info.size}});
    };
    add("encoder", L.encoder()->arena), add("decoder", L.decoder()->arena);
    add("task.q", L.task().q.arena), add("task.pi", L.task().pi.arena);
    add("cure.q", L.cure()->q.arena), add("cure.pi", L.cure()->pi.arena);
    return t;
  };
  const auto before = tensors(f);
  const UpdateStats sf = f.update(b1), sh = h.update(b1);
  ASSERT_TRUE(sf.actor_updated && sh.actor_updated);
  const std::pair<const char*, std::pair<double, double>> losses[] = {
      {"critic", {sf.critic_loss, sh.critic_loss}},
      {"actor", {sf.actor_loss, sh.actor_loss}},
      {"alpha", {sf.alpha_loss, sh.alpha_loss}},
      {"rae", {sf.rae_loss, sh.rae_loss}},
      {"cure critic", {sf.cure_critic_loss, sh.cure_critic_loss}},
      {"cure actor", {sf.cure_actor_loss, sh.cure_actor_loss}}};
  double worst_loss = 0;
  for (const auto& [name, v] : losses) {
    EXPECT_NEAR(v.second, v.first, 0.02 * std::abs(v.first)) << name << " loss";
    worst_loss = std::max(worst_loss, std::abs(v.second - v.first) / std::abs(v.first));
  }
  const auto af = tensors(f), ah = tensors(h);
  size_t checked = 0;
  double worst_cos = 1;
  std::string worst_name;
  for (size_t k = 0; k < before.size(); ++k) {
    double dot = 0, nf = 0, nh = 0;
    for (size_t i = 0; i < before[k].second.size(); ++i) {
      const double df = af[k].second[i] - before[k].second[i], dh = ah[k].second[i] - before[k].second[i];
      dot += df * dh, nf += df * df, nh += dh * dh;
    }
    if (nf == 0 && nh == 0) continue;  // a tensor this update does not step
    ++checked;
    const double cos = dot / std::sqrt(nf * nh);
    if (cos < worst_cos) worst_cos = cos, worst_name = before[k].first;
    EXPECT_GE(cos, 0.99) << before[k].first;
  }
  EXPECT_GT(checked, 20u);
  std::printf("bf16 (%s) vs fp32, one update: worst loss difference %.4f %%, lowest step cosine %.5f (%s), %zu "
              "tensors\n",
              cb.bf16_kernel.c_str(), 100 * worst_loss, worst_cos, worst_name.c_str(), checked);
}
INSTANTIATE_TEST_SUITE_P(Kernels, Bf16Update, ::testing::Values("direct/all", "direct/convs"),
                         [](const auto& info) {
                           std::string n = info.param;
                           for (auto& ch : n)
                             if (ch == '/') ch = '_';
                           return n;
                         });

// Which layers a bf16 learner rounds (the last part of bf16_kernel): with …/convs the 3×3 layers only — the
// feature heads (the 39 200-wide Linear layers at 84×84), the decoder's first Linear and its strided last
// deconvolution on fp32 GEMMs, as the first bf16 mode ran them; with …/all those too; set_precision switches them.
TEST(RcacUpdate, TheBf16LayersSettingReachesEveryNetwork) {
  if (!nn::bf16::missing_isa().empty()) GTEST_SKIP() << "precision: bf16 needs " << nn::bf16::missing_isa();
  TrainConfig c = tiny("rcac");
  c.precision = "bf16";
  auto layers_of = [](const RcacLearner& L) {
    const auto& dec = L.decoder()->stack;
    const int last = dec.layers() - 1;
    return std::vector<bool>{L.encoder()->head.bf16,
                             L.target_encoder()->head.bf16,
                             L.task().pi.head->bf16,
                             L.cure()->pi.head->bf16,
                             dec.fc_bf16(),
                             dec.deconv_shape(last, 1).bf16,
                             dec.deconv_shape(0, 1).bf16,
                             L.encoder()->trunk.precision == nn::Precision::kBf16};
  };
  const std::vector<bool> all(8, true), convs{false, false, false, false, false, false, true, true}, none(8, false);
  c.bf16_kernel = "emulated/direct/convs";
  RcacLearner L(c, 0, 2);
  EXPECT_EQ(layers_of(L), convs);
  c.bf16_kernel = "emulated/direct/all";
  RcacLearner A(c, 0, 2);
  EXPECT_EQ(layers_of(A), all);
  A.set_precision(nn::Precision::kFp32);
  EXPECT_EQ(layers_of(A), none);
  A.set_precision(nn::Precision::kBf16, nn::Bf16Layers::kConvs);
  EXPECT_EQ(layers_of(A), convs);
  nn::bf16::set_impl(nn::bf16::default_impl());
}

}  // namespace
}  // namespace rcac::learner
