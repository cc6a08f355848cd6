// checkpoint_test.cpp — the checkpoint file: round trip, refusal of corrupt, truncated and foreign files with a
// message saying what is wrong, newest-intact selection, the keep limit and the replay file beside a checkpoint.
#include "learner/checkpoint.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <atomic>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <thread>
#include <vector>

namespace rcac::learner {
namespace {

namespace fs = std::filesystem;

std::string fresh_dir(const std::string& name) {
  const std::string d = ::testing::TempDir() + "/" + name;
  fs::remove_all(d);
  fs::create_directories(d);
  return d;
}

Blobs sample_blobs(int v) {
  Blobs b;
  put_pod(b, "counter", static_cast<int64_t>(v));
  std::vector<float> w(1000);
  for (size_t i = 0; i < w.size(); ++i) w[i] = static_cast<float>(i) * 0.5f + v;
  put_floats(b, "weights", w);
  b["text"] = "mode: rcac\n";
  return b;
}

std::string error_of(const std::string& path) {
  try {
    (void)read_checkpoint(path);
  } catch (const CheckpointError& e) {
    return e.what();
  }
  return "";
}

TEST(Checkpoint, RoundTripKeepsEveryBlob) {
  const auto d = fresh_dir("ckpt_roundtrip");
  const Blobs b = sample_blobs(3);
  const std::string p = write_checkpoint(d, 42, b, 2);
  EXPECT_EQ(fs::path(p).filename(), "ckpt-000000000042.rcac");
  EXPECT_FALSE(fs::exists(p + ".tmp"));
  EXPECT_EQ(read_checkpoint(p), b);
}

TEST(Checkpoint, FlippedByteIsRefusedAsCorrupt) {
  const auto d = fresh_dir("ckpt_corrupt");
  const std::string p = write_checkpoint(d, 1, sample_blobs(1), 2);
  {
    std::fstream f(p, std::ios::in | std::ios::out | std::ios::binary);
    const auto at = static_cast<std::streamoff>(fs::file_size(p) / 2);
    f.seekg(at);
    const char c = static_cast<char>(f.get());
    f.seekp(at);
    f.put(static_cast<char>(c ^ 0x01));
  }
  EXPECT_NE(error_of(p).find("checksum mismatch"), std::string::npos) << error_of(p);
}

TEST(Checkpoint, TruncatedAndForeignFilesAreRefused) {
  const auto d = fresh_dir("ckpt_truncated");
  const std::string p = write_checkpoint(d, 1, sample_blobs(1), 2);
  fs::resize_file(p, fs::file_size(p) - 10);
  EXPECT_NE(error_of(p).find("truncated"), std::string::npos) << error_of(p);
  const std::string q = d + "/ckpt-000000000002.rcac";
  std::ofstream(q) << "this is not a checkpoint at all, just some text";
  EXPECT_NE(error_of(q).find("bad magic"), std::string::npos) << error_of(q);
}

TEST(Checkpoint, NewestIntactIsChosenAndCorruptNewerOnesAreReported) {
  const auto d = fresh_dir("ckpt_newest");
  write_checkpoint(d, 10, sample_blobs(10), 5);
  const std::string p20 = write_checkpoint(d, 20, sample_blobs(20), 5);
  fs::resize_file(p20, 100);
  std::vector<std::string> skipped;
  const auto got = newest_good_checkpoint(d, &skipped);
  ASSERT_TRUE(got.has_value());
  EXPECT_EQ(fs::path(*got).filename(), "ckpt-000000000010.rcac");
  ASSERT_EQ(skipped.size(), 1u);
  EXPECT_NE(skipped[0].find("000000000020"), std::string::npos);
}

TEST(Checkpoint, OnlyTheNewestKeepAreKept) {
  const auto d = fresh_dir("ckpt_keep");
  for (int u = 1; u <= 5; ++u) write_checkpoint(d, u, sample_blobs(u), 2);
  const auto all = list_checkpoints(d);
  ASSERT_EQ(all.size(), 2u);
  EXPECT_EQ(fs::path(all[0]).filename(), "ckpt-000000000005.rcac");
  EXPECT_EQ(fs::path(all[1]).filename(), "ckpt-000000000004.rcac");
}

// A checkpoint that vanishes while it is read (another process prunes or sets it aside) is a CheckpointError — a
// skipped checkpoint — never a std::filesystem::filesystem_error that escapes the skip (exit 2 before: the size was
// asked of the path after the open). A thread deletes and writes the file again and again beside the reads.
TEST(Checkpoint, AFileThatVanishesWhileReadIsASkippedCheckpoint) {
  const auto d = fresh_dir("ckpt_vanish");
  const Blobs b = sample_blobs(5);
  const std::string p = write_checkpoint(d, 7, b, 2);
  const std::string bytes = [&] {
    std::ifstream in(p, std::ios::binary);
    return std::string(std::istreambuf_iterator<char>(in), {});
  }();
  std::atomic<bool> done{false};
  std::thread churn([&] {
    while (!done.load()) {
      fs::remove(p);
      std::ofstream(p, std::ios::binary) << bytes;
    }
  });
  int read = 0, skipped = 0, escaped = 0;
  for (int i = 0; i < 20000; ++i) {
    try {
      (void)read_checkpoint(p);
      ++read;
    } catch (const CheckpointError&) {
      ++skipped;
    } catch (const std::exception&) {
      ++escaped;
    }
  }
  done = true;
  churn.join();
  EXPECT_EQ(escaped, 0) << read << " read, " << skipped << " skipped";
  EXPECT_GT(read + skipped, 0);
}

// The newest update every rank holds, by the ranks' lock-step collective (here a stand-in that plays the other ranks
// at the same step): 3 ranks holding {300, 200, 100}, {250, 200, 100}, {300, 100} agree on 100 — rank 1 lacks 300,
// rank 2 lacks 200 — and on -1 where no update is every rank's.
TEST(Checkpoint, TheRanksAgreeOnTheNewestUpdateEveryRankHolds) {
  const std::vector<std::vector<int64_t>> ranks = {{300, 200, 100}, {250, 200, 100}, {300, 100}};
  auto agree = [&](const std::vector<std::vector<int64_t>>& all) {
    int64_t asked = INT64_MAX;  // every rank asks with the same candidate at each step
    auto at_most = [](const std::vector<int64_t>& mine, int64_t c) {
      int64_t best = -1;
      for (int64_t u : mine)
        if (u <= c) best = std::max(best, u);
      return best;
    };
    return common_checkpoint(all[0], [&](int64_t v) {
      for (size_t r = 1; r < all.size(); ++r) v = std::min(v, at_most(all[r], asked));
      asked = v;
      return v;
    });
  };
  EXPECT_EQ(agree(ranks), 100);
  EXPECT_EQ(agree({{300, 200}, {300, 200}}), 300);
  EXPECT_EQ(agree({{300}, {}}), -1);
  EXPECT_EQ(agree({{300, 100}, {200}}), -1);
  EXPECT_EQ(agree({{300, 200, 100}, {250, 200}, {300, 100}}), -1);
}

// A resume from an older update sets the newer checkpoints aside with their replay files; a second set-aside removes
// the first one's files (one generation kept, never overwritten silently); a file that cannot be renamed stops the
// resume (it would be taken for the newest next time); unfinished writes (ckpt-*.tmp) are removed on resume.
TEST(Checkpoint, NewerCheckpointsAreSetAsideOneGenerationKeptAndFailuresStopTheResume) {
  const auto d = fresh_dir("ckpt_aside");
  for (int64_t u : {100, 200, 300}) {
    write_replay_file(d, u, "replay of " + std::to_string(u));
    write_checkpoint(d, u, sample_blobs(static_cast<int>(u)), 5);
  }
  EXPECT_EQ(set_aside_newer_checkpoints(d, 100), 2);
  EXPECT_EQ(list_checkpoints(d), std::vector<std::string>{d + "/" + checkpoint_name(100)});
  for (int64_t u : {200, 300}) {
    EXPECT_TRUE(fs::exists(d + "/" + checkpoint_name(u) + ".abandoned")) << u;
    EXPECT_TRUE(fs::exists(d + "/" + replay_file_name(u) + ".abandoned")) << u;
  }
  EXPECT_TRUE(fs::exists(d + "/" + replay_file_name(100)));
  EXPECT_EQ(set_aside_newer_checkpoints(d, 100), 0);  // nothing newer: the set-aside files stay
  EXPECT_TRUE(fs::exists(d + "/" + checkpoint_name(300) + ".abandoned"));
  // The run went on to 200 again and is set back once more: the first generation goes, the second is kept.
  write_checkpoint(d, 200, sample_blobs(7), 5);
  EXPECT_EQ(set_aside_newer_checkpoints(d, 100), 1);
  EXPECT_FALSE(fs::exists(d + "/" + checkpoint_name(300) + ".abandoned"));
  EXPECT_EQ(read_checkpoint(d + "/" + checkpoint_name(200) + ".abandoned"), sample_blobs(7));
  // A rename that fails (its target a non-empty directory) is an error, never counted as done.
  write_checkpoint(d, 400, sample_blobs(4), 5);
  fs::remove(d + "/" + checkpoint_name(200) + ".abandoned");
  fs::create_directories(d + "/" + checkpoint_name(400) + ".abandoned/x");
  EXPECT_THROW(
      {
        try {
          set_aside_newer_checkpoints(d, 100);
        } catch (const CheckpointError& e) {
          EXPECT_NE(std::string(e.what()).find("cannot set " + d + "/" + checkpoint_name(400) + " aside"),
                    std::string::npos) << e.what();
          throw;
        }
      },
      CheckpointError);
  EXPECT_TRUE(fs::exists(d + "/" + checkpoint_name(400)));
  fs::remove_all(d + "/" + checkpoint_name(400) + ".abandoned");
  // An unfinished write left by a crash is removed when the folder is resumed.
  std::ofstream(d + "/" + checkpoint_name(500) + ".tmp") << "half";
  EXPECT_EQ(remove_unfinished_writes(d), 1);
  EXPECT_FALSE(fs::exists(d + "/" + checkpoint_name(500) + ".tmp"));
}

TEST(Checkpoint, MissingBlobIsNamed) {
  Blobs b;
  try {
    (void)get_pod<int64_t>(b, "learner.updates");
    FAIL();
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("learner.updates"), std::string::npos);
  }
}

// The replay beside a checkpoint: found for that checkpoint, only the newest kept, a corrupt one refused with the
// reason (the resume then refills), and an older run's replay blob inside the checkpoint still read.
TEST(Checkpoint, TheReplayFileBelongsToItsCheckpointAndOnlyTheNewestIsKept) {
  const auto d = fresh_dir("ckpt_replay");
  const std::string content(100000, 'r');
  for (int64_t u : {10, 20}) {
    write_replay_file(d, u, content + std::to_string(u));
    write_checkpoint(d, u, sample_blobs(static_cast<int>(u)), 2);
    prune_replay_files(d, u);
  }
  EXPECT_FALSE(fs::exists(d + "/" + replay_file_name(10)));
  ASSERT_TRUE(fs::exists(d + "/" + replay_file_name(20)));
  ResumePoint rp;
  rp.path = d + "/" + checkpoint_name(20);
  rp.blobs = read_checkpoint(rp.path);
  std::string why;
  EXPECT_EQ(load_replay(rp, "run.replay", &why), content + "20");
  rp.path = d + "/" + checkpoint_name(10);  // the older checkpoint: its replay is gone
  EXPECT_EQ(load_replay(rp, "run.replay", &why), "");
  EXPECT_NE(why.find("no replay contents were saved"), std::string::npos) << why;
  {
    std::fstream f(d + "/" + replay_file_name(20), std::ios::in | std::ios::out | std::ios::binary);
    f.seekp(5000);
    f.put('X');
  }
  rp.path = d + "/" + checkpoint_name(20);
  EXPECT_EQ(load_replay(rp, "run.replay", &why), "");
  EXPECT_NE(why.find("unusable"), std::string::npos) << why;
  rp.blobs["run.replay"] = "inside";  // a run made before replay files
  EXPECT_EQ(load_replay(rp, "run.replay", &why), "inside");
}

}  // namespace
}  // namespace rcac::learner
