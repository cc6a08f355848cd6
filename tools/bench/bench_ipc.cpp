// bench_ipc.cpp — times the shared-memory structures on real segments (created under a private run id and removed
// afterwards): one writer filling a lane larger than the cache with 84×84×3 frames, the learner sampling batches of
// 128 stacked transitions from full lanes, and publish/read of the actor-side weights. Never asserts timings.
#include "tools/bench/bench_ipc.h"

#include <unistd.h>

#include <nlohmann/json.hpp>

#include <algorithm>
#include <cstdio>
#include <iostream>
#include <vector>

#include "ipc/replay.h"
#include "ipc/weight_board.h"
#include "tools/bench/bench_common.h"

namespace rcac::bench {
namespace {

using namespace rcac::ipc;

struct Options {
  uint64_t capacity = 80000;
  uint32_t lanes = 2;
  uint64_t floats = 6'000'000;
  int size = 84;
  bool json = false;
};

double median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  return v[v.size() / 2];
}

void run(const Options& o) {
  const std::string run_id = "bench-ipc-" + std::to_string(::getpid());
  ReplayConfig rc;
  rc.run_id = run_id;
  rc.lanes = o.lanes;
  rc.capacity = o.capacity;
  rc.height = rc.width = static_cast<uint32_t>(o.size);
  rc.action_dim = 6;
  Segment::remove(run_id, SegmentKind::kReplay);
  Replay replay = Replay::create(rc);
  const size_t fb = replay.header().frame_bytes;
  std::vector<uint8_t> frame(fb);
  for (size_t i = 0; i < fb; ++i) frame[i] = static_cast<uint8_t>(i * 31);
  const float action[kMaxActionDim] = {0.1f, 0.2f, 0.3f, 0.4f, 0.5f, 0.6f};

  // Fill every lane once (first touch of the pages), then time one writer going round lane 0 again.
  const uint64_t per_lane = replay.header().slots_per_lane;
  for (uint32_t l = 0; l < o.lanes; ++l) {
    LaneWriter w(replay, l);
    for (uint64_t i = 0; i < per_lane; ++i) w.append(frame.data(), action, 1.0f, i % 125 == 0);
  }
  LaneWriter w(replay, 0);
  const uint64_t n_insert = per_lane;
  double t0 = now_s();
  for (uint64_t i = 0; i < n_insert; ++i) w.append(frame.data(), action, 1.0f, i % 125 == 0);
  const double insert_rate = n_insert / (now_s() - t0);
  const double lane_mb = per_lane * replay.header().slot_bytes / 1e6;

  ReplaySampler sampler(replay, 1);
  SampleBatch batch;
  sampler.sample(batch, 128);  // sizes the batch buffers
  std::vector<double> sample_ms;
  for (int r = 0; r < 30; ++r) {
    t0 = now_s();
    sampler.sample(batch, 128);
    sample_ms.push_back((now_s() - t0) * 1e3);
  }

  BoardConfig bc;
  bc.run_id = run_id;
  bc.floats = o.floats;
  Segment::remove(run_id, SegmentKind::kWeights);
  WeightBoard board = WeightBoard::create(bc);
  std::vector<float> params(o.floats, 0.5f);
  WeightSnapshot snap(board);
  std::vector<double> pub_ms, read_ms;
  for (uint64_t v = 1; v <= 20; ++v) {
    t0 = now_s();
    board.publish(params, v);
    pub_ms.push_back((now_s() - t0) * 1e3);
    t0 = now_s();
    snap.refresh();
    read_ms.push_back((now_s() - t0) * 1e3);
  }
  Segment::remove(run_id, SegmentKind::kReplay);
  Segment::remove(run_id, SegmentKind::kWeights);

  const double sample = median(sample_ms), publish = median(pub_ms), read = median(read_ms);
  if (o.json) {
    nlohmann::json j = {{"insert_frames_per_s", insert_rate}, {"insert_gb_per_s", insert_rate * fb / 1e9},
                        {"lane_mb", lane_mb},                 {"sample_batch128_ms", sample},
                        {"publish_ms", publish},              {"read_ms", read},
                        {"weight_floats", o.floats},          {"replay_capacity", o.capacity},
                        {"lanes", o.lanes},                   {"frame_bytes", fb},
                        {"machine", machine_line()}};
    std::cout << j.dump(2) << "\n";
    return;
  }
  std::printf("rcac-bench ipc — %s\n", machine_line().c_str());
  std::printf("replay: %u lanes × %llu slots of %llu bytes (%.0f MB per lane), frames %dx%dx3\n", o.lanes,
              static_cast<unsigned long long>(per_lane), static_cast<unsigned long long>(replay.header().slot_bytes),
              lane_mb, o.size, o.size);
  std::printf("%-40s %12.0f frames/s (%.2f GB/s)\n", "lane insert, one writer", insert_rate, insert_rate * fb / 1e9);
  std::printf("%-40s %12.2f ms (median of 30)\n", "sample 128 stacked transitions", sample);
  std::printf("%-40s %12.2f ms (median of 20, %llu floats)\n", "weight publish", publish,
              static_cast<unsigned long long>(o.floats));
  std::printf("%-40s %12.2f ms (median of 20)\n", "weight read (snapshot refresh)", read);
}

}  // namespace

void add_ipc_command(CLI::App& app) {
  auto o = std::make_shared<Options>();
  auto* cmd = app.add_subcommand("ipc", "lane insert rate, batch sampling, weight publish/read on real segments");
  cmd->add_option("--capacity", o->capacity, "replay capacity (transitions, all lanes)")->check(CLI::Range(100, 10000000));
  cmd->add_option("--lanes", o->lanes, "replay lanes")->check(CLI::Range(1, 64));
  cmd->add_option("--floats", o->floats, "actor-side weights")->check(CLI::Range(1, 100000000));
  cmd->add_option("--size", o->size, "frame size")->check(CLI::Range(8, 512));
  cmd->add_flag("--json", o->json, "print one JSON object");
  cmd->callback([o] { run(*o); });
}

}  // namespace rcac::bench
