// weight_board_test.cpp — single-threaded semantics of the weight board and the control block's records: newest
// version wins, a snapshot keeps its copy when nothing newer exists, and a writer that follows one killed
// mid-write (its sequence word left odd) still publishes versions readers can take.
#include <gtest/gtest.h>

#include "ipc/control.h"
#include "ipc/weight_board.h"
#include "tests/ipc/pattern.h"

namespace rcac::ipc {
namespace {

TEST(WeightBoard, ReadersGetTheNewestCompleteVersionAndKeepTheirCopyOtherwise) {
  BoardConfig c;
  c.run_id = testing::unique_run("board");
  c.floats = 5;
  WeightBoard board = WeightBoard::create(c);
  WeightSnapshot snap(board);
  EXPECT_FALSE(snap.refresh()) << "nothing published yet";
  for (uint64_t v = 1; v <= 7; ++v) board.publish(std::vector<float>(5, static_cast<float>(v)), v);
  ASSERT_TRUE(snap.refresh());
  EXPECT_EQ(snap.version(), 7u);
  EXPECT_EQ(snap.weights()[4], 7.0f);
  EXPECT_FALSE(snap.refresh());
  EXPECT_EQ(snap.weights()[0], 7.0f);
  EXPECT_THROW(board.publish(std::vector<float>(4, 0.f), 8), std::invalid_argument);
  Segment::remove(c.run_id, SegmentKind::kWeights);
}

// A version's stamp (when its weights were made) travels with it under the same sequence word.
TEST(WeightBoard, ASnapshotHoldsTheStampOfTheVersionItCopied) {
  BoardConfig c;
  c.run_id = testing::unique_run("boardstamp");
  c.floats = 4;
  WeightBoard board = WeightBoard::create(c);
  WeightSnapshot snap(board);
  EXPECT_EQ(snap.stamp().agent_steps, 0u);
  board.publish(std::vector<float>(4, 1.f), 1, {0, 0});
  board.publish(std::vector<float>(4, 2.f), 2, {1250, 1249});
  ASSERT_TRUE(snap.refresh());
  EXPECT_EQ(snap.version(), 2u);
  EXPECT_EQ(snap.stamp().agent_steps, 1250u);
  EXPECT_EQ(snap.stamp().updates, 1249u);
  board.publish(std::vector<float>(4, 3.f), 3, {1251, 1250});
  std::vector<float> out(4);
  WeightStamp st;
  EXPECT_EQ(board.read(out, 0, 4, &st), 3u);
  EXPECT_EQ(st.agent_steps, 1251u);
  EXPECT_EQ(st.updates, 1250u);
  EXPECT_EQ(snap.stamp().agent_steps, 1250u) << "the snapshot keeps its own copy's stamp until it refreshes";
  Segment::remove(c.run_id, SegmentKind::kWeights);
}

// A board that keeps its first publication: buffer 0 holds version 1 (the run's starting weights) however many
// versions follow, the others cycle over the remaining buffers, and a reader still gets the newest.
TEST(WeightBoard, AKeptFirstPublicationStaysReadableWhileTheOthersCycle) {
  BoardConfig c;
  c.run_id = testing::unique_run("boardfirst");
  c.floats = 2;
  c.buffers = 3;
  c.keep_first = true;
  WeightBoard board = WeightBoard::create(c);
  std::vector<float> out(2);
  EXPECT_EQ(board.read_first(out), 0u) << "nothing published yet";
  for (uint64_t v = 1; v <= 9; ++v) board.publish(std::vector<float>(2, static_cast<float>(v)), v, {10 * v, v - 1});
  WeightStamp st;
  EXPECT_EQ(board.read_first(out, &st), 1u);
  EXPECT_EQ(out[0], 1.0f);
  EXPECT_EQ(st.agent_steps, 10u);
  EXPECT_EQ(st.updates, 0u);
  WeightSnapshot snap(board);
  ASSERT_TRUE(snap.take_first());
  EXPECT_EQ(snap.version(), 1u);
  EXPECT_EQ(snap.weights()[1], 1.0f);
  ASSERT_TRUE(snap.refresh());
  EXPECT_EQ(snap.version(), 9u);
  EXPECT_EQ(snap.weights()[0], 9.0f);
  EXPECT_EQ(snap.stamp().agent_steps, 90u);
  Segment::remove(c.run_id, SegmentKind::kWeights);
  // A board that does not keep it has none to give; one of two buffers cannot keep it.
  c.keep_first = false;
  WeightBoard plain = WeightBoard::create(c);
  plain.publish(std::vector<float>(2, 1.f), 1);
  EXPECT_EQ(plain.read_first(out), 0u);
  Segment::remove(c.run_id, SegmentKind::kWeights);
  c.keep_first = true, c.buffers = 2;
  EXPECT_THROW(WeightBoard::create(c), SegmentError);
}

TEST(WeightBoard, APublisherAfterOneKilledMidWriteStillPublishesReadableVersions) {
  BoardConfig c;
  c.run_id = testing::unique_run("boardcrash");
  c.floats = 3;
  c.buffers = 2;
  WeightBoard board = WeightBoard::create(c);
  board.publish(std::vector<float>(3, 1.f), 1);  // buffer 0
  // A publisher killed while writing buffer 1 leaves its sequence word odd.
  auto* buf1 = reinterpret_cast<BufferHeader*>(static_cast<char*>(board.segment().payload()) + sizeof(BoardHeader) +
                                               board.segment().header().record_sizes[2]);
  buf1->seq.store(buf1->seq.load() + 1);
  WeightSnapshot snap(board);
  ASSERT_TRUE(snap.refresh());
  EXPECT_EQ(snap.version(), 1u) << "the last complete version stays readable";
  board.publish(std::vector<float>(3, 2.f), 2);  // the next publisher writes buffer 1 again
  ASSERT_TRUE(snap.refresh()) << "a version written over a crashed write must be readable";
  EXPECT_EQ(snap.version(), 2u);
  EXPECT_EQ(snap.weights()[2], 2.0f);
  Segment::remove(c.run_id, SegmentKind::kWeights);
}

TEST(ControlBlock, EvalRecordsSurviveACrashedWriterAndSlotsAreClaimedOnce) {
  ControlConfig c;
  c.run_id = testing::unique_run("control");
  Control control = Control::create(c);
  EvalResult e;
  e.env_steps = 10000, e.mean = 512.5, e.returns[9] = 3;
  control.push_eval(e);
  ControlBlock& b = control.block();
  b.evals[1].seq.store(1);  // an evaluator killed while writing record 1
  e.env_steps = 20000;
  control.push_eval(e);
  const auto evals = control.evals();
  ASSERT_EQ(evals.size(), 2u);
  EXPECT_EQ(evals[0].env_steps, 10000u);
  EXPECT_EQ(evals[1].env_steps, 20000u);
  EXPECT_EQ(evals[0].returns[9], 3.0);
  const int a = control.claim_slot(Role::kActor, 1111), again = control.claim_slot(Role::kActor, 1111);
  const int other = control.claim_slot(Role::kLearner, 2222);
  EXPECT_EQ(a, again);
  EXPECT_NE(a, other);
  control.release_slot(a, ProcStatus::kStopped);
  EXPECT_EQ(b.procs[a].pid.load(), 0);
  Segment::remove(c.run_id, SegmentKind::kControl);
}

}  // namespace
}  // namespace rcac::ipc
