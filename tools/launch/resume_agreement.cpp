// resume_agreement.cpp — the resume point of a launched run over several ranks: agreed by the learners over MPI,
// passed to each node's launcher over a pipe (resume_agreement.h).
#include "tools/launch/resume_agreement.h"

#include <fcntl.h>
#include <poll.h>
#include <pthread.h>
#include <unistd.h>

#include <csignal>
#include <cerrno>
#include <cstring>
#include <stdexcept>

#include "common/config.h"
#include "learner/checkpoint.h"

namespace rcac::tools {

namespace {
void close_fd(int& fd) {
  if (fd >= 0) ::close(fd);
  fd = -1;
}

// Writes all of `s` (a short line, retried on EINTR). False where the reader is gone — without the SIGPIPE that
// would kill the writer: blocked for the write, and the one it raised taken back.
bool write_line(int fd, const std::string& s) {
  sigset_t pipe_only, before;
  sigemptyset(&pipe_only);
  sigaddset(&pipe_only, SIGPIPE);
  pthread_sigmask(SIG_BLOCK, &pipe_only, &before);
  size_t at = 0;
  bool ok = true;
  while (at < s.size()) {
    const ssize_t n = ::write(fd, s.data() + at, s.size() - at);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) {
      if (n < 0 && errno == EPIPE) {
        const timespec now{0, 0};
        (void)sigtimedwait(&pipe_only, nullptr, &now);
      }
      ok = false;
      break;
    }
    at += static_cast<size_t>(n);
  }
  pthread_sigmask(SIG_SETMASK, &before, nullptr);
  return ok;
}

// Reads one line (without its '\n'); false at end of file or an error before it, or once `alive` (asked every
// 100 ms; none: the read blocks) says the writer is gone. A stop signal arriving meanwhile does not end the wait
// (EINTR is retried): the run stops once it has started.
bool read_line(int fd, std::string* line, const std::function<bool()>& alive) {
  line->clear();
  bool gone = false;  // the writer has ended: what it wrote before is still read, then no more is waited for
  for (;;) {
    pollfd p{fd, POLLIN, 0};
    const int r = ::poll(&p, 1, gone ? 0 : alive ? 100 : -1);
    if (r < 0 && errno == EINTR) continue;
    if (r < 0) return false;
    if (r == 0) {
      if (gone) return false;
      gone = !alive();
      continue;
    }
    char ch = 0;
    const ssize_t n = ::read(fd, &ch, 1);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) return false;
    if (ch == '\n') return true;
    *line += ch;
    if (line->size() > 256) return false;
  }
}
}  // namespace

AgreementPipes make_agreement_pipes() {
  int a[2], b[2];
  if (::pipe2(a, O_CLOEXEC) != 0) throw std::runtime_error(std::string("pipe2 failed: ") + std::strerror(errno));
  if (::pipe2(b, O_CLOEXEC) != 0) {
    const int e = errno;
    ::close(a[0]), ::close(a[1]);
    throw std::runtime_error(std::string("pipe2 failed: ") + std::strerror(e));
  }
  AgreementPipes p;
  p.from_learner = a[0], p.learner_out = a[1];
  p.learner_in = b[0], p.to_learner = b[1];
  return p;
}

void close_learner_ends(AgreementPipes& p) {
  close_fd(p.learner_in);
  close_fd(p.learner_out);
}

int64_t wait_for_agreed_update(int from_learner, const std::function<bool()>& alive) {
  std::string line;
  if (!read_line(from_learner, &line, alive))
    throw std::runtime_error("the learner ended before the ranks agreed on the update to resume from");
  if (line.rfind("update ", 0) == 0) {
    try {
      const int64_t u = std::stoll(line.substr(7));
      if (u >= 0) return u;
    } catch (const std::exception&) {
    }
  } else if (line.rfind("none ", 0) == 0) {
    throw ConfigError("no update has an intact checkpoint in every rank's run folder (this rank's holds " +
                      line.substr(5) + "): the run cannot resume");
  }
  throw std::runtime_error("the learner said '" + line + "' where the update to resume from was expected");
}

void tell_learner(AgreementPipes& p, bool go) {
  if (p.to_learner >= 0) (void)write_line(p.to_learner, go ? "go\n" : "no\n");  // a learner gone: seen next
  close_fd(p.to_learner);
}

bool every_rank_started(AgreementPipes& p, const std::function<bool()>& alive) {
  std::string line;
  const bool read = read_line(p.from_learner, &line, alive);
  close_fd(p.from_learner);
  if (read && line == "started") return true;
  if (read && line == "stopped") return false;
  throw std::runtime_error(read ? "the learner said '" + line + "' where the ranks' start was expected"
                                : "the learner ended before the ranks agreed to start");
}

void close_pipes(AgreementPipes& p) {
  close_fd(p.to_learner);
  close_fd(p.from_learner);
  close_learner_ends(p);
}

int64_t agree_resume_update(const std::string& run_dir, int in, int out,
                            const std::function<int64_t(int64_t)>& min_over_ranks, std::string* why) {
  // This rank's own folder only: each checkpoint read whole and verified (a torn or vanishing file is skipped).
  const std::vector<int64_t> mine = learner::intact_checkpoint_updates(run_dir);
  const int64_t common = learner::common_checkpoint(mine, min_over_ranks);
  const bool told = write_line(out, common >= 0 ? "update " + std::to_string(common) + "\n"
                                                : "none " + std::to_string(mine.size()) + "\n");
  if (common < 0) {
    ::close(out), ::close(in);
    *why = "no update has an intact checkpoint in every rank's run folder (this rank's holds " +
           std::to_string(mine.size()) + ")";
    return -1;
  }
  // The launchers' answers, agreed too: a rank whose launcher refused (or died) ends every rank at the same point,
  // an agreed exit, never a lone one that would take the job down with MPI_Abort; each launcher hears the outcome
  // before it starts anything.
  std::string line;
  const bool go_here = told && read_line(in, &line, nullptr) && line == "go";
  ::close(in);
  const bool go_everywhere = min_over_ranks(go_here ? 1 : 0) == 1;
  (void)write_line(out, go_everywhere ? "started\n" : "stopped\n");
  ::close(out);
  if (!go_everywhere) {
    *why = std::string(go_here ? "another rank's launcher" : "this rank's launcher") + " did not start the run after "
           "the ranks agreed on update " + std::to_string(common) + " (its console or launch.log says why)";
    return -1;
  }
  return common;
}

}  // namespace rcac::tools
