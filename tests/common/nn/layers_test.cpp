// layers_test.cpp — every layer's backward pass against central finite differences in double precision
// (rel error ≤ 1e-6, grad_check.h), forward passes against naive loops, and proof that the checker catches a
// deliberately wrong gradient. Loss for a layer: L = Σ R ⊙ out with a fixed random R, so dL/dout = R.
#include <gtest/gtest.h>

#include <vector>

#include "common/nn/activations.h"
#include "common/nn/conv2d.h"
#include "common/nn/conv_transpose2d.h"
#include "common/nn/layer_norm.h"
#include "common/nn/linear.h"
#include "common/nn/tanh_gaussian.h"
#include "tests/common/nn/grad_check.h"

namespace rcac::nn {
namespace {

using testing::check_gradient;
using testing::dot;
using testing::randn_vector;

struct LinearCase {
  LinearShape s{3, 5, 4};
  NumpyRandomState rng{1};
  std::vector<double> x = randn_vector(15, rng), w = randn_vector(20, rng), b = randn_vector(4, rng),
                      R = randn_vector(12, rng);
  std::vector<double> out = std::vector<double>(12);
  double loss() {
    linear_forward(out.data(), x.data(), w.data(), b.data(), s);
    return dot(out.data(), R.data(), out.size());
  }
  void grads(std::vector<double>& dx, std::vector<double>& dw, std::vector<double>& db) {
    dx.assign(15, 0), dw.assign(20, 0), db.assign(4, 0);
    loss();
    linear_backward(dx.data(), dw.data(), db.data(), R.data(), x.data(), w.data(), s);
  }
};

TEST(Linear, BackwardMatchesFiniteDifferences) {
  LinearCase c;
  std::vector<double> dx, dw, db;
  c.grads(dx, dw, db);
  auto f = [&] { return c.loss(); };
  for (auto [name, p, g] : {std::tuple{"dx", &c.x, &dx}, std::tuple{"dw", &c.w, &dw}, std::tuple{"db", &c.b, &db}}) {
    const auto r = check_gradient(p->data(), p->size(), g->data(), f);
    EXPECT_TRUE(r.ok()) << r.str(name);
  }
}

TEST(Linear, BatchSmallerThanTheThreadCountSplitsColumnsAndStaysCorrect) {
  LinearCase c;  // batch 1: with 2 or more threads the forward pass splits W's rows across threads
  c.s = {1, 5, 4};
  c.x.resize(5), c.R.resize(4), c.out.resize(4);
  std::vector<double> dx, dw, db;
  c.grads(dx, dw, db);
  dx.resize(5);
  for (int o = 0; o < 4; ++o) {
    double e = c.b[o];
    for (int i = 0; i < 5; ++i) e += c.x[i] * c.w[o * 5 + i];
    EXPECT_NEAR(c.out[o], e, 1e-14);
  }
  auto f = [&] { return c.loss(); };
  const auto r = check_gradient(c.w.data(), c.w.size(), dw.data(), f);
  EXPECT_TRUE(r.ok()) << r.str("dw");
}

TEST(Linear, ForwardIsXWtPlusB) {
  LinearCase c;
  c.loss();
  for (int n = 0; n < 3; ++n)
    for (int o = 0; o < 4; ++o) {
      double e = c.b[o];
      for (int i = 0; i < 5; ++i) e += c.x[n * 5 + i] * c.w[o * 5 + i];
      EXPECT_NEAR(c.out[n * 4 + o], e, 1e-14);
    }
}

TEST(GradientCheck, CatchesADeliberatelyWrongGradient) {
  // The same check as above, on gradients broken in three ways a real bug would break them.
  LinearCase c;
  std::vector<double> dx, dw, db;
  c.grads(dx, dw, db);
  auto f = [&] { return c.loss(); };
  auto scaled = dw;
  scaled[7] *= 1.0 + 1e-4;  // one element off by 0.01 %
  EXPECT_FALSE(check_gradient(c.w.data(), c.w.size(), scaled.data(), f).ok());
  auto transposed = dw;  // W's gradient laid out as [I×O] instead of [O×I]
  for (int o = 0; o < 4; ++o)
    for (int i = 0; i < 5; ++i) transposed[i * 4 + o] = dw[o * 5 + i];
  EXPECT_FALSE(check_gradient(c.w.data(), c.w.size(), transposed.data(), f).ok());
  std::vector<double> zero(dx.size(), 0.0);  // a backward that forgot the input gradient
  EXPECT_FALSE(check_gradient(c.x.data(), c.x.size(), zero.data(), f).ok());
}

// Naive direct convolution, as the definition reads.
std::vector<double> naive_conv(const std::vector<double>& x, const std::vector<double>& w,
                               const std::vector<double>& b, const Conv2dShape& s) {
  const int OH = s.out_h(), OW = s.out_w();
  std::vector<double> out(static_cast<size_t>(s.batch) * s.out_c * OH * OW);
  for (int n = 0; n < s.batch; ++n)
    for (int co = 0; co < s.out_c; ++co)
      for (int oy = 0; oy < OH; ++oy)
        for (int ox = 0; ox < OW; ++ox) {
          double acc = b[co];
          for (int ci = 0; ci < s.in_c; ++ci)
            for (int ky = 0; ky < 3; ++ky)
              for (int kx = 0; kx < 3; ++kx)
                acc += w[((co * s.in_c + ci) * 3 + ky) * 3 + kx] *
                       x[((n * s.in_c + ci) * s.in_h + oy * s.stride + ky) * s.in_w + ox * s.stride + kx];
          out[((n * s.out_c + co) * OH + oy) * OW + ox] = acc;
        }
  return out;
}

class Conv2dTest : public ::testing::TestWithParam<int> {};

TEST_P(Conv2dTest, ForwardMatchesTheDefinitionAndBackwardMatchesFiniteDifferences) {
  const Conv2dShape s{2, 3, 8, 7, 4, GetParam()};
  NumpyRandomState rng(2);
  auto x = randn_vector(2 * 3 * 8 * 7, rng), w = randn_vector(4 * 3 * 9, rng), b = randn_vector(4, rng);
  const size_t n_out = static_cast<size_t>(2) * 4 * s.out_h() * s.out_w();
  auto R = randn_vector(n_out, rng);
  std::vector<double> out(n_out);
  Scratch<double> ws;
  auto loss = [&] {
    conv2d_forward(out.data(), x.data(), w.data(), b.data(), s, ws);
    return dot(out.data(), R.data(), n_out);
  };
  loss();
  const auto ref = naive_conv(x, w, b, s);
  for (size_t i = 0; i < n_out; ++i) ASSERT_NEAR(out[i], ref[i], 1e-12) << i;
  std::vector<double> dx(x.size()), dw(w.size(), 0.0), db(b.size(), 0.0);
  conv2d_backward(dx.data(), dw.data(), db.data(), R.data(), x.data(), w.data(), s, ws);
  for (auto [name, p, g] : {std::tuple{"dx", &x, &dx}, std::tuple{"dw", &w, &dw}, std::tuple{"db", &b, &db}}) {
    const auto r = check_gradient(p->data(), p->size(), g->data(), loss, 60);
    EXPECT_TRUE(r.ok()) << r.str(name) << " stride " << s.stride;
  }
}
INSTANTIATE_TEST_SUITE_P(Strides, Conv2dTest, ::testing::Values(1, 2));

struct DeconvParam {
  int stride, output_padding;
};
class ConvTranspose2dTest : public ::testing::TestWithParam<DeconvParam> {};

TEST_P(ConvTranspose2dTest, ForwardIsTheAdjointOfConvAndBackwardMatchesFiniteDifferences) {
  const auto [stride, pad] = GetParam();
  const ConvTranspose2dShape s{2, 3, 4, 5, 2, stride, pad};
  NumpyRandomState rng(3);
  const size_t n_in = 2 * 3 * 4 * 5, n_out = static_cast<size_t>(2) * 2 * s.out_h() * s.out_w();
  auto x = randn_vector(n_in, rng), w = randn_vector(3 * 2 * 9, rng), b = randn_vector(2, rng),
       R = randn_vector(n_out, rng);
  std::vector<double> out(n_out);
  Scratch<double> ws;
  auto loss = [&] {
    conv_transpose2d_forward(out.data(), x.data(), w.data(), b.data(), s, ws);
    return dot(out.data(), R.data(), n_out);
  };
  // Adjoint identity: <deconv(x) − b, y> = <x, conv_{w}(y)> where conv uses the same [Cin, Cout] weights.
  std::vector<double> zero_b(2, 0.0), zero_b3(3, 0.0);
  conv_transpose2d_forward(out.data(), x.data(), w.data(), zero_b.data(), s, ws);
  const Conv2dShape cs{2, 2, s.out_h(), s.out_w(), 3, stride};
  ASSERT_EQ(cs.out_h(), 4);
  ASSERT_EQ(cs.out_w(), 5);
  std::vector<double> cy(n_in);
  conv2d_forward(cy.data(), R.data(), w.data(), zero_b3.data(), cs, ws);
  EXPECT_NEAR(dot(out.data(), R.data(), n_out), dot(x.data(), cy.data(), n_in), 1e-10);

  loss();
  std::vector<double> dx(n_in), dw(w.size(), 0.0), db(2, 0.0);
  conv_transpose2d_backward(dx.data(), dw.data(), db.data(), R.data(), x.data(), w.data(), s, ws);
  for (auto [name, p, g] : {std::tuple{"dx", &x, &dx}, std::tuple{"dw", &w, &dw}, std::tuple{"db", &b, &db}}) {
    const auto r = check_gradient(p->data(), p->size(), g->data(), loss, 60);
    EXPECT_TRUE(r.ok()) << r.str(name) << " stride " << stride;
  }
}
INSTANTIATE_TEST_SUITE_P(StridesAndPadding, ConvTranspose2dTest,
                         ::testing::Values(DeconvParam{1, 0}, DeconvParam{2, 0}, DeconvParam{2, 1}));

TEST(LayerNorm, BackwardMatchesFiniteDifferences) {
  const int rows = 3, D = 6;
  NumpyRandomState rng(4);
  auto x = randn_vector(rows * D, rng, 2.0), g = randn_vector(D, rng), be = randn_vector(D, rng),
       R = randn_vector(rows * D, rng);
  std::vector<double> out(rows * D), mean(rows), rstd(rows);
  auto loss = [&] {
    layer_norm_forward(out.data(), mean.data(), rstd.data(), x.data(), g.data(), be.data(), rows, D);
    return dot(out.data(), R.data(), out.size());
  };
  loss();
  // Each normalised row has mean beta-weighted 0 and variance 1 before the affine part.
  std::vector<double> dx(x.size()), dg(D, 0.0), db(D, 0.0);
  layer_norm_backward(dx.data(), dg.data(), db.data(), R.data(), x.data(), mean.data(), rstd.data(), g.data(), rows, D);
  for (auto [name, p, gr] : {std::tuple{"dx", &x, &dx}, std::tuple{"dgamma", &g, &dg}, std::tuple{"dbeta", &be, &db}}) {
    const auto r = check_gradient(p->data(), p->size(), gr->data(), loss);
    EXPECT_TRUE(r.ok()) << r.str(name);
  }
}

TEST(Activations, ReluAndTanhBackwardMatchFiniteDifferences) {
  NumpyRandomState rng(5);
  auto x = randn_vector(20, rng), R = randn_vector(20, rng);
  for (double& v : x)
    if (std::abs(v) < 1e-3) v = 0.5;  // keep away from ReLU's kink
  std::vector<double> y(20), dx(20);
  auto relu_loss = [&] {
    relu_forward(y.data(), x.data(), 20);
    return dot(y.data(), R.data(), 20);
  };
  relu_loss();
  relu_backward(dx.data(), R.data(), y.data(), 20);
  auto r = check_gradient(x.data(), 20, dx.data(), relu_loss);
  EXPECT_TRUE(r.ok()) << r.str("relu");
  auto tanh_loss = [&] {
    tanh_forward(y.data(), x.data(), 20);
    return dot(y.data(), R.data(), 20);
  };
  tanh_loss();
  tanh_backward(dx.data(), R.data(), y.data(), 20);
  r = check_gradient(x.data(), 20, dx.data(), tanh_loss);
  EXPECT_TRUE(r.ok()) << r.str("tanh");
}

TEST(TanhGaussian, SampleLogPiAndBackwardMatchTheFormulaAndFiniteDifferences) {
  const TanhGaussianShape s{4, 3};
  NumpyRandomState rng(6);
  auto mlp = randn_vector(4 * 6, rng, 0.7), eps = randn_vector(12, rng), Ra = randn_vector(12, rng),
       Rl = randn_vector(4, rng);
  std::vector<double> a(12), lp(4), ls(12);
  auto loss = [&] {
    tanh_gaussian_forward(a.data(), lp.data(), ls.data(), mlp.data(), eps.data(), s);
    return dot(a.data(), Ra.data(), 12) + dot(lp.data(), Rl.data(), 4);
  };
  loss();
  for (int n = 0; n < 4; ++n) {  // the formula, written out
    double expected_lp = 0;
    for (int j = 0; j < 3; ++j) {
      const double mu = mlp[n * 6 + j], x = mlp[n * 6 + 3 + j];
      const double log_std = -10 + 6 * (std::tanh(x) + 1);
      EXPECT_GE(log_std, -10.0);
      EXPECT_LE(log_std, 2.0);
      const double act = std::tanh(mu + std::exp(log_std) * eps[n * 3 + j]);
      EXPECT_NEAR(a[n * 3 + j], act, 1e-15);
      expected_lp += -0.5 * eps[n * 3 + j] * eps[n * 3 + j] - log_std - 0.5 * std::log(2 * M_PI) -
                     std::log(std::max(0.0, 1 - act * act) + 1e-6);
    }
    EXPECT_NEAR(lp[n], expected_lp, 1e-12);
  }
  std::vector<double> d(24);
  tanh_gaussian_backward(d.data(), Ra.data(), Rl.data(), mlp.data(), eps.data(), a.data(), ls.data(), s);
  const auto r = check_gradient(mlp.data(), mlp.size(), d.data(), loss);
  EXPECT_TRUE(r.ok()) << r.str("d[mu|log_std]");

  // Deterministic mode: a = tanh(μ), no noise.
  auto det_loss = [&] {
    tanh_gaussian_forward(a.data(), lp.data(), ls.data(), mlp.data(), static_cast<const double*>(nullptr), s);
    return dot(a.data(), Ra.data(), 12);
  };
  det_loss();
  EXPECT_NEAR(a[4], std::tanh(mlp[6 + 1]), 1e-15);
  tanh_gaussian_backward(d.data(), Ra.data(), static_cast<const double*>(nullptr), mlp.data(),
                         static_cast<const double*>(nullptr), a.data(), ls.data(), s);
  const auto r2 = check_gradient(mlp.data(), mlp.size(), d.data(), det_loss);
  EXPECT_TRUE(r2.ok()) << r2.str("deterministic");
}

TEST(TanhGaussian, OtherLogStdBoundsMapIntoTheirRangeWithCorrectGradients) {
  const TanhGaussianShape s{3, 2, -5.0, 1.0};
  NumpyRandomState rng(9);
  auto mlp = randn_vector(3 * 4, rng, 2.0), eps = randn_vector(6, rng), Ra = randn_vector(6, rng),
       Rl = randn_vector(3, rng);
  std::vector<double> a(6), lp(3), ls(6);
  auto loss = [&] {
    tanh_gaussian_forward(a.data(), lp.data(), ls.data(), mlp.data(), eps.data(), s);
    return dot(a.data(), Ra.data(), 6) + dot(lp.data(), Rl.data(), 3);
  };
  loss();
  for (int n = 0; n < 3; ++n)
    for (int j = 0; j < 2; ++j) {
      const double x = mlp[n * 4 + 2 + j];
      EXPECT_NEAR(ls[n * 2 + j], -5.0 + 3.0 * (std::tanh(x) + 1), 1e-14);
    }
  std::vector<double> d(12);
  tanh_gaussian_backward(d.data(), Ra.data(), Rl.data(), mlp.data(), eps.data(), a.data(), ls.data(), s);
  const auto r = check_gradient(mlp.data(), mlp.size(), d.data(), loss);
  EXPECT_TRUE(r.ok()) << r.str("d[mu|log_std] with bounds [-5, 1]");
}

}  // namespace
}  // namespace rcac::nn
