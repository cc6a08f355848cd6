// resume_agreement.h — how the ranks of a launched run agree on the update they resume from without reading each
// other's folders: each rank's learner (the node's MPI process; its launcher is not one) lists the intact
// checkpoints of its own folder, the learners agree over MPI on the newest update every rank holds, and each tells
// its launcher over a pipe, before the launcher creates the node's segments from that checkpoint; the launcher then
// says "go" (or "no": it refused), the learners agree on that too and each tells its launcher "started" or
// "stopped" before the launcher starts anything, so a refusal on any rank ends every rank the same way. So a run
// folder may be node-local or shared, and a resume reads each rank's files on its own node only. Never touches a
// checkpoint file beyond reading it.
#pragma once

#include <sys/types.h>

#include <cstdint>
#include <functional>
#include <string>

namespace rcac::tools {

// The launcher's ends of the two pipes, and the descriptors the learner inherits ("--resume-agree IN,OUT").
struct AgreementPipes {
  int from_learner = -1, to_learner = -1;  // the launcher's
  int learner_in = -1, learner_out = -1;   // the learner's (closed here once it is started)
};
// Both pipes, close-on-exec (only the learner is given its ends). Throws std::runtime_error.
AgreementPipes make_agreement_pipes();
// After the learner is started: the launcher closes the learner's ends.
void close_learner_ends(AgreementPipes& p);

// Launcher: waits for the learner's line while it lives. The agreed update (≥ 0); throws ConfigError where no update
// is every rank's (every rank's launcher says so), std::runtime_error where the learner ended first (its status in
// the message; see learner.out) or wrote something else. `alive` is asked every 100 ms.
int64_t wait_for_agreed_update(int from_learner, const std::function<bool()>& alive);
// Launcher: the segments are there (the learner may attach), or — false — the launcher refused; closes its pipe to
// the learner.
void tell_learner(AgreementPipes& p, bool go);
// Launcher, after "go": true where every rank's launcher said "go" (the learner attaches), false where one refused
// (the learner ends, agreed with every rank). Throws std::runtime_error where the learner ended first. Closes the
// pipe from the learner.
bool every_rank_started(AgreementPipes& p, const std::function<bool()>& alive);
// Every descriptor still open.
void close_pipes(AgreementPipes& p);

// Learner: agrees with the other ranks (min_over_ranks: a collective) on the newest update every rank's run folder
// holds an intact checkpoint of, tells the launcher, waits for its answer, and agrees on the answers. Returns the
// update (≥ 0), or -1 where no update is every rank's or some rank's launcher did not say "go" (every rank returns
// -1 at the same point: an agreed end). `why` says which.
int64_t agree_resume_update(const std::string& run_dir, int in, int out,
                            const std::function<int64_t(int64_t)>& min_over_ranks, std::string* why);

}  // namespace rcac::tools
