// early_learner.cpp — the learner a resumed multi-rank launch starts before its segments (early_learner.h).
#include "tools/launch/early_learner.h"

#include <signal.h>
#include <sys/wait.h>

#include <chrono>
#include <thread>

#include "common/config.h"
#include "tools/launch/child_process.h"

namespace rcac::tools {

EarlyLearner::EarlyLearner(std::vector<std::string> argv, const std::string& out_file) : out_file_(out_file) {
  pipes_ = make_agreement_pipes();
  argv.insert(argv.end(), {"--resume-agree", std::to_string(pipes_.learner_in) + "," +
                                                 std::to_string(pipes_.learner_out)});
  try {
    pid_ = spawn(argv, out_file, {pipes_.learner_in, pipes_.learner_out});
  } catch (...) {
    close_learner_ends(pipes_);
    tell_learner(pipes_, false);
    throw;
  }
  close_learner_ends(pipes_);  // so that its end of the pipe is the only writer: EOF when it ends
}

EarlyLearner::~EarlyLearner() {
  tell_learner(pipes_, false);  // closes the pipes (nothing left to close after go())
  if (pid_ <= 0) return;
  Exit e;
  for (int i = 0; i < 100 && !reap(pid_, &e); ++i) std::this_thread::sleep_for(std::chrono::milliseconds(100));
  if (!e.pid) {
    ::kill(pid_, SIGKILL);
    ::waitpid(pid_, nullptr, 0);
  }
}

int64_t EarlyLearner::agreed_update() {
  Exit ended;
  try {
    return wait_for_agreed_update(pipes_.from_learner, [&] { return !reap(pid_, &ended); });
  } catch (const ConfigError&) {
    throw;
  } catch (const std::runtime_error& e) {
    // At the end of its pipe the learner has ended or is ending: its status, if it comes within 2 s.
    for (int i = 0; i < 20 && !ended.pid && !reap(pid_, &ended); ++i)
      std::this_thread::sleep_for(std::chrono::milliseconds(100));
    if (ended.pid) pid_ = 0;
    throw LearnerGone(std::string(e.what()) + (ended.pid ? " (" + describe(ended) + ")" : "") + "; see " +
                      out_file_);
  }
}

pid_t EarlyLearner::go() {
  tell_learner(pipes_, true);
  const pid_t p = pid_;
  pid_ = 0;
  return p;
}

}  // namespace rcac::tools
