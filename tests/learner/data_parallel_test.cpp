// data_parallel_test.cpp — the data-parallel learner over real MPI ranks (ctest runs it under
// `mpirun --oversubscribe -np 2`, and all but the batch refusal under -np 3): the reducer's means block by block
// (and its poison); every gradient block the ranks average equal to one learner's on the whole batch, before Adam
// (a summing reduce caught); N ranks each given their share of every batch end, after 10 updates, with the
// parameters of one learner given the whole batches (relative L2 difference ≤ 1e-5 per network and per α), in all
// three modes; after 200 updates every rank holds the same state, bit for bit; a batch that does not split over
// the ranks is refused naming both numbers. 3 ranks take the general reduce-scatter + all-gather path, 2 an
// all-reduce. Its own main: MPI starts before the tests.
#include <gtest/gtest.h>
#include <mpi.h>

#include <cmath>
#include <cstring>
#include <string>
#include <tuple>
#include <vector>

#include "common/nn/parallel.h"
#include "common/numpy_random.h"
#include "learner/mpi_reducer.h"
#include "learner/rcac_update.h"
#include "tests/learner/tiny_learner.h"

namespace rcac::learner {
namespace {

int world_rank() {
  int r = 0;
  MPI_Comm_rank(MPI_COMM_WORLD, &r);
  return r;
}
int world_size() {
  int n = 1;
  MPI_Comm_size(MPI_COMM_WORLD, &n);
  return n;
}

TrainConfig tiny(const std::string& mode) {
  TrainConfig c = test_shapes::tiny(mode);
  c.seed = 5;
  // 24 → 11 → 9 → 7 → 5. Not the 16-pixel, 4-filter net of the other learner tests: there a whole decoder channel is
  // dead with inputs of exactly 0, and the ranks' rounding makes it 1e-9 on one side only — a ReLU then passes a
  // gradient there, and Adam (scale-free) turns it into a full lr step. Real nets have no exactly-zero channel.
  c.image_size = 24;
  c.num_filters = 8;
  c.feature_dim = 8;
  c.batch_size = 8;
  return c;
}

constexpr int kObsDim = 5, kA = 2;

// Global batch k: the same bytes on every rank; rows [first, first + rows) of it.
ipc::SampleBatch rows_of(const TrainConfig& c, int k, int first, int rows) {
  NumpyRandomState r(1000 + static_cast<uint32_t>(k));
  const int B = static_cast<int>(c.batch_size);
  const size_t row = c.pixels() ? 3ull * c.frame_stack * c.image_size * c.image_size : 4ull * kObsDim;
  std::vector<uint8_t> obs(row * B), next(row * B);
  std::vector<float> action(static_cast<size_t>(B) * kA), reward(B);
  if (c.pixels()) {
    for (auto& v : obs) v = static_cast<uint8_t>(r.random_sample() * 256);
    for (auto& v : next) v = static_cast<uint8_t>(r.random_sample() * 256);
  } else {
    for (size_t i = 0; i < obs.size() / 4; ++i) {
      const float f = static_cast<float>(r.randn()), g = static_cast<float>(r.randn());
      std::memcpy(obs.data() + 4 * i, &f, 4), std::memcpy(next.data() + 4 * i, &g, 4);
    }
  }
  for (auto& v : action) v = static_cast<float>(r.uniform(-1, 1));
  for (auto& v : reward) v = static_cast<float>(r.random_sample());
  ipc::SampleBatch b;
  b.size = rows;
  b.obs.assign(obs.begin() + static_cast<long>(row * first), obs.begin() + static_cast<long>(row * (first + rows)));
  b.next_obs.assign(next.begin() + static_cast<long>(row * first), next.begin() + static_cast<long>(row * (first + rows)));
  b.action.assign(action.begin() + first * kA, action.begin() + (first + rows) * kA);
  b.reward.assign(reward.begin() + first, reward.begin() + first + rows);
  return b;
}

double relative_difference(std::span<const float> x, std::span<const float> y) {
  double d = 0, m = 0;
  for (size_t i = 0; i < y.size(); ++i) {
    d += (static_cast<double>(x[i]) - y[i]) * (static_cast<double>(x[i]) - y[i]);
    m += static_cast<double>(y[i]) * y[i];
  }
  return m > 0 ? std::sqrt(d / m) : std::sqrt(d);
}

// Every parameter tensor group of a learner, by name: the networks' arenas and the log α's.
std::vector<std::pair<std::string, std::span<const float>>> parameters(const RcacLearner& L) {
  std::vector<std::pair<std::string, std::span<const float>>> out;
  auto agent = [&](const std::string& p, const SacAgent& a) {
    out.emplace_back(p + ".q", a.q.arena.params());
    out.emplace_back(p + ".q_target", a.q_target.arena.params());
    out.emplace_back(p + ".pi", a.pi.arena.params());
    out.emplace_back(p + ".log_alpha", std::span<const float>(a.log_alpha.value, 1));
  };
  agent("task", L.task());
  if (L.cure()) agent("cure", *L.cure());
  if (L.encoder()) {
    out.emplace_back("encoder", L.encoder()->arena.params());
    out.emplace_back("encoder_target", L.target_encoder()->arena.params());
    out.emplace_back("decoder", L.decoder()->arena.params());
  }
  return out;
}

// Records every gradient block a learner hands to its reducer, after the reduction: the means the optimiser steps
// on. Delegates to `inner` (null: one rank, the blocks as they are); `scale` ≠ 1 turns it into a wrong reducer
// (a sum over 2 ranks is the mean × 2) to show that the comparison below sees one.
struct RecordingReducer final : GradientReducer {
  GradientReducer* inner = nullptr;
  float scale = 1.0f;
  std::vector<std::vector<float>> seen;
  void average(std::initializer_list<std::span<float>> grads) override {
    if (inner) inner->average(grads);
    for (const auto& g : grads) {
      for (float& v : g) v *= scale;
      seen.emplace_back(g.begin(), g.end());
    }
  }
  int rank() const override { return inner ? inner->rank() : 0; }
  int ranks() const override { return inner ? inner->ranks() : 1; }
};

// The largest relative L2 difference between two runs' recorded gradient blocks (they must pair up one to one).
double worst_block_difference(const RecordingReducer& a, const RecordingReducer& b) {
  EXPECT_EQ(a.seen.size(), b.seen.size());
  double worst = 0;
  for (size_t i = 0; i < std::min(a.seen.size(), b.seen.size()); ++i) {
    EXPECT_EQ(a.seen[i].size(), b.seen[i].size()) << "block " << i;
    if (a.seen[i].size() == b.seen[i].size()) worst = std::max(worst, relative_difference(a.seen[i], b.seen[i]));
  }
  return worst;
}

// The reducer itself: every element of every block (an empty one among them) becomes the mean of the ranks'
// values, the same bits on every rank, on the 2-rank path (every block reduced in place) and the packed one (3
// ranks); a poisoned rank makes the next mean non-finite on every rank, in the first non-empty block of the call.
TEST(DataParallel, TheReducerReplacesEveryBlockByItsMeanOverTheRanks) {
  const int rank = world_rank(), n = world_size();
  MpiReducer reducer(MPI_COMM_WORLD);
  std::vector<float> a(37), b(5), one(1000);
  for (size_t i = 0; i < a.size(); ++i) a[i] = static_cast<float>(rank * 100 + i);
  for (size_t i = 0; i < b.size(); ++i) b[i] = static_cast<float>(-rank) * 0.25f;
  for (size_t i = 0; i < one.size(); ++i) one[i] = static_cast<float>(rank + 1) * 0.5f;
  reducer.average({a, std::span<float>(), b});
  reducer.average({one});
  const double mean_rank = (n - 1) / 2.0;  // the mean of 0 .. n−1
  for (size_t i = 0; i < a.size(); ++i) EXPECT_FLOAT_EQ(a[i], static_cast<float>(100 * mean_rank + i)) << i;
  for (float v : b) EXPECT_FLOAT_EQ(v, static_cast<float>(-0.25 * mean_rank));
  for (float v : one) EXPECT_FLOAT_EQ(v, static_cast<float>(0.5 * (mean_rank + 1)));
  EXPECT_EQ(reducer.calls(), 2u);
  if (rank == n - 1) reducer.poison("a test's value");
  std::vector<float> c(8, 1.0f), d(3, 1.0f);
  reducer.average({std::span<float>(), c, d});
  EXPECT_TRUE(std::isnan(c[0])) << "rank " << rank;
  EXPECT_EQ(d[0], 1.0f) << "rank " << rank;
  EXPECT_EQ(reducer.first_local_failure(), rank == n - 1 ? "a test's value" : "");
}

// What the optimiser steps on: on each of the first updates, every gradient block the ranks average is the one
// learner's gradient on the whole batch (before Adam, which is scale-free — a summing reduce would leave the
// parameters almost where the mean puts them, so only the gradients can show it). A reducer that sums is caught.
TEST(DataParallel, TheReducedGradientsAreTheWholeBatchsGradients) {
  nn::set_threads(1);
  const int rank = world_rank(), n = world_size();
  for (const char* mode : {"rcac", "state"}) {
    TrainConfig c = tiny(mode);
    c.batch_size = 4 * n;
    const int obs_dim = c.pixels() ? 0 : kObsDim;
    for (const float scale : {1.0f, static_cast<float>(n)}) {
      MpiReducer mpi(MPI_COMM_WORLD);
      RecordingReducer dp_rec;
      dp_rec.inner = &mpi, dp_rec.scale = scale;
      RcacLearner dp(c, obs_dim, kA, {rank, n, &dp_rec});
      for (int k = 0; k < 3; ++k) dp.update(rows_of(c, k, 4 * rank, 4));
      if (rank != 0) continue;
      RecordingReducer one_rec;
      RcacLearner one(c, obs_dim, kA, {0, 1, &one_rec});
      for (int k = 0; k < 3; ++k) one.update(rows_of(c, k, 0, 4 * n));
      const double worst = worst_block_difference(dp_rec, one_rec);
      if (scale == 1.0f)
        EXPECT_LE(worst, 1e-5) << mode;
      else
        EXPECT_GT(worst, 0.5) << mode << ": a summing reduce was not seen";
    }
  }
}

TEST(DataParallel, RanksOnTheirShareOfEveryBatchStepAsOneLearnerOnTheWholeBatches) {
  nn::set_threads(1);
  const int rank = world_rank(), n = world_size();
  for (const char* mode : {"rcac", "sac_ae", "state"}) {
    TrainConfig c = tiny(mode);
    c.batch_size = 4 * n;  // 2 ranks: 8, as before; 3 ranks: 12 against one learner on all 12
    const int obs_dim = c.pixels() ? 0 : kObsDim;
    MpiReducer reducer(MPI_COMM_WORLD);
    RcacLearner dp(c, obs_dim, kA, {rank, n, &reducer});
    ASSERT_EQ(dp.local_batch(), 4);
    for (int k = 0; k < 10; ++k) dp.update(rows_of(c, k, 4 * rank, 4));
    EXPECT_EQ(compare_across_ranks(MPI_COMM_WORLD, dp.state_hash(), "the learner state"), "") << mode;
    if (rank != 0) continue;
    RcacLearner one(c, obs_dim, kA);
    for (int k = 0; k < 10; ++k) one.update(rows_of(c, k, 0, 4 * n));
    const auto pa = parameters(dp), pb = parameters(one);
    ASSERT_EQ(pa.size(), pb.size());
    for (size_t i = 0; i < pa.size(); ++i) {
      ASSERT_EQ(pa[i].second.size(), pb[i].second.size()) << pa[i].first;
      EXPECT_LE(relative_difference(pa[i].second, pb[i].second), 1e-5) << mode << " " << pa[i].first;
    }
    // Not trivially equal: one rank's half of every batch alone steps elsewhere.
    TrainConfig hc = c;
    hc.batch_size = 4;
    RcacLearner alone(hc, obs_dim, kA);
    for (int k = 0; k < 10; ++k) alone.update(rows_of(c, k, 0, 4));  // rank 0's rows of the global batches
    EXPECT_GT(relative_difference(alone.task().q.arena.params(), one.task().q.arena.params()), 1e-3) << mode;
  }
}

TEST(DataParallel, AfterTwoHundredUpdatesEveryRankHoldsTheSameState) {
  nn::set_threads(1);
  const int rank = world_rank(), n = world_size();
  TrainConfig c = tiny("rcac");
  c.batch_size = 4 * n;  // also run over 3 ranks (the reduce-scatter + all-gather path)
  MpiReducer reducer(MPI_COMM_WORLD);
  RcacLearner dp(c, 0, kA, {rank, n, &reducer});
  for (int k = 0; k < 200; ++k) dp.update(rows_of(c, k % 17, dp.local_batch() * rank, dp.local_batch()));
  EXPECT_EQ(compare_across_ranks(MPI_COMM_WORLD, dp.state_hash(), "the learner state"), "");
  EXPECT_GT(reducer.calls(), 200u * 3);
  // And the check does see a difference (rank 1 reports another hash).
  EXPECT_NE(compare_across_ranks(MPI_COMM_WORLD, dp.state_hash() ^ (rank == 1), "the learner state").find("rank(s) 1"),
            std::string::npos);
}

// The collectives an update takes: one per optimiser step that reaches φ or a Q head (the RAE step's encoder and
// decoder; each critic's Q heads and the encoder they reach), one per actor step (π with α's slot). An rcac update
// without the actors (odd) takes 3, with them (even) 5; sac_ae 2 and 3; state 1 and 2.
TEST(DataParallel, AnUpdateTakesOneCollectivePerOptimiserStepOfTheEncoderOrAnActor) {
  nn::set_threads(1);
  const int rank = world_rank(), n = world_size();
  for (const auto& [mode, with_actors, without] : {std::tuple{"rcac", 5u, 3u}, std::tuple{"sac_ae", 3u, 2u},
                                                  std::tuple{"state", 2u, 1u}}) {
    TrainConfig c = tiny(mode);
    c.batch_size = 4 * n;
    const int obs_dim = c.pixels() ? 0 : kObsDim;
    MpiReducer reducer(MPI_COMM_WORLD);
    RcacLearner dp(c, obs_dim, kA, {rank, n, &reducer});
    for (int k = 0; k < 4; ++k) {
      const uint64_t before = reducer.calls();
      const UpdateStats s = dp.update(rows_of(c, k, 4 * rank, 4));
      EXPECT_EQ(reducer.calls() - before, s.actor_updated ? with_actors : without) << mode << " update " << k;
    }
  }
}

TEST(DataParallel, ABatchThatDoesNotSplitOverTheRanksIsRefused) {
  TrainConfig c = tiny("rcac");
  c.batch_size = 7;
  MpiReducer reducer(MPI_COMM_WORLD);
  try {
    RcacLearner L(c, 0, kA, {world_rank(), world_size(), &reducer});
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("batch_size 7 does not split over 2 ranks"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace rcac::learner

int main(int argc, char** argv) {
  rcac::learner::MpiSession mpi(&argc, &argv);
  ::testing::InitGoogleTest(&argc, argv);
  if (!mpi.active()) {
    std::fprintf(stderr, "data_parallel_test: run under mpirun -np 2\n");
    return 1;
  }
  return RUN_ALL_TESTS();
}
