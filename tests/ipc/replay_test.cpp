// replay_test.cpp — single-threaded semantics of the replay lanes: stacked observations rebuilt from slots equal
// the frame-stack wrapper's (real PixelEnv frames), episode boundaries repeat the first frame, wrap-around
// invalidates exactly the overwritten transitions, a full lane keeps sampling, a restarted writer resumes at an
// episode boundary, the sampler is uniform over lanes, and 80 000 transitions of 84×84×3 fit in 1.8 GB.
#include <gtest/gtest.h>

#include <map>

#include "actor/pixel_env.h"
#include "ipc/replay.h"
#include "tests/ipc/pattern.h"

namespace rcac::ipc {
namespace {

using testing::append_patterned;
using testing::transition_ok;

class ReplayTest : public ::testing::Test {
 protected:
  std::string run = testing::unique_run("replaytest");
  void TearDown() override { Segment::remove(run, SegmentKind::kReplay); }
  ReplayConfig config(uint32_t lanes, uint64_t capacity, uint32_t size = 8) {
    ReplayConfig c;
    c.run_id = run;
    c.lanes = lanes;
    c.capacity = capacity;
    c.height = c.width = size;
    c.action_dim = 2;
    return c;
  }
};

TEST_F(ReplayTest, StackedObservationsEqualTheFrameStackWrappers) {
  PixelEnvOptions o;
  o.action_repeat = 2;
  o.size = 24;
  o.quality = RenderQuality::kFast;
  PixelEnv env("reacher_easy", 2, o);
  ReplayConfig c = config(1, 200, 24);
  Replay replay = Replay::create(c);
  LaneWriter w(replay, 0);
  std::vector<std::vector<uint8_t>> stacks;  // the wrapper's stacked observation after each slot
  std::vector<float> rewards;
  NumpyRandomState rng(3);
  for (int episode = 0; episode < 2; ++episode) {
    env.reset();
    w.append(env.frame().data(), nullptr, 0.0f, true);
    stacks.emplace_back(env.stacked().begin(), env.stacked().end());
    rewards.push_back(0);
    for (int t = 0; t < 6; ++t) {
      const std::vector<double> a = {rng.uniform(-1, 1), rng.uniform(-1, 1)};
      const float af[2] = {static_cast<float>(a[0]), static_cast<float>(a[1])};
      const AgentStep s = env.step(a);
      w.append(env.frame().data(), af, static_cast<float>(s.reward), false);
      stacks.emplace_back(env.stacked().begin(), env.stacked().end());
      rewards.push_back(static_cast<float>(s.reward));
    }
  }
  ReplaySampler sampler(replay, 1);
  SampleBatch b;
  sampler.prepare(b, 1);
  int checked = 0;
  for (uint64_t k = 0; k < stacks.size(); ++k) {
    const bool first = k % 7 == 0;
    const bool ok = sampler.read(0, k, b, 0);
    if (first || k < c.frame_stack) {
      EXPECT_FALSE(ok && first) << "a first-of-episode slot is not a transition (k " << k << ")";
      continue;
    }
    ASSERT_TRUE(ok) << k;
    EXPECT_EQ(b.next_obs, stacks[k]) << "o' at slot " << k;
    EXPECT_EQ(b.obs, stacks[k - 1]) << "o at slot " << k;
    EXPECT_EQ(b.reward[0], rewards[k]);
    ++checked;
  }
  EXPECT_GE(checked, 9);
}

TEST_F(ReplayTest, EpisodeStartsRepeatTheFirstFrameAndAreNeverSampledAsTransitions) {
  Replay replay = Replay::create(config(1, 64));
  LaneWriter w(replay, 0);
  std::vector<uint8_t> buf;
  const size_t fb = replay.header().frame_bytes;
  for (int i = 0; i < 20; ++i) append_patterned(w, fb, i % 5 == 0, buf);  // episodes of 5 slots
  ReplaySampler sampler(replay, 7);
  SampleBatch b;
  ASSERT_TRUE(sampler.sample(b, 500));
  std::string why;
  for (int i = 0; i < b.size; ++i) {
    ASSERT_TRUE(transition_ok(b, i, replay.header(), &why)) << why;
    EXPECT_NE(b.index[i] % 5, 0u) << "sampled a first-of-episode slot";
    EXPECT_EQ(b.step[i], static_cast<int32_t>(b.index[i] % 5));
  }
  sampler.prepare(b, 1);  // slot 6 is step 1: o = [f5, f5, f5], o' = [f5, f5, f6]
  ASSERT_TRUE(sampler.read(0, 6, b, 0));
  ASSERT_TRUE(transition_ok(b, 0, replay.header(), &why)) << why;
}

TEST_F(ReplayTest, WrapAroundInvalidatesExactlyTheOverwrittenTransitions) {
  Replay replay = Replay::create(config(1, 10));
  LaneWriter w(replay, 0);
  std::vector<uint8_t> buf;
  const size_t fb = replay.header().frame_bytes;
  for (int i = 0; i < 35; ++i) append_patterned(w, fb, i == 0, buf);  // one long episode, ring of 10
  ReplaySampler sampler(replay, 1);
  SampleBatch b;
  sampler.prepare(b, 1);
  std::string why;
  // committed 35 in a ring of 10: slots hold indices 25..34, and a transition at k needs k − 3 … k, so read()
  // finds k ≥ 28 intact. The sampler's draw range is one slot more careful (index 25's slot is the writer's next),
  // so it draws only k ≥ 29.
  for (uint64_t k = 20; k < 35; ++k) {
    const bool ok = sampler.read(0, k, b, 0);
    EXPECT_EQ(ok, k >= 28) << k;
    if (ok) {
      EXPECT_TRUE(transition_ok(b, 0, replay.header(), &why)) << why;
    }
  }
  EXPECT_EQ(sampler.candidates(), 35u - 26 - 3);
  ASSERT_TRUE(sampler.sample(b, 200));
  for (int i = 0; i < b.size; ++i) EXPECT_GE(b.index[i], 29u);
}

TEST_F(ReplayTest, AFullLaneKeepsSamplingAndAResumedWriterStartsAtAnEpisodeBoundary) {
  Replay replay = Replay::create(config(1, 16));
  std::vector<uint8_t> buf;
  const size_t fb = replay.header().frame_bytes;
  {
    LaneWriter w(replay, 0);
    for (int i = 0; i < 100; ++i) append_patterned(w, fb, i % 9 == 0, buf);
  }
  LaneWriter resumed(replay, 0);
  EXPECT_EQ(resumed.next_index(), 100u);
  float a[kMaxActionDim] = {};
  EXPECT_FALSE(resumed.append(buf.data(), a, 0.f, false)) << "a resumed writer must start a new episode";
  for (int i = 0; i < 30; ++i) append_patterned(resumed, fb, i == 0, buf);
  ReplaySampler sampler(replay, 3);
  SampleBatch b;
  ASSERT_TRUE(sampler.sample(b, 300));
  std::string why;
  for (int i = 0; i < b.size; ++i) ASSERT_TRUE(transition_ok(b, i, replay.header(), &why)) << why;
}

TEST_F(ReplayTest, AResumedWriterContinuesTheLanesEpisodeNumbers) {
  Replay replay = Replay::create(config(1, 64));
  std::vector<uint8_t> buf;
  const size_t fb = replay.header().frame_bytes;
  {
    LaneWriter w(replay, 0);
    for (int i = 0; i < 20; ++i) append_patterned(w, fb, i % 5 == 0, buf);  // episodes 0..3
  }
  LaneWriter resumed(replay, 0);
  append_patterned(resumed, fb, true, buf);
  EXPECT_EQ(replay.slot(0, 19)->episode, 3);
  EXPECT_EQ(replay.slot(0, 20)->episode, 4) << "a restarted writer must not reuse episode ids";
}

TEST_F(ReplayTest, AWriterThatContinuesTheOpenEpisodeWritesItsNextStep) {
  Replay replay = Replay::create(config(1, 64));
  std::vector<uint8_t> buf;
  const size_t fb = replay.header().frame_bytes;
  float a[kMaxActionDim] = {};
  {
    LaneWriter empty(replay, 0);
    EXPECT_FALSE(empty.continue_episode()) << "an empty lane has no episode to continue";
    EXPECT_FALSE(empty.append(buf.data(), a, 0.f, false));
  }
  {
    LaneWriter w(replay, 0);
    for (int i = 0; i < 12; ++i) append_patterned(w, fb, i % 10 == 0, buf);  // episode 0: 10 slots; 1: 2 so far
  }
  LaneWriter resumed(replay, 0);
  ASSERT_TRUE(resumed.continue_episode());
  append_patterned(resumed, fb, false, buf);
  EXPECT_EQ(replay.slot(0, 12)->episode, 1);
  EXPECT_EQ(replay.slot(0, 12)->step, 2) << "numbered after the lane's last step";
  ReplaySampler sampler(replay, 5);
  SampleBatch b;
  sampler.prepare(b, 1);
  ASSERT_TRUE(sampler.read(0, 12, b, 0)) << "the transition across the resume is a valid one";
  std::string why;
  EXPECT_TRUE(transition_ok(b, 0, replay.header(), &why)) << why;
  EXPECT_EQ(b.step[0], 2);
}

TEST_F(ReplayTest, StateVectorSlotsRoundTripAndContentCopiesAreDeterministic) {
  ReplayConfig c = config(1, 32);
  c.state_dim = 5;
  c.frame_stack = 1;
  c.height = c.width = 0;
  Replay replay = Replay::create(c);
  EXPECT_EQ(replay.header().frame_bytes, 20u);
  LaneWriter w(replay, 0);
  float state[5], a[kMaxActionDim] = {0.25f};
  for (int i = 0; i < 10; ++i) {
    for (int j = 0; j < 5; ++j) state[j] = static_cast<float>(i * 10 + j);
    ASSERT_TRUE(w.append(reinterpret_cast<const uint8_t*>(state), a, static_cast<float>(i), i == 0));
  }
  ReplaySampler sampler(replay, 1);
  SampleBatch b;
  sampler.prepare(b, 1);
  ASSERT_TRUE(sampler.read(0, 7, b, 0));
  float o[5], o2[5];
  std::memcpy(o, b.obs.data(), 20), std::memcpy(o2, b.next_obs.data(), 20);
  EXPECT_EQ(o[2], 62.0f);   // state after step 6
  EXPECT_EQ(o2[2], 72.0f);  // state after step 7
  EXPECT_EQ(b.reward[0], 7.0f);
  std::string copy1, copy2;
  replay.copy_out(copy1);
  replay.lane(0).writer_pid.store(12345);
  replay.copy_out(copy2);
  EXPECT_EQ(copy1, copy2) << "writer pids are not content";
  // Compact: the headers and the lane's 11 written slots (10 committed + the one past them), not all 32.
  EXPECT_EQ(copy1.size(), replay.header().lane_offset + 11 * replay.header().slot_bytes);
  EXPECT_LT(copy1.size(), replay.content_bytes());
  c.run_id += "_b";
  Replay other = Replay::create(c);
  other.copy_in(copy1);
  EXPECT_EQ(other.committed(0), 10u);
  auto same_transition = [&](Replay& r) {
    ReplaySampler s(r, 1);
    SampleBatch rb;
    s.prepare(rb, 1);
    return s.read(0, 7, rb, 0) && rb.obs == b.obs && rb.next_obs == b.next_obs && rb.reward[0] == 7.0f;
  };
  EXPECT_TRUE(same_transition(other));
  std::string again;
  other.copy_out(again);
  EXPECT_EQ(again, copy1) << "copy, restore, copy: the same bytes";
  // A full copy of every slot (how checkpoints held the replay before copies were compact) is still taken.
  std::string full = copy1;
  full.resize(replay.content_bytes(), '\0');
  c.run_id += "_f";
  Replay from_full = Replay::create(c);
  from_full.copy_in(full);
  EXPECT_EQ(from_full.committed(0), 10u);
  EXPECT_TRUE(same_transition(from_full));
  Segment::remove(c.run_id, SegmentKind::kReplay);
  c.run_id.resize(c.run_id.size() - 2);
  EXPECT_THROW(other.copy_in(copy1.substr(0, copy1.size() - 8)), std::invalid_argument) << "a truncated copy";
  c.state_dim = 6;
  c.run_id += "_c";
  Replay wrong = Replay::create(c);
  EXPECT_THROW(wrong.copy_in(copy1), std::invalid_argument);
  Segment::remove(c.run_id, SegmentKind::kReplay);
  Segment::remove(c.run_id.substr(0, c.run_id.size() - 2), SegmentKind::kReplay);
}

TEST_F(ReplayTest, SamplingIsUniformOverEveryValidTransitionOfEveryLane) {
  Replay replay = Replay::create(config(2, 200));
  std::vector<uint8_t> buf;
  const size_t fb = replay.header().frame_bytes;
  LaneWriter w0(replay, 0), w1(replay, 1);
  for (int i = 0; i < 14; ++i) append_patterned(w0, fb, i == 0, buf);  // candidates k = 3..13: 11
  for (int i = 0; i < 44; ++i) append_patterned(w1, fb, i == 0, buf);  // candidates k = 3..43: 41
  ReplaySampler sampler(replay, 11);
  std::map<std::pair<uint32_t, uint64_t>, int> counts;
  SampleBatch b;
  const int draws = 50000;
  ASSERT_TRUE(sampler.sample(b, draws));
  for (int i = 0; i < draws; ++i) counts[{b.lane[i], b.index[i]}]++;
  EXPECT_EQ(counts.size(), 52u);  // every candidate of both lanes (none is a first-of-episode slot)
  for (const auto& [key, n] : counts) {  // expected 961.5 each; ±20 % is > 6 standard deviations
    EXPECT_GT(n, draws / 52.0 * 0.8) << "lane " << key.first << " index " << key.second;
    EXPECT_LT(n, draws / 52.0 * 1.2) << "lane " << key.first << " index " << key.second;
  }
}

TEST_F(ReplayTest, EightyThousandTransitionsOfEightyFourPixelsFitInOnePointEightGigabytes) {
  ReplayConfig c = config(2, 80000, 84);
  EXPECT_LE(Replay::bytes_for(c), 1'800'000'000ull) << Replay::bytes_for(c);
  EXPECT_GE(Replay::bytes_for(c), 80000ull * 84 * 84 * 3);
}

// A slot changed behind the sequence protocol's back (a byte of its frame, or its reward) is caught by the
// checksum and never handed out; without checksums the same damage goes unseen (the check is what catches it).
TEST_F(ReplayTest, ChecksumsCatchASlotDamagedWithoutItsSequenceWordChanging) {
  for (const bool checksums : {true, false}) {
    ReplayConfig c = config(1, 64);
    c.checksums = checksums;
    Replay replay = Replay::create(c);
    LaneWriter w(replay, 0);
    std::vector<uint8_t> buf;
    for (int i = 0; i < 20; ++i) append_patterned(w, replay.header().frame_bytes, i == 0, buf);
    SlotMeta* s = replay.slot(0, 10);
    Replay::frame_of(s)[5] ^= 0x40;  // seq untouched: the sequence words cannot see this
    s = replay.slot(0, 14);
    s->reward += 1.0f;
    ReplaySampler sampler(replay, 7);
    SampleBatch b;
    ASSERT_TRUE(sampler.sample(b, 256));
    int damaged = 0;
    for (int i = 0; i < b.size; ++i) {
      const uint64_t k = b.index[i];
      // transitions whose o or o′ include slot 10, or whose reward is slot 14's
      if ((k >= 10 && k <= 10 + 3) || k == 14) ++damaged;
    }
    if (checksums) {
      EXPECT_EQ(damaged, 0) << "no damaged transition is returned";
      EXPECT_GT(sampler.checksum_failures(), 0u);
    } else {
      EXPECT_GT(damaged, 0) << "without checksums the damage is sampled";
      EXPECT_EQ(sampler.checksum_failures(), 0u);
    }
    Segment::remove(run, SegmentKind::kReplay);
  }
}

}  // namespace
}  // namespace rcac::ipc
