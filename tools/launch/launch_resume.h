// launch_resume.h — the state a node's launcher needs from the checkpoint its run resumes from (counters, the
// replay's contents); over several ranks the update is the one the ranks agreed on (resume_agreement.h). Reads
// checkpoints only; never writes, renames or removes a file (the set-aside of newer checkpoints is
// learner/checkpoint.h's).
#pragma once

#include <cstdint>
#include <functional>
#include <string>

#include "common/config.h"

namespace rcac::tools {

// What a resumed run starts from.
struct ResumeState {
  uint64_t agent_steps = 0, updates = 0;
  std::string replay;  // the replay's content, if the checkpoint holds one that fits
  std::string path;
  int64_t at_most = -1;  // over several ranks: the update every rank resumes from (the learner's --resume-at)
};

// This node's resume state from its newest intact checkpoint at most `at_most` (-1: any), refusing (ConfigError) a
// checkpoint rcac-train wrote or one of another rank count. warn: what is skipped or refilled, for the console.
ResumeState read_resume_state(const TrainConfig& c, const std::string& run_dir, int ranks, int64_t at_most,
                              const std::function<void(const std::string&)>& warn);

}  // namespace rcac::tools
