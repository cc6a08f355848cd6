// early_learner.h — rcac-launch's side of the ranks' resume agreement (resume_agreement.h): the node's learner
// started before the segments, with the agreement's pipes, waited on for the update every rank holds, then handed
// to the supervisor ("go", once every rank's launcher said so) or refused ("no"; the learners agree on that too,
// and this one is reaped here). Never reads a checkpoint itself and never leaves the learner running unowned.
#pragma once

#include <sys/types.h>

#include <cstdint>
#include <stdexcept>
#include <string>
#include <vector>

#include "tools/launch/resume_agreement.h"

namespace rcac::tools {

class EarlyLearner {
 public:
  // The learner ended before the ranks agreed: a failure (exit 1), not a refusal.
  struct LearnerGone : std::runtime_error {
    using std::runtime_error::runtime_error;
  };
  // argv: rcac-learner's command line with --resume (the pipes are added here); output appended to out_file.
  EarlyLearner(std::vector<std::string> argv, const std::string& out_file);
  EarlyLearner(const EarlyLearner&) = delete;
  EarlyLearner& operator=(const EarlyLearner&) = delete;
  // Not handed over: "no" to the learner, which ends with every rank once all have answered; reaped (SIGKILLed
  // past 600 s).
  ~EarlyLearner();
  // The agreed update. Throws ConfigError (no update every rank holds) or LearnerGone (its status, out_file named).
  int64_t agreed_update();
  // The segments exist: "go", and every rank's answer. Returns the learner's pid, the supervisor's from here; throws
  // ConfigError where another rank's launcher refused (every rank stops) or LearnerGone.
  pid_t go();

 private:
  bool alive() const;
  std::string gone_message(const std::string& what);
  std::string out_file_;
  AgreementPipes pipes_;
  pid_t pid_ = 0;
  int64_t update_ = -1;
};

}  // namespace rcac::tools
