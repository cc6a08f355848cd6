// gemm_bf16_test.cpp — the bf16 matrix product (common/nn/kernels/gemm_bf16.h) and the bf16 Linear layer built on it:
// for every operand layout and shapes that cross each blocking edge (odd K, K past one packed block, M past one
// row block and not a multiple of the 6-row tile, N past one column block and not a multiple of 16), the product
// equals the double product of the bf16-rounded operands to float summation error, and is measurably away from
// the one of the unrounded operands; the native and emulated dot products give the same bits; gemm_parallel gives
// the bits of each thread's rows; the Linear layer's forward, input gradient and weight gradient each round their
// own operands and stay inside the bf16 mode's
// bounds of the double layer (forward ≤ 1e-2 of the RMS, gradients' cosine ≥ 0.999).
#include <gtest/gtest.h>

#include <cmath>
#include <string>
#include <vector>

#include "common/nn/bf16.h"
#include "common/nn/kernels/conv3x3_avx512.h"
#include "common/nn/kernels/gemm_bf16.h"
#include "common/nn/linear.h"
#include "common/nn/parallel.h"
#include "common/numpy_random.h"
#include "common/nn/accuracy.h"

namespace rcac::nn {
namespace {

std::vector<float> randn(size_t n, NumpyRandomState& rng) {
  std::vector<float> v(n);
  for (auto& x : v) x = static_cast<float>(rng.randn());
  return v;
}
std::vector<float> rounded(std::vector<float> v) {
  for (auto& x : v) x = bf16::round(x);
  return v;
}
using accuracy::cosine;
using accuracy::err_over_rms;
// C = op(A)·op(B) in double, on the stored layouts of gemm().
std::vector<double> reference(const std::vector<float>& A, const std::vector<float>& B, int M, int N, int K, bool ta,
                              bool tb) {
  std::vector<double> C(static_cast<size_t>(M) * N, 0.0);
  for (int i = 0; i < M; ++i)
    for (int j = 0; j < N; ++j) {
      double acc = 0;
      for (int k = 0; k < K; ++k)
        acc += double(ta ? A[static_cast<size_t>(k) * M + i] : A[static_cast<size_t>(i) * K + k]) *
               double(tb ? B[static_cast<size_t>(j) * K + k] : B[static_cast<size_t>(k) * N + j]);
      C[static_cast<size_t>(i) * N + j] = acc;
    }
  return C;
}

struct ImplScope {
  explicit ImplScope(bf16::Impl i) : saved(bf16::impl()) { bf16::set_impl(i); }
  ~ImplScope() { bf16::set_impl(saved); }
  bf16::Impl saved;
};
std::vector<bf16::Impl> dot_impls() {
  std::vector<bf16::Impl> v{bf16::Impl::kEmulated};
  if (bf16::missing_isa().empty()) v.push_back(bf16::Impl::kNative);
  return v;
}

struct Shape {
  int M, N, K;
};
// {7, 50, 4100}: three packed K blocks of a narrow B (2 048 k each), the accumulation across them as the 39 200-wide
// Linear forward runs it; {9, 4200, 130}: three column blocks of a wide B (2 016 columns each), as its weight gradient.
const Shape kShapes[] = {{1, 1, 1},     {7, 19, 5},   {13, 70, 301},   {101, 530, 33},
                         {6, 64, 512},  {200, 50, 600}, {7, 50, 4100}, {9, 4200, 130}};

TEST(Bf16Gemm, IsTheDoubleProductOfTheRoundedOperandsForEveryLayoutAndEdge) {
  if (!avx512::available()) GTEST_SKIP() << "no AVX-512 kernels here (this build or this CPU)";
  for (const bf16::Impl impl : dot_impls()) {
    SCOPED_TRACE(bf16::impl_name(impl));
    ImplScope scope(impl);
    for (const Shape s : kShapes)
      for (const bool ta : {false, true})
        for (const bool tb : {false, true}) {
          SCOPED_TRACE(std::to_string(s.M) + "x" + std::to_string(s.N) + "x" + std::to_string(s.K) +
                       (ta ? " ta" : "") + (tb ? " tb" : ""));
          NumpyRandomState rng(11);
          const std::vector<float> A = randn(static_cast<size_t>(s.M) * s.K, rng),
                                   B = randn(static_cast<size_t>(s.K) * s.N, rng);
          std::vector<float> C(static_cast<size_t>(s.M) * s.N, 7.f);
          bf16::gemm(C.data(), A.data(), B.data(), s.M, s.N, s.K, ta, tb, false);
          const std::vector<double> on_rounded = reference(rounded(A), rounded(B), s.M, s.N, s.K, ta, tb);
          EXPECT_LT(err_over_rms(C, on_rounded), 1e-5);
          if (s.K >= 5) {  // a single product may happen to be exact
            EXPECT_GT(err_over_rms(C, reference(A, B, s.M, s.N, s.K, ta, tb)), 1e-4) << "operands not rounded";
          }
          // accumulate: C += the same product
          std::vector<float> C2 = C;
          bf16::gemm(C2.data(), A.data(), B.data(), s.M, s.N, s.K, ta, tb, true);
          std::vector<double> twice(on_rounded);
          for (auto& v : twice) v *= 2;
          EXPECT_LT(err_over_rms(C2, twice), 1e-5) << "accumulate";
        }
  }
}

// A strided C: only its own M×N block is written, with ldc > N.
TEST(Bf16Gemm, WritesOnlyItsBlockOfAStridedResult) {
  if (!avx512::available()) GTEST_SKIP() << "no AVX-512 kernels here (this build or this CPU)";
  NumpyRandomState rng(3);
  const int M = 9, N = 21, K = 17, ldc = 40;
  const std::vector<float> A = randn(M * K, rng), B = randn(K * N, rng);
  std::vector<float> C(static_cast<size_t>(M) * ldc, -3.f);
  bf16::gemm(C.data(), ldc, A.data(), K, B.data(), N, M, N, K, false, false, false);
  for (int i = 0; i < M; ++i)
    for (int j = N; j < ldc; ++j) EXPECT_EQ(C[static_cast<size_t>(i) * ldc + j], -3.f);
}

TEST(Bf16Gemm, NativeAndEmulatedDotProductsGiveTheSameBits) {
  if (!bf16::missing_isa().empty()) GTEST_SKIP() << "no native bf16 here: " << bf16::missing_isa();
  NumpyRandomState rng(4);
  const int M = 37, N = 90, K = 700;
  const std::vector<float> A = randn(M * K, rng), B = randn(K * N, rng);
  std::vector<float> c[2];
  int n = 0;
  for (const bf16::Impl impl : {bf16::Impl::kEmulated, bf16::Impl::kNative}) {
    ImplScope scope(impl);
    const uint64_t calls = bf16::kernel_calls(impl);
    c[n].assign(static_cast<size_t>(M) * N, 0.f);
    bf16::gemm(c[n].data(), A.data(), B.data(), M, N, K, false, true, false);
    EXPECT_EQ(bf16::kernel_calls(impl), calls + 1) << bf16::impl_name(impl);
    ++n;
  }
  EXPECT_EQ(c[0], c[1]);
}

// gemm_parallel (each product on all threads: a wide op(B) split by columns, otherwise C's rows) gives the bits of
// gemm() run by each thread on its rows as block_of splits them — the split the Linear layers used before — for
// shapes that take each path (wide, wide transposed and larger than C, wide transposed and smaller: rows; narrow;
// fewer rows than threads), past one packed block of k (1200 columns: a thread's 600 alone would be blocked in
// longer runs of k), on 1, 2 and 3 threads, accumulating or not.
TEST(Bf16Gemm, TheParallelProductGivesTheBitsOfEachThreadsRows) {
  if (!avx512::available()) GTEST_SKIP() << "no AVX-512 kernels here (this build or this CPU)";
  const int saved = omp_get_max_threads();
  const Shape shapes[] = {{50, 4200, 130}, {128, 4200, 50}, {40, 1200, 500},
                          {128, 50, 4100}, {5, 300, 7},     {2, 50, 300}};
  for (const bf16::Impl impl : dot_impls()) {
    ImplScope scope(impl);
    for (const int nt : {1, 2, 3}) {
      omp_set_num_threads(nt);
      for (const Shape s : shapes)
        for (const bool ta : {false, true})
          for (const bool tb : {false, true})
            for (const bool acc : {false, true}) {
              SCOPED_TRACE(std::string(bf16::impl_name(impl)) + " " + std::to_string(nt) + " threads " +
                           std::to_string(s.M) + "x" + std::to_string(s.N) + "x" + std::to_string(s.K) +
                           (ta ? " ta" : "") + (tb ? " tb" : "") + (acc ? " accumulate" : ""));
              NumpyRandomState rng(5);
              const std::vector<float> A = randn(static_cast<size_t>(s.M) * s.K, rng),
                                       B = randn(static_cast<size_t>(s.K) * s.N, rng),
                                       C0 = randn(static_cast<size_t>(s.M) * s.N, rng);
              const int lda = ta ? s.M : s.K, ldb = tb ? s.K : s.N;
              std::vector<float> rows = C0, team = C0;
              for (int t = 0; t < nt; ++t) {
                const Block r = block_of(s.M, t, nt);
                if (r.end == r.begin) continue;
                const float* Ar = ta ? A.data() + r.begin : A.data() + static_cast<size_t>(r.begin) * lda;
                bf16::gemm(rows.data() + static_cast<size_t>(r.begin) * s.N, s.N, Ar, lda, B.data(), ldb,
                           r.end - r.begin, s.N, s.K, ta, tb, acc);
              }
              bf16::gemm_parallel(team.data(), s.N, A.data(), lda, B.data(), ldb, s.M, s.N, s.K, ta, tb, acc);
              EXPECT_EQ(team, rows);
            }
    }
  }
  omp_set_num_threads(saved);
}

// The bf16 Linear layer: each pass against the double product of its own rounded operands (forward: x and W;
// input gradient: dY and W; weight gradient: dY and x), away from the unrounded ones, and within the bf16 mode's
// bounds of the double layer.
TEST(Bf16Linear, EveryPassRoundsItsOperandsAndStaysWithinTheBounds) {
  if (!avx512::available()) GTEST_SKIP() << "no AVX-512 kernels here (this build or this CPU)";
  for (const bf16::Impl impl : dot_impls()) {
    SCOPED_TRACE(bf16::impl_name(impl));
    ImplScope scope(impl);
    const int B = 14, I = 1003, O = 50;
    NumpyRandomState rng(9);
    const std::vector<float> x = randn(static_cast<size_t>(B) * I, rng), W = randn(static_cast<size_t>(O) * I, rng),
                             dy = randn(static_cast<size_t>(B) * O, rng);
    const std::vector<float> bias(O, 0.f);
    LinearShape s{B, I, O, true};
    std::vector<float> y(static_cast<size_t>(B) * O), dx(x.size()), dW(W.size(), 0.f), db(O, 0.f);
    linear_forward(y.data(), x.data(), W.data(), bias.data(), s);
    linear_backward(dx.data(), dW.data(), db.data(), dy.data(), x.data(), W.data(), s);
    // y = x·Wᵀ; dx = dY·W; dW = dYᵀ·x.
    const auto y_r = reference(rounded(x), rounded(W), B, O, I, false, true), y_u = reference(x, W, B, O, I, false, true);
    const auto dx_r = reference(rounded(dy), rounded(W), B, I, O, false, false),
               dx_u = reference(dy, W, B, I, O, false, false);
    const auto dw_r = reference(rounded(dy), rounded(x), O, I, B, true, false),
               dw_u = reference(dy, x, O, I, B, true, false);
    EXPECT_LT(err_over_rms(y, y_r), 1e-5) << "forward";
    EXPECT_LT(err_over_rms(dx, dx_r), 1e-5) << "input gradient";
    EXPECT_LT(err_over_rms(dW, dw_r), 1e-5) << "weight gradient";
    EXPECT_GT(err_over_rms(y, y_u), 1e-4) << "forward: not rounded";
    EXPECT_GT(err_over_rms(dx, dx_u), 1e-4) << "input gradient: not rounded";
    EXPECT_GT(err_over_rms(dW, dw_u), 1e-4) << "weight gradient: not rounded";
    EXPECT_LE(err_over_rms(y, y_u), accuracy::kBf16ForwardBound) << "forward bound";
    EXPECT_GE(cosine(dx, dx_u), 0.999) << "input gradient bound";
    EXPECT_GE(cosine(dW, dw_u), 0.999) << "weight gradient bound";
    // the fp32 layer is unchanged by the flag's existence: the same call without it is the fp32 GEMM
    s.bf16 = false;
    std::vector<float> y32(y.size());
    linear_forward(y32.data(), x.data(), W.data(), bias.data(), s);
    EXPECT_LT(err_over_rms(y32, y_u), 1e-5) << "fp32 forward";
  }
}

}  // namespace
}  // namespace rcac::nn
