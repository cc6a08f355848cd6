// fuzz_threads_test.cpp — threads sharing one mapping (run under ThreadSanitizer with `tools/test.sh --tsan`):
// writers and samplers on small rings that are overwritten constantly, every sampled transition checked against
// its pattern; a publisher and readers on the weight board, every snapshot checked to hold one version; the
// replay-ratio limiter's invariant held by a learner thread and two actor threads; the ranks table's readers never
// seeing a half-written gather.
#include <gtest/gtest.h>

#include <atomic>
#include <chrono>
#include <thread>
#include <vector>

#include "ipc/control.h"
#include "ipc/limiter.h"
#include "ipc/replay.h"
#include "ipc/weight_board.h"
#include "tests/ipc/pattern.h"

namespace rcac::ipc {
namespace {

using namespace std::chrono_literals;
using testing::append_patterned;
using testing::transition_ok;

// One writer thread per lane, appending patterned slots (an episode every `period`) until `stop`.
std::vector<std::thread> start_writers(Replay& replay, uint64_t period, const std::atomic<bool>& stop) {
  std::vector<std::thread> threads;
  for (uint32_t l = 0; l < replay.header().lanes; ++l)
    threads.emplace_back([&replay, &stop, l, period] {
      LaneWriter w(replay, l);
      std::vector<uint8_t> buf;
      for (uint64_t i = 0; !stop.load(std::memory_order_relaxed); ++i)
        append_patterned(w, replay.header().frame_bytes, i % period == 0, buf);
    });
  return threads;
}

// Returns the samplers' checksum failures (replays with checksums): transitions whose sequence words were intact
// but whose bytes were not. The sequence protocol must keep that at 0.
uint64_t fuzz_replay(bool checksums) {
  ReplayConfig c;
  c.run_id = testing::unique_run("fuzzreplay");
  c.checksums = checksums;
  c.lanes = 2;
  c.capacity = 2 * 24;  // tiny rings: samplers race the writers all the time
  c.height = c.width = 8;
  c.action_dim = 1;
  Replay replay = Replay::create(c);
  std::atomic<bool> stop{false};
  std::vector<std::thread> threads = start_writers(replay, 11, stop);
  std::atomic<long> checked{0}, bad{0};
  std::atomic<uint64_t> checksum_failures{0};
  std::string first_bad;
  for (int s = 0; s < 2; ++s)
    threads.emplace_back([&, s] {
      ReplaySampler sampler(replay, 100 + s);
      SampleBatch b;
      std::string why;
      while (!stop.load(std::memory_order_relaxed)) {
        if (!sampler.sample(b, 16)) continue;
        for (int i = 0; i < b.size; ++i) {
          if (!transition_ok(b, i, replay.header(), &why, 11)) {
            if (bad.fetch_add(1) == 0) first_bad = why;
          }
          checked.fetch_add(1, std::memory_order_relaxed);
        }
      }
      checksum_failures.fetch_add(sampler.checksum_failures());
    });
  std::this_thread::sleep_for(1500ms);
  stop = true;
  for (auto& t : threads) t.join();
  Segment::remove(c.run_id, SegmentKind::kReplay);
  EXPECT_EQ(bad.load(), 0) << first_bad;
  EXPECT_GT(checked.load(), 1000);
  return checksum_failures.load();
}

// One writer laps a 3-slot ring of small frames (written with non-temporal stores, as the actors' frames are),
// pausing a varying while after each commit so the sampler often finds the slot it reads even; without checksums,
// so the sequence words alone must keep torn frames out. Tried: with the claim's sfence removed
// (shm_claim_fence), this machine (AMD EPYC with AVX-512, 2 vCPUs) returned 153, 275 and 266 torn transitions of ≈ 1.1 M in three
// 2-s runs; with it, 0.
// Under ThreadSanitizer the frames are written with plain stores (shm_copy.h), so there it only checks the protocol.
TEST(ReplayFuzz, AStreamedFrameIsNeverSeenUnderItsSlotsOldSequenceWord) {
  ReplayConfig c;
  c.run_id = testing::unique_run("fuzzstream");
  c.lanes = 1;
  c.capacity = 3;
  c.frame_stack = 1;
  c.height = c.width = 8;  // 192 B: three streamed cache lines
  c.action_dim = 1;
  Replay replay = Replay::create(c);
  std::atomic<bool> stop{false};
  std::thread writer([&] {
    LaneWriter w(replay, 0);
    std::vector<uint8_t> buf;
    for (uint64_t i = 0; !stop.load(std::memory_order_relaxed); ++i) {
      append_patterned(w, replay.header().frame_bytes, i % 1000 == 0, buf);
      for (uint64_t k = 0; k < i % 1500; ++k) std::atomic_signal_fence(std::memory_order_seq_cst);  // a pause
    }
  });
  long checked = 0, bad = 0;
  std::string why, first_bad;
  ReplaySampler sampler(replay, 3);
  SampleBatch b;
  const auto end = std::chrono::steady_clock::now() + 2s;
  while (std::chrono::steady_clock::now() < end) {
    if (!sampler.sample(b, 1)) continue;
    if (!transition_ok(b, 0, replay.header(), &why, 1000) && bad++ == 0) first_bad = why;
    ++checked;
  }
  stop = true;
  writer.join();
  Segment::remove(c.run_id, SegmentKind::kReplay);
  EXPECT_EQ(bad, 0) << bad << " torn of " << checked << "; first: " << first_bad;
  EXPECT_GT(checked, 10000);
}

TEST(ReplayFuzz, SamplersNeverReturnATornOrMixedTransitionWhileWritersOverwriteTheRing) { fuzz_replay(false); }

// Tried: with the sampler's sequence-word re-check disabled this test reports ≈ 1 500 checksum failures in 1.5 s
// (and the pattern check above a few dozen mixed transitions); with it, 0.
TEST(ReplayFuzz, WithChecksumsNoSampleEverPassesItsSequenceWordsWithTornBytes) {
  EXPECT_EQ(fuzz_replay(true), 0u);
}

// The learner's live checkpoint (checkpoint_replay: true) copies the replay while actors write. Every copy,
// restored into a replay of the same layout, must sample only whole transitions: a slot caught mid-write is
// dropped from the copy, never kept under its old sequence word. Tried: with the former bulk copy this reported
// torn transitions from the first copies on; with the slot-by-slot copy, 0.
TEST(ReplayFuzz, ACopyTakenWhileWritersRunRestoresOnlyWholeTransitions) {
  ReplayConfig c;
  c.run_id = testing::unique_run("fuzzcopy");
  c.lanes = 2;
  c.capacity = 2 * 24;
  c.height = c.width = 16;
  c.action_dim = 1;
  Replay replay = Replay::create(c);
  ReplayConfig c2 = c;
  c2.run_id += "-restored";
  Replay restored = Replay::create(c2);
  std::atomic<bool> stop{false};
  std::vector<std::thread> writers = start_writers(replay, 7, stop);
  while (replay.committed(0) < 100 || replay.committed(1) < 100) std::this_thread::yield();
  long checked = 0, bad = 0, copies = 0;
  std::string copy, why, first_bad;
  SampleBatch b;
  const auto end = std::chrono::steady_clock::now() + 1500ms;
  while (std::chrono::steady_clock::now() < end) {
    replay.copy_out(copy);
    restored.copy_in(copy);
    ++copies;
    ReplaySampler sampler(restored, static_cast<uint64_t>(copies));
    if (!sampler.sample(b, 64)) continue;
    for (int i = 0; i < b.size; ++i, ++checked)
      if (!transition_ok(b, i, restored.header(), &why, 7) && bad++ == 0) first_bad = why;
  }
  stop = true;
  for (auto& t : writers) t.join();
  Segment::remove(c.run_id, SegmentKind::kReplay);
  Segment::remove(c2.run_id, SegmentKind::kReplay);
  EXPECT_EQ(bad, 0) << bad << " torn of " << checked << " in " << copies << " copies; first: " << first_bad;
  EXPECT_GT(checked, 1000);
}

TEST(WeightBoardFuzz, ReadersOnlyEverHoldOneCompleteVersion) {
  BoardConfig c;
  c.run_id = testing::unique_run("fuzzboard");
  c.floats = 4099;  // not a multiple of 2: exercises the tail word
  c.buffers = 2;    // the fewest buffers: the publisher laps slow readers often
  WeightBoard board = WeightBoard::create(c);
  std::atomic<bool> stop{false};
  std::thread publisher([&] {
    std::vector<float> p(c.floats);
    for (uint64_t v = 1; !stop.load(std::memory_order_relaxed); ++v) {
      for (size_t j = 0; j < p.size(); ++j) p[j] = static_cast<float>(v) + static_cast<float>(j) * 1e-4f;
      board.publish(p, v);
    }
  });
  std::atomic<long> snapshots{0}, bad{0};
  std::vector<std::thread> readers;
  for (int r = 0; r < 2; ++r)
    readers.emplace_back([&] {
      WeightSnapshot snap(board);
      uint64_t last = 0;
      while (!stop.load(std::memory_order_relaxed)) {
        if (!snap.refresh()) continue;
        const auto w = snap.weights();
        const float v = static_cast<float>(snap.version());
        for (size_t j = 0; j < w.size(); ++j)
          if (w[j] != v + static_cast<float>(j) * 1e-4f) {
            bad.fetch_add(1);
            break;
          }
        if (snap.version() <= last) bad.fetch_add(1);
        last = snap.version();
        snapshots.fetch_add(1);
      }
    });
  std::this_thread::sleep_for(1000ms);
  stop = true;
  publisher.join();
  for (auto& t : readers) t.join();
  Segment::remove(c.run_id, SegmentKind::kWeights);
  EXPECT_EQ(bad.load(), 0);
  EXPECT_GT(snapshots.load(), 10);
}

TEST(RanksTableFuzz, ReadersOnlyEverSeeOneWholeGather) {
  ControlConfig c;
  c.run_id = testing::unique_run("fuzzranks");
  Control control = Control::create(c);
  std::atomic<bool> stop{false};
  std::thread writer([&] {  // rank 0's learner: every gather's rows all carry its number
    for (uint64_t g = 1; !stop.load(std::memory_order_relaxed); ++g) {
      std::vector<RankRow> rows(1 + g % 5);
      for (size_t r = 0; r < rows.size(); ++r)
        rows[r].rank = static_cast<int64_t>(r), rows[r].updates = g, rows[r].param_hash = g * 7919 + rows.size();
      control.write_ranks(rows);
    }
  });
  std::atomic<long> seen{0}, bad{0};
  std::vector<std::thread> readers;
  for (int k = 0; k < 2; ++k)
    readers.emplace_back([&] {
      while (!stop.load(std::memory_order_relaxed)) {
        const std::vector<RankRow> rows = control.ranks();
        if (rows.empty()) continue;
        const uint64_t g = rows[0].updates;
        if (rows.size() != 1 + g % 5) bad.fetch_add(1);
        for (size_t r = 0; r < rows.size(); ++r)
          if (rows[r].updates != g || rows[r].rank != static_cast<int64_t>(r) ||
              rows[r].param_hash != g * 7919 + rows.size())
            bad.fetch_add(1);
        seen.fetch_add(1);
      }
    });
  std::this_thread::sleep_for(500ms);
  stop = true;
  writer.join();
  for (auto& t : readers) t.join();
  Segment::remove(c.run_id, SegmentKind::kControl);
  EXPECT_EQ(bad.load(), 0);
  EXPECT_GT(seen.load(), 10);
}

TEST(LimiterThreads, LearnerAndActorsKeepTheReplayRatio) {
  ControlConfig c;
  c.run_id = testing::unique_run("fuzzlimit");
  c.limiter = {0.5, 20, 4};  // one update per two agent steps, after 20 steps and a burst of 20 updates
  Control control = Control::create(c);
  ControlBlock& b = control.block();
  std::atomic<long> violations{0};
  std::atomic<bool> done{false};
  std::thread learner([&] {
    ReplayRatioLimiter lim(b);
    for (uint64_t u = 1; u <= 300; ++u) {
      while (!lim.wait_for_update(u, 1000000)) {
        if (b.stop_requested.load()) return;
      }
      if (u > lim.allowed_updates(b.agent_steps.load())) violations.fetch_add(1);
      lim.update_done();
    }
    done = true;
    control.request_stop();
  });
  std::vector<std::thread> actors;
  for (int a = 0; a < 2; ++a)
    actors.emplace_back([&] {
      ReplayRatioLimiter lim(b);
      while (lim.wait_for_step(1000000)) {
        lim.step_done();
        // steps taken may exceed the bound only by the concurrent actors' in-flight steps (one each)
        if (b.agent_steps.load() > lim.allowed_steps(b.updates.load()) + 2) violations.fetch_add(1);
      }
    });
  learner.join();
  for (auto& t : actors) t.join();
  Segment::remove(c.run_id, SegmentKind::kControl);
  EXPECT_TRUE(done.load());
  EXPECT_EQ(violations.load(), 0);
  EXPECT_EQ(b.updates.load(), 300u);
  // 300 updates = 20 (burst) + 0.5·(steps − 20) → about 580 steps, plus at most slack + in-flight steps
  EXPECT_GE(b.agent_steps.load(), 580u);
  EXPECT_LE(b.agent_steps.load(), 580u + 4 + 2);
}

TEST(LimiterThreads, AWaitingLearnerWakesWellBeforeItsPollInterval) {
  ControlConfig c;
  c.run_id = testing::unique_run("wakelimit");
  c.limiter = {1.0, 0, 0};
  Control control = Control::create(c);
  ControlBlock& b = control.block();
  ReplayRatioLimiter lim(b);
  std::atomic<int64_t> woke_ns{0};
  const uint64_t t0 = monotonic_ns();
  std::thread learner([&] {
    if (lim.wait_for_update(1, 5000000)) woke_ns = static_cast<int64_t>(monotonic_ns());
  });
  std::this_thread::sleep_for(20ms);  // let it block in futex_wait
  const uint64_t stepped = monotonic_ns();
  lim.step_done();
  learner.join();
  Segment::remove(c.run_id, SegmentKind::kControl);
  ASSERT_GT(woke_ns.load(), 0) << "the learner never woke";
  // A futex wake takes microseconds; a 100 ms poll would show here. The bound is generous for a loaded machine.
  EXPECT_LT(static_cast<double>(woke_ns.load() - static_cast<int64_t>(stepped)) / 1e6, 50.0);
  EXPECT_GE(stepped, t0);
}

}  // namespace
}  // namespace rcac::ipc
