// diagnostics_test.cpp — the diagnostics' pieces on real segments and networks: the coverage of a replay whose
// slots were written by hand (positions and sources) counted as by hand, a wrapped ring counting only what it
// holds, r_cure by who led to o on a hand-built batch and on a replay where π_cure's states are noise, the reset
// class, the probe objective changing nothing an update reads, and the log line leaving out π_cure's coverage where
// π_cure took nothing.
#include "learner/diagnostics.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <functional>
#include <map>
#include <string>
#include <vector>

#include "common/numpy_random.h"
#include "tests/learner/tiny_learner.h"

namespace rcac::learner {
namespace {

// A fresh replay of 8×8 frames that keeps cartpole's 2 positions (positions 0: none), removed with the test.
struct TestReplay {
  explicit TestReplay(const std::string& name, uint64_t capacity, uint32_t positions = 2)
      : id(name + "-" + std::to_string(::getpid())), replay(make(id, capacity, positions)) {}
  ~TestReplay() { ipc::Segment::remove(id, ipc::SegmentKind::kReplay); }
  static ipc::Replay make(const std::string& id, uint64_t capacity, uint32_t positions) {
    ipc::ReplayConfig rc;
    rc.run_id = id;
    rc.capacity = capacity;
    rc.height = rc.width = 8;
    rc.frame_stack = 3;
    rc.action_dim = 1;
    rc.positions = positions;
    ipc::Segment::remove(id, ipc::SegmentKind::kReplay);
    return ipc::Replay::create(rc);
  }
  std::string id;
  ipc::Replay replay;
};

TEST(Diagnostics, ReplayCoverageCountsTheSlotsPositionsBySource) {
  TestReplay t("diag-cov", 100);
  ipc::Replay& replay = t.replay;
  ipc::LaneWriter w(replay, 0);
  std::vector<uint8_t> frame(3 * 8 * 8, 7);
  const float a = 0.5f;
  // cartpole (cart, pole): cells 210 (0, 0), 0 (−1.8, −π), 390 (1.75, 0.1).
  const float reset[2] = {0.0f, 0.0f}, left[2] = {-1.8f, -3.14f}, right[2] = {1.75f, 0.1f};
  w.append(frame.data(), nullptr, 0, true, reset);                                // first: random
  w.append(frame.data(), &a, 1, false, left, ActionSource::kCurious);
  w.append(frame.data(), &a, 1, false, right, ActionSource::kTask);
  w.append(frame.data(), &a, 1, false, reset, ActionSource::kTask);
  w.append(frame.data(), &a, 1, false, right, ActionSource::kCurious);
  const CoverageGrid g = replay_coverage(replay, coverage_spec("cartpole_swingup"));
  EXPECT_EQ(g.states(), 5u);
  EXPECT_EQ(g.visited_all(), 3);
  EXPECT_EQ(g.visited_task(), 2);     // 390, 210
  EXPECT_EQ(g.visited_curious(), 2);  // 0, 390

  // The sampler hands each transition's source on with it.
  ipc::ReplaySampler sampler(replay, 5);
  ipc::SampleBatch b;
  ASSERT_TRUE(sampler.sample(b, 16));
  for (int i = 0; i < b.size; ++i) {
    EXPECT_EQ(b.source[i], b.index[i] == 3 ? ActionSource::kTask : ActionSource::kCurious) << b.index[i];
    EXPECT_EQ(b.obs_source[i], ActionSource::kTask) << b.index[i];  // o's newest slot (2 or 3) was π_task's
  }
}

TEST(Diagnostics, AWrappedRingCountsOnlyTheTransitionsItHolds) {
  TestReplay t("diag-wrap", 10);
  ipc::Replay& replay = t.replay;
  ipc::LaneWriter w(replay, 0);
  std::vector<uint8_t> frame(3 * 8 * 8, 1);
  const float a = 0.1f;
  for (int i = 0; i < 25; ++i) {  // cart position −1.71 + 0.18·i: one new cart bin per slot (bins 0..19, then clamped)
    const float q[2] = {-1.71f + 0.18f * static_cast<float>(i), 0.0f};
    w.append(frame.data(), &a, 0, i == 0, q, ActionSource::kTask);
  }
  const CoverageGrid g = replay_coverage(replay, coverage_spec("cartpole_swingup"));
  EXPECT_EQ(g.states(), 10u);       // slots 15..24
  EXPECT_EQ(g.visited_all(), 5);    // cart bins 15..19 (20..24 clamped into 19)
  EXPECT_EQ(g.visited_task(), 5);
}

TEST(Diagnostics, AReplayWithoutPositionsIsRefusedNamingBoth) {
  TestReplay t("diag-none", 100, 0);
  EXPECT_THROW(replay_coverage(t.replay, coverage_spec("cartpole_swingup")), std::invalid_argument);
}

TrainConfig tiny_scaled(const std::string& mode) {
  TrainConfig c = test_shapes::tiny(mode);
  c.cure_reward_scale = 2.0;
  return c;
}

ipc::SampleBatch pixel_batch(const TrainConfig& c, uint32_t seed) {
  ipc::SampleBatch b = test_shapes::batch_for(c, 0, 1, seed);
  b.source = {ActionSource::kCurious, ActionSource::kTask, ActionSource::kRandom, ActionSource::kTask};  // not read
  b.obs_source = {ActionSource::kTask, ActionSource::kCurious, ActionSource::kTask, ActionSource::kReset};
  return b;
}

TEST(Diagnostics, RcureBySourceSplitsTheBatchsObjectiveByWhoLedToO) {
  for (const char* mode : {"rcac", "sac_ae"}) {
    const TrainConfig c = tiny_scaled(mode);
    RcacLearner L(c, 0, 1);
    L.update(pixel_batch(c, 1));
    const auto J = L.last_rae_objective();
    const RcureBySource& r = L.last_rcure_by_source();
    EXPECT_EQ(r.count(ActionSource::kRandom), 0);
    EXPECT_EQ(r.count(ActionSource::kTask), 2);
    EXPECT_EQ(r.count(ActionSource::kCurious), 1);
    EXPECT_EQ(r.count(ActionSource::kReset), 1);
    EXPECT_NEAR(r.mean(ActionSource::kTask), 2.0 * (J[0] + J[2]) / 2, 1e-6) << mode;
    EXPECT_NEAR(r.mean(ActionSource::kCurious), 2.0 * J[1], 1e-6) << mode;
    EXPECT_NEAR(r.mean(ActionSource::kReset), 2.0 * J[3], 1e-6) << mode;
    EXPECT_GT(J[1], 0.0f);
  }
}

// r_cure by source over 8 updates of a sac_ae learner at `frame_stack` on a replay of two episodes of `steps` steps
// whose frames are noise (badly reconstructed: J ≈ 1/12 more) where π_cure's action produced them and flat grey
// where π_task's did, the policy of each step a fair coin (`seed`).
// each: called after every update with the learner and its batch.
RcureWindow rcure_on_a_noisy_cure_replay(int frame_stack, int steps, uint64_t seed,
                                         const std::function<void(const RcacLearner&, const ipc::SampleBatch&)>& each = {}) {
  TrainConfig c = test_shapes::tiny("sac_ae");
  c.frame_stack = frame_stack;
  c.batch_size = 32;
  const std::string id = "diag-noise-" + std::to_string(frame_stack) + "-" + std::to_string(::getpid());
  ipc::ReplayConfig rc;
  rc.run_id = id, rc.capacity = static_cast<uint64_t>(2 * steps + 100), rc.height = rc.width = 16;
  rc.frame_stack = static_cast<uint32_t>(frame_stack), rc.action_dim = 1;
  ipc::Segment::remove(id, ipc::SegmentKind::kReplay);
  ipc::Replay replay = ipc::Replay::create(rc);
  ipc::LaneWriter w(replay, 0);
  NumpyRandomState rng(seed);
  std::vector<uint8_t> grey(3 * 16 * 16, 128), noise(grey.size());
  const float a = 0.25f;
  for (int episode = 0; episode < 2; ++episode) {
    w.append(grey.data(), nullptr, 0, true);
    for (int t = 0; t < steps; ++t) {
      const bool cure = rng.random_sample() < 0.5;
      for (auto& v : noise) v = static_cast<uint8_t>(rng.random_sample() * 256);
      w.append(cure ? noise.data() : grey.data(), &a, 0, false, nullptr,
               cure ? ActionSource::kCurious : ActionSource::kTask);
    }
  }
  ipc::ReplaySampler sampler(replay, seed + 1);
  RcacLearner L(c, 0, 1);
  RcureWindow window;
  ipc::SampleBatch b;
  for (int u = 0; u < 8; ++u) {
    EXPECT_TRUE(sampler.sample(b, 32));
    L.update(b);
    window.add(L, b);
    if (each) each(L, b);
  }
  ipc::Segment::remove(id, ipc::SegmentKind::kReplay);
  return window;
}

// Booked under who led to o, r_cure of π_cure's states is far above π_task's; booked under the action taken at o (a
// fresh coin, independent of o) the two would be equal.
TEST(Diagnostics, RcureBySourceShowsThatTheStatesPiCureLedToAreReconstructedWorse) {
  const RcureWindow w = rcure_on_a_noisy_cure_replay(1, 150, 11);
  const RcureBySource& window = w.totals();
  const double cure = window.mean(ActionSource::kCurious), task = window.mean(ActionSource::kTask);
  ASSERT_GT(window.count(ActionSource::kCurious), 60);
  ASSERT_GT(window.count(ActionSource::kTask), 60);
  EXPECT_GT(cure - task, 0.5 / 12) << "π_cure " << cure << ", π_task " << task;
}

// The same at frame_stack 3. o's newest frame is the one the action that led to o produced, but its two older
// frames came from earlier coins, so J over the whole stack separates the classes by only about a third of the
// noise's error (≈ 0.028); J over the newest frame alone (rcure_new_*) separates them by the whole of it (≈ 0.083).
// Booking the whole stack's J into the newest-frame split fails the first expectation.
TEST(Diagnostics, TheNewestFrameSplitSeesWhatTheActionThatLedToOProduced) {
  const RcureWindow w = rcure_on_a_noisy_cure_replay(3, 250, 12);
  const RcureBySource& window = w.totals();
  using S = ActionSource;
  ASSERT_GT(window.count(S::kCurious), 80);
  ASSERT_GT(window.count(S::kTask), 80);
  for (int k = 0; k < kActionSources; ++k) EXPECT_EQ(window.n_new[k], window.n[k]);
  const double gap_new = window.mean_newest(S::kCurious) - window.mean_newest(S::kTask);
  const double gap_stack = window.mean(S::kCurious) - window.mean(S::kTask);
  EXPECT_GT(gap_new, 0.75 / 12) << "newest frame: π_cure " << window.mean_newest(S::kCurious) << ", π_task "
                                << window.mean_newest(S::kTask);
  EXPECT_LT(gap_stack, 0.5 / 12) << "whole stack: π_cure " << window.mean(S::kCurious) << ", π_task "
                                 << window.mean(S::kTask);
  EXPECT_GT(gap_stack, 0.1 / 12);
}

// The distinct states behind each mean and its standard error with the states as clusters, recomputed from every
// batch's rows: a state drawn twice is one state; SE = sqrt(k/(k−1) Σ (S_i − n_i m)²) / N. The bytes a checkpoint
// keeps give back the same numbers.
TEST(Diagnostics, RcureBySourceCountsDistinctStatesAndTheirStandardError) {
  struct Acc { double sum = 0, sum_new = 0; int n = 0; int source = 0; };
  std::map<std::pair<uint32_t, uint64_t>, Acc> by_state;
  int samples = 0;
  const RcureWindow w = rcure_on_a_noisy_cure_replay(3, 250, 13, [&](const RcacLearner& L, const ipc::SampleBatch& b) {
    for (int i = 0; i < b.size; ++i) {
      Acc& a = by_state[{b.lane[i], b.index[i] - 1}];
      a.sum += L.config().cure_reward_scale * L.last_rae_objective()[i];
      a.sum_new += L.config().cure_reward_scale * L.last_rae_objective_newest()[i];
      ++a.n, ++samples;
      a.source = static_cast<int>(b.obs_source[i]);
    }
  });
  ASSERT_EQ(samples, 8 * 32);
  ASSERT_LT(by_state.size(), 8u * 32u);  // some states were drawn twice: distinct < samples
  for (ActionSource src : {ActionSource::kTask, ActionSource::kCurious}) {
    const int want = static_cast<int>(src);
    double S = 0, Sn = 0;
    int N = 0, k = 0;
    for (const auto& [key, a] : by_state)
      if (a.source == want) S += a.sum, Sn += a.sum_new, N += a.n, ++k;
    double q = 0, qn = 0;
    for (const auto& [key, a] : by_state)
      if (a.source == want) q += std::pow(a.sum - a.n * S / N, 2), qn += std::pow(a.sum_new - a.n * Sn / N, 2);
    const RcureWindow::Source got = w.of(src);
    EXPECT_EQ(got.states, k);
    EXPECT_EQ(w.totals().count(src), N);
    ASSERT_GT(k, 20);
    EXPECT_NEAR(got.se, std::sqrt(k / (k - 1.0) * q) / N, 1e-12);
    EXPECT_NEAR(got.se_new, std::sqrt(k / (k - 1.0) * qn) / N, 1e-12);
    EXPECT_GT(got.se, 0);
  }
  RcureWindow back;
  back.load(w.save());
  EXPECT_EQ(back.save(), w.save());
  EXPECT_EQ(back.of(ActionSource::kCurious).se, w.of(ActionSource::kCurious).se);
  EXPECT_THROW(back.load(w.save().substr(1, 40)), std::runtime_error);
}

// At frame_stack 1 the newest frame is the whole stack: both splits are the same numbers.
TEST(Diagnostics, AtFrameStackOneTheNewestFrameSplitIsTheWholeStacks) {
  TrainConfig c = tiny_scaled("rcac");
  c.frame_stack = 1;
  RcacLearner L(c, 0, 1);
  L.update(pixel_batch(c, 3));
  const auto J = L.last_rae_objective(), Jn = L.last_rae_objective_newest();
  ASSERT_EQ(J.size(), Jn.size());
  for (size_t i = 0; i < J.size(); ++i) EXPECT_EQ(J[i], Jn[i]);
  const RcureBySource& r = L.last_rcure_by_source();
  for (int k = 0; k < kActionSources; ++k) {
    EXPECT_EQ(r.sum_new[k], r.sum[k]);
    EXPECT_EQ(r.n_new[k], r.n[k]);
  }
}

// An episode of one step: its only transition's o is the reset state, booked as kReset (not as the random warm-up,
// whose source value a reset slot's flags share).
TEST(Diagnostics, AnEpisodesFirstStateIsItsOwnClass) {
  TestReplay t("diag-reset", 100);
  ipc::LaneWriter w(t.replay, 0);
  std::vector<uint8_t> frame(3 * 8 * 8, 9);
  const float a = 0.5f, q[2] = {0, 0};
  for (int e = 0; e < 6; ++e) {
    w.append(frame.data(), nullptr, 0, true, q);
    w.append(frame.data(), &a, 1, false, q, ActionSource::kCurious);
  }
  ipc::ReplaySampler sampler(t.replay, 5);
  ipc::SampleBatch b;
  ASSERT_TRUE(sampler.sample(b, 16));
  for (int i = 0; i < b.size; ++i) {
    EXPECT_EQ(b.step[i], 1);
    EXPECT_EQ(b.obs_source[i], ActionSource::kReset);
    EXPECT_EQ(b.source[i], ActionSource::kCurious);
  }
}

constexpr double kDitherTolerance = 0.01;  // two dither draws of 4 × 2 304 pixels: their means differ by well under 1 %

TEST(Diagnostics, TheProbeObjectiveIsTheBatchObjectiveAndChangesNothingAnUpdateReads) {
  const TrainConfig c = tiny_scaled("rcac");
  RcacLearner A(c, 0, 1), B(c, 0, 1);
  const auto b1 = pixel_batch(c, 1), b2 = pixel_batch(c, 2);
  A.update(b1), B.update(b1);
  // 6 observations: a full chunk of 4 and a padded one of 2.
  std::vector<uint8_t> probe(b2.obs);
  probe.insert(probe.end(), b1.obs.begin(), b1.obs.begin() + static_cast<long>(b1.obs.size() / 2));
  const double p1 = B.probe_objective(probe.data(), 6), p2 = B.probe_objective(probe.data(), 6);
  EXPECT_EQ(p1, p2);
  EXPECT_GT(p1, 0.0);
  const double single = B.probe_objective(probe.data() + 4 * (probe.size() / 6), 1);
  EXPECT_GT(single, 0.0);
  // On the batch's own observations the probe objective is the batch objective under the same networks: the mean J
  // the next update books (its RAE step comes first), up to the dither draw (the probe's is fixed, the update's
  // follows the update count). On other observations it is not.
  const double own = B.probe_objective(b2.obs.data(), 4), other = B.probe_objective(b1.obs.data(), 4);
  // The next update is bit-identical with and without the probes in between.
  const UpdateStats sa = A.update(b2), sb = B.update(b2);
  double batch = 0;
  for (float j : B.last_rae_objective()) batch += j / 4;
  EXPECT_EQ(batch, sb.rae_loss);
  EXPECT_NEAR(own, batch, kDitherTolerance * batch) << "probe " << own << ", batch " << batch << ", other " << other;
  EXPECT_GT(std::abs(other - batch), 4 * std::abs(own - batch)) << "probe " << own << ", batch " << batch;
  EXPECT_EQ(sa.rae_loss, sb.rae_loss);
  EXPECT_EQ(sa.critic_loss, sb.critic_loss);
  const auto pa = A.encoder()->arena.params(), pb = B.encoder()->arena.params();
  ASSERT_EQ(pa.size(), pb.size());
  EXPECT_EQ(std::memcmp(pa.data(), pb.data(), pa.size() * 4), 0);
}

// A run resumed by a newer rcac keeps one diagnostics.csv: a file whose columns are a prefix of today's is
// rewritten under today's header, its rows padded with nan for what they did not measure (a torn last line dropped);
// a file of other columns is kept aside as .v1.csv and a new file started.
TEST(Diagnostics, AnOlderFilesRowsAreKeptUnderTodaysColumns) {
  const std::string dir = ::testing::TempDir() + "/diag_upgrade_" + std::to_string(::getpid());
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  const std::string now = DiagnosticsCsv::header();
  const std::string older = now.substr(0, now.find(",excl_task_matched"));
  const size_t added = static_cast<size_t>(std::count(now.begin(), now.end(), ',') -
                                           std::count(older.begin(), older.end(), ','));
  ASSERT_EQ(added, 17u);
  std::string row0 = "0", row1 = "5000";
  for (size_t k = 1; k < static_cast<size_t>(std::count(older.begin(), older.end(), ',')) + 1; ++k)
    row0 += ",0.5", row1 += ",0.25";
  {
    std::ofstream f(dir + "/diagnostics.csv");
    f << older << "\n" << row0 << "\n" << row1 << "\n" << "10000,0.1,0.2\n";  // the last line torn
  }
  {
    DiagnosticsCsv csv(dir + "/diagnostics.csv");
    DiagnosticsRow r;
    r.env_steps = 10000;
    csv.add(r);
  }
  std::ifstream in(dir + "/diagnostics.csv");
  std::vector<std::string> lines;
  for (std::string l; std::getline(in, l);) lines.push_back(l);
  ASSERT_EQ(lines.size(), 4u);
  EXPECT_EQ(lines[0], now);
  std::string pad;
  for (size_t k = 0; k < added; ++k) pad += ",nan";
  EXPECT_EQ(lines[1], row0 + pad);
  EXPECT_EQ(lines[2], row1 + pad);
  EXPECT_EQ(lines[3].substr(0, 6), "10000,");
  EXPECT_EQ(std::count(lines[3].begin(), lines[3].end(), ','), std::count(now.begin(), now.end(), ','));
  EXPECT_FALSE(std::filesystem::exists(dir + "/diagnostics.v1.csv"));
  // Columns that are not a prefix of today's (another layout): set aside, a new file.
  {
    std::ofstream f(dir + "/diagnostics.csv");
    f << "env_steps,something_else\n1,2\n";
  }
  { DiagnosticsCsv csv(dir + "/diagnostics.csv"); }
  EXPECT_TRUE(std::filesystem::exists(dir + "/diagnostics.v1.csv"));
  std::ifstream again(dir + "/diagnostics.csv");
  std::string head;
  std::getline(again, head);
  EXPECT_EQ(head, now);
  std::filesystem::remove_all(dir);
}

TEST(Diagnostics, TheLogLineDashesPiCuresCoverageWherePiCureTookNothing) {
  DiagnosticsRow r;  // sac_ae's rows: π_cure's columns are 0 because there is no π_cure
  r.env_steps = 2500, r.coverage_all = 0.5, r.coverage_task = 0.25;
  EXPECT_FALSE(curious_acted(r));
  EXPECT_NE(describe(r).find("(task 0.250, cure —)"), std::string::npos) << describe(r);
  r.coverage_cure = 0.125, r.states_cure = 40;  // rcac: π_cure's transitions are in the replay
  r.coverage_cure_only = 0.05, r.coverage_task_only = 0.075;
  EXPECT_TRUE(curious_acted(r));
  EXPECT_NE(describe(r).find("cure 0.125, only π_cure 0.050, only π_task 0.075)"), std::string::npos) << describe(r);
  r.coverage_cure = 0, r.states_cure = 0, r.coverage_cure_only = 0;
  r.rcure.n[static_cast<int>(ActionSource::kCurious)] = 3;  // sampled, none in the replay now
  EXPECT_TRUE(curious_acted(r));
  EXPECT_NE(describe(r).find("cure 0.000,"), std::string::npos) << describe(r);
}

}  // namespace
}  // namespace rcac::learner
