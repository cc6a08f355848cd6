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
  tell_learner(pipes_, false);  // "no", where it still waits for an answer
  close_pipes(pipes_);
  if (pid_ <= 0) return;
  // It ends once every rank's launcher has answered (one may take minutes, its replay file loading): as long as the
  // supervisor's own stop deadline, then SIGKILL.
  Exit e;
  for (int i = 0; i < 6000 && !reap(pid_, &e); ++i) std::this_thread::sleep_for(std::chrono::milliseconds(100));
  if (!e.pid) {
    ::kill(pid_, SIGKILL);
    ::waitpid(pid_, nullptr, 0);
  }
}

std::string EarlyLearner::gone_message(const std::string& what) {
  Exit ended;  // at the end of its pipe the learner has ended or is ending: its status, if it comes within 2 s
  for (int i = 0; i < 20 && !reap(pid_, &ended); ++i) std::this_thread::sleep_for(std::chrono::milliseconds(100));
  if (ended.pid) pid_ = 0;
  return what + (ended.pid ? " (" + describe(ended) + ")" : "") + "; see " + out_file_;
}

// Whether the learner still runs, without reaping it (its status is read once the pipe says it ended).
bool EarlyLearner::alive() const {
  siginfo_t info{};
  return ::waitid(P_PID, static_cast<id_t>(pid_), &info, WEXITED | WNOHANG | WNOWAIT) == 0 && info.si_pid == 0;
}

int64_t EarlyLearner::agreed_update() {
  try {
    update_ = wait_for_agreed_update(pipes_.from_learner, [&] { return alive(); });
    return update_;
  } catch (const ConfigError&) {
    throw;
  } catch (const std::runtime_error& e) {
    throw LearnerGone(gone_message(e.what()));
  }
}

pid_t EarlyLearner::go() {
  tell_learner(pipes_, true);
  bool all = false;
  try {
    all = every_rank_started(pipes_, [&] { return alive(); });
  } catch (const std::runtime_error& e) {
    throw LearnerGone(gone_message(e.what()));
  }
  if (!all)  // the learner ends with every rank's; the destructor reaps it
    throw ConfigError("another rank's launcher did not start the run after the ranks agreed on update " +
                      std::to_string(update_) + " (its console says why): every rank stops");
  const pid_t p = pid_;
  pid_ = 0;
  return p;
}

}  // namespace rcac::tools
