// launch_resume.cpp — a node's resume state, from its own checkpoint at the update its run resumes from.
#include "tools/launch/launch_resume.h"

#include <algorithm>
#include <filesystem>
#include <vector>

#include "learner/checkpoint.h"

namespace rcac::tools {

namespace fs = std::filesystem;

ResumeState read_resume_state(const TrainConfig& c, const std::string& run_dir, int ranks, int64_t at_most,
                              const std::function<void(const std::string&)>& warn) {
  learner::ResumePoint rp = learner::load_resume_point(run_dir, c, at_most);
  for (const auto& why : rp.skipped) warn("skipping checkpoint: " + why);
  if (!rp.blobs.count("run.agent_steps"))
    throw ConfigError(rp.path + " was written by rcac-train, not by a launched run: continue it with rcac-train --resume " +
                      run_dir);
  const int64_t saved_ranks = rp.blobs.count("run.ranks") ? learner::get_pod<int64_t>(rp.blobs, "run.ranks") : 1;
  if (saved_ranks != ranks)
    throw ConfigError("the checkpoint " + rp.path + " was made by a run over " + std::to_string(saved_ranks) +
                      (saved_ranks == 1 ? " rank" : " ranks") + ", this one has " + std::to_string(ranks) +
                      ": resume it with " + (saved_ranks == 1 ? "a plain rcac-launch" : "mpirun -np " +
                      std::to_string(saved_ranks)) + " (each rank's replay shard and counters are its own)");
  ResumeState r;
  r.path = rp.path;
  r.at_most = at_most;
  r.agent_steps = learner::get_pod<uint64_t>(rp.blobs, "run.agent_steps");
  r.updates = static_cast<uint64_t>(learner::get_pod<int64_t>(rp.blobs, "learner.updates"));
  std::string why;
  std::string saved = learner::load_replay(rp, "run.replay", &why);
  if (saved.empty()) {
    warn(why);
    return r;
  }
  const auto lanes = learner::get_pod<uint32_t>(rp.blobs, "run.lanes");
  if (lanes == static_cast<uint32_t>(c.actors))
    r.replay = std::move(saved);
  else
    warn("the checkpoint's replay has " + std::to_string(lanes) + " lanes, this run " + std::to_string(c.actors) +
         " actors: refilling the replay instead");
  return r;
}

}  // namespace rcac::tools
