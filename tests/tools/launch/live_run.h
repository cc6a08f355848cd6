// live_run.h — helpers of the tests that start real runs (rcac-launch, alone or under mpirun): the tiny pixel
// configuration, a file's text, the live run of a directory (attached read-only, as rcac-inspect does), whether a
// run's segments are gone, a CSV's row count. Never starts or stops a process itself.
#pragma once

#include <gtest/gtest.h>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <memory>
#include <optional>
#include <sstream>
#include <string>
#include <vector>

#include "ipc/control.h"
#include "ipc/segment.h"
#include "tests/tools/run_command.h"

namespace rcac::testing {

inline const std::vector<std::string> kTiny = {
    "--set", "image_size=16",     "--set", "num_filters=4",       "--set", "feature_dim=4",
    "--set", "hidden_dim=16",     "--set", "batch_size=8",        "--set", "init_steps=100",
    "--set", "eval_every=1000",   "--set", "eval_episodes=2",     "--set", "render_quality=fast",
    "--set", "replay_capacity=2000", "--set", "checkpoint_every=100", "--set", "threads=1",
    "--set", "train_log_every=10"};

inline std::string slurp(const std::string& path) {
  std::ifstream in(path);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

// The live run whose control block names this directory.
inline std::optional<std::string> find_run(const std::string& dir) {
  const std::string abs = std::filesystem::absolute(dir).string();
  for (const auto& r : ipc::list_runs()) {
    try {
      ipc::Control c = ipc::Control::attach_any(r, ipc::Access::kReadOnly);
      if (std::string(c.block().run_dir) == abs) return r;
    } catch (const ipc::SegmentError&) {
    }
  }
  return std::nullopt;
}

inline bool run_segments_gone(const std::string& run_id) {
  for (const auto& r : ipc::list_runs())
    if (r == run_id) return false;
  return true;
}

struct LiveRun {
  std::string id;
  std::unique_ptr<ipc::Control> control;
  const ipc::ControlBlock& b() const { return control->block(); }
  // The process slot of a role (and lane), or null.
  const ipc::ProcessSlot* proc(ipc::Role role, int lane = -1) const {
    for (const auto& p : b().procs)
      if (p.pid.load() != 0 && p.role.load() == static_cast<uint32_t>(role) &&
          (lane < 0 || p.lane.load() == static_cast<uint32_t>(lane)))
        return &p;
    return nullptr;
  }
};

inline LiveRun attach_live(const std::string& dir) {
  LiveRun r;
  std::optional<std::string> id;
  EXPECT_TRUE(wait_until([&] { return (id = find_run(dir)).has_value(); }, 60)) << "the run never appeared";
  if (!id) return r;
  r.id = *id;
  r.control = std::make_unique<ipc::Control>(ipc::Control::attach_any(r.id, ipc::Access::kReadOnly));
  return r;
}

inline int csv_rows(const std::string& path) {
  const std::string s = slurp(path);
  return static_cast<int>(std::count(s.begin(), s.end(), '\n')) - 1;
}

}  // namespace rcac::testing
