// data_parallel_test.cpp — the data-parallel learner over real MPI ranks (ctest runs it under
// `mpirun --oversubscribe -np 2`): two ranks each given half of every batch end, after 10 updates, with the
// parameters of one learner given the whole batches (relative L2 difference ≤ 1e-5 per network and per α), in all
// three modes; after 200 updates every rank holds the same state, bit for bit; a batch that
// does not split over the ranks is refused naming both numbers. ctest runs the state check over 3 ranks too (the
// general reduce-scatter + all-gather path; 2 ranks use an all-reduce). Its own main: MPI starts before the tests.
#include <gtest/gtest.h>
#include <mpi.h>

#include <cmath>
#include <cstring>
#include <string>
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

TEST(DataParallel, TwoRanksOnHalfBatchesStepAsOneLearnerOnTheWholeBatches) {
  ASSERT_EQ(world_size(), 2) << "run under mpirun -np 2";
  nn::set_threads(1);
  const int rank = world_rank();
  for (const char* mode : {"rcac", "sac_ae", "state"}) {
    const TrainConfig c = tiny(mode);
    const int obs_dim = c.pixels() ? 0 : kObsDim;
    MpiReducer reducer(MPI_COMM_WORLD);
    RcacLearner dp(c, obs_dim, kA, {rank, 2, &reducer});
    ASSERT_EQ(dp.local_batch(), 4);
    for (int k = 0; k < 10; ++k) dp.update(rows_of(c, k, 4 * rank, 4));
    EXPECT_EQ(compare_across_ranks(MPI_COMM_WORLD, dp.state_hash(), "the learner state"), "") << mode;
    if (rank != 0) continue;
    RcacLearner one(c, obs_dim, kA);
    for (int k = 0; k < 10; ++k) one.update(rows_of(c, k, 0, 8));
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
    for (int k = 0; k < 10; ++k) alone.update(rows_of(c, k, 0, 4));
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
