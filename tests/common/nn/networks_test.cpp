// networks_test.cpp — whole-network gradients against central finite differences in double precision on tiny
// shapes (encoder→critic, encoder→decoder with the RAE objective, actor with log π through the critic, and the
// α loss), the float32 forward against the double one at 84×84 and 64×64, and the shapes docs/design.md §1 gives.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <vector>

#include "common/nn/networks.h"
#include "tests/common/nn/grad_check.h"

namespace rcac::nn {
namespace {

using testing::check_gradient;
using testing::dot;
using testing::randn_vector;

NetConfig tiny() {
  NetConfig c;
  c.frame_stack = 1;  // 3 channels
  c.image_size = 15;  // 15 → 7 → 5 → 3 → 1
  c.filters = 4;
  c.feature_dim = 5;
  c.hidden = 8;
  c.action_dim = 2;
  c.max_batch = 3;
  return c;
}

struct TinyNets {
  NetConfig c = tiny();
  Encoder<double> enc{c};
  Critic<double> critic{c};
  Decoder<double> dec{c, enc.trunk.shapes()};
  Actor<double> actor{c, enc.conv_out_size()};
  NumpyRandomState rng{7};
  int B = 3;
  std::vector<double> x, a;
  TinyNets() {
    enc.init(rng), critic.init(rng), dec.init(rng), actor.init(rng);
    // Perturb everything and give biases a positive offset, so the tiny ReLU layers are mostly alive (a dead
    // layer would make its gradients trivially zero) and no pre-activation sits at a kink.
    for (Arena<double>* ar : {&enc.arena, &critic.arena, &dec.arena, &actor.arena})
      for (size_t t = 0; t < ar->tensors().size(); ++t) {
        const bool bias = ar->tensors()[t].name.ends_with(".b");
        double* p = ar->param(static_cast<int>(t));
        for (size_t k = 0; k < ar->tensors()[t].size; ++k) p[k] += (bias ? 0.1 : 0.0) + 0.05 * rng.randn();
      }
    x.resize(c.image().size() * B);
    for (auto& v : x) v = rng.random_sample();
    a = randn_vector(static_cast<size_t>(B) * c.action_dim, rng, 0.5);
  }
  void zero() {
    enc.arena.zero_grad(), critic.arena.zero_grad(), dec.arena.zero_grad(), actor.arena.zero_grad();
  }
};

void expect_grads(Arena<double>& arena, const std::function<double()>& loss, const char* who, int checks = 80) {
  auto grads = std::vector<double>(arena.grads().begin(), arena.grads().end());
  for (size_t t = 0; t < arena.tensors().size(); ++t) {
    const auto& info = arena.tensors()[t];
    const double* g = grads.data() + info.offset;
    EXPECT_TRUE(std::any_of(g, g + info.size, [](double v) { return v != 0.0; }))
        << who << " " << info.name << ": every gradient is zero, the check would prove nothing";
    const auto r = check_gradient(arena.param(static_cast<int>(t)), info.size, grads.data() + info.offset, loss,
                                  checks / 4 + 4, static_cast<uint32_t>(t + 1));
    EXPECT_TRUE(r.ok()) << r.str(std::string(who) + " " + info.name);
  }
}

TEST(Networks, EncoderThroughCriticGradientsMatchFiniteDifferences) {
  TinyNets n;
  auto r1 = randn_vector(n.B, n.rng), r2 = randn_vector(n.B, n.rng);
  auto loss = [&] {
    const double* z = n.enc.forward(n.x.data(), n.B);
    n.critic.forward(z, n.a.data(), n.B);
    return dot(n.critic.q1(), r1.data(), n.B) + dot(n.critic.q2(), r2.data(), n.B);
  };
  loss();
  n.zero();
  std::vector<double> dz(static_cast<size_t>(n.B) * n.c.feature_dim), da(static_cast<size_t>(n.B) * n.c.action_dim);
  n.critic.backward(r1.data(), r2.data(), dz.data(), da.data(), n.B);
  n.enc.backward(dz.data(), n.B);
  expect_grads(n.critic.arena, loss, "critic");
  expect_grads(n.enc.arena, loss, "encoder");
  const auto r = check_gradient(n.a.data(), n.a.size(), da.data(), loss);
  EXPECT_TRUE(r.ok()) << r.str("dQ/da");
}

TEST(Networks, EncoderThroughDecoderGradientsOfTheRaeObjectiveMatchFiniteDifferences) {
  TinyNets n;
  const double lambda_z = 0.1;  // larger than the paper's 1e-6 so the latent term is visible to the check
  const size_t P = n.c.image().size();
  std::vector<double> target(P * n.B);
  for (auto& t : target) t = n.rng.random_sample() - 0.5;
  auto loss = [&] {
    const double* z = n.enc.forward(n.x.data(), n.B);
    const double* rec = n.dec.forward(z, n.B);
    double total = 0;
    for (int i = 0; i < n.B; ++i) {  // J_i = mean_pixels (ô − target)² + λ_z ½‖z_i‖²
      double se = 0, zz = 0;
      for (size_t p = 0; p < P; ++p) se += (rec[i * P + p] - target[i * P + p]) * (rec[i * P + p] - target[i * P + p]);
      for (int k = 0; k < n.c.feature_dim; ++k) zz += z[i * n.c.feature_dim + k] * z[i * n.c.feature_dim + k];
      total += se / P + lambda_z * 0.5 * zz;
    }
    return total / n.B;
  };
  loss();
  n.zero();
  const double* z = n.enc.forward(n.x.data(), n.B);
  const double* rec = n.dec.forward(z, n.B);
  std::vector<double> drec(P * n.B), dz(static_cast<size_t>(n.B) * n.c.feature_dim);
  for (size_t k = 0; k < drec.size(); ++k) drec[k] = 2.0 * (rec[k] - target[k]) / (P * n.B);
  n.dec.backward(drec.data(), dz.data(), n.B);
  for (size_t k = 0; k < dz.size(); ++k) dz[k] += lambda_z * z[k] / n.B;
  n.enc.backward(dz.data(), n.B);
  expect_grads(n.dec.arena, loss, "decoder");
  expect_grads(n.enc.arena, loss, "encoder");
}

TEST(Networks, ActorLossWithLogPiAndAlphaLossGradientsMatchFiniteDifferences) {
  TinyNets n;
  const int B = n.B, A = n.c.action_dim;
  auto eps = randn_vector(static_cast<size_t>(B) * A, n.rng);
  double log_alpha = std::log(0.1);
  const double target_entropy = -A;
  // SAC-AE: actor_loss = mean(α·log π − min(Q1, Q2)), critic evaluated on the detached encoder output.
  const double* z0 = n.enc.forward(n.x.data(), B);
  std::vector<double> z(z0, z0 + static_cast<size_t>(B) * n.c.feature_dim);
  std::vector<double> conv(n.enc.conv_out(), n.enc.conv_out() + n.enc.conv_out_size() * B);
  auto actor_loss = [&] {
    n.actor.forward(conv.data(), eps.data(), B);
    n.critic.forward(z.data(), n.actor.action(), B);
    double l = 0;
    for (int i = 0; i < B; ++i)
      l += std::exp(log_alpha) * n.actor.log_pi()[i] - std::min(n.critic.q1()[i], n.critic.q2()[i]);
    return l / B;
  };
  actor_loss();
  n.zero();
  std::vector<double> dq1(B), dq2(B), da(static_cast<size_t>(B) * A), dlp(B, std::exp(log_alpha) / B);
  for (int i = 0; i < B; ++i) (n.critic.q1()[i] <= n.critic.q2()[i] ? dq1 : dq2)[i] = -1.0 / B;
  n.critic.backward(dq1.data(), dq2.data(), nullptr, da.data(), B);
  n.actor.backward(da.data(), dlp.data(), B);
  expect_grads(n.actor.arena, actor_loss, "actor");
  // That the actor step leaves the encoder alone is checked through the learner itself
  // (tests/learner/rcac_update_test.cpp, TheActorStepLeavesTheEncoderAlone).

  // α loss = mean(α · (−log π − H̄)) with log π detached; gradient with respect to log α.
  std::vector<double> lp(n.actor.log_pi(), n.actor.log_pi() + B);
  auto alpha_loss = [&] {
    double l = 0;
    for (int i = 0; i < B; ++i) l += std::exp(log_alpha) * (-lp[i] - target_entropy);
    return l / B;
  };
  double analytic = 0;
  for (int i = 0; i < B; ++i) analytic += std::exp(log_alpha) * (-lp[i] - target_entropy) / B;
  const auto r = check_gradient(&log_alpha, 1, &analytic, alpha_loss);
  EXPECT_TRUE(r.ok()) << r.str("d alpha_loss / d log alpha");
}

template <class F>
double max_rel_diff(const float* a, const double* b, size_t n, F) {
  double worst = 0, scale = 1e-3;
  for (size_t i = 0; i < n; ++i) scale = std::max(scale, std::abs(b[i]));
  for (size_t i = 0; i < n; ++i) worst = std::max(worst, std::abs(a[i] - b[i]) / scale);
  return worst;
}

class FullSize : public ::testing::TestWithParam<int> {};

TEST_P(FullSize, Float32ForwardMatchesDoubleAndShapesFollowTheConvArithmetic) {
  NetConfig c;
  c.image_size = GetParam();
  c.action_dim = 6;
  c.max_batch = 2;
  const int B = 2;
  Encoder<double> ed(c);
  Encoder<float> ef(c);
  const int h1 = (c.image_size - 3) / 2 + 1, h4 = h1 - 6;
  EXPECT_EQ(ed.trunk.out_shape().height, h4);
  EXPECT_EQ(ed.conv_out_size(), static_cast<size_t>(32) * h4 * h4);
  if (c.image_size == 84) {
    EXPECT_EQ(ed.conv_out_size(), 39200u);  // docs/design.md §1: 84→41→39→37→35, 39 200
  }
  Decoder<double> dd(c, ed.trunk.shapes());
  Decoder<float> df(c, ef.trunk.shapes());
  Actor<double> ad(c, ed.conv_out_size());
  Actor<float> af(c, ef.conv_out_size());
  Critic<double> cd(c);
  Critic<float> cf(c);
  NumpyRandomState rng(11);
  ed.init(rng), dd.init(rng), ad.init(rng), cd.init(rng);
  ef.arena.copy_params_from(ed.arena), df.arena.copy_params_from(dd.arena);
  af.arena.copy_params_from(ad.arena), cf.arena.copy_params_from(cd.arena);

  std::vector<uint8_t> obs(c.image().size() * B);
  for (auto& o : obs) o = static_cast<uint8_t>(rng.random_sample() * 256);
  std::vector<double> xd(obs.size());
  std::vector<float> xf(obs.size());
  pixels_to_input(xd.data(), obs.data(), obs.size());
  pixels_to_input(xf.data(), obs.data(), obs.size());
  auto eps_d = randn_vector(static_cast<size_t>(B) * 6, rng);
  std::vector<float> eps_f(eps_d.begin(), eps_d.end());

  const double* zd = ed.forward(xd.data(), B);
  const float* zf = ef.forward(xf.data(), B);
  EXPECT_LT(max_rel_diff(zf, zd, static_cast<size_t>(B) * 50, 0), 1e-4) << "encoder";
  const double* rd = dd.forward(zd, B);
  const float* rf = df.forward(zf, B);
  EXPECT_LT(max_rel_diff(rf, rd, c.image().size() * B, 0), 1e-4) << "decoder";
  ad.forward(ed.conv_out(), eps_d.data(), B);
  af.forward(ef.conv_out(), eps_f.data(), B);
  EXPECT_LT(max_rel_diff(af.action(), ad.action(), static_cast<size_t>(B) * 6, 0), 1e-4) << "actor action";
  EXPECT_LT(max_rel_diff(af.log_pi(), ad.log_pi(), B, 0), 1e-4) << "actor log pi";
  cd.forward(zd, ad.action(), B);
  cf.forward(zf, af.action(), B);
  EXPECT_LT(max_rel_diff(cf.q1(), cd.q1(), B, 0), 1e-4) << "Q1";
  EXPECT_LT(max_rel_diff(cf.q2(), cd.q2(), B, 0), 1e-4) << "Q2";
}
INSTANTIATE_TEST_SUITE_P(ImageSizes, FullSize, ::testing::Values(84, 64));

TEST(Networks, ADetachedConvPassMatchesForwardAndLeavesTheBackwardStateAlone) {
  TinyNets n;
  std::vector<double> x2(n.x.size());
  for (auto& v : x2) v = n.rng.random_sample();
  auto r = randn_vector(static_cast<size_t>(n.B) * n.c.feature_dim, n.rng);
  auto grads_of = [&](bool detached_pass_between) {
    n.zero();
    n.enc.forward(n.x.data(), n.B);
    if (detached_pass_between) n.enc.forward_conv_detached(x2.data(), n.B);
    n.enc.backward(r.data(), n.B);
    return std::vector<double>(n.enc.arena.grads().begin(), n.enc.arena.grads().end());
  };
  EXPECT_EQ(grads_of(false), grads_of(true));
  const double* det = n.enc.forward_conv_detached(x2.data(), n.B);
  std::vector<double> a(det, det + n.enc.conv_out_size() * n.B);
  const double* kept = n.enc.forward_conv(x2.data(), n.B);
  EXPECT_EQ(a, std::vector<double>(kept, kept + a.size()));
}

TEST(Networks, AFrozenActorMatchesTheTrainingPathBeforeAndAfterAWeightRefresh) {
  NetConfig c;
  c.image_size = 64;
  c.action_dim = 3;
  c.max_batch = 1;
  Encoder<float> enc(c);
  Actor<float> actor(c, enc.conv_out_size());
  NumpyRandomState rng(13);
  enc.init(rng), actor.init(rng);
  std::vector<float> x(c.image().size());
  for (auto& v : x) v = static_cast<float>(rng.random_sample());
  const float* conv = enc.forward_conv(x.data(), 1);
  auto out = [&] { return std::vector<float>(actor.mlp_out(), actor.mlp_out() + 6); };
  auto expect_close = [](const std::vector<float>& a, const std::vector<float>& b) {
    for (size_t j = 0; j < a.size(); ++j) EXPECT_NEAR(a[j], b[j], 1e-5 * (1 + std::abs(b[j]))) << j;
  };
  actor.forward(conv, nullptr, 1);
  const auto dense = out();
  actor.freeze_weights();
  actor.forward(conv, nullptr, 1);
  expect_close(out(), dense);  // the sparse transposed path computes the same outputs
  for (auto& p : actor.arena.params()) p *= 0.5f;  // a weight refresh...
  actor.freeze_weights();                          // ...followed by the freeze the contract asks for
  actor.forward(conv, nullptr, 1);
  const auto refrozen = out();
  actor.thaw_weights();
  actor.forward(conv, nullptr, 1);
  expect_close(refrozen, out());
  bool changed = false;
  for (size_t j = 0; j < 6; ++j) changed |= std::abs(refrozen[j] - dense[j]) > 1e-4f;
  EXPECT_TRUE(changed) << "the refresh did not reach the outputs";
}

TEST(Networks, ConvWeightsAreOneContiguousPrefixOfTheEncoderArena) {
  NetConfig c;
  c.max_batch = 1;
  Encoder<float> e(c);
  const auto conv = e.conv_params();
  EXPECT_EQ(conv.data(), e.arena.params().data());
  size_t expected = 0;
  for (const auto& t : e.arena.tensors())
    if (t.name.rfind("conv", 0) == 0) expected = t.offset + t.size;
  EXPECT_EQ(conv.size(), expected);
  EXPECT_EQ(e.arena.tensors()[8].name, "head.fc.w");
}

}  // namespace
}  // namespace rcac::nn
